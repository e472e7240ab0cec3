//! Each strategy on a toy task space follows its algorithm (Alg. 1–3), and a curriculum is a
//! pure function of its seed.

use curriculum::{
    Curriculum, CurriculumConfig, Episode, Error, Similarity, Strategy, TaskSpace, prototypes,
};
use infotheory::{KMeansConfig, kmeans};
use rand::Rng;

/// Tasks are points in three blobs of ℝ³ (around (20, 1, 1), (1, 20, 1) and (1, 1, 20)),
/// perceived as themselves.
struct Blobs;

const CENTRES: [[f32; 3]; 3] = [[20.0, 1.0, 1.0], [1.0, 20.0, 1.0], [1.0, 1.0, 20.0]];

impl TaskSpace for Blobs {
    type Task = [f32; 3];
    fn sample_source<R: Rng + ?Sized>(&self, rng: &mut R) -> [f32; 3] {
        let c = CENTRES[rng.random_range(0..3)];
        c.map(|x| x + rng.random_range(-1.0..1.0))
    }
    fn embedding_dim(&self) -> usize {
        3
    }
    fn embed(&self, task: &[f32; 3], out: &mut [f32]) {
        out.copy_from_slice(task);
    }
}

fn config(strategy: Strategy, n_source: usize) -> CurriculumConfig {
    CurriculumConfig {
        strategy,
        n_source,
        cluster_samples: 300,
        ..CurriculumConfig::default()
    }
}

fn source(episode: Episode<[f32; 3]>) -> [f32; 3] {
    match episode {
        Episode::Source(t) => t,
        Episode::Target => panic!("expected a source task"),
    }
}

#[test]
fn strategy_1_draws_fresh_tasks_until_n_source_are_solved() {
    let mut c = Curriculum::new(Blobs, &config(Strategy::RandomTasks, 3), 1).unwrap();
    assert!(c.task_set().is_none());
    let mut seen = Vec::new();
    for episode in 0..10usize {
        seen.push(source(c.next_task()));
        // Solve every other episode: failures do not count.
        c.report(episode % 2 == 1);
        assert_eq!(c.solved_count(), episode.div_ceil(2));
        if c.solved_count() == 3 {
            break;
        }
    }
    assert_eq!(seen.len(), 6);
    seen.dedup();
    assert_eq!(seen.len(), 6, "every episode draws a new task");
    assert_eq!(c.next_task(), Episode::Target);
    assert!(!c.in_source_stage());
    c.report(true);
    assert_eq!(
        c.solved_count(),
        3,
        "target episodes are not source successes"
    );
}

#[test]
fn strategy_2_picks_from_its_set_and_never_repeats_a_solved_task() {
    let mut c = Curriculum::new(Blobs, &config(Strategy::RandomSet, 8), 2).unwrap();
    let set = c.task_set().unwrap().to_vec();
    assert_eq!(set.len(), 8);
    let mut solved: Vec<[f32; 3]> = Vec::new();
    let mut episodes = 0;
    while let Episode::Source(task) = c.next_task() {
        episodes += 1;
        assert!(set.contains(&task), "the task comes from C");
        assert!(!solved.contains(&task), "a solved task left C");
        // Fail on the first two presentations, then solve on every third.
        let success = episodes > 2 && episodes % 3 == 0;
        c.report(success);
        if success {
            solved.push(task);
        }
        assert_eq!(c.remaining(), 8 - solved.len());
    }
    assert_eq!(solved.len(), 8);
    assert!(episodes > 8);
}

#[test]
fn strategy_3_prototypes_are_sampled_tasks_one_per_cluster() {
    let mut rng = rand_pcg::Pcg64Mcg::new(5);
    let samples: Vec<[f32; 3]> = (0..300).map(|_| Blobs.sample_source(&mut rng)).collect();
    let flat: Vec<f32> = samples.iter().flatten().copied().collect();
    for similarity in Similarity::ALL {
        let kc = KMeansConfig {
            k: 3,
            seed: 9,
            ..KMeansConfig::default()
        };
        let chosen = prototypes(&flat, 3, similarity, &kc).unwrap();
        let fit = kmeans(&flat, 3, &kc).unwrap();
        assert_eq!(chosen.len(), 3);
        for (cluster, &i) in chosen.iter().enumerate() {
            assert_eq!(
                fit.labels()[i] as usize,
                cluster,
                "prototype of its own cluster"
            );
            // It is the member most similar to the centroid.
            let centroid = &fit.centroids()[cluster * 3..cluster * 3 + 3];
            let s = |j: usize| similarity.between(centroid, &samples[j]).unwrap();
            for j in (0..samples.len()).filter(|&j| fit.labels()[j] as usize == cluster) {
                assert!(s(i) >= s(j));
            }
        }
        // Three well separated blobs: one prototype in each.
        let mut blobs: Vec<usize> = chosen
            .iter()
            .map(|&i| {
                (0..3)
                    .find(|&b| (samples[i][b] - 20.0).abs() <= 1.0)
                    .unwrap()
            })
            .collect();
        blobs.sort_unstable();
        assert_eq!(blobs, vec![0, 1, 2]);
    }
}

#[test]
fn strategy_3_sets_hold_distinct_prototypes_of_the_clustered_samples() {
    for n in [1, 3, 40, 300] {
        let c = Curriculum::new(Blobs, &config(Strategy::ClusteredSet, n), 3).unwrap();
        let mut set: Vec<[u32; 3]> = c
            .task_set()
            .unwrap()
            .iter()
            .map(|t| t.map(f32::to_bits))
            .collect();
        assert_eq!(set.len(), n);
        set.sort_unstable();
        set.dedup();
        assert_eq!(set.len(), n, "one prototype per cluster, no duplicates");
    }
    let too_many = Curriculum::new(Blobs, &config(Strategy::ClusteredSet, 301), 3);
    assert!(matches!(
        too_many,
        Err(Error::TooFewSamples {
            n_source: 301,
            samples: 300
        })
    ));
}

#[test]
fn strategy_4_picks_the_unsolved_task_most_similar_to_a_solved_one() {
    for similarity in Similarity::ALL {
        let cfg = CurriculumConfig {
            similarity,
            ..config(Strategy::ScaffoldedSet, 12)
        };
        let mut c = Curriculum::new(Blobs, &cfg, 4).unwrap();
        let set = c.task_set().unwrap().to_vec();
        let first = source(c.next_task());
        c.report(true);
        let mut solved = vec![first];
        // With one solved task k, the choice is deterministic: argmax over unsolved.
        let expected = |solved: &[[f32; 3]], k: &[f32; 3]| {
            set.iter()
                .filter(|t| !solved.contains(t))
                .max_by(|a, b| {
                    let (sa, sb) = (
                        similarity.between(k, *a).unwrap(),
                        similarity.between(k, *b).unwrap(),
                    );
                    sa.partial_cmp(&sb).unwrap()
                })
                .copied()
                .unwrap()
        };
        let next = source(c.next_task());
        assert_eq!(next, expected(&solved, &first));
        c.report(false);
        // Still one solved task: the failed task comes again.
        assert_eq!(source(c.next_task()), next);
        c.report(true);
        solved.push(next);
        // From now on the next task is the most similar to one of the solved tasks.
        while let Episode::Source(task) = c.next_task() {
            assert!(!solved.contains(&task));
            assert!(
                solved.iter().any(|k| expected(&solved, k) == task),
                "{task:?} is not the best match of any solved task"
            );
            c.report(true);
            solved.push(task);
        }
        assert_eq!(solved.len(), 12);
    }
}

fn sequence(strategy: Strategy, seed: u64) -> Vec<[u32; 3]> {
    let cfg = CurriculumConfig {
        similarity: Similarity::Cosine,
        ..config(strategy, 20)
    };
    let mut c = Curriculum::new(Blobs, &cfg, seed).unwrap();
    let mut out = Vec::new();
    let mut n = 0;
    while let Episode::Source(task) = c.next_task() {
        n += 1;
        c.report(n % 3 != 0);
        out.push(task.map(f32::to_bits));
    }
    out
}

#[test]
fn a_curriculum_is_a_function_of_its_seed_whatever_the_thread_count() {
    for strategy in Strategy::ALL {
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let two = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        let a = one.install(|| sequence(strategy, 11));
        let b = two.install(|| sequence(strategy, 11));
        assert_eq!(a, b, "{strategy}");
        assert_ne!(a, sequence(strategy, 12), "{strategy}");
    }
}

#[test]
fn no_source_tasks_means_the_target_at_once() {
    for strategy in Strategy::ALL {
        let mut c = Curriculum::new(Blobs, &config(strategy, 0), 0).unwrap();
        assert_eq!(c.next_task(), Episode::Target);
    }
}

#[test]
fn names_round_trip() {
    for s in Strategy::ALL {
        assert_eq!(s.name().parse::<Strategy>().unwrap(), s);
    }
    assert!("strategy-5".parse::<Strategy>().is_err());
}

//! Q(λ) update throughput, environment excluded: one update is the TD update of Alg. 4 with
//! the features of the next state computed and the next ε-greedy action chosen. Observations,
//! masks and rewards are replayed from a recorded random walk of the world (Extension-of-
//! Reach, Target-Tool-Goal), with an episode end every 100 steps, so the learner sees real
//! sensor vectors and real A(s) masks.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use scaffolding::linear_rl::{Agent, FeatureConfig, Params, Repr, thesis_preset};
use scaffolding::world2d::{DISTANCE_DIM, MAX_ACTIONS, World, WorldConfig};

/// Updates per measured iteration.
const UPDATES: usize = 1000;
/// Recorded transitions replayed in a cycle.
const RECORDED: usize = 4000;
const EPISODE: usize = 100;

struct Recording {
    obs: Vec<[f32; DISTANCE_DIM]>,
    masks: Vec<[bool; MAX_ACTIONS]>,
    rewards: Vec<f32>,
}

fn record() -> Recording {
    let mut world = World::new(WorldConfig::default(), 0).unwrap();
    let mut rng = Pcg64Mcg::seed_from_u64(1);
    let mut rec = Recording {
        obs: Vec::with_capacity(RECORDED),
        masks: Vec::with_capacity(RECORDED),
        rewards: Vec::with_capacity(RECORDED),
    };
    for _ in 0..RECORDED {
        let step = world.step(rng.random_range(0..MAX_ACTIONS)).unwrap();
        if step.terminated || step.truncated {
            world.reset();
        }
        rec.obs.push(world.distances());
        rec.masks.push(world.action_mask());
        rec.rewards.push(step.reward);
    }
    rec
}

fn updates(c: &mut Criterion) {
    let rec = record();
    let mut group = c.benchmark_group("q_lambda_update");
    group.throughput(Throughput::Elements(UPDATES as u64));
    for repr in Repr::ALL {
        // Tab. B.4's parameters for the Target-Tool-Goal frame: FSR explores 76 % of the time
        // (short traces), RBF 5.7 % (long traces, the expensive case).
        let params: Params = thesis_preset("target-tool-goal", repr).unwrap();
        let mut agent = Agent::new(MAX_ACTIONS, &FeatureConfig::thesis(repr), params, 2).unwrap();
        let mut i = 0usize;
        agent.start(&rec.obs[0], &rec.masks[0]).unwrap();
        group.bench_function(repr.name(), |b| {
            b.iter(|| {
                for _ in 0..UPDATES {
                    i = (i + 1) % RECORDED;
                    let end = i.is_multiple_of(EPISODE);
                    let next = (!end).then_some((&rec.obs[i][..], &rec.masks[i][..]));
                    if agent.update(rec.rewards[i], next).unwrap().is_none() {
                        agent.start(&rec.obs[i], &rec.masks[i]).unwrap();
                    }
                }
            });
        });
    }
    group.finish();
}

criterion_group!(benches, updates);
criterion_main!(benches);

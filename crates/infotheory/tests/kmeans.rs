//! K-Means: the accelerated iterations are exactly Lloyd's, descend, and do not depend on the
//! thread count.

use infotheory::{Error, KMeansConfig, kmeans, kmeans_from_centroids};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn dist2(a: &[f32], b: &[f32]) -> f32 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .fold(0.0, |s, t| s + t)
}

fn dist2_f64(a: &[f32], b: &[f32]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(&x, &y)| (f64::from(x) - f64::from(y)).powi(2))
        .fold(0.0, |s, t| s + t)
}

/// Brute-force nearest centroid, lowest index on ties.
fn nearest(x: &[f32], centroids: &[f32], dim: usize) -> u32 {
    let mut best = (0, f32::INFINITY);
    for (j, c) in centroids.chunks_exact(dim).enumerate() {
        let d = dist2(x, c);
        if d < best.1 {
            best = (j, d);
        }
    }
    best.0 as u32
}

/// Textbook Lloyd (tolerance 0) with the crate's documented empty-cluster rule; the
/// reference the accelerated implementation must match bit for bit.
fn reference_lloyd(
    points: &[f32],
    dim: usize,
    mut centroids: Vec<f32>,
    max_iterations: usize,
) -> (Vec<f32>, Vec<u32>, Vec<f64>) {
    let k = centroids.len() / dim;
    let assign = |c: &[f32]| -> Vec<u32> {
        points
            .chunks_exact(dim)
            .map(|x| nearest(x, c, dim))
            .collect()
    };
    let inertia = |c: &[f32], labels: &[u32]| -> Vec<f64> {
        points
            .chunks_exact(dim)
            .zip(labels)
            .map(|(x, &l)| dist2_f64(x, &c[l as usize * dim..][..dim]))
            .collect()
    };
    let mut labels = assign(&centroids);
    let mut history = Vec::new();
    for iteration in 0.. {
        let d2 = inertia(&centroids, &labels);
        history.push(d2.iter().sum());
        if iteration == max_iterations {
            break;
        }
        let mut counts = vec![0usize; k];
        labels.iter().for_each(|&l| counts[l as usize] += 1);
        let mut order: Vec<usize> = (0..labels.len()).collect();
        order.sort_by(|&a, &b| d2[b].total_cmp(&d2[a]).then(a.cmp(&b)));
        let mut donors = order.into_iter();
        for empty in 0..k {
            if counts[empty] == 0 {
                let p = donors.find(|&p| counts[labels[p] as usize] > 1).unwrap();
                counts[labels[p] as usize] -= 1;
                counts[empty] = 1;
                labels[p] = empty as u32;
            }
        }
        let mut sums = vec![0.0f64; k * dim];
        for (x, &l) in points.chunks_exact(dim).zip(&labels) {
            for (s, &v) in sums[l as usize * dim..][..dim].iter_mut().zip(x) {
                *s += f64::from(v);
            }
        }
        let updated: Vec<f32> = sums
            .iter()
            .enumerate()
            .map(|(i, &s)| (s / counts[i / dim] as f64) as f32)
            .collect();
        let unchanged_centroids = updated == centroids;
        centroids = updated;
        let new_labels = assign(&centroids);
        let unchanged_labels = new_labels == labels;
        labels = new_labels;
        if unchanged_labels || unchanged_centroids {
            history.push(inertia(&centroids, &labels).iter().sum());
            break;
        }
    }
    (centroids, labels, history)
}

fn random_points(n: usize, dim: usize, seed: u64) -> Vec<f32> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    // A few blobs of different spread, so clusters are unequal and some centroids move a lot.
    let centres: Vec<f32> = (0..5 * dim).map(|_| rng.random_range(0.0..30.0)).collect();
    (0..n)
        .flat_map(|_| {
            let c = rng.random_range(0..5);
            let spread = 1.0 + c as f32;
            (0..dim)
                .map(|d| centres[c * dim + d] + spread * rng.random_range(-1.0f32..1.0))
                .collect::<Vec<_>>()
        })
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn inertia_never_increases_and_labels_are_nearest(
        n in 10usize..400,
        dim in 1usize..7,
        k_fraction in 0.01f64..0.5,
        seed in any::<u64>(),
    ) {
        let points = random_points(n, dim, seed);
        let k = ((n as f64 * k_fraction) as usize).max(1);
        let config = KMeansConfig { k, max_iterations: 100, tolerance: 0.0, seed };
        let fit = kmeans(&points, dim, &config).unwrap();
        let history = fit.inertia_history();
        prop_assert_eq!(history.len(), fit.iterations() + 1);
        for w in history.windows(2) {
            prop_assert!(w[1] <= w[0], "inertia rose: {:?}", history);
        }
        for (x, &l) in points.chunks_exact(dim).zip(fit.labels()) {
            prop_assert_eq!(l, nearest(x, fit.centroids(), dim));
        }
    }

    #[test]
    fn accelerated_iterates_equal_textbook_lloyd(
        n in 10usize..600,
        dim in 1usize..12,
        k in 1usize..40,
        seed in any::<u64>(),
    ) {
        let points = random_points(n, dim, seed);
        let k = k.min(n);
        // Initial centroids: the first k points, perturbed so that some start empty.
        let init: Vec<f32> = points[..k * dim].iter().map(|v| v * 1.5 + 3.0).collect();
        let config = KMeansConfig { k, max_iterations: 60, tolerance: 0.0, seed: 0 };
        let fit = kmeans_from_centroids(&points, dim, init.clone(), &config).unwrap();
        let (centroids, labels, history) = reference_lloyd(&points, dim, init, 60);
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(fit.centroids()), bits(&centroids));
        prop_assert_eq!(fit.labels(), &labels[..]);
        let history_bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(history_bits(fit.inertia_history()), history_bits(&history));
    }
}

#[test]
fn sensor_like_data_converges_with_k_1000() {
    let points = random_points(20_000, 11, 7);
    let config = KMeansConfig {
        k: 1000,
        max_iterations: 40,
        ..KMeansConfig::default()
    };
    let fit = kmeans(&points, 11, &config).unwrap();
    assert_eq!(fit.k(), 1000);
    let history = fit.inertia_history();
    assert!(history.windows(2).all(|w| w[1] <= w[0]));
    // Lloyd improves noticeably on k-means++ seeding.
    assert!(fit.inertia() < 0.9 * history[0], "{history:?}");
    let sample: Vec<usize> = (0..20_000).step_by(97).collect();
    for i in sample {
        let x = &points[i * 11..(i + 1) * 11];
        assert_eq!(fit.labels()[i], nearest(x, fit.centroids(), 11));
    }
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let points = random_points(9_000, 5, 3);
    let config = KMeansConfig {
        k: 60,
        ..KMeansConfig::default()
    };
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| kmeans(&points, 5, &config).unwrap())
    };
    let (one, two) = (run(1), run(2));
    let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    assert_eq!(bits(one.centroids()), bits(two.centroids()));
    assert_eq!(one.labels(), two.labels());
    assert_eq!(one.inertia().to_bits(), two.inertia().to_bits());
    assert_eq!(one.iterations(), two.iterations());
}

#[test]
fn duplicate_points_fill_every_cluster_without_panicking() {
    // Three distinct points, each repeated, and five clusters: two clusters must share a
    // location, and empty clusters are refilled deterministically.
    let points: Vec<f32> = (0..30).flat_map(|i| [(i % 3) as f32, 0.0]).collect();
    let config = KMeansConfig {
        k: 5,
        ..KMeansConfig::default()
    };
    let fit = kmeans(&points, 2, &config).unwrap();
    assert_eq!(fit.inertia(), 0.0);
    assert!(fit.labels().iter().all(|&l| l < 5));
    let again = kmeans(&points, 2, &config).unwrap();
    assert_eq!(fit, again);
}

#[test]
fn bad_input_is_an_error() {
    let config = KMeansConfig {
        k: 2,
        ..KMeansConfig::default()
    };
    let points = [0.0f32, 1.0, 2.0, 3.0];
    assert_eq!(
        kmeans(&[], 2, &config),
        Err(Error::Empty { what: "points" })
    );
    assert_eq!(
        kmeans(&points, 0, &config),
        Err(Error::Zero { what: "dim" })
    );
    assert!(matches!(
        kmeans(&points, 3, &config),
        Err(Error::DimMismatch { len: 4, dim: 3, .. })
    ));
    assert_eq!(
        kmeans(&points, 4, &config),
        Err(Error::TooManyClusters { k: 2, n: 1 })
    );
    let zero_k = KMeansConfig {
        k: 0,
        ..config.clone()
    };
    assert_eq!(kmeans(&points, 2, &zero_k), Err(Error::Zero { what: "k" }));
    assert!(matches!(
        kmeans(&[0.0, f32::NAN, 1.0, 1.0], 2, &config),
        Err(Error::NonFinite { position: 1, .. })
    ));
    let negative = KMeansConfig {
        tolerance: -1.0,
        ..config.clone()
    };
    assert!(matches!(
        kmeans(&points, 2, &negative),
        Err(Error::InvalidConfig {
            what: "tolerance",
            ..
        })
    ));
    assert!(matches!(
        kmeans_from_centroids(&points, 2, vec![0.0; 6], &config),
        Err(Error::LengthMismatch {
            expected: 4,
            found: 6,
            ..
        })
    ));
    assert!(matches!(
        kmeans_from_centroids(&points, 2, vec![0.0, 0.0, f32::INFINITY, 0.0], &config),
        Err(Error::NonFinite {
            what: "centroids",
            ..
        })
    ));
}

//! Voronoi assignment is exactly the brute-force nearest centroid (lowest index on ties),
//! whatever the hint, and does not depend on the thread count.

use infotheory::{Error, Voronoi};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn brute_force(x: &[f32], centroids: &[f32], dim: usize) -> u32 {
    let mut best = (0, f32::INFINITY);
    for (j, c) in centroids.chunks_exact(dim).enumerate() {
        let d = x
            .iter()
            .zip(c)
            .map(|(a, b)| (a - b) * (a - b))
            .fold(0.0, |s, t| s + t);
        if d < best.1 {
            best = (j, d);
        }
    }
    best.0 as u32
}

fn uniform(n: usize, dim: usize, range: f32, rng: &mut Pcg64Mcg) -> Vec<f32> {
    (0..n * dim).map(|_| rng.random_range(0.0..range)).collect()
}

/// A random walk with small steps, like consecutive states of a trajectory.
fn walk(n: usize, dim: usize, rng: &mut Pcg64Mcg) -> Vec<f32> {
    let mut x = vec![15.0f32; dim];
    let mut out = Vec::with_capacity(n * dim);
    for _ in 0..n {
        for v in &mut x {
            *v = (*v + rng.random_range(-0.7..0.7)).clamp(0.0, 30.0);
        }
        out.extend_from_slice(&x);
    }
    out
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn every_query_is_exact(
        k in 1usize..150,
        dim in 1usize..9,
        seed in any::<u64>(),
        grid in any::<bool>(),
    ) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        // On a grid, many points are equidistant from several centroids: ties must go to
        // the lowest index.
        let round = |v: Vec<f32>| if grid { v.into_iter().map(f32::round).collect() } else { v };
        let centroids = round(uniform(k, dim, 10.0, &mut rng));
        let points = round(uniform(300, dim, 10.0, &mut rng));
        let cells = Voronoi::new(centroids.clone(), dim).unwrap();
        let expected: Vec<u32> =
            points.chunks_exact(dim).map(|x| brute_force(x, &centroids, dim)).collect();
        prop_assert_eq!(cells.assign(&points).unwrap(), expected.clone());
        prop_assert_eq!(cells.assign_walk(&points).unwrap(), expected.clone());
        for (x, &e) in points.chunks_exact(dim).zip(&expected) {
            let hint = rng.random_range(0..k as u32);
            prop_assert_eq!(cells.nearest(x, Some(hint)).unwrap(), e);
        }
    }
}

#[test]
fn thousand_cells_and_capped_neighbour_lists_stay_exact() {
    // k = 1000 > 513, so neighbour lists are capped and far queries take the fallback scan.
    let mut rng = Pcg64Mcg::seed_from_u64(11);
    let dim = 11;
    let centroids = uniform(1000, dim, 30.0, &mut rng);
    let cells = Voronoi::new(centroids.clone(), dim).unwrap();
    let mut points = walk(20_000, dim, &mut rng);
    // Far outside the data, where the nearest cell is far from every hint.
    points.extend(
        uniform(200, dim, 30.0, &mut rng)
            .iter()
            .map(|v| v * 4.0 - 45.0),
    );
    let expected: Vec<u32> = points
        .chunks_exact(dim)
        .map(|x| brute_force(x, &centroids, dim))
        .collect();
    assert_eq!(cells.assign(&points).unwrap(), expected);
    assert_eq!(cells.assign_walk(&points).unwrap(), expected);
}

#[test]
fn duplicate_centroids_resolve_to_the_lowest_index() {
    let cells = Voronoi::new(vec![5.0, 5.0, 0.0, 0.0, 5.0, 5.0, 0.0, 0.0], 2).unwrap();
    assert_eq!(cells.nearest(&[4.0, 4.0], Some(2)).unwrap(), 0);
    assert_eq!(cells.nearest(&[1.0, 0.0], Some(3)).unwrap(), 1);
    assert_eq!(cells.assign(&[4.0, 4.0, 1.0, 0.0]).unwrap(), vec![0, 1]);
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let mut rng = Pcg64Mcg::seed_from_u64(5);
    let cells = Voronoi::new(uniform(300, 6, 30.0, &mut rng), 6).unwrap();
    let points = walk(50_000, 6, &mut rng);
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                (
                    cells.assign(&points).unwrap(),
                    cells.assign_walk(&points).unwrap(),
                )
            })
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn bad_input_is_an_error() {
    assert_eq!(
        Voronoi::new(vec![], 2).unwrap_err(),
        Error::Empty { what: "centroids" }
    );
    assert!(matches!(
        Voronoi::new(vec![0.0, 1.0, 2.0], 2),
        Err(Error::DimMismatch { .. })
    ));
    assert!(matches!(
        Voronoi::new(vec![0.0, f32::NAN], 2),
        Err(Error::NonFinite { .. })
    ));
    let cells = Voronoi::new(vec![0.0, 0.0, 1.0, 1.0], 2).unwrap();
    assert!(matches!(
        cells.nearest(&[0.0], None),
        Err(Error::LengthMismatch {
            expected: 2,
            found: 1,
            ..
        })
    ));
    assert!(matches!(
        cells.nearest(&[0.0, 0.0], Some(2)),
        Err(Error::IndexOutOfRange {
            what: "hint",
            value: 2,
            bound: 2,
            ..
        })
    ));
    assert!(matches!(
        cells.nearest(&[f32::INFINITY, 0.0], None),
        Err(Error::NonFinite { .. })
    ));
    assert!(matches!(
        cells.assign(&[0.0, 0.0, 1.0]),
        Err(Error::DimMismatch { .. })
    ));
    assert!(matches!(
        cells.assign_walk(&[0.0, f32::NAN]),
        Err(Error::NonFinite { .. })
    ));
}

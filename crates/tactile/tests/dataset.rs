//! Datasets: identical for the same seed whatever the thread count, nearest-pose lookup that
//! agrees with brute force, and one glance separates the objects often but not always.

use tactile::{ControllerConfig, Grid, GridDataset, Model, SensorConfig, Simulator};

fn on_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
        .install(f)
}

fn bits(d: &GridDataset) -> Vec<u32> {
    d.pressure.iter().map(|p| p.to_bits()).collect()
}

#[test]
fn datasets_do_not_depend_on_the_thread_count() {
    let grid = Grid { nx: 9, nphi: 7 };
    for model in Model::ALL {
        let sensor = SensorConfig {
            model,
            ..SensorConfig::default()
        };
        let sim = Simulator::new(sensor, ControllerConfig::default()).unwrap();
        let one = on_threads(1, || sim.dataset(grid, &[0, 1, 2, 3], 5).unwrap());
        let three = on_threads(3, || sim.dataset(grid, &[0, 1, 2, 3], 5).unwrap());
        assert_eq!(one.len(), 4 * 63);
        assert_eq!(bits(&one), bits(&three), "{model:?}");
        assert_eq!(one.event, three.event);
        assert_eq!(
            one.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>(),
            three.depth.iter().map(|d| d.to_bits()).collect::<Vec<_>>()
        );
        let other_seed = sim.dataset(grid, &[0, 1, 2, 3], 6).unwrap();
        assert_ne!(bits(&one), bits(&other_seed), "the seed drives the noise");
        assert_eq!(
            one.event, other_seed.event,
            "noise does not change the trajectory"
        );
    }
}

#[test]
fn nearest_pose_lookup_agrees_with_brute_force() {
    let sim = Simulator::default();
    let d = sim.dataset(Grid { nx: 11, nphi: 5 }, &[2, 0], 1).unwrap();
    let queries: Vec<(f32, f32)> = (0..200)
        .map(|k| {
            let t = k as f32 * 0.618_034;
            (2.0 * t.fract() - 1.0, 0.9 * ((t * 1.7).fract() * 2.0 - 1.0))
        })
        .collect();
    let index = d.pose_index().unwrap();
    for &(x, phi) in &queries {
        let i = index.nearest(0, f64::from(x), f64::from(phi)).unwrap();
        assert_eq!(d.object[i], 0);
        let cost = |j: usize| {
            let p = d.pose[j];
            ((p.x - x) / 0.2).powi(2) + ((p.phi - phi) / (0.6 * std::f32::consts::PI / 4.0)).powi(2)
        };
        let best = (0..d.len())
            .filter(|&j| d.object[j] == 0)
            .min_by(|&a, &b| cost(a).total_cmp(&cost(b)))
            .unwrap();
        assert!(
            cost(i) <= cost(best) + 1e-5,
            "({x}, {phi}) → {i}, best {best}"
        );
    }
}

/// The best one-glance classifier that knows the pose and the noise model scores between 0.85
/// and 0.97 on fresh noisy glances at random poses, with either contact model: one glance
/// mostly tells the objects apart, but not always. Print the figures with
/// `cargo test --release -p tactile --test dataset separability -- --nocapture`.
#[test]
fn one_glance_separability_is_in_range() {
    for model in Model::ALL {
        let sensor = SensorConfig {
            model,
            ..SensorConfig::default()
        };
        let sim = Simulator::new(sensor, ControllerConfig::default()).unwrap();
        let s = sim.one_glance_separability(&[0, 1, 2, 3], 4096, 0).unwrap();
        eprintln!(
            "{}: one-glance separability {:.4} ± {:.4} ({} glances; all four imprints identical at {:.3} of the poses)",
            model.name(),
            s.accuracy,
            s.sem,
            s.glances,
            s.identical_poses
        );
        assert!((0.85..=0.97).contains(&s.accuracy), "{model:?}: {s:?}");
    }
}

/// The fast design loop for stimuli: the share of (pose, object) on the 41 × 41 grid whose
/// peak-normalised noise-free imprint (what the HAM sees) differs from every other object's at
/// that pose by at least 0.6 in Euclidean norm, a tie among `t` such objects scoring `1/t`.
/// Unlike the separability above it ignores differences too fine for a learner to pick up, and
/// it tracked the HAM's one-glance accuracy on the earlier, gentler stimuli (0.40 / 0.69
/// against 0.43 / 0.69) and on the current ones (patch 0.89 against the HAM's 0.9). Run with
/// `cargo test --release -p tactile --test dataset coarse -- --ignored --nocapture`.
#[test]
#[ignore = "a design figure, printed, not asserted"]
fn coarse_one_glance_separability() {
    const TOLERANCE: f32 = 0.6;
    for model in Model::ALL {
        let sensor = SensorConfig {
            model,
            noise: 0.0,
            quantise: false,
            ..SensorConfig::default()
        };
        let sim = Simulator::new(sensor, ControllerConfig::default()).unwrap();
        let d = sim.dataset(Grid::THESIS, &[0, 1, 2, 3], 0).unwrap();
        let normalised = |i: usize| {
            let p = d.pressure_of(i);
            let peak = p.iter().copied().fold(1e-6, f32::max);
            p.iter().map(|v| v / peak).collect::<Vec<f32>>()
        };
        let n = Grid::THESIS.len();
        let mut per_object = [0.0; 4];
        for (o, score) in per_object.iter_mut().enumerate() {
            for k in 0..n {
                let a = normalised(o * n + k);
                let alike = (0..4)
                    .filter(|&b| b != o)
                    .filter(|&b| {
                        let distance: f32 = a
                            .iter()
                            .zip(normalised(b * n + k))
                            .map(|(x, y)| (x - y).powi(2))
                            .sum();
                        distance.sqrt() < TOLERANCE
                    })
                    .count();
                *score += 1.0 / (1 + alike) as f64 / n as f64;
            }
        }
        eprintln!(
            "{}: coarse one-glance separability {:.3} (per object {per_object:.3?})",
            model.name(),
            per_object.iter().sum::<f64>() / 4.0
        );
    }
}

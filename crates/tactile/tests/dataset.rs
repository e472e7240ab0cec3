//! Datasets: identical for the same seed whatever the thread count, nearest-pose lookup that
//! agrees with brute force, and the one-glance accuracy of the thesis' grid in range.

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

/// The best one-glance classifier that knows the pose scores between 0.6 and 0.95 on the
/// thesis' 41 × 41 grid: the objects are distinguishable, not trivially.
#[test]
fn one_glance_accuracy_of_the_thesis_grid_is_in_range() {
    for model in Model::ALL {
        let sensor = SensorConfig {
            model,
            ..SensorConfig::default()
        };
        let sim = Simulator::new(sensor, ControllerConfig::default()).unwrap();
        let accuracy = sim
            .one_glance_accuracy(Grid::THESIS, &[0, 1, 2, 3], 0)
            .unwrap();
        eprintln!("{}: one-glance accuracy {accuracy:.4}", model.name());
        assert!((0.6..=0.95).contains(&accuracy), "{model:?}: {accuracy}");
    }
}

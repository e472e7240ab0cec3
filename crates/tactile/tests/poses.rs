//! Every documented pose glances: each object, with both contact models and both sensors (the
//! arm's and the floating one), at every x ∈ [−1, 1] and φ ∈ [−0.3π, 0.3π] of a grid, returns a
//! glance, never a panic; and the pose of a reported panic glances.

use rayon::prelude::*;
use tactile::{
    ControllerConfig, Event, Grid, Model, STIMULI, SensorConfig, SensorPose, Simulator,
    catch_panic, object_index,
};

/// The sensors of the two recorded datasets, each with either contact model.
fn simulators() -> Vec<Simulator> {
    [SensorConfig::default(), SensorConfig::floating()]
        .into_iter()
        .flat_map(|sensor| {
            Model::ALL.map(|model| {
                let sensor = SensorConfig {
                    model,
                    ..sensor.clone()
                };
                Simulator::new(sensor, ControllerConfig::default()).unwrap()
            })
        })
        .collect()
}

/// Glances every object at every pose of a `side × side` grid with every simulator and returns
/// what went wrong: a caught panic, an error, or a reading or depth out of range.
fn failures(side: usize) -> Vec<String> {
    let grid = Grid {
        nx: side,
        nphi: side,
    };
    let mut failures = Vec::new();
    for sim in simulators() {
        failures.par_extend(
            (0..STIMULI.len() * grid.len())
                .into_par_iter()
                .filter_map(|i| {
                    let (object, pose) = (i / grid.len(), grid.pose(i % grid.len()));
                    let what = || {
                        let s = sim.sensor();
                        format!(
                            "{} at x = {}, phi = {} (pitch {}, {} model)",
                            STIMULI[object].name,
                            pose.x,
                            pose.phi,
                            s.pitch,
                            s.model.name()
                        )
                    };
                    match catch_panic(object, pose, || sim.glance(object, pose, 0)) {
                        Err(e) => Some(format!("{}: {e}", what())),
                        Ok(g) if !(g.depth.is_finite() && g.depth >= 0.0) => {
                            Some(format!("{}: depth {}", what(), g.depth))
                        }
                        Ok(g) if !g.pressure.iter().all(|p| (0.0..=1.0).contains(p)) => {
                            Some(format!("{}: a reading outside [0, 1]", what()))
                        }
                        Ok(_) => None,
                    }
                }),
        );
    }
    failures
}

fn assert_no_failures(side: usize) {
    let failures = failures(side);
    let poses = simulators().len() * STIMULI.len() * side * side;
    assert!(
        failures.is_empty(),
        "{} of {poses} glances failed, e.g.\n{}",
        failures.len(),
        failures[..failures.len().min(10)].join("\n")
    );
}

#[test]
fn every_pose_of_a_coarse_grid_glances() {
    // 16 simulator–object pairs × 56² ≈ 5 · 10⁴ glances, a few seconds.
    assert_no_failures(56);
}

#[test]
#[ignore = "slow: full tier"]
fn every_pose_of_a_fine_grid_glances() {
    // 16 × 250² = 10⁶ glances: Δx = 0.008, Δφ ≈ 0.0076.
    assert_no_failures(250);
}

/// A live-evaluated HAM agent's glance: the housing's shape cast met a flat GJK simplex there
/// and parry3d failed an assertion (`denom != 0.0`).
#[test]
fn the_pose_of_a_degenerate_shape_cast_glances() {
    let cylinder = object_index("cylinder").unwrap();
    let pose = SensorPose::new(-0.678_524_26, 0.868_479_3).unwrap();
    for sim in simulators() {
        let glance = sim.glance(cylinder, pose, 0).unwrap();
        assert_eq!(glance.event, Event::Tactile, "{:?}", sim.sensor());
    }
}

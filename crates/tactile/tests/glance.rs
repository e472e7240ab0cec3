//! Imprints and events of single glances: the edge images as a line with the patch model and
//! as at most two blobs with the point model, which images two contact points and a rim on a
//! board as on the plane, flat and curved stimuli image symmetrically, and the controller
//! reports each event where it should.

use tactile::{
    ControllerConfig, Error, Event, Glance, Model, PHI_MAX, SensorConfig, SensorPose, Simulator,
    object_index,
};

const N: usize = 16;

fn simulator(model: Model, noise: bool) -> Simulator {
    let sensor = SensorConfig {
        model,
        ..if noise {
            SensorConfig::default()
        } else {
            SensorConfig {
                noise: 0.0,
                quantise: false,
                ..SensorConfig::default()
            }
        }
    };
    Simulator::new(sensor, ControllerConfig::default()).unwrap()
}

fn glance(sim: &Simulator, object: &str, x: f32, phi: f32) -> Glance {
    let pose = SensorPose::new(x, phi).unwrap();
    sim.glance(object_index(object).unwrap(), pose, 11).unwrap()
}

/// Taxels reading at least a quarter of the peak: well above the noise (a few levels of
/// 4096) and the foam's far tail.
fn active(g: &Glance) -> Vec<bool> {
    let peak = g.pressure.iter().copied().fold(0.0, f32::max);
    g.pressure.iter().map(|&p| p >= 0.25 * peak).collect()
}

fn active_columns(active: &[bool]) -> Vec<usize> {
    (0..N)
        .filter(|&c| (0..N).any(|r| active[r * N + c]))
        .collect()
}

/// Number of 4-connected groups of active taxels.
fn blobs(active: &[bool]) -> usize {
    let mut seen = vec![false; N * N];
    let mut count = 0;
    for start in 0..N * N {
        if !active[start] || seen[start] {
            continue;
        }
        count += 1;
        let mut stack = vec![start];
        seen[start] = true;
        while let Some(k) = stack.pop() {
            let (r, c) = (k / N, k % N);
            let neighbours = [
                (r > 0).then(|| k - N),
                (r + 1 < N).then(|| k + N),
                (c > 0).then(|| k - 1),
                (c + 1 < N).then(|| k + 1),
            ];
            for j in neighbours.into_iter().flatten() {
                if active[j] && !seen[j] {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    count
}

fn mirrored_x(g: &Glance) -> Vec<f32> {
    (0..N * N)
        .map(|k| g.pressure[(k / N) * N + (N - 1 - k % N)])
        .collect()
}

fn mirrored_y(g: &Glance) -> Vec<f32> {
    (0..N * N)
        .map(|k| g.pressure[(N - 1 - k / N) * N + k % N])
        .collect()
}

fn assert_close(a: &[f32], b: &[f32]) {
    for (k, (x, y)) in a.iter().zip(b).enumerate() {
        assert!((x - y).abs() < 1e-4, "taxel {k}: {x} vs {y}");
    }
}

#[test]
fn patch_model_images_a_level_edge_as_a_line() {
    let g = glance(&simulator(Model::Patch, true), "edge", 0.0, 0.0);
    assert_eq!(g.event, Event::Tactile);
    let active = active(&g);
    let columns = active_columns(&active);
    // The edge runs along y between the two centre columns: a full-length line, two taxels
    // wide, and nothing else.
    assert_eq!(columns, vec![7, 8], "{:?}", g.pressure);
    for c in columns {
        assert!((0..N).filter(|&r| active[r * N + c]).count() >= 8);
    }
    assert_eq!(blobs(&active), 1);
}

#[test]
fn patch_model_moves_the_line_with_the_pose() {
    // At x = 0.5 the edge lies 10 mm (two pitches) left of the pad's centre.
    let g = glance(&simulator(Model::Patch, true), "edge", 0.5, 0.0);
    let active = active(&g);
    let columns = active_columns(&active);
    assert!(columns.len() <= 3 && columns.contains(&5), "{columns:?}");
    assert!((0..N).filter(|&r| active[r * N + 5]).count() >= 8);
}

#[test]
fn point_model_images_a_level_edge_as_at_most_two_blobs() {
    let g = glance(&simulator(Model::Point, true), "edge", 0.0, 0.0);
    assert_eq!(g.event, Event::Tactile);
    let active = active(&g);
    let count = blobs(&active);
    assert!((1..=2).contains(&count), "{count} blobs");
    // No line: no column is active along half its length.
    for c in 0..N {
        assert!((0..N).filter(|&r| active[r * N + c]).count() < 8);
    }
}

/// The thesis' simulator reports two contact points at a time, and so does the point model:
/// a level pad on the plane, whose manifold holds the pad's four corners, images two of them.
#[test]
fn point_model_images_at_most_two_contact_points() {
    let sim = simulator(Model::Point, false);
    assert_eq!(blobs(&active(&glance(&sim, "flat", 0.3, 0.0))), 2);
    for object in ["flat", "edge", "cylinder", "groove"] {
        for (x, phi) in [(0.0, 0.0), (-0.6, 0.4), (0.7, -0.9), (1.0, PHI_MAX)] {
            let count = blobs(&active(&glance(&sim, object, x, phi)));
            assert!(count <= 2, "{object} at ({x}, {phi}): {count} blobs");
        }
    }
}

/// Where a tilted pad's rim meets the board beside a feature, the point model images what it
/// images on the plane: every board is the same face, whatever stands on it.
#[test]
fn a_rim_on_the_board_images_as_on_the_plane() {
    let sim = simulator(Model::Point, false);
    let on_plane = glance(&sim, "flat", -0.8, -PHI_MAX);
    assert_eq!(on_plane.event, Event::Tactile);
    for object in ["edge", "cylinder"] {
        let g = glance(&sim, object, -0.8, -PHI_MAX);
        assert_eq!(g.event, Event::Tactile);
        let gap = g
            .pressure
            .iter()
            .zip(&on_plane.pressure)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f32::max);
        // A tenth of a converter level: the rounding of heights 40 mm apart.
        assert!(gap < 2.5e-5, "{object}: {gap}");
    }
}

#[test]
fn flat_level_glance_presses_the_whole_pad_symmetrically() {
    let g = glance(&simulator(Model::Patch, false), "flat", 0.3, 0.0);
    assert_eq!(g.event, Event::Tactile);
    assert!(active(&g).iter().all(|&a| a));
    assert_close(&g.pressure, &mirrored_x(&g));
    assert_close(&g.pressure, &mirrored_y(&g));
    // Inside the pad the foam spreads a uniform load to a uniform reading.
    let centre = g.pressure[8 * N + 8];
    assert!((centre - g.pressure[4 * N + 11]).abs() < 1e-6);
    assert!(
        g.pressure[0] < centre,
        "corners lose load past the pad's edge"
    );
}

#[test]
fn curved_level_glances_image_symmetrically() {
    let sim = simulator(Model::Patch, false);
    let cylinder = glance(&sim, "cylinder", 0.0, 0.0);
    assert_close(&cylinder.pressure, &mirrored_x(&cylinder));
    assert_close(&cylinder.pressure, &mirrored_y(&cylinder));
    assert_eq!(active_columns(&active(&cylinder)), vec![7, 8]);
    // The groove is met by its two lands, either side of its channel (taxels at ±12.5 mm).
    let groove = glance(&sim, "groove", 0.0, 0.0);
    assert_close(&groove.pressure, &mirrored_x(&groove));
    assert_close(&groove.pressure, &mirrored_y(&groove));
    let columns = active_columns(&active(&groove));
    assert_eq!(columns, vec![5, 10]);
}

#[test]
fn tilting_the_pad_mirrors_the_imprint() {
    let sim = simulator(Model::Patch, false);
    for object in ["flat", "edge", "cylinder", "groove"] {
        let left = glance(&sim, object, 0.0, -0.4);
        let right = glance(&sim, object, 0.0, 0.4);
        assert_eq!(left.event, right.event, "{object}");
        assert_close(&left.pressure, &mirrored_x(&right));
    }
}

#[test]
fn normal_contact_is_a_tactile_event_just_past_the_threshold() {
    let sim = simulator(Model::Patch, false);
    let g = glance(&sim, "cylinder", -0.5, 0.2);
    assert_eq!(g.event, Event::Tactile);
    let peak = g.pressure.iter().copied().fold(0.0, f32::max);
    let threshold = sim.controller().threshold;
    // A slow descent stops within one step's worth of pressure above the threshold.
    assert!(peak >= threshold && peak < threshold + 2.0 * sim.controller().step);
    assert!(g.depth > 0.0 && g.depth < 0.2);
}

#[test]
fn free_descent_ends_without_contact() {
    // A level glance whose stroke ends 10 mm above the plane never reaches it.
    let controller = ControllerConfig {
        stroke_end: 10.0,
        ..ControllerConfig::default()
    };
    for model in Model::ALL {
        let sensor = SensorConfig {
            model,
            ..SensorConfig::default()
        };
        let sim = Simulator::new(sensor, controller.clone()).unwrap();
        let g = glance(&sim, "flat", 0.0, 0.0);
        assert_eq!(g.event, Event::NoContact, "{model:?}");
        assert_eq!(g.depth, 0.0);
        assert!(g.pressure.iter().all(|&p| p < 0.01));
    }
}

#[test]
fn a_threshold_too_high_for_a_broad_contact_trips_the_force_limit() {
    // A full-pad contact carries 256 taxels' load: at half of full scale each, far beyond the
    // force limit, which stops the glance first.
    let sensor = SensorConfig::default();
    let controller = ControllerConfig {
        threshold: 0.5,
        ..ControllerConfig::default()
    };
    let sim = Simulator::new(sensor, controller).unwrap();
    let g = glance(&sim, "flat", 0.0, 0.0);
    assert_eq!(g.event, Event::OverForce);
    assert!(!g.event.is_success());
    // A line contact under one column of taxels (x = 2.5 mm / 40 mm) reaches the same
    // threshold under the limit.
    assert_eq!(glance(&sim, "edge", 0.0625, 0.0).event, Event::Tactile);
}

#[test]
fn steep_tilt_onto_a_plane_touches_with_the_housing_first() {
    let sim = simulator(Model::Patch, false);
    assert_eq!(glance(&sim, "flat", 0.0, PHI_MAX).event, Event::Deviation);
    assert_eq!(
        glance(&sim, "flat", 0.0, 0.25 * PHI_MAX).event,
        Event::Tactile
    );
}

#[test]
fn bad_input_is_an_error() {
    let sim = Simulator::default();
    assert!(matches!(
        SensorPose::new(1.5, 0.0),
        Err(Error::PoseOutOfRange { what: "x", .. })
    ));
    assert!(matches!(
        SensorPose::new(0.0, f32::NAN),
        Err(Error::PoseOutOfRange { what: "phi", .. })
    ));
    let unchecked = SensorPose { x: 0.0, phi: 2.0 };
    assert!(matches!(
        sim.glance(0, unchecked, 0),
        Err(Error::PoseOutOfRange { .. })
    ));
    let pose = SensorPose::new(0.0, 0.0).unwrap();
    assert!(matches!(
        sim.glance(4, pose, 0),
        Err(Error::ObjectIndex { index: 4, count: 4 })
    ));
    let sensor = SensorConfig {
        pitch: -1.0,
        ..SensorConfig::default()
    };
    assert!(matches!(
        Simulator::new(sensor, ControllerConfig::default()),
        Err(Error::InvalidConfig(_))
    ));
}

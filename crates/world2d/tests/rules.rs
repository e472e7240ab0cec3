//! The action rules of §8.3.1: selection only inside the range, the absorbing home location,
//! the rope that keeps the selected location inside the range, rewards and episode ends.

use world2d::{
    Error, Frame, GOAL_RADIUS, Location, NoiseActions, RANGE_RADIUS, Scenario, Task, World,
    WorldConfig,
};

const HOME: usize = 0;
const TARGET: usize = 1;
const M1: usize = 2;
const ROTATE_POS: usize = 6;
const PLUS_AXIS1: usize = 7;
const MINUS_AXIS1: usize = 8;

fn world(scenario: Scenario, frame: Frame, task: [f32; 6]) -> World {
    let config = WorldConfig {
        scenario,
        frame,
        action_noise: 0.0,
        ..Default::default()
    };
    let mut w = World::new(config, 0).unwrap();
    w.reset_to(Task::from_array(task)).unwrap();
    w
}

#[test]
fn locations_outside_the_range_cannot_be_selected() {
    // Target at 11 units: outside; tool near O: inside.
    let mut w = world(
        Scenario::ExtensionOfReach,
        Frame::World,
        [11.0, 0.0, 0.0, -3.0, 3.0, 0.0],
    );
    w.step(TARGET).unwrap();
    assert_eq!(w.selected(), Location::Home);
    w.step(M1).unwrap();
    assert_eq!(w.selected(), Location::Tool(0));
}

#[test]
fn home_is_absorbing() {
    let mut w = world(
        Scenario::SingleObject,
        Frame::World,
        [5.0, 0.0, 0.0, -3.0, 3.0, 0.0],
    );
    let before = w.current_task();
    for a in [ROTATE_POS, PLUS_AXIS1, MINUS_AXIS1, 9, 10, 5] {
        w.step(a).unwrap();
    }
    assert_eq!(w.current_task(), before);
    assert_eq!(w.selected(), Location::Home);
    w.step(TARGET).unwrap();
    w.step(HOME).unwrap();
    w.step(PLUS_AXIS1).unwrap();
    assert_eq!(w.current_task(), before);
}

#[test]
fn the_selected_location_never_leaves_the_range() {
    let mut w = world(
        Scenario::SingleObject,
        Frame::World,
        [-6.0, -6.0, 0.0, 3.0, 2.0, 0.0],
    );
    w.step(M1).unwrap();
    for _ in 0..20 {
        w.step(PLUS_AXIS1).unwrap();
        assert!(w.location(Location::Tool(0)).length() <= RANGE_RADIUS + 0.02);
    }
    // It ends up pressed against the border, and the rest of the tool beyond it.
    assert!(w.location(Location::Tool(0)).length() > RANGE_RADIUS - 0.01);
    assert!(w.location(Location::Tool(2)).length() > RANGE_RADIUS);
}

#[test]
fn moving_the_target_into_the_goal_terminates_with_the_goal_reward() {
    let mut w = world(
        Scenario::SingleObject,
        Frame::World,
        [GOAL_RADIUS + 0.6, 0.0, 0.0, -5.0, 5.0, 0.0],
    );
    w.step(TARGET).unwrap();
    let step = w.step(MINUS_AXIS1).unwrap();
    assert!(step.terminated && !step.truncated);
    assert_eq!(step.reward, 10.0);
    assert!((w.target().position.x - (GOAL_RADIUS - 0.4)).abs() < 1e-3);
}

#[test]
fn the_first_contact_earns_the_contact_reward_once() {
    let config = WorldConfig {
        scenario: Scenario::SingleObject,
        frame: Frame::World,
        action_noise: 0.0,
        contact_reward: true,
        ..Default::default()
    };
    let mut w = World::new(config, 0).unwrap();
    // Target just right of the tool's handle end; push the tool right into it.
    let tool = Task::from_array([0.0, 0.0, 0.0, 0.0, 6.0, 0.0]).tool;
    let m1 = world2d::tool_points(&tool)[0];
    w.reset_to(Task::from_array([m1.x - 1.0, m1.y, 0.0, 0.0, 6.0, 0.0]))
        .unwrap();
    w.step(M1).unwrap();
    let first = w.step(MINUS_AXIS1).unwrap();
    assert!(first.first_contact);
    assert!((first.reward - 1.0).abs() < 1e-6);
    let second = w.step(MINUS_AXIS1).unwrap();
    assert!(!second.first_contact && second.reward == 0.0);
    assert!(w.contacted());
}

#[test]
fn episodes_are_truncated_at_the_step_limit() {
    let config = WorldConfig {
        max_steps: 5,
        action_noise: 0.0,
        ..Default::default()
    };
    let mut w = World::new(config, 1).unwrap();
    let flags: Vec<bool> = (0..5).map(|_| w.step(HOME).unwrap().truncated).collect();
    assert_eq!(flags, [false, false, false, false, true]);
}

#[test]
fn tool_centered_has_ten_actions_and_no_target_selection() {
    let config = WorldConfig {
        scenario: Scenario::ToolCentered,
        ..Default::default()
    };
    let mut w = World::new(config, 2).unwrap();
    assert_eq!(config.n_actions(), 10);
    assert!(matches!(
        w.step(10),
        Err(Error::InvalidAction {
            action: 10,
            n_actions: 10
        })
    ));
    for a in 0..4 {
        w.step(a).unwrap();
        assert_ne!(w.selected(), Location::Target);
    }
}

#[test]
fn action_noise_replaces_actions_at_its_rate() {
    let config = WorldConfig {
        action_noise: 0.1,
        ..Default::default()
    };
    let mut w = World::new(config, 5).unwrap();
    let n = 4000;
    let replaced = (0..n)
        .filter(|_| {
            let s = w.step(HOME).unwrap();
            if s.truncated {
                w.reset();
            }
            s.executed_action != HOME
        })
        .count();
    // A replacement draws uniformly from 11 actions, so 10/11 of them differ.
    let rate = replaced as f64 / n as f64;
    assert!((rate - 0.1 * 10.0 / 11.0).abs() < 0.02, "{rate}");
}

#[test]
fn the_action_mask_lists_the_actions_that_can_change_the_state() {
    let mut w = world(
        Scenario::ExtensionOfReach,
        Frame::World,
        [11.0, 0.0, 0.0, -3.0, 3.0, 0.0],
    );
    // Home selected, target out of reach: only the three tool locations.
    let mask = w.action_mask();
    assert_eq!(
        mask,
        [
            false, false, true, true, true, false, false, false, false, false, false
        ]
    );
    w.step(M1).unwrap();
    let mask = w.action_mask();
    assert_eq!(&mask[..5], &[true, false, false, true, true]);
    assert!(mask[5..].iter().all(|&m| m));
    // A selected target can be moved but not rotated.
    let mut w = world(
        Scenario::SingleObject,
        Frame::World,
        [5.0, 0.0, 0.0, -3.0, 3.0, 0.0],
    );
    w.step(TARGET).unwrap();
    let mask = w.action_mask();
    assert!(!mask[5] && !mask[6] && mask[7..].iter().all(|&m| m));
    // Tool-Centered: ten actions, the eleventh entry is never valid.
    let config = WorldConfig {
        scenario: Scenario::ToolCentered,
        ..Default::default()
    };
    assert!(!World::new(config, 0).unwrap().action_mask()[10]);
}

#[test]
fn valid_action_noise_executes_only_actions_of_the_mask() {
    let config = WorldConfig {
        action_noise: 1.0,
        noise_actions: NoiseActions::Valid,
        ..Default::default()
    };
    let mut w = World::new(config, 9).unwrap();
    for _ in 0..2000 {
        let mask = w.action_mask();
        let s = w.step(HOME).unwrap();
        if mask.iter().any(|&m| m) {
            assert!(mask[s.executed_action], "{} not in A(s)", s.executed_action);
        }
        if s.terminated || s.truncated {
            w.reset();
        }
    }
}

#[test]
fn outside_max_bounds_the_extension_of_reach_targets() {
    let config = WorldConfig {
        outside_max: 10.75,
        ..Default::default()
    };
    let mut w = World::new(config, 3).unwrap();
    for _ in 0..300 {
        let r = w.target().position.length();
        assert!((10.5..=10.75).contains(&r), "{r}");
        w.reset();
    }
    for bad in [10.5, 14.6, f32::NAN] {
        let config = WorldConfig {
            outside_max: bad,
            ..Default::default()
        };
        assert!(matches!(config.validate(), Err(Error::InvalidConfig(_))));
    }
}

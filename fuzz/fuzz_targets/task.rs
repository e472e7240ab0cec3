//! Task parsing (`reset(options={"task": ...})`): any six reals are a task a world starts
//! from and steps through every action, or an `InvalidTask` error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use world2d::{Scenario, Task, World, WorldConfig};

fuzz_target!(|bytes: &[u8]| {
    let Some((&choice, rest)) = bytes.split_first() else {
        return;
    };
    let values: Vec<f64> = rest
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let Ok(task) = Task::from_reals(&values) else {
        return;
    };
    let scenario = [
        Scenario::SingleObject,
        Scenario::ExtensionOfReach,
        Scenario::ToolCentered,
    ][usize::from(choice % 3)];
    let config = WorldConfig {
        scenario,
        action_noise: 0.0,
        ..WorldConfig::default()
    };
    let mut world = World::new(config, u64::from(choice)).unwrap();
    if world.reset_to(task).is_err() {
        return;
    }
    // Every action from every picking location: select one, then each manipulation.
    let n = config.n_actions();
    let selections = if scenario == Scenario::ToolCentered {
        1..4
    } else {
        1..5
    };
    for select in selections {
        for action in 0..n {
            world.step(select).expect("a valid action steps");
            match world.step(action) {
                Ok(_) | Err(world2d::Error::NonFinite) => {}
                Err(e) => panic!("action {action} failed: {e}"),
            }
        }
    }
});

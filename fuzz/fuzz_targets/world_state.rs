//! The decoding behind pickling a world or a batch (`__setstate__` bytes): any bytes are a
//! world that steps, observes and renders like a fresh one, or an `InvalidState` error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use world2d::{AGENT_SIZE, Batch, BatchBuffers, DISTANCE_DIM, World, state};

fuzz_target!(|bytes: &[u8]| {
    if let Ok(world) = state::decode::<World>(bytes, 1, "world") {
        let mut pixels = vec![0; AGENT_SIZE * AGENT_SIZE];
        for action in 0..world.config().n_actions() {
            let mut world = world.clone();
            world
                .step(action)
                .expect("a valid action steps a decoded world");
            let _ = world.distances();
            let _ = world.action_mask();
            world
                .render_agent(&mut pixels)
                .expect("a decoded world renders");
        }
    }
    if let Ok(mut batch) = state::decode::<Batch>(bytes, 1, "batch") {
        let n = batch.len();
        let mut distances = vec![0.0; n * DISTANCE_DIM];
        let (mut rewards, mut executed) = (vec![0.0; n], vec![0; n]);
        let (mut terminated, mut truncated, mut contact) =
            (vec![false; n], vec![false; n], vec![false; n]);
        let actions: Vec<u32> = (0..n as u32).map(|i| i % 10).collect();
        batch
            .step(
                &actions,
                BatchBuffers {
                    distances: &mut distances,
                    images: None,
                    rewards: &mut rewards,
                    terminated: &mut terminated,
                    truncated: &mut truncated,
                    executed: &mut executed,
                    first_contact: &mut contact,
                },
            )
            .expect("a decoded batch steps");
    }
});

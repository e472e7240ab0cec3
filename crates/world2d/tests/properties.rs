//! No action sequence produces a non-finite state or observation.

use proptest::prelude::*;
use world2d::{Frame, Scenario, World, WorldConfig};

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn any_action_sequence_keeps_the_state_finite(
        seed in any::<u64>(),
        scenario in prop::sample::select(Scenario::ALL.to_vec()),
        frame in prop::sample::select(Frame::ALL.to_vec()),
        actions in prop::collection::vec(0usize..11, 1..120),
    ) {
        let config = WorldConfig { scenario, frame, ..Default::default() };
        let mut world = World::new(config, seed).unwrap();
        for a in actions {
            let a = a % config.n_actions();
            let step = world.step(a).unwrap();
            prop_assert!(step.reward.is_finite());
            prop_assert!(world.distances().iter().all(|d| d.is_finite()));
            let t = world.current_task();
            prop_assert!(t.to_array().iter().all(|v| v.is_finite()));
            if step.terminated || step.truncated {
                world.reset();
            }
        }
    }
}

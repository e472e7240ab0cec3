//! Same seed and actions ⇒ bitwise-identical trajectories, whatever the rayon thread count.

use world2d::{Batch, BatchBuffers, DISTANCE_DIM, Frame, Scenario, World, WorldConfig};

fn config() -> WorldConfig {
    WorldConfig {
        scenario: Scenario::SingleObject,
        frame: Frame::TargetToolGoal,
        ..Default::default()
    }
}

/// Bits of every observation, reward and flag of a scripted-random single-world run.
fn trajectory(seed: u64) -> Vec<u32> {
    let mut world = World::new(config(), seed).unwrap();
    let mut bits = Vec::new();
    let mut a = seed;
    for _ in 0..1500 {
        a = a
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let step = world.step((a >> 33) as usize % 11).unwrap();
        bits.extend(world.distances().map(f32::to_bits));
        bits.extend([
            step.reward.to_bits(),
            step.executed_action as u32,
            u32::from(step.terminated),
        ]);
        if step.terminated || step.truncated {
            world.reset();
        }
    }
    bits
}

#[test]
fn same_seed_gives_identical_bits_and_other_seeds_differ() {
    assert_eq!(trajectory(3), trajectory(3));
    assert_ne!(trajectory(3), trajectory(4));
}

#[test]
fn a_cloned_world_has_the_same_future() {
    let mut world = World::new(config(), 11).unwrap();
    for a in [2, 7, 7, 5, 9] {
        world.step(a).unwrap();
    }
    let mut copy = world.clone();
    for a in [1, 8, 8, 6, 3, 10] {
        let (s1, s2) = (world.step(a).unwrap(), copy.step(a).unwrap());
        assert_eq!(s1, s2);
        assert_eq!(
            world.distances().map(f32::to_bits),
            copy.distances().map(f32::to_bits)
        );
    }
}

fn batch_run(threads: usize) -> Vec<u32> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        // Enough worlds that a two-thread pool splits the batch into runs (at least 64 each).
        let n = 200;
        let mut batch = Batch::new(config(), n, 99).unwrap();
        let mut distances = vec![0.0; n * DISTANCE_DIM];
        let mut images = vec![0u8; n * 84 * 84];
        let (mut rewards, mut term, mut trunc) = (vec![0.0; n], vec![false; n], vec![false; n]);
        let (mut executed, mut contact) = (vec![0u32; n], vec![false; n]);
        let mut bits = Vec::new();
        for t in 0..250u32 {
            let actions: Vec<u32> = (0..n as u32).map(|i| (i * 7 + t * 3) % 11).collect();
            batch
                .step(
                    &actions,
                    BatchBuffers {
                        distances: &mut distances,
                        images: (t % 50 == 0).then_some(&mut images[..]),
                        rewards: &mut rewards,
                        terminated: &mut term,
                        truncated: &mut trunc,
                        executed: &mut executed,
                        first_contact: &mut contact,
                    },
                )
                .unwrap();
            bits.extend(distances.iter().map(|d| d.to_bits()));
            bits.extend(rewards.iter().map(|r| r.to_bits()));
            bits.extend(
                term.iter()
                    .chain(&trunc)
                    .chain(&contact)
                    .map(|&b| u32::from(b)),
            );
            bits.extend(&executed);
            if t % 50 == 0 {
                bits.extend(images.iter().map(|&p| u32::from(p)));
            }
        }
        bits
    })
}

#[test]
fn batch_results_do_not_depend_on_the_thread_count() {
    assert_eq!(batch_run(1), batch_run(2));
}

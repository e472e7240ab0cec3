//! World throughput: single-world steps with the distance sensor, agent-image renders, and
//! batches of 64 and 1024 worlds on one and two threads.

use std::time::{Duration, Instant};

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use scaffolding::world2d::{
    AGENT_SIZE, Batch, BatchBuffers, DISTANCE_DIM, Frame, Scenario, World, WorldConfig,
};

const STEPS: u64 = 1000;

fn config() -> WorldConfig {
    WorldConfig {
        scenario: Scenario::ExtensionOfReach,
        frame: Frame::TargetToolGoal,
        ..Default::default()
    }
}

/// Random-policy steps of one world, resetting at episode ends, reading the distance sensor.
fn single_world(c: &mut Criterion) {
    let mut group = c.benchmark_group("world");
    group.throughput(Throughput::Elements(STEPS));
    group.bench_function("steps_distance_sensor", |b| {
        let mut world = World::new(config(), 0).unwrap();
        let mut policy = Pcg64Mcg::seed_from_u64(1);
        b.iter(|| {
            let mut sum = 0.0f32;
            for _ in 0..STEPS {
                let step = world.step(policy.random_range(0..11)).unwrap();
                sum += world.distances()[0];
                if step.terminated || step.truncated {
                    world.reset();
                }
            }
            sum
        });
    });
    group.throughput(Throughput::Elements(1));
    group.bench_function("render_agent_image", |b| {
        let mut world = World::new(config(), 0).unwrap();
        let mut image = vec![0u8; AGENT_SIZE * AGENT_SIZE];
        b.iter(|| world.render_agent(&mut image).unwrap());
    });
    group.finish();
}

/// Batches of 64 and 1024 worlds stepped together, on pools of one and two threads, replaying
/// one random action sequence; prints the two-thread rate over the one-thread rate of each size
/// (from the same timings criterion reports).
fn batch(c: &mut Criterion) {
    const STEPS_PER_SAMPLE: usize = 8192;
    for n in [64, 1024] {
        let rounds = STEPS_PER_SAMPLE / n;
        let mut policy = Pcg64Mcg::seed_from_u64(2);
        let actions: Vec<u32> = (0..n * rounds)
            .map(|_| policy.random_range(0..11u32))
            .collect();
        let mut group = c.benchmark_group(format!("batch{n}"));
        group.throughput(Throughput::Elements((n * rounds) as u64));
        // Seconds per sample on one and on two threads, over every sample timed.
        let mut per_sample = [None; 2];
        for (threads, per_sample) in [1, 2].into_iter().zip(&mut per_sample) {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut batch = Batch::new(config(), n, 0).unwrap();
            let mut distances = vec![0.0; n * DISTANCE_DIM];
            let (mut rewards, mut terminated, mut truncated) =
                (vec![0.0; n], vec![false; n], vec![false; n]);
            let (mut executed, mut contact) = (vec![0u32; n], vec![false; n]);
            let (mut total, mut samples) = (Duration::ZERO, 0u64);
            group.bench_function(format!("steps_{threads}_threads"), |b| {
                b.iter_custom(|iters| {
                    let start = Instant::now();
                    pool.install(|| {
                        for _ in 0..iters {
                            for round in actions.chunks(n) {
                                let out = BatchBuffers {
                                    distances: &mut distances,
                                    images: None,
                                    rewards: &mut rewards,
                                    terminated: &mut terminated,
                                    truncated: &mut truncated,
                                    executed: &mut executed,
                                    first_contact: &mut contact,
                                };
                                batch.step(round, out).unwrap();
                            }
                        }
                    });
                    let elapsed = start.elapsed();
                    total += elapsed;
                    samples += iters;
                    elapsed
                });
            });
            *per_sample = (samples > 0).then(|| total.as_secs_f64() / samples as f64);
        }
        group.finish();
        if let [Some(one), Some(two)] = per_sample {
            println!("batch{n}: 2-thread rate / 1-thread rate = {:.2}", one / two);
        }
    }
}

criterion_group!(benches, single_world, batch);
criterion_main!(benches);

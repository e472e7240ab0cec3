//! World throughput: single-world steps with the distance sensor, agent-image renders, and
//! batches of 64 and 1024 worlds on one and two threads.

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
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

/// Batches of 64 and 1024 worlds stepped together, on pools of one and two threads.
fn batch(c: &mut Criterion) {
    const STEPS_PER_SAMPLE: usize = 8192;
    for n in [64, 1024] {
        let rounds = STEPS_PER_SAMPLE / n;
        let mut group = c.benchmark_group(format!("batch{n}"));
        group.throughput(Throughput::Elements((n * rounds) as u64));
        for threads in [1, 2] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut batch = Batch::new(config(), n, 0).unwrap();
            let mut policy = Pcg64Mcg::seed_from_u64(2);
            let mut distances = vec![0.0; n * DISTANCE_DIM];
            let (mut rewards, mut terminated, mut truncated) =
                (vec![0.0; n], vec![false; n], vec![false; n]);
            let (mut executed, mut contact) = (vec![0u32; n], vec![false; n]);
            group.bench_function(format!("steps_{threads}_threads"), |b| {
                b.iter_batched(
                    || {
                        (0..n * rounds)
                            .map(|_| policy.random_range(0..11u32))
                            .collect::<Vec<_>>()
                    },
                    |actions| {
                        pool.install(|| {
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
                        })
                    },
                    BatchSize::SmallInput,
                );
            });
        }
        group.finish();
    }
}

criterion_group!(benches, single_world, batch);
criterion_main!(benches);

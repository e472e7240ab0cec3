//! Tactile-simulator throughput: single glances per second on one core for both contact
//! models, the thesis' 41 × 41 grid of four objects (6724 glances) and the floating-sensor
//! grid (161 604 glances) on two threads.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use scaffolding::tactile::{
    ControllerConfig, Grid, Model, STIMULI, SensorConfig, SensorPose, Simulator,
};

const GLANCES: usize = 256;

fn simulator(sensor: SensorConfig, model: Model) -> Simulator {
    let sensor = SensorConfig { model, ..sensor };
    Simulator::new(sensor, ControllerConfig::default()).unwrap()
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap()
}

/// Glances over every object and a spread of poses, one after another on one core.
fn glances(c: &mut Criterion) {
    let mut group = c.benchmark_group("tactile_glance");
    group.throughput(Throughput::Elements(GLANCES as u64));
    let grid = Grid { nx: 8, nphi: 8 };
    for model in Model::ALL {
        let sim = simulator(SensorConfig::default(), model);
        group.bench_function(model.name(), |b| {
            b.iter(|| {
                let mut sum = 0.0f32;
                for k in 0..GLANCES {
                    let pose: SensorPose = grid.pose(k % grid.len());
                    let g = sim.glance(k % STIMULI.len(), pose, k as u64).unwrap();
                    sum += g.pressure[0];
                }
                sum
            });
        });
    }
    group.finish();
}

/// Whole datasets on a pool of two threads.
fn datasets(c: &mut Criterion) {
    let objects = [0, 1, 2, 3];
    let two = pool(2);
    let mut group = c.benchmark_group("tactile_dataset_2_threads");
    group.sample_size(10);
    group.throughput(Throughput::Elements((Grid::THESIS.len() * 4) as u64));
    for model in Model::ALL {
        let sim = simulator(SensorConfig::default(), model);
        group.bench_function(format!("grid_41x41_{}", model.name()), |b| {
            b.iter(|| two.install(|| sim.dataset(Grid::THESIS, &objects, 0).unwrap().len()));
        });
    }
    group.throughput(Throughput::Elements((Grid::FLOATING.len() * 4) as u64));
    let sim = simulator(SensorConfig::floating(), Model::Patch);
    group.bench_function("floating_201x201_patch", |b| {
        b.iter(|| two.install(|| sim.dataset(Grid::FLOATING, &objects, 0).unwrap().len()));
    });
    group.finish();
}

criterion_group!(benches, glances, datasets);
criterion_main!(benches);

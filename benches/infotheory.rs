//! Benchmarks of the action-ranking pipeline at the sizes of §9.1: K-Means with K = 1000 on
//! 50 000 × 11 sensor-like vectors, Voronoi assignment of 10⁶ points, mutual information from
//! 10⁵ transitions.
//!
//! `cargo bench --bench infotheory`. The K-Means benchmark runs a fixed number of Lloyd
//! iterations from fixed k-means++ centroids; its throughput counts point-iterations, so the
//! time per iteration is the reported time divided by [`ITERATIONS`].

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use infotheory::{
    Estimator, KMeansConfig, MiConfig, Voronoi, kmeans, kmeans_from_centroids, mutual_information,
};

/// Lloyd iterations per K-Means measurement.
const ITERATIONS: usize = 20;
const DIM: usize = 11;

/// SplitMix64: a tiny deterministic generator, so the data need no extra dependency.
struct SplitMix(u64);

impl SplitMix {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[lo, hi)`.
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A placement of target and tool, and the selected picking location.
#[derive(Clone, Copy)]
struct Placement {
    target: [f64; 2],
    tool: [f64; 2],
    angle: f64,
    selected: usize,
}

impl Placement {
    fn random(rng: &mut SplitMix) -> Self {
        Self {
            target: [rng.uniform(-14.5, 14.5), rng.uniform(-14.5, 14.5)],
            tool: [rng.uniform(-13.0, 13.0), rng.uniform(-13.0, 13.0)],
            angle: rng.uniform(-std::f64::consts::PI, std::f64::consts::PI),
            selected: (rng.next_u64() % 5) as usize,
        }
    }

    /// Sensor-like vector: distances of three tool picking locations to the target and to
    /// the origin, clipped to [0, 30], then a one-hot of the selected location.
    fn sensor(&self, out: &mut Vec<f32>) {
        let (sin, cos) = self.angle.sin_cos();
        let picks = [[-1.5, 0.0], [0.0, 0.0], [0.0, 3.0]].map(|[x, y]| {
            [
                self.tool[0] + cos * x - sin * y,
                self.tool[1] + sin * x + cos * y,
            ]
        });
        let t = self.target;
        for p in picks {
            out.push(((p[0] - t[0]).hypot(p[1] - t[1])).min(30.0) as f32);
        }
        for p in picks {
            out.push((p[0].hypot(p[1])).min(30.0) as f32);
        }
        out.extend((0..5).map(|i| f32::from(u8::from(i == self.selected))));
    }
}

fn sensor_points(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = SplitMix(seed);
    let mut out = Vec::with_capacity(n * DIM);
    for _ in 0..n {
        Placement::random(&mut rng).sensor(&mut out);
    }
    out
}

/// A random walk: small moves of target or tool, occasional changes of the selection.
fn sensor_walk(n: usize, seed: u64) -> Vec<f32> {
    let mut rng = SplitMix(seed);
    let mut place = Placement::random(&mut rng);
    let mut out = Vec::with_capacity(n * DIM);
    for _ in 0..n {
        match rng.next_u64() % 11 {
            0..=4 => place.selected = (rng.next_u64() % 5) as usize,
            5 => place.angle += std::f64::consts::FRAC_PI_4,
            6 => place.angle -= std::f64::consts::FRAC_PI_4,
            _ => {
                let (dx, dy) = (rng.uniform(-1.0, 1.0), rng.uniform(-1.0, 1.0));
                let moved = if place.selected == 1 {
                    &mut place.target
                } else {
                    &mut place.tool
                };
                moved[0] = (moved[0] + dx).clamp(-14.5, 14.5);
                moved[1] = (moved[1] + dy).clamp(-14.5, 14.5);
            }
        }
        place.sensor(&mut out);
    }
    out
}

fn bench_kmeans(c: &mut Criterion) {
    let points = sensor_points(50_000, 1);
    let config = KMeansConfig {
        k: 1000,
        max_iterations: ITERATIONS,
        tolerance: 0.0,
        seed: 0,
    };
    let seeding = KMeansConfig {
        max_iterations: 0,
        ..config.clone()
    };
    let init = kmeans(&points, DIM, &seeding).unwrap().centroids().to_vec();
    let mut group = c.benchmark_group("kmeans");
    group.sample_size(10);
    group.throughput(Throughput::Elements((50_000 * ITERATIONS) as u64));
    group.bench_function("lloyd_20_iterations_k1000_50000x11", |b| {
        b.iter(|| kmeans_from_centroids(black_box(&points), DIM, init.clone(), &config).unwrap())
    });
    group.finish();
}

fn bench_voronoi(c: &mut Criterion) {
    let sample = sensor_points(50_000, 2);
    let config = KMeansConfig {
        k: 1000,
        max_iterations: 30,
        ..KMeansConfig::default()
    };
    let cells: Voronoi = kmeans(&sample, DIM, &config).unwrap().voronoi();
    let scattered = sensor_points(1_000_000, 3);
    let walk = sensor_walk(1_000_000, 4);
    let mut group = c.benchmark_group("voronoi");
    group.sample_size(10);
    group.throughput(Throughput::Elements(1_000_000));
    group.bench_function("assign_1e6_scattered_k1000", |b| {
        b.iter(|| cells.assign(black_box(&scattered)).unwrap())
    });
    group.bench_function("assign_walk_1e6_k1000", |b| {
        b.iter(|| cells.assign_walk(black_box(&walk)).unwrap())
    });
    group.finish();
}

fn bench_mutual_information(c: &mut Criterion) {
    // 10⁵ transitions over 1000 cells and 11 actions, the next cell depending partly on the
    // action, like a random walk over a tessellation.
    let mut rng = SplitMix(5);
    let n = 100_000;
    let states: Vec<u32> = (0..n).map(|_| (rng.next_u64() % 1000) as u32).collect();
    let actions: Vec<u32> = (0..n).map(|_| (rng.next_u64() % 11) as u32).collect();
    let next: Vec<u32> = states
        .iter()
        .zip(&actions)
        .map(|(&s, &a)| (s + a * (rng.next_u64() % 3) as u32) % 1000)
        .collect();
    let mut group = c.benchmark_group("mutual_information");
    group.throughput(Throughput::Elements(n as u64));
    for estimator in [
        Estimator::PlugIn,
        Estimator::MillerMadow,
        Estimator::Jackknife,
    ] {
        let config = MiConfig {
            estimator,
            ..MiConfig::default()
        };
        group.bench_with_input(
            BenchmarkId::new("1e5_transitions_k1000", estimator),
            &config,
            |b, config| {
                b.iter(|| {
                    mutual_information(black_box(&states), &actions, &next, 1000, 11, config)
                        .unwrap()
                })
            },
        );
    }
    group.finish();
}

criterion_group!(
    benches,
    bench_kmeans,
    bench_voronoi,
    bench_mutual_information
);
criterion_main!(benches);

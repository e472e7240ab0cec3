//! MCAP throughput: writing and reading glance datasets (two messages per glance, zstd chunks),
//! in glances per second. The pressure images are sparse Gaussian imprints with 12-bit
//! quantisation, like a tactile array's, each at its own position. The sizes of the file and of
//! its uncompressed chunks are printed, for MB/s.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use scaffolding::recording::{
    ChunkLimits, Glance, Provenance, Recording, RecordingWriter, TACTILE_SIDE, TACTILE_TAXELS,
};

const GLANCES: usize = 10_000;

fn glance(i: usize) -> Glance {
    let (cx, cy) = ((i as f32 * 0.37) % 16.0, (i as f32 * 0.113) % 16.0);
    let mut pressure = [0.0f32; TACTILE_TAXELS];
    for (t, p) in pressure.iter_mut().enumerate() {
        let (x, y) = ((t % TACTILE_SIDE) as f32, (t / TACTILE_SIDE) as f32);
        let v = (-((x - cx).powi(2) + (y - cy).powi(2)) / 6.0).exp();
        *p = (v * 4095.0).round() / 4095.0;
    }
    Glance {
        object: format!("object-{}", i % 4),
        x: (i % 41) as f32 / 20.0 - 1.0,
        phi: ((i / 41) % 41) as f32 / 40.0 * 0.6 - 0.3,
        event: "tactile".into(),
        depth: 0.5,
        pressure,
    }
}

fn write(path: &std::path::Path, glances: &[Glance]) {
    let provenance = Provenance {
        command: "bench".into(),
        seed: 0,
        ..Provenance::default()
    };
    let mut writer = RecordingWriter::create(path, &provenance, ChunkLimits::default()).unwrap();
    for g in glances {
        writer.write_glance(g).unwrap();
    }
    writer.finish().unwrap();
}

fn recording(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("recording-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("glances.mcap");
    let glances: Vec<Glance> = (0..GLANCES).map(glance).collect();
    write(&path, &glances);
    let file = std::fs::read(&path).unwrap();
    let summary = mcap::read::Summary::read(&file).unwrap().unwrap();
    let uncompressed: u64 = summary
        .chunk_indexes
        .iter()
        .map(|c| c.uncompressed_size)
        .sum();
    eprintln!(
        "{GLANCES} glances: {} bytes in the file ({:.0} per glance), {uncompressed} bytes of \
         uncompressed chunks ({:.0} per glance)",
        file.len(),
        file.len() as f64 / GLANCES as f64,
        uncompressed as f64 / GLANCES as f64
    );

    let mut group = c.benchmark_group("recording");
    group.sample_size(10);
    group.throughput(Throughput::Elements(GLANCES as u64));
    group.bench_function("write_glances", |b| b.iter(|| write(&path, &glances)));
    group.bench_function("read_glances", |b| {
        b.iter(|| Recording::open(&path).unwrap().glances().unwrap().len())
    });
    group.finish();
    std::fs::remove_dir_all(&dir).unwrap();
}

criterion_group!(benches, recording);
criterion_main!(benches);

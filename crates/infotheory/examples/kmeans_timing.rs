//! Times Lloyd's iterations from given initial centroids, for `benches/compare_kmeans.py`.
//!
//! ```text
//! cargo run --release -p infotheory --example kmeans_timing -- \
//!     POINTS.npy INIT.npy ITERATIONS [CENTROIDS_OUT.npy]
//! ```
//!
//! `POINTS.npy` is `n × d` float32, `INIT.npy` `k × d` float32. Runs `ITERATIONS` updates with
//! tolerance 0 and prints one JSON object: total and per-iteration seconds, iterations, final
//! inertia, thread count. The final centroids go to `CENTROIDS_OUT.npy` (flat) if given.

use std::time::Instant;

use infotheory::{KMeansConfig, kmeans_from_centroids};

fn read_matrix(path: &str) -> Result<(Vec<f32>, usize), Box<dyn std::error::Error>> {
    let file = npyz::NpyFile::new(std::io::BufReader::new(std::fs::File::open(path)?))?;
    let shape = file.shape().to_vec();
    if shape.len() != 2 {
        return Err(format!("{path}: expected a 2-d array, got shape {shape:?}").into());
    }
    Ok((file.into_vec::<f32>()?, shape[1] as usize))
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 3 {
        return Err(
            "usage: kmeans_timing POINTS.npy INIT.npy ITERATIONS [CENTROIDS_OUT.npy]".into(),
        );
    }
    let (points, dim) = read_matrix(&args[0])?;
    let (init, init_dim) = read_matrix(&args[1])?;
    if init_dim != dim {
        return Err(format!("INIT has dimension {init_dim}, POINTS {dim}").into());
    }
    let config = KMeansConfig {
        k: init.len() / dim,
        max_iterations: args[2].parse()?,
        tolerance: 0.0,
        seed: 0,
    };
    let start = Instant::now();
    let fit = kmeans_from_centroids(&points, dim, init, &config)?;
    let seconds = start.elapsed().as_secs_f64();
    if let Some(out) = args.get(3) {
        npyz::to_file_1d(out, fit.centroids().iter().copied())?;
    }
    let report = serde_json::json!({
        "seconds": seconds,
        "iterations": fit.iterations(),
        "seconds_per_iteration": seconds / fit.iterations().max(1) as f64,
        "inertia": fit.inertia(),
        "threads": rayon::current_num_threads(),
    });
    println!("{report}");
    Ok(())
}

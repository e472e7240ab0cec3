//! The Rust policy runtime against PyTorch on the same weights (feature `torch`): Q-values and
//! greedy actions on 10 000 world observations, and the action sequences of 1 000 greedy
//! episodes from the same seed. `py/tests/policy_reference.py` exports the policy and writes
//! PyTorch's results; it runs on `$PYTHON` (default `python3`), which needs torch, safetensors
//! and the `scaffolding` package.

use std::path::Path;
use std::process::Command;

use scaffolding::evaluation::{evaluate, record_evaluation};
use scaffolding::recording::{ChunkLimits, Provenance, Recording, RecordingWriter};
use scaffolding::torch_policy::Policy;
use scaffolding::world2d::AGENT_SIZE;

const SEED: u64 = 7;
const EPISODES: usize = 1000;

fn read_npy<T: npyz::Deserialize>(path: &Path) -> Vec<T> {
    let bytes = std::fs::read(path).unwrap();
    npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap()
}

/// Runs the reference script with `args` into a fresh directory.
fn reference(args: &[&str]) -> tempfile::TempDir {
    let out = tempfile::tempdir().unwrap();
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("py/tests/policy_reference.py");
    let status = Command::new(&python)
        .arg(&script)
        .arg(out.path())
        .args(args)
        .status()
        .unwrap_or_else(|e| panic!("cannot run {python}: {e}"));
    assert!(status.success(), "{} failed: {status}", script.display());
    out
}

#[test]
fn rust_and_pytorch_agree_on_q_values_actions_and_episodes() {
    let out = reference(&[
        "--seed",
        &SEED.to_string(),
        "--episodes",
        &EPISODES.to_string(),
    ]);
    let dir = out.path();
    let policy = Policy::load(dir).unwrap();
    let n = policy.card().n_actions;

    let observations: Vec<f32> = read_npy(&dir.join("observations.npy"));
    let masks: Vec<bool> = read_npy(&dir.join("masks.npy"));
    let expected_q: Vec<f32> = read_npy(&dir.join("q.npy"));
    let expected_greedy: Vec<i64> = read_npy(&dir.join("greedy.npy"));
    assert_eq!(observations.len(), 10_000 * 11);
    let q = policy.q_values(&observations);
    assert_eq!(q.len(), expected_q.len());
    let worst = q
        .iter()
        .zip(&expected_q)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1e-6))
        .fold(0.0f32, f32::max);
    assert!(worst <= 1e-5, "largest relative Q-value difference {worst}");
    let greedy = policy.greedy(&observations, &masks);
    let differ = greedy
        .iter()
        .zip(&expected_greedy)
        .filter(|(a, b)| i64::from(**a) != **b)
        .count();
    assert_eq!(
        differ,
        0,
        "{differ} of {} greedy actions differ",
        greedy.len()
    );
    // The sample is not degenerate: several actions are chosen.
    let mut chosen = vec![false; n];
    greedy.iter().for_each(|&a| chosen[a as usize] = true);
    assert!(chosen.iter().filter(|&&c| c).count() >= 3, "{chosen:?}");

    let python: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("evaluation.json")).unwrap())
            .unwrap();
    let rust = evaluate(&policy, policy.card().world, EPISODES, SEED).unwrap();
    assert_eq!(python["digest"], rust.digest.as_str());
    assert_eq!(python["steps"], rust.steps);
    assert_eq!(python["success_rate"].as_f64().unwrap(), rust.success_rate);
    let python_return = python["mean_return"].as_f64().unwrap();
    assert!((python_return - rust.mean_return).abs() <= 1e-9 * python_return.abs().max(1.0));
}

#[test]
fn evaluations_do_not_depend_on_threads_or_recording() {
    // The weights only: few observations, one episode.
    let out = reference(&["--observations", "100", "--episodes", "1"]);
    let policy = Policy::load(out.path()).unwrap();
    let world = policy.card().world;
    // libtorch's tensors are not `Send`: each pool loads its own copy of the policy.
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| evaluate(&Policy::load(out.path()).unwrap(), world, 300, 3).unwrap())
    };
    let (one, two) = (on(1), on(2));
    assert_eq!(one.digest, two.digest);
    assert_eq!(one.steps, two.steps);
    assert_eq!(one.worlds, 256);

    let path = out.path().join("episodes.mcap");
    let provenance = Provenance {
        command: "policy_equality".into(),
        seed: 3,
        ..Provenance::default()
    };
    let mut writer = RecordingWriter::create(&path, &provenance, ChunkLimits::default()).unwrap();
    let recorded = record_evaluation(&policy, world, 300, 3, &mut writer).unwrap();
    writer.finish().unwrap();
    assert_eq!(recorded.digest, one.digest);
    let steps = Recording::open(&path)
        .unwrap()
        .world_steps(AGENT_SIZE)
        .unwrap();
    // Every episode's start state and steps, nothing else.
    assert_eq!(steps.len() as u64, recorded.steps + 300);
    let starts = steps.iter().filter(|(s, _)| s.step == 0).count();
    assert_eq!(starts, 300);
}

//! The Rust policy runtime against PyTorch on the same weights (feature `torch`).
//!
//! - DQN: Q-values and greedy actions on 10 000 world observations, and the action sequences
//!   of 1 000 greedy episodes from the same seed (`py/tests/policy_reference.py`).
//! - RAA3C: on 1 000 recorded agent images with fixed glimpse locations, the glimpse vectors
//!   bit for bit and the action probabilities, the value and the location network's μ and σ
//!   within 1e-5 (relative); and the action sequences of 100 episodes with drawn actions and
//!   locations from the same seed (`py/tests/raa3c_reference.py`, whose draws are the
//!   runtime's seeded uniforms). A second network (random locations, a 10 × 10 context into
//!   LSTM 1) is checked the same way on fewer images, greedily.
//!
//! The reference scripts export the policy and write PyTorch's results; they run on `$PYTHON`
//! (default `python3`), which needs torch, safetensors and the `scaffolding` package.

use std::path::Path;
use std::process::Command;

use scaffolding::evaluation::{Mode, Options, evaluate, record_evaluation};
use scaffolding::recording::{ChunkLimits, Provenance, Recording, RecordingWriter};
use scaffolding::torch_policy::{Glimpses, Policy};
use scaffolding::world2d::AGENT_SIZE;

const SEED: u64 = 7;
const EPISODES: usize = 1000;

fn read_npy<T: npyz::Deserialize>(path: &Path) -> Vec<T> {
    let bytes = std::fs::read(path).unwrap();
    npyz::NpyFile::new(&bytes[..]).unwrap().into_vec().unwrap()
}

/// Runs the DQN's reference script with `args` into a fresh directory.
fn reference(args: &[&str]) -> tempfile::TempDir {
    run_script("policy_reference.py", args)
}

/// Runs `py/tests/<script>` with `args` into a fresh directory.
fn run_script(script: &str, args: &[&str]) -> tempfile::TempDir {
    let out = tempfile::tempdir().unwrap();
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".into());
    let script = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("py/tests")
        .join(script);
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
    let rust = evaluate(
        &policy,
        policy.card().world,
        EPISODES,
        SEED,
        Options::default(),
    )
    .unwrap();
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
            .install(|| {
                let policy = Policy::load(out.path()).unwrap();
                evaluate(&policy, world, 300, 3, Options::default()).unwrap()
            })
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
    let recorded =
        record_evaluation(&policy, world, 300, 3, Options::default(), &mut writer).unwrap();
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

/// The largest relative difference `|a − b| / max(|b|, 1e-6)`.
fn worst_relative(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .map(|(a, b)| (a - b).abs() / b.abs().max(1e-6))
        .fold(0.0f32, f32::max)
}

/// Checks the RAA3C of `dir` against the reference's outputs at its fixed locations.
fn raa3c_agrees(dir: &Path, observations: usize) {
    let policy = Policy::load(dir).unwrap();
    let net = policy.raa3c().expect("an RAA3C policy");
    let count = net.shape().glimpses;
    let images: Vec<f32> = read_npy(&dir.join("images.npy"));
    let masks: Vec<bool> = read_npy(&dir.join("masks.npy"));
    let locations: Vec<f32> = read_npy(&dir.join("locations.npy"));
    assert_eq!(images.len(), observations * AGENT_SIZE * AGENT_SIZE);
    assert_eq!(locations.len(), observations * count * 2);

    // The glimpse vectors, bit for bit, glimpse by glimpse.
    let patches: Vec<f32> = read_npy(&dir.join("patches.npy"));
    let len = net.glimpse_len();
    for s in 0..count {
        let at: Vec<f32> = locations
            .chunks(count * 2)
            .flat_map(|row| [row[2 * s], row[2 * s + 1]])
            .collect();
        let ours = net.glimpse_vectors(&images, &at);
        let theirs: Vec<f32> = patches
            .chunks(count * len)
            .flat_map(|row| row[s * len..(s + 1) * len].to_vec())
            .collect();
        let differ = ours
            .iter()
            .zip(&theirs)
            .filter(|(a, b)| a.to_bits() != b.to_bits())
            .count();
        assert_eq!(differ, 0, "{differ} pixels of glimpse {s} differ");
    }

    let out = net.forward(&images, &masks, Glimpses::At(&locations));
    assert_eq!(out.locations, locations);
    for (name, ours) in [
        ("probabilities", &out.probabilities),
        ("value", &out.values),
        ("mu", &out.mu),
        ("sigma", &out.sigma),
    ] {
        let theirs: Vec<f32> = read_npy(&dir.join(format!("{name}.npy")));
        let worst = worst_relative(ours, &theirs);
        assert!(
            worst <= 1e-5,
            "largest relative difference of {name}: {worst}"
        );
    }
    // Not degenerate: the probabilities vary, and masked actions have none.
    let p = &out.probabilities;
    assert!(p.iter().any(|&v| (v - p[0]).abs() > 1e-3), "{:?}", &p[..10]);
    let n = policy.card().n_actions;
    for (row, mask) in p.chunks(n).zip(masks.chunks(n)) {
        if mask.contains(&true) {
            for (v, allowed) in row.iter().zip(mask) {
                assert!(*allowed || *v == 0.0, "{row:?} {mask:?}");
            }
        }
    }
}

/// The reference's evaluation against the Rust one of the same episodes.
fn same_episodes(dir: &Path, episodes: usize, seed: u64, mode: Mode) {
    let policy = Policy::load(dir).unwrap();
    let python: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("evaluation.json")).unwrap())
            .unwrap();
    let options = Options {
        mode,
        ..Options::default()
    };
    let rust = evaluate(&policy, policy.card().world, episodes, seed, options).unwrap();
    assert_eq!(python["digest"], rust.digest.as_str());
    assert_eq!(python["steps"], rust.steps);
    assert_eq!(python["success_rate"].as_f64().unwrap(), rust.success_rate);
}

#[test]
fn rust_and_pytorch_agree_on_the_raa3c() {
    let out = run_script(
        "raa3c_reference.py",
        &["--observations", "1000", "--episodes", "100", "--seed", "7"],
    );
    raa3c_agrees(out.path(), 1000);
    same_episodes(out.path(), 100, 7, Mode::Sample);
}

#[test]
fn rust_and_pytorch_agree_on_an_raa3c_with_random_locations_and_another_context() {
    let out = run_script(
        "raa3c_reference.py",
        &[
            "--observations",
            "200",
            "--episodes",
            "20",
            "--seed",
            "3",
            "--glimpses",
            "3",
            "--random-locations",
            "--context-size",
            "10",
            "--context-init",
            "1",
            "--greedy",
        ],
    );
    raa3c_agrees(out.path(), 200);
    same_episodes(out.path(), 20, 3, Mode::Greedy);
}

#[test]
fn raa3c_episodes_do_not_depend_on_threads_and_record_their_glimpses() {
    let out = run_script(
        "raa3c_reference.py",
        &["--observations", "10", "--episodes", "0", "--glimpses", "2"],
    );
    let policy = Policy::load(out.path()).unwrap();
    let world = policy.card().world;
    let sample = Options {
        mode: Mode::Sample,
        ..Options::default()
    };
    let on = |threads: usize, torch: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| {
                let policy = Policy::load(out.path()).unwrap();
                let options = Options {
                    torch_threads: Some(torch),
                    ..sample
                };
                evaluate(&policy, world, 12, 5, options).unwrap()
            })
    };
    let (one, two) = (on(1, 1), on(2, 2));
    assert_eq!(one.digest, two.digest);
    assert_eq!(one.steps, two.steps);
    assert_eq!(one.digest, on(2, 1).digest);

    let path = out.path().join("episodes.mcap");
    let provenance = Provenance {
        command: "policy_equality".into(),
        seed: 5,
        ..Provenance::default()
    };
    let mut writer = RecordingWriter::create(&path, &provenance, ChunkLimits::default()).unwrap();
    let recorded = record_evaluation(&policy, world, 12, 5, sample, &mut writer).unwrap();
    writer.finish().unwrap();
    assert_eq!(recorded.digest, one.digest);
    let recording = Recording::open(&path).unwrap();
    let steps = recording.world_steps(AGENT_SIZE).unwrap();
    assert_eq!(steps.len() as u64, recorded.steps + 12);
    // Each image its glimpses, but the last of an episode, on which no action is chosen.
    let glimpses = recording.world_glimpses().unwrap();
    assert_eq!(glimpses.len(), steps.len());
    for ((step, _), g) in steps.iter().zip(&glimpses) {
        assert_eq!((g.episode, g.step), (step.episode, step.step));
        let last = step.terminated || step.truncated;
        assert_eq!(g.locations.len(), if last { 0 } else { 2 }, "{g:?}");
        assert!(
            g.locations
                .iter()
                .flatten()
                .all(|x| (-1.0..=1.0).contains(x))
        );
        assert!(g.centres.iter().flatten().all(|x| (0.0..=84.0).contains(x)));
    }
    // The DQN's recordings have none.
    let dqn = reference(&["--observations", "10", "--episodes", "1"]);
    let dqn_path = dqn.path().join("dqn.mcap");
    let policy = Policy::load(dqn.path()).unwrap();
    let mut writer =
        RecordingWriter::create(&dqn_path, &provenance, ChunkLimits::default()).unwrap();
    let world = policy.card().world;
    record_evaluation(&policy, world, 2, 5, Options::default(), &mut writer).unwrap();
    writer.finish().unwrap();
    assert!(
        Recording::open(&dqn_path)
            .unwrap()
            .world_glimpses()
            .unwrap()
            .is_empty()
    );
}

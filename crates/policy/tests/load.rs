//! Loading policy directories: a valid one runs, every broken one is a typed error.

use std::path::{Path, PathBuf};

use policy::{CARD_FILE, Policy, PolicyError, WEIGHTS_FILE, greedy_action};
use tch::{Device, Kind, Tensor, nn};

const HIDDEN: [i64; 2] = [8, 4];

fn card() -> serde_json::Value {
    serde_json::json!({
        "format": "scaffolding-policy", "version": 1, "architecture": "dqn",
        "scenario": "extension-of-reach", "frame": "target-tool-goal",
        "env": {"action_noise": 0.0},
        "observation": {"kind": "distance", "size": 11, "continuous": 6, "one_hot": 5},
        "hidden": HIDDEN, "n_actions": 11,
        "actions": ["a0", "a1", "a2", "a3", "a4", "a5", "a6", "a7", "a8", "a9", "a10"],
    })
}

/// The DQN's tensors, randomly initialised, by name.
fn tensors() -> Vec<(String, Tensor)> {
    tch::manual_seed(0);
    let store = nn::VarStore::new(Device::Cpu);
    let root = store.root();
    let mut width = 6;
    for (k, &out) in HIDDEN.iter().enumerate() {
        let _ = nn::linear(&root / "hidden" / k, width, out, Default::default());
        width = out;
    }
    let _ = nn::linear(&root / "head", width + 5, 11, Default::default());
    let mut named: Vec<_> = store.variables().into_iter().collect();
    named.sort_by(|a, b| a.0.cmp(&b.0));
    named
}

/// A policy directory `run/policy` with the given card and tensors.
fn write_policy(
    card: &serde_json::Value,
    tensors: &[(String, Tensor)],
) -> (tempfile::TempDir, PathBuf) {
    let run = tempfile::tempdir().unwrap();
    let dir = run.path().join("policy");
    std::fs::create_dir(&dir).unwrap();
    std::fs::write(dir.join(CARD_FILE), card.to_string()).unwrap();
    Tensor::write_safetensors(tensors, dir.join(WEIGHTS_FILE)).unwrap();
    (run, dir)
}

fn load_error(card: &serde_json::Value, tensors: &[(String, Tensor)]) -> PolicyError {
    let (_run, dir) = write_policy(card, tensors);
    Policy::load(&dir).unwrap_err()
}

fn replace(name: &str, with: Tensor) -> Vec<(String, Tensor)> {
    let mut t = tensors();
    t.iter_mut().find(|(n, _)| n == name).unwrap().1 = with;
    t
}

#[test]
fn the_run_directory_and_the_policy_directory_load_the_same_network() {
    let (run, dir) = write_policy(&card(), &tensors());
    let from_run = Policy::load(run.path()).unwrap();
    let from_dir = Policy::load(&dir).unwrap();
    let obs: Vec<f32> = (0..3 * 11).map(|i| (i % 7) as f32 * 0.5).collect();
    let q = from_run.q_values(&obs);
    assert_eq!(q.len(), 3 * 11);
    assert_eq!(q, from_dir.q_values(&obs));
    assert!(
        q.iter().any(|&v| v != q[0]),
        "a random network gives distinct Q-values"
    );
}

#[test]
fn the_forward_pass_is_the_documented_one() {
    // One draw of the weights: the tests run in parallel on libtorch's one global generator.
    let weights = tensors();
    let (_run, dir) = write_policy(&card(), &weights);
    let policy = Policy::load(&dir).unwrap();
    let t: std::collections::HashMap<_, _> = weights.into_iter().collect();
    let x = Tensor::from_slice(&[1.0f32, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0, 1.0, 0.0, 0.0])
        .view([1, 11]);
    let linear = |x: &Tensor, name: &str| {
        x.matmul(&t[&format!("{name}.weight")].tr()) + &t[&format!("{name}.bias")]
    };
    let h = linear(&x.narrow(1, 0, 6), "hidden.0").relu();
    let h = linear(&h, "hidden.1").relu();
    let q = linear(&Tensor::cat(&[h, x.narrow(1, 6, 5)], 1), "head");
    let expected = Vec::<f32>::try_from(q.view([-1])).unwrap();
    let got = policy.q_values(&Vec::<f32>::try_from(x.view([-1])).unwrap());
    for (g, e) in got.iter().zip(&expected) {
        assert!(
            (g - e).abs() <= 1e-6 * e.abs().max(1.0),
            "{got:?} vs {expected:?}"
        );
    }
}

#[test]
fn greedy_actions_respect_the_mask_and_break_ties_low() {
    let q = [0.0, 3.0, 3.0, 5.0];
    assert_eq!(greedy_action(&q, &[true; 4]), 3);
    assert_eq!(greedy_action(&q, &[true, true, true, false]), 1);
    assert_eq!(greedy_action(&q, &[true, false, false, false]), 0);
    // A dead end: no action allowed, the unmasked argmax.
    assert_eq!(greedy_action(&q, &[false; 4]), 3);
    assert_eq!(greedy_action(&[1.0, 1.0], &[false, false]), 0);
}

#[test]
fn a_missing_directory_names_it() {
    let err = Policy::load(Path::new("/nonexistent/run")).unwrap_err();
    assert!(matches!(err, PolicyError::NotFound { .. }));
    assert!(err.to_string().contains("/nonexistent/run"), "{err}");
}

#[test]
fn a_truncated_weights_file_is_an_error() {
    let (_run, dir) = write_policy(&card(), &tensors());
    let path = dir.join(WEIGHTS_FILE);
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = Policy::load(&dir).unwrap_err();
    assert!(matches!(err, PolicyError::Weights { .. }), "{err}");
    std::fs::write(&path, b"").unwrap();
    assert!(matches!(
        Policy::load(&dir).unwrap_err(),
        PolicyError::Weights { .. }
    ));
}

#[test]
fn missing_and_extra_tensors_are_named() {
    let mut t = tensors();
    t.retain(|(n, _)| n != "hidden.1.bias");
    let err = load_error(&card(), &t);
    assert!(
        matches!(err, PolicyError::MissingTensor { ref name, .. } if name == "hidden.1.bias"),
        "{err}"
    );
    let mut t = tensors();
    t.push((
        "hidden.2.weight".into(),
        Tensor::zeros([4, 4], (Kind::Float, Device::Cpu)),
    ));
    let err = load_error(&card(), &t);
    assert!(
        matches!(err, PolicyError::UnexpectedTensor { ref name, .. } if name == "hidden.2.weight"),
        "{err}"
    );
}

#[test]
fn wrong_shapes_dtypes_and_values_are_errors() {
    // A bias that libtorch's copy would broadcast.
    let t = replace("head.bias", Tensor::zeros([1], (Kind::Float, Device::Cpu)));
    assert!(matches!(load_error(&card(), &t), PolicyError::Shape { .. }));
    // The card's widths disagree with the weights.
    let mut wide = card();
    wide["hidden"] = serde_json::json!([16, 4]);
    assert!(matches!(
        load_error(&wide, &tensors()),
        PolicyError::Shape { .. }
    ));
    let t = replace(
        "head.bias",
        Tensor::zeros([11], (Kind::Double, Device::Cpu)),
    );
    assert!(matches!(load_error(&card(), &t), PolicyError::Dtype { .. }));
    let t = replace(
        "head.bias",
        Tensor::full([11], f64::NAN, (Kind::Float, Device::Cpu)),
    );
    assert!(matches!(
        load_error(&card(), &t),
        PolicyError::NonFinite { .. }
    ));
}

#[test]
fn cards_of_other_networks_and_observations_are_errors() {
    let mut other = card();
    other["architecture"] = "ppo".into();
    let err = load_error(&other, &tensors());
    assert!(matches!(err, PolicyError::Architecture { .. }), "{err}");
    // A DQN's card renamed to the RAA3C lacks the RAA3C's hyper-parameters.
    other["architecture"] = "raa3c".into();
    let err = load_error(&other, &tensors());
    assert!(matches!(err, PolicyError::Card { .. }), "{err}");
    let mut image = card();
    image["observation"] =
        serde_json::json!({"kind": "image", "size": 7056, "continuous": 7056, "one_hot": 0});
    assert!(matches!(
        load_error(&image, &tensors()),
        PolicyError::Observation { .. }
    ));
    let (_run, dir) = write_policy(&card(), &tensors());
    std::fs::write(dir.join(CARD_FILE), "{\"format\": ").unwrap();
    assert!(matches!(
        Policy::load(&dir).unwrap_err(),
        PolicyError::Card { .. }
    ));
}

#[test]
fn every_error_is_one_line() {
    let mut other = card();
    other["observation"]["size"] = 12.into();
    for err in [
        load_error(&other, &tensors()),
        Policy::load(Path::new("/nonexistent")).unwrap_err(),
    ] {
        assert!(!err.to_string().contains('\n'), "{err}");
    }
}

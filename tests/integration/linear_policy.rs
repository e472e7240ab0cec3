//! `train-linear --save-policy` and `--logdir`, `world rollout --policy` and `evaluate`: a
//! learned linear policy kept with its card, run again greedily (and recorded), and its
//! evaluation curve as CSV.

use crate::common::{path, scaffolding, scratch};

fn ok(args: &[&str]) -> Vec<u8> {
    let out = scaffolding(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

const TRAIN: [&str; 13] = [
    "train-linear",
    "--scenario",
    "single-object",
    "--steps",
    "4000",
    "--eval-points",
    "4",
    "--eval-episodes",
    "5",
    "--runs",
    "2",
    "--json",
    "--threads=1",
];

#[test]
fn a_saved_policy_has_its_card_and_runs_greedily() {
    let dir = scratch("policy");
    let policy = dir.join("policy");
    let mut args = TRAIN.to_vec();
    args.extend(["--frame", "world", "--save-policy", path(&policy)]);
    let report: serde_json::Value = serde_json::from_slice(&ok(&args)).unwrap();
    let card: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(policy.join("policy.json")).unwrap())
            .unwrap();
    assert_eq!(card["format"], "scaffolding-policy");
    assert_eq!(card["version"], 1);
    assert_eq!(card["architecture"], "linear");
    assert_eq!(card["frame"], "world");
    assert_eq!(card["env"]["scenario"], "SingleObject");
    assert_eq!(card["params"], report["params"]);
    assert!(card["features"].is_object());
    let shape = card["weights_shape"].as_array().unwrap();
    assert_eq!(
        shape[0].as_u64().unwrap() * shape[1].as_u64().unwrap(),
        report["weights"].as_u64().unwrap()
    );
    // The saved run is the one with the best last evaluation.
    let run = card["run"].as_u64().unwrap() as usize;
    let last = |r: &serde_json::Value| r["reward"].as_array().unwrap().last().unwrap().as_f64();
    let runs = report["runs"].as_array().unwrap();
    assert_eq!(card["final_reward"].as_f64(), last(&runs[run]));
    assert!(runs.iter().all(|r| last(r) <= last(&runs[run])));

    let rollout = |extra: &[&str]| -> serde_json::Value {
        let mut args = vec![
            "world",
            "rollout",
            "--policy",
            path(&policy),
            "--episodes",
            "20",
        ];
        args.extend(extra);
        args.push("--json");
        serde_json::from_slice(&ok(&args)).unwrap()
    };
    let a = rollout(&["--threads", "1"]);
    assert_eq!(a["digest"], rollout(&["--threads", "2"])["digest"]);
    assert_ne!(
        a["digest"],
        serde_json::from_slice::<serde_json::Value>(&ok(&[
            "world",
            "rollout",
            "--scenario",
            "single-object",
            "--frame",
            "world",
            "--episodes",
            "20",
            "--json"
        ]))
        .unwrap()["digest"],
        "the policy acts, not the random one"
    );

    // `evaluate` runs the same episodes, and records them.
    let evaluation: serde_json::Value = serde_json::from_slice(&ok(&[
        "evaluate",
        "--policy",
        path(&policy),
        "--episodes",
        "20",
        "--threads",
        "2",
        "--json",
    ]))
    .unwrap();
    assert_eq!(evaluation["digest"], a["digest"]);
    assert_eq!(evaluation["success_rate"], a["success_rate"]);
    let recording = dir.join("greedy.mcap");
    let recorded: serde_json::Value = serde_json::from_slice(&ok(&[
        "evaluate",
        "--policy",
        path(&policy),
        "--episodes",
        "20",
        "--record",
        path(&recording),
        "--json",
    ]))
    .unwrap();
    assert_eq!(recorded["digest"], a["digest"], "recording changes nothing");
    let info: serde_json::Value =
        serde_json::from_slice(&ok(&["world", "info", path(&recording), "--json"])).unwrap();
    assert_eq!(info["episodes"], 20);
    assert_eq!(info["mean_episode_length"], a["mean_episode_length"]);
    // A policy trained in one scenario evaluates in another only with its number of actions.
    let out = scaffolding(&[
        "evaluate",
        "--policy",
        path(&policy),
        "--scenario",
        "tool-centered",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("the policy has"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );

    let out = scaffolding(&[
        "world",
        "rollout",
        "--policy",
        path(&policy),
        "--frame",
        "goal-tool",
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).lines().next().unwrap(),
        "error: --frame goal-tool: the policy acts in frame world"
    );
    // A card that does not describe the weights beside it is refused.
    let card_path = policy.join("policy.json");
    let text = std::fs::read_to_string(&card_path).unwrap();
    let digest = card["weights_xxh3"].as_str().unwrap();
    std::fs::write(&card_path, text.replace(digest, "0000000000000000")).unwrap();
    let out = scaffolding(&["world", "rollout", "--policy", path(&policy)]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("not the weights the card describes"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = scaffolding(&["world", "rollout", "--policy", path(&dir.join("nothing"))]);
    assert_eq!(out.status.code(), Some(2));
    let nothing = dir.join("nothing");
    let out = scaffolding(&["evaluate", "--policy", path(&nothing)]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        String::from_utf8_lossy(&out.stderr).trim(),
        format!("error: --policy {}: no such directory", nothing.display())
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Without the feature `torch` a PyTorch agent's policy is a usage error naming the feature.
#[cfg(not(feature = "torch"))]
#[test]
fn a_network_policy_needs_the_feature_torch() {
    let dir = scratch("network");
    std::fs::write(dir.join("card.json"), "{}").unwrap();
    let out = scaffolding(&["evaluate", "--policy", path(&dir)]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(stderr.contains("feature torch"), "{stderr}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_logdir_holds_the_evaluation_curve_as_csv() {
    let dir = scratch("logdir");
    let log = dir.join("log");
    let mut args = TRAIN.to_vec();
    args.extend(["--logdir", path(&log)]);
    let report: serde_json::Value = serde_json::from_slice(&ok(&args)).unwrap();
    let curve = std::fs::read_to_string(log.join("curve.csv")).unwrap();
    let lines: Vec<&str> = curve.lines().collect();
    assert_eq!(
        lines[0],
        "step,reward_mean,reward_sem,success_mean,success_sem,runs"
    );
    assert_eq!(lines.len(), 5);
    let first: Vec<&str> = lines[1].split(',').collect();
    assert_eq!(first[0], report["eval_steps"][0].to_string());
    assert_eq!(
        first[1].parse::<f64>().unwrap(),
        report["reward_mean"][0].as_f64().unwrap()
    );
    assert_eq!(first[5], "2");
    let runs = std::fs::read_to_string(log.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 1 + 2 * 4);
    // One run has no standard error: the column is empty, not 0.
    let single = dir.join("single");
    let mut args: Vec<&str> = TRAIN
        .iter()
        .map(|a| if *a == "2" { "1" } else { a })
        .collect();
    args.extend(["--logdir", path(&single)]);
    ok(&args);
    let curve = std::fs::read_to_string(single.join("curve.csv")).unwrap();
    let row: Vec<&str> = curve.lines().nth(1).unwrap().split(',').collect();
    assert_eq!((row[2], row[4], row[5]), ("", "", "1"));
    std::fs::remove_dir_all(&dir).unwrap();
}

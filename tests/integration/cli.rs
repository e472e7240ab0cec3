//! The command-line tool: output formats, determinism digests and exit codes.

use crate::common::scaffolding;

fn json(args: &[&str]) -> serde_json::Value {
    let out = scaffolding(args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("valid JSON on stdout")
}

fn digest(extra: &[&str]) -> String {
    let mut args = vec!["world", "rollout", "--episodes", "30", "--json"];
    args.extend(extra);
    json(&args)["digest"].as_str().unwrap().to_owned()
}

#[test]
fn rollout_digests_repeat_across_runs_and_thread_counts_and_differ_across_seeds() {
    let a = digest(&["--seed", "5", "--threads", "1"]);
    assert_eq!(a, digest(&["--seed", "5", "--threads", "1"]));
    assert_eq!(a, digest(&["--seed", "5", "--threads", "2"]));
    assert_ne!(a, digest(&["--seed", "6", "--threads", "2"]));
}

#[test]
fn rollout_reports_the_required_statistics() {
    let v = json(&[
        "world",
        "rollout",
        "--scenario",
        "single-object",
        "--episodes",
        "20",
        "--json",
    ]);
    for key in [
        "episodes",
        "steps",
        "success_rate",
        "contact_rate",
        "mean_episode_length",
        "env_steps_per_s",
        "digest",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["episodes"], 20);
}

#[test]
fn sample_prints_tasks_with_tool_points() {
    let v = json(&[
        "world",
        "sample",
        "--scenario",
        "extension-of-reach",
        "--n",
        "4",
        "--seed",
        "1",
        "--json",
    ]);
    let tasks = v.as_array().unwrap();
    assert_eq!(tasks.len(), 4);
    for t in tasks {
        assert_eq!(t["target"].as_array().unwrap().len(), 3);
        assert_eq!(t["tool"].as_array().unwrap().len(), 3);
        assert_eq!(t["tool_points"].as_array().unwrap().len(), 3);
        let x = t["target"][0].as_f64().unwrap();
        let y = t["target"][1].as_f64().unwrap();
        assert!(
            x.hypot(y) > 10.0,
            "Extension-of-Reach targets start outside the range"
        );
    }
}

#[test]
fn render_writes_png_files() {
    let dir = std::env::temp_dir().join(format!("scaffolding-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for (name, extra) in [("rgb.png", None), ("agent.png", Some("--agent-view"))] {
        let path = dir.join(name);
        let mut args = vec![
            "world",
            "render",
            "--seed",
            "2",
            "--out",
            path.to_str().unwrap(),
        ];
        args.extend(extra);
        assert!(scaffolding(&args).status.success());
        let bytes = std::fs::read(&path).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
    }
}

#[test]
fn rank_actions_json_has_the_documented_shape() {
    let v = json(&[
        "rank-actions",
        "--frames",
        "world,target-tool-goal",
        "--cells",
        "20",
        "--samples",
        "2000",
        "--transitions",
        "3000",
        "--repeats",
        "2",
        "--format",
        "json",
        "--compare-thesis",
    ]);
    assert_eq!(v["unit"], "bits");
    assert_eq!(v["estimator"], "plug-in");
    let results = v["results"].as_array().unwrap();
    assert_eq!(results.len(), 2);
    for r in results {
        for key in ["frame", "cells", "mean", "sem", "rank"] {
            assert!(r.get(key).is_some(), "missing {key}");
        }
    }
}

#[test]
fn rank_actions_writes_tables_and_csv_to_files() {
    let dir = std::env::temp_dir().join(format!("scaffolding-rank-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let common = [
        "rank-actions",
        "--frames",
        "world",
        "--cells",
        "10",
        "--samples",
        "1000",
        "--transitions",
        "1000",
        "--repeats",
        "1",
    ];
    let csv = dir.join("r.csv");
    let mut args = common.to_vec();
    args.extend(["--format", "csv", "--out", csv.to_str().unwrap()]);
    assert!(scaffolding(&args).status.success());
    let text = std::fs::read_to_string(&csv).unwrap();
    assert!(
        text.starts_with("frame,cells,mean,sem,rank,visited,transitions\nworld,10,"),
        "{text}"
    );
    let out = scaffolding(&common);
    assert!(String::from_utf8_lossy(&out.stdout).contains("| world |"));
}

#[test]
fn bad_arguments_and_files_exit_with_code_2() {
    let dir = std::env::temp_dir().join(format!("scaffolding-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let garbage = dir.join("garbage.npz");
    std::fs::write(&garbage, b"PK but not really").unwrap();
    for args in [
        vec!["world", "rollout", "--frame", "polar"],
        vec!["world", "rollout", "--scenario", "maze"],
        vec!["world", "rollout", "--episodes", "many"],
        vec!["world", "rollout", "--action-noise", "1.5"],
        vec!["rank-actions", "--estimator", "magic"],
        vec!["rank-actions", "--cells", "0"],
        vec!["rank-actions", "--repeats", "0"],
        vec!["rank-actions", "--transitions", "nonsense"],
        vec!["rank-actions", "--transitions", garbage.to_str().unwrap()],
    ] {
        let out = scaffolding(&args);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        assert!(!out.stderr.is_empty());
    }
}

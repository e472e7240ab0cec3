//! What a user of the command-line tool relies on: bad input is an exit-2 message naming the
//! problem, outputs are checked before any work and never replaced without `--force`, a
//! closed pipe ends a command quietly, and progress is plain lines in a log.

use std::path::Path;
use std::process::{Command, Output, Stdio};

use crate::common::{path, scaffolding, scratch};

fn first_line(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr)
        .lines()
        .next()
        .unwrap_or_default()
        .to_owned()
}

/// Runs `args` and checks exit code 2 and the first line of the message.
fn refused(args: &[&str], first: &str) {
    let out = scaffolding(args);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {}", first_line(&out));
    assert_eq!(first_line(&out), first, "{args:?}");
}

#[test]
fn rank_actions_refuses_what_it_would_ignore_or_repeat() {
    refused(
        &["rank-actions", "--cells", "100,100"],
        "error: --cells lists 100 twice",
    );
    refused(
        &["rank-actions", "--frames", "world,world"],
        "error: --frames lists world twice",
    );
    refused(
        &["rank-actions", "--cells", "1"],
        "error: --cells 1: a single cell carries no information (⟨M⟩ = 0 for every action \
         set); give at least 2",
    );
    for flag in [
        ["--frames", "world"],
        ["--samples", "500"],
        ["--scenario", "single-object"],
        ["--placements", "visited"],
        ["--states", "crossed"],
        ["--tool-axis", "m1-m2"],
    ] {
        let mut args = vec!["rank-actions", "--transitions", "logged.npz"];
        args.extend(flag);
        refused(
            &args,
            "error: --frames, --samples, --scenario, --placements, --states and --tool-axis set \
             up our world's random walks and cells; a --transitions file brings its own action \
             sets and states",
        );
    }
}

#[test]
fn numbers_as_people_type_them() {
    // A negative number is a value, so the range check speaks.
    refused(
        &["train-linear", "--gamma", "-0.5", "--steps", "100"],
        "error: gamma = -0.5 is out of range: expected [0, 1]",
    );
    refused(
        &["world", "rollout", "--action-noise", "-0.1"],
        "error: invalid configuration: action_noise must lie in [0, 1], got -0.1",
    );
    refused(
        &["world", "rollout", "--episodes", "-3"],
        "error: invalid value '-3' for '--episodes <EPISODES>': expected a whole number of at \
         least 1, got `-3`",
    );
    for (args, flag) in [
        (
            vec!["world", "rollout", "--episodes", "0"],
            "--episodes <EPISODES>",
        ),
        (vec!["world", "sample", "--n", "0"], "--n <N>"),
        (vec!["train-linear", "--runs", "0"], "--runs <RUNS>"),
        (
            vec!["train-linear", "--eval-points", "0"],
            "--eval-points <EVAL_POINTS>",
        ),
        (
            vec!["tune-linear", "--trials", "0", "--out", "t.json"],
            "--trials <TRIALS>",
        ),
        (
            vec!["rank-actions", "--samples", "0"],
            "--samples <SAMPLES>",
        ),
        (
            vec!["rank-actions", "--repeats", "0"],
            "--repeats <REPEATS>",
        ),
        (vec!["rank-actions", "--cells", "100,0"], "--cells <CELLS>"),
        (
            vec![
                "tactile",
                "record",
                "--floating",
                "--n",
                "0",
                "--out",
                "f.mcap",
            ],
            "--n <N>",
        ),
        (
            vec!["world", "rollout", "--threads", "0"],
            "--threads <THREADS>",
        ),
    ] {
        refused(
            &args,
            &format!(
                "error: invalid value '0' for '{flag}': expected a whole number of at least 1, \
                 got `0`"
            ),
        );
    }
}

#[test]
fn choices_and_lists_show_what_they_accept() {
    let help = String::from_utf8(scaffolding(&["world", "rollout", "--help"]).stdout).unwrap();
    assert!(
        help.contains(
            "[possible values: world, tool-fixpoint, target-tool-goal, tool-centroid, \
             target-tool, goal-tool]"
        ),
        "{help}"
    );
    let help = String::from_utf8(scaffolding(&["rank-actions", "--help"]).stdout).unwrap();
    assert!(help.contains("[default: 100,1000]"), "{help}");
    assert!(help.contains("[possible values: plug-in, miller-madow, jackknife]"));
    let help = String::from_utf8(scaffolding(&["train-linear", "--help"]).stdout).unwrap();
    assert!(help.contains("[possible values: fsr, rbf]"), "{help}");
    // The list syntax of the help is the syntax accepted.
    let out = scaffolding(&[
        "rank-actions",
        "--frames",
        "world,goal-tool",
        "--cells",
        "10,20",
        "--samples",
        "500",
        "--transitions",
        "500",
        "--repeats",
        "1",
        "--format",
        "csv",
    ]);
    assert!(out.status.success(), "{}", first_line(&out));
    let csv = String::from_utf8(out.stdout).unwrap();
    assert_eq!(csv.lines().count(), 5, "{csv}");
    refused(
        &["world", "rollout", "--frame", "polar"],
        "error: invalid value 'polar' for '--frame <FRAME>'",
    );
}

#[test]
fn bad_output_paths_are_refused_before_any_work() {
    let dir = scratch("bad-outputs");
    let missing = dir.join("missing");
    let jpg = dir.join("x.jpg");
    // A run directory is created with its parents, unless an ancestor is a file.
    let blocked = dir.join("a-file");
    std::fs::write(&blocked, b"").unwrap();
    let (md, policy, log, t9) = (
        missing.join("r.md"),
        blocked.join("policy"),
        blocked.join("runs").join("log"),
        blocked.join("t9"),
    );
    // Each would run for minutes to hours if the check came after the work.
    let cases: Vec<(Vec<&str>, String)> = vec![
        (
            vec!["world", "render", "--out", path(&jpg)],
            format!("error: --out {}: expected a .png file", jpg.display()),
        ),
        (
            vec!["rank-actions", "--format", "json", "--out", "ranking.csv"],
            "error: --out ranking.csv: expected a .json file".into(),
        ),
        (
            vec!["rank-actions", "--out", path(&md)],
            format!(
                "error: --out {}: the directory {} does not exist",
                missing.join("r.md").display(),
                missing.display()
            ),
        ),
        (
            vec!["train-linear", "--json", "--out", "curve.txt"],
            "error: --out curve.txt: expected a .json file".into(),
        ),
        (
            vec!["tune-linear", "--out", "search.csv"],
            "error: --out search.csv: expected a .json file".into(),
        ),
        (
            vec![
                "world",
                "rollout",
                "--episodes",
                "100000",
                "--record",
                "e.json",
            ],
            "error: --record e.json: expected a .mcap file".into(),
        ),
        (
            vec!["tactile", "record", "--floating", "--out", "f.npz"],
            "error: --out f.npz: expected a .mcap file".into(),
        ),
        (
            vec![
                "tactile", "glance", "--object", "edge", "--x", "0", "--phi", "0", "--png", "g.bmp",
            ],
            "error: --png g.bmp: expected a .png file".into(),
        ),
        (
            vec!["train-linear", "--save-policy", path(&policy)],
            format!(
                "error: --save-policy {}: {} is not a directory",
                policy.display(),
                blocked.display()
            ),
        ),
        (
            vec!["train-linear", "--logdir", path(&log)],
            format!(
                "error: --logdir {}: {} is not a directory",
                log.display(),
                blocked.display()
            ),
        ),
        (
            vec!["experiment", "table-9", "--out", path(&t9)],
            format!(
                "error: --out {}: {} is not a directory",
                t9.display(),
                blocked.display()
            ),
        ),
    ];
    for (args, first) in &cases {
        refused(args, first);
    }
    assert!(!missing.exists());
    let nested = dir.join("runs").join("nested").join("ttg");
    let out = scaffolding(&[
        "train-linear",
        "--steps",
        "200",
        "--eval-points",
        "1",
        "--eval-episodes",
        "1",
        "--runs",
        "1",
        "--save-policy",
        path(&nested),
    ]);
    assert!(out.status.success(), "{}", first_line(&out));
    assert!(
        nested.is_dir(),
        "the run directory and its parents were not created"
    );
    assert!(!jpg.exists());
    for name in [
        "ranking.csv",
        "curve.txt",
        "search.csv",
        "e.json",
        "f.npz",
        "g.bmp",
    ] {
        assert!(!Path::new(name).exists(), "{name} was written");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn existing_outputs_are_replaced_only_with_force() {
    let dir = scratch("existing-outputs");
    let old = b"keep me";
    let file = |name: &str| {
        let p = dir.join(name);
        std::fs::write(&p, old).unwrap();
        p
    };
    let (png, mcap, json, md) = (
        file("start.png"),
        file("run.mcap"),
        file("search.json"),
        file("table-9.md"),
    );
    let policy = dir.join("policy");
    std::fs::create_dir_all(&policy).unwrap();
    std::fs::write(policy.join("policy.json"), old).unwrap();
    let exists = |p: &Path, flag: &str| {
        format!(
            "error: {flag} {}: exists (--force replaces it)",
            p.display()
        )
    };
    let dir_s = path(&dir);
    refused(
        &["world", "render", "--out", path(&png)],
        &exists(&png, "--out"),
    );
    refused(
        &["world", "rollout", "--record", path(&mcap)],
        &exists(&mcap, "--record"),
    );
    refused(
        &["tune-linear", "--out", path(&json)],
        &exists(&json, "--out"),
    );
    refused(
        &["experiment", "table-9", "--out", dir_s],
        &exists(&md, "--out"),
    );
    refused(
        &["train-linear", "--save-policy", path(&policy)],
        &exists(&policy.join("policy.json"), "--save-policy"),
    );
    // A `.partial` left by a killed recording is data too.
    let fresh = dir.join("fresh.mcap");
    std::fs::write(dir.join("fresh.mcap.partial"), old).unwrap();
    refused(
        &["tactile", "record", "--grid", "2x2", "--out", path(&fresh)],
        &exists(&dir.join("fresh.mcap.partial"), "--out"),
    );
    for p in [&png, &mcap, &json, &md, &policy.join("policy.json")] {
        assert_eq!(std::fs::read(p).unwrap(), old, "{} changed", p.display());
    }
    let out = scaffolding(&["world", "render", "--out", path(&png), "--force"]);
    assert!(out.status.success(), "{}", first_line(&out));
    assert_eq!(&std::fs::read(&png).unwrap()[1..4], b"PNG");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs `args` with standard output a pipe whose reader is already gone.
#[cfg(unix)]
fn into_closed_pipe(args: &[&str]) -> Output {
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader);
    Command::new(env!("CARGO_BIN_EXE_scaffolding"))
        .args(args)
        .stdout(writer)
        .stderr(Stdio::piped())
        .output()
        .expect("the binary runs")
}

#[cfg(unix)]
#[test]
fn a_closed_pipe_ends_every_printing_command_quietly() {
    use std::os::unix::process::ExitStatusExt;
    const SIGPIPE: i32 = 13;
    let dir = scratch("pipes");
    let episodes = dir.join("episodes.mcap");
    let glances = dir.join("glances.mcap");
    let made = [
        scaffolding(&[
            "world",
            "rollout",
            "--episodes",
            "2",
            "--record",
            path(&episodes),
        ]),
        scaffolding(&[
            "tactile",
            "record",
            "--grid",
            "2x2",
            "--out",
            path(&glances),
        ]),
    ];
    assert!(made.iter().all(|o| o.status.success()));
    let tune_out = dir.join("tune.json");
    let small = [
        "--steps",
        "200",
        "--eval-points",
        "1",
        "--eval-episodes",
        "1",
        "--runs",
        "1",
    ];
    let policy = dir.join("policy");
    let mut save = vec!["train-linear", "--save-policy", path(&policy)];
    save.extend(small);
    assert!(scaffolding(&save).status.success());
    let with = |head: &[&'static str], tail: &[&'static str]| -> Vec<String> {
        head.iter().chain(tail).map(ToString::to_string).collect()
    };
    let mut commands: Vec<Vec<String>> = vec![
        with(&["world", "sample", "--n", "3"], &[]),
        with(&["world", "sample", "--n", "3", "--json"], &[]),
        with(&["world", "rollout", "--episodes", "2"], &[]),
        with(&["world", "rollout", "--episodes", "2", "--json"], &[]),
        with(&["tactile", "objects"], &[]),
        with(
            &[
                "tactile", "glance", "--object", "edge", "--x", "0", "--phi", "0",
            ],
            &[],
        ),
        with(
            &["rank-actions", "--frames", "world", "--cells", "5"],
            &["--samples", "200", "--transitions", "200", "--repeats", "1"],
        ),
        with(&["train-linear"], &small),
        with(&["train-linear", "--json"], &small),
        with(
            &[
                "experiment",
                "table-9",
                "--frames",
                "world",
                "--reprs",
                "fsr",
                "--mi-repeats",
                "0",
            ],
            &small,
        ),
        with(
            &[
                "experiment",
                "table-10",
                "--n-source",
                "1",
                "--strategies",
                "strategy-1",
            ],
            &small,
        ),
    ];
    commands.push(
        ["world", "info", path(&episodes)]
            .map(String::from)
            .to_vec(),
    );
    commands.push(
        ["evaluate", "--policy", path(&policy), "--episodes", "3"]
            .map(String::from)
            .to_vec(),
    );
    commands.push(
        ["tactile", "info", path(&glances)]
            .map(String::from)
            .to_vec(),
    );
    commands.push(
        ["tune-linear", "--trials", "1", "--out", path(&tune_out)]
            .iter()
            .map(ToString::to_string)
            .chain(small.iter().map(ToString::to_string))
            .collect(),
    );
    for args in &commands {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = into_closed_pipe(&args);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.signal(), Some(SIGPIPE), "{args:?}: {stderr}");
        assert!(
            !stderr.contains("panicked") && !stderr.contains("error"),
            "{args:?}: {stderr}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn progress_in_a_log_is_plain_lines() {
    let out = scaffolding(&[
        "rank-actions",
        "--frames",
        "world",
        "--cells",
        "5",
        "--samples",
        "300",
        "--transitions",
        "300",
        "--repeats",
        "2",
    ]);
    assert!(out.status.success());
    let stderr = String::from_utf8(out.stderr).unwrap();
    let lines: Vec<&str> = stderr
        .lines()
        .filter(|l| l.starts_with("rank-actions: "))
        .collect();
    assert!(lines.len() >= 2, "{stderr}");
    assert!(lines.last().unwrap().contains("(100 %)"), "{stderr}");
    assert!(
        !stderr.contains('\r') && !stderr.contains('\u{1b}'),
        "{stderr:?}"
    );
}

#[test]
fn recordings_say_what_they_hold() {
    let dir = scratch("info");
    let episodes = dir.join("episodes.mcap");
    let glances = dir.join("glances.mcap");
    let rollout = scaffolding(&[
        "world",
        "rollout",
        "--episodes",
        "4",
        "--seed",
        "3",
        "--json",
        "--record",
        path(&episodes),
    ]);
    assert!(rollout.status.success());
    let summary: serde_json::Value = serde_json::from_slice(&rollout.stdout).unwrap();
    let out = scaffolding(&["world", "info", path(&episodes), "--json"]);
    assert!(out.status.success(), "{}", first_line(&out));
    let info: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(info["episodes"], 4);
    // Steps are actions in both: an episode's start is a message but no step.
    assert_eq!(info["steps"], summary["steps"]);
    let mean = info["mean_episode_length"].as_f64().unwrap();
    assert!((mean - summary["mean_episode_length"].as_f64().unwrap()).abs() < 1e-9);
    assert!(
        info["schemas"]
            .to_string()
            .contains("scaffolding.WorldStep")
    );
    assert!(
        scaffolding(&[
            "tactile",
            "record",
            "--grid",
            "2x2",
            "--out",
            path(&glances)
        ])
        .status
        .success()
    );
    refused(
        &["tactile", "info", path(&episodes)],
        &format!(
            "error: {} holds world episodes, not tactile glances (see `scaffolding world info`)",
            episodes.display()
        ),
    );
    refused(
        &["world", "info", path(&glances)],
        &format!(
            "error: {} holds tactile glances, not world episodes (see `scaffolding tactile info`)",
            glances.display()
        ),
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

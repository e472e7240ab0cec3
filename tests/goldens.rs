//! Golden outputs: the exact results of fixed-seed runs of every pipeline.
//!
//! Contract: a refactoring leaves every digest in `tests/goldens.json` unchanged. Each case runs
//! the command-line tool with fixed arguments and hashes what it prints (JSON with its timing
//! fields removed) or, for recordings, every message payload of the MCAP file it writes. A
//! change of any number, however small, changes the digest.
//!
//! When a change of results is deliberate (a physics fix, a new learner default), rerun with
//! `SCAFFOLDING_UPDATE_GOLDENS=1 cargo test --release --test goldens`, check the diff of
//! `tests/goldens.json` and say in the commit why the results changed.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use xxhash_rust::xxh3::Xxh3;

const GOLDENS: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/tests/goldens.json");

const SCENARIOS: [&str; 3] = ["single-object", "extension-of-reach", "tool-centered"];
const FRAMES: [&str; 6] = [
    "world",
    "tool-fixpoint",
    "target-tool-goal",
    "tool-centroid",
    "target-tool",
    "goal-tool",
];

fn run(args: &[&str]) -> Vec<u8> {
    let out = Command::new(env!("CARGO_BIN_EXE_scaffolding"))
        .args(args)
        .output()
        .expect("the binary runs");
    assert!(
        out.status.success(),
        "scaffolding {}: {}",
        args.join(" "),
        String::from_utf8_lossy(&out.stderr)
    );
    out.stdout
}

/// Removes what depends on the machine's speed: wall times and rates.
fn without_timings(value: &mut serde_json::Value) {
    match value {
        serde_json::Value::Object(map) => {
            map.retain(|key, _| !(key.contains("seconds") || key.contains("per_s")));
            map.values_mut().for_each(without_timings);
        }
        serde_json::Value::Array(items) => items.iter_mut().for_each(without_timings),
        _ => {}
    }
}

fn json_digest(args: &[&str]) -> String {
    let mut value: serde_json::Value =
        serde_json::from_slice(&run(args)).expect("valid JSON on stdout");
    without_timings(&mut value);
    format!(
        "{:016x}",
        xxhash_rust::xxh3::xxh3_64(value.to_string().as_bytes())
    )
}

fn recording_digest(path: &Path) -> String {
    let bytes = std::fs::read(path).expect("the recording exists");
    let mut hasher = Xxh3::new();
    for message in mcap::MessageStream::new(&bytes).expect("an MCAP file") {
        let message = message.expect("a readable message");
        hasher.update(message.channel.topic.as_bytes());
        hasher.update(&message.log_time.to_le_bytes());
        hasher.update(&message.data);
    }
    format!("{:016x}", hasher.digest())
}

fn current() -> BTreeMap<String, String> {
    let mut goldens = BTreeMap::new();
    for scenario in SCENARIOS {
        for frame in FRAMES {
            let args = [
                "world",
                "rollout",
                "--scenario",
                scenario,
                "--frame",
                frame,
                "--episodes",
                "20",
                "--seed",
                "3",
                "--threads",
                "2",
                "--json",
            ];
            goldens.insert(format!("rollout/{scenario}/{frame}"), json_digest(&args));
        }
    }
    let rank = [
        "rank-actions",
        "--samples",
        "5000",
        "--transitions",
        "10000",
        "--repeats",
        "2",
        "--cells",
        "50,200",
        "--format",
        "json",
    ];
    goldens.insert("rank-actions".into(), json_digest(&rank));
    for repr in ["fsr", "rbf"] {
        let train = [
            "train-linear",
            "--scenario",
            "single-object",
            "--repr",
            repr,
            "--steps",
            "20000",
            "--eval-points",
            "4",
            "--eval-episodes",
            "20",
            "--runs",
            "2",
            "--threads",
            "2",
            "--json",
        ];
        goldens.insert(format!("train-linear/{repr}"), json_digest(&train));
    }
    let skill = [
        "train-linear",
        "--curriculum",
        "strategy-4",
        "--n-source",
        "3",
        "--cluster-samples",
        "500",
        "--steps",
        "20000",
        "--eval-points",
        "4",
        "--eval-episodes",
        "20",
        "--runs",
        "2",
        "--threads",
        "2",
        "--json",
    ];
    goldens.insert("train-linear/strategy-4".into(), json_digest(&skill));
    let dir = std::env::temp_dir().join(format!("scaffolding-goldens-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for model in ["patch", "point"] {
        let path = dir.join(format!("grid-{model}.mcap"));
        run(&[
            "tactile",
            "record",
            "--grid",
            "11x11",
            "--model",
            model,
            "--out",
            path.to_str().unwrap(),
        ]);
        goldens.insert(format!("tactile/grid/{model}"), recording_digest(&path));
    }
    let episodes = dir.join("episodes.mcap");
    run(&[
        "world",
        "rollout",
        "--episodes",
        "3",
        "--seed",
        "7",
        "--record",
        episodes.to_str().unwrap(),
    ]);
    goldens.insert("world/recording".into(), recording_digest(&episodes));
    std::fs::remove_dir_all(&dir).unwrap();
    goldens
}

#[test]
fn every_pipeline_reproduces_its_golden_output() {
    let now = current();
    if std::env::var_os("SCAFFOLDING_UPDATE_GOLDENS").is_some() {
        let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
        std::fs::write(GOLDENS, text).unwrap();
        return;
    }
    let text = std::fs::read_to_string(GOLDENS).expect("tests/goldens.json exists");
    let golden: BTreeMap<String, String> = serde_json::from_str(&text).unwrap();
    let changed: Vec<String> = golden
        .keys()
        .chain(now.keys())
        .collect::<std::collections::BTreeSet<_>>()
        .into_iter()
        .filter(|key| golden.get(*key) != now.get(*key))
        .map(|key| format!("{key}: {:?} -> {:?}", golden.get(key), now.get(key)))
        .collect();
    assert!(
        changed.is_empty(),
        "results changed:\n{}\nIf this is deliberate, rerun with SCAFFOLDING_UPDATE_GOLDENS=1 \
         and say in the commit why.",
        changed.join("\n")
    );
}

//! Golden outputs: the exact results of fixed-seed runs of every pipeline, and the exact
//! states of fixed scenes.
//!
//! Contract: a refactoring leaves every entry of `tests/goldens.json` unchanged. Pipelines:
//! each runs the command-line tool with fixed arguments and hashes what it prints (JSON with
//! its timing fields removed) or, for recordings, every message payload of the MCAP file it
//! writes; a change of any number, however small, changes the digest. Scenes (`scene/…`,
//! `glance/…`): fixed start states and actions of the world, one per scenario (the tool
//! pushing the target, pulling it with the hook, squeezing it against a wall), and one tactile
//! glance per contact model; their whole end state is kept in plain numbers (poses, 12-bit
//! taxel levels), so a failure names the numbers that moved.
//!
//! When a change of results is deliberate (a physics fix, a new learner default), rerun with
//! `SCAFFOLDING_UPDATE_GOLDENS=1 cargo test --release --test integration goldens`, check the diff of
//! `tests/goldens.json` and say in the commit why the results changed.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use std::sync::Mutex;

use scaffolding::tactile::{
    ControllerConfig, LEVELS, Model, STIMULI, SensorConfig, SensorPose, Simulator, object_index,
};
use scaffolding::world2d::{DOMAIN_HALF, RANGE_RADIUS, Scenario, Task, World, WorldConfig};
use serde_json::{Value, json};
use xxhash_rust::xxh3::Xxh3;

use crate::common::scaffolding;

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
    let out = scaffolding(args);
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

fn pipelines() -> BTreeMap<String, Value> {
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
            goldens.insert(
                format!("rollout/{scenario}/{frame}"),
                json_digest(&args).into(),
            );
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
    goldens.insert("rank-actions".into(), json_digest(&rank).into());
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
        goldens.insert(format!("train-linear/{repr}"), json_digest(&train).into());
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
    goldens.insert("train-linear/strategy-4".into(), json_digest(&skill).into());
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
        goldens.insert(
            format!("tactile/grid/{model}"),
            recording_digest(&path).into(),
        );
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
    goldens.insert("world/recording".into(), recording_digest(&episodes).into());
    std::fs::remove_dir_all(&dir).unwrap();
    goldens
}

/// A fixed scene: a start task, the actions taken from it (no action noise), and what the
/// scene must show whatever the exact numbers are.
struct Scene {
    name: &'static str,
    scenario: Scenario,
    task: [f32; 6],
    actions: &'static [usize],
    shows: fn(&World, &[Step]) -> Result<(), String>,
}

/// What one step did, as the goldens keep it.
struct Step {
    reward: f32,
    touched: bool,
}

/// Actions of the scenes (frame `world`: axis 1 is +x, axis 2 is +y).
const SELECT_M1: usize = 2;
const MOVE_PLUS_X: usize = 7;
const MOVE_MINUS_X: usize = 8;
const ROTATE_PLUS: usize = 6;

const SCENES: [Scene; 3] = [
    // The arm's tip pushes the target along +x, then the tool turns against it.
    Scene {
        name: "single-object/push",
        scenario: Scenario::SingleObject,
        task: [3.5, -0.357, 0.0, 0.0, 0.0, 0.0],
        actions: &[
            SELECT_M1,
            MOVE_PLUS_X,
            MOVE_PLUS_X,
            MOVE_PLUS_X,
            ROTATE_PLUS,
            MOVE_PLUS_X,
        ],
        shows: |world, steps| {
            let pushed = world.target().position.x - 3.5;
            (steps.iter().any(|s| s.touched) && pushed > 1.0)
                .then_some(())
                .ok_or(format!("the tool did not push the target (moved {pushed})"))
        },
    },
    // The target lies outside the range above the arm, the hook beyond it: pulling the tool
    // towards O drags the target into the range.
    Scene {
        name: "extension-of-reach/pull",
        scenario: Scenario::ExtensionOfReach,
        task: [11.4, 0.7, 0.0, 10.85, 0.0, 0.0],
        actions: &[
            SELECT_M1,
            MOVE_MINUS_X,
            MOVE_MINUS_X,
            MOVE_MINUS_X,
            MOVE_MINUS_X,
        ],
        shows: |world, steps| {
            let reach = world.target().position.length();
            (steps.iter().any(|s| s.touched) && reach < RANGE_RADIUS)
                .then_some(())
                .ok_or(format!(
                    "the hook did not pull the target into the range ({reach})"
                ))
        },
    },
    // The arm's tip squeezes the target against the wall at x = 15, which stops both.
    Scene {
        name: "tool-centered/wall",
        scenario: Scenario::ToolCentered,
        task: [14.0, -0.357, 0.0, 11.15, 0.0, 0.0],
        // Tool-Centered has no target selection: M1 is action 1, +x is action 6.
        actions: &[1, 6, 6, 6],
        // Squeezed by the arm, the target sinks a little into the wall (rapier's contacts
        // are soft): 0.13 here, so up to a quarter of a unit counts as stopped at the wall.
        shows: |world, _| {
            let edge = world.target().position.x + 0.5;
            (edge > DOMAIN_HALF - 0.1 && edge < DOMAIN_HALF + 0.25)
                .then_some(())
                .ok_or(format!(
                    "the target did not end at the wall (its edge at {edge})"
                ))
        },
    },
];

fn scene_goldens() -> BTreeMap<String, Value> {
    let mut goldens = BTreeMap::new();
    for scene in &SCENES {
        let config = WorldConfig {
            scenario: scene.scenario,
            frame: scaffolding::world2d::Frame::World,
            action_noise: 0.0,
            contact_reward: true,
            ..WorldConfig::default()
        };
        let mut world = World::new(config, 0).unwrap();
        world.reset_to(Task::from_array(scene.task)).unwrap();
        let steps: Vec<Step> = scene
            .actions
            .iter()
            .map(|&a| {
                let step = world.step(a).unwrap();
                Step {
                    reward: step.reward,
                    touched: world.contacted(),
                }
            })
            .collect();
        if let Err(why) = (scene.shows)(&world, &steps) {
            panic!("scene {} no longer shows what it is for: {why}", scene.name);
        }
        let state = world.current_task().to_array();
        goldens.insert(
            format!("scene/{}", scene.name),
            json!({
                "target": &state[..3],
                "tool": &state[3..],
                "selected": format!("{:?}", world.selected()),
                "steps": world.steps(),
                "contacted": world.contacted(),
                "rewards": steps.iter().map(|s| s.reward).collect::<Vec<_>>(),
                "distances": world.distances(),
            }),
        );
    }
    for model in [Model::Patch, Model::Point] {
        let sensor = SensorConfig {
            model,
            ..SensorConfig::default()
        };
        let sim = Simulator::new(sensor, ControllerConfig::default()).unwrap();
        let object = object_index("edge").unwrap();
        let glance = sim
            .glance(object, SensorPose::new(0.2, 0.3).unwrap(), 7)
            .unwrap();
        let top = (LEVELS - 1) as f32;
        let rows: Vec<String> = glance
            .pressure
            .chunks(sim.sensor().taxels)
            .map(|row| {
                let levels: Vec<String> = row
                    .iter()
                    .map(|p| format!("{:4}", (p * top).round()))
                    .collect();
                levels.join(" ")
            })
            .collect();
        goldens.insert(
            format!("glance/{}/{}", STIMULI[object].name, model.name()),
            json!({"event": glance.event.name(), "depth": glance.depth, "levels": rows}),
        );
    }
    goldens
}

/// The leaves of `value` (`path = number`), for saying which numbers of an entry changed.
fn leaves(value: &Value, path: String, out: &mut BTreeMap<String, Value>) {
    match value {
        Value::Object(map) => map
            .iter()
            .for_each(|(k, v)| leaves(v, format!("{path}.{k}"), out)),
        Value::Array(items) => items
            .iter()
            .enumerate()
            .for_each(|(i, v)| leaves(v, format!("{path}[{i}]"), out)),
        leaf => {
            out.insert(path, leaf.clone());
        }
    }
}

/// What differs between two versions of an entry, leaf by leaf.
fn changes(key: &str, golden: Option<&Value>, now: Option<&Value>) -> Vec<String> {
    let (mut old, mut new) = (BTreeMap::new(), BTreeMap::new());
    if let Some(v) = golden {
        leaves(v, key.to_owned(), &mut old);
    }
    if let Some(v) = now {
        leaves(v, key.to_owned(), &mut new);
    }
    old.keys()
        .chain(new.keys())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .filter(|path| old.get(*path) != new.get(*path))
        .map(|path| {
            let show = |v: Option<&Value>| v.map_or("(none)".into(), Value::to_string);
            format!("{path}: {} -> {}", show(old.get(path)), show(new.get(path)))
        })
        .collect()
}

/// Serialises the read-modify-write of `tests/goldens.json` by the tests of this file.
static FILE: Mutex<()> = Mutex::new(());

/// Whether an entry belongs to the scenes rather than the pipelines.
fn is_scene(key: &str) -> bool {
    key.starts_with("scene/") || key.starts_with("glance/")
}

/// Compares the entries `now` with the committed entries of its part of the file (`mine`),
/// or with `SCAFFOLDING_UPDATE_GOLDENS` set, writes them in their place.
fn check(mine: fn(&str) -> bool, now: BTreeMap<String, Value>) {
    assert!(now.keys().all(|key| mine(key)));
    let _file = FILE.lock().unwrap_or_else(|e| e.into_inner());
    let text = std::fs::read_to_string(GOLDENS).expect("tests/goldens.json exists");
    let mut all: BTreeMap<String, Value> = serde_json::from_str(&text).unwrap();
    if std::env::var_os("SCAFFOLDING_UPDATE_GOLDENS").is_some() {
        all.retain(|key, _| !mine(key));
        all.extend(now);
        let text = serde_json::to_string_pretty(&all).unwrap() + "\n";
        std::fs::write(GOLDENS, text).unwrap();
        return;
    }
    all.retain(|key, _| mine(key));
    let changed: Vec<String> = all
        .keys()
        .chain(now.keys())
        .collect::<BTreeSet<_>>()
        .into_iter()
        .flat_map(|key| changes(key, all.get(key), now.get(key)))
        .collect();
    assert!(
        changed.is_empty(),
        "results changed:\n{}\nIf this is deliberate, rerun with SCAFFOLDING_UPDATE_GOLDENS=1 \
         cargo test --release --test integration goldens, check the diff of tests/goldens.json and say in \
         the commit why.",
        changed.join("\n")
    );
}

#[test]
fn every_pipeline_reproduces_its_golden_output() {
    check(|key| !is_scene(key), pipelines());
}

#[test]
fn fixed_scenes_end_in_their_golden_states() {
    check(is_scene, scene_goldens());
}

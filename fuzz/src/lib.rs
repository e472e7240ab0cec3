//! The property each fuzz target checks, one function per target of `fuzz_targets/`. libFuzzer
//! feeds them new inputs (`scripts/fuzz`); the root package's `tests/integration/fuzz_corpus.rs`
//! replays every committed input of `corpus/` through them with `cargo test` on the stable
//! toolchain, so the corpus and its regression inputs are checked on every change without a
//! nightly build. A property returns normally or panics: the panic is the finding.

use std::collections::BTreeMap;
use std::io::Cursor;

use scaffolding::infotheory::MiConfig;
use scaffolding::logged::{rank_transitions, read_transitions};
use scaffolding::recording::Recording;
use scaffolding::tactile::PoseIndex;
use scaffolding::world2d::{
    self, AGENT_SIZE, Batch, BatchBuffers, DISTANCE_DIM, Scenario, Task, World, WorldConfig, state,
};

/// The MCAP reader, strict and in recovery mode: any bytes are a recording or a
/// `RecordingError`; recovery keeps the messages before the first damage, agrees with the
/// strict read on an undamaged file, and what either read decodes as glances and world steps
/// or fails with a typed error.
pub fn mcap(bytes: &[u8]) {
    let strict = Recording::from_bytes(bytes);
    let recovered = Recording::recover_bytes(bytes);
    match (&strict, &recovered.damage) {
        (Ok(recording), None) => {
            assert_eq!(
                recording.message_count(),
                recovered.recording.message_count()
            );
        }
        (Err(_), Some(damage)) => {
            let _ = damage.to_string();
        }
        _ => panic!("the strict read and the recovery disagree on whether the bytes are damaged"),
    }
    for recording in strict.iter().chain([&recovered.recording]) {
        let _ = recording.schemas();
        let _ = recording.metadata();
        let _ = recording.glances();
        let _ = recording.world_steps(AGENT_SIZE);
    }
}

/// The `.npz` reader of logged transitions (`rank-actions --transitions`): any bytes are
/// transitions or a `LoggedError`; an archive it accepts has every entry intact (each reads to
/// its end with its CRC-32 matching) and consistent `action_set` and `action` entries (every
/// action set logs every action `0..A`, A = the largest action + 1); small readable ones are
/// also ranked, which checks the arrays against each other.
pub fn npz_transitions(bytes: &[u8]) {
    let Ok(t) = read_transitions(Cursor::new(bytes), "fuzz.npz") else {
        return;
    };
    let mut archive = zip::ZipArchive::new(Cursor::new(bytes)).expect("an accepted zip archive");
    for i in 0..archive.len() {
        let mut entry = archive
            .by_index(i)
            .expect("an entry of an accepted archive");
        let name = entry.name().to_owned();
        std::io::copy(&mut entry, &mut std::io::sink())
            .unwrap_or_else(|e| panic!("accepted with a damaged entry {name}: {e}"));
    }
    let actions = t.action.iter().max().map_or(0, |&m| u64::from(m) + 1);
    let mut logged: BTreeMap<u32, std::collections::BTreeSet<u32>> = BTreeMap::new();
    for (&set, &action) in t.action_set.iter().zip(&t.action) {
        logged.entry(set).or_default().insert(action);
    }
    for (set, set_actions) in logged {
        assert_eq!(
            set_actions.len() as u64,
            actions,
            "accepted action set {set}, which logs {} of the {actions} actions",
            set_actions.len()
        );
    }
    if t.action.len() <= 64 {
        let _ = rank_transitions(
            &t.state,
            &t.action,
            &t.next_state,
            &t.action_set,
            &[2],
            1,
            &MiConfig::default(),
            0,
        );
    }
}

/// The tactile dataset reader (`scaffolding.tactile.GlanceFile`): the glances of any bytes,
/// read in recovery mode, index by pose and answer nearest-glance queries, or fail with a
/// typed error.
pub fn tactile_dataset(bytes: &[u8]) {
    let Ok(glances) = Recording::recover_bytes(bytes).recording.glances() else {
        return;
    };
    // Labels as `GlanceFile` assigns them: the index of the object's name among the sorted ones.
    let mut labels = BTreeMap::new();
    for g in &glances {
        labels.entry(g.object.as_str()).or_insert(0);
    }
    for (i, label) in labels.values_mut().enumerate() {
        *label = i;
    }
    let poses = glances
        .iter()
        .map(|g| (labels[g.object.as_str()], f64::from(g.x), f64::from(g.phi)));
    let Ok(index) = PoseIndex::new(labels.len(), poses) else {
        return;
    };
    for g in glances.iter().take(16) {
        let object = labels[g.object.as_str()];
        let k = index
            .nearest(object, f64::from(g.x), f64::from(g.phi))
            .expect("a recorded object");
        assert!(k < glances.len());
        let _ = index.nearest(object, -f64::from(g.phi), 2.0 * f64::from(g.x));
    }
}

/// Task parsing (`reset(options={"task": ...})`): any six reals are a task a world starts
/// from and steps through every action, or an `InvalidTask` error.
pub fn task(bytes: &[u8]) {
    let Some((&choice, rest)) = bytes.split_first() else {
        return;
    };
    let values: Vec<f64> = rest
        .chunks_exact(8)
        .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
        .collect();
    let Ok(task) = Task::from_reals(&values) else {
        return;
    };
    let scenario = [
        Scenario::SingleObject,
        Scenario::ExtensionOfReach,
        Scenario::ToolCentered,
    ][usize::from(choice % 3)];
    let config = WorldConfig {
        scenario,
        action_noise: 0.0,
        ..WorldConfig::default()
    };
    let mut world = World::new(config, u64::from(choice)).unwrap();
    if world.reset_to(task).is_err() {
        return;
    }
    // Every action from every picking location: select one, then each manipulation.
    let n = config.n_actions();
    let selections = if scenario == Scenario::ToolCentered {
        1..4
    } else {
        1..5
    };
    for select in selections {
        for action in 0..n {
            world.step(select).expect("a valid action steps");
            match world.step(action) {
                Ok(_) | Err(world2d::Error::NonFinite) => {}
                Err(e) => panic!("action {action} failed: {e}"),
            }
        }
    }
}

/// The decoding behind pickling a world or a batch (`__setstate__` bytes): any bytes are a
/// world that steps, observes and renders like a fresh one, or an `InvalidState` error.
pub fn world_state(bytes: &[u8]) {
    if let Ok(world) = state::decode::<World>(bytes, 1, "world") {
        let mut pixels = vec![0; AGENT_SIZE * AGENT_SIZE];
        for action in 0..world.config().n_actions() {
            let mut world = world.clone();
            world
                .step(action)
                .expect("a valid action steps a decoded world");
            let _ = world.distances();
            let _ = world.action_mask();
            world
                .render_agent(&mut pixels)
                .expect("a decoded world renders");
        }
    }
    if let Ok(mut batch) = state::decode::<Batch>(bytes, 1, "batch") {
        let n = batch.len();
        let mut distances = vec![0.0; n * DISTANCE_DIM];
        let (mut rewards, mut executed) = (vec![0.0; n], vec![0; n]);
        let (mut terminated, mut truncated, mut contact) =
            (vec![false; n], vec![false; n], vec![false; n]);
        let actions: Vec<u32> = (0..n as u32).map(|i| i % 10).collect();
        batch
            .step(
                &actions,
                BatchBuffers {
                    distances: &mut distances,
                    images: None,
                    rewards: &mut rewards,
                    terminated: &mut terminated,
                    truncated: &mut truncated,
                    executed: &mut executed,
                    first_contact: &mut contact,
                },
            )
            .expect("a decoded batch steps");
    }
}

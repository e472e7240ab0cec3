//! Recorded world episodes: the recording does not change the run, reads back step by step,
//! and its bytes depend only on the run, not on the thread count.

use scaffolding::recording::{ChunkLimits, Provenance, Recording, RecordingWriter};
use scaffolding::rollout::{random_rollout, record_rollout};
use scaffolding::world2d::{AGENT_SIZE, WorldConfig};

fn record(threads: usize, path: &std::path::Path) -> scaffolding::rollout::RolloutSummary {
    let provenance = Provenance {
        command: "recording_world".into(),
        seed: 11,
        ..Provenance::default()
    };
    let mut writer = RecordingWriter::create(path, &provenance, ChunkLimits::default()).unwrap();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let summary = pool
        .install(|| record_rollout(WorldConfig::default(), 40, 11, &mut writer))
        .unwrap();
    writer.finish().unwrap();
    summary
}

#[test]
fn recorded_rollouts_read_back_and_are_reproducible() {
    let dir = std::env::temp_dir().join(format!("recording-world-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (one, two) = (dir.join("one.mcap"), dir.join("two.mcap"));
    let summary = record(1, &one);
    record(2, &two);
    let plain = random_rollout(WorldConfig::default(), 40, 11).unwrap();
    assert_eq!(summary.digest, plain.digest);
    assert_eq!(std::fs::read(&one).unwrap(), std::fs::read(&two).unwrap());

    let steps = Recording::open(&one)
        .unwrap()
        .world_steps(AGENT_SIZE)
        .unwrap();
    // Every episode: its start state, then one record per step.
    assert_eq!(steps.len() as u64, summary.steps + summary.episodes as u64);
    let mut expected = (0u64, 0u32);
    for (step, image) in &steps {
        assert_eq!((step.episode, step.step), expected);
        assert_eq!(step.action.is_none(), step.step == 0);
        assert_eq!(image.len(), AGENT_SIZE * AGENT_SIZE);
        expected = if step.terminated || step.truncated {
            (expected.0 + 1, 0)
        } else {
            (expected.0, expected.1 + 1)
        };
    }
    assert_eq!(expected, (40, 0));
    assert!(steps.iter().any(|(_, image)| image.iter().any(|&p| p > 0)));
    std::fs::remove_dir_all(&dir).unwrap();
}

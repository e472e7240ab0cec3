//! A recording process killed mid-way (SIGKILL) leaves `FILE.partial`, never `FILE`, and every
//! chunk it finished reads back, identical to the start of an uninterrupted recording.

use std::path::Path;
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use scaffolding::recording::{Recording, RecordingError, partial_path};
use scaffolding::world2d::AGENT_SIZE;

fn rollout(episodes: &str, out: &Path) -> Command {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_scaffolding"));
    cmd.args(["world", "rollout", "--seed", "5", "--threads", "1"])
        .args(["--episodes", episodes, "--record"])
        .arg(out)
        .stdout(Stdio::null())
        .stderr(Stdio::null());
    cmd
}

#[test]
fn a_killed_recording_recovers_its_flushed_chunks() {
    let dir = std::env::temp_dir().join(format!("recording-kill-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("run.mcap");
    let partial = partial_path(&file);

    let mut child = rollout("1000000", &file).spawn().unwrap();
    // Wait until a few chunks (~1 MiB each) are on disk, then kill without warning.
    let deadline = Instant::now() + Duration::from_secs(120);
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) < 3 << 20 {
        assert!(Instant::now() < deadline, "the recording did not grow");
        assert!(
            child.try_wait().unwrap().is_none(),
            "the recording ended early"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    assert!(!file.exists(), "a killed recording must not look finished");

    let recovered = Recording::recover(&partial).unwrap();
    assert!(
        matches!(recovered.damage, Some(RecordingError::Truncated { .. })),
        "{:?}",
        recovered.damage
    );
    assert!(Recording::open(&partial).is_err());
    let steps = recovered.recording.world_steps(AGENT_SIZE).unwrap();
    // At least the three chunks that were on disk, ~100 steps each.
    assert!(steps.len() >= 200, "only {} steps recovered", steps.len());

    // The recovered steps are the start of the same run recorded to the end.
    let reference = dir.join("reference.mcap");
    let episodes = steps.last().unwrap().0.episode + 1;
    let status = rollout(&episodes.to_string(), &reference).status().unwrap();
    assert!(status.success());
    let full = Recording::open(&reference)
        .unwrap()
        .world_steps(AGENT_SIZE)
        .unwrap();
    assert!(full.len() >= steps.len());
    assert!(
        steps.iter().zip(&full).all(|(a, b)| a == b),
        "recovered steps differ from an uninterrupted run"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

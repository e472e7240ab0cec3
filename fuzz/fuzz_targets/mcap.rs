//! The MCAP reader, strict and in recovery mode: any bytes are a recording or a
//! `RecordingError`; recovery keeps the messages before the first damage, agrees with the
//! strict read on an undamaged file, and what either read decodes as glances and world steps
//! or fails with a typed error.
#![no_main]

use libfuzzer_sys::fuzz_target;
use scaffolding::recording::Recording;
use scaffolding::world2d::AGENT_SIZE;

fuzz_target!(|bytes: &[u8]| {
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
});

//! Damaged recordings: a glance file cut at every byte, or with a byte flipped anywhere, reads
//! as a typed error (never a panic, never silently wrong data), and recovery returns exactly
//! the glances of the intact chunks.

use proptest::prelude::*;
use scaffolding::recording::{
    ChunkLimits, Glance, Provenance, Recording, RecordingError, RecordingWriter, TACTILE_TAXELS,
};

const GLANCES: usize = 24;
/// Four glances (eight messages) per chunk: six chunks.
const LIMITS: ChunkLimits = ChunkLimits {
    messages: 8,
    bytes: 1 << 20,
};

fn glance(i: usize) -> Glance {
    let mut pressure = [0.0f32; TACTILE_TAXELS];
    for (t, p) in pressure.iter_mut().enumerate() {
        *p = ((t * 7 + i) % 13) as f32 / 12.0;
    }
    Glance {
        object: ["flat", "edge", "ridge"][i % 3].to_string(),
        x: i as f32 / GLANCES as f32 * 2.0 - 1.0,
        phi: (i as f32 - 12.0) * 0.05,
        event: if i.is_multiple_of(5) {
            "no-contact"
        } else {
            "tactile"
        }
        .to_string(),
        depth: i as f32 * 0.1,
        pressure,
    }
}

fn glances() -> Vec<Glance> {
    (0..GLANCES).map(glance).collect()
}

fn file() -> &'static [u8] {
    static BYTES: std::sync::OnceLock<Vec<u8>> = std::sync::OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("recording-damage-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("glances.mcap");
        let provenance = Provenance {
            command: "recording_damage".into(),
            seed: 7,
            ..Provenance::default()
        };
        let mut writer = RecordingWriter::create(&path, &provenance, LIMITS).unwrap();
        for g in glances() {
            writer.write_glance(&g).unwrap();
        }
        writer.finish().unwrap();
        let bytes = std::fs::read(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        bytes
    })
}

/// Recovery keeps whole glances, in order, and only real ones.
fn assert_prefix(bytes: &[u8]) -> usize {
    let recovered = Recording::recover_bytes(bytes);
    let found = recovered
        .recording
        .glances()
        .expect("recovered messages pair up");
    let expected = glances();
    if let Some(i) = (0..found.len()).find(|&i| found[i] != expected[i]) {
        panic!(
            "recovered glance {i} differs: {} at x {} instead of {} at x {}",
            found[i].object, found[i].x, expected[i].object, expected[i].x
        );
    }
    found.len()
}

#[test]
fn the_intact_file_reads_back() {
    let recording = Recording::from_bytes(file()).unwrap();
    assert_eq!(recording.glances().unwrap(), glances());
    assert_eq!(recording.metadata()["seed"], "7");
    assert_eq!(
        recording.schemas(),
        ["foxglove.RawImage", "scaffolding.Glance"]
    );
}

#[test]
fn a_file_cut_anywhere_is_truncated_and_recovers_chunk_by_chunk() {
    let bytes = file();
    let mut previous = 0;
    let mut counts = std::collections::BTreeSet::new();
    for cut in 0..bytes.len() {
        match Recording::from_bytes(&bytes[..cut]) {
            Err(RecordingError::Truncated {
                recovered_messages, ..
            }) => assert_eq!(recovered_messages % 2, 0, "cut at {cut}"),
            other => panic!("cut at {cut}: {other:?}"),
        }
        let n = assert_prefix(&bytes[..cut]);
        assert!(
            n >= previous,
            "cut at {cut}: fewer glances than a shorter cut"
        );
        assert_eq!(n % 4, 0, "cut at {cut}: recovered a partial chunk");
        previous = n;
        counts.insert(n);
    }
    // Every chunk boundary was seen: 0, 4, …, 24 glances.
    assert_eq!(
        counts.into_iter().collect::<Vec<_>>(),
        [0, 4, 8, 12, 16, 20, 24]
    );
}

#[test]
fn a_flipped_byte_anywhere_is_an_error() {
    let bytes = file();
    for offset in 0..bytes.len() {
        for mask in [0x01u8, 0x80, 0xff] {
            let mut damaged = bytes.to_vec();
            damaged[offset] ^= mask;
            match Recording::from_bytes(&damaged) {
                Err(RecordingError::Corrupt { .. } | RecordingError::Truncated { .. }) => {}
                other => panic!("flip {mask:#04x} at {offset}: {other:?}"),
            }
            let found = std::panic::catch_unwind(|| assert_prefix(&damaged));
            assert!(found.is_ok(), "flip {mask:#04x} at {offset}");
        }
    }
}

/// Found by fuzzing (`fuzz/`, target `mcap`): a chunk whose uncompressed size is damaged to
/// 512 MiB made the reader allocate it before decompressing. It is rejected by its length.
#[test]
fn a_chunk_claiming_a_huge_uncompressed_size_is_rejected_before_it_is_allocated() {
    let mut damaged = file().to_vec();
    // The records after the 8-byte magic: opcode, u64 length, body. A chunk (0x06) starts with
    // message start and end times, then its uncompressed size.
    let mut at = 8;
    while damaged[at] != 0x06 {
        at += 9 + u64::from_le_bytes(damaged[at + 1..at + 9].try_into().unwrap()) as usize;
    }
    damaged[at + 25..at + 33].copy_from_slice(&(512u64 << 20).to_le_bytes());
    match Recording::from_bytes(&damaged) {
        Err(RecordingError::Corrupt { reason, .. }) => {
            assert!(reason.contains("exceeds limit"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
}

/// Found by fuzzing (`fuzz/`, target `mcap`): a record in an uncompressed chunk that claims
/// more bytes than the chunk has left made the mcap crate subtract with overflow (a panic with
/// overflow checks, wrapping and reading past the chunk without). The read stops before it.
#[test]
fn a_record_overrunning_its_uncompressed_chunk_is_an_error() {
    let bytes = include_bytes!("../../fuzz/corpus/mcap/chunk-record-overruns-chunk.mcap");
    match Recording::from_bytes(bytes) {
        Err(RecordingError::Corrupt { reason, .. }) => {
            assert!(reason.contains("uncompressed chunk"), "{reason}");
        }
        other => panic!("{other:?}"),
    }
    let recovered = Recording::recover_bytes(bytes);
    assert!(recovered.damage.is_some());
}

/// Found by fuzzing the watch above: a record in an uncompressed chunk claiming `u64::MAX`
/// bytes made the watch itself overflow (`fuzz/` replays this input with overflow checks).
#[test]
fn a_record_claiming_every_byte_there_is_is_an_error() {
    let bytes = include_bytes!("../../fuzz/corpus/mcap/chunk-record-claims-u64-max.mcap");
    assert!(Recording::from_bytes(bytes).is_err());
    assert!(Recording::recover_bytes(bytes).damage.is_some());
}

/// Found by fuzzing the watch above: a file ending right after an overrunning record's
/// header stopped the read with a panic instead of the error.
#[test]
fn a_file_ending_after_an_overrunning_record_is_an_error() {
    let bytes = include_bytes!("../../fuzz/corpus/mcap/chunk-record-overrun-at-the-end.mcap");
    assert!(Recording::from_bytes(bytes).is_err());
    assert!(Recording::recover_bytes(bytes).damage.is_some());
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(512))]

    /// Several flipped bytes and a cut together: still a typed error and a clean prefix.
    #[test]
    fn random_damage_is_an_error(
        flips in proptest::collection::vec((any::<prop::sample::Index>(), 1u8..=255), 1..8),
        cut in any::<prop::sample::Index>(),
    ) {
        let bytes = file();
        let mut damaged = bytes.to_vec();
        for (at, mask) in flips {
            damaged[at.index(bytes.len())] ^= mask;
        }
        damaged.truncate(bytes.len() - cut.index(bytes.len() / 4));
        prop_assume!(damaged[..] != bytes[..]);
        prop_assert!(Recording::from_bytes(&damaged).is_err());
        assert_prefix(&damaged);
    }
}

//! Every committed input of the fuzz corpora (`fuzz/corpus/TARGET/`: the seeds and the inputs
//! that once broke a reader), replayed through its target's property (`fuzz/src/lib.rs`) on
//! the stable toolchain. `scripts/fuzz` searches for new inputs; this replay keeps the ones
//! found failing again from coming back unnoticed.

use std::path::{Path, PathBuf};

#[path = "../../fuzz/src/lib.rs"]
mod properties;

/// A fuzz target's property: it returns or panics.
type Property = fn(&[u8]);

/// The targets and their properties; `every_fuzz_target_is_replayed` keeps the list whole.
const TARGETS: [(&str, Property); 5] = [
    ("mcap", properties::mcap),
    ("npz_transitions", properties::npz_transitions),
    ("tactile_dataset", properties::tactile_dataset),
    ("task", properties::task),
    ("world_state", properties::world_state),
];

fn fuzz_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz")
}

fn sorted_entries(dir: &Path) -> Vec<PathBuf> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|entry| entry.expect("a readable directory entry").path())
        .collect();
    entries.sort();
    entries
}

#[test]
fn every_fuzz_target_is_replayed() {
    let targets: Vec<String> = sorted_entries(&fuzz_dir().join("fuzz_targets"))
        .iter()
        .map(|path| path.file_stem().unwrap().to_string_lossy().into_owned())
        .collect();
    let replayed: Vec<&str> = TARGETS.iter().map(|(name, _)| *name).collect();
    assert_eq!(targets, replayed);
}

#[test]
fn every_corpus_input_keeps_its_targets_property() {
    let mut failures = Vec::new();
    for (target, property) in TARGETS {
        let inputs = sorted_entries(&fuzz_dir().join("corpus").join(target));
        assert!(!inputs.is_empty(), "the corpus of {target} is empty");
        for input in inputs {
            let bytes = std::fs::read(&input).expect("a readable corpus input");
            if let Err(panic) = std::panic::catch_unwind(|| property(&bytes)) {
                let why = panic
                    .downcast_ref::<String>()
                    .map(String::as_str)
                    .or_else(|| panic.downcast_ref::<&str>().copied())
                    .unwrap_or("a panic");
                failures.push(format!("{}: {why}", input.display()));
            }
        }
    }
    assert!(
        failures.is_empty(),
        "inputs that break their target:\n{}",
        failures.join("\n")
    );
}

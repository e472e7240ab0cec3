//! What the command-line tests share: running the binary and scratch directories.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the command-line tool with `args`, capturing its output.
pub fn scaffolding(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_scaffolding"))
        .args(args)
        .output()
        .expect("the binary runs")
}

/// A fresh directory for one test; `name` must be unique among the tests of this binary.
pub fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("scaffolding-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A path as a command-line argument.
pub fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

//! The integration tests of the facade and the command-line tool, one module per subject. One
//! test binary instead of one per file: each links the whole physics, so a single link keeps
//! `cargo test --release` fast. Run one subject with `cargo test --release --test integration
//! goldens`.

mod cli;
mod cli_conventions;
mod cli_tactile;
mod common;
mod fuzz_corpus;
mod goldens;
mod linear_pipeline;
mod linear_policy;
mod rank_actions;
mod recording_damage;
mod recording_kill;
mod recording_world;

//! libFuzzer's inputs to [`scaffolding_fuzz::world_state`], the property of this target.
#![no_main]

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| scaffolding_fuzz::world_state(bytes));

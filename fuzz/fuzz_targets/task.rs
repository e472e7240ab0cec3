//! libFuzzer's inputs to [`scaffolding_fuzz::task`], the property of this target.
#![no_main]

libfuzzer_sys::fuzz_target!(|bytes: &[u8]| scaffolding_fuzz::task(bytes));

//! The `.npz` reader of logged transitions (`rank-actions --transitions`): any bytes are
//! transitions or a `LoggedError`; small readable ones are also ranked, which checks the
//! arrays against each other.
#![no_main]

use std::io::Cursor;

use libfuzzer_sys::fuzz_target;
use scaffolding::infotheory::MiConfig;
use scaffolding::logged::{rank_transitions, read_transitions};

fuzz_target!(|bytes: &[u8]| {
    let Ok(t) = read_transitions(Cursor::new(bytes), "fuzz.npz") else {
        return;
    };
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
});

//! Worlds and batches as bytes: the state behind pickling (feature `serde`).
//!
//! The layout is postcard (compact, every float bit for bit): the caller's layout version,
//! then its state, which holds a [`World`] or a [`Batch`] first and whatever else the caller
//! keeps (the Python bindings add the observation encoding and a batch's last outputs).
//! Decoding is the way back for bytes from anywhere: it checks the version and, through
//! [`Restore`], every invariant stepping relies on, so a decoded world steps like a fresh one
//! or the bytes are an [`Error::InvalidState`], never a panic later.

use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::batch::Batch;
use crate::env::World;
use crate::error::Error;

/// A state that can be checked after decoding.
pub trait Restore: DeserializeOwned {
    /// Whether the decoded value upholds what stepping relies on.
    fn check(&self) -> Result<(), Error>;
}

impl Restore for World {
    fn check(&self) -> Result<(), Error> {
        self.check_restored()
    }
}

impl Restore for Batch {
    fn check(&self) -> Result<(), Error> {
        self.check_restored()
    }
}

/// `state` as bytes, after its layout `version`.
pub fn encode<T: Serialize>(state: &T, version: u32) -> Result<Vec<u8>, Error> {
    postcard::to_allocvec(&(version, state))
        .map_err(|e| Error::InvalidState(format!("cannot encode the state: {e}")))
}

/// The state in `bytes`, which must have layout `version`; `what` names it in errors.
/// Bytes after the state are ignored.
pub fn decode<T: Restore>(bytes: &[u8], version: u32, what: &str) -> Result<T, Error> {
    let invalid = |why: String| Error::InvalidState(format!("cannot decode a {what}: {why}"));
    let (found, _) = postcard::take_from_bytes::<u32>(bytes).map_err(|e| invalid(e.to_string()))?;
    if found != version {
        return Err(invalid(format!(
            "layout version {found} is not supported (expected {version})"
        )));
    }
    let (_, state): (u32, T) = postcard::from_bytes(bytes).map_err(|e| invalid(e.to_string()))?;
    state.check().map_err(|e| match e {
        Error::InvalidState(why) => invalid(why),
        e => invalid(e.to_string()),
    })?;
    Ok(state)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::action::Location;
    use crate::env::WorldConfig;

    fn world() -> World {
        let mut world = World::new(WorldConfig::default(), 5).unwrap();
        for action in [2, 7, 9, 1, 5] {
            world.step(action).unwrap();
        }
        world
    }

    #[test]
    fn a_decoded_world_has_the_same_future() {
        let mut original = world();
        let mut copy: World = decode(&encode(&original, 3).unwrap(), 3, "world").unwrap();
        for action in [3, 8, 8, 10, 0, 6] {
            assert_eq!(original.step(action), copy.step(action));
            assert_eq!(original.distances(), copy.distances());
        }
    }

    #[test]
    fn another_version_is_rejected() {
        let bytes = encode(&world(), 1).unwrap();
        let Err(err) = decode::<World>(&bytes, 2, "world") else {
            panic!("decoded")
        };
        assert!(
            err.to_string().contains("version 1 is not supported"),
            "{err}"
        );
    }

    #[test]
    fn a_tool_location_beyond_m3_is_rejected_not_a_panic_at_the_next_step() {
        let mut world = world();
        while world.selected() == Location::Home {
            world.step(2).unwrap();
        }
        let mut bytes = encode(&world, 1).unwrap();
        // The selected location is the byte pair (variant 2 = Tool, index) before the step
        // count and the contact flag, the last fields.
        let at = bytes.len() - 2 - 2;
        assert_eq!(bytes[at], 2, "Location::Tool");
        bytes[at + 1] = 7;
        let Err(err) = decode::<World>(&bytes, 1, "world") else {
            panic!("decoded")
        };
        assert!(err.to_string().contains("picking location"), "{err}");
    }

    #[test]
    fn a_cut_state_is_an_error() {
        let bytes = encode(&world(), 1).unwrap();
        for len in 0..bytes.len() {
            assert!(decode::<World>(&bytes[..len], 1, "world").is_err());
        }
    }
}

//! The last line of defence for callers that cannot unwind: a panic inside a glance becomes
//! an [`Error`] naming the pose.

use std::cell::Cell;
use std::panic::{self, AssertUnwindSafe, PanicHookInfo};
use std::sync::Once;

use crate::error::{Error, Result};
use crate::glance::SensorPose;
use crate::stimulus::STIMULI;

thread_local! {
    /// Set while this thread runs a [`catch_panic`] call.
    static GUARDED: Cell<bool> = const { Cell::new(false) };
    /// Where the last panic caught on this thread happened.
    static LOCATION: Cell<Option<String>> = const { Cell::new(None) };
}

/// Runs `call`, a simulator call for `object` at `pose`, and turns a panic inside it into
/// [`Error::Simulator`] naming the object, the pose and what panicked where.
///
/// For the Python bindings and the command line, where a panic would otherwise surface as an
/// untyped `PanicException` or end the process with status 101. A caught panic is not printed:
/// the error says everything. On first use it installs a panic hook that stays silent on a
/// thread inside this call and hands every other panic to the hook it replaced.
pub fn catch_panic<T>(
    object: usize,
    pose: SensorPose,
    call: impl FnOnce() -> Result<T>,
) -> Result<T> {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let previous = panic::take_hook();
        panic::set_hook(Box::new(move |info: &PanicHookInfo<'_>| {
            if GUARDED.get() {
                LOCATION.set(info.location().map(ToString::to_string));
            } else {
                previous(info);
            }
        }));
    });
    let outer = GUARDED.replace(true);
    // The simulator holds no state that a panic could leave half-updated.
    let result = panic::catch_unwind(AssertUnwindSafe(call));
    GUARDED.set(outer);
    result.unwrap_or_else(|payload| {
        let what = payload
            .downcast_ref::<&str>()
            .copied()
            .or_else(|| payload.downcast_ref::<String>().map(String::as_str))
            .unwrap_or("a panic");
        let message = match LOCATION.take() {
            Some(location) => format!("{what} (at {location})"),
            None => what.to_owned(),
        };
        Err(Error::Simulator {
            object: STIMULI
                .get(object)
                .map_or_else(|| format!("object {object}"), |p| p.name.to_owned()),
            x: pose.x,
            phi: pose.phi,
            message,
        })
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_an_error_naming_the_pose() {
        let pose = SensorPose::new(-0.5, 0.25).unwrap();
        let err =
            catch_panic(2, pose, || -> Result<()> { panic!("degenerate simplex") }).unwrap_err();
        let Error::Simulator {
            object,
            x,
            phi,
            message,
        } = &err
        else {
            panic!("{err:?}");
        };
        assert_eq!((object.as_str(), *x, *phi), ("cylinder", -0.5, 0.25));
        assert!(message.starts_with("degenerate simplex (at "), "{message}");
        assert!(message.contains("guard.rs"), "{message}");
        assert_eq!(
            err.to_string().lines().count(),
            1,
            "one line for the command line"
        );
        // A formatted message, and an object index past the stimuli, are reported too.
        let err = catch_panic(9, pose, || -> Result<()> { panic!("step {}", 3) }).unwrap_err();
        assert!(
            err.to_string()
                .starts_with("the simulator failed on object 9 at x = -0.5, phi = 0.25: step 3"),
            "{err}"
        );
    }

    #[test]
    fn results_and_errors_pass_through() {
        let pose = SensorPose::new(0.0, 0.0).unwrap();
        assert_eq!(catch_panic(0, pose, || Ok(7)), Ok(7));
        let bad = Error::InvalidConfig("x".into());
        assert_eq!(
            catch_panic(0, pose, || -> Result<()> { Err(bad.clone()) }),
            Err(bad)
        );
        assert!(!GUARDED.get());
    }
}

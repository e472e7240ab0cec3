//! The thesis' tuned parameters for the Extension-of-Reach scenario (Tab. B.2–B.7).

use crate::agent::{BoyanClock, Params, TraceMode, Truncation};
use crate::error::Error;
use crate::features::Repr;

const fn p(epsilon: f64, alpha0: f64, alpha_boyan: f64, gamma: f64, lambda: f64) -> Params {
    Params {
        epsilon,
        alpha0,
        alpha_boyan,
        gamma,
        lambda,
        boyan_clock: BoyanClock::Updates,
        trace: TraceMode::Watkins,
        truncation: Truncation::Terminal,
    }
}

/// (frame, FSR parameters, RBF parameters), frames named as on the command line.
const THESIS: [(&str, Params, Params); 6] = [
    // Tab. B.2.
    (
        "world",
        p(0.014, 0.622, 24.289, 0.931, 0.072),
        p(0.001, 0.069, 10.183, 0.297, 0.748),
    ),
    // Tab. B.3.
    (
        "tool-fixpoint",
        p(0.100, 0.607, 73.287, 0.967, 0.606),
        p(0.057, 0.399, 8942.364, 0.976, 0.811),
    ),
    // Tab. B.4.
    (
        "target-tool-goal",
        p(0.76, 0.913, 59.52, 0.988, 0.191),
        p(0.0572, 0.206, 6927.641, 0.930, 0.630),
    ),
    // Tab. B.5.
    (
        "tool-centroid",
        p(0.176, 0.323, 40.27, 0.982, 0.315),
        p(0.227, 0.118, 7548.765, 0.551, 0.697),
    ),
    // Tab. B.6.
    (
        "target-tool",
        p(0.997, 0.063, 10.346, 0.238, 0.534),
        p(0.035, 0.991, 15289.540, 0.940, 0.250),
    ),
    // Tab. B.7.
    (
        "goal-tool",
        p(0.089, 0.313, 40.183, 0.955, 0.329),
        p(0.019, 0.089, 4518.031, 0.927, 0.297),
    ),
];

/// The thesis' parameters for a frame (`world`, `tool-fixpoint`, `target-tool-goal`,
/// `tool-centroid`, `target-tool`, `goal-tool`) and representation.
pub fn thesis_preset(frame: &str, repr: Repr) -> Result<Params, Error> {
    THESIS
        .iter()
        .find(|(f, _, _)| *f == frame)
        .map(|&(_, fsr, rbf)| match repr {
            Repr::Fsr => fsr,
            Repr::Rbf => rbf,
        })
        .ok_or_else(|| Error::UnknownPreset {
            name: format!("{frame}/{repr}"),
            expected: thesis_preset_names().join(", "),
        })
}

/// Every thesis preset as `frame/repr`.
#[must_use]
pub fn thesis_preset_names() -> Vec<String> {
    THESIS
        .iter()
        .flat_map(|(f, _, _)| Repr::ALL.map(|r| format!("{f}/{r}")))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_preset_is_valid_and_tab_b4_is_the_default() {
        for (_, fsr, rbf) in THESIS {
            fsr.validate().unwrap();
            rbf.validate().unwrap();
        }
        assert_eq!(
            thesis_preset("target-tool-goal", Repr::Fsr).unwrap(),
            Params::default()
        );
        assert_eq!(
            thesis_preset("target-tool", Repr::Rbf).unwrap().alpha_boyan,
            15289.540
        );
        assert_eq!(thesis_preset_names().len(), 12);
        assert!(matches!(
            thesis_preset("polar", Repr::Fsr),
            Err(Error::UnknownPreset { .. })
        ));
    }
}

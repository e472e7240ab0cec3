//! Scenarios, start tasks and their sampling (§8.4, §10.1.2).

use std::f32::consts::PI;
use std::fmt;
use std::str::FromStr;

use rand::Rng;

use crate::error::Error;
use crate::geometry::{
    DOMAIN_HALF, GOAL_RADIUS, OUTSIDE_MAX, OUTSIDE_MIN, Pose, RANGE_RADIUS, TARGET_RADIUS,
    distance_to_tool, tool_corners, tool_points,
};
use crate::math::{Vec2, rotate};

/// Minimum gap between target and tool in a start configuration.
const CLEARANCE: f32 = 0.05;

/// A learning scenario: which start states are drawn and what the agent may pick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Scenario {
    /// Tool and target inside the range, target outside the goal; both may be picked.
    SingleObject,
    /// Target just outside the range, so the tool must pull it in.
    ExtensionOfReach,
    /// As Single-Object, but only the tool may be picked (10 actions).
    ToolCentered,
}

impl Scenario {
    /// All scenarios.
    pub const ALL: [Scenario; 3] = [
        Scenario::SingleObject,
        Scenario::ExtensionOfReach,
        Scenario::ToolCentered,
    ];

    /// The command-line name.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Scenario::SingleObject => "single-object",
            Scenario::ExtensionOfReach => "extension-of-reach",
            Scenario::ToolCentered => "tool-centered",
        }
    }

    /// Whether the agent may select the target's picking location.
    #[must_use]
    pub const fn target_pickable(self) -> bool {
        !matches!(self, Scenario::ToolCentered)
    }

    /// Draws a start task by rejection sampling: tool centroid uniform in the range with at
    /// least one picking location inside it, target in the scenario's region, no overlap.
    pub fn sample<R: Rng + ?Sized>(self, rng: &mut R) -> Task {
        self.sample_within(rng, OUTSIDE_MAX)
    }

    /// [`Scenario::sample`] with Extension-of-Reach targets at most `outside_max` from O
    /// (instead of [`OUTSIDE_MAX`]); `outside_max` must exceed [`OUTSIDE_MIN`].
    pub fn sample_within<R: Rng + ?Sized>(self, rng: &mut R, outside_max: f32) -> Task {
        loop {
            let tool = sample_tool(rng);
            let (r_min, r_max) = match self {
                Scenario::ExtensionOfReach => (OUTSIDE_MIN, outside_max),
                _ => (GOAL_RADIUS, RANGE_RADIUS - TARGET_RADIUS),
            };
            let target = Pose {
                position: uniform_in_annulus(rng, r_min, r_max),
                angle: uniform_angle(rng),
            };
            let task = Task { target, tool };
            if task.validate().is_ok() {
                return task;
            }
        }
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Scenario {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Scenario::ALL
            .into_iter()
            .find(|sc| sc.name() == s)
            .ok_or_else(|| Error::UnknownName {
                kind: "scenario",
                name: s.to_owned(),
                expected: Scenario::ALL.map(Scenario::name).join(", "),
            })
    }
}

/// A start configuration t = (x_target, y_target, φ_target, x_tool, y_tool, φ_tool).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Task {
    /// Target pose (its angle is irrelevant for the disc but kept for completeness).
    pub target: Pose,
    /// Tool pose (position of its centroid, and rotation).
    pub tool: Pose,
}

impl Task {
    /// A task from its six numbers.
    #[must_use]
    pub const fn from_array(t: [f32; 6]) -> Self {
        Self {
            target: Pose::new(t[0], t[1], t[2]),
            tool: Pose::new(t[3], t[4], t[5]),
        }
    }

    /// A task from six reals as a caller hands them over (a reset option from Python): the
    /// right count, and each value representable as the `f32` the world computes in. The task
    /// is not yet checked for physical validity ([`validate`](Self::validate)).
    pub fn from_reals(values: &[f64]) -> Result<Self, Error> {
        let values: [f64; 6] = values
            .try_into()
            .map_err(|_| Error::InvalidTask(format!("{} values, not 6", values.len())))?;
        let narrowed = values.map(|v| v as f32);
        if values
            .iter()
            .zip(&narrowed)
            .any(|(v, n)| v.is_finite() && !n.is_finite())
        {
            return Err(Error::InvalidTask(
                "a value does not fit in a 32-bit float".into(),
            ));
        }
        Ok(Self::from_array(narrowed))
    }

    /// The six numbers of the task.
    #[must_use]
    pub fn to_array(&self) -> [f32; 6] {
        [
            self.target.position.x,
            self.target.position.y,
            self.target.angle,
            self.tool.position.x,
            self.tool.position.y,
            self.tool.angle,
        ]
    }

    /// Checks that the task is physically valid: finite, both objects inside the walls, not
    /// overlapping, and at least one tool picking location inside the range (otherwise the tool
    /// could never be moved).
    pub fn validate(&self) -> Result<(), Error> {
        if !self.target.is_finite() || !self.tool.is_finite() {
            return Err(Error::InvalidTask("non-finite value".into()));
        }
        let inner = DOMAIN_HALF - TARGET_RADIUS;
        if self.target.position.abs().max_element() > inner {
            return Err(Error::InvalidTask("target outside the walls".into()));
        }
        if tool_corners(&self.tool)
            .iter()
            .any(|c| c.abs().max_element() > DOMAIN_HALF)
        {
            return Err(Error::InvalidTask("tool outside the walls".into()));
        }
        if distance_to_tool(&self.tool, self.target.position) < TARGET_RADIUS + CLEARANCE {
            return Err(Error::InvalidTask("target and tool overlap".into()));
        }
        if tool_points(&self.tool)
            .iter()
            .all(|p| p.length() > RANGE_RADIUS)
        {
            return Err(Error::InvalidTask(
                "no tool picking location inside the interaction range".into(),
            ));
        }
        Ok(())
    }
}

fn uniform_angle<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    rng.random_range(-PI..PI)
}

/// A point uniform (by area) in the annulus r_min ≤ |p| ≤ r_max.
fn uniform_in_annulus<R: Rng + ?Sized>(rng: &mut R, r_min: f32, r_max: f32) -> Vec2 {
    let u: f32 = rng.random();
    let r = (r_min * r_min + u * (r_max * r_max - r_min * r_min)).sqrt();
    rotate(Vec2::new(r, 0.0), uniform_angle(rng))
}

/// A tool pose: centroid uniform in the range, rotation uniform.
fn sample_tool<R: Rng + ?Sized>(rng: &mut R) -> Pose {
    Pose {
        position: uniform_in_annulus(rng, 0.0, RANGE_RADIUS),
        angle: uniform_angle(rng),
    }
}

/// Draws a placement for approximating the sensor space (§9.1): the tool as in every scenario,
/// the target uniform over the whole walled domain (anywhere it can be pushed to), no overlap.
pub fn sample_placement<R: Rng + ?Sized>(rng: &mut R) -> Task {
    let inner = DOMAIN_HALF - TARGET_RADIUS;
    loop {
        let task = Task {
            target: Pose {
                position: Vec2::new(
                    rng.random_range(-inner..inner),
                    rng.random_range(-inner..inner),
                ),
                angle: uniform_angle(rng),
            },
            tool: sample_tool(rng),
        };
        if task.validate().is_ok() {
            return task;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    #[test]
    fn sampled_tasks_respect_their_regions() {
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        for scenario in Scenario::ALL {
            for _ in 0..500 {
                let t = scenario.sample(&mut rng);
                t.validate().unwrap();
                let r = t.target.position.length();
                match scenario {
                    Scenario::ExtensionOfReach => assert!((OUTSIDE_MIN..=OUTSIDE_MAX).contains(&r)),
                    _ => assert!((GOAL_RADIUS..=RANGE_RADIUS - TARGET_RADIUS).contains(&r)),
                }
                assert!(t.tool.position.length() <= RANGE_RADIUS);
            }
        }
    }

    #[test]
    fn overlapping_and_escaped_tasks_are_rejected() {
        let overlap = Task::from_array([0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        assert!(overlap.validate().is_err());
        let outside = Task::from_array([20.0, 0.0, 0.0, 0.0, 5.0, 0.0]);
        assert!(outside.validate().is_err());
        let nan = Task::from_array([f32::NAN, 0.0, 0.0, 0.0, 5.0, 0.0]);
        assert!(nan.validate().is_err());
        let fine = Task::from_array([6.0, -6.0, 0.0, 0.0, 5.0, 0.0]);
        fine.validate().unwrap();
    }

    #[test]
    fn tasks_from_reals_need_six_values_that_fit_a_float() {
        let fine = [6.0, -6.0, 0.0, 0.0, 5.0, 0.0];
        let task = Task::from_reals(&fine).unwrap();
        assert_eq!(task.to_array(), fine.map(|v| v as f32));
        assert!(Task::from_reals(&fine[..5]).is_err());
        assert!(Task::from_reals(&[fine.as_slice(), &[1.0]].concat()).is_err());
        let err = Task::from_reals(&[1e300, 0.0, 0.0, 0.0, 5.0, 0.0]).unwrap_err();
        assert!(err.to_string().contains("32-bit"), "{err}");
        // Non-finite values pass here and are rejected by `validate`.
        let nan = Task::from_reals(&[f64::NAN, 0.0, 0.0, 0.0, 5.0, 0.0]).unwrap();
        assert!(nan.validate().is_err());
    }

    #[test]
    fn names_round_trip() {
        for s in Scenario::ALL {
            assert_eq!(s.name().parse::<Scenario>().unwrap(), s);
        }
        assert!("maze".parse::<Scenario>().is_err());
    }
}

//! The six coordinate frames (§9.1): each turns the four move actions into world directions.
//!
//! A frame gives two unit axes; "move along ±axis1/±axis2" translates the selected object by
//! one unit along them. Only World is fixed; the others follow the objects. Target-Tool-Goal
//! is deliberately non-orthogonal.
//!
//! Degenerate configurations (two defining points coincide, so an axis has no direction) are
//! resolved deterministically and never produce NaN: a missing first axis falls back to the
//! tool's own x axis, a missing second axis to the first axis turned by +90°.

use std::fmt;
use std::str::FromStr;

use crate::error::Error;
use crate::geometry::{MIDDLE_POINT, Pose, tool_points};
use crate::math::{Vec2, direction, perp, rotate};

/// A coordinate frame, i.e. an action set.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub enum Frame {
    /// Cartesian, fixed in the world.
    World,
    /// Cartesian, attached to the tool (origin at the middle picking location).
    ToolFixpoint,
    /// Axes from the tool centroid to the target and to the goal (non-orthogonal).
    TargetToolGoal,
    /// One axis through the tool centroid and the middle picking location, the other normal to it.
    ToolCentroid,
    /// Tool centroid → target, and M1 → M3 (two tool picking locations).
    TargetTool,
    /// Tool centroid → goal centre, and M1 → M3.
    GoalTool,
    /// Target-Tool with the other reading of its second axis, M1 → M2 (along the arm): §9.1
    /// says only "attached to two picking-locations". Not among [`Frame::ALL`]; the ranking's
    /// `--tool-axis m1-m2` walks with it ([`Frame::along_arm`]).
    TargetToolAlongArm,
    /// Goal-Tool with the second axis M1 → M2, as [`Frame::TargetToolAlongArm`].
    GoalToolAlongArm,
}

impl Frame {
    /// All frames, in the order of the thesis' Fig. 9.1.
    pub const ALL: [Frame; 6] = [
        Frame::World,
        Frame::ToolFixpoint,
        Frame::TargetToolGoal,
        Frame::ToolCentroid,
        Frame::TargetTool,
        Frame::GoalTool,
    ];

    /// The command-line name (`world`, `tool-fixpoint`, …).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Frame::World => "world",
            Frame::ToolFixpoint => "tool-fixpoint",
            Frame::TargetToolGoal => "target-tool-goal",
            Frame::ToolCentroid => "tool-centroid",
            Frame::TargetTool => "target-tool",
            Frame::GoalTool => "goal-tool",
            Frame::TargetToolAlongArm => "target-tool-m1-m2",
            Frame::GoalToolAlongArm => "goal-tool-m1-m2",
        }
    }

    /// The frame with the second tool axis M1 → M2 instead of M1 → M3: Target-Tool and
    /// Goal-Tool become their along-the-arm readings, the other frames have no such axis and
    /// stay as they are.
    #[must_use]
    pub const fn along_arm(self) -> Frame {
        match self {
            Frame::TargetTool => Frame::TargetToolAlongArm,
            Frame::GoalTool => Frame::GoalToolAlongArm,
            other => other,
        }
    }

    /// The frame's two unit axes for the given target position and tool pose.
    #[must_use]
    pub fn axes(self, target: Vec2, tool: &Pose) -> [Vec2; 2] {
        let tool_x = rotate(Vec2::X, tool.angle);
        let centroid = tool.position;
        let points = tool_points(tool);
        let handle_to_hook = points[2] - points[0];
        let along_arm = points[1] - points[0];
        let (first, second) = match self {
            Frame::World => (Some(Vec2::X), Some(Vec2::Y)),
            Frame::ToolFixpoint => (Some(tool_x), Some(perp(tool_x))),
            Frame::TargetToolGoal => (direction(target - centroid), direction(-centroid)),
            Frame::ToolCentroid => {
                let a = direction(points[MIDDLE_POINT] - centroid);
                (a, a.map(perp))
            }
            Frame::TargetTool => (direction(target - centroid), direction(handle_to_hook)),
            Frame::GoalTool => (direction(-centroid), direction(handle_to_hook)),
            Frame::TargetToolAlongArm => (direction(target - centroid), direction(along_arm)),
            Frame::GoalToolAlongArm => (direction(-centroid), direction(along_arm)),
        };
        let first = first.unwrap_or(tool_x);
        [first, second.unwrap_or_else(|| perp(first))]
    }
}

impl fmt::Display for Frame {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Frame {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Frame::ALL
            .into_iter()
            .find(|f| f.name() == s)
            .ok_or_else(|| Error::UnknownName {
                kind: "frame",
                name: s.to_owned(),
                expected: Frame::ALL.map(Frame::name).join(", "),
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TOOL_POINTS;
    use std::f32::consts::FRAC_PI_2;

    fn close(a: Vec2, b: Vec2) -> bool {
        (a - b).length() < 1e-5
    }

    #[test]
    fn the_along_arm_readings_take_m1_to_m2_as_second_axis() {
        let tool = Pose::new(4.0, 1.0, 0.7);
        let target = Vec2::new(11.0, -2.0);
        let arm = rotate(Vec2::X, tool.angle);
        for (frame, arm_frame) in [
            (Frame::TargetTool, Frame::TargetToolAlongArm),
            (Frame::GoalTool, Frame::GoalToolAlongArm),
        ] {
            assert_eq!(frame.along_arm(), arm_frame);
            let [a, _] = frame.axes(target, &tool);
            let [a2, b2] = arm_frame.axes(target, &tool);
            assert!(close(a, a2) && close(b2, arm), "{frame}");
        }
        for frame in [Frame::World, Frame::ToolFixpoint, Frame::TargetToolGoal] {
            assert_eq!(frame.along_arm(), frame);
        }
        assert!(!Frame::ALL.contains(&Frame::TargetToolAlongArm));
    }

    #[test]
    fn world_frame_is_fixed() {
        let tool = Pose::new(3.0, 4.0, 1.0);
        assert_eq!(
            Frame::World.axes(Vec2::new(8.0, 0.0), &tool),
            [Vec2::X, Vec2::Y]
        );
    }

    #[test]
    fn tool_fixpoint_turns_with_the_tool() {
        let tool = Pose::new(3.0, 4.0, FRAC_PI_2);
        let [a, b] = Frame::ToolFixpoint.axes(Vec2::ZERO, &tool);
        assert!(close(a, Vec2::Y) && close(b, -Vec2::X));
    }

    #[test]
    fn target_tool_goal_points_at_target_and_goal() {
        // Tool centroid at (4, 0), target at (4, 3): axes +y and −x (not orthogonal in general).
        let tool = Pose::new(4.0, 0.0, 0.3);
        let [a, b] = Frame::TargetToolGoal.axes(Vec2::new(4.0, 3.0), &tool);
        assert!(close(a, Vec2::Y) && close(b, -Vec2::X));
        let [a, b] = Frame::TargetToolGoal.axes(Vec2::new(7.0, 3.0), &tool);
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!(close(a, Vec2::new(s, s)) && close(b, -Vec2::X));
    }

    #[test]
    fn tool_centroid_axis_goes_through_the_middle_location() {
        let tool = Pose::new(0.0, 0.0, 0.0);
        let [a, b] = Frame::ToolCentroid.axes(Vec2::ZERO, &tool);
        let expected = TOOL_POINTS[MIDDLE_POINT].normalize();
        assert!(close(a, expected) && close(b, perp(expected)));
    }

    #[test]
    fn target_tool_and_goal_tool_share_the_handle_axis() {
        let tool = Pose::new(2.0, 0.0, 0.0);
        let along = (TOOL_POINTS[2] - TOOL_POINTS[0]).normalize();
        let [a, b] = Frame::TargetTool.axes(Vec2::new(2.0, -5.0), &tool);
        assert!(close(a, -Vec2::Y) && close(b, along));
        let [a, b] = Frame::GoalTool.axes(Vec2::new(2.0, -5.0), &tool);
        assert!(close(a, -Vec2::X) && close(b, along));
    }

    #[test]
    fn degenerate_frames_fall_back_deterministically() {
        // Tool centroid at the goal centre and the target on the centroid.
        let tool = Pose::new(0.0, 0.0, 0.5);
        let tool_x = rotate(Vec2::X, 0.5);
        for frame in Frame::ALL {
            let axes = frame.axes(Vec2::ZERO, &tool);
            assert!(
                axes.iter()
                    .all(|a| a.is_finite() && (a.length() - 1.0).abs() < 1e-5)
            );
        }
        let [a, b] = Frame::TargetToolGoal.axes(Vec2::ZERO, &tool);
        assert!(close(a, tool_x) && close(b, perp(tool_x)));
    }

    #[test]
    fn names_round_trip_and_unknown_names_are_rejected() {
        for f in Frame::ALL {
            assert_eq!(f.name().parse::<Frame>().unwrap(), f);
        }
        assert!("polar".parse::<Frame>().is_err());
    }
}

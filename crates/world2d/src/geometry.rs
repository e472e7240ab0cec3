//! Fixed geometry of the world: the domain, the goal, the interaction range and the shapes.
//!
//! All lengths are in world units; the domain is 30 × 30 units centred on the origin O.
//!
//! # The tool
//!
//! The tool is an L: a long arm of 5 × 0.5 units (the handle) and, at its far end, a hook of
//! 0.5 × 2 units bent to one side. In the tool's own frame (before it is centred on its
//! centroid) the arm spans x ∈ [0, 5], y ∈ [−0.25, 0.25] and the hook x ∈ [4.5, 5],
//! y ∈ [0.25, 2.25]. Its three picking locations are
//!
//! - M1 = (0.25, 0): the handle end,
//! - M2 = (2.5, 0): the middle of the arm — *the middle picking location*, origin of the
//!   Tool-Fixpoint frame and the second point of the Tool-Centroid axis,
//! - M3 = (4.75, 2.0): the tip of the hook.
//!
//! Why these dimensions make every Extension-of-Reach start solvable: the target is sampled
//! with its centre between 10.5 and 12 units from O (just outside the range of 10). The
//! handle end M1 may be held anywhere up to 10 units from O, and the inner face of the hook
//! lies 4.25 units along the arm from M1, so with the arm pointing outward the hook can be
//! placed up to about 14 units from O: behind every sampled target, with more than a unit to
//! spare and still inside the walls at 15. The hook's pocket (between arm and hook tip) is
//! 1.5 units wide, wider than the 1-unit move step, so a pocket position can always be hit
//! with unit moves; pulling the handle back then drags the target into reach.
//! `tests/solvability.rs` demonstrates this with a scripted hook-and-pull policy.

use crate::math::{Vec2, rotate};

/// Half the side length of the square domain; walls stand at ±`DOMAIN_HALF`.
pub const DOMAIN_HALF: f32 = 15.0;
/// Radius of the disc-shaped target.
pub const TARGET_RADIUS: f32 = 0.5;
/// Radius of the goal area at the origin.
pub const GOAL_RADIUS: f32 = 3.0;
/// Radius of the interaction range at the origin.
pub const RANGE_RADIUS: f32 = 10.0;
/// Extension-of-Reach targets have their centre this far from O, at least…
pub const OUTSIDE_MIN: f32 = RANGE_RADIUS + TARGET_RADIUS;
/// …and at most.
pub const OUTSIDE_MAX: f32 = 12.0;

/// Half the arm's thickness.
const ARM_HALF_WIDTH: f32 = 0.25;
/// Length of the arm.
const ARM_LENGTH: f32 = 5.0;
/// Length of the hook beyond the arm's edge.
const HOOK_LENGTH: f32 = 2.0;

/// The tool's centroid in its construction frame (area-weighted centre of arm and hook).
const fn construction_centroid() -> Vec2 {
    let arm_area = ARM_LENGTH * 2.0 * ARM_HALF_WIDTH;
    let hook_area = 2.0 * ARM_HALF_WIDTH * HOOK_LENGTH;
    let arm_c = Vec2::new(ARM_LENGTH / 2.0, 0.0);
    let hook_c = Vec2::new(
        ARM_LENGTH - ARM_HALF_WIDTH,
        ARM_HALF_WIDTH + HOOK_LENGTH / 2.0,
    );
    let total = arm_area + hook_area;
    Vec2::new(
        (arm_area * arm_c.x + hook_area * hook_c.x) / total,
        (arm_area * arm_c.y + hook_area * hook_c.y) / total,
    )
}

const CENTROID: Vec2 = construction_centroid();

/// A rectangle of the tool in the tool's body frame (origin at the centroid).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    /// Centre in the body frame.
    pub center: Vec2,
    /// Half extents along the body axes.
    pub half: Vec2,
}

/// The tool's two rectangles, in its body frame.
pub const TOOL_RECTS: [Rect; 2] = [
    Rect {
        center: Vec2::new(ARM_LENGTH / 2.0 - CENTROID.x, -CENTROID.y),
        half: Vec2::new(ARM_LENGTH / 2.0, ARM_HALF_WIDTH),
    },
    Rect {
        center: Vec2::new(
            ARM_LENGTH - ARM_HALF_WIDTH - CENTROID.x,
            ARM_HALF_WIDTH + HOOK_LENGTH / 2.0 - CENTROID.y,
        ),
        half: Vec2::new(ARM_HALF_WIDTH, HOOK_LENGTH / 2.0),
    },
];

/// The picking locations M1, M2, M3 in the tool's body frame.
pub const TOOL_POINTS: [Vec2; 3] = [
    Vec2::new(ARM_HALF_WIDTH - CENTROID.x, -CENTROID.y),
    Vec2::new(ARM_LENGTH / 2.0 - CENTROID.x, -CENTROID.y),
    Vec2::new(
        ARM_LENGTH - ARM_HALF_WIDTH - CENTROID.x,
        ARM_HALF_WIDTH + HOOK_LENGTH - ARM_HALF_WIDTH - CENTROID.y,
    ),
];

/// Index of the middle picking location (M2) in [`TOOL_POINTS`].
pub const MIDDLE_POINT: usize = 1;

/// A planar pose: position and angle (radians).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Pose {
    /// Position of the body's reference point (disc centre, tool centroid).
    pub position: Vec2,
    /// Rotation angle in radians.
    pub angle: f32,
}

impl Pose {
    /// A pose from `x`, `y` and `angle`.
    #[must_use]
    pub const fn new(x: f32, y: f32, angle: f32) -> Self {
        Self {
            position: Vec2::new(x, y),
            angle,
        }
    }

    /// Maps a point of the body frame into the world.
    #[must_use]
    pub fn apply(&self, local: Vec2) -> Vec2 {
        self.position + rotate(local, self.angle)
    }

    /// Maps a world point into the body frame.
    #[must_use]
    pub fn inverse_apply(&self, world: Vec2) -> Vec2 {
        rotate(world - self.position, -self.angle)
    }

    /// Whether every component is finite.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.position.is_finite() && self.angle.is_finite()
    }
}

/// The tool's picking locations in the world for a tool pose.
#[must_use]
pub fn tool_points(tool: &Pose) -> [Vec2; 3] {
    TOOL_POINTS.map(|p| tool.apply(p))
}

/// Distance from a world point to the tool's outline (0 inside).
#[must_use]
pub fn distance_to_tool(tool: &Pose, point: Vec2) -> f32 {
    let local = tool.inverse_apply(point);
    TOOL_RECTS
        .iter()
        .map(|r| {
            let d = (local - r.center).abs() - r.half;
            d.max(Vec2::ZERO).length()
        })
        .fold(f32::INFINITY, f32::min)
}

/// Whether a world point lies inside the tool.
#[must_use]
pub fn tool_contains(tool: &Pose, point: Vec2) -> bool {
    let local = tool.inverse_apply(point);
    TOOL_RECTS.iter().any(|r| {
        let d = (local - r.center).abs();
        d.x <= r.half.x && d.y <= r.half.y
    })
}

/// The tool's corners in the world (four per rectangle).
#[must_use]
pub fn tool_corners(tool: &Pose) -> [Vec2; 8] {
    let mut out = [Vec2::ZERO; 8];
    for (i, r) in TOOL_RECTS.iter().enumerate() {
        for (j, s) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)]
            .into_iter()
            .enumerate()
        {
            out[i * 4 + j] = tool.apply(r.center + Vec2::new(s.0 * r.half.x, s.1 * r.half.y));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn centroid_is_origin_of_body_frame() {
        let area = |r: &Rect| 4.0 * r.half.x * r.half.y;
        let total: f32 = TOOL_RECTS.iter().map(area).sum();
        let c = TOOL_RECTS
            .iter()
            .fold(Vec2::ZERO, |acc, r| acc + r.center * area(r))
            / total;
        assert!(c.length() < 1e-6, "{c:?}");
    }

    #[test]
    fn picking_locations_lie_on_the_tool() {
        let pose = Pose::new(1.0, -2.0, 0.7);
        for p in tool_points(&pose) {
            assert!(tool_contains(&pose, p));
        }
    }

    #[test]
    fn distance_to_tool_is_zero_inside_and_exact_outside() {
        let pose = Pose::new(0.0, 0.0, 0.0);
        assert_eq!(distance_to_tool(&pose, TOOL_POINTS[1]), 0.0);
        // One unit below the arm's lower edge, under M2.
        let below = TOOL_POINTS[1] - Vec2::new(0.0, ARM_HALF_WIDTH + 1.0);
        assert!((distance_to_tool(&pose, below) - 1.0).abs() < 1e-5);
    }
}

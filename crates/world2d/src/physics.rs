//! The rapier2d simulation behind a world: the one place that talks to the physics engine.
//!
//! Motions are executed physically. The selected object is *driven*: before every physics
//! substep its velocity is set so that it reaches the next pose of its path (a straight line
//! for moves, an arc about the picking location for rotations) at the end of the substep; the
//! other object only moves through contacts. Substeps are short enough that no point of the
//! driven body travels more than [`MAX_SUBSTEP_TRAVEL`] per substep (half the target's radius),
//! and continuous collision detection is on, so nothing tunnels. After the motion the world
//! settles: the driven body is held still and the passive one slides to rest under floor
//! friction (modelled as strong linear and angular damping); any residual velocity is then
//! cleared so every observation shows a world at rest.
//!
//! Most motions happen in free space. When no substep pose of the driven body comes near the
//! other body or a wall — closer than one substep's travel plus a margin, so no contact can
//! begin between two checked poses — the motion's outcome is known without the engine: the
//! driven body ends exactly at the end of its path and the passive one stays at rest. Only
//! motions that may touch something are simulated.
//!
//! Because the world is at rest between actions, its whole state is the two poses: each
//! motion runs in a fresh rapier world built from them. Nothing hidden (contact caches,
//! warm starts) carries over, so a world is a plain value that can be cloned, serialised and
//! restored with an identical future.

use rapier2d::prelude::{
    ColliderBuilder, ColliderHandle, PhysicsWorld, RigidBodyBuilder, RigidBodyHandle,
};

use crate::error::Error;
use crate::geometry::{
    DOMAIN_HALF, Pose, TARGET_RADIUS, TOOL_RECTS, distance_to_tool, tool_corners,
};
use crate::math::{Vec2, rotate, wrap_angle};

/// Longest distance any point of the driven body may travel in one substep.
const MAX_SUBSTEP_TRAVEL: f32 = 0.25;
/// Physics time step (seconds).
const DT: f32 = 1.0 / 60.0;
/// Floor friction: damping of the passive object's linear and angular velocity (1/s).
const FLOOR_DAMPING: f32 = 20.0;
/// Contact friction coefficient (high, §8.2).
const CONTACT_FRICTION: f32 = 1.0;
/// The passive object counts as at rest below this speed (units/s).
const REST_SPEED: f32 = 0.05;
/// Most substeps spent settling after a motion.
const MAX_SETTLE_SUBSTEPS: usize = 8;
/// The tool is much heavier than the target, so it pushes the target along its path.
const TOOL_DENSITY: f32 = 10.0;
const TARGET_DENSITY: f32 = 1.0;
/// Extra clearance, beyond one substep's travel, for a motion to count as contact-free.
const CLEAR_MARGIN: f32 = 0.05;
/// Thickness of the walls outside the domain.
const WALL_THICKNESS: f32 = 1.0;

/// Which body a motion drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Body {
    Target,
    Tool,
}

/// A motion of the driven body.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Motion {
    /// Translate by a vector.
    Translate(Vec2),
    /// Rotate by an angle about a world point.
    Rotate { pivot: Vec2, angle: f32 },
}

impl Motion {
    /// The driven body's pose at fraction `s ∈ [0, 1]` of the motion from `start`.
    fn pose_at(self, start: Pose, s: f32) -> Pose {
        match self {
            Motion::Translate(delta) => Pose {
                position: start.position + delta * s,
                angle: start.angle,
            },
            Motion::Rotate { pivot, angle } => Pose {
                position: pivot + rotate(start.position - pivot, angle * s),
                angle: start.angle + angle * s,
            },
        }
    }
}

/// Executes `motion` of the `driven` body starting from the given poses, lets the world
/// settle, and writes the resting poses back. Returns whether tool and target touched.
pub(crate) fn execute(
    target: &mut Pose,
    tool: &mut Pose,
    driven: Body,
    motion: Motion,
) -> Result<bool, Error> {
    let start = match driven {
        Body::Target => *target,
        Body::Tool => *tool,
    };
    let substeps = substeps(driven, start, motion);
    if path_is_clear(*target, *tool, driven, motion, substeps) {
        let end = motion.pose_at(start, 1.0);
        let end = Pose {
            angle: wrap_angle(end.angle),
            ..end
        };
        match driven {
            Body::Target => *target = end,
            Body::Tool => *tool = end,
        }
        return Ok(false);
    }
    let mut physics = Physics::new(*target, *tool);
    let touched = physics.run(driven, motion, substeps)?;
    *target = physics.pose(Body::Target);
    *tool = physics.pose(Body::Tool);
    Ok(touched)
}

/// The two bodies in a rapier world with walls.
struct Physics {
    world: PhysicsWorld,
    target: RigidBodyHandle,
    tool: RigidBodyHandle,
    target_collider: ColliderHandle,
    tool_colliders: [ColliderHandle; 2],
}

impl Physics {
    /// A world at rest with the objects at the given poses.
    fn new(target: Pose, tool: Pose) -> Self {
        let mut world = PhysicsWorld {
            gravity: Vec2::ZERO,
            ..Default::default()
        };
        world.integration_parameters.dt = DT;

        let walls = world.bodies.insert(RigidBodyBuilder::fixed());
        let reach = DOMAIN_HALF + WALL_THICKNESS / 2.0;
        let span = DOMAIN_HALF + WALL_THICKNESS;
        for (center, half) in [
            (Vec2::new(reach, 0.0), Vec2::new(WALL_THICKNESS / 2.0, span)),
            (
                Vec2::new(-reach, 0.0),
                Vec2::new(WALL_THICKNESS / 2.0, span),
            ),
            (Vec2::new(0.0, reach), Vec2::new(span, WALL_THICKNESS / 2.0)),
            (
                Vec2::new(0.0, -reach),
                Vec2::new(span, WALL_THICKNESS / 2.0),
            ),
        ] {
            let wall = ColliderBuilder::cuboid(half.x, half.y)
                .translation(center)
                .friction(CONTACT_FRICTION);
            world
                .colliders
                .insert_with_parent(wall, walls, &mut world.bodies);
        }

        let body = |pose: Pose| {
            RigidBodyBuilder::dynamic()
                .translation(pose.position)
                .rotation(pose.angle)
                .linear_damping(FLOOR_DAMPING)
                .angular_damping(FLOOR_DAMPING)
                .ccd_enabled(true)
        };
        let target_handle = world.bodies.insert(body(target));
        let target_collider = world.colliders.insert_with_parent(
            ColliderBuilder::ball(TARGET_RADIUS)
                .density(TARGET_DENSITY)
                .friction(CONTACT_FRICTION)
                .restitution(0.0),
            target_handle,
            &mut world.bodies,
        );
        let tool_handle = world.bodies.insert(body(tool));
        let tool_colliders = TOOL_RECTS.map(|r| {
            world.colliders.insert_with_parent(
                ColliderBuilder::cuboid(r.half.x, r.half.y)
                    .translation(r.center)
                    .density(TOOL_DENSITY)
                    .friction(CONTACT_FRICTION)
                    .restitution(0.0),
                tool_handle,
                &mut world.bodies,
            )
        });
        Self {
            world,
            target: target_handle,
            tool: tool_handle,
            target_collider,
            tool_colliders,
        }
    }

    fn handle(&self, body: Body) -> RigidBodyHandle {
        match body {
            Body::Target => self.target,
            Body::Tool => self.tool,
        }
    }

    /// The current pose of a body.
    fn pose(&self, body: Body) -> Pose {
        let rb = &self.world.bodies[self.handle(body)];
        Pose {
            position: rb.translation(),
            angle: rb.rotation().angle(),
        }
    }

    /// Executes a motion of `driven` and lets the world settle. Returns whether tool and
    /// target touched at any substep.
    fn run(&mut self, driven: Body, motion: Motion, substeps: usize) -> Result<bool, Error> {
        let start = self.pose(driven);
        let driven_handle = self.handle(driven);
        let passive_handle = self.handle(match driven {
            Body::Target => Body::Tool,
            Body::Tool => Body::Target,
        });
        let mut touched = false;
        for k in 1..=substeps {
            let goal = motion.pose_at(start, k as f32 / substeps as f32);
            let now = self.pose(driven);
            let rb = &mut self.world.bodies[driven_handle];
            rb.set_linvel((goal.position - now.position) / DT, true);
            rb.set_angvel(wrap_angle(goal.angle - now.angle) / DT, true);
            self.world.step();
            touched |= self.touching();
        }
        for _ in 0..MAX_SETTLE_SUBSTEPS {
            let rb = &mut self.world.bodies[driven_handle];
            rb.set_linvel(Vec2::ZERO, false);
            rb.set_angvel(0.0, false);
            let passive = &self.world.bodies[passive_handle];
            if passive.linvel().length() < REST_SPEED && passive.angvel().abs() < REST_SPEED {
                break;
            }
            self.world.step();
            touched |= self.touching();
        }
        for handle in [driven_handle, passive_handle] {
            let rb = &mut self.world.bodies[handle];
            rb.set_linvel(Vec2::ZERO, false);
            rb.set_angvel(0.0, false);
        }
        let finite = self.pose(Body::Target).is_finite() && self.pose(Body::Tool).is_finite();
        if !finite || !self.world.quarantine().is_empty() {
            return Err(Error::NonFinite);
        }
        Ok(touched)
    }

    fn touching(&self) -> bool {
        self.tool_colliders.iter().any(|&c| {
            self.world
                .narrow_phase
                .contact_pair(self.target_collider, c)
                .is_some_and(|pair| pair.has_any_active_contact())
        })
    }
}

/// Substeps needed so that no point of the driven body travels more than
/// [`MAX_SUBSTEP_TRAVEL`] per substep.
fn substeps(driven: Body, start: Pose, motion: Motion) -> usize {
    let travel = match motion {
        Motion::Translate(delta) => delta.length(),
        Motion::Rotate { pivot, angle } => {
            let reach = match driven {
                Body::Target => (start.position - pivot).length() + TARGET_RADIUS,
                Body::Tool => tool_corners(&start)
                    .iter()
                    .map(|c| (*c - pivot).length())
                    .fold(0.0, f32::max),
            };
            reach * angle.abs()
        }
    };
    ((travel / MAX_SUBSTEP_TRAVEL).ceil() as usize).max(1)
}

/// Whether every substep pose of the driven body keeps more than one substep's travel (plus a
/// margin) away from the passive body and the walls, so that the motion cannot touch anything.
fn path_is_clear(target: Pose, tool: Pose, driven: Body, motion: Motion, substeps: usize) -> bool {
    let safe = MAX_SUBSTEP_TRAVEL + CLEAR_MARGIN;
    let start = match driven {
        Body::Target => target,
        Body::Tool => tool,
    };
    (0..=substeps).all(|k| {
        let pose = motion.pose_at(start, k as f32 / substeps as f32);
        let (target, tool) = match driven {
            Body::Target => (pose, tool),
            Body::Tool => (target, pose),
        };
        let gap = distance_to_tool(&tool, target.position) - TARGET_RADIUS;
        let in_walls = match driven {
            Body::Target => {
                target.position.abs().max_element() < DOMAIN_HALF - TARGET_RADIUS - safe
            }
            Body::Tool => tool_corners(&tool)
                .iter()
                .all(|c| c.abs().max_element() < DOMAIN_HALF - safe),
        };
        gap > safe && in_walls
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::TOOL_POINTS;

    /// A tool 0.2 from the target (so the engine runs) moving and turning away from it.
    fn near_miss() -> (Pose, Pose) {
        let tool = Pose::new(0.0, 0.0, 0.0);
        let handle = tool.apply(TOOL_POINTS[0]);
        (
            Pose::new(handle.x - 0.25 - TARGET_RADIUS - 0.2, handle.y, 0.0),
            tool,
        )
    }

    #[test]
    fn the_driven_body_follows_its_path_when_the_engine_runs() {
        let (mut target, mut tool) = near_miss();
        let motion = Motion::Translate(Vec2::new(1.0, 0.0));
        assert!(!path_is_clear(
            target,
            tool,
            Body::Tool,
            motion,
            substeps(Body::Tool, tool, motion)
        ));
        let start = tool;
        assert!(!execute(&mut target, &mut tool, Body::Tool, motion).unwrap());
        assert!(
            (tool.position - start.position - Vec2::new(1.0, 0.0)).length() < 1e-3,
            "{tool:?}"
        );
        assert!(tool.angle.abs() < 1e-3);

        let (mut target, mut tool) = near_miss();
        let pivot = tool.apply(TOOL_POINTS[2]);
        let motion = Motion::Rotate {
            pivot,
            angle: -std::f32::consts::FRAC_PI_4,
        };
        let expected = motion.pose_at(tool, 1.0);
        execute(&mut target, &mut tool, Body::Tool, motion).unwrap();
        assert!(
            (tool.position - expected.position).length() < 1e-3,
            "{tool:?} vs {expected:?}"
        );
        assert!((tool.angle - expected.angle).abs() < 1e-3);
    }

    #[test]
    fn free_motions_end_exactly_on_their_path() {
        let mut target = Pose::new(8.0, 8.0, 0.0);
        let mut tool = Pose::new(-3.0, 0.0, 3.0);
        let motion = Motion::Rotate {
            pivot: Vec2::ZERO,
            angle: std::f32::consts::FRAC_PI_4,
        };
        execute(&mut target, &mut tool, Body::Tool, motion).unwrap();
        let expected = motion.pose_at(Pose::new(-3.0, 0.0, 3.0), 1.0);
        assert_eq!(tool.position, expected.position);
        assert_eq!(tool.angle, wrap_angle(expected.angle));
        assert_eq!(target, Pose::new(8.0, 8.0, 0.0));
    }

    #[test]
    fn pushing_moves_the_passive_body() {
        let (mut target, mut tool) = near_miss();
        let before = target.position;
        assert!(
            execute(
                &mut target,
                &mut tool,
                Body::Tool,
                Motion::Translate(Vec2::new(-1.0, 0.0))
            )
            .unwrap()
        );
        assert!(target.position.x < before.x - 0.5, "{target:?}");
    }
}

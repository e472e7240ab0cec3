//! The mediated-interaction world of the thesis (§8): a disc-shaped target, an L-shaped tool
//! and a goal area in a 30 × 30 walled domain, manipulated through picking locations with
//! eleven discrete actions whose move directions come from one of six coordinate frames.
//!
//! The physics is rapier2d; every motion is executed physically and the world settles before
//! each observation. Two sensors are provided: the 11-dimensional distance vector of eq. 8.1
//! and an 84 × 84 agent image, plus an RGB view for people. [`Batch`] steps many worlds in
//! parallel into contiguous buffers.
//!
//! What this crate does not do: learning, mutual information, curricula — those live in the
//! other crates of the workspace and only use the API below.
//!
//! All randomness (start states, action noise) comes from one seed per world; the same seed
//! and actions give bitwise-identical trajectories whatever the thread count.
//!
//! ```
//! use world2d::{Frame, Scenario, World, WorldConfig};
//!
//! let config = WorldConfig { scenario: Scenario::SingleObject, frame: Frame::World, ..Default::default() };
//! let mut world = World::new(config, 42)?;
//! let step = world.step(2)?; // select M1
//! assert!(!step.terminated);
//! assert_eq!(world.distances().len(), 11);
//! # Ok::<(), world2d::Error>(())
//! ```
#![warn(missing_docs)]

mod action;
mod batch;
mod env;
mod error;
mod frame;
mod geometry;
mod math;
mod physics;
mod render;
#[cfg(feature = "serde")]
pub mod state;
mod task;

pub use action::{Action, Location, action_count, decode};
pub use batch::{Batch, BatchBuffers};
pub use env::{DISTANCE_DIM, MAX_ACTIONS, NoiseActions, Step, World, WorldConfig, distance_sensor};
pub use error::Error;
pub use frame::Frame;
pub use geometry::{
    DOMAIN_HALF, GOAL_RADIUS, MIDDLE_POINT, OUTSIDE_MAX, OUTSIDE_MIN, Pose, RANGE_RADIUS, Rect,
    TARGET_RADIUS, TOOL_POINTS, TOOL_RECTS, tool_points,
};
pub use math::Vec2;
pub use render::{AGENT_SIZE, RENDER_SIZE};
pub use task::{Scenario, Task, sample_placement};

//! A tactile simulator for active haptic perception (dissertation §12.1, App. C).
//!
//! A rigid square taxel array (by default the 16 × 16 Myrmex) on a probe explores stimulus
//! objects in exploration zones. A [`Simulator`] executes *haptic glances*: its controller
//! approaches a pose (x, φ) above the zone at a safe height, descends slowly, stops on the
//! first event and retracts, returning the pressure image, the pose, the [`Event`] and the
//! contact depth. [`Simulator::dataset`] records glances over pose grids in parallel, the
//! thesis' 41 × 41 grid per object and the 161 604-glance floating-sensor grid ([`Grid`]);
//! [`PoseIndex`] finds the recorded glance nearest to a pose (for any recorded poses, the grid's
//! via [`GridDataset::pose_index`]) and [`Simulator::one_glance_separability`] scores how
//! distinguishable the objects are from one noisy glance. Geometry comes from parry3d, except
//! the descent at which the pad or the housing first touches (below).
//!
//! The crate does not store datasets in files and knows nothing of learning.
//!
//! # Choices and their reasons
//!
//! - **Contact models.** [`Model::Patch`] casts one ray per taxel along the descent direction
//!   at the approach height; a taxel's compression at descent `d` is `d − gap`, and its
//!   pressure is `stiffness × compression` spread over its neighbours by a small Gaussian
//!   kernel (the foam). Every taxel touching an edge is pressed, so an edge images as a line.
//!   [`Model::Point`] is the thesis' model: parry's contact manifold between the pad and the
//!   object (taken where the pad first touches it) gives contact points, of which
//!   the two touched first each spread a Gaussian weighted by its normal force. The thesis'
//!   simulator (ODE with libccd) reports two points at a time (§12.1.1), and more points
//!   would image the curvature within a tenth of a millimetre of the first touch, which the
//!   foam does not resolve. On an edge the manifold is a clipped segment: two points, two
//!   blobs (Fig. 12.2b).
//! - **Geometry once per glance.** Gaps (patch) or contact points with their approach rates
//!   (point), and the descent at which the housing touches, are computed once; the descent
//!   is then 1-D: each step evaluates compression from the descent alone. For the rigid,
//!   vertical motion of the glance this is what re-querying the geometry every step would
//!   give, and free space is skipped up to the first step at which anything can touch.
//! - **First touch in the plane.** The probe tilts only about y, the axis every stimulus is
//!   extruded along, so the pad or the housing first touches the object where the box's cross
//!   section meets the profile: the smallest vertical gap at a vertex of either, exact to
//!   rounding. parry's shape cast (GJK) of a box whose edges run parallel to the extrusion's
//!   builds degenerate simplices: it reported touches up to 0.05 mm early and failed an
//!   assertion at some poses (`docs/upstream/parry3d-tetrahedron.md`).
//! - **Panics at the edges.** [`catch_panic`] turns a panic inside a glance into
//!   [`Error::Simulator`] naming the pose, for callers that cannot unwind: the Python bindings,
//!   the command line, and the workers of [`Simulator::dataset`].
//! - **Events** (§12.1.2), checked every step in this order: the housing touching the object
//!   (`Deviation`: a non-sensitive part is pushed off its path, the arm's deviation
//!   monitor), total force over its limit (`OverForce`), a taxel at the threshold
//!   (`Tactile`, the one success), the stroke's end (`NoContact`). The safety events come
//!   first, so a step that trips both counts as failed. Events are detected on the
//!   noise-free pressure; the returned reading then gets the sensor's noise and
//!   quantisation.
//! - **Stimuli** ([`STIMULI`]): a plane, and three features as wide as the exploration zone
//!   standing 40 mm above a board: a 60° ridge (the edge), a 30 mm bar topped by a half-cylinder
//!   of radius 15 mm, and a 30 mm bar with a 10 mm deep channel in its top. A tilted 80 mm pad
//!   meets each feature at another taxel column (apex, tangent point, a land's corner) and the
//!   plane with its lowest row, so one glance mostly tells them apart; where a feature lies
//!   under the pad's raised half the pad's rim meets the board and the glance says little. The
//!   best pose-aware classifier of one noisy glance ([`Simulator::one_glance_separability`])
//!   scores about 0.96 with the patch model.
//! - **Sensing at taxel centres.** The patch model samples the foam at the taxel centres;
//!   half a pitch of foam around the array is not sampled, so at steep tilts (beyond about
//!   atan(2 · foam thickness / pitch) on a plane) the housing's edge touches first and the
//!   glance fails with `Deviation`. The point model's pad reaches to its border and fails
//!   less often.
//! - **Floating sensor** (App. C): the thesis gives only the dataset's size and that the
//!   sensor was shrunk and freed from the arm. We halve the pitch ([`SensorConfig::floating`])
//!   and use a uniform 201 × 201 grid per object ([`Grid::FLOATING`]).
//! - **Determinism.** Each glance's noise is its own PCG stream of the seed, so datasets are
//!   bitwise identical for any number of threads.
#![warn(missing_docs)]

mod dataset;
mod error;
mod glance;
mod guard;
mod pose_index;
mod sensor;
mod separability;
mod stimulus;

pub use dataset::{Grid, GridDataset};
pub use error::{Error, Result};
pub use glance::{ControllerConfig, Event, Glance, PHI_MAX, SensorPose, Simulator};
pub use guard::catch_panic;
pub use pose_index::PoseIndex;
pub use sensor::{LEVELS, Model, SensorConfig};
pub use separability::Separability;
pub use stimulus::{Profile, STIMULI, ZONE_HALF_WIDTH, object_index};

//! The haptic-glance controller and the two contact models it reads the sensor with.

use parry3d::math::{Pose, Rot3, Vector};
use parry3d::query::{
    ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher, Ray, RayCast,
};
use parry3d::shape::Cuboid;

use crate::error::{Error, Result};
use crate::sensor::{Model, SensorConfig, spread};
use crate::stimulus::{BLOCK_DEPTH, STIMULI, Stimulus, ZONE_HALF_WIDTH};

/// Largest tilt of the sensor about the y axis (rad): ±0.3π.
pub const PHI_MAX: f32 = 0.3 * std::f32::consts::PI;

/// A glance pose in the zone's frame: x ∈ [−1, 1] across the zone, φ ∈ [−0.3π, 0.3π] about
/// the y axis. The other pose components are fixed: y = 0, no roll or yaw, height set by the
/// controller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorPose {
    /// Position across the zone, in units of [`ZONE_HALF_WIDTH`].
    pub x: f32,
    /// Tilt about the y axis (rad).
    pub phi: f32,
}

impl SensorPose {
    /// A pose, checked against the ranges.
    pub fn new(x: f32, phi: f32) -> Result<Self> {
        let check = |what, value: f32, max: f32| {
            if value.is_finite() && value.abs() <= max {
                Ok(())
            } else {
                Err(Error::PoseOutOfRange {
                    what,
                    value,
                    min: -max,
                    max,
                })
            }
        };
        check("x", x, 1.0)?;
        check("phi", phi, PHI_MAX)?;
        Ok(Self { x, phi })
    }
}

/// How a glance ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Event {
    /// A taxel passed the threshold: the glance succeeded.
    Tactile,
    /// The descent reached the end of its stroke without a tactile event.
    NoContact,
    /// The total contact force passed its limit first (failed glance).
    OverForce,
    /// The non-sensitive housing touched the object first, pushing the probe off its path
    /// (failed glance).
    Deviation,
}

impl Event {
    /// Every event, in the order of their numeric codes.
    pub const ALL: [Event; 4] = [
        Event::Tactile,
        Event::NoContact,
        Event::OverForce,
        Event::Deviation,
    ];

    /// The event's name.
    pub fn name(self) -> &'static str {
        match self {
            Event::Tactile => "tactile",
            Event::NoContact => "no-contact",
            Event::OverForce => "over-force",
            Event::Deviation => "deviation",
        }
    }

    /// Whether the glance succeeded.
    pub fn is_success(self) -> bool {
        self == Event::Tactile
    }
}

/// The haptic-glance controller's parameters (thesis §12.1.2).
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Clearance above the highest point any probe part can reach at the approach height (mm).
    pub clearance: f32,
    /// Descent per control step (mm): slow, so the stop overshoots the threshold by little.
    pub step: f32,
    /// A taxel reading that counts as a tactile event (full scale).
    pub threshold: f32,
    /// The largest total contact force before the glance is aborted, in taxel full-scale
    /// loads (one taxel compressed to full scale carries 1).
    pub max_force: f32,
    /// Lowest height of the pad's centre in the zone frame (mm): the end of the stroke.
    pub stroke_end: f32,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            clearance: 5.0,
            // 0.005 mm a step: a tenth of the first-contact compression on a flat surface.
            step: 0.005,
            // A low first-contact threshold (the Myrmex' strength): 5 % of full scale, reached
            // at 0.05 mm compression on a flat surface.
            threshold: 0.05,
            // Twice what a full-pad flat contact carries at the threshold (256 × 0.05), so a
            // normal glance never trips it.
            max_force: 25.6,
            // Far below every surface the pad can meet (the boards lie 40 mm below the zone's
            // origin, and a tilted pad's centre rides up to 32 mm above its lowest taxel).
            stroke_end: -BLOCK_DEPTH + 10.0,
        }
    }
}

impl ControllerConfig {
    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        let positive = |v: f32| v.is_finite() && v > 0.0;
        if !(self.clearance.is_finite() && self.clearance >= 0.0) {
            return Err(Error::InvalidConfig("clearance must be at least 0".into()));
        }
        if !positive(self.step) {
            return Err(Error::InvalidConfig("step must be positive".into()));
        }
        if !positive(self.threshold) {
            return Err(Error::InvalidConfig("threshold must be positive".into()));
        }
        if !positive(self.max_force) {
            return Err(Error::InvalidConfig("max_force must be positive".into()));
        }
        if !self.stroke_end.is_finite() {
            return Err(Error::InvalidConfig("stroke_end must be finite".into()));
        }
        Ok(())
    }
}

/// The result of one haptic glance.
#[derive(Clone, Debug, PartialEq)]
pub struct Glance {
    /// Index of the object in [`STIMULI`].
    pub object: usize,
    /// The commanded pose.
    pub pose: SensorPose,
    /// How the glance ended.
    pub event: Event,
    /// Deepest foam compression when the glance stopped (mm; 0 without contact).
    pub depth: f32,
    /// The reading when the glance stopped, row-major (`taxels × taxels`, rows along y).
    pub pressure: Vec<f32>,
}

/// What the controller reads at one descent: the total force, the deepest compression and a
/// bound on the largest reading.
struct Load {
    force: f32,
    depth: f32,
    peak_bound: f32,
}

/// The probe's contact with one object at one pose, computed once at the approach height;
/// the descent then only evaluates it at growing descents (1-D).
enum Contact {
    /// Per taxel, the vertical gap to the object below it (infinite when the ray misses).
    Patch { gaps: Vec<f32> },
    /// The two contact points of the pad's manifold touched first: position on the pad in
    /// taxel units, the descent at which the point touches, and how much its compression grows
    /// per mm of descent.
    Point { points: Vec<(f32, f32, f32, f32)> },
}

/// The simulator: the sensor, the controller and the stimuli in their zones.
///
/// ```
/// use tactile::{Event, SensorPose, Simulator, object_index};
///
/// let sim = Simulator::default();
/// let edge = object_index("edge")?;
/// let glance = sim.glance(edge, SensorPose::new(0.0, 0.0)?, 7)?;
/// assert_eq!(glance.event, Event::Tactile);
/// assert_eq!(glance.pressure.len(), 256);
/// # Ok::<(), tactile::Error>(())
/// ```
pub struct Simulator {
    sensor: SensorConfig,
    controller: ControllerConfig,
    stimuli: Vec<Stimulus>,
    kernel: Vec<f32>,
    offsets: Vec<(f32, f32)>,
    pad: Cuboid,
    housing: Cuboid,
    approach_height: f32,
}

impl Default for Simulator {
    fn default() -> Self {
        Self::new(SensorConfig::default(), ControllerConfig::default())
            .expect("the default configuration is valid")
    }
}

/// Height of the housing above the foam (mm); only its lower part can ever touch.
const HOUSING_HEIGHT: f32 = 30.0;

impl Simulator {
    /// A simulator with the given sensor and controller, and the objects of [`STIMULI`].
    pub fn new(sensor: SensorConfig, controller: ControllerConfig) -> Result<Self> {
        sensor.validate()?;
        controller.validate()?;
        let stimuli: Vec<Stimulus> = STIMULI
            .iter()
            .enumerate()
            .map(|(i, p)| Stimulus::new(p, i))
            .collect();
        let half = sensor.pad_size() / 2.0;
        let top = stimuli.iter().map(|s| s.top).fold(f32::MIN, f32::max);
        // Tilted by φ, the probe reaches half a pad below its centre times sin φ.
        let approach_height = top + controller.clearance + half * PHI_MAX.sin() + 1.0;
        if controller.stroke_end >= approach_height {
            return Err(Error::InvalidConfig(
                "stroke_end must lie below the approach height".into(),
            ));
        }
        Ok(Self {
            kernel: sensor.spread_kernel(),
            offsets: sensor.taxel_offsets().collect(),
            pad: Cuboid::new(Vector::new(
                half,
                half,
                sensor.foam_thickness.max(0.1) / 2.0,
            )),
            housing: Cuboid::new(Vector::new(half, half, HOUSING_HEIGHT / 2.0)),
            sensor,
            controller,
            stimuli,
            approach_height,
        })
    }

    /// The sensor's configuration.
    pub fn sensor(&self) -> &SensorConfig {
        &self.sensor
    }

    /// The controller's configuration.
    pub fn controller(&self) -> &ControllerConfig {
        &self.controller
    }

    /// Number of objects.
    pub fn object_count(&self) -> usize {
        self.stimuli.len()
    }

    /// Executes one haptic glance at `pose` onto object `object`; `noise_seed` seeds the
    /// reading noise (the trajectory itself is deterministic).
    pub fn glance(&self, object: usize, pose: SensorPose, noise_seed: u64) -> Result<Glance> {
        self.glance_in_stream(object, pose, noise_seed, 0)
    }

    /// A glance whose noise comes from stream `stream` of `seed`: datasets give every glance
    /// its own stream, so a glance's noise does not depend on which thread runs it.
    pub(crate) fn glance_in_stream(
        &self,
        object: usize,
        pose: SensorPose,
        seed: u64,
        stream: u64,
    ) -> Result<Glance> {
        let mut glance = self.imprint(object, pose)?;
        self.sensor
            .read(&mut glance.pressure, &mut noise_stream(seed, stream));
        Ok(glance)
    }

    /// The glance without reading noise or quantisation: the noise-free pressure image the
    /// controller stopped at.
    pub(crate) fn imprint(&self, object: usize, pose: SensorPose) -> Result<Glance> {
        let stimulus = self.stimuli.get(object).ok_or(Error::ObjectIndex {
            index: object,
            count: self.stimuli.len(),
        })?;
        let pose = SensorPose::new(pose.x, pose.phi)?;
        let (event, depth, pressure) = self.run_controller(stimulus, pose);
        Ok(Glance {
            object,
            pose,
            event,
            depth,
            pressure,
        })
    }

    /// The controller's state machine (§12.1.2): approach above the pose at the safe height,
    /// descend step by step while watching the events, retract on the first one.
    fn run_controller(&self, stimulus: &Stimulus, pose: SensorPose) -> (Event, f32, Vec<f32>) {
        // `Descend` counts control steps below the approach height.
        enum Phase {
            Approach,
            Descend { steps: u32 },
            Retract { event: Event, depth: f32 },
        }
        let local = self.local_probe_pose(pose);
        let probe = stimulus.zone * local;
        let stroke = self.approach_height - self.controller.stroke_end;
        let step = self.controller.step;
        let mut pressure = vec![0.0; self.sensor.taxel_count()];
        let mut raw = vec![0.0; self.sensor.taxel_count()];
        let mut contact = None;
        let mut housing_touch = f32::INFINITY;
        let mut phase = Phase::Approach;
        loop {
            phase = match phase {
                Phase::Approach => {
                    // At the approach height nothing touches; compute the geometry once.
                    let c = self.contact(stimulus, &probe, &local, stroke);
                    housing_touch = self.housing_touch(stimulus, &local, stroke);
                    // Before the first step at which any part can touch, nothing changes:
                    // jump there instead of stepping through free space.
                    let first = c.first_touch().min(housing_touch).min(stroke);
                    contact = Some(c);
                    Phase::Descend {
                        steps: (first / step).floor().max(0.0) as u32,
                    }
                }
                Phase::Descend { steps } => {
                    // Counted in whole steps, so the descent carries no accumulated rounding.
                    let descent = steps as f32 * step;
                    let c = contact.as_ref().expect("set on approach");
                    let load = self.load(c, descent, &mut raw);
                    let mut event = if descent >= housing_touch {
                        Some(Event::Deviation)
                    } else if load.force >= self.controller.max_force {
                        Some(Event::OverForce)
                    } else if descent + step > stroke {
                        Some(Event::NoContact)
                    } else {
                        None
                    };
                    // No taxel can read more than `peak_bound`: only then is the image needed.
                    if event.is_some() || load.peak_bound >= self.controller.threshold {
                        self.image(c, descent, &raw, &mut pressure);
                        let peak = pressure.iter().copied().fold(0.0, f32::max);
                        if event.is_none() && peak >= self.controller.threshold {
                            event = Some(Event::Tactile);
                        }
                    }
                    match event {
                        Some(event) => Phase::Retract {
                            event,
                            depth: load.depth,
                        },
                        None => Phase::Descend { steps: steps + 1 },
                    }
                }
                Phase::Retract { event, depth } => return (event, depth, pressure),
            };
        }
    }

    /// The pad's pose (its sensing surface's centre) in the zone frame at the approach height.
    fn local_probe_pose(&self, pose: SensorPose) -> Pose {
        Pose::from_parts(
            Vector::new(pose.x * ZONE_HALF_WIDTH, 0.0, self.approach_height),
            Rot3::from_rotation_y(pose.phi),
        )
    }

    /// The descent direction: the zone's downward z axis, in the world.
    fn down(stimulus: &Stimulus) -> Vector {
        stimulus.zone.rotation * Vector::new(0.0, 0.0, -1.0)
    }

    /// Descent at which the housing first touches the object (infinite if never in `stroke`).
    fn housing_touch(&self, stimulus: &Stimulus, local: &Pose, stroke: f32) -> f32 {
        let centre = self.sensor.foam_thickness + HOUSING_HEIGHT / 2.0;
        Self::touch(&self.housing, centre, local, stimulus, stroke)
    }

    /// Descent at which `shape`, centred `centre` above the sensing surface of the pad at
    /// `local` (zone frame), first touches the stimulus when moved straight down (infinite if
    /// never in `stroke`).
    ///
    /// The probe only tilts about y, the axis the stimulus is extruded along, so the box meets
    /// it where its cross section meets the profile, computed exactly in the plane. A shape
    /// cast would run GJK, whose simplex the parallel edges of box and extrusion make
    /// degenerate: parry3d then reports touches up to 0.05 mm early, and at some poses fails an
    /// assertion (`docs/upstream/parry3d-tetrahedron.md`).
    fn touch(shape: &Cuboid, centre: f32, local: &Pose, stimulus: &Stimulus, stroke: f32) -> f32 {
        let Vector { x: hx, z: hz, .. } = shape.half_extents;
        let section = [(-hx, -hz), (hx, -hz), (hx, hz), (-hx, hz)].map(|(x, z)| {
            let p = local.transform_point(Vector::new(x, 0.0, centre + z));
            [p.x, p.z]
        });
        let descent = stimulus.descent_to_touch(&section);
        if descent <= stroke {
            descent
        } else {
            f32::INFINITY
        }
    }

    fn contact(&self, stimulus: &Stimulus, probe: &Pose, local: &Pose, stroke: f32) -> Contact {
        match self.sensor.model {
            Model::Patch => {
                let down = Self::down(stimulus);
                let gaps = self
                    .offsets
                    .iter()
                    .map(|&(u, v)| {
                        let origin = probe.transform_point(Vector::new(u, v, 0.0));
                        stimulus
                            .shape
                            .cast_ray(&stimulus.zone, &Ray::new(origin, down), stroke, true)
                            .unwrap_or(f32::INFINITY)
                    })
                    .collect();
                Contact::Patch { gaps }
            }
            Model::Point => self.point_contact(stimulus, probe, local, stroke),
        }
    }

    /// The pad's contact manifold with the object, taken where the pad first touches it, with a
    /// prediction margin covering the compressions the descent can still reach.
    fn point_contact(
        &self,
        stimulus: &Stimulus,
        probe: &Pose,
        local: &Pose,
        stroke: f32,
    ) -> Contact {
        let slab = Pose::from_translation(Vector::new(0.0, 0.0, self.pad.half_extents.z));
        let pad_at_start = *probe * slab;
        let touch = Self::touch(&self.pad, self.pad.half_extents.z, local, stimulus, stroke);
        if !touch.is_finite() {
            return Contact::Point { points: Vec::new() };
        }
        let down = Self::down(stimulus);
        let pad = Pose::from_translation(down * touch) * pad_at_start;
        // The deepest point reaches the threshold alone after threshold / stiffness of
        // compression (plus one step of overshoot); points farther away never matter.
        let prediction =
            2.0 * (self.controller.threshold / self.sensor.stiffness + self.controller.step);
        let mut manifolds: Vec<ContactManifold<(), ()>> = Vec::new();
        let mut workspace = None;
        let found = DefaultQueryDispatcher.contact_manifolds(
            &pad.inv_mul(&stimulus.zone),
            &self.pad,
            &stimulus.shape,
            prediction.min(stroke),
            &mut manifolds,
            &mut workspace,
        );
        if found.is_err() {
            return Contact::Point { points: Vec::new() };
        }
        let local_down = pad.rotation.inverse() * down;
        // Moving the pad down by s closes a gap along the normal by s · (n · down).
        let mut points = manifolds
            .iter()
            .map(|m| (m, m.local_n1.dot(local_down)))
            .filter(|&(_, rate)| rate > 0.0)
            .flat_map(|(m, rate)| {
                m.points.iter().map(move |p| {
                    (
                        p.local_p1.x / self.sensor.pitch,
                        p.local_p1.y / self.sensor.pitch,
                        touch + p.dist / rate,
                        rate,
                    )
                })
            })
            .collect::<Vec<_>>();
        // The thesis' simulator reports two contact points at a time: keep the two touched first.
        points.sort_by(|a, b| a.2.total_cmp(&b.2));
        points.truncate(2);
        Contact::Point { points }
    }

    /// Force and depth at `descent`, and an upper bound of any taxel's reading; for the patch
    /// model, writes every taxel's own pressure (before the foam's spread) to `raw`.
    fn load(&self, contact: &Contact, descent: f32, raw: &mut [f32]) -> Load {
        let k = self.sensor.stiffness;
        let (mut force, mut depth) = (0.0f32, 0.0f32);
        match contact {
            Contact::Patch { gaps } => {
                for (r, &g) in raw.iter_mut().zip(gaps) {
                    let pen = (descent - g).max(0.0);
                    depth = depth.max(pen);
                    *r = k * pen;
                    force += *r;
                }
                // The spread kernel is normalised: no reading exceeds the largest raw pressure.
                Load {
                    force,
                    depth,
                    peak_bound: k * depth,
                }
            }
            Contact::Point { points } => {
                for &(_, _, touch, rate) in points {
                    let pen = ((descent - touch) * rate).max(0.0);
                    depth = depth.max(pen);
                    force += k * pen;
                }
                // Each Gaussian peaks at its force: no reading exceeds their sum.
                Load {
                    force,
                    depth,
                    peak_bound: force,
                }
            }
        }
    }

    /// The noise-free pressure image at `descent`, from `raw` of [`Self::load`] (patch) or
    /// from the contact points (point).
    fn image(&self, contact: &Contact, descent: f32, raw: &[f32], pressure: &mut [f32]) {
        match contact {
            Contact::Patch { .. } => spread(raw, self.sensor.taxels, &self.kernel, pressure),
            Contact::Point { points } => {
                pressure.fill(0.0);
                let n = self.sensor.taxels;
                let half = (n as f32 - 1.0) / 2.0;
                let s2 = 2.0 * self.sensor.spread.max(1e-3).powi(2);
                for &(u, v, touch, rate) in points {
                    let f = self.sensor.stiffness * ((descent - touch) * rate).max(0.0);
                    if f == 0.0 {
                        continue;
                    }
                    for (i, p) in pressure.iter_mut().enumerate() {
                        let (du, dv) = ((i % n) as f32 - half - u, (i / n) as f32 - half - v);
                        *p += f * (-(du * du + dv * dv) / s2).exp();
                    }
                }
            }
        }
    }
}

/// Stream `stream` of the PCG generator seeded by `seed`: every glance of a dataset draws its
/// noise from its own stream.
pub(crate) fn noise_stream(seed: u64, stream: u64) -> rand_pcg::Pcg64 {
    rand_pcg::Pcg64::new(u128::from(seed), u128::from(stream))
}

impl Contact {
    /// The smallest descent at which any taxel or contact point is compressed.
    fn first_touch(&self) -> f32 {
        match self {
            Contact::Patch { gaps } => gaps.iter().copied().fold(f32::INFINITY, f32::min),
            Contact::Point { points } => points.iter().map(|p| p.2).fold(f32::INFINITY, f32::min),
        }
    }
}

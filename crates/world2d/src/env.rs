//! The episodic environment: actions, rules, rewards and sensors on top of the physics.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::action::{Action, Location, action_count, decode};
use crate::error::Error;
use crate::frame::Frame;
use crate::geometry::{
    DOMAIN_HALF, GOAL_RADIUS, OUTSIDE_MAX, OUTSIDE_MIN, Pose, RANGE_RADIUS, TARGET_RADIUS,
    tool_points,
};
use crate::math::Vec2;
use crate::physics::{Body, Motion, execute};
use crate::render;
use crate::task::{Scenario, Task};

/// Size of the largest action space (11; Tool-Centered has 10).
pub const MAX_ACTIONS: usize = 11;

/// Length of the distance sensor vector s_dist: six distances and the one-hot location.
pub const DISTANCE_DIM: usize = 11;

/// A picking location counts as inside the range up to this slack, which absorbs the contact
/// solver's small drift of a location held at the border while it pushes something.
const RANGE_SLACK: f32 = 0.02;

/// The distance sensor s_dist = (|M1T|, |M2T|, |M3T|, |M1O|, |M2O|, |M3O|, L) (eq. 8.1) of a
/// configuration, with L one-hot over (home, target, M1, M2, M3).
#[must_use]
pub fn distance_sensor(state: &Task, selected: Location) -> [f32; DISTANCE_DIM] {
    let target = state.target.position;
    let points = tool_points(&state.tool);
    let mut s = [0.0; DISTANCE_DIM];
    for (i, p) in points.iter().enumerate() {
        s[i] = (*p - target).length();
        s[3 + i] = p.length();
    }
    s[6 + selected.one_hot_index()] = 1.0;
    s
}

/// How a world behaves; every field has the thesis' default.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WorldConfig {
    /// Which start states are drawn and whether the target may be picked.
    pub scenario: Scenario,
    /// The action set: the frame the move actions refer to.
    pub frame: Frame,
    /// Reward for placing the target in the goal area.
    pub goal_reward: f32,
    /// Whether the first tool–target contact of an episode earns 0.1 · `goal_reward`.
    pub contact_reward: bool,
    /// Probability that a uniformly random action is executed instead of the chosen one.
    pub action_noise: f64,
    /// Episode length limit (the episode is truncated after this many steps).
    pub max_steps: u32,
    /// Which actions the action noise draws from.
    #[cfg_attr(feature = "serde", serde(default))]
    pub noise_actions: NoiseActions,
    /// Extension-of-Reach targets have their centre between
    /// [`OUTSIDE_MIN`](crate::OUTSIDE_MIN) and this many units from O.
    #[cfg_attr(feature = "serde", serde(default = "default_outside_max"))]
    pub outside_max: f32,
}

#[cfg(feature = "serde")]
fn default_outside_max() -> f32 {
    OUTSIDE_MAX
}

/// The actions a noisy step executes instead of the chosen one (§8.4 says only "a random
/// action").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum NoiseActions {
    /// Any of the action space's actions, including those outside A(s), which do nothing.
    #[default]
    All,
    /// One of the valid actions A(s) of the current state (all of them in a dead end).
    Valid,
}

impl std::str::FromStr for NoiseActions {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "all" => Ok(NoiseActions::All),
            "valid" => Ok(NoiseActions::Valid),
            _ => Err(Error::UnknownName {
                kind: "noise actions",
                name: s.to_owned(),
                expected: "all, valid".into(),
            }),
        }
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            // The thesis' main task (§9).
            scenario: Scenario::ExtensionOfReach,
            // The best-ranked action set of Tab. 9.1.
            frame: Frame::TargetToolGoal,
            // r_goal of the linear and DQN learners (§8.4); RAA3C uses 1.
            goal_reward: 10.0,
            // Off by default, as in §9 and §10.
            contact_reward: false,
            // "a random action with a probability of 0.1" (§8.4).
            action_noise: 0.1,
            // "the maximal number of steps per episode is set to 100" (§8.4).
            max_steps: 100,
            noise_actions: NoiseActions::All,
            // "slightly outside the agent's interaction range" (§8.4).
            outside_max: OUTSIDE_MAX,
        }
    }
}

impl WorldConfig {
    /// Checks the numeric fields.
    pub fn validate(&self) -> Result<(), Error> {
        if !self.goal_reward.is_finite() {
            return Err(Error::InvalidConfig("goal_reward must be finite".into()));
        }
        if !(0.0..=1.0).contains(&self.action_noise) {
            return Err(Error::InvalidConfig(format!(
                "action_noise must lie in [0, 1], got {}",
                self.action_noise
            )));
        }
        if self.max_steps == 0 {
            return Err(Error::InvalidConfig("max_steps must be at least 1".into()));
        }
        let widest = DOMAIN_HALF - TARGET_RADIUS;
        if !(self.outside_max > OUTSIDE_MIN && self.outside_max <= widest) {
            return Err(Error::InvalidConfig(format!(
                "outside_max must lie in ({OUTSIDE_MIN}, {widest}], got {}",
                self.outside_max
            )));
        }
        Ok(())
    }

    /// Number of actions in this configuration's action space (11, or 10 in Tool-Centered).
    #[must_use]
    pub const fn n_actions(&self) -> usize {
        action_count(self.scenario.target_pickable())
    }
}

/// What one step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step {
    /// Reward of this step.
    pub reward: f32,
    /// The target reached the goal area.
    pub terminated: bool,
    /// The step limit was reached without success.
    pub truncated: bool,
    /// The action actually executed (differs from the chosen one after action noise).
    pub executed_action: usize,
    /// Tool and target touched for the first time in this episode during this step.
    pub first_contact: bool,
}

/// One tool-use world: an episode at a time.
///
/// A world is a plain value (the physics runs in a fresh engine per motion, see the physics
/// module), so cloning it — or serialising it with the `serde` feature — gives a copy with
/// exactly the same future.
#[derive(Clone)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct World {
    config: WorldConfig,
    rng: Pcg64Mcg,
    task: Task,
    target: Pose,
    tool: Pose,
    selected: Location,
    steps: u32,
    contacted: bool,
    #[cfg_attr(feature = "serde", serde(skip))]
    canvas: Vec<u8>,
}

impl World {
    /// A world with its first episode drawn from `seed`.
    pub fn new(config: WorldConfig, seed: u64) -> Result<Self, Error> {
        config.validate()?;
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let task = config.scenario.sample_within(&mut rng, config.outside_max);
        Ok(Self {
            config,
            rng,
            task,
            target: task.target,
            tool: task.tool,
            selected: Location::Home,
            steps: 0,
            contacted: false,
            canvas: Vec::new(),
        })
    }

    /// What a decoded world must uphold to step like one built here (see [`crate::state`]):
    /// a valid configuration and start task, finite poses no farther out than the walls let
    /// anything get, a picking location that exists in the scenario and a step count within
    /// the episode limit.
    #[cfg(feature = "serde")]
    pub(crate) fn check_restored(&self) -> Result<(), Error> {
        use crate::geometry::{TOOL_POINTS, tool_corners};
        let invalid = |why: &str| Err(Error::InvalidState(why.into()));
        self.config.validate()?;
        self.task.validate()?;
        let far = 2.0 * DOMAIN_HALF;
        let inside = |p: Vec2| p.is_finite() && p.abs().max_element() <= far;
        let placed = self.target.is_finite()
            && self.tool.is_finite()
            && inside(self.target.position)
            && tool_corners(&self.tool).into_iter().all(inside);
        if !placed {
            return invalid("the objects are not finite poses inside the domain");
        }
        let exists = match self.selected {
            Location::Home => true,
            Location::Target => self.config.scenario.target_pickable(),
            Location::Tool(i) => usize::from(i) < TOOL_POINTS.len(),
        };
        if !exists {
            return invalid("the selected picking location does not exist in this scenario");
        }
        if self.steps > self.config.max_steps {
            return invalid("more steps taken than the episode limit allows");
        }
        Ok(())
    }

    /// The configuration.
    #[must_use]
    pub fn config(&self) -> &WorldConfig {
        &self.config
    }

    /// Re-seeds the world's random stream (start states and action noise).
    pub fn reseed(&mut self, seed: u64) {
        self.rng = Pcg64Mcg::seed_from_u64(seed);
    }

    /// Starts a new episode from a start task drawn from the scenario.
    pub fn reset(&mut self) {
        let task = self
            .config
            .scenario
            .sample_within(&mut self.rng, self.config.outside_max);
        self.start(task);
    }

    /// Starts a new episode from the given task (used by curricula); invalid tasks are rejected.
    pub fn reset_to(&mut self, task: Task) -> Result<(), Error> {
        task.validate()?;
        self.start(task);
        Ok(())
    }

    fn start(&mut self, task: Task) {
        self.task = task;
        self.target = task.target;
        self.tool = task.tool;
        self.selected = Location::Home;
        self.steps = 0;
        self.contacted = false;
    }

    /// The task the current episode started from.
    #[must_use]
    pub fn start_task(&self) -> Task {
        self.task
    }

    /// The current poses as a task (the state of the objects).
    #[must_use]
    pub fn current_task(&self) -> Task {
        Task {
            target: self.target,
            tool: self.tool,
        }
    }

    /// The selected picking location.
    #[must_use]
    pub fn selected(&self) -> Location {
        self.selected
    }

    /// Steps taken in this episode.
    #[must_use]
    pub fn steps(&self) -> u32 {
        self.steps
    }

    /// Whether tool and target have touched in this episode.
    #[must_use]
    pub fn contacted(&self) -> bool {
        self.contacted
    }

    /// The world position of a picking location.
    #[must_use]
    pub fn location(&self, location: Location) -> Vec2 {
        match location {
            Location::Home => Vec2::ZERO,
            Location::Target => self.target.position,
            Location::Tool(i) => tool_points(&self.tool)[usize::from(i)],
        }
    }

    /// Whether a location may be selected now: home always; the target (if the scenario
    /// allows it) and tool locations only inside the interaction range.
    #[must_use]
    pub fn selectable(&self, location: Location) -> bool {
        match location {
            Location::Home => true,
            Location::Target if !self.config.scenario.target_pickable() => false,
            _ => self.location(location).length() <= RANGE_RADIUS + RANGE_SLACK,
        }
    }

    /// Which actions can change the state now (the thesis' A(s) ⊆ A, §8.3.1): selecting a
    /// reachable location other than the selected one, and manipulating the selected object —
    /// not while home is selected, and no rotation of the target, a disc. Entries at and past
    /// [`WorldConfig::n_actions`] are `false`. The other actions are allowed but do nothing.
    /// The mask is all `false` in a dead end: home selected and nothing within reach (the
    /// target can push the tool out of the range).
    #[must_use]
    pub fn action_mask(&self) -> [bool; MAX_ACTIONS] {
        let pickable = self.config.scenario.target_pickable();
        let mut mask = [false; MAX_ACTIONS];
        for (i, valid) in mask.iter_mut().enumerate().take(self.config.n_actions()) {
            *valid = match decode(i, pickable).expect("index within the action space") {
                Action::Select(location) => location != self.selected && self.selectable(location),
                Action::Rotate { .. } => matches!(self.selected, Location::Tool(_)),
                Action::Move { .. } => self.selected != Location::Home,
            };
        }
        mask
    }

    /// Executes one action (an index into the action space, see [`crate::decode`]).
    pub fn step(&mut self, action: usize) -> Result<Step, Error> {
        let n_actions = self.config.n_actions();
        if action >= n_actions {
            return Err(Error::InvalidAction {
                action: action as i64,
                n_actions,
            });
        }
        let executed = if self.rng.random_bool(self.config.action_noise) {
            match self.config.noise_actions {
                NoiseActions::All => self.rng.random_range(0..n_actions),
                NoiseActions::Valid => {
                    let mask = self.action_mask();
                    let valid = mask[..n_actions].iter().filter(|&&m| m).count();
                    if valid == 0 {
                        self.rng.random_range(0..n_actions)
                    } else {
                        let k = self.rng.random_range(0..valid);
                        (0..n_actions)
                            .filter(|&i| mask[i])
                            .nth(k)
                            .expect("k < valid")
                    }
                }
            }
        } else {
            action
        };
        let pickable = self.config.scenario.target_pickable();
        let touched = match decode(executed, pickable).expect("index checked above") {
            Action::Select(location) => {
                if self.selectable(location) {
                    self.selected = location;
                }
                false
            }
            manipulation => self.manipulate(manipulation)?,
        };
        self.steps += 1;
        let first_contact = touched && !self.contacted;
        self.contacted |= touched;
        let terminated = self.target.position.length() <= GOAL_RADIUS;
        let mut reward = if terminated {
            self.config.goal_reward
        } else {
            0.0
        };
        if first_contact && self.config.contact_reward {
            reward += 0.1 * self.config.goal_reward;
        }
        Ok(Step {
            reward,
            terminated,
            truncated: !terminated && self.steps >= self.config.max_steps,
            executed_action: executed,
            first_contact,
        })
    }

    /// Moves or rotates the selected object; nothing happens while home is selected.
    fn manipulate(&mut self, action: Action) -> Result<bool, Error> {
        let body = match self.selected {
            Location::Home => return Ok(false),
            Location::Target => Body::Target,
            Location::Tool(_) => Body::Tool,
        };
        let pivot = self.location(self.selected);
        let motion = match action {
            // The target is a disc turned about its own centre: nothing observable changes,
            // so (as in A(s), §8.3.1) its rotation is a no-op.
            Action::Rotate { .. } if body == Body::Target => return Ok(false),
            Action::Rotate { positive } => Motion::Rotate {
                pivot,
                angle: if positive { 1.0 } else { -1.0 } * std::f32::consts::FRAC_PI_4,
            },
            Action::Move { axis, positive } => {
                let axes = self.config.frame.axes(self.target.position, &self.tool);
                let step = axes[usize::from(axis)] * if positive { 1.0 } else { -1.0 };
                // The rope to O: the selected location never leaves the interaction range.
                let end = (pivot + step).clamp_length_max(RANGE_RADIUS);
                Motion::Translate(end - pivot)
            }
            Action::Select(_) => unreachable!("selections are handled by the caller"),
        };
        execute(&mut self.target, &mut self.tool, body, motion)
    }

    /// The distance sensor s_dist of the current state, see [`distance_sensor`].
    #[must_use]
    pub fn distances(&self) -> [f32; DISTANCE_DIM] {
        distance_sensor(&self.current_task(), self.selected)
    }

    /// Renders the 84 × 84 agent image (inverted grayscale, 0 = empty) into `out`.
    pub fn render_agent(&mut self, out: &mut [u8]) -> Result<(), Error> {
        let scene = self.scene();
        render::agent_image(&scene, &mut self.canvas, out)
    }

    /// Renders the 300 × 300 RGB view for people into `out` (row-major, 3 bytes a pixel).
    pub fn render_rgb(&self, out: &mut [u8]) -> Result<(), Error> {
        render::rgb_image(&self.scene(), out)
    }

    fn scene(&self) -> render::Scene {
        render::Scene {
            target: self.target,
            tool: self.tool,
            selected: self.location(self.selected),
        }
    }

    /// The tool pose.
    #[must_use]
    pub fn tool(&self) -> Pose {
        self.tool
    }

    /// The target pose.
    #[must_use]
    pub fn target(&self) -> Pose {
        self.target
    }
}

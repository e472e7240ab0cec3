//! The tool-use world as learning environments of the linear learners (§8.5.1, §10): the
//! world itself ([`WorldEnv`], observation s_dist, mask A(s)), the source tasks of skill
//! transfer ([`SourceTasks`]) and the environment that switches between source and target
//! tasks inside one run ([`CurriculumEnv`]).
//!
//! A task's sensor-space description s is the distance part of s_dist (eq. 8.1) at its start:
//! the six tool–target and tool–origin distances. The one-hot location is left out because
//! every episode starts at home, so it is the same for every task and would only add a
//! constant to every similarity.

use rand::Rng;

use crate::linear_rl::{Environment, Outcome};
use crate::seeding::derive_seed;
use crate::world2d::{
    self, DISTANCE_DIM, Location, Scenario, Task, World, WorldConfig, distance_sensor,
};
use curriculum::{Curriculum, CurriculumConfig, Episode, TaskSpace};

/// Errors of a learning environment: building it or stepping its world.
#[derive(Debug, thiserror::Error)]
pub enum EnvError {
    /// The world rejected its configuration.
    #[error(transparent)]
    World(#[from] world2d::Error),
    /// The curriculum rejected its configuration.
    #[error(transparent)]
    Curriculum(#[from] curriculum::Error),
}

/// The tool-use world as a learning environment: observation s_dist, mask A(s).
pub struct WorldEnv {
    world: World,
    use_mask: bool,
}

impl WorldEnv {
    /// A world with the given configuration and seed.
    pub fn new(config: WorldConfig, seed: u64, use_mask: bool) -> Result<Self, world2d::Error> {
        Ok(Self {
            world: World::new(config, seed)?,
            use_mask,
        })
    }

    /// Starts the next episode from `task` instead of a start state of the scenario.
    pub fn reset_to(&mut self, task: world2d::Task) -> Result<(), world2d::Error> {
        self.world.reset_to(task)
    }

    /// The world.
    #[must_use]
    pub fn world(&self) -> &World {
        &self.world
    }
}

impl Environment for WorldEnv {
    type Error = world2d::Error;

    fn n_actions(&self) -> usize {
        self.world.config().n_actions()
    }

    fn observation_len(&self) -> usize {
        DISTANCE_DIM
    }

    fn reset(&mut self) {
        self.world.reset();
    }

    fn observe(&self, out: &mut [f32]) {
        out.copy_from_slice(&self.world.distances());
    }

    fn action_mask(&self, mask: &mut [bool]) {
        if self.use_mask {
            mask.copy_from_slice(&self.world.action_mask()[..mask.len()]);
        } else {
            mask.fill(true);
        }
    }

    fn step(&mut self, action: usize) -> Result<Outcome, world2d::Error> {
        let step = self.world.step(action)?;
        Ok(Outcome {
            reward: step.reward,
            terminated: step.terminated,
            truncated: step.truncated,
        })
    }
}

/// Length of a task's sensor-space description: the six distances of s_dist.
pub const TASK_EMBEDDING_DIM: usize = 6;

/// The source tasks of §10: Single-Object start states, embedded by their distances.
#[derive(Clone, Copy, Debug, Default)]
pub struct SourceTasks;

impl TaskSpace for SourceTasks {
    type Task = Task;

    fn sample_source<R: Rng + ?Sized>(&self, rng: &mut R) -> Task {
        Scenario::SingleObject.sample(rng)
    }

    fn embedding_dim(&self) -> usize {
        TASK_EMBEDDING_DIM
    }

    fn embed(&self, task: &Task, out: &mut [f32]) {
        out.copy_from_slice(&distance_sensor(task, Location::Home)[..TASK_EMBEDDING_DIM]);
    }
}

/// Stream index of the curriculum under a learning environment's seed.
const CURRICULUM_STREAM: u64 = 7;

/// The learning environment of a skill-transfer run: each episode starts from the task the
/// curriculum picks (a source task, or a target task drawn by the world's own scenario), and
/// an episode that ends with `terminated` counts as solved.
pub struct CurriculumEnv {
    env: WorldEnv,
    curriculum: Curriculum<SourceTasks>,
    source: bool,
    solved: bool,
}

impl CurriculumEnv {
    /// A world for the target scenario of `world` with a curriculum of `config`; the world
    /// draws from `seed`, the curriculum from a stream derived from it.
    pub fn new(
        world: WorldConfig,
        config: &CurriculumConfig,
        seed: u64,
        use_mask: bool,
    ) -> Result<Self, EnvError> {
        let curriculum =
            Curriculum::new(SourceTasks, config, derive_seed(seed, &[CURRICULUM_STREAM]))?;
        Ok(Self {
            env: WorldEnv::new(world, seed, use_mask)?,
            curriculum,
            source: false,
            solved: false,
        })
    }
}

impl Environment for CurriculumEnv {
    type Error = EnvError;

    fn n_actions(&self) -> usize {
        self.env.n_actions()
    }

    fn observation_len(&self) -> usize {
        self.env.observation_len()
    }

    fn reset(&mut self) {
        self.curriculum.report(self.solved);
        self.solved = false;
        match self.curriculum.next_task() {
            Episode::Source(task) => {
                self.source = true;
                self.env
                    .reset_to(task)
                    .expect("Scenario::sample draws only valid tasks");
            }
            Episode::Target => {
                self.source = false;
                self.env.reset();
            }
        }
    }

    fn is_source_episode(&self) -> bool {
        self.source
    }

    fn observe(&self, out: &mut [f32]) {
        self.env.observe(out);
    }

    fn action_mask(&self, mask: &mut [bool]) {
        self.env.action_mask(mask);
    }

    fn step(&mut self, action: usize) -> Result<Outcome, EnvError> {
        let outcome = self.env.step(action)?;
        self.solved |= outcome.terminated;
        Ok(outcome)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use curriculum::Strategy;

    #[test]
    fn source_tasks_are_embedded_by_their_distances() {
        let task = Task::from_array([6.0, -6.0, 0.0, 0.0, 5.0, 0.0]);
        let mut s = [0.0; TASK_EMBEDDING_DIM];
        SourceTasks.embed(&task, &mut s);
        assert_eq!(s[..], distance_sensor(&task, Location::Home)[..6]);
    }

    #[test]
    fn a_curriculum_env_learns_source_tasks_first_and_counts_success() {
        let config = CurriculumConfig {
            strategy: Strategy::RandomSet,
            n_source: 2,
            ..CurriculumConfig::default()
        };
        let mut env = CurriculumEnv::new(WorldConfig::default(), &config, 3, true).unwrap();
        env.reset();
        assert!(env.is_source_episode());
        // A source task starts with the target inside the interaction range.
        let mut obs = [0.0; crate::world2d::DISTANCE_DIM];
        env.observe(&mut obs);
        assert!(env.env.world().target().position.length() < crate::world2d::RANGE_RADIUS);
        // Failed episodes keep the learner on source tasks.
        env.reset();
        env.reset();
        assert!(env.is_source_episode());
        assert_eq!(env.curriculum.remaining(), 2);
    }
}

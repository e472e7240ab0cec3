//! The evaluation protocol of §9.1 and §10.1.1: learn, evaluate the greedy policy at fixed
//! points, summarise independent runs.

use std::time::Instant;

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use seeding::derive_seed;

use crate::agent::{Agent, Params, Truncation};
use crate::env::Environment;
use crate::error::{Error, RunError};
use crate::features::FeatureConfig;

/// How long to learn, how to evaluate and how many runs.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Protocol {
    /// Learning steps per run (environment steps, which are also the weight updates).
    pub steps: u64,
    /// Evaluation points, evenly spaced: after `k · steps / eval_points` steps, k = 1…n.
    pub eval_points: usize,
    /// Greedy episodes per evaluation point.
    pub eval_episodes: usize,
    /// Independent runs (run in parallel).
    pub runs: usize,
    /// Success rate that counts as "solved" for the time-to-threshold figure.
    pub success_threshold: f64,
    /// Master seed; run `r` derives all its streams from it and `r`.
    pub seed: u64,
}

impl Default for Protocol {
    fn default() -> Self {
        Self {
            // "500·10³ learning steps" (§9.1).
            steps: 500_000,
            // "25 evaluated data points" (§9.1).
            eval_points: 25,
            // "evaluated over 100 episodes" (§9.1).
            eval_episodes: 100,
            // "averaged over 20 distinct learning runs" (§9.1).
            runs: 20,
            // The 80 % line of Fig. 10.2.
            success_threshold: 0.8,
            seed: 0,
        }
    }
}

impl Protocol {
    /// Checks that the protocol can run.
    pub fn validate(&self) -> Result<(), Error> {
        if self.runs == 0 || self.eval_points == 0 || self.eval_episodes == 0 {
            return Err(Error::InvalidProtocol(
                "runs, eval_points and eval_episodes must be at least 1".into(),
            ));
        }
        if self.steps < self.eval_points as u64 {
            return Err(Error::InvalidProtocol(format!(
                "steps ({}) must be at least eval_points ({})",
                self.steps, self.eval_points
            )));
        }
        if !(0.0..=1.0).contains(&self.success_threshold) {
            return Err(Error::InvalidProtocol(format!(
                "success_threshold must lie in [0, 1], got {}",
                self.success_threshold
            )));
        }
        Ok(())
    }

    /// The learning steps after which the policy is evaluated.
    #[must_use]
    pub fn eval_steps(&self) -> Vec<u64> {
        let n = self.eval_points as u64;
        (1..=n).map(|k| k * self.steps / n).collect()
    }

    /// The learning steps of the first evaluation point whose success rate reaches
    /// `success_threshold` ("time to threshold", §10.1.1), `None` if none does.
    #[must_use]
    pub fn steps_to_threshold(&self, success: &[f64]) -> Option<u64> {
        success
            .iter()
            .position(|&s| s >= self.success_threshold)
            .map(|k| self.eval_steps()[k])
    }
}

/// R_global = Σᵢ ⟨Rᵢ⟩ (eq. 9.1): the sum of the mean evaluation rewards over the points.
#[must_use]
pub fn r_global(reward: &[f64]) -> f64 {
    reward.iter().sum()
}

/// One learning run.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RunResult {
    /// ⟨R⟩ at each evaluation point: mean undiscounted return of the greedy episodes.
    pub reward: Vec<f64>,
    /// Fraction of greedy episodes that reached the goal, per evaluation point.
    pub success: Vec<f64>,
    /// R_global = Σᵢ ⟨Rᵢ⟩ (eq. 9.1).
    pub r_global: f64,
    /// Learning steps until the success rate first reached the threshold.
    pub steps_to_threshold: Option<u64>,
    /// Learning episodes started.
    pub episodes: u64,
    /// Learning steps spent in source-task episodes of a curriculum
    /// ([`Environment::is_source_episode`]); they are part of the `steps` of the run.
    pub source_steps: u64,
    /// Learning episodes that were source tasks.
    pub source_episodes: u64,
    /// Weight updates skipped because the TD error was not finite (divergence).
    pub skipped_updates: u64,
    /// Wall-clock seconds of this run (learning and evaluation), on one thread.
    pub wall_seconds: f64,
    /// The learned weights at the end of the run ([`Agent::weights`]); not part of the
    /// serialised report, which stays small.
    #[cfg_attr(feature = "serde", serde(skip))]
    pub weights: Vec<f32>,
}

/// Runs summarised: curves as mean and standard error of the mean over runs.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Summary {
    /// Learning steps of the evaluation points.
    pub eval_steps: Vec<u64>,
    /// Mean ⟨R⟩ per evaluation point.
    pub reward_mean: Vec<f64>,
    /// Standard error of the mean ⟨R⟩ (0 with a single run).
    pub reward_sem: Vec<f64>,
    /// Mean success rate per evaluation point.
    pub success_mean: Vec<f64>,
    /// Standard error of the mean success rate (0 with a single run).
    pub success_sem: Vec<f64>,
    /// Mean R_global over runs.
    pub r_global_mean: f64,
    /// Standard error of the mean R_global (0 with a single run).
    pub r_global_sem: f64,
    /// Learning steps until the *mean* success curve first reaches the threshold.
    pub steps_to_threshold: Option<u64>,
    /// Runs whose own success rate reached the threshold at some evaluation point.
    pub runs_reaching_threshold: usize,
    /// Mean success rate at the last evaluation point.
    pub final_success_rate: f64,
    /// Every run, in run order.
    pub runs: Vec<RunResult>,
}

/// Stream indices under a run's seed.
const LEARN_ENV: u64 = 0;
const EVAL_ENV: u64 = 1;
const AGENT: u64 = 2;
const EVAL_TIES: u64 = 3;

/// Trains `protocol.runs` independent learners in parallel and summarises them.
///
/// `make_env(seed)` builds an environment whose random stream is `seed`. Run `r` learns in
/// `make_env(derive_seed(s, &[0]))` with agent seed `derive_seed(s, &[2])`, where
/// `s = derive_seed(protocol.seed, &[r])` ([`seeding::derive_seed`]); every evaluation point
/// rebuilds the evaluation environment from `derive_seed(s, &[1])`, so within a run all points
/// see the same start states. Results are bitwise independent of the rayon thread count.
/// `progress` is called once per evaluation point of every run.
pub fn train<E, F>(
    make_env: &F,
    features: &FeatureConfig,
    params: &Params,
    protocol: &Protocol,
    progress: &(dyn Fn() + Sync),
) -> Result<Summary, RunError<E::Error>>
where
    E: Environment,
    E::Error: Send,
    F: Fn(u64) -> Result<E, E::Error> + Sync,
{
    train_split(make_env, make_env, features, params, protocol, progress)
}

/// [`train`] with different environments for learning and for evaluation: runs learn in
/// `make_learning_env` (a curriculum, say) and are evaluated in `make_eval_env` (the target
/// task), with the seeds of [`train`]. An evaluation environment's errors are reported as the
/// learning environment's.
pub fn train_split<L, E, FL, FE>(
    make_learning_env: &FL,
    make_eval_env: &FE,
    features: &FeatureConfig,
    params: &Params,
    protocol: &Protocol,
    progress: &(dyn Fn() + Sync),
) -> Result<Summary, RunError<L::Error>>
where
    L: Environment,
    L::Error: Send,
    E: Environment,
    E::Error: Into<L::Error>,
    FL: Fn(u64) -> Result<L, L::Error> + Sync,
    FE: Fn(u64) -> Result<E, E::Error> + Sync,
{
    protocol.validate()?;
    params.validate()?;
    let runs = (0..protocol.runs)
        .into_par_iter()
        .map(|r| {
            run_split(
                make_learning_env,
                make_eval_env,
                features,
                params,
                protocol,
                run_seed(protocol, r),
                progress,
            )
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(summarise(protocol, runs))
}

/// The seed of run `r` of `protocol` (see [`train`]): running run `r` alone with it gives the
/// run [`train`] gives, so runs can be spread over processes or machines.
#[must_use]
pub fn run_seed(protocol: &Protocol, r: usize) -> u64 {
    derive_seed(protocol.seed, &[r as u64])
}

/// One learning run with the streams of `seed` (see [`train`]).
pub fn run<E, F>(
    make_env: &F,
    features: &FeatureConfig,
    params: &Params,
    protocol: &Protocol,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<RunResult, RunError<E::Error>>
where
    E: Environment,
    F: Fn(u64) -> Result<E, E::Error> + Sync,
{
    run_split(
        make_env, make_env, features, params, protocol, seed, progress,
    )
}

/// One learning run in `make_learning_env`, evaluated in `make_eval_env` (see
/// [`train_split`]).
pub fn run_split<L, E, FL, FE>(
    make_learning_env: &FL,
    make_eval_env: &FE,
    features: &FeatureConfig,
    params: &Params,
    protocol: &Protocol,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<RunResult, RunError<L::Error>>
where
    L: Environment,
    E: Environment,
    E::Error: Into<L::Error>,
    FL: Fn(u64) -> Result<L, L::Error>,
    FE: Fn(u64) -> Result<E, E::Error>,
{
    protocol.validate()?;
    let start = Instant::now();
    let mut env =
        make_learning_env(derive_seed(seed, &[LEARN_ENV])).map_err(RunError::Environment)?;
    let n_actions = env.n_actions();
    let mut agent = Agent::new(n_actions, features, *params, derive_seed(seed, &[AGENT]))?;
    let mut obs = vec![0.0; env.observation_len()];
    let mut mask = vec![true; n_actions];
    let eval_steps = protocol.eval_steps();
    let mut reward = Vec::with_capacity(eval_steps.len());
    let mut success = Vec::with_capacity(eval_steps.len());
    let mut t = 0u64;
    let mut episodes = 0u64;
    let (mut source_steps, mut source_episodes) = (0u64, 0u64);
    'learning: while t < protocol.steps {
        env.reset();
        episodes += 1;
        let source = env.is_source_episode();
        source_episodes += u64::from(source);
        env.observe(&mut obs);
        env.action_mask(&mut mask);
        let mut action = agent.start(&obs, &mask).map_err(RunError::at_step(t))?;
        loop {
            let outcome = env.step(action).map_err(RunError::Environment)?;
            t += 1;
            source_steps += u64::from(source);
            let bootstrap = params.truncation == Truncation::Bootstrap;
            let at_t = RunError::at_step(t);
            let next_action = if outcome.terminated || (outcome.truncated && !bootstrap) {
                agent.update(outcome.reward, None).map_err(at_t)?
            } else {
                env.observe(&mut obs);
                env.action_mask(&mut mask);
                if outcome.truncated {
                    agent.truncate(outcome.reward, &obs, &mask).map_err(at_t)?;
                    None
                } else {
                    agent
                        .update(outcome.reward, Some((&obs, &mask)))
                        .map_err(at_t)?
                }
            };
            while eval_steps.get(reward.len()) == Some(&t) {
                let (r, s) = evaluate(make_eval_env, &mut agent, protocol.eval_episodes, seed)
                    .map_err(|err| match err {
                        // An evaluation observation enters at the learning step it ran at.
                        RunError::Learner(err) => RunError::at_step(t)(err),
                        RunError::NonFiniteInput { step, source } => {
                            RunError::NonFiniteInput { step, source }
                        }
                        RunError::Environment(err) => RunError::Environment(err.into()),
                    })?;
                reward.push(r);
                success.push(s);
                progress();
            }
            if t >= protocol.steps {
                break 'learning;
            }
            match next_action {
                Some(a) => action = a,
                None => break,
            }
        }
    }
    Ok(RunResult {
        r_global: r_global(&reward),
        steps_to_threshold: protocol.steps_to_threshold(&success),
        reward,
        success,
        episodes,
        source_steps,
        source_episodes,
        skipped_updates: agent.skipped_updates(),
        wall_seconds: start.elapsed().as_secs_f64(),
        weights: agent.weights().to_vec(),
    })
}

/// Mean return and success rate of `episodes` greedy episodes.
fn evaluate<E, F>(
    make_env: &F,
    agent: &mut Agent,
    episodes: usize,
    seed: u64,
) -> Result<(f64, f64), RunError<E::Error>>
where
    E: Environment,
    F: Fn(u64) -> Result<E, E::Error>,
{
    let mut env = make_env(derive_seed(seed, &[EVAL_ENV])).map_err(RunError::Environment)?;
    let mut ties = Pcg64Mcg::seed_from_u64(derive_seed(seed, &[EVAL_TIES]));
    let mut obs = vec![0.0; env.observation_len()];
    let mut mask = vec![true; env.n_actions()];
    let mut total = 0.0f64;
    let mut successes = 0usize;
    for _ in 0..episodes {
        env.reset();
        loop {
            env.observe(&mut obs);
            env.action_mask(&mut mask);
            let a = agent.greedy_action(&obs, &mask, &mut ties)?;
            let outcome = env.step(a).map_err(RunError::Environment)?;
            total += f64::from(outcome.reward);
            if outcome.terminated {
                successes += 1;
                break;
            }
            if outcome.truncated {
                break;
            }
        }
    }
    Ok((total / episodes as f64, successes as f64 / episodes as f64))
}

/// Mean and standard error of the mean (sample standard deviation / √n; 0 for n = 1).
#[must_use]
pub fn mean_sem(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    if values.len() < 2 {
        return (mean, 0.0);
    }
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}

/// The summary of `protocol`'s runs, in run order, as [`train`] makes it.
#[must_use]
pub fn summarise(protocol: &Protocol, runs: Vec<RunResult>) -> Summary {
    let eval_steps = protocol.eval_steps();
    let curve = |get: fn(&RunResult) -> &Vec<f64>| -> (Vec<f64>, Vec<f64>) {
        (0..eval_steps.len())
            .map(|k| mean_sem(&runs.iter().map(|r| get(r)[k]).collect::<Vec<_>>()))
            .unzip()
    };
    let (reward_mean, reward_sem) = curve(|r| &r.reward);
    let (success_mean, success_sem) = curve(|r| &r.success);
    let (r_global_mean, r_global_sem) =
        mean_sem(&runs.iter().map(|r| r.r_global).collect::<Vec<_>>());
    let steps_to_threshold = protocol.steps_to_threshold(&success_mean);
    Summary {
        final_success_rate: *success_mean.last().expect("at least one evaluation point"),
        runs_reaching_threshold: runs
            .iter()
            .filter(|r| r.steps_to_threshold.is_some())
            .count(),
        eval_steps,
        reward_mean,
        reward_sem,
        success_mean,
        success_sem,
        r_global_mean,
        r_global_sem,
        steps_to_threshold,
        runs,
    }
}

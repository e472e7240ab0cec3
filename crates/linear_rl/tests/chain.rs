//! Q(λ) and the protocol on a small deterministic chain whose optimal values are known.
//!
//! States 0…4 on a line; action 0 moves left (state 0 stays), action 1 moves right; moving
//! right from state 3 reaches the goal (reward 1, terminal). So Q*(s, right) = γ^(3−s) and
//! Q*(s, left) = γ · Q*(max(s − 1, 0), right).

use linear_rl::{
    Agent, Dimension, Environment, Error, FeatureConfig, FsrConfig, Outcome, Params, Protocol,
    RunError, SearchConfig, random_search, run, train,
};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

const GOAL_FROM: usize = 3;
const STATES: usize = 5;

/// What can go wrong in the chain.
#[derive(Debug, Clone, PartialEq)]
enum ChainError {
    /// The learner chose an action the mask forbids.
    MaskedAction,
    /// The chain breaks at this step (a stand-in for a physics failure).
    Broken { step: u32 },
}

struct Chain {
    state: usize,
    steps: u32,
    rng: Pcg64Mcg,
    /// Forbid "left" in state 0 through the mask.
    masked: bool,
    /// Step limit of an episode.
    limit: u32,
    /// Fail the step after this many steps of an episode.
    break_after: Option<u32>,
}

impl Chain {
    fn new(seed: u64, masked: bool, limit: u32) -> Self {
        Self {
            state: 0,
            steps: 0,
            rng: Pcg64Mcg::seed_from_u64(seed),
            masked,
            limit,
            break_after: None,
        }
    }
}

impl Environment for Chain {
    type Error = ChainError;

    fn n_actions(&self) -> usize {
        2
    }
    fn observation_len(&self) -> usize {
        1
    }
    fn reset(&mut self) {
        self.state = self.rng.random_range(0..=GOAL_FROM);
        self.steps = 0;
    }
    fn observe(&self, out: &mut [f32]) {
        out[0] = self.state as f32 + 0.5;
    }
    fn action_mask(&self, mask: &mut [bool]) {
        mask[0] = !(self.masked && self.state == 0);
        mask[1] = true;
    }
    fn step(&mut self, action: usize) -> Result<Outcome, ChainError> {
        if self.masked && self.state == 0 && action == 0 {
            return Err(ChainError::MaskedAction);
        }
        if self.break_after == Some(self.steps) {
            return Err(ChainError::Broken { step: self.steps });
        }
        self.steps += 1;
        let goal = action == 1 && self.state == GOAL_FROM;
        self.state = match action {
            0 => self.state.saturating_sub(1),
            _ => (self.state + 1).min(STATES - 1),
        };
        Ok(Outcome {
            reward: if goal { 1.0 } else { 0.0 },
            terminated: goal,
            truncated: !goal && self.steps >= self.limit,
        })
    }
}

/// Tabular features: one bin per state.
fn tabular() -> FeatureConfig {
    FeatureConfig::Fsr(FsrConfig {
        continuous: vec![Dimension {
            low: 0.0,
            high: STATES as f32,
            count: STATES,
        }],
        binary: 0,
    })
}

fn constant_rate(epsilon: f64, lambda: f64) -> Params {
    Params {
        epsilon,
        alpha0: 0.2,
        // Effectively no decay over the test's steps.
        alpha_boyan: 1e12,
        gamma: 0.9,
        lambda,
        ..Params::default()
    }
}

/// Learns for `steps` steps on the chain and returns the agent.
fn learn(params: Params, steps: u64, seed: u64) -> Agent {
    let mut env = Chain::new(seed, false, 1000);
    let mut agent = Agent::new(2, &tabular(), params, seed).unwrap();
    let mut obs = [0.0];
    let mut mask = [true; 2];
    let mut t = 0;
    while t < steps {
        env.reset();
        env.observe(&mut obs);
        let mut a = agent.start(&obs, &mask).unwrap();
        loop {
            let out = env.step(a).unwrap();
            t += 1;
            let done = out.terminated || out.truncated;
            env.observe(&mut obs);
            env.action_mask(&mut mask);
            match agent
                .update(out.reward, (!done).then_some((&obs[..], &mask[..])))
                .unwrap()
            {
                Some(next) => a = next,
                None => break,
            }
        }
    }
    agent
}

fn optimal(s: usize, a: usize) -> f32 {
    let right = |s: usize| 0.9f32.powi((GOAL_FROM - s) as i32);
    if a == 1 {
        right(s)
    } else {
        0.9 * right(s.saturating_sub(1))
    }
}

#[test]
fn q_lambda_converges_to_the_optimal_values() {
    for lambda in [0.0, 0.5, 0.9] {
        let mut agent = learn(constant_rate(0.3, lambda), 100_000, 11);
        for s in 0..=GOAL_FROM {
            let q = agent.q_values(&[s as f32 + 0.5]).unwrap();
            for (a, &value) in q.iter().enumerate() {
                let want = optimal(s, a);
                assert!(
                    (value - want).abs() < 1e-3,
                    "λ = {lambda}: Q({s}, {a}) = {value}, Q* = {want}"
                );
            }
        }
    }
}

#[test]
fn with_every_action_exploratory_lambda_has_no_effect() {
    // ε = 1 cuts the trace at every step, so Q(λ) reduces to one-step Q-learning exactly.
    let mut a = learn(constant_rate(1.0, 0.9), 5_000, 3);
    let mut b = learn(constant_rate(1.0, 0.0), 5_000, 3);
    // Greedy steps keep the trace, so there λ does matter.
    let mut c = learn(constant_rate(0.0, 0.9), 5_000, 3);
    let mut d = learn(constant_rate(0.0, 0.0), 5_000, 3);
    let bits = |agent: &mut Agent, s: f32| -> Vec<u32> {
        agent
            .q_values(&[s])
            .unwrap()
            .iter()
            .map(|v| v.to_bits())
            .collect()
    };
    let states = [0.5, 1.5, 2.5, 3.5];
    for s in states {
        assert_eq!(bits(&mut a, s), bits(&mut b, s));
    }
    assert!(states.iter().any(|&s| bits(&mut c, s) != bits(&mut d, s)));
}

fn protocol(runs: usize) -> Protocol {
    Protocol {
        steps: 4_000,
        eval_points: 8,
        eval_episodes: 20,
        runs,
        success_threshold: 0.8,
        seed: 5,
    }
}

fn make(seed: u64) -> Result<Chain, ChainError> {
    Ok(Chain::new(seed, true, 1000))
}

/// Episodes of at most 4 steps: early greedy policies fail often, so curves vary.
fn make_short(seed: u64) -> Result<Chain, ChainError> {
    Ok(Chain::new(seed, true, 4))
}

#[test]
fn an_environment_error_reaches_the_caller_as_the_environments_own() {
    let broken = |seed| {
        let mut chain = Chain::new(seed, true, 1000);
        chain.break_after = Some(2);
        Ok(chain)
    };
    let err = train(
        &broken,
        &tabular(),
        &constant_rate(0.5, 0.5),
        &protocol(2),
        &|| (),
    )
    .unwrap_err();
    assert_eq!(err, RunError::Environment(ChainError::Broken { step: 2 }));
    let unbuildable = |_| Err::<Chain, _>(ChainError::Broken { step: 0 });
    let err = train(
        &unbuildable,
        &tabular(),
        &constant_rate(0.5, 0.5),
        &protocol(2),
        &|| (),
    )
    .unwrap_err();
    assert_eq!(err, RunError::Environment(ChainError::Broken { step: 0 }));
}

/// The chain with a non-finite value injected from its `at`-th step on, into the reward or
/// into the observation after the step.
struct Poisoned {
    chain: Chain,
    taken: u64,
    at: u64,
    value: f32,
    into_reward: bool,
}

impl Environment for Poisoned {
    type Error = ChainError;

    fn n_actions(&self) -> usize {
        self.chain.n_actions()
    }
    fn observation_len(&self) -> usize {
        self.chain.observation_len()
    }
    fn reset(&mut self) {
        self.chain.reset();
    }
    fn observe(&self, out: &mut [f32]) {
        self.chain.observe(out);
        if !self.into_reward && self.taken >= self.at {
            out[0] = self.value;
        }
    }
    fn action_mask(&self, mask: &mut [bool]) {
        self.chain.action_mask(mask);
    }
    fn step(&mut self, action: usize) -> Result<Outcome, ChainError> {
        let mut outcome = self.chain.step(action)?;
        self.taken += 1;
        if self.into_reward && self.taken >= self.at {
            outcome.reward = self.value;
        }
        Ok(outcome)
    }
}

#[test]
fn a_non_finite_reward_or_observation_is_reported_at_the_step_it_enters() {
    for value in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
        for into_reward in [true, false] {
            let make = |seed| {
                Ok(Poisoned {
                    chain: Chain::new(seed, true, 1000),
                    taken: 0,
                    at: 37,
                    value,
                    into_reward,
                })
            };
            let p = protocol(1);
            let params = constant_rate(0.5, 0.5);
            let err = run(&make, &tabular(), &params, &p, 3, &|| ()).unwrap_err();
            let RunError::NonFiniteInput { step, source } = &err else {
                panic!("{value} into the reward: {into_reward}: {err:?}");
            };
            assert_eq!(*step, 37, "{err:?}");
            let found = match source {
                Error::NonFiniteReward { value } => (true, *value),
                Error::NonFiniteObservation { index: 0, value } => (false, *value),
                other => panic!("{other:?}"),
            };
            assert_eq!(found.0, into_reward, "{err:?}");
            assert!(found.1.is_nan() == value.is_nan() && (value.is_nan() || found.1 == value));
            let shown = RunError::<String>::NonFiniteInput {
                step: *step,
                source: source.clone(),
            };
            assert!(shown.to_string().starts_with("at learning step 37: "));
        }
    }
}

#[test]
fn the_protocol_learns_the_chain_and_reports_consistent_figures() {
    let p = protocol(4);
    let s = train(&make, &tabular(), &constant_rate(0.5, 0.5), &p, &|| ()).unwrap();
    assert_eq!(
        s.eval_steps,
        vec![500, 1000, 1500, 2000, 2500, 3000, 3500, 4000]
    );
    assert_eq!(s.runs.len(), 4);
    for run in &s.runs {
        assert_eq!(run.r_global, run.reward.iter().sum::<f64>());
        // The reward is 1 exactly on success.
        assert_eq!(run.reward, run.success);
        assert_eq!(run.skipped_updates, 0);
    }
    // The greedy policy solves every start within 1000 steps once learned.
    assert_eq!(s.final_success_rate, 1.0);
    let first = s.success_mean.iter().position(|&v| v >= 0.8).unwrap();
    assert_eq!(s.steps_to_threshold, Some(s.eval_steps[first]));
    assert_eq!(s.runs_reaching_threshold, 4);
    let mean = s.runs.iter().map(|r| r.r_global).sum::<f64>() / 4.0;
    assert!((s.r_global_mean - mean).abs() < 1e-12);
}

#[test]
fn results_are_identical_for_a_seed_and_independent_of_the_thread_count() {
    let p = Protocol {
        steps: 60,
        eval_points: 6,
        ..protocol(6)
    };
    let params = constant_rate(0.3, 0.7);
    let on = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| train(&make_short, &tabular(), &params, &p, &|| ()).unwrap())
    };
    let bits = |s: &linear_rl::Summary| -> Vec<u64> {
        s.runs
            .iter()
            .flat_map(|r| r.reward.iter().chain(&r.success))
            .chain(&s.reward_mean)
            .chain(&s.reward_sem)
            .chain([&s.r_global_mean, &s.r_global_sem])
            .map(|v| v.to_bits())
            .collect()
    };
    let one = on(1);
    assert_eq!(bits(&one), bits(&on(3)));
    assert_eq!(bits(&one), bits(&on(1)));
    let other = train(
        &make_short,
        &tabular(),
        &params,
        &Protocol { seed: 6, ..p },
        &|| (),
    )
    .unwrap();
    assert_ne!(bits(&one), bits(&other));
    // The curves are not trivial, and runs differ from each other (independent streams).
    assert!(one.success_mean.iter().any(|&v| v > 0.0 && v < 1.0));
    assert!(one.runs.windows(2).any(|w| w[0].reward != w[1].reward));
}

#[test]
fn random_search_keeps_the_best_trial_and_starts_from_the_given_parameters() {
    let start = constant_rate(0.5, 0.5);
    let search = SearchConfig {
        trials: 3,
        start: Some(start),
        seed: 9,
        ..SearchConfig::default()
    };
    let result = random_search(&make, &tabular(), &search, &protocol(2), &|| ()).unwrap();
    assert_eq!(result.trials.len(), 4);
    assert_eq!(result.trials[0].params, start);
    let best = result.trials[result.best].r_global_mean;
    assert!(result.trials.iter().all(|t| t.r_global_mean <= best));
    let again = random_search(&make, &tabular(), &search, &protocol(2), &|| ()).unwrap();
    assert_eq!(result, again);
}

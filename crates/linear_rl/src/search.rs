//! Random search over the learning parameters (Tab. B.1), maximising R_global.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::agent::{BoyanClock, Params, TraceMode, Truncation};
use crate::env::Environment;
use crate::error::{Error, RunError};
use crate::features::FeatureConfig;
use crate::protocol::{Protocol, Summary, train};

/// The ranges parameters are drawn from; every range is `[low, high]`.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SearchSpace {
    /// ε, uniform.
    pub epsilon: (f64, f64),
    /// α₀, uniform.
    pub alpha0: (f64, f64),
    /// log₁₀ α_B, uniform.
    pub log10_alpha_boyan: (f64, f64),
    /// γ, uniform.
    pub gamma: (f64, f64),
    /// λ, uniform.
    pub lambda: (f64, f64),
    /// The Boyan clock of every drawn parameter set (not searched).
    pub boyan_clock: BoyanClock,
    /// The trace mode of every drawn parameter set (not searched).
    #[cfg_attr(feature = "serde", serde(default))]
    pub trace: TraceMode,
    /// The truncation of every drawn parameter set (not searched).
    #[cfg_attr(feature = "serde", serde(default))]
    pub truncation: Truncation,
}

impl Default for SearchSpace {
    fn default() -> Self {
        // Tab. B.1.
        Self {
            epsilon: (0.0, 1.0),
            // Tab. B.1 prints α₀ = 10^uniform[0.05, 1], i.e. 1.12…10, but every chosen α₀ of
            // Tab. B.2–B.7 lies in [0.063, 0.991]: all inside uniform[0.05, 1] and several
            // outside 10^−uniform[0.05, 1] = [0.1, 0.89]. We read the table as uniform[0.05, 1].
            alpha0: (0.05, 1.0),
            // α_B = 10^uniform[1, 5].
            log10_alpha_boyan: (1.0, 5.0),
            gamma: (0.0, 1.0),
            lambda: (0.0, 1.0),
            // §8.5.1's training steps.
            boyan_clock: BoyanClock::Updates,
            // Alg. 4.
            trace: TraceMode::Watkins,
            truncation: Truncation::Terminal,
        }
    }
}

impl SearchSpace {
    fn validate(&self) -> Result<(), Error> {
        let ranges = [
            ("epsilon", self.epsilon),
            ("alpha0", self.alpha0),
            ("log10_alpha_boyan", self.log10_alpha_boyan),
            ("gamma", self.gamma),
            ("lambda", self.lambda),
        ];
        for (name, (low, high)) in ranges {
            if !(low.is_finite() && high.is_finite() && low <= high) {
                return Err(Error::InvalidProtocol(format!(
                    "search range of {name} must be finite with low <= high, got [{low}, {high}]"
                )));
            }
        }
        Ok(())
    }

    /// Draws one parameter set.
    pub fn sample<R: Rng + ?Sized>(&self, rng: &mut R) -> Params {
        let mut u = |(low, high): (f64, f64)| low + (high - low) * rng.random::<f64>();
        Params {
            epsilon: u(self.epsilon),
            alpha0: u(self.alpha0),
            alpha_boyan: 10f64.powf(u(self.log10_alpha_boyan)),
            gamma: u(self.gamma),
            lambda: u(self.lambda),
            boyan_clock: self.boyan_clock,
            trace: self.trace,
            truncation: self.truncation,
        }
    }
}

/// What a random search does.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SearchConfig {
    /// Where parameters are drawn from.
    pub space: SearchSpace,
    /// Number of drawn parameter sets.
    pub trials: usize,
    /// Parameters evaluated first (trial 0), so a search never reports worse than its
    /// starting point.
    pub start: Option<Params>,
    /// Seed of the draws.
    pub seed: u64,
}

impl Default for SearchConfig {
    fn default() -> Self {
        Self {
            // Tab. B.1.
            space: SearchSpace::default(),
            // "40 different parameter configurations" (App. B.1.2).
            trials: 40,
            // The thesis searched from scratch.
            start: None,
            seed: 0,
        }
    }
}

/// One evaluated parameter set.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Trial {
    /// The parameters.
    pub params: Params,
    /// Mean R_global over the protocol's runs.
    pub r_global_mean: f64,
    /// Its standard error.
    pub r_global_sem: f64,
    /// Steps until the mean success curve reached the threshold.
    pub steps_to_threshold: Option<u64>,
    /// Mean success rate at the last evaluation point.
    pub final_success_rate: f64,
}

/// The outcome of a search: every trial in draw order, and the best one.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct SearchResult {
    /// Trials in the order they were drawn (trial 0 is the `start` parameters, if given).
    pub trials: Vec<Trial>,
    /// Index of the trial with the highest mean R_global (the earliest on ties).
    pub best: usize,
}

impl SearchConfig {
    /// The parameter sets a search evaluates, in trial order: `start` (if any), then
    /// `trials` sets drawn from the space with the search's seed. Refuses a bad space, a bad
    /// `start` and a search without trials.
    pub fn candidates(&self) -> Result<Vec<Params>, Error> {
        self.space.validate()?;
        if let Some(start) = &self.start {
            start.validate()?;
        }
        if self.trials == 0 && self.start.is_none() {
            return Err(Error::InvalidProtocol(
                "a search needs at least one trial".into(),
            ));
        }
        let mut rng = Pcg64Mcg::seed_from_u64(self.seed);
        Ok(self
            .start
            .into_iter()
            .chain((0..self.trials).map(|_| self.space.sample(&mut rng)))
            .collect())
    }
}

impl SearchResult {
    /// The search of the `candidates` whose runs `summaries` summarise (one each, in trial
    /// order), however they were run.
    ///
    /// # Panics
    /// If there are no trials, or not one summary per candidate.
    #[must_use]
    pub fn gather(candidates: Vec<Params>, summaries: Vec<Summary>) -> Self {
        assert_eq!(candidates.len(), summaries.len(), "one summary per trial");
        let trials: Vec<Trial> = candidates
            .into_iter()
            .zip(summaries)
            .map(|(params, s)| Trial {
                params,
                r_global_mean: s.r_global_mean,
                r_global_sem: s.r_global_sem,
                steps_to_threshold: s.steps_to_threshold,
                final_success_rate: s.final_success_rate,
            })
            .collect();
        let best = (0..trials.len())
            .reduce(|b, i| {
                if trials[i].r_global_mean > trials[b].r_global_mean {
                    i
                } else {
                    b
                }
            })
            .expect("at least one trial");
        Self { trials, best }
    }
}

/// Random search: every one of [`SearchConfig::candidates`] trained with the full
/// `protocol`. All trials use the same protocol seed, so they see the same start states and
/// differ only by their parameters. `progress` is called once per evaluation point of every
/// run of every trial.
pub fn random_search<E, F>(
    make_env: &F,
    features: &FeatureConfig,
    search: &SearchConfig,
    protocol: &Protocol,
    progress: &(dyn Fn() + Sync),
) -> Result<SearchResult, RunError<E::Error>>
where
    E: Environment,
    E::Error: Send,
    F: Fn(u64) -> Result<E, E::Error> + Sync,
{
    protocol.validate()?;
    let candidates = search.candidates()?;
    let summaries = candidates
        .iter()
        .map(|params| train(make_env, features, params, protocol, progress))
        .collect::<Result<_, _>>()?;
    Ok(SearchResult::gather(candidates, summaries))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn drawn_sets_lie_in_the_ranges_and_keep_the_fixed_semantics() {
        let space = SearchSpace {
            boyan_clock: BoyanClock::Rlpy,
            trace: TraceMode::Rlpy,
            truncation: Truncation::Bootstrap,
            ..SearchSpace::default()
        };
        let mut rng = Pcg64Mcg::seed_from_u64(4);
        for _ in 0..100 {
            let p = space.sample(&mut rng);
            p.validate().unwrap();
            assert!((10.0..=1e5).contains(&p.alpha_boyan), "{}", p.alpha_boyan);
            assert_eq!(
                (p.boyan_clock, p.trace, p.truncation),
                (BoyanClock::Rlpy, TraceMode::Rlpy, Truncation::Bootstrap)
            );
        }
    }
}

//! Watkins ε-greedy Q(λ) with linear function approximation (Alg. 4, §2.4, §8.5.1).

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::error::Error;
use crate::features::{FeatureConfig, FeatureMap, Phi};

/// Below this the trace's common scale factor is folded into the stored values.
const RESCALE_BELOW: f32 = 1e-20;

/// What the t of the Boyan decay counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum BoyanClock {
    /// Weight updates (learning steps), as §8.5.1 writes.
    #[default]
    Updates,
    /// Episodes started.
    Episodes,
    /// RLPy's `boyan` mode: t = (n + 1)^1.1 with n the episodes that ended in a terminal
    /// state (with [`Truncation::Bootstrap`] only those that reached the goal), so the rate
    /// stays at α₀ until the learner first succeeds.
    Rlpy,
}

impl std::str::FromStr for BoyanClock {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "updates" => Ok(BoyanClock::Updates),
            "episodes" => Ok(BoyanClock::Episodes),
            "rlpy" => Ok(BoyanClock::Rlpy),
            _ => Err(Error::InvalidProtocol(format!(
                "unknown Boyan clock `{s}`; expected updates, episodes or rlpy"
            ))),
        }
    }
}

/// How the eligibility trace treats exploration and repeated visits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum TraceMode {
    /// Watkins' Q(λ) as Alg. 4 writes it: an accumulating trace, cut on every exploratory
    /// action.
    #[default]
    Watkins,
    /// RLPy's `Q_Learning`: decayed by γλ on every step, never cut on exploration, and every
    /// entry clipped at 1 after Φ(s, a) is added (a replacing trace for binary features).
    Rlpy,
}

impl std::str::FromStr for TraceMode {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "watkins" => Ok(TraceMode::Watkins),
            "rlpy" => Ok(TraceMode::Rlpy),
            _ => Err(Error::InvalidProtocol(format!(
                "unknown trace mode `{s}`; expected watkins or rlpy"
            ))),
        }
    }
}

/// What the learner makes of an episode cut by the step limit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Truncation {
    /// The last state counts as terminal, δ = r − Q(s, a), as Alg. 4's loop reads.
    #[default]
    Terminal,
    /// The last step bootstraps from the state it reached, δ = r + γ max Q(s′, ·) − Q(s, a),
    /// as RLPy's experiment loop does (only the domain's own terminal states are terminal).
    Bootstrap,
}

impl std::str::FromStr for Truncation {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "terminal" => Ok(Truncation::Terminal),
            "bootstrap" => Ok(Truncation::Bootstrap),
            _ => Err(Error::InvalidProtocol(format!(
                "unknown truncation `{s}`; expected terminal or bootstrap"
            ))),
        }
    }
}

/// The learning parameters optimised by the thesis' random search (Tab. B.1–B.7).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Params {
    /// Probability ε of an exploratory (uniformly random valid) action; the thesis calls it
    /// the greediness.
    pub epsilon: f64,
    /// Initial learning rate α₀ of the Boyan decay.
    pub alpha0: f64,
    /// Boyan decay factor α_B: α(t) = α₀ · (α_B + 1) / (α_B + t).
    pub alpha_boyan: f64,
    /// Discount factor γ.
    pub gamma: f64,
    /// Eligibility decay λ.
    pub lambda: f64,
    /// What t of the Boyan decay counts (not part of the thesis' search).
    #[cfg_attr(feature = "serde", serde(default))]
    pub boyan_clock: BoyanClock,
    /// How the eligibility trace is kept (not part of the thesis' search).
    #[cfg_attr(feature = "serde", serde(default))]
    pub trace: TraceMode,
    /// How an episode cut by the step limit ends (not part of the thesis' search).
    #[cfg_attr(feature = "serde", serde(default))]
    pub truncation: Truncation,
}

impl Default for Params {
    fn default() -> Self {
        // Tab. B.4, FSR column: the Target-Tool-Goal frame, the thesis' best action set.
        Self {
            // Explores three steps out of four; Q-learning is off-policy and evaluation is
            // greedy, so a high ε costs nothing at evaluation time.
            epsilon: 0.76,
            alpha0: 0.913,
            alpha_boyan: 59.52,
            gamma: 0.988,
            lambda: 0.191,
            // §8.5.1: "decreasing with each training step t".
            boyan_clock: BoyanClock::Updates,
            // Alg. 4: e ← 0 on exploration, e ← γλe + ∇Q otherwise.
            trace: TraceMode::Watkins,
            // Alg. 4 ends the episode at the step limit.
            truncation: Truncation::Terminal,
        }
    }
}

impl Params {
    /// Checks every parameter's range.
    pub fn validate(&self) -> Result<(), Error> {
        let check = |name, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(Error::InvalidParameter {
                    name,
                    value,
                    expected,
                })
            }
        };
        check(
            "epsilon",
            self.epsilon,
            (0.0..=1.0).contains(&self.epsilon),
            "[0, 1]",
        )?;
        check("alpha0", self.alpha0, self.alpha0 > 0.0, "> 0")?;
        check(
            "alpha_boyan",
            self.alpha_boyan,
            self.alpha_boyan >= 0.0,
            ">= 0",
        )?;
        check(
            "gamma",
            self.gamma,
            (0.0..=1.0).contains(&self.gamma),
            "[0, 1]",
        )?;
        check(
            "lambda",
            self.lambda,
            (0.0..=1.0).contains(&self.lambda),
            "[0, 1]",
        )
    }

    /// The Boyan-decayed learning rate at clock `t` (counted from 1, so the first update
    /// uses α₀): α(t) = α₀ · (α_B + 1) / (α_B + t).
    #[must_use]
    pub fn learning_rate(&self, t: f64) -> f64 {
        self.alpha0 * (self.alpha_boyan + 1.0) / (self.alpha_boyan + t.max(1.0))
    }
}

/// The eligibility trace e = scale · stored, kept sparse: dense action blocks are flagged,
/// sparse entries listed, so decaying costs O(1) and cutting costs what was touched.
#[derive(Clone, Debug)]
struct Trace {
    stored: Vec<f32>,
    scale: f32,
    dense_blocks: Vec<bool>,
    sparse: Vec<u32>,
    listed: Vec<bool>,
    block: usize,
    dense_len: usize,
}

impl Trace {
    fn new(n_actions: usize, block: usize, dense_len: usize) -> Self {
        Self {
            stored: vec![0.0; n_actions * block],
            scale: 1.0,
            dense_blocks: vec![false; n_actions],
            sparse: Vec::new(),
            listed: vec![false; n_actions * block],
            block,
            dense_len,
        }
    }

    /// e ← 0.
    fn cut(&mut self) {
        for a in 0..self.dense_blocks.len() {
            if std::mem::take(&mut self.dense_blocks[a]) {
                let start = a * self.block;
                self.stored[start..start + self.dense_len].fill(0.0);
            }
        }
        for &i in &self.sparse {
            self.stored[i as usize] = 0.0;
            self.listed[i as usize] = false;
        }
        self.sparse.clear();
        self.scale = 1.0;
    }

    /// e ← f · e.
    fn decay(&mut self, f: f32) {
        if f == 0.0 {
            self.cut();
            return;
        }
        self.scale *= f;
        if self.scale < RESCALE_BELOW {
            let s = self.scale;
            self.for_each_entry(|v| *v *= s);
            self.scale = 1.0;
        }
    }

    fn for_each_entry(&mut self, mut f: impl FnMut(&mut f32)) {
        for a in 0..self.dense_blocks.len() {
            if self.dense_blocks[a] {
                let start = a * self.block;
                self.stored[start..start + self.dense_len]
                    .iter_mut()
                    .for_each(&mut f);
            }
        }
        for &i in &self.sparse {
            f(&mut self.stored[i as usize]);
        }
    }

    /// e ← e + Φ(s, a) (an accumulating trace); with `clip`, every entry of the sum is then
    /// limited to 1 (only the entries just added can exceed it, since Φ ≥ 0 and decay ≤ 1).
    fn add(&mut self, action: usize, phi: &Phi, clip: bool) {
        let inv = 1.0 / self.scale;
        let limit = if clip { inv } else { f32::INFINITY };
        let start = action * self.block;
        if !phi.dense.is_empty() {
            self.dense_blocks[action] = true;
            let block = self.stored[start..start + self.dense_len].iter_mut();
            // Two loops, so that Alg. 4's trace (the default) pays nothing for RLPy's clip.
            if clip {
                for (e, &v) in block.zip(&phi.dense) {
                    *e = (*e + v * inv).min(limit);
                }
            } else {
                for (e, &v) in block.zip(&phi.dense) {
                    *e += v * inv;
                }
            }
        }
        for &j in &phi.active {
            let i = start + j as usize;
            if !self.listed[i] {
                self.listed[i] = true;
                self.sparse.push(i as u32);
            }
            self.stored[i] = (self.stored[i] + inv).min(limit);
        }
    }

    /// w ← w + c · e; for every dense block the trace touches, `dense_q[a]` becomes the new
    /// w_a · `phi` over the dense part (one pass over memory instead of two).
    fn apply(&self, weights: &mut [f32], c: f32, phi: &[f32], dense_q: &mut [f32]) {
        let c = c * self.scale;
        for (a, _) in self.dense_blocks.iter().enumerate().filter(|(_, d)| **d) {
            let start = a * self.block;
            let range = start..start + self.dense_len;
            dense_q[a] = axpy_dot(&mut weights[range.clone()], &self.stored[range], c, phi);
        }
        for &i in &self.sparse {
            weights[i as usize] += c * self.stored[i as usize];
        }
    }
}

/// A Watkins ε-greedy Q(λ) learner with linear function approximation over per-action
/// feature blocks (eq. 2.12): Q(s, a) = w_a · φ(s).
///
/// The interaction follows Alg. 4 step by step: [`Agent::start`] begins an episode and picks
/// the first action; [`Agent::update`] takes the step's reward and the next state (or `None`
/// when the episode ended, which Alg. 4 treats as terminal whether the goal was reached or the
/// step limit hit) and picks the next action.
///
/// ```
/// use linear_rl::{Agent, FeatureConfig, FsrConfig, Dimension, Params};
///
/// // A two-state problem: one continuous component with two bins, no binary part.
/// let features = FeatureConfig::Fsr(FsrConfig {
///     continuous: vec![Dimension { low: 0.0, high: 2.0, count: 2 }],
///     binary: 0,
/// });
/// let params = Params { epsilon: 0.0, alpha0: 0.5, alpha_boyan: 1e9, gamma: 0.9, lambda: 0.0, ..Params::default() };
/// let mut agent = Agent::new(2, &features, params, 7)?;
/// let all = [true, true];
/// let a = agent.start(&[0.5], &all)?;
/// assert!(agent.update(1.0, None)?.is_none()); // terminal: δ = r
/// assert_eq!(agent.q_values(&[0.5])?[a], 0.5);
/// # Ok::<(), linear_rl::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct Agent {
    map: FeatureMap,
    params: Params,
    gamma_lambda: f32,
    n_actions: usize,
    block: usize,
    weights: Vec<f32>,
    trace: Trace,
    phi: Phi,
    next_phi: Phi,
    mask: Vec<bool>,
    q: Vec<f32>,
    /// The dense-part share of `q`.
    dense_q: Vec<f32>,
    /// `q` holds Q(s, ·) of `phi` under the current weights, for the actions `mask` allows.
    q_ready: bool,
    candidates: Vec<usize>,
    action: Option<usize>,
    q_sa: f32,
    updates: u64,
    episodes: u64,
    /// Episodes that ended in a terminal state (the clock of [`BoyanClock::Rlpy`]).
    terminals: u64,
    skipped: u64,
    rng: Pcg64Mcg,
}

impl Agent {
    /// A learner with zero weights, for `n_actions` actions, whose exploration and
    /// tie-breaking draw from `seed`.
    pub fn new(
        n_actions: usize,
        features: &FeatureConfig,
        params: Params,
        seed: u64,
    ) -> Result<Self, Error> {
        params.validate()?;
        if n_actions == 0 {
            return Err(Error::InvalidProtocol(
                "at least one action is needed".into(),
            ));
        }
        let map = FeatureMap::new(features)?;
        let block = map.len();
        let total = n_actions
            .checked_mul(block)
            .filter(|&t| u32::try_from(t).is_ok())
            .ok_or_else(|| Error::InvalidFeatures("more than 2³² weights".into()))?;
        Ok(Self {
            phi: map.empty_phi(),
            next_phi: map.empty_phi(),
            trace: Trace::new(n_actions, block, map.dense_len()),
            gamma_lambda: (params.gamma * params.lambda) as f32,
            params,
            n_actions,
            block,
            weights: vec![0.0; total],
            mask: vec![true; n_actions],
            q: vec![0.0; n_actions],
            dense_q: vec![0.0; n_actions],
            q_ready: false,
            candidates: Vec::with_capacity(n_actions),
            action: None,
            q_sa: 0.0,
            updates: 0,
            episodes: 0,
            terminals: 0,
            skipped: 0,
            rng: Pcg64Mcg::seed_from_u64(seed),
            map,
        })
    }

    /// The learning parameters.
    #[must_use]
    pub fn params(&self) -> &Params {
        &self.params
    }

    /// Number of weights, |A| · dim φ(s).
    #[must_use]
    pub fn n_weights(&self) -> usize {
        self.weights.len()
    }

    /// The weights, one block of dim φ(s) per action, in action order.
    #[must_use]
    pub fn weights(&self) -> &[f32] {
        &self.weights
    }

    /// A learner for `n_actions` actions that starts from `weights` (as [`Agent::weights`]
    /// returns them) instead of zeros; to act greedily with a trained policy.
    pub fn with_weights(
        n_actions: usize,
        features: &FeatureConfig,
        params: Params,
        weights: Vec<f32>,
        seed: u64,
    ) -> Result<Self, Error> {
        let mut agent = Self::new(n_actions, features, params, seed)?;
        check_len("weights", agent.weights.len(), weights.len())?;
        agent.weights = weights;
        Ok(agent)
    }

    /// Number of weight updates so far (the t of the Boyan decay).
    #[must_use]
    pub fn updates(&self) -> u64 {
        self.updates
    }

    /// Updates skipped because the TD error was not finite (the weights diverged); such a
    /// run's weights are left as they were before the failing update.
    #[must_use]
    pub fn skipped_updates(&self) -> u64 {
        self.skipped
    }

    /// Starts an episode in state `obs` with valid actions `mask`: clears the trace and
    /// returns the first action (ε-greedy).
    pub fn start(&mut self, obs: &[f32], mask: &[bool]) -> Result<usize, Error> {
        self.map.encode_into(obs, &mut self.phi)?;
        self.set_mask(mask)?;
        self.trace.cut();
        self.episodes += 1;
        let a = self.choose();
        self.action = Some(a);
        Ok(a)
    }

    /// Learns from the reward of the last action and the next state, Alg. 4:
    /// δ = r if `next` is `None` (terminal) else r + γ · max over valid a' of Q(s', a');
    /// w ← w + α_t (δ − Q(s, a)) e with α_t the Boyan rate divided by ‖φ(s)‖₁. Returns the
    /// next action, or `None` after a terminal step.
    pub fn update(
        &mut self,
        reward: f32,
        next: Option<(&[f32], &[bool])>,
    ) -> Result<Option<usize>, Error> {
        self.learn(reward, next)?;
        if next.is_none() {
            self.terminals += 1;
            self.action = None;
            return Ok(None);
        }
        std::mem::swap(&mut self.phi, &mut self.next_phi);
        for (a, (q, &d)) in self.q.iter_mut().zip(&self.dense_q).enumerate() {
            *q = sparse_q(&self.weights, self.block, &self.phi, a, d);
        }
        self.q_ready = true;
        let a = self.choose();
        self.action = Some(a);
        Ok(Some(a))
    }

    /// Learns from the last step of an episode cut by the step limit under
    /// [`Truncation::Bootstrap`]: δ bootstraps from the state `obs` reached, as in
    /// [`Agent::update`], but no next action is chosen; the next call is [`Agent::start`].
    pub fn truncate(&mut self, reward: f32, obs: &[f32], mask: &[bool]) -> Result<(), Error> {
        self.learn(reward, Some((obs, mask)))?;
        self.action = None;
        Ok(())
    }

    /// The weight update of [`Agent::update`]; leaves φ(s') in `next_phi` and, for the blocks
    /// the update touched, its new dense Q-values in `dense_q`.
    fn learn(&mut self, reward: f32, next: Option<(&[f32], &[bool])>) -> Result<(), Error> {
        self.action.ok_or(Error::OutOfOrder(
            "update called without a pending action; call start first",
        ))?;
        if !reward.is_finite() {
            return Err(Error::NonFiniteReward { value: reward });
        }
        let target = match next {
            None => reward,
            Some((obs, mask)) => {
                self.map.encode_into(obs, &mut self.next_phi)?;
                self.set_mask(mask)?;
                let best = self.max_q_next();
                reward + self.params.gamma as f32 * best
            }
        };
        self.updates += 1;
        let clock = match self.params.boyan_clock {
            BoyanClock::Updates => self.updates as f64,
            BoyanClock::Episodes => self.episodes as f64,
            BoyanClock::Rlpy => ((self.terminals + 1) as f64).powf(1.1),
        };
        let rate = self.params.learning_rate(clock) / f64::from(self.phi.l1.max(1.0));
        let step = rate as f32 * (target - self.q_sa);
        if step.is_finite() {
            // With a next state, `dense_q` holds its old dense Q-values (from the max above)
            // and is refreshed for the blocks the update changes.
            self.trace.apply(
                &mut self.weights,
                step,
                &self.next_phi.dense,
                &mut self.dense_q,
            );
        } else {
            self.skipped += 1;
        }
        Ok(())
    }

    /// The greedy action for `obs` among the valid ones (ties broken uniformly with `rng`);
    /// the learner's state and random stream are untouched.
    pub fn greedy_action<R: Rng + ?Sized>(
        &mut self,
        obs: &[f32],
        mask: &[bool],
        rng: &mut R,
    ) -> Result<usize, Error> {
        self.map.encode_into(obs, &mut self.next_phi)?;
        check_len("mask", self.n_actions, mask.len())?;
        fill_q(
            &self.weights,
            self.block,
            &self.next_phi,
            Some(mask),
            &mut self.q,
            &mut self.dense_q,
        );
        Ok(argmax(&self.q, mask, &mut self.candidates, rng))
    }

    /// Q(s, a) for every action.
    pub fn q_values(&mut self, obs: &[f32]) -> Result<Vec<f32>, Error> {
        self.map.encode_into(obs, &mut self.next_phi)?;
        fill_q(
            &self.weights,
            self.block,
            &self.next_phi,
            None,
            &mut self.q,
            &mut self.dense_q,
        );
        Ok(self.q.clone())
    }

    fn set_mask(&mut self, mask: &[bool]) -> Result<(), Error> {
        check_len("mask", self.n_actions, mask.len())?;
        self.mask.copy_from_slice(mask);
        Ok(())
    }

    /// ε-greedy choice in `self.phi` under `self.mask`; decays the trace by γλ (a Watkins
    /// trace is cut instead on exploration); then adds Φ(s, a) and remembers Q(s, a).
    fn choose(&mut self) -> usize {
        let explore = self.rng.random::<f64>() < self.params.epsilon;
        let a = if explore {
            let a = random_valid(&self.mask, &mut self.candidates, &mut self.rng);
            match self.params.trace {
                TraceMode::Watkins => self.trace.cut(),
                TraceMode::Rlpy => self.trace.decay(self.gamma_lambda),
            }
            self.q_sa = q_of(&self.weights, self.block, &self.phi, a);
            a
        } else {
            if !self.q_ready {
                fill_q(
                    &self.weights,
                    self.block,
                    &self.phi,
                    Some(&self.mask),
                    &mut self.q,
                    &mut self.dense_q,
                );
            }
            let a = argmax(&self.q, &self.mask, &mut self.candidates, &mut self.rng);
            self.trace.decay(self.gamma_lambda);
            self.q_sa = self.q[a];
            a
        };
        self.q_ready = false;
        self.trace
            .add(a, &self.phi, self.params.trace == TraceMode::Rlpy);
        a
    }

    /// max over valid a of Q(s', a) for `self.next_phi` under `self.mask`.
    fn max_q_next(&mut self) -> f32 {
        fill_q(
            &self.weights,
            self.block,
            &self.next_phi,
            Some(&self.mask),
            &mut self.q,
            &mut self.dense_q,
        );
        let any = self.mask.iter().any(|&m| m);
        self.q
            .iter()
            .zip(&self.mask)
            .filter(|(_, m)| **m || !any)
            .map(|(&q, _)| if q.is_nan() { f32::NEG_INFINITY } else { q })
            .fold(f32::NEG_INFINITY, f32::max)
    }
}

fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), Error> {
    if expected == found {
        Ok(())
    } else {
        Err(Error::LengthMismatch {
            what,
            expected,
            found,
        })
    }
}

/// Q(s, a) = w_a · φ(s).
fn q_of(weights: &[f32], block: usize, phi: &Phi, a: usize) -> f32 {
    let w = &weights[a * block..(a + 1) * block];
    sparse_q(
        weights,
        block,
        phi,
        a,
        dot(&w[..phi.dense.len()], &phi.dense),
    )
}

/// Q(s, a) from its dense share: the binary features added in a fixed order.
fn sparse_q(weights: &[f32], block: usize, phi: &Phi, a: usize, dense: f32) -> f32 {
    let w = &weights[a * block..(a + 1) * block];
    let mut q = dense;
    for &i in &phi.active {
        q += w[i as usize];
    }
    q
}

/// Q(s, a) and its dense share for every action `mask` allows (all of them when it allows
/// none, or without a mask); the entries of the other actions are left as they were, since
/// no choice reads them and the dense products dominate the cost of an update.
fn fill_q(
    weights: &[f32],
    block: usize,
    phi: &Phi,
    mask: Option<&[bool]>,
    q: &mut [f32],
    dense_q: &mut [f32],
) {
    let only_valid = mask.filter(|m| m.iter().any(|&v| v));
    for (a, (qa, da)) in q.iter_mut().zip(dense_q.iter_mut()).enumerate() {
        if only_valid.is_some_and(|m| !m[a]) {
            continue;
        }
        let w = &weights[a * block..(a + 1) * block];
        *da = dot(&w[..phi.dense.len()], &phi.dense);
        *qa = sparse_q(weights, block, phi, a, *da);
    }
}

// The kernels below run in 32 independent lanes, so that they vectorise and are not bound by
// the latency of one accumulator. On x86-64 they are compiled again for AVX-512 (two registers
// of sixteen lanes) and for AVX (four of eight) and the widest the CPU has is taken; without
// FMA contraction the arithmetic, and so every result, is the same bit for bit on every path.
const LANES: usize = 32;

#[inline(always)]
fn dot_lanes(a: &[f32], b: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (ca, ra) = a.as_chunks::<LANES>();
    let (cb, rb) = b.as_chunks::<LANES>();
    for (x, y) in ca.iter().zip(cb) {
        for k in 0..LANES {
            acc[k] += x[k] * y[k];
        }
    }
    let tail: f32 = ra.iter().zip(rb).map(|(x, y)| x * y).sum();
    acc.iter().sum::<f32>() + tail
}

/// w ← w + c · e, returning the new w · φ (summed exactly as [`dot`] sums it).
#[inline(always)]
fn axpy_dot_lanes(w: &mut [f32], e: &[f32], c: f32, phi: &[f32]) -> f32 {
    let mut acc = [0.0f32; LANES];
    let (cw, rw) = w.as_chunks_mut::<LANES>();
    let (ce, re) = e.as_chunks::<LANES>();
    let (cp, rp) = phi.as_chunks::<LANES>();
    for ((x, y), p) in cw.iter_mut().zip(ce).zip(cp) {
        for k in 0..LANES {
            x[k] += c * y[k];
            acc[k] += x[k] * p[k];
        }
    }
    let mut tail = 0.0f32;
    for ((x, y), p) in rw.iter_mut().zip(re).zip(rp) {
        *x += c * y;
        tail += *x * p;
    }
    acc.iter().sum::<f32>() + tail
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn dot_avx512(a: &[f32], b: &[f32]) -> f32 {
    dot_lanes(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn axpy_dot_avx512(w: &mut [f32], e: &[f32], c: f32, phi: &[f32]) -> f32 {
    axpy_dot_lanes(w, e, c, phi)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn dot_avx(a: &[f32], b: &[f32]) -> f32 {
    dot_lanes(a, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn axpy_dot_avx(w: &mut [f32], e: &[f32], c: f32, phi: &[f32]) -> f32 {
    axpy_dot_lanes(w, e, c, phi)
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F (checked just above).
        return unsafe { dot_avx512(a, b) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        return unsafe { dot_avx(a, b) };
    }
    dot_lanes(a, b)
}

fn axpy_dot(w: &mut [f32], e: &[f32], c: f32, phi: &[f32]) -> f32 {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU supports AVX-512F (checked just above).
        return unsafe { axpy_dot_avx512(w, e, c, phi) };
    }
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU supports AVX (checked just above).
        return unsafe { axpy_dot_avx(w, e, c, phi) };
    }
    axpy_dot_lanes(w, e, c, phi)
}

/// The valid actions, or all of them when none is valid (a dead end).
fn valid_actions(mask: &[bool], out: &mut Vec<usize>) {
    out.clear();
    out.extend(mask.iter().enumerate().filter(|(_, m)| **m).map(|(a, _)| a));
    if out.is_empty() {
        out.extend(0..mask.len());
    }
}

fn random_valid<R: Rng + ?Sized>(mask: &[bool], scratch: &mut Vec<usize>, rng: &mut R) -> usize {
    valid_actions(mask, scratch);
    scratch[rng.random_range(0..scratch.len())]
}

/// The valid action with the largest Q (NaN counts as −∞), ties broken uniformly.
fn argmax<R: Rng + ?Sized>(
    q: &[f32],
    mask: &[bool],
    scratch: &mut Vec<usize>,
    rng: &mut R,
) -> usize {
    let any = mask.iter().any(|&m| m);
    let mut best = f32::NEG_INFINITY;
    scratch.clear();
    for (a, (&qa, &valid)) in q.iter().zip(mask).enumerate() {
        if !valid && any {
            continue;
        }
        let qa = if qa.is_nan() { f32::NEG_INFINITY } else { qa };
        if qa > best || scratch.is_empty() {
            best = qa;
            scratch.clear();
            scratch.push(a);
        } else if qa == best {
            scratch.push(a);
        }
    }
    match scratch.len() {
        1 => scratch[0],
        n => scratch[rng.random_range(0..n)],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::features::{Dimension, FsrConfig};

    /// One continuous component with `n` bins over [0, n): state i is one-hot feature i.
    fn tabular(n: usize) -> FeatureConfig {
        FeatureConfig::Fsr(FsrConfig {
            continuous: vec![Dimension {
                low: 0.0,
                high: n as f32,
                count: n,
            }],
            binary: 0,
        })
    }

    fn params(epsilon: f64, lambda: f64) -> Params {
        Params {
            epsilon,
            alpha0: 0.5,
            alpha_boyan: 1e12,
            gamma: 0.5,
            lambda,
            ..Params::default()
        }
    }

    /// The stored trace as a dense vector.
    fn trace(agent: &Agent) -> Vec<f32> {
        agent
            .trace
            .stored
            .iter()
            .map(|v| v * agent.trace.scale)
            .collect()
    }

    #[test]
    fn greedy_steps_accumulate_and_decay_the_trace() {
        let mut agent = Agent::new(1, &tabular(3), params(0.0, 0.5), 1).unwrap();
        let all = [true];
        agent.start(&[0.5], &all).unwrap();
        agent.update(0.0, Some((&[0.5], &all))).unwrap();
        agent.update(0.0, Some((&[1.5], &all))).unwrap();
        // e = (γλ)² φ(0) + γλ φ(0) + φ(1) with γλ = 0.25 (all rewards 0, so w stays 0).
        assert_eq!(trace(&agent), vec![0.0625 + 0.25, 1.0, 0.0]);
    }

    #[test]
    fn an_exploratory_action_cuts_the_trace() {
        let mut agent = Agent::new(2, &tabular(3), params(1.0, 1.0), 1).unwrap();
        let all = [true, true];
        agent.start(&[0.5], &all).unwrap();
        let a = agent.update(0.0, Some((&[2.5], &all))).unwrap().unwrap();
        // ε = 1: every action explores, so only Φ(s₁, a₁) is left despite λ = 1.
        let mut expected = vec![0.0; 6];
        expected[a * 3 + 2] = 1.0;
        assert_eq!(trace(&agent), expected);
    }

    #[test]
    fn an_rlpy_trace_survives_exploration_and_is_clipped_at_one() {
        let p = Params {
            trace: TraceMode::Rlpy,
            ..params(1.0, 1.0)
        };
        let mut agent = Agent::new(1, &tabular(3), p, 1).unwrap();
        let all = [true];
        agent.start(&[0.5], &all).unwrap();
        agent.update(0.0, Some((&[0.5], &all))).unwrap();
        // γλ · 1 + 1 = 1.5, clipped to 1; every action explored (ε = 1) and nothing was cut.
        assert_eq!(trace(&agent), vec![1.0, 0.0, 0.0]);
        agent.update(0.0, Some((&[2.5], &all))).unwrap();
        assert_eq!(trace(&agent), vec![0.5, 0.0, 1.0]);
    }

    #[test]
    fn the_rlpy_clock_counts_terminal_episodes_to_the_power_1_1() {
        let p = Params {
            epsilon: 0.0,
            alpha0: 1.0,
            alpha_boyan: 1.0,
            gamma: 0.0,
            lambda: 0.0,
            boyan_clock: BoyanClock::Rlpy,
            ..Params::default()
        };
        let mut agent = Agent::new(1, &tabular(1), p, 1).unwrap();
        let all = [true];
        let w = |agent: &mut Agent| agent.q_values(&[0.5]).unwrap()[0];
        // No terminal episode yet: t = 1, α = α₀; w = 0 + 1 · (1 − 0).
        agent.start(&[0.5], &all).unwrap();
        agent.update(1.0, None).unwrap();
        assert_eq!(w(&mut agent), 1.0);
        // One terminal episode: t = 2^1.1, α = 2 / (1 + 2^1.1); a truncated episode keeps it.
        let rate = 2.0 / (1.0 + 2f32.powf(1.1));
        agent.start(&[0.5], &all).unwrap();
        agent.truncate(0.0, &[0.5], &all).unwrap();
        assert!((w(&mut agent) - (1.0 - rate)).abs() < 1e-6);
        agent.start(&[0.5], &all).unwrap();
        agent.update(0.0, None).unwrap();
        assert!((w(&mut agent) - (1.0 - rate) * (1.0 - rate)).abs() < 1e-6);
    }

    #[test]
    fn a_truncated_step_bootstraps_from_the_state_it_reached() {
        let mut agent = Agent::new(1, &tabular(2), params(0.0, 0.0), 1).unwrap();
        let all = [true];
        agent.start(&[1.5], &all).unwrap();
        agent.update(2.0, None).unwrap();
        // w(s₁) = 0.5 · 2 = 1; the truncated step from s₀ learns δ = 0 + γ · 1 = 0.5.
        agent.start(&[0.5], &all).unwrap();
        agent.truncate(0.0, &[1.5], &all).unwrap();
        assert_eq!(agent.q_values(&[0.5]).unwrap(), vec![0.25]);
        assert!(matches!(agent.update(0.0, None), Err(Error::OutOfOrder(_))));
    }

    #[test]
    fn choices_respect_the_mask_and_an_empty_mask_allows_all() {
        let mut scratch = Vec::new();
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let q = [5.0, 1.0, 2.0, f32::NAN];
        let mask = [false, true, true, true];
        assert_eq!(argmax(&q, &mask, &mut scratch, &mut rng), 2);
        assert_eq!(argmax(&q, &[false; 4], &mut scratch, &mut rng), 0);
        for _ in 0..100 {
            let a = random_valid(&[false, true, false, true], &mut scratch, &mut rng);
            assert!(a == 1 || a == 3);
        }
    }

    #[test]
    fn boyan_rate_starts_at_alpha0_and_halves_at_t_equal_alpha_b_plus_2() {
        let p = Params {
            alpha0: 0.8,
            alpha_boyan: 10.0,
            ..Params::default()
        };
        assert_eq!(p.learning_rate(1.0), 0.8);
        assert!((p.learning_rate(12.0) - 0.4).abs() < 1e-12);
    }

    #[test]
    fn tiny_trace_scales_are_folded_in() {
        let mut t = Trace::new(1, 2, 0);
        let phi = Phi {
            active: vec![0],
            l1: 1.0,
            ..Phi::default()
        };
        t.add(0, &phi, false);
        for _ in 0..30 {
            t.decay(0.1);
        }
        assert!(t.scale >= RESCALE_BELOW);
        let value = t.stored[0] * t.scale;
        assert!((value / 1e-30 - 1.0).abs() < 1e-3, "{value}");
    }
}

//! Sparse counts of discrete transitions `(s, a, s')`.

use rayon::prelude::*;

use crate::Error;
use crate::estimate::{Bin, BinCounts, MiConfig, MiReport, estimate_cells};

/// How often each transition `(s, a, s')` occurred, stored sparsely: per state only the occupied
/// `(a, s')` bins, sorted by action then next state. Memory grows with the number of distinct
/// transitions, not with `n_states² · n_actions`.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TransitionCounts {
    n_states: usize,
    n_actions: usize,
    /// `bins[offsets[s]..offsets[s + 1]]` are the bins of state `s`.
    offsets: Vec<usize>,
    bins: Vec<Bin>,
}

impl TransitionCounts {
    /// Counts the transitions `(states[i], actions[i], next_states[i])`. States and next states
    /// must lie in `0..n_states`, actions in `0..n_actions`.
    pub fn new(
        states: &[u32],
        actions: &[u32],
        next_states: &[u32],
        n_states: usize,
        n_actions: usize,
    ) -> Result<Self, Error> {
        if n_states == 0 {
            return Err(Error::Zero { what: "n_states" });
        }
        if n_actions == 0 {
            return Err(Error::Zero { what: "n_actions" });
        }
        if states.is_empty() {
            return Err(Error::Empty { what: "states" });
        }
        for (what, values) in [("actions", actions), ("next_states", next_states)] {
            if values.len() != states.len() {
                return Err(Error::LengthMismatch {
                    what,
                    expected: states.len(),
                    found: values.len(),
                });
            }
        }
        for (what, values, bound) in [
            ("states", states, n_states),
            ("actions", actions, n_actions),
            ("next_states", next_states, n_states),
        ] {
            if let Some(position) = values.iter().position(|&v| v as usize >= bound) {
                return Err(Error::IndexOutOfRange {
                    what,
                    position,
                    value: u64::from(values[position]),
                    bound: bound as u64,
                });
            }
        }
        let too_large = Error::TooLarge {
            n_states,
            n_actions,
        };
        let s = u64::try_from(n_states).map_err(|_| too_large.clone())?;
        let a = u64::try_from(n_actions).map_err(|_| too_large.clone())?;
        s.checked_mul(a)
            .and_then(|sa| sa.checked_mul(s))
            .ok_or(too_large)?;
        // Key (s, a, s') as one integer whose order is (s, a, s') lexicographic.
        let mut keys: Vec<u64> = states
            .par_iter()
            .zip(actions.par_iter())
            .zip(next_states.par_iter())
            .map(|((&st, &ac), &nx)| (u64::from(st) * a + u64::from(ac)) * s + u64::from(nx))
            .collect();
        keys.par_sort_unstable();
        let mut bins: Vec<Bin> = Vec::new();
        let mut offsets = vec![0usize; n_states + 1];
        let mut previous = None;
        for key in keys {
            if previous == Some(key) {
                if let Some(last) = bins.last_mut() {
                    last.count += 1;
                }
                continue;
            }
            previous = Some(key);
            let state = (key / (a * s)) as usize;
            offsets[state + 1] += 1;
            bins.push(Bin {
                action: ((key / s) % a) as u32,
                next_state: (key % s) as u32,
                count: 1,
            });
        }
        for state in 0..n_states {
            offsets[state + 1] += offsets[state];
        }
        Ok(Self {
            n_states,
            n_actions,
            offsets,
            bins,
        })
    }

    /// Number of states (cells).
    pub fn n_states(&self) -> usize {
        self.n_states
    }

    /// Number of actions.
    pub fn n_actions(&self) -> usize {
        self.n_actions
    }

    /// Total number of counted transitions.
    pub fn total(&self) -> u64 {
        self.bins.iter().map(|b| b.count).sum()
    }

    /// Number of transitions that start in `state` (0 outside `0..n_states()`).
    pub fn visits(&self, state: usize) -> u64 {
        self.state_bins(state).iter().map(|b| b.count).sum()
    }

    /// Number of occupied `(s, a, s')` bins.
    pub fn occupied_bins(&self) -> usize {
        self.bins.len()
    }

    /// Per-state entropies and mutual information, and their average over cells.
    pub fn mutual_information(&self, config: &MiConfig) -> Result<MiReport, Error> {
        let cells: Vec<BinCounts> = (0..self.n_states)
            .map(|s| BinCounts::new(self.state_bins(s)))
            .collect();
        estimate_cells(&cells, config)
    }

    fn state_bins(&self, state: usize) -> &[Bin] {
        if state >= self.n_states {
            return &[];
        }
        &self.bins[self.offsets[state]..self.offsets[state + 1]]
    }
}

/// Counts the transitions and estimates the mutual information between action and next state,
/// in one call (see [`TransitionCounts::new`] and [`TransitionCounts::mutual_information`]).
///
/// ```
/// use infotheory::{MiConfig, mutual_information};
///
/// // In state 0, action a always leads to state a: the action decides the next state.
/// let actions: Vec<u32> = (0..400).map(|i| i % 4).collect();
/// let report = mutual_information(&vec![0; 400], &actions, &actions, 4, 4, &MiConfig::default())?;
/// assert!((report.mean - 2.0).abs() < 1e-12); // log2(4) bits
/// assert_eq!((report.visited, report.excluded), (1, 3));
/// # Ok::<(), infotheory::Error>(())
/// ```
pub fn mutual_information(
    states: &[u32],
    actions: &[u32],
    next_states: &[u32],
    n_states: usize,
    n_actions: usize,
    config: &MiConfig,
) -> Result<MiReport, Error> {
    TransitionCounts::new(states, actions, next_states, n_states, n_actions)?
        .mutual_information(config)
}

//! Entropy and mutual-information estimators over per-state transition counts (§4.2.2).

use std::fmt;
use std::str::FromStr;

use rayon::prelude::*;

use crate::Error;

/// How entropies are estimated from counts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Estimator {
    /// Maximum likelihood (plug-in) estimate, the thesis' choice: frequencies as probabilities.
    #[default]
    PlugIn,
    /// Plug-in plus the Miller–Madow correction `(m − 1) / 2N` nats per entropy, with `m` the
    /// number of occupied bins.
    MillerMadow,
    /// Jackknife (leave-one-transition-out) bias correction of the plug-in estimate.
    Jackknife,
}

impl Estimator {
    const NAMES: &'static str = "plug-in, miller-madow, jackknife";

    /// The name used by [`FromStr`] and [`fmt::Display`].
    pub fn name(self) -> &'static str {
        match self {
            Self::PlugIn => "plug-in",
            Self::MillerMadow => "miller-madow",
            Self::Jackknife => "jackknife",
        }
    }
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Estimator {
    type Err = Error;

    fn from_str(name: &str) -> Result<Self, Error> {
        match name {
            "plug-in" => Ok(Self::PlugIn),
            "miller-madow" => Ok(Self::MillerMadow),
            "jackknife" => Ok(Self::Jackknife),
            _ => Err(Error::UnknownName {
                what: "estimator",
                name: name.to_owned(),
                expected: Self::NAMES,
            }),
        }
    }
}

/// Unit of entropies and mutual information.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Unit {
    /// Base-2 logarithm.
    #[default]
    Bits,
    /// Natural logarithm.
    Nats,
}

impl Unit {
    const NAMES: &'static str = "bits, nats";

    /// The name used by [`FromStr`] and [`fmt::Display`].
    pub fn name(self) -> &'static str {
        match self {
            Self::Bits => "bits",
            Self::Nats => "nats",
        }
    }

    /// Converts a value in nats into this unit.
    fn of_nats(self, nats: f64) -> f64 {
        match self {
            Self::Bits => nats / std::f64::consts::LN_2,
            Self::Nats => nats,
        }
    }
}

impl fmt::Display for Unit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Unit {
    type Err = Error;

    fn from_str(name: &str) -> Result<Self, Error> {
        match name {
            "bits" => Ok(Self::Bits),
            "nats" => Ok(Self::Nats),
            _ => Err(Error::UnknownName {
                what: "unit",
                name: name.to_owned(),
                expected: Self::NAMES,
            }),
        }
    }
}

/// Options of the mutual-information estimate.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MiConfig {
    /// Entropy estimator.
    pub estimator: Estimator,
    /// Unit of the reported values.
    pub unit: Unit,
    /// Cells with fewer transitions than this get no estimate and are left out of the mean.
    /// At least 1 (an unvisited cell never has an estimate).
    pub min_visits: u64,
}

impl Default for MiConfig {
    fn default() -> Self {
        Self {
            // The thesis' maximum-likelihood estimate (§4.2.2), so its tables can be compared.
            estimator: Estimator::PlugIn,
            // The thesis' 1000-cell values exceed ln 11, so they must be bits (crate docs).
            unit: Unit::Bits,
            // Every visited cell counts, as in eq. 4.8; raise it to drop cells whose estimate
            // rests on a handful of transitions.
            min_visits: 1,
        }
    }
}

/// Estimates for one cell `s`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct CellEstimate {
    /// Transitions that start in the cell.
    pub visits: u64,
    /// `H_s(S')`, eq. 4.4.
    pub entropy: f64,
    /// `H_s(S'|A)`, eq. 4.6.
    pub conditional_entropy: f64,
    /// `M_s = H_s(S') − H_s(S'|A)`, eq. 4.7.
    pub mutual_information: f64,
}

/// Result of [`crate::mutual_information`]: per-cell estimates and their mean `⟨M⟩`.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct MiReport {
    /// One entry per state; `None` for cells visited fewer than `min_visits` times.
    pub per_state: Vec<Option<CellEstimate>>,
    /// `⟨M⟩`: mean of `M_s` over the cells that have an estimate (eq. 4.8).
    pub mean: f64,
    /// Cells with at least one transition.
    pub visited: usize,
    /// Cells without an estimate (unvisited or below `min_visits`), left out of the mean.
    pub excluded: usize,
    /// Estimator used.
    pub estimator: Estimator,
    /// Unit of every value in the report.
    pub unit: Unit,
}

/// One occupied `(a, s')` bin of a state: what [`crate::TransitionCounts`] stores and the
/// estimators read.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub(crate) struct Bin {
    pub(crate) action: u32,
    pub(crate) next_state: u32,
    pub(crate) count: u64,
}

/// The count statistics of one state that every estimator needs.
pub(crate) struct BinCounts {
    /// `N`: transitions from the state.
    total: u64,
    /// `n(a)` per occupied action.
    action_totals: Vec<u64>,
    /// `n(s')` per occupied next state.
    next_totals: Vec<u64>,
    /// `(n(a, s'), n(a))` per occupied `(a, s')` bin.
    joint: Vec<(u64, u64)>,
}

impl BinCounts {
    /// Summarises bins sorted by action, then next state.
    pub(crate) fn new(bins: &[Bin]) -> Self {
        let mut action_totals = Vec::new();
        let mut joint = Vec::with_capacity(bins.len());
        for group in bins.chunk_by(|x, y| x.action == y.action) {
            let n_a: u64 = group.iter().map(|b| b.count).sum();
            action_totals.push(n_a);
            joint.extend(group.iter().map(|b| (b.count, n_a)));
        }
        let mut next: Vec<(u32, u64)> = bins.iter().map(|b| (b.next_state, b.count)).collect();
        next.sort_unstable();
        let next_totals = next
            .chunk_by(|x, y| x.0 == y.0)
            .map(|g| g.iter().map(|&(_, c)| c).sum())
            .collect();
        Self {
            total: action_totals.iter().sum(),
            action_totals,
            next_totals,
            joint,
        }
    }

    /// `(H(S'), H(S'|A))` in nats.
    fn entropies(&self, estimator: Estimator) -> (f64, f64) {
        let n = self.total as f64;
        let t_next: f64 = self.next_totals.iter().map(|&c| g(c)).sum();
        let t_action: f64 = self.action_totals.iter().map(|&c| g(c)).sum();
        let t_joint: f64 = self.joint.iter().map(|&(c, _)| g(c)).sum();
        let entropy = (g(self.total) - t_next) / n;
        let conditional = (t_action - t_joint) / n;
        match estimator {
            Estimator::PlugIn => (entropy, conditional),
            Estimator::MillerMadow => {
                let occupied = |v: usize| v as f64;
                (
                    entropy + (occupied(self.next_totals.len()) - 1.0) / (2.0 * n),
                    conditional
                        + (occupied(self.joint.len()) - occupied(self.action_totals.len()))
                            / (2.0 * n),
                )
            }
            Estimator::Jackknife if self.total < 2 => (0.0, 0.0),
            Estimator::Jackknife => {
                // Leaving out one transition of a bin changes only that bin's terms, so the
                // N leave-one-out estimates take one closed-form term per occupied bin:
                // θ_J = N·θ − (N − 1)/N · Σ_i θ_(i), and each θ_(i) has a 1/(N − 1) factor.
                let g_rest = g(self.total - 1);
                let loo_entropy: f64 = self
                    .next_totals
                    .iter()
                    .map(|&c| c as f64 * (g_rest - t_next + g(c) - g(c - 1)))
                    .sum();
                let loo_conditional: f64 = self
                    .joint
                    .iter()
                    .map(|&(c, c_a)| {
                        c as f64 * (t_action - g(c_a) + g(c_a - 1) - t_joint + g(c) - g(c - 1))
                    })
                    .sum();
                (
                    n * entropy - loo_entropy / n,
                    n * conditional - loo_conditional / n,
                )
            }
        }
    }
}

/// `n ln n`, with `0 ln 0 = 0`.
fn g(n: u64) -> f64 {
    if n == 0 {
        0.0
    } else {
        let n = n as f64;
        n * n.ln()
    }
}

/// Estimates every cell and averages over those with enough visits.
pub(crate) fn estimate_cells(cells: &[BinCounts], config: &MiConfig) -> Result<MiReport, Error> {
    if config.min_visits == 0 {
        return Err(Error::InvalidConfig {
            what: "min_visits",
            reason: "must be at least 1: an unvisited cell has no estimate",
        });
    }
    let per_state: Vec<Option<CellEstimate>> = cells
        .par_iter()
        .map(|cell| {
            (cell.total >= config.min_visits).then(|| {
                let (entropy, conditional) = cell.entropies(config.estimator);
                let mut mi = entropy - conditional;
                if config.estimator == Estimator::PlugIn {
                    // The exact plug-in value is non-negative; only rounding goes below 0.
                    mi = mi.max(0.0);
                }
                CellEstimate {
                    visits: cell.total,
                    entropy: config.unit.of_nats(entropy),
                    conditional_entropy: config.unit.of_nats(conditional),
                    mutual_information: config.unit.of_nats(mi),
                }
            })
        })
        .collect();
    let included: Vec<f64> = per_state
        .iter()
        .flatten()
        .map(|c| c.mutual_information)
        .collect();
    if included.is_empty() {
        return Err(Error::NoEstimableCells {
            min_visits: config.min_visits,
        });
    }
    Ok(MiReport {
        mean: included.iter().sum::<f64>() / included.len() as f64,
        visited: cells.iter().filter(|c| c.total > 0).count(),
        excluded: per_state.len() - included.len(),
        per_state,
        estimator: config.estimator,
        unit: config.unit,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cell(triples: &[(u32, u32, u64)]) -> BinCounts {
        let mut bins: Vec<Bin> = triples
            .iter()
            .map(|&(action, next_state, count)| Bin {
                action,
                next_state,
                count,
            })
            .collect();
        bins.sort_by_key(|b| (b.action, b.next_state));
        BinCounts::new(&bins)
    }

    /// Counts of an explicit list of `(a, s')` samples.
    fn binned(samples: &[(u32, u32)]) -> BinCounts {
        let mut sorted = samples.to_vec();
        sorted.sort_unstable();
        let triples: Vec<_> = sorted
            .chunk_by(|x, y| x == y)
            .map(|g| (g[0].0, g[0].1, g.len() as u64))
            .collect();
        cell(&triples)
    }

    #[test]
    fn jackknife_closed_form_equals_naive_leave_one_out() {
        let samples = [
            (0, 0),
            (0, 0),
            (0, 1),
            (1, 1),
            (1, 2),
            (1, 2),
            (1, 2),
            (2, 0),
            (2, 3),
        ];
        let n = samples.len() as f64;
        let (h, hc) = binned(&samples).entropies(Estimator::PlugIn);
        let (mut loo_h, mut loo_hc) = (0.0, 0.0);
        for i in 0..samples.len() {
            let rest = [&samples[..i], &samples[i + 1..]].concat();
            let (a, b) = binned(&rest).entropies(Estimator::PlugIn);
            loo_h += a;
            loo_hc += b;
        }
        let naive = (
            n * h - (n - 1.0) / n * loo_h,
            n * hc - (n - 1.0) / n * loo_hc,
        );
        let closed = binned(&samples).entropies(Estimator::Jackknife);
        assert!(
            (closed.0 - naive.0).abs() < 1e-12,
            "{closed:?} vs {naive:?}"
        );
        assert!(
            (closed.1 - naive.1).abs() < 1e-12,
            "{closed:?} vs {naive:?}"
        );
        // The correction is real: it moves both entropies up from the plug-in values.
        assert!(closed.0 > h + 0.05 && closed.1 > hc + 0.05);
    }

    #[test]
    fn miller_madow_adds_occupied_bins_over_2n() {
        // 4 transitions: actions {0, 1}, next states {0, 1, 2}, three (a, s') bins.
        let c = cell(&[(0, 0, 1), (0, 1, 1), (1, 2, 2)]);
        let (h, hc) = c.entropies(Estimator::PlugIn);
        let (h_mm, hc_mm) = c.entropies(Estimator::MillerMadow);
        assert!((h_mm - h - (3.0 - 1.0) / 8.0).abs() < 1e-15);
        assert!((hc_mm - hc - (3.0 - 2.0) / 8.0).abs() < 1e-15);
    }

    #[test]
    fn single_visit_cells_give_zero_for_every_estimator() {
        let c = cell(&[(3, 7, 1)]);
        for e in [
            Estimator::PlugIn,
            Estimator::MillerMadow,
            Estimator::Jackknife,
        ] {
            assert_eq!(c.entropies(e), (0.0, 0.0), "{e}");
        }
    }

    #[test]
    fn names_round_trip() {
        for e in [
            Estimator::PlugIn,
            Estimator::MillerMadow,
            Estimator::Jackknife,
        ] {
            assert_eq!(e.to_string().parse::<Estimator>(), Ok(e));
        }
        for u in [Unit::Bits, Unit::Nats] {
            assert_eq!(u.to_string().parse::<Unit>(), Ok(u));
        }
        assert!(matches!(
            "mle".parse::<Estimator>(),
            Err(Error::UnknownName { .. })
        ));
    }
}

//! State feature maps φ(s): the Fixed Sparse Representation and hybrid normalised Gaussian
//! RBFs (§8.5.1, App. B.1.1). The per-action blocks of eq. 2.12 are laid out by the agent.

use std::fmt;
use std::str::FromStr;

use crate::error::Error;

/// ln of the smallest normal f32: a kernel factor below it makes every grid product it enters
/// smaller than any normal f32, and such products are stored as 0.
const UNDERFLOW: f64 = -87.336_544_750_553_1;

/// Most RBF centres along one component.
const MAX_RBF_CENTRES: usize = 64;

/// Largest number of RBF products per block we accept (guards against a centre grid that
/// would not fit in memory).
const MAX_RBF_PRODUCTS: usize = 1 << 22;

/// The two representations of the thesis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum Repr {
    /// Fixed Sparse Representation: one bin per dimension active.
    Fsr,
    /// Hybrid normalised Gaussian RBFs on the continuous part, binary part kept binary.
    Rbf,
}

impl Repr {
    /// Both representations, FSR first.
    pub const ALL: [Repr; 2] = [Repr::Fsr, Repr::Rbf];

    /// The command-line name (`fsr`, `rbf`).
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Repr::Fsr => "fsr",
            Repr::Rbf => "rbf",
        }
    }
}

impl fmt::Display for Repr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Repr {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Repr::ALL
            .into_iter()
            .find(|r| r.name() == s)
            .ok_or_else(|| {
                Error::InvalidFeatures(format!("unknown representation `{s}`; expected fsr or rbf"))
            })
    }
}

/// One continuous observation component: its range and how many bins (FSR) or centres (RBF)
/// cover it.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Dimension {
    /// Lower end of the range.
    pub low: f32,
    /// Upper end of the range.
    pub high: f32,
    /// Number of bins (FSR) or of uniformly placed centres (RBF).
    pub count: usize,
}

/// The Fixed Sparse Representation: each continuous component is cut into `count` equal bins
/// over `[low, high]` (values outside fall into the end bins), each binary component into two
/// bins (0 and 1). Exactly one feature per component is 1.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct FsrConfig {
    /// The continuous components, in observation order.
    pub continuous: Vec<Dimension>,
    /// Number of binary components following the continuous ones.
    pub binary: usize,
}

impl Default for FsrConfig {
    fn default() -> Self {
        Self {
            // The thesis' sensor (eq. 8.1): three tool–target distances, then three tool–origin
            // distances, 50 bins each (App. B.1.1). The ranges fit a 30 × 30 domain centred on
            // the origin: any two points are at most 30·√2 apart, but a target more than 30
            // units from a tool point is far from any useful state, so the last bin takes it;
            // a point in the domain is at most 15·√2 from the origin.
            continuous: [(30.0, 50); 3]
                .into_iter()
                .chain([(15.0 * std::f32::consts::SQRT_2, 50); 3])
                .map(|(high, count)| Dimension {
                    low: 0.0,
                    high,
                    count,
                })
                .collect(),
            // The one-hot selected location L: home, target, M1, M2, M3.
            binary: 5,
        }
    }
}

/// Hybrid Gaussian RBFs: a grid of centres over the continuous components (`count` uniform
/// centres per component, ends included), Gaussian kernels of width `sigma` normalised to sum
/// 1 over the grid; the binary components are encoded as in the FSR (two features each).
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct RbfConfig {
    /// The continuous components, in observation order.
    pub continuous: Vec<Dimension>,
    /// Standard deviation of every kernel, in the observation's units.
    pub sigma: f32,
    /// Number of binary components following the continuous ones.
    pub binary: usize,
}

impl Default for RbfConfig {
    fn default() -> Self {
        Self {
            // Five centres per tool–target distance and three per tool–origin distance
            // (App. B.1.1), over the same ranges as the FSR default.
            continuous: [(30.0, 5); 3]
                .into_iter()
                .chain([(15.0 * std::f32::consts::SQRT_2, 3); 3])
                .map(|(high, count)| Dimension {
                    low: 0.0,
                    high,
                    count,
                })
                .collect(),
            // σ = 1 (App. B.1.1).
            sigma: 1.0,
            // The one-hot selected location.
            binary: 5,
        }
    }
}

/// Which feature map, with its configuration.
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum FeatureConfig {
    /// Fixed Sparse Representation.
    Fsr(FsrConfig),
    /// Hybrid normalised Gaussian RBFs.
    Rbf(RbfConfig),
}

impl FeatureConfig {
    /// The thesis' configuration of a representation (the `Default` of its config).
    #[must_use]
    pub fn thesis(repr: Repr) -> Self {
        match repr {
            Repr::Fsr => FeatureConfig::Fsr(FsrConfig::default()),
            Repr::Rbf => FeatureConfig::Rbf(RbfConfig::default()),
        }
    }

    /// Which representation this is.
    #[must_use]
    pub fn repr(&self) -> Repr {
        match self {
            FeatureConfig::Fsr(_) => Repr::Fsr,
            FeatureConfig::Rbf(_) => Repr::Rbf,
        }
    }
}

/// An encoded state: a dense part (the RBF grid, empty for the FSR) at the start of the
/// block and the indices of the binary features that are 1.
#[derive(Clone, Debug, Default)]
pub(crate) struct Phi {
    /// Dense values for block positions `0..dense.len()`.
    pub(crate) dense: Vec<f32>,
    /// Scratch of the same length, where the RBF grid is built in f64.
    pub(crate) grid: Vec<f64>,
    /// Block positions (past the dense part) whose feature is 1.
    pub(crate) active: Vec<u32>,
    /// ‖φ(s)‖₁.
    pub(crate) l1: f32,
}

#[derive(Clone, Debug)]
enum Kind {
    /// Bin widths and offsets per continuous component.
    Fsr { offsets: Vec<u32> },
    /// Centres per continuous component, and −1/(2σ²).
    Rbf { centres: Vec<Vec<f32>>, scale: f32 },
}

/// A built feature map φ(s) for one action block.
///
/// ```
/// use linear_rl::{FeatureConfig, FeatureMap, Repr};
///
/// let map = FeatureMap::new(&FeatureConfig::thesis(Repr::Fsr))?;
/// assert_eq!(map.len(), 310);
/// let phi = map.encode(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 0.0, 0.0, 1.0, 0.0, 0.0])?;
/// assert_eq!(phi.iter().filter(|&&v| v == 1.0).count(), 11);
/// # Ok::<(), linear_rl::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct FeatureMap {
    continuous: Vec<Dimension>,
    binary: usize,
    kind: Kind,
    dense_len: usize,
    len: usize,
}

impl FeatureMap {
    /// Builds and validates a feature map.
    pub fn new(config: &FeatureConfig) -> Result<Self, Error> {
        let (continuous, binary) = match config {
            FeatureConfig::Fsr(c) => (&c.continuous, c.binary),
            FeatureConfig::Rbf(c) => (&c.continuous, c.binary),
        };
        if continuous.is_empty() && binary == 0 {
            return Err(Error::InvalidFeatures("no observation components".into()));
        }
        for (i, d) in continuous.iter().enumerate() {
            if d.count == 0 {
                return Err(Error::InvalidFeatures(format!("component {i} has count 0")));
            }
            if !(d.low.is_finite() && d.high.is_finite() && d.low < d.high) {
                return Err(Error::InvalidFeatures(format!(
                    "component {i} needs finite low < high, got [{}, {}]",
                    d.low, d.high
                )));
            }
        }
        let (kind, dense_len, sparse_len) = match config {
            FeatureConfig::Fsr(c) => {
                let mut offsets = Vec::with_capacity(c.continuous.len());
                let mut total = 0usize;
                for d in &c.continuous {
                    offsets.push(u32::try_from(total).map_err(too_many)?);
                    total += d.count;
                }
                (Kind::Fsr { offsets }, 0, total + 2 * binary)
            }
            FeatureConfig::Rbf(c) => {
                if !(c.sigma.is_finite() && c.sigma > 0.0) {
                    return Err(Error::InvalidFeatures(format!(
                        "sigma must be positive and finite, got {}",
                        c.sigma
                    )));
                }
                if let Some(i) = c.continuous.iter().position(|d| d.count > MAX_RBF_CENTRES) {
                    return Err(Error::InvalidFeatures(format!(
                        "component {i} has more than {MAX_RBF_CENTRES} centres"
                    )));
                }
                let mut products = 1usize;
                for d in &c.continuous {
                    products = products
                        .checked_mul(d.count)
                        .filter(|&p| p <= MAX_RBF_PRODUCTS)
                        .ok_or_else(|| {
                            Error::InvalidFeatures(format!(
                                "the RBF grid has more than {MAX_RBF_PRODUCTS} centres"
                            ))
                        })?;
                }
                let dense = if c.continuous.is_empty() { 0 } else { products };
                let centres = c.continuous.iter().map(centres).collect();
                let scale = -1.0 / (2.0 * c.sigma * c.sigma);
                (Kind::Rbf { centres, scale }, dense, 2 * binary)
            }
        };
        let len = dense_len + sparse_len;
        u32::try_from(len).map_err(too_many)?;
        Ok(Self {
            continuous: continuous.clone(),
            binary,
            kind,
            dense_len,
            len,
        })
    }

    /// Number of features per action block, dim φ(s).
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Always `false`: a map has at least one feature.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Length of the observation vector this map reads.
    #[must_use]
    pub fn observation_len(&self) -> usize {
        self.continuous.len() + self.binary
    }

    /// The dense feature vector φ(s) of an observation (for inspection and tests; the agent
    /// uses a sparse internal form).
    pub fn encode(&self, obs: &[f32]) -> Result<Vec<f32>, Error> {
        let mut phi = self.empty_phi();
        self.encode_into(obs, &mut phi)?;
        let mut out = phi.dense.clone();
        out.resize(self.len, 0.0);
        for &i in &phi.active {
            out[i as usize] = 1.0;
        }
        Ok(out)
    }

    pub(crate) fn dense_len(&self) -> usize {
        self.dense_len
    }

    pub(crate) fn empty_phi(&self) -> Phi {
        Phi {
            dense: vec![0.0; self.dense_len],
            grid: vec![0.0; self.dense_len],
            active: Vec::with_capacity(self.continuous.len() + self.binary),
            l1: 0.0,
        }
    }

    /// Encodes `obs` into `phi` (reusing its buffers).
    pub(crate) fn encode_into(&self, obs: &[f32], phi: &mut Phi) -> Result<(), Error> {
        let expected = self.observation_len();
        if obs.len() != expected {
            return Err(Error::LengthMismatch {
                what: "observation",
                expected,
                found: obs.len(),
            });
        }
        if let Some((index, &value)) = obs.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(Error::NonFiniteObservation { index, value });
        }
        let (cont, bin) = obs.split_at(self.continuous.len());
        phi.active.clear();
        let binary_offset = match &self.kind {
            Kind::Fsr { offsets } => {
                for ((d, &x), &offset) in self.continuous.iter().zip(cont).zip(offsets) {
                    phi.active.push(offset + fsr_bin(d, x));
                }
                phi.l1 = 0.0;
                self.len - 2 * self.binary
            }
            Kind::Rbf { centres, scale } => {
                rbf_grid(cont, centres, *scale, &mut phi.grid, &mut phi.dense);
                phi.l1 = if self.dense_len > 0 { 1.0 } else { 0.0 };
                self.dense_len
            }
        };
        for (i, &b) in bin.iter().enumerate() {
            let bit = u32::from(b > 0.5);
            // In range: `len` fits in u32 (checked in `new`).
            phi.active.push((binary_offset + 2 * i) as u32 + bit);
        }
        phi.l1 += phi.active.len() as f32;
        Ok(())
    }
}

fn too_many(_: std::num::TryFromIntError) -> Error {
    Error::InvalidFeatures("more than 2³² features per block".into())
}

/// The FSR bin of `x`: equal-width bins over `[low, high]`, clamped to the end bins.
fn fsr_bin(d: &Dimension, x: f32) -> u32 {
    let t = (x - d.low) / (d.high - d.low) * d.count as f32;
    // `as` saturates: negative values give 0; the `min` keeps `high` itself in the last bin.
    (t.floor().max(0.0) as u32).min(d.count as u32 - 1)
}

/// Uniform centres over `[low, high]`, ends included (the midpoint for a single centre).
fn centres(d: &Dimension) -> Vec<f32> {
    if d.count == 1 {
        return vec![0.5 * (d.low + d.high)];
    }
    let step = (d.high - d.low) / (d.count - 1) as f32;
    (0..d.count).map(|j| d.low + j as f32 * step).collect()
}

/// The normalised Gaussian grid: φ_k = Π_d g_d(j_d) with g_d the per-component kernels
/// normalised to sum 1 (a softmax of −(x − c)²/2σ², so far-away inputs never underflow to
/// 0/0). Since the product of per-component sums is the sum over the grid, this is exactly
/// exp(−‖s − c_k‖²/2σ²) / Σ_k' exp(−‖s − c_k'‖²/2σ²). The last component varies fastest.
///
/// The products are formed in f64 (in `grid`) and values below the smallest normal f32 are
/// stored as 0: such features carry no weight, and subnormal numbers would make every later
/// arithmetic on them many times slower. The grid grows from the last component to the first,
/// each new component becoming the slowest-varying index, so every step scales whole
/// contiguous blocks (which vectorises).
fn rbf_grid(cont: &[f32], centres: &[Vec<f32>], scale: f32, grid: &mut [f64], out: &mut [f32]) {
    if out.is_empty() {
        return;
    }
    grid[0] = 1.0;
    let mut filled = 1;
    let mut scratch = [0.0f64; MAX_RBF_CENTRES];
    for (d, (&x, cs)) in cont.iter().zip(centres).enumerate().rev() {
        let g = normalised_kernels(x, cs, scale, &mut scratch);
        if d == 0 {
            for (block, &gj) in out.chunks_exact_mut(filled).zip(g.iter()) {
                for (o, &v) in block.iter_mut().zip(&grid[..filled]) {
                    let v = (gj * v) as f32;
                    *o = if v < f32::MIN_POSITIVE { 0.0 } else { v };
                }
            }
        } else {
            let (head, tail) = grid.split_at_mut(filled);
            for (block, &gj) in tail.chunks_exact_mut(filled).zip(&g[1..]) {
                block
                    .iter_mut()
                    .zip(head.iter())
                    .for_each(|(b, &v)| *b = gj * v);
            }
            head.iter_mut().for_each(|v| *v *= g[0]);
        }
        filled *= g.len();
    }
}

/// The Gaussian kernels of `x` at `centres`, normalised to sum 1, in `scratch`.
fn normalised_kernels<'a>(
    x: f32,
    centres: &[f32],
    scale: f32,
    scratch: &'a mut [f64; MAX_RBF_CENTRES],
) -> &'a [f64] {
    let g = &mut scratch[..centres.len()];
    let mut max = f64::NEG_INFINITY;
    for (gj, &c) in g.iter_mut().zip(centres) {
        let t = f64::from(x - c);
        *gj = t * t * f64::from(scale);
        max = max.max(*gj);
    }
    let mut sum = 0.0;
    for gj in g.iter_mut() {
        let d = *gj - max;
        *gj = if d < UNDERFLOW { 0.0 } else { d.exp() };
        sum += *gj;
    }
    let inv = 1.0 / sum;
    g.iter_mut().for_each(|gj| *gj *= inv);
    g
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dim(low: f32, high: f32, count: usize) -> Dimension {
        Dimension { low, high, count }
    }

    #[test]
    fn fsr_bins_are_equal_width_and_clamped() {
        let d = dim(0.0, 10.0, 5);
        assert_eq!(fsr_bin(&d, 0.0), 0);
        assert_eq!(fsr_bin(&d, 1.99), 0);
        assert_eq!(fsr_bin(&d, 2.0), 1);
        assert_eq!(fsr_bin(&d, 9.99), 4);
        assert_eq!(fsr_bin(&d, 10.0), 4);
        assert_eq!(fsr_bin(&d, 25.0), 4);
        assert_eq!(fsr_bin(&d, -3.0), 0);
    }

    #[test]
    fn rbf_grid_matches_the_direct_formula() {
        let centres = vec![vec![0.0, 1.0, 2.0], vec![-1.0, 1.0]];
        let x = [0.7f32, 0.2];
        let mut out = vec![0.0; 6];
        rbf_grid(&x, &centres, -0.5, &mut [0.0; 6], &mut out);
        let direct: Vec<f64> = (0..3)
            .flat_map(|i| (0..2).map(move |j| (i, j)))
            .map(|(i, j)| {
                let d0 = f64::from(x[0] - centres[0][i]);
                let d1 = f64::from(x[1] - centres[1][j]);
                (-(d0 * d0 + d1 * d1) / 2.0).exp()
            })
            .collect();
        let sum: f64 = direct.iter().sum();
        for (k, (&o, &d)) in out.iter().zip(&direct).enumerate() {
            assert!(
                (f64::from(o) - d / sum).abs() < 1e-6,
                "entry {k}: {o} vs {}",
                d / sum
            );
        }
    }

    #[test]
    fn rbf_far_from_every_centre_stays_finite_and_normalised() {
        let centres = vec![vec![0.0, 1.0]; 3];
        let mut out = vec![0.0; 8];
        rbf_grid(
            &[1000.0, -500.0, 0.5],
            &centres,
            -0.5,
            &mut [0.0; 8],
            &mut out,
        );
        assert!(out.iter().all(|v| v.is_finite()));
        assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        // Nearest centres: 1 for the first component, 0 for the second; the third is a tie.
        assert!((out[0b100] - 0.5).abs() < 1e-6 && (out[0b101] - 0.5).abs() < 1e-6);
    }

    #[test]
    fn rbf_grid_stores_products_below_the_normal_range_as_zero() {
        // Each far kernel is about e^−50 of the near one; their product, e^−100, would be a
        // subnormal f32.
        let centres = vec![vec![0.0, 10.0]; 2];
        let mut out = vec![0.0; 4];
        rbf_grid(&[0.0, 0.0], &centres, -0.5, &mut [0.0; 4], &mut out);
        assert_eq!(out[0b11], 0.0);
        assert!(
            out[0b01] > 1e-22 && out[0b01] < 2e-22,
            "e^−50 ≈ 1.9e−22: {}",
            out[0b01]
        );
        assert!(out.iter().all(|&v| v == 0.0 || v >= f32::MIN_POSITIVE));
    }
}

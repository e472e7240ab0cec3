//! The taxel array: its geometry, its foam, and how pressure becomes a reading.

use rand::Rng;

use crate::error::{Error, Result};

/// Levels of the analogue-to-digital converter (12 bit).
pub const LEVELS: u32 = 4096;

/// How contact becomes pressure on the taxels.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Model {
    /// Every taxel is pressed by its own penetration into the stimulus (one ray per taxel),
    /// then the foam spreads the pressure to its neighbours: an edge images as a line.
    #[default]
    Patch,
    /// The thesis' model: a Gaussian around each of the two contact points of the pad–object
    /// contact manifold touched first, weighted by the point's normal force; an edge gives at
    /// most two blobs.
    Point,
}

impl Model {
    /// Both models, patch first.
    pub const ALL: [Model; 2] = [Model::Patch, Model::Point];

    /// The model's name, as the CLI and Python spell it.
    pub fn name(self) -> &'static str {
        match self {
            Model::Patch => "patch",
            Model::Point => "point",
        }
    }
}

impl std::str::FromStr for Model {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self> {
        Model::ALL
            .into_iter()
            .find(|m| m.name() == s)
            .ok_or_else(|| Error::UnknownModel(s.to_owned()))
    }
}

/// The sensor: a rigid square array of taxels under a foam layer, in a rigid housing.
///
/// Lengths are in millimetres; pressure is in units of the sensor's full scale (a reading of
/// 1 is the largest of its [`LEVELS`] levels).
#[derive(Clone, Debug, PartialEq)]
pub struct SensorConfig {
    /// Taxels per side.
    pub taxels: usize,
    /// Distance between neighbouring taxel centres (mm).
    pub pitch: f32,
    /// How far the sensing surface stands out of the housing (mm).
    pub foam_thickness: f32,
    /// Pressure per millimetre of foam compression (full scale / mm).
    pub stiffness: f32,
    /// Standard deviation of the foam's spread of pressure to neighbouring taxels, in pitches.
    pub spread: f32,
    /// Standard deviation of the Gaussian reading noise (full scale); 0 turns noise off.
    pub noise: f32,
    /// Round readings to the converter's [`LEVELS`] levels.
    pub quantise: bool,
    /// The contact model.
    pub model: Model,
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            // The Myrmex module (Schürmann et al., 2011; thesis §12.1.1): 16 × 16 taxels at
            // 5 mm on an 80 × 80 mm pad, read with a 12-bit converter.
            taxels: 16,
            pitch: 5.0,
            // A few millimetres of conductive foam and cover over the electrodes; the housing
            // edge sits that far behind the sensing surface, so it touches a flat surface first
            // only at tilts beyond atan(2 · 3 / 5) ≈ 0.28π.
            foam_thickness: 3.0,
            // The foam saturates the converter at 1 mm compression, a third of its thickness.
            stiffness: 1.0,
            // Soft foam under a cover carries load about half a pitch sideways: the imprint of
            // a line is one taxel wide with weaker neighbours, as in the thesis' Fig. 12.2b.
            spread: 0.6,
            // A few converter levels of noise, as on a real 12-bit array.
            noise: 3.0 / (LEVELS - 1) as f32,
            quantise: true,
            model: Model::Patch,
        }
    }
}

impl SensorConfig {
    /// The floating sensor of the large dataset (thesis §12.1.4, App. C): the same array
    /// shrunk to half its pitch (a 40 × 40 mm pad) and freed from the arm.
    pub fn floating() -> Self {
        Self {
            pitch: 2.5,
            ..Self::default()
        }
    }

    /// Side length of the square pad (mm): one pitch per taxel.
    pub fn pad_size(&self) -> f32 {
        self.taxels as f32 * self.pitch
    }

    /// Number of taxels in the array.
    pub fn taxel_count(&self) -> usize {
        self.taxels * self.taxels
    }

    /// Checks every field's domain.
    pub fn validate(&self) -> Result<()> {
        let bad = |what: &str| Err(Error::InvalidConfig(what.to_owned()));
        if !(1..=64).contains(&self.taxels) {
            return bad("taxels must be between 1 and 64");
        }
        if !(self.pitch.is_finite() && self.pitch > 0.0) {
            return bad("pitch must be positive");
        }
        if !(self.foam_thickness.is_finite() && self.foam_thickness >= 0.0) {
            return bad("foam_thickness must be at least 0");
        }
        if !(self.stiffness.is_finite() && self.stiffness > 0.0) {
            return bad("stiffness must be positive");
        }
        if !(self.spread.is_finite() && self.spread >= 0.0) {
            return bad("spread must be at least 0");
        }
        if !(self.noise.is_finite() && self.noise >= 0.0) {
            return bad("noise must be at least 0");
        }
        Ok(())
    }

    /// Taxel centre positions in the pad's plane (mm), row-major: index `row * taxels + col`,
    /// `col` along the pad's x axis, `row` along its y axis.
    pub(crate) fn taxel_offsets(&self) -> impl Iterator<Item = (f32, f32)> + '_ {
        let n = self.taxels;
        let half = (n as f32 - 1.0) / 2.0;
        (0..n * n).map(move |k| {
            let (row, col) = (k / n, k % n);
            (
                (col as f32 - half) * self.pitch,
                (row as f32 - half) * self.pitch,
            )
        })
    }

    /// The foam's spread kernel: normalised Gaussian weights for offsets `-r..=r` (in taxels)
    /// along one axis; the 2-D kernel is their outer product.
    pub(crate) fn spread_kernel(&self) -> Vec<f32> {
        if self.spread == 0.0 {
            return vec![1.0];
        }
        let radius = (2.0 * self.spread).ceil() as i32;
        let weights: Vec<f32> = (-radius..=radius)
            .map(|d| (-0.5 * (d as f32 / self.spread).powi(2)).exp())
            .collect();
        let total: f32 = weights.iter().sum();
        weights.into_iter().map(|w| w / total).collect()
    }

    /// Turns a noise-free pressure image into a reading: adds noise from `rng`, clamps to the
    /// converter's range and quantises.
    pub(crate) fn read(&self, pressure: &mut [f32], rng: &mut impl Rng) {
        let top = (LEVELS - 1) as f32;
        for p in pressure.iter_mut() {
            let noisy = if self.noise > 0.0 {
                *p + self.noise * standard_normal(rng)
            } else {
                *p
            };
            let clamped = noisy.clamp(0.0, 1.0);
            *p = if self.quantise {
                (clamped * top).round() / top
            } else {
                clamped
            };
        }
    }
}

/// Applies a separable kernel to an `n × n` image (zero outside the pad: pressure spread past
/// the edge is lost): along the rows, then along the columns.
pub(crate) fn spread(image: &[f32], n: usize, kernel: &[f32], out: &mut [f32]) {
    let mut rows = vec![0.0f32; n * n];
    convolve(image, n, kernel, (1, n), &mut rows);
    convolve(&rows, n, kernel, (n, 1), out);
}

/// One pass of [`spread`]: `out[y·n + x]` is the kernel's sum over the neighbours of
/// `(x, y)` along one axis, `stride.0` apart in the buffer; `stride.1` steps to the next line.
fn convolve(image: &[f32], n: usize, kernel: &[f32], stride: (usize, usize), out: &mut [f32]) {
    let r = (kernel.len() / 2) as isize;
    for line in 0..n {
        for i in 0..n {
            let mut acc = 0.0;
            for (k, w) in kernel.iter().enumerate() {
                let j = i as isize + k as isize - r;
                if (0..n as isize).contains(&j) {
                    acc += w * image[line * stride.1 + j as usize * stride.0];
                }
            }
            out[line * stride.1 + i * stride.0] = acc;
        }
    }
}

/// One draw of a standard normal variable (Box–Muller; the crate needs no other
/// distribution).
fn standard_normal(rng: &mut impl Rng) -> f32 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // in (0, 1], so the logarithm is finite
    let u2: f64 = rng.random();
    ((-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()) as f32
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn kernel_is_normalised_and_symmetric() {
        let k = SensorConfig::default().spread_kernel();
        assert_eq!(k.len(), 5);
        assert!((k.iter().sum::<f32>() - 1.0).abs() < 1e-6);
        assert_eq!(k[0], k[4]);
        assert!(k[2] > k[1] && k[1] > k[0]);
    }

    #[test]
    fn spread_keeps_the_mass_of_an_interior_point() {
        let config = SensorConfig::default();
        let n = config.taxels;
        let mut image = vec![0.0; n * n];
        image[8 * n + 8] = 1.0;
        let mut out = vec![0.0; n * n];
        spread(&image, n, &config.spread_kernel(), &mut out);
        assert!((out.iter().sum::<f32>() - 1.0).abs() < 1e-5);
        assert_eq!(out[8 * n + 7], out[8 * n + 9]);
        assert_eq!(out[7 * n + 8], out[8 * n + 7]);
    }

    #[test]
    fn readings_are_quantised_clamped_and_seeded() {
        let config = SensorConfig::default();
        let mut a = vec![0.5f32, 0.0, 1.2, 0.25];
        let mut b = a.clone();
        config.read(&mut a, &mut rand_pcg::Pcg64::seed_from_u64(3));
        config.read(&mut b, &mut rand_pcg::Pcg64::seed_from_u64(3));
        assert_eq!(a, b);
        for p in &a {
            assert!((0.0..=1.0).contains(p));
            let level = p * (LEVELS - 1) as f32;
            assert!((level - level.round()).abs() < 1e-3);
        }
        assert!((a[0] - 0.5).abs() < 0.01);
    }

    #[test]
    fn models_parse_by_name() {
        assert_eq!("point".parse::<Model>(), Ok(Model::Point));
        assert!(matches!(
            "mesh".parse::<Model>(),
            Err(Error::UnknownModel(_))
        ));
    }
}

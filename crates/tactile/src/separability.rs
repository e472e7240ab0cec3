//! How well one glance can tell the objects apart: the accuracy of the best classifier that
//! knows the pose and the sensor's noise model, on fresh noisy glances at random poses.

use rand::Rng;
use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::glance::{PHI_MAX, SensorPose, Simulator, noise_stream};
use crate::sensor::{LEVELS, SensorConfig};

/// The one-glance separability of a set of objects (see [`Simulator::one_glance_separability`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Separability {
    /// Mean score of the classified glances (a tie among `t` objects scores `1/t`).
    pub accuracy: f64,
    /// Standard error of the mean.
    pub sem: f64,
    /// Glances classified (poses × objects).
    pub glances: usize,
    /// Share of poses at which every object leaves the same noise-free imprint.
    pub identical_poses: f64,
}

impl Simulator {
    /// The best one-glance classifier of `objects` that knows the pose and the noise model:
    /// at each of `poses` uniformly random poses (x ∈ [−1, 1], φ ∈ [−0.3π, 0.3π]) every
    /// object is glanced at once with fresh reading noise, and the reading is assigned to the
    /// object under whose noise-free imprint at that pose it is most likely. The likelihood is
    /// the sensor's: Gaussian noise of standard deviation [`SensorConfig::noise`] on every
    /// taxel, readings clamped to [0, 1] (a clamped reading is censored) and, if quantised,
    /// rounded to the converter's levels. With equal priors this maximum-likelihood choice is
    /// the Bayes-optimal classifier of one glance, so no learner can beat its accuracy.
    ///
    /// Pose `k` and its noise come from streams of `seed` of their own, so the result does not
    /// depend on the number of threads. Fails without reading noise (the classifier would be
    /// perfect wherever two imprints differ at all).
    pub fn one_glance_separability(
        &self,
        objects: &[usize],
        poses: usize,
        seed: u64,
    ) -> Result<Separability> {
        if self.sensor().noise == 0.0 {
            return Err(Error::InvalidConfig(
                "the one-glance separability needs reading noise".into(),
            ));
        }
        if objects.len() < 2 || poses == 0 {
            return Err(Error::InvalidConfig(
                "the one-glance separability needs two objects and a pose".into(),
            ));
        }
        let likelihood = Likelihood::of(self.sensor());
        let n = objects.len();
        let per_pose = (0..poses)
            .into_par_iter()
            .map(|k| {
                // Stream 2k draws the pose, stream 2k + 1 the readings' noise.
                let mut draw = noise_stream(seed, 2 * k as u64);
                let pose = SensorPose {
                    x: draw.random_range(-1.0..=1.0),
                    phi: draw.random_range(-PHI_MAX..=PHI_MAX),
                };
                let templates = objects
                    .iter()
                    .map(|&o| Ok(self.imprint(o, pose)?.pressure))
                    .collect::<Result<Vec<_>>>()?;
                let identical = templates.iter().all(|t| t == &templates[0]);
                let mut noise = noise_stream(seed, 2 * k as u64 + 1);
                let scores: Vec<f64> = (0..n)
                    .map(|truth| {
                        let mut reading = templates[truth].clone();
                        self.sensor().read(&mut reading, &mut noise);
                        let logs: Vec<f64> = templates
                            .iter()
                            .map(|t| likelihood.log(&reading, t))
                            .collect();
                        let best = logs.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                        let tied = logs.iter().filter(|&&l| l == best).count();
                        if logs[truth] == best {
                            1.0 / tied as f64
                        } else {
                            0.0
                        }
                    })
                    .collect();
                Ok((scores, identical))
            })
            .collect::<Result<Vec<_>>>()?;
        let scores: Vec<f64> = per_pose
            .iter()
            .flat_map(|(s, _)| s.iter().copied())
            .collect();
        let count = scores.len() as f64;
        let accuracy = scores.iter().sum::<f64>() / count;
        let variance = scores.iter().map(|s| (s - accuracy).powi(2)).sum::<f64>() / (count - 1.0);
        let identical = per_pose.iter().filter(|(_, same)| *same).count();
        Ok(Separability {
            accuracy,
            sem: (variance / count).sqrt(),
            glances: scores.len(),
            identical_poses: identical as f64 / poses as f64,
        })
    }
}

/// The log-likelihood of a reading given a noise-free imprint, up to terms that do not depend
/// on the imprint.
struct Likelihood {
    sigma: f64,
    /// Noise-free values below this read as 0, above `high` as full scale.
    low: f64,
    high: f64,
}

impl Likelihood {
    fn of(sensor: &SensorConfig) -> Self {
        // Quantised, a reading is 0 when the noisy value lies below half a level.
        let half_level = if sensor.quantise {
            0.5 / f64::from(LEVELS - 1)
        } else {
            0.0
        };
        Self {
            sigma: f64::from(sensor.noise),
            low: half_level,
            high: 1.0 - half_level,
        }
    }

    fn log(&self, reading: &[f32], imprint: &[f32]) -> f64 {
        reading
            .iter()
            .zip(imprint)
            .map(|(&r, &t)| {
                let (r, t) = (f64::from(r), f64::from(t));
                if r <= 0.0 {
                    log_normal_cdf((self.low - t) / self.sigma)
                } else if r >= 1.0 {
                    log_normal_cdf((t - self.high) / self.sigma)
                } else {
                    // A level's width is the same under every imprint: the density suffices.
                    -0.5 * ((r - t) / self.sigma).powi(2)
                }
            })
            .sum()
    }
}

/// ln Φ(z) of the standard normal distribution, finite for every finite z.
fn log_normal_cdf(z: f64) -> f64 {
    if z > -20.0 {
        (0.5 * libm::erfc(-z / std::f64::consts::SQRT_2)).ln()
    } else {
        // Mills' ratio: Φ(z) ≈ φ(z)/|z| · (1 − 1/z² + 3/z⁴) for large |z|.
        let z2 = z * z;
        -0.5 * z2 - (-z).ln() - 0.5 * std::f64::consts::TAU.ln()
            + (1.0 - 1.0 / z2 + 3.0 / (z2 * z2)).ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_normal_cdf_is_continuous_and_right() {
        assert!((log_normal_cdf(0.0) - 0.5f64.ln()).abs() < 1e-12);
        assert!((log_normal_cdf(-1.0) - 0.158_655_253_931_457_05f64.ln()).abs() < 1e-9);
        let (inside, outside) = (log_normal_cdf(-20.0 + 1e-9), log_normal_cdf(-20.0));
        assert!((inside - outside).abs() < 1e-6, "{inside} vs {outside}");
        assert!(log_normal_cdf(-1e3).is_finite());
    }

    #[test]
    fn a_censored_reading_favours_the_imprint_below_the_clamp() {
        let sensor = SensorConfig::default();
        let l = Likelihood::of(&sensor);
        let near = l.log(&[0.0, 0.5], &[0.0, 0.5]);
        let far = l.log(&[0.0, 0.5], &[0.01, 0.5]);
        assert!(near > far);
        assert!(l.log(&[0.0, 0.5], &[0.0, 0.51]) < near);
    }
}

//! Random draws as functions of a seed and a path, not of libtorch's global generator: the
//! RAA3C's glimpse locations and actions are the same whichever world of a batch, thread or
//! process draws them, and Python draws them the same way (`py/tests/raa3c_reference.py`).

/// The uniform in [0, 1) of the stream at `path` under `seed`: the top 24 bits of
/// [`seeding::derive_seed`]`(seed, path)`, times 2⁻²⁴ (every value exact in float32).
#[must_use]
pub fn uniform(seed: u64, path: &[u64]) -> f32 {
    (seeding::derive_seed(seed, path) >> 40) as f32 * (1.0 / (1u64 << 24) as f32)
}

/// The action whose interval of the cumulative distribution holds `u`·Σp: the first action
/// with p > 0 whose cumulative sum (in float64, in index order) exceeds it; the last with
/// p > 0 if rounding leaves none (and action 0 if every p is 0).
#[must_use]
pub fn sample_action(probabilities: &[f32], u: f32) -> usize {
    let total: f64 = probabilities.iter().fold(0.0, |sum, &p| sum + f64::from(p));
    let threshold = f64::from(u) * total;
    let mut cumulative = 0.0;
    let mut last = 0;
    for (a, &p) in probabilities.iter().enumerate() {
        if p <= 0.0 {
            continue;
        }
        cumulative += f64::from(p);
        last = a;
        if cumulative > threshold {
            return a;
        }
    }
    last
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn draws_follow_the_distribution() {
        let p = [0.0, 0.25, 0.0, 0.75];
        assert_eq!(sample_action(&p, 0.0), 1);
        assert_eq!(sample_action(&p, 0.2499), 1);
        assert_eq!(sample_action(&p, 0.25), 3);
        assert_eq!(sample_action(&p, 0.999_999_9), 3);
        assert_eq!(sample_action(&[0.0, 0.0], 0.5), 0);
        let u = uniform(7, &[1, 2, 3]);
        assert!((0.0..1.0).contains(&u));
        assert_eq!(u, uniform(7, &[1, 2, 3]));
        assert_ne!(u, uniform(7, &[1, 2, 4]));
    }
}

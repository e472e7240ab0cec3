//! Similarity of two tasks in sensor space: cosine (eq. 7.1) and Pearson correlation (eq. 7.2).

use std::fmt;
use std::str::FromStr;

use crate::error::Error;

/// How similar two sensor-space vectors are; larger is more similar, both lie in [−1, 1].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum Similarity {
    /// CosSim(u, v) = u·v / (‖u‖₂ ‖v‖₂) (eq. 7.1).
    Cosine,
    /// Corr(u, v): the cosine of the mean-centred vectors (eq. 7.2).
    Pearson,
}

impl Similarity {
    /// Both metrics.
    pub const ALL: [Similarity; 2] = [Similarity::Cosine, Similarity::Pearson];

    /// The command-line name: `cos` or `pearson`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Similarity::Cosine => "cos",
            Similarity::Pearson => "pearson",
        }
    }

    /// The similarity of `u` and `v`. A vector without direction (zero norm, or constant for
    /// Pearson) is similar to nothing: the result is 0, never NaN.
    pub fn between(self, u: &[f32], v: &[f32]) -> Result<f64, Error> {
        if u.len() != v.len() {
            return Err(Error::LengthMismatch {
                left: u.len(),
                right: v.len(),
            });
        }
        if u.iter().chain(v).any(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                what: "a compared vector",
            });
        }
        Ok(self.score(u, v))
    }

    /// [`Similarity::between`] for vectors already known to be finite and of equal length.
    pub(crate) fn score(self, u: &[f32], v: &[f32]) -> f64 {
        let (mu, mv) = match self {
            Similarity::Cosine => (0.0, 0.0),
            Similarity::Pearson => (mean(u), mean(v)),
        };
        centred_cosine(u, mu, v, mv)
    }
}

fn mean(x: &[f32]) -> f64 {
    if x.is_empty() {
        return 0.0;
    }
    x.iter().map(|&a| f64::from(a)).sum::<f64>() / x.len() as f64
}

/// (u − μu)·(v − μv) / (‖u − μu‖ ‖v − μv‖) in f64; 0 when either norm is 0.
fn centred_cosine(u: &[f32], mu: f64, v: &[f32], mv: f64) -> f64 {
    let (mut dot, mut uu, mut vv) = (0.0, 0.0, 0.0);
    for (&a, &b) in u.iter().zip(v) {
        let (a, b) = (f64::from(a) - mu, f64::from(b) - mv);
        dot += a * b;
        uu += a * a;
        vv += b * b;
    }
    let norm = (uu * vv).sqrt();
    if norm > 0.0 {
        (dot / norm).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

impl fmt::Display for Similarity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Similarity {
    type Err = Error;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "cos" | "cosine" => Ok(Similarity::Cosine),
            "pearson" => Ok(Similarity::Pearson),
            _ => Err(Error::UnknownName {
                what: "similarity metric",
                name: s.to_owned(),
                expected: "cos, pearson",
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cosine_matches_a_hand_computed_value() {
        // u·v = 4 + 10 + 18 = 32, ‖u‖ = √14, ‖v‖ = √77.
        let s = Similarity::Cosine
            .between(&[1.0, 2.0, 3.0], &[4.0, 5.0, 6.0])
            .unwrap();
        assert!((s - 32.0 / (14.0f64 * 77.0).sqrt()).abs() < 1e-12);
        let orthogonal = Similarity::Cosine
            .between(&[1.0, 0.0], &[0.0, 3.0])
            .unwrap();
        assert_eq!(orthogonal, 0.0);
        let opposite = Similarity::Cosine
            .between(&[1.0, 2.0], &[-2.0, -4.0])
            .unwrap();
        assert!((opposite + 1.0).abs() < 1e-12);
    }

    #[test]
    fn pearson_matches_a_hand_computed_value() {
        // Centred: u = (−1, 0, 1), v = (−1, −1, 2): dot 3, ‖u‖ = √2, ‖v‖ = √6.
        let s = Similarity::Pearson
            .between(&[1.0, 2.0, 3.0], &[1.0, 1.0, 4.0])
            .unwrap();
        assert!((s - 3.0 / 12.0f64.sqrt()).abs() < 1e-12);
        // Invariant to location and scale, unlike the cosine.
        let shifted = Similarity::Pearson
            .between(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0])
            .unwrap();
        assert!((shifted - 1.0).abs() < 1e-12);
        let cos = Similarity::Cosine
            .between(&[1.0, 2.0, 3.0], &[11.0, 12.0, 13.0])
            .unwrap();
        let corr = Similarity::Pearson
            .between(&[1.0, 2.0, 3.0], &[11.0, 12.0, 13.0])
            .unwrap();
        assert!(cos < 0.99 && (corr - 1.0).abs() < 1e-12);
    }

    #[test]
    fn degenerate_vectors_give_zero_and_bad_input_an_error() {
        assert_eq!(
            Similarity::Cosine
                .between(&[0.0, 0.0], &[1.0, 2.0])
                .unwrap(),
            0.0
        );
        assert_eq!(
            Similarity::Pearson
                .between(&[3.0, 3.0], &[1.0, 2.0])
                .unwrap(),
            0.0
        );
        assert_eq!(Similarity::Pearson.between(&[], &[]).unwrap(), 0.0);
        assert!(matches!(
            Similarity::Cosine.between(&[1.0], &[1.0, 2.0]),
            Err(Error::LengthMismatch { left: 1, right: 2 })
        ));
        assert!(
            Similarity::Pearson
                .between(&[f32::NAN, 1.0], &[1.0, 2.0])
                .is_err()
        );
    }

    #[test]
    fn names_round_trip() {
        for s in Similarity::ALL {
            assert_eq!(s.name().parse::<Similarity>().unwrap(), s);
        }
        assert!("euclid".parse::<Similarity>().is_err());
    }
}

//! Ranking named candidates (action sets) by the mean of repeated measurements.

use crate::Error;

/// One ranked candidate.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Ranked {
    /// The candidate's name.
    pub name: String,
    /// Rank by mean, 1 = highest; equal means keep their input order.
    pub rank: usize,
    /// Mean over the repeats.
    pub mean: f64,
    /// Standard error of the mean, `s / √n` with the sample standard deviation `s`;
    /// `None` for a single repeat.
    pub std_error: Option<f64>,
    /// Number of repeats.
    pub repeats: usize,
}

/// Ranks candidates given as `(name, values over repeats)` by their mean value; the result is
/// in rank order.
///
/// ```
/// use infotheory::rank;
///
/// let ranked = rank(&[("World", vec![1.0, 1.2]), ("Target-Tool-Goal", vec![2.0, 2.4])])?;
/// assert_eq!(ranked[0].name, "Target-Tool-Goal");
/// assert_eq!((ranked[0].rank, ranked[1].rank), (1, 2));
/// assert!((ranked[0].std_error.unwrap() - 0.2).abs() < 1e-12);
/// # Ok::<(), infotheory::Error>(())
/// ```
pub fn rank<S: AsRef<str>, V: AsRef<[f64]>>(candidates: &[(S, V)]) -> Result<Vec<Ranked>, Error> {
    if candidates.is_empty() {
        return Err(Error::Empty { what: "candidates" });
    }
    let mut ranked = Vec::with_capacity(candidates.len());
    for (name, values) in candidates {
        let values = values.as_ref();
        if values.is_empty() {
            return Err(Error::Empty { what: "values" });
        }
        if let Some(position) = values.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite {
                what: "values",
                position,
            });
        }
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std_error = (values.len() > 1).then(|| {
            let variance = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (variance / n).sqrt()
        });
        ranked.push(Ranked {
            name: name.as_ref().to_owned(),
            rank: 0,
            mean,
            std_error,
            repeats: values.len(),
        });
    }
    ranked.sort_by(|a, b| b.mean.total_cmp(&a.mean));
    for (i, r) in ranked.iter_mut().enumerate() {
        r.rank = i + 1;
    }
    Ok(ranked)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ties_keep_input_order_and_bad_values_are_rejected() {
        let ranked = rank(&[("a", [1.0]), ("b", [3.0]), ("c", [1.0])]).unwrap();
        let names: Vec<_> = ranked.iter().map(|r| (r.name.as_str(), r.rank)).collect();
        assert_eq!(names, [("b", 1), ("a", 2), ("c", 3)]);
        assert_eq!(ranked[0].std_error, None);
        assert!(matches!(
            rank(&[("a", [f64::NAN])]),
            Err(Error::NonFinite { .. })
        ));
        assert!(matches!(
            rank::<&str, [f64; 0]>(&[("a", [])]),
            Err(Error::Empty { .. })
        ));
    }
}

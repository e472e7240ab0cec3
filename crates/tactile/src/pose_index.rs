//! The nearest recorded pose of an object: how a pose the learner asks for becomes a recorded
//! glance when it trains on a dataset (§12.1.4).

use crate::error::{Error, Result};

/// φ's scale in the lookup's metric: poses are compared as (x, φ / 0.3π), both in [−1, 1].
const PHI_SCALE: f64 = 0.3 * std::f64::consts::PI;

/// For a query pose of an object, the recorded glance of that object whose pose is nearest in
/// Euclidean distance over the normalised pose (x, φ / 0.3π); ties go to the first recorded
/// glance. Glances are numbered in the order [`PoseIndex::new`] receives them.
///
/// An object recorded on a full grid (every x with every φ, as [`crate::Simulator::dataset`]
/// records) is looked up per axis, in logarithmic time whatever the grid's size; any other
/// object by comparing the query with each of its glances.
///
/// ```
/// use tactile::PoseIndex;
/// // Object 0 at x = −0.5 and x = 0.5, object 1 at the origin.
/// let index = PoseIndex::new(2, [(0, -0.5, 0.0), (1, 0.0, 0.0), (0, 0.5, 0.0)])?;
/// assert_eq!(index.nearest(0, 0.2, 0.3)?, 2);
/// assert_eq!(index.nearest(0, 0.0, 0.0)?, 0, "a tie goes to the first glance");
/// assert_eq!(index.nearest(1, 0.9, -0.9)?, 1);
/// # Ok::<(), tactile::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct PoseIndex {
    objects: Vec<Recorded>,
}

/// One object's glances.
#[derive(Clone, Debug, Default)]
struct Recorded {
    /// Glance numbers, ascending.
    rows: Vec<usize>,
    /// Their normalised poses.
    poses: Vec<[f64; 2]>,
    /// The poses as a full grid, if they are one.
    grid: Option<PoseGrid>,
}

/// One object's glances on a full grid: the nearest pose is the nearest value on each axis,
/// among the two values that bracket the query's coordinate.
#[derive(Clone, Debug)]
struct PoseGrid {
    /// The distinct normalised x, ascending.
    xs: Vec<f64>,
    /// The distinct normalised φ, ascending.
    phis: Vec<f64>,
    /// The glance at `(xs[i], phis[j])`, at `i * phis.len() + j`.
    rows: Vec<usize>,
}

impl PoseIndex {
    /// Indexes the glances `(object, x, phi)`, `object` below `objects`; glance `k` is the
    /// `k`-th item. Fails with [`Error::ObjectIndex`] for an object past `objects` and
    /// [`Error::PoseOutOfRange`] for a pose that is not finite.
    pub fn new(
        objects: usize,
        glances: impl IntoIterator<Item = (usize, f64, f64)>,
    ) -> Result<Self> {
        let mut recorded = vec![Recorded::default(); objects];
        for (row, (object, x, phi)) in glances.into_iter().enumerate() {
            let slot = recorded.get_mut(object).ok_or(Error::ObjectIndex {
                index: object,
                count: objects,
            })?;
            slot.rows.push(row);
            slot.poses.push(normalised(x, phi)?);
        }
        for r in &mut recorded {
            r.grid = PoseGrid::of(&r.poses, &r.rows);
        }
        Ok(Self { objects: recorded })
    }

    /// The glance of `object` recorded nearest to `(x, phi)`. Fails with
    /// [`Error::ObjectIndex`] for an object past the indexed ones, [`Error::NoGlances`] for
    /// one without glances and [`Error::PoseOutOfRange`] for a pose that is not finite.
    pub fn nearest(&self, object: usize, x: f64, phi: f64) -> Result<usize> {
        let recorded = self.objects.get(object).ok_or(Error::ObjectIndex {
            index: object,
            count: self.objects.len(),
        })?;
        if recorded.rows.is_empty() {
            return Err(Error::NoGlances { object });
        }
        let query = normalised(x, phi)?;
        if let Some(grid) = &recorded.grid {
            return Ok(grid.nearest(query));
        }
        let mut best = (f64::INFINITY, recorded.rows[0]);
        for (&row, pose) in recorded.rows.iter().zip(&recorded.poses) {
            let d = squared_distance(query, *pose);
            if d < best.0 {
                best = (d, row);
            }
        }
        Ok(best.1)
    }
}

/// `(x, phi / 0.3π)`, or [`Error::PoseOutOfRange`] if either is not finite.
fn normalised(x: f64, phi: f64) -> Result<[f64; 2]> {
    for (what, v) in [("x", x), ("phi", phi)] {
        if !v.is_finite() {
            return Err(Error::PoseOutOfRange {
                what,
                value: v as f32,
                min: f32::NEG_INFINITY,
                max: f32::INFINITY,
            });
        }
    }
    Ok([x, phi / PHI_SCALE])
}

fn squared_distance(a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dphi) = (a[0] - b[0], a[1] - b[1]);
    dx * dx + dphi * dphi
}

/// The distinct values, ascending.
fn distinct(values: impl Iterator<Item = f64>) -> Vec<f64> {
    let mut v: Vec<f64> = values.collect();
    v.sort_by(f64::total_cmp);
    v.dedup();
    v
}

impl PoseGrid {
    /// The grid of `poses` (glances `rows`), or `None` if they are fewer than two or not
    /// every x with every φ exactly once.
    fn of(poses: &[[f64; 2]], rows: &[usize]) -> Option<Self> {
        let xs = distinct(poses.iter().map(|p| p[0]));
        let phis = distinct(poses.iter().map(|p| p[1]));
        if rows.len() < 2 || xs.len() * phis.len() != rows.len() {
            return None;
        }
        let mut table = vec![None; rows.len()];
        for (pose, &row) in poses.iter().zip(rows) {
            let cell = &mut table[position(&xs, pose[0]) * phis.len() + position(&phis, pose[1])];
            if cell.replace(row).is_some() {
                return None;
            }
        }
        let rows = table.into_iter().collect::<Option<Vec<_>>>()?;
        Some(Self { xs, phis, rows })
    }

    /// The glance nearest to the normalised `query`; ties to the smaller glance number.
    fn nearest(&self, query: [f64; 2]) -> usize {
        let mut best = (f64::INFINITY, usize::MAX);
        for i in bracket(&self.xs, query[0]) {
            for j in bracket(&self.phis, query[1]) {
                let d = squared_distance(query, [self.xs[i], self.phis[j]]);
                let row = self.rows[i * self.phis.len() + j];
                if d < best.0 || (d == best.0 && row < best.1) {
                    best = (d, row);
                }
            }
        }
        best.1
    }
}

/// Index of the first of the ascending `values` that is not below `v`.
fn position(values: &[f64], v: f64) -> usize {
    values.partition_point(|&w| w < v)
}

/// Indices of the ascending `values` just below and just above `q` (clamped to the ends).
fn bracket(values: &[f64], q: f64) -> [usize; 2] {
    let above = position(values, q).min(values.len() - 1);
    [above.saturating_sub(1), above]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Glances `(object, x, phi)` in the normalised pose, φ scaled back.
    fn glances(poses: &[(usize, f64, f64)]) -> Vec<(usize, f64, f64)> {
        poses
            .iter()
            .map(|&(o, x, v)| (o, x, v * PHI_SCALE))
            .collect()
    }

    /// The nearest glance by comparing with every one of the object.
    fn exhaustive(all: &[(usize, f64, f64)], object: usize, x: f64, phi: f64) -> usize {
        let q = normalised(x, phi).unwrap();
        let mut best = (f64::INFINITY, 0);
        for (row, &(o, px, pphi)) in all.iter().enumerate() {
            let d = squared_distance(q, normalised(px, pphi).unwrap());
            if o == object && d < best.0 {
                best = (d, row);
            }
        }
        best.1
    }

    #[test]
    fn grid_and_scattered_lookups_agree_with_the_exhaustive_search() {
        // Object 0 on a shuffled 7 × 5 grid, object 1 on scattered poses.
        let mut all = Vec::new();
        for k in 0..35 {
            let k = (k * 13) % 35;
            all.push((0, -1.0 + (k / 5) as f64 / 3.0, -1.0 + (k % 5) as f64 / 2.0));
        }
        for k in 0..20 {
            let t = f64::from(k) * 0.618_034;
            all.push((1, 2.0 * t.fract() - 1.0, 2.0 * (t * 1.7).fract() - 1.0));
        }
        let all = glances(&all);
        let index = PoseIndex::new(2, all.iter().copied()).unwrap();
        assert!(index.objects[0].grid.is_some() && index.objects[1].grid.is_none());
        for k in 0..500 {
            let t = f64::from(k) * 0.754_877;
            let (x, phi) = (
                2.4 * t.fract() - 1.2,
                (2.4 * (t * 1.3).fract() - 1.2) * PHI_SCALE,
            );
            for object in 0..2 {
                let found = index.nearest(object, x, phi).unwrap();
                assert_eq!(
                    found,
                    exhaustive(&all, object, x, phi),
                    "{object} ({x}, {phi})"
                );
            }
        }
    }

    #[test]
    fn halfway_between_grid_poses_the_first_glance_wins() {
        // A 2 × 2 grid recorded in reverse: glance 3 is (−1, −1), glance 1 is (1, −1).
        let all = glances(&[
            (0, 1.0, 1.0),
            (0, 1.0, -1.0),
            (0, -1.0, 1.0),
            (0, -1.0, -1.0),
        ]);
        let index = PoseIndex::new(1, all).unwrap();
        assert!(index.objects[0].grid.is_some());
        assert_eq!(index.nearest(0, 0.0, -PHI_SCALE).unwrap(), 1);
        assert_eq!(index.nearest(0, 0.0, 0.0).unwrap(), 0);
        assert_eq!(
            index.nearest(0, -5.0, -5.0).unwrap(),
            3,
            "outside, the nearest corner"
        );
    }

    #[test]
    fn duplicate_poses_are_no_grid_and_the_first_wins() {
        let all = glances(&[(0, 0.0, 0.0), (0, 1.0, 0.0), (0, 0.0, 0.0), (0, 1.0, 1.0)]);
        let index = PoseIndex::new(1, all).unwrap();
        assert!(index.objects[0].grid.is_none());
        assert_eq!(index.nearest(0, 0.1, 0.0).unwrap(), 0);
    }

    #[test]
    fn bad_objects_and_poses_are_errors() {
        let index = PoseIndex::new(3, [(0, 0.0, 0.0), (2, 0.5, 0.0)]).unwrap();
        assert_eq!(
            index.nearest(3, 0.0, 0.0),
            Err(Error::ObjectIndex { index: 3, count: 3 })
        );
        assert_eq!(
            index.nearest(1, 0.0, 0.0),
            Err(Error::NoGlances { object: 1 })
        );
        assert!(matches!(
            index.nearest(0, f64::NAN, 0.0),
            Err(Error::PoseOutOfRange { what: "x", .. })
        ));
        assert!(matches!(
            PoseIndex::new(2, [(2, 0.0, 0.0)]),
            Err(Error::ObjectIndex { index: 2, count: 2 })
        ));
        assert!(matches!(
            PoseIndex::new(1, [(0, 0.0, f64::INFINITY)]),
            Err(Error::PoseOutOfRange { what: "phi", .. })
        ));
    }
}

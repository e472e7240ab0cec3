//! Exact nearest-centroid (Voronoi cell) assignment with triangle-inequality pruning.

use rayon::prelude::*;

use crate::Error;
use crate::distance::{
    argmin, dist2, dist2_to_rows, distance_key, margin, nearest_two, transpose, transpose_padded,
};
use crate::error::{check_finite, check_rows};

/// Points per parallel work item of [`Voronoi::assign`] and [`Voronoi::assign_walk`].
const CHUNK: usize = 4096;

/// Longest neighbour list kept per centroid; a search that runs past it falls back to a scan of
/// all centroids, so the cap bounds memory (`k × 512` entries) without costing exactness.
const MAX_NEIGHBOURS: usize = 512;

/// How many nearest neighbours of the current cell the greedy descent inspects per step.
const DESCENT: usize = 8;

/// A Voronoi tessellation given by its centroids; assigns points to the cell of their nearest
/// centroid.
///
/// Every query returns exactly the brute-force answer: the lowest index among the centroids at
/// the smallest computed squared distance. Hints only make it faster. A query starts at a hint
/// cell `h`, walks greedily to closer neighbouring centroids, then scans `h`'s neighbours in
/// order of centroid distance and stops once `‖c_h − c_j‖ > d(x, c_h) + d(x, c_best)`, beyond
/// which no centroid can be closer (triangle inequality, with a rounding margin).
///
/// ```
/// use infotheory::Voronoi;
///
/// let cells = Voronoi::new(vec![0.0, 0.0, 10.0, 0.0, 0.0, 10.0], 2)?;
/// assert_eq!(cells.nearest(&[9.0, 1.0], None)?, 1);
/// assert_eq!(cells.assign(&[0.5, 0.5, 1.0, 8.0])?, vec![0, 2]);
/// # Ok::<(), infotheory::Error>(())
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct Voronoi {
    centroids: Vec<f32>,
    dim: usize,
    /// Per centroid, its nearest other centroids in increasing distance (`list_len` each).
    neighbours: Vec<u32>,
    /// The matching centroid–centroid distances.
    neighbour_distance: Vec<f32>,
    list_len: usize,
    /// Dimension-major copy of all centroids, padded for the fallback scan.
    padded: Vec<f32>,
    /// A few well-spread centroids; the nearest of them is the default hint.
    pivots: Vec<u32>,
    pivots_transposed: Vec<f32>,
}

impl Voronoi {
    /// Builds the assigner from row-major centroids (`k × dim`, finite).
    pub fn new(centroids: Vec<f32>, dim: usize) -> Result<Self, Error> {
        let k = check_rows(&centroids, dim, "centroids")?;
        if k > u32::MAX as usize {
            return Err(Error::InvalidConfig {
                what: "centroids",
                reason: "more than u32::MAX centroids",
            });
        }
        Ok(Self::from_valid(centroids, dim))
    }

    /// Builds the assigner from centroids already known to be valid.
    pub(crate) fn from_valid(centroids: Vec<f32>, dim: usize) -> Self {
        let k = centroids.len() / dim;
        let padded = transpose_padded(&centroids, dim);
        let list_len = (k - 1).min(MAX_NEIGHBOURS);
        let lists: Vec<(Vec<u32>, Vec<f32>)> = centroids
            .par_chunks(dim)
            .enumerate()
            .map(|(h, c)| {
                let mut d2 = vec![0.0f32; padded.len() / dim];
                dist2_to_rows(c, &padded, &mut d2);
                let mut order: Vec<(f32, u32)> = d2[..k]
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != h)
                    .map(|(j, &v)| (v.sqrt(), j as u32))
                    .collect();
                if order.len() > list_len {
                    order.select_nth_unstable_by_key(list_len, distance_key);
                    order.truncate(list_len);
                }
                order.sort_unstable_by_key(distance_key);
                order.into_iter().map(|(d, j)| (j, d)).unzip()
            })
            .collect();
        let mut neighbours = Vec::with_capacity(k * list_len);
        let mut neighbour_distance = Vec::with_capacity(k * list_len);
        for (idx, dist) in lists {
            neighbours.extend(idx);
            neighbour_distance.extend(dist);
        }
        let pivots = spread_pivots(&centroids, dim, (k as f64).sqrt().ceil() as usize);
        let pivot_rows: Vec<f32> = pivots
            .iter()
            .flat_map(|&p| {
                centroids[p as usize * dim..(p as usize + 1) * dim]
                    .iter()
                    .copied()
            })
            .collect();
        Self {
            pivots_transposed: transpose(&pivot_rows, dim),
            centroids,
            dim,
            neighbours,
            neighbour_distance,
            list_len,
            padded,
            pivots,
        }
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.centroids.len() / self.dim
    }

    /// Always `false`: a tessellation has at least one cell.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// Dimension of the points.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Centroids, row-major `len() × dim`.
    pub fn centroids(&self) -> &[f32] {
        &self.centroids
    }

    /// Cell of `x`. `hint` is a cell believed to be at or near the answer (for instance the
    /// previous state's cell on a trajectory); it only affects speed. A hint outside
    /// `0..len()` is an error.
    pub fn nearest(&self, x: &[f32], hint: Option<u32>) -> Result<u32, Error> {
        if x.len() != self.dim {
            return Err(Error::LengthMismatch {
                what: "x",
                expected: self.dim,
                found: x.len(),
            });
        }
        check_finite(x, "x")?;
        let start = match hint {
            Some(h) if h as usize >= self.len() => {
                return Err(Error::IndexOutOfRange {
                    what: "hint",
                    position: 0,
                    value: u64::from(h),
                    bound: self.len() as u64,
                });
            }
            Some(h) => h,
            None => self.pivot_hint(x),
        };
        Ok(self.nearest_from(x, start))
    }

    /// Cell of each row of `points` (`n × dim`), in parallel, hinted by the nearest pivot.
    pub fn assign(&self, points: &[f32]) -> Result<Vec<u32>, Error> {
        check_rows(points, self.dim, "points")?;
        Ok(self.assign_valid(points))
    }

    /// [`Voronoi::assign`] of points already known to be valid.
    pub(crate) fn assign_valid(&self, points: &[f32]) -> Vec<u32> {
        points
            .par_chunks(CHUNK * self.dim)
            .flat_map_iter(|chunk| {
                chunk
                    .chunks_exact(self.dim)
                    .map(|x| self.nearest_from(x, self.pivot_hint(x)))
            })
            .collect()
    }

    /// Cell of each row of `points`, hinting each point with the previous point's cell: much
    /// faster than [`Voronoi::assign`] for trajectories, whose consecutive states usually lie
    /// in the same or a neighbouring cell. Same result as [`Voronoi::assign`].
    pub fn assign_walk(&self, points: &[f32]) -> Result<Vec<u32>, Error> {
        check_rows(points, self.dim, "points")?;
        Ok(points
            .par_chunks(CHUNK * self.dim)
            .flat_map_iter(|chunk| {
                let mut previous = None;
                chunk.chunks_exact(self.dim).map(move |x| {
                    let start = previous.unwrap_or_else(|| self.pivot_hint(x));
                    let cell = self.nearest_from(x, start);
                    previous = Some(cell);
                    cell
                })
            })
            .collect())
    }

    fn row(&self, j: usize) -> &[f32] {
        &self.centroids[j * self.dim..(j + 1) * self.dim]
    }

    /// The nearest pivot to `x`.
    fn pivot_hint(&self, x: &[f32]) -> u32 {
        let mut d2 = [0.0f32; 64];
        let d2 = &mut d2[..self.pivots.len()];
        dist2_to_rows(x, &self.pivots_transposed, d2);
        self.pivots[argmin(d2).0]
    }

    /// The exact nearest centroid, searched from `start`.
    fn nearest_from(&self, x: &[f32], start: u32) -> u32 {
        let m = margin(self.dim);
        let mut h = start as usize;
        let mut h_d2 = dist2(x, self.row(h));
        // Greedy descent: move to the closest of the current cell's nearest neighbours while
        // that is closer to x.
        loop {
            let list = &self.neighbours[h * self.list_len..][..self.list_len.min(DESCENT)];
            let (mut next, mut next_d2) = (h, h_d2);
            for &j in list {
                let d2 = dist2(x, self.row(j as usize));
                if d2 < next_d2 {
                    next = j as usize;
                    next_d2 = d2;
                }
            }
            if next == h {
                break;
            }
            h = next;
            h_d2 = next_d2;
        }
        // Exact scan of h's neighbours by increasing centroid distance.
        let h_d = h_d2.sqrt();
        let (mut best, mut best_d2) = (h, h_d2);
        let mut reach = 2.0 * h_d * m;
        let list = &self.neighbours[h * self.list_len..(h + 1) * self.list_len];
        let between = &self.neighbour_distance[h * self.list_len..(h + 1) * self.list_len];
        for (&j, &cc) in list.iter().zip(between) {
            if cc > reach {
                return best as u32;
            }
            let j = j as usize;
            let d2 = dist2(x, self.row(j));
            if d2 < best_d2 || (d2 == best_d2 && j < best) {
                best = j;
                best_d2 = d2;
                reach = (h_d + best_d2.sqrt()) * m;
            }
        }
        if self.list_len + 1 == self.len() {
            return best as u32;
        }
        // The capped list ran out before the bound closed: scan everything.
        nearest_two(x, &self.padded).0 as u32
    }
}

/// `count` centroids spread by farthest-point traversal from centroid 0 (at most 64).
fn spread_pivots(centroids: &[f32], dim: usize, count: usize) -> Vec<u32> {
    let k = centroids.len() / dim;
    let count = count.clamp(1, 64).min(k);
    let mut pivots = vec![0u32];
    let mut closest: Vec<f32> = centroids
        .chunks_exact(dim)
        .map(|c| dist2(c, &centroids[..dim]))
        .collect();
    while pivots.len() < count {
        let (far, _) =
            closest.iter().enumerate().fold(
                (0, -1.0f32),
                |acc, (j, &v)| if v > acc.1 { (j, v) } else { acc },
            );
        pivots.push(far as u32);
        let c = &centroids[far * dim..(far + 1) * dim];
        for (o, row) in closest.iter_mut().zip(centroids.chunks_exact(dim)) {
            *o = o.min(dist2(row, c));
        }
    }
    pivots
}

//! K-Means: greedy k-means++ seeding and Lloyd's iterations, accelerated with Hamerly's bounds.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::Error;
use crate::distance::{
    dist2, dist2_f64, dist2_to_rows, distance_key, margin, nearest_two, transpose, transpose_padded,
};
use crate::error::check_rows;
use crate::voronoi::Voronoi;

/// Points per parallel work item. Fixed, so that every floating-point reduction runs in the
/// same order whatever the number of threads.
const CHUNK: usize = 1024;

/// Parameters of [`kmeans`] and [`kmeans_from_centroids`].
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct KMeansConfig {
    /// Number of clusters K (Voronoi cells).
    pub k: usize,
    /// Upper limit on the number of centroid updates (Lloyd iterations).
    pub max_iterations: usize,
    /// Stop once the total squared centroid shift `Σ_k ‖c_k' − c_k‖²` of an update is at most
    /// `tolerance` times the mean per-dimension variance of the data (scikit-learn's rule, so
    /// the two can be compared like for like). `0` runs until no assignment changes.
    pub tolerance: f64,
    /// Seed of the k-means++ initialisation, the only randomness.
    pub seed: u64,
}

impl Default for KMeansConfig {
    fn default() -> Self {
        Self {
            // The coarser of the two tessellations of §9.1 (the other has 1000 cells).
            k: 100,
            // scikit-learn's default; with the default tolerance it is rarely reached.
            max_iterations: 300,
            // scikit-learn's default relative tolerance.
            tolerance: 1e-4,
            // Any fixed value: results are reproducible by default.
            seed: 0,
        }
    }
}

/// A fitted clustering: centroids, the final assignment and the inertia of every iteration.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct KMeans {
    centroids: Vec<f32>,
    dim: usize,
    labels: Vec<u32>,
    inertia_history: Vec<f64>,
    iterations: usize,
    converged: bool,
}

impl KMeans {
    /// Centroids, row-major `k × dim`.
    pub fn centroids(&self) -> &[f32] {
        &self.centroids
    }

    /// Dimension of the points.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Number of clusters.
    pub fn k(&self) -> usize {
        self.centroids.len() / self.dim
    }

    /// Cluster of each input point: its nearest final centroid (lowest index on ties).
    pub fn labels(&self) -> &[u32] {
        &self.labels
    }

    /// Number of centroid updates performed.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// Whether the tolerance (or an unchanged assignment) stopped the iterations before
    /// `max_iterations`.
    pub fn converged(&self) -> bool {
        self.converged
    }

    /// Entry `t` is the inertia `Σ_i ‖x_i − c_{a(i)}‖²` of the centroids after `t` updates,
    /// each point assigned to its nearest centroid; `iterations() + 1` entries, never
    /// increasing (Lloyd's algorithm is a descent method).
    pub fn inertia_history(&self) -> &[f64] {
        &self.inertia_history
    }

    /// Inertia of the final centroids and labels.
    pub fn inertia(&self) -> f64 {
        self.inertia_history.last().copied().unwrap_or(0.0)
    }

    /// The nearest-centroid assigner of these centroids.
    pub fn voronoi(&self) -> Voronoi {
        Voronoi::from_valid(self.centroids.clone(), self.dim)
    }
}

/// Clusters row-major `points` (`n × dim`) into `config.k` clusters: k-means++ seeding, then
/// Lloyd's iterations.
///
/// ```
/// use infotheory::{KMeansConfig, kmeans};
///
/// let points = [0.0f32, 0.0, 0.1, 0.0, 10.0, 10.0, 10.0, 10.1];
/// let config = KMeansConfig { k: 2, ..KMeansConfig::default() };
/// let fit = kmeans(&points, 2, &config)?;
/// assert_eq!(fit.labels()[0], fit.labels()[1]);
/// assert_ne!(fit.labels()[0], fit.labels()[2]);
/// assert!(fit.inertia() < 0.02);
/// # Ok::<(), infotheory::Error>(())
/// ```
pub fn kmeans(points: &[f32], dim: usize, config: &KMeansConfig) -> Result<KMeans, Error> {
    let n = check_rows(points, dim, "points")?;
    check_config(config, n)?;
    let centroids = kmeans_plus_plus(points, dim, config.k, config.seed);
    Ok(lloyd(points, dim, centroids, config))
}

/// Runs Lloyd's iterations from given initial centroids (row-major `config.k × dim`);
/// `config.seed` is not used.
pub fn kmeans_from_centroids(
    points: &[f32],
    dim: usize,
    centroids: Vec<f32>,
    config: &KMeansConfig,
) -> Result<KMeans, Error> {
    let n = check_rows(points, dim, "points")?;
    check_config(config, n)?;
    if centroids.len() != config.k * dim {
        return Err(Error::LengthMismatch {
            what: "centroids",
            expected: config.k * dim,
            found: centroids.len(),
        });
    }
    check_rows(&centroids, dim, "centroids")?;
    Ok(lloyd(points, dim, centroids, config))
}

fn check_config(config: &KMeansConfig, n: usize) -> Result<(), Error> {
    if config.k == 0 {
        return Err(Error::Zero { what: "k" });
    }
    if config.k > n {
        return Err(Error::TooManyClusters { k: config.k, n });
    }
    if n > u32::MAX as usize {
        return Err(Error::InvalidConfig {
            what: "points",
            reason: "more than u32::MAX points",
        });
    }
    if !(config.tolerance >= 0.0 && config.tolerance.is_finite()) {
        return Err(Error::InvalidConfig {
            what: "tolerance",
            reason: "must be finite and non-negative",
        });
    }
    Ok(())
}

/// Greedy k-means++ (Arthur & Vassilvitskii; the greedy variant of scikit-learn): each new
/// centre is the best, by resulting potential, of `2 + ⌊ln k⌋` candidates drawn with
/// probability proportional to the squared distance to the nearest chosen centre.
fn kmeans_plus_plus(points: &[f32], dim: usize, k: usize, seed: u64) -> Vec<f32> {
    let n = points.len() / dim;
    let blocks = chunked_transpose(points, dim);
    let trials = 2 + (k as f64).ln() as usize;
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let row = |i: usize| &points[i * dim..(i + 1) * dim];
    let first = rng.random_range(0..n);
    let mut centroids = row(first).to_vec();
    // Squared distance of every point to its nearest chosen centre.
    let mut closest = vec![f32::INFINITY; n];
    let mut chunk_sums = update_closest(&blocks, dim, row(first), &mut closest);
    let mut candidates = Vec::with_capacity(trials);
    for _ in 1..k {
        let total: f64 = chunk_sums.iter().sum();
        candidates.clear();
        for _ in 0..trials {
            candidates.push(if total > 0.0 {
                sample_index(&closest, &chunk_sums, rng.random::<f64>() * total)
            } else {
                // Every point coincides with a centre: any choice is as good.
                rng.random_range(0..n)
            });
        }
        let potentials = candidate_potentials(points, &blocks, dim, &closest, &candidates);
        let best = (0..trials).fold(0, |b, t| if potentials[t] < potentials[b] { t } else { b });
        centroids.extend_from_slice(row(candidates[best]));
        chunk_sums = update_closest(&blocks, dim, row(candidates[best]), &mut closest);
    }
    centroids
}

/// The points regrouped into consecutive [`CHUNK`]-point blocks, each dimension-major, so the
/// one-to-many kernel runs over a chunk of points.
fn chunked_transpose(points: &[f32], dim: usize) -> Vec<f32> {
    points
        .par_chunks(CHUNK * dim)
        .flat_map_iter(|chunk| transpose(chunk, dim))
        .collect()
}

/// Lowers `closest[i]` to the squared distance between point `i` and `centre`; returns the sum
/// of `closest` over each chunk, in order.
fn update_closest(blocks: &[f32], dim: usize, centre: &[f32], closest: &mut [f32]) -> Vec<f64> {
    closest
        .par_chunks_mut(CHUNK)
        .zip(blocks.par_chunks(CHUNK * dim))
        .map(|(out, block)| {
            let mut d2 = vec![0.0f32; out.len()];
            dist2_to_rows(centre, block, &mut d2);
            let mut sum = 0.0f64;
            for (o, d) in out.iter_mut().zip(d2) {
                *o = o.min(d);
                sum += f64::from(*o);
            }
            sum
        })
        .collect()
}

/// The first index whose running sum of `closest` exceeds `target`.
fn sample_index(closest: &[f32], chunk_sums: &[f64], target: f64) -> usize {
    let mut acc = 0.0;
    for (c, &s) in chunk_sums.iter().enumerate() {
        if acc + s > target {
            for (i, &v) in closest[c * CHUNK..].iter().take(CHUNK).enumerate() {
                acc += f64::from(v);
                if acc > target {
                    return c * CHUNK + i;
                }
            }
        }
        acc += s;
    }
    // Rounding left `target` at the very end: take the last point with positive weight.
    closest.iter().rposition(|&v| v > 0.0).unwrap_or(0)
}

/// Potential `Σ_i min(closest_i, ‖x_i − candidate‖²)` of each candidate centre.
fn candidate_potentials(
    points: &[f32],
    blocks: &[f32],
    dim: usize,
    closest: &[f32],
    candidates: &[usize],
) -> Vec<f64> {
    let partial: Vec<Vec<f64>> = closest
        .par_chunks(CHUNK)
        .zip(blocks.par_chunks(CHUNK * dim))
        .map(|(chunk, block)| {
            let mut d2 = vec![0.0f32; chunk.len()];
            candidates
                .iter()
                .map(|&cand| {
                    dist2_to_rows(&points[cand * dim..(cand + 1) * dim], block, &mut d2);
                    chunk
                        .iter()
                        .zip(&d2)
                        .map(|(&a, &b)| f64::from(a.min(b)))
                        .sum::<f64>()
                })
                .collect()
        })
        .collect();
    (0..candidates.len())
        .map(|t| partial.iter().map(|p| p[t]).sum())
        .collect()
}

/// Per-point state of Hamerly's algorithm: an upper bound on the distance to the assigned
/// centroid and a lower bound on the distance to every other centroid.
struct Bounds {
    upper: Vec<f32>,
    lower: Vec<f32>,
}

/// Radius of a rebuilt neighbour list relative to the reach needed now: the extra keeps the
/// list complete while the centroids go on moving a little.
const SLACK: f32 = 1.25;

/// Per-centroid lists of nearby centroids with their current distances, sorted; kept across
/// iterations.
///
/// With k ≈ n / 50, recomputing all k² centroid distances and lists every iteration cost more
/// than the point searches. A list (a row) instead holds the centroids that were within some
/// radius of its centroid in the iteration that built it (its snapshot); any other centroid is
/// still at least `beyond − moved(a) − max moved` away, `moved` being the distance travelled
/// since the snapshot. Each iteration recomputes only the distances within rows where a
/// centroid moved (late in a run few do), and rebuilds from all k centroids only the rows whose
/// bound no longer covers the reach a search needs.
struct Neighbours {
    snapshots: Vec<Snapshot>,
    rows: Vec<Row>,
}

/// Centroids of an earlier iteration and how far each has moved since (inflated).
struct Snapshot {
    centroids: Vec<f32>,
    moved: Vec<f32>,
    max_moved: f32,
}

/// The neighbour list of one centroid.
struct Row {
    snapshot: usize,
    /// `(current distance, centroid)` pairs by increasing distance.
    entries: Vec<(f32, u32)>,
    /// Smallest distance, on the snapshot, to a centroid not in `entries`.
    beyond: f32,
    /// The snapshot distance up to which `entries` holds every centroid.
    radius: f32,
}

impl Neighbours {
    /// Empty rows on `centroids`: the first [`Neighbours::refresh`] builds those it needs.
    fn new(centroids: &[f32], dim: usize) -> Self {
        let k = centroids.len() / dim;
        Self {
            snapshots: vec![Snapshot {
                centroids: centroids.to_vec(),
                moved: vec![0.0; k],
                max_moved: 0.0,
            }],
            rows: (0..k)
                .map(|_| Row {
                    snapshot: 0,
                    entries: Vec::new(),
                    beyond: 0.0,
                    radius: 0.0,
                })
                .collect(),
        }
    }

    /// Lower bound (deflated) on the current distance from centroid `a` to every centroid not
    /// in its row.
    fn outside(&self, a: usize, m: f32) -> f32 {
        let row = &self.rows[a];
        let snapshot = &self.snapshots[row.snapshot];
        (row.beyond / m - snapshot.moved[a] - snapshot.max_moved) / m
    }

    /// Moves to `centroids`, each of which moved by `drift` since the last call.
    fn advance(&mut self, centroids: &[f32], dim: usize, drift: &[f32]) {
        let m = margin(dim);
        for s in &mut self.snapshots {
            let then = s.centroids.chunks_exact(dim);
            for (((moved, then), now), &d) in s
                .moved
                .iter_mut()
                .zip(then)
                .zip(centroids.chunks_exact(dim))
                .zip(drift)
            {
                if d > 0.0 {
                    *moved = dist2(then, now).sqrt() * m;
                }
            }
            s.max_moved = s.moved.iter().fold(0.0f32, |acc, &v| acc.max(v));
        }
        let row = |j: usize| &centroids[j * dim..(j + 1) * dim];
        self.rows.par_iter_mut().enumerate().for_each(|(a, r)| {
            let mut moved = false;
            for e in &mut r.entries {
                if drift[a] > 0.0 || drift[e.1 as usize] > 0.0 {
                    e.0 = dist2(row(a), row(e.1 as usize)).sqrt();
                    moved = true;
                }
            }
            if moved {
                // Still nearly sorted: the stable sort's run detection makes this cheap.
                r.entries.sort_by_key(distance_key);
            }
        });
    }

    /// Half the distance from each centroid to its nearest other, deflated (Hamerly's s).
    fn half_gaps(&self, m: f32) -> Vec<f32> {
        (0..self.rows.len())
            .map(|a| {
                let nearest = self.rows[a]
                    .entries
                    .first()
                    .map_or(f32::INFINITY, |e| e.0 / m);
                0.5 * nearest.min(self.outside(a, m))
            })
            .collect()
    }

    /// Rebuilds from all `centroids` (`padded`: their [`transpose_padded`] copy) every row
    /// that may miss a centroid within `need[a]` of centroid `a`; drops the snapshots no row
    /// uses any more.
    fn refresh(&mut self, centroids: &[f32], padded: &[f32], dim: usize, need: &[f32]) {
        let m = margin(dim);
        let k = need.len();
        let current = self.snapshots.len();
        let rebuilt: Vec<Option<Row>> = (0..k)
            .into_par_iter()
            .map(|a| {
                // Rebuild a row that may miss a centroid within need, or that is much longer
                // than it needs to be (need shrinks as the clusters tighten).
                if self.outside(a, m) >= need[a] && self.rows[a].radius <= SLACK * SLACK * need[a] {
                    return None;
                }
                // beyond > SLACK · need makes the new row cover need: SLACK exceeds m².
                let radius = SLACK * need[a];
                let mut d2 = vec![0.0f32; padded.len() / dim];
                dist2_to_rows(&centroids[a * dim..(a + 1) * dim], padded, &mut d2);
                let mut beyond = f32::INFINITY;
                let mut entries = Vec::new();
                for (j, &v) in d2[..k].iter().enumerate() {
                    let d = v.sqrt();
                    if j == a {
                        continue;
                    } else if d <= radius {
                        entries.push((d, j as u32));
                    } else {
                        beyond = beyond.min(d);
                    }
                }
                entries.sort_unstable_by_key(distance_key);
                Some(Row {
                    snapshot: current,
                    entries,
                    beyond,
                    radius,
                })
            })
            .collect();
        if rebuilt.iter().all(Option::is_none) {
            return;
        }
        self.snapshots.push(Snapshot {
            centroids: centroids.to_vec(),
            moved: vec![0.0; k],
            max_moved: 0.0,
        });
        for (row, new) in self.rows.iter_mut().zip(rebuilt) {
            if let Some(new) = new {
                *row = new;
            }
        }
        let mut used = vec![false; self.snapshots.len()];
        for row in &self.rows {
            used[row.snapshot] = true;
        }
        let renumber: Vec<usize> = used
            .iter()
            .scan(0, |next, &u| {
                let s = *next;
                *next += usize::from(u);
                Some(s)
            })
            .collect();
        let mut s = 0;
        self.snapshots.retain(|_| {
            s += 1;
            used[s - 1]
        });
        for row in &mut self.rows {
            row.snapshot = renumber[row.snapshot];
        }
    }
}

/// Lloyd's algorithm from `centroids`; inputs already validated.
fn lloyd(points: &[f32], dim: usize, mut centroids: Vec<f32>, config: &KMeansConfig) -> KMeans {
    let n = points.len() / dim;
    let k = config.k;
    let tolerance = config.tolerance * mean_variance(points, dim);
    let mut labels = vec![0u32; n];
    let mut bounds = Bounds {
        upper: vec![0.0; n],
        lower: vec![0.0; n],
    };
    assign_all(points, dim, &centroids, &mut labels, &mut bounds);
    let mut neighbours = Neighbours::new(&centroids, dim);
    let mut dist2s = vec![0.0f64; n];
    let mut inertia_history = Vec::new();
    let mut iterations = 0;
    let mut converged = false;
    loop {
        inertia_history.push(inertia(points, dim, &centroids, &labels, &mut dist2s));
        if converged || iterations == config.max_iterations {
            break;
        }
        relocate_empty(&mut labels, &mut bounds, &dist2s, k);
        let updated = means(points, dim, &labels, k);
        let drift: Vec<f32> = updated
            .par_chunks(dim)
            .zip(centroids.par_chunks(dim))
            .map(|(a, b)| dist2(a, b).sqrt() * margin(dim))
            .collect();
        let shift: f64 = updated
            .chunks_exact(dim)
            .zip(centroids.chunks_exact(dim))
            .map(|(a, b)| dist2_f64(a, b))
            .sum();
        centroids = updated;
        let changed = assign_bounded(
            points,
            dim,
            &centroids,
            &mut neighbours,
            &drift,
            &mut labels,
            &mut bounds,
        );
        iterations += 1;
        converged = changed == 0 || shift <= tolerance;
    }
    KMeans {
        centroids,
        dim,
        labels,
        inertia_history,
        iterations,
        converged,
    }
}

/// Mean over dimensions of the per-dimension variance of the points.
fn mean_variance(points: &[f32], dim: usize) -> f64 {
    let n = (points.len() / dim) as f64;
    let sums = |f: &(dyn Fn(f32) -> f64 + Sync)| -> Vec<f64> {
        let partial: Vec<Vec<f64>> = points
            .par_chunks(CHUNK * dim)
            .map(|chunk| {
                let mut s = vec![0.0; dim];
                for row in chunk.chunks_exact(dim) {
                    s.iter_mut().zip(row).for_each(|(s, &v)| *s += f(v));
                }
                s
            })
            .collect();
        (0..dim)
            .map(|d| partial.iter().map(|p| p[d]).sum())
            .collect()
    };
    let mean: Vec<f64> = sums(&f64::from).iter().map(|s| s / n).collect();
    let squares = sums(&|v| f64::from(v) * f64::from(v));
    squares
        .iter()
        .zip(&mean)
        .map(|(s, m)| (s / n - m * m).max(0.0))
        .sum::<f64>()
        / dim as f64
}

/// First assignment, by the pruned exact search of [`Voronoi`]: a brute-force scan of all k
/// centroids costs as much as several bounded iterations. Upper bounds are exact; the lower
/// bounds are left at zero, since the first bounded pass searches nearly every point anyway.
fn assign_all(
    points: &[f32],
    dim: usize,
    centroids: &[f32],
    labels: &mut [u32],
    bounds: &mut Bounds,
) {
    let m = margin(dim);
    labels.copy_from_slice(&Voronoi::from_valid(centroids.to_vec(), dim).assign_valid(points));
    points
        .par_chunks(CHUNK * dim)
        .zip(labels.par_chunks(CHUNK))
        .zip(bounds.upper.par_chunks_mut(CHUNK))
        .for_each(|((xs, labels), upper)| {
            for ((x, &l), u) in xs.chunks_exact(dim).zip(labels).zip(upper) {
                let l = l as usize;
                *u = dist2(x, &centroids[l * dim..(l + 1) * dim]).sqrt() * m;
            }
        });
    bounds.lower.fill(0.0);
}

/// Hamerly's assignment pass after the centroids moved by `drift` (inflated distances).
/// Returns how many labels changed. The result equals a brute-force nearest-centroid
/// assignment bit for bit: a point is skipped only when its bounds prove its centroid is the
/// strict nearest, and a search only leaves out centroids that the triangle inequality proves
/// farther, with the [`margin`] covering rounding.
fn assign_bounded(
    points: &[f32],
    dim: usize,
    centroids: &[f32],
    neighbours: &mut Neighbours,
    drift: &[f32],
    labels: &mut [u32],
    bounds: &mut Bounds,
) -> usize {
    let k = drift.len();
    let m = margin(dim);
    // Every other centroid moved by at most the largest drift, except that the centroid with
    // the largest drift itself only sees the second largest.
    let (far, far_drift) =
        drift.iter().enumerate().fold(
            (0, 0.0f32),
            |acc, (j, &v)| if v > acc.1 { (j, v) } else { acc },
        );
    let second_drift = drift
        .iter()
        .enumerate()
        .filter(|&(j, _)| j != far)
        .fold(0.0f32, |acc, (_, &v)| acc.max(v));
    neighbours.advance(centroids, dim, drift);
    let half_gap = neighbours.half_gaps(m);
    // Move the upper bounds and find, per cluster, the largest upper bound of a point that
    // fails Hamerly's test: a search from centroid a never needs centroids farther than twice
    // that from c_a.
    let widest: Vec<Vec<f32>> = labels
        .par_chunks(CHUNK)
        .zip(bounds.upper.par_chunks_mut(CHUNK))
        .zip(bounds.lower.par_chunks(CHUNK))
        .map(|((labels, upper), lower)| {
            let mut widest = vec![0.0f32; k];
            for ((&a, u), &l) in labels.iter().zip(upper).zip(lower) {
                let a = a as usize;
                let others = if a == far { second_drift } else { far_drift };
                *u = (*u + drift[a]) * m;
                if *u >= ((l - others) / m).max(half_gap[a]) {
                    widest[a] = widest[a].max(*u);
                }
            }
            widest
        })
        .collect();
    let need: Vec<f32> = (0..k)
        .map(|a| 2.0 * m * widest.iter().fold(0.0f32, |acc, w| acc.max(w[a])))
        .collect();
    let padded = transpose_padded(centroids, dim);
    neighbours.refresh(centroids, &padded, dim, &need);
    // Rebuilt rows may give sharper gaps; both are valid.
    let half_gap: Vec<f32> = half_gap
        .iter()
        .zip(neighbours.half_gaps(m))
        .map(|(&a, b)| a.max(b))
        .collect();
    // Per cluster, splitting its row at `need`: a lower bound on the distance from c_a to the
    // centroids past the split or outside the row, the largest drift before the split, and the
    // reach the whole row covers.
    let reachable: Vec<(f32, f32, f32)> = (0..k)
        .into_par_iter()
        .map(|a| {
            let entries = &neighbours.rows[a].entries;
            let outside = neighbours.outside(a, m);
            let cut = entries.partition_point(|e| e.0 <= need[a]);
            let beyond = entries.get(cut).map_or(outside, |e| e.0.min(outside));
            let near_drift = entries[..cut]
                .iter()
                .fold(0.0f32, |acc, &(_, j)| acc.max(drift[j as usize]));
            (beyond, near_drift, outside)
        })
        .collect();
    let row = |j: usize| &centroids[j * dim..(j + 1) * dim];
    let neighbours = &*neighbours;
    points
        .par_chunks(CHUNK * dim)
        .zip(labels.par_chunks_mut(CHUNK))
        .zip(bounds.upper.par_chunks_mut(CHUNK))
        .zip(bounds.lower.par_chunks_mut(CHUNK))
        .map(|(((xs, labels), upper), lower)| {
            let mut changed = 0;
            for (i, x) in xs.chunks_exact(dim).enumerate() {
                let a = labels[i] as usize;
                let (beyond, near_drift, outside) = reachable[a];
                let others = if a == far { second_drift } else { far_drift };
                // A sharper lower bound than Hamerly's: the first `cut` centroids of the row
                // moved by at most `near_drift`, and the others are at least `beyond − u` away.
                let hamerly = lower[i] - others;
                let local = (lower[i] - near_drift).min(beyond - upper[i]);
                lower[i] = (hamerly.max(local) / m).max(0.0);
                let z = lower[i].max(half_gap[a]);
                if upper[i] < z {
                    continue;
                }
                let d_a2 = dist2(x, row(a));
                let d_a = d_a2.sqrt();
                upper[i] = d_a * m;
                if upper[i] < z {
                    continue;
                }
                // Only centroids within 2·d_a of c_a can be nearer than c_a (triangle
                // inequality); the others bound the second-nearest distance from below.
                let reach = 2.0 * d_a * m;
                let (best, best_d2, second_d2, skipped) = if reach <= outside {
                    let (mut best, mut best_d2) = (a, d_a2);
                    let mut second_d2 = f32::INFINITY;
                    let mut skipped = outside;
                    for &(between, j) in &neighbours.rows[a].entries {
                        if between > reach {
                            // Centroids outside the row may be nearer c_a than this one.
                            skipped = skipped.min(between);
                            break;
                        }
                        let j = j as usize;
                        let d2 = dist2(x, row(j));
                        if d2 < best_d2 || (d2 == best_d2 && j < best) {
                            second_d2 = best_d2;
                            best = j;
                            best_d2 = d2;
                        } else if d2 < second_d2 {
                            second_d2 = d2;
                        }
                    }
                    (best, best_d2, second_d2, skipped)
                } else {
                    // The row may miss centroids within this reach: scan them all.
                    let (best, best_d2, second_d2) = nearest_two(x, &padded);
                    (best, best_d2, second_d2, f32::INFINITY)
                };
                upper[i] = best_d2.sqrt() * m;
                lower[i] = (second_d2.sqrt().min(skipped - d_a) / m).max(0.0);
                if best != a {
                    labels[i] = best as u32;
                    changed += 1;
                }
            }
            changed
        })
        .sum()
}

/// Inertia of `labels` under `centroids`, evaluated in `f64` in a fixed order; also stores
/// each point's squared distance in `dist2s`.
fn inertia(
    points: &[f32],
    dim: usize,
    centroids: &[f32],
    labels: &[u32],
    dist2s: &mut [f64],
) -> f64 {
    let partial: Vec<f64> = points
        .par_chunks(CHUNK * dim)
        .zip(labels.par_chunks(CHUNK))
        .zip(dist2s.par_chunks_mut(CHUNK))
        .map(|((xs, labels), out)| {
            let mut sum = 0.0;
            for ((x, &l), o) in xs.chunks_exact(dim).zip(labels).zip(out) {
                let l = l as usize;
                *o = dist2_f64(x, &centroids[l * dim..(l + 1) * dim]);
                sum += *o;
            }
            sum
        })
        .collect();
    partial.iter().sum()
}

/// Empty-cluster rule: each empty cluster, in index order, takes the point farthest from its
/// centroid (largest squared distance, lowest index on ties) among clusters that keep at least
/// one point. The moved point's bounds are reset so the next pass recomputes it.
fn relocate_empty(labels: &mut [u32], bounds: &mut Bounds, dist2s: &[f64], k: usize) {
    let mut counts = vec![0usize; k];
    for &l in labels.iter() {
        counts[l as usize] += 1;
    }
    if counts.iter().all(|&c| c > 0) {
        return;
    }
    let mut order: Vec<usize> = (0..labels.len()).collect();
    order.sort_by(|&a, &b| dist2s[b].total_cmp(&dist2s[a]).then(a.cmp(&b)));
    let mut donors = order.into_iter();
    for empty in 0..k {
        if counts[empty] > 0 {
            continue;
        }
        // k ≤ n guarantees a donor with two or more points while a cluster is empty.
        for p in donors.by_ref() {
            let from = labels[p] as usize;
            if counts[from] > 1 {
                counts[from] -= 1;
                counts[empty] = 1;
                labels[p] = empty as u32;
                bounds.upper[p] = f32::INFINITY;
                bounds.lower[p] = 0.0;
                break;
            }
        }
    }
}

/// Cluster means, each summed in `f64` in point order.
fn means(points: &[f32], dim: usize, labels: &[u32], k: usize) -> Vec<f32> {
    // Counting sort of the point indices by label keeps each cluster's points in index order.
    let mut starts = vec![0usize; k + 1];
    for &l in labels {
        starts[l as usize + 1] += 1;
    }
    for j in 0..k {
        starts[j + 1] += starts[j];
    }
    let mut fill = starts.clone();
    let mut members = vec![0u32; labels.len()];
    for (i, &l) in labels.iter().enumerate() {
        members[fill[l as usize]] = i as u32;
        fill[l as usize] += 1;
    }
    let mut out = vec![0.0f32; k * dim];
    out.par_chunks_mut(dim).enumerate().for_each(|(j, c)| {
        let members = &members[starts[j]..starts[j + 1]];
        let mut sum = vec![0.0f64; dim];
        for &i in members {
            let x = &points[i as usize * dim..(i as usize + 1) * dim];
            sum.iter_mut().zip(x).for_each(|(s, &v)| *s += f64::from(v));
        }
        let count = members.len() as f64;
        c.iter_mut()
            .zip(&sum)
            .for_each(|(c, &s)| *c = (s / count) as f32);
    });
    out
}

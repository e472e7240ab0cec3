//! Glance datasets over (x, φ) grids, their nearest-pose lookup and the pose-aware accuracy.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::glance::{Event, PHI_MAX, SensorPose, Simulator};
use crate::pose_index::PoseIndex;
use crate::sensor::SensorConfig;
use crate::stimulus::STIMULI;

/// A regular grid of poses: `nx` positions over x ∈ [−1, 1] and `nphi` tilts over
/// φ ∈ [−0.3π, 0.3π], both ends included.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Grid {
    /// Positions.
    pub nx: usize,
    /// Tilts.
    pub nphi: usize,
}

impl Grid {
    /// The thesis' grid (§12.1.4): Δx = 0.05, Δφ = 0.05π, 41 × 41 poses per object.
    pub const THESIS: Grid = Grid { nx: 41, nphi: 41 };
    /// The floating-sensor grid (App. C, ≈ 161 · 10³ glances for four objects): Δx = 0.01,
    /// Δφ = 0.003π, 201 × 201 poses per object, 161 604 in all.
    pub const FLOATING: Grid = Grid { nx: 201, nphi: 201 };

    /// Poses per object.
    pub fn len(&self) -> usize {
        self.nx * self.nphi
    }

    /// Whether the grid has no poses.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn validate(&self) -> Result<()> {
        if self.nx < 2 || self.nphi < 2 {
            return Err(Error::InvalidConfig(
                "a grid needs at least 2 positions and 2 tilts".into(),
            ));
        }
        Ok(())
    }

    /// The `k`-th pose: x-major, then φ (the thesis' recording order).
    pub fn pose(&self, k: usize) -> SensorPose {
        let (i, j) = (k / self.nphi, k % self.nphi);
        let x = -1.0 + 2.0 * i as f32 / (self.nx - 1) as f32;
        let phi = -PHI_MAX + 2.0 * PHI_MAX * j as f32 / (self.nphi - 1) as f32;
        // Rounding can step a hair outside the range at the ends.
        SensorPose {
            x: x.clamp(-1.0, 1.0),
            phi: phi.clamp(-PHI_MAX, PHI_MAX),
        }
    }
}

/// Glances of several objects over one grid of poses, as columns: glance `i` is object
/// `objects[i / grid.len()]` at pose `grid.pose(i % grid.len())`.
#[derive(Clone, Debug, PartialEq)]
pub struct GridDataset {
    /// The poses.
    pub grid: Grid,
    /// Object indices (into [`STIMULI`]) in the dataset, in order.
    pub objects: Vec<usize>,
    /// Taxels per glance.
    pub taxel_count: usize,
    /// Object index of every glance.
    pub object: Vec<usize>,
    /// Pose of every glance.
    pub pose: Vec<SensorPose>,
    /// How every glance ended.
    pub event: Vec<Event>,
    /// Deepest compression of every glance (mm).
    pub depth: Vec<f32>,
    /// Readings, `taxel_count` per glance, glance-major.
    pub pressure: Vec<f32>,
}

impl Simulator {
    /// Glances of `objects` at every pose of `grid`, in parallel on the current rayon pool.
    /// Glance `i`'s noise is stream `i` of `seed`, so the result is identical for the same
    /// seed whatever the number of threads.
    pub fn dataset(&self, grid: Grid, objects: &[usize], seed: u64) -> Result<GridDataset> {
        self.dataset_with_progress(grid, objects, seed, &|| {})
    }

    /// [`Simulator::dataset`], calling `progress` once per finished glance (from any thread).
    pub fn dataset_with_progress(
        &self,
        grid: Grid,
        objects: &[usize],
        seed: u64,
        progress: &(dyn Fn() + Sync),
    ) -> Result<GridDataset> {
        grid.validate()?;
        if objects.is_empty() {
            return Err(Error::InvalidConfig("a dataset needs an object".into()));
        }
        let n = grid.len() * objects.len();
        let glances = (0..n)
            .into_par_iter()
            .map(|i| {
                let object = objects[i / grid.len()];
                let glance =
                    self.glance_in_stream(object, grid.pose(i % grid.len()), seed, i as u64);
                progress();
                glance
            })
            .collect::<Result<Vec<_>>>()?;
        let taxel_count = self.sensor().taxel_count();
        let mut pressure = Vec::with_capacity(n * taxel_count);
        for g in &glances {
            pressure.extend_from_slice(&g.pressure);
        }
        Ok(GridDataset {
            grid,
            objects: objects.to_vec(),
            taxel_count,
            object: glances.iter().map(|g| g.object).collect(),
            pose: glances.iter().map(|g| g.pose).collect(),
            event: glances.iter().map(|g| g.event).collect(),
            depth: glances.iter().map(|g| g.depth).collect(),
            pressure,
        })
    }
}

impl Simulator {
    /// The one-glance accuracy of [`GridDataset::pose_aware_accuracy`] for `objects` over `grid`:
    /// readings from this simulator (noise stream `seed`), templates from the same simulator
    /// without noise or quantisation.
    pub fn one_glance_accuracy(&self, grid: Grid, objects: &[usize], seed: u64) -> Result<f64> {
        let noiseless = SensorConfig {
            noise: 0.0,
            quantise: false,
            ..self.sensor().clone()
        };
        let templates =
            Simulator::new(noiseless, self.controller().clone())?.dataset(grid, objects, seed)?;
        self.dataset(grid, objects, seed)?
            .pose_aware_accuracy(&templates)
    }
}

impl GridDataset {
    /// Number of glances.
    pub fn len(&self) -> usize {
        self.object.len()
    }

    /// Whether the dataset has no glances.
    pub fn is_empty(&self) -> bool {
        self.object.is_empty()
    }

    /// The reading of glance `i`.
    pub fn pressure_of(&self, i: usize) -> &[f32] {
        &self.pressure[i * self.taxel_count..(i + 1) * self.taxel_count]
    }

    /// The nearest-pose lookup over these glances (the thesis' lookup during training,
    /// §12.1.4); objects are indices into [`STIMULI`]. Fails with [`Error::ObjectIndex`] for
    /// an object index past [`STIMULI`].
    pub fn pose_index(&self) -> Result<PoseIndex> {
        let glances = self.object.iter().zip(&self.pose);
        PoseIndex::new(
            STIMULI.len(),
            glances.map(|(&o, p)| (o, f64::from(p.x), f64::from(p.phi))),
        )
    }

    /// Accuracy of the best classifier of one glance that knows the pose: it compares the
    /// reading with every object's noise-free imprint at that pose (`templates`, a dataset of
    /// the same grid and objects) and picks the nearest in squared Euclidean distance, which
    /// is the maximum-likelihood choice under Gaussian reading noise and equal priors. Ties
    /// are split evenly: a glance whose object is among `t` equally near templates scores
    /// `1/t`. The mean over all glances is returned.
    pub fn pose_aware_accuracy(&self, templates: &GridDataset) -> Result<f64> {
        if self.grid != templates.grid
            || self.objects != templates.objects
            || self.taxel_count != templates.taxel_count
            || templates.len() != templates.grid.len() * templates.objects.len()
            || self.len() != templates.len()
        {
            return Err(Error::DatasetMismatch(
                "observations and templates need the same grid, objects and taxels".into(),
            ));
        }
        if self.is_empty() {
            return Err(Error::DatasetMismatch("no glances".into()));
        }
        let poses = self.grid.len();
        let objects = self.objects.len();
        let score: f64 = (0..self.len())
            .into_par_iter()
            .map(|i| {
                let (truth, pose) = (i / poses, i % poses);
                let reading = self.pressure_of(i);
                let distances: Vec<f64> = (0..objects)
                    .map(|o| {
                        let t = templates.pressure_of(o * poses + pose);
                        reading
                            .iter()
                            .zip(t)
                            .map(|(&a, &b)| (f64::from(a) - f64::from(b)).powi(2))
                            .sum()
                    })
                    .collect();
                let best = distances.iter().copied().fold(f64::INFINITY, f64::min);
                let tied = distances.iter().filter(|&&d| d == best).count();
                if distances[truth] == best {
                    1.0 / tied as f64
                } else {
                    0.0
                }
            })
            .collect::<Vec<f64>>()
            .iter()
            .sum();
        Ok(score / self.len() as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Two objects on a 2 × 2 grid with two-taxel images, from `(object, pose) → image`.
    fn toy(images: [[f32; 2]; 8]) -> GridDataset {
        let grid = Grid { nx: 2, nphi: 2 };
        GridDataset {
            grid,
            objects: vec![0, 1],
            taxel_count: 2,
            object: (0..8).map(|i| i / 4).collect(),
            pose: (0..8).map(|i| grid.pose(i % 4)).collect(),
            event: vec![Event::Tactile; 8],
            depth: vec![0.0; 8],
            pressure: images.concat(),
        }
    }

    #[test]
    fn accuracy_splits_ties_and_counts_nearest_templates() {
        // Pose 0: both objects image alike (a tie, 1/2 each). Pose 1: distinct. Pose 2: object
        // 1's reading lies nearer object 0's template (a miss). Pose 3: distinct.
        let templates = toy([
            [0.0, 0.0],
            [1.0, 0.0],
            [0.0, 0.0],
            [0.5, 0.5],
            [0.0, 0.0],
            [0.0, 1.0],
            [1.0, 1.0],
            [0.0, 0.5],
        ]);
        let observed = toy([
            [0.0, 0.0],
            [0.9, 0.1],
            [0.1, 0.0],
            [0.5, 0.4],
            [0.0, 0.0],
            [0.0, 0.8],
            [0.2, 0.2],
            [0.0, 0.6],
        ]);
        let accuracy = observed.pose_aware_accuracy(&templates).unwrap();
        // Object 0 scores 1/2 + 1 + 1 + 1, object 1 scores 1/2 + 1 + 0 + 1.
        assert_eq!(accuracy, 6.0 / 8.0);
        assert_eq!(
            templates.pose_aware_accuracy(&templates).unwrap(),
            7.0 / 8.0
        );
    }

    #[test]
    fn accuracy_needs_matching_datasets() {
        let a = toy([[0.0; 2]; 8]);
        let mut b = a.clone();
        b.objects = vec![0, 2];
        assert!(matches!(
            a.pose_aware_accuracy(&b),
            Err(Error::DatasetMismatch(_))
        ));
    }

    #[test]
    fn the_pose_index_finds_the_nearest_grid_pose_of_the_object() {
        let index = toy([[0.0; 2]; 8]).pose_index().unwrap();
        let nearest = |x: f64, phi: f64| index.nearest(1, x, phi).unwrap();
        assert_eq!(
            [nearest(-0.9, 0.1), nearest(0.2, -3.0), nearest(5.0, 5.0)],
            [5, 6, 7]
        );
        assert!(matches!(
            index.nearest(3, 0.0, 0.0),
            Err(Error::NoGlances { object: 3 })
        ));
        assert!(matches!(
            index.nearest(0, f64::NAN, 0.0),
            Err(Error::PoseOutOfRange { .. })
        ));
    }
}

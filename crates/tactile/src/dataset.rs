//! Glance datasets over (x, φ) grids and their nearest-pose lookup.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::glance::{Event, PHI_MAX, SensorPose, Simulator};
use crate::guard::catch_panic;
use crate::pose_index::PoseIndex;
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
    /// A panic inside a glance is returned as [`Error::Simulator`] naming its pose.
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
                let (object, pose) = (objects[i / grid.len()], grid.pose(i % grid.len()));
                // Caught on the worker thread, where the failing glance's pose is known.
                let glance = catch_panic(object, pose, || {
                    self.glance_in_stream(object, pose, seed, i as u64)
                });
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

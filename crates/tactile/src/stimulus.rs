//! The stimulus objects: 1-D height profiles extruded along y, one per exploration zone.

use parry3d::math::{Pose, Vector};
use parry3d::shape::TriMesh;

use crate::error::{Error, Result};

/// Half-width of an exploration zone (mm): the pose coordinate x ∈ [−1, 1] spans
/// [−`ZONE_HALF_WIDTH`, `ZONE_HALF_WIDTH`], so at x = ±1 the zone's centre lies under the
/// border of the Myrmex pad.
pub const ZONE_HALF_WIDTH: f32 = 40.0;
/// Half-width of every stimulus block across its zone (mm); wider than the zone plus half a
/// pad, so the pad never hangs over the block's side.
pub(crate) const BLOCK_HALF_WIDTH: f32 = 90.0;
/// Half-length of every block along y (mm), longer than the pad.
pub(crate) const BLOCK_HALF_LENGTH: f32 = 60.0;
/// Depth of the block's base below the zone's origin (mm), below every profile.
pub(crate) const BLOCK_DEPTH: f32 = 80.0;
/// Distance between neighbouring zone origins along the world's x axis (mm).
pub(crate) const ZONE_SPACING: f32 = 250.0;

/// Slope of the edge's two faces: 12°, tan 12° ≈ 0.2126, so the faces fall by 8.5 mm over
/// the zone's half-width, as the round profiles do.
const EDGE_SLOPE: f32 = 0.212_556_56;
/// Radius of curvature of the convex and the concave profile (mm).
const RADIUS: f32 = 100.0;

/// A stimulus: a name and a height profile `h(x)` (mm, zone frame) extruded along y.
///
/// The profile is sampled every millimetre and at its `kinks` (where its slope jumps),
/// so sharp features stay sharp in the mesh; collinear samples are merged.
#[derive(Clone, Copy, Debug)]
pub struct Profile {
    /// Name, as the CLI and Python spell it.
    pub name: &'static str,
    /// What the profile is, in words.
    pub description: &'static str,
    /// Height at x (mm, zone frame; 0 at the zone's centre line).
    pub height: fn(f32) -> f32,
    /// Abscissae of slope discontinuities (mm).
    pub kinks: &'static [f32],
}

/// Spacing of the profile samples (mm): chords of the 100 mm arcs then deviate from the arc
/// by 0.00125 mm, far below the 0.05 mm first-contact compression.
const SAMPLE_STEP: f32 = 1.0;

fn flat(_: f32) -> f32 {
    0.0
}
fn edge(x: f32) -> f32 {
    -EDGE_SLOPE * x.abs()
}
fn cylinder(x: f32) -> f32 {
    (RADIUS * RADIUS - x * x).sqrt() - RADIUS
}
fn groove(x: f32) -> f32 {
    RADIUS - (RADIUS * RADIUS - x * x).sqrt()
}

/// The four objects of the Modular Haptic Stimulus Board kind (thesis Fig. 12.3), in zone
/// order: blocks whose top surface follows one curvature profile across the zone (and
/// continues level beyond it), each through the zone's centre line at height 0. The three
/// shaped ones fall or rise by about 8.5 mm over the zone's half-width, so the objects differ
/// by the shape of their surface, not by its height.
/// Add a stimulus by adding a row.
pub const STIMULI: [Profile; 4] = [
    Profile {
        name: "flat",
        description: "a plane: zero curvature",
        height: flat,
        kinks: &[],
    },
    Profile {
        name: "edge",
        description: "a roof of two planes sloping down at 12°, meeting in a straight edge \
                      along y at x = 0: zero curvature except at the edge",
        height: edge,
        kinks: &[0.0],
    },
    Profile {
        name: "cylinder",
        description: "a convex circular cylinder of radius 100 mm, axis along y under x = 0: \
                      constant curvature 0.01 mm⁻¹",
        height: cylinder,
        kinks: &[],
    },
    Profile {
        name: "groove",
        description: "a concave circular cylinder of radius 100 mm, axis along y above x = 0: \
                      constant curvature −0.01 mm⁻¹",
        height: groove,
        kinks: &[],
    },
];

/// The index of the stimulus called `name`.
pub fn object_index(name: &str) -> Result<usize> {
    STIMULI
        .iter()
        .position(|p| p.name == name)
        .ok_or_else(|| Error::UnknownObject {
            name: name.to_owned(),
            expected: STIMULI.map(|p| p.name).join(", "),
        })
}

/// A stimulus placed in its exploration zone: the block as a triangle mesh in the zone frame,
/// and the zone frame's pose in the world.
pub(crate) struct Stimulus {
    pub(crate) mesh: TriMesh,
    pub(crate) zone: Pose,
    /// Highest point of the profile (mm, zone frame).
    pub(crate) top: f32,
}

impl Stimulus {
    /// Builds the block of `profile` in zone `index` (zones lie side by side along world x).
    pub(crate) fn new(profile: &Profile, index: usize) -> Self {
        let mut xs: Vec<f32> = (0..)
            .map(|k| -BLOCK_HALF_WIDTH + k as f32 * SAMPLE_STEP)
            .take_while(|&x| x < BLOCK_HALF_WIDTH)
            .chain(profile.kinks.iter().copied())
            .chain([-ZONE_HALF_WIDTH, ZONE_HALF_WIDTH, BLOCK_HALF_WIDTH])
            .collect();
        xs.sort_by(f32::total_cmp);
        xs.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
        // Beyond the zone the block continues level at the profile's height at the zone's rim.
        let mut heights: Vec<f32> = xs
            .iter()
            .map(|&x| (profile.height)(x.clamp(-ZONE_HALF_WIDTH, ZONE_HALF_WIDTH)))
            .collect();
        merge_collinear(&mut xs, &mut heights);
        let top = heights.iter().copied().fold(f32::MIN, f32::max);

        // Each profile segment is one quad spanning the block's whole length, so a flat face
        // is one pair of triangles and a contact manifold sees the edge as a single segment.
        let (y0, y1) = (-BLOCK_HALF_LENGTH, BLOCK_HALF_LENGTH);
        let mut vertices = Vec::with_capacity(2 * xs.len() + 4);
        for (&x, &z) in xs.iter().zip(&heights) {
            vertices.push(Vector::new(x, y0, z));
            vertices.push(Vector::new(x, y1, z));
        }
        let mut indices = Vec::with_capacity(2 * xs.len() + 4);
        for k in 0..xs.len() as u32 - 1 {
            let (a, b, c, d) = (2 * k, 2 * k + 1, 2 * k + 2, 2 * k + 3);
            indices.push([a, c, d]);
            indices.push([a, d, b]);
        }
        // The two side walls, down to the block's base.
        let last = 2 * (xs.len() as u32 - 1);
        let base = vertices.len() as u32;
        for x in [-BLOCK_HALF_WIDTH, BLOCK_HALF_WIDTH] {
            vertices.push(Vector::new(x, y0, -BLOCK_DEPTH));
            vertices.push(Vector::new(x, y1, -BLOCK_DEPTH));
        }
        indices.push([base, 0, 1]);
        indices.push([base, 1, base + 1]);
        indices.push([base + 2, last + 1, last]);
        indices.push([base + 2, base + 3, last + 1]);
        let mesh = TriMesh::new(vertices, indices).expect("a block mesh has triangles");
        let zone = Pose::translation(
            (index as f32 - (STIMULI.len() as f32 - 1.0) / 2.0) * ZONE_SPACING,
            0.0,
            0.0,
        );
        Self { mesh, zone, top }
    }
}

/// Drops the samples that lie on the line through their neighbours, so a plane is one quad.
fn merge_collinear(xs: &mut Vec<f32>, zs: &mut Vec<f32>) {
    if xs.len() < 3 {
        return;
    }
    let slope = |a: usize, b: usize| (zs[b] - zs[a]) / (xs[b] - xs[a]);
    let mut kept = vec![0];
    for k in 1..xs.len() - 1 {
        let last = *kept.last().expect("starts with the first sample");
        if (slope(last, k) - slope(k, k + 1)).abs() >= 1e-6 {
            kept.push(k);
        }
    }
    kept.push(xs.len() - 1);
    *xs = kept.iter().map(|&k| xs[k]).collect();
    *zs = kept.iter().map(|&k| zs[k]).collect();
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_one_is_an_edge() {
        for (i, p) in STIMULI.iter().enumerate() {
            assert_eq!(object_index(p.name), Ok(i));
        }
        assert_eq!(
            STIMULI.iter().filter(|p| p.name.contains("edge")).count(),
            1
        );
        assert!(matches!(
            object_index("sphere"),
            Err(Error::UnknownObject { .. })
        ));
    }

    #[test]
    fn profiles_pass_through_the_zone_centre_and_differ_in_curvature() {
        for p in &STIMULI {
            assert_eq!((p.height)(0.0), 0.0, "{}", p.name);
            // Symmetric about the centre line.
            assert_eq!((p.height)(-17.0), (p.height)(17.0), "{}", p.name);
        }
        let second = |p: &Profile, x: f32| {
            let h = 1.0;
            ((p.height)(x + h) - 2.0 * (p.height)(x) + (p.height)(x - h)) / (h * h)
        };
        let curvatures: Vec<f32> = STIMULI.iter().map(|p| second(p, 20.0)).collect();
        assert_eq!(curvatures[0], 0.0);
        assert!(curvatures[1].abs() < 1e-4);
        assert!((curvatures[2] + 0.0104).abs() < 1e-3, "{curvatures:?}");
        assert!((curvatures[3] - 0.0104).abs() < 1e-3, "{curvatures:?}");
        assert!((edge(40.0) + 8.5).abs() < 0.1 && (cylinder(40.0) + 8.35).abs() < 0.1);
    }

    #[test]
    fn planes_are_one_quad_and_kinks_stay_in_the_mesh() {
        let flat = Stimulus::new(&STIMULI[0], 0);
        assert_eq!(flat.mesh.indices().len(), 2 + 4);
        let edge = Stimulus::new(&STIMULI[1], 1);
        assert_eq!(edge.mesh.indices().len(), 2 * 4 + 4);
        assert!(
            edge.mesh
                .vertices()
                .iter()
                .any(|v| v.x == 0.0 && v.z == 0.0)
        );
    }
}

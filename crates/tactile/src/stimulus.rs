//! The stimulus objects: 1-D height profiles extruded along y, one per exploration zone.

use parry3d::math::{Pose, Vector};
use parry3d::shape::{Compound, SharedShape, Triangle};

use crate::error::{Error, Result};

/// Half-width of an exploration zone (mm): the pose coordinate x ∈ [−1, 1] spans
/// [−`ZONE_HALF_WIDTH`, `ZONE_HALF_WIDTH`]. The zone is the width of the objects' features
/// (30 mm) plus a margin, so even the most tilted pad (whose footprint reaches 80 mm · cos 0.3π / 2
/// ≈ 23.5 mm to either side of its centre) always lies over part of the feature.
pub const ZONE_HALF_WIDTH: f32 = 20.0;
/// Half-width of every stimulus block across its zone (mm); wider than the zone plus half a
/// pad, so the pad never hangs over the block's side.
pub(crate) const BLOCK_HALF_WIDTH: f32 = 90.0;
/// Half-length of every block along y (mm), longer than the pad.
pub(crate) const BLOCK_HALF_LENGTH: f32 = 60.0;
/// Depth of the block's base below the zone's origin (mm), below every profile.
pub(crate) const BLOCK_DEPTH: f32 = 80.0;
/// Distance between neighbouring zone origins along the world's x axis (mm).
pub(crate) const ZONE_SPACING: f32 = 250.0;

/// Height of the shaped features above their board (mm). A tilted pad touches a feature
/// before its rim reaches the board at most poses, but not at all: where the feature lies
/// under the pad's raised half, the rim meets the board and the glance says little.
const FEATURE_HEIGHT: f32 = 40.0;
/// Half-width of the cylinder's and the groove's bar (mm).
const BAR_HALF_WIDTH: f32 = 15.0;
/// Slope of the edge's faces: tan 60°, steeper than the largest tilt (54°), so a tilted pad
/// meets the edge itself rather than a face.
const EDGE_SLOPE: f32 = 1.732_050_8;
/// Radius to which the edge is rounded (mm), as a machined edge is. A sharp 60° edge lying
/// between two taxel columns would reach the housing, 3 mm behind the foam, before the taxels
/// 2.5 mm either side of it read anything (the foam is sampled at the taxel centres).
const EDGE_RADIUS: f32 = 2.0;
/// Radius of the groove's channel (mm): 20 mm wide and 10 mm deep, between two 5 mm lands.
const CHANNEL_RADIUS: f32 = 10.0;

/// A stimulus: a name and a height profile `h(x)` (mm, zone frame) extruded along y.
///
/// The profile is sampled every millimetre and at its `kinks` (where its slope jumps; a step
/// is two kinks 1 µm apart), so sharp features stay sharp in the mesh; collinear samples are
/// merged.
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

/// Spacing of the profile samples (mm): chords of the 10 mm arcs then deviate from the arc
/// by 0.0125 mm, a quarter of the 0.05 mm first-contact compression.
const SAMPLE_STEP: f32 = 1.0;

fn flat(_: f32) -> f32 {
    0.0
}
fn edge(x: f32) -> f32 {
    let r = EDGE_RADIUS;
    // The rounding's arc meets each face where their slopes agree.
    let (sin, cos) = EDGE_SLOPE.atan().sin_cos();
    let a = x.abs();
    if a <= r * sin {
        (r * r - a * a).sqrt() - r
    } else {
        (r * cos - r - EDGE_SLOPE * (a - r * sin)).max(-FEATURE_HEIGHT)
    }
}
/// The bar's profile: `top(|x|)` over the bar, the board beside it.
fn on_bar(x: f32, top: impl Fn(f32) -> f32) -> f32 {
    if x.abs() <= BAR_HALF_WIDTH {
        top(x.abs())
    } else {
        -FEATURE_HEIGHT
    }
}
fn cylinder(x: f32) -> f32 {
    let r = BAR_HALF_WIDTH;
    on_bar(x, |a| (r * r - a * a).max(0.0).sqrt() - r)
}
fn groove(x: f32) -> f32 {
    let r = CHANNEL_RADIUS;
    on_bar(x, |a| if a < r { -(r * r - a * a).sqrt() } else { 0.0 })
}

/// The steps of the bars' sides, 1 µm wide.
const BAR_SIDES: [f32; 4] = [-15.001, -15.0, 15.0, 15.001];

/// The four objects, in zone order, modelled on the Modular Haptic Stimulus Board (thesis
/// Fig. 12.3): a plane, and three features 30–49 mm across standing 40 mm above a board, each
/// with its highest point at height 0. The features are as wide as the zone and about half as
/// wide as the 80 mm pad, so their shapes differ at the pad's scale: a
/// tilted pad meets the edge at its apex, the cylinder where its surface is parallel to the
/// pad, and the groove at a land's corner, each in another taxel column, while a plane is met
/// by the pad's lowest rim. Add a stimulus by adding a row.
pub const STIMULI: [Profile; 4] = [
    Profile {
        name: "flat",
        description: "a plane: zero curvature",
        height: flat,
        kinks: &[],
    },
    Profile {
        name: "edge",
        description: "a ridge of two planes sloping down at 60°, meeting in a straight edge \
                      along y at x = 0 (rounded to 2 mm), 40 mm above the board: zero \
                      curvature except at the edge",
        height: edge,
        // Where the faces meet the board.
        kinks: &[-24.2487, 24.2487],
    },
    Profile {
        name: "cylinder",
        description: "a 30 mm wide bar, 40 mm above the board, topped by a convex half-cylinder \
                      of radius 15 mm along y: constant curvature 1/15 mm⁻¹",
        height: cylinder,
        kinks: &BAR_SIDES,
    },
    Profile {
        name: "groove",
        description: "a 30 mm wide bar, 40 mm above the board, with a concave channel of radius \
                      10 mm along y cut 10 mm deep into its flat top: curvature −1/10 mm⁻¹ \
                      between two flat 5 mm lands",
        height: groove,
        kinks: &[-15.001, -15.0, -10.0, 10.0, 15.0, 15.001],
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

/// A stimulus placed in its exploration zone: its board and its feature as one compound
/// shape in the zone frame, the zone frame's pose in the world, and the top surface's cross
/// section.
pub(crate) struct Stimulus {
    pub(crate) shape: Compound,
    pub(crate) zone: Pose,
    /// Highest point of the profile (mm, zone frame).
    pub(crate) top: f32,
    /// The top surface across the block as `[x, z]` vertices (mm, zone frame), by increasing
    /// x: the profile the compound extrudes along y, the board included.
    outline: Vec<[f32; 2]>,
}

impl Stimulus {
    /// Builds the block of `profile` in zone `index` (zones lie side by side along world x):
    /// a board at the profile's lowest height, and the feature above it as triangles.
    ///
    /// The board is one cuboid of the same size under every object, so a pad resting on the
    /// board meets the same face, with the same contact manifold, whatever stands beside it;
    /// as part of a mesh its triangulation would depend on the feature and move the point
    /// model's contact points.
    pub(crate) fn new(profile: &Profile, index: usize) -> Self {
        let mut xs: Vec<f32> = (0..)
            .map(|k| -BLOCK_HALF_WIDTH + k as f32 * SAMPLE_STEP)
            .take_while(|&x| x < BLOCK_HALF_WIDTH)
            .chain(profile.kinks.iter().copied())
            .chain([BLOCK_HALF_WIDTH])
            .collect();
        xs.sort_by(f32::total_cmp);
        xs.dedup_by(|a, b| (*a - *b).abs() < 1e-4);
        let mut heights: Vec<f32> = xs.iter().map(|&x| (profile.height)(x)).collect();
        let board = heights.iter().copied().fold(f32::MAX, f32::min);
        // A kink given to four decimals lies up to a few µm off the board: snap it on.
        for z in &mut heights {
            if *z - board < 1e-3 {
                *z = board;
            }
        }
        merge_collinear(&mut xs, &mut heights);
        let top = heights.iter().copied().fold(f32::MIN, f32::max);

        let half_height = (board + BLOCK_DEPTH) / 2.0;
        let mut parts = vec![(
            Pose::translation(0.0, 0.0, board - half_height),
            SharedShape::cuboid(BLOCK_HALF_WIDTH, BLOCK_HALF_LENGTH, half_height),
        )];
        // Each profile segment above the board is one quad spanning the block's whole length,
        // so a flat face is one pair of triangles and a contact manifold sees the edge as a
        // single segment.
        let (y0, y1) = (-BLOCK_HALF_LENGTH, BLOCK_HALF_LENGTH);
        for k in 0..xs.len() - 1 {
            let (z0, z1) = (heights[k], heights[k + 1]);
            if z0 == board && z1 == board {
                continue;
            }
            let a = Vector::new(xs[k], y0, z0);
            let b = Vector::new(xs[k], y1, z0);
            let c = Vector::new(xs[k + 1], y0, z1);
            let d = Vector::new(xs[k + 1], y1, z1);
            for triangle in [Triangle::new(a, c, d), Triangle::new(a, d, b)] {
                parts.push((Pose::IDENTITY, SharedShape::new(triangle)));
            }
        }
        let zone = Pose::translation(
            (index as f32 - (STIMULI.len() as f32 - 1.0) / 2.0) * ZONE_SPACING,
            0.0,
            0.0,
        );
        Self {
            shape: Compound::new(parts),
            zone,
            top,
            outline: xs.into_iter().zip(heights).map(|(x, z)| [x, z]).collect(),
        }
    }

    /// How far a convex polygon in the zone's xz plane (`[x, z]` vertices in order) moves down
    /// before it touches the block; infinite if it lies wholly beside it.
    ///
    /// The block is its top surface extruded along y, so a body that is a prism along y and
    /// overlaps the block in y first touches it where its cross section touches the outline.
    /// The vertical gap between the polygon's lower side and the outline is piecewise linear
    /// in x, kinked only under their vertices: its smallest value at a vertex of either is the
    /// descent. Vertices of the polygon's upper side only give larger gaps.
    pub(crate) fn descent_to_touch(&self, polygon: &[[f32; 2]]) -> f32 {
        // z of the segment a–b at x, for a.x ≤ x ≤ b.x.
        fn along([ax, az]: [f32; 2], [bx, bz]: [f32; 2], x: f32) -> f32 {
            az + (bz - az) * ((x - ax) / (bx - ax))
        }
        let mut descent = f32::INFINITY;
        for segment in self.outline.windows(2) {
            let (a, b) = (segment[0], segment[1]);
            for &[x, z] in polygon {
                if a[0] <= x && x <= b[0] {
                    descent = descent.min(z - along(a, b, x));
                }
            }
        }
        for &[x, z] in &self.outline {
            for (k, &p) in polygon.iter().enumerate() {
                let q = polygon[(k + 1) % polygon.len()];
                let (left, right) = if p[0] <= q[0] { (p, q) } else { (q, p) };
                // A vertical side spans no x; its ends are vertices, counted above.
                if left[0] <= x && x <= right[0] && left[0] < right[0] {
                    descent = descent.min(along(left, right, x) - z);
                }
            }
        }
        descent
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
        // Heights up to 80 mm carry f32 rounding of a few µm, so slopes over 1 mm that agree
        // to 1e-4 lie on one line.
        if (slope(last, k) - slope(k, k + 1)).abs() >= 1e-4 {
            kept.push(k);
        }
    }
    kept.push(xs.len() - 1);
    *xs = kept.iter().map(|&k| xs[k]).collect();
    *zs = kept.iter().map(|&k| zs[k]).collect();
}

#[cfg(test)]
mod tests {
    use parry3d::math::Rot3;
    use parry3d::query::{Ray, RayCast};
    use parry3d::shape::Cuboid;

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
    fn profiles_peak_at_zero_and_differ_in_curvature() {
        for p in &STIMULI {
            let top = (-90..=90)
                .map(|x| (p.height)(x as f32))
                .fold(f32::MIN, f32::max);
            assert_eq!(top, 0.0, "{}", p.name);
            // Symmetric about the centre line.
            assert_eq!((p.height)(-7.0), (p.height)(7.0), "{}", p.name);
        }
        let second = |p: &Profile, x: f32| {
            let h = 0.5;
            ((p.height)(x + h) - 2.0 * (p.height)(x) + (p.height)(x - h)) / (h * h)
        };
        let [flat, edge, cylinder, groove] = STIMULI.map(|p| second(&p, 0.0));
        assert_eq!(flat, 0.0);
        assert!((edge + 1.0 / EDGE_RADIUS).abs() < 0.02, "{edge}");
        assert!((cylinder + 1.0 / 15.0).abs() < 1e-3, "{cylinder}");
        assert!((groove - 1.0 / 10.0).abs() < 2e-3, "{groove}");
        // The features stand on a board 40 mm down, the groove's channel is 10 mm deep.
        for p in &STIMULI[1..] {
            assert_eq!((p.height)(50.0), -FEATURE_HEIGHT, "{}", p.name);
        }
        assert_eq!(self::groove(0.0), -CHANNEL_RADIUS);
        assert_eq!(self::groove(12.0), 0.0);
    }

    #[test]
    fn boards_are_one_cuboid_and_kinks_stay_in_the_feature() {
        let flat = Stimulus::new(&STIMULI[0], 0);
        assert_eq!(flat.shape.shapes().len(), 1);
        // The board; two triangles for each face and for each of four chords of the rounded
        // edge.
        let edge = Stimulus::new(&STIMULI[1], 1);
        let parts = edge.shape.shapes();
        assert_eq!(parts.len(), 1 + 2 * 6);
        let board = parts[0].1.as_cuboid().expect("the board is a cuboid");
        assert_eq!(
            parts[0].0.translation.z + board.half_extents.z,
            -FEATURE_HEIGHT
        );
        assert!(parts[1..].iter().any(|(_, t)| {
            let t = t.as_triangle().expect("the feature is triangles");
            [t.a, t.b, t.c].iter().any(|v| v.x == 0.0 && v.z == 0.0)
        }));
    }

    #[test]
    fn a_tilted_box_touches_where_rays_between_it_and_the_block_are_shortest() {
        // Boxes as wide as the housing and the floating pad, 3 and 30 mm tall, at poses across
        // the zone and the tilts.
        let up = Vector::new(0.0, 0.0, 1.0);
        for (index, profile) in STIMULI.iter().enumerate() {
            let stimulus = Stimulus::new(profile, index);
            for half in [Vector::new(40.0, 40.0, 15.0), Vector::new(20.0, 20.0, 1.5)] {
                let cuboid = Cuboid::new(half);
                for k in 0..=40 {
                    let x = -20.0 + k as f32;
                    let phi = -0.9 + 0.045 * k as f32;
                    let pose =
                        Pose::from_parts(Vector::new(x, 0.0, 60.0), Rot3::from_rotation_y(phi));
                    let section = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)].map(
                        |(sx, sz): (f32, f32)| {
                            let p =
                                pose.transform_point(Vector::new(sx * half.x, 0.0, sz * half.z));
                            [p.x, p.z]
                        },
                    );
                    let descent = stimulus.descent_to_touch(&section);
                    // Down from points of the box's faces (its corners among them), off the
                    // centre line where the quads' diagonals cross it; up from the outline's
                    // vertices.
                    let mut shortest = f32::INFINITY;
                    for j in 0..=400 {
                        let t = -1.0 + j as f32 / 200.0;
                        for (u, w) in [(t, -1.0), (-1.0, t), (1.0, t)] {
                            let origin =
                                pose.transform_point(Vector::new(u * half.x, 0.3, w * half.z));
                            let ray = Ray::new(origin, -up);
                            if let Some(toi) = stimulus.shape.cast_local_ray(&ray, 1e3, true) {
                                assert!(
                                    toi >= descent - 1e-4,
                                    "{} {x} {phi}: {toi} < {descent}",
                                    profile.name
                                );
                                shortest = shortest.min(toi);
                            }
                        }
                    }
                    for &[vx, vz] in &stimulus.outline {
                        let ray = Ray::new(Vector::new(vx, 0.3, vz), up);
                        if let Some(toi) = cuboid.cast_ray(&pose, &ray, 1e3, true) {
                            shortest = shortest.min(toi);
                        }
                    }
                    assert!(
                        (shortest - descent).abs() < 1e-4,
                        "{} {x} {phi}: {shortest} vs {descent}",
                        profile.name
                    );
                }
            }
        }
    }
}

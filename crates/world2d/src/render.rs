//! Images of the world: the agent's 84 × 84 view and the RGB view for people.
//!
//! The agent image follows §8.3.2: the scene is drawn at 300 × 300 in grayscale, inverted so
//! that empty space is 0, and area-averaged down to 84 × 84 (values are bytes; divide by 255
//! for the thesis' normalised image). Objects and the borders of the goal and of the
//! interaction range are non-zero. A single image would not show which picking location is
//! selected — and the selection changes what every action does, so the image would not be
//! Markov — hence a bright ring is drawn around the selected location (at O when home is
//! selected).
//!
//! The RGB view gives every part its own colour (the legend of `world render`): the target
//! green, the tool orange, the goal area blue with a darker blue border, home (the picking
//! location at O) purple, the other picking locations black, the interaction range's border
//! grey and the selection ring red. Colours belong to the RGB view only; the agent image's
//! intensities ([`ink`]) do not depend on them.

use std::sync::OnceLock;

use crate::error::Error;
use crate::geometry::{
    DOMAIN_HALF, GOAL_RADIUS, Pose, RANGE_RADIUS, TARGET_RADIUS, tool_contains, tool_corners,
    tool_points,
};
use crate::math::Vec2;

/// Side of the rendered canvas in pixels.
pub const RENDER_SIZE: usize = 300;
/// Side of the agent image in pixels.
pub const AGENT_SIZE: usize = 84;

/// RGB colours of the RGB view, one per part (see the module docs).
mod colour {
    pub const RANGE_BORDER: [u8; 3] = [150, 150, 150];
    pub const GOAL_AREA: [u8; 3] = [205, 225, 250];
    pub const GOAL_BORDER: [u8; 3] = [50, 100, 200];
    pub const HOME: [u8; 3] = [150, 40, 170];
    pub const TOOL: [u8; 3] = [240, 140, 20];
    pub const TARGET: [u8; 3] = [40, 170, 60];
    pub const PICKING: [u8; 3] = [0, 0, 0];
    pub const SELECTED: [u8; 3] = [220, 20, 20];
}

/// Inverted-grayscale intensities of the agent image.
mod ink {
    pub const RANGE_BORDER: u8 = 90;
    pub const GOAL_BORDER: u8 = 140;
    pub const TOOL: u8 = 170;
    pub const TARGET: u8 = 230;
    pub const PICKING: u8 = 60;
    pub const SELECTED: u8 = 255;
}

/// Radius of a picking-location dot, in world units.
const DOT_RADIUS: f32 = 0.15;
/// Inner and outer radius of the selection ring, in world units.
const RING: (f32, f32) = (0.55, 0.8);
/// Width of the goal and range borders, in world units.
const BORDER: f32 = 0.15;

/// What the renderer needs to know.
pub(crate) struct Scene {
    pub target: Pose,
    pub tool: Pose,
    pub selected: Vec2,
}

/// A shape in world coordinates with its bounding box.
enum Shape {
    Disc {
        center: Vec2,
        radius: f32,
    },
    Ring {
        center: Vec2,
        inner: f32,
        outer: f32,
    },
    Tool(Pose),
}

impl Shape {
    fn contains(&self, p: Vec2) -> bool {
        match self {
            Shape::Disc { center, radius } => (p - *center).length_squared() <= radius * radius,
            Shape::Ring {
                center,
                inner,
                outer,
            } => {
                let d2 = (p - *center).length_squared();
                d2 >= inner * inner && d2 <= outer * outer
            }
            Shape::Tool(pose) => tool_contains(pose, p),
        }
    }

    fn bounds(&self) -> (Vec2, Vec2) {
        match self {
            Shape::Disc { center, radius: r }
            | Shape::Ring {
                center, outer: r, ..
            } => (*center - Vec2::splat(*r), *center + Vec2::splat(*r)),
            Shape::Tool(pose) => tool_corners(pose).iter().fold(
                (Vec2::splat(f32::INFINITY), Vec2::splat(f32::NEG_INFINITY)),
                |(lo, hi), c| (lo.min(*c), hi.max(*c)),
            ),
        }
    }

    /// Calls `paint(index)` for every canvas pixel whose centre lies inside the shape.
    fn raster(&self, mut paint: impl FnMut(usize)) {
        let scale = RENDER_SIZE as f32 / (2.0 * DOMAIN_HALF);
        let (lo, hi) = self.bounds();
        let col = |x: f32| ((x + DOMAIN_HALF) * scale).clamp(0.0, RENDER_SIZE as f32) as usize;
        let row = |y: f32| ((DOMAIN_HALF - y) * scale).clamp(0.0, RENDER_SIZE as f32) as usize;
        for r in row(hi.y)..(row(lo.y) + 1).min(RENDER_SIZE) {
            let y = DOMAIN_HALF - (r as f32 + 0.5) / scale;
            for c in col(lo.x)..(col(hi.x) + 1).min(RENDER_SIZE) {
                let x = (c as f32 + 0.5) / scale - DOMAIN_HALF;
                if self.contains(Vec2::new(x, y)) {
                    paint(r * RENDER_SIZE + c);
                }
            }
        }
    }
}

fn ring(center: Vec2, radius: f32) -> Shape {
    Shape::Ring {
        center,
        inner: radius - BORDER / 2.0,
        outer: radius + BORDER / 2.0,
    }
}

/// A shape with its agent-image ink and its RGB colour.
type Layer = (Shape, u8, [u8; 3]);

/// The fixed part of every picture: the range and goal borders, the goal area, home.
fn static_layers() -> Vec<Layer> {
    vec![
        (
            ring(Vec2::ZERO, RANGE_RADIUS),
            ink::RANGE_BORDER,
            colour::RANGE_BORDER,
        ),
        (
            Shape::Disc {
                center: Vec2::ZERO,
                radius: GOAL_RADIUS,
            },
            0,
            colour::GOAL_AREA,
        ),
        (
            ring(Vec2::ZERO, GOAL_RADIUS),
            ink::GOAL_BORDER,
            colour::GOAL_BORDER,
        ),
        (
            Shape::Disc {
                center: Vec2::ZERO,
                radius: DOT_RADIUS,
            },
            ink::PICKING,
            colour::HOME,
        ),
    ]
}

/// The objects, their picking locations and the selection ring, in painting order.
fn object_layers(scene: &Scene) -> Vec<Layer> {
    let dot = |center| Shape::Disc {
        center,
        radius: DOT_RADIUS,
    };
    let mut layers = vec![
        (Shape::Tool(scene.tool), ink::TOOL, colour::TOOL),
        (
            Shape::Disc {
                center: scene.target.position,
                radius: TARGET_RADIUS,
            },
            ink::TARGET,
            colour::TARGET,
        ),
        (dot(scene.target.position), ink::PICKING, colour::PICKING),
    ];
    for p in tool_points(&scene.tool) {
        layers.push((dot(p), ink::PICKING, colour::PICKING));
    }
    layers.push((
        Shape::Ring {
            center: scene.selected,
            inner: RING.0,
            outer: RING.1,
        },
        ink::SELECTED,
        colour::SELECTED,
    ));
    layers
}

/// The static layers painted once: (agent canvas, RGB canvas).
fn background() -> &'static (Vec<u8>, Vec<u8>) {
    static BACKGROUND: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    BACKGROUND.get_or_init(|| {
        let mut gray = vec![0u8; RENDER_SIZE * RENDER_SIZE];
        let mut rgb = vec![255u8; RENDER_SIZE * RENDER_SIZE * 3];
        for (shape, value, color) in static_layers() {
            shape.raster(|i| {
                gray[i] = value;
                rgb[3 * i..3 * i + 3].copy_from_slice(&color);
            });
        }
        (gray, rgb)
    })
}

/// For each agent pixel, the canvas pixels it covers and their area weights.
fn resample_weights() -> &'static [Vec<(usize, f32)>] {
    static WEIGHTS: OnceLock<Vec<Vec<(usize, f32)>>> = OnceLock::new();
    WEIGHTS.get_or_init(|| {
        let step = RENDER_SIZE as f32 / AGENT_SIZE as f32;
        (0..AGENT_SIZE)
            .map(|o| {
                let (start, end) = (o as f32 * step, (o + 1) as f32 * step);
                (start.floor() as usize..(end.ceil() as usize).min(RENDER_SIZE))
                    .map(|i| {
                        let overlap = (end.min(i as f32 + 1.0) - start.max(i as f32)).max(0.0);
                        (i, overlap / step)
                    })
                    .collect()
            })
            .collect()
    })
}

fn check_len(name: &'static str, buf: &[u8], expected: usize) -> Result<(), Error> {
    if buf.len() == expected {
        Ok(())
    } else {
        Err(Error::BufferLength {
            name,
            got: buf.len(),
            expected,
        })
    }
}

/// Draws the agent image into `out` (84 × 84 bytes), using `canvas` as scratch space.
pub(crate) fn agent_image(
    scene: &Scene,
    canvas: &mut Vec<u8>,
    out: &mut [u8],
) -> Result<(), Error> {
    check_len("agent image", out, AGENT_SIZE * AGENT_SIZE)?;
    canvas.clear();
    canvas.extend_from_slice(&background().0);
    for (shape, value, _) in object_layers(scene) {
        shape.raster(|i| canvas[i] = value);
    }
    let weights = resample_weights();
    let mut rows = [0.0f32; RENDER_SIZE * AGENT_SIZE];
    for r in 0..RENDER_SIZE {
        let line = &canvas[r * RENDER_SIZE..(r + 1) * RENDER_SIZE];
        for (o, w) in weights.iter().enumerate() {
            rows[r * AGENT_SIZE + o] = w.iter().map(|&(i, w)| f32::from(line[i]) * w).sum();
        }
    }
    for (orow, w) in weights.iter().enumerate() {
        for oc in 0..AGENT_SIZE {
            let v: f32 = w.iter().map(|&(i, w)| rows[i * AGENT_SIZE + oc] * w).sum();
            out[orow * AGENT_SIZE + oc] = v.round().clamp(0.0, 255.0) as u8;
        }
    }
    Ok(())
}

/// Draws the 300 × 300 RGB view into `out` (row-major, 3 bytes a pixel).
pub(crate) fn rgb_image(scene: &Scene, out: &mut [u8]) -> Result<(), Error> {
    check_len("rgb image", out, RENDER_SIZE * RENDER_SIZE * 3)?;
    out.copy_from_slice(&background().1);
    for (shape, _, color) in object_layers(scene) {
        shape.raster(|i| out[3 * i..3 * i + 3].copy_from_slice(&color));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scene() -> Scene {
        Scene {
            target: Pose::new(6.0, 0.0, 0.0),
            tool: Pose::new(-4.0, 4.0, 0.3),
            selected: Vec2::ZERO,
        }
    }

    #[test]
    fn resampling_weights_sum_to_one() {
        for w in resample_weights() {
            let total: f32 = w.iter().map(|(_, w)| w).sum();
            assert!((total - 1.0).abs() < 1e-5);
        }
    }

    fn pixel(world: Vec2) -> usize {
        let s = AGENT_SIZE as f32 / (2.0 * DOMAIN_HALF);
        let c = ((world.x + DOMAIN_HALF) * s) as usize;
        let r = ((DOMAIN_HALF - world.y) * s) as usize;
        r * AGENT_SIZE + c
    }

    #[test]
    fn the_rgb_view_tells_target_tool_goal_and_home_apart() {
        let scene = scene();
        let mut img = vec![0u8; RENDER_SIZE * RENDER_SIZE * 3];
        rgb_image(&scene, &mut img).unwrap();
        let scale = RENDER_SIZE as f32 / (2.0 * DOMAIN_HALF);
        let rgb = |p: Vec2| {
            let (c, r) = (
                ((p.x + DOMAIN_HALF) * scale) as usize,
                ((DOMAIN_HALF - p.y) * scale) as usize,
            );
            let i = 3 * (r * RENDER_SIZE + c);
            [img[i], img[i + 1], img[i + 2]]
        };
        let away_from_dots = |p: Vec2| {
            tool_points(&scene.tool)
                .iter()
                .all(|&q| (p - q).length() > 0.5)
        };
        let in_tool = (0..8000)
            .map(|k| Vec2::new(-8.0 + (k % 80) as f32 * 0.1, 1.0 + (k / 80) as f32 * 0.1))
            // Well inside (not on an edge pixel, which the rasteriser may leave to the
            // background) and away from the picking locations' dots.
            .find(|&p| {
                let inside = |d: Vec2| Shape::Tool(scene.tool).contains(p + d);
                [Vec2::ZERO, Vec2::X, -Vec2::X, Vec2::Y, -Vec2::Y]
                    .into_iter()
                    .all(|d| inside(0.15 * d))
                    && away_from_dots(p)
            })
            .expect("a point inside the tool");
        let parts = [
            rgb(Vec2::new(6.0, 0.5)),
            rgb(in_tool),
            rgb(Vec2::new(1.5, 1.5)),
            rgb(Vec2::ZERO),
            rgb(Vec2::new(13.0, -13.0)),
        ];
        assert_eq!(
            parts[..4],
            [
                colour::TARGET,
                colour::TOOL,
                colour::GOAL_AREA,
                colour::HOME
            ]
        );
        for (i, a) in parts.iter().enumerate() {
            for b in &parts[i + 1..] {
                assert_ne!(a, b, "two parts share a colour");
            }
        }
    }

    #[test]
    fn empty_space_is_zero_and_objects_are_not() {
        let mut canvas = Vec::new();
        let mut img = vec![0u8; AGENT_SIZE * AGENT_SIZE];
        agent_image(&scene(), &mut canvas, &mut img).unwrap();
        assert_eq!(img[pixel(Vec2::new(13.0, -13.0))], 0);
        assert!(img[pixel(Vec2::new(6.0, 0.25))] > 100, "target visible");
        assert!(
            img[pixel(Vec2::new(0.0, RANGE_RADIUS))] > 0,
            "range border visible"
        );
        assert!(
            img[pixel(Vec2::new(GOAL_RADIUS, 0.0))] > 0,
            "goal border visible"
        );
    }

    #[test]
    fn the_selected_location_changes_the_image() {
        let mut canvas = Vec::new();
        let mut a = vec![0u8; AGENT_SIZE * AGENT_SIZE];
        let mut b = a.clone();
        let mut s = scene();
        agent_image(&s, &mut canvas, &mut a).unwrap();
        s.selected = s.target.position;
        agent_image(&s, &mut canvas, &mut b).unwrap();
        assert_ne!(a, b);
    }

    #[test]
    fn wrong_buffer_sizes_are_errors() {
        let mut canvas = Vec::new();
        assert!(agent_image(&scene(), &mut canvas, &mut [0u8; 10]).is_err());
        assert!(rgb_image(&scene(), &mut [0u8; 10]).is_err());
    }
}

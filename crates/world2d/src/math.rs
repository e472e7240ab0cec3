//! The 2D vector type (glam's, as used by rapier2d) and the few helpers we need on it.

pub use rapier2d::math::Vector as Vec2;

/// Rotates `v` by `angle` radians.
#[must_use]
pub fn rotate(v: Vec2, angle: f32) -> Vec2 {
    let (s, c) = angle.sin_cos();
    Vec2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// `v / |v|`, or `None` when `v` is too short to define a direction.
#[must_use]
pub fn direction(v: Vec2) -> Option<Vec2> {
    let len = v.length();
    (len > 1e-6 && len.is_finite()).then(|| v / len)
}

/// `v` rotated by +90°.
#[must_use]
pub fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// `angle` wrapped into (−π, π].
#[must_use]
pub fn wrap_angle(angle: f32) -> f32 {
    use std::f32::consts::{PI, TAU};
    let a = (angle + PI).rem_euclid(TAU) - PI;
    if a <= -PI { a + TAU } else { a }
}

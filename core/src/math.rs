//! The one place that names the linear-algebra types.
//!
//! Every other module imports [`Real`] and [`Vec3`] from here, so swapping
//! the glam version (or the float width) touches one file. All square roots
//! go through `libm`, so native and wasm32 builds give bit-identical results.

pub use glam::{Vec2, Vec3};

/// The scalar type of the simulation: metres, seconds, rewards.
pub type Real = f32;

/// The square root of 2.
pub const SQRT_2: Real = core::f32::consts::SQRT_2;

/// Square root through libm (correctly rounded on every target).
#[inline]
pub fn sqrt(x: Real) -> Real {
    libm::sqrtf(x)
}

/// Euclidean length of a 3-vector, through [`sqrt`].
#[inline]
pub fn length(v: Vec3) -> Real {
    sqrt(v.dot(v))
}

/// Euclidean distance between two points, through [`sqrt`].
#[inline]
pub fn distance(a: Vec3, b: Vec3) -> Real {
    length(a - b)
}

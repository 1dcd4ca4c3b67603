//! # hotfrac-core
//!
//! The small shared vocabulary of every hotfrac crate: the scalar type [`Real`] (always `f64`,
//! MODEL §0), the 2D vector [`Vec2`] (glam's `DVec2`, the glam version parry2d-f64 uses), a
//! counter-based random stream [`rng::Stream`] that makes every random choice reproducible for
//! any thread count, and the in-memory record of a run ([`record`]) that the coupler fills and the
//! `hotfrac-io` crate writes to disk.
//!
//! ## Units
//! SI inside every crate: metres, seconds, kilograms, newtons **per metre of thickness** (2D discs
//! of thickness t = 1 m, MODEL §0), pascals. Temperatures are °C. Reported stresses are
//! compression positive.
//!
//! ```
//! use hotfrac_core::{rng::Stream, Vec2};
//! let mut a = Stream::new(42, "radii");
//! let mut b = Stream::new(42, "radii");
//! assert_eq!(a.next_f64(), b.next_f64());
//! let v = Vec2::new(3.0, 4.0);
//! assert_eq!(v.length(), 5.0);
//! ```

pub mod record;
pub mod rng;

/// The scalar type of all state and kernels (MODEL §0: f64 everywhere).
pub type Real = f64;

/// The 2D vector type (glam `DVec2`).
pub type Vec2 = glam::DVec2;

/// Thickness of the 2D discs in metres (MODEL §0).
pub const THICKNESS: Real = 1.0;

/// Room temperature in °C, the reference of thermal expansion (Eq. 8).
pub const ROOM_TEMPERATURE_C: Real = 25.0;

/// A vector perpendicular to `v` (rotated +90°).
#[inline(always)]
pub fn perp(v: Vec2) -> Vec2 {
    Vec2::new(-v.y, v.x)
}

/// 2D cross product `a × b` (the z component).
#[inline(always)]
pub fn cross(a: Vec2, b: Vec2) -> Real {
    a.x * b.y - a.y * b.x
}

//! Closed-form geometric queries: overlap tests, push-out vectors and
//! horizontal sphere casts.
//!
//! The environment only ever casts *horizontal* rays (world-frame, y fixed),
//! which turns every sphere cast into a 2-D problem: at the ray's height a
//! box grown by the cast radius `r` cuts the plane in a rectangle rounded by
//! a disc of radius `sqrt(r^2 - dy^2)`, and a sphere in a disc. Ray versus
//! rounded rectangle is two slab tests and four circle tests, which keeps the
//! 45 casts of a 5-UAV step in a few microseconds. (A generic GJK shape cast,
//! as in parry, answers the same question an order of magnitude slower.)

use crate::math::{Real, Vec2, Vec3, sqrt};

/// An axis-aligned box, in metres, world frame.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Aabb {
    /// Smallest corner.
    pub min: Vec3,
    /// Largest corner.
    pub max: Vec3,
}

impl Aabb {
    /// The box centred at `center` with half extents `half`.
    pub fn from_center(center: Vec3, half: Vec3) -> Self {
        Self { min: center - half, max: center + half }
    }

    /// Centre of the box.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }

    /// The point of the box nearest to `p` (`p` itself when inside).
    #[inline]
    pub fn closest_point(&self, p: Vec3) -> Vec3 {
        p.clamp(self.min, self.max)
    }

    /// Squared distance from `p` to the box (0 inside).
    #[inline]
    pub fn distance_squared(&self, p: Vec3) -> Real {
        let d = p - self.closest_point(p);
        d.dot(d)
    }

    /// Whether this box and `other` overlap (touching counts).
    #[inline]
    pub fn intersects(&self, other: &Aabb) -> bool {
        self.min.cmple(other.max).all() && other.min.cmple(self.max).all()
    }
}

/// How far and in which direction to move a sphere out of a box.
///
/// Returns `None` when the sphere (centre `c`, radius `r`) does not
/// penetrate the box; otherwise the unit normal pointing out of the box and
/// the penetration depth. A centre inside the box leaves through the nearest
/// face.
pub fn sphere_box_push(c: Vec3, r: Real, b: &Aabb) -> Option<(Vec3, Real)> {
    let q = b.closest_point(c);
    let d = c - q;
    let d2 = d.dot(d);
    if d2 >= r * r {
        return None;
    }
    if d2 > 0.0 {
        let len = sqrt(d2);
        return Some((d / len, r - len));
    }
    // Centre inside: leave through the face with the least depth.
    let to_min = c - b.min;
    let to_max = b.max - c;
    let faces = [
        (to_min.x, Vec3::NEG_X),
        (to_max.x, Vec3::X),
        (to_min.y, Vec3::NEG_Y),
        (to_max.y, Vec3::Y),
        (to_min.z, Vec3::NEG_Z),
        (to_max.z, Vec3::Z),
    ];
    let mut best = faces[0];
    for f in &faces[1..] {
        if f.0 < best.0 {
            best = *f;
        }
    }
    Some((best.1, best.0 + r))
}

/// Entry parameter of the ray `o + t d` (`t >= 0`) into the 2-D rectangle
/// `[min, max]`; `Some(0)` when `o` is inside.
#[inline]
fn ray_rect(o: Vec2, d: Vec2, min: Vec2, max: Vec2) -> Option<Real> {
    let mut t0: Real = 0.0;
    let mut t1 = Real::INFINITY;
    for (oi, di, lo, hi) in [(o.x, d.x, min.x, max.x), (o.y, d.y, min.y, max.y)] {
        if di == 0.0 {
            if oi < lo || oi > hi {
                return None;
            }
        } else {
            let inv = 1.0 / di;
            let (mut ta, mut tb) = ((lo - oi) * inv, (hi - oi) * inv);
            if ta > tb {
                core::mem::swap(&mut ta, &mut tb);
            }
            t0 = t0.max(ta);
            t1 = t1.min(tb);
            if t0 > t1 {
                return None;
            }
        }
    }
    Some(t0)
}

/// Entry parameter of the ray `o + t d` (unit `d`, `t >= 0`) into the disc of
/// radius `r` at `c`; `Some(0)` when `o` is inside.
#[inline]
fn ray_disc(o: Vec2, d: Vec2, c: Vec2, r: Real) -> Option<Real> {
    let m = o - c;
    let cc = m.dot(m) - r * r;
    if cc <= 0.0 {
        return Some(0.0);
    }
    let b = m.dot(d);
    if b >= 0.0 {
        return None;
    }
    let disc = b * b - cc;
    if disc < 0.0 {
        return None;
    }
    Some(-b - sqrt(disc))
}

#[inline]
fn xz(v: Vec3) -> Vec2 {
    Vec2::new(v.x, v.z)
}

#[inline]
fn min_opt(a: Option<Real>, b: Option<Real>) -> Option<Real> {
    match (a, b) {
        (Some(x), Some(y)) => Some(x.min(y)),
        (x, None) => x,
        (None, y) => y,
    }
}

/// Distance a sphere of radius `r` travels from `origin` along the
/// horizontal unit direction `dir` (`dir.y == 0`) before it touches the box,
/// if that happens within `max_dist`. `Some(0)` when it starts overlapping.
pub fn sphere_cast_box(origin: Vec3, dir: Vec3, r: Real, max_dist: Real, b: &Aabb) -> Option<Real> {
    let dy = if origin.y < b.min.y {
        b.min.y - origin.y
    } else if origin.y > b.max.y {
        origin.y - b.max.y
    } else {
        0.0
    };
    if dy >= r {
        return None;
    }
    let rr = sqrt(r * r - dy * dy);
    let (o, d) = (xz(origin), xz(dir));
    let (lo, hi) = (xz(b.min), xz(b.max));
    // Cheap reject: the rectangle grown by rr on both axes contains the
    // rounded rectangle.
    let grown = Vec2::splat(rr);
    let coarse = ray_rect(o, d, lo - grown, hi + grown)?;
    if coarse > max_dist {
        return None;
    }
    // The rounded rectangle is the union of two grown rectangles and four
    // corner discs; the ray enters the union where it enters the first piece.
    let gx = Vec2::new(rr, 0.0);
    let gz = Vec2::new(0.0, rr);
    let mut t = min_opt(ray_rect(o, d, lo - gx, hi + gx), ray_rect(o, d, lo - gz, hi + gz));
    for c in [lo, hi, Vec2::new(lo.x, hi.y), Vec2::new(hi.x, lo.y)] {
        t = min_opt(t, ray_disc(o, d, c, rr));
    }
    t.filter(|&t| t <= max_dist)
}

/// Distance a sphere of radius `r` travels from `origin` along the
/// horizontal unit direction `dir` before it touches the sphere of radius
/// `radius` at `center`, if within `max_dist`. `Some(0)` when overlapping.
pub fn sphere_cast_sphere(
    origin: Vec3,
    dir: Vec3,
    r: Real,
    max_dist: Real,
    center: Vec3,
    radius: Real,
) -> Option<Real> {
    let sum = r + radius;
    let dy = origin.y - center.y;
    let planar = sum * sum - dy * dy;
    if planar <= 0.0 {
        return None;
    }
    ray_disc(xz(origin), xz(dir), xz(center), sqrt(planar)).filter(|&t| t <= max_dist)
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn unit_box() -> Aabb {
        Aabb::from_center(Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.5, 1.0, 0.5))
    }

    #[test]
    fn face_hit_distance_is_gap_minus_radius() {
        // Ray along +x from x = -3 at mid height: the box face is at x = -0.5,
        // the sphere of radius 0.195 touches it after 2.5 - 0.195 m.
        let t = sphere_cast_box(Vec3::new(-3.0, 1.0, 0.0), Vec3::X, 0.195, 3.25, &unit_box());
        assert!((t.unwrap() - 2.305).abs() < 1e-6, "{t:?}");
    }

    #[test]
    fn grazing_the_top_edge_uses_the_reduced_radius() {
        // 0.1 m above the top (y = 2): cross-section radius sqrt(0.195^2 - 0.1^2).
        let t = sphere_cast_box(Vec3::new(-3.0, 2.1, 0.0), Vec3::X, 0.195, 3.25, &unit_box()).unwrap();
        let rr = (0.195f32 * 0.195 - 0.01).sqrt();
        assert!((t - (2.5 - rr)).abs() < 1e-6, "{t}");
        assert_eq!(sphere_cast_box(Vec3::new(-3.0, 2.2, 0.0), Vec3::X, 0.195, 3.25, &unit_box()), None);
    }

    #[test]
    fn misses_and_range_limit() {
        let b = unit_box();
        assert_eq!(sphere_cast_box(Vec3::new(-3.0, 1.0, 0.0), Vec3::NEG_X, 0.195, 3.25, &b), None);
        assert_eq!(sphere_cast_box(Vec3::new(-5.0, 1.0, 0.0), Vec3::X, 0.195, 3.25, &b), None);
        assert_eq!(sphere_cast_box(Vec3::new(-3.0, 1.0, 0.8), Vec3::X, 0.195, 3.25, &b), None);
        assert_eq!(sphere_cast_box(Vec3::new(0.0, 1.0, 0.0), Vec3::X, 0.195, 3.25, &b), Some(0.0));
    }

    #[test]
    fn sphere_cast_against_sphere() {
        let t = sphere_cast_sphere(Vec3::ZERO, Vec3::Z, 0.195, 3.25, Vec3::new(0.0, 0.0, 2.0), 0.42).unwrap();
        assert!((t - (2.0 - 0.615)).abs() < 1e-6);
        assert_eq!(sphere_cast_sphere(Vec3::ZERO, Vec3::NEG_Z, 0.195, 3.25, Vec3::new(0.0, 0.0, 2.0), 0.42), None);
        assert_eq!(sphere_cast_sphere(Vec3::ZERO, Vec3::Z, 0.195, 3.25, Vec3::new(0.0, 0.7, 2.0), 0.42), None);
    }

    #[test]
    fn push_out_of_a_face_and_from_inside() {
        let b = unit_box();
        let (n, depth) = sphere_box_push(Vec3::new(-0.8, 1.0, 0.0), 0.42, &b).unwrap();
        assert_eq!(n, Vec3::NEG_X);
        assert!((depth - 0.12).abs() < 1e-6);
        let (n, depth) = sphere_box_push(Vec3::new(0.0, 1.9, 0.0), 0.42, &b).unwrap();
        assert_eq!(n, Vec3::Y);
        assert!((depth - 0.52).abs() < 1e-6);
        assert_eq!(sphere_box_push(Vec3::new(-1.0, 1.0, 0.0), 0.42, &b), None);
    }

    /// Reference answer: march the sphere in 1 mm steps and test overlap.
    fn marched(origin: Vec3, dir: Vec3, r: f32, max: f32, b: &Aabb) -> Option<f32> {
        let mut t = 0.0;
        while t <= max {
            if b.distance_squared(origin + dir * t) <= r * r {
                return Some(t);
            }
            t += 0.001;
        }
        None
    }

    proptest! {
        #[test]
        fn sphere_cast_box_matches_marching(
            ox in -4.0f32..4.0, oy in -0.5f32..3.0, oz in -4.0f32..4.0, angle in 0.0f32..core::f32::consts::TAU,
        ) {
            let origin = Vec3::new(ox, oy, oz);
            let dir = Vec3::new(angle.cos(), 0.0, angle.sin());
            let b = unit_box();
            let fast = sphere_cast_box(origin, dir, 0.195, 3.25, &b);
            let slow = marched(origin, dir, 0.195, 3.25, &b);
            match (fast, slow) {
                (Some(f), Some(s)) => prop_assert!((f - s).abs() < 2e-3, "fast {f} slow {s}"),
                (None, None) => {}
                // Tangent rays may differ by the marching resolution.
                (Some(f), None) => prop_assert!(marched(origin, dir, 0.197, 3.26, &b).is_some(), "fast {f}"),
                (None, Some(s)) => prop_assert!(marched(origin, dir, 0.193, 3.24, &b).is_none(), "slow {s}"),
            }
        }
    }
}

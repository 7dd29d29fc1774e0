//! The exact distance between two boxes, in f64.
//!
//! Why not parry's: measured on parry3d 0.31.1 (f32), with a finger-size box (2 × 1.2 × 7 cm)
//! above a 10 × 10 × 1 m slab and their edges parallel — the usual case, since an arm's pitch
//! joints keep a finger's edges parallel to a table's — its cuboid–cuboid distance is more
//! than 0.1 mm off in 9.7 % of 100 000 poses, and up to 70 mm too far (it reads 13.9 mm where
//! the gap is 3.7 mm at the pose the clearance guard's unit test reaches); its GJK is off by
//! up to 4.5 m on nearly parallel poses. A distance read too far lets the guard drive a link
//! into its margin. Here every box pair is measured from its features: the distance between
//! two disjoint convex polyhedra is reached at a vertex of one against the other or between
//! two edges, so it is the least of 16 vertex–box and 144 edge–edge distances (each exact);
//! a separating-axis test says first whether they overlap (distance 0). It costs more than
//! parry's: the clearance query of a tick (`cargo bench --bench clearance`, assist6 against a
//! table, a floor and two keep-out boxes) went from 4.8 to 5.5 µs median, 15.6 to 32 µs p99.

use nalgebra::{Point3, Vector3};

use super::Pose;

/// The distance (m) between box `a` (half-extents `ha`, placed at `world_from_a`) and box `b`;
/// 0 when they touch or overlap.
pub fn box_box_distance(
    world_from_a: &Pose,
    ha: &Vector3<f64>,
    world_from_b: &Pose,
    hb: &Vector3<f64>,
) -> f64 {
    let a = Placed::new(world_from_a, ha);
    let b = Placed::new(world_from_b, hb);
    if overlap(&a, &b) {
        return 0.0;
    }
    let mut best = f64::INFINITY;
    for v in a.vertices() {
        best = best.min(b.point_distance(&v));
    }
    for v in b.vertices() {
        best = best.min(a.point_distance(&v));
    }
    let (ea, eb) = (a.edges(), b.edges());
    for (p0, p1) in &ea {
        for (q0, q1) in &eb {
            best = best.min(segment_segment(p0, p1, q0, q1));
        }
    }
    best
}

/// A box in the world: centre, axes (unit columns) and half-extents.
struct Placed {
    center: Point3<f64>,
    axes: [Vector3<f64>; 3],
    half: Vector3<f64>,
    world_from_box: Pose,
}

impl Placed {
    fn new(world_from_box: &Pose, half: &Vector3<f64>) -> Self {
        let r = world_from_box.rotation.to_rotation_matrix();
        Self {
            center: Point3::from(world_from_box.translation.vector),
            axes: [0, 1, 2].map(|i| r.matrix().column(i).into_owned()),
            half: half.map(f64::abs),
            world_from_box: *world_from_box,
        }
    }

    fn corner(&self, signs: [f64; 3]) -> Point3<f64> {
        self.center
            + self.axes[0] * (signs[0] * self.half.x)
            + self.axes[1] * (signs[1] * self.half.y)
            + self.axes[2] * (signs[2] * self.half.z)
    }

    fn vertices(&self) -> [Point3<f64>; 8] {
        std::array::from_fn(|i| {
            let s = |bit: usize| if i >> bit & 1 == 1 { 1.0 } else { -1.0 };
            self.corner([s(0), s(1), s(2)])
        })
    }

    /// The 12 edges: for each axis, the 4 edges along it.
    fn edges(&self) -> [(Point3<f64>, Point3<f64>); 12] {
        std::array::from_fn(|k| {
            let (axis, side) = (k / 4, k % 4);
            let (u, w) = ((axis + 1) % 3, (axis + 2) % 3);
            let sign = |bit: usize| if side >> bit & 1 == 1 { 1.0 } else { -1.0 };
            let mut lo = [0.0; 3];
            lo[u] = sign(0);
            lo[w] = sign(1);
            lo[axis] = -1.0;
            let mut hi = lo;
            hi[axis] = 1.0;
            (self.corner(lo), self.corner(hi))
        })
    }

    /// Distance from a world point to the box (0 inside).
    fn point_distance(&self, p: &Point3<f64>) -> f64 {
        let local = self.world_from_box.inverse_transform_point(p);
        let outside = Vector3::new(
            (local.x.abs() - self.half.x).max(0.0),
            (local.y.abs() - self.half.y).max(0.0),
            (local.z.abs() - self.half.z).max(0.0),
        );
        outside.norm()
    }

    /// Half the box's extent along unit axis `n`.
    fn radius_along(&self, n: &Vector3<f64>) -> f64 {
        (0..3)
            .map(|i| self.half[i] * self.axes[i].dot(n).abs())
            .sum()
    }
}

/// Whether the boxes overlap: no separating axis among the 15 candidates (the near-zero cross
/// products of parallel edges are skipped: a face axis separates whatever they would).
fn overlap(a: &Placed, b: &Placed) -> bool {
    let d = b.center - a.center;
    let within = |n: &Vector3<f64>| d.dot(n).abs() <= a.radius_along(n) + b.radius_along(n);
    if !a.axes.iter().chain(&b.axes).all(within) {
        return false;
    }
    a.axes.iter().all(|x| {
        b.axes.iter().all(|y| {
            let c = x.cross(y);
            c.norm() <= 1e-9 || within(&c.normalize())
        })
    })
}

/// The distance between segments p0–p1 and q0–q1 (Ericson, Real-Time Collision Detection,
/// 5.1.9), parallel and degenerate segments included.
fn segment_segment(p0: &Point3<f64>, p1: &Point3<f64>, q0: &Point3<f64>, q1: &Point3<f64>) -> f64 {
    let (d1, d2, r) = (p1 - p0, q1 - q0, p0 - q0);
    let (a, e, f) = (d1.dot(&d1), d2.dot(&d2), d2.dot(&r));
    const EPS: f64 = 1e-18;
    let (s, t) = if a <= EPS && e <= EPS {
        (0.0, 0.0)
    } else if a <= EPS {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(&r);
        if e <= EPS {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(&d2);
            let denom = a * e - b * b;
            let mut s = if denom > EPS * a * e {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    ((p0 + d1 * s) - (q0 + d2 * t)).norm()
}

#[cfg(test)]
mod tests {
    use nalgebra::{Translation3, UnitQuaternion};
    use rand::{Rng, SeedableRng};

    use super::*;

    fn slab() -> (Pose, Vector3<f64>) {
        (
            Pose::translation(0.0, 0.0, -0.5),
            Vector3::new(5.0, 5.0, 0.5),
        )
    }

    /// A finger-size box turned by `rot`, its lowest corner `gap` above the slab's top (z = 0).
    fn finger_above(rot: UnitQuaternion<f64>, x: f64, gap: f64) -> Pose {
        let half = Vector3::new(0.01, 0.006, 0.035);
        let low = Placed::new(&Pose::from_parts(Translation3::identity(), rot), &half)
            .vertices()
            .iter()
            .map(|v| v.z)
            .fold(f64::INFINITY, f64::min);
        Pose::from_parts(Translation3::new(x, 0.3, gap - low), rot)
    }

    #[test]
    fn a_pitched_finger_over_a_slab_reads_its_gap_where_parry_did_not() {
        // parry3d 0.31.1's cuboid-cuboid distance was off by > 0.1 mm in 9.7 % of these poses.
        let (slab_pose, slab_half) = slab();
        let half = Vector3::new(0.01, 0.006, 0.035);
        let mut rng = rand::rngs::StdRng::seed_from_u64(1);
        let mut worst = 0.0f64;
        for _ in 0..20_000 {
            let pitch = rng.random_range(-3.2..3.2);
            let gap = rng.random_range(0.001..0.05);
            let x = rng.random_range(-1.0..1.0);
            let finger = finger_above(UnitQuaternion::from_euler_angles(0.0, pitch, 0.0), x, gap);
            let d = box_box_distance(&finger, &half, &slab_pose, &slab_half);
            worst = worst.max((d - gap).abs());
        }
        assert!(worst < 1e-9, "off by {worst} m");
    }

    #[test]
    fn turned_boxes_match_the_closest_of_their_sampled_surfaces() {
        // A brute-force oracle: points on a fine grid over both surfaces bound the distance
        // from above, within the grid's spacing.
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        for _ in 0..40 {
            let half_a = Vector3::new(0.05, 0.03, 0.02);
            let half_b = Vector3::new(0.04, 0.06, 0.01);
            let rot = |rng: &mut rand::rngs::StdRng| {
                UnitQuaternion::from_euler_angles(
                    rng.random_range(-3.0..3.0),
                    rng.random_range(-1.5..1.5),
                    rng.random_range(-3.0..3.0),
                )
            };
            let a = Pose::from_parts(Translation3::identity(), rot(&mut rng));
            let offset = Vector3::new(
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
                rng.random_range(-0.2..0.2),
            );
            let b = Pose::from_parts(Translation3::from(offset), rot(&mut rng));
            let d = box_box_distance(&a, &half_a, &b, &half_b);
            let sampled = sampled_distance(&a, &half_a, &b, &half_b, 12);
            let spacing = 2.0 * 0.06 / 12.0;
            assert!(d <= sampled + 1e-12, "{d} > sampled {sampled}");
            assert!(
                sampled - d <= 2.0 * spacing,
                "{d} vs sampled {sampled} (spacing {spacing})"
            );
        }
    }

    fn surface_points(p: &Pose, h: &Vector3<f64>, n: usize) -> Vec<Point3<f64>> {
        let mut out = Vec::new();
        let g = |k: usize| -1.0 + 2.0 * k as f64 / n as f64;
        for axis in 0..3 {
            for side in [-1.0, 1.0] {
                for i in 0..=n {
                    for j in 0..=n {
                        let mut c = [0.0; 3];
                        c[axis] = side;
                        c[(axis + 1) % 3] = g(i);
                        c[(axis + 2) % 3] = g(j);
                        out.push(p * Point3::new(c[0] * h.x, c[1] * h.y, c[2] * h.z));
                    }
                }
            }
        }
        out
    }

    fn sampled_distance(a: &Pose, ha: &Vector3<f64>, b: &Pose, hb: &Vector3<f64>, n: usize) -> f64 {
        let (pa, pb) = (surface_points(a, ha, n), surface_points(b, hb, n));
        if overlap(&Placed::new(a, ha), &Placed::new(b, hb)) {
            return 0.0;
        }
        let mut best = f64::INFINITY;
        for p in &pa {
            for q in &pb {
                best = best.min((p - q).norm());
            }
        }
        best
    }

    #[test]
    fn overlapping_and_touching_boxes_are_at_zero() {
        let h = Vector3::new(0.1, 0.1, 0.1);
        let a = Pose::identity();
        let crossed = Pose::from_parts(
            Translation3::new(0.15, 0.0, 0.0),
            UnitQuaternion::from_euler_angles(0.3, 0.4, 0.5),
        );
        assert_eq!(box_box_distance(&a, &h, &crossed, &h), 0.0);
        let touching = Pose::translation(0.2, 0.0, 0.0);
        assert!(box_box_distance(&a, &h, &touching, &h) < 1e-12);
        let apart = Pose::translation(0.3, 0.05, 0.0);
        assert!((box_box_distance(&a, &h, &apart, &h) - 0.1).abs() < 1e-12);
        // Edge to edge: b turned 45° about z and about x, 0.5 m up the diagonal.
        let edge = Pose::from_parts(
            Translation3::new(0.0, 0.0, 0.5),
            UnitQuaternion::from_euler_angles(std::f64::consts::FRAC_PI_4, 0.0, 0.0),
        );
        let d = box_box_distance(&a, &h, &edge, &h);
        assert!((d - (0.5 - 0.1 - 0.1 * 2f64.sqrt())).abs() < 1e-12, "{d}");
    }
}

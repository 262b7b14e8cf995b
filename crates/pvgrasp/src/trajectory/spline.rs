//! The curves the trajectories are made of: uniform cubic B-spline segments (C² where they
//! join) and the quintic blend of the closing phase (zero speed and acceleration at both ends).

use nalgebra::{SVector, UnitQuaternion, Vector4};

/// The four uniform cubic B-spline basis weights at s ∈ [0, 1] of a segment.
pub fn bspline_weights(s: f64) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        (1.0 - s).powi(3) / 6.0,
        (3.0 * s3 - 6.0 * s2 + 4.0) / 6.0,
        (-3.0 * s3 + 3.0 * s2 + 3.0 * s + 1.0) / 6.0,
        s3 / 6.0,
    ]
}

/// The point at s ∈ [0, 1] of the uniform cubic B-spline segment with control points `p`.
pub fn bspline<const D: usize>(p: [&SVector<f64, D>; 4], s: f64) -> SVector<f64, D> {
    let w = bspline_weights(s);
    p[0] * w[0] + p[1] * w[1] + p[2] * w[2] + p[3] * w[3]
}

/// The rotation at s of the B-spline segment with control rotations `q`: the weighted sum of
/// the quaternions (each turned to the first one's hemisphere), normalised. Smooth, and exact
/// at a repeated control rotation.
pub fn bspline_rotation(q: [&UnitQuaternion<f64>; 4], s: f64) -> UnitQuaternion<f64> {
    let w = bspline_weights(s);
    let first: Vector4<f64> = q[0].coords;
    let sum: Vector4<f64> = q
        .iter()
        .zip(w)
        .map(|(r, w)| {
            let c = r.coords;
            if c.dot(&first) < 0.0 {
                -c * w
            } else {
                c * w
            }
        })
        .sum();
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::from(sum))
}

/// The quintic blend 10τ³ − 15τ⁴ + 6τ⁵ from 0 at τ = 0 to 1 at τ = 1, with zero first and
/// second derivatives at both ends.
pub fn quintic(tau: f64) -> f64 {
    let t = tau.clamp(0.0, 1.0);
    t * t * t * (10.0 + t * (-15.0 + 6.0 * t))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Vec3;

    #[test]
    fn the_weights_sum_to_one_and_a_repeated_point_is_met_at_rest() {
        for k in 0..=10 {
            let w = bspline_weights(k as f64 / 10.0);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // three equal control points: the segment that ends on them ends there, at rest
        let a = Vec3::new(0.0, 0.0, 0.0);
        let b = Vec3::new(0.01, 0.02, 0.0);
        let end = bspline([&a, &b, &b, &b], 1.0);
        assert!((end - b).norm() < 1e-12);
        let h = 1e-5;
        let speed = (bspline([&a, &b, &b, &b], 1.0) - bspline([&a, &b, &b, &b], 1.0 - h)) / h;
        assert!(speed.norm() < 1e-6, "{speed}");
    }

    #[test]
    fn segments_join_with_continuous_speed_and_acceleration() {
        let p: Vec<Vec3> = (0..6)
            .map(|k| Vec3::new(k as f64, (k * k) as f64 * 0.1, (k as f64).sin()))
            .collect();
        let at = |j: usize, s: f64| bspline([&p[j], &p[j + 1], &p[j + 2], &p[j + 3]], s);
        let h = 1e-4;
        let d1 = |j: usize, s: f64| (at(j, s + h) - at(j, s - h)) / (2.0 * h);
        let d2 = |j: usize, s: f64| (at(j, s + h) - at(j, s) * 2.0 + at(j, s - h)) / (h * h);
        // segment j at s = 1 against segment j + 1 at s = 0 (evaluated just inside each)
        for j in 0..2 {
            assert!((at(j, 1.0) - at(j + 1, 0.0)).norm() < 1e-12);
            assert!((d1(j, 1.0) - d1(j + 1, 0.0)).norm() < 1e-6);
            assert!((d2(j, 1.0) - d2(j + 1, 0.0)).norm() < 1e-3);
        }
    }

    #[test]
    fn the_quintic_starts_and_ends_at_rest() {
        let h = 1e-5;
        for t in [0.0, 1.0] {
            let v = (quintic(t + h) - quintic(t - h)) / (2.0 * h);
            assert!(v.abs() < 1e-6);
        }
        assert_eq!(quintic(0.0), 0.0);
        assert_eq!(quintic(1.0), 1.0);
        assert!((quintic(0.5) - 0.5).abs() < 1e-12);
    }
}

//! The hand's rigid motion once the grasp is closed: lift, then shake, then hold still.
//!
//! M(t) maps the closed hand (palm, fingertip targets, links) at the start of the lift to where
//! it is t seconds later (world frame, +z up). Lift: up by `lift_height` along +z with a
//! quintic smoothstep over `lift_time`. Shake: translations d_k = A e(τ) sin(ωτ + 2πk/3) along
//! x, y, z and rotations θ_k = Θ e(τ) sin(ωτ + 2πk/3 + π/2) about axes through the grasp centre
//! parallel to x, y, z (ω = 2π f), all at once for `duration`; e(τ) ramps from 0 to 1 over the
//! first `ramp` seconds and back over the last, so that the motion starts and ends at rest.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

/// The shake (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shake {
    /// A (m): the translation amplitude along each axis.
    pub amplitude: f64,
    /// Θ (rad): the rotation amplitude about each axis.
    pub angle: f64,
    /// f (Hz).
    pub frequency: f64,
    /// The shake's length (s), and its ramps in and out (s).
    pub duration: f64,
    pub ramp: f64,
}

impl Default for Shake {
    /// ±3 cm and ±15° at 2 Hz for 3 s (issue: "at about 2 Hz, for 3 s in all").
    fn default() -> Self {
        Self {
            amplitude: 0.03,
            angle: 15f64.to_radians(),
            frequency: 2.0,
            duration: 3.0,
            ramp: 0.25,
        }
    }
}

/// Lift, shake and hold (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HandMotion {
    /// How high (m) and in how long (s) the hand lifts.
    pub lift_height: f64,
    pub lift_time: f64,
    pub shake: Shake,
    /// How long the hand holds still after the shake (s).
    pub hold_time: f64,
    /// The grasp centre the rotations turn about (m, world frame, before the lift).
    pub center: Vector3<f64>,
}

impl HandMotion {
    /// When the shake starts and when the motion ends (s from the lift's start).
    pub fn shake_start(&self) -> f64 {
        self.lift_time
    }

    pub fn end(&self) -> f64 {
        self.lift_time + self.shake.duration + self.hold_time
    }

    /// M(t), t seconds after the lift's start (clamped to the motion).
    pub fn at(&self, t: f64) -> Isometry3<f64> {
        let t = t.clamp(0.0, self.end());
        let lift = self.lift_height * smoothstep(t / self.lift_time.max(1e-9));
        let tau = t - self.lift_time;
        let s = &self.shake;
        let (mut d, mut theta) = (Vector3::zeros(), Vector3::zeros());
        if tau > 0.0 && tau < s.duration {
            let e = smoothstep(tau / s.ramp) * smoothstep((s.duration - tau) / s.ramp);
            let w = std::f64::consts::TAU * s.frequency;
            for k in 0..3 {
                let phase = std::f64::consts::TAU * k as f64 / 3.0;
                d[k] = s.amplitude * e * (w * tau + phase).sin();
                theta[k] = s.angle * e * (w * tau + phase + std::f64::consts::FRAC_PI_2).sin();
            }
        }
        let turn = UnitQuaternion::from_scaled_axis(theta);
        let to_center = Translation3::from(self.center);
        Translation3::from(Vector3::new(0.0, 0.0, lift) + d)
            * to_center
            * Isometry3::from_parts(Translation3::identity(), turn)
            * to_center.inverse()
    }
}

/// The quintic smoothstep 6x⁵ − 15x⁴ + 10x³ of x clamped to [0, 1]: zero speed and
/// acceleration at both ends.
pub fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn motion() -> HandMotion {
        HandMotion {
            lift_height: 0.1,
            lift_time: 1.0,
            shake: Shake::default(),
            hold_time: 0.5,
            center: Vector3::new(0.0, 0.0, 0.05),
        }
    }

    #[test]
    fn the_lift_ends_ten_centimetres_up_and_the_shake_reaches_its_amplitudes() {
        let m = motion();
        assert!(m.at(0.0).translation.vector.norm() < 1e-12);
        let up = m.at(1.0);
        assert!((up.translation.vector - Vector3::new(0.0, 0.0, 0.1)).norm() < 1e-12);
        let (mut reach, mut turn): (f64, f64) = (0.0, 0.0);
        let mut t = 1.0;
        while t < 4.0 {
            let rel = up.inverse() * m.at(t);
            // the grasp centre moves by d alone
            let c = nalgebra::Point3::from(m.center);
            let moved = (up.inverse() * m.at(t) * c - c).amax();
            reach = reach.max(moved);
            turn = turn.max(rel.rotation.scaled_axis().amax());
            t += 1e-3;
        }
        assert!(reach > 0.029 && reach <= 0.03 + 1e-9, "{reach}");
        assert!(
            turn > 14.5f64.to_radians() && turn < 15.5f64.to_radians(),
            "{turn}"
        );
        let end = m.at(m.end());
        assert!((end.translation.vector - up.translation.vector).norm() < 1e-12);
        assert!(end.rotation.angle() < 1e-12);
    }
}

//! Where the palm goes for the closed hand (§VI, the trajectory's closing): the fingertips
//! from δ_f off the contacts onto them, each finger only continuing from the joints it has.

use super::{Hand, IkOptions};
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3, Unit, UnitQuaternion};

/// The palm from which the fingers `fingers` reach the fingertip centres `centres` (m, world
/// frame, in their order), starting from `palm` (palm → world) and each finger's entry of
/// `joints` (one per finger of the hand; IK without restarts: a restart would find a palm the
/// fingers reach only by changing branch during the closing). The palm moves (up to 3 cm) up to
/// 20 times against the fingers' mean shortfall, each move kept while the worst finger falls
/// less short; when a finger still misses by more than 1 mm, the same from the palm turned about
/// the approach axis by up to ±20° (2.5° steps), keeping the turn that reaches best. Returns the
/// palm and its worst finger's residual (m). The search ends early once the worst finger is
/// within `enough` (m; −∞ for the best palm): the worst residual only falls as it goes on, so
/// whether the best palm is within a tolerance is whether this one is (a start's climb is kept
/// only where the hand closes on it, and most that do close early).
pub fn closing_palm(
    hand: &Hand,
    fingers: &[usize],
    palm: &Isometry3<f64>,
    centres: &[Vec3],
    joints: &[DVector<f64>],
    enough: f64,
) -> (Isometry3<f64>, f64) {
    let axis = Unit::new_normalize(palm.rotation * hand.approach_axis);
    let shift = |rotation| closing_shift(hand, fingers, palm, rotation, centres, joints);
    let (mut best, mut worst) = shift(palm.rotation);
    if worst > 1e-3 {
        for k in (-8..=8).filter(|&k| k != 0) {
            if worst <= enough {
                break;
            }
            let turn = UnitQuaternion::from_axis_angle(&axis, (2.5 * k as f64).to_radians());
            let (moved, w) = shift(turn * palm.rotation);
            if w < worst - 1e-6 {
                (best, worst) = (moved, w);
            }
        }
    }
    (best, worst)
}

/// The palm at `palm`'s origin with rotation `rotation`, moved against the fingers' mean
/// shortfall (see [`closing_palm`]), and its worst finger's residual (m).
fn closing_shift(
    hand: &Hand,
    fingers: &[usize],
    palm: &Isometry3<f64>,
    rotation: UnitQuaternion<f64>,
    centres: &[Vec3],
    joints: &[DVector<f64>],
) -> (Isometry3<f64>, f64) {
    let ik = IkOptions {
        restarts: 0,
        max_step: 0.05,
        ..IkOptions::default()
    };
    // the worst residual and the fingers' mean shortfall (world frame) with the palm at `at`
    let reach = |at: &Vec3| {
        let palm = Isometry3::from_parts(Translation3::from(*at), rotation);
        let mut joints = joints.to_vec();
        let (worst, short) = hand.reach(&palm, fingers, centres, &mut joints, &ik);
        (worst, short.iter().sum::<Vec3>() / fingers.len() as f64)
    };
    let start = palm.translation.vector;
    let mut at = start;
    let (mut worst, mut mean) = reach(&at);
    for _ in 0..20 {
        if worst <= 1e-4 {
            break;
        }
        let mut next = at - mean;
        if (next - start).norm() > 0.03 {
            next = start + (next - start) * (0.03 / (next - start).norm());
        }
        let (w, m) = reach(&next);
        if w >= worst {
            break;
        }
        (at, worst, mean) = (next, w, m);
    }
    (
        Isometry3::from_parts(Translation3::from(at), rotation),
        worst,
    )
}

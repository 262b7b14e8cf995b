//! The closing in joint space, where the straight closing has no continuous IK solution.
//!
//! §VI closes the grasp by shrinking the offset δ_f to zero along each contact's normal. Where
//! that straight path passes near a finger's abduction axis, the abduction would have to turn
//! by about π to follow it, past its limits: warm-started IK swings the abduction to its limit
//! and then jumps to the other branch (over the corpus in `eval --size 640x480`, 5 of 104
//! trajectories flipped a finger's abduction by 2.2–2.4 rad within one closing sample, and the
//! velocity limits then stretched the closing to about 20 s). For such a finger the closing
//! goes instead from the approach's last joints to the same closed joints by the quintic blend
//! in joint space (continuous, at rest at both ends), the fingertip on the curve its forward
//! kinematics traces — when that curve keeps the fingertip out of the surface at rest (by no
//! more than [`PENETRATION`]) and the finger clear of the others; else the straight closing
//! stays, flip and all.

use super::follow::JUMP;
use super::spline::quintic;
use super::TrajectorySample;
use crate::hand::{fingers_collide, Hand};
use crate::planner::SurfaceQuery;
use nalgebra::DVector;

/// How far the fingertip sphere may dip into the surface at rest on the way (m): the planner's
/// reach tolerance.
const PENETRATION: f64 = 1e-3;

/// The largest step of any joint along `path` (rad, or m for a prismatic joint).
fn largest_step<'a>(path: impl Iterator<Item = &'a DVector<f64>>) -> f64 {
    let mut last: Option<&DVector<f64>> = None;
    let mut largest: f64 = 0.0;
    for q in path {
        if let Some(p) = last {
            largest = largest.max((q - p).amax());
        }
        last = Some(q);
    }
    largest
}

/// Replaces, in `closing` (the straight closing's samples, the last one closed), the joints of
/// every grasping finger (`fingers`, hand indices in contact order) whose joints step by more
/// than [`JUMP`] on the way from `start` (its joints where the approach ends) by the blend in
/// joint space, when that path clears `surface` and the other fingers (see the module
/// documentation); the touch points follow the fingertip. Returns how many fingers it
/// replaced.
pub(super) fn close_in_joint_space(
    hand: &Hand,
    fingers: &[usize],
    start: &[DVector<f64>],
    surface: &SurfaceQuery,
    closing: &mut [TrajectorySample],
) -> usize {
    let Some(last) = closing.last() else {
        return 0;
    };
    let ends: Vec<DVector<f64>> = last.joints.clone();
    let k_max = closing.len();
    let radius = hand.fingertip_radius;
    let mut replaced = 0;
    for (i, &f) in fingers.iter().enumerate() {
        let straight = std::iter::once(&start[i]).chain(closing.iter().map(|s| &s.joints[i]));
        if largest_step(straight) <= JUMP {
            continue;
        }
        let blended: Vec<DVector<f64>> = (1..=k_max)
            .map(|k| {
                let tau = k as f64 / k_max as f64;
                &start[i] + (&ends[i] - &start[i]) * quintic(tau)
            })
            .collect();
        // the fingertip out of the surface, and the finger clear of the others, before the end;
        // its centre moving less than its clearance from one sample to the next, so that it
        // cannot pass the surface between two (it starts outside, δ_f off)
        let mut previous = hand.fingertip_in_world(&closing[0].palm, f, &start[i]);
        let clear = closing[..k_max - 1].iter().zip(&blended).all(|(s, q)| {
            let centre = hand.fingertip_in_world(&s.palm, f, q);
            let stride = (centre - std::mem::replace(&mut previous, centre)).norm();
            let configs: Vec<(usize, &DVector<f64>)> = fingers
                .iter()
                .zip(&s.joints)
                .enumerate()
                .map(|(j, (&g, qj))| (g, if j == i { q } else { qj }))
                .collect();
            stride < radius - PENETRATION
                && !surface.nearer_than(&centre, radius - PENETRATION)
                && fingers_collide(hand, &configs).is_none()
        });
        if !clear {
            continue;
        }
        for (k, (s, q)) in closing.iter_mut().zip(blended).enumerate() {
            if k + 1 < k_max {
                let centre = hand.fingertip_in_world(&s.palm, f, &q);
                s.points[i] = centre - s.normals[i] * radius;
            }
            s.joints[i] = q;
        }
        replaced += 1;
    }
    replaced
}

//! Joint paths that flip a finger, bridged in joint space: in the closing, and on the approach.
//!
//! §VI closes the grasp by shrinking the offset δ_f to zero along each contact's normal. Where
//! that straight path passes near a finger's abduction axis, the abduction would have to turn
//! by about π to follow it, past its limits: warm-started IK swings the abduction to its limit
//! and then jumps to the other branch (over the corpus in `eval --size 640x480`, 5 of 104
//! trajectories flipped a finger's abduction by 2.2–2.4 rad within one closing sample, and the
//! velocity limits then stretched the closing to about 20 s). For such a finger the closing
//! goes instead from the approach's last joints to the same closed joints by the quintic blend
//! in joint space (continuous, at rest at both ends), the fingertip on the curve its forward
//! kinematics traces ([`close_in_joint_space`]). The approach can meet the same axis (the
//! teddy's k_cm = 0 Q2 plan of `demo`: the abduction pinned on one limit, then on the other):
//! there the samples about the flip are bridged by the blend from the last joints before them
//! to the first after ([`bridge_flips`]), over the fewest samples that keep every step within
//! [`JUMP`].
//!
//! A blend is taken only where the fingertip keeps its clearance of the surface at rest (in the
//! closing, in it by no more than [`PENETRATION`]; on the approach, a quarter of δ_f off it),
//! its centre moves less than that clearance from one sample to the next (so that it cannot
//! pass the surface between two), and the finger stays clear of the others; else the IK's path
//! stays, flip and all.

use super::batch::moved_a_step;
use super::follow::JUMP;
use super::spline::quintic;
use super::{Pending, TrajectorySample};
use crate::hand::{fingers_collide, Hand};
use crate::planner::SurfaceQuery;
use crate::Vec3;
use nalgebra::DVector;

/// How far the fingertip sphere may dip into the surface at rest in the closing (m): the
/// planner's reach tolerance.
const PENETRATION: f64 = 1e-3;

/// On the approach, a joint step past [`JUMP`] is a flip where the touch point moves less than
/// this (m) from one sample to the next, over a whole step (`batch::moved_a_step`; on the
/// teddy's flip, 0.5 mm for 2.4 rad); where it moves farther, the IK follows a fast target (via
/// points far apart) and its path stays.
pub(super) const FLIP_MOVE: f64 = 1e-3;

/// The half-widths (samples each side of a flip) a bridge on the approach tries, narrowest
/// first.
const BRIDGES: [usize; 5] = [4, 8, 12, 16, 24];

/// The largest change of any joint from `a` to `b` (rad, or m for a prismatic joint), without
/// the vector `b − a` (the approach's every sample is asked).
pub(super) fn joint_step(a: &DVector<f64>, b: &DVector<f64>) -> f64 {
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (y - x).abs())
        .fold(0.0, f64::max)
}

/// The largest step of any joint along `path` (rad, or m for a prismatic joint).
fn largest_step<'a>(path: impl Iterator<Item = &'a DVector<f64>>) -> f64 {
    let mut last: Option<&DVector<f64>> = None;
    let mut largest: f64 = 0.0;
    for q in path {
        if let Some(p) = last {
            largest = largest.max(joint_step(p, q));
        }
        last = Some(q);
    }
    largest
}

/// The quintic blend from `a` to `b` at the fractions k / n, k = 1 … n.
fn blend(a: &DVector<f64>, b: &DVector<f64>, n: usize) -> Vec<DVector<f64>> {
    (1..=n)
        .map(|k| a + (b - a) * quintic(k as f64 / n as f64))
        .collect()
}

/// A finger and what its blended path must keep clear of.
struct Bridge<'a> {
    hand: &'a Hand,
    /// The grasping fingers (hand indices, contact order) and the one bridged (its place).
    fingers: &'a [usize],
    finger: usize,
    surface: &'a SurfaceQuery,
    /// The least distance of the fingertip's centre from the surface (m).
    clearance: f64,
}

impl Bridge<'_> {
    /// Whether the finger may take `path[k]` at `samples[k]` (their palms, the other fingers'
    /// joints), starting from the fingertip centre `from` (m, world frame).
    fn clear(&self, samples: &[&TrajectorySample], path: &[DVector<f64>], mut from: Vec3) -> bool {
        let (i, f) = (self.finger, self.fingers[self.finger]);
        samples.iter().zip(path).all(|(s, q)| {
            let centre = self.hand.fingertip_in_world(&s.palm, f, q);
            let stride = (centre - std::mem::replace(&mut from, centre)).norm();
            let configs: Vec<(usize, &DVector<f64>)> = self
                .fingers
                .iter()
                .zip(&s.joints)
                .enumerate()
                .map(|(j, (&g, qj))| (g, if j == i { q } else { qj }))
                .collect();
            stride < self.clearance
                && !self.surface.nearer_than(&centre, self.clearance)
                && fingers_collide(self.hand, &configs).is_none()
        })
    }

    /// Puts `q` as the finger's joints in `s`, its touch point on the fingertip.
    fn put(&self, s: &mut TrajectorySample, q: DVector<f64>) {
        let (i, f) = (self.finger, self.fingers[self.finger]);
        let centre = self.hand.fingertip_in_world(&s.palm, f, &q);
        s.points[i] = centre - s.normals[i] * self.hand.fingertip_radius;
        s.joints[i] = q;
    }
}

/// Replaces, in `closing` (the straight closing's samples, the last one closed), the joints of
/// every grasping finger (`fingers`, hand indices in contact order) whose joints step by more
/// than [`JUMP`] on the way from `start` (its joints where the approach ends) by the blend in
/// joint space, when that path clears `surface` and the other fingers (see the module
/// documentation); the touch points follow the fingertip, but for the last ones, on the
/// contacts. Returns how many fingers it replaced.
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
    let n = closing.len();
    let mut replaced = 0;
    for (i, &f) in fingers.iter().enumerate() {
        let straight = std::iter::once(&start[i]).chain(closing.iter().map(|s| &s.joints[i]));
        if largest_step(straight) <= JUMP {
            continue;
        }
        let bridge = Bridge {
            hand,
            fingers,
            finger: i,
            surface,
            clearance: hand.fingertip_radius - PENETRATION,
        };
        let path = blend(&start[i], &ends[i], n);
        let samples: Vec<&TrajectorySample> = closing[..n - 1].iter().collect();
        let from = hand.fingertip_in_world(&closing[0].palm, f, &start[i]);
        if !bridge.clear(&samples, &path[..n - 1], from) {
            continue;
        }
        for (s, q) in closing[..n - 1].iter_mut().zip(path) {
            bridge.put(s, q);
        }
        replaced += 1;
    }
    replaced
}

/// Bridges, in the approach's samples `approach`, every flip of a grasping finger (a step of
/// its joints by more than [`JUMP`] for a touch point moving less than [`FLIP_MOVE`]): the
/// samples about it (the fewest of [`BRIDGES`] each side) take the blend from the joints before
/// them to those after, where that keeps every step within [`JUMP`], the fingertip `clearance`
/// (m) off `surface` and the finger clear of the others; the first and last samples keep
/// theirs. Returns how many flips it bridged.
pub(super) fn bridge_flips(
    hand: &Hand,
    fingers: &[usize],
    surface: &SurfaceQuery,
    clearance: f64,
    approach: &mut [Pending],
) -> usize {
    let mut bridged = 0;
    for i in 0..fingers.len() {
        let bridge = Bridge {
            hand,
            fingers,
            finger: i,
            surface,
            clearance,
        };
        let mut k = 0;
        while k + 1 < approach.len() {
            let (s, t) = (&approach[k].sample, &approach[k + 1].sample);
            // a flip: the joints jump while the touch point hardly moves (not a fast target)
            let step = joint_step(&s.joints[i], &t.joints[i]);
            let moved = moved_a_step(t.points[i] - s.points[i], approach[k + 1].halvings);
            if step <= JUMP || moved >= FLIP_MOVE {
                k += 1;
                continue;
            }
            let found = BRIDGES.iter().find_map(|&w| {
                let (a, b) = (k.saturating_sub(w), (k + 1 + w).min(approach.len() - 1));
                let (qa, qb) = (&approach[a].sample.joints[i], &approach[b].sample.joints[i]);
                let path = blend(qa, qb, b - a);
                let ends = std::iter::once(qa).chain(&path);
                let samples: Vec<&TrajectorySample> =
                    approach[a + 1..b].iter().map(|p| &p.sample).collect();
                let from = hand.fingertip_in_world(&approach[a].sample.palm, fingers[i], qa);
                (largest_step(ends) <= JUMP && bridge.clear(&samples, &path[..b - a - 1], from))
                    .then_some((a, b, path))
            });
            let Some((a, b, path)) = found else {
                k += 1;
                continue;
            };
            for (p, q) in approach[a + 1..b].iter_mut().zip(path) {
                bridge.put(&mut p.sample, q);
            }
            bridged += 1;
            k = b;
        }
    }
    bridged
}

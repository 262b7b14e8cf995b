//! The via points of a climb of the ascent (`ascent.rs`): laid once the climb is chosen, for
//! that climb only. The hand at a via point is the IK from the grasp before it, so a climb
//! is the same with or without them, and the starts' other climbs need none.

use super::ascent::TRAIL_SPACING;
use super::{Grasp, Planner};
use crate::membrane::Snapshot;

/// A climb: the moves made, the value climbed to (the measure less the crease penalty; −∞
/// without a measure), and for each move the history index of its grasp and the contacts
/// it moved (for `Planner::lay_trail`).
pub(super) struct Climb {
    pub moves: usize,
    pub value: f64,
    pub trail: Vec<(usize, Vec<usize>)>,
}

impl Climb {
    pub(super) fn none() -> Self {
        Self {
            moves: 0,
            value: f64::NEG_INFINITY,
            trail: Vec::new(),
        }
    }
}

impl Planner<'_> {
    /// Lays the via points of `trail`'s moves (of a climb from the history's grasps) into the
    /// history: every `TRAIL_SPACING` along each move (of the contact that moves farther), on
    /// the surface at rest, so that the trajectories follow the surface between grid points.
    /// The planner's hand is left as it was. (Laid for the chosen climb only: the hand at a
    /// via point is the IK from the grasp before it, so the climbs are the same without them.)
    pub(super) fn lay_trail(&mut self, snap: &Snapshot, trail: &[(usize, Vec<usize>)]) {
        let Some(q) = self.rest.clone().filter(|q| q.step() == snap.step) else {
            return;
        };
        if trail.is_empty() {
            return;
        }
        let kept = (
            self.points.clone(),
            self.palm_offset,
            self.rotation,
            self.joints.clone(),
        );
        let old = std::mem::take(&mut self.history);
        let mut next = 0;
        for (at, moved) in trail {
            self.history.extend_from_slice(&old[next..*at]);
            next = *at;
            let (from, to) = (&old[at - 1], &old[*at]);
            let longest = moved
                .iter()
                .map(|&i| (to.contacts[i] - from.contacts[i]).norm())
                .fold(0.0, f64::max);
            let parts = (longest / TRAIL_SPACING).floor() as usize;
            self.points.clone_from(&to.points);
            self.restore(from);
            for s in 1..parts {
                let t = s as f64 / parts as f64;
                let (mut contacts, mut normals) = (from.contacts.clone(), from.normals.clone());
                for &i in moved {
                    let on =
                        q.project(&(from.contacts[i] + (to.contacts[i] - from.contacts[i]) * t));
                    (contacts[i], normals[i]) = (on.point, on.normal);
                }
                let via = self.evaluate_at(snap, contacts, normals);
                self.history.push(Grasp {
                    iteration: to.iteration,
                    ..via
                });
            }
        }
        self.history.extend_from_slice(&old[next..]);
        (self.points, self.palm_offset, self.rotation, self.joints) = kept;
    }
}

//! The via points of a climb of the ascent (`ascent.rs`): laid once the climb is chosen, for
//! that climb only. The hand at a via point is the IK from the grasp before it, so a climb
//! is the same with or without them, and the starts' other climbs need none.

use super::ascent::TRAIL_SPACING;
use super::{Grasp, Planner, SurfaceQuery};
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
        let old = std::mem::take(&mut self.history);
        // each move's via points, on threads: a move's are a chain of IKs from the grasp
        // before it, the moves' apart (the hand restored at each), so any thread makes them
        // the same (the teddy's k_cm = 1 Q1 climb: 55 via points, 1.5 ms on one core, when
        // every other stage has ended)
        let origin: &Planner = self;
        let vias = crate::cores::each_on_cores(
            trail.len(),
            || origin.clone(),
            |planner, m| {
                let (at, moved) = &trail[m];
                planner.vias_of_move(snap, &q, (&old[at - 1], &old[*at]), moved)
            },
        );
        let mut start = 0;
        for ((at, _), via) in trail.iter().zip(vias) {
            self.history.extend_from_slice(&old[start..*at]);
            self.history.extend(via);
            start = *at;
        }
        self.history.extend_from_slice(&old[start..]);
    }

    /// The via points of the move `from` → `to` of the contacts `moved`: every
    /// `TRAIL_SPACING` along the contact that moves farther, projected on the surface at rest
    /// `q`, each the IK from the one before (from `from`'s hand). Leaves the planner's hand as
    /// the last via point's.
    fn vias_of_move(
        &mut self,
        snap: &Snapshot,
        q: &SurfaceQuery,
        (from, to): (&Grasp, &Grasp),
        moved: &[usize],
    ) -> Vec<Grasp> {
        let longest = moved
            .iter()
            .map(|&i| (to.contacts[i] - from.contacts[i]).norm())
            .fold(0.0, f64::max);
        let parts = (longest / TRAIL_SPACING).floor() as usize;
        self.points.clone_from(&to.points);
        self.restore(from);
        (1..parts)
            .map(|s| {
                let t = s as f64 / parts as f64;
                let (mut contacts, mut normals) = (from.contacts.clone(), from.normals.clone());
                for &i in moved {
                    let on =
                        q.project(&(from.contacts[i] + (to.contacts[i] - from.contacts[i]) * t));
                    (contacts[i], normals[i]) = (on.point, on.normal);
                }
                let via = self.evaluate_at(snap, contacts, normals);
                Grasp {
                    iteration: to.iteration,
                    ..via
                }
            })
            .collect()
    }
}

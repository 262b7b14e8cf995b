//! Beyond the paper (on by default, `PlannerParams::refine`): once the grid-bound search has
//! ended on the surface at rest, the contacts leave the grid points and slide over the
//! triangulated surface by projected-gradient steps along f'_i until every ‖f'_i‖ ≤ ε_f.
//!
//! Why: a grid moves contacts in steps of one grid spacing (9° of longitude for 39 meridians),
//! coarser than the equilateral and coplanar tolerances a user expects (four contacts cannot be
//! 90° apart on 39 meridians), so the grid search ends cycling between neighbouring grasps. The
//! refinement starts from the best of them. Each step moves contact i by η f'_i (η =
//! `refine_rate`, m/N; f'_i less what the hand's limits hold back, `ContactForces::free`), at
//! most `refine_max_step`, then projects it on the surface (parry3d); its normal is
//! interpolated from the vertex normals. η halves when the largest ‖f'_i‖ grows by more than
//! 5% (a strict test would let the small ups and downs of the barrier forces stall the
//! descent) and grows by a fifth, back to `refine_rate`, after a step that does not; a step
//! that takes a finger farther out of its reach than `reach_tolerance` is undone and halves
//! η. Every evaluation starts from the accepted grasp's hand, the palm does not turn with the
//! contacts and the IK neither restarts nor steps more than 0.05 rad (see
//! `Planner::refining`), so that the forces are a function of the contacts alone.

use super::{Grasp, Planner, Termination};
use crate::membrane::Snapshot;

/// The spacing of the refinement's grasps kept as via points (m).
const TRAIL_SPACING: f64 = 1e-3;

impl Planner<'_> {
    /// Refines the final grid grasp on `snap` (the surface at rest); returns the steps taken.
    /// When the refined grasp is better than the grid's, it is appended to the history after
    /// the grasps on the way to it, every `TRAIL_SPACING` (via points for the trajectories).
    pub fn refine(&mut self, snap: &Snapshot) -> usize {
        let Some(start) = self.history.last().cloned() else {
            return 0;
        };
        let Some(surface) = self.rest_surface(snap) else {
            return 0;
        };
        // to a tenth of ε_f: the balance the grid could not reach, not just the paper's stop
        let eps = 0.1 * self.params.gains.epsilon_f;
        let mut rate = self.params.refine_rate;
        self.refining = true;
        let mut current: Grasp = start.clone();
        let mut best = start.clone();
        let mut steps = 0;
        // the grasps on the way to the best one, every TRAIL_SPACING: via points of the
        // trajectories
        let mut trail: Vec<Grasp> = Vec::new();
        let mut best_at = 0;
        // the steps stop once they have shrunk a million-fold: no step that the reach allows
        // lowers the forces any more
        while steps < self.params.refine_steps
            && current.max_tangential > eps
            && rate > 1e-6 * self.params.refine_rate
        {
            steps += 1;
            let mut contacts = Vec::with_capacity(current.contacts.len());
            let mut normals = Vec::with_capacity(current.contacts.len());
            let mut points = Vec::with_capacity(current.contacts.len());
            for (p, f) in current.contacts.iter().zip(&current.forces) {
                let mut d = f.free * rate;
                let len = d.norm();
                if len > self.params.refine_max_step {
                    d *= self.params.refine_max_step / len;
                }
                let c = surface.project(&(p + d));
                let (q, n, k) = (c.point, c.normal, c.nearest);
                contacts.push(q);
                normals.push(n);
                points.push(k);
            }
            // from the present grasp's hand, so that a grasp's forces depend on it alone
            self.restore(&current);
            let mut next = self.evaluate_at(snap, contacts, normals);
            next.points = points;
            if next.ik_residual > current.ik_residual.max(self.params.reach_tolerance) {
                // the step leaves a finger's reach: shorter steps, from where it was
                rate *= 0.5;
                self.restore(&current);
                continue;
            }
            if next.max_tangential > 1.05 * current.max_tangential {
                rate *= 0.5;
            } else {
                rate = (rate * 1.2).min(self.params.refine_rate);
            }
            if next.max_tangential < best.max_tangential {
                best = next.clone();
                best_at = trail.len();
            }
            let moved = next
                .contacts
                .iter()
                .zip(&trail.last().unwrap_or(&start).contacts)
                .map(|(a, b)| (a - b).norm())
                .fold(0.0, f64::max);
            if moved >= TRAIL_SPACING {
                trail.push(next.clone());
            }
            current = next;
        }
        self.refining = false;
        if best.max_tangential < start.max_tangential {
            self.points = best.points.clone();
            self.restore(&best);
            if best.max_tangential <= self.params.gains.epsilon_f {
                self.ended = Some(Termination::Converged);
            }
            let iteration = self.iterations;
            self.history.extend(
                trail
                    .into_iter()
                    .take(best_at)
                    .chain(std::iter::once(best))
                    .map(|g| Grasp { iteration, ..g }),
            );
        }
        self.refined_steps = steps;
        steps
    }
}

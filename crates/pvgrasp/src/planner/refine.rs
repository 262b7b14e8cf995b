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
//!
//! A contact that the forces press along the edge of its finger's reach (curved: every step
//! along it leaves the reach a little) stalled the descent with ‖f'_i‖ of 0.2–0.4 N on two
//! corpus runs. Once steps `PIN_AFTER` times the full rate still take a finger out of its
//! reach, that contact is pinned: it stays where it is and its f'_i is held back whole, as
//! §V-B's barrier f_b would hold it (the reach's reaction balances it), while the other
//! contacts go on, the palm held where it is (were it to follow the others, the pinned
//! finger's base would move and take the finger out of its reach). Likewise a contact that
//! `STUCK_STEPS` accepted steps in a row leave where it was: f'_i presses it into a concave
//! crease of the surface, whose other side holds it (on random_000 with three fingers at
//! 1280x960, two contacts held 1 N there until the step cap). The planner reports the pinned
//! contacts and why (`Planner::pinned`).

use super::{Grasp, Planner, Termination};
use crate::membrane::Snapshot;
use crate::Vec3;

/// The spacing of the refinement's grasps kept as via points (m).
const TRAIL_SPACING: f64 = 1e-3;

/// A contact is pinned once steps this fraction of `refine_rate` still take its finger out of
/// its reach.
const PIN_AFTER: f64 = 1e-3;

/// A contact is pinned by the surface after this many accepted steps in a row that moved it
/// less than a tenth of the step.
const STUCK_STEPS: usize = 20;

/// Why the refinement pinned a contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pin {
    /// Every step along f'_i took the finger out of its reach.
    Reach,
    /// f'_i pressed the contact into a concave crease of the surface (the projection on the
    /// surface brought it back step after step), or into a pocket too narrow for the
    /// fingertip.
    Surface,
}

impl Pin {
    /// The name used in grasp.json.
    pub fn name(&self) -> &'static str {
        match self {
            Pin::Reach => "reach",
            Pin::Surface => "surface",
        }
    }
}

impl Planner<'_> {
    /// Applies the pins `pinned` to `grasp` (`hold_pinned`), and holds the palm where the
    /// grasp has it.
    fn pin(&mut self, grasp: &mut Grasp, pinned: &[Option<Pin>]) {
        hold_pinned(grasp, pinned);
        self.palm_held = Some(grasp.palm.translation.vector);
    }
}

/// Whether contact `i` of `grasp` lies where its fingertip cannot hover `delta` (m) off the
/// whole surface (its standoff is at the cap, `SurfaceQuery::standoff`).
fn blocked(grasp: &Grasp, i: usize, delta: f64) -> bool {
    grasp.standoffs[i] >= 2.0 * delta
}

/// Holds back all of f'_i of the contacts `pinned` (in contact order), and updates the
/// grasp's largest ‖f'_i‖: the reaction of the reach or of the surface balances them.
fn hold_pinned(grasp: &mut Grasp, pinned: &[Option<Pin>]) {
    for (f, _) in grasp
        .forces
        .iter_mut()
        .zip(pinned)
        .filter(|(_, p)| p.is_some())
    {
        f.free = Vec3::zeros();
    }
    grasp.max_tangential = grasp
        .forces
        .iter()
        .map(|c| c.free.norm())
        .fold(0.0, f64::max);
}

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
        // contacts pinned, and why (see the module documentation); per contact, the accepted
        // steps in a row that left it where it was
        let mut pinned: Vec<Option<Pin>> = vec![None; start.contacts.len()];
        let mut stuck = vec![0usize; start.contacts.len()];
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
            let mut held = Vec::with_capacity(current.contacts.len());
            for ((p, f), pin) in current.contacts.iter().zip(&current.forces).zip(&pinned) {
                let mut d = match pin {
                    Some(_) => Vec3::zeros(),
                    None => f.free * rate,
                };
                let len = d.norm();
                if len > self.params.refine_max_step {
                    d *= self.params.refine_max_step / len;
                }
                let c = surface.project(&(p + d));
                let (q, n, k) = (c.point, c.normal, c.nearest);
                held.push(len > 0.0 && (q - p).norm() < 0.1 * d.norm());
                contacts.push(q);
                normals.push(n);
                points.push(k);
            }
            // from the present grasp's hand, so that a grasp's forces depend on it alone
            self.restore(&current);
            let mut next = self.evaluate_at(snap, contacts, normals);
            next.points = points;
            hold_pinned(&mut next, &pinned);
            let tolerance = self.params.reach_tolerance;
            let delta = self.params.safety_distance;
            // a contact that steps into a pocket too narrow for its fingertip
            let enters = |i: usize| blocked(&next, i, delta) && !blocked(&current, i, delta);
            let entering = (0..pinned.len()).any(enters);
            if next.ik_residual > current.ik_residual.max(tolerance) || entering {
                // the step leaves a finger's reach or enters a pocket: shorter steps, from where
                // it was; steps a thousand times shorter still do: those contacts are pinned
                rate *= 0.5;
                if rate < PIN_AFTER * self.params.refine_rate {
                    let mut more = false;
                    for (i, pin) in pinned.iter_mut().enumerate() {
                        let (now, was) = (&next.shortfalls[i], &current.shortfalls[i]);
                        let why = if now.norm() > was.norm().max(tolerance) {
                            Some(Pin::Reach)
                        } else if enters(i) {
                            Some(Pin::Surface)
                        } else {
                            None
                        };
                        if pin.is_none() && why.is_some() {
                            *pin = why;
                            more = true;
                        }
                    }
                    if more {
                        self.pin(&mut current, &pinned);
                        rate = self.params.refine_rate;
                    }
                }
                self.restore(&current);
                continue;
            }
            // a contact that the surface holds where it is, step after step (f'_i presses it into
            // a concave crease, where the projection brings it back)
            let mut more = false;
            for ((pin, count), &h) in pinned.iter_mut().zip(&mut stuck).zip(&held) {
                *count = if h { *count + 1 } else { 0 };
                if pin.is_none() && *count >= STUCK_STEPS {
                    *pin = Some(Pin::Surface);
                    more = true;
                }
            }
            if more {
                self.pin(&mut next, &pinned);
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
        self.palm_held = None;
        self.pinned = pinned
            .iter()
            .enumerate()
            .filter_map(|(i, p)| p.map(|p| (i, p)))
            .collect();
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

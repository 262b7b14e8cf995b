//! The grasp at given contacts (§V-B): the contacts' standoffs and fingertip targets, the palm
//! and every grasping finger's IK (`Planner::reach_at`), then the barriers and the contact
//! forces (`Planner::grasp_of`); and c_m with the object's size ρ, once per membrane step.

use super::reach::hold_back;
use super::{contact_forces, palm_turned_to, Grasp, LengthUnit, Planner, IK_TOLERANCE};
use crate::hand::barriers;
use crate::membrane::Snapshot;
use crate::Vec3;
use nalgebra::{DVector, Isometry3};

/// The hand at a grasp's contacts before its forces (`Planner::reach_at`): the contacts (m),
/// their normals, standoffs (m) and fingertip targets (m), the palm, the largest IK residual
/// (m) and each finger's shortfall (m, world frame).
pub(super) struct Reached {
    contacts: Vec<Vec3>,
    normals: Vec<Vec3>,
    standoffs: Vec<f64>,
    fingertips: Vec<Vec3>,
    palm: Isometry3<f64>,
    pub(super) ik_residual: f64,
    short: Vec<Vec3>,
}

impl Planner<'_> {
    /// The grasp at the contacts' current grid points on `snap`, with forces and hand.
    pub fn evaluate(&mut self, snap: &Snapshot) -> Grasp {
        let contacts: Vec<Vec3> = self.points.iter().map(|&k| snap.positions[k]).collect();
        let normals: Vec<Vec3> = self.points.iter().map(|&k| snap.normal(k)).collect();
        self.evaluate_at(snap, contacts, normals)
    }

    /// c_m of `snap` and the object's size ρ (the largest distance from c_m to a surface
    /// point), computed once per membrane step.
    pub(super) fn center_of_mass(&mut self, snap: &Snapshot) -> (Vec3, f64) {
        match self.c_m {
            Some((step, c, rho)) if step == snap.step => (c, rho),
            _ => {
                let c = snap.volume_centroid().1;
                let rho = snap
                    .positions
                    .iter()
                    .map(|p| (p - c).norm())
                    .fold(0.0, f64::max)
                    .max(1e-6);
                self.c_m = Some((snap.step, c, rho));
                (c, rho)
            }
        }
    }

    /// The grasp with contacts at `contacts` (m) with normals `normals` on `snap`.
    pub(super) fn evaluate_at(
        &mut self,
        snap: &Snapshot,
        contacts: Vec<Vec3>,
        normals: Vec<Vec3>,
    ) -> Grasp {
        let reached = self.reach_at(snap, contacts, normals);
        self.grasp_of(snap, reached)
    }

    /// The hand at contacts `contacts` (m) with normals `normals` on `snap`, the first half of
    /// `evaluate_at`: the standoffs, the palm and every grasping finger's IK (into
    /// `self.joints`), enough to tell whether the hand holds the grasp (`hand_holds`) before
    /// its forces are made (`grasp_of`; a climb's trials are mostly refused for the hand).
    pub(super) fn reach_at(
        &mut self,
        snap: &Snapshot,
        contacts: Vec<Vec3>,
        normals: Vec<Vec3>,
    ) -> Reached {
        let hand = self.hand;
        let delta = self.params.safety_distance;
        let off_grid = &mut self.off_grid;
        off_grid.resize(contacts.len(), None);
        let standoffs: Vec<f64> = match &self.rest {
            Some(q) if q.step() == snap.step => contacts
                .iter()
                .zip(&normals)
                .zip(&self.points)
                .zip(off_grid.iter_mut())
                .map(|(((p, v), &k), kept)| {
                    // at a grid point (not a refined or via point), the point's own
                    if snap.positions[k] == *p && snap.normal(k) == *v {
                        return q.standoff_at(k, delta);
                    }
                    match *kept {
                        Some((at, normal, standoff)) if at == *p && normal == *v => standoff,
                        _ => {
                            let standoff = q.standoff(p, v, delta);
                            *kept = Some((*p, *v, standoff));
                            standoff
                        }
                    }
                })
                .collect(),
            _ => vec![delta; contacts.len()],
        };
        let fingertips: Vec<Vec3> = contacts
            .iter()
            .zip(&normals)
            .zip(&standoffs)
            .map(|((p, v), t)| p + v * (t + hand.fingertip_radius))
            .collect();
        // the palm follows the grasp plane along the approach axis, and turns about it with the
        // contacts
        let centroid = contacts.iter().sum::<Vec3>() / contacts.len() as f64;
        if !self.refining {
            self.rotation = palm_turned_to(
                hand,
                &self.fingers,
                &self.rotation,
                &self.approach,
                &contacts,
            );
        }
        let (palm, ik_residual, short) = self.reach(&centroid, &fingertips);
        Reached {
            contacts,
            normals,
            standoffs,
            fingertips,
            palm,
            ik_residual,
            short,
        }
    }

    /// The grasp of the hand `reached` (`reach_at`) on `snap`: the barriers, f_Π and the
    /// contact forces (§V-B), with the joints `self.joints`.
    pub(super) fn grasp_of(&mut self, snap: &Snapshot, reached: Reached) -> Grasp {
        let hand = self.hand;
        let (c_m, rho) = self.center_of_mass(snap);
        let length = match self.params.length_unit {
            LengthUnit::Metre => 1.0,
            LengthUnit::ObjectSize => rho,
        };
        let (contacts, normals, palm, short) = (
            reached.contacts,
            reached.normals,
            reached.palm,
            reached.short,
        );
        let configs: Vec<(usize, &DVector<f64>)> =
            self.fingers.iter().map(|&f| (f, &self.joints[f])).collect();
        let active = barriers(hand, &palm, &configs, self.table, &self.params.barrier);
        let mut barrier: Vec<Vec3> = active
            .iter()
            .map(|a| a.iter().map(|b| b.force).sum())
            .collect();
        // reach: a contact whose fingertip target is out of the finger's reach is pulled toward
        // where the finger does get (k_reach per unit length, as f_Π)
        for (b, s) in barrier.iter_mut().zip(&short) {
            *b += s * (self.params.k_reach / length);
        }
        // the preshape orders the contacts counter-clockwise about the approach direction
        let (plane, mut forces) = contact_forces(
            &contacts,
            &normals,
            &c_m,
            &barrier,
            &self.approach,
            &self.params.gains,
            length,
        );
        for (i, f) in forces.iter_mut().enumerate() {
            // §V-B: the barriers avoid "the motion of the fingers along directions that cause
            // the reaching of" their limits: of f'_i's part toward each active limit, the
            // fraction s(d) is held back (all of it at the limit)
            for b in &active[i] {
                hold_back(&mut f.free, &-b.away, &normals[i], b.activation.min(1.0));
            }
            // and a finger that falls short of its target is at the edge of its reach: of what
            // carries the target farther, a share that grows from 0 at the IK's tolerance to
            // all of it ten tolerances further (a step would make the forces jump)
            let share = ((short[i].norm() - IK_TOLERANCE) / (10.0 * IK_TOLERANCE)).clamp(0.0, 1.0);
            if share > 0.0 {
                hold_back(&mut f.free, &-short[i], &normals[i], share);
            }
        }
        let max_tangential = forces.iter().map(|c| c.free.norm()).fold(0.0, f64::max);
        Grasp {
            iteration: self.iterations,
            membrane_step: snap.step,
            points: self.points.clone(),
            contacts,
            normals,
            standoffs: reached.standoffs,
            fingertips: reached.fingertips,
            palm,
            joints: self.joints.clone(),
            ik_residual: reached.ik_residual,
            shortfalls: short,
            center_of_mass: c_m,
            plane,
            max_tangential,
            forces,
        }
    }
}

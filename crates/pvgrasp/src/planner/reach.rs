//! The hand's reach while planning: where the palm goes so that the fingers reach their
//! fingertip targets, the IK of every grasping finger, whether a contact may move, and what of
//! a contact's force the finger's limits hold back (see the planner module).

use super::{angle_about, Grasp, Planner, IK_TOLERANCE};
use crate::hand::{Hand, IkOptions};
use crate::membrane::Snapshot;
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion};

impl Planner<'_> {
    /// Places the palm for fingertip targets `fingertips` (m) round the contacts' centroid
    /// `centroid` (m) and solves every grasping finger's IK there (warm-started, into
    /// `self.joints`). Returns the palm, the largest IK residual (m) and, per finger, where its
    /// fingertip ends relative to its target (m, world frame).
    ///
    /// While a finger falls short by more than a quarter of `reach_tolerance`, the palm moves by
    /// the opposite of the fingers' mean shortfall (up to twice, and at most `max_palm_shift`
    /// from the preshape's offset), kept if the worst finger then falls less short; the move
    /// is remembered for the next steps. A held palm (`Planner::palm_held`) stays where it is.
    pub(super) fn reach(
        &mut self,
        centroid: &Vec3,
        fingertips: &[Vec3],
    ) -> (Isometry3<f64>, f64, Vec<Vec3>) {
        let origin = self.palm_held.unwrap_or(centroid + self.palm_offset);
        let mut best = self.reach_with(origin, fingertips, &self.joints);
        for _ in 0..2 {
            if self.palm_held.is_some() {
                break;
            }
            if best.1 <= 0.25 * self.params.reach_tolerance || self.params.max_palm_shift <= 0.0 {
                break;
            }
            let mean = best.2.iter().sum::<Vec3>() / best.2.len() as f64;
            let mut offset = self.palm_offset - mean;
            let shift = offset - self.preshape_offset;
            if shift.norm() > self.params.max_palm_shift {
                offset = self.preshape_offset + shift * (self.params.max_palm_shift / shift.norm());
            }
            let trial = self.reach_with(centroid + offset, fingertips, &best.3);
            if trial.1 >= best.1 {
                break;
            }
            self.palm_offset = offset;
            best = trial;
        }
        let (palm, residual, short, joints) = best;
        self.joints = joints;
        (palm, residual, short)
    }

    /// IK of every grasping finger to `fingertips` (m) with the palm origin at `origin` (m),
    /// from `joints`: the palm, the largest residual (m), the shortfalls (m, world frame) and
    /// the joints.
    pub(super) fn reach_with(
        &self,
        origin: Vec3,
        fingertips: &[Vec3],
        joints: &[DVector<f64>],
    ) -> (Isometry3<f64>, f64, Vec<Vec3>, Vec<DVector<f64>>) {
        let palm = Isometry3::from_parts(Translation3::from(origin), self.rotation);
        let ik = IkOptions {
            tolerance: IK_TOLERANCE,
            restarts: if self.refining {
                0
            } else if self.climbing {
                self.params.ascent.trial_restarts
            } else {
                2
            },
            max_step: if self.refining { 0.05 } else { 0.3 },
            ..IkOptions::default()
        };
        let mut joints = joints.to_vec();
        let (residual, short) = self
            .hand
            .reach(&palm, &self.fingers, fingertips, &mut joints, &ik);
        (palm, residual, short, joints)
    }

    /// Whether contact `i` of `grasp` may move to grid point `k`: its finger reaches the new
    /// target (fingertip δ_f + radius off the surface) to within 1 mm with the palm where it is,
    /// or at least no worse than it reaches the present one (the reach constraint of the
    /// barrier, made hard).
    pub(super) fn reachable(&self, snap: &Snapshot, grasp: &Grasp, i: usize, k: usize) -> bool {
        let f = self.fingers[i];
        let chain = &self.hand.fingers[f].chain;
        let offset = self.params.safety_distance + self.hand.fingertip_radius;
        let to_palm = grasp.palm.inverse();
        let local = |p: Vec3| (to_palm * nalgebra::Point3::from(p)).coords;
        let now = (chain.fingertip(&grasp.joints[f]) - local(grasp.fingertips[i])).norm();
        let target = local(snap.positions[k] + snap.normal(k) * offset);
        let ik = IkOptions {
            tolerance: 1e-4,
            restarts: 0,
            max_iterations: 40,
            ..IkOptions::default()
        };
        let sol = chain.inverse(&target, &grasp.joints[f], &ik);
        sol.residual <= now.max(self.params.reach_tolerance)
    }

    /// When a finger of the final grasp falls short of its target by more than
    /// `reach_tolerance`, moves the palm along the approach axis (±3 cm, 2 mm steps) and turns
    /// it about the axis (±10°, 2° steps) to the pose whose worst finger falls least short.
    pub(super) fn settle_palm(&mut self) {
        let Some(last) = self.history.last() else {
            return;
        };
        if last.ik_residual <= self.params.reach_tolerance {
            return;
        }
        let hand = self.hand;
        let ik = IkOptions {
            tolerance: 1e-5,
            restarts: 2,
            ..IkOptions::default()
        };
        let axis = nalgebra::Unit::new_normalize(self.approach);
        let mut best = (last.ik_residual, last.palm, last.joints.clone());
        for s in -15..=15 {
            for r in -5..=5 {
                let palm = Isometry3::from_parts(
                    Translation3::from(
                        last.palm.translation.vector + self.approach * (s as f64 * 0.002),
                    ),
                    UnitQuaternion::from_axis_angle(&axis, (2.0 * r as f64).to_radians())
                        * last.palm.rotation,
                );
                let to_palm = palm.inverse();
                let mut joints = best.2.clone();
                let mut worst: f64 = 0.0;
                for (i, &f) in self.fingers.iter().enumerate() {
                    let target = (to_palm * nalgebra::Point3::from(last.fingertips[i])).coords;
                    let sol = hand.fingers[f].chain.inverse(&target, &joints[f], &ik);
                    worst = worst.max(sol.residual);
                    joints[f] = sol.q;
                    if worst >= best.0 {
                        break;
                    }
                }
                if worst < best.0 {
                    best = (worst, palm, joints);
                }
            }
        }
        if best.0 < last.ik_residual {
            let mut g = last.clone();
            g.ik_residual = best.0;
            g.palm = best.1;
            g.joints = best.2;
            self.joints = g.joints.clone();
            self.rotation = g.palm.rotation;
            self.history.push(g);
        }
    }

    /// Back to the hand of `grasp`: its joints and its palm's place relative to the contacts.
    pub(super) fn restore(&mut self, grasp: &Grasp) {
        let centroid = grasp.contacts.iter().sum::<Vec3>() / grasp.contacts.len() as f64;
        self.palm_offset = grasp.palm.translation.vector - centroid;
        self.rotation = grasp.palm.rotation;
        self.joints = grasp.joints.clone();
    }
}

/// Takes from the tangential force `free` the fraction `share` of its part along `toward` (the
/// tangent-plane part of it, normal `normal`), when that part is positive.
pub(super) fn hold_back(free: &mut Vec3, toward: &Vec3, normal: &Vec3, share: f64) {
    let tangent = toward - normal * toward.dot(normal);
    if let Some(u) = tangent.try_normalize(1e-12) {
        let c = free.dot(&u);
        if c > 0.0 {
            *free -= u * (c * share);
        }
    }
}

/// The palm's rotation `rotation` turned about the unit `approach` axis by the circular mean of
/// the angles, about that axis, from each finger's base (of `fingers`, in contact order) to its
/// contact in `contacts` (m, seen from the contacts' centroid): how the palm turns with the
/// contacts (§V: the palm follows the grasp). `rotation` itself when no base or contact is off
/// the axis.
pub fn palm_turned_to(
    hand: &Hand,
    fingers: &[usize],
    rotation: &UnitQuaternion<f64>,
    approach: &Vec3,
    contacts: &[Vec3],
) -> UnitQuaternion<f64> {
    let centroid = contacts.iter().sum::<Vec3>() / contacts.len() as f64;
    let flat = |v: Vec3| v - approach * v.dot(approach);
    let (mut sx, mut sy) = (0.0, 0.0);
    for (c, &f) in contacts.iter().zip(fingers) {
        let base = rotation * hand.fingers[f].chain.joints[0].origin.translation.vector;
        let (b, r) = (flat(base), flat(c - centroid));
        if b.norm() > 1e-9 && r.norm() > 1e-9 {
            let turn = angle_about(&b, &r, approach);
            sx += turn.cos();
            sy += turn.sin();
        }
    }
    if sx == 0.0 && sy == 0.0 {
        return *rotation;
    }
    UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(*approach), sy.atan2(sx))
        * rotation
}

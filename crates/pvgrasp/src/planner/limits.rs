//! The limits a climb of the ascent keeps (`ascent.rs`), and a way to one of its starts
//! (`starts.rs`): from where it starts, its grasp plane may go no farther from c_m and tilt
//! no more than the limits or than at the start, the fingertips must keep apart, and the hand
//! must reach as well as the limit or the start.

use super::{Grasp, GraspPlane, Planner};
use crate::hand::fingertips_apart;
use crate::membrane::Snapshot;
use crate::Vec3;

/// The limits a climb keeps from its start, and a way to a start from the paper's grasp (see
/// the module documentation): the grasp plane within `plane_tolerance` of c_m (with k_cm > 0)
/// and within `max_plane_tilt` of the hand preshape's, each or no farther than at the start;
/// the fingertip spheres apart at the contacts; the hand within `reach_tolerance` of its
/// targets, or no worse than at the start (`reach`, m).
pub(super) struct ClimbLimits {
    c_m: Vec3,
    approach: Vec3,
    preshape_normal: Vec3,
    through_center: bool,
    /// The plane's largest distance from c_m (m) and tilt (rad).
    plane: f64,
    tilt: f64,
    /// The fingertip radius (m).
    radius: f64,
    pub reach: f64,
}

impl ClimbLimits {
    /// Whether contacts `contacts` (m) with outward normals `normals` keep the plane limits
    /// and the fingertips apart.
    pub fn allow(&self, contacts: &[Vec3], normals: &[Vec3]) -> bool {
        let (distance, tilt) = self.plane_offsets(contacts);
        !((self.through_center && distance > self.plane) || tilt > self.tilt)
            && fingertips_apart(contacts, normals, self.radius)
    }

    /// The grasp plane of `contacts` (m): its distance from c_m (m) and its tilt (rad) from the
    /// hand preshape's, its normal turned against the approach.
    fn plane_offsets(&self, contacts: &[Vec3]) -> (f64, f64) {
        let plane = GraspPlane::fit(contacts, &-self.approach);
        (
            (self.c_m - plane.centroid).dot(&plane.normal).abs(),
            plane.tilt_from(&self.preshape_normal),
        )
    }
}

impl Planner<'_> {
    /// The limits of a climb (or a way) from `start` on `snap`.
    pub(super) fn climb_limits(&mut self, snap: &Snapshot, start: &Grasp) -> ClimbLimits {
        let ascent = self.params.ascent;
        let mut limits = ClimbLimits {
            c_m: self.center_of_mass(snap).0,
            approach: self.approach,
            preshape_normal: self.preshape_normal,
            through_center: self.params.gains.k_cm > 0.0,
            plane: 0.0,
            tilt: 0.0,
            radius: self.hand.fingertip_radius,
            reach: start.ik_residual.max(self.params.reach_tolerance),
        };
        let (distance, tilt) = limits.plane_offsets(&start.contacts);
        limits.plane = distance.max(ascent.plane_tolerance);
        limits.tilt = tilt.max(ascent.max_plane_tilt);
        limits
    }
}

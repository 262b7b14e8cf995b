//! Whether the hand fits a grasp: the global search's hand constraints, placed as the local
//! planner places the hand (§V: the palm along the preshape's approach axis, turned about it
//! with the contacts, each fingertip reached by its finger's IK), so that both methods are held
//! to the same hand.

use crate::hand::{fingers_collide, Hand, HandPreshape, IkOptions};
use crate::planner::palm_turned_to;
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3};

/// The hand at a grasp: palm → world, every finger's joints (idle ones as in the preshape), and
/// the largest IK residual of a grasping finger (m).
#[derive(Clone, Debug, PartialEq)]
pub struct HandFit {
    pub palm: Isometry3<f64>,
    pub joints: Vec<DVector<f64>>,
    pub residual: f64,
}

/// Where a hand fit starts: the palm's offset from the contacts' centroid (m) and the joints
/// (rad, one vector per finger of the hand) its IK starts from.
pub struct FitFrom<'a> {
    pub offset: Vec3,
    pub joints: &'a [DVector<f64>],
}

impl<'a> FitFrom<'a> {
    /// The start of a hand with palm → world `palm` and joints `joints` (rad) at a grasp with
    /// contacts `contacts` (m).
    fn palm_at(palm: &Isometry3<f64>, contacts: &[Vec3], joints: &'a [DVector<f64>]) -> Self {
        let centroid = contacts.iter().sum::<Vec3>() / contacts.len().max(1) as f64;
        Self {
            offset: palm.translation.vector - centroid,
            joints,
        }
    }

    /// The start at the hand preshape: its palm's offset from its contacts' centroid and its
    /// joints.
    pub fn preshape(preshape: &'a HandPreshape) -> Self {
        Self::palm_at(&preshape.palm, &preshape.contacts, &preshape.joints)
    }

    /// The start at the hand `fit` of the grasp with contacts `contacts` (m): a grasp next to
    /// it fitted from there, as the local climb's IK starts from the grasp before (the hand
    /// preshape's joints reach some grasps next to the search's optimum only from a local
    /// minimum of the IK, where the climb from the optimum reached them).
    pub fn at(fit: &'a HandFit, contacts: &[Vec3]) -> Self {
        Self::palm_at(&fit.palm, contacts, &fit.joints)
    }
}

/// The hand placed for contacts `contacts` (m) with outward normals `normals` (the preshape's
/// fingers, in order): the fingertip centres `standoffs` (m, each contact's) + fingertip radius
/// off the contacts — δ_f where the surface is smooth, more at a crease, as the local planner
/// and the trajectories hold them (`SurfaceQuery::standoff`; at δ_f everywhere, the search's
/// optima on three of the bunny's rows put a fingertip 10.6 mm nearer a crease than the
/// planner's hand, or the serial trajectory, would hold it). The palm keeps the preshape's
/// orientation, turned about the approach axis by the circular mean of the angles from each
/// finger's base to its contact (twice, as the planner converges to it), first at `from`'s
/// offset from the contacts' centroid, moved up to three times (at most 3 cm in all) against
/// the fingers' mean shortfall; the IK starts from `from`'s joints (`FitFrom::preshape`, or
/// `FitFrom::at` a grasp next to this one). `Some` when every grasping finger reaches within
/// `reach_tolerance` (m) and no two fingers collide.
pub fn hand_fits(
    hand: &Hand,
    preshape: &HandPreshape,
    contacts: &[Vec3],
    normals: &[Vec3],
    standoffs: &[f64],
    reach_tolerance: f64,
    from: &FitFrom,
) -> Option<HandFit> {
    let fingers = &preshape.fingers;
    let approach = preshape.approach;
    let centroid = contacts.iter().sum::<Vec3>() / contacts.len() as f64;
    let offset = from.offset;
    let mut rotation = preshape.palm.rotation;
    for _ in 0..2 {
        rotation = palm_turned_to(hand, fingers, &rotation, &approach, contacts);
    }
    let targets: Vec<Vec3> = contacts
        .iter()
        .zip(normals)
        .zip(standoffs)
        .map(|((p, n), t)| p + n * (t + hand.fingertip_radius))
        .collect();
    let ik = IkOptions {
        tolerance: 1e-4,
        restarts: 1,
        max_iterations: 60,
        ..IkOptions::default()
    };
    let start = centroid + offset;
    let mut at = start;
    let mut joints = from.joints.to_vec();
    let mut best: Option<(f64, Vec3, Vec<DVector<f64>>)> = None;
    for _ in 0..4 {
        let palm = Isometry3::from_parts(Translation3::from(at), rotation);
        let mut trial = joints.clone();
        let (worst, short) = hand.reach(&palm, fingers, &targets, &mut trial, &ik);
        if best.as_ref().is_some_and(|b| worst >= b.0) {
            break;
        }
        best = Some((worst, at, trial.clone()));
        // within reach, or beyond what 3 cm of palm can mend
        if worst <= reach_tolerance || worst > 0.04 {
            break;
        }
        joints = trial;
        let mean = short.iter().sum::<Vec3>() / short.len() as f64;
        let mut next = at - mean;
        if (next - start).norm() > 0.03 {
            next = start + (next - start) * (0.03 / (next - start).norm());
        }
        at = next;
    }
    let (residual, at, joints) = best?;
    if residual > reach_tolerance {
        return None;
    }
    let configs: Vec<(usize, &DVector<f64>)> = fingers.iter().map(|&f| (f, &joints[f])).collect();
    if fingers_collide(hand, &configs).is_some() {
        return None;
    }
    Some(HandFit {
        palm: Isometry3::from_parts(Translation3::from(at), rotation),
        joints,
        residual,
    })
}

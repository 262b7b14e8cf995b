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

/// The hand placed for contacts `contacts` (m) with outward normals `normals` (the preshape's
/// fingers, in order): the fingertip centres δ_f + fingertip radius off the contacts
/// (`safety_distance` = δ_f, m). The palm keeps the preshape's orientation, turned about the
/// approach axis by the circular mean of the angles from each finger's base to its contact
/// (twice, as the planner converges to it), at the preshape's offset from the contacts'
/// centroid, moved up to three times (at most 3 cm in all) against the fingers' mean shortfall.
/// `Some` when every grasping finger reaches within `reach_tolerance` (m) and no two fingers
/// collide.
pub fn hand_fits(
    hand: &Hand,
    preshape: &HandPreshape,
    contacts: &[Vec3],
    normals: &[Vec3],
    safety_distance: f64,
    reach_tolerance: f64,
) -> Option<HandFit> {
    let fingers = &preshape.fingers;
    let approach = preshape.approach;
    let centroid = contacts.iter().sum::<Vec3>() / contacts.len() as f64;
    let preshape_centroid = preshape.contacts.iter().sum::<Vec3>() / preshape.contacts.len() as f64;
    let offset = preshape.palm.translation.vector - preshape_centroid;
    let mut rotation = preshape.palm.rotation;
    for _ in 0..2 {
        rotation = palm_turned_to(hand, fingers, &rotation, &approach, contacts);
    }
    let targets: Vec<Vec3> = contacts
        .iter()
        .zip(normals)
        .map(|(p, n)| p + n * (safety_distance + hand.fingertip_radius))
        .collect();
    let ik = IkOptions {
        tolerance: 1e-4,
        restarts: 1,
        max_iterations: 60,
        ..IkOptions::default()
    };
    let start = centroid + offset;
    let mut at = start;
    let mut joints = preshape.joints.clone();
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

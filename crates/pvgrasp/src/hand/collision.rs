//! A conservative finger–finger collision check: capsules along the finger links (the segments
//! between successive joint origins, of the hand's link radius) and the fingertip sphere.
//! Segment–segment closest points come from parry3d.

use super::Hand;
use crate::Vec3;
use nalgebra::DVector;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::closest_points::closest_points_segment_segment_with_locations_nD as closest;
use parry3d_f64::shape::Segment;

/// A capsule: the points within `radius` (m) of the segment `a`–`b` (m, palm frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Capsule {
    pub a: Vec3,
    pub b: Vec3,
    pub radius: f64,
}

impl Capsule {
    /// The distance between the two capsules' surfaces (m; negative when they overlap).
    pub fn gap(&self, other: &Capsule) -> f64 {
        let p = |v: &Vec3| PVec::new(v.x, v.y, v.z);
        let (s1, s2) = (
            Segment::new(p(&self.a), p(&self.b)),
            Segment::new(p(&other.a), p(&other.b)),
        );
        let (l1, l2) = closest((&s1.a, &s1.b), (&s2.a, &s2.b));
        (s1.point_at(&l1) - s2.point_at(&l2)).length() - self.radius - other.radius
    }
}

/// The capsules of finger `f` at joint positions `q`: one per link between successive joint
/// origins that are apart, then the fingertip sphere (a capsule of zero length).
pub fn capsules(hand: &Hand, f: usize, q: &DVector<f64>) -> Vec<Capsule> {
    let (frames, tip) = hand.fingers[f].chain.frames(q);
    let mut points: Vec<Vec3> = frames.iter().map(|t| t.translation.vector).collect();
    let tip = tip.translation.vector;
    points.push(tip);
    let mut out: Vec<Capsule> = points
        .windows(2)
        .filter(|w| (w[1] - w[0]).norm() > 1e-6)
        .map(|w| Capsule {
            a: w[0],
            b: w[1],
            radius: hand.link_radius,
        })
        .collect();
    out.push(Capsule {
        a: tip,
        b: tip,
        radius: hand.fingertip_radius,
    });
    out
}

/// The first pair of fingers among `configs` (finger index, joint positions) whose capsules
/// overlap, with their gap (m, negative), or `None`.
pub fn fingers_collide(
    hand: &Hand,
    configs: &[(usize, &DVector<f64>)],
) -> Option<(usize, usize, f64)> {
    let sets: Vec<Vec<Capsule>> = configs.iter().map(|(f, q)| capsules(hand, *f, q)).collect();
    for a in 0..sets.len() {
        for b in a + 1..sets.len() {
            let gap = sets[a]
                .iter()
                .flat_map(|x| sets[b].iter().map(move |y| x.gap(y)))
                .fold(f64::INFINITY, f64::min);
            if gap < 0.0 {
                return Some((configs[a].0, configs[b].0, gap));
            }
        }
    }
    None
}

/// The centres of fingertip spheres of radius `radius` (m) touching the object at `contacts`
/// (m) on the side of their outward unit `normals`: p + r v each.
pub fn fingertip_centres(contacts: &[Vec3], normals: &[Vec3], radius: f64) -> Vec<Vec3> {
    contacts
        .iter()
        .zip(normals)
        .map(|(p, v)| p + v * radius)
        .collect()
}

/// Whether the fingertip spheres (of radius `radius`, m) touching the object at `contacts` (m)
/// on the side of their outward `normals` keep apart: no two overlap once the hand has closed
/// on the grasp. (The finger check of the planner and of the search is made at the standoff
/// δ_f, where two fingertips on nearby points of diverging normals still clear each other.)
pub fn fingertips_apart(contacts: &[Vec3], normals: &[Vec3], radius: f64) -> bool {
    let centres = fingertip_centres(contacts, normals, radius);
    centres.iter().enumerate().all(|(i, a)| {
        centres[i + 1..]
            .iter()
            .all(|b| (a - b).norm() >= 2.0 * radius)
    })
}

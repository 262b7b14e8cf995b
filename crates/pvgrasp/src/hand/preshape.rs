//! Hand preshaping (§III-C): the approach axis, the initial equilateral grasp on the preshape
//! ellipsoid and a palm pose from which every finger reaches its initial target.
//!
//! - Approach along the ellipsoid's major axis (a firm grasp), from its upper end. The initial
//!   grasp points lie on the ellipsoid in the plane through its centre normal to the approach
//!   (the plane of the two minor axes), n_f of them at equal angles 2π/n_f about the centre (an
//!   equilateral grasp: 120° for three fingers, 90° for four).
//! - Fallback: when that puts a fingertip below the table (a major axis near the horizontal
//!   gives a vertical grasp plane whose lowest point is at or under the table), the hand
//!   approaches from above instead, straight down the table normal, with the grasp plane
//!   horizontal through the centre.
//! - Each fingertip target is the grasp point moved out along the ellipsoid's normal by the
//!   safety distance δ_f plus the fingertip radius, so that the fingertip sphere stays δ_f off
//!   the surface (§V).
//! - The palm sits on the approach axis, its approach axis along it, at a standoff beyond the
//!   object's extent along the axis; the roll about the axis and the standoff are searched
//!   (the pattern's phase following the fingers' base azimuths), and the pose whose fingers all
//!   reach their targets by IK within their limits, without finger collisions, with the largest
//!   least manipulability is kept.

use super::{fingers_collide, Hand, IkOptions};
use crate::preshape::Ellipsoid;
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Matrix3, Translation3, Unit, UnitQuaternion};
use std::f64::consts::TAU;

/// Parameters of the hand preshape.
#[derive(Clone, Debug, PartialEq)]
pub struct PreshapeOptions {
    /// δ_f, the fingertips' distance from the surface (m; §VII-A: 0.02).
    pub safety_distance: f64,
    /// Rolls of the palm about the approach axis tried, evenly spaced over a turn.
    pub rolls: usize,
    /// Standoff step (m) and how far beyond the least standoff the search goes (m).
    pub standoff_step: f64,
    pub standoff_range: f64,
    /// The fingertip spheres must stay this far above the table (m).
    pub table_clearance: f64,
}

impl Default for PreshapeOptions {
    fn default() -> Self {
        Self {
            safety_distance: 0.02,
            rolls: 24,
            standoff_step: 0.005,
            standoff_range: 0.15,
            table_clearance: 0.005,
        }
    }
}

/// The hand preshape: the palm pose and the initial grasp.
#[derive(Clone, Debug, PartialEq)]
pub struct HandPreshape {
    /// The approach direction (unit, world): the way the palm moves toward the object.
    pub approach: Vec3,
    /// Whether the approach fell back to coming from above (see the module documentation).
    pub from_above: bool,
    /// Palm frame → world.
    pub palm: Isometry3<f64>,
    /// The fingers that take part, in grasp order (counter-clockwise about the approach).
    pub fingers: Vec<usize>,
    /// Grasp points on the ellipsoid (m), their outward unit normals and the fingertip targets.
    pub contacts: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub targets: Vec<Vec3>,
    /// Joint positions of every finger of the hand (idle fingers held out of the way).
    pub joints: Vec<DVector<f64>>,
    /// The least manipulability of the grasping fingers, relative to their typical values.
    pub manipulability: f64,
}

/// Why no preshape was found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandPreshapeError {
    #[error("the grasp needs at least 2 fingers, and the hand's own: {0:?}")]
    BadFingers(Vec<usize>),
    #[error(
        "no palm pose lets every finger reach its initial target (best: finger {finger} {residual_mm:.1} mm short)"
    )]
    Unreachable { finger: usize, residual_mm: f64 },
}

/// Unit vectors (u, v) spanning the plane normal to `a`, right-handed with it, u along the
/// part of `hint` in that plane when it has one.
fn plane_basis(a: &Vec3, hint: &Vec3) -> (Vec3, Vec3) {
    let u = (hint - a * a.dot(hint))
        .try_normalize(1e-9)
        .unwrap_or_else(|| a.cross(&Vec3::x()).try_normalize(1e-9).unwrap_or(Vec3::y()));
    (u, a.cross(&u))
}

/// The point of `e` on the ray from its centre along unit `d`, and the outward normal there.
fn on_ellipsoid(e: &Ellipsoid, d: &Vec3) -> (Vec3, Vec3) {
    let inv_sq = Matrix3::from_diagonal(&e.semi_axes.map(|s| 1.0 / (s * s)));
    let m = e.axes * inv_sq * e.axes.transpose();
    let t = 1.0 / d.dot(&(m * d)).sqrt();
    let p = e.centre + d * t;
    (p, (m * (p - e.centre)).normalize())
}

/// The preshape of `hand` around `ellipsoid` with `fingers` (indices into the hand's fingers,
/// ordered counter-clockwise about the approach as the grasp goes round), above `table` if
/// given (see the module documentation).
pub fn preshape_hand(
    hand: &Hand,
    ellipsoid: &Ellipsoid,
    fingers: &[usize],
    table: Option<[f64; 4]>,
    opts: &PreshapeOptions,
) -> Result<HandPreshape, HandPreshapeError> {
    let n = fingers.len();
    let distinct = fingers
        .iter()
        .all(|&f| fingers.iter().filter(|&&g| g == f).count() == 1);
    if n < 2 || !distinct || fingers.iter().any(|&f| f >= hand.fingers.len()) {
        return Err(HandPreshapeError::BadFingers(fingers.to_vec()));
    }
    let up = table.map_or(Vec3::z(), |[a, b, c, _]| Vec3::new(a, b, c));
    let major: Vec3 = ellipsoid.axes.column(0).into();
    let along_major = if major.dot(&up) > 0.0 { -major } else { major };
    let offset = opts.safety_distance + hand.fingertip_radius;
    let above_table = |p: &Vec3| {
        table.is_none_or(|[a, b, c, d]| {
            a * p.x + b * p.y + c * p.z + d >= hand.fingertip_radius + opts.table_clearance
        })
    };
    let lowest_ok = |a: &Vec3| {
        let (u, v) = plane_basis(a, &major);
        (0..36).all(|k| {
            let phi = TAU * k as f64 / 36.0;
            let (p, nrm) = on_ellipsoid(ellipsoid, &(u * phi.cos() + v * phi.sin()));
            above_table(&(p + nrm * offset))
        })
    };
    let (approach, from_above) = if lowest_ok(&along_major) {
        (along_major, false)
    } else {
        (-up, true)
    };
    let (u, v) = plane_basis(&approach, &major);
    // the object's extent toward the palm: the support of the ellipsoid along −approach
    let (far, _) = on_ellipsoid(ellipsoid, &(-approach));
    let reach_back = (far - ellipsoid.centre).dot(&(-approach)).abs();
    let least_standoff = reach_back + opts.safety_distance;
    let align =
        UnitQuaternion::rotation_between(&hand.approach_axis, &approach).unwrap_or_else(|| {
            let axis = plane_basis(&approach, &Vec3::x()).0;
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), std::f64::consts::PI)
        });
    let ik = IkOptions {
        tolerance: 1e-4,
        max_iterations: 60,
        restarts: 6,
        ..IkOptions::default()
    };
    let mut best: Option<HandPreshape> = None;
    let mut closest = (fingers[0], f64::INFINITY);
    let standoffs = (opts.standoff_range / opts.standoff_step).ceil() as usize;
    for r in 0..opts.rolls.max(1) {
        let roll = TAU * r as f64 / opts.rolls.max(1) as f64;
        let rotation =
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(approach), roll) * align;
        // the pattern's phase: the circular mean of the fingers' base azimuths less their slots
        let (mut sx, mut sy) = (0.0, 0.0);
        for (i, &f) in fingers.iter().enumerate() {
            let base = rotation * hand.fingers[f].chain.joints[0].origin.translation.vector;
            let azimuth = base.dot(&v).atan2(base.dot(&u)) - TAU * i as f64 / n as f64;
            sx += azimuth.cos();
            sy += azimuth.sin();
        }
        let phase = sy.atan2(sx);
        let mut contacts = Vec::with_capacity(n);
        let mut normals = Vec::with_capacity(n);
        for i in 0..n {
            let phi = phase + TAU * i as f64 / n as f64;
            let (p, nrm) = on_ellipsoid(ellipsoid, &(u * phi.cos() + v * phi.sin()));
            contacts.push(p);
            normals.push(nrm);
        }
        let targets: Vec<Vec3> = contacts
            .iter()
            .zip(&normals)
            .map(|(p, nrm)| p + nrm * offset)
            .collect();
        if !targets.iter().all(above_table) {
            continue;
        }
        let mut joints: Vec<DVector<f64>> =
            hand.fingers.iter().map(|f| f.chain.mid_range()).collect();
        for s in 0..=standoffs {
            let standoff = least_standoff + s as f64 * opts.standoff_step;
            let palm = Isometry3::from_parts(
                Translation3::from(ellipsoid.centre - approach * standoff),
                rotation,
            );
            let to_palm = palm.inverse();
            let mut ok = true;
            let mut least = f64::INFINITY;
            for (i, &f) in fingers.iter().enumerate() {
                let chain = &hand.fingers[f].chain;
                let target = (to_palm * nalgebra::Point3::from(targets[i])).coords;
                let sol = chain.inverse(&target, &joints[f], &ik);
                if !sol.reached {
                    if sol.residual < closest.1 {
                        closest = (f, sol.residual);
                    }
                    ok = false;
                    break;
                }
                least = least
                    .min(chain.manipulability(&sol.q) / hand.fingers[f].typical_manipulability);
                joints[f] = sol.q;
            }
            if !ok {
                continue;
            }
            let active: Vec<(usize, &DVector<f64>)> =
                fingers.iter().map(|&f| (f, &joints[f])).collect();
            if fingers_collide(hand, &active).is_some() {
                continue;
            }
            if best
                .as_ref()
                .is_none_or(|b| least > b.manipulability + 1e-9)
            {
                best = Some(HandPreshape {
                    approach,
                    from_above,
                    palm,
                    fingers: fingers.to_vec(),
                    contacts: contacts.clone(),
                    normals: normals.clone(),
                    targets: targets.clone(),
                    joints: joints.clone(),
                    manipulability: least,
                });
            }
        }
    }
    let mut best = best.ok_or(HandPreshapeError::Unreachable {
        finger: closest.0,
        residual_mm: closest.1 * 1e3,
    })?;
    park_idle_fingers(hand, ellipsoid, &mut best);
    Ok(best)
}

/// Puts every finger that does not take part where it is farthest from the grasping fingers
/// and clear of the object (no link point inside the ellipsoid enlarged by 20 %): the best of
/// its mid-range and 63 seeded configurations.
fn park_idle_fingers(hand: &Hand, ellipsoid: &Ellipsoid, pre: &mut HandPreshape) {
    let mut rng = crate::rng::SplitMix64::new(0x1d1e);
    for f in 0..hand.fingers.len() {
        if pre.fingers.contains(&f) {
            continue;
        }
        let chain = &hand.fingers[f].chain;
        let active: Vec<Vec<super::Capsule>> = pre
            .fingers
            .iter()
            .map(|&g| super::capsules(hand, g, &pre.joints[g]))
            .collect();
        let clearance = |q: &DVector<f64>| {
            let own = super::capsules(hand, f, q);
            let touches_object = own.iter().any(|c| {
                [c.a, (c.a + c.b) * 0.5, c.b]
                    .iter()
                    .any(|p| ellipsoid.level(&(pre.palm * nalgebra::Point3::from(*p)).coords) < 1.2)
            });
            if touches_object {
                return f64::NEG_INFINITY;
            }
            active
                .iter()
                .flatten()
                .flat_map(|c| own.iter().map(move |o| o.gap(c)))
                .fold(f64::INFINITY, f64::min)
        };
        let mid = chain.mid_range();
        let mut best = (mid.clone(), clearance(&mid));
        for _ in 0..63 {
            let q = chain.random_configuration(&mut rng);
            let c = clearance(&q);
            if c > best.1 {
                best = (q, c);
            }
        }
        pre.joints[f] = best.0;
    }
}

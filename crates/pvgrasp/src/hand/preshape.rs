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
//! - The ellipsoid wraps the polyhedron P of the silhouettes' boxes, so it is much larger than
//!   the object (for the 11 cm teddy bear its semi-axes are 11, 7 and 4 cm): a human-sized
//!   hand cannot reach round its equator. When no pose reaches the grasp plane through the
//!   centre (or, for a flat object, that plane puts a fingertip below the table), the plane is
//!   moved toward the palm in steps of `plane_step`, still normal to the approach, the grasp
//!   still equilateral about the section's centre, at most `max_plane_shift` of the way to the
//!   ellipsoid's end; `plane_offset` in the result says how far.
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

/// Parameters of the hand preshape. (As a configuration table, without `safety_distance`:
/// that is the planner's δ_f.)
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PreshapeOptions {
    /// δ_f, the fingertips' distance from the surface (m; §VII-A: 0.02).
    #[serde(skip)]
    pub safety_distance: f64,
    /// Rolls of the palm about the approach axis tried, evenly spaced over a turn.
    pub rolls: usize,
    /// Standoff step (m) and how far beyond the least standoff the search goes (m).
    pub standoff_step: f64,
    pub standoff_range: f64,
    /// The fingertip spheres must stay this far above the table (m).
    pub table_clearance: f64,
    /// Step of the grasp plane's shift toward the palm when the centre plane is out of reach
    /// (m; see the module documentation).
    pub plane_step: f64,
    /// The farthest shift, as a fraction of the ellipsoid's extent toward the palm (0.85: the
    /// section's radius is still half the equator's).
    pub max_plane_shift: f64,
}

impl Default for PreshapeOptions {
    fn default() -> Self {
        Self {
            safety_distance: 0.02,
            rolls: 24,
            standoff_step: 0.005,
            standoff_range: 0.15,
            table_clearance: 0.005,
            plane_step: 0.005,
            max_plane_shift: 0.85,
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
    /// How far the grasp plane was moved from the centre toward the palm (m; 0: the paper's
    /// plane through the centre).
    pub plane_offset: f64,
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
    #[error("every palm pose that reaches the initial targets has colliding fingers")]
    Collisions,
    #[error("every grasp plane within the object's extent puts a fingertip below the table")]
    BelowTable,
}

/// Unit vectors (u, v) spanning the plane normal to `a`, right-handed with it, u along the
/// part of `hint` in that plane when it has one.
fn plane_basis(a: &Vec3, hint: &Vec3) -> (Vec3, Vec3) {
    let u = (hint - a * a.dot(hint))
        .try_normalize(1e-9)
        .unwrap_or_else(|| a.cross(&Vec3::x()).try_normalize(1e-9).unwrap_or(Vec3::y()));
    (u, a.cross(&u))
}

/// The point where the ray from `from` (inside `e`) along unit `d` leaves the ellipsoid, and
/// the outward normal there.
fn on_ellipsoid(e: &Ellipsoid, from: &Vec3, d: &Vec3) -> (Vec3, Vec3) {
    let inv_sq = Matrix3::from_diagonal(&e.semi_axes.map(|s| 1.0 / (s * s)));
    let m = e.axes * inv_sq * e.axes.transpose();
    let r = from - e.centre;
    let (a, b, k) = (d.dot(&(m * d)), d.dot(&(m * r)), r.dot(&(m * r)));
    let t = (-b + (b * b - a * (k - 1.0)).max(0.0).sqrt()) / a;
    let p = from + d * t;
    (p, (m * (p - e.centre)).normalize())
}

/// Everything the pose search of one grasp plane needs.
struct Search<'a> {
    hand: &'a Hand,
    ellipsoid: &'a Ellipsoid,
    fingers: &'a [usize],
    approach: Vec3,
    u: Vec3,
    v: Vec3,
    /// Rotation taking the hand's approach axis onto `approach`.
    align: UnitQuaternion<f64>,
    least_standoff: f64,
    /// Fingertip target offset from the surface (m): δ_f + fingertip radius.
    offset: f64,
    /// An upper bound of each finger's reach from its first joint (m).
    reach: Vec<f64>,
    opts: &'a PreshapeOptions,
    ik: IkOptions,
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
    let ring = |a: &Vec3, from: &Vec3| {
        let (u, v) = plane_basis(a, &major);
        (0..36).all(|k| {
            let phi = TAU * k as f64 / 36.0;
            let (p, nrm) = on_ellipsoid(ellipsoid, from, &(u * phi.cos() + v * phi.sin()));
            above_table(&(p + nrm * offset))
        })
    };
    let (approach, from_above) = if ring(&along_major, &ellipsoid.centre) {
        (along_major, false)
    } else {
        (-up, true)
    };
    let (u, v) = plane_basis(&approach, &major);
    // the object's extent toward the palm: the support of the ellipsoid along −approach
    let (far, _) = on_ellipsoid(ellipsoid, &ellipsoid.centre, &(-approach));
    let reach_back = (far - ellipsoid.centre).dot(&(-approach)).abs();
    let align =
        UnitQuaternion::rotation_between(&hand.approach_axis, &approach).unwrap_or_else(|| {
            let axis = plane_basis(&approach, &Vec3::x()).0;
            UnitQuaternion::from_axis_angle(&Unit::new_normalize(axis), std::f64::consts::PI)
        });
    let reach = hand
        .fingers
        .iter()
        .map(|f| {
            let c = &f.chain;
            let links: f64 = c.joints[1..]
                .iter()
                .map(|j| j.origin.translation.vector.norm())
                .sum();
            // plus the travel of prismatic joints
            let slides: f64 = c
                .joints
                .iter()
                .filter(|j| j.motion == super::Motion::Prismatic)
                .map(|j| {
                    let (k, scale, shift) = match j.drive {
                        super::Drive::Actuated(k) => (k, 1.0, 0.0),
                        super::Drive::Mimic {
                            of,
                            multiplier,
                            offset,
                        } => (of, multiplier.abs(), offset.abs()),
                    };
                    let a = &c.actuated[k];
                    scale * a.upper.abs().max(a.lower.abs()) + shift
                })
                .sum();
            links + c.tip.translation.vector.norm() + slides
        })
        .collect();
    let search = Search {
        hand,
        ellipsoid,
        fingers,
        approach,
        u,
        v,
        align,
        least_standoff: reach_back + opts.safety_distance,
        offset,
        reach,
        opts,
        ik: IkOptions {
            tolerance: 1e-4,
            max_iterations: 60,
            restarts: 6,
            ..IkOptions::default()
        },
    };
    let mut closest = (fingers[0], f64::INFINITY);
    let mut any_above = false;
    let mut collided = false;
    let planes = (opts.max_plane_shift * reach_back / opts.plane_step.max(1e-4)).floor() as usize;
    for k in 0..=planes {
        let h = k as f64 * opts.plane_step;
        let from = ellipsoid.centre - approach * h;
        if !ring(&approach, &from) {
            continue;
        }
        any_above = true;
        if let Some(mut best) = search.plane(h, &mut closest, &mut collided, above_table) {
            best.from_above = from_above;
            park_idle_fingers(hand, ellipsoid, &mut best);
            return Ok(best);
        }
    }
    Err(if collided {
        HandPreshapeError::Collisions
    } else if any_above {
        HandPreshapeError::Unreachable {
            finger: closest.0,
            residual_mm: closest.1 * 1e3,
        }
    } else {
        HandPreshapeError::BelowTable
    })
}

impl Search<'_> {
    /// The best pose for the grasp plane `h` (m) toward the palm from the centre: over the
    /// rolls and standoffs, every finger reached, no collisions, the largest least
    /// manipulability. `closest` keeps the nearest miss (finger, residual in m); `collided`
    /// says whether a pose reached every target but had colliding fingers.
    fn plane(
        &self,
        h: f64,
        closest: &mut (usize, f64),
        collided: &mut bool,
        above_table: impl Fn(&Vec3) -> bool,
    ) -> Option<HandPreshape> {
        let (hand, fingers, n) = (self.hand, self.fingers, self.fingers.len());
        let from = self.ellipsoid.centre - self.approach * h;
        let mut best: Option<HandPreshape> = None;
        let standoffs = (self.opts.standoff_range / self.opts.standoff_step).ceil() as usize;
        let rolls = self.opts.rolls.max(1);
        for r in 0..rolls {
            let roll = TAU * r as f64 / rolls as f64;
            let rotation =
                UnitQuaternion::from_axis_angle(&Unit::new_normalize(self.approach), roll)
                    * self.align;
            // the pattern's phase: the circular mean of the fingers' base azimuths less their
            // slots
            let (mut sx, mut sy) = (0.0, 0.0);
            for (i, &f) in fingers.iter().enumerate() {
                let base = rotation * hand.fingers[f].chain.joints[0].origin.translation.vector;
                let azimuth =
                    base.dot(&self.v).atan2(base.dot(&self.u)) - TAU * i as f64 / n as f64;
                sx += azimuth.cos();
                sy += azimuth.sin();
            }
            let phase = sy.atan2(sx);
            let (contacts, normals): (Vec<Vec3>, Vec<Vec3>) = (0..n)
                .map(|i| {
                    let phi = phase + TAU * i as f64 / n as f64;
                    on_ellipsoid(
                        self.ellipsoid,
                        &from,
                        &(self.u * phi.cos() + self.v * phi.sin()),
                    )
                })
                .unzip();
            let targets: Vec<Vec3> = contacts
                .iter()
                .zip(&normals)
                .map(|(p, nrm)| p + nrm * self.offset)
                .collect();
            if !targets.iter().all(&above_table) {
                continue;
            }
            let mut joints: Vec<DVector<f64>> =
                hand.fingers.iter().map(|f| f.chain.mid_range()).collect();
            for s in 0..=standoffs {
                let standoff = self.least_standoff + s as f64 * self.opts.standoff_step;
                let palm = Isometry3::from_parts(
                    Translation3::from(self.ellipsoid.centre - self.approach * standoff),
                    rotation,
                );
                let Some(least) = self.reach_all(&palm, &targets, &mut joints, closest) else {
                    continue;
                };
                let active: Vec<(usize, &DVector<f64>)> =
                    fingers.iter().map(|&f| (f, &joints[f])).collect();
                if fingers_collide(hand, &active).is_some() {
                    *collided = true;
                    continue;
                }
                if best
                    .as_ref()
                    .is_none_or(|b| least > b.manipulability + 1e-9)
                {
                    best = Some(HandPreshape {
                        approach: self.approach,
                        from_above: false,
                        palm,
                        fingers: fingers.to_vec(),
                        contacts: contacts.clone(),
                        normals: normals.clone(),
                        targets: targets.clone(),
                        joints: joints.clone(),
                        manipulability: least,
                        plane_offset: h,
                    });
                }
            }
        }
        best
    }

    /// IK of every grasping finger to its target with the palm at `palm`, warm-started from and
    /// written to `joints`; the least relative manipulability, or `None` if a finger misses.
    fn reach_all(
        &self,
        palm: &Isometry3<f64>,
        targets: &[Vec3],
        joints: &mut [DVector<f64>],
        closest: &mut (usize, f64),
    ) -> Option<f64> {
        let to_palm = palm.inverse();
        let mut least = f64::INFINITY;
        for (i, &f) in self.fingers.iter().enumerate() {
            let finger = &self.hand.fingers[f];
            let target = (to_palm * nalgebra::Point3::from(targets[i])).coords;
            let base = finger.chain.joints[0].origin.translation.vector;
            if (target - base).norm() > self.reach[f] {
                let short = (target - base).norm() - self.reach[f];
                if short < closest.1 {
                    *closest = (f, short);
                }
                return None;
            }
            let sol = finger.chain.inverse(&target, &joints[f], &self.ik);
            if !sol.reached {
                if sol.residual < closest.1 {
                    *closest = (f, sol.residual);
                }
                return None;
            }
            least = least.min(finger.chain.manipulability(&sol.q) / finger.typical_manipulability);
            joints[f] = sol.q;
        }
        Some(least)
    }
}

/// Puts every finger that does not take part where it is farthest from the grasping fingers
/// and clear of the object (no link point inside the ellipsoid): the best of its mid-range,
/// its joint-range corners and 47 seeded random configurations.
fn park_idle_fingers(hand: &Hand, ellipsoid: &Ellipsoid, pre: &mut HandPreshape) {
    let mut rng = crate::rng::SplitMix64::new(0x1d1e);
    for f in 0..hand.fingers.len() {
        if pre.fingers.contains(&f) {
            continue;
        }
        let chain = &hand.fingers[f].chain;
        let active: Vec<super::Capsule> = pre
            .fingers
            .iter()
            .flat_map(|&g| super::capsules(hand, g, &pre.joints[g]))
            .collect();
        // candidates rank by: clear of the grasping fingers, then clear of the object (no
        // link point inside the ellipsoid), then the gap to the grasping fingers
        let rank = |q: &DVector<f64>| {
            let own = super::capsules(hand, f, q);
            let touches_object = own.iter().any(|c| {
                [c.a, (c.a + c.b) * 0.5, c.b]
                    .iter()
                    .any(|p| ellipsoid.level(&(pre.palm * nalgebra::Point3::from(*p)).coords) < 1.0)
            });
            let gap = active
                .iter()
                .flat_map(|c| own.iter().map(move |o| o.gap(c)))
                .fold(f64::INFINITY, f64::min);
            (gap >= 0.0, !touches_object, gap)
        };
        let dof = chain.dof().min(10);
        let corners = (0..1usize << dof).map(|bits| {
            DVector::from_fn(chain.dof(), |k, _| {
                let (l, u) = chain.actuated[k].bounded_range();
                if k < dof && bits & (1 << k) != 0 {
                    u
                } else {
                    l
                }
            })
        });
        let candidates = std::iter::once(chain.mid_range())
            .chain(corners)
            .chain((0..47).map(|_| chain.random_configuration(&mut rng)));
        let best = candidates
            .map(|q| {
                let r = rank(&q);
                (q, r)
            })
            .fold(
                None::<(DVector<f64>, (bool, bool, f64))>,
                |best, (q, r)| match best {
                    Some(b) if b.1 >= r => Some(b),
                    _ => Some((q, r)),
                },
            );
        if let Some((q, _)) = best {
            pre.joints[f] = q;
        }
    }
}

//! Beyond the paper: the ascent (`ascent.rs`) from more than one start (`Ascent::starts`,
//! `Ascent::start_tilt`, `Ascent::start_shift`, `Ascent::start_saddle`).
//!
//! A hill climb of a quality measure ends at the first local optimum above where it starts, and the
//! paper's grasp is one start only: planar, equilateral, centred on c_m, turned about the approach
//! axis wherever the forces left it. The other starts are that grasp turned about the approach axis
//! through c_m by the fractions j / `starts` (j = 1 … `starts` − 1) of one finger slot, 2π / n_f
//! (past half a slot, the other way round: a turn by a whole slot gives the same contacts to other
//! fingers), tilted by ± `start_tilt` about two axes of the preshape's grasp plane through c_m, and
//! — with k_cm = 0 only, since a shifted plane leaves c_m — shifted along that plane's normal by ±
//! `start_shift` ρ (the frictionless measures reward contacts far from c_m: on the teddy at k_cm =
//! 0 the Q2 optimum holds the head, and the climb from its middle reached 71% of it, from the
//! shifted start 92%; the bottle's Q1 optimum has a finger on the cap, 46% → 97%: `pvgrasp demo`,
//! with its pair moves), and — with four fingers or more — bent into a saddle each way: each
//! contact moved along that normal by ± `start_saddle` ρ cos 2θ, θ its angle about the normal
//! from the first contact's, so that alternate contacts go up and down while the least-squares
//! plane stays (three contacts always lie in a plane, and no rigid motion of a planar grasp
//! bends it). The bottle's best grasps with four fingers hold it at two heights: with the
//! saddles at 0.2 ρ `pvgrasp demo`'s bottle rose at k_cm = 1 from 81%, 70% and 89% of the
//! global Q1, Q2 and Q3 optima to 85%, 84% and 99%, at k_cm = 0 Q3 from 88% to 99%, and
//! `compare builtin:bottle --fingers 4` at k_cm = 1 Q3 from 83% to 101% (0.1286 → 0.1572, above
//! the search's 0.1555), Q1 0.2216 → 0.2477 (the search's optimum 0.2263); at 0.15 ρ and 0.25
//! ρ the demo's k_cm = 1 Q1 and Q2 stayed at 81% and 70%. The contacts slide there along the surface at rest (in steps of 0.5 mm,
//! each turned point projected back on the surface) while no contact jumps (across a valley of
//! the surface), the hand holds every via point (2 mm apart) of the way, the fingertips clear
//! the table and fit beside the surface, and the grasp plane keeps the constraints the climb
//! keeps (near c_m with k_cm > 0, within `max_plane_tilt` of the preshape's; or no farther than
//! the paper's grasp). A start is climbed from the end of its way, or from the last via point
//! held where the way ended sooner if that is at least `start_least_way` of it (Q1, Q2; for Q3
//! `start_least_way_q3`, the whole way by default), its contacts on distinct grid points. The
//! starts are climbed on as many threads as there are cores, each thread taking the next start
//! left in order (a thread per start, 8–10 of them on two cores, made the teddy's k_cm = 0 Q3
//! plan about 6 ms slower, in 85 ms), and share what their hulls showed
//! (`quality::EpsilonMemo`: climbs that end at one grasp measure the same trials round it; the
//! teddy's k_cm = 1 Q3 plan 62.6 → 56.1 ms, k_cm = 0 77.6 → 75.6 ms, medians of seven, the same
//! plans); the grasp of the highest climb is the plan, and its trajectory follows the way to its
//! start and then its climb. `starts = 1` with `start_tilt = 0`, `start_shift = 0` and
//! `start_saddle = 0` is the one climb from the paper's grasp.
//!
//! Measured with `pvgrasp eval ../shared/objects/objects.json` (genus-0 grasps held, of 50 with
//! 3 fingers / 50 with 4, at 1280x960 and at 640x480): one start 45 / 45 and 44 / 47; four
//! turns 47 / 46 and 44 / 47; four turns and four tilts (the defaults) 46 / 47 and 44 / 47. On
//! Table I the starts matter more (`pvgrasp compare builtin:teddy` and `builtin:bottle --fingers
//! 4`, local as a share of the global optimum, one start → the defaults): the teddy's k_cm = 1
//! Q1 56% → 100% (the global grasp itself, d_M = 0) and Q2 95% → 100% (d_M = 0), k_cm = 0 Q3
//! 84% → 100%; the bottle's k_cm = 1 Q1 40% → 96%, k_cm = 0 Q2 16% → 91%. The local plan takes
//! about twice as long (the teddy 35–63 → 60–142 ms on 2 cores).

use super::ascent::{ranked, TRAIL_SPACING};
use super::trail::Climb;
use super::{fingertip_clears_table, Grasp, Planner};
use crate::hand::{closing_palm, fingertip_centres};
use crate::membrane::Snapshot;
use crate::quality::{EpsilonMemo, Measure};
use crate::Vec3;
use nalgebra::{Unit, UnitQuaternion};

/// The tilted starts: each way about two axes.
const TILTS: usize = 4;

/// The shifted starts: each way along the preshape's plane normal.
const SHIFTS: usize = 2;

/// The saddle starts (four fingers or more): each way.
const SADDLES: usize = 2;

/// The way from the paper's grasp to a start: turned by `angle` (rad) about `axis` through c_m,
/// then moved by `shift` (m), and each contact by `saddle` (m, along the preshape's plane
/// normal) times cos 2θ, θ its angle about that normal from the first contact's.
#[derive(Clone, Copy)]
struct Way {
    axis: Unit<Vec3>,
    angle: f64,
    shift: Vec3,
    saddle: f64,
}

impl super::Ascent {
    /// The starts besides the paper's grasp of `fingers` contacts: `starts` − 1 turns, the
    /// tilts when `start_tilt` > 0, with `k_cm` = 0 the shifts when `start_shift` > 0, and
    /// with four fingers or more the saddles when `start_saddle` > 0.
    pub fn other_starts(&self, k_cm: f64, fingers: usize) -> usize {
        self.starts.max(1) - 1
            + if self.start_tilt > 0.0 { TILTS } else { 0 }
            + if self.start_shift > 0.0 && k_cm == 0.0 {
                SHIFTS
            } else {
                0
            }
            + if self.saddles(fingers) { SADDLES } else { 0 }
    }

    /// Whether a grasp of `fingers` contacts is also climbed from the saddles: four or more
    /// (three always lie in a plane), with `start_saddle` > 0.
    pub fn saddles(&self, fingers: usize) -> bool {
        self.start_saddle > 0.0 && fingers >= 4
    }
}

impl Planner<'_> {
    /// The ascent from every start (see the module documentation), the starts climbed in
    /// parallel; the moves of the climb taken.
    pub(super) fn ascend_from_starts(&mut self, snap: &Snapshot) -> usize {
        let Some(paper) = self.history.last().cloned() else {
            return 0;
        };
        let ascent = self.params.ascent;
        let slot = std::f64::consts::TAU / paper.contacts.len() as f64;
        let axis = Unit::new_normalize(self.approach);
        // the way to each start; the paper's grasp first
        let turn = |axis, angle| Way {
            axis,
            angle,
            shift: Vec3::zeros(),
            saddle: 0.0,
        };
        let mut ways: Vec<Way> = (0..ascent.starts.max(1))
            .map(|j| {
                let angle = slot * j as f64 / ascent.starts as f64;
                turn(
                    axis,
                    if angle > slot / 2.0 {
                        angle - slot
                    } else {
                        angle
                    },
                )
            })
            .collect();
        let n = self.preshape_normal;
        if ascent.start_tilt > 0.0 {
            // about two axes in the preshape's grasp plane, each way
            let u = Unit::new_normalize(n.cross(&[Vec3::x(), Vec3::y(), Vec3::z()][n.iamin()]));
            for a in [u, Unit::new_normalize(n.cross(&u))] {
                ways.push(turn(a, ascent.start_tilt));
                ways.push(turn(a, -ascent.start_tilt));
            }
        }
        let k_cm = self.params.gains.k_cm;
        if ascent.start_shift > 0.0 && k_cm == 0.0 {
            // along the plane's normal, each way (with k_cm > 0 off c_m: no start)
            let shift = n * ascent.start_shift * self.center_of_mass(snap).1;
            for shift in [shift, -shift] {
                ways.push(Way {
                    shift,
                    ..turn(axis, 0.0)
                });
            }
        }
        if ascent.saddles(paper.contacts.len()) {
            // bent along the plane's normal, each way (the least-squares plane stays)
            let saddle = ascent.start_saddle * self.center_of_mass(snap).1;
            for saddle in [saddle, -saddle] {
                ways.push(Way {
                    saddle,
                    ..turn(axis, 0.0)
                });
            }
        }
        debug_assert_eq!(
            ways.len(),
            1 + ascent.other_starts(k_cm, paper.contacts.len())
        );
        if ascent.measure.is_none() || ways.len() == 1 {
            // one start: the climb from the paper's grasp, here
            let climb = self.ascend(snap, &EpsilonMemo::default());
            self.starts_climbed = 1;
            self.lay_trail(snap, &climb.trail);
            return climb.moves;
        }
        let origin: &Planner = self;
        let paper = &paper;
        // the climbs' exact ε, for the others (several climbs end at one grasp)
        let measured = EpsilonMemo::default();
        let climb_from = |j: usize| {
            let way = ways[j];
            let mut planner = origin.clone();
            if j > 0 && !planner.slide(snap, paper, way) {
                return None;
            }
            let climb = planner.ascend(snap, &measured);
            Some((j, climb, planner))
        };
        // as many threads as cores, each taking the next start left (in order; not on rayon's
        // pool, `cores`)
        let mut climbs: Vec<(usize, Climb, Planner)> =
            crate::cores::each_on_cores(ways.len(), || (), |_, j| climb_from(j))
                .into_iter()
                .flatten()
                .collect();
        // the highest climb, of equal ones the first, whose hand closes on its contacts as the
        // trajectory will close it (the paper's grasp's, the first, kept whatever): asked
        // highest first, so that only the climbs that could be the plan pay for the closing's
        // search of palm turns (13 ms where it fails, on 4 of the bottle's 10 k_cm = 0 Q1 climbs)
        let climbed = climbs.len();
        let key = |c: &Climb| {
            let v = ranked(c.value);
            if v.is_nan() {
                f64::NEG_INFINITY
            } else {
                v
            }
        };
        climbs.sort_by(|a, b| key(&b.1).total_cmp(&key(&a.1)).then(a.0.cmp(&b.0)));
        let Some((_, climb, best)) = climbs
            .into_iter()
            .find(|(j, _, planner)| *j == 0 || planner.closes())
        else {
            return 0;
        };
        *self = best;
        self.starts_climbed = climbed;
        self.lay_trail(snap, &climb.trail);
        climb.moves
    }

    /// Whether the hand closes on the last grasp's contacts as the trajectory will close it
    /// (`hand::closing_palm`, from the grasp's joints): every finger within `reach_tolerance`
    /// of its contact.
    fn closes(&self) -> bool {
        let Some(g) = self.history.last() else {
            return false;
        };
        let centres = fingertip_centres(&g.contacts, &g.normals, self.hand.fingertip_radius);
        let tolerance = self.params.reach_tolerance;
        closing_palm(
            self.hand,
            &self.fingers,
            &g.palm,
            &centres,
            &g.joints,
            tolerance,
        )
        .1 <= tolerance
    }

    /// Moves the contacts of `paper` the `way` to a start (turned about an axis through c_m,
    /// then shifted), sliding on the surface at rest, with via points every `TRAIL_SPACING`
    /// pushed on the history; whether every one of them is a grasp the climb may start from
    /// (see the module documentation).
    fn slide(&mut self, snap: &Snapshot, paper: &Grasp, way: Way) -> bool {
        let Some(rest) = self.rest.clone().filter(|q| q.step() == snap.step) else {
            return false;
        };
        let (c_m, _) = self.center_of_mass(snap);
        let limits = self.climb_limits(snap, paper);
        let (radius, delta) = (self.hand.fingertip_radius, self.params.safety_distance);
        let axis = way.axis;
        // each contact's move along the plane's normal: the shift and its part of the saddle
        let shifts = saddle_shifts(&paper.contacts, &c_m, &self.preshape_normal, way);
        let arc = paper
            .contacts
            .iter()
            .zip(&shifts)
            .map(|(p, shift)| {
                let v = p - c_m;
                (v - axis.into_inner() * v.dot(&axis)).norm() * way.angle.abs() + shift.norm()
            })
            .fold(0.0, f64::max);
        // marched in steps of a quarter of the via points' spacing, a via point every fourth
        let parts = 4 * ((arc / TRAIL_SPACING).ceil() as usize).max(1);
        let turn = UnitQuaternion::from_axis_angle(&axis, way.angle / parts as f64);
        let steps: Vec<Vec3> = shifts.iter().map(|s| s / parts as f64).collect();
        let mut contacts = paper.contacts.clone();
        let mut last = paper.contacts.clone();
        // each contact's grid point at this step, and at the last via point the hand held, with
        // how many via points it held
        let mut nearest = self.points.clone();
        let (mut held, mut held_points) = (0, None);
        'slide: for s in 1..=parts {
            // each contact turned from where the last step left it, back on the surface: it
            // slides along the surface; one that would jump (across a valley) ends the slide
            let mut normals = Vec::new();
            for (i, p) in contacts.iter_mut().enumerate() {
                let on = rest.project(&(c_m + turn * (*p - c_m) + steps[i]));
                if (on.point - last[i]).norm() > 2.0 * TRAIL_SPACING
                    || !fingertip_clears_table(self.table, &on.point, &on.normal, radius)
                {
                    break 'slide;
                }
                // the room the fingertip has there is the via point's standoff (kept for it)
                let Some(standoff) = rest.fitting_standoff(&on.point, &on.normal, delta) else {
                    break 'slide;
                };
                if let Some(kept) = self.off_grid.get_mut(i) {
                    *kept = Some((on.point, on.normal, standoff));
                }
                *p = on.point;
                normals.push(on.normal);
                nearest[i] = on.nearest;
            }
            if s % 4 != 0 {
                continue;
            }
            last.clone_from(&contacts);
            if !limits.allow(&contacts, &normals) {
                break;
            }
            let reached = self.reach_at(snap, contacts.clone(), normals);
            if !self.hand_holds(&self.joints, reached.ik_residual, limits.reach) {
                // the hand as at the last via point it held
                if let Some(g) = self.history.last().cloned() {
                    self.restore(&g);
                }
                break;
            }
            let grasp = self.grasp_of(snap, reached);
            self.history.push(Grasp {
                iteration: self.iterations,
                ..grasp
            });
            held += 1;
            held_points = Some(nearest.clone());
        }
        // the climb starts from the grid point nearest each contact, each its own, at the last
        // via point held if that is far enough along the way
        let least = match self.params.ascent.measure {
            Some(Measure::Q3) => self.params.ascent.start_least_way_q3,
            _ => self.params.ascent.start_least_way,
        };
        let Some(points) = held_points.filter(|_| held as f64 >= least * (parts / 4) as f64) else {
            return false;
        };
        if (1..points.len()).any(|i| points[..i].contains(&points[i])) {
            return false;
        }
        self.points = points;
        true
    }
}

/// Each move (m) of `contacts` (m) on the way to a start: `way.shift`, plus `way.saddle`
/// cos 2θ along the plane's unit `normal`, θ the contact's angle about it through `c_m` from
/// the first contact's.
fn saddle_shifts(contacts: &[Vec3], c_m: &Vec3, normal: &Vec3, way: Way) -> Vec<Vec3> {
    let first = contacts.first().map_or(Vec3::x(), |p| p - c_m);
    contacts
        .iter()
        .map(|p| {
            let theta = if way.saddle == 0.0 {
                0.0
            } else {
                super::angle_about(&first, &(p - c_m), normal)
            };
            way.shift + normal * way.saddle * (2.0 * theta).cos()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::{ranked, saddle_shifts, Way};
    use crate::rng::SplitMix64;
    use crate::Vec3;
    use nalgebra::Unit;

    /// A saddle moves four contacts 90° apart round c_m alternately up and down its plane's
    /// normal by the whole amount, two opposite ones not at all at 45° off, and adds the
    /// shift; the contacts' mean move is the shift, whatever the contacts' radii and turn.
    #[test]
    fn a_saddle_moves_the_contacts_by_cos_two_theta_along_the_normal() {
        let c_m = Vec3::new(0.1, -0.2, 0.05);
        let normal = Vec3::new(1.0, 2.0, 2.0) / 3.0;
        let u = normal.cross(&Vec3::x()).normalize();
        let v = normal.cross(&u);
        let mut rng = SplitMix64::new(7);
        for _ in 0..100 {
            let turn = rng.next_f64() * std::f64::consts::TAU;
            let shift = Vec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 0.01;
            let saddle = 0.02 * (rng.next_f64() - 0.5);
            let mut grasp = |angles: &[f64]| -> Vec<Vec3> {
                angles
                    .iter()
                    .map(|a| {
                        let r = 0.03 + 0.02 * rng.next_f64();
                        c_m + (u * (a + turn).cos() + v * (a + turn).sin()) * r
                    })
                    .collect()
            };
            let way = Way {
                axis: Unit::new_normalize(normal),
                angle: 0.0,
                shift,
                saddle,
            };
            let quarter = std::f64::consts::FRAC_PI_2;
            let moved = saddle_shifts(
                &grasp(&[0.0, quarter, 2.0 * quarter, 3.0 * quarter]),
                &c_m,
                &normal,
                way,
            );
            for (i, m) in moved.iter().enumerate() {
                let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
                assert!(
                    (m - shift - normal * saddle * sign).norm() < 1e-12,
                    "{i}: {m}"
                );
            }
            let mean = moved.iter().sum::<Vec3>() / 4.0;
            assert!((mean - shift).norm() < 1e-12);
            let off = saddle_shifts(
                &grasp(&[0.0, quarter / 2.0, 5.0 * quarter / 2.0]),
                &c_m,
                &normal,
                way,
            );
            assert!((off[1] - shift).norm() < 1e-12 && (off[2] - shift).norm() < 1e-12);
        }
    }

    /// `ranked` keeps the order of values, ties values a few roundings apart, and keeps apart
    /// values a millionth apart.
    #[test]
    fn ranked_values_keep_their_order_and_tie_within_roundings() {
        let mut rng = SplitMix64::new(3);
        let mut tied = 0;
        for _ in 0..10_000 {
            let a = (rng.next_f64() - 0.3) * 10f64.powi((rng.next_f64() * 6.0) as i32 - 3);
            let b = (rng.next_f64() - 0.3) * 10f64.powi((rng.next_f64() * 6.0) as i32 - 3);
            if a < b {
                assert!(ranked(a) <= ranked(b), "{a} {b}");
            }
            let near = a * (1.0 + 4.0 * f64::EPSILON);
            tied += usize::from(ranked(near) == ranked(a));
            assert_ne!(ranked(a * (1.0 + 1e-6)), ranked(a), "{a}");
        }
        // a tie is missed only where the two straddle a step of the ranking
        assert!(tied > 9_990, "{tied} of 10000 tied");
        assert_eq!(ranked(f64::NEG_INFINITY), f64::NEG_INFINITY);
    }
}

//! Beyond the paper (on by default, `PlannerParams::ascent`): once the paper's local search
//! (and the refinement) has ended on the surface at rest, the contacts climb a grasp quality
//! measure — Q3 by default — by hill climbing over the membrane's grid, one contact one grid
//! step at a time, while the hand still reaches the grasp. §V-B: "any quality index for the
//! grasp can be used in principle", and §VIII: "different grasp quality measures can be used in
//! the same framework"; the ascent is that, a local search of the measure from the paper's
//! locally optimal grasp.
//!
//! Why: the paper's forces make the grasp planar, equilateral and centred on c_m, which is not
//! the same as resisting disturbances. Over the corpus in simulation (`pvgrasp eval`), 15 of the
//! 16 grasps with Q3 above 0.2 held through the shake and none of the 10 with Q3 = 0 did; the
//! paper's grasps had Q3 of 0 to 0.3.
//!
//! Each move: for every contact, every point of the ring of the grid point it is at (the eight
//! around it, Fig. 7; a refined contact off the grid starts from the grid point nearest it) is
//! a candidate, the other contacts staying. A candidate must keep the fingers' order round the
//! plane, keep the fingertip above the table, leave the fingertip room to hover δ_f off the
//! surface, keep the grasp plane within `max_plane_tilt` (30°) of the hand preshape's (the
//! plane the fingers close in; the global search's limit, so that Table I compares searches of
//! the same grasps), and — when k_cm > 0, the paper's constraint — keep the grasp plane within
//! `plane_tolerance` of c_m (each limit, or no farther than at the start of the ascent). The
//! candidates that raise the measure are tried best first: the first whose fingertip targets
//! every finger reaches (within `reach_tolerance`, or no worse than at the start) without two
//! fingers colliding is taken, and becomes a via point of the trajectory (with via points every
//! 2 mm on the way, projected on the surface at rest). The ascent ends when
//! no candidate improves the measure by more than a millionth, or after `max_moves`. Where Q3
//! is 0 — the origin outside the hull of the cone wrenches, no force closure — it has no slope
//! to climb; the ascent climbs the hull's smallest facet offset instead
//! (`quality::signed_epsilon`: ε inside, minus how far outside the origin is).
//!
//! The climb is made from several starts (`starts`, 4, `start_tilt`, 15°, `start_shift`,
//! 0.4 ρ, and `start_saddle`, 0.2 ρ; `starts.rs`): the paper's grasp, three turns of it about
//! the approach axis, four tilts, with k_cm = 0 two shifts, and with four fingers or more two
//! saddles; the highest climb is the plan.
//!
//! A candidate must also leave the fingertip spheres apart at the contacts
//! (`hand::fingertips_apart`): the finger check is made at the standoff δ_f, where two
//! fingertips on nearby points of diverging normals still clear each other, though they could
//! not both touch there. (Over the corpus it changed no grasp; in the global search it
//! removed the teddy's k_cm = 0 Q2 optimum, three contacts within 12 mm on its head.)
//!
//! **Pair moves** (`pair_ring`, off by default; `compare` turns them on): where no move of one
//! contact r rings out is taken (r up to `pair_ring`), every two contacts move at once, each
//! within r rings, before the search looks farther out; of those that could improve the
//! measure the `pair_candidates` (16) best by value or bound are measured and tried for the
//! hand. Under the plane limits one contact can hardly move alone: on the bottle with 4
//! fingers at k_cm = 1 the Q1 and Q2 climbs stopped after 2–13 moves with every improving
//! move refused for the c_m limit or the hand, Q2 at 26% of the global optimum; with pair
//! moves, 101%. They are off in `plan` because over the corpus in simulation they raised the
//! grasps' Q3 (mean 0.142 → 0.145 with 3 fingers, 0.184 → 0.196 with 4) but held fewer:
//! genus-0 grasps held of 50 with 3 / 4 fingers, 44 / 46 against 46 / 47 at 1280x960, and
//! 41 / 45 against 44 / 47 at 640x480 — the grasps lost to misjudged normals (the membrane's
//! 27–53° off the object's), where a higher Q3 on the reconstruction is not a firmer grasp of
//! the object. Tried and rejected: pair moves only where a one-contact move improving the
//! measure was refused for the plane limits (44 / 48 at 1280x960, and Table I lower: the
//! teddy's k_cm = 0 Q2 89% → 70%); two rings (2–3 times the time, for 0.2% and 5% more on
//! two of the twelve rows of the teddy and the bottle); pair moves only after one
//! contact has tried every ring up to `max_ring` (the teddy's k_cm = 0 Q2 92% → 72%).
//!
//! Two departures from a plain one-ring climb, both measured over the corpus in simulation
//! (`pvgrasp eval ../shared/objects/objects.json`, genus-0 objects, grasps held of 50 with 3
//! fingers / 50 with 4, at 1280x960 and at 640x480):
//! - **Wider rings when stuck** (`max_ring`, 6): when no candidate one ring out is taken, the
//!   points two rings out are tried, then three, up to `max_ring`; after a move the search
//!   starts again one ring out. A hill climb on the bumpy surface of a visual hull stopped after
//!   1–14 moves at the first local optimum. (Only the new points of each ring are measured: the
//!   inner ones were rejected for the same grasp.)
//! - **Creases are penalised** (`crease_threshold` 60°, `crease_penalty` 0.3 per radian): the
//!   measure climbed is the grasp's minus `crease_penalty` times, summed over the contacts, how
//!   far each contact's crease (`Snapshot::crease_angle`, the largest angle between its normal
//!   and its ring's) exceeds the threshold. Where the membrane folds over a ridge of the visual
//!   hull or crumples across a concavity its normal is no guide to the object's: of the corpus
//!   grasps (640x480) with a contact creased by 80° or more, 6 of 15 were lost, against 6 of
//!   the other 89.
//!
//! | ascent | 1280x960 | 640x480 |
//! |---|---|---|
//! | one ring, no penalty (before) | 40 / 42 | 44 / 44 |
//! | one ring, creases penalised | 44 / 43 | 44 / 46 |
//! | up to 6 rings, no penalty | 43 / 43 | 45 / 46 |
//! | up to 2 / 3 / 4 rings, creases penalised | 43 / 43, 45 / 42, 45 / 42 | 43 / 47, 44 / 46, 44 / 47 |
//! | **up to 6 rings, creases penalised (the defaults)** | **45 / 45** | **44 / 47** |
//! | up to 6 rings, penalty 0.1 / 1.0 per radian | 45 / 45, 44 / 44 | 44 / 45, 45 / 48 |
//! | up to 6 rings, threshold 50° / 70° | 45 / 41, 45 / 45 | 43 / 48, 43 / 45 |
//!
//! Rejected (at 1280x960, then 640x480): the crease measured over the points within 5 or 10 mm
//! instead of the ring (6 rings, penalty 0.1: 44 / 41 and 45 / 44; 45 / 43 and 40 / 46);
//! friction cones narrowed by half the crease instead of a penalty (one ring: 37 / 41; 38 / 41);
//! candidates creased past 60° refused (one ring: 41 / 43; 42 / 44); wider rings as their 8
//! compass points only (43 / 45; 44 / 46).
//!
//! Inside the hull the exact Q3 of every candidate (a 6-D hull each) is most of the cost, so
//! the candidates are ranked first by an upper bound of ε — the support function of their
//! wrenches at its least over the facet normals of the current grasp's hull, which one move
//! barely changes — and measured exactly only while one could still come first, each hull
//! given up as soon as one of its facets is known to lie no farther from the origin than the
//! current value (`quality::epsilon_above`): the same order, and the same ascent, for a
//! fraction of the work. The teddy with 3 fingers on its final surface (`cargo bench --bench
//! planner`, with the paper's planner): one ring, 23 ms measuring every candidate, 13 ms with
//! the bound; up to six rings 36 ms with the bound, 22 ms with the hulls given up early. The
//! facet at which a hull is given up is kept, and a later candidate whose support along a kept
//! facet's normal is no higher than the current value is refused without a hull
//! (`quality::Cuts`; on the teddy's k_cm = 0 Q3 climbs, 1,007 of the 1,328 hulls that showed
//! a candidate no better); a candidate's bound is given up at the first facet that shows it no
//! better (`ContactSupport::bound_above`, the facets nearest the origin first): with these and
//! the IK's stall stop (`IkOptions::stall`), 18 ms; with the IK on buffers (`hand::box_qp`),
//! 17 ms; with the hull's facets turned about their horizon ridges (`quality::hull`), 13.4 ms;
//! with the bound skipping the directions the kept contacts already settle, 12.7 ms; with the
//! current grasp's supports kept from one stage to the next until it moves (the stages that
//! widen the rings made a hull each of the same grasp) and the standoffs' distance queries
//! pruned at δ_f (`SurfaceQuery::nearer_than`), 10.5 ms. The default climbs from eight starts
//! (`cargo bench --bench planner`, "Q3 ascent from eight starts"): 16.3 ms, then 15.6 ms
//! (14.6 ms with pair moves, from 17.4 ms) with two more hulls given up early: a candidate
//! measured while a better one is already measured is measured only as far as shows it ranks
//! below that one (`rank_below`; measured again, against the floor, should it come first once
//! that one is refused for the hand), and outside the hull each trial's ε only as far as shows
//! it no higher than the current value; and about 13 ms (both) with the supports of the grasp
//! moved to made from its hull, built whole when it was measured, instead of a hull of their own.
//! Since each trial's ε is found without its whole hull (grown from the facet nearest the origin,
//! `hull::least_offset_above`), the climbs take 5–22% fewer instructions, the grasp moved to given
//! a whole hull of its own (`plan` of `demo`'s views with measure Q3, callgrind's count of
//! `ascend`: the teddy's k_cm = 0 / 1 474 → 370 M and 279 → 237 M, the bottle's 392 → 371 M and
//! 125 → 116 M, the same plans); with the supports over only the facets grown until its ε is known
//! (`hull::nearest_facets`: fewer directions, each bound cheaper), the teddy's 256 M and 154 M,
//! the bottle's 258 M and 70 M. The bounds differ, so where pair moves keep the `pair_candidates`
//! best by bound other pairs may be kept: of the 30 rows of Table I (the teddy, the bottle, the
//! duck, the bunny, the cylinder) one changed, the duck's k_cm = 0 Q3, 0.1634 → 0.1639 (d_M
//! 22.6 → 32.2 mm), and of the twelve `demo`-config plans one took another way to the same grasp
//! (the teddy's k_cm = 1 Q3). Outside the hull (the grasp not yet in force closure) the
//! one-contact trials are measured lazily as well, best first, each only as far as shows it below
//! the best measured: the bottle's k_cm = 0 Q3 plan 121 → 103 ms (`plan` medians of five,
//! alternating), the teddy's within the noise.
//!
//! One thread: the parallel pipeline's planner runs beside the membrane on rayon's pool, and a
//! parallel iterator here could take up the membrane's blocking task and wait on itself.

use super::moves::{stage_moves, Moves};
use super::surface::crease_angles;
use super::trail::Climb;
use super::{fingertip_clears_table, keeps_order, Grasp, Planner};
use crate::hand::fingers_collide;
use crate::membrane::Snapshot;
use crate::quality::hull::nearest_facets;
use crate::quality::{
    bound_directions, cone_wrenches, epsilon_above, ContactSupport, Cuts, EpsilonMemo, Measure,
    QualityOptions,
};
use crate::Vec3;
use nalgebra::DVector;

/// |ε| below this: the origin lies on the wrench hull's boundary (a plateau of one-contact
/// moves; see `on_boundary`).
const ON_BOUNDARY: f64 = 1e-9;

/// A grasp whose origin lies on the hull's boundary, ranked by `wide`, its ε with cones twice
/// as wide: mapped into (−ON_BOUNDARY, ON_BOUNDARY), rising with it, so that it ranks below
/// every grasp inside the hull and above every one outside. (Three contacts of which two lie
/// nearly antipodal keep the origin on a facet for every one-contact move: the corpus teddy
/// with three fingers had nowhere to climb.)
fn on_boundary(wide: f64) -> f64 {
    if wide.is_finite() {
        0.999 * ON_BOUNDARY * (wide / 0.1).tanh()
    } else {
        -0.999 * ON_BOUNDARY
    }
}

/// The spacing of the via points along a move (m).
pub(super) const TRAIL_SPACING: f64 = 2e-3;

/// A candidate grasp of the ascent: which contacts move to which grid points (one contact, or
/// two in a pair move), and its value (`exact`) or an upper bound of it.
struct Candidate {
    moves: Moves,
    value: f64,
    exact: bool,
}

/// A value as the ascent ranks it: its lowest 16 mantissa bits cleared (equal to about 1e-11
/// relative; monotone). Where a contact moves without changing the hull's nearest facet, Q3
/// has plateaus, whose candidates' values differ only by rounding; ranked by their last bits,
/// the climb would follow the hull's roundings (another hull code, another CPU: another
/// grasp), where ranked so they tie and the lower moves come first.
pub(super) fn ranked(value: f64) -> f64 {
    if value.is_finite() {
        f64::from_bits(value.to_bits() & !RANK_CLASS)
    } else {
        value
    }
}

/// The mantissa bits `ranked` clears: values that differ only in them rank together.
const RANK_CLASS: u64 = 0xffff;

/// The largest value that `ranked` puts below the finite nonzero `value` (`None` for any
/// other): a candidate whose value is at most this is taken after one of `value`. (`ranked`
/// clears low bits of the magnitude: below a positive value's class the next float down,
/// below a negative one's the start of the next class out.)
pub(super) fn rank_below(value: f64) -> Option<f64> {
    if !value.is_finite() {
        return None;
    }
    let bits = ranked(value).to_bits();
    let below = if value > 0.0 {
        bits.checked_sub(1)?
    } else if value < 0.0 {
        bits.checked_add(RANK_CLASS + 1)?
    } else {
        return None;
    };
    Some(f64::from_bits(below)).filter(|b| b.is_finite())
}

/// The order candidates are taken in: by value (`ranked`), a bound before an exact value
/// equal to it (it might be better), then the lower (contact, point) moves.
fn rank(a: &Candidate, b: &Candidate) -> std::cmp::Ordering {
    ranked(a.value)
        .total_cmp(&ranked(b.value))
        .then_with(|| b.exact.cmp(&a.exact))
        .then_with(|| b.moves.cmp(&a.moves))
}

impl Planner<'_> {
    /// The ascent (see the module documentation) from the last grasp of the history, on
    /// `snap`, the surface at rest, each move's grasp pushed on the history; its via points
    /// are left to `lay_trail`, for the climb chosen. `measured` keeps the exact ε of its
    /// trials for the other climbs on `snap` (`quality::EpsilonMemo`).
    pub(super) fn ascend(&mut self, snap: &Snapshot, measured: &EpsilonMemo) -> Climb {
        let ascent = self.params.ascent;
        let Some(measure) = ascent.measure else {
            return Climb::none();
        };
        let Some(start) = self.history.last().cloned() else {
            return Climb::none();
        };
        let (c_m, rho) = self.center_of_mass(snap);
        let wide = QualityOptions {
            mu: 2.0 * ascent.quality.mu,
            ..ascent.quality
        };
        // the signed ε (`quality::signed_epsilon`) where it is above `least`, else −∞
        let epsilon_at = |p: &[Vec3], n: &[Vec3], q: &QualityOptions, least: f64| {
            cone_wrenches(p, n, &c_m, rho, q)
                .ok()
                .and_then(|w| epsilon_above(&w, least))
                .unwrap_or(f64::NEG_INFINITY)
        };
        // the grasp's value, only where it may be above `least` (else −∞; all of it where
        // `least` is NaN): for Q3 outside the wrench hull a value is ε itself, so a hull that
        // shows ε at or below both `least` and the boundary is given up half built
        // (`hull::least_offset_above`), the same answers; Q1 and Q2 without the singular values
        // where GᵀG's factorisation shows them below (`Measure::frictionless_above`)
        let value_above = |p: &[Vec3], n: &[Vec3], least: f64| match measure {
            // where ε is 0 (the origin outside the wrench hull), how far outside it is; on the
            // hull's boundary, ε with cones twice as wide
            Measure::Q3 => {
                let floor = if least.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    least.min(-ON_BOUNDARY)
                };
                let e = epsilon_at(p, n, &ascent.quality, floor);
                if e.abs() < ON_BOUNDARY {
                    on_boundary(epsilon_at(p, n, &wide, f64::NEG_INFINITY))
                } else {
                    e
                }
            }
            _ => measure
                .frictionless_above(p, n, &c_m, rho, least)
                .unwrap_or(0.0),
        };
        let value_of = |p: &[Vec3], n: &[Vec3]| value_above(p, n, f64::NEG_INFINITY);
        let rest = self.rest.clone().filter(|q| q.step() == snap.step);
        // the penalty of contacts at grid points `points` for their creases (on the surface at
        // rest its creases are found once for every climb)
        let angles = rest.as_ref().map_or_else(
            || std::borrow::Cow::Owned(crease_angles(snap)),
            |q| std::borrow::Cow::Borrowed(q.crease_angles()),
        );
        let crease: Vec<f64> = angles
            .iter()
            .map(|a| (a - ascent.crease_threshold).max(0.0))
            .collect();
        let penalty = |points: &[usize]| {
            ascent.crease_penalty * points.iter().map(|&k| crease[k]).sum::<f64>()
        };
        let wrenches = |p: &[Vec3], n: &[Vec3]| cone_wrenches(p, n, &c_m, rho, &ascent.quality);
        // the cone wrenches of a contact at each grid point a trial's bound has asked (made
        // once a climb: the stages ask them of every trial)
        let point_wrenches =
            std::cell::RefCell::new(vec![None::<Option<Vec<[f64; 6]>>>; snap.positions.len()]);
        let approach = self.approach;
        let limits = self.climb_limits(snap, &start);
        let (radius, delta) = (self.hand.fingertip_radius, self.params.safety_distance);
        let table = self.table;
        // whether a fingertip touching grid point k clears the table and has room to hover δ_f
        // off the surface at rest (each point's room found once, `SurfaceQuery::fits_at`)
        let fits_at = |k: usize| {
            fingertip_clears_table(table, &snap.positions[k], &snap.normals()[k], radius)
                && rest.as_ref().is_none_or(|q| q.fits_at(k, delta))
        };
        // each contact's grid point: where it is, or the one nearest it
        let mut at: Vec<usize> = start
            .contacts
            .iter()
            .map(|c| nearest_point(&snap.positions, c))
            .collect();
        let mut current = start;
        let mut value = value_of(&current.contacts, &current.normals) - penalty(&at);
        let mut moves = 0;
        let mut trail = Vec::new();
        // the facets that showed earlier trials no better, to refuse later ones without a hull
        let cuts = std::cell::RefCell::new(Cuts::default());
        // how many rings out the candidates lie: 1, then (no move there improving) farther;
        // and whether two contacts move at once (after one alone, up to `pair_ring`)
        let (mut ring_out, mut pairs) = (1, false);
        // the current grasp's supports (Q3 inside the hull), and after how many moves made
        let (mut support, mut support_of): (Option<ContactSupport>, Option<usize>) = (None, None);
        while moves < ascent.max_moves {
            let tried = stage_moves(&snap.grid, &at, ring_out, pairs);
            // inside the hull, Q3's candidates are ranked by an upper bound of ε first and
            // measured exactly only while one could still be the best (lazily, best first:
            // the same order as measuring all, for a fraction of the hulls)
            // the least value that improves on the current one
            let floor = value + 1e-6 * value.abs().max(1e-9);
            let improves = |q: f64| q.is_finite() && (!value.is_finite() || q > floor);
            let bounded = measure == Measure::Q3 && value > ON_BOUNDARY;
            // outside the hull, Q3's one-contact trials are measured lazily too, best first
            // (no bound: each ranks first until measured), each only as far as shows it below
            // the best measured (`rank_below`; half of them or more improve, and each hull of
            // the origin outside was built whole, 4 ms a stage of 24 on the teddy); the pair
            // trials are all measured, their best `pair_candidates` kept by value
            let lazy = measure == Measure::Q3 && !bounded && !pairs;
            // the facets' normals of the hull at the current grasp: a move of one contact
            // leaves the others' wrenches, so its least support over them is a close bound
            // (the support function's least over them, never below ε where the origin is inside
            // the hull, `quality::support_bound`; kept contact by contact, so that a trial's
            // bound costs only its moved contacts' wrenches); made once per grasp, the stages
            // that widen the rings keeping it
            if support_of != Some(moves) {
                support = bounded
                    .then(|| wrenches(&current.contacts, &current.normals).ok())
                    .flatten()
                    .map(|w| {
                        // the facets nearest the origin first: along them most trials that do
                        // not improve show it soonest (`ContactSupport::bound_above`); only the
                        // facets grown until ε is known (`hull::nearest_facets`)
                        let directions =
                            nearest_facets(&w)
                                .ok()
                                .map_or_else(bound_directions, |mut f| {
                                    f.sort_by(|a, b| a.offset.total_cmp(&b.offset));
                                    f.iter().map(|f| f.normal).collect()
                                });
                        ContactSupport::new(&w, ascent.quality.cone_edges, directions)
                    });
                support_of = Some(moves);
            }
            // the bound of the trial `m` when it is above `least` (else −∞)
            let upper_bound = |m: &[(usize, usize)], least: f64| {
                let Some(support) = support.as_ref() else {
                    return f64::NEG_INFINITY;
                };
                let mut known = point_wrenches.borrow_mut();
                for &(_, k) in m {
                    known[k].get_or_insert_with(|| {
                        wrenches(&snap.positions[k..=k], &snap.normals()[k..=k]).ok()
                    });
                }
                let views = m
                    .iter()
                    .map(|&(i, k)| known[k].as_ref()?.as_deref().map(|w| (i, w)))
                    .collect::<Option<Vec<_>>>();
                views.map_or(f64::NEG_INFINITY, |views| {
                    support
                        .bound_above(&views, least)
                        .unwrap_or(f64::NEG_INFINITY)
                })
            };
            // the current grasp with contact i moved to grid point k, for each (i, k) of `m`
            let moved_to = |m: &[(usize, usize)]| {
                let (mut contacts, mut normals) =
                    (current.contacts.clone(), current.normals.clone());
                for &(i, k) in m {
                    (contacts[i], normals[i]) = (snap.positions[k], snap.normals()[k]);
                }
                (contacts, normals)
            };
            let penalty_moved = |m: &[(usize, usize)]| {
                let mut points = at.clone();
                for &(i, k) in m {
                    points[i] = k;
                }
                penalty(&points)
            };
            // the grasp's value with the moves `m` (bounded: Q3 inside the hull, measured only
            // where it is above `least`, else −∞)
            let exact = |m: &[(usize, usize)], least: f64| {
                let (contacts, normals) = moved_to(m);
                let penalty = penalty_moved(m);
                if lazy {
                    value_above(&contacts, &normals, least + penalty) - penalty
                } else if bounded {
                    measured
                        .epsilon_above(
                            &contacts,
                            &normals,
                            least + penalty,
                            &mut cuts.borrow_mut(),
                            || wrenches(&contacts, &normals),
                        )
                        .unwrap_or(f64::NEG_INFINITY)
                        - penalty
                } else {
                    value_of(&contacts, &normals) - penalty
                }
            };
            // the fingertips' room (`fits_at`, some four distance queries a point the first
            // time it is asked) before the value where that costs a hull, after it where a
            // bound or GᵀG's factorisation shows most trials no better first: the same trials
            // kept, the room found for fewer points
            let room_first = measure == Measure::Q3 && !bounded;
            let room = |m: &Moves| m.iter().all(|&(_, k)| fits_at(k));
            let mut pending: Vec<Candidate> = tried
                .into_iter()
                .filter_map(|m| {
                    if room_first && !room(&m) {
                        return None;
                    }
                    let (contacts, normals) = moved_to(&m);
                    if !limits.allow(&contacts, &normals)
                        || !keeps_order(&contacts, &c_m, &approach)
                    {
                        return None;
                    }
                    if lazy {
                        return Some(Candidate {
                            moves: m,
                            value: f64::INFINITY,
                            exact: false,
                        });
                    }
                    let penalty = penalty_moved(&m);
                    let value = if bounded {
                        // a hair below the floor, so that every trial that improves is kept
                        upper_bound(&m, floor + penalty - 1e-12 * floor.abs().max(1.0))
                    } else {
                        // (the floor is NaN where the current value is not finite: each trial
                        // measured whole, `value_above`)
                        value_above(&contacts, &normals, floor + penalty)
                    } - penalty;
                    (improves(value) && (room_first || room(&m))).then_some(Candidate {
                        moves: m,
                        value,
                        exact: !bounded,
                    })
                })
                .collect();
            // of the pair moves, only the best by value or bound (hundreds improve the bound)
            if pairs && pending.len() > ascent.pair_candidates {
                pending.sort_by(|a, b| rank(b, a));
                pending.truncate(ascent.pair_candidates);
            }
            let better = std::iter::from_fn(|| loop {
                let best = (0..pending.len()).max_by(|&a, &b| rank(&pending[a], &pending[b]))?;
                let mut c = pending.swap_remove(best);
                if c.exact {
                    return Some(c);
                }
                // a trial that cannot rank with the best value already measured is not taken
                // before it, so its hull is built only as far as shows that (`rank_below`); its
                // value, if it is needed later, measured then (the same order as measuring all)
                let known = pending
                    .iter()
                    .filter(|c| c.exact)
                    .map(|c| c.value)
                    .fold(f64::NEG_INFINITY, f64::max);
                let raised = rank_below(known).filter(|&b| b > floor);
                let v = exact(&c.moves, raised.unwrap_or(floor));
                (c.value, c.exact) = match raised {
                    Some(below) if !v.is_finite() => (below, false),
                    _ => (v, true),
                };
                if improves(c.value) {
                    pending.push(c);
                }
            });
            let mut taken = None;
            for c in better {
                let (contacts, normals) = moved_to(&c.moves);
                let saved = self.points.clone();
                for &(i, k) in c.moves.iter() {
                    self.points[i] = k;
                }
                self.climbing = true;
                let reached = self.reach_at(snap, contacts, normals);
                self.climbing = false;
                // the forces only of the trial taken
                if self.hand_holds(&self.joints, reached.ik_residual, limits.reach) {
                    taken = Some((c, self.grasp_of(snap, reached)));
                    break;
                }
                self.points = saved;
                self.restore(&current);
            }
            let Some((c, grasp)) = taken else {
                if !pairs && ring_out <= ascent.pair_ring {
                    pairs = true;
                    continue;
                }
                if ring_out < ascent.max_ring {
                    (ring_out, pairs) = (ring_out + 1, false);
                    continue;
                }
                break;
            };
            (ring_out, pairs) = (1, false);
            // its via points once the climb is chosen (`lay_trail`): here the hand as it
            // would be after them
            if rest.is_some() {
                self.restore(&grasp);
                trail.push((
                    self.history.len(),
                    c.moves.iter().map(|&(i, _)| i).collect(),
                ));
            }
            for &(i, k) in c.moves.iter() {
                at[i] = k;
            }
            value = c.value;
            moves += 1;
            current = grasp;
            self.history.push(Grasp {
                iteration: self.iterations,
                ..current.clone()
            });
        }
        Climb {
            moves,
            value,
            trail,
        }
    }

    /// Whether the hand holds a grasp whose fingers are at `joints` with the largest IK
    /// residual `ik_residual` (m): every grasping finger within `reach_limit` (m) of its target,
    /// and no two fingers colliding.
    pub(super) fn hand_holds(
        &self,
        joints: &[DVector<f64>],
        ik_residual: f64,
        reach_limit: f64,
    ) -> bool {
        ik_residual <= reach_limit
            && fingers_collide(
                self.hand,
                &self
                    .fingers
                    .iter()
                    .map(|&f| (f, &joints[f]))
                    .collect::<Vec<_>>(),
            )
            .is_none()
    }
}

/// The index of the point of `positions` nearest `p`.
pub(super) fn nearest_point(positions: &[Vec3], p: &Vec3) -> usize {
    (0..positions.len())
        .min_by(|&a, &b| {
            (positions[a] - p)
                .norm_squared()
                .total_cmp(&(positions[b] - p).norm_squared())
        })
        .unwrap_or(0)
}

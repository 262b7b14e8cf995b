//! The global serial search of §VII-C: after the whole reconstruction, the grasp on the final
//! surface that maximises one quality measure (Q1, Q2 or Q3) under the hand's constraints —
//! the reference the paper's Table I measures its local, parallel result against.
//!
//! Candidate set and method (also in [`GlobalResult::search`]):
//! 1. The membrane's grid points whose fingertip sphere, touching there, is above the table;
//!    of those, `candidates` (K) spread by farthest-point sampling.
//! 2. Every n-subset of the K, its contacts ordered counter-clockwise about the approach axis
//!    round c_m (the fingers' order) and given to the fingers in the cyclic shift nearest the
//!    hand preshape's; with `through_center_of_mass` (the paper's k_cm = 1 constraint) only
//!    those whose least-squares plane passes within `plane_tolerance` of c_m.
//! 3. Branch and bound: the subsets ranked by an upper bound of the measure (Q1 and Q2
//!    themselves; for Q3 the support function of the cone wrenches' hull, min over 62 fixed
//!    directions u of max_j u · w_j, which is never below ε); walked in that order, each
//!    checked for the hand (the fingertip spheres apart at the contacts,
//!    `hand::fingertips_apart`, then [`hand_fits`] with the fingertips at the planner's
//!    standoffs) and measured exactly, until the next bound
//!    is no better than the 8th best found — the optimum over the subsets.
//! 4. `random_grasps` random feasible grasps over all the grid points (so the result is never
//!    worse than the best of them), then the 32 best grasps met, and the 32 best of those each
//!    more than 1 cm (d_M) from every better one of them, refined: one contact at a time
//!    moved to a point of its grid ring (up to `refine_rings` rings out when no nearer move
//!    improves, as the local ascent; first two contacts at once, each within
//!    `refine_pair_ring` rings, while the ring is within it) while the measure improves and
//!    the grasp stays feasible. Each step's trials are ranked by the measure's bound (for Q3
//!    the support function over the facet normals of the current grasp's hull) and measured a
//!    batch at a time, each hull given up once it is below the best (`epsilon_above`), until
//!    the next bound is below the best the hand fits: the same step as measuring all.
//!    Refining 32 grasps rather than 8 raised the bottle's global Q2 (k_cm = 0) from 0.5277 to
//!    0.5470, above the local climb's 0.5371 (it had been below it). The seeds apart raised
//!    the teddy's k_cm = 1 Q1 optimum from 0.6199 to 0.6641, where eight turned starts of the
//!    local climb had reached 0.6777, 9% above the search; seeds apart alone, instead of the
//!    best, lowered two other rows of the teddy and the bottle.
//!
//! Every stage runs on all cores (rayon); the result does not depend on their number.

pub mod compare;
mod fit;
mod refine;
mod sampling;
use refine::{best_and_near, refine, seeds, SEED_SEPARATION};
use sampling::{farthest_points, subsets};

pub use fit::{hand_fits, FitFrom, HandFit};

use crate::hand::{fingertips_apart, Hand, HandPreshape};
use crate::membrane::Snapshot;
use crate::planner::{angle_about, fingertip_clears_table, Ascent, GraspPlane, SurfaceQuery};
pub use crate::quality::Measure;
use crate::quality::{
    bound_directions, cone_wrenches, epsilon_above, epsilon_of_signed, grasp_quality,
    support_bound, Quality, QualityOptions,
};
use crate::rng::SplitMix64;
use crate::Vec3;
use rayon::prelude::*;

/// The search's parameters.
#[derive(Clone, Debug, PartialEq)]
pub struct GlobalOptions {
    pub measure: Measure,
    /// K, the candidate points of the exhaustive stage.
    pub candidates: usize,
    /// Random feasible grasps added to the candidates.
    pub random_grasps: usize,
    /// The paper's k_cm = 1 constraint: the grasp plane within `plane_tolerance` (m) of c_m.
    pub through_center_of_mass: bool,
    pub plane_tolerance: f64,
    /// The hand's fingers close in the plane of the hand preshape's grasp points: the grasp
    /// plane's normal must be within this angle of that plane's (rad).
    pub max_plane_tilt: f64,
    /// δ_f (m): the fingertips' standoff at which the hand must reach (as the local planner's).
    pub safety_distance: f64,
    /// A finger reaches when its IK residual is within this (m).
    pub reach_tolerance: f64,
    pub quality: QualityOptions,
    pub seed: u64,
    /// Whether the best grasps are refined over the grid (stage 4), how many rings out a
    /// contact may move when no move nearer improves the grasp, and up to how many rings out
    /// two contacts move at once when one alone cannot (as the local ascent's `pair_ring`).
    pub refine: bool,
    pub refine_rings: usize,
    pub refine_pair_ring: usize,
}

impl Default for GlobalOptions {
    fn default() -> Self {
        Self {
            measure: Measure::Q1,
            candidates: 40,
            random_grasps: 1000,
            through_center_of_mass: true,
            // the local ascent's limits
            plane_tolerance: Ascent::default().plane_tolerance,
            max_plane_tilt: Ascent::default().max_plane_tilt,
            safety_distance: 0.02,
            reach_tolerance: 1e-3,
            quality: QualityOptions::default(),
            seed: 0x9e37_79b9,
            refine: true,
            refine_rings: 6,
            refine_pair_ring: 1,
        }
    }
}

/// The global optimum found.
#[derive(Clone, Debug)]
pub struct GlobalResult {
    /// Grid points, positions (m) and outward normals of the contacts, in the fingers' order.
    pub points: Vec<usize>,
    pub contacts: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// The hand at the grasp (fingertips δ_f off the contacts).
    pub hand: HandFit,
    /// All three measures there; `value` is the one maximised.
    pub quality: Quality,
    pub value: f64,
    /// The best of the random feasible grasps alone.
    pub best_random: f64,
    /// Subsets of the exhaustive stage (after the c_m constraint), and how many of them were
    /// measured exactly before the bound stopped the walk.
    pub subsets: usize,
    pub measured: usize,
    /// Refinement moves made.
    pub refinement_moves: usize,
    /// The contacts (m, fingers' order) of the refinement's other grasps within
    /// [`NEAR_OPTIMUM`] of `value`, best first, each set of contacts once and never the
    /// optimum's (whichever fingers take them): where the optimum is one of a family (turned
    /// about an axis of symmetry, say), the members of it the refinement found.
    pub near_optima: Vec<Vec<Vec3>>,
    /// The candidate set and the method, in words.
    pub search: String,
}

/// How near the optimum's value (a share of it) the refinement's other grasps count as equally
/// good ([`GlobalResult::near_optima`]).
pub const NEAR_OPTIMUM: f64 = 0.01;

/// What a search needs of the object and the hand.
pub struct SearchInput<'a> {
    /// The final surface.
    pub surface: &'a Snapshot,
    /// c_m (m) and ρ (m) of the final surface.
    pub center_of_mass: Vec3,
    pub max_radius: f64,
    pub hand: &'a Hand,
    /// The hand preshape: approach axis, palm orientation, fingers and their order.
    pub preshape: &'a HandPreshape,
    /// The table plane [a, b, c, d] (unit upward normal), when there is one.
    pub table: Option<[f64; 4]>,
    /// The normal of the preshape's grasp plane (from the preshape, once).
    preshape_normal: Vec3,
    /// The queries on the final surface: the fingertips' standoffs (`SearchInput::standoffs`).
    query: Option<SurfaceQuery>,
}

impl<'a> SearchInput<'a> {
    /// The search's input: the final `surface`, its c_m `center_of_mass` (m) and largest radius
    /// ρ `max_radius` (m), the hand and its preshape, the table.
    pub fn new(
        surface: &'a Snapshot,
        center_of_mass: Vec3,
        max_radius: f64,
        hand: &'a Hand,
        preshape: &'a HandPreshape,
        table: Option<[f64; 4]>,
    ) -> Self {
        let preshape_normal = GraspPlane::of_preshape(preshape).normal;
        Self {
            surface,
            center_of_mass,
            max_radius,
            hand,
            preshape,
            table,
            preshape_normal,
            query: SurfaceQuery::new(surface),
        }
    }

    /// The fingertips' standoffs (m) at grid points `points` for δ_f = `delta`: `delta` where
    /// the surface is smooth, more at a crease (`SurfaceQuery::standoff_at`, as the local
    /// planner holds them).
    fn standoffs(&self, points: &[usize], delta: f64) -> Vec<f64> {
        points
            .iter()
            .map(|&k| {
                self.query
                    .as_ref()
                    .map_or(delta, |q| q.standoff_at(k, delta))
            })
            .collect()
    }
}

/// One evaluated grasp: the hand fits it, `value` is the measure searched.
#[derive(Clone)]
struct Scored {
    points: Vec<usize>,
    value: f64,
    hand: HandFit,
}

impl SearchInput<'_> {
    fn eligible(&self) -> Vec<usize> {
        let r = self.hand.fingertip_radius;
        (0..self.surface.positions.len())
            .filter(|&k| {
                fingertip_clears_table(
                    self.table,
                    &self.surface.positions[k],
                    &self.surface.normals()[k],
                    r,
                )
            })
            .collect()
    }

    /// `points` ordered counter-clockwise about the approach direction round c_m (the fingers'
    /// order), rotated to the cyclic shift whose angles are nearest the preshape's contacts';
    /// `None` if two coincide.
    fn ordered(&self, points: &[usize]) -> Option<Vec<usize>> {
        let axis = self.preshape.approach;
        let c = self.center_of_mass;
        let reference = self.preshape.contacts[0] - c;
        let angle = |p: &Vec3| {
            let v = p - c;
            angle_about(&reference, &(v - axis * v.dot(&axis)), &axis)
        };
        let mut sorted: Vec<(f64, usize)> = points
            .iter()
            .map(|&k| (angle(&self.surface.positions[k]), k))
            .collect();
        sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
        if sorted.windows(2).any(|w| w[0].1 == w[1].1) {
            return None;
        }
        let n = sorted.len();
        let want: Vec<f64> = self.preshape.contacts.iter().map(&angle).collect();
        let cost = |shift: usize| {
            (0..n)
                .map(|i| {
                    let d = (sorted[(i + shift) % n].0 - want[i]).rem_euclid(std::f64::consts::TAU);
                    d.min(std::f64::consts::TAU - d)
                })
                .sum::<f64>()
        };
        let best = (0..n).min_by(|&a, &b| cost(a).total_cmp(&cost(b)))?;
        Some((0..n).map(|i| sorted[(i + best) % n].1).collect())
    }

    /// The plane constraints: the grasp plane within `max_plane_tilt` of the preshape's (the
    /// plane the fingers close in) and, with `through_center_of_mass`, within
    /// `plane_tolerance` of c_m.
    fn through_center(&self, points: &[usize], opts: &GlobalOptions) -> bool {
        let p: Vec<Vec3> = points.iter().map(|&k| self.surface.positions[k]).collect();
        self.plane_constraints_hold(&p, opts)
    }

    /// The plane constraints of [`Self::through_center`] for contacts at `contacts` (m).
    pub fn plane_constraints_hold(&self, contacts: &[Vec3], opts: &GlobalOptions) -> bool {
        let up = -self.preshape.approach;
        let plane = GraspPlane::fit(contacts, &up);
        if plane.tilt_from(&self.preshape_normal) > opts.max_plane_tilt {
            return false;
        }
        !opts.through_center_of_mass
            || (self.center_of_mass - plane.centroid)
                .dot(&plane.normal)
                .abs()
                <= opts.plane_tolerance
    }

    fn quality(&self, points: &[usize], opts: &GlobalOptions) -> Option<Quality> {
        let (p, n) = self.contacts(points);
        grasp_quality(&p, &n, &self.center_of_mass, self.max_radius, &opts.quality).ok()
    }

    fn contacts(&self, points: &[usize]) -> (Vec<Vec3>, Vec<Vec3>) {
        (
            points.iter().map(|&k| self.surface.positions[k]).collect(),
            points.iter().map(|&k| self.surface.normals()[k]).collect(),
        )
    }

    /// The searched measure at `points` alone (`None` where it is undefined).
    fn value(&self, points: &[usize], opts: &GlobalOptions) -> Option<f64> {
        let (p, n) = self.contacts(points);
        opts.measure
            .evaluate(&p, &n, &self.center_of_mass, self.max_radius, &opts.quality)
    }

    /// The searched measure at `points` (as [`Self::value`]) when it is above `floor` (≥ 0),
    /// else `None`: for Q3 most hulls of grasps below it are given up before they are complete
    /// (`quality::epsilon_above`; ε within 1e-12 of 0 is Q3 = 0, as `quality::epsilon`).
    fn value_above(&self, points: &[usize], opts: &GlobalOptions, floor: f64) -> Option<f64> {
        let v = match opts.measure {
            Measure::Q3 => {
                let (p, n) = self.contacts(points);
                let w = cone_wrenches(&p, &n, &self.center_of_mass, self.max_radius, &opts.quality)
                    .ok()?;
                epsilon_of_signed(epsilon_above(&w, floor.max(0.0))?)
            }
            _ => self.value(points, opts)?,
        };
        (v > floor).then_some(v)
    }

    /// The measure's upper bound at `points` (see the module docs).
    fn bound(&self, points: &[usize], opts: &GlobalOptions, directions: &[[f64; 6]]) -> f64 {
        match opts.measure {
            Measure::Q1 | Measure::Q2 => self.value(points, opts).unwrap_or(0.0),
            Measure::Q3 => {
                let (p, n) = self.contacts(points);
                let Ok(w) =
                    cone_wrenches(&p, &n, &self.center_of_mass, self.max_radius, &opts.quality)
                else {
                    return 0.0;
                };
                support_bound(&w, directions).max(0.0)
            }
        }
    }

    /// `bound`, or −∞ where Q1 or Q2 is certainly at or below `least` (without the singular
    /// values, `Measure::frictionless_above`): the refinement's trials, kept only above the grasp
    /// refined.
    fn bound_above(
        &self,
        points: &[usize],
        opts: &GlobalOptions,
        directions: &[[f64; 6]],
        least: f64,
    ) -> f64 {
        match opts.measure {
            Measure::Q1 | Measure::Q2 => {
                let (p, n) = self.contacts(points);
                opts.measure
                    .frictionless_above(&p, &n, &self.center_of_mass, self.max_radius, least)
                    .unwrap_or(0.0)
            }
            Measure::Q3 => self.bound(points, opts, directions),
        }
    }

    /// The grasp at `points` (fingers' order) if the hand fits it: measured.
    fn score(&self, points: &[usize], opts: &GlobalOptions) -> Option<Scored> {
        let hand = self.hand_at(points, opts, None)?;
        Some(Scored {
            points: points.to_vec(),
            value: self.value(points, opts)?,
            hand,
        })
    }

    /// The hand at the grasp at `points` (fingers' order), if it fits: the fingertip spheres
    /// apart at the contacts, then [`hand_fits`] from the hand preshape (`FitFrom::preshape`),
    /// or with `near` (a grasp next to it) first from `near`'s hand, as the local climb's IK
    /// starts from the grasp before (`FitFrom::at`; from the preshape where that fails).
    fn hand_at(
        &self,
        points: &[usize],
        opts: &GlobalOptions,
        near: Option<&Scored>,
    ) -> Option<HandFit> {
        let (p, n) = self.contacts(points);
        if !fingertips_apart(&p, &n, self.hand.fingertip_radius) {
            return None;
        }
        let standoffs = self.standoffs(points, opts.safety_distance);
        let tolerance = opts.reach_tolerance;
        let fit = |from: &FitFrom| {
            hand_fits(
                self.hand,
                self.preshape,
                &p,
                &n,
                &standoffs,
                tolerance,
                from,
            )
        };
        near.and_then(|g| fit(&FitFrom::at(&g.hand, &self.contacts(&g.points).0)))
            .or_else(|| fit(&FitFrom::preshape(self.preshape)))
    }
}

/// How many of the best grasps met are refined.
const REFINED: usize = 32;

/// The branch-and-bound walk of stage 3 stops when the next bound is no better than the
/// `WALKED`-th best grasp met.
const WALKED: usize = 8;

/// The grasps met so far, best first, no grasp twice.
#[derive(Default)]
struct Met {
    grasps: Vec<Scored>,
    /// The grid points of every grasp in `grasps`.
    known: std::collections::HashSet<Vec<usize>>,
}

impl Met {
    /// `more` merged in, those met before left out.
    fn merge(&mut self, more: Vec<Scored>) {
        let known = &mut self.known;
        self.grasps
            .extend(more.into_iter().filter(|s| known.insert(s.points.clone())));
        self.grasps.sort_by(|a, b| {
            b.value
                .total_cmp(&a.value)
                .then_with(|| a.points.cmp(&b.points))
        });
    }
}

/// The global search (see the module docs); `None` when no candidate grasp fits the hand.
pub fn global_search(input: &SearchInput, opts: &GlobalOptions) -> Option<GlobalResult> {
    let n = input.preshape.fingers.len();
    let eligible = input.eligible();
    let candidates = farthest_points(&input.surface.positions, &eligible, opts.candidates);
    let directions = bound_directions();
    // the exhaustive stage: every ordered n-subset under the c_m constraint, with its bound
    let mut ranked: Vec<(f64, Vec<usize>)> = subsets(candidates.len(), n)
        .into_par_iter()
        .filter_map(|s| {
            let points: Vec<usize> = s.iter().map(|&i| candidates[i]).collect();
            let points = input.ordered(&points)?;
            input
                .through_center(&points, opts)
                .then(|| (input.bound(&points, opts, &directions), points))
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    let subsets_count = ranked.len();
    // the walk keeps every grasp it meets (the refinement's seeds are chosen from them)
    let mut met = Met::default();
    let mut measured = 0;
    let batch = 4 * rayon::current_num_threads().max(1);
    for chunk in ranked.chunks(batch) {
        if met.grasps.len() >= WALKED && chunk[0].0 <= met.grasps[WALKED - 1].value {
            break;
        }
        measured += chunk.len();
        let scored: Vec<Scored> = chunk
            .par_iter()
            .filter_map(|(_, points)| input.score(points, opts))
            .collect();
        met.merge(scored);
    }
    // random feasible grasps over every eligible point
    let random = random_feasible(input, opts, &eligible);
    let best_random = random.iter().map(|s| s.value).fold(0.0, f64::max);
    met.merge(random);
    let refined: Vec<(Scored, usize)> = seeds(input, met.grasps)
        .into_par_iter()
        .map(|s| refine(input, opts, s))
        .collect();
    let moves = refined.iter().map(|r| r.1).sum::<usize>();
    let (best, near_optima) = best_and_near(input, refined.into_iter().map(|r| r.0).collect())?;
    let (contacts, normals) = input.contacts(&best.points);
    let quality = input.quality(&best.points, opts)?;
    let through = if opts.through_center_of_mass {
        format!(
            " and passes within {} mm of c_m",
            opts.plane_tolerance * 1e3
        )
    } else {
        String::new()
    };
    let tilt = opts.max_plane_tilt.to_degrees();
    let search = format!(
        "exhaustive over the {n}-subsets of {k} farthest-point samples of the final surface's {m} \
         membrane points above the table ({subsets_count} subsets whose plane is within {tilt:.0}° of \
         the hand preshape's grasp plane{through}), ranked by an upper bound \
         of {q} ({bound}) and walked by branch and bound with the exact {q} and the hand's reach \
         (fingertips apart at the contacts, IK within {tol} mm with each fingertip at the planner's \
         standoff, δ_f or more at a crease, joint limits, no finger collision; {measured} \
         measured); plus {r} random feasible grasps over all {e} points; \
         the {REFINED} best of all and the {REFINED} best {sep} mm apart (d_M) refined by moving \
         one contact at a time to a grid point up to \
         {rings} rings out, or two at once within {pair_rings} ring(s), while {q} improves, \
         each trial's hand fitted from the grasp refined ({moves} moves in all)",
        k = candidates.len(),
        m = input.surface.positions.len(),
        q = opts.measure.name().to_uppercase(),
        bound = match opts.measure {
            Measure::Q3 => "the hull's support function over 62 directions",
            _ => "the measure itself",
        },
        tol = opts.reach_tolerance * 1e3,
        r = opts.random_grasps,
        e = eligible.len(),
        pair_rings = opts.refine_pair_ring,
        rings = opts.refine_rings,
        sep = SEED_SEPARATION * 1e3,
    );
    Some(GlobalResult {
        points: best.points,
        contacts,
        normals,
        hand: best.hand,
        quality,
        value: best.value,
        best_random,
        subsets: subsets_count,
        measured,
        refinement_moves: moves,
        near_optima,
        search,
    })
}

/// Up to `opts.random_grasps` random feasible grasps (at most 50 draws per grasp wanted), by a
/// seeded generator per draw so that the set does not depend on the threads. Under the c_m
/// constraint a draw first takes a random plane through c_m (its normal tilted at random from
/// the preshape's grasp plane by at most `max_plane_tilt`), then its points among those within
/// half the tolerance of it (a random triple is almost never within 2 mm of c_m).
fn random_feasible(input: &SearchInput, opts: &GlobalOptions, eligible: &[usize]) -> Vec<Scored> {
    let n = input.preshape.fingers.len();
    if eligible.len() < n {
        return Vec::new();
    }
    let positions = &input.surface.positions;
    let plane_normal = input.preshape_normal;
    let mut found = Vec::new();
    let mut draw = 0u64;
    let batch = 256;
    while found.len() < opts.random_grasps && draw < 50 * opts.random_grasps.max(1) as u64 {
        let scored: Vec<Scored> = (draw..draw + batch)
            .into_par_iter()
            .filter_map(|d| {
                let mut rng = SplitMix64::new(opts.seed ^ d.wrapping_mul(0x9e37_79b9_7f4a_7c15));
                let band: Vec<usize> = if opts.through_center_of_mass {
                    // a plane through c_m tilted from the preshape's by at most the tolerance
                    let w = loop {
                        let v = Vec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64())
                            .map(|x| 2.0 * x - 1.0);
                        let v = v - plane_normal * v.dot(&plane_normal);
                        if v.norm() <= 1.0 {
                            break v;
                        }
                    };
                    let u = (plane_normal + w * opts.max_plane_tilt.tan()).normalize();
                    eligible
                        .iter()
                        .copied()
                        .filter(|&k| {
                            (positions[k] - input.center_of_mass).dot(&u).abs()
                                <= 0.5 * opts.plane_tolerance
                        })
                        .collect()
                } else {
                    eligible.to_vec()
                };
                if band.len() < n {
                    return None;
                }
                let mut points: Vec<usize> = Vec::with_capacity(n);
                while points.len() < n {
                    let k =
                        band[((rng.next_f64() * band.len() as f64) as usize).min(band.len() - 1)];
                    if !points.contains(&k) {
                        points.push(k);
                    }
                }
                let points = input.ordered(&points)?;
                if !input.through_center(&points, opts) {
                    return None;
                }
                input.score(&points, opts)
            })
            .collect();
        draw += batch;
        found.extend(scored);
    }
    found.truncate(opts.random_grasps);
    found
}

#[cfg(test)]
mod tests;

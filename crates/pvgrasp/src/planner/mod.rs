//! The local grasp planner of §V: each contact is a grid point of the membrane, moved over the
//! evolving surface by the virtual forces of §V-B toward a locally optimal grasp (§V-A).
//!
//! Departures from §V-B, each an option with the paper's behaviour one setting away:
//! - `LengthUnit::ObjectSize` (default; `Metre` is the paper as written): f_Π and f_cm measure
//!   distances in units of the object's size ρ, so that every contribution is of order k — the
//!   paper's "same weight for all the contributions" (§VII-A). In metres the area force
//!   (k_a = 1 N on a unit vector) outweighs the plane force (k_Π = 1 N/m on centimetres)
//!   sixty-fold.
//! - `Gains::k_orientation` (default 5; 0 is the paper): a force toward the plane through the
//!   contacts' centroid normal to the approach, the plane the palm keeps. Without it the plane
//!   normal to the approach is an unstable balance on an elongated object: the in-plane radial
//!   area force tilts a slightly tilted grasp plane further, until the grasp lies along the
//!   object's largest (axial) section — measured on a 12 cm cylinder from a 1.5 cm tilt. It must
//!   exceed k_a ρ / r (r the section's radius) to hold the plane level.
//! - `refine` (default on): the sub-grid refinement of the final grasp (see `refine`).
//!
//! The hand's limits (§V-B: f_b is "aimed at avoiding the motion of the fingers along
//! directions that cause the reaching of joint limits, joint or hand singularities, and the
//! collision between fingers or with the palm"): besides adding the barrier forces to f_i, the
//! planner projects the motion — of the part of f'_i that points toward an active barrier's
//! limit, the fraction s(d) is held back (all of it at the limit), and a finger that falls
//! short of its target holds back all of f'_i that carries the target farther from where the
//! finger gets (`ContactForces::free`, what moves the contacts and what ε_f is tested on). A
//! contact also only moves where its finger reaches the new target (within `reach_tolerance`,
//! or better than the present one); the palm follows the contacts, and moves against the
//! fingers' mean shortfall when they fall short (up to `max_palm_shift`); the refinement
//! rejects steps that leave the reach; and a final grasp still short of it gets its palm moved
//! along and turned about the approach to the pose whose worst finger falls least short.
//!
//! At each step, on the newest membrane snapshot: the contacts' positions p_i and normals v_i
//! are read at their grid points; the palm follows the contacts' centroid at the preshape's
//! offset from it (less the shift above) and turns about the approach with them; each finger
//! reaches its fingertip target p_i + v_i (δ_f + fingertip radius) by IK (warm-started), which
//! gives the barrier forces f_b; then f_i = f_Πi + f_ei + f_ai + f_cm + f_bi
//! ([`contact_forces`]), f'_i its tangential part, and a contact whose ‖f'_i‖ (held back as
//! above) exceeds ε_f moves to the point of its ring (the eight around it, Fig. 7) whose
//! direction from it is closest to f'_i — unless another contact holds that point or the move
//! would change the fingers' order around the plane (then the next best point, or none).
//!
//! Ending, on the surface at rest (the membrane at equilibrium): `Converged` when every
//! ‖f'_i‖ ≤ ε_f; `Cycling` when a grasp repeats (a grid cannot satisfy ε_f = 0.002 N exactly:
//! the contacts end up stepping round a few neighbouring grasps) — the grasp of the cycle with
//! the smallest largest ‖f'_i‖ is kept; `IterationCap` at `max_iterations`.

mod forces;
mod pseudo_normals;
mod reach;
mod surface;
pub use reach::palm_turned_to;
pub use surface::{Closest, SurfaceQuery};
mod refine;
pub use refine::Pin;
mod ascent;
mod climb_from;
pub use climb_from::ClimbFrom;
mod evaluate;
mod limits;
mod moves;
mod starts;
mod trail;
pub(crate) use moves::stage_moves;
mod params;
pub use params::{Ascent, LengthUnit, PlannerParams};

pub use forces::{angle_about, contact_forces, ContactForces, Gains, GraspPlane};

use crate::hand::{Hand, HandPreshape};
use crate::membrane::Snapshot;
use crate::Vec3;
use nalgebra::{DVector, Isometry3, UnitQuaternion};
use std::collections::HashMap;

/// The planner's IK tolerance on a fingertip target (m).
const IK_TOLERANCE: f64 = 1e-5;

/// How the planning ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Termination {
    Converged,
    Cycling,
    IterationCap,
}

impl Termination {
    pub fn name(&self) -> &'static str {
        match self {
            Termination::Converged => "converged",
            Termination::Cycling => "cycling",
            Termination::IterationCap => "iteration cap",
        }
    }
}

/// One intermediate grasp (a via point of the trajectories).
#[derive(Clone, Debug, PartialEq)]
pub struct Grasp {
    /// The planner step and the membrane step it was computed on.
    pub iteration: usize,
    pub membrane_step: usize,
    /// Grid indices, contact points (m) and outward unit normals, in finger order.
    pub points: Vec<usize>,
    pub contacts: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    /// Per contact, the fingertip's standoff along the normal (m): δ_f, or on the surface at
    /// rest what keeps the fingertip δ_f from the whole surface (more at a crease; see
    /// `surface::SurfaceQuery::standoff`).
    pub standoffs: Vec<f64>,
    /// Fingertip centres, the standoff + fingertip radius off the surface (m).
    pub fingertips: Vec<Vec3>,
    /// Palm → world, and every finger's joint positions (the hand's fingers, idle ones too).
    pub palm: Isometry3<f64>,
    pub joints: Vec<DVector<f64>>,
    /// The largest IK residual of a grasping finger (m).
    pub ik_residual: f64,
    /// Per grasping finger, where its fingertip ends relative to its target (m, world frame):
    /// zero when the finger reaches it.
    pub shortfalls: Vec<Vec3>,
    /// The centre of mass c_m of the surface (m), the grasp plane, and the largest ‖f'_i‖ (N)
    /// less what the fingers' reach holds back (`ContactForces::free`).
    pub center_of_mass: Vec3,
    pub plane: GraspPlane,
    pub max_tangential: f64,
    pub forces: Vec<ContactForces>,
}

impl Grasp {
    /// The distance of c_m from the grasp plane Π (m).
    pub fn plane_to_center_of_mass(&self) -> f64 {
        (self.center_of_mass - self.plane.centroid)
            .dot(&self.plane.normal)
            .abs()
    }

    /// The largest |θ_i − 2π/n_f| (rad): how far the grasp is from equilateral.
    pub fn largest_angle_error(&self) -> f64 {
        let slot = std::f64::consts::TAU / self.forces.len() as f64;
        self.forces
            .iter()
            .map(|f| (f.angle - slot).abs())
            .fold(0.0, f64::max)
    }

    /// The area of the grasp polygon (m²): the contacts projected on the grasp plane Π, in
    /// order round c_m^Π.
    pub fn polygon_area(&self) -> f64 {
        let c = self.plane.project(&self.center_of_mass);
        let n = self.contacts.len();
        (0..n)
            .map(|i| {
                let a = self.plane.project(&self.contacts[i]) - c;
                let b = self.plane.project(&self.contacts[(i + 1) % n]) - c;
                a.cross(&b).dot(&self.plane.normal).abs() / 2.0
            })
            .sum()
    }
}

/// The local planner (see the module documentation).
#[derive(Clone)]
pub struct Planner<'h> {
    hand: &'h Hand,
    params: PlannerParams,
    table: Option<[f64; 4]>,
    fingers: Vec<usize>,
    points: Vec<usize>,
    approach: Vec3,
    /// The normal of the hand preshape's grasp plane (`GraspPlane::of_preshape`).
    preshape_normal: Vec3,
    rotation: UnitQuaternion<f64>,
    /// From the contacts' centroid to the palm origin (m, world frame): the preshape's, and
    /// the present one (moved when the fingers fall short, see `reach`).
    preshape_offset: Vec3,
    palm_offset: Vec3,
    joints: Vec<DVector<f64>>,
    iterations: usize,
    history: Vec<Grasp>,
    /// Grasps met on the surface at rest, and when.
    seen: HashMap<Vec<usize>, usize>,
    ended: Option<Termination>,
    /// c_m, ρ and the membrane step they were computed for.
    c_m: Option<(usize, Vec3, f64)>,
    /// Steps of the refinement and moves of the ascent, once they have run.
    refined_steps: usize,
    ascent_moves: usize,
    /// How many starts the ascent climbed from (`starts.rs`): the paper's grasp and those the
    /// hand slid to.
    starts_climbed: usize,
    /// Whether the refinement is running. Then the palm does not turn about the approach with
    /// the contacts (a palm that followed a joint turn of all contacts would leave the barrier
    /// forces that drive it unchanged, and the contacts would slide round for ever), and the
    /// IK only continues from the present joints, without restarts (another branch of a
    /// finger's IK would make the forces jump between nearby grasps).
    refining: bool,
    /// Whether the hand is tried for a climb's trial (`ascent.rs`): its IK restarts
    /// `Ascent::trial_restarts` times.
    climbing: bool,
    /// The contacts (in contact order) that the refinement pinned, and why.
    pinned: Vec<(usize, Pin)>,
    /// Where the palm origin stays (m, world frame) while the refinement has a contact pinned:
    /// a palm that followed the other contacts would move the pinned finger's base and take it
    /// out of its reach.
    palm_held: Option<Vec3>,
    /// Queries on the surface at rest, built on the first step there.
    rest: Option<std::sync::Arc<surface::SurfaceQuery>>,
    /// Per contact, its last standoff on the surface at rest off the grid points (a refined
    /// or via point): the position and normal (m) and the standoff (m). The ascent's trials
    /// move one contact and leave the others, whose standoffs cost a third of the trials'
    /// distance queries before.
    off_grid: Vec<Option<(Vec3, Vec3, f64)>>,
}

impl<'h> Planner<'h> {
    /// A planner starting from `preshape` on the surface `first` (the membrane's first state):
    /// each contact at the grid point nearest the preshape's grasp point, all distinct.
    pub fn new(
        hand: &'h Hand,
        preshape: &HandPreshape,
        first: &Snapshot,
        table: Option<[f64; 4]>,
        params: PlannerParams,
    ) -> Self {
        let mut points: Vec<usize> = Vec::new();
        for c in &preshape.contacts {
            let nearest = (0..first.positions.len())
                .filter(|k| !points.contains(k))
                .min_by(|&a, &b| {
                    (first.positions[a] - c)
                        .norm_squared()
                        .total_cmp(&(first.positions[b] - c).norm_squared())
                })
                .expect("a membrane has more points than the hand fingers");
            points.push(nearest);
        }
        let centroid = preshape.contacts.iter().sum::<Vec3>() / preshape.contacts.len() as f64;
        let offset = preshape.palm.translation.vector - centroid;
        Self {
            hand,
            params,
            table,
            fingers: preshape.fingers.clone(),
            points,
            approach: preshape.approach,
            preshape_normal: GraspPlane::of_preshape(preshape).normal,
            rotation: preshape.palm.rotation,
            preshape_offset: offset,
            palm_offset: offset,
            joints: preshape.joints.clone(),
            iterations: 0,
            history: Vec::new(),
            seen: HashMap::new(),
            ended: None,
            c_m: None,
            refined_steps: 0,
            ascent_moves: 0,
            starts_climbed: 0,
            refining: false,
            climbing: false,
            pinned: Vec::new(),
            palm_held: None,
            rest: None,
            off_grid: vec![None; preshape.contacts.len()],
        }
    }

    /// How the planning ended, once it has.
    pub fn termination(&self) -> Option<Termination> {
        self.ended
    }

    /// The planner steps taken on the grid.
    pub fn iterations(&self) -> usize {
        self.iterations
    }

    /// The refinement's steps (0 if it did not run).
    pub fn refined_steps(&self) -> usize {
        self.refined_steps
    }

    /// The ascent's moves (0 if it did not run).
    pub fn ascent_moves(&self) -> usize {
        self.ascent_moves
    }

    /// How many starts the ascent climbed from: 1 for the paper's grasp alone, 0 before the
    /// ascent or without it.
    pub fn starts_climbed(&self) -> usize {
        self.starts_climbed
    }

    /// The contacts (index in contact order) that the refinement pinned, and why: the final
    /// forces hold back their f'_i whole (see `refine`).
    pub fn pinned(&self) -> &[(usize, Pin)] {
        &self.pinned
    }

    /// The intermediate grasps, one per step, in order.
    pub fn history(&self) -> &[Grasp] {
        &self.history
    }

    /// One step on `snap`; `at_rest` says that the surface will not change any more (the
    /// membrane is at equilibrium). Returns how the planning ended, if it has.
    pub fn step(&mut self, snap: &Snapshot, at_rest: bool) -> Option<Termination> {
        if self.ended.is_some() {
            return self.ended;
        }
        if at_rest {
            // the climbs on the surface at rest read the normals of every point they try
            snap.normals();
            self.rest_surface(snap);
        }
        let grasp = self.evaluate(snap);
        let eps = self.params.gains.epsilon_f;
        self.iterations += 1;
        let done = if at_rest && grasp.max_tangential <= eps {
            Some(Termination::Converged)
        } else if at_rest && self.seen.contains_key(&self.points) {
            Some(Termination::Cycling)
        } else if self.iterations >= self.params.max_iterations {
            Some(Termination::IterationCap)
        } else {
            None
        };
        if at_rest {
            self.seen.insert(self.points.clone(), self.history.len());
        }
        let moves = self.moves(snap, &grasp);
        self.history.push(grasp);
        if let Some(t) = done {
            if t == Termination::Cycling {
                self.settle_on_best_of_cycle();
            }
            self.ended = Some(t);
            if at_rest && t != Termination::Converged && self.params.refine {
                self.refine(snap);
            }
            if at_rest {
                self.ascent_moves = self.ascend_from_starts(snap);
            }
            self.settle_palm();
            return self.ended;
        }
        self.points = moves;
        None
    }

    /// Where every contact goes from `grasp` (see the module documentation).
    fn moves(&self, snap: &Snapshot, grasp: &Grasp) -> Vec<usize> {
        let eps = self.params.gains.epsilon_f;
        let delta = self.params.safety_distance;
        // on the surface at rest, a contact does not enter a pocket too narrow for the
        // fingertip to hover δ_f off both its walls (it may leave one it is in)
        let rest = self.rest.as_ref().filter(|q| q.step() == snap.step);
        let fits = |k: usize| rest.is_none_or(|q| q.fits_at(k, delta));
        let mut points = self.points.clone();
        for i in 0..points.len() {
            let f = grasp.forces[i].free;
            if f.norm() <= eps {
                continue;
            }
            let here = snap.positions[points[i]];
            let fits_here = fits(points[i]);
            let mut options: Vec<(f64, usize)> = snap
                .grid
                .ring(points[i])
                .into_iter()
                .filter_map(|k| {
                    let d = (snap.positions[k] - here).try_normalize(1e-12)?;
                    let c = d.dot(&f) / f.norm();
                    (c > 0.0).then_some((c, k))
                })
                .collect();
            options.sort_by(|a, b| b.0.total_cmp(&a.0));
            for (_, k) in options {
                if points.contains(&k) || (fits_here && !fits(k)) {
                    continue;
                }
                let mut trial = points.clone();
                trial[i] = k;
                let at: Vec<Vec3> = trial.iter().map(|&t| snap.positions[t]).collect();
                if keeps_order(&at, &grasp.center_of_mass, &self.approach)
                    && self.reachable(snap, grasp, i, k)
                {
                    points = trial;
                    break;
                }
            }
        }
        points
    }

    /// After a cycle: back to the grasp of the cycle with the smallest largest ‖f'_i‖, along the
    /// cycle's grasps in reverse.
    fn settle_on_best_of_cycle(&mut self) {
        let start = self.seen.get(&self.points).copied().unwrap_or(0);
        let best = self.history[start..]
            .iter()
            .enumerate()
            .min_by(|a, b| a.1.max_tangential.total_cmp(&b.1.max_tangential))
            .map(|(k, _)| start + k);
        if let Some(k) = best {
            let g = self.history[k].clone();
            self.points = g.points.clone();
            self.restore(&g);
            // back along the way the contacts came, so that the via points do not jump across
            // the cycle: the grasps from the one before the last down to the best
            let iteration = self.iterations;
            let back: Vec<Grasp> = self.history[k..self.history.len().saturating_sub(1)]
                .iter()
                .rev()
                .map(|h| Grasp {
                    iteration,
                    ..h.clone()
                })
                .collect();
            self.history.extend(back);
            if self.history.last().is_none_or(|h| h.points != g.points) {
                self.history.push(Grasp { iteration, ..g });
            }
        }
    }

    /// The final grasp (the last of the history).
    pub fn final_grasp(&self) -> Option<&Grasp> {
        self.history.last()
    }
}

/// Whether a fingertip of radius `radius` (m) touching the surface at `point` (m) with outward
/// normal `normal` clears `table` ([a, b, c, d], unit upward normal) by 1 mm: its centre at
/// least radius + 1 mm above the plane. Always true without a table.
pub fn fingertip_clears_table(
    table: Option<[f64; 4]>,
    point: &Vec3,
    normal: &Vec3,
    radius: f64,
) -> bool {
    let centre = point + normal * radius;
    table.is_none_or(|[a, b, c, d]| a * centre.x + b * centre.y + c * centre.z + d >= radius + 1e-3)
}

/// Whether the contacts `points` go once round c_m, in their order, about the normal of their
/// own least-squares plane (oriented by `up`), c_m projected on it: the centre the equilateral
/// force measures its angles about, so that no move carries a finger past its neighbour.
fn keeps_order(points: &[Vec3], c_m: &Vec3, up: &Vec3) -> bool {
    let plane = GraspPlane::fit(points, up);
    let p: Vec<Vec3> = points.iter().map(|q| plane.project(q)).collect();
    let c = plane.project(c_m);
    let turn: f64 = (0..p.len())
        .map(|i| angle_about(&(p[i] - c), &(p[(i + 1) % p.len()] - c), &plane.normal))
        .sum();
    (turn - std::f64::consts::TAU).abs() < 1e-6
}

#[cfg(test)]
mod tests;

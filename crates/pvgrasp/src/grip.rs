//! Grip forces (§VI, after Liu & Li, ref. [39]): the contact forces that hold the object with
//! the smallest largest normal force, inside the friction cones — a second-order cone program,
//! solved by clarabel (an interior-point conic solver in pure Rust).
//!
//! Contact i at p_i with outward unit normal n_i pushes with f_i = c_i (−n_i) + a_i t1_i +
//! b_i t2_i (N; t1, t2 the tangents of `quality::tangents`), inside its friction cone
//! ‖(a_i, b_i)‖ ≤ (μ / s) c_i (exact, not linearised; s = `friction_safety`). The forces must balance the external wrench
//! of each load case k: Σ_i [f_i ; (p_i − c_m) × f_i] = −w_k. The fingers hold their normal
//! forces c_i (the force control's set-points) while the load changes, so the c_i are shared
//! by all cases and only the tangential forces, which friction supplies, differ from case to
//! case. The program finds such forces with every c_i between `min_normal` and a bound τ, and
//! minimises τ. (Normal forces taken case by case, then their largest per contact, need not
//! balance one another: in simulation such set-points pushed the object sideways and it
//! slipped round the fingers under the shake.)
//!
//! The load cases: the object's weight m g at c_m, and — the margin, so that the grip also
//! holds while the hand moves — the weight plus each of the disturbances of
//! [`Disturbance`]: an inertial force of size m a along each of the 26 directions to the
//! faces, edges and corners of a cube; the weight tilted by ±`tilt` about x and about y (the
//! hand turning under it); and a torque I α about ±x, ±y and ±z (I = 2/5 m ρ², a solid ball
//! of the object's size ρ). The defaults are the peak loads of the simulation's shake (±3 cm
//! along x, y, z at once, a third of a period apart, and ±15° about them, at 2 Hz: a =
//! √(3/2) (2π·2)² 0.03 m/s², α = (2π·2)² 15° rad/s², tilt 15°). When the margin cannot be
//! held the weight alone is tried (`GripForces::margin` false), then both again with all of μ
//! (`GripForces::friction_safety` 1); when nothing holds, [`GripError::CannotHold`].

use crate::quality::tangents;
use crate::Vec3;
use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT};

/// Standard gravity (m/s²).
pub const GRAVITY: f64 = 9.81;

/// The margin's disturbances (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Disturbance {
    /// a (m/s²): the acceleration whose inertial force m a is added along each direction.
    pub acceleration: f64,
    /// α (rad/s²): the angular acceleration whose torque I α is added about each axis.
    pub angular_acceleration: f64,
    /// The weight's tilt (rad).
    pub tilt: f64,
}

impl Default for Disturbance {
    fn default() -> Self {
        let w = std::f64::consts::TAU * 2.0;
        Self {
            acceleration: 1.5f64.sqrt() * w * w * 0.03,
            angular_acceleration: w * w * 15f64.to_radians(),
            tilt: 15f64.to_radians(),
        }
    }
}

/// What the grip-force program needs besides the contacts (as a configuration table: `[grip]`,
/// with `[grip.disturbance]`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct GripOptions {
    /// m (kg), the object's mass.
    pub mass: f64,
    /// μ, the Coulomb friction coefficient at every contact.
    pub mu: f64,
    /// s ≥ 1: the forces keep inside cones of coefficient μ / s, a margin for what the model
    /// leaves out (the fingers' compliance, loads that come together, a contact's normal a
    /// little off): in simulation, set-points at s = 1 let objects slip in the shake.
    pub friction_safety: f64,
    /// The smallest normal force of any contact (N): every finger keeps touching, and presses
    /// hard enough that its friction resists the object pivoting about the other contacts
    /// (point contacts have no torsional friction) and the shake's loads on it. Over the corpus
    /// in simulation (640x480, 3 and 4 fingers, 0.1 kg, 240 Hz contacts) 75 of 104 grasps held
    /// with 1 N, 81 with 2.5, 84 with 4, 87 with 5 and 6, 82 with 8 (harder presses push more
    /// objects away while closing).
    pub min_normal: f64,
    /// The largest normal force a finger can press with (N): a grasp that needs more does not
    /// hold.
    pub max_normal: f64,
    /// The margin's disturbances; `None` (left out of the table): the weight alone.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub disturbance: Option<Disturbance>,
}

impl Default for GripOptions {
    fn default() -> Self {
        Self {
            mass: 0.1,
            mu: 0.5,
            friction_safety: 2.0,
            min_normal: 5.0,
            max_normal: 20.0,
            disturbance: Some(Disturbance::default()),
        }
    }
}

/// The grip forces found.
#[derive(Clone, Debug, PartialEq)]
pub struct GripForces {
    /// Per contact, the force that holds the weight (N, world frame; pushing into the object).
    pub forces: Vec<Vec3>,
    /// Per contact, its normal force c_i (N), the same in every load case: the set-points of
    /// the fingertips' force control.
    pub set_points: Vec<f64>,
    /// τ, the largest normal force (N).
    pub max_normal: f64,
    /// Whether the margin's disturbances are held as well as the weight.
    pub margin: bool,
    /// The safety factor on μ the forces keep to: `GripOptions::friction_safety`, or 1 when
    /// the grasp needs all of μ.
    pub friction_safety: f64,
}

/// Why no grip forces could be found.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum GripError {
    #[error("the grasp cannot hold the object's weight: no contact forces inside the friction cones (μ = {mu}) and below {max} N balance it")]
    CannotHold { mu: f64, max: f64 },
    #[error("grip forces: {0}")]
    Invalid(String),
    #[error("grip forces: the cone solver stopped without a solution ({0})")]
    Solver(String),
}

/// The grip forces of contacts at `positions` (m) with outward normals `normals`, the object's
/// centre of mass at `center` (m) and size `radius` ρ (m; for the disturbance torque), world
/// frame with +z up (see the module documentation).
pub fn grip_forces(
    positions: &[Vec3],
    normals: &[Vec3],
    center: &Vec3,
    radius: f64,
    opts: &GripOptions,
) -> Result<GripForces, GripError> {
    if positions.len() != normals.len() || positions.is_empty() {
        return Err(GripError::Invalid(format!(
            "{} positions and {} normals",
            positions.len(),
            normals.len()
        )));
    }
    let finite = |v: &Vec3| v.iter().all(|x| x.is_finite());
    let valid = opts.mass > 0.0
        && opts.mu >= 0.0
        && opts.friction_safety >= 1.0
        && opts.min_normal >= 0.0
        && radius >= 0.0;
    if !valid || !positions.iter().chain(normals).chain([center]).all(finite) {
        return Err(GripError::Invalid(
            "non-finite or negative input".to_string(),
        ));
    }
    let normals: Vec<Vec3> = normals
        .iter()
        .map(|n| {
            n.try_normalize(1e-12)
                .ok_or_else(|| GripError::Invalid("a zero-length normal".to_string()))
        })
        .collect::<Result<_, _>>()?;
    let weight = [0.0, 0.0, -opts.mass * GRAVITY, 0.0, 0.0, 0.0];
    let cases = match opts.disturbance {
        Some(d) => load_cases(weight, opts.mass, radius, &d),
        None => vec![weight],
    };
    // the margin and the safety factor first, then each given up in turn (each program once:
    // without a margin or a safety factor some of the four are the same)
    let mut attempts: Vec<(&[[f64; 6]], f64)> = Vec::new();
    for safety in [opts.friction_safety, 1.0] {
        for attempt in [(&cases[..], safety), (&cases[..1], safety)] {
            if !attempts
                .iter()
                .any(|a| a.0.len() == attempt.0.len() && a.1 == attempt.1)
            {
                attempts.push(attempt);
            }
        }
    }
    for (cases, safety) in attempts {
        let found = solve(positions, &normals, center, cases, opts.mu / safety, opts)?;
        if let Some(mut g) = found.filter(|g| g.max_normal <= opts.max_normal) {
            g.margin = cases.len() > 1 || opts.disturbance.is_none();
            g.friction_safety = safety;
            return Ok(g);
        }
    }
    Err(GripError::CannotHold {
        mu: opts.mu,
        max: opts.max_normal,
    })
}

/// The weight, then the weight plus each disturbance (external wrenches [force; torque about
/// c_m], N and N·m; see the module documentation).
fn load_cases(weight: [f64; 6], mass: f64, radius: f64, d: &Disturbance) -> Vec<[f64; 6]> {
    let with =
        |force: Vec3, torque: Vec3| [force.x, force.y, force.z, torque.x, torque.y, torque.z];
    let w = Vec3::new(weight[0], weight[1], weight[2]);
    let mut cases = vec![weight];
    for (i, j, k) in cube_directions() {
        let dir = Vec3::new(i, j, k).normalize();
        cases.push(with(w + dir * (mass * d.acceleration), Vec3::zeros()));
    }
    for axis in [Vec3::x_axis(), Vec3::y_axis()] {
        for sign in [1.0, -1.0] {
            let tilted = nalgebra::Rotation3::from_axis_angle(&axis, sign * d.tilt) * w;
            cases.push(with(tilted, Vec3::zeros()));
        }
    }
    let torque = 0.4 * mass * radius * radius * d.angular_acceleration;
    for axis in [Vec3::x(), Vec3::y(), Vec3::z()] {
        for sign in [1.0, -1.0] {
            cases.push(with(w, axis * (sign * torque)));
        }
    }
    cases
}

/// The 26 nonzero points of {−1, 0, 1}³.
fn cube_directions() -> impl Iterator<Item = (f64, f64, f64)> {
    (0..27)
        .map(|c| {
            (
                (c % 3) as f64 - 1.0,
                ((c / 3) % 3) as f64 - 1.0,
                (c / 9) as f64 - 1.0,
            )
        })
        .filter(|&(i, j, k)| i != 0.0 || j != 0.0 || k != 0.0)
}

/// The program for `cases` (see the module documentation); `None` when it is infeasible.
///
/// The normal forces c_i are shared by every case (the fingers hold them, `set_points`), the
/// tangential ones (a_ik, b_ik) per case (friction takes up each load): variables c (n), then
/// per case k and contact i (a, b) at n + 2 (k n + i), then τ.
fn solve(
    positions: &[Vec3],
    normals: &[Vec3],
    center: &Vec3,
    cases: &[[f64; 6]],
    mu: f64,
    opts: &GripOptions,
) -> Result<Option<GripForces>, GripError> {
    let n = positions.len();
    let tangential = |k: usize, i: usize| n + 2 * (k * n + i);
    let vars = n + 2 * n * cases.len() + 1;
    let tau = vars - 1;
    let frames: Vec<[Vec3; 3]> = normals
        .iter()
        .map(|v| {
            let (t1, t2) = tangents(v);
            [-v, t1, t2]
        })
        .collect();
    let (mut rows, mut cols, mut vals) = (Vec::new(), Vec::new(), Vec::new());
    let mut b = Vec::new();
    let mut row = 0;
    // equilibrium: Σ_i [f_i ; (p_i − c) × f_i] = −w_k (zero cone)
    for (k, w) in cases.iter().enumerate() {
        for r in 0..6 {
            for (i, (p, frame)) in positions.iter().zip(&frames).enumerate() {
                for (j, e) in frame.iter().enumerate() {
                    let wrench = if r < 3 {
                        e[r]
                    } else {
                        (p - center).cross(e)[r - 3]
                    };
                    if wrench != 0.0 {
                        rows.push(row + r);
                        cols.push(if j == 0 { i } else { tangential(k, i) + j - 1 });
                        vals.push(wrench);
                    }
                }
            }
            b.push(-w[r]);
        }
        row += 6;
    }
    let zero = row;
    // min_normal ≤ c_i ≤ τ (nonnegative cone: c − min ≥ 0, τ − c ≥ 0)
    for i in 0..n {
        rows.extend([row, row + 1, row + 1]);
        cols.extend([i, i, tau]);
        vals.extend([-1.0, 1.0, -1.0]);
        b.extend([-opts.min_normal, 0.0]);
        row += 2;
    }
    let nonnegative = row - zero;
    // friction cones: (μ c_i, a_ik, b_ik) in the second-order cone
    for k in 0..cases.len() {
        for i in 0..n {
            for (j, (col, scale)) in [
                (i, mu),
                (tangential(k, i), 1.0),
                (tangential(k, i) + 1, 1.0),
            ]
            .into_iter()
            .enumerate()
            {
                rows.push(row + j);
                cols.push(col);
                vals.push(-scale);
                b.push(0.0);
            }
            row += 3;
        }
    }
    let mut cones = vec![
        SupportedConeT::ZeroConeT(zero),
        SupportedConeT::NonnegativeConeT(nonnegative),
    ];
    cones.extend((0..cases.len() * n).map(|_| SupportedConeT::SecondOrderConeT(3)));
    let a = CscMatrix::new_from_triplets(row, vars, rows, cols, vals);
    let p = CscMatrix::zeros((vars, vars));
    let mut q = vec![0.0; vars];
    q[tau] = 1.0;
    let settings = DefaultSettings {
        verbose: false,
        ..DefaultSettings::default()
    };
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| GripError::Solver(format!("{e:?}")))?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {}
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => return Ok(None),
        s => return Err(GripError::Solver(format!("{s:?}"))),
    }
    let x = &solver.solution.x;
    let forces: Vec<Vec3> = (0..n)
        .map(|i| {
            let t = tangential(0, i);
            frames[i][0] * x[i] + frames[i][1] * x[t] + frames[i][2] * x[t + 1]
        })
        .collect();
    Ok(Some(GripForces {
        forces,
        set_points: x[..n].iter().map(|c| c.max(opts.min_normal)).collect(),
        max_normal: x[tau],
        margin: true,
        friction_safety: 1.0,
    }))
}

#[cfg(test)]
mod tests;

//! The elastic membrane of §IV, which shrinks from the preshape ellipsoid onto the visual hull.
//!
//! The ellipsoid is sampled at the crossings of n_m meridians and n_p parallels (`meridians`,
//! `parallels`; 39 each by default, 1,523 points with the two poles: the paper's n_s ≈ 1,500),
//! the poles on the ellipsoid's major axis. Every point is tied to its four neighbours by
//! springs of stiffness k (`stiffness`) and zero rest length, each pole to every point of the
//! nearest parallel; only the meridian index wraps (the poles close the grid). Each point has
//! viscous damping b (`damping`) to ground and feels the repulsive force α F_a n (`repulsion`
//! = F_a, along the outward normal n) while it is inside the visual hull V; α starts at 1 and is
//! multiplied by ε (`decay`) every time the point comes out of V. The first-order dynamics
//!
//!   b ẋ_ij = −k (4 x_ij − c(x_ij)) + f_ij,    b ẋ_pole = −k (n_m x_pole − Σ x_ring) + f_pole
//!
//! have two integrators ([`Integrator`]):
//!
//! - `Euler`, the paper's: explicit Euler with step `dt`, stable for dt < 2b/(k λ_max) where
//!   λ_max, the graph Laplacian's largest eigenvalue, is about n_m + 1 because of the pole fans.
//!   As written, §IV does not settle (zero-rest-length springs always pull inward; once α has
//!   decayed below that pull, a point stays in V and sinks). With `freeze_alpha` > 0 a point that
//!   is outside V with α below `freeze_alpha` stops for good (DESIGN.md's measured fix);
//!   `freeze_alpha = 0` gives the dynamics exactly as written. 5,000–10,000 steps to
//!   equilibrium at dt = 0.02 s: most of them spent bouncing on V's border while α decays and
//!   creeping over concavities under tiny spring forces.
//! - `Relaxation`, the default: projected successive over-relaxation toward the same
//!   equilibrium — every free point in force balance with its springs, every point that met V
//!   resting on V's border — without the path: the bouncing is replaced by stopping a point where
//!   it crosses V's border (the state the decaying repulsion drives it to), and the time steps
//!   by Gauss–Seidel sweeps with over-relaxation ω (`over_relaxation`), which cross the slow
//!   spring modes in tens of sweeps instead of thousands of steps. One sweep is one step.
//!
//! Equilibrium, the same test for both: every moving point slower than `rest_speed`, its speed
//! being |k (c − n x) + f| / b, or every point at rest.
//!
//! Beyond the paper (off by default; `Relaxation` only): `attraction` p adds a force α p on
//! every free point toward V, down the gradient of V's signed distance field, so that the
//! membrane sinks into the concavities it would otherwise bridge. The direction matters: a
//! pressure along the membrane's normal, tried first, pushed points past thin parts of V and
//! through the gaps between points at rest, and the membrane collapsed. Over a valley of V the
//! gradient flips from side to side and a point would swing across the valley for ever; as with
//! the paper's repulsion, α starts at 1 and decays by ε each time the direction reverses.

use crate::mesh::Mesh;
use crate::preshape::Ellipsoid;
use crate::visual_hull::VisualHull;
use crate::Vec3;
use std::f64::consts::{PI, TAU};
use std::sync::{Arc, OnceLock};

mod dynamics;
mod grid;

pub use grid::{Grid, GridPoint};

/// How the membrane's dynamics are integrated (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Integrator {
    /// The paper's explicit Euler with the decaying repulsion (§IV).
    Euler,
    /// Projected successive over-relaxation to the same kind of equilibrium.
    Relaxation,
}

/// The membrane's parameters; the defaults are the paper's (§VII-A) where it gives them.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MembraneParams {
    /// n_m, the number of meridians.
    pub meridians: usize,
    /// n_p, the number of parallels.
    pub parallels: usize,
    /// k (N/m).
    pub stiffness: f64,
    /// b (N s/m).
    pub damping: f64,
    /// F_a (N).
    pub repulsion: f64,
    /// ε, the decay of α at each exit from V.
    pub decay: f64,
    /// Integration step (s).
    pub dt: f64,
    /// A point outside V with α below this stops for good; 0 disables (the paper as written).
    pub freeze_alpha: f64,
    /// Equilibrium speed (m/s).
    pub rest_speed: f64,
    /// Step cap.
    pub max_steps: usize,
    /// The integrator.
    pub integrator: Integrator,
    /// ω, the over-relaxation factor of `Relaxation` (1 = Gauss–Seidel; < 2 for stability).
    pub over_relaxation: f64,
    /// How close to V's border `Relaxation` stops a point that meets V (m).
    pub contact_tolerance: f64,
    /// The longest stretch of a `Relaxation` move tested against V at one point (m): a move
    /// is tested every `max_stride`, so it cannot jump over parts of V thinner than that.
    pub max_stride: f64,
    /// p, a force pulling every free point toward V, down the gradient of V's signed distance
    /// (N); 0 is the paper's membrane.
    pub attraction: f64,
}

impl Default for MembraneParams {
    fn default() -> Self {
        Self {
            meridians: 39,
            parallels: 39,
            stiffness: 1.0,
            damping: 1.0,
            repulsion: 0.1,
            decay: 0.9,
            dt: 0.02,
            freeze_alpha: 0.1,
            rest_speed: 1e-4,
            max_steps: 20_000,
            integrator: Integrator::Relaxation,
            over_relaxation: 1.9,
            contact_tolerance: 5e-5,
            max_stride: 1e-3,
            attraction: 0.0,
        }
    }
}

/// The state after a step, for a planner that reads the surface while it evolves. Point k is
/// grid point `grid.grid_point(k)`; the grid never changes, so a point keeps its identity.
///
/// Its outward unit normals are made when asked: all of them at once ([`Snapshot::normals`]),
/// or one point's ([`Snapshot::normal`]) while they are not. The planner reads a few points'
/// normals at each state while the surface forms; made for every point of every state on the
/// membrane's thread, they held the membrane back: the teddy's plan (Q1, k_cm = 1) 42.1 →
/// 40.2 ms, its membrane 13.0 → 10.2 ms, medians of 15 alternating plans.
#[derive(Clone, Debug)]
pub struct Snapshot {
    pub step: usize,
    /// The grid (shared by every snapshot of one membrane).
    pub grid: Arc<Grid>,
    /// Positions (m).
    pub positions: Vec<Vec3>,
    normals: OnceLock<Vec<Vec3>>,
}

impl PartialEq for Snapshot {
    fn eq(&self, other: &Self) -> bool {
        self.step == other.step
            && self.grid == other.grid
            && self.positions == other.positions
            && self.normals() == other.normals()
    }
}

impl Snapshot {
    /// The state at `step` of a membrane on `grid` through `positions` (m).
    pub fn new(step: usize, grid: Arc<Grid>, positions: Vec<Vec3>) -> Self {
        Self {
            step,
            grid,
            positions,
            normals: OnceLock::new(),
        }
    }

    /// [`Snapshot::new`] with its normals given (unit, one per point), not made from the
    /// grid's triangles.
    pub fn with_normals(
        step: usize,
        grid: Arc<Grid>,
        positions: Vec<Vec3>,
        normals: Vec<Vec3>,
    ) -> Self {
        Self {
            step,
            grid,
            positions,
            normals: OnceLock::from(normals),
        }
    }

    /// Outward unit normals: the area-weighted normals of the grid's triangles at each point
    /// ([`Grid::normals`]), made on the first call.
    pub fn normals(&self) -> &[Vec3] {
        self.normals
            .get_or_init(|| self.grid.normals(&self.positions))
    }

    /// Point `k`'s outward unit normal: [`Snapshot::normals`]`()[k]`, made alone (the same to
    /// the bit, [`Grid::normal`]) while the normals are not made.
    pub fn normal(&self, k: usize) -> Vec3 {
        match self.normals.get() {
            Some(n) => n[k],
            None => self.grid.normal(&self.positions, k),
        }
    }

    /// The enclosed volume (m³) and volume centroid c_m (m) of the surface (the planner asks it
    /// of every state: no copy of the mesh).
    pub fn volume_centroid(&self) -> (f64, Vec3) {
        crate::mesh::measure::closed_triangles_volume_centroid(
            &self.positions,
            self.grid.triangles(),
        )
    }

    /// The closed triangle mesh of the surface (m).
    pub fn mesh(&self) -> Mesh {
        Mesh::single(self.positions.clone(), self.grid.triangles().to_vec())
    }

    /// The crease at point `k`: the largest angle (rad) between its normal and the normals of
    /// the points of its ring (`Grid::ring`). Large where the membrane folds over a ridge of
    /// the visual hull or crumples in a concavity it bridges — where its normal says little
    /// about the object's.
    pub fn crease_angle(&self, k: usize) -> f64 {
        let normals = self.normals();
        let n = normals[k];
        self.grid
            .ring(k)
            .into_iter()
            .map(|m| n.angle(&normals[m]))
            .fold(0.0, f64::max)
    }
}

/// The membrane.
#[derive(Clone, Debug)]
pub struct Membrane {
    pub params: MembraneParams,
    positions: Vec<Vec3>,
    alpha: Vec<f64>,
    inside: Vec<bool>,
    frozen: Vec<bool>,
    grid: Arc<Grid>,
    step: usize,
    /// Per point, the hull view that last rejected it (the hull's query hint).
    hints: Vec<usize>,
    /// The largest point speed of every step so far (m/s), for the convergence plot.
    speeds: Vec<f64>,
}

/// How an evolution ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outcome {
    pub steps: usize,
    pub converged: bool,
    /// The largest speed of a moving point at the last step (m/s).
    pub max_speed: f64,
}

impl Membrane {
    /// The membrane laid on `ellipsoid` (see the module documentation).
    pub fn on_ellipsoid(ellipsoid: &Ellipsoid, params: MembraneParams) -> Self {
        let grid = Grid::new(params.meridians, params.parallels);
        let (nm, np) = (grid.meridians, grid.parallels);
        let mut positions = vec![ellipsoid.point(0.0, 0.0)];
        for j in 1..=np {
            let theta = PI * j as f64 / (np + 1) as f64;
            for i in 0..nm {
                positions.push(ellipsoid.point(theta, TAU * i as f64 / nm as f64));
            }
        }
        positions.push(ellipsoid.point(PI, 0.0));
        let n = positions.len();
        Self {
            params,
            alpha: vec![1.0; n],
            inside: vec![false; n],
            frozen: vec![false; n],
            hints: vec![0; n],
            grid: Arc::new(grid),
            positions,
            step: 0,
            speeds: Vec::new(),
        }
    }

    /// The number of points, n_s.
    pub fn len(&self) -> usize {
        self.positions.len()
    }

    /// Whether the membrane has no points (never, once built).
    pub fn is_empty(&self) -> bool {
        self.positions.is_empty()
    }

    /// The grid: indices, springs, triangles.
    pub fn grid(&self) -> &Grid {
        &self.grid
    }

    /// Where point `k` sits on the grid.
    pub fn grid_point(&self, k: usize) -> GridPoint {
        self.grid.grid_point(k)
    }

    /// The grid neighbours of point `k` (four, or n_m for a pole).
    pub fn neighbours(&self, k: usize) -> &[u32] {
        self.grid.neighbours(k)
    }

    /// Positions (m).
    pub fn positions(&self) -> &[Vec3] {
        &self.positions
    }

    /// The steps taken.
    pub fn steps(&self) -> usize {
        self.step
    }

    /// The largest speed of a moving point at every step so far, in step order (m/s; step k
    /// ends at time (k + 1) dt).
    pub fn speeds(&self) -> &[f64] {
        &self.speeds
    }

    /// Outward unit normals: the area-weighted normals of the grid's triangles at each point.
    pub fn normals(&self) -> Vec<Vec3> {
        self.grid.normals(&self.positions)
    }

    /// The closed triangle mesh of the grid (poles as fans).
    pub fn mesh(&self) -> Mesh {
        Mesh::single(self.positions.clone(), self.grid.triangles().to_vec())
    }

    /// The current state.
    pub fn snapshot(&self) -> Snapshot {
        Snapshot::new(self.step, Arc::clone(&self.grid), self.positions.clone())
    }

    /// Evolves to equilibrium or the step cap, calling `on_step` after every step.
    pub fn run(&mut self, hull: &VisualHull, mut on_step: impl FnMut(&Membrane)) -> Outcome {
        self.run_while(hull, |m| {
            on_step(m);
            true
        })
    }

    /// As [`Membrane::run`], and stops (not converged) after a step where `on_step` returns
    /// false.
    pub fn run_while(
        &mut self,
        hull: &VisualHull,
        mut on_step: impl FnMut(&Membrane) -> bool,
    ) -> Outcome {
        let mut max_speed = f64::INFINITY;
        while self.step < self.params.max_steps {
            max_speed = self.step(hull);
            if !on_step(self) {
                break;
            }
            if max_speed < self.params.rest_speed || self.frozen.iter().all(|&f| f) {
                return Outcome {
                    steps: self.step,
                    converged: true,
                    max_speed,
                };
            }
        }
        Outcome {
            steps: self.step,
            converged: false,
            max_speed,
        }
    }
}

#[cfg(test)]
mod tests;

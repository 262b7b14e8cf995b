//! Reconstruction, grasp planning and trajectory generation together: the system of §II
//! (Fig. 1–2), in one of two modes.
//!
//! - [`Mode::Parallel`] (default): the paper's parallel visual grasp. The membrane evolves on
//!   one thread and publishes a snapshot after every step into a bounded buffer; the planner,
//!   on a second thread, takes exactly one step per published snapshot (on that snapshot),
//!   then steps on the final surface at rest until it ends; the trajectory generator, on a
//!   third, turns each of the planner's grasps into the next B-spline segment with the paper's
//!   one-step delay. The rule "one planner step per snapshot" (the membrane waits when the
//!   buffer is full) makes the grasp the same, bit for bit, whatever the machine's load.
//! - [`Mode::Serial`]: the paper's "classical serial approach" — reconstruct to equilibrium,
//!   then plan on the final surface from the hand preshape, then generate the trajectories.
//!
//! Either way the hand preshape comes from the preshape ellipsoid (§III-C), and a cancel flag
//! (set from another thread, e.g. on Ctrl-C) stops every stage at its next step.

mod parallel;

use crate::camera::Camera;
use crate::grip::{grip_forces, GripError, GripForces, GripOptions};
use crate::hand::{preshape_hand, Hand, HandPreshape, HandPreshapeError, PreshapeOptions};
use crate::membrane::{Membrane, Snapshot};
use crate::planner::{Grasp, Pin, Planner, PlannerParams, Termination};
use crate::preshape::Preshape;
use crate::preshape::PreshapeError;
use crate::quality::{grasp_quality, Quality, QualityError, QualityOptions};
use crate::reconstruction::{
    reconstruct_observed, Observer, Reconstruction, ReconstructionOptions,
};
use crate::silhouette::Silhouette;
use crate::trajectory::{Trajectory, TrajectoryGenerator, TrajectoryParams};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// How the stages run (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Mode {
    Parallel,
    Serial,
}

impl Mode {
    pub fn name(&self) -> &'static str {
        match self {
            Mode::Parallel => "parallel",
            Mode::Serial => "serial",
        }
    }
}

/// What the grasp needs besides the views.
#[derive(Clone, Debug)]
pub struct GraspOptions {
    pub mode: Mode,
    pub reconstruction: ReconstructionOptions,
    pub planner: PlannerParams,
    pub preshape: PreshapeOptions,
    pub trajectory: TrajectoryParams,
    /// The friction model of the grasp's quality measures (Q3).
    pub quality: QualityOptions,
    /// The object's mass, friction and margin for the grip forces (`GraspPlan::grip_forces`).
    pub grip: GripOptions,
    /// The hand's fingers that take part, counter-clockwise about the approach.
    pub fingers: Vec<usize>,
    /// Snapshots the parallel mode's buffer holds (at least 1; 1 is the paper's membrane frozen
    /// at each step until the planner takes it), and grasps the trajectory's. The grasp is the
    /// same whatever it is; with 64, not 4, the membrane seldom waits for a planner step that
    /// is slow for once (the teddy's local plan came to rest 0.0–1.3 ms sooner over six plans
    /// of Table I, medians of 84 plans each; its k_cm = 1 Q1 plan ended 27.2 → 24.8 ms).
    pub buffer: usize,
    /// Keep every this many-th membrane snapshot (from step 0, the ellipsoid, to the last) in
    /// the plan, for inspection; 0 keeps none.
    pub keep_snapshots: usize,
    /// When set (from any thread), every stage stops at its next step and the result is
    /// [`GraspError::Cancelled`].
    pub cancel: Option<Arc<AtomicBool>>,
}

impl GraspOptions {
    /// The defaults with the hand's first `n` fingers.
    pub fn with_fingers(n: usize) -> Self {
        Self {
            mode: Mode::Parallel,
            reconstruction: ReconstructionOptions::default(),
            planner: PlannerParams::default(),
            preshape: PreshapeOptions::default(),
            trajectory: TrajectoryParams::default(),
            quality: QualityOptions::default(),
            grip: GripOptions::default(),
            fingers: (0..n).collect(),
            buffer: 64,
            keep_snapshots: 0,
            cancel: None,
        }
    }

    /// The planner's parameters, the ascent measuring Q3 with `quality`'s friction model.
    pub(crate) fn planner_params(&self) -> PlannerParams {
        let mut params = self.planner.clone();
        params.ascent.quality = self.quality;
        params
    }

    /// The parallel mode's buffers' size: `buffer`, at least 1.
    pub fn buffer_size(&self) -> usize {
        self.buffer.max(1)
    }

    /// Whether the snapshot of membrane step `step` is kept (see `keep_snapshots`).
    fn keeps(&self, step: usize) -> bool {
        self.keep_snapshots > 0 && step.is_multiple_of(self.keep_snapshots)
    }

    fn cancelled(&self) -> bool {
        self.cancel
            .as_ref()
            .is_some_and(|c| c.load(Ordering::Relaxed))
    }
}

/// Why no grasp came out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspError {
    #[error("preshaping failed: {0}")]
    Preshape(#[from] PreshapeError),
    #[error("hand preshaping failed: {0}")]
    HandPreshape(#[from] HandPreshapeError),
    #[error("cancelled")]
    Cancelled,
}

/// Wall time of each stage (ms). In parallel mode the stages overlap: `wall` is below the sum
/// of the others; each stage's figure is its own work, not its waiting.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StageTimes {
    pub preshape: f64,
    pub hull: f64,
    pub membrane: f64,
    pub hand_preshape: f64,
    pub planning: f64,
    pub trajectory: f64,
    /// From the views to the trajectory (ms).
    pub wall: f64,
}

impl StageTimes {
    /// The sum of the stages' own times (ms).
    pub fn sum(&self) -> f64 {
        self.preshape
            + self.hull
            + self.membrane
            + self.hand_preshape
            + self.planning
            + self.trajectory
    }
}

/// The planned grasp, the reconstruction it was planned on, and the hand's motion to it.
pub struct GraspPlan {
    pub mode: Mode,
    pub reconstruction: Reconstruction,
    pub hand_preshape: HandPreshape,
    /// The final grasp and every intermediate one (the via points), in order.
    pub grasp: Grasp,
    pub history: Vec<Grasp>,
    pub termination: Termination,
    pub iterations: usize,
    pub refined_steps: usize,
    /// The moves of the quality ascent (`PlannerParams::ascent`).
    pub ascent_moves: usize,
    /// The grasping fingers (hand indices) whose contacts the refinement pinned, and why
    /// (`Planner::pinned`).
    pub pinned: Vec<(usize, Pin)>,
    pub trajectory: Trajectory,
    pub times: StageTimes,
    /// The kept membrane snapshots (see `GraspOptions::keep_snapshots`), in order.
    pub snapshots: Vec<Snapshot>,
}

impl GraspPlan {
    /// Q1, Q2, Q3 of the final grasp (§VII-C; `quality` module), about the centre of mass of
    /// the final surface with its largest radius as the torque scale.
    pub fn quality(&self, opts: &QualityOptions) -> Result<Quality, QualityError> {
        grasp_quality(
            &self.grasp.contacts,
            &self.grasp.normals,
            &self.reconstruction.center_of_mass,
            self.reconstruction.max_radius,
            opts,
        )
    }

    /// The grip forces of the final grasp (§VI; `grip` module): about the centre of mass of the
    /// final surface, with its largest radius as the object's size.
    pub fn grip_forces(&self, opts: &GripOptions) -> Result<GripForces, GripError> {
        grip_forces(
            &self.grasp.contacts,
            &self.grasp.normals,
            &self.reconstruction.center_of_mass,
            self.reconstruction.max_radius,
            opts,
        )
    }
}

/// Reconstructs the object of `views` (above `table`, [a, b, c, d] with a unit upward normal,
/// when given) and plans `hand`'s grasp and motion, in `opts.mode` (see the module
/// documentation).
pub fn plan_grasp(
    views: &[(Camera, Silhouette)],
    table: Option<[f64; 4]>,
    hand: &Hand,
    opts: &GraspOptions,
) -> Result<GraspPlan, GraspError> {
    match opts.mode {
        Mode::Parallel => parallel::plan(views, table, hand, opts),
        Mode::Serial => plan_serial(views, table, hand, opts),
    }
}

/// The serial mode: reconstruct, then plan on the final surface, then the trajectories.
fn plan_serial(
    views: &[(Camera, Silhouette)],
    table: Option<[f64; 4]>,
    hand: &Hand,
    opts: &GraspOptions,
) -> Result<GraspPlan, GraspError> {
    let t0 = Instant::now();
    let mut snapshots = Vec::new();
    let reconstruction = reconstruct_observed(
        views,
        table,
        &opts.reconstruction,
        &mut Watch {
            opts,
            snapshots: &mut snapshots,
        },
    )?;
    if opts.cancelled() {
        return Err(GraspError::Cancelled);
    }
    let surface = reconstruction.membrane.snapshot();
    if opts.keep_snapshots > 0 {
        snapshots.push(surface.clone());
    }
    let t1 = Instant::now();
    let hp = preshape_hand(
        hand,
        &reconstruction.preshape.ellipsoid,
        &opts.fingers,
        table,
        &opts.preshape,
    )?;
    let t2 = Instant::now();
    let mut planner = Planner::new(hand, &hp, &surface, table, opts.planner_params());
    let termination = loop {
        if opts.cancelled() {
            return Err(GraspError::Cancelled);
        }
        if let Some(end) = planner.step(&surface, true) {
            break end;
        }
    };
    let t3 = Instant::now();
    let mut gen = generator(hand, &hp, opts);
    if let Some(q) = planner.surface_at_rest() {
        gen.hold_on(q);
    }
    gen.push_all(planner.history());
    let trajectory = gen.finish(planner.final_grasp().expect("at least one step"));
    let t4 = Instant::now();
    let ms = |a: Instant, b: Instant| (b - a).as_secs_f64() * 1e3;
    let [preshape, hull, membrane] = reconstruction.timing_ms;
    let times = StageTimes {
        preshape,
        hull,
        membrane,
        hand_preshape: ms(t1, t2),
        planning: ms(t2, t3),
        trajectory: ms(t3, t4),
        wall: ms(t0, t4),
    };
    let planned = Planned::of(&planner, termination);
    Ok(finish_plan(
        Mode::Serial,
        reconstruction,
        hp,
        planned,
        (trajectory, times, snapshots),
    ))
}

/// The serial mode's watch on the membrane: keeps snapshots, stops on cancel.
struct Watch<'a> {
    opts: &'a GraspOptions,
    snapshots: &'a mut Vec<Snapshot>,
}

impl Observer for Watch<'_> {
    fn start(&mut self, _: &Preshape, membrane: &Membrane) {
        if self.opts.keeps(0) {
            self.snapshots.push(membrane.snapshot());
        }
    }

    fn step(&mut self, membrane: &Membrane) -> bool {
        if self.opts.keeps(membrane.steps()) {
            self.snapshots.push(membrane.snapshot());
        }
        !self.opts.cancelled()
    }
}

/// The trajectory generator for `hp`'s fingers, starting from the hand preshape (its joints
/// and its grasp).
pub(crate) fn generator<'h>(
    hand: &'h Hand,
    hp: &HandPreshape,
    opts: &GraspOptions,
) -> TrajectoryGenerator<'h> {
    let mut gen = TrajectoryGenerator::new(
        hand,
        &hp.fingers,
        &hp.joints,
        opts.planner.safety_distance,
        opts.trajectory.clone(),
    );
    gen.push_pose(&hp.contacts, &hp.normals, &hp.palm);
    gen
}

/// What the planner leaves: its grasps (the last one final) and how it ended.
struct Planned {
    history: Vec<Grasp>,
    termination: Termination,
    iterations: usize,
    refined_steps: usize,
    ascent_moves: usize,
    pinned: Vec<(usize, Pin)>,
}

impl Planned {
    fn of(planner: &Planner, termination: Termination) -> Self {
        Self {
            history: planner.history().to_vec(),
            termination,
            iterations: planner.iterations(),
            refined_steps: planner.refined_steps(),
            ascent_moves: planner.ascent_moves(),
            pinned: planner.pinned().to_vec(),
        }
    }
}

/// The plan from the finished stages (and the trajectory, the times and the kept snapshots).
fn finish_plan(
    mode: Mode,
    reconstruction: Reconstruction,
    hand_preshape: HandPreshape,
    planned: Planned,
    (trajectory, times, snapshots): (Trajectory, StageTimes, Vec<Snapshot>),
) -> GraspPlan {
    let pinned = planned
        .pinned
        .iter()
        .map(|&(i, why)| (hand_preshape.fingers[i], why))
        .collect();
    GraspPlan {
        mode,
        reconstruction,
        hand_preshape,
        grasp: planned.history.last().expect("at least one step").clone(),
        history: planned.history,
        termination: planned.termination,
        iterations: planned.iterations,
        refined_steps: planned.refined_steps,
        ascent_moves: planned.ascent_moves,
        pinned,
        trajectory,
        times,
        snapshots,
    }
}

#[cfg(test)]
mod tests;

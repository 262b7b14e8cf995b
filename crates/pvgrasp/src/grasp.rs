//! Reconstruction and grasp planning together (§II): the hand preshape on the preshape
//! ellipsoid, then one planner step per membrane step on its newest snapshot (the documented
//! synchronisation rule: deterministic whatever the machine's load), then planner steps on the
//! final surface at rest until the planner ends.

use crate::camera::Camera;
use crate::hand::{preshape_hand, Hand, HandPreshape, HandPreshapeError, PreshapeOptions};
use crate::membrane::Membrane;
use crate::planner::{Grasp, Planner, PlannerParams, Termination};
use crate::preshape::{Preshape, PreshapeError};
use crate::reconstruction::{
    reconstruct_observed, Observer, Reconstruction, ReconstructionOptions,
};
use crate::silhouette::Silhouette;
use std::time::Instant;

/// What the grasp needs besides the views.
#[derive(Clone, Debug)]
pub struct GraspOptions {
    pub reconstruction: ReconstructionOptions,
    pub planner: PlannerParams,
    pub preshape: PreshapeOptions,
    /// The hand's fingers that take part, counter-clockwise about the approach.
    pub fingers: Vec<usize>,
}

impl GraspOptions {
    /// The defaults with the hand's first `n` fingers.
    pub fn with_fingers(n: usize) -> Self {
        Self {
            reconstruction: ReconstructionOptions::default(),
            planner: PlannerParams::default(),
            preshape: PreshapeOptions::default(),
            fingers: (0..n).collect(),
        }
    }
}

/// Why no grasp came out.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GraspError {
    #[error("preshaping failed: {0}")]
    Preshape(#[from] PreshapeError),
    #[error("hand preshaping failed: {0}")]
    HandPreshape(#[from] HandPreshapeError),
}

/// The planned grasp and the reconstruction it was planned on.
pub struct GraspPlan {
    pub reconstruction: Reconstruction,
    pub hand_preshape: HandPreshape,
    /// The final grasp and every intermediate one (the via points), in order.
    pub grasp: Grasp,
    pub history: Vec<Grasp>,
    pub termination: Termination,
    pub iterations: usize,
    pub refined_steps: usize,
    /// Wall time of the planner's steps (ms), and of the membrane's alone.
    pub planning_ms: f64,
    pub membrane_ms: f64,
}

/// Follows the membrane with the planner, one step per snapshot.
struct Follow<'h> {
    hand: &'h Hand,
    opts: &'h GraspOptions,
    table: Option<[f64; 4]>,
    planner: Option<Planner<'h>>,
    preshape: Option<Result<HandPreshape, HandPreshapeError>>,
    planning: f64,
}

impl<'h> Observer for Follow<'h> {
    fn start(&mut self, preshape: &Preshape, membrane: &Membrane) {
        let t = Instant::now();
        let hp = preshape_hand(
            self.hand,
            &preshape.ellipsoid,
            &self.opts.fingers,
            self.table,
            &self.opts.preshape,
        );
        if let Ok(p) = &hp {
            self.planner = Some(Planner::new(
                self.hand,
                p,
                &membrane.snapshot(),
                self.table,
                self.opts.planner.clone(),
            ));
        }
        self.preshape = Some(hp);
        self.planning += t.elapsed().as_secs_f64() * 1e3;
    }

    fn step(&mut self, membrane: &Membrane) {
        if let Some(p) = &mut self.planner {
            let t = Instant::now();
            p.step(&membrane.snapshot(), false);
            self.planning += t.elapsed().as_secs_f64() * 1e3;
        }
    }
}

/// Reconstructs the object of `views` and plans `hand`'s grasp while the surface forms (see
/// the module documentation).
pub fn plan_grasp(
    views: &[(Camera, Silhouette)],
    table: Option<[f64; 4]>,
    hand: &Hand,
    opts: &GraspOptions,
) -> Result<GraspPlan, GraspError> {
    let mut follow = Follow {
        hand,
        opts,
        table,
        planner: None,
        preshape: None,
        planning: 0.0,
    };
    let reconstruction = reconstruct_observed(views, table, &opts.reconstruction, &mut follow)?;
    let hand_preshape = follow.preshape.take().expect("the observer was started")?;
    let mut planner = follow.planner.take().expect("a planner follows a preshape");
    let t = Instant::now();
    let rest = reconstruction.membrane.snapshot();
    let termination = loop {
        if let Some(end) = planner.step(&rest, true) {
            break end;
        }
    };
    let planning_ms = follow.planning + t.elapsed().as_secs_f64() * 1e3;
    let membrane_ms = (reconstruction.timing_ms[2] - follow.planning).max(0.0);
    Ok(GraspPlan {
        grasp: planner.final_grasp().expect("at least one step").clone(),
        history: planner.history().to_vec(),
        termination,
        iterations: planner.iterations(),
        refined_steps: planner.refined_steps(),
        reconstruction,
        hand_preshape,
        planning_ms,
        membrane_ms,
    })
}

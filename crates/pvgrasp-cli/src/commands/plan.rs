//! `pvgrasp plan VIEWS --out DIR`: reconstruct the object from posed views and plan the
//! hand's grasp while the surface forms (§II–§V).
//!
//! Writes `surface.ply` and `grasp.json` with the `object`, `contacts`, `hand`,
//! `reconstruction`, `planner` and `timing_ms` blocks of INTERFACE.md; trajectories and the
//! quality block follow with those stages.

use super::hand::HandArgs;
use super::options::{PlanningArgs, ReconstructionArgs};
use super::segment::{silhouettes, ViewsArgs};
use super::write_json;
use crate::output::Staged;
use anyhow::{Context, Result};
use pvgrasp::grasp::{plan_grasp, GraspOptions, GraspPlan};
use pvgrasp::hand::Hand;
use pvgrasp::membrane::Integrator;
use pvgrasp::mesh::write_ply;
use pvgrasp::planner::Termination;
use pvgrasp::silhouette::Silhouette;
use pvgrasp::views::Views;
use serde_json::{json, Value};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: ViewsArgs,
    #[command(flatten)]
    pub reconstruction: ReconstructionArgs,
    #[command(flatten)]
    pub hand: HandArgs,
    #[command(flatten)]
    pub planning: PlanningArgs,
    /// Output folder: grasp.json, surface.ply.
    #[arg(long)]
    pub out: PathBuf,
}

/// Reconstructs the object of `views` from their silhouettes `sils` (frame order) and plans
/// `hand`'s grasp.
pub fn plan_views(
    views: &Views,
    sils: Vec<Silhouette>,
    hand: &Hand,
    opts: &GraspOptions,
) -> Result<GraspPlan> {
    let posed: Vec<_> = views
        .frames
        .iter()
        .map(|f| f.spec.camera)
        .zip(sils)
        .collect();
    plan_grasp(&posed, views.table_plane, hand, opts)
        .with_context(|| format!("{}", views.source.display()))
}

/// The `object`, `contacts`, `hand`, `reconstruction` and `planner` blocks of grasp.json.
pub fn grasp_blocks(plan: &GraspPlan, hand: &Hand, opts: &GraspOptions) -> Value {
    let rec = &plan.reconstruction;
    let g = &plan.grasp;
    let v = |p: &pvgrasp::Vec3| json!([p.x, p.y, p.z]);
    let contacts: Vec<Value> = plan
        .hand_preshape
        .fingers
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            json!({"finger": hand.fingers[f].name, "position": v(&g.contacts[i]), "normal": v(&g.normals[i])})
        })
        .collect();
    let mut joints = serde_json::Map::new();
    for (f, finger) in hand.fingers.iter().enumerate() {
        for (a, q) in finger.chain.actuated.iter().zip(g.joints[f].iter()) {
            joints.insert(a.name.clone(), json!(q));
        }
    }
    let r = g.palm.rotation;
    let gains = &opts.planner.gains;
    json!({
        "object": {"center_of_mass": v(&rec.center_of_mass), "max_radius": rec.max_radius, "volume": rec.volume},
        "contacts": contacts,
        "hand": {
            "name": hand.name,
            "palm_pose": {"position": v(&g.palm.translation.vector), "rotation_xyzw": [r.i, r.j, r.k, r.w]},
            "joints": joints,
        },
        "reconstruction": {
            "points": rec.membrane.len(),
            "iterations": rec.outcome.steps,
            "converged": rec.outcome.converged,
            "surface": "surface.ply",
            "integrator": match opts.reconstruction.membrane.integrator {
                Integrator::Relaxation => "relaxation",
                Integrator::Euler => "euler",
            },
            "attraction": opts.reconstruction.membrane.attraction,
        },
        "planner": {
            "iterations": plan.iterations,
            "refined_steps": plan.refined_steps,
            "converged": plan.termination == Termination::Converged,
            "termination": plan.termination.name(),
            "max_tangential_force": g.max_tangential,
            "ik_residual": g.ik_residual,
            "fingers": plan.hand_preshape.fingers.len(),
            "approach": v(&plan.hand_preshape.approach),
            "approach_from_above": plan.hand_preshape.from_above,
            "gains": {"k_plane": gains.k_plane, "k_equilateral": gains.k_equilateral,
                      "k_area": gains.k_area, "k_cm": gains.k_cm,
                      "k_orientation": gains.k_orientation, "epsilon_f": gains.epsilon_f},
            "safety_distance": opts.planner.safety_distance,
        },
    })
}

pub fn run(args: Args) -> Result<()> {
    let t0 = Instant::now();
    let views = args.input.load()?;
    let hand = args.hand.load()?;
    let opts = args
        .planning
        .options(&hand, args.reconstruction.options())?;
    let t1 = Instant::now();
    let sils = silhouettes(&views, args.input.use_masks)?;
    let t2 = Instant::now();
    let plan = plan_views(&views, sils, &hand, &opts)?;
    let staged = Staged::new(&args.out)?;
    let rec = &plan.reconstruction;
    let ply = staged.path().join("surface.ply");
    write_ply(&rec.surface, &ply).with_context(|| format!("{}: cannot write", ply.display()))?;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let [pre_ms, hull_ms, _] = rec.timing_ms;
    // one planner step per membrane step on one thread: the parallel pipeline's rule, not yet its
    // threads (issue 6)
    let mut grasp = json!({"version": 1, "mode": "interleaved"});
    let blocks = grasp_blocks(&plan, &hand, &opts);
    for (k, value) in blocks.as_object().expect("an object") {
        grasp[k] = value.clone();
    }
    grasp["timing_ms"] = json!({
        "load": ms(t1 - t0),
        "silhouettes": ms(t2 - t1),
        "preshape": pre_ms,
        "visual_hull": hull_ms,
        "reconstruction": plan.membrane_ms,
        "planning": plan.planning_ms,
        "total": ms(t0.elapsed()),
    });
    write_json(&staged.path().join("grasp.json"), &grasp)?;
    staged.commit()?;
    crate::output::status(format_args!(
        "reconstructed {} points in {} steps; {} fingers planned in {} steps ({}) into {}",
        rec.membrane.len(),
        rec.outcome.steps,
        plan.hand_preshape.fingers.len(),
        plan.iterations,
        plan.termination.name(),
        args.out.display()
    ));
    Ok(())
}

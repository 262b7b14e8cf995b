//! `pvgrasp plan VIEWS --out DIR`: reconstruct the object from posed views and plan the
//! hand's grasp and motion while the surface forms (§II–§VI).
//!
//! Writes `surface.ply`, `trajectory.csv`, `scene.glb` (the surface, contacts, normals,
//! fingertip paths and the closed hand, for any 3-D viewer: `pvgrasp::glb`) and `grasp.json` (the `object`, `contacts`, `hand`,
//! `reconstruction`, `planner`, `timing_ms` and `trajectory` entries of INTERFACE.md, and
//! `motion`, `parallel` and `warnings`); with `--dump-stages` also `stages/` (the preshapes,
//! every `--dump-every`-th membrane snapshot as PLY, the planner's grasp sequence); with
//! `--report` also `report.html` (`pvgrasp::report`).

use super::config::Config;
use super::hand::HandArgs;
use super::options::{PlanningArgs, ReconstructionArgs};
use super::segment::{silhouettes, ViewsArgs};
use super::write_json;
use crate::output::{NoResult, Staged};
use anyhow::{Context, Result};
use pvgrasp::camera::Camera;
use pvgrasp::grasp::{plan_grasp, GraspError, GraspOptions, GraspPlan, Mode};
use pvgrasp::grip::{GripError, GripForces, GripOptions};
use pvgrasp::hand::Hand;
use pvgrasp::membrane::Integrator;
use pvgrasp::mesh::write_ply;
use pvgrasp::planner::Termination;
use pvgrasp::quality::QualityOptions;
use pvgrasp::silhouette::Silhouette;
use pvgrasp::views::Views;
use rayon::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// A transforms.json, or the folder holding one.
    #[arg(required_unless_present = "print_config")]
    pub views: Option<PathBuf>,
    /// Use each frame's mask_path as the silhouette instead of segmenting the image.
    #[arg(long)]
    pub use_masks: bool,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
}

/// The options of `plan` and `run` past the input: reconstruction, hand, planner, outputs.
#[derive(clap::Args)]
pub struct PipelineArgs {
    #[command(flatten)]
    pub reconstruction: ReconstructionArgs,
    #[command(flatten)]
    pub hand: HandArgs,
    #[command(flatten)]
    pub planning: PlanningArgs,
    #[command(flatten)]
    pub outputs: OutputArgs,
}

impl PipelineArgs {
    /// The effective configuration; printed, and `None`, with `--print-config`.
    pub fn config(&self) -> Result<Option<Config>> {
        let config = self.planning.config(&self.reconstruction)?;
        if self.outputs.print_config {
            print!("{}", config.to_toml());
            return Ok(None);
        }
        Ok(Some(config))
    }
}

/// Where `plan` and `run` write, and what besides the results.
#[derive(clap::Args)]
pub struct OutputArgs {
    /// Output folder: grasp.json, surface.ply, trajectory.csv.
    #[arg(long, required_unless_present = "print_config")]
    pub out: Option<PathBuf>,
    /// Also write stages/: the preshapes, membrane snapshots and the planner's grasps.
    #[arg(long)]
    pub dump_stages: bool,
    /// With --dump-stages, keep every N-th membrane snapshot.
    #[arg(long, default_value_t = 10, value_parser = clap::value_parser!(u32).range(1..))]
    pub dump_every: u32,
    /// Print the effective configuration (defaults, --config, flags) as TOML and stop.
    #[arg(long)]
    pub print_config: bool,
    /// Also write report.html: the views, the preshape, the membrane's steps (Fig. 10), the
    /// fingers' paths (Fig. 11), convergence plots, quality, grip forces and timings.
    #[arg(long)]
    pub report: bool,
    /// Also write the whole evolution (membrane snapshots, the planner's grasps and forces,
    /// the fingertips' motion) to this Rerun recording.
    #[cfg(feature = "rerun")]
    #[arg(long, value_name = "FILE.rrd")]
    pub rerun: Option<PathBuf>,
}

impl OutputArgs {
    /// Whether anything written needs the membrane's snapshots besides `--dump-stages`.
    fn shows_the_membrane(&self) -> bool {
        #[cfg(feature = "rerun")]
        if self.rerun.is_some() {
            return true;
        }
        self.report
    }
}

/// Each frame's camera of `views` with its silhouette of `sils` (frame order).
pub fn posed(views: &Views, sils: Vec<Silhouette>) -> Vec<(Camera, Silhouette)> {
    views
        .frames
        .iter()
        .map(|f| f.spec.camera)
        .zip(sils)
        .collect()
}

/// Reconstructs the object of `views` from their cameras and silhouettes `posed` (frame
/// order, as [`posed`] pairs them) and plans `hand`'s grasp.
pub fn plan_views(
    views: &Views,
    posed: &[(Camera, Silhouette)],
    hand: &Hand,
    opts: &GraspOptions,
) -> Result<GraspPlan> {
    plan_grasp(posed, views.table_plane, hand, opts).map_err(|e| {
        let message = format!("{}: {e}", views.source.display());
        match e {
            GraspError::Cancelled => anyhow::Error::new(crate::output::Cancelled),
            // views that bound no object: bad input (exit 2)
            GraspError::Preshape(_) => anyhow::anyhow!(message),
            // a valid object the hand cannot grasp: no result (exit 1)
            GraspError::HandPreshape(_) => anyhow::Error::new(NoResult(message)),
        }
    })
}

/// grasp.json's `quality` block: Q1, Q2, Q3 of the final grasp and the friction model (null
/// values if the grasp has none, which a plan's contacts always have).
fn quality_block(plan: &GraspPlan, opts: &QualityOptions) -> Value {
    let q = plan.quality(opts).ok();
    json!({
        "q1": q.map(|q| q.q1), "q2": q.map(|q| q.q2), "q3": q.map(|q| q.q3),
        "mu": opts.mu, "cone_edges": opts.cone_edges,
    })
}

/// grasp.json's `grip` block: the normal-force set-points, the largest normal force (N) and
/// whether the margin holds, with the mass and μ used; or, when the grasp cannot hold the
/// object's weight, `holds: false` and why (`forces` is then null).
fn grip_block(grip: &Result<GripForces, GripError>, opts: &GripOptions) -> Value {
    match grip {
        Ok(g) => json!({
            "holds": true, "set_points_n": g.set_points, "max_normal_n": g.max_normal,
            "margin": g.margin, "friction_safety": g.friction_safety, "mass_kg": opts.mass, "mu": opts.mu,
        }),
        Err(e) => {
            json!({"holds": false, "error": e.to_string(), "mass_kg": opts.mass, "mu": opts.mu})
        }
    }
}

/// grasp.json's `version`, `mode`, `object`, `contacts`, `quality`, `forces`, `grip`, `hand`, `reconstruction`,
/// `planner`, `trajectory` and `motion` entries.
/// `grip` is the plan's `GraspPlan::grip_forces` with `opts.grip`.
pub fn grasp_blocks(
    plan: &GraspPlan,
    hand: &Hand,
    opts: &GraspOptions,
    grip: &Result<GripForces, GripError>,
) -> Value {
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
    // the closed hand: the trajectory's last sample (fingertips on the contacts); the idle
    // fingers where the planner parked them
    let closed = plan.trajectory.samples.last();
    let palm = closed.map_or(g.palm, |s| s.palm);
    let mut joints = serde_json::Map::new();
    for (f, finger) in hand.fingers.iter().enumerate() {
        let q = match (closed, plan.trajectory.fingers.iter().position(|&k| k == f)) {
            (Some(s), Some(i)) => &s.joints[i],
            _ => &g.joints[f],
        };
        for (a, q) in finger.chain.actuated.iter().zip(q.iter()) {
            joints.insert(a.name.clone(), json!(q));
        }
    }
    let r = palm.rotation;
    let gains = &opts.planner.gains;
    json!({
        "version": 1,
        "mode": plan.mode.name(),
        "object": {"center_of_mass": v(&rec.center_of_mass), "max_radius": rec.max_radius, "volume": rec.volume},
        "contacts": contacts,
        "quality": quality_block(plan, &opts.quality),
        "forces": grip.as_ref().ok().map(|f| f.forces.iter().map(v).collect::<Vec<_>>()),
        "grip": grip_block(grip, &opts.grip),
        "hand": {
            "name": hand.name,
            "palm_pose": {"position": v(&palm.translation.vector), "rotation_xyzw": [r.i, r.j, r.k, r.w]},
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
            "ascent": opts.planner.ascent.measure.map(|m| m.name()),
            "ascent_moves": plan.ascent_moves,
            "converged": plan.termination == Termination::Converged,
            "termination": plan.termination.name(),
            "pinned": plan.pinned.iter().map(|&(f, why)| json!({"finger": hand.fingers[f].name, "by": why.name()})).collect::<Vec<_>>(),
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
        "trajectory": "trajectory.csv",
        "motion": {
            "duration_s": plan.trajectory.samples.last().map_or(0.0, |s| s.t),
            "closing_start_s": plan.trajectory.closing_start,
            "held_from_s": plan.trajectory.held_from,
            "step_time_s": plan.trajectory.step_time,
            "samples": plan.trajectory.samples.len(),
            "via_points": plan.history.len(),
            "max_ik_residual": plan.trajectory.max_ik_residual,
        },
    })
}

pub fn run(args: Args) -> Result<()> {
    let Some(config) = args.pipeline.config()? else {
        return Ok(());
    };
    let p = &args.pipeline;
    let input = ViewsArgs {
        views: args.views.clone().expect("clap requires VIEWS"),
        use_masks: args.use_masks,
    };
    let t0 = Instant::now();
    let views = input.load()?;
    let hand = p.hand.load()?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let out = p.outputs.out.as_ref().expect("clap requires --out");
    let staged = Staged::new(out)?;
    let planned = Planned {
        name: super::report::object_name(&views),
        hand: &hand,
        planning: &p.planning,
        config: &config,
        outputs: &p.outputs,
        warn: true,
    };
    let (summary, _) = planned.write(&views, staged.path(), (load_ms, t0), &mut |_, _, _, _| {
        Ok(())
    })?;
    staged.commit()?;
    crate::output::status(format_args!("{summary} into {}", out.display()));
    Ok(())
}

/// Adds entries to grasp.json given the plan, its options and its grip forces (when it has any).
pub type MoreEntries<'m> =
    dyn FnMut(&GraspPlan, &GraspOptions, Option<&GripForces>, &mut Value) -> Result<()> + 'm;

/// What `plan` and `run` plan with and write.
pub struct Planned<'a> {
    /// The object's name (the report's heading).
    pub name: String,
    pub hand: &'a Hand,
    pub planning: &'a PlanningArgs,
    pub config: &'a Config,
    pub outputs: &'a OutputArgs,
    /// Print the warnings on stderr (they are in grasp.json either way).
    pub warn: bool,
}

impl Planned<'_> {
    /// Plans on `views` (loaded in `load_ms`, from `t0`) and writes every output into `dir`
    /// (see the module documentation), `more` adding its entries to grasp.json first (given
    /// the plan, its options and its grip forces, when it has any); returns a one-line summary
    /// and grasp.json.
    pub fn write(
        &self,
        views: &Views,
        dir: &Path,
        (load_ms, t0): (f64, Instant),
        more: &mut MoreEntries,
    ) -> Result<(String, Value)> {
        let (hand, outputs) = (self.hand, self.outputs);
        let mut opts = self.planning.options(hand, self.config)?;
        if outputs.dump_stages {
            opts.keep_snapshots = outputs.dump_every as usize;
        } else if outputs.shows_the_membrane() {
            opts.keep_snapshots = super::report::SNAPSHOT_EVERY;
        }
        opts.cancel = Some(crate::output::cancel_flag());
        let t1 = Instant::now();
        let sils = silhouettes(views, views.frames.iter().all(|f| f.mask.is_some()))?;
        let silhouettes_ms = t1.elapsed().as_secs_f64() * 1e3;
        let warnings = genus_warnings(&sils);
        for w in &warnings {
            if self.warn {
                eprintln!("warning: {w}");
            }
        }
        let posed = posed(views, sils);
        let plan = plan_views(views, &posed, hand, &opts)?;
        let t2 = Instant::now();
        let rec = &plan.reconstruction;
        let ply = dir.join("surface.ply");
        write_ply(&rec.surface, &ply)
            .with_context(|| format!("{}: cannot write", ply.display()))?;
        let glb = dir.join("scene.glb");
        std::fs::write(
            &glb,
            pvgrasp::glb::write_glb(&pvgrasp::glb::plan_scene(&plan, hand)),
        )
        .with_context(|| format!("{}: cannot write", glb.display()))?;
        let csv = dir.join("trajectory.csv");
        std::fs::write(&csv, plan.trajectory.to_csv())
            .with_context(|| format!("{}: cannot write", csv.display()))?;
        if outputs.dump_stages {
            dump_stages(&plan, dir)?;
        }
        let grip = plan.grip_forces(&opts.grip);
        let mut grasp = grasp_blocks(&plan, hand, &opts, &grip);
        let mut warnings = warnings;
        if grasp["grip"]["holds"] == json!(false) {
            let w = format!(
                "grip forces: {}",
                grasp["grip"]["error"].as_str().unwrap_or("")
            );
            if self.warn {
                eprintln!("warning: {w}");
            }
            warnings.push(w);
        }
        let t = &plan.times;
        let mut timing = stage_times(t);
        timing["load"] = json!(load_ms);
        timing["silhouettes"] = json!(silhouettes_ms);
        timing["write"] = json!(t2.elapsed().as_secs_f64() * 1e3);
        timing["total"] = json!(t0.elapsed().as_secs_f64() * 1e3);
        grasp["timing_ms"] = timing;
        if plan.mode == Mode::Parallel {
            grasp["parallel"] = json!({
                "wall_ms": t.wall,
                "stages_sum_ms": t.sum(),
                "ratio": t.wall / t.sum().max(1e-9),
                "rule": format!(
                    "one planner step per published membrane snapshot; buffer of {}",
                    opts.buffer_size()
                ),
            });
        }
        grasp["warnings"] = json!(warnings);
        more(&plan, &opts, grip.as_ref().ok(), &mut grasp)?;
        write_json(&dir.join("grasp.json"), &grasp)?;
        if outputs.report {
            super::report::write(
                dir,
                self.name.clone(),
                &plan,
                hand,
                &opts,
                (views, &posed),
                grip.as_ref().ok(),
                &grasp,
            )?;
        }
        #[cfg(feature = "rerun")]
        if let Some(path) = &outputs.rerun {
            super::rerun_log::write(path, &plan, grip.as_ref().ok())?;
        }
        let summary = format!(
        "reconstructed {} points in {} steps; {} fingers planned in {} steps ({}), {:.1} s of motion,",
        rec.membrane.len(),
        rec.outcome.steps,
        plan.hand_preshape.fingers.len(),
        plan.iterations,
        plan.termination.name(),
        plan.trajectory.samples.last().map_or(0.0, |s| s.t),
    );
        Ok((summary, grasp))
    }
}

/// grasp.json's `timing_ms` entries of the pipeline's stages (ms; `Planned::write` adds
/// `load`, `silhouettes`, `write` and `total`).
pub fn stage_times(t: &pvgrasp::grasp::StageTimes) -> Value {
    json!({
        "preshape": t.preshape,
        "visual_hull": t.hull,
        "membrane": t.membrane,
        "reconstruction": t.hull + t.membrane,
        "hand_preshape": t.hand_preshape,
        "planning": t.planning,
        "trajectory": t.trajectory,
        "pipeline_wall": t.wall,
    })
}

/// Warnings for silhouettes with holes: the object is likely not genus 0.
fn genus_warnings(sils: &[Silhouette]) -> Vec<String> {
    // the views on every core (rayon)
    let holed: Vec<String> = sils
        .par_iter()
        .enumerate()
        .filter(|(_, s)| s.holes(0.005) > 0)
        .map(|(k, _)| k.to_string())
        .collect();
    if holed.is_empty() {
        return Vec::new();
    }
    vec![format!(
        "the silhouettes of views {} have holes: the object is likely not genus 0 (a handle or \
         a hole through it), which the membrane cannot follow; the grasp is planned on its \
         wrapped surface",
        holed.join(", ")
    )]
}

/// `stages/`: preshape.json, membrane_NNNNN.ply, grasps.json.
fn dump_stages(plan: &GraspPlan, dir: &Path) -> Result<()> {
    let stages = dir.join("stages");
    std::fs::create_dir_all(&stages)
        .with_context(|| format!("{}: cannot create", stages.display()))?;
    let v = |p: &pvgrasp::Vec3| json!([p.x, p.y, p.z]);
    let e = &plan.reconstruction.preshape.ellipsoid;
    let hp = &plan.hand_preshape;
    let axes: Vec<Value> = (0..3).map(|k| v(&e.axes.column(k).into_owned())).collect();
    write_json(
        &stages.join("preshape.json"),
        &json!({
            "ellipsoid": {"centre": v(&e.centre), "axes": axes, "semi_axes": v(&e.semi_axes)},
            "hand": {"fingers": hp.fingers, "approach": v(&hp.approach),
                     "palm_position": v(&hp.palm.translation.vector),
                     "contacts": hp.contacts.iter().map(v).collect::<Vec<_>>()},
        }),
    )?;
    for s in &plan.snapshots {
        let path = stages.join(format!("membrane_{:05}.ply", s.step));
        write_ply(&s.mesh(), &path).with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let grasps: Vec<Value> = plan
        .history
        .iter()
        .map(|g| {
            json!({"iteration": g.iteration, "membrane_step": g.membrane_step,
                   "contacts": g.contacts.iter().map(v).collect::<Vec<_>>(),
                   "max_tangential_force": g.max_tangential})
        })
        .collect();
    write_json(&stages.join("grasps.json"), &json!(grasps))
}

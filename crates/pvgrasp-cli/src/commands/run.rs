//! `pvgrasp run MESH --out DIR`: render the mesh's views with the acquisition procedure (§III)
//! into DIR/views, then plan on them as `plan` does (DIR/grasp.json, surface.ply,
//! trajectory.csv); with `--simulate`, execute the grasp on the mesh in rapier3d
//! (pvgrasp-sim) and add grasp.json's `simulation` block. Everything appears at once or not at
//! all.

use super::config::Config;
use super::mesh_argument;
use super::plan::{PipelineArgs, Planned};
use super::render::CaptureArgs;
use crate::output::Staged;
use anyhow::{Context, Result};
use pvgrasp::capture::{capture, Capture, CaptureOptions};
use pvgrasp::grasp::{GraspOptions, GraspPlan};
use pvgrasp::grip::GripForces;
use pvgrasp::hand::Hand;
use pvgrasp::mesh::Mesh;
use pvgrasp::views::{self, LoadOptions};
use pvgrasp_sim::{simulate_plan, SimOptions};
use serde_json::{json, Value};
use std::path::Path;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Mesh file (OBJ, STL or PLY, metres, +z up, resting on z = 0) or `builtin:NAME`.
    #[arg(required_unless_present = "print_config")]
    pub mesh: Option<String>,
    /// Plan on the rendered masks instead of segmenting the rendered images.
    #[arg(long)]
    pub use_masks: bool,
    #[command(flatten)]
    pub object: ObjectArgs,
}

/// The options of `run` and `eval` past their input: simulation, capture, pipeline.
#[derive(clap::Args)]
pub struct ObjectArgs {
    #[command(flatten)]
    pub simulation: SimArgs,
    #[command(flatten)]
    pub capture: CaptureArgs,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
}

/// The simulation's options (the object's mass and μ are `[grip]`'s).
#[derive(clap::Args, Clone, Debug)]
pub struct SimArgs {
    /// Execute the grasp on the mesh in rapier3d: close, lift 10 cm, shake (grasp.json
    /// `simulation`).
    #[arg(long)]
    pub simulate: bool,
    /// Simulate the finger links as well as the fingertips (kinematic capsules).
    #[arg(long)]
    pub whole_hand: bool,
    /// Press every finger with this normal force (N) instead of the grip-force optimisation's
    /// set-points.
    #[arg(long, value_parser = super::options::positive)]
    pub grip_force: Option<f64>,
    /// Once the fingers touch, recompute the set-points for the contacts they touch on the true
    /// surface and press again (never below the plan's).
    #[arg(long)]
    pub regrip: bool,
    /// K_t (N/m): each fingertip's spring across its pressing direction, a fingertip pad's
    /// compliance (0: rigid) [default: 1000]
    #[arg(long, value_parser = super::options::non_negative)]
    pub fingertip_stiffness: Option<f64>,
    /// The natural frequency (Hz) of the simulated contacts' constraint springs (rapier's
    /// default 30 lets fingertips sink millimetres into the object) [default: 240]
    #[arg(long, value_parser = super::options::positive)]
    pub contact_frequency: Option<f64>,
}

impl SimArgs {
    /// Simulates `plan` on `mesh`, pressing with the set-points of `grip` (its grip forces,
    /// when it has any), and returns grasp.json's `simulation` block.
    pub fn simulate(
        &self,
        mesh: &Mesh,
        plan: &GraspPlan,
        hand: &Hand,
        opts: &GraspOptions,
        grip: Option<&GripForces>,
    ) -> Result<Value> {
        let n = plan.grasp.contacts.len();
        let (set_points, source) = match (self.grip_force, grip) {
            (Some(f), _) => (vec![f; n], "fixed"),
            (None, Some(g)) => (g.set_points.clone(), "grip"),
            // a grasp that cannot hold the weight is still executed, every finger pressing
            // with the grip's floor
            (None, None) => (vec![opts.grip.min_normal; n], "fallback"),
        };
        let sim = SimOptions {
            mass: opts.grip.mass,
            mu: opts.grip.mu,
            whole_hand: self.whole_hand,
            regrip: self.regrip,
            tangential_stiffness: self
                .fingertip_stiffness
                .unwrap_or(SimOptions::default().tangential_stiffness),
            contact_frequency: self
                .contact_frequency
                .unwrap_or(SimOptions::default().contact_frequency),
            ..SimOptions::default()
        };
        let o = simulate_plan(mesh, plan, hand, &set_points, &sim)?;
        Ok(json!({
            "success": o.success, "phase": o.phase.name(), "drift_m": o.drift_m,
            "rotation_deg": o.rotation_deg, "peak_force_n": o.peak_force_n, "engine": "rapier3d",
            "set_points_n": o.set_points, "set_points_from": if o.set_points != set_points { "regrip" } else { source },
            "squeeze_forces_n": o.squeeze_forces,
            "friction_use": o.friction_use, "whole_hand": self.whole_hand,
            "steps": o.steps, "simulated_s": o.time_s, "mass_kg": sim.mass, "mu": sim.mu,
            "fingertip_stiffness_n_per_m": sim.tangential_stiffness,
            "contact_frequency_hz": sim.contact_frequency,
            "normal_error_deg": o.normal_error_deg,
            "failure": o.failure.as_ref().map(|f| json!({
                "time_s": f.time_s, "forces_n": f.forces, "friction_use": f.friction_use,
                "turn_axis": f.axis().as_slice(), "turn_deg": f.turn_deg(), "pivot": f.pivot(),
                "lost_contact": f.lost_contact(), "sliding": f.sliding(),
                "misjudged_normals": f.misjudged_normals(), "cause": f.cause(),
            })),
        }))
    }
}

/// One mesh rendered, planned (and simulated) into `dir`.
pub struct ObjectRun<'a> {
    pub mesh: &'a Mesh,
    pub capture: &'a CaptureOptions,
    pub use_masks: bool,
    pub planned: Planned<'a>,
    pub simulation: Option<&'a SimArgs>,
}

impl ObjectRun<'_> {
    /// Renders the views into `dir`/views, plans into `dir` and, if asked, simulates; `also`
    /// adds more to grasp.json. Returns the summary line and grasp.json.
    pub fn run(
        &self,
        dir: &Path,
        also: &mut dyn FnMut(&GraspPlan, &mut Value),
    ) -> Result<(String, Value)> {
        let cap = capture(self.mesh, self.capture).context("acquisition failed")?;
        self.run_on(&cap, dir, also)
    }

    /// As [`ObjectRun::run`], on views already rendered: `cap`, of this mesh with these
    /// capture options.
    pub fn run_on(
        &self,
        cap: &Capture,
        dir: &Path,
        also: &mut dyn FnMut(&GraspPlan, &mut Value),
    ) -> Result<(String, Value)> {
        let views_dir = dir.join("views");
        cap.write(&views_dir)
            .with_context(|| format!("{}: cannot write the views", views_dir.display()))?;
        let t0 = Instant::now();
        let views = views::load(
            &views_dir.join("transforms.json"),
            LoadOptions {
                masks: self.use_masks,
                masks_only: self.use_masks,
            },
        )?;
        let load_ms = t0.elapsed().as_secs_f64() * 1e3;
        let hand = self.planned.hand;
        self.planned.write(
            &views,
            dir,
            (load_ms, t0),
            &mut |plan, opts, grip, grasp| {
                if let Some(sim) = self.simulation.filter(|s| s.simulate) {
                    grasp["simulation"] = sim.simulate(self.mesh, plan, hand, opts, grip)?;
                }
                also(plan, grasp);
                Ok(())
            },
        )
    }
}

impl ObjectArgs {
    /// The effective configuration (`PipelineArgs::config`; `None` after `--print-config`) and
    /// the capture's options, its stations from the configuration unless given.
    pub fn config(&self) -> Result<Option<(Config, CaptureOptions)>> {
        let Some(config) = self.pipeline.config()? else {
            return Ok(None);
        };
        let mut capture = self.capture.clone();
        capture.stations = capture.stations.or(Some(config.stations.clone()));
        let opts = capture.options()?;
        Ok(Some((config, opts)))
    }
}

pub fn run(args: Args) -> Result<()> {
    let Some((config, opts)) = args.object.config()? else {
        return Ok(());
    };
    let ObjectArgs {
        simulation,
        pipeline: p,
        ..
    } = &args.object;
    let mesh_arg = args.mesh.as_deref().expect("clap requires MESH");
    let (name, mesh) = mesh_argument(mesh_arg)?;
    let hand = p.hand.load()?;
    let out = p.outputs.out.as_ref().expect("clap requires --out");
    let staged = Staged::new(out)?;
    let object = ObjectRun {
        mesh: &mesh,
        capture: &opts,
        use_masks: args.use_masks,
        planned: Planned {
            name: name.clone(),
            hand: &hand,
            planning: &p.planning,
            config: &config,
            outputs: &p.outputs,
            warn: true,
        },
        simulation: Some(simulation),
    };
    let (summary, grasp) = object
        .run(staged.path(), &mut |_, _| {})
        .with_context(|| mesh_arg.to_string())?;
    staged.commit()?;
    let simulated = match grasp.get("simulation") {
        Some(s) => {
            let phase = s["phase"].as_str().unwrap_or("?");
            match s["failure"]["cause"].as_str() {
                Some(why) => format!(" simulated: {phase} ({why})"),
                None => format!(" simulated: {phase}"),
            }
        }
        None => String::new(),
    };
    crate::output::status(format_args!(
        "{name}: {summary}{simulated} into {}",
        out.display()
    ));
    Ok(())
}

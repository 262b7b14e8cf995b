//! `pvgrasp plan VIEWS --out DIR`: reconstruct the object from posed views.
//!
//! This version runs the reconstruction (§III-B, §IV) and writes `surface.ply` and the
//! `object`, `reconstruction` and `timing_ms` blocks of `grasp.json`; the hand, the planner and
//! the trajectory blocks follow with those stages.

use super::segment::{silhouettes, ViewsArgs};
use super::write_json;
use crate::output::Staged;
use anyhow::{Context, Result};
use pvgrasp::membrane::Integrator;
use pvgrasp::mesh::write_ply;
use pvgrasp::reconstruction::{reconstruct, Reconstruction, ReconstructionOptions};
use pvgrasp::silhouette::Silhouette;
use pvgrasp::views::Views;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// How the membrane evolves (§IV).
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum MembraneIntegrator {
    /// Projected over-relaxation to the membrane's equilibrium (default; tens of sweeps).
    Relaxation,
    /// The paper's explicit Euler with the decaying repulsion (thousands of steps).
    Euler,
}

/// The reconstruction's options.
#[derive(clap::Args, Clone, Debug)]
pub struct ReconstructionArgs {
    /// How the membrane evolves.
    #[arg(long, value_enum, default_value = "relaxation")]
    pub membrane: MembraneIntegrator,
    /// Beyond the paper: pull the membrane into the concavities of the visual hull with this
    /// force (N, e.g. 0.01; relaxation only). 0 is the paper's membrane.
    #[arg(long, default_value_t = 0.0, value_parser = non_negative)]
    pub attraction: f64,
}

fn non_negative(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("{s:?} is not a finite number ≥ 0")),
    }
}

impl ReconstructionArgs {
    pub fn options(&self) -> ReconstructionOptions {
        let mut opts = ReconstructionOptions::default();
        opts.membrane.integrator = match self.membrane {
            MembraneIntegrator::Relaxation => Integrator::Relaxation,
            MembraneIntegrator::Euler => Integrator::Euler,
        };
        opts.membrane.attraction = self.attraction;
        opts
    }
}

#[derive(clap::Args)]
pub struct Args {
    #[command(flatten)]
    pub input: ViewsArgs,
    #[command(flatten)]
    pub reconstruction: ReconstructionArgs,
    /// Output folder: grasp.json, surface.ply.
    #[arg(long)]
    pub out: PathBuf,
}

/// Reconstructs the object of `views` from their silhouettes `sils` (frame order).
pub fn reconstruct_views(
    views: &Views,
    sils: Vec<Silhouette>,
    opts: &ReconstructionOptions,
) -> Result<Reconstruction> {
    let posed: Vec<_> = views
        .frames
        .iter()
        .map(|f| f.spec.camera)
        .zip(sils)
        .collect();
    reconstruct(&posed, views.table_plane, opts, |_| {})
        .with_context(|| format!("{}: preshaping failed", views.source.display()))
}

pub fn run(args: Args) -> Result<()> {
    let t0 = Instant::now();
    let views = args.input.load()?;
    let t1 = Instant::now();
    let sils = silhouettes(&views, args.input.use_masks)?;
    let t2 = Instant::now();
    let opts = args.reconstruction.options();
    let rec = reconstruct_views(&views, sils, &opts)?;
    let staged = Staged::new(&args.out)?;
    let ply = staged.path().join("surface.ply");
    write_ply(&rec.surface, &ply).with_context(|| format!("{}: cannot write", ply.display()))?;
    let c = rec.center_of_mass;
    let ms = |d: std::time::Duration| d.as_secs_f64() * 1e3;
    let [pre_ms, hull_ms, membrane_ms] = rec.timing_ms;
    let grasp = json!({
        "version": 1,
        "object": {"center_of_mass": [c.x, c.y, c.z], "max_radius": rec.max_radius, "volume": rec.volume},
        "reconstruction": {
            "points": rec.membrane.len(),
            "iterations": rec.outcome.steps,
            "converged": rec.outcome.converged,
            "surface": "surface.ply",
            "integrator": match opts.membrane.integrator {
                Integrator::Relaxation => "relaxation",
                Integrator::Euler => "euler",
            },
            "attraction": opts.membrane.attraction,
        },
        "timing_ms": {
            "load": ms(t1 - t0),
            "silhouettes": ms(t2 - t1),
            "preshape": pre_ms,
            "visual_hull": hull_ms,
            "reconstruction": membrane_ms,
            "total": ms(t0.elapsed()),
        },
    });
    write_json(&staged.path().join("grasp.json"), &grasp)?;
    staged.commit()?;
    crate::output::status(format_args!(
        "reconstructed {} points in {} steps ({}converged) into {}",
        rec.membrane.len(),
        rec.outcome.steps,
        if rec.outcome.converged { "" } else { "not " },
        args.out.display()
    ));
    Ok(())
}

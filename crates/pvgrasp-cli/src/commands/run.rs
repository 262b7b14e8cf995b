//! `pvgrasp run MESH --out DIR`: render the mesh's views with the acquisition procedure (§III)
//! into DIR/views, then plan on them as `plan` does (DIR/grasp.json, surface.ply,
//! trajectory.csv). Everything appears at once or not at all.

use super::mesh_argument;
use super::plan::{PipelineArgs, Planned};
use super::render::CaptureArgs;
use crate::output::Staged;
use anyhow::{Context, Result};
use pvgrasp::capture::capture;
use pvgrasp::views::{self, LoadOptions};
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
    pub capture: CaptureArgs,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
}

pub fn run(args: Args) -> Result<()> {
    let Some(config) = args.pipeline.config()? else {
        return Ok(());
    };
    let p = &args.pipeline;
    let mesh_arg = args.mesh.as_deref().expect("clap requires MESH");
    let mut capture_args = args.capture.clone();
    capture_args.stations = capture_args.stations.or(Some(config.stations.clone()));
    let opts = capture_args.options()?;
    let (name, mesh) = mesh_argument(mesh_arg)?;
    let hand = p.hand.load()?;
    let out = p.outputs.out.as_ref().expect("clap requires --out");
    let staged = Staged::new(out)?;
    let cap = capture(&mesh, &opts).with_context(|| format!("{mesh_arg}: acquisition failed"))?;
    let views_dir = staged.path().join("views");
    cap.write(&views_dir)
        .with_context(|| format!("{}: cannot write the views", views_dir.display()))?;
    let t0 = Instant::now();
    let views = views::load(
        &views_dir.join("transforms.json"),
        LoadOptions {
            masks: args.use_masks,
            masks_only: args.use_masks,
        },
    )?;
    let load_ms = t0.elapsed().as_secs_f64() * 1e3;
    let planned = Planned {
        hand: &hand,
        planning: &p.planning,
        config: &config,
        outputs: &p.outputs,
    };
    let summary = planned
        .write(&views, staged.path(), load_ms, t0)
        .with_context(|| name.clone())?;
    staged.commit()?;
    crate::output::status(format_args!("{name}: {summary} into {}", out.display()));
    Ok(())
}

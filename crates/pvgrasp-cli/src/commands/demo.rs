//! `pvgrasp demo`: the paper's experiments on the built-in objects, as far as pvgrasp goes.
//!
//! This version covers the first stage of the pipeline (§III): for the teddy bear and the
//! little bottle it runs the acquisition procedure on rendered views, writes them, segments the
//! silhouettes from the images alone and compares them with the exact masks.

use super::render::CaptureArgs;
use super::segment::{silhouettes, write_silhouettes};
use crate::output::Staged;
use anyhow::{Context, Result};
use clap::Parser;
use pvgrasp::capture::capture;
use pvgrasp::mesh::builtin;
use pvgrasp::silhouette::iou;
use pvgrasp::views::{self, LoadOptions};
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// Output folder (one sub-folder per object).
    #[arg(long, default_value = "pvgrasp-demo")]
    pub out: PathBuf,
}

#[derive(Parser)]
struct Defaults {
    #[command(flatten)]
    capture: CaptureArgs,
}

pub fn run(args: Args) -> Result<()> {
    let opts = Defaults::parse_from(["demo"]).capture.options()?;
    let staged = Staged::new(&args.out)?;
    println!("pvgrasp demo: the acquisition and silhouette stage (§III) on the paper's objects");
    println!(
        "{} views of {}x{} px, stations {}",
        opts.layout.stations().len(),
        opts.size.0,
        opts.size.1,
        opts.layout
    );
    println!();
    println!("| object | P (m)                    | r (m) | render (s) | segment (ms) | IoU min | IoU mean |");
    println!("|--------|--------------------------|-------|------------|--------------|---------|----------|");
    for name in ["teddy", "bottle"] {
        let mesh = builtin::by_name(name).expect("built-in");
        let dir = staged.path().join(name);
        let t0 = Instant::now();
        let cap = capture(&mesh, &opts).with_context(|| format!("{name}: acquisition failed"))?;
        let render_s = t0.elapsed().as_secs_f64();
        cap.write(&dir.join("views"))
            .with_context(|| format!("{name}: cannot write views"))?;
        let views = views::load(&dir.join("views"), LoadOptions { masks: true })?;
        let t1 = Instant::now();
        let sils = silhouettes(&views, false)?;
        let seg_ms = t1.elapsed().as_secs_f64() * 1e3;
        write_silhouettes(&dir.join("silhouettes"), &sils)?;
        let ious: Vec<f64> = sils
            .iter()
            .zip(&views.frames)
            .map(|(s, f)| iou(&s.mask, f.mask.as_ref().expect("loaded")))
            .collect();
        let min = ious.iter().cloned().fold(1.0, f64::min);
        let mean = ious.iter().sum::<f64>() / ious.len() as f64;
        let p = cap.acquisition.centre;
        println!(
            "| {name:<6} | [{:.4}, {:.4}, {:.4}] | {:.3} | {render_s:>10.2} | {seg_ms:>12.0} | {min:.4}  | {mean:.4}   |",
            p.x, p.y, p.z, cap.acquisition.radius
        );
    }
    staged.commit()?;
    println!();
    println!("Wrote views (transforms.json, images/, masks/) and segmented silhouettes (masks/, boxes.json)");
    println!("for each object under {}.", args.out.display());
    println!(
        "Not yet implemented in this version: reconstruction (§IV), hand and grasp planning (§V),"
    );
    println!("trajectories (§VI) and the comparison of §VII-C; the demo grows with them.");
    Ok(())
}

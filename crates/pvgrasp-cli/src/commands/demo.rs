//! `pvgrasp demo`: the paper's experiments on the built-in objects, as far as pvgrasp goes.
//!
//! This version covers the first two stages of the pipeline (§III, §IV): for the teddy bear and
//! the little bottle it runs the acquisition procedure on rendered views, writes them, segments
//! the silhouettes from the images alone (comparing them with the exact masks) and reconstructs
//! the surface with the membrane (comparing its volume with the true mesh's).

use super::plan::{grasp_blocks, plan_views};
use super::render::CaptureArgs;
use super::segment::{silhouettes, write_silhouettes};
use super::write_json;
use crate::output::Staged;
use anyhow::{Context, Result};
use clap::Parser;
use pvgrasp::capture::capture;
use pvgrasp::grasp::GraspOptions;
use pvgrasp::hand::Hand;
use pvgrasp::mesh::{builtin, measure, write_ply};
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
    println!("pvgrasp demo: acquisition, silhouettes (§III), reconstruction (§IV) and the local grasp (§V)");
    println!(
        "on the paper's objects: three fingers on the teddy bear, four on the bottle, k_cm = 1"
    );
    println!(
        "{} views of {}x{} px, stations {}",
        opts.layout.stations().len(),
        opts.size.0,
        opts.size.1,
        opts.layout
    );
    println!();
    println!("| object | P (m) | r (m) | render (s) | segment (ms) | IoU min | IoU mean | membrane steps | volume / true | fingers | planner steps | angles (°) | plane to c_m (mm) | reconstruction + planning (ms) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|");
    let hand = Hand::builtin();
    for (name, fingers) in [("teddy", 3), ("bottle", 4)] {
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
        let t2 = Instant::now();
        let grasp_opts = GraspOptions::with_fingers(fingers);
        let plan = plan_views(&views, sils, &hand, &grasp_opts)
            .with_context(|| format!("{name}: reconstruction and planning"))?;
        let rec_ms = t2.elapsed().as_secs_f64() * 1e3;
        let rec = &plan.reconstruction;
        write_ply(&rec.surface, &dir.join("surface.ply"))
            .with_context(|| format!("{name}: cannot write surface.ply"))?;
        write_json(
            &dir.join("grasp.json"),
            &grasp_blocks(&plan, &hand, &grasp_opts),
        )?;
        let g = &plan.grasp;
        let angles: Vec<String> = g
            .forces
            .iter()
            .map(|f| format!("{:.1}", f.angle.to_degrees()))
            .collect();
        let off = (g.center_of_mass - g.plane.centroid)
            .dot(&g.plane.normal)
            .abs();
        let (true_volume, _) = measure::volume_centroid(&mesh, 400);
        let p = cap.acquisition.centre;
        println!(
            "| {name} | [{:.4}, {:.4}, {:.4}] | {:.3} | {render_s:.2} | {seg_ms:.0} | {min:.4} | {mean:.4} | {} | {:.3} | {fingers} | {} ({}) | {} | {:.1} | {rec_ms:.0} |",
            p.x,
            p.y,
            p.z,
            cap.acquisition.radius,
            rec.outcome.steps,
            rec.volume / true_volume,
            plan.iterations,
            plan.termination.name(),
            angles.join(" / "),
            off * 1e3,
        );
    }
    staged.commit()?;
    println!();
    println!(
        "Wrote the views (transforms.json, images/, masks/), the segmented silhouettes (masks/,"
    );
    println!(
        "boxes.json), the reconstructed surface (surface.ply) and the grasp (grasp.json) of each"
    );
    println!("object under {}.", args.out.display());
    println!("Volume / true > 1: the membrane wraps the visual hull, which bridges concavities.");
    println!(
        "Not yet implemented: the parallel pipeline and trajectories (§VI), grasp quality and"
    );
    println!("the comparison of §VII-C; the demo grows with them.");
    Ok(())
}

//! `pvgrasp demo`: the paper's experiments on the built-in objects (§VII-B).
//!
//! For the teddy bear (three fingers) and the little bottle (four): the acquisition procedure
//! on rendered views, the silhouettes segmented from the images alone (against the exact
//! masks), then, with k_cm = 1 and k_cm = 0, the reconstruction and the grasp in parallel mode
//! and in serial mode, with their timings; each case's grasp.json, surface.ply and
//! trajectory.csv (and with `--report` its report.html) under the output folder; then Table I (§VII-C) for each object, also written
//! as its compare.json and compare.md.

use super::compare::{compare_json, markdown, TimingArgs};
use super::plan::{grasp_blocks, plan_views, posed, stage_times};
use super::render::CaptureArgs;
use super::segment::{silhouettes, write_silhouettes};
use super::write_json;
use crate::output::Staged;
use anyhow::{Context, Result};
use clap::Parser;
use pvgrasp::capture::capture;
use pvgrasp::global::compare::{table_one, LOCAL_PAIR_RING};
use pvgrasp::global::GlobalOptions;
use pvgrasp::grasp::{GraspOptions, Mode};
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
    /// Also write each case's report.html (Figs. 10 and 11, plots, quality, timings).
    #[arg(long)]
    pub report: bool,
    #[command(flatten)]
    pub timing: TimingArgs,
}

#[derive(Parser)]
struct Defaults {
    #[command(flatten)]
    capture: CaptureArgs,
}

pub fn run(args: Args) -> Result<()> {
    let opts = Defaults::parse_from(["demo"]).capture.options()?;
    let staged = Staged::new(&args.out)?;
    println!("pvgrasp demo: the paper's experiments (§VII-B) on its objects, three fingers on the");
    println!("teddy bear and four on the little bottle, k_cm = 1 and 0, parallel and serial");
    println!(
        "{} views of {}x{} px, stations {}",
        opts.layout.stations().len(),
        opts.size.0,
        opts.size.1,
        opts.layout
    );
    println!();
    let hand = Hand::builtin();
    let mut views_rows = Vec::new();
    let mut grasp_rows = Vec::new();
    let mut tables = Vec::new();
    // with --report: each case's report (path under the output folder) and title
    let mut reports = Vec::new();
    for (name, fingers) in [("teddy", 3), ("bottle", 4)] {
        let mesh = builtin::by_name(name).expect("built-in");
        let dir = staged.path().join(name);
        let t0 = Instant::now();
        let cap = capture(&mesh, &opts).with_context(|| format!("{name}: acquisition failed"))?;
        let render_s = t0.elapsed().as_secs_f64();
        cap.write(&dir.join("views"))
            .with_context(|| format!("{name}: cannot write views"))?;
        let views = views::load(
            &dir.join("views"),
            LoadOptions {
                masks: true,
                masks_only: false,
            },
        )?;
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
        let posed = posed(&views, sils);
        let (true_volume, _) = measure::volume_centroid(&mesh, 400);
        let p = cap.acquisition.centre;
        let mut volume = 0.0;
        let mut steps = 0;
        for k_cm in [1.0, 0.0] {
            let mut grasp_opts = GraspOptions::with_fingers(fingers);
            grasp_opts.planner.gains.k_cm = k_cm;
            let serial = plan_views(
                &views,
                &posed,
                &hand,
                &GraspOptions {
                    mode: Mode::Serial,
                    ..grasp_opts.clone()
                },
            )
            .with_context(|| format!("{name}: serial planning"))?;
            // the report's snapshots for the parallel plan only: the serial one is timed
            if args.report {
                grasp_opts.keep_snapshots = super::report::SNAPSHOT_EVERY;
            }
            let plan = plan_views(&views, &posed, &hand, &grasp_opts)
                .with_context(|| format!("{name}: reconstruction and planning"))?;
            let case = dir.join(format!("k_cm-{k_cm}"));
            std::fs::create_dir_all(&case)
                .with_context(|| format!("{}: cannot create", case.display()))?;
            let rec = &plan.reconstruction;
            (volume, steps) = (rec.volume, rec.outcome.steps);
            write_ply(&rec.surface, &case.join("surface.ply"))
                .with_context(|| format!("{name}: cannot write surface.ply"))?;
            let grip = plan.grip_forces(&grasp_opts.grip);
            let mut grasp = grasp_blocks(&plan, &hand, &grasp_opts, &grip);
            grasp["timing_ms"] = stage_times(&plan.times);
            grasp["timing_ms"]["silhouettes"] = seg_ms.into();
            grasp["warnings"] = serde_json::json!([]);
            write_json(&case.join("grasp.json"), &grasp)?;
            if args.report {
                let title = format!("{name}, {fingers} fingers, k_cm = {k_cm}");
                reports.push((format!("{name}/k_cm-{k_cm}/report.html"), title.clone()));
                super::report::write(
                    &case,
                    title,
                    &plan,
                    &hand,
                    &grasp_opts,
                    (&views, &posed),
                    grip.as_ref().ok(),
                    &grasp,
                )?;
            }
            std::fs::write(case.join("trajectory.csv"), plan.trajectory.to_csv())
                .with_context(|| format!("{name}: cannot write trajectory.csv"))?;
            let g = &plan.grasp;
            let angles: Vec<String> = g
                .forces
                .iter()
                .map(|f| format!("{:.1}", f.angle.to_degrees()))
                .collect();
            let off = g.plane_to_center_of_mass();
            let area = g.polygon_area();
            let t = &plan.times;
            grasp_rows.push(format!(
                "| {name} | {fingers} | {k_cm} | {} ({}) | {} | {:.1} | {:.2} | {:.1} | {:.1} | {:.2} | {:.1} | {:.1} |",
                plan.iterations,
                plan.termination.name(),
                angles.join(" / "),
                off * 1e3,
                area * 1e4,
                t.wall,
                t.sum(),
                t.wall / t.sum().max(1e-9),
                serial.times.wall,
                plan.trajectory.samples.last().map_or(0.0, |s| s.t),
            ));
        }
        // Table I (§VII-C): the local parallel grasp against the global serial optimum
        let mut local = GraspOptions::with_fingers(fingers);
        local.planner.ascent.pair_ring = LOCAL_PAIR_RING;
        let table = table_one(
            &posed,
            views.table_plane,
            &hand,
            &local,
            &[1.0, 0.0],
            &GlobalOptions::default(),
            args.timing.runs(),
        )
        .map_err(|e| anyhow::anyhow!("{name}: the comparison: {e}"))?;
        write_json(&dir.join("compare.json"), &compare_json(name, &table))?;
        let md = markdown(name, &table);
        std::fs::write(dir.join("compare.md"), &md)
            .with_context(|| format!("{name}: cannot write compare.md"))?;
        tables.push(md);
        views_rows.push(format!(
            "| {name} | [{:.4}, {:.4}, {:.4}] | {:.3} | {render_s:.2} | {seg_ms:.0} | {min:.4} | {mean:.4} | {steps} | {:.3} |",
            p.x,
            p.y,
            p.z,
            cap.acquisition.radius,
            volume / true_volume,
        ));
    }
    if args.report {
        super::report::write_index(
            staged.path(),
            "pvgrasp demo: the paper's experiments (§VII-B)",
            &reports,
        )?;
    }
    staged.commit()?;
    println!("| object | P (m) | r (m) | render (s) | segment (ms) | IoU min | IoU mean | membrane steps | volume / true |");
    println!("|---|---|---|---|---|---|---|---|---|");
    println!("{}", views_rows.join("\n"));
    println!();
    println!("| object | fingers | k_cm | planner steps | angles (°) | plane to c_m (mm) | area (cm²) | parallel wall (ms) | stages' sum (ms) | wall / sum | serial wall (ms) | motion (s) |");
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    println!("{}", grasp_rows.join("\n"));
    println!();
    for t in &tables {
        println!("{t}");
    }
    println!("Wrote each object's views, segmented silhouettes, and per k_cm its surface.ply,");
    println!(
        "grasp.json and trajectory.csv under {}.",
        args.out.display()
    );
    println!("Volume / true > 1: the membrane wraps the visual hull, which bridges concavities.");
    println!("Parallel wall: from the silhouettes to the trajectory, with the stages overlapping;");
    println!("stages' sum: the same stages' own times one after another.");
    println!("Table I: Q1-Q3 (INTERFACE.md) at the local parallel grasp and at the global serial");
    println!("optimum of each on the same surface and hand; d_M the largest distance from a local");
    println!(
        "contact to the nearest global one; local (ms) the whole parallel plan, global (ms) the"
    );
    println!("serial reconstruction, the search and the trajectory to its grasp (compare.json");
    println!("says what was searched, and each part's time); near optima, the search's other");
    println!(
        "grasps within {:.0}% of its optimum, which show whether that optimum stands alone.",
        100.0 * pvgrasp::global::NEAR_OPTIMUM
    );
    Ok(())
}

//! `pvgrasp compare VIEWS|MESH --out DIR [--k-cm K] [--fingers N]`: the paper's Table I
//! (§VII-C) for one object — for Q1, Q2 and Q3, the value at the local parallel grasp and at
//! the global serial optimum, d_M, and both methods' wall times, for k_cm = 1 and k_cm = 0 (or
//! the one given). Writes `compare.json` (INTERFACE.md) and `compare.md` (the table), and
//! prints the table.

use super::plan::{posed, PipelineArgs};
use super::render::CaptureArgs;
use super::segment::silhouettes;
use super::{mesh_argument, write_json};
use crate::output::Staged;
use anyhow::{Context, Result};
use pvgrasp::capture::capture;
use pvgrasp::global::compare::{table_one, Table, LOCAL_PAIR_RING};
use pvgrasp::global::{GlobalOptions, NEAR_OPTIMUM};
use pvgrasp::views::{self, LoadOptions};
use serde_json::json;
use std::path::Path;

#[derive(clap::Args)]
pub struct Args {
    /// Posed views (a transforms.json or its folder), or a mesh (OBJ, STL, PLY, or
    /// `builtin:NAME`) whose views are rendered first.
    #[arg(required_unless_present = "print_config")]
    pub input: Option<String>,
    /// With views: use each frame's mask as the silhouette.
    #[arg(long)]
    pub use_masks: bool,
    /// Candidate points of the global search's exhaustive stage.
    #[arg(long, default_value_t = 40)]
    pub candidates: usize,
    /// The local climbs' pair moves, up to this many rings out (0: one contact at a time).
    /// Overrides `[planner.ascent] pair_ring`, which `plan` leaves at 0.
    #[arg(long, default_value_t = LOCAL_PAIR_RING)]
    pub pair_ring: usize,
    #[command(flatten)]
    pub timing: TimingArgs,
    #[command(flatten)]
    pub capture: CaptureArgs,
    #[command(flatten)]
    pub pipeline: PipelineArgs,
}

/// How Table I's times are measured (`compare` and `demo`).
#[derive(clap::Args, Clone, Copy)]
pub struct TimingArgs {
    /// Time each row's local plan and global search (and the serial reconstruction) this
    /// many times and report the medians (the results are the same every run; one run's times
    /// scatter on a busy machine).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=100))]
    pub runs: u32,
}

impl TimingArgs {
    /// The runs each time is the median of.
    pub fn runs(self) -> usize {
        self.runs as usize
    }
}

/// Table I as Markdown.
pub fn markdown(object: &str, table: &Table) -> String {
    let mut out = format!(
        "Table I for {object}: local (parallel) vs global (serial) grasps\n\n\
         Local: {}.\n\n\
         | k_cm | measure | local | global | local/global | d_M (mm) | local (ms) | global (ms) \
         | near optima | their spread (mm) | d_M to the nearest (mm) | climb from the optimum |\n\
         |---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---|\n",
        table.local_method
    );
    for r in &table.rows {
        let outside = if r.local_within_limits { "" } else { "*" };
        let ratio = if r.global > 0.0 {
            format!("{:.0}%{outside}", 100.0 * r.local / r.global)
        } else {
            "-".into()
        };
        let climb = match &r.optimum_climb {
            None => "-".to_string(),
            Some(c) if c.moves == 0 => "stays".into(),
            Some(c) => format!("{} moves: {:.4}, {:.1} mm", c.moves, c.value, c.d_m * 1e3),
        };
        out.push_str(&format!(
            "| {} | {} | {:.4} | {:.4} | {ratio} | {:.1} | {:.0} | {:.0} | {} | {:.1} | {:.1} | {climb} |\n",
            r.k_cm,
            r.measure.name().to_uppercase(),
            r.local,
            r.global,
            r.d_m * 1e3,
            r.local_ms,
            r.global_ms,
            r.near_optima,
            r.optimum_spread * 1e3,
            r.d_m_near * 1e3
        ));
    }
    let (local, global) = table.mean_times();
    let runs = match table.timing_runs {
        0 | 1 => "one run each".to_string(),
        n => format!("each the median of {n} runs"),
    };
    out.push_str(&format!(
        "\nMean wall times: local {local:.1} ms, global {global:.1} ms, {:.1}× ({runs}).\n",
        global / local.max(1e-9)
    ));
    out.push_str(&format!(
        "\nNear optima: the global search's other refined grasps within {:.0}% of its optimum; \
         their spread, the largest d_M from one of them to the optimum; the last column, d_M to \
         the optimum or the nearest of them. Climb from the optimum: the local climb of the \
         row's measure started at the global optimum, with the hand the search fitted there \
         (\"stays\": no move, the optimum is one of the local climb's too, and where d_M is large \
         the local plan's climbs started in another basin).\n",
        100.0 * NEAR_OPTIMUM
    ));
    if table.rows.iter().any(|r| !r.local_within_limits) {
        out.push_str(
            "\n\\* The local grasp lies outside the global search's plane limits: the climb kept \
             the paper's grasp's farther plane (from c_m, or its tilt from the preshape's).\n",
        );
    }
    out
}

/// Points (m) as `[x, y, z]` arrays.
fn xyz(points: &[pvgrasp::Vec3]) -> Vec<[f64; 3]> {
    points.iter().map(|p| [p.x, p.y, p.z]).collect()
}

/// compare.json (INTERFACE.md), each row with its times and both grasps' contacts besides.
pub fn compare_json(object: &str, table: &Table) -> serde_json::Value {
    let (local, global) = table.mean_times();
    let rows: Vec<_> = table
        .rows
        .iter()
        .map(|r| {
            json!({
                "k_cm": r.k_cm, "measure": r.measure.name(), "local": r.local,
                "global": r.global, "d_m_mm": r.d_m * 1e3,
                "near_optima": r.near_optima,
                "optimum_spread_mm": r.optimum_spread * 1e3,
                "d_m_near_mm": r.d_m_near * 1e3,
                "local_ms": r.local_ms, "global_ms": r.global_ms,
                "global_search_ms": r.global_search_ms,
                "global_trajectory_ms": r.global_trajectory_ms,
                "local_contacts": xyz(&r.local_contacts),
                "local_within_limits": r.local_within_limits,
                "global_contacts": xyz(&r.global_contacts),
                "search": r.search,
                "optimum_climb": r.optimum_climb.as_ref().map(|c| json!({
                    "held": c.held, "moves": c.moves, "value": c.value,
                    "d_m_mm": c.d_m * 1e3,
                })),
            })
        })
        .collect();
    json!({
        "object": object,
        "search": table.rows.first().map_or("", |r| r.search.as_str()),
        "local_method": table.local_method,
        "rows": rows,
        "time_ms": {"parallel_local": local, "serial_global": global},
        "timing_runs": table.timing_runs,
    })
}

pub fn run(args: Args) -> Result<()> {
    let Some(config) = args.pipeline.config()? else {
        return Ok(());
    };
    let p = &args.pipeline;
    let input = args.input.as_deref().expect("clap requires the input");
    let hand = p.hand.load()?;
    let mut opts = p.planning.options(&hand, &config)?;
    opts.planner.ascent.pair_ring = args.pair_ring;
    let out = p.outputs.out.as_ref().expect("clap requires --out");
    let path = Path::new(input);
    let (object, posed, table) = if path.is_dir() || input.ends_with(".json") {
        let file = if path.is_dir() {
            path.join("transforms.json")
        } else {
            path.to_path_buf()
        };
        let v = views::load(
            &file,
            LoadOptions {
                masks: args.use_masks,
                masks_only: args.use_masks,
            },
        )?;
        let sils = silhouettes(&v, args.use_masks)?;
        let posed = posed(&v, sils);
        let name = path
            .file_stem()
            .map_or("views".into(), |s| s.to_string_lossy().into_owned());
        (name, posed, v.table_plane)
    } else {
        let (name, mesh) = mesh_argument(input)?;
        let mut capture_args = args.capture.clone();
        capture_args.stations = capture_args.stations.or(Some(config.stations.clone()));
        let cap = capture(&mesh, &capture_args.options()?)
            .with_context(|| format!("{input}: acquisition failed"))?;
        let posed = cap
            .silhouettes()
            .map_err(|e| anyhow::anyhow!("{input}: {e}"))?;
        (name, posed, Some([0.0, 0.0, 1.0, 0.0]))
    };
    let k_cms: Vec<f64> = match p.planning.k_cm {
        Some(k) => vec![k],
        None => vec![1.0, 0.0],
    };
    let global = GlobalOptions {
        candidates: args.candidates,
        ..GlobalOptions::default()
    };
    // one k_cm at a time, so that the progress bar moves
    let bar = crate::output::progress(k_cms.len() as u64, "compare");
    let mut result = Table {
        rows: Vec::new(),
        local_method: String::new(),
        timing_runs: args.timing.runs(),
    };
    for &k in &k_cms {
        let part = table_one(
            &posed,
            table,
            &hand,
            &opts,
            &[k],
            &global,
            args.timing.runs(),
        )
        .map_err(|e| anyhow::anyhow!("{input}: {e}"))?;
        result.rows.extend(part.rows);
        result.local_method = part.local_method;
        bar.inc(1);
    }
    bar.finish_and_clear();
    let staged = Staged::new(out)?;
    write_json(
        &staged.path().join("compare.json"),
        &compare_json(&object, &result),
    )?;
    let md = markdown(&object, &result);
    std::fs::write(staged.path().join("compare.md"), &md)
        .with_context(|| format!("{}: cannot write compare.md", out.display()))?;
    staged.commit()?;
    print!("{md}");
    Ok(())
}

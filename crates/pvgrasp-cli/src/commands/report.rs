//! `--report`: `report.html` beside grasp.json (`pvgrasp::report`), and its figures as files
//! in `figures/` (PNG pictures, SVG plots).

use anyhow::{Context, Result};
use pvgrasp::camera::Camera;
use pvgrasp::grasp::{GraspOptions, GraspPlan};
use pvgrasp::grip::GripForces;
use pvgrasp::hand::Hand;
use pvgrasp::report::{report, ReportInput};
use pvgrasp::silhouette::Silhouette;
use pvgrasp::views::Views;
use serde_json::Value;
use std::path::Path;

/// With `--report`, the membrane snapshot of every this many steps is kept for Fig. 10.
pub const SNAPSHOT_EVERY: usize = 5;

/// grasp.json's `timing_ms` entries the report lists, in pipeline order, with their labels.
const TIMINGS: [(&str, &str); 10] = [
    ("load", "load the views and the hand"),
    ("silhouettes", "silhouettes"),
    ("preshape", "preshape"),
    ("visual_hull", "visual hull"),
    ("membrane", "membrane"),
    ("hand_preshape", "hand preshape"),
    ("planning", "planning"),
    ("trajectory", "trajectories"),
    ("pipeline_wall", "pipeline wall time (stages overlapping)"),
    ("total", "total"),
];

/// A name for the object of `views`: the folder of its transforms.json.
pub fn object_name(views: &Views) -> String {
    views
        .source
        .canonicalize()
        .ok()
        .as_deref()
        .and_then(|p| p.parent())
        .and_then(|d| d.file_name())
        .map_or_else(|| "object".into(), |n| n.to_string_lossy().into_owned())
}

/// Writes `dir`/report.html for `plan` (made with `opts` from `views`, whose cameras and
/// silhouettes `posed` pairs), with the timings and warnings of its `grasp` (grasp.json).
#[allow(clippy::too_many_arguments)]
pub fn write(
    dir: &Path,
    title: String,
    plan: &GraspPlan,
    hand: &Hand,
    opts: &GraspOptions,
    (views, posed): (&Views, &[(Camera, Silhouette)]),
    grip: Option<&GripForces>,
    grasp: &Value,
) -> Result<()> {
    let timings = TIMINGS
        .iter()
        .filter_map(|(key, label)| {
            grasp["timing_ms"][key]
                .as_f64()
                .map(|ms| (label.to_string(), ms))
        })
        .collect();
    let warnings = grasp["warnings"]
        .as_array()
        .map(|w| {
            w.iter()
                .filter_map(|s| s.as_str().map(String::from))
                .collect()
        })
        .unwrap_or_default();
    let input = ReportInput {
        title,
        plan,
        hand,
        options: opts,
        views: views
            .frames
            .iter()
            .map(|f| f.image.as_ref())
            .zip(posed.iter().map(|(_, s)| s))
            .collect(),
        quality: plan.quality(&opts.quality).ok(),
        grip,
        timings,
        warnings,
    };
    let report = report(&input);
    let figures = dir.join("figures");
    std::fs::create_dir_all(&figures)
        .with_context(|| format!("{}: cannot create", figures.display()))?;
    for (name, bytes) in &report.figures {
        let path = figures.join(name);
        std::fs::write(&path, bytes)
            .with_context(|| format!("{}: cannot write", path.display()))?;
    }
    let path = dir.join("report.html");
    std::fs::write(&path, report.html).with_context(|| format!("{}: cannot write", path.display()))
}

/// Writes `dir`/report.html: a page titled `title` linking to each of `reports` (path relative
/// to `dir`, and label).
pub fn write_index(dir: &Path, title: &str, reports: &[(String, String)]) -> Result<()> {
    let esc = pvgrasp::report::escape;
    let items: String = reports
        .iter()
        .map(|(href, label)| format!("<li><a href=\"{}\">{}</a></li>\n", esc(href), esc(label)))
        .collect();
    let html = format!(
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>{t}</title></head>\
         <body style=\"font-family:sans-serif;margin:2em\">\n<h1>{t}</h1>\n<ul>\n{items}</ul>\n\
         </body></html>\n",
        t = esc(title)
    );
    let path = dir.join("report.html");
    std::fs::write(&path, html).with_context(|| format!("{}: cannot write", path.display()))
}

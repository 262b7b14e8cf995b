//! `report.html`: one planned grasp as a page a person can read, after the paper's figures.
//!
//! The page is self-contained: every picture is embedded as a `data:` URI (PNG for the 3-D
//! pictures, JPEG for the input views, SVG for the plots), and it has no script and loads
//! nothing from elsewhere. In order: a summary, the input views with their silhouettes'
//! outlines and boxes (§III), the preshape ellipsoid (§III-B), the membrane at several steps
//! (Fig. 10), the fingers' paths and the final grasp from three viewpoints (Fig. 11), the
//! convergence plots (the membrane's largest point speed against time with its rest speed, and
//! the planner's largest ‖f'_i‖ over its grasps, the trajectories' via points, with ε_f), the
//! quality measures (§VII-C), the grip forces (§VI) and the timings.

pub mod plots;

use crate::grasp::{GraspOptions, GraspPlan};
use crate::grip::GripForces;
use crate::hand::Hand;
use crate::picture::figures::{self, viewpoints};
use crate::quality::Quality;
use crate::silhouette::Silhouette;
use base64::Engine;
use image::{GrayImage, RgbImage};
use plots::{log_plot, Curve, Threshold};
use rayon::prelude::*;
use std::fmt::Write;

/// How many membrane steps the report shows (Fig. 10).
pub const MEMBRANE_STEPS: usize = 6;

/// Everything the report shows of one plan.
pub struct ReportInput<'a> {
    /// The page's heading (the object's name, say).
    pub title: String,
    pub plan: &'a GraspPlan,
    pub hand: &'a Hand,
    /// The options the plan was made with (ε_f, the membrane's rest speed and step).
    pub options: &'a GraspOptions,
    /// The input views in frame order: each one's image (None when only masks were read) and
    /// its silhouette.
    pub views: Vec<(Option<&'a RgbImage>, &'a Silhouette)>,
    pub quality: Option<Quality>,
    pub grip: Option<&'a GripForces>,
    /// The stages' times, label and milliseconds, in order.
    pub timings: Vec<(String, f64)>,
    /// Warnings to show at the top.
    pub warnings: Vec<String>,
}

/// A picture in the page: its caption, the file it is also written to (none for the input
/// views) and its encoded image.
struct Picture {
    caption: String,
    file: Option<String>,
    media: &'static str,
    bytes: Vec<u8>,
}

impl Picture {
    fn png(caption: String, file: Option<String>, img: &RgbImage) -> Self {
        let mut bytes = Vec::new();
        img.write_to(
            &mut std::io::Cursor::new(&mut bytes),
            image::ImageFormat::Png,
        )
        .expect("PNG encoding into memory");
        Self {
            caption,
            file,
            media: "image/png",
            bytes,
        }
    }

    /// A photograph-like picture (the input views) as JPEG, quality 85: a third of its PNG.
    fn jpeg(caption: String, img: &RgbImage) -> Self {
        let mut bytes = Vec::new();
        image::codecs::jpeg::JpegEncoder::new_with_quality(&mut bytes, 85)
            .encode_image(img)
            .expect("JPEG encoding into memory");
        Self {
            caption,
            file: None,
            media: "image/jpeg",
            bytes,
        }
    }

    fn svg(caption: String, file: String, svg: String) -> Self {
        Self {
            caption,
            file: Some(file),
            media: "image/svg+xml",
            bytes: svg.into_bytes(),
        }
    }

    fn uri(&self) -> String {
        format!(
            "data:{};base64,{}",
            self.media,
            base64::engine::general_purpose::STANDARD.encode(&self.bytes)
        )
    }
}

/// The report: the page, and its figures (not the input views) as files, name and bytes, to
/// write into a `figures/` folder beside it.
pub struct Report {
    pub html: String,
    pub figures: Vec<(String, Vec<u8>)>,
}

/// `s` with HTML's special characters escaped.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// The mask as a grey picture, for views read without their images.
fn mask_rgb(mask: &GrayImage) -> RgbImage {
    RgbImage::from_fn(mask.width(), mask.height(), |x, y| {
        let v = if mask.get_pixel(x, y)[0] > 0 {
            150
        } else {
            235
        };
        image::Rgb([v, v, v])
    })
}

/// The 3-D pictures, rendered in parallel: the preshape, the membrane steps and the grasp
/// from each viewpoint.
fn scene_pictures(input: &ReportInput) -> (Vec<Picture>, Vec<Picture>, Vec<Picture>) {
    let plan = input.plan;
    let [first, side, top] = viewpoints();
    let dt = input.options.reconstruction.membrane.dt;
    let preshape = || {
        vec![Picture::png(
            "The preshape ellipsoid (wire) round the final surface, the hand preshape's first \
             contacts (yellow) and its approach (red arrow)"
                .into(),
            Some("preshape.png".into()),
            &figures::preshape(plan, first),
        )]
    };
    let membrane = || {
        figures::membrane_steps(plan, MEMBRANE_STEPS, first)
            .into_par_iter()
            .map(|(step, img)| {
                Picture::png(
                    format!("membrane step {step} (t = {:.2} s)", step as f64 * dt),
                    Some(format!("fig10-membrane-{step:05}.png")),
                    &img,
                )
            })
            .collect()
    };
    let grasp = || {
        [
            (first, true, "with the closed hand"),
            (side, false, "from the side"),
            (top, false, "from above"),
        ]
        .into_par_iter()
        .enumerate()
        .map(|(k, (view, hand, what))| {
            Picture::png(
                format!("the grasp {what}"),
                Some(format!("fig11-grasp-{}.png", k + 1)),
                &figures::grasp(plan, input.hand, view, hand),
            )
        })
        .collect()
    };
    let (preshape, (membrane, grasp)) = rayon::join(preshape, || rayon::join(membrane, grasp));
    (preshape, membrane, grasp)
}

/// The two convergence plots (see the module documentation).
fn convergence_plots(input: &ReportInput) -> Vec<Picture> {
    let plan = input.plan;
    let m = &input.options.reconstruction.membrane;
    let speeds = plan.reconstruction.membrane.speeds();
    let membrane = Curve {
        label: "largest point speed",
        points: speeds
            .iter()
            .enumerate()
            .map(|(k, &v)| ((k + 1) as f64 * m.dt, v))
            .collect(),
    };
    let eps = input.options.planner.gains.epsilon_f;
    let planner = Curve {
        label: "largest ‖f'_i‖",
        points: plan
            .history
            .iter()
            .enumerate()
            .map(|(k, g)| (k as f64, g.max_tangential))
            .collect(),
    };
    let mut out = Vec::new();
    let rest = format!("rest speed {:.0e} m/s", m.rest_speed);
    if let Some(svg) = log_plot(
        "Membrane: largest point speed",
        ("time (s)", 2),
        "speed (m/s)",
        &membrane,
        &Threshold {
            label: &rest,
            value: m.rest_speed,
        },
    ) {
        out.push(Picture::svg(
            format!(
                "the membrane's largest point speed over its {} steps",
                speeds.len()
            ),
            "convergence-membrane.svg".into(),
            svg,
        ));
    }
    let eps_label = format!("ε_f = {eps} N");
    if let Some(svg) = log_plot(
        "Planner: largest tangential force",
        ("planner grasp (via point)", 0),
        "force (N)",
        &planner,
        &Threshold {
            label: &eps_label,
            value: eps,
        },
    ) {
        out.push(Picture::svg(
            format!(
                "the planner's largest ‖f'_i‖ over its {} grasps: {} steps as the surface \
                 forms, then the refinement on the surface at rest ({})",
                plan.history.len(),
                plan.iterations,
                plan.termination.name()
            ),
            "convergence-planner.svg".into(),
            svg,
        ));
    }
    out
}

fn figure_row(html: &mut String, pictures: &[Picture]) {
    html.push_str("<div class=\"row\">\n");
    for p in pictures {
        let _ = writeln!(
            html,
            "<figure><img src=\"{}\" alt=\"{c}\"><figcaption>{c}</figcaption></figure>",
            p.uri(),
            c = escape(&p.caption)
        );
    }
    html.push_str("</div>\n");
}

fn table(html: &mut String, head: &[&str], rows: &[Vec<String>]) {
    html.push_str("<table><tr>");
    for h in head {
        let _ = write!(html, "<th>{}</th>", escape(h));
    }
    html.push_str("</tr>\n");
    for r in rows {
        html.push_str("<tr>");
        for c in r {
            let _ = write!(html, "<td>{}</td>", escape(c));
        }
        html.push_str("</tr>\n");
    }
    html.push_str("</table>\n");
}

const STYLE: &str = "body{font-family:sans-serif;margin:2em;color:#222;max-width:1400px}\
.row{display:flex;flex-wrap:wrap;gap:12px}figure{margin:0}figcaption{font-size:13px;color:#555;\
max-width:420px}img{border:1px solid #ccc}table{border-collapse:collapse;margin:8px 0}\
td,th{border:1px solid #ccc;padding:3px 8px;text-align:left}.warn{color:#a40}";

/// The report (see the module documentation).
pub fn report(input: &ReportInput) -> Report {
    let plan = input.plan;
    let rec = &plan.reconstruction;
    let (preshape, membrane, grasp) = scene_pictures(input);
    let views: Vec<Picture> = input
        .views
        .par_iter()
        .enumerate()
        .map(|(k, (img, sil))| {
            let base = img.cloned().unwrap_or_else(|| mask_rgb(&sil.mask));
            Picture::jpeg(
                format!("view {k}: {} object pixels", sil.area),
                &figures::input_view(&base, sil, 240),
            )
        })
        .collect();
    let mut html = String::new();
    let title = escape(&input.title);
    let _ = write!(
        html,
        "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>pvgrasp: {title}</title>\
         <style>{STYLE}</style></head><body>\n<h1>pvgrasp: {title}</h1>\n"
    );
    for w in &input.warnings {
        let _ = writeln!(html, "<p class=\"warn\">warning: {}</p>", escape(w));
    }
    let v = |p: &crate::Vec3| format!("[{:.4}, {:.4}, {:.4}]", p.x, p.y, p.z);
    let g = &plan.grasp;
    table(
        &mut html,
        &["", ""],
        &[
            vec![
                "hand".into(),
                format!(
                    "{} ({} fingers grasping)",
                    input.hand.name,
                    g.contacts.len()
                ),
            ],
            vec!["mode".into(), plan.mode.name().into()],
            vec![
                "membrane".into(),
                format!(
                    "{} points, {} steps ({})",
                    rec.membrane.len(),
                    rec.outcome.steps,
                    if rec.outcome.converged {
                        "at rest"
                    } else {
                        "not at rest"
                    }
                ),
            ],
            vec![
                "volume, c_m".into(),
                format!("{:.1} cm³, {} m", rec.volume * 1e6, v(&rec.center_of_mass)),
            ],
            vec![
                "planner".into(),
                format!(
                    "{} steps, {} ({} refined on the surface at rest)",
                    plan.iterations,
                    plan.termination.name(),
                    plan.refined_steps
                ),
            ],
            vec![
                "plane to c_m".into(),
                format!("{:.1} mm", g.plane_to_center_of_mass() * 1e3),
            ],
            vec![
                "motion".into(),
                format!(
                    "{:.2} s",
                    plan.trajectory.samples.last().map_or(0.0, |s| s.t)
                ),
            ],
        ],
    );
    html.push_str("<h2>Input views</h2>\n<p>Each view with its silhouette's outline (magenta) and bounding box (cyan).</p>\n");
    figure_row(&mut html, &views);
    html.push_str("<h2>Preshape</h2>\n");
    figure_row(&mut html, &preshape);
    html.push_str("<h2>The membrane shrinking onto the visual hull (Fig. 10)</h2>\n");
    if membrane.is_empty() {
        html.push_str("<p>No membrane snapshots were kept.</p>\n");
    }
    figure_row(&mut html, &membrane);
    html.push_str(
        "<h2>The fingers' paths and the grasp (Fig. 11)</h2>\n<p>Yellow: the planner's contact \
         points; green: the approach at the safety distance δ_f; red: the closing, ending on the \
         contacts (red dots) with their normals (blue); black: the centre of mass c_m; \
         translucent blue: the grasp plane; orange: the closed fingers.</p>\n",
    );
    figure_row(&mut html, &grasp);
    html.push_str("<h2>Convergence</h2>\n");
    let plots = convergence_plots(input);
    figure_row(&mut html, &plots);
    html.push_str("<h2>Quality (§VII-C)</h2>\n");
    let q = &input.options.quality;
    match input.quality {
        Some(qv) => table(
            &mut html,
            &["Q1", "Q2", "Q3", "μ", "cone edges"],
            &[vec![
                format!("{:.5}", qv.q1),
                format!("{:.4e}", qv.q2),
                format!("{:.5}", qv.q3),
                q.mu.to_string(),
                q.cone_edges.to_string(),
            ]],
        ),
        None => html.push_str("<p>The measures are not defined for this grasp.</p>\n"),
    }
    html.push_str("<h2>Grip forces (§VI)</h2>\n");
    match input.grip {
        Some(f) => {
            let rows: Vec<Vec<String>> = plan
                .hand_preshape
                .fingers
                .iter()
                .enumerate()
                .map(|(i, &finger)| {
                    vec![
                        input.hand.fingers[finger].name.clone(),
                        v(&g.contacts[i]),
                        f.forces.get(i).map_or(String::new(), |x| format!("[{:.3}, {:.3}, {:.3}]", x.x, x.y, x.z)),
                        f.set_points.get(i).map_or(String::new(), |c| format!("{c:.3}")),
                    ]
                })
                .collect();
            table(&mut html, &["finger", "contact (m)", "force holding the weight (N)", "normal set-point (N)"], &rows);
            let friction = if f.friction_safety > 1.0 {
                format!("within μ/{}", f.friction_safety)
            } else {
                "up to the whole of μ".into()
            };
            let _ = writeln!(
                html,
                "<p>Largest normal force {:.3} N; the disturbance margin is {}held; the friction \
                 forces keep {friction}.</p>",
                f.max_normal,
                if f.margin { "" } else { "not " },
            );
        }
        None => html.push_str("<p class=\"warn\">No contact forces inside the friction cones hold the object's weight.</p>\n"),
    }
    html.push_str("<h2>Timings</h2>\n");
    let rows: Vec<Vec<String>> = input
        .timings
        .iter()
        .map(|(k, ms)| vec![k.clone(), format!("{ms:.1}")])
        .collect();
    table(&mut html, &["stage", "ms"], &rows);
    html.push_str("</body></html>\n");
    let figures = [preshape, membrane, grasp, plots]
        .into_iter()
        .flatten()
        .filter_map(|p| p.file.map(|f| (f, p.bytes)))
        .collect();
    Report { html, figures }
}

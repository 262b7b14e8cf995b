//! The planner issue's corpus measures: capture each object (640x480, paper13), reconstruct and
//! plan with three and four fingers, and print how the planner ended.
//!
//! cargo run --release --example planner_corpus -- [--fingers N] [--size WxH] [NAME|builtin:NAME ...]
//! Without names: every genus-0 object of ../shared/objects.
//!
//! Columns: object, fingers, termination, grid steps (+ refinement steps), largest angle error
//! (°), grasp plane to c_m (mm), IK residual (mm), largest ‖f'_i‖ (mN), planning time (ms), and
//! the contacts the refinement pinned (`GraspPlan::pinned`: none, or `pinned N`).

mod common;

use pvgrasp::capture::{capture, CaptureOptions};
use pvgrasp::grasp::{plan_grasp, GraspOptions};
use pvgrasp::hand::Hand;
use rayon::prelude::*;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut fingers = vec![3usize, 4];
    let mut size = (640, 480);
    let mut names = Vec::new();
    let mut barrier: Option<f64> = None;
    let mut k_reach: Option<f64> = None;
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the option");
        match a.as_str() {
            "--fingers" => fingers = vec![value().parse().unwrap()],
            "--size" => {
                let v = value();
                let (w, h) = v.split_once('x').expect("--size WxH");
                size = (w.parse().unwrap(), h.parse().unwrap());
            }
            "--barrier" => barrier = Some(value().parse().unwrap()),
            "--k-reach" => k_reach = Some(value().parse().unwrap()),
            n => names.push(n.to_string()),
        }
    }
    let names = common::object_names(names, true);
    let hand = Hand::builtin();
    let table = Some([0.0, 0.0, 1.0, 0.0]);
    let cases: Vec<(String, usize)> = names
        .iter()
        .flat_map(|n| fingers.iter().map(move |&f| (n.clone(), f)))
        .collect();
    let lines: Vec<String> = cases
        .par_iter()
        .map(|(name, n)| {
            let mesh = common::mesh(name);
            let opts = CaptureOptions {
                size,
                ..CaptureOptions::default()
            };
            let cap = capture(&mesh, &opts).unwrap();
            let views = cap.silhouettes().unwrap();
            let mut go = GraspOptions::with_fingers(*n);
            if let Some(g) = barrier {
                go.planner.barrier.joint_limit = g;
                go.planner.barrier.singularity = g;
            }
            if let Some(k) = k_reach {
                go.planner.k_reach = k;
            }
            let p = match plan_grasp(&views, table, &hand, &go) {
                Ok(p) => p,
                Err(e) => return format!("{name:>12} {n} error: {e}"),
            };
            let g = &p.grasp;
            let worst = g.largest_angle_error().to_degrees();
            let off = g.plane_to_center_of_mass();
            let pinned = match p.pinned.len() {
                0 => String::new(),
                k => format!("  pinned {k}"),
            };
            format!(
                "{name:>12} {n} {:>10} {:>4}+{:<5} {worst:6.2}° {:6.2} mm {:6.3} mm {:7.2} mN {:7.1} ms{pinned}",
                p.termination.name(),
                p.iterations,
                p.refined_steps,
                off * 1e3,
                g.ik_residual * 1e3,
                g.max_tangential * 1e3,
                p.times.planning
            )
        })
        .collect();
    println!("{}", lines.join("\n"));
}

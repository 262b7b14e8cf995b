//! The reconstruction issue's measures over the object corpus (or named objects): capture with
//! the paper13 layout, reconstruct from the written masks, and compare with the exact hull
//! carved in voxels and with the true mesh ([`pvgrasp::fidelity::evaluate`]).
//!
//! cargo run --release --example reconstruction_fidelity -- [OPTIONS] [NAME|builtin:NAME ...]
//!   --size WxH            image size (default 1280x960)
//!   --voxel M             carving voxel edge (m, default 0.0005)
//!   --silhouette-noise P  --pose-noise-deg D   perturb the capture as `render` does
//!   --euler               the paper's explicit Euler instead of the relaxation
//!   --attraction N        the attraction toward V (N; beyond the paper)
//!   --omega W             the relaxation's over-relaxation factor ω
//! Without names: every object of ../shared/objects.
//!
//! Columns: sweeps or steps, converged, membrane time (ms); deepest point in V (mm), points in
//! V; points' distance to V (median, p95, mm); points' distance to the true surface (mean,
//! p95, mm); area-uniform surface samples' mean distance to the true surface against the
//! carved hull's (mm); volume against the carved hull's and the mesh's.

mod common;

use pvgrasp::capture::CaptureOptions;
use pvgrasp::fidelity::evaluate;
use pvgrasp::membrane::Integrator;
use pvgrasp::reconstruction::ReconstructionOptions;

fn main() {
    let mut args = std::env::args().skip(1);
    let mut opts = CaptureOptions::default();
    let mut rec = ReconstructionOptions::default();
    let mut voxel = 0.0005;
    let mut names = Vec::new();
    while let Some(a) = args.next() {
        let mut value = || args.next().expect("a value after the option");
        match a.as_str() {
            "--size" => {
                let v = value();
                let (w, h) = v.split_once('x').expect("--size WxH");
                opts.size = (w.parse().unwrap(), h.parse().unwrap());
            }
            "--voxel" => voxel = value().parse().unwrap(),
            "--silhouette-noise" => opts.silhouette_noise = value().parse().unwrap(),
            "--pose-noise-deg" => opts.pose_noise_deg = value().parse().unwrap(),
            "--euler" => rec.membrane.integrator = Integrator::Euler,
            "--attraction" => rec.membrane.attraction = value().parse().unwrap(),
            "--omega" => rec.membrane.over_relaxation = value().parse().unwrap(),
            n => names.push(n.to_string()),
        }
    }
    let names = common::object_names(names, false);
    println!(
        "{:>11} {:>6} {:>5} {:>6} | {:>5} {:>3} | {:>5} {:>5} | {:>5} {:>5} | {:>5} {:>5} | {:>5} {:>5}",
        "object", "steps", "conv", "ms", "deep", "inV", "Vmed", "Vp95", "Mmean", "Mp95",
        "Smean", "Hmean", "v/V", "v/M"
    );
    for name in names {
        let mesh = common::mesh(&name);
        let e = match evaluate(&mesh, &opts, &rec, voxel) {
            Ok(e) => e,
            Err(err) => {
                println!("{name:>11} failed: {err}");
                continue;
            }
        };
        let (s, mm) = (&e.surface, 1e3);
        println!(
            "{:>11} {:>6} {:>5} {:>6.1} | {:>5.2} {:>3} | {:>5.2} {:>5.2} | {:>5.2} {:>5.2} | {:>5.2} {:>5.2} | {:>5.3} {:>5.3}",
            name,
            e.outcome.steps,
            e.outcome.converged,
            e.membrane_ms,
            s.deepest_in_hull * mm,
            e.points_in_hull,
            s.to_hull.median * mm,
            s.to_hull.p95 * mm,
            s.points_to_object.mean * mm,
            s.points_to_object.p95 * mm,
            s.surface_to_object.mean * mm,
            e.hull_to_object.mean * mm,
            s.volume / e.hull_volume,
            s.volume / e.object_volume,
        );
    }
}

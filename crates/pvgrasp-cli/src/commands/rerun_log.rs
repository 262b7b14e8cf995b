//! `--rerun FILE.rrd` (cargo feature `rerun`): the whole evolution of a plan as a Rerun
//! recording, for the Rerun viewer (`rerun FILE.rrd`).
//!
//! World frame: metres, +z up (`world` is logged as right-handed z-up). Three timelines:
//! - `membrane_step`: the membrane's kept snapshots (`world/membrane`), their centre of mass
//!   (`world/membrane_center_of_mass`), and the largest point speed of every step (m/s,
//!   `plots/membrane_max_speed`);
//! - `planner_step`: each of the planner's grasps, its contacts (`world/planner/contacts`),
//!   the tangential forces f'_i as arrows of 1 cm per newton (`world/planner/forces`), and the
//!   largest ‖f'_i‖ (N, `plots/planner_max_tangential`);
//! - `motion` (s): the fingertips' touch points along the trajectory (`world/fingertips`).
//!
//! Without a time: the final surface (`world/surface`), the fingers' paths (approach green,
//! closing red; `world/paths/*`), the planned contacts and, when the grasp holds, the grip forces
//! (arrows of 1 cm per newton, `world/grip_forces`).

use anyhow::{Context, Result};
use pvgrasp::grasp::GraspPlan;
use pvgrasp::grip::GripForces;
use pvgrasp::Vec3;
use rerun::{Arrows3D, Color, LineStrips3D, Mesh3D, Points3D, Scalars};
use std::path::Path;

/// Arrow length per newton of force (m/N).
const ARROW_PER_NEWTON: f64 = 0.01;

fn p(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn mesh(vertices: &[Vec3], triangles: &[[u32; 3]], color: Color) -> Mesh3D {
    Mesh3D::new(vertices.iter().map(p))
        .with_triangle_indices(triangles.iter().copied())
        .with_albedo_factor(color.0)
}

/// Writes `plan`'s recording (see the module documentation) to `path`.
pub fn write(path: &Path, plan: &GraspPlan, grip: Option<&GripForces>) -> Result<()> {
    let fail = || format!("{}: cannot write the Rerun recording", path.display());
    let rec = rerun::RecordingStreamBuilder::new("pvgrasp")
        .save(path)
        .with_context(fail)?;
    rec.log_static("world", &rerun::ViewCoordinates::RIGHT_HAND_Z_UP())
        .with_context(fail)?;
    let rx = &plan.reconstruction;
    let membrane_color = Color::from_rgb(140, 165, 215);
    for s in &plan.snapshots {
        rec.set_time_sequence("membrane_step", s.step as i64);
        rec.log(
            "world/membrane",
            &mesh(&s.positions, s.grid.triangles(), membrane_color),
        )
        .with_context(fail)?;
        let (_, cm) = s.volume_centroid();
        rec.log(
            "world/membrane_center_of_mass",
            &Points3D::new([p(&cm)]).with_radii([0.002]),
        )
        .with_context(fail)?;
    }
    for (k, v) in rx.membrane.speeds().iter().enumerate() {
        rec.set_time_sequence("membrane_step", k as i64 + 1);
        rec.log("plots/membrane_max_speed", &Scalars::single(*v))
            .with_context(fail)?;
    }
    rec.reset_time();
    let yellow = Color::from_rgb(240, 200, 10);
    for g in &plan.history {
        rec.set_time_sequence("planner_step", g.iteration as i64);
        rec.log(
            "world/planner/contacts",
            &Points3D::new(g.contacts.iter().map(p))
                .with_radii([0.0015])
                .with_colors([yellow]),
        )
        .with_context(fail)?;
        rec.log(
            "world/planner/forces",
            &Arrows3D::from_vectors(
                g.forces
                    .iter()
                    .map(|f| p(&(f.tangential * ARROW_PER_NEWTON))),
            )
            .with_origins(g.contacts.iter().map(p)),
        )
        .with_context(fail)?;
        rec.log(
            "plots/planner_max_tangential",
            &Scalars::single(g.max_tangential),
        )
        .with_context(fail)?;
    }
    rec.reset_time();
    let t = &plan.trajectory;
    for s in &t.samples {
        rec.set_duration_secs("motion", s.t);
        rec.log(
            "world/fingertips",
            &Points3D::new(s.points.iter().map(p)).with_radii([0.003]),
        )
        .with_context(fail)?;
    }
    rec.reset_time();
    rec.log_static(
        "world/surface",
        &mesh(
            &rx.surface.vertices,
            &rx.surface.triangles,
            Color::from_rgb(190, 190, 200),
        ),
    )
    .with_context(fail)?;
    let strips = |closing: bool| -> Vec<Vec<[f32; 3]>> {
        (0..t.fingers.len())
            .map(|i| {
                t.samples
                    .iter()
                    .filter(|s| (s.t >= t.closing_start) == closing)
                    .map(|s| p(&s.points[i]))
                    .collect()
            })
            .collect()
    };
    for (name, closing, color) in [
        ("approach", false, Color::from_rgb(20, 160, 40)),
        ("closing", true, Color::from_rgb(220, 20, 20)),
    ] {
        rec.log_static(
            format!("world/paths/{name}"),
            &LineStrips3D::new(strips(closing)).with_colors([color]),
        )
        .with_context(fail)?;
    }
    let g = &plan.grasp;
    rec.log_static(
        "world/contacts",
        &Points3D::new(g.contacts.iter().map(p))
            .with_radii([0.002])
            .with_colors([Color::from_rgb(220, 20, 20)]),
    )
    .with_context(fail)?;
    if let Some(f) = grip {
        rec.log_static(
            "world/grip_forces",
            &Arrows3D::from_vectors(f.forces.iter().map(|v| p(&(v * ARROW_PER_NEWTON))))
                .with_origins(g.contacts.iter().map(p)),
        )
        .with_context(fail)?;
    }
    rec.flush_blocking().with_context(fail)?;
    Ok(())
}

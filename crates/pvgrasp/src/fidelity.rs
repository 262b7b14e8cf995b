//! How close a reconstruction comes to the object and to the exact visual hull: the measures
//! of the reconstruction issue, for tests, examples and users comparing methods.
//!
//! The exact hull is carved independently of [`crate::visual_hull`]: voxels of edge `voxel`
//! (m) whose centres project into an object pixel of every mask (the pixel that contains the
//! projection, no distance field) and lie above the table. Its border is sampled between every
//! pair of face-adjacent voxels, one in and one out, by bisecting the segment between their
//! centres with the same test down to `voxel`/64, so the samples lie on the carved border to
//! about 10 µm wherever the voxels resolve it; their distances to the true surface are the
//! hull's own error, the limit of any silhouette method.

use crate::camera::Camera;
use crate::capture::{capture, CaptureOptions};
use crate::membrane::Outcome;
use crate::mesh::{measure, Mesh, Solid};
use crate::reconstruction::{reconstruct, ReconstructionOptions};
use crate::visual_hull::VisualHull;
use crate::Vec3;
use image::GrayImage;
use rayon::prelude::*;

/// Mean, median, 95th percentile and maximum of a set of distances (m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Stats {
    pub mean: f64,
    pub median: f64,
    pub p95: f64,
    pub max: f64,
}

impl Stats {
    /// The statistics of `values` (all zero for none).
    pub fn of(mut values: Vec<f64>) -> Self {
        if values.is_empty() {
            return Self::default();
        }
        values.sort_by(f64::total_cmp);
        let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
        Self {
            mean: values.iter().sum::<f64>() / values.len() as f64,
            median: at(0.5),
            p95: at(0.95),
            max: values[values.len() - 1],
        }
    }
}

/// The exact visual hull carved in voxels.
pub struct CarvedHull {
    /// Voxel edge (m).
    pub voxel: f64,
    /// Number of voxels inside.
    pub inside: usize,
    /// Points on the carved border (m), one per in/out voxel face.
    pub border: Vec<Vec3>,
}

impl CarvedHull {
    /// The carved volume (m³).
    pub fn volume(&self) -> f64 {
        self.inside as f64 * self.voxel.powi(3)
    }
}

/// Whether `p` projects into an object pixel of every mask and lies above the table.
fn in_every_mask(views: &[(Camera, GrayImage)], table: Option<[f64; 4]>, p: &Vec3) -> bool {
    if table.is_some_and(|[a, b, c, d]| a * p.x + b * p.y + c * p.z + d < 0.0) {
        return false;
    }
    views.iter().all(|(cam, mask)| {
        cam.project(p).is_some_and(|uv| {
            uv.x >= 0.0
                && uv.y >= 0.0
                && (uv.x as u32) < mask.width()
                && (uv.y as u32) < mask.height()
                && mask.get_pixel(uv.x as u32, uv.y as u32).0[0] >= 128
        })
    })
}

/// Carves the hull of `views` (camera, mask ≥ 128 object) above `table` inside the box
/// `lower`–`upper` (m) with voxels of edge `voxel` (m).
pub fn carve(
    views: &[(Camera, GrayImage)],
    table: Option<[f64; 4]>,
    lower: Vec3,
    upper: Vec3,
    voxel: f64,
) -> CarvedHull {
    let n = ((upper - lower) / voxel).map(|d| d.ceil().max(1.0) as usize);
    let centre = |i: usize, j: usize, k: usize| {
        lower + Vec3::new(i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5) * voxel
    };
    let occupied: Vec<bool> = (0..n.z)
        .into_par_iter()
        .flat_map_iter(|k| (0..n.y).flat_map(move |j| (0..n.x).map(move |i| (i, j, k))))
        .map(|(i, j, k)| in_every_mask(views, table, &centre(i, j, k)))
        .collect();
    let at = |i: usize, j: usize, k: usize| occupied[(k * n.y + j) * n.x + i];
    let border = (0..n.z)
        .into_par_iter()
        .flat_map_iter(|k| {
            let mut out = Vec::new();
            for j in 0..n.y {
                for i in 0..n.x {
                    let here = at(i, j, k);
                    for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                        let (a, b, c) = (i + di, j + dj, k + dk);
                        let there = a < n.x && b < n.y && c < n.z && at(a, b, c);
                        if here != there {
                            let (p, q) = (centre(i, j, k), centre(a, b, c));
                            let (inside, outside) = if here { (p, q) } else { (q, p) };
                            out.push(bisect(views, table, inside, outside, voxel / 64.0));
                        }
                    }
                }
            }
            out
        })
        .collect();
    CarvedHull {
        voxel,
        inside: occupied.iter().filter(|&&o| o).count(),
        border,
    }
}

fn bisect(
    views: &[(Camera, GrayImage)],
    table: Option<[f64; 4]>,
    mut inside: Vec3,
    mut outside: Vec3,
    tolerance: f64,
) -> Vec3 {
    while (outside - inside).norm() > tolerance {
        let mid = (inside + outside) * 0.5;
        if in_every_mask(views, table, &mid) {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    (inside + outside) * 0.5
}

/// Distances (m) from `points` to the surface of `solid`, in parallel.
pub fn distances_to_surface(solid: &Solid, points: &[Vec3]) -> Vec<f64> {
    points
        .par_iter()
        .map(|p| solid.distance_to_surface(p))
        .collect()
}

/// The measures of a reconstructed surface against the hull it was built on and the true
/// object (distances in m, volumes in m³).
#[derive(Clone, Debug, PartialEq)]
pub struct SurfaceFidelity {
    /// How deep the deepest surface point lies inside V, by V's signed distance (0 if none).
    pub deepest_in_hull: f64,
    /// Distances of the points outside V to V's border (V's signed-distance estimate).
    pub to_hull: Stats,
    /// Distances of the surface's vertices to the true surface.
    pub points_to_object: Stats,
    /// Distances of points spread uniformly by area over the surface to the true surface: the
    /// same statistic as the carved hull's border samples.
    pub surface_to_object: Stats,
    /// The surface's enclosed volume.
    pub volume: f64,
}

/// Measures `surface` (a closed mesh whose vertices are the membrane's points) against `hull`
/// and the true object `solid`.
pub fn surface_fidelity(surface: &Mesh, hull: &VisualHull, solid: &Solid) -> SurfaceFidelity {
    let signed: Vec<f64> = surface
        .vertices
        .iter()
        .map(|p| hull.signed_distance(p))
        .collect();
    let deepest = signed.iter().fold(0.0f64, |m, &d| m.max(-d));
    let samples: Vec<Vec3> = measure::sample_surface(surface, 20_000, 1)
        .into_iter()
        .map(|s| s.point)
        .collect();
    let (volume, _) = measure::closed_surface_volume_centroid(surface, 0..surface.triangles.len());
    SurfaceFidelity {
        deepest_in_hull: deepest,
        to_hull: Stats::of(signed.into_iter().map(|d| d.max(0.0)).collect()),
        points_to_object: Stats::of(distances_to_surface(solid, &surface.vertices)),
        surface_to_object: Stats::of(distances_to_surface(solid, &samples)),
        volume,
    }
}

/// A reconstruction of a known object from a synthetic capture, measured.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    pub outcome: Outcome,
    /// Wall time of the membrane's evolution (ms).
    pub membrane_ms: f64,
    /// Membrane points inside V.
    pub points_in_hull: usize,
    pub surface: SurfaceFidelity,
    /// Distances of the carved exact hull's border to the true surface.
    pub hull_to_object: Stats,
    /// Carved hull volume (m³).
    pub hull_volume: f64,
    /// The true mesh's volume (m³).
    pub object_volume: f64,
}

/// Captures `mesh` (resting on the table z = 0) with `capture_opts`, reconstructs it from the
/// recorded cameras and masks with `opts`, carves the exact hull of the same masks with voxels
/// of edge `voxel` (m) and measures both against the mesh.
pub fn evaluate(
    mesh: &Mesh,
    capture_opts: &CaptureOptions,
    opts: &ReconstructionOptions,
    voxel: f64,
) -> Result<Evaluation, String> {
    let cap = capture(mesh, capture_opts).map_err(|e| e.to_string())?;
    let table = Some([0.0, 0.0, 1.0, 0.0]);
    let views = cap.silhouettes()?;
    let masks: Vec<(Camera, GrayImage)> = cap.recorded.iter().copied().zip(cap.masks).collect();
    let r = reconstruct(&views, table, opts, |_| {}).map_err(|e| e.to_string())?;
    let hull = VisualHull::new(masks.clone(), table);
    let solid = Solid::new(mesh)?;
    let points_in_hull = r
        .surface
        .vertices
        .iter()
        .filter(|p| hull.contains(p, &mut 0))
        .count();
    let mut lower = Vec3::repeat(f64::INFINITY);
    let mut upper = Vec3::repeat(f64::NEG_INFINITY);
    for v in &r.preshape.vertices {
        lower = lower.inf(v);
        upper = upper.sup(v);
    }
    lower.z = lower.z.max(0.0);
    let carved = carve(&masks, table, lower, upper, voxel);
    Ok(Evaluation {
        outcome: r.outcome,
        membrane_ms: r.timing_ms[2],
        points_in_hull,
        surface: surface_fidelity(&r.surface, &hull, &solid),
        hull_to_object: Stats::of(distances_to_surface(&solid, &carved.border)),
        hull_volume: carved.volume(),
        object_volume: measure::volume_centroid(mesh, 400).0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::mesh::builtin;
    use crate::render::{render, Scene, SceneStyle};
    use crate::stations::StationLayout;

    #[test]
    fn stats_are_the_usual_ones() {
        let s = Stats::of((0..=100).map(f64::from).collect());
        assert_eq!((s.mean, s.median, s.p95, s.max), (50.0, 50.0, 95.0, 100.0));
    }

    #[test]
    fn the_carved_hull_of_a_box_seen_from_above_and_around_holds_the_box() {
        let mesh = builtin::cuboid(Vec3::new(0.04, 0.03, 0.02));
        let scene = Scene::new(&mesh, SceneStyle::default());
        let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
        let views: Vec<_> = StationLayout::paper13()
            .cameras(i, mesh.aabb().center(), 0.25)
            .into_iter()
            .map(|c| (c, render(&scene, &c, 0).mask))
            .collect();
        let table = Some([0.0, 0.0, 1.0, 0.0]);
        let lower = Vec3::new(-0.04, -0.04, -0.01);
        let carved = carve(&views, table, lower, -lower + Vec3::z() * 0.02, 0.001);
        let true_volume = 0.04 * 0.03 * 0.02;
        let ratio = carved.volume() / true_volume;
        assert!((1.0..1.4).contains(&ratio), "carved / true volume {ratio}");
        let solid = Solid::new(&mesh).unwrap();
        let d = Stats::of(distances_to_surface(&solid, &carved.border));
        assert!(d.mean < 0.002 && d.max < 0.01, "{d:?}");
        assert!(
            carved.border.iter().all(|p| p.z >= -0.001 / 64.0),
            "border below the table"
        );
    }
}

//! The report's pictures of one planned grasp, after the paper's figures:
//! - [`input_view`]: a camera image with its silhouette's outline and bounding box (§III);
//! - [`preshape`]: the preshape ellipsoid (wire) round the final surface, with the hand
//!   preshape's initial contacts (§III-B, §V-A);
//! - [`membrane_steps`]: the membrane at several steps as it shrinks onto the visual hull
//!   (Fig. 10);
//! - [`grasp`]: the fingers' paths on the final surface — yellow the planner's points, green the
//!   approach at the safety distance, red the closing — with c_m, the grasp plane through the
//!   contacts and the closed hand (Fig. 11).

use super::{Canvas, Color};
use crate::glb::closed_fingers;
use crate::grasp::GraspPlan;
use crate::hand::Hand;
use crate::membrane::Snapshot;
use crate::mesh::builtin::ellipsoid_at;
use crate::mesh::Mesh;
use crate::silhouette::Silhouette;
use crate::Vec3;
use image::{imageops, Rgb, RgbImage};
use nalgebra::Rotation3;
use std::f64::consts::{PI, TAU};

/// Picture size of the 3-D figures (px).
pub const WIDTH: u32 = 420;
pub const HEIGHT: u32 = 360;

const SURFACE: Color = [0.72, 0.72, 0.76];
const MEMBRANE: Color = [0.55, 0.65, 0.85];
const GRID_LINE: Color = [0.18, 0.22, 0.35];
const ELLIPSOID: Color = [0.35, 0.35, 0.4];
const YELLOW: Color = [0.95, 0.8, 0.05];
const GREEN: Color = [0.05, 0.6, 0.15];
const RED: Color = [0.85, 0.05, 0.05];
const CENTRE: Color = [0.05, 0.05, 0.05];
const PLANE: Color = [0.2, 0.45, 0.95];
const FINGER: Color = [0.85, 0.55, 0.25];
const NORMAL: Color = [0.1, 0.2, 0.8];

/// A viewpoint: azimuth about +z from +x and elevation above the horizontal (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Viewpoint {
    pub azimuth: f64,
    pub elevation: f64,
}

impl Viewpoint {
    /// From degrees.
    pub fn degrees(azimuth: f64, elevation: f64) -> Self {
        Self {
            azimuth: azimuth.to_radians(),
            elevation: elevation.to_radians(),
        }
    }
}

/// The report's three viewpoints: front-left from above, the side, and nearly from the top.
pub fn viewpoints() -> [Viewpoint; 3] {
    [
        Viewpoint::degrees(-60.0, 30.0),
        Viewpoint::degrees(30.0, 8.0),
        Viewpoint::degrees(-90.0, 80.0),
    ]
}

/// `image` scaled to at most `max_width` pixels wide, with the outline of `sil` (magenta) and
/// its bounding box (cyan) drawn one pixel wide at that scale.
pub fn input_view(image: &RgbImage, sil: &Silhouette, max_width: u32) -> RgbImage {
    let (w0, h0) = image.dimensions();
    let (w, h) = if w0 > max_width {
        (
            max_width,
            ((h0 as u64 * max_width as u64 / w0 as u64).max(1)) as u32,
        )
    } else {
        (w0, h0)
    };
    let mut out = if (w, h) == (w0, h0) {
        image.clone()
    } else {
        imageops::resize(image, w, h, imageops::FilterType::Triangle)
    };
    let mask = if (w, h) == (w0, h0) {
        sil.mask.clone()
    } else {
        imageops::resize(&sil.mask, w, h, imageops::FilterType::Triangle)
    };
    let object = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < w as i64
            && y < h as i64
            && mask.get_pixel(x as u32, y as u32)[0] >= 128
    };
    for y in 0..h as i64 {
        for x in 0..w as i64 {
            let edge = object(x, y)
                && [(-1, 0), (1, 0), (0, -1), (0, 1)]
                    .iter()
                    .any(|(dx, dy)| !object(x + dx, y + dy));
            if edge {
                out.put_pixel(x as u32, y as u32, Rgb([235, 20, 200]));
            }
        }
    }
    // the box's continuous edges [umin, umax + 1) scaled, drawn on the pixels inside them
    let [u0, v0, u1, v1] = sil.bbox.continuous();
    let (sx, sy) = (w as f64 / w0 as f64, h as f64 / h0 as f64);
    let px = |u: f64, n: u32| (u.max(0.0) as u32).min(n - 1);
    let (a, b) = (px(u0 * sx, w), px(u1 * sx - 1.0, w));
    let (c, d) = (px(v0 * sy, h), px(v1 * sy - 1.0, h));
    let cyan = Rgb([0, 200, 230]);
    for u in a..=b.max(a) {
        out.put_pixel(u, c, cyan);
        out.put_pixel(u, d, cyan);
    }
    for v in c..=d.max(c) {
        out.put_pixel(a, v, cyan);
        out.put_pixel(b, v, cyan);
    }
    out
}

/// The radius of a sphere about `centre` round `points` (m; at least 1 mm).
fn radius_round(centre: &Vec3, points: impl IntoIterator<Item = Vec3>) -> f64 {
    points
        .into_iter()
        .map(|p| (p - centre).norm())
        .fold(1e-3, f64::max)
}

/// The membrane's grid lines (meridians and parallels: the springs) over its shaded surface.
fn draw_membrane(canvas: &mut Canvas, snap: &Snapshot) {
    canvas.surface(&snap.mesh(), MEMBRANE);
    let grid = &snap.grid;
    for k in 0..snap.positions.len() {
        for &n in grid.neighbours(k) {
            if (n as usize) > k {
                canvas.segment(
                    &snap.positions[k],
                    &snap.positions[n as usize],
                    GRID_LINE,
                    0.8,
                );
            }
        }
    }
}

/// The membrane at up to `count` of `plan`'s kept snapshots, evenly spaced from the first to
/// the last, all from the same viewpoint and scale (the preshape ellipsoid's); with the step
/// of each. Empty when the plan kept no snapshots (`GraspOptions::keep_snapshots`).
pub fn membrane_steps(plan: &GraspPlan, count: usize, view: Viewpoint) -> Vec<(usize, RgbImage)> {
    let snaps = &plan.snapshots;
    if snaps.is_empty() || count == 0 {
        return Vec::new();
    }
    let e = &plan.reconstruction.preshape.ellipsoid;
    let picks: Vec<usize> = if snaps.len() <= count {
        (0..snaps.len()).collect()
    } else {
        let mut v: Vec<usize> = (0..count)
            .map(|k| (k * (snaps.len() - 1) + (count - 1) / 2) / (count - 1).max(1))
            .collect();
        v.dedup();
        v
    };
    picks
        .into_iter()
        .map(|k| {
            let s = &snaps[k];
            let mut c = Canvas::framing(
                WIDTH,
                HEIGHT,
                e.centre,
                e.semi_axes.max(),
                view.azimuth,
                view.elevation,
            );
            draw_membrane(&mut c, s);
            (s.step, c.image())
        })
        .collect()
}

/// The preshape ellipsoid as a wire of 16 meridians and 9 parallels round the final surface,
/// with the hand preshape's initial contacts (yellow) and the approach direction (a red arrow
/// toward c_m ending just outside the ellipsoid).
pub fn preshape(plan: &GraspPlan, view: Viewpoint) -> RgbImage {
    let e = &plan.reconstruction.preshape.ellipsoid;
    let mut c = Canvas::framing(
        WIDTH,
        HEIGHT,
        e.centre,
        e.semi_axes.max() * 1.1,
        view.azimuth,
        view.elevation,
    );
    c.surface(&plan.reconstruction.surface, SURFACE);
    let line = |c: &mut Canvas, pts: Vec<Vec3>| c.polyline(&pts, ELLIPSOID, 1.2);
    for m in 0..16 {
        let phi = TAU * m as f64 / 16.0;
        line(
            &mut c,
            (0..=40)
                .map(|k| e.point(PI * k as f64 / 40.0, phi))
                .collect(),
        );
    }
    for p in 1..=9 {
        let theta = PI * p as f64 / 10.0;
        line(
            &mut c,
            (0..=64)
                .map(|k| e.point(theta, TAU * k as f64 / 64.0))
                .collect(),
        );
    }
    let hp = &plan.hand_preshape;
    for p in &hp.contacts {
        c.dot(p, YELLOW, 9.0);
    }
    let cm = plan.reconstruction.center_of_mass;
    let reach = e.semi_axes.max();
    let tail = cm - hp.approach * (reach * 1.3);
    c.segment(&tail, &(cm - hp.approach * reach * 1.05), RED, 3.0);
    c.dot(&(cm - hp.approach * reach * 1.05), RED, 8.0);
    c.image()
}

/// Fig. 11 for `plan` from `view`: the final surface, each grasping finger's path (yellow the
/// planner's contact points, green the trajectory's approach δ_f off the surface, red its
/// closing), the contacts (red dots) with their normals, c_m (black) and the grasp plane
/// (translucent blue, the contacts' polygon enlarged by a quarter), these three seen through
/// the surface, and, when `with_hand`, the closed fingers (translucent).
pub fn grasp(plan: &GraspPlan, hand: &Hand, view: Viewpoint, with_hand: bool) -> RgbImage {
    let rec = &plan.reconstruction;
    let t = &plan.trajectory;
    let centre = rec.center_of_mass;
    let radius = radius_round(
        &centre,
        rec.surface
            .vertices
            .iter()
            .copied()
            .chain(t.samples.iter().flat_map(|s| s.points.iter().copied())),
    );
    let mut c = Canvas::framing(WIDTH, HEIGHT, centre, radius, view.azimuth, view.elevation);
    c.surface(&rec.surface, SURFACE);
    let g = &plan.grasp;
    // the plane and c_m first: they tint the surface, not the paths drawn over them
    if g.contacts.len() >= 3 {
        let centroid = g.contacts.iter().sum::<Vec3>() / g.contacts.len() as f64;
        let polygon = ordered_polygon(&g.contacts, &g.plane.normal, &centroid);
        let mut vertices = vec![centroid];
        vertices.extend(polygon.iter().map(|p| centroid + (p - centroid) * 1.25));
        let n = polygon.len() as u32;
        let triangles = (0..n).map(|k| [0, 1 + k, 1 + (k + 1) % n]).collect();
        c.overlay(&Mesh::single(vertices, triangles), PLANE, 0.25);
    }
    let cm_dot = ellipsoid_at(
        rec.center_of_mass,
        Vec3::repeat(radius * 0.035),
        Rotation3::identity(),
        12,
    );
    c.overlay(&cm_dot, CENTRE, 0.9);
    let (approach, closing): (Vec<_>, Vec<_>) =
        t.samples.iter().partition(|s| s.t < t.closing_start);
    for i in 0..g.contacts.len() {
        let planned: Vec<Vec3> = plan
            .history
            .iter()
            .filter_map(|h| h.contacts.get(i).copied())
            .collect();
        c.polyline(&planned, YELLOW, 1.5);
        for p in &planned {
            c.dot(p, YELLOW, 4.0);
        }
        let pts = |v: &[&crate::trajectory::TrajectorySample]| -> Vec<Vec3> {
            v.iter().map(|s| s.points[i]).collect()
        };
        let mut closing_pts = pts(&closing);
        if let Some(last) = approach.last() {
            closing_pts.insert(0, last.points[i]);
        }
        c.polyline(&pts(&approach), GREEN, 2.5);
        c.polyline(&closing_pts, RED, 3.0);
        c.segment(
            &g.contacts[i],
            &(g.contacts[i] + g.normals[i] * radius * 0.3),
            NORMAL,
            2.0,
        );
        c.marker(&g.contacts[i], RED, 8.0);
    }
    if with_hand {
        for finger in closed_fingers(plan, hand) {
            c.surface_blended(&finger, FINGER, 0.55);
        }
    }
    c.image()
}

/// `points` in their angular order about `centre` in the plane with unit `normal`.
fn ordered_polygon(points: &[Vec3], normal: &Vec3, centre: &Vec3) -> Vec<Vec3> {
    let Some(u) = (points[0] - centre).try_normalize(1e-12) else {
        return points.to_vec();
    };
    let v = normal.cross(&u);
    let mut sorted: Vec<(f64, Vec3)> = points
        .iter()
        .map(|p| {
            let d = p - centre;
            (d.dot(&v).atan2(d.dot(&u)), *p)
        })
        .collect();
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0));
    sorted.into_iter().map(|(_, p)| p).collect()
}

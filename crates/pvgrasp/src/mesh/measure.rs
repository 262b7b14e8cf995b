//! Measures of meshes: enclosed volume, volume centroid and surface samples.

use super::{Mesh, Solid};
use crate::rng::SplitMix64;
use crate::Vec3;
use std::ops::Range;

/// Six times the signed volume enclosed by `triangles` (indices into `vertices`, m), and 24
/// times its first moment (divergence theorem).
fn six_signed_volume(vertices: &[Vec3], triangles: &[[u32; 3]]) -> (f64, Vec3) {
    let mut v6 = 0.0;
    let mut m24 = Vec3::zeros();
    for t in triangles {
        let [a, b, c] = t.map(|i| vertices[i as usize]);
        let d = a.dot(&b.cross(&c));
        v6 += d;
        m24 += d * (a + b + c);
    }
    (v6, m24)
}

/// Signed volume enclosed by one part (m³): positive when wound counter-clockwise outside.
pub fn signed_volume_of_part(mesh: &Mesh, range: Range<usize>) -> f64 {
    six_signed_volume(&mesh.vertices, &mesh.triangles[range]).0 / 6.0
}

/// Volume (m³) and volume centroid (m) of a single closed surface, by the divergence theorem.
/// Exact for a closed surface of any orientation; meaningless for an open one.
pub fn closed_surface_volume_centroid(mesh: &Mesh, range: Range<usize>) -> (f64, Vec3) {
    closed_triangles_volume_centroid(&mesh.vertices, &mesh.triangles[range])
}

/// [`closed_surface_volume_centroid`] of the closed surface of `triangles` (indices into
/// `vertices`, m), without a [`Mesh`] of them.
pub fn closed_triangles_volume_centroid(vertices: &[Vec3], triangles: &[[u32; 3]]) -> (f64, Vec3) {
    let (v6, m24) = six_signed_volume(vertices, triangles);
    if v6 == 0.0 {
        return (0.0, Vec3::zeros());
    }
    (v6.abs() / 6.0, m24 / (4.0 * v6))
}

/// Volume (m³) and volume centroid (m) of the solid a mesh bounds (the union of its parts).
///
/// A single part is measured exactly by the divergence theorem. A union of overlapping parts is
/// integrated over vertical columns: each column's inside intervals along z are exact
/// (crossings of the column with every part, paired in order, then merged across parts); the xy
/// plane is sampled at `columns` cells along the longer side (midpoint rule).
pub fn volume_centroid(mesh: &Mesh, columns: usize) -> (f64, Vec3) {
    if mesh.parts.len() == 1 {
        return closed_surface_volume_centroid(mesh, mesh.parts[0].clone());
    }
    column_volume_centroid(mesh, columns)
}

/// The column integration of [`volume_centroid`], for any number of parts.
pub fn column_volume_centroid(mesh: &Mesh, columns: usize) -> (f64, Vec3) {
    let bb = mesh.aabb();
    let ext = bb.extent();
    let h = ext.x.max(ext.y) / columns.max(1) as f64;
    let nx = ((ext.x / h).ceil() as usize).max(1) + 1;
    let ny = ((ext.y / h).ceil() as usize).max(1) + 1;
    // A tiny irrational offset keeps column centres off mesh edges and vertices of grid-aligned
    // meshes, where a crossing would be counted twice or not at all.
    let x0 = bb.min.x - 0.5 * h + h * 0.000_314_159;
    let y0 = bb.min.y - 0.5 * h + h * 0.000_271_828;
    let centre = |i: usize, j: usize| (x0 + (i as f64 + 0.5) * h, y0 + (j as f64 + 0.5) * h);
    let mut intervals: Vec<(usize, f64, f64)> = Vec::new();
    let mut crossings: Vec<(usize, f64)> = Vec::new();
    for range in &mesh.parts {
        crossings.clear();
        for t in range.clone() {
            let [a, b, c] = mesh.corners(t);
            let area = (b.x - a.x) * (c.y - a.y) - (c.x - a.x) * (b.y - a.y);
            if area.abs() < 1e-18 {
                continue;
            }
            let lo = a.inf(&b).inf(&c);
            let hi = a.sup(&b).sup(&c);
            let i0 = (((lo.x - x0) / h - 0.5).ceil().max(0.0)) as usize;
            let i1 = (((hi.x - x0) / h - 0.5).floor().min((nx - 1) as f64)) as isize;
            let j0 = (((lo.y - y0) / h - 0.5).ceil().max(0.0)) as usize;
            let j1 = (((hi.y - y0) / h - 0.5).floor().min((ny - 1) as f64)) as isize;
            for j in j0 as isize..=j1 {
                for i in i0 as isize..=i1 {
                    let (px, py) = centre(i as usize, j as usize);
                    let w0 = ((b.x - px) * (c.y - py) - (c.x - px) * (b.y - py)) / area;
                    let w1 = ((c.x - px) * (a.y - py) - (a.x - px) * (c.y - py)) / area;
                    let w2 = 1.0 - w0 - w1;
                    if w0 >= 0.0 && w1 >= 0.0 && w2 >= 0.0 {
                        let z = w0 * a.z + w1 * b.z + w2 * c.z;
                        crossings.push((j as usize * nx + i as usize, z));
                    }
                }
            }
        }
        crossings.sort_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
        for group in crossings.chunk_by(|p, q| p.0 == q.0) {
            if group.len() % 2 == 0 {
                for pair in group.chunks_exact(2) {
                    intervals.push((pair[0].0, pair[0].1, pair[1].1));
                }
            }
        }
    }
    intervals.sort_by(|p, q| p.0.cmp(&q.0).then(p.1.total_cmp(&q.1)));
    let (mut vol, mut moment) = (0.0, Vec3::zeros());
    for group in intervals.chunk_by(|p, q| p.0 == q.0) {
        let col = group[0].0;
        let (px, py) = centre(col % nx, col / nx);
        let mut add = |z0: f64, z1: f64| {
            let len = z1 - z0;
            vol += len;
            moment += Vec3::new(px * len, py * len, 0.5 * (z1 * z1 - z0 * z0));
        };
        let (mut s, mut e) = (group[0].1, group[0].2);
        for &(_, z0, z1) in &group[1..] {
            if z0 > e {
                add(s, e);
                s = z0;
            }
            e = e.max(z1);
        }
        add(s, e);
    }
    if vol == 0.0 {
        return (0.0, Vec3::zeros());
    }
    (vol * h * h, moment / vol)
}

/// A point on the object's surface with its outward unit normal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfaceSample {
    /// Position (m).
    pub point: Vec3,
    /// Outward unit normal of the triangle it lies on.
    pub normal: Vec3,
}

/// `n` points drawn uniformly (by area) on the surface of the solid the mesh bounds.
///
/// For a union of parts, points of one part that lie inside another part are not on the
/// object's surface and are rejected. Deterministic for a given `seed`.
pub fn sample_surface(mesh: &Mesh, n: usize, seed: u64) -> Vec<SurfaceSample> {
    let normals = mesh.face_normals();
    let mut cumulative = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0;
    for t in 0..mesh.triangles.len() {
        let [a, b, c] = mesh.corners(t);
        total += 0.5 * (b - a).cross(&(c - a)).norm();
        cumulative.push(total);
    }
    let part_of: Vec<usize> = {
        let mut p = vec![0; mesh.triangles.len()];
        for (k, r) in mesh.parts.iter().enumerate() {
            p[r.clone()].fill(k);
        }
        p
    };
    let solid = if mesh.parts.len() > 1 {
        Solid::new(mesh).ok()
    } else {
        None
    };
    let mut rng = SplitMix64::new(seed);
    let mut out = Vec::with_capacity(n);
    let mut attempts = 0;
    while out.len() < n && attempts < 50 * n + 1000 && total > 0.0 {
        attempts += 1;
        let r = rng.next_f64() * total;
        let t = cumulative
            .partition_point(|&c| c < r)
            .min(mesh.triangles.len() - 1);
        let [a, b, c] = mesh.corners(t);
        let (mut u, mut v) = (rng.next_f64(), rng.next_f64());
        if u + v > 1.0 {
            (u, v) = (1.0 - u, 1.0 - v);
        }
        let p = a + u * (b - a) + v * (c - a);
        if let Some(s) = &solid {
            let own = part_of[t];
            if (0..s.part_count()).any(|k| k != own && s.part_contains(k, &p)) {
                continue;
            }
        }
        out.push(SurfaceSample {
            point: p,
            normal: normals[t],
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin;

    #[test]
    fn divergence_and_column_volumes_agree_with_the_analytic_box() {
        let m = builtin::cuboid(Vec3::new(0.04, 0.03, 0.02));
        let (v, c) = volume_centroid(&m, 200);
        assert!((v - 0.04 * 0.03 * 0.02).abs() < 1e-12);
        assert!((c - Vec3::new(0.0, 0.0, 0.01)).norm() < 1e-12);
        let (vc, cc) = column_volume_centroid(&m, 400);
        assert!((vc / v - 1.0).abs() < 0.01, "{vc} vs {v}");
        assert!((cc - c).norm() < 2e-4);
    }

    #[test]
    fn overlapping_parts_are_not_counted_twice() {
        let a = builtin::cuboid(Vec3::new(0.04, 0.04, 0.04));
        let b = builtin::cuboid(Vec3::new(0.04, 0.04, 0.04)).translated(Vec3::new(0.02, 0.0, 0.0));
        let (v, c) = volume_centroid(&Mesh::union([a, b]), 600);
        let exact = 0.06 * 0.04 * 0.04;
        assert!((v / exact - 1.0).abs() < 0.01, "{v} vs {exact}");
        assert!((c - Vec3::new(0.01, 0.0, 0.02)).norm() < 3e-4, "{c}");
    }

    #[test]
    fn samples_lie_on_the_union_surface_only() {
        let a = builtin::sphere(0.03, 48);
        let b = builtin::sphere(0.03, 48).translated(Vec3::new(0.03, 0.0, 0.0));
        let m = Mesh::union([a, b]);
        let solid = Solid::new(&m).unwrap();
        let samples = sample_surface(&m, 2000, 1);
        assert_eq!(samples.len(), 2000);
        for s in samples {
            // not inside the other sphere: stepping out along the normal leaves the solid
            assert!(
                !solid.contains(&(s.point + 1e-4 * s.normal)),
                "{:?}",
                s.point
            );
        }
    }
}

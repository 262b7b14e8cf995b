//! Point queries on the solid a [`Mesh`] bounds: inside tests and distances (parry3d).

use super::{measure, Mesh};
use crate::Vec3;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::PointQuery;
use parry3d_f64::shape::{TriMesh, TriMeshFlags};

/// The solid bounded by a mesh: the union of the solids bounded by its parts.
///
/// Each part becomes a parry `TriMesh` with pseudo-normals, so that inside tests are robust on
/// closed oriented surfaces; a part wound inside-out (negative signed volume) is flipped first.
pub struct Solid {
    parts: Vec<TriMesh>,
}

fn pvec(p: &Vec3) -> PVec {
    PVec::new(p.x, p.y, p.z)
}

impl Solid {
    /// Builds the query structures for every part of `mesh`.
    pub fn new(mesh: &Mesh) -> Result<Self, String> {
        let mut parts = Vec::with_capacity(mesh.parts.len());
        for (k, range) in mesh.parts.iter().enumerate() {
            let flip = measure::signed_volume_of_part(mesh, range.clone()) < 0.0;
            let mut vertices = Vec::new();
            let mut map = std::collections::HashMap::new();
            let mut indices = Vec::with_capacity(range.len());
            for t in &mesh.triangles[range.clone()] {
                let mut tri = [0u32; 3];
                for (slot, &i) in tri.iter_mut().zip(t) {
                    *slot = *map.entry(i).or_insert_with(|| {
                        vertices.push(pvec(&mesh.vertices[i as usize]));
                        (vertices.len() - 1) as u32
                    });
                }
                if flip {
                    tri.swap(1, 2);
                }
                indices.push(tri);
            }
            let flags = TriMeshFlags::ORIENTED | TriMeshFlags::MERGE_DUPLICATE_VERTICES;
            let tm = TriMesh::with_flags(vertices, indices, flags)
                .map_err(|e| format!("part {k} is not a usable closed surface: {e}"))?;
            parts.push(tm);
        }
        Ok(Self { parts })
    }

    /// Whether `p` (m, world frame) lies inside any part.
    pub fn contains(&self, p: &Vec3) -> bool {
        let q = pvec(p);
        self.parts.iter().any(|m| m.contains_local_point(q))
    }

    /// Whether `p` lies inside part `k`.
    pub fn part_contains(&self, k: usize, p: &Vec3) -> bool {
        self.parts[k].contains_local_point(pvec(p))
    }

    /// The number of parts.
    pub fn part_count(&self) -> usize {
        self.parts.len()
    }

    /// Signed distance from `p` to the object's surface (m): positive outside, negative inside.
    ///
    /// Outside the object this is exact (the nearest point of any part's surface). Inside, it is
    /// the deepest containing part's depth, a lower bound on the true depth below the union's
    /// surface (exact for single-part meshes).
    pub fn signed_distance(&self, p: &Vec3) -> f64 {
        let q = pvec(p);
        let mut outside = f64::INFINITY;
        let mut depth: f64 = 0.0;
        let mut inside = false;
        for m in &self.parts {
            let proj = m.project_local_point(q, false);
            let d = (proj.point - q).length();
            if proj.is_inside {
                inside = true;
                depth = depth.max(d);
            } else {
                outside = outside.min(d);
            }
        }
        if inside {
            -depth
        } else {
            outside
        }
    }

    /// Unsigned distance from `p` to the surface (m); see [`Solid::signed_distance`].
    pub fn distance_to_surface(&self, p: &Vec3) -> f64 {
        self.signed_distance(p).abs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin;

    #[test]
    fn sphere_queries_match_the_analytic_sphere() {
        let m = builtin::sphere(0.05, 64);
        let s = Solid::new(&m).unwrap();
        let c = Vec3::new(0.0, 0.0, 0.05);
        assert!(s.contains(&c));
        assert!(!s.contains(&Vec3::new(0.0, 0.0, 0.11)));
        // a 64-segment UV sphere sags by at most r(1 - cos(pi/64)) ~ 0.06 mm
        let d = s.signed_distance(&(c + Vec3::new(0.08, 0.0, 0.0)));
        assert!((d - 0.03).abs() < 1e-4, "{d}");
        let d = s.signed_distance(&(c + Vec3::new(0.0, 0.02, 0.0)));
        assert!((d + 0.03).abs() < 1e-4, "{d}");
    }

    #[test]
    fn union_contains_points_of_every_part_and_inverted_parts_work() {
        let a = builtin::cuboid(Vec3::new(0.02, 0.02, 0.02));
        let mut b =
            builtin::cuboid(Vec3::new(0.02, 0.02, 0.02)).translated(Vec3::new(0.03, 0.0, 0.0));
        for t in &mut b.triangles {
            t.swap(1, 2); // wound inside-out
        }
        let s = Solid::new(&Mesh::union([a, b])).unwrap();
        assert!(s.contains(&Vec3::new(0.0, 0.0, 0.01)));
        assert!(s.contains(&Vec3::new(0.03, 0.0, 0.01)));
        assert!(!s.contains(&Vec3::new(0.015, 0.0, 0.01)));
    }
}

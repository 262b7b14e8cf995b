//! Queries on the surface at rest: closest points with interpolated normals (the
//! refinement's moves), and the standoff along a normal that keeps a point δ_f from the whole
//! surface (the fingertips' targets).

use crate::membrane::Snapshot;
use crate::Vec3;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::TriMesh;

/// Closest points, interpolated normals and distances on a membrane snapshot.
pub(super) struct SurfaceQuery {
    mesh: TriMesh,
    snap: Snapshot,
}

impl SurfaceQuery {
    pub(super) fn new(snap: &Snapshot) -> Option<Self> {
        let vertices = snap
            .positions
            .iter()
            .map(|p| PVec::new(p.x, p.y, p.z))
            .collect();
        let mesh = TriMesh::new(vertices, snap.grid.triangles().to_vec()).ok()?;
        Some(Self {
            mesh,
            snap: snap.clone(),
        })
    }

    /// The membrane step of the snapshot queried.
    pub(super) fn step(&self) -> usize {
        self.snap.step
    }

    /// The surface point closest to `p` (m), its interpolated outward normal and the nearest
    /// grid point of its triangle.
    pub(super) fn project(&self, p: &Vec3) -> (Vec3, Vec3, usize) {
        let (proj, (tri, location)) = self
            .mesh
            .project_local_point_and_get_location(PVec::new(p.x, p.y, p.z), false);
        let t = self.snap.grid.triangles()[tri as usize];
        let w = location.barycentric_coordinates().unwrap_or([1.0 / 3.0; 3]);
        let normal: Vec3 = (0..3)
            .map(|k| self.snap.normals[t[k] as usize] * w[k])
            .sum();
        let nearest = (0..3)
            .max_by(|&a, &b| w[a].total_cmp(&w[b]))
            .map_or(t[0], |k| t[k]) as usize;
        let q = proj.point;
        (
            Vec3::new(q.x, q.y, q.z),
            normal
                .try_normalize(1e-12)
                .unwrap_or(self.snap.normals[nearest]),
            nearest,
        )
    }

    /// The distance from `p` to the surface (m).
    fn distance(&self, p: &Vec3) -> f64 {
        self.mesh
            .distance_to_local_point(PVec::new(p.x, p.y, p.z), false)
    }

    /// The offset t ≥ `delta` (m) along the unit normal `v` at the surface point `p` at which
    /// p + t v is `delta` from the whole surface: `delta` where the surface is smooth, more at
    /// a crease (there the point `delta` along the averaged normal comes nearer the faces
    /// beside it), at most 2 `delta`; to 0.1 mm.
    pub(super) fn standoff(&self, p: &Vec3, v: &Vec3, delta: f64) -> f64 {
        let short = |t: f64| self.distance(&(p + v * t)) < delta - 1e-4;
        if !short(delta) {
            return delta;
        }
        let (mut lo, mut hi) = (delta, delta);
        while short(hi) {
            lo = hi;
            hi += 0.25 * delta;
            if hi > 2.0 * delta {
                return 2.0 * delta;
            }
        }
        while hi - lo > 1e-4 {
            let mid = 0.5 * (lo + hi);
            if short(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        hi
    }
}

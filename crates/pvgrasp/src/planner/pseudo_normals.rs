//! The angle-weighted pseudo-normals of the surface's vertices and edges (Bærentzen and Aanæs
//! 2005), by which a closest-point query tells whether the point asked lies inside the
//! surface: behind the pseudo-normal of the face, edge or vertex nearest it.
//!
//! parry makes the same with `TriMeshFlags::ORIENTED`, from two hash maps of the edges: 0.74–0.98
//! ms on the teddy's surface at rest, on the parallel plan's critical path (the planner and the
//! trajectory wait for the surface's queries). Here they come from the grid's own adjacency
//! (each point's triangles, `Grid::incident`) with parry's operations in parry's order, so
//! that they are the same to the bit, and `SurfaceQuery` asks parry for its tree alone.

use crate::membrane::Grid;
use crate::Vec3;
use parry3d_f64::math::{Vector as PVec, VectorExt};
use parry3d_f64::shape::{TriMesh, Triangle, TrianglePointLocation};

/// Each vertex's pseudo-normal, and each triangle's edges' (edge i from its vertex i to its
/// vertex i + 1 mod 3, as parry's `TrianglePointLocation::OnEdge(i, _)` counts them).
pub(super) struct PseudoNormals {
    pub(super) vertices: Vec<PVec>,
    pub(super) edges: Vec<[PVec; 3]>,
}

impl PseudoNormals {
    /// The pseudo-normals of the surface of `grid` through `positions` (m): a vertex's, its
    /// triangles' unit normals times their angles there, summed in the order of the triangles;
    /// an edge's, its (one or two) triangles' unit normals summed in their order. A triangle
    /// without a normal (no area) adds nothing.
    pub(super) fn new(grid: &Grid, positions: &[Vec3]) -> Self {
        let triangles = grid.triangles();
        let at = |i: u32| {
            let p = positions[i as usize];
            PVec::new(p.x, p.y, p.z)
        };
        let corners = |t: &[u32; 3]| t.map(at);
        let normals: Vec<Option<PVec>> = triangles
            .iter()
            .map(|t| {
                let [a, b, c] = corners(t);
                Triangle::new(a, b, c).normal()
            })
            .collect();
        let mut vertices = vec![PVec::ZERO; positions.len()];
        for (t, n) in triangles.iter().zip(&normals) {
            let Some(n) = n else { continue };
            let [a, b, c] = corners(t);
            let angles = [
                (b - a).angle(c - a),
                (a - b).angle(c - b),
                (b - c).angle(a - c),
            ];
            for (&v, angle) in t.iter().zip(angles) {
                vertices[v as usize] += *n * angle;
            }
        }
        // an edge's triangles: those of its first vertex that hold its second, in order
        let edge = |a: u32, b: u32| {
            let mut sum = PVec::ZERO;
            for &u in grid.incident(a as usize) {
                if triangles[u as usize].contains(&b) {
                    if let Some(n) = normals[u as usize] {
                        sum += n;
                    }
                }
            }
            sum
        };
        let edges = triangles
            .iter()
            .map(|&[a, b, c]| [edge(a, b), edge(b, c), edge(c, a)])
            .collect();
        Self { vertices, edges }
    }

    /// Whether `point` lies inside `mesh` (the grid's triangles, these pseudo-normals'), by the
    /// pseudo-normal at `location` on its triangle `triangle` (on the face, the face's normal
    /// twice its area long), `projected` being its closest point there: as parry's `is_inside`
    /// with pseudo-normals.
    pub(super) fn inside(
        &self,
        mesh: &TriMesh,
        (triangle, location): (u32, &TrianglePointLocation),
        point: PVec,
        projected: PVec,
    ) -> bool {
        let normal = match *location {
            TrianglePointLocation::OnFace(..) | TrianglePointLocation::OnSolid => {
                mesh.triangle(triangle).scaled_normal()
            }
            TrianglePointLocation::OnEdge(i, _) => self.edges[triangle as usize][i as usize],
            TrianglePointLocation::OnVertex(i) => {
                self.vertices[mesh.indices()[triangle as usize][i as usize] as usize]
            }
        };
        (point - projected).dot(normal) <= 0.0
    }
}

//! Triangle meshes of objects, in metres.
//!
//! A [`Mesh`] is a set of closed triangle surfaces ("parts"); the object is the union of the
//! solids they bound, as in multi-part OBJ files whose `o` groups are overlapping convex pieces.
//! Loading ([`load`]), point queries ([`Solid`]), measures ([`measure`]) and the built-in
//! procedural objects ([`builtin`]) live in submodules.

pub mod builtin;
pub mod load;
pub mod measure;
mod solid;

pub use load::{load_mesh, write_ply};
pub use solid::Solid;

use crate::Vec3;
use std::ops::Range;
use std::path::PathBuf;

/// Why a mesh could not be loaded or used.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file could not be read or parsed.
    #[error("{path}: {message}")]
    Read { path: PathBuf, message: String },
    /// The file has an extension that is not OBJ, STL or PLY.
    #[error("{path}: unsupported mesh format (expected .obj, .stl or .ply)")]
    Format { path: PathBuf },
    /// The mesh parsed but its content is unusable.
    #[error("{path}: {message}")]
    Invalid { path: PathBuf, message: String },
}

/// A triangle mesh made of one or more closed parts.
///
/// `vertices` are in metres in the world frame (+z up, table at z = 0). Triangles are wound
/// counter-clockwise seen from outside where the source file is consistent; nothing here relies
/// on the winding except the signed-volume measure, which takes the absolute value per part.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions (m).
    pub vertices: Vec<Vec3>,
    /// Triangles as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
    /// Each part's range of indices into `triangles`; parts together cover all triangles.
    pub parts: Vec<Range<usize>>,
}

/// An axis-aligned box, in metres.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Aabb {
    pub min: Vec3,
    pub max: Vec3,
}

impl Aabb {
    /// The box's centre.
    pub fn center(&self) -> Vec3 {
        (self.min + self.max) * 0.5
    }
    /// The box's extent along x, y, z.
    pub fn extent(&self) -> Vec3 {
        self.max - self.min
    }
}

impl Mesh {
    /// A single-part mesh.
    pub fn single(vertices: Vec<Vec3>, triangles: Vec<[u32; 3]>) -> Self {
        let n = triangles.len();
        Self {
            vertices,
            triangles,
            parts: std::iter::once(0..n).collect(),
        }
    }

    /// The union of `meshes` as one mesh whose parts are all their parts.
    pub fn union(meshes: impl IntoIterator<Item = Mesh>) -> Self {
        let mut out = Mesh::default();
        for m in meshes {
            let v0 = out.vertices.len() as u32;
            let t0 = out.triangles.len();
            out.vertices.extend(m.vertices);
            out.triangles.extend(
                m.triangles
                    .iter()
                    .map(|t| [t[0] + v0, t[1] + v0, t[2] + v0]),
            );
            out.parts
                .extend(m.parts.into_iter().map(|r| r.start + t0..r.end + t0));
        }
        out
    }

    /// The three corners of triangle `t` (m).
    #[inline]
    pub fn corners(&self, t: usize) -> [Vec3; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// The axis-aligned bounding box of the vertices used by triangles.
    pub fn aabb(&self) -> Aabb {
        let mut min = Vec3::repeat(f64::INFINITY);
        let mut max = Vec3::repeat(f64::NEG_INFINITY);
        for t in &self.triangles {
            for &i in t {
                let v = self.vertices[i as usize];
                min = min.inf(&v);
                max = max.sup(&v);
            }
        }
        Aabb { min, max }
    }

    /// The mesh moved by `offset` (m).
    pub fn translated(mut self, offset: Vec3) -> Self {
        for v in &mut self.vertices {
            *v += offset;
        }
        self
    }

    /// The mesh scaled about the origin by `factor` per axis.
    pub fn scaled(mut self, factor: Vec3) -> Self {
        for v in &mut self.vertices {
            *v = v.component_mul(&factor);
        }
        self
    }

    /// The area-weighted outward normal of each triangle (unit length; zero for degenerate ones).
    pub fn face_normals(&self) -> Vec<Vec3> {
        (0..self.triangles.len())
            .map(|t| {
                let [a, b, c] = self.corners(t);
                (b - a)
                    .cross(&(c - a))
                    .try_normalize(0.0)
                    .unwrap_or_else(Vec3::zeros)
            })
            .collect()
    }

    /// Checks what every consumer relies on: at least one triangle, finite vertices, indices in
    /// range, and parts that cover the triangles. `source` names the mesh in the error.
    pub fn validate(&self, source: &std::path::Path) -> Result<(), MeshError> {
        let invalid = |message: String| MeshError::Invalid {
            path: source.to_path_buf(),
            message,
        };
        if self.triangles.is_empty() {
            return Err(invalid("the mesh has no triangles".into()));
        }
        if let Some(i) = self
            .vertices
            .iter()
            .position(|v| !v.iter().all(|c| c.is_finite()))
        {
            return Err(invalid(format!("vertex {i} has a non-finite coordinate")));
        }
        let n = self.vertices.len() as u32;
        if let Some(t) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&i| i >= n))
        {
            return Err(invalid(format!(
                "triangle {t} refers to a vertex beyond the {n} vertices of the file"
            )));
        }
        let covered: usize = self.parts.iter().map(|r| r.len()).sum();
        if covered != self.triangles.len() || self.parts.iter().any(|r| r.is_empty()) {
            return Err(invalid(
                "the mesh's parts do not cover its triangles".into(),
            ));
        }
        let ext = self.aabb().extent();
        if ext.max() <= 0.0 {
            return Err(invalid("the mesh has zero extent".into()));
        }
        if ext.max() > 10.0 {
            return Err(invalid(format!(
                "the mesh is {:.1} m across: meshes are read in metres (is it in millimetres?)",
                ext.max()
            )));
        }
        Ok(())
    }
}

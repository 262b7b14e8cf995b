//! Reading meshes from OBJ (tobj), STL (stl_io) and PLY (ply-rs-bw), and writing PLY.
//!
//! Coordinates are taken to be metres. In an OBJ file each `o`/`g` group is one part and the
//! object is the union of the parts; STL and PLY files are one part each.

use super::{Mesh, MeshError};
use crate::Vec3;
use ply_rs_bw::ply::{
    Addable, DefaultElement, ElementDef, Encoding, Ply, Property, PropertyDef, PropertyType,
    ScalarType,
};
use std::io::{BufReader, Cursor};
use std::path::Path;

/// Loads a mesh from `path`, choosing the parser by the file's extension (`.obj`, `.stl`,
/// `.ply`, any case), and validates it ([`Mesh::validate`]).
pub fn load_mesh(path: &Path) -> Result<Mesh, MeshError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let bytes = std::fs::read(path).map_err(|e| MeshError::Read {
        path: path.to_path_buf(),
        message: e.to_string(),
    })?;
    let mesh = match ext.as_deref() {
        Some("obj") => parse_obj(&bytes),
        Some("stl") => parse_stl(&bytes),
        Some("ply") => parse_ply(&bytes),
        _ => {
            return Err(MeshError::Format {
                path: path.to_path_buf(),
            })
        }
    }
    .map_err(|message| MeshError::Read {
        path: path.to_path_buf(),
        message,
    })?;
    mesh.validate(path)?;
    Ok(mesh)
}

/// Parses Wavefront OBJ text; every `o`/`g` group with faces becomes one part.
pub fn parse_obj(bytes: &[u8]) -> Result<Mesh, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = BufReader::new(Cursor::new(bytes));
    // Materials are irrelevant to geometry: a missing .mtl file is not an error.
    let (models, _) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| format!("not a valid OBJ file: {e}"))?;
    let parts = models.into_iter().filter_map(|m| {
        let p = &m.mesh.positions;
        if m.mesh.indices.is_empty() {
            return None;
        }
        let vertices = p
            .chunks_exact(3)
            .map(|c| Vec3::new(c[0] as f64, c[1] as f64, c[2] as f64))
            .collect();
        let triangles = m
            .mesh
            .indices
            .chunks_exact(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        Some(Mesh::single(vertices, triangles))
    });
    Ok(Mesh::union(parts))
}

/// Parses an ASCII or binary STL file as one part.
pub fn parse_stl(bytes: &[u8]) -> Result<Mesh, String> {
    let indexed = stl_io::read_stl(&mut Cursor::new(bytes))
        .map_err(|e| format!("not a valid STL file: {e}"))?;
    let vertices = indexed
        .vertices
        .iter()
        .map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let mut triangles = Vec::with_capacity(indexed.faces.len());
    for f in &indexed.faces {
        let t = f.vertices;
        let idx: Result<Vec<u32>, _> = t.iter().map(|&i| u32::try_from(i)).collect();
        let idx = idx.map_err(|_| "vertex index out of range".to_string())?;
        triangles.push([idx[0], idx[1], idx[2]]);
    }
    Ok(Mesh::single(vertices, triangles))
}

fn scalar(p: &Property) -> Option<f64> {
    Some(match *p {
        Property::Char(v) => v as f64,
        Property::UChar(v) => v as f64,
        Property::Short(v) => v as f64,
        Property::UShort(v) => v as f64,
        Property::Int(v) => v as f64,
        Property::UInt(v) => v as f64,
        Property::Float(v) => v as f64,
        Property::Double(v) => v,
        _ => return None,
    })
}

fn index_list(p: &Property) -> Option<Vec<i64>> {
    Some(match p {
        Property::ListChar(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListUChar(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListShort(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListUShort(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListInt(v) => v.iter().map(|&i| i as i64).collect(),
        Property::ListUInt(v) => v.iter().map(|&i| i as i64).collect(),
        _ => return None,
    })
}

/// Parses an ASCII or binary PLY file (elements `vertex` with x, y, z and `face` with
/// `vertex_indices` or `vertex_index`) as one part; polygons are split into triangle fans.
pub fn parse_ply(bytes: &[u8]) -> Result<Mesh, String> {
    let parser = ply_rs_bw::parser::Parser::<DefaultElement>::new();
    let ply = parser
        .read_ply(&mut Cursor::new(bytes))
        .map_err(|e| format!("not a valid PLY file: {e}"))?;
    let verts = ply
        .payload
        .get("vertex")
        .ok_or("the PLY file has no `vertex` element")?;
    let mut vertices = Vec::with_capacity(verts.len());
    for (i, v) in verts.iter().enumerate() {
        let c = |k: &str| v.get(k).and_then(scalar);
        match (c("x"), c("y"), c("z")) {
            (Some(x), Some(y), Some(z)) => vertices.push(Vec3::new(x, y, z)),
            _ => return Err(format!("vertex {i} lacks a numeric x, y or z property")),
        }
    }
    let faces = ply
        .payload
        .get("face")
        .ok_or("the PLY file has no `face` element")?;
    let mut triangles = Vec::with_capacity(faces.len());
    for (i, f) in faces.iter().enumerate() {
        let list = f
            .get("vertex_indices")
            .or_else(|| f.get("vertex_index"))
            .and_then(index_list)
            .ok_or_else(|| format!("face {i} lacks an integer list `vertex_indices`"))?;
        if list.len() < 3 {
            return Err(format!("face {i} has fewer than 3 vertices"));
        }
        let idx: Vec<u32> = list
            .iter()
            .map(|&k| u32::try_from(k).map_err(|_| format!("face {i} has a negative index")))
            .collect::<Result<_, _>>()?;
        for k in 1..idx.len() - 1 {
            triangles.push([idx[0], idx[k], idx[k + 1]]);
        }
    }
    Ok(Mesh::single(vertices, triangles))
}

/// Encodes `mesh` as a binary little-endian PLY file (float x, y, z; int vertex_indices),
/// with `comment` lines in the header.
pub fn ply_bytes(mesh: &Mesh, comments: &[&str]) -> Vec<u8> {
    let mut ply = Ply::<DefaultElement>::new();
    ply.header.encoding = Encoding::BinaryLittleEndian;
    ply.header
        .comments
        .extend(comments.iter().map(|c| c.to_string()));
    let mut vertex = ElementDef::new("vertex".to_string());
    for k in ["x", "y", "z"] {
        vertex.properties.add(PropertyDef::new(
            k.into(),
            PropertyType::Scalar(ScalarType::Float),
        ));
    }
    ply.header.elements.add(vertex);
    let mut face = ElementDef::new("face".to_string());
    face.properties.add(PropertyDef::new(
        "vertex_indices".into(),
        PropertyType::List(ScalarType::UChar, ScalarType::Int),
    ));
    ply.header.elements.add(face);
    let vs = mesh
        .vertices
        .iter()
        .map(|v| {
            let mut e = DefaultElement::new();
            e.insert("x".into(), Property::Float(v.x as f32));
            e.insert("y".into(), Property::Float(v.y as f32));
            e.insert("z".into(), Property::Float(v.z as f32));
            e
        })
        .collect();
    ply.payload.insert("vertex".into(), vs);
    let fs = mesh
        .triangles
        .iter()
        .map(|t| {
            let mut e = DefaultElement::new();
            e.insert(
                "vertex_indices".into(),
                Property::ListInt(t.iter().map(|&i| i as i32).collect()),
            );
            e
        })
        .collect();
    ply.payload.insert("face".into(), fs);
    let mut out = Vec::new();
    ply_rs_bw::writer::Writer::new()
        .write_ply(&mut out, &mut ply)
        .expect("writing a PLY file to memory cannot fail");
    out
}

/// Writes `mesh` to `path` as binary PLY (see [`ply_bytes`]).
pub fn write_ply(mesh: &Mesh, path: &Path) -> std::io::Result<()> {
    std::fs::write(
        path,
        ply_bytes(mesh, &["written by pvgrasp", "units: metres, +z up"]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin;

    #[test]
    fn obj_groups_become_parts() {
        let text = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n\
                    o b\nv 0 0 2\nv 1 0 2\nv 0 1 2\nv 0 0 3\nf 5 7 6\nf 5 6 8\nf 5 8 7\nf 6 7 8\n";
        let m = parse_obj(text.as_bytes()).unwrap();
        assert_eq!(m.parts.len(), 2);
        assert_eq!(m.triangles.len(), 8);
        assert_eq!(m.vertices.len(), 8);
    }

    #[test]
    fn ply_round_trip_keeps_geometry() {
        let m = builtin::sphere(0.04, 16);
        let back = parse_ply(&ply_bytes(&m, &[])).unwrap();
        assert_eq!(back.triangles, m.triangles);
        for (a, b) in back.vertices.iter().zip(&m.vertices) {
            assert!((a - b).norm() < 1e-7);
        }
    }

    #[test]
    fn stl_ascii_and_binary_parse() {
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                     vertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let m = parse_stl(ascii.as_bytes()).unwrap();
        assert_eq!(m.triangles.len(), 1);
        let mut bin = vec![0u8; 80];
        bin.extend(1u32.to_le_bytes());
        for f in [
            0.0f32, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0,
        ] {
            bin.extend(f.to_le_bytes());
        }
        bin.extend([0u8, 0]);
        let m = parse_stl(&bin).unwrap();
        assert_eq!(m.triangles.len(), 1);
        assert!((m.vertices.iter().map(|v| v.x).fold(0.0, f64::max) - 1.0).abs() < 1e-9);
    }

    #[test]
    fn malformed_files_are_errors() {
        assert!(parse_ply(b"ply\nformat ascii 1.0\nelement vertex 1\nend_header\n").is_err());
        assert!(parse_stl(b"solid x\nfacet normal 0 0").is_err());
        let m = parse_obj(b"v 0 0 0\nf 1 2 3\n");
        assert!(m.is_err() || m.unwrap().validate(Path::new("x.obj")).is_err());
    }
}

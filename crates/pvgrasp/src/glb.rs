//! A planned grasp as a 3-D scene file, `scene.glb` (binary glTF 2.0, written through the gltf
//! crate's JSON types), which any 3-D viewer opens: the final surface, each contact (a small
//! sphere) with its normal (a line of 2 cm), each fingertip's path, and the hand at its final
//! configuration (every finger's links and fingertip as ellipsoids round their capsules).
//!
//! The file keeps pvgrasp's world frame (metres, +z up) under one root node that turns it to
//! glTF's +y up, so that viewers show the table level.

use crate::grasp::GraspPlan;
use crate::hand::{capsules, Hand};
use crate::mesh::builtin::ellipsoid_at;
use crate::mesh::Mesh;
use crate::Vec3;
use gltf::json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use nalgebra::{Rotation3, Unit};

/// How an item's vertices are joined.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Shape {
    /// Triangles, three indices each.
    Triangles,
    /// Separate segments, two indices each.
    Lines,
    /// One polyline through the vertices in order.
    LineStrip,
}

/// One named, coloured item of the scene: vertices (m, world frame) and indices.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneItem {
    pub name: String,
    pub shape: Shape,
    pub positions: Vec<Vec3>,
    pub indices: Vec<u32>,
    /// Linear RGBA in [0, 1].
    pub color: [f32; 4],
}

impl SceneItem {
    /// A triangle mesh as an item.
    pub fn mesh(name: &str, mesh: &Mesh, color: [f32; 4]) -> Self {
        Self {
            name: name.into(),
            shape: Shape::Triangles,
            positions: mesh.vertices.clone(),
            indices: mesh.triangles.iter().flatten().copied().collect(),
            color,
        }
    }

    /// A polyline through `points` (m).
    pub fn polyline(name: &str, points: &[Vec3], color: [f32; 4]) -> Self {
        Self {
            name: name.into(),
            shape: Shape::LineStrip,
            positions: points.to_vec(),
            indices: (0..points.len() as u32).collect(),
            color,
        }
    }
}

const SURFACE: [f32; 4] = [0.75, 0.75, 0.78, 1.0];
const CONTACT: [f32; 4] = [0.9, 0.1, 0.1, 1.0];
const NORMAL: [f32; 4] = [0.1, 0.3, 0.9, 1.0];
const PATH: [f32; 4] = [0.1, 0.7, 0.2, 1.0];
const FINGER: [f32; 4] = [0.85, 0.6, 0.3, 1.0];

/// The items of `plan`'s scene, planned with `hand` (see the module documentation): the
/// surface, then per grasping finger its contact, normal, path and finger.
pub fn plan_scene(plan: &GraspPlan, hand: &Hand) -> Vec<SceneItem> {
    let mut items = vec![SceneItem::mesh(
        "surface",
        &plan.reconstruction.surface,
        SURFACE,
    )];
    let g = &plan.grasp;
    let t = &plan.trajectory;
    let fingers = closed_fingers(plan, hand);
    for (i, &f) in plan.hand_preshape.fingers.iter().enumerate() {
        let name = &hand.fingers[f].name;
        let r = hand.fingertip_radius * 0.4;
        let dot = ellipsoid_at(g.contacts[i], Vec3::repeat(r), Rotation3::identity(), 12);
        items.push(SceneItem::mesh(&format!("contact {name}"), &dot, CONTACT));
        items.push(SceneItem {
            name: format!("normal {name}"),
            shape: Shape::Lines,
            positions: vec![g.contacts[i], g.contacts[i] + g.normals[i] * 0.02],
            indices: vec![0, 1],
            color: NORMAL,
        });
        let path: Vec<Vec3> = t.samples.iter().map(|s| s.points[i]).collect();
        items.push(SceneItem::polyline(&format!("path {name}"), &path, PATH));
        if let Some(mesh) = fingers.get(i) {
            items.push(SceneItem::mesh(&format!("finger {name}"), mesh, FINGER));
        }
    }
    items
}

/// Each grasping finger of `plan`'s closed hand (the trajectory's last sample) as one mesh of
/// its links and fingertip, ellipsoids round the hand's collision capsules (m, world frame), in
/// contact order; none when the trajectory is empty.
pub fn closed_fingers(plan: &GraspPlan, hand: &Hand) -> Vec<Mesh> {
    let Some(s) = plan.trajectory.samples.last() else {
        return Vec::new();
    };
    plan.hand_preshape
        .fingers
        .iter()
        .enumerate()
        .map(|(i, &f)| {
            let parts = capsules(hand, f, &s.joints[i]).into_iter().map(|c| {
                let (a, b) = (
                    s.palm * nalgebra::Point3::from(c.a),
                    s.palm * nalgebra::Point3::from(c.b),
                );
                let axis = b - a;
                let turn = Unit::try_new(axis, 1e-9)
                    .and_then(|u| Rotation3::rotation_between(&Vec3::z(), &u))
                    .unwrap_or_else(Rotation3::identity);
                let semi = Vec3::new(c.radius, c.radius, 0.5 * axis.norm() + c.radius);
                ellipsoid_at((a.coords + b.coords) * 0.5, semi, turn, 12)
            });
            Mesh::union(parts.collect::<Vec<_>>())
        })
        .collect()
}

/// The items as a binary glTF file (see the module documentation).
pub fn write_glb(items: &[SceneItem]) -> Vec<u8> {
    let mut root = json::Root::default();
    let mut bin: Vec<u8> = Vec::new();
    let buffer = root.push(json::Buffer {
        byte_length: USize64(0),
        extensions: Default::default(),
        extras: Default::default(),
        name: None,
        uri: None,
    });
    let mut children = Vec::new();
    for item in items {
        let positions: Vec<[f32; 3]> = item
            .positions
            .iter()
            .map(|p| [p.x as f32, p.y as f32, p.z as f32])
            .collect();
        let (mut min, mut max) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in &positions {
            for k in 0..3 {
                min[k] = min[k].min(p[k]);
                max[k] = max[k].max(p[k]);
            }
        }
        if positions.is_empty() {
            (min, max) = ([0.0; 3], [0.0; 3]);
        }
        let view = |root: &mut json::Root, bin: &mut Vec<u8>, bytes: &[u8], target| {
            let offset = bin.len();
            bin.extend_from_slice(bytes);
            while !bin.len().is_multiple_of(4) {
                bin.push(0);
            }
            root.push(json::buffer::View {
                buffer,
                byte_length: USize64::from(bytes.len()),
                byte_offset: Some(USize64::from(offset)),
                byte_stride: None,
                extensions: Default::default(),
                extras: Default::default(),
                name: None,
                target: Some(Valid(target)),
            })
        };
        let pos_bytes: Vec<u8> = positions
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let pos_view = view(
            &mut root,
            &mut bin,
            &pos_bytes,
            json::buffer::Target::ArrayBuffer,
        );
        let idx_bytes: Vec<u8> = item.indices.iter().flat_map(|i| i.to_le_bytes()).collect();
        let idx_view = view(
            &mut root,
            &mut bin,
            &idx_bytes,
            json::buffer::Target::ElementArrayBuffer,
        );
        let accessor = |count: usize, view, ty, component, bounds: Option<([f32; 3], [f32; 3])>| {
            json::Accessor {
                buffer_view: Some(view),
                byte_offset: Some(USize64(0)),
                count: USize64::from(count),
                component_type: Valid(json::accessor::GenericComponentType(component)),
                extensions: Default::default(),
                extras: Default::default(),
                type_: Valid(ty),
                min: bounds.map(|b| json::Value::from(Vec::from(b.0))),
                max: bounds.map(|b| json::Value::from(Vec::from(b.1))),
                name: None,
                normalized: false,
                sparse: None,
            }
        };
        let pos = root.push(accessor(
            positions.len(),
            pos_view,
            json::accessor::Type::Vec3,
            json::accessor::ComponentType::F32,
            Some((min, max)),
        ));
        let idx = root.push(accessor(
            item.indices.len(),
            idx_view,
            json::accessor::Type::Scalar,
            json::accessor::ComponentType::U32,
            None,
        ));
        let material = root.push(json::Material {
            pbr_metallic_roughness: json::material::PbrMetallicRoughness {
                base_color_factor: json::material::PbrBaseColorFactor(item.color),
                metallic_factor: json::material::StrengthFactor(0.0),
                ..Default::default()
            },
            double_sided: true,
            name: Some(item.name.clone()),
            ..Default::default()
        });
        let mode = match item.shape {
            Shape::Triangles => json::mesh::Mode::Triangles,
            Shape::Lines => json::mesh::Mode::Lines,
            Shape::LineStrip => json::mesh::Mode::LineStrip,
        };
        let mesh = root.push(json::Mesh {
            extensions: Default::default(),
            extras: Default::default(),
            name: Some(item.name.clone()),
            primitives: vec![json::mesh::Primitive {
                attributes: [(Valid(json::mesh::Semantic::Positions), pos)]
                    .into_iter()
                    .collect(),
                extensions: Default::default(),
                extras: Default::default(),
                indices: Some(idx),
                material: Some(material),
                mode: Valid(mode),
                targets: None,
            }],
            weights: None,
        });
        children.push(root.push(json::Node {
            mesh: Some(mesh),
            name: Some(item.name.clone()),
            ..Default::default()
        }));
    }
    root.buffers[0].byte_length = USize64::from(bin.len());
    // pvgrasp's +z up to glTF's +y up: −90° about x
    let h = std::f32::consts::FRAC_1_SQRT_2;
    let world = root.push(json::Node {
        name: Some("world (metres, z up)".into()),
        rotation: Some(json::scene::UnitQuaternion([-h, 0.0, 0.0, h])),
        children: Some(children),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: Default::default(),
        extras: Default::default(),
        name: Some("pvgrasp".into()),
        nodes: vec![world],
    });
    root.scene = Some(scene);
    root.asset.generator = Some(format!("pvgrasp {}", env!("CARGO_PKG_VERSION")));
    let json_bytes = json::serialize::to_vec(&root).expect("a glTF root serialises");
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            // the writer fills in the length
            length: 0,
        },
        json: std::borrow::Cow::Owned(json_bytes),
        bin: Some(std::borrow::Cow::Owned(bin)),
    };
    glb.to_vec().expect("a GLB in memory")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_file_reads_back_with_every_item_and_vertex() {
        let sphere = crate::mesh::builtin::sphere(0.04, 16);
        let items = vec![
            SceneItem::mesh("surface", &sphere, SURFACE),
            SceneItem::polyline(
                "path",
                &[
                    Vec3::zeros(),
                    Vec3::new(0.0, 0.0, 0.1),
                    Vec3::new(0.1, 0.0, 0.1),
                ],
                PATH,
            ),
        ];
        let bytes = write_glb(&items);
        let g = gltf::Gltf::from_slice(&bytes).unwrap();
        assert_eq!(g.meshes().count(), 2);
        assert_eq!(g.nodes().count(), 3);
        let scene = g.default_scene().unwrap();
        let world = scene.nodes().next().unwrap();
        assert_eq!(world.children().count(), 2);
        let blob = g.blob.as_deref().unwrap();
        for (mesh, item) in g.meshes().zip(&items) {
            assert_eq!(mesh.name(), Some(item.name.as_str()));
            let p = mesh.primitives().next().unwrap();
            let reader = p.reader(|_| Some(blob));
            let read: Vec<[f32; 3]> = reader.read_positions().unwrap().collect();
            assert_eq!(read.len(), item.positions.len());
            for (a, b) in read.iter().zip(&item.positions) {
                assert!((a[0] as f64 - b.x).abs() < 1e-6 && (a[2] as f64 - b.z).abs() < 1e-6);
            }
            let indices: Vec<u32> = reader.read_indices().unwrap().into_u32().collect();
            assert_eq!(indices, item.indices);
        }
    }
}

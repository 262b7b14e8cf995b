//! Property tests of every parser: `transforms.json`, the OBJ, STL and PLY mesh readers and the
//! hand (hand.toml + URDF) never panic on arbitrary or corrupted input, and valid data
//! round-trips.

use proptest::prelude::*;
use pvgrasp::camera::{Camera, Intrinsics};
use pvgrasp::hand::Hand;
use pvgrasp::mesh::builtin;
use pvgrasp::mesh::load::{parse_obj, parse_ply, parse_stl, ply_bytes};
use pvgrasp::views::{parse_transforms, transforms_json, FrameSpec, Transforms};
use pvgrasp::Vec3;
use serde_json::Value;

fn json_value() -> impl Strategy<Value = Value> {
    let leaf = prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<f64>()
            .prop_filter("finite", |x| x.is_finite())
            .prop_map(|x| serde_json::json!(x)),
        any::<i32>().prop_map(|x| serde_json::json!(x)),
        "[a-z_/.0-9]{0,12}".prop_map(Value::String),
    ];
    leaf.prop_recursive(4, 64, 8, |inner| {
        let keys = prop_oneof![
            Just("frames".to_string()),
            Just("transform_matrix".to_string()),
            Just("file_path".to_string()),
            Just("fl_x".to_string()),
            Just("w".to_string()),
            Just("h".to_string()),
            Just("table_plane".to_string()),
            "[a-z_]{1,8}",
        ];
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(keys, inner, 0..6)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

fn valid_transforms(seed: u64, n: usize) -> Transforms {
    let i = Intrinsics::from_vertical_fov(320, 240, 0.7);
    let frames = (0..n)
        .map(|k| {
            let a = seed as f64 * 0.37 + k as f64 * 2.1;
            let eye = Vec3::new(0.3 * a.cos(), 0.3 * a.sin(), 0.1 + 0.02 * k as f64);
            FrameSpec {
                file_path: format!("images/{k:03}.png"),
                mask_path: None,
                camera: Camera::look_at(i, eye, Vec3::new(0.0, 0.0, 0.04)),
            }
        })
        .collect();
    Transforms {
        frames,
        table_plane: Some([0.0, 0.0, 1.0, 0.0]),
    }
}

fn mutate(mut bytes: Vec<u8>, edits: &[(usize, u8, u8)]) -> Vec<u8> {
    for &(pos, byte, kind) in edits {
        if bytes.is_empty() {
            bytes.push(byte);
            continue;
        }
        let p = pos % bytes.len();
        match kind % 3 {
            0 => bytes[p] = byte,
            1 => bytes.insert(p, byte),
            _ => {
                bytes.remove(p);
            }
        }
    }
    bytes
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn transforms_parser_never_panics_on_arbitrary_json(v in json_value()) {
        let _ = parse_transforms(&v.to_string());
    }

    #[test]
    fn transforms_parser_never_panics_on_corrupted_files(
        seed in 0u64..1000,
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..12),
    ) {
        let text = transforms_json(&valid_transforms(seed, 5), Default::default()).to_string();
        let bytes = mutate(text.into_bytes(), &edits);
        let _ = parse_transforms(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn valid_transforms_round_trip(seed in 0u64..1000, n in 3usize..20) {
        let t = valid_transforms(seed, n);
        let back = parse_transforms(&transforms_json(&t, Default::default()).to_string()).unwrap();
        prop_assert_eq!(back.frames.len(), n);
        let p = Vec3::new(0.01, -0.02, 0.05);
        for (a, b) in t.frames.iter().zip(&back.frames) {
            let (pa, pb) = (a.camera.project(&p).unwrap(), b.camera.project(&p).unwrap());
            prop_assert!((pa - pb).norm() < 1e-6);
        }
    }

    #[test]
    fn mesh_parsers_never_panic_on_arbitrary_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let _ = parse_obj(&bytes);
        let _ = parse_stl(&bytes);
        let _ = parse_ply(&bytes);
    }

    #[test]
    fn mesh_parsers_never_panic_on_corrupted_files(
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..10),
    ) {
        let m = builtin::cuboid(Vec3::new(0.02, 0.03, 0.04));
        let mut obj = String::new();
        for v in &m.vertices {
            obj += &format!("v {} {} {}\n", v.x, v.y, v.z);
        }
        for t in &m.triangles {
            obj += &format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1);
        }
        let _ = parse_obj(&mutate(obj.into_bytes(), &edits));
        let _ = parse_ply(&mutate(ply_bytes(&m, &[]), &edits));
        let mut stl = b"solid s\n".to_vec();
        for k in 0..m.triangles.len() {
            let c = m.corners(k);
            stl.extend(b"facet normal 0 0 1\nouter loop\n");
            for p in c {
                stl.extend(format!("vertex {} {} {}\n", p.x, p.y, p.z).bytes());
            }
            stl.extend(b"endloop\nendfacet\n");
        }
        stl.extend(b"endsolid s\n");
        let _ = parse_stl(&mutate(stl, &edits));
    }

    #[test]
    fn hand_loading_never_panics_on_corrupted_files(
        edits in prop::collection::vec((any::<usize>(), any::<u8>(), any::<u8>()), 1..6),
        which in 0u8..2,
    ) {
        let toml = include_str!("data/tri_hand/tri_hand.toml").as_bytes().to_vec();
        let urdf = include_str!("data/tri_hand/tri_hand.urdf").as_bytes().to_vec();
        let (toml, urdf) = if which == 0 {
            (mutate(toml, &edits), urdf)
        } else {
            (toml, mutate(urdf, &edits))
        };
        let toml = String::from_utf8_lossy(&toml).into_owned();
        let urdf = String::from_utf8_lossy(&urdf).into_owned();
        if let Ok(hand) = Hand::from_sources(&toml, "hand.toml", |_| Ok(urdf)) {
            // whatever loaded is usable: kinematics give finite numbers
            for (f, finger) in hand.fingers.iter().enumerate() {
                let q = finger.chain.mid_range();
                let p = hand.fingertip(f, &q);
                prop_assert!(p.iter().all(|v| v.is_finite()), "{}: {p}", finger.name);
            }
        }
    }
}

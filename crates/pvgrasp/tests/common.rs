//! Helpers shared by the integration tests.
#![allow(dead_code)]

use image::GrayImage;
use std::path::PathBuf;

/// The shared object corpus, or `None` (with a message) when `../shared` is absent.
pub fn corpus() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../../shared/objects");
    if dir.join("objects.json").exists() {
        Some(dir)
    } else {
        eprintln!("skipping: the object corpus ../shared/objects is not present");
        None
    }
}

/// (name, file, genus0) of every corpus object.
pub fn corpus_objects(dir: &std::path::Path) -> Vec<(String, PathBuf, bool)> {
    let text = std::fs::read_to_string(dir.join("objects.json")).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["objects"]
        .as_array()
        .unwrap()
        .iter()
        .map(|o| {
            (
                o["name"].as_str().unwrap().to_string(),
                dir.join(o["file"].as_str().unwrap()),
                o["genus0"].as_bool().unwrap(),
            )
        })
        .collect()
}

/// Every built-in object, by name.
pub fn builtin_meshes() -> Vec<(String, pvgrasp::mesh::Mesh)> {
    pvgrasp::mesh::builtin::NAMES
        .iter()
        .map(|n| (n.to_string(), pvgrasp::mesh::builtin::by_name(n).unwrap()))
        .collect()
}

/// The corpus objects in `dir` that `keep` (name, genus0) selects, loaded, in corpus order.
pub fn corpus_meshes(
    dir: &std::path::Path,
    keep: impl Fn(&str, bool) -> bool,
) -> Vec<(String, pvgrasp::mesh::Mesh)> {
    corpus_objects(dir)
        .into_iter()
        .filter(|(name, _, genus0)| keep(name, *genus0))
        .map(|(name, file, _)| {
            let mesh = pvgrasp::mesh::load_mesh(&file).unwrap();
            (name, mesh)
        })
        .collect()
}

/// A fresh temporary folder, unique within the process (tests run in parallel).
pub fn temp_dir(name: &str) -> PathBuf {
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let k = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let d = std::env::temp_dir().join(format!("pvgrasp-test-{}-{k}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Intersection over union of two masks (≥ 128 is object), written here independently of the
/// library.
pub fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    assert_eq!(a.dimensions(), b.dimensions());
    let (mut i, mut u) = (0u64, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (x, y) = (p.0[0] >= 128, q.0[0] >= 128);
        i += (x && y) as u64;
        u += (x || y) as u64;
    }
    i as f64 / u.max(1) as f64
}

/// The mask of a triangle mesh seen through one frame of a `transforms.json`, from first
/// principles: nerfstudio's convention (camera-to-world, OpenGL axes: the camera looks along
/// −z, +y up), pinhole projection u = cx + fx·x/(−z), v = cy − fy·y/(−z), and a pixel is object
/// when its centre (i + ½, j + ½) lies inside a projected triangle.
pub fn independent_mask(
    transforms: &serde_json::Value,
    frame: usize,
    vertices: &[[f64; 3]],
    triangles: &[[u32; 3]],
) -> GrayImage {
    let num = |k: &str| transforms[k].as_f64().unwrap();
    let (fx, fy, cx, cy) = (num("fl_x"), num("fl_y"), num("cx"), num("cy"));
    let (w, h) = (num("w") as usize, num("h") as usize);
    let m = &transforms["frames"][frame]["transform_matrix"];
    let at = |i: usize, j: usize| m[i][j].as_f64().unwrap();
    // world-to-camera: p_c = Rᵀ (p − t)
    let project = |p: &[f64; 3]| {
        let d = [p[0] - at(0, 3), p[1] - at(1, 3), p[2] - at(2, 3)];
        let c: Vec<f64> = (0..3)
            .map(|k| at(0, k) * d[0] + at(1, k) * d[1] + at(2, k) * d[2])
            .collect();
        assert!(c[2] < 0.0, "vertex behind the camera");
        [cx + fx * c[0] / -c[2], cy - fy * c[1] / -c[2]]
    };
    let uv: Vec<[f64; 2]> = vertices.iter().map(project).collect();
    let mut mask = GrayImage::new(w as u32, h as u32);
    for t in triangles {
        let [a, b, c] = t.map(|i| uv[i as usize]);
        let cross = |p: [f64; 2], q: [f64; 2], x: f64, y: f64| {
            (q[0] - p[0]) * (y - p[1]) - (q[1] - p[1]) * (x - p[0])
        };
        let lo_x = a[0].min(b[0]).min(c[0]).floor().max(0.0) as usize;
        let hi_x = (a[0].max(b[0]).max(c[0]).ceil() as usize).min(w);
        let lo_y = a[1].min(b[1]).min(c[1]).floor().max(0.0) as usize;
        let hi_y = (a[1].max(b[1]).max(c[1]).ceil() as usize).min(h);
        for j in lo_y..hi_y {
            for i in lo_x..hi_x {
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let (s0, s1, s2) = (cross(a, b, x, y), cross(b, c, x, y), cross(c, a, x, y));
                if (s0 >= 0.0 && s1 >= 0.0 && s2 >= 0.0) || (s0 <= 0.0 && s1 <= 0.0 && s2 <= 0.0) {
                    mask.put_pixel(i as u32, j as u32, image::Luma([255]));
                }
            }
        }
    }
    mask
}

/// The views written in `dir`, with their images and their masks.
pub fn load_with_masks(dir: &std::path::Path) -> pvgrasp::views::Views {
    pvgrasp::views::load(
        dir,
        pvgrasp::views::LoadOptions {
            masks: true,
            masks_only: false,
        },
    )
    .unwrap()
}

//! Every corpus object and built-in object: render with the acquisition procedure, write,
//! read back, segment from the images alone, and compare (issue: silhouettes at IoU ≥ 0.98
//! against the rendered masks; rendered masks at IoU ≥ 0.99 against an independent projection
//! of the mesh through the written transforms.json).

mod common;

use common::{
    builtin_meshes, corpus, corpus_meshes, independent_mask, iou, load_with_masks, temp_dir,
};
use pvgrasp::capture::{capture, CaptureOptions};
use pvgrasp::mesh::Mesh;
use pvgrasp::silhouette::{segment, SegmentOptions};
use rayon::prelude::*;

/// (min IoU segmented vs mask, min IoU mask vs independent projection)
fn check(name: &str, mesh: &Mesh) -> (f64, f64) {
    let dir = temp_dir(name);
    let cap = capture(mesh, &CaptureOptions::default()).unwrap_or_else(|e| panic!("{name}: {e}"));
    cap.write(&dir).unwrap();
    let views = load_with_masks(&dir);
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("transforms.json")).unwrap())
            .unwrap();
    let vertices: Vec<[f64; 3]> = mesh.vertices.iter().map(|v| [v.x, v.y, v.z]).collect();
    let (mut seg_min, mut proj_min) = (1.0f64, 1.0f64);
    for (k, f) in views.frames.iter().enumerate() {
        let mask = f.mask.as_ref().unwrap();
        let s = segment(f.image.as_ref().unwrap(), &SegmentOptions::default())
            .unwrap_or_else(|e| panic!("{name} frame {k}: {e}"));
        let q = iou(&s.mask, mask);
        let p = iou(
            mask,
            &independent_mask(&json, k, &vertices, &mesh.triangles),
        );
        if q < 0.98 || p < 0.99 {
            eprintln!("{name} frame {k}: segmented IoU {q:.4}, projection IoU {p:.4}");
        }
        seg_min = seg_min.min(q);
        proj_min = proj_min.min(p);
    }
    std::fs::remove_dir_all(&dir).ok();
    (seg_min, proj_min)
}

fn run_all(objects: Vec<(String, Mesh)>) {
    let results: Vec<(String, f64, f64)> = objects
        .par_iter()
        .map(|(name, mesh)| {
            let (s, p) = check(name, mesh);
            (name.clone(), s, p)
        })
        .collect();
    let mut failed = Vec::new();
    for (name, s, p) in &results {
        eprintln!("{name:>12}: min segmented IoU {s:.4}, min projection IoU {p:.4}");
        if *s < 0.98 || *p < 0.99 {
            failed.push(name.clone());
        }
    }
    assert!(failed.is_empty(), "below the bounds: {failed:?}");
}

#[test]
fn builtin_objects_segment_and_project_exactly() {
    run_all(builtin_meshes());
}

#[test]
fn corpus_objects_segment_and_project_exactly() {
    let Some(dir) = corpus() else { return };
    run_all(corpus_meshes(&dir, |_, _| true));
}

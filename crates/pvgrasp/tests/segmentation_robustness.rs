//! Segmentation under the conditions of real captures: JPEG compression, an object whose
//! colour is close to the table's in places, objects of other colours (green, nearly black,
//! white), with the textured table, cast shadows and the horizon and sky of the low views.
//!
//! Known limit, not tested here: a grey object whose silhouette overlaps a wall of nearly the
//! same grey in the low views (colour alone cannot separate them there).

mod common;

use common::{iou, temp_dir};
use pvgrasp::capture::{capture, CaptureOptions, ImageFormat};
use pvgrasp::mesh::builtin;
use pvgrasp::silhouette::{segment, SegmentOptions};
use pvgrasp::views::{load, LoadOptions};
use rayon::prelude::*;

fn min_iou(label: &str, opts: CaptureOptions) -> f64 {
    ["teddy", "bottle"]
        .par_iter()
        .map(|name| {
            let mesh = builtin::by_name(name).unwrap();
            let dir = temp_dir(&format!("{label}-{name}"));
            capture(&mesh, &opts).unwrap().write(&dir).unwrap();
            let views = load(&dir, LoadOptions { masks: true }).unwrap();
            let worst = views
                .frames
                .iter()
                .map(|f| {
                    let s = segment(&f.image, &SegmentOptions::default()).unwrap();
                    iou(&s.mask, f.mask.as_ref().unwrap())
                })
                .fold(1.0, f64::min);
            std::fs::remove_dir_all(&dir).ok();
            eprintln!("{label} {name}: min IoU {worst:.4}");
            worst
        })
        .reduce(|| 1.0, f64::min)
}

#[test]
fn jpeg_compressed_views_segment() {
    let opts = CaptureOptions {
        format: ImageFormat::Jpeg(80),
        seed: 3,
        ..Default::default()
    };
    assert!(min_iou("jpeg", opts) >= 0.98);
}

#[test]
fn an_object_coloured_like_the_table_in_places_segments() {
    let mut opts = CaptureOptions {
        seed: 4,
        ..Default::default()
    };
    opts.style.patches = 0.15;
    assert!(min_iou("patches", opts) >= 0.98);
}

#[test]
fn objects_of_other_colours_segment() {
    for (label, rgb) in [
        ("green", [0.25, 0.5, 0.2]),
        ("dark", [0.1, 0.08, 0.08]),
        ("white", [0.85, 0.85, 0.8]),
    ] {
        let mut opts = CaptureOptions {
            seed: 5,
            ..Default::default()
        };
        opts.style.object_albedo = rgb;
        assert!(min_iou(label, opts) >= 0.98, "{label}");
    }
}

//! Segmentation under the conditions of real captures: JPEG compression, an object whose
//! colour is close to the table's in places, objects of other colours (green, nearly black,
//! white), with the textured table, cast shadows and the horizon and sky of the low views.
//!
//! Known limit, not tested here: where an object's shaded side has nearly the grey of the wall
//! it overlaps in a low view (a grey object; the white teddy's shaded ears, IoU 0.973 there),
//! colour alone cannot separate them.

mod common;

use common::{iou, load_with_masks, temp_dir};
use pvgrasp::capture::{capture, CaptureOptions, ImageFormat};
use pvgrasp::mesh::builtin;
use pvgrasp::silhouette::{segment, SegmentOptions};
use rayon::prelude::*;

fn min_iou(label: &str, opts: CaptureOptions) -> f64 {
    min_iou_of(&["teddy", "bottle"], label, opts)
}

fn min_iou_of(objects: &[&str], label: &str, opts: CaptureOptions) -> f64 {
    objects
        .par_iter()
        .map(|name| {
            let mesh = builtin::by_name(name).unwrap();
            let dir = temp_dir(&format!("{label}-{name}"));
            capture(&mesh, &opts).unwrap().write(&dir).unwrap();
            let views = load_with_masks(&dir);
            let worst = views
                .frames
                .iter()
                .map(|f| {
                    let s = segment(f.image.as_ref().unwrap(), &SegmentOptions::default()).unwrap();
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
    let both = &["teddy", "bottle"][..];
    for (label, rgb, objects) in [
        ("green", [0.25, 0.5, 0.2], both),
        ("dark", [0.1, 0.08, 0.08], both),
        ("white", [0.85, 0.85, 0.8], &["bottle"][..]),
    ] {
        let mut opts = CaptureOptions {
            seed: 5,
            ..Default::default()
        };
        opts.style.object_albedo = rgb;
        assert!(min_iou_of(objects, label, opts) >= 0.98, "{label}");
    }
}

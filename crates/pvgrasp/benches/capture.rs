//! Speed of the first stage (§III-A): rendering 13 views of a ~5,000-triangle mesh at
//! 1280x960, segmenting them, and, for comparison, decoding them from PNG and JPEG. All on
//! one core (a one-thread rayon pool), as the targets are stated.

use criterion::{criterion_group, criterion_main, Criterion};
use pvgrasp::camera::Intrinsics;
use pvgrasp::capture::fast_png;
use pvgrasp::mesh::builtin;
use pvgrasp::render::{render, Scene, SceneStyle};
use pvgrasp::silhouette::{segment, SegmentOptions};
use pvgrasp::stations::StationLayout;
use pvgrasp::Vec3;
use std::hint::black_box;

fn one_core<T: Send>(f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(f)
}

fn views() -> (Scene, Vec<pvgrasp::camera::Camera>) {
    let mesh = builtin::bottle();
    assert!((4500..5500).contains(&mesh.triangles.len()));
    let scene = Scene::new(&mesh, SceneStyle::default());
    let i = Intrinsics::from_vertical_fov(1280, 960, 40f64.to_radians());
    let cams = StationLayout::paper13().cameras(i, Vec3::new(0.0, 0.0, 0.055), 0.26);
    (scene, cams)
}

fn benches(c: &mut Criterion) {
    let (scene, cams) = views();
    let mut g = c.benchmark_group("capture");
    g.sample_size(10);
    g.bench_function("render 13 views 1280x960 (5k triangles)", |b| {
        b.iter(|| {
            one_core(|| {
                cams.iter()
                    .enumerate()
                    .map(|(k, cam)| render(&scene, cam, k as u64))
                    .collect::<Vec<_>>()
            })
        })
    });
    g.bench_function("scene setup (shadow map, table texture)", |b| {
        let mesh = builtin::bottle();
        b.iter(|| black_box(Scene::new(&mesh, SceneStyle::default())))
    });
    let shots: Vec<_> = cams
        .iter()
        .enumerate()
        .map(|(k, cam)| render(&scene, cam, k as u64))
        .collect();
    let opts = SegmentOptions::default();
    g.bench_function("segment 13 views 1280x960", |b| {
        b.iter(|| {
            one_core(|| {
                shots
                    .iter()
                    .map(|s| segment(&s.image, &opts).unwrap())
                    .collect::<Vec<_>>()
            })
        })
    });
    let images: Vec<&image::RgbImage> = shots.iter().map(|s| &s.image).collect();
    let pngs = encode_all(&images, |img, out| img.write_with_encoder(fast_png(out)));
    let jpgs = encode_all(&images, |img, out| {
        img.write_with_encoder(image::codecs::jpeg::JpegEncoder::new_with_quality(out, 90))
    });
    for (label, files) in [("PNG", &pngs), ("JPEG", &jpgs)] {
        g.bench_function(format!("decode 13 {label} views 1280x960"), |b| {
            b.iter(|| {
                files
                    .iter()
                    .map(|p| image::load_from_memory(p).unwrap().to_rgb8())
                    .collect::<Vec<_>>()
            })
        });
    }
    g.finish();
}

/// Each image encoded in memory by `encode`.
fn encode_all(
    images: &[&image::RgbImage],
    encode: impl Fn(&image::RgbImage, &mut Vec<u8>) -> image::ImageResult<()>,
) -> Vec<Vec<u8>> {
    images
        .iter()
        .map(|img| {
            let mut out = Vec::new();
            encode(img, &mut out).unwrap();
            out
        })
        .collect()
}

criterion_group!(capture, benches);
criterion_main!(capture);

use pvgrasp::camera::Intrinsics;
use pvgrasp::mesh::builtin;
use pvgrasp::render::{render, Scene, SceneStyle};
use pvgrasp::silhouette::*;
use pvgrasp::stations::StationLayout;
fn main() {
    let mesh = builtin::teddy();
    let scene = Scene::new(&mesh, SceneStyle::default());
    let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
    let c = mesh.aabb().center();
    for (k, cam) in StationLayout::paper13().cameras(i, c, 0.3).iter().enumerate() {
        let v = render(&scene, cam, k as u64);
        v.image.save(format!("/tmp/v{k}.png")).unwrap(); 
        match segment(&v.image, &SegmentOptions::default()) {
            Ok(s) => { println!("{k}: iou {} thr {}", iou(&s.mask, &v.mask), s.threshold); let d = image::RgbImage::from_fn(s.mask.width(), s.mask.height(), |u, w| { let a = s.mask.get_pixel(u,w).0[0]; let b = v.mask.get_pixel(u,w).0[0]; image::Rgb([a, b, 0]) }); d.save(format!("/tmp/s{k}.png")).unwrap(); }
            Err(e) => println!("{k}: {e}"),
        }
    }
}
#[allow(dead_code)]
fn diff() {}

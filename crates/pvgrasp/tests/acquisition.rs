//! The acquisition procedure of §III finds the object and centres the camera sphere on it,
//! from the images alone.

use pvgrasp::capture::{capture, CaptureOptions};
use pvgrasp::mesh::builtin;
use pvgrasp::Vec3;

#[test]
fn the_sphere_is_centred_on_an_off_centre_object_and_every_view_contains_it() {
    let offset = Vec3::new(0.06, -0.04, 0.0);
    for name in ["bottle", "teddy", "box"] {
        let mesh = builtin::by_name(name).unwrap().translated(offset);
        let opts = CaptureOptions {
            size: (640, 480),
            ..Default::default()
        };
        let cap = capture(&mesh, &opts).unwrap();
        let a = &cap.acquisition;
        let bb = mesh.aabb();
        let xy_error = (a.centre.xy() - bb.center().xy()).norm();
        assert!(xy_error < 0.004, "{name}: P is {xy_error} m off in x, y");
        // P sits at the height of the widest section seen from above (a box: its top face)
        let z_ok = a.centre.z > 0.01 && a.centre.z <= bb.max.z + 0.006;
        assert!(z_ok, "{name}: P at height {}", a.centre.z);
        // the sphere keeps every camera clear of the object and every silhouette off the border
        assert!(
            a.radius > 1.5 * bb.extent().norm() / 2.0,
            "{name}: r = {}",
            a.radius
        );
        for s in &a.silhouettes {
            assert!(s.bbox.margin(640, 480) >= 16);
        }
        assert_eq!(a.cameras.len(), 13);
    }
}

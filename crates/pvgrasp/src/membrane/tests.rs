use super::*;
use crate::camera::Intrinsics;
use crate::fidelity::Stats;
use crate::mesh::{builtin, Solid};
use crate::render::{render, Scene, SceneStyle};
use crate::silhouette::from_mask;
use crate::stations::StationLayout;

fn setup(mesh: &Mesh) -> (VisualHull, Ellipsoid) {
    let scene = Scene::new(mesh, SceneStyle::default());
    let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
    let c = mesh.aabb().center();
    let mut hull_views = Vec::new();
    let mut boxes = Vec::new();
    for cam in StationLayout::paper13().cameras(i, c, 0.3) {
        let m = render(&scene, &cam, 0).mask;
        boxes.push((cam, from_mask(&m).unwrap().bbox));
        hull_views.push((cam, m));
    }
    let table = Some([0.0, 0.0, 1.0, 0.0]);
    let pre = crate::preshape::preshape(&boxes, table, 0.05).unwrap();
    (VisualHull::new(hull_views, table), pre.ellipsoid)
}

#[test]
fn the_grid_has_the_papers_size_and_topology() {
    let e = Ellipsoid {
        centre: Vec3::zeros(),
        axes: nalgebra::Matrix3::identity(),
        semi_axes: Vec3::new(0.05, 0.04, 0.03),
    };
    let m = Membrane::on_ellipsoid(&e, MembraneParams::default());
    assert_eq!(m.len(), 1523);
    assert_eq!(m.neighbours(0).len(), 39);
    assert!((1..m.len() - 1).all(|k| m.neighbours(k).len() == 4));
    // springs are symmetric
    for k in 0..m.len() {
        for &n in m.neighbours(k) {
            assert!(m.neighbours(n as usize).contains(&(k as u32)));
        }
    }
    // normals point outward and the mesh encloses the ellipsoid's volume
    for (p, n) in m.positions().iter().zip(m.normals()) {
        assert!(p.dot(&n) > 0.0);
    }
    let (v, _) = crate::mesh::measure::volume_centroid(&m.mesh(), 100);
    let exact = 4.0 / 3.0 * PI * 0.05 * 0.04 * 0.03;
    assert!((v / exact - 1.0).abs() < 0.02, "{v} vs {exact}");
}

/// Runs the membrane with `params` on the hull of `mesh` and checks the wrapping bound
/// (no point deeper than 0.5 mm in V) and convergence; returns the points' distances to V (m).
fn settle(mesh: &Mesh, params: MembraneParams) -> (Membrane, Stats) {
    let (hull, ellipsoid) = setup(mesh);
    let mut m = Membrane::on_ellipsoid(&ellipsoid, params);
    let out = m.run(&hull, |_| {});
    assert!(out.converged, "{out:?}");
    assert_eq!(m.len(), 1523);
    let signed: Vec<f64> = m
        .positions()
        .iter()
        .map(|p| hull.signed_distance(p))
        .collect();
    let deepest = signed.iter().fold(0.0f64, |a, &d| a.max(-d));
    assert!(deepest < 0.0005, "a point sits {deepest} m inside V");
    let to_hull = Stats::of(signed.iter().map(|d| d.max(0.0)).collect());
    eprintln!("{out:?}; deepest in V {deepest}; to V {to_hull:?}");
    (m, to_hull)
}

fn box_mesh() -> Mesh {
    builtin::cuboid(Vec3::new(0.06, 0.05, 0.07))
}

#[test]
fn the_membrane_settles_on_the_hull_of_a_box_and_wraps_it() {
    let mesh = box_mesh();
    let (m, to_hull) = settle(&mesh, MembraneParams::default());
    let solid = Solid::new(&mesh).unwrap();
    let (mut in_object, mut far): (f64, f64) = (0.0, 0.0);
    for p in m.positions() {
        in_object = in_object.max(-solid.signed_distance(p));
        far = far.max(solid.signed_distance(p));
    }
    assert!(
        in_object < 0.0005,
        "a point sits {in_object} m inside the object"
    );
    assert!(far < 0.01, "a point stays {far} m away from the object");
    // on a convex hull every point comes to rest on V's border (the estimate is good to about
    // a pixel, 0.4 mm here)
    assert!(to_hull.p95 < 0.0005, "{to_hull:?}");
    assert!(m.steps() < 200, "relaxation took {} sweeps", m.steps());
}

#[test]
fn the_papers_explicit_euler_also_settles_and_wraps() {
    let params = MembraneParams {
        integrator: Integrator::Euler,
        ..MembraneParams::default()
    };
    let (m, to_hull) = settle(&box_mesh(), params);
    // it stops a few points short of V along the box's edges (2.1 mm here; the relaxation
    // brings them to 0.24 mm)
    assert!(to_hull.p95 < 0.003, "{to_hull:?}");
    assert!(
        m.steps() > 1000,
        "explicit Euler at dt = 0.02 s takes thousands of steps"
    );
}

#[test]
fn attraction_follows_the_concavities_the_plain_membrane_bridges() {
    let mesh = builtin::teddy();
    let (_, plain) = settle(&mesh, MembraneParams::default());
    let params = MembraneParams {
        attraction: 0.01,
        ..MembraneParams::default()
    };
    let (_, attracted) = settle(&mesh, params);
    assert!(
        attracted.p95 < 0.5 * plain.p95,
        "attraction: p95 distance to V {} m, plain {} m",
        attracted.p95,
        plain.p95
    );
}

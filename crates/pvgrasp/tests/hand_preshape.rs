//! Hand preshaping (§III-C) on every object: from the preshape ellipsoid of its paper13 views,
//! an equilateral initial grasp (three fingers 120° apart, four 90° apart) that the built-in
//! hand reaches by IK within its joint limits, with no finger collision and every fingertip
//! above the table. Built-in objects always; the corpus when `../shared/objects` is present.

mod common;

use common::{builtin_meshes, corpus, corpus_meshes};
use pvgrasp::camera::Intrinsics;
use pvgrasp::hand::{fingers_collide, preshape_hand, Hand, PreshapeOptions};
use pvgrasp::mesh::{builtin, Mesh};
use pvgrasp::preshape::{preshape, Ellipsoid};
use pvgrasp::render::{render, Scene, SceneStyle};
use pvgrasp::silhouette::from_mask;
use pvgrasp::stations::StationLayout;
use pvgrasp::Vec3;
use rayon::prelude::*;
use std::f64::consts::TAU;

const TABLE: [f64; 4] = [0.0, 0.0, 1.0, 0.0];

fn ellipsoid_of(mesh: &Mesh) -> Ellipsoid {
    let scene = Scene::new(mesh, SceneStyle::default());
    let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
    let (lo, hi) = (mesh.aabb().min, mesh.aabb().max);
    let radius = 2.2 * (hi - lo).norm();
    let boxes: Vec<_> = StationLayout::paper13()
        .cameras(i, mesh.aabb().center(), radius)
        .into_iter()
        .map(|c| (c, from_mask(&render(&scene, &c, 0).mask).unwrap().bbox))
        .collect();
    preshape(&boxes, Some(TABLE), 0.05).unwrap().ellipsoid
}

/// Checks the preshape of `fingers` on `mesh`'s ellipsoid; returns a one-line summary.
fn check(hand: &Hand, name: &str, e: &Ellipsoid, fingers: &[usize]) -> String {
    let p = preshape_hand(hand, e, fingers, Some(TABLE), &PreshapeOptions::default())
        .unwrap_or_else(|err| panic!("{name}, {} fingers: {err}", fingers.len()));
    let n = fingers.len();
    // the grasp plane's centre: the ellipsoid's, moved toward the palm when it had to be
    let c = e.centre - p.approach * p.plane_offset;
    assert!(p.plane_offset >= 0.0);
    for (i, &f) in fingers.iter().enumerate() {
        let (a, b) = (p.contacts[i] - c, p.contacts[(i + 1) % n] - c);
        let angle = a.angle(&b);
        assert!(
            (angle - TAU / n as f64).abs() < 1e-6,
            "{name}: contacts {i} and {} are {angle} rad apart",
            (i + 1) % n
        );
        // coplanar, in the plane through the centre normal to the approach
        assert!(
            a.dot(&p.approach).abs() < 1e-9,
            "{name}: contact {i} off the grasp plane"
        );
        let tip = hand.fingertip_in_world(&p.palm, f, &p.joints[f]);
        let miss = (tip - p.targets[i]).norm();
        assert!(
            miss < 1e-4,
            "{name}: finger {f} misses its target by {miss} m"
        );
        assert!(
            tip.z > hand.fingertip_radius,
            "{name}: finger {f} below the table"
        );
        for (v, a) in p.joints[f].iter().zip(&hand.fingers[f].chain.actuated) {
            assert!(
                *v >= a.lower && *v <= a.upper,
                "{name}: finger {f} outside its limits"
            );
        }
    }
    let all: Vec<_> = (0..hand.fingers.len()).map(|f| (f, &p.joints[f])).collect();
    assert_eq!(fingers_collide(hand, &all), None, "{name}: fingers collide");
    format!(
        "{name:>12} {n} fingers: {} approach, plane {:.0} mm from the centre, palm at {:.3} m, \
         least manipulability {:.2}",
        if p.from_above {
            "from above (fallback)"
        } else {
            "major-axis"
        },
        p.plane_offset * 1e3,
        p.palm.translation.vector.z,
        p.manipulability
    )
}

fn run_all(objects: Vec<(String, Mesh)>) {
    let hand = Hand::builtin();
    let lines: Vec<String> = objects
        .par_iter()
        .flat_map_iter(|(name, mesh)| {
            let e = ellipsoid_of(mesh);
            [vec![0, 1, 2], vec![0, 1, 2, 3]]
                .into_iter()
                .map(move |f| (name.clone(), e, f))
        })
        .map(|(name, e, f)| check(&hand, &name, &e, &f))
        .collect();
    for l in lines {
        eprintln!("{l}");
    }
}

#[test]
fn builtin_objects_get_a_reachable_equilateral_preshape() {
    run_all(builtin_meshes());
}

#[test]
fn corpus_objects_get_a_reachable_equilateral_preshape() {
    let Some(dir) = corpus() else { return };
    run_all(corpus_meshes(&dir, |_, _| true));
}

#[test]
fn an_object_lying_on_its_side_falls_back_to_an_approach_from_above() {
    let hand = Hand::builtin();
    let lying = builtin::cuboid(Vec3::new(0.12, 0.05, 0.04));
    let e = ellipsoid_of(&lying);
    let p = preshape_hand(
        &hand,
        &e,
        &[0, 1, 2],
        Some(TABLE),
        &PreshapeOptions::default(),
    )
    .unwrap();
    assert!(p.from_above);
    assert!((p.approach + Vec3::z()).norm() < 1e-9);
}

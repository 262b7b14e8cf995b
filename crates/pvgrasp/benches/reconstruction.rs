//! Speed of reconstruction (§III-B, §IV) on the built-in teddy bear (n_s = 1,523, 13 masks of
//! 1280x960), on one core: preshaping from 13 boxes, building the visual hull, the membrane's
//! evolution to equilibrium (the default relaxation and the paper's explicit Euler), and the
//! whole reconstruction from silhouettes to surface, volume and c_m.

use criterion::{criterion_group, criterion_main, Criterion};
use pvgrasp::camera::Intrinsics;
use pvgrasp::membrane::{Integrator, Membrane, MembraneParams};
use pvgrasp::mesh::builtin;
use pvgrasp::preshape::preshape;
use pvgrasp::reconstruction::{reconstruct, ReconstructionOptions};
use pvgrasp::render::{render, Scene, SceneStyle};
use pvgrasp::silhouette::from_mask;
use pvgrasp::stations::StationLayout;
use pvgrasp::visual_hull::VisualHull;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let mesh = builtin::teddy();
    let scene = Scene::new(&mesh, SceneStyle::default());
    let i = Intrinsics::from_vertical_fov(1280, 960, 40f64.to_radians());
    let centre = mesh.aabb().center();
    let (mut masks, mut boxes, mut silhouettes) = (Vec::new(), Vec::new(), Vec::new());
    for cam in StationLayout::paper13().cameras(i, centre, 0.25) {
        let m = render(&scene, &cam, 0).mask;
        let s = from_mask(&m).unwrap();
        boxes.push((cam, s.bbox));
        silhouettes.push((cam, s));
        masks.push((cam, m));
    }
    let table = Some([0.0, 0.0, 1.0, 0.0]);
    let mut g = c.benchmark_group("reconstruction");
    g.sample_size(10);
    g.bench_function("preshape from 13 boxes", |b| {
        b.iter(|| black_box(preshape(&boxes, table, 0.05).unwrap()))
    });
    let ellipsoid = preshape(&boxes, table, 0.05).unwrap().ellipsoid;
    g.bench_function("visual hull from 13 silhouettes 1280x960", |b| {
        b.iter(|| black_box(VisualHull::from_silhouettes(&silhouettes, table)))
    });
    let hull = VisualHull::new(masks.clone(), table);
    g.bench_function("membrane to equilibrium (teddy, n_s = 1523)", |b| {
        b.iter(|| {
            let mut m = Membrane::on_ellipsoid(&ellipsoid, MembraneParams::default());
            black_box(m.run(&hull, |_| {}))
        })
    });
    let euler = MembraneParams {
        integrator: Integrator::Euler,
        ..MembraneParams::default()
    };
    g.bench_function(
        "membrane to equilibrium, paper's explicit Euler (teddy)",
        |b| {
            b.iter(|| {
                let mut m = Membrane::on_ellipsoid(&ellipsoid, euler.clone());
                black_box(m.run(&hull, |_| {}))
            })
        },
    );
    let opts = ReconstructionOptions::default();
    g.bench_function("whole reconstruction from 13 silhouettes (teddy)", |b| {
        b.iter(|| black_box(reconstruct(&silhouettes, table, &opts, |_| {}).unwrap()))
    });
    g.finish();
}

criterion_group!(reconstruction, benches);
criterion_main!(reconstruction);

//! The simulation of one grasp: three fingertips closing on a 6 cm cube, pressing, lifting it
//! 10 cm and shaking it for 3 s (about 1,500 steps of 1/240 s), and the grip-force program.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Vector3;
use pvgrasp::grip::{grip_forces, GripOptions};
use pvgrasp::mesh::builtin::cuboid;
use pvgrasp_sim::path::HandPath;
use pvgrasp_sim::{simulate, Closure, SimOptions};

fn benches(c: &mut Criterion) {
    let side = 0.06;
    let h = side / 2.0;
    let cube = cuboid(Vector3::new(side, side, side));
    let normals = vec![Vector3::x(), Vector3::y(), -Vector3::y()];
    let contacts = vec![
        Vector3::new(h, 0.0, h),
        Vector3::new(-0.017, h, h),
        Vector3::new(-0.017, -h, h),
    ];
    let at = |off: f64| -> Vec<Vector3<f64>> {
        contacts
            .iter()
            .zip(&normals)
            .map(|(p, n)| p + n * (0.01 + off))
            .collect()
    };
    let path = HandPath {
        times: vec![0.0, 1.0],
        fingertips: vec![at(0.03), at(0.0)],
        links: vec![vec![Vec::new(); 3]; 2],
        palms: vec![nalgebra::Isometry3::identity(); 2],
        closing_start: 0.0,
        fingertip_radius: 0.01,
    };
    let center = Vector3::new(0.0, 0.0, h);
    let mut g = c.benchmark_group("simulation");
    g.sample_size(10);
    g.bench_function("grip forces (3 contacts, margin)", |b| {
        b.iter(|| grip_forces(&contacts, &normals, &center, side, &GripOptions::default()).unwrap())
    });
    let grip = grip_forces(&contacts, &normals, &center, side, &GripOptions::default()).unwrap();
    let closure = Closure {
        contacts: contacts.clone(),
        normals: normals.clone(),
        set_points: grip.set_points,
    };
    g.bench_function("close, lift and shake a cube (3 fingertips)", |b| {
        b.iter(|| simulate(&cube, &path, &closure, &SimOptions::default()).unwrap())
    });
    g.finish();
}

criterion_group!(simulation, benches);
criterion_main!(simulation);

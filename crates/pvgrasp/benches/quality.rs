//! Q3 (the exact 6-D hull of the cone wrenches) of grasps with 3 and 4 contacts, 8 cone edges:
//! the target is below 1 ms per grasp. The even grasp (contacts evenly round a sphere,
//! normals radial) is symmetric, so its hull has many facets nearest the origin; uneven grasps
//! (each contact and normal moved at random) are what a search meets; their whole hulls (all
//! the facets, `hull::convex_hull`) against ε alone (`hull::least_offset_above`). Also Q1 and Q2 (one SVD), and Q1 measured above
//! a floor twice its value (a climb's trial refused by GᵀG's factorisation, no SVD).

use criterion::{criterion_group, criterion_main, Criterion};
use pvgrasp::quality::hull::convex_hull;
use pvgrasp::quality::{cone_wrenches, epsilon, grasp_quality, Measure, QualityOptions};
use pvgrasp::rng::SplitMix64;
use pvgrasp::Vec3;

/// `n` contacts round a 4 cm sphere, a little off the equator, normals radial.
fn grasp(n: usize) -> (Vec<Vec3>, Vec<Vec3>) {
    let p: Vec<Vec3> = (0..n)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / n as f64;
            Vec3::new(a.cos(), a.sin(), 0.2 * (3.0 * a).sin()).normalize() * 0.04
        })
        .collect();
    let normals = p.iter().map(|x| x.normalize()).collect();
    (p, normals)
}

/// 50 grasps of `n` contacts: the even one's contacts moved along the sphere by up to ±0.25
/// rad, their normals turned off the radial by up to 0.3 (a random unit vector's share).
fn uneven_grasps(n: usize) -> Vec<(Vec<Vec3>, Vec<Vec3>)> {
    let mut rng = SplitMix64::new(5);
    (0..50)
        .map(|_| {
            let (p, _) = grasp(n);
            let p: Vec<Vec3> = p
                .iter()
                .map(|x| (x + rng.next_unit_vector() * 0.01).normalize() * 0.04)
                .collect();
            let normals = p
                .iter()
                .map(|x| (x.normalize() + rng.next_unit_vector() * 0.3).normalize())
                .collect();
            (p, normals)
        })
        .collect()
}

fn bench(c: &mut Criterion) {
    let opts = QualityOptions::default();
    for n in [3, 4] {
        let (p, normals) = grasp(n);
        let w = cone_wrenches(&p, &normals, &Vec3::zeros(), 0.04, &opts).unwrap();
        c.bench_function(&format!("q3 {n} contacts 8 edges"), |b| {
            b.iter(|| epsilon(std::hint::black_box(&w)))
        });
        let uneven: Vec<Vec<[f64; 6]>> = uneven_grasps(n)
            .iter()
            .filter_map(|(p, v)| cone_wrenches(p, v, &Vec3::zeros(), 0.04, &opts).ok())
            .collect();
        // one grasp an iteration, each in turn
        let mut in_turn = |name: &str, measure: &dyn Fn(&[[f64; 6]])| {
            c.bench_function(
                &format!("{name} {n} contacts 8 edges, uneven (per grasp, of 50)"),
                |b| {
                    let mut k = 0;
                    b.iter(|| {
                        k = (k + 1) % uneven.len();
                        measure(std::hint::black_box(&uneven[k]))
                    })
                },
            );
        };
        in_turn("q3", &|w| {
            std::hint::black_box(epsilon(w));
        });
        in_turn("whole hull", &|w| {
            std::hint::black_box(convex_hull(w).ok());
        });
        c.bench_function(&format!("q1 q2 q3 {n} contacts"), |b| {
            b.iter(|| grasp_quality(&p, &normals, &Vec3::zeros(), 0.04, &opts).unwrap())
        });
        // the normals turned off the radial (else the torques vanish and G has rank 3)
        let o = Vec3::zeros();
        let tilted: Vec<Vec3> = normals
            .iter()
            .map(|v: &Vec3| (v + Vec3::z().cross(v) * 0.4 + Vec3::z() * 0.2).normalize())
            .collect();
        let q1 = Measure::Q1.evaluate(&p, &tilted, &o, 0.04, &opts).unwrap();
        assert!(q1 > 1e-3, "{q1}");
        for (label, least) in [("none", f64::NEG_INFINITY), ("twice the value", 2.0 * q1)] {
            c.bench_function(&format!("q1 {n} contacts above a floor ({label})"), |b| {
                b.iter(|| Measure::Q1.frictionless_above(&p, &tilted, &o, 0.04, least))
            });
        }
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

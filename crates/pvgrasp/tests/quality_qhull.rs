//! The hand-written 6-D hull behind Q3 against Qhull (the `qhull` crate, behind the cargo
//! feature of that name: its build needs libclang, so `.ci/run` installs it and runs this with
//! `--features qhull`). Random grasps' cone wrenches: the same Q3, to 1e-9 relative.
#![cfg(feature = "qhull")]

use pvgrasp::quality::{cone_wrenches, epsilon, QualityOptions};
use pvgrasp::rng::SplitMix64;
use pvgrasp::Vec3;
use qhull::Qh;

/// Q3 from Qhull's facets: its hyperplanes are normal · x + offset = 0 with outward unit
/// normals, so the origin is −offset inside each.
fn qhull_epsilon(w: &[[f64; 6]]) -> f64 {
    let qh = Qh::builder()
        .compute(true)
        .build_from_iter(w.iter().copied())
        .expect("qhull");
    let d = qh
        .facets()
        .map(|f| -f.offset())
        .fold(f64::INFINITY, f64::min);
    if d > 1e-12 {
        d
    } else {
        0.0
    }
}

#[test]
fn q3_agrees_with_qhull() {
    let mut rng = SplitMix64::new(11);
    let mut unit = move || {
        Vec3::new(
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
        )
        .normalize()
    };
    let mut closed = 0;
    for trial in 0..200 {
        let n = 3 + trial % 4;
        let p: Vec<Vec3> = (0..n).map(|_| unit() * 0.05).collect();
        let normals: Vec<Vec3> = p
            .iter()
            .map(|x| (x.normalize() + unit() * 0.4).normalize())
            .collect();
        let opts = QualityOptions {
            mu: 0.3 + 0.1 * (trial % 5) as f64,
            cone_edges: 4 + 2 * (trial % 4),
        };
        let w = cone_wrenches(&p, &normals, &Vec3::zeros(), 0.05, &opts).unwrap();
        let ours = epsilon(&w);
        let theirs = qhull_epsilon(&w);
        assert!(
            (ours - theirs).abs() <= 1e-9 * ours.max(theirs).max(1e-12),
            "{trial}: {ours} vs qhull {theirs}"
        );
        closed += usize::from(ours > 0.0);
    }
    assert!(
        closed > 20 && closed < 180,
        "{closed} of 200 in force closure"
    );
}

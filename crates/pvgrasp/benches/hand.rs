//! Speed of the hand (§III-C, §V-B) on the built-in pvhand, one core: forward kinematics with
//! the Jacobian, damped-least-squares IK to a reachable target from mid-range, the barrier
//! forces of four fingers, and the hand preshape around a bottle-sized ellipsoid.

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::{DVector, Isometry3, Matrix3};
use pvgrasp::hand::{barrier_forces, preshape_hand, BarrierGains, Hand, IkOptions};
use pvgrasp::preshape::Ellipsoid;
use pvgrasp::rng::SplitMix64;
use pvgrasp::Vec3;
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let hand = Hand::builtin();
    let chain = &hand.fingers[0].chain;
    let mut rng = SplitMix64::new(3);
    let targets: Vec<Vec3> = (0..64)
        .map(|_| chain.fingertip(&chain.random_configuration(&mut rng)))
        .collect();
    let mut g = c.benchmark_group("hand");
    let q = chain.mid_range();
    g.bench_function("finger jacobian", |b| {
        b.iter(|| black_box(chain.jacobian(&q)))
    });
    let mut k = 0;
    g.bench_function("finger IK to a reachable target", |b| {
        b.iter(|| {
            k = (k + 1) % targets.len();
            black_box(chain.inverse(&targets[k], &q, &IkOptions::default()))
        })
    });
    // a quarter farther from the finger's base than reachable ones, mostly out of reach, as
    // the climbs' refused trials ask (the warm start and two restarts, each to its stall)
    let base = chain.joints[0].origin.translation.vector;
    let far: Vec<Vec3> = targets.iter().map(|t| base + (t - base) * 1.25).collect();
    let planner_ik = IkOptions {
        tolerance: 1e-4,
        restarts: 2,
        ..IkOptions::default()
    };
    g.bench_function("finger IK to a target out of reach", |b| {
        b.iter(|| {
            k = (k + 1) % far.len();
            black_box(chain.inverse(&far[k], &q, &planner_ik))
        })
    });
    let palm = Isometry3::translation(0.0, 0.0, 0.3);
    let open: Vec<DVector<f64>> = (0..4)
        .map(|_| DVector::from_vec(vec![0.0, -0.7, 0.8, 0.5]))
        .collect();
    let configs: Vec<(usize, &DVector<f64>)> = open.iter().enumerate().collect();
    let gains = BarrierGains::default();
    let table = Some([0.0, 0.0, 1.0, 0.0]);
    g.bench_function("barrier forces, four fingers", |b| {
        b.iter(|| black_box(barrier_forces(&hand, &palm, &configs, table, &gains)))
    });
    let bottle = Ellipsoid {
        centre: Vec3::new(0.0, 0.0, 0.06),
        axes: Matrix3::from_columns(&[Vec3::z(), Vec3::x(), Vec3::y()]),
        semi_axes: Vec3::new(0.07, 0.035, 0.03),
    };
    g.sample_size(10);
    for fingers in [vec![0, 1, 2], vec![0, 1, 2, 3]] {
        let name = format!("hand preshape, {} fingers", fingers.len());
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(preshape_hand(
                    &hand,
                    &bottle,
                    &fingers,
                    table,
                    &Default::default(),
                ))
            })
        });
    }
    g.finish();
}

criterion_group!(hand, benches);
criterion_main!(hand);

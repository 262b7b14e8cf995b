//! Speed of the local grasp planner (§V) on the final surface of the built-in teddy bear
//! (13 masks of 1280x960, n_s = 1,523): from the hand preshape to the planner's end, with three
//! fingers, on one core (the paper's whole process: about 1.5 s; the target for planning: 5 ms),
//! with the paper's planner alone, with the quality ascent that follows it by default, and with
//! that ascent's pair moves (as `compare` climbs), with four fingers without and with the
//! saddle starts; and the fingers' trajectory along the
//! default plan's grasps, pushed one at a time (their samples made in batches of 64, the fingers
//! on threads of their own).

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use pvgrasp::hand::{preshape_hand, PreshapeOptions};
use pvgrasp::planner::{Ascent, Planner, PlannerParams, SurfaceQuery};
use pvgrasp::trajectory::{TrajectoryGenerator, TrajectoryParams};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let (rec, hand) = common::teddy_at_rest();
    let table = common::TABLE;
    let fingers = [0, 1, 2];
    // the hand preshape of `fingers` on the teddy's preshape ellipsoid
    let preshape = |fingers: &[usize]| {
        preshape_hand(
            &hand,
            &rec.preshape.ellipsoid,
            fingers,
            table,
            &PreshapeOptions::default(),
        )
    };
    let pre = preshape(&fingers).unwrap();
    let surface = rec.membrane.snapshot();
    let mut g = c.benchmark_group("planner");
    g.sample_size(20);
    // the queries the planner waits for at rest: parry's tree, the pseudo-normals and the
    // creases beside it
    g.bench_function("surface queries at rest (teddy)", |b| {
        b.iter(|| black_box(SurfaceQuery::at_rest(&surface, &PlannerParams::default())))
    });
    g.bench_function("hand preshape (teddy, 3 fingers)", |b| {
        b.iter(|| black_box(preshape(&fingers)))
    });
    let paper = PlannerParams {
        ascent: Ascent {
            measure: None,
            ..Ascent::default()
        },
        ..PlannerParams::default()
    };
    let one_start = PlannerParams {
        ascent: Ascent {
            starts: 1,
            start_tilt: 0.0,
            start_shift: 0.0,
            start_saddle: 0.0,
            ..Ascent::default()
        },
        ..PlannerParams::default()
    };
    // four fingers: the eight starts, and the two saddles besides (the default)
    let pre4 = preshape(&[0, 1, 2, 3]).unwrap();
    let no_saddles = PlannerParams {
        ascent: Ascent {
            start_saddle: 0.0,
            ..Ascent::default()
        },
        ..PlannerParams::default()
    };
    for (name, pre, params) in [
        (
            "planning on the final surface, paper (teddy, 3 fingers)",
            &pre,
            paper,
        ),
        (
            "planning on the final surface, Q3 ascent from the paper's grasp (teddy, 3 fingers)",
            &pre,
            one_start,
        ),
        (
            "planning on the final surface, Q3 ascent from eight starts (teddy, 3 fingers)",
            &pre,
            PlannerParams::default(),
        ),
        (
            "planning on the final surface, Q3 ascent from eight starts with pair moves \
             (teddy, 3 fingers)",
            &pre,
            PlannerParams {
                ascent: Ascent {
                    pair_ring: pvgrasp::global::compare::LOCAL_PAIR_RING,
                    ..Ascent::default()
                },
                ..PlannerParams::default()
            },
        ),
        (
            "planning on the final surface, Q3 ascent from eight starts (teddy, 4 fingers)",
            &pre4,
            no_saddles,
        ),
        (
            "planning on the final surface, Q3 ascent from eight starts and two saddles \
             (teddy, 4 fingers)",
            &pre4,
            PlannerParams::default(),
        ),
    ] {
        g.bench_function(name, |b| {
            b.iter(|| {
                let mut p = Planner::new(&hand, pre, &surface, table, params.clone());
                loop {
                    if let Some(t) = p.step(&surface, true) {
                        break black_box((t, p.ascent_moves()));
                    }
                }
            })
        });
    }
    // the default plan's grasps, and the trajectory along them from the hand preshape
    let params = PlannerParams::default();
    let delta = params.safety_distance;
    let mut planner = Planner::new(&hand, &pre, &surface, table, params);
    while planner.step(&surface, true).is_none() {}
    let (history, rest) = (planner.history().to_vec(), planner.surface_at_rest());
    let last = history.last().expect("a grasp").clone();
    g.bench_function("trajectory along the plan (teddy, 3 fingers)", |b| {
        b.iter(|| {
            let params = TrajectoryParams::default();
            let mut gen = TrajectoryGenerator::new(&hand, &fingers, &pre.joints, delta, params);
            gen.push_pose(&pre.contacts, &pre.normals, &pre.palm);
            if let Some(q) = &rest {
                gen.hold_on(q.clone());
            }
            history.iter().for_each(|h| gen.push(h));
            black_box(gen.finish(&last))
        })
    });
    g.finish();
}

criterion_group!(planner, benches);
criterion_main!(planner);

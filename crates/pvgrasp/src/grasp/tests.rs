use super::*;
use crate::capture::{capture, CaptureOptions};
use crate::mesh::builtin;

const TABLE: Option<[f64; 4]> = Some([0.0, 0.0, 1.0, 0.0]);

fn teddy_views() -> Vec<(Camera, Silhouette)> {
    let opts = CaptureOptions {
        size: (640, 480),
        ..CaptureOptions::default()
    };
    capture(&builtin::teddy(), &opts)
        .unwrap()
        .silhouettes()
        .unwrap()
}

#[test]
fn the_parallel_grasp_is_the_same_whatever_the_buffer_and_run() {
    let views = teddy_views();
    let hand = Hand::builtin();
    let runs: Vec<GraspPlan> = [1, 4, 64, 4]
        .into_iter()
        .map(|buffer| {
            let opts = GraspOptions {
                buffer,
                ..GraspOptions::with_fingers(3)
            };
            plan_grasp(&views, TABLE, &hand, &opts).unwrap()
        })
        .collect();
    for p in &runs[1..] {
        assert_eq!(p.grasp.contacts, runs[0].grasp.contacts);
        assert_eq!(p.history.len(), runs[0].history.len());
        assert_eq!(p.trajectory, runs[0].trajectory);
    }
    // one planner step per membrane step, then the steps at rest
    let p = &runs[0];
    assert!(p.iterations > p.reconstruction.outcome.steps);
    assert_eq!(p.mode, Mode::Parallel);
}

#[test]
fn serial_mode_plans_on_the_final_surface_only() {
    let views = teddy_views();
    let hand = Hand::builtin();
    let opts = GraspOptions {
        mode: Mode::Serial,
        ..GraspOptions::with_fingers(3)
    };
    let p = plan_grasp(&views, TABLE, &hand, &opts).unwrap();
    // every grasp on the surface at rest
    let last = p.reconstruction.outcome.steps;
    assert!(p.history.iter().all(|g| g.membrane_step == last));
    assert_eq!(p.termination, Termination::Converged);
    // the stages one after another: the wall time covers their sum
    assert!(p.times.wall >= p.times.sum() * 0.99, "{:?}", p.times);
}

#[test]
fn a_cancelled_run_stops_with_an_error() {
    let views = teddy_views();
    let hand = Hand::builtin();
    for mode in [Mode::Parallel, Mode::Serial] {
        let opts = GraspOptions {
            mode,
            cancel: Some(Arc::new(AtomicBool::new(true))),
            ..GraspOptions::with_fingers(3)
        };
        let r = plan_grasp(&views, TABLE, &hand, &opts);
        assert_eq!(r.err(), Some(GraspError::Cancelled), "{mode:?}");
    }
}

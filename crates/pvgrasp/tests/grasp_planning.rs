//! Grasp planning from views (§V, §VII-B): the paper's qualitative results on the built-in teddy
//! bear (three fingers 120° apart) and bottle (four fingers 90° apart), the grasp plane through
//! c_m with k_cm = 1, and every final contact on the final surface, reached by the hand within
//! its joint limits (IK residual ≤ 1 mm). `-- --nocapture` prints the figures.

use pvgrasp::capture::{capture, CaptureOptions};
use pvgrasp::grasp::{plan_grasp, GraspOptions, GraspPlan};
use pvgrasp::hand::Hand;
use pvgrasp::mesh::builtin;
use pvgrasp::planner::{PlannerParams, Termination};
use rayon::prelude::*;

const TABLE: Option<[f64; 4]> = Some([0.0, 0.0, 1.0, 0.0]);

fn plan(name: &str, fingers: usize, k_cm: f64) -> GraspPlan {
    let mesh = builtin::by_name(name).unwrap();
    let cap = capture(&mesh, &CaptureOptions::default()).unwrap();
    let views = cap.silhouettes().unwrap();
    let mut opts = GraspOptions::with_fingers(fingers);
    opts.planner.gains.k_cm = k_cm;
    // the paper's grasp: the quality ascent that follows it by default leaves the equilateral
    // polygon on purpose
    opts.planner.ascent.measure = None;
    plan_grasp(&views, TABLE, &Hand::builtin(), &opts).unwrap()
}

/// Checks the final grasp and its trajectory; returns (largest angle error in degrees, plane
/// distance to c_m in m, polygon area in m², the largest joint change between two samples of
/// the trajectory in rad, the settled approach's largest departure from δ_f in m).
fn check(label: &str, p: &GraspPlan) -> (f64, f64, f64, f64, f64) {
    let g = &p.grasp;
    assert_ne!(p.termination, Termination::IterationCap, "{label}");
    let hand = Hand::builtin();
    // on the final surface: every contact within 0.1 mm of the membrane's triangles
    let surface = &p.reconstruction.surface;
    let solid = pvgrasp::mesh::Solid::new(surface).unwrap();
    for (i, c) in g.contacts.iter().enumerate() {
        let d = solid.distance_to_surface(c);
        assert!(
            d < 1e-4,
            "{label}: contact {i} is {d} m off the final surface"
        );
    }
    assert!(
        g.ik_residual <= 1e-3,
        "{label}: IK residual {} m",
        g.ik_residual
    );
    for &f in &p.hand_preshape.fingers {
        for (v, a) in g.joints[f].iter().zip(&hand.fingers[f].chain.actuated) {
            assert!(
                *v >= a.lower && *v <= a.upper,
                "{label}: finger {f} outside its limits"
            );
        }
    }
    let (miss, departure, jump, duration) = check_trajectory(label, p, &solid);
    assert!(miss <= 1e-3, "{label}: the closed hand misses by {miss} m");
    let worst = g.largest_angle_error().to_degrees();
    let off = g.plane_to_center_of_mass();
    let area = g.polygon_area();
    eprintln!(
        "{label}: {} after {} steps (+{} refined), angles off by ≤ {worst:.2}°, plane {:.2} mm \
         from c_m (at z {:.1} mm, c_m at {:.1} mm), area {:.2} cm², IK residual {:.3} mm, \
         planning {:.1} ms; closed hand off its contacts by {:.2} mm, settled approach off δ_f \
         by {:.2} mm, largest joint step {jump:.2} rad, approach {duration:.1} s",
        p.termination.name(),
        p.iterations,
        p.refined_steps,
        off * 1e3,
        g.plane.centroid.z * 1e3,
        g.center_of_mass.z * 1e3,
        area * 1e4,
        g.ik_residual * 1e3,
        p.times.planning,
        miss * 1e3,
        departure * 1e3
    );
    (worst, off, area, jump, departure)
}

/// The trajectory (§VI): it ends on the contacts, every sample within the joint limits.
/// Returns the closed hand's largest miss of a contact (m; its fingertip sphere on the
/// contact), the settled approach samples' largest departure from δ_f off the final surface
/// (m) — those from 10 via points after the planner reaches the surface at rest to the
/// closing —, the largest change of a joint between two samples (rad) and the approach's
/// duration (s).
fn check_trajectory(
    label: &str,
    p: &GraspPlan,
    solid: &pvgrasp::mesh::Solid,
) -> (f64, f64, f64, f64) {
    let hand = Hand::builtin();
    let t = &p.trajectory;
    let last = t.samples.last().unwrap();
    let g = &p.grasp;
    let mut miss: f64 = 0.0;
    for (i, &f) in t.fingers.iter().enumerate() {
        assert!((last.points[i] - g.contacts[i]).norm() < 1e-9, "{label}");
        assert_eq!(last.offset, 0.0, "{label}");
        let tip = hand.fingertip_in_world(&last.palm, f, &last.joints[i]);
        let want = g.contacts[i] + g.normals[i] * hand.fingertip_radius;
        miss = miss.max((tip - want).norm());
    }
    let rest = p.reconstruction.outcome.steps;
    let first_rest = p
        .history
        .iter()
        .position(|h| h.membrane_step == rest)
        .unwrap()
        + 1;
    let delta = PlannerParams::default().safety_distance;
    let mut departure: f64 = 0.0;
    for s in &t.samples {
        for (i, &f) in t.fingers.iter().enumerate() {
            for (q, a) in s.joints[i].iter().zip(&hand.fingers[f].chain.actuated) {
                assert!(*q >= a.lower - 1e-9 && *q <= a.upper + 1e-9, "{label}");
            }
            if s.t < t.closing_start && s.via >= first_rest + 10 {
                let d = solid.distance_to_surface(&s.points[i]);
                departure = departure.max((d - delta).abs());
            }
        }
    }
    let jump = t
        .samples
        .windows(2)
        .flat_map(|w| {
            w[0].joints
                .iter()
                .zip(&w[1].joints)
                .flat_map(|(a, b)| (a - b).iter().map(|d| d.abs()).collect::<Vec<_>>())
        })
        .fold(0.0, f64::max);
    (miss, departure, jump, t.closing_start)
}

#[test]
fn the_papers_teddy_and_bottle_grasps() {
    let runs: Vec<(&str, usize, f64)> = vec![
        ("teddy", 3, 1.0),
        ("teddy", 3, 0.0),
        ("bottle", 4, 1.0),
        ("bottle", 4, 0.0),
    ];
    let results: Vec<_> = runs
        .par_iter()
        .map(|&(name, n, k)| {
            let label = format!("{name}, {n} fingers, k_cm = {k}");
            let p = plan(name, n, k);
            (
                label,
                check(&format!("{name}, {n} fingers, k_cm = {k}"), &p),
            )
        })
        .collect();
    for (label, (worst, off, _, jump, departure)) in &results {
        assert!(*worst <= 3.0, "{label}: not equilateral ({worst}°)");
        assert!(
            *departure <= 2e-3,
            "{label}: the approach is {departure} m off δ_f"
        );
        assert!(*jump <= 0.25, "{label}: a joint steps {jump} rad");
        if label.ends_with("k_cm = 1") {
            assert!(*off <= 2e-3, "{label}: the plane is {off} m from c_m");
        }
    }
    // with k_cm = 0 nothing holds the plane at c_m: it ends farther from it, on the teddy with
    // a polygon no smaller; on the bottle's straight body every section is the same, and the
    // polygon does not change significantly (§VII-B: "for the particular bottle's shape")
    for k in [0, 2] {
        let (with, without) = (&results[k].1, &results[k + 1].1);
        let label = &results[k].0;
        assert!(without.1 >= with.1, "{label}: {with:?} vs {without:?}");
        if label.starts_with("teddy") {
            assert!(without.2 >= with.2, "{label}: {with:?} vs {without:?}");
        } else {
            assert!(
                (without.2 / with.2 - 1.0).abs() <= 0.03,
                "{label}: {with:?} vs {without:?}"
            );
        }
    }
}

mod common;

/// A corpus run: its label, how the planner ended, the trajectory's largest joint step (rad)
/// and the settled approach's largest departure from δ_f (m).
type Run = (String, Termination, f64, f64);

/// The labels of `runs` that `fails`, after printing how many of them do not: "N of M {what};
/// not: [...]".
fn failing<'a>(runs: &'a [Run], what: &str, fails: impl Fn(&Run) -> bool) -> Vec<&'a String> {
    let labels: Vec<&String> = runs.iter().filter(|r| fails(r)).map(|r| &r.0).collect();
    eprintln!(
        "{} of {} {what}; not: {labels:?}",
        runs.len() - labels.len(),
        runs.len()
    );
    labels
}

/// Every genus-0 corpus object, captured at 640x480: three and four fingers. Every final
/// contact on the final surface and reached within the joint limits (IK residual ≤ 1 mm), the
/// closed hand on the contacts within 1 mm (in `check`); the approach δ_f ± 2 mm off the
/// true surface on all but 2 runs; no trajectory with a joint stepping more than 0.25 rad
/// between two samples; the planner converged on every run (where the forces press a contact
/// against its finger's reach or into a crease, the refinement pins it there) on all but one.
#[test]
fn corpus_objects_get_a_reachable_grasp_on_their_surface() {
    let Some(dir) = common::corpus() else { return };
    let objects = common::corpus_meshes(&dir, |_, genus0| genus0);
    let hand = Hand::builtin();
    let runs: Vec<Run> = objects
        .par_iter()
        .flat_map_iter(|(name, mesh)| {
            let opts = CaptureOptions {
                size: (640, 480),
                ..CaptureOptions::default()
            };
            let cap = capture(mesh, &opts).unwrap();
            let views = cap.silhouettes().unwrap();
            let hand = &hand;
            [3usize, 4].into_iter().map(move |n| {
                let p = plan_grasp(&views, TABLE, hand, &GraspOptions::with_fingers(n))
                    .unwrap_or_else(|e| panic!("{name}, {n} fingers: {e}"));
                let (_, _, _, jump, departure) = check(&format!("{name}, {n} fingers"), &p);
                (
                    format!("{name}, {n} fingers"),
                    p.termination,
                    jump,
                    departure,
                )
            })
        })
        .collect();
    let open = failing(&runs, "runs converged", |r| r.1 != Termination::Converged);
    let departing = failing(&runs, "settled approaches within δ_f ± 2 mm", |r| {
        r.3 > 2e-3
    });
    // with the paper's planner all 100; the quality ascent (on by default) takes a few grasps
    // onto parts of the reconstruction that bridge a concavity of the true surface, where the
    // fingertips hover farther than δ_f + 2 mm from it (none of 100 now; 1 with the one-ring
    // climb, 3 before the ascent's plateau ranking changed which grasps it climbs to)
    assert!(departing.len() <= 2, "{departing:?}");
    // a joint stepping more than 0.25 rad between two samples: the finger changed branch (the
    // generator halves a step past it where the fingertip moves on, `trajectory::batch`)
    let jumps = failing(
        &runs,
        "trajectories keep every joint step within 0.25 rad",
        |r| r.2 > 0.25,
    );
    // (10 of 100 before a closing that flips a finger's abduction went to joint space; 2
    // before the halving, random_011 with 4 fingers and random_022 with 3, each a finger
    // straightening onto its distal joint's limit, 0.27 / 0.28 rad in one sample; none now)
    assert!(
        jumps.is_empty(),
        "{} of {} trajectories step a joint by more than 0.25 rad: {jumps:?}",
        jumps.len(),
        runs.len()
    );
    // random_022 with four fingers is at the edge: its refinement holds one contact at its
    // finger's reach, whose held-back force follows the IK's shortfall from step to step, and
    // the steps shrink with it; it converges after 2,183 of the 3,000 steps (all 100 converge),
    // and has ended at the cap with other roundings of the same IK
    assert!(
        open.len() <= 1,
        "{} of {} runs did not converge: {open:?}",
        open.len(),
        runs.len()
    );
}

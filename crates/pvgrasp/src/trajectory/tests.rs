use super::*;
use crate::hand::preshape_hand;
use crate::membrane::{Membrane, MembraneParams};
use crate::planner::{Planner, PlannerParams};
use crate::preshape::Ellipsoid;
use nalgebra::Matrix3;
use std::sync::Arc;

const CENTRE: Vec3 = Vec3::new(0.0, 0.0, 0.05);
const RADIUS: f64 = 0.04;

/// The sphere of radius 4 cm about `CENTRE`, and the membrane's surface on it (built directly).
fn sphere() -> (Ellipsoid, crate::membrane::Snapshot) {
    let e = Ellipsoid {
        centre: CENTRE,
        axes: Matrix3::from_columns(&[Vec3::z(), Vec3::x(), Vec3::y()]),
        semi_axes: Vec3::repeat(RADIUS),
    };
    let snap = Membrane::on_ellipsoid(&e, MembraneParams::default()).snapshot();
    (e, snap)
}

/// The planner's grasps on a sphere of radius 4 cm (its surface built directly), started away
/// from the optimum, and the trajectory generated from them one by one.
fn sphere_trajectory(fingers: &[usize]) -> (Trajectory, Vec<Grasp>, usize) {
    let (e, snap) = sphere();
    let hand = Hand::builtin();
    let table = Some([0.0, 0.0, 1.0, 0.0]);
    let mut pre = preshape_hand(&hand, &e, fingers, table, &Default::default()).unwrap();
    let turn = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), 25f64.to_radians());
    pre.contacts[0] = CENTRE + turn * (pre.contacts[0] - CENTRE);
    let params = PlannerParams::default();
    let delta = params.safety_distance;
    let mut planner = Planner::new(&hand, &pre, &snap, table, params);
    let mut gen = TrajectoryGenerator::new(
        &hand,
        fingers,
        &pre.joints,
        delta,
        TrajectoryParams::default(),
    );
    let mut pushed = 0;
    let mut delays = 0;
    loop {
        let end = planner.step(&snap, true);
        for g in &planner.history()[pushed..] {
            gen.push(g);
            pushed += 1;
            // one segment per via point after the first: the one-step delay
            if gen.segments() + 1 != pushed {
                delays += 1;
            }
        }
        if end.is_some() {
            break;
        }
    }
    let history = planner.history().to_vec();
    let traj = gen.finish(planner.final_grasp().unwrap());
    (traj, history, delays)
}

#[test]
fn the_paths_start_and_end_on_the_grasps_offset_by_delta_f_then_close() {
    let hand = Hand::builtin();
    for fingers in [vec![0, 1, 2], vec![0, 1, 2, 3]] {
        let (traj, history, delays) = sphere_trajectory(&fingers);
        assert_eq!(delays, 0, "a segment per via point after the first");
        let last = history.last().unwrap();
        let first = &history[0];
        let delta = PlannerParams::default().safety_distance;
        let (s0, end) = (&traj.samples[0], traj.samples.last().unwrap());
        for i in 0..fingers.len() {
            // the first sample on the first via point, the last one on the contact
            let start = first.contacts[i] + first.normals[i] * delta;
            assert!((s0.points[i] - start).norm() < 1e-9);
            assert!((end.points[i] - last.contacts[i]).norm() < 1e-9);
        }
        assert_eq!(end.offset, 0.0);
        // until the closing every touch point is δ_f off the sphere (± 2 mm), then comes down
        let mut lowest: f64 = f64::INFINITY;
        for s in &traj.samples {
            for p in &s.points {
                let d = (p - CENTRE).norm() - RADIUS;
                if s.t <= traj.closing_start {
                    assert!((d - delta).abs() <= 2e-3, "{} m off at t = {}", d, s.t);
                }
                lowest = lowest.min(d);
            }
        }
        assert!(
            lowest.abs() < 1e-3,
            "the closing ends on the surface ({lowest} m)"
        );
        // the final configuration is reached: the fingertip spheres on the contacts
        for (i, &f) in fingers.iter().enumerate() {
            let tip = hand.fingertip_in_world(&end.palm, f, &end.joints[i]);
            let want = last.contacts[i] + last.normals[i] * hand.fingertip_radius;
            assert!(
                (tip - want).norm() <= 1e-3,
                "finger {f}: {} m",
                (tip - want).norm()
            );
        }
        assert!(traj.max_ik_residual <= 1e-3, "{}", traj.max_ik_residual);
    }
}

#[test]
fn the_motion_is_smooth_and_within_the_joint_limits_and_speeds() {
    let hand = Hand::builtin();
    let (traj, _, _) = sphere_trajectory(&[0, 1, 2]);
    let s = &traj.samples;
    assert!(s.windows(2).all(|w| w[1].t > w[0].t), "time increases");
    let velocity =
        |k: usize, i: usize| (s[k + 1].points[i] - s[k].points[i]) / (s[k + 1].t - s[k].t);
    let mut top: f64 = 0.0;
    let mut jump: f64 = 0.0;
    for i in 0..3 {
        for k in 0..s.len() - 2 {
            top = top.max(velocity(k, i).norm());
            jump = jump.max((velocity(k + 1, i) - velocity(k, i)).norm());
        }
    }
    // no velocity step: neighbouring intervals' velocities differ by a small part of the top
    assert!(
        top > 0.0 && jump <= 0.25 * top,
        "velocity jumps by {jump} m/s of {top} m/s"
    );
    // at rest where the approach ends and the closing starts
    let k = s.iter().position(|x| x.t >= traj.closing_start).unwrap();
    for i in 0..3 {
        assert!(velocity(k - 1, i).norm() <= 0.1 * top && velocity(k, i).norm() <= 0.1 * top);
    }
    for (i, &f) in traj.fingers.iter().enumerate() {
        let chain = &hand.fingers[f].chain;
        for w in s.windows(2) {
            let dt = w[1].t - w[0].t;
            for (k, a) in chain.actuated.iter().enumerate() {
                let q = w[1].joints[i][k];
                assert!(q >= a.lower - 1e-12 && q <= a.upper + 1e-12);
                let speed = (q - w[0].joints[i][k]).abs() / dt;
                assert!(speed <= a.velocity, "finger {f} joint {k}: {speed} rad/s");
            }
        }
    }
}

#[test]
fn the_csv_has_a_row_per_sample_and_finger_ending_on_the_contacts() {
    let (traj, history, _) = sphere_trajectory(&[0, 1, 2]);
    let csv = traj.to_csv();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("t,finger,x,y,z,q0,q1,q2,q3"));
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), traj.samples.len() * 3);
    let last = history.last().unwrap();
    for (i, row) in rows[rows.len() - 3..].iter().enumerate() {
        assert_eq!(row[1] as usize, traj.fingers[i]);
        let p = Vec3::new(row[2], row[3], row[4]);
        assert!((p - last.contacts[i]).norm() < 2e-6);
    }
}

/// The touch points' largest departure from δ_f off `snap`'s surface over the approach samples
/// of the third and fourth via points (m), with the via points the hand preshape's contacts on a
/// sphere turned about its axis by 20° at each step, held on that surface or not.
fn departure_on_turning_vias(hold: bool) -> f64 {
    let (e, snap) = sphere();
    let hand = Hand::builtin();
    let fingers = [0, 1, 2];
    let pre = preshape_hand(&hand, &e, &fingers, None, &Default::default()).unwrap();
    let delta = PlannerParams::default().safety_distance;
    let params = TrajectoryParams {
        hold_offset: hold,
        ..TrajectoryParams::default()
    };
    let mut gen = TrajectoryGenerator::new(&hand, &fingers, &pre.joints, delta, params);
    let query = Arc::new(SurfaceQuery::new(&snap).unwrap());
    gen.hold_on(query.clone());
    for k in 0..6 {
        let turn =
            nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), (20.0 * k as f64).to_radians());
        let contacts: Vec<Vec3> = pre
            .contacts
            .iter()
            .map(|p| CENTRE + turn * (p - CENTRE))
            .collect();
        let normals: Vec<Vec3> = contacts.iter().map(|p| (p - CENTRE).normalize()).collect();
        gen.push_pose(&contacts, &normals, &pre.palm);
    }
    // the end: the planner's final grasp on the sphere (its path there crosses the sphere,
    // a correction too long to hold: not measured)
    let (_, history, _) = sphere_trajectory(&fingers);
    let traj = gen.finish(history.last().unwrap());
    traj.samples
        .iter()
        .filter(|s| s.t < traj.closing_start && s.via >= 3 && s.via < 5)
        .flat_map(|s| s.points.iter().map(|p| (query.distance(p) - delta).abs()))
        .fold(0.0, f64::max)
}

#[test]
fn on_the_surface_at_rest_the_approach_is_held_at_delta_f() {
    // 20° turns of a point 6 cm from the centre: the spline cuts the corners by millimetres
    let free = departure_on_turning_vias(false);
    let held = departure_on_turning_vias(true);
    assert!(free > 2e-3, "the spline alone departs by {free} m");
    let tol = TrajectoryParams::default().offset_tolerance;
    assert!(held <= tol + 1e-9, "held, the approach departs by {held} m");
}

/// The sphere's trajectory with three fingers, its closing with finger 0's joints flipped
/// (its abduction turned by 1.2 rad over the closing's first half, as IK does where the straight
/// closing passes the abduction axis), the joints where the approach ends, and the closing's
/// samples as the generator made them.
fn flipped_closing() -> (Hand, Vec<usize>, Vec<DVector<f64>>, Vec<TrajectorySample>) {
    let fingers = vec![0, 1, 2];
    let (traj, _, _) = sphere_trajectory(&fingers);
    let n = TrajectoryParams::default().closing_samples;
    let first = traj.samples.len() - n;
    let start = traj.samples[first - 1].joints.clone();
    let mut closing = traj.samples[first..].to_vec();
    for s in &mut closing[..n / 2] {
        s.joints[0][0] += 1.2;
    }
    (Hand::builtin(), fingers, start, closing)
}

#[test]
fn a_closing_that_flips_a_finger_goes_in_joint_space_where_the_way_is_clear() {
    let (hand, fingers, start, straight) = flipped_closing();
    let (_, snap) = sphere();
    let surface = SurfaceQuery::new(&snap).unwrap();
    let mut closing = straight.clone();
    let replaced = closing::close_in_joint_space(&hand, &fingers, &start, &surface, &mut closing);
    assert_eq!(replaced, 1, "only the flipped finger");
    // the flipped joints miss their touch points by centimetres; the blend follows its own
    let gen = TrajectoryGenerator::new(
        &hand,
        &fingers,
        &start,
        PlannerParams::default().safety_distance,
        TrajectoryParams::default(),
    );
    let (before, after) = (gen.residual(straight.iter()), gen.residual(closing.iter()));
    assert!(before > 1e-2 && after <= 1e-3, "{before} m, then {after} m");
    let path: Vec<&DVector<f64>> = std::iter::once(&start[0])
        .chain(closing.iter().map(|s| &s.joints[0]))
        .collect();
    let step = path
        .windows(2)
        .map(|w| (w[1] - w[0]).amax())
        .fold(0.0, f64::max);
    assert!(step <= follow::JUMP, "a joint steps {step} rad");
    let (end, was) = (closing.last().unwrap(), straight.last().unwrap());
    assert_eq!(end.joints, was.joints, "the same closed joints");
    assert_eq!(
        end.points, was.points,
        "the last touch points on the contacts"
    );
    let radius = hand.fingertip_radius;
    for (s, t) in closing.iter().zip(&straight) {
        // the other fingers as they were; finger 0's touch point follows its fingertip, out of
        // the sphere
        assert_eq!(s.joints[1..], t.joints[1..]);
        let centre = hand.fingertip_in_world(&s.palm, 0, &s.joints[0]);
        if s != end {
            assert!((s.points[0] - (centre - s.normals[0] * radius)).norm() < 1e-12);
        }
        assert!((centre - CENTRE).norm() >= RADIUS + radius - 1e-3);
    }
}

#[test]
fn a_closing_in_joint_space_that_would_cut_the_surface_is_not_taken() {
    let (hand, fingers, start, straight) = flipped_closing();
    // a sphere half a fingertip radius larger: the fingertip sinks into it before the end
    let grown = Ellipsoid {
        centre: CENTRE,
        axes: Matrix3::from_columns(&[Vec3::z(), Vec3::x(), Vec3::y()]),
        semi_axes: Vec3::repeat(RADIUS + 0.5 * hand.fingertip_radius),
    };
    let snap = Membrane::on_ellipsoid(&grown, MembraneParams::default()).snapshot();
    let surface = SurfaceQuery::new(&snap).unwrap();
    let mut closing = straight.clone();
    let replaced = closing::close_in_joint_space(&hand, &fingers, &start, &surface, &mut closing);
    assert_eq!(replaced, 0);
    assert_eq!(closing, straight, "the straight closing kept, flip and all");
}

/// The sphere's approach (three fingers), as the generator's pending samples, with finger 0's
/// abduction turned by 0.4 rad from sample `at` on: a step past the IK's jump limit.
fn flipped_approach(at: usize) -> (Hand, Vec<usize>, Vec<Pending>) {
    let fingers = vec![0, 1, 2];
    let (traj, _, _) = sphere_trajectory(&fingers);
    let mut approach: Vec<Pending> = traj
        .samples
        .into_iter()
        .filter(|s| s.t <= traj.closing_start)
        .enumerate()
        .map(|(k, sample)| Pending {
            u: k as f64,
            halvings: 0,
            sample,
        })
        .collect();
    for p in &mut approach[at..] {
        p.sample.joints[0][0] += 0.4;
    }
    (Hand::builtin(), fingers, approach)
}

#[test]
fn a_flip_on_the_approach_is_bridged_in_joint_space_where_the_way_is_clear() {
    let (hand, fingers, flipped) = flipped_approach(60);
    let (_, snap) = sphere();
    let surface = SurfaceQuery::new(&snap).unwrap();
    let clearance = hand.fingertip_radius + 0.25 * PlannerParams::default().safety_distance;
    let mut approach = flipped.clone();
    let bridged = closing::bridge_flips(&hand, &fingers, &surface, clearance, &mut approach);
    assert_eq!(bridged, 1);
    let step = approach
        .windows(2)
        .map(|w| (&w[1].sample.joints[0] - &w[0].sample.joints[0]).amax())
        .fold(0.0, f64::max);
    assert!(step <= follow::JUMP, "a joint steps {step} rad");
    // a few samples each side changed, finger 0's only; the rest as they were
    let changed: Vec<usize> = (0..approach.len())
        .filter(|&k| approach[k].sample != flipped[k].sample)
        .collect();
    assert!(changed.len() >= 2 && changed.len() <= 48, "{changed:?}");
    assert!(changed.first() < Some(&60) && changed.last() >= Some(&60));
    for &k in &changed {
        let (s, t) = (&approach[k].sample, &flipped[k].sample);
        assert_eq!(s.joints[1..], t.joints[1..]);
        let centre = hand.fingertip_in_world(&s.palm, 0, &s.joints[0]);
        assert!((s.points[0] - (centre - s.normals[0] * hand.fingertip_radius)).norm() < 1e-12);
        assert!((centre - CENTRE).norm() - RADIUS >= clearance);
    }
    // with a clearance the approach cannot keep (δ_f off is where it hovers), no bridge
    let mut kept = flipped.clone();
    let strict = hand.fingertip_radius + 2.0 * PlannerParams::default().safety_distance;
    assert_eq!(
        closing::bridge_flips(&hand, &fingers, &surface, strict, &mut kept),
        0
    );
    assert!(kept.iter().zip(&flipped).all(|(a, b)| a.sample == b.sample));
}

/// The approach's samples are the same, bit for bit, made one via point at a time (batches of
/// `FLUSH_AT` samples, the fingers one after another below `THREADED_FROM`) or all at once
/// (one batch, the fingers on threads of their own), held on the surface at rest or not.
#[test]
fn a_batch_of_via_points_makes_the_same_samples_as_one_at_a_time() {
    let fingers = [0, 1, 2];
    let (_, history, _) = sphere_trajectory(&fingers);
    let per = TrajectoryParams::default().samples_per_step;
    assert!(
        history.len() * per >= 2 * batch::FLUSH_AT,
        "{} via points: too few for a threaded batch",
        history.len()
    );
    let (e, snap) = sphere();
    let hand = Hand::builtin();
    let pre = preshape_hand(&hand, &e, &fingers, None, &Default::default()).unwrap();
    let query = Arc::new(SurfaceQuery::new(&snap).unwrap());
    for hold in [false, true] {
        let make = |all: bool| {
            let held = hold.then_some(&query);
            let params = TrajectoryParams::default();
            generated(&hand, &fingers, &pre.joints, params, held, &history, all)
        };
        let (one, all) = (make(false), make(true));
        assert_eq!(one.samples.len(), all.samples.len());
        assert!(one == all, "hold {hold}: the batched samples differ");
    }
}

/// The trajectory through `vias` from `joints` with `params` (held on `held` if given), the
/// via points pushed all at once (`all`) or one at a time, ending on the last.
fn generated(
    hand: &Hand,
    fingers: &[usize],
    joints: &[DVector<f64>],
    params: TrajectoryParams,
    held: Option<&Arc<SurfaceQuery>>,
    vias: &[Grasp],
    all: bool,
) -> Trajectory {
    let delta = PlannerParams::default().safety_distance;
    let mut gen = TrajectoryGenerator::new(hand, fingers, joints, delta, params);
    if let Some(q) = held {
        gen.hold_on(Arc::clone(q));
    }
    if all {
        gen.push_all(vias);
    } else {
        for g in vias {
            gen.push(g);
        }
    }
    gen.finish(vias.last().expect("a via point"))
}

/// Where a joint would step past `JUMP` between two samples for a fingertip moving on (not a
/// flip), the step is halved (`batch.rs`): on the sphere, with one sample a segment and the
/// planner's last grasp followed by the same with one contact 40° round the sphere (2.6 cm),
/// the approach gains samples and every step of it keeps within `JUMP`; the same made one via
/// point at a time or in one batch.
#[test]
fn a_fast_joint_is_sampled_densely_enough_to_keep_its_steps_within_the_jump() {
    let fingers = [0, 1, 2];
    let (_, history, _) = sphere_trajectory(&fingers);
    let (e, _) = sphere();
    let hand = Hand::builtin();
    let pre = preshape_hand(&hand, &e, &fingers, None, &Default::default()).unwrap();
    // the last grasp, then finger 0's contact turned 40° round the sphere's vertical axis
    let last = history[history.len() - 1].clone();
    let mut moved = last.clone();
    let turn = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), 40f64.to_radians());
    moved.contacts[0] = CENTRE + turn * (moved.contacts[0] - CENTRE);
    moved.normals[0] = turn * moved.normals[0];
    let vias = [last, moved];
    let coarse = TrajectoryParams {
        samples_per_step: 1,
        ..TrajectoryParams::default()
    };
    let make = |all: bool| {
        generated(
            &hand,
            &fingers,
            &pre.joints,
            coarse.clone(),
            None,
            &vias,
            all,
        )
    };
    let (one, all) = (make(false), make(true));
    assert!(one == all, "the batched samples differ");
    let approach: Vec<&TrajectorySample> = one
        .samples
        .iter()
        .filter(|s| s.t <= one.closing_start)
        .collect();
    // without halving: the two via points' segment and the final point's two (one sample
    // each), and the first point
    assert!(
        approach.len() > 4,
        "{} samples: nothing halved",
        approach.len()
    );
    let mut largest: f64 = 0.0;
    for w in approach.windows(2) {
        for i in 0..fingers.len() {
            let step = (&w[1].joints[i] - &w[0].joints[i]).amax();
            // a halved step is within the jump or shorter than the flips' test
            if (w[1].points[i] - w[0].points[i]).norm() >= closing::FLIP_MOVE {
                largest = largest.max(step);
            }
        }
    }
    assert!(largest <= follow::JUMP, "a joint steps {largest} rad");
}

use super::*;
use crate::preshape::Ellipsoid;
use nalgebra::Matrix3;

fn mid(h: &Hand, f: usize) -> DVector<f64> {
    h.fingers[f].chain.mid_range()
}

/// A relaxed, open configuration: each finger slightly curled, clear of the others.
fn open(_: &Hand, _: usize) -> DVector<f64> {
    DVector::from_vec(vec![0.0, -0.7, 0.8, 0.5])
}

#[test]
fn the_builtin_hand_has_four_fingers_of_four_joints() {
    let h = Hand::builtin();
    assert_eq!(h.name, "pvhand");
    assert_eq!(h.fingers.len(), 4);
    assert!(h.fingers.iter().all(|f| f.chain.dof() == 4));
    assert_eq!(h.fingers[2].chain.actuated[1].name, "f2_mcp");
    assert_eq!(h.fingertip_radius, 0.01);
    // straight up, finger f0's tip is 2.5 cm out along x and 11 cm up
    let straight = DVector::zeros(4);
    let tip = h.fingertip(0, &straight);
    assert!((tip - Vec3::new(0.025, 0.0, 0.11)).norm() < 1e-12, "{tip}");
    // f1 stands at 90°
    let tip = h.fingertip(1, &straight);
    assert!((tip - Vec3::new(0.0, 0.025, 0.11)).norm() < 1e-12, "{tip}");
    // positive flexion curls toward the palm axis
    let mut curl = DVector::zeros(4);
    curl[1] = 0.5;
    assert!(h.fingertip(0, &curl).x < 0.025);
    // reach from the palm axis: about 4–12 cm as the issue asks; the farthest is the straight
    // finger splayed out at the mcp's lower limit
    let splayed = DVector::from_vec(vec![0.0, -1.0, 0.0, 0.0]);
    let reach = h.fingertip(0, &splayed).x;
    assert!(
        (reach - (0.025 + 0.11 * 1.0f64.sin())).abs() < 1e-12,
        "{reach}"
    );
    let (lo, hi) = h.workspace(0, 20_000);
    assert!(hi.x <= reach + 1e-12 && hi.x > 0.1, "{hi}");
    assert!(lo.x < 0.0, "{lo}");
}

#[test]
fn the_straight_finger_is_singular_and_the_curled_one_is_not() {
    let h = Hand::builtin();
    let c = &h.fingers[0].chain;
    assert!(c.manipulability(&DVector::zeros(4)) < 1e-12);
    let w = c.manipulability(&mid(&h, 0));
    assert!(w > 0.2 * h.fingers[0].typical_manipulability, "{w}");
}

#[test]
fn an_unreachable_target_is_reported_with_its_residual() {
    let h = Hand::builtin();
    let c = &h.fingers[0].chain;
    let far = Vec3::new(0.5, 0.0, 0.1);
    let s = c.inverse(&far, &mid(&h, 0), &IkOptions::default());
    assert!(!s.reached);
    assert!(s.residual > 0.3, "{}", s.residual);
    for (v, a) in s.q.iter().zip(&c.actuated) {
        assert!(*v >= a.lower && *v <= a.upper);
    }
}

#[test]
fn a_descent_at_the_edge_of_reach_stops_when_it_stalls_no_farther_off() {
    // targets a little beyond the finger's reach (the planner's trials of a contact just out
    // of reach): the stall stop ends the descent early, no farther from the target
    let h = Hand::builtin();
    let c = &h.fingers[0].chain;
    let once = |stall| IkOptions {
        restarts: 0,
        stall,
        ..IkOptions::default()
    };
    let mut rng = crate::rng::SplitMix64::new(7);
    let (mut stopped, mut full) = (0, 0);
    // the finger's length: from its base to the tip of the straight finger
    let base = c.joints[0].origin.translation.vector;
    let length = (c.fingertip(&DVector::zeros(4)) - base).norm();
    for _ in 0..20 {
        let tip = c.fingertip(&c.random_configuration(&mut rng));
        let out = (tip - base).normalize() * (length + 0.002 + 0.01 * rng.next_f64());
        let target = base + out;
        let a = c.inverse(&target, &mid(&h, 0), &once(3));
        let b = c.inverse(&target, &mid(&h, 0), &once(0));
        assert!(
            a.residual <= b.residual + 1e-5,
            "{} against {}",
            a.residual,
            b.residual
        );
        assert!(!a.reached && !b.reached);
        stopped += a.iterations;
        full += b.iterations;
    }
    assert!(5 * stopped < full, "{stopped} iterations against {full}");
}

#[test]
fn the_builtin_hand_passes_the_kinematics_checks() {
    check_kinematics(&Hand::builtin(), 1000);
}

/// Jacobian against central differences, and forward-then-inverse kinematics round trips to
/// better than 0.1 mm on `n` random reachable targets per finger, never leaving the limits.
pub(crate) fn check_kinematics(h: &Hand, n: usize) {
    let mut rng = crate::rng::SplitMix64::new(7);
    for (f, finger) in h.fingers.iter().enumerate() {
        let c = &finger.chain;
        for _ in 0..20 {
            let q = c.random_configuration(&mut rng);
            let (_, jac) = c.jacobian(&q);
            for k in 0..c.dof() {
                let e = 1e-6;
                let (mut a, mut b) = (q.clone(), q.clone());
                a[k] += e;
                b[k] -= e;
                let fd = (c.fingertip(&a) - c.fingertip(&b)) / (2.0 * e);
                let col = Vec3::new(jac[(0, k)], jac[(1, k)], jac[(2, k)]);
                assert!(
                    (fd - col).norm() < 1e-7,
                    "{}: column {k}: {fd} vs {col}",
                    finger.name
                );
            }
        }
        let mut worst: f64 = 0.0;
        for _ in 0..n {
            let truth = c.random_configuration(&mut rng);
            let target = c.fingertip(&truth);
            let s = c.inverse(&target, &c.mid_range(), &IkOptions::default());
            assert!(
                s.reached,
                "{}: {target} missed by {} m",
                finger.name, s.residual
            );
            for (v, a) in s.q.iter().zip(&c.actuated) {
                assert!(
                    *v >= a.lower && *v <= a.upper,
                    "{}: {v} outside {a:?}",
                    finger.name
                );
            }
            worst = worst.max((c.fingertip(&s.q) - target).norm());
            // the fingertip the solution reports is its joints' to the bit
            assert_eq!(s.fingertip, c.fingertip(&s.q), "{}", finger.name);
            assert_eq!(s.residual, (target - s.fingertip).norm(), "{}", finger.name);
        }
        assert!(worst < 1e-4, "{}: worst round trip {worst} m", finger.name);
        eprintln!("{} finger {f}: worst round trip {:.2e} m", h.name, worst);
    }
}

#[test]
fn a_closing_ended_when_enough_tells_what_the_whole_one_finds() {
    // fingertip centres of three fingers moved off where the open hand has them by up to
    // 10 cm: the search ended once within a tolerance says whether the best palm is
    let h = Hand::builtin();
    let fingers = [0, 1, 2];
    let joints: Vec<DVector<f64>> = (0..4).map(|f| open(&h, f)).collect();
    let palm = Isometry3::identity();
    let mut rng = crate::rng::SplitMix64::new(5);
    let (mut within, mut beyond) = (0, 0);
    for _ in 0..24 {
        let centres: Vec<Vec3> = fingers
            .iter()
            .map(|&f| h.fingertip(f, &joints[f]) + rng.next_unit_vector() * 0.1 * rng.next_f64())
            .collect();
        let closing = |enough| closing_palm(&h, &fingers, &palm, &centres, &joints, enough).1;
        let worst = closing(f64::NEG_INFINITY);
        for tolerance in [1e-4, 1e-3, 4e-3] {
            let reaches = closing(tolerance) <= tolerance;
            assert_eq!(reaches, worst <= tolerance, "{worst} against {tolerance}");
            if reaches {
                within += 1;
            } else {
                beyond += 1;
            }
        }
    }
    assert!(within > 5 && beyond > 5, "{within} within, {beyond} beyond");
}

#[test]
fn finger_collisions_are_found_and_clear_fingers_pass() {
    let h = Hand::builtin();
    let relaxed: Vec<DVector<f64>> = (0..4).map(|f| open(&h, f)).collect();
    let configs: Vec<(usize, &DVector<f64>)> = relaxed.iter().enumerate().collect();
    assert_eq!(fingers_collide(&h, &configs), None);
    // f0 and f1 both swung toward each other and curled to the palm axis
    let mut a = DVector::from_vec(vec![0.7, 1.2, 0.8, 0.6]);
    let b = DVector::from_vec(vec![-0.7, 1.2, 0.8, 0.6]);
    let clash = fingers_collide(&h, &[(0, &a), (1, &b)]);
    assert!(
        clash.is_some(),
        "{:?}",
        (h.fingertip(0, &a), h.fingertip(1, &b))
    );
    a[0] = -0.7;
    a[1] = 0.0;
    assert_eq!(fingers_collide(&h, &[(0, &a), (1, &b)]), None);
}

fn free_space(h: &Hand) -> (Isometry3<f64>, Vec<DVector<f64>>) {
    let palm = Isometry3::translation(0.0, 0.0, 0.5)
        * nalgebra::UnitQuaternion::from_axis_angle(&Vec3::x_axis(), std::f64::consts::PI);
    (palm, (0..4).map(|f| open(h, f)).collect())
}

fn forces(h: &Hand, palm: &Isometry3<f64>, q: &[DVector<f64>]) -> Vec<Vec3> {
    forces_with(h, palm, q, &BarrierGains::default())
}

fn forces_with(
    h: &Hand,
    palm: &Isometry3<f64>,
    q: &[DVector<f64>],
    gains: &BarrierGains,
) -> Vec<Vec3> {
    let configs: Vec<(usize, &DVector<f64>)> = q.iter().enumerate().collect();
    barrier_forces(h, palm, &configs, Some([0.0, 0.0, 1.0, 0.0]), gains)
}

/// The default gains with every barrier but `keep` switched off.
fn only(keep: &str) -> BarrierGains {
    let d = BarrierGains::default();
    let g = |name: &str, v: f64| if name == keep { v } else { 0.0 };
    BarrierGains {
        joint_limit: g("joint limit", d.joint_limit),
        singularity: g("singularity", d.singularity),
        finger: g("finger", d.finger),
        palm: g("palm", d.palm),
        table: g("table", d.table),
        ..d
    }
}

#[test]
fn barrier_forces_vanish_in_free_space() {
    let h = Hand::builtin();
    let (palm, q) = free_space(&h);
    for f in forces(&h, &palm, &q) {
        assert_eq!(f, Vec3::zeros());
    }
}

/// Moves finger 0 step by step toward a limit (by `set`) and checks that its barrier force grows
/// and that moving the fingertip along it increases `clearance`.
fn check_barrier(
    h: &Hand,
    palm: Isometry3<f64>,
    set: impl Fn(&mut Vec<DVector<f64>>, f64),
    clearance: impl Fn(&Isometry3<f64>, &[DVector<f64>]) -> f64,
    what: &str,
) {
    let mut last = 0.0;
    for step in 1..=5 {
        // finger 0 alone (the finger barrier's `set` adds finger 1)
        let mut q = vec![open(h, 0)];
        set(&mut q, step as f64 / 5.0);
        let f = forces_with(h, &palm, &q, &only(what))[0];
        assert!(
            f.norm() > last,
            "{what}: step {step}: {} after {last}",
            f.norm()
        );
        last = f.norm();
        // the fingertip moved by IK a little along f: the clearance grows
        let c = &h.fingers[0].chain;
        let tip = palm.inverse() * nalgebra::Point3::from(h.fingertip_in_world(&palm, 0, &q[0]));
        let dir = palm.inverse_transform_vector(&f.normalize());
        let s = c.inverse(&(tip.coords + dir * 1e-4), &q[0], &IkOptions::default());
        let mut moved = q.clone();
        moved[0] = s.q;
        assert!(
            clearance(&palm, &moved) > clearance(&palm, &q),
            "{what}: step {step}: the force {f} does not point away"
        );
    }
}

#[test]
fn barrier_forces_grow_toward_each_limit_and_point_away_from_it() {
    let h = Hand::builtin();
    let (palm, _) = free_space(&h);
    // the mcp joint toward its upper limit 1.6 (10 % of the range is 0.24 rad)
    check_barrier(
        &h,
        palm,
        |q, s| q[0][1] = 1.6 - 0.24 * (1.0 - s) - 0.01,
        |_, q| 1.6 - q[0][1],
        "joint limit",
    );
    // toward the straight, singular finger
    check_barrier(
        &h,
        palm,
        |q, s| {
            let t = 0.14 * (1.0 - s) + 0.03;
            q[0] = DVector::from_vec(vec![0.0, t, t, t]);
        },
        |_, q| h.fingers[0].chain.manipulability(&q[0]),
        "singularity",
    );
    // f0's fingertip toward f1's
    check_barrier(
        &h,
        palm,
        |q, s| {
            // both swung toward each other: f0 to +1.2 rad, f1 from -0.8 to -1.2
            q[0][0] = 1.2;
            let mut other = open(&h, 1);
            other[0] = -0.8 - 0.4 * s;
            q.push(other);
        },
        |p, q| (h.fingertip_in_world(p, 0, &q[0]) - h.fingertip_in_world(p, 1, &q[1])).norm(),
        "finger",
    );
    // the palm: f0's tip toward the palm plane
    check_barrier(
        &h,
        palm,
        // the dip closing from 0 to 0.3 rad brings the tip from 1.2 cm to 4 mm off the plane
        |q, s| q[0] = DVector::from_vec(vec![0.0, 0.6, 1.3, 0.3 * s]),
        |_, q| h.palm_gap(0, &q[0]),
        "palm",
    );
    // the table: the palm lowered until f0's tip comes within 2 cm of z = 0 and closer; the
    // force grows and points up, away from the table
    let mut last = 0.0;
    for depth in [0.028, 0.025, 0.022, 0.019] {
        let (_, q) = free_space(&h);
        let tip = h.fingertip_in_world(&palm, 0, &q[0]);
        let low = Isometry3::translation(0.0, 0.0, -(tip.z - depth)) * palm;
        let f = forces_with(&h, &low, &q[..1], &only("table"))[0];
        assert!(
            f.z > last && f.x == 0.0 && f.y == 0.0,
            "table at {depth}: {f}"
        );
        last = f.z;
    }
}

#[test]
fn a_hand_too_small_for_the_object_is_a_clear_error() {
    let h = Hand::builtin();
    let huge = Ellipsoid {
        centre: Vec3::new(0.0, 0.0, 0.5),
        axes: Matrix3::identity(),
        semi_axes: Vec3::new(0.5, 0.45, 0.4),
    };
    let e = preshape_hand(
        &h,
        &huge,
        &[0, 1, 2],
        Some([0.0, 0.0, 1.0, 0.0]),
        &Default::default(),
    )
    .unwrap_err();
    assert!(matches!(e, HandPreshapeError::Unreachable { .. }), "{e}");
    assert!(
        e.to_string()
            .contains("no palm pose lets every finger reach"),
        "{e}"
    );
    let e = preshape_hand(&h, &huge, &[0, 0, 1], None, &Default::default()).unwrap_err();
    assert!(matches!(e, HandPreshapeError::BadFingers(_)), "{e}");
}

#[test]
fn preshaping_a_standing_object_comes_from_above_with_an_equilateral_grasp() {
    let h = Hand::builtin();
    // a bottle-like ellipsoid standing on the table: major axis vertical
    let e = Ellipsoid {
        centre: Vec3::new(0.0, 0.0, 0.06),
        axes: Matrix3::from_columns(&[Vec3::z(), Vec3::x(), Vec3::y()]),
        semi_axes: Vec3::new(0.06, 0.03, 0.025),
    };
    for fingers in [vec![0, 1, 2], vec![0, 1, 2, 3]] {
        let p = preshape_hand(
            &h,
            &e,
            &fingers,
            Some([0.0, 0.0, 1.0, 0.0]),
            &Default::default(),
        )
        .unwrap();
        assert!(!p.from_above, "the major axis is the approach");
        assert!((p.approach - -Vec3::z()).norm() < 1e-9, "{}", p.approach);
        check_preshape(&h, &e, &p);
    }
}

#[test]
fn preshaping_a_lying_object_falls_back_to_coming_from_above() {
    let h = Hand::builtin();
    // a cylinder-like ellipsoid lying on the table: major axis horizontal
    let e = Ellipsoid {
        centre: Vec3::new(0.02, -0.01, 0.03),
        axes: Matrix3::from_columns(&[Vec3::x(), Vec3::y(), Vec3::z()]),
        semi_axes: Vec3::new(0.07, 0.035, 0.03),
    };
    let p = preshape_hand(
        &h,
        &e,
        &[0, 1, 2],
        Some([0.0, 0.0, 1.0, 0.0]),
        &Default::default(),
    )
    .unwrap();
    assert!(p.from_above);
    assert!((p.approach - -Vec3::z()).norm() < 1e-9);
    check_preshape(&h, &e, &p);
}

/// Equilateral about the centre, targets δ_f + r off the ellipsoid, reached by every finger.
pub(crate) fn check_preshape(h: &Hand, e: &Ellipsoid, p: &HandPreshape) {
    let n = p.fingers.len();
    let c = e.centre - p.approach * p.plane_offset;
    for i in 0..n {
        let (a, b) = (p.contacts[i] - c, p.contacts[(i + 1) % n] - c);
        let angle = a.cross(&b).dot(&p.approach).atan2(a.dot(&b));
        let angle = if angle < 0.0 { -angle } else { angle };
        assert!(
            (angle - std::f64::consts::TAU / n as f64).abs() < 1e-6,
            "contacts {i}, {} are {} rad apart",
            (i + 1) % n,
            angle
        );
        assert!((e.level(&p.contacts[i]) - 1.0).abs() < 1e-9);
        let d = (p.targets[i] - p.contacts[i]).norm();
        assert!((d - 0.02 - h.fingertip_radius).abs() < 1e-9, "{d}");
        let f = p.fingers[i];
        let tip = h.fingertip_in_world(&p.palm, f, &p.joints[f]);
        assert!(
            (tip - p.targets[i]).norm() < 1e-4,
            "finger {f} misses by {}",
            (tip - p.targets[i]).norm()
        );
        assert!(tip.z > h.fingertip_radius, "finger {f} below the table");
    }
}

const TRI_URDF: &str = include_str!("../../tests/data/tri_hand/tri_hand.urdf");
const TRI_TOML: &str = include_str!("../../tests/data/tri_hand/tri_hand.toml");

fn tri_hand_with(toml: &str, urdf: &str) -> Result<Hand, HandError> {
    let urdf = urdf.to_string();
    Hand::from_sources(toml, "tri_hand.toml", move |_| Ok(urdf))
}

#[test]
fn a_hand_of_another_design_loads_and_passes_the_kinematics_checks() {
    let h = tri_hand_with(TRI_TOML, TRI_URDF).unwrap();
    assert_eq!(h.name, "tri_hand");
    let names: Vec<&str> = h.fingers.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["a", "thumb", "b"]);
    // the coupled distal joint is not actuated; the continuous one has no limits
    assert_eq!(h.fingers[0].chain.dof(), 2);
    assert!(matches!(
        h.fingers[0].chain.joints[2].drive,
        Drive::Mimic { of: 1, .. }
    ));
    assert_eq!(h.fingers[2].chain.dof(), 3);
    assert!(h.fingers[2].chain.actuated[0].lower.is_infinite());
    assert_eq!(h.fingers[1].chain.joints[0].motion, Motion::Prismatic);
    assert_eq!(h.link_radius, h.fingertip_radius);
    check_kinematics(&h, 1000);
    // the thumb opposes the fingers: straight, its tip and theirs face each other across the
    // palm (x > 0 against x < 0 in the palm frame)
    let zero = |f: usize| DVector::zeros(h.fingers[f].chain.dof());
    assert!(h.fingertip(1, &zero(1)).x > 0.02);
    assert!(h.fingertip(0, &zero(0)).x < -0.02 && h.fingertip(2, &zero(2)).x < -0.02);
}

fn load_error(toml: &str, urdf: &str) -> String {
    tri_hand_with(toml, urdf).unwrap_err().to_string()
}

#[test]
fn bad_hands_give_clear_errors() {
    let e = load_error(TRI_TOML, "<robot name='x'><link name='palm'/>");
    assert!(e.starts_with("tri_hand.urdf: not a valid URDF"), "{e}");
    let e = load_error(&TRI_TOML.replace("\"a_tip\"", "\"a_tipp\""), TRI_URDF);
    assert_eq!(e, "tri_hand.urdf: there is no link named \"a_tipp\"");
    let e = load_error(
        &TRI_TOML.replace("palm_link = \"palm\"", "palm_link = \"hand\""),
        TRI_URDF,
    );
    assert_eq!(e, "tri_hand.urdf: there is no link named \"hand\"");
    // base_link is above the palm, not below it
    let e = load_error(&TRI_TOML.replace("\"b_tip\"", "\"base_link\""), TRI_URDF);
    assert!(
        e.contains("\"base_link\" is not a descendant of the palm link \"palm\""),
        "{e}"
    );
    let e = load_error(
        &TRI_TOML.replace("fingertip_radius = 0.008", "fingertip_radius = -1"),
        TRI_URDF,
    );
    assert!(e.contains("field fingertip_radius"), "{e}");
    let e = load_error(&format!("{TRI_TOML}\npalm = 3\n"), TRI_URDF);
    assert!(
        e.starts_with("tri_hand.toml: not a valid hand.toml") && e.contains("palm"),
        "{e}"
    );
    let e = load_error(
        &TRI_TOML.replace(
            "approach_axis = [0.0, 0.0, 1.0]",
            "approach_axis = [0, 0, 0]",
        ),
        TRI_URDF,
    );
    assert!(e.contains("approach_axis"), "{e}");
    let e = load_error(
        TRI_TOML,
        &TRI_URDF.replace("<mimic joint=\"a_flex\"", "<mimic joint=\"b_flex\""),
    );
    assert!(e.contains("a_curl") && e.contains("mimics b_flex"), "{e}");
    let e = load_error(
        TRI_TOML,
        &TRI_URDF.replace("type=\"prismatic\"", "type=\"floating\""),
    );
    assert!(e.contains("t_slide") && e.contains("not supported"), "{e}");
}

/// Fingertip spheres at the contacts: two side by side on one face, 12 mm apart with a radius
/// of 10 mm, overlap; the same two points pinching a 12 mm plate from both faces do not, nor do
/// points 25 mm apart on one face; the check is the same in any order of the contacts.
#[test]
fn fingertips_apart_tells_side_by_side_from_a_pinch() {
    let r = 0.01;
    let a = Vec3::new(0.0, 0.0, 0.0);
    let up = Vec3::z();
    let side = Vec3::new(0.012, 0.0, 0.0);
    assert!(!fingertips_apart(&[a, side], &[up, up], r));
    assert!(!fingertips_apart(&[side, a], &[up, up], r));
    // a plate 12 mm thick between the two faces: centres 32 mm apart
    let below = Vec3::new(0.0, 0.0, -0.012);
    assert!(fingertips_apart(&[a, below], &[up, -up], r));
    let far = Vec3::new(0.025, 0.0, 0.0);
    assert!(fingertips_apart(
        &[a, far, Vec3::new(0.0, 0.025, 0.0)],
        &[up; 3],
        r
    ));
    // one pair of three too close
    assert!(!fingertips_apart(
        &[a, far, Vec3::new(0.025, 0.005, 0.0)],
        &[up; 3],
        r
    ));
}

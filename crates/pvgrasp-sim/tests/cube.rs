//! The simulation tells a good grasp from a bad one: three fingers 120° apart around a cube's
//! middle, pressing with the grip-force optimisation's set-points, hold it through the lift
//! and the shake; two fingers on one side of it do not.

use nalgebra::Vector3;
use pvgrasp::grip::{grip_forces, GripOptions};
use pvgrasp::mesh::builtin::cuboid;
use pvgrasp_sim::path::HandPath;
use pvgrasp_sim::{simulate, Closure, Phase, SimOptions};

const SIDE: f64 = 0.06;
const RADIUS: f64 = 0.01;

/// Fingertips that start 3 cm off `contacts` along their normals and close onto them in 1 s.
fn straight_in(contacts: &[Vector3<f64>], normals: &[Vector3<f64>]) -> HandPath {
    let at = |off: f64| -> Vec<Vector3<f64>> {
        contacts
            .iter()
            .zip(normals)
            .map(|(c, n)| c + n * (RADIUS + off))
            .collect()
    };
    HandPath {
        times: vec![0.0, 1.0],
        fingertips: vec![at(0.03), at(0.0)],
        links: vec![vec![Vec::new(); contacts.len()]; 2],
        palms: vec![nalgebra::Isometry3::identity(); 2],
        closing_start: 0.0,
        fingertip_radius: RADIUS,
    }
}

/// The contact where the ray from the cube's centre (at half height) at angle `a` (rad) about
/// +z leaves it, and the face's normal.
fn on_cube(a: f64) -> (Vector3<f64>, Vector3<f64>) {
    let d = Vector3::new(a.cos(), a.sin(), 0.0);
    let h = SIDE / 2.0;
    let (normal, s) = if d.x.abs() >= d.y.abs() {
        (Vector3::new(d.x.signum(), 0.0, 0.0), h / d.x.abs())
    } else {
        (Vector3::new(0.0, d.y.signum(), 0.0), h / d.y.abs())
    };
    (Vector3::new(0.0, 0.0, h) + d * s, normal)
}

/// Three fingers 120° apart round the cube's middle, each pressing with `force` (N): the
/// closure and the straight path to it.
fn three_round(force: f64) -> (Closure, HandPath) {
    let (contacts, normals): (Vec<_>, Vec<_>) = (0..3)
        .map(|k| on_cube(std::f64::consts::TAU * k as f64 / 3.0))
        .unzip();
    let path = straight_in(&contacts, &normals);
    let closure = Closure {
        contacts,
        normals,
        set_points: vec![force; 3],
    };
    (closure, path)
}

#[test]
fn three_fingers_round_a_cube_hold_it_and_two_on_one_side_do_not() {
    let cube = cuboid(Vector3::new(SIDE, SIDE, SIDE));
    let center = Vector3::new(0.0, 0.0, SIDE / 2.0);
    let opts = SimOptions::default();
    let (contacts, normals): (Vec<_>, Vec<_>) = (0..3)
        .map(|k| on_cube(std::f64::consts::TAU * k as f64 / 3.0))
        .unzip();
    let grip = grip_forces(&contacts, &normals, &center, SIDE, &GripOptions::default()).unwrap();
    let good = simulate(
        &cube,
        &straight_in(&contacts, &normals),
        &Closure {
            contacts: contacts.clone(),
            normals: normals.clone(),
            set_points: grip.set_points.clone(),
        },
        &opts,
    )
    .unwrap();
    eprintln!("good: {good:?}, set-points {:?}", grip.set_points);
    assert!(good.success, "{good:?}");
    assert!(good.drift_m < 0.01 && good.rotation_deg < 15.0);
    assert_eq!(good.failure, None);
    // planned on the true faces: every finger's normal where it touched is the planned one
    assert_eq!(good.normal_error_deg.len(), 3);
    assert!(
        good.normal_error_deg
            .iter()
            .all(|e| e.is_some_and(|e| e < 1.0)),
        "{:?}",
        good.normal_error_deg
    );
    // the force loop brings each finger's normal force to its set-point
    for (f, s) in good.squeeze_forces.iter().zip(&grip.set_points) {
        assert!(
            (f - s).abs() < 0.25 * s,
            "{f} N against a set-point of {s} N"
        );
    }

    // two fingers side by side on the +x face
    let contacts = vec![
        Vector3::new(SIDE / 2.0, 0.015, SIDE / 2.0),
        Vector3::new(SIDE / 2.0, -0.015, SIDE / 2.0),
    ];
    let normals = vec![Vector3::x(); 2];
    assert!(grip_forces(&contacts, &normals, &center, SIDE, &GripOptions::default()).is_err());
    let bad = simulate(
        &cube,
        &straight_in(&contacts, &normals),
        &Closure {
            contacts: contacts.clone(),
            normals: normals.clone(),
            set_points: vec![2.0, 2.0],
        },
        &opts,
    )
    .unwrap();
    eprintln!("bad: {bad:?}");
    assert!(!bad.success, "{bad:?}");
    assert_ne!(bad.phase, Phase::Held);
    // the failure says how the cube went: it moved or turned past the thresholds
    let why = bad.failure.as_ref().expect("a lost grasp has a failure");
    assert!(why.drift_m > 0.01 || why.turn_deg() > 15.0, "{why:?}");
    assert!(!why.cause().is_empty());
}

#[test]
fn the_outcome_is_the_same_on_every_run() {
    let cube = cuboid(Vector3::new(SIDE, SIDE, SIDE));
    let (closure, path) = three_round(1.5);
    let opts = SimOptions::default();
    let a = simulate(&cube, &path, &closure, &opts).unwrap();
    let b = simulate(&cube, &path, &closure, &opts).unwrap();
    assert_eq!(a, b);
}

/// With the whole hand simulated, a finger link that sweeps through the object's place pushes
/// it away; with fingertips alone the same grasp holds.
#[test]
fn a_link_through_the_object_counts_only_with_the_whole_hand() {
    let cube = cuboid(Vector3::new(SIDE, SIDE, SIDE));
    let (closure, mut path) = three_round(2.0);
    // finger 0's link: a capsule that ends 1 cm inside the cube's top face
    let link = |z: f64| pvgrasp_sim::path::Link {
        a: Vector3::new(0.0, 0.0, z + 0.04),
        b: Vector3::new(0.0, 0.0, z),
        radius: 0.009,
    };
    path.links = vec![
        vec![vec![link(0.09)], Vec::new(), Vec::new()],
        vec![vec![link(SIDE - 0.01)], Vec::new(), Vec::new()],
    ];
    let tips = simulate(&cube, &path, &closure, &SimOptions::default()).unwrap();
    assert!(tips.success, "{tips:?}");
    let whole = SimOptions {
        whole_hand: true,
        ..SimOptions::default()
    };
    let hand = simulate(&cube, &path, &closure, &whole).unwrap();
    assert!(!hand.success, "{hand:?}");
}

/// The regrip recomputes the set-points for the contacts the fingers touch: never below the
/// plan's, and the cube still held.
#[test]
fn the_regrip_keeps_the_plans_margin() {
    let cube = cuboid(Vector3::new(SIDE, SIDE, SIDE));
    let (closure, path) = three_round(1.5);
    let opts = SimOptions {
        regrip: true,
        ..SimOptions::default()
    };
    let o = simulate(&cube, &path, &closure, &opts).unwrap();
    assert!(o.success, "{o:?}");
    assert!(o.set_points.iter().all(|&s| s >= 1.5), "{:?}", o.set_points);
    assert!(o.set_points.iter().any(|&s| s > 1.5), "{:?}", o.set_points);
}

/// Four fingers 90° apart round a puck's rim hold its weight: with compliant fingertip pads
/// (K_t = 1000 N/m) each contact carries its share, well inside its cone. With rigid ones and
/// rapier's soft default contacts (30 Hz) the solver's history left the contacts using far
/// more friction than the weight needs; the stiff contacts (240 Hz) share it either way.
#[test]
fn compliant_fingertips_share_the_weight_and_rigid_ones_on_soft_contacts_lock_in_friction() {
    let (r, h) = (0.05, 0.033);
    let puck = pvgrasp::mesh::builtin::cylinder(r, h, 64);
    let (contacts, normals): (Vec<_>, Vec<_>) = (0..4)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 4.0;
            let n = Vector3::new(a.cos(), a.sin(), 0.0);
            (Vector3::new(0.0, 0.0, h / 2.0) + n * r, n)
        })
        .unzip();
    let path = straight_in(&contacts, &normals);
    let closure = Closure {
        contacts,
        normals,
        set_points: vec![1.8; 4],
    };
    let run = |k_t: f64, contact_frequency: f64| {
        let opts = SimOptions {
            tangential_stiffness: k_t,
            contact_frequency,
            ..SimOptions::default()
        };
        let o = simulate(&puck, &path, &closure, &opts).unwrap();
        assert!(o.success, "K_t = {k_t}: {o:?}");
        assert_eq!(o.friction_use.len(), 4);
        let most = o.friction_use.iter().fold(0.0, |a: f64, &b| a.max(b));
        eprintln!(
            "K_t = {k_t}, {contact_frequency} Hz: friction use {:?}",
            o.friction_use
        );
        most
    };
    // each finger's share of the weight: m g / 4 tangential at 1.8 N normal, μ = 0.5
    let share = 0.1 * 9.81 / 4.0 / (0.5 * 1.8);
    let stiff = SimOptions::default().contact_frequency;
    for k_t in [1000.0, 0.0] {
        let most = run(k_t, stiff);
        assert!(
            most < 1.5 * share,
            "K_t = {k_t}: {most} against a share of {share}"
        );
    }
    let (compliant, rigid) = (run(1000.0, 30.0), run(0.0, 30.0));
    assert!(
        compliant < 1.5 * share,
        "soft contacts: {compliant} against {share}"
    );
    assert!(
        rigid > compliant + 0.1,
        "soft contacts: rigid {rigid}, compliant {compliant}"
    );
}

/// Three fingers 120° apart round a puck, one planned 25 mm outside its rim (the
/// reconstruction larger there than the object): that finger goes on toward it after the
/// closing, the puck still where it rests, until it touches; released with that finger short of
/// it, the other two push the puck across the table.
#[test]
fn a_finger_short_of_the_object_touches_it_before_the_object_is_let_go() {
    let (r, h) = (0.04, 0.04);
    let puck = pvgrasp::mesh::builtin::cylinder(r, h, 64);
    let (mut contacts, normals): (Vec<_>, Vec<_>) = (0..3)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 3.0;
            let n = Vector3::new(a.cos(), a.sin(), 0.0);
            (Vector3::new(0.0, 0.0, h / 2.0) + n * r, n)
        })
        .unzip();
    contacts[0] += normals[0] * 0.025;
    let path = straight_in(&contacts, &normals);
    let closure = Closure {
        contacts,
        normals,
        set_points: vec![4.0; 3],
    };
    let run = |touch_time: f64| {
        let opts = SimOptions {
            touch_time,
            ..SimOptions::default()
        };
        let o = simulate(&puck, &path, &closure, &opts).unwrap();
        eprintln!("touch {touch_time} s: {o:?}");
        o
    };
    let touched = run(SimOptions::default().touch_time);
    assert!(touched.success, "{touched:?}");
    let short = run(0.0);
    assert_eq!(short.phase, Phase::Closing, "{short:?}");
}

/// A damping the explicit impedance law cannot integrate (D dt / m ≥ 2) is refused, not run.
#[test]
fn a_damping_that_would_diverge_is_refused() {
    let cube = cuboid(Vector3::new(SIDE, SIDE, SIDE));
    let (closure, path) = three_round(2.0);
    let opts = SimOptions {
        damping: 40.0,
        ..SimOptions::default()
    };
    let err = simulate(&cube, &path, &closure, &opts).unwrap_err();
    assert!(err.to_string().contains("D dt / m"), "{err}");
    assert!(simulate(&cube, &path, &closure, &SimOptions::default()).is_ok());
}

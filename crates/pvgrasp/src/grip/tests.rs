use super::*;

/// `n` contacts on the equator of a ball of radius `r` (m) centred at the origin, evenly
/// spaced, with outward normals.
fn equator(n: usize, r: f64) -> (Vec<Vec3>, Vec<Vec3>) {
    let normals: Vec<Vec3> = (0..n)
        .map(|i| {
            let a = std::f64::consts::TAU * i as f64 / n as f64;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    (normals.iter().map(|v| v * r).collect(), normals)
}

fn weight_only() -> GripOptions {
    GripOptions {
        min_normal: 0.0,
        friction_safety: 1.0,
        disturbance: None,
        ..GripOptions::default()
    }
}

#[test]
fn three_fingers_round_a_ball_share_the_weight_through_friction() {
    let (p, v) = equator(3, 0.04);
    let opts = weight_only();
    let g = grip_forces(&p, &v, &Vec3::zeros(), 0.04, &opts).unwrap();
    // each contact carries a third of m g by friction, at the cone's edge: c = m g / (3 μ)
    let expected = opts.mass * GRAVITY / (3.0 * opts.mu);
    assert!((g.max_normal - expected).abs() < 1e-6 * expected, "{g:?}");
    let total: Vec3 = g.forces.iter().sum();
    assert!(
        (total - Vec3::new(0.0, 0.0, opts.mass * GRAVITY)).norm() < 1e-7,
        "{total}"
    );
    let torque: Vec3 = p.iter().zip(&g.forces).map(|(p, f)| p.cross(f)).sum();
    assert!(torque.norm() < 1e-7, "{torque}");
    assert!(g.margin);
}

#[test]
fn every_force_lies_in_its_friction_cone_and_the_margin_holds() {
    let (p, v) = equator(4, 0.03);
    let opts = GripOptions::default();
    let mu = opts.mu / opts.friction_safety;
    let g = grip_forces(&p, &v, &Vec3::new(0.0, 0.0, 0.01), 0.05, &opts).unwrap();
    assert!(g.margin, "{g:?}");
    for ((f, n), s) in g.forces.iter().zip(&v).zip(&g.set_points) {
        let c = -f.dot(n);
        let tangential = (f + n * c).norm();
        assert!(c >= opts.min_normal - 1e-7, "{c}");
        assert!(tangential <= mu * c + 1e-7, "{tangential} > μ/s {c}");
        assert!(*s >= c - 1e-7 && *s <= g.max_normal + 1e-7);
    }
    // the margin asks more than the weight alone
    let alone = grip_forces(&p, &v, &Vec3::new(0.0, 0.0, 0.01), 0.05, &weight_only()).unwrap();
    assert!(
        g.max_normal > alone.max_normal + 0.1,
        "{} vs {}",
        g.max_normal,
        alone.max_normal
    );
}

#[test]
fn fingers_on_one_side_cannot_hold() {
    let p = vec![Vec3::new(0.03, 0.01, 0.0), Vec3::new(0.03, -0.01, 0.0)];
    let v = vec![Vec3::x(), Vec3::x()];
    let e = grip_forces(&p, &v, &Vec3::zeros(), 0.03, &GripOptions::default()).unwrap_err();
    assert_eq!(e, GripError::CannotHold { mu: 0.5, max: 20.0 });
}

#[test]
fn a_pinch_holds_the_weight_but_not_a_twist_about_its_axis() {
    // two point contacts cannot resist a torque about the line through them
    let (p, v) = equator(2, 0.03);
    // the least force that holds the weight, below the default floor
    let opts = GripOptions {
        min_normal: 0.1,
        ..GripOptions::default()
    };
    let g = grip_forces(&p, &v, &Vec3::zeros(), 0.03, &opts).unwrap();
    assert!(!g.margin);
    let expected = 0.1 * GRAVITY / (2.0 * 0.5 / opts.friction_safety);
    assert!((g.max_normal - expected).abs() < 1e-5, "{g:?}");
    // with the default floor every finger presses at least that
    let least = GripOptions::default().min_normal;
    let floor = grip_forces(&p, &v, &Vec3::zeros(), 0.03, &GripOptions::default()).unwrap();
    assert!(
        expected < least && (floor.max_normal - least).abs() < 1e-5,
        "{floor:?}"
    );
    assert!(floor.set_points.iter().all(|&c| c >= least - 1e-7));
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let (p, v) = equator(3, 0.03);
    let o = GripOptions::default();
    assert!(grip_forces(&p[..2], &v, &Vec3::zeros(), 0.03, &o).is_err());
    let mut zero = v.clone();
    zero[1] = Vec3::zeros();
    assert!(grip_forces(&p, &zero, &Vec3::zeros(), 0.03, &o).is_err());
    let mut nan = p.clone();
    nan[0].x = f64::NAN;
    assert!(grip_forces(&nan, &v, &Vec3::zeros(), 0.03, &o).is_err());
    assert!(grip_forces(&[], &[], &Vec3::zeros(), 0.03, &o).is_err());
}

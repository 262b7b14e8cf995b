use super::*;
use crate::hand::{preshape_hand, BarrierGains};
use crate::membrane::{Membrane, MembraneParams};
use crate::preshape::Ellipsoid;
use nalgebra::Matrix3;
use std::f64::consts::TAU;

fn ellipsoid(centre: Vec3, semi: Vec3) -> Ellipsoid {
    Ellipsoid {
        centre,
        // the major axis vertical, as the preshape orders them
        axes: Matrix3::from_columns(&[Vec3::z(), Vec3::x(), Vec3::y()]),
        semi_axes: semi,
    }
}

/// The membrane's grid laid directly on `e`, then each point moved along its ray from the
/// centre by `shape` (identity for the ellipsoid itself).
fn surface(e: &Ellipsoid, shape: impl Fn(&Vec3) -> Vec3) -> Snapshot {
    let m = Membrane::on_ellipsoid(e, MembraneParams::default());
    let mut s = m.snapshot();
    s.positions = s.positions.iter().map(&shape).collect();
    s.normals = s.grid.normals(&s.positions);
    s
}

/// Plans to the end on the surface at rest, as the paper (no quality ascent); returns the final
/// grasp and how it ended.
fn plan(snap: &Snapshot, e: &Ellipsoid, fingers: &[usize], gains: Gains) -> (Grasp, Termination) {
    plan_with(snap, e, fingers, gains, false)
}

/// As [`plan`], with the hand's barriers and the table z = 0 when `hand_limits`.
fn plan_with(
    snap: &Snapshot,
    e: &Ellipsoid,
    fingers: &[usize],
    gains: Gains,
    hand_limits: bool,
) -> (Grasp, Termination) {
    let (g, end, _, _) = plan_climbing(snap, e, fingers, gains, hand_limits, climbing(None));
    (g, end)
}

/// The default ascent climbing `measure` (`None`: off).
fn climbing(measure: Option<crate::quality::Measure>) -> Ascent {
    Ascent {
        measure,
        ..Ascent::default()
    }
}

/// The hand preshape on `e`, started away from the optimum: contact 0 turned 25° toward
/// contact 1 about the vertical axis, contact 1 lifted 1.5 cm.
fn perturbed_preshape(
    hand: &Hand,
    e: &Ellipsoid,
    fingers: &[usize],
    table: Option<[f64; 4]>,
) -> crate::hand::HandPreshape {
    let mut pre = preshape_hand(hand, e, fingers, table, &Default::default()).unwrap();
    let turn = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), 25f64.to_radians());
    pre.contacts[0] = e.centre + turn * (pre.contacts[0] - e.centre);
    pre.contacts[1].z += 0.015;
    pre
}

/// As [`plan_with`], with the ascent `ascent`; also returns its moves and the starts it climbed
/// from, and the planner's history.
fn plan_climbing(
    snap: &Snapshot,
    e: &Ellipsoid,
    fingers: &[usize],
    gains: Gains,
    hand_limits: bool,
    ascent: Ascent,
) -> (Grasp, Termination, (usize, usize), Vec<Grasp>) {
    let table = hand_limits.then_some([0.0, 0.0, 1.0, 0.0]);
    let hand = Hand::builtin();
    let pre = perturbed_preshape(&hand, e, fingers, table);
    // the quality forces alone: the hand's barriers and reach (its joint limits, reached by the
    // fingertips 7 cm out on these surfaces) would tilt the truths being tested
    let off = BarrierGains {
        joint_limit: 0.0,
        singularity: 0.0,
        finger: 0.0,
        palm: 0.0,
        table: 0.0,
        ..BarrierGains::default()
    };
    let params = PlannerParams {
        gains,
        barrier: if hand_limits {
            BarrierGains::default()
        } else {
            off
        },
        reach_tolerance: if hand_limits { 1e-3 } else { f64::INFINITY },
        ascent,
        ..PlannerParams::default()
    };
    let mut p = Planner::new(&hand, &pre, snap, table, params);
    let end = loop {
        if let Some(t) = p.step(snap, true) {
            break t;
        }
    };
    let g = p.final_grasp().unwrap();
    eprintln!(
        "  {} after {} grid and {} refinement steps, largest |f'| {:.5} N, plane at z {:.4} m",
        end.name(),
        p.iterations(),
        p.refined_steps(),
        g.max_tangential,
        g.plane.centroid.z
    );
    (
        g.clone(),
        end,
        (p.ascent_moves(), p.starts_climbed()),
        p.history().to_vec(),
    )
}

/// Coplanar within 1 mm, every θ_i within 3° of 2π/n; returns the plane's distance from c_m.
fn check_grasp(name: &str, g: &Grasp, end: Termination) -> f64 {
    let n = g.contacts.len();
    assert_eq!(end, Termination::Converged, "{name}");
    let residual = g.plane.residual(&g.contacts);
    assert!(residual <= 1e-3, "{name}: plane residual {residual} m");
    let mut worst: f64 = 0.0;
    for (i, f) in g.forces.iter().enumerate() {
        let off = (f.angle - TAU / n as f64).abs().to_degrees();
        assert!(off <= 3.0, "{name}: θ_{i} is {off}° off 360°/{n}");
        worst = worst.max(off);
    }
    eprintln!(
        "  {name}: coplanar within {:.3} mm, angles within {worst:.3}°",
        residual * 1e3
    );
    let mut sorted = g.points.clone();
    sorted.sort();
    sorted.dedup();
    assert_eq!(sorted.len(), n, "{name}: contacts share a grid point");
    g.plane_to_center_of_mass()
}

#[test]
fn on_a_sphere_and_an_ellipsoid_the_grasp_is_planar_equilateral_and_through_c_m() {
    let sphere = ellipsoid(Vec3::new(0.0, 0.0, 0.05), Vec3::repeat(0.04));
    // an ellipsoid of revolution about its (vertical) major axis: its sections normal to the
    // approach are circles. On a triaxial one the forces of §V-B themselves balance off
    // equilateral (the area force pulls toward the ends of the section's long axis): 6.8° with
    // semi-axes 6, 3.5 and 3 cm and k_a = k_e = 1.
    let long = ellipsoid(Vec3::new(0.0, 0.0, 0.06), Vec3::new(0.06, 0.035, 0.035));
    for (name, e) in [("sphere", sphere), ("ellipsoid", long)] {
        let snap = surface(&e, |p| *p);
        for fingers in [vec![0, 1, 2], vec![0, 1, 2, 3]] {
            let label = format!("{name}, {} fingers", fingers.len());
            let (g, end) = plan(&snap, &e, &fingers, Gains::default());
            let off = check_grasp(&label, &g, end);
            assert!(off <= 2e-3, "{label}: the grasp plane is {off} m from c_m");
            eprintln!(
                "{label}: {} after {} steps, plane {:.2} mm from c_m",
                end.name(),
                g.iteration,
                off * 1e3
            );
        }
    }
}

/// An upright cylinder of radius `r` from z = 0 to `h`: the point where the ray from the
/// centre through `p` meets it.
fn onto_cylinder(centre: Vec3, r: f64, h: f64) -> impl Fn(&Vec3) -> Vec3 {
    move |p| {
        let d = (p - centre).normalize();
        let radial = (d.x * d.x + d.y * d.y).sqrt();
        let t_side = if radial > 1e-12 {
            r / radial
        } else {
            f64::INFINITY
        };
        let t_cap = if d.z > 1e-12 {
            (h - centre.z) / d.z
        } else if d.z < -1e-12 {
            -centre.z / d.z
        } else {
            f64::INFINITY
        };
        centre + d * t_side.min(t_cap)
    }
}

#[test]
fn on_an_upright_cylinder_k_cm_decides_the_height_of_the_grasp() {
    let (r, h) = (0.03, 0.12);
    let centre = Vec3::new(0.0, 0.0, h / 2.0);
    let e = ellipsoid(centre, Vec3::new(0.075, 0.04, 0.04));
    let snap = surface(&e, onto_cylinder(centre, r, h));
    for fingers in [vec![0, 1, 2], vec![0, 1, 2, 3]] {
        let n = fingers.len();
        let (g, end) = plan(&snap, &e, &fingers, Gains::default());
        let off = check_grasp("cylinder, k_cm = 1", &g, end);
        assert!(off <= 2e-3, "k_cm = 1: the grasp plane is {off} m from c_m");
        let free = Gains {
            k_cm: 0.0,
            ..Gains::default()
        };
        let (g, end) = plan(&snap, &e, &fingers, free);
        check_grasp("cylinder, k_cm = 0", &g, end);
        // the largest equilateral polygon on a cross-section of the cylinder
        let best = 0.5 * n as f64 * r * r * (TAU / n as f64).sin();
        let area = polygon_area(&g.contacts, &g.plane.normal);
        assert!(
            (area / best - 1.0).abs() <= 0.05,
            "k_cm = 0, {n} fingers: area {area} m² against {best} m²"
        );
    }
}

fn polygon_area(points: &[Vec3], normal: &Vec3) -> f64 {
    let c = points.iter().sum::<Vec3>() / points.len() as f64;
    (0..points.len())
        .map(|i| {
            (points[i] - c)
                .cross(&(points[(i + 1) % points.len()] - c))
                .dot(normal)
        })
        .sum::<f64>()
        .abs()
        / 2.0
}

/// An egg upright, wider below its middle: the sphere of radius `r` about `centre` with its
/// sections scaled by 1 − a (z − z_c)/r. Its widest section lies 0.37 r below the centre for
/// a = 0.5, its centre of mass 0.19 r below it.
fn onto_egg(centre: Vec3, r: f64, a: f64) -> impl Fn(&Vec3) -> Vec3 {
    move |p| {
        let d = (p - centre).normalize() * r;
        let s = 1.0 - a * d.z / r;
        centre + Vec3::new(d.x * s, d.y * s, d.z)
    }
}

/// The egg of the tests below: radius r, skew a (see `onto_egg`), centred 6 cm up.
const EGG_RADIUS: f64 = 0.04;
const EGG_SKEW: f64 = 0.5;

fn egg_centre() -> Vec3 {
    Vec3::new(0.0, 0.0, 0.06)
}

/// The egg's ellipsoid (the membrane's start) and its surface.
fn egg() -> (Ellipsoid, Snapshot) {
    let e = ellipsoid(egg_centre(), Vec3::repeat(EGG_RADIUS));
    let snap = surface(&e, onto_egg(egg_centre(), EGG_RADIUS, EGG_SKEW));
    (e, snap)
}

/// The paper's k_cm = 0 result (§VII-B): the grasp plane leaves c_m for the section with the
/// largest polygon. (With k_cm = 1, per unit of ρ, the plane stops part of the way to c_m: the
/// area force pushes up the egg's slope as hard as f_cm pulls back.)
#[test]
fn on_an_egg_k_cm_0_takes_the_grasp_to_a_larger_section_away_from_c_m() {
    let (r, a, centre) = (EGG_RADIUS, EGG_SKEW, egg_centre());
    let (e, snap) = egg();
    // the egg's sections: radius r √(1 − u²) (1 − a u) at height z_c + u r, widest where
    // 2a u² − u − a = 0
    let u_widest = (1.0 - (1.0 + 8.0 * a * a).sqrt()) / (4.0 * a);
    let widest = r * (1.0 - u_widest * u_widest).sqrt() * (1.0 - a * u_widest);
    for fingers in [vec![0, 1, 2], vec![0, 1, 2, 3]] {
        let n = fingers.len();
        let (held, end) = plan(&snap, &e, &fingers, Gains::default());
        let off_held = check_grasp("egg, k_cm = 1", &held, end);
        let free = Gains {
            k_cm: 0.0,
            ..Gains::default()
        };
        let (g, end) = plan(&snap, &e, &fingers, free);
        let off_free = check_grasp("egg, k_cm = 0", &g, end);
        let (area_held, area_free) = (
            polygon_area(&held.contacts, &held.plane.normal),
            polygon_area(&g.contacts, &g.plane.normal),
        );
        let best = 0.5 * n as f64 * widest * widest * (TAU / n as f64).sin();
        eprintln!(
            "egg, {n} fingers: k_cm = 1 plane {:.1} mm from c_m, area {:.2} cm²; k_cm = 0 {:.1} mm, \
             {:.2} cm² (widest section's polygon {:.2} cm², at z {:.4} m; grasp at z {:.4} m)",
            off_held * 1e3,
            area_held * 1e4,
            off_free * 1e3,
            area_free * 1e4,
            best * 1e4,
            centre.z + u_widest * r,
            g.plane.centroid.z
        );
        assert!(
            off_free > off_held + 2e-3,
            "{n} fingers: k_cm = 0 leaves the plane {off_free} m from c_m, k_cm = 1 {off_held} m"
        );
        assert!(
            area_free > area_held,
            "{n} fingers: k_cm = 0 area {area_free} m², k_cm = 1 {area_held} m²"
        );
        assert!(
            (area_free / best - 1.0).abs() <= 0.01,
            "{n} fingers: k_cm = 0 area {area_free} m² against the widest section's {best} m²"
        );
    }
}

/// The ascent climbs Q3 from the paper's grasp (the quality forces alone, as the tests above):
/// never lower, the fingers in their order, the plane within 30° of the preshape's and with
/// k_cm = 1 within 2 mm of c_m (or no farther than the paper's grasp had them).
#[test]
fn the_ascent_raises_q3_from_the_papers_grasp_keeping_the_order_and_the_plane() {
    use crate::quality::Measure;
    let (e, snap) = egg();
    let q3 = |g: &Grasp| q3_on(&snap, g);
    let mut climbed = 0;
    for k_cm in [1.0, 0.0] {
        let gains = Gains {
            k_cm,
            ..Gains::default()
        };
        let fingers = [0, 1, 2, 3];
        let (paper, _, (none, _), _) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), false, climbing(None));
        let q3_ascent = climbing(Some(Measure::Q3));
        let (up, _, (moves, _), _) = plan_climbing(&snap, &e, &fingers, gains, false, q3_ascent);
        let (before, after) = (q3(&paper), q3(&up));
        eprintln!("egg, k_cm = {k_cm}: Q3 {before:.4} -> {after:.4} in {moves} moves");
        assert_eq!(none, 0);
        assert!(
            after >= before,
            "k_cm = {k_cm}: Q3 fell from {before} to {after}"
        );
        assert!(keeps_order(
            &up.contacts,
            &up.center_of_mass,
            &up.plane.normal
        ));
        if k_cm > 0.0 {
            let limit = paper.plane_to_center_of_mass().max(2e-3) + 1e-9;
            assert!(up.plane_to_center_of_mass() <= limit);
        }
        // the plane's tilt from the preshape's within 30°, or the paper's grasp's
        let pre = perturbed_preshape(&Hand::builtin(), &e, &fingers, None);
        let normal = GraspPlane::of_preshape(&pre).normal;
        let limit = paper.plane.tilt_from(&normal).max(30f64.to_radians()) + 1e-9;
        let tilt = up.plane.tilt_from(&normal);
        assert!(tilt <= limit, "the plane tilted {}°", tilt.to_degrees());
        if after > before {
            climbed += 1;
            assert!(moves > 0);
        }
    }
    assert!(climbed > 0, "the ascent moved no grasp");
}

/// Q3 of grasp `g` on `snap` (ρ the surface's largest distance from c_m).
fn q3_on(snap: &Snapshot, g: &Grasp) -> f64 {
    quality_on(snap, g).q3
}

/// Q1, Q2 and Q3 of `g` on `snap`.
fn quality_on(snap: &Snapshot, g: &Grasp) -> crate::quality::Quality {
    use crate::quality::{grasp_quality, QualityOptions};
    let rho = snap
        .positions
        .iter()
        .map(|p| (p - g.center_of_mass).norm())
        .fold(0.0, f64::max);
    grasp_quality(
        &g.contacts,
        &g.normals,
        &g.center_of_mass,
        rho,
        &QualityOptions::default(),
    )
    .unwrap()
}

/// Three and four fingers, each with k_cm = 1 and 0.
fn three_and_four_fingers() -> Vec<(Vec<usize>, Gains)> {
    let with = |k_cm| Gains {
        k_cm,
        ..Gains::default()
    };
    [vec![0, 1, 2], vec![0, 1, 2, 3]]
        .into_iter()
        .flat_map(|f| [(f.clone(), with(1.0)), (f, with(0.0))])
        .collect()
}

/// The egg with bumps of ±4 mm, 11 round and 9 up: a surface of many local optima.
fn bumpy_egg() -> (Ellipsoid, Snapshot) {
    let e = ellipsoid(egg_centre(), Vec3::repeat(EGG_RADIUS));
    let egg = onto_egg(egg_centre(), EGG_RADIUS, EGG_SKEW);
    let snap = surface(&e, |p| {
        let q = egg(p);
        let d = q - egg_centre();
        let bump =
            1.0 + 0.1 * (11.0 * d.y.atan2(d.x)).sin() * (9.0 * (d.z / d.norm()).asin()).cos();
        egg_centre() + d * bump
    });
    (e, snap)
}

/// The largest distance (m) a contact moves from one grasp of `history` to the next.
fn largest_step(history: &[Grasp]) -> f64 {
    history
        .windows(2)
        .flat_map(|w| {
            w[0].contacts
                .iter()
                .zip(&w[1].contacts)
                .map(|(a, b)| (a - b).norm())
        })
        .fold(0.0, f64::max)
}

/// The ascent from four starts (the paper's grasp and three turns of it) ends no lower than
/// from the paper's grasp alone, which is one of them, from eight (four tilts besides) no
/// lower than from four, and from ten (with k_cm = 0, two shifts besides) no lower than from
/// eight — on the bumpy egg (one ring) higher at least once — and from the paper's grasp on,
/// the trajectory's grasps follow the way to the start taken and the climb from it in steps
/// shorter than two via-point spacings. With k_cm = 1 there are no shifted starts.
#[test]
fn more_starts_never_end_lower_and_the_turn_to_a_start_is_followed() {
    use crate::quality::Measure;
    let (e, snap) = bumpy_egg();
    let shifted = |starts: usize, start_tilt: f64, start_shift: f64| Ascent {
        starts,
        start_tilt,
        start_shift,
        max_ring: 1,
        ..climbing(Some(Measure::Q3))
    };
    let from = |starts: usize, start_tilt: f64| shifted(starts, start_tilt, 0.0);
    let tilt = 15f64.to_radians();
    let mut higher = 0;
    for (fingers, gains) in three_and_four_fingers() {
        let k_cm = gains.k_cm;
        let (_, _, _, paper) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), false, climbing(None));
        let (one, _, _, _) = plan_climbing(&snap, &e, &fingers, gains.clone(), false, from(1, 0.0));
        let (four, _, _, h4) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), false, from(4, 0.0));
        let (eight, _, _, h8) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), false, from(4, tilt));
        let (ten, _, _, h10) =
            plan_climbing(&snap, &e, &fingers, gains, false, shifted(4, tilt, 0.4));
        let [q_one, q_four, q_eight, q_ten] = [one, four, eight, ten].map(|g| q3_on(&snap, &g));
        // from the paper's grasp on: the way to the start and the climb
        let step = [&h4, &h8, &h10]
            .map(|h| largest_step(&h[paper.len() - 1..]))
            .into_iter()
            .fold(0.0, f64::max);
        eprintln!(
            "bumpy egg, {} fingers, k_cm = {k_cm}: Q3 {q_one:.5} from one start, {q_four:.5} \
             from four, {q_eight:.5} from eight (tilted too), {q_ten:.5} with the shifts; \
             largest step after the paper's grasp {:.1} mm",
            fingers.len(),
            step * 1e3
        );
        if k_cm > 0.0 {
            assert_eq!(q_ten, q_eight, "shifted starts with k_cm = {k_cm}");
        }
        assert!(q_ten >= q_eight, "Q3 {q_ten} with the shifts < {q_eight}");
        assert!(q_four >= q_one, "Q3 {q_four} from four starts < {q_one}");
        assert!(
            q_eight >= q_four,
            "Q3 {q_eight} from eight starts < {q_four}"
        );
        assert!(
            step < 2.0 * super::ascent::TRAIL_SPACING,
            "a contact jumped {step} m"
        );
        higher += usize::from(q_four > q_one)
            + usize::from(q_eight > q_four)
            + usize::from(q_ten > q_eight);
    }
    assert!(higher > 0, "more starts never got higher");
}

/// A start the hand cannot follow the whole way is climbed from the last via point it held when
/// that is far enough along (`Ascent::start_least_way`): with the hand's limits on the bumpy
/// egg and tilts wide enough that fingers fall out of reach on the way, more starts are climbed
/// than when only whole ways count, the climbs from those that are whole are the same, so the
/// grasp is never lower, and the trajectory follows the way as far as it went.
#[test]
fn a_start_followed_part_of_the_way_is_climbed_from_where_the_hand_last_held() {
    use crate::quality::Measure;
    let (e, snap) = bumpy_egg();
    let least = |start_least_way: f64| Ascent {
        start_tilt: 35f64.to_radians(),
        start_least_way,
        max_ring: 2,
        ..climbing(Some(Measure::Q1))
    };
    let mut more = 0;
    for (fingers, gains) in three_and_four_fingers() {
        let (_, _, _, paper) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), true, climbing(None));
        let (whole, _, (_, whole_starts), _) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), true, least(1.0));
        let (part, _, (_, part_starts), h) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), true, least(0.25));
        let q = |g: &Grasp| quality_on(&snap, g).q1;
        let step = largest_step(&h[paper.len() - 1..]);
        eprintln!(
            "{} fingers, k_cm = {}: {whole_starts} starts climbed, Q1 {:.5}; with a quarter of \
             the way {part_starts}, Q1 {:.5}; largest step {:.1} mm",
            fingers.len(),
            gains.k_cm,
            q(&whole),
            q(&part),
            step * 1e3
        );
        assert!(part_starts >= whole_starts);
        assert!(q(&part) >= q(&whole), "{} < {}", q(&part), q(&whole));
        assert!(
            step < 2.0 * super::ascent::TRAIL_SPACING,
            "a contact jumped {step} m"
        );
        more += usize::from(part_starts > whole_starts);
    }
    assert!(more > 0, "no start was followed only part of the way");
}

/// The ascent widens its rings only where one ring has nothing better, so that (no crease
/// penalty) it ends no lower than the one-ring climb — on a bumpy egg, whose dimples stop a
/// one-ring climb, higher at least once.
#[test]
fn wider_rings_never_end_lower_than_one_and_get_past_local_optima() {
    use crate::quality::Measure;
    let (e, snap) = bumpy_egg();
    let plain = |max_ring: usize| Ascent {
        max_ring,
        crease_penalty: 0.0,
        starts: 1,
        start_tilt: 0.0,
        start_shift: 0.0,
        ..climbing(Some(Measure::Q3))
    };
    let mut higher = 0;
    for (fingers, gains) in three_and_four_fingers() {
        let k_cm = gains.k_cm;
        let (one, _, (m1, _), _) =
            plan_climbing(&snap, &e, &fingers, gains.clone(), false, plain(1));
        let (wide, _, (m6, _), _) = plan_climbing(&snap, &e, &fingers, gains, false, plain(6));
        let (q_one, q_wide) = (q3_on(&snap, &one), q3_on(&snap, &wide));
        eprintln!(
            "bumpy egg, {} fingers, k_cm = {k_cm}: Q3 {q_one:.5} in {m1} moves of one ring, \
             {q_wide:.5} in {m6} up to six",
            fingers.len()
        );
        assert!(
            q_wide >= q_one,
            "Q3 {q_wide} up to six rings < {q_one} with one"
        );
        higher += usize::from(q_wide > q_one);
    }
    assert!(higher > 0, "wider rings never got higher");
}

/// Pair moves (`pair_ring` 1) start where the one-contact climb of one ring stops, so the climb
/// with them ends no lower — on the bumpy egg higher at least once (seen: 4 of the 8 cases,
/// Q1 with 4 fingers 0.590 → 0.642 under the c_m constraint); with k_cm = 1 the plane keeps
/// its limit, and the trajectory follows both contacts of a pair move in short steps.
#[test]
fn pair_moves_never_end_lower_and_climb_past_the_plane_constraint() {
    use crate::quality::Measure;
    let (e, snap) = bumpy_egg();
    let with = |measure: Measure, pair_ring: usize| Ascent {
        max_ring: 1,
        pair_ring,
        starts: 1,
        start_tilt: 0.0,
        start_shift: 0.0,
        crease_penalty: 0.0,
        ..climbing(Some(measure))
    };
    let mut higher = 0;
    for (fingers, gains) in three_and_four_fingers() {
        let k_cm = gains.k_cm;
        for measure in [Measure::Q1, Measure::Q3] {
            let run = |pair_ring| {
                plan_climbing(
                    &snap,
                    &e,
                    &fingers,
                    gains.clone(),
                    false,
                    with(measure, pair_ring),
                )
            };
            let ((single, _, _, _), (paired, _, _, history)) = (run(0), run(1));
            let (paper, _, _, before) =
                plan_climbing(&snap, &e, &fingers, gains.clone(), false, climbing(None));
            let of = |g: &Grasp| measure.of(&quality_on(&snap, g));
            let (q_single, q_paired) = (of(&single), of(&paired));
            let off = |g: &Grasp| {
                let plane = GraspPlane::fit(&g.contacts, &Vec3::z());
                (g.center_of_mass - plane.centroid).dot(&plane.normal).abs()
            };
            let off_centre = off(&paired);
            let step = largest_step(&history[before.len() - 1..]);
            eprintln!(
                "bumpy egg, {} fingers, k_cm = {k_cm}, {measure:?}: {q_single:.5} one contact \
                 at a time, {q_paired:.5} with pairs; plane {:.2} mm from c_m",
                fingers.len(),
                off_centre * 1e3
            );
            assert!(q_paired >= q_single, "{q_paired} with pairs < {q_single}");
            if k_cm > 0.0 {
                let limit = off(&paper).max(Ascent::default().plane_tolerance);
                assert!(off_centre <= limit + 1e-9, "plane {off_centre} m from c_m");
            }
            assert!(
                step < 2.0 * super::ascent::TRAIL_SPACING,
                "a contact jumped {step} m"
            );
            higher += usize::from(q_paired > q_single * (1.0 + 1e-9));
        }
    }
    assert!(higher > 0, "pair moves never got higher");
}

/// With the crease penalty the ascent leaves a contact on a crease — here the paper's contact 0
/// on the egg, its normal turned 90° (creasing its ring too) — for a point whose normal is not
/// creased; without it, the contact stays.
#[test]
fn a_creased_contact_moves_off_its_crease() {
    use crate::quality::Measure;
    let (e, snap) = egg();
    let fingers = [0, 1, 2];
    let gains = Gains::default();
    let (paper, _, _, _) = plan_climbing(&snap, &e, &fingers, gains.clone(), false, climbing(None));
    let nearest = |p: &Vec3| super::ascent::nearest_point(&snap.positions, p);
    let k = nearest(&paper.contacts[0]);
    let mut creased = snap.clone();
    let turn = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), 90f64.to_radians());
    creased.normals[k] = turn * creased.normals[k];
    let threshold = Ascent::default().crease_threshold;
    let worst = |g: &Grasp| {
        g.contacts
            .iter()
            .map(|c| creased.crease_angle(nearest(c)))
            .fold(0.0, f64::max)
    };
    let q3 = climbing(Some(Measure::Q3));
    let unpenalised = Ascent {
        crease_penalty: 0.0,
        ..q3
    };
    let (stay, _, _, _) = plan_climbing(&creased, &e, &fingers, gains.clone(), false, unpenalised);
    let (moved, _, _, _) = plan_climbing(&creased, &e, &fingers, gains, false, q3);
    let (before, after) = (worst(&stay).to_degrees(), worst(&moved).to_degrees());
    eprintln!("the most creased contact: {before:.1}° without the penalty, {after:.1}° with it");
    assert!(
        worst(&stay) > threshold,
        "the crease was left without the penalty"
    );
    assert!(
        worst(&moved) <= threshold,
        "a contact ended creased by {after:.1}°"
    );
}

/// `rank_below(v)` is the largest value `ascent::ranked` puts below v: it and every value
/// under it rank below v, the next value up ranks with v; none for 0 and values not finite.
#[test]
fn rank_below_is_the_top_of_the_rank_under() {
    use super::ascent::{rank_below, ranked};
    let mut rng = crate::rng::SplitMix64::new(11);
    for i in 0..2000 {
        let magnitude = 10f64.powf(-9.0 + 9.0 * rng.next_f64());
        let v = if i % 2 == 0 { magnitude } else { -magnitude };
        let below = rank_below(v).expect("a finite nonzero value");
        assert!(
            below < v && ranked(below) < ranked(v),
            "{below} ranks with {v}"
        );
        let lower = below - 1e-9 * below.abs();
        assert!(ranked(lower) < ranked(v), "{lower} ranks with {v}");
        let next_up = if below > 0.0 {
            f64::from_bits(below.to_bits() + 1)
        } else {
            f64::from_bits(below.to_bits() - 1)
        };
        assert_eq!(ranked(next_up), ranked(v), "{next_up} ranks below {v}");
    }
    for v in [0.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(rank_below(v), None, "{v}");
    }
}

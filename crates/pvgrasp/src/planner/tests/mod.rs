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
    let s = m.snapshot();
    Snapshot::new(s.step, s.grid, s.positions.iter().map(&shape).collect())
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

/// `plan_climbing`'s hand preshape (perturbed on `e`), parameters and table: with
/// `hand_limits` the hand's barriers, a 1 mm reach and the table at z = 0, else the quality
/// forces alone.
fn climbing_setup(
    hand: &Hand,
    e: &Ellipsoid,
    fingers: &[usize],
    gains: Gains,
    hand_limits: bool,
    ascent: Ascent,
) -> (HandPreshape, PlannerParams, Option<[f64; 4]>) {
    let table = hand_limits.then_some([0.0, 0.0, 1.0, 0.0]);
    let pre = perturbed_preshape(hand, e, fingers, table);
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
    (pre, params, table)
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
    let hand = Hand::builtin();
    let (pre, params, table) = climbing_setup(&hand, e, fingers, gains, hand_limits, ascent);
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

mod ascent;

/// The standoff's offsets skipped by the distance's Lipschitz bound (`SurfaceQuery::standoff`)
/// give the standoff of the plain search, a query at every offset, to the bit: at every grid
/// point of a cylinder (its rims creased, where the search runs past δ_f) and of a pinched
/// ellipsoid, for δ_f of 5, 20 and 40 mm.
#[test]
fn the_standoff_skipping_offsets_is_the_plain_search_to_the_bit() {
    let plain = |q: &SurfaceQuery, p: &Vec3, v: &Vec3, delta: f64| -> f64 {
        let short = |t: f64| q.nearer_than(&(p + v * t), delta - 1e-4);
        surface::first_clear_offset(delta, short).unwrap_or(2.0 * delta)
    };
    let e = ellipsoid(Vec3::new(0.0, 0.0, 0.08), Vec3::new(0.08, 0.05, 0.05));
    let c = e.centre;
    let pinched = move |p: &Vec3| c + (p - c) * (1.0 - 0.5 * (-((p.z - c.z) / 0.02).powi(2)).exp());
    let mut beyond = 0;
    for snap in [
        surface(&e, onto_cylinder(c, 0.04, 0.12)),
        surface(&e, pinched),
    ] {
        let q = SurfaceQuery::new(&snap).unwrap();
        for delta in [0.005, 0.02, 0.04] {
            for (p, v) in snap.positions.iter().zip(snap.normals()) {
                let expected = plain(&q, p, v, delta);
                beyond += usize::from(expected > delta);
                assert_eq!(
                    q.standoff(p, v, delta).to_bits(),
                    expected.to_bits(),
                    "{p:?}"
                );
            }
        }
    }
    assert!(beyond > 100, "only {beyond} standoffs past δ_f");
}

/// The pseudo-normals made from the grid (`PseudoNormals`) are parry's (`TriMeshFlags::ORIENTED`)
/// to the bit, and so is the inside test by them, on smooth, creased, pinched and rough
/// surfaces, for points near the surface inside and out and on its vertices and edges.
#[test]
fn the_pseudo_normals_and_the_inside_test_are_parrys_to_the_bit() {
    use parry3d_f64::math::Vector as PVec;
    use parry3d_f64::query::PointQueryWithLocation;
    use parry3d_f64::shape::{TriMesh, TriMeshFlags};
    let e = ellipsoid(Vec3::new(0.0, 0.0, 0.08), Vec3::new(0.08, 0.05, 0.05));
    let c = e.centre;
    let pinched = move |p: &Vec3| c + (p - c) * (1.0 - 0.5 * (-((p.z - c.z) / 0.02).powi(2)).exp());
    let mut rng = crate::rng::SplitMix64::new(11);
    let noise: Vec<f64> = (0..20_000).map(|_| 0.8 + 0.4 * rng.next_f64()).collect();
    let rough = {
        let count = std::cell::Cell::new(0);
        move |p: &Vec3| {
            let k = count.get();
            count.set(k + 1);
            c + (p - c) * noise[k % noise.len()]
        }
    };
    let (mut inside, mut outside) = (0, 0);
    for snap in [
        surface(&e, |p| *p),
        surface(&e, onto_cylinder(c, 0.04, 0.12)),
        surface(&e, pinched),
        surface(&e, rough),
    ] {
        let vertices: Vec<PVec> = snap
            .positions
            .iter()
            .map(|p| PVec::new(p.x, p.y, p.z))
            .collect();
        let parry = TriMesh::with_flags(
            vertices.clone(),
            snap.grid.triangles().to_vec(),
            TriMeshFlags::ORIENTED,
        )
        .unwrap();
        let theirs = parry.pseudo_normals().unwrap();
        let ours = super::pseudo_normals::PseudoNormals::new(&snap.grid, &snap.positions);
        let bits = |v: &PVec| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
        assert_eq!(ours.vertices.len(), theirs.vertices_pseudo_normal.len());
        for (a, b) in ours.vertices.iter().zip(&theirs.vertices_pseudo_normal) {
            assert_eq!(bits(a), bits(b));
        }
        for (a, b) in ours.edges.iter().zip(&theirs.edges_pseudo_normal) {
            for (x, y) in a.iter().zip(b) {
                assert_eq!(bits(x), bits(y));
            }
        }
        // points off the surface by up to ±8 mm, and its vertices and edge midpoints themselves
        let q = SurfaceQuery::new(&snap).unwrap();
        let t = snap.grid.triangles();
        let mut points: Vec<Vec3> = Vec::new();
        for (k, (p, n)) in snap.positions.iter().zip(snap.normals()).enumerate() {
            points.push(p + n * (0.016 * rng.next_f64() - 0.008));
            points.push(*p);
            let [a, b, _] = t[k % t.len()].map(|i| snap.positions[i as usize]);
            points.push((a + b) * 0.5 + n * (2e-3 * rng.next_f64() - 1e-3));
        }
        for p in &points {
            let (proj, _) =
                parry.project_local_point_and_get_location(PVec::new(p.x, p.y, p.z), false);
            let got = q.project(p);
            assert_eq!(got.inside, proj.is_inside, "{p:?}");
            assert_eq!(
                bits(&PVec::new(got.point.x, got.point.y, got.point.z)),
                bits(&proj.point)
            );
            if got.inside {
                inside += 1;
            } else {
                outside += 1;
            }
        }
    }
    assert!(
        inside > 1000 && outside > 1000,
        "{inside} inside, {outside} outside"
    );
}

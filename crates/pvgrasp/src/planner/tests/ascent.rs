//! The ascent's tests (`ascent.rs`, `starts.rs`): it never ends lower than it starts, keeps
//! the fingers' order and the plane limits, follows the way to each start, and gets past
//! local optima with wider rings and pair moves.

use super::*;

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
/// lower than from four, from ten (with k_cm = 0, two shifts besides) no lower than from
/// eight, and with four fingers from twelve (two saddles besides) no lower than from ten — on
/// the bumpy egg (one ring) higher at least once — and from the paper's grasp on, the
/// trajectory's grasps follow the way to the start taken and the climb from it in steps
/// shorter than two via-point spacings. With k_cm = 1 there are no shifted starts, with three
/// fingers no saddles.
#[test]
fn more_starts_never_end_lower_and_the_turn_to_a_start_is_followed() {
    use crate::quality::Measure;
    let (e, snap) = bumpy_egg();
    let bent = |starts: usize, start_tilt: f64, start_shift: f64, start_saddle: f64| Ascent {
        starts,
        start_tilt,
        start_shift,
        start_saddle,
        max_ring: 1,
        ..climbing(Some(Measure::Q3))
    };
    let shifted = |starts, start_tilt, start_shift| bent(starts, start_tilt, start_shift, 0.0);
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
        let (ten, _, _, h10) = plan_climbing(
            &snap,
            &e,
            &fingers,
            gains.clone(),
            false,
            shifted(4, tilt, 0.4),
        );
        let (twelve, _, _, h12) =
            plan_climbing(&snap, &e, &fingers, gains, false, bent(4, tilt, 0.4, 0.2));
        let [q_one, q_four, q_eight, q_ten, q_twelve] =
            [one, four, eight, ten, twelve].map(|g| q3_on(&snap, &g));
        // from the paper's grasp on: the way to the start and the climb
        let step = [&h4, &h8, &h10, &h12]
            .map(|h| largest_step(&h[paper.len() - 1..]))
            .into_iter()
            .fold(0.0, f64::max);
        eprintln!(
            "bumpy egg, {} fingers, k_cm = {k_cm}: Q3 {q_one:.5} from one start, {q_four:.5} \
             from four, {q_eight:.5} from eight (tilted too), {q_ten:.5} with the shifts, \
             {q_twelve:.5} with the saddles; largest step after the paper's grasp {:.1} mm",
            fingers.len(),
            step * 1e3
        );
        if k_cm > 0.0 {
            assert_eq!(q_ten, q_eight, "shifted starts with k_cm = {k_cm}");
        }
        if fingers.len() < 4 {
            assert_eq!(q_twelve, q_ten, "saddles with {} fingers", fingers.len());
        }
        assert!(
            q_twelve >= q_ten,
            "Q3 {q_twelve} with the saddles < {q_ten}"
        );
        assert!(q_ten >= q_eight, "Q3 {q_ten} with the shifts < {q_eight}");
        assert!(q_four >= q_one, "Q3 {q_four} from four starts < {q_one}");
        assert!(
            q_eight >= q_four,
            "Q3 {q_eight} from eight starts < {q_four}"
        );
        assert!(
            step < 2.0 * crate::planner::ascent::TRAIL_SPACING,
            "a contact jumped {step} m"
        );
        higher += usize::from(q_four > q_one)
            + usize::from(q_eight > q_four)
            + usize::from(q_ten > q_eight)
            + usize::from(q_twelve > q_ten);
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
            step < 2.0 * crate::planner::ascent::TRAIL_SPACING,
            "a contact jumped {step} m"
        );
        more += usize::from(part_starts > whole_starts);
    }
    assert!(more > 0, "no start was followed only part of the way");
}

/// The default ascent climbing `measure` from the paper's grasp alone, without the crease
/// penalty: the climb whose variants the tests below compare.
fn one_start_no_crease(measure: crate::quality::Measure) -> Ascent {
    Ascent {
        starts: 1,
        start_tilt: 0.0,
        start_shift: 0.0,
        crease_penalty: 0.0,
        ..climbing(Some(measure))
    }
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
        ..one_start_no_crease(Measure::Q3)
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
        ..one_start_no_crease(measure)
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
                step < 2.0 * crate::planner::ascent::TRAIL_SPACING,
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
    let nearest = |p: &Vec3| crate::planner::ascent::nearest_point(&snap.positions, p);
    let k = nearest(&paper.contacts[0]);
    let turn = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), 90f64.to_radians());
    let mut normals = snap.normals().to_vec();
    normals[k] = turn * normals[k];
    let creased = Snapshot::with_normals(
        snap.step,
        snap.grid.clone(),
        snap.positions.clone(),
        normals,
    );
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
    use crate::planner::ascent::{rank_below, ranked};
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

/// The grasp a plan's climbs ended on is a fixed point of the climb (`Planner::climb_from`,
/// Table I's check of the global optimum): climbed from again with the hand the plan left
/// there, on a planner of its own on the surface at rest, the hand holds it and no move is
/// made (at its grid points); and a climb from a grasp one ring off it ends no lower than that grasp.
#[test]
fn a_climb_from_where_the_climbs_ended_makes_no_move() {
    use crate::quality::Measure;
    let (e, snap) = bumpy_egg();
    let hand = Hand::builtin();
    let mut moved_up = 0;
    for (fingers, gains) in three_and_four_fingers() {
        for measure in [Measure::Q1, Measure::Q3] {
            let ascent = Ascent {
                max_ring: 3,
                ..climbing(Some(measure))
            };
            let (pre, params, table) =
                climbing_setup(&hand, &e, &fingers, gains.clone(), true, ascent);
            let mut planner = Planner::new(&hand, &pre, &snap, table, params.clone());
            while planner.step(&snap, true).is_none() {}
            let end = planner.final_grasp().unwrap().clone();
            let at_rest = planner.surface_at_rest().unwrap();
            let fresh = Planner::on_surface_at_rest(&hand, &pre, &snap, at_rest, table, params);
            let again = fresh.climb_from(&snap, &end.points, &end.palm, &end.joints);
            let value = |c: &[Vec3], n: &[Vec3]| {
                measure
                    .evaluate(
                        c,
                        n,
                        &end.center_of_mass,
                        rho_of(&snap, &end),
                        &Default::default(),
                    )
                    .unwrap()
            };
            eprintln!(
                "{} fingers, k_cm = {}, {measure:?}: {:.5}, from there {} moves",
                fingers.len(),
                gains.k_cm,
                value(&end.contacts, &end.normals),
                again.moves
            );
            assert!(again.held, "the hand let go of the plan's own grasp");
            // (at its grid points: a contact the refinement left off the grid, and no move
            // took there, is climbed from the grid point nearest it)
            assert_eq!((again.moves, &again.points), (0, &end.points));
            // one contact a ring off: the climb back ends no lower than where it started
            let ring = snap.grid.ring(end.points[0]);
            let Some(&k) = ring.iter().find(|k| !end.points.contains(k)) else {
                continue;
            };
            let mut off = end.points.clone();
            off[0] = k;
            let from = fresh.climb_from(&snap, &off, &end.palm, &end.joints);
            let (c, n): (Vec<Vec3>, Vec<Vec3>) = off
                .iter()
                .map(|&p| (snap.positions[p], snap.normal(p)))
                .unzip();
            if from.moves > 0 {
                assert!(value(&from.contacts, &from.normals) >= value(&c, &n) - 1e-12);
                moved_up += 1;
            }
        }
    }
    assert!(moved_up > 0, "no climb from a grasp a ring off moved");
}

/// ρ of `g` on `snap`: the surface's largest distance from its c_m (m).
fn rho_of(snap: &Snapshot, g: &Grasp) -> f64 {
    snap.positions
        .iter()
        .map(|p| (p - g.center_of_mass).norm())
        .fold(0.0, f64::max)
}

/// An upright cylinder of radius `CAN_RADIUS` and half-height `CAN_HALF_HEIGHT` (m) with
/// rounded edges (the superquadric of exponent 8), centred on the egg's centre.
fn can() -> (Ellipsoid, Snapshot) {
    const CAN_RADIUS: f64 = 0.025;
    const CAN_HALF_HEIGHT: f64 = 0.05;
    let c = egg_centre();
    let e = ellipsoid(c, Vec3::new(CAN_HALF_HEIGHT, CAN_RADIUS, CAN_RADIUS));
    let snap = surface(&e, |p| {
        let d = p - c;
        let m = 8.0;
        let t = ((d.xy().norm() / CAN_RADIUS).powf(m) + (d.z.abs() / CAN_HALF_HEIGHT).powf(m))
            .powf(-1.0 / m);
        c + d * t
    });
    (e, snap)
}

/// With four fingers on a can, the two saddle starts (`Ascent::start_saddle`: contacts bent
/// alternately up and down) never end lower than the other starts alone, and higher at least
/// once (Q3 at both k_cm, by 14–15%: its best grasps hold the can at alternate heights, which
/// no climb from a turn, tilt or shift of the paper's planar grasp reached).
#[test]
fn saddle_starts_reach_the_grasps_at_two_heights() {
    use crate::quality::Measure;
    let (e, snap) = can();
    let mut higher = 0;
    for measure in [Measure::Q1, Measure::Q3] {
        for k_cm in [1.0, 0.0] {
            let gains = Gains {
                k_cm,
                ..Gains::default()
            };
            let with = |start_saddle| Ascent {
                start_saddle,
                ..climbing(Some(measure))
            };
            let fingers = [0, 1, 2, 3];
            let (flat, _, (_, n_flat), _) =
                plan_climbing(&snap, &e, &fingers, gains.clone(), false, with(0.0));
            let (bent, _, (_, n_bent), _) =
                plan_climbing(&snap, &e, &fingers, gains, false, with(0.2));
            let q = |g: &Grasp| measure.of(&quality_on(&snap, g));
            let heights: Vec<String> = bent
                .contacts
                .iter()
                .map(|p| format!("{:.1}", (p.z - egg_centre().z) * 1e3))
                .collect();
            eprintln!(
                "can, {measure:?}, k_cm = {k_cm}: {:.5} from {n_flat} starts, {:.5} from \
                 {n_bent} with the saddles (heights {} mm)",
                q(&flat),
                q(&bent),
                heights.join(", ")
            );
            assert!(q(&bent) >= q(&flat), "{} < {}", q(&bent), q(&flat));
            higher += usize::from(q(&bent) > q(&flat));
        }
    }
    assert!(higher > 0, "the saddles never got higher");
}

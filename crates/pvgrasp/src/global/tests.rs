use super::refine::{best_and_near, best_fitting, refinement_trials};
use super::*;
use crate::hand::preshape_hand;
use crate::membrane::{Membrane, MembraneParams};
use crate::preshape::Ellipsoid;
use nalgebra::Matrix3;

const TABLE: Option<[f64; 4]> = Some([0.0, 0.0, 1.0, 0.0]);

/// An upright ellipsoid (3 × 3 × 4 cm semi-axes, its bottom 1 cm above the table) built
/// directly, and the hand preshaped on it with `n` fingers.
fn setup(n: usize) -> (Snapshot, Vec3, f64, Hand, HandPreshape) {
    let e = Ellipsoid {
        centre: Vec3::new(0.0, 0.0, 0.05),
        axes: Matrix3::from_columns(&[Vec3::z(), Vec3::x(), Vec3::y()]),
        semi_axes: Vec3::new(0.04, 0.03, 0.03),
    };
    let snap = Membrane::on_ellipsoid(&e, MembraneParams::default()).snapshot();
    let (_, c) = snap.volume_centroid();
    let rho = snap
        .positions
        .iter()
        .map(|p| (p - c).norm())
        .fold(0.0, f64::max);
    let hand = Hand::builtin();
    let fingers: Vec<usize> = (0..n).collect();
    let pre = preshape_hand(&hand, &e, &fingers, TABLE, &Default::default()).unwrap();
    (snap, c, rho, hand, pre)
}

/// A search of `measure` over a coarse candidate set (`candidates` points, `random_grasps`
/// random grasps, no refinement) with a looser c_m tolerance (5 mm), so that some subsets of so
/// few points meet it.
fn coarse(measure: Measure, candidates: usize, random_grasps: usize) -> GlobalOptions {
    GlobalOptions {
        measure,
        candidates,
        random_grasps,
        refine: false,
        plane_tolerance: 5e-3,
        ..GlobalOptions::default()
    }
}

#[test]
fn branch_and_bound_finds_the_best_subset_and_beats_random_grasps() {
    let (snap, c, rho, hand, pre) = setup(3);
    let input = SearchInput::new(&snap, c, rho, &hand, &pre, TABLE);
    for measure in Measure::ALL {
        let opts = coarse(measure, 18, 0);
        let found = global_search(&input, &opts).unwrap();
        // every subset of the same candidates, measured: none better than the walk's result
        let candidates = farthest_points(&snap.positions, &input.eligible(), 18);
        let mut brute = 0.0f64;
        for s in subsets(candidates.len(), 3) {
            let points: Vec<usize> = s.iter().map(|&i| candidates[i]).collect();
            let Some(points) = input.ordered(&points) else {
                continue;
            };
            if input.through_center(&points, &opts) {
                if let Some(g) = input.score(&points, &opts) {
                    brute = brute.max(g.value);
                }
            }
        }
        assert!(brute > 0.0, "{measure:?}: no feasible subset");
        assert!(
            (found.value - brute).abs() <= 1e-12 * brute,
            "{measure:?}: {} vs {brute}",
            found.value
        );
    }
    // the whole search against 1,000 random feasible grasps drawn here with another seed
    let opts = GlobalOptions {
        measure: Measure::Q1,
        candidates: 20,
        ..GlobalOptions::default()
    };
    let found = global_search(&input, &opts).unwrap();
    let other = GlobalOptions {
        seed: 12345,
        ..opts.clone()
    };
    let random = random_feasible(&input, &other, &input.eligible());
    assert_eq!(random.len(), 1000, "random feasible grasps");
    let best_random = random.iter().map(|s| s.value).fold(0.0, f64::max);
    // (the same grasp may come out in another finger order: a last-digit difference)
    assert!(
        found.value >= best_random * (1.0 - 1e-12),
        "{} < {best_random}",
        found.value
    );
    // the result obeys the constraints: the fingertips apart at the contacts, the hand fits,
    // the plane is through c_m
    let (p, n) = (found.contacts.clone(), found.normals.clone());
    assert!(fingertips_apart(&p, &n, hand.fingertip_radius));
    // (its hand: fitted from the grasp it was refined from, which a fit from the preshape may
    // not find): every fingertip centre its standoff (δ_f on this smooth surface) + radius off
    // its contact, no two fingers colliding
    let fit = &found.hand;
    let standoffs = input.standoffs(&found.points, 0.02);
    assert!(
        standoffs.iter().all(|&t| (t - 0.02).abs() < 1e-12),
        "{standoffs:?}"
    );
    for (i, &f) in pre.fingers.iter().enumerate() {
        let target = p[i] + n[i] * (standoffs[i] + hand.fingertip_radius);
        let reached = hand.fingertip_in_world(&fit.palm, f, &fit.joints[f]);
        assert!(
            (reached - target).norm() <= 1e-3,
            "finger {f} off by {}",
            (reached - target).norm()
        );
    }
    let configs: Vec<_> = pre.fingers.iter().map(|&f| (f, &fit.joints[f])).collect();
    assert!(crate::hand::fingers_collide(&hand, &configs).is_none());
    let plane = GraspPlane::fit(&p, &Vec3::z());
    assert!((c - plane.centroid).dot(&plane.normal).abs() <= 2e-3);
    assert!(found.search.contains("farthest-point"));
    // the near optima: other sets of contacts, each within 1% of the optimum's value and not
    // above it (the ellipsoid is round about z: its optima come in a family)
    let points_of = |contacts: &[Vec3]| -> Vec<usize> {
        let at = |q: &Vec3| snap.positions.iter().position(|p| p == q).unwrap();
        contacts.iter().map(at).collect()
    };
    let sorted = |mut p: Vec<usize>| {
        p.sort_unstable();
        p
    };
    assert!(
        !found.near_optima.is_empty(),
        "no near optimum on a round object"
    );
    let mut sets = vec![sorted(found.points.clone())];
    for near in &found.near_optima {
        let points = points_of(near);
        let v = input.value(&points, &opts).unwrap();
        assert!(
            v <= found.value && v >= (1.0 - NEAR_OPTIMUM) * found.value,
            "{v} against {}",
            found.value
        );
        let set = sorted(points);
        assert!(!sets.contains(&set), "a set of contacts twice");
        sets.push(set);
    }
}

/// The best of the refined grasps is the highest, of equal values the lower points; the near
/// optima are the others within `NEAR_OPTIMUM` of it, best first, each set of contacts once
/// and never the best's in another finger order.
#[test]
fn the_near_optima_are_the_other_sets_of_contacts_within_a_hundredth() {
    let (snap, c, rho, hand, pre) = setup(3);
    let input = SearchInput::new(&snap, c, rho, &hand, &pre, TABLE);
    let fit = HandFit {
        palm: nalgebra::Isometry3::identity(),
        joints: Vec::new(),
        residual: 0.0,
    };
    let scored = |points: [usize; 3], value: f64| Scored {
        points: points.to_vec(),
        value,
        hand: fit.clone(),
    };
    let refined = vec![
        scored([7, 8, 9], 0.985),
        scored([1, 2, 3], 1.0),
        scored([4, 5, 6], 0.995),
        scored([3, 1, 2], 1.0),
        scored([0, 1, 2], 1.0),
        scored([4, 5, 6], 0.995),
        scored([2, 1, 0], 1.0),
        scored([10, 11, 12], 0.991),
    ];
    let (best, near) = best_and_near(&input, refined).unwrap();
    assert_eq!(best.points, vec![0, 1, 2]);
    let contacts = |p: [usize; 3]| p.map(|k| snap.positions[k]).to_vec();
    assert_eq!(
        near,
        vec![
            contacts([1, 2, 3]),
            contacts([4, 5, 6]),
            contacts([10, 11, 12])
        ]
    );
    assert!(best_and_near(&input, Vec::new()).is_none());
}

/// The refinement's step, ranked by the measure's bound and measured a batch at a time, takes
/// the move that measuring every trial would (the best the hand fits); and pair moves, tried
/// where the one-contact refinement of one ring stops, never end it lower.
#[test]
fn refinement_takes_the_best_fitting_move_and_pairs_never_end_lower() {
    let (snap, c, rho, hand, pre) = setup(4);
    let input = SearchInput::new(&snap, c, rho, &hand, &pre, TABLE);
    let mut higher = 0;
    for measure in Measure::ALL {
        let opts = coarse(measure, 12, 100);
        let found = global_search(&input, &opts).unwrap();
        let start = input.score(&found.points, &opts).unwrap();
        for pairs in [false, true] {
            let trials = refinement_trials(&input, &opts, &start.points, 1, pairs);
            assert!(!trials.is_empty(), "{measure:?}: no trials");
            // (the hand of each fitted from the grasp refined, as the refinement fits it)
            let brute = trials
                .iter()
                .filter_map(|p| {
                    Some(Scored {
                        points: p.clone(),
                        value: input.value(p, &opts)?,
                        hand: input.hand_at(p, &opts, Some(&start))?,
                    })
                })
                .filter(|s| s.value > start.value)
                .max_by(|a, b| {
                    a.value
                        .total_cmp(&b.value)
                        .then_with(|| b.points.cmp(&a.points))
                });
            let ranked = best_fitting(&input, &opts, trials, &start);
            assert_eq!(
                ranked.map(|s| s.points),
                brute.map(|s| s.points),
                "{measure:?}, pairs {pairs}"
            );
        }
        let single = GlobalOptions {
            refine: true,
            refine_rings: 1,
            refine_pair_ring: 0,
            ..opts.clone()
        };
        let paired = GlobalOptions {
            refine_pair_ring: 1,
            ..single.clone()
        };
        let (a, _) = refine(&input, &single, start.clone());
        let (b, _) = refine(&input, &paired, start);
        eprintln!(
            "{measure:?}: refined {:.5} one contact at a time, {:.5} with pairs",
            a.value, b.value
        );
        assert!(
            b.value >= a.value,
            "{measure:?}: {} with pairs < {}",
            b.value,
            a.value
        );
        assert!(input.plane_constraints_hold(&input.contacts(&b.points).0, &paired));
        higher += usize::from(b.value > a.value);
    }
    assert!(higher > 0, "pair moves never refined higher");
}

#[test]
fn subsets_and_farthest_points_are_what_they_say() {
    assert_eq!(subsets(5, 3).len(), 10);
    assert_eq!(subsets(4, 4), vec![vec![0, 1, 2, 3]]);
    assert!(subsets(2, 3).is_empty());
    let positions: Vec<Vec3> = (0..10).map(|k| Vec3::new(k as f64, 0.0, 0.0)).collect();
    let all: Vec<usize> = (0..10).collect();
    // the farthest from the centroid (an end), then the other end, then the middle
    let chosen = farthest_points(&positions, &all, 3);
    assert!(chosen[..2] == [0, 9] || chosen[..2] == [9, 0], "{chosen:?}");
    assert!(chosen[2] == 4 || chosen[2] == 5);
}

#[test]
fn the_refinement_starts_from_the_best_grasps_and_from_grasps_apart() {
    let (snap, c, rho, hand, pre) = setup(3);
    let input = SearchInput::new(&snap, c, rho, &hand, &pre, TABLE);
    let opts = GlobalOptions {
        random_grasps: 300,
        ..GlobalOptions::default()
    };
    let mut merged = Met::default();
    merged.merge(random_feasible(&input, &opts, &input.eligible()));
    let met = merged.grasps;
    assert!(met.len() > 2 * REFINED, "{} grasps met", met.len());
    assert!(met.windows(2).all(|w| w[0].value >= w[1].value));
    // d_M between two grasps (m), from its definition
    let d_m = |a: &Scored, b: &Scored| {
        a.points
            .iter()
            .map(|&i| {
                b.points
                    .iter()
                    .map(|&j| (snap.positions[i] - snap.positions[j]).norm())
                    .fold(f64::INFINITY, f64::min)
            })
            .fold(0.0, f64::max)
    };
    // the greedy spread: the best grasps each farther than the separation from those before
    let mut spread: Vec<usize> = Vec::new();
    for (i, m) in met.iter().enumerate() {
        if spread.len() < REFINED && spread.iter().all(|&j| d_m(m, &met[j]) > SEED_SEPARATION) {
            spread.push(i);
        }
    }
    let expected: Vec<&Vec<usize>> = (0..met.len())
        .filter(|i| *i < REFINED || spread.contains(i))
        .map(|i| &met[i].points)
        .collect();
    let chosen = seeds(&input, met.clone());
    let chosen: Vec<&Vec<usize>> = chosen.iter().map(|s| &s.points).collect();
    assert_eq!(chosen, expected);
    // more seeds than the best alone, some of them beyond the best REFINED
    assert!(
        chosen.len() > REFINED && chosen.len() <= 2 * REFINED,
        "{}",
        chosen.len()
    );
    assert!(spread.iter().any(|&i| i >= REFINED));
}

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

#[test]
fn branch_and_bound_finds_the_best_subset_and_beats_random_grasps() {
    let (snap, c, rho, hand, pre) = setup(3);
    let input = SearchInput::new(&snap, c, rho, &hand, &pre, TABLE);
    for measure in Measure::ALL {
        // a coarse candidate set: looser plane constraints, so that some subsets meet them
        let opts = GlobalOptions {
            measure,
            candidates: 18,
            random_grasps: 0,
            refine: false,
            plane_tolerance: 5e-3,
            max_plane_tilt: 30f64.to_radians(),
            ..GlobalOptions::default()
        };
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
    // the result obeys the constraints: the hand fits, the plane is through c_m
    let (p, n) = (found.contacts.clone(), found.normals.clone());
    assert!(hand_fits(&hand, &pre, &p, &n, 0.02, 1e-3).is_some());
    let plane = GraspPlane::fit(&p, &Vec3::z());
    assert!((c - plane.centroid).dot(&plane.normal).abs() <= 2e-3);
    assert!(found.search.contains("farthest-point"));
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

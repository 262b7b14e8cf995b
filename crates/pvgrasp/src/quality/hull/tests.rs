//! Tests of the hull: closed, every point inside, every facet through its vertices, the least
//! offset grown from the facet nearest the origin (and a floor's early exit), and the turned
//! facets against the solved ones.

use super::*;
use crate::rng::SplitMix64;
use std::collections::HashMap;

/// A closed surface: every ridge (a facet's vertices but one) shared by exactly two facets.
fn check_closed<const D: usize>(facets: &[Facet<D>]) {
    let mut ridges: HashMap<Vec<usize>, usize> = HashMap::new();
    for f in facets {
        for u in 0..D {
            let mut key: Vec<usize> = (0..D).filter(|&t| t != u).map(|t| f.vertices[t]).collect();
            key.sort_unstable();
            *ridges.entry(key).or_default() += 1;
        }
    }
    assert!(ridges.values().all(|&c| c == 2));
}

/// Every point on the inner side of every facet, and every facet through D of the points.
fn check<const D: usize>(points: &[[f64; D]], facets: &[Facet<D>]) {
    for f in facets {
        for p in points {
            assert!(
                height(f, p) <= 1e-9,
                "{f:?}: a point {} above",
                height(f, p)
            );
        }
        for &v in &f.vertices {
            assert!(height(f, &points[v]).abs() <= 1e-9);
        }
    }
}

#[test]
fn a_cube_has_twelve_triangles_and_its_centre_is_half_a_side_inside() {
    let mut points: Vec<[f64; 3]> = (0..8)
        .map(|k| [(k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64])
        .collect();
    points.push([0.5, 0.5, 0.5]);
    points.push([0.5, 0.5, 1.0]); // on a face
    let facets = convex_hull(&points).unwrap();
    check(&points, &facets);
    assert_eq!(facets.len(), 12);
    let centre = [0.5; 3];
    let inset = facets
        .iter()
        .map(|f| -height(f, &centre))
        .fold(f64::INFINITY, f64::min);
    assert!((inset - 0.5).abs() < 1e-12);
}

#[test]
fn random_points_in_six_dimensions_are_all_inside_their_hull() {
    let mut rng = SplitMix64::new(7);
    for _ in 0..20 {
        let points: Vec<[f64; 6]> = (0..30)
            .map(|_| std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0))
            .collect();
        let facets = convex_hull(&points).unwrap();
        check(&points, &facets);
        check_closed(&facets);
    }
}

/// Points on a sphere are all vertices of their hull: each added point sees many facets, and its
/// new facets are paired by turning about their ridges' faces through many visible ones
/// (`across_apex`); with hundreds of points the hull is still closed (every edge of two
/// triangles) and holds every point.
#[test]
fn hundreds_of_points_on_a_sphere_make_a_closed_hull_with_every_point_a_vertex() {
    let mut rng = SplitMix64::new(11);
    let sphere = |rng: &mut SplitMix64| loop {
        let p: [f64; 3] = std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0);
        let r = dot(&p, &p).sqrt();
        if r > 0.1 && r < 1.0 {
            return p.map(|v| v / r);
        }
    };
    let points: Vec<[f64; 3]> = (0..400).map(|_| sphere(&mut rng)).collect();
    let facets = convex_hull(&points).unwrap();
    check(&points, &facets);
    // Euler: a closed triangulated sphere with V vertices has 2V − 4 triangles
    let mut on_hull = vec![false; points.len()];
    for f in &facets {
        for &v in &f.vertices {
            on_hull[v] = true;
        }
    }
    assert!(on_hull.iter().all(|&v| v));
    assert_eq!(facets.len(), 2 * points.len() - 4);
    check_closed(&facets);
    // and 6-D points past 128 of them
    let points: Vec<[f64; 6]> = (0..160)
        .map(|_| std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0))
        .collect();
    check(&points, &convex_hull(&points).unwrap());
}

/// Every facet, though turned from its predecessors about their ridges (`rotated`), is the
/// hyperplane through its D vertices that the null vector of its edges gives (`oriented`).
#[test]
fn a_facet_turned_about_a_ridge_is_the_plane_through_its_vertices() {
    let mut rng = SplitMix64::new(5);
    for n in [8, 16, 32] {
        let points: Vec<[f64; 6]> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0))
            .collect();
        let centre: [f64; 6] =
            std::array::from_fn(|k| points.iter().map(|p| p[k]).sum::<f64>() / n as f64);
        for f in convex_hull(&points).unwrap() {
            let solved = oriented(&points, f.vertices, &centre);
            let apart = (0..6)
                .map(|k| (f.normal[k] - solved.normal[k]).abs())
                .fold((f.offset - solved.offset).abs(), f64::max);
            assert!(apart < 1e-10, "{f:?} against {solved:?}");
        }
    }
}

/// Where the two facets' normals cancel, or their turn misses a vertex, the facet is solved
/// from its vertices instead.
#[test]
fn a_turn_that_cancels_or_misses_a_vertex_falls_back_to_the_null_vector() {
    let points = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
    let interior = [0.0, 1.0, 0.0];
    let plane = |normal: [f64; 3]| Facet {
        vertices: [0, 1, 2],
        normal,
        offset: 0.0,
    };
    let solved = oriented(&points, [0, 1, 2], &interior);
    assert_eq!(solved.normal.map(|v| v + 0.0), [0.0, -1.0, 0.0]);
    let p = points[2];
    // opposite normals, the apex as far above one as below the other: no turn
    let cancelling = (&plane([0.0, 0.0, 1.0]), &plane([0.0, 0.0, -1.0]));
    // a turn to the plane x = 0, which misses vertex 1
    let missing = (&plane([0.0, 0.0, 1.0]), &plane([1.0, 0.0, 0.0]));
    for pair in [cancelling, missing] {
        assert_eq!(
            rotated(&points, [0, 1, 2], pair, &p, &interior, 1e-11),
            solved
        );
    }
}

/// 24 random points in 6-D, round the origin (its hull about it), but every third cloud
/// (`cloud` % 3 = 2) off it, so that the origin is mostly outside its hull.
fn cloud_round_or_off(rng: &mut SplitMix64, cloud: usize) -> Vec<[f64; 6]> {
    let shift = if cloud % 3 == 2 { 1.5 } else { 0.9 };
    (0..24)
        .map(|_| std::array::from_fn(|_| rng.next_f64() * 2.0 - shift))
        .collect()
}

/// Given a floor, the least offset grown to from the facet nearest the origin is the whole
/// hull's least offset (to 1e-12 of the points' scale) when that is above the floor and above
/// 0; the whole hull when the origin is outside it; and when the least offset is at or below
/// the floor, a facet of the whole hull at or below it. Clouds round the origin and clouds off
/// it (the origin outside their hull).
#[test]
fn the_least_offset_above_a_floor_is_the_whole_hulls() {
    let mut rng = SplitMix64::new(11);
    let (mut given_up, mut grown, mut whole_hulls) = (0, 0, 0);
    for cloud in 0..60 {
        let points = cloud_round_or_off(&mut rng, cloud);
        let whole = convex_hull(&points).unwrap();
        let least = whole.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
        for floor in [least - 1e-3, least + 1e-9, least + 0.1, f64::NEG_INFINITY] {
            match least_offset_above(&points, floor).unwrap() {
                Least::Offset(offset) => {
                    assert!(least > 0.0 && least > floor, "least {least}, floor {floor}");
                    assert!((offset - least).abs() <= 1e-12, "{offset} against {least}");
                    grown += 1;
                }
                Least::Hull(facets) => {
                    assert!(
                        least <= 0.0 && least > floor,
                        "least {least}, floor {floor}"
                    );
                    let mut got = facets.iter().map(|f| f.vertices).collect::<Vec<_>>();
                    let mut want = whole.iter().map(|f| f.vertices).collect::<Vec<_>>();
                    for v in got.iter_mut().chain(want.iter_mut()) {
                        v.sort_unstable();
                    }
                    got.sort_unstable();
                    want.sort_unstable();
                    assert_eq!(got, want);
                    whole_hulls += 1;
                }
                Least::Below(facet) => {
                    assert!(least <= floor, "least {least}, floor {floor}");
                    // a facet of the whole hull (its hyperplane), at or below the floor
                    assert!(facet.offset <= floor);
                    assert!(whole.iter().any(|f| {
                        (f.offset - facet.offset).abs() < 1e-12
                            && f.normal
                                .iter()
                                .zip(&facet.normal)
                                .all(|(a, b)| (a - b).abs() < 1e-9)
                    }));
                    given_up += 1;
                }
            }
        }
    }
    assert_eq!(given_up, 120);
    assert!(
        grown > 40 && whole_hulls > 20,
        "{grown} grown, {whole_hulls} whole"
    );
}

/// The facets grown until the least offset is known hold it (to 1e-12), are fewer than the
/// whole hull's where the origin is inside (24 points in 6-D round it), and are the whole hull
/// where it is not.
#[test]
fn the_nearest_facets_hold_the_least_offset() {
    let mut rng = SplitMix64::new(29);
    let (mut fewer, mut inside) = (0, 0);
    for cloud in 0..30 {
        let points = cloud_round_or_off(&mut rng, cloud);
        let whole = convex_hull(&points).unwrap();
        let nearest = nearest_facets(&points).unwrap();
        let least = |f: &[Facet<6>]| f.iter().map(|f| f.offset).fold(f64::INFINITY, f64::min);
        assert!((least(&nearest) - least(&whole)).abs() <= 1e-12);
        if least(&whole) > 0.0 {
            inside += 1;
            fewer += usize::from(nearest.len() < whole.len());
        } else {
            assert_eq!(nearest.len(), whole.len());
        }
    }
    assert!(inside > 10 && fewer == inside, "{fewer} of {inside} fewer");
}

#[test]
fn flat_or_bad_points_are_told_apart() {
    let flat: Vec<[f64; 3]> = (0..10).map(|k| [k as f64, (k * k) as f64, 0.0]).collect();
    assert_eq!(convex_hull(&flat), Err(HullError::Flat { rank: 2 }));
    let bad = vec![[0.0, f64::NAN, 0.0]];
    assert_eq!(convex_hull(&bad), Err(HullError::NotFinite(0)));
    assert_eq!(convex_hull::<3>(&[]), Err(HullError::Flat { rank: 0 }));
}

/// The buffers kept from hull to hull on a thread (`with_buffers`) leave nothing behind: a
/// small hull built after a large one, and after a floor gave one up half built, is the hull
/// built on a fresh thread.
#[test]
fn a_hull_after_others_on_one_thread_is_the_hull_built_afresh() {
    let mut rng = SplitMix64::new(23);
    let mut cloud = |n: usize| -> Vec<[f64; 6]> {
        (0..n)
            .map(|_| std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0))
            .collect()
    };
    let (large, small) = (cloud(60), cloud(12));
    let fresh = {
        let small = small.clone();
        std::thread::spawn(move || convex_hull(&small).unwrap())
            .join()
            .unwrap()
    };
    convex_hull(&large).unwrap();
    assert!(matches!(
        least_offset_above(&large, f64::INFINITY).unwrap(),
        Least::Below(_)
    ));
    assert_eq!(convex_hull(&small).unwrap(), fresh);
}

/// Nearly degenerate clouds (32 points in 6-D, each one of 7 centres moved by at most 1e-7 to
/// 1e-13) give a hull, or a flat or broken one as an error, never a panic: rounding can leave a
/// point's horizon open, and the hull built on it had indexed a facet that was never made.
/// (Such hulls can also come out wrong by up to 1e-4, as before this test; see the notes.)
#[test]
fn nearly_degenerate_clouds_give_a_hull_or_an_error_never_a_panic() {
    let mut rng = SplitMix64::new(31);
    let (mut hulls, mut flat, mut broken) = (0, 0, 0);
    for trial in 0..700 {
        let centres: Vec<[f64; 6]> = (0..7)
            .map(|_| std::array::from_fn(|_| rng.next_f64() * 2.0 - 1.0))
            .collect();
        let scale = 10f64.powi(-7 - trial % 7);
        let points: Vec<[f64; 6]> = (0..32)
            .map(|k| {
                let c = centres[k % centres.len()];
                std::array::from_fn(|d| c[d] + scale * (rng.next_f64() - 0.5))
            })
            .collect();
        match convex_hull(&points) {
            Ok(facets) => {
                assert!(!facets.is_empty());
                hulls += 1;
            }
            Err(HullError::Flat { .. }) => flat += 1,
            Err(HullError::Broken(_)) => broken += 1,
            Err(e) => panic!("{e}"),
        }
    }
    eprintln!("{hulls} hulls, {flat} flat, {broken} broken of 700");
    assert!(
        broken > 0,
        "no horizon broke: the test no longer reaches the guard"
    );
}

//! Q1, Q2, Q3 against an independent implementation written here from INTERFACE.md's
//! definitions (no code shared with `pvgrasp::quality`): Q1 and Q2 from the eigenvalues of GᵀG
//! instead of an SVD, Q3 by brute force over every 6-subset of the wrenches (a hyperplane through
//! six of them with all on one side supports a facet). Analytic grasps of a sphere and a box,
//! random grasps, and the invariants: rigid motions that permute the axes and translations,
//! Q3 = 0 with every normal in one half-space, Q3 never decreasing as μ grows.

use nalgebra::{DMatrix, Matrix3, SMatrix};
use pvgrasp::quality::{grasp_quality, QualityError, QualityOptions};
use pvgrasp::rng::SplitMix64;
use pvgrasp::Vec3;

/// (Q1, Q2) from the definitions: G column by column, singular values as the square roots of
/// GᵀG's eigenvalues.
fn reference_q1_q2(p: &[Vec3], n: &[Vec3], c: &Vec3, rho: f64) -> (f64, f64) {
    let g = DMatrix::from_fn(6, p.len(), |r, i| {
        let f = -n[i].normalize();
        let t = (p[i] - c).cross(&f) / rho;
        [f.x, f.y, f.z, t.x, t.y, t.z][r]
    });
    let gtg = g.transpose() * &g;
    let eig = gtg.symmetric_eigenvalues();
    let s: Vec<f64> = eig.iter().map(|v| v.max(0.0).sqrt()).collect();
    (
        s.iter().cloned().fold(f64::INFINITY, f64::min),
        s.iter().product(),
    )
}

/// The cone wrenches from the definitions.
fn reference_wrenches(
    p: &[Vec3],
    n: &[Vec3],
    c: &Vec3,
    rho: f64,
    mu: f64,
    m: usize,
) -> Vec<[f64; 6]> {
    let mut out = Vec::new();
    for (pi, ni) in p.iter().zip(n) {
        let ni = ni.normalize();
        // the world axis least aligned with the normal, x then y then z on ties
        let axes = [Vec3::x(), Vec3::y(), Vec3::z()];
        let k = (0..3)
            .min_by(|&a, &b| {
                ni.dot(&axes[a])
                    .abs()
                    .partial_cmp(&ni.dot(&axes[b]).abs())
                    .unwrap()
                    .then(a.cmp(&b))
            })
            .unwrap();
        let t1 = ni.cross(&axes[k]).normalize();
        let t2 = ni.cross(&t1);
        for j in 0..m {
            let a = 2.0 * std::f64::consts::PI * j as f64 / m as f64;
            let f = -ni + mu * (a.cos() * t1 + a.sin() * t2);
            let t = (pi - c).cross(&f) / rho;
            out.push([f.x, f.y, f.z, t.x, t.y, t.z]);
        }
    }
    out
}

/// Q3 by brute force: every 6-subset of affinely independent wrenches spans a hyperplane; those
/// with every wrench on one side support the hull, and the nearest to the origin is Q3 (0 when
/// the origin is not strictly inside or no such hyperplane exists).
fn reference_q3(w: &[[f64; 6]]) -> f64 {
    let n = w.len();
    let mut best = f64::INFINITY;
    let mut any = false;
    let mut idx = [0usize, 1, 2, 3, 4, 5];
    loop {
        // the hyperplane through the six: normal = null vector of the 5 differences, by SVD
        let base = w[idx[0]];
        let m =
            SMatrix::<f64, 6, 6>::from_fn(|r, k| if r == 0 { 0.0 } else { w[idx[r]][k] - base[k] });
        let svd = m.svd(false, true);
        let s = svd.singular_values;
        let vt = svd.v_t.unwrap();
        let (small, k) = s
            .iter()
            .enumerate()
            .map(|(k, v)| (*v, k))
            .min_by(|a, b| a.0.partial_cmp(&b.0).unwrap())
            .unwrap();
        let second = s
            .iter()
            .enumerate()
            .filter(|(j, _)| *j != k)
            .map(|(_, v)| *v)
            .fold(f64::INFINITY, f64::min);
        if second > 1e-9 && small < 1e-12 * s.max().max(1.0) {
            let normal: Vec<f64> = (0..6).map(|j| vt[(k, j)]).collect();
            let dot = |p: &[f64; 6]| (0..6).map(|j| normal[j] * p[j]).sum::<f64>();
            let offset = dot(&base);
            let (mut above, mut below) = (false, false);
            for p in w {
                let h = dot(p) - offset;
                above |= h > 1e-9;
                below |= h < -1e-9;
            }
            if !(above && below) {
                any = true;
                // the origin's distance, signed: positive when on the hull's side
                let inside = if above { offset } else { -offset };
                best = best.min(-inside);
            }
        }
        // next 6-subset in lexicographic order
        let mut i = 5;
        loop {
            if idx[i] < n - 6 + i {
                idx[i] += 1;
                for j in i + 1..6 {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
            if i == 0 {
                return if any && best > 1e-12 { best } else { 0.0 };
            }
            i -= 1;
        }
    }
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1e-12)
}

/// A random grasp: `n` contacts on a unit sphere about a random centre, normals tilted
/// randomly off the radial direction by up to 30°.
fn random_grasp(rng: &mut SplitMix64, n: usize) -> (Vec<Vec3>, Vec<Vec3>, Vec3) {
    let mut unit = || {
        let v = Vec3::new(
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
            rng.next_f64() - 0.5,
        );
        v.normalize()
    };
    let c = unit() * 0.1;
    let mut p = Vec::new();
    let mut normals = Vec::new();
    for _ in 0..n {
        let r = unit();
        p.push(c + r * 0.05);
        normals.push((r + unit() * 0.5).normalize());
    }
    (p, normals, c)
}

#[test]
fn analytic_grasps_of_a_box_and_a_sphere() {
    // three contacts at face centres of a box (c = 0, ρ = 1): G's columns are orthonormal
    let p = [Vec3::x(), Vec3::y(), Vec3::z()];
    let n = p;
    let q = grasp_quality(&p, &n, &Vec3::zeros(), 1.0, &QualityOptions::default()).unwrap();
    assert!(close(q.q1, 1.0) && close(q.q2, 1.0), "{q:?}");
    // a contact half a unit off the +x face's centre along z, ρ = 2: its column is
    // [−1, 0, 0 ; 0, 0.25, 0], orthogonal to the other two, of norm √(1 + 1/16); the other two
    // columns have torque-free norm 1: Q1 = 1, Q2 = √(17/16)
    let p = [Vec3::new(1.0, 0.0, 0.5), Vec3::y(), Vec3::z()];
    let q = grasp_quality(&p, &n, &Vec3::zeros(), 2.0, &QualityOptions::default()).unwrap();
    assert!(close(q.q1, 1.0), "{q:?}");
    assert!(close(q.q2, (17.0f64 / 16.0).sqrt()), "{q:?}");
    let (q1, q2) = reference_q1_q2(&p, &n, &Vec3::zeros(), 2.0);
    assert!(close(q.q1, q1) && close(q.q2, q2));
    // a sphere: radial normals give no torque, and three contacts 120° apart on the equator
    // push only in the equatorial plane: G has rank 2, Q1 = Q2 = 0; Q3 as the brute force
    let p: Vec<Vec3> = (0..3)
        .map(|k| {
            let a = std::f64::consts::TAU * k as f64 / 3.0;
            Vec3::new(a.cos(), a.sin(), 0.0)
        })
        .collect();
    let q = grasp_quality(&p, &p, &Vec3::zeros(), 1.0, &QualityOptions::default()).unwrap();
    assert!(q.q1.abs() < 1e-12 && q.q2.abs() < 1e-12, "{q:?}");
    let w = reference_wrenches(&p, &p, &Vec3::zeros(), 1.0, 0.5, 8);
    assert!(close(q.q3, reference_q3(&w)), "{q:?}");
    // six contacts at ±x, ±y, ±z of a unit sphere with friction: the origin is inside, and the
    // hull agrees with the brute force
    let p = [
        Vec3::x(),
        -Vec3::x(),
        Vec3::y(),
        -Vec3::y(),
        Vec3::z(),
        -Vec3::z(),
    ];
    let opts = QualityOptions {
        mu: 0.5,
        cone_edges: 4,
    };
    let q = grasp_quality(&p, &p, &Vec3::zeros(), 1.0, &opts).unwrap();
    let w = reference_wrenches(&p, &p, &Vec3::zeros(), 1.0, 0.5, 4);
    let r = reference_q3(&w);
    assert!(r > 0.0 && close(q.q3, r), "{} vs {r}", q.q3);
}

#[test]
fn random_grasps_agree_with_the_reference_to_1e_9() {
    let mut rng = SplitMix64::new(42);
    let mut inside = 0;
    for trial in 0..12 {
        let n = 3 + trial % 2;
        let (p, normals, c) = random_grasp(&mut rng, n);
        let rho = 0.07;
        let opts = QualityOptions::default();
        let q = grasp_quality(&p, &normals, &c, rho, &opts).unwrap();
        let (q1, q2) = reference_q1_q2(&p, &normals, &c, rho);
        assert!(close(q.q1, q1), "{trial}: q1 {} vs {q1}", q.q1);
        assert!(close(q.q2, q2), "{trial}: q2 {} vs {q2}", q.q2);
        let w = reference_wrenches(&p, &normals, &c, rho, opts.mu, opts.cone_edges);
        let q3 = reference_q3(&w);
        assert!(close(q.q3, q3), "{trial}: q3 {} vs {q3}", q.q3);
        inside += usize::from(q3 > 0.0);
    }
    // both outcomes met: force closure and not
    assert!(inside > 0 && inside < 12, "{inside} of 12 in force closure");
}

#[test]
fn the_invariants_hold() {
    let mut rng = SplitMix64::new(5);
    // rigid motions whose rotation permutes the axes with signs (the cone edges are laid out
    // from the world axes), and a translation
    let turns = [
        Matrix3::new(0.0, -1.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        Matrix3::new(0.0, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0),
        Matrix3::new(-1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, -1.0),
    ];
    for trial in 0..12 {
        let (p, n, c) = random_grasp(&mut rng, 3 + trial % 2);
        let opts = QualityOptions::default();
        let q = grasp_quality(&p, &n, &c, 0.07, &opts).unwrap();
        let r = turns[trial % 3];
        let shift = Vec3::new(0.3, -0.2, 0.5);
        let p2: Vec<Vec3> = p.iter().map(|x| r * x + shift).collect();
        let n2: Vec<Vec3> = n.iter().map(|x| r * x).collect();
        let q2 = grasp_quality(&p2, &n2, &(r * c + shift), 0.07, &opts).unwrap();
        assert!(close(q.q1, q2.q1) && close(q.q2, q2.q2), "{q:?} vs {q2:?}");
        assert!(
            (q.q3 - q2.q3).abs() <= 1e-9 * q.q3.max(1e-3),
            "{q:?} vs {q2:?}"
        );
        // a larger μ never makes Q3 smaller
        let mut last = 0.0;
        for mu in [0.0, 0.2, 0.5, 0.8, 1.2] {
            let q = grasp_quality(&p, &n, &c, 0.07, &QualityOptions { mu, cone_edges: 8 }).unwrap();
            assert!(q.q3 >= last - 1e-12, "μ {mu}: {} < {last}", q.q3);
            last = q.q3;
        }
    }
    // every normal within 30° of one direction and μ = 0.5 (a 26.6° cone): every force has a
    // negative component along it, so the origin is outside: Q3 = 0
    for _ in 0..8 {
        let (p, _, c) = random_grasp(&mut rng, 4);
        let u = Vec3::new(0.2, -0.5, 0.8).normalize();
        let n: Vec<Vec3> = p
            .iter()
            .map(|x| (u + (x - c).normalize() * 0.4).normalize())
            .filter(|v| v.dot(&u) > 30f64.to_radians().cos())
            .collect();
        let q = grasp_quality(&p[..n.len()], &n, &c, 0.07, &QualityOptions::default()).unwrap();
        assert_eq!(q.q3, 0.0);
    }
}

#[test]
fn degenerate_grasps_give_zero_or_an_error_never_nan() {
    let o = QualityOptions::default();
    let z = Vec3::zeros();
    // coincident contacts: the wrenches are flat
    let p = [Vec3::x(), Vec3::x(), Vec3::x()];
    let q = grasp_quality(&p, &p, &z, 1.0, &o).unwrap();
    assert_eq!(q.q3, 0.0);
    assert!(q.q1.is_finite() && q.q2.is_finite());
    // zero-length normal, mismatched lengths, nothing, bad ρ, μ, edges
    let e = grasp_quality(&p, &[Vec3::x(), z, Vec3::y()], &z, 1.0, &o);
    assert_eq!(e, Err(QualityError::ZeroNormal(1)));
    assert!(matches!(
        grasp_quality(&p, &p[..2], &z, 1.0, &o),
        Err(QualityError::Mismatch { .. })
    ));
    assert_eq!(
        grasp_quality(&[], &[], &z, 1.0, &o),
        Err(QualityError::NoContacts)
    );
    assert!(grasp_quality(&p, &p, &z, 0.0, &o).is_err());
    let bad = QualityOptions {
        mu: f64::NAN,
        cone_edges: 8,
    };
    assert!(grasp_quality(&p, &p, &z, 1.0, &bad).is_err());
    let few = QualityOptions {
        mu: 0.5,
        cone_edges: 2,
    };
    assert_eq!(
        grasp_quality(&p, &p, &z, 1.0, &few),
        Err(QualityError::TooFewEdges(2))
    );
    let nan = [Vec3::new(f64::NAN, 0.0, 0.0), Vec3::y(), Vec3::z()];
    assert_eq!(
        grasp_quality(&nan, &p, &z, 1.0, &o),
        Err(QualityError::NotFinite(0))
    );
    // more than six contacts: Q1 = Q2 = 0 (padded), Q3 still defined
    let seven: Vec<Vec3> = (0..7)
        .map(|k| {
            let a = k as f64;
            Vec3::new(a.cos(), a.sin(), (a * 0.7).sin()).normalize()
        })
        .collect();
    let q = grasp_quality(&seven, &seven, &z, 1.0, &o).unwrap();
    assert_eq!((q.q1, q.q2), (0.0, 0.0));
    assert!(q.q3.is_finite());
}

/// The bound the quality ascent ranks its candidates by: the wrenches' support function at its
/// least over any unit directions — the 62 fixed ones, or the facet normals of another grasp's
/// hull (the ascent's: the grasp before one contact moves) — is never below Q3 where Q3 > 0,
/// and over the grasp's own facet normals it is Q3 itself.
#[test]
fn the_support_bound_over_any_directions_is_never_below_q3() {
    use pvgrasp::quality::hull::convex_hull;
    use pvgrasp::quality::{bound_directions, cone_wrenches, epsilon, support_bound};
    let mut rng = SplitMix64::new(17);
    let opts = QualityOptions::default();
    let (rho, mut checked) = (0.07, 0);
    for trial in 0..40 {
        let (p, n, c) = random_grasp(&mut rng, 3 + trial % 2);
        let w = cone_wrenches(&p, &n, &c, rho, &opts).unwrap();
        let q3 = epsilon(&w);
        if q3 <= 0.0 {
            continue;
        }
        checked += 1;
        let own: Vec<[f64; 6]> = convex_hull(&w).unwrap().iter().map(|f| f.normal).collect();
        assert!((support_bound(&w, &own) - q3).abs() < 1e-9, "{trial}");
        assert!(
            support_bound(&w, &bound_directions()) >= q3 - 1e-12,
            "{trial}"
        );
        // the same grasp with its first contact moved 5 mm and its normal tilted: bounded by
        // the first grasp's facet normals
        let mut p2 = p.clone();
        let mut n2 = n.clone();
        p2[0] += Vec3::new(0.003, -0.004, 0.0);
        n2[0] = (n2[0] + Vec3::new(0.0, 0.1, 0.05)).normalize();
        let w2 = cone_wrenches(&p2, &n2, &c, rho, &opts).unwrap();
        let bound = support_bound(&w2, &own);
        assert!(
            bound >= epsilon(&w2) - 1e-12,
            "{trial}: {bound} < {}",
            epsilon(&w2)
        );
    }
    assert!(checked >= 5, "only {checked} grasps in force closure");
}

/// Q1 and Q2 measured only above a floor (`Measure::frictionless_above`, the climbs' trials): the
/// value itself, bit for bit, or −∞ only where the value is at or below the floor — over
/// random grasps of 1 to 7 contacts, near-singular ones (two contacts 1 µm apart) among them,
/// and floors from far below the value to far above it, some within 1e-7 of it. And it does
/// refuse: every well-conditioned grasp whose floor is twice its value.
#[test]
fn q1_and_q2_above_a_floor_are_the_value_or_a_certain_refusal() {
    use pvgrasp::quality::Measure;
    let mut rng = SplitMix64::new(29);
    let (rho, opts) = (0.07, QualityOptions::default());
    let (mut refused, mut clear_cut) = (0, 0);
    for trial in 0..600 {
        let n = 1 + trial % 7;
        let (mut p, mut normals, c) = random_grasp(&mut rng, n);
        if trial % 5 == 4 && n >= 2 {
            p[1] = p[0] + Vec3::new(1e-6, 0.0, 0.0);
            normals[1] = normals[0];
        }
        for measure in [Measure::Q1, Measure::Q2] {
            let value = measure.evaluate(&p, &normals, &c, rho, &opts).unwrap();
            let near = [1.0 - 1e-7, 1.0 - 1e-12, 1.0, 1.0 + 1e-12, 1.0 + 1e-7];
            let factors = [0.0, 0.5, 0.999, 1.001, 2.0, 10.0];
            for f in near.iter().chain(&factors) {
                let least = value * f;
                let above = measure
                    .frictionless_above(&p, &normals, &c, rho, least)
                    .unwrap();
                if above == f64::NEG_INFINITY {
                    assert!(
                        value <= least,
                        "{trial} {measure:?}: {value} refused at {least}"
                    );
                    refused += 1;
                } else {
                    assert_eq!(above.to_bits(), value.to_bits(), "{trial} {measure:?}");
                }
            }
            let [q1, _] = [Measure::Q1, Measure::Q2]
                .map(|m| m.evaluate(&p, &normals, &c, rho, &opts).unwrap());
            if n <= 6 && q1 > 1e-2 {
                clear_cut += 1;
                let at_twice = measure
                    .frictionless_above(&p, &normals, &c, rho, 2.0 * value)
                    .unwrap();
                assert_eq!(
                    at_twice,
                    f64::NEG_INFINITY,
                    "{trial} {measure:?}: not refused"
                );
            }
        }
    }
    assert!(clear_cut >= 200 && refused >= 400, "{clear_cut} {refused}");
}

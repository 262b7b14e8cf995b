//! Certain refusals of Q1 and Q2 without the singular values: from the Cholesky factorisation
//! of the Gram matrix A = GᵀG (n × n, n ≤ 6 contacts), whose eigenvalues are the squares of
//! G's singular values. A hill climb of Q1 or Q2 measures every trial only to keep those above
//! the current value, and most are not: a factorisation of A costs about a twentieth of G's
//! singular values (0.1 µs against 2.1 µs with 4 contacts).
//!
//! A trial is refused only where the factorisation shows its value below the floor by far more
//! than rounding, so that the singular values would have shown it at or below the floor too:
//! - Q1 = σ_min ≤ `least` where A − t I is not positive definite, t = least² (1 − 1e-6) −
//!   1e-9 tr A: then λ_min(A) ≤ t + ‖E‖, E the factorisation's backward error (‖E‖ ≲ n² ε tr A,
//!   about 1e-14 tr A), so σ_min < least (1 − 5e-7), where the singular values err by about
//!   ε σ_max. Where t ≤ 0 (a floor below about 3e-5 ‖G‖_F, ‖G‖_F² = tr A) nothing is
//!   refused.
//! - Q2 = sqrt(det A) ≤ `least` where det A, the product of the factorisation's pivots, is below
//!   least² (1 − 1e-6), and A − 1e-6 tr A · I is positive definite: then λ_min(A) ≥ 1e-6 tr A
//!   (less ‖E‖), and the product's relative error, about n ‖E‖ / λ_min, is below 1e-7. Where
//!   A is that near singular nothing is refused.

use super::Contacts;

/// The Gram matrix A = GᵀG of the contacts' frictionless grasp matrix (its n × n corner; n ≤ 6)
/// and its trace.
fn gram(c: &Contacts) -> ([[f64; 6]; 6], f64) {
    let n = c.normals.len();
    let mut columns = [[0.0; 6]; 6];
    for (i, column) in columns.iter_mut().enumerate().take(n) {
        *column = c.frictionless_column(i);
    }
    let mut a = [[0.0; 6]; 6];
    for i in 0..n {
        for j in 0..=i {
            let dot: f64 = (0..6).map(|r| columns[i][r] * columns[j][r]).sum();
            (a[i][j], a[j][i]) = (dot, dot);
        }
    }
    let trace = (0..n).map(|i| a[i][i]).sum();
    (a, trace)
}

/// The product of the pivots of the Cholesky factorisation of A − `shift` I (its n × n
/// corner), or `None` where a pivot is not positive (A − shift I not positive definite, to
/// within rounding).
fn cholesky_pivots(a: &[[f64; 6]; 6], n: usize, shift: f64) -> Option<f64> {
    let mut l = [[0.0; 6]; 6];
    let mut product = 1.0;
    for j in 0..n {
        let pivot = a[j][j] - shift - (0..j).map(|k| l[j][k] * l[j][k]).sum::<f64>();
        // (a NaN pivot too)
        if pivot.is_nan() || pivot <= 0.0 {
            return None;
        }
        let d = pivot.sqrt();
        l[j][j] = d;
        product *= pivot;
        for i in j + 1..n {
            l[i][j] = (a[i][j] - (0..j).map(|k| l[i][k] * l[j][k]).sum::<f64>()) / d;
        }
    }
    Some(product)
}

/// Whether Q1 (`q1` true) or Q2 of contacts `c` is certainly at or below `least`, as the
/// singular values would show it (see the module documentation); false where that is not
/// certain, and for a `least` that is not positive.
pub(super) fn at_most(c: &Contacts, q1: bool, least: f64) -> bool {
    let n = c.normals.len();
    if n > 6 || least.is_nan() || least <= 0.0 || least.is_infinite() {
        return false;
    }
    let (a, trace) = gram(c);
    if q1 {
        let t = least * least * (1.0 - 1e-6) - 1e-9 * trace;
        t > 0.0 && cholesky_pivots(&a, n, t).is_none()
    } else {
        cholesky_pivots(&a, n, 1e-6 * trace).is_some()
            && cholesky_pivots(&a, n, 0.0).is_some_and(|det| det < least * least * (1.0 - 1e-6))
    }
}

//! The step of the IK's damped least squares within the joint limits: the minimiser of
//! ½ xᵀ H x − gᵀ x over a box, for the few variables of a finger, without allocating per
//! solve (`BoxQp` keeps its buffers; the IK solves one per iteration, thousands per plan).
//!
//! The method is a primal active-set one (as Lawson and Hanson's): solve with the bound
//! variables fixed, step back to the box where the solution leaves it and fix the variable
//! that left, release a fixed variable whose multiplier has the wrong sign; exact after
//! finitely many changes. A variable at a bound of 0 whose gradient points out of the box (a
//! joint at its limit that the step would push beyond) starts fixed, so that the first solve
//! usually has the final active set: the active-set iterations per solve in the teddy's
//! k_cm = 1 Q1 plan fell from 2.77 to 2.15 on average, and the IK bench to a target out of
//! reach by 7% (`cargo bench --bench hand`). The minimiser is unique (H positive definite), so
//! the start changes only its rounding. The reduced systems are solved by a Cholesky
//! factorisation written here on the buffers (nalgebra's allocates a matrix per
//! factorisation).

/// The buffers of the box QP for `n` variables; `solve` may be called any number of times.
#[derive(Clone, Debug)]
pub(crate) struct BoxQp {
    n: usize,
    fixed: Vec<bool>,
    free: Vec<usize>,
    candidate: Vec<f64>,
    /// The reduced matrix (row-major, its Cholesky factor in place) and right-hand side.
    reduced: Vec<f64>,
    rhs: Vec<f64>,
}

impl BoxQp {
    pub fn new(n: usize) -> Self {
        Self {
            n,
            fixed: vec![false; n],
            free: Vec::with_capacity(n),
            candidate: vec![0.0; n],
            reduced: vec![0.0; n * n],
            rhs: vec![0.0; n],
        }
    }

    /// Writes into `x` the minimiser of ½ xᵀ H x − gᵀ x over lo ≤ x ≤ hi, for `h` (n × n,
    /// row-major, symmetric positive definite) and lo ≤ 0 ≤ hi. Where a reduced system is not
    /// positive definite (H nearly singular) the last feasible iterate is kept.
    pub fn solve(&mut self, h: &[f64], g: &[f64], lo: &[f64], hi: &[f64], x: &mut [f64]) {
        let n = self.n;
        debug_assert!(h.len() == n * n && g.len() == n && x.len() == n);
        x.fill(0.0);
        // a variable with no room toward its gradient at 0 (a joint at its limit that the step
        // would push beyond) starts fixed there
        for (c, f) in self.fixed.iter_mut().enumerate() {
            *f = (hi[c] <= 0.0 && g[c] > 0.0) || (lo[c] >= 0.0 && g[c] < 0.0);
        }
        for _ in 0..4 * n + 4 {
            self.free.clear();
            self.free.extend((0..n).filter(|&c| !self.fixed[c]));
            self.candidate.copy_from_slice(x);
            if !self.free.is_empty() && !self.solve_free(h, g, x) {
                return;
            }
            // how far toward the candidate the box allows
            let mut alpha = 1.0;
            let mut blocking = None;
            for &c in &self.free {
                let d = self.candidate[c] - x[c];
                let room = if d > 0.0 { hi[c] - x[c] } else { lo[c] - x[c] };
                if d != 0.0 && room / d < alpha {
                    alpha = (room / d).max(0.0);
                    blocking = Some(c);
                }
            }
            for (v, c) in x.iter_mut().zip(&self.candidate) {
                *v += (c - *v) * alpha;
            }
            if let Some(c) = blocking {
                x[c] = if self.candidate[c] > x[c] {
                    hi[c]
                } else {
                    lo[c]
                };
                self.fixed[c] = true;
                continue;
            }
            // optimal on the free variables: release a bound one whose multiplier points inward
            let mut release: Option<(usize, f64)> = None;
            // (a box of no width, lo = hi, never: no move is feasible, and releasing it cycled
            // to the iteration cap)
            for c in (0..n).filter(|&c| self.fixed[c] && lo[c] < hi[c]) {
                let w = g[c] - (0..n).map(|k| h[c * n + k] * x[k]).sum::<f64>();
                let m = if x[c] >= hi[c] { -w } else { w };
                // of equal multipliers the last, as `Iterator::max_by`
                if m > 1e-15 && release.is_none_or(|(_, best)| m >= best) {
                    release = Some((c, m));
                }
            }
            match release {
                Some((c, _)) => self.fixed[c] = false,
                None => return,
            }
        }
    }

    /// The free variables' solution with the fixed ones at `x`, into `candidate`; false where
    /// the reduced matrix is not positive definite.
    fn solve_free(&mut self, h: &[f64], g: &[f64], x: &[f64]) -> bool {
        let n = self.n;
        let m = self.free.len();
        for (r, &fr) in self.free.iter().enumerate() {
            for (c, &fc) in self.free.iter().enumerate() {
                self.reduced[r * m + c] = h[fr * n + fc];
            }
            let held: f64 = (0..n)
                .filter(|&c| self.fixed[c])
                .map(|c| h[fr * n + c] * x[c])
                .sum();
            self.rhs[r] = g[fr] - held;
        }
        if !cholesky_solve(&mut self.reduced[..m * m], &mut self.rhs[..m]) {
            return false;
        }
        for (k, &c) in self.free.iter().enumerate() {
            self.candidate[c] = self.rhs[k];
        }
        true
    }
}

/// Solves A x = b in place for symmetric positive definite `a` (m × m, row-major; overwritten
/// by its Cholesky factor L, A = L Lᵀ, in the lower triangle) and `b` (overwritten by x);
/// false, leaving both spoilt, where a pivot is not positive.
fn cholesky_solve(a: &mut [f64], b: &mut [f64]) -> bool {
    let m = b.len();
    for j in 0..m {
        let d = a[j * m + j] - (0..j).map(|k| a[j * m + k] * a[j * m + k]).sum::<f64>();
        // not positive, or NaN
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * m + j] = d;
        for i in j + 1..m {
            let s = a[i * m + j] - (0..j).map(|k| a[i * m + k] * a[j * m + k]).sum::<f64>();
            a[i * m + j] = s / d;
        }
    }
    // L y = b, then Lᵀ x = y
    for i in 0..m {
        let s = b[i] - (0..i).map(|k| a[i * m + k] * b[k]).sum::<f64>();
        b[i] = s / a[i * m + i];
    }
    for i in (0..m).rev() {
        let s = b[i] - (i + 1..m).map(|k| a[k * m + i] * b[k]).sum::<f64>();
        b[i] = s / a[i * m + i];
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// A random symmetric positive definite n × n matrix (row-major): Mᵀ M + 0.1 I.
    fn spd(rng: &mut SplitMix64, n: usize) -> Vec<f64> {
        let m: Vec<f64> = (0..n * n).map(|_| rng.next_f64() * 2.0 - 1.0).collect();
        let mut h = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                h[r * n + c] = (0..n).map(|k| m[k * n + r] * m[k * n + c]).sum::<f64>()
                    + if r == c { 0.1 } else { 0.0 };
            }
        }
        h
    }

    #[test]
    fn the_box_step_meets_the_optimality_conditions() {
        // KKT: within the box; the gradient H x − g zero at a free variable, pointing out of
        // the box at a bound one (so that no feasible move lowers the objective)
        let mut rng = SplitMix64::new(11);
        let mut bound_seen = 0;
        for trial in 0..400 {
            let n = 1 + trial % 6;
            let h = spd(&mut rng, n);
            let g: Vec<f64> = (0..n).map(|_| rng.next_f64() * 4.0 - 2.0).collect();
            // a quarter of the bounds at 0 (a joint at its limit), where a variable may start
            // fixed
            let mut bound = |sign: f64| {
                let r = rng.next_f64();
                if r < 0.25 {
                    0.0
                } else {
                    sign * rng.next_f64()
                }
            };
            let lo: Vec<f64> = (0..n).map(|_| bound(-1.0)).collect();
            let hi: Vec<f64> = (0..n).map(|_| bound(1.0)).collect();
            let mut x = vec![0.0; n];
            BoxQp::new(n).solve(&h, &g, &lo, &hi, &mut x);
            for c in 0..n {
                assert!(x[c] >= lo[c] - 1e-12 && x[c] <= hi[c] + 1e-12, "{x:?}");
                let grad = (0..n).map(|k| h[c * n + k] * x[k]).sum::<f64>() - g[c];
                if lo[c] == hi[c] {
                    // a box of no width: any gradient
                } else if x[c] <= lo[c] + 1e-12 {
                    assert!(grad >= -1e-9, "trial {trial}: at its lower bound, {grad}");
                    bound_seen += 1;
                } else if x[c] >= hi[c] - 1e-12 {
                    assert!(grad <= 1e-9, "trial {trial}: at its upper bound, {grad}");
                    bound_seen += 1;
                } else {
                    assert!(grad.abs() < 1e-9, "trial {trial}: free, {grad}");
                }
            }
        }
        assert!(bound_seen > 100, "the boxes bind too seldom: {bound_seen}");
    }

    #[test]
    fn cholesky_solves_as_nalgebra_does_and_refuses_an_indefinite_matrix() {
        let mut rng = SplitMix64::new(5);
        for n in 1..7 {
            let h = spd(&mut rng, n);
            let b: Vec<f64> = (0..n).map(|_| rng.next_f64()).collect();
            let expected = nalgebra::DMatrix::from_row_slice(n, n, &h)
                .cholesky()
                .expect("positive definite")
                .solve(&nalgebra::DVector::from_column_slice(&b));
            let (mut a, mut x) = (h.clone(), b.clone());
            assert!(cholesky_solve(&mut a, &mut x));
            for (u, v) in x.iter().zip(expected.iter()) {
                assert!((u - v).abs() <= 1e-10 * v.abs().max(1.0), "{u} against {v}");
            }
        }
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut a, &mut [1.0, 1.0]));
    }
}

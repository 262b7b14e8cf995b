//! The two ways the membrane evolves: the paper's explicit Euler step, and the projected
//! relaxation sweep that reaches the same kind of equilibrium in far fewer, cheaper steps.

use super::{Integrator, Membrane};
use crate::visual_hull::VisualHull;
use crate::Vec3;

impl Membrane {
    /// One step of the configured integrator against `hull`; returns the largest speed of a
    /// moving point, |k(c − n x) + f| / b (m/s): the equilibrium test compares it with
    /// `rest_speed` in both integrators.
    pub fn step(&mut self, hull: &VisualHull) -> f64 {
        let speed = match self.params.integrator {
            Integrator::Euler => self.euler_step(hull),
            Integrator::Relaxation => self.relaxation_sweep(hull),
        };
        self.step += 1;
        self.speeds.push(speed);
        speed
    }

    /// The elastic force on point `k`, k (c(x) − n x) (N), with n its number of springs.
    #[inline]
    fn elastic_force(&self, k: usize) -> Vec3 {
        let x = self.positions[k];
        let c: Vec3 = self
            .grid
            .neighbours(k)
            .iter()
            .map(|&n| self.positions[n as usize])
            .sum();
        self.params.stiffness * (c - x * self.grid.neighbours(k).len() as f64)
    }

    /// The paper's dynamics (§IV) by explicit Euler with step `dt`: every point moves by
    /// dt (k (c − n x) + α F_a n_ij [x ∈ V]) / b; α decays by ε at each exit from V, and with
    /// `freeze_alpha` > 0 a point outside V whose α fell below it stops for good.
    fn euler_step(&mut self, hull: &VisualHull) -> f64 {
        let p = self.params.clone();
        let normals = self.normals();
        let mut velocity = vec![Vec3::zeros(); self.len()];
        let mut max_speed: f64 = 0.0;
        for (k, v) in velocity.iter_mut().enumerate() {
            if self.frozen[k] {
                continue;
            }
            let repulsive = if self.inside[k] {
                normals[k] * (self.alpha[k] * p.repulsion)
            } else {
                Vec3::zeros()
            };
            *v = (self.elastic_force(k) + repulsive) / p.damping;
            max_speed = max_speed.max(v.norm());
        }
        for (k, v) in velocity.iter().enumerate() {
            if self.frozen[k] {
                continue;
            }
            self.positions[k] += v * p.dt;
            let now_inside = hull.contains(&self.positions[k], &mut self.hints[k]);
            if self.inside[k] && !now_inside {
                self.alpha[k] *= p.decay;
            }
            self.inside[k] = now_inside;
            if !now_inside && p.freeze_alpha > 0.0 && self.alpha[k] < p.freeze_alpha {
                self.frozen[k] = true;
            }
        }
        max_speed
    }

    /// One projected over-relaxation sweep (Gauss–Seidel order: north pole, parallels, south
    /// pole). Each free point moves by ω times the way to its force balance with its
    /// neighbours, x ← x + ω (x* − x) with k (c − n x*) = p ∇d/|∇d| (`attraction` p toward V, 0 by default):
    /// the equilibrium of the paper's b ẋ = −k (n x − c) + f away from V. A point whose move
    /// would enter V stops where the move crosses V's border (bisection to
    /// `contact_tolerance`, ending outside V) and stays there: the rest state the paper's
    /// decaying repulsion drives a point to, reached at once instead of by bouncing.
    fn relaxation_sweep(&mut self, hull: &VisualHull) -> f64 {
        let p = self.params.clone();
        let attraction = p.attraction * p.decay.powf(self.step as f64 / ATTRACTION_FADE);
        let mut max_speed: f64 = 0.0;
        for k in 0..self.len() {
            if self.frozen[k] {
                continue;
            }
            let x = self.positions[k];
            // a free point is outside V after every sweep; only a starting point can be inside
            // (the ellipsoid contains V, up to rounding), and then it stays where it is
            if self.step == 0 && hull.contains(&x, &mut self.hints[k]) {
                self.frozen[k] = true;
                self.inside[k] = true;
                continue;
            }
            let mut force = self.elastic_force(k);
            if attraction > 0.0 {
                force -= hull_gradient(hull, &x) * attraction;
            }
            max_speed = max_speed.max(force.norm() / p.damping);
            let springs = p.stiffness * self.grid.neighbours(k).len() as f64;
            let target = x + force * (p.over_relaxation / springs);
            match first_inside(hull, x, target, p.max_stride, &mut self.hints[k]) {
                Some((outside, inside)) => {
                    self.positions[k] = border_crossing(hull, outside, inside, p.contact_tolerance);
                    self.frozen[k] = true;
                }
                None => self.positions[k] = target,
            }
        }
        max_speed
    }
}

/// The `attraction` fades by ε every this many sweeps (see the module documentation).
pub const ATTRACTION_FADE: f64 = 10.0;

/// The unit gradient of V's signed distance d at `p` (central differences over 0.5 mm), or
/// zero where d is flat.
fn hull_gradient(hull: &VisualHull, p: &Vec3) -> Vec3 {
    const H: f64 = 5e-4;
    let g = Vec3::from_fn(|i, _| {
        let e = Vec3::ith(i, H);
        hull.signed_distance(&(p + e)) - hull.signed_distance(&(p - e))
    });
    g.try_normalize(1e-12).unwrap_or_else(Vec3::zeros)
}

/// The first stretch of the move `from`–`to` (from outside V) that enters V, tested at points
/// no more than `stride` (m) apart so that a long move cannot jump over a thin part of V: the
/// last point tested outside and the first inside, or `None` if every point is outside.
fn first_inside(
    hull: &VisualHull,
    from: Vec3,
    to: Vec3,
    stride: f64,
    hint: &mut usize,
) -> Option<(Vec3, Vec3)> {
    let pieces = ((to - from).norm() / stride).ceil().max(1.0) as usize;
    let mut last = from;
    for s in 1..=pieces {
        let p = from + (to - from) * (s as f64 / pieces as f64);
        if hull.contains(&p, hint) {
            return Some((last, p));
        }
        last = p;
    }
    None
}

/// The last point outside V on the segment from `outside` to `inside`, within `tolerance` (m)
/// of V's border, by bisection.
fn border_crossing(hull: &VisualHull, outside: Vec3, inside: Vec3, tolerance: f64) -> Vec3 {
    let (mut lo, mut hi) = (outside, inside);
    let mut hint = 0;
    while (hi - lo).norm_squared() > tolerance * tolerance {
        let mid = (lo + hi) * 0.5;
        if hull.contains(&mid, &mut hint) {
            hi = mid;
        } else {
            lo = mid;
        }
    }
    lo
}

//! The barrier forces f_b of §V-B: virtual forces on each fingertip that keep the fingers away
//! from their joint limits and singular configurations, from each other and from the palm, and
//! the contacts above the table.
//!
//! Every barrier has the same shape: for a clearance d with activation distance d₀,
//! |f| = g s(d) with s(d) = ((d₀ − d)/d₀)² for d < d₀ and 0 beyond — zero and flat at d₀,
//! g at d = 0, growing further if the limit is passed — and points the way that increases d.
//! Joint-space clearances (joint limits, manipulability) are mapped to the fingertip through
//! the damped pseudo-inverse of the finger's Jacobian: the direction is (J⁺)ᵀ ∇_q d, the
//! fingertip motion that increases d fastest. Forces are in newtons, world frame.

use super::chain::manipulability_of;
use super::Hand;
use crate::Vec3;
use nalgebra::{DMatrix, DVector, Isometry3};

/// Gains g (N) and activation distances d₀ of the barriers.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct BarrierGains {
    /// Joint limits: g, and d₀ as a fraction of each joint's range.
    pub joint_limit: f64,
    pub joint_margin: f64,
    /// Singularity: g, and d₀ for the manipulability relative to the finger's typical value.
    pub singularity: f64,
    pub singularity_margin: f64,
    /// Fingertip–fingertip: g, d₀ (m, between the fingertip spheres).
    pub finger: f64,
    pub finger_margin: f64,
    /// Fingertip–palm: g, d₀ (m, from the palm plane to the fingertip sphere).
    pub palm: f64,
    pub palm_margin: f64,
    /// Table: g, d₀ (m), and the clearance the fingertip sphere must keep above the table (m).
    pub table: f64,
    pub table_margin: f64,
    pub table_clearance: f64,
}

impl Default for BarrierGains {
    fn default() -> Self {
        Self {
            joint_limit: 0.05,
            joint_margin: 0.1,
            singularity: 0.05,
            singularity_margin: 0.25,
            finger: 0.05,
            finger_margin: 0.015,
            palm: 0.05,
            palm_margin: 0.015,
            table: 0.05,
            table_margin: 0.015,
            table_clearance: 0.005,
        }
    }
}

/// s(d) for activation distance `d0` (see the module documentation).
pub fn shape(d: f64, d0: f64) -> f64 {
    if d >= d0 {
        0.0
    } else {
        ((d0 - d) / d0).powi(2)
    }
}

/// (J⁺)ᵀ g: the fingertip direction (palm frame) that best realises the joint-space gradient g.
fn to_fingertip(jac: &DMatrix<f64>, g: &DVector<f64>) -> Vec3 {
    let jjt = jac * jac.transpose() + DMatrix::identity(3, 3) * 1e-6;
    let pinv_t = match jjt.try_inverse() {
        Some(inv) => inv * jac,
        None => return Vec3::zeros(),
    };
    let v = pinv_t * g;
    Vec3::new(v[0], v[1], v[2])
}

/// One active barrier on a fingertip.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Barrier {
    /// The unit direction (world frame) in which the fingertip moves away from the limit.
    pub away: Vec3,
    /// s(d), 0 at the activation distance, 1 at the limit (more beyond it).
    pub activation: f64,
    /// The barrier's force g s(d) `away` (N, world frame).
    pub force: Vec3,
}

/// The barrier force on each fingertip of `configs` (finger index, joint positions), the palm
/// at `palm` (palm → world), above `table` ([a, b, c, d], unit upward normal) if given (N,
/// world frame, in the order of `configs`): the sum of its [`barriers`].
pub fn barrier_forces(
    hand: &Hand,
    palm: &Isometry3<f64>,
    configs: &[(usize, &DVector<f64>)],
    table: Option<[f64; 4]>,
    gains: &BarrierGains,
) -> Vec<Vec3> {
    barriers(hand, palm, configs, table, gains)
        .iter()
        .map(|active| active.iter().map(|b| b.force).sum())
        .collect()
}

/// Every active barrier (gain above zero, s(d) above zero) on each fingertip of `configs`, as
/// [`barrier_forces`] takes them.
pub fn barriers(
    hand: &Hand,
    palm: &Isometry3<f64>,
    configs: &[(usize, &DVector<f64>)],
    table: Option<[f64; 4]>,
    gains: &BarrierGains,
) -> Vec<Vec<Barrier>> {
    let tips: Vec<Vec3> = configs
        .iter()
        .map(|(f, q)| hand.fingertip_in_world(palm, *f, q))
        .collect();
    configs
        .iter()
        .enumerate()
        .map(|(i, (f, q))| {
            let finger = &hand.fingers[*f];
            let (_, jac) = finger.chain.jacobian(q);
            let mut active = Vec::new();
            let mut push = |away: Option<Vec3>, gain: f64, s: f64| {
                if let Some(away) = away.filter(|_| gain > 0.0 && s > 0.0) {
                    active.push(Barrier {
                        away,
                        activation: s,
                        force: away * (gain * s),
                    });
                }
            };
            // joint limits
            for (k, a) in finger.chain.actuated.iter().enumerate() {
                if !(a.lower.is_finite() && a.upper.is_finite()) || a.upper <= a.lower {
                    continue;
                }
                let d0 = gains.joint_margin * (a.upper - a.lower);
                let (d, sign) = if q[k] - a.lower < a.upper - q[k] {
                    (q[k] - a.lower, 1.0)
                } else {
                    (a.upper - q[k], -1.0)
                };
                let s = shape(d, d0);
                if s > 0.0 {
                    let mut g = DVector::zeros(q.len());
                    g[k] = sign;
                    let away = to_fingertip(&jac, &g).try_normalize(1e-12);
                    push(away.map(|v| palm.rotation * v), gains.joint_limit, s);
                }
            }
            // singular configurations
            let w = manipulability_of(&jac) / finger.typical_manipulability;
            let s = shape(w, gains.singularity_margin);
            if s > 0.0 {
                // differences within the joint limits: at a limit that straightens the finger
                // (a singularity there) a central difference would straddle the kink of
                // √det(J Jᵀ) and give a direction at random
                let h = 1e-4;
                let g = DVector::from_fn(q.len(), |k, _| {
                    let mut up = (*q).clone();
                    let mut down = (*q).clone();
                    up[k] += h;
                    down[k] -= h;
                    let (up, down) = (finger.chain.clamp(&up), finger.chain.clamp(&down));
                    let step = up[k] - down[k];
                    if step <= 0.0 {
                        return 0.0;
                    }
                    (finger.chain.manipulability(&up) - finger.chain.manipulability(&down)) / step
                });
                let away = to_fingertip(&jac, &g).try_normalize(1e-15);
                push(away.map(|v| palm.rotation * v), gains.singularity, s);
            }
            // the palm
            let s = shape(hand.palm_gap(*f, q), gains.palm_margin);
            push(Some(palm.rotation * hand.approach_axis), gains.palm, s);
            // other fingers
            for (j, other) in tips.iter().enumerate() {
                if j == i {
                    continue;
                }
                let away = tips[i] - other;
                let d = away.norm() - 2.0 * hand.fingertip_radius;
                push(
                    away.try_normalize(1e-12),
                    gains.finger,
                    shape(d, gains.finger_margin),
                );
            }
            // the table
            if let Some([a, b, c, dt]) = table {
                let n = Vec3::new(a, b, c);
                let d = n.dot(&tips[i]) + dt - hand.fingertip_radius - gains.table_clearance;
                push(Some(n), gains.table, shape(d, gains.table_margin));
            }
            active
        })
        .collect()
}

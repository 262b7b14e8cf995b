//! One finger as a serial chain from the palm to the fingertip centre: forward kinematics, the
//! position Jacobian, damped-least-squares inverse kinematics within the joint limits, and the
//! manipulability index. Everything is in the palm frame (m, rad).

use crate::rng::SplitMix64;
use crate::Vec3;
use nalgebra::{DMatrix, DVector, Isometry3, Matrix3, Translation3, UnitQuaternion};

/// How a joint moves.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Motion {
    /// A rotation about the axis (rad).
    Revolute,
    /// A translation along the axis (m).
    Prismatic,
}

/// What drives a joint of the chain.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Drive {
    /// The finger's actuated joint with this index.
    Actuated(usize),
    /// Follows actuated joint `of`: q = multiplier q_of + offset (URDF `mimic`).
    Mimic {
        of: usize,
        multiplier: f64,
        offset: f64,
    },
}

/// A moving joint of the chain.
#[derive(Clone, Debug, PartialEq)]
pub struct ChainJoint {
    pub name: String,
    /// From the previous joint's moved frame (or the palm) to this joint's frame; fixed joints
    /// between them are folded in.
    pub origin: Isometry3<f64>,
    /// Unit axis in the joint's frame.
    pub axis: Vec3,
    pub motion: Motion,
    pub drive: Drive,
}

/// An actuated joint's limits: position (rad or m; infinite for a continuous joint) and speed
/// (rad/s or m/s).
#[derive(Clone, Debug, PartialEq)]
pub struct ActuatedJoint {
    pub name: String,
    pub lower: f64,
    pub upper: f64,
    pub velocity: f64,
}

impl ActuatedJoint {
    /// The range used where a bounded one is needed (sampling): the limits, or ±π when the
    /// joint is continuous.
    pub fn bounded_range(&self) -> (f64, f64) {
        let lower = if self.lower.is_finite() {
            self.lower
        } else {
            -std::f64::consts::PI
        };
        let upper = if self.upper.is_finite() {
            self.upper
        } else {
            std::f64::consts::PI
        };
        (lower, upper)
    }
}

/// A finger: its chain and where its fingertip centre sits on the last link.
#[derive(Clone, Debug, PartialEq)]
pub struct Chain {
    pub joints: Vec<ChainJoint>,
    pub actuated: Vec<ActuatedJoint>,
    /// From the last joint's moved frame to the fingertip link's frame, whose origin is the
    /// fingertip centre.
    pub tip: Isometry3<f64>,
}

/// The result of inverse kinematics.
#[derive(Clone, Debug, PartialEq)]
pub struct IkSolution {
    /// Actuated joint positions, within the limits.
    pub q: DVector<f64>,
    /// Distance from the reached fingertip centre to the target (m).
    pub residual: f64,
    /// Whether the residual is within the tolerance asked for.
    pub reached: bool,
    pub iterations: usize,
}

/// Parameters of the damped-least-squares IK.
#[derive(Clone, Debug, PartialEq)]
pub struct IkOptions {
    /// Success when the fingertip is this close to the target (m).
    pub tolerance: f64,
    /// Iterations per start.
    pub max_iterations: usize,
    /// The damping λ (m) of Δq = Jᵀ (J Jᵀ + λ² I)⁻¹ e, far from the target; it shrinks in
    /// proportion to the residual within 1 cm of it.
    pub damping: f64,
    /// The trust region of one iteration: the largest change of a joint (rad, or m for a
    /// prismatic joint).
    pub max_step: f64,
    /// Starts besides the given one (mid-range, then seeded random configurations).
    pub restarts: usize,
    /// A start ends when this many iterations in a row each brought the fingertip less than
    /// a hundredth of `tolerance` nearer (0: only at `max_iterations` or when the damping has
    /// grown a millionfold). At that pace the iterations left could not gain `tolerance`: the
    /// fingertip is at the edge of its reach, where the planner's trials of an unreachable
    /// target spent 100 iterations a start (the teddy's Q1 climbs: 94% of their IK iterations).
    pub stall: usize,
}

impl Default for IkOptions {
    fn default() -> Self {
        Self {
            tolerance: 1e-5,
            max_iterations: 100,
            damping: 5e-3,
            max_step: 0.3,
            restarts: 8,
            stall: 3,
        }
    }
}

impl Chain {
    /// The number of actuated joints.
    pub fn dof(&self) -> usize {
        self.actuated.len()
    }

    /// The position of every chain joint for actuated positions `q`.
    fn joint_positions(&self, q: &DVector<f64>) -> Vec<f64> {
        self.joints
            .iter()
            .map(|j| match j.drive {
                Drive::Actuated(k) => q[k],
                Drive::Mimic {
                    of,
                    multiplier,
                    offset,
                } => multiplier * q[of] + offset,
            })
            .collect()
    }

    /// The frame of every chain joint after its motion, and the fingertip frame (palm frame).
    pub fn frames(&self, q: &DVector<f64>) -> (Vec<Isometry3<f64>>, Isometry3<f64>) {
        let mut t = Isometry3::identity();
        let mut frames = Vec::with_capacity(self.joints.len());
        for (j, v) in self.joints.iter().zip(self.joint_positions(q)) {
            t *= j.origin;
            t *= match j.motion {
                Motion::Revolute => Isometry3::from_parts(
                    Translation3::identity(),
                    UnitQuaternion::from_scaled_axis(j.axis * v),
                ),
                Motion::Prismatic => Isometry3::from_parts(
                    Translation3::from(j.axis * v),
                    UnitQuaternion::identity(),
                ),
            };
            frames.push(t);
        }
        (frames, t * self.tip)
    }

    /// The fingertip centre (m, palm frame).
    pub fn fingertip(&self, q: &DVector<f64>) -> Vec3 {
        self.frames(q).1.translation.vector
    }

    /// The fingertip centre and the position Jacobian ∂p/∂q (3 × dof; m/rad or m/m).
    pub fn jacobian(&self, q: &DVector<f64>) -> (Vec3, DMatrix<f64>) {
        let (frames, tip) = self.frames(q);
        let p = tip.translation.vector;
        let mut jac = DMatrix::zeros(3, self.dof());
        for (j, f) in self.joints.iter().zip(&frames) {
            let axis = f.rotation * j.axis;
            let column = match j.motion {
                Motion::Revolute => axis.cross(&(p - f.translation.vector)),
                Motion::Prismatic => axis,
            };
            let (k, scale) = match j.drive {
                Drive::Actuated(k) => (k, 1.0),
                Drive::Mimic { of, multiplier, .. } => (of, multiplier),
            };
            for r in 0..3 {
                jac[(r, k)] += scale * column[r];
            }
        }
        (p, jac)
    }

    /// The manipulability index w = √det(J Jᵀ) (m³ for revolute joints): zero at a singular
    /// configuration, larger the farther from one.
    pub fn manipulability(&self, q: &DVector<f64>) -> f64 {
        let (_, j) = self.jacobian(q);
        let jjt: Matrix3<f64> = (&j * j.transpose()).fixed_view::<3, 3>(0, 0).into_owned();
        jjt.determinant().max(0.0).sqrt()
    }

    /// `q` moved into the joint limits.
    pub fn clamp(&self, q: &DVector<f64>) -> DVector<f64> {
        DVector::from_iterator(
            self.dof(),
            q.iter()
                .zip(&self.actuated)
                .map(|(v, a)| v.clamp(a.lower, a.upper)),
        )
    }

    /// The middle of the joint ranges (bounded ranges for continuous joints).
    pub fn mid_range(&self) -> DVector<f64> {
        DVector::from_iterator(
            self.dof(),
            self.actuated.iter().map(|a| {
                let (l, u) = a.bounded_range();
                0.5 * (l + u)
            }),
        )
    }

    /// A configuration drawn uniformly within the (bounded) joint ranges.
    pub fn random_configuration(&self, rng: &mut SplitMix64) -> DVector<f64> {
        DVector::from_iterator(
            self.dof(),
            self.actuated.iter().map(|a| {
                let (l, u) = a.bounded_range();
                l + (u - l) * rng.next_f64()
            }),
        )
    }

    /// Damped-least-squares IK of the fingertip centre to `target` (m, palm frame) from `start`
    /// and then from `opts.restarts` other starts; every iterate stays within the limits (a
    /// joint at a limit that the step would push beyond is held there and the step is solved
    /// again without it). The best solution found is returned, `reached` or not.
    pub fn inverse(&self, target: &Vec3, start: &DVector<f64>, opts: &IkOptions) -> IkSolution {
        let mut rng = SplitMix64::new(0x1c0f_fee5);
        let mut best: Option<IkSolution> = None;
        for attempt in 0..=opts.restarts {
            let q0 = match attempt {
                0 => self.clamp(start),
                1 => self.mid_range(),
                _ => self.random_configuration(&mut rng),
            };
            let s = self.descend(target, q0, opts);
            let better = best.as_ref().is_none_or(|b| s.residual < b.residual);
            if better {
                let done = s.reached;
                best = Some(s);
                if done {
                    break;
                }
            }
        }
        best.expect("at least one attempt")
    }

    fn descend(&self, target: &Vec3, mut q: DVector<f64>, opts: &IkOptions) -> IkSolution {
        let mut boost = 1.0;
        // the fingertip and Jacobian at q, kept from the step that reached q
        let (mut p, mut jac) = self.jacobian(&q);
        // iterations in a row that gained less than a hundredth of the tolerance
        let mut stalled = 0;
        for it in 0..opts.max_iterations {
            let e = target - p;
            let residual = e.norm();
            if residual <= opts.tolerance || (opts.stall > 0 && stalled >= opts.stall) {
                return IkSolution {
                    q,
                    residual,
                    reached: residual <= opts.tolerance,
                    iterations: it,
                };
            }
            // damping fades as the target nears (λ ∝ the residual below 1 cm), so that the
            // last iterations converge like Gauss–Newton; it grows again after a failed step
            let lambda = boost * opts.damping * (residual / 0.01).min(1.0);
            // the damped step within the joint limits and the trust region
            let m = opts.max_step;
            let lo = DVector::from_fn(self.dof(), |c, _| (self.actuated[c].lower - q[c]).max(-m));
            let hi = DVector::from_fn(self.dof(), |c, _| (self.actuated[c].upper - q[c]).min(m));
            let h = jac.transpose() * &jac
                + DMatrix::identity(self.dof(), self.dof()) * lambda * lambda;
            let g = jac.transpose() * DVector::from_column_slice(e.as_slice());
            let dq = box_qp(&h, &g, &lo, &hi);
            let next = self.clamp(&(&q + dq));
            let (p_next, jac_next) = self.jacobian(&next);
            let gain = residual - (target - p_next).norm();
            stalled = if gain < 0.01 * opts.tolerance {
                stalled + 1
            } else {
                0
            };
            if gain > 0.0 {
                (q, p, jac) = (next, p_next, jac_next);
                boost = 1.0;
            } else if boost < 1e6 {
                boost *= 10.0;
            } else {
                break;
            }
        }
        let residual = (target - p).norm();
        IkSolution {
            reached: residual <= opts.tolerance,
            residual,
            q,
            iterations: opts.max_iterations,
        }
    }
}

/// The minimiser of ½ xᵀ H x − gᵀ x over the box lo ≤ x ≤ hi (H positive definite, lo ≤ 0 ≤
/// hi), by a primal active-set method (as Lawson and Hanson's, for the few variables of a
/// finger): solve with the bound variables fixed, step back to the box where the solution
/// leaves it and fix the variable that left, release a fixed variable whose multiplier has the
/// wrong sign; exact after finitely many changes.
fn box_qp(
    h: &DMatrix<f64>,
    g: &DVector<f64>,
    lo: &DVector<f64>,
    hi: &DVector<f64>,
) -> DVector<f64> {
    let n = g.len();
    let mut x = DVector::zeros(n);
    let mut fixed = vec![false; n];
    for _ in 0..4 * n + 4 {
        let free: Vec<usize> = (0..n).filter(|&c| !fixed[c]).collect();
        let mut candidate = x.clone();
        if !free.is_empty() {
            let hf = DMatrix::from_fn(free.len(), free.len(), |r, c| h[(free[r], free[c])]);
            let rhs = DVector::from_fn(free.len(), |r, _| {
                g[free[r]]
                    - (0..n)
                        .filter(|&c| fixed[c])
                        .map(|c| h[(free[r], c)] * x[c])
                        .sum::<f64>()
            });
            let Some(sol) = hf.cholesky().map(|ch| ch.solve(&rhs)) else {
                return x;
            };
            for (k, &c) in free.iter().enumerate() {
                candidate[c] = sol[k];
            }
        }
        // how far toward the candidate the box allows
        let mut alpha = 1.0;
        let mut blocking = None;
        for &c in &free {
            let d = candidate[c] - x[c];
            let room = if d > 0.0 { hi[c] - x[c] } else { lo[c] - x[c] };
            if d != 0.0 && room / d < alpha {
                alpha = (room / d).max(0.0);
                blocking = Some(c);
            }
        }
        x += (&candidate - &x) * alpha;
        if let Some(c) = blocking {
            x[c] = if candidate[c] > x[c] { hi[c] } else { lo[c] };
            fixed[c] = true;
            continue;
        }
        // optimal on the free variables: release a bound one whose multiplier points inward
        let w = g - h * &x;
        let release = (0..n)
            .filter(|&c| fixed[c])
            .map(|c| (c, if x[c] >= hi[c] { -w[c] } else { w[c] }))
            .filter(|&(_, m)| m > 1e-15)
            .max_by(|a, b| a.1.total_cmp(&b.1));
        match release {
            Some((c, _)) => fixed[c] = false,
            None => return x,
        }
    }
    x
}

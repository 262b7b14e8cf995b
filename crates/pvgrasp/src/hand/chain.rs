//! One finger as a serial chain from the palm to the fingertip centre: forward kinematics, the
//! position Jacobian, damped-least-squares inverse kinematics within the joint limits, and the
//! manipulability index. Everything is in the palm frame (m, rad).

use super::box_qp::BoxQp;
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
    /// The fingertip centre reached (m, palm frame): `Chain::fingertip` of `q`, to the bit.
    pub fingertip: Vec3,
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

    /// The position of chain joint `j` for actuated positions `q`.
    fn joint_position(j: &ChainJoint, q: &[f64]) -> f64 {
        match j.drive {
            Drive::Actuated(k) => q[k],
            Drive::Mimic {
                of,
                multiplier,
                offset,
            } => multiplier * q[of] + offset,
        }
    }

    /// The frame of every chain joint after its motion, and the fingertip frame (palm frame).
    pub fn frames(&self, q: &DVector<f64>) -> (Vec<Isometry3<f64>>, Isometry3<f64>) {
        let mut frames = Vec::with_capacity(self.joints.len());
        let tip = self.frames_into(q.as_slice(), &mut frames);
        (frames, tip)
    }

    /// `frames` into `frames` (cleared first; no allocation once it has the room).
    fn frames_into(&self, q: &[f64], frames: &mut Vec<Isometry3<f64>>) -> Isometry3<f64> {
        frames.clear();
        self.compose(q, |t| frames.push(*t))
    }

    /// The fingertip frame at `q`, each joint's frame after its motion given to `each` on the
    /// way (the same arithmetic for `frames` and `fingertip`).
    #[inline]
    fn compose(&self, q: &[f64], mut each: impl FnMut(&Isometry3<f64>)) -> Isometry3<f64> {
        let mut t = Isometry3::identity();
        for j in &self.joints {
            let v = Self::joint_position(j, q);
            t *= j.origin;
            // the joint's motion as a rotation alone or a translation alone: an isometry of
            // both would turn a zero translation and add it, and turn by the identity (the
            // same sums, up to the sign of a zero; an IK solve is mostly this)
            match j.motion {
                Motion::Revolute => t *= UnitQuaternion::from_scaled_axis(j.axis * v),
                Motion::Prismatic => t *= Translation3::from(j.axis * v),
            }
            each(&t);
        }
        t * self.tip
    }

    /// The fingertip centre (m, palm frame), without keeping the joints' frames.
    pub fn fingertip(&self, q: &DVector<f64>) -> Vec3 {
        self.compose(q.as_slice(), |_| {}).translation.vector
    }

    /// The fingertip centre and the position Jacobian ∂p/∂q (3 × dof; m/rad or m/m).
    pub fn jacobian(&self, q: &DVector<f64>) -> (Vec3, DMatrix<f64>) {
        let mut columns = vec![Vec3::zeros(); self.dof()];
        let p = self.jacobian_into(q.as_slice(), &mut Vec::new(), &mut columns);
        (p, DMatrix::from_fn(3, self.dof(), |r, k| columns[k][r]))
    }

    /// The fingertip centre, with the Jacobian's columns written into `columns` (one per
    /// actuated joint) and `frames` as scratch (no allocation once it has the room).
    fn jacobian_into(
        &self,
        q: &[f64],
        frames: &mut Vec<Isometry3<f64>>,
        columns: &mut [Vec3],
    ) -> Vec3 {
        let p = self.frames_into(q, frames).translation.vector;
        columns.fill(Vec3::zeros());
        for (j, f) in self.joints.iter().zip(frames.iter()) {
            let axis = f.rotation * j.axis;
            let column = match j.motion {
                Motion::Revolute => axis.cross(&(p - f.translation.vector)),
                Motion::Prismatic => axis,
            };
            let (k, scale) = match j.drive {
                Drive::Actuated(k) => (k, 1.0),
                Drive::Mimic { of, multiplier, .. } => (of, multiplier),
            };
            columns[k] += scale * column;
        }
        p
    }

    /// The manipulability index w = √det(J Jᵀ) (m³ for revolute joints): zero at a singular
    /// configuration, larger the farther from one.
    pub fn manipulability(&self, q: &DVector<f64>) -> f64 {
        manipulability_of(&self.jacobian(q).1)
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
        Buffers::lend(self, |buffers| {
            self.inverse_on(target, start, opts, buffers)
        })
    }

    /// `inverse` on `buffers`.
    fn inverse_on(
        &self,
        target: &Vec3,
        start: &DVector<f64>,
        opts: &IkOptions,
        buffers: &mut Buffers,
    ) -> IkSolution {
        let mut rng = SplitMix64::new(0x1c0f_fee5);
        let mut best: Option<IkSolution> = None;
        for attempt in 0..=opts.restarts {
            let q0 = match attempt {
                0 => self.clamp(start),
                1 => self.mid_range(),
                _ => self.random_configuration(&mut rng),
            };
            let s = self.descend(target, q0, opts, buffers);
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

    /// One descent from `q` (see `inverse`), on `buffers` (made once per `inverse`): an iteration
    /// allocates nothing (`BoxQp`), where with nalgebra's dynamic matrices it made some twenty
    /// allocations (15% of the planner's climbs' time).
    fn descend(
        &self,
        target: &Vec3,
        mut q: DVector<f64>,
        opts: &IkOptions,
        buffers: &mut Buffers,
    ) -> IkSolution {
        let n = self.dof();
        let Buffers {
            frames,
            jac,
            jac_next,
            h,
            g,
            lo,
            hi,
            dq,
            qp,
        } = buffers;
        let mut next = q.clone();
        let mut boost = 1.0;
        // the fingertip and Jacobian at q, kept from the step that reached q
        let mut p = self.jacobian_into(q.as_slice(), frames, jac);
        // iterations in a row that gained less than a hundredth of the tolerance
        let mut stalled = 0;
        for it in 0..opts.max_iterations {
            let e = target - p;
            let residual = e.norm();
            if residual <= opts.tolerance || (opts.stall > 0 && stalled >= opts.stall) {
                return IkSolution {
                    q,
                    residual,
                    fingertip: p,
                    reached: residual <= opts.tolerance,
                    iterations: it,
                };
            }
            // damping fades as the target nears (λ ∝ the residual below 1 cm), so that the
            // last iterations converge like Gauss–Newton; it grows again after a failed step
            let lambda = boost * opts.damping * (residual / 0.01).min(1.0);
            // the damped step (Jᵀ J + λ² I) Δq = Jᵀ e within the joint limits and the trust
            // region
            let m = opts.max_step;
            for (c, joint) in self.actuated.iter().enumerate() {
                lo[c] = (joint.lower - q[c]).max(-m);
                hi[c] = (joint.upper - q[c]).min(m);
                g[c] = jac[c].dot(&e);
                for k in 0..n {
                    h[c * n + k] = jac[c].dot(&jac[k]) + if c == k { lambda * lambda } else { 0.0 };
                }
            }
            qp.solve(h, g, lo, hi, dq);
            for (c, joint) in self.actuated.iter().enumerate() {
                next[c] = (q[c] + dq[c]).clamp(joint.lower, joint.upper);
            }
            let p_next = self.jacobian_into(next.as_slice(), frames, jac_next);
            let gain = residual - (target - p_next).norm();
            stalled = if gain < 0.01 * opts.tolerance {
                stalled + 1
            } else {
                0
            };
            if gain > 0.0 {
                std::mem::swap(&mut q, &mut next);
                std::mem::swap(jac, jac_next);
                p = p_next;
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
            fingertip: p,
            q,
            iterations: opts.max_iterations,
        }
    }
}

/// The manipulability index w = √det(J Jᵀ) of a finger's position Jacobian `jacobian` (3 × n,
/// m/rad; `Chain::jacobian`), for a caller that has the Jacobian already.
pub fn manipulability_of(jacobian: &DMatrix<f64>) -> f64 {
    let jjt: Matrix3<f64> = (jacobian * jacobian.transpose())
        .fixed_view::<3, 3>(0, 0)
        .into_owned();
    jjt.determinant().max(0.0).sqrt()
}

/// The buffers of `Chain::descend`, made once per `Chain::inverse` for all its starts.
struct Buffers {
    frames: Vec<Isometry3<f64>>,
    /// The Jacobian's columns at the iterate and at the trial step.
    jac: Vec<Vec3>,
    jac_next: Vec<Vec3>,
    /// The step's system (n × n, row-major), right-hand side, box and solution.
    h: Vec<f64>,
    g: Vec<f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    dq: Vec<f64>,
    qp: BoxQp,
}

thread_local! {
    /// Each thread's IK buffers, for any number of joints: the planner and the trajectory
    /// solve thousands of IKs a plan (5,700 on the teddy's k_cm = 1 Q1 plan), most of one or
    /// two iterations, and buffers made afresh made some fifteen allocations a solve.
    static LENT: std::cell::RefCell<Vec<Buffers>> = const { std::cell::RefCell::new(Vec::new()) };
}

impl Buffers {
    /// Runs `f` on buffers for `chain`'s joints, this thread's if it has some free (every
    /// buffer is written before it is read: the answers are the same to the bit).
    fn lend<R>(chain: &Chain, f: impl FnOnce(&mut Buffers) -> R) -> R {
        let n = chain.dof();
        let kept = LENT.with_borrow_mut(|lent| {
            let i = lent.iter().position(|b| b.g.len() == n)?;
            Some(lent.swap_remove(i))
        });
        let mut buffers = kept.unwrap_or_else(|| Buffers::new(chain));
        let out = f(&mut buffers);
        LENT.with_borrow_mut(|lent| lent.push(buffers));
        out
    }

    fn new(chain: &Chain) -> Self {
        let n = chain.dof();
        Self {
            frames: Vec::with_capacity(chain.joints.len()),
            jac: vec![Vec3::zeros(); n],
            jac_next: vec![Vec3::zeros(); n],
            h: vec![0.0; n * n],
            g: vec![0.0; n],
            lo: vec![0.0; n],
            hi: vec![0.0; n],
            dq: vec![0.0; n],
            qp: BoxQp::new(n),
        }
    }
}

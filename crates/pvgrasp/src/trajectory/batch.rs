//! The approach's samples made a batch at a time, finger by finger.
//!
//! A sample of the approach is, per finger, its normal and touch point on the spline (put into
//! the shell round the surface at rest, `to_shell`) and its joints by IK warm-started from the
//! sample before; only the palm is shared. So a batch of samples is made one finger at a time,
//! each finger's samples in order from its own joints, and the fingers on threads of their own
//! when the batch is large and the surface at rest held (every other stage has ended then): the
//! planner's climbs end by pushing the chosen climb's via points all at once (55 of them, 440
//! samples, on the teddy's k_cm = 1 Q1 plan), which the generator made one sample at a time on
//! one core (4.3 ms) after every other stage had ended. Each sample comes out the same, bit for
//! bit, however the batch is split: a finger's arithmetic is the same, in the same order. A step
//! that moves a joint past `JUMP` for a fingertip moving on is halved and the batch made again
//! (`flush`): a sample and whether to halve the step into it depend only on the samples before
//! it, in whichever batch they were made.

use super::closing::{joint_step, FLIP_MOVE};
use super::follow::{follow, JUMP};
use super::spline::{bspline, bspline_rotation};
use super::{Pending, TrajectoryGenerator, TrajectorySample, REACH};
use crate::hand::{IkOptions, IkSolution};
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3};

/// A sample waiting for its fingers: at `s` (0 to 1) of B-spline segment `segment` (control
/// points `segment`..`segment` + 4), its newest via point `via`, and how many times the step
/// from the sample before was halved (`halvings`: 0, a unit over `samples_per_step`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Queued {
    pub segment: usize,
    pub s: f64,
    pub via: usize,
    pub halvings: u32,
}

impl Queued {
    /// Its place in segments.
    fn u(&self) -> f64 {
        self.segment as f64 + self.s
    }

    /// The sample halfway from `before` (at `u_before`, via point `via_before`) to this one,
    /// and this one, each half as far from the one before.
    fn halved(self, u_before: f64, via_before: usize) -> [Queued; 2] {
        let halvings = self.halvings + 1;
        let u = 0.5 * (u_before + self.u());
        let segment = (u.floor() as usize).min(self.segment);
        let via = if segment == self.segment {
            self.via
        } else {
            via_before
        };
        [
            Queued {
                segment,
                s: u - segment as f64,
                via,
                halvings,
            },
            Queued { halvings, ..self },
        ]
    }
}

/// How many times the step into a sample may be halved (`TrajectoryGenerator::flush`).
const HALVINGS: u32 = 3;

/// How far (m) a touch point that moved by `moved` over a step halved `halvings` times would
/// move over a whole step, at that speed: the flips' test (a joint jumping while the touch point
/// hardly moves, `closing::bridge_flips`) and the halving's ask it of a step, halved or not.
pub(super) fn moved_a_step(moved: Vec3, halvings: u32) -> f64 {
    moved.norm() * steps_in_one(halvings)
}

/// How many steps halved `halvings` times make one whole step: 2^`halvings` (exact).
pub(super) fn steps_in_one(halvings: u32) -> f64 {
    f64::from(1u32 << halvings)
}

/// The batch size (samples) from which the fingers are made on threads of their own, once the
/// surface at rest is held; below it, or while the surface forms, one after another (a thread
/// costs tens of microseconds, a sample about 10 µs a finger, so that the final segments' 25
/// samples gain too; and while the surface forms the membrane's thread needs a core: with the
/// fingers on threads of their own then, the teddy's k_cm = 1 Q1 plan came to rest 2 ms later
/// and ended 6 ms later, medians of 7 runs).
const THREADED_FROM: usize = 16;

/// The batch size (samples) at which a push makes the samples queued (the planner's via points
/// come one at a time while the surface forms).
pub(super) const FLUSH_AT: usize = 64;

/// One finger's samples of a batch: per sample its normal, touch point and joints, and the
/// largest IK residual (m).
struct FingerPath {
    normals: Vec<Vec3>,
    points: Vec<Vec3>,
    joints: Vec<DVector<f64>>,
    worst: f64,
}

impl TrajectoryGenerator<'_> {
    /// Finger `f`'s IK (a hand index) to the fingertip centre `centre` (m, world frame) with
    /// the palm at `palm` (palm → world), from `previous`, the sample before's joints (see
    /// `follow`): every sample's, on the approach and in the closing.
    pub(super) fn follow_centre(
        &self,
        f: usize,
        palm: &Isometry3<f64>,
        centre: &Vec3,
        previous: &DVector<f64>,
    ) -> IkSolution {
        let ik = IkOptions {
            restarts: 2,
            max_step: 0.05,
            tolerance: 1e-4,
            ..IkOptions::default()
        };
        let local = (palm.inverse() * nalgebra::Point3::from(*centre)).coords;
        follow(&self.hand.fingers[f].chain, &local, previous, &ik, REACH)
    }

    /// The palm (palm → world) at `s` of segment `segment`: the smoothed palm poses' spline.
    fn palm_at(&self, segment: usize, s: f64) -> Isometry3<f64> {
        let c = &self.control[segment..segment + 4];
        let at = bspline(
            [&c[0].palm_at, &c[1].palm_at, &c[2].palm_at, &c[3].palm_at],
            s,
        );
        let turn = bspline_rotation(
            [
                &c[0].palm_turn,
                &c[1].palm_turn,
                &c[2].palm_turn,
                &c[3].palm_turn,
            ],
            s,
        );
        Isometry3::from_parts(Translation3::from(at), turn)
    }

    /// Finger `i`'s (in contact order) normal and touch point (m) at `s` of segment `segment`.
    fn finger_at(&self, segment: usize, s: f64, i: usize) -> (Vec3, Vec3) {
        let c = &self.control[segment..segment + 4];
        let normal = bspline(
            [
                &c[0].normals[i],
                &c[1].normals[i],
                &c[2].normals[i],
                &c[3].normals[i],
            ],
            s,
        )
        .try_normalize(1e-12)
        .unwrap_or(c[3].normals[i]);
        let x = bspline(
            [
                &c[0].touch[i],
                &c[1].touch[i],
                &c[2].touch[i],
                &c[3].touch[i],
            ],
            s,
        );
        (normal, self.to_shell(x, &normal, segment as f64 + s))
    }

    /// Finger `i`'s samples at `batch` (palms `palms`), from its present joints.
    fn finger_path(&self, i: usize, batch: &[Queued], palms: &[Isometry3<f64>]) -> FingerPath {
        let f = self.fingers[i];
        let mut q = self.joints[f].clone();
        let mut path = FingerPath {
            normals: Vec::with_capacity(batch.len()),
            points: Vec::with_capacity(batch.len()),
            joints: Vec::with_capacity(batch.len()),
            worst: 0.0,
        };
        for (b, palm) in batch.iter().zip(palms) {
            let (normal, point) = self.finger_at(b.segment, b.s, i);
            let centre = point + normal * self.hand.fingertip_radius;
            let sol = self.follow_centre(f, palm, &centre, &q);
            path.worst = path.worst.max(sol.residual);
            q = sol.q;
            path.normals.push(normal);
            path.points.push(point);
            path.joints.push(q.clone());
        }
        path
    }

    /// Makes the samples queued (see the module documentation) and appends them to the
    /// approach. Where a finger's joint steps past `JUMP` into a sample while its touch point
    /// moves `FLIP_MOVE` or more (a fast joint, not a flip, which `closing::bridge_flips`
    /// bridges), the step is halved, a sample put halfway, and the batch made again from
    /// there, up to `HALVINGS` times a step: a finger straightening onto its distal joint's
    /// limit, nearing its stretched singularity, stepped that joint 0.27 rad in one sample on
    /// two corpus trajectories (random_011 with 4 fingers, random_022 with 3, at 640x480).
    pub(super) fn flush(&mut self) {
        let mut batch = std::mem::take(&mut self.queued);
        if batch.is_empty() {
            return;
        }
        let (palms, paths) = loop {
            let (palms, paths) = self.batch_paths(&batch);
            match self.first_fast_step(&batch, &paths) {
                Some(k) => {
                    let (u, via) = if k == 0 {
                        let last = self.approach.last().expect("a sample before the first");
                        (last.u, last.sample.via)
                    } else {
                        (batch[k - 1].u(), batch[k - 1].via)
                    };
                    let halves = batch[k].halved(u, via);
                    batch.splice(k..=k, halves);
                }
                None => break (palms, paths),
            }
        };
        for (i, path) in paths.iter().enumerate() {
            self.max_residual = self.max_residual.max(path.worst);
            if let Some(q) = path.joints.last() {
                self.joints[self.fingers[i]] = q.clone();
            }
        }
        for (k, (b, palm)) in batch.iter().zip(palms).enumerate() {
            self.approach.push(Pending {
                u: b.u(),
                halvings: b.halvings,
                sample: TrajectorySample {
                    t: 0.0,
                    points: paths.iter().map(|p| p.points[k]).collect(),
                    normals: paths.iter().map(|p| p.normals[k]).collect(),
                    joints: paths.iter().map(|p| p.joints[k].clone()).collect(),
                    offset: self.safety_distance,
                    palm,
                    via: b.via,
                },
            });
        }
    }

    /// The first sample of `batch` into which a finger's joint steps past `JUMP` (from the
    /// sample before, the approach's last for the first) while its touch point moves
    /// `FLIP_MOVE` or more a whole step (`moved_a_step`), the step halved fewer than
    /// `HALVINGS` times.
    fn first_fast_step(&self, batch: &[Queued], paths: &[FingerPath]) -> Option<usize> {
        (0..batch.len())
            .find(|&k| batch[k].halvings < HALVINGS && self.steps_fast(k, paths, batch[k].halvings))
    }

    /// Whether a finger's joint steps past `JUMP` into sample `k` of `paths` while its touch
    /// point moves `FLIP_MOVE` or more a whole step.
    fn steps_fast(&self, k: usize, paths: &[FingerPath], halvings: u32) -> bool {
        paths.iter().enumerate().any(|(i, path)| {
            let before = if k == 0 {
                self.approach
                    .last()
                    .map(|p| (&p.sample.joints[i], p.sample.points[i]))
            } else {
                Some((&path.joints[k - 1], path.points[k - 1]))
            };
            before.is_some_and(|(q, point)| {
                joint_step(q, &path.joints[k]) > JUMP
                    && moved_a_step(path.points[k] - point, halvings) >= FLIP_MOVE
            })
        })
    }

    /// Every finger's samples at `batch` from its present joints, and the palms there.
    fn batch_paths(&self, batch: &[Queued]) -> (Vec<Isometry3<f64>>, Vec<FingerPath>) {
        let palms: Vec<Isometry3<f64>> =
            batch.iter().map(|b| self.palm_at(b.segment, b.s)).collect();
        let n = self.fingers.len();
        let paths: Vec<FingerPath> =
            if batch.len() >= THREADED_FROM && n > 1 && self.surface.is_some() {
                let this = self;
                let palms = &palms;
                std::thread::scope(|scope| {
                    let others: Vec<_> = (1..n)
                        .map(|i| scope.spawn(move || this.finger_path(i, batch, palms)))
                        .collect();
                    let first = this.finger_path(0, batch, palms);
                    std::iter::once(first)
                        .chain(
                            others
                                .into_iter()
                                .map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e))),
                        )
                        .collect()
                })
            } else {
                (0..n).map(|i| self.finger_path(i, batch, &palms)).collect()
            };
        (palms, paths)
    }
}

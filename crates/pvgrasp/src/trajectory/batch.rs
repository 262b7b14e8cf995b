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
//! bit, however the batch is split: a finger's arithmetic is the same, in the same order.

use super::follow::follow;
use super::spline::{bspline, bspline_rotation};
use super::{Pending, TrajectoryGenerator, TrajectorySample, REACH};
use crate::hand::{IkOptions, IkSolution};
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3};

/// A sample waiting for its fingers: at `s` (0 to 1) of B-spline segment `segment` (control
/// points `segment`..`segment` + 4), its newest via point `via`.
#[derive(Clone, Copy, Debug)]
pub(super) struct Queued {
    pub segment: usize,
    pub s: f64,
    pub via: usize,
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
    /// approach.
    pub(super) fn flush(&mut self) {
        let batch = std::mem::take(&mut self.queued);
        if batch.is_empty() {
            return;
        }
        let palms: Vec<Isometry3<f64>> =
            batch.iter().map(|b| self.palm_at(b.segment, b.s)).collect();
        let n = self.fingers.len();
        let paths: Vec<FingerPath> =
            if batch.len() >= THREADED_FROM && n > 1 && self.surface.is_some() {
                let this = &*self;
                let (batch, palms) = (&batch, &palms);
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
                (0..n)
                    .map(|i| self.finger_path(i, &batch, &palms))
                    .collect()
            };
        for (i, path) in paths.iter().enumerate() {
            self.max_residual = self.max_residual.max(path.worst);
            if let Some(q) = path.joints.last() {
                self.joints[self.fingers[i]] = q.clone();
            }
        }
        for (k, (b, palm)) in batch.iter().zip(palms).enumerate() {
            self.approach.push(Pending {
                u: b.segment as f64 + b.s,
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
}

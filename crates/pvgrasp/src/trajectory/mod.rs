//! The fingers' trajectories of §VI, generated online as the plan forms.
//!
//! "The sequence of intermediate configurations is suitably filtered by a spatial low-pass
//! filter and interpolated in order to achieve a smooth path for the fingers. [...] only the
//! final configuration needs to be reached exactly, while the intermediate configurations can
//! be considered as via points [...] computed online with a one step delay. [...] the actual
//! paths of the fingers [are] offset by a safety distance δ_f along the normal to the surface.
//! When the final configuration is reached, the offset is progressively reduced to zero."
//!
//! How, here ([`TrajectoryGenerator`]):
//! - Via point k of finger i: its touch point p_i + t_i v_i (the point of the fingertip that
//!   will touch, m; t_i the grasp's standoff, δ_f, more at a crease of the surface at rest so
//!   that the point stays δ_f from the whole surface), its normal v_i and the palm pose, from
//!   the planner's grasp k.
//! - The spatial low-pass filter: the control points are the via points smoothed
//!   exponentially, c_k = c_{k−1} + α (x_k − c_{k−1}) (α = `smoothing`, 0.6; normals renormalised,
//!   the palm's rotation slerped).
//! - The interpolation: the uniform cubic B-spline on the control points, C² everywhere. A
//!   segment needs the control point after it, so it is generated as soon as the next via point
//!   arrives: the paper's one-step delay. The first control point and the final via point
//!   (unfiltered) are each taken three times, so that the path starts at rest on the first via
//!   point and ends at rest exactly on the final configuration.
//! - On the surface at rest ([`TrajectoryGenerator::hold_on`]): the spline cuts the corners
//!   between the planner's grid jumps and lags behind them, so each sample's touch point is put
//!   back into the shell δ_f ± `offset_tolerance` (0.5 mm) round the surface — moved along the
//!   line from its closest surface point, its distance clamped into the shell. The clamp is
//!   continuous and leaves the points already in the shell (the via points) where they are;
//!   at a crease of the surface it is where the speed stays continuous but the acceleration may
//!   jump. `hold_offset = false` turns it off (the spline alone, as the paper).
//! - The closing: the touch points go from where the approach ended (δ_f along the final
//!   normals, or its point in the shell) to the contacts by the quintic blend (at rest at both
//!   ends, so speed and acceleration stay continuous at the join). A finger whose joints would
//!   flip on that straight path (near its abduction axis) closes by the same blend in joint
//!   space instead, where its fingertip stays out of the surface at rest; a flip on the approach
//!   is bridged the same way over the samples about it (`closing.rs`).
//! - Joints: every sample's fingertip centre (touch point + fingertip radius along v_i) by each
//!   finger's IK, warm-started from the previous sample, within the joint limits, and where
//!   that misses or jumps, the solution nearest the previous sample's among a few more starts
//!   (`follow`); the palm follows the smoothed palm poses. Where a joint still steps past
//!   0.25 rad into a sample while the fingertip moves on (a finger straightening fast near
//!   its stretched singularity, not a flip), a sample is put halfway and the step halved, up
//!   to three times (`samples_per_step` is the least density, not the only one). The samples
//!   are made a batch of via points at a time, finger by finger, the fingers on threads of
//!   their own when the batch is large (`batch.rs`; the same samples, bit for bit).
//! - Timing: a segment takes Δ = `step_time`, or longer where that would move a joint faster
//!   than its velocity limit or a fingertip faster than `max_fingertip_speed`. The time per
//!   unit of spline parameter is a cubic B-spline whose control values are the largest of those
//!   times within two segments: never below what a segment needs, and C² itself, so the path
//!   stays C² in time (a uniform stretch by the slowest segment, as before, made a few
//!   trajectories last minutes for one slow joint). The closing takes `closing_time`,
//!   stretched uniformly the same way.

mod batch;
mod closing;
mod follow;
pub mod spline;
mod timing;

use crate::hand::{closing_palm, fingertip_centres, Hand};
use crate::planner::{Grasp, SurfaceQuery};
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3, UnitQuaternion};
use spline::quintic;
use std::sync::Arc;

/// A fingertip within this of its target reaches it (m): the planner's `reach_tolerance`.
const REACH: f64 = 1e-3;

/// Corrections of the hold longer than this fade out, gone at twice this (m).
const FADE_FROM: f64 = 5e-3;

/// The trajectory generator's parameters.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrajectoryParams {
    /// Δ, the time of one B-spline segment (one planner step) before stretching (s).
    pub step_time: f64,
    /// α ∈ (0, 1], the low-pass filter's weight of a new via point (1: no filtering; 0.6 keeps
    /// the lag behind the planner's grid jumps short enough that the path stays δ_f ± 2 mm off
    /// the surface on 91 of 104 corpus runs, 0.3 on 87).
    pub smoothing: f64,
    /// Samples per segment (at least: `batch.rs` halves a step where a joint would move past
    /// 0.25 rad in it).
    pub samples_per_step: usize,
    /// The closing phase's time before stretching (s) and its samples.
    pub closing_time: f64,
    pub closing_samples: usize,
    /// The fastest a fingertip may move (m/s).
    pub max_fingertip_speed: f64,
    /// On the surface at rest, hold the touch points within `offset_tolerance` (m) of δ_f off
    /// the surface (false: the paper's spline alone). See the module docs.
    pub hold_offset: bool,
    pub offset_tolerance: f64,
}

impl Default for TrajectoryParams {
    fn default() -> Self {
        Self {
            step_time: 0.02,
            smoothing: 0.6,
            samples_per_step: 8,
            closing_time: 1.0,
            closing_samples: 25,
            max_fingertip_speed: 0.1,
            hold_offset: true,
            offset_tolerance: 5e-4,
        }
    }
}

/// One sample of the hand's motion.
#[derive(Clone, Debug, PartialEq)]
pub struct TrajectorySample {
    /// Time from the start (s).
    pub t: f64,
    /// Per grasping finger: the touch point (m), the outward normal it is offset along, and
    /// the joint positions (rad, or m for a prismatic joint).
    pub points: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub joints: Vec<DVector<f64>>,
    /// The nominal offset of the touch points from the surface along the normals (m): δ_f until
    /// the closing, then shrinking to 0 (each finger's own is its standoff in that proportion).
    pub offset: f64,
    /// Palm → world.
    pub palm: Isometry3<f64>,
    /// The newest via point the sample depends on (0: the first pushed), until the closing.
    pub via: usize,
}

/// The hand's whole motion: the approach along the planner's grasps, then the closing.
#[derive(Clone, Debug, PartialEq)]
pub struct Trajectory {
    /// The grasping fingers (indices into the hand's fingers), in contact order.
    pub fingers: Vec<usize>,
    pub samples: Vec<TrajectorySample>,
    /// When the closing phase starts (s), and the longest segment time used (s).
    pub closing_start: f64,
    pub step_time: f64,
    /// The largest IK residual of a fingertip over all samples (m).
    pub max_ik_residual: f64,
    /// From when the approach is held δ_f ± `offset_tolerance` off the surface at rest (s; the
    /// hold's ramp done), when it is.
    pub held_from: Option<f64>,
}

impl Trajectory {
    /// The trajectory as CSV: a header row `t,finger,x,y,z,q0,...` and one row per sample and
    /// finger (the finger's index in the hand, its touch point in metres, its joint positions).
    pub fn to_csv(&self) -> String {
        let dof = self
            .samples
            .first()
            .map_or(0, |s| s.joints.iter().map(|q| q.len()).max().unwrap_or(0));
        let mut out = String::from("t,finger,x,y,z");
        for k in 0..dof {
            out.push_str(&format!(",q{k}"));
        }
        out.push('\n');
        for s in &self.samples {
            for (i, &f) in self.fingers.iter().enumerate() {
                let p = s.points[i];
                out.push_str(&format!("{:.6},{f},{:.6},{:.6},{:.6}", s.t, p.x, p.y, p.z));
                for k in 0..dof {
                    match s.joints[i].get(k) {
                        Some(v) => out.push_str(&format!(",{v:.6}")),
                        None => out.push(','),
                    }
                }
                out.push('\n');
            }
        }
        out
    }
}

/// A control point: per finger the touch point and normal, and the palm.
/// A final grasp for [`TrajectoryGenerator::finish_at`]: the contacts (m) with their outward
/// unit normals, in the fingers' order, the palm (palm → world), and each fingertip's standoff
/// along its normal where the approach ends (m; δ_f, or more at a crease).
#[derive(Clone, Copy, Debug)]
pub struct Pose<'a> {
    pub contacts: &'a [Vec3],
    pub normals: &'a [Vec3],
    pub palm: &'a Isometry3<f64>,
    pub standoffs: &'a [f64],
}

#[derive(Clone, Debug)]
struct Control {
    touch: Vec<Vec3>,
    normals: Vec<Vec3>,
    palm_at: Vec3,
    palm_turn: UnitQuaternion<f64>,
}

impl Control {
    fn at(contacts: &[Vec3], normals: &[Vec3], palm: &Isometry3<f64>, offsets: &[f64]) -> Self {
        Self {
            touch: contacts
                .iter()
                .zip(normals)
                .zip(offsets)
                .map(|((p, v), t)| p + v * *t)
                .collect(),
            normals: normals.to_vec(),
            palm_at: palm.translation.vector,
            palm_turn: palm.rotation,
        }
    }

    /// `self` moved the fraction `a` of the way to `to`.
    fn toward(&self, to: &Control, a: f64) -> Self {
        let lerp = |x: &Vec3, y: &Vec3| x + (y - x) * a;
        Self {
            touch: self
                .touch
                .iter()
                .zip(&to.touch)
                .map(|(x, y)| lerp(x, y))
                .collect(),
            normals: self
                .normals
                .iter()
                .zip(&to.normals)
                .map(|(x, y)| lerp(x, y).try_normalize(1e-12).unwrap_or(*y))
                .collect(),
            palm_at: lerp(&self.palm_at, &to.palm_at),
            palm_turn: self.palm_turn.slerp(&to.palm_turn, a),
        }
    }
}

/// A sample before its time is known: its place in B-spline segments (one unit a segment), and
/// how many times the step from the sample before was halved (`batch.rs`; 0: a unit over
/// `samples_per_step`).
#[derive(Clone)]
struct Pending {
    u: f64,
    halvings: u32,
    sample: TrajectorySample,
}

/// Builds the trajectory from the planner's grasps, one at a time (see the module docs).
pub struct TrajectoryGenerator<'h> {
    hand: &'h Hand,
    fingers: Vec<usize>,
    params: TrajectoryParams,
    safety_distance: f64,
    filtered: Option<Control>,
    control: Vec<Control>,
    next_segment: usize,
    approach: Vec<Pending>,
    /// Via points pushed.
    vias: usize,
    /// Warm starts of every finger of the hand (idle ones too).
    joints: Vec<DVector<f64>>,
    max_residual: f64,
    /// The surface at rest the samples are held δ_f off, once known, and the spline parameter
    /// (segments) from which the hold ramps in.
    surface: Option<(Arc<SurfaceQuery>, f64)>,
    /// The approach's samples waiting for their fingers (`batch.rs`).
    queued: Vec<batch::Queued>,
}

impl<'h> TrajectoryGenerator<'h> {
    /// A generator for `hand`'s fingers `fingers` (in contact order), starting from joint
    /// positions `joints` (every finger of the hand), with the planner's safety distance δ_f
    /// (m).
    pub fn new(
        hand: &'h Hand,
        fingers: &[usize],
        joints: &[DVector<f64>],
        safety_distance: f64,
        params: TrajectoryParams,
    ) -> Self {
        Self {
            hand,
            fingers: fingers.to_vec(),
            params,
            safety_distance,
            filtered: None,
            control: Vec::new(),
            next_segment: 0,
            approach: Vec::new(),
            vias: 0,
            joints: joints.to_vec(),
            max_residual: 0.0,
            surface: None,
            queued: Vec::new(),
        }
    }

    /// The B-spline segments generated so far: after k via points, k − 1 (the one-step delay).
    pub fn segments(&self) -> usize {
        self.next_segment
    }

    /// Holds the samples δ_f ± `offset_tolerance` off `surface`, the surface at rest, from the
    /// next via point on (see the module docs): the hold ramps in by the quintic blend over the
    /// three segments that mix the via points before it with those after, so the path stays
    /// continuous.
    pub fn hold_on(&mut self, surface: Arc<SurfaceQuery>) {
        // the samples queued are made without the hold
        self.flush();
        let from = self.control.len() as f64 - 3.0;
        self.surface = Some((surface, from));
    }

    /// `x` (m), the sample at spline parameter `u` with normal `normal`, put into the shell
    /// δ_f ± `offset_tolerance` round the surface at rest, by the hold's ramp at `u`; `x`
    /// itself when no surface is held. Outside, along the line from its closest surface point;
    /// inside, first out along the interpolated normal there, then the same from that point.
    /// A correction longer than `FADE_FROM` fades out (gone at twice that).
    fn to_shell(&self, x: Vec3, normal: &Vec3, u: f64) -> Vec3 {
        let Some((q, from)) = self.surface.as_ref().filter(|_| self.params.hold_offset) else {
            return x;
        };
        let weight = quintic(((u - from) / 3.0).clamp(0.0, 1.0));
        if weight <= 0.0 {
            return x;
        }
        let (lo, hi) = (
            self.safety_distance - self.params.offset_tolerance,
            self.safety_distance + self.params.offset_tolerance,
        );
        let mut y = x;
        for _ in 0..2 {
            let c = q.project(&y);
            let away = y - c.point;
            // inside by the surface's pseudo-normals, unless the sample is on its own normal's
            // side (where the membrane folds over itself the pseudo-normals can say inside of a
            // point well outside)
            let inside = c.inside && away.dot(normal) <= 0.0;
            let d = away.norm();
            if inside || d <= 1e-9 {
                y = c.point + c.normal * lo;
                continue;
            }
            y = c.point + away * (d.clamp(lo, hi) / d);
            break;
        }
        // a correction of centimetres is the closest point switching across a concavity (a
        // pocket's two sides): that would make the path jump, so large corrections fade out
        let fade = 1.0 - quintic(((y - x).norm() - FADE_FROM) / FADE_FROM);
        x + (y - x) * (weight * fade)
    }

    /// Takes the planner's next grasp (a via point) and generates the segments it completes.
    pub fn push(&mut self, grasp: &Grasp) {
        self.push_pose(&grasp.contacts, &grasp.normals, &grasp.palm);
    }

    /// `push` of each of `grasps`, their samples made as one batch (`batch.rs`: the fingers
    /// on threads of their own).
    pub fn push_all<'g>(&mut self, grasps: impl IntoIterator<Item = &'g Grasp>) {
        for g in grasps {
            self.add_via(&g.contacts, &g.normals, &g.palm);
        }
        self.flush_if_due();
    }

    /// Takes a via point given as contacts (m) with outward normals, in contact order, and the
    /// palm (palm → world): the hand preshape, before the planner's first grasp.
    pub fn push_pose(&mut self, contacts: &[Vec3], normals: &[Vec3], palm: &Isometry3<f64>) {
        self.add_via(contacts, normals, palm);
        self.flush_if_due();
    }

    /// Makes the samples queued once there are `batch::FLUSH_AT` of them.
    fn flush_if_due(&mut self) {
        if self.queued.len() >= batch::FLUSH_AT {
            self.flush();
        }
    }

    /// `push_pose`, its samples left queued.
    fn add_via(&mut self, contacts: &[Vec3], normals: &[Vec3], palm: &Isometry3<f64>) {
        let offsets = vec![self.safety_distance; contacts.len()];
        let target = Control::at(contacts, normals, palm, &offsets);
        self.vias += 1;
        let next = match &self.filtered {
            None => {
                self.control.extend([target.clone(), target.clone()]);
                target
            }
            Some(f) => f.toward(&target, self.params.smoothing.clamp(1e-6, 1.0)),
        };
        self.control.push(next.clone());
        self.filtered = Some(next);
        self.emit();
    }

    /// Ends the approach on `last` (the final grasp, met exactly), adds the closing and times
    /// the whole (see the module docs).
    pub fn finish(self, last: &Grasp) -> Trajectory {
        self.finish_at(&Pose {
            contacts: &last.contacts,
            normals: &last.normals,
            palm: &last.palm,
            standoffs: &last.standoffs,
        })
    }

    /// `finish` on a final grasp given as its pose: the serial method's trajectory, from the
    /// hand preshape straight to a grasp found on the whole surface (`global::compare`).
    pub fn finish_at(mut self, last: &Pose) -> Trajectory {
        if self.filtered.is_none() {
            self.push_pose(last.contacts, last.normals, last.palm);
        }
        let mut end = Control::at(last.contacts, last.normals, last.palm, last.standoffs);
        end.touch = end
            .touch
            .into_iter()
            .zip(&end.normals)
            .map(|(x, v)| self.to_shell(x, v, f64::INFINITY))
            .collect();
        let approached = end.touch.clone();
        self.control.extend([end.clone(), end.clone(), end]);
        self.emit();
        // the final point itself, where the last segment ends
        let n = self.control.len();
        self.queue(n - 4, 1.0);
        self.flush();
        let closed = self.closing_palm(last);
        let start: Vec<DVector<f64>> = self
            .fingers
            .iter()
            .map(|&f| self.joints[f].clone())
            .collect();
        let mut closing: Vec<TrajectorySample> = (1..=self.params.closing_samples.max(1))
            .map(|k| {
                let tau = k as f64 / self.params.closing_samples.max(1) as f64;
                let share = 1.0 - quintic(tau);
                let offset = self.safety_distance * share;
                let points: Vec<Vec3> = last
                    .contacts
                    .iter()
                    .zip(&approached)
                    .map(|(p, a)| p + (a - p) * share)
                    .collect();
                let blend = quintic(tau);
                let at = last.palm.translation.vector
                    + (closed.translation.vector - last.palm.translation.vector) * blend;
                let turn = last.palm.rotation.slerp(&closed.rotation, blend);
                let palm = Isometry3::from_parts(Translation3::from(at), turn);
                self.solve(points, last.normals.to_vec(), offset, palm)
            })
            .collect();
        if let Some((surface, _)) = self.surface.clone() {
            let (hand, fingers) = (self.hand, &self.fingers);
            let rejoined =
                closing::close_in_joint_space(hand, fingers, &start, &surface, &mut closing);
            let clearance = hand.fingertip_radius + 0.25 * self.safety_distance;
            let bridged =
                closing::bridge_flips(hand, fingers, &surface, clearance, &mut self.approach);
            if rejoined + bridged > 0 {
                // the IK's misses where a finger flipped are not the motion's (measured on a
                // thread per core: every other stage has ended, and on the teddy's k_cm = 0 Q2
                // plan this is 1,500 samples' forward kinematics)
                let samples: Vec<&TrajectorySample> = (self.approach.iter().map(|p| &p.sample))
                    .chain(&closing)
                    .collect();
                let this = &self;
                let worst = crate::cores::each_on_cores(
                    samples.len(),
                    || (),
                    |_, i| this.residual(std::iter::once(samples[i])),
                )
                .into_iter()
                .fold(0.0, f64::max);
                self.max_residual = worst;
            }
        }
        self.time(closing)
    }

    /// The palm for the closed grasp: `last`'s, moved so that the fingers reach their contacts
    /// (fingertip spheres on them) from the approach's last joints (`hand::closing_palm`). The
    /// closing moves the palm there as the offset shrinks.
    fn closing_palm(&self, last: &Pose) -> Isometry3<f64> {
        let centres = self.centres(last.contacts, last.normals);
        let best = f64::NEG_INFINITY;
        closing_palm(
            self.hand,
            &self.fingers,
            last.palm,
            &centres,
            &self.joints,
            best,
        )
        .0
    }

    /// The largest distance (m) of a fingertip centre, by the joints of `samples`, from its
    /// target (the touch point a fingertip radius out along the normal).
    fn residual<'s>(&self, samples: impl Iterator<Item = &'s TrajectorySample>) -> f64 {
        samples
            .flat_map(|s| {
                let centres = self.centres(&s.points, &s.normals);
                self.fingers
                    .iter()
                    .zip(centres)
                    .zip(&s.joints)
                    .map(|((&f, c), q)| (self.hand.fingertip_in_world(&s.palm, f, q) - c).norm())
                    .collect::<Vec<_>>()
            })
            .fold(0.0, f64::max)
    }

    /// The fingertip centres on touch points `points` (m) with outward normals `normals`: the
    /// fingertip radius off them.
    fn centres(&self, points: &[Vec3], normals: &[Vec3]) -> Vec<Vec3> {
        fingertip_centres(points, normals, self.hand.fingertip_radius)
    }

    /// Generates every segment whose four control points are known.
    fn emit(&mut self) {
        let per = self.params.samples_per_step.max(1);
        while self.next_segment + 4 <= self.control.len() {
            for k in 0..per {
                self.queue(self.next_segment, k as f64 / per as f64);
            }
            self.next_segment += 1;
        }
    }

    /// Queues the sample at `s` of segment `segment` (`batch.rs`), its newest via point as a
    /// sample made now would have it.
    fn queue(&mut self, segment: usize, s: f64) {
        let via = self.newest_via();
        self.queued.push(batch::Queued {
            segment,
            s,
            via,
            halvings: 0,
        });
    }

    /// The newest via point of a sample made now: segment j's newest control point, j + 3, is
    /// via point j + 1 (the first via point is taken three times); the final point's copies are
    /// not via points.
    fn newest_via(&self) -> usize {
        (self.next_segment + 1).min(self.vias.saturating_sub(1))
    }

    /// The sample with touch points `points` (m) offset `offset` (m) along `normals`, the palm
    /// at `palm`: every grasping finger's IK from the previous sample.
    fn solve(
        &mut self,
        points: Vec<Vec3>,
        normals: Vec<Vec3>,
        offset: f64,
        palm: Isometry3<f64>,
    ) -> TrajectorySample {
        // from the previous sample (see `follow`), the first from the joints given
        let centres = self.centres(&points, &normals);
        let mut worst: f64 = 0.0;
        for (k, centre) in centres.iter().enumerate() {
            let f = self.fingers[k];
            let sol = self.follow_centre(f, &palm, centre, &self.joints[f]);
            worst = worst.max(sol.residual);
            self.joints[f] = sol.q;
        }
        self.max_residual = self.max_residual.max(worst);
        let joints = self
            .fingers
            .iter()
            .map(|&f| self.joints[f].clone())
            .collect();
        let via = self.newest_via();
        TrajectorySample {
            t: 0.0,
            points,
            normals,
            joints,
            offset,
            palm,
            via,
        }
    }
}

#[cfg(test)]
mod tests;

//! The hand's planned motion up to the closed grasp, as the simulation follows it: per sample,
//! its time, every fingertip centre and (for the whole-hand option) every finger link's
//! segment, all in the world frame (m).

use nalgebra::{DVector, Isometry3, Vector3};
use pvgrasp::hand::{capsules, Hand};
use pvgrasp::trajectory::Trajectory;

/// A finger link's axis segment (m, world frame) and radius (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Link {
    pub a: Vector3<f64>,
    pub b: Vector3<f64>,
    pub radius: f64,
}

/// The planned approach and closing (see the module documentation).
#[derive(Clone, Debug, PartialEq)]
pub struct HandPath {
    /// Sample times (s, increasing, from 0).
    pub times: Vec<f64>,
    /// Per sample, per finger: the fingertip centre (m).
    pub fingertips: Vec<Vec<Vector3<f64>>>,
    /// Per sample, per finger: its links, fingertip excluded (empty without links).
    pub links: Vec<Vec<Vec<Link>>>,
    /// Per sample, the palm pose (palm → world).
    pub palms: Vec<Isometry3<f64>>,
    /// When the closing starts (s): before it nothing should touch the object.
    pub closing_start: f64,
    /// The fingertip radius (m).
    pub fingertip_radius: f64,
}

impl HandPath {
    /// The path of `trajectory` for `hand`: the fingertips by forward kinematics of the planned
    /// joints. The approach (before `closing_start`) is compressed to at most `approach_time`
    /// seconds and the closing to at most `closing_time`: nothing touches before the closing,
    /// and the planned timing, made for a real hand's joint speeds, would only lengthen the
    /// simulation.
    pub fn from_trajectory(
        trajectory: &Trajectory,
        hand: &Hand,
        approach_time: f64,
        closing_time: f64,
    ) -> Self {
        let start = trajectory.samples.first().map_or(0.0, |s| s.t);
        let close = trajectory.closing_start;
        let end = trajectory.samples.last().map_or(0.0, |s| s.t);
        let a_scale = (approach_time / (close - start).max(1e-9)).min(1.0);
        let c_scale = (closing_time / (end - close).max(1e-9)).min(1.0);
        let time = |t: f64| {
            if t <= close {
                (t - start) * a_scale
            } else {
                (close - start) * a_scale + (t - close) * c_scale
            }
        };
        let mut path = HandPath {
            times: Vec::new(),
            fingertips: Vec::new(),
            links: Vec::new(),
            palms: Vec::new(),
            closing_start: time(close),
            fingertip_radius: hand.fingertip_radius,
        };
        for s in &trajectory.samples {
            let t = time(s.t);
            if path.times.last().is_some_and(|&last| t <= last) {
                continue;
            }
            path.times.push(t);
            path.palms.push(s.palm);
            path.fingertips.push(
                trajectory
                    .fingers
                    .iter()
                    .zip(&s.joints)
                    .map(|(&f, q)| hand.fingertip_in_world(&s.palm, f, q))
                    .collect(),
            );
            path.links.push(
                trajectory
                    .fingers
                    .iter()
                    .zip(&s.joints)
                    .map(|(&f, q)| links(hand, &s.palm, f, q))
                    .collect(),
            );
        }
        path
    }

    /// The time of the last sample (s): when the planned grasp is closed.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// The sample interval holding `t` and the weight of its second sample.
    fn locate(&self, t: f64) -> (usize, usize, f64) {
        let n = self.times.len();
        if n < 2 || t <= self.times[0] {
            return (0, 0, 0.0);
        }
        if t >= self.times[n - 1] {
            return (n - 1, n - 1, 0.0);
        }
        let k = self.times.partition_point(|&s| s <= t).clamp(1, n - 1);
        let (t0, t1) = (self.times[k - 1], self.times[k]);
        (k - 1, k, (t - t0) / (t1 - t0))
    }

    /// The fingertip centres at `t` (s), interpolated linearly between samples.
    pub fn fingertips_at(&self, t: f64) -> Vec<Vector3<f64>> {
        let (i, j, w) = self.locate(t);
        self.fingertips[i]
            .iter()
            .zip(&self.fingertips[j])
            .map(|(a, b)| a.lerp(b, w))
            .collect()
    }

    /// The links at `t` (s), interpolated linearly between samples (their lengths stay within
    /// the interpolation's error of the true ones).
    pub fn links_at(&self, t: f64) -> Vec<Vec<Link>> {
        let (i, j, w) = self.locate(t);
        self.links[i]
            .iter()
            .zip(&self.links[j])
            .map(|(la, lb)| {
                la.iter()
                    .zip(lb)
                    .map(|(x, y)| Link {
                        a: x.a.lerp(&y.a, w),
                        b: x.b.lerp(&y.b, w),
                        radius: x.radius,
                    })
                    .collect()
            })
            .collect()
    }
}

/// Finger `f`'s links at joints `q`, the palm at `palm`: its capsules but the fingertip sphere,
/// in the world frame.
fn links(hand: &Hand, palm: &Isometry3<f64>, f: usize, q: &DVector<f64>) -> Vec<Link> {
    capsules(hand, f, q)
        .into_iter()
        .filter(|c| (c.b - c.a).norm() > 1e-9)
        .map(|c| Link {
            a: (palm * nalgebra::Point3::from(c.a)).coords,
            b: (palm * nalgebra::Point3::from(c.b)).coords,
            radius: c.radius,
        })
        .collect()
}

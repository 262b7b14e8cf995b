//! The trajectory's timing (see the module docs): each segment by its own joint and fingertip
//! speeds, the time per unit of parameter a cubic B-spline of those times.

use super::{batch, spline, Trajectory, TrajectoryGenerator, TrajectorySample};

impl TrajectoryGenerator<'_> {
    /// The smallest time per unit of parameter that keeps `samples` (spaced `du` apart)
    /// within the joints' and fingertips' speed limits (s).
    fn time_needed<'a>(
        &self,
        samples: impl Iterator<Item = (&'a TrajectorySample, &'a TrajectorySample)>,
        du: f64,
    ) -> f64 {
        let mut need: f64 = 0.0;
        for (a, b) in samples {
            for (i, &f) in self.fingers.iter().enumerate() {
                for (k, joint) in self.hand.fingers[f].chain.actuated.iter().enumerate() {
                    if joint.velocity.is_finite() && joint.velocity > 0.0 {
                        let dq = (b.joints[i][k] - a.joints[i][k]).abs();
                        need = need.max(dq / (du * joint.velocity));
                    }
                }
                let dp = (b.points[i] - a.points[i]).norm();
                need = need.max(dp / (du * self.params.max_fingertip_speed));
            }
        }
        // the sampled differences see a little less than the curves' peak speeds
        need * 1.1
    }

    /// Times the approach samples and the closing samples (see the module docs).
    pub(super) fn time(mut self, closing: Vec<TrajectorySample>) -> Trajectory {
        // each segment's own time: Δ, or what its samples' speeds need
        let segments = self.approach.last().map_or(0, |p| p.u.floor() as usize + 1);
        let mut own = vec![self.params.step_time; segments];
        let du = 1.0 / self.params.samples_per_step.max(1) as f64;
        for w in self.approach.windows(2) {
            let j = w[0].u.floor() as usize;
            // the step into a sample halved k times: du / 2^k
            let step = du / batch::steps_in_one(w[1].halvings);
            let need = self.time_needed(std::iter::once((&w[0].sample, &w[1].sample)), step);
            own[j] = own[j].max(need);
        }
        // the time per unit of parameter: a cubic B-spline whose control values are the largest
        // own times within two segments, so that it is nowhere below a segment's own
        let control: Vec<f64> = (0..segments)
            .map(|j| {
                own[j.saturating_sub(2)..(j + 3).min(segments)]
                    .iter()
                    .fold(0.0, |a: f64, &b| a.max(b))
            })
            .collect();
        let rate = |u: f64| {
            let j = (u.floor().max(0.0) as usize).min(segments.saturating_sub(1));
            let at = |k: isize| control[(j as isize + k).clamp(0, segments as isize - 1) as usize];
            let w = spline::bspline_weights((u - j as f64).clamp(0.0, 1.0));
            w[0] * at(-1) + w[1] * at(0) + w[2] * at(1) + w[3] * at(2)
        };
        // the first sample held in full, if any
        let held = self
            .surface
            .as_ref()
            .filter(|_| self.params.hold_offset)
            .and_then(|(_, from)| self.approach.iter().position(|p| p.u >= from + 3.0));
        let mut samples: Vec<TrajectorySample> = Vec::with_capacity(self.approach.len());
        let mut t = 0.0;
        let mut before = None;
        // the samples moved, not copied (a thousand or more, each a few vectors)
        for p in std::mem::take(&mut self.approach) {
            if let Some(b) = before {
                t += (p.u - b) * 0.5 * (rate(b) + rate(p.u));
            }
            before = Some(p.u);
            samples.push(TrajectorySample { t, ..p.sample });
        }
        let step_time = own.iter().fold(self.params.step_time, |a, &b| a.max(b));
        let held_from = held.map(|k| samples[k].t);
        let closing_start = samples.last().map_or(0.0, |s| s.t);
        let dtau = 1.0 / closing.len().max(1) as f64;
        let joined: Vec<&TrajectorySample> = samples.last().into_iter().chain(&closing).collect();
        let closing_time = self
            .params
            .closing_time
            .max(self.time_needed(joined.windows(2).map(|w| (w[0], w[1])), dtau));
        let n = closing.len();
        samples.extend(
            closing
                .into_iter()
                .enumerate()
                .map(|(k, s)| TrajectorySample {
                    t: closing_start + closing_time * (k + 1) as f64 / n as f64,
                    ..s
                }),
        );
        Trajectory {
            fingers: self.fingers,
            samples,
            closing_start,
            step_time,
            max_ik_residual: self.max_residual,
            held_from,
        }
    }
}

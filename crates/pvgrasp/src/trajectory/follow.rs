//! Finger IK that follows a moving target continuously, sample after sample.
//!
//! Warm-started damped least squares alone ([`Chain::inverse`] from the previous sample) has two
//! ways to break a joint trajectory, both met on the corpus: a straight finger with its
//! flexion joints on their limits is at a singularity where the descent stalls (the fingertip
//! then trails its target by centimetres until it jumps to a bent solution), and near a
//! configuration where the abduction axis is ill-conditioned the descent swings a joint
//! across its range for a sub-millimetre move of the target. [`follow`] tries more starts in
//! those cases and keeps the solution nearest the previous joints.

use crate::hand::{Chain, IkOptions, IkSolution};
use crate::Vec3;
use nalgebra::DVector;

/// How far a joint may move between two samples before [`follow`] looks for a nearer solution
/// (rad, or m for a prismatic joint).
pub const JUMP: f64 = 0.25;

/// How far inside its limits a joint on a limit is moved for the second start (rad or m).
const NUDGE: f64 = 0.15;

/// IK of `chain`'s fingertip centre to `target` (m, palm frame) from `previous`, the joints of
/// the sample before, good when within `accept` (m). When the warm start misses by more or
/// moves a joint by more than [`JUMP`]: the same from `previous` with every joint within
/// [`NUDGE`] of a limit moved that far inside, and of the two the nearer `previous` that is
/// good; only when neither is good (or both jump), `opts.restarts` other starts too, and of all
/// the good ones the nearest `previous` (by the largest joint change), else the one with the
/// smallest residual.
pub fn follow(
    chain: &Chain,
    target: &Vec3,
    previous: &DVector<f64>,
    opts: &IkOptions,
    accept: f64,
) -> IkSolution {
    let once = IkOptions {
        restarts: 0,
        ..opts.clone()
    };
    let change = |s: &IkSolution| (&s.q - previous).amax();
    let good = |s: &IkSolution| s.residual <= accept;
    let first = chain.inverse(target, previous, &once);
    if good(&first) && change(&first) <= JUMP {
        return first;
    }
    let nudged = DVector::from_iterator(
        chain.dof(),
        previous.iter().zip(&chain.actuated).map(|(v, a)| {
            let (lo, hi) = a.bounded_range();
            if *v - lo < NUDGE {
                (lo + NUDGE).min(hi)
            } else if hi - *v < NUDGE {
                (hi - NUDGE).max(lo)
            } else {
                *v
            }
        }),
    );
    let mut found = vec![first, chain.inverse(target, &nudged, &once)];
    let nearest_good = |found: &[IkSolution], limit: f64| {
        found
            .iter()
            .filter(|s| good(s) && change(s) <= limit)
            .min_by(|a, b| change(a).total_cmp(&change(b)))
            .cloned()
    };
    if let Some(s) = nearest_good(&found, JUMP) {
        return s;
    }
    if opts.restarts > 0 {
        found.push(chain.inverse(target, previous, opts));
    }
    nearest_good(&found, f64::INFINITY).unwrap_or_else(|| {
        found
            .into_iter()
            .min_by(|a, b| a.residual.total_cmp(&b.residual))
            .expect("at least one solution")
    })
}

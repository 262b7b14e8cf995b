//! Where the palm goes for the closed hand (§VI, the trajectory's closing): the fingertips
//! from δ_f off the contacts onto them, each finger only continuing from the joints it has.

use super::{Hand, IkOptions};
use crate::Vec3;
use nalgebra::{DVector, Isometry3, Translation3, Unit, UnitQuaternion};

/// The palm from which the fingers `fingers` reach the fingertip centres `centres` (m, world
/// frame, in their order), starting from `palm` (palm → world) and each finger's entry of
/// `joints` (one per finger of the hand; IK without restarts: a restart would find a palm the
/// fingers reach only by changing branch during the closing). The palm moves (up to 3 cm) up to
/// 20 times against the fingers' mean shortfall, each move kept while the worst finger falls
/// less short; when a finger still misses by more than 1 mm, the same from the palm turned about
/// the approach axis by up to ±20° (2.5° steps), keeping the turn that reaches best. Returns the
/// palm and its worst finger's residual (m). The search ends early once the worst finger is
/// within `enough` (m; −∞ for the best palm): the worst residual only falls as it goes on, so
/// whether the best palm is within a tolerance is whether this one is (a start's climb is kept
/// only where the hand closes on it, and most that do close early).
pub fn closing_palm(
    hand: &Hand,
    fingers: &[usize],
    palm: &Isometry3<f64>,
    centres: &[Vec3],
    joints: &[DVector<f64>],
    enough: f64,
) -> (Isometry3<f64>, f64) {
    let axis = Unit::new_normalize(palm.rotation * hand.approach_axis);
    let shift = |rotation| closing_shift(hand, fingers, palm, rotation, centres, joints);
    let first = shift(palm.rotation);
    if first.1 <= 1e-3 {
        return first;
    }
    let turned = |k: i32| {
        let turn = UnitQuaternion::from_axis_angle(&axis, (2.5 * k as f64).to_radians());
        shift(turn * palm.rotation)
    };
    let turns: Vec<i32> = (-8..=8).filter(|&k| k != 0).collect();
    let found = turns_in_order(&turns, &turned, |done| take_turns(first, done, enough).1);
    take_turns(first, &found, enough).0
}

/// The turned palms `found` taken in order from `first` (a palm and its worst residual, m),
/// each kept where it reaches better, until one is within `enough` (m): the palm and residual,
/// and whether the search ends there.
fn take_turns(
    first: (Isometry3<f64>, f64),
    found: &[(Isometry3<f64>, f64)],
    enough: f64,
) -> ((Isometry3<f64>, f64), bool) {
    let (mut best, mut worst) = first;
    for &(moved, w) in found {
        if worst <= enough {
            return ((best, worst), true);
        }
        if w < worst - 1e-6 {
            (best, worst) = (moved, w);
        }
    }
    ((best, worst), worst <= enough)
}

/// `turned` of each of `turns`, in order, on a thread a core, each thread taking the next turn
/// left, until the turns done so far in order `settle` the search: those done in order (all of
/// them, or a run of them the search ends within). The same as one turn at a time, which the
/// bottle's k_cm = 0 Q1 trajectory's closing made in 15 ms on one core, no turn within reach.
fn turns_in_order(
    turns: &[i32],
    turned: &(dyn Fn(i32) -> (Isometry3<f64>, f64) + Sync),
    settle: impl Fn(&[(Isometry3<f64>, f64)]) -> bool + Sync,
) -> Vec<(Isometry3<f64>, f64)> {
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Mutex, OnceLock};
    let done: Vec<OnceLock<(Isometry3<f64>, f64)>> =
        turns.iter().map(|_| OnceLock::new()).collect();
    // the run of turns done in order, from the first
    let run =
        || -> Vec<(Isometry3<f64>, f64)> { done.iter().map_while(|d| d.get().copied()).collect() };
    let (stop, settling) = (AtomicBool::new(false), Mutex::new(()));
    crate::cores::each_on_cores(
        turns.len(),
        || (),
        |_, i| {
            // the turns left once the search is settled are passed over
            if stop.load(Ordering::Acquire) {
                return;
            }
            let _ = done[i].set(turned(turns[i]));
            // one thread at a time looks whether the run so far settles it
            let _guard = settling.lock().unwrap_or_else(|e| e.into_inner());
            if settle(&run()) {
                stop.store(true, Ordering::Release);
            }
        },
    );
    run()
}

/// The palm at `palm`'s origin with rotation `rotation`, moved against the fingers' mean
/// shortfall (see [`closing_palm`]), and its worst finger's residual (m).
fn closing_shift(
    hand: &Hand,
    fingers: &[usize],
    palm: &Isometry3<f64>,
    rotation: UnitQuaternion<f64>,
    centres: &[Vec3],
    joints: &[DVector<f64>],
) -> (Isometry3<f64>, f64) {
    let ik = IkOptions {
        restarts: 0,
        max_step: 0.05,
        ..IkOptions::default()
    };
    // the worst residual and the fingers' mean shortfall (world frame) with the palm at `at`
    let reach = |at: &Vec3| {
        let palm = Isometry3::from_parts(Translation3::from(*at), rotation);
        let mut joints = joints.to_vec();
        let (worst, short) = hand.reach(&palm, fingers, centres, &mut joints, &ik);
        (worst, short.iter().sum::<Vec3>() / fingers.len() as f64)
    };
    let start = palm.translation.vector;
    let mut at = start;
    let (mut worst, mut mean) = reach(&at);
    for _ in 0..20 {
        if worst <= 1e-4 {
            break;
        }
        let mut next = at - mean;
        if (next - start).norm() > 0.03 {
            next = start + (next - start) * (0.03 / (next - start).norm());
        }
        let (w, m) = reach(&next);
        if w >= worst {
            break;
        }
        (at, worst, mean) = (next, w, m);
    }
    (
        Isometry3::from_parts(Translation3::from(at), rotation),
        worst,
    )
}

#[cfg(test)]
mod tests {
    use super::{take_turns, turns_in_order};
    use crate::rng::SplitMix64;
    use nalgebra::{Isometry3, Translation3};

    /// The turns done on a thread a core and taken in order end where one turn at a time ends,
    /// on the same palm: residuals drawn at random, for limits from none reached to the first.
    #[test]
    fn turns_taken_in_order_on_threads_end_where_one_at_a_time_ends() {
        let mut rng = SplitMix64::new(11);
        for case in 0..200 {
            let turns: Vec<i32> = (-8..=8).filter(|&k| k != 0).collect();
            let residuals: Vec<f64> = turns.iter().map(|_| rng.next_f64() * 2e-3).collect();
            let enough = [f64::NEG_INFINITY, 2e-4, 5e-4, 1e-3][case % 4];
            let palm = |k: i32| {
                Isometry3::from_parts(Translation3::new(k as f64, 0.0, 0.0), Default::default())
            };
            let turned = |k: i32| {
                // a little work, so that the threads interleave
                std::thread::sleep(std::time::Duration::from_micros(20));
                (palm(k), residuals[(k + 8 - i32::from(k > 0)) as usize])
            };
            let scan = |found: &[(Isometry3<f64>, f64)]| take_turns((palm(0), 3e-3), found, enough);
            // one turn at a time
            let all: Vec<_> = turns.iter().map(|&k| turned(k)).collect();
            let one_at_a_time = scan(&all).0;
            let found = turns_in_order(&turns, &turned, |done| scan(done).1);
            assert!(!found.is_empty() && found.len() <= turns.len());
            assert_eq!(scan(&found).0, one_at_a_time, "case {case}");
            if enough == f64::NEG_INFINITY {
                assert_eq!(
                    found.len(),
                    turns.len(),
                    "every turn is done without a limit"
                );
            }
        }
    }
}

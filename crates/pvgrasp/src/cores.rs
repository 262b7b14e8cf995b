//! Work shared out on a thread per core, each thread taking the next item left in order: the
//! planner's climbs from its starts, the chosen climb's via points move by move, the closing
//! palm's turns, and the trajectory's residual measured again after a bridged flip.
//!
//! On threads of their own, not on rayon's pool: the parallel pipeline (and `eval`'s objects)
//! may hold every worker of the pool blocked on a planner's thread, and a parallel iterator
//! there could wait on itself.

use std::sync::atomic::{AtomicUsize, Ordering};

/// `work(state, i)` for every i in 0..`count`, on as many threads as there are cores (no more
/// than `count`), each thread with a `state` of its own made by `state()`; the results in the
/// order of i, whichever thread made them. One thread: here, in order.
pub(crate) fn each_on_cores<S, T: Send>(
    count: usize,
    state: impl Fn() -> S + Sync,
    work: impl Fn(&mut S, usize) -> T + Sync,
) -> Vec<T> {
    let threads = std::thread::available_parallelism()
        .map_or(1, |n| n.get())
        .clamp(1, count.max(1));
    if threads == 1 {
        let mut s = state();
        return (0..count).map(|i| work(&mut s, i)).collect();
    }
    let next = AtomicUsize::new(0);
    let mut done: Vec<(usize, T)> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|_| {
                scope.spawn(|| {
                    let mut s = state();
                    let mut mine = Vec::new();
                    loop {
                        let i = next.fetch_add(1, Ordering::Relaxed);
                        if i >= count {
                            break mine;
                        }
                        mine.push((i, work(&mut s, i)));
                    }
                })
            })
            .collect();
        handles
            .into_iter()
            .flat_map(|h| h.join().unwrap_or_else(|e| std::panic::resume_unwind(e)))
            .collect()
    });
    done.sort_by_key(|(i, _)| *i);
    done.into_iter().map(|(_, t)| t).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every item is worked once, the results come in order, and each thread keeps a state of
    /// its own: no more states are made than there are threads, and each state sees its
    /// items one after another.
    #[test]
    fn every_item_is_worked_once_and_the_results_come_in_order() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        for count in [0, 1, 2, 7, 100] {
            let made = AtomicUsize::new(0);
            let out = each_on_cores(
                count,
                || (made.fetch_add(1, Ordering::Relaxed), 0usize),
                |(id, seen), i| {
                    *seen += 1;
                    (i * i, *id, *seen)
                },
            );
            assert_eq!(out.len(), count);
            for (i, (sq, _, _)) in out.iter().enumerate() {
                assert_eq!(*sq, i * i);
            }
            let states = made.load(Ordering::Relaxed);
            assert!(
                states <= cores.min(count.max(1)),
                "{states} states for {count}"
            );
            // each state's counts run 1, 2, 3, … over its items, in the order it took them
            for id in 0..states {
                let mut seen: Vec<usize> = out
                    .iter()
                    .filter(|(_, s, _)| *s == id)
                    .map(|(_, _, n)| *n)
                    .collect();
                seen.sort_unstable();
                assert!(
                    seen.iter().enumerate().all(|(k, n)| *n == k + 1),
                    "{seen:?}"
                );
            }
        }
    }
}

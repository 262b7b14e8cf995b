//! What is known of the ε of grasps already measured, shared by searches that meet the same
//! grasps: the ascent's climbs from every start on one surface (`planner::starts`), of which
//! several end at one grasp and measure the same trials round it again (on the teddy's
//! k_cm = 1 Q3 climbs, 378 of 824 hulls, 12 of 40 ms, counted with temporary counters in `plan`
//! of `demo`'s teddy views).
//!
//! A grasp is known by the bits of its contacts and normals (the cone wrenches are made from
//! them alone, about one centre of mass with one ρ and one friction model: one memo serves
//! one set of those). An answer of `Cuts::epsilon_above` for one floor answers it for
//! another where it can: ε itself says whether any floor is beaten; "not
//! above t" says that no floor at or above t is. Otherwise the grasp is measured again. The
//! answers are those of measuring every time, to the bit: the least offset found is the same
//! whatever the floor (`hull::least_offset_above` grows the hull in one order, and a floor
//! only stops it sooner).

use super::support::Cuts;
use crate::Vec3;
use std::collections::HashMap;
use std::sync::Mutex;

/// What a measurement showed of a grasp's ε.
#[derive(Clone, Copy, Debug)]
enum Known {
    /// ε itself.
    Exact(f64),
    /// ε is at or below this (a floor it did not beat).
    AtMost(f64),
}

impl Known {
    /// What this and `learnt` tell together: ε itself if either has it; of two "not above",
    /// the higher floor.
    fn with(self, learnt: Known) -> Known {
        match (self, learnt) {
            (Known::Exact(e), _) | (_, Known::Exact(e)) => Known::Exact(e),
            (Known::AtMost(a), Known::AtMost(b)) => Known::AtMost(a.max(b)),
        }
    }
}

/// The memo (see the module documentation); `Sync`, for the climbs' threads.
#[derive(Debug, Default)]
pub struct EpsilonMemo {
    known: Mutex<HashMap<Vec<u64>, Known>>,
}

impl EpsilonMemo {
    /// `cuts.epsilon_above(&wrenches(), floor)` for the grasp with contacts at `positions` (m)
    /// and outward normals `normals`, answered from an earlier measurement of the same grasp
    /// where that tells (`wrenches` is then not called); `None` as well where the wrenches
    /// cannot be made.
    pub fn epsilon_above<E>(
        &self,
        positions: &[Vec3],
        normals: &[Vec3],
        floor: f64,
        cuts: &mut Cuts,
        wrenches: impl FnOnce() -> Result<Vec<[f64; 6]>, E>,
    ) -> Option<f64> {
        let key: Vec<u64> = positions
            .iter()
            .chain(normals)
            .flat_map(|v| v.iter().map(|x| x.to_bits()))
            .collect();
        let known = self.lock().get(&key).copied();
        match known {
            Some(Known::Exact(e)) => return (e > floor).then_some(e),
            Some(Known::AtMost(t)) if t <= floor => return None,
            _ => {}
        }
        let answer = wrenches().ok().and_then(|w| cuts.epsilon_above(&w, floor));
        let learnt = match answer {
            Some(e) => Known::Exact(e),
            None => Known::AtMost(floor),
        };
        self.lock()
            .entry(key)
            .and_modify(|k| *k = k.with(learnt))
            .or_insert(learnt);
        answer
    }

    /// How many grasps it knows something of.
    pub fn len(&self) -> usize {
        self.lock().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn lock(&self) -> std::sync::MutexGuard<'_, HashMap<Vec<u64>, Known>> {
        // a climb that panicked leaves only answers that were whole
        self.known.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::{cone_wrenches, epsilon_above, QualityOptions};
    use crate::rng::SplitMix64;

    fn unit(rng: &mut SplitMix64) -> Vec3 {
        loop {
            let v =
                Vec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 2.0 - Vec3::repeat(1.0);
            if let Some(u) = v.try_normalize(1e-3) {
                return u;
            }
        }
    }

    /// Over random grasps asked again and again at random floors, the memo answers as a
    /// measurement each time would, and measures only where what it knows does not tell.
    #[test]
    fn the_memo_answers_as_measuring_every_time_would() {
        let mut rng = SplitMix64::new(17);
        let opts = QualityOptions::default();
        let c = Vec3::zeros();
        let grasps: Vec<(Vec<Vec3>, Vec<Vec3>)> = (0..12)
            .map(|_| {
                let p: Vec<Vec3> = (0..3).map(|_| unit(&mut rng) * 0.05).collect();
                // normals outward-ish, so that many grasps hold and some do not
                let n: Vec<Vec3> = p
                    .iter()
                    .map(|q| (q.normalize() + unit(&mut rng) * 0.2).normalize())
                    .collect();
                (p, n)
            })
            .collect();
        // each grasp's ε, about which the floors are drawn
        let eps: Vec<f64> = grasps
            .iter()
            .map(|(p, n)| crate::quality::epsilon(&cone_wrenches(p, n, &c, 0.05, &opts).unwrap()))
            .collect();
        assert!(eps.iter().filter(|&&e| e > 0.0).count() >= 4, "{eps:?}");
        let memo = EpsilonMemo::default();
        let mut cuts = Cuts::default();
        let (mut measured, mut asked, mut held) = (0, 0, 0);
        let (mut exact, mut refused) = (vec![false; grasps.len()], vec![None; grasps.len()]);
        for _ in 0..400 {
            let g = (rng.next_f64() * grasps.len() as f64) as usize % grasps.len();
            let (p, n) = &grasps[g];
            let floor = eps[g] * (rng.next_f64() * 2.0) + (rng.next_f64() - 0.5) * 0.01;
            let direct = epsilon_above(&cone_wrenches(p, n, &c, 0.05, &opts).unwrap(), floor);
            let mut called = false;
            let got = memo.epsilon_above(p, n, floor, &mut cuts, || {
                called = true;
                cone_wrenches(p, n, &c, 0.05, &opts)
            });
            assert_eq!(
                got.map(f64::to_bits),
                direct.map(f64::to_bits),
                "floor {floor}"
            );
            // once ε is known, and at or below a floor once refused, never measured again
            let known = exact[g] || refused[g].is_some_and(|t| floor >= t);
            assert!(!(called && known), "grasp {g} measured again at {floor}");
            exact[g] |= got.is_some();
            if got.is_none() {
                refused[g] = Some(refused[g].map_or(floor, |t: f64| t.max(floor)));
            }
            measured += usize::from(called);
            held += usize::from(direct.is_some());
            asked += 1;
        }
        assert_eq!(memo.len(), grasps.len());
        assert!(
            held > 20 && held < asked - 20,
            "{held} of {asked} above their floor"
        );
        assert!(measured < asked / 2, "measured {measured} of {asked}");
    }
}

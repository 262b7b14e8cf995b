//! Stage 4 of the global search (see the module documentation): the refinement of the best
//! grasps met, and of the best of those apart from one another, over the membrane's grid.

use super::compare::largest_nearest_distance;
use super::{GlobalOptions, Measure, Scored, SearchInput, NEAR_OPTIMUM, REFINED};
use crate::planner::stage_moves;
use crate::quality::hull::convex_hull;
use crate::quality::{bound_directions, cone_wrenches};
use crate::Vec3;
use rayon::prelude::*;

/// Seeds of the refinement closer than this to a better one (m, the largest distance from one
/// of a grasp's contacts to the nearest of the other's: d_M) are left for farther ones.
pub(super) const SEED_SEPARATION: f64 = 0.01;

/// The best of the refined grasps `refined` (of equal values, the lower points first), and the
/// contacts (m) of the others within `NEAR_OPTIMUM` of its value, best first, each set of
/// contacts once and not the best's (whichever fingers take them).
pub(super) fn best_and_near(
    input: &SearchInput,
    mut refined: Vec<Scored>,
) -> Option<(Scored, Vec<Vec<Vec3>>)> {
    refined.sort_by(|a, b| {
        b.value
            .total_cmp(&a.value)
            .then_with(|| a.points.cmp(&b.points))
    });
    let mut refined = refined.into_iter();
    let best = refined.next()?;
    let sorted = |points: &[usize]| {
        let mut p = points.to_vec();
        p.sort_unstable();
        p
    };
    let mut seen = vec![sorted(&best.points)];
    let least = best.value - NEAR_OPTIMUM * best.value.abs();
    let near = refined
        .take_while(|s| s.value >= least)
        .filter(|s| {
            let key = sorted(&s.points);
            let new = !seen.contains(&key);
            if new {
                seen.push(key);
            }
            new
        })
        .map(|s| input.contacts(&s.points).0)
        .collect();
    Some((best, near))
}

/// The seeds of the refinement from `met` (best first): the `REFINED` best grasps, and the
/// `REFINED` best of those farther than `SEED_SEPARATION` from every better one of them.
/// Grasps met near one another mostly climb to one optimum; the seeds apart climb to others
/// (the teddy's k_cm = 1 Q1 optimum 0.6199 → 0.6641), the best ones keep what they found.
pub(super) fn seeds(input: &SearchInput, met: Vec<Scored>) -> Vec<Scored> {
    // each seed of the spread with its contacts (m)
    let mut spread: Vec<(usize, Vec<Vec3>)> = Vec::new();
    for (i, s) in met.iter().enumerate() {
        if spread.len() == REFINED {
            break;
        }
        let contacts: Vec<Vec3> = s
            .points
            .iter()
            .map(|&k| input.surface.positions[k])
            .collect();
        if spread
            .iter()
            .all(|(_, c)| largest_nearest_distance(&contacts, c) > SEED_SEPARATION)
        {
            spread.push((i, contacts));
        }
    }
    met.into_iter()
        .enumerate()
        .filter(|(i, _)| *i < REFINED || spread.iter().any(|(c, _)| c == i))
        .map(|(_, s)| s)
        .collect()
}

/// Moves one contact at a time to a grid point of its ring (Fig. 7) while the measure improves
/// and the grasp stays feasible (the order and the c_m constraint kept) — when no move one ring
/// out improves it, two contacts at once within one ring (up to `refine_pair_ring`), then the
/// points two rings out, and so on up to `refine_rings` (as the local ascent climbs); at most
/// 500 moves. Each trial's hand is fitted from the grasp refined (`FitFrom::at`), as the local
/// climb's IK starts from the grasp before: from the hand preshape, fits missed grasps next to
/// the optimum that the climb from it took (see `compare`).
pub(super) fn refine(
    input: &SearchInput,
    opts: &GlobalOptions,
    mut best: Scored,
) -> (Scored, usize) {
    let mut moves = 0;
    let (mut ring_out, mut pairs) = (1, false);
    while opts.refine && moves < 500 {
        let trials = refinement_trials(input, opts, &best.points, ring_out, pairs);
        match best_fitting(input, opts, trials, &best) {
            Some(s) => {
                best = s;
                moves += 1;
                (ring_out, pairs) = (1, false);
            }
            None if !pairs && ring_out <= opts.refine_pair_ring => pairs = true,
            None if ring_out < opts.refine_rings => (ring_out, pairs) = (ring_out + 1, false),
            None => break,
        }
    }
    (best, moves)
}

/// The grasps one stage of the refinement tries from `points` (see [`refine`]): each contact
/// moved to a point of its ring `ring_out`, or with `pairs` every two within `ring_out` rings;
/// the fingers' cyclic order and the plane constraints kept.
pub(super) fn refinement_trials(
    input: &SearchInput,
    opts: &GlobalOptions,
    points: &[usize],
    ring_out: usize,
    pairs: bool,
) -> Vec<Vec<usize>> {
    stage_moves(&input.surface.grid, points, ring_out, pairs)
        .into_iter()
        .map(|m| {
            let mut p = points.to_vec();
            for &(i, k) in m.iter() {
                p[i] = k;
            }
            p
        })
        .filter(|p| {
            input.ordered(p).is_some_and(|o| {
                // the same cyclic order
                let at = o.iter().position(|&k| k == p[0]).unwrap_or(0);
                (0..p.len()).all(|i| o[(at + i) % p.len()] == p[i])
            }) && input.through_center(p, opts)
        })
        .collect()
}

/// Of `trials` (grid points, the fingers' order), the one of the highest measure above that
/// of `best` that the hand fits (of equal ones the lowest points): the trials ranked by the
/// measure's upper bound (for Q3 the support function over the facet normals of `best`'s hull,
/// which a move of one or two contacts barely changes), then measured and checked for the hand
/// a batch at a time until the next bound is below the best found.
pub(super) fn best_fitting(
    input: &SearchInput,
    opts: &GlobalOptions,
    trials: Vec<Vec<usize>>,
    best: &Scored,
) -> Option<Scored> {
    let directions = match opts.measure {
        Measure::Q3 => {
            let (p, n) = input.contacts(&best.points);
            cone_wrenches(
                &p,
                &n,
                &input.center_of_mass,
                input.max_radius,
                &opts.quality,
            )
            .ok()
            .and_then(|w| convex_hull(&w).ok())
            .map_or_else(bound_directions, |f| f.iter().map(|f| f.normal).collect())
        }
        _ => Vec::new(),
    };
    let mut ranked: Vec<(f64, Vec<usize>)> = trials
        .into_par_iter()
        .map(|p| (input.bound_above(&p, opts, &directions, best.value), p))
        .filter(|(b, _)| *b > best.value)
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(&b.1)));
    let batch = 4 * rayon::current_num_threads().max(1);
    let mut found: Option<Scored> = None;
    for chunk in ranked.chunks(batch) {
        let floor = found.as_ref().map_or(best.value, |f| f.value);
        if chunk[0].0 < floor {
            break;
        }
        let scored: Vec<Scored> = chunk
            .par_iter()
            .filter_map(|(bound, p)| {
                // (of equal values the lowest points are kept); measured once (Q1 and Q2 are
                // their own bound, already above the grasp refined), then the hand
                let value = match opts.measure {
                    Measure::Q3 => input.value_above(p, opts, best.value)?,
                    Measure::Q1 | Measure::Q2 => *bound,
                };
                (value >= floor).then_some(())?;
                let hand = input.hand_at(p, opts, Some(best))?;
                Some(Scored {
                    points: p.clone(),
                    value,
                    hand,
                })
            })
            .collect();
        for s in scored {
            let better = found
                .as_ref()
                .is_none_or(|f| s.value > f.value || (s.value == f.value && s.points < f.points));
            if better {
                found = Some(s);
            }
        }
    }
    found
}

//! The trials of one stage of a hill climb over the membrane's grid (the local ascent's and the
//! global search's refinement): which contacts move to which grid points.

use crate::membrane::Grid;

/// The moves of one trial: contact i to grid point k, for one contact or two at once (a pair
/// move). Ordered as the slice of its moves; a plain value (the climbs make hundreds a stage,
/// and a `Vec` each was most of the stage's making).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Moves {
    len: u8,
    moves: [(usize, usize); 2],
}

impl Moves {
    /// Contact `i` to grid point `k`.
    pub(crate) fn one(i: usize, k: usize) -> Self {
        Self {
            len: 1,
            moves: [(i, k), (0, 0)],
        }
    }

    /// Contact `i` to grid point `k` and contact `j` to grid point `l`, at once.
    pub(crate) fn two((i, k): (usize, usize), (j, l): (usize, usize)) -> Self {
        Self {
            len: 2,
            moves: [(i, k), (j, l)],
        }
    }
}

impl std::ops::Deref for Moves {
    type Target = [(usize, usize)];
    fn deref(&self) -> &Self::Target {
        &self.moves[..self.len as usize]
    }
}

impl Ord for Moves {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        (**self).cmp(&**other)
    }
}

impl PartialOrd for Moves {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

/// The moves of one stage of a climb from the contacts at grid points `at`: with `pairs`
/// false, each contact to each point of its ring `ring_out` (of `grid`); with `pairs`, every two
/// contacts at once, each to a point within `ring_out` rings and at least one of them exactly
/// `ring_out` out (the nearer pairs were tried at the stages before). No two contacts on one
/// point.
pub(crate) fn stage_moves(grid: &Grid, at: &[usize], ring_out: usize, pairs: bool) -> Vec<Moves> {
    // whether no other contact is at grid point k (contact i moving there)
    let vacant = |i: usize, k: usize| !at.iter().enumerate().any(|(j, &a)| j != i && a == k);
    if !pairs {
        return (0..at.len())
            .flat_map(|i| {
                grid.ring_at(at[i], ring_out)
                    .into_iter()
                    .filter(move |&k| vacant(i, k))
                    .map(move |k| Moves::one(i, k))
            })
            .collect();
    }
    // each contact's points within `ring_out` rings, with their ring
    let within: Vec<Vec<(usize, usize)>> = at
        .iter()
        .map(|&a| {
            grid.rings_within(a, ring_out)
                .into_iter()
                .enumerate()
                .flat_map(|(r, ring)| ring.into_iter().map(move |k| (r + 1, k)))
                .collect()
        })
        .collect();
    let mut moves = Vec::new();
    for i in 0..at.len() {
        for j in i + 1..at.len() {
            moves.reserve(within[i].len() * within[j].len());
            for &(ri, ki) in &within[i] {
                if !vacant(i, ki) {
                    continue;
                }
                for &(rj, kj) in &within[j] {
                    if ri.max(rj) == ring_out && kj != ki && vacant(j, kj) {
                        moves.push(Moves::two((i, ki), (j, kj)));
                    }
                }
            }
        }
    }
    moves
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::membrane::GridPoint;

    #[test]
    fn moves_order_as_their_slices_and_a_stage_puts_no_two_contacts_on_one_point() {
        let a = Moves::one(1, 7);
        let b = Moves::two((1, 7), (2, 3));
        let c = Moves::two((0, 9), (2, 3));
        for (x, y) in [(a, b), (b, c), (a, c), (b, b)] {
            assert_eq!(x.cmp(&y), (*x).cmp(&*y));
            assert_eq!(y.cmp(&x), (*y).cmp(&*x));
        }
        assert_eq!(&*b, &[(1, 7), (2, 3)]);
        let grid = Grid::new(39, 39);
        let at: Vec<usize> = [(5, 10), (6, 10), (20, 12)]
            .map(|(i, j)| grid.index(GridPoint::Grid { i, j }).unwrap())
            .to_vec();
        for ring_out in 1..=3 {
            let ones = stage_moves(&grid, &at, ring_out, false);
            // contacts 0 and 1 are neighbours: each ring of one holds the other's point
            let expected: usize = (0..3)
                .map(|i| {
                    let ring = grid.ring_at(at[i], ring_out);
                    ring.iter().filter(|k| !at.contains(k)).count()
                })
                .sum();
            assert_eq!(ones.len(), expected);
            let pairs = stage_moves(&grid, &at, ring_out, true);
            assert!(!pairs.is_empty());
            for m in ones.iter().chain(&pairs) {
                let mut end = at.clone();
                for &(i, k) in m.iter() {
                    end[i] = k;
                }
                let mut distinct = end.clone();
                distinct.sort_unstable();
                distinct.dedup();
                assert_eq!(distinct.len(), end.len(), "{m:?} from {at:?}");
            }
            // a pair reaches out exactly `ring_out` with one of its contacts at least
            for m in &pairs {
                assert!(m
                    .iter()
                    .any(|&(i, k)| grid.ring_at(at[i], ring_out).contains(&k)));
            }
        }
    }
}

//! [`support_bound`](super::support_bound) kept contact by contact: for a search that moves one
//! or two contacts of a grasp at a time (the local ascent), the bound of each trial costs only
//! the moved contacts' wrenches against the directions, the others' maxima being kept.

/// The dot product of two wrenches, summed in the order `support_bound` sums it (so that both
/// give the same bits).
pub(super) fn dot6(u: &[f64; 6], x: &[f64; 6]) -> f64 {
    (0..6).map(|k| u[k] * x[k]).sum::<f64>()
}

/// The largest support of each contact's wrenches along each of `directions`.
pub struct ContactSupport {
    directions: Vec<[f64; 6]>,
    /// `maxima[d][c]`: max over contact c's wrenches w of directions[d] · w.
    maxima: Vec<Vec<f64>>,
    /// `others[d][c]`: max over the contacts but c of `maxima[d]` (a one-contact trial's kept
    /// support, made once per grasp instead of once per trial and direction).
    others: Vec<Vec<f64>>,
}

impl ContactSupport {
    /// The supports of `wrenches` (the cone wrenches of a grasp, contact by contact, `edges`
    /// each: `cone_wrenches`) along the unit 6-vectors `directions`.
    pub fn new(wrenches: &[[f64; 6]], edges: usize, directions: Vec<[f64; 6]>) -> Self {
        let maxima = directions
            .iter()
            .map(|u| {
                wrenches
                    .chunks(edges.max(1))
                    .map(|c| {
                        c.iter()
                            .map(|x| dot6(u, x))
                            .fold(f64::NEG_INFINITY, f64::max)
                    })
                    .collect()
            })
            .collect::<Vec<Vec<f64>>>();
        let others = maxima
            .iter()
            .map(|row| (0..row.len()).map(|c| kept_max(row, |i| i == c)).collect())
            .collect();
        Self {
            directions,
            maxima,
            others,
        }
    }

    /// `support_bound` of the grasp with each contact `i` of `moved` given the wrenches `w`
    /// instead of its own — min over the directions u of the largest u · w of all contacts —
    /// when it is above `floor`; `None` as soon as one direction's support is at or below it
    /// (a search that only wants trials whose bound beats a floor; with the directions in the
    /// order of their hull facets' offsets, lowest first — `new` keeps the order given — the
    /// refusals come after a few; `floor` = −∞ for the bound itself).
    pub fn bound_above(&self, moved: &[(usize, &[[f64; 6]])], floor: f64) -> Option<f64> {
        let mut least = f64::INFINITY;
        for ((u, row), others) in self.directions.iter().zip(&self.maxima).zip(&self.others) {
            let kept = match moved {
                [(i, _)] => others
                    .get(*i)
                    .copied()
                    .unwrap_or_else(|| kept_max(row, |_| false)),
                _ => kept_max(row, |c| moved.iter().any(|(i, _)| *i == c)),
            };
            // the support here is at least the kept contacts': when that is no lower than
            // the least so far (and above the floor) this direction changes nothing, and the
            // moved contacts' wrenches need not be measured against it
            if kept >= least && kept > floor {
                continue;
            }
            let h = moved
                .iter()
                .flat_map(|(_, w)| w.iter())
                .map(|x| dot6(u, x))
                .fold(kept, f64::max);
            if h <= floor {
                return None;
            }
            least = least.min(h);
        }
        Some(least)
    }
}

/// The largest of `row` but at the contacts `moved` says (−∞ if none is left; a maximum, so
/// the same whichever contacts are left out first).
fn kept_max(row: &[f64], moved: impl Fn(usize) -> bool) -> f64 {
    row.iter()
        .enumerate()
        .filter(|&(c, _)| !moved(c))
        .map(|(_, &m)| m)
        .fold(f64::NEG_INFINITY, f64::max)
}

/// A cut's support must lie this far below the floor to refuse a trial (the hull's own
/// rounding is some 1e-11 of the wrenches' scale).
const CUT_MARGIN: f64 = 1e-9;

/// `epsilon_above` for a search that asks it of many similar grasps (the ascent's trials): the
/// normals of the facets at which earlier hulls were given up are kept, and a grasp whose
/// support along one of them is at or below the floor is refused without a hull — that
/// facet's support bounds ε from above as any direction's does. The same answers as
/// `epsilon_above`: on the teddy's Q3 climbs from ten starts, 1,007 of the 1,328 hulls that
/// only showed a trial no better were refused so (each climb keeping its own; 321 normals in all).
#[derive(Clone, Debug, Default)]
pub struct Cuts {
    normals: Vec<[f64; 6]>,
}

impl Cuts {
    /// `quality::epsilon_above(wrenches, floor)`, refused first by the kept normals (the
    /// newest first); a hull given up keeps the normal of the facet it was given up at.
    pub fn epsilon_above(&mut self, wrenches: &[[f64; 6]], floor: f64) -> Option<f64> {
        let cut = |u: &[f64; 6]| wrenches.iter().all(|x| dot6(u, x) <= floor - CUT_MARGIN);
        if self.normals.iter().rev().any(cut) {
            return None;
        }
        let found = super::hull::least_offset_above(wrenches, floor).ok()?;
        if let super::hull::Least::Below(facet) = &found {
            self.normals.push(facet.normal);
        }
        found.offset()
    }

    /// How many normals are kept.
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::{
        bound_directions, cone_wrenches, epsilon_above, support_bound, QualityOptions,
    };
    use crate::rng::SplitMix64;
    use crate::Vec3;

    /// On random grasps of 3 and 4 contacts, each contact and each pair of contacts moved to
    /// random points: the kept bound equals `support_bound` of the moved grasp's wrenches, to
    /// the bit.
    #[test]
    fn the_kept_bound_is_support_bound_of_the_moved_grasp() {
        let mut rng = SplitMix64::new(7);
        let mut point = || Vec3::new(rng.next_f64(), rng.next_f64(), rng.next_f64()) * 0.1;
        let opts = QualityOptions::default();
        let c = Vec3::new(0.05, 0.05, 0.05);
        let directions = bound_directions();
        for n in [3, 4] {
            for _ in 0..20 {
                let p: Vec<Vec3> = (0..n).map(|_| point()).collect();
                let v: Vec<Vec3> = p.iter().map(|q| q - c).collect();
                let w = cone_wrenches(&p, &v, &c, 0.1, &opts).unwrap();
                let support = ContactSupport::new(&w, opts.cone_edges, directions.clone());
                let unbounded = f64::NEG_INFINITY;
                assert_eq!(
                    support.bound_above(&[], unbounded),
                    Some(support_bound(&w, &directions))
                );
                let (q1, q2) = (point(), point());
                for i in 0..n {
                    for j in i..n {
                        let (mut pm, mut vm) = (p.clone(), v.clone());
                        (pm[i], vm[i]) = (q1, q1 - c);
                        if j != i {
                            (pm[j], vm[j]) = (q2, q2 - c);
                        }
                        let full = cone_wrenches(&pm, &vm, &c, 0.1, &opts).unwrap();
                        let own = |k: usize| &full[k * opts.cone_edges..(k + 1) * opts.cone_edges];
                        let moved: Vec<(usize, &[[f64; 6]])> = if j == i {
                            vec![(i, own(i))]
                        } else {
                            vec![(i, own(i)), (j, own(j))]
                        };
                        assert_eq!(
                            support.bound_above(&moved, unbounded),
                            Some(support_bound(&full, &directions)),
                            "{n} contacts, {i} and {j} moved"
                        );
                    }
                }
            }
        }
    }

    /// A grasp of 4 contacts on a sphere with one contact moved about, against floors round
    /// its ε: the cuts answer as `epsilon_above` does, each time, and refuse some trials
    /// without a hull (fewer normals kept than trials refused).
    #[test]
    fn cuts_answer_as_epsilon_above() {
        let mut rng = SplitMix64::new(3);
        let opts = QualityOptions::default();
        let c = Vec3::zeros();
        let mut cuts = Cuts::default();
        let base: Vec<Vec3> = vec![
            Vec3::new(1.0, 0.0, 0.2),
            Vec3::new(-0.5, 0.8, -0.1),
            Vec3::new(-0.5, -0.8, 0.1),
            Vec3::new(0.0, 0.1, -1.0),
        ];
        let scaled = |p: &[Vec3]| p.iter().map(|q| q * 0.05).collect::<Vec<Vec3>>();
        let at_base = scaled(&base);
        let w = cone_wrenches(&at_base, &at_base, &c, 0.05, &opts).unwrap();
        let eps = epsilon_above(&w, f64::NEG_INFINITY).unwrap();
        assert!(eps > 0.05, "{eps}");
        let mut refused = 0;
        for _ in 0..300 {
            let mut p = base.clone();
            let i = (rng.next_u64() % 4) as usize;
            p[i] = (p[i] + rng.next_unit_vector() * 0.3).normalize();
            let p = scaled(&p);
            let w = cone_wrenches(&p, &p, &c, 0.05, &opts).unwrap();
            let floor = eps * (0.8 + 0.4 * rng.next_f64());
            let expected = epsilon_above(&w, floor);
            assert_eq!(cuts.epsilon_above(&w, floor), expected);
            refused += usize::from(expected.is_none());
        }
        assert!(refused > 50, "{refused} refused");
        assert!(
            !cuts.is_empty() && cuts.len() * 2 < refused,
            "{} cuts for {refused} refused",
            cuts.len()
        );
    }
}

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
            .collect();
        Self { directions, maxima }
    }

    /// `support_bound` of the grasp with each contact `i` of `moved` given the wrenches `w`
    /// instead of its own: min over the directions u of the largest u · w of all contacts.
    pub fn bound_with(&self, moved: &[(usize, &[[f64; 6]])]) -> f64 {
        self.directions
            .iter()
            .zip(&self.maxima)
            .map(|(u, row)| {
                let kept = row
                    .iter()
                    .enumerate()
                    .filter(|(c, _)| !moved.iter().any(|(i, _)| i == c))
                    .map(|(_, &m)| m)
                    .fold(f64::NEG_INFINITY, f64::max);
                moved
                    .iter()
                    .flat_map(|(_, w)| w.iter())
                    .map(|x| dot6(u, x))
                    .fold(kept, f64::max)
            })
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quality::{bound_directions, cone_wrenches, support_bound, QualityOptions};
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
                assert_eq!(support.bound_with(&[]), support_bound(&w, &directions));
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
                            support.bound_with(&moved),
                            support_bound(&full, &directions),
                            "{n} contacts, {i} and {j} moved"
                        );
                    }
                }
            }
        }
    }
}

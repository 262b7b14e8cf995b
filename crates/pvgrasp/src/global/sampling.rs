//! The global search's sampling: candidate points spread over the surface, the contact
//! subsets tried, and the fixed directions of the quality bound.

use crate::Vec3;

/// `count` points of `from` spread by farthest-point sampling (the first: the one farthest from
/// the centroid).
pub(super) fn farthest_points(positions: &[Vec3], from: &[usize], count: usize) -> Vec<usize> {
    if from.is_empty() {
        return Vec::new();
    }
    let centroid = from.iter().map(|&k| positions[k]).sum::<Vec3>() / from.len() as f64;
    let mut chosen = vec![*from
        .iter()
        .max_by(|&&a, &&b| {
            (positions[a] - centroid)
                .norm()
                .total_cmp(&(positions[b] - centroid).norm())
        })
        .expect("points")];
    let mut near: Vec<f64> = from
        .iter()
        .map(|&k| (positions[k] - positions[chosen[0]]).norm())
        .collect();
    while chosen.len() < count.min(from.len()) {
        let (i, _) = near
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("points");
        let k = from[i];
        chosen.push(k);
        for (d, &j) in near.iter_mut().zip(from) {
            *d = d.min((positions[j] - positions[k]).norm());
        }
    }
    chosen
}

/// Every `n`-subset of `0..k`, in lexicographic order.
pub(super) fn subsets(k: usize, n: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    if n == 0 || n > k {
        return out;
    }
    let mut idx: Vec<usize> = (0..n).collect();
    loop {
        out.push(idx.clone());
        let mut i = n;
        loop {
            if i == 0 {
                return out;
            }
            i -= 1;
            if idx[i] < k - n + i {
                idx[i] += 1;
                for j in i + 1..n {
                    idx[j] = idx[j - 1] + 1;
                }
                break;
            }
        }
    }
}

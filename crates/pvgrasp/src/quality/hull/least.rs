//! The hull's least facet offset (Q3's ε) without the whole hull: quickhull that always grows
//! the hull at its facet nearest the origin, and stops once that facet is one of the final
//! hull's.
//!
//! Why it is exact: while the hull is being built, every facet of the part built so far, P,
//! has an offset at least the least one, m. When m > 0 the ball of radius m about the origin
//! lies in P, hence in the final hull H ⊇ P, so every facet of H is at least m from the origin;
//! a facet of P with offset m that no point lies above (by more than the hull's tolerance) is
//! one of H's, so H's least offset is m. The facets nearest the origin are the ones grown
//! first, so the hull stops long before it is whole: of a Q3 hull's points in 6-D (8 cone
//! edges a contact) most are vertices of it, and most of its facets lie far from the origin.

use super::{
    add_point, begin, farthest, height, live_facets, on_buffers, Facet, HullError, Scratch, Working,
};
use std::cmp::Ordering;
use std::collections::BinaryHeap;

/// What [`least_offset_above`] found.
#[derive(Clone, Debug, PartialEq)]
pub enum Least<const D: usize> {
    /// The hull's least facet offset, above the floor and above 0 (the origin inside the hull).
    Offset(f64),
    /// A facet of the hull at or below the floor, where the hull was given up.
    Below(Facet<D>),
    /// The whole hull, every facet above the floor: where the origin is not inside the hull
    /// (the least offset is at most 0), which the growth from the facet nearest it does not
    /// show sooner.
    Hull(Vec<Facet<D>>),
}

impl<const D: usize> Least<D> {
    /// The least offset when it is above the floor (`Offset`, or the whole `Hull`'s least),
    /// `None` when a facet at or below it was found (`Below`).
    pub fn offset(&self) -> Option<f64> {
        match self {
            Least::Offset(offset) => Some(*offset),
            Least::Hull(facets) => Some(
                facets
                    .iter()
                    .map(|f| f.offset)
                    .fold(f64::INFINITY, f64::min),
            ),
            Least::Below(_) => None,
        }
    }
}

/// A facet in the queue, nearest the origin first (of equal offsets the older facet).
#[derive(Clone, Copy, Debug)]
pub(super) struct Nearest {
    offset: f64,
    facet: usize,
}

impl PartialEq for Nearest {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}

impl Eq for Nearest {}

impl PartialOrd for Nearest {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Nearest {
    /// Reversed, for `BinaryHeap` (a max-heap) to pop the nearest first.
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .offset
            .total_cmp(&self.offset)
            .then(other.facet.cmp(&self.facet))
    }
}

/// The least facet offset of the convex hull of `points` where it is above `floor` and above 0;
/// else a facet of the hull at or below `floor` (as soon as one is known to be the hull's),
/// or the whole hull (see [`Least`] and the module documentation).
pub fn least_offset_above<const D: usize>(
    points: &[[f64; D]],
    floor: f64,
) -> Result<Least<D>, HullError> {
    on_buffers(|facets, scratch, nearest| grow_nearest(points, floor, facets, scratch, nearest))
}

/// The facets of the hull of `points` grown from the facet nearest the origin until its least
/// offset is known: every facet of the whole hull at that offset, and the others nearest the
/// origin as far as they were grown (the whole hull where the origin is not inside it).
pub fn nearest_facets<const D: usize>(points: &[[f64; D]]) -> Result<Vec<Facet<D>>, HullError> {
    on_buffers(|facets, scratch, nearest| {
        match grow_nearest(points, f64::NEG_INFINITY, facets, scratch, nearest)? {
            Least::Hull(hull) => Ok(hull),
            // (never `Below`: no offset is at or below −∞)
            _ => Ok(live_facets(facets)),
        }
    })
}

/// `least_offset_above` on `facets` (empty), `scratch` and the queue `nearest` (empty).
fn grow_nearest<const D: usize>(
    points: &[[f64; D]],
    floor: f64,
    facets: &mut Vec<Working<D>>,
    scratch: &mut Scratch<D>,
    nearest: &mut BinaryHeap<Nearest>,
) -> Result<Least<D>, HullError> {
    let (interior, eps) = begin(points, facets)?;
    // a facet at or below the floor that no point is above: one of the hull's (each facet
    // checked when it is made, as well as when it is the nearest, so that a floor well above
    // the least offset gives the hull up as soon as the growth in any order would)
    let final_low = |w: &Working<D>| {
        w.facet.offset <= floor
            && w.outside.is_empty()
            && points.iter().all(|p| height(&w.facet, p) <= eps)
    };
    let queue = |facets: &[Working<D>], from: usize, nearest: &mut BinaryHeap<Nearest>| {
        nearest.extend((from..facets.len()).map(|facet| Nearest {
            offset: facets[facet].facet.offset,
            facet,
        }));
    };
    if let Some(low) = facets.iter().find(|w| final_low(w)) {
        return Ok(Least::Below(low.facet.clone()));
    }
    queue(facets, 0, nearest);
    // whether a facet of the hull at or below 0 was met (the origin not inside the hull)
    let mut origin_outside = false;
    while let Some(Nearest { facet: f, .. }) = nearest.pop() {
        if !facets[f].alive {
            continue;
        }
        // the point to grow the hull by: the farthest of the facet's outside set, or else the
        // highest above it (in another facet's outside set)
        let apex = if facets[f].outside.is_empty() {
            let above = (0..points.len())
                .map(|i| (i, height(&facets[f].facet, &points[i])))
                .filter(|&(_, h)| h > eps)
                .max_by(|a, b| a.1.total_cmp(&b.1));
            let Some((apex, _)) = above else {
                // no point above it: one of the hull's facets
                let offset = facets[f].facet.offset;
                if offset <= floor {
                    return Ok(Least::Below(facets[f].facet.clone()));
                }
                if offset > 0.0 && !origin_outside {
                    return Ok(Least::Offset(offset));
                }
                origin_outside |= offset <= 0.0;
                continue;
            };
            apex
        } else {
            farthest(points, &facets[f])
        };
        let first_new = facets.len();
        if !add_point(points, facets, f, apex, &interior, eps, scratch) {
            return Err(HullError::Broken(apex));
        }
        if let Some(low) = facets[first_new..].iter().find(|w| final_low(w)) {
            return Ok(Least::Below(low.facet.clone()));
        }
        queue(facets, first_new, nearest);
    }
    Ok(Least::Hull(live_facets(facets)))
}

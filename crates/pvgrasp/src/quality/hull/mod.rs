//! The convex hull of points in D dimensions by quickhull (Barber, Dobkin and Huhdanpaa 1996):
//! an initial simplex, then repeatedly the point farthest outside a facet, the facets it sees
//! replaced by the cone from it over their horizon. Exact in the sense that matters for the
//! grasp wrench space: every facet of the result is a hyperplane through D input points with
//! every point on its inner side (to a tolerance scaled to the points), and every input point is
//! inside or on the hull — no sampling of directions, no approximation of the boundary.
//! Facets are simplices; a facet of the true hull with more than D points on it comes out as
//! several coplanar simplices with the same hyperplane.
//!
//! For ε alone (the least facet offset, `quality::epsilon_above`) the hull is grown from the
//! facet nearest the origin and stopped once that facet is known to be the hull's
//! (`least.rs`): 3.2× faster than the whole hull on uneven grasps of 3 contacts, 5.1× on 4
//! (`cargo bench --bench quality -- uneven`).
//!
//! Written by hand: the `qhull` crate needs libclang to build (see the set-up promise), and the
//! few tens of points of a wrench space in 6-D are small work.

/// A facet: D vertices (indices into the points), its outward unit normal and offset, the
/// hyperplane normal · x = offset with the hull on the side normal · x ≤ offset.
#[derive(Clone, Debug, PartialEq)]
pub struct Facet<const D: usize> {
    pub vertices: [usize; D],
    pub normal: [f64; D],
    pub offset: f64,
}

/// Why there is no full-dimensional hull.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum HullError {
    /// A coordinate is NaN or infinite.
    #[error("point {0} has a coordinate that is not finite")]
    NotFinite(usize),
    /// The points span an affine subspace of fewer than D dimensions (their rank), so the hull
    /// has no interior.
    #[error("the points span only {rank} dimensions")]
    Flat { rank: usize },
    /// Rounding left a point's horizon open (a new facet with a ridge no other new facet
    /// shares, or a facet behind the horizon not bordering the visible one): nearly degenerate
    /// points, given up rather than built on a broken surface.
    #[error("rounding broke the hull's horizon at point {0}")]
    Broken(usize),
}

/// A facet while the hull is built.
struct Working<const D: usize> {
    facet: Facet<D>,
    /// neighbours[s]: the facet across the ridge opposite vertices[s].
    neighbours: [usize; D],
    /// Points outside this facet, not yet on the hull.
    outside: Vec<usize>,
    alive: bool,
}

/// The facets of the convex hull of `points` (see the module docs).
pub fn convex_hull<const D: usize>(points: &[[f64; D]]) -> Result<Vec<Facet<D>>, HullError> {
    on_buffers(|facets, scratch, _| build(points, facets, scratch))
}

/// `work` on this thread's buffers (`with_buffers`), emptied for a new hull: its facets (empty),
/// the scratch of `add_point` and the queue of `least_offset_above` (empty).
fn on_buffers<const D: usize, R>(
    work: impl FnOnce(
        &mut Vec<Working<D>>,
        &mut Scratch<D>,
        &mut std::collections::BinaryHeap<least::Nearest>,
    ) -> R,
) -> R {
    with_buffers(|buffers: &mut Buffers<D>| {
        let Buffers {
            facets,
            scratch,
            nearest,
        } = buffers;
        // (the marks of a hull's dead facets are left, and would mark the next hull's)
        scratch.visible_mark.clear();
        nearest.clear();
        let result = work(facets, scratch, nearest);
        facets.clear();
        result
    })
}

/// The buffers of a hull, kept on each thread from one hull to the next: a hull of 30 points
/// in 6-D makes hundreds to thousands of facets, and its facet vector, new each time, grew by
/// copies past the size the allocator maps afresh, so that page faults and the copies took a
/// fifth of a hull's time (`cargo bench --bench quality`).
#[derive(Default)]
struct Buffers<const D: usize> {
    facets: Vec<Working<D>>,
    scratch: Scratch<D>,
    /// `least_offset_above`'s queue of facets.
    nearest: std::collections::BinaryHeap<least::Nearest>,
}

thread_local! {
    /// Each dimension's `Buffers` not in use on this thread.
    static BUFFERS: std::cell::RefCell<Vec<Box<dyn std::any::Any>>> =
        const { std::cell::RefCell::new(Vec::new()) };
}

/// `work` on this thread's buffers of dimension D (new ones the first time).
fn with_buffers<const D: usize, R>(work: impl FnOnce(&mut Buffers<D>) -> R) -> R {
    let kept = BUFFERS.with(|all| {
        let mut all = all.borrow_mut();
        let at = all.iter().position(|b| b.is::<Buffers<D>>())?;
        all.swap_remove(at).downcast::<Buffers<D>>().ok()
    });
    let mut buffers = kept.unwrap_or_default();
    let result = work(&mut buffers);
    BUFFERS.with(|all| all.borrow_mut().push(buffers));
    result
}

/// The hull's start in `facets` (empty): the facets of an initial simplex, every other point
/// put in the outside set of one of them or dropped inside; the simplex's centroid (inside
/// every hull of the points) and the tolerance of "above".
fn begin<const D: usize>(
    points: &[[f64; D]],
    facets: &mut Vec<Working<D>>,
) -> Result<([f64; D], f64), HullError> {
    if let Some(i) = points.iter().position(|p| p.iter().any(|v| !v.is_finite())) {
        return Err(HullError::NotFinite(i));
    }
    let scale = points
        .iter()
        .flat_map(|p| p.iter())
        .fold(1.0f64, |a, v| a.max(v.abs()));
    let eps = 1e-11 * scale;
    let simplex = initial_simplex(points, eps)?;
    let interior: [f64; D] = std::array::from_fn(|k| {
        simplex.iter().map(|&i| points[i][k]).sum::<f64>() / (D + 1) as f64
    });
    for omit in 0..=D {
        let vertices: [usize; D] =
            std::array::from_fn(|s| simplex[if s < omit { s } else { s + 1 }]);
        // the neighbour across the ridge opposite vertex s is the facet that omits it
        let neighbours = std::array::from_fn(|s| if s < omit { s } else { s + 1 });
        facets.push(Working {
            facet: oriented(points, vertices, &interior),
            neighbours,
            outside: Vec::new(),
            alive: true,
        });
    }
    let rest: Vec<usize> = (0..points.len()).filter(|i| !simplex.contains(i)).collect();
    assign(points, facets, 0, &rest, eps);
    Ok((interior, eps))
}

/// `convex_hull` on `facets` (empty) and `scratch`.
fn build<const D: usize>(
    points: &[[f64; D]],
    facets: &mut Vec<Working<D>>,
    scratch: &mut Scratch<D>,
) -> Result<Vec<Facet<D>>, HullError> {
    let (interior, eps) = begin(points, facets)?;
    // facets to look at for outside points: the simplex's, then each step's new ones
    let mut pending: Vec<usize> = (0..facets.len()).collect();
    while let Some(f) = pending.pop() {
        if !facets[f].alive || facets[f].outside.is_empty() {
            continue;
        }
        let apex = farthest(points, &facets[f]);
        let first_new = facets.len();
        if !add_point(points, facets, f, apex, &interior, eps, scratch) {
            return Err(HullError::Broken(apex));
        }
        pending.extend(first_new..facets.len());
    }
    Ok(live_facets(facets))
}

/// The facets of the hull built in `facets` (the live ones), taken out of it.
fn live_facets<const D: usize>(facets: &mut Vec<Working<D>>) -> Vec<Facet<D>> {
    facets
        .drain(..)
        .filter(|w| w.alive)
        .map(|w| w.facet)
        .collect()
}

/// The signed distance of `p` above facet `f`'s hyperplane.
fn height<const D: usize>(f: &Facet<D>, p: &[f64; D]) -> f64 {
    dot(&f.normal, p) - f.offset
}

fn dot<const D: usize>(a: &[f64; D], b: &[f64; D]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The point of `w`'s outside set farthest above it.
fn farthest<const D: usize>(points: &[[f64; D]], w: &Working<D>) -> usize {
    *w.outside
        .iter()
        .max_by(|&&a, &&b| height(&w.facet, &points[a]).total_cmp(&height(&w.facet, &points[b])))
        .expect("a non-empty outside set")
}

/// D + 1 affinely independent points, chosen greedily: the two farthest apart along the
/// coordinate of largest spread, then each time the point farthest from the affine hull of
/// those chosen (Gram–Schmidt on their differences).
fn initial_simplex<const D: usize>(points: &[[f64; D]], eps: f64) -> Result<Vec<usize>, HullError> {
    if points.is_empty() {
        return Err(HullError::Flat { rank: 0 });
    }
    let axis = (0..D)
        .max_by(|&a, &b| {
            let spread = |k: usize| {
                let (lo, hi) = points
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                        (l.min(p[k]), h.max(p[k]))
                    });
                hi - lo
            };
            spread(a).total_cmp(&spread(b))
        })
        .unwrap_or(0);
    let first = (0..points.len())
        .min_by(|&a, &b| points[a][axis].total_cmp(&points[b][axis]))
        .expect("points");
    let mut chosen = vec![first];
    let mut basis: Vec<[f64; D]> = Vec::new();
    let origin = points[first];
    while chosen.len() <= D {
        // the component of each point's offset from `origin` off the span of `basis`
        let off = |p: &[f64; D]| {
            let mut v: [f64; D] = std::array::from_fn(|k| p[k] - origin[k]);
            for b in &basis {
                let c = dot(&v, b);
                for k in 0..D {
                    v[k] -= c * b[k];
                }
            }
            v
        };
        let (best, dist) = (0..points.len())
            .map(|i| (i, dot(&off(&points[i]), &off(&points[i])).sqrt()))
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("points");
        if dist <= eps * 1e3 {
            return Err(HullError::Flat {
                rank: chosen.len() - 1,
            });
        }
        let v = off(&points[best]);
        basis.push(std::array::from_fn(|k| v[k] / dist));
        chosen.push(best);
    }
    Ok(chosen)
}

/// The hyperplane through `vertices`, its normal turned away from `interior`.
fn oriented<const D: usize>(
    points: &[[f64; D]],
    vertices: [usize; D],
    interior: &[f64; D],
) -> Facet<D> {
    let base = points[vertices[0]];
    // rows 0..D−1: the edges from the first vertex (the last row is not used)
    let rows: [[f64; D]; D] = std::array::from_fn(|r| {
        let v = vertices[(r + 1).min(D - 1)];
        std::array::from_fn(|k| points[v][k] - base[k])
    });
    let mut normal = null_vector(rows);
    let mut offset = dot(&normal, &base);
    if dot(&normal, interior) > offset {
        normal = normal.map(|v| -v);
        offset = -offset;
    }
    Facet {
        vertices,
        normal,
        offset,
    }
}

/// The hyperplane through `vertices` — the ridge that visible facet `seen` shares with the
/// facet `behind`, and the apex `p` — by turning `seen`'s about that ridge: the normal lies in
/// the plane of the two facets' normals (both orthogonal to the ridge), at h_f n_g − h_g n_f
/// for the apex's heights h_f above `seen` and h_g above `behind` (quickhull's rotation about
/// the horizon, O(D) where the null vector is O(D³): that was half of a Q3 hull's time). Where
/// the two normals nearly cancel, or the plane misses a vertex by more than `1e-2 eps`, the
/// null vector of the edges is solved instead (`oriented`), so that no facet strays from its
/// vertices by more than that, however many turns it descends from.
fn rotated<const D: usize>(
    points: &[[f64; D]],
    vertices: [usize; D],
    (seen, behind): (&Facet<D>, &Facet<D>),
    p: &[f64; D],
    interior: &[f64; D],
    eps: f64,
) -> Facet<D> {
    let (hf, hg) = (height(seen, p), height(behind, p));
    let n: [f64; D] = std::array::from_fn(|k| hf * behind.normal[k] - hg * seen.normal[k]);
    let norm = dot(&n, &n).sqrt();
    if norm > 1e-6 * (hf.abs() + hg.abs()) {
        let mut normal = n.map(|v| v / norm);
        let mut offset = dot(&normal, p);
        let tolerance = 1e-2 * eps;
        if vertices
            .iter()
            .all(|&v| (dot(&normal, &points[v]) - offset).abs() <= tolerance)
        {
            if dot(&normal, interior) > offset {
                normal = normal.map(|v| -v);
                offset = -offset;
            }
            return Facet {
                vertices,
                normal,
                offset,
            };
        }
    }
    oriented(points, vertices, interior)
}

/// A unit vector orthogonal to the first D − 1 rows of `m`, by Gauss–Jordan elimination with
/// partial pivoting, column by column: a column whose best pivot is below 1e-12 of the largest
/// entry has none, and the first column without a pivot is the free variable.
fn null_vector<const D: usize>(mut m: [[f64; D]; D]) -> [f64; D] {
    let r = D - 1;
    let scale = m[..r]
        .iter()
        .flat_map(|row| row.iter())
        .fold(0.0f64, |a, v| a.max(v.abs()));
    // pivot_col[i]: the column of row i's pivot
    let mut pivot_col = [0; D];
    let mut rank = 0;
    let mut free = None;
    for c in 0..D {
        if rank == r {
            free = free.or(Some(c));
            break;
        }
        let (pr, big) = (rank..r)
            .map(|a| (a, m[a][c].abs()))
            .fold((rank, -1.0), |best, x| if x.1 > best.1 { x } else { best });
        if big <= 1e-12 * scale {
            free = free.or(Some(c));
            continue;
        }
        m.swap(rank, pr);
        let pivot_row = m[rank];
        for (a, row) in m.iter_mut().enumerate().take(r) {
            let f = row[c] / pivot_row[c];
            if a != rank && f != 0.0 {
                for (x, p) in row[c..].iter_mut().zip(&pivot_row[c..]) {
                    *x -= f * p;
                }
            }
        }
        pivot_col[rank] = c;
        rank += 1;
    }
    let free = free.unwrap_or(D - 1);
    let mut x = [0.0; D];
    x[free] = 1.0;
    for (row, &c) in m.iter().zip(&pivot_col).take(rank) {
        x[c] = -row[free] / row[c];
    }
    let norm = dot(&x, &x).sqrt();
    x.map(|v| v / norm)
}

/// The new facet across the ridge opposite slot `u` of the one made over the horizon ridge
/// (`f`, `s`), and that ridge's slot in it. The ridge is F ∪ {apex}, F = f's vertices but those
/// at `s` and `u`; its other facet is made over the other horizon ridge through F, found by
/// turning about F through the visible facets from f (each holds F and two vertices x, y, and
/// the turn leaves it across the ridge without x) to the first facet not visible. No hash of
/// ridges: a map of them was 40% of a hull's time (`cargo bench --bench quality`). None where
/// rounding broke the hull (no facet not visible within as many turns as there are facets, or
/// none made there): the caller gives the hull up (`HullError::Broken`).
fn across_apex<const D: usize>(
    facets: &[Working<D>],
    visible: &[bool],
    made: &[usize],
    f: usize,
    s: usize,
    u: usize,
) -> Option<(usize, usize)> {
    let slot_of = |h: usize, v: usize| facets[h].facet.vertices.iter().position(|&w| w == v);
    let (mut h, mut x, mut y) = (f, facets[f].facet.vertices[u], facets[f].facet.vertices[s]);
    for _ in 0..facets.len() {
        let sx = slot_of(h, x)?;
        let g = facets[h].neighbours[sx];
        if !visible.get(g).copied().unwrap_or(false) {
            // the horizon ridge (h, sx): its new facet holds F, y and the apex, with the
            // ridge F ∪ {apex} opposite y
            let other = *made.get(h * D + sx)?;
            return (other != usize::MAX).then_some((other, slot_of(h, y)?));
        }
        // g holds F, y and one vertex z not in h: the one opposite their common ridge
        let back = facets[g].neighbours.iter().position(|&n| n == h)?;
        (h, x, y) = (g, y, facets[g].facet.vertices[back]);
    }
    None
}

/// Puts each of `candidates` in the outside set of the first live facet from `from` on that it
/// is above by more than `eps`; the others are inside the hull so far and drop out.
fn assign<const D: usize>(
    points: &[[f64; D]],
    facets: &mut [Working<D>],
    from: usize,
    candidates: &[usize],
    eps: f64,
) {
    for &i in candidates {
        if let Some(w) = facets[from..]
            .iter_mut()
            .find(|w| w.alive && height(&w.facet, &points[i]) > eps)
        {
            w.outside.push(i);
        }
    }
}

/// The buffers of `add_point`, kept from one point to the next (a hull adds tens of points),
/// and in `Buffers` from one hull to the next.
#[derive(Default)]
struct Scratch<const D: usize> {
    /// Per facet, whether the point being added sees it (set once and left: a visible facet
    /// dies; cleared for each hull, `on_buffers`).
    visible_mark: Vec<bool>,
    visible: Vec<usize>,
    horizon: Vec<(usize, usize)>,
    /// `made[f * D + s]`: the new facet over the horizon ridge (f, s), written for this
    /// point's horizon ridges only (and read for them only).
    made: Vec<usize>,
    orphans: Vec<usize>,
}

/// Adds `apex` (outside facet `start`) to the hull: the facets it sees go, the cone from it over
/// their horizon comes in, and their outside points go to the new facets. False where rounding
/// left the horizon open (see `HullError::Broken`); the facets are then not a hull.
fn add_point<const D: usize>(
    points: &[[f64; D]],
    facets: &mut Vec<Working<D>>,
    start: usize,
    apex: usize,
    interior: &[f64; D],
    eps: f64,
    scratch: &mut Scratch<D>,
) -> bool {
    let p = points[apex];
    let Scratch {
        visible_mark,
        visible,
        horizon,
        made,
        orphans,
    } = scratch;
    // the visible facets (connected, from `start`), and the horizon: the ridges (visible facet,
    // slot) whose neighbour is not visible
    visible_mark.resize(facets.len(), false);
    visible.clear();
    visible.push(start);
    visible_mark[start] = true;
    horizon.clear();
    let mut k = 0;
    while k < visible.len() {
        let f = visible[k];
        k += 1;
        for s in 0..D {
            let g = facets[f].neighbours[s];
            if visible_mark[g] {
                continue;
            }
            if height(&facets[g].facet, &p) > eps {
                visible_mark[g] = true;
                visible.push(g);
            } else {
                horizon.push((f, s));
            }
        }
    }
    // (the visible facets die below and are never looked at again: their marks can stay)
    let first_new = facets.len();
    made.resize(first_new * D, usize::MAX);
    for &(f, s) in horizon.iter() {
        let behind = facets[f].neighbours[s];
        let mut vertices = facets[f].facet.vertices;
        vertices[s] = apex;
        let id = facets.len();
        made[f * D + s] = id;
        let mut neighbours = [usize::MAX; D];
        neighbours[s] = behind;
        // the facet behind now borders the new one across that ridge
        match facets[behind].neighbours.iter().position(|&n| n == f) {
            Some(slot) => facets[behind].neighbours[slot] = id,
            None => return false,
        }
        let facet = rotated(
            points,
            vertices,
            (&facets[f].facet, &facets[behind].facet),
            &p,
            interior,
            eps,
        );
        facets.push(Working {
            facet,
            neighbours,
            outside: Vec::new(),
            alive: true,
        });
    }
    // the new facets' ridges through the apex, each paired with the other new facet on it
    for (k, &(f, s)) in horizon.iter().enumerate() {
        let id = first_new + k;
        for u in 0..D {
            if u == s || facets[id].neighbours[u] != usize::MAX {
                continue;
            }
            let Some((other, slot)) = across_apex(facets, visible_mark, made, f, s, u) else {
                return false;
            };
            facets[id].neighbours[u] = other;
            facets[other].neighbours[slot] = id;
        }
    }
    orphans.clear();
    for &f in visible.iter() {
        facets[f].alive = false;
        orphans.append(&mut facets[f].outside);
    }
    orphans.retain(|&i| i != apex);
    assign(points, facets, first_new, orphans, eps);
    true
}

mod least;
pub use least::{least_offset_above, nearest_facets, Least};

#[cfg(test)]
mod tests;

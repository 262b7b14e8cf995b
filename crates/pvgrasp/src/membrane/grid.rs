//! The membrane's fixed topology (§IV): n_m meridians × n_p parallels and two poles; only the
//! meridian index wraps, and each pole is tied to every point of the nearest parallel.

use crate::mesh::builtin::grid_triangles;
use crate::Vec3;

/// Where a grid point sits: a pole, or (meridian i, parallel j).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum GridPoint {
    North,
    South,
    /// Meridian index i (wraps) and parallel index j (0 nearest the north pole).
    Grid {
        i: usize,
        j: usize,
    },
}

/// The grid: point indices, springs and triangles. Point 0 is the north pole, then the
/// parallels from north to south, each meridian by meridian, then the south pole.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// n_m.
    pub meridians: usize,
    /// n_p.
    pub parallels: usize,
    neighbours: Vec<Vec<u32>>,
    triangles: Vec<[u32; 3]>,
    /// The triangles at each point, in the order of `triangles`.
    incident: Vec<Vec<u32>>,
}

impl Grid {
    /// The grid of `meridians` ≥ 3 by `parallels` ≥ 2 (smaller values are raised to those).
    pub fn new(meridians: usize, parallels: usize) -> Self {
        let (nm, np) = (meridians.max(3), parallels.max(2));
        let n = nm * np + 2;
        let index = |i: usize, j: usize| (1 + j * nm + i % nm) as u32;
        let south = (n - 1) as u32;
        let mut neighbours = vec![Vec::new(); n];
        neighbours[0] = (0..nm).map(|i| index(i, 0)).collect();
        neighbours[n - 1] = (0..nm).map(|i| index(i, np - 1)).collect();
        for j in 0..np {
            for i in 0..nm {
                let north = if j == 0 { 0 } else { index(i, j - 1) };
                let down = if j + 1 == np { south } else { index(i, j + 1) };
                neighbours[index(i, j) as usize] =
                    vec![index(i + nm - 1, j), index(i + 1, j), north, down];
            }
        }
        let triangles = grid_triangles(np, nm);
        let mut incident = vec![Vec::new(); n];
        for (t, corners) in triangles.iter().enumerate() {
            for &i in corners {
                incident[i as usize].push(t as u32);
            }
        }
        Self {
            meridians: nm,
            parallels: np,
            triangles,
            neighbours,
            incident,
        }
    }

    /// The number of points, n_s = n_m n_p + 2.
    pub fn len(&self) -> usize {
        self.neighbours.len()
    }

    /// Whether the grid has no points (never).
    pub fn is_empty(&self) -> bool {
        self.neighbours.is_empty()
    }

    /// Where point `k` sits on the grid.
    pub fn grid_point(&self, k: usize) -> GridPoint {
        match k {
            0 => GridPoint::North,
            k if k + 1 == self.len() => GridPoint::South,
            k => GridPoint::Grid {
                i: (k - 1) % self.meridians,
                j: (k - 1) / self.meridians,
            },
        }
    }

    /// The index of grid point `g` (the meridian index wraps); `None` past the last parallel.
    pub fn index(&self, g: GridPoint) -> Option<usize> {
        match g {
            GridPoint::North => Some(0),
            GridPoint::South => Some(self.len() - 1),
            GridPoint::Grid { i, j } if j < self.parallels => {
                Some(1 + j * self.meridians + i % self.meridians)
            }
            GridPoint::Grid { .. } => None,
        }
    }

    /// The points tied to point `k` by springs (four, or n_m for a pole).
    pub fn neighbours(&self, k: usize) -> &[u32] {
        &self.neighbours[k]
    }

    /// The points around point `k`: its springs' neighbours and the four diagonal ones
    /// ((i ± 1, j ± 1)), the possible moves of a grasp point (Fig. 7); a pole's are the points
    /// of its parallel.
    pub fn ring(&self, k: usize) -> Vec<usize> {
        match self.grid_point(k) {
            GridPoint::North | GridPoint::South => {
                self.neighbours[k].iter().map(|&n| n as usize).collect()
            }
            GridPoint::Grid { i, j } => {
                let nm = self.meridians;
                let mut out: Vec<usize> = self.neighbours[k].iter().map(|&n| n as usize).collect();
                for dj in [-1i64, 1] {
                    let jj = j as i64 + dj;
                    if jj < 0 || jj >= self.parallels as i64 {
                        continue; // the pole, already a spring neighbour
                    }
                    for ii in [i + nm - 1, i + 1] {
                        out.extend(self.index(GridPoint::Grid {
                            i: ii,
                            j: jj as usize,
                        }));
                    }
                }
                out
            }
        }
    }

    /// The points `r` rings out from point `k`: those whose fewest steps from `k` through
    /// `ring`s is `r` (`r` = 1: `ring(k)`; `r` = 0: `k`), in increasing index order.
    pub fn ring_at(&self, k: usize, r: usize) -> Vec<usize> {
        if r == 0 {
            return vec![k];
        }
        self.rings_within(k, r).pop().unwrap_or_default()
    }

    /// `ring_at(k, 1)` … `ring_at(k, r)`, in one walk out from `k` (the climbs ask every ring
    /// out to `r` at once).
    pub fn rings_within(&self, k: usize, r: usize) -> Vec<Vec<usize>> {
        thread_local! {
            /// Which points the walk has met, all false between walks (the climbs walk rings
            /// thousands of times a plan: no grid-sized allocation each).
            static SEEN: std::cell::RefCell<Vec<bool>> = const { std::cell::RefCell::new(Vec::new()) };
        }
        SEEN.with_borrow_mut(|seen| {
            if seen.len() < self.len() {
                seen.resize(self.len(), false);
            }
            seen[k] = true;
            let mut rings: Vec<Vec<usize>> = Vec::with_capacity(r);
            for _ in 0..r {
                let mut next = Vec::new();
                for &a in rings.last().map_or(&[k][..], |l| l.as_slice()) {
                    for b in self.ring(a) {
                        if !seen[b] {
                            seen[b] = true;
                            next.push(b);
                        }
                    }
                }
                rings.push(next);
            }
            seen[k] = false;
            for &b in rings.iter().flatten() {
                seen[b] = false;
            }
            for ring in &mut rings {
                ring.sort_unstable();
            }
            rings
        })
    }

    /// The triangles of the closed surface (poles as fans), wound outward.
    pub fn triangles(&self) -> &[[u32; 3]] {
        &self.triangles
    }

    /// Outward unit normals of the surface through `positions` (m): the area-weighted normals
    /// of the triangles at each point.
    pub fn normals(&self, positions: &[Vec3]) -> Vec<Vec3> {
        let mut n = vec![Vec3::zeros(); self.len()];
        for t in &self.triangles {
            let w = area_normal(t, positions);
            for &i in t {
                n[i as usize] += w;
            }
        }
        n.into_iter().map(unit_or_up).collect()
    }

    /// The triangles at point `k` (indices into `triangles`), in ascending order.
    pub fn incident(&self, k: usize) -> &[u32] {
        &self.incident[k]
    }

    /// Point `k`'s normal of [`Grid::normals`] alone, the same to the bit: its triangles'
    /// weighted normals summed in the same order.
    pub fn normal(&self, positions: &[Vec3], k: usize) -> Vec3 {
        let mut n = Vec3::zeros();
        for &t in &self.incident[k] {
            n += area_normal(&self.triangles[t as usize], positions);
        }
        unit_or_up(n)
    }
}

/// Triangle `t`'s normal through `positions`, twice its area long.
fn area_normal(t: &[u32; 3], positions: &[Vec3]) -> Vec3 {
    let [a, b, c] = t.map(|i| positions[i as usize]);
    (b - a).cross(&(c - a))
}

/// `v` made unit, or +z where it is zero.
fn unit_or_up(v: Vec3) -> Vec3 {
    v.try_normalize(1e-30).unwrap_or_else(Vec3::z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_point_s_normal_alone_is_its_normal_among_all_to_the_bit() {
        let g = Grid::new(12, 9);
        let mut rng = crate::rng::SplitMix64::new(7);
        // a lumpy sphere, and one with points on top of each other (zero-area triangles)
        let mut positions: Vec<Vec3> = (0..g.len())
            .map(|_| rng.next_unit_vector() * (0.05 + 0.01 * rng.next_f64()))
            .collect();
        for pass in 0..2 {
            let all = g.normals(&positions);
            for (k, n) in all.iter().enumerate() {
                assert_eq!(g.normal(&positions, k), *n, "point {k}, pass {pass}");
            }
            positions[5] = positions[6];
            positions[0] = positions[1];
        }
    }

    #[test]
    fn indices_and_grid_points_are_inverse() {
        let g = Grid::new(39, 39);
        assert_eq!(g.len(), 1523);
        for k in 0..g.len() {
            assert_eq!(g.index(g.grid_point(k)), Some(k));
        }
        assert_eq!(g.index(GridPoint::Grid { i: 39, j: 0 }), Some(1));
        assert_eq!(g.index(GridPoint::Grid { i: 0, j: 39 }), None);
        // eight around an inner point, five next to a pole (the pole counts once), 39 at a pole
        assert_eq!(
            g.ring(g.index(GridPoint::Grid { i: 5, j: 10 }).unwrap())
                .len(),
            8
        );
        assert_eq!(
            g.ring(g.index(GridPoint::Grid { i: 0, j: 0 }).unwrap())
                .len(),
            6
        );
        assert_eq!(g.ring(0).len(), 39);
        // the rings out from an inner point are the squares around it, 8 r points each, and
        // together with it fill the (2 r + 1)² square
        let k = g.index(GridPoint::Grid { i: 5, j: 10 }).unwrap();
        let mut ring_one = g.ring(k);
        ring_one.sort_unstable();
        assert_eq!(g.ring_at(k, 1), ring_one);
        assert_eq!(g.ring_at(k, 0), vec![k]);
        let mut all = Vec::new();
        for r in 0..=3 {
            let ring = g.ring_at(k, r);
            assert_eq!(ring.len(), if r == 0 { 1 } else { 8 * r });
            all.extend(ring);
        }
        all.sort_unstable();
        all.dedup();
        assert_eq!(all.len(), 49);
        for dj in -3i64..=3 {
            for di in -3i64..=3 {
                let p = GridPoint::Grid {
                    i: (5 + di) as usize,
                    j: (10 + dj) as usize,
                };
                assert!(all.contains(&g.index(p).unwrap()));
            }
        }
        // the rings of one walk are the rings one at a time, near a pole and at one too, and a
        // walk leaves nothing behind for the next
        for k in [k, g.index(GridPoint::Grid { i: 3, j: 1 }).unwrap(), 0] {
            let rings = g.rings_within(k, 6);
            assert_eq!(rings.len(), 6);
            for (r, ring) in rings.iter().enumerate() {
                assert_eq!(*ring, g.ring_at(k, r + 1), "point {k}, ring {}", r + 1);
                assert!(!ring.is_empty() && !ring.contains(&k));
            }
        }
    }
}

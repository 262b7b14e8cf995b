//! Queries on the surface at rest: closest points with interpolated normals (the
//! refinement's moves), and the standoff along a normal that keeps a point δ_f from the whole
//! surface (the fingertips' targets).

use super::pseudo_normals::PseudoNormals;
use super::{Planner, PlannerParams};
use crate::membrane::Snapshot;
use crate::Vec3;
use parry3d_f64::math::Vector as PVec;
use parry3d_f64::query::{PointQuery, PointQueryWithLocation};
use parry3d_f64::shape::{TriMesh, TriMeshFlags};
use std::sync::Arc;

/// The surface point closest to a point, from [`SurfaceQuery::project`].
#[derive(Clone, Copy, Debug)]
pub struct Closest {
    /// The closest point (m) and the outward normal interpolated there.
    pub point: Vec3,
    pub normal: Vec3,
    /// The grid point of its triangle with the largest barycentric weight.
    pub nearest: usize,
    /// Whether the point queried is inside the surface (by the triangles' pseudo-normals,
    /// which unlike the interpolated normal are right at every edge and vertex).
    pub inside: bool,
}

/// Closest points, interpolated normals and distances on a membrane snapshot.
pub struct SurfaceQuery {
    /// parry's tree of the triangles (no pseudo-normals: `pseudo`).
    mesh: TriMesh,
    pseudo: PseudoNormals,
    snap: Snapshot,
    /// `fitting_standoff` at each grid point along its normal, for the δ_f it was asked with,
    /// once asked (the climbs from every start ask the same points, each a few distance
    /// queries).
    at_points: Vec<std::sync::OnceLock<(f64, Option<f64>)>>,
    /// Each grid point's crease (`Snapshot::crease_angle`, rad), once asked: the crease
    /// penalty of every climb's candidates reads them all (0.4 ms on the teddy's 1,523 points,
    /// once per surface instead of once per climb).
    creases: std::sync::OnceLock<Vec<f64>>,
}

/// parry's tree of the triangles of `snap` (no pseudo-normals: `PseudoNormals`); `None` when
/// they do not make a mesh.
fn tree(snap: &Snapshot) -> Option<TriMesh> {
    let vertices = snap
        .positions
        .iter()
        .map(|p| PVec::new(p.x, p.y, p.z))
        .collect();
    TriMesh::with_flags(
        vertices,
        snap.grid.triangles().to_vec(),
        TriMeshFlags::empty(),
    )
    .ok()
}

impl SurfaceQuery {
    /// The queries on `snap`; `None` when its triangles do not make a mesh.
    pub fn new(snap: &Snapshot) -> Option<Self> {
        let mesh = tree(snap)?;
        Some(Self::of(
            snap,
            mesh,
            PseudoNormals::new(&snap.grid, &snap.positions),
        ))
    }

    /// The queries the planner asks on `snap`, the surface at rest, with `params`: `new`, with
    /// the pseudo-normals and — when the ascent climbs, which asks them all — every point's
    /// crease (`crease_angles`) found on a thread of their own while parry builds the tree. The
    /// parallel pipeline's other threads wait for these queries: on the teddy's surface at rest
    /// the tree takes 1.0–1.6 ms, the creases 0.46 ms and the pseudo-normals 0.35 ms (parry's
    /// own, with `TriMeshFlags::ORIENTED`, 0.74–0.98 ms after its tree).
    pub fn at_rest(snap: &Snapshot, params: &PlannerParams) -> Option<Self> {
        let climbs = params.ascent.measure.is_some();
        std::thread::scope(|scope| {
            let beside = scope.spawn(|| {
                (
                    PseudoNormals::new(&snap.grid, &snap.positions),
                    climbs.then(|| crease_angles(snap)),
                )
            });
            let mesh = tree(snap);
            let (pseudo, creases) = beside
                .join()
                .unwrap_or_else(|e| std::panic::resume_unwind(e));
            let query = Self::of(snap, mesh?, pseudo);
            if let Some(creases) = creases {
                let _ = query.creases.set(creases);
            }
            Some(query)
        })
    }

    fn of(snap: &Snapshot, mesh: TriMesh, pseudo: PseudoNormals) -> Self {
        Self {
            mesh,
            pseudo,
            snap: snap.clone(),
            at_points: (0..snap.positions.len())
                .map(|_| std::sync::OnceLock::new())
                .collect(),
            creases: std::sync::OnceLock::new(),
        }
    }

    /// Each grid point's crease (`Snapshot::crease_angle`, rad), found once.
    pub fn crease_angles(&self) -> &[f64] {
        self.creases.get_or_init(|| crease_angles(&self.snap))
    }

    /// The membrane step of the snapshot queried.
    pub fn step(&self) -> usize {
        self.snap.step
    }

    /// The surface point closest to `p` (m).
    pub fn project(&self, p: &Vec3) -> Closest {
        let query = PVec::new(p.x, p.y, p.z);
        let (proj, (tri, location)) = self.mesh.project_local_point_and_get_location(query, false);
        let t = self.snap.grid.triangles()[tri as usize];
        let w = location.barycentric_coordinates().unwrap_or([1.0 / 3.0; 3]);
        let normal: Vec3 = (0..3)
            .map(|k| self.snap.normals()[t[k] as usize] * w[k])
            .sum();
        let nearest = (0..3)
            .max_by(|&a, &b| w[a].total_cmp(&w[b]))
            .map_or(t[0], |k| t[k]) as usize;
        let q = proj.point;
        Closest {
            point: Vec3::new(q.x, q.y, q.z),
            normal: normal
                .try_normalize(1e-12)
                .unwrap_or(self.snap.normals()[nearest]),
            nearest,
            inside: self
                .pseudo
                .inside(&self.mesh, (tri, &location), query, proj.point),
        }
    }

    /// The distance from `p` to the surface (m), inside or out.
    pub fn distance(&self, p: &Vec3) -> f64 {
        self.mesh
            .distance_to_local_point(PVec::new(p.x, p.y, p.z), false)
            .abs()
    }

    /// Whether `p` (m) is nearer the surface than `radius` (m), inside or out: `distance(p) <
    /// radius`, by the closest-point search pruned at `radius` (the standoff's question; most
    /// points asked lie about `radius` from the surface, where the pruned search looks at a
    /// few boxes where the full one descends to the nearest triangle).
    pub fn nearer_than(&self, p: &Vec3, radius: f64) -> bool {
        self.distance_within(p, radius).is_some()
    }

    /// The distance from `p` (m) to the surface where it is below `radius` (m), inside or out
    /// (the search of `nearer_than`).
    fn distance_within(&self, p: &Vec3, radius: f64) -> Option<f64> {
        let q = PVec::new(p.x, p.y, p.z);
        self.mesh
            .project_local_point_with_max_dist(q, false, radius)
            .map(|proj| (q - proj.point).length())
            .filter(|&d| d < radius)
    }

    /// The offset t ≥ `delta` (m) along the unit normal `v` at the surface point `p` at which
    /// p + t v is `delta` from the whole surface: `delta` where the surface is smooth, more at
    /// a crease (there the point `delta` along the averaged normal comes nearer the faces
    /// beside it), at most 2 `delta`; to 0.1 mm.
    pub fn standoff(&self, p: &Vec3, v: &Vec3, delta: f64) -> f64 {
        self.fitting_standoff(p, v, delta).unwrap_or(2.0 * delta)
    }

    /// Whether a fingertip fits at `p` (m; unit normal `v`): some offset up to 2 `delta` along
    /// `v` is `delta` from the whole surface. Not in a pocket narrower than about 2 `delta`,
    /// where the far wall is nearer.
    pub fn fits(&self, p: &Vec3, v: &Vec3, delta: f64) -> bool {
        self.fitting_standoff(p, v, delta).is_some()
    }

    /// `standoff` at grid point `k` of the snapshot, along its normal (each point's computed
    /// once for one `delta`).
    pub fn standoff_at(&self, k: usize, delta: f64) -> f64 {
        self.fitting_standoff_at(k, delta).unwrap_or(2.0 * delta)
    }

    /// `fits` at grid point `k` of the snapshot, along its normal.
    pub fn fits_at(&self, k: usize, delta: f64) -> bool {
        self.fitting_standoff_at(k, delta).is_some()
    }

    fn fitting_standoff_at(&self, k: usize, delta: f64) -> Option<f64> {
        let (p, v) = (&self.snap.positions[k], &self.snap.normals()[k]);
        let &(asked, standoff) =
            self.at_points[k].get_or_init(|| (delta, self.fitting_standoff(p, v, delta)));
        if asked == delta {
            standoff
        } else {
            self.fitting_standoff(p, v, delta)
        }
    }

    /// `standoff` where the fingertip `fits`, or `None` when no offset up to 2 `delta` clears
    /// the surface (both of one search).
    ///
    /// Each offset t asked is short where p + t v is nearer the surface than `delta` − 0.1 mm.
    /// The distance is 1-Lipschitz along the unit `v`, so an offset within (that radius − d) of
    /// one found short at distance d (less 1 nm, far past rounding) is short too, without a
    /// query: the same answers for a sixth fewer queries (the teddy's k_cm = 0 Q1 and Q2 plans
    /// asked about 4 a standoff, 8,463 and 10,981 in all, now 7,001 and 8,888; their plans
    /// about 2 ms faster). Knowing each query's distance a quarter δ past the radius too, to
    /// skip the offsets certainly not short, saved a few queries more and no time.
    pub fn fitting_standoff(&self, p: &Vec3, v: &Vec3, delta: f64) -> Option<f64> {
        let radius = delta - 1e-4;
        // the last offset found short, and an upper bound of its distance (m)
        let mut near: Option<(f64, f64)> = None;
        let short = |t: f64| {
            if let Some((t0, d0)) = near {
                let d = d0 + (t - t0).abs();
                if d < radius - 1e-9 {
                    near = Some((t, d));
                    return true;
                }
            }
            let found = self.distance_within(&(p + v * t), radius);
            if let Some(d) = found {
                near = Some((t, d));
            }
            found.is_some()
        };
        first_clear_offset(delta, short)
    }
}

/// The standoff's search, given whether each offset t (m) is `short` (nearer the surface than
/// δ − 0.1 mm): `delta` if that is not short, else the first offset not short, marched to in
/// steps of a quarter `delta` and bisected to 0.1 mm; `None` past 2 `delta`.
pub(super) fn first_clear_offset(delta: f64, mut short: impl FnMut(f64) -> bool) -> Option<f64> {
    if !short(delta) {
        return Some(delta);
    }
    let (mut lo, mut hi) = (delta, delta);
    while short(hi) {
        lo = hi;
        hi += 0.25 * delta;
        if hi > 2.0 * delta {
            return None;
        }
    }
    while hi - lo > 1e-4 {
        let mid = 0.5 * (lo + hi);
        if short(mid) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(hi)
}

/// `Snapshot::crease_angle` (rad) at every grid point of `snap`.
pub(crate) fn crease_angles(snap: &Snapshot) -> Vec<f64> {
    (0..snap.positions.len())
        .map(|k| snap.crease_angle(k))
        .collect()
}

impl Planner<'_> {
    /// The queries on `snap`, the surface at rest (`SurfaceQuery::at_rest`): those given to
    /// `rest_on` when they are of its step, else built here, once.
    pub(super) fn rest_surface(&mut self, snap: &Snapshot) -> Option<Arc<SurfaceQuery>> {
        if self.rest.as_ref().is_none_or(|q| q.step() != snap.step) {
            self.rest = SurfaceQuery::at_rest(snap, &self.params).map(Arc::new);
        }
        self.rest.clone()
    }

    /// Gives the planner the queries on the surface at rest built elsewhere
    /// (`SurfaceQuery::at_rest` with this planner's parameters), to be called after its last
    /// step on the surface still forming and before its first at rest: the parallel pipeline's
    /// membrane thread builds them as soon as the membrane is at rest (3–6 ms on the teddy,
    /// most of it parry's tree), while the planner still steps on the snapshots buffered, where
    /// the planner's first step at rest would otherwise wait for them. Queries of another step
    /// than the surface at rest's are built again there.
    pub fn rest_on(&mut self, query: Arc<SurfaceQuery>) {
        self.rest = Some(query);
    }

    /// The queries on the surface at rest, once the planner has stepped on it or been given them
    /// (the trajectory generator holds its samples there at δ_f, see
    /// `TrajectoryGenerator::hold_on`).
    pub fn surface_at_rest(&self) -> Option<Arc<SurfaceQuery>> {
        self.rest.clone()
    }
}

//! Object preshaping (§III-B): from the silhouettes' bounding boxes to the polyhedron P that
//! contains the visual hull, and the ellipsoid that is the membrane's initial shape.
//!
//! For each view the four planes through the camera centre and two adjacent corners of the
//! bounding box (undistorted: the corner rays come from the camera model) bound the region that
//! can project inside the box; with outward normals, A_i x ≤ d_i. Stacked over the views (and,
//! when the views give one, the table plane: the object is above it), A x ≤ d is the polyhedron
//! P ⊇ V. Its vertices, the basic feasible solutions, are found by enumerating plane triples:
//! the triple's intersection point is a vertex when it satisfies every inequality (to a
//! tolerance scaled to the scene), near-parallel triples are skipped and coincident vertices
//! merged. From the vertices x_v: the centroid x̄_v, the central moments μ_ijk and the
//! pseudo-inertia tensor I, whose eigenvectors are the ellipsoid's axes (§III-B).
//!
//! The semi-axes are proportional to the square roots of I's eigenvalues (the spread of the
//! vertices along each axis) and scaled together so that every vertex of P lies inside the
//! ellipsoid with a margin (`margin`, default 5 %) — the paper's "suitably enlarged to ensure
//! object wrapping", made exact: since P is the convex hull of its vertices and the ellipsoid is
//! convex, the ellipsoid then contains P and so the visual hull.

use crate::camera::Camera;
use crate::silhouette::PixelBox;
use crate::Vec3;
use nalgebra::{Matrix3, SymmetricEigen};

/// A half-space n·x ≤ d with unit outward normal n (world frame, d in metres).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HalfSpace {
    pub normal: Vec3,
    pub offset: f64,
}

impl HalfSpace {
    /// How far `p` lies outside (positive) or inside (negative) the half-space (m).
    pub fn excess(&self, p: &Vec3) -> f64 {
        self.normal.dot(p) - self.offset
    }
}

/// The ellipsoid of the preshape: centre x̄_v, unit axes (columns, major first) and semi-axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ellipsoid {
    /// Centre (m): the vertices' centroid x̄_v.
    pub centre: Vec3,
    /// Unit axes as columns, in decreasing order of semi-axis length; a right-handed frame.
    pub axes: Matrix3<f64>,
    /// Semi-axis lengths (m), in the order of `axes`.
    pub semi_axes: Vec3,
}

impl Ellipsoid {
    /// The ellipsoid's "radius" through `p`: < 1 inside, 1 on the surface, > 1 outside.
    pub fn level(&self, p: &Vec3) -> f64 {
        let q = self.axes.transpose() * (p - self.centre);
        (0..3)
            .map(|k| (q[k] / self.semi_axes[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The point of the surface at parametric polar angle `theta` from the major axis and
    /// azimuth `phi` about it (radians).
    pub fn point(&self, theta: f64, phi: f64) -> Vec3 {
        let local = Vec3::new(
            self.semi_axes[0] * theta.cos(),
            self.semi_axes[1] * theta.sin() * phi.cos(),
            self.semi_axes[2] * theta.sin() * phi.sin(),
        );
        self.centre + self.axes * local
    }
}

/// The result of preshaping.
#[derive(Clone, Debug, PartialEq)]
pub struct Preshape {
    /// The inequalities A x ≤ d: four per view, in view order, then the table's if any.
    pub planes: Vec<HalfSpace>,
    /// The vertices x_v of P.
    pub vertices: Vec<Vec3>,
    /// The pseudo-inertia tensor I of the vertices (m²).
    pub inertia: Matrix3<f64>,
    pub ellipsoid: Ellipsoid,
}

/// Why the views give no usable preshape.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PreshapeError {
    #[error("the views leave the object's region unbounded (do the cameras all look from nearly one place?)")]
    Unbounded,
    #[error("the views' bounding boxes have no common region: the camera poses are inconsistent")]
    Empty,
    #[error("the views' common region is flat or a single point (degenerate views)")]
    Degenerate,
}

/// The four half-spaces of `camera`'s view of `bbox` (see the module documentation).
pub fn box_planes(camera: &Camera, bbox: &PixelBox) -> Option<[HalfSpace; 4]> {
    let [u0, v0, u1, v1] = bbox.continuous();
    let corners = [(u0, v0), (u1, v0), (u1, v1), (u0, v1)];
    let mut rays = [Vec3::zeros(); 4];
    for (r, &(u, v)) in rays.iter_mut().zip(&corners) {
        *r = camera.pixel_ray(u, v)?.direction;
    }
    let c = camera.centre();
    let inside = camera
        .pixel_ray(0.5 * (u0 + u1), 0.5 * (v0 + v1))?
        .direction;
    let mut out = [HalfSpace {
        normal: Vec3::z(),
        offset: 0.0,
    }; 4];
    for k in 0..4 {
        let mut n = rays[k].cross(&rays[(k + 1) % 4]).try_normalize(1e-15)?;
        if n.dot(&inside) > 0.0 {
            n = -n;
        }
        out[k] = HalfSpace {
            normal: n,
            offset: n.dot(&c),
        };
    }
    Some(out)
}

/// The vertices of {x : n_i·x ≤ d_i for all i}, by plane triples (see the module docs);
/// `scale` (m) sets the tolerances. Returns them deduplicated.
///
/// A triple's point is tested against every plane, but most triples need not be solved: the
/// line where planes i and j meet is clipped by all the others first ([`EdgeLine`]), and a pair
/// whose line misses P, or a third plane that meets the line outside the clipped stretch, gives
/// no vertex. The screen is relaxed by [`SCREEN_SLACK`] and used only where it is well
/// conditioned, so it drops no triple that the test would keep: the vertices and their order
/// are those of testing every triple (`the_screened_vertices_are_every_triple_s`), in about a
/// quarter of the time on the teddy's 13 views (59 planes with the box).
pub fn vertices(planes: &[HalfSpace], scale: f64) -> Vec<Vec3> {
    vertices_screened(planes, scale, true)
}

/// [`vertices`], with the screen or (`screen` false) every triple solved and tested.
fn vertices_screened(planes: &[HalfSpace], scale: f64, screen: bool) -> Vec<Vec3> {
    let tol = 1e-9 * scale.max(1e-3);
    let merge = 1e-7 * scale.max(1e-3);
    let slack = SCREEN_SLACK * scale.max(1e-3);
    let mut out: Vec<Vec3> = Vec::new();
    let n = planes.len();
    for i in 0..n {
        for j in i + 1..n {
            let nij = planes[i].normal.cross(&planes[j].normal);
            if nij.norm() < 1e-9 {
                continue;
            }
            let line = screen
                .then(|| EdgeLine::clipped(planes, i, j, nij, slack))
                .flatten();
            if line.as_ref().is_some_and(EdgeLine::is_empty) {
                continue;
            }
            for k in j + 1..n {
                if line.as_ref().is_some_and(|l| l.misses(&planes[k])) {
                    continue;
                }
                let m = Matrix3::from_rows(&[
                    planes[i].normal.transpose(),
                    planes[j].normal.transpose(),
                    planes[k].normal.transpose(),
                ]);
                if m.determinant().abs() < 1e-9 {
                    continue;
                }
                let Some(inv) = m.try_inverse() else { continue };
                let x = inv * Vec3::new(planes[i].offset, planes[j].offset, planes[k].offset);
                if planes.iter().all(|p| p.excess(&x) <= tol)
                    && !out.iter().any(|v| (v - x).norm() < merge)
                {
                    out.push(x);
                }
            }
        }
    }
    out
}

/// How far beyond each plane (× `scale`) the screen of [`vertices`] lets a line run: ten
/// thousand times the vertex test's tolerance, and far above the rounding of a well-conditioned
/// triple's point (about 1e-12 m), so that a vertex the test keeps always passes the screen.
const SCREEN_SLACK: f64 = 1e-5;

/// The screen asks no more of a pair of planes, nor of a third plane against their line, than
/// an angle with a sine of this: the rounding of the line's point and of the triple's point
/// stay far below the slack.
const SCREEN_CONDITION: f64 = 0.1;

/// The line x(t) = point + t·direction where two planes meet, and the stretch [lo, hi] of it
/// that every other plane, relaxed by a slack (m), keeps.
struct EdgeLine {
    point: Vec3,
    direction: Vec3,
    lo: f64,
    hi: f64,
}

impl EdgeLine {
    /// The line of planes `i` and `j` (`cross` = n_i × n_j), clipped by the others relaxed by
    /// `slack` (m); `None` if the two are too near parallel to screen by
    /// ([`SCREEN_CONDITION`]).
    fn clipped(planes: &[HalfSpace], i: usize, j: usize, cross: Vec3, slack: f64) -> Option<Self> {
        let (a, b) = (&planes[i], &planes[j]);
        let sine = cross.norm();
        if sine < SCREEN_CONDITION {
            return None;
        }
        // on both planes: n_i·p = d_i and n_j·p = d_j
        let point =
            (b.normal.cross(&cross) * a.offset + cross.cross(&a.normal) * b.offset) / (sine * sine);
        let direction = cross / sine;
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        for (m, p) in planes.iter().enumerate() {
            if m == i || m == j {
                continue;
            }
            // n·(point + t direction) ≤ d + slack  ⇔  along · t ≤ room
            let along = p.normal.dot(&direction);
            let room = p.offset + slack - p.normal.dot(&point);
            if along > 0.0 {
                hi = hi.min(room / along);
            } else if along < 0.0 {
                lo = lo.max(room / along);
            } else if room < 0.0 {
                (lo, hi) = (f64::INFINITY, f64::NEG_INFINITY);
            }
            if lo > hi {
                break;
            }
        }
        Some(Self {
            point,
            direction,
            lo,
            hi,
        })
    }

    /// Whether no point of the line is within the slack of every plane.
    fn is_empty(&self) -> bool {
        self.lo > self.hi
    }

    /// Whether `plane` meets the line outside its kept stretch (only asked of a plane at a
    /// well-conditioned angle to the line, [`SCREEN_CONDITION`]; never of one nearly along it).
    fn misses(&self, plane: &HalfSpace) -> bool {
        let along = plane.normal.dot(&self.direction);
        if along.abs() < SCREEN_CONDITION {
            return false;
        }
        let t = (plane.offset - plane.normal.dot(&self.point)) / along;
        t < self.lo || t > self.hi
    }
}

/// The box around the scene within which a bounded P must lie (m from the cameras' centroid).
const REACH: f64 = 20.0;

/// `planes` and the box of half-width [`REACH`] about `centre` (m): a bounded P stays inside
/// it, and a vertex on it means P reaches it, i.e. is unbounded.
fn boxed(planes: &[HalfSpace], centre: Vec3) -> Vec<HalfSpace> {
    let mut boxed = planes.to_vec();
    for axis in [Vec3::x(), Vec3::y(), Vec3::z()] {
        for sign in [1.0, -1.0] {
            let n = axis * sign;
            boxed.push(HalfSpace {
                normal: n,
                offset: n.dot(&centre) + REACH,
            });
        }
    }
    boxed
}

/// Preshapes the object seen in `views` (camera and silhouette box per view), above
/// `table_plane` ([a, b, c, d], unit upward normal) when given; `margin` enlarges the
/// ellipsoid beyond the vertex that needs the largest (e.g. 0.05 for 5 %).
pub fn preshape(
    views: &[(Camera, PixelBox)],
    table_plane: Option<[f64; 4]>,
    margin: f64,
) -> Result<Preshape, PreshapeError> {
    let mut planes = Vec::with_capacity(4 * views.len() + 1);
    for (camera, bbox) in views {
        planes.extend(box_planes(camera, bbox).ok_or(PreshapeError::Degenerate)?);
    }
    if let Some([a, b, c, d]) = table_plane {
        // a x + b y + c z + d ≥ 0  ⇔  −(a, b, c)·x ≤ d
        planes.push(HalfSpace {
            normal: -Vec3::new(a, b, c),
            offset: d,
        });
    }
    let centre = views.iter().map(|(c, _)| c.centre()).sum::<Vec3>() / views.len().max(1) as f64;
    let scale = views
        .iter()
        .map(|(c, _)| (c.centre() - centre).norm())
        .fold(0.1, f64::max);
    let all = vertices(&boxed(&planes, centre), scale);
    if all.is_empty() {
        return Err(PreshapeError::Empty);
    }
    let far = REACH * 0.999;
    if all.iter().any(|v| (v - centre).abs().max() >= far) {
        return Err(PreshapeError::Unbounded);
    }
    let vertices = all;
    let mean = vertices.iter().sum::<Vec3>() / vertices.len() as f64;
    let mut inertia = Matrix3::zeros();
    for v in &vertices {
        let d = v - mean;
        inertia += d * d.transpose();
    }
    let eig = SymmetricEigen::new(inertia);
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| eig.eigenvalues[b].total_cmp(&eig.eigenvalues[a]));
    let mut axes = Matrix3::from_columns(&order.map(|k| eig.eigenvectors.column(k).into_owned()));
    if axes.determinant() < 0.0 {
        // a right-handed frame, so that grids laid on the ellipsoid are wound outward
        axes.set_column(2, &(-axes.column(2)));
    }
    let spread = Vec3::from_iterator(order.iter().map(|&k| eig.eigenvalues[k].max(0.0).sqrt()));
    if spread.min() <= 1e-9 * scale {
        return Err(PreshapeError::Degenerate);
    }
    let unit = Ellipsoid {
        centre: mean,
        axes,
        semi_axes: spread,
    };
    let need = vertices.iter().map(|v| unit.level(v)).fold(0.0, f64::max);
    let ellipsoid = Ellipsoid {
        semi_axes: spread * need * (1.0 + margin),
        ..unit
    };
    Ok(Preshape {
        planes,
        vertices,
        inertia,
        ellipsoid,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::mesh::builtin;
    use crate::stations::StationLayout;

    /// Exact boxes of the projections of `mesh`'s vertices (the mesh is convex here).
    fn views_of(mesh: &crate::mesh::Mesh, layout: &StationLayout) -> Vec<(Camera, PixelBox)> {
        let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
        boxes(mesh, layout.cameras(i, Vec3::new(0.0, 0.0, 0.035), 0.3))
    }

    fn boxes(mesh: &crate::mesh::Mesh, cameras: Vec<Camera>) -> Vec<(Camera, PixelBox)> {
        cameras
            .into_iter()
            .map(|c| {
                let (mut lo, mut hi) = ([f64::MAX; 2], [f64::MIN; 2]);
                for v in &mesh.vertices {
                    let p = c.project(v).unwrap();
                    lo = [lo[0].min(p.x), lo[1].min(p.y)];
                    hi = [hi[0].max(p.x), hi[1].max(p.y)];
                }
                let b = PixelBox {
                    umin: lo[0].floor() as u32,
                    vmin: lo[1].floor() as u32,
                    umax: hi[0].floor() as u32,
                    vmax: hi[1].floor() as u32,
                };
                (c, b)
            })
            .collect()
    }

    #[test]
    fn the_polyhedron_contains_the_object_and_the_ellipsoid_contains_the_polyhedron() {
        let mesh = builtin::cuboid(Vec3::new(0.08, 0.05, 0.07));
        let views = views_of(&mesh, &StationLayout::paper13());
        let p = preshape(&views, Some([0.0, 0.0, 1.0, 0.0]), 0.05).unwrap();
        for v in &mesh.vertices {
            for h in &p.planes {
                assert!(h.excess(v) <= 1e-9, "object vertex outside P");
            }
        }
        for v in &p.vertices {
            assert!(p.ellipsoid.level(v) <= 1.0 / 1.05 + 1e-9);
            assert!(v.z >= -1e-9, "P reaches below the table");
        }
        // the major axis of a box 8 × 5 × 7 cm standing on the table is along x
        assert!(
            p.ellipsoid.axes.column(0).x.abs() > 0.9,
            "{}",
            p.ellipsoid.axes
        );
        assert!((p.ellipsoid.centre.xy()).norm() < 0.005);
    }

    #[test]
    fn the_screened_vertices_are_every_triple_s() {
        // the views of a box and of the teddy, with and without the table, as preshape sees them
        let table = HalfSpace {
            normal: -Vec3::z(),
            offset: 0.0,
        };
        for mesh in [
            builtin::cuboid(Vec3::new(0.08, 0.05, 0.07)),
            builtin::teddy(),
        ] {
            for layout in [StationLayout::paper13(), "top+ring:4@30".parse().unwrap()] {
                let views = views_of(&mesh, &layout);
                let mut planes: Vec<HalfSpace> = views
                    .iter()
                    .flat_map(|(c, b)| box_planes(c, b).unwrap())
                    .collect();
                for with_table in [false, true] {
                    if with_table {
                        planes.push(table);
                    }
                    let all = boxed(&planes, Vec3::new(0.0, 0.0, 0.2));
                    let screened = vertices(&all, 0.3);
                    assert!(screened.len() >= 8);
                    assert_eq!(screened, vertices_screened(&all, 0.3, false));
                }
            }
        }
    }

    proptest::proptest! {
        /// Random polytopes about the origin, with repeated, opposite and nearly parallel
        /// planes among them (the screen's ill-conditioned cases).
        #[test]
        fn random_polytopes_have_every_triple_s_vertices(seed in 0u64..400, n in 4usize..24) {
            let mut rng = crate::rng::SplitMix64::new(seed);
            let mut planes = Vec::new();
            for _ in 0..n {
                let normal = rng.next_unit_vector();
                let offset = 0.05 + 0.1 * rng.next_f64();
                planes.push(HalfSpace { normal, offset });
                match rng.next_u64() % 5 {
                    0 => planes.push(HalfSpace { normal, offset }),
                    1 => planes.push(HalfSpace { normal: -normal, offset }),
                    2 => {
                        let tilted = (normal + rng.next_unit_vector() * 1e-4).normalize();
                        planes.push(HalfSpace { normal: tilted, offset: offset + 1e-9 });
                    }
                    _ => {}
                }
            }
            let all = boxed(&planes, Vec3::zeros());
            proptest::prop_assert_eq!(vertices(&all, 0.3), vertices_screened(&all, 0.3, false));
        }
    }

    #[test]
    fn views_from_one_side_or_inconsistent_poses_are_errors() {
        let mesh = builtin::sphere(0.03, 24);
        // three views from (nearly) one place: their pyramids share a far region without end
        let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
        let cams = (0..3)
            .map(|k| {
                let eye = Vec3::new(0.3, 0.001 * k as f64, 0.13);
                Camera::look_at(i, eye, Vec3::new(0.0, 0.0, 0.03))
            })
            .collect();
        let views = boxes(&mesh, cams);
        assert_eq!(preshape(&views, None, 0.05), Err(PreshapeError::Unbounded));
        let mut bad = views_of(&mesh, &StationLayout::paper13());
        bad[3].1 = PixelBox {
            umin: 2,
            vmin: 2,
            umax: 10,
            vmax: 10,
        };
        assert_eq!(preshape(&bad, None, 0.05), Err(PreshapeError::Empty));
        let ok = views_of(&mesh, &StationLayout::paper13());
        assert_eq!(
            preshape(&ok, None, 0.05).err(),
            None,
            "the paper13 views bound the sphere even without the table"
        );
    }
}

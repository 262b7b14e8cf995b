//! The virtual forces of §V-B on each contact, and their projection on the tangent plane (§V-A).

use crate::hand::HandPreshape;
use crate::Vec3;
use nalgebra::Matrix3;

/// The gains of §V-B and the threshold ε_f; defaults from §VII-A.
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Gains {
    /// k_Π (N per unit length; see `LengthUnit`): toward the grasp plane.
    pub k_plane: f64,
    /// k_e (N/rad): toward an equilateral grasp. Default 5, not the paper's 1: with angles in
    /// radians, k_e = 1 balances the unit area force 37° off equilateral on the teddy bear's
    /// section (and 6.8° on a triaxial ellipsoid); 5 brings both within 1°.
    pub k_equilateral: f64,
    /// k_a (N): enlarging the grasp polygon.
    pub k_area: f64,
    /// k_cm (N per unit length): the grasp plane toward the centre of mass.
    pub k_cm: f64,
    /// k_o (N per unit length), beyond the paper: toward the plane through the contacts'
    /// centroid normal to the approach, which the palm keeps (0: the paper's forces alone; see
    /// the planner module).
    pub k_orientation: f64,
    /// ε_f (N): a contact moves while its tangential force exceeds this.
    pub epsilon_f: f64,
}

impl Default for Gains {
    fn default() -> Self {
        Self {
            k_plane: 1.0,
            k_equilateral: 5.0,
            k_area: 1.0,
            k_cm: 1.0,
            k_orientation: 5.0,
            epsilon_f: 0.002,
        }
    }
}

/// The grasp plane Π: the least-squares plane through the contacts.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GraspPlane {
    /// The contacts' centroid (m).
    pub centroid: Vec3,
    /// Unit normal, on the side of `up`.
    pub normal: Vec3,
}

impl GraspPlane {
    /// The least-squares plane through `points`, its normal turned toward `up` (for three points
    /// the plane through them).
    pub fn fit(points: &[Vec3], up: &Vec3) -> Self {
        let centroid = points.iter().sum::<Vec3>() / points.len() as f64;
        // three points not in a line: the normal of their triangle, without an eigensolve (the
        // climbs' candidate filter fits a plane to every candidate)
        if let [a, b, c] = points {
            let cross = (b - a).cross(&(c - a));
            if cross.norm() > 1e-9 * (b - a).norm() * (c - a).norm() {
                let normal = cross.normalize();
                let normal = if normal.dot(up) < 0.0 {
                    -normal
                } else {
                    normal
                };
                return Self { centroid, normal };
            }
        }
        let mut scatter = Matrix3::zeros();
        for p in points {
            let d = p - centroid;
            scatter += d * d.transpose();
        }
        let eig = scatter.symmetric_eigen();
        let k = eig.eigenvalues.imin();
        let mut normal: Vec3 = eig.eigenvectors.column(k).into();
        if normal.dot(up) < 0.0 {
            normal = -normal;
        }
        Self { centroid, normal }
    }

    /// The plane of the hand preshape's grasp points, the plane the fingers close in (its
    /// normal toward the palm, against the approach).
    pub fn of_preshape(preshape: &HandPreshape) -> Self {
        Self::fit(&preshape.contacts, &-preshape.approach)
    }

    /// The angle (rad, 0 to π/2) between this plane and the plane of unit normal `normal`.
    pub fn tilt_from(&self, normal: &Vec3) -> f64 {
        self.normal.dot(normal).abs().min(1.0).acos()
    }

    /// The projection of `p` on the plane.
    pub fn project(&self, p: &Vec3) -> Vec3 {
        p - self.normal * (p - self.centroid).dot(&self.normal)
    }

    /// The largest distance of `points` from the plane (m).
    pub fn residual(&self, points: &[Vec3]) -> f64 {
        points
            .iter()
            .map(|p| (p - self.centroid).dot(&self.normal).abs())
            .fold(0.0, f64::max)
    }
}

/// The forces on one contact (N, world frame).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactForces {
    /// f_Π, f_e, f_a, f_cm, f_b, and the orientation force f_o.
    pub plane: Vec3,
    pub equilateral: Vec3,
    pub area: Vec3,
    pub center_of_mass: Vec3,
    pub barrier: Vec3,
    pub orientation: Vec3,
    /// f'_i = f_i − (f_iᵀ v_i) v_i, the sum projected on the tangent plane.
    pub tangential: Vec3,
    /// f'_i less its part that would carry the contact out of its finger's reach (the
    /// planner's gradient projection on the reachable set; `tangential` where the finger
    /// reaches with room to spare, and as [`contact_forces`] returns it).
    pub free: Vec3,
    /// θ_i, the angle to the next contact about the plane normal (rad).
    pub angle: f64,
}

/// The angle from `a` to `b` about `axis`, in [0, 2π).
pub fn angle_about(a: &Vec3, b: &Vec3, axis: &Vec3) -> f64 {
    let t = a.cross(b).dot(axis).atan2(a.dot(b));
    if t < 0.0 {
        t + std::f64::consts::TAU
    } else {
        t
    }
}

/// The forces of §V-B on contacts `points` (m, in finger order counter-clockwise about `up`)
/// with outward unit normals `normals`, centre of mass `c_m` and barrier forces `barrier` (N);
/// `up` orients the plane normal, about which the contacts go counter-clockwise.
///
/// `length` (m) is the unit the distances of f_Π and f_cm are measured in: 1 takes the paper's
/// formulas in metres; the planner passes the object's size (see [`super::LengthUnit`]).
pub fn contact_forces(
    points: &[Vec3],
    normals: &[Vec3],
    c_m: &Vec3,
    barrier: &[Vec3],
    up: &Vec3,
    gains: &Gains,
    length: f64,
) -> (GraspPlane, Vec<ContactForces>) {
    let n = points.len();
    let plane = GraspPlane::fit(points, up);
    let on_plane: Vec<Vec3> = points.iter().map(|p| plane.project(p)).collect();
    let c_pi = plane.project(c_m);
    let f_cm = (c_m - c_pi) * (gains.k_cm / length);
    let slot = std::f64::consts::TAU / n as f64;
    let forces = (0..n)
        .map(|i| {
            let j = (i + 1) % n;
            let (ri, rj) = (on_plane[i] - c_pi, on_plane[j] - c_pi);
            let angle = angle_about(&ri, &rj, &plane.normal);
            let radial = ri.try_normalize(1e-12).unwrap_or_else(Vec3::zeros);
            let tangent = plane.normal.cross(&radial);
            let plane_force = (on_plane[i] - points[i]) * (gains.k_plane / length);
            let equilateral = tangent * (gains.k_equilateral * (angle - slot));
            let area = radial * gains.k_area;
            // the plane the palm keeps: through the contacts' centroid, normal to `up`
            let level = up * (points[i] - plane.centroid).dot(up);
            let orientation = -level * (gains.k_orientation / length);
            let total = plane_force + equilateral + area + f_cm + barrier[i] + orientation;
            let v = normals[i];
            let tangential = total - v * total.dot(&v);
            ContactForces {
                plane: plane_force,
                equilateral,
                area,
                center_of_mass: f_cm,
                barrier: barrier[i],
                orientation,
                tangential,
                free: tangential,
                angle,
            }
        })
        .collect();
    (plane, forces)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The forces on three contacts with the default gains, no barrier, distances in metres,
    /// the plane normal toward +z.
    fn forces_at(
        points: &[Vec3],
        normals: &[Vec3],
        c_m: &Vec3,
    ) -> (GraspPlane, Vec<ContactForces>) {
        let barrier = [Vec3::zeros(); 3];
        contact_forces(
            points,
            normals,
            c_m,
            &barrier,
            &Vec3::z(),
            &Gains::default(),
            1.0,
        )
    }

    #[test]
    fn three_points_fit_the_plane_the_least_squares_fit_finds() {
        // the triangle's normal against the eigensolve of the scatter (four points, one of them
        // a copy, take the least-squares path with the same plane)
        let mut rng = crate::rng::SplitMix64::new(9);
        let mut point = || Vec3::from_fn(|_, _| rng.next_f64() * 0.1 - 0.05);
        for _ in 0..200 {
            let p = [point(), point(), point()];
            let up = point();
            let fast = GraspPlane::fit(&p, &up);
            let full = GraspPlane::fit(&[p[0], p[1], p[2], p[0]], &up);
            assert!(
                (fast.normal - full.normal).norm() < 1e-9,
                "{fast:?} {full:?}"
            );
            assert!(fast.normal.dot(&up) >= 0.0 && (fast.normal.norm() - 1.0).abs() < 1e-12);
            assert!(fast.residual(&p) < 1e-15);
        }
        // in a line: the eigensolve's answer, some plane containing them
        let line = [Vec3::zeros(), Vec3::x(), Vec3::x() * 2.0];
        let plane = GraspPlane::fit(&line, &Vec3::z());
        assert!(plane.residual(&line) < 1e-12 && plane.normal.x.abs() < 1e-9);
    }

    #[test]
    fn an_equilateral_planar_grasp_through_the_centre_feels_only_the_area_force() {
        let up = Vec3::z();
        let points: Vec<Vec3> = (0..3)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 3.0;
                Vec3::new(0.05 * a.cos(), 0.05 * a.sin(), 0.02)
            })
            .collect();
        let normals: Vec<Vec3> = points
            .iter()
            .map(|p| Vec3::new(p.x, p.y, 0.0).normalize())
            .collect();
        let c_m = Vec3::new(0.0, 0.0, 0.02);
        let (plane, f) = forces_at(&points, &normals, &c_m);
        assert!((plane.normal - up).norm() < 1e-9);
        for c in &f {
            assert!(
                c.plane.norm() < 1e-12
                    && c.equilateral.norm() < 1e-9
                    && c.center_of_mass.norm() < 1e-12
            );
            assert!((c.angle - std::f64::consts::TAU / 3.0).abs() < 1e-9);
            // the area force is radial, along the normal: nothing tangential
            assert!(c.tangential.norm() < 1e-9, "{}", c.tangential);
        }
    }

    #[test]
    fn each_force_pulls_the_way_section_v_b_says() {
        // contact 1 lifted out of the plane of 0 and 2 and crowded toward contact 2
        let points = vec![
            Vec3::new(0.05, 0.0, 0.0),
            Vec3::new(-0.045, 0.03, 0.01),
            Vec3::new(-0.025, -0.043, 0.0),
        ];
        let normals = vec![Vec3::x(), Vec3::x(), Vec3::x()];
        let c_m = Vec3::new(0.0, 0.0, 0.02);
        let (plane, f) = forces_at(&points, &normals, &c_m);
        // the plane force points back to the plane, the centre-of-mass force from the plane to c_m
        for (c, p) in f.iter().zip(&points) {
            assert!(
                c.plane
                    .dot(&((p - plane.centroid).dot(&plane.normal) * plane.normal))
                    <= 0.0
            );
            assert!(c.center_of_mass.dot(&(c_m - plane.project(&c_m))) >= 0.0);
        }
        // the angles go round once
        let total: f64 = f.iter().map(|c| c.angle).sum();
        assert!((total - std::f64::consts::TAU).abs() < 1e-9);
        // contact 0 has the widest gap to its next: it is pushed toward it, contact 1 away from 2
        assert!(f[0].angle > 2.1 && f[0].equilateral.dot(&(points[1] - points[0])) > 0.0);
    }
}

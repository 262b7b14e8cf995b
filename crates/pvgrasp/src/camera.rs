//! The pinhole camera with radial-tangential (OpenCV) distortion, and the pose conventions.
//!
//! Internally a camera is held in the OpenCV convention: camera frame x right, y down, z forward
//! (along the optical axis), with the world-to-camera isometry `x_c = R x_w + t`. The
//! `transforms.json` convention (nerfstudio, OpenGL: camera looks along its own −z, +y up) is
//! converted once, at the boundary, by [`Camera::from_opengl_camera_to_world`] and
//! [`Camera::opengl_camera_to_world`].
//!
//! Pixels: column u grows right, row v grows down; pixel (i, j) covers [i, i+1) × [j, j+1)
//! and its centre is (i + ½, j + ½) (nerfstudio's convention).

use crate::Vec3;
use nalgebra::{Isometry3, Matrix3, Matrix4, Point2, Rotation3, Translation3, UnitQuaternion};

/// OpenCV lens distortion of normalised image coordinates: radial k1, k2, k3 and tangential
/// p1, p2 (dimensionless).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Distortion {
    pub k1: f64,
    pub k2: f64,
    pub k3: f64,
    pub p1: f64,
    pub p2: f64,
}

impl Distortion {
    /// Whether every coefficient is zero (an ideal pinhole).
    pub fn is_zero(&self) -> bool {
        *self == Self::default()
    }

    /// Distorted normalised coordinates of the ideal normalised point (x, y) = (X/Z, Y/Z).
    #[inline]
    pub fn distort(&self, x: f64, y: f64) -> (f64, f64) {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        let xd = x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
        let yd = y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
        (xd, yd)
    }

    /// Ideal normalised coordinates whose distortion is (xd, yd): Newton's method on the
    /// distortion map, to 1e-12 or 20 iterations. Returns `None` where it does not converge
    /// (far outside the lens's valid field).
    pub fn undistort(&self, xd: f64, yd: f64) -> Option<(f64, f64)> {
        if self.is_zero() {
            return Some((xd, yd));
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..20 {
            let (fx, fy) = self.distort(x, y);
            let (ex, ey) = (fx - xd, fy - yd);
            if ex.abs() < 1e-12 && ey.abs() < 1e-12 {
                return Some((x, y));
            }
            // Jacobian by central differences: the map is smooth and cheap.
            let h = 1e-7;
            let (ax, ay) = self.distort(x + h, y);
            let (bx, by) = self.distort(x - h, y);
            let (cx, cy) = self.distort(x, y + h);
            let (dx, dy) = self.distort(x, y - h);
            let (j11, j21) = ((ax - bx) / (2.0 * h), (ay - by) / (2.0 * h));
            let (j12, j22) = ((cx - dx) / (2.0 * h), (cy - dy) / (2.0 * h));
            let det = j11 * j22 - j12 * j21;
            if det.abs() < 1e-12 || !det.is_finite() {
                return None;
            }
            x -= (j22 * ex - j12 * ey) / det;
            y -= (-j21 * ex + j11 * ey) / det;
        }
        let (fx, fy) = self.distort(x, y);
        ((fx - xd).abs() < 1e-9 && (fy - yd).abs() < 1e-9).then_some((x, y))
    }
}

/// Intrinsic parameters: focal lengths and principal point in pixels, image size, distortion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Intrinsics {
    /// Focal length along u (px), `fl_x`.
    pub fx: f64,
    /// Focal length along v (px), `fl_y`.
    pub fy: f64,
    /// Principal point u (px), in the continuous pixel coordinates above.
    pub cx: f64,
    /// Principal point v (px).
    pub cy: f64,
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    pub distortion: Distortion,
}

impl Intrinsics {
    /// An ideal pinhole of `width` × `height` pixels with vertical field of view `fov_v`
    /// (radians), square pixels and the principal point at the image centre.
    pub fn from_vertical_fov(width: u32, height: u32, fov_v: f64) -> Self {
        let f = 0.5 * height as f64 / (0.5 * fov_v).tan();
        Self {
            fx: f,
            fy: f,
            cx: 0.5 * width as f64,
            cy: 0.5 * height as f64,
            width,
            height,
            distortion: Distortion::default(),
        }
    }

    /// Pixel coordinates (u, v) of a point given in the camera frame (m); `None` when the point
    /// is not in front of the camera.
    #[inline]
    pub fn project_camera_point(&self, p: &Vec3) -> Option<Point2<f64>> {
        if p.z <= 1e-12 {
            return None;
        }
        let (x, y) = (p.x / p.z, p.y / p.z);
        // an ideal pinhole's distortion is the identity, to the bit (the membrane projects
        // every point of every sweep: without the polynomial it comes to rest 10% sooner)
        let (x, y) = if self.distortion.is_zero() {
            (x, y)
        } else {
            self.distortion.distort(x, y)
        };
        Some(Point2::new(self.fx * x + self.cx, self.fy * y + self.cy))
    }

    /// The unit direction, in the camera frame, of the ray through pixel coordinates (u, v).
    pub fn pixel_direction(&self, u: f64, v: f64) -> Option<Vec3> {
        let (x, y) = self
            .distortion
            .undistort((u - self.cx) / self.fx, (v - self.cy) / self.fy)?;
        Some(Vec3::new(x, y, 1.0).normalize())
    }

    /// Whether pixel coordinates (u, v) lie inside the image.
    pub fn contains(&self, p: &Point2<f64>) -> bool {
        p.x >= 0.0 && p.y >= 0.0 && p.x < self.width as f64 && p.y < self.height as f64
    }
}

/// A ray in the world frame: `origin` (m) and unit `direction`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    pub origin: Vec3,
    pub direction: Vec3,
}

/// Why a 4 × 4 matrix is not a camera pose.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PoseError {
    #[error("has a non-finite entry")]
    NonFinite,
    #[error("is not rigid: its rotation part deviates from orthonormal by {0:.2e}")]
    NotOrthonormal(f64),
    #[error("is a reflection (determinant of its rotation part is {0:.3})")]
    Reflection(f64),
    #[error("has a last row {0:?} instead of [0, 0, 0, 1]")]
    LastRow([f64; 4]),
}

/// A calibrated camera: intrinsics and pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    pub intrinsics: Intrinsics,
    /// World-to-camera isometry in the OpenCV camera convention.
    pub world_to_camera: Isometry3<f64>,
}

/// Flips camera y and z: OpenGL camera axes ↔ OpenCV camera axes.
fn gl_cv_flip() -> Matrix3<f64> {
    Matrix3::from_diagonal(&Vec3::new(1.0, -1.0, -1.0))
}

impl Camera {
    /// A camera at `eye` (m) looking at `target`, with image rows running downward and image
    /// "up" as close to world +z as possible; looking straight down, image up is world +y.
    pub fn look_at(intrinsics: Intrinsics, eye: Vec3, target: Vec3) -> Self {
        let forward = (target - eye).normalize();
        let right = match forward.cross(&Vec3::z()).try_normalize(1e-6) {
            Some(r) => r,
            // Looking along ±z: take image right as world +x (so up is +y looking down).
            None => Vec3::x() * forward.z.signum() * -1.0,
        };
        let down = forward.cross(&right);
        let c2w = Matrix3::from_columns(&[right, down, forward]);
        let rot = Rotation3::from_matrix_unchecked(c2w.transpose());
        let t = -(rot * eye);
        Self {
            intrinsics,
            world_to_camera: Isometry3::from_parts(Translation3::from(t), rot.into()),
        }
    }

    /// A camera from a camera-to-world matrix in the OpenGL convention of `transforms.json`.
    /// The rotation part must be orthonormal to 1e-4 with determinant +1; a 3 × 4 matrix may be
    /// given as a 4 × 4 with last row [0, 0, 0, 1] (checked to 1e-9).
    pub fn from_opengl_camera_to_world(
        intrinsics: Intrinsics,
        m: &Matrix4<f64>,
    ) -> Result<Self, PoseError> {
        if !m.iter().all(|x| x.is_finite()) {
            return Err(PoseError::NonFinite);
        }
        let last = [m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]];
        if (last[0].abs() + last[1].abs() + last[2].abs() + (last[3] - 1.0).abs()) > 1e-9 {
            return Err(PoseError::LastRow(last));
        }
        let r_gl: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into();
        let dev = (r_gl.transpose() * r_gl - Matrix3::identity()).abs().max();
        if dev > 1e-4 {
            return Err(PoseError::NotOrthonormal(dev));
        }
        let det = r_gl.determinant();
        if det < 0.0 {
            return Err(PoseError::Reflection(det));
        }
        let r_cv_c2w = r_gl * gl_cv_flip();
        // Re-orthonormalise so that float32 round-off in files does not accumulate.
        let svd = r_cv_c2w.svd(true, true);
        let (u, v_t) = (svd.u.expect("requested"), svd.v_t.expect("requested"));
        let rot_c2w = Rotation3::from_matrix_unchecked(u * v_t);
        let centre = Vec3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
        let rot = rot_c2w.inverse();
        let t = -(rot * centre);
        Ok(Self {
            intrinsics,
            world_to_camera: Isometry3::from_parts(
                Translation3::from(t),
                UnitQuaternion::from(rot),
            ),
        })
    }

    /// The camera-to-world matrix in the OpenGL convention of `transforms.json`.
    pub fn opengl_camera_to_world(&self) -> Matrix4<f64> {
        let c2w = self.world_to_camera.inverse();
        let r = c2w.rotation.to_rotation_matrix().into_inner() * gl_cv_flip();
        let mut m = Matrix4::identity();
        m.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        m.fixed_view_mut::<3, 1>(0, 3)
            .copy_from(&c2w.translation.vector);
        m
    }

    /// The optical centre in the world frame (m).
    pub fn centre(&self) -> Vec3 {
        self.world_to_camera.inverse().translation.vector
    }

    /// The optical axis (unit, world frame), pointing away from the camera.
    pub fn forward(&self) -> Vec3 {
        self.world_to_camera.rotation.inverse() * Vec3::z()
    }

    /// A world point (m) in the camera frame (OpenCV axes).
    #[inline]
    pub fn to_camera(&self, p: &Vec3) -> Vec3 {
        self.world_to_camera.rotation * p + self.world_to_camera.translation.vector
    }

    /// Pixel coordinates of a world point (m); `None` behind the camera.
    #[inline]
    pub fn project(&self, p: &Vec3) -> Option<Point2<f64>> {
        self.intrinsics.project_camera_point(&self.to_camera(p))
    }

    /// The world ray through pixel coordinates (u, v); `None` where undistortion fails.
    pub fn pixel_ray(&self, u: f64, v: f64) -> Option<Ray> {
        let d = self.intrinsics.pixel_direction(u, v)?;
        Some(Ray {
            origin: self.centre(),
            direction: self.world_to_camera.rotation.inverse() * d,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn intrinsics() -> Intrinsics {
        Intrinsics::from_vertical_fov(1280, 960, 40f64.to_radians())
    }

    /// The ideal pinhole's shortcut (no distortion polynomial) gives the pixels the
    /// polynomial with zero coefficients gives, to the bit.
    #[test]
    fn an_ideal_pinhole_projects_as_its_zero_polynomial_does() {
        let i = intrinsics();
        let mut rng = crate::rng::SplitMix64::new(8);
        for _ in 0..10_000 {
            let p = Vec3::new(
                rng.next_f64() - 0.5,
                rng.next_f64() - 0.5,
                rng.next_f64() * 2.0 + 1e-3,
            );
            let (x, y) = i.distortion.distort(p.x / p.z, p.y / p.z);
            let uv = i.project_camera_point(&p).unwrap();
            assert_eq!(uv.x.to_bits(), (i.fx * x + i.cx).to_bits());
            assert_eq!(uv.y.to_bits(), (i.fy * y + i.cy).to_bits());
        }
    }

    #[test]
    fn look_at_puts_the_target_at_the_principal_point_with_z_up_in_the_image() {
        let cam = Camera::look_at(
            intrinsics(),
            Vec3::new(0.3, 0.1, 0.2),
            Vec3::new(0.0, 0.0, 0.05),
        );
        let p = cam.project(&Vec3::new(0.0, 0.0, 0.05)).unwrap();
        assert!((p.x - 640.0).abs() < 1e-9 && (p.y - 480.0).abs() < 1e-9);
        let above = cam.project(&Vec3::new(0.0, 0.0, 0.08)).unwrap();
        assert!(above.y < p.y, "world up must be image up");
        let top = Camera::look_at(intrinsics(), Vec3::new(0.0, 0.0, 0.5), Vec3::zeros());
        let py = top.project(&Vec3::new(0.0, 0.05, 0.0)).unwrap();
        let px = top.project(&Vec3::new(0.05, 0.0, 0.0)).unwrap();
        assert!(py.y < 480.0 && px.x > 640.0, "top view: +y up, +x right");
    }

    #[test]
    fn opengl_pose_round_trips_and_matches_the_nerfstudio_projection() {
        let cam = Camera::look_at(
            intrinsics(),
            Vec3::new(-0.2, 0.25, 0.15),
            Vec3::new(0.01, 0.0, 0.04),
        );
        let m = cam.opengl_camera_to_world();
        let back = Camera::from_opengl_camera_to_world(cam.intrinsics, &m).unwrap();
        let p = Vec3::new(0.02, -0.01, 0.06);
        let (a, b) = (cam.project(&p).unwrap(), back.project(&p).unwrap());
        assert!((a - b).norm() < 1e-9);
        // nerfstudio: p_c = R^T (p - t) with GL axes, u = cx + fx x/(-z), v = cy - fy y/(-z)
        let r = m.fixed_view::<3, 3>(0, 0);
        let t = Vec3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]);
        let pc = r.transpose() * (p - t);
        let u = 640.0 + cam.intrinsics.fx * pc.x / -pc.z;
        let v = 480.0 - cam.intrinsics.fy * pc.y / -pc.z;
        assert!(
            (a.x - u).abs() < 1e-9 && (a.y - v).abs() < 1e-9,
            "{a} vs {u} {v}"
        );
    }

    #[test]
    fn non_rigid_and_reflected_poses_are_rejected() {
        let i = intrinsics();
        let mut m = Matrix4::identity();
        m[(0, 0)] = 1.1;
        assert!(matches!(
            Camera::from_opengl_camera_to_world(i, &m),
            Err(PoseError::NotOrthonormal(_))
        ));
        let mut m = Matrix4::identity();
        m[(2, 2)] = -1.0;
        assert!(matches!(
            Camera::from_opengl_camera_to_world(i, &m),
            Err(PoseError::Reflection(_))
        ));
        let mut m = Matrix4::identity();
        m[(1, 1)] = f64::NAN;
        assert!(matches!(
            Camera::from_opengl_camera_to_world(i, &m),
            Err(PoseError::NonFinite)
        ));
        let mut m = Matrix4::identity();
        m[(3, 0)] = 0.5;
        assert!(matches!(
            Camera::from_opengl_camera_to_world(i, &m),
            Err(PoseError::LastRow(_))
        ));
    }

    #[test]
    fn distortion_round_trips_and_pixel_rays_hit_their_points() {
        let mut i = intrinsics();
        i.distortion = Distortion {
            k1: -0.12,
            k2: 0.03,
            k3: 0.001,
            p1: 0.0015,
            p2: -0.0008,
        };
        for &(x, y) in &[(0.0, 0.0), (0.3, -0.2), (-0.35, 0.28), (0.1, 0.33)] {
            let (xd, yd) = i.distortion.distort(x, y);
            let (ux, uy) = i.distortion.undistort(xd, yd).unwrap();
            assert!((ux - x).abs() < 1e-10 && (uy - y).abs() < 1e-10);
        }
        let cam = Camera::look_at(i, Vec3::new(0.25, -0.1, 0.2), Vec3::zeros());
        let p = Vec3::new(0.03, 0.02, 0.01);
        let uv = cam.project(&p).unwrap();
        let ray = cam.pixel_ray(uv.x, uv.y).unwrap();
        let along = (p - ray.origin).dot(&ray.direction);
        assert!((ray.origin + along * ray.direction - p).norm() < 1e-9);
    }
}

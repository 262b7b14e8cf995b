//! Pictures of 3-D results for people: a small z-buffered, shaded rasteriser for surfaces,
//! lines and dots, as in the paper's Figs. 10 and 11.
//!
//! A [`Canvas`] is one view through a pinhole [`Camera`] onto a white background. Surfaces are
//! shaded Lambertian under a light from the viewer's upper left plus an ambient term, both sides
//! lit (the membrane's inside shows where it is open to the view); lines and dots are depth
//! tested against the surfaces with a small tolerance so that a path drawn on a surface stays
//! visible and a path behind it is hidden. The canvas renders at twice the picture's size and
//! averages 2 × 2 pixels, so edges are smooth. [`figures`] makes the report's pictures from a
//! planned grasp.

pub mod figures;

use crate::camera::{Camera, Intrinsics};
use crate::mesh::Mesh;
use crate::render::raster::rasterize_triangle;
use crate::Vec3;
use image::RgbImage;

/// Linear RGB in [0, 1].
pub type Color = [f32; 3];

/// How far in front of a surface (fraction of the depth) a line still counts as on it.
const LINE_TOLERANCE: f64 = 4e-3;

/// Supersampling factor in each direction.
const SUPERSAMPLE: u32 = 2;

/// One view being drawn (see the module documentation).
pub struct Canvas {
    camera: Camera,
    width: usize,
    height: usize,
    color: Vec<Color>,
    /// Inverse camera depth of what is drawn at each sample (0: nothing).
    inv_depth: Vec<f64>,
    /// Unit direction toward the light (world frame).
    toward_light: Vec3,
}

impl Canvas {
    /// A `width` × `height` picture from `eye` (m) looking at `target`, with a vertical field of
    /// view of `fov_v` (rad).
    pub fn new(width: u32, height: u32, fov_v: f64, eye: Vec3, target: Vec3) -> Self {
        let (w, h) = (width.max(1) * SUPERSAMPLE, height.max(1) * SUPERSAMPLE);
        let camera = Camera::look_at(Intrinsics::from_vertical_fov(w, h, fov_v), eye, target);
        let c2w = camera.world_to_camera.rotation.inverse();
        let toward_light = (c2w * Vec3::new(-0.45, -0.6, -1.0)).normalize();
        Self {
            camera,
            width: w as usize,
            height: h as usize,
            color: vec![[1.0; 3]; (w * h) as usize],
            inv_depth: vec![0.0; (w * h) as usize],
            toward_light,
        }
    }

    /// A view that frames a sphere of `radius` (m) about `target` in a `width` × `height`
    /// picture, seen from `azimuth` (rad, about +z from +x) and `elevation` (rad above the
    /// horizontal).
    pub fn framing(
        width: u32,
        height: u32,
        target: Vec3,
        radius: f64,
        azimuth: f64,
        elevation: f64,
    ) -> Self {
        let fov_v = 30f64.to_radians();
        let aspect = width as f64 / height.max(1) as f64;
        let half = (fov_v / 2.0).tan() * aspect.min(1.0);
        let distance = radius.max(1e-6) / half.atan().sin() * 1.05;
        let dir = Vec3::new(
            elevation.cos() * azimuth.cos(),
            elevation.cos() * azimuth.sin(),
            elevation.sin(),
        );
        Self::new(width, height, fov_v, target + dir * distance, target)
    }

    /// Camera-frame point of `p` and its sample coordinates; None behind the camera.
    fn project(&self, p: &Vec3) -> Option<([f64; 2], f64)> {
        let c = self.camera.to_camera(p);
        if c.z < 1e-4 {
            return None;
        }
        let i = &self.camera.intrinsics;
        Some((
            [i.fx * c.x / c.z + i.cx, i.fy * c.y / c.z + i.cy],
            1.0 / c.z,
        ))
    }

    fn shade(&self, normal: &Vec3, color: Color) -> Color {
        let d = normal.dot(&self.toward_light).abs() as f32;
        let s = 0.35 + 0.7 * d;
        color.map(|c| (c * s).min(1.0))
    }

    /// Draws `mesh` (m, world frame) shaded in `color`, flat per triangle.
    pub fn surface(&mut self, mesh: &Mesh, color: Color) {
        self.surface_blended(mesh, color, 1.0);
    }

    /// Draws `mesh` with opacity `alpha` in (0, 1]: below 1 it is blended over what is drawn
    /// in front of it and does not hide what is drawn after it.
    pub fn surface_blended(&mut self, mesh: &Mesh, color: Color, alpha: f32) {
        self.blend(mesh, color, alpha, false);
    }

    /// Draws `mesh` blended with opacity `alpha` over everything, in front of it or not: seen
    /// through the surfaces, like an X-ray.
    pub fn overlay(&mut self, mesh: &Mesh, color: Color, alpha: f32) {
        self.blend(mesh, color, alpha.min(0.999), true);
    }

    fn blend(&mut self, mesh: &Mesh, color: Color, alpha: f32, through: bool) {
        let normals = mesh.face_normals();
        for (t, tri) in mesh.triangles.iter().enumerate() {
            let corners = tri.map(|k| self.project(&mesh.vertices[k as usize]));
            let [Some(a), Some(b), Some(c)] = corners else {
                continue;
            };
            let shaded = self.shade(&normals[t], color);
            let (w, h) = (self.width, self.height);
            rasterize_triangle([a.0, b.0, c.0], [a.1, b.1, c.1], w, h, |i, j, z, _| {
                let k = j * w + i;
                if z < self.inv_depth[k] && !through {
                    return;
                }
                if alpha >= 1.0 {
                    self.inv_depth[k] = z;
                    self.color[k] = shaded;
                } else {
                    let old = self.color[k];
                    self.color[k] =
                        std::array::from_fn(|c| old[c] * (1.0 - alpha) + shaded[c] * alpha);
                }
            });
        }
    }

    /// Draws the segment from `a` to `b` (m) in `color`, `width` pixels wide.
    pub fn segment(&mut self, a: &Vec3, b: &Vec3, color: Color, width: f64) {
        let (Some(pa), Some(pb)) = (self.project(a), self.project(b)) else {
            return;
        };
        let r = 0.5 * width * SUPERSAMPLE as f64;
        let len = ((pb.0[0] - pa.0[0]).powi(2) + (pb.0[1] - pa.0[1]).powi(2)).sqrt();
        let n = (len / r.max(0.5)).ceil().max(1.0) as usize;
        for s in 0..=n {
            let t = s as f64 / n as f64;
            let q = [
                pa.0[0] + (pb.0[0] - pa.0[0]) * t,
                pa.0[1] + (pb.0[1] - pa.0[1]) * t,
            ];
            // inverse depth is linear in screen space
            self.disc(q, pa.1 + (pb.1 - pa.1) * t, r, color);
        }
    }

    /// Draws the polyline through `points` (m).
    pub fn polyline(&mut self, points: &[Vec3], color: Color, width: f64) {
        for w in points.windows(2) {
            self.segment(&w[0], &w[1], color, width);
        }
    }

    /// Draws a dot at `p` (m), `diameter` pixels across, with a dark rim.
    pub fn dot(&mut self, p: &Vec3, color: Color, diameter: f64) {
        if let Some((q, z)) = self.project(p) {
            self.rimmed_disc(q, z, color, diameter);
        }
    }

    /// Draws a dot as [`Canvas::dot`] does but in front of everything, seen through the
    /// surfaces: for points that must show, such as contacts on a face turned away.
    pub fn marker(&mut self, p: &Vec3, color: Color, diameter: f64) {
        if let Some((q, _)) = self.project(p) {
            self.rimmed_disc(q, 1e30, color, diameter);
        }
    }

    /// A disc `diameter` pixels across with a dark rim, at inverse depth `z`.
    fn rimmed_disc(&mut self, q: [f64; 2], z: f64, color: Color, diameter: f64) {
        let r = 0.5 * diameter * SUPERSAMPLE as f64;
        self.disc(q, z, r, [0.1; 3]);
        self.disc(
            q,
            z * (1.0 + 1e-9),
            (r - SUPERSAMPLE as f64).max(0.5),
            color,
        );
    }

    /// A disc of radius `r` samples about `q` at inverse depth `z`, depth tested with the line
    /// tolerance; it writes its depth so that later lines stack on it.
    fn disc(&mut self, q: [f64; 2], z: f64, r: f64, color: Color) {
        let (i0, i1) = ((q[0] - r).floor().max(0.0), (q[0] + r).ceil());
        let (j0, j1) = ((q[1] - r).floor().max(0.0), (q[1] + r).ceil());
        let near = z * (1.0 + LINE_TOLERANCE);
        for j in j0 as usize..(j1 as usize).min(self.height) {
            for i in i0 as usize..(i1 as usize).min(self.width) {
                let (x, y) = (i as f64 + 0.5 - q[0], j as f64 + 0.5 - q[1]);
                let k = j * self.width + i;
                if x * x + y * y <= r * r && near >= self.inv_depth[k] {
                    self.color[k] = color;
                    self.inv_depth[k] = self.inv_depth[k].max(z);
                }
            }
        }
    }

    /// The picture (sRGB, 8 bits), each pixel the average of its samples.
    pub fn image(&self) -> RgbImage {
        let s = SUPERSAMPLE as usize;
        let (w, h) = (self.width / s, self.height / s);
        RgbImage::from_fn(w as u32, h as u32, |x, y| {
            let mut sum = [0.0f32; 3];
            for dy in 0..s {
                for dx in 0..s {
                    let c = self.color[(y as usize * s + dy) * self.width + x as usize * s + dx];
                    (0..3).for_each(|k| sum[k] += c[k]);
                }
            }
            image::Rgb(sum.map(|v| (to_srgb(v / (s * s) as f32) * 255.0 + 0.5) as u8))
        })
    }
}

/// Linear → sRGB transfer.
fn to_srgb(v: f32) -> f32 {
    let v = v.clamp(0.0, 1.0);
    if v <= 0.003_130_8 {
        12.92 * v
    } else {
        1.055 * v.powf(1.0 / 2.4) - 0.055
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::builtin::ellipsoid_at;
    use nalgebra::Rotation3;

    fn sphere() -> Mesh {
        ellipsoid_at(Vec3::zeros(), Vec3::repeat(0.05), Rotation3::identity(), 24)
    }

    #[test]
    fn a_sphere_fills_the_middle_and_leaves_the_corners_white() {
        let mut c = Canvas::framing(80, 60, Vec3::zeros(), 0.05, 0.3, 0.4);
        c.surface(&sphere(), [0.8, 0.2, 0.2]);
        let img = c.image();
        assert_eq!(img.dimensions(), (80, 60));
        assert_eq!(img.get_pixel(0, 0).0, [255; 3]);
        let mid = img.get_pixel(40, 30).0;
        assert!(mid[0] > mid[1] + 40, "{mid:?}");
        // framed: the sphere reaches close to the top and bottom edges
        let column: Vec<bool> = (0..60)
            .map(|y| img.get_pixel(40, y).0 != [255; 3])
            .collect();
        let covered = column.iter().filter(|&&b| b).count();
        assert!((45..=60).contains(&covered), "{covered}");
    }

    #[test]
    fn lines_behind_a_surface_are_hidden_and_lines_in_front_show() {
        let mut c = Canvas::new(60, 60, 0.6, Vec3::new(0.0, -0.5, 0.0), Vec3::zeros());
        c.surface(&sphere(), [0.5; 3]);
        let before = c.image();
        // behind the sphere (farther from the camera at y = -0.5), then in front of it
        c.segment(
            &Vec3::new(-0.02, 0.08, 0.0),
            &Vec3::new(0.02, 0.08, 0.0),
            [0.0, 1.0, 0.0],
            3.0,
        );
        assert_eq!(c.image(), before);
        c.segment(
            &Vec3::new(-0.02, -0.08, 0.0),
            &Vec3::new(0.02, -0.08, 0.0),
            [0.0, 1.0, 0.0],
            3.0,
        );
        let px = c.image().get_pixel(30, 30).0;
        assert!(px[1] > 200 && px[0] < 60, "{px:?}");
    }

    #[test]
    fn a_translucent_surface_tints_without_hiding() {
        let mut c = Canvas::new(40, 40, 0.6, Vec3::new(0.0, -0.5, 0.0), Vec3::zeros());
        c.surface_blended(&sphere(), [0.0, 0.0, 1.0], 0.5);
        let px = c.image().get_pixel(20, 20).0;
        assert!(px[2] > px[0] + 30 && px[0] > 60, "{px:?}");
        c.dot(&Vec3::new(0.0, 0.2, 0.0), [1.0, 0.0, 0.0], 6.0);
        let px = c.image().get_pixel(20, 20).0;
        assert!(px[0] > 150 && px[2] < 100, "{px:?}");
    }
}

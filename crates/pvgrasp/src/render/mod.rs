//! Synthetic capture: a mesh on a table, rendered as a camera would see it.
//!
//! [`Scene::new`] prepares what every view shares (smooth corner normals, the light's shadow
//! map, the table texture); [`render`] rasterises one view into an RGB image and the exact
//! mask. The image has Lambertian shading of the object from a directional light with an
//! ambient term, the object's cast shadow on a textured table, the room beyond the table with
//! a horizon and a bright sky band (seen by low views), a slight optical blur and sensor noise.
//! The mask is exact: a pixel is object when its centre lies inside the projection of the mesh.
//!
//! Renders are ideal pinholes: the camera's distortion coefficients are ignored.

mod background;
pub mod raster;
mod shadow;

pub use background::{value_noise_2d, value_noise_3d, MAT_ALBEDO, TABLE_HALF};

use crate::camera::Camera;
use crate::mesh::Mesh;
use crate::rng::mix64;
use crate::Vec3;
use background::{room_radiance, TableTexture};
use image::{GrayImage, RgbImage};
use raster::rasterize_triangle;
use shadow::ShadowMap;

/// How the scene looks: colours, light and sensor.
#[derive(Clone, Debug, PartialEq)]
pub struct SceneStyle {
    /// The object's albedo (linear RGB in [0, 1]).
    pub object_albedo: [f32; 3],
    /// Fraction (about) of the object's surface painted with patches of a colour close to the
    /// table's, to test segmentation where object and table look alike; 0 for none.
    pub patches: f64,
    /// Unit direction toward the light (world frame).
    pub toward_light: Vec3,
    /// Ambient share of the illumination in [0, 1].
    pub ambient: f32,
    /// Radiance scale of the light (exposure).
    pub exposure: f32,
    /// Standard deviation of the sensor noise, in 8-bit levels.
    pub sensor_noise: f32,
    /// Whether to apply the slight optical blur ([1, 2, 1]/4 in each direction).
    pub blur: bool,
}

impl Default for SceneStyle {
    fn default() -> Self {
        let (az, el) = (40f64.to_radians(), 55f64.to_radians());
        Self {
            object_albedo: [0.62, 0.42, 0.24],
            patches: 0.0,
            toward_light: Vec3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin()),
            ambient: 0.35,
            exposure: 1.6,
            sensor_noise: 2.0,
            blur: true,
        }
    }
}

/// What all views of one object share.
pub struct Scene {
    vertices: Vec<Vec3>,
    triangles: Vec<[u32; 3]>,
    corner_normals: Vec<[Vec3; 3]>,
    style: SceneStyle,
    shadow: ShadowMap,
    table: TableTexture,
}

/// One rendered view: the RGB image and the exact object mask (255 object, 0 background).
#[derive(Clone, Debug, PartialEq)]
pub struct RenderedView {
    pub image: RgbImage,
    pub mask: GrayImage,
}

/// Corner normals for smooth shading: the area-weighted vertex normal of the part, except at
/// creases (more than 40° from the face normal), where the face normal is kept.
fn corner_normals(mesh: &Mesh) -> Vec<[Vec3; 3]> {
    let face = mesh.face_normals();
    let mut vertex = vec![Vec3::zeros(); mesh.vertices.len()];
    for (t, tri) in mesh.triangles.iter().enumerate() {
        let [a, b, c] = mesh.corners(t);
        let weighted = (b - a).cross(&(c - a));
        for &i in tri {
            vertex[i as usize] += weighted;
        }
    }
    let cos_crease = 40f64.to_radians().cos();
    mesh.triangles
        .iter()
        .zip(&face)
        .map(|(tri, f)| {
            tri.map(|i| match vertex[i as usize].try_normalize(1e-20) {
                Some(n) if n.dot(f) > cos_crease => n,
                _ => *f,
            })
        })
        .collect()
}

impl Scene {
    /// Prepares `mesh` (m, world frame) for rendering in `style`.
    pub fn new(mesh: &Mesh, style: SceneStyle) -> Self {
        let shadow = ShadowMap::new(mesh, style.toward_light, 512);
        Self {
            vertices: mesh.vertices.clone(),
            triangles: mesh.triangles.clone(),
            corner_normals: corner_normals(mesh),
            style,
            shadow,
            table: TableTexture::new(),
        }
    }

    fn object_albedo(&self, p: &Vec3) -> [f32; 3] {
        let base = self.style.object_albedo;
        if self.style.patches <= 0.0 {
            return base;
        }
        let n = value_noise_3d(p.x / 0.012, p.y / 0.012, p.z / 0.012, 77);
        let cut = 1.0 - self.style.patches.min(1.0);
        let w = (((n - cut) / 0.04).clamp(0.0, 1.0)) as f32;
        std::array::from_fn(|c| base[c] * (1.0 - w) + MAT_ALBEDO[c] * 1.12 * w)
    }
}

/// Renders the view of `scene` from `camera`; `seed` drives the sensor noise, so the same
/// seed gives the same image bit for bit.
pub fn render(scene: &Scene, camera: &Camera, seed: u64) -> RenderedView {
    let intr = &camera.intrinsics;
    let (w, h) = (intr.width as usize, intr.height as usize);
    let mut inv_depth = vec![0.0f32; w * h];
    let mut tri_id = vec![u32::MAX; w * h];
    const NEAR: f64 = 1e-3;
    let cam: Vec<Vec3> = scene.vertices.iter().map(|v| camera.to_camera(v)).collect();
    // Pixel coordinates of every vertex, once per view (meaningless, and unused, for vertices
    // nearer than NEAR: their triangles are skipped).
    let screen: Vec<[f64; 2]> = cam
        .iter()
        .map(|p| [intr.fx * p.x / p.z + intr.cx, intr.fy * p.y / p.z + intr.cy])
        .collect();
    for (t, tri) in scene.triangles.iter().enumerate() {
        let c = tri.map(|i| cam[i as usize]);
        if c.iter().any(|p| p.z < NEAR) {
            continue;
        }
        let pts = tri.map(|i| screen[i as usize]);
        rasterize_triangle(pts, c.map(|p| 1.0 / p.z), w, h, |i, j, a, _| {
            let k = j * w + i;
            let a = a as f32;
            if a > inv_depth[k] {
                inv_depth[k] = a;
                tri_id[k] = t as u32;
            }
        });
    }

    // Direction (world frame, camera-frame z = 1) through pixel centre (i, j) is linear in i, j.
    let r_t = camera.world_to_camera.rotation.inverse();
    let centre = camera.centre();
    let dir0 = r_t * Vec3::new((0.5 - intr.cx) / intr.fx, (0.5 - intr.cy) / intr.fy, 1.0);
    let du = r_t * Vec3::new(1.0 / intr.fx, 0.0, 0.0);
    let dv = r_t * Vec3::new(0.0, 1.0 / intr.fy, 0.0);
    let style = &scene.style;
    let l = style.toward_light.normalize();
    let lit = |albedo: [f32; 3], diffuse: f32| -> [f32; 3] {
        let s = style.exposure * (style.ambient + (1.0 - style.ambient) * diffuse.max(0.0));
        albedo.map(|a| a * s)
    };
    let mut rgb = vec![[0.0f32; 3]; w * h];
    for j in 0..h {
        for i in 0..w {
            let k = j * w + i;
            let dir = dir0 + du * i as f64 + dv * j as f64;
            rgb[k] = if tri_id[k] != u32::MAX {
                let t = tri_id[k] as usize;
                let p = centre + dir * (1.0 / inv_depth[k] as f64);
                // perspective-correct barycentrics from the triangle's camera-frame corners
                let tri = scene.triangles[t];
                let c = tri.map(|i| cam[i as usize]);
                let pts = tri.map(|i| screen[i as usize]);
                let (x, y) = (i as f64 + 0.5, j as f64 + 0.5);
                let e = |a: [f64; 2], b: [f64; 2]| {
                    (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
                };
                let bw = [
                    e(pts[1], pts[2]) / c[0].z,
                    e(pts[2], pts[0]) / c[1].z,
                    e(pts[0], pts[1]) / c[2].z,
                ];
                let s = bw[0] + bw[1] + bw[2];
                let cn = &scene.corner_normals[t];
                let mut n = (cn[0] * bw[0] + cn[1] * bw[1] + cn[2] * bw[2]) / s;
                n = n.try_normalize(1e-12).unwrap_or(cn[0]);
                if n.dot(&dir) > 0.0 {
                    n = -n;
                }
                let diffuse = n.dot(&l) as f32;
                let vis = if diffuse > 0.0 {
                    scene.shadow.visibility(&(p + n * 3e-4))
                } else {
                    0.0
                };
                lit(scene.object_albedo(&p), diffuse * vis)
            } else if dir.z < 0.0 {
                let hit = centre - dir * (centre.z / dir.z);
                match scene.table.albedo(hit.x, hit.y) {
                    Some(albedo) => lit(albedo, l.z as f32 * scene.shadow.visibility(&hit)),
                    None => room_radiance(dir.normalize().into()),
                }
            } else {
                room_radiance(dir.normalize().into())
            };
        }
    }
    if style.blur {
        blur_121(&mut rgb, w, h);
    }
    // Sensor noise: per channel the sum of three 7-bit uniforms from one 64-bit hash per pixel
    // (Irwin–Hall: standard deviation half the uniforms' range), scaled to `sensor_noise`.
    let view_seed = mix64(seed);
    let scale = 2.0 * style.sensor_noise / 128.0;
    let mut raw = vec![0u8; w * h * 3];
    for (k, (px, c)) in raw.chunks_exact_mut(3).zip(&rgb).enumerate() {
        let bits = mix64(view_seed ^ k as u64);
        for ch in 0..3 {
            let b = bits >> (21 * ch);
            let sum = (b & 127) + ((b >> 7) & 127) + ((b >> 14) & 127);
            let noise = (sum as f32 - 190.5) * scale;
            px[ch] = ((c[ch] * 255.0 + noise).clamp(0.0, 255.0) + 0.5) as u8;
        }
    }
    let image = RgbImage::from_raw(w as u32, h as u32, raw).expect("w × h pixels");
    let mask_pixels = tri_id
        .iter()
        .map(|&t| if t != u32::MAX { 255 } else { 0 })
        .collect();
    let mask = GrayImage::from_raw(w as u32, h as u32, mask_pixels).expect("w × h pixels");
    RenderedView { image, mask }
}

/// In-place separable [1, 2, 1]/4 blur, edges clamped.
fn blur_121(rgb: &mut [[f32; 3]], w: usize, h: usize) {
    let mix = |a: [f32; 3], b: [f32; 3], c: [f32; 3]| -> [f32; 3] {
        std::array::from_fn(|k| 0.25 * a[k] + 0.5 * b[k] + 0.25 * c[k])
    };
    let mut row = vec![[0.0f32; 3]; w];
    for j in 0..h {
        let line = &mut rgb[j * w..(j + 1) * w];
        row.copy_from_slice(line);
        for i in 0..w {
            line[i] = mix(row[i.saturating_sub(1)], row[i], row[(i + 1).min(w - 1)]);
        }
    }
    let mut prev = rgb[..w].to_vec();
    for j in 0..h {
        let next_j = (j + 1).min(h - 1);
        for i in 0..w {
            let cur = rgb[j * w + i];
            let out = mix(prev[i], cur, rgb[next_j * w + i]);
            prev[i] = cur;
            rgb[j * w + i] = out;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::mesh::builtin;

    fn view(mesh: &Mesh, eye: Vec3, seed: u64) -> RenderedView {
        let scene = Scene::new(mesh, SceneStyle::default());
        let i = Intrinsics::from_vertical_fov(320, 240, 40f64.to_radians());
        render(
            &scene,
            &Camera::look_at(i, eye, Vec3::new(0.0, 0.0, 0.04)),
            seed,
        )
    }

    #[test]
    fn mask_area_matches_the_projected_sphere() {
        let m = builtin::sphere(0.04, 96);
        let v = view(&m, Vec3::new(0.0, -0.3, 0.04), 1);
        let area = v.mask.pixels().filter(|p| p.0[0] == 255).count() as f64;
        // a sphere of radius r at distance d projects to a disc of radius f r / sqrt(d² - r²)
        let f = 120.0 / (20f64.to_radians()).tan();
        let rad = f * 0.04 / (0.3f64.powi(2) - 0.04f64.powi(2)).sqrt();
        let expected = std::f64::consts::PI * rad * rad;
        assert!((area / expected - 1.0).abs() < 0.02, "{area} vs {expected}");
    }

    #[test]
    fn same_seed_same_image_other_seed_other_noise() {
        let m = builtin::cuboid(Vec3::new(0.05, 0.05, 0.05));
        let eye = Vec3::new(0.2, -0.2, 0.2);
        let (a, b, c) = (view(&m, eye, 5), view(&m, eye, 5), view(&m, eye, 6));
        assert_eq!(a, b);
        assert_ne!(a.image, c.image);
        assert_eq!(a.mask, c.mask);
    }

    #[test]
    fn the_cast_shadow_darkens_the_table_away_from_the_light() {
        let m = builtin::cylinder(0.02, 0.1, 48);
        let scene = Scene::new(
            &m,
            SceneStyle {
                sensor_noise: 0.0,
                ..Default::default()
            },
        );
        let i = Intrinsics::from_vertical_fov(400, 400, 60f64.to_radians());
        let cam = Camera::look_at(i, Vec3::new(0.0, 0.0, 0.5), Vec3::zeros());
        let v = render(&scene, &cam, 0);
        let l = SceneStyle::default().toward_light;
        let shadow_pt = -Vec3::new(l.x, l.y, 0.0).normalize() * 0.05;
        let lit_pt = Vec3::new(l.x, l.y, 0.0).normalize() * 0.06;
        let px = |p: Vec3| {
            let q = cam.project(&p).unwrap();
            v.image
                .get_pixel(q.x as u32, q.y as u32)
                .0
                .iter()
                .map(|&c| c as u32)
                .sum::<u32>()
        };
        assert!(
            px(shadow_pt) * 3 < px(lit_pt) * 2,
            "{} vs {}",
            px(shadow_pt),
            px(lit_pt)
        );
    }
}

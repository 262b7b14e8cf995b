//! The visual hull V (§III–IV): the points that project inside the silhouette in every view
//! (and inside every image), above the table when one is given.
//!
//! The membrane queries V for every point at every step, so each view keeps its silhouette as
//! one bit per pixel in a window around it, and a query stops at the first view that rejects
//! the point, trying first the view that rejected the previous query (`hint`). The signed
//! distance estimate needs each silhouette's signed distance field (imageproc's exact Euclidean
//! distance transform, in pixels: negative inside the silhouette, positive outside); it is
//! computed on first use, so that a reconstruction that only asks "inside?" never pays for it.

use crate::camera::Camera;
use crate::silhouette::{extent, signed_distance_field, PixelBox, Silhouette};
use crate::Vec3;
use image::GrayImage;
use nalgebra::Point2;

use std::sync::OnceLock;

type Point = Point2<f64>;

/// Where a point projects: `Ok((column, row))` of a window pixel, or `Err` with the projection
/// (px) outside the window.
type WindowPixel = Result<(usize, usize), Point>;

/// One view of the hull: its camera, and its silhouette and the silhouette's signed distance
/// field (px) in a window around it (its bounding box widened by [`FIELD_MARGIN`]); beyond the
/// window the distance to the window stands in, plus the margin.
struct HullView {
    camera: Camera,
    /// The camera's world-to-camera rotation R as a matrix: the membrane projects every point
    /// of every sweep, and R x as a matrix is 15 operations against the unit quaternion's 30
    /// (the membrane to rest 11% faster, `cargo bench --bench reconstruction`). The two round
    /// differently in the last bits, which moves a projection across a pixel's edge only
    /// within some 1e-13 px of it: the teddy's and the bottle's plans were the same to the byte.
    world_to_camera: nalgebra::Matrix3<f64>,
    width: usize,
    height: usize,
    /// The window: first column and row, width and height (px).
    window: (usize, usize, usize, usize),
    /// The window of the mask as one bit a pixel (1: object, ≥ 128), row-major, each row in
    /// `row_words` words, least significant bit first: a membrane sweep asks some 10⁵ pixels
    /// of 13 windows, and a byte a pixel (some 6 MB for the teddy's 1280x960 views) spills out
    /// of a core's L2 cache, where this, an eighth of it, stays. Half of `first_inside`'s time
    /// had been the byte's load.
    object_bits: Vec<u64>,
    row_words: usize,
    /// Signed distance (px) from each pixel centre of the window to the silhouette's border.
    field: OnceLock<Vec<f32>>,
}

/// How far beyond the silhouette's bounding box the exact field reaches (px).
const FIELD_MARGIN: u32 = 48;

/// The visual hull of a set of silhouettes.
pub struct VisualHull {
    views: Vec<HullView>,
    /// The table plane [a, b, c, d] (unit upward normal), if the hull is cut by it.
    table: Option<[f64; 4]>,
}

impl HullView {
    /// The view of `mask` whose object pixels lie in `b` (inclusive), if it has any.
    fn new(camera: Camera, mask: &GrayImage, b: Option<PixelBox>) -> Self {
        let (w, h) = mask.dimensions();
        let b = b.unwrap_or(PixelBox {
            umin: 0,
            vmin: 0,
            umax: 0,
            vmax: 0,
        });
        let (u0, v0) = (
            b.umin.saturating_sub(FIELD_MARGIN),
            b.vmin.saturating_sub(FIELD_MARGIN),
        );
        let (u1, v1) = (
            (b.umax + FIELD_MARGIN + 1).min(w),
            (b.vmax + FIELD_MARGIN + 1).min(h),
        );
        let (object_bits, row_words) = object_bits(mask, u0, v0, u1 - u0, v1 - v0);
        let window = (
            u0 as usize,
            v0 as usize,
            (u1 - u0) as usize,
            (v1 - v0) as usize,
        );
        Self {
            camera,
            world_to_camera: camera
                .world_to_camera
                .rotation
                .to_rotation_matrix()
                .into_inner(),
            width: w as usize,
            height: h as usize,
            window,
            object_bits,
            row_words,
            field: OnceLock::new(),
        }
    }

    /// Whether the window pixel at column `i`, row `j` is an object pixel.
    #[inline]
    fn is_object(&self, i: usize, j: usize) -> bool {
        self.object_bits[j * self.row_words + i / 64] >> (i % 64) & 1 == 1
    }

    /// The window of the mask as an image (255 object, 0 background).
    fn window_mask(&self) -> GrayImage {
        let (_, _, w, h) = self.window;
        GrayImage::from_fn(w as u32, h as u32, |i, j| {
            image::Luma([if self.is_object(i as usize, j as usize) {
                255
            } else {
                0
            }])
        })
    }

    /// The signed distance field of the window, computed on first use.
    fn field(&self) -> &[f32] {
        self.field.get_or_init(|| {
            // the border of V lies half a pixel beyond the last object pixel centre
            signed_distance_field(&self.window_mask())
                .into_iter()
                .map(|d| if d <= 0.0 { d + 0.5 } else { d - 0.5 })
                .collect()
        })
    }

    /// The window pixel containing `p`'s projection: `Ok((column, row))` in the window inside
    /// it, `Err` with the projection outside it, `None` outside the image (or behind the
    /// camera); and the point's depth (m).
    #[inline]
    fn pixel(&self, p: &Vec3) -> Option<(WindowPixel, f64)> {
        let pc = self.world_to_camera * p + self.camera.world_to_camera.translation.vector;
        let uv = self.camera.intrinsics.project_camera_point(&pc)?;
        if !(uv.x >= 0.0 && uv.y >= 0.0) {
            return None;
        }
        let (i, j) = (uv.x as usize, uv.y as usize);
        if i >= self.width || j >= self.height {
            return None;
        }
        let (u0, v0, ww, wh) = self.window;
        if i < u0 || j < v0 || i >= u0 + ww || j >= v0 + wh {
            return Some((Err(uv), pc.z));
        }
        Some((Ok((i - u0, j - v0)), pc.z))
    }

    /// Whether `p` projects into an object pixel.
    #[inline]
    fn sees_object(&self, p: &Vec3) -> bool {
        matches!(self.pixel(p), Some((Ok((i, j)), _)) if self.is_object(i, j))
    }

    /// The field at the pixel containing `p`'s projection (px) and the point's depth (m);
    /// `None` outside the image.
    fn sample(&self, p: &Vec3) -> Option<(f32, f64)> {
        let (pixel, z) = self.pixel(p)?;
        Some(match pixel {
            Ok((i, j)) => (self.field()[j * self.window.2 + i], z),
            Err(uv) => {
                let (u0, v0, ww, wh) = self.window;
                let du = (u0 as f64 - uv.x).max(uv.x - (u0 + ww) as f64).max(0.0);
                let dv = (v0 as f64 - uv.y).max(uv.y - (v0 + wh) as f64).max(0.0);
                ((du.max(dv) + FIELD_MARGIN as f64) as f32, z)
            }
        })
    }
}

/// The object pixels (≥ 128) of `mask`'s window of `w` × `h` pixels from column `u0`, row `v0`
/// as bits, each row in the returned number of words (least significant bit first).
fn object_bits(mask: &GrayImage, u0: u32, v0: u32, w: u32, h: u32) -> (Vec<u64>, usize) {
    let (stride, u0, v0, w, h) = (
        mask.width() as usize,
        u0 as usize,
        v0 as usize,
        w as usize,
        h as usize,
    );
    let row_words = w.div_ceil(64).max(1);
    let mut bits = vec![0u64; row_words * h];
    let raw = mask.as_raw();
    for (r, words) in bits.chunks_exact_mut(row_words).enumerate() {
        let start = (v0 + r) * stride + u0;
        for (pixels, word) in raw[start..start + w].chunks(64).zip(words.iter_mut()) {
            *word = pixels
                .chunks(8)
                .enumerate()
                .map(|(s, eight)| u64::from(top_bits(eight)) << (8 * s))
                .fold(0, |a, b| a | b);
        }
    }
    (bits, row_words)
}

/// The top bits (v ≥ 128) of up to eight bytes as one byte, the first byte's lowest: gathered
/// by a multiply whose shifted copies never overlap (no carries).
#[inline]
fn top_bits(eight: &[u8]) -> u8 {
    let x = match <[u8; 8]>::try_from(eight) {
        Ok(full) => u64::from_le_bytes(full),
        Err(_) => {
            let mut bytes = [0u8; 8];
            bytes[..eight.len()].copy_from_slice(eight);
            u64::from_le_bytes(bytes)
        }
    };
    (((x >> 7) & 0x0101_0101_0101_0101).wrapping_mul(0x0102_0408_1020_4080) >> 56) as u8
}

impl VisualHull {
    /// The hull of `views` (camera and silhouette mask, ≥ 128 object), cut by `table_plane`.
    pub fn new(views: Vec<(Camera, GrayImage)>, table_plane: Option<[f64; 4]>) -> Self {
        let views = views
            .iter()
            .map(|(c, m)| HullView::new(*c, m, extent(m).map(|(b, _)| b)))
            .collect();
        Self {
            views,
            table: table_plane,
        }
    }

    /// The hull of silhouettes whose boxes are known, as [`crate::silhouette::segment`] and
    /// [`crate::silhouette::from_mask`] make them (no scan of the masks for their extent).
    pub fn from_silhouettes(views: &[(Camera, Silhouette)], table_plane: Option<[f64; 4]>) -> Self {
        let views = views
            .iter()
            .map(|(c, s)| HullView::new(*c, &s.mask, Some(s.bbox)))
            .collect();
        Self {
            views,
            table: table_plane,
        }
    }

    /// The number of views.
    pub fn view_count(&self) -> usize {
        self.views.len()
    }

    fn below_table(&self, p: &Vec3) -> bool {
        self.table
            .is_some_and(|[a, b, c, d]| a * p.x + b * p.y + c * p.z + d < 0.0)
    }

    /// Whether `p` (m, world frame) is in V. `hint` is the view to try first; it is updated to
    /// the view that rejected `p`, which is likely to reject its neighbours too.
    #[inline]
    pub fn contains(&self, p: &Vec3, hint: &mut usize) -> bool {
        if self.below_table(p) {
            return false;
        }
        let n = self.views.len();
        for k in 0..n {
            let v = (*hint + k) % n;
            if !self.views[v].sees_object(p) {
                *hint = v;
                return false;
            }
        }
        true
    }

    /// An estimate of the signed distance from `p` to the border of V (m): positive outside,
    /// negative inside. Each view's field (px) is turned into metres at the point's depth
    /// (d·z/f); the estimate is their maximum, and the table's signed distance. A point outside
    /// an image counts as outside by the depth-scaled distance to the image border.
    pub fn signed_distance(&self, p: &Vec3) -> f64 {
        let mut best = f64::NEG_INFINITY;
        if let Some([a, b, c, d]) = self.table {
            best = -(a * p.x + b * p.y + c * p.z + d);
        }
        for v in &self.views {
            let f = v.camera.intrinsics.fx.min(v.camera.intrinsics.fy);
            let d = match v.sample(p) {
                Some((px, z)) => px as f64 * z / f,
                None => {
                    let pc = v.camera.to_camera(p);
                    match v.camera.intrinsics.project_camera_point(&pc) {
                        Some(uv) => {
                            let (w, h) = (v.width as f64, v.height as f64);
                            let out = (-uv.x).max(uv.x - w).max(-uv.y).max(uv.y - h).max(1.0);
                            out * pc.z / f
                        }
                        None => f64::INFINITY,
                    }
                }
            };
            best = best.max(d);
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::Intrinsics;
    use crate::mesh::builtin;
    use crate::render::{render, Scene, SceneStyle};
    use crate::stations::StationLayout;

    /// 13 views (640x480) of a sphere of radius 4 cm centred 4 cm above the table.
    fn sphere_views() -> Vec<(Camera, GrayImage)> {
        let mesh = builtin::sphere(0.04, 64);
        let scene = Scene::new(&mesh, SceneStyle::default());
        let i = Intrinsics::from_vertical_fov(640, 480, 40f64.to_radians());
        StationLayout::paper13()
            .cameras(i, Vec3::new(0.0, 0.0, 0.04), 0.3)
            .into_iter()
            .map(|c| {
                let m = render(&scene, &c, 0).mask;
                (c, m)
            })
            .collect()
    }

    fn sphere_hull(table: bool) -> VisualHull {
        VisualHull::new(sphere_views(), table.then_some([0.0, 0.0, 1.0, 0.0]))
    }

    /// `contains` against its definition, each point projected into every whole mask: the same
    /// answer for random points round and across the sphere's border, above and below the
    /// table, and beyond the windows and the images.
    #[test]
    fn contains_is_every_mask_seeing_the_point() {
        let views = sphere_views();
        let hull = VisualHull::new(views.clone(), Some([0.0, 0.0, 1.0, 0.0]));
        let by_definition = |p: &Vec3| {
            p.z >= 0.0
                && views.iter().all(|(c, m)| {
                    let pc = c.to_camera(p);
                    c.intrinsics.project_camera_point(&pc).is_some_and(|uv| {
                        uv.x >= 0.0
                            && uv.y >= 0.0
                            && (uv.x as u32) < m.width()
                            && (uv.y as u32) < m.height()
                            && m.get_pixel(uv.x as u32, uv.y as u32)[0] >= 128
                    })
                })
        };
        let c = Vec3::new(0.0, 0.0, 0.04);
        let mut rng = crate::rng::SplitMix64::new(5);
        let (mut hint, mut inside) = (0, 0);
        for n in 0..20_000 {
            // mostly within a few mm of the border, some far out (off the windows, the images)
            let r = if n % 10 == 0 {
                0.3 * rng.next_f64()
            } else {
                0.036 + 0.012 * rng.next_f64()
            };
            let p = c + rng.next_unit_vector() * r;
            let expected = by_definition(&p);
            assert_eq!(hull.contains(&p, &mut hint), expected, "{p}");
            inside += usize::from(expected);
        }
        assert!(
            inside > 2_000 && inside < 18_000,
            "{inside} of 20000 inside"
        );
    }

    /// The bits of a window are its object pixels (≥ 128), for widths across a word's edge
    /// and windows anywhere in the mask, and none is set past a row's last pixel.
    #[test]
    fn object_bits_are_the_object_pixels() {
        let mut rng = crate::rng::SplitMix64::new(9);
        let mut at = |n: u32| (rng.next_f64() * n as f64) as u32;
        for w in [1u32, 5, 7, 8, 9, 63, 64, 65, 127, 128, 129, 300] {
            let (u0, v0, h) = (at(20), at(5), 1 + at(7));
            let (width, height) = (u0 + w + at(20), v0 + h + at(5));
            let values: Vec<u8> = (0..width * height).map(|_| at(256) as u8).collect();
            let mask = GrayImage::from_raw(width, height, values).unwrap();
            let (bits, row_words) = object_bits(&mask, u0, v0, w, h);
            assert_eq!(row_words, (w as usize).div_ceil(64));
            assert_eq!(bits.len(), row_words * h as usize);
            for j in 0..h as usize {
                for i in 0..w as usize {
                    let bit = bits[j * row_words + i / 64] >> (i % 64) & 1 == 1;
                    let v = mask.get_pixel(u0 + i as u32, v0 + j as u32)[0];
                    assert_eq!(bit, v >= 128, "{w}x{h} at ({i}, {j})");
                }
                let last = bits[j * row_words + row_words - 1];
                let used = w as usize - 64 * (row_words - 1);
                assert!(used == 64 || last >> used == 0, "{w}: bits past the row");
            }
        }
    }

    #[test]
    fn the_hull_of_a_sphere_contains_it_and_little_more() {
        let hull = sphere_hull(true);
        let c = Vec3::new(0.0, 0.0, 0.04);
        let mut hint = 0;
        let mut rng = crate::rng::SplitMix64::new(2);
        for _ in 0..2000 {
            let d = rng.next_unit_vector();
            assert!(
                hull.contains(&(c + d * 0.039), &mut hint),
                "a point of the sphere is outside V"
            );
            if d.z > -0.5 {
                // 13 views of a sphere: the hull bulges by a few mm at most away from the table
                assert!(
                    !hull.contains(&(c + d * 0.047), &mut hint),
                    "V reaches far beyond the sphere along {d}"
                );
            }
        }
        assert!(
            !hull.contains(&Vec3::new(0.0, 0.0, -0.001), &mut hint),
            "V reaches below the table"
        );
        assert!(
            sphere_hull(false).contains(&Vec3::new(0.0, 0.0, -0.001), &mut hint),
            "without the table V reaches below it"
        );
    }

    #[test]
    fn signed_distance_is_negative_inside_and_grows_outside() {
        let hull = sphere_hull(true);
        let c = Vec3::new(0.0, 0.0, 0.04);
        assert!(hull.signed_distance(&c) < -0.03);
        let d1 = hull.signed_distance(&(c + Vec3::new(0.05, 0.0, 0.0)));
        let d2 = hull.signed_distance(&(c + Vec3::new(0.07, 0.0, 0.0)));
        assert!(d1 > 0.005 && d2 > d1 + 0.015, "{d1} {d2}");
        let near = hull.signed_distance(&(c + Vec3::new(0.0, 0.0395, 0.0)));
        assert!(near.abs() < 0.002, "{near}");
    }
}

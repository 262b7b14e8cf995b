//! Silhouettes and bounding boxes from images (§III-A, Fig. 4).
//!
//! The paper binarises each image "with a self-tuned threshold", cleans it by dilation and
//! erosion, and takes the smallest rectangle containing the silhouette. pvgrasp does the same
//! on a quantity that holds on real captures, where the background is not one flat colour:
//!
//! 1. **Background model from the image border.** The object lies wholly inside the image, so
//!    the border shows only background: table, its texture, the room and sky in low views. The
//!    border pixels are clustered (k-means in RGB, up to six clusters, deterministic start).
//! 2. **Shadow-tolerant colour distance.** For each pixel colour I and cluster mean μ, the
//!    brightness ratio α = Iᵀμ / μᵀμ and the chromatic distortion CD = ‖I − αμ‖ separate a
//!    change of colour from a change of brightness (Horprasert, Harwood and Davis, 1999). A cast
//!    shadow darkens the table (α well below 1) without changing its chromaticity, so it stays
//!    background; a pixel is as far from the background as its nearest cluster:
//!    d = min_c θ/σ_θ,c + max(0, α_min,c − α)/s_c + max(0, α − α_max,c)/σ_α,c,
//!    where θ = CD/‖αμ‖ is the chromatic distortion as an angle and the spreads σ are measured
//!    on each cluster's own border pixels (α_max,c = 1 + 2.5σ_α,c). Only the support surface
//!    receives the object's shadow: clusters seen on the lower half of the border get
//!    α_min = 0.3 (shadows that keep 30 % of the light, s = 0.04), the others (walls, sky)
//!    only their own brightness spread (α_min,c = 1 − 2.5σ_α,c, s = σ_α,c). Distant clusters
//!    are compared only inside the region grown from their border pixels through pixels that
//!    match them, so that a grey object in front of the table is not mistaken for a grey wall
//!    seen elsewhere in the image.
//! 3. **Self-tuned threshold**: Otsu's threshold on the histogram of d (imageproc), with d
//!    clamped at three times `min_threshold` so that the lit and shaded sides of a strongly
//!    coloured object count as one mode, never below `min_threshold`, so that an image without an object gives an empty silhouette
//!    instead of thresholded noise.
//! 4. **Cleaning**: binary opening then closing (imageproc morphology), the largest
//!    8-connected component, and holes filled — except large holes that look like background
//!    (a see-through hole such as a torus's or a mug handle's stays open).
//! 5. **Boundary by mixture**: full-resolution pixels within `boundary_band` coarse pixels of
//!    the coarse boundary are decided by whether their colour lies nearer the local object
//!    colour or the local background colour (for a mixed pixel: whether the object covers half
//!    of it or more), since a mixed colour can resemble some other background cluster.
//!
//! Steps 1–4 run on a copy of the image at 1/`coarse_factor` resolution (block means; 2 by
//! default), step 5 at full resolution. The distance is computed once per distinct colour
//! (7 bits per channel) and the cleaning runs only in a window around the object, found on a
//! 4× pooled copy of the thresholded image.

mod background;
mod border;
mod clean;

use background::{distance_image, BorderModel, D_SCALE};
use border::{cut_object, object_coloured_clusters};
use clean::{coarse_resolution, fill_holes, full_resolution, largest_label, object_window};
use image::{GrayImage, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::drawing::flood_fill_mut;
use imageproc::region_labelling::{connected_components, Connectivity};

/// A pixel box: the inclusive pixel indices of the silhouette's extreme columns and rows.
/// In continuous image coordinates the silhouette covers [umin, umax + 1) × [vmin, vmax + 1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct PixelBox {
    pub umin: u32,
    pub vmin: u32,
    pub umax: u32,
    pub vmax: u32,
}

impl PixelBox {
    /// `[umin, vmin, umax, vmax]`, as written to `boxes.json`.
    pub fn to_array(&self) -> [u32; 4] {
        [self.umin, self.vmin, self.umax, self.vmax]
    }
    /// The box's edges in continuous pixel coordinates: [umin, vmin, umax + 1, vmax + 1].
    pub fn continuous(&self) -> [f64; 4] {
        [
            self.umin as f64,
            self.vmin as f64,
            self.umax as f64 + 1.0,
            self.vmax as f64 + 1.0,
        ]
    }
    /// The smallest distance (px) from the box to the image border.
    pub fn margin(&self, width: u32, height: u32) -> u32 {
        self.umin
            .min(self.vmin)
            .min(width - 1 - self.umax)
            .min(height - 1 - self.vmax)
    }
}

/// An object silhouette: mask (255 object, 0 background), bounding box and area.
#[derive(Clone, Debug, PartialEq)]
pub struct Silhouette {
    pub mask: GrayImage,
    pub bbox: PixelBox,
    /// Object pixels.
    pub area: u64,
    /// The self-tuned threshold on the background distance d (0 for masks given as such).
    pub threshold: f32,
}

impl Silhouette {
    /// The background regions the object encloses (not connected to the background around it,
    /// 4-connected) larger than `min_fraction` of the object's area: a handle or a hole seen
    /// through — a sign that the object is not genus 0.
    ///
    /// The background around the object is flood-filled first (imageproc's span fill), and only
    /// where that leaves `min_fraction` of the area or more unfilled are the enclosed regions
    /// labelled (imageproc's connected components) to count those that large: labelling every
    /// box took 44 ms over the teddy's 13 views of 1280x960, more than its whole plan.
    pub fn holes(&self, min_fraction: f64) -> usize {
        let b = self.bbox;
        let (w, h) = (b.umax - b.umin + 3, b.vmax - b.vmin + 3);
        // the box with a one-pixel background frame: background 255, object 0, a row at a
        // time (what of a box made by hand lies outside the mask is background)
        let mut crop = GrayImage::from_pixel(w, h, Luma([255]));
        let (mw, cw) = (self.mask.width() as usize, w as usize);
        let (mask, out) = (self.mask.as_raw(), &mut *crop);
        for (y, v) in (b.vmin as usize..=b.vmax as usize).enumerate() {
            let from = v * mw + b.umin as usize;
            let Some(row) = mask.get(from..(v + 1) * mw) else {
                continue;
            };
            let to = (y + 1) * cw + 1;
            for (o, &p) in out[to..to + cw - 2].iter_mut().zip(row) {
                *o = if p >= 128 { 0 } else { 255 };
            }
        }
        let least = (min_fraction * self.area as f64).max(1.0);
        // the background around the object, filled; what is left of 255 is enclosed
        flood_fill_mut(&mut crop, 0, 0, Luma([0]));
        let enclosed = crop.as_raw().iter().filter(|&&p| p == 255).count();
        if (enclosed as f64) < least {
            return 0;
        }
        let labels = connected_components(&crop, Connectivity::Four, Luma([0u8]));
        let mut sizes = std::collections::HashMap::new();
        for p in labels.pixels().filter(|p| p[0] != 0) {
            *sizes.entry(p[0]).or_insert(0u64) += 1;
        }
        sizes.values().filter(|&&n| n as f64 >= least).count()
    }
}

/// Why no usable silhouette came out of an image.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SilhouetteError {
    #[error(
        "the silhouette is empty: no object found in the image (or it fills the image border)"
    )]
    Empty,
    #[error(
        "the silhouette touches the image border (the object is not wholly in view): box {0:?}"
    )]
    TouchesBorder([u32; 4]),
    #[error("the image is too small ({0}x{1}) to segment")]
    TooSmall(u32, u32),
}

/// Parameters of [`segment`]; the defaults suit 640x480 to 4K images of an object on a table.
#[derive(Clone, Debug, PartialEq)]
pub struct SegmentOptions {
    /// Width of the border band that samples the background (px). A silhouette that comes
    /// within this width + 4 px of the border is reported as touching it.
    pub border: u32,
    /// Number of background colour clusters.
    pub clusters: usize,
    /// Radius of the binary opening (px) that removes specks.
    pub open_radius: u8,
    /// Radius of the binary closing (px) that bridges small gaps.
    pub close_radius: u8,
    /// Smallest threshold on the background distance d.
    pub min_threshold: f32,
    /// Darkest brightness ratio α of a background colour still taken for shadow.
    pub shadow_min_brightness: f32,
    /// Holes smaller than this fraction of the silhouette's area are always filled.
    pub small_hole_fraction: f64,
    /// Half-width, in coarse pixels, of the band around the coarse boundary whose
    /// full-resolution pixels are decided by colour mixture (at least 1).
    pub boundary_band: u8,
    /// The coarse pass works at 1/`coarse_factor` of the image's resolution (1 to 8).
    pub coarse_factor: u32,
}

impl Default for SegmentOptions {
    fn default() -> Self {
        Self {
            border: 6,
            clusters: 8,
            open_radius: 1,
            close_radius: 1,
            min_threshold: 5.0,
            shadow_min_brightness: 0.3,
            small_hole_fraction: 0.02,
            boundary_band: 1,
            coarse_factor: 2,
        }
    }
}

/// Bounding box and area of the object pixels (≥ 128) of `mask`, or `None` when there are none.
///
/// A row is first counted whole (its pixels' high bits, added up in bytes, which the compiler
/// vectorises 16 or more to a step), and only a row with object pixels is searched for its
/// first and last one, a chunk of 64 pixels at a time: the scalar search of every row took 7%
/// of the CPU samples of `plan --use-masks` on the teddy's 13 views, now 1.6%.
pub fn extent(mask: &GrayImage) -> Option<(PixelBox, u64)> {
    let w = mask.width() as usize;
    if w == 0 {
        return None;
    }
    let (mut b, mut area) = (
        PixelBox {
            umin: u32::MAX,
            vmin: u32::MAX,
            umax: 0,
            vmax: 0,
        },
        0u64,
    );
    let object = |p: &u8| *p >= 128;
    let any_object = |c: &[u8]| c.iter().fold(0u8, |a, &p| a | p) >= 128;
    for (v, row) in mask.as_raw().chunks_exact(w).enumerate() {
        // (in chunks of 255 counted in bytes: counted in usize, 2 pixels a step)
        let count: usize = row
            .chunks(255)
            .map(|c| c.iter().fold(0u8, |n, &p| n.wrapping_add(p >> 7)) as usize)
            .sum();
        if count == 0 {
            continue;
        }
        // (the row has object pixels, so a first and a last chunk with them)
        let head = row.chunks(64).position(any_object).unwrap_or(0);
        let first = head * 64 + row[head * 64..].iter().position(object).unwrap_or(0);
        let tail = row.chunks(64).rposition(any_object).unwrap_or(0);
        let last = tail * 64
            + row[tail * 64..(tail * 64 + 64).min(w)]
                .iter()
                .rposition(object)
                .unwrap_or(0);
        area += count as u64;
        b.umin = b.umin.min(first as u32);
        b.umax = b.umax.max(last as u32);
        b.vmin = b.vmin.min(v as u32);
        b.vmax = v as u32;
    }
    (area > 0).then_some((b, area))
}

fn checked(mask: GrayImage, threshold: f32) -> Result<Silhouette, SilhouetteError> {
    let (w, h) = mask.dimensions();
    let (bbox, area) = extent(&mask).ok_or(SilhouetteError::Empty)?;
    if bbox.umin == 0 || bbox.vmin == 0 || bbox.umax == w - 1 || bbox.vmax == h - 1 {
        return Err(SilhouetteError::TouchesBorder(bbox.to_array()));
    }
    Ok(Silhouette {
        mask,
        bbox,
        area,
        threshold,
    })
}

/// `mask` as 255 (object, ≥ 128) and 0.
fn binarised(mask: &GrayImage) -> GrayImage {
    let pixels = mask
        .as_raw()
        .iter()
        .map(|&p| if p >= 128 { 255 } else { 0 })
        .collect();
    GrayImage::from_raw(mask.width(), mask.height(), pixels).expect("same size")
}

/// The silhouette of a mask given as such (a pixel ≥ 128 is object), used as given.
pub fn from_mask(mask: &GrayImage) -> Result<Silhouette, SilhouetteError> {
    let binary = binarised(mask);
    checked(binary, 0.0)
}

/// Segments the object's silhouette in `image` (see the module documentation).
pub fn segment(image: &RgbImage, opts: &SegmentOptions) -> Result<Silhouette, SilhouetteError> {
    let (w, h) = image.dimensions();
    if w < 16 || h < 16 {
        return Err(SilhouetteError::TooSmall(w, h));
    }
    let f = opts.coarse_factor.clamp(1, 8);
    let half = coarse_resolution(image, f);
    let mut border = BorderModel::new(&half, opts.border.div_ceil(f), opts.clusters);
    // Clusters whose colour is the object's and whose border pixels lie next to the silhouette
    // are the object's own colours: drop them and segment again (a few rounds, as the
    // silhouette grows toward other such clusters), which then reports the object as touching
    // the border.
    let mut silhouette = match segment_with(image, &half, &border, opts) {
        Ok(s) => s,
        Err(SilhouetteError::Empty) => return Err(cut_object(image, &half, &border, opts)),
        Err(e) => return Err(e),
    };
    for _ in 0..4 {
        let suspect = object_coloured_clusters(image, &silhouette, &border, opts);
        if suspect.is_empty() {
            break;
        }
        border = border.without(&suspect);
        if border.clusters.is_empty() {
            return Err(SilhouetteError::TouchesBorder(silhouette.bbox.to_array()));
        }
        silhouette = match segment_with(image, &half, &border, opts) {
            Ok(s) => s,
            Err(_) => return Err(SilhouetteError::TouchesBorder(silhouette.bbox.to_array())),
        };
    }
    // A silhouette that reaches into the border band has lent its colours to the background
    // model there: the object is not safely inside the image.
    if silhouette.bbox.margin(w, h) < opts.border + 4 {
        return Err(SilhouetteError::TouchesBorder(silhouette.bbox.to_array()));
    }
    Ok(silhouette)
}

/// Segmentation of the half-resolution image `half` against the background model `border`,
/// completed at the resolution of `image`.
fn segment_with(
    image: &RgbImage,
    half: &RgbImage,
    border: &BorderModel,
    opts: &SegmentOptions,
) -> Result<Silhouette, SilhouetteError> {
    let (w, h) = image.dimensions();
    let mut dist = distance_image(half, border, opts.shadow_min_brightness);
    // Otsu on d clamped at 3 × min_threshold: a strongly coloured object would otherwise form
    // modes of its own (lit and shaded sides) and the threshold would split the object. Values
    // above the clamp play no further part.
    let cap = (3.0 * opts.min_threshold * D_SCALE).min(255.0) as u8;
    dist.iter_mut().for_each(|d| *d = (*d).min(cap));
    let level = imageproc::contrast::otsu_level(&dist).max((opts.min_threshold * D_SCALE) as u8);
    let threshold = level as f32 / D_SCALE;
    let binary =
        imageproc::contrast::threshold(&dist, level, imageproc::contrast::ThresholdType::Binary);
    let f = opts.coarse_factor.clamp(1, 8);
    let pad =
        2 * (opts.open_radius as u32 + opts.close_radius as u32 + opts.boundary_band as u32) + 6;
    let (u0, v0, u1, v1) = object_window(&binary, pad).ok_or(SilhouetteError::Empty)?;
    let mut crop = crop_window(&binary, u0, v0, u1 - u0, v1 - v0);
    if opts.open_radius > 0 {
        imageproc::morphology::open_mut(&mut crop, Norm::LInf, opts.open_radius);
    }
    if opts.close_radius > 0 {
        imageproc::morphology::close_mut(&mut crop, Norm::LInf, opts.close_radius);
    }
    let labels = connected_components(&crop, Connectivity::Eight, Luma([0u8]));
    let best = largest_label(&labels).ok_or(SilhouetteError::Empty)?;
    for (p, l) in crop.pixels_mut().zip(labels.pixels()) {
        p.0[0] = if l.0[0] == best { 255 } else { 0 };
    }
    fill_holes(&mut crop, &dist, (u0, v0), level, opts.small_hole_fraction);
    let window = f * opts.boundary_band.max(1) as u32 + 1;
    let full = full_resolution(&crop, image, (u0, v0), opts.boundary_band.max(1), window, f);
    let mut mask = GrayImage::new(w, h);
    image::imageops::replace(&mut mask, &full, (f * u0) as i64, (f * v0) as i64);
    checked(mask, threshold)
}

/// The signed distance (px) from each pixel centre of `mask` to the other class: minus the
/// distance to the nearest background pixel for object pixels (≥ 128), plus the distance to the
/// nearest object pixel for background pixels; row-major. Exact Euclidean (imageproc).
pub fn signed_distance_field(mask: &GrayImage) -> Vec<f32> {
    use imageproc::distance_transform::euclidean_squared_distance_transform as edt;
    let binary = binarised(mask);
    let inverse = GrayImage::from_fn(mask.width(), mask.height(), |u, v| {
        Luma([255 - binary.get_pixel(u, v).0[0]])
    });
    let (to_object, to_background) = (edt(&binary), edt(&inverse));
    to_object
        .pixels()
        .zip(to_background.pixels())
        .map(|(o, b)| (o.0[0].sqrt() - b.0[0].sqrt()) as f32)
        .collect()
}

/// Intersection over union of the object pixels (≥ 128) of two masks of equal size.
pub fn iou(a: &GrayImage, b: &GrayImage) -> f64 {
    let (mut inter, mut union) = (0u64, 0u64);
    for (p, q) in a.pixels().zip(b.pixels()) {
        let (x, y) = (p.0[0] >= 128, q.0[0] >= 128);
        inter += u64::from(x && y);
        union += u64::from(x || y);
    }
    if union == 0 {
        1.0
    } else {
        inter as f64 / union as f64
    }
}

/// The `w` × `h` window of `mask` from column `u0`, row `v0` (inside the mask), copied a row at
/// a time: `image`'s `crop_imm(..).to_image()` copies pixel by pixel, which was most of the
/// visual hull's construction (5 of its 5.5 ms for the teddy's 13 views of 1280x960).
pub(crate) fn crop_window(mask: &GrayImage, u0: u32, v0: u32, w: u32, h: u32) -> GrayImage {
    let stride = mask.width() as usize;
    let (u0, v0, w, h) = (u0 as usize, v0 as usize, w as usize, h as usize);
    let raw = mask.as_raw();
    let mut pixels = Vec::with_capacity(w * h);
    for row in v0..v0 + h {
        pixels.extend_from_slice(&raw[row * stride + u0..row * stride + u0 + w]);
    }
    GrayImage::from_raw(w as u32, h as u32, pixels).expect("a window of the mask fits in it")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Camera, Intrinsics};

    /// The next of a xorshift sequence (`state` odd): the property tests' random pixels.
    fn xorshift(state: &mut u64) -> u64 {
        *state ^= *state << 13;
        *state ^= *state >> 7;
        *state ^= *state << 17;
        *state
    }

    proptest::proptest! {
        #[test]
        fn a_window_copied_by_rows_is_image_s_crop(
            (w, h) in (1u32..40, 1u32..40),
            corner in (0.0..1.0f64, 0.0..1.0f64),
            size in (0.0..1.0f64, 0.0..1.0f64),
            seed in 0u64..1000,
        ) {
            let mask = GrayImage::from_fn(w, h, |x, y| {
                Luma([((x as u64 * 31 + y as u64 * 17 + seed * 7) % 251) as u8])
            });
            let u0 = ((corner.0 * w as f64) as u32).min(w - 1);
            let v0 = ((corner.1 * h as f64) as u32).min(h - 1);
            let cw = 1 + ((size.0 * (w - u0) as f64) as u32).min(w - u0 - 1);
            let ch = 1 + ((size.1 * (h - v0) as f64) as u32).min(h - v0 - 1);
            let expected = image::imageops::crop_imm(&mask, u0, v0, cw, ch).to_image();
            proptest::prop_assert_eq!(crop_window(&mask, u0, v0, cw, ch), expected);
        }

        #[test]
        fn extent_is_the_box_and_count_of_the_object_pixels(
            (w, h) in (1u32..600, 1u32..12),
            density in proptest::prop_oneof![proptest::strategy::Just(0.0), 0.0..0.1f64, 0.9..1.0f64, proptest::strategy::Just(1.0)],
            seed in 0u64..10_000,
        ) {
            let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
            let mask = GrayImage::from_fn(w, h, |_, _| {
                let r = xorshift(&mut state);
                let object = ((r >> 11) % 1000) as f64 / 1000.0 < density;
                Luma([if object { 128 + (r % 128) as u8 } else { (r % 128) as u8 }])
            });
            let pixels: Vec<(u32, u32)> = mask
                .enumerate_pixels()
                .filter(|(_, _, p)| p[0] >= 128)
                .map(|(x, y, _)| (x, y))
                .collect();
            let expected = (!pixels.is_empty()).then(|| {
                let b = PixelBox {
                    umin: pixels.iter().map(|p| p.0).min().unwrap(),
                    vmin: pixels.iter().map(|p| p.1).min().unwrap(),
                    umax: pixels.iter().map(|p| p.0).max().unwrap(),
                    vmax: pixels.iter().map(|p| p.1).max().unwrap(),
                };
                (b, pixels.len() as u64)
            });
            proptest::prop_assert_eq!(extent(&mask), expected);
        }

        #[test]
        fn holes_are_the_enclosed_background_regions_labelled_over_the_whole_image(
            (w, h) in (5u32..40, 5u32..40),
            density in 0.2..0.9f64,
            seed in 0u64..10_000,
            min_fraction in 0.0..0.05f64,
        ) {
            // random object pixels inside a two-pixel background border
            let mut state = seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1;
            let mask = GrayImage::from_fn(w, h, |x, y| {
                let object = (xorshift(&mut state) % 1000) as f64 / 1000.0 < density;
                let inner = x >= 2 && y >= 2 && x + 2 < w && y + 2 < h;
                Luma([if inner && object { 255 } else { 0 }])
            });
            let Ok(silhouette) = from_mask(&mask) else {
                return Ok(());
            };
            // the reference: every 4-connected background region of the whole image but the
            // one at its corner, counted where it is at least the fraction of the area
            let background = GrayImage::from_fn(w, h, |x, y| {
                Luma([if mask.get_pixel(x, y)[0] >= 128 { 0 } else { 255 }])
            });
            let labels = connected_components(&background, Connectivity::Four, Luma([0u8]));
            let outside = labels.get_pixel(0, 0)[0];
            let mut sizes = std::collections::HashMap::new();
            for p in labels.pixels().filter(|p| p[0] != 0 && p[0] != outside) {
                *sizes.entry(p[0]).or_insert(0u64) += 1;
            }
            let least = (min_fraction * silhouette.area as f64).max(1.0);
            let expected = sizes.values().filter(|&&n| n as f64 >= least).count();
            proptest::prop_assert_eq!(silhouette.holes(min_fraction), expected);
        }
    }

    #[test]
    fn a_ring_has_one_hole_a_disc_and_a_notched_disc_none() {
        // a disc of radius 30 px, a ring of radii 30 and 12, a disc notched to its edge
        let shape = |inside: &dyn Fn(f64, f64) -> bool| {
            let mask = GrayImage::from_fn(100, 100, |x, y| {
                let (u, v) = (x as f64 - 49.5, y as f64 - 49.5);
                Luma([if inside(u, v) { 255 } else { 0 }])
            });
            from_mask(&mask).unwrap().holes(0.005)
        };
        let r = |u: f64, v: f64| (u * u + v * v).sqrt();
        assert_eq!(shape(&|u, v| r(u, v) < 30.0), 0);
        assert_eq!(shape(&|u, v| r(u, v) < 30.0 && r(u, v) > 12.0), 1);
        assert_eq!(
            shape(&|u, v| r(u, v) < 30.0 && !(v.abs() < 3.0 && u > 5.0)),
            0
        );
        // a hole smaller than the fraction asked for is not counted
        assert_eq!(shape(&|u, v| r(u, v) < 30.0 && r(u, v) > 1.0), 0);
    }
    use crate::mesh::builtin;
    use crate::render::{render, Scene, SceneStyle};
    use crate::stations::StationLayout;
    use crate::Vec3;

    fn views(
        mesh: &crate::mesh::Mesh,
        style: SceneStyle,
        w: u32,
        h: u32,
    ) -> Vec<crate::render::RenderedView> {
        let scene = Scene::new(mesh, style);
        let i = Intrinsics::from_vertical_fov(w, h, 40f64.to_radians());
        let c = mesh.aabb().center();
        StationLayout::paper13()
            .cameras(i, c, 0.3)
            .iter()
            .enumerate()
            .map(|(k, cam)| render(&scene, cam, k as u64))
            .collect()
    }

    #[test]
    fn segmentation_recovers_rendered_masks_of_the_paper_objects() {
        for mesh in [builtin::teddy(), builtin::bottle()] {
            for (k, v) in views(&mesh, SceneStyle::default(), 640, 480)
                .iter()
                .enumerate()
            {
                for coarse_factor in [1, 2, 3] {
                    let opts = SegmentOptions {
                        coarse_factor,
                        ..Default::default()
                    };
                    let s = segment(&v.image, &opts).unwrap();
                    let q = iou(&s.mask, &v.mask);
                    assert!(q > 0.98, "view {k}, coarse factor {coarse_factor}: IoU {q}");
                }
            }
        }
    }

    #[test]
    fn an_image_without_object_gives_an_empty_silhouette() {
        let far = builtin::sphere(0.01, 16).translated(Vec3::new(5.0, 5.0, 0.0));
        let scene = Scene::new(&far, SceneStyle::default());
        let i = Intrinsics::from_vertical_fov(320, 240, 40f64.to_radians());
        let v = render(
            &scene,
            &Camera::look_at(i, Vec3::new(0.0, 0.0, 0.5), Vec3::zeros()),
            1,
        );
        assert_eq!(
            segment(&v.image, &SegmentOptions::default()),
            Err(SilhouetteError::Empty)
        );
    }

    #[test]
    fn an_object_cut_by_the_border_is_reported() {
        let scene = Scene::new(&builtin::bottle(), SceneStyle::default());
        let i = Intrinsics::from_vertical_fov(320, 240, 40f64.to_radians());
        // looking past the bottle, which stands half out of the view on the left
        let cam = Camera::look_at(i, Vec3::new(0.0, -0.25, 0.12), Vec3::new(0.13, 0.0, 0.04));
        assert!(cam.project(&Vec3::new(0.0, 0.0, 0.05)).unwrap().x < 10.0);
        let v = render(&scene, &cam, 1);
        let r = segment(&v.image, &SegmentOptions::default());
        assert!(
            matches!(r, Err(SilhouetteError::TouchesBorder(_))),
            "{:?}",
            r.map(|s| s.bbox)
        );
        assert!(matches!(
            from_mask(&v.mask),
            Err(SilhouetteError::TouchesBorder(_))
        ));
    }
}

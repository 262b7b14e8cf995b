//! Cleaning a thresholded image into one silhouette: the object window, the largest
//! component, hole filling and the sub-pixel boundary decision.

use image::{GrayImage, Luma, RgbImage};
use imageproc::distance_transform::Norm;
use imageproc::region_labelling::{connected_components, Connectivity};

/// The label with the most pixels among the non-zero labels of `labels`, if any.
pub(super) fn largest_label(labels: &image::ImageBuffer<Luma<u32>, Vec<u32>>) -> Option<u32> {
    let mut count: Vec<u64> = Vec::new();
    for p in labels.pixels() {
        let l = p.0[0] as usize;
        if l > 0 {
            if l >= count.len() {
                count.resize(l + 1, 0);
            }
            count[l] += 1;
        }
    }
    (1..count.len())
        .max_by_key(|&l| (count[l], std::cmp::Reverse(l)))
        .map(|l| l as u32)
}

/// A window (u0, v0, u1, v1), exclusive ends, around the largest blob of `binary`, found on a
/// 4× max-pooled copy, widened by `pad` pixels.
pub(super) fn object_window(binary: &GrayImage, pad: u32) -> Option<(u32, u32, u32, u32)> {
    const F: u32 = 4;
    let (w, h) = binary.dimensions();
    let (pw, ph) = (w.div_ceil(F), h.div_ceil(F));
    let mut pooled = GrayImage::new(pw, ph);
    let pooled_raw: &mut [u8] = &mut pooled;
    for (v, row) in binary.as_raw().chunks_exact(w as usize).enumerate() {
        let target = &mut pooled_raw[(v / F as usize) * pw as usize..][..pw as usize];
        for (u, &p) in row.iter().enumerate() {
            target[u / F as usize] |= p;
        }
    }
    let labels = connected_components(&pooled, Connectivity::Eight, Luma([0u8]));
    let best = largest_label(&labels)?;
    let (mut u0, mut v0, mut u1, mut v1) = (u32::MAX, u32::MAX, 0, 0);
    for (u, v, l) in labels.enumerate_pixels() {
        if l.0[0] == best {
            (u0, v0, u1, v1) = (u0.min(u), v0.min(v), u1.max(u), v1.max(v));
        }
    }
    Some((
        (u0 * F).saturating_sub(pad),
        (v0 * F).saturating_sub(pad),
        ((u1 + 1) * F + pad).min(w),
        ((v1 + 1) * F + pad).min(h),
    ))
}

/// Fills the holes of `blob` (background regions it encloses), except large ones that look like
/// background: at least `small_fraction` of the blob's area with most pixels below half the
/// threshold `level` in the distance image `dist` (offset by `origin`).
pub(super) fn fill_holes(
    blob: &mut GrayImage,
    dist: &GrayImage,
    origin: (u32, u32),
    level: u8,
    small_fraction: f64,
) {
    let inverse = GrayImage::from_fn(blob.width(), blob.height(), |u, v| {
        Luma([255 - blob.get_pixel(u, v).0[0]])
    });
    let labels = connected_components(&inverse, Connectivity::Four, Luma([0u8]));
    let (w, h) = blob.dimensions();
    let mut n = 0usize;
    for p in labels.pixels() {
        n = n.max(p.0[0] as usize);
    }
    // per label: pixel count, background-like pixels, touches the window border
    let mut stats = vec![(0u64, 0u64, false); n + 1];
    let mut area = 0u64;
    for (u, v, l) in labels.enumerate_pixels() {
        let l = l.0[0] as usize;
        if l == 0 {
            area += 1;
            continue;
        }
        let s = &mut stats[l];
        s.0 += 1;
        if dist.get_pixel(u + origin.0, v + origin.1).0[0] < level / 2 {
            s.1 += 1;
        }
        if u == 0 || v == 0 || u == w - 1 || v == h - 1 {
            s.2 = true;
        }
    }
    let fill: Vec<bool> = stats
        .iter()
        .map(|&(count, like_bg, border)| {
            !border && ((count as f64) < small_fraction * area as f64 || like_bg * 2 < count)
        })
        .collect();
    for (p, l) in blob.pixels_mut().zip(labels.pixels()) {
        if l.0[0] != 0 && fill[l.0[0] as usize] {
            p.0[0] = 255;
        }
    }
}

/// The full-resolution silhouette from the coarse one, `blob` (at half resolution, placed at
/// `origin` in the half-resolution image): full-resolution pixels whose coarse parent lies
/// within `band` coarse pixels of the coarse boundary are decided by the colour mixture they
/// show; the others take their parent's label.
///
/// Each band pixel's colour I is compared with the local background colour B (the mean of
/// full-resolution pixels outside the band and outside the blob, within `window` px) and the
/// local object colour F (likewise inside the blob): the pixel is object when I is nearer F.
/// For a mixed edge pixel, I = (1 − a)B + aF, this holds when the object covers at least half
/// of the pixel (a ≥ ½): the mask's own definition (a pixel is object when its centre is inside
/// the object's projection) for edges that are locally straight, whichever background cluster
/// the mixture happens to resemble. A colour off that line (a dark side face seen edge-on) goes
/// to the nearer reference. A band pixel without both references, or where
/// F and B differ by less than 12 levels, takes its parent's label. Returns the mask of the
/// full-resolution window (origin `2 × origin`) that the coarse window covers.
pub(super) fn full_resolution(
    blob: &GrayImage,
    image: &RgbImage,
    origin: (u32, u32),
    band: u8,
    window: u32,
    factor: u32,
) -> GrayImage {
    let inner = imageproc::morphology::erode(blob, Norm::LInf, band);
    let outer = imageproc::morphology::dilate(blob, Norm::LInf, band);
    let (fw, fh) = (
        (factor * blob.width()).min(image.width() - factor * origin.0),
        (factor * blob.height()).min(image.height() - factor * origin.1),
    );
    // per coarse pixel: 2 inside (reference F), 0 outside (reference B), 1 in the band
    let coarse: Vec<u8> = inner
        .as_raw()
        .iter()
        .zip(outer.as_raw())
        .map(|(&i, &o)| {
            if i != 0 {
                2
            } else if o == 0 {
                0
            } else {
                1
            }
        })
        .collect();
    let cw = blob.width();
    let at = |u: u32, v: u32| coarse[((v / factor) * cw + u / factor) as usize];
    let colour = |u: u32, v: u32| {
        image
            .get_pixel(u + factor * origin.0, v + factor * origin.1)
            .0
            .map(f32::from)
    };
    let mut out = GrayImage::new(fw, fh);
    let out_raw: &mut [u8] = &mut out;
    for (k, &c) in coarse.iter().enumerate() {
        if c == 0 {
            continue;
        }
        let (cu, cv) = (k as u32 % cw, k as u32 / cw);
        let parent = blob.as_raw()[k] != 0;
        for v in factor * cv..(factor * cv + factor).min(fh) {
            for u in factor * cu..(factor * cu + factor).min(fw) {
                let object = c == 2
                    || mixture_decision(u, v, (fw, fh), window, &at, &colour).unwrap_or(parent);
                if object {
                    out_raw[(v * fw + u) as usize] = 255;
                }
            }
        }
    }
    out
}

/// Whether the colour at (u, v) lies past the midpoint from the local background mean to the
/// local object mean (see [`full_resolution`]); `None` without usable references.
fn mixture_decision(
    u: u32,
    v: u32,
    (w, h): (u32, u32),
    window: u32,
    class: &impl Fn(u32, u32) -> u8,
    colour: &impl Fn(u32, u32) -> [f32; 3],
) -> Option<bool> {
    let (mut f, mut nf, mut b, mut nb) = ([0.0f32; 3], 0.0f32, [0.0f32; 3], 0.0f32);
    for y in v.saturating_sub(window)..(v + window + 1).min(h) {
        for x in u.saturating_sub(window)..(u + window + 1).min(w) {
            match class(x, y) {
                2 => {
                    let c = colour(x, y);
                    (0..3).for_each(|k| f[k] += c[k]);
                    nf += 1.0;
                }
                0 => {
                    let c = colour(x, y);
                    (0..3).for_each(|k| b[k] += c[k]);
                    nb += 1.0;
                }
                _ => {}
            }
        }
    }
    if nf == 0.0 || nb == 0.0 {
        return None;
    }
    let (f, b) = (f.map(|x| x / nf), b.map(|x| x / nb));
    let fb: [f32; 3] = std::array::from_fn(|k| f[k] - b[k]);
    let len2 = fb.iter().map(|x| x * x).sum::<f32>();
    if len2 < 144.0 {
        return None;
    }
    let c = colour(u, v);
    let to_f = (0..3).map(|k| (c[k] - f[k]).powi(2)).sum::<f32>();
    let to_b = (0..3).map(|k| (c[k] - b[k]).powi(2)).sum::<f32>();
    Some(to_f <= to_b)
}

/// The image at 1/`factor` resolution, each pixel the mean of a `factor` × `factor` block
/// (partial blocks at the right and bottom edges dropped).
pub(super) fn coarse_resolution(image: &RgbImage, factor: u32) -> RgbImage {
    if factor == 2 {
        return half_resolution(image);
    }
    let f = factor as usize;
    let (w, h) = (image.width() / factor, image.height() / factor);
    let stride = image.width() as usize * 3;
    let raw = image.as_raw();
    let mut sums = vec![0u32; w as usize * 3];
    let mut out = vec![0u8; (w * h * 3) as usize];
    let area = (f * f) as u32;
    for (v, row) in out.chunks_exact_mut(w as usize * 3).enumerate() {
        sums.iter_mut().for_each(|s| *s = 0);
        for y in f * v..f * v + f {
            let line = &raw[y * stride..y * stride + 3 * f * w as usize];
            for (sum, block) in sums.chunks_exact_mut(3).zip(line.chunks_exact(3 * f)) {
                for px in block.chunks_exact(3) {
                    sum[0] += px[0] as u32;
                    sum[1] += px[1] as u32;
                    sum[2] += px[2] as u32;
                }
            }
        }
        for (o, &s) in row.iter_mut().zip(&sums) {
            *o = ((s + area / 2) / area) as u8;
        }
    }
    RgbImage::from_raw(w, h, out).expect("w × h pixels")
}

/// [`coarse_resolution`] for the default factor 2, unrolled.
fn half_resolution(image: &RgbImage) -> RgbImage {
    let (w, h) = (image.width() / 2, image.height() / 2);
    let stride = image.width() as usize * 3;
    let mut out = vec![0u8; (w * h * 3) as usize];
    for (v, row) in out.chunks_exact_mut(w as usize * 3).enumerate() {
        let top = &image.as_raw()[2 * v * stride..2 * v * stride + stride];
        let bottom = &image.as_raw()[(2 * v + 1) * stride..(2 * v + 2) * stride];
        for (u, px) in row.chunks_exact_mut(3).enumerate() {
            let (a, b) = (&top[6 * u..6 * u + 6], &bottom[6 * u..6 * u + 6]);
            for c in 0..3 {
                let sum = a[c] as u16 + a[c + 3] as u16 + b[c] as u16 + b[c + 3] as u16;
                px[c] = ((sum + 2) / 4) as u8;
            }
        }
    }
    RgbImage::from_raw(w, h, out).expect("w × h pixels")
}

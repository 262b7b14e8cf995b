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
    for (u, v, p) in binary.enumerate_pixels() {
        if p.0[0] != 0 {
            pooled.put_pixel(u / F, v / F, Luma([255]));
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

/// Decides the pixels within `band` px of the blob's boundary by the colour mixture they show.
///
/// Each such pixel's colour I is projected on the segment from the local background colour B
/// (the mean of pixels farther than `band` outside the blob, within `window` px) to the local
/// object colour F (the mean of pixels farther than `band` inside): the pixel is object when
/// the projection passes the midpoint, i.e. when the object covers at least half of the pixel.
/// This is the mask's own definition (a pixel is object when its centre is inside the object's
/// projection) for edges that are locally straight, and it does not depend on which background
/// cluster a mixed colour happens to resemble. Pixels without both references, or where F and B
/// differ by less than 12 levels, keep their label. `origin` places `blob` in `image`.
pub(super) fn refine_boundary(
    blob: &mut GrayImage,
    image: &RgbImage,
    origin: (u32, u32),
    band: u8,
    window: u32,
) {
    let inner = imageproc::morphology::erode(blob, Norm::LInf, band);
    let outer = imageproc::morphology::dilate(blob, Norm::LInf, band);
    let (w, h) = blob.dimensions();
    let colour = |u: u32, v: u32| image.get_pixel(u + origin.0, v + origin.1).0.map(f32::from);
    let mut decided = Vec::new();
    for v in 0..h {
        for u in 0..w {
            if outer.get_pixel(u, v).0[0] == 0 || inner.get_pixel(u, v).0[0] != 0 {
                continue;
            }
            let (mut f, mut nf, mut b, mut nb) = ([0.0f32; 3], 0.0f32, [0.0f32; 3], 0.0f32);
            for y in v.saturating_sub(window)..(v + window + 1).min(h) {
                for x in u.saturating_sub(window)..(u + window + 1).min(w) {
                    if inner.get_pixel(x, y).0[0] != 0 {
                        let c = colour(x, y);
                        (0..3).for_each(|k| f[k] += c[k]);
                        nf += 1.0;
                    } else if outer.get_pixel(x, y).0[0] == 0 {
                        let c = colour(x, y);
                        (0..3).for_each(|k| b[k] += c[k]);
                        nb += 1.0;
                    }
                }
            }
            if nf == 0.0 || nb == 0.0 {
                continue;
            }
            let (f, b) = (f.map(|x| x / nf), b.map(|x| x / nb));
            let fb: [f32; 3] = std::array::from_fn(|k| f[k] - b[k]);
            let len2 = fb.iter().map(|x| x * x).sum::<f32>();
            if len2 < 144.0 {
                continue;
            }
            let c = colour(u, v);
            let t = (0..3).map(|k| (c[k] - b[k]) * fb[k]).sum::<f32>() / len2;
            decided.push((u, v, t >= 0.5));
        }
    }
    for (u, v, object) in decided {
        blob.put_pixel(u, v, Luma([if object { 255 } else { 0 }]));
    }
}

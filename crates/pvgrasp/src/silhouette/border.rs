//! Objects that reach the image border.
//!
//! An object that reaches the border lends its own colours to the border's background model,
//! and its silhouette then stops short of the border, or vanishes. These functions find such
//! colours so that the segmentation can report the object as not wholly in view.

use super::background::{background_distance, colour_model, BorderModel};
use super::{segment_with, SegmentOptions, Silhouette, SilhouetteError};
use image::RgbImage;

/// Why nothing was found: an object cut by the border whose colours took over the background
/// model (then `TouchesBorder`), or really nothing (`Empty`).
///
/// A cut object shows on the border as one short run of its own colours. Each cluster whose
/// border samples all lie within one arc of at most a quarter of the perimeter is left out of
/// the model in turn; if that reveals a silhouette reaching the border band, the object touches
/// the border. Background surrounds the object and runs along much of the border (the sky band
/// of a low view covers the top edge, a wall shows on both sides), so it is not left out.
pub(super) fn cut_object(
    image: &RgbImage,
    half: &RgbImage,
    border: &BorderModel,
    opts: &SegmentOptions,
) -> SilhouetteError {
    let (w, h) = half.dimensions();
    let perimeter = 2.0 * (w + h) as f64;
    // position along the perimeter: top edge, right edge, bottom edge, left edge
    let along = |(u, v): (u32, u32)| -> f64 {
        let (u, v) = (u as f64, v as f64);
        let d = [v, w as f64 - 1.0 - u, h as f64 - 1.0 - v, u];
        let edge = (0..4)
            .min_by(|&a, &b| d[a].total_cmp(&d[b]))
            .expect("four edges");
        match edge {
            0 => u,
            1 => w as f64 + v,
            2 => (w + h) as f64 + (w as f64 - u),
            _ => (2 * w + h) as f64 + (h as f64 - v),
        }
    };
    let compact: Vec<usize> = (0..border.clusters.len())
        .filter(|&c| {
            let mut t: Vec<f64> = border.samples_of(c).map(along).collect();
            t.sort_by(f64::total_cmp);
            let mut gap =
                perimeter - t.last().copied().unwrap_or(0.0) + t.first().copied().unwrap_or(0.0);
            for pair in t.windows(2) {
                gap = gap.max(pair[1] - pair[0]);
            }
            t.len() >= 2 && gap >= 0.75 * perimeter
        })
        .collect();
    // each compact cluster alone, then all of them (a cut object may show several shades)
    let mut trials: Vec<Vec<usize>> = compact.iter().map(|&c| vec![c]).collect();
    if compact.len() > 1 {
        trials.push(compact.clone());
    }
    for drop in trials {
        let kept = border.without(&drop);
        if kept.clusters.is_empty() {
            continue;
        }
        match segment_with(image, half, &kept, opts) {
            Err(e @ SilhouetteError::TouchesBorder(_)) => return e,
            Ok(s) if s.bbox.margin(image.width(), image.height()) < opts.border + 4 => {
                return SilhouetteError::TouchesBorder(s.bbox.to_array())
            }
            _ => {}
        }
    }
    SilhouetteError::Empty
}

/// Indices of background clusters that look like the object of `first` and whose border
/// samples (at `positions`, half-resolution pixels) lie within 4 % of the image diagonal of its
/// bounding box.
pub(super) fn object_coloured_clusters(
    image: &RgbImage,
    first: &Silhouette,
    border: &BorderModel,
    opts: &SegmentOptions,
) -> Vec<usize> {
    let (w, h) = image.dimensions();
    let reach = 0.04 * ((w as f64).powi(2) + (h as f64).powi(2)).sqrt();
    let b = first.bbox;
    // border sample positions are in coarse pixels
    let near = |(u, v): (u32, u32)| {
        let f = opts.coarse_factor.clamp(1, 8);
        let (u, v) = (f * u, f * v);
        let du = (b.umin as f64 - u as f64)
            .max(u as f64 - b.umax as f64)
            .max(0.0);
        let dv = (b.vmin as f64 - v as f64)
            .max(v as f64 - b.vmax as f64)
            .max(0.0);
        du.max(dv) <= reach
    };
    let near_clusters: Vec<usize> = (0..border.clusters.len())
        .filter(|&c| border.samples_of(c).any(near))
        .collect();
    if near_clusters.is_empty() {
        return Vec::new();
    }
    let step = ((first.area / 4000).max(1) as f64).sqrt().ceil() as u32;
    let mut samples = Vec::new();
    for v in (b.vmin..=b.vmax).step_by(step as usize) {
        for u in (b.umin..=b.umax).step_by(step as usize) {
            if first.mask.get_pixel(u, v).0[0] == 255 {
                samples.push(image.get_pixel(u, v).0.map(f32::from));
            }
        }
    }
    let (object, _) = colour_model(&samples, 4);
    let shadow = opts.shadow_min_brightness;
    near_clusters
        .into_iter()
        .filter(|&c| {
            let mean = border.clusters[c].mean();
            background_distance(mean, &object, shadow) < 2.0
                && background_distance(mean, &border.without(&[c]).clusters, shadow)
                    > first.threshold
        })
        .collect()
}

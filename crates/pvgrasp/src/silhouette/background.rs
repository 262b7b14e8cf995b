//! The background model and the shadow-tolerant background distance d (see the parent module).

use image::{GrayImage, RgbImage};

#[derive(Clone, Copy, Debug)]
pub(super) struct Cluster {
    mean: [f32; 3],
    inv_norm2: f32,
    norm: f32,
    inv_sigma_cd: f32,
    alpha_max: f32,
    inv_sigma_alpha: f32,
}

/// Scale of the quantised distance image: d is stored as round(d × D_SCALE), clamped to 255.
pub(super) const D_SCALE: f32 = 8.0;

fn alpha_cd(c: [f32; 3], mean: [f32; 3], inv_norm2: f32) -> (f32, f32) {
    let a = (c[0] * mean[0] + c[1] * mean[1] + c[2] * mean[2]) * inv_norm2;
    let d: [f32; 3] = std::array::from_fn(|k| c[k] - a * mean[k]);
    (a, (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
}

/// Every second pixel of the band of width `border` along the image border: positions and
/// colours.
pub(super) fn border_samples(image: &RgbImage, border: u32) -> (Vec<(u32, u32)>, Vec<[f32; 3]>) {
    let (w, h) = image.dimensions();
    let b = border.min(w / 4).min(h / 4).max(1);
    let (mut pos, mut col) = (Vec::new(), Vec::new());
    for v in (0..h).step_by(2) {
        for u in (0..w).step_by(2) {
            if u < b || v < b || u >= w - b || v >= h - b {
                pos.push((u, v));
                col.push(image.get_pixel(u, v).0.map(f32::from));
            }
        }
    }
    (pos, col)
}

/// k-means of `samples` in RGB: the centres and each sample's centre index.
fn kmeans(samples: &[[f32; 3]], k: usize) -> (Vec<[f32; 3]>, Vec<usize>) {
    let dist2 = |a: &[f32; 3], b: &[f32; 3]| (0..3).map(|i| (a[i] - b[i]).powi(2)).sum::<f32>();
    // Deterministic farthest-point start from the first sample.
    let mut centres = vec![samples[0]];
    let mut nearest: Vec<f32> = samples.iter().map(|s| dist2(s, &centres[0])).collect();
    while centres.len() < k {
        let (i, &d) = nearest
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .expect("samples");
        if d < 4.0 {
            break; // every sample is within 2 levels of a centre
        }
        centres.push(samples[i]);
        for (n, s) in nearest.iter_mut().zip(samples) {
            *n = n.min(dist2(s, &samples[i]));
        }
    }
    let mut assign = vec![0usize; samples.len()];
    for _ in 0..10 {
        for (a, s) in assign.iter_mut().zip(samples) {
            *a = (0..centres.len())
                .min_by(|&x, &y| dist2(s, &centres[x]).total_cmp(&dist2(s, &centres[y])))
                .expect("centres");
        }
        let mut sum = vec![[0.0f64; 3]; centres.len()];
        let mut count = vec![0usize; centres.len()];
        for (a, s) in assign.iter().zip(samples) {
            count[*a] += 1;
            (0..3).for_each(|i| sum[*a][i] += s[i] as f64);
        }
        for c in 0..centres.len() {
            if count[c] > 0 {
                centres[c] = std::array::from_fn(|i| (sum[c][i] / count[c] as f64) as f32);
            }
        }
    }
    (centres, assign)
}

/// A colour model: up to `k` clusters of `samples` with their spreads, and the index of each
/// sample's cluster (`usize::MAX` for samples of clusters too small to keep).
pub(super) fn colour_model(samples: &[[f32; 3]], k: usize) -> (Vec<Cluster>, Vec<usize>) {
    if samples.is_empty() {
        return (Vec::new(), Vec::new());
    }
    let (centres, mut assign) = kmeans(samples, k.max(1));
    let mut out = Vec::new();
    let mut renumber = vec![usize::MAX; centres.len()];
    for (c, mean) in centres.iter().enumerate() {
        let norm2 = mean.iter().map(|x| x * x).sum::<f32>().max(1.0);
        let inv_norm2 = 1.0 / norm2;
        let probe = Cluster {
            mean: *mean,
            inv_norm2,
            norm: norm2.sqrt(),
            inv_sigma_cd: 1.0,
            alpha_max: 0.0,
            inv_sigma_alpha: 0.0,
        };
        let (mut n, mut cd2, mut a1, mut a2) = (0.0f32, 0.0f32, 0.0f32, 0.0f32);
        for (s, _) in samples.iter().zip(&assign).filter(|(_, &a)| a == c) {
            let (a, cd) = alpha_cd(*s, *mean, inv_norm2);
            n += 1.0;
            let angle = chroma(cd, a, &probe);
            cd2 += angle * angle;
            a1 += a;
            a2 += a * a;
        }
        if n < 3.0 {
            continue;
        }
        renumber[c] = out.len();
        let sigma_cd = (cd2 / n).sqrt().max(0.02);
        let sigma_alpha = ((a2 / n - (a1 / n).powi(2)).max(0.0)).sqrt().max(0.03);
        out.push(Cluster {
            inv_sigma_cd: 1.0 / sigma_cd,
            alpha_max: 1.0 + 2.5 * sigma_alpha,
            inv_sigma_alpha: 1.0 / sigma_alpha,
            ..probe
        });
    }
    for a in &mut assign {
        *a = renumber[*a];
    }
    (out, assign)
}

impl Cluster {
    /// The cluster's mean colour (8-bit levels).
    pub(super) fn mean(&self) -> [f32; 3] {
        self.mean
    }
}

/// The background distance d of colour `c` (see the module documentation).
pub(super) fn background_distance(c: [f32; 3], model: &[Cluster], alpha_min: f32) -> f32 {
    let mut best = f32::INFINITY;
    for k in model {
        let (a, cd) = alpha_cd(c, k.mean, k.inv_norm2);
        let d = chroma(cd, a, k) * k.inv_sigma_cd
            + (alpha_min - a).max(0.0) / 0.04
            + (a - k.alpha_max).max(0.0) * k.inv_sigma_alpha;
        best = best.min(d);
    }
    best
}

/// Chromatic distortion as an angle (radians, small-angle): CD over the brightness of the
/// matched background colour αμ, floored at 24 levels so that sensor noise in very dark pixels
/// does not count as colour.
#[inline]
fn chroma(cd: f32, alpha: f32, k: &Cluster) -> f32 {
    let brightness = alpha.max(0.0) * k.norm;
    cd / brightness.max(24.0)
}

/// The quantised background distance of every pixel: round(d × 8), clamped to 255.
pub(super) fn distance_image(image: &RgbImage, model: &[Cluster], alpha_min: f32) -> GrayImage {
    const EMPTY: u16 = u16::MAX;
    let mut lut = vec![EMPTY; 1 << 21];
    let mut out = GrayImage::new(image.width(), image.height());
    for (o, p) in out.pixels_mut().zip(image.pixels()) {
        let [r, g, b] = p.0;
        let key = ((r as usize >> 1) << 14) | ((g as usize >> 1) << 7) | (b as usize >> 1);
        let mut q = lut[key];
        if q == EMPTY {
            let centre = [r | 1, g | 1, b | 1].map(|x| x as f32);
            let d = background_distance(centre, model, alpha_min);
            q = (d * D_SCALE).round().min(255.0) as u16;
            lut[key] = q;
        }
        o.0[0] = q as u8;
    }
    out
}

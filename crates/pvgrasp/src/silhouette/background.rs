//! The background model and the shadow-tolerant background distance d (see the parent module).

use image::{GrayImage, RgbImage};

#[derive(Clone, Copy, Debug)]
pub(super) struct Cluster {
    mean: [f32; 3],
    inv_norm2: f32,
    norm: f32,
    inv_sigma_cd: f32,
    alpha_min: f32,
    alpha_max: f32,
    inv_sigma_alpha: f32,
    /// Whether the object's cast shadow may fall on this background colour (the support
    /// surface): then darker versions of it, down to the shadow floor, still count as it.
    receives_shadow: bool,
}

/// Scale of the quantised distance image: d is stored as round(d × D_SCALE), clamped to 255.
pub(super) const D_SCALE: f32 = 8.0;

fn alpha_cd(c: [f32; 3], mean: [f32; 3], inv_norm2: f32) -> (f32, f32) {
    let a = (c[0] * mean[0] + c[1] * mean[1] + c[2] * mean[2]) * inv_norm2;
    let d: [f32; 3] = std::array::from_fn(|k| c[k] - a * mean[k]);
    (a, (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt())
}

/// The background as the image border shows it: every second pixel of a band along the
/// border (positions and colours), the colour clusters of those samples, and each sample's
/// cluster (`usize::MAX` for samples of clusters dropped or too small to keep).
#[derive(Clone, Debug)]
pub(super) struct BorderModel {
    pub clusters: Vec<Cluster>,
    pub assign: Vec<usize>,
    pub positions: Vec<(u32, u32)>,
}

impl BorderModel {
    /// The model of `image`'s border band of width `band`, with up to `k` clusters; clusters
    /// seen on the lower half of the border are marked as the support surface.
    pub fn new(image: &RgbImage, band: u32, k: usize) -> Self {
        let (positions, colours) = border_samples(image, band);
        let (mut clusters, assign) = colour_model(&colours, k);
        mark_support(&mut clusters, &assign, &positions, image.height());
        Self {
            clusters,
            assign,
            positions,
        }
    }

    /// The positions of the samples of cluster `c`.
    pub fn samples_of(&self, c: usize) -> impl Iterator<Item = (u32, u32)> + '_ {
        self.positions
            .iter()
            .zip(&self.assign)
            .filter(move |(_, &a)| a == c)
            .map(|(p, _)| *p)
    }

    /// The model without the clusters in `drop`, its samples' cluster indices renumbered.
    pub fn without(&self, drop: &[usize]) -> Self {
        let mut renumber = vec![usize::MAX; self.clusters.len()];
        let mut clusters = Vec::new();
        for (k, m) in self.clusters.iter().enumerate() {
            if !drop.contains(&k) {
                renumber[k] = clusters.len();
                clusters.push(*m);
            }
        }
        let assign = self
            .assign
            .iter()
            .map(|&a| if a == usize::MAX { a } else { renumber[a] })
            .collect();
        Self {
            clusters,
            assign,
            positions: self.positions.clone(),
        }
    }
}

/// Every second pixel of the band of width `border` along the image border: positions and
/// colours.
fn border_samples(image: &RgbImage, border: u32) -> (Vec<(u32, u32)>, Vec<[f32; 3]>) {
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
            alpha_min: 0.0,
            alpha_max: 0.0,
            inv_sigma_alpha: 0.0,
            receives_shadow: false,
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
            alpha_min: 1.0 - 2.5 * sigma_alpha,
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

/// Marks the clusters of the support surface: those with at least a tenth of their border
/// samples on the lower half of the border (bottom edge, and side edges below mid-height),
/// where the camera, held upright above the table, sees the surface the object stands on.
/// Walls, sky and other distant background do not receive the object's shadow.
fn mark_support(model: &mut [Cluster], assign: &[usize], positions: &[(u32, u32)], height: u32) {
    for (c, k) in model.iter_mut().enumerate() {
        let (mut n, mut low) = (0usize, 0usize);
        for (&a, &(_, v)) in assign.iter().zip(positions) {
            if a == c {
                n += 1;
                low += usize::from(v >= height / 2);
            }
        }
        k.receives_shadow = low * 10 >= n && n > 0;
    }
}

/// The background distance d of colour `c` (see the module documentation); `shadow_min` is
/// the darkest brightness ratio of a shadow on the support surface.
pub(super) fn background_distance(c: [f32; 3], model: &[Cluster], shadow_min: f32) -> f32 {
    let mut best = f32::INFINITY;
    for k in model {
        let (a, cd) = alpha_cd(c, k.mean, k.inv_norm2);
        let darker = if k.receives_shadow {
            (shadow_min.min(k.alpha_min) - a).max(0.0) / 0.04
        } else {
            (k.alpha_min - a).max(0.0) * k.inv_sigma_alpha
        };
        let d = chroma(cd, a, k) * k.inv_sigma_cd
            + darker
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

/// A cache of the quantised background distance per colour (7 bits per channel).
struct DistanceLut<'a> {
    clusters: &'a [Cluster],
    shadow_min: f32,
    table: Vec<u8>,
}

impl<'a> DistanceLut<'a> {
    /// Marks a colour not yet computed; distances are clamped below it.
    const EMPTY: u8 = u8::MAX;

    fn new(clusters: &'a [Cluster], shadow_min: f32) -> Self {
        Self {
            clusters,
            shadow_min,
            table: vec![Self::EMPTY; 1 << 21],
        }
    }

    /// round(d × 8), clamped to 254, of colour `p`.
    #[inline]
    fn get(&mut self, p: [u8; 3]) -> u8 {
        let [r, g, b] = p;
        let key = ((r as usize >> 1) << 14) | ((g as usize >> 1) << 7) | (b as usize >> 1);
        let mut q = self.table[key];
        if q == Self::EMPTY {
            let centre = [r | 1, g | 1, b | 1].map(|x| x as f32);
            let d = background_distance(centre, self.clusters, self.shadow_min);
            q = (d * D_SCALE + 0.5).min(254.0) as u8;
            self.table[key] = q;
        }
        q
    }
}

/// Largest background distance (× 8) to the distant clusters through which the distant
/// region grows.
const DISTANT_GROW: u8 = (2.5 * D_SCALE) as u8;

/// The quantised background distance of every pixel: round(d × 8), clamped to 254.
///
/// Distant background (clusters that do not receive shadow: walls, sky) is compared only where
/// it is: each such cluster's region grows from its own border samples through pixels that
/// match it (4-connected, d < 2.5 to that cluster alone), widened by 2 px for mixed edge
/// pixels. Elsewhere only the support surface's clusters describe the background, so that a
/// grey object standing on the table is not taken for a grey wall, nor a white one for the sky,
/// unless it touches a region of that colour.
pub(super) fn distance_image(image: &RgbImage, border: &BorderModel, shadow_min: f32) -> GrayImage {
    let (model, assign, positions) = (
        &border.clusters[..],
        &border.assign[..],
        &border.positions[..],
    );
    let support: Vec<Cluster> = model
        .iter()
        .filter(|k| k.receives_shadow)
        .copied()
        .collect();
    let near: &[Cluster] = if support.is_empty() { model } else { &support };
    let mut lut_near = DistanceLut::new(near, shadow_min);
    let (w, h) = image.dimensions();
    let mut out = GrayImage::new(w, h);
    for (o, p) in out.pixels_mut().zip(image.pixels()) {
        o.0[0] = lut_near.get(p.0);
    }
    if support.is_empty() {
        return out;
    }
    for (c, cluster) in model.iter().enumerate().filter(|(_, k)| !k.receives_shadow) {
        let one = [*cluster];
        let mut lut = DistanceLut::new(&one, shadow_min);
        let (region, (u0, v0, u1, v1)) = grow_region(image, &mut lut, assign, positions, c);
        // widen by 2 px, within the region's bounding box grown by as much
        let (u0, v0) = (u0.saturating_sub(2), v0.saturating_sub(2));
        let (u1, v1) = ((u1 + 3).min(w), (v1 + 3).min(h));
        let crop = super::crop_window(&region, u0, v0, u1 - u0, v1 - v0);
        let wide =
            imageproc::morphology::dilate(&crop, imageproc::distance_transform::Norm::LInf, 2);
        for (x, y, r) in wide.enumerate_pixels() {
            if r.0[0] != 0 {
                let (u, v) = (x + u0, y + v0);
                let d = lut.get(image.get_pixel(u, v).0);
                let o = out.get_pixel_mut(u, v);
                o.0[0] = o.0[0].min(d);
            }
        }
    }
    out
}

/// The pixels reached from the border samples of cluster `c` through pixels whose distance
/// to it (in `lut`) is below [`DISTANT_GROW`], 4-connected, and their bounding box
/// (u0, v0, u1, v1), inclusive.
fn grow_region(
    image: &RgbImage,
    lut: &mut DistanceLut,
    assign: &[usize],
    positions: &[(u32, u32)],
    c: usize,
) -> (GrayImage, (u32, u32, u32, u32)) {
    let (w, h) = image.dimensions();
    let mut region = GrayImage::new(w, h);
    let pixels = image.as_raw();
    let reached: &mut [u8] = &mut region;
    let mut queue: Vec<u32> = Vec::new();
    for (&a, &(u, v)) in assign.iter().zip(positions) {
        let k = (v * w + u) as usize;
        if a == c && reached[k] == 0 {
            reached[k] = 255;
            queue.push(k as u32);
        }
    }
    let mut bbox = (u32::MAX, u32::MAX, 0, 0);
    while let Some(k) = queue.pop() {
        let (u, v) = (k % w, k / w);
        bbox = (bbox.0.min(u), bbox.1.min(v), bbox.2.max(u), bbox.3.max(v));
        let mut visit = |n: u32| {
            let n = n as usize;
            if reached[n] == 0
                && lut.get([pixels[3 * n], pixels[3 * n + 1], pixels[3 * n + 2]]) < DISTANT_GROW
            {
                reached[n] = 255;
                queue.push(n as u32);
            }
        };
        if u > 0 {
            visit(k - 1);
        }
        if u + 1 < w {
            visit(k + 1);
        }
        if v > 0 {
            visit(k - w);
        }
        if v + 1 < h {
            visit(k + w);
        }
    }
    if bbox.0 == u32::MAX {
        bbox = (0, 0, 0, 0);
    }
    (region, bbox)
}

//! The world around the object: a textured table, the room beyond it and a bright sky band.
//!
//! The table is the rectangle |x| ≤ 0.6 m, |y| ≤ 0.45 m of the plane z = 0, covered with a
//! blue-grey cutting mat: a 1 cm grid of faint lines, a 5 cm grid of stronger ones and two
//! scales of value noise. Rays that miss the table see the room: a warm grey wall below a
//! bright sky band that starts 2° below the horizontal, so that the low views (20° elevation
//! with a 40° vertical field) show a horizon and sky along their top edge.

use crate::rng::{mix64, unit_from_bits};

/// Half-extent of the table along x and y (m).
pub const TABLE_HALF: [f64; 2] = [0.6, 0.45];
/// Albedo of the cutting mat (linear RGB in [0, 1]).
pub const MAT_ALBEDO: [f32; 3] = [0.27, 0.36, 0.50];
const LINE_ALBEDO: [f32; 3] = [0.42, 0.50, 0.62];
const WALL: [f32; 3] = [0.56, 0.52, 0.47];
const SKY_LOW: [f32; 3] = [0.93, 0.95, 0.98];
const SKY_HIGH: [f32; 3] = [0.72, 0.83, 0.98];
/// Texel size of the table texture (m): fine enough for the 1 cm grid lines, small enough
/// (4 MB) to stay in cache.
const TEXEL: f64 = 0.001;

/// Smooth value noise on the integer lattice of the plane, in [0, 1).
pub fn value_noise_2d(x: f64, y: f64, seed: u64) -> f64 {
    let (xf, yf) = (x.floor(), y.floor());
    let (tx, ty) = (x - xf, y - yf);
    let (sx, sy) = (tx * tx * (3.0 - 2.0 * tx), ty * ty * (3.0 - 2.0 * ty));
    let h = |i: i64, j: i64| {
        unit_from_bits(mix64(
            seed ^ mix64((i as u64).wrapping_mul(0x9E37) ^ ((j as u64) << 32)),
        ))
    };
    let (i, j) = (xf as i64, yf as i64);
    let a = h(i, j) + sx * (h(i + 1, j) - h(i, j));
    let b = h(i, j + 1) + sx * (h(i + 1, j + 1) - h(i, j + 1));
    a + sy * (b - a)
}

/// Smooth value noise on the integer lattice of space, in [0, 1).
pub fn value_noise_3d(x: f64, y: f64, z: f64, seed: u64) -> f64 {
    let (xf, yf, zf) = (x.floor(), y.floor(), z.floor());
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (sx, sy, sz) = (s(x - xf), s(y - yf), s(z - zf));
    let (i, j, k) = (xf as i64, yf as i64, zf as i64);
    let h = |a: i64, b: i64, c: i64| {
        let key = (a as u64).wrapping_mul(0x9E37_79B1)
            ^ (b as u64).wrapping_mul(0x85EB_CA77)
            ^ (c as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F);
        unit_from_bits(mix64(seed ^ key))
    };
    let lerp = |a: f64, b: f64, t: f64| a + t * (b - a);
    let plane = |c: i64| {
        let a = lerp(h(i, j, c), h(i + 1, j, c), sx);
        let b = lerp(h(i, j + 1, c), h(i + 1, j + 1, c), sx);
        lerp(a, b, sy)
    };
    lerp(plane(k), plane(k + 1), sz)
}

/// The table's albedo texture, sampled once per scene and looked up bilinearly per pixel.
pub struct TableTexture {
    width: usize,
    height: usize,
    /// Per texel, 8 bits each: the weight w of the grid lines' colour against the mat's, and
    /// the grain brightness g mapped from [0.8, 1.1]; the albedo is (mat + w (line − mat)) g.
    texels: Vec<[u8; 2]>,
}

fn line_weight(coord: f64, spacing: f64, half_width: f64) -> f64 {
    let d = (coord / spacing - (coord / spacing).round()).abs() * spacing;
    (1.0 - d / half_width).clamp(0.0, 1.0)
}

impl TableTexture {
    /// The cutting-mat texture over the whole table.
    pub fn new() -> Self {
        let width = (2.0 * TABLE_HALF[0] / TEXEL) as usize + 1;
        let height = (2.0 * TABLE_HALF[1] / TEXEL) as usize + 1;
        let mut texels = vec![[0u8; 2]; width * height];
        texels.iter_mut().enumerate().for_each(|(k, t)| {
            let x = (k % width) as f64 * TEXEL - TABLE_HALF[0];
            let y = (k / width) as f64 * TEXEL - TABLE_HALF[1];
            let fine = line_weight(x, 0.01, 0.00035).max(line_weight(y, 0.01, 0.00035)) * 0.45;
            let coarse = line_weight(x, 0.05, 0.0007).max(line_weight(y, 0.05, 0.0007));
            let w = fine.max(coarse) as f32;
            let grain = 0.88 + 0.16 * value_noise_2d(x / 0.003, y / 0.003, 11) as f32;
            let blotch = 0.92 + 0.12 * value_noise_2d(x / 0.04, y / 0.04, 12) as f32;
            t[0] = (w * 255.0 + 0.5) as u8;
            t[1] = (((grain * blotch - 0.8) / 0.3).clamp(0.0, 1.0) * 255.0 + 0.5) as u8;
        });
        Self {
            width,
            height,
            texels,
        }
    }

    /// Albedo at table point (x, y) (m), or `None` off the table.
    #[inline]
    pub fn albedo(&self, x: f64, y: f64) -> Option<[f32; 3]> {
        if x.abs() > TABLE_HALF[0] || y.abs() > TABLE_HALF[1] {
            return None;
        }
        let fx = ((x + TABLE_HALF[0]) / TEXEL).min((self.width - 2) as f64);
        let fy = ((y + TABLE_HALF[1]) / TEXEL).min((self.height - 2) as f64);
        let (i, j) = (fx as usize, fy as usize);
        let (tx, ty) = ((fx - i as f64) as f32, (fy - j as f64) as f32);
        let at = |i: usize, j: usize| self.texels[j * self.width + i].map(f32::from);
        let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
        let bilinear = |k: usize| {
            let top = a[k] + tx * (b[k] - a[k]);
            let bottom = c[k] + tx * (d[k] - c[k]);
            (top + ty * (bottom - top)) * (1.0 / 255.0)
        };
        let (line, grain) = (bilinear(0), 0.8 + 0.3 * bilinear(1));
        let out: [f32; 3] = std::array::from_fn(|k| {
            (MAT_ALBEDO[k] + line * (LINE_ALBEDO[k] - MAT_ALBEDO[k])) * grain
        });
        Some(out)
    }
}

impl Default for TableTexture {
    fn default() -> Self {
        Self::new()
    }
}

/// Radiance of the room seen along unit world direction `d` that misses the table.
#[inline]
pub fn room_radiance(d: [f64; 3]) -> [f32; 3] {
    let pitch = d[2].clamp(-1.0, 1.0).asin().to_degrees();
    if pitch > -2.0 {
        let t = ((pitch + 2.0) / 30.0).clamp(0.0, 1.0) as f32;
        std::array::from_fn(|c| SKY_LOW[c] + t * (SKY_HIGH[c] - SKY_LOW[c]))
    } else {
        let az = d[1].atan2(d[0]);
        let n = 0.85 + 0.2 * value_noise_2d(az * 12.0, pitch / 3.0, 21) as f32;
        let shade = (0.55 + 0.45 * ((pitch + 90.0) / 88.0)) as f32;
        std::array::from_fn(|c| WALL[c] * n * shade)
    }
}

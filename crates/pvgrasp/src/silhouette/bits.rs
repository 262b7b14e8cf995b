//! A window of a silhouette mask packed one bit a pixel, for the visual hull's "inside?" test.
//!
//! The membrane asks V for every point of every sweep, and each answer reads a pixel of one of
//! the views' windows. As bytes the teddy's 13 windows at 1280×960 are about 7 MB, far beyond a
//! core's L2 cache, and perf put half of the membrane's hull queries on the load of that byte;
//! as bits they are an eighth of it.

use image::{GrayImage, Luma};

/// The object pixels (≥ 128) of a window of a mask: pixel (`u0 + i`, `v0 + row`) is in word
/// `row * words_per_row + i / 64`, at bit [`bit_of`]`(i % 64)`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct MaskBits {
    width: usize,
    height: usize,
    words_per_row: usize,
    words: Vec<u64>,
}

impl MaskBits {
    /// The window of `mask` with first column `u0`, first row `v0`, `w` columns and `h` rows
    /// (px; the window must lie within the mask).
    pub fn of_window(mask: &GrayImage, u0: u32, v0: u32, w: u32, h: u32) -> Self {
        let stride = mask.width() as usize;
        let (u0, v0, w, h) = (u0 as usize, v0 as usize, w as usize, h as usize);
        let words_per_row = w.div_ceil(64);
        let raw = mask.as_raw();
        let mut words = Vec::with_capacity(words_per_row * h);
        for row in v0..v0 + h {
            let start = row * stride + u0;
            words.extend(raw[start..start + w].chunks(64).map(pack));
        }
        Self {
            width: w,
            height: h,
            words_per_row,
            words,
        }
    }

    /// Whether pixel (`i`, `j`) of the window (px from its first column and row) is an object
    /// pixel; `i` < width and `j` < height.
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> bool {
        debug_assert!(i < self.width && j < self.height);
        let word = self.words[j * self.words_per_row + i / 64];
        (word >> bit_of(i % 64)) & 1 == 1
    }

    /// The window as a mask again: 255 on object pixels, 0 elsewhere.
    pub fn to_mask(&self) -> GrayImage {
        GrayImage::from_fn(self.width as u32, self.height as u32, |u, v| {
            Luma([if self.get(u as usize, v as usize) {
                255
            } else {
                0
            }])
        })
    }
}

/// Up to 64 pixels (the rest taken as background) as the bits of a word, pixel `o` in bit
/// [`bit_of`]`(o)`: the top bit of each byte is the test ≥ 128, and the top bits of the k-th
/// eight bytes shifted down by 7 − k fill bit k of every byte, four operations per eight pixels
/// (a word in pixel order costs a multiplication more per eight, 1.5–2× the time).
#[inline]
fn pack(pixels: &[u8]) -> u64 {
    let Ok(full) = <&[u8; 64]>::try_from(pixels) else {
        let mut padded = [0u8; 64];
        padded[..pixels.len()].copy_from_slice(pixels);
        return pack(&padded);
    };
    let mut word = 0;
    for (k, eight) in full.chunks_exact(8).enumerate() {
        let eight = u64::from_le_bytes(eight.try_into().expect("eight bytes"));
        word |= (eight & 0x8080_8080_8080_8080) >> (7 - k);
    }
    word
}

/// The bit of its word that holds pixel `o` (0..64) of the word's 64: byte `o % 8`, bit `o / 8`.
#[inline]
fn bit_of(o: usize) -> usize {
    ((o & 7) << 3) | (o >> 3)
}

#[cfg(test)]
mod tests {
    use super::*;

    proptest::proptest! {
        #[test]
        fn every_bit_is_its_pixel_s_test(
            (w, h) in (1u32..150, 1u32..20),
            corner in (0.0..1.0f64, 0.0..1.0f64),
            size in (0.0..1.0f64, 0.0..1.0f64),
            seed in 0u64..1000,
        ) {
            let mut rng = crate::rng::SplitMix64::new(seed);
            let mask = GrayImage::from_fn(w, h, |_, _| Luma([(rng.next_u64() % 256) as u8]));
            let u0 = ((w - 1) as f64 * corner.0) as u32;
            let v0 = ((h - 1) as f64 * corner.1) as u32;
            let cw = 1 + ((w - u0 - 1) as f64 * size.0) as u32;
            let ch = 1 + ((h - v0 - 1) as f64 * size.1) as u32;
            let bits = MaskBits::of_window(&mask, u0, v0, cw, ch);
            let back = bits.to_mask();
            for j in 0..ch {
                for i in 0..cw {
                    let object = mask.get_pixel(u0 + i, v0 + j).0[0] >= 128;
                    proptest::prop_assert_eq!(bits.get(i as usize, j as usize), object);
                    proptest::prop_assert_eq!(back.get_pixel(i, j).0[0] == 255, object);
                }
            }
        }
    }
}

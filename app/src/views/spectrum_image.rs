//! The 2D periodogram as an image: log-scaled power on the integer frequencies of the disk
//! |k| ≤ kmax, kx to the right and ky **up** (row 0 is the largest ky), DC in the centre.
//!
//! Power P (white noise = 1) maps to a dark-blue → yellow ramp over log10 P ∈
//! [[`LOG_MIN`], [`LOG_MAX`]]; frequencies outside the disk (and DC) are black. Larger
//! periodograms are max-pooled into blocks so the side stays ≤ [`MAX_SIDE`] pixels (a peak
//! never disappears by pooling).

use egui::{Color32, ColorImage};
use trihex::spectrum::Periodogram;

/// Largest image side, in pixels.
pub const MAX_SIDE: usize = 512;

/// log10 of the power drawn darkest (10⁻³ of white noise).
pub const LOG_MIN: f64 = -3.0;

/// log10 of the power drawn brightest (30× white noise).
pub const LOG_MAX: f64 = 1.5;

/// The image of `p` and the number of integer frequencies per pixel (≥ 1).
pub fn periodogram_image(p: &Periodogram) -> (ColorImage, usize) {
    let side = p.side();
    let block = side.div_ceil(MAX_SIDE).max(1);
    let out = side.div_ceil(block);
    let k = p.kmax as i64;
    let mut pixels = vec![Color32::BLACK; out * out];
    for row in 0..out {
        for col in 0..out {
            let mut best = f64::NAN;
            for dy in 0..block {
                for dx in 0..block {
                    let (i, j) = (col * block + dx, row * block + dy);
                    if i >= side || j >= side {
                        continue;
                    }
                    // Row j counts down from ky = +kmax.
                    let (kx, ky) = (i as i64 - k, k - j as i64);
                    if let Some(v) = p.get(kx, ky) {
                        best = if best.is_nan() { v } else { best.max(v) };
                    }
                }
            }
            if best.is_finite() {
                pixels[row * out + col] = ramp(best);
            }
        }
    }
    (ColorImage::new([out, out], pixels), block)
}

/// The colour of power `v` (module docs).
fn ramp(v: f64) -> Color32 {
    let t = if v > 0.0 { ((v.log10() - LOG_MIN) / (LOG_MAX - LOG_MIN)).clamp(0.0, 1.0) } else { 0.0 };
    let t = t as f32;
    egui::ecolor::Hsva::new(0.66 - 0.5 * t, 0.85, 0.15 + 0.85 * t, 1.0).into()
}

#[cfg(test)]
mod tests {
    use super::*;
    use trihex::spectrum::{Method, periodogram};

    #[test]
    fn image_is_square_pooled_and_dark_at_dc() {
        let points: Vec<trihex::DVec2> = (0..64)
            .map(|i| trihex::DVec2::new((i % 8) as f64 / 8.0 + 0.01, (i / 8) as f64 / 8.0 + 0.02))
            .collect();
        let p = periodogram(&[&points], 20, Method::Exact);
        let (image, block) = periodogram_image(&p);
        assert_eq!((image.size, block), ([41, 41], 1));
        // DC (centre) is not evaluated: black. The 8×8 grid has P = N = 64 at k = (8, 0): bright.
        assert_eq!(image.pixels[20 * 41 + 20], Color32::BLACK);
        assert_eq!(image.pixels[20 * 41 + 28], ramp(64.0));
        let big = periodogram(&[&points], 600, Method::Fast);
        let (image, block) = periodogram_image(&big);
        assert!(block == 3 && image.size[0] <= MAX_SIDE, "{:?} {block}", image.size);
    }
}

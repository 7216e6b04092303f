//! The density mapping: from an image's luminance Y ∈ [0, 1] to a density ∈ [0, 1].
//!
//! Applied per pixel, in this order (every step clamps to [0, 1]):
//!
//! 1. **levels**: y₁ = (Y − black) / (white − black);
//! 2. **contrast and brightness**: y₂ = (y₁ − ½)·contrast + ½ + brightness;
//! 3. **tone**: t = 1 − y₂ (darker is denser), or t = y₂ with `invert`;
//! 4. **gamma**: density = t^gamma.
//!
//! An optional Gaussian blur of the luminance (σ in pixels) is applied before step 1 by the
//! image loader ([`super::ImageDensity`]). The identity mapping ([`DensityMapping::default`])
//! gives density = 1 − Y.

use serde::{Deserialize, Serialize};

/// How luminance Y is computed from the stored RGB values.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Luminance {
    /// Rec. 709 weights on the sRGB-encoded values: perceptual lightness as stored, what a
    /// viewer sees as "grey level" (the default, and what [`super::load_darkness`] uses).
    #[default]
    Srgb,
    /// Rec. 709 weights on linear-light values (sRGB decoded), then kept linear: physical
    /// reflectance, so mid-grey (sRGB 128) maps to Y ≈ 0.22 and gets more dots.
    Linear,
}

impl Luminance {
    /// Y ∈ [0, 1] of an RGB triple with components in [0, 1] (sRGB-encoded).
    pub fn of_rgb(self, r: f64, g: f64, b: f64) -> f64 {
        match self {
            Luminance::Srgb => 0.2126 * r + 0.7152 * g + 0.0722 * b,
            Luminance::Linear => {
                0.2126 * srgb_to_linear(r) + 0.7152 * srgb_to_linear(g) + 0.0722 * srgb_to_linear(b)
            }
        }
    }
}

/// The sRGB transfer function inverted (IEC 61966-2-1): encoded [0, 1] → linear [0, 1].
pub fn srgb_to_linear(c: f64) -> f64 {
    if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }
}

/// A mapping parameter out of its range (the message names it and the range).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("density mapping: {name} = {value} is out of range ({range})")]
pub struct MappingError {
    /// The parameter.
    pub name: &'static str,
    /// Its value.
    pub value: f64,
    /// The accepted range, in words.
    pub range: &'static str,
}

/// The user's density mapping (see the [module docs](self) for the formula).
///
/// Invariants (checked by [`DensityMapping::validate`]): every field finite;
/// 0 ≤ black < white ≤ 1; contrast ∈ [0, 100]; brightness ∈ [−1, 1]; gamma ∈ (0, 100];
/// blur σ ∈ [0, 1000] pixels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DensityMapping {
    /// Luminance at or below which a pixel counts as black.
    pub black: f64,
    /// Luminance at or above which a pixel counts as white.
    pub white: f64,
    /// Added after contrast (−1..1; positive: lighter, fewer dots).
    pub brightness: f64,
    /// Slope around mid-grey (1: unchanged; 0: flat grey).
    pub contrast: f64,
    /// Exponent on the tone (1: linear; > 1: fewer dots in light areas).
    pub gamma: f64,
    /// Brighter is denser (for white-on-black output).
    pub invert: bool,
    /// Gaussian blur of the luminance before mapping, σ in image pixels (0: none).
    pub blur_px: f64,
    /// How luminance is computed.
    pub luminance: Luminance,
}

impl Default for DensityMapping {
    /// The identity: density = 1 − Y (sRGB luma), no blur.
    fn default() -> Self {
        DensityMapping {
            black: 0.0,
            white: 1.0,
            brightness: 0.0,
            contrast: 1.0,
            gamma: 1.0,
            invert: false,
            blur_px: 0.0,
            luminance: Luminance::Srgb,
        }
    }
}

impl DensityMapping {
    /// Checks the invariants, naming the first parameter out of range.
    pub fn validate(&self) -> Result<(), MappingError> {
        let check = |name, value: f64, ok: bool, range| {
            if value.is_finite() && ok { Ok(()) } else { Err(MappingError { name, value, range }) }
        };
        check("black", self.black, (0.0..1.0).contains(&self.black), "0 ≤ black < white ≤ 1")?;
        check("white", self.white, self.white > self.black && self.white <= 1.0, "0 ≤ black < white ≤ 1")?;
        check("brightness", self.brightness, (-1.0..=1.0).contains(&self.brightness), "−1 to 1")?;
        check("contrast", self.contrast, (0.0..=100.0).contains(&self.contrast), "0 to 100")?;
        check("gamma", self.gamma, self.gamma > 0.0 && self.gamma <= 100.0, "greater than 0, at most 100")?;
        check("blur", self.blur_px, (0.0..=1000.0).contains(&self.blur_px), "0 to 1000 pixels")?;
        Ok(())
    }

    /// The density ∈ [0, 1] of a pixel of luminance `y` (NaN is treated as white: no density).
    pub fn map(&self, y: f64) -> f64 {
        if y.is_nan() {
            return 0.0;
        }
        let y1 = ((y - self.black) / (self.white - self.black)).clamp(0.0, 1.0);
        let y2 = ((y1 - 0.5) * self.contrast + 0.5 + self.brightness).clamp(0.0, 1.0);
        let t = if self.invert { y2 } else { 1.0 - y2 };
        if self.gamma == 1.0 { t } else { t.powf(self.gamma) }
    }

    /// The transfer curve sampled at `n` ≥ 2 evenly spaced luminances 0..=1 (for plots).
    pub fn curve(&self, n: usize) -> Vec<(f64, f64)> {
        let n = n.max(2);
        (0..n)
            .map(|i| {
                let y = i as f64 / (n - 1) as f64;
                (y, self.map(y))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn identity_is_darkness_and_invert_is_brightness() {
        let m = DensityMapping::default();
        m.validate().unwrap();
        for y in [0.0, 0.25, 0.5, 1.0] {
            assert_eq!(m.map(y), 1.0 - y);
            assert_eq!(DensityMapping { invert: true, ..m }.map(y), y);
        }
        assert_eq!(m.map(f64::NAN), 0.0);
        assert_eq!(m.map(-3.0), 1.0);
        assert_eq!(m.map(7.0), 0.0);
    }

    #[test]
    fn levels_contrast_brightness_gamma() {
        let levels = DensityMapping { black: 0.2, white: 0.6, ..Default::default() };
        assert_eq!(levels.map(0.1), 1.0);
        assert!((levels.map(0.4) - 0.5).abs() < 1e-12);
        assert_eq!(levels.map(0.7), 0.0);
        let flat = DensityMapping { contrast: 0.0, ..Default::default() };
        assert_eq!(flat.map(0.0), 0.5);
        assert_eq!(flat.map(1.0), 0.5);
        let bright = DensityMapping { brightness: 0.25, ..Default::default() };
        assert!((bright.map(0.5) - 0.25).abs() < 1e-12);
        let gamma = DensityMapping { gamma: 2.0, ..Default::default() };
        assert!((gamma.map(0.5) - 0.25).abs() < 1e-12);
        // Monotone: darker never gets fewer dots.
        let c =
            DensityMapping { contrast: 1.7, gamma: 0.6, brightness: -0.1, ..Default::default() }.curve(101);
        assert!(c.windows(2).all(|w| w[1].1 <= w[0].1));
    }

    #[test]
    fn bad_parameters_are_named() {
        let bad = [
            DensityMapping { gamma: 0.0, ..Default::default() },
            DensityMapping { gamma: f64::NAN, ..Default::default() },
            DensityMapping { black: 0.5, white: 0.5, ..Default::default() },
            DensityMapping { contrast: -1.0, ..Default::default() },
            DensityMapping { brightness: 2.0, ..Default::default() },
            DensityMapping { blur_px: f64::INFINITY, ..Default::default() },
        ];
        let names: Vec<&str> = bad.iter().map(|m| m.validate().unwrap_err().name).collect();
        assert_eq!(names, ["gamma", "gamma", "white", "contrast", "brightness", "blur"]);
    }

    #[test]
    fn linear_luminance_decodes_srgb() {
        assert_eq!(Luminance::Linear.of_rgb(1.0, 1.0, 1.0), 1.0);
        assert_eq!(Luminance::Linear.of_rgb(0.0, 0.0, 0.0), 0.0);
        let grey = 128.0 / 255.0;
        assert!((Luminance::Linear.of_rgb(grey, grey, grey) - 0.2158).abs() < 1e-3);
        assert!((Luminance::Srgb.of_rgb(grey, grey, grey) - grey).abs() < 1e-12);
    }
}

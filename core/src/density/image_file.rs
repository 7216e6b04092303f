//! Reading images as densities.

use std::path::Path;

use super::{DensityError, DensityGrid};

/// Limits applied when decoding untrusted images.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ImageLimits {
    /// Largest accepted width or height in pixels.
    pub max_side: u32,
    /// Largest decoder allocation in bytes.
    pub max_alloc: u64,
}

impl Default for ImageLimits {
    /// 32768 pixels a side and 4 GiB of decoder memory.
    fn default() -> Self {
        Self { max_side: 32_768, max_alloc: 4 << 30 }
    }
}

/// Loads an image file (any format the `image` crate decodes, 8 or 16 bit, grey/RGB, with or
/// without alpha) as a density in [0, 1] per pixel.
///
/// The density is the *darkness* 1 − Y, where Y ∈ [0, 1] is the image's luma (Rec. 709 weights
/// on the sRGB-encoded values, i.e. perceptual brightness as stored). Transparent pixels are
/// composited over white first, so they carry no density. With `invert`, density is Y instead.
pub fn load_darkness(path: &Path, invert: bool, limits: ImageLimits) -> Result<DensityGrid, DensityError> {
    let (w, h, y) = super::load_luminance(path, super::Luminance::Srgb, limits)?;
    let values = y.iter().map(|&y| if invert { f64::from(y) } else { 1.0 - f64::from(y) }).collect();
    DensityGrid::new(w, h, values)
}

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
    let err = |message: String| DensityError::Image { path: path.display().to_string(), message };
    let mut reader = image::ImageReader::open(path)
        .map_err(|e| err(format!("cannot open image: {e}")))?
        .with_guessed_format()
        .map_err(|e| err(format!("cannot read image: {e}")))?;
    let mut lim = image::Limits::default();
    lim.max_image_width = Some(limits.max_side);
    lim.max_image_height = Some(limits.max_side);
    lim.max_alloc = Some(limits.max_alloc);
    reader.limits(lim);
    let img = reader.decode().map_err(|e| err(format!("cannot decode image: {e}")))?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w == 0 || h == 0 {
        return Err(err(format!("image has no pixels ({w}×{h})")));
    }
    let rgba = img.into_rgba16();
    let values = rgba
        .pixels()
        .map(|px| {
            let [r, g, b, a] = px.0.map(|c| c as f64 / 65535.0);
            let luma = 0.2126 * r + 0.7152 * g + 0.0722 * b;
            let y = a * luma + (1.0 - a);
            let y = y.clamp(0.0, 1.0);
            if invert { y } else { 1.0 - y }
        })
        .collect();
    DensityGrid::new(w, h, values)
}

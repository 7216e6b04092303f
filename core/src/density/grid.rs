//! A density sampled on a pixel grid.

use crate::DVec2;
use crate::points::Domain;

/// Errors of density construction.
#[derive(Debug, thiserror::Error)]
pub enum DensityError {
    /// The grid has no pixels.
    #[error("density grid is empty ({width}×{height})")]
    Empty {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// A side of 2³² pixels or more (pixels are addressed through u32).
    #[error("density grid {width}×{height} is too large: each side must be under 2^32 pixels")]
    TooLarge {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
    },
    /// The value array does not match the dimensions.
    #[error("density grid has {got} values, expected {width}×{height}")]
    SizeMismatch {
        /// Width in pixels.
        width: usize,
        /// Height in pixels.
        height: usize,
        /// Number of values given.
        got: usize,
    },
    /// A value is negative, NaN or infinite.
    #[error("density value {value} at pixel ({col}, {row}) is not a finite non-negative number")]
    BadValue {
        /// Column of the pixel.
        col: usize,
        /// Row of the pixel (0 = top).
        row: usize,
        /// The offending value.
        value: f64,
    },
    /// The image file could not be read or decoded.
    #[error("{path}: {message}")]
    Image {
        /// The file.
        path: String,
        /// What went wrong.
        message: String,
    },
}

/// Checks a row-major W×H grid of densities: at least one pixel, W·H values, each finite
/// and ≥ 0 (the error names the first offending pixel).
pub(crate) fn check_grid<T: Copy + Into<f64>>(
    width: usize,
    height: usize,
    values: &[T],
) -> Result<(), DensityError> {
    if width == 0 || height == 0 {
        return Err(DensityError::Empty { width, height });
    }
    if u32::try_from(width.max(height)).is_err() {
        return Err(DensityError::TooLarge { width, height });
    }
    if values.len() != width.saturating_mul(height) {
        return Err(DensityError::SizeMismatch { width, height, got: values.len() });
    }
    match values.iter().map(|&v| v.into()).position(|v: f64| !(v.is_finite() && v >= 0.0)) {
        Some(i) => Err(DensityError::BadValue { col: i % width, row: i / width, value: values[i].into() }),
        None => Ok(()),
    }
}

/// A non-negative density on a W×H pixel grid (piecewise constant per pixel).
///
/// Invariants: `width, height ≥ 1`; `values.len() == width·height`; every value finite and ≥ 0;
/// row-major with row 0 the **top** image row (see the module doc for the domain mapping).
#[derive(Clone, Debug, PartialEq)]
pub struct DensityGrid {
    width: usize,
    height: usize,
    values: Vec<f64>,
}

impl DensityGrid {
    /// Builds a grid, validating dimensions and values.
    pub fn new(width: usize, height: usize, values: Vec<f64>) -> Result<Self, DensityError> {
        check_grid(width, height, &values)?;
        Ok(Self { width, height, values })
    }

    /// A grid whose value at each pixel is `f` evaluated at the pixel centre (domain units).
    pub fn from_fn(width: usize, height: usize, f: impl Fn(DVec2) -> f64) -> Result<Self, DensityError> {
        let domain = Domain::for_image(width, height);
        let mut values = Vec::with_capacity(width * height);
        for row in 0..height {
            for col in 0..width {
                values.push(f(domain.pixel_center(col, row, width, height)));
            }
        }
        Self::new(width, height, values)
    }

    /// Width in pixels.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Row-major values, row 0 at the top.
    pub fn values(&self) -> &[f64] {
        &self.values
    }

    /// Value of pixel (col, row), row 0 at the top.
    pub fn value(&self, col: usize, row: usize) -> f64 {
        self.values[row * self.width + col]
    }

    /// The domain this grid covers.
    pub fn domain(&self) -> Domain {
        Domain::for_image(self.width, self.height)
    }

    /// Sum of all pixel values times the pixel area (∫ρ over the domain, in domain units²).
    pub fn integral(&self) -> f64 {
        let m = self.width.max(self.height) as f64;
        self.values.iter().sum::<f64>() / (m * m)
    }

    /// The pixel (col, row) containing point `p`, or `None` outside the domain.
    pub fn pixel_of(&self, p: DVec2) -> Option<(usize, usize)> {
        let m = self.width.max(self.height) as f64;
        let col = (p.x * m).floor();
        let row_up = (p.y * m).floor();
        if !(col >= 0.0 && row_up >= 0.0 && col < self.width as f64 && row_up < self.height as f64) {
            return None;
        }
        Some((col as usize, self.height - 1 - row_up as usize))
    }
}

//! Density reproduction metrics (METRICS.md §4).
//!
//! How well a point set reproduces a target density ρ ≥ 0 given as a [`DensityGrid`]:
//! - [`cell_error`]: the cell count error relL2 on a B×B grid of cells, its ratio to the i.i.d.
//!   floor, and per-cell z-scores;
//! - [`blur_score`] / [`blur_curve`]: PSNR and SSIM between the blurred sample image and the
//!   blurred target, for a Gaussian σ in units of the mean point spacing;
//! - [`local_spacing`]: nearest-neighbour distances over the local d_max (doubled dots).
//!
//! Conventions shared by every function here:
//! - Points are in the domain units of the density's [`Domain`](crate::points::Domain): a W×H
//!   image covers [0, W/M) × [0, H/M), M = max(W, H), x right, **y up** (image row 0 is the top
//!   edge). A point outside that half-open rectangle (or NaN) is an error, not clipped.
//! - The density is piecewise constant per pixel; its scale is irrelevant (every metric compares
//!   *fractions* of ∫ρ with fractions of the samples, i.e. ρ is normalised so that ∫ρ = N).
//! - Cells are indexed `(ix, iy)` with `iy` counting **up** from y = 0, stored row-major as
//!   `iy * cells_x + ix` (unlike images, whose row 0 is the top).
//!
//! [`DensityGrid`]: crate::density::DensityGrid

mod blur;
mod cells;
mod spacing;

pub use blur::{
    BlurScore, SSIM_RADIUS_PX, SSIM_SIGMA_PX, blur_curve, blur_score, gaussian_blur, mean_spacing, psnr,
    splat_counts, ssim,
};
pub(crate) use cells::{Axis, typical_cell_grid};
pub use cells::{
    CellError, CellOptions, cell_error, cell_error_with, cell_grid_for_side, cell_masses, z_cell_grid,
};
pub use spacing::{LocalSpacing, local_spacing};

use crate::DVec2;
use crate::density::DensityGrid;

/// Errors of the density metrics: bad inputs, each carrying the offending value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum MetricsError {
    /// The point set is empty.
    #[error("the point set is empty; a density metric needs at least one point")]
    NoPoints,
    /// The density integrates to zero, so it has no shape to compare with.
    #[error("the density is zero everywhere; it has no shape to compare the points with")]
    ZeroDensity,
    /// A point lies outside the density's domain [0, width) × [0, height) (or is NaN).
    #[error(
        "point {index} at ({x}, {y}) lies outside the density's domain [0, {width}) × [0, {height}) \
         (domain units, y up)"
    )]
    OutsideDomain {
        /// Index of the first offending point in the input slice.
        index: usize,
        /// Its x coordinate, in domain units.
        x: f64,
        /// Its y coordinate, in domain units.
        y: f64,
        /// Domain width, in domain units.
        width: f64,
        /// Domain height, in domain units.
        height: f64,
    },
    /// A parameter is out of its documented range.
    #[error("parameter `{name}` = {value} is out of range: {expected}")]
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value (as f64).
        value: f64,
        /// What is accepted.
        expected: &'static str,
    },
}

/// Checks that there are points, that they all lie in the density's domain, and that the density
/// has mass. Shared by every metric so they fail the same way on the same input.
fn validate(points: &[DVec2], density: &DensityGrid) -> Result<(), MetricsError> {
    if points.is_empty() {
        return Err(MetricsError::NoPoints);
    }
    let domain = density.domain();
    if let Some(index) = points.iter().position(|p| !domain.contains(*p)) {
        let p = points[index];
        return Err(MetricsError::OutsideDomain {
            index,
            x: p.x,
            y: p.y,
            width: domain.width,
            height: domain.height,
        });
    }
    // Values are finite and ≥ 0, so the integral is never NaN; `<= 0` also catches underflow.
    if density.integral() <= 0.0 {
        return Err(MetricsError::ZeroDensity);
    }
    Ok(())
}

/// Procedural and image densities shared by the tests of `metrics` and `baseline`.
#[cfg(test)]
pub(crate) mod fixtures {
    use std::path::Path;

    use crate::DVec2;
    use crate::density::{DensityGrid, ImageLimits, load_darkness};

    /// The mixed test image of METRICS.md §4 (our version): a linear ramp in x (0.2 → 1.0), a
    /// Gaussian blob (σ = 0.1, peak +2) at (0.3, 0.65) and a hard-edged disc (r = 0.18, +1.5) at
    /// (0.7, 0.3), in unit-square coordinates (y up). Positive everywhere; the disc edge is a
    /// steep gradient. A non-square size crops it to the image's domain.
    pub fn mixed(width: usize, height: usize) -> DensityGrid {
        DensityGrid::from_fn(width, height, |p| {
            let ramp = 0.2 + 0.8 * p.x;
            let blob = 2.0 * (-(p - DVec2::new(0.3, 0.65)).length_squared() / (2.0 * 0.1 * 0.1)).exp();
            let disc = if (p - DVec2::new(0.7, 0.3)).length() < 0.18 { 1.5 } else { 0.0 };
            ramp + blob + disc
        })
        .unwrap()
    }

    /// A density growing with y (ρ = 0.05 + y², y up): heavy at the **top** of the image.
    pub fn top_heavy(width: usize, height: usize) -> DensityGrid {
        DensityGrid::from_fn(width, height, |p| 0.05 + p.y * p.y).unwrap()
    }

    /// The constant density 1.
    pub fn constant(width: usize, height: usize) -> DensityGrid {
        DensityGrid::from_fn(width, height, |_| 1.0).unwrap()
    }

    /// `shared/images/camera.png` (512×512 grey) as darkness, the one real image of the tests.
    pub fn camera() -> DensityGrid {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/images/camera.png");
        load_darkness(&path, false, ImageLimits::default()).unwrap()
    }
}

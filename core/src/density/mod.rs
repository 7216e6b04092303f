//! Density fields: non-negative functions on a rectangular domain, sampled from images.
//!
//! The domain convention is the one of [`crate::points::Domain`]: a W×H image covers
//! [0, W/M) × [0, H/M) with M = max(W, H), x to the right and **y up** (image row 0 is the top
//! edge). Pixel (col, row) covers x ∈ [col/M, (col+1)/M), y ∈ [(H−1−row)/M, (H−row)/M).

//!
//! - [`Density`] ([`field`]): what samplers query — values at points, conservative maxima and
//!   means over rectangles, the integral.
//! - [`DensityMapping`] ([`mapping`]): luminance → density (levels, contrast, brightness,
//!   gamma, invert, blur; sRGB or linear luminance).
//! - [`ImageDensity`] ([`image_density`]): a mapped image with its [`MipPyramid`] ([`mip`]).
//! - [`Procedural`] ([`procedural`]): constant, ramp, Gaussian, Julia set.
//! - [`DensityGrid`] and [`load_darkness`]: the f64 grids the metrics compare against.

pub mod field;
mod grid;
pub mod image_density;
mod image_file;
pub mod mapping;
pub mod mip;
pub mod procedural;

pub use field::{Density, Rect};
pub use grid::{DensityError, DensityGrid};
pub use image_density::{ImageDensity, load_luminance, load_luminance_bytes};
pub use image_file::{ImageLimits, load_darkness};
pub use mapping::{DensityMapping, Luminance, MappingError};
pub use mip::MipPyramid;
pub use procedural::{Procedural, ProceduralError};

//! Density fields: non-negative functions on a rectangular domain, sampled from images.
//!
//! The domain convention is the one of [`crate::points::Domain`]: a W×H image covers
//! [0, W/M) × [0, H/M) with M = max(W, H), x to the right and **y up** (image row 0 is the top
//! edge). Pixel (col, row) covers x ∈ [col/M, (col+1)/M), y ∈ [(H−1−row)/M, (H−row)/M).

mod grid;
mod image_file;

pub use grid::{DensityError, DensityGrid};
pub use image_file::{ImageLimits, load_darkness};

//! # trihex
//!
//! Fast tile-based adaptive blue-noise sampling with user-specified Fourier spectra, after
//! Wachtel et al., *Fast Tile-Based Adaptive Sampling with User-Specified Fourier Spectra*
//! (SIGGRAPH 2014).
//!
//! Modules, one concept each:
//! - [`points`]: point sets and the point-file formats (CSV, binary), with the domain convention.
//! - [`density`]: density fields sampled from images.
//! - [`spectrum`]: Fourier analysis of point sets (periodogram, radial power, anisotropy,
//!   scalars, peak amplitude, pair correlation, spacing statistics).
//! - [`metrics`]: how well a point set reproduces a density (cell error, z-scores, PSNR/SSIM).
//! - [`baseline`]: reference samplers (white noise, jitter, dart throwing, lattices) used as
//!   baselines and in tests.

pub mod baseline;
pub mod density;
pub mod metrics;
pub mod points;
pub mod spectrum;

/// A 2D point or vector in f64 domain units (the unit of the domain it lives in).
pub use glam::DVec2;

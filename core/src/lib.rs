//! # trihex
//!
//! Fast tile-based adaptive blue-noise sampling with user-specified Fourier spectra, after
//! Wachtel et al., *Fast Tile-Based Adaptive Sampling with User-Specified Fourier Spectra*
//! (SIGGRAPH 2014).
//!
//! Modules, one concept each:
//! - [`atomic_write`]: files written to a temporary name and renamed.
//! - [`points`]: point sets and the point-file formats (CSV, binary), with the domain convention.
//! - [`density`]: densities for sampling and measurement: the [`density::Density`] trait,
//!   image densities with a user mapping and a max/sum pyramid, procedural densities.
//! - [`export`]: stipples on a page: SVG for print and pen plotters (with plotter ordering),
//!   PNG renderings and CSV, on one page geometry.
//! - [`seed`]: seed mixing (SplitMix64) for reproducible derived seeds.
//! - [`spectrum`]: Fourier analysis of point sets (periodogram, radial power, anisotropy,
//!   scalars, peak amplitude, pair correlation, spacing statistics).
//! - [`metrics`]: how well a point set reproduces a density (cell error, z-scores, PSNR/SSIM).
//! - [`lattice`]: integer topology of the hexagonal hierarchy (cells as Eisenstein integers,
//!   subdivision α = n + (n−1)ω, parents, children, classes, level-0 positions).
//! - [`tiling`]: tiles on the lattice: border shuffling (irregular hextiles), polyhex
//!   subdivision rules and ranks, collared ids and structural indices, the shipped rule
//!   libraries, and traversal with uniform centroid sampling.
//! - [`sampling`]: the runtime sampler (uniform and adaptive densities, rank thresholds,
//!   culling, offset tables).
//! - [`baseline`]: reference samplers (white noise, jitter, dart throwing, lattices) used as
//!   baselines and in tests.
//! - [`optimize`]: point-set optimizers on the unit torus (Gaussian blue noise, Lloyd) and the
//!   periodic neighbour grid they share.

pub mod atomic_write;
pub mod baseline;
pub mod density;
pub mod export;
pub mod lattice;
pub mod lut;
pub mod metrics;
pub mod optimize;
pub mod points;
pub mod sampling;
pub mod seed;
pub mod spectrum;
pub mod tiling;
pub mod torus;

/// A 2D point or vector in f64 domain units (the unit of the domain it lives in).
pub use glam::DVec2;

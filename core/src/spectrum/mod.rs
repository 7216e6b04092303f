//! Fourier analysis of 2D point sets (METRICS.md §1–2).
//!
//! Conventions, shared by every function here:
//! - Points live on the unit torus [0, 1)²; callers rescale windows to it first.
//! - Frequencies are integer vectors k ∈ Z² (cycles per unit length). Reported frequency
//!   positions are in units of √N (the UTK convention, `f / √N`).
//! - The periodogram is P(k) = |Σ_j exp(−2πi k·x_j)|² / N, so white noise has E[P] = 1 and
//!   P(0) = N. Several realizations are averaged (Bartlett).

mod distances;
mod nufft;
mod pcf;
mod peak;
mod periodogram;
mod radial;
mod scalars;

pub use peak::{PeakAmplitude, max_peak_amplitude};
pub use periodogram::{Method, Periodogram, periodogram, periodogram_naive};

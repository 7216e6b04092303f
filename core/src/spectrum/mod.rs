//! Fourier analysis of 2D point sets (METRICS.md §1–2).
//!
//! Conventions, shared by every function here:
//! - Points live on the unit torus [0, 1)²; callers rescale windows to it first.
//! - Frequencies are integer vectors k ∈ Z² (cycles per unit length). Reported frequency
//!   positions are in units of √N (the UTK convention, `f / √N`).
//! - The periodogram is P(k) = |Σ_j exp(−2πi k·x_j)|² / N, so white noise has E(P) = 1 and
//!   P(0) = N. Several realizations are averaged (Bartlett).

mod curve_file;
mod distances;
pub(crate) mod nufft;
mod pcf;
mod peak;
mod periodogram;
mod radial;
mod scalars;

pub use curve_file::{CURVE_HEADER, CurveFileError, RadialCurve, read_curve_csv, write_curve_csv};
pub use distances::{
    Spacing, d_max, nearest_neighbor_distances, nearest_rank_quantile, planar_nearest_neighbor_distances,
    spacing,
};
pub use pcf::{PairCorrelation, PcfError, pair_correlation};
pub use peak::{AmplitudeMap, PeakAmplitude, max_peak_amplitude, peaks_above};
pub use peak::{max_peak_amplitude_naive, max_peak_amplitude_with};
pub use periodogram::AUTO_EXACT_MAX_WORK;
pub(crate) use periodogram::{C64, half_index};
pub use periodogram::{Method, Periodogram, periodogram, periodogram_naive, weighted_periodogram};
pub use radial::{ANNULUS_WIDTH, RadialSpectrum, annulus_of, radial_spectrum};
pub use scalars::{
    ANISOTROPY_BAND, NU_EFF_HIGH, NU_EFF_LOW, OMEGA_ONSET_POWER, OMEGA_WINDOW, P_LOW_F_HI, PEAK_K_LO,
    SpectrumOptions, SpectrumReport, SpectrumSummary, analyze, anisotropy_stats, band_power,
    effective_nyquist, low_frequency_power, low_frequency_power_disk, oscillation, radial_peak,
};

#[cfg(test)]
mod reference_tests;

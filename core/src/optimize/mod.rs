//! Point-set optimizers on the unit torus [0, 1)² (ALGORITHM.md §6), used to bake offset
//! tables: Gaussian blue noise and Lloyd relaxation, with the neighbour grid they share.
//!
//! Conventions: points are in unit-torus units and every optimizer returns points in [0, 1)²
//! (inputs are taken modulo 1); results are pure functions of the input and the parameters,
//! independent of the rayon thread count.

mod error;
pub mod gbn;
pub mod lloyd;
pub mod torus_grid;

pub use error::OptimizeError;
pub use gbn::{GbnParams, gbn, gbn_energy, gbn_forces, gbn_points};
pub use lloyd::{LloydParams, LloydReport, cvt_energy, lloyd, lloyd_with_report};
pub use torus_grid::TorusGrid;

// Spectrum targets and PCF matching (Heck, Schlömer, Deussen 2013).
pub mod hankel;
pub mod pcf_match;
pub mod target;

pub use hankel::{bessel_j0, checked_target_pair_correlation, target_pair_correlation};
pub use pcf_match::{
    PairForces, PcfMatchError, PcfParams, PcfReport, match_spectrum, match_spectrum_with_report,
};
pub use target::{Target, TargetError, step_bound};

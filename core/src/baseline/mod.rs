//! Reference samplers used as baselines and in tests.

mod density;
mod uniform;

pub use uniform::{
    DART_FAILURES_PER_POINT, DART_MIN_FAILURES, DartThrowing, MAX_LATTICE_POINTS, UniformError,
    dart_throwing, hexagonal_lattice, hexagonal_lattice_dims, jittered, regular_grid, rotated_square_lattice,
    white_noise,
};

pub use density::{BIAS_GAMMA, DensitySampleError, density_biased, density_iid, density_jittered};

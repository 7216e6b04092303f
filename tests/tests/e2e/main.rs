//! End-to-end tests of the `trihex` command line (one integration-test binary).

mod bake_cli;
mod baseline_cli;
mod bench_cli;
mod density_error_cli;
mod golden_cli;
mod lut_sweep;
mod lut_targets;
mod optimize_cli;
mod quality_cli;
mod resources;
mod sample_cli;
mod spectrum_cli;
mod stats_cli;
mod stipple_cli;
mod tiles_cli;

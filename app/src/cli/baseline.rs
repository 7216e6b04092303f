//! `trihex baseline`: reference point sets (white noise, jitter, dart throwing, lattices), on the
//! unit square or following an image's density.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::ValueEnum;
use trihex::DVec2;
use trihex::baseline;
use trihex::density::{ImageLimits, load_darkness};

use super::output::{check_point_count, write_xy};

/// The reference sets.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum Kind {
    /// Uniform random points (with --density: i.i.d. samples of the density).
    White,
    /// One random point per cell of a √N×√N grid (with --density: stratified jitter).
    Jitter,
    /// Dart throwing on the torus with relative radius --rho.
    Dart,
    /// A hexagonal lattice, periodic on the unit torus.
    Hex,
    /// A regular √N×√N grid.
    Grid,
}

/// Arguments of `trihex baseline`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Which reference set.
    #[arg(value_enum)]
    kind: Kind,
    /// Number of points (rounded to a square or lattice count where the set needs it).
    #[arg(short = 'n', long = "count", value_name = "N", value_parser = super::count_arg::parse_count)]
    count: usize,
    /// Seed of the random generator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Relative radius ρ of dart throwing (conflict radius ρ·d_max, d_max = √(2/(√3·N))).
    #[arg(long, default_value_t = 0.75)]
    rho: f64,
    /// Sample the darkness of this image instead of the unit square (white and jitter only).
    #[arg(long, value_name = "IMAGE")]
    density: Option<PathBuf>,
    /// With --density: sample brightness instead of darkness.
    #[arg(long, requires = "density")]
    invert: bool,
    /// Output point file: CSV, or the binary format when the name ends in `.thp`.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    output: PathBuf,
}

/// Runs `trihex baseline`.
pub fn run(args: &Args) -> Result<()> {
    check_point_count("-n", args.count)?;
    let side = (args.count as f64).sqrt().round().max(1.0) as usize;
    let points: Vec<DVec2> = match (&args.density, args.kind) {
        (None, Kind::White) => baseline::white_noise(args.count, args.seed),
        (None, Kind::Jitter) => baseline::jittered(side, args.seed),
        (None, Kind::Dart) => {
            let d = baseline::dart_throwing(args.count, args.rho, args.seed)?;
            if !d.complete {
                eprintln!(
                    "trihex: warning: dart throwing with ρ = {} jammed after {} of {} points",
                    args.rho,
                    d.points.len(),
                    args.count
                );
            }
            d.points
        }
        (None, Kind::Hex) => baseline::hexagonal_lattice(args.count),
        (None, Kind::Grid) => baseline::regular_grid(side),
        (Some(image), kind @ (Kind::White | Kind::Jitter)) => {
            let density = load_darkness(image, args.invert, ImageLimits::default())?;
            match kind {
                Kind::White => baseline::density_iid(&density, args.count, args.seed)?,
                _ => baseline::density_jittered(&density, args.count, args.seed)?,
            }
        }
        (Some(_), kind) => {
            let name = kind.to_possible_value().map(|v| v.get_name().to_owned()).unwrap_or_default();
            bail!("--density works with `white` and `jitter`, not `{name}`")
        }
    };
    write_xy(&args.output, &points)
}

//! `trihex sample`: uniform sampling of the unit square by the tile hierarchy, one point per
//! tile (ALGORITHM.md §7 "Uniform density").

use std::path::PathBuf;

use anyhow::Result;
use clap::ValueEnum;
use trihex::tiling::{Root, UniformPlan, sample_centroids_with};

use super::output::{check_point_count, write_xy};
use super::tiling_args::TilingArgs;

/// Where each tile's sample sits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Lut {
    /// No offset table: every sample at its tile's centroid (the structure of the tiling
    /// itself; LUT-optimized offsets come with the LUTs).
    None,
}

/// Arguments of `trihex sample`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Offset table moving each sample from its tile's centroid (only `none` for now).
    #[arg(long, value_enum)]
    lut: Lut,
    /// About this many points in the unit square: every tile of the first level L that has at
    /// least N tiles in the square, inside a centred zoom sized for N (see --rank-prefix).
    #[arg(short = 'n', long = "count", value_name = "N")]
    count: usize,
    #[command(flatten)]
    tiling: TilingArgs,
    /// Lay the count out by rank instead: the whole square, every level-(L−1) tile and its
    /// children of rank < r (the layout offsets and adaptive sampling use; without offsets
    /// it repeats the parents' lattice, with spectral peaks near 1.86√N/√r).
    #[arg(long)]
    rank_prefix: bool,
    /// Seed choosing the root tile's shape.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output point file: CSV (`x,y`), or the binary format when the name ends in `.thp`.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    output: PathBuf,
}

/// Runs `trihex sample`.
pub fn run(args: &Args) -> Result<()> {
    check_point_count("--count", args.count)?;
    let lib = args.tiling.library()?;
    let points = match args.lut {
        Lut::None => {
            let root = Root::from_seed(lib, args.seed);
            let plan = if args.rank_prefix {
                UniformPlan::rank_prefix(lib, args.count)?
            } else {
                UniformPlan::new(lib, args.count)?
            };
            sample_centroids_with(lib, root, &plan)?
        }
    };
    write_xy(&args.output, &points)
}

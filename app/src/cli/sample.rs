//! `trihex sample`: uniform sampling of the unit square by the tile hierarchy, one point per
//! tile (ALGORITHM.md §7 "Uniform density").

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use trihex::points::{write_points_binary, write_points_csv};
use trihex::tiling::{LibraryKey, Root, UniformPlan, library, sample_centroids_with};

/// Largest point count accepted (as `trihex baseline`: 16 bytes a point in memory).
const MAX_POINTS: usize = 100_000_000;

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
    /// Subdivision factor λ (7, 19, 37 or 61).
    #[arg(long, default_value_t = 37)]
    lambda: u32,
    /// Hexes per tile m (1 to 4; 3: trihexes).
    #[arg(long, default_value_t = 3)]
    polyhex: u32,
    /// Use the regular tiling (no border shuffling): the control with spectral peaks.
    #[arg(long)]
    regular: bool,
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
    if args.count == 0 {
        bail!("--count 0: a point set needs at least one point");
    }
    if args.count > MAX_POINTS {
        bail!(
            "--count {}: more than {MAX_POINTS} points (would need {} MiB)",
            args.count,
            (args.count * 16) >> 20
        );
    }
    let key = LibraryKey { lambda: args.lambda, polyhex: args.polyhex, regular: args.regular };
    let lib = library(key).with_context(|| format!("no tile library for {key}"))?;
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
    let rows: Vec<[f64; 2]> = points.iter().map(|p| [p.x, p.y]).collect();
    let rows = rows.iter().map(|r| r.as_slice());
    if args.output.extension().is_some_and(|e| e == "thp") {
        write_points_binary(&args.output, &["x", "y"], rows)?;
    } else {
        write_points_csv(&args.output, &["x", "y"], rows)?;
    }
    Ok(())
}

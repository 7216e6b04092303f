//! The command-line interface: argument definitions and dispatch to the subcommands.
//!
//! Every subcommand reports failure as one line on stderr and exit code 2 (clap's own usage
//! errors also exit with 2).

pub(crate) mod bake;
mod baseline;
mod bench;
mod count_arg;
pub(crate) mod density_args;
mod density_error;
mod gen_rules;
mod input;
pub(crate) mod lut_args;
mod optimize;
pub(crate) mod output;
mod outputs;
mod quality;
mod sample;
mod spectrum;
mod stats;
pub(crate) mod stipple;
mod tiles;
pub(crate) mod tiling_args;

use clap::{Parser, Subcommand};

/// trihex: tile-based adaptive blue-noise sampling and stippling.
#[derive(Parser, Debug)]
#[command(name = "trihex", version, about, long_about = None)]
pub struct Cli {
    /// The subcommand; without one, trihex opens the desktop app.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Spectral analysis of point sets (several files are averaged as realizations).
    Spectrum(spectrum::Args),
    /// Reference point sets (white noise, jitter, dart throwing, lattices) to compare against.
    Baseline(baseline::Args),
    /// How well a point set reproduces the density of an image (cell error, z-scores, PSNR/SSIM).
    DensityError(density_error::Args),
    /// Generates the rule library of one (λ, m, regular) key and writes it as a `.thr` file.
    GenRules(gen_rules::Args),
    /// Samples of the unit square from the tile hierarchy (`--lut none`: tile centroids).
    Sample(sample::Args),
    /// The tiles of one level of a root's tree: an SVG drawing or the tile tree as CSV.
    Tiles(tiles::Args),
    /// The counts of one tiling system: triplets, shapes, rules, collared ids, index and LUT sizes.
    Stats(stats::Args),
    /// Stipples an image onto a page: SVG for print or pen plotters, optionally PNG and CSV.
    Stipple(stipple::Args),
    /// Time against error: each method on the uniform square and images, 1 and all threads.
    Bench(bench::Args),
    /// Bakes an offset table (LUT) for a spectrum target, for `sample`/`stipple --lut`.
    Bake(bake::Args),
    /// Runs one point-set optimizer alone from white noise (gbn, lloyd, or a spectrum target).
    Optimize(optimize::Args),
    /// A table's spectrum over a sweep of counts of the uniform square, against no table.
    Quality(quality::Args),
}

/// Runs one subcommand.
pub fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Spectrum(args) => spectrum::run(&args),
        Command::DensityError(args) => density_error::run(&args),
        Command::Baseline(args) => baseline::run(&args),
        Command::GenRules(args) => gen_rules::run(&args),
        Command::Sample(args) => sample::run(&args),
        Command::Tiles(args) => tiles::run(&args),
        Command::Stats(args) => stats::run(&args),
        Command::Stipple(args) => stipple::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Bake(args) => bake::run(&args),
        Command::Optimize(args) => optimize::run(&args),
        Command::Quality(args) => quality::run(&args),
    }
}

/// Prints a JSON object either as one line of JSON (`as_json`) or as an aligned
/// `key  value` table, one key a line, in the object's order.
pub fn print_object(value: &serde_json::Value, as_json: bool) {
    match value.as_object() {
        Some(map) if !as_json => {
            let width = map.keys().map(|k| k.chars().count()).max().unwrap_or(0);
            for (key, v) in map {
                println!("{key:>width$}  {v}");
            }
        }
        _ => println!("{value}"),
    }
}

/// An error and its causes on one line, `outer: inner: …`, without repeating a cause that the
/// outer message already contains.
pub fn one_line(e: &anyhow::Error) -> String {
    let mut out = String::new();
    for cause in e.chain() {
        let s = cause.to_string().replace('\n', " ");
        if out.contains(&s) {
            continue;
        }
        if !out.is_empty() {
            out.push_str(": ");
        }
        out.push_str(&s);
    }
    out
}

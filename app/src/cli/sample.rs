//! `trihex sample`: samples of the unit square from the tile hierarchy, uniform or following a
//! density (an image or a procedural function), as a point file (ALGORITHM.md §7).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use trihex::DVec2;
use trihex::density::{ImageDensity, Procedural};
use trihex::sampling::{Amount, Request, Sample, Sampler, Threshold};
use trihex::tiling::{Root, UniformPlan, sample_centroids_with, traverse::Rect};

use super::density_args::{MappingArgs, load_image, procedural};
use super::lut_args;
use super::output::{check_point_count, write_rows, write_xy};
use super::outputs::Outputs;
use super::tiling_args::TilingArgs;

/// The emission rule of the adaptive sampler (`trihex::sampling::Threshold`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum ThresholdArg {
    /// The authors' rule: a tile's expected count from the mean density at its children
    /// (lowest density error, measured; the default).
    ParentMean,
    /// Each child against its own density (an ordered-dither threshold map).
    ChildPoint,
    /// The authors' rule with the tile's area mean from the density pyramid.
    ParentArea,
}

impl ThresholdArg {
    /// The library's rule.
    pub fn threshold(self) -> Threshold {
        match self {
            ThresholdArg::ParentMean => Threshold::ParentMean,
            ThresholdArg::ChildPoint => Threshold::ChildPoint,
            ThresholdArg::ParentArea => Threshold::ParentArea,
        }
    }
}

/// The density a `trihex sample` run reads, by its concrete type (see [`run`]).
enum SampleDensity {
    /// `--density IMAGE`.
    Image(ImageDensity),
    /// `--density-fn NAME`, or the constant 1 of a request without a density.
    Procedural(Procedural),
}

/// Arguments of `trihex sample`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Offset table moving each sample from its tile's centroid: a shipped table (`blue`,
    /// Gaussian blue noise, or `step`, for the default tiling), `none` (tile centroids) or a
    /// table file (.thl) from `trihex bake`, baked for the same --lambda/--polyhex/--regular.
    /// With a table, a uniform request (no density, no window) is sampled adaptively from a
    /// constant density, since the level layout places centroids only. The default is `blue`
    /// on the default tiling (`none` with --rank-prefix or on any other tiling).
    #[arg(long, value_name = "blue|step|none|FILE.thl")]
    lut: Option<String>,
    /// About this many points: in the window (or the density's domain), within 1% for
    /// N ≥ 10⁴ when a density is given. Without a density and window: every tile of the first
    /// level L that has at least N tiles in the square, inside a centred zoom sized for N.
    #[arg(short = 'n', long = "count", value_name = "N", value_parser = super::count_arg::parse_count)]
    count: usize,
    /// A density image (any format the `image` crate reads; darker is denser, see --invert).
    #[arg(long, value_name = "IMAGE", conflicts_with = "density_fn")]
    density: Option<PathBuf>,
    /// A procedural density on the unit square: `constant[:V]`, `ramp[:A,B]`,
    /// `gaussian[:CX,CY,SIGMA]`, `julia[:RE,IM]`.
    #[arg(long = "density-fn", value_name = "NAME")]
    density_fn: Option<String>,
    #[command(flatten)]
    mapping: MappingArgs,
    /// The adaptive emission rule.
    #[arg(long, value_enum, default_value_t = ThresholdArg::ParentMean)]
    threshold: ThresholdArg,
    /// How a parent's samples move between two columns of the offset table as the density
    /// rises: `blend` (every parent at the same mix), `per-parent` (each parent passes on
    /// its own), `upper` or `paths` (each parent on its own path through the table's baked
    /// before/after sets; see docs/quality-sweep.md). Default: the one the table was baked for
    /// (`paths` for `blue`, `blend` for `step`, `none` and tables baked without a transition).
    #[arg(long, value_enum)]
    transition: Option<lut_args::TransitionArg>,
    #[command(flatten)]
    tiling: TilingArgs,
    /// Lay a uniform count out by rank instead (no density, no window): the whole square,
    /// every level-(L−1) tile and its children of rank < r (without offsets it repeats the
    /// parents' lattice, with spectral peaks near 1.86√N/√r).
    #[arg(long, conflicts_with_all = ["density", "density_fn", "window"])]
    rank_prefix: bool,
    /// Seed choosing the root tile's shape.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Deepest tiling level a sample may have (1 or more; default: no limit). Below it the
    /// density saturates at λ samples per tile of the level above, so dense areas get fewer
    /// points than asked for.
    #[arg(long, value_name = "L", value_parser = clap::value_parser!(u32).range(1..), conflicts_with = "rank_prefix")]
    max_level: Option<u32>,
    /// Worker threads (0: all cores). The output is the same for every count.
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Only the square [X0, X0 + W] × [Y0, Y0 + W] of the unit square (y up); N counts the
    /// points inside it.
    #[arg(long, num_args = 3, value_names = ["X0", "Y0", "W"], allow_negative_numbers = true)]
    window: Option<Vec<f64>>,
    /// Output point file: CSV (`x,y`, plus `radius,level,rank` for adaptive samples), or
    /// the binary format when the name ends in `.thp`.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    output: PathBuf,
}

/// Runs `trihex sample`.
pub fn run(args: &Args) -> Result<()> {
    check_point_count("--count", args.count)?;
    let lib = args.tiling.library()?;
    let window = args.window.as_deref().map(parse_window).transpose()?;
    // --rank-prefix is a layout of tile centroids: without --lut it takes no table.
    let lut = match (&args.lut, args.rank_prefix) {
        (None, true) => lut_args::NONE.to_string(),
        (value, _) => lut_args::chosen(value.as_deref(), lib),
    };
    let centroids_only = lut_args::is_none(&lut);
    if args.rank_prefix && !centroids_only {
        bail!("--rank-prefix lays out tile centroids; it takes no offset table (give --lut none)");
    }
    let offsets = lut_args::resolve(&lut, lib)?;
    let mut outputs = Outputs::check(vec![("-o", args.output.clone())])?;
    let plain = args.density.is_none() && args.density_fn.is_none() && window.is_none();
    if centroids_only && plain && args.max_level.is_none() {
        let root = Root::from_seed(lib, args.seed);
        let plan = if args.rank_prefix {
            UniformPlan::rank_prefix(lib, args.count)?
        } else {
            UniformPlan::new(lib, args.count)?
        };
        let points = sample_centroids_with(lib, root, &plan)?;
        return outputs.write("-o", |p| write_xy(p, &points));
    }
    // Concrete types, not a trait object: the sampler reads the density once per child of
    // every emitting tile (camera, 2·10⁵ points with `blue`: 371.9 M instructions in the walk
    // against 380.5 M through `dyn Density`, callgrind).
    let density = match (&args.density, &args.density_fn) {
        (Some(path), _) => SampleDensity::Image(load_image(path, &args.mapping)?),
        (None, Some(text)) => SampleDensity::Procedural(procedural(text)?),
        (None, None) => SampleDensity::Procedural(Procedural::Constant(1.0)),
    };
    let sampler = Sampler::new(lib)?;
    let request = Request {
        amount: Amount::Count(args.count),
        region: window,
        threshold: args.threshold.threshold(),
        transition: args.transition.map(lut_args::TransitionArg::transition),
        seed: args.seed,
        max_level: args.max_level,
    };
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build().context("thread pool")?;
    let start = Instant::now();
    let sampling = pool.install(|| match &density {
        SampleDensity::Image(d) => sampler.sample(d, offsets.as_ref(), &request),
        SampleDensity::Procedural(d) => sampler.sample(d, offsets.as_ref(), &request),
    })?;
    let elapsed = start.elapsed().as_secs_f64();
    let n = sampling.samples.len();
    if n == 0 {
        eprintln!("the density is zero over the region: 0 samples written");
    } else {
        eprintln!(
            "{n} samples ({:+.2}% of {}) in {:.1} ms, {} walk(s), {} threads",
            100.0 * (n as f64 / args.count as f64 - 1.0),
            args.count,
            elapsed * 1e3,
            sampling.summary.stats.passes,
            pool.current_num_threads()
        );
    }
    outputs.write("-o", |p| write_samples(p, &sampling.samples))
}

/// The window flag's square, checked.
fn parse_window(v: &[f64]) -> Result<Rect> {
    let [x0, y0, w] = v else { bail!("--window takes three numbers: X0 Y0 W") };
    if !(w.is_finite() && *w > 0.0) {
        bail!("--window: the side W = {w} must be a finite positive number");
    }
    Ok(Rect::square(DVec2::new(*x0, *y0), *w)?)
}

/// The columns of `sample -o`'s point files.
pub const SAMPLE_COLUMNS: [&str; 5] = ["x", "y", "radius", "level", "rank"];

/// One sample's values in [`SAMPLE_COLUMNS`] order.
pub fn sample_row(s: &Sample) -> [f64; 5] {
    [s.position.x, s.position.y, f64::from(s.radius), f64::from(s.level), f64::from(s.rank)]
}

/// Writes adaptive samples: [`SAMPLE_COLUMNS`] (binary for `.thp`), atomically, formatted
/// straight from the samples.
fn write_samples(path: &std::path::Path, samples: &[Sample]) -> Result<()> {
    write_rows(path, &SAMPLE_COLUMNS, samples.len(), |i, row| row.copy_from_slice(&sample_row(&samples[i])))
}

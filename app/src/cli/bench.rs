//! `trihex bench`: time against error (METRICS.md §5). Each method samples each density to
//! each N; wall times (median of several runs, one thread and all threads), throughput, and
//! ratios against the i.i.d. baseline measured in the same run, beside the errors of §1
//! (uniform) and §4 (images). Also the one-time density builds and the large sparse case.
//!
//! - [`timing`]: the thread pools, single timed runs, medians, the load average.
//! - [`lut`]: the offset table of `--lut` / `--lut-proxy`, measured beside no table.
//! - [`cases`]: the densities (uniform, image files, the sparse page and its dense twin).
//! - [`measure`]: (method, density, N) cases, timed interleaved, and their errors.
//! - [`report`]: rows, text tables, CSV and JSON.
//! - [`e2e`]: `--e2e`, the user's whole job phase by phase.

mod cases;
mod e2e;
mod lut;
mod measure;
mod report;
mod timing;

use std::io::IsTerminal;
use std::path::PathBuf;

use anyhow::{Context, Result};
use trihex::density::{DensityGrid, Procedural};
use trihex::sampling::{CentroidOffsets, Sampler};

use super::lut_args;
use super::output::MAX_POINTS;
use super::tiling_args::TilingArgs;
use cases::ImageCase;
use measure::{Bench, Case, Errors, Method, Target};
use report::{Report, Row, SparseReport, add_iid_ratios, add_lut_ratios};

/// Default sizes of the uniform square.
const UNIFORM_SIZES: [usize; 5] = [1_000, 10_000, 100_000, 1_000_000, 10_000_000];
/// Default sizes of the images.
const IMAGE_SIZES: [usize; 3] = [10_000, 100_000, 1_000_000];
/// Sizes of `--quick`, for every density.
const QUICK_SIZES: [usize; 3] = [1_000, 10_000, 100_000];
/// Default timed runs per median (3 with `--quick`).
const REPS: u32 = 5;
/// Timed runs per median with `--quick`.
const QUICK_REPS: u32 = 3;

/// The large sparse case: a `sparse_side`² page, white except for a corner block covering
/// [`SPARSE_FRACTION`] of it that holds the image; against the image upscaled to
/// `dense_side`²; both sampled to `n`.
#[derive(Clone, Copy, Debug)]
struct SparseCase {
    sparse_side: usize,
    dense_side: usize,
    n: usize,
}

/// Fraction of the sparse page the image covers.
const SPARSE_FRACTION: f64 = 0.05;
/// The sparse case of the full run.
const SPARSE: SparseCase = SparseCase { sparse_side: 16_384, dense_side: 2048, n: 1_000_000 };
/// The sparse case of `--quick`.
const QUICK_SPARSE: SparseCase = SparseCase { sparse_side: 4096, dense_side: 512, n: 100_000 };

/// Arguments of `trihex bench`.
#[derive(clap::Args, Debug)]
#[command(after_long_help = "\
Methods: trihex-childpoint and trihex-parentmean (the tile sampler, --lut none, reusing its \
buffers), iid (independent samples of the density, alias method) and jitter (stratified jitter \
of the density); the baselines allocate their output and build their tables on every call (the \
iid setup is reported with the builds).

With a table (--lut FILE.thl, or --lut-proxy position|shape), every density and N also gets \
trihex-childpoint+lut and trihex-parentmean+lut: the same tile-sampler methods reading that \
table, measured interleaved with the rest (the large sparse case too). Each +lut row carries \
throughput_vs_nolut_1t and throughput_vs_nolut_all (JSON keys and extra CSV columns, only in runs \
with a table): its median throughput over that of the same method without table, same density, N \
and run (speed target ≥ 0.80); the text report lists them in a table of their own and the JSON \
names the table under \"lut\". A proxy is built in memory for the run's tiling: the key design's \
full table (position: S·λ rows, ≈ 20 MB at λ = 37; shape: S rows) with deterministic \
pseudo-random offsets over the stored range (±100 of ±127 steps). It measures a table's layout \
and size, not its quality: a lookup costs the same whatever the values, and the non-zero offsets \
make the sampler evaluate the density at moved positions as a real table does, but the errors of \
the +lut rows of a proxy are those of noise.

Errors: density error relL2 on a 32×32 cell grid and its ratio to the i.i.d. floor for image \
densities (METRICS.md §4); P_low and mean anisotropy (dB) in the central window [0.25, 0.75)² \
for the uniform square (METRICS.md §1), only up to N = 10⁵: the spectrum of a 10⁶ or 10⁷ set \
is too slow for a benchmark, so those cells stay empty.

Large sparse case: a 16384² page, white except for a corner block of 5 % of its area holding the \
first image named camera (else the first image), against that image upscaled to 2048², both to \
10⁶ points (--quick: 4096² against 512², to 10⁵). Target: sparse ≤ 2× dense.

Times are medians of --reps runs after one untimed warm-up, with 1 thread and with all threads. \
The methods of one density and N (and the sparse and dense densities) run interleaved, round by \
round, so a busy spell of the machine hits them alike: compare the ratios against the baselines of \
the same run; absolute times drift on shared machines (the load average is reported).")]
pub struct Args {
    /// Smoke-test settings: sizes 1e3,1e4,1e5 for every density, 3 runs, and the sparse case
    /// at 4096² against 512² to 10⁵ (--reps and --sizes still override).
    #[arg(long)]
    quick: bool,
    /// Timed runs per median, 1 to 1000 [default: 5, 3 with --quick].
    #[arg(long, value_name = "R", value_parser = clap::value_parser!(u32).range(1..=1000))]
    reps: Option<u32>,
    /// Point counts N, comma-separated (`1e4` notation accepted), 1 to 10⁸, used for every
    /// density [default: uniform 1e3,1e4,1e5,1e6,1e7; images 1e4,1e5,1e6].
    #[arg(long, value_name = "N,…", value_delimiter = ',', value_parser = parse_count)]
    sizes: Option<Vec<usize>>,
    /// Image densities (darkness, default mapping): files, or folders whose image files are
    /// all used, relative to the current folder.
    #[arg(long, value_name = "PATH", num_args = 1.., default_value = "resources/images")]
    images: Vec<PathBuf>,
    /// Skip the large sparse case.
    #[arg(long)]
    no_sparse: bool,
    #[command(flatten)]
    tiling: TilingArgs,
    /// Write one row per (method, density, N) to this CSV file.
    #[arg(long, value_name = "OUT.csv")]
    csv: Option<PathBuf>,
    /// Print the whole report as one JSON object instead of the tables.
    #[arg(long)]
    json: bool,
    /// Also measure the tile-sampler methods with this offset table (`+lut` rows, as in
    /// `trihex sample --lut`): none (no extra rows) or a table file from `trihex bake`.
    #[arg(long, value_name = "none|FILE.thl", default_value = lut_args::NONE)]
    lut: String,
    /// Like --lut with an in-memory table of this key design holding pseudo-random offsets:
    /// measures a table's layout and size (speed), not its quality. Not with --lut.
    #[arg(long, value_name = "DESIGN", value_enum, conflicts_with = "lut")]
    lut_proxy: Option<lut::ProxyDesign>,
    /// Time the user's whole job instead, phase by phase, for each image and size (default
    /// 1e5,1e6): decode, density build, table load (--lut FILE or a shipped name; default
    /// the shipped blue, decoded as at start-up), walk, and writing CSV, .thp and SVG.
    /// --reps, --images, --sizes, --json and --csv apply.
    #[arg(long, conflicts_with_all = ["lut_proxy", "quick", "no_sparse"])]
    e2e: bool,
}

/// Parses a point count ([`super::count_arg::parse_count`]: an integer, or a number like
/// `1e5` that is one), from 1 to [`MAX_POINTS`].
fn parse_count(text: &str) -> Result<usize, String> {
    let v = super::count_arg::parse_count(text)?;
    if !(1..=MAX_POINTS).contains(&v) {
        return Err(format!("{text}: a size must be 1 to {MAX_POINTS} points"));
    }
    Ok(v)
}

/// Runs `trihex bench`.
pub fn run(args: &Args) -> Result<()> {
    let reps = args.reps.unwrap_or(if args.quick { QUICK_REPS } else { REPS }) as usize;
    if args.e2e {
        return run_e2e(args, reps);
    }
    let (uniform_sizes, image_sizes) = match (&args.sizes, args.quick) {
        (Some(s), _) => (sorted(s), sorted(s)),
        (None, true) => (QUICK_SIZES.to_vec(), QUICK_SIZES.to_vec()),
        (None, false) => (UNIFORM_SIZES.to_vec(), IMAGE_SIZES.to_vec()),
    };
    let sparse_case = if args.quick { QUICK_SPARSE } else { SPARSE };
    let files = cases::image_files(&args.images)?;
    let key = args.tiling.key()?;
    let library = args.tiling.library()?;
    let lut = lut::select(&args.lut, args.lut_proxy, library)?;
    let lut_label = lut.as_ref().map(|l| l.label.clone());
    let bench = Bench {
        sampler: Sampler::new(library).context("sampler")?,
        offsets: CentroidOffsets::new(library),
        lut,
        pools: timing::pools()?,
        reps,
    };
    let with_lut = bench.lut.is_some();
    let all_methods = Method::with_lut(&Method::ALL, with_lut);
    let progress = std::io::stderr().is_terminal() && !args.json;
    let load_before = timing::load_average();
    let mut rows = Vec::new();

    let uniform = Procedural::Constant(1.0);
    let unit_grid = DensityGrid::new(1, 1, vec![1.0])?;
    let target =
        Target { name: "uniform", density: &uniform, grid: Some(&unit_grid), errors: Errors::Spectrum };
    for &n in &uniform_sizes {
        rows.extend(group(&bench, &[&target], &all_methods, n, progress)?);
    }

    let mut builds = Vec::new();
    let mut images: Vec<ImageCase> = Vec::new();
    for path in &files {
        let mut case = cases::load_image(path, reps)?;
        if let Some(grid) = &case.grid {
            case.build.iid_setup_ms = Some(measure::iid_setup_ms(grid, &bench.pools[0].pool, reps)?);
        }
        let target = Target {
            name: &case.name,
            density: &case.density,
            grid: case.grid.as_ref(),
            errors: Errors::Cells,
        };
        for &n in &image_sizes {
            rows.extend(group(&bench, &[&target], &all_methods, n, progress)?);
        }
        builds.push(case.build.clone());
        images.push(case);
    }

    let source = images.iter().find(|c| c.name == "camera").or(images.first());
    let sparse = match source {
        Some(src) if !args.no_sparse => {
            let (report, dense_build, sparse_build, mut sparse_rows) =
                sparse_versus_dense(&bench, src, sparse_case, progress)?;
            builds.extend([dense_build, sparse_build]);
            rows.append(&mut sparse_rows);
            Some(report)
        }
        _ => None,
    };
    drop(images);

    let load_average = [load_before, timing::load_average()];
    let report = Report {
        library: key.to_string(),
        lut: lut_label,
        threads: bench.threads(),
        reps,
        load_average,
        rows,
        builds,
        sparse,
    };
    if let Some(path) = &args.csv {
        report.write_csv(path)?;
    }
    if args.json {
        println!("{}", serde_json::to_string(&report)?);
    } else {
        print!("{}", report.text());
    }
    Ok(())
}

/// The sizes sorted, without repeats.
fn sorted(sizes: &[usize]) -> Vec<usize> {
    let mut s = sizes.to_vec();
    s.sort_unstable();
    s.dedup();
    s
}

/// The rows of `methods` on each of `targets` at `n`, measured together (interleaved, see
/// [`Bench::rows`]), each target's rows with their ratios to its iid row.
fn group<D: trihex::density::Density + ?Sized>(
    bench: &Bench<'_>,
    targets: &[&Target<'_, D>],
    methods: &[Method],
    n: usize,
    progress: bool,
) -> Result<Vec<Row>> {
    let mut cases: Vec<Case<'_, D>> =
        targets.iter().flat_map(|&t| methods.iter().filter_map(move |&m| Case::new(m, t, n))).collect();
    let mut rows = bench.rows(&mut cases, progress)?;
    for t in targets {
        let start = rows.iter().position(|r| r.density == t.name).unwrap_or(rows.len());
        let end = rows[start..].iter().position(|r| r.density != t.name).map_or(rows.len(), |e| start + e);
        add_iid_ratios(&mut rows[start..end]);
    }
    let pairs: Vec<_> = methods.iter().filter_map(|m| Some((m.name(), m.without_lut()?.name()))).collect();
    add_lut_ratios(&mut rows, &pairs);
    Ok(rows)
}

/// The large sparse case (see [`SparseCase`]) built from `src`: the tile-sampler rows of the
/// dense and the sparse density, measured together, their builds, and the comparison.
fn sparse_versus_dense(
    bench: &Bench<'_>,
    src: &ImageCase,
    case: SparseCase,
    progress: bool,
) -> Result<(SparseReport, cases::Build, cases::Build, Vec<Row>)> {
    let build = |name: String, side: usize, values: Vec<f32>| {
        if progress {
            eprintln!("bench: building {name}");
        }
        cases::built(name, side, side, values, bench.reps, false)
    };
    let dense_side = case.dense_side;
    let dense =
        build(format!("{}-{dense_side}", src.name), dense_side, cases::upscaled(&src.density, dense_side))?;
    let sparse_side = case.sparse_side;
    let sparse = build(
        format!("sparse-{sparse_side}"),
        sparse_side,
        cases::sparse(&src.density, sparse_side, SPARSE_FRACTION),
    )?;
    let (dense_target, sparse_target) = (timing_only(&dense), timing_only(&sparse));
    let methods = Method::with_lut(&Method::TRIHEX, bench.lut.is_some());
    let rows = group(bench, &[&dense_target, &sparse_target], &methods, case.n, progress)?;
    let method = Method::TrihexChildPoint.name();
    let pick = |name: &str| {
        rows.iter()
            .find(|r| r.method == method && r.density == name)
            .cloned()
            .context("no trihex-childpoint row")
    };
    let report =
        SparseReport::new(method, &pick(&sparse.name)?, &pick(&dense.name)?, sparse.build.nonzero_fraction);
    Ok((report, dense.build, sparse.build, rows))
}

/// The target of `case` without baselines or errors.
fn timing_only(case: &ImageCase) -> Target<'_, trihex::density::ImageDensity> {
    Target { name: &case.name, density: &case.density, grid: None, errors: Errors::None }
}

/// `--e2e`: [`e2e::run`], reported as a table, JSON (`{"e2e": [rows]}`) or CSV.
fn run_e2e(args: &Args, reps: usize) -> Result<()> {
    let files = cases::image_files(&args.images)?;
    let sizes = args.sizes.clone().map_or_else(|| vec![100_000, 1_000_000], |s| sorted(&s));
    let library = args.tiling.library()?;
    let rows = e2e::run(&files, &sizes, reps, &args.lut, library)?;
    if let Some(path) = &args.csv {
        let mut text = String::from("image,width,height,n,points,threads,");
        text.push_str(&e2e::PHASES.map(|p| format!("{p}_ms")).join(","));
        text.push_str(",to_csv_ms,walk_points_per_s\n");
        for r in &rows {
            let phases = r.phases().map(|v| v.to_string()).join(",");
            text.push_str(&format!(
                "{},{},{},{},{},{},{phases},{},{}\n",
                r.image, r.pixels[0], r.pixels[1], r.n, r.points, r.threads, r.to_csv_ms, r.walk_points_per_s
            ));
        }
        trihex::atomic_write::write_atomically(path, |w| std::io::Write::write_all(w, text.as_bytes()))
            .with_context(|| format!("--csv {}", path.display()))?;
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&serde_json::json!({ "e2e": rows }))?);
    } else {
        print!("{}", e2e::table(&rows));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_parse_in_either_notation_within_the_limits() {
        assert_eq!(parse_count("1e4"), Ok(10_000));
        assert_eq!(parse_count("2500"), Ok(2500));
        assert_eq!(parse_count("1e8"), Ok(100_000_000));
        for bad in ["0", "2e8", "1.5", "-3", "x", "inf", ""] {
            assert!(parse_count(bad).is_err(), "{bad:?} accepted");
        }
    }
}

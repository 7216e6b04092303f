//! `trihex bake`: computes an offset table (LUT) for a spectrum target and writes it as a
//! table file (`.thl`, `trihex::lut::file`), for `sample --lut` and `stipple --lut`.
//!
//! Order of work: the target, key design, parameters and tiling are checked and the output
//! path is probed (`Outputs::check`) before the bake starts, so a typo fails in milliseconds,
//! not after minutes. The bake reports progress on stderr (a bar with ETA when stderr is a
//! terminal, otherwise a line per 5 % of the work with the ETA) and polls a cancel flag that Ctrl-C sets; a cancelled or failed bake writes
//! nothing. The table is written only after a successful bake, atomically (temporary file and
//! rename), so the output is either the whole table or absent — never partial.
//!
//! The result is a pure function of the tiling, target, key design, parameters and seed:
//! the same command gives byte-identical files.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use trihex::lut::path_bake::{PathBounds, bake_paths};
use trihex::lut::paths::Paths;
use trihex::lut::{
    BakeError, BakeParams, KernelWidth, KeyDesign, Objective, OffsetLut, Progress, bake, bake_meta, decode,
    rebake, write_lut,
};
use trihex::optimize::Target;
use trihex::tiling::RuleLibrary;

use super::outputs::Outputs;
use super::print_object;
use super::tiling_args::TilingArgs;

/// Set by the Ctrl-C handler, polled by the bake (once per iteration).
static CANCEL: AtomicBool = AtomicBool::new(false);

/// Arguments of `trihex bake`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Targets (frequencies ν in f/√N, white noise has power 1): `gbn` (Gaussian \
    blue noise), `step:NU0` (power 0 below ν0, 1 above; ν0 ≤ 0.5639), `peak:NU0,HEIGHT,WIDTH` \
    (power 0 below ν0, a Gaussian peak of HEIGHT and WIDTH at ν0 decaying to 1), `curve:FILE.csv` \
    (a radial curve CSV: `f_over_sqrtN,radial_mean_power,…` as the spectrum curves).\n\nBake times on 2 cores: the shipped `blue` \
    (gbn, 20 000 parents, --min-points 320000, 200 iterations per column) about 2.2 h, the \
    shipped `step` (4 000 parents, --min-points 320000, 120 iterations of pair-correlation \
    matching) about 1.7 h (resources/lut/MANIFEST.md); --quick (4 000 parents, 60 \
    iterations) takes minutes and is for trying targets. --from FILE.thl --columns LIST re-bakes some columns of a \
    table and keeps the rest. Ctrl-C cancels: nothing is written. The table is tied to its tiling: give \
    `sample`/`stipple` the same --lambda, --polyhex and --regular.")]
pub struct Args {
    /// The spectrum target: `gbn`, `step:NU0`, `peak:NU0,HEIGHT,WIDTH` or `curve:FILE.csv`.
    #[arg(long, value_name = "TARGET")]
    target: String,
    /// The table file to write (`.thl` by convention), atomically.
    #[arg(short = 'o', long = "output", value_name = "OUT.thl")]
    output: PathBuf,
    /// The quick bake (4 000 parents, 60 iterations) instead of the full one (40 000, 200).
    #[arg(long)]
    quick: bool,
    /// Root seed of the bake's window of the tiling.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// What selects a table row: `shape` (the parent's shape; small, coarse), `shape-rank`
    /// (the parent's shape and its rank in its parent) or `position` (the grandparent's shape
    /// and the parent's rank in it; λ× the rows of `shape`, fits best). Default `position`;
    /// with --from, the table's own key.
    #[arg(long, value_name = "KEY")]
    key: Option<String>,
    /// Re-bake only --columns of this table (baked for the same --target and tiling) and keep
    /// its other columns: columns are baked independently, so this equals a whole bake with
    /// these parameters wherever the kept columns' windows and parameters are the table's own.
    #[arg(long, value_name = "FILE.thl")]
    from: Option<PathBuf>,
    /// The rank-range columns to re-bake with --from: numbers and ranges, e.g. `1-17` or
    /// `1,9,18-20` (each in 1 … λ − 1).
    #[arg(long, value_name = "LIST", requires = "from")]
    columns: Option<String>,
    /// Parents per bake window (about), overriding the --quick/full value.
    #[arg(long, value_name = "N", value_parser = super::count_arg::parse_count)]
    parents: Option<usize>,
    /// Points per window, at least (default: ten times --parents): column r's window holds
    /// max(--parents, ⌈N/r⌉) parents, so the low columns (few points per parent) see every row
    /// of a fine key several times. 0: every column uses --parents.
    #[arg(long, value_name = "N", value_parser = super::count_arg::parse_count)]
    min_points: Option<usize>,
    /// Descent iterations per column, overriding the --quick/full value.
    #[arg(long, value_name = "N")]
    iterations: Option<usize>,
    /// Watch the tiling's hex lattices for Bragg peaks at every iteration and push down
    /// every reciprocal vector above --lattice-target: 1 the parents' hexes, 2 also the
    /// grandparents', 3 also the great-grandparents' (0, the default, watches none). Its
    /// classes come from a window of 320 000 parents; 3 takes about twice the unguarded time
    /// per column; see README.
    #[arg(long, value_name = "GENERATIONS", default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=3))]
    lattice_guard: u32,
    /// With --lattice-guard: the power (over the bake window's points, in [1e-4, 1e4]) every
    /// watched vector is pushed down to. N uniform samples show about N / (the window's points)
    /// times it there, so a lower target keeps larger sample sets clean. Default 4.
    #[arg(long, value_name = "P")]
    lattice_target: Option<f64>,
    /// With --lattice-guard: make --lattice-target a ratio to the spectrum the bake aims at
    /// (for gbn the GBN optimizer's own radial curve at 4096 points, for a spectrum target
    /// the target; never below 0.02): a Bragg peak stands out where the spectrum is low, and
    /// hides in its peak.
    #[arg(long)]
    lattice_relative: bool,
    /// With --lattice-guard: the fraction of the guard's fitted step taken at each iteration,
    /// in (0, 1] (default 1). Shorter steps disturb the local spectrum less for about the
    /// same peak powers.
    #[arg(long, value_name = "F")]
    lattice_step: Option<f64>,
    /// With --lattice-guard: do not guard the rank range halfway to the column below (where
    /// the sampler interpolates the two columns). The halfway guard moves only this column and
    /// costs its own quality; without it the ranges between columns keep their peaks.
    #[arg(long)]
    no_lattice_halfway: bool,
    /// With --lattice-guard: parents of the window the guard takes its classes from (every
    /// row it shows counts in the guard's sums). Default 320 000, which shows the rows of
    /// 99.9 % of the default tiling's parents; fewer build faster and leave rare rows' peaks.
    #[arg(long, value_name = "N", value_parser = super::count_arg::parse_count)]
    lattice_class_parents: Option<usize>,
    /// Also optimize each column c for K fractional rank ranges between c − 1 and c (at
    /// c − 1 + k/(K + 1)), where the sampler interpolates the two columns' offsets and
    /// dithers the last rank: 0, the default, optimizes the integer ranges only. About
    /// 1 + K times the work per column; see README.
    #[arg(long, value_name = "K", default_value_t = 0, value_parser = clap::value_parser!(u32).range(0..=7))]
    between: u32,
    /// The --between ranges' total weight against the integer range's 1: smaller keeps more
    /// of the integer ranges' quality, larger favours the ranges between them.
    #[arg(long, value_name = "W", default_value_t = 1.0)]
    between_weight: f64,
    /// Start each column c > 1 from column c − 1 as this bake leaves it (ranks below c − 1 at
    /// its offsets, the last rank at its reference place) instead of from the column's own
    /// entries: neighbouring columns end closer together, which the sampler's interpolation
    /// between them needs. Columns then depend on the ones below (see README).
    #[arg(long)]
    warm_start: bool,
    /// Start each baked column from the GBN optimizer's own output over the bake window
    /// (every point takes the nearest free GBN point; each entry the mean of its instances)
    /// instead of the children's centroids, so the descent begins from an amorphous pattern
    /// rather than the children's hex lattice. Costs a GBN set of the window's points per
    /// column (about as long as the column's descent). Not with --warm-start; see README.
    #[arg(long, conflicts_with = "warm_start")]
    gbn_start: bool,
    /// With --from (and no --columns): bake before/after path sets over the table's columns
    /// for `--transition paths`, before sets for the intervals up to column B and after sets
    /// up to column A (`B:A`, 0 ≤ B ≤ A ≤ λ − 1, e.g. `12:24`), each optimized for the
    /// mixtures of parents before and after their own passage at --path-fractions rank
    /// ranges per interval. The columns are kept; the table's transition becomes `paths`.
    /// See docs/quality-sweep.md.
    #[arg(long, value_name = "B:A", requires = "from", conflicts_with_all = ["columns", "between", "lattice_guard", "warm_start", "gbn_start"])]
    paths: Option<String>,
    /// With --paths: fractional rank ranges per interval, t = k/(K + 1), k = 1 … K (1 … 15).
    #[arg(long, value_name = "K", default_value_t = 7, requires = "paths")]
    path_fractions: usize,
    /// The sampler's --transition the table is baked for (recorded in its metadata): with
    /// --between, the fractional ranges are optimized as that transition samples them;
    /// `per-parent` also leaves out the halfway lattice guard, which models the blend.
    /// Default: with --from, the table's own (so a re-bake of some columns of `blue` stays
    /// baked, and recorded, for per-parent passages); otherwise `blend`.
    #[arg(long, value_enum)]
    transition: Option<super::lut_args::TransitionArg>,
    /// `--target gbn` only: the Gaussian kernel width σ in mean point spacings (σ·√N), each
    /// in [0.1, 2]: `S` for every column, or knots `C:S,C:S,…` (increasing columns,
    /// interpolated linearly, held beyond the ends), e.g. `1:0.5,9:0.55,36:0.65`. Default 0.7,
    /// the GBN optimizer's own. A table's samples order less than free points, most at low
    /// rank ranges, and a narrower kernel brings their radial curve closer to the optimizer's
    /// (see README).
    #[arg(long, value_name = "SIGMA")]
    gbn_sigma: Option<String>,
    #[command(flatten)]
    tiling: TilingArgs,
    /// Print the summary as one JSON object (keys file, bytes, rows, key, target, seconds,
    /// seed) instead of one line.
    #[arg(long)]
    json: bool,
}

/// Runs `trihex bake`.
pub fn run(args: &Args) -> Result<()> {
    // 1. Every flag and the output path, before the (long) bake.
    let target = Target::parse(&args.target).with_context(|| format!("--target {}", args.target))?;
    let key = args.key.as_deref().map(str::trim);
    let design = KeyDesign::parse(key.unwrap_or("position")).with_context(|| {
        let names: Vec<&str> = KeyDesign::ALL.iter().map(|d| d.name()).collect();
        format!("--key {}: unknown key design; expected one of {}", key.unwrap_or_default(), names.join(", "))
    })?;
    let mut params = if args.quick { BakeParams::quick(args.seed) } else { BakeParams::full(args.seed) };
    if let Some(parents) = args.parents {
        if parents == 0 {
            bail!("--parents 0: a bake window needs at least one parent");
        }
        params.parents = parents;
    }
    params.min_points = args.min_points.unwrap_or(params.parents.saturating_mul(10));
    if let Some(iterations) = args.iterations {
        if iterations == 0 {
            bail!("--iterations 0: a bake needs at least one iteration");
        }
        params.iterations = iterations;
    }
    params.lattice_generations = args.lattice_guard;
    // The guard's own flags, refused without it.
    let guarded = |flag: &str| -> Result<()> {
        if args.lattice_guard == 0 {
            bail!("{flag}: needs --lattice-guard 1, 2 or 3");
        }
        Ok(())
    };
    if let Some(target) = args.lattice_target {
        guarded(&format!("--lattice-target {target}"))?;
        params.lattice_target = target;
    }
    if args.lattice_relative {
        guarded("--lattice-relative")?;
        params.lattice_relative = true;
    }
    if let Some(step) = args.lattice_step {
        guarded(&format!("--lattice-step {step}"))?;
        if !(step.is_finite() && step > 0.0 && step <= 1.0) {
            bail!("--lattice-step {step}: must be in (0, 1]");
        }
        params.lattice_step = step;
    }
    if args.no_lattice_halfway {
        guarded("--no-lattice-halfway")?;
        params.lattice_halfway = false;
    }
    if let Some(parents) = args.lattice_class_parents {
        guarded(&format!("--lattice-class-parents {parents}"))?;
        params.lattice_class_parents = parents;
    }
    params.between = args.between;
    params.between_weight = args.between_weight;
    params.warm_start = args.warm_start;
    params.gbn_start = args.gbn_start;
    let lib = args.tiling.library()?;
    if args.from.is_some() && args.columns.is_none() && args.paths.is_none() {
        bail!("--from: give --columns (the columns to re-bake) or --paths (path sets over its columns)");
    }
    if let Some(text) = &args.paths {
        return run_paths(args, text, lib, &target, &params);
    }
    let base = match (&args.from, &args.columns) {
        (Some(path), Some(list)) => {
            Some(Base::read(path, list, lib, &target, key.is_some().then_some(design))?)
        }
        _ => None,
    };
    params.transition = match (args.transition, &base) {
        (Some(flag), _) => flag.transition(),
        (None, Some(b)) => b.table.meta().transition(),
        (None, None) => trihex::sampling::Transition::Blend,
    };
    let design = base.as_ref().map_or(design, |b| b.table.design());
    let objective = objective(&target, args.gbn_sigma.as_deref(), "--gbn-sigma")?;
    let mut outputs = Outputs::check(vec![("-o", args.output.clone())])?;
    let mut meta = bake_meta(&target, &objective, &params, design, env!("CARGO_PKG_VERSION"));
    if let Some(b) = &base {
        meta.params = format!("{} rebaked columns={} over crc={:08x}", meta.params, b.list, b.crc);
    }

    // 2. The bake, cancellable with Ctrl-C.
    let start = Instant::now();
    let baked = with_progress("column", |show| match &base {
        None => bake(lib, design, &objective, &params, meta, &CANCEL, show),
        Some(b) => rebake(lib, &b.table, &b.columns, &objective, &params, meta, &CANCEL, show),
    })?;
    let lut = finished(baked, args, || format!("baking --target {}", target.to_text()))?;

    // 3. The file, only now.
    write_and_report(args, &mut outputs, lib, &lut, (&target, start), |bytes, seconds| {
        format!(
            "baked {} ({bytes} bytes, {} rows, key {}, target {}) in {seconds:.1} s",
            args.output.display(),
            lut.rows(),
            design.name(),
            target.to_text()
        )
    })
}

/// Runs `bake` (given the progress callback) with Ctrl-C armed to cancel it and a progress bar
/// (plain lines when stderr is not a terminal), `what` naming the unit of `Progress::column`.
fn with_progress<T>(
    what: &str,
    bake: impl FnOnce(&mut dyn FnMut(&Progress)) -> Result<T, BakeError>,
) -> Result<Result<T, BakeError>> {
    CANCEL.store(false, Ordering::SeqCst);
    ctrlc::set_handler(|| {
        if CANCEL.swap(true, Ordering::SeqCst) {
            // A second Ctrl-C while the bake winds down: stop at once (nothing is written yet).
            eprintln!("\ntrihex: error: bake cancelled (Ctrl-C); no table written");
            std::process::exit(130);
        }
    })
    .context("installing the Ctrl-C handler")?;
    let bar = progress_bar();
    let mut log = ProgressLog::new(!std::io::stderr().is_terminal(), Instant::now());
    let mut show = |p: &Progress| {
        if bar.length() != Some(p.total.max(1)) {
            bar.set_length(p.total.max(1));
        }
        bar.set_position(p.done.min(p.total));
        bar.set_message(format!("{what} {}", p.column));
        log.report(p);
    };
    let baked = bake(&mut show);
    bar.finish_and_clear();
    Ok(baked)
}

/// The baked value, or the error: a cancelled bake names the file it did not write, any other
/// error is given `context`.
fn finished<T>(baked: Result<T, BakeError>, args: &Args, context: impl FnOnce() -> String) -> Result<T> {
    match baked {
        Ok(value) => Ok(value),
        Err(BakeError::Cancelled) => {
            bail!("bake cancelled (Ctrl-C); no table written to {}", args.output.display())
        }
        Err(e) => Err(e).with_context(context),
    }
}

/// Writes `lut` to `-o` and prints the summary: one JSON object with --json (keys file, bytes,
/// rows, key, target, seconds, seed), else `line(bytes, seconds)`.
fn write_and_report(
    args: &Args,
    outputs: &mut Outputs,
    lib: &RuleLibrary,
    lut: &OffsetLut,
    (target, start): (&Target, Instant),
    line: impl FnOnce(u64, f64) -> String,
) -> Result<()> {
    let seconds = start.elapsed().as_secs_f64();
    outputs.write("-o", |p| Ok(write_lut(p, lib, lut)?))?;
    let bytes = std::fs::metadata(&args.output)
        .map(|m| m.len())
        .with_context(|| args.output.display().to_string())?;
    if args.json {
        let summary = serde_json::json!({
            "file": args.output.display().to_string(),
            "bytes": bytes,
            "rows": lut.rows(),
            "key": lut.design().name(),
            "target": target.to_text(),
            "seconds": (seconds * 1e3).round() / 1e3,
            "seed": args.seed,
        });
        print_object(&summary, true);
    } else {
        println!("{}", line(bytes, seconds));
    }
    Ok(())
}

/// `trihex bake --from T --paths B:A`: the path sets over `T`'s columns, written with them.
fn run_paths(
    args: &Args,
    text: &str,
    lib: &'static RuleLibrary,
    target: &Target,
    params: &BakeParams,
) -> Result<()> {
    let lambda = lib.subdivision().lambda() as usize;
    let bounds = text
        .split_once(':')
        .and_then(|(b, a)| Some((b.trim().parse::<usize>().ok()?, a.trim().parse::<usize>().ok()?)))
        .with_context(|| format!("--paths {text}: expected B:A, two column numbers, e.g. 12:24"))?;
    Paths::check_bounds(bounds.0, bounds.1, lambda).with_context(|| format!("--paths {text}"))?;
    if bounds.1 == 0 {
        bail!("--paths {text}: no interval to bake (A is 0)");
    }
    if !(1..=PathBounds::MAX_FRACTIONS).contains(&args.path_fractions) {
        bail!("--path-fractions {}: must be 1 … {}", args.path_fractions, PathBounds::MAX_FRACTIONS);
    }
    let bounds = PathBounds { before_to: bounds.0, after_to: bounds.1, fractions: args.path_fractions };
    let path = args.from.as_ref().expect("--paths requires --from");
    let bytes = std::fs::read(path).with_context(|| format!("--from {}", path.display()))?;
    let base = decode(lib, &bytes).with_context(|| format!("--from {}", path.display()))?;
    if base.meta().target != target.to_text() {
        bail!(
            "--from {}: the table was baked for target {}, not {}",
            path.display(),
            base.meta().target,
            target.to_text()
        );
    }
    let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().expect("4 bytes"));
    let objective = objective(target, args.gbn_sigma.as_deref(), "--gbn-sigma")?;
    let mut outputs = Outputs::check(vec![("-o", args.output.clone())])?;
    let mut meta = base.meta().clone();
    meta.params = format!(
        "{} {} path_bake=[{} {}] over crc={crc:08x} transition=paths",
        meta.params,
        bounds.describe(),
        objective.describe(),
        params.describe()
    );
    meta.version = env!("CARGO_PKG_VERSION").to_string();
    let start = Instant::now();
    let baked = with_progress("interval to column", |show| {
        bake_paths(lib, &base, &objective, params, bounds, &CANCEL, show)
    })?;
    let paths = finished(baked, args, || "baking path sets".to_string())?;
    let lut = OffsetLut::from_fixed(lib, base.design(), base.fixed(), meta)?.with_paths(paths)?;
    write_and_report(args, &mut outputs, lib, &lut, (target, start), |bytes, seconds| {
        format!(
            "baked path sets {text} into {} ({bytes} bytes, {} rows) in {seconds:.1} s",
            args.output.display(),
            lut.rows()
        )
    })
}

/// The bake's objective for `target`, with the GBN kernel width `gbn_sigma` if given (refused
/// for other targets, and if malformed, before the bake). `field` names the width in errors
/// (`--gbn-sigma` here, the bake window's label there).
pub(crate) fn objective(target: &Target, gbn_sigma: Option<&str>, field: &str) -> Result<Objective> {
    let mut objective = Objective::for_target(target);
    if let Some(text) = gbn_sigma {
        let Objective::Gbn { sigma, .. } = &mut objective else {
            bail!("{field} {text}: only the gbn target has a kernel width, not {}", target.to_text());
        };
        *sigma = KernelWidth::parse(text).with_context(|| format!("{field} {text}"))?;
    }
    Ok(objective)
}

/// The table a `--from` bake starts from.
struct Base {
    table: OffsetLut,
    /// The columns to re-bake, each once, increasing.
    columns: Vec<usize>,
    /// The `--columns` text as given (recorded in the new file's metadata).
    list: String,
    /// The base file's own CRC-32 (its last 4 bytes).
    crc: u32,
}

impl Base {
    /// Reads and checks `path`: a valid table of `library` baked for `target`, with key
    /// `design` if one was given; `list` parsed as columns 1 … λ − 1.
    fn read(
        path: &Path,
        list: &str,
        library: &RuleLibrary,
        target: &Target,
        design: Option<KeyDesign>,
    ) -> Result<Base> {
        let lambda = library.subdivision().lambda() as usize;
        let columns = parse_columns(list, lambda).with_context(|| format!("--columns {list}"))?;
        let bytes = std::fs::read(path).with_context(|| format!("--from {}", path.display()))?;
        let table = decode(library, &bytes).with_context(|| format!("--from {}", path.display()))?;
        let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().expect("4 bytes"));
        if table.meta().target != target.to_text() {
            bail!(
                "--from {}: the table was baked for target {}, not {}",
                path.display(),
                table.meta().target,
                target.to_text()
            );
        }
        if let Some(d) = design.filter(|&d| d != table.design()) {
            bail!(
                "--from {}: the table has key {}, not --key {}",
                path.display(),
                table.design().name(),
                d.name()
            );
        }
        Ok(Base { table, columns, list: list.trim().to_string(), crc })
    }
}

/// `1-17` or `1,9,18-20` as increasing columns, each in 1 … `lambda` − 1 and given once.
fn parse_columns(list: &str, lambda: usize) -> Result<Vec<usize>> {
    let mut columns = Vec::new();
    for part in list.split(',').map(str::trim) {
        let (lo, hi) = part.split_once('-').unwrap_or((part, part));
        let parse =
            |v: &str| {
                v.trim().parse::<usize>().ok().filter(|c| (1..lambda).contains(c)).with_context(|| {
                    format!("`{part}`: expected a column number or range in 1 … {}", lambda - 1)
                })
            };
        let (lo, hi) = (parse(lo)?, parse(hi)?);
        if lo > hi {
            bail!("`{part}`: the range is empty");
        }
        columns.extend(lo..=hi);
    }
    columns.sort_unstable();
    if let Some(w) = columns.windows(2).find(|w| w[0] == w[1]) {
        bail!("column {} is given twice", w[0]);
    }
    Ok(columns)
}

/// Progress as plain lines on stderr when it is not a terminal (a log file, CI, `nohup`),
/// where the bar is hidden: one line per twentieth of the bake's work, with the column, the
/// elapsed time and the ETA (elapsed × remaining work / work done).
struct ProgressLog {
    enabled: bool,
    start: Instant,
    /// The last twentieth reported.
    reported: u64,
}

impl ProgressLog {
    fn new(enabled: bool, start: Instant) -> ProgressLog {
        ProgressLog { enabled, start, reported: 0 }
    }

    fn report(&mut self, p: &Progress) {
        let total = p.total.max(1);
        let twentieth = p.done.min(total) * 20 / total;
        if !self.enabled || twentieth <= self.reported {
            return;
        }
        self.reported = twentieth;
        let elapsed = self.start.elapsed().as_secs_f64();
        let eta = elapsed * (total - p.done.min(total)) as f64 / p.done.max(1) as f64;
        eprintln!(
            "trihex: baking column {}: {:3}% of the work, {} elapsed, ETA {}",
            p.column,
            twentieth * 5,
            hms(elapsed),
            hms(eta)
        );
    }
}

/// `seconds` as h:mm:ss.
fn hms(seconds: f64) -> String {
    let s = seconds.round() as u64;
    format!("{}:{:02}:{:02}", s / 3600, s / 60 % 60, s % 60)
}

/// The progress bar on stderr: fraction of the bake's work, elapsed time and ETA (hidden when
/// stderr is not a terminal; [`ProgressLog`] writes lines then).
fn progress_bar() -> ProgressBar {
    let bar = ProgressBar::new(1);
    let style = ProgressStyle::with_template(
        "baking {msg:>10} [{bar:40}] {percent:>3}%  {elapsed_precise}, ETA {eta}",
    )
    .expect("a valid progress template")
    .progress_chars("=> ");
    bar.set_style(style);
    bar.enable_steady_tick(Duration::from_millis(250));
    bar
}

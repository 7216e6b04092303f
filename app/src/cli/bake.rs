//! `trihex bake`: computes an offset table (LUT) for a spectrum target and writes it as a
//! table file (`.thl`, `trihex::lut::file`), for `sample --lut` and `stipple --lut`.
//!
//! Order of work: the target, key design, parameters and tiling are checked and the output
//! path is probed (`Outputs::check`) before the bake starts, so a typo fails in milliseconds,
//! not after minutes. The bake reports progress on stderr (a bar with ETA when stderr is a
//! terminal) and polls a cancel flag that Ctrl-C sets; a cancelled or failed bake writes
//! nothing. The table is written only after a successful bake, atomically (temporary file and
//! rename), so the output is either the whole table or absent — never partial.
//!
//! The result is a pure function of the tiling, target, key design, parameters and seed:
//! the same command gives byte-identical files.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use trihex::lut::{BakeError, BakeParams, KeyDesign, Objective, bake, bake_meta, write_lut};
use trihex::optimize::Target;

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
    (a radial curve CSV: `f_over_sqrtN,radial_mean_power,…` as the spectrum curves).\n\nThe full bake (40 000 parents, 200 \
    iterations per column) of the position key takes about an hour on 2 cores for gbn and about \
    twice that for pair-correlation targets; --quick (4 000 parents, 60 iterations) takes \
    minutes and is for trying targets. Ctrl-C cancels: nothing is written. The table is tied to its tiling: give \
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
    /// and the parent's rank in it; λ× the rows of `shape`, fits best).
    #[arg(long, value_name = "KEY", default_value = "position")]
    key: String,
    /// Parents per bake window (about), overriding the --quick/full value.
    #[arg(long, value_name = "N")]
    parents: Option<usize>,
    /// Descent iterations per column, overriding the --quick/full value.
    #[arg(long, value_name = "N")]
    iterations: Option<usize>,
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
    let design = KeyDesign::parse(args.key.trim()).with_context(|| {
        let names: Vec<&str> = KeyDesign::ALL.iter().map(|d| d.name()).collect();
        format!("--key {}: unknown key design; expected one of {}", args.key, names.join(", "))
    })?;
    let mut params = if args.quick { BakeParams::quick(args.seed) } else { BakeParams::full(args.seed) };
    if let Some(parents) = args.parents {
        if parents == 0 {
            bail!("--parents 0: a bake window needs at least one parent");
        }
        params.parents = parents;
    }
    if let Some(iterations) = args.iterations {
        if iterations == 0 {
            bail!("--iterations 0: a bake needs at least one iteration");
        }
        params.iterations = iterations;
    }
    let lib = args.tiling.library()?;
    let mut outputs = Outputs::check(vec![("-o", args.output.clone())])?;
    let objective = Objective::for_target(&target);
    let meta = bake_meta(&target, &objective, &params, design, env!("CARGO_PKG_VERSION"));

    // 2. The bake, cancellable with Ctrl-C.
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
    let start = Instant::now();
    let baked = bake(lib, design, &objective, &params, meta, &CANCEL, |p| {
        if bar.length() != Some(p.total.max(1)) {
            bar.set_length(p.total.max(1));
        }
        bar.set_position(p.done.min(p.total));
        bar.set_message(format!("column {}", p.column));
    });
    bar.finish_and_clear();
    let lut = match baked {
        Ok(lut) => lut,
        Err(BakeError::Cancelled) => {
            bail!("bake cancelled (Ctrl-C); no table written to {}", args.output.display())
        }
        Err(e) => return Err(e).with_context(|| format!("baking --target {}", target.to_text())),
    };
    let seconds = start.elapsed().as_secs_f64();

    // 3. The file, only now.
    outputs.write("-o", |p| Ok(write_lut(p, lib, &lut)?))?;
    let bytes = std::fs::metadata(&args.output)
        .map(|m| m.len())
        .with_context(|| args.output.display().to_string())?;
    let summary = serde_json::json!({
        "file": args.output.display().to_string(),
        "bytes": bytes,
        "rows": lut.rows(),
        "key": design.name(),
        "target": target.to_text(),
        "seconds": (seconds * 1e3).round() / 1e3,
        "seed": args.seed,
    });
    if args.json {
        print_object(&summary, true);
    } else {
        println!(
            "baked {} ({bytes} bytes, {} rows, key {}, target {}) in {seconds:.1} s",
            args.output.display(),
            lut.rows(),
            design.name(),
            target.to_text()
        );
    }
    Ok(())
}

/// The progress bar on stderr: fraction of the bake's work, elapsed time and ETA (hidden when
/// stderr is not a terminal).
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

//! `trihex optimize`: runs one of the point-set optimizers alone on the unit torus (Gaussian
//! blue noise, Lloyd relaxation, or pair-correlation matching of a spectrum target), to produce
//! reference point sets to compare with the tile sampler's output.
//!
//! Every optimizer starts from white noise (`trihex::baseline::white_noise` with the seed), so
//! `--iterations 0` writes that white noise: the control. The target, the count and the output
//! path are checked before the optimization (`Outputs::check`), so a typo fails in
//! milliseconds; the point file is written atomically. The result is a pure function of the
//! target, N, the iterations and the seed: the same command gives byte-identical files.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use trihex::DVec2;
use trihex::baseline::white_noise;
use trihex::optimize::{GbnParams, LloydParams, PcfParams, Target, TargetError};
use trihex::optimize::{gbn_points, lloyd, match_spectrum};

use super::output::write_xy;
use super::outputs::Outputs;
use super::print_object;

/// Largest point count of `gbn` and the spectrum targets (O(N) per iteration).
pub const MAX_POINTS: usize = 4_000_000;

/// Largest point count of `lloyd` (a Delaunay triangulation of N points and their periodic
/// copies per iteration, on one thread).
pub const MAX_LLOYD_POINTS: usize = 1_000_000;

/// Largest accepted `--iterations`.
pub const MAX_ITERATIONS: usize = 100_000;

/// Arguments of `trihex optimize`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Targets (frequencies ν in f/√N, white noise has power 1): `gbn` (Gaussian \
    blue noise, 200 iterations), `lloyd` (Lloyd relaxation to a centroidal Voronoi tessellation, \
    50 iterations), or a spectrum matched by pair correlation (200 iterations): `step:NU0` (power \
    0 below ν0, 1 above; ν0 ≤ 0.5639), `peak:NU0,HEIGHT,WIDTH` (power 0 below ν0, a Gaussian \
    peak of HEIGHT and WIDTH at ν0 decaying to 1), `curve:FILE.csv` (a radial curve CSV as the \
    spectrum curves).\n\nEvery optimizer starts from the white noise of `trihex baseline white` \
    with the same seed; `--iterations 0` writes it unchanged (the control).")]
pub struct Args {
    /// The optimizer or spectrum target: `gbn`, `lloyd`, `step:NU0`, `peak:NU0,HEIGHT,WIDTH` or
    /// `curve:FILE.csv`.
    #[arg(value_name = "TARGET")]
    target: String,
    /// Number of points (2 to 4 000 000; `lloyd`: 3 to 1 000 000).
    #[arg(short = 'n', long = "count", value_name = "N", value_parser = super::count_arg::parse_count)]
    count: usize,
    /// Output point file: CSV (`x,y`), or the binary format when the name ends in `.thp`.
    #[arg(short = 'o', long = "output", value_name = "OUT.csv")]
    output: PathBuf,
    /// Seed of the white noise the optimizer starts from.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Iterations, overriding the optimizer's default (gbn 200, lloyd 50, spectrum targets
    /// 200); 0 writes the starting white noise (the control).
    #[arg(long, value_name = "K")]
    iterations: Option<usize>,
    /// `gbn` only: the Gaussian kernel width σ in mean point spacings (σ·√N), in [0.1, 2].
    /// Default 0.7; wider kernels order the points more (a taller radial peak).
    #[arg(long, value_name = "SIGMA")]
    gbn_sigma: Option<f64>,
    /// Print the summary as one JSON object (keys file, points, optimizer, target, iterations,
    /// seed, seconds, and sigma for gbn) instead of one line.
    #[arg(long)]
    json: bool,
}

/// What to run, parsed from TARGET.
enum Job {
    /// Gaussian blue noise.
    Gbn,
    /// Lloyd relaxation.
    Lloyd,
    /// Pair-correlation matching of a spectrum target.
    Match(Target),
}

impl Job {
    /// Parses TARGET: `lloyd`, or a text form of [`Target::parse`].
    fn parse(text: &str) -> Result<Job> {
        if text.trim().eq_ignore_ascii_case("lloyd") {
            return Ok(Job::Lloyd);
        }
        match Target::parse(text) {
            Ok(Target::Gbn) => Ok(Job::Gbn),
            Ok(target) => Ok(Job::Match(target)),
            Err(TargetError::Unknown(t)) => bail!(
                "unknown target {t:?}: expected gbn, lloyd, step:NU0, peak:NU0,HEIGHT,WIDTH or \
                 curve:FILE.csv"
            ),
            Err(e) => Err(e).with_context(|| format!("target {}", text.trim())),
        }
    }

    /// The optimizer's name in the summary.
    fn optimizer(&self) -> &'static str {
        match self {
            Job::Gbn => "gbn",
            Job::Lloyd => "lloyd",
            Job::Match(_) => "pcf-match",
        }
    }

    /// The target's text form in the summary.
    fn target(&self) -> String {
        match self {
            Job::Gbn => "gbn".into(),
            Job::Lloyd => "lloyd".into(),
            Job::Match(target) => target.to_text(),
        }
    }

    /// The optimizer's default iteration count.
    fn default_iterations(&self) -> usize {
        match self {
            Job::Gbn => GbnParams::default().iterations,
            Job::Lloyd => LloydParams::default().iterations,
            Job::Match(_) => PcfParams::default().iterations,
        }
    }

    /// The accepted point counts.
    fn count_range(&self) -> (usize, usize) {
        match self {
            Job::Lloyd => (trihex::optimize::lloyd::MIN_POINTS, MAX_LLOYD_POINTS),
            _ => (2, MAX_POINTS),
        }
    }
}

/// Runs `trihex optimize`.
pub fn run(args: &Args) -> Result<()> {
    // 1. Every argument and the output path, before the optimization.
    let job = Job::parse(&args.target)?;
    let (lo, hi) = job.count_range();
    if !(lo..=hi).contains(&args.count) {
        bail!("-n {}: {} needs between {lo} and {hi} points", args.count, job.optimizer());
    }
    let iterations = args.iterations.unwrap_or_else(|| job.default_iterations());
    if iterations > MAX_ITERATIONS {
        bail!("--iterations {iterations}: at most {MAX_ITERATIONS}");
    }
    let sigma_factor = match (&job, args.gbn_sigma) {
        (_, None) => GbnParams::default().sigma_factor,
        (Job::Gbn, Some(s)) if (0.1..=2.0).contains(&s) => s,
        (Job::Gbn, Some(s)) => bail!("--gbn-sigma {s}: must be in [0.1, 2] mean spacings"),
        (_, Some(_)) => bail!("--gbn-sigma is for the gbn optimizer only (target {})", args.target),
    };
    let mut outputs = Outputs::check(vec![("-o", args.output.clone())])?;

    // 2. The optimization, from white noise.
    let n = args.count;
    let start = Instant::now();
    let points: Vec<DVec2> = match &job {
        Job::Gbn => {
            gbn_points(n, args.seed, &GbnParams { iterations, sigma_factor, ..GbnParams::default() })?
        }
        Job::Lloyd => lloyd(&white_noise(n, args.seed), &LloydParams { iterations })?,
        Job::Match(target) => {
            let defaults = PcfParams::default();
            // The pair cutoff must stay within half the torus: c/√N ≤ 1/2 (small N only).
            let cutoff = defaults.cutoff.min(0.5 * (n as f64).sqrt());
            let params = PcfParams { iterations, seed: args.seed, cutoff, ..defaults };
            match_spectrum(&white_noise(n, args.seed), target, params)
                .with_context(|| format!("matching target {}", target.to_text()))?
        }
    };
    let seconds = start.elapsed().as_secs_f64();

    // 3. The file, only now.
    outputs.write("-o", |p| write_xy(p, &points))?;
    let mut summary = serde_json::json!({
        "file": args.output.display().to_string(),
        "points": points.len(),
        "optimizer": job.optimizer(),
        "target": job.target(),
        "iterations": iterations,
        "seed": args.seed,
        "seconds": (seconds * 1e3).round() / 1e3,
    });
    if matches!(job, Job::Gbn) {
        summary["sigma"] = serde_json::json!(sigma_factor);
    }
    if args.json {
        print_object(&summary, true);
    } else {
        println!(
            "optimized {} points ({}, target {}, {iterations} iterations, seed {}) to {} in {seconds:.2} s",
            points.len(),
            job.optimizer(),
            job.target(),
            args.seed,
            args.output.display()
        );
    }
    Ok(())
}

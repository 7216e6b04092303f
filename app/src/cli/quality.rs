//! `trihex quality`: a table's spectrum over the counts users meet, against no table
//! (`trihex::lut::sweep`, issue 35's targets).

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::json;
use trihex::lut::sweep::{
    self, BlueTargets, GbnReference, StepTargets, SweepRow, SweepSource, log_counts, realization_seed,
    rho_counts,
};
use trihex::sampling::{MAX_COUNT, Sampler};

use super::lut_args;
use super::tiling_args::TilingArgs;
use crate::plot;

/// Arguments of `trihex quality`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The table measured: a shipped one (`blue`, `step`), a table file (.thl), or `none`.
    /// `none` (the centroids of `trihex sample --lut none`) is measured beside it in the same
    /// run.
    #[arg(long, value_name = "blue|step|none|FILE.thl", default_value = lut_args::DEFAULT)]
    lut: String,
    /// Smallest count of the log sweep.
    #[arg(long, value_name = "N", default_value_t = 1e3)]
    from: f64,
    /// Largest count of the log sweep.
    #[arg(long, value_name = "N", default_value_t = 1e6)]
    to: f64,
    /// Counts of the log sweep (log-spaced from --from to --to, both included).
    #[arg(long, value_name = "K", default_value_t = 48)]
    steps: usize,
    /// Sweep ρ (samples per parent tile) from 1 to λ in steps of --rho-step at parent level
    /// --level instead of a log sweep of counts.
    #[arg(long, conflicts_with_all = ["from", "to", "steps"])]
    by_rho: bool,
    /// The parents' level of --by-rho (3: ρ = 1 is about 1 753 samples of the unit square).
    #[arg(long, value_name = "L", default_value_t = 3, requires = "by_rho")]
    level: u32,
    /// The step of ρ in --by-rho.
    #[arg(long, value_name = "DRHO", default_value_t = 0.25, requires = "by_rho")]
    rho_step: f64,
    /// The largest ρ of --by-rho (default λ).
    #[arg(long, value_name = "RHO", requires = "by_rho")]
    rho_to: Option<f64>,
    /// Realizations per count (root seeds derived from --seed).
    #[arg(long, value_name = "S", default_value_t = 3)]
    seeds: usize,
    /// Base seed of the realizations.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// How parents move between two columns of the table (default: the table's own, as
    /// `trihex sample`).
    #[arg(long, value_enum)]
    transition: Option<lut_args::TransitionArg>,
    /// Worker threads (0: all cores). The figures are the same for every count.
    #[arg(long, value_name = "T", default_value_t = 0)]
    threads: usize,
    /// Write every row (one per count and table) to this CSV file.
    #[arg(long, value_name = "OUT.csv")]
    csv: Option<PathBuf>,
    /// Plot the figures against N (or ρ) with the target lines to this PNG file.
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
    /// Print the whole report as one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Exit with status 1 when the table misses a target at some count (its step bands for a
    /// step table, the blue-noise targets otherwise) or is worse than none.
    #[arg(long)]
    check: bool,
    #[command(flatten)]
    tiling: TilingArgs,
}

/// Largest count of a sweep: at 4·10⁶ points one count's periodogram and 2D amplitude map take
/// about 3 GB (they grow as N), well inside the machine's memory.
pub const MAX_SWEEP_COUNT: usize = 4_000_000;

/// The CSV header of `--csv`, in [`SweepRow`]'s field order (a contract: scripts read it).
pub const CSV_COLUMNS: [&str; 18] = [
    "table",
    "n_requested",
    "n",
    "level",
    "rho",
    "p_low",
    "peak",
    "peak_at",
    "peak_2d",
    "peak_2d_at",
    "peak_2d_off_ring",
    "aniso_mean_db",
    "nn_min",
    "nn_p1",
    "nn_p5",
    "gbn_peak_2d",
    "step_below",
    "step_above",
];

/// Runs `trihex quality`.
pub fn run(args: &Args) -> Result<()> {
    let lib = args.tiling.library()?;
    if !(1..=64).contains(&args.seeds) {
        bail!("--seeds {}: give 1 to 64 realizations per count", args.seeds);
    }
    let counts = if args.by_rho {
        if !(args.rho_step.is_finite() && args.rho_step >= 0.01 && args.rho_step <= 36.0) {
            bail!("--rho-step {}: must be a number in [0.01, 36]", args.rho_step);
        }
        if !(1..=8).contains(&args.level) {
            bail!("--level {}: the parents' level must be 1 to 8", args.level);
        }
        let lambda = f64::from(lib.subdivision().lambda());
        let to = args.rho_to.unwrap_or(lambda);
        if !(to.is_finite() && (1.0..=lambda).contains(&to)) {
            bail!("--rho-to {to}: must be in [1, λ = {lambda}]");
        }
        rho_counts(&Sampler::new(lib)?, args.level, args.rho_step, to)
    } else {
        for (flag, v) in [("--from", args.from), ("--to", args.to)] {
            if !(16.0..=MAX_SWEEP_COUNT as f64).contains(&v) {
                bail!(
                    "{flag} {v}: counts must be in [16, 4·10⁶] (the spectra of larger sets need more memory than a sweep should take)"
                );
            }
        }
        if args.from > args.to {
            bail!("--from {} is above --to {}", args.from, args.to);
        }
        if !(1..=1000).contains(&args.steps) {
            bail!("--steps {}: give 1 to 1000 counts", args.steps);
        }
        log_counts(args.from, args.to, args.steps)
    };
    if let Some(&n) = counts.iter().find(|&&n| n == 0 || n > MAX_COUNT.min(MAX_SWEEP_COUNT)) {
        bail!("count {n} is out of range (1 to 4·10⁶): lower --to, or --level or --rho-to with --by-rho");
    }
    let table = lut_args::resolve(&args.lut, lib)?;
    // A step table is checked against its step bands, any other against the blue-noise targets.
    let step_nu0 = lut_args::step_nu0(&args.lut, lib)?;
    let measured_none = lut_args::is_none(&args.lut);
    let name = if measured_none { lut_args::NONE.to_string() } else { args.lut.clone() };
    let transition = args.transition.map(lut_args::TransitionArg::transition);
    let seeds: Vec<u64> = (0..args.seeds).map(|i| realization_seed(args.seed, i)).collect();
    let pool = rayon::ThreadPoolBuilder::new().num_threads(args.threads).build().context("thread pool")?;
    let start = Instant::now();
    let (rows, reference) = pool.install(|| -> Result<(Vec<SweepRow>, GbnReference)> {
        let sampler = Sampler::new(lib)?;
        let reference = GbnReference::measure(&seeds).context("the GBN optimizer's reference")?;
        let mut rows = Vec::with_capacity(2 * counts.len());
        for (i, &n) in counts.iter().enumerate() {
            let mut sources = Vec::with_capacity(2);
            if !measured_none {
                sources.push((name.as_str(), SweepSource::Table(table.as_ref(), transition)));
            }
            sources.push((lut_args::NONE, SweepSource::Centroids));
            for (label, source) in sources {
                let row = sweep::measure(&sampler, source, label, n, &seeds, step_nu0)
                    .with_context(|| format!("{label} at N = {n}"))?;
                rows.push(row);
            }
            eprint!("\r{}/{} counts ({:.0} s)", i + 1, counts.len(), start.elapsed().as_secs_f64());
        }
        eprintln!();
        Ok((rows, reference))
    })?;

    let (targets, step_targets) = (BlueTargets::default(), StepTargets::default());
    let misses: Vec<serde_json::Value> = rows
        .iter()
        .filter(|r| r.table == name)
        .filter_map(|r| {
            let m = sweep::misses(r, step_nu0, &reference);
            (!m.is_empty()).then(|| json!({"n_requested": r.n_requested, "rho": r.rho, "misses": m}))
        })
        .collect();
    // Counts where the table is worse than no table on a figure both report.
    let worse_than_none: Vec<serde_json::Value> = rows
        .chunks(2)
        .filter(|pair| pair.len() == 2 && pair[0].table == name && !measured_none)
        .filter_map(|pair| {
            let w = sweep::worse_than_none(&pair[0], &pair[1]);
            (!w.is_empty()).then(|| json!({"n_requested": pair[0].n_requested, "worse": w}))
        })
        .collect();

    if let Some(path) = &args.csv {
        let lines: Vec<Vec<String>> = rows.iter().map(|r| csv_line(r, reference.peak_2d_at(r.n))).collect();
        write_csv(path, &lines).with_context(|| format!("--csv {}", path.display()))?;
    }
    if let Some(path) = &args.png {
        let title = format!(
            "{} against none, {} seed(s){}",
            name,
            args.seeds,
            if args.by_rho { format!(", level {}", args.level) } else { String::new() }
        );
        plot::quality_png(path, &title, &rows, &name, &reference, &targets, args.by_rho)
            .with_context(|| format!("{}", path.display()))?;
    }
    let report = json!({
        "table": name,
        "by_rho": args.by_rho,
        "seeds": args.seeds,
        "counts": counts.len(),
        "gbn_peak_2d_sqrt_n": reference.amplitude_sqrt_n,
        "targets": targets,
        "step_nu0": step_nu0,
        "step_targets": step_targets,
        "misses": misses,
        "worse_than_none": worse_than_none,
        "seconds": start.elapsed().as_secs_f64(),
        "rows": rows,
    });
    if args.json {
        println!("{report}");
    } else {
        print_table(&rows, &reference);
        println!(
            "{}: {} of {} counts miss a {} target; worse than none at {}",
            name,
            misses.len(),
            counts.len(),
            if step_nu0.is_some() { "step" } else { "blue-noise" },
            worse_than_none.len()
        );
    }
    if args.check && !(misses.is_empty() && worse_than_none.is_empty()) {
        std::process::exit(1);
    }
    Ok(())
}

/// Writes the header and `lines` as CSV at `path`, atomically (through a temporary file).
fn write_csv(path: &std::path::Path, lines: &[Vec<String>]) -> std::io::Result<()> {
    use std::io::Write;
    trihex::atomic_write::write_atomically(path, |f| {
        writeln!(f, "{}", CSV_COLUMNS.join(","))?;
        for line in lines {
            writeln!(f, "{}", line.join(","))?;
        }
        Ok(())
    })
}

/// One CSV line of `row` in [`CSV_COLUMNS`] order.
fn csv_line(row: &SweepRow, gbn_peak_2d: f64) -> Vec<String> {
    let f = |v: f64| format!("{v:.6}");
    vec![
        row.table.clone(),
        row.n_requested.to_string(),
        format!("{:.1}", row.n),
        row.level.to_string(),
        f(row.rho),
        f(row.p_low),
        f(row.peak),
        f(row.peak_at),
        f(row.peak_2d),
        f(row.peak_2d_at),
        f(row.peak_2d_off_ring),
        row.aniso_mean_db.map_or(String::new(), f),
        f(row.nn_min),
        f(row.nn_p1),
        f(row.nn_p5),
        f(gbn_peak_2d),
        row.step_below.map_or(String::new(), f),
        row.step_above.map_or(String::new(), f),
    ]
}

/// The rows as an aligned table on stdout.
fn print_table(rows: &[SweepRow], reference: &GbnReference) {
    println!(
        "{:<8} {:>9} {:>3} {:>6} {:>7} {:>5} {:>5} {:>7} {:>7} {:>7} {:>6} {:>5} {:>5} {:>5}",
        "table",
        "N",
        "lvl",
        "rho",
        "P_low",
        "peak",
        "at",
        "2D",
        "2D_gbn",
        "offring",
        "aniso",
        "nnmin",
        "nnp1",
        "nnp5"
    );
    for r in rows {
        println!(
            "{:<8} {:>9} {:>3} {:>6.2} {:>7.4} {:>5.2} {:>5.2} {:>7.4} {:>7.4} {:>7.4} {:>6} {:>5.2} {:>5.2} {:>5.2}",
            r.table.chars().take(8).collect::<String>(),
            r.n_requested,
            r.level,
            r.rho,
            r.p_low,
            r.peak,
            r.peak_at,
            r.peak_2d,
            reference.peak_2d_at(r.n),
            r.peak_2d_off_ring,
            r.aniso_mean_db.map_or("-".to_string(), |a| format!("{a:+.2}")),
            r.nn_min,
            r.nn_p1,
            r.nn_p5
        );
    }
}

//! `trihex spectrum`: METRICS.md §1 numbers, the radial curve as CSV, and a PNG plot.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use trihex::points::Domain;
use trihex::spectrum::{self, Method, RadialCurve, SpectrumOptions};

use super::input::{Window, points_in_domain};
use crate::plot;

/// How the periodogram is evaluated.
#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum MethodArg {
    /// The exact DFT at integer frequencies.
    Exact,
    /// Gridding + FFT (non-uniform FFT), for large point sets.
    Fast,
    /// Exact when it is affordable, fast otherwise.
    Auto,
}

/// Arguments of `trihex spectrum`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// Point files (CSV with an `x,y` header, or binary); several are averaged as realizations.
    /// Points must lie in the unit square [0, 1)² unless --window is given.
    #[arg(required = true, value_name = "FILE")]
    files: Vec<PathBuf>,
    /// Print the scalars as one JSON object on stdout.
    #[arg(long)]
    json: bool,
    /// Write the radial curve (`f_over_sqrtN,radial_mean_power,anisotropy_db`) to this CSV file.
    #[arg(long, value_name = "CURVE.csv")]
    csv: Option<PathBuf>,
    /// Plot radial power and anisotropy to this PNG file.
    #[arg(long, value_name = "PLOT.png")]
    png: Option<PathBuf>,
    /// Plot the 2D Hann-tapered amplitude over |k| ≤ 3√N (log scale, DC = 1) to this PNG, with
    /// the peak-amplitude shell 3 < |k| ≤ 3√N drawn and every peak ≥ --mark circled.
    #[arg(long, value_name = "PLOT.png")]
    png2d: Option<PathBuf>,
    /// Peak amplitude that --png2d circles (0.1: the supplement's marks).
    #[arg(long, value_name = "A", default_value_t = 0.1)]
    mark: f64,
    /// Reference curves to overlay in the PNG (CSV files such as shared/reference/spectra/*.csv).
    #[arg(long = "ref", value_name = "FILE.csv")]
    refs: Vec<PathBuf>,
    /// Largest frequency evaluated, in f/√N (the disk |k| ≤ ceil(F·√N)).
    #[arg(long, value_name = "F", default_value_t = 5.0)]
    fmax: f64,
    /// How the periodogram is evaluated.
    #[arg(long, value_enum, default_value_t = MethodArg::Auto)]
    method: MethodArg,
    /// Analyse only the points in the square window [X0, X0+W) × [Y0, Y0+W), rescaled to the unit
    /// square.
    #[arg(long, num_args = 3, value_names = ["X0", "Y0", "W"], allow_negative_numbers = true)]
    window: Option<Vec<f64>>,
}

/// Runs `trihex spectrum`.
pub fn run(args: &Args) -> Result<()> {
    if !(args.mark.is_finite() && args.mark > 0.0 && args.mark <= 1.0) {
        bail!("--mark {}: must be a peak amplitude in (0, 1]", args.mark);
    }
    if !(args.fmax.is_finite() && args.fmax > 0.0 && args.fmax <= 64.0) {
        bail!("--fmax {}: must be a number in (0, 64] (frequencies in f/√N)", args.fmax);
    }
    let window = args.window.as_deref().map(Window::from_values).transpose()?;
    let mut sets = Vec::with_capacity(args.files.len());
    for path in &args.files {
        let points = match window {
            Some(w) => {
                let all = trihex::points::read_points(path)?;
                let cut = w.cut(&all);
                if cut.is_empty() {
                    bail!("{}: no points inside the window", path.display());
                }
                cut
            }
            None => points_in_domain(path, Domain::UNIT)?,
        };
        if points.len() < 2 {
            bail!("{}: a spectrum needs at least 2 points, found {}", path.display(), points.len());
        }
        sets.push(points);
    }
    // Load reference curves before the (possibly long) analysis, so a typo fails fast.
    let refs = args.refs.iter().map(|p| spectrum::read_curve_csv(p)).collect::<Result<Vec<_>, _>>()?;

    let views: Vec<&[trihex::DVec2]> = sets.iter().map(Vec::as_slice).collect();
    let method = match args.method {
        MethodArg::Exact => Method::Exact,
        MethodArg::Fast => Method::Fast,
        MethodArg::Auto => Method::Auto,
    };
    let options = SpectrumOptions { fmax: args.fmax, method, ..SpectrumOptions::default() };
    let report = spectrum::analyze(&views, &options);
    let curve = RadialCurve {
        label: "this set".into(),
        f_over_sqrt_n: report.radial.f_over_sqrt_n.clone(),
        power: report.radial.power.clone(),
        anisotropy_db: report.radial.anisotropy_db.clone(),
    };

    if let Some(path) = &args.csv {
        spectrum::write_curve_csv(path, &curve)?;
    }
    if let Some(path) = &args.png {
        let title = format!("N = {:.0}, {} realization(s)", report.summary.n, report.summary.realizations);
        plot::radial_png(path, &title, &curve, &refs).with_context(|| format!("{}", path.display()))?;
    }
    if let Some(path) = &args.png2d {
        let n = report.summary.n;
        let (lo, hi) = (spectrum::PEAK_K_LO, options.peak_k_hi_over_sqrt_n * n.sqrt());
        let map = spectrum::AmplitudeMap::new(&views, hi, method);
        let peaks = map.peaks_above(args.mark, lo, hi);
        let title = format!(
            "N = {n:.0}, {} realization(s): {} peak(s) ≥ {}, max {:.3} at {:.2}√N",
            report.summary.realizations,
            peaks.len(),
            args.mark,
            report.summary.max_peak_amplitude,
            report.summary.max_peak_at
        );
        plot::amplitude_png(path, &title, &map, &peaks, (lo, hi))
            .with_context(|| format!("{}", path.display()))?;
    }
    super::print_object(&serde_json::to_value(&report.summary)?, args.json);
    Ok(())
}

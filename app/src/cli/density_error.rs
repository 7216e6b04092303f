//! `trihex density-error`: how well a point set reproduces an image's density (METRICS.md §4).

use std::path::PathBuf;

use anyhow::{Result, bail};
use trihex::density::{ImageLimits, load_darkness};
use trihex::metrics;

use super::input::points_in_domain;

/// Arguments of `trihex density-error`.
#[derive(clap::Args, Debug)]
pub struct Args {
    /// The point file (CSV with an `x,y` header, or binary), in the image's domain
    /// [0, W/M) × [0, H/M), M = max(W, H), y up.
    #[arg(value_name = "FILE")]
    file: PathBuf,
    /// The image whose darkness is the target density.
    #[arg(long, value_name = "IMAGE")]
    density: PathBuf,
    /// Use brightness instead of darkness as the density.
    #[arg(long)]
    invert: bool,
    /// Cells along the longer side of the domain for the cell error.
    #[arg(long, value_name = "B", default_value_t = 32)]
    bins: usize,
    /// Also report PSNR and SSIM of the blurred sample image at these σ (in mean spacings).
    #[arg(long = "blur", value_name = "SIGMA", allow_negative_numbers = true)]
    blur: Vec<f64>,
    /// Print the result as one JSON object on stdout.
    #[arg(long)]
    json: bool,
}

/// Runs `trihex density-error`.
pub fn run(args: &Args) -> Result<()> {
    if args.bins == 0 || args.bins > 4096 {
        bail!("--bins {}: must be between 1 and 4096", args.bins);
    }
    if let Some(s) = args.blur.iter().find(|s| !(s.is_finite() && **s > 0.0 && **s <= 100.0)) {
        bail!("--blur {s}: σ must be in (0, 100] mean spacings");
    }
    let density = load_darkness(&args.density, args.invert, ImageLimits::default())?;
    let points = points_in_domain(&args.file, density.domain())?;
    let options = metrics::CellOptions { cells: args.bins, ..metrics::CellOptions::default() };
    let cells = metrics::cell_error_with(&points, &density, &options)?;
    let mut json = serde_json::to_value(cells)?;
    // Doubled dots: nearest-neighbour distances over the local d_max.
    let spacing = serde_json::to_value(metrics::local_spacing(&points, &density)?)?;
    if let (Some(out), Some(add)) = (json.as_object_mut(), spacing.as_object()) {
        out.extend(add.clone());
    }
    if !args.blur.is_empty() {
        let curve = metrics::blur_curve(&points, &density, &args.blur)?;
        json["blur"] = serde_json::to_value(&curve)?;
    }
    super::print_object(&json, args.json);
    Ok(())
}

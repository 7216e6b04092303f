//! `trihex bench --e2e`: the user's whole job, phase by phase (image → stipples on disk).
//!
//! For each image and N, in the process and on the all-threads pool (as `trihex sample` and
//! `stipple` run): decode (the image file to luminance), density (the default mapping and
//! the density pyramid), table (the offset table decoded as start-up decodes it: the shipped
//! `blue` from the embedded bytes, uncached, or `--lut FILE` read from disk), walk (the
//! sampler with that table), and the writers: CSV and `.thp` as `sample -o` writes them
//! (`x,y,radius,level,rank`), SVG as `stipple -o` writes circles (A4, 10 mm margin, 0.1 mm
//! dots), each to a temporary folder. Medians of `--reps` runs after one warm-up; the phases
//! of one case run round by round, so a busy spell hits them alike.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Serialize;
use trihex::density::{Density, DensityMapping, ImageDensity, ImageLimits, Luminance, load_luminance};
use trihex::export::{DotStyle, Page, SvgOptions, write_svg};
use trihex::lut::OffsetLut;
use trihex::points::{write_points_binary, write_points_csv};
use trihex::sampling::{Request, Sampler};
use trihex::tiling::RuleLibrary;

use super::timing::{median, timed};
use crate::cli::lut_args;
use crate::cli::sample::{SAMPLE_COLUMNS, sample_row};

/// The phases, in the order of the job and of the report's columns.
pub const PHASES: [&str; 7] = ["decode", "density", "table", "walk", "csv", "thp", "svg"];

/// One (image, N) case: the median of each phase, in milliseconds.
#[derive(Clone, Debug, Serialize)]
pub struct E2eRow {
    /// The image's file name.
    pub image: String,
    /// Its width and height in pixels.
    pub pixels: [usize; 2],
    /// The count asked for.
    pub n: usize,
    /// The points the walk produced.
    pub points: usize,
    /// Threads of the pool.
    pub threads: usize,
    /// Median wall time of each phase ([`PHASES`] order), milliseconds.
    pub decode_ms: f64,
    /// See [`E2eRow::decode_ms`].
    pub density_ms: f64,
    /// See [`E2eRow::decode_ms`].
    pub table_ms: f64,
    /// See [`E2eRow::decode_ms`].
    pub walk_ms: f64,
    /// See [`E2eRow::decode_ms`].
    pub csv_ms: f64,
    /// See [`E2eRow::decode_ms`].
    pub thp_ms: f64,
    /// See [`E2eRow::decode_ms`].
    pub svg_ms: f64,
    /// decode + density + table + walk + csv: image to a CSV point file, in process.
    pub to_csv_ms: f64,
    /// The walk's throughput, points per second.
    pub walk_points_per_s: f64,
}

impl E2eRow {
    /// The phases' medians in [`PHASES`] order, milliseconds.
    pub fn phases(&self) -> [f64; 7] {
        [self.decode_ms, self.density_ms, self.table_ms, self.walk_ms, self.csv_ms, self.thp_ms, self.svg_ms]
    }
}

/// The writers' folder under the system's temporary folder, removed with everything in it.
struct Scratch(PathBuf);

impl Scratch {
    fn new() -> Result<Scratch> {
        let dir = std::env::temp_dir().join(format!("trihex-bench-e2e-{}", std::process::id()));
        std::fs::create_dir_all(&dir).with_context(|| format!("{}", dir.display()))?;
        Ok(Scratch(dir))
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// The table the job reads: the shipped `blue`, or a file.
fn load_table(lut: &str, library: &RuleLibrary) -> Result<OffsetLut> {
    if lut_args::is_none(lut) {
        return Ok(trihex::lut::shipped::decode_uncached("blue", library)?);
    }
    if trihex::lut::shipped::names().iter().any(|n| n.eq_ignore_ascii_case(lut.trim())) {
        return Ok(trihex::lut::shipped::decode_uncached(lut, library)?);
    }
    trihex::lut::read_lut(Path::new(lut), library).with_context(|| format!("--lut {lut}"))
}

/// Times every phase of every (image, N) case.
pub fn run(
    images: &[PathBuf],
    sizes: &[usize],
    reps: usize,
    lut: &str,
    library: &'static RuleLibrary,
) -> Result<Vec<E2eRow>> {
    let dir = Scratch::new()?;
    let sampler = Sampler::new(library).context("sampler")?;
    let mapping = DensityMapping::default();
    let page = Page::parse("a4", 10.0)?;
    let threads = rayon::current_num_threads();
    let mut rows = Vec::new();
    for image in images {
        let name =
            image.file_name().map_or_else(|| image.display().to_string(), |n| n.to_string_lossy().into());
        for &n in sizes {
            let mut times = vec![Vec::new(); PHASES.len()];
            let mut points = 0;
            let mut pixels = [0, 0];
            for rep in 0..=reps {
                let (decode, (w, h, luminance)) = timed(|| {
                    load_luminance(image, Luminance::default(), ImageLimits::default())
                        .with_context(|| format!("{}", image.display()))
                })?;
                let (density_ms, density) =
                    timed(|| Ok(ImageDensity::from_luminance(w, h, luminance, &mapping)?))?;
                let (table_ms, table) = timed(|| load_table(lut, library))?;
                let (walk, sampling) = timed(|| Ok(sampler.sample(&density, &table, &Request::count(n))?))?;
                let samples = &sampling.samples;
                let columns = SAMPLE_COLUMNS;
                let fill = |i: usize, row: &mut [f64]| row.copy_from_slice(&sample_row(&samples[i]));
                let (csv, ()) =
                    timed(|| Ok(write_points_csv(&dir.0.join("p.csv"), &columns, samples.len(), fill)?))?;
                let (thp, ()) =
                    timed(|| Ok(write_points_binary(&dir.0.join("p.thp"), &columns, samples.len(), fill)?))?;
                let positions: Vec<_> = samples.iter().map(|s| s.position).collect();
                let radii = vec![0.1; positions.len()];
                let options = SvgOptions {
                    page,
                    domain: density.domain(),
                    style: DotStyle::Circle,
                    colour: "black".into(),
                    pen_mm: 0.3,
                    metadata: Vec::new(),
                    borders: None,
                };
                let (svg, _) = timed(|| Ok(write_svg(&dir.0.join("p.svg"), &positions, &radii, &options)?))?;
                if rep > 0 {
                    for (t, v) in times.iter_mut().zip([decode, density_ms, table_ms, walk, csv, thp, svg]) {
                        t.push(v);
                    }
                }
                points = samples.len();
                pixels = [w, h];
            }
            let m: Vec<f64> = times.iter().map(|t| median(t)).collect();
            rows.push(E2eRow {
                image: name.clone(),
                pixels,
                n,
                points,
                threads,
                decode_ms: m[0],
                density_ms: m[1],
                table_ms: m[2],
                walk_ms: m[3],
                csv_ms: m[4],
                thp_ms: m[5],
                svg_ms: m[6],
                to_csv_ms: m[0] + m[1] + m[2] + m[3] + m[4],
                walk_points_per_s: points as f64 / (m[3] * 1e-3),
            });
        }
    }
    Ok(rows)
}

/// The rows as a text table.
pub fn table(rows: &[E2eRow]) -> String {
    let mut out = format!(
        "{:<16} {:>9} {:>9} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>8} {:>10} {:>9}\n",
        "image",
        "pixels",
        "N",
        "decode",
        "density",
        "table",
        "walk",
        "csv",
        "thp",
        "svg",
        "to CSV",
        "walk M/s"
    );
    for r in rows {
        out.push_str(&format!(
            "{:<16} {:>9} {:>9} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>8.1} {:>10.1} {:>9.1}\n",
            r.image,
            format!("{}×{}", r.pixels[0], r.pixels[1]),
            r.n,
            r.decode_ms,
            r.density_ms,
            r.table_ms,
            r.walk_ms,
            r.csv_ms,
            r.thp_ms,
            r.svg_ms,
            r.to_csv_ms,
            r.walk_points_per_s / 1e6
        ));
    }
    out.push_str(&format!(
        "milliseconds, medians; {} thread(s); table: the offset table decoded as at start-up\n",
        rows.first().map_or(0, |r| r.threads)
    ));
    out
}

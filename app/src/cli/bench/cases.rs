//! The densities `trihex bench` samples: the uniform unit square, image files (with their
//! one-time build timed), and the large sparse case — an image in a corner block of a big,
//! otherwise white page — with its dense counterpart, the same image upscaled.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde::Serialize;
use trihex::density::{DensityGrid, DensityMapping, ImageDensity, ImageLimits, load_luminance};

use super::timing::median;

/// File name extensions (lower case) taken from an `--images` folder.
const IMAGE_EXTENSIONS: [&str; 7] = ["png", "jpg", "jpeg", "tif", "tiff", "bmp", "webp"];

/// Pixel count above which a build is timed once rather than `reps` times (each extra run
/// would hold another copy of a grid of 64 MiB or more).
const SINGLE_BUILD_PIXELS: usize = 1 << 24;

/// An image density to benchmark, with the f64 grid of the same values that the baselines
/// sample and the cell error compares against.
pub struct ImageCase {
    /// The name in the tables: the file stem (or a made-up name for built densities).
    pub name: String,
    /// The density the sampler reads.
    pub density: ImageDensity,
    /// The same pixel values as an f64 grid (row 0 at the top), for baselines and metrics;
    /// `None` for the sparse case, whose grid (2 GiB at 16384²) is not needed.
    pub grid: Option<DensityGrid>,
    /// How long building `density` took.
    pub build: Build,
}

/// The one-time cost of a density: block layout and max/sum pyramid
/// ([`ImageDensity::from_values`]; decoding and mapping the file are not included).
#[derive(Clone, Debug, Serialize)]
pub struct Build {
    /// The density's name.
    pub density: String,
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Timed builds the median is over.
    pub runs: usize,
    /// Median build time, milliseconds.
    pub build_ms: f64,
    /// Memory of the pyramid (base included), MiB.
    pub mip_mib: f64,
    /// Fraction of pixels with a positive value.
    pub nonzero_fraction: f64,
    /// The i.i.d. baseline's per-call setup (its alias table: `density_iid` with N = 1,
    /// one thread), milliseconds; filled in by the caller, `None` where iid is not run.
    pub iid_setup_ms: Option<f64>,
}

/// The image files named by `paths`: files as given, folders expanded to their image files
/// (by extension, sorted by name). Refuses a missing path and an empty result.
pub fn image_files(paths: &[PathBuf]) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for path in paths {
        if path.is_dir() {
            let mut found: Vec<PathBuf> = std::fs::read_dir(path)
                .with_context(|| format!("--images {}", path.display()))?
                .filter_map(|e| e.ok().map(|e| e.path()))
                .filter(|p| {
                    p.is_file()
                        && p.extension()
                            .and_then(|e| e.to_str())
                            .is_some_and(|e| IMAGE_EXTENSIONS.contains(&e.to_ascii_lowercase().as_str()))
                })
                .collect();
            if found.is_empty() {
                bail!(
                    "--images {}: the folder holds no image files ({})",
                    path.display(),
                    IMAGE_EXTENSIONS.join(", ")
                );
            }
            found.sort();
            files.extend(found);
        } else if path.is_file() {
            files.push(path.clone());
        } else {
            let cwd = std::env::current_dir().map(|d| d.display().to_string()).unwrap_or_default();
            bail!("--images {}: no such file or folder (relative to {cwd})", path.display());
        }
    }
    Ok(files)
}

/// Loads `path` with the default mapping (darkness 1 − Y, sRGB luma) and times its build
/// over `reps` runs.
pub fn load_image(path: &Path, reps: usize) -> Result<ImageCase> {
    let (w, h, luminance) = load_luminance(path, DensityMapping::default().luminance, ImageLimits::default())
        .with_context(|| format!("--images {}", path.display()))?;
    let mapping = DensityMapping::default();
    let values = luminance.iter().map(|&y| mapping.map(f64::from(y)) as f32).collect();
    let name =
        path.file_stem().map_or_else(|| path.display().to_string(), |s| s.to_string_lossy().into_owned());
    built(name, w, h, values, reps, true)
}

/// `src` stretched to `side`×`side` pixels by nearest neighbour (exact pixel replication
/// when `side` is a multiple of a square source's side).
pub fn upscaled(src: &ImageDensity, side: usize) -> Vec<f32> {
    let (w, h) = (src.width(), src.height());
    let mut values = Vec::with_capacity(side * side);
    for row in 0..side {
        let line = &src.mip().base()[row * h / side * w..][..w];
        values.extend((0..side).map(|col| line[col * w / side]));
    }
    values
}

/// A `side`×`side` page that is 0 except for a square block in its top-left corner
/// covering `fraction` of the area (side ⌊side·√fraction⌉ pixels), holding `src` stretched
/// to the block by nearest neighbour.
pub fn sparse(src: &ImageDensity, side: usize, fraction: f64) -> Vec<f32> {
    let block = ((side as f64 * fraction.sqrt()).round() as usize).clamp(1, side);
    let inner = upscaled(src, block);
    let mut values = vec![0f32; side * side];
    for (row, line) in inner.chunks_exact(block).enumerate() {
        values[row * side..][..block].copy_from_slice(line);
    }
    values
}

/// Builds the density of `values` (W×H, row 0 at the top), timing [`ImageDensity::from_values`]
/// `reps` times (once for grids above [`SINGLE_BUILD_PIXELS`]); with `with_grid`, also keeps
/// the values as an f64 grid.
pub fn built(
    name: String,
    width: usize,
    height: usize,
    values: Vec<f32>,
    reps: usize,
    with_grid: bool,
) -> Result<ImageCase> {
    let runs = if width * height > SINGLE_BUILD_PIXELS { 1 } else { reps.max(1) };
    let nonzero = values.iter().filter(|&&v| v > 0.0).count() as f64 / values.len().max(1) as f64;
    let grid = if with_grid {
        Some(
            DensityGrid::new(width, height, values.iter().map(|&v| f64::from(v)).collect())
                .context(name.clone())?,
        )
    } else {
        None
    };
    let mut ms = Vec::with_capacity(runs);
    let mut values = Some(values);
    let mut density = None;
    for run in 0..runs {
        let input = if run + 1 == runs {
            values.take().unwrap_or_default()
        } else {
            values.clone().unwrap_or_default()
        };
        drop(density.take());
        let start = Instant::now();
        let d = ImageDensity::from_values(width, height, input).with_context(|| name.clone())?;
        ms.push(start.elapsed().as_secs_f64() * 1e3);
        density = Some(d);
    }
    let density = density.context("no build ran")?;
    let build = Build {
        density: name.clone(),
        width,
        height,
        runs,
        build_ms: median(&ms),
        mip_mib: density.mip().memory_bytes() as f64 / f64::from(1u32 << 20),
        nonzero_fraction: nonzero,
        iid_setup_ms: None,
    };
    Ok(ImageCase { name, density, grid, build })
}

#[cfg(test)]
mod tests {
    use super::*;
    use trihex::DVec2;
    use trihex::density::Density;

    fn two_by_two() -> ImageDensity {
        ImageDensity::from_values(2, 2, vec![1.0, 2.0, 3.0, 4.0]).unwrap()
    }

    #[test]
    fn upscaling_replicates_pixels() {
        let v = upscaled(&two_by_two(), 4);
        assert_eq!(v, [1., 1., 2., 2., 1., 1., 2., 2., 3., 3., 4., 4., 3., 3., 4., 4.]);
    }

    #[test]
    fn the_sparse_page_holds_the_image_in_its_top_left_block() {
        // A quarter of the area: a 4×4 block of an 8×8 page.
        let v = sparse(&two_by_two(), 8, 0.25);
        let d = ImageDensity::from_values(8, 8, v.clone()).unwrap();
        assert_eq!(v.iter().filter(|&&x| x > 0.0).count(), 16);
        // Top-left (y up: high y, low x) holds the image's top-left pixel (value 1)...
        assert_eq!(d.value(DVec2::new(0.1, 0.9)), 1.0);
        assert_eq!(d.value(DVec2::new(0.4, 0.6)), 4.0);
        // ...and everything else is white.
        assert_eq!(d.value(DVec2::new(0.6, 0.9)), 0.0);
        assert_eq!(d.value(DVec2::new(0.1, 0.4)), 0.0);
        let case = built("s".into(), 8, 8, v, 3, false).unwrap();
        assert_eq!(case.build.nonzero_fraction, 0.25);
        assert_eq!(case.build.runs, 3);
        assert!(case.grid.is_none());
    }
}

//! One measurement of `trihex bench`: a method sampling a density to N points, timed with one
//! thread and with all threads, and the errors of its output (METRICS.md §1, §4, §5).

use anyhow::{Context, Result};
use trihex::DVec2;
use trihex::baseline::{density_iid, density_jittered};
use trihex::density::{Density, DensityGrid};
use trihex::metrics::cell_error;
use trihex::sampling::{Amount, CentroidOffsets, Request, SampleBuffers, Sampler, Threshold};
use trihex::spectrum::{
    ANISOTROPY_BAND, Method as SpectrumMethod, P_LOW_F_HI, anisotropy_stats, low_frequency_power,
    periodogram, radial_spectrum,
};

use super::report::Row;
use super::timing::{Timing, time_in_pool};
use crate::cli::input::Window;

/// The seed of every sampler and baseline (one realization; timing does not depend on it).
pub const SEED: u64 = 1;

/// Largest N whose spectrum is measured: the window of a 10⁶ set already takes seconds,
/// and of a 10⁷ set minutes.
pub const SPECTRUM_MAX_N: usize = 100_000;

/// The central window the spectrum is measured in, unit-square units: [0.25, 0.75)², a
/// quarter of the points, rescaled to the unit square (away from the square's edges).
const SPECTRUM_WINDOW: Window = Window { origin: DVec2::splat(0.25), side: 0.5 };

/// Largest frequency of the spectrum, in f/√N of the window's points: covers the anisotropy
/// band [0.5, 2.5]√N and P_low's f < 0.5√N (METRICS.md §1 asks for ≥ 2.5√N).
const SPECTRUM_FMAX: f64 = 3.0;

/// A sampling method of the table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// The tile sampler with [`Threshold::ChildPoint`] (no offset table: tile centroids).
    TrihexChildPoint,
    /// The tile sampler with [`Threshold::ParentMean`] (no offset table).
    TrihexParentMean,
    /// Independent samples of the density ([`density_iid`]): the white-noise baseline.
    Iid,
    /// Stratified jitter of the density ([`density_jittered`]).
    Jitter,
}

impl Method {
    /// Every method, in table order.
    pub const ALL: [Method; 4] =
        [Method::TrihexChildPoint, Method::TrihexParentMean, Method::Iid, Method::Jitter];

    /// The tile-sampler methods.
    pub const TRIHEX: [Method; 2] = [Method::TrihexChildPoint, Method::TrihexParentMean];

    /// The name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::TrihexChildPoint => "trihex-childpoint",
            Method::TrihexParentMean => "trihex-parentmean",
            Method::Iid => "iid",
            Method::Jitter => "jitter",
        }
    }

    fn threshold(self) -> Option<Threshold> {
        match self {
            Method::TrihexChildPoint => Some(Threshold::ChildPoint),
            Method::TrihexParentMean => Some(Threshold::ParentMean),
            Method::Iid | Method::Jitter => None,
        }
    }
}

/// Which error columns a density gets.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Errors {
    /// The uniform square: P_low and mean anisotropy in the central window (N ≤
    /// [`SPECTRUM_MAX_N`]).
    Spectrum,
    /// An image density: the cell count error (B = 32) against its grid.
    Cells,
    /// Timing only.
    None,
}

/// A density to sample: the sampler's view and the baselines' grid of the same values.
pub struct Target<'a, D: ?Sized> {
    /// The name in the tables.
    pub name: &'a str,
    /// What the tile sampler reads.
    pub density: &'a D,
    /// What the baselines sample and the cell error compares with (`None`: baselines and
    /// cell error are not run).
    pub grid: Option<&'a DensityGrid>,
    /// The error columns.
    pub errors: Errors,
}

/// What every measurement shares: the sampler, its offset table, the run counts.
pub struct Bench<'a> {
    /// The tile sampler of the library under test.
    pub sampler: Sampler<'a>,
    /// Tile centroids, no optimized offsets (`--lut none`).
    pub offsets: CentroidOffsets,
    /// Timed runs per measurement.
    pub reps: usize,
    /// Threads of the "all threads" pool.
    pub threads: usize,
}

impl Bench<'_> {
    /// Measures `method` on `target` at `n` points: times with one thread and with all,
    /// then the errors of the output (of the last run, seed [`SEED`]). `None` when the
    /// method needs a grid the target does not have.
    pub fn row<D: Density + ?Sized>(
        &self,
        method: Method,
        target: &Target<'_, D>,
        n: usize,
    ) -> Result<Option<Row>> {
        if method.threshold().is_none() && target.grid.is_none() {
            return Ok(None);
        }
        let what = || format!("{} on {} to N = {n}", method.name(), target.name);
        let (one, _) = self.time(method, target, n, 1).with_context(what)?;
        let (all, points) = if self.threads > 1 {
            self.time(method, target, n, self.threads).with_context(what)?
        } else {
            self.time(method, target, n, 1).with_context(what)?
        };
        let mut row = Row::new(method.name(), target.name, n, one, all);
        match target.errors {
            Errors::Cells => {
                if let (Some(grid), false) = (target.grid, points.is_empty()) {
                    let e = cell_error(&points, grid).with_context(what)?;
                    row.rel_l2 = Some(e.rel_l2);
                    row.error_ratio = Some(e.ratio);
                }
            }
            Errors::Spectrum if n <= SPECTRUM_MAX_N => {
                let (p_low, aniso) = window_spectrum(&points);
                row.p_low = p_low;
                row.aniso_mean_db = aniso;
            }
            Errors::Spectrum | Errors::None => {}
        }
        Ok(Some(row))
    }

    /// Median time of `method` in a pool of `threads`, and the points of its last run.
    fn time<D: Density + ?Sized>(
        &self,
        method: Method,
        target: &Target<'_, D>,
        n: usize,
        threads: usize,
    ) -> Result<(Timing, Vec<DVec2>)> {
        match (method.threshold(), target.grid) {
            (Some(threshold), _) => {
                let request = Request { amount: Amount::Count(n), region: None, threshold, seed: SEED };
                let mut buffers = SampleBuffers::default();
                let (ms, points) = time_in_pool(threads, self.reps, || {
                    self.sampler.sample_into(target.density, &self.offsets, &request, &mut buffers)?;
                    Ok(buffers.samples.len())
                })?;
                Ok((Timing { median_ms: ms, points }, buffers.samples.iter().map(|s| s.position).collect()))
            }
            (None, Some(grid)) => {
                let sample = if method == Method::Iid { density_iid } else { density_jittered };
                let (ms, out) = time_in_pool(threads, self.reps, || Ok(sample(grid, n, SEED)?))?;
                Ok((Timing { median_ms: ms, points: out.len() }, out))
            }
            (None, None) => unreachable!("checked by `row`"),
        }
    }
}

/// The baselines' per-call setup on `grid` (the alias table of [`density_iid`], timed as a
/// 1-point sampling with one thread), milliseconds.
pub fn iid_setup_ms(grid: &DensityGrid, reps: usize) -> Result<f64> {
    Ok(time_in_pool(1, reps, || Ok(density_iid(grid, 1, SEED)?))?.0)
}

/// P_low and the mean anisotropy (dB) of `points` (unit square) in [`SPECTRUM_WINDOW`], one
/// realization; `None` when fewer than 2 points fall inside.
fn window_spectrum(points: &[DVec2]) -> (Option<f64>, Option<f64>) {
    let cut = SPECTRUM_WINDOW.cut(points);
    if cut.len() < 2 {
        return (None, None);
    }
    let kmax = (SPECTRUM_FMAX * (cut.len() as f64).sqrt()).ceil() as usize;
    let p = periodogram(&[&cut], kmax, SpectrumMethod::Auto);
    let radial = radial_spectrum(&p);
    let (aniso, _) = anisotropy_stats(&radial, ANISOTROPY_BAND.0, ANISOTROPY_BAND.1);
    let finite = |v: f64| v.is_finite().then_some(v);
    (finite(low_frequency_power(&radial, P_LOW_F_HI)), finite(aniso))
}

//! The measurements of `trihex bench`: [`Case`]s (a method sampling a density to N points),
//! timed together with one thread and with all threads, and the errors of their output
//! (METRICS.md §1, §4, §5).

use anyhow::{Context, Result, bail};
use trihex::DVec2;
use trihex::baseline::{DensitySampleError, density_iid, density_jittered};
use trihex::density::{Density, DensityGrid};
use trihex::metrics::cell_error;
use trihex::sampling::{CentroidOffsets, Request, SampleBuffers, Sampler, Threshold};
use trihex::spectrum::{
    ANISOTROPY_BAND, Method as SpectrumMethod, P_LOW_F_HI, anisotropy_stats, low_frequency_power,
    periodogram, radial_spectrum,
};

use super::lut::Lut;
use super::report::Row;
use super::timing::{Pool, Timing, median, timed};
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
    /// [`Method::TrihexChildPoint`] reading the run's offset table (`--lut`, `--lut-proxy`).
    TrihexChildPointLut,
    /// [`Method::TrihexParentMean`] reading the run's offset table.
    TrihexParentMeanLut,
}

impl Method {
    /// Every method, in table order.
    pub const ALL: [Method; 4] =
        [Method::TrihexChildPoint, Method::TrihexParentMean, Method::Iid, Method::Jitter];

    /// The tile-sampler methods.
    pub const TRIHEX: [Method; 2] = [Method::TrihexChildPoint, Method::TrihexParentMean];

    /// `methods`, each tile-sampler method followed by its with-table twin when `lut`.
    pub fn with_lut(methods: &[Method], lut: bool) -> Vec<Method> {
        methods
            .iter()
            .flat_map(|&m| {
                let twin = match m {
                    Method::TrihexChildPoint => Some(Method::TrihexChildPointLut),
                    Method::TrihexParentMean => Some(Method::TrihexParentMeanLut),
                    _ => None,
                };
                std::iter::once(m).chain(twin.filter(|_| lut))
            })
            .collect()
    }

    /// The same method without offset table, for a with-table method.
    pub fn without_lut(self) -> Option<Method> {
        match self {
            Method::TrihexChildPointLut => Some(Method::TrihexChildPoint),
            Method::TrihexParentMeanLut => Some(Method::TrihexParentMean),
            _ => None,
        }
    }

    /// The name in the tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::TrihexChildPoint => "trihex-childpoint",
            Method::TrihexParentMean => "trihex-parentmean",
            Method::Iid => "iid",
            Method::Jitter => "jitter",
            Method::TrihexChildPointLut => "trihex-childpoint+lut",
            Method::TrihexParentMeanLut => "trihex-parentmean+lut",
        }
    }

    fn threshold(self) -> Option<Threshold> {
        match self {
            Method::TrihexChildPoint | Method::TrihexChildPointLut => Some(Threshold::ChildPoint),
            Method::TrihexParentMean | Method::TrihexParentMeanLut => Some(Threshold::ParentMean),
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

/// One (method, density, N) to measure, with the memory it reuses across runs.
pub struct Case<'a, D: ?Sized> {
    method: Method,
    target: &'a Target<'a, D>,
    n: usize,
    state: State<'a>,
}

/// What a [`Case`] runs and keeps.
enum State<'a> {
    /// The tile sampler: its request and reused buffers.
    Tile(Request, SampleBuffers),
    /// A baseline on its grid, and its last output.
    Baseline(
        fn(&DensityGrid, usize, u64) -> Result<Vec<DVec2>, DensitySampleError>,
        &'a DensityGrid,
        Vec<DVec2>,
    ),
}

impl<'a, D: Density + ?Sized> Case<'a, D> {
    /// `method` on `target` at `n` points; `None` when the method needs a grid the target
    /// does not have.
    pub fn new(method: Method, target: &'a Target<'a, D>, n: usize) -> Option<Case<'a, D>> {
        let state = match (method.threshold(), target.grid) {
            (Some(threshold), _) => {
                State::Tile(Request { threshold, seed: SEED, ..Request::count(n) }, SampleBuffers::default())
            }
            (None, Some(grid)) => {
                let sample = if method == Method::Iid { density_iid } else { density_jittered };
                State::Baseline(sample, grid, Vec::new())
            }
            (None, None) => return None,
        };
        Some(Case { method, target, n, state })
    }

    /// Frees what the last run returned (not timed: the baselines allocate their output).
    fn reset(&mut self) {
        if let State::Baseline(_, _, out) = &mut self.state {
            *out = Vec::new();
        }
    }

    /// One run in `pool`; the number of points it produced.
    fn run(&mut self, bench: &Bench<'_>, pool: &rayon::ThreadPool) -> Result<usize> {
        let density = self.target.density;
        match &mut self.state {
            State::Tile(request, buffers) => {
                match (self.method.without_lut(), &bench.lut) {
                    (Some(_), Some(lut)) => pool.install(|| {
                        bench.sampler.sample_into(density, lut.table.as_ref(), request, buffers)
                    })?,
                    (Some(_), None) => bail!("{}: no offset table given", self.method.name()),
                    (None, _) => {
                        pool.install(|| bench.sampler.sample_into(density, &bench.offsets, request, buffers))?
                    }
                };
                Ok(buffers.samples.len())
            }
            State::Baseline(sample, grid, out) => {
                let n = self.n;
                *out = pool.install(|| sample(grid, n, SEED))?;
                Ok(out.len())
            }
        }
    }

    /// The points of the last run, in the density's domain units.
    fn points(&self) -> Vec<DVec2> {
        match &self.state {
            State::Tile(_, buffers) => buffers.samples.iter().map(|s| s.position).collect(),
            State::Baseline(_, _, out) => out.clone(),
        }
    }

    fn label(&self) -> String {
        format!("{} on {} to N = {}", self.method.name(), self.target.name, self.n)
    }
}

/// What every measurement shares: the sampler, its offset table, the pools, the run count.
pub struct Bench<'a> {
    /// The tile sampler of the library under test.
    pub sampler: Sampler<'a>,
    /// Tile centroids, no optimized offsets (`--lut none`).
    pub offsets: CentroidOffsets,
    /// The table of the `+lut` methods (`--lut FILE`, `--lut-proxy`), if any.
    pub lut: Option<Lut>,
    /// The pools: 1 thread first, then all threads (if more than 1).
    pub pools: Vec<Pool>,
    /// Timed runs per median.
    pub reps: usize,
}

impl Bench<'_> {
    /// Threads of the "all threads" pool.
    pub fn threads(&self) -> usize {
        self.pools.last().map_or(1, |p| p.threads)
    }

    /// Measures `cases` together: one untimed warm-up run of each in each pool, then `reps`
    /// rounds that run every case once in every pool, so load changes on a shared machine
    /// hit all cases alike and the ratios between them stay meaningful. Then the errors of
    /// each case's output (seed [`SEED`]). `progress` labels each case on stderr.
    pub fn rows<D: Density + ?Sized>(&self, cases: &mut [Case<'_, D>], progress: bool) -> Result<Vec<Row>> {
        for case in cases.iter_mut() {
            if progress {
                eprintln!("bench: {}", case.label());
            }
            for p in &self.pools {
                case.reset();
                case.run(self, &p.pool).with_context(|| case.label())?;
            }
        }
        let mut ms = vec![vec![Vec::with_capacity(self.reps); self.pools.len()]; cases.len()];
        let mut points = vec![0; cases.len()];
        for _ in 0..self.reps {
            for (i, case) in cases.iter_mut().enumerate() {
                for (j, p) in self.pools.iter().enumerate() {
                    case.reset();
                    let (t, count) = timed(|| case.run(self, &p.pool)).with_context(|| case.label())?;
                    ms[i][j].push(t);
                    points[i] = count;
                }
            }
        }
        cases
            .iter()
            .zip(ms)
            .zip(points)
            .map(|((case, ms), points)| {
                let timing = |j: usize| Timing { median_ms: median(&ms[j]), points };
                let mut row =
                    Row::new(case.method.name(), case.target.name, case.n, timing(0), timing(ms.len() - 1));
                case.fill_errors(&mut row).with_context(|| case.label())?;
                Ok(row)
            })
            .collect()
    }
}

impl<D: Density + ?Sized> Case<'_, D> {
    /// The error columns of the target's kind, from the last run's points.
    fn fill_errors(&self, row: &mut Row) -> Result<()> {
        match self.target.errors {
            Errors::Cells => {
                let points = self.points();
                if let (Some(grid), false) = (self.target.grid, points.is_empty()) {
                    let e = cell_error(&points, grid)?;
                    row.rel_l2 = Some(e.rel_l2);
                    row.error_ratio = Some(e.ratio);
                }
            }
            Errors::Spectrum if self.n <= SPECTRUM_MAX_N => {
                (row.p_low, row.aniso_mean_db) = window_spectrum(&self.points());
            }
            Errors::Spectrum | Errors::None => {}
        }
        Ok(())
    }
}

/// The baselines' per-call setup on `grid` (the alias table of [`density_iid`], timed as a
/// 1-point sampling in `pool`), median over `reps` runs, milliseconds.
pub fn iid_setup_ms(grid: &DensityGrid, pool: &rayon::ThreadPool, reps: usize) -> Result<f64> {
    let mut ms = Vec::with_capacity(reps);
    for _ in 0..reps.max(1) {
        ms.push(timed(|| Ok(pool.install(|| density_iid(grid, 1, SEED))?))?.0);
    }
    Ok(median(&ms))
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

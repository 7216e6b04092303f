//! Quality sweeps: the uniform unit square sampled through a table at many counts, each count
//! measured as METRICS.md §1 (issue 35's instrument, `trihex quality`).
//!
//! A table can be excellent at the integer rank ranges it was checked at and poor between
//! them, where parents mix two columns; users meet every count. A sweep samples the square
//! `trihex sample --count N` samples (a constant density through [`Sampler::sample`], the
//! default threshold and the table's own transition) at each N of a plan, for several root
//! seeds, and reports per N:
//!
//! - the Bartlett average over the seeds' periodograms: P_low, radial peak and its position;
//! - per seed, then the worst over seeds: the largest Hann-tapered 2D peak amplitude (on and
//!   off the blue-noise ring [`RING`]), the mean anisotropy over [0.5, 2.5]√N (single
//!   realizations, isotropic ≈ 0 dB), and the nearest-neighbour distances over d_max (min,
//!   1st and 5th percentile, points within [`EDGE_MARGIN`] of the square's edge left out,
//!   distances in the plane, not on the torus);
//! - ρ, the expected count per parent tile, and the parents' level.
//!
//! Every figure is deterministic for the same inputs whatever the thread count (the sampler's
//! and the spectrum's guarantees).

use serde::Serialize;

use crate::DVec2;
use crate::density::Procedural;
use crate::sampling::{OffsetTable, Request, SampleError, Sampler, Transition};
use crate::seed::splitmix64;
use crate::spectrum::{
    ANISOTROPY_BAND, AmplitudeMap, Method, P_LOW_F_HI, PEAK_K_LO, Periodogram, anisotropy_stats, band_power,
    d_max, low_frequency_power, max_peak_amplitude_with, nearest_rank_quantile, periodogram,
    planar_nearest_neighbor_distances, radial_peak, radial_spectrum,
};
use crate::tiling::traverse::tiles_per_unit_square;
use crate::tiling::{Root, UniformPlan, sample_centroids_with};

/// Largest frequency of a sweep's periodograms, f/√N: past the anisotropy band's 2.5.
pub const SWEEP_FMAX: f64 = 2.6;

/// Outer radius of the 2D peak search, f/√N (METRICS.md §1: 3 < |k| ≤ 3√N).
pub const PEAK_2D_HI: f64 = 3.0;

/// The blue-noise ring, f/√N: a 2D peak inside it is the spectrum's own peak, one outside it
/// is structure (issue 35: < 0.1 off the ring for N ≥ 4096).
pub const RING: (f64, f64) = (0.9, 1.25);

/// Points within this distance of the unit square's edge (unit-square units) are left out of
/// the nearest-neighbour statistics: their nearest neighbour may lie outside (METRICS.md §1, δ_p1).
pub const EDGE_MARGIN: f64 = 0.02;

/// Counts from which the mean anisotropy is reported (below, a single realization's annuli
/// hold too few frequencies for the dB figure to mean much; issue 35: N ≥ 10⁵).
pub const ANISOTROPY_FROM_N: usize = 100_000;

/// What is measured at one count of a sweep, for one table (see the [module docs](self)).
/// Field names are a JSON and CSV contract (`trihex quality`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SweepRow {
    /// The table's name.
    pub table: String,
    /// The requested count N.
    pub n_requested: usize,
    /// Mean count over the seeds.
    pub n: f64,
    /// Level of the parent tiles (their children are the samples).
    pub level: u32,
    /// Expected samples per parent tile, N·(area of a level tile), in [1, λ).
    pub rho: f64,
    /// Mean radial power below 0.5√N of the seed-averaged periodogram.
    pub p_low: f64,
    /// Highest annulus of the seed-averaged radial curve.
    pub peak: f64,
    /// Its centre, f/√N.
    pub peak_at: f64,
    /// Largest Hann-tapered 2D amplitude |F|/N over 3 < |k| ≤ 3√N, worst seed (DC = 1).
    pub peak_2d: f64,
    /// Its radius, f/√N.
    pub peak_2d_at: f64,
    /// Largest 2D amplitude outside the ring [`RING`], worst seed.
    pub peak_2d_off_ring: f64,
    /// Mean anisotropy over [0.5, 2.5]√N in dB, worst seed; None below [`ANISOTROPY_FROM_N`].
    pub aniso_mean_db: Option<f64>,
    /// Smallest nearest-neighbour distance / d_max, over all seeds.
    pub nn_min: f64,
    /// 1st-percentile nearest-neighbour distance / d_max, worst seed.
    pub nn_p1: f64,
    /// 5th-percentile nearest-neighbour distance / d_max, worst seed.
    pub nn_p5: f64,
    /// For a step target of edge ν0: the mean radial power below [`StepTargets::below`]·ν0
    /// (seed-averaged curve); None without a step target.
    pub step_below: Option<f64>,
    /// For a step target: the mean radial power from [`StepTargets::above`]·ν0 to
    /// [`SWEEP_FMAX`].
    pub step_above: Option<f64>,
}

/// The requested counts of a log sweep: `steps` counts log-spaced from `from` to `to`
/// inclusive, rounded (duplicates after rounding kept once). `steps` = 1 gives `from`.
pub fn log_counts(from: f64, to: f64, steps: usize) -> Vec<usize> {
    let mut out: Vec<usize> = (0..steps)
        .map(|i| {
            let t = if steps > 1 { i as f64 / (steps - 1) as f64 } else { 0.0 };
            (from.ln() + t * (to.ln() - from.ln())).exp().round() as usize
        })
        .collect();
    out.dedup();
    out
}

/// Level-`level` tiles per unit square of `sampler`'s tiling.
fn tiles_at(sampler: &Sampler<'_>, level: u32) -> f64 {
    let lib = sampler.library();
    tiles_per_unit_square(lib.subdivision().lambda(), lib.shapes().polyhexes().cell_count(), level)
}

/// The requested counts of a sweep by ρ at one parent level: ρ = 1, 1 + `step`, … up to
/// `to` (included when it is a whole number of steps; at most λ), N = round(ρ · tiles per
/// unit square at `level`).
pub fn rho_counts(sampler: &Sampler<'_>, level: u32, step: f64, to: f64) -> Vec<usize> {
    let lambda = f64::from(sampler.library().subdivision().lambda());
    let tiles = tiles_at(sampler, level);
    let steps = ((to.min(lambda) - 1.0).max(0.0) / step + 1e-9).floor() as usize;
    let mut out: Vec<usize> =
        (0..=steps).map(|i| ((1.0 + i as f64 * step) * tiles).round() as usize).collect();
    out.dedup();
    out
}

/// The parents' level and ρ of a uniform request for `n` samples of the unit square: the
/// shallowest level whose tiles expect fewer than λ samples each (where the sampler stops
/// descending), and that expectation.
pub fn level_and_rho(sampler: &Sampler<'_>, n: usize) -> (u32, f64) {
    let lambda = f64::from(sampler.library().subdivision().lambda());
    let mut level = 0;
    while n as f64 / tiles_at(sampler, level) >= lambda {
        level += 1;
    }
    (level, n as f64 / tiles_at(sampler, level))
}

/// The root seed of realization `i` of a sweep with base seed `seed`.
pub fn realization_seed(seed: u64, i: usize) -> u64 {
    splitmix64(seed.wrapping_add(i as u64))
}

/// Nearest-neighbour distances of `points` (unit square) in the plane
/// ([`planar_nearest_neighbor_distances`]), over d_max(N), of the points at least
/// [`EDGE_MARGIN`] inside the square, sorted ascending.
pub fn nn_over_dmax(points: &[DVec2]) -> Vec<f64> {
    let scale = 1.0 / d_max(points.len() as f64);
    let inside = |p: &DVec2| p.min_element() >= EDGE_MARGIN && p.max_element() <= 1.0 - EDGE_MARGIN;
    let mut out: Vec<f64> = planar_nearest_neighbor_distances(points)
        .into_iter()
        .zip(points)
        .filter(|(_, p)| inside(p))
        .map(|(d, _)| d * scale)
        .collect();
    out.sort_by(f64::total_cmp);
    out
}

/// What a sweep samples through: a table, or none (`trihex sample --lut none`: every tile
/// centroid of one full level in a centred zoom, [`UniformPlan::new`]).
#[derive(Clone, Copy)]
pub enum SweepSource<'t> {
    /// Adaptive samples of a constant density through this table, with this transition
    /// between columns (None: the table's own).
    Table(&'t dyn OffsetTable, Option<Transition>),
    /// Tile centroids of a full level.
    Centroids,
}

/// The samples of one realization: `n` samples of the unit square from `source`, root seed
/// `seed`, as `trihex sample --count n` makes them.
pub fn sample_square(
    sampler: &Sampler<'_>,
    source: SweepSource<'_>,
    n: usize,
    seed: u64,
) -> Result<Vec<DVec2>, SampleError> {
    match source {
        SweepSource::Table(table, transition) => {
            let request = Request { seed, transition, ..Request::count(n) };
            let out = sampler.sample(&Procedural::Constant(1.0), table, &request)?;
            Ok(out.samples.iter().map(|s| s.position).collect())
        }
        SweepSource::Centroids => {
            let lib = sampler.library();
            Ok(sample_centroids_with(lib, Root::from_seed(lib, seed), &UniformPlan::new(lib, n)?)?)
        }
    }
}

/// The row of count `n` for `source` (named `name`) from `seeds` realizations (module docs),
/// with the step bands of edge `step_nu0` (f/√N) when given.
pub fn measure(
    sampler: &Sampler<'_>,
    source: SweepSource<'_>,
    name: &str,
    n: usize,
    seeds: &[u64],
    step_nu0: Option<f64>,
) -> Result<SweepRow, SampleError> {
    let sets = seeds.iter().map(|&s| sample_square(sampler, source, n, s)).collect::<Result<Vec<_>, _>>()?;
    Ok(measure_sets(sampler, name, n, &sets, step_nu0))
}

/// The row of count `n` from realizations `sets` already sampled (module docs).
pub fn measure_sets(
    sampler: &Sampler<'_>,
    name: &str,
    n: usize,
    sets: &[Vec<DVec2>],
    step_nu0: Option<f64>,
) -> SweepRow {
    let (level, rho) = level_and_rho(sampler, n);
    let kmax = (SWEEP_FMAX * (n as f64).sqrt()).ceil() as usize;
    let mut sum: Option<Periodogram> = None;
    let (mut peak_2d, mut peak_2d_at, mut off_ring) = (0.0f64, f64::NAN, 0.0f64);
    let mut aniso: Option<f64> = None;
    let (mut nn_min, mut nn_p1, mut nn_p5) = (f64::INFINITY, f64::INFINITY, f64::INFINITY);
    for set in sets {
        let p = periodogram(&[set], kmax, Method::Auto);
        let sqrt_n = (set.len() as f64).sqrt();
        let map = AmplitudeMap::new(&[set], PEAK_2D_HI * sqrt_n, Method::Auto);
        let all = map.max_in(PEAK_K_LO, PEAK_2D_HI * sqrt_n);
        if all.amplitude > peak_2d || peak_2d_at.is_nan() {
            (peak_2d, peak_2d_at) = (all.amplitude, all.at_f_over_sqrt_n);
        }
        // The ring's edges as max_in's half-open shells: (lo, 0.9√N] and (1.25√N, hi].
        let inner = map.max_in(PEAK_K_LO, RING.0 * sqrt_n).amplitude;
        let outer = map.max_in(RING.1 * sqrt_n, PEAK_2D_HI * sqrt_n).amplitude;
        off_ring = off_ring.max(inner.max(outer));
        if n >= ANISOTROPY_FROM_N {
            let (mean, _) = anisotropy_stats(&radial_spectrum(&p), ANISOTROPY_BAND.0, ANISOTROPY_BAND.1);
            aniso = Some(aniso.map_or(mean, |a| a.max(mean)));
        }
        let nn = nn_over_dmax(set);
        nn_min = nn_min.min(nearest_rank_quantile(&nn, 0.0));
        nn_p1 = nn_p1.min(nearest_rank_quantile(&nn, 0.01));
        nn_p5 = nn_p5.min(nearest_rank_quantile(&nn, 0.05));
        sum = Some(match sum {
            None => p,
            Some(mut acc) => {
                for (a, b) in acc.power.iter_mut().zip(&p.power) {
                    *a += b;
                }
                acc.n += p.n;
                acc.realizations += 1;
                acc
            }
        });
    }
    let mut mean = sum.expect("a sweep measures at least one realization");
    let r = mean.realizations as f64;
    mean.power.iter_mut().for_each(|v| *v /= r);
    mean.n /= r;
    let radial = radial_spectrum(&mean);
    let (peak, peak_at) = radial_peak(&radial);
    SweepRow {
        table: name.to_string(),
        n_requested: n,
        n: mean.n,
        level,
        rho,
        p_low: low_frequency_power(&radial, P_LOW_F_HI),
        peak,
        peak_at,
        peak_2d,
        peak_2d_at,
        peak_2d_off_ring: off_ring,
        aniso_mean_db: aniso,
        nn_min,
        nn_p1,
        nn_p5,
        step_below: step_nu0.map(|nu0| band_power(&radial, 0.0, StepTargets::BELOW * nu0)),
        step_above: step_nu0.map(|nu0| band_power(&radial, StepTargets::ABOVE * nu0, SWEEP_FMAX)),
    }
}

/// The step targets of issue 35: mean power at most `below_max` below 0.9·ν0 and within
/// `above` above 1.3·ν0.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct StepTargets {
    /// Largest mean power below [`StepTargets::BELOW`]·ν0.
    pub below_max: f64,
    /// Range of the mean power above [`StepTargets::ABOVE`]·ν0.
    pub above: (f64, f64),
}

impl StepTargets {
    /// The low band ends at this multiple of ν0.
    pub const BELOW: f64 = 0.9;
    /// The high band starts at this multiple of ν0.
    pub const ABOVE: f64 = 1.3;

    /// The targets `row` misses (it must carry the step bands), as short texts.
    pub fn misses(&self, row: &SweepRow) -> Vec<String> {
        let mut out = Vec::new();
        match row.step_below {
            Some(b) if b <= self.below_max => {}
            b => out.push(format!("power below 0.9·ν0 {b:?} > {}", self.below_max)),
        }
        match row.step_above {
            Some(a) if a >= self.above.0 && a <= self.above.1 => {}
            a => out.push(format!("power above 1.3·ν0 {a:?} outside [{}, {}]", self.above.0, self.above.1)),
        }
        out
    }
}

impl Default for StepTargets {
    /// Issue 35's figures.
    fn default() -> Self {
        StepTargets { below_max: 0.06, above: (0.9, 1.1) }
    }
}

/// The blue-noise targets of issue 35 a sweep row is checked against (uniform square).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BlueTargets {
    /// P_low at most this.
    pub p_low_max: f64,
    /// Radial peak at least this …
    pub peak_min: f64,
    /// … at f/√N within this range.
    pub peak_at: (f64, f64),
    /// 1st-percentile nearest-neighbour distance / d_max at least this.
    pub nn_p1_min: f64,
    /// No nearest-neighbour distance / d_max below this.
    pub nn_min_min: f64,
    /// Largest 2D peak at most this multiple of the GBN optimizer's at the same N.
    pub peak_2d_ratio_max: f64,
    /// Largest 2D peak off the ring below this, for N ≥ [`BlueTargets::off_ring_from_n`].
    pub off_ring_max: f64,
    /// The count from which the off-ring target applies.
    pub off_ring_from_n: usize,
    /// Mean anisotropy at most this (dB), where it is reported.
    pub aniso_max_db: f64,
}

impl Default for BlueTargets {
    /// Issue 35's figures.
    fn default() -> Self {
        BlueTargets {
            p_low_max: 0.02,
            peak_min: 2.5,
            peak_at: (0.95, 1.15),
            nn_p1_min: 0.5,
            nn_min_min: 0.25,
            peak_2d_ratio_max: 1.3,
            off_ring_max: 0.1,
            off_ring_from_n: 4096,
            aniso_max_db: 0.5,
        }
    }
}

impl BlueTargets {
    /// The targets `row` misses, each as a short text naming the figure and the limit; empty
    /// if it meets them all. `gbn_peak_2d` is the GBN optimizer's largest 2D peak at the row's
    /// count ([`GbnReference::peak_2d_at`]).
    pub fn misses(&self, row: &SweepRow, gbn_peak_2d: f64) -> Vec<String> {
        let mut out = Vec::new();
        if !at_most(row.p_low, self.p_low_max) {
            out.push(format!("P_low {:.4} > {}", row.p_low, self.p_low_max));
        }
        if !(row.peak >= self.peak_min && row.peak_at >= self.peak_at.0 && row.peak_at <= self.peak_at.1) {
            out.push(format!(
                "radial peak {:.2} at {:.3} (want ≥ {} in [{}, {}])",
                row.peak, row.peak_at, self.peak_min, self.peak_at.0, self.peak_at.1
            ));
        }
        if !at_most(self.nn_p1_min, row.nn_p1) {
            out.push(format!("NN p1 {:.3} < {}", row.nn_p1, self.nn_p1_min));
        }
        if !at_most(self.nn_min_min, row.nn_min) {
            out.push(format!("NN min {:.3} < {}", row.nn_min, self.nn_min_min));
        }
        if !at_most(row.peak_2d, self.peak_2d_ratio_max * gbn_peak_2d) {
            out.push(format!(
                "2D peak {:.4} > {} × GBN's {:.4}",
                row.peak_2d, self.peak_2d_ratio_max, gbn_peak_2d
            ));
        }
        if row.n_requested >= self.off_ring_from_n && !below(row.peak_2d_off_ring, self.off_ring_max) {
            out.push(format!("2D peak off the ring {:.4} ≥ {}", row.peak_2d_off_ring, self.off_ring_max));
        }
        if let Some(a) = row.aniso_mean_db
            && !at_most(a, self.aniso_max_db)
        {
            out.push(format!("mean anisotropy {a:+.2} dB > {:+} dB", self.aniso_max_db));
        }
        out
    }
}

/// The targets `row` misses, each as a short text (empty if it meets them all): its step
/// bands ([`StepTargets`]) when the sweep measures a step table of edge `step_nu0`, the
/// blue-noise targets ([`BlueTargets`], the 2D peak against `reference`) otherwise. Shared by
/// `trihex quality` and the app's quality sweep.
pub fn misses(row: &SweepRow, step_nu0: Option<f64>, reference: &GbnReference) -> Vec<String> {
    match step_nu0 {
        Some(_) => StepTargets::default().misses(row),
        None => BlueTargets::default().misses(row, reference.peak_2d_at(row.n)),
    }
}

/// The figures on which `table` is worse than `none` at the same count (P_low, the 1st
/// percentile of nearest neighbours, the largest 2D peak off the ring, anisotropy where both
/// report it), each as a short text; empty when the table is nowhere worse. Shared by
/// `trihex quality` and the app's quality sweep, so both count "worse than none" alike. Empty
/// for a step table's row (it carries step bands): these are the blue-noise targets'
/// comparisons, and a step spectrum is not meant to beat the centroids' lattice on them.
pub fn worse_than_none(table: &SweepRow, none: &SweepRow) -> Vec<String> {
    let mut out = Vec::new();
    if table.step_below.is_some() {
        return out;
    }
    if table.p_low > none.p_low {
        out.push(format!("P_low {:.4} > {:.4}", table.p_low, none.p_low));
    }
    if table.nn_p1 < none.nn_p1 {
        out.push(format!("NN p1 {:.3} < {:.3}", table.nn_p1, none.nn_p1));
    }
    if table.peak_2d_off_ring > none.peak_2d_off_ring {
        out.push(format!(
            "2D peak off the ring {:.4} > {:.4}",
            table.peak_2d_off_ring, none.peak_2d_off_ring
        ));
    }
    if let (Some(a), Some(b)) = (table.aniso_mean_db, none.aniso_mean_db)
        && a > b
    {
        out.push(format!("anisotropy {a:+.2} > {b:+.2} dB"));
    }
    out
}

/// `v ≤ max`, false for NaN (a figure that could not be measured misses its target).
fn at_most(v: f64, max: f64) -> bool {
    v <= max
}

/// `v < max`, false for NaN.
fn below(v: f64, max: f64) -> bool {
    v < max
}

/// The GBN optimizer's own largest 2D peak, the reference of the 2D-peak target: measured at
/// [`GbnReference::N`] points (mean over seeds of single realizations) and scaled as 1/√N, the
/// amplitude's scaling at a fixed spectrum. Over the 250× more ring frequencies of 10⁶
/// points the maximum of a random field grows slowly, so the scaled reference is stricter
/// than the optimizer's own output there.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct GbnReference {
    /// The measured amplitude times √N (dimensionless).
    pub amplitude_sqrt_n: f64,
}

impl GbnReference {
    /// The count the reference is measured at.
    pub const N: usize = 4096;

    /// The reference from `seeds` runs of the GBN optimizer (its default parameters) at
    /// [`GbnReference::N`] points.
    pub fn measure(seeds: &[u64]) -> Result<GbnReference, crate::optimize::OptimizeError> {
        let params = crate::optimize::GbnParams::default();
        let mut sum = 0.0;
        for &s in seeds {
            let pts = crate::optimize::gbn_points(Self::N, s, &params)?;
            let sqrt_n = (Self::N as f64).sqrt();
            sum += max_peak_amplitude_with(&[&pts], PEAK_K_LO, PEAK_2D_HI * sqrt_n, Method::Auto).amplitude;
        }
        Ok(GbnReference { amplitude_sqrt_n: sum / seeds.len().max(1) as f64 * (Self::N as f64).sqrt() })
    }

    /// The reference amplitude at `n` points.
    pub fn peak_2d_at(&self, n: f64) -> f64 {
        self.amplitude_sqrt_n / n.sqrt()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{hexagonal_lattice, white_noise};

    #[test]
    fn log_counts_span_the_range_and_rho_counts_step_by_quarters() {
        let c = log_counts(1e3, 1e6, 48);
        assert_eq!((c.len(), c[0], c[47]), (48, 1000, 1_000_000));
        assert!(c.windows(2).all(|w| w[1] > w[0]));
        assert_eq!(log_counts(500.0, 1e4, 1), vec![500]);
        let lib = crate::tiling::library(crate::tiling::LibraryKey::default()).expect("default library");
        let sampler = Sampler::new(lib).expect("sampler");
        let r = rho_counts(&sampler, 3, 0.25, 37.0);
        assert_eq!(rho_counts(&sampler, 3, 0.5, 3.2).len(), 5, "ρ = 1 … 3");
        assert_eq!(r.len(), 145, "ρ = 1, 1.25, …, 37");
        for (i, &n) in r.iter().enumerate() {
            let (level, rho) = level_and_rho(&sampler, n);
            let want = 1.0 + 0.25 * i as f64;
            if i + 1 < r.len() {
                assert_eq!(level, 3);
                assert!((rho - want).abs() < 1e-3, "{rho} vs {want}");
            } else {
                // ρ = λ at level 3 is ρ = 1 at level 4.
                assert_eq!(level, 4);
                assert!((rho - 1.0).abs() < 1e-3);
            }
        }
    }

    /// The lattice's nearest neighbours are all d_max apart; white noise has a 1st percentile
    /// near √(−ln 0.99 / (πN))/d_max ≈ 0.09 (P(d > r) = exp(−Nπr²)), the control.
    #[test]
    fn nearest_neighbours_in_the_plane_over_d_max() {
        let hex = hexagonal_lattice(4096);
        let nn = nn_over_dmax(&hex);
        assert!(nn.len() > 3600 && nn.len() < 4096, "edge band left out: {}", nn.len());
        assert!(
            (nearest_rank_quantile(&nn, 0.0) - 1.0).abs() < 0.03
                && (nearest_rank_quantile(&nn, 1.0) - 1.0).abs() < 0.03
        );
        let white = white_noise(20_000, 3);
        let nn = nn_over_dmax(&white);
        let expect = (-(0.99f64.ln()) / (std::f64::consts::PI * 20_000.0)).sqrt() / d_max(20_000.0);
        assert!(
            (nearest_rank_quantile(&nn, 0.01) - expect).abs() < 0.2 * expect,
            "{} vs {expect}",
            nearest_rank_quantile(&nn, 0.01)
        );
        // Two points at opposite edges are not neighbours (a torus would make them so).
        let pair =
            [DVec2::new(0.001, 0.5), DVec2::new(0.999, 0.5), DVec2::new(0.5, 0.5), DVec2::new(0.5, 0.6)];
        let d = planar_nearest_neighbor_distances(&pair);
        assert!((d[0] - 0.499).abs() < 1e-9, "{d:?}");
        assert!(nearest_rank_quantile(&[], 0.5).is_nan());
    }

    /// The centroid table at an integer and a fractional ρ gives finite figures, the same for
    /// the same seeds, and the targets catch white noise (the control): a blue-noise target
    /// list has something to say about a bad set.
    #[test]
    fn rows_are_deterministic_and_targets_catch_white_noise() {
        let lib = crate::tiling::library(crate::tiling::LibraryKey::default()).expect("default library");
        let sampler = Sampler::new(lib).expect("sampler");
        let table = crate::sampling::CentroidOffsets::new(lib);
        let seeds = [realization_seed(1, 0), realization_seed(1, 1)];
        let source = SweepSource::Table(&table, None);
        let a = measure(&sampler, source, "centroids", 3000, &seeds, None).expect("sampled");
        let b = measure(&sampler, source, "centroids", 3000, &seeds, None).expect("sampled");
        assert_eq!(a, b);
        assert!(a.p_low.is_finite() && a.peak > 0.5 && a.nn_p1 > 0.0 && a.aniso_mean_db.is_none());
        assert!((a.n - 3000.0).abs() < 60.0, "{}", a.n);
        let white = vec![white_noise(3000, 5)];
        let w = measure_sets(&sampler, "white", 3000, &white, Some(0.4));
        let misses = BlueTargets::default().misses(&w, 0.14 * 64.0 / 3000f64.sqrt());
        assert!(misses.iter().any(|m| m.starts_with("P_low")), "{misses:?}");
        assert!(misses.iter().any(|m| m.starts_with("NN p1")), "{misses:?}");
        assert!((w.p_low - 1.0).abs() < 0.3, "white noise P_low ≈ 1: {}", w.p_low);
        let step = StepTargets::default().misses(&w);
        assert_eq!(step.len(), 1, "white noise is flat (1 above ν0) but not low below: {step:?}");
        assert!(a.step_below.is_none() && StepTargets::default().misses(&a).len() == 2);
    }

    /// A row is never worse than itself (the control); each figure made worse is named once,
    /// anisotropy only where both rows report it.
    #[test]
    fn worse_than_none_names_each_worse_figure() {
        let none = SweepRow {
            table: "none".into(),
            n_requested: 1000,
            n: 1000.0,
            level: 2,
            rho: 21.0,
            p_low: 0.05,
            peak: 1.3,
            peak_at: 1.2,
            peak_2d: 0.17,
            peak_2d_at: 1.1,
            peak_2d_off_ring: 0.17,
            aniso_mean_db: None,
            nn_min: 0.58,
            nn_p1: 0.58,
            nn_p5: 0.58,
            step_below: None,
            step_above: None,
        };
        assert!(worse_than_none(&none, &none).is_empty());
        let table = SweepRow {
            table: "blue".into(),
            p_low: 0.06,
            nn_p1: 0.4,
            peak_2d_off_ring: 0.2,
            aniso_mean_db: Some(0.3),
            ..none.clone()
        };
        let w = worse_than_none(&table, &none);
        assert_eq!(w.len(), 3, "{w:?}");
        assert!(w[0].starts_with("P_low") && w[1].starts_with("NN p1") && w[2].starts_with("2D peak off"));
        let none = SweepRow { aniso_mean_db: Some(0.1), ..none };
        assert_eq!(
            worse_than_none(&table, &none).last().map(String::as_str),
            Some("anisotropy +0.30 > +0.10 dB")
        );
        assert!(worse_than_none(&none, &table).is_empty(), "better everywhere");
        // A step table's row is not held to the blue-noise comparisons.
        let step = SweepRow { step_below: Some(0.04), step_above: Some(1.0), ..table.clone() };
        assert!(worse_than_none(&step, &none).is_empty());
    }
}

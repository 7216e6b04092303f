//! Measuring a table: uniform windows sampled through it at one rank-range column, and their
//! spectra against the optimizer's own output (METRICS.md §1, issue 5 targets).

use super::super::tiling::traverse::{Rect, tiles_per_unit_square};
use crate::DVec2;
use crate::density::Procedural;
use crate::optimize::target::interpolate;
use crate::optimize::{GbnParams, gbn_points};
use crate::sampling::{Amount, OffsetTable, Request, SampleError, Sampler, Threshold};
use crate::seed::splitmix64;
use crate::spectrum::{
    Method, RadialSpectrum, low_frequency_power, periodogram, radial_peak, radial_spectrum,
};

/// Spectral scalars of one column (realizations averaged).
#[derive(Clone, Debug, PartialEq)]
pub struct ColumnQuality {
    /// The rank-range column.
    pub column: u32,
    /// Mean points per realization.
    pub n: f64,
    /// Mean power below f/√N = 0.5.
    pub p_low: f64,
    /// Radial peak height.
    pub peak: f64,
    /// Its f/√N.
    pub peak_at: f64,
    /// The radial curve.
    pub radial: RadialSpectrum,
}

/// `realizations` windows of about `n` points each, sampled through `table` at constant
/// density exactly at `column` (every parent emits its `column` lowest ranks, at the
/// table's column-`column` offsets), each rescaled to the unit square. Realization i uses root
/// seed splitmix64(seed + i) and a window centre within ±0.15 of the middle.
pub fn uniform_windows<O: OffsetTable + ?Sized>(
    sampler: &Sampler<'_>,
    table: &O,
    column: u32,
    n: usize,
    realizations: usize,
    seed: u64,
) -> Result<Vec<Vec<DVec2>>, SampleError> {
    let lib = sampler.library();
    let lambda = lib.subdivision().lambda();
    let m = lib.shapes().polyhexes().cell_count();
    let mut level = 1;
    let side = |level| (n as f64 / (f64::from(column) * tiles_per_unit_square(lambda, m, level))).sqrt();
    while side(level) > 0.5 {
        level += 1;
    }
    let w = side(level);
    // ρ = column at level `level`; the tiny excess keeps ρ ≥ column despite rounding.
    let scale = f64::from(column) * tiles_per_unit_square(lambda, m, level) * (1.0 + 1e-12);
    (0..realizations)
        .map(|i| {
            let s = splitmix64(seed.wrapping_add(i as u64));
            let jitter = |bits: u64| ((bits >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 0.3;
            let centre = DVec2::new(0.5 + jitter(s), 0.5 + jitter(splitmix64(s)));
            let min = centre - DVec2::splat(w / 2.0);
            let request = Request {
                amount: Amount::Scale(scale),
                region: Some(Rect::square(min, w)?),
                threshold: Threshold::ParentMean,
                transition: None,
                seed: s,
                max_level: None,
            };
            let out = sampler.sample(&Procedural::Constant(1.0), table, &request)?;
            Ok(out
                .samples
                .iter()
                .map(|p| ((p.position - min) / w).clamp(DVec2::ZERO, DVec2::splat(1.0 - 1e-12)))
                .collect())
        })
        .collect()
}

/// The Bartlett-averaged spectrum of `sets` (exact DFT to `fmax`·√N).
pub fn quality(column: u32, sets: &[Vec<DVec2>], fmax: f64) -> ColumnQuality {
    let refs: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
    let n = sets.iter().map(Vec::len).sum::<usize>() as f64 / sets.len().max(1) as f64;
    let p = periodogram(&refs, (fmax * n.sqrt()).ceil() as usize, Method::Exact);
    let radial = radial_spectrum(&p);
    let p_low = low_frequency_power(&radial, crate::spectrum::P_LOW_F_HI);
    let (peak, peak_at) = radial_peak(&radial);
    ColumnQuality { column, n, p_low, peak, peak_at, radial }
}

/// `realizations` sets of the GBN optimizer's own output at `n` points (default parameters,
/// seeds `seed`, `seed` + 1, …): the reference a blue-noise table must reproduce.
pub fn gbn_reference(n: usize, realizations: usize, seed: u64) -> Vec<Vec<DVec2>> {
    (0..realizations)
        .map(|i| {
            gbn_points(n, seed + i as u64, &GbnParams::default()).expect("white noise has distinct points")
        })
        .collect()
}

/// The largest |a − b| of two radial curves over f/√N ≤ `f_max`, `b` linearly interpolated at
/// `a`'s annulus centres (their N may differ slightly).
pub fn max_radial_deviation(a: &RadialSpectrum, b: &RadialSpectrum, f_max: f64) -> f64 {
    let mut worst: f64 = 0.0;
    for (&f, &pa) in a.f_over_sqrt_n.iter().zip(&a.power) {
        if f > f_max {
            break;
        }
        let pb = interpolate(&b.f_over_sqrt_n, &b.power, f, b.power[b.len() - 1]);
        worst = worst.max((pa - pb).abs());
    }
    worst
}

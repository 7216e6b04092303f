//! The pair correlation function g(r) on the unit torus (METRICS.md §2).
//!
//! g(r) is the histogram of toroidal pair distances divided by its white-noise expectation:
//! for N points on the unit torus the expected number of ordered pairs (i ≠ j) with distance
//! in [r₀, r₁) is N(N − 1)·π(r₁² − r₀²) for r₁ ≤ 1/2 (exact annulus areas; the disk of radius
//! ≤ 1/2 does not overlap its periodic images). Pairs are found with a bucket grid of cells at
//! least r_max wide, so the cost is O(N · neighbours within r_max).

use rayon::prelude::*;

use super::distances::{TorusGrid, d_max};
use crate::DVec2;
use crate::torus::torus_dist2;

/// Invalid arguments of [`pair_correlation`] (the offending value is carried).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PcfError {
    /// r_max must be finite and in (0, 1/2] (unit-torus units).
    #[error("r_max {0} must be in (0, 0.5] (unit-torus units)")]
    InvalidRadius(f64),
    /// At least one bin is needed.
    #[error("the number of bins must be at least 1")]
    NoBins,
    /// No realization has 2 or more points.
    #[error("no realization has at least 2 points")]
    TooFewPoints,
}

/// A pair correlation function on uniform bins [i·dr, (i+1)·dr), i = 0 … bins − 1.
///
/// Invariant: `r` and `g` have one entry per bin; `r[i] = (i + 1/2)·dr`.
#[derive(Clone, Debug, PartialEq)]
pub struct PairCorrelation {
    /// Bin centres, in unit-torus units.
    pub r: Vec<f64>,
    /// g at each bin (white noise = 1, 0 where no pair is closer than the bin), averaged over
    /// realizations (each realization normalised by its own N(N − 1)).
    pub g: Vec<f64>,
    /// Bin width, in unit-torus units.
    pub dr: f64,
    /// Mean number of points per realization (the N of the unit conversions).
    pub n: f64,
    /// Number of realizations averaged (those with at least 2 points).
    pub realizations: usize,
}

impl PairCorrelation {
    /// Bin centres in units of d_max(N) = √(2/(√3·N)) (so 1 is the hexagonal spacing and a
    /// dart-throwing set of relative radius ρ has g = 0 below ρ).
    pub fn r_over_d_max(&self) -> Vec<f64> {
        let d = d_max(self.n);
        self.r.iter().map(|r| r / d).collect()
    }

    /// Bin centres in units of the mean spacing 1/√N (r·√N).
    pub fn r_times_sqrt_n(&self) -> Vec<f64> {
        let s = self.n.sqrt();
        self.r.iter().map(|r| r * s).collect()
    }
}

/// Points per parallel work item (fixed, so the integer histograms reduce identically).
const CHUNK: usize = 512;

/// g(r) of `sets` (realizations on the unit torus) on `bins` uniform bins over [0, r_max),
/// r_max in unit-torus units, 0 < r_max ≤ 1/2. Realizations with fewer than 2 points are
/// skipped. Deterministic (integer counts).
pub fn pair_correlation(sets: &[&[DVec2]], r_max: f64, bins: usize) -> Result<PairCorrelation, PcfError> {
    if !(r_max.is_finite() && r_max > 0.0 && r_max <= 0.5) {
        return Err(PcfError::InvalidRadius(r_max));
    }
    if bins == 0 {
        return Err(PcfError::NoBins);
    }
    let dr = r_max / bins as f64;
    let mut g = vec![0.0; bins];
    let mut used = 0usize;
    let mut total_n = 0usize;
    for set in sets.iter().filter(|s| s.len() >= 2) {
        let counts = ordered_pair_counts(set, r_max, bins);
        let nn = set.len() as f64 * (set.len() - 1) as f64;
        for (i, &c) in counts.iter().enumerate() {
            let (r0, r1) = (i as f64 * dr, (i + 1) as f64 * dr);
            let expected = nn * std::f64::consts::PI * (r1 * r1 - r0 * r0);
            g[i] += c as f64 / expected;
        }
        used += 1;
        total_n += set.len();
    }
    if used == 0 {
        return Err(PcfError::TooFewPoints);
    }
    for v in &mut g {
        *v /= used as f64;
    }
    Ok(PairCorrelation {
        r: (0..bins).map(|i| (i as f64 + 0.5) * dr).collect(),
        g,
        dr,
        n: total_n as f64 / used as f64,
        realizations: used,
    })
}

/// Histogram of ordered pairs (i ≠ j) by toroidal distance on [0, r_max) in `bins` bins.
fn ordered_pair_counts(points: &[DVec2], r_max: f64, bins: usize) -> Vec<u64> {
    // Cells at least r_max wide, so neighbours lie in the 3×3 block; at most ~4 cells per point.
    let side =
        ((1.0 / r_max).floor() as usize).min(((2 * points.len()) as f64).sqrt().ceil() as usize).max(1);
    // With fewer than 3 cells per side the 3×3 block would visit a cell twice: use one cell.
    let side = if side < 3 { 1 } else { side };
    let grid = TorusGrid::new(points, side);
    let r2max = r_max * r_max;
    let inv_dr = bins as f64 / r_max;
    let chunks = points.len().div_ceil(CHUNK);
    let partial: Vec<Vec<u64>> = (0..chunks)
        .into_par_iter()
        .map(|c| {
            let mut hist = vec![0u64; bins];
            for i in c * CHUNK..((c + 1) * CHUNK).min(points.len()) {
                let p = grid.points[i];
                let (cx, cy) = TorusGrid::cell_of(side, p);
                let span: &[i64] = if side == 1 { &[0] } else { &[-1, 0, 1] };
                for &dy in span {
                    for &dx in span {
                        for j in grid.cell_range(cx, cy, dx, dy) {
                            if j == i {
                                continue;
                            }
                            let d2 = torus_dist2(p, grid.points[j]);
                            if d2 < r2max {
                                let b = ((d2.sqrt() * inv_dr) as usize).min(bins - 1);
                                hist[b] += 1;
                            }
                        }
                    }
                }
            }
            hist
        })
        .collect();
    let mut hist = vec![0u64; bins];
    for h in partial {
        for (a, b) in hist.iter_mut().zip(h) {
            *a += b;
        }
    }
    hist
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{dart_throwing, white_noise};

    #[test]
    fn white_noise_has_unit_pair_correlation() {
        // 4 × 4096 points, 20 bins up to 3/√N: bin i holds ≈ N²π(2i+1)dr²·4 ordered pairs
        // (half of them independent), ≥ 2·10³ in the first bin, so its relative standard error
        // is ≤ 1/√(1000) ≈ 0.03; allow 0.15 there (5σ) and 5/√(pairs/2) in general.
        let n = 4096;
        let sets: Vec<_> = (0..4).map(|r| white_noise(n, 300 + r)).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let r_max = 3.0 / (n as f64).sqrt();
        let pcf = pair_correlation(&views, r_max, 20).unwrap();
        for (i, &g) in pcf.g.iter().enumerate() {
            let pairs = 4.0 * (n * n) as f64 * std::f64::consts::PI * (2 * i + 1) as f64 * pcf.dr * pcf.dr;
            let tol = 5.0 / (pairs / 2.0).sqrt();
            assert!((g - 1.0).abs() < tol, "bin {i}: g = {g}, tol {tol}");
        }
        let mean = pcf.g.iter().sum::<f64>() / 20.0;
        assert!((mean - 1.0).abs() < 0.02, "mean g = {mean}");
        assert!((pcf.r_times_sqrt_n()[19] - 2.925).abs() < 1e-12);
    }

    #[test]
    fn pair_counts_match_brute_force() {
        // Includes r_max = 0.5 (one grid cell, all pairs) and small sets.
        for (n, r_max, seed) in [(50, 0.5, 1), (300, 0.2, 2), (2000, 0.05, 3), (2, 0.4, 4)] {
            let pts = white_noise(n, seed);
            let bins = 10;
            let counts = ordered_pair_counts(&pts, r_max, bins);
            let mut brute = vec![0u64; bins];
            for i in 0..n {
                for j in 0..n {
                    let d = torus_dist2(pts[i], pts[j]).sqrt();
                    if i != j && d < r_max {
                        brute[((d * bins as f64 / r_max) as usize).min(bins - 1)] += 1;
                    }
                }
            }
            assert_eq!(counts, brute, "n = {n}, r_max = {r_max}");
        }
    }

    #[test]
    fn dart_throwing_has_an_empty_core() {
        // No pair is closer than the dart radius ρ·d_max, so g = 0 on every bin entirely below
        // it; just above it g overshoots 1 (the packing shell), the control that the bins are
        // not all empty.
        let n = 4096;
        let sets: Vec<_> = (0..2).map(|r| dart_throwing(n, 0.75, 60 + r).unwrap().points).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let pcf = pair_correlation(&views, 2.0 * d_max(n as f64), 40).unwrap();
        let rel = pcf.r_over_d_max();
        let half_bin = 0.5 * pcf.dr / d_max(n as f64);
        for (i, (&r, &g)) in rel.iter().zip(&pcf.g).enumerate() {
            if r + half_bin <= 0.75 {
                assert_eq!(g, 0.0, "bin {i} at {r} d_max");
            }
        }
        let shell = rel.iter().zip(&pcf.g).filter(|&(&r, _)| r > 0.75).map(|(_, &g)| g).fold(0.0, f64::max);
        assert!(shell > 1.5, "peak of g above the radius: {shell}");
    }

    #[test]
    fn rejects_bad_arguments() {
        let pts = white_noise(10, 1);
        assert_eq!(pair_correlation(&[&pts], 0.6, 10), Err(PcfError::InvalidRadius(0.6)));
        assert_eq!(pair_correlation(&[&pts], 0.1, 0), Err(PcfError::NoBins));
        assert_eq!(pair_correlation(&[&pts[..1]], 0.1, 5), Err(PcfError::TooFewPoints));
    }
}

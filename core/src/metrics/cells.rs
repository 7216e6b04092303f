//! The cell count error and per-cell z-scores (METRICS.md §4).
//!
//! # Cell grids on non-square domains
//! A W×H image covers [0, W/M) × [0, H/M), M = max(W, H). A grid of "B cells" has B cells
//! along the **longer** side and `max(1, round(B · short/long))` along the shorter one, so the
//! cells tile the domain exactly and stay square up to the rounding (aspect within
//! 1 ± 1/(2·B·short/long)). A square domain gets exactly B×B cells.
//!
//! # Exact integration
//! The density is piecewise constant per pixel; a cell boundary may cut pixels. Along one axis
//! with P pixels and C cells, pixel p spans [p·C, (p+1)·C) and cell k spans [k·P, (k+1)·P) in
//! units of 1/(P·C) pixel, so their overlap is an exact integer; the 2D overlap is the product
//! of the two axis overlaps, and ∫_cell ρ = Σ_pixels ρ · overlap_x · overlap_y / M².

use serde::Serialize;

use super::{MetricsError, validate};
use crate::DVec2;
use crate::density::DensityGrid;
use crate::points::Domain;

/// One axis of a cell grid laid over one axis of a pixel grid, with exact overlaps.
///
/// Invariants: `pixels ≥ 1`, `cells ≥ 1`; both intervals start at 0 and end at `pixels` (in
/// pixel units), so every pixel is covered by cells of total overlap 1 and vice versa.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Axis {
    /// Number of pixels along the axis.
    pub pixels: usize,
    /// Number of cells along the axis.
    pub cells: usize,
}

impl Axis {
    /// The cells overlapping pixel `p`, each with its overlap as a fraction of the pixel
    /// (in (0, 1], summing to 1 over the pixel).
    pub fn cells_of_pixel(self, p: usize) -> impl Iterator<Item = (usize, f64)> {
        let (np, nc) = (self.pixels as u64, self.cells as u64);
        let (lo, hi) = (p as u64 * nc, (p as u64 + 1) * nc);
        (lo / np..nc).take_while(move |&k| k * np < hi).map(move |k| {
            let overlap = hi.min((k + 1) * np) - lo.max(k * np);
            (k as usize, overlap as f64 / nc as f64)
        })
    }

    /// The pixels overlapping cell `k`, each with the overlap interval `[lo, hi)` in pixel
    /// units (`p ≤ lo < hi ≤ p + 1`).
    pub fn pixels_of_cell(self, k: usize) -> impl Iterator<Item = (usize, f64, f64)> {
        let (np, nc) = (self.pixels as u64, self.cells as u64);
        let (lo, hi) = (k as u64 * np, (k as u64 + 1) * np);
        (lo / nc..np).take_while(move |&p| p * nc < hi).map(move |p| {
            let a = lo.max(p * nc);
            let b = hi.min((p + 1) * nc);
            (p as usize, a as f64 / nc as f64, b as f64 / nc as f64)
        })
    }

    /// The cell containing coordinate `u` (pixel units, `0 ≤ u < pixels`); clamped to the last
    /// cell against rounding at the far edge.
    pub fn cell_of(self, u: f64) -> usize {
        let k = (u * self.cells as f64 / self.pixels as f64).floor();
        (k.max(0.0) as usize).min(self.cells - 1)
    }
}

/// The cell grid `(cells_x, cells_y)` with `b` cells along the longer side of `domain` and
/// proportionally many (rounded, at least 1) along the shorter one; see the module doc.
///
/// `b` must be ≥ 1 (it is clamped to 1 otherwise).
pub fn cell_grid_for_side(domain: Domain, b: usize) -> (usize, usize) {
    let b = b.max(1);
    let short = |long: f64, short: f64| ((b as f64 * short / long).round() as usize).max(1);
    if domain.width >= domain.height {
        (b, short(domain.width, domain.height))
    } else {
        (short(domain.height, domain.width), b)
    }
}

/// Exact ∫ρ over each cell of a `cells_x × cells_y` grid tiling the density's domain, in
/// (density units)·(domain units)², row-major `iy * cells_x + ix` with `iy` counting **up**
/// from y = 0. The masses sum to [`DensityGrid::integral`] up to rounding.
///
/// # Panics
/// If `cells_x` or `cells_y` is 0.
pub fn cell_masses(density: &DensityGrid, cells_x: usize, cells_y: usize) -> Vec<f64> {
    assert!(cells_x >= 1 && cells_y >= 1, "cell grid {cells_x}×{cells_y} is empty");
    let (w, h) = (density.width(), density.height());
    let ax = Axis { pixels: w, cells: cells_x };
    let ay = Axis { pixels: h, cells: cells_y };
    // Overlaps of each pixel column with the cell columns, computed once.
    let col_cells: Vec<Vec<(usize, f64)>> = (0..w).map(|c| ax.cells_of_pixel(c).collect()).collect();
    let mut masses = vec![0.0; cells_x * cells_y];
    let mut row_acc = vec![0.0; cells_x];
    for row in 0..h {
        row_acc.fill(0.0);
        let values = &density.values()[row * w..(row + 1) * w];
        for (v, cells) in values.iter().zip(&col_cells) {
            for &(ix, fx) in cells {
                row_acc[ix] += v * fx;
            }
        }
        // Image row `row` (0 = top) is row `h − 1 − row` counting up from y = 0.
        for (iy, fy) in ay.cells_of_pixel(h - 1 - row) {
            for (m, a) in masses[iy * cells_x..(iy + 1) * cells_x].iter_mut().zip(&row_acc) {
                *m += a * fy;
            }
        }
    }
    let m = w.max(h) as f64;
    masses.iter_mut().for_each(|v| *v /= m * m);
    masses
}

/// Number of points in each cell of a `cells_x × cells_y` grid over the density's domain (same
/// indexing as [`cell_masses`]). Points must lie in the domain (checked by the callers).
fn cell_counts(points: &[DVec2], density: &DensityGrid, cells_x: usize, cells_y: usize) -> Vec<f64> {
    let (w, h) = (density.width(), density.height());
    let m = w.max(h) as f64;
    let ax = Axis { pixels: w, cells: cells_x };
    let ay = Axis { pixels: h, cells: cells_y };
    let mut counts = vec![0.0; cells_x * cells_y];
    for p in points {
        // Domain units → pixel units (y up): u = x·M ∈ [0, W), v = y·M ∈ [0, H).
        counts[ay.cell_of(p.y * m) * cells_x + ax.cell_of(p.x * m)] += 1.0;
    }
    counts
}

/// Largest number of z-score cells, as a multiple of N: the z grid is coarsened beyond this
/// (only very peaked densities, with mass-weighted mean density > 16× the mean, reach it). At
/// most N/16 cells can hold ≥ 16 expected samples anyway; the cap bounds memory.
const Z_MAX_CELLS_PER_POINT: f64 = 0.5;

/// The cell grid used for the z-scores of `n` samples of `density`: square-ish cells (the
/// count along each side rounded, at least 1, so they tile the domain exactly) of area a such that a cell at the **mass-weighted
/// mean density** ρ_w = Σρ²/Σρ (the density around a typical sample) expects `target` samples:
/// a = target · ∫ρ / (n · ρ_w). Cells in sparser regions expect fewer samples, denser ones more;
/// only those within the accepted range enter the statistics. Returns `(cells_x, cells_y)`.
///
/// The grid is capped at N/2 cells (see `Z_MAX_CELLS_PER_POINT`). A zero density or `n = 0`
/// gives one cell.
pub fn z_cell_grid(density: &DensityGrid, n: usize, target: f64) -> (usize, usize) {
    typical_cell_grid(density, n, target, Z_MAX_CELLS_PER_POINT * n as f64)
}

/// Square-ish cells (rounded to tile the domain) of the area where `n` samples of `density`
/// put `target` expected samples at the mass-weighted mean density Σρ²/Σρ, coarsened to at most
/// `max(max_cells, 1)` cells. `(1, 1)` for a zero density, `n = 0` or `target ≤ 0`.
pub(crate) fn typical_cell_grid(
    density: &DensityGrid,
    n: usize,
    target: f64,
    max_cells: f64,
) -> (usize, usize) {
    let (w, h) = (density.width() as f64, density.height() as f64);
    let sum: f64 = density.values().iter().sum();
    let sum2: f64 = density.values().iter().map(|v| v * v).sum();
    if !(sum > 0.0 && sum2 > 0.0 && n > 0 && target > 0.0) {
        return (1, 1);
    }
    // In pixel units (pixel area 1): ∫ρ = sum, ρ_w = sum2/sum, so a = target·sum²/(n·sum2).
    let mut side = (target * sum * sum / (n as f64 * sum2)).sqrt();
    let cap = max_cells.max(1.0);
    if w * h / (side * side) > cap {
        side = (w * h / cap).sqrt();
    }
    (((w / side).round() as usize).max(1), ((h / side).round() as usize).max(1))
}

/// Parameters of [`cell_error_with`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CellOptions {
    /// Cells along the longer side of the domain for relL2 (B; METRICS.md default 32), ≥ 1.
    pub cells: usize,
    /// Expected samples per z-score cell at the mass-weighted mean density (default 32, the
    /// geometric mean of the accepted range).
    pub z_target: f64,
    /// Smallest expected count μ of a cell entering the z-scores (default 16).
    pub z_min: f64,
    /// Largest expected count μ of a cell entering the z-scores (default 64).
    pub z_max: f64,
}

impl Default for CellOptions {
    /// B = 32, z-score cells of 16–64 expected samples aimed at 32 (METRICS.md §4).
    fn default() -> Self {
        Self { cells: 32, z_target: 32.0, z_min: 16.0, z_max: 64.0 }
    }
}

/// The cell count error of a point set against a density (METRICS.md §4). A measurement, not a
/// Rust error: see [`MetricsError`] for failures.
///
/// With c_i the fraction of the N samples in cell i and t_i the fraction of ∫ρ in it:
/// - `rel_l2` = ‖c − t‖₂ / ‖t‖₂;
/// - `floor` = √(1/N) / ‖t‖₂, METRICS.md's i.i.d. floor, kept as defined there so numbers
///   compare. The exact expectation for N i.i.d. samples of ρ (multinomial counts) is
///   E‖c − t‖₂² = Σ t_i(1 − t_i)/N = (1 − Σt²)/N, so i.i.d. gives `ratio`² ≈ 1 − Σt²
///   (`iid_ratio`², slightly below 1);
/// - `ratio` = rel_l2 / floor = √N · ‖c − t‖₂: < 1 is better than random.
///
/// Per-cell z-scores z = (n_C − μ_C)/√μ_C use a separate grid ([`z_cell_grid`]) and only cells
/// with μ_C = N·t_C in [z_min, z_max]; Poisson counts give RMS(z) ≈ 1, blue noise well below.
///
/// The serialized field names `n, rel_l2, floor, ratio, rms_z, max_z` are a JSON contract.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CellError {
    /// Number of samples N.
    pub n: usize,
    /// Cells along x of the relL2 grid.
    pub cells_x: usize,
    /// Cells along y of the relL2 grid.
    pub cells_y: usize,
    /// ‖c − t‖₂ / ‖t‖₂ (dimensionless, ≥ 0).
    pub rel_l2: f64,
    /// The i.i.d. floor √(1/N) / ‖t‖₂ (METRICS.md's definition).
    pub floor: f64,
    /// `rel_l2 / floor` = √N·‖c − t‖₂; < 1 is better than random.
    pub ratio: f64,
    /// √(1 − Σt²): the root of the exact i.i.d. expectation of `ratio`², for reference.
    pub iid_ratio: f64,
    /// RMS of the z-scores over the cells used; NaN (JSON null) when `z_cells` = 0.
    pub rms_z: f64,
    /// Largest |z| over the cells used; NaN (JSON null) when `z_cells` = 0.
    pub max_z: f64,
    /// Number of cells whose expected count lies in [z_min, z_max].
    pub z_cells: usize,
    /// Cells along x of the z-score grid.
    pub z_cells_x: usize,
    /// Cells along y of the z-score grid.
    pub z_cells_y: usize,
}

/// [`cell_error_with`] with the default options (B = 32, z cells of 16–64 samples).
pub fn cell_error(points: &[DVec2], density: &DensityGrid) -> Result<CellError, MetricsError> {
    cell_error_with(points, density, &CellOptions::default())
}

/// The cell count error and z-scores of `points` (domain units of `density`'s domain, y up)
/// against `density`; see [`CellError`] for the definitions.
///
/// Errors: no points, a point outside the domain (the first one is named), zero total density,
/// or options out of range (`cells` = 0, or not 0 < z_min ≤ z_target ≤ z_max < ∞).
pub fn cell_error_with(
    points: &[DVec2],
    density: &DensityGrid,
    options: &CellOptions,
) -> Result<CellError, MetricsError> {
    validate(points, density)?;
    if options.cells == 0 {
        return Err(MetricsError::BadParameter { name: "cells", value: 0.0, expected: "≥ 1" });
    }
    let ok = options.z_min > 0.0
        && options.z_min <= options.z_target
        && options.z_target <= options.z_max
        && options.z_max.is_finite();
    if !ok {
        return Err(MetricsError::BadParameter {
            name: "z_target",
            value: options.z_target,
            expected: "0 < z_min ≤ z_target ≤ z_max < ∞",
        });
    }
    let n = points.len();
    let nf = n as f64;

    let (cells_x, cells_y) = cell_grid_for_side(density.domain(), options.cells);
    let t = fractions(&cell_masses(density, cells_x, cells_y))?;
    let counts = cell_counts(points, density, cells_x, cells_y);
    let diff2: f64 = counts.iter().zip(&t).map(|(c, t)| (c / nf - t).powi(2)).sum();
    let t2: f64 = t.iter().map(|t| t * t).sum();
    let rel_l2 = diff2.sqrt() / t2.sqrt();
    let floor = (1.0 / nf).sqrt() / t2.sqrt();

    let (z_cells_x, z_cells_y) = z_cell_grid(density, n, options.z_target);
    let tz = fractions(&cell_masses(density, z_cells_x, z_cells_y))?;
    let counts_z = cell_counts(points, density, z_cells_x, z_cells_y);
    let (mut z2, mut max_z, mut z_cells) = (0.0, 0.0_f64, 0);
    for (c, t) in counts_z.iter().zip(&tz) {
        let mu = nf * t;
        if mu >= options.z_min && mu <= options.z_max {
            let z = (c - mu) / mu.sqrt();
            z2 += z * z;
            max_z = max_z.max(z.abs());
            z_cells += 1;
        }
    }
    let (rms_z, max_z) =
        if z_cells > 0 { ((z2 / z_cells as f64).sqrt(), max_z) } else { (f64::NAN, f64::NAN) };

    Ok(CellError {
        n,
        cells_x,
        cells_y,
        rel_l2,
        floor,
        ratio: rel_l2 / floor,
        iid_ratio: (1.0 - t2).max(0.0).sqrt(),
        rms_z,
        max_z,
        z_cells,
        z_cells_x,
        z_cells_y,
    })
}

/// Masses divided by their total (fractions summing to 1).
fn fractions(masses: &[f64]) -> Result<Vec<f64>, MetricsError> {
    let total: f64 = masses.iter().sum();
    if total <= 0.0 {
        return Err(MetricsError::ZeroDensity);
    }
    Ok(masses.iter().map(|m| m / total).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{density_iid, density_jittered};
    use crate::metrics::fixtures;

    /// Exact-arithmetic tolerance for sums of a few hundred products of dyadic-ish fractions.
    const EXACT: f64 = 1e-12;

    #[test]
    fn axis_overlaps_partition_pixels_and_cells() {
        for (pixels, cells) in [(3, 2), (2, 3), (7, 7), (5, 13), (512, 32), (300, 19)] {
            let axis = Axis { pixels, cells };
            for p in 0..pixels {
                let total: f64 = axis.cells_of_pixel(p).map(|(_, f)| f).sum();
                assert!((total - 1.0).abs() < EXACT, "pixel {p} of {pixels}/{cells}: {total}");
            }
            for k in 0..cells {
                let len: f64 = axis.pixels_of_cell(k).map(|(_, lo, hi)| hi - lo).sum();
                let expected = pixels as f64 / cells as f64;
                assert!((len - expected).abs() < EXACT, "cell {k} of {pixels}/{cells}: {len}");
            }
        }
    }

    #[test]
    fn masses_integrate_cut_pixels_exactly() {
        // 3×3 pixels with values 1..9 (row 0 on top), 2×2 cells: each cell boundary cuts the
        // middle row and column in half. Bottom-left cell (ix 0, iy 0) covers pixel rows 2 and
        // half of 1, columns 0 and half of 1: 7 + 8/2 + 4/2 + 5/4 = 14.25 pixel areas.
        let g = DensityGrid::new(3, 3, (1..=9).map(f64::from).collect()).unwrap();
        let m = cell_masses(&g, 2, 2);
        let px = 1.0 / 9.0; // pixel area in domain units²
        let expected =
            [14.25, 8.0 / 2.0 + 9.0 + 5.0 / 4.0 + 6.0 / 2.0, 1.0 + 2.0 / 2.0 + 4.0 / 2.0 + 5.0 / 4.0];
        assert!((m[0] - expected[0] * px).abs() < EXACT, "{m:?}");
        assert!((m[1] - expected[1] * px).abs() < EXACT, "{m:?}");
        assert!((m[2] - expected[2] * px).abs() < EXACT, "{m:?}"); // top-left
        assert!((m.iter().sum::<f64>() - g.integral()).abs() < EXACT);
    }

    #[test]
    fn masses_follow_y_up() {
        // Mass only in image row 0 (the top edge) must land in the top cell row.
        let mut v = vec![0.0; 8 * 4];
        v[..8].fill(1.0);
        let g = DensityGrid::new(8, 4, v).unwrap();
        let (cx, cy) = cell_grid_for_side(g.domain(), 4);
        assert_eq!((cx, cy), (4, 2));
        let m = cell_masses(&g, cx, cy);
        assert!(m[..4].iter().all(|&v| v == 0.0), "bottom row must be empty: {m:?}");
        assert!(m[4..].iter().all(|&v| v > 0.0), "top row must hold the mass: {m:?}");
    }

    #[test]
    fn non_square_grids_keep_cells_square_ish() {
        assert_eq!(cell_grid_for_side(Domain::for_image(300, 200), 32), (32, 21));
        assert_eq!(cell_grid_for_side(Domain::for_image(200, 300), 32), (21, 32));
        assert_eq!(cell_grid_for_side(Domain::for_image(1000, 10), 32), (32, 1));
        assert_eq!(cell_grid_for_side(Domain::UNIT, 32), (32, 32));
    }

    #[test]
    fn exact_counts_give_zero_error() {
        // Constant density, one point at the centre of each of the 32×32 cells: c = t.
        let g = fixtures::constant(64, 64);
        let pts: Vec<DVec2> =
            (0..32 * 32).map(|i| DVec2::new((i % 32) as f64 + 0.5, (i / 32) as f64 + 0.5) / 32.0).collect();
        let e = cell_error(&pts, &g).unwrap();
        assert!(e.rel_l2 < EXACT && e.ratio < EXACT, "{e:?}");
        assert_eq!(e.n, 1024);
        // One point per cell: floor = √(1/N)/‖t‖ = √(1/1024)/√(1/1024) = 1.
        assert!((e.floor - 1.0).abs() < EXACT);
    }

    #[test]
    fn bad_inputs_are_errors() {
        let g = fixtures::mixed(30, 20); // domain [0, 1) × [0, 2/3)
        assert_eq!(cell_error(&[], &g), Err(MetricsError::NoPoints));
        let pts = [DVec2::new(0.5, 0.5), DVec2::new(0.1, 0.7), DVec2::new(2.0, 0.0)];
        match cell_error(&pts, &g) {
            Err(MetricsError::OutsideDomain { index: 1, .. }) => {}
            other => panic!("expected point 1 outside, got {other:?}"),
        }
        let nan = [DVec2::new(f64::NAN, 0.1)];
        assert!(matches!(cell_error(&nan, &g), Err(MetricsError::OutsideDomain { index: 0, .. })));
        let zero = DensityGrid::new(4, 4, vec![0.0; 16]).unwrap();
        assert_eq!(cell_error(&[DVec2::splat(0.5)], &zero), Err(MetricsError::ZeroDensity));
        let opts = CellOptions { cells: 0, ..CellOptions::default() };
        assert!(matches!(cell_error_with(&pts[..1], &g, &opts), Err(MetricsError::BadParameter { .. })));
    }

    #[test]
    fn field_names_match_the_json_contract() {
        // serde serializes the Rust field names (no renames on `CellError`), which Debug shows.
        let g = fixtures::constant(16, 16);
        let e = cell_error(&[DVec2::splat(0.25), DVec2::splat(0.75)], &g).unwrap();
        let fields = format!("{:?}", e);
        for name in ["n:", "rel_l2:", "floor:", "ratio:", "rms_z:", "max_z:"] {
            assert!(fields.contains(name), "missing {name} in {fields}");
        }
    }

    /// Mean ratio and RMS(z) of i.i.d. samples over `seeds` realizations.
    fn mean_iid(g: &DensityGrid, n: usize, seeds: u64) -> (f64, f64, CellError) {
        let mut acc = (0.0, 0.0);
        let mut last = None;
        for seed in 0..seeds {
            let e = cell_error(&density_iid(g, n, seed).unwrap(), g).unwrap();
            acc.0 += e.ratio * e.ratio;
            acc.1 += e.rms_z * e.rms_z;
            last = Some(e);
        }
        ((acc.0 / seeds as f64).sqrt(), (acc.1 / seeds as f64).sqrt(), last.unwrap())
    }

    #[test]
    fn iid_ratio_and_rms_z_are_one() {
        // ratio² = N‖c − t‖² has mean 1 − Σt² (`iid_ratio`², ≈ 0.999 here) and, for Poisson
        // counts, variance ≈ 2Σt² + 1/N ≈ 0.004 (B = 32, Σt² ≈ 2/1024). Over 8 seeds the RMS
        // ratio has s.d. ≈ √(0.004/8)/2 ≈ 0.011: tolerance 0.05 ≈ 4.5 s.d.
        // RMS(z)²: mean 1, variance ≈ 2/K per realization for K ≈ 250 cells (N = 10⁴), so
        // s.d. of the 8-seed RMS ≈ √(2/2000)/2 ≈ 0.016 (plus the multinomial 1 − t ≈ 1):
        // tolerance 0.08.
        for (name, g) in [("mixed", fixtures::mixed(256, 256)), ("mixed 300×200", fixtures::mixed(300, 200))]
        {
            let (ratio, rms_z, e) = mean_iid(&g, 10_000, 8);
            assert!((ratio - e.iid_ratio).abs() < 0.05, "{name}: ratio {ratio} vs {}", e.iid_ratio);
            assert!((rms_z - 1.0).abs() < 0.08, "{name}: rms_z {rms_z}");
            assert!(e.z_cells >= 100, "{name}: only {} z cells", e.z_cells);
        }
    }

    #[test]
    fn jitter_beats_iid() {
        // Stratified jitter: counts per cell are off only by the strata cut by cell edges and
        // the ±1 of the systematic counts; measured ratio 0.41–0.43 and RMS(z) 0.35–0.41 over
        // 10 seeds (s.d. ≈ 0.01). Thresholds 0.6 from the task; i.i.d. gives 1 ± 0.05.
        let g = fixtures::mixed(256, 256);
        let e = cell_error(&density_jittered(&g, 10_000, 1).unwrap(), &g).unwrap();
        assert!(e.ratio < 0.6 && e.rms_z < 0.6, "{e:?}");
    }

    #[test]
    fn y_flip_is_caught() {
        // Control for the y-up convention: samples of a top-heavy density (ρ = 0.05 + y²)
        // reflected vertically put most mass at the bottom: measured rel_l2 ≈ 1.23 with
        // ‖t‖ ≈ 0.04, so ratio = rel_l2·‖t‖·√N ≈ 0.049·√N ≈ 15.5 at N = 10⁵; unflipped, the
        // same samples give ≈ 1 (s.d. ≈ 0.03). Thresholds 8 and 1.2 leave room both ways.
        let g = fixtures::top_heavy(128, 128);
        let pts = density_iid(&g, 100_000, 7).unwrap();
        let straight = cell_error(&pts, &g).unwrap();
        assert!(straight.ratio < 1.2, "{straight:?}");
        let h = g.domain().height;
        let flipped: Vec<DVec2> = pts.iter().map(|p| DVec2::new(p.x, (h - p.y).min(h.next_down()))).collect();
        let e = cell_error(&flipped, &g).unwrap();
        assert!(e.ratio > 8.0, "{e:?}");
    }

    #[test]
    fn z_grid_targets_the_typical_sample() {
        // Constant density: every cell is a typical cell, μ = N/cells ≈ 32.
        let g = fixtures::constant(100, 100);
        let (zx, zy) = z_cell_grid(&g, 32_000, 32.0);
        assert_eq!((zx, zy), (32, 32));
        // Non-square: cells stay square-ish (aspect of the domain 3:2).
        let (zx, zy) = z_cell_grid(&fixtures::constant(300, 200), 32_000 * 6 / 4, 32.0);
        assert!((zx as f64 / zy as f64 - 1.5).abs() < 0.05, "{zx}×{zy}");
    }
}

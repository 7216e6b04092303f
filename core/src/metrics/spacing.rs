//! Local nearest-neighbour spacing of an adaptive point set (METRICS.md §1, δ_p1 for adaptive
//! sets): doubled dots, which a spectrum or a cell count averages away.
//!
//! Each point's planar nearest-neighbour distance is divided by the local d_max,
//! √(2/(√3·n)) at the local count density n = N·ρ̄(x)/∫ρ (samples per unit area, domain
//! units), ρ̄ the density averaged over a square one local mean spacing wide around the point
//! (a photograph's pixels vary within a spacing; the samples follow their average). Points
//! where ρ̄ is below [`LOW_DENSITY`] of the density's maximum, or within [`EDGE_MARGIN`] of the
//! domain's edge (domain units), are left out: their neighbours are few or outside. Reference
//! values: the GBN optimizer 0.83 (1st percentile), tile centroids 0.58, white noise 0.05.

use serde::Serialize;

use super::{MetricsError, validate};
use crate::DVec2;
use crate::density::DensityGrid;
use crate::spectrum::{nearest_rank_quantile, planar_nearest_neighbor_distances};

/// Points where the local density is below this fraction of the maximum are left out.
pub const LOW_DENSITY: f64 = 0.05;

/// Points within this distance of the domain's edge (domain units) are left out.
pub const EDGE_MARGIN: f64 = 0.02;

/// Largest side, in pixels, of the square a point's local density is averaged over.
const MAX_AVERAGE_PX: usize = 64;

/// The local spacing statistics of a point set (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LocalSpacing {
    /// Points counted (not left out).
    pub counted: usize,
    /// The smallest nearest-neighbour distance over the local d_max.
    pub nn_local_min: f64,
    /// Its 1st percentile.
    pub nn_local_p1: f64,
    /// Its 5th percentile.
    pub nn_local_p5: f64,
    /// Its median.
    pub nn_local_median: f64,
}

/// The local spacing of `points` (domain units of `density`) against `density` (module docs).
/// Errors as every metric's: no points, a point outside the domain, a zero density. With no
/// point counted the figures are NaN.
pub fn local_spacing(points: &[DVec2], density: &DensityGrid) -> Result<LocalSpacing, MetricsError> {
    validate(points, density)?;
    let domain = density.domain();
    let (w, h) = (density.width(), density.height());
    let px = w.max(h) as f64; // pixels per domain unit
    let integral = density.integral();
    let max = density.values().iter().copied().fold(0.0, f64::max);
    let n = points.len() as f64;
    // Summed-area table (row-major, row 0 at the top, one leading row and column of zeros).
    let mut sat = vec![0.0; (w + 1) * (h + 1)];
    for row in 0..h {
        let mut run = 0.0;
        for col in 0..w {
            run += density.value(col, row);
            sat[(row + 1) * (w + 1) + col + 1] = sat[row * (w + 1) + col + 1] + run;
        }
    }
    let box_mean = |c0: usize, r0: usize, c1: usize, r1: usize| {
        let at = |c: usize, r: usize| sat[r * (w + 1) + c];
        (at(c1, r1) - at(c0, r1) - at(c1, r0) + at(c0, r0)) / ((c1 - c0) * (r1 - r0)) as f64
    };
    // ρ̄ at a point: the mean over a square of one local spacing, the spacing from the
    // point's own pixel first (one refinement).
    let local = |p: DVec2| -> f64 {
        let (col, row) = density.pixel_of(p).expect("validated: inside the domain");
        let mut rho = density.value(col, row);
        for _ in 0..2 {
            let spacing = if rho > 0.0 { (integral / (n * rho)).sqrt() } else { f64::INFINITY };
            let half = ((spacing * px / 2.0).round() as usize).min(MAX_AVERAGE_PX / 2);
            let (c0, r0) = (col.saturating_sub(half), row.saturating_sub(half));
            let (c1, r1) = ((col + half + 1).min(w), (row + half + 1).min(h));
            rho = box_mean(c0, r0, c1, r1);
        }
        rho
    };
    let inside = |p: DVec2| {
        p.x >= EDGE_MARGIN
            && p.y >= EDGE_MARGIN
            && p.x <= domain.width - EDGE_MARGIN
            && p.y <= domain.height - EDGE_MARGIN
    };
    let mut ratios: Vec<f64> = planar_nearest_neighbor_distances(points)
        .into_iter()
        .zip(points)
        .filter(|(_, p)| inside(**p))
        .filter_map(|(d, p)| {
            let rho = local(*p);
            (rho >= LOW_DENSITY * max && rho > 0.0).then(|| {
                let count_density = n * rho / integral;
                d / (2.0 / (3f64.sqrt() * count_density)).sqrt()
            })
        })
        .collect();
    ratios.sort_by(f64::total_cmp);
    let q = |f: f64| nearest_rank_quantile(&ratios, f);
    Ok(LocalSpacing {
        counted: ratios.len(),
        nn_local_min: q(0.0),
        nn_local_p1: q(0.01),
        nn_local_p5: q(0.05),
        nn_local_median: q(0.5),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{hexagonal_lattice, white_noise};

    /// On a flat density the local spacing is the global one: a hexagonal lattice sits at
    /// d_max (1), white noise has its 1st percentile near √(−ln 0.99/(πN))/d_max ≈ 0.09 (the
    /// control: doubled dots are caught).
    #[test]
    fn flat_density_gives_the_global_figures() {
        let flat = DensityGrid::from_fn(64, 64, |_| 1.0).unwrap();
        let hex = local_spacing(&hexagonal_lattice(4096), &flat).unwrap();
        assert!((hex.nn_local_p1 - 1.0).abs() < 0.03 && (hex.nn_local_median - 1.0).abs() < 0.03, "{hex:?}");
        let white = local_spacing(&white_noise(20_000, 2), &flat).unwrap();
        let expect = (-(0.99f64.ln()) / (std::f64::consts::PI * 20_000.0)).sqrt()
            / (2.0 / (3f64.sqrt() * 20_000.0)).sqrt();
        assert!((white.nn_local_p1 - expect).abs() < 0.25 * expect, "{white:?} vs {expect}");
    }

    /// A lattice twice as dense on the right half of a density twice as high there keeps every
    /// ratio near 1 (each half at its own d_max), and the same points against a flat density do
    /// not (the right half is at 1/√2): the normalisation is local.
    #[test]
    fn each_region_is_measured_at_its_own_density() {
        let grid = |n: usize, x0: f64, x1: f64| -> Vec<DVec2> {
            let side = (n as f64).sqrt() as usize;
            let step = (x1 - x0) / side as f64;
            let rows = (1.0 / step) as usize;
            (0..rows)
                .flat_map(|j| {
                    (0..side).map(move |i| DVec2::new(x0 + (i as f64 + 0.5) * step, (j as f64 + 0.5) * step))
                })
                .collect()
        };
        // Square grids: left half spacing 1/50, right half spacing 1/(50√2) ≈ twice the density.
        let mut points = grid(25 * 25, 0.0, 0.5);
        points.extend(grid(35 * 35, 0.5, 1.0));
        let step = DensityGrid::from_fn(128, 128, |p| if p.x < 0.5 { 1.0 } else { 1.96 }).unwrap();
        let flat = DensityGrid::from_fn(128, 128, |_| 1.0).unwrap();
        let local = local_spacing(&points, &step).unwrap();
        let global = local_spacing(&points, &flat).unwrap();
        // A square grid at its density sits at (√3/2)^{1/2} ≈ 0.93 of d_max.
        assert!((local.nn_local_median - 0.93).abs() < 0.06, "{local:?}");
        assert!(local.nn_local_p5 > 0.88, "{local:?}");
        // Control: against a flat density the dense two thirds sit at 0.81, the rest at 1.13.
        assert!(global.nn_local_p5 < 0.85 && (global.nn_local_median - 0.93).abs() > 0.08, "{global:?}");
        assert!(local_spacing(&[], &flat).is_err());
    }
}

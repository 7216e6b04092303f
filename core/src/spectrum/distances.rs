//! Spacing statistics on the unit torus (METRICS.md §1): the Lagae–Dutré relative radius δ_min
//! and the relative mean nearest-neighbour distance δ_avg.
//!
//! Distances are toroidal (minimum image on [0, 1)²) and found with a uniform bucket grid of
//! about one point per cell, so a realization costs O(N). Points outside [0, 1)² are taken
//! modulo 1.

use rayon::prelude::*;

use crate::DVec2;
use crate::torus::{torus_dist2, wrap_point};

/// The largest possible minimum distance of N points on the unit torus (hexagonal packing),
/// d_max = √(2 / (√3·N)), in unit-torus units. `n` is a point count (possibly a mean, hence f64).
pub fn d_max(n: f64) -> f64 {
    (2.0 / (3f64.sqrt() * n)).sqrt()
}

/// A uniform bucket grid of `side × side` cells over the unit torus (counting sort, no per-cell
/// allocation).
///
/// Invariants: `points` are the input points wrapped into [0, 1)², sorted by cell (row-major,
/// cell (cx, cy) has index cy·side + cx); the points of cell c are
/// `points[start[c]..start[c + 1]]`, and `index[i]` is the input index of `points[i]`.
pub(crate) struct TorusGrid {
    /// Cells per side; cell width 1/side in unit-torus units.
    pub side: usize,
    /// Offsets into `points`, length side² + 1.
    pub start: Vec<usize>,
    /// The wrapped points in cell order.
    pub points: Vec<DVec2>,
    /// Input index of each entry of `points`.
    pub index: Vec<usize>,
}

impl TorusGrid {
    /// Buckets `input` into a `side × side` grid (`side ≥ 1`).
    pub fn new(input: &[DVec2], side: usize) -> Self {
        let side = side.max(1);
        let cells = side * side;
        let wrapped: Vec<DVec2> = input.iter().map(|p| wrap_point(*p)).collect();
        let cell_of: Vec<usize> = wrapped.iter().map(|p| Self::cell_index(side, *p)).collect();
        let mut start = vec![0usize; cells + 1];
        for &c in &cell_of {
            start[c + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let mut fill = start.clone();
        let mut points = vec![DVec2::ZERO; input.len()];
        let mut index = vec![0usize; input.len()];
        for (i, &c) in cell_of.iter().enumerate() {
            points[fill[c]] = wrapped[i];
            index[fill[c]] = i;
            fill[c] += 1;
        }
        Self { side, start, points, index }
    }

    /// Cell (cx, cy) of a wrapped point.
    #[inline]
    pub fn cell_of(side: usize, p: DVec2) -> (usize, usize) {
        let cx = ((p.x * side as f64) as usize).min(side - 1);
        let cy = ((p.y * side as f64) as usize).min(side - 1);
        (cx, cy)
    }

    #[inline]
    fn cell_index(side: usize, p: DVec2) -> usize {
        let (cx, cy) = Self::cell_of(side, p);
        cy * side + cx
    }

    /// The entries (positions in `points`) of the cell at offset (dx, dy) from (cx, cy), wrapped.
    #[inline]
    pub fn cell_range(&self, cx: usize, cy: usize, dx: i64, dy: i64) -> std::ops::Range<usize> {
        let s = self.side as i64;
        let x = (cx as i64 + dx).rem_euclid(s) as usize;
        let y = (cy as i64 + dy).rem_euclid(s) as usize;
        let c = y * self.side + x;
        self.start[c]..self.start[c + 1]
    }

    /// Toroidal distance from entry `i` to its nearest other entry (∞ if there is none).
    ///
    /// Searches square rings of cells around the cell of entry `i`, stopping once the best
    /// distance is no larger than the distance to any cell not yet searched.
    fn nearest_distance(&self, i: usize) -> f64 {
        let p = self.points[i];
        let (cx, cy) = Self::cell_of(self.side, p);
        let h = 1.0 / self.side as f64;
        let mut best2 = f64::INFINITY;
        let visit = |range: std::ops::Range<usize>, best2: &mut f64| {
            for j in range {
                if j != i {
                    *best2 = best2.min(torus_dist2(p, self.points[j]));
                }
            }
        };
        // Ring `side / 2 + 1` is past the whole torus; revisiting wrapped cells is harmless.
        let last_ring = self.side as i64 / 2 + 1;
        for r in 0..=last_ring {
            if r == 0 {
                visit(self.cell_range(cx, cy, 0, 0), &mut best2);
            } else {
                for dx in -r..=r {
                    visit(self.cell_range(cx, cy, dx, -r), &mut best2);
                    visit(self.cell_range(cx, cy, dx, r), &mut best2);
                }
                for dy in (1 - r)..r {
                    visit(self.cell_range(cx, cy, -r, dy), &mut best2);
                    visit(self.cell_range(cx, cy, r, dy), &mut best2);
                }
            }
            // Every cell outside rings 0..=r is at least r·h away from p.
            let reach = r as f64 * h;
            if best2 <= reach * reach {
                break;
            }
        }
        best2.sqrt()
    }
}

/// Entries per parallel work item; fixed so that sums are reduced in a fixed order.
const CHUNK: usize = 1024;

/// The toroidal nearest-neighbour distance of every point, in unit-torus units, in input order.
///
/// Empty for an empty input; ∞ for a single point. O(N) expected time, parallel over points.
pub fn nearest_neighbor_distances(points: &[DVec2]) -> Vec<f64> {
    if points.is_empty() {
        return Vec::new();
    }
    let grid = TorusGrid::new(points, grid_side_for(points.len()));
    let per_entry: Vec<f64> = (0..points.len()).into_par_iter().map(|i| grid.nearest_distance(i)).collect();
    let mut out = vec![0.0; points.len()];
    for (entry, d) in per_entry.into_iter().enumerate() {
        out[grid.index[entry]] = d;
    }
    out
}

/// The nearest-neighbour distance of every point in the **plane** (not on the torus), in input
/// order, for points of a domain whose longer side is at most 1 (the unit square, an image's
/// domain). The points are halved onto [0, ½)² of the unit torus, where no wrapped image is
/// nearer than ½ (one unit of the domain), so toroidal nearest neighbours are planar ones.
pub fn planar_nearest_neighbor_distances(points: &[DVec2]) -> Vec<f64> {
    let halved: Vec<DVec2> = points.iter().map(|p| *p * 0.5).collect();
    let mut out = nearest_neighbor_distances(&halved);
    out.iter_mut().for_each(|d| *d *= 2.0);
    out
}

/// The `q`-quantile (0 ≤ q ≤ 1) of ascending `sorted` values by nearest rank (q = 0: the
/// minimum); NaN if empty.
pub fn nearest_rank_quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let i = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len()) - 1;
    sorted[i]
}

/// Cells per side for about one point per cell (capped at 4096 so the grid stays small).
fn grid_side_for(n: usize) -> usize {
    ((n as f64).sqrt() as usize).clamp(1, 4096)
}

/// Spacing statistics of point sets on the unit torus, relative to [`d_max`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Spacing {
    /// δ_min: minimum toroidal pair distance / d_max(N), averaged over realizations
    /// (dimensionless; 1 for the hexagonal lattice, ≈ 0.01 for white noise at N = 4096).
    pub delta_min: f64,
    /// δ_avg: mean nearest-neighbour distance / d_max(N), averaged over realizations
    /// (dimensionless).
    pub delta_avg: f64,
}

/// δ_min and δ_avg of `sets` (realizations on the unit torus).
///
/// Each realization is normalised by d_max of its own point count; realizations are combined
/// by the **mean** of the per-realization values (δ_min is the mean of the per-realization
/// minima, so that it estimates the expected relative radius of one set, as in METRICS.md §3,
/// not the extreme over all realizations). Realizations with fewer than 2 points are skipped;
/// if none remains both values are NaN. Deterministic: parallel sums are reduced in a fixed
/// order.
pub fn spacing(sets: &[&[DVec2]]) -> Spacing {
    let mut sum_min = 0.0;
    let mut sum_avg = 0.0;
    let mut used = 0usize;
    for set in sets.iter().filter(|s| s.len() >= 2) {
        let grid = TorusGrid::new(set, grid_side_for(set.len()));
        let chunks = set.len().div_ceil(CHUNK);
        let per_chunk: Vec<(f64, f64)> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                (c * CHUNK..((c + 1) * CHUNK).min(set.len())).fold((f64::INFINITY, 0.0), |(lo, sum), i| {
                    let d = grid.nearest_distance(i);
                    (lo.min(d), sum + d)
                })
            })
            .collect();
        let (lo, sum) = per_chunk.iter().fold((f64::INFINITY, 0.0), |(lo, s), &(l, c)| (lo.min(l), s + c));
        let scale = d_max(set.len() as f64);
        sum_min += lo / scale;
        sum_avg += sum / set.len() as f64 / scale;
        used += 1;
    }
    if used == 0 {
        return Spacing { delta_min: f64::NAN, delta_avg: f64::NAN };
    }
    Spacing { delta_min: sum_min / used as f64, delta_avg: sum_avg / used as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{hexagonal_lattice, regular_grid, white_noise};

    /// Brute-force O(N²) nearest-neighbour distances, the reference for the grid search.
    fn brute_nn(points: &[DVec2]) -> Vec<f64> {
        let w: Vec<DVec2> = points.iter().map(|p| wrap_point(*p)).collect();
        (0..w.len())
            .map(|i| {
                (0..w.len())
                    .filter(|&j| j != i)
                    .map(|j| torus_dist2(w[i], w[j]))
                    .fold(f64::INFINITY, f64::min)
                    .sqrt()
            })
            .collect()
    }

    #[test]
    fn grid_search_matches_brute_force() {
        // Sizes that exercise small grids (side 1..3, where rings wrap) and clustered points.
        for (n, seed) in [(2, 1), (3, 2), (7, 3), (40, 4), (1000, 5)] {
            let pts = white_noise(n, seed);
            assert_eq!(nearest_neighbor_distances(&pts), brute_nn(&pts), "n = {n}");
        }
        // Points near the seams and outside [0, 1) (taken modulo 1).
        let seam =
            [DVec2::new(0.999, 0.5), DVec2::new(0.001, 0.5), DVec2::new(1.5, -0.25), DVec2::new(0.52, 0.74)];
        let d = nearest_neighbor_distances(&seam);
        assert!((d[0] - 0.002).abs() < 1e-12 && (d[1] - 0.002).abs() < 1e-12, "{d:?}");
        assert_eq!(d, brute_nn(&seam));
    }

    #[test]
    fn hexagonal_lattice_has_delta_min_one() {
        // The lattice is within ~2% of a perfect hexagonal one (anisotropy of the fit to the
        // torus, see `hexagonal_lattice`), so δ_min and δ_avg are 1 within 0.02.
        let pts = hexagonal_lattice(4096);
        let s = spacing(&[&pts]);
        assert!((s.delta_min - 1.0).abs() < 0.02, "{s:?}");
        assert!((s.delta_avg - 1.0).abs() < 0.02, "{s:?}");
        // Control: a square grid has spacing 1/m = d_max·(√3/2)^{1/2} ≈ 0.9306·d_max.
        let grid = regular_grid(64);
        let s = spacing(&[&grid]);
        assert!((s.delta_min - (3f64.sqrt() / 2.0).sqrt()).abs() < 1e-9, "{s:?}");
    }

    #[test]
    fn white_noise_spacing_matches_theory() {
        // For N uniform points the nearest-neighbour distance has P(d > r) ≈ exp(−Nπr²), so
        // E[d] = 1/(2√N) and δ_avg = 1/(2√N·d_max) = (√3/2)^{1/2}/2 ≈ 0.4653 for any N
        // (edge-free on the torus).
        // Its standard error over 4 × 4096 points is ≈ 0.002; allow 0.01.
        let sets: Vec<Vec<DVec2>> = (0..4).map(|r| white_noise(4096, 77 + r)).collect();
        let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
        let s = spacing(&views);
        let expected = 1.0 / (2.0 * 4096f64.sqrt() * d_max(4096.0));
        assert!((s.delta_avg - expected).abs() < 0.01, "{s:?} vs {expected}");
        // Minimum of N²/2 pair distances: E[δ_min] ≈ 0.0103 at N = 4096 (Rayleigh with
        // P(d_min > r) = exp(−N²πr²/2)); the mean of 4 has a standard deviation ≈ 0.0027.
        assert!(s.delta_min > 0.002 && s.delta_min < 0.02, "{s:?}");
    }

    #[test]
    fn spacing_is_deterministic_and_handles_degenerate_sets() {
        let pts = white_noise(5000, 9);
        assert_eq!(spacing(&[&pts]), spacing(&[&pts]));
        let s = spacing(&[&[DVec2::new(0.5, 0.5)]]);
        assert!(s.delta_min.is_nan() && s.delta_avg.is_nan());
    }
}

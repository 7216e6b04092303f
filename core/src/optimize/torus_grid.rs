//! A uniform bucket grid on the unit torus [0, 1)² for fixed-radius neighbour queries with
//! periodic (minimum-image) distances.
//!
//! Built in O(N) by a counting sort (no per-cell allocation, no per-query allocation), meant to
//! be rebuilt every iteration of an optimizer. Iteration order is deterministic: cells in a
//! fixed offset order (rows of cell offsets from the bottom, each row from the left), and within
//! a cell the points in increasing input index.

use crate::DVec2;
use crate::torus::{minimum_image, wrap_point};

/// Largest number of cells per side of a [`TorusGrid`] (memory guard: 4096² cells ≈ 128 MiB of
/// offsets would already be far more than any point set here needs).
pub const MAX_GRID_SIDE: usize = 4096;

/// A `side × side` bucket grid over the unit torus.
///
/// Invariants: `wrapped[i]` is input point i wrapped into [0, 1)²; the input indices of the
/// points in cell c (row-major, c = cy·side + cx, cell width 1/side) are
/// `order[start[c]..start[c + 1]]` in increasing order, and `sorted[k]` is the position of
/// input point `order[k]` (cell order, for locality).
#[derive(Clone, Debug, Default)]
pub struct TorusGrid {
    side: usize,
    start: Vec<u32>,
    order: Vec<u32>,
    sorted: Vec<DVec2>,
    wrapped: Vec<DVec2>,
    cell: Vec<u32>,
    fill: Vec<u32>,
}

impl TorusGrid {
    /// An empty grid (no points); use [`TorusGrid::rebuild`] to fill it.
    pub fn new() -> Self {
        Self::default()
    }

    /// A grid of `points` (taken modulo 1) with cells at least `cell_size` wide (unit-torus
    /// units); see [`TorusGrid::rebuild`].
    pub fn build(points: &[DVec2], cell_size: f64) -> Self {
        let mut grid = Self::new();
        grid.rebuild(points, cell_size);
        grid
    }

    /// Rebuilds the grid for `points`, reusing its buffers (O(N + side²)).
    ///
    /// The number of cells per side is ⌊1/cell_size⌋, clamped to [1, min(2√N + 1,
    /// [`MAX_GRID_SIDE`])], so each cell is at least `cell_size` wide and the grid has O(N)
    /// cells. A non-finite or non-positive `cell_size` gives a single cell. Points must be
    /// finite (a non-finite coordinate is bucketed into cell 0 and gives meaningless distances)
    /// and fewer than 2³² − 1.
    pub fn rebuild(&mut self, points: &[DVec2], cell_size: f64) {
        assert!(points.len() < u32::MAX as usize, "too many points for a TorusGrid");
        let cap = ((2.0 * (points.len() as f64).sqrt()) as usize + 1).min(MAX_GRID_SIDE);
        let side = if cell_size.is_finite() && cell_size > 0.0 {
            ((1.0 / cell_size).floor() as usize).clamp(1, cap)
        } else {
            1
        };
        self.side = side;
        let cells = side * side;
        self.wrapped.clear();
        self.wrapped.extend(points.iter().map(|&p| wrap_point(p)));
        self.cell.clear();
        self.cell.extend(self.wrapped.iter().map(|&p| {
            let (cx, cy) = cell_of(side, p);
            (cy * side + cx) as u32
        }));
        self.start.clear();
        self.start.resize(cells + 1, 0);
        for &c in &self.cell {
            self.start[c as usize + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.order.clear();
        self.order.resize(points.len(), 0);
        self.sorted.clear();
        self.sorted.resize(points.len(), DVec2::ZERO);
        // `fill[c]`: the next free slot of cell c (stable, so each cell is in input order).
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..cells]);
        for (i, &c) in self.cell.iter().enumerate() {
            let slot = self.fill[c as usize] as usize;
            self.order[slot] = i as u32;
            self.sorted[slot] = self.wrapped[i];
            self.fill[c as usize] += 1;
        }
    }

    /// Number of points in the grid.
    pub fn len(&self) -> usize {
        self.wrapped.len()
    }

    /// Whether the grid holds no point.
    pub fn is_empty(&self) -> bool {
        self.wrapped.is_empty()
    }

    /// Cells per side (cell width 1/side, unit-torus units).
    pub fn side(&self) -> usize {
        self.side
    }

    /// Input point `i` wrapped into [0, 1)².
    pub fn point(&self, i: usize) -> DVec2 {
        self.wrapped[i]
    }

    /// Calls `f(j, delta)` for every point j ≠ i with toroidal distance |delta| ≤ `radius`
    /// from point i, where `delta` is the minimum image of x_j − x_i (unit-torus units).
    ///
    /// Each such j is visited exactly once, in the deterministic order of the module docs.
    /// Pairs whose distance equals `radius` to within rounding may be included or not.
    #[inline]
    pub fn for_each_neighbour(&self, i: usize, radius: f64, mut f: impl FnMut(usize, DVec2)) {
        let p = self.wrapped[i];
        self.for_each_within(p, radius, |j, d| {
            if j != i {
                f(j, d)
            }
        });
    }

    /// Calls `f(j, delta)` for every point j with toroidal distance |delta| ≤ `radius` from `p`
    /// (taken modulo 1), where `delta` is the minimum image of x_j − p (unit-torus units),
    /// including a point at p itself (delta = 0). Each j is visited once; see
    /// [`TorusGrid::for_each_neighbour`].
    pub fn for_each_within(&self, p: DVec2, radius: f64, mut f: impl FnMut(usize, DVec2)) {
        if self.wrapped.is_empty() || radius.is_nan() || radius < 0.0 {
            return;
        }
        let p = wrap_point(p);
        let r2 = radius * radius;
        let side = self.side;
        let h = 1.0 / side as f64;
        let rings = (radius / h).ceil();
        let mut visit = |c: usize| {
            let (a, b) = (self.start[c] as usize, self.start[c + 1] as usize);
            for k in a..b {
                let d = minimum_image(self.sorted[k] - p);
                if d.length_squared() <= r2 {
                    f(self.order[k] as usize, d);
                }
            }
        };
        if 2.0 * rings + 1.0 >= side as f64 {
            // The query square covers the whole torus: visit every cell once.
            (0..side * side).for_each(visit);
            return;
        }
        let rings = rings as i64;
        let (cx, cy) = cell_of(side, p);
        let s = side as i64;
        for dy in -rings..=rings {
            let y = (cy as i64 + dy).rem_euclid(s) as usize;
            for dx in -rings..=rings {
                let x = (cx as i64 + dx).rem_euclid(s) as usize;
                visit(y * side + x);
            }
        }
    }
}

/// Cell (cx, cy) of a point of [0, 1)² in a `side × side` grid.
#[inline]
fn cell_of(side: usize, p: DVec2) -> (usize, usize) {
    let cx = ((p.x * side as f64) as usize).min(side - 1);
    let cy = ((p.y * side as f64) as usize).min(side - 1);
    (cx, cy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::white_noise;

    fn brute(points: &[DVec2], i: usize, radius: f64) -> Vec<(usize, DVec2)> {
        let p = wrap_point(points[i]);
        let mut out: Vec<(usize, DVec2)> = (0..points.len())
            .filter(|&j| j != i)
            .map(|j| (j, minimum_image(wrap_point(points[j]) - p)))
            .filter(|(_, d)| d.length() <= radius)
            .collect();
        out.sort_by_key(|&(j, _)| j);
        out
    }

    #[test]
    fn neighbours_match_brute_force_across_the_wrap() {
        let mut points = white_noise(700, 42);
        // Points hugging the border and corners, some given outside [0, 1)² to test wrapping.
        points.extend([
            DVec2::new(0.0, 0.0),
            DVec2::new(0.999, 0.999),
            DVec2::new(1e-9, 0.5),
            DVec2::new(-0.001, 0.5),
            DVec2::new(0.5, 1.002),
        ]);
        for &(cell, radius) in &[(0.05, 0.05), (0.05, 0.12), (0.3, 0.1), (0.01, 0.6), (0.2, 0.9)] {
            let grid = TorusGrid::build(&points, cell);
            for i in 0..points.len() {
                let mut got = Vec::new();
                grid.for_each_neighbour(i, radius, |j, d| got.push((j, d)));
                // Each j at most once.
                let mut ids: Vec<usize> = got.iter().map(|g| g.0).collect();
                ids.sort_unstable();
                ids.dedup();
                assert_eq!(ids.len(), got.len(), "duplicate neighbour");
                got.sort_by_key(|&(j, _)| j);
                let want = brute(&points, i, radius);
                assert_eq!(got.len(), want.len(), "i = {i}, cell {cell}, radius {radius}");
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!(g.0, w.0);
                    assert!((g.1 - w.1).length() < 1e-12, "{:?} vs {:?}", g.1, w.1);
                }
            }
        }
    }

    #[test]
    fn wrap_neighbour_has_short_delta() {
        let points = [DVec2::new(0.01, 0.5), DVec2::new(0.99, 0.5), DVec2::new(0.5, 0.5)];
        let grid = TorusGrid::build(&points, 0.1);
        let mut got = Vec::new();
        grid.for_each_neighbour(0, 0.05, |j, d| got.push((j, d)));
        assert_eq!(got.len(), 1);
        assert_eq!(got[0].0, 1);
        assert!((got[0].1 - DVec2::new(-0.02, 0.0)).length() < 1e-12);
    }

    #[test]
    fn order_is_deterministic_and_rebuild_reuses() {
        let points = white_noise(300, 7);
        let mut grid = TorusGrid::new();
        assert!(grid.is_empty());
        grid.rebuild(&points, 0.1);
        let collect = |g: &TorusGrid| {
            let mut v = Vec::new();
            g.for_each_neighbour(5, 0.2, |j, _| v.push(j));
            v
        };
        let a = collect(&grid);
        grid.rebuild(&white_noise(50, 1), 0.3);
        grid.rebuild(&points, 0.1);
        assert_eq!(a, collect(&grid));
        assert_eq!(grid.len(), 300);
        // Degenerate cell sizes fall back to one cell and stay correct.
        let one = TorusGrid::build(&points, f64::NAN);
        assert_eq!(one.side(), 1);
        let mut b = collect(&one);
        let mut a2 = a.clone();
        b.sort_unstable();
        a2.sort_unstable();
        assert_eq!(a2, b);
    }
}

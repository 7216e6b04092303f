//! Plotter ordering: a short pen-up tour through the dots (nearest neighbour, then windowed
//! 2-opt), deterministic.

use crate::DVec2;

/// Total pen-up travel of visiting `points` in `order` (from the first to the last, no
/// return), in the points' units.
pub fn travel(points: &[DVec2], order: &[usize]) -> f64 {
    order.windows(2).map(|w| (points[w[1]] - points[w[0]]).length()).sum()
}

/// A uniform grid over the points' bounding box for nearest-unvisited queries.
struct Grid {
    min: DVec2,
    cell: f64,
    cols: usize,
    rows: usize,
    buckets: Vec<Vec<usize>>,
}

impl Grid {
    fn new(points: &[DVec2]) -> Grid {
        let (mut min, mut max) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
        for p in points {
            min = min.min(*p);
            max = max.max(*p);
        }
        let ext = (max - min).max(DVec2::splat(1e-12));
        // About 2 points a cell.
        let cell = (ext.x * ext.y / (points.len() as f64 / 2.0).max(1.0)).sqrt().max(1e-12);
        let cols = ((ext.x / cell).ceil() as usize).clamp(1, 1 << 14);
        let rows = ((ext.y / cell).ceil() as usize).clamp(1, 1 << 14);
        let cell = (ext.x / cols as f64).max(ext.y / rows as f64);
        let mut g = Grid { min, cell, cols, rows, buckets: vec![Vec::new(); cols * rows] };
        for (i, p) in points.iter().enumerate() {
            let b = g.bucket(*p);
            g.buckets[b].push(i);
        }
        g
    }

    fn coords(&self, p: DVec2) -> (usize, usize) {
        let c = ((p.x - self.min.x) / self.cell) as usize;
        let r = ((p.y - self.min.y) / self.cell) as usize;
        (c.min(self.cols - 1), r.min(self.rows - 1))
    }

    fn bucket(&self, p: DVec2) -> usize {
        let (c, r) = self.coords(p);
        r * self.cols + c
    }

    fn remove(&mut self, p: DVec2, i: usize) {
        let b = self.bucket(p);
        if let Some(k) = self.buckets[b].iter().position(|&j| j == i) {
            self.buckets[b].swap_remove(k);
        }
    }

    /// The nearest remaining point to `p` (ties: lower index), searching rings of cells
    /// until the ring distance exceeds the best found.
    fn nearest(&self, points: &[DVec2], p: DVec2) -> Option<usize> {
        let (c0, r0) = self.coords(p);
        let mut best: Option<(f64, usize)> = None;
        let max_ring = self.cols.max(self.rows);
        for ring in 0..=max_ring {
            if let Some((d, _)) = best
                && (ring as f64 - 1.0) * self.cell > d
            {
                break;
            }
            let (rl, rh) = (r0.saturating_sub(ring), (r0 + ring).min(self.rows - 1));
            let (cl, ch) = (c0.saturating_sub(ring), (c0 + ring).min(self.cols - 1));
            for r in rl..=rh {
                for c in cl..=ch {
                    let on_ring = r == rl || r == rh || c == cl || c == ch;
                    if !on_ring {
                        continue;
                    }
                    for &j in &self.buckets[r * self.cols + c] {
                        let d = (points[j] - p).length();
                        if best.is_none_or(|(bd, bj)| d < bd || (d == bd && j < bj)) {
                            best = Some((d, j));
                        }
                    }
                }
            }
        }
        best.map(|(_, j)| j)
    }
}

/// A visiting order of `points` that keeps pen-up travel short: greedy nearest neighbour
/// from the point nearest the origin of the bounding box, then 2-opt moves between tour
/// positions at most `window` apart, repeated while a pass shortens the tour (at most
/// `passes` passes). O(n·window·passes) after the O(n) grid; deterministic.
pub fn plotter_order(points: &[DVec2], window: usize, passes: usize) -> Vec<usize> {
    if points.len() < 3 {
        return (0..points.len()).collect();
    }
    let mut grid = Grid::new(points);
    let start = grid.nearest(points, grid.min).unwrap_or(0);
    let mut order = Vec::with_capacity(points.len());
    let mut current = start;
    grid.remove(points[current], current);
    order.push(current);
    while let Some(next) = grid.nearest(points, points[current]) {
        grid.remove(points[next], next);
        order.push(next);
        current = next;
    }
    let d = |order: &[usize], a: usize, b: usize| (points[order[a]] - points[order[b]]).length();
    for _ in 0..passes {
        let mut improved = false;
        for i in 0..order.len() - 2 {
            for j in (i + 2)..(i + 2 + window).min(order.len() - 1) {
                // Reverse order[i+1..=j]: edges (i, i+1), (j, j+1) become (i, j), (i+1, j+1).
                let o = &order;
                let delta = d(o, i, j) + d(o, i + 1, j + 1) - d(o, i, i + 1) - d(o, j, j + 1);
                if delta < -1e-12 {
                    order[i + 1..=j].reverse();
                    improved = true;
                }
            }
        }
        if !improved {
            break;
        }
    }
    order
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    #[test]
    fn order_is_a_permutation_and_much_shorter_than_input_order() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(4);
        let pts: Vec<DVec2> = (0..3000).map(|_| DVec2::new(rng.random(), rng.random())).collect();
        let order = plotter_order(&pts, 30, 4);
        let mut seen = order.clone();
        seen.sort_unstable();
        assert_eq!(seen, (0..pts.len()).collect::<Vec<_>>());
        let identity: Vec<usize> = (0..pts.len()).collect();
        let (before, after) = (travel(&pts, &identity), travel(&pts, &order));
        // Random order: ≈ 0.52·n; a good tour ≈ 0.7·√(n·A) ≈ 38.
        assert!(after < 0.1 * before, "{after} vs {before}");
        let nn_only = plotter_order(&pts, 0, 0);
        assert!(travel(&pts, &nn_only) >= after, "2-opt never lengthens the tour");
        assert_eq!(order, plotter_order(&pts, 30, 4), "deterministic");
    }

    #[test]
    fn tiny_and_degenerate_inputs() {
        assert!(plotter_order(&[], 10, 2).is_empty());
        assert_eq!(plotter_order(&[DVec2::ONE], 10, 2), vec![0]);
        let same = vec![DVec2::splat(0.5); 10];
        let o = plotter_order(&same, 10, 2);
        assert_eq!(o.len(), 10);
        assert_eq!(travel(&same, &o), 0.0);
    }
}

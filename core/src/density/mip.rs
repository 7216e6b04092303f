//! A max/min/sum pyramid over a pixel grid: O(1) conservative maxima and minima and fast
//! means over rectangles, for culling, thresholds and positivity checks in the sampler.
//!
//! Level 0 is the W×H grid itself (row 0 at the top). Level l has ⌈W/2^l⌉ × ⌈H/2^l⌉ texels;
//! texel (i, j) covers the pixels [i·2^l, (i+1)·2^l) × [j·2^l, (j+1)·2^l) clipped to the image,
//! and stores their maximum, minimum and sum. The top level is 1×1. Memory: the level-0 grid
//! again (three f32 per texel on levels ≥ 1).

use rayon::prelude::*;

/// One level above the base: maximum, minimum and sum of the covered pixels.
#[derive(Clone, Debug, PartialEq)]
struct Level {
    width: usize,
    height: usize,
    max: Vec<f32>,
    min: Vec<f32>,
    sum: Vec<f32>,
}

/// A pixel rectangle [x0, x1) × [y0, y1) in pixel units (x right, y down from the top row),
/// fractional bounds allowed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelRect {
    /// Left edge.
    pub x0: f64,
    /// Top edge.
    pub y0: f64,
    /// Right edge.
    pub x1: f64,
    /// Bottom edge.
    pub y1: f64,
}

/// The pyramid (see the [module docs](self)). Invariants: base values finite and ≥ 0;
/// `levels[l]` is level l + 1.
#[derive(Clone, Debug, PartialEq)]
pub struct MipPyramid {
    width: usize,
    height: usize,
    base: Vec<f32>,
    levels: Vec<Level>,
}

impl MipPyramid {
    /// Builds the pyramid of a W×H row-major grid (values finite, ≥ 0; checked by the
    /// caller). Cost O(W·H).
    pub fn new(width: usize, height: usize, base: Vec<f32>) -> MipPyramid {
        assert_eq!(base.len(), width * height, "grid size");
        let mut levels: Vec<Level> = Vec::new();
        let (mut w, mut h) = (width, height);
        while w > 1 || h > 1 {
            let (nw, nh) = (w.div_ceil(2), h.div_ceil(2));
            let mut max = vec![0f32; nw * nh];
            let mut min = vec![0f32; nw * nh];
            let mut sum = vec![0f32; nw * nh];
            {
                let (pmax, pmin, psum): (&[f32], &[f32], &[f32]) = match levels.last() {
                    Some(l) => (&l.max, &l.min, &l.sum),
                    None => (&base, &base, &base),
                };
                // Rows in parallel: each output row from its own two input rows, the same
                // operations in the same order whatever the thread count.
                let row = |j: usize, max: &mut [f32], min: &mut [f32], sum: &mut [f32]| {
                    for i in 0..nw {
                        let (mut mx, mut mn, mut s) = (0f32, f32::INFINITY, 0f64);
                        for (dj, di) in [(0, 0), (0, 1), (1, 0), (1, 1)] {
                            let (x, y) = (2 * i + di, 2 * j + dj);
                            if x < w && y < h {
                                mx = mx.max(pmax[y * w + x]);
                                mn = mn.min(pmin[y * w + x]);
                                s += f64::from(psum[y * w + x]);
                            }
                        }
                        max[i] = mx;
                        min[i] = mn;
                        sum[i] = s as f32;
                    }
                };
                max.par_chunks_mut(nw)
                    .zip(min.par_chunks_mut(nw))
                    .zip(sum.par_chunks_mut(nw))
                    .enumerate()
                    .for_each(|(j, ((max, min), sum))| row(j, max, min, sum));
            }
            levels.push(Level { width: nw, height: nh, max, min, sum });
            (w, h) = (nw, nh);
        }
        MipPyramid { width, height, base, levels }
    }

    /// Width of the base grid in pixels.
    #[inline]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height of the base grid in pixels.
    #[inline]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The base grid, row-major, row 0 at the top.
    pub fn base(&self) -> &[f32] {
        &self.base
    }

    /// Largest value of the whole grid.
    pub fn global_max(&self) -> f32 {
        self.levels.last().map_or_else(|| self.base.first().copied().unwrap_or(0.0), |l| l.max[0])
    }

    /// Smallest value of the whole grid.
    pub fn global_min(&self) -> f32 {
        self.levels.last().map_or_else(|| self.base.first().copied().unwrap_or(0.0), |l| l.min[0])
    }

    /// Sum of the whole grid (f32 pyramid: relative error ≲ 10⁻⁶).
    pub fn global_sum(&self) -> f64 {
        self.levels
            .last()
            .map_or_else(|| f64::from(self.base.first().copied().unwrap_or(0.0)), |l| f64::from(l.sum[0]))
    }

    /// Memory of the pyramid in bytes (base included).
    pub fn memory_bytes(&self) -> usize {
        4 * self.base.len() + self.levels.iter().map(|l| 12 * l.max.len()).sum::<usize>()
    }

    /// The texels of `level`: width, height, maxima, minima, sums (level 0: the base for all).
    fn texels(&self, level: usize) -> (usize, usize, &[f32], &[f32], &[f32]) {
        if level == 0 {
            (self.width, self.height, &self.base, &self.base, &self.base)
        } else {
            let l = &self.levels[level - 1];
            (l.width, l.height, &l.max, &l.min, &l.sum)
        }
    }

    /// The largest (`max`) or smallest texel over the pixel span [c0, c1) × [r0, r1), read at
    /// the smallest level where the span is at most 4 texels wide and high.
    #[inline]
    fn extreme_over(&self, (c0, c1, r0, r1): (usize, usize, usize, usize), max: bool) -> f32 {
        let mut level = 0;
        while ((c1 - 1) >> level) - (c0 >> level) > 3 || ((r1 - 1) >> level) - (r0 >> level) > 3 {
            level += 1;
        }
        let (w, _, maxima, minima, _) = self.texels(level);
        // Plain comparisons, not f32::max/min (whose NaN handling costs instructions in this
        // innermost loop): texels are never NaN (the grid is checked when it is built).
        let (values, init, fold): (_, _, fn(f32, f32) -> f32) = if max {
            (maxima, 0.0, |m, v| if v > m { v } else { m })
        } else {
            (minima, f32::INFINITY, |m, v| if v < m { v } else { m })
        };
        let mut m = init;
        for j in (r0 >> level)..=((r1 - 1) >> level) {
            for i in (c0 >> level)..=((c1 - 1) >> level) {
                m = fold(m, values[j * w + i]);
            }
        }
        m
    }

    /// The integer pixel span [c0, c1) × [r0, r1) of the pixels whose closed squares meet
    /// `r`, clipped to the grid; `None` if `r` is empty (NaN, inverted) or misses the grid.
    fn span(&self, r: &PixelRect) -> Option<(usize, usize, usize, usize)> {
        let (w, h) = (self.width as f64, self.height as f64);
        if !(r.x0 <= r.x1 && r.y0 <= r.y1) || r.x1 < 0.0 || r.y1 < 0.0 || r.x0 >= w || r.y0 >= h {
            return None;
        }
        // Here x0 < w, x1 ≥ 0 and neither is NaN, so the clamped values are in [0, w].
        let c0 = floor_in_grid(r.x0.max(0.0));
        let r0 = floor_in_grid(r.y0.max(0.0));
        let c1 = ceil_in_grid(r.x1.min(w)).max(c0 + 1).min(self.width);
        let r1 = ceil_in_grid(r.y1.min(h)).max(r0 + 1).min(self.height);
        Some((c0, c1, r0, r1))
    }

    /// An upper bound of the pixel values touched by `r` (every pixel whose closed square meets
    /// it), 0 if `r` misses the grid: the maximum of at most 4×4 texels of the smallest level
    /// where the span is at most 4 texels wide and high (exact for spans up to 4×4 pixels;
    /// otherwise it overestimates by at most the texels' overhang, under one texel a side).
    pub fn max_over(&self, r: &PixelRect) -> f32 {
        let Some(span) = self.span(r) else { return 0.0 };
        self.extreme_over(span, true)
    }

    /// A lower bound of the value at every point of `r` whichever pixel a point on a pixel
    /// edge is read from: the minimum over the pixels within one pixel of `r` (coarser
    /// texels as in [`MipPyramid::max_over`], whose minimum is lower still), and 0 unless `r`
    /// lies inside the grid, [0, W) × [0, H) (a point outside it has no pixel).
    pub fn min_over(&self, r: &PixelRect) -> f32 {
        let (w, h) = (self.width as f64, self.height as f64);
        let inside = 0.0 <= r.x0 && r.x0 <= r.x1 && r.x1 < w && 0.0 <= r.y0 && r.y0 <= r.y1 && r.y1 < h;
        let grown = PixelRect { x0: r.x0 - 1.0, y0: r.y0 - 1.0, x1: r.x1 + 1.0, y1: r.y1 + 1.0 };
        match self.span(&grown) {
            Some(span) if inside => self.extreme_over(span, false),
            _ => 0.0,
        }
    }

    /// The mean value over the area of `r` ∩ grid (0 if empty): texels of the level where the
    /// rectangle's shorter side spans 2 to 4 texels, each weighted by its overlap area and
    /// assumed uniform inside (exact at level 0, i.e. when the shorter side is under 4 pixels,
    /// and whenever the rectangle is texel-aligned). Reads ≈ 16·(aspect ratio) texels.
    pub fn mean_over(&self, r: &PixelRect) -> f64 {
        let clip = |v: f64, n: usize| if v.is_nan() { 0.0 } else { v.clamp(0.0, n as f64) };
        let (x0, x1) = (clip(r.x0, self.width), clip(r.x1, self.width));
        let (y0, y1) = (clip(r.y0, self.height), clip(r.y1, self.height));
        if !(x0 < x1 && y0 < y1) {
            return 0.0;
        }
        let extent = (x1 - x0).min(y1 - y0);
        let level = ((extent / 2.0).log2().floor().max(0.0) as usize).min(self.levels.len());
        let (w, h, _, _, sum) = self.texels(level);
        let size = (1usize << level) as f64;
        let (mut acc, mut area) = (0.0, 0.0);
        let (i0, i1) = ((x0 / size).floor() as usize, ((x1 / size).ceil() as usize).min(w));
        let (j0, j1) = ((y0 / size).floor() as usize, ((y1 / size).ceil() as usize).min(h));
        for j in j0..j1 {
            let (ty0, ty1) = (j as f64 * size, ((j + 1) as f64 * size).min(self.height as f64));
            let oy = (y1.min(ty1) - y0.max(ty0)).max(0.0);
            for i in i0..i1 {
                let (tx0, tx1) = (i as f64 * size, ((i + 1) as f64 * size).min(self.width as f64));
                let ox = (x1.min(tx1) - x0.max(tx0)).max(0.0);
                let texel_area = (tx1 - tx0) * (ty1 - ty0);
                acc += f64::from(sum[j * w + i]) / texel_area * ox * oy;
                area += ox * oy;
            }
        }
        if area > 0.0 { acc / area } else { 0.0 }
    }
}

/// ⌊x⌋ of a pixel coordinate x ∈ [0, 2⁵³): a truncation, which is the floor for x ≥ 0 (and
/// no call to libm's `floor`, which x86-64 without SSE4.1 makes for `f64::floor`).
#[inline(always)]
fn floor_in_grid(x: f64) -> usize {
    x as usize
}

/// ⌈x⌉ of a pixel coordinate x ∈ [0, 2⁵³), without libm's `ceil`: the truncation, plus one
/// if it lies below x (exact: both are integers below 2⁵³ or x itself).
#[inline(always)]
fn ceil_in_grid(x: f64) -> usize {
    let t = x as usize;
    t + usize::from((t as f64) < x)
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    fn random_grid(w: usize, h: usize, seed: u64) -> Vec<f32> {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(seed);
        (0..w * h).map(|_| if rng.random_bool(0.3) { 0.0 } else { rng.random::<f32>() }).collect()
    }

    /// The span's floor and ceil without libm equal `f64::floor` / `f64::ceil` on pixel
    /// coordinates: random values, integers and their neighbours, 0 and the smallest positive.
    #[test]
    fn grid_floor_and_ceil_equal_the_libm_ones() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        let mut xs: Vec<f64> = (0..100_000).map(|_| rng.random::<f64>() * 70_000.0).collect();
        for i in [0u32, 1, 2, 3, 255, 256, 4095, 65_535, 1 << 20] {
            let v = f64::from(i);
            xs.extend([v, v.next_up(), v.next_down().max(0.0), v + 0.5]);
        }
        xs.extend([0.0, f64::from_bits(1), 0.999_999_999_999_999_9]);
        for &x in &xs {
            assert_eq!(floor_in_grid(x), x.floor() as usize, "floor of {x}");
            assert_eq!(ceil_in_grid(x), x.ceil() as usize, "ceil of {x}");
        }
        // Control: the truncation alone is not the ceil.
        assert!(xs.iter().any(|&x| x as usize != x.ceil() as usize));
    }

    /// Max and mean against brute force on random grids (odd sizes) and rectangles.
    #[test]
    fn queries_match_brute_force() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(5);
        for (w, h) in [(1, 1), (1, 7), (13, 5), (64, 64), (37, 100)] {
            let grid = random_grid(w, h, w as u64 * 31 + h as u64);
            let mip = MipPyramid::new(w, h, grid.clone());
            let total: f64 = grid.iter().map(|&v| f64::from(v)).sum();
            assert!((mip.global_sum() - total).abs() <= 1e-5 * total.max(1.0));
            assert_eq!(mip.global_max(), grid.iter().copied().fold(0.0, f32::max));
            for _ in 0..300 {
                let x0 = rng.random_range(-2.0..w as f64 + 1.0);
                let y0 = rng.random_range(-2.0..h as f64 + 1.0);
                let r = PixelRect {
                    x0,
                    y0,
                    x1: x0 + rng.random_range(0.01..w as f64),
                    y1: y0 + rng.random_range(0.01..h as f64),
                };
                // Brute force over touched pixels.
                let (mut bmax, mut bsum, mut barea) = (0f32, 0.0, 0.0);
                for row in 0..h {
                    for col in 0..w {
                        let ox = (r.x1.min(col as f64 + 1.0) - r.x0.max(col as f64)).max(0.0);
                        let oy = (r.y1.min(row as f64 + 1.0) - r.y0.max(row as f64)).max(0.0);
                        if ox > 0.0 && oy > 0.0 {
                            bmax = bmax.max(grid[row * w + col]);
                            bsum += f64::from(grid[row * w + col]) * ox * oy;
                            barea += ox * oy;
                        }
                    }
                }
                let m = mip.max_over(&r);
                assert!(m >= bmax, "{r:?}: {m} < {bmax}");
                if barea > 0.0 {
                    let mean = mip.mean_over(&r);
                    let exact = bsum / barea;
                    // Uniform-texel approximation: within the texel range.
                    assert!(mean >= 0.0 && mean <= f64::from(mip.max_over(&r)) + 1e-6);
                    if (r.x1 - r.x0).min(r.y1 - r.y0) < 4.0 {
                        assert!((mean - exact).abs() < 1e-5, "{r:?}: {mean} vs {exact}");
                    }
                }
            }
            // Outside: zero.
            let out = PixelRect { x0: w as f64 + 1.0, y0: 0.0, x1: w as f64 + 3.0, y1: 2.0 };
            assert_eq!(mip.max_over(&out), 0.0);
            assert_eq!(mip.mean_over(&out), 0.0);
        }
    }

    /// The lower bound holds against brute force (every pixel within one pixel of the
    /// rectangle), is 0 for rectangles not inside the grid, and is tight enough to be useful:
    /// positive over a positive grid, 0 as soon as one zero pixel is near.
    #[test]
    fn min_over_is_a_lower_bound_that_sees_zeros() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        for (w, h) in [(1, 1), (13, 5), (64, 64), (37, 100)] {
            let grid = random_grid(w, h, w as u64 * 7 + h as u64);
            let mip = MipPyramid::new(w, h, grid.clone());
            for _ in 0..300 {
                let x0 = rng.random_range(-1.0..w as f64);
                let y0 = rng.random_range(-1.0..h as f64);
                let r = PixelRect {
                    x0,
                    y0,
                    x1: x0 + rng.random_range(0.0..w as f64 / 2.0),
                    y1: y0 + rng.random_range(0.0..h as f64 / 2.0),
                };
                let m = mip.min_over(&r);
                let inside = r.x0 >= 0.0 && r.y0 >= 0.0 && r.x1 < w as f64 && r.y1 < h as f64;
                if !inside {
                    assert_eq!(m, 0.0, "{r:?}");
                    continue;
                }
                let near = |v0: f64, v1: f64, i: usize| {
                    (i as f64) >= v0.floor() - 1.0 && (i as f64) <= v1.floor() + 1.0
                };
                let brute = (0..h)
                    .flat_map(|row| (0..w).map(move |col| (row, col)))
                    .filter(|&(row, col)| near(r.y0, r.y1, row) && near(r.x0, r.x1, col))
                    .map(|(row, col)| grid[row * w + col])
                    .fold(f32::INFINITY, f32::min);
                assert!(m <= brute, "{r:?}: {m} > {brute}");
            }
        }
        let (w, h) = (64, 64);
        let mut grid = vec![0.5f32; w * h];
        let mip = MipPyramid::new(w, h, grid.clone());
        let r = PixelRect { x0: 10.2, y0: 20.7, x1: 30.0, y1: 22.1 };
        assert_eq!(mip.min_over(&r), 0.5);
        // Control: one zero pixel beside the rectangle is seen, one far away is not.
        grid[23 * w + 31] = 0.0;
        assert_eq!(MipPyramid::new(w, h, grid.clone()).min_over(&r), 0.0);
        grid[23 * w + 31] = 0.5;
        grid[60 * w + 5] = 0.0;
        assert_eq!(MipPyramid::new(w, h, grid).min_over(&r), 0.5);
    }

    /// The bound is tight where it matters: a single bright pixel is found by a rectangle that
    /// touches it and missed by one that does not.
    #[test]
    fn a_single_pixel_is_found_and_only_where_it_is() {
        let (w, h) = (256, 256);
        let mut grid = vec![0f32; w * h];
        grid[100 * w + 37] = 1.0;
        let mip = MipPyramid::new(w, h, grid);
        assert_eq!(mip.max_over(&PixelRect { x0: 30.0, y0: 90.0, x1: 40.0, y1: 101.0 }), 1.0);
        assert_eq!(mip.max_over(&PixelRect { x0: 40.5, y0: 90.0, x1: 42.0, y1: 101.0 }), 0.0);
        assert_eq!(mip.max_over(&PixelRect { x0: 64.0, y0: 20.0, x1: 250.0, y1: 250.0 }), 0.0);
        assert_eq!(mip.max_over(&PixelRect { x0: 37.2, y0: 100.5, x1: 37.3, y1: 100.6 }), 1.0);
        assert!(
            (mip.mean_over(&PixelRect { x0: 0.0, y0: 0.0, x1: 256.0, y1: 256.0 }) - 1.0 / 65536.0).abs()
                < 1e-9
        );
    }
}

//! Type-1 non-uniform FFT in 2D by Gaussian gridding (after Greengard & Lee, *Accelerating the
//! nonuniform fast Fourier transform*, SIAM Review 2004), for real weights.
//!
//! F(m) = Σ_j c_j exp(−2πi s·m·x_j) for integer m ∈ [−K, K]², s the frequency step. With
//! y_j = frac(s·x_j) this is the integer-frequency transform of the points y_j (a 1-periodic
//! function of y), so any step (e.g. s = 1/2 for the peak search) reduces to s = 1.
//!
//! # Method (grid units, G the fine-grid side, u = G·y)
//!
//! 1. Spread: f(n) = Σ_j c_j φ(n − u_j) on the periodic G×G grid, φ(t) = exp(−β|t|²),
//!    truncated to the W×W cells with t ∈ (−W/2, W/2]² per axis (W = [`WIDTH`]).
//! 2. FFT: Σ_n f(n) e^{−2πi m·n/G} ≈ F(m)·φ̂(m_x/G)·φ̂(m_y/G), φ̂(ξ) = √(π/β)·e^{−π²ξ²/β}
//!    (Poisson summation; the other terms are aliases at m ± G).
//! 3. Deconvolve: F(m) ≈ FFT(m) · d(m_x)·d(m_y), d(m) = √(β/π)·e^{π²m²/(βG²)}.
//!
//! With ρ = G/(2K) (oversampling ≥ [`OVERSAMPLING`]) and half-width w = W/2, the truncation error
//! e^{−βw²}·e^{π²K²/(βG²)} and the aliasing error e^{−π²(G−K)²/(βG²)}·e^{π²K²/(βG²)} are equal
//! for β = π(1 − 1/(2ρ))/w, where both are e^{−π(1−1/ρ)w/(1−1/(2ρ))} (ρ = 2: e^{−2.09·w}) of Σ|c_j|
//! per axis (ρ = 2, W = 16: 5·10⁻⁸). Measured (tests, max over the disk): 4–5·10⁻⁸ of the
//! white-noise level √(Σc_j²) of |F|, for unit and for Hann weights, steps 1 and 1/2.
//!
//! # Parallel layout (deterministic, no grid per thread)
//!
//! The real grid is never stored whole. Its rows are cut into strips of H ≥ W rows; points are
//! bucketed (counting sort, index order kept) by the strip of their footprint's first row, so a
//! footprint meets only its own strip and the next. One task per strip spreads the points of
//! its bucket and the previous one into a strip buffer (H × (G + W − 1) reals, the W − 1 padding
//! columns folded periodically afterwards), FFTs pairs of real rows as one complex FFT
//! (z = a + ib ⇒ A(m) = (Z(m) + conj Z(−m))/2, B(m) = (Z(m) − conj Z(−m))/2i) and keeps only
//! the K+1 columns m_x ∈ [0, K] (the rest follows from F(−m) = conj F(m)). The second pass
//! FFTs those K+1 columns (gathered in blocks of [`COLUMN_BLOCK`]) and keeps m_y ∈ [−K, K].
//! Each output is computed by one task in a fixed order, the partition depends on K only, so
//! the result is bit-identical for any thread count.
//!
//! Memory: the kept columns, G·(K+1) complex values (410 MB at K = 2500, G = 10240; stored
//! strip-major, each strip's K+1 columns of H rows contiguous, so that the second pass reads
//! runs of H values; the storage is the caller's, reusable), the points bucketed (24 bytes
//! each) and per-task buffers of a few MB; the caller's output array is written in place (no
//! complex copy of the half plane). Measured peak RSS of the periodogram at N = 10⁶,
//! K = 2500: 531 MB (with the 16 MB of input points; the 200 MB output reuses the grid).

use std::sync::Arc;

use rayon::prelude::*;
use rustfft::{Fft, FftPlanner};

use super::periodogram::C64;
use crate::DVec2;

/// Footprint width W of the Gaussian, in fine-grid cells per axis (even).
pub(crate) const WIDTH: usize = 16;

/// Half-width w = W/2 in cells.
const HALF: usize = WIDTH / 2;

/// Minimum ratio of the fine-grid side G to the number of modes 2K (before rounding G up to a
/// 5-smooth size).
pub(crate) const OVERSAMPLING: f64 = 2.0;

/// Preferred strip height in rows (a strip buffer is H·(G + W − 1)·8 bytes: 2.6 MB at
/// G = 10240, H = 32); the actual height is the smallest divisor of G that is ≥ max(W, this).
const STRIP_ROWS: usize = 32;

/// Columns gathered per task in the second FFT pass.
const COLUMN_BLOCK: usize = 8;

/// Fine-grid side for `kmax`: the smallest even 2^a·3^b·5^c ≥ max(OVERSAMPLING·(2K + 1), 2W)
/// (even: rustfft is 15–35% slower on the odd 5-smooth sizes, e.g. 10125 vs 10240, 3125 vs 3200).
pub(crate) fn grid_size(kmax: usize) -> usize {
    let min = ((OVERSAMPLING * (2 * kmax + 1) as f64).ceil() as usize).max(2 * WIDTH);
    (min..)
        .find(|&n| {
            if !n.is_multiple_of(2) {
                return false;
            }
            let mut n = n;
            for p in [2, 3, 5] {
                while n.is_multiple_of(p) {
                    n /= p;
                }
            }
            n == 1
        })
        .expect("5-smooth numbers are unbounded")
}

/// Length in f64 of the scratch `grid` of [`nufft_half_into`] for `kmax`: 2·G·(K+1) (the kept
/// columns, complex).
pub(crate) fn grid_len(kmax: usize) -> usize {
    2 * grid_size(kmax) * (kmax + 1)
}

/// Gaussian exponent β (per squared grid cell) balancing truncation and aliasing (module docs).
fn gaussian_beta(kmax: usize, g: usize) -> f64 {
    let rho = g as f64 / (2 * kmax.max(1)) as f64;
    std::f64::consts::PI * (1.0 - 0.5 / rho) / HALF as f64
}

/// The deconvolution factors d(m) = √(β/π)·e^{π²m²/(βG²)} for m = 0..=`kmax` (module docs,
/// step 3), shared by type 1 and type 2.
fn deconvolution(kmax: usize, beta: f64, g: usize) -> Vec<f64> {
    let gf = g as f64;
    (0..=kmax)
        .map(|m| {
            let xi = m as f64 / gf;
            (beta / std::f64::consts::PI).sqrt() * (std::f64::consts::PI.powi(2) * xi * xi / beta).exp()
        })
        .collect()
}

/// exp(−β a²) for the footprint offsets a = 0..W (the recurrence table of [`footprint`]).
fn footprint_table(beta: f64) -> [f64; WIDTH] {
    std::array::from_fn(|a| (-beta * (a * a) as f64).exp())
}

/// The grid coordinate G·frac(t) ∈ [0, G) of a coordinate t (periodic with period 1).
fn to_grid(t: f64, gf: f64) -> f64 {
    let u = (t - t.floor()) * gf;
    if u >= gf { 0.0 } else { u }
}

/// Type-1 NUFFT of real weights `weights` (or 1) at the points: F(m) = Σ_j c_j e^{−2πi s·m·x_j}
/// for m in the half plane mx ∈ [0, K], my ∈ [−K, K] (K = `kmax`, s = `step`), every entry of
/// the half square, as a half-plane array (see [`super::periodogram::half_index`]).
#[cfg(test)]
pub(crate) fn nufft_half(points: &[DVec2], weights: Option<&[f64]>, kmax: usize, step: f64) -> Vec<C64> {
    let mut data = vec![C64::new(0.0, 0.0); (kmax + 1) * (2 * kmax + 1)];
    nufft_half_into(points, weights, kmax, step, &mut Vec::new(), &mut data, |d, f| *d = f);
    data
}

/// The type-1 NUFFT F(m) = Σ_j c_j e^{−2πi s·m·x_j} (c_j = `weights[j]` or 1, s = `step`) at
/// every m of the half square mx ∈ [0, K], my ∈ [−K, K] (K = `kmax`), each value delivered once
/// to `store(&mut out[i], F(m))` with `out` a half-plane array (see
/// [`super::periodogram::half_index`]): e.g. to accumulate |F|² without a complex copy.
/// Error ≤ 5·10⁻⁸·√(Σc²) per value (module docs); bit-identical for any thread count.
///
/// `grid` is scratch storage for the kept columns (grown to [`grid_len`]`(kmax)` if shorter,
/// contents ignored and left unspecified): reusing it across calls, and afterwards for the
/// caller's own output, saves the page faults of a fresh 2·G·(K+1)·8-byte allocation
/// (≈ 100 000 at K = 2500, ≈ 0.25 s of kernel time on the reference VM).
pub(crate) fn nufft_half_into<T: Send>(
    points: &[DVec2],
    weights: Option<&[f64]>,
    kmax: usize,
    step: f64,
    grid: &mut Vec<f64>,
    out: &mut [T],
    store: impl Fn(&mut T, C64) + Sync,
) {
    assert_eq!(out.len(), (kmax + 1) * (2 * kmax + 1), "half-plane layout");
    if let Some(w) = weights {
        assert_eq!(w.len(), points.len(), "one weight per point");
    }
    let g = grid_size(kmax);
    let beta = gaussian_beta(kmax, g);
    let h = (WIDTH.max(STRIP_ROWS)..=g).find(|&d| g.is_multiple_of(d)).expect("g divides itself");
    let n_strips = g / h;
    let gf = g as f64;

    // Grid coordinates u = G·frac(s·x) ∈ [0, G), bucketed by the strip of the first footprint row.
    let to_grid = |t: f64| to_grid(t, gf);
    let first = |u: f64| u.floor() as i64 - (HALF as i64 - 1);
    let strip_of: Vec<u32> = points
        .par_iter()
        .map(|p| (first(to_grid(step * p.y)).rem_euclid(g as i64) as usize / h) as u32)
        .collect();
    let mut start = vec![0usize; n_strips + 1];
    for &s in &strip_of {
        start[s as usize + 1] += 1;
    }
    for s in 0..n_strips {
        start[s + 1] += start[s];
    }
    let mut fill = start.clone();
    let mut sources = vec![[0.0f64; 3]; points.len()];
    for (j, (p, &s)) in points.iter().zip(&strip_of).enumerate() {
        let c = weights.map_or(1.0, |w| w[j]);
        sources[fill[s as usize]] = [to_grid(step * p.x), to_grid(step * p.y), c];
        fill[s as usize] += 1;
    }
    drop(strip_of);

    let mut planner = FftPlanner::<f64>::new();
    let fft: Arc<dyn Fft<f64>> = planner.plan_fft_forward(g);
    let k1 = kmax + 1;
    let table = footprint_table(beta);

    // Pass 1: spread strip by strip, FFT the rows, keep columns 0..=K. Strip s of `kept` is
    // [mx][row in strip], re and im interleaved: kept[2·(s·h·(K+1) + mx·h + r) + {0, 1}].
    // Every entry is overwritten, so the caller's scratch is reused as it is (no zeroing).
    if grid.len() < grid_len(kmax) {
        // A fresh zeroed allocation (calloc: pages mapped on first touch, by the parallel
        // strip tasks) rather than `resize`, which would zero it serially.
        *grid = vec![0.0; grid_len(kmax)];
    }
    let kept = &mut grid[..2 * g * k1];
    let gp = g + WIDTH - 1;
    kept.par_chunks_mut(2 * h * k1).enumerate().for_each_init(
        || {
            (
                vec![0.0f64; h * gp],
                vec![C64::new(0.0, 0.0); g],
                vec![C64::new(0.0, 0.0); fft.get_inplace_scratch_len()],
            )
        },
        |(buf, line, scratch), (s, out)| {
            buf.fill(0.0);
            let row0 = s * h;
            let buckets: &[usize] = if n_strips == 1 { &[0] } else { &[(s + n_strips - 1) % n_strips, s] };
            for &b in buckets {
                for &[u, v, c] in &sources[start[b]..start[b + 1]] {
                    let m0 = first(v).rem_euclid(g as i64) as usize;
                    let n0 = u.floor() as usize; // padded column of the first footprint cell
                    let wx = footprint(u, beta, &table);
                    let wy = footprint(v, beta, &table);
                    for (bq, wyb) in wy.iter().enumerate() {
                        let mut row = m0 + bq;
                        while row >= g {
                            row -= g;
                        }
                        let Some(r) = row.checked_sub(row0).filter(|&r| r < h) else {
                            continue;
                        };
                        let f = c * wyb;
                        let dst: &mut [f64; WIDTH] =
                            (&mut buf[r * gp + n0..r * gp + n0 + WIDTH]).try_into().expect("W cells");
                        for (d, w) in dst.iter_mut().zip(&wx) {
                            *d += f * w;
                        }
                    }
                }
            }
            // Row FFTs, two real rows per complex FFT.
            for r in (0..h).step_by(2) {
                let pair = r + 1 < h;
                let second = pair.then(|| &buf[(r + 1) * gp..(r + 2) * gp]);
                fold_rows(&buf[r * gp..(r + 1) * gp], second, g, line);
                fft.process_with_scratch(line, scratch);
                for m in 0..k1 {
                    let z = line[m];
                    let zc = line[if m == 0 { 0 } else { g - m }].conj();
                    let a = (z + zc) * 0.5;
                    let i = 2 * (m * h + r);
                    out[i] = a.re;
                    out[i + 1] = a.im;
                    if pair {
                        let d = z - zc; // B = d / 2i = (d.im − i·d.re) / 2
                        out[i + 2] = d.im * 0.5;
                        out[i + 3] = -d.re * 0.5;
                    }
                }
            }
        },
    );

    // Pass 2: FFT the kept columns along y, keep rows −K..=K, deconvolve.
    let col = 2 * kmax + 1;
    let deconv = deconvolution(kmax, beta, g);
    let kept = &*kept;
    let gi = g as i64;
    out.par_chunks_mut(COLUMN_BLOCK * col).enumerate().for_each_init(
        || {
            (
                vec![C64::new(0.0, 0.0); COLUMN_BLOCK * g],
                vec![C64::new(0.0, 0.0); fft.get_inplace_scratch_len()],
            )
        },
        |(cols, scratch), (blk, out)| {
            let mx0 = blk * COLUMN_BLOCK;
            let nc = out.len() / col;
            let cols = &mut cols[..nc * g];
            // Strip-major `kept`: column mx of strip s is the run kept[s·h·(K+1) + mx·h ..][..h].
            for (s, strip) in kept.chunks_exact(2 * h * k1).enumerate() {
                for c in 0..nc {
                    let src = &strip[2 * (mx0 + c) * h..2 * (mx0 + c + 1) * h];
                    let dst = &mut cols[c * g + s * h..c * g + (s + 1) * h];
                    for (d, v) in dst.iter_mut().zip(src.chunks_exact(2)) {
                        *d = C64::new(v[0], v[1]);
                    }
                }
            }
            fft.process_with_scratch(cols, scratch);
            for c in 0..nc {
                let dx = deconv[mx0 + c];
                let src = &cols[c * g..(c + 1) * g];
                let dst = &mut out[c * col..(c + 1) * col];
                for (i, d) in dst.iter_mut().enumerate() {
                    let my = i as i64 - kmax as i64;
                    let z = src[if my < 0 { my + gi } else { my } as usize];
                    store(d, z * (dx * deconv[my.unsigned_abs() as usize]));
                }
            }
        },
    );
}

/// The type-2 NUFFT f_j = Σ_m B(m)·e^{−2πi m·x_j} of coefficients B over the half square
/// mx ∈ [0, K], my ∈ [−K, K] (K = `kmax`), at every point. `coefficients` has the
/// half-plane layout `[mx·(2K+1) + (my + K)]` (see [`super::periodogram::half_index`]), but
/// every entry is its own m, (0, −my) too; the other half plane does not enter (for a real
/// sum pass one of each ±m pair and take Re or Im of the result).
///
/// The adjoint of [`nufft_half_into`]'s gridding, with the same Gaussian φ, grid and
/// deconvolution d: f_j ≈ Σ_n φ(n − u_j)·h(n) with h(n) = Σ_m B(m)·d(mx)·d(my)·e^{−2πi m·n/G}
/// (one 2D FFT of the G×G grid), so its error per value is that of type 1 (module docs; test
/// `type2_matches_the_direct_sum`: ≤ 10⁻⁶ of √(Σ|B|²)). Each point is interpolated on its own: bit-identical for any
/// thread count. Memory: the G×G complex grid (G = [`grid_size`]`(kmax)`), meant for small K
/// (≈ 3 MB at K = 100).
pub(crate) fn nufft_type2_half(points: &[DVec2], coefficients: &[C64], kmax: usize) -> Vec<C64> {
    assert_eq!(coefficients.len(), (kmax + 1) * (2 * kmax + 1), "half-plane layout");
    let g = grid_size(kmax);
    let beta = gaussian_beta(kmax, g);
    let gf = g as f64;
    let d = deconvolution(kmax, beta, g);
    // The deconvolved coefficients on the periodic grid, row-major [my mod G][mx].
    let mut grid = vec![C64::new(0.0, 0.0); g * g];
    let k = kmax as i64;
    for mx in 0..=k {
        for my in -k..=k {
            let b = coefficients[mx as usize * (2 * kmax + 1) + (my + k) as usize];
            grid[my.rem_euclid(g as i64) as usize * g + mx as usize] =
                b * (d[mx as usize] * d[my.unsigned_abs() as usize]);
        }
    }
    // h(n) = Σ_m ĥ(m)·e^{−2πi m·n/G}: forward FFTs of the rows (along x), then of the columns.
    let mut planner = FftPlanner::<f64>::new();
    let fft: Arc<dyn Fft<f64>> = planner.plan_fft_forward(g);
    let transform = |grid: &mut [C64]| {
        grid.par_chunks_mut(g).for_each_init(
            || vec![C64::new(0.0, 0.0); fft.get_inplace_scratch_len()],
            |scratch, row| fft.process_with_scratch(row, scratch),
        );
    };
    transform(&mut grid);
    let mut columns = vec![C64::new(0.0, 0.0); g * g];
    for (y, row) in grid.chunks_exact(g).enumerate() {
        for (x, v) in row.iter().enumerate() {
            columns[x * g + y] = *v;
        }
    }
    transform(&mut columns);
    // columns[nx·G + ny] = h(nx, ny).
    let table = footprint_table(beta);
    let first = |u: f64| (u.floor() as i64 - (HALF as i64 - 1)).rem_euclid(g as i64) as usize;
    points
        .par_iter()
        .map(|p| {
            let (u, v) = (to_grid(p.x, gf), to_grid(p.y, gf));
            let (wx, wy) = (footprint(u, beta, &table), footprint(v, beta, &table));
            let (n0, m0) = (first(u), first(v));
            let mut sum = C64::new(0.0, 0.0);
            for (a, wxa) in wx.iter().enumerate() {
                let column = &columns[(n0 + a) % g * g..][..g];
                let mut inner = C64::new(0.0, 0.0);
                for (b, wyb) in wy.iter().enumerate() {
                    inner += column[(m0 + b) % g] * *wyb;
                }
                sum += inner * *wxa;
            }
            sum
        })
        .collect()
}

/// Gaussian weights exp(−β(n0 + a − u)²) of the W cells a = 0..W starting at
/// n0 = ⌊u⌋ − (w − 1), by the recurrence e^{−β(d+a)²} = e^{−βd²}·(e^{−2βd})^a·e^{−βa²}
/// (d = n0 − u ∈ (−w, 1 − w]; relative error ≈ W ulp).
#[inline(always)]
fn footprint(u: f64, beta: f64, table: &[f64; WIDTH]) -> [f64; WIDTH] {
    let d = (u.floor() - (HALF as f64 - 1.0)) - u;
    let e1 = (-beta * d * d).exp();
    let e2 = (-2.0 * beta * d).exp();
    let mut out = [0.0; WIDTH];
    let mut p = e1;
    for (o, t) in out.iter_mut().zip(table) {
        *o = p * t;
        p *= e2;
    }
    out
}

/// Folds one or two padded strip rows (padded column p ↔ grid column p − (w − 1) mod G) into
/// `line` as its real and imaginary parts (imaginary 0 without a second row).
fn fold_rows(a: &[f64], b: Option<&[f64]>, g: usize, line: &mut [C64]) {
    let off = HALF - 1;
    match b {
        Some(b) => {
            for ((z, &x), &y) in line.iter_mut().zip(&a[off..off + g]).zip(&b[off..off + g]) {
                *z = C64::new(x, y);
            }
        }
        None => {
            for (z, &x) in line.iter_mut().zip(&a[off..off + g]) {
                *z = C64::new(x, 0.0);
            }
        }
    }
    // The W − 1 padding columns, wrapped periodically (G ≥ 2W: at most one turn).
    for p in (0..off).chain(off + g..a.len()) {
        let n = (p + g - off) % g;
        line[n].re += a[p];
        if let Some(b) = b {
            line[n].im += b[p];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::periodogram::test_sets::*;
    use crate::spectrum::periodogram::{dft_half, half_index};

    /// Max |F_nufft − F_exact| over the disk |m| ≤ K, relative to √(Σc²) (the white-noise
    /// level of |F|).
    fn max_error(points: &[DVec2], weights: Option<&[f64]>, kmax: usize, step: f64) -> f64 {
        let fast = nufft_half(points, weights, kmax, step);
        let exact = dft_half(points, weights, kmax, (kmax * kmax) as f64, step);
        let level = weights.map_or(points.len() as f64, |w| w.iter().map(|c| c * c).sum()).sqrt();
        let k = kmax as i64;
        let mut err = 0.0f64;
        for mx in 0..=k {
            for my in -k..=k {
                if mx * mx + my * my <= k * k {
                    let i = half_index(kmax, mx, my);
                    err = err.max((fast[i] - exact[i]).norm() / level);
                }
            }
        }
        err
    }

    /// Target accuracy of the fast path relative to the white-noise level (the brief: ≈ 1e-6
    /// or better). The bound from the module docs is ≈ 2·e^{−2.09·8} ≈ 1e-7 per value.
    const NUFFT_REL: f64 = 1e-6;

    #[test]
    fn matches_exact_dft() {
        // kmax 2 and 9: one strip (G = 32, 40), footprints wrapping the whole grid; 30 and 100:
        // several strips (G = 128, 432 with strips of 32 and 36 rows).
        let pts = white(2000, 3);
        let w: Vec<f64> = pts.iter().map(|p| 0.5 + p.x * p.y).collect();
        for kmax in [2, 9, 30, 100] {
            for (weights, step) in [(None, 1.0), (Some(w.as_slice()), 0.5), (Some(w.as_slice()), 1.0)] {
                let e = max_error(&pts, weights, kmax, step);
                eprintln!(
                    "NUFFT vs exact DFT, kmax {kmax}, step {step}, weighted {}: {e:.2e}",
                    weights.is_some()
                );
                assert!(e < NUFFT_REL, "kmax {kmax}, step {step}: {e:e}");
            }
        }
    }

    #[test]
    fn handles_border_and_outside_points() {
        let pts = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0 - f64::EPSILON / 2.0, 1.0 - f64::EPSILON / 2.0),
            DVec2::new(-1e-300, 0.5),
            DVec2::new(2.75, -3.1),
            DVec2::new(0.5, 0.999_999_999_999),
        ];
        for step in [1.0, 0.5] {
            assert!(max_error(&pts, None, 20, step) < NUFFT_REL);
        }
    }

    #[test]
    fn footprint_recurrence_matches_direct_and_truncates_at_the_bound() {
        let kmax = 30;
        let g = grid_size(kmax);
        let beta = gaussian_beta(kmax, g);
        let table = footprint_table(beta);
        for u in [0.0, 0.37 * g as f64, g as f64 - 1e-9] {
            let full = footprint(u, beta, &table);
            for (a, f) in full.iter().enumerate() {
                let d = (-beta * ((u.floor() - (HALF as f64 - 1.0) + a as f64) - u).powi(2)).exp();
                // Recurrence: ≈ W multiplications, each ≤ 1 ulp.
                assert!((f - d).abs() <= 1e-14 * d, "u {u}, cell {a}: recurrence {f} vs {d}");
            }
            // Weight at the footprint's edge, ≈ e^{−β·w²}·(…): the truncation level of the
            // module docs, ≈ 1e-8 for w = 8 (edge cell at distance ∈ (7, 8]).
            let edge = full[0].min(full[WIDTH - 1]);
            eprintln!("edge weight at u = {u}: {edge:.2e}");
            assert!(edge < 1e-6, "edge weight {edge:e}");
        }
    }

    #[test]
    fn error_metric_control() {
        // Control for `matches_exact_dft`: a transform at the wrong frequency step (an O(1)
        // error) must fail the same threshold by orders of magnitude.
        let pts = white(500, 9);
        let fast = nufft_half(&pts, None, 20, 0.5);
        let exact = dft_half(&pts, None, 20, 400.0, 1.0);
        let level = (pts.len() as f64).sqrt();
        let err = (0..=20i64)
            .flat_map(|mx| (-20..=20i64).map(move |my| (mx, my)))
            .filter(|&(mx, my)| mx * mx + my * my <= 400)
            .map(|(mx, my)| (fast[half_index(20, mx, my)] - exact[half_index(20, mx, my)]).norm() / level)
            .fold(0.0, f64::max);
        assert!(err > 1e3 * NUFFT_REL, "{err}");
    }

    /// Type 2 against the direct sum, relative to √(Σ|B|²); control: the conjugate coefficients
    /// (the other half plane's sum) miss by O(1).
    #[test]
    fn type2_matches_the_direct_sum() {
        let pts = white(500, 4);
        for kmax in [3, 40] {
            let k = kmax as i64;
            let coefficients: Vec<C64> = (0..(kmax + 1) * (2 * kmax + 1))
                .map(|i| C64::new((i as f64 * 0.37).sin(), (i as f64 * 0.11).cos()))
                .collect();
            let level = coefficients.iter().map(|b| b.norm_sqr()).sum::<f64>().sqrt();
            let direct = |p: DVec2, conj: bool| {
                let mut sum = C64::new(0.0, 0.0);
                for mx in 0..=k {
                    for my in -k..=k {
                        let b = coefficients[mx as usize * (2 * kmax + 1) + (my + k) as usize];
                        let b = if conj { b.conj() } else { b };
                        let theta = -std::f64::consts::TAU * (mx as f64 * p.x + my as f64 * p.y);
                        sum += b * C64::new(theta.cos(), theta.sin());
                    }
                }
                sum
            };
            let fast = nufft_type2_half(&pts, &coefficients, kmax);
            let error = |conj: bool| {
                pts.iter().zip(&fast).map(|(p, f)| (f - direct(*p, conj)).norm() / level).fold(0.0, f64::max)
            };
            let e = error(false);
            eprintln!("type-2 NUFFT vs direct, kmax {kmax}: {e:.2e}");
            assert!(e < NUFFT_REL, "kmax {kmax}: {e:e}");
            assert!(error(true) > 1e3 * NUFFT_REL, "control {}", error(true));
        }
    }

    #[test]
    fn grid_sizes_are_even_5_smooth_and_oversampled() {
        for kmax in [0, 1, 2, 9, 30, 100, 320, 768, 2500] {
            let g = grid_size(kmax);
            assert!(
                g.is_multiple_of(2) && g as f64 >= OVERSAMPLING * (2 * kmax + 1) as f64 && g >= 2 * WIDTH
            );
            let mut r = g;
            for p in [2, 3, 5] {
                while r.is_multiple_of(p) {
                    r /= p;
                }
            }
            assert_eq!(r, 1, "{g}");
        }
        assert_eq!(grid_size(2500), 10240);
    }

    #[test]
    fn bit_identical_for_one_and_two_threads() {
        let pts = white(5000, 12);
        let run = |t| with_threads(t, || nufft_half(&pts, None, 200, 1.0));
        let (a, b) = (run(1), run(2));
        assert!(
            a.iter()
                .zip(&b)
                .all(|(x, y)| x.re.to_bits() == y.re.to_bits() && x.im.to_bits() == y.im.to_bits())
        );
    }
}

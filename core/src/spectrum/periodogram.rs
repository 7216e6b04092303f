//! The periodogram of a point set at integer frequencies.
//!
//! Three evaluations share one output layout ([`Periodogram`]):
//! - [`periodogram_naive`]: the direct sum, single-threaded, the test reference;
//! - [`Method::Exact`]: the same DFT as a blocked complex matrix product F = E_x·E_yᵀ
//!   (METRICS.md §1), parallel and deterministic;
//! - [`Method::Fast`]: a type-1 non-uniform FFT by Gaussian gridding (see `nufft.rs`), tested
//!   against the exact DFT.
//!
//! # Exact DFT: structure and blocking
//!
//! With E_x[kx, j] = exp(−2πi kx x_j) = a + ib and E_y[ky, j] = exp(−2πi ky y_j) = c + id (weights,
//! if any, folded into a and b), the quadrant kx, ky ≥ 0 needs only four real sums per frequency,
//! S = (Σac, Σbd, Σad, Σbc), and gives two frequencies at once:
//!
//! ```text
//!   F( kx, ky) = Σ E_x·E_y       = (Σac − Σbd) + i(Σad + Σbc)
//!   F(−kx, ky) = Σ conj(E_x)·E_y = (Σac + Σbd) + i(Σad − Σbc)
//! ```
//!
//! and F(−k) = conj F(k) for real weights gives the rest of the plane. So only the tables for
//! kx, ky ∈ [0, K] are built, from `sin_cos` of phases θ = 2π·frac(k·x) reduced in f64 (at
//! k = multiples of [`PHASE_BLOCK`] and k < [`PHASE_BLOCK`], the other rows as one complex
//! product of two of those: a few ulp, no error growth with k).
//!
//! The points are processed in chunks of [`POINT_CHUNK`] (the tables of one chunk,
//! 2·(K+1)·chunk complex values, 2.6 MB at K = 320, stay in L2/L3); within a chunk one rayon task per block of [`ROW_BLOCK`] ky rows
//! runs the kernel on 2 rows × 1 kx at a time, j innermost in [`LANES`] independent
//! accumulators (SoA re/im arrays, auto-vectorised), so each E_x load serves 2 rows
//! and each E_x row stays in L1 for the whole block.
//!
//! Determinism: every output is summed by one task in a fixed order (chunks in order, lanes in
//! order, then the lane reduction in order); the partition into tasks is fixed by K, never by
//! the thread count, so the result is bit-identical for any rayon pool.

use rayon::prelude::*;
use rustfft::num_complex::Complex;

use super::nufft;
use crate::DVec2;

/// Complex f64, the element type of half-plane transforms (see [`half_index`]).
pub(crate) type C64 = Complex<f64>;

/// An averaged periodogram on the integer frequencies of the disk |k| ≤ `kmax`.
///
/// Invariants:
/// - `power` is a `(2·kmax + 1)²` row-major array indexed by `(ky + kmax) * side + (kx + kmax)`;
/// - entries with |k| > kmax are `NaN` (not computed), the DC entry k = 0 is `NaN` too
///   (its value would be N);
/// - P(−k) = P(k) exactly (the array is symmetric);
/// - values are the mean over `realizations` point sets of |Σ_j exp(−2πi k·x_j)|² / N_r.
#[derive(Clone, Debug, PartialEq)]
pub struct Periodogram {
    /// Largest frequency radius evaluated, in integer frequency units.
    pub kmax: usize,
    /// Mean number of points per realization.
    pub n: f64,
    /// Number of point sets averaged.
    pub realizations: usize,
    /// Power values, see the type's invariants.
    pub power: Vec<f64>,
}

impl Periodogram {
    /// Side of the square array, `2·kmax + 1`.
    pub fn side(&self) -> usize {
        2 * self.kmax + 1
    }

    /// Power at integer frequency (kx, ky), or `None` outside the evaluated disk or at DC.
    pub fn get(&self, kx: i64, ky: i64) -> Option<f64> {
        let k = self.kmax as i64;
        if kx.abs() > k || ky.abs() > k {
            return None;
        }
        let v = self.power[((ky + k) as usize) * self.side() + (kx + k) as usize];
        (!v.is_nan()).then_some(v)
    }

    /// Iterates over `(kx, ky, power)` for every evaluated frequency (the disk without DC).
    pub fn iter(&self) -> impl Iterator<Item = (i64, i64, f64)> + '_ {
        let k = self.kmax as i64;
        let side = self.side();
        self.power
            .iter()
            .enumerate()
            .filter(|&(_, p)| !p.is_nan())
            .map(move |(i, &p)| ((i % side) as i64 - k, (i / side) as i64 - k, p))
    }
}

/// Reference implementation: the direct O(N·K²) sum, single-threaded, for tests.
///
/// `sets` are the realizations (each on the unit torus); `kmax` is the disk radius.
pub fn periodogram_naive(sets: &[&[DVec2]], kmax: usize) -> Periodogram {
    let side = 2 * kmax + 1;
    let k = kmax as i64;
    let mut power = vec![f64::NAN; side * side];
    let mut total_n = 0.0;
    for ky in -k..=k {
        for kx in -k..=k {
            if kx * kx + ky * ky > k * k || (kx == 0 && ky == 0) {
                continue;
            }
            let mut acc = 0.0;
            for set in sets {
                let (mut re, mut im) = (0.0, 0.0);
                for p in set.iter() {
                    let t = kx as f64 * p.x + ky as f64 * p.y;
                    let theta = std::f64::consts::TAU * (t - t.floor());
                    re += theta.cos();
                    im -= theta.sin();
                }
                acc += (re * re + im * im) / set.len() as f64;
            }
            power[((ky + k) as usize) * side + (kx + k) as usize] = acc / sets.len() as f64;
        }
    }
    for set in sets {
        total_n += set.len() as f64;
    }
    Periodogram { kmax, n: total_n / sets.len() as f64, realizations: sets.len(), power }
}

/// How to evaluate a periodogram.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// The exact DFT at integer frequencies (phases reduced in f64).
    Exact,
    /// A fast approximation (type-1 NUFFT by Gaussian gridding + FFT, `nufft.rs`), tested
    /// against [`Method::Exact`]: error of F ≤ 5·10⁻⁸ of the white-noise level √N, so
    /// |ΔP| ≲ 1e-7·√P.
    Fast,
    /// Exact when the work is at most [`AUTO_EXACT_MAX_WORK`], fast otherwise.
    #[default]
    Auto,
}

/// [`Method::Auto`] uses the exact DFT when Σ_r N_r · (number of frequencies in the disk) is at
/// most this many point-frequency pairs, the NUFFT otherwise.
///
/// Origin: the exact DFT evaluates ≈ 6·10⁹ pairs/s on one thread of the 2-core reference
/// machine (Zen 4, SSE2 code; N = 4096 at kmax = 320, 1.3·10⁹ pairs, in 0.2 s) and
/// ≈ 1.1·10¹⁰ on two, so 3·10⁹ pairs is ≈ 0.5 s on one thread and ≈ 0.3 s on two. A fixed
/// number, not a measured speed, so the choice (and the result) never depends on the thread
/// count or the machine's load.
pub const AUTO_EXACT_MAX_WORK: f64 = 3e9;

/// Whether [`Method::Auto`] picks the exact DFT for `total_points` points (summed over the
/// realizations) at `frequencies` frequencies.
pub(crate) fn auto_is_exact(total_points: usize, frequencies: f64) -> bool {
    total_points as f64 * frequencies <= AUTO_EXACT_MAX_WORK
}

/// The averaged periodogram of `sets` (realizations on the unit torus) on the disk |k| ≤ kmax.
///
/// Every set must be non-empty (an empty one makes the power `NaN`, as in
/// [`periodogram_naive`]). The result is bit-identical for any rayon thread count.
pub fn periodogram(sets: &[&[DVec2]], kmax: usize, method: Method) -> Periodogram {
    let total: usize = sets.iter().map(|s| s.len()).sum();
    let exact = match method {
        Method::Exact => true,
        Method::Fast => false,
        Method::Auto => auto_is_exact(total, disk_frequency_count(kmax as f64)),
    };
    let col = 2 * kmax + 1;
    let radius_sq = (kmax * kmax) as f64;
    // Mean over realizations of |F|²/N_r on the half plane, accumulated in realization order.
    let mut half = vec![0.0; (kmax + 1) * col];
    // The NUFFT's scratch, reused by every realization and then as the output array (its pages
    // are already mapped: see `nufft_half_into`). G ≥ 2·(2K+1) makes it at least as long.
    let mut grid = Vec::new();
    for set in sets {
        let inv_n = 1.0 / set.len() as f64;
        let acc = |h: &mut f64, f: C64| *h += f.norm_sqr() * inv_n;
        if exact {
            let spec = dft_half(set, None, kmax, radius_sq, 1.0);
            half.par_iter_mut().zip(spec.par_iter()).for_each(|(h, f)| acc(h, *f));
        } else {
            nufft::nufft_half_into(set, None, kmax, 1.0, &mut grid, &mut half, acc);
        }
    }
    let inv_r = 1.0 / sets.len() as f64;
    half.par_iter_mut().for_each(|h| *h *= inv_r);

    let power = assemble_power(&half, kmax, grid);
    Periodogram { kmax, n: total as f64 / sets.len() as f64, realizations: sets.len(), power }
}

/// The periodogram of one point set in which point j stands for `weights[j]` coincident points:
/// P(k) = |Σ_j w_j exp(−2πi k·x_j)|² / Σ_j w_j on the disk |k| ≤ `kmax` (so, for integer
/// weights, exactly the [`periodogram`] of the set with each point repeated w_j times), by the
/// NUFFT ([`Method::Fast`]'s accuracy). `n` of the result is Σ_j w_j. Bit-identical for any
/// rayon thread count.
///
/// # Panics
///
/// If `weights` and `points` differ in length, or the weights do not have a positive sum.
pub fn weighted_periodogram(points: &[DVec2], weights: &[f64], kmax: usize) -> Periodogram {
    assert_eq!(points.len(), weights.len(), "one weight per point");
    let total: f64 = weights.iter().sum();
    assert!(total > 0.0, "weights must have a positive sum, not {total}");
    let mut half = vec![0.0; (kmax + 1) * (2 * kmax + 1)];
    let mut grid = Vec::new();
    let inv_n = 1.0 / total;
    nufft::nufft_half_into(points, Some(weights), kmax, 1.0, &mut grid, &mut half, |h, f: C64| {
        *h = f.norm_sqr() * inv_n
    });
    let power = assemble_power(&half, kmax, grid);
    Periodogram { kmax, n: total, realizations: 1, power }
}

/// Rows per task when the full array is assembled from the half plane: the half plane is
/// kx-major, the full array ky-major, so a block of rows read column by column reads runs of
/// this many contiguous half-plane values (a tiled transpose).
const ASSEMBLY_ROWS: usize = 64;

/// The full `(2K+1)²` power array (the [`Periodogram`] layout: NaN outside the disk and at DC)
/// from half-plane values `half` (see [`half_index`]), each ±k pair read from its
/// canonical representative so P(−k) = P(k) exactly. `storage` is reused for the result when
/// it is long enough (its excess capacity released), a new allocation made otherwise.
fn assemble_power(half: &[f64], kmax: usize, storage: Vec<f64>) -> Vec<f64> {
    let side = 2 * kmax + 1;
    let k = kmax as i64;
    let mut power = storage;
    if power.len() >= side * side {
        // Every entry is written below (NaN first), in parallel.
        power.truncate(side * side);
        power.shrink_to_fit();
    } else {
        power = vec![f64::NAN; side * side];
    }
    power.par_chunks_mut(ASSEMBLY_ROWS * side).enumerate().for_each(|(blk, rows)| {
        rows.fill(f64::NAN);
        let ky0 = (blk * ASSEMBLY_ROWS) as i64 - k;
        let nrows = rows.len() / side;
        // Half chord of each row: |kx| ≤ chord[r] is inside the disk.
        let chord: Vec<usize> =
            (0..nrows).map(|r| ((k * k - (ky0 + r as i64).pow(2)) as f64).sqrt() as usize).collect();
        for r in 0..nrows {
            let ky = ky0 + r as i64;
            if ky != 0 {
                rows[r * side + kmax] = half[half_index(kmax, 0, ky)];
            }
        }
        // kx ≠ 0: (kx, ky) reads (kx, ky) and (−kx, ky) reads (kx, −ky), both in column kx of
        // the half plane; rows in the inner loop keep the reads in a short contiguous run.
        for kx in 1..=kmax {
            let column = &half[kx * side..(kx + 1) * side];
            for r in 0..nrows {
                if kx > chord[r] {
                    continue;
                }
                let ky = (ky0 + r as i64 + k) as usize; // ky + K
                rows[r * side + kmax + kx] = column[ky];
                rows[r * side + kmax - kx] = column[2 * kmax - ky];
            }
        }
    });
    power
}

/// Number of integer frequencies m with |m| ≤ `radius` (the disk, DC included), approximately
/// π·radius² (exact count not needed: it only feeds the [`Method::Auto`] choice).
pub(crate) fn disk_frequency_count(radius: f64) -> f64 {
    std::f64::consts::PI * radius * radius
}

/// Index of the canonical representative of ±k in a **half-plane array**: k itself if kx > 0 or
/// (kx = 0 and ky ≥ 0), else −k. Reading both k and −k through it makes P(−k) = P(k) exact.
///
/// A half-plane array holds a transform F(m) = Σ_j c_j exp(−2πi s·m·x_j) of real weights c_j
/// at the integer indices m = (mx, my), mx ∈ [0, K], my ∈ [−K, K] (s: the frequency step, so
/// the frequency is s·m cycles per unit length), or a function of it such as |F|²; the other
/// half plane follows from F(−m) = conj F(m). Layout: kx-major, `[mx·(2K+1) + (my + K)]`,
/// length (K+1)·(2K+1).
pub(crate) fn half_index(kmax: usize, kx: i64, ky: i64) -> usize {
    let (kx, ky) = if kx > 0 || (kx == 0 && ky >= 0) { (kx, ky) } else { (-kx, -ky) };
    kx as usize * (2 * kmax + 1) + (ky + kmax as i64) as usize
}

/// Points per chunk of the exact DFT (a multiple of [`LANES`]). The E_x and E_y tables of a
/// chunk take 2·(K+1)·chunk·16 bytes (2.6 MB at K = 320); one kernel call reads 6 rows of
/// chunk·8 bytes (12 KB), within L1. Measured: 256 is ≈ 1.4× faster than 1024.
pub(crate) const POINT_CHUNK: usize = 256;

/// Number of ky rows per parallel task of the exact DFT (even: the kernel takes rows in pairs).
pub(crate) const ROW_BLOCK: usize = 8;

/// Independent accumulators per sum in the exact kernel (vector lanes, unrolled).
pub(crate) const LANES: usize = 2;

/// Exact DFT F(m) = Σ_j c_j exp(−2πi s·m·x_j) as a half-plane array (see [`half_index`]) for
/// |m|² ≤ `radius_sq` (entries outside that disk are `NaN`), with c_j = `weights[j]` (or 1),
/// |mx|, |my| ≤ `kmax`, frequency step s = `step`.
///
/// Phases are reduced in f64, θ = 2π·frac(s·m·x), before `sin_cos`. Deterministic for any
/// thread count (see the module documentation).
pub(crate) fn dft_half(
    points: &[DVec2],
    weights: Option<&[f64]>,
    kmax: usize,
    radius_sq: f64,
    step: f64,
) -> Vec<C64> {
    if let Some(w) = weights {
        assert_eq!(w.len(), points.len(), "one weight per point");
    }
    let k1 = kmax + 1;
    // Number of kx per ky row of the quadrant: those with (kx² + ky²) as f64 ≤ radius_sq (the
    // very predicate callers use to read the disk), at most kmax + 1.
    let inside = |kx: usize, ky: usize| ((kx * kx + ky * ky) as f64) <= radius_sq;
    let row_len: Vec<usize> = (0..k1)
        .map(|ky| {
            if !inside(0, ky) {
                return 0;
            }
            let mut c = ((radius_sq - (ky * ky) as f64).max(0.0).sqrt() as usize).min(kmax);
            while c > 0 && !inside(c, ky) {
                c -= 1;
            }
            while c < kmax && inside(c + 1, ky) {
                c += 1;
            }
            c + 1
        })
        .collect();
    // Quadrant sums (Σac, Σbd, Σad, Σbc), ky-major: sums[ky·(K+1) + kx].
    let mut sums = vec![[0.0f64; 4]; k1 * k1];
    let mut ex_a = vec![0.0; k1 * POINT_CHUNK];
    let mut ex_b = vec![0.0; k1 * POINT_CHUNK];
    let mut ey_c = vec![0.0; k1 * POINT_CHUNK];
    let mut ey_d = vec![0.0; k1 * POINT_CHUNK];
    let mut scratch = PhaseScratch::default();
    for (ci, chunk) in points.chunks(POINT_CHUNK).enumerate() {
        let w_chunk = weights.map(|w| &w[ci * POINT_CHUNK..ci * POINT_CHUNK + chunk.len()]);
        let jc = chunk.len().div_ceil(LANES) * LANES;
        fill_tables(&mut ex_a, &mut ex_b, &mut scratch, chunk, w_chunk, jc, step, |p| p.x);
        fill_tables(&mut ey_c, &mut ey_d, &mut scratch, chunk, None, jc, step, |p| p.y);
        let (ex_a, ex_b, ey_c, ey_d) = (&ex_a, &ex_b, &ey_c, &ey_d);
        let row_len = &row_len;
        sums.par_chunks_mut(ROW_BLOCK * k1).enumerate().for_each(|(blk, block)| {
            let ky0 = blk * ROW_BLOCK;
            let rows = block.len() / k1;
            let add = |acc: &mut [f64; 4], lanes: &[[f64; LANES]]| {
                for (acc, v) in acc.iter_mut().zip(lanes) {
                    *acc += reduce_lanes(*v);
                }
            };
            let mut lanes = [[0.0; LANES]; 8];
            // kx outermost: the E_x row stays in L1 for all rows of the block. The chord
            // `row_len` does not increase with ky, so a row past its chord ends the block.
            for kx in 0..row_len[ky0] {
                let a = table_row(ex_a, kx, jc);
                let b = table_row(ex_b, kx, jc);
                let mut r = 0;
                while r < rows && kx < row_len[ky0 + r] {
                    let (c0, d0) = (table_row(ey_c, ky0 + r, jc), table_row(ey_d, ky0 + r, jc));
                    if r + 1 < rows && kx < row_len[ky0 + r + 1] {
                        let (c1, d1) = (table_row(ey_c, ky0 + r + 1, jc), table_row(ey_d, ky0 + r + 1, jc));
                        kernel2(a, b, [c0, c1], [d0, d1], &mut lanes);
                        add(&mut block[r * k1 + kx], &lanes[..4]);
                        add(&mut block[(r + 1) * k1 + kx], &lanes[4..]);
                        r += 2;
                    } else {
                        kernel1(a, b, c0, d0, &mut lanes);
                        add(&mut block[r * k1 + kx], &lanes[..4]);
                        r += 1;
                    }
                }
            }
        });
    }

    // Assemble the half plane mx ≥ 0 from the quadrant sums.
    let col = 2 * kmax + 1;
    let k = kmax as i64;
    let mut data = vec![C64::new(f64::NAN, f64::NAN); k1 * col];
    data.par_chunks_mut(col).enumerate().for_each(|(kx, out)| {
        for ky in 0..k1 {
            if kx >= row_len[ky] {
                continue;
            }
            let [s1, s2, s3, s4] = sums[ky * k1 + kx];
            let ky = ky as i64;
            // F(kx, ky) = Σ E_x E_y; F(kx, −ky) = conj F(−kx, ky) = conj Σ conj(E_x) E_y.
            out[(ky + k) as usize] = C64::new(s1 - s2, s3 + s4);
            if ky > 0 {
                out[(k - ky) as usize] = C64::new(s1 + s2, s4 - s3);
            }
        }
    });
    data
}

/// Row `m` of a chunk table, its first `jc` entries.
#[inline(always)]
fn table_row(t: &[f64], m: usize, jc: usize) -> &[f64] {
    &t[m * POINT_CHUNK..m * POINT_CHUNK + jc]
}

/// Phase-table block: table row m = q·[`PHASE_BLOCK`] + r is the product of an anchor
/// exp(−2πi s·q·B·x) and a step exp(−2πi s·r·x), each from `sin_cos` of a phase reduced in
/// f64. Every entry is within a few ulp of the directly evaluated exponential (no recurrence,
/// no error growth with m), at 1/B of the `sin_cos` calls (which otherwise took 30% of the
/// exact DFT at N = 4096, K = 320).
const PHASE_BLOCK: usize = 16;

/// Scratch of [`fill_tables`]: anchors and steps, complex, rows of [`POINT_CHUNK`].
#[derive(Default)]
struct PhaseScratch {
    anchor: Vec<C64>,
    step: Vec<C64>,
}

/// Fills `re[m·POINT_CHUNK + j] + i·im[..] = c_j·exp(−2πi s·m·coord(x_j))` for m ∈ [0, K]
/// (the tables hold K+1 rows), j < `jc` (entries past the chunk are zero: padding to a
/// multiple of [`LANES`]). Phases θ = 2π·frac(s·m'·x) are reduced in f64 before `sin_cos`; see
/// [`PHASE_BLOCK`] for how the rows are composed.
#[allow(clippy::too_many_arguments)]
fn fill_tables(
    re: &mut [f64],
    im: &mut [f64],
    scratch: &mut PhaseScratch,
    chunk: &[DVec2],
    weights: Option<&[f64]>,
    jc: usize,
    step: f64,
    coord: impl Fn(&DVec2) -> f64 + Sync,
) {
    let rows = re.len() / POINT_CHUNK;
    let n_anchor = rows.div_ceil(PHASE_BLOCK);
    let phase_row = |f: f64, weighted: bool, row: &mut [C64]| {
        for (j, p) in chunk.iter().enumerate() {
            let t = f * coord(p);
            let (s, c) = (std::f64::consts::TAU * (t - t.floor())).sin_cos();
            let w = if weighted { weights.map_or(1.0, |w| w[j]) } else { 1.0 };
            row[j] = C64::new(w * c, -w * s);
        }
        row[chunk.len()..].fill(C64::new(0.0, 0.0));
    };
    let zero = C64::new(0.0, 0.0);
    scratch.anchor.resize(n_anchor * POINT_CHUNK, zero);
    scratch.step.resize(PHASE_BLOCK * POINT_CHUNK, zero);
    scratch.anchor.par_chunks_mut(POINT_CHUNK).enumerate().for_each(|(q, row)| {
        phase_row((q * PHASE_BLOCK) as f64 * step, true, &mut row[..jc]);
    });
    scratch.step.par_chunks_mut(POINT_CHUNK).enumerate().for_each(|(r, row)| {
        phase_row(r as f64 * step, false, &mut row[..jc]);
    });
    let (anchor, steps) = (&scratch.anchor, &scratch.step);
    re.par_chunks_mut(POINT_CHUNK).zip(im.par_chunks_mut(POINT_CHUNK)).enumerate().for_each(
        |(m, (re, im))| {
            let (q, r) = (m / PHASE_BLOCK, m % PHASE_BLOCK);
            let a = &anchor[q * POINT_CHUNK..q * POINT_CHUNK + jc];
            let b = &steps[r * POINT_CHUNK..r * POINT_CHUNK + jc];
            for (((re, im), a), b) in re[..jc].iter_mut().zip(&mut im[..jc]).zip(a).zip(b) {
                let z = a * b;
                *re = z.re;
                *im = z.im;
            }
        },
    );
}

/// Lane sums (Σac, Σbd, Σad, Σbc) over j for one E_x row (a, b) and two E_y rows (c, d):
/// `out[4q + s]` is sum s for row q, per lane.
///
/// Not inlined on purpose: with the lane accumulators stored to `out` at the end, LLVM's SLP
/// vectoriser packs each accumulator's lanes into one register (a "vertical" kernel: 6 vector
/// loads, 8 mul, 8 add per LANES points); inlined into a horizontal lane sum it packs across
/// accumulators instead and shuffles (measured 1.8× slower).
#[inline(never)]
fn kernel2(a: &[f64], b: &[f64], c: [&[f64]; 2], d: [&[f64]; 2], out: &mut [[f64; LANES]; 8]) {
    let mut s = [[0.0f64; LANES]; 8];
    let it = a
        .chunks_exact(LANES)
        .zip(b.chunks_exact(LANES))
        .zip(c[0].chunks_exact(LANES).zip(d[0].chunks_exact(LANES)))
        .zip(c[1].chunks_exact(LANES).zip(d[1].chunks_exact(LANES)));
    for (((a, b), (c0, d0)), (c1, d1)) in it {
        for l in 0..LANES {
            s[0][l] += a[l] * c0[l];
            s[1][l] += b[l] * d0[l];
            s[2][l] += a[l] * d0[l];
            s[3][l] += b[l] * c0[l];
            s[4][l] += a[l] * c1[l];
            s[5][l] += b[l] * d1[l];
            s[6][l] += a[l] * d1[l];
            s[7][l] += b[l] * c1[l];
        }
    }
    *out = s;
}

/// [`kernel2`] for a single E_y row (fills `out[..4]`).
#[inline(never)]
fn kernel1(a: &[f64], b: &[f64], c: &[f64], d: &[f64], out: &mut [[f64; LANES]; 8]) {
    let mut s = [[0.0f64; LANES]; 4];
    let it = a
        .chunks_exact(LANES)
        .zip(b.chunks_exact(LANES))
        .zip(c.chunks_exact(LANES).zip(d.chunks_exact(LANES)));
    for ((a, b), (c, d)) in it {
        for l in 0..LANES {
            s[0][l] += a[l] * c[l];
            s[1][l] += b[l] * d[l];
            s[2][l] += a[l] * d[l];
            s[3][l] += b[l] * c[l];
        }
    }
    out[..4].copy_from_slice(&s);
}

/// Pairwise sum of the lanes in a fixed order.
#[inline(always)]
fn reduce_lanes(v: [f64; LANES]) -> f64 {
    v[0] + v[1]
}

/// Point sets with known spectra, shared by the spectrum tests.
#[cfg(test)]
pub(crate) mod test_sets {
    use rand::{Rng, SeedableRng};
    use rand_pcg::Pcg64Mcg;

    use crate::DVec2;

    /// `n` uniform points on the unit square.
    pub fn white(n: usize, seed: u64) -> Vec<DVec2> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        (0..n).map(|_| DVec2::new(rng.random(), rng.random())).collect()
    }

    /// One point per cell of the m×m grid, uniform in the centred square of side δ/m
    /// (δ = 1: the classic jittered set).
    pub fn jittered(m: usize, delta: f64, seed: u64) -> Vec<DVec2> {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let mut out = Vec::with_capacity(m * m);
        for j in 0..m {
            for i in 0..m {
                let (u, v): (f64, f64) = (rng.random(), rng.random());
                let c = |i: usize, u: f64| (i as f64 + 0.5 + delta * (u - 0.5)) / m as f64;
                out.push(DVec2::new(c(i, u), c(j, v)));
            }
        }
        out
    }

    /// The m×m grid of cell centres.
    pub fn regular(m: usize) -> Vec<DVec2> {
        jittered(m, 0.0, 0)
    }

    /// Bit patterns of a power array (NaN-safe equality).
    pub fn bits(v: &[f64]) -> Vec<u64> {
        v.iter().map(|x| x.to_bits()).collect()
    }

    /// Runs `f` in a rayon pool of `threads` threads.
    pub fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool").install(f)
    }
}

#[cfg(test)]
mod tests {
    use super::test_sets::*;
    use super::*;

    /// sin(t)/t with sinc(0) = 1.
    fn sinc(t: f64) -> f64 {
        if t == 0.0 { 1.0 } else { t.sin() / t }
    }

    /// Rounding level of the O(N) sums in f64 relative to the white-noise level |F|² ≈ N: the
    /// naive and blocked sums differ by ≈ N·ε_f64 in F (≈ 1e-13 at N = 500); 1e-9 of max(P, 1)
    /// leaves four orders of margin and still catches any wrong phase or missing term.
    const EXACT_VS_NAIVE_REL: f64 = 1e-9;

    #[test]
    fn exact_matches_naive() {
        // Sizes that exercise a partial point chunk (500 < 2·256), odd kmax and the
        // odd number of rows in the last row block (kmax + 1 = 24 → 3 blocks of 8).
        for (n, kmax, seed, reps) in [(500, 23, 1, 1), (37, 9, 2, 3), (300, 1, 3, 2)] {
            let sets: Vec<Vec<DVec2>> = (0..reps).map(|r| white(n, seed * 10 + r)).collect();
            let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
            let naive = periodogram_naive(&refs, kmax);
            let exact = periodogram(&refs, kmax, Method::Exact);
            assert_eq!((exact.kmax, exact.n, exact.realizations), (naive.kmax, naive.n, naive.realizations));
            for (a, b) in exact.power.iter().zip(&naive.power) {
                assert_eq!(a.is_nan(), b.is_nan(), "same NaN mask");
                if !a.is_nan() {
                    assert!((a - b).abs() <= EXACT_VS_NAIVE_REL * b.max(1.0), "{a} vs {b}");
                }
            }
        }
    }

    #[test]
    fn exact_matches_naive_at_extreme_coordinates() {
        // Points on and next to the border of the torus, and outside it (phases are periodic).
        let pts = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0 - f64::EPSILON / 2.0, 0.5),
            DVec2::new(0.999_999_999, 1e-12),
            DVec2::new(-0.25, 1.75),
            DVec2::new(0.3, 0.7),
        ];
        let naive = periodogram_naive(&[&pts], 12);
        for method in [Method::Exact, Method::Fast] {
            let p = periodogram(&[&pts], 12, method);
            for (a, b) in p.power.iter().zip(&naive.power) {
                assert_eq!(a.is_nan(), b.is_nan());
                if !a.is_nan() {
                    // Fast: NUFFT error ≤ 1e-6 of Σ|c| = N in F, so ≤ 2e-6·N in P (N = 5).
                    assert!((a - b).abs() <= 1e-5, "{method:?}: {a} vs {b}");
                }
            }
        }
    }

    /// Integer weights are multiplicities: the weighted periodogram of distinct points equals
    /// the periodogram of the set with each point repeated; control: other weights differ.
    #[test]
    fn weighted_periodogram_counts_weights_as_repeated_points() {
        let pts = white(400, 5);
        let weights: Vec<f64> = (0..pts.len()).map(|j| (1 + j % 3) as f64).collect();
        let repeated: Vec<DVec2> =
            pts.iter().zip(&weights).flat_map(|(p, w)| std::iter::repeat_n(*p, *w as usize)).collect();
        let kmax = 17;
        let reference = periodogram(&[&repeated], kmax, Method::Exact);
        let weighted = weighted_periodogram(&pts, &weights, kmax);
        assert_eq!((weighted.n, weighted.realizations), (reference.n, 1));
        let (abs, _) = deviation(&weighted, &reference);
        assert!(abs < 1e-5, "weighted vs repeated: {abs}");
        let unit = weighted_periodogram(&pts, &vec![1.0; pts.len()], kmax);
        let (abs, _) = deviation(&unit, &reference);
        assert!(abs > 0.1, "unit weights must differ from the repeated set: {abs}");
    }

    /// Max |P_fast − P_exact| over the disk, absolute and relative to P_exact.
    fn deviation(fast: &Periodogram, exact: &Periodogram) -> (f64, f64) {
        let (mut abs, mut rel) = (0.0f64, 0.0f64);
        for (a, b) in fast.power.iter().zip(&exact.power) {
            assert_eq!(a.is_nan(), b.is_nan());
            if !a.is_nan() {
                abs = abs.max((a - b).abs());
                rel = rel.max((a - b).abs() / b);
            }
        }
        (abs, rel)
    }

    #[test]
    fn fast_matches_exact() {
        // White noise and a blue-noise-like jittered set (whose low frequencies have P ≪ 1).
        let w = white(3000, 7);
        let j = jittered(48, 1.0, 8);
        for (pts, kmax) in [(&w, 80), (&j, 120)] {
            let exact = periodogram(&[pts], kmax, Method::Exact);
            let fast = periodogram(&[pts], kmax, Method::Fast);
            let (abs, rel) = deviation(&fast, &exact);
            // Measured: abs 1.4e-7 / rel 4e-6 (white), abs 1.6e-7 / rel 2e-4 (jittered, the
            // relative maximum at P ≈ 1e-3). The bound: |ΔF| ≲ 2e-7·√N (two axes of
            // e^{−2.09·8}), so |ΔP| ≲ 2·|F|·|ΔF|/N ≈ 4e-7·√P; 1e-6 absolute has margin 2.5.
            assert!(abs < 1e-6, "max |ΔP| = {abs:e}");
            eprintln!(
                "fast vs exact (N = {}, kmax = {kmax}): max |ΔP| {abs:.2e}, max rel {rel:.2e}",
                pts.len()
            );
        }
    }

    #[test]
    fn fast_matches_exact_at_n65536() {
        // The largest size compared (exact: 65 536 × π·128² = 3.4e9 point-frequency pairs).
        let pts = white(65_536, 13);
        let exact = periodogram(&[&pts], 128, Method::Exact);
        let fast = periodogram(&[&pts], 128, Method::Fast);
        let (abs, rel) = deviation(&fast, &exact);
        eprintln!("fast vs exact (N = 65536, kmax = 128): max |ΔP| {abs:.2e}, max rel {rel:.2e}");
        // Same bound as in `fast_matches_exact`: |ΔP| ≲ 4e-7·√P.
        assert!(abs < 1e-6, "max |ΔP| = {abs:e}");
    }

    #[test]
    fn symmetric_and_nan_outside_disk_and_at_dc() {
        let pts = white(700, 11);
        let kmax = 30usize;
        for method in [Method::Exact, Method::Fast] {
            let p = periodogram(&[&pts], kmax, method);
            let k = kmax as i64;
            assert_eq!(p.power.len(), p.side() * p.side());
            for ky in -k..=k {
                for kx in -k..=k {
                    let v = p.power[((ky + k) as usize) * p.side() + (kx + k) as usize];
                    let w = p.power[((k - ky) as usize) * p.side() + (k - kx) as usize];
                    assert_eq!(v.to_bits(), w.to_bits(), "P(−k) = P(k) at ({kx}, {ky})");
                    let inside = kx * kx + ky * ky <= k * k && (kx, ky) != (0, 0);
                    assert_eq!(v.is_nan(), !inside, "NaN mask at ({kx}, {ky})");
                }
            }
            assert_eq!(p.iter().count(), p.power.iter().filter(|v| !v.is_nan()).count());
        }
    }

    #[test]
    fn bit_identical_for_one_and_two_threads() {
        let sets = [white(1500, 21), white(1400, 22)];
        let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
        for (method, kmax) in [(Method::Exact, 70), (Method::Fast, 300)] {
            let one = with_threads(1, || periodogram(&refs, kmax, method));
            let two = with_threads(2, || periodogram(&refs, kmax, method));
            let three = with_threads(3, || periodogram(&refs, kmax, method));
            assert_eq!(bits(&one.power), bits(&two.power), "{method:?}");
            assert_eq!(bits(&one.power), bits(&three.power), "{method:?}");
        }
    }

    #[test]
    fn auto_picks_by_work() {
        let small = white(200, 31);
        let auto = periodogram(&[&small], 20, Method::Auto);
        assert_eq!(bits(&auto.power), bits(&periodogram(&[&small], 20, Method::Exact).power));
        // 50 000 points × π·160² frequencies = 4e9 > AUTO_EXACT_MAX_WORK: fast.
        let big = white(50_000, 32);
        assert!(!auto_is_exact(big.len(), disk_frequency_count(160.0)));
        let auto = periodogram(&[&big], 160, Method::Auto);
        assert_eq!(bits(&auto.power), bits(&periodogram(&[&big], 160, Method::Fast).power));
    }

    #[test]
    fn white_noise_has_unit_mean_power() {
        // E[P(k)] = 1 for k ≠ 0 (N fixed, uniform points). P(k) ≈ exponential(1), P(−k) = P(k),
        // so the half plane holds M = R·(disk − 1)/2 nearly independent values and their mean
        // has std 1/√M (M = 8·3620 ≈ 29 000: σ = 0.0059). Tolerance 4σ.
        let kmax = 48;
        let sets: Vec<Vec<DVec2>> = (0..8).map(|r| white(1024, 100 + r)).collect();
        let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
        for method in [Method::Exact, Method::Fast] {
            let p = periodogram(&refs, kmax, method);
            let vals: Vec<f64> = p.iter().map(|(_, _, v)| v).collect();
            let mean = vals.iter().sum::<f64>() / vals.len() as f64;
            let m = (vals.len() / 2 * sets.len()) as f64;
            let tol = 4.0 / m.sqrt();
            assert!((mean - 1.0).abs() < tol, "{method:?}: mean {mean}, tol {tol}");
        }
        // Control: a jittered set's mean over the same disk is far below 1.
        let j = jittered(32, 1.0, 1);
        let p = periodogram(&[&j], 16, Method::Exact);
        let mean = p.iter().map(|(_, _, v)| v).sum::<f64>() / p.iter().count() as f64;
        assert!(mean < 0.5, "jittered low-frequency mean {mean}");
    }

    /// E[P(k)] of the m×m set jittered in squares of side δ/m, N = m²:
    /// 1 − |φ|² + N·|φ|²·[k ∈ mZ²], |φ|² = sinc²(πδkx/m)·sinc²(πδky/m) (METRICS.md §1, with
    /// the lattice term written out: for δ = 1, |φ|² = 0 on mZ² \ {0}, so E[P] = 1 there).
    fn jitter_expectation(m: usize, delta: f64, kx: i64, ky: i64) -> (f64, f64) {
        let mf = m as f64;
        let phi2 = (sinc(std::f64::consts::PI * delta * kx as f64 / mf)
            * sinc(std::f64::consts::PI * delta * ky as f64 / mf))
        .powi(2);
        let on = kx.rem_euclid(m as i64) == 0 && ky.rem_euclid(m as i64) == 0;
        (1.0 - phi2 + if on { mf * mf * phi2 } else { 0.0 }, phi2)
    }

    #[test]
    fn jittered_matches_analytic_expectation() {
        let (m, r, kmax) = (32usize, 16usize, 80usize);
        for delta in [1.0, 0.5] {
            let sets: Vec<Vec<DVec2>> = (0..r).map(|i| jittered(m, delta, 1000 + i as u64)).collect();
            let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
            let p = periodogram(&refs, kmax, Method::Auto);
            // Off the lattice: the ratio P̄/E[P] averaged over annuli 8 wide. Per frequency
            // P/E[P] has mean 1 and std ≤ √2 (|F|² of a possibly non-circular Gaussian), and
            // the half plane gives M = R·(count/2) independent values: tolerance 5·√2/√M.
            let mut bands = vec![(0.0, 0usize); kmax / 8 + 1];
            for (kx, ky, v) in p.iter() {
                let (e, _) = jitter_expectation(m, delta, kx, ky);
                let on = kx.rem_euclid(m as i64) == 0 && ky.rem_euclid(m as i64) == 0;
                if on {
                    // On mZ²: E = 1 − |φ|² + N|φ|², with P = |a + ζ|², a² = N|φ|²,
                    // E|ζ|² = σ² = 1 − |φ|²: Var P ≤ 4a²σ² + 2σ⁴. Tolerance 5 std of the mean.
                    let (_, phi2) = jitter_expectation(m, delta, kx, ky);
                    let (a2, s2) = ((m * m) as f64 * phi2, 1.0 - phi2);
                    let tol = 5.0 * (4.0 * a2 * s2 + 2.0 * s2 * s2).sqrt() / (r as f64).sqrt();
                    assert!((v - e).abs() < tol, "δ {delta}, on lattice ({kx}, {ky}): {v} vs {e} ± {tol}");
                    continue;
                }
                let b = &mut bands[((kx * kx + ky * ky) as f64).sqrt() as usize / 8];
                b.0 += v / e;
                b.1 += 1;
            }
            for (i, &(s, c)) in bands.iter().enumerate() {
                if c < 20 {
                    continue;
                }
                let mean = s / c as f64;
                let tol = 5.0 * 2f64.sqrt() / ((r * c / 2) as f64).sqrt();
                assert!((mean - 1.0).abs() < tol, "δ {delta}, band {i}: {mean} ± {tol}");
            }
        }
        // Control: the δ = 0.5 set has lattice peaks ≈ 0.405·N at (m, 0), the δ = 1 set none.
        let half: Vec<Vec<DVec2>> = (0..4).map(|i| jittered(m, 0.5, 50 + i)).collect();
        let refs: Vec<&[DVec2]> = half.iter().map(|s| s.as_slice()).collect();
        let p = periodogram(&refs, 40, Method::Exact);
        assert!(p.get(32, 0).unwrap() > 300.0);
        let full = jittered(m, 1.0, 60);
        assert!(periodogram(&[&full], 40, Method::Exact).get(32, 0).unwrap() < 20.0);
    }

    #[test]
    fn regular_grid_has_peaks_only_on_the_lattice() {
        let m = 16usize;
        let pts = regular(m);
        let n = (m * m) as f64;
        for (method, tol) in [
            // Exact: rounding of N unit terms, ≈ N·ε ≈ 1e-13 in F.
            (Method::Exact, 1e-9),
            // Fast: the NUFFT error adds coherently on a lattice, |ΔF| ≤ 2e-7·N: on the lattice
            // |ΔP|/N ≤ 4e-7, off it P ≤ (2e-7)²·N. 1e-5 keeps margin.
            (Method::Fast, 1e-5),
        ] {
            let p = periodogram(&[&pts], 40, method);
            for (kx, ky, v) in p.iter() {
                if kx.rem_euclid(16) == 0 && ky.rem_euclid(16) == 0 {
                    assert!((v / n - 1.0).abs() < tol, "{method:?} ({kx}, {ky}): {v}");
                } else {
                    assert!(v.abs() < tol, "{method:?} ({kx}, {ky}): {v}");
                }
            }
        }
    }
}

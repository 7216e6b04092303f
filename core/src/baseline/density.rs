//! Reference samplers of a [`DensityGrid`]: i.i.d. (white noise), stratified jitter, and a
//! deliberately biased control (METRICS.md §4 baselines).
//!
//! Every sampler is a pure function of (density, N, seed): randomness comes from
//! [`Pcg64Mcg`] streams seeded from `seed` and a fixed stream index (a chunk of points or a row
//! of strata), so the output is the same on every machine and for every thread count.
//!
//! Points are in the density's domain units: a W×H image covers [0, W/M) × [0, H/M),
//! M = max(W, H), x right, **y up**; pixel (col, row), row 0 at the top, covers
//! x ∈ [col/M, (col+1)/M), y ∈ [(H−1−row)/M, (H−row)/M). Every returned point lies in the
//! half-open domain, and only where ρ > 0.

use crate::seed::splitmix64;
use rand::Rng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use crate::DVec2;
use crate::density::DensityGrid;
use crate::metrics::{Axis, cell_masses, typical_cell_grid};
use crate::points::Domain;

/// Exponent of [`density_biased`]'s default control: sampling ρ^1.5 instead of ρ over-weights
/// dense regions (the kind of error a wrong gamma/threshold curve makes).
pub const BIAS_GAMMA: f64 = 1.5;

/// Points per independent random stream of [`density_iid`] (a fixed size, so the output does not
/// depend on how rayon splits the work).
const IID_CHUNK: usize = 4096;

/// Largest number of strata of [`density_jittered`], as a multiple of N. Strata are sized so a
/// typical sample's stratum expects one sample; the cap only binds for densities whose
/// mass-weighted mean is > 4× their mean, and bounds memory.
const MAX_STRATA_PER_POINT: f64 = 4.0;

/// Errors of the density samplers.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DensitySampleError {
    /// The density is zero everywhere, so there is nothing to sample.
    #[error("the density is zero everywhere; there is nothing to sample")]
    ZeroDensity,
    /// The exponent of the biased sampler is not a finite positive number.
    #[error("bias exponent {gamma} is not a finite positive number")]
    BadExponent {
        /// The offending exponent.
        gamma: f64,
    },
}

/// The random stream number `stream` of root seed `seed`.
fn stream_rng(seed: u64, stream: u64) -> Pcg64Mcg {
    let hi = splitmix64(seed ^ splitmix64(stream));
    let lo = splitmix64(hi ^ stream);
    Pcg64Mcg::new(((hi as u128) << 64) | lo as u128)
}

/// Pixel-unit coordinates (u right, v **up**, v = H − row at the top edge of row 0's pixel) to
/// domain units, nudged inside the half-open domain against rounding at the far edges.
fn to_domain(u: f64, v: f64, m: f64, domain: Domain) -> DVec2 {
    DVec2::new((u / m).min(domain.width.next_down()), (v / m).min(domain.height.next_down()))
}

/// Walker's alias table over pixel weights (Vose's construction): O(1) per draw.
struct AliasTable {
    /// Probability of keeping the drawn slot, in [0, 1].
    keep: Vec<f64>,
    /// The slot taken otherwise.
    alias: Vec<usize>,
}

impl AliasTable {
    /// Builds the table; `weights` must be non-negative with a positive sum.
    fn new(weights: &[f64]) -> Self {
        let n = weights.len();
        let total: f64 = weights.iter().sum();
        let mut scaled: Vec<f64> = weights.iter().map(|w| w * n as f64 / total).collect();
        let mut keep = vec![1.0; n];
        let mut alias: Vec<usize> = (0..n).collect();
        let (mut small, mut large): (Vec<usize>, Vec<usize>) = (0..n).partition(|&i| scaled[i] < 1.0);
        while let (Some(&s), Some(&l)) = (small.last(), large.last()) {
            small.pop();
            keep[s] = scaled[s];
            alias[s] = l;
            scaled[l] -= 1.0 - scaled[s];
            if scaled[l] < 1.0 {
                large.pop();
                small.push(l);
            }
        }
        // Leftovers (either list) have scaled weight 1 up to rounding: keep them. A zero weight
        // cannot be left over: the remaining scaled weights sum to their count.
        Self { keep, alias }
    }

    /// Draws a slot with probability weight / total.
    fn sample(&self, rng: &mut Pcg64Mcg) -> usize {
        let i = rng.random_range(0..self.keep.len());
        if rng.random::<f64>() < self.keep[i] { i } else { self.alias[i] }
    }
}

/// `n` independent samples of the density (white noise with density ρ): a pixel drawn with
/// probability ∝ its value by the alias method, then a uniform position inside it. In domain
/// units, y up; ordered by chunk of 4096 points.
///
/// Errors: [`DensitySampleError::ZeroDensity`] if ρ = 0 everywhere (even for n = 0).
pub fn density_iid(density: &DensityGrid, n: usize, seed: u64) -> Result<Vec<DVec2>, DensitySampleError> {
    if density.values().iter().sum::<f64>() <= 0.0 {
        return Err(DensitySampleError::ZeroDensity);
    }
    let table = AliasTable::new(density.values());
    let (w, h) = (density.width(), density.height());
    let m = w.max(h) as f64;
    let domain = density.domain();
    let mut points = vec![DVec2::ZERO; n];
    points.par_chunks_mut(IID_CHUNK).enumerate().for_each(|(chunk, out)| {
        let mut rng = stream_rng(seed, chunk as u64);
        for p in out {
            let i = table.sample(&mut rng);
            let (col, row) = (i % w, i / w);
            let u = col as f64 + rng.random::<f64>();
            let v = (h - 1 - row) as f64 + rng.random::<f64>();
            *p = to_domain(u, v, m, domain);
        }
    });
    Ok(points)
}

/// `n` stratified-jitter samples of the density.
///
/// 1. **Strata**: a grid of square-ish rectangles tiling the domain, sized so that a stratum at
///    the mass-weighted mean density Σρ²/Σρ expects one sample (at most 4N strata).
/// 2. **Counts**: each stratum's exact mass (pixels cut by stratum edges are split exactly)
///    gives its expected count e_s = N·m_s/∫ρ; integer counts come from systematic sampling
///    along a serpentine (boustrophedon) order: count_s = ⌊E_s + u⌋ − ⌊E_{s−1} + u⌋ with E the
///    running sum of e and one uniform offset u. So the counts total exactly N, and every run of
///    consecutive strata gets its expected count to within ±1 (1D error diffusion).
/// 3. **Positions**: inside a stratum with k samples, k stratified draws (j + ξ_j)/k of the
///    stratum's mass (ordered row by row over the pixel pieces it covers), each placed uniformly
///    in its pixel piece: positions follow ρ within the stratum.
///
/// In domain units, y up; ordered by stratum row (bottom up). Errors:
/// [`DensitySampleError::ZeroDensity`] if ρ = 0 everywhere (even for n = 0).
pub fn density_jittered(
    density: &DensityGrid,
    n: usize,
    seed: u64,
) -> Result<Vec<DVec2>, DensitySampleError> {
    if density.values().iter().sum::<f64>() <= 0.0 {
        return Err(DensitySampleError::ZeroDensity);
    }
    if n == 0 {
        return Ok(Vec::new());
    }
    let (w, h) = (density.width(), density.height());
    let m = w.max(h) as f64;
    let domain = density.domain();
    let (sx, sy) = typical_cell_grid(density, n, 1.0, MAX_STRATA_PER_POINT * n as f64);
    let masses = cell_masses(density, sx, sy);
    let counts = systematic_counts(&masses, sx, sy, n, stream_rng(seed, 0).random::<f64>());

    let (ax, ay) = (Axis { pixels: w, cells: sx }, Axis { pixels: h, cells: sy });
    let rows: Vec<Vec<DVec2>> = (0..sy)
        .into_par_iter()
        .map(|iy| {
            let mut rng = stream_rng(seed, 1 + iy as u64);
            let mut out = Vec::new();
            // Pieces of the stratum: (u0, u1, v0, v1) in pixel units (v up) and their mass.
            let mut pieces: Vec<([f64; 4], f64)> = Vec::new();
            let mut cum: Vec<f64> = Vec::new();
            for ix in 0..sx {
                let k = counts[iy * sx + ix];
                if k == 0 {
                    continue;
                }
                pieces.clear();
                for (q, v0, v1) in ay.pixels_of_cell(iy) {
                    for (col, u0, u1) in ax.pixels_of_cell(ix) {
                        let rho = density.value(col, h - 1 - q);
                        pieces.push(([u0, u1, v0, v1], rho * (u1 - u0) * (v1 - v0)));
                    }
                }
                cum.clear();
                let mut acc = 0.0;
                for (_, mass) in &pieces {
                    acc += mass;
                    cum.push(acc);
                }
                for j in 0..k {
                    let [u0, u1, v0, v1] = if acc > 0.0 {
                        let t = (j as f64 + rng.random::<f64>()) / k as f64 * acc;
                        // First piece whose cumulative mass exceeds t: never a zero-mass piece.
                        let i = cum.partition_point(|&c| c <= t).min(pieces.len() - 1);
                        pieces[i].0
                    } else {
                        // Unreachable for exact sums (k > 0 needs mass > 0); uniform fallback.
                        let (a, b) = (pieces[0].0, pieces[pieces.len() - 1].0);
                        [a[0], b[1], a[2], b[3]]
                    };
                    let u = u0 + rng.random::<f64>() * (u1 - u0);
                    let v = v0 + rng.random::<f64>() * (v1 - v0);
                    out.push(to_domain(u, v, m, domain));
                }
            }
            out
        })
        .collect();
    Ok(rows.concat())
}

/// Integer counts per stratum by systematic sampling along the serpentine order (row iy = 0
/// left to right, row 1 right to left, …) with offset `u` ∈ [0, 1): they sum to exactly `n`,
/// and a stratum of zero mass gets 0.
fn systematic_counts(masses: &[f64], sx: usize, sy: usize, n: usize, u: f64) -> Vec<usize> {
    let order: Vec<usize> = (0..sy)
        .flat_map(|iy| (0..sx).map(move |j| iy * sx + if iy % 2 == 0 { j } else { sx - 1 - j }))
        .collect();
    // Running sums in the serpentine order; the total is the last one, so prefix/total ≤ 1.
    let prefixes: Vec<f64> = order
        .iter()
        .scan(0.0, |acc, &s| {
            *acc += masses[s];
            Some(*acc)
        })
        .collect();
    let total = prefixes[prefixes.len() - 1];
    let mut counts = vec![0; masses.len()];
    let mut taken = 0;
    for (i, (&s, &prefix)) in order.iter().zip(&prefixes).enumerate() {
        // ⌊n·P/total + u⌋ is non-decreasing in P; the last target is n itself (n + u could
        // round up to n + 1 in floating point).
        let target = if i + 1 == order.len() {
            n
        } else {
            ((n as f64 * (prefix / total) + u).floor() as usize).min(n)
        };
        counts[s] = target - taken;
        taken = target;
    }
    counts
}

/// A deliberately **biased** control: [`density_jittered`] samples of ρ^γ instead of ρ
/// (γ = [`BIAS_GAMMA`] = 1.5 is the standard control). Low noise, so the cell error shows the
/// bias: with enough points the cell-error ratio grows like √N·‖t(ρ^γ) − t(ρ)‖ ≫ 1. For a
/// density taking only one non-zero value the shape is unchanged and there is no bias.
///
/// Errors: zero density, or `gamma` not finite and positive.
pub fn density_biased(
    density: &DensityGrid,
    n: usize,
    seed: u64,
    gamma: f64,
) -> Result<Vec<DVec2>, DensitySampleError> {
    if !(gamma.is_finite() && gamma > 0.0) {
        return Err(DensitySampleError::BadExponent { gamma });
    }
    let max = density.values().iter().copied().fold(0.0, f64::max);
    if max <= 0.0 {
        return Err(DensitySampleError::ZeroDensity);
    }
    // Scaled to [0, 1] first so the power cannot overflow (the scale does not matter).
    let values = density.values().iter().map(|v| (v / max).powf(gamma)).collect();
    let biased = DensityGrid::new(density.width(), density.height(), values)
        .expect("powers of values in [0, 1] are valid densities");
    density_jittered(&biased, n, seed)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::{CellError, blur_score, cell_error, fixtures};

    fn cells(points: &[DVec2], g: &DensityGrid) -> CellError {
        cell_error(points, g).unwrap()
    }

    #[test]
    fn samplers_are_deterministic_and_in_domain() {
        let g = fixtures::mixed(90, 60);
        let domain = g.domain();
        for sampler in [density_iid, density_jittered] {
            let a = sampler(&g, 5000, 11).unwrap();
            assert_eq!(a.len(), 5000);
            assert_eq!(a, sampler(&g, 5000, 11).unwrap(), "same seed, same points");
            assert_ne!(a, sampler(&g, 5000, 12).unwrap(), "another seed, other points");
            assert!(a.iter().all(|p| domain.contains(*p)));
        }
        let b = density_biased(&g, 5000, 11, BIAS_GAMMA).unwrap();
        assert_eq!(b.len(), 5000);
    }

    #[test]
    fn output_is_independent_of_thread_count() {
        let g = fixtures::mixed(64, 64);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| (density_iid(&g, 20_000, 4).unwrap(), density_jittered(&g, 20_000, 4).unwrap()))
        };
        assert_eq!(run(1), run(3));
    }

    #[test]
    fn no_samples_where_density_is_zero() {
        // Only the right half, and only the top image row block, has density.
        let g = DensityGrid::from_fn(40, 40, |p| if p.x >= 0.5 && p.y >= 0.75 { 1.0 } else { 0.0 }).unwrap();
        for pts in [density_iid(&g, 3000, 1).unwrap(), density_jittered(&g, 3000, 1).unwrap()] {
            assert_eq!(pts.len(), 3000);
            assert!(pts.iter().all(|p| p.x >= 0.5 && p.y >= 0.75), "a point fell where ρ = 0");
        }
    }

    #[test]
    fn zero_density_and_bad_gamma_are_errors() {
        let zero = DensityGrid::new(3, 3, vec![0.0; 9]).unwrap();
        assert_eq!(density_iid(&zero, 10, 0), Err(DensitySampleError::ZeroDensity));
        assert_eq!(density_jittered(&zero, 10, 0), Err(DensitySampleError::ZeroDensity));
        let g = fixtures::constant(3, 3);
        assert!(matches!(density_biased(&g, 10, 0, 0.0), Err(DensitySampleError::BadExponent { .. })));
        assert!(density_jittered(&g, 0, 0).unwrap().is_empty());
    }

    #[test]
    fn systematic_counts_total_n_and_track_expectation() {
        let masses: Vec<f64> = (0..35).map(|i| ((i * 37) % 11) as f64).collect();
        let total: f64 = masses.iter().sum();
        for u in [0.0, 0.3, 0.999_999] {
            let c = systematic_counts(&masses, 7, 5, 100, u);
            assert_eq!(c.iter().sum::<usize>(), 100);
            for (c, m) in c.iter().zip(&masses) {
                let e = 100.0 * m / total;
                assert!((*c as f64 - e).abs() < 1.0 + 1e-9, "count {c} vs expected {e}");
                assert!(*m > 0.0 || *c == 0);
            }
        }
    }

    #[test]
    fn iid_matches_the_floor_on_camera() {
        // Calibration on the real image: mean ratio² over 6 seeds at N = 10⁴ is 1 − Σt² with
        // s.d. ≈ √((2Σt² + 1/N)/6) ≈ 0.03; tolerance 0.08 on the RMS ratio (≈ 4 s.d.).
        let g = fixtures::camera();
        let (mut r2, mut iid) = (0.0, 0.0);
        for seed in 0..6 {
            let e = cells(&density_iid(&g, 10_000, seed).unwrap(), &g);
            r2 += e.ratio * e.ratio / 6.0;
            iid = e.iid_ratio;
        }
        assert!((r2.sqrt() - iid).abs() < 0.08, "camera i.i.d. ratio {} vs {iid}", r2.sqrt());
    }

    #[test]
    fn jitter_beats_iid_everywhere() {
        // Thresholds: ratio < 0.6 (task), RMS(z) < 0.6 (i.i.d. gives 1 ± 0.05). Measured over
        // 10 seeds: ratio 0.36–0.45 at N = 10⁴ and 0.21–0.26 at 10⁵ (s.d. ≈ 0.01), RMS(z)
        // 0.32–0.41 on these densities.
        for (name, g) in [
            ("mixed", fixtures::mixed(256, 256)),
            ("mixed 300×200", fixtures::mixed(300, 200)),
            ("top-heavy", fixtures::top_heavy(128, 128)),
            ("camera", fixtures::camera()),
        ] {
            for n in [10_000, 100_000] {
                let e = cells(&density_jittered(&g, n, 2).unwrap(), &g);
                assert!(e.ratio < 0.6 && e.rms_z < 0.6, "{name} N={n}: {e:?}");
            }
        }
    }

    #[test]
    fn biased_control_fails() {
        // The bias term is deterministic: ratio² ≈ (jitter noise ≈ 0.25)² + N·‖t(ρ^1.5) − t(ρ)‖²,
        // measured at N = 10⁵ (5 seeds, spread < 0.01): 2.30 on camera, 3.71 on mixed (it is
        // only ≈ 0.85 and 1.23 at N = 10⁴, where the noise still hides the bias). Threshold 1.5:
        // above the i.i.d. 1 and far above jitter's 0.25. The PSNR at σ = 2, where noise is
        // averaged away but bias is not, is worse than jitter's too (measured 17.9 vs 39.1 dB on
        // camera).
        for (name, g) in [("mixed", fixtures::mixed(256, 256)), ("camera", fixtures::camera())] {
            let e = cells(&density_biased(&g, 100_000, 2, BIAS_GAMMA).unwrap(), &g);
            assert!(e.ratio > 1.5, "{name}: {e:?}");
            let unbiased = cells(&density_biased(&g, 100_000, 2, 1.0).unwrap(), &g);
            assert!(unbiased.ratio < 0.6, "{name}: γ = 1 is plain jitter: {unbiased:?}");
            let biased_blur =
                blur_score(&density_biased(&g, 100_000, 2, BIAS_GAMMA).unwrap(), &g, 2.0).unwrap();
            let jitter_blur = blur_score(&density_jittered(&g, 100_000, 2).unwrap(), &g, 2.0).unwrap();
            assert!(biased_blur.psnr < jitter_blur.psnr, "{name}: {biased_blur:?} vs {jitter_blur:?}");
        }
    }

    /// The measurement table of the metrics report: `cargo test -p trihex --lib -- --ignored
    /// baseline::density::tests::report_table --nocapture`.
    #[test]
    #[ignore = "prints measurements, asserts nothing"]
    fn report_table() {
        type Sampler = fn(&DensityGrid, usize, u64) -> Result<Vec<DVec2>, DensitySampleError>;
        let biased: Sampler = |g, n, seed| density_biased(g, n, seed, BIAS_GAMMA);
        let samplers: [(&str, Sampler); 3] =
            [("iid", density_iid), ("jitter", density_jittered), ("biased", biased)];
        println!(
            "density | N | sampler | ratio (iid_ratio) | rms_z | max_z | z cells | PSNR σ=1 | SSIM σ=1 | PSNR σ=2 | SSIM σ=2"
        );
        for (name, g) in [
            ("mixed 256²", fixtures::mixed(256, 256)),
            ("mixed 300×200", fixtures::mixed(300, 200)),
            ("top-heavy 128²", fixtures::top_heavy(128, 128)),
            ("camera 512²", fixtures::camera()),
        ] {
            for n in [10_000, 100_000] {
                for (sampler_name, sampler) in samplers {
                    let pts = sampler(&g, n, 1).unwrap();
                    let e = cells(&pts, &g);
                    let b = crate::metrics::blur_curve(&pts, &g, &[1.0, 2.0]).unwrap();
                    println!(
                        "{name} | {n} | {sampler_name} | {:.3} ({:.3}) | {:.3} | {:.2} | {} | {:.2} | {:.4} | {:.2} | {:.4}",
                        e.ratio,
                        e.iid_ratio,
                        e.rms_z,
                        e.max_z,
                        e.z_cells,
                        b[0].psnr,
                        b[0].ssim,
                        b[1].psnr,
                        b[1].ssim
                    );
                }
            }
        }
    }
}

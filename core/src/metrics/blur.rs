//! The blurred-image error: PSNR and SSIM between blurred samples and the blurred target
//! (METRICS.md §4).
//!
//! 1. **Splat**: each sample adds a unit mass to the pixel containing it, on the density's own
//!    pixel grid ([`splat_counts`]). Box splatting matches the target's piecewise-constant
//!    pixels: for i.i.d. samples E[count] = N · (pixel's share of ∫ρ) exactly, so the metric has
//!    no splatting bias.
//! 2. **Normalise**: the sample image is scaled by Σρ / N so both images have the same total.
//! 3. **Blur** both with the same Gaussian ([`gaussian_blur`]) of σ given in units of the mean
//!    point spacing d = √(area / N) (domain units): σ_px = σ · d · M, M = max(W, H) pixels per
//!    domain unit. The spacing is the global mean, not a local one: one σ for the whole image.
//! 4. **Compare**: PSNR with peak = max of the blurred target; SSIM ([`ssim`]) of both images
//!    divided by that peak (dynamic range L = 1).
//!
//! The blur and the statistics are deterministic: rows are processed in parallel (rayon) but
//! every output value is a fixed-order sum, and reductions run over fixed chunks in order, so
//! results do not depend on the thread count.

use rayon::prelude::*;
use serde::Serialize;

use super::{MetricsError, validate};
use crate::DVec2;
use crate::density::DensityGrid;
use crate::points::Domain;

/// Gaussian blur kernels are truncated at this many σ (the tail beyond holds 6·10⁻⁵ of the mass
/// in 1D) and renormalised to sum 1.
const TRUNCATION_SIGMAS: f64 = 4.0;

/// σ of the SSIM Gaussian window, in pixels (Wang et al. 2004).
pub const SSIM_SIGMA_PX: f64 = 1.5;

/// Radius of the SSIM window, in pixels: an 11×11 window (Wang et al. 2004).
pub const SSIM_RADIUS_PX: usize = 5;

/// SSIM stabilisers for dynamic range L = 1: C₁ = (0.01 L)², C₂ = (0.03 L)² (Wang et al. 2004).
const SSIM_C1: f64 = 0.01 * 0.01;
const SSIM_C2: f64 = 0.03 * 0.03;

/// Pixels per chunk of the ordered reductions (sums are per chunk, then in chunk order).
const REDUCE_CHUNK: usize = 1 << 14;

/// Rows per rayon task in the blur passes; small images stay on few threads.
const ROWS_PER_TASK: usize = 8;

/// PSNR and SSIM of a point set against a density at one blur width. A measurement (higher is
/// better), not a Rust error.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BlurScore {
    /// Number of samples N.
    pub n: usize,
    /// Blur σ in units of the mean point spacing √(area / N).
    pub sigma: f64,
    /// The same σ in pixels of the density grid.
    pub sigma_px: f64,
    /// 10·log₁₀(peak² / MSE) in dB, peak = max of the blurred target; +∞ (JSON null) when the
    /// blurred images are identical.
    pub psnr: f64,
    /// Mean SSIM over all pixels, in [−1, 1]; exactly 1 for identical images.
    pub ssim: f64,
}

/// The mean point spacing √(area / N) of `n` points on `domain`, in domain units (∞ for n = 0).
pub fn mean_spacing(domain: Domain, n: usize) -> f64 {
    (domain.area() / n as f64).sqrt()
}

/// The number of samples in each pixel of the density grid (row-major, row 0 at the **top**,
/// like [`DensityGrid::values`]).
///
/// Errors: no points, a point outside the domain, or zero total density (the checks every
/// metric makes).
pub fn splat_counts(points: &[DVec2], density: &DensityGrid) -> Result<Vec<f64>, MetricsError> {
    validate(points, density)?;
    let (w, h) = (density.width(), density.height());
    let mut counts = vec![0.0; w * h];
    for p in points {
        // `pixel_of` is `Some` inside the domain; validated above.
        if let Some((col, row)) = density.pixel_of(*p) {
            counts[row * w + col] += 1.0;
        }
    }
    Ok(counts)
}

/// A normalised sampled Gaussian of standard deviation `sigma` (pixels), truncated at
/// `radius`: `2·radius + 1` taps summing to 1.
fn gaussian_kernel(sigma: f64, radius: usize) -> Vec<f64> {
    if sigma <= 0.0 || radius == 0 {
        return vec![1.0];
    }
    let r = radius as f64;
    let taps: Vec<f64> =
        (0..=2 * radius).map(|i| (-(i as f64 - r).powi(2) / (2.0 * sigma * sigma)).exp()).collect();
    let sum: f64 = taps.iter().sum();
    taps.iter().map(|t| t / sum).collect()
}

/// Index `i` reflected into [0, n) by half-sample symmetric extension (… 1 0 | 0 1 … n−1 |
/// n−1 n−2 …), periodic with period 2n so any offset is valid.
fn reflect(i: isize, n: usize) -> usize {
    let period = 2 * n as isize;
    let m = i.rem_euclid(period) as usize;
    if m < n { m } else { 2 * n - 1 - m }
}

/// Separable convolution with a symmetric normalised kernel (odd length), half-sample
/// symmetric boundaries. That operator is self-adjoint, so its column sums equal its row sums
/// (1): the total mass is preserved up to rounding.
fn convolve_separable(image: &[f64], width: usize, height: usize, kernel: &[f64]) -> Vec<f64> {
    let r = kernel.len() / 2;
    if r == 0 {
        return image.to_vec();
    }
    // Horizontal pass: each row reads a reflected, padded copy of itself.
    let mut horizontal = vec![0.0; width * height];
    horizontal.par_chunks_mut(width).with_min_len(ROWS_PER_TASK).enumerate().for_each(|(y, out)| {
        let row = &image[y * width..(y + 1) * width];
        let padded: Vec<f64> =
            (0..width + 2 * r).map(|j| row[reflect(j as isize - r as isize, width)]).collect();
        for (x, o) in out.iter_mut().enumerate() {
            *o = kernel.iter().zip(&padded[x..x + kernel.len()]).map(|(k, v)| k * v).sum();
        }
    });
    // Vertical pass: each output row is a weighted sum of whole (reflected) input rows.
    let mut out = vec![0.0; width * height];
    out.par_chunks_mut(width).with_min_len(ROWS_PER_TASK).enumerate().for_each(|(y, out_row)| {
        for (k, &weight) in kernel.iter().enumerate() {
            let src = reflect(y as isize + k as isize - r as isize, height);
            for (o, v) in out_row.iter_mut().zip(&horizontal[src * width..(src + 1) * width]) {
                *o += weight * v;
            }
        }
    });
    out
}

/// Gaussian blur of a row-major `width × height` image with standard deviation `sigma_px`
/// (pixels; 0 returns a copy), separable, truncated at 4σ, with half-sample symmetric
/// (mirror) boundaries so that the total Σ of the image is preserved up to rounding.
/// Deterministic: independent of the number of threads.
///
/// # Panics
/// If `image.len() != width · height`, or `sigma_px` is negative or not finite.
pub fn gaussian_blur(image: &[f64], width: usize, height: usize, sigma_px: f64) -> Vec<f64> {
    assert_eq!(image.len(), width * height, "image is not {width}×{height}");
    assert!(sigma_px.is_finite() && sigma_px >= 0.0, "blur σ = {sigma_px} px");
    let radius = (TRUNCATION_SIGMAS * sigma_px).ceil() as usize;
    convolve_separable(image, width, height, &gaussian_kernel(sigma_px, radius))
}

/// Σ f(i) over 0..len in fixed chunks summed in order (deterministic for any thread count).
fn ordered_sum(len: usize, f: impl Fn(usize) -> f64 + Sync) -> f64 {
    let chunks: Vec<f64> = (0..len.div_ceil(REDUCE_CHUNK))
        .into_par_iter()
        .map(|c| (c * REDUCE_CHUNK..((c + 1) * REDUCE_CHUNK).min(len)).map(&f).sum())
        .collect();
    chunks.iter().sum()
}

/// Peak signal-to-noise ratio 10·log₁₀(peak² / MSE) in dB of `test` against `reference` (same
/// length); +∞ when they are equal, NaN when empty.
///
/// # Panics
/// If the lengths differ.
pub fn psnr(test: &[f64], reference: &[f64], peak: f64) -> f64 {
    assert_eq!(test.len(), reference.len(), "PSNR of images of different sizes");
    let mse = ordered_sum(test.len(), |i| (test[i] - reference[i]).powi(2)) / test.len() as f64;
    if mse == 0.0 { f64::INFINITY } else { 10.0 * (peak * peak / mse).log10() }
}

/// Mean structural similarity (Wang et al. 2004) of two row-major `width × height` images of
/// dynamic range 1 (C₁ = 10⁻⁴, C₂ = 9·10⁻⁴), with the 11×11 Gaussian window of σ = 1.5 px.
///
/// Documented choice: local statistics near the border use the same mirror boundaries as
/// [`gaussian_blur`], and the SSIM map is averaged over **all** pixels (not only those whose
/// window fits inside the image). Identical images give exactly 1. The window is in pixels,
/// so SSIM depends on the grid's resolution.
///
/// # Panics
/// If either image is not `width × height`.
pub fn ssim(test: &[f64], reference: &[f64], width: usize, height: usize) -> f64 {
    assert_eq!(test.len(), width * height, "test image is not {width}×{height}");
    assert_eq!(reference.len(), width * height, "reference image is not {width}×{height}");
    let kernel = gaussian_kernel(SSIM_SIGMA_PX, SSIM_RADIUS_PX);
    let local = |img: &[f64]| convolve_separable(img, width, height, &kernel);
    let product = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(a, b)| a * b).collect::<Vec<_>>();
    let (mx, my) = (local(test), local(reference));
    let (xx, yy, xy) = (
        local(&product(test, test)),
        local(&product(reference, reference)),
        local(&product(test, reference)),
    );
    let map = |i: usize| {
        let (vx, vy, cxy) = (xx[i] - mx[i] * mx[i], yy[i] - my[i] * my[i], xy[i] - mx[i] * my[i]);
        ((2.0 * mx[i] * my[i] + SSIM_C1) * (2.0 * cxy + SSIM_C2))
            / ((mx[i] * mx[i] + my[i] * my[i] + SSIM_C1) * (vx + vy + SSIM_C2))
    };
    ordered_sum(width * height, map) / (width * height) as f64
}

/// PSNR and SSIM of `points` (domain units, y up) against `density`, both blurred with a
/// Gaussian of σ = `sigma` mean point spacings; see the module doc for the pipeline.
///
/// Errors: those of [`splat_counts`], or `sigma` negative or not finite.
pub fn blur_score(points: &[DVec2], density: &DensityGrid, sigma: f64) -> Result<BlurScore, MetricsError> {
    Ok(blur_curve(points, density, &[sigma])?[0])
}

/// [`blur_score`] for each σ of `sigmas` (mean point spacings), splatting the points once.
///
/// Errors: those of [`splat_counts`], or a σ negative or not finite.
pub fn blur_curve(
    points: &[DVec2],
    density: &DensityGrid,
    sigmas: &[f64],
) -> Result<Vec<BlurScore>, MetricsError> {
    if let Some(&bad) = sigmas.iter().find(|s| !(s.is_finite() && **s >= 0.0)) {
        return Err(MetricsError::BadParameter { name: "sigma", value: bad, expected: "finite and ≥ 0" });
    }
    let counts = splat_counts(points, density)?;
    let (w, h) = (density.width(), density.height());
    let n = points.len();
    let target = density.values();
    let total: f64 = target.iter().sum();
    let samples: Vec<f64> = counts.iter().map(|c| c * total / n as f64).collect();
    let px_per_spacing = mean_spacing(density.domain(), n) * w.max(h) as f64;
    let mut scores = Vec::with_capacity(sigmas.len());
    for &sigma in sigmas {
        let sigma_px = sigma * px_per_spacing;
        let blurred_target = gaussian_blur(target, w, h, sigma_px);
        let blurred_samples = gaussian_blur(&samples, w, h, sigma_px);
        let peak = blurred_target.iter().copied().fold(0.0, f64::max);
        let psnr = psnr(&blurred_samples, &blurred_target, peak);
        let scale = |img: &[f64]| img.iter().map(|v| v / peak).collect::<Vec<_>>();
        let ssim = ssim(&scale(&blurred_samples), &scale(&blurred_target), w, h);
        scores.push(BlurScore { n, sigma, sigma_px, psnr, ssim });
    }
    Ok(scores)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{density_iid, density_jittered};
    use crate::metrics::fixtures;

    /// Relative rounding tolerance for sums over ~10⁵ pixels of products with kernel weights.
    const ROUNDING: f64 = 1e-12;

    fn test_image(w: usize, h: usize) -> Vec<f64> {
        // Deterministic, irregular, with a hot spot at the corner (tests the boundary).
        let mut img: Vec<f64> = (0..w * h).map(|i| ((i * 7919) % 101) as f64 / 100.0).collect();
        img[0] = 50.0;
        img[w * h - 1] = 30.0;
        img
    }

    #[test]
    fn blur_preserves_mass() {
        for (w, h, sigma) in [(64, 48, 2.5), (37, 5, 6.0), (1, 9, 1.0), (200, 150, 0.3)] {
            let img = test_image(w, h);
            let before: f64 = img.iter().sum();
            let after: f64 = gaussian_blur(&img, w, h, sigma).iter().sum();
            assert!((after - before).abs() <= ROUNDING * before, "{w}×{h} σ {sigma}: {before} → {after}");
        }
    }

    #[test]
    fn blur_of_constant_is_constant_and_delta_is_gaussian() {
        let flat = gaussian_blur(&vec![3.0; 40 * 30], 40, 30, 4.0);
        assert!(flat.iter().all(|v| (v - 3.0).abs() < ROUNDING), "mirror boundaries keep constants");
        let (w, sigma) = (61, 3.0);
        let mut delta = vec![0.0; w * w];
        delta[30 * w + 30] = 1.0;
        let b = gaussian_blur(&delta, w, w, sigma);
        // Peak of a sampled 2D Gaussian ≈ 1/(2πσ²) (1.8% high at σ = 3 from sampling; 3%).
        let peak = 1.0 / (std::f64::consts::TAU * sigma * sigma);
        assert!((b[30 * w + 30] / peak - 1.0).abs() < 0.03, "{} vs {peak}", b[30 * w + 30]);
        assert!((b[30 * w + 33] - b[33 * w + 30]).abs() < ROUNDING, "isotropic");
        assert!((b[30 * w + 27] - b[30 * w + 33]).abs() < ROUNDING, "symmetric");
    }

    #[test]
    fn blur_is_independent_of_thread_count() {
        let (w, h) = (300, 200);
        let img = test_image(w, h);
        let run = |threads| {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            pool.install(|| {
                let b = gaussian_blur(&img, w, h, 3.0);
                (ssim(&b, &img, w, h), b)
            })
        };
        assert_eq!(run(1), run(4));
    }

    #[test]
    fn identical_images_score_perfectly() {
        let (w, h) = (50, 40);
        let img = test_image(w, h);
        assert_eq!(ssim(&img, &img, w, h), 1.0);
        assert_eq!(psnr(&img, &img, 1.0), f64::INFINITY);
        let other: Vec<f64> = img.iter().map(|v| v * 0.5).collect();
        assert!(ssim(&other, &img, w, h) < 1.0);
        assert!(psnr(&other, &img, 1.0).is_finite());
    }

    #[test]
    fn bad_sigma_and_points_are_errors() {
        let g = fixtures::constant(16, 16);
        let pts = [DVec2::splat(0.5)];
        assert!(matches!(blur_score(&pts, &g, -1.0), Err(MetricsError::BadParameter { .. })));
        assert!(matches!(blur_score(&pts, &g, f64::NAN), Err(MetricsError::BadParameter { .. })));
        assert_eq!(blur_score(&[], &g, 1.0), Err(MetricsError::NoPoints));
        assert!(matches!(
            blur_score(&[DVec2::new(0.5, 1.0)], &g, 1.0),
            Err(MetricsError::OutsideDomain { index: 0, .. })
        ));
    }

    #[test]
    fn splat_follows_y_up() {
        let g = fixtures::constant(4, 4);
        let c = splat_counts(&[DVec2::new(0.1, 0.9)], &g).unwrap();
        assert_eq!(c[0], 1.0, "a point near the top-left lands in image row 0, column 0");
    }

    #[test]
    fn jitter_scores_better_than_iid() {
        // At σ = 1 spacing a Gaussian averages ≈ 4πσ² ≈ 12.6 samples, so the blurred i.i.d.
        // image keeps Poisson noise of relative size ≈ 1/√12.6 ≈ 0.28; stratified jitter far
        // less. Measured (seed 1): PSNR 19.5 vs 30.5 dB, SSIM 0.38 vs 0.76 on mixed; 16.8 vs
        // 28.2 dB, 0.50 vs 0.84 on camera. Thresholds: jitter ≥ 3 dB and ≥ 0.05 SSIM better.
        for (name, g) in [("mixed", fixtures::mixed(256, 256)), ("camera", fixtures::camera())] {
            let iid = blur_score(&density_iid(&g, 10_000, 3).unwrap(), &g, 1.0).unwrap();
            let jit = blur_score(&density_jittered(&g, 10_000, 3).unwrap(), &g, 1.0).unwrap();
            assert!(jit.psnr > iid.psnr + 3.0, "{name}: {iid:?} vs {jit:?}");
            assert!(jit.ssim > iid.ssim + 0.05, "{name}: {iid:?} vs {jit:?}");
        }
    }

    #[test]
    fn curve_improves_with_sigma_for_iid() {
        // Blurring more averages more samples: for i.i.d. points the PSNR grows with σ
        // (noise power ∝ 1/σ² against a slowly varying target).
        let g = fixtures::mixed(128, 128);
        let curve = blur_curve(&density_iid(&g, 10_000, 5).unwrap(), &g, &[0.5, 1.0, 2.0, 4.0]).unwrap();
        assert!(curve.windows(2).all(|p| p[1].psnr > p[0].psnr), "{curve:?}");
        let d = mean_spacing(g.domain(), 10_000) * 128.0;
        assert!((curve[1].sigma_px - d).abs() < ROUNDING, "σ = 1 spacing is {d} px");
    }
}

//! Target radial power spectrum P(ν) → target pair correlation g(r) by the 2D Hankel transform
//! (Bessel J0), after Heck, Schlömer, Deussen 2013.
//!
//! # Normalization in the project's units
//! For a stationary isotropic process of density ρ in the plane, the structure factor is
//! S(k) = 1 + ρ ∫ (g(x) − 1) e^{−2πi k·x} d²x (k in cycles per unit length), and the inverse is
//! g(r) = 1 + (1/ρ) ∫ (S(k) − 1) e^{2πi k·x} d²k. For radial functions the 2D Fourier transform
//! is the Hankel transform, ∫ f(|k|) e^{2πi k·x} d²k = ∫₀^∞ f(k) J0(2πkr) 2πk dk, so
//!
//!   g(r) = 1 + (1/ρ) ∫₀^∞ (P(k) − 1) J0(2πkr) 2πk dk.
//!
//! On the unit torus with N points, ρ = N and the periodogram P (METRICS.md §1) estimates S.
//! With ν = k/√N (f/√N) and s = r·√N (units of the mean spacing 1/√N): dk = √N dν, kr = νs,
//! 2πk dk = 2πN ν dν, and the N cancels:
//!
//!   g(s) = 1 + 2π ∫₀^∞ (P(ν) − 1) J0(2πνs) ν dν,
//!
//! independent of N. (On the torus the periodogram has an extra factor (N − 1)/N on the
//! pair term, below the tolerances used here for N ≥ 10³.) Check: a step P = 0 below ν0 gives
//! g(s) = 1 − ν0·J1(2πν0 s)/s, g(0) = 1 − πν0².
//!
//! # Quadrature
//! P − 1 vanishes past the target's last breakpoint ([`Target::breakpoints`]), so the integral
//! is over a finite range, split at every breakpoint (where P jumps or kinks) and into panels
//! no wider than [`MAX_PANEL`] and a quarter of the period 1/s of J0(2πνs), each integrated by
//! 8-point Gauss–Legendre. J0 is [`bessel_j0`]: its power series for |x| ≤ 12, the Hankel
//! asymptotic expansion beyond.

use super::target::{Target, TargetError};

/// Largest quadrature panel, in f/√N.
pub const MAX_PANEL: f64 = 0.05;

/// Panels per period 1/s of J0(2πνs) (at least), so each panel spans ≤ a quarter period.
const PANELS_PER_PERIOD: f64 = 4.0;

/// |x| up to which [`bessel_j0`] sums the power series (terms peak near 4·10³ at x = 12, so
/// ≈ 4 digits of the 16 are lost to cancellation: error ≲ 10⁻¹²); the asymptotic series beyond
/// has its smallest term ≈ e^{−2x} ≈ 4·10⁻¹¹ at x = 12 and less further out.
const J0_SERIES_MAX: f64 = 12.0;

/// Gauss–Legendre nodes (positive half) and weights on [−1, 1], 8 points (exact for
/// polynomials of degree ≤ 15; checked by a test).
const GL8: [(f64, f64); 4] = [
    (0.183_434_642_495_649_8, 0.362_683_783_378_362),
    (0.525_532_409_916_329, 0.313_706_645_877_887_3),
    (0.796_666_477_413_626_7, 0.222_381_034_453_374_5),
    (0.960_289_856_497_536_3, 0.101_228_536_290_376_3),
];

/// The Bessel function of the first kind of order 0, J0(x), for any finite x (absolute error
/// ≲ 10⁻¹⁰; see `J0_SERIES_MAX`).
pub fn bessel_j0(x: f64) -> f64 {
    let x = x.abs();
    if x <= J0_SERIES_MAX {
        // J0(x) = Σ_m (−x²/4)^m / (m!)².
        let q = -0.25 * x * x;
        let (mut term, mut sum) = (1.0, 1.0);
        for m in 1..80 {
            term *= q / (m * m) as f64;
            sum += term;
            if term.abs() < 1e-17 * sum.abs().max(1e-3) {
                break;
            }
        }
        sum
    } else {
        // DLMF 10.17.3 with ν = 0: J0 ~ √(2/(πx))·(P cos ω − Q sin ω), ω = x − π/4,
        // P = Σ (−1)^k a_{2k}/x^{2k}, Q = Σ (−1)^k a_{2k+1}/x^{2k+1},
        // a_k = a_{k−1}·(−(2k − 1)²)/(8k), a_0 = 1. Summed while the terms decrease.
        let (mut p, mut q) = (1.0, 0.0);
        let mut a = 1.0; // a_k / x^k
        let mut last = f64::INFINITY;
        for k in 1..60 {
            a *= -(((2 * k - 1) * (2 * k - 1)) as f64) / (8.0 * k as f64 * x);
            if a.abs() >= last || a.abs() < 1e-17 {
                break;
            }
            last = a.abs();
            // (−1)^{⌊k/2⌋}: k = 1 → +, 2 → −, 3 → −, 4 → +, …
            let sign = if (k / 2) % 2 == 0 { 1.0 } else { -1.0 };
            if k % 2 == 0 {
                p += sign * a;
            } else {
                q += sign * a;
            }
        }
        let w = x - std::f64::consts::FRAC_PI_4;
        (2.0 / (std::f64::consts::PI * x)).sqrt() * (p * w.cos() - q * w.sin())
    }
}

/// ∫_a^b f by 8-point Gauss–Legendre on panels of width ≤ `h`.
fn integrate(a: f64, b: f64, h: f64, f: &impl Fn(f64) -> f64) -> f64 {
    if b <= a {
        return 0.0;
    }
    let panels = ((b - a) / h).ceil().max(1.0) as usize;
    let w = (b - a) / panels as f64;
    let mut total = 0.0;
    for i in 0..panels {
        let mid = a + (i as f64 + 0.5) * w;
        let half = 0.5 * w;
        let mut s = 0.0;
        for &(x, wt) in &GL8 {
            s += wt * (f(mid - half * x) + f(mid + half * x));
        }
        total += s * half;
    }
    total
}

/// The target pair correlation g(s) = 1 + 2π ∫ (P(ν) − 1) J0(2πνs) ν dν at each distance in
/// `s` (units of 1/√N; module doc), for a target with a radial spectrum.
///
/// P is evaluated just inside each breakpoint interval, so a jump at a breakpoint is
/// integrated exactly. Errors with [`TargetError::NoSpectrum`] for [`Target::Gbn`].
pub fn target_pair_correlation(target: &Target, s: &[f64]) -> Result<Vec<f64>, TargetError> {
    let breaks = target.breakpoints().ok_or_else(|| TargetError::NoSpectrum(target.to_text()))?;
    let power = |nu: f64| target.power(nu).unwrap_or(1.0);
    Ok(s.iter()
        .map(|&s| {
            let h = MAX_PANEL.min(1.0 / (PANELS_PER_PERIOD * s.abs().max(1e-300)));
            let integrand = |nu: f64| (power(nu) - 1.0) * bessel_j0(std::f64::consts::TAU * nu * s) * nu;
            let sum: f64 = breaks.windows(2).map(|w| integrate(w[0], w[1], h, &integrand)).sum();
            1.0 + std::f64::consts::TAU * sum
        })
        .collect())
}

/// Tolerance of the realizability check: g may dip this far below 0 (quadrature, and the
/// noise of a measured curve) before a target is refused.
pub const REALIZABLE_G_TOLERANCE: f64 = 0.05;

/// Checks that the target's pair correlation is ≥ −[`REALIZABLE_G_TOLERANCE`] at the given
/// distances (units of 1/√N), returning g there.
pub fn checked_target_pair_correlation(target: &Target, s: &[f64]) -> Result<Vec<f64>, TargetError> {
    let g = target_pair_correlation(target, s)?;
    if let Some((i, &gmin)) = g.iter().enumerate().min_by(|a, b| a.1.total_cmp(b.1))
        && gmin < -REALIZABLE_G_TOLERANCE
    {
        return Err(TargetError::Unrealizable { target: target.to_text(), g: gmin, r: s[i] });
    }
    Ok(g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::dart_throwing;
    use crate::spectrum::{Method, RadialCurve, pair_correlation, periodogram, radial_spectrum};

    #[test]
    fn gauss_legendre_is_exact_to_degree_15() {
        for deg in 0..=15 {
            let got = integrate(-1.0, 1.0, 2.0, &|x: f64| x.powi(deg));
            let want = if deg % 2 == 1 { 0.0 } else { 2.0 / (deg + 1) as f64 };
            assert!((got - want).abs() < 1e-14, "degree {deg}: {got} vs {want}");
        }
    }

    #[test]
    fn j0_matches_known_values_and_zeros() {
        // Values from Abramowitz & Stegun Table 9.1 / DLMF (15–16 digits).
        let values = [
            (0.0, 1.0),
            (1.0, 0.765_197_686_557_966_6),
            (5.0, -0.177_596_771_314_338_3),
            (10.0, -0.245_935_764_451_348_3),
            (20.0, 0.167_024_664_340_583_2),
            (50.0, 0.055_812_327_669_251_8),
        ];
        for (x, want) in values {
            assert!((bessel_j0(x) - want).abs() < 1e-10, "J0({x}) = {} vs {want}", bessel_j0(x));
            assert_eq!(bessel_j0(-x), bessel_j0(x));
        }
        // The first zeros j_{0,k} (DLMF Table 10.21.1), on both sides of the branch switch.
        for z in [
            2.404_825_557_695_773,
            5.520_078_110_286_311,
            8.653_727_912_911_013,
            14.930_917_708_487_786,
            18.071_063_967_910_923,
        ] {
            assert!(bessel_j0(z).abs() < 1e-10, "J0({z}) = {}", bessel_j0(z));
        }
        // The two branches agree at the switch.
        let (a, b) = (bessel_j0(J0_SERIES_MAX), bessel_j0(J0_SERIES_MAX + 1e-12));
        assert!((a - b).abs() < 1e-10, "{a} vs {b}");
    }

    #[test]
    fn step_transform_has_the_closed_form_at_zero_and_a_gaussian_is_exact() {
        // g(0) = 1 − πν0² for a step.
        let t = Target::step(0.4).unwrap();
        let g0 = target_pair_correlation(&t, &[0.0]).unwrap()[0];
        assert!((g0 - (1.0 - std::f64::consts::PI * 0.16)).abs() < 1e-12, "{g0}");
        // A Gaussian hole P = 1 − A·exp(−ν²/(2σ²)) (as a dense curve) transforms to
        // g = 1 − A·2πσ²·exp(−2π²σ²s²); the interpolation error of the curve (Δν = 10⁻³)
        // is ≲ 10⁻⁶.
        let (a, sigma) = (0.8, 0.3);
        let f: Vec<f64> = (1..=3000).map(|i| i as f64 * 1e-3).collect();
        let power = f.iter().map(|&v| 1.0 - a * (-v * v / (2.0 * sigma * sigma)).exp()).collect();
        let curve = RadialCurve {
            label: "gauss".into(),
            anisotropy_db: vec![f64::NAN; f.len()],
            f_over_sqrt_n: f,
            power,
        };
        let t = Target::curve(curve).unwrap();
        let s: Vec<f64> = (0..40).map(|i| i as f64 * 0.1).collect();
        let g = target_pair_correlation(&t, &s).unwrap();
        for (&s, &g) in s.iter().zip(&g) {
            let pi = std::f64::consts::PI;
            let want = 1.0 - a * 2.0 * pi * sigma * sigma * (-2.0 * pi * pi * sigma * sigma * s * s).exp();
            assert!((g - want).abs() < 2e-5, "s = {s}: {g} vs {want}");
        }
        assert!(target_pair_correlation(&Target::Gbn, &s).is_err());
    }

    #[test]
    fn unrealizable_peak_is_refused() {
        // A deep hole with a shoulder below 1: g(0) = 1 − π·0.5² − … < 0.
        let t = Target::peak(0.5, 0.2, 0.2).unwrap();
        let e = checked_target_pair_correlation(&t, &[0.0, 0.5]).unwrap_err();
        assert!(matches!(e, TargetError::Unrealizable { .. }), "{e:?}");
        assert!(checked_target_pair_correlation(&Target::step(0.5).unwrap(), &[0.0, 0.5]).is_ok());
    }

    /// Round trip against the direct estimator: the g(r) of dart-throwing sets measured by
    /// `pair_correlation` and transformed from their own measured radial spectrum agree.
    #[test]
    fn transform_of_measured_spectrum_matches_measured_pair_correlation() {
        let n = 1024;
        let sets: Vec<_> = (0..8).map(|r| dart_throwing(n, 0.75, 900 + r).unwrap().points).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let kmax = 6 * 32; // 6√N
        let rad = radial_spectrum(&periodogram(&views, kmax, Method::Auto));
        let curve = RadialCurve {
            label: "dart".into(),
            f_over_sqrt_n: rad.f_over_sqrt_n.clone(),
            power: rad.power.clone(),
            anisotropy_db: rad.anisotropy_db.clone(),
        };
        let target = Target::curve(curve).unwrap();
        let sqrt_n = (n as f64).sqrt();
        let bins = 30;
        let pcf = pair_correlation(&views, 3.0 / sqrt_n, bins).unwrap();
        let s = pcf.r_times_sqrt_n();
        let g = target_pair_correlation(&target, &s).unwrap();
        // The hard core at 0.75·d_max = 0.806/√N makes g jump; the transform of a spectrum cut
        // at 6√N rings there (Gibbs, width ≈ 1/6 of a spacing), so bins within 0.3/√N of the
        // jump are left out. Elsewhere the difference is the estimators' noise (pair counts
        // per bin ≥ 8·N·2πs·0.1 ≈ 2·10³ beyond the core) plus the truncation ripple.
        let jump = 0.75 * crate::spectrum::d_max(n as f64) * sqrt_n;
        let mut worst: f64 = 0.0;
        let mut sq = 0.0;
        let mut used = 0;
        for i in 0..bins {
            if (s[i] - jump).abs() < 0.3 {
                continue;
            }
            let d = g[i] - pcf.g[i];
            worst = worst.max(d.abs());
            sq += d * d;
            used += 1;
        }
        let rms = (sq / used as f64).sqrt();
        eprintln!("round trip: worst |Δg| = {worst:.4}, rms {rms:.4} over {used} bins");
        assert!(worst < ROUND_TRIP_MAX && rms < ROUND_TRIP_RMS, "worst {worst}, rms {rms}");
    }

    /// Round-trip tolerances on g (dimensionless). Measured (seeds 900–907): worst 0.106 (the
    /// Gibbs ripple inside the hard core), rms 0.039; about 1.4× margin.
    const ROUND_TRIP_MAX: f64 = 0.15;
    const ROUND_TRIP_RMS: f64 = 0.05;
}

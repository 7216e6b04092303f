//! Radial power and anisotropy of a periodogram (METRICS.md §1).
//!
//! # Annuli
//! Annulus i holds the integer frequencies with 2i ≤ |k| < 2i + 2 (width
//! [`ANNULUS_WIDTH`] = 2 integer frequencies), DC excluded, so annulus 0 is the 8 frequencies
//! with 0 < |k| < 2. Membership is decided exactly on integers (4i² ≤ kx² + ky² < 4(i+1)²).
//! Only annuli that lie entirely inside the evaluated disk |k| ≤ kmax are reported: i = 0 …
//! ⌊kmax/2⌋ − 1 (for kmax = 320 that is 160 annuli, the last one [318, 320); the frequencies
//! with |k| = 320 exactly are not used). The reported frequency of annulus i is its centre
//! (2i + 1)/√N. This is the convention of the reference curves in `shared/reference/spectra/`
//! (same centres and same `n_freqs_in_annulus`).

use super::Periodogram;

/// Width of one annulus, in integer-frequency units.
pub const ANNULUS_WIDTH: usize = 2;

/// Radial mean power and anisotropy per annulus (see the module doc for the annuli).
///
/// Invariant: `f_over_sqrt_n`, `power`, `anisotropy_db` and `count` have one entry per annulus,
/// annulus i at index i; `f_over_sqrt_n` is increasing.
#[derive(Clone, Debug, PartialEq)]
pub struct RadialSpectrum {
    /// Mean number of points per realization (the N of f/√N).
    pub n: f64,
    /// Number of realizations averaged in the periodogram.
    pub realizations: usize,
    /// Annulus centres (2i + 1)/√N, in f/√N.
    pub f_over_sqrt_n: Vec<f64>,
    /// Mean of the (realization-averaged) periodogram over the annulus; white noise = 1.
    pub power: Vec<f64>,
    /// 10·log10(s²/mean²) over the annulus, s² the unbiased variance of the averaged
    /// periodogram values, in dB. ≈ −10·log10(R) for R averaged isotropic random sets; NaN
    /// when the annulus has fewer than 2 frequencies or its mean is 0, −∞ if all values are
    /// equal.
    pub anisotropy_db: Vec<f64>,
    /// Number of integer frequencies in the annulus.
    pub count: Vec<usize>,
}

impl RadialSpectrum {
    /// Number of annuli.
    pub fn len(&self) -> usize {
        self.power.len()
    }

    /// Whether there are no annuli (kmax < 2).
    pub fn is_empty(&self) -> bool {
        self.power.is_empty()
    }

    /// Centre of annulus `i` in integer-frequency units, 2i + 1.
    pub fn k_center(i: usize) -> f64 {
        (ANNULUS_WIDTH * i) as f64 + ANNULUS_WIDTH as f64 / 2.0
    }
}

/// The annulus index of integer frequency (kx, ky): ⌊|k| / 2⌋, computed exactly.
pub fn annulus_of(kx: i64, ky: i64) -> usize {
    let k2 = (kx * kx + ky * ky) as u64;
    k2.isqrt() as usize / ANNULUS_WIDTH
}

/// Radial power and anisotropy of `p`, one entry per complete annulus (module doc).
pub fn radial_spectrum(p: &Periodogram) -> RadialSpectrum {
    let bins = p.kmax / ANNULUS_WIDTH;
    let mut sum = vec![0.0; bins];
    let mut count = vec![0usize; bins];
    for (kx, ky, v) in p.iter() {
        let i = annulus_of(kx, ky);
        if i < bins {
            sum[i] += v;
            count[i] += 1;
        }
    }
    let mean: Vec<f64> =
        sum.iter().zip(&count).map(|(&s, &c)| if c > 0 { s / c as f64 } else { f64::NAN }).collect();
    // Second pass for the variance (no cancellation from Σp² − n·mean²).
    let mut sq = vec![0.0; bins];
    for (kx, ky, v) in p.iter() {
        let i = annulus_of(kx, ky);
        if i < bins {
            let d = v - mean[i];
            sq[i] += d * d;
        }
    }
    let anisotropy_db = (0..bins)
        .map(|i| {
            if count[i] < 2 || mean[i] == 0.0 || mean[i].is_nan() {
                return f64::NAN;
            }
            let var = sq[i] / (count[i] - 1) as f64;
            10.0 * (var / (mean[i] * mean[i])).log10()
        })
        .collect();
    let sqrt_n = p.n.sqrt();
    RadialSpectrum {
        n: p.n,
        realizations: p.realizations,
        f_over_sqrt_n: (0..bins).map(|i| RadialSpectrum::k_center(i) / sqrt_n).collect(),
        power: mean,
        anisotropy_db,
        count,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::DVec2;
    use crate::baseline::{jittered, white_noise};
    use crate::spectrum::{Method, periodogram};

    #[test]
    fn annuli_follow_the_reference_convention() {
        // Counts of the reference files (`n_freqs_in_annulus` of white_N4096_R10.csv).
        let p = Periodogram { kmax: 9, n: 64.0, realizations: 1, power: synthetic(9) };
        let r = radial_spectrum(&p);
        assert_eq!(r.count, vec![8, 36, 64, 84]);
        assert_eq!(r.f_over_sqrt_n, vec![1.0 / 8.0, 3.0 / 8.0, 5.0 / 8.0, 7.0 / 8.0]);
        assert_eq!(annulus_of(2, 0), 1);
        assert_eq!(annulus_of(1, 1), 0);
        assert_eq!(annulus_of(3, 3), 2); // |k| = 4.24
    }

    /// A periodogram array with every value 1 on the disk |k| ≤ kmax (DC NaN).
    fn synthetic(kmax: usize) -> Vec<f64> {
        let k = kmax as i64;
        let mut v = Vec::new();
        for ky in -k..=k {
            for kx in -k..=k {
                let inside = kx * kx + ky * ky <= k * k && (kx, ky) != (0, 0);
                v.push(if inside { 1.0 } else { f64::NAN });
            }
        }
        v
    }

    #[test]
    fn white_noise_has_unit_radial_power() {
        // 4 × 1024 points, kmax = 64: each annulus averages ≥ 8 frequencies × 4 realizations
        // of Exp(1) values (half of them independent, P(−k) = P(k)), so the all-annuli mean has
        // a standard error ≈ 1/√(4·6400) ≈ 0.006; allow 0.03 (5σ).
        let sets: Vec<_> = (0..4).map(|r| white_noise(1024, 10 + r)).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let r = radial_spectrum(&periodogram(&views, 64, Method::Auto));
        assert_eq!(r.len(), 32);
        let total: usize = r.count.iter().sum();
        let mean = r.power.iter().zip(&r.count).map(|(p, &c)| p * c as f64).sum::<f64>() / total as f64;
        assert!((mean - 1.0).abs() < 0.03, "mean radial power {mean}");
        // Every annulus with ≥ 100 frequencies is within 5σ = 5/√(4·c/2) of 1.
        for i in 0..r.len() {
            let c = r.count[i] as f64;
            if c >= 100.0 {
                let tol = 5.0 / (2.0 * c).sqrt();
                assert!((r.power[i] - 1.0).abs() < tol, "annulus {i}: {} (tol {tol})", r.power[i]);
            }
        }
    }

    #[test]
    fn anisotropy_floor_is_minus_ten_log_r() {
        // R averaged Exp(1) values have var/mean² = 1/R: −10 dB for R = 10. The dB estimate of
        // one annulus with c frequencies (c/2 independent) has a standard error ≈
        // 4.34·√((κ − 1)·2/c) with κ = 3 + 6/R the kurtosis of the averaged values: ≈ 0.5 dB
        // for c ≈ 200 at R = 10. Averaged over the 32 annuli in [0.5, 2.5]√N (N = 1024) that
        // is ≈ 0.1 dB (measured: sd 0.05 dB over 8 seeds); allow ±0.25 dB, which fails for
        // R = 9 (−9.54 dB).
        let mean_aniso = |views: &[&[DVec2]]| {
            let r = radial_spectrum(&periodogram(views, 80, Method::Auto));
            let sel: Vec<f64> = (0..r.len())
                .filter(|&i| (0.5..=2.5).contains(&r.f_over_sqrt_n[i]))
                .map(|i| r.anisotropy_db[i])
                .collect();
            assert_eq!(sel.len(), 32);
            sel.iter().sum::<f64>() / sel.len() as f64
        };
        let sets: Vec<_> = (0..10).map(|r| white_noise(1024, 500 + r)).collect();
        let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
        let mean = mean_aniso(&views);
        assert!((mean + 10.0).abs() < 0.25, "mean anisotropy {mean} dB");
        // Control: one realization sits at the Exp(1) floor, 0 dB (measured −0.1…+0.06 over
        // 8 seeds), far from −10: allow ±1 dB.
        let one = mean_aniso(&views[..1]);
        assert!(one.abs() < 1.0, "single-realization anisotropy {one} dB");
    }

    #[test]
    fn jitter_matches_its_analytic_spectrum() {
        // E[P(k)] = 1 − sinc²(π kx/m)·sinc²(π ky/m) off mZ² (METRICS.md §1), averaged per
        // annulus. 8 realizations of 32×32; per annulus the standard error is ≈ mean/√(4c);
        // allow 5σ plus 0.01 for the annuli where the expectation is near 0.
        let m = 32;
        let sets: Vec<_> = (0..8).map(|r| jittered(m, 900 + r)).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let p = periodogram(&views, 64, Method::Auto);
        let r = radial_spectrum(&p);
        let sinc = |t: f64| if t == 0.0 { 1.0 } else { t.sin() / t };
        let mf = m as f64;
        let mut expected = vec![0.0; r.len()];
        for (kx, ky, _) in p.iter() {
            let i = annulus_of(kx, ky);
            if i < r.len() {
                let (sx, sy) = (
                    sinc(std::f64::consts::PI * kx as f64 / mf),
                    sinc(std::f64::consts::PI * ky as f64 / mf),
                );
                expected[i] += (1.0 - sx * sx * sy * sy) / r.count[i] as f64;
            }
        }
        for (i, &e) in expected.iter().enumerate() {
            let tol = 5.0 * e / (4.0 * r.count[i] as f64).sqrt() + 0.01;
            assert!((r.power[i] - e).abs() < tol, "annulus {i}: {} vs {e}", r.power[i]);
        }
        // Control: white noise at low frequency is far from the jitter expectation.
        let w = radial_spectrum(&periodogram(&[&white_noise(1024, 3)], 8, Method::Auto));
        assert!(w.power[0] - expected[0] > 0.3, "{} vs {}", w.power[0], expected[0]);
    }
}

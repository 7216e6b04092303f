//! Scalar summaries of a spectrum (METRICS.md §1) and the [`analyze`] entry point that the CLI
//! and the GUI share.
//!
//! All reported frequencies are in f/√N (UTK units) with N the mean number of points per
//! realization; all powers are relative to white noise (= 1).

use serde::Serialize;

use super::radial::{RadialSpectrum, radial_spectrum};
use super::{Method, Periodogram, max_peak_amplitude, periodogram, spacing};
use crate::DVec2;

/// Upper end of the low-frequency band of [`low_frequency_power`], in f/√N.
pub const P_LOW_F_HI: f64 = 0.5;
/// ν_eff: the disk-mean power C(ν) must exceed this for ν₁ (Heck et al. 2013).
pub const NU_EFF_HIGH: f64 = 0.5;
/// ν_eff: the disk-mean power C(ν₀) must be below this (Heck et al. 2013).
pub const NU_EFF_LOW: f64 = 0.1;
/// Ω: radial power level (relative to white noise) whose first crossing starts the window.
pub const OMEGA_ONSET_POWER: f64 = 1.0;
/// Ω: width of the window after the onset, in f/√N.
pub const OMEGA_WINDOW: f64 = 5.0;
/// Frequency band of the anisotropy summary, in f/√N (inclusive, on annulus centres).
pub const ANISOTROPY_BAND: (f64, f64) = (0.5, 2.5);
/// Inner radius of the 2D peak search, in integer-frequency units (excludes the Hann main lobe).
pub const PEAK_K_LO: f64 = 3.0;

/// P_low: the mean of the radial power over the annuli whose centre is below
/// `f_hi_over_sqrt_n`·√N (each annulus weighted equally), relative to white noise.
///
/// This is the definition behind the METRICS.md §3 table (jitter 0.22, dart throwing 0.074 at
/// N = 4096, checked against the reference curves); weighting by frequency count instead
/// ([`low_frequency_power_disk`]) gives 0.33 and 0.080 on the same curves. NaN if no annulus
/// lies in the band.
pub fn low_frequency_power(radial: &RadialSpectrum, f_hi_over_sqrt_n: f64) -> f64 {
    band_power(radial, f64::NEG_INFINITY, f_hi_over_sqrt_n)
}

/// The mean of the radial power over the annuli whose centre f/√N lies in [`lo`, `hi`) (each
/// annulus weighted equally, NaN annuli skipped), relative to white noise; NaN if no annulus
/// lies in the band. A step target's bands are `band_power(r, 0, 0.9·ν0)` and
/// `band_power(r, 1.3·ν0, 3)`.
pub fn band_power(radial: &RadialSpectrum, lo: f64, hi: f64) -> f64 {
    let sel: Vec<f64> = radial
        .f_over_sqrt_n
        .iter()
        .zip(&radial.power)
        .filter(|&(&f, p)| (lo..hi).contains(&f) && !p.is_nan())
        .map(|(_, &p)| p)
        .collect();
    if sel.is_empty() { f64::NAN } else { sel.iter().sum::<f64>() / sel.len() as f64 }
}

/// The mean of P over the integer frequencies with 0 < |k| < `f_hi_over_sqrt_n`·√N (each
/// frequency weighted equally), relative to white noise; truncated at kmax. NaN if empty.
/// See [`low_frequency_power`] for the one reported as P_low.
pub fn low_frequency_power_disk(p: &Periodogram, f_hi_over_sqrt_n: f64) -> f64 {
    let lim = f_hi_over_sqrt_n * p.n.sqrt();
    let lim2 = lim * lim;
    let (mut sum, mut count) = (0.0, 0usize);
    for (kx, ky, v) in p.iter() {
        if ((kx * kx + ky * ky) as f64) < lim2 {
            sum += v;
            count += 1;
        }
    }
    if count == 0 { f64::NAN } else { sum / count as f64 }
}

/// The highest annulus of the radial curve: (power relative to white noise, its centre in
/// f/√N). NaN annuli are skipped; (NaN, NaN) if there is none.
pub fn radial_peak(radial: &RadialSpectrum) -> (f64, f64) {
    let mut best = (f64::NAN, f64::NAN);
    for (&f, &p) in radial.f_over_sqrt_n.iter().zip(&radial.power) {
        if !p.is_nan() && (best.0.is_nan() || p > best.0) {
            best = (p, f);
        }
    }
    best
}

/// The effective Nyquist frequency ν_eff of Heck et al. (2013), from the periodogram (not the
/// pair correlation as in PSA), in f/√N.
///
/// C(ν) is the mean of P over the integer frequencies with 0 < |k| ≤ ν, evaluated at every
/// distinct |k| of the disk. Starting at ν = √N/2 and going up, ν₁ is the first |k| with
/// C(ν₁) > [`NU_EFF_HIGH`] (the largest evaluated |k| if C never exceeds it within kmax); then
/// ν₀ is the largest |k| ≤ ν₁ with C(ν₀) < [`NU_EFF_LOW`]. Returns ν₀/√N, or 0 if there is no
/// such ν₀ (white noise). A regular m×m grid gives the largest |k| below m, over m: ≈ 1.
pub fn effective_nyquist(p: &Periodogram) -> f64 {
    let kmax = p.kmax as i64;
    let top = (kmax * kmax) as usize;
    // Per |k|² sums and counts: 12·kmax² bytes, about a third of the periodogram itself.
    let mut sum = vec![0.0; top + 1];
    let mut count = vec![0u32; top + 1];
    for (kx, ky, v) in p.iter() {
        let k2 = (kx * kx + ky * ky) as usize;
        sum[k2] += v;
        count[k2] += 1;
    }
    // (|k|², C(|k|)) at every distinct |k|² present, increasing.
    let mut curve = Vec::new();
    let (mut s, mut c) = (0.0, 0u64);
    for k2 in 1..=top {
        if count[k2] > 0 {
            s += sum[k2];
            c += u64::from(count[k2]);
            curve.push((k2, s / c as f64));
        }
    }
    if curve.is_empty() {
        return 0.0;
    }
    let start2 = p.n / 4.0; // (√N/2)²
    let i1 =
        curve.iter().position(|&(k2, cv)| k2 as f64 >= start2 && cv > NU_EFF_HIGH).unwrap_or(curve.len() - 1);
    match curve[..=i1].iter().rev().find(|&&(_, cv)| cv < NU_EFF_LOW) {
        Some(&(k2, _)) => (k2 as f64).sqrt() / p.n.sqrt(),
        None => 0.0,
    }
}

/// The oscillation Ω: 10 × the area-weighted RMS of (radial power − 1) over the annuli whose
/// centre lies in [ν_osc, ν_osc + [`OMEGA_WINDOW`]·√N], dimensionless.
///
/// ν_osc is the centre of the first annulus whose power reaches [`OMEGA_ONSET_POWER`] (= 1).
/// Annulus i is weighted by its area, ∝ its centre 2i + 1. The window is truncated at the last
/// evaluated annulus (kmax), so with the default fmax = 5 it covers [ν_osc, 5√N] only. 0 if the
/// radial power never reaches 1.
pub fn oscillation(radial: &RadialSpectrum) -> f64 {
    let Some(onset) = radial.power.iter().position(|&p| p >= OMEGA_ONSET_POWER) else {
        return 0.0;
    };
    let f_lo = radial.f_over_sqrt_n[onset];
    let f_hi = f_lo + OMEGA_WINDOW;
    let (mut num, mut den) = (0.0, 0.0);
    for i in onset..radial.len() {
        let (f, p) = (radial.f_over_sqrt_n[i], radial.power[i]);
        if f > f_hi {
            break;
        }
        if p.is_nan() {
            continue;
        }
        let w = RadialSpectrum::k_center(i);
        num += w * (p - 1.0) * (p - 1.0);
        den += w;
    }
    10.0 * (num / den).sqrt()
}

/// Mean and maximum of the per-annulus anisotropy (dB) over the annuli whose centre lies in
/// [lo, hi] (f/√N). The mean is of the dB values. Non-finite annuli are skipped; (NaN, NaN) if
/// none remains.
pub fn anisotropy_stats(radial: &RadialSpectrum, lo: f64, hi: f64) -> (f64, f64) {
    let sel: Vec<f64> = radial
        .f_over_sqrt_n
        .iter()
        .zip(&radial.anisotropy_db)
        .filter(|&(&f, a)| f >= lo && f <= hi && a.is_finite())
        .map(|(_, &a)| a)
        .collect();
    if sel.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let mean = sel.iter().sum::<f64>() / sel.len() as f64;
    (mean, sel.iter().copied().fold(f64::NEG_INFINITY, f64::max))
}

/// Options of [`analyze`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectrumOptions {
    /// Largest frequency evaluated, in f/√N: the periodogram covers |k| ≤ ⌈fmax·√N⌉.
    /// Default 5 (METRICS.md §1).
    pub fmax: f64,
    /// How the periodogram is evaluated. Default [`Method::Auto`].
    pub method: Method,
    /// Outer radius of the 2D peak-amplitude search, in f/√N (the inner one is
    /// [`PEAK_K_LO`] integer frequencies). Default 3.
    pub peak_k_hi_over_sqrt_n: f64,
}

impl Default for SpectrumOptions {
    fn default() -> Self {
        Self { fmax: 5.0, method: Method::Auto, peak_k_hi_over_sqrt_n: 3.0 }
    }
}

/// The METRICS.md §1 scalars of a set of realizations. Field names are a JSON contract (the
/// CLI's `--json` output). Frequencies are in f/√N, powers relative to white noise.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct SpectrumSummary {
    /// Mean number of points per realization (f64 because realizations may differ in size).
    pub n: f64,
    /// Number of realizations averaged.
    pub realizations: usize,
    /// Mean radial power over the annuli below 0.5√N ([`low_frequency_power`]).
    pub p_low: f64,
    /// Height of the highest annulus of the radial curve ([`radial_peak`]).
    pub peak: f64,
    /// Centre of that annulus, in f/√N.
    pub peak_at: f64,
    /// Effective Nyquist frequency from the periodogram, in f/√N ([`effective_nyquist`]).
    pub nu_eff: f64,
    /// Oscillation Ω ([`oscillation`]), dimensionless.
    pub omega: f64,
    /// Mean anisotropy over [0.5, 2.5]√N, in dB ([`anisotropy_stats`]).
    pub aniso_mean_db: f64,
    /// Maximum anisotropy over [0.5, 2.5]√N, in dB.
    pub aniso_max_db: f64,
    /// Largest Hann-tapered 2D peak amplitude over 3 < |k| ≤ peak_k_hi·√N (DC = 1).
    pub max_peak_amplitude: f64,
    /// Its radius |k|/√N.
    pub max_peak_at: f64,
    /// δ_min: mean over realizations of the minimum toroidal distance / d_max.
    pub delta_min: f64,
    /// δ_avg: mean over realizations of the mean nearest-neighbour distance / d_max.
    pub delta_avg: f64,
}

/// Everything [`analyze`] computes.
#[derive(Clone, Debug, PartialEq)]
pub struct SpectrumReport {
    /// The realization-averaged periodogram on |k| ≤ ⌈fmax·√N⌉.
    pub periodogram: Periodogram,
    /// Its radial power and anisotropy.
    pub radial: RadialSpectrum,
    /// The scalars.
    pub summary: SpectrumSummary,
}

/// The full METRICS.md §1 analysis of `sets` (realizations on the unit torus [0, 1)²).
///
/// N is the mean number of points per realization; kmax = ⌈fmax·√N⌉. `sets` should be
/// non-empty with at least 2 points in each realization (the CLI checks this); otherwise the
/// affected values are NaN.
pub fn analyze(sets: &[&[DVec2]], options: &SpectrumOptions) -> SpectrumReport {
    let n = sets.iter().map(|s| s.len()).sum::<usize>() as f64 / sets.len().max(1) as f64;
    let sqrt_n = n.sqrt();
    let kmax = (options.fmax * sqrt_n).ceil().max(0.0) as usize;
    let p = periodogram(sets, kmax, options.method);
    let radial = radial_spectrum(&p);
    let (peak, peak_at) = radial_peak(&radial);
    let (aniso_mean_db, aniso_max_db) = anisotropy_stats(&radial, ANISOTROPY_BAND.0, ANISOTROPY_BAND.1);
    let amp = max_peak_amplitude(sets, PEAK_K_LO, options.peak_k_hi_over_sqrt_n * sqrt_n);
    let s = spacing(sets);
    let summary = SpectrumSummary {
        n,
        realizations: sets.len(),
        p_low: low_frequency_power(&radial, P_LOW_F_HI),
        peak,
        peak_at,
        nu_eff: effective_nyquist(&p),
        omega: oscillation(&radial),
        aniso_mean_db,
        aniso_max_db,
        max_peak_amplitude: amp.amplitude,
        max_peak_at: amp.at_f_over_sqrt_n,
        delta_min: s.delta_min,
        delta_avg: s.delta_avg,
    };
    SpectrumReport { periodogram: p, radial, summary }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{jittered, regular_grid, rotated_square_lattice, white_noise};

    #[test]
    fn regular_grid_has_nu_eff_one() {
        // P = 0 off mZ² and N on it (METRICS.md §1): C(ν) = 0 for ν < m, so ν₀ is the largest
        // |k| below m (here |k|² = 1021 = 30² + 11², ν₀/√N = 0.99853); the float residue off
        // the lattice is far below 0.1.
        let m = 32i64;
        let grid = regular_grid(m as usize);
        let p = periodogram(&[&grid], 40, Method::Auto);
        let nu = effective_nyquist(&p);
        let below = (0..m).flat_map(|x| (0..m).map(move |y| x * x + y * y)).filter(|&k2| k2 < m * m).max();
        let expected = (below.unwrap() as f64).sqrt() / m as f64;
        assert!((nu - expected).abs() < 1e-12, "ν_eff = {nu}, expected {expected}");
        // Control: white noise has C ≈ 1 everywhere, so no ν₀ (METRICS.md §3: 0).
        let w = white_noise(1024, 1);
        assert_eq!(effective_nyquist(&periodogram(&[&w], 40, Method::Auto)), 0.0);
    }

    #[test]
    fn jitter_nu_eff_matches_small_k_expansion() {
        // Jitter: E[P] ≈ π²|k|²/(3m²) near 0, so C(ν) ≈ π²ν²/(6m²) < 0.1 up to
        // ν ≈ √0.6/π·m = 0.2466·√N. With 4 × 32² points the crossing moves by noise of a few
        // percent; allow ±0.03.
        let sets: Vec<_> = (0..4).map(|r| jittered(32, 40 + r)).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let nu = effective_nyquist(&periodogram(&views, 40, Method::Auto));
        assert!((nu - 0.2466).abs() < 0.03, "ν_eff = {nu}");
    }

    #[test]
    fn scalars_of_handmade_curves() {
        let radial = RadialSpectrum {
            n: 16.0,
            realizations: 1,
            f_over_sqrt_n: vec![0.25, 0.75, 1.25, 1.75, 2.25, 2.75],
            power: vec![0.1, 0.3, 1.5, 0.5, 1.0, 1.0],
            anisotropy_db: vec![f64::NAN, 1.0, 3.0, -1.0, 2.0, 0.0],
            count: vec![8, 36, 64, 84, 100, 120],
        };
        assert_eq!(low_frequency_power(&radial, 0.5), 0.1);
        assert_eq!(low_frequency_power(&radial, 1.0), 0.2);
        assert_eq!(radial_peak(&radial), (1.5, 1.25));
        // Onset at annulus 2 (centre k = 5); weights 5, 7, 9, 11: Ω = 10·√((5·0.25 + 7·0.25)/32).
        let expected = 10.0 * ((5.0 * 0.25 + 7.0 * 0.25) / 32.0f64).sqrt();
        assert!((oscillation(&radial) - expected).abs() < 1e-12);
        assert_eq!(anisotropy_stats(&radial, 0.5, 2.5), (1.25, 3.0));
        let flat = RadialSpectrum { power: vec![0.5; 6], ..radial };
        assert_eq!(oscillation(&flat), 0.0);
    }

    #[test]
    fn analyze_combines_the_parts() {
        let sets: Vec<_> = (0..2).map(|r| white_noise(256, 70 + r)).collect();
        let views: Vec<&[_]> = sets.iter().map(Vec::as_slice).collect();
        let options = SpectrumOptions::default();
        let report = analyze(&views, &options);
        // kmax = ⌈5·16⌉ = 80 → 40 annuli.
        assert_eq!(report.periodogram.kmax, 80);
        assert_eq!(report.radial.len(), 40);
        let s = &report.summary;
        assert_eq!((s.n, s.realizations), (256.0, 2));
        assert_eq!(s.nu_eff, 0.0);
        // White noise: P_low ≈ 1 (16 × 8 annuli × Exp values, std ≈ 0.05), Ω = 10·RMS of noise
        // ≈ 10/√(2·c/2) ~ 1 for c ≈ 100…500 frequencies per annulus.
        assert!((s.p_low - 1.0).abs() < 0.3, "{s:?}");
        assert!(s.omega > 0.2 && s.omega < 3.0, "{s:?}");
        // Peak amplitude of white noise ≈ 4 × 1.5/√N ≈ 0.37 at N = 256 (METRICS.md §1).
        assert!(s.max_peak_amplitude > 0.1 && s.max_peak_amplitude < 0.7, "{s:?}");
        assert!(s.max_peak_at > 3.0 / 16.0 && s.max_peak_at <= 3.0, "{s:?}");
        assert_eq!(s.delta_min, spacing(&views).delta_min);
    }

    #[test]
    fn lattices_show_peaks_and_anisotropy() {
        // Control cases for the scalars: a regular 32×32 grid has P = N on mZ² and 0 elsewhere,
        // so the annuli holding lattice points are extremely anisotropic (var/mean² ≈ c/4 for 4
        // points of power N among c frequencies: > +10 dB), and its Hann-tapered amplitude at
        // k = (32, 0) is exactly DC (1) at |k|/√N = 1.
        let grid = regular_grid(32);
        let report = analyze(&[&grid], &SpectrumOptions::default());
        let s = &report.summary;
        assert!(s.aniso_max_db > 10.0, "{s:?}");
        assert!((s.max_peak_amplitude - 1.0).abs() < 1e-9 && (s.max_peak_at - 1.0).abs() < 1e-12, "{s:?}");
        // A rotated lattice puts its first peak shell at |k| = 1/a, between integer
        // frequencies; the 2D peak search (step 1/2) finds it within half a grid step.
        let a = 1.0 / 20.3;
        let rotated = rotated_square_lattice(a, 0.3).unwrap();
        let peak = max_peak_amplitude(&[&rotated], PEAK_K_LO, 30.0);
        assert!(peak.amplitude > 0.5, "{peak:?}");
        assert!((peak.k.length() - 1.0 / a).abs() < 0.5, "{peak:?}");
    }
}

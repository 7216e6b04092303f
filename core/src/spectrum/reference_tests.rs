//! The METRICS.md §3 reference table (N = 4096, 10 realizations, torus, periodogram route) and
//! the reference radial curves in `shared/reference/spectra/`, reproduced with our samplers and
//! estimators through [`analyze`], the entry point of the CLI.
//!
//! Our realizations are not the ones behind the references (different random streams), so
//! every comparison allows for the sampling noise of 10 realizations; the tolerances say where
//! they come from. Noise of an annulus mean: P is ≈ exponential with mean S(k) (a sum of many
//! independent terms, complex Gaussian), P(−k) = P(k), so an annulus of c frequencies averaged
//! over R realizations has variance ≈ S²·2/(R·c).

use std::path::PathBuf;

use super::{RadialSpectrum, SpectrumOptions, SpectrumReport, analyze};
use crate::DVec2;
use crate::baseline::{dart_throwing, jittered, white_noise};

/// Points per realization (METRICS.md §3).
const N: usize = 4096;
/// Realizations (METRICS.md §3).
const R: usize = 10;

fn analyze_sets(sets: &[Vec<DVec2>]) -> SpectrumReport {
    assert!(sets.iter().all(|s| s.len() == N));
    let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
    // Defaults: fmax = 5 → kmax = ⌈5·64⌉ = 320, the range of the reference curves.
    let report = analyze(&views, &SpectrumOptions::default());
    assert_eq!(report.periodogram.kmax, 320);
    report
}

/// A reference curve: (f/√N, radial mean power, anisotropy dB, frequencies per annulus).
struct Reference {
    f: Vec<f64>,
    power: Vec<f64>,
    count: Vec<usize>,
}

fn read_reference(name: &str) -> Reference {
    let path: PathBuf =
        [env!("CARGO_MANIFEST_DIR"), "..", "..", "shared", "reference", "spectra", name].iter().collect();
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap_or_else(|| panic!("no {name}"));
    let (cf, cp, cc) = (col("f_over_sqrtN_UTK_units"), col("radial_mean_power"), col("n_freqs_in_annulus"));
    let mut r = Reference { f: Vec::new(), power: Vec::new(), count: Vec::new() };
    for line in lines.filter(|l| !l.trim().is_empty()) {
        let v: Vec<f64> = line.split(',').map(|s| s.trim().parse().unwrap()).collect();
        r.f.push(v[cf]);
        r.power.push(v[cp]);
        r.count.push(v[cc] as usize);
    }
    r
}

/// Mean over annuli of (ours − ref)² / Var(ours − ref), Var from the module-doc noise model
/// with S the mean of both curves. ≈ 1 when both are realizations of the same process.
fn reduced_chi2(ours: &RadialSpectrum, reference: &Reference) -> f64 {
    let mut sum = 0.0;
    for i in 0..ours.len() {
        let s = 0.5 * (ours.power[i] + reference.power[i]);
        let var = 2.0 * s * s * 2.0 / (R as f64 * ours.count[i] as f64);
        sum += (ours.power[i] - reference.power[i]).powi(2) / var;
    }
    sum / ours.len() as f64
}

/// RMS of (ours − ref) over the annuli.
fn rms_deviation(ours: &RadialSpectrum, reference: &Reference) -> f64 {
    let ss: f64 = ours.power.iter().zip(&reference.power).map(|(a, b)| (a - b).powi(2)).sum();
    (ss / ours.len() as f64).sqrt()
}

/// The RMS deviation expected from noise alone: √(mean over annuli of Var(ours − ref)).
fn expected_rms(ours: &RadialSpectrum, reference: &Reference) -> f64 {
    let sv: f64 = (0..ours.len())
        .map(|i| {
            let s = 0.5 * (ours.power[i] + reference.power[i]);
            4.0 * s * s / (R as f64 * ours.count[i] as f64)
        })
        .sum();
    (sv / ours.len() as f64).sqrt()
}

/// Same annuli as the reference: centres (2i + 1)/64 and identical frequency counts.
fn check_same_annuli(ours: &RadialSpectrum, reference: &Reference) {
    assert_eq!(ours.len(), reference.f.len(), "number of annuli");
    for i in 0..ours.len() {
        assert!((ours.f_over_sqrt_n[i] - reference.f[i]).abs() < 1e-12, "centre {i}");
    }
    assert_eq!(ours.count, reference.count, "frequencies per annulus");
}

/// Compares the radial curve with a reference file: reduced χ² < 1.6 (expected 1; with 160
/// annuli its noise is ≈ 0.15, the extra margin is for the heavier-than-Gaussian tails of the
/// 8…100-frequency inner annuli), and RMS deviation < 1.5 × the noise-only RMS.
fn check_against_reference(ours: &RadialSpectrum, file: &str) -> (f64, f64) {
    let reference = read_reference(file);
    check_same_annuli(ours, &reference);
    let chi2 = reduced_chi2(ours, &reference);
    let (rms, noise) = (rms_deviation(ours, &reference), expected_rms(ours, &reference));
    assert!(chi2 < 1.6, "{file}: reduced χ² {chi2}");
    assert!(rms < 1.5 * noise, "{file}: RMS deviation {rms} vs noise {noise}");
    (chi2, rms)
}

fn print_row(name: &str, r: &SpectrumReport, chi2_rms: (f64, f64)) {
    let s = &r.summary;
    eprintln!(
        "{name}: δ_min {:.4} δ_avg {:.4} ν_eff {:.4} peak {:.4} ({:.4}) P_low {:.4} aniso {:.3} dB \
         (max {:.2}) Ω {:.3} 2D peak {:.4} ({:.3}) | χ² {:.3} RMS {:.4}",
        s.delta_min,
        s.delta_avg,
        s.nu_eff,
        s.peak,
        s.peak_at,
        s.p_low,
        s.aniso_mean_db,
        s.aniso_max_db,
        s.omega,
        s.max_peak_amplitude,
        s.max_peak_at,
        chi2_rms.0,
        chi2_rms.1
    );
}

/// The anisotropy floor of 10 averaged isotropic realizations is −10·log10(10) = −10 dB; one
/// annulus's estimate has a noise of ≈ 0.2 dB (sample variance of c/2 ≈ 1000 Gamma(10)
/// values, kurtosis 3.6), so the mean over the 64 annuli of [0.5, 2.5]√N is within ±0.1 dB;
/// ±0.25 dB still fails for R = 9 (−9.54 dB).
const ANISO_TOL_DB: f64 = 0.25;

#[test]
fn white_noise_reproduces_the_reference() {
    let sets: Vec<_> = (0..R as u64).map(|r| white_noise(N, 0x5EED_0000 + r)).collect();
    let report = analyze_sets(&sets);
    let fit = check_against_reference(&report.radial, "white_N4096_R10.csv");
    print_row("white", &report, fit);
    let s = &report.summary;
    // δ_min 0.01: per realization the minimum pair distance is Rayleigh with
    // P(d > r) = exp(−N²πr²/2), E[δ_min] = 0.0103, sd 0.0054; the mean of 10 has sd 0.0017.
    assert!((s.delta_min - 0.0103).abs() < 0.005, "δ_min {}", s.delta_min);
    // ν_eff 0: C(ν) ≈ 1 everywhere, never below 0.1.
    assert_eq!(s.nu_eff, 0.0);
    // P_low 0.99: mean of 16 annuli with 8…200 frequencies each, sd ≈ 0.02; allow 0.05.
    assert!((s.p_low - 0.99).abs() < 0.05, "P_low {}", s.p_low);
    // Peak "–": white noise has no peak; the maximum of the noisy curve is ≈ 1 + a few σ of
    // the smallest annuli (the reference's is 1.07 at 0.17; annulus 0 alone has sd
    // √(2/80) = 0.16, so 1.5 is its +3σ).
    assert!(s.peak > 1.0 && s.peak < 1.5, "peak {}", s.peak);
    assert!((s.aniso_mean_db + 10.0).abs() < ANISO_TOL_DB, "anisotropy {}", s.aniso_mean_db);
    // Control: the white curve is not the jitter curve (χ² ≈ 70 here, ≫ 1.6).
    let jitter = read_reference("jitter_N4096_R10.csv");
    let wrong = reduced_chi2(&report.radial, &jitter);
    assert!(wrong > 10.0, "χ² against the jitter curve {wrong}");
}

#[test]
fn jitter_reproduces_the_reference() {
    let m = 64;
    let sets: Vec<_> = (0..R as u64).map(|r| jittered(m, 0x7177_0000 + r)).collect();
    let report = analyze_sets(&sets);
    let fit = check_against_reference(&report.radial, "jitter_N4096_R10.csv");
    print_row("jitter", &report, fit);
    let s = &report.summary;
    // δ_min 0.05 (reference table, 2 digits). Over 20 groups of 10 realizations we measured a
    // mean of 0.046 and an sd of 0.0055 (range 0.038–0.058); ±0.015 is ≈ 2.5 sd.
    assert!((s.delta_min - 0.05).abs() < 0.015, "δ_min {}", s.delta_min);
    // ν_eff 0.25: analytic C(ν) ≈ π²ν²/(6m²) crosses 0.1 at 0.2466√N.
    assert!((s.nu_eff - 0.25).abs() < 0.02, "ν_eff {}", s.nu_eff);
    // P_low 0.22: the analytic expectation of the same annulus mean is computed here from
    // E[P] = 1 − sinc²(πkx/m)·sinc²(πky/m); the noise of the mean of 16 annuli is ≈ 0.005.
    let expected_p_low = jitter_expected_p_low(&report, m as f64);
    assert!((expected_p_low - 0.22).abs() < 0.01, "analytic P_low {expected_p_low}");
    assert!((s.p_low - expected_p_low).abs() < 0.015, "P_low {} vs {expected_p_low}", s.p_low);
    // Peak 1.02 (1.17): E[P] ≤ 1 for jitter, so the peak is the largest noise excursion of the
    // annuli where E[P] ≈ 1 (noise ≈ 0.01 each, maximum of ~100 of them ≈ +2.5σ): its height
    // is in [1, 1.05] and its position anywhere above 0.8√N, not reproducible at 1.17.
    assert!(s.peak > 1.0 && s.peak < 1.05, "peak {}", s.peak);
    assert!(s.peak_at > 0.8, "peak at {}", s.peak_at);
    assert!((s.aniso_mean_db + 10.0).abs() < ANISO_TOL_DB, "anisotropy {}", s.aniso_mean_db);
}

/// The bin mean over annuli below 0.5√N of the analytic jitter spectrum.
fn jitter_expected_p_low(report: &SpectrumReport, m: f64) -> f64 {
    let sinc = |t: f64| if t == 0.0 { 1.0 } else { t.sin() / t };
    let radial = &report.radial;
    let bins = radial.f_over_sqrt_n.iter().filter(|&&f| f < 0.5).count();
    let mut per_bin = vec![0.0; bins];
    for (kx, ky, _) in report.periodogram.iter() {
        let i = super::annulus_of(kx, ky);
        if i < bins {
            let (a, b) =
                (sinc(std::f64::consts::PI * kx as f64 / m), sinc(std::f64::consts::PI * ky as f64 / m));
            per_bin[i] += (1.0 - a * a * b * b) / radial.count[i] as f64;
        }
    }
    per_bin.iter().sum::<f64>() / bins as f64
}

#[test]
fn dart_throwing_reproduces_the_reference() {
    let sets: Vec<_> = (0..R as u64)
        .map(|r| {
            let d = dart_throwing(N, 0.75, 0xDA27_0000 + r).unwrap();
            assert!(d.complete);
            d.points
        })
        .collect();
    let report = analyze_sets(&sets);
    let fit = check_against_reference(&report.radial, "dart075_N4096_R10.csv");
    print_row("dart 0.75", &report, fit);
    let s = &report.summary;
    // δ_min 0.75: ≥ ρ by construction; ρ is close to jamming so some pair is within 1%.
    assert!(s.delta_min >= 0.75 && s.delta_min < 0.76, "δ_min {}", s.delta_min);
    // ν_eff 0.63: C(ν) rises through 0.1 with slope ≈ 0.25 per 0.1√N there, so ±0.01 of noise
    // in C moves ν₀ by ±0.004√N; allow ±0.03.
    assert!((s.nu_eff - 0.63).abs() < 0.03, "ν_eff {}", s.nu_eff);
    // Peak 1.69 (1.14): noise of one annulus there ≈ 1.69·√(2/(10·450)) ≈ 0.036; the
    // position may move by an annulus (2/64 = 0.031) on a flat top.
    assert!((s.peak - 1.69).abs() < 0.1, "peak {}", s.peak);
    assert!((s.peak_at - 1.14).abs() < 0.07, "peak at {}", s.peak_at);
    // P_low 0.074: mean of 16 annuli, noise ≈ 0.074·0.02 ≈ 0.0015; allow 0.006.
    assert!((s.p_low - 0.074).abs() < 0.006, "P_low {}", s.p_low);
    assert!((s.aniso_mean_db + 10.0).abs() < ANISO_TOL_DB, "anisotropy {}", s.aniso_mean_db);
}

//! The largest 2D peak amplitude of a point set (METRICS.md §1).
//!
//! The tapered transform F(k) = Σ_j w_j e^{−2πi k·x_j}, w = sin²(πx)·sin²(πy), on the grid
//! k = m/2 (m ∈ Z²) is the integer-frequency transform of the points x/2 (frequency step 1/2),
//! so it is evaluated by the same exact DFT or NUFFT as the periodogram, on the half plane
//! (|F(−k)| = |F(k)| for real weights).

use rayon::prelude::*;

use super::nufft;
use super::periodogram::{self, C64, Method};
use crate::DVec2;

/// The largest Hann-tapered spectral amplitude |Σ w_j e^{−2πi k·x_j}| / Σ w_j over a frequency
/// shell, evaluated on a grid of step 1/2 (2× oversampled). Amplitude 1 equals DC.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PeakAmplitude {
    /// The largest amplitude found (realizations combined as the root of the mean |F|²/(Σw)²).
    pub amplitude: f64,
    /// Its frequency, in integer-frequency units (half-integers possible).
    pub k: DVec2,
    /// Its radius |k| / √N.
    pub at_f_over_sqrt_n: f64,
}

/// The 2D Hann taper w(x) = sin²(πx)·sin²(πy) on the unit square (1-periodic, 1 at the centre,
/// 0 with zero slope on the border).
fn hann(p: DVec2) -> f64 {
    let (sx, sy) = ((std::f64::consts::PI * p.x).sin(), (std::f64::consts::PI * p.y).sin());
    sx * sx * sy * sy
}

/// Largest peak amplitude over k_lo < |k| ≤ k_hi (integer-frequency units), on the grid of
/// step 1/2; [`Method::Auto`] evaluation (see [`max_peak_amplitude_with`]).
pub fn max_peak_amplitude(sets: &[&[DVec2]], k_lo: f64, k_hi: f64) -> PeakAmplitude {
    max_peak_amplitude_with(sets, k_lo, k_hi, Method::Auto)
}

/// Largest peak amplitude over k_lo < |k| ≤ k_hi (integer-frequency units) with the given
/// evaluation: exact DFT, NUFFT (error of |F| ≤ 5·10⁻⁸ of its white-noise level √(Σw²)), or
/// `Auto` (exact when Σ_r N_r · (grid frequencies in the disk |k| ≤ k_hi) ≤
/// [`periodogram::AUTO_EXACT_MAX_WORK`]).
///
/// The frequency reported is the canonical one of the pair ±k: ky > 0, or ky = 0 and kx > 0;
/// among equal amplitudes the first in the order (ky, then kx ascending) wins. With no grid
/// frequency in the shell the amplitude is 0 at k = 0 (k = 0 itself, amplitude 1, is in the
/// shell only if k_lo < 0). Bit-identical for any thread count.
pub fn max_peak_amplitude_with(sets: &[&[DVec2]], k_lo: f64, k_hi: f64, method: Method) -> PeakAmplitude {
    AmplitudeMap::new(sets, k_hi, method).max_in(k_lo, k_hi)
}

/// Every local maximum (over its 8 grid neighbours, ties broken toward the lower index) of
/// amplitude ≥ `threshold` over k_lo < |k| ≤ k_hi, largest first: the peaks METRICS.md §1
/// counts (e.g. `threshold` 0.1, the supplement's circled marks).
pub fn peaks_above(sets: &[&[DVec2]], threshold: f64, k_lo: f64, k_hi: f64) -> Vec<PeakAmplitude> {
    AmplitudeMap::new(sets, k_hi, Method::Auto).peaks_above(threshold, k_lo, k_hi)
}

/// The Hann-tapered amplitude √(mean |F|²)/Σw on the grid k = m/2, |m| ≤ 2·k_hi (both half
/// planes through |F(−k)| = |F(k)|), for maxima, peak lists and 2D plots.
///
/// Invariants: `half` holds the half plane my ≥ 0 (the `half_index` layout of the periodogram module, side
/// `kmax`); values outside the disk |m| ≤ `r_hi` are not meaningful and read as `None`.
#[derive(Clone, Debug, PartialEq)]
pub struct AmplitudeMap {
    n: f64,
    kmax: usize,
    r_hi: f64,
    half: Vec<f64>,
}

impl AmplitudeMap {
    /// Evaluates the map up to |k| ≤ `k_hi` (integer-frequency units; a NaN or negative
    /// bound gives an empty map).
    pub fn new(sets: &[&[DVec2]], k_hi: f64, method: Method) -> AmplitudeMap {
        let n = sets.iter().map(|s| s.len()).sum::<usize>() as f64 / sets.len().max(1) as f64;
        if k_hi.is_nan() || k_hi < 0.0 || sets.is_empty() {
            return AmplitudeMap { n, kmax: 0, r_hi: -1.0, half: vec![f64::NAN] };
        }
        let r_hi = 2.0 * k_hi;
        let kmax = r_hi.floor() as usize;
        let total: usize = sets.iter().map(|s| s.len()).sum();
        let exact = match method {
            Method::Exact => true,
            Method::Fast => false,
            Method::Auto => periodogram::auto_is_exact(total, periodogram::disk_frequency_count(r_hi)),
        };
        let mut half = tapered_power_half(sets, kmax, r_hi, exact);
        half.iter_mut().for_each(|v| *v = v.sqrt());
        AmplitudeMap { n, kmax, r_hi, half }
    }

    /// The largest |m| stored (grid index units, step 1/2 in k).
    pub fn kmax(&self) -> usize {
        self.kmax
    }

    /// The mean point count N of the realizations.
    pub fn n(&self) -> f64 {
        self.n
    }

    /// The amplitude at grid index m = 2k, either half plane; `None` outside the disk.
    pub fn get(&self, mx: i64, my: i64) -> Option<f64> {
        let (mx, my) = if my < 0 || (my == 0 && mx < 0) { (-mx, -my) } else { (mx, my) };
        let r2 = (mx * mx + my * my) as f64;
        (r2 <= self.r_hi * self.r_hi).then(|| self.half[periodogram::half_index(self.kmax, mx, my)])
    }

    fn peak_at(&self, mx: i64, my: i64, a: f64) -> PeakAmplitude {
        let kv = DVec2::new(mx as f64 / 2.0, my as f64 / 2.0);
        PeakAmplitude { amplitude: a, k: kv, at_f_over_sqrt_n: kv.length() / self.n.sqrt() }
    }

    /// The canonical half plane's grid points within k_lo < |k| ≤ k_hi (and ≤ the map's
    /// radius), ky-major, kx ascending.
    fn shell(&self, k_lo: f64, k_hi: f64) -> impl Iterator<Item = (i64, i64, f64)> + '_ {
        let r_hi = (2.0 * k_hi).min(self.r_hi);
        let (lo2, hi2) = ((2.0 * k_lo).powi(2), r_hi * r_hi);
        let k = self.kmax as i64;
        (0..=k).flat_map(move |my| (-k..=k).map(move |mx| (mx, my))).filter_map(move |(mx, my)| {
            if my == 0 && mx < 0 {
                return None;
            }
            let r2 = (mx * mx + my * my) as f64;
            if r2 > hi2 || (k_lo >= 0.0 && r2 <= lo2) {
                return None;
            }
            Some((mx, my, self.half[periodogram::half_index(self.kmax, mx, my)]))
        })
    }

    /// The largest amplitude over k_lo < |k| ≤ k_hi (the first in the canonical order on ties).
    pub fn max_in(&self, k_lo: f64, k_hi: f64) -> PeakAmplitude {
        let mut best = PeakAmplitude { amplitude: 0.0, k: DVec2::ZERO, at_f_over_sqrt_n: 0.0 };
        if k_hi.is_nan() || k_hi < 0.0 || k_hi <= k_lo {
            return best;
        }
        for (mx, my, a) in self.shell(k_lo, k_hi) {
            if a > best.amplitude {
                best = self.peak_at(mx, my, a);
            }
        }
        best
    }

    /// Local maxima ≥ `threshold` over k_lo < |k| ≤ k_hi, largest first (see [`peaks_above`]).
    pub fn peaks_above(&self, threshold: f64, k_lo: f64, k_hi: f64) -> Vec<PeakAmplitude> {
        if k_hi.is_nan() || k_hi < 0.0 || k_hi <= k_lo {
            return Vec::new();
        }
        let mut out: Vec<PeakAmplitude> = self
            .shell(k_lo, k_hi)
            .filter(|&(mx, my, a)| {
                a >= threshold
                    && [(-1, -1), (0, -1), (1, -1), (-1, 0), (1, 0), (-1, 1), (0, 1), (1, 1)]
                        .iter()
                        .enumerate()
                        .all(|(i, (dx, dy))| match self.get(mx + dx, my + dy) {
                            // Strictly larger before the centre in scan order, ≥ after it.
                            Some(b) => {
                                if i < 4 {
                                    b < a
                                } else {
                                    b <= a
                                }
                            }
                            None => true,
                        })
            })
            .map(|(mx, my, a)| self.peak_at(mx, my, a))
            .collect();
        out.sort_by(|p, q| q.amplitude.total_cmp(&p.amplitude));
        out
    }
}

/// The mean over the realizations of |F(k)|²/(Σw)², F(k) = Σ_j w_j e^{−2πi k·x_j} with the
/// Hann taper w, at k = m/2 for m in the half square |mx|, |my| ≤ `kmax`, as a half-plane
/// array (see [`periodogram::half_index`]). Exact: only |m| ≤ `r_hi` is meaningful (NaN outside).
pub(crate) fn tapered_power_half(sets: &[&[DVec2]], kmax: usize, r_hi: f64, exact: bool) -> Vec<f64> {
    let mut mean_sq = vec![0.0; (kmax + 1) * (2 * kmax + 1)];
    let inv_r = 1.0 / sets.len() as f64;
    let mut grid = Vec::new(); // NUFFT scratch, reused by every realization
    for set in sets {
        let w: Vec<f64> = set.iter().map(|&p| hann(p)).collect();
        let wsum: f64 = w.iter().sum();
        let scale = inv_r / (wsum * wsum);
        let acc = |a: &mut f64, f: C64| *a += f.norm_sqr() * scale;
        if exact {
            let spec = periodogram::dft_half(set, Some(&w), kmax, r_hi * r_hi, 0.5);
            mean_sq.par_iter_mut().zip(spec.par_iter()).for_each(|(a, f)| acc(a, *f));
        } else {
            nufft::nufft_half_into(set, Some(&w), kmax, 0.5, &mut grid, &mut mean_sq, acc);
        }
    }
    mean_sq
}

/// Reference implementation of [`max_peak_amplitude`]: the direct sum at every grid frequency,
/// single-threaded, for tests.
pub fn max_peak_amplitude_naive(sets: &[&[DVec2]], k_lo: f64, k_hi: f64) -> PeakAmplitude {
    let n = sets.iter().map(|s| s.len()).sum::<usize>() as f64 / sets.len() as f64;
    let steps = (2.0 * k_hi).floor() as i64;
    let mut best = PeakAmplitude { amplitude: 0.0, k: DVec2::ZERO, at_f_over_sqrt_n: 0.0 };
    for iy in 0..=steps {
        for ix in -steps..=steps {
            let k = DVec2::new(ix as f64 / 2.0, iy as f64 / 2.0);
            let r = k.length();
            if r <= k_lo || r > k_hi {
                continue;
            }
            let mut acc = 0.0;
            for set in sets {
                let (mut re, mut im, mut wsum) = (0.0, 0.0, 0.0);
                for p in set.iter() {
                    let w = (std::f64::consts::PI * p.x).sin().powi(2)
                        * (std::f64::consts::PI * p.y).sin().powi(2);
                    let t = k.dot(*p);
                    let th = std::f64::consts::TAU * (t - t.floor());
                    re += w * th.cos();
                    im -= w * th.sin();
                    wsum += w;
                }
                acc += (re * re + im * im) / (wsum * wsum);
            }
            let a = (acc / sets.len() as f64).sqrt();
            if a > best.amplitude {
                best = PeakAmplitude { amplitude: a, k, at_f_over_sqrt_n: r / n.sqrt() };
            }
        }
    }
    best
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::spectrum::periodogram::periodogram;
    use crate::spectrum::periodogram::test_sets::*;

    /// A regular grid has its peaks at the reciprocal lattice (amplitude ≈ 1, each found once
    /// in the half plane, the largest equal to the maximum); white noise has none ≥ 0.1 (the
    /// control).
    #[test]
    fn peak_lists_find_lattice_peaks_and_not_noise() {
        let grid = regular(32);
        let peaks = peaks_above(&[&grid], 0.1, 3.0, 70.0);
        // The reciprocal vectors of the 32×32 grid in the half plane within |k| ≤ 70:
        // (32, 0), (64, 0), (±32, 32), (0, 32), (0, 64); then taper sidelobes (0.144) of the
        // lattice peaks just outside the disk, at its rim.
        let strong: Vec<&PeakAmplitude> = peaks.iter().filter(|p| p.amplitude > 0.9).collect();
        assert_eq!(strong.len(), 6, "{peaks:?}");
        for p in &strong {
            assert!(p.k.x.rem_euclid(32.0) == 0.0 && p.k.y.rem_euclid(32.0) == 0.0, "{p:?}");
        }
        assert!(peaks.iter().all(|p| p.amplitude > 0.9 || p.k.length() > 65.0), "{peaks:?}");
        let max = max_peak_amplitude(&[&grid], 3.0, 70.0);
        assert_eq!(peaks[0].amplitude, max.amplitude);
        let (a, b, c) = (white(16384, 1), white(16384, 2), white(16384, 3));
        assert!(peaks_above(&[&a, &b, &c], 0.1, 3.0, 3.0 * 128.0).is_empty());
        let map = AmplitudeMap::new(&[&a], 10.0, Method::Exact);
        assert_eq!(map.get(3, 4), map.get(-3, -4));
        assert_eq!(map.get(30, 0), None);
    }

    /// The magnitude of the 1D Hann taper's transform relative to DC at offset t (cycles):
    /// |∫₀¹ sin²(πx) e^{−2πitx} dx| / ½ = sinc(πt)/(1 − t²).
    fn hann_ratio(t: f64) -> f64 {
        let pt = std::f64::consts::PI * t;
        let sinc = if t == 0.0 { 1.0 } else { pt.sin() / pt };
        (sinc / (1.0 - t * t)).abs()
    }

    /// The boxcar's: |sinc(πt)|.
    fn box_ratio(t: f64) -> f64 {
        let pt = std::f64::consts::PI * t;
        if t == 0.0 { 1.0 } else { (pt.sin() / pt).abs() }
    }

    /// A square lattice of reciprocal basis g1, perp(g1) (real-space basis g1/|g1|²,
    /// perp(g1)/|g1|²), clipped to the unit square: N ≈ |g1|² points.
    fn rotated_lattice(g1: DVec2) -> Vec<DVec2> {
        let e1 = g1 / g1.length_squared();
        let e2 = e1.perp();
        let c = DVec2::new(0.5, 0.5) + 0.123 * e1 + 0.077 * e2;
        let r = (g1.length() as i64) + 2;
        let mut out = Vec::new();
        for j in -r..=r {
            for i in -r..=r {
                let p = c + i as f64 * e1 + j as f64 * e2;
                if (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y) {
                    out.push(p);
                }
            }
        }
        out
    }

    /// Predicted largest amplitude of a lattice with reciprocal basis g1, perp(g1) over
    /// k_lo < |k| ≤ k_hi on a grid of step `step`, with the per-axis window response `ratio`:
    /// the lattice sum of w·e^{−2πik·x} is (Poisson) the sum over reciprocal vectors G of the
    /// window's transform at k − G, dominated by the nearest G; the other G and the
    /// discreteness contribute ≲ 1e-5 for the Hann taper (transform decaying as 1/|t|³ per
    /// axis, neighbours ≥ 40 apart).
    fn predicted(g1: DVec2, k_lo: f64, k_hi: f64, step: f64, ratio: fn(f64) -> f64) -> f64 {
        let g2 = g1.perp();
        let mut best = 0.0f64;
        let r = (k_hi / g1.length()).ceil() as i64 + 1;
        for j in -r..=r {
            for i in -r..=r {
                let g = i as f64 * g1 + j as f64 * g2;
                if g.length() > k_hi + 2.0 || (i, j) == (0, 0) {
                    continue;
                }
                // Grid points within 2 steps of G in each axis.
                let (cx, cy) = ((g.x / step).round() as i64, (g.y / step).round() as i64);
                for dy in -2..=2 {
                    for dx in -2..=2 {
                        let k = DVec2::new((cx + dx) as f64 * step, (cy + dy) as f64 * step);
                        if k.length() <= k_lo || k.length() > k_hi {
                            continue;
                        }
                        best = best.max(ratio(k.x - g.x) * ratio(k.y - g.y));
                    }
                }
            }
        }
        best
    }

    #[test]
    fn fast_and_exact_match_naive() {
        for (n, k_lo, k_hi, reps, seed) in
            [(300, 3.0, 12.0, 2, 1), (150, 0.4, 7.3, 1, 2), (64, -1.0, 2.0, 3, 3)]
        {
            let sets: Vec<Vec<DVec2>> = (0..reps).map(|r| white(n, seed * 10 + r)).collect();
            let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
            let naive = max_peak_amplitude_naive(&refs, k_lo, k_hi);
            for (method, tol) in [
                // Exact: rounding, ≈ N·ε relative to Σw (see the periodogram test's origin).
                (Method::Exact, 1e-9),
                // Fast: NUFFT error ≈ 1e-7·√(Σw²) in F, i.e. ≲ 1e-7·1.5/√N ≪ 1e-6 in amplitude.
                (Method::Fast, 1e-6),
            ] {
                let got = max_peak_amplitude_with(&refs, k_lo, k_hi, method);
                assert!(
                    (got.amplitude - naive.amplitude).abs() < tol * naive.amplitude,
                    "{method:?}: {got:?} vs {naive:?}"
                );
                // Same frequency up to the sign of the pair ±k.
                assert!(got.k == naive.k || got.k == -naive.k, "{method:?}: {got:?} vs {naive:?}");
                assert!((got.at_f_over_sqrt_n - naive.at_f_over_sqrt_n).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn empty_shell_gives_zero() {
        let pts = white(50, 5);
        for (lo, hi) in [(3.0, 3.0), (5.0, 2.0), (0.0, 0.2)] {
            let p = max_peak_amplitude(&[&pts], lo, hi);
            assert_eq!((p.amplitude, p.k), (0.0, DVec2::ZERO));
            assert_eq!(max_peak_amplitude_naive(&[&pts], lo, hi).amplitude, 0.0);
        }
    }

    #[test]
    fn rotated_lattice_peak_found_at_its_true_height() {
        // Reciprocal basis g1 = (40.37, 8.58), g2 = perp(g1): an irrational-ish rotation
        // (12.0°), |g1| = 41.27, N ≈ |g1|² ≈ 1703. The half-integer grid lies within
        // (0.13, 0.08) of g1 (Hann response 0.985); the best integer frequency is (0.37, 0.42)
        // away (boxcar response 0.58: power under-reported 3×).
        let g1 = DVec2::new(40.37, 8.58);
        let pts = rotated_lattice(g1);
        let n = pts.len() as f64;
        assert!((n - g1.length_squared()).abs() < 0.05 * n, "N = {n}");
        // Tolerance: NUFFT error ≪ 1e-6 and the other reciprocal vectors' Hann sidelobes
        // ≲ 1e-5 (see `predicted`); 1e-3 leaves margin.
        const TOL: f64 = 1e-3;
        for (k_lo, k_hi) in [(3.0, 50.0), (3.0, 3.0 * n.sqrt())] {
            let expect = predicted(g1, k_lo, k_hi, 0.5, hann_ratio);
            for method in [Method::Exact, Method::Fast] {
                let got = max_peak_amplitude_with(&[&pts], k_lo, k_hi, method);
                assert!(
                    (got.amplitude - expect).abs() < TOL,
                    "{method:?} shell ({k_lo}, {k_hi}]: {got:?}, expected {expect}"
                );
            }
        }
        // First shell: the frequency is the grid point next to g1 or g2.
        let got = max_peak_amplitude(&[&pts], 3.0, 50.0);
        let near =
            |g: DVec2| (got.k - g).abs().max_element() <= 0.25 || (got.k + g).abs().max_element() <= 0.25;
        assert!(near(g1) || near(g1.perp()), "{got:?}");
        assert!((predicted(g1, 3.0, 50.0, 0.5, hann_ratio) - 0.985).abs() < 0.002);

        // Control: the integer-frequency periodogram reports only ≈ the boxcar response at the
        // nearest integer frequency, amplitude √(P/N) = |F|/N. Boxcar sidelobes decay as 1/|t|
        // only, so the other peaks and the clipped border add up to a few 1e-3: tolerance 0.02.
        let p = periodogram(&[&pts], 50, Method::Exact);
        let int_amp = p
            .iter()
            .filter(|&(kx, ky, _)| kx * kx + ky * ky > 9)
            .map(|(_, _, v)| (v / n).sqrt())
            .fold(0.0, f64::max);
        let expect_int = predicted(g1, 3.0, 50.0, 1.0, box_ratio);
        assert!(
            (int_amp - expect_int).abs() < 0.02,
            "integer-frequency amplitude {int_amp}, expected {expect_int}"
        );
        assert!(int_amp < 0.65 && got.amplitude > 0.95, "{int_amp} vs {}", got.amplitude);
    }

    #[test]
    fn white_noise_level_and_maximum() {
        // For uniform points E|F(k)|² = Σw² + N(N−1)|ŵ(k)|², with ŵ negligible for |k| > 3, so
        // the mean of |F|²/(Σw)² is Σw²/(Σw)² ≈ (9/64)/(1/16)/N = 2.25/N (METRICS: level
        // 1.5/√N). The half-step grid is 2× oversampled per axis: ≈ M/4 independent values,
        // each ≈ exponential, so the mean has relative std 2/√M. Tolerance 5σ.
        let n = 4096;
        let sets: Vec<Vec<DVec2>> = (0..2).map(|r| white(n, 40 + r)).collect();
        let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
        let k_hi = 3.0 * (n as f64).sqrt();
        let kmax = (2.0 * k_hi) as usize;
        let mean_sq = tapered_power_half(&refs, kmax, 2.0 * k_hi, false);
        let level: f64 = refs
            .iter()
            .map(|s| {
                let w: Vec<f64> = s.iter().map(|&p| hann(p)).collect();
                w.iter().map(|w| w * w).sum::<f64>() / w.iter().sum::<f64>().powi(2)
            })
            .sum::<f64>()
            / refs.len() as f64;
        let k = kmax as i64;
        let (mut sum, mut count) = (0.0, 0usize);
        for my in 0..=k {
            for mx in -k..=k {
                let r2 = (mx * mx + my * my) as f64 / 4.0;
                if (my > 0 || mx > 0) && r2 > 9.0 && r2 <= k_hi * k_hi {
                    sum += mean_sq[periodogram::half_index(kmax, mx, my)];
                    count += 1;
                }
            }
        }
        let mean = sum / count as f64;
        let tol = 5.0 * 2.0 / ((count * refs.len()) as f64).sqrt();
        assert!((mean / level - 1.0).abs() < tol, "mean {mean}, level {level}, tol {tol}");
        assert!((level * n as f64 - 2.25).abs() < 0.1, "level·N = {}", level * n as f64);
        // The maximum of M/4 ≈ 5e4 exponential values is ≈ ln(5e4)·mean ≈ 11×, so the
        // amplitude maximum is ≈ √11 ≈ 3.3× the level (METRICS: "≈ 4×"); window [2.5, 5].
        let max = max_peak_amplitude(&refs, 3.0, k_hi).amplitude;
        let ratio = max / level.sqrt();
        assert!((2.5..5.0).contains(&ratio), "max / level = {ratio}");
    }

    #[test]
    fn bit_identical_for_one_and_two_threads() {
        let sets: Vec<Vec<DVec2>> = (0..2).map(|r| white(3000, 70 + r)).collect();
        let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
        for method in [Method::Exact, Method::Fast] {
            let k_hi = if method == Method::Exact { 20.0 } else { 160.0 };
            let run = |t| {
                with_threads(t, || {
                    tapered_power_half(&refs, (2.0 * k_hi) as usize, 2.0 * k_hi, method == Method::Exact)
                })
            };
            assert_eq!(bits(&run(1)), bits(&run(2)), "{method:?}");
            let one = with_threads(1, || max_peak_amplitude_with(&refs, 3.0, k_hi, method));
            let two = with_threads(2, || max_peak_amplitude_with(&refs, 3.0, k_hi, method));
            assert_eq!(one.amplitude.to_bits(), two.amplitude.to_bits());
            assert_eq!(one.k, two.k);
        }
    }
}

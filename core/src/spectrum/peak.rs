//! The largest 2D peak amplitude of a point set (METRICS.md §1).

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

/// Largest peak amplitude over k_lo < |k| ≤ k_hi (integer-frequency units), naive reference.
pub fn max_peak_amplitude(sets: &[&[DVec2]], k_lo: f64, k_hi: f64) -> PeakAmplitude {
    // TEMPORARY (development): direct sum; replaced by the fast evaluation.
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

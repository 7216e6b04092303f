//! The periodogram of a point set at integer frequencies.

use crate::DVec2;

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
        self.power.iter().enumerate().filter_map(move |(i, &p)| {
            (!p.is_nan()).then(|| ((i % side) as i64 - k, (i / side) as i64 - k, p))
        })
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
    /// A fast approximation (gridding + FFT), tested against [`Method::Exact`].
    Fast,
    /// Exact when affordable, fast otherwise.
    #[default]
    Auto,
}

/// The averaged periodogram of `sets` (realizations on the unit torus) on the disk |k| ≤ kmax.
pub fn periodogram(sets: &[&[DVec2]], kmax: usize, method: Method) -> Periodogram {
    // TEMPORARY (development): the naive sum; replaced by the parallel exact DFT and the fast path.
    let _ = method;
    periodogram_naive(sets, kmax)
}

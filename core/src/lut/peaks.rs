//! Keeping a bake from crystallizing: detection and suppression of spectral peaks.
//!
//! A table is shared by every parent with the same key, and those parents repeat across the
//! window on the hexagonal lattice of their level. For some rank-range columns the tied
//! descent of a blue-noise energy finds that the lowest energy reachable *in table space* is
//! a crystal: the points of every parent settle on a common lattice commensurate with the
//! tiling, and the window's spectrum grows Bragg peaks (measured on the default tiling with
//! the position key: radial peak 20.5 at r = 9 after 200 iterations, against 3.8 for the GBN
//! optimizer's own point sets). Free points never get there, table entries do, because one
//! entry moves hundreds of points coherently.
//!
//! [`PeakGuard`] watches for that. Every few iterations it computes the periodogram of the
//! points in a square inside the window and records every local maximum above
//! [`DETECT_POWER`] as a wave vector, and measures the power of every recorded wave vector
//! over all counted points; those above [`TARGET_POWER`] are active. Each iteration it
//! measures the active ones again and, where they still exceed the target, moves the table
//! entries against the gradient of that power by a damped Polyak step (the
//! move that would bring it to the target to first order). The entries' blue-noise descent
//! is otherwise unchanged, so the result is the blue-noise table closest to the unconstrained
//! one whose spectrum has no spurious peak. Peaks too weak for the detection square whose
//! places are known, those on the tiling's own hex lattices, are [`super::lattice_guard`]'s.
//!
//! Units: points and wave vectors are in the bake's torus units (cycles per torus unit for
//! wave vectors); powers are |Σ_j exp(−2πi k·x_j)|² / n, so a point set without order has
//! power of the order of its radial spectrum (≤ 4 for blue noise), and a crystal's Bragg peak
//! has power of the order of n.

use rayon::prelude::*;

use crate::DVec2;
use crate::spectrum::{Method, periodogram};

/// Power from which a periodogram maximum is recorded as a peak. The periodogram of
/// 16 384 blue-noise points has about 10⁴ frequencies in its peak ring, each exponentially
/// distributed around the radial power (≤ 4): one exceeds 60 with probability e⁻¹⁵ ≈ 3·10⁻⁷,
/// so a recorded peak is order, not chance.
pub const DETECT_POWER: f64 = 60.0;

/// Power a recorded peak is brought down to: the top of a blue-noise radial spectrum.
pub const TARGET_POWER: f64 = 4.0;

/// Fraction of the first-order (Polyak) step taken per iteration (also the lattice guard's).
pub(super) const DAMPING: f64 = 0.5;

/// Points per partial sum of S(k) (fixed, so the sum is the same for any thread count).
const SUM_CHUNK: usize = 4096;

/// Points of the detection square, about (the periodogram's cost is in its frequencies).
const DETECT_POINTS: usize = 16_384;

/// Frequency radius of the detection periodogram, in units of √n of the square: the ring of
/// the first Bragg peaks of a hexagonal crystal at the points' density is at 1.075·√n, and
/// the next shells at √3 and 2 times that.
const DETECT_KMAX_OVER_SQRT_N: f64 = 2.2;

/// Lowest frequency of a recorded peak, in units of √n of the square: below it the square's
/// own edges leak power (the sinc around DC) that no move of the points can remove, and a
/// crystal's peaks are far above it (at 1.075·√n and beyond).
const DETECT_KMIN_OVER_SQRT_N: f64 = 0.5;

/// Recorded peaks closer than this to one another (or to the negative of one) are the same
/// peak, in frequency units of the detection square.
const SAME_PEAK: f64 = 1.5;

/// The peaks recorded so far in one column's bake.
#[derive(Clone, Debug, Default)]
pub struct PeakGuard {
    /// Wave vectors, cycles per torus unit; one of each ±k pair.
    peaks: Vec<DVec2>,
    /// Indices into `peaks` of those above [`TARGET_POWER`] at the last full check: the only
    /// ones measured (and pushed down) between checks.
    active: Vec<usize>,
}

impl PeakGuard {
    /// A guard with no recorded peak.
    pub fn new() -> PeakGuard {
        PeakGuard::default()
    }

    /// The recorded wave vectors (cycles per torus unit).
    pub fn peaks(&self) -> &[DVec2] {
        &self.peaks
    }

    /// Records the periodogram peaks above [`DETECT_POWER`] of the counted points (`mask`)
    /// inside a square around their centroid holding about `DETECT_POINTS` (16 384) of them.
    pub fn detect(&mut self, points: &[DVec2], mask: &[bool]) {
        let counted: Vec<DVec2> = points.iter().zip(mask).filter(|(_, m)| **m).map(|(p, _)| *p).collect();
        if counted.len() < 64 {
            return;
        }
        let (lo, hi) = counted
            .iter()
            .fold((DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)), |(lo, hi), p| {
                (lo.min(*p), hi.max(*p))
            });
        let centre = counted.iter().copied().sum::<DVec2>() / counted.len() as f64;
        let area = (hi - lo).x * (hi - lo).y;
        let fraction = (DETECT_POINTS as f64 / counted.len() as f64).min(1.0);
        // Inscribed in the counted region, which is about convex around its centroid.
        let half = 0.5 * (area * fraction).sqrt().min((hi - lo).min_element());
        let (a, b) = (centre - DVec2::splat(half), centre + DVec2::splat(half));
        let side = b - a;
        let square: Vec<DVec2> = counted
            .iter()
            .filter(|p| p.cmpge(a).all() && p.cmplt(b).all())
            .map(|p| (*p - a) / side)
            .collect();
        if square.len() < 64 {
            return;
        }
        let kmax = (DETECT_KMAX_OVER_SQRT_N * (square.len() as f64).sqrt()).ceil() as usize;
        let power = periodogram(&[&square], kmax, Method::Fast);
        let kmin_sq = (DETECT_KMIN_OVER_SQRT_N * DETECT_KMIN_OVER_SQRT_N) * square.len() as f64;
        for (kx, ky, p) in power.iter() {
            if p < DETECT_POWER || (ky, kx) <= (0, 0) || ((kx * kx + ky * ky) as f64) < kmin_sq {
                continue;
            }
            let is_max = (-1..=1)
                .flat_map(|dy| (-1..=1).map(move |dx| (dx, dy)))
                .filter(|&d| d != (0, 0))
                .all(|(dx, dy)| power.get(kx + dx, ky + dy).is_none_or(|q| q <= p));
            if !is_max {
                continue;
            }
            let k = DVec2::new(kx as f64, ky as f64) / side.x;
            let same =
                |q: &DVec2| (k - *q).length() * side.x < SAME_PEAK || (k + *q).length() * side.x < SAME_PEAK;
            if !self.peaks.iter().any(same) {
                self.peaks.push(k);
            }
        }
    }

    /// Adds to `moves[slot]` (torus units) the damped first-order step that brings every
    /// active peak whose power over the counted points exceeds [`TARGET_POWER`] down to it,
    /// where point `i` is moved with its table entry `slot_of(i)`. With `full`, every recorded
    /// peak is measured and the active set renewed (call it so after [`PeakGuard::detect`]);
    /// otherwise only the active ones are measured, and those that fell to the target leave
    /// the set.
    /// Returns the largest power measured before the step.
    pub fn suppress(
        &mut self,
        points: &[DVec2],
        mask: &[bool],
        slot_of: impl Fn(usize) -> usize,
        moves: &mut [DVec2],
        full: bool,
    ) -> f64 {
        let n = mask.iter().filter(|m| **m).count();
        if n == 0 {
            return 0.0;
        }
        let counted: Vec<usize> = (0..points.len()).filter(|&i| mask[i]).collect();
        if full {
            self.active = (0..self.peaks.len()).collect();
        }
        let mut gradient = vec![DVec2::ZERO; moves.len()];
        let mut worst = 0.0f64;
        let peaks = &self.peaks;
        self.active.retain(|&index| {
            let power = push_down_peak(peaks[index], points, &counted, &slot_of, &mut gradient, moves);
            worst = worst.max(power);
            power > TARGET_POWER
        });
        worst
    }
}

/// Measures the power P = |S(k)|²/n of wave vector `k` over the `counted` points and, if it
/// exceeds [`TARGET_POWER`], adds to `moves[slot]` the damped first-order step bringing it
/// down to the target (point `i` moves with entry `slot_of(i)`; `gradient` is scratch of
/// `moves`' length). Returns P.
fn push_down_peak(
    k: DVec2,
    points: &[DVec2],
    counted: &[usize],
    slot_of: &impl Fn(usize) -> usize,
    gradient: &mut [DVec2],
    moves: &mut [DVec2],
) -> f64 {
    let n = counted.len();
    let tau = std::f64::consts::TAU;
    // (sin θ_j, cos θ_j), θ_j = 2π k·x_j, in parallel; sums in a fixed order.
    let phases: Vec<(f64, f64)> = counted.par_iter().map(|&i| (tau * k.dot(points[i])).sin_cos()).collect();
    // S(k) = Σ exp(−iθ_j).
    let (re, im) = phases
        .par_chunks(SUM_CHUNK)
        .map(|c| c.iter().fold((0.0, 0.0), |(re, im), (s, c)| (re + c, im - s)))
        .collect::<Vec<_>>()
        .into_iter()
        .fold((0.0, 0.0), |(a, b), (c, d)| (a + c, b + d));
    let power = (re * re + im * im) / n as f64;
    if power <= TARGET_POWER {
        return power;
    }
    // ∂P/∂x_j = (4π/n)·k·Im(S̄·exp(−iθ_j)) with S̄·exp(−iθ) = (re − i·im)(c − i·s),
    // whose imaginary part is −re·s − im·c; summed per slot.
    gradient.fill(DVec2::ZERO);
    for (&i, &(s, c)) in counted.iter().zip(&phases) {
        gradient[slot_of(i)] += k * (2.0 * tau / n as f64 * (-re * s - im * c));
    }
    let norm: f64 = gradient.iter().map(|g| g.length_squared()).sum();
    if norm > 0.0 && norm.is_finite() {
        let eta = DAMPING * (power - TARGET_POWER) / norm;
        for (m, g) in moves.iter_mut().zip(gradient.iter()) {
            *m -= *g * eta;
        }
    }
    power
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A hexagonal crystal of about `n` points in [0.1, 0.9]², jittered by 5% of its spacing.
    fn crystal(n: usize) -> Vec<DVec2> {
        let spacing = (1.0 / n as f64).sqrt();
        let jitter = crate::baseline::white_noise(n, 11);
        crate::baseline::hexagonal_lattice(n)
            .iter()
            .zip(&jitter)
            .map(|(p, j)| DVec2::splat(0.1) + 0.8 * (*p + (*j - DVec2::splat(0.5)) * 0.05 * spacing))
            .collect()
    }

    #[test]
    fn a_crystal_is_detected_and_suppressed_white_noise_is_not_touched() {
        let points = crystal(4000);
        let mask = vec![true; points.len()];
        let mut guard = PeakGuard::new();
        guard.detect(&points, &mask);
        assert!(guard.peaks().len() >= 3, "first shell of a hexagonal crystal: {:?}", guard.peaks());
        // Free points (one slot each): repeated steps bring the worst peak down.
        let mut p = points.clone();
        let first = guard.suppress(&p, &mask, |i| i, &mut vec![DVec2::ZERO; p.len()], true);
        for t in 0..40 {
            let mut moves = vec![DVec2::ZERO; p.len()];
            guard.suppress(&p, &mask, |i| i, &mut moves, t % 10 == 0);
            for (q, m) in p.iter_mut().zip(&moves) {
                *q += *m;
            }
        }
        let last = guard.suppress(&p, &mask, |i| i, &mut vec![DVec2::ZERO; p.len()], true);
        assert!(first > 1000.0 && last < 2.0 * TARGET_POWER, "worst peak {first} → {last}");
        // Control: white noise records nothing.
        let white = crate::baseline::white_noise(4000, 3);
        let mut guard = PeakGuard::new();
        guard.detect(&white, &vec![true; white.len()]);
        assert!(guard.peaks().is_empty(), "{:?}", guard.peaks());
    }
}

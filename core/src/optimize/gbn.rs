//! Gaussian blue noise (Ahmed, Ren & Wonka 2022) on the unit torus [0, 1)².
//!
//! Minimises the Gaussian energy E = Σ_{i<j} exp(−|x_i − x_j|²/(2σ²)) (minimum-image
//! distances) by gradient steps
//!
//! x_i ← wrap(x_i + s_t · Σ_{j ≠ i} (x_i − x_j) · exp(−|x_i − x_j|²/(2σ²))),
//!
//! with σ = `sigma_factor`/√N in unit-torus units; the default is σ = 0.7/√N with s_t decaying
//! geometrically from 1.5 to 0.3 over 200 iterations (measured; see [`GbnParams::default`]).
//! The update is linear in the differences, so
//! the dimensionless step s_t reads the same in any length unit (in units where σ = 1, it is the
//! gradient step of E times σ²). The kernel is truncated at [`KERNEL_CUTOFF_SIGMAS`]·σ
//! (exp(−8) ≈ 3·10⁻⁴ of the peak) and the neighbours are found with a [`TorusGrid`], so an
//! iteration costs O(N).
//!
//! Jacobi update: every point moves from the same snapshot, each force summed in the fixed order
//! of the grid, so the result is a pure function of the input and the parameters, bit-identical
//! for any rayon thread count.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;

use super::error::{OptimizeError, check_distinct, check_finite};
use super::torus_grid::TorusGrid;
use crate::DVec2;
use crate::torus::wrap_point;

/// The Gaussian kernel is cut off at this many σ (unit: σ).
pub const KERNEL_CUTOFF_SIGMAS: f64 = 4.0;

/// Parameters of [`gbn`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GbnParams {
    /// Number of Jacobi gradient steps (0 returns the wrapped input).
    pub iterations: usize,
    /// σ·√N: the kernel width in units of 1/√N (dimensionless, > 0).
    pub sigma_factor: f64,
    /// The first step s_0 (dimensionless, ≥ 0; see the module docs).
    pub step: f64,
    /// The last step as a fraction of the first, s_{T−1} = `final_step_ratio`·s_0, with a
    /// geometric decay in between (annealing); 1 keeps the step constant. In (0, 1].
    pub final_step_ratio: f64,
}

impl Default for GbnParams {
    /// σ = 0.7/√N, s = 1.5 decaying geometrically to 0.3, 200 iterations.
    ///
    /// Origin: a sweep from white noise at N = 4096 (seed 1, one realization) and N = 1024
    /// (seeds 0–3): σ·√N = 0.7 at 200 iterations gives P_low ≈ 10⁻⁴, a radial peak ≈ 3.8 at
    /// f/√N ≈ 1.05 and δ_min ≈ 0.80 at N = 4096, close to BNOT in METRICS.md §3 (0.0012, 4.1
    /// at 1.06). Smaller σ (0.5–0.6) gives a sharper peak (4.6–5.6) but more low-frequency
    /// power (0.003–0.008); σ·√N = 0.8–0.9 flattens the peak (1.9–2.7); at 1.2 the points
    /// collapse into pairs (δ_min ≈ 0.03). The peak keeps growing slowly with more iterations
    /// (the energy's minimum is the hexagonal lattice). A constant step 0.25 (ALGORITHM.md §6;
    /// the same quantity, the update being linear in the differences) converges more slowly
    /// (N = 1024, σ·√N = 0.7, 200 iterations: P_low 3·10⁻⁴ and peak 2.9, against 10⁻⁴ and 3.2
    /// for 0.8 → 0.16); steps up to 1.5 stay stable.
    fn default() -> Self {
        Self { iterations: 200, sigma_factor: 0.7, step: 1.5, final_step_ratio: 0.2 }
    }
}

impl GbnParams {
    /// The kernel width σ = `sigma_factor`/√n for `n` points, in unit-torus units.
    pub fn sigma(&self, n: usize) -> f64 {
        self.sigma_factor / (n.max(1) as f64).sqrt()
    }

    /// The step of iteration `t` (0-based): geometric from `step` to
    /// `step · final_step_ratio` over `iterations` steps.
    pub fn step_at(&self, t: usize) -> f64 {
        if self.iterations <= 1 {
            return self.step;
        }
        self.step * self.final_step_ratio.powf(t as f64 / (self.iterations - 1) as f64)
    }

    fn validate(&self) -> Result<(), OptimizeError> {
        let bad = |name, value, expected| Err(OptimizeError::InvalidParameter { name, value, expected });
        if !(self.sigma_factor.is_finite() && self.sigma_factor > 0.0) {
            return bad("sigma_factor", self.sigma_factor, "finite and > 0");
        }
        if !(self.step.is_finite() && self.step >= 0.0) {
            return bad("step", self.step, "finite and >= 0");
        }
        if !(self.final_step_ratio > 0.0 && self.final_step_ratio <= 1.0) {
            return bad("final_step_ratio", self.final_step_ratio, "in (0, 1]");
        }
        Ok(())
    }
}

/// Runs Gaussian blue noise from `initial` (points taken modulo 1) and returns the optimised
/// points in input order, every one in [0, 1)².
///
/// Errors: a non-finite point ([`OptimizeError::NonFinitePoint`]), two points that coincide
/// on the torus ([`OptimizeError::DuplicatePoint`]: coincident points feel identical forces
/// and would never separate), or a parameter out of range
/// ([`OptimizeError::InvalidParameter`]). Fewer than 2 points are returned wrapped, unchanged.
pub fn gbn(initial: &[DVec2], params: &GbnParams) -> Result<Vec<DVec2>, OptimizeError> {
    params.validate()?;
    check_finite(initial)?;
    let n = initial.len();
    let mut points: Vec<DVec2> = initial.iter().map(|&p| wrap_point(p)).collect();
    check_distinct(&points)?;
    if n < 2 {
        return Ok(points);
    }
    let sigma = params.sigma(n);
    let mut grid = TorusGrid::new();
    let mut forces = Vec::with_capacity(n);
    for t in 0..params.iterations {
        let s = params.step_at(t);
        grid.rebuild(&points, KERNEL_CUTOFF_SIGMAS * sigma);
        gbn_forces(&grid, sigma, &mut forces);
        points.par_iter_mut().zip(forces.par_iter()).for_each(|(p, &f)| *p = wrap_point(*p + s * f));
    }
    Ok(points)
}

/// The descent direction of the Gaussian energy at every point of `grid` (which must be built
/// with a cell size of at least [`KERNEL_CUTOFF_SIGMAS`]·σ), in input order:
/// F_i = Σ_{j ≠ i, |d| ≤ 4σ} (x_i − x_j)·exp(−|x_i − x_j|²/(2σ²)), unit-torus units, σ in
/// unit-torus units. Each sum runs in the grid's fixed neighbour order: deterministic for any
/// thread count. `out` is replaced.
pub fn gbn_forces(grid: &TorusGrid, sigma: f64, out: &mut Vec<DVec2>) {
    let cutoff = KERNEL_CUTOFF_SIGMAS * sigma;
    let inv_two_sigma2 = 1.0 / (2.0 * sigma * sigma);
    (0..grid.len())
        .into_par_iter()
        .map(|i| {
            let mut force = DVec2::ZERO;
            // delta = x_j − x_i, so x_i − x_j = −delta.
            grid.for_each_neighbour(i, cutoff, |_, d| {
                force -= d * (-d.length_squared() * inv_two_sigma2).exp();
            });
            force
        })
        .collect_into_vec(out);
}

/// Gaussian blue noise from `n` white-noise points (a [`Pcg64Mcg`] seeded with `seed`, the
/// same stream as [`crate::baseline::white_noise`]); points in [0, 1)².
pub fn gbn_points(n: usize, seed: u64, params: &GbnParams) -> Result<Vec<DVec2>, OptimizeError> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    let start: Vec<DVec2> = (0..n).map(|_| DVec2::new(rng.random::<f64>(), rng.random::<f64>())).collect();
    gbn(&start, params)
}

/// The truncated Gaussian energy Σ_{i<j, |d| ≤ 4σ} exp(−|d|²/(2σ²)) of `points` on the unit
/// torus, with σ in unit-torus units (dimensionless; deterministic summation order).
pub fn gbn_energy(points: &[DVec2], sigma: f64) -> f64 {
    let cutoff = KERNEL_CUTOFF_SIGMAS * sigma;
    let inv_two_sigma2 = 1.0 / (2.0 * sigma * sigma);
    let grid = TorusGrid::build(points, cutoff);
    let per_point: Vec<f64> = (0..points.len())
        .into_par_iter()
        .map(|i| {
            let mut e = 0.0;
            grid.for_each_neighbour(i, cutoff, |_, d| e += (-d.length_squared() * inv_two_sigma2).exp());
            e
        })
        .collect();
    0.5 * per_point.iter().sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::white_noise;
    use crate::spectrum::{Method, low_frequency_power, periodogram, radial_spectrum};

    /// (P_low, radial peak, its f/√N) of the Bartlett average over `sets`, exact DFT to 5√N.
    fn scalars(sets: &[Vec<DVec2>]) -> (f64, f64, f64) {
        let refs: Vec<&[DVec2]> = sets.iter().map(|s| s.as_slice()).collect();
        let n = sets[0].len() as f64;
        let p = periodogram(&refs, (5.0 * n.sqrt()).round() as usize, Method::Exact);
        let radial = radial_spectrum(&p);
        let p_low = low_frequency_power(&radial, crate::spectrum::P_LOW_F_HI);
        let (peak, at) = crate::spectrum::radial_peak(&radial);
        (p_low, peak, at)
    }

    /// The blue-noise target of the tests. Measured at N = 1024, seeds 0–2, default parameters:
    /// P_low = 7·10⁻⁵, radial peak 3.49 at f/√N = 1.03; the zero-iteration control (white
    /// noise): P_low 0.98, peak 1.14 at 0.16. The bounds sit between GBN and the METRICS.md §3
    /// references that are *not* BNOT-like: P_low ≤ 0.01 excludes dart throwing (0.074) and
    /// jitter (0.22); a peak ≥ 2.5 excludes dart throwing (1.69) and CCVT (1.7).
    fn is_blue(p_low: f64, peak: f64, at: f64) -> bool {
        p_low <= 0.01 && peak >= 2.5 && (0.9..=1.2).contains(&at)
    }

    #[test]
    fn gbn_output_is_blue_noise() {
        let params = GbnParams::default();
        let sets: Vec<Vec<DVec2>> = (0..3).map(|s| gbn_points(1024, s, &params).unwrap()).collect();
        assert!(sets.iter().flatten().all(|p| p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0));
        let (p_low, peak, at) = scalars(&sets);
        assert!(is_blue(p_low, peak, at), "P_low {p_low}, peak {peak} at {at}");
        // Control: the zero-iteration output is the white-noise start and must fail.
        let zero = GbnParams { iterations: 0, ..params };
        let white: Vec<Vec<DVec2>> = (0..3).map(|s| gbn_points(1024, s, &zero).unwrap()).collect();
        assert_eq!(white[0], white_noise(1024, 0));
        let (p_low, peak, at) = scalars(&white);
        assert!(!is_blue(p_low, peak, at), "white noise passed: P_low {p_low}, peak {peak} at {at}");
        assert!(p_low > 0.5, "white noise P_low {p_low}");
        // Control: dart throwing (ρ = 0.75) is blue noise too, but not of this quality.
        let darts: Vec<Vec<DVec2>> =
            (0..3).map(|s| crate::baseline::dart_throwing(1024, 0.75, s).unwrap().points).collect();
        let (p_low, peak, at) = scalars(&darts);
        assert!(!is_blue(p_low, peak, at), "dart throwing passed: P_low {p_low}, peak {peak} at {at}");
    }

    #[test]
    fn energy_decreases_and_spacing_grows() {
        let params = GbnParams { iterations: 40, ..GbnParams::default() };
        let start = white_noise(2000, 9);
        let sigma = params.sigma(2000);
        let mut e_prev = gbn_energy(&start, sigma);
        let mut pts = start.clone();
        for _ in 0..3 {
            pts = gbn(&pts, &params).unwrap();
            let e = gbn_energy(&pts, sigma);
            assert!(e < e_prev, "{e} ≥ {e_prev}");
            e_prev = e;
        }
        let white = crate::spectrum::spacing(&[&start]).delta_min;
        let opt = crate::spectrum::spacing(&[&pts]).delta_min;
        assert!(opt > 0.5 && opt > 10.0 * white, "δ_min {opt} vs white {white}");
    }

    #[test]
    fn deterministic_across_thread_counts() {
        let params = GbnParams { iterations: 20, ..GbnParams::default() };
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| gbn_points(3000, 4, &params).unwrap())
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn rejects_bad_input() {
        let p = GbnParams::default();
        let nan = [DVec2::new(0.1, 0.2), DVec2::new(f64::NAN, 0.5)];
        assert!(matches!(gbn(&nan, &p), Err(OptimizeError::NonFinitePoint { index: 1, .. })));
        let bad = GbnParams { sigma_factor: 0.0, ..p };
        assert!(matches!(
            gbn(&nan[..1], &bad),
            Err(OptimizeError::InvalidParameter { name: "sigma_factor", .. })
        ));
        let bad = GbnParams { final_step_ratio: 0.0, ..p };
        assert!(gbn(&nan[..1], &bad).is_err());
        assert_eq!(gbn(&[], &p).unwrap(), Vec::<DVec2>::new());
        assert_eq!(gbn(&[DVec2::new(1.25, -0.5)], &p).unwrap(), vec![DVec2::new(0.25, 0.5)]);
        // Coincident points (here after wrapping) would never separate, so they are refused.
        let dup = [DVec2::new(0.25, 0.5), DVec2::new(0.75, 0.5), DVec2::new(-0.75, 1.5)];
        assert!(matches!(gbn(&dup, &p), Err(OptimizeError::DuplicatePoint { first: 0, second: 2, .. })));
    }
}

/// Timings and spectrum scalars for the report; run with
/// `cargo test --release -p trihex --lib optimize::gbn::benchmark -- --ignored --nocapture`.
#[cfg(test)]
mod benchmark {
    use super::*;
    use crate::spectrum::{SpectrumOptions, analyze};

    #[test]
    #[ignore]
    fn gbn_time_per_iteration_and_scalars() {
        let params = GbnParams::default();
        for n in [4096, 65536] {
            let start = crate::baseline::white_noise(n, 1);
            let it = 20;
            let t = std::time::Instant::now();
            let _ = gbn(&start, &GbnParams { iterations: it, ..params }).unwrap();
            let dt = t.elapsed().as_secs_f64() / it as f64;
            println!(
                "GBN N = {n}: {:.2} ms per iteration ({} threads)",
                dt * 1e3,
                rayon::current_num_threads()
            );
        }
        for n in [4096, 65536] {
            let sets: Vec<Vec<DVec2>> = (0..4).map(|s| gbn_points(n, s, &params).unwrap()).collect();
            for (label, refs) in [
                ("1 realization", vec![sets[0].as_slice()]),
                ("4 realizations", sets.iter().map(|s| s.as_slice()).collect()),
            ] {
                let m = analyze(&refs, &SpectrumOptions::default()).summary;
                println!(
                    "GBN N = {n}, {label}: P_low {:.5} peak {:.2} at {:.3} ν_eff {:.3} Ω {:.2} aniso {:.2}/{:.2} dB amp {:.3} at {:.2} δ_min {:.3} δ_avg {:.3}",
                    m.p_low,
                    m.peak,
                    m.peak_at,
                    m.nu_eff,
                    m.omega,
                    m.aniso_mean_db,
                    m.aniso_max_db,
                    m.max_peak_amplitude,
                    m.max_peak_at,
                    m.delta_min,
                    m.delta_avg
                );
            }
        }
    }
}

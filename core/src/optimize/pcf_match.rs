//! User-specified spectra by pair-correlation matching (Heck, Schlömer, Deussen 2013;
//! ALGORITHM.md §6).
//!
//! The target spectrum becomes a target pair correlation g_t(s) by the Hankel transform
//! (`hankel`); s is in units of the mean spacing 1/√N throughout. g of the current points is
//! estimated with hat (linear) kernels on nodes s_b = b·Δs, b = 0 … B, Δs ≈ [`BIN_WIDTH`],
//! B·Δs = c the cutoff: each ordered pair at distance s < c adds (1 − t) to node b and t to
//! node b + 1 (s = s_b + t·Δs), and node b is normalised by its white-noise expectation
//! (N − 1)·A_b, A_b = ∫ hat_b(s) 2πs ds, so white noise gives g ≈ 1.
//!
//! # Energy and force: the running integral
//! The points descend E = Σ_b C_b²·Δs, where
//!
//!   C_b = Σ_{b' ≤ b} (g_b' − g_t,b')·A_b' ≈ ∫₀^{s_b} (g − g_t) 2πu du,
//!
//! the running integral of g − g_t: the excess number of neighbours per point within s_b
//! (a smoothed, cumulative form of the difference). Moving one pair at distance s in
//! [s_b, s_{b+1}) apart changes only C_b, so ∂E/∂s ∝ −C_b: each pair is pushed apart with a
//! force C(s) (linearly interpolated between nodes) where there are too many neighbours
//! within s, and pulled together where there are too few. Measured against the pointwise
//! gradient of ∫ (g − g_t)² 2πs ds (force ∝ the slope of a Gaussian-smoothed g − g_t): at
//! N = 1024, step target at 0.7 of the bound, 200 iterations, the mean power below 0.9·ν0 was
//! 0.034 with the running integral and 0.22 with the pointwise difference, so only the former
//! is kept.
//!
//! # Update
//! Jacobi (all forces from the old positions): F_i = −Σ_j C(s_ij)·u_ij with u_ij the unit
//! minimum-image vector from i to j, then x_i += a_t·step·(F_i / rms F)/√N, where
//! a_t = 1 − t/T anneals the step linearly over the T iterations; so `step` is the RMS
//! displacement of the first iteration in mean spacings. Neighbours within the cutoff come
//! from the shared [`TorusGrid`]; the histogram is reduced over fixed chunks of points in chunk
//! order and each force is summed in the grid's fixed neighbour order, so the output is
//! bit-identical for any rayon thread count.

use rayon::prelude::*;

use super::error::{OptimizeError, check_finite};
use super::hankel::checked_target_pair_correlation;
use super::target::{Target, TargetError, interpolate};
use super::torus_grid::TorusGrid;
use crate::DVec2;
use crate::torus::wrap_point;

/// Node spacing of the g estimate, in units of the mean spacing 1/√N.
pub const BIN_WIDTH: f64 = 0.05;

/// Points per parallel work item of the histogram (fixed, so the f64 reduction order does not
/// depend on the thread count).
const CHUNK: usize = 256;

/// Sub-points per node interval of the midpoint quadrature of the node normalisations and of
/// the hat-averaged target (the integrands are smooth between nodes).
const NODE_QUADRATURE: usize = 16;

/// Parameters of [`match_spectrum`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PcfParams {
    /// Number of Jacobi iterations (0 returns the input, wrapped into [0, 1)²).
    pub iterations: usize,
    /// RMS displacement of the first iteration, in mean spacings 1/√N (annealed linearly to
    /// 0); in (0, 1].
    pub step: f64,
    /// Pair cutoff c, in mean spacings 1/√N: pairs farther apart feel no force and g is
    /// matched on [0, c). At least 4·[`BIN_WIDTH`], and c/√N ≤ 1/2.
    pub cutoff: f64,
    /// Seed of the hashed direction given to exactly coincident points (the only randomness;
    /// the result is a pure function of the input, target and parameters).
    pub seed: u64,
}

impl Default for PcfParams {
    /// 200 iterations, step 0.1, cutoff 4 mean spacings. Measured with a step at 0.7 of the
    /// bound (mean power below 0.9·ν0, 4 seeds): 0.034 at N = 1024; 0.060 at N = 4096, where
    /// 500 iterations give 0.037 (larger N needs more iterations to order the larger scales).
    /// Cutoffs 3–6 gave 0.023–0.026 at N = 1024; steps 0.05–0.3 changed little.
    fn default() -> Self {
        Self { iterations: 200, step: 0.1, cutoff: 4.0, seed: 0 }
    }
}

/// Why [`match_spectrum`] refused its input.
#[derive(Debug, thiserror::Error)]
pub enum PcfMatchError {
    /// The target has no radial spectrum or is not realizable.
    #[error(transparent)]
    Target(#[from] TargetError),
    /// The points or parameters are invalid.
    #[error(transparent)]
    Input(#[from] OptimizeError),
}

/// What [`match_spectrum_with_report`] measured.
#[derive(Clone, Debug, PartialEq)]
pub struct PcfReport {
    /// E = Σ_b (g_b − g_t,b)²·A_b (A_b = ∫ hat_b 2πs ds, in squared mean spacings) before each
    /// iteration and after the last: `iterations + 1` entries.
    pub energy: Vec<f64>,
}

/// Moves `initial` (unit-torus units, taken modulo 1) so that its pair correlation matches
/// the target's within the cutoff (module doc); returns points in [0, 1)².
pub fn match_spectrum(
    initial: &[DVec2],
    target: &Target,
    params: PcfParams,
) -> Result<Vec<DVec2>, PcfMatchError> {
    match_spectrum_with_report(initial, target, params).map(|(p, _)| p)
}

/// [`match_spectrum`] with the energy trace.
pub fn match_spectrum_with_report(
    initial: &[DVec2],
    target: &Target,
    params: PcfParams,
) -> Result<(Vec<DVec2>, PcfReport), PcfMatchError> {
    let n = initial.len();
    if n < 2 {
        return Err(OptimizeError::TooFewPoints { n, min: 2 }.into());
    }
    check_finite(initial)?;
    let sqrt_n = (n as f64).sqrt();
    let invalid = |name, value, expected| OptimizeError::InvalidParameter { name, value, expected };
    if !(params.step.is_finite() && params.step > 0.0 && params.step <= 1.0) {
        return Err(invalid("step", params.step, "in (0, 1] mean spacings").into());
    }
    if !(params.cutoff.is_finite() && params.cutoff >= 4.0 * BIN_WIDTH && params.cutoff / sqrt_n <= 0.5) {
        return Err(invalid("cutoff", params.cutoff, "≥ 0.2 mean spacings and ≤ √N/2").into());
    }
    let nodes = Nodes::new(params.cutoff, target)?;
    let mut points: Vec<DVec2> = initial.iter().map(|&p| wrap_point(p)).collect();
    let mut grid = TorusGrid::new();
    let cut_world = nodes.cutoff / sqrt_n;
    let mut energy = Vec::with_capacity(params.iterations + 1);
    for t in 0..=params.iterations {
        grid.rebuild(&points, cut_world);
        let excess = nodes.excess(&grid, sqrt_n, None, (n - 1) as f64, &mut energy);
        if t == params.iterations {
            break;
        }
        let forces: Vec<DVec2> =
            (0..n).into_par_iter().map(|i| nodes.force(&grid, i, &excess, sqrt_n, params.seed)).collect();
        let rms = (forces.iter().map(|f| f.length_squared()).sum::<f64>() / n as f64).sqrt();
        if rms == 0.0 || !rms.is_finite() {
            continue;
        }
        let anneal = 1.0 - t as f64 / params.iterations as f64;
        let scale = anneal * params.step / (rms * sqrt_n);
        points.par_iter_mut().zip(&forces).for_each(|(p, f)| *p = wrap_point(*p + scale * *f));
    }
    Ok((points, PcfReport { energy }))
}

/// The node grid of the g estimate with its normalisations and the hat-averaged target.
///
/// Invariant: `norm`, `area` and `target` have B + 1 entries, node b at s = b·`width`,
/// B·`width` = `cutoff` (mean spacings).
struct Nodes {
    width: f64,
    cutoff: f64,
    /// A_b = ∫₀^c hat_b(s) 2πs ds, in squared mean spacings.
    area: Vec<f64>,
    /// g_t averaged with the node's weight hat_b(s)·2πs.
    target: Vec<f64>,
}

impl Nodes {
    fn new(cutoff: f64, target: &Target) -> Result<Self, TargetError> {
        Self::with_g(cutoff, |s| checked_target_pair_correlation(target, s))
    }

    /// The nodes for a target pair correlation given as a function of distances (mean
    /// spacings) to values.
    fn with_g(
        cutoff: f64,
        g_of: impl FnOnce(&[f64]) -> Result<Vec<f64>, TargetError>,
    ) -> Result<Self, TargetError> {
        let b_max = (cutoff / BIN_WIDTH).round().max(4.0) as usize;
        let width = cutoff / b_max as f64;
        // Midpoints of NODE_QUADRATURE sub-intervals of every node interval.
        let h = width / NODE_QUADRATURE as f64;
        let s: Vec<f64> = (0..b_max * NODE_QUADRATURE).map(|q| (q as f64 + 0.5) * h).collect();
        let g = g_of(&s)?;
        let mut area = vec![0.0; b_max + 1];
        let mut weighted = vec![0.0; b_max + 1];
        for (&s, &g) in s.iter().zip(&g) {
            let (b, f) = ((s / width).floor() as usize, (s / width).fract());
            let w = std::f64::consts::TAU * s * h;
            for (node, hat) in [(b, 1.0 - f), (b + 1, f)] {
                area[node] += hat * w;
                weighted[node] += hat * w * g;
            }
        }
        // A realizable target can still dip slightly below 0 (quadrature, measured curves):
        // g ≥ 0 is what a point set can reach.
        let target = weighted.iter().zip(&area).map(|(w, a)| (w / a).max(0.0)).collect();
        Ok(Self { width, cutoff: b_max as f64 * width, area, target })
    }

    /// The running excess C_b = Σ_{b' ≤ b} (g_b' − g_t,b')·A_b' of the current points (the
    /// excess number of neighbours per point within s_b); pushes the energy Σ_b C_b²·Δs.
    /// `sqrt_n`: inverse mean spacing (world units). Only the points of `mask` (all if None)
    /// count as centres, and `pairs` is their white-noise neighbour count per unit A_b
    /// (N − 1 on the torus; the number of counted points in a window of unit density).
    fn excess(
        &self,
        grid: &TorusGrid,
        sqrt_n: f64,
        mask: Option<&[bool]>,
        pairs: f64,
        energy: &mut Vec<f64>,
    ) -> Vec<f64> {
        let n = grid.len();
        let nodes = self.area.len();
        let cut_world = self.cutoff / sqrt_n;
        let inv_w = sqrt_n / self.width;
        let chunks = n.div_ceil(CHUNK);
        let partial: Vec<Vec<f64>> = (0..chunks)
            .into_par_iter()
            .map(|c| {
                let mut hist = vec![0.0; nodes];
                for i in c * CHUNK..((c + 1) * CHUNK).min(n) {
                    if mask.is_some_and(|m| !m[i]) {
                        continue;
                    }
                    grid.for_each_neighbour(i, cut_world, |_, d| {
                        let x = d.length() * inv_w;
                        let b = x as usize; // x ≥ 0: truncation is floor, without a library call
                        if b + 1 < nodes {
                            let f = x - b as f64;
                            hist[b] += 1.0 - f;
                            hist[b + 1] += f;
                        }
                    });
                }
                hist
            })
            .collect();
        let mut hist = vec![0.0; nodes];
        for h in partial {
            for (a, b) in hist.iter_mut().zip(h) {
                *a += b;
            }
        }
        let mut acc = 0.0;
        let excess: Vec<f64> = hist
            .iter()
            .zip(&self.target)
            .zip(&self.area)
            .map(|((h, gt), a)| {
                acc += (h / (pairs * a) - gt) * a;
                acc
            })
            .collect();
        energy.push(excess.iter().map(|c| c * c * self.width).sum());
        excess
    }

    /// F_i = Σ_j φ′(s_ij)·u_ij (module doc), in g per mean spacing.
    fn force(&self, grid: &TorusGrid, i: usize, excess: &[f64], sqrt_n: f64, seed: u64) -> DVec2 {
        let cut_world = self.cutoff / sqrt_n;
        let inv_w = sqrt_n / self.width;
        let mut f = DVec2::ZERO;
        grid.for_each_neighbour(i, cut_world, |j, d| {
            let len = d.length();
            let x = len * inv_w;
            let b = x as usize; // x ≥ 0: truncation is floor, without a library call
            if b + 1 >= excess.len() {
                return;
            }
            let t = x - b as f64;
            let push = excess[b] + t * (excess[b + 1] - excess[b]);
            let u = if len > 0.0 { d / len } else { coincident_direction(seed, i, j) };
            f -= push * u;
        });
        f
    }
}

/// Pair-correlation forces for points that are not a whole torus: a window of a larger
/// pattern, where only interior points count in the g estimate (the offset-table bake).
pub struct PairForces {
    nodes: Nodes,
}

impl PairForces {
    /// The forces towards `target` with pairs cut off at `cutoff` mean spacings (as
    /// [`PcfParams::cutoff`], ≥ 4·[`BIN_WIDTH`]). Errors: an unrealizable target or a bad cutoff.
    pub fn new(target: &Target, cutoff: f64) -> Result<Self, PcfMatchError> {
        check_window_cutoff(cutoff)?;
        Ok(PairForces { nodes: Nodes::new(cutoff, target)? })
    }

    /// The forces towards a measured pair correlation (`g` at distances `s` in mean spacings,
    /// increasing; linearly interpolated, 1 past the last), e.g. that of another optimizer's
    /// output: matching it reproduces that optimizer's short-range order without its
    /// long-range tendencies. Errors: a bad cutoff, or `s`/`g` empty, unequal, unsorted or
    /// not finite.
    pub fn from_pair_correlation(s: &[f64], g: &[f64], cutoff: f64) -> Result<Self, PcfMatchError> {
        let invalid = |value| OptimizeError::InvalidParameter {
            name: "pair correlation",
            value,
            expected: "finite, increasing distances",
        };
        if s.is_empty() || s.len() != g.len() {
            return Err(invalid(s.len() as f64).into());
        }
        if s.iter().chain(g).any(|v| !v.is_finite()) || s.windows(2).any(|w| w[1] <= w[0]) {
            return Err(invalid(f64::NAN).into());
        }
        check_window_cutoff(cutoff)?;
        let nodes = Nodes::with_g(cutoff, |at| Ok(at.iter().map(|&x| interpolate(s, g, x, 1.0)).collect()))?;
        Ok(PairForces { nodes })
    }

    /// The pair cutoff in mean spacings (rounded to whole nodes).
    pub fn cutoff(&self) -> f64 {
        self.nodes.cutoff
    }

    /// The force on every point of `grid` (built with a cell size ≥ cutoff·`spacing`), for
    /// points of mean spacing `spacing` (world units); g is estimated around the points of
    /// `mask` only. Forces are in g per mean spacing (direction of descent; scale freely).
    /// Deterministic for any thread count. Returns the energy Σ_b C_b²·Δs.
    pub fn forces(
        &self,
        grid: &TorusGrid,
        spacing: f64,
        mask: &[bool],
        seed: u64,
        out: &mut Vec<DVec2>,
    ) -> f64 {
        let inv = 1.0 / spacing;
        let counted = mask.iter().filter(|&&b| b).count() as f64;
        let mut energy = Vec::with_capacity(1);
        let excess = self.nodes.excess(grid, inv, Some(mask), counted.max(1.0), &mut energy);
        (0..grid.len())
            .into_par_iter()
            .map(|i| self.nodes.force(grid, i, &excess, inv, seed))
            .collect_into_vec(out);
        energy[0]
    }
}

/// A window's pair cutoff must be finite and in [4·[`BIN_WIDTH`], 64] mean spacings.
fn check_window_cutoff(cutoff: f64) -> Result<(), OptimizeError> {
    if cutoff.is_finite() && (4.0 * BIN_WIDTH..=64.0).contains(&cutoff) {
        Ok(())
    } else {
        Err(OptimizeError::InvalidParameter {
            name: "cutoff",
            value: cutoff,
            expected: "in [0.2, 64] mean spacings",
        })
    }
}

/// A unit vector for the exactly coincident pair (i, j), hashed from the seed and the pair,
/// antisymmetric (the direction for (j, i) is the opposite one).
fn coincident_direction(seed: u64, i: usize, j: usize) -> DVec2 {
    let (a, b) = (i.min(j) as u64, i.max(j) as u64);
    let h = crate::seed::splitmix64(seed ^ crate::seed::splitmix64(a.wrapping_mul(0x1_0000_0001) ^ b));
    let angle = (h >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
    let u = DVec2::new(angle.cos(), angle.sin());
    if i < j { u } else { -u }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::white_noise;
    use crate::optimize::target::step_bound;
    use crate::spectrum::{Method, periodogram, radial_spectrum};

    /// Mean radial power below `lo`·ν0 and above `hi`·ν0 (up to 3√N) of `sets`.
    fn band_powers(sets: &[Vec<DVec2>], nu0: f64, lo: f64, hi: f64) -> (f64, f64) {
        let n = sets[0].len();
        let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
        let kmax = 3 * (n as f64).sqrt() as usize;
        let rad = radial_spectrum(&periodogram(&views, kmax, Method::Auto));
        let mean = |keep: &dyn Fn(f64) -> bool| {
            let v: Vec<f64> = rad
                .f_over_sqrt_n
                .iter()
                .zip(&rad.power)
                .filter(|(f, _)| keep(**f))
                .map(|(_, p)| *p)
                .collect();
            v.iter().sum::<f64>() / v.len() as f64
        };
        (mean(&|f| f < lo * nu0), mean(&|f| f > hi * nu0))
    }

    fn with_threads<T: Send>(threads: usize, f: impl FnOnce() -> T + Send) -> T {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool").install(f)
    }

    /// Two sets of `n` points matched to `target` from white noise of seeds `seed`, `seed` + 1.
    fn two_matched_sets(n: usize, seed: u64, target: &Target, params: PcfParams) -> Vec<Vec<DVec2>> {
        (0..2).map(|r| match_spectrum(&white_noise(n, seed + r), target, params).unwrap()).collect()
    }

    #[test]
    fn step_target_is_reached_and_white_noise_fails() {
        let n = 1024;
        let nu0 = 0.7 * step_bound();
        let target = Target::step(nu0).unwrap();
        let params = PcfParams::default();
        let run = |iterations| two_matched_sets(n, 70, &target, PcfParams { iterations, ..params });
        let (low, high) = band_powers(&run(params.iterations), nu0, 0.9, 1.3);
        eprintln!("step ν0 = {nu0:.4}: P below 0.9ν0 = {low:.4}, above 1.3ν0 = {high:.4}");
        assert!(low <= STEP_LOW_MAX && (high - 1.0).abs() <= STEP_HIGH_TOL, "low {low}, high {high}");
        // Control: zero iterations is white noise and fails the low-band check.
        let (low0, _) = band_powers(&run(0), nu0, 0.9, 1.3);
        assert!(low0 > STEP_LOW_MAX, "white noise low band {low0}");
    }

    #[test]
    fn peak_target_shows_its_peak_and_white_noise_does_not() {
        // peak:0.45,2,0.1. Measured (N = 1024, 4 seeds, default parameters): power 0.023 below
        // 0.9ν0, annuli 0.47/0.53/0.59 at 1.02/2.10/1.40 against the target's 1.98/1.72/1.36.
        let n = 1024;
        let target = Target::peak(0.45, 2.0, 0.1).unwrap();
        let params = PcfParams::default();
        let run = |iterations| two_matched_sets(n, 80, &target, PcfParams { iterations, ..params });
        let peak_of = |sets: &[Vec<DVec2>]| {
            let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
            let rad = radial_spectrum(&periodogram(&views, 64, Method::Auto));
            let (low, _) = band_powers(sets, 0.45, 0.9, 1.3);
            let peak = rad
                .f_over_sqrt_n
                .iter()
                .zip(&rad.power)
                .filter(|(f, _)| (0.45..0.75).contains(*f))
                .map(|(_, p)| *p)
                .fold(0.0, f64::max);
            (low, peak)
        };
        let (low, peak) = peak_of(&run(params.iterations));
        eprintln!("peak target: P below 0.9ν0 = {low:.4}, peak {peak:.3}");
        assert!(low <= STEP_LOW_MAX && peak >= PEAK_MIN, "low {low}, peak {peak}");
        let (_, peak0) = peak_of(&run(0));
        assert!(peak0 < PEAK_MIN, "white noise peak {peak0}");
    }

    /// Smallest radial peak accepted for the peak:0.45,2,0.1 target (white noise, 2
    /// realizations, ≈ 380 frequencies per annulus: ≈ 1 ± 0.07).
    const PEAK_MIN: f64 = 1.5;

    /// Largest mean power below 0.9ν0 accepted (the bound). Measured at N = 1024,
    /// seeds 70–71, default parameters: 0.037 (white noise, the control: ≈ 1; dart throwing
    /// ρ = 0.75 has P_low 0.074, METRICS.md §3).
    const STEP_LOW_MAX: f64 = 0.1;
    /// Accepted |mean power − 1| above 1.3ν0 (up to 3√N; the bound). Measured: 1.0007.
    const STEP_HIGH_TOL: f64 = 0.3;

    /// Measurement harness: `PCF_N`, `PCF_ITERS`, `PCF_STEP`, `PCF_CUT`, `PCF_NU` (fraction of
    /// the step bound) from the environment; prints the band powers and the time per iteration.
    #[test]
    #[ignore = "measurement harness"]
    fn measure_step_target() {
        let env = |k: &str, d: f64| std::env::var(k).ok().and_then(|v| v.parse().ok()).unwrap_or(d);
        let n = env("PCF_N", 1024.0) as usize;
        let nu0 = env("PCF_NU", 0.7) * step_bound();
        let d = PcfParams::default();
        let params = PcfParams {
            iterations: env("PCF_ITERS", d.iterations as f64) as usize,
            step: env("PCF_STEP", d.step),
            cutoff: env("PCF_CUT", d.cutoff),
            seed: 0,
        };
        let target = match std::env::var("PCF_TARGET") {
            Ok(text) => Target::parse(&text).unwrap(),
            Err(_) => Target::step(nu0).unwrap(),
        };
        let nu0 = match target {
            Target::Step { nu0 } | Target::Peak { nu0, .. } => nu0,
            _ => nu0,
        };
        let t0 = std::time::Instant::now();
        let sets: Vec<Vec<DVec2>> =
            (0..4).map(|r| match_spectrum(&white_noise(n, 70 + r), &target, params).unwrap()).collect();
        let per_iter = t0.elapsed().as_secs_f64() / (4 * params.iterations.max(1)) as f64;
        let (low, high) = band_powers(&sets, nu0, 0.9, 1.3);
        if std::env::var("PCF_CURVE").is_ok() {
            let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
            let rad = radial_spectrum(&periodogram(&views, 2 * (n as f64).sqrt() as usize, Method::Auto));
            for (f, p) in rad.f_over_sqrt_n.iter().zip(&rad.power) {
                eprintln!("{f:.3} {p:.3} {:.3}", target.power(*f).unwrap_or(f64::NAN));
            }
        }
        eprintln!(
            "N {n} {params:?} ν0 {nu0:.4}: low {low:.4} high {high:.4}, {:.2} ms/iteration",
            per_iter * 1e3
        );
    }

    #[test]
    fn deterministic_for_any_thread_count() {
        let pts = white_noise(600, 5);
        let target = Target::step(0.5).unwrap();
        let params = PcfParams { iterations: 5, ..PcfParams::default() };
        let a = with_threads(1, || match_spectrum(&pts, &target, params).unwrap());
        let b = with_threads(2, || match_spectrum(&pts, &target, params).unwrap());
        let c = with_threads(3, || match_spectrum(&pts, &target, params).unwrap());
        let bits = |v: &[DVec2]| v.iter().flat_map(|p| [p.x.to_bits(), p.y.to_bits()]).collect::<Vec<_>>();
        assert_eq!(bits(&a), bits(&b));
        assert_eq!(bits(&a), bits(&c));
        assert!(a.iter().all(|p| (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y)));
        assert_ne!(bits(&a), bits(&pts), "the points moved");
    }

    #[test]
    fn energy_decreases() {
        let pts = white_noise(1024, 11);
        let target = Target::step(0.45).unwrap();
        let (_, report) =
            match_spectrum_with_report(&pts, &target, PcfParams { iterations: 60, ..PcfParams::default() })
                .unwrap();
        let (first, last) = (report.energy[0], *report.energy.last().unwrap());
        assert_eq!(report.energy.len(), 61);
        assert!(last < 0.2 * first, "energy {first} → {last}");
    }

    #[test]
    fn measured_pair_correlations_must_be_finite_and_increasing() {
        let s = [0.5, 1.0, 1.5];
        let g = [0.0, 1.2, 1.0];
        assert!(PairForces::from_pair_correlation(&s, &g, 4.0).is_ok());
        assert!(PairForces::from_pair_correlation(&[], &[], 4.0).is_err());
        assert!(PairForces::from_pair_correlation(&s, &g[..2], 4.0).is_err());
        assert!(PairForces::from_pair_correlation(&[0.5, 0.5, 1.0], &g, 4.0).is_err());
        assert!(PairForces::from_pair_correlation(&s, &[0.0, f64::NAN, 1.0], 4.0).is_err());
        assert!(PairForces::from_pair_correlation(&s, &g, 0.0).is_err());
        assert!(PairForces::from_pair_correlation(&s, &g, f64::INFINITY).is_err());
    }

    #[test]
    fn refuses_bad_input() {
        let pts = white_noise(100, 1);
        let t = Target::step(0.4).unwrap();
        let p = PcfParams::default();
        assert!(matches!(
            match_spectrum(&pts, &Target::Gbn, p),
            Err(PcfMatchError::Target(TargetError::NoSpectrum(_)))
        ));
        for bad in
            [PcfParams { step: 0.0, ..p }, PcfParams { cutoff: 0.1, ..p }, PcfParams { cutoff: 6.0, ..p }]
        {
            let e = match_spectrum(&pts, &t, bad).unwrap_err();
            assert!(matches!(e, PcfMatchError::Input(OptimizeError::InvalidParameter { .. })), "{e:?}");
        }
        assert!(matches!(
            match_spectrum(&pts[..1], &t, p),
            Err(PcfMatchError::Input(OptimizeError::TooFewPoints { n: 1, min: 2 }))
        ));
        let mut nan = pts.clone();
        nan[3].x = f64::NAN;
        assert!(matches!(
            match_spectrum(&nan, &t, p),
            Err(PcfMatchError::Input(OptimizeError::NonFinitePoint { index: 3, .. }))
        ));
        let out = match_spectrum(&pts, &t, PcfParams { iterations: 0, ..p }).unwrap();
        assert_eq!(out, pts.iter().map(|&q| wrap_point(q)).collect::<Vec<_>>());
    }

    #[test]
    fn coincident_directions_are_opposite_unit_vectors() {
        let (u, v) = (coincident_direction(9, 3, 8), coincident_direction(9, 8, 3));
        assert!((u.length() - 1.0).abs() < 1e-12 && (u + v).length() < 1e-12);
    }
}

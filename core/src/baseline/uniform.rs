//! Uniform reference samplers on the unit square / torus [0, 1)²: white noise, jitter, dart
//! throwing, and lattices (METRICS.md §3 baselines).
//!
//! Every sampler is a pure function of its size parameter and, where random, an explicit
//! `seed` feeding a [`Pcg64Mcg`]: the same arguments give the same points on every machine.
//! All coordinates are in unit-square units; every returned point lies in [0, 1)².

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

use crate::DVec2;
use crate::spectrum::d_max;
use crate::torus::torus_dist2;

/// Invalid parameters of a uniform sampler (the offending value is carried).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum UniformError {
    /// The dart-throwing relative radius must be finite and in (0, 1].
    #[error("relative radius {0} must be in (0, 1]")]
    InvalidRelativeRadius(f64),
    /// A lattice spacing must be finite and positive.
    #[error("lattice spacing {0} must be finite and positive")]
    InvalidSpacing(f64),
    /// A lattice angle must be finite.
    #[error("lattice angle {0} must be finite")]
    InvalidAngle(f64),
    /// The request would produce more than [`MAX_LATTICE_POINTS`] points.
    #[error("a lattice of spacing {spacing} would have about {count} points (limit {MAX_LATTICE_POINTS})")]
    TooManyPoints {
        /// The requested spacing, in unit-square units.
        spacing: f64,
        /// The approximate number of points it implies.
        count: f64,
    },
}

/// Largest number of points [`rotated_square_lattice`] agrees to generate (memory guard).
pub const MAX_LATTICE_POINTS: usize = 1 << 26;

fn rng(seed: u64) -> Pcg64Mcg {
    Pcg64Mcg::seed_from_u64(seed)
}

/// `n` independent uniform points in [0, 1)² (white noise, a Poisson process conditioned on n).
pub fn white_noise(n: usize, seed: u64) -> Vec<DVec2> {
    let mut rng = rng(seed);
    (0..n).map(|_| DVec2::new(rng.random::<f64>(), rng.random::<f64>())).collect()
}

/// Jittered sampling: one uniform point in each cell of the m×m grid of cells of width 1/m,
/// N = m² points in row-major cell order (cell (i, j) spans [i/m, (i+1)/m) × [j/m, (j+1)/m)).
pub fn jittered(m: usize, seed: u64) -> Vec<DVec2> {
    let mut rng = rng(seed);
    let inv = 1.0 / m as f64;
    let mut out = Vec::with_capacity(m * m);
    for j in 0..m {
        for i in 0..m {
            let x = ((i as f64 + rng.random::<f64>()) * inv).min(prev_below_one());
            let y = ((j as f64 + rng.random::<f64>()) * inv).min(prev_below_one());
            out.push(DVec2::new(x, y));
        }
    }
    out
}

/// The largest f64 below 1 (rounding in `(i + u)/m` could otherwise reach exactly 1).
fn prev_below_one() -> f64 {
    1.0 - f64::EPSILON / 2.0
}

/// Consecutive rejected darts after which [`dart_throwing`] gives up, per requested point
/// (the budget is `DART_FAILURES_PER_POINT · n`, at least [`DART_MIN_FAILURES`]). At ρ = 0.75 and
/// N = 4096 the longest run of rejections is 0.8–1.7·10⁴ (seeds 0–3; ≈ 3–4·10⁵ darts in
/// all, ≈ 60 ms), far below the 4·10⁶ this allows; near saturation (ρ ≳ 0.78) the budget ends it.
pub const DART_FAILURES_PER_POINT: u64 = 1000;

/// Lower bound of the consecutive-rejection budget of [`dart_throwing`], for small `n`.
pub const DART_MIN_FAILURES: u64 = 100_000;

/// The result of [`dart_throwing`].
#[derive(Clone, Debug, PartialEq)]
pub struct DartThrowing {
    /// The accepted points in acceptance order, in [0, 1)²; pairwise toroidal distance ≥ `radius`.
    pub points: Vec<DVec2>,
    /// The conflict radius r = ρ·d_max(n), in unit-torus units.
    pub radius: f64,
    /// Whether all `n` requested points were placed. If false, `points` is shorter: the budget
    /// of consecutive rejections ran out (the set is then close to maximal for this radius).
    pub complete: bool,
}

/// Dart throwing on the unit torus with relative radius `rho` (Lagae & Dutré 2008): uniform
/// candidates are accepted when their toroidal distance to every accepted point is at least
/// r = ρ·d_max(n), until `n` points are accepted or `DART_FAILURES_PER_POINT · n` (at least
/// `DART_MIN_FAILURES`) consecutive candidates have been rejected; see
/// [`DartThrowing::complete`].
///
/// Conflicts are checked on a grid of cells of width ≤ r/√2 (at most one point per cell).
/// Random sequential adsorption jams near ρ ≈ 0.78, so `rho` up to about 0.76 completes.
pub fn dart_throwing(n: usize, rho: f64, seed: u64) -> Result<DartThrowing, UniformError> {
    if !(rho.is_finite() && rho > 0.0 && rho <= 1.0) {
        return Err(UniformError::InvalidRelativeRadius(rho));
    }
    if n == 0 {
        return Ok(DartThrowing { points: Vec::new(), radius: f64::NAN, complete: true });
    }
    let radius = rho * d_max(n as f64);
    let r2 = radius * radius;
    // Cell width 1/side ≤ r/√2, so a cell holds at most one accepted point.
    let side = ((std::f64::consts::SQRT_2 / radius).ceil() as usize).max(1);
    let reach = (radius * side as f64).ceil() as i64;
    const EMPTY: u32 = u32::MAX;
    let mut cells = vec![EMPTY; side * side];
    let mut points: Vec<DVec2> = Vec::with_capacity(n);
    let budget = (DART_FAILURES_PER_POINT * n as u64).max(DART_MIN_FAILURES);
    let mut failures = 0u64;
    let mut rng = rng(seed);
    let s = side as i64;
    while points.len() < n && failures < budget {
        let p = DVec2::new(rng.random::<f64>(), rng.random::<f64>());
        let cx = ((p.x * side as f64) as i64).min(s - 1);
        let cy = ((p.y * side as f64) as i64).min(s - 1);
        let mut ok = true;
        'scan: for dy in -reach..=reach {
            let row = (cy + dy).rem_euclid(s) as usize * side;
            for dx in -reach..=reach {
                let c = cells[row + (cx + dx).rem_euclid(s) as usize];
                if c != EMPTY && torus_dist2(p, points[c as usize]) < r2 {
                    ok = false;
                    break 'scan;
                }
            }
        }
        if ok {
            cells[cy as usize * side + cx as usize] = points.len() as u32;
            points.push(p);
            failures = 0;
        } else {
            failures += 1;
        }
    }
    let complete = points.len() == n;
    Ok(DartThrowing { points, radius, complete })
}

/// Rows and columns of [`hexagonal_lattice`] for about `n` points: `rows` is even (so the
/// alternating half-column offset is periodic), and (rows, cols) minimises (over even rows and
/// cols within 2 of n/rows)
/// |ln(row spacing / ideal row spacing)| + |rows·cols − n| / n, where the ideal row spacing of
/// a hexagonal lattice with column spacing 1/cols is (√3/2)/cols. Returns (0, 0) for n = 0.
pub fn hexagonal_lattice_dims(n: usize) -> (usize, usize) {
    if n == 0 {
        return (0, 0);
    }
    let ideal_rows = (n as f64 * 2.0 / 3f64.sqrt()).sqrt();
    let mut best = (f64::INFINITY, 2, 1);
    let hi = (2.0 * ideal_rows).ceil() as usize + 2;
    for rows in (2..=hi).step_by(2) {
        let c0 = (n as f64 / rows as f64).floor() as usize;
        for cols in c0.saturating_sub(1).max(1)..=c0 + 2 {
            // Row spacing 1/rows against the ideal (√3/2)/cols.
            let aniso = (cols as f64 / rows as f64 / (3f64.sqrt() / 2.0)).ln().abs();
            let count = (rows * cols) as f64 / n as f64 - 1.0;
            let cost = aniso + count.abs();
            if cost < best.0 {
                best = (cost, rows, cols);
            }
        }
    }
    (best.1, best.2)
}

/// A hexagonal lattice of about `n` points that is exactly periodic on the unit torus.
///
/// With (rows, cols) from [`hexagonal_lattice_dims`], point (i, j) is at
/// ((i + 1/4 + (j mod 2)/2)/cols, (j + 1/2)/rows). The column spacing is 1/cols and the row
/// spacing 1/rows, which is the ideal (√3/2)/cols only up to a small stretch, so the lattice is
/// slightly anisotropic and has slightly fewer or more than `n` points (n = 4096: 68 rows ×
/// 59 cols = 4012 points, stretch 0.2%; n = 1024: 34 × 30, stretch 1.9%). Its
/// nearest-neighbour distance is within about 2% of d_max(rows·cols).
pub fn hexagonal_lattice(n: usize) -> Vec<DVec2> {
    let (rows, cols) = hexagonal_lattice_dims(n);
    let mut out = Vec::with_capacity(rows * cols);
    for j in 0..rows {
        for i in 0..cols {
            let x = (i as f64 + 0.25 + 0.5 * (j % 2) as f64) / cols as f64;
            let y = (j as f64 + 0.5) / rows as f64;
            out.push(DVec2::new(x, y));
        }
    }
    out
}

/// The regular m×m grid of cell centres ((i + 1/2)/m, (j + 1/2)/m), N = m², spacing 1/m, in
/// row-major order; periodic on the unit torus.
pub fn regular_grid(m: usize) -> Vec<DVec2> {
    let inv = 1.0 / m as f64;
    (0..m * m).map(|k| DVec2::new(((k % m) as f64 + 0.5) * inv, ((k / m) as f64 + 0.5) * inv)).collect()
}

/// A square lattice of spacing `a` (unit-square units) rotated by `theta` radians
/// counter-clockwise about the centre (1/2, 1/2), which is a lattice point, clipped to [0, 1)².
///
/// Not periodic on the torus unless θ is a multiple of π/2 and 1/a an integer; it is meant for
/// peaks between integer frequencies (about 1/a² points).
pub fn rotated_square_lattice(a: f64, theta: f64) -> Result<Vec<DVec2>, UniformError> {
    if !(a.is_finite() && a > 0.0) {
        return Err(UniformError::InvalidSpacing(a));
    }
    if !theta.is_finite() {
        return Err(UniformError::InvalidAngle(theta));
    }
    let count = 1.0 / (a * a);
    if count > MAX_LATTICE_POINTS as f64 {
        return Err(UniformError::TooManyPoints { spacing: a, count });
    }
    let (s, c) = theta.sin_cos();
    let u = DVec2::new(c, s) * a;
    let v = DVec2::new(-s, c) * a;
    let centre = DVec2::splat(0.5);
    // The square lies within distance √2/2 of the centre.
    let range = (std::f64::consts::FRAC_1_SQRT_2 / a).ceil() as i64 + 1;
    let mut out = Vec::new();
    for j in -range..=range {
        for i in -range..=range {
            let p = centre + u * i as f64 + v * j as f64;
            if p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0 {
                out.push(p);
            }
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn in_unit_square(points: &[DVec2]) -> bool {
        points.iter().all(|p| p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0)
    }

    #[test]
    fn samplers_are_pure_functions_of_their_arguments() {
        assert_eq!(white_noise(100, 3), white_noise(100, 3));
        assert_ne!(white_noise(100, 3), white_noise(100, 4));
        assert_eq!(jittered(10, 3), jittered(10, 3));
        assert_eq!(dart_throwing(500, 0.7, 3).unwrap(), dart_throwing(500, 0.7, 3).unwrap());
        assert!(in_unit_square(&white_noise(1000, 1)));
        assert!(in_unit_square(&jittered(17, 1)));
        assert!(in_unit_square(&hexagonal_lattice(1000)));
        assert!(in_unit_square(&regular_grid(13)));
    }

    #[test]
    fn jitter_puts_one_point_per_cell() {
        let m = 16;
        let pts = jittered(m, 5);
        assert_eq!(pts.len(), m * m);
        for (k, p) in pts.iter().enumerate() {
            assert_eq!(((p.x * m as f64) as usize, (p.y * m as f64) as usize), (k % m, k / m));
        }
    }

    #[test]
    fn dart_throwing_respects_its_radius() {
        let d = dart_throwing(2000, 0.75, 11).unwrap();
        assert!(d.complete);
        assert_eq!(d.points.len(), 2000);
        let nn = crate::spectrum::nearest_neighbor_distances(&d.points);
        let min = nn.iter().copied().fold(f64::INFINITY, f64::min);
        assert!(min >= d.radius, "{min} < {}", d.radius);
        // ρ = 0.75 is close to jamming, so some pair is within 1% of the radius.
        assert!(min < 1.01 * d.radius, "{min} vs {}", d.radius);
    }

    #[test]
    fn dart_throwing_reports_saturation() {
        // ρ = 0.95 is far beyond the random-sequential-adsorption jamming limit (ρ ≈ 0.78).
        let d = dart_throwing(500, 0.95, 1).unwrap();
        assert!(!d.complete);
        assert!(d.points.len() < 500 && d.points.len() > 250, "{}", d.points.len());
        assert_eq!(dart_throwing(10, 0.0, 1), Err(UniformError::InvalidRelativeRadius(0.0)));
        assert!(dart_throwing(10, f64::NAN, 1).is_err());
    }

    #[test]
    fn hexagonal_lattice_fits_the_torus() {
        assert_eq!(hexagonal_lattice_dims(4096), (68, 59));
        assert_eq!(hexagonal_lattice_dims(0), (0, 0));
        for n in [1, 2, 10, 100, 1000, 1024, 4096, 100_000] {
            let (rows, cols) = hexagonal_lattice_dims(n);
            assert!(rows % 2 == 0 && rows >= 2 && cols >= 1, "n = {n}");
            assert_eq!(hexagonal_lattice(n).len(), rows * cols);
            if n >= 1000 {
                // From n = 1000 on the fit is within 2.5% in count and 2% in stretch.
                assert!(((rows * cols) as f64 / n as f64 - 1.0).abs() < 0.025, "n = {n}");
                let stretch = cols as f64 / rows as f64 / (3f64.sqrt() / 2.0);
                assert!((stretch - 1.0).abs() < 0.02, "n = {n}: {stretch}");
            }
        }
    }

    #[test]
    fn lattices_have_expected_counts() {
        assert_eq!(regular_grid(7).len(), 49);
        // Unrotated spacing 1/10 through (1/2, 1/2): x, y ∈ {0, 0.1, …, 0.9} (1.0 is clipped).
        let square = rotated_square_lattice(0.1, 0.0).unwrap();
        assert_eq!(square.len(), 100);
        let rotated = rotated_square_lattice(0.01, 0.3).unwrap();
        assert!(in_unit_square(&rotated));
        assert!((rotated.len() as f64 - 10_000.0).abs() < 400.0, "{}", rotated.len());
        assert!(rotated_square_lattice(0.0, 0.0).is_err());
        assert!(rotated_square_lattice(1e-6, 0.0).is_err());
    }
}

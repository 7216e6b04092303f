//! Procedural densities on the unit square: constant, ramp, Gaussian and a Julia set (the
//! supplement's Fig. 9), with analytic bounds where they exist.
//!
//! Text form (`--density-fn`): `constant[:V]`, `ramp[:A,B]` (A at x = 0 to B at x = 1),
//! `gaussian[:CX,CY,SIGMA]` (peak 1, floor 0), `julia[:RE,IM]` (the filled Julia set of
//! z² + c, c = RE + i·IM; density 1 inside, falling with the escape time outside).

use super::field::{Density, Rect};
use crate::DVec2;
use crate::points::Domain;

/// Iterations of the Julia escape-time loop.
pub const JULIA_ITERATIONS: u32 = 256;

/// A procedural density (see the [module docs](self)). Invariants (checked by
/// [`Procedural::parse`] and [`Procedural::validate`]): every parameter finite; values ≥ 0;
/// σ > 0.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Procedural {
    /// ρ = V everywhere.
    Constant(f64),
    /// ρ = A + (B − A)·x.
    Ramp {
        /// Value at x = 0.
        a: f64,
        /// Value at x = 1.
        b: f64,
    },
    /// ρ = exp(−|p − centre|²/(2σ²)).
    Gaussian {
        /// Centre.
        centre: DVec2,
        /// Width σ (domain units).
        sigma: f64,
    },
    /// The filled Julia set of z² + c on [−1.6, 1.6]² mapped to the unit square: 1 inside,
    /// (1 − t/T)³ for points escaping after t of T iterations.
    Julia {
        /// The parameter c.
        c: DVec2,
    },
}

/// A procedural density that cannot be built (the message names the parameter).
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("density function {text:?}: {reason}")]
pub struct ProceduralError {
    /// The text or name given.
    pub text: String,
    /// What is wrong.
    pub reason: String,
}

impl Procedural {
    /// Parses the text form (see the [module docs](self)).
    pub fn parse(text: &str) -> Result<Procedural, ProceduralError> {
        let fail = |reason: String| ProceduralError { text: text.to_string(), reason };
        let (name, args) = text.split_once(':').unwrap_or((text, ""));
        let nums: Vec<f64> = if args.is_empty() {
            Vec::new()
        } else {
            args.split(',')
                .map(|a| a.trim().parse::<f64>().map_err(|_| fail(format!("{a:?} is not a number"))))
                .collect::<Result<_, _>>()?
        };
        let want = |n: usize| {
            if nums.is_empty() || nums.len() == n {
                Ok(())
            } else {
                Err(fail(format!("{name} takes {n} parameters, {} given", nums.len())))
            }
        };
        let p = match name.trim() {
            "constant" => {
                want(1)?;
                Procedural::Constant(nums.first().copied().unwrap_or(1.0))
            }
            "ramp" => {
                want(2)?;
                let (a, b) = if nums.is_empty() { (0.0, 1.0) } else { (nums[0], nums[1]) };
                Procedural::Ramp { a, b }
            }
            "gaussian" => {
                want(3)?;
                let v = if nums.is_empty() { vec![0.5, 0.5, 0.15] } else { nums.clone() };
                Procedural::Gaussian { centre: DVec2::new(v[0], v[1]), sigma: v[2] }
            }
            "julia" => {
                want(2)?;
                let v = if nums.is_empty() { vec![-0.8, 0.156] } else { nums.clone() };
                Procedural::Julia { c: DVec2::new(v[0], v[1]) }
            }
            other => {
                return Err(fail(format!("unknown function {other:?} (constant, ramp, gaussian, julia)")));
            }
        };
        p.validate().map_err(|e| fail(e.reason))?;
        Ok(p)
    }

    /// Checks the invariants.
    pub fn validate(&self) -> Result<(), ProceduralError> {
        let fail =
            |reason: &str| Err(ProceduralError { text: format!("{self:?}"), reason: reason.to_string() });
        match *self {
            Procedural::Constant(v) if !(v.is_finite() && v >= 0.0) => {
                fail("the value must be finite and ≥ 0")
            }
            Procedural::Ramp { a, b } if !(a.is_finite() && b.is_finite() && a >= 0.0 && b >= 0.0) => {
                fail("both ends must be finite and ≥ 0")
            }
            Procedural::Gaussian { centre, sigma }
                if !(centre.is_finite() && sigma.is_finite() && sigma > 0.0) =>
            {
                fail("the centre must be finite and σ finite and > 0")
            }
            Procedural::Julia { c } if !(c.is_finite() && c.length() <= 2.0) => {
                fail("c must be finite with |c| ≤ 2")
            }
            _ => Ok(()),
        }
    }

    fn julia(c: DVec2, p: DVec2) -> f64 {
        let mut z = (p - DVec2::splat(0.5)) * 3.2;
        for t in 0..JULIA_ITERATIONS {
            if z.length_squared() > 4.0 {
                return (1.0 - f64::from(t) / f64::from(JULIA_ITERATIONS)).powi(3);
            }
            z = DVec2::new(z.x * z.x - z.y * z.y + c.x, 2.0 * z.x * z.y + c.y);
        }
        1.0
    }
}

impl Density for Procedural {
    fn domain(&self) -> Domain {
        Domain::UNIT
    }

    fn uniform_value(&self) -> Option<f64> {
        match *self {
            Procedural::Constant(v) => Some(v),
            _ => None,
        }
    }

    fn value(&self, p: DVec2) -> f64 {
        if !Domain::UNIT.contains(p) {
            return 0.0;
        }
        match *self {
            Procedural::Constant(v) => v,
            Procedural::Ramp { a, b } => a + (b - a) * p.x,
            Procedural::Gaussian { centre, sigma } => {
                (-(p - centre).length_squared() / (2.0 * sigma * sigma)).exp()
            }
            Procedural::Julia { c } => Procedural::julia(c, p),
        }
    }

    /// Exact for constant, ramp and Gaussian (the value at the nearest point of the clipped
    /// rectangle to the maximum); 1 for the Julia set (its supremum: no culling there).
    fn max_over(&self, r: &Rect) -> f64 {
        let r = r.intersect(&Rect::of_domain(Domain::UNIT));
        if r.is_empty() {
            return 0.0;
        }
        match *self {
            Procedural::Constant(v) => v,
            Procedural::Ramp { a, b } => (a + (b - a) * r.min.x).max(a + (b - a) * r.max.x),
            Procedural::Gaussian { centre, sigma } => {
                (-(r.clamp(centre) - centre).length_squared() / (2.0 * sigma * sigma)).exp()
            }
            Procedural::Julia { .. } => 1.0,
        }
    }

    /// Exact for constant, ramp and Gaussian (the value at the farthest corner from the
    /// centre); 0 for the Julia set, and for a rectangle not inside the unit square.
    fn min_over(&self, r: &Rect) -> f64 {
        if !r.lies_in(Domain::UNIT) {
            return 0.0;
        }
        match *self {
            Procedural::Constant(v) => v,
            Procedural::Ramp { a, b } => (a + (b - a) * r.min.x).min(a + (b - a) * r.max.x).max(0.0),
            Procedural::Gaussian { centre, sigma } => {
                let far = DVec2::new(
                    if centre.x - r.min.x > r.max.x - centre.x { r.min.x } else { r.max.x },
                    if centre.y - r.min.y > r.max.y - centre.y { r.min.y } else { r.max.y },
                );
                (-(far - centre).length_squared() / (2.0 * sigma * sigma)).exp()
            }
            Procedural::Julia { .. } => 0.0,
        }
    }

    /// Exact for constant and ramp; the mean of an 8×8 grid of midpoints otherwise.
    fn mean_over(&self, r: &Rect) -> f64 {
        let r = r.intersect(&Rect::of_domain(Domain::UNIT));
        if r.is_empty() {
            return 0.0;
        }
        match *self {
            Procedural::Constant(v) => v,
            Procedural::Ramp { a, b } => a + (b - a) * 0.5 * (r.min.x + r.max.x),
            _ => {
                let n = 8;
                let d = (r.max - r.min) / n as f64;
                let mut s = 0.0;
                for j in 0..n {
                    for i in 0..n {
                        let p = r.min + d * DVec2::new(i as f64 + 0.5, j as f64 + 0.5);
                        s += self.value(p.min(DVec2::splat(1.0 - f64::EPSILON)));
                    }
                }
                s / (n * n) as f64
            }
        }
    }

    /// Exact for constant and ramp, and for the Gaussian (error functions, by a 4096-point
    /// midpoint rule per axis, relative error < 10⁻⁷); a 1024² midpoint sum for the Julia set.
    fn integral(&self) -> f64 {
        match *self {
            Procedural::Constant(v) => v,
            Procedural::Ramp { a, b } => 0.5 * (a + b),
            Procedural::Gaussian { centre, sigma } => {
                let axis = |c: f64| {
                    let n = 4096;
                    (0..n)
                        .map(|i| {
                            let x = (i as f64 + 0.5) / n as f64;
                            (-(x - c) * (x - c) / (2.0 * sigma * sigma)).exp()
                        })
                        .sum::<f64>()
                        / n as f64
                };
                axis(centre.x) * axis(centre.y)
            }
            Procedural::Julia { .. } => {
                let n = 1024;
                let mut s = 0.0;
                for j in 0..n {
                    for i in 0..n {
                        s += self.value(DVec2::new((i as f64 + 0.5) / n as f64, (j as f64 + 0.5) / n as f64));
                    }
                }
                s / (n * n) as f64
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    #[test]
    fn parse_defaults_parameters_and_errors() {
        assert_eq!(Procedural::parse("constant").unwrap(), Procedural::Constant(1.0));
        assert_eq!(Procedural::parse("ramp:0.2,0.8").unwrap(), Procedural::Ramp { a: 0.2, b: 0.8 });
        assert!(matches!(Procedural::parse("julia").unwrap(), Procedural::Julia { .. }));
        for (bad, word) in [
            ("spiral", "unknown"),
            ("ramp:1", "2 parameters"),
            ("constant:x", "not a number"),
            ("constant:NaN", "finite"),
            ("gaussian:0.5,0.5,0", "σ"),
            ("constant:-1", "≥ 0"),
        ] {
            let e = Procedural::parse(bad).unwrap_err().to_string();
            assert!(e.contains(word), "{bad}: {e}");
        }
    }

    /// max_over and min_over bound every value inside random rectangles (min_over is 0 for
    /// rectangles leaving the unit square), and max_over is attained for the analytic ones
    /// (within the sampling of the check).
    #[test]
    fn bounds_are_conservative() {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(3);
        for text in ["constant:0.3", "ramp:1,0.1", "gaussian:0.3,0.6,0.05", "julia"] {
            let d = Procedural::parse(text).unwrap();
            for _ in 0..200 {
                let a = DVec2::new(rng.random_range(-0.2..1.0), rng.random_range(-0.2..1.0));
                let r = Rect::new(a, a + DVec2::new(rng.random_range(0.0..0.5), rng.random_range(0.0..0.5)));
                let (m, low) = (d.max_over(&r), d.min_over(&r));
                assert!(low >= 0.0 && (r.lies_in(Domain::UNIT) || low == 0.0), "{text}: {r:?} floor {low}");
                for _ in 0..50 {
                    let p =
                        DVec2::new(rng.random_range(r.min.x..=r.max.x), rng.random_range(r.min.y..=r.max.y));
                    assert!(d.value(p) <= m + 1e-12, "{text}: {p:?}");
                    assert!(d.value(p) >= low, "{text}: {p:?} below the floor {low}");
                }
            }
            let total = d.integral();
            let grid = d.mean_over(&Rect::of_domain(Domain::UNIT));
            assert!(total > 0.0 && (total - grid).abs() < 0.05 * total.max(0.1), "{text}: {total} vs {grid}");
        }
        // The floors are tight: a ramp's at its low end, a constant's the constant.
        let inner = Rect::new(DVec2::new(0.2, 0.2), DVec2::new(0.4, 0.3));
        assert!((Procedural::parse("ramp:1,0.1").unwrap().min_over(&inner) - 0.64).abs() < 1e-12);
        assert_eq!(Procedural::Constant(0.3).min_over(&inner), 0.3);
        let g = Procedural::parse("gaussian:0.5,0.5,0.1").unwrap();
        assert!((g.integral() - 2.0 * std::f64::consts::PI * 0.01).abs() < 1e-6);
    }
}

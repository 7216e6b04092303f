//! Spectrum targets the user can pick for baking (ALGORITHM.md §6), and their text forms.
//!
//! A target is a radial power spectrum P(ν) with ν = f/√N (the UTK frequency unit of
//! METRICS.md §1; white noise is P = 1), so the same target applies at any N. The text forms
//! are the contract of `trihex bake --target`:
//!
//! | text | target |
//! |---|---|
//! | `gbn` | [`Target::Gbn`] (Gaussian blue noise, another optimizer; no radial curve) |
//! | `step:NU0` | [`Target::Step`]: P = 0 below ν0, 1 above |
//! | `peak:NU0,HEIGHT,WIDTH` | [`Target::Peak`]: P = 0 below ν0, a peak of HEIGHT at ν0 decaying to 1 |
//! | `curve:FILE.csv` | [`Target::Curve`]: a radial curve file (`spectrum::read_curve_csv`) |
//!
//! Realizability: a step is refused beyond ν0 = [`STEP_BOUND_HEX`]/d_hex (Heck et al. 2013),
//! d_hex = √(2/(√3·N)) the hexagonal spacing; in f/√N units the bound is
//! [`STEP_BOUND_HEX`]·(√3/2)^{1/2} ≈ 0.5639 for every N. (It is the largest ν0 whose pair
//! correlation 1 − ν0·J1(2πν0 s)/s stays non-negative at s = 0: 1/√π = 0.5642.) Peaks and
//! curves are checked on their transformed pair correlation (`hankel`).

use std::path::{Path, PathBuf};

use crate::spectrum::{CurveFileError, RadialCurve, read_curve_csv};

/// Heck et al.'s realizability bound of a step spectrum, ν0 ≤ 0.606/d_hex, in cycles per
/// unit length times d_hex (dimensionless).
pub const STEP_BOUND_HEX: f64 = 0.606;

/// Number of peak widths past ν0 where a [`Target::Peak`] is taken as 1 (the Gaussian tail is
/// exp(−8²/2) ≈ 1.3·10⁻¹⁴ of the peak there).
pub const PEAK_SUPPORT_WIDTHS: f64 = 8.0;

/// The largest realizable step frequency ν0 in f/√N units: [`STEP_BOUND_HEX`]/(d_hex·√N), with
/// d_hex·√N = √(2/√3) independent of N.
pub fn step_bound() -> f64 {
    STEP_BOUND_HEX / (2.0 / 3f64.sqrt()).sqrt()
}

/// A spectrum target for the offline optimizers (module doc for the text forms).
///
/// Invariants (checked by the constructors and the parser): frequencies are finite and
/// positive, in f/√N; a step has ν0 ≤ [`step_bound`]; a peak has height ≥ 0 and width > 0;
/// a curve has at least one row, increasing frequencies and finite, non-negative power.
#[derive(Clone, Debug, PartialEq)]
pub enum Target {
    /// Gaussian blue noise (Ahmed et al. 2022): optimized by its own optimizer, not by PCF
    /// matching; it has no radial curve here.
    Gbn,
    /// P(ν) = 0 for ν < ν0, 1 for ν ≥ ν0.
    Step {
        /// The step frequency ν0, in f/√N.
        nu0: f64,
    },
    /// P(ν) = 0 for ν < ν0, 1 + (height − 1)·exp(−(ν − ν0)²/(2·width²)) for ν ≥ ν0: a single
    /// peak of `height` at ν0 (a shoulder if height < 1) relaxing to white noise.
    Peak {
        /// Where the power jumps from 0 to the peak, in f/√N.
        nu0: f64,
        /// The power at ν0 (white noise = 1).
        height: f64,
        /// The Gaussian width of the decay, in f/√N.
        width: f64,
    },
    /// A radial power curve (f/√N, power) given by the user, linearly interpolated between its
    /// rows, held at its first value below the first row and 1 (white) past the last row.
    Curve(RadialCurve),
}

/// Why a target text or value was refused (each variant carries the offending text or value).
#[derive(Debug, thiserror::Error)]
pub enum TargetError {
    /// The word before `:` is not a known target.
    #[error("unknown target {0:?}: expected gbn, step:NU0, peak:NU0,HEIGHT,WIDTH or curve:FILE.csv")]
    Unknown(String),
    /// The text does not have the form of its kind.
    #[error("malformed target {text:?}: expected {expected}")]
    Malformed {
        /// The text given.
        text: String,
        /// The expected form.
        expected: &'static str,
    },
    /// A field is not a finite number.
    #[error("target field {field} = {value:?} is not a finite number")]
    NotANumber {
        /// Which field.
        field: &'static str,
        /// The text given.
        value: String,
    },
    /// A number is out of its range.
    #[error("target field {field} = {value} is out of range ({expected})")]
    OutOfRange {
        /// Which field.
        field: &'static str,
        /// The value given.
        value: f64,
        /// The accepted range, in words.
        expected: &'static str,
    },
    /// A step beyond the realizability bound.
    #[error(
        "step target ν0 = {nu0} f/√N is not realizable: ν0 must be ≤ 0.606/d_hex = {bound:.4} f/√N \
         (d_hex = √(2/(√3·N)), Heck et al. 2013)"
    )]
    StepNotRealizable {
        /// The ν0 given, in f/√N.
        nu0: f64,
        /// The bound [`step_bound`], in f/√N.
        bound: f64,
    },
    /// The curve file could not be read.
    #[error("target curve: {0}")]
    Curve(#[from] CurveFileError),
    /// A curve's values are unusable.
    #[error("target curve {path}: {message}")]
    BadCurve {
        /// The file (or curve label).
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// The pair correlation of the target is negative, so no point set has this spectrum.
    #[error("target {target} is not realizable: its pair correlation is {g:.3} < 0 at r = {r:.3}/√N")]
    Unrealizable {
        /// The target's text form.
        target: String,
        /// The most negative g found.
        g: f64,
        /// Where, in units of 1/√N.
        r: f64,
    },
    /// The target has no radial spectrum ([`Target::Gbn`]) but one was needed.
    #[error("target {0} has no radial spectrum curve (it is optimized by its own optimizer)")]
    NoSpectrum(String),
}

impl Target {
    /// A step target, refused beyond [`step_bound`].
    pub fn step(nu0: f64) -> Result<Self, TargetError> {
        check_positive("NU0", nu0)?;
        let bound = step_bound();
        if nu0 > bound {
            return Err(TargetError::StepNotRealizable { nu0, bound });
        }
        Ok(Target::Step { nu0 })
    }

    /// A single-peak target (see [`Target::Peak`]); its realizability is checked by `hankel`.
    pub fn peak(nu0: f64, height: f64, width: f64) -> Result<Self, TargetError> {
        check_positive("NU0", nu0)?;
        if !(height.is_finite() && height >= 0.0) {
            return Err(TargetError::OutOfRange {
                field: "HEIGHT", value: height, expected: "finite, ≥ 0"
            });
        }
        check_positive("WIDTH", width)?;
        Ok(Target::Peak { nu0, height, width })
    }

    /// A curve target, refused if a power is negative or the curve is empty or not increasing.
    pub fn curve(curve: RadialCurve) -> Result<Self, TargetError> {
        let bad = |message: String| TargetError::BadCurve { path: PathBuf::from(&curve.label), message };
        if curve.f_over_sqrt_n.is_empty() || curve.f_over_sqrt_n.len() != curve.power.len() {
            return Err(bad("the curve has no rows or unequal columns".into()));
        }
        if let Some(i) = curve
            .f_over_sqrt_n
            .windows(2)
            .position(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        {
            return Err(bad(format!(
                "frequency {} at row {} does not increase",
                curve.f_over_sqrt_n[i + 1],
                i + 2
            )));
        }
        if let Some(i) = curve.f_over_sqrt_n.iter().position(|f| !(f.is_finite() && *f >= 0.0)) {
            return Err(bad(format!(
                "frequency {} at row {} is negative or not finite",
                curve.f_over_sqrt_n[i],
                i + 1
            )));
        }
        if let Some(i) = curve.power.iter().position(|p| !(p.is_finite() && *p >= 0.0)) {
            return Err(bad(format!("power {} at row {} is negative or not finite", curve.power[i], i + 1)));
        }
        Ok(Target::Curve(curve))
    }

    /// Parses a text form of the module doc (surrounding whitespace ignored); `curve:` reads
    /// its file (a relative path is relative to the working directory).
    pub fn parse(text: &str) -> Result<Self, TargetError> {
        let t = text.trim();
        let (kind, rest) = match t.split_once(':') {
            Some((k, r)) => (k.trim().to_ascii_lowercase(), Some(r.trim())),
            None => (t.to_ascii_lowercase(), None),
        };
        let malformed = |expected| TargetError::Malformed { text: t.to_string(), expected };
        match (kind.as_str(), rest) {
            ("gbn", None) => Ok(Target::Gbn),
            ("gbn", Some(_)) => Err(malformed("gbn (no parameters)")),
            ("step", Some(r)) if !r.is_empty() && !r.contains(',') => Target::step(number("NU0", r)?),
            ("step", _) => Err(malformed("step:NU0 (one number, in f/√N)")),
            ("peak", Some(r)) => {
                let fields: Vec<&str> = r.split(',').map(str::trim).collect();
                if fields.len() != 3 {
                    return Err(malformed("peak:NU0,HEIGHT,WIDTH (three numbers; frequencies in f/√N)"));
                }
                Target::peak(
                    number("NU0", fields[0])?,
                    number("HEIGHT", fields[1])?,
                    number("WIDTH", fields[2])?,
                )
            }
            ("peak", None) => Err(malformed("peak:NU0,HEIGHT,WIDTH (three numbers; frequencies in f/√N)")),
            ("curve", Some(r)) if !r.is_empty() => Target::curve(read_curve_csv(Path::new(r))?),
            ("curve", _) => Err(malformed("curve:FILE.csv")),
            _ => Err(TargetError::Unknown(t.to_string())),
        }
    }

    /// The radial power P(ν) at ν in f/√N (ν ≥ 0), or `None` for [`Target::Gbn`].
    pub fn power(&self, nu: f64) -> Option<f64> {
        match self {
            Target::Gbn => None,
            Target::Step { nu0 } => Some(if nu < *nu0 { 0.0 } else { 1.0 }),
            &Target::Peak { nu0, height, width } => Some(if nu < nu0 {
                0.0
            } else if nu > nu0 + PEAK_SUPPORT_WIDTHS * width {
                1.0
            } else {
                let z = (nu - nu0) / width;
                1.0 + (height - 1.0) * (-0.5 * z * z).exp()
            }),
            Target::Curve(c) => Some(curve_power(c, nu)),
        }
    }

    /// Increasing frequencies 0 = b₀ < … < b_m (f/√N) such that P is smooth (at least
    /// continuous with continuous derivative, or polynomial) on each [b_i, b_{i+1}] and P = 1
    /// for ν > b_m; `None` for [`Target::Gbn`]. Quadratures split their range here.
    pub fn breakpoints(&self) -> Option<Vec<f64>> {
        let mut b = match self {
            Target::Gbn => return None,
            Target::Step { nu0 } => vec![0.0, *nu0],
            Target::Peak { nu0, width, .. } => vec![0.0, *nu0, nu0 + PEAK_SUPPORT_WIDTHS * width],
            Target::Curve(c) => {
                let mut b = vec![0.0];
                b.extend(c.f_over_sqrt_n.iter().copied());
                b
            }
        };
        b.dedup_by(|a, b| *a <= *b);
        Some(b)
    }

    /// The text form of the module doc (a curve prints its label, not its path).
    pub fn to_text(&self) -> String {
        match self {
            Target::Gbn => "gbn".into(),
            Target::Step { nu0 } => format!("step:{nu0}"),
            Target::Peak { nu0, height, width } => format!("peak:{nu0},{height},{width}"),
            Target::Curve(c) => format!("curve:{}", c.label),
        }
    }
}

impl std::fmt::Display for Target {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.to_text())
    }
}

/// Linear interpolation of a curve (held below its first row, 1 past its last).
fn curve_power(c: &RadialCurve, nu: f64) -> f64 {
    interpolate(&c.f_over_sqrt_n, &c.power, nu, 1.0)
}

/// The piecewise-linear function through (`xs[i]`, `ys[i]`) at `x`: `ys[0]` at and below
/// `xs[0]`, `beyond` past the last node. `xs` must be non-empty and increasing, `ys` as long.
pub(crate) fn interpolate(xs: &[f64], ys: &[f64], x: f64, beyond: f64) -> f64 {
    let last = xs.len() - 1;
    if x <= xs[0] {
        return ys[0];
    }
    if x > xs[last] {
        return beyond;
    }
    // First node with xs > x (exists, since x ≤ xs[last] and x > xs[0]).
    let j = xs.partition_point(|&v| v <= x).min(last);
    let i = j - 1;
    let t = (x - xs[i]) / (xs[j] - xs[i]);
    ys[i] + t * (ys[j] - ys[i])
}

fn number(field: &'static str, s: &str) -> Result<f64, TargetError> {
    s.parse::<f64>()
        .ok()
        .filter(|v| v.is_finite())
        .ok_or_else(|| TargetError::NotANumber { field, value: s.to_string() })
}

fn check_positive(field: &'static str, v: f64) -> Result<(), TargetError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(TargetError::OutOfRange { field, value: v, expected: "finite, > 0 (f/√N)" })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_bound_is_heck_s_and_nearly_one_over_sqrt_pi() {
        // 0.606/d_hex with d_hex = √(2/(√3·N)), in f/√N; 1/√π is where g(0) = 1 − πν0² = 0.
        let n = 4096.0;
        let d_hex = (2.0 / (3f64.sqrt() * n)).sqrt();
        assert!((step_bound() - 0.606 / d_hex / n.sqrt()).abs() < 1e-12);
        assert!((step_bound() - 1.0 / std::f64::consts::PI.sqrt()).abs() < 5e-4);
    }

    #[test]
    fn parses_the_text_forms() {
        assert_eq!(Target::parse("gbn").unwrap(), Target::Gbn);
        assert_eq!(Target::parse(" GBN ").unwrap(), Target::Gbn);
        assert_eq!(Target::parse("step:0.4").unwrap(), Target::Step { nu0: 0.4 });
        assert_eq!(
            Target::parse("peak:0.5, 2.5,0.1").unwrap(),
            Target::Peak { nu0: 0.5, height: 2.5, width: 0.1 }
        );
        for t in ["step:0.4", "peak:0.5,2.5,0.1", "gbn"] {
            assert_eq!(Target::parse(t).unwrap().to_text(), t);
        }
    }

    #[test]
    fn refuses_unrealizable_steps_naming_the_bound() {
        let e = Target::parse("step:0.6").unwrap_err();
        assert!(matches!(e, TargetError::StepNotRealizable { nu0, .. } if nu0 == 0.6), "{e:?}");
        let msg = e.to_string();
        assert!(msg.contains("0.606/d_hex") && msg.contains("0.5639"), "{msg}");
        assert!(Target::parse(&format!("step:{}", step_bound())).is_ok());
    }

    #[test]
    fn refuses_malformed_text() {
        let cases = [
            ("blue", "unknown"),
            ("", "unknown"),
            ("step", "malformed"),
            ("step:", "malformed"),
            ("step:0.1,0.2", "malformed"),
            ("step:abc", "not a finite number"),
            ("step:nan", "not a finite number"),
            ("step:-0.2", "out of range"),
            ("step:0", "out of range"),
            ("peak:0.5,2", "malformed"),
            ("peak:0.5,2,0", "out of range"),
            ("peak:0.5,-1,0.1", "out of range"),
            ("peak:0.5,x,0.1", "HEIGHT"),
            ("gbn:3", "malformed"),
            ("curve:", "malformed"),
        ];
        for (text, needle) in cases {
            let e = Target::parse(text).unwrap_err().to_string();
            assert!(e.contains(needle), "{text:?}: {e}");
        }
    }

    #[test]
    fn missing_and_bad_curve_files_are_refused() {
        let e = Target::parse("curve:/nonexistent/trihex/curve.csv").unwrap_err();
        assert!(matches!(e, TargetError::Curve(CurveFileError::Io { .. })), "{e:?}");
        assert!(e.to_string().contains("/nonexistent/trihex/curve.csv"), "{e}");
        let dir = std::env::temp_dir().join(format!("trihex-target-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let bad = dir.join("neg.csv");
        std::fs::write(&bad, "f_over_sqrtN,radial_mean_power\n0.5,0.2\n1.0,-0.5\n").unwrap();
        let e = Target::parse(&format!("curve:{}", bad.display())).unwrap_err().to_string();
        assert!(e.contains("power -0.5 at row 2"), "{e}");
        let good = dir.join("ok.csv");
        std::fs::write(&good, "f_over_sqrtN,radial_mean_power,anisotropy_db\n0.5,0.0,nan\n1.0,2.0,nan\n")
            .unwrap();
        let t = Target::parse(&format!("curve:{}", good.display())).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        // Held below the first row, interpolated, white past the last.
        assert_eq!(t.power(0.1), Some(0.0));
        assert_eq!(t.power(0.75), Some(1.0));
        assert_eq!(t.power(1.0), Some(2.0));
        assert_eq!(t.power(1.5), Some(1.0));
        assert_eq!(t.breakpoints().unwrap(), vec![0.0, 0.5, 1.0]);
    }

    #[test]
    fn powers_of_step_and_peak() {
        let s = Target::step(0.4).unwrap();
        assert_eq!((s.power(0.39), s.power(0.4)), (Some(0.0), Some(1.0)));
        let p = Target::peak(0.5, 3.0, 0.1).unwrap();
        assert_eq!(p.power(0.49), Some(0.0));
        assert_eq!(p.power(0.5), Some(3.0));
        assert!((p.power(0.6).unwrap() - (1.0 + 2.0 * (-0.5f64).exp())).abs() < 1e-15);
        assert_eq!(p.power(2.0), Some(1.0));
        assert_eq!(Target::Gbn.power(1.0), None);
        assert!(Target::Gbn.breakpoints().is_none());
    }
}

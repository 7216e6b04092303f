//! The radius of each dot, in page millimetres, from the flags `--dot-mm`, `--dot-range` or
//! the automatic default.

use anyhow::{Result, bail};
use trihex::density::Density;
use trihex::sampling::Sampling;

/// Fraction of the half mean spacing at the densest point that the automatic radius takes:
/// dots of radius spacing/4 cover π/16 ≈ 20% of the paper there, and touch only where two
/// samples are closer than half the mean spacing (rare in blue noise).
pub const AUTO_FACTOR: f64 = 0.5;

/// Range the automatic radius is clamped to (mm): pen and print dots of 0.1 to 2 mm.
pub const AUTO_RANGE_MM: (f64, f64) = (0.05, 1.0);

/// Largest radius the flags accept (mm).
pub const MAX_DOT_MM: f64 = 50.0;

/// How dot radii are chosen.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DotSize {
    /// One radius for every dot, from the spacing at the densest point (see [`DotSize::radii`]).
    Auto,
    /// One radius for every dot (mm).
    Constant(f64),
    /// From `min` (vanishing density) to `max` (the densest point), linear in the relative
    /// density (mm).
    Range {
        /// Radius at relative density 0 (mm).
        min: f64,
        /// Radius at relative density 1 (mm).
        max: f64,
    },
}

impl DotSize {
    /// From the flags (clap keeps them exclusive); the error names the flag and the range.
    pub fn from_flags(dot_mm: Option<f64>, range: Option<&[f64]>) -> Result<DotSize> {
        let usable = |r: f64| r.is_finite() && r > 0.0 && r <= MAX_DOT_MM;
        match (dot_mm, range) {
            (Some(r), _) if !usable(r) => bail!("--dot-mm {r}: the radius must be in (0, {MAX_DOT_MM}] mm"),
            (Some(r), _) => Ok(DotSize::Constant(r)),
            (None, Some(&[min, max])) => {
                if !(usable(min) && usable(max) && min <= max) {
                    bail!("--dot-range {min} {max}: need 0 < MIN ≤ MAX ≤ {MAX_DOT_MM} mm");
                }
                Ok(DotSize::Range { min, max })
            }
            (None, Some(other)) => bail!("--dot-range takes two numbers, MIN and MAX, not {}", other.len()),
            (None, None) => Ok(DotSize::Auto),
        }
    }

    /// The radius of each sample of `sampling` (mm), the page scale `mm_per_unit` (mm per
    /// unit-square unit).
    ///
    /// [`DotSize::Auto`] is [`AUTO_FACTOR`] times the half spacing at the densest point,
    /// mm_per_unit / (2·√(s·max f)) (the samples' own radius there), clamped to
    /// [`AUTO_RANGE_MM`]. It is deliberately the same for every dot: a radius following the
    /// local spacing would give every region the same ink (n ∝ f dots of area ∝ 1/f), erasing
    /// the image's tones.
    pub fn radii<D: Density + ?Sized>(&self, sampling: &Sampling, density: &D, mm_per_unit: f64) -> Vec<f64> {
        let n = sampling.samples.len();
        match *self {
            DotSize::Auto => vec![self.auto_radius(sampling, mm_per_unit); n],
            DotSize::Constant(r) => vec![r; n],
            DotSize::Range { min, max } => {
                let top = sampling.summary.max_density;
                sampling
                    .samples
                    .iter()
                    .map(|s| {
                        let rel =
                            if top > 0.0 { (density.value(s.position) / top).clamp(0.0, 1.0) } else { 0.0 };
                        min + (max - min) * rel
                    })
                    .collect()
            }
        }
    }

    /// The radius [`DotSize::Auto`] gives (mm; the upper clamp when nothing is sampled).
    pub fn auto_radius(&self, sampling: &Sampling, mm_per_unit: f64) -> f64 {
        let densest = sampling.summary.scale * sampling.summary.max_density;
        let half_spacing = if densest > 0.0 { mm_per_unit / (2.0 * densest.sqrt()) } else { f64::INFINITY };
        (AUTO_FACTOR * half_spacing).clamp(AUTO_RANGE_MM.0, AUTO_RANGE_MM.1)
    }

    /// A description for the metadata and the summary line.
    pub fn describe(&self, sampling: &Sampling, mm_per_unit: f64) -> String {
        match *self {
            DotSize::Auto => format!(
                "{:.3} mm (auto: {AUTO_FACTOR} × the half spacing at the densest point, clamped to {}..{} mm)",
                self.auto_radius(sampling, mm_per_unit),
                AUTO_RANGE_MM.0,
                AUTO_RANGE_MM.1
            ),
            DotSize::Constant(r) => format!("{r} mm (--dot-mm)"),
            DotSize::Range { min, max } => format!("{min}..{max} mm by relative density (--dot-range)"),
        }
    }
}

#[cfg(test)]
mod tests {
    use trihex::DVec2;
    use trihex::density::ImageDensity;
    use trihex::sampling::{Sample, SampleStats, SampleSummary};

    use super::*;

    /// Two samples on a 2×1 image (left 1.0, right 0.25), s = 10⁴ per unit area.
    fn fixture() -> (Sampling, ImageDensity) {
        let density = ImageDensity::from_values(2, 1, vec![1.0, 0.25]).unwrap();
        let sample = |x: f64| Sample { position: DVec2::new(x, 0.25), radius: 0.0, level: 3, rank: 0 };
        let summary =
            SampleSummary { scale: 1e4, expected: 2.0, max_density: 1.0, stats: SampleStats::default() };
        (Sampling { samples: vec![sample(0.25), sample(0.75)], summary }, density)
    }

    #[test]
    fn radii_follow_the_flags() {
        let (sampling, density) = fixture();
        // Densest point: s·f = 10⁴, mean spacing 0.01 units = 2 mm at 200 mm a unit; half
        // spacing 1 mm, times 0.5.
        let auto = DotSize::Auto.radii(&sampling, &density, 200.0);
        assert_eq!(auto.len(), 2);
        assert!(auto.iter().all(|&r| (r - 0.5).abs() < 1e-12), "{auto:?}");
        // Clamped to the pen range on a tiny or a huge page.
        assert_eq!(DotSize::Auto.radii(&sampling, &density, 1.0)[0], AUTO_RANGE_MM.0);
        assert_eq!(DotSize::Auto.radii(&sampling, &density, 1e4)[0], AUTO_RANGE_MM.1);
        assert_eq!(DotSize::Constant(0.3).radii(&sampling, &density, 200.0), vec![0.3, 0.3]);
        let range = DotSize::Range { min: 0.1, max: 0.5 }.radii(&sampling, &density, 200.0);
        assert!((range[0] - 0.5).abs() < 1e-12 && (range[1] - 0.2).abs() < 1e-12, "{range:?}");
    }

    #[test]
    fn bad_sizes_are_named() {
        assert_eq!(DotSize::from_flags(None, None).unwrap(), DotSize::Auto);
        assert_eq!(DotSize::from_flags(Some(0.2), None).unwrap(), DotSize::Constant(0.2));
        assert_eq!(
            DotSize::from_flags(None, Some(&[0.1, 0.4])).unwrap(),
            DotSize::Range { min: 0.1, max: 0.4 }
        );
        for r in [0.0, -1.0, f64::NAN, 51.0] {
            assert!(DotSize::from_flags(Some(r), None).unwrap_err().to_string().contains("--dot-mm"));
        }
        for pair in [[0.5, 0.1], [0.0, 0.1], [0.1, f64::INFINITY]] {
            assert!(DotSize::from_flags(None, Some(&pair)).unwrap_err().to_string().contains("--dot-range"));
        }
    }
}

//! The target radial spectrum of an offset table (LUT), to overlay on measured curves.
//!
//! A table's target is the `bake --target` text its metadata records (`trihex::lut::LutMeta`),
//! for a shipped name (`--lut blue`, `--lut step`) or a `.thl` file alike. A step, peak or
//! curve target is drawn from [`Target::power`]; Gaussian blue noise (`gbn`) has no analytic
//! curve, so its target is the measured radial curve of the GBN optimizer's own output
//! ([`trihex::lut::eval::gbn_reference`], the reference a blue-noise table must reproduce);
//! `none` (tile centroids) has no target. Frequencies are in f/√N, power relative to white
//! noise (= 1), as everywhere in the spectrum.

use std::sync::OnceLock;

use trihex::optimize::Target;
use trihex::spectrum::{Method, RadialCurve, periodogram, radial_spectrum};
use trihex::tiling::{LibraryKey, library};

use crate::cli::lut_args;

/// Points per realization of the GBN reference (the curve in f/√N hardly depends on N).
pub const GBN_REFERENCE_N: usize = 1024;

/// Realizations of the GBN reference (Bartlett-averaged), seeds 1, 2, ….
pub const GBN_REFERENCE_REALIZATIONS: usize = 4;

/// Largest frequency of a target curve, in f/√N (the spectrum's default range).
pub const TARGET_FMAX: f64 = 5.0;

/// Samples per unit of f/√N when an analytic target is drawn.
const SAMPLES_PER_UNIT: f64 = 200.0;

/// The target curve of the table `value` (a `--lut` value: shipped name, `none` or `.thl`
/// path) on the default tiling: `Ok(None)` for `none` or a target without a curve; an error
/// message for a table that cannot be read. Loads the table, and computes the GBN reference
/// once per process (about 0.1–0.5 s): call this off the UI thread.
pub fn table_target(value: &str) -> Result<Option<RadialCurve>, String> {
    let lib = library(LibraryKey::default()).map_err(|e| format!("default tiling: {e}"))?;
    let text = match lut_args::baked_target(value, lib) {
        Ok(Some(text)) => text,
        Ok(None) => return Ok(None),
        Err(e) => return Err(crate::cli::one_line(&e)),
    };
    let target = Target::parse(&text).map_err(|e| format!("the target `{text}` of table {value}: {e}"))?;
    let name = value.trim();
    Ok(match target {
        Target::Gbn => {
            let mut curve = gbn_curve().clone();
            curve.label = format!("target of `{name}` (GBN optimizer, N = {GBN_REFERENCE_N})");
            Some(curve)
        }
        other => analytic_curve(&other, format!("target of `{name}` ({other})")),
    })
}

/// The analytic target sampled on [0, [`TARGET_FMAX`]] (None for a target without a curve).
fn analytic_curve(target: &Target, label: String) -> Option<RadialCurve> {
    let count = (TARGET_FMAX * SAMPLES_PER_UNIT) as usize;
    let f: Vec<f64> = (0..=count).map(|i| i as f64 / SAMPLES_PER_UNIT).collect();
    let power = f.iter().map(|&nu| target.power(nu)).collect::<Option<Vec<f64>>>()?;
    let anisotropy_db = vec![f64::NAN; f.len()];
    Some(RadialCurve { label, f_over_sqrt_n: f, power, anisotropy_db })
}

/// The radial curve of the GBN optimizer's output (module docs), computed once.
fn gbn_curve() -> &'static RadialCurve {
    static CURVE: OnceLock<RadialCurve> = OnceLock::new();
    CURVE.get_or_init(|| {
        let sets = trihex::lut::eval::gbn_reference(GBN_REFERENCE_N, GBN_REFERENCE_REALIZATIONS, 1);
        let views: Vec<&[trihex::DVec2]> = sets.iter().map(Vec::as_slice).collect();
        let kmax = (TARGET_FMAX * (GBN_REFERENCE_N as f64).sqrt()).ceil() as usize;
        let radial = radial_spectrum(&periodogram(&views, kmax, Method::Exact));
        RadialCurve {
            label: format!("GBN optimizer, N = {GBN_REFERENCE_N}"),
            f_over_sqrt_n: radial.f_over_sqrt_n,
            power: radial.power,
            anisotropy_db: radial.anisotropy_db,
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_target_is_the_shipped_tables_step() {
        // The shipped `step` table was baked for `step:0.4` (resources/lut/MANIFEST.md).
        let curve = table_target(" step ").expect("readable").expect("a curve");
        for (&f, &p) in curve.f_over_sqrt_n.iter().zip(&curve.power) {
            assert_eq!(p, if f < 0.4 - 1e-9 { 0.0 } else { 1.0 }, "at {f}");
        }
        assert!(curve.label.contains("step"), "{}", curve.label);
        assert_eq!(table_target("none").expect("known"), None);
        // Control: an unknown name is neither a shipped table nor a file.
        let e = table_target("purple").expect_err("unknown");
        assert!(e.contains("purple"), "{e}");
    }

    #[test]
    fn a_table_file_gives_its_own_target() {
        // A table written by a (tiny) bake records its target: a file's curve is its own.
        let lib = library(LibraryKey::default()).expect("library");
        let dir = tempfile::tempdir().expect("tempdir");
        let path = dir.path().join("peak.thl");
        let target = Target::parse("peak:0.45,2,0.1").expect("target");
        let design = trihex::lut::KeyDesign::Shape;
        let rows = design.rows(lib.rules().len(), lib.subdivision().lambda() as usize);
        let entries = rows * trihex::lut::table::entries_per_row(lib.subdivision().lambda() as usize);
        let meta = trihex::lut::LutMeta { target: "peak:0.45,2,0.1".into(), ..Default::default() };
        let lut =
            trihex::lut::OffsetLut::from_fixed(lib, design, vec![[0; 2]; entries], meta).expect("table");
        trihex::lut::write_lut(&path, lib, &lut).expect("written");
        let curve = table_target(&path.display().to_string()).expect("readable").expect("a curve");
        for (&f, &p) in curve.f_over_sqrt_n.iter().zip(&curve.power) {
            assert_eq!(p, target.power(f).expect("analytic"), "at {f}");
        }
    }

    #[test]
    fn blue_target_is_blue_noise() {
        // GBN (METRICS/gbn.rs docs): P_low ≈ 10⁻⁴, a radial peak ≈ 3–4 near f/√N ≈ 1.05.
        let curve = gbn_curve();
        let low: Vec<f64> = curve
            .f_over_sqrt_n
            .iter()
            .zip(&curve.power)
            .filter(|(f, _)| **f < 0.5)
            .map(|(_, p)| *p)
            .collect();
        assert!(!low.is_empty() && low.iter().all(|&p| p < 0.05), "{low:?}");
        let peak = curve.power.iter().copied().fold(0.0, f64::max);
        assert!(peak > 2.0, "peak {peak}");
    }
}

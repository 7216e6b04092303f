//! Radial spectrum curves as CSV files, for output and for reference overlays.
//!
//! Format: a header line of three columns, `f_over_sqrtN,radial_mean_power,anisotropy_db`
//! (on reading, any header whose first field starts with `f` is accepted; the columns
//! `radial_mean_power` and `anisotropy_db` are found by name, case-insensitively, where present,
//! so the reference files with extra columns read too), then one row per annulus. Frequencies are in f/√N, power is
//! relative to white noise (= 1), anisotropy in dB.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Header written to curve files (a contract: scripts read these column names).
pub const CURVE_HEADER: &str = "f_over_sqrtN,radial_mean_power,anisotropy_db";

/// A radial power curve with its anisotropy, one entry per annulus.
///
/// Invariant: the three vectors have equal length; `f_over_sqrt_n` is increasing.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct RadialCurve {
    /// A name for legends (the file stem when read from a file).
    pub label: String,
    /// Annulus centres in f/√N.
    pub f_over_sqrt_n: Vec<f64>,
    /// Mean power per annulus (white noise = 1).
    pub power: Vec<f64>,
    /// Anisotropy per annulus in dB (NaN where undefined).
    pub anisotropy_db: Vec<f64>,
}

/// Errors reading or writing curve files, naming the file and the line (1-based).
#[derive(Debug, thiserror::Error)]
pub enum CurveFileError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The content is not a curve.
    #[error("{path}:{line}: {message}")]
    Format {
        /// The file.
        path: PathBuf,
        /// Line number (1-based).
        line: usize,
        /// What is wrong.
        message: String,
    },
}

/// Reads a curve CSV (see the module doc). Anisotropy may be `nan` or empty.
pub fn read_curve_csv(path: &Path) -> Result<RadialCurve, CurveFileError> {
    let text =
        std::fs::read_to_string(path).map_err(|source| CurveFileError::Io { path: path.into(), source })?;
    let fmt = |line: usize, message: String| CurveFileError::Format { path: path.into(), line, message };
    let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l.trim())).filter(|(_, l)| !l.is_empty());
    let (hl, header) = lines.next().ok_or_else(|| fmt(1, "empty file".into()))?;
    let cols: Vec<String> = header.split(',').map(|c| c.trim().to_ascii_lowercase()).collect();
    if cols.len() < 2 || !cols[0].starts_with('f') {
        return Err(fmt(hl, format!("expected a header like `{CURVE_HEADER}`, found {header:?}")));
    }
    // Columns by name where the header names them (the reference files carry extra columns),
    // else by position: frequency, power, anisotropy.
    let find = |name: &str, fallback: usize| cols.iter().position(|c| c == name).unwrap_or(fallback);
    let (fcol, pcol, acol) = (0, find("radial_mean_power", 1), find("anisotropy_db", 2));
    let label = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
    let mut curve = RadialCurve { label, ..Default::default() };
    for (line, row) in lines {
        let fields: Vec<&str> = row.split(',').map(str::trim).collect();
        let num = |i: usize, name: &str, required: bool| -> Result<f64, CurveFileError> {
            match fields.get(i) {
                Some(s) if !s.is_empty() => {
                    s.parse::<f64>().map_err(|_| fmt(line, format!("{name} value {s:?} is not a number")))
                }
                _ if required => Err(fmt(line, format!("missing {name} value"))),
                _ => Ok(f64::NAN),
            }
        };
        let f = num(fcol, "frequency", true)?;
        let p = num(pcol, "power", true)?;
        if !f.is_finite() || !p.is_finite() {
            return Err(fmt(line, "frequency and power must be finite".into()));
        }
        if curve.f_over_sqrt_n.last().is_some_and(|&last| f <= last) {
            return Err(fmt(line, format!("frequency {f} does not increase")));
        }
        curve.f_over_sqrt_n.push(f);
        curve.power.push(p);
        curve.anisotropy_db.push(num(acol, "anisotropy", false)?);
    }
    if curve.f_over_sqrt_n.is_empty() {
        return Err(fmt(hl, "no rows after the header".into()));
    }
    Ok(curve)
}

/// Writes a curve CSV with [`CURVE_HEADER`], through a temporary file renamed into place.
pub fn write_curve_csv(path: &Path, curve: &RadialCurve) -> Result<(), CurveFileError> {
    crate::atomic_write::write_atomically(path, |w| {
        writeln!(w, "{CURVE_HEADER}")?;
        for i in 0..curve.f_over_sqrt_n.len() {
            writeln!(w, "{},{},{}", curve.f_over_sqrt_n[i], curve.power[i], curve.anisotropy_db[i])?;
        }
        Ok(())
    })
    .map_err(|source| CurveFileError::Io { path: path.into(), source })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> (tempfile_dir::Dir, PathBuf) {
        let dir = tempfile_dir::Dir::new(name);
        let path = dir.0.join(format!("{name}.csv"));
        std::fs::write(&path, text).unwrap();
        (dir, path)
    }

    /// A scratch folder removed on drop (core has no tempfile dependency).
    mod tempfile_dir {
        pub struct Dir(pub std::path::PathBuf);
        impl Dir {
            pub fn new(tag: &str) -> Self {
                let p = std::env::temp_dir().join(format!("trihex-curve-{tag}-{}", std::process::id()));
                std::fs::create_dir_all(&p).unwrap();
                Dir(p)
            }
        }
        impl Drop for Dir {
            fn drop(&mut self) {
                let _ = std::fs::remove_dir_all(&self.0);
            }
        }
    }

    #[test]
    fn round_trip_is_exact() {
        let curve = RadialCurve {
            label: "rt".into(),
            f_over_sqrt_n: vec![0.1, 0.2, 0.30000000000000004],
            power: vec![0.5, 1.25, 3.0e-7],
            anisotropy_db: vec![-1.0, f64::NAN, 2.5],
        };
        let (dir, _) = write("rt", "");
        let path = dir.0.join("rt.csv");
        write_curve_csv(&path, &curve).unwrap();
        let back = read_curve_csv(&path).unwrap();
        assert_eq!(back.f_over_sqrt_n, curve.f_over_sqrt_n);
        assert_eq!(back.power, curve.power);
        assert!(back.anisotropy_db[1].is_nan() && back.anisotropy_db[2] == 2.5);
    }

    #[test]
    fn reference_files_are_read_by_column_name() {
        // The shared reference layout: extra columns between frequency and power.
        let (_d, path) = write(
            "refcols",
            "f_over_sqrtN_UTK_units,f_PSA_units_2f_over_sqrtN,radial_mean_power,anisotropy_dB,n\n\
             0.5,1.0,0.25,-3.0,8\n1.0,2.0,1.5,0.5,36\n",
        );
        let c = read_curve_csv(&path).unwrap();
        assert_eq!(c.power, vec![0.25, 1.5]);
        assert_eq!(c.anisotropy_db, vec![-3.0, 0.5]);
        assert_eq!(c.label, "refcols");
    }

    #[test]
    fn malformed_files_name_the_line() {
        for (tag, text, needle) in [
            ("nohdr", "1,2,3\n", ":1:"),
            ("nonnum", "f,p,a\n1,2,3\n2,x,3\n", ":3:"),
            ("decreasing", "f,p,a\n1,2,3\n0.5,2,3\n", ":3:"),
            ("rows", "f,p,a\n", ":1:"),
        ] {
            let (_d, path) = write(tag, text);
            let e = read_curve_csv(&path).unwrap_err().to_string();
            assert!(e.contains(needle), "{tag}: {e}");
        }
    }
}

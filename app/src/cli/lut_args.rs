//! `--lut VALUE`, shared by `sample` and `stipple`: which offset table moves each sample from
//! its tile's centroid (ALGORITHM.md §5).
//!
//! VALUE is the name of a shipped table (`blue`, the default, or `step`; see
//! [`trihex::lut::shipped`]), `none` (no table: every sample at its tile's centroid, the
//! [`CentroidOffsets`] anchor) or the path of a table file (`.thl`, written by `trihex bake`).
//! A table is validated against the rule library of the run's tiling flags: a table baked for
//! another tiling, or a damaged or truncated file, is refused with its name and the problem.
//! A name wins over a file of the same name: write `./step` for the file.

use std::path::Path;

use anyhow::{Result, bail};
use clap::ValueEnum;
use trihex::lut::{OffsetLut, read_lut, shipped};
use trihex::sampling::{CentroidOffsets, OffsetTable, Transition};
use trihex::tiling::RuleLibrary;

/// `--transition`: how a parent's samples move between two columns of the table as the
/// density rises (`trihex::sampling::Transition`). Without the flag a run takes the table's
/// own (`trihex::sampling::Request::transition_with`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum TransitionArg {
    /// Every parent at the same mix of its two columns (the authors' rule).
    Blend,
    /// Each parent passes from one column to the next near its own dither: fewer lattice
    /// peaks between columns with a lattice-guarded table, more low-frequency power.
    PerParent,
    /// Every parent reads the upper column alone, the rank that column adds in some parents.
    Upper,
    /// Each parent on its own path through the table's baked before/after sets (`bake
    /// --paths`); a table without them: each parent wholly in one column, switching at its
    /// own dither.
    Paths,
}

impl TransitionArg {
    /// The `--transition` value that selects `transition`.
    pub fn name_of(transition: Transition) -> String {
        let arg = match transition {
            Transition::Blend => TransitionArg::Blend,
            Transition::PerParent => TransitionArg::PerParent,
            Transition::Upper => TransitionArg::Upper,
            Transition::Paths => TransitionArg::Paths,
        };
        arg.to_possible_value().expect("no value is skipped").get_name().to_string()
    }

    /// The library's rule.
    pub fn transition(self) -> Transition {
        match self {
            TransitionArg::Blend => Transition::Blend,
            TransitionArg::PerParent => Transition::PerParent,
            TransitionArg::Upper => Transition::Upper,
            TransitionArg::Paths => Transition::Paths,
        }
    }
}

/// The `--lut` value that selects no table.
pub const NONE: &str = "none";

/// The default `--lut`: the blue-noise table (on the default tiling, which it is baked for).
pub const DEFAULT: &str = "blue";

/// The table a run uses: `value` if one was given, else the default: [`DEFAULT`] on the
/// default tiling (the shipped tables are baked for it), `none` on any other.
pub fn chosen(value: Option<&str>, library: &RuleLibrary) -> String {
    match value {
        Some(v) => v.to_string(),
        None if shipped::load(DEFAULT, library).is_ok() => DEFAULT.to_string(),
        None => NONE.to_string(),
    }
}

/// The names a user can choose from: the shipped tables, then `none`.
pub fn choices() -> Vec<&'static str> {
    let mut names = shipped::names();
    names.push(NONE);
    names
}

/// The default table's name on the default tiling: [`DEFAULT`] if it ships, else `none`.
pub fn default_name() -> &'static str {
    if shipped::about(DEFAULT).is_some() { DEFAULT } else { NONE }
}

/// True if `value` selects no table (`none`, any case, surrounding spaces ignored).
pub fn is_none(value: &str) -> bool {
    value.trim().eq_ignore_ascii_case(NONE)
}

/// A table `value` selects: a shipped one (decoded once per process) or a file's.
enum Selected {
    Shipped(&'static OffsetLut),
    File(Box<OffsetLut>),
}

impl Selected {
    fn lut(&self) -> &OffsetLut {
        match self {
            Selected::Shipped(lut) => lut,
            Selected::File(lut) => lut,
        }
    }
}

/// The table `value` selects for `library`, `None` for `none` (module docs). Errors name the
/// flag, the value and the problem: a missing file, a file that is not a table, a damaged or
/// truncated one (checksum/length), or one baked for another tiling.
fn select(value: &str, library: &RuleLibrary) -> Result<Option<Selected>> {
    if is_none(value) {
        return Ok(None);
    }
    if shipped::about(value).is_some() {
        return match shipped::load(value, library) {
            Ok(table) => Ok(Some(Selected::Shipped(table))),
            Err(e) => bail!("--lut {value}: {e}"),
        };
    }
    let path = Path::new(value);
    if !path.is_file() {
        if path.is_dir() {
            bail!("--lut {value}: is a folder, not a table file");
        }
        bail!(
            "--lut {value}: no such table file (give {}, `none` or a .thl file from `trihex bake`)",
            shipped::names().join(", ")
        );
    }
    match read_lut(path, library) {
        Ok(lut) => Ok(Some(Selected::File(Box::new(lut)))),
        // The I/O variant already names the path.
        Err(e @ trihex::lut::LutFileError::Io { .. }) => bail!("--lut: {e}"),
        Err(e) => bail!("--lut {value}: {e}"),
    }
}

/// The offset table `value` selects for `library` (module docs): the centroid table for
/// `none`. Errors as [`select`]'s: they name the flag, the value and the problem.
pub fn resolve(value: &str, library: &RuleLibrary) -> Result<Box<dyn OffsetTable>> {
    Ok(match select(value, library)? {
        None => Box::new(CentroidOffsets::new(library)),
        Some(Selected::Shipped(table)) => Box::new(table),
        Some(Selected::File(lut)) => lut,
    })
}

/// The spectrum target (the `bake --target` text, from its metadata) of the table `value`
/// selects for `library`; `None` for `none`. Errors as [`resolve`]'s.
pub fn baked_target(value: &str, library: &RuleLibrary) -> Result<Option<String>> {
    Ok(select(value, library)?.map(|s| s.lut().meta().target.clone()))
}

/// The step edge ν0 (f/√N) of the table `value` selects for `library` when it was baked for a
/// step target (`step:NU0`, from its metadata); `None` for another target or `none`. Errors
/// as [`resolve`]'s.
pub fn step_nu0(value: &str, library: &RuleLibrary) -> Result<Option<f64>> {
    Ok(match baked_target(value, library)?.map(|t| trihex::optimize::Target::parse(&t)) {
        Some(Ok(trihex::optimize::Target::Step { nu0 })) => Some(nu0),
        _ => None,
    })
}

/// One line describing the table `value` selects (for reports and file metadata).
pub fn describe(value: &str) -> String {
    if is_none(value) {
        "none (tile centroids, no offset LUT)".to_string()
    } else if let Some(about) = shipped::about(value) {
        format!("shipped `{}`: {about}", value.trim().to_ascii_lowercase())
    } else {
        format!("file {value}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn none_and_missing_values() {
        let lib =
            trihex::tiling::library(trihex::tiling::LibraryKey { lambda: 7, polyhex: 3, regular: false })
                .expect("λ = 7 library");
        assert!(resolve("none", lib).is_ok());
        assert!(resolve(" NONE ", lib).is_ok());
        // The shipped tables are for the default tiling only.
        let e = resolve("step", lib).err().expect("λ = 7 is not the default tiling").to_string();
        assert!(e.contains("step") && e.contains("default tiling"), "{e}");
        let default = trihex::tiling::library(trihex::tiling::LibraryKey::default()).expect("default");
        assert_eq!(
            resolve(" Step ", default).expect("shipped").name(),
            resolve("step", default).unwrap().name()
        );
        // The default is blue on the default tiling, none on another (the control).
        assert_eq!(chosen(None, default), DEFAULT);
        assert_eq!(chosen(None, lib), NONE);
        assert_eq!(default_name(), "blue");
        assert_eq!(chosen(Some("step"), default), "step");
        let e = resolve("no/such/table.thl", lib).err().expect("missing file").to_string();
        assert!(e.contains("no/such/table.thl") && e.contains("no such table file"), "{e}");
    }
}

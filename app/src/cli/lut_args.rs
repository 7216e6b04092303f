//! `--lut VALUE`, shared by `sample` and `stipple`: which offset table moves each sample from
//! its tile's centroid (ALGORITHM.md §5).
//!
//! VALUE is `none` (no table: every sample at its tile's centroid, the
//! [`CentroidOffsets`] anchor) or the path of a table file (`.thl`, written by `trihex bake`).
//! A file is read and validated against the rule library of the run's tiling flags: a table
//! baked for another tiling, or a damaged or truncated file, is refused with the file's name
//! and the problem. The names `blue` and `step` are reserved for shipped tables.

use std::path::Path;

use anyhow::{Result, bail};
use trihex::lut::read_lut;
use trihex::sampling::{CentroidOffsets, OffsetTable};
use trihex::tiling::RuleLibrary;

/// The `--lut` value that selects no table.
pub const NONE: &str = "none";

/// The names reserved for tables that will ship with trihex (not files).
const SHIPPED_NAMES: [&str; 2] = ["blue", "step"];

/// True if `value` selects no table (`none`, any case, surrounding spaces ignored).
pub fn is_none(value: &str) -> bool {
    value.trim().eq_ignore_ascii_case(NONE)
}

/// The offset table `value` selects for `library` (module docs). Errors name the flag, the
/// value and the problem: a missing file, a file that is not a table, a damaged or truncated
/// one (checksum/length), or one baked for another tiling.
pub fn resolve(value: &str, library: &RuleLibrary) -> Result<Box<dyn OffsetTable>> {
    if is_none(value) {
        return Ok(Box::new(CentroidOffsets::new(library)));
    }
    let path = Path::new(value);
    if !path.is_file() {
        let reserved = SHIPPED_NAMES.contains(&value.trim().to_ascii_lowercase().as_str());
        if reserved {
            bail!(
                "--lut {value}: the shipped table `{value}` is not available in this build; give `none` or a table file from `trihex bake`"
            );
        }
        if path.is_dir() {
            bail!("--lut {value}: is a folder, not a table file");
        }
        bail!("--lut {value}: no such table file (give `none` or a .thl file from `trihex bake`)");
    }
    match read_lut(path, library) {
        Ok(lut) => Ok(Box::new(lut)),
        // The I/O variant already names the path.
        Err(e @ trihex::lut::LutFileError::Io { .. }) => bail!("--lut: {e}"),
        Err(e) => bail!("--lut {value}: {e}"),
    }
}

/// One line describing the table `value` selects (for reports and file metadata).
pub fn describe(value: &str) -> String {
    if is_none(value) { "none (tile centroids, no offset LUT)".to_string() } else { format!("file {value}") }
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
        let e = resolve("blue", lib).err().expect("not shipped yet").to_string();
        assert!(e.contains("blue") && e.contains("not available"), "{e}");
        let e = resolve("no/such/table.thl", lib).err().expect("missing file").to_string();
        assert!(e.contains("no/such/table.thl") && e.contains("no such table file"), "{e}");
    }
}

//! The offset tables shipped with trihex, embedded in the library (`resources/lut/`).
//!
//! | name | file | target | key |
//! |---|---|---|---|
//! | `blue` | `blue.thl` | Gaussian blue noise, `gbn` | position |
//! | `step` | `step.thl` | step spectrum, `step:0.4` | shape |
//!
//! Each table is baked for the default tiling (λ = 37, trihexes m = 3,
//! shuffled borders) by `trihex bake`; `resources/lut/MANIFEST.md` records the commands, parameters, seeds, sizes
//! and checksums. A table is decoded and validated (magic, version, CRC-32,
//! the rule library's checksum, every index; its canonical form is the tests' to check) the
//! first time it is asked for, then kept for the life of the
//! process; a damaged table is refused with the reason, every time it is asked for.

use std::sync::OnceLock;

use super::file::{decode_embedded, library_checksum};
use super::table::OffsetLut;
use crate::tiling::RuleLibrary;
use crate::tiling::shipped::{LibraryKey, library};

/// One shipped table.
struct Shipped {
    /// The name users give (`--lut NAME`).
    name: &'static str,
    /// What it is for, one line.
    about: &'static str,
    /// The encoded file.
    bytes: &'static [u8],
    /// The decoded table, or why it could not be decoded.
    table: OnceLock<Result<OffsetLut, String>>,
}

static SHIPPED: [Shipped; 2] = [
    Shipped {
        name: "blue",
        about: "Gaussian blue noise (GBN, Ahmed et al. 2022), position key",
        bytes: include_bytes!("../../../resources/lut/blue.thl"),
        table: OnceLock::new(),
    },
    Shipped {
        name: "step",
        about: "step spectrum with cutoff ν0 = 0.4·√N (Heck et al. 2013), shape key",
        bytes: include_bytes!("../../../resources/lut/step.thl"),
        table: OnceLock::new(),
    },
];

/// Why a shipped table cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum ShippedError {
    /// No table of that name ships.
    #[error("no shipped table is called `{name}` (shipped: {})", names().join(", "))]
    Unknown {
        /// The name asked for.
        name: String,
    },
    /// The shipped tables are baked for the default tiling only.
    #[error(
        "the shipped table `{name}` is baked for the default tiling (λ = 37, m = 3, shuffled borders); bake one for this tiling with `trihex bake`"
    )]
    OtherTiling {
        /// The table's name.
        name: &'static str,
    },
    /// The embedded bytes do not decode (a damaged build).
    #[error("the shipped table `{name}` is damaged: {reason}")]
    Damaged {
        /// The table's name.
        name: &'static str,
        /// What is wrong with it (the decoder's message).
        reason: String,
    },
}

/// The names of the shipped tables.
pub fn names() -> Vec<&'static str> {
    SHIPPED.iter().map(|s| s.name).collect()
}

/// One line describing the shipped table `name`, if there is one.
pub fn about(name: &str) -> Option<&'static str> {
    find(name).map(|s| s.about)
}

/// The encoded file of the shipped table `name`, as embedded.
pub fn bytes(name: &str) -> Option<&'static [u8]> {
    find(name).map(|s| s.bytes)
}

/// The shipped table `name` (any case), decoded and validated on first use, for `library`,
/// which must be the default tiling's.
pub fn load(name: &str, library_in_use: &RuleLibrary) -> Result<&'static OffsetLut, ShippedError> {
    let (shipped, default) = shipped_for(name, library_in_use)?;
    let table =
        shipped.table.get_or_init(|| decode_embedded(default, shipped.bytes).map_err(|e| e.to_string()));
    table.as_ref().map_err(|reason| ShippedError::Damaged { name: shipped.name, reason: reason.clone() })
}

/// The shipped table `name` decoded now from the embedded bytes, not kept: what start-up
/// pays for it (`trihex bench --e2e`). [`load`] is the one to sample with.
pub fn decode_uncached(name: &str, library_in_use: &RuleLibrary) -> Result<OffsetLut, ShippedError> {
    let (shipped, default) = shipped_for(name, library_in_use)?;
    decode_embedded(default, shipped.bytes)
        .map_err(|e| ShippedError::Damaged { name: shipped.name, reason: e.to_string() })
}

/// The shipped table `name` and the default library it is baked for, if `library_in_use` is
/// that library.
fn shipped_for(
    name: &str,
    library_in_use: &RuleLibrary,
) -> Result<(&'static Shipped, &'static RuleLibrary), ShippedError> {
    let shipped = find(name).ok_or_else(|| ShippedError::Unknown { name: name.to_string() })?;
    let default =
        library(LibraryKey::default()).map_err(|_| ShippedError::OtherTiling { name: shipped.name })?;
    let same = std::ptr::eq(default, library_in_use)
        || (default.subdivision().lambda() == library_in_use.subdivision().lambda()
            && default.rules().len() == library_in_use.rules().len()
            && library_checksum(default) == library_checksum(library_in_use));
    if !same {
        return Err(ShippedError::OtherTiling { name: shipped.name });
    }
    Ok((shipped, default))
}

fn find(name: &str) -> Option<&'static Shipped> {
    let name = name.trim();
    SHIPPED.iter().find(|s| s.name.eq_ignore_ascii_case(name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_tables_decode_for_the_default_tiling_only() {
        let default = library(LibraryKey::default()).unwrap();
        for name in names() {
            let table = load(name, default).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(table.lambda(), 37, "{name}");
            assert!(about(name).is_some());
            // Stored in the current format, canonically (what `trihex bake` writes: version 4
            // with path sets, 3 without).
            let stored = bytes(name).unwrap();
            let version = if table.paths().is_some() { crate::lut::file::VERSION } else { 3 };
            assert_eq!(stored[8..12], version.to_le_bytes(), "{name}: format version");
            assert!(crate::lut::encode(default, table) == stored, "{name}: not canonical");
            // The start-up decoding skips the distinctness check; the full one takes the file too.
            let full = crate::lut::file::decode(default, stored).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert!(full == *table, "{name}: the full decoding differs");
        }
        // Controls: another tiling, an unknown name, and the bytes of a damaged copy.
        let other = library(LibraryKey { lambda: 19, ..LibraryKey::default() }).unwrap();
        assert!(matches!(load("step", other), Err(ShippedError::OtherTiling { .. })));
        assert!(matches!(load("pink", default), Err(ShippedError::Unknown { .. })));
        let mut damaged = bytes("step").unwrap().to_vec();
        let middle = damaged.len() / 2;
        damaged[middle] ^= 0x10;
        let damaged: &'static [u8] = Vec::leak(damaged);
        assert!(decode_embedded(default, damaged).is_err());
        assert!(crate::lut::file::decode(default, damaged).is_err());
    }
}

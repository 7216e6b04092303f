//! Offset-table files (`.thl`): an [`OffsetLut`] as a versioned little-endian binary file with
//! a checksum, tied to the rule library it was baked for.
//!
//! # Layout (format version 2)
//!
//! ```text
//! offset   size          field
//! 0        8             magic b"TRIHEXLT"
//! 8        4             format version (u32) = 2
//! 12       4             λ (u32)
//! 16       4             m, polyhex size (u32)
//! 20       4             S, shape count (u32)
//! 24       4             CRC-32 of the rule library's file encoding (library_file::encode)
//! 28       1             key design tag (0 shape, 1 position, 2 shape-rank)
//! 29       3             zero
//! 32       4             rows R (u32) = the design's row count for (S, λ)
//! 36       4             entries per row E (u32) = λ(λ−1)/2
//! 40       8             fixed-point steps per mean spacing (f64) = 128 (table::STEPS_PER_SPACING)
//! 48       8             bake seed (u64)
//! 56       4             metadata length M (u32, ≤ 65 536)
//! 60       M             metadata, UTF-8 "key=value" lines: target, optimizer, params, version
//! 60+M     4             distinct rows U (u32, 1 ≤ U ≤ R)
//! 64+M     4·R           per row, the index (u32 < U) of its content among the distinct rows
//! 64+M+4R  2·U·E         the distinct rows, in order of first use, each column 1 … λ−1,
//!                        rank < column: x i8, y i8 (steps of q_r from the start position,
//!                        see table::quantum)
//! end−4    4             CRC-32 (IEEE) of every byte before it
//! ```
//!
//! Rows with the same content are stored once: a fine key has many rows that its bake's
//! window saw too rarely to move from the coarser key's start (about a third of the
//! position-key rows of the shipped `blue`), and the format keeps them from taking space
//! twice. Version 1 (the same header, then the R rows themselves, no index) is still read.
//!
//! [`decode`] checks the magic, the version, the header against the library (λ, m, S and the
//! library checksum: a table baked for other rules is refused), the length the header calls
//! for (before allocating), the checksum, then the metadata and the row index (every index
//! in range, distinct rows numbered in order of first use, no two alike). The encoding is
//! canonical: decoding then encoding gives the same bytes.

use std::collections::{HashMap, HashSet};
use std::path::Path;

use super::key::KeyDesign;
use super::table::{LutMeta, OffsetLut, STEPS_PER_SPACING, TableError, entries_per_row};
use crate::tiling::RuleLibrary;
use crate::tiling::library_file::encode as encode_library;

/// Magic bytes opening a table file.
pub const MAGIC: &[u8; 8] = b"TRIHEXLT";
/// The format version this build writes.
pub const VERSION: u32 = 2;
/// The oldest format version this build reads (version 1: no row index).
pub const OLDEST_VERSION: u32 = 1;
/// Bytes before the metadata.
const HEADER: usize = 60;
/// Largest metadata block.
const MAX_META: usize = 1 << 16;

/// Why a table file was refused; each names the problem.
#[derive(Debug, thiserror::Error)]
pub enum LutFileError {
    /// The file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: std::io::Error,
    },
    /// Not a table file.
    #[error("not a trihex offset table (bad magic bytes)")]
    Magic,
    /// A format version this build does not read.
    #[error("offset table format version {found}, this build reads versions {OLDEST_VERSION} to {VERSION}")]
    Version {
        /// The file's version.
        found: u32,
    },
    /// Shorter or longer than its header says.
    #[error("offset table is {got} bytes, its header calls for {expected} (truncated or damaged)")]
    Length {
        /// Actual length.
        got: usize,
        /// Length the header implies.
        expected: usize,
    },
    /// The checksum does not match: the file is damaged.
    #[error("offset table checksum mismatch: stored {stored:08x}, computed {computed:08x} (damaged file)")]
    Checksum {
        /// Stored CRC-32.
        stored: u32,
        /// CRC-32 of the content.
        computed: u32,
    },
    /// Baked for another tiling.
    #[error("offset table was baked for another tiling: {field} is {found}, this library has {expected}")]
    Library {
        /// Which header field.
        field: &'static str,
        /// The file's value.
        found: u64,
        /// The library's value.
        expected: u64,
    },
    /// A header field out of range.
    #[error("offset table header field {field} = {value} is invalid")]
    Field {
        /// The field.
        field: &'static str,
        /// Its value.
        value: u64,
    },
    /// The metadata is not UTF-8 `key=value` lines.
    #[error("offset table metadata is damaged: {0}")]
    Meta(String),
    /// The offsets do not make a table.
    #[error(transparent)]
    Table(#[from] TableError),
}

/// The CRC-32 that ties a table to `library`.
pub fn library_checksum(library: &RuleLibrary) -> u32 {
    crc32fast::hash(&encode_library(library))
}

/// The file bytes of `lut`, baked for `library`.
pub fn encode(library: &RuleLibrary, lut: &OffsetLut) -> Vec<u8> {
    let meta = meta_text(lut.meta());
    let mut out = Vec::with_capacity(HEADER + meta.len() + lut.stored_bytes() + 4);
    out.extend_from_slice(MAGIC);
    let lambda = library.subdivision().lambda();
    for v in [VERSION, lambda, library.shapes().polyhexes().cell_count() as u32, library.rules().len() as u32]
    {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&library_checksum(library).to_le_bytes());
    out.extend_from_slice(&[lut.design().tag(), 0, 0, 0]);
    out.extend_from_slice(&(lut.rows() as u32).to_le_bytes());
    out.extend_from_slice(&(entries_per_row(lambda as usize) as u32).to_le_bytes());
    out.extend_from_slice(&STEPS_PER_SPACING.to_le_bytes());
    out.extend_from_slice(&lut.meta().seed.to_le_bytes());
    out.extend_from_slice(&(meta.len() as u32).to_le_bytes());
    out.extend_from_slice(meta.as_bytes());
    let (index, distinct) = distinct_rows(lut.fixed(), entries_per_row(lambda as usize));
    out.extend_from_slice(&(distinct.len() as u32).to_le_bytes());
    for i in index {
        out.extend_from_slice(&i.to_le_bytes());
    }
    for row in distinct {
        for v in row {
            out.extend_from_slice(&[v[0] as u8, v[1] as u8]);
        }
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Decodes and validates a table for `library` (module docs).
pub fn decode(library: &RuleLibrary, bytes: &[u8]) -> Result<OffsetLut, LutFileError> {
    if bytes.len() < 8 || &bytes[..8] != MAGIC {
        return Err(LutFileError::Magic);
    }
    if bytes.len() < HEADER + 4 {
        return Err(LutFileError::Length { got: bytes.len(), expected: HEADER + 4 });
    }
    let u32_at = |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes"));
    let u64_at = |o: usize| u64::from_le_bytes(bytes[o..o + 8].try_into().expect("8 bytes"));
    let version = u32_at(8);
    if !(OLDEST_VERSION..=VERSION).contains(&version) {
        return Err(LutFileError::Version { found: version });
    }
    let lambda = library.subdivision().lambda();
    let checks = [
        ("λ", u32_at(12), lambda),
        ("m", u32_at(16), library.shapes().polyhexes().cell_count() as u32),
        ("shape count", u32_at(20), library.rules().len() as u32),
        ("library checksum", u32_at(24), library_checksum(library)),
    ];
    for (field, found, expected) in checks {
        if found != expected {
            return Err(LutFileError::Library { field, found: found.into(), expected: expected.into() });
        }
    }
    let design = KeyDesign::from_tag(bytes[28])
        .ok_or(LutFileError::Field { field: "key design", value: bytes[28].into() })?;
    if bytes[29..32] != [0, 0, 0] {
        return Err(LutFileError::Field { field: "padding", value: u64::from(u32_at(28) >> 8) });
    }
    let rows = design.rows(library.rules().len(), lambda as usize);
    let per_row = entries_per_row(lambda as usize);
    if u32_at(32) as usize != rows {
        return Err(LutFileError::Field { field: "rows", value: u32_at(32).into() });
    }
    if u32_at(36) as usize != per_row {
        return Err(LutFileError::Field { field: "entries per row", value: u32_at(36).into() });
    }
    if u64_at(40) != STEPS_PER_SPACING.to_bits() {
        return Err(LutFileError::Field { field: "steps per spacing (bits)", value: u64_at(40) });
    }
    let seed = u64_at(48);
    let meta_len = u32_at(56) as usize;
    if meta_len > MAX_META {
        return Err(LutFileError::Field { field: "metadata length", value: meta_len as u64 });
    }
    let body_start = HEADER + meta_len;
    // Version 1: the rows themselves; version 2: U, the row index, the distinct rows.
    let (index_start, distinct) = if version == 1 {
        (body_start, rows)
    } else {
        if bytes.len() < body_start + 4 {
            return Err(LutFileError::Length { got: bytes.len(), expected: body_start + 8 });
        }
        let distinct = u32_at(body_start) as usize;
        if distinct == 0 || distinct > rows {
            return Err(LutFileError::Field { field: "distinct rows", value: distinct as u64 });
        }
        (body_start + 4, distinct)
    };
    let rows_start = if version == 1 { index_start } else { index_start + 4 * rows };
    let expected = rows_start + 2 * distinct * per_row + 4;
    if bytes.len() != expected {
        return Err(LutFileError::Length { got: bytes.len(), expected });
    }
    let body = &bytes[..expected - 4];
    let stored = u32::from_le_bytes(bytes[expected - 4..].try_into().expect("4 bytes"));
    let computed = crc32fast::hash(body);
    if stored != computed {
        return Err(LutFileError::Checksum { stored, computed });
    }
    let text = std::str::from_utf8(&bytes[HEADER..HEADER + meta_len])
        .map_err(|e| LutFileError::Meta(format!("not UTF-8: {e}")))?;
    let mut meta = parse_meta(text)?;
    meta.seed = seed;
    let stored_rows: Vec<&[u8]> = bytes[rows_start..expected - 4].chunks_exact(2 * per_row).collect();
    let index: Vec<usize> = if version == 1 {
        (0..rows).collect()
    } else {
        let index: Vec<usize> = (0..rows).map(|r| u32_at(index_start + 4 * r) as usize).collect();
        check_row_index(&index, &stored_rows)?;
        index
    };
    let mut data = Vec::with_capacity(rows * per_row);
    for i in index {
        data.extend(stored_rows[i].chunks_exact(2).map(|c| [c[0] as i8, c[1] as i8]));
    }
    Ok(OffsetLut::from_fixed(library, design, data, meta)?)
}

/// The rows of `data` (`per_row` entries each) as an index per row into the distinct rows,
/// numbered in order of first use.
fn distinct_rows(data: &[[i8; 2]], per_row: usize) -> (Vec<u32>, Vec<&[[i8; 2]]>) {
    let mut seen: HashMap<&[[i8; 2]], u32> = HashMap::new();
    let mut distinct = Vec::new();
    let index = data
        .chunks_exact(per_row)
        .map(|row| {
            *seen.entry(row).or_insert_with(|| {
                distinct.push(row);
                distinct.len() as u32 - 1
            })
        })
        .collect();
    (index, distinct)
}

/// Refuses a row index that [`distinct_rows`] would not have written: an index out of
/// range, distinct rows not numbered in order of first use, or two distinct rows alike.
fn check_row_index(index: &[usize], stored: &[&[u8]]) -> Result<(), LutFileError> {
    let mut next = 0;
    for &i in index {
        if i > next || i >= stored.len() {
            return Err(LutFileError::Field { field: "row index", value: i as u64 });
        }
        if i == next {
            next += 1;
        }
    }
    if next != stored.len() {
        return Err(LutFileError::Field { field: "distinct rows (unused)", value: stored.len() as u64 });
    }
    let mut seen = HashSet::with_capacity(stored.len());
    if let Some(dup) = stored.iter().position(|row| !seen.insert(*row)) {
        return Err(LutFileError::Field { field: "distinct row (repeated)", value: dup as u64 });
    }
    Ok(())
}

/// Writes `lut` to `path` atomically (temporary name, then rename).
pub fn write_lut(path: &Path, library: &RuleLibrary, lut: &OffsetLut) -> Result<(), LutFileError> {
    let bytes = encode(library, lut);
    crate::atomic_write::write_atomically(path, |w| std::io::Write::write_all(w, &bytes))
        .map_err(|source| LutFileError::Io { path: path.display().to_string(), source })
}

/// Reads and validates the table at `path` for `library`.
pub fn read_lut(path: &Path, library: &RuleLibrary) -> Result<OffsetLut, LutFileError> {
    let bytes = std::fs::read(path)
        .map_err(|source| LutFileError::Io { path: path.display().to_string(), source })?;
    decode(library, &bytes)
}

/// The metadata lines (seed excluded: it has its own header field).
fn meta_text(meta: &LutMeta) -> String {
    let clean = |s: &str| s.replace(['\n', '\r'], " ");
    format!(
        "target={}\noptimizer={}\nparams={}\nversion={}\n",
        clean(&meta.target),
        clean(&meta.optimizer),
        clean(&meta.params),
        clean(&meta.version)
    )
}

/// Parses [`meta_text`]'s lines: exactly the four keys, in order.
fn parse_meta(text: &str) -> Result<LutMeta, LutFileError> {
    let mut lines = text.split_terminator('\n');
    let mut field = |key: &str| -> Result<String, LutFileError> {
        let line = lines.next().ok_or_else(|| LutFileError::Meta(format!("missing {key}")))?;
        line.strip_prefix(key)
            .and_then(|rest| rest.strip_prefix('='))
            .map(str::to_string)
            .ok_or_else(|| LutFileError::Meta(format!("expected {key}=…, found {line:?}")))
    };
    let meta = LutMeta {
        target: field("target")?,
        optimizer: field("optimizer")?,
        params: field("params")?,
        version: field("version")?,
        seed: 0,
    };
    if lines.next().is_some() {
        return Err(LutFileError::Meta("extra lines".into()));
    }
    Ok(meta)
}

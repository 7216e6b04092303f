//! Offset-table files (`.thl`): an [`OffsetLut`] as a versioned little-endian binary file with
//! a checksum, tied to the rule library it was baked for.
//!
//! # Layout (format version 3)
//!
//! ```text
//! offset   size          field
//! 0        8             magic b"TRIHEXLT"
//! 8        4             format version (u32) = 3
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
//! 60+M     …             per column c = 1 … λ−1, one section:
//!            4             distinct segments U_c (u32, 1 ≤ U_c ≤ R)
//!            w·R           per row, the index (< U_c) of its column-c segment among the
//!                          distinct ones; w = 2 (u16) if U_c ≤ 65 536, else 4 (u32)
//!            2·c·U_c       the distinct segments, in order of first use: c entries
//!                          (ranks 0 … c−1), each x i8, y i8 (steps of q_c from the start
//!                          position, see table::quantum)
//! (version 4 only: the path sets of [`super::paths`])
//!          4             B_to: the last upper column with before sets (u32, 0 or 2 … A_to)
//!          4             A_to: the last upper column with after sets (u32, 0 or 2 … λ−1)
//!          …             per upper column c = 2 … A_to: B_c's section if c ≤ B_to (segments
//!                        of c−1 entries, q_{c−1} steps from column c−1's start), then A_c's
//!                        (segments of c entries, q_c steps from the child's centroid), each
//!                        laid out as a column's section above
//! end−4    4             CRC-32 (IEEE) of every byte before it
//! ```
//!
//! A table without path sets is written as version 3, one with them as version 4.
//!
//! A row's column-c segment (the offsets of the c children of a parent in rank range c) is
//! stored once however many rows share it. A fine key has many rows whose low or high
//! columns its bake's window saw too rarely to move from the coarser key's start, and
//! rows whose columns differ only in part: per column, the shipped `blue`'s 15 059 rows
//! have 9 136 … 14 867 distinct segments, and the file is 14.4 MB where whole distinct rows
//! (version 2) took 20.1 MB.
//!
//! Older versions are still read: version 1 has the R rows themselves after the metadata
//! (E entries each, column-major triangle as above); version 2 has U (distinct rows,
//! u32), the row index (u32 per row) and the U distinct rows.
//!
//! [`decode`] checks the magic, the version, the header against the library (λ, m, S and the
//! library checksum: a table baked for other rules is refused), the length the header and
//! the section counts call for (before allocating), the checksum, then the metadata and every
//! index (in range, distinct content numbered in order of first use, no two alike). The
//! encoding is canonical: decoding then encoding gives the same bytes.
//!
//! The decoded table keeps the sections as they are ([`super::segments`]): a file read at
//! run time is copied once, an embedded one ([`decode_embedded`]) is read in place, its
//! canonical form left to the tests (only the indices' range is checked at start-up).

use std::collections::HashSet;
use std::path::Path;

use super::key::KeyDesign;
use super::paths::Paths;
use super::segments::{Canonical, Segments, SegmentsError, index_width};
use super::table::{LutMeta, OffsetLut, STEPS_PER_SPACING, TableError, entries_per_row};
use crate::tiling::RuleLibrary;
use crate::tiling::library_file::encode as encode_library;

/// Magic bytes opening a table file.
pub const MAGIC: &[u8; 8] = b"TRIHEXLT";
/// The newest format version this build writes (a table with path sets; one without is
/// written as version 3).
pub const VERSION: u32 = 4;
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
    let lambda = library.subdivision().lambda();
    let per_row = entries_per_row(lambda as usize);
    let mut out = Vec::with_capacity(HEADER + meta.len() + lut.stored_bytes() + 4);
    out.extend_from_slice(MAGIC);
    let version = if lut.paths().is_some() { VERSION } else { 3 };
    for v in [version, lambda, library.shapes().polyhexes().cell_count() as u32, library.rules().len() as u32]
    {
        out.extend_from_slice(&v.to_le_bytes());
    }
    out.extend_from_slice(&library_checksum(library).to_le_bytes());
    out.extend_from_slice(&[lut.design().tag(), 0, 0, 0]);
    out.extend_from_slice(&(lut.rows() as u32).to_le_bytes());
    out.extend_from_slice(&(per_row as u32).to_le_bytes());
    out.extend_from_slice(&STEPS_PER_SPACING.to_le_bytes());
    out.extend_from_slice(&lut.meta().seed.to_le_bytes());
    out.extend_from_slice(&(meta.len() as u32).to_le_bytes());
    out.extend_from_slice(meta.as_bytes());
    // The stored sections as they are (canonical: built by `Segments::from_rows`, or decoded).
    let columns = lut.columns();
    (0..columns.sets()).for_each(|s| out.extend_from_slice(columns.section(s)));
    if let Some(paths) = lut.paths() {
        out.extend_from_slice(&(paths.before_to() as u32).to_le_bytes());
        out.extend_from_slice(&(paths.after_to() as u32).to_le_bytes());
        let sets = paths.stored();
        (0..sets.sets()).for_each(|s| out.extend_from_slice(sets.section(s)));
    }
    let crc = crc32fast::hash(&out);
    out.extend_from_slice(&crc.to_le_bytes());
    out
}

/// Where a file's offsets lie, by format version: its structure, read before the checksum
/// is checked (every count bounded, every extent inside the file).
enum Layout {
    /// Version 1: the rows themselves, from this offset.
    Rows(usize),
    /// Version 2: the row index (u32 per row) at `index`, then `distinct` whole rows.
    DistinctRows { index: usize, distinct: usize },
    /// Versions 3 and 4: one section per column 1 … λ − 1, then (version 4) the path sets'
    /// bounds (B_to, A_to) and sections.
    Columns(Vec<Section>, Option<((usize, usize), Vec<Section>)>),
}

/// One column's (or path set's) part of a version-3 or 4 file.
struct Section {
    /// Entries per segment (a column c: c).
    column: usize,
    /// Where it starts (its count of distinct segments).
    at: usize,
}

/// Reads the layout of the body that starts at `start` and the offset of the checksum that
/// should follow it, refusing counts out of range and extents past the file's end.
fn layout(
    bytes: &[u8],
    version: u32,
    start: usize,
    rows: usize,
    lambda: usize,
) -> Result<(Layout, usize), LutFileError> {
    let per_row = entries_per_row(lambda);
    // The count at `at` (u32) and the bytes that must follow it, or the file is short.
    let count_at = |at: usize| -> Result<usize, LutFileError> {
        if bytes.len() < at + 8 {
            return Err(LutFileError::Length { got: bytes.len(), expected: at + 8 });
        }
        Ok(u32::from_le_bytes(bytes[at..at + 4].try_into().expect("4 bytes")) as usize)
    };
    match version {
        1 => Ok((Layout::Rows(start), start + 2 * rows * per_row)),
        2 => {
            let distinct = count_at(start)?;
            if distinct == 0 || distinct > rows {
                return Err(LutFileError::Field { field: "distinct rows", value: distinct as u64 });
            }
            let end = start + 4 + 4 * rows + 2 * distinct * per_row;
            Ok((Layout::DistinctRows { index: start + 4, distinct }, end))
        }
        _ => {
            let mut at = start;
            let read = |at: &mut usize,
                        lengths: &mut dyn Iterator<Item = usize>|
             -> Result<Vec<Section>, LutFileError> {
                let mut sections = Vec::new();
                for column in lengths {
                    let at = &mut *at;
                    let distinct = count_at(*at)?;
                    if distinct == 0 || distinct > rows {
                        return Err(LutFileError::Field {
                            field: "distinct segments",
                            value: distinct as u64,
                        });
                    }
                    sections.push(Section { column, at: *at });
                    *at += 4 + index_width(distinct) * rows + 2 * column * distinct;
                }
                Ok(sections)
            };
            let sections = read(&mut at, &mut (1..lambda))?;
            let paths = if version >= 4 {
                if bytes.len() < at + 12 {
                    return Err(LutFileError::Length { got: bytes.len(), expected: at + 12 });
                }
                let word =
                    |o: usize| u32::from_le_bytes(bytes[o..o + 4].try_into().expect("4 bytes")) as usize;
                let (before_to, after_to) = (word(at), word(at + 4));
                Paths::check_bounds(before_to, after_to, lambda)
                    .map_err(|_| LutFileError::Field { field: "path set bounds", value: after_to as u64 })?;
                at += 8;
                let lengths = Paths::segments(before_to, after_to);
                let sections = read(&mut at, &mut lengths.iter().map(|&(_, len)| len))?;
                Some(((before_to, after_to), sections))
            } else {
                None
            };
            Ok((Layout::Columns(sections, paths), at))
        }
    }
}

/// Decodes and validates a table for `library` (module docs); the table holds a copy of the
/// file's sections.
pub fn decode(library: &RuleLibrary, bytes: &[u8]) -> Result<OffsetLut, LutFileError> {
    decode_checked(library, Source::Read(bytes), Canonical::Checked)
}

/// [`decode`] of a table embedded in this build ([`super::shipped`]), read in place (its
/// sections are not copied), without the check that no two distinct segments are alike (the
/// encoding's canonical form, a hash of every segment), which the tests make. Every check
/// that keeps the table sound (header, lengths, checksum, every index in range) still runs.
pub(crate) fn decode_embedded(
    library: &RuleLibrary,
    bytes: &'static [u8],
) -> Result<OffsetLut, LutFileError> {
    decode_checked(library, Source::Embedded(bytes), Canonical::Trusted)
}

/// Where [`decode_checked`]'s bytes come from: kept in place, or read (and copied).
#[derive(Clone, Copy)]
enum Source<'a> {
    Embedded(&'static [u8]),
    Read(&'a [u8]),
}

impl Source<'_> {
    fn bytes(&self) -> &[u8] {
        match *self {
            Source::Embedded(b) => b,
            Source::Read(b) => b,
        }
    }

    /// The sets of segments of `lens` entries whose sections follow each other from `start`.
    fn segments(
        &self,
        start: usize,
        rows: usize,
        lens: &[usize],
        canonical: Canonical,
    ) -> Result<Segments, LutFileError> {
        let parsed = match *self {
            Source::Embedded(b) => Segments::parse_static(b, start, rows, lens, canonical),
            Source::Read(b) => Segments::parse_copied(b, start, rows, lens, canonical),
        };
        parsed.map(|(segments, _)| segments).map_err(|e| match e {
            SegmentsError::Length { got, expected } => LutFileError::Length { got, expected },
            SegmentsError::Field { field, value } => LutFileError::Field { field, value },
        })
    }
}

/// [`decode`], the canonical form checked as `canonical` says.
fn decode_checked(
    library: &RuleLibrary,
    source: Source<'_>,
    canonical: Canonical,
) -> Result<OffsetLut, LutFileError> {
    let bytes = source.bytes();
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
    let lambda = lambda as usize;
    let rows = design.rows(library.rules().len(), lambda);
    let per_row = entries_per_row(lambda);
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
    let (layout, end) = layout(bytes, version, HEADER + meta_len, rows, lambda)?;
    if bytes.len() != end + 4 {
        return Err(LutFileError::Length { got: bytes.len(), expected: end + 4 });
    }
    let stored = u32::from_le_bytes(bytes[end..].try_into().expect("4 bytes"));
    let computed = crc32fast::hash(&bytes[..end]);
    if stored != computed {
        return Err(LutFileError::Checksum { stored, computed });
    }
    let text = std::str::from_utf8(&bytes[HEADER..HEADER + meta_len])
        .map_err(|e| LutFileError::Meta(format!("not UTF-8: {e}")))?;
    let mut meta = parse_meta(text)?;
    meta.seed = seed;
    let pairs = |b: &[u8]| b.chunks_exact(2).map(|c| [c[0] as i8, c[1] as i8]).collect::<Vec<_>>();
    let data = match layout {
        Layout::Rows(at) => pairs(&bytes[at..end]),
        Layout::DistinctRows { index, distinct } => {
            let rows_at = index + 4 * rows;
            let stored: Vec<&[u8]> =
                bytes[rows_at..rows_at + 2 * distinct * per_row].chunks_exact(2 * per_row).collect();
            let index: Vec<usize> = (0..rows).map(|r| u32_at(index + 4 * r) as usize).collect();
            check_index(
                &index,
                &stored,
                ["row index", "distinct rows (unused)", "distinct row (repeated)"],
                canonical,
            )?;
            let stored: Vec<Vec<[i8; 2]>> = stored.iter().map(|row| pairs(row)).collect();
            index.iter().flat_map(|&i| stored[i].iter().copied()).collect()
        }
        Layout::Columns(sections, paths) => {
            let lens = |sections: &[Section]| sections.iter().map(|s| s.column).collect::<Vec<_>>();
            let columns = source.segments(sections[0].at, rows, &lens(&sections), canonical)?;
            let lut = OffsetLut::from_columns(library, design, columns, meta)?;
            return match paths {
                None => Ok(lut),
                Some(((before_to, after_to), sections)) if sections.is_empty() => {
                    let empty = Segments::from_rows(&[], rows, 0, &[]);
                    let paths = Paths::from_segments(before_to, after_to, lambda, empty)
                        .map_err(|e| LutFileError::Meta(e.to_string()))?;
                    Ok(lut.with_paths(paths)?)
                }
                Some(((before_to, after_to), sections)) => {
                    let sets = source.segments(sections[0].at, rows, &lens(&sections), canonical)?;
                    let paths = Paths::from_segments(before_to, after_to, lambda, sets)
                        .map_err(|e| LutFileError::Meta(e.to_string()))?;
                    Ok(lut.with_paths(paths)?)
                }
            };
        }
    };
    Ok(OffsetLut::from_fixed(library, design, data, meta)?)
}

/// Refuses an index that [`Segments::from_rows`] would not have written: an index out of range,
/// distinct content not numbered in order of first use, or two distinct items alike.
/// `fields` names, for the error, the index, an unused item and a repeated one.
fn check_index(
    index: &[usize],
    stored: &[&[u8]],
    fields: [&'static str; 3],
    canonical: Canonical,
) -> Result<(), LutFileError> {
    let mut next = 0;
    for &i in index {
        if i > next || i >= stored.len() {
            return Err(LutFileError::Field { field: fields[0], value: i as u64 });
        }
        if i == next {
            next += 1;
        }
    }
    if next != stored.len() {
        return Err(LutFileError::Field { field: fields[1], value: stored.len() as u64 });
    }
    if canonical == Canonical::Trusted {
        return Ok(());
    }
    let mut seen = HashSet::with_capacity(stored.len());
    if let Some(dup) = stored.iter().position(|item| !seen.insert(*item)) {
        return Err(LutFileError::Field { field: fields[2], value: dup as u64 });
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

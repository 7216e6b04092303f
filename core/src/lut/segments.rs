//! Segmented fixed-point storage: the layout of a table file's sections ([`super::file`],
//! formats 3 and 4), which the sampler reads in place.
//!
//! A *set* (one column of a table, or one path set) holds one segment of `len` fixed-point
//! entries per row. Its section is a u32 count U of distinct segments, then per row the index
//! (< U, u16 if U ≤ 65 536 else u32, little-endian) of that row's segment, then the U distinct
//! segments in order of first use (`len` pairs of i8 each). A row's entries are read through
//! its index: one dependent load more than a plain array, and the segments of consecutive
//! rows lie side by side, since first use follows the rows (docs/performance.md).
//!
//! Invariants: every index is below its set's U and numbered in order of first use (checked
//! when the bytes are parsed, so a lookup cannot leave the bytes); the storage is canonical,
//! so two stores hold the same entries exactly when their sections' bytes are equal.
//!
//! The bytes are the embedded file itself for the shipped tables (nothing is copied or
//! rearranged at start-up: loading is the file's checksum and this index check), or shared
//! bytes built from rows (a bake) or copied from a file read at run time.

use std::collections::{HashMap, HashSet};
use std::ops::Deref;
use std::sync::Arc;

/// The bytes a [`Segments`] reads: static (an embedded file) or shared (built or read).
#[derive(Clone)]
enum Bytes {
    Static(&'static [u8]),
    Shared(Arc<[u8]>),
}

impl Deref for Bytes {
    type Target = [u8];

    #[inline(always)]
    fn deref(&self) -> &[u8] {
        match self {
            Bytes::Static(b) => b,
            Bytes::Shared(b) => b,
        }
    }
}

/// Where one set's section lies in the bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Set {
    /// Entries per segment.
    len: usize,
    /// Where the section starts (its u32 count of distinct segments).
    at: usize,
    /// Where its index starts (`at` + 4).
    index: usize,
    /// Whether the index holds u32 (more than 65 536 distinct segments) rather than u16.
    wide: bool,
    /// Where its distinct segments start.
    segments: usize,
    /// Where its section ends.
    end: usize,
}

/// Why section bytes were refused; each names the problem (`field`: which part).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SegmentsError {
    /// A section runs past the end of the bytes.
    #[error("a section needs {expected} bytes, {got} are there (truncated or damaged)")]
    Length {
        /// Bytes available.
        got: usize,
        /// Bytes the section's counts call for.
        expected: usize,
    },
    /// A count or index out of range, or not the canonical form.
    #[error("offset table field {field} = {value} is invalid")]
    Field {
        /// Which field.
        field: &'static str,
        /// Its value.
        value: u64,
    },
}

/// Whether [`Segments::parse_static`] checks the canonical form (indices numbered in order of
/// first use, no two distinct segments alike: a hash of every segment), or trusts it (the
/// embedded tables, whose canonical form the tests check). The check that keeps lookups in
/// bounds (every index below its count) runs either way.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Canonical {
    /// Check it.
    Checked,
    /// Trust it.
    Trusted,
}

/// Bytes per index entry for `distinct` segments.
pub fn index_width(distinct: usize) -> usize {
    if distinct <= 1 << 16 { 2 } else { 4 }
}

/// Sets of segments over `rows` rows, read in place (module docs).
#[derive(Clone)]
pub struct Segments {
    bytes: Bytes,
    rows: usize,
    sets: Vec<Set>,
}

impl std::fmt::Debug for Segments {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Segments")
            .field("rows", &self.rows)
            .field("sets", &self.sets.len())
            .field("bytes", &self.stored_bytes())
            .finish()
    }
}

impl PartialEq for Segments {
    /// The same entries (the storage is canonical: the same section bytes).
    fn eq(&self, other: &Segments) -> bool {
        self.rows == other.rows
            && self.sets.len() == other.sets.len()
            && (0..self.sets.len()).all(|s| self.section(s) == other.section(s))
    }
}

impl Segments {
    /// The sets (first entry, entries) `sets` of each of the `rows` rows of `data`
    /// (row-major, `per_row` entries a row), stored canonically.
    pub fn from_rows(data: &[[i8; 2]], rows: usize, per_row: usize, sets: &[(usize, usize)]) -> Segments {
        assert_eq!(data.len(), rows * per_row, "rows × entries");
        let mut out = Vec::new();
        for &(first, len) in sets {
            let (index, distinct) =
                first_use_index(data.chunks_exact(per_row).map(|row| &row[first..first + len]));
            out.extend_from_slice(&(distinct.len() as u32).to_le_bytes());
            if index_width(distinct.len()) == 2 {
                index.iter().for_each(|&i| out.extend_from_slice(&(i as u16).to_le_bytes()));
            } else {
                index.iter().for_each(|&i| out.extend_from_slice(&i.to_le_bytes()));
            }
            for v in distinct.into_iter().flatten() {
                out.extend_from_slice(&[v[0] as u8, v[1] as u8]);
            }
        }
        let lens: Vec<usize> = sets.iter().map(|&(_, len)| len).collect();
        let bytes = Bytes::Shared(Arc::from(out));
        let (sets, _) = layout(&bytes, 0, rows, &lens).expect("built sections are well formed");
        Segments { bytes, rows, sets }
    }

    /// The sets of segments of `lens` entries whose sections follow each other from `start`
    /// in `bytes` (an embedded file, read in place), and where the last one ends. Errors: a
    /// count out of range, a section past the end, an index [`Segments::from_rows`] would not
    /// have written (and, if `canonical` says so, two distinct segments alike).
    pub fn parse_static(
        bytes: &'static [u8],
        start: usize,
        rows: usize,
        lens: &[usize],
        canonical: Canonical,
    ) -> Result<(Segments, usize), SegmentsError> {
        Segments::parse(Bytes::Static(bytes), start, rows, lens, canonical)
    }

    /// [`Segments::parse_static`] of bytes read at run time (copied once into shared bytes).
    pub fn parse_copied(
        bytes: &[u8],
        start: usize,
        rows: usize,
        lens: &[usize],
        canonical: Canonical,
    ) -> Result<(Segments, usize), SegmentsError> {
        let (sets, end) = layout(bytes, start, rows, lens)?;
        let shared: Arc<[u8]> = Arc::from(&bytes[start..end]);
        let sets = sets
            .into_iter()
            .map(|s| Set {
                at: s.at - start,
                index: s.index - start,
                segments: s.segments - start,
                end: s.end - start,
                ..s
            })
            .collect();
        let segments = Segments { bytes: Bytes::Shared(shared), rows, sets };
        segments.check(canonical)?;
        Ok((segments, end))
    }

    fn parse(
        bytes: Bytes,
        start: usize,
        rows: usize,
        lens: &[usize],
        canonical: Canonical,
    ) -> Result<(Segments, usize), SegmentsError> {
        let (sets, end) = layout(&bytes, start, rows, lens)?;
        let segments = Segments { bytes, rows, sets };
        segments.check(canonical)?;
        Ok((segments, end))
    }

    /// Refuses an index out of range; and (`Checked`) one not numbered in order of first use,
    /// an unused segment, or two distinct segments alike (the canonical form).
    fn check(&self, canonical: Canonical) -> Result<(), SegmentsError> {
        for (s, set) in self.sets.iter().enumerate() {
            let distinct = self.distinct(s);
            if canonical == Canonical::Trusted {
                // In bounds is all a lookup needs: the largest index, one pass.
                let largest = (0..self.rows).map(|row| self.index(set, row)).max().unwrap_or(0);
                if largest >= distinct {
                    return Err(SegmentsError::Field { field: "segment index", value: largest as u64 });
                }
                continue;
            }
            let mut next = 0;
            for row in 0..self.rows {
                let i = self.index(set, row);
                if i > next || i >= distinct {
                    return Err(SegmentsError::Field { field: "segment index", value: i as u64 });
                }
                if i == next {
                    next += 1;
                }
            }
            if next != distinct {
                return Err(SegmentsError::Field {
                    field: "distinct segments (unused)",
                    value: distinct as u64,
                });
            }
            let mut seen = HashSet::with_capacity(distinct);
            let stored = &self.bytes[set.segments..set.end];
            if let Some(dup) = stored.chunks_exact((2 * set.len).max(1)).position(|item| !seen.insert(item)) {
                return Err(SegmentsError::Field { field: "distinct segment (repeated)", value: dup as u64 });
            }
        }
        Ok(())
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// Sets.
    pub fn sets(&self) -> usize {
        self.sets.len()
    }

    /// Entries per segment of set `set`.
    pub fn len(&self, set: usize) -> usize {
        self.sets[set].len
    }

    /// Whether there are no sets.
    pub fn is_empty(&self) -> bool {
        self.sets.is_empty()
    }

    /// Distinct segments of set `set`.
    pub fn distinct(&self, set: usize) -> usize {
        let at = self.sets[set].at;
        u32::from_le_bytes([self.bytes[at], self.bytes[at + 1], self.bytes[at + 2], self.bytes[at + 3]])
            as usize
    }

    /// The distinct segments of set `set`, one after the other (`len` entries each).
    pub fn distinct_entries(&self, set: usize) -> &[[i8; 2]] {
        let s = self.sets[set];
        bytemuck::cast_slice(&self.bytes[s.segments..s.end])
    }

    /// The section of set `set` as a file stores it (count, index, distinct segments).
    pub fn section(&self, set: usize) -> &[u8] {
        let s = self.sets[set];
        &self.bytes[s.at..s.end]
    }

    /// Bytes the sections take.
    pub fn stored_bytes(&self) -> usize {
        self.sets.iter().map(|s| s.end - s.at).sum()
    }

    #[inline(always)]
    fn index(&self, set: &Set, row: usize) -> usize {
        if set.wide {
            let at = set.index + 4 * row;
            let b = &self.bytes[at..at + 4];
            u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize
        } else {
            let at = set.index + 2 * row;
            let b = &self.bytes[at..at + 2];
            usize::from(u16::from_le_bytes([b[0], b[1]]))
        }
    }

    /// Row `row`'s segment of set `set`: its `len` entries.
    #[inline(always)]
    pub fn segment(&self, set: usize, row: usize) -> &[[i8; 2]] {
        let s = &self.sets[set];
        let start = s.segments + 2 * s.len * self.index(s, row);
        bytemuck::cast_slice(&self.bytes[start..start + 2 * s.len])
    }
}

/// The sets whose sections follow each other from `start`, and where the last ends.
fn layout(
    bytes: &[u8],
    start: usize,
    rows: usize,
    lens: &[usize],
) -> Result<(Vec<Set>, usize), SegmentsError> {
    let mut at = start;
    let mut sets = Vec::with_capacity(lens.len());
    for &len in lens {
        if bytes.len() < at + 4 {
            return Err(SegmentsError::Length { got: bytes.len(), expected: at + 4 });
        }
        let distinct = u32::from_le_bytes([bytes[at], bytes[at + 1], bytes[at + 2], bytes[at + 3]]) as usize;
        if distinct == 0 || distinct > rows.max(1) {
            return Err(SegmentsError::Field { field: "distinct segments", value: distinct as u64 });
        }
        let width = index_width(distinct);
        let segments = at + 4 + width * rows;
        let end = segments + 2 * len * distinct;
        if bytes.len() < end {
            return Err(SegmentsError::Length { got: bytes.len(), expected: end });
        }
        sets.push(Set { len, at, index: at + 4, wide: width == 4, segments, end });
        at = end;
    }
    Ok((sets, at))
}

/// `items` as an index per item into the distinct ones, numbered in order of first use.
fn first_use_index<'a>(items: impl Iterator<Item = &'a [[i8; 2]]>) -> (Vec<u32>, Vec<&'a [[i8; 2]]>) {
    let mut seen: HashMap<&[[i8; 2]], u32> = HashMap::new();
    let mut distinct = Vec::new();
    let index = items
        .map(|item| {
            *seen.entry(item).or_insert_with(|| {
                distinct.push(item);
                distinct.len() as u32 - 1
            })
        })
        .collect();
    (index, distinct)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows() -> (Vec<[i8; 2]>, usize) {
        // 5 rows of 1 + 2 entries: set 0 (one entry) repeats, set 1 (two) has 4 distinct.
        let data = vec![
            [1, 1],
            [2, 3],
            [4, 5], //
            [1, 1],
            [2, 3],
            [4, 5],
            [1, 1],
            [-2, 3],
            [4, 5],
            [1, 1],
            [2, 3],
            [4, -5],
            [1, 1],
            [7, 7],
            [7, 7],
        ];
        (data, 3)
    }

    #[test]
    fn segments_give_back_their_rows_and_store_each_distinct_segment_once() {
        let (data, per_row) = rows();
        let s = Segments::from_rows(&data, 5, per_row, &[(0, 1), (1, 2)]);
        assert_eq!((s.rows(), s.sets(), s.distinct(0), s.distinct(1)), (5, 2, 1, 4));
        for (row, entries) in data.chunks_exact(per_row).enumerate() {
            assert_eq!(s.segment(0, row), &entries[..1]);
            assert_eq!(s.segment(1, row), &entries[1..]);
        }
        // Sections: count, u16 index per row, segments.
        assert_eq!(s.section(0).len(), 4 + 2 * 5 + 2);
        assert_eq!(s.section(1).len(), 4 + 2 * 5 + 4 * 4);
        assert_eq!(s.stored_bytes(), s.section(0).len() + s.section(1).len());
        // Parsed back from a file's bytes (after a 3-byte header), the same entries.
        let mut file = vec![9, 9, 9];
        file.extend_from_slice(s.section(0));
        file.extend_from_slice(s.section(1));
        let (back, end) = Segments::parse_copied(&file, 3, 5, &[1, 2], Canonical::Checked).unwrap();
        assert_eq!((back == s, end), (true, file.len()));
        // A control: one entry changed is another store.
        let mut other = data.clone();
        other[14] = [7, 6];
        assert!(Segments::from_rows(&other, 5, per_row, &[(0, 1), (1, 2)]) != s);
    }

    #[test]
    fn damaged_sections_are_refused_by_name() {
        let (data, per_row) = rows();
        let s = Segments::from_rows(&data, 5, per_row, &[(0, 1), (1, 2)]);
        let file: Vec<u8> = [s.section(0), s.section(1)].concat();
        let parse = |b: &[u8], canonical| Segments::parse_copied(b, 0, 5, &[1, 2], canonical).map(|_| ());
        assert!(parse(&file, Canonical::Checked).is_ok());
        // Truncated.
        assert!(matches!(
            parse(&file[..file.len() - 1], Canonical::Trusted),
            Err(SegmentsError::Length { .. })
        ));
        // An index out of range (row 0 of set 1 points at segment 9).
        let mut bad = file.clone();
        let set1 = s.section(0).len();
        bad[set1 + 4] = 9;
        let field = |r: Result<(), SegmentsError>| match r {
            Err(SegmentsError::Field { field, .. }) => field,
            other => panic!("{other:?}"),
        };
        assert_eq!(field(parse(&bad, Canonical::Trusted)), "segment index");
        // Zero distinct segments.
        let mut bad = file.clone();
        bad[..4].copy_from_slice(&0u32.to_le_bytes());
        assert_eq!(field(parse(&bad, Canonical::Trusted)), "distinct segments");
        // Two distinct segments alike: refused when checked, trusted otherwise.
        let mut bad = file.clone();
        let segs = set1 + 4 + 2 * 5;
        let (first, second) = (bad[segs..segs + 4].to_vec(), segs + 4);
        bad[second..second + 4].copy_from_slice(&first);
        assert_eq!(field(parse(&bad, Canonical::Checked)), "distinct segment (repeated)");
        assert!(parse(&bad, Canonical::Trusted).is_ok());
    }
}

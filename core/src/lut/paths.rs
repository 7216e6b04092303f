//! Before/after path sets: where a parent's children sit while its rank range passes between
//! two whole columns ([`crate::sampling::Transition::Paths`]).
//!
//! A parent with dither u (its rank in its own parent, [`crate::sampling::dither`]) at the
//! rank range ρ = c + t (0 < t < 1) emits its rank-c child only for t > u. Each parent's
//! children move on a path of their own:
//!
//! - t < u, before its rank-c child: its c children from column c (t = 0) to its *before* set
//!   B_{c+1} (t = u), linearly in t/u;
//! - t > u: its c + 1 children from its *after* set A_{c+1} (t = u) to column c + 1 (t = 1),
//!   linearly in (t − u)/(1 − u).
//!
//! At any t the parents are at different points of their paths, and the bake
//! ([`super::path_bake`]) optimizes B and A for the mixtures of parents before and after their
//! own passage that this produces, which two whole columns alone cannot serve: the shipped
//! `blue` at ρ = 1.5 has P_low 0.156 between its columns and 0.006 at them
//! (docs/quality-sweep.md). Whole rank ranges read the columns, untouched.
//!
//! Invariants: intervals (c, c + 1) for c + 1 = 2 … `after_to` have A (c + 1 entries), those
//! with c + 1 ≤ `before_to` ≤ `after_to` also B (c entries); the interval (λ − 1, λ), whose
//! upper column is derived, has none (`after_to` ≤ λ − 1). Intervals without a set read the
//! column instead (B = column c, A = column c + 1: per-parent passages of width 0). Entries
//! are fixed point as the columns' ([`super::table`]): B_{c+1} in q_c from column c's start
//! (the parent's centroid for c = 1), A_{c+1} in q_{c+1} from the child's centroid.

use super::segments::Segments;
use super::table::{quantum, to_fixed};
use crate::DVec2;
use crate::tiling::RuleLibrary;

/// The path sets of every row, one [`Segments`] set per B_c and A_c in file order
/// ([`Paths::segments`]).
#[derive(Clone, Debug, PartialEq)]
pub struct Paths {
    before_to: usize,
    after_to: usize,
    /// Per upper column c (index c, 0 … `after_to`): the set of B_c and of A_c
    /// (`usize::MAX` where there is none).
    before_set: Vec<usize>,
    after_set: Vec<usize>,
    segments: Segments,
}

/// Why path sets cannot be built.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum PathsError {
    /// The interval bounds are out of order or range.
    #[error(
        "path sets up to columns {before_to} (before) and {after_to} (after): expected 0 ≤ before ≤ after ≤ {max}, and both 0 or after ≥ 2"
    )]
    Bounds {
        /// Last upper column with B.
        before_to: usize,
        /// Last upper column with A.
        after_to: usize,
        /// λ − 1.
        max: usize,
    },
    /// The entry array has the wrong length.
    #[error("path sets have {got} entries, expected {expected}")]
    Length {
        /// Given.
        got: usize,
        /// Rows × entries per row.
        expected: usize,
    },
    /// An offset does not fit the fixed-point range.
    #[error("path set entry {index} = ({x}, {y}) is out of the stored range")]
    OutOfRange {
        /// Row-major index.
        index: usize,
        /// x, child-level lattice units.
        x: f64,
        /// y.
        y: f64,
    },
}

impl Paths {
    /// The sets' segments within a row, in storage (and file) order: (first entry, entries)
    /// of B_c (if c ≤ `before_to`), then A_c, for c = 2 … `after_to`.
    pub fn segments(before_to: usize, after_to: usize) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut at = 0;
        for c in 2..=after_to {
            if c <= before_to {
                out.push((at, c - 1));
                at += c - 1;
            }
            out.push((at, c));
            at += c;
        }
        out
    }

    /// Entries per row for B up to upper column `before_to` and A up to `after_to`.
    pub fn entries_per_row(before_to: usize, after_to: usize) -> usize {
        Paths::segments(before_to, after_to).last().map_or(0, |&(at, len)| at + len)
    }

    /// Checks the bounds for λ = `lambda`.
    pub fn check_bounds(before_to: usize, after_to: usize, lambda: usize) -> Result<(), PathsError> {
        let max = lambda - 1;
        if before_to > after_to || after_to > max || (after_to == 1) || (before_to == 1) {
            return Err(PathsError::Bounds { before_to, after_to, max });
        }
        Ok(())
    }

    /// The sets from fixed-point entries (rows × [`Paths::entries_per_row`], row-major).
    pub fn from_fixed(
        before_to: usize,
        after_to: usize,
        lambda: usize,
        rows: usize,
        data: Vec<[i8; 2]>,
    ) -> Result<Paths, PathsError> {
        Paths::check_bounds(before_to, after_to, lambda)?;
        let per_row = Paths::entries_per_row(before_to, after_to);
        if data.len() != rows * per_row {
            return Err(PathsError::Length { got: data.len(), expected: rows * per_row });
        }
        let segments = Segments::from_rows(&data, rows, per_row, &Paths::segments(before_to, after_to));
        Paths::from_segments(before_to, after_to, lambda, segments)
    }

    /// The sets stored in `segments`, one set per B_c and A_c in [`Paths::segments`]' order.
    /// Errors: bounds out of range, or another number of sets or segment lengths.
    pub fn from_segments(
        before_to: usize,
        after_to: usize,
        lambda: usize,
        segments: Segments,
    ) -> Result<Paths, PathsError> {
        Paths::check_bounds(before_to, after_to, lambda)?;
        let lens = Paths::segments(before_to, after_to);
        let expected = lens.iter().map(|&(_, len)| len).sum::<usize>() * segments.rows();
        let got = (0..segments.sets()).map(|s| segments.len(s)).sum::<usize>() * segments.rows();
        if segments.sets() != lens.len() || (0..lens.len()).any(|s| segments.len(s) != lens[s].1) {
            return Err(PathsError::Length { got, expected });
        }
        let (mut before_set, mut after_set) =
            (vec![usize::MAX; after_to + 1], vec![usize::MAX; after_to + 1]);
        let mut set = 0;
        for c in 2..=after_to {
            if c <= before_to {
                before_set[c] = set;
                set += 1;
            }
            after_set[c] = set;
            set += 1;
        }
        Ok(Paths { before_to, after_to, before_set, after_set, segments })
    }

    /// The sets from offsets in child-level lattice units: `before[c]` (rows × (c − 1), for
    /// upper columns c = 2 … `before_to`) and `after[c]` (rows × c, c = 2 … `after_to`), other
    /// indices empty. `anchors`: per row, column 1's start ([`super::table::column1_starts`]).
    pub fn from_offsets(
        library: &RuleLibrary,
        (before_to, after_to): (usize, usize),
        anchors: &[DVec2],
        before: &[Vec<DVec2>],
        after: &[Vec<DVec2>],
    ) -> Result<Paths, PathsError> {
        let lambda = library.subdivision().lambda() as usize;
        Paths::check_bounds(before_to, after_to, lambda)?;
        let rows = anchors.len();
        let mut data = Vec::with_capacity(rows * Paths::entries_per_row(before_to, after_to));
        for (row, &anchor) in anchors.iter().enumerate() {
            for c in 2..=after_to {
                if c <= before_to {
                    let q = quantum(library, c - 1);
                    let start = if c == 2 { anchor } else { DVec2::ZERO };
                    for &v in &before[c][row * (c - 1)..(row + 1) * (c - 1)] {
                        data.push(to_fixed((v - start) / q).ok_or(PathsError::OutOfRange {
                            index: data.len(),
                            x: v.x,
                            y: v.y,
                        })?);
                    }
                }
                let q = quantum(library, c);
                for &v in &after[c][row * c..(row + 1) * c] {
                    data.push(to_fixed(v / q).ok_or(PathsError::OutOfRange {
                        index: data.len(),
                        x: v.x,
                        y: v.y,
                    })?);
                }
            }
        }
        Paths::from_fixed(before_to, after_to, lambda, rows, data)
    }

    /// The last upper column with a before set (0: none).
    pub fn before_to(&self) -> usize {
        self.before_to
    }

    /// The last upper column with an after set (0: none).
    pub fn after_to(&self) -> usize {
        self.after_to
    }

    /// Entries per row.
    pub fn per_row(&self) -> usize {
        Paths::entries_per_row(self.before_to, self.after_to)
    }

    /// Rows.
    pub fn rows(&self) -> usize {
        self.segments.rows()
    }

    /// The stored sets ([`Segments`]), one per B_c and A_c in [`Paths::segments`]' order.
    pub fn stored(&self) -> &Segments {
        &self.segments
    }

    /// The fixed-point entries, row-major (rows × [`Paths::per_row`]).
    pub fn fixed(&self) -> Vec<[i8; 2]> {
        let mut out = Vec::with_capacity(self.rows() * self.per_row());
        for row in 0..self.rows() {
            (0..self.segments.sets()).for_each(|s| out.extend_from_slice(self.segments.segment(s, row)));
        }
        out
    }

    /// Whether upper column `c` has a before set.
    #[inline(always)]
    pub fn has_before(&self, c: usize) -> bool {
        c >= 2 && c <= self.before_to
    }

    /// Whether upper column `c` has an after set.
    #[inline(always)]
    pub fn has_after(&self, c: usize) -> bool {
        c >= 2 && c <= self.after_to
    }

    /// B_c of `row` (c − 1 entries, q_{c−1} steps from column c − 1's start).
    #[inline(always)]
    pub(super) fn before_run(&self, row: usize, c: usize) -> &[[i8; 2]] {
        self.segments.segment(self.before_set[c], row)
    }

    /// A_c of `row` (c entries, q_c steps from the child's centroid).
    #[inline(always)]
    pub(super) fn after_run(&self, row: usize, c: usize) -> &[[i8; 2]] {
        self.segments.segment(self.after_set[c], row)
    }

    /// Rank `rank` (< c − 1) of B_c of `row` in `quantum` (q_{c−1}) steps, before the start.
    #[inline(always)]
    pub(super) fn before(&self, row: usize, c: usize, rank: usize) -> [i8; 2] {
        self.before_run(row, c)[rank]
    }

    /// Rank `rank` (< c) of A_c of `row`, q_c steps from the child's centroid.
    #[inline(always)]
    pub(super) fn after(&self, row: usize, c: usize, rank: usize) -> [i8; 2] {
        self.after_run(row, c)[rank]
    }
}

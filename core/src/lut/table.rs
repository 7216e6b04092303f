//! The in-memory offset table: fixed-point offsets per row, rank-range column and rank,
//! stored as a table file stores them ([`super::segments`]: per column, each row's segment
//! of distinct segments through a row index), so a shipped table is read in place from the
//! embedded file and loading it is a checksum and an index check, not a rearrangement.
//! Within a column the segments of consecutive rows lie side by side (first use follows the
//! rows), so the siblings of one emitting tile, which read columns ⌊ρ⌋ and ⌊ρ⌋ + 1 of
//! consecutive rows (key design [`KeyDesign::Position`]), read nearby bytes.
//!
//! Column λ is derived, per parent shape, from the children's column 1; the parent's anchor
//! (column 1's start) per row. Units: entries are i8 pairs in q_r steps ([`quantum`]),
//! lookups return child-level lattice units.

use super::key::KeyDesign;
use super::paths::Paths;
use super::segments::Segments;
use crate::DVec2;
use crate::sampling::{
    CentroidOffsets, OffsetTable, ParentKey, Transition, between_columns, complex_mul, lerp,
};
use crate::tiling::{RuleLibrary, ShapeBounds, ShapeId};

/// Fixed-point steps per mean spacing of a column's points: a stored offset is an i8 pair
/// in units of q_r = spacing_r/128 (spacing_r = √(λ·m·(√3/2)/r) child-level lattice units, the
/// mean spacing of r points per parent), relative to its starting position (the child's
/// centroid; the parent's centroid for column 1), so it reaches ±127/128 of a spacing (an
/// optimized point that moved farther would have swapped places with a neighbour) and the
/// rounding (≤ 1/256 spacing per axis) is far below what a spectrum can see.
pub const STEPS_PER_SPACING: f64 = 128.0;

/// Largest stored step magnitude per axis.
pub const MAX_STEPS: f64 = 127.0;

/// The fixed-point unit q_r of column `column` (1 … λ − 1), child-level lattice units.
pub fn quantum(library: &RuleLibrary, column: usize) -> f64 {
    let lambda = f64::from(library.subdivision().lambda());
    let m = library.shapes().polyhexes().cell_count() as f64;
    (lambda * m * 3f64.sqrt() / 2.0 / column as f64).sqrt() / STEPS_PER_SPACING
}

/// Stored offsets per row: columns 1 … λ − 1, ranks below the column (a triangle).
pub fn entries_per_row(lambda: usize) -> usize {
    lambda * (lambda - 1) / 2
}

/// Index of (column, rank) in a row, column 1 … λ − 1, rank < column.
#[inline]
pub fn entry(column: usize, rank: usize) -> usize {
    column * (column - 1) / 2 + rank
}

/// What produced a table (recorded in its file).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LutMeta {
    /// The spectrum target, as given to `bake --target` (e.g. `gbn`, `step:0.5`).
    pub target: String,
    /// The optimizer and its parameters, one readable line.
    pub optimizer: String,
    /// The bake parameters (window sizes, rounds), one readable line.
    pub params: String,
    /// Root seed of the bake.
    pub seed: u64,
    /// The trihex version that baked it.
    pub version: String,
}

impl LutMeta {
    /// The sampler's transition the table was baked for: the last `transition=per-parent`,
    /// `transition=upper` or `transition=paths` in `params` ([`crate::lut::BakeParams::describe`]
    /// writes it only when not the default; a bake over a table appends its own), otherwise
    /// [`Transition::Blend`] (tables baked before the flag existed).
    pub fn transition(&self) -> Transition {
        // The last one recorded: a bake over a table appends its own.
        self.params
            .split_whitespace()
            .filter_map(|word| match word {
                "transition=per-parent" => Some(Transition::PerParent),
                "transition=upper" => Some(Transition::Upper),
                "transition=paths" => Some(Transition::Paths),
                _ => None,
            })
            .next_back()
            .unwrap_or(Transition::Blend)
    }
}

/// Why a table cannot be built from given offsets.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The offset array does not have rows × λ(λ−1)/2 entries.
    #[error("offset table has {got} entries, the key design needs {expected}")]
    Length {
        /// Entries given.
        got: usize,
        /// Entries needed.
        expected: usize,
    },
    /// A stored step outside ±127 (the fixed-point range).
    #[error("offset table holds the step {step}, outside the stored range ±127 (damaged table)")]
    Step {
        /// The step.
        step: i16,
    },
    /// An offset is not finite or does not fit the fixed-point range.
    #[error("offset ({x}, {y}) at entry {index} is not finite or farther than one spacing from its start")]
    OutOfRange {
        /// Entry index.
        index: usize,
        /// Its x, lattice units.
        x: f64,
        /// Its y, lattice units.
        y: f64,
    },
}

/// A baked offset table (see [`crate::sampling::offsets`] for what an offset is).
///
/// Invariant: column λ is not stored but derived from the children's column 1 (R_λ at level
/// k is R_1 at level k + 1), so a level transition moves no point.
#[derive(Clone, Debug, PartialEq)]
pub struct OffsetLut {
    design: KeyDesign,
    lambda: usize,
    rows: usize,
    /// Columns 1 … λ − 1: set c − 1 holds column c, a segment of c fixed-point offsets
    /// (x, y) per row from the start, in q_c.
    columns: Segments,
    /// Per column 0 … λ − 1: q_r (index 0 unused).
    quantum: Vec<f64>,
    /// Per row: the start of column 1 (the parent's centroid relative to its rank-0 child's).
    anchor: Vec<DVec2>,
    /// Per row: the index of the parent's shape, which alone fixes column λ.
    row_shape: Vec<u32>,
    /// shapes × λ: column λ of a parent of each shape, child-level lattice units.
    last: Vec<DVec2>,
    max_offset: f64,
    /// The before/after path sets ([`super::paths`]), if baked.
    paths: Option<Paths>,
    meta: LutMeta,
    name: String,
}

impl OffsetLut {
    /// The table of `library` from fixed-point offsets (rows × [`entries_per_row`], row-major).
    pub fn from_fixed(
        library: &RuleLibrary,
        design: KeyDesign,
        data: Vec<[i8; 2]>,
        meta: LutMeta,
    ) -> Result<OffsetLut, TableError> {
        let lambda = library.subdivision().lambda() as usize;
        let rows = design.rows(library.rules().len(), lambda);
        let per_row = entries_per_row(lambda);
        if data.len() != rows * per_row {
            return Err(TableError::Length { got: data.len(), expected: rows * per_row });
        }
        let sets: Vec<(usize, usize)> = (1..lambda).map(|c| (entry(c, 0), c)).collect();
        OffsetLut::from_columns(library, design, Segments::from_rows(&data, rows, per_row, &sets), meta)
    }

    /// The table of `library` whose columns 1 … λ − 1 are the sets of `columns` (set c − 1:
    /// segments of c entries, one per row of `design`). Errors: another shape of storage.
    pub fn from_columns(
        library: &RuleLibrary,
        design: KeyDesign,
        columns: Segments,
        meta: LutMeta,
    ) -> Result<OffsetLut, TableError> {
        let lambda = library.subdivision().lambda() as usize;
        let rows = design.rows(library.rules().len(), lambda);
        let expected = rows * entries_per_row(lambda);
        if columns.rows() != rows
            || columns.sets() != lambda - 1
            || (0..lambda - 1).any(|s| columns.len(s) != s + 1)
        {
            let got = (0..columns.sets()).map(|s| columns.len(s)).sum::<usize>() * columns.rows();
            return Err(TableError::Length { got, expected });
        }
        let quantum = (0..lambda).map(|c| if c == 0 { 0.0 } else { quantum(library, c) }).collect();
        let parents = design.parents(library);
        let anchor = column1_starts_of(library, &parents);
        let row_shape = parents.iter().map(|p| p.shape.index() as u32).collect();
        let mut lut = OffsetLut {
            design,
            lambda,
            rows,
            columns,
            quantum,
            anchor,
            row_shape,
            last: Vec::new(),
            max_offset: 0.0,
            paths: None,
            name: if meta.target.is_empty() { design.name().to_string() } else { meta.target.clone() },
            meta,
        };
        // The largest offset as the largest squared length (a square root is monotone, so
        // its root is the largest length; one root, not one per entry in a serial chain):
        // column 1 per row (its anchors differ by row), the others through the largest
        // integer norms of their distinct segments ([`LargestEntries`]), the operations of
        // `Run::offset`, so the same bits.
        LargestEntries::of(lut.columns.distinct_entries(0))?; // Column 1's steps in range.
        let mut max: f64 = (0..rows).map(|row| lut.entry(row, 1, 0).length_squared()).fold(0.0, f64::max);
        for column in 2..lambda {
            let largest = LargestEntries::of(lut.columns.distinct_entries(column - 1))?;
            max = max.max(largest.max_squared(lut.quantum[column]));
        }
        lut.last = derive_last_column(library, &lut);
        // Column λ of the shapes some row reads.
        let mut read = vec![false; library.rules().len()];
        lut.row_shape.iter().for_each(|&s| read[s as usize] = true);
        let last_max = lut
            .last
            .chunks_exact(lambda)
            .zip(&read)
            .filter(|(_, read)| **read)
            .flat_map(|(last, _)| last.iter().map(|v| v.length()))
            .fold(max.sqrt(), f64::max);
        lut.max_offset = last_max;
        Ok(lut)
    }

    /// The table of `library` from offsets in child-level lattice units (rounded to
    /// `QUANTUM`). Errors: a wrong length, a non-finite or too large offset.
    pub fn from_offsets(
        library: &RuleLibrary,
        design: KeyDesign,
        offsets: &[DVec2],
        meta: LutMeta,
    ) -> Result<OffsetLut, TableError> {
        let lambda = library.subdivision().lambda() as usize;
        let per_row = entries_per_row(lambda);
        let rows = design.rows(library.rules().len(), lambda);
        if offsets.len() != rows * per_row {
            return Err(TableError::Length { got: offsets.len(), expected: rows * per_row });
        }
        let starts = column1_starts(library, design);
        let mut data = vec![[0i8; 2]; offsets.len()];
        for (row, &anchor) in starts.iter().enumerate() {
            for column in 1..lambda {
                let q = quantum(library, column);
                for rank in 0..column {
                    let index = row * per_row + entry(column, rank);
                    let v = offsets[index];
                    let start = if column == 1 { anchor } else { DVec2::ZERO };
                    data[index] =
                        to_fixed((v - start) / q).ok_or(TableError::OutOfRange { index, x: v.x, y: v.y })?;
                }
            }
        }
        OffsetLut::from_fixed(library, design, data, meta)
    }

    /// The table with path sets `paths` for [`Transition::Paths`] (replacing any it had), its
    /// largest offset widened to theirs. Errors: `paths` has another row count.
    pub fn with_paths(mut self, paths: Paths) -> Result<OffsetLut, TableError> {
        let rows = self.rows();
        if paths.rows() != rows {
            return Err(TableError::Length { got: paths.rows(), expected: rows });
        }
        // B_2 per row (column 1's anchors), every other set through the largest integer
        // norms of its distinct segments ([`LargestEntries`]): the largest of
        // `each_path_entry`'s squared lengths.
        let mut max: f64 = 0.0;
        if paths.has_before(2) {
            max = (0..rows).map(|row| self.before_at(&paths, row, 2, 0).length_squared()).fold(max, f64::max);
        }
        let stored = paths.stored();
        let mut set = 0;
        for c in 2..=paths.after_to() {
            let measure = |set: usize, quantum: f64| {
                LargestEntries::of(stored.distinct_entries(set)).map(|l| l.max_squared(quantum))
            };
            if paths.has_before(c) {
                // B_2 (per row above) only has its steps' range checked.
                let step = measure(set, self.quantum[c - 1])?;
                if c > 2 {
                    max = max.max(step);
                }
                set += 1;
            }
            max = max.max(measure(set, self.quantum[c])?);
            set += 1;
        }
        self.paths = Some(paths);
        self.max_offset = self.max_offset.max(max.sqrt());
        Ok(self)
    }

    /// Every entry of `row`'s path sets, child-level lattice units (as the lookups read them).
    pub fn each_path_entry(&self, row: usize, mut f: impl FnMut(DVec2)) {
        let Some(paths) = &self.paths else { return };
        for c in 2..=paths.after_to() {
            if paths.has_before(c) {
                (0..c - 1).for_each(|rank| f(self.before_at(paths, row, c, rank)));
            }
            (0..c).for_each(|rank| f(from_fixed(paths.after(row, c, rank), self.quantum[c])));
        }
    }

    /// The path sets, if the table has them.
    pub fn paths(&self) -> Option<&Paths> {
        self.paths.as_ref()
    }

    /// Rank `rank` of the before set B_c of `row`, child-level lattice units.
    #[inline(always)]
    fn before_at(&self, paths: &Paths, row: usize, c: usize, rank: usize) -> DVec2 {
        let b = from_fixed(paths.before(row, c, rank), self.quantum[c - 1]);
        if c == 2 { b + self.anchor[row] } else { b }
    }

    /// The offset of `rank` of `row` at rank range `rho` for a parent of dither `u` under
    /// [`Transition::Paths`] ([`super::paths`]): on the parent's path through its before or
    /// after set where the table has one, else at [`Transition::column`]'s column.
    /// (Each read straight from the row, without [`Run`] or [`between_columns`]' dispatch:
    /// the same operations, so the same bits.)
    #[inline(always)]
    fn path_offset(&self, row: usize, rho: f64, u: f64, rank: usize) -> DVec2 {
        let lo = self.lower_column(rho);
        let t = rho - lo as f64;
        let c = lo + 1;
        if let Some(paths) = &self.paths
            && t > 0.0
        {
            if t < u {
                if rank < lo && paths.has_before(c) {
                    return lerp(self.entry(row, lo, rank), self.before_at(paths, row, c, rank), t / u);
                }
            } else if rank < c && paths.has_after(c) {
                let a = from_fixed(paths.after(row, c, rank), self.quantum[c]);
                return lerp(a, self.entry(row, c, rank), (t - u) / (1.0 - u));
            }
        }
        // Transition::Paths.column's whole column, which between_columns reads at rank + 1
        // at least: its rule on the `lo` and `t` found above (calling it would floor ρ a
        // second time per child, on the hot path).
        let column = if t > 0.0 && t >= u { c } else { lo };
        self.entry(row, column.max(rank + 1), rank)
    }

    /// [`Run::offset`] of `rank` < `column` in column `column` (1 … λ) of `row`, read straight
    /// from the table (the same operations, so the same bits).
    #[inline(always)]
    fn entry(&self, row: usize, column: usize, rank: usize) -> DVec2 {
        if column >= self.lambda {
            return self.last[self.row_shape[row] as usize * self.lambda + rank];
        }
        let a = from_fixed(self.segment(row, column)[rank], self.quantum[column]);
        if column == 1 { a + self.anchor[row] } else { a }
    }

    /// The key design.
    pub fn design(&self) -> KeyDesign {
        self.design
    }

    /// λ.
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The stored fixed-point offsets, row-major (rows × [`entries_per_row`], the order
    /// [`OffsetLut::from_fixed`] takes and files store).
    pub fn fixed(&self) -> Vec<[i8; 2]> {
        let mut out = Vec::with_capacity(self.rows * entries_per_row(self.lambda));
        for row in 0..self.rows() {
            for column in 1..self.lambda {
                out.extend_from_slice(self.segment(row, column));
            }
        }
        out
    }

    /// The stored columns ([`Segments`]: set c − 1 is column c).
    pub fn columns(&self) -> &Segments {
        &self.columns
    }

    /// Column `column`'s (1 … λ − 1) entries of `row`: ranks 0 … column − 1.
    #[inline(always)]
    fn segment(&self, row: usize, column: usize) -> &[[i8; 2]] {
        self.columns.segment(column - 1, row)
    }

    /// The stored offsets in child-level lattice units, row-major (columns 1 … λ − 1).
    pub fn offsets(&self) -> Vec<DVec2> {
        let mut out = Vec::with_capacity(self.rows * entries_per_row(self.lambda));
        for row in 0..self.rows() {
            for column in 1..self.lambda {
                for rank in 0..column {
                    out.push(self.row_offset(row, column, rank));
                }
            }
        }
        out
    }

    /// What baked it.
    pub fn meta(&self) -> &LutMeta {
        &self.meta
    }

    /// Bytes the columns take (each column's distinct segments and its row index, as a file
    /// stores them; see [`super::segments`]), path sets excluded.
    pub fn stored_bytes(&self) -> usize {
        self.columns.stored_bytes()
    }

    /// The offset of `row`, column 1 … λ (λ derived), `rank` < column.
    #[inline]
    pub fn row_offset(&self, row: usize, column: usize, rank: usize) -> DVec2 {
        self.run(row, column).offset(rank)
    }

    /// ⌊column⌋ within 1 … λ: the lower column of the pair a fractional `column` reads.
    /// (Through u32, whose saturating conversion is cheaper than usize's, and max/min, which
    /// unlike `clamp` do not check their bounds' order on every call.)
    #[inline(always)]
    fn lower_column(&self, column: f64) -> usize {
        (column as u32 as usize).max(1).min(self.lambda)
    }

    /// Columns `lo` and `lo` + 1 (at most λ) of `row`: all that ranks below ⌈column⌉ read,
    /// for a `column` whose [`OffsetLut::lower_column`] is `lo`.
    #[inline(always)]
    fn column_pair(&self, row: usize, lo: usize) -> (Run<'_>, Run<'_>) {
        (self.run(row, lo), self.run(row, (lo + 1).min(self.lambda)))
    }

    /// [`between_columns`] for `rank` of `row`, reading the columns of `pair` from it and any
    /// other column from the table.
    #[inline(always)]
    fn between(&self, row: usize, pair: &(Run<'_>, Run<'_>), column: f64, rank: usize) -> DVec2 {
        let (a, b) = pair;
        between_columns(
            column,
            rank as u32,
            #[inline(always)]
            |c| match c as usize {
                c if c == a.column => a.offset(rank),
                c if c == b.column => b.offset(rank),
                c => self.row_offset(row, c, rank),
            },
        )
    }

    /// Whether every rank up to `lo` at the fractional column `lo + frac` reads stored
    /// entries only (`frac` > 0 and `lo` + 1 < λ: neither column is the derived column λ):
    /// the common case, which [`StoredPair::offset`] answers without
    /// [`between_columns`]' dispatch.
    #[inline(always)]
    fn reads_stored(&self, lo: usize, frac: f64) -> bool {
        frac > 0.0 && lo + 1 < self.lambda
    }

    /// [`StoredPair::offset`] of `rank` ≤ `lo` for the row `row` at the fractional column
    /// `lo + frac`, computed from the table directly (the same operations, so the same bits):
    /// what a child at its own column reads.
    #[inline(always)]
    fn stored_between(&self, row: usize, lo: usize, rank: usize, frac: f64) -> DVec2 {
        let b = from_fixed(self.segment(row, lo + 1)[rank], self.quantum[lo + 1]);
        if rank == lo {
            return b;
        }
        let a = from_fixed(self.segment(row, lo)[rank], self.quantum[lo]);
        lerp(if lo == 1 { a + self.anchor[row] } else { a }, b, frac)
    }

    /// The stored columns `lo` and `lo` + 1 of `row`, for a fractional column `lo + frac`
    /// where [`OffsetLut::reads_stored`] holds.
    #[inline(always)]
    fn stored_pair(&self, row: usize, lo: usize) -> StoredPair<'_> {
        StoredPair {
            lo,
            a: self.segment(row, lo),
            b: self.segment(row, lo + 1),
            qa: self.quantum[lo],
            qb: self.quantum[lo + 1],
            anchor: (lo == 1).then(|| self.anchor[row]),
        }
    }

    /// Column `column` (1 … λ) of `row`.
    #[inline(always)]
    fn run(&self, row: usize, column: usize) -> Run<'_> {
        let entries = if column >= self.lambda {
            let start = self.row_shape[row] as usize * self.lambda;
            Entries::Derived(&self.last[start..start + self.lambda])
        } else {
            Entries::Stored {
                fixed: self.segment(row, column),
                quantum: self.quantum[column],
                anchor: (column == 1).then(|| self.anchor[row]),
            }
        };
        Run { column, entries }
    }
}

impl OffsetTable for OffsetLut {
    #[inline]
    fn offset(&self, parent: ParentKey, column: u32, rank: u32) -> DVec2 {
        self.row_offset(self.design.row(parent, self.lambda), column as usize, rank as usize)
    }

    /// [`crate::sampling::interpolated_offset`] of every rank in `out`, from one row (found
    /// once): two runs of adjacent entries, one per column, or one at a whole column (where
    /// per-parent passages put nearly every parent).
    #[inline]
    fn offsets_at(&self, parent: ParentKey, column: f64, out: &mut [DVec2]) {
        let row = self.design.row(parent, self.lambda);
        let lo = self.lower_column(column);
        let frac = column - lo as f64;
        let done = if self.reads_stored(lo, frac) {
            let done = out.len().min(lo + 1);
            let pair = self.stored_pair(row, lo);
            for (rank, o) in out[..done].iter_mut().enumerate() {
                *o = pair.offset(rank, frac);
            }
            done
        } else if frac == 0.0 {
            // A whole column: the ranks below it read it alone (`between_columns`' `at(lo)`).
            let done = out.len().min(lo);
            let run = self.run(row, lo);
            for (rank, o) in out[..done].iter_mut().enumerate() {
                *o = run.offset(rank);
            }
            done
        } else {
            0
        };
        if done < out.len() {
            // The columns the remaining ranks read, found once.
            let pair = self.column_pair(row, lo);
            for (rank, o) in out.iter_mut().enumerate().skip(done) {
                *o = self.between(row, &pair, column, rank);
            }
        }
    }

    /// As [`OffsetLut::offsets_at`], the column pair found again only when a child's column
    /// leaves the previous child's.
    #[inline]
    fn offsets_each(&self, parent: ParentKey, children: &[(u32, f64)], out: &mut [DVec2]) {
        let row = self.design.row(parent, self.lambda);
        let mut pair: Option<(Run<'_>, Run<'_>)> = None;
        for (&(rank, column), o) in children.iter().zip(out) {
            let lo = self.lower_column(column);
            let frac = column - lo as f64;
            let j = rank as usize;
            if j <= lo && self.reads_stored(lo, frac) {
                // Read straight from the row: building a StoredPair per child, or keeping the
                // last child's, measured slower.
                *o = self.stored_between(row, lo, j, frac);
                continue;
            }
            if j < lo && frac == 0.0 && lo < self.lambda {
                // A whole stored column: its own entry (`Run::offset`'s operations).
                let a = from_fixed(self.segment(row, lo)[j], self.quantum[lo]);
                *o = if lo == 1 { a + self.anchor[row] } else { a };
                continue;
            }
            let runs = match pair {
                Some(ref p) if p.0.column == lo => p,
                _ => pair.insert(self.column_pair(row, lo)),
            };
            *o = self.between(row, runs, column, rank as usize);
        }
    }

    /// [`OffsetLut::path_offset`] of every rank in `out` (the same operations, so the same
    /// bits), the parent's row, its set and its column found once: while a parent is on its
    /// path the two runs it reads, otherwise [`OffsetTable::offsets_at`]'s whole column.
    #[inline]
    fn path_offsets_at(&self, parent: ParentKey, rho: f64, dither: f64, out: &mut [DVec2]) {
        let row = self.design.row(parent, self.lambda);
        let lo = self.lower_column(rho);
        let t = rho - lo as f64;
        let c = lo + 1;
        if let Some(paths) = &self.paths
            && t > 0.0
        {
            let done = if t < dither {
                if paths.has_before(c) {
                    let (run, set, w) = (self.run(row, lo), paths.before_run(row, c), t / dither);
                    let (q, anchor) = (self.quantum[lo], (c == 2).then(|| self.anchor[row]));
                    let done = out.len().min(lo);
                    for (rank, o) in out[..done].iter_mut().enumerate() {
                        let b = from_fixed(set[rank], q);
                        *o = lerp(run.offset(rank), if let Some(a) = anchor { b + a } else { b }, w);
                    }
                    done
                } else {
                    0
                }
            } else if paths.has_after(c) {
                let (run, set, q) = (self.run(row, c), paths.after_run(row, c), self.quantum[c]);
                let w = (t - dither) / (1.0 - dither);
                let done = out.len().min(c);
                for (rank, o) in out[..done].iter_mut().enumerate() {
                    *o = lerp(from_fixed(set[rank], q), run.offset(rank), w);
                }
                done
            } else {
                0
            };
            if done > 0 {
                for (rank, o) in out.iter_mut().enumerate().skip(done) {
                    *o = self.path_offset(row, rho, dither, rank);
                }
                return;
            }
        }
        self.offsets_at(parent, Transition::Paths.column(rho, dither), out);
    }

    fn path_offsets_each(&self, parent: ParentKey, children: &[(u32, f64)], dither: f64, out: &mut [DVec2]) {
        let row = self.design.row(parent, self.lambda);
        for (&(rank, rho), o) in children.iter().zip(out) {
            *o = self.path_offset(row, rho, dither, rank as usize);
        }
    }

    fn max_offset(&self) -> f64 {
        self.max_offset
    }

    fn name(&self) -> &str {
        &self.name
    }

    fn transition(&self) -> Transition {
        self.meta.transition()
    }
}

/// Per row of `design`: where column 1's only entry starts (the parent's centroid relative
/// to its rank-0 child's, the [`CentroidOffsets`] anchor), child-level lattice units. Every
/// other entry starts at zero (the child's centroid).
pub fn column1_starts(library: &RuleLibrary, design: KeyDesign) -> Vec<DVec2> {
    column1_starts_of(library, &design.parents(library))
}

/// [`column1_starts`] of the rows' representative parents `parents`.
fn column1_starts_of(library: &RuleLibrary, parents: &[ParentKey]) -> Vec<DVec2> {
    let centroid = CentroidOffsets::new(library);
    parents.iter().map(|&p| centroid.offset(p, 1, 0)).collect()
}

/// A stored fixed-point entry in lattice units of its column's `quantum` (no anchor).
#[inline(always)]
fn from_fixed(v: [i8; 2], quantum: f64) -> DVec2 {
    DVec2::new(f64::from(v[0]), f64::from(v[1])) * quantum
}

/// Steps to fixed point, or None if not finite or beyond ±[`MAX_STEPS`].
pub(super) fn to_fixed(steps: DVec2) -> Option<[i8; 2]> {
    let q = |t: f64| {
        let s = t.round();
        (s.is_finite() && s.abs() <= MAX_STEPS).then_some(s as i8)
    };
    Some([q(steps.x)?, q(steps.y)?])
}

/// The fixed-point entries of the largest integer norm x² + y² among some: enough to
/// find the largest `from_fixed(v, q).length_squared()` over all of them, the same bits, at a
/// fraction of the cost. Its rounding (a few ulps) cannot reorder entries of different
/// integer norms, whose relative gap is at least 1/(2·128²); entries of the same norm are all
/// kept and measured.
#[derive(Clone, Debug)]
struct LargestEntries {
    entries: Vec<[i8; 2]>,
}

impl LargestEntries {
    /// Those of `entries`: the largest norm in one pass over blocks of 32 entries (which
    /// vectorizes), then the entries of that norm from the blocks that hold one. Errors: a
    /// step below −127 (outside the stored range; only a damaged table has one).
    fn of(entries: &[[i8; 2]]) -> Result<LargestEntries, TableError> {
        const BLOCK: usize = 32;
        /// x² + y² ≤ 2·127² = 32 258 fits an i16 for stored steps (|x|, |y| ≤ 127), which
        /// SSE2 multiplies eight at a time; only (−128, −128) would wrap, and is refused.
        #[inline(always)]
        fn norm(v: [i8; 2]) -> i16 {
            let (x, y) = (i16::from(v[0]), i16::from(v[1]));
            x.wrapping_mul(x).wrapping_add(y.wrapping_mul(y))
        }
        let (blocks, rest) = entries.as_chunks::<BLOCK>();
        let (mut best, mut low) = ([0i16; BLOCK], [0i16; BLOCK]);
        for block in blocks {
            for ((b, l), &v) in best.iter_mut().zip(&mut low).zip(block) {
                *b = (*b).max(norm(v));
                *l = (*l).min(i16::from(v[0]).min(i16::from(v[1])));
            }
        }
        let lowest = low.into_iter().chain(rest.iter().map(|v| i16::from(v[0].min(v[1])))).min().unwrap_or(0);
        if lowest < -(MAX_STEPS as i16) {
            return Err(TableError::Step { step: lowest });
        }
        let largest = best.into_iter().chain(rest.iter().map(|&v| norm(v))).max().unwrap_or(0);
        let mut out = LargestEntries { entries: Vec::new() };
        let mut take = |v: &[i8; 2]| {
            if norm(*v) == largest && !out.entries.contains(v) {
                out.entries.push(*v);
            }
        };
        for block in blocks {
            if block.iter().fold(false, |any, &v| any | (norm(v) == largest)) {
                block.iter().for_each(&mut take);
            }
        }
        rest.iter().for_each(take);
        Ok(out)
    }

    /// The largest squared length of the entries at `quantum` (0 for none).
    fn max_squared(&self, quantum: f64) -> f64 {
        self.entries.iter().map(|&v| from_fixed(v, quantum).length_squared()).fold(0.0, f64::max)
    }
}

/// One column of one row of an [`OffsetLut`]: the offsets of ranks 0 … column − 1.
struct Run<'a> {
    column: usize,
    entries: Entries<'a>,
}

/// Where a [`Run`]'s offsets come from.
enum Entries<'a> {
    /// Columns below λ: fixed-point entries in `quantum` units, relative to `anchor` in
    /// column 1 and to the child's centroid otherwise.
    Stored { fixed: &'a [[i8; 2]], quantum: f64, anchor: Option<DVec2> },
    /// Column λ: the offsets derived from the children's column 1, child-level lattice units.
    Derived(&'a [DVec2]),
}

impl Run<'_> {
    /// Offset of `rank` (< column), child-level lattice units.
    #[inline(always)]
    fn offset(&self, rank: usize) -> DVec2 {
        match self.entries {
            Entries::Derived(last) => last[rank],
            Entries::Stored { fixed, quantum, anchor } => {
                let o = from_fixed(fixed[rank], quantum);
                match anchor {
                    Some(anchor) => o + anchor,
                    None => o,
                }
            }
        }
    }
}

/// Columns `lo` and `lo` + 1 of one row, both stored (`lo` + 1 < λ): what every rank up to
/// `lo` reads at a fractional column `lo + frac`, `frac` > 0.
struct StoredPair<'a> {
    lo: usize,
    /// Column `lo`'s entries (ranks 0 … `lo` − 1).
    a: &'a [[i8; 2]],
    /// Column `lo` + 1's entries (ranks 0 … `lo`).
    b: &'a [[i8; 2]],
    qa: f64,
    qb: f64,
    /// Column 1's anchor, when `lo` = 1.
    anchor: Option<DVec2>,
}

impl StoredPair<'_> {
    /// [`between_columns`] for `rank` ≤ `lo`: for `rank` < `lo` the interpolation
    /// `a + (b − a)·frac` between the columns (column 1's entry plus its anchor), for `rank` =
    /// `lo` column `lo` + 1's entry. The same operations as [`Run::offset`] and
    /// [`between_columns`], so the same bits.
    #[inline(always)]
    fn offset(&self, rank: usize, frac: f64) -> DVec2 {
        let b = from_fixed(self.b[rank], self.qb);
        if rank == self.lo {
            return b;
        }
        let a = from_fixed(self.a[rank], self.qa);
        lerp(self.anchor.map_or(a, |anchor| a + anchor), b, frac)
    }
}

/// Column λ of a parent of every shape (shapes × λ): child j sits where that child's own column-1 sample
/// (its rank-0 child) sits, expressed relative to the child's centroid in child-level units.
fn derive_last_column(library: &RuleLibrary, lut: &OffsetLut) -> Vec<DVec2> {
    let bounds = ShapeBounds::new(library);
    let lambda = lut.lambda;
    let alpha = library.subdivision().alpha().center();
    let inv_alpha = DVec2::new(alpha.x, -alpha.y) / alpha.length_squared();
    let shapes = library.rules().len();
    let mut last = Vec::with_capacity(shapes * lambda);
    for shape in (0..shapes).map(ShapeId::from_index_unchecked) {
        // Column λ depends on the parent's shape alone (its children's rows are keyed by it).
        let parent = ParentKey { shape, rank: 0, parent_shape: shape };
        for rank in 0..lambda {
            let child = library.rule(shape).children()[rank].shape;
            let first = library.rule(child).children()[0];
            let col1 = lut.row_offset(lut.design.child_row(library, parent, rank), 1, 0);
            // Grandchild-level units, relative to α·(child's reference hex).
            let sample = first.reference.center() + bounds.centroid_offset(first.shape) + col1;
            let centroid = complex_mul(bounds.centroid_offset(child), alpha);
            last.push(complex_mul(sample - centroid, inv_alpha));
        }
    }
    last
}

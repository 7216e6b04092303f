//! Offset tables: where each emitted child sits relative to its centroid, per parent key,
//! rank-range column and rank (ALGORITHM.md §5–7).
//!
//! A sample is child `rank` of a parent tile whose expected sample count ρ (the "column",
//! 1 ≤ ρ ≤ λ) decided how many of its children are emitted. Its position is the child's
//! centroid plus `offset(parent, column, rank)`, in lattice units of the child's level. The
//! sampler interpolates between columns ⌊ρ⌋ and ⌈ρ⌉ (a rank that exists only in ⌈ρ⌉ takes
//! that column's offset), so positions move continuously with density.
//!
//! Invariant every table keeps: **column 1, rank 0 is the parent's own position in column λ
//! of its parent** (R_λ at level k equals R_1 at level k + 1), so a level transition moves no
//! point. Baked LUTs (issue 5) store optimized offsets with that property; the first table,
//! [`CentroidOffsets`], keeps every child at its centroid except that one anchor.

use super::super::tiling::{RuleLibrary, ShapeBounds, ShapeId};
use super::transition::Transition;
use crate::DVec2;

/// What a table may key its offsets on: the parent tile's shape, its rank in its own parent
/// and that tile's shape (see [`crate::lut::KeyDesign`] for the keys built from them).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct ParentKey {
    /// Shape of the parent tile.
    pub shape: ShapeId,
    /// The parent's rank in its own parent (0 for the root).
    pub rank: u32,
    /// Shape of the parent's parent (the root's own shape for the root).
    pub parent_shape: ShapeId,
}

/// A table of per-child offsets (see the [module docs](self)).
pub trait OffsetTable: Send + Sync {
    /// Offset of child `rank` (< `column`) of a parent with key `parent`, in rank-range
    /// column `column` ∈ 1..=λ, in lattice units of the child's level (Cartesian, the frame
    /// of [`crate::lattice::Cell::center`]), relative to the child's centroid.
    fn offset(&self, parent: ParentKey, column: u32, rank: u32) -> DVec2;

    /// An upper bound of |offset| over every key, column and rank, child-level lattice units
    /// (the sampler widens its culling by it).
    fn max_offset(&self) -> f64;

    /// A short name for reports and file metadata.
    fn name(&self) -> &str;

    /// The transition between columns this table was made for: the sampler's when a
    /// [`crate::sampling::Request`] names none. A baked table records it
    /// ([`crate::lut::LutMeta::transition`]); the default is the authors' [`Transition::Blend`].
    fn transition(&self) -> Transition {
        Transition::Blend
    }

    /// `out[j]` = [`interpolated_offset`]`(self, parent, column, j)` for j = 0 … out.len() − 1
    /// (fractional `column` ∈ [1, λ], `out.len()` ≤ λ): the offsets of one parent's children
    /// in one call, which a table answers from adjacent memory. An override must give the
    /// same values, bit for bit; the default calls [`OffsetTable::offset`].
    #[inline]
    fn offsets_at(&self, parent: ParentKey, column: f64, out: &mut [DVec2]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = interpolated_offset(self, parent, column, j as u32);
        }
    }

    /// `out[i]` = [`interpolated_offset`]`(self, parent, column, rank)` for `children[i]` =
    /// (rank, column) (`out.len()` = `children.len()`): some of one parent's children, each at
    /// its own fractional column ∈ [1, λ]. Same contract as [`OffsetTable::offsets_at`].
    #[inline]
    fn offsets_each(&self, parent: ParentKey, children: &[(u32, f64)], out: &mut [DVec2]) {
        for (&(rank, column), o) in children.iter().zip(out) {
            *o = interpolated_offset(self, parent, column, rank);
        }
    }

    /// The offsets of one parent's first `out.len()` children at rank range `rho` ∈ [1, λ]
    /// under [`Transition::Paths`], for the parent's dither `dither`. The default (a table
    /// without path sets) reads [`OffsetTable::offsets_at`] at
    /// [`Transition::column`]: column ⌊ρ⌋ before the parent's dither, ⌈ρ⌉ after.
    #[inline]
    fn path_offsets_at(&self, parent: ParentKey, rho: f64, dither: f64, out: &mut [DVec2]) {
        self.offsets_at(parent, Transition::Paths.column(rho, dither), out);
    }

    /// [`OffsetTable::path_offsets_at`] for some of one parent's children, `children[i]` =
    /// (rank, ρ) each at its own rank range. Same values as the one-rank-range call, bit for
    /// bit.
    #[inline]
    fn path_offsets_each(&self, parent: ParentKey, children: &[(u32, f64)], dither: f64, out: &mut [DVec2]) {
        for (&(rank, rho), o) in children.iter().zip(out) {
            *o = interpolated_offset(self, parent, Transition::Paths.column(rho, dither), rank);
        }
    }
}

/// Offset of child `rank` of `parent` at the fractional rank-range column `column` ∈ [1, λ]:
/// [`between_columns`] of the table's offsets.
#[inline]
pub fn interpolated_offset<T: OffsetTable + ?Sized>(
    table: &T,
    parent: ParentKey,
    column: f64,
    rank: u32,
) -> DVec2 {
    between_columns(column, rank, |c| table.offset(parent, c, rank))
}

/// The offset of child `rank` at the fractional rank-range column `column` ∈ [1, λ]
/// (ALGORITHM.md §6: offsets interpolated between columns), from `at(c)`, its offset in whole
/// column c: for rank < ⌊column⌋ the linear interpolation between columns ⌊column⌋ and
/// ⌊column⌋ + 1; otherwise (a child at or past the rank range, emitted because lower ranks had
/// zero density) the first column that holds the rank, at or above ⌈column⌉. The one
/// definition every table's lookups go through.
#[inline(always)]
pub fn between_columns(column: f64, rank: u32, at: impl Fn(u32) -> DVec2) -> DVec2 {
    // Positive: truncation is the floor.
    let lo = column as u32;
    let frac = column - f64::from(lo);
    if rank < lo && frac > 0.0 {
        lerp(at(lo), at(lo + 1), frac)
    } else {
        let hi = if frac > 0.0 { lo + 1 } else { lo };
        at(hi.max(rank + 1))
    }
}

/// The table without optimized offsets: every child at its own centroid, except that the
/// rank-0 child in column 1 sits at its parent's centroid (the level-transition anchor of the
/// [module docs](self)). Between columns 1 and 2 that child therefore glides from its
/// parent's centroid to its own.
#[derive(Clone, Debug, PartialEq)]
pub struct CentroidOffsets {
    /// Per parent shape: parent centroid − rank-0 child centroid, child-level lattice units.
    anchor: Vec<DVec2>,
}

impl CentroidOffsets {
    /// The table of `library`.
    pub fn new(library: &RuleLibrary) -> CentroidOffsets {
        let bounds = ShapeBounds::new(library);
        let alpha = library.subdivision().alpha().center();
        let anchor = library
            .rules()
            .iter()
            .map(|rule| {
                let first = rule.children()[0];
                // In child-level units the parent's centroid is α·(parent centroid offset).
                let parent = complex_mul(bounds.centroid_offset(rule.shape()), alpha);
                parent - (first.reference.center() + bounds.centroid_offset(first.shape))
            })
            .collect();
        CentroidOffsets { anchor }
    }
}

/// A shared reference is the table it refers to (e.g. a shipped table, decoded once).
impl<T: OffsetTable + ?Sized> OffsetTable for &T {
    fn offset(&self, parent: ParentKey, column: u32, rank: u32) -> DVec2 {
        (**self).offset(parent, column, rank)
    }

    fn max_offset(&self) -> f64 {
        (**self).max_offset()
    }

    fn name(&self) -> &str {
        (**self).name()
    }

    fn transition(&self) -> Transition {
        (**self).transition()
    }

    #[inline]
    fn offsets_at(&self, parent: ParentKey, column: f64, out: &mut [DVec2]) {
        (**self).offsets_at(parent, column, out)
    }

    #[inline]
    fn offsets_each(&self, parent: ParentKey, children: &[(u32, f64)], out: &mut [DVec2]) {
        (**self).offsets_each(parent, children, out)
    }

    #[inline]
    fn path_offsets_at(&self, parent: ParentKey, rho: f64, dither: f64, out: &mut [DVec2]) {
        (**self).path_offsets_at(parent, rho, dither, out)
    }

    #[inline]
    fn path_offsets_each(&self, parent: ParentKey, children: &[(u32, f64)], dither: f64, out: &mut [DVec2]) {
        (**self).path_offsets_each(parent, children, dither, out)
    }
}

impl OffsetTable for CentroidOffsets {
    #[inline]
    fn offset(&self, parent: ParentKey, column: u32, rank: u32) -> DVec2 {
        if column == 1 && rank == 0 { self.anchor[parent.shape.index()] } else { DVec2::ZERO }
    }

    fn max_offset(&self) -> f64 {
        self.anchor.iter().map(|a| a.length()).fold(0.0, f64::max)
    }

    fn name(&self) -> &str {
        "none"
    }
}

/// `a + (b − a)·frac`: the interpolation between two columns of [`between_columns`] (a table's
/// fast path that bypasses it uses this too, so its results are the same bits).
#[inline(always)]
pub(crate) fn lerp(a: DVec2, b: DVec2, frac: f64) -> DVec2 {
    a + (b - a) * frac
}

/// Complex product of two plane vectors read as complex numbers.
#[inline]
pub(crate) fn complex_mul(a: DVec2, b: DVec2) -> DVec2 {
    DVec2::new(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x)
}

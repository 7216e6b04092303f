//! Tiles built on the lattice: border shuffling and irregular hextiles (ALGORITHM.md §3).
//!
//! - [`border`]: edge words, edge-modifier triplets, admissibility (supplement Lemma 1),
//!   their enumeration and count (Lemma 2, Table 1), and the candidate sets to draw from.
//! - [`hextile`]: where modifiers act (one modified triple point per hextile), the periodic
//!   modifier pattern (one triplet per class), the λ irregular hextile shapes, and the exact
//!   queries "which level-k hex owns this level-(k+1) cell" and "which cells form this hex's
//!   irregular hextile".
//! - [`validate`]: the checks behind Lemma 1 on our construction (λ cells, connected,
//!   hole-free, an exact partition of the plane), run by every constructor and by tests.
//! - [`polyhex`]: fixed polyhexes of m cells (orientations, reference cell, centroid cosets)
//!   and the orientations × λ irregular polyhex shapes ([`ShapeId`]).
//! - [`partition`]: discrete CCVT label swapping, partitioning a region into polyhexes.
//! - [`rules`]: the subdivision rules (one partition of each shape into λ child polyhexes),
//!   their generation, balanced selection, closure and validation.
//! - [`ranks`]: the order of each rule's children (well-spread rank prefixes) and its
//!   measurement.
//! - [`collar`]: collared tiles (shape + first ring), their closure under subdivision, and
//!   the depth-l structural indices with their counts (supplement Table 2).
//! - [`library_file`]: the versioned, checksummed binary format of a rule library.
//! - [`shipped`]: the libraries the rest of trihex uses, one per (λ, m, regular) key, loaded
//!   from the files embedded from `resources/rules` (generated for keys not shipped).
//! - [`outline`]: the boundary polygons of the tiles of a level meeting a region.
//! - [`traverse`]: the root, the sampling square, depth-first traversal with culling, and
//!   uniform centroid sampling.

pub mod border;
pub mod collar;
pub mod hextile;
pub mod library_file;
pub mod outline;
pub mod partition;
pub mod polyhex;
pub mod ranks;
pub mod rules;
pub mod shipped;
pub mod traverse;
pub mod validate;

#[cfg(test)]
mod descent_tests;
#[cfg(test)]
mod reference_tests;
#[cfg(test)]
mod variant_study;

pub use border::{EdgeWord, Triplet, TripletCandidates, admissible_triplets, lemma2_count};
pub use collar::{
    Collar, CollarAdjacency, CollarError, CollarId, CollarSet, Neighbor, RingDefect, SUPPLEMENT_TABLE2,
    StructuralIndexCounts, Table2Entry, ring_defect, supplement_table2,
};
pub use hextile::{
    HextileShape, Hextiling, OutgoingRow, Sequence, ShuffleMode, TriplePoint, outgoing_rows,
    owned_triple_point, talk_figure_triplets,
};
pub use library_file::LibraryFileError;
pub use partition::{CcvtParams, NoPartition, Partition, Region};
pub use polyhex::{
    FIXED_POLYHEX_COUNTS, IrregularPolyhex, MAX_POLYHEX_CELLS, Orientation, Polyhexes, ShapeId, ShapeSet,
    canonical_form,
};
pub use ranks::{RankParams, RankScore, RankSpread, random_ranks, rank_children, rank_spread};
pub use rules::{
    Balance, Child, Rule, RuleDefect, RuleError, RuleLibrary, RuleParams, RulesReport, SelectionParams, Tile,
    partition_defect, stationary_frequencies,
};
pub use shipped::{LibraryKey, library, shipped_keys};
pub use traverse::{
    Levels, Query, Rect, Root, ShapeBounds, TraversalStats, TraverseError, Traverser, UniformPlan, Visit,
    sample_centroids, sample_centroids_with,
};
pub use validate::{HextileDefect, RegionDefect, ValidationReport, region_defect};

use crate::lattice::{Cell, LatticeError};

/// Errors of the tiling layer; each carries the offending value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum TilingError {
    /// An error of the lattice layer (level or coordinate limits, bad class).
    #[error(transparent)]
    Lattice(#[from] LatticeError),
    /// A word must be written with 1 to 16 characters '0' and '1' (several words: equal length).
    #[error("{0:?} is not a binary edge word (1..16 characters '0'/'1', equal lengths)")]
    BadWord(String),
    /// A word length n out of the supported range.
    #[error("edge word length {n} is not in 1..={max}")]
    WordLength {
        /// The requested length.
        n: u32,
        /// The largest supported length here.
        max: u32,
    },
    /// A word with a bit at a position ≥ n.
    #[error("edge word bits {bits:#b} do not fit in {n} cells")]
    WordTooLong {
        /// The word's bits.
        bits: u16,
        /// The word length.
        n: u32,
    },
    /// A triplet made for another side length than the subdivision's n.
    #[error("triplet {triplet} has side length {}, the subdivision needs {expected}", triplet.n())]
    WrongSideLength {
        /// The subdivision's n.
        expected: u32,
        /// The offending triplet.
        triplet: Triplet,
    },
    /// A fixed modifier pattern made for another λ.
    #[error("this modifier pattern exists for λ = {needed} only, not {lambda}")]
    PatternNeedsLambda {
        /// The subdivision's λ.
        lambda: u32,
        /// The λ the pattern was made for.
        needed: u32,
    },
    /// A modifier pattern needs exactly one triplet per class (λ).
    #[error("{got} triplets given, the pattern needs one per class ({expected})")]
    TripletCount {
        /// λ.
        expected: usize,
        /// The number given.
        got: usize,
    },
    /// A triplet breaking Lemma 1.
    #[error("triplet {triplet} for class {class} is not admissible (Lemma 1)")]
    NotAdmissible {
        /// The owner class it was given for.
        class: usize,
        /// The offending triplet.
        triplet: Triplet,
    },
    /// A candidate set with no triplet for this n.
    #[error("no triplet of side length {n} is in the candidate set {candidates:?}")]
    NoCandidates {
        /// The side length.
        n: u32,
        /// The empty candidate set.
        candidates: TripletCandidates,
    },
    /// An irregular hextile shape that is not a λ-cell simply connected region.
    #[error("irregular hextile of class {class} is invalid: {defect}")]
    InvalidHextile {
        /// The class of the hextile.
        class: usize,
        /// What is wrong with it.
        defect: HextileDefect,
    },
    /// A cell claimed by two hextiles.
    #[error("cell {cell} lies in the irregular hextiles of both {first} and {second}")]
    Overlap {
        /// The doubly covered cell.
        cell: Cell,
        /// One owner (level-k hex).
        first: Cell,
        /// The other owner.
        second: Cell,
    },
    /// A cell in no hextile.
    #[error("cell {cell} lies in no irregular hextile")]
    Uncovered {
        /// The uncovered cell.
        cell: Cell,
    },
    /// The shape tables and the irregular-parent query disagree.
    #[error(
        "cell {cell} is in the irregular hextile of {hextile} but its irregular parent is {irregular_parent}"
    )]
    OwnerMismatch {
        /// The cell.
        cell: Cell,
        /// The hextile whose shape contains it.
        hextile: Cell,
        /// What the irregular-parent query says.
        irregular_parent: Cell,
    },
}

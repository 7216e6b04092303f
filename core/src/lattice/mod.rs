//! Integer topology of the hexagonal hierarchy (ALGORITHM.md §2): cells, their children and
//! parents, classes, and the one place where a cell becomes a plane position.
//!
//! - [`Cell`]: a hex as an Eisenstein integer z = q + r·ω (axial coordinates, ω = e^{iπ/3}).
//! - [`Subdivision`]: the factor λ = 3n² − 3n + 1 (n = 2..5: 7, 19, 37, 61) and its generator
//!   α = n + (n−1)ω. The level-(k+1) children of a level-k hex z are α·z + d for d in the
//!   digit set D = hex ball of radius n − 1; every level-(k+1) cell has exactly one parent.
//! - [`CellClass`]: a cell's residue mod α, equal to its digit inside its parent.
//! - [`LevelFrame`]: level-k lattice units → level-0 plane units (f64, documented accuracy).
//!
//! # Chirality
//!
//! Two generators of norm λ are mirror images: n + (n−1)ω and (n−1) + nω. trihex uses the
//! first, the **minor-turn** chirality: one level turns the lattice by arg α, which lies
//! strictly between 0° and 30° (19.107°, 23.413°, 25.285°, 26.330° for λ = 7, 19, 37, 61);
//! the mirror turns by 60° − arg α, more than 30° (34.715° for 3 + 4ω). The mirror is only
//! used to cross-check against data drawn in it ([`Subdivision::mirror_alpha`], and
//! [`Cell::conj`], which maps one chirality onto the other).
//!
//! # Depth
//!
//! All hierarchy arithmetic is exact. A level-k cell descending from a root cell (level 0,
//! hex norm ≤ [`ROOT_RADIUS`]) has hex norm below [`LEVEL_COORD_LIMIT`] = 2⁵² for every
//! k ≤ [`max_level`]: 34, 22, 18, 16 for λ = 7, 19, 37, 61 (see [`max_level`] for the rule).
//! 2⁵² keeps every coordinate exact in f64 and leaves a factor 2¹⁰ before the i64 range of
//! [`Cell`]. Deeper requests fail with [`LatticeError::LevelTooDeep`] or
//! [`LatticeError::BeyondLevelLimit`], never with a wrong cell.

mod cell;
mod frame;
mod subdivision;

pub use cell::{Cell, hex_ball};
pub use frame::{LEVEL0_ERROR_ULPS, LevelFrame};
pub use subdivision::{CellClass, Subdivision, max_level};

/// Largest hex norm (max(|q|, |r|, |q + r|)) of any cell the hierarchy produces at a supported
/// level: 2⁵². Cells up to it are exact in f64, and sums of a few stay far from i64 limits.
pub const LEVEL_COORD_LIMIT: i64 = 1 << 52;

/// Largest hex norm of a root cell (level 0) for which the [`max_level`] guarantee holds:
/// the root trihex and its collar lie well inside this ball (ALGORITHM.md §4).
pub const ROOT_RADIUS: u64 = 8;

/// Errors of the lattice layer; each carries the offending value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LatticeError {
    /// A coordinate result would leave the [`Cell`] range (|q|, |r|, |q + r| ≤ 2⁶² − 1).
    #[error("cell ({q}, {r}) is outside the coordinate range ±(2^62 - 1)")]
    Overflow {
        /// The would-be q coordinate.
        q: i128,
        /// The would-be r coordinate.
        r: i128,
    },
    /// The side length n of the hextiles must be 2..=5.
    #[error("subdivision side length n = {0} is not supported (2..=5)")]
    InvalidN(u32),
    /// λ must be one of 7, 19, 37, 61.
    #[error("subdivision factor λ = {0} is not supported (7, 19, 37 or 61)")]
    InvalidLambda(u32),
    /// A class index must be below λ.
    #[error("class index {index} is not below λ = {lambda}")]
    InvalidClass {
        /// The offending index.
        index: usize,
        /// The subdivision factor.
        lambda: u32,
    },
    /// A level beyond [`max_level`] was requested.
    #[error("level {level} is deeper than the deepest supported level {max_level} for λ = {lambda}")]
    LevelTooDeep {
        /// The requested level.
        level: u32,
        /// The deepest supported level for this λ.
        max_level: u32,
        /// The subdivision factor.
        lambda: u32,
    },
    /// A cell whose children (or whose own coordinates) would exceed [`LEVEL_COORD_LIMIT`].
    #[error("cell {cell}: its children would exceed the level coordinate limit 2^52")]
    BeyondLevelLimit {
        /// The offending cell.
        cell: Cell,
    },
    /// A root cell must have hex norm ≤ [`ROOT_RADIUS`].
    #[error("root cell {cell} has hex norm {} > {ROOT_RADIUS}", cell.hex_norm())]
    RootOutsideRegion {
        /// The offending cell.
        cell: Cell,
    },
}

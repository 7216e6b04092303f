//! Offset lookup tables (ALGORITHM.md §5–6): per-child offsets, baked offline by the
//! point-set optimizers, that give the samples the spectrum the user chose.
//!
//! - [`key`]: key designs, what selects a table row.
//! - [`table`]: [`OffsetLut`], the in-memory table (an [`crate::sampling::OffsetTable`]).
//! - [`file`](mod@file): the versioned, checksummed table file.
//! - [`segments`]: the file's sections (distinct segments and a row index), read in place.
//! - [`window`]: patches of the tiling the bake optimizes.
//! - [`bake`](mod@bake): the tied-parameter optimization that fills a table.
//! - [`paths`]: before/after sets, where a parent's children sit between two columns.
//! - [`path_bake`]: baking those sets for the mixtures of parents they meet.
//! - [`noise_start`]: starting a bake from the GBN optimizer's output instead of a lattice.
//! - [`peaks`]: keeping a bake from crystallizing (spurious spectral peaks).
//! - [`lattice_guard`]: keeping a bake's points off the tiling's own hex lattices.
//! - [`eval`]: measuring a table in uniform windows of the sampler.
//! - [`sweep`]: measuring a table over the counts users meet (`trihex quality`).
//! - [`shipped`]: the tables that ship with trihex (`blue`, `step`), decoded on first use.

pub mod bake;
pub mod eval;
pub mod file;
pub mod kernel_width;
pub mod key;
pub mod lattice_guard;
pub mod noise_start;
pub mod path_bake;
pub mod paths;
pub mod peaks;
pub mod segments;
pub mod shipped;
pub mod sweep;
pub mod table;
pub mod window;

pub use bake::{BakeError, BakeParams, Objective, Progress, bake, bake_meta, check_params, rebake};
pub use file::{LutFileError, decode, encode, read_lut, write_lut};
pub use kernel_width::{KernelWidth, KernelWidthError};
pub use key::KeyDesign;
pub use table::{LutMeta, OffsetLut, TableError};

#[cfg(test)]
#[path = "study_tests.rs"]
mod study_tests;

#[cfg(test)]
pub(crate) mod tests;

#[cfg(test)]
mod path_tests;

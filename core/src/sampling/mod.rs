//! Runtime sampling of densities by the tile hierarchy (ALGORITHM.md §7).
//!
//! - [`sampler`]: [`Sampler`], the depth-first descent with rank thresholds, culling by
//!   region and by density bound, parallel over subtrees with a thread-independent output.
//! - [`offsets`]: the [`OffsetTable`] interface the sampler reads per-child offsets from, and
//!   its table without optimization, [`CentroidOffsets`] (baked LUTs implement it too).
//! - [`transition`]: [`Transition`], how a parent's children move between two columns of
//!   the table as its density rises.

pub mod offsets;
pub mod sampler;
pub mod transition;

pub use offsets::{CentroidOffsets, OffsetTable, ParentKey, between_columns, interpolated_offset};
pub(crate) use offsets::{complex_mul, lerp};
pub(crate) use sampler::dither;
pub use sampler::{
    Amount, MAX_COUNT, Request, Sample, SampleBuffers, SampleError, SampleStats, SampleSummary, Sampler,
    Sampling, TASKS, Threshold,
};
pub use transition::{PER_PARENT_WIDTH, Transition};

//! Density reproduction metrics (METRICS.md §4).

mod blur;
mod cells;

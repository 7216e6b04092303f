//! Point sets, their domain convention, and the point-file formats.
//!
//! # Domain convention
//! Every point file and every subcommand uses one convention:
//! - uniform sampling: the unit square [0, 1)²;
//! - a W×H image: [0, W/M) × [0, H/M) with M = max(W, H); x to the right, **y up** (image row 0
//!   is the top edge, so pixel row r spans y ∈ [(H−1−r)/M, (H−r)/M)).

mod domain;
mod file;
pub mod number_text;

pub use domain::Domain;
pub use file::{
    PointFileError, SourcedPoint, read_points, read_points_sourced, write_points_binary, write_points_csv,
};

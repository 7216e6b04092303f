//! Writing point files from the subcommands: the count limit and the format by file name.

use std::path::Path;

use anyhow::{Result, bail};
use trihex::DVec2;
use trihex::points::{write_points_binary, write_points_csv};

/// Largest point count a subcommand accepts (16 bytes a point in memory, about 40 bytes a
/// line on disk).
pub const MAX_POINTS: usize = 100_000_000;

/// Refuses a count of 0 or above [`MAX_POINTS`], naming the flag and the memory it would need.
pub fn check_point_count(flag: &str, count: usize) -> Result<()> {
    if count == 0 {
        bail!("{flag} 0: a point set needs at least one point");
    }
    if count > MAX_POINTS {
        bail!("{flag} {count}: more than {MAX_POINTS} points (would need {} MiB)", (count * 16) >> 20);
    }
    Ok(())
}

/// Writes `points` as an `x,y` point file: binary when the name ends in `.thp`, else CSV
/// (atomically, through a temporary file).
pub fn write_xy(path: &Path, points: &[DVec2]) -> Result<()> {
    write_rows(path, &["x", "y"], points.len(), |i, row| row.copy_from_slice(&points[i].to_array()))
}

/// Writes `count` points with the named columns, point `i`'s values from `fill(i, row)`:
/// binary when the name ends in `.thp`, else CSV (atomically, through a temporary file).
pub fn write_rows(
    path: &Path,
    columns: &[&str],
    count: usize,
    fill: impl Fn(usize, &mut [f64]) + Sync,
) -> Result<()> {
    if path.extension().is_some_and(|e| e == "thp") {
        write_points_binary(path, columns, count, fill)?;
    } else {
        write_points_csv(path, columns, count, fill)?;
    }
    Ok(())
}

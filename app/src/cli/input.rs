//! Loading point files for the subcommands, with the domain checks of the point-file convention.

use std::path::Path;

use anyhow::{Result, bail};
use trihex::DVec2;
use trihex::points::{Domain, read_points_sourced};

/// Reads a point file whose points must all lie in `domain`; an outside point is an error
/// naming the file and line.
pub fn points_in_domain(path: &Path, domain: Domain) -> Result<Vec<DVec2>> {
    let points = read_points_sourced(path)?;
    if let Some(bad) = points.iter().find(|s| !domain.contains(s.p)) {
        bail!(
            "{}:{}: point ({}, {}) lies outside the domain [0, {}) × [0, {})",
            path.display(),
            bad.line,
            bad.p.x,
            bad.p.y,
            domain.width,
            domain.height
        );
    }
    Ok(points.into_iter().map(|s| s.p).collect())
}

/// A square window [x0, x0 + w) × [y0, y0 + w) mapped onto the unit square.
#[derive(Clone, Copy, Debug)]
pub struct Window {
    /// Lower-left corner, domain units.
    pub origin: DVec2,
    /// Side length, domain units (> 0).
    pub side: f64,
}

impl Window {
    /// Parses `[x0, y0, w]`, refusing non-finite values and w ≤ 0.
    pub fn from_values(v: &[f64]) -> Result<Self> {
        let [x0, y0, w] = v else { bail!("--window takes three numbers: X0 Y0 W") };
        if !(x0.is_finite() && y0.is_finite() && w.is_finite() && *w > 0.0) {
            bail!("--window {x0} {y0} {w}: the corner must be finite and the side positive");
        }
        Ok(Self { origin: DVec2::new(*x0, *y0), side: *w })
    }

    /// The points inside the window, rescaled to the unit square; file order kept.
    pub fn cut(&self, points: &[DVec2]) -> Vec<DVec2> {
        points.iter().map(|p| (*p - self.origin) / self.side).filter(|q| Domain::UNIT.contains(*q)).collect()
    }
}

//! The dots as CSV on the page: one row per dot, `x_mm,y_mm,radius_mm,level,rank`
//! ([`CSV_HEADER`]).
//!
//! Coordinates are page millimetres from the page's **top-left** corner, **y down**, exactly
//! where the SVG and PNG exports draw the dot (the same [`PageFit`]); not the domain
//! coordinates (y up) of point files. Positions and radii with 4 decimals (0.1 µm), written to
//! a temporary file and renamed.

use std::io::Write as _;
use std::path::Path;

use super::ExportError;
use super::page::{Page, PageFit, check_dots};
use crate::DVec2;
use crate::atomic_write::write_atomically;
use crate::points::Domain;

/// The header line of [`write_dots_csv`].
pub const CSV_HEADER: &str = "x_mm,y_mm,radius_mm,level,rank";

/// Where a dot comes from in the tile hierarchy.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct DotTag {
    /// Level of the tile the dot is the sample of.
    pub level: u8,
    /// Its rank in its parent.
    pub rank: u8,
}

/// Writes one row per dot (positions in `domain` units, y up; radii in mm; tags from the
/// sampler), on `page` as the [module docs](self) say, atomically. Returns the rows written.
///
/// # Panics
/// If the slices differ in length (a bug of the caller, not of the user's input).
pub fn write_dots_csv(
    path: &Path,
    points: &[DVec2],
    radii_mm: &[f64],
    tags: &[DotTag],
    page: &Page,
    domain: Domain,
) -> Result<usize, ExportError> {
    assert!(points.len() == radii_mm.len() && points.len() == tags.len(), "one radius and one tag per dot");
    check_dots(points, radii_mm)?;
    let fit = PageFit::new(domain, page)?;
    write_atomically(path, |w| {
        writeln!(w, "{CSV_HEADER}")?;
        for ((&p, r), t) in points.iter().zip(radii_mm).zip(tags) {
            let q = fit.page_from_domain(p);
            writeln!(w, "{:.4},{:.4},{:.4},{},{}", q.x, q.y, r, t.level, t.rank)?;
        }
        Ok(())
    })?;
    Ok(points.len())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_page_millimetres_with_y_down() {
        let dir = std::env::temp_dir().join(format!("trihex-csv-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("dots.csv");
        let page = Page::parse("100x100mm", 10.0).unwrap();
        let points = [DVec2::new(0.0, 1.0), DVec2::new(0.5, 0.25)];
        let tags = [DotTag { level: 3, rank: 0 }, DotTag { level: 4, rank: 36 }];
        let n = write_dots_csv(&path, &points, &[0.5, 0.25], &tags, &page, Domain::UNIT).unwrap();
        assert_eq!(n, 2);
        let text = std::fs::read_to_string(&path).unwrap();
        let lines: Vec<&str> = text.lines().collect();
        // The domain's top-left corner is the margin's corner; y = 0.25 is 3/4 down the 80 mm.
        assert_eq!(lines, [CSV_HEADER, "10.0000,10.0000,0.5000,3,0", "50.0000,70.0000,0.2500,4,36"]);
        // A bad dot is named and leaves no file.
        let never = dir.join("never.csv");
        let e = write_dots_csv(
            &never,
            &[DVec2::ZERO],
            &[f64::INFINITY],
            &[DotTag::default()],
            &page,
            Domain::UNIT,
        );
        assert!(matches!(e, Err(ExportError::BadDot { index: 0, .. })));
        assert!(!never.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }
}

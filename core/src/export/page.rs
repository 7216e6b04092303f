//! The page geometry shared by the exports: a [`Page`] in millimetres and the [`PageFit`]
//! that places a domain (y up) on it (y down), centred and uniformly scaled inside the
//! margins. SVG, PNG and CSV use the same fit, so a dot lands on the same millimetre in each.

use super::ExportError;
use crate::DVec2;
use crate::points::Domain;

/// Largest page side accepted (mm): 10 m.
pub const MAX_PAGE_MM: f64 = 10_000.0;

/// A page in millimetres with uniform margins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Page {
    /// Width (mm).
    pub width_mm: f64,
    /// Height (mm).
    pub height_mm: f64,
    /// Margin on every side (mm).
    pub margin_mm: f64,
}

impl Page {
    /// Parses `A0`..`A6` (portrait), `Letter`, `Legal` or `WxH` with a unit: `mm`, `cm` or
    /// `in` (e.g. `300x200mm`, `11x8.5in`), with a margin in mm; checks that something fits inside the margins.
    pub fn parse(text: &str, margin_mm: f64) -> Result<Page, ExportError> {
        let t = text.trim();
        let (w, h) = match t.to_ascii_lowercase().as_str() {
            "a0" => (841.0, 1189.0),
            "a1" => (594.0, 841.0),
            "a2" => (420.0, 594.0),
            "a3" => (297.0, 420.0),
            "a4" => (210.0, 297.0),
            "a5" => (148.0, 210.0),
            "a6" => (105.0, 148.0),
            "letter" => (215.9, 279.4),
            "legal" => (215.9, 355.6),
            other => {
                let (body, mm_per) =
                    Self::custom_unit(other).ok_or_else(|| ExportError::BadPage(t.to_string()))?;
                let (a, b) = body.split_once('x').ok_or_else(|| ExportError::BadPage(t.to_string()))?;
                // To 0.001 mm: 11 in is 279.4 mm, not 279.40000000000003 (the SVG prints it).
                let parse = |s: &str| {
                    s.trim()
                        .parse::<f64>()
                        .map(|v| (v * mm_per * 1000.0).round() / 1000.0)
                        .map_err(|_| ExportError::BadPage(t.to_string()))
                };
                (parse(a)?, parse(b)?)
            }
        };
        let page = Page { width_mm: w, height_mm: h, margin_mm };
        page.validate()?;
        Ok(page)
    }

    /// Whether `text` is a size given with its unit (`WxHmm`, `WxHcm`, `WxHin`), which is used
    /// as given, not turned to the image's orientation as named sizes are.
    pub fn is_custom(text: &str) -> bool {
        Self::custom_unit(&text.trim().to_ascii_lowercase()).is_some()
    }

    /// A lower-case custom size's `WxH` part and its unit in mm.
    fn custom_unit(lower: &str) -> Option<(&str, f64)> {
        [("mm", 1.0), ("cm", 10.0), ("in", 25.4)]
            .into_iter()
            .find_map(|(unit, mm)| lower.strip_suffix(unit).map(|body| (body, mm)))
    }

    /// Checks sizes: finite, positive page up to [`MAX_PAGE_MM`], margin ≥ 0 leaving room.
    pub fn validate(&self) -> Result<(), ExportError> {
        for (what, value) in [("page width", self.width_mm), ("page height", self.height_mm)] {
            if !(value.is_finite() && value > 0.0 && value <= MAX_PAGE_MM) {
                return Err(ExportError::BadSize { what, value, why: "must be in (0, 10000]" });
            }
        }
        let m = self.margin_mm;
        if !(m.is_finite() && m >= 0.0 && 2.0 * m < self.width_mm.min(self.height_mm)) {
            return Err(ExportError::BadSize {
                what: "margin",
                value: m,
                why: "must be ≥ 0 and leave room on the page",
            });
        }
        Ok(())
    }
}

/// Where a domain sits on a page: `page_mm = offset_mm + mm_per_unit·(x, height − y)`, the
/// domain (y up) centred and uniformly scaled to the largest size inside the margins, on the
/// page (origin top left, y down, as SVG and images have it).
///
/// Invariants: `mm_per_unit` finite and > 0; the fitted domain lies inside the margins.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PageFit {
    mm_per_unit: f64,
    offset_mm: DVec2,
    domain_height: f64,
}

impl PageFit {
    /// The fit of `domain` into `page` (both validated first).
    pub fn new(domain: Domain, page: &Page) -> Result<PageFit, ExportError> {
        page.validate()?;
        let ok = |v: f64| v.is_finite() && v > 0.0;
        if !(ok(domain.width) && ok(domain.height)) {
            return Err(ExportError::BadDomain { width: domain.width, height: domain.height });
        }
        let (aw, ah) = (page.width_mm - 2.0 * page.margin_mm, page.height_mm - 2.0 * page.margin_mm);
        let mm_per_unit = (aw / domain.width).min(ah / domain.height);
        let used = DVec2::new(domain.width, domain.height) * mm_per_unit;
        let offset_mm =
            DVec2::new(page.margin_mm + 0.5 * (aw - used.x), page.margin_mm + 0.5 * (ah - used.y));
        Ok(PageFit { mm_per_unit, offset_mm, domain_height: domain.height })
    }

    /// Millimetres per domain unit (the uniform scale).
    pub fn mm_per_unit(&self) -> f64 {
        self.mm_per_unit
    }

    /// A domain point (domain units, y up) on the page (mm from the top-left corner, y down).
    pub fn page_from_domain(&self, p: DVec2) -> DVec2 {
        self.offset_mm + DVec2::new(p.x, self.domain_height - p.y) * self.mm_per_unit
    }
}

/// Checks that every dot (position in domain units, radius in mm) is finite with radius ≥ 0;
/// the error names the first bad dot.
pub(crate) fn check_dots(points: &[DVec2], radii_mm: &[f64]) -> Result<(), ExportError> {
    for (i, (p, &r)) in points.iter().zip(radii_mm).enumerate() {
        if !(p.is_finite() && r.is_finite() && r >= 0.0) {
            return Err(ExportError::BadDot { index: i, x: p.x, y: p.y, r });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fit_centres_and_flips_y() {
        let page = Page::parse("A4", 10.0).unwrap();
        let fit = PageFit::new(Domain { width: 1.0, height: 0.5 }, &page).unwrap();
        assert!((fit.mm_per_unit() - 190.0).abs() < 1e-12);
        // The 190 × 95 mm image is centred vertically in the 277 mm usable height.
        let top_left = fit.page_from_domain(DVec2::new(0.0, 0.5));
        assert!((top_left - DVec2::new(10.0, 10.0 + 91.0)).length() < 1e-9, "{top_left}");
        let bottom_right = fit.page_from_domain(DVec2::new(1.0, 0.0));
        assert!((bottom_right - DVec2::new(200.0, 196.0)).length() < 1e-9, "{bottom_right}");
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            let e = PageFit::new(Domain { width: bad, height: 1.0 }, &page);
            assert!(matches!(e, Err(ExportError::BadDomain { .. })), "{bad}");
        }
    }

    #[test]
    fn bad_pages_are_named() {
        assert!(Page::parse("A4", 10.0).is_ok());
        assert_eq!(Page::parse("300x200mm", 5.0).unwrap().width_mm, 300.0);
        let inches = Page::parse("11x8.5in", 5.0).unwrap();
        assert_eq!((inches.width_mm, inches.height_mm), (279.4, 215.9));
        assert_eq!(Page::parse("30x20cm", 5.0).unwrap().height_mm, 200.0);
        assert!(Page::is_custom(" 11x8.5IN") && Page::is_custom("30x20cm") && !Page::is_custom("Letter"));
        for bad in ["B5", "300x200", "x200mm", "300xmm", "11x8.5ft", "in"] {
            assert!(matches!(Page::parse(bad, 0.0), Err(ExportError::BadPage(_))), "{bad}");
        }
        assert!(matches!(Page::parse("A4", 150.0), Err(ExportError::BadSize { what: "margin", .. })));
        assert!(matches!(Page::parse("0x10mm", 0.0), Err(ExportError::BadSize { .. })));
        assert!(matches!(Page::parse("20000x10mm", 0.0), Err(ExportError::BadSize { .. })));
    }
}

//! PNG renderings of stipples: the page of [`super::svg`] as a greyscale raster, black dots on
//! white, at a chosen resolution (APP.md "SVG export": "PNG at a chosen DPI").
//!
//! - Geometry: the same [`PageFit`] as the SVG; the image covers the whole page, pixel
//!   (col, row) covering page millimetres [col·p, (col+1)·p) × [row·p, (row+1)·p) with
//!   p = 25.4/dpi mm (row 0 at the top of the page, like the SVG's y down). The pixel count
//!   is the page size in pixels rounded to the nearest integer (at least 1).
//! - Anti-aliasing: each pixel takes the *exact* area of the disc inside it (closed form,
//!   `disc_rect_area`), so the ink of a dot is π·r² whatever its size, even below a pixel.
//!   Overlapping dots combine like opaque paint with partial coverage
//!   (ink = a + b − a·b), stored on 8 bits.
//! - The file: 8-bit greyscale (255 = white paper), with a `pHYs` chunk giving the resolution,
//!   written to a temporary file and renamed.

use std::io::Write as _;
use std::ops::RangeInclusive;
use std::path::Path;

use image::ImageEncoder as _;

use super::ExportError;
use super::page::{Page, PageFit, check_dots};
use crate::DVec2;
use crate::atomic_write::write_atomically;
use crate::points::Domain;

/// Millimetres per inch.
const MM_PER_INCH: f64 = 25.4;

/// Accepted resolutions (dots per inch).
pub const DPI_RANGE: RangeInclusive<f64> = 10.0..=4800.0;

/// Largest image side (pixels): an A0 page at about 640 dpi; 900 MB of pixels at most.
pub const MAX_PNG_SIDE: u32 = 30_000;

/// Options of [`render_png`] and [`write_png`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PngOptions {
    /// The page (the image covers all of it, margins included).
    pub page: Page,
    /// The domain the dots live in (fitted into the page as in the SVG).
    pub domain: Domain,
    /// Resolution, dots per inch (in [`DPI_RANGE`]).
    pub dpi: f64,
}

impl PngOptions {
    /// The image size in pixels (width, height), after checking the page, the resolution
    /// ([`DPI_RANGE`]) and the size ([`MAX_PNG_SIDE`]); the error names the offending value.
    pub fn size_px(&self) -> Result<(u32, u32), ExportError> {
        self.page.validate()?;
        if !(self.dpi.is_finite() && DPI_RANGE.contains(&self.dpi)) {
            return Err(ExportError::BadRaster {
                what: "PNG resolution (dpi)",
                value: self.dpi,
                why: format!("must be in {}..={}", DPI_RANGE.start(), DPI_RANGE.end()),
            });
        }
        let side = |mm: f64, what: &'static str| {
            let px = (mm / MM_PER_INCH * self.dpi).round().max(1.0);
            if px > f64::from(MAX_PNG_SIDE) {
                return Err(ExportError::BadRaster {
                    what,
                    value: px,
                    why: format!(
                        "more than {MAX_PNG_SIDE} pixels: {mm} mm at {} dpi; lower the resolution",
                        self.dpi
                    ),
                });
            }
            Ok(px as u32)
        };
        Ok((side(self.page.width_mm, "PNG width (px)")?, side(self.page.height_mm, "PNG height (px)")?))
    }
}

/// What [`write_png`] wrote.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PngReport {
    /// Dots drawn.
    pub dots: usize,
    /// Width (pixels).
    pub width_px: u32,
    /// Height (pixels).
    pub height_px: u32,
}

/// Renders the dots (positions in `options.domain` units, y up; radii in mm) on the page:
/// 255 is white paper, 0 full ink (see the [module docs](self)). Extra positions or radii
/// beyond the shorter slice are ignored.
pub fn render_png(
    points: &[DVec2],
    radii_mm: &[f64],
    options: &PngOptions,
) -> Result<image::GrayImage, ExportError> {
    let (w, h) = options.size_px()?;
    check_dots(points, radii_mm)?;
    let fit = PageFit::new(options.domain, &options.page)?;
    let px_per_mm = options.dpi / MM_PER_INCH;
    let (wu, hu) = (w as usize, h as usize);
    // Ink on 8 bits, 255 = full; turned into grey at the end. Bands of rows in parallel,
    // each drawing the dots that reach it in input order, so every pixel composites its dots
    // in the same order (the same bytes) whatever the thread count.
    struct Dot {
        c: DVec2,
        r: f64,
        cols: std::ops::Range<usize>,
        rows: std::ops::Range<usize>,
    }
    let dots: Vec<Dot> = points
        .iter()
        .zip(radii_mm)
        .filter_map(|(&p, &r_mm)| {
            let c = fit.page_from_domain(p) * px_per_mm;
            let r = r_mm * px_per_mm;
            (r > 0.0).then(|| Dot {
                c,
                r,
                cols: pixel_span(c.x - r, c.x + r, wu),
                rows: pixel_span(c.y - r, c.y + r, hu),
            })
        })
        .collect();
    const BAND: usize = 64;
    let bands = hu.div_ceil(BAND);
    let mut reach: Vec<Vec<u32>> = vec![Vec::new(); bands];
    for (i, d) in dots.iter().enumerate() {
        if !d.rows.is_empty() {
            (d.rows.start / BAND..=(d.rows.end - 1) / BAND).for_each(|b| reach[b].push(i as u32));
        }
    }
    let mut ink = vec![0u8; wu * hu];
    {
        use rayon::prelude::*;
        ink.par_chunks_mut(BAND * wu).zip(&reach).enumerate().for_each(|(band, (ink, reach))| {
            let first = band * BAND;
            for d in reach.iter().map(|&i| &dots[i as usize]) {
                let (c, r, r2) = (d.c, d.r, d.r * d.r);
                for row in d.rows.start.max(first)..d.rows.end.min(first + BAND) {
                    let (y0, y1) = (row as f64 - c.y, row as f64 + 1.0 - c.y);
                    let line = &mut ink[(row - first) * wu..(row - first + 1) * wu];
                    for col in d.cols.clone() {
                        let (x0, x1) = (col as f64 - c.x, col as f64 + 1.0 - c.x);
                        let near = DVec2::new(nearest_to_zero(x0, x1), nearest_to_zero(y0, y1));
                        if near.length_squared() >= r2 {
                            continue;
                        }
                        let far = DVec2::new(x0.abs().max(x1.abs()), y0.abs().max(y1.abs()));
                        let coverage =
                            if far.length_squared() <= r2 { 1.0 } else { disc_rect_area(r, x0, x1, y0, y1) };
                        let old = f64::from(line[col]);
                        line[col] = (old + coverage.clamp(0.0, 1.0) * (255.0 - old)).round() as u8;
                    }
                }
            }
            ink.iter_mut().for_each(|v| *v = 255 - *v);
        });
    }
    Ok(image::GrayImage::from_raw(w, h, ink).expect("the buffer has w·h pixels"))
}

/// Renders as [`render_png`] and writes the PNG atomically (temporary file, then rename).
pub fn write_png(
    path: &Path,
    points: &[DVec2],
    radii_mm: &[f64],
    options: &PngOptions,
) -> Result<PngReport, ExportError> {
    let img = render_png(points, radii_mm, options)?;
    let mut bytes = Vec::new();
    image::codecs::png::PngEncoder::new(&mut bytes)
        .write_image(img.as_raw(), img.width(), img.height(), image::ExtendedColorType::L8)
        .map_err(std::io::Error::other)?;
    let bytes = with_resolution(bytes, options.dpi);
    write_atomically(path, |f| f.write_all(&bytes))?;
    Ok(PngReport { dots: points.len().min(radii_mm.len()), width_px: img.width(), height_px: img.height() })
}

/// The pixels [⌊lo⌋, ⌈hi⌉) clipped to [0, n).
fn pixel_span(lo: f64, hi: f64, n: usize) -> std::ops::Range<usize> {
    let a = lo.floor().clamp(0.0, n as f64) as usize;
    let b = hi.ceil().clamp(0.0, n as f64) as usize;
    a..b.max(a)
}

/// The value of [a, b] nearest 0 (0 if the interval contains it).
fn nearest_to_zero(a: f64, b: f64) -> f64 {
    if a > 0.0 {
        a
    } else if b < 0.0 {
        b
    } else {
        0.0
    }
}

/// Area of the disc of radius `r` centred at the origin inside the rectangle
/// [x0, x1] × [y0, y1] (x0 ≤ x1, y0 ≤ y1), exactly (up to rounding), by inclusion–exclusion of
/// [`disc_quadrant_area`].
fn disc_rect_area(r: f64, x0: f64, x1: f64, y0: f64, y1: f64) -> f64 {
    disc_quadrant_area(r, x1, y1) - disc_quadrant_area(r, x0, y1) - disc_quadrant_area(r, x1, y0)
        + disc_quadrant_area(r, x0, y0)
}

/// Area of the disc of radius `r` (> 0) centred at the origin in the quadrant
/// {X ≤ x, Y ≤ y}: ∫ over t ∈ [−r, x] of the length of the disc's vertical chord at t below y.
fn disc_quadrant_area(r: f64, x: f64, y: f64) -> f64 {
    let x = x.min(r);
    if x <= -r || y <= -r {
        return 0.0;
    }
    let y = y.min(r);
    // √(r² − t²), factored so that it stays accurate near t = ±r.
    let half_chord = |t: f64| ((r - t) * (r + t)).max(0.0).sqrt();
    // ∫₀ᵗ √(r² − u²) du = ½(t·√(r² − t²) + r²·θ), θ = asin(t/r) taken as an atan2, which
    // (unlike asin near ±1) is well conditioned: the area of a thin sliver at the disc's edge
    // then has an error of a few ulps of r², not of √ulp.
    let half_chord_integral = |t: f64| {
        let t = t.clamp(-r, r);
        let c = half_chord(t);
        0.5 * (t * c + r * r * t.atan2(c))
    };
    let s = |a: f64, b: f64| half_chord_integral(b) - half_chord_integral(a);
    // Integrals over [a, min(b, x)] of the whole chord 2·s(t) and of the chord below y, y + s(t).
    let whole = |a: f64, b: f64| {
        let b = b.min(x);
        if b > a { 2.0 * s(a, b) } else { 0.0 }
    };
    let below = |a: f64, b: f64| {
        let b = b.min(x);
        if b > a { y * (b - a) + s(a, b) } else { 0.0 }
    };
    // Where |t| < ty the line Y = y cuts the chord.
    let ty = half_chord(y);
    if y >= 0.0 { whole(-r, -ty) + below(-ty, ty) + whole(ty, r) } else { below(-ty, ty) }
}

/// The encoded PNG with a `pHYs` chunk (pixels per metre at `dpi`) after the IHDR chunk.
fn with_resolution(png: Vec<u8>, dpi: f64) -> Vec<u8> {
    // Signature (8) + IHDR: length (4), type (4), data (13), CRC (4).
    const AFTER_IHDR: usize = 33;
    if png.len() < AFTER_IHDR || &png[12..16] != b"IHDR" {
        return png;
    }
    let ppm = (dpi / MM_PER_INCH * 1000.0).round() as u32;
    let mut chunk = Vec::with_capacity(21);
    chunk.extend_from_slice(&9u32.to_be_bytes());
    chunk.extend_from_slice(b"pHYs");
    chunk.extend_from_slice(&ppm.to_be_bytes());
    chunk.extend_from_slice(&ppm.to_be_bytes());
    chunk.push(1); // unit: metre
    let crc = crc32fast::hash(&chunk[4..]);
    chunk.extend_from_slice(&crc.to_be_bytes());
    let mut out = Vec::with_capacity(png.len() + chunk.len());
    out.extend_from_slice(&png[..AFTER_IHDR]);
    out.extend_from_slice(&chunk);
    out.extend_from_slice(&png[AFTER_IHDR..]);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Square 100 mm page without margins: 1 domain unit = 100 mm.
    fn square(dpi: f64) -> PngOptions {
        PngOptions { page: Page::parse("100x100mm", 0.0).unwrap(), domain: Domain::UNIT, dpi }
    }

    /// Ink of an image in mm² (each pixel's ink fraction times its area).
    fn ink_mm2(img: &image::GrayImage, dpi: f64) -> f64 {
        let mm_per_px = MM_PER_INCH / dpi;
        img.pixels().map(|p| f64::from(255 - p.0[0]) / 255.0).sum::<f64>() * mm_per_px * mm_per_px
    }

    #[test]
    fn the_disc_area_is_exact() {
        let r = 1.3;
        let full = disc_rect_area(r, -2.0, 2.0, -2.0, 2.0);
        assert!((full - std::f64::consts::PI * r * r).abs() < 1e-12, "{full}");
        let half = disc_rect_area(r, 0.0, 5.0, -5.0, 5.0);
        assert!((half - 0.5 * std::f64::consts::PI * r * r).abs() < 1e-12, "{half}");
        let quarter = disc_rect_area(r, -5.0, 0.0, 0.0, 5.0);
        assert!((quarter - 0.25 * std::f64::consts::PI * r * r).abs() < 1e-12, "{quarter}");
        // A square inside the disc is its own area; outside, nothing.
        assert!((disc_rect_area(r, -0.5, 0.4, -0.2, 0.6) - 0.72).abs() < 1e-12);
        assert_eq!(disc_rect_area(r, 1.3, 2.0, -1.0, 1.0), 0.0);
        // A sum over a pixel grid is the disc, for an off-centre disc (centre (0.3, 0.7)).
        let mut sum = 0.0;
        for i in -3..3 {
            for j in -3..3 {
                let (x, y) = (f64::from(i) - 0.3, f64::from(j) - 0.7);
                sum += disc_rect_area(r, x, x + 1.0, y, y + 1.0);
            }
        }
        assert!((sum - std::f64::consts::PI * r * r).abs() < 1e-12, "{sum}");
    }

    #[test]
    fn ink_is_the_dot_area_and_the_control_is_detected() {
        // 100 separated dots of radii 0.05 mm (below a pixel) to 1 mm, at 200 dpi.
        let (mut pts, mut radii) = (Vec::new(), Vec::new());
        for i in 0..10 {
            for j in 0..10 {
                pts.push(DVec2::new(0.05 + 0.1 * f64::from(i), 0.05 + 0.1 * f64::from(j)));
                radii.push(0.05 + 0.95 * f64::from(i * 10 + j) / 99.0);
            }
        }
        let area: f64 = radii.iter().map(|r| std::f64::consts::PI * r * r).sum();
        let img = render_png(&pts, &radii, &square(200.0)).unwrap();
        assert_eq!(img.dimensions(), (787, 787));
        let ink = ink_mm2(&img, 200.0);
        // 8-bit rounding: at most ±0.5/255 of a pixel on each boundary pixel (≈ 2500 pixels of
        // 0.016 mm²), ≈ 0.1 mm² against 130 mm².
        assert!((ink / area - 1.0).abs() < 0.005, "ink {ink} mm² vs {area} mm²");
        // Control: radii 5% larger give 10% more ink, which the tolerance above refuses.
        let bigger: Vec<f64> = radii.iter().map(|r| r * 1.05).collect();
        let ink2 = ink_mm2(&render_png(&pts, &bigger, &square(200.0)).unwrap(), 200.0);
        assert!((ink2 / area - 1.0).abs() > 0.05, "the control must fail the tolerance: {ink2}");
        // Every dot is a separate blob: the ink of a white page is 0.
        assert_eq!(ink_mm2(&render_png(&[], &[], &square(200.0)).unwrap(), 200.0), 0.0);
    }

    #[test]
    fn y_points_up_in_the_domain_and_down_in_the_image() {
        // A 1 mm dot near the domain's top-left corner (x small, y large).
        let img = render_png(&[DVec2::new(0.1, 0.9)], &[1.0], &square(100.0)).unwrap();
        let (w, h) = img.dimensions();
        let (mut sx, mut sy, mut sum) = (0.0, 0.0, 0.0);
        for (x, y, p) in img.enumerate_pixels() {
            let ink = f64::from(255 - p.0[0]);
            sx += ink * (f64::from(x) + 0.5);
            sy += ink * (f64::from(y) + 0.5);
            sum += ink;
        }
        let (cx, cy) = (sx / sum / f64::from(w), sy / sum / f64::from(h));
        assert!((cx - 0.1).abs() < 0.01 && (cy - 0.1).abs() < 0.01, "centroid ({cx}, {cy})");
        // Full ink at the centre, paper far away.
        assert_eq!(img.get_pixel(39, 39).0[0], 0);
        assert_eq!(img.get_pixel(300, 300).0[0], 255);
    }

    #[test]
    fn absurd_sizes_are_refused_by_name_and_leave_no_file() {
        for dpi in [5.0, 5000.0, f64::NAN] {
            let e = square(dpi).size_px().unwrap_err().to_string();
            assert!(e.contains("dpi") && e.contains("10..=4800"), "{e}");
        }
        let big = PngOptions { page: Page::parse("A0", 0.0).unwrap(), domain: Domain::UNIT, dpi: 900.0 };
        let e = big.size_px().unwrap_err().to_string();
        assert!(e.contains("30000") && e.contains("PNG height"), "{e}");
        let dir = std::env::temp_dir().join(format!("trihex-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("never.png");
        assert!(write_png(&path, &[DVec2::splat(0.5)], &[1.0], &big).is_err());
        let bad_dot = write_png(&path, &[DVec2::new(f64::NAN, 0.5)], &[1.0], &square(50.0));
        assert!(matches!(bad_dot, Err(ExportError::BadDot { index: 0, .. })));
        assert!(!path.exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_file_is_a_greyscale_png_with_its_resolution() {
        let dir = std::env::temp_dir().join(format!("trihex-pngf-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("dots.png");
        let report = write_png(&path, &[DVec2::splat(0.5)], &[5.0], &square(254.0)).unwrap();
        assert_eq!((report.width_px, report.height_px, report.dots), (1000, 1000, 1));
        let bytes = std::fs::read(&path).unwrap();
        let phys = bytes.windows(4).position(|w| w == b"pHYs").expect("pHYs chunk");
        assert_eq!(&bytes[phys + 4..phys + 8], &10_000u32.to_be_bytes(), "10000 px/m at 254 dpi");
        let img = image::open(&path).unwrap();
        assert_eq!(img.color(), image::ColorType::L8);
        assert_eq!(img.to_luma8().get_pixel(500, 500).0[0], 0);
        let _ = std::fs::remove_dir_all(&dir);
    }
}

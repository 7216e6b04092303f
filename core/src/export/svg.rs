//! SVG export of stipples for print and pen plotters (APP.md "SVG export").
//!
//! - Physical size: `width`/`height` in mm and a `viewBox` in mm (1 user unit = 1 mm); the
//!   domain (y up) is fitted, centred and uniformly scaled, inside the page minus margins
//!   (SVG y down).
//! - One Inkscape layer `1 stipples` with the style on the group and one element per dot;
//!   tile borders, if given, in a second layer `% tile borders …` (plotter tools skip layers
//!   whose label starts with `%`), one closed path per tile, clipped to the domain's area.
//! - Screen/print: `<circle>`; plotter mode: each dot a closed polyline path (a small
//!   polygon of the dot's radius, never a single-point path), in a short pen-up order
//!   ([`super::order::plotter_order`]).
//! - Coordinates with 2 decimals (0.01 mm); the generator's parameters in a metadata comment;
//!   written to a temporary file and renamed.

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::Path;

use super::ExportError;
use super::order::{plotter_order, travel};
use super::page::{Page, PageFit, check_dots};
use crate::DVec2;
use crate::atomic_write::write_atomically;
use crate::points::Domain;
use crate::points::number_text::push_fixed2;

/// How dots are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DotStyle {
    /// `<circle>` elements, filled (screen and print).
    Circle,
    /// Closed polygon paths of this many sides, one per dot, ordered for a pen plotter.
    Plotter {
        /// Sides of each dot's polygon (≥ 3).
        sides: u32,
    },
}

/// Options of [`write_svg`].
#[derive(Clone, Debug)]
pub struct SvgOptions {
    /// The page.
    pub page: Page,
    /// The domain the dots live in (fitted into the page).
    pub domain: Domain,
    /// Circles or plotter paths.
    pub style: DotStyle,
    /// Fill / stroke colour (any SVG colour).
    pub colour: String,
    /// Pen width for plotter paths (mm).
    pub pen_mm: f64,
    /// Lines of the metadata comment (`key: value`), e.g. the generator's parameters.
    pub metadata: Vec<(String, String)>,
    /// Tile borders to draw in a `%` layer above the stipples, or none.
    pub borders: Option<BorderLayer>,
}

/// Closed outlines (tile borders) for a layer plotter tools skip.
#[derive(Clone, Debug, PartialEq)]
pub struct BorderLayer {
    /// What follows `% ` in the layer's label, e.g. `tile borders (level 3)`.
    pub label: String,
    /// The outlines, each a closed loop of corners in domain units (y up); loops of fewer than
    /// two corners are skipped.
    pub loops: Vec<Vec<DVec2>>,
    /// Stroke colour (any SVG colour).
    pub colour: String,
    /// Stroke width (mm, in (0, 50]).
    pub stroke_mm: f64,
}

/// What [`write_svg`] wrote.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SvgReport {
    /// Dots written.
    pub dots: usize,
    /// Pen-up travel in the written order (mm; plotter mode, else in input order).
    pub pen_up_mm: f64,
    /// Pen-up travel in input order (mm), the baseline of the ordering.
    pub pen_up_input_order_mm: f64,
    /// Scale: mm per domain unit.
    pub mm_per_unit: f64,
    /// Tile borders written (0 without a border layer).
    pub borders: usize,
}

/// `dot(i, out)` for every index of `order`, in parallel chunks of 8 192, in order.
fn format_chunks(order: &[usize], dot: impl Fn(usize, &mut Vec<u8>) + Sync) -> Vec<Vec<u8>> {
    use rayon::prelude::*;
    order
        .par_chunks(8192)
        .map(|chunk| {
            let mut out = Vec::with_capacity(chunk.len() * 48);
            chunk.iter().for_each(|&i| dot(i, &mut out));
            out
        })
        .collect()
}

/// Escapes text for an XML comment (no `--`).
fn comment_safe(s: &str) -> String {
    s.replace("--", "- -").replace(['<', '>'], "")
}

/// Writes the dots (positions in `options.domain` units, y up; radii in mm) as an SVG page
/// (see the [module docs](self)), atomically.
pub fn write_svg(
    path: &Path,
    points: &[DVec2],
    radii_mm: &[f64],
    options: &SvgOptions,
) -> Result<SvgReport, ExportError> {
    options.page.validate()?;
    if !(options.pen_mm.is_finite() && options.pen_mm > 0.0 && options.pen_mm <= 50.0) {
        return Err(ExportError::BadSize {
            what: "pen width",
            value: options.pen_mm,
            why: "must be in (0, 50]",
        });
    }
    check_dots(points, radii_mm)?;
    if let Some(b) = &options.borders {
        check_borders(b)?;
    }
    let n = points.len().min(radii_mm.len());
    let fit = PageFit::new(options.domain, &options.page)?;
    let page_pts: Vec<DVec2> = points[..n].iter().map(|&p| fit.page_from_domain(p)).collect();
    let input: Vec<usize> = (0..n).collect();
    let order = match options.style {
        DotStyle::Circle => input.clone(),
        DotStyle::Plotter { .. } => plotter_order(&page_pts, 24, 6),
    };
    let (w, h) = (options.page.width_mm, options.page.height_mm);
    let mut s = String::with_capacity(64 * n + 1024);
    let _ = writeln!(s, r#"<?xml version="1.0" encoding="UTF-8"?>"#);
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" xmlns:inkscape="http://www.inkscape.org/namespaces/inkscape" width="{w}mm" height="{h}mm" viewBox="0 0 {w} {h}">"#
    );
    let _ = writeln!(s, "<!-- trihex stipples: {n} dots");
    for (k, v) in &options.metadata {
        let _ = writeln!(s, "  {}: {}", comment_safe(k), comment_safe(v));
    }
    let _ = writeln!(s, "-->");
    let colour = comment_safe(&options.colour).replace('"', "");
    // The dots: formatted in parallel chunks (two decimals without std's formatting
    // machinery, the same bytes), joined in order.
    let dots: Vec<Vec<u8>> = match options.style {
        DotStyle::Circle => {
            let _ = writeln!(
                s,
                r#"<g inkscape:groupmode="layer" inkscape:label="1 stipples" fill="{colour}" stroke="none">"#
            );
            format_chunks(&order, |i, out| {
                let p = page_pts[i];
                out.extend_from_slice(br#"<circle cx=""#);
                push_fixed2(out, p.x);
                out.extend_from_slice(br#"" cy=""#);
                push_fixed2(out, p.y);
                out.extend_from_slice(br#"" r=""#);
                push_fixed2(out, radii_mm[i].max(0.005));
                out.extend_from_slice(b"\"/>\n");
            })
        }
        DotStyle::Plotter { sides } => {
            let sides = sides.max(3);
            let _ = writeln!(
                s,
                r#"<g inkscape:groupmode="layer" inkscape:label="1 stipples" fill="none" stroke="{colour}" stroke-width="{:.2}" stroke-linejoin="round">"#,
                options.pen_mm
            );
            let turns: Vec<(f64, f64)> = (1..sides)
                .map(|k| {
                    let t = std::f64::consts::TAU * f64::from(k) / f64::from(sides);
                    (t.cos(), t.sin())
                })
                .collect();
            format_chunks(&order, |i, out| {
                let (p, r) = (page_pts[i], radii_mm[i].max(0.01));
                out.extend_from_slice(br#"<path d="M"#);
                push_fixed2(out, p.x + r);
                out.push(b',');
                push_fixed2(out, p.y);
                for &(cos, sin) in &turns {
                    out.push(b'L');
                    push_fixed2(out, p.x + r * cos);
                    out.push(b',');
                    push_fixed2(out, p.y + r * sin);
                }
                out.extend_from_slice(b"Z\"/>\n");
            })
        }
    };
    let head = std::mem::take(&mut s);
    let _ = writeln!(s, "</g>");
    let borders = match &options.borders {
        Some(b) => write_borders(&mut s, b, &fit, options.domain),
        None => 0,
    };
    let _ = writeln!(s, "</svg>");
    write_atomically(path, |f| {
        f.write_all(head.as_bytes())?;
        dots.iter().try_for_each(|chunk| f.write_all(chunk))?;
        f.write_all(s.as_bytes())
    })?;
    Ok(SvgReport {
        dots: n,
        pen_up_mm: travel(&page_pts, &order),
        pen_up_input_order_mm: travel(&page_pts, &input),
        mm_per_unit: fit.mm_per_unit(),
        borders,
    })
}

/// Refuses a border layer with a non-finite corner or an unusable stroke width.
fn check_borders(b: &BorderLayer) -> Result<(), ExportError> {
    if !(b.stroke_mm.is_finite() && b.stroke_mm > 0.0 && b.stroke_mm <= 50.0) {
        return Err(ExportError::BadSize {
            what: "border width",
            value: b.stroke_mm,
            why: "must be in (0, 50]",
        });
    }
    for (index, l) in b.loops.iter().enumerate() {
        if let Some(p) = l.iter().find(|p| !p.is_finite()) {
            return Err(ExportError::BadBorder { index, x: p.x, y: p.y });
        }
    }
    Ok(())
}

/// Appends the `%` layer of `b` (module docs), clipped to the domain's rectangle on the page;
/// returns the paths written.
fn write_borders(s: &mut String, b: &BorderLayer, fit: &PageFit, domain: Domain) -> usize {
    let (a, c) = (
        fit.page_from_domain(DVec2::new(0.0, domain.height)),
        fit.page_from_domain(DVec2::new(domain.width, 0.0)),
    );
    let _ = writeln!(
        s,
        r#"<defs><clipPath id="trihex-domain"><rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath></defs>"#,
        a.x,
        a.y,
        c.x - a.x,
        c.y - a.y
    );
    let label = comment_safe(&b.label).replace('"', "");
    let colour = comment_safe(&b.colour).replace('"', "");
    let _ = writeln!(
        s,
        r#"<g inkscape:groupmode="layer" inkscape:label="% {label}" clip-path="url(#trihex-domain)" fill="none" stroke="{colour}" stroke-width="{:.2}" stroke-linejoin="round">"#,
        b.stroke_mm
    );
    let mut written = 0;
    for l in b.loops.iter().filter(|l| l.len() >= 2) {
        for (i, &p) in l.iter().enumerate() {
            let q = fit.page_from_domain(p);
            let _ = write!(s, "{}{:.2},{:.2}", if i == 0 { r#"<path d="M"# } else { "L" }, q.x, q.y);
        }
        let _ = writeln!(s, r#"Z"/>"#);
        written += 1;
    }
    let _ = writeln!(s, "</g>");
    written
}

#[cfg(test)]
mod tests {
    use rand::{Rng, SeedableRng};

    use super::*;

    fn options(style: DotStyle) -> SvgOptions {
        SvgOptions {
            page: Page::parse("A4", 10.0).unwrap(),
            domain: Domain { width: 1.0, height: 2.0 / 3.0 },
            style,
            colour: "black".into(),
            pen_mm: 0.3,
            metadata: vec![("seed".into(), "1 -- <x>".into())],
            borders: None,
        }
    }

    fn dots(n: usize) -> (Vec<DVec2>, Vec<f64>) {
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(9);
        let p = (0..n).map(|_| DVec2::new(rng.random::<f64>(), rng.random::<f64>() * 2.0 / 3.0)).collect();
        (p, vec![0.4; n])
    }

    #[test]
    fn circles_page_layers_and_fit() {
        let dir = std::env::temp_dir().join(format!("trihex-svg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("c.svg");
        let (p, r) = dots(500);
        let report = write_svg(&path, &p, &r, &options(DotStyle::Circle)).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert!(svg.contains(r#"width="210mm" height="297mm" viewBox="0 0 210 297""#));
        assert!(svg.contains(r#"inkscape:label="1 stipples""#));
        assert_eq!(svg.matches("<circle ").count(), 500);
        assert!(
            !svg[svg.find("<!--").unwrap() + 4..svg.find("-->").unwrap()].contains("--"),
            "comment-safe metadata"
        );
        // The 1 × 2/3 domain fills the 190 mm usable width.
        assert!((report.mm_per_unit - 190.0).abs() < 1e-9);
        // Every coordinate inside the margins.
        for c in svg.split("<circle cx=\"").skip(1) {
            let x: f64 = c.split('"').next().unwrap().parse().unwrap();
            let y: f64 = c.split("cy=\"").nth(1).unwrap().split('"').next().unwrap().parse().unwrap();
            assert!((10.0..=200.0).contains(&x) && (10.0..=287.0).contains(&y), "{x} {y}");
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn plotter_paths_are_closed_polygons_in_a_shorter_order() {
        let dir = std::env::temp_dir().join(format!("trihex-svgp-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("p.svg");
        let (p, r) = dots(2000);
        let report = write_svg(&path, &p, &r, &options(DotStyle::Plotter { sides: 8 })).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert_eq!(svg.matches("<path d=\"M").count(), 2000);
        assert_eq!(svg.matches("Z\"/>").count(), 2000);
        // 8 sides: the move and 7 lines per path, never a single-point path.
        let first = svg.split("<path d=\"").nth(1).unwrap();
        assert_eq!(first.split('"').next().unwrap().matches('L').count(), 7);
        assert!(report.pen_up_mm < 0.15 * report.pen_up_input_order_mm, "{report:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn tile_borders_go_to_a_percent_layer_after_the_stipples() {
        let dir = std::env::temp_dir().join(format!("trihex-svgb-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let (p, r) = dots(50);
        let square = |x: f64| vec![DVec2::new(x, 0.1), DVec2::new(x + 0.1, 0.1), DVec2::new(x + 0.1, 0.2)];
        let mut o = options(DotStyle::Plotter { sides: 8 });
        o.borders = Some(BorderLayer {
            label: "tile borders (level 2)".into(),
            loops: vec![square(0.1), square(0.5), vec![DVec2::ZERO]],
            colour: "#c03030".into(),
            stroke_mm: 0.1,
        });
        let path = dir.join("b.svg");
        let report = write_svg(&path, &p, &r, &o).unwrap();
        let svg = std::fs::read_to_string(&path).unwrap();
        assert_eq!(report.borders, 2, "the one-corner loop is skipped");
        let stipples = svg.find(r#"inkscape:label="1 stipples""#).unwrap();
        let layer = svg.find(r#"inkscape:label="% tile borders (level 2)""#).expect("the % layer");
        assert!(layer > stipples, "borders above the stipples");
        // The plotter's layer holds the 50 dots only; the borders' layer their 2 paths.
        let (dots_part, border_part) = svg.split_at(layer);
        assert_eq!(dots_part.matches("<path ").count(), 50);
        assert_eq!(border_part.matches("<path ").count(), 2);
        assert!(border_part.contains(r#"clip-path="url(#trihex-domain)""#));
        // (0.1, 0.1) in the 1 × 2/3 domain: 10 + 19 mm right, 10 + (2/3 − 0.1)·190 mm down,
        // centred on the A4 page (domain height 126.67 mm in 277 mm of room).
        let y = 10.0 + (277.0 - 190.0 * 2.0 / 3.0) / 2.0 + (2.0 / 3.0 - 0.1) * 190.0;
        assert!(border_part.contains(&format!("M29.00,{y:.2}")), "{border_part}");
        // The control: the same page without borders has no % layer.
        o.borders = None;
        write_svg(&path, &p, &r, &o).unwrap();
        let plain = std::fs::read_to_string(&path).unwrap();
        assert!(!plain.contains("inkscape:label=\"%"));
        // A non-finite corner is refused and nothing is written.
        o.borders = Some(BorderLayer {
            label: "x".into(),
            loops: vec![square(0.1), vec![DVec2::new(f64::NAN, 0.0)]],
            colour: "red".into(),
            stroke_mm: 0.1,
        });
        let e = write_svg(&dir.join("nan.svg"), &p, &r, &o);
        assert!(matches!(e, Err(ExportError::BadBorder { index: 1, .. })), "{e:?}");
        assert!(!dir.join("nan.svg").exists());
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn bad_dots_are_named() {
        let dir = std::env::temp_dir();
        let e = write_svg(
            &dir.join("never.svg"),
            &[DVec2::new(f64::NAN, 0.0)],
            &[1.0],
            &options(DotStyle::Circle),
        );
        assert!(matches!(e, Err(ExportError::BadDot { index: 0, .. })));
        assert!(!dir.join("never.svg").exists());
    }
}

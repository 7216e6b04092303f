//! `trihex stipple`: SVG pages (well-formed, sized in mm, layered, about N dots), plotter
//! paths and their ordering, the PNG and CSV exports, the all-white image, and refusals that
//! leave no file behind. Images are small and written by the tests; N ≤ 2·10⁴.

use std::path::{Path, PathBuf};
use std::process::Output;

use trihex_tests::{assert_refused, stderr, stdout, trihex};

/// Runs `trihex stipple IMAGE -o OUT extra…`.
fn stipple(image: &Path, out: &Path, extra: &[&str]) -> Output {
    let mut args = vec!["stipple", image.to_str().unwrap(), "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    trihex(&args)
}

/// Asserts success, returning stdout.
fn ok(o: &Output, what: &str) -> String {
    assert!(o.status.success(), "{what}: {}", stderr(o));
    stdout(o)
}

/// A 200×100 grey image: `f(x, y)` ∈ [0, 255] per pixel (row 0 at the top).
fn write_image(path: &Path, f: impl Fn(u32, u32) -> u8) -> PathBuf {
    image::GrayImage::from_fn(200, 100, |x, y| image::Luma([f(x, y)])).save(path).unwrap();
    path.to_path_buf()
}

/// One element of an XML document: its name and attributes in order.
#[derive(Debug)]
struct Element {
    name: String,
    attrs: Vec<(String, String)>,
}

impl Element {
    fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }

    fn num(&self, name: &str) -> f64 {
        self.attr(name).and_then(|v| v.parse().ok()).unwrap_or_else(|| panic!("{name} of {self:?}"))
    }
}

/// Whether `name` is an XML name (ASCII subset: letters, `_`, `:` first; then also digits,
/// `.`, `-`).
fn is_name(name: &str) -> bool {
    let mut chars = name.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_' || c == ':')
        && chars.all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | ':' | '.' | '-'))
}

/// Checks character data: no `<`, and every `&` starts a predefined or numeric entity.
fn check_chars(text: &str) -> Result<(), String> {
    if text.contains('<') {
        return Err(format!("'<' in {text:?}"));
    }
    for (i, _) in text.match_indices('&') {
        let entity = text[i..].split_once(';').map(|(e, _)| e).unwrap_or("");
        let known = ["&amp", "&lt", "&gt", "&quot", "&apos"].contains(&entity)
            || entity
                .strip_prefix("&#")
                .is_some_and(|d| !d.is_empty() && d.chars().all(|c| c.is_ascii_hexdigit() || c == 'x'));
        if !known {
            return Err(format!("bare '&' in {text:?}"));
        }
    }
    Ok(())
}

/// Parses `text` as XML, checking well-formedness: an optional `<?xml …?>` declaration, one
/// root element, tags nested and closed in order, names valid, attributes quoted and unique,
/// no `<` or bare `&` in text or values, comments without `--`, nothing but whitespace and
/// comments outside the root. Returns the elements in document order.
fn parse_xml(text: &str) -> Result<Vec<Element>, String> {
    let mut rest = text;
    if let Some(r) = rest.strip_prefix("<?xml") {
        let end = r.find("?>").ok_or("unterminated declaration")?;
        rest = &r[end + 2..];
    }
    let (mut stack, mut elements, mut roots) = (Vec::<String>::new(), Vec::new(), 0);
    loop {
        let i = rest.find('<').unwrap_or(rest.len());
        check_chars(&rest[..i])?;
        if stack.is_empty() && !rest[..i].trim().is_empty() {
            return Err(format!("text outside the root: {:?}", &rest[..i]));
        }
        rest = &rest[i..];
        if rest.is_empty() {
            break;
        }
        if let Some(r) = rest.strip_prefix("<!--") {
            let end = r.find("-->").ok_or("unterminated comment")?;
            if r[..end].contains("--") || r[..end].ends_with('-') {
                return Err("'--' inside a comment".into());
            }
            rest = &r[end + 3..];
        } else if let Some(r) = rest.strip_prefix("</") {
            let end = r.find('>').ok_or("unterminated end tag")?;
            let name = r[..end].trim_end();
            match stack.pop() {
                Some(open) if open == name => {}
                other => return Err(format!("</{name}> closes {other:?}")),
            }
            rest = &r[end + 1..];
        } else {
            let r = &rest[1..];
            let name_end =
                r.find(|c: char| c.is_whitespace() || c == '/' || c == '>').ok_or("unterminated tag")?;
            let name = &r[..name_end];
            if !is_name(name) {
                return Err(format!("bad element name {name:?}"));
            }
            let mut body = &r[name_end..];
            let mut attrs: Vec<(String, String)> = Vec::new();
            let self_closing = loop {
                let trimmed = body.trim_start();
                if let Some(after) = trimmed.strip_prefix("/>") {
                    body = after;
                    break true;
                }
                if let Some(after) = trimmed.strip_prefix('>') {
                    body = after;
                    break false;
                }
                if trimmed.len() == body.len() && !attrs.is_empty() {
                    return Err(format!("no space before an attribute of <{name}>"));
                }
                let (key, after) =
                    trimmed.split_once('=').ok_or_else(|| format!("attribute without '=' in <{name}>"))?;
                let key = key.trim_end();
                if !is_name(key) || attrs.iter().any(|(k, _)| k == key) {
                    return Err(format!("bad or repeated attribute {key:?} in <{name}>"));
                }
                let after = after.trim_start();
                let quote = after.chars().next().filter(|c| *c == '"' || *c == '\'');
                let quote = quote.ok_or_else(|| format!("unquoted attribute {key} in <{name}>"))?;
                let (value, after) =
                    after[1..].split_once(quote).ok_or_else(|| format!("unterminated attribute {key}"))?;
                check_chars(value)?;
                attrs.push((key.to_string(), value.to_string()));
                body = after;
            };
            if stack.is_empty() {
                roots += 1;
                if roots > 1 {
                    return Err(format!("a second root <{name}>"));
                }
            }
            if !self_closing {
                stack.push(name.to_string());
            }
            elements.push(Element { name: name.to_string(), attrs });
            rest = body;
        }
    }
    if let Some(open) = stack.pop() {
        return Err(format!("<{open}> is never closed"));
    }
    if roots != 1 {
        return Err("no root element".into());
    }
    Ok(elements)
}

/// Reads and parses an SVG written by trihex (panics on malformed XML).
fn read_svg(path: &Path) -> Vec<Element> {
    let text = std::fs::read_to_string(path).unwrap();
    parse_xml(&text).unwrap_or_else(|e| panic!("{}: not well-formed XML: {e}", path.display()))
}

/// The points of a path's `d` (absolute `M`/`L` pairs), and whether it ends with `Z`.
fn path_points(d: &str) -> (Vec<(f64, f64)>, bool) {
    let closed = d.trim_end().ends_with('Z');
    let body = d.trim_end().trim_end_matches('Z');
    let points = body
        .split(['M', 'L'])
        .filter(|s| !s.trim().is_empty())
        .map(|s| {
            let (x, y) = s.split_once(',').unwrap_or_else(|| panic!("pair in {d}"));
            (x.trim().parse().unwrap(), y.trim().parse().unwrap())
        })
        .collect();
    (points, closed)
}

/// Files in `dir` other than `keep`.
fn other_files(dir: &Path, keep: &[&Path]) -> Vec<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| !keep.contains(&p.as_path()))
        .map(|p| p.display().to_string())
        .collect()
}

#[test]
fn the_xml_check_refuses_broken_documents() {
    // Control: the checker must be able to fail.
    assert!(parse_xml(r#"<?xml version="1.0"?><svg a="1"><g><c r='2'/></g><!-- ok --></svg>"#).is_ok());
    for bad in [
        "<svg><g></svg>",
        "<svg><g></g>",
        "<svg a=1/>",
        r#"<svg a="1" a="2"/>"#,
        r#"<svg a="1"b="2"/>"#,
        "<svg/><svg/>",
        "<svg><!-- a -- b --></svg>",
        "<svg>a & b</svg>",
        r#"<svg a="<"/>"#,
        "text<svg/>",
        "<1svg/>",
        "",
    ] {
        assert!(parse_xml(bad).is_err(), "accepted {bad:?}");
    }
}

#[test]
fn svg_pages_have_mm_sizes_a_layer_metadata_and_about_n_dots() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    // Darker to the left: density 1 − x/200.
    let ramp = write_image(&p("ramp.png"), |x, _| (x * 255 / 199) as u8);
    // The 200×100 ramp is wide: a named page turns to landscape unless told otherwise.
    for (image, n, page, orientation, size) in [
        (ramp.clone(), 10_000, "A4", "portrait", ("210mm", "297mm", "0 0 210 297")),
        (ramp.clone(), 10_000, "A4", "auto", ("297mm", "210mm", "0 0 297 210")),
        (PathBuf::from("default"), 20_000, "300x200mm", "portrait", ("300mm", "200mm", "0 0 300 200")),
        (ramp.clone(), 10_000, "8.5x11in", "auto", ("215.9mm", "279.4mm", "0 0 215.9 279.4")),
    ] {
        let out = p("page.svg");
        let n_text = n.to_string();
        let o = stipple(
            &image,
            &out,
            &["-n", &n_text, "--page", page, "--orientation", orientation, "--seed", "5"],
        );
        let line = ok(&o, page);
        let elements = read_svg(&out);
        let svg = &elements[0];
        assert_eq!(svg.name, "svg");
        assert_eq!(
            (svg.attr("width"), svg.attr("height"), svg.attr("viewBox")),
            (Some(size.0), Some(size.1), Some(size.2))
        );
        let layers: Vec<&Element> =
            elements.iter().filter(|e| e.attr("inkscape:groupmode") == Some("layer")).collect();
        assert_eq!(layers.len(), 1, "{page}: one layer");
        assert_eq!(layers[0].attr("inkscape:label"), Some("1 stipples"));
        let circles: Vec<&Element> = elements.iter().filter(|e| e.name == "circle").collect();
        let rel = circles.len() as f64 / n as f64;
        assert!((rel - 1.0).abs() < 0.01, "{page}: {} dots for {n}", circles.len());
        assert!(line.contains(&format!("{} dots", circles.len())), "summary: {line}");
        // Inside the margins (10 mm), radii positive.
        let (pw, ph): (f64, f64) =
            (size.0.trim_end_matches("mm").parse().unwrap(), size.1.trim_end_matches("mm").parse().unwrap());
        for c in &circles {
            let (x, y, r) = (c.num("cx"), c.num("cy"), c.num("r"));
            assert!((10.0..=pw - 10.0).contains(&x) && (10.0..=ph - 10.0).contains(&y) && r > 0.0, "{c:?}");
        }
        let text = std::fs::read_to_string(&out).unwrap();
        for key in ["image:", "mapping: {", "seed: 5", "lambda 37", "polyhex m 3", "table: shipped `blue`"] {
            assert!(text.contains(key), "{page}: metadata lacks {key:?}");
        }
        if image == ramp {
            // 1 × 0.5 domain centred on the page: the middle is x = pw/2. Darker left: more
            // dots there.
            let left = circles.iter().filter(|c| c.num("cx") < pw / 2.0).count() as f64;
            let right = circles.len() as f64 - left;
            // ∫ of 1 − x over the halves: 3/8 and 1/8, a ratio of 3.
            assert!((left / right - 3.0).abs() < 0.3, "left {left} right {right}");
        }
    }
}

#[test]
fn same_seed_same_page_and_dot_size_flags() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let ramp = write_image(&p("ramp.png"), |x, _| (x * 255 / 199) as u8);
    for name in ["a.svg", "b.svg"] {
        ok(&stipple(&ramp, &p(name), &["-n", "3000", "--seed", "9"]), name);
    }
    ok(&stipple(&ramp, &p("c.svg"), &["-n", "3000", "--seed", "10"]), "c");
    let a = std::fs::read(p("a.svg")).unwrap();
    assert_eq!(a, std::fs::read(p("b.svg")).unwrap(), "same seed, different bytes");
    assert_ne!(a, std::fs::read(p("c.svg")).unwrap(), "the seed changes nothing");
    // --dot-mm: every radius the same.
    ok(&stipple(&ramp, &p("m.svg"), &["-n", "3000", "--dot-mm", "0.4"]), "dot-mm");
    let radii: Vec<f64> =
        read_svg(&p("m.svg")).iter().filter(|e| e.name == "circle").map(|c| c.num("r")).collect();
    assert!(radii.iter().all(|&r| r == 0.4), "--dot-mm 0.4");
    // --dot-range: in range, larger where darker (left).
    ok(&stipple(&ramp, &p("r.svg"), &["-n", "3000", "--dot-range", "0.1", "0.6"]), "dot-range");
    let circles: Vec<(f64, f64)> = read_svg(&p("r.svg"))
        .iter()
        .filter(|e| e.name == "circle")
        .map(|c| (c.num("cx"), c.num("r")))
        .collect();
    assert!(circles.iter().all(|&(_, r)| (0.1..=0.6).contains(&r)), "--dot-range bounds");
    let mean = |f: &dyn Fn(f64) -> bool| {
        let v: Vec<f64> = circles.iter().filter(|c| f(c.0)).map(|c| c.1).collect();
        v.iter().sum::<f64>() / v.len() as f64
    };
    let (dark, light) = (mean(&|x| x < 40.0), mean(&|x| x > 170.0));
    // Relative density ≈ 0.9 at the left edge, ≈ 0.1 at the right: radii ≈ 0.55 and 0.15.
    assert!(dark > 0.45 && light < 0.25, "dark {dark} light {light}");
}

#[test]
fn plotter_paths_are_closed_polygons_in_a_shorter_order() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("plot.svg");
    let line = ok(
        &stipple(Path::new("default"), &out, &["-n", "20000", "--plotter", "--pen-mm", "0.25"]),
        "plotter",
    );
    let elements = read_svg(&out);
    let layer = elements.iter().find(|e| e.attr("inkscape:groupmode") == Some("layer")).unwrap();
    assert_eq!(layer.attr("fill"), Some("none"));
    assert_eq!(layer.attr("stroke-width"), Some("0.25"));
    assert_eq!(elements.iter().filter(|e| e.name == "circle").count(), 0, "no circles in plotter mode");
    let paths: Vec<&Element> = elements.iter().filter(|e| e.name == "path").collect();
    assert!((paths.len() as f64 / 20_000.0 - 1.0).abs() < 0.01, "{} paths", paths.len());
    let mut centres = Vec::with_capacity(paths.len());
    for path in &paths {
        let (pts, closed) = path_points(path.attr("d").unwrap());
        let mut distinct = pts.clone();
        distinct.sort_by(|a, b| a.partial_cmp(b).unwrap());
        distinct.dedup();
        assert!(pts.len() >= 3 && distinct.len() >= 3 && closed, "not a closed polygon: {path:?}");
        let n = pts.len() as f64;
        centres.push((pts.iter().map(|p| p.0).sum::<f64>() / n, pts.iter().map(|p| p.1).sum::<f64>() / n));
    }
    // The reported pen-up lengths: ordered shorter than the sampler's order.
    let number_after = |key: &str| -> f64 {
        let at = line.find(key).unwrap_or_else(|| panic!("{key:?} in {line}")) + key.len();
        line[at..].trim_start().split(' ').next().unwrap().parse().unwrap()
    };
    let (pen_up, input) = (number_after("pen-up"), number_after("input order"));
    assert!(pen_up < 0.6 * input, "pen-up {pen_up} mm vs input order {input} mm");
    // The file's order is the reported tour (centres rounded to 0.01 mm).
    let tour: f64 =
        centres.windows(2).map(|w| ((w[1].0 - w[0].0).powi(2) + (w[1].1 - w[0].1).powi(2)).sqrt()).sum();
    assert!((tour / pen_up - 1.0).abs() < 0.01, "file order {tour} mm vs reported {pen_up} mm");
}

#[test]
fn png_and_csv_follow_the_page() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    // Left half black, right half white.
    let half = write_image(&p("half.png"), |x, _| if x < 100 { 0 } else { 255 });
    let o = stipple(
        &half,
        &p("h.svg"),
        &[
            "-n",
            "5000",
            "--png",
            p("h.png").to_str().unwrap(),
            "--dpi",
            "50",
            "--orientation",
            "portrait",
            "--csv",
            p("h.csv").to_str().unwrap(),
        ],
    );
    let line = ok(&o, "png+csv");
    assert!(line.contains("h.png (413×585 px)") && line.contains("h.csv"), "{line}");
    let img = image::open(p("h.png")).unwrap().to_luma8();
    // A4 at 50 dpi: 210 and 297 mm are 413.4 and 584.6 pixels.
    assert_eq!(img.dimensions(), (413, 585));
    // The 190 × 95 mm image sits at x 10..200, y 101..196 mm; px = mm · 50/25.4.
    let ink = |x0: f64, x1: f64, y0: f64, y1: f64| {
        let px = |mm: f64| (mm * 50.0 / 25.4) as u32;
        let mut sum = 0.0;
        for y in px(y0)..px(y1) {
            for x in px(x0)..px(x1) {
                sum += f64::from(255 - img.get_pixel(x, y).0[0]);
            }
        }
        sum / 255.0 / f64::from((px(x1) - px(x0)) * (px(y1) - px(y0)))
    };
    let dark = ink(15.0, 100.0, 105.0, 190.0);
    assert!(dark > 0.05, "ink where the image is black: {dark}");
    assert_eq!(ink(110.0, 200.0, 101.0, 196.0), 0.0, "ink where the image is white");
    assert_eq!(ink(0.0, 210.0, 0.0, 95.0), 0.0, "ink above the image");
    // CSV: header, one row per SVG dot, in page mm (the dark half), y down.
    let text = std::fs::read_to_string(p("h.csv")).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("x_mm,y_mm,radius_mm,level,rank"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    let circles: Vec<Element> = read_svg(&p("h.svg")).into_iter().filter(|e| e.name == "circle").collect();
    assert_eq!(rows.len(), circles.len(), "one CSV row per dot");
    assert!((rows.len() as f64 / 5000.0 - 1.0).abs() < 0.02, "{} rows for 5000", rows.len());
    for (row, c) in rows.iter().zip(&circles) {
        assert_eq!(row.len(), 5);
        assert!(
            (row[0] - c.num("cx")).abs() <= 0.0051 && (row[1] - c.num("cy")).abs() <= 0.0051,
            "{row:?} {c:?}"
        );
        assert!((10.0..=105.0).contains(&row[0]) && (101.0..=196.0).contains(&row[1]), "{row:?}");
        assert!(row[2] > 0.0 && row[3].fract() == 0.0 && row[4].fract() == 0.0 && row[4] < 37.0, "{row:?}");
    }
}

/// The area centroid of a closed polygon.
fn polygon_centroid(p: &[(f64, f64)]) -> (f64, f64) {
    let (mut a, mut cx, mut cy) = (0.0, 0.0, 0.0);
    for i in 0..p.len() {
        let ((x0, y0), (x1, y1)) = (p[i], p[(i + 1) % p.len()]);
        let cross = x0 * y1 - x1 * y0;
        a += cross;
        cx += (x0 + x1) * cross;
        cy += (y0 + y1) * cross;
    }
    (cx / (3.0 * a), cy / (3.0 * a))
}

#[test]
fn tile_borders_go_to_a_percent_layer_around_the_dots_tiles() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let grey = write_image(&p("grey.png"), |_, _| 128);
    let csv = p("g.csv");
    // Without a table every dot is the centroid of its tile: the level-K borders must
    // surround the level-K dots, each the area centroid of one outline.
    let borders = |level: &str| {
        let out = p(&format!("g{level}.svg"));
        let o = stipple(
            &grey,
            &out,
            &["-n", "500", "--lut", "none", "--tile-borders", level, "--csv", csv.to_str().unwrap()],
        );
        let line = ok(&o, "tile borders");
        let elements = read_svg(&out);
        let layers: Vec<(usize, &Element)> = elements
            .iter()
            .enumerate()
            .filter(|(_, e)| e.attr("inkscape:groupmode") == Some("layer"))
            .collect();
        assert_eq!(layers.len(), 2, "the stipples and the borders");
        assert_eq!(layers[0].1.attr("inkscape:label"), Some("1 stipples"));
        let label = format!("% tile borders (level {level})");
        assert_eq!(layers[1].1.attr("inkscape:label"), Some(label.as_str()));
        assert_eq!(layers[1].1.attr("fill"), Some("none"));
        assert!(layers[1].1.attr("clip-path").is_some());
        let outlines: Vec<Vec<(f64, f64)>> = elements[layers[1].0..]
            .iter()
            .filter(|e| e.name == "path")
            .map(|e| {
                let (points, closed) = path_points(e.attr("d").unwrap());
                assert!(closed && points.len() >= 6, "{e:?}");
                points
            })
            .collect();
        assert!(line.contains(&format!("{} level-{level} tile borders", outlines.len())), "{line}");
        let text = std::fs::read_to_string(&out).unwrap();
        assert!(text.contains(&format!("tile borders: level {level}")), "metadata");
        outlines.iter().map(|o| polygon_centroid(o)).collect::<Vec<_>>()
    };
    let centroids3 = borders("3");
    let text = std::fs::read_to_string(&csv).unwrap();
    let dots: Vec<(f64, f64, u32)> = text
        .lines()
        .skip(1)
        .map(|l| {
            let v: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (v[0], v[1], v[3] as u32)
        })
        .collect();
    let level3: Vec<(f64, f64)> = dots.iter().filter(|d| d.2 == 3).map(|d| (d.0, d.1)).collect();
    assert!(level3.len() >= 400, "{} of {} dots at level 3", level3.len(), dots.len());
    // Coordinates have 0.01 mm: an outline's centroid is within 0.02 mm of its tile's dot.
    let on_a_centroid = |centroids: &[(f64, f64)]| {
        level3.iter().filter(|d| centroids.iter().any(|c| (c.0 - d.0).hypot(c.1 - d.1) < 0.02)).count()
    };
    assert_eq!(on_a_centroid(&centroids3), level3.len(), "every level-3 dot is a level-3 tile's centroid");
    // The control: level-2 outlines are not around the level-3 dots.
    let centroids2 = borders("2");
    assert!(
        on_a_centroid(&centroids2) < level3.len() / 10,
        "level-2 outlines match {}",
        on_a_centroid(&centroids2)
    );
}

#[test]
fn an_all_white_image_gives_an_empty_layer() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let white = write_image(&p("white.png"), |_, _| 255);
    let o = stipple(
        &white,
        &p("w.svg"),
        &[
            "-n",
            "1000",
            "--png",
            p("w.png").to_str().unwrap(),
            "--dpi",
            "20",
            "--csv",
            p("w.csv").to_str().unwrap(),
        ],
    );
    let line = ok(&o, "white");
    assert!(line.contains("0 dots"), "stdout: {line}");
    assert!(stderr(&o).contains("0 dots") && stderr(&o).contains("no density"), "stderr: {}", stderr(&o));
    let elements = read_svg(&p("w.svg"));
    assert!(elements.iter().any(|e| e.attr("inkscape:groupmode") == Some("layer")), "the empty layer");
    assert!(!elements.iter().any(|e| e.name == "circle"), "dots on a white image");
    assert!(
        image::open(p("w.png")).unwrap().to_luma8().pixels().all(|p| p.0[0] == 255),
        "ink on a white page"
    );
    assert_eq!(std::fs::read_to_string(p("w.csv")).unwrap(), "x_mm,y_mm,radius_mm,level,rank\n");
}

#[test]
fn bad_inputs_are_refused_and_leave_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let good = write_image(&p("good.png"), |x, _| x as u8);
    std::fs::write(p("corrupt.png"), b"this is not an image, only text pretending to be one").unwrap();
    std::fs::write(p("empty.png"), b"").unwrap();
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(p("truncated.png"), &bytes[..bytes.len() / 2]).unwrap();
    image::GrayImage::new(40_000, 1).save(p("huge.png")).unwrap();
    std::fs::write(p("file.txt"), b"a file, not a folder").unwrap();
    let inputs: Vec<PathBuf> =
        ["good.png", "corrupt.png", "empty.png", "truncated.png", "huge.png", "file.txt"]
            .iter()
            .map(|n| p(n))
            .collect();
    let out = p("out.svg");
    let png = p("out.png");
    let (png_s, out_s) = (png.to_str().unwrap(), out.to_str().unwrap());
    let cases: Vec<(&str, PathBuf, Vec<&str>, PathBuf, &str)> = vec![
        ("missing file", p("missing.png"), vec!["-n", "100"], out.clone(), "does not exist"),
        ("corrupt file", p("corrupt.png"), vec!["-n", "100"], out.clone(), "corrupt.png"),
        ("empty file", p("empty.png"), vec!["-n", "100"], out.clone(), "empty.png"),
        ("truncated file", p("truncated.png"), vec!["-n", "100"], out.clone(), "truncated.png"),
        ("huge image", p("huge.png"), vec!["-n", "100"], out.clone(), "32768"),
        ("N = 0", good.clone(), vec!["-n", "0"], out.clone(), "-n 0"),
        ("absurd N", good.clone(), vec!["-n", "1000000000000"], out.clone(), "1000000000000"),
        ("--gamma -1", good.clone(), vec!["-n", "100", "--gamma", "-1"], out.clone(), "-1"),
        ("--gamma 0", good.clone(), vec!["-n", "100", "--gamma", "0"], out.clone(), "gamma"),
        ("missing output folder", good.clone(), vec!["-n", "100"], p("nowhere/out.svg"), "does not exist"),
        ("output under a file", good.clone(), vec!["-n", "100"], p("file.txt/out.svg"), "file.txt"),
        ("output is a folder", good.clone(), vec!["-n", "100"], dir.path().to_path_buf(), "folder"),
        (
            "csv folder missing",
            good.clone(),
            vec!["-n", "100", "--csv", "nowhere/x.csv"],
            out.clone(),
            "nowhere",
        ),
        ("--dpi 5", good.clone(), vec!["-n", "100", "--png", png_s, "--dpi", "5"], out.clone(), "dpi"),
        (
            "--dpi 4800 on A0",
            good.clone(),
            vec!["-n", "100", "--png", png_s, "--dpi", "4800", "--page", "A0"],
            out.clone(),
            "30000",
        ),
        ("--png = -o", good.clone(), vec!["-n", "100", "--png", out_s], out.clone(), "same file"),
        (
            "--dot-range 2 1",
            good.clone(),
            vec!["-n", "100", "--dot-range", "2", "1"],
            out.clone(),
            "--dot-range",
        ),
        ("--dot-mm 0", good.clone(), vec!["-n", "100", "--dot-mm", "0"], out.clone(), "--dot-mm"),
        ("--page B9", good.clone(), vec!["-n", "100", "--page", "B9"], out.clone(), "B9"),
        ("--margin 200", good.clone(), vec!["-n", "100", "--margin", "200"], out.clone(), "margin"),
        (
            "--pen-mm 9",
            good.clone(),
            vec!["-n", "100", "--plotter", "--pen-mm", "9"],
            out.clone(),
            "--pen-mm",
        ),
        (
            "--tile-borders 6",
            good.clone(),
            vec!["-n", "100", "--tile-borders", "6"],
            out.clone(),
            "more than 200000",
        ),
        (
            "--tile-borders 99",
            good.clone(),
            vec!["-n", "100", "--tile-borders", "99"],
            out.clone(),
            "--tile-borders 99",
        ),
    ];
    for (what, image, extra, output, needle) in cases {
        let o = stipple(&image, &output, &extra);
        assert_refused(&o, what);
        assert!(stderr(&o).contains(needle), "{what}: {:?} lacks {needle:?}", stderr(&o));
        let keep: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
        assert!(
            other_files(dir.path(), &keep).is_empty(),
            "{what}: left {:?}",
            other_files(dir.path(), &keep)
        );
    }
    // A folder without write permission (only meaningful when not running as root, whom
    // permissions do not stop: then the case is skipped).
    let ro = p("read-only");
    std::fs::create_dir(&ro).unwrap();
    let mut perms = std::fs::metadata(&ro).unwrap().permissions();
    perms.set_readonly(true);
    std::fs::set_permissions(&ro, perms.clone()).unwrap();
    if std::fs::write(ro.join("probe"), b"").is_err() {
        let o = stipple(&good, &ro.join("out.svg"), &["-n", "100"]);
        assert_refused(&o, "read-only folder");
        assert!(stderr(&o).contains("cannot create files"), "{}", stderr(&o));
        assert_eq!(std::fs::read_dir(&ro).unwrap().count(), 0, "files in the read-only folder");
    }
    #[allow(clippy::permissions_set_readonly_false)]
    perms.set_readonly(false);
    std::fs::set_permissions(&ro, perms).unwrap();
}

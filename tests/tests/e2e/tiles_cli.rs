//! `trihex tiles`: the tile tree as CSV and the tiles of a level as SVG, on the unit square or a
//! window of it. λ = 7 keeps library generation short.

use trihex_tests::{assert_refused, stderr, trihex};

/// Runs `trihex tiles` with λ = 7 and `extra` arguments.
fn tiles(extra: &[&str]) -> std::process::Output {
    let mut args = vec!["tiles", "--lambda", "7"];
    args.extend_from_slice(extra);
    trihex(&args)
}

/// One CSV row.
#[derive(Debug)]
struct Row {
    level: u32,
    tile: usize,
    parent: Option<usize>,
    rank: u32,
    c: (f64, f64),
}

/// Reads the tile CSV, checking the header and the column count.
fn read_rows(path: &std::path::Path) -> Vec<Row> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("level,tile,parent,shape,rank,cx,cy"));
    lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            assert_eq!(f.len(), 7, "row {l}");
            let _shape: usize = f[3].parse().unwrap();
            Row {
                level: f[0].parse().unwrap(),
                tile: f[1].parse().unwrap(),
                parent: (!f[2].is_empty()).then(|| f[2].parse().unwrap()),
                rank: f[4].parse().unwrap(),
                c: (f[5].parse().unwrap(), f[6].parse().unwrap()),
            }
        })
        .collect()
}

/// Tags of an XML-ish text balance (comments and self-closing tags skipped).
fn balanced(text: &str) -> bool {
    let mut open: Vec<String> = Vec::new();
    let mut rest = text;
    while let Some(i) = rest.find('<') {
        rest = &rest[i..];
        if rest.starts_with("<!--") {
            let Some(end) = rest.find("-->") else { return false };
            rest = &rest[end + 3..];
            continue;
        }
        let Some(end) = rest.find('>') else { return false };
        let tag = &rest[1..end];
        rest = &rest[end + 1..];
        if let Some(name) = tag.strip_prefix('/') {
            if open.pop().as_deref() != Some(name.trim()) {
                return false;
            }
        } else if !tag.ends_with('/') {
            open.push(tag.split_whitespace().next().unwrap_or("").to_owned());
        }
    }
    open.is_empty()
}

#[test]
fn csv_lists_a_tree_with_the_last_level_in_the_window() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    for (name, extra) in [
        ("a.csv", &["--level", "4"][..]),
        ("b.csv", &["--level", "4"]),
        ("r.csv", &["--level", "4", "--regular"]),
        ("w.csv", &["--level", "5", "--window", "0.25", "0.5", "0.5"]),
    ] {
        let mut args = extra.to_vec();
        let out = path(name);
        args.extend_from_slice(&["--csv", out.to_str().unwrap()]);
        let o = tiles(&args);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    let a = std::fs::read(path("a.csv")).unwrap();
    assert_eq!(a, std::fs::read(path("b.csv")).unwrap(), "reruns differ");
    assert_ne!(a, std::fs::read(path("r.csv")).unwrap(), "--regular changes nothing");
    let expect = |level| trihex::tiling::traverse::tiles_per_unit_square(7, 3, level);
    for (name, level, expected) in [("a.csv", 4, expect(4)), ("w.csv", 5, expect(5) * 0.25)] {
        let rows = read_rows(&path(name));
        assert_eq!(rows[0].level, 0);
        assert_eq!(rows[0].parent, None);
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.tile, i, "{name}: tile = row index");
            if let Some(p) = r.parent {
                assert!(p < i && rows[p].level + 1 == r.level, "{name}: parent of row {i}");
                assert!(r.rank < 7);
            } else {
                assert_eq!(i, 0, "{name}: only the root has no parent");
            }
            // Every listed tile below level K has a listed child.
            if r.level < level {
                assert!(rows.iter().any(|c| c.parent == Some(i)), "{name}: row {i} has no child");
            }
        }
        let last: Vec<&Row> = rows.iter().filter(|r| r.level == level).collect();
        assert!(
            last.iter().all(|r| (0.0..1.0).contains(&r.c.0) && (0.0..1.0).contains(&r.c.1)),
            "{name}: last-level centroids outside [0,1)²"
        );
        let rel = last.len() as f64 / expected;
        assert!(
            (0.75..1.25).contains(&rel),
            "{name}: {} tiles at level {level}, about {expected} expected",
            last.len()
        );
    }
}

#[test]
fn svg_is_well_formed_and_zooms() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.svg");
    for extra in
        [&["--level", "4"][..], &["--level", "5", "--window", "0.4", "0.4", "0.2", "--color", "rank"]]
    {
        let mut args = extra.to_vec();
        args.extend_from_slice(&["--svg", out.to_str().unwrap()]);
        let o = tiles(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        let svg = std::fs::read_to_string(&out).unwrap();
        assert!(
            svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""),
            "{}",
            &svg[..80.min(svg.len())]
        );
        assert!(svg.trim_end().ends_with("</svg>"));
        assert!(svg.contains("viewBox=\"0 0 1 1\""));
        assert!(balanced(&svg), "unbalanced tags");
        assert!(!balanced("<svg><g></svg>"), "the checker must catch imbalance");
        let paths = svg.matches("<path fill=\"#").count();
        assert!(paths > 20, "{paths} tiles drawn");
    }
}

#[test]
fn bad_tile_requests_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("t.csv");
    let csv = out.to_str().unwrap();
    assert_refused(
        &tiles(&["--level", "2", "--window", "0.5", "0.5", "0.6", "--csv", csv]),
        "window outside",
    );
    assert_refused(&tiles(&["--level", "2", "--window", "0.5", "0.5", "0", "--csv", csv]), "W = 0");
    assert_refused(&tiles(&["--level", "2", "--window", "0.5", "0.5", "-0.1", "--csv", csv]), "W < 0");
    assert_refused(&tiles(&["--level", "35", "--csv", csv]), "beyond the deepest level");
    assert_refused(&tiles(&["--level", "12", "--csv", csv]), "absurd tile count");
    assert_refused(&tiles(&["--level", "9", "--svg", csv]), "absurd SVG");
    assert_refused(&tiles(&["--level", "2"]), "no output");
    assert_refused(&trihex(&["tiles", "--lambda", "8", "--level", "2", "--csv", csv]), "λ = 8");
    assert_refused(&tiles(&["--level", "2", "--polyhex", "0", "--csv", csv]), "m = 0");
    assert!(!out.exists(), "no output after a refusal");
}

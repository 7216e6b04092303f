//! `trihex sample --lut none`: tile centroids of the unit square, about N of them, seeded and
//! reproducible, following the point-file convention. λ = 7 keeps library generation short.

use trihex_tests::{assert_refused, read_xy, stderr, trihex};

/// Runs `trihex sample --lut none` with λ = 7 and `extra` arguments, writing `out`.
fn sample(out: &std::path::Path, extra: &[&str]) -> std::process::Output {
    let mut args = vec!["sample", "--lut", "none", "--lambda", "7", "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    trihex(&args)
}

#[test]
fn centroids_are_about_n_in_the_unit_square_and_reproducible() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    for (name, extra) in [
        ("a.csv", &["--count", "2000", "--seed", "3"][..]),
        ("b.csv", &["--count", "2000", "--seed", "3"]),
        ("c.csv", &["--count", "2000", "--seed", "4"]),
        ("r.csv", &["--count", "2000", "--seed", "3", "--regular"]),
        ("a.thp", &["--count", "2000", "--seed", "3"]),
    ] {
        let o = sample(&path(name), extra);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    let a = std::fs::read(path("a.csv")).unwrap();
    assert!(a.starts_with(b"x,y\n"), "CSV header");
    assert_eq!(a, std::fs::read(path("b.csv")).unwrap(), "same seed, different bytes");
    assert_ne!(a, std::fs::read(path("c.csv")).unwrap(), "the seed changes nothing");
    assert_ne!(a, std::fs::read(path("r.csv")).unwrap(), "--regular changes nothing");
    let pts = read_xy(&path("a.csv"));
    assert!(pts.iter().all(|(x, y)| (0.0..1.0).contains(x) && (0.0..1.0).contains(y)), "outside [0,1)²");
    let rel = pts.len() as f64 / 2000.0;
    assert!((0.75..1.25).contains(&rel), "{} points for 2000", pts.len());
    let mut sorted = pts.clone();
    sorted.sort_by(|p, q| p.partial_cmp(q).unwrap());
    sorted.dedup();
    assert_eq!(sorted.len(), pts.len(), "one point per tile: no duplicates");
    let thp = std::fs::read(path("a.thp")).unwrap();
    assert!(thp.starts_with(b"TRIHEXPT"), "binary point file for .thp");
    // The rank-prefix layout: also about N points, other points.
    let o = sample(&path("p.csv"), &["--count", "2000", "--seed", "3", "--rank-prefix"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let prefix = read_xy(&path("p.csv"));
    assert!((0.75..1.25).contains(&(prefix.len() as f64 / 2000.0)), "{} rank-prefix points", prefix.len());
    assert_ne!(prefix, pts, "--rank-prefix changes nothing");
    // Counts scale: 8× the points.
    let o = sample(&path("big.csv"), &["--count", "16000"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let n = read_xy(&path("big.csv")).len() as f64;
    assert!((0.75..1.25).contains(&(n / 16000.0)), "{n} points for 16000");
}

#[test]
fn bad_sample_requests_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    assert_refused(&sample(&out, &["--count", "0"]), "N = 0");
    assert_refused(&sample(&out, &["--count", "200000000"]), "N beyond the limit");
    assert_refused(&sample(&out, &["--count", "100", "--lambda", "8"]), "λ = 8");
    assert_refused(&sample(&out, &["--count", "100", "--polyhex", "5"]), "m = 5");
    let o = trihex(&["sample", "--lut", "bnot", "--count", "100", "-o", out.to_str().unwrap()]);
    assert_refused(&o, "unknown LUT");
    let o = trihex(&["sample", "--count", "100", "-o", out.to_str().unwrap()]);
    assert_refused(&o, "--lut missing");
    assert!(!out.exists(), "no output after a refusal");
}

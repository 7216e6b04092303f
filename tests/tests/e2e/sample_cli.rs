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
        ("e.csv", &["--count", "2e3", "--seed", "3"]),
    ] {
        let o = sample(&path(name), extra);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
    }
    let a = std::fs::read(path("a.csv")).unwrap();
    assert!(a.starts_with(b"x,y\n"), "CSV header");
    assert_eq!(a, std::fs::read(path("b.csv")).unwrap(), "same seed, different bytes");
    assert_eq!(a, std::fs::read(path("e.csv")).unwrap(), "--count 2e3 is --count 2000");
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
    assert_refused(&sample(&out, &["--count", "2e8"]), "N beyond the limit, scientific notation");
    assert_refused(&sample(&out, &["--count", "1.5"]), "a fractional count");
    assert_refused(&sample(&out, &["--count", "-1e3"]), "a negative count");
    assert_refused(&sample(&out, &["--count", "100", "--lambda", "8"]), "λ = 8");
    assert_refused(&sample(&out, &["--count", "100", "--polyhex", "5"]), "m = 5");
    let o = trihex(&["sample", "--lut", "bnot", "--count", "100", "-o", out.to_str().unwrap()]);
    assert_refused(&o, "unknown LUT");
    assert!(!out.exists(), "no output after a refusal");
    // --lut is optional (default blue on the default tiling): the same file as --lut blue, and
    // not the one of --lut none (the control).
    let o = trihex(&["sample", "--count", "100", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let with = |lut: &str| {
        let file = dir.path().join(format!("with_{lut}.csv"));
        let o = trihex(&["sample", "--lut", lut, "--count", "100", "-o", file.to_str().unwrap()]);
        assert!(o.status.success(), "--lut {lut}: {}", stderr(&o));
        std::fs::read(&file).unwrap()
    };
    let default = std::fs::read(&out).unwrap();
    assert_eq!(default, with("blue"), "the default table is blue");
    assert_ne!(default, with("none"));
    assert_ne!(default, with("step"));
    // On another tiling the default is none (the shipped tables are for the default tiling).
    let o = trihex(&["sample", "--count", "100", "--lambda", "19", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_refused(
        &trihex(&[
            "sample",
            "--count",
            "100",
            "--lambda",
            "19",
            "--lut",
            "step",
            "-o",
            out.to_str().unwrap(),
        ]),
        "step on λ = 19",
    );
}

/// Adaptive sampling from an image and a procedural density: the count within 1% of N,
/// byte-identical files for 1 and 2 threads, samples only where the density is positive.
#[test]
fn density_sampling_counts_and_is_identical_across_thread_counts() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let camera = trihex_tests::workspace_root().join("resources/images/camera.png");
    let camera = camera.to_str().unwrap();
    for threads in ["1", "2"] {
        let out = path(&format!("t{threads}.csv"));
        let o = trihex(&[
            "sample",
            "-n",
            "20000",
            "--density",
            camera,
            "--threads",
            threads,
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    let one = std::fs::read(path("t1.csv")).unwrap();
    assert!(one.starts_with(b"x,y,radius,level,rank\n"), "header");
    assert_eq!(one, std::fs::read(path("t2.csv")).unwrap(), "1 and 2 threads differ");
    let pts = read_xy(&path("t1.csv"));
    assert!((pts.len() as f64 / 20_000.0 - 1.0).abs() <= 0.01, "{} points", pts.len());
    // A half-white image: nothing on the white half; the control, light grey, has points there.
    for (grey, expect) in [(255u8, false), (240, true)] {
        let img = image::GrayImage::from_fn(64, 64, |x, _| image::Luma([if x < 32 { 0 } else { grey }]));
        let file = path(&format!("step{grey}.png"));
        img.save(&file).unwrap();
        let out = path(&format!("step{grey}.csv"));
        let o = trihex(&[
            "sample",
            "-n",
            "20000",
            "--density",
            file.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
        let right = read_xy(&out).iter().filter(|(x, _)| *x >= 0.5).count();
        assert_eq!(right > 0, expect, "grey {grey}: {right} points on the right half");
    }
    // A zero density: an empty point file, said so, exit 0.
    let out = path("zero.csv");
    let o = trihex(&["sample", "-n", "1000", "--density-fn", "constant:0", "-o", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("0 samples"), "{}", stderr(&o));
    assert!(read_xy(&out).is_empty());
    // A window: N points inside it.
    let out = path("win.csv");
    let o = trihex(&[
        "sample",
        "-n",
        "5000",
        "--density-fn",
        "julia",
        "--window",
        "0.4",
        "0.4",
        "0.2",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let pts = read_xy(&out);
    assert!(pts.iter().all(|&(x, y)| (0.4..=0.6).contains(&x) && (0.4..=0.6).contains(&y)));
    assert!((pts.len() as f64 / 5000.0 - 1.0).abs() <= 0.02, "{} points in the window", pts.len());
}

#[test]
fn bad_density_inputs_are_refused_without_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out.csv");
    let o = out.to_str().unwrap();
    let empty = dir.path().join("empty.png");
    std::fs::write(&empty, b"").unwrap();
    let corrupt = dir.path().join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really").unwrap();
    let camera = trihex_tests::workspace_root().join("resources/images/camera.png");
    for (what, args) in [
        ("missing image", vec!["--density", "/nonexistent/x.png"]),
        ("empty image", vec!["--density", empty.to_str().unwrap()]),
        ("corrupt image", vec!["--density", corrupt.to_str().unwrap()]),
        ("bad gamma", vec!["--density", camera.to_str().unwrap(), "--gamma", "-1"]),
        ("NaN sigma", vec!["--density-fn", "gaussian:0.5,0.5,nan"]),
        ("unknown function", vec!["--density-fn", "mandelbrot"]),
        ("negative window", vec!["--density-fn", "ramp", "--window", "0", "0", "-1"]),
        ("window outside", vec!["--density-fn", "ramp", "--window", "3", "3", "1"]),
    ] {
        let mut a = vec!["sample", "-n", "1000", "-o", o];
        a.extend(args);
        assert_refused(&trihex(&a), what);
        assert!(!out.exists(), "{what}: output written");
    }
    for n in ["0", "1000000000000"] {
        let r = trihex(&["sample", "-n", n, "--density-fn", "ramp", "-o", o]);
        assert_refused(&r, n);
        assert!(!out.exists());
    }
    let r = trihex(&["sample", "-n", "1000", "--density-fn", "ramp", "-o", "/nonexistent-dir/x.csv"]);
    assert_refused(&r, "unwritable output");
}

/// `--max-level L`: no sample deeper than L, and the darkest areas saturate (fewer points
/// than asked for); the control without a limit has deeper samples. L = 0 is refused.
#[test]
fn a_level_limit_caps_the_level_column() {
    let dir = tempfile::tempdir().unwrap();
    let camera = trihex_tests::workspace_root().join("resources/images/camera.png");
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["sample", "-n", "20000", "--density", camera.to_str().unwrap()];
        args.extend_from_slice(extra);
        args.extend_from_slice(&["-o", out.to_str().unwrap()]);
        let o = trihex(&args);
        assert!(o.status.success(), "{name}: {}", stderr(&o));
        let text = std::fs::read_to_string(&out).unwrap();
        text.lines().skip(1).map(|l| l.split(',').nth(3).unwrap().parse::<u32>().unwrap()).collect::<Vec<_>>()
    };
    let free = run("free.csv", &[]);
    let deepest = *free.iter().max().unwrap();
    let limit = (deepest - 1).to_string();
    let capped = run("capped.csv", &["--max-level", &limit]);
    assert!(free.iter().any(|&l| l >= deepest), "the control has level-{deepest} samples");
    assert!(capped.iter().all(|&l| l < deepest), "a sample below the limit {limit}");
    assert!(capped.len() < free.len(), "{} capped against {} free", capped.len(), free.len());
    let out = dir.path().join("zero.csv");
    let o = trihex(&["sample", "-n", "100", "--max-level", "0", "-o", out.to_str().unwrap()]);
    assert_refused(&o, "--max-level 0");
    assert!(!out.exists());
}

/// `--transition per-parent` reaches the sampler: with the shipped table, uniform samples at a
/// fractional rank range (10⁴ points land at about 5.7) differ from `blend`'s, with the same
/// count (the transition moves samples, it does not emit them); without the flag a run takes
/// the table's own: `paths` for `blue`, whose metadata names it, `blend` for `step`, baked
/// without it (each the control of the other). A bad value is refused. (That the two
/// agree at whole rank ranges is `sampler::tests::transitions_agree_at_whole_rank_ranges_only`.)
#[test]
fn the_transition_flag_moves_samples_between_columns() {
    let dir = tempfile::tempdir().unwrap();
    let run = |name: &str, extra: &[&str]| {
        let out = dir.path().join(name);
        let mut args = vec!["sample", "-n", "10000", "--density-fn", "constant", "-o", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        let o = trihex(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        std::fs::read(&out).unwrap()
    };
    let blend = run("b.csv", &["--transition", "blend"]);
    let per_parent = run("p.csv", &["--transition", "per-parent"]);
    assert_ne!(blend, per_parent, "between columns the transitions differ");
    let paths = run("t.csv", &["--transition", "paths"]);
    assert_ne!(paths, per_parent, "blue's path sets move the samples");
    assert_eq!(paths, run("d.csv", &[]), "blue is baked for its path sets");
    // Of the two, step's default is not per-parent: blend.
    let step = run("s.csv", &["--lut", "step"]);
    assert_ne!(step, run("sp.csv", &["--lut", "step", "--transition", "per-parent"]), "step is blended");
    let lines = |b: &[u8]| b.iter().filter(|&&c| c == b'\n').count() as f64;
    assert!(
        (lines(&blend) / lines(&per_parent) - 1.0).abs() < 0.002,
        "{} and {} lines",
        lines(&blend),
        lines(&per_parent)
    );
    let bad = dir.path().join("x.csv");
    let o = trihex(&["sample", "-n", "100", "--transition", "sideways", "-o", bad.to_str().unwrap()]);
    assert_refused(&o, "sideways");
    assert!(!bad.exists());
}

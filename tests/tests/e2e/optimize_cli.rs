//! `trihex optimize`: the optimizers alone, from white noise, N = 1024. Each result is measured
//! with `trihex spectrum` against its control, `--iterations 0` (the starting white noise).

use std::path::Path;

use trihex_tests::{assert_refused, read_xy, stderr, stdout, trihex};

/// Runs `trihex optimize TARGET -n 1024 -o out` with `extra` arguments; asserts success.
fn optimize(target: &str, out: &Path, extra: &[&str]) {
    let mut args = vec!["optimize", target, "-n", "1024", "-o", out.to_str().unwrap()];
    args.extend_from_slice(extra);
    let o = trihex(&args);
    assert!(o.status.success(), "{target} {extra:?}: {}", stderr(&o));
}

/// The `trihex spectrum --json` object of a point file, and its radial curve as
/// (f/√N, power) rows.
fn spectrum(points: &Path) -> (serde_json::Value, Vec<(f64, f64)>) {
    let curve = points.with_extension("curve.csv");
    let o = trihex(&["spectrum", points.to_str().unwrap(), "--json", "--csv", curve.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("spectrum JSON");
    let text = std::fs::read_to_string(&curve).unwrap();
    let rows = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',').map(|v| v.parse::<f64>().unwrap());
            (f.next().unwrap(), f.next().unwrap())
        })
        .collect();
    (json, rows)
}

/// A scalar of the spectrum JSON.
fn scalar(json: &serde_json::Value, key: &str) -> f64 {
    json[key].as_f64().unwrap_or_else(|| panic!("no {key} in {json}"))
}

/// Mean radial power over the annuli below `nu` (f/√N).
fn mean_power_below(curve: &[(f64, f64)], nu: f64) -> f64 {
    let low: Vec<f64> = curve.iter().filter(|(f, _)| *f < nu).map(|(_, p)| *p).collect();
    assert!(!low.is_empty(), "no annulus below {nu}");
    low.iter().sum::<f64>() / low.len() as f64
}

#[test]
fn gbn_output_is_blue_noise_and_its_control_is_white() {
    let dir = tempfile::tempdir().unwrap();
    let (gbn, control) = (dir.path().join("gbn.csv"), dir.path().join("white.csv"));
    optimize("gbn", &gbn, &[]);
    optimize("gbn", &control, &["--iterations", "0"]);
    let text = std::fs::read(&gbn).unwrap();
    assert!(text.starts_with(b"x,y\n"), "CSV header");
    let pts = read_xy(&gbn);
    assert_eq!(pts.len(), 1024);
    assert!(pts.iter().all(|(x, y)| (0.0..1.0).contains(x) && (0.0..1.0).contains(y)), "outside [0,1)²");
    let p_low = scalar(&spectrum(&gbn).0, "p_low");
    assert!(p_low <= 0.01, "gbn P_low = {p_low}");
    let white = scalar(&spectrum(&control).0, "p_low");
    assert!(white > 0.5, "control P_low = {white}");
}

#[test]
fn a_step_target_empties_the_low_frequencies_and_its_control_does_not() {
    let dir = tempfile::tempdir().unwrap();
    let (step, control) = (dir.path().join("step.csv"), dir.path().join("white.csv"));
    optimize("step:0.4", &step, &[]);
    optimize("step:0.4", &control, &["--iterations", "0"]);
    assert_eq!(read_xy(&step).len(), 1024);
    // Below 0.9·ν0 = 0.36 (P_low averages up to 0.5, past the step, where the target is 1).
    let low = mean_power_below(&spectrum(&step).1, 0.36);
    assert!(low <= 0.1, "step:0.4: mean power below 0.36 = {low}");
    let white = mean_power_below(&spectrum(&control).1, 0.36);
    assert!(white > 0.5, "control: mean power below 0.36 = {white}");
}

#[test]
fn lloyd_spreads_the_points_far_beyond_white_noise() {
    let dir = tempfile::tempdir().unwrap();
    let (cvt, control) = (dir.path().join("lloyd.csv"), dir.path().join("white.csv"));
    optimize("lloyd", &cvt, &[]);
    optimize("lloyd", &control, &["--iterations", "0"]);
    let pts = read_xy(&cvt);
    assert_eq!(pts.len(), 1024);
    assert!(pts.iter().all(|(x, y)| (0.0..1.0).contains(x) && (0.0..1.0).contains(y)), "outside [0,1)²");
    let delta = scalar(&spectrum(&cvt).0, "delta_min");
    let white = scalar(&spectrum(&control).0, "delta_min");
    assert!(delta >= 0.5 && white <= 0.1, "δ_min: lloyd {delta}, white noise {white}");
}

/// `--gbn-sigma`: a narrower kernel orders the points more (measured at N = 4096, 10 sets:
/// radial peak 5.35 at σ 0.6, 3.82 at the default 0.7, 2.68 at 0.8); the default and 0.7 give
/// the same bytes, and the JSON names σ.
#[test]
fn the_gbn_kernel_width_sets_the_peak() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    let peak = |sigma: &str| {
        let out = path(&format!("s{sigma}.csv"));
        optimize("gbn", &out, &["--gbn-sigma", sigma]);
        scalar(&spectrum(&out).0, "peak")
    };
    let (narrow, default, wide) = (peak("0.6"), peak("0.7"), peak("0.8"));
    assert!(narrow > default + 0.5 && default > wide + 0.5, "peaks {narrow} / {default} / {wide}");
    optimize("gbn", &path("default.csv"), &[]);
    assert_eq!(std::fs::read(path("default.csv")).unwrap(), std::fs::read(path("s0.7.csv")).unwrap());
    let o = trihex(&[
        "optimize",
        "gbn",
        "-n",
        "64",
        "--gbn-sigma",
        "0.9",
        "--json",
        "-o",
        path("j.csv").to_str().unwrap(),
    ]);
    let json: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("optimize JSON");
    assert_eq!(json["sigma"].as_f64(), Some(0.9), "{json}");
}

#[test]
fn bad_optimize_requests_are_refused_before_any_file() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let o = out.to_str().unwrap();
    let missing = dir.path().join("nowhere/x.csv");
    for (args, names) in [
        (vec!["optimize", "nope", "-n", "1024", "-o", o], "\"nope\""),
        (vec!["optimize", "gbn", "-n", "1", "-o", o], "-n 1"),
        (vec!["optimize", "lloyd", "-n", "2", "-o", o], "-n 2"),
        (vec!["optimize", "gbn", "-n", "5000000", "-o", o], "-n 5000000"),
        (vec!["optimize", "step:NaN", "-n", "1024", "-o", o], "NaN"),
        (vec!["optimize", "step:0.9", "-n", "1024", "-o", o], "0.9"),
        (vec!["optimize", "peak:0.4,2", "-n", "1024", "-o", o], "peak:0.4,2"),
        (vec!["optimize", "gbn", "-n", "1024", "-o", missing.to_str().unwrap()], "does not exist"),
        (vec!["optimize", "gbn", "-n", "1024", "--gbn-sigma", "0.05", "-o", o], "--gbn-sigma 0.05"),
        (vec!["optimize", "gbn", "-n", "1024", "--gbn-sigma", "NaN", "-o", o], "--gbn-sigma NaN"),
        (vec!["optimize", "lloyd", "-n", "1024", "--gbn-sigma", "0.7", "-o", o], "--gbn-sigma"),
    ] {
        let r = trihex(&args);
        assert_refused(&r, names);
        assert!(stderr(&r).contains(names), "{args:?}: the message does not name {names}: {}", stderr(&r));
    }
    assert!(!out.exists() && !missing.exists(), "a refused run wrote a file");
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 0, "files left behind");
}

#[test]
fn the_seed_decides_the_output_and_json_names_it() {
    let dir = tempfile::tempdir().unwrap();
    let path = |name: &str| dir.path().join(name);
    for (name, seed) in [("a.csv", "5"), ("b.csv", "5"), ("c.csv", "6")] {
        optimize("step:0.3", &path(name), &["--seed", seed, "--iterations", "20"]);
    }
    let a = std::fs::read(path("a.csv")).unwrap();
    assert_eq!(a, std::fs::read(path("b.csv")).unwrap(), "same seed, different bytes");
    assert_ne!(a, std::fs::read(path("c.csv")).unwrap(), "the seed changes nothing");
    for target in ["gbn", "lloyd"] {
        let (x, y) = (path(&format!("{target}_x.csv")), path(&format!("{target}_y.csv")));
        optimize(target, &x, &["--seed", "5", "--iterations", "10"]);
        optimize(target, &y, &["--seed", "5", "--iterations", "10"]);
        assert_eq!(
            std::fs::read(&x).unwrap(),
            std::fs::read(&y).unwrap(),
            "{target}: same seed, other bytes"
        );
    }
    let out = path("j.csv");
    let o = trihex(&[
        "optimize",
        "gbn",
        "-n",
        "1024",
        "--seed",
        "9",
        "--iterations",
        "3",
        "--json",
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let json: serde_json::Value = serde_json::from_str(stdout(&o).trim()).expect("one JSON object");
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    // gbn adds its kernel width.
    assert_eq!(keys, ["file", "points", "optimizer", "target", "iterations", "seed", "seconds", "sigma"]);
    assert_eq!(
        (json["points"].as_u64(), json["iterations"].as_u64(), json["seed"].as_u64()),
        (Some(1024), Some(3), Some(9))
    );
    assert_eq!(json["optimizer"], "gbn");
    let o = trihex(&["optimize", "lloyd", "-n", "1024", "-o", out.to_str().unwrap()]);
    let line = stdout(&o);
    assert_eq!(line.lines().count(), 1, "one summary line: {line}");
    assert!(
        line.contains("1024 points") && line.contains("lloyd") && line.contains("50 iterations"),
        "{line}"
    );
}

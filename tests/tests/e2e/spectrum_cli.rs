//! `trihex spectrum`: JSON contract, CSV curve, PNG plot, realizations, bad input.

use serde_json::Value;
use trihex_tests::{shared_dir, stderr, stdout, trihex, write_csv};

/// Keys the JSON output must carry (a contract for users' scripts).
const KEYS: [&str; 13] = [
    "n",
    "realizations",
    "p_low",
    "peak",
    "peak_at",
    "nu_eff",
    "omega",
    "aniso_mean_db",
    "aniso_max_db",
    "max_peak_amplitude",
    "max_peak_at",
    "delta_min",
    "delta_avg",
];

fn baseline(dir: &std::path::Path, kind: &str, n: usize, seed: u64) -> String {
    let out = dir.join(format!("{kind}_{n}_{seed}.csv"));
    let o = trihex(&[
        "baseline",
        kind,
        "-n",
        &n.to_string(),
        "--seed",
        &seed.to_string(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "baseline {kind}: {}", stderr(&o));
    out.to_str().unwrap().to_owned()
}

fn json_of(args: &[&str]) -> Value {
    let o = trihex(args);
    assert!(o.status.success(), "trihex {args:?} failed: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("stdout is one JSON object")
}

#[test]
fn json_has_the_contract_keys_and_averages_realizations() {
    let dir = tempfile::tempdir().unwrap();
    let a = baseline(dir.path(), "white", 1024, 1);
    let b = baseline(dir.path(), "white", 1024, 2);
    let j = json_of(&["spectrum", &a, &b, "--json"]);
    for key in KEYS {
        assert!(j.get(key).is_some_and(Value::is_number), "key {key} missing or not a number in {j}");
    }
    assert_eq!(j["realizations"].as_f64(), Some(2.0));
    assert_eq!(j["n"].as_f64(), Some(1024.0));
    // White noise: E[P] = 1 at every frequency; P_low averages ~ π(0.5·32)²·2 ≈ 1600 values of
    // Exp(1)/2-realization means, so its standard deviation is ≈ 0.02: 0.15 is > 7σ.
    let p_low = j["p_low"].as_f64().unwrap();
    assert!((p_low - 1.0).abs() < 0.15, "white-noise P_low = {p_low}");
}

#[test]
fn blue_noise_is_told_apart_from_white_noise() {
    // Control pair: the same estimator must rank dart throwing far below white noise at low
    // frequencies (METRICS.md §3: 0.074 against 0.99).
    let dir = tempfile::tempdir().unwrap();
    let white = json_of(&["spectrum", &baseline(dir.path(), "white", 2048, 3), "--json"]);
    let dart = json_of(&["spectrum", &baseline(dir.path(), "dart", 2048, 3), "--json"]);
    let (pw, pd) = (white["p_low"].as_f64().unwrap(), dart["p_low"].as_f64().unwrap());
    assert!(pd < 0.3 && pw > 0.7, "P_low dart {pd}, white {pw}");
    assert!(dart["delta_min"].as_f64().unwrap() > 0.6, "dart δ_min {}", dart["delta_min"]);
}

#[test]
fn csv_curve_and_png_plot_are_written() {
    let dir = tempfile::tempdir().unwrap();
    let pts = baseline(dir.path(), "jitter", 1024, 4);
    let csv = dir.path().join("curve.csv");
    let png = dir.path().join("plot.png");
    let reference = shared_dir().join("reference/spectra/jitter_N4096_R10.csv");
    let o = trihex(&[
        "spectrum",
        &pts,
        "--csv",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
        "--ref",
        reference.to_str().unwrap(),
        "--fmax",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some("f_over_sqrtN,radial_mean_power,anisotropy_db"));
    let rows: Vec<Vec<f64>> = lines.map(|l| l.split(',').map(|v| v.parse().unwrap()).collect()).collect();
    // Bins are 2 frequencies wide up to ceil(4·32) = 128: about 64 rows.
    assert!((60..=66).contains(&rows.len()), "{} rows", rows.len());
    assert!(rows.iter().all(|r| r.len() == 3 && r[0] > 0.0 && r[0] <= 4.1));
    let img = image::open(&png).expect("the PNG decodes").to_rgb8();
    assert_eq!(img.dimensions(), (1000, 800));
    let dark = img.pixels().filter(|p| p.0.iter().all(|&c| c < 100)).count();
    let red = img.pixels().filter(|p| p.0[0] > 180 && p.0[1] < 80 && p.0[2] < 80).count();
    assert!(dark > 2000, "plot has {dark} dark pixels: curve and text missing");
    assert!(red > 200, "the reference curve (red) is missing: {red} red pixels");
}

#[test]
fn window_rescales_a_part_of_a_larger_set() {
    let dir = tempfile::tempdir().unwrap();
    // A 2×2 tiling of the same jittered set: the window [0, 0.5)² holds one copy.
    let src = trihex_tests::read_xy(std::path::Path::new(&baseline(dir.path(), "jitter", 1024, 5)));
    let big: Vec<(f64, f64)> = (0..4)
        .flat_map(|q| src.iter().map(move |(x, y)| ((x + (q % 2) as f64) / 2.0, (y + (q / 2) as f64) / 2.0)))
        .collect();
    let path = dir.path().join("big.csv");
    write_csv(&path, &big);
    let j = json_of(&["spectrum", path.to_str().unwrap(), "--json", "--window", "0", "0", "0.5"]);
    assert_eq!(j["n"].as_f64(), Some(1024.0));
    let o = trihex(&["spectrum", path.to_str().unwrap(), "--window", "0", "0", "-1"]);
    assert_eq!(o.status.code(), Some(2));
}

/// Every bad input: exit code 2, one line on stderr naming the file (and line), no panic.
#[test]
fn bad_point_files_give_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let p = |name: &str, content: &str| {
        let path = dir.path().join(name);
        std::fs::write(&path, content).unwrap();
        path.to_str().unwrap().to_owned()
    };
    let cases = [
        (dir.path().join("missing.csv").to_str().unwrap().to_owned(), "missing.csv"),
        (p("empty.csv", ""), "empty.csv"),
        (p("noheader.csv", "0.1,0.2\n0.3,0.4\n"), "noheader.csv:1"),
        (p("nonnumeric.csv", "x,y\n0.1,0.2\n0.3,abc\n"), "nonnumeric.csv:3"),
        (p("nan.csv", "x,y\n0.1,0.2\nNaN,0.5\n"), "nan.csv:3"),
        (p("inf.csv", "x,y\n0.1,0.2\n0.5,inf\n"), "inf.csv:3"),
        (p("outside.csv", "x,y\n0.1,0.2\n0.5,0.6\n1.5,0.5\n"), "outside.csv:4"),
        (p("short.csv", "x,y\n0.1,0.2\n0.5\n"), "short.csv:3"),
        (p("headeronly.csv", "x,y\n"), "headeronly.csv"),
        (p("binary.thp", "TRIHEXPT garbage that is long enough to be a header"), "binary.thp"),
    ];
    for (path, needle) in cases {
        let o = trihex(&["spectrum", &path, "--json"]);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{needle}: exit {:?}, stderr {err}", o.status.code());
        assert!(err.contains(needle), "{needle}: stderr does not name it: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{needle}: not one line: {err}");
        assert!(!err.contains("panicked"), "{needle}: panic: {err}");
        assert!(stdout(&o).is_empty(), "{needle}: printed a result despite the error");
    }
}

#[test]
fn bad_arguments_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let pts = baseline(dir.path(), "white", 64, 6);
    for args in
        [vec!["spectrum", &pts, "--fmax", "0"], vec!["spectrum", &pts, "--fmax", "nan"], vec!["spectrum"]]
    {
        let o = trihex(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    }
    let bad_ref = dir.path().join("ref.csv");
    std::fs::write(&bad_ref, "hello\n1,2\n").unwrap();
    let o = trihex(&[
        "spectrum",
        &pts,
        "--png",
        dir.path().join("p.png").to_str().unwrap(),
        "--ref",
        bad_ref.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("ref.csv:1"), "{}", stderr(&o));
    assert!(!dir.path().join("p.png").exists(), "a failed run left a plot behind");
}

#[test]
fn binary_point_files_give_the_same_spectrum_as_csv() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("w.csv");
    let bin = dir.path().join("w.thp");
    for out in [&csv, &bin] {
        let o = trihex(&["baseline", "white", "-n", "500", "--seed", "9", "-o", out.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    assert!(!std::fs::read(&bin).unwrap().starts_with(b"x,y"), "the .thp file is not binary");
    let a = json_of(&["spectrum", csv.to_str().unwrap(), "--json"]);
    let b = json_of(&["spectrum", bin.to_str().unwrap(), "--json"]);
    assert_eq!(a, b);
}

/// `--png2d`: the 2D amplitude plot with peaks circled. A hexagonal lattice has peaks (red
/// circles drawn), white noise none; a bad `--mark` is refused.
#[test]
fn png2d_marks_peaks_of_a_lattice_and_none_of_noise() {
    let dir = tempfile::tempdir().unwrap();
    let red_pixels = |points: &str, name: &str| {
        let png = dir.path().join(name);
        let o = trihex(&["spectrum", points, "--png2d", png.to_str().unwrap()]);
        assert!(o.status.success(), "{}", stderr(&o));
        let img = image::open(&png).expect("the PNG decodes").to_rgb8();
        assert_eq!(img.dimensions(), (900, 900));
        img.pixels().filter(|p| p.0[0] > 200 && p.0[1] < 60 && p.0[2] < 60).count()
    };
    let hex = baseline(dir.path(), "hex", 1024, 1);
    let white = baseline(dir.path(), "white", 16384, 1);
    assert!(red_pixels(&hex, "hex.png") > 100, "lattice peaks are circled");
    assert_eq!(red_pixels(&white, "white.png"), 0, "white noise has no peak ≥ 0.1");
    let o =
        trihex(&["spectrum", &white, "--png2d", dir.path().join("x.png").to_str().unwrap(), "--mark", "0"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!dir.path().join("x.png").exists());
}

//! `trihex density-error`: JSON contract, i.i.d. / jitter / biased controls, bad input.

use serde_json::Value;
use trihex_tests::{shared_dir, stderr, stdout, trihex, write_csv};

const KEYS: [&str; 11] = [
    "n",
    "rel_l2",
    "floor",
    "ratio",
    "rms_z",
    "max_z",
    "counted",
    "nn_local_min",
    "nn_local_p1",
    "nn_local_p5",
    "nn_local_median",
];

fn camera() -> String {
    shared_dir().join("images/camera.png").to_str().unwrap().to_owned()
}

fn sample_density(dir: &std::path::Path, kind: &str, n: usize, seed: u64) -> String {
    let out = dir.join(format!("{kind}_{seed}.csv")).to_str().unwrap().to_owned();
    let (n, seed) = (n.to_string(), seed.to_string());
    let o = trihex(&["baseline", kind, "-n", &n, "--seed", &seed, "--density", &camera(), "-o", &out]);
    assert!(o.status.success(), "baseline {kind} on camera.png: {}", stderr(&o));
    out
}

fn error_json(points: &str, extra: &[&str]) -> Value {
    let camera = camera();
    let mut args = vec!["density-error", points, "--density", &camera, "--json"];
    args.extend(extra);
    let o = trihex(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("one JSON object")
}

#[test]
fn iid_is_near_one_jitter_below_and_inverted_target_far_above() {
    let dir = tempfile::tempdir().unwrap();
    let iid = sample_density(dir.path(), "white", 20_000, 1);
    let jit = sample_density(dir.path(), "jitter", 20_000, 1);
    let j_iid = error_json(&iid, &[]);
    for key in KEYS {
        assert!(j_iid.get(key).is_some_and(Value::is_number), "key {key} missing in {j_iid}");
    }
    assert_eq!(j_iid["n"].as_f64(), Some(20_000.0));
    // i.i.d.: E[ratio] = √(1 − Σt²) ≈ 1; one realization over 1024 cells scatters by ≈ 1/√(2·1024)
    // ≈ 0.02 relative, so [0.85, 1.15] is a > 5σ band.
    let r_iid = j_iid["ratio"].as_f64().unwrap();
    assert!((0.85..1.15).contains(&r_iid), "i.i.d. ratio {r_iid}");
    let r_jit = error_json(&jit, &[])["ratio"].as_f64().unwrap();
    assert!(r_jit < 0.7, "stratified jitter ratio {r_jit} is not better than i.i.d.");
    // Control: the same samples judged against the inverted image must fail badly (measured
    // 4.9 at seed 1; anything above 3 is many times the i.i.d. level).
    let r_inv = error_json(&iid, &["--invert"])["ratio"].as_f64().unwrap();
    assert!(r_inv > 3.0, "inverted target ratio {r_inv}");
    // Local spacing: i.i.d. samples have doubled dots (1st percentile ≈ 0.09 of the local
    // d_max), the tile sampler's adaptive samples far fewer.
    let p1_iid = j_iid["nn_local_p1"].as_f64().unwrap();
    assert!(p1_iid < 0.15, "i.i.d. local NN p1 {p1_iid}");
    let tiles = dir.path().join("tiles.csv");
    let o = trihex(&["sample", "--density", &camera(), "-n", "20000", "-o", tiles.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let p1_tiles = error_json(tiles.to_str().unwrap(), &[])["nn_local_p1"].as_f64().unwrap();
    assert!(p1_tiles > 2.0 * p1_iid, "tile sampler local NN p1 {p1_tiles} against i.i.d. {p1_iid}");
}

#[test]
fn blur_reports_psnr_and_ssim() {
    let dir = tempfile::tempdir().unwrap();
    let iid = sample_density(dir.path(), "white", 20_000, 2);
    let jit = sample_density(dir.path(), "jitter", 20_000, 2);
    let (a, b) = (error_json(&iid, &["--blur", "1", "--blur", "2"]), error_json(&jit, &["--blur", "1"]));
    let blur = a["blur"].as_array().expect("blur is a list");
    assert_eq!(blur.len(), 2);
    let psnr = |v: &Value| v["blur"][0]["psnr"].as_f64().expect("psnr");
    let ssim = |v: &Value| v["blur"][0]["ssim"].as_f64().expect("ssim");
    assert!(psnr(&b) > psnr(&a), "jitter PSNR {} not above i.i.d. {}", psnr(&b), psnr(&a));
    assert!(ssim(&a) > 0.0 && ssim(&a) <= 1.0 && ssim(&b) <= 1.0);
}

#[test]
fn bad_inputs_give_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    let camera = camera();
    let pts = dir.path().join("p.csv");
    write_csv(&pts, &[(0.1, 0.2), (0.5, 0.5)]);
    let outside = dir.path().join("outside.csv");
    write_csv(&outside, &[(0.1, 0.2), (0.5, 1.2)]);
    let corrupt = dir.path().join("corrupt.png");
    std::fs::write(&corrupt, b"\x89PNG\r\n\x1a\nnot really a png").unwrap();
    let text = dir.path().join("text.png");
    std::fs::write(&text, b"hello").unwrap();
    let (p, o_, c, t) =
        (pts.to_str().unwrap(), outside.to_str().unwrap(), corrupt.to_str().unwrap(), text.to_str().unwrap());
    let missing = dir.path().join("nope.png");
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["density-error", p, "--density", c], "corrupt.png"),
        (vec!["density-error", p, "--density", t], "text.png"),
        (vec!["density-error", p, "--density", missing.to_str().unwrap()], "nope.png"),
        (vec!["density-error", o_, "--density", &camera], "outside.csv:3"),
        (vec!["density-error", p, "--density", &camera, "--bins", "0"], "--bins"),
        (vec!["density-error", p, "--density", &camera, "--blur", "-1"], "--blur"),
    ];
    for (args, needle) in cases {
        let o = trihex(&args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: stderr does not name {needle}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: not one line: {err}");
        assert!(!err.contains("panicked"), "{args:?}: {err}");
    }
}

//! The shipped offset tables against the issue-5 targets (METRICS.md protocol).
//!
//! Representative checks run in CI (every blue-noise target of the blue table at rank ranges
//! r = 1 and 18, the step table's bands at r = 1 and 27, the camera density error); the whole set is `#[ignore]` (minutes in release):
//! `cargo test --release -p trihex-tests --test e2e lut_targets -- --include-ignored --nocapture`.
//!
//! Protocol: uniform windows of N ≈ 4096 points sampled through the table exactly at one
//! rank-range column ([`uniform_windows`]), 10 realizations (different root seeds),
//! Bartlett-averaged exact periodogram, against the GBN optimizer's own output at the same N
//! (20 realizations, so the reference's own noise is half the windows').

use trihex::DVec2;
use trihex::density::Procedural;
use trihex::lut::eval::{ColumnQuality, gbn_reference, max_radial_deviation, quality, uniform_windows};
use trihex::lut::shipped;
use trihex::sampling::{CentroidOffsets, OffsetTable, Request, Sampler};
use trihex::spectrum::{self, SpectrumOptions};
use trihex::tiling::{LibraryKey, RuleLibrary, library};
use trihex_tests::{shared_dir, stderr, stdout, trihex};

/// Points per window.
const N: usize = 4096;
/// Realizations per column.
const REALIZATIONS: usize = 10;
/// Seed of the windows' root tiles (not the bake's seed, 1).
const WINDOW_SEED: u64 = 1000;

/// Blue-noise targets: P_low ≤ 0.02, radial peak ≥ 2.5 at f/√N ∈ [0.95, 1.15], radial
/// curve within ±0.3 of the GBN optimizer's for f/√N ≤ 2.5.
const MAX_P_LOW: f64 = 0.02;
const MIN_PEAK: f64 = 2.5;
const PEAK_AT: (f64, f64) = (0.95, 1.15);
const MAX_DEVIATION: f64 = 0.3;

fn default_library() -> &'static RuleLibrary {
    library(LibraryKey::default()).expect("the default library")
}

fn column_sets(table: &dyn OffsetTable, column: u32) -> Vec<Vec<DVec2>> {
    let sampler = Sampler::new(default_library()).expect("sampler");
    uniform_windows(&sampler, table, column, N, REALIZATIONS, WINDOW_SEED).expect("windows")
}

fn column_quality(table: &dyn OffsetTable, column: u32) -> ColumnQuality {
    quality(column, &column_sets(table, column), 3.0)
}

fn gbn_sets() -> Vec<Vec<DVec2>> {
    gbn_reference(N, 2 * REALIZATIONS, 100)
}

fn gbn() -> ColumnQuality {
    quality(0, &gbn_sets(), 3.0)
}

/// With `TRIHEX_CURVES_DIR` set: `NAME.csv` and `NAME.png`, the radial curve of `sets` by
/// `trihex spectrum`, against the curves `refs` (CSV files written by earlier calls).
fn plot(name: &str, sets: &[Vec<DVec2>], refs: &[&str]) {
    let Some(dir) = std::env::var_os("TRIHEX_CURVES_DIR").map(std::path::PathBuf::from) else {
        return;
    };
    std::fs::create_dir_all(&dir).expect("curves folder");
    let mut args = vec!["spectrum".to_string()];
    for (i, set) in sets.iter().enumerate() {
        let path = dir.join(format!("{name}.{i}.thp"));
        trihex::points::write_points_binary(&path, &["x", "y"], set.len(), |i, row| {
            row.copy_from_slice(&set[i].to_array())
        })
        .expect("points");
        args.push(path.to_string_lossy().into_owned());
    }
    let csv = dir.join(format!("{name}.csv"));
    let png = dir.join(format!("{name}.png"));
    args.extend(["--fmax".into(), "3".into(), "--csv".into(), csv.to_string_lossy().into_owned()]);
    args.extend(["--png".into(), png.to_string_lossy().into_owned()]);
    for r in refs {
        args.extend(["--ref".into(), dir.join(format!("{r}.csv")).to_string_lossy().into_owned()]);
    }
    let o = trihex(&args);
    assert!(o.status.success(), "spectrum: {}", stderr(&o));
    for i in 0..sets.len() {
        let _ = std::fs::remove_file(dir.join(format!("{name}.{i}.thp")));
    }
}

/// The blue-noise failures of `q` against `reference` (empty: all targets met); the radial
/// curve's deviation only `with_curve`.
fn blue_failures(q: &ColumnQuality, reference: &ColumnQuality, with_curve: bool) -> Vec<String> {
    let deviation = max_radial_deviation(&q.radial, &reference.radial, 2.5);
    eprintln!(
        "r = {:2}, N = {:.0}: P_low {:.4}, peak {:.2} at {:.3}, largest deviation from GBN {:.3}",
        q.column, q.n, q.p_low, q.peak, q.peak_at, deviation
    );
    let mut failures = Vec::new();
    if q.p_low > MAX_P_LOW {
        failures.push(format!("r = {}: P_low {:.4} > {MAX_P_LOW}", q.column, q.p_low));
    }
    if q.peak < MIN_PEAK || !(PEAK_AT.0..=PEAK_AT.1).contains(&q.peak_at) {
        failures.push(format!("r = {}: peak {:.2} at {:.3}", q.column, q.peak, q.peak_at));
    }
    if with_curve && deviation > MAX_DEVIATION {
        failures.push(format!("r = {}: radial deviation {deviation:.3} > {MAX_DEVIATION}", q.column));
    }
    failures
}

fn blue() -> &'static trihex::lut::OffsetLut {
    shipped::load("blue", default_library()).expect("the shipped blue table")
}

/// Every blue-noise target (P_low, the radial peak, the radial curve within ±0.3 of the GBN
/// optimizer's) at r = 1 (the fewest points per parent, the hardest column to fit) and r = 18
/// (measured: largest deviation 0.26 at both, since the per-column kernel width).
#[test]
fn blue_table_meets_the_blue_noise_targets_at_r1_and_r18_and_centroids_do_not() {
    let reference = gbn();
    let failures: Vec<String> = [1, 18]
        .into_iter()
        .flat_map(|r| blue_failures(&column_quality(&blue(), r), &reference, true))
        .collect();
    assert!(failures.is_empty(), "{failures:?}");
    // Control: tile centroids at the same column fail (measured P_low 0.20, peak 1.24).
    let centroids = CentroidOffsets::new(default_library());
    assert!(!blue_failures(&column_quality(&centroids, 18), &reference, true).is_empty());
}

/// P_low and the radial peak at every rank range of the issue (measured: P_low 0.0086–0.0160,
/// peaks 3.74–3.96 at r = 1, 9, 18, 27, 36).
#[test]
#[ignore = "minutes: every rank range"]
fn blue_table_meets_the_low_frequency_and_peak_targets_at_every_rank_range() {
    let reference = gbn();
    let failures: Vec<String> = [1, 9, 18, 27, 36]
        .into_iter()
        .flat_map(|r| blue_failures(&column_quality(&blue(), r), &reference, false))
        .collect();
    assert!(failures.is_empty(), "{failures:?}");
}

#[test]
#[ignore = "minutes: every rank range (measured: deviations 0.25-0.28, r = 36 0.25 since its GBN start)"]
fn blue_table_meets_the_blue_noise_targets_at_every_rank_range() {
    let reference_sets = gbn_sets();
    let reference = quality(0, &reference_sets, 3.0);
    eprintln!("GBN: P_low {:.4}, peak {:.2} at {:.3}", reference.p_low, reference.peak, reference.peak_at);
    plot("gbn_optimizer", &reference_sets, &[]);
    let mut failures = Vec::new();
    for column in [1, 9, 18, 27, 36] {
        let sets = column_sets(&blue(), column);
        plot(&format!("blue_r{column}"), &sets, &["gbn_optimizer"]);
        failures.extend(blue_failures(&quality(column, &sets, 3.0), &reference, true));
    }
    assert!(failures.is_empty(), "{failures:?}");
}

fn step() -> &'static trihex::lut::OffsetLut {
    shipped::load("step", default_library()).expect("the shipped step table")
}

/// The cutoff ν0 (f/√N) the step table records as its target `step:NU0`.
fn step_nu0() -> f64 {
    step()
        .meta()
        .target
        .strip_prefix("step:")
        .and_then(|v| v.parse().ok())
        .expect("the step table records its target step:NU0")
}

/// The step targets at `column`: mean power ≤ 0.05 below 0.9·ν0 and within 1 ± 0.2 above
/// 1.3·ν0; the failure, if any.
fn step_failure(sets: &[Vec<DVec2>], column: u32, nu0: f64) -> Option<String> {
    let q = quality(column, sets, 3.0);
    let (below, above) =
        (spectrum::band_power(&q.radial, 0.0, 0.9 * nu0), spectrum::band_power(&q.radial, 1.3 * nu0, 3.0));
    eprintln!("r = {column:2}: mean power below 0.9·ν0 {below:.4}, above 1.3·ν0 {above:.3}");
    (!(below <= 0.05 && (above - 1.0).abs() <= 0.2))
        .then(|| format!("r = {column}: below {below:.4}, above {above:.3}"))
}

/// The step table at r = 1 (the shape-key table it replaced had 0.103 there: a column of one
/// child per parent is the hardest to fit) and r = 27.
#[test]
fn step_table_meets_the_step_targets_at_r1_and_r27_and_centroids_do_not() {
    let nu0 = step_nu0();
    let failures: Vec<String> =
        [1, 27].into_iter().filter_map(|r| step_failure(&column_sets(&step(), r), r, nu0)).collect();
    assert!(failures.is_empty(), "ν0 = {nu0}: {failures:?}");
    // Control: tile centroids at r = 27 fail (P_low 0.18 there).
    let centroids = CentroidOffsets::new(default_library());
    assert!(step_failure(&column_sets(&centroids, 27), 27, nu0).is_some());
}

#[test]
#[ignore = "minutes: every rank range of the step table"]
fn step_table_meets_the_step_targets_at_every_rank_range() {
    let nu0 = step_nu0();
    let optimizer = trihex::optimize::Target::parse(&format!("step:{nu0}")).expect("target");
    let reference: Vec<Vec<DVec2>> = (0..REALIZATIONS as u64)
        .map(|seed| {
            let params = trihex::optimize::PcfParams { seed, ..Default::default() };
            trihex::optimize::match_spectrum(&trihex::baseline::white_noise(N, seed), &optimizer, params)
                .expect("optimizer")
        })
        .collect();
    plot("step_optimizer", &reference, &[]);
    let mut failures = Vec::new();
    for column in [1, 9, 18, 27, 36] {
        let sets = column_sets(&step(), column);
        plot(&format!("step_r{column}"), &sets, &["step_optimizer"]);
        failures.extend(step_failure(&sets, column, nu0));
    }
    assert!(failures.is_empty(), "ν0 = {nu0}: {failures:?}");
}

#[test]
#[ignore = "a minute: 10⁶ points and their 2D spectrum"]
fn a_million_blue_points_are_isotropic_and_have_no_2d_peak() {
    let sampler = Sampler::new(default_library()).expect("sampler");
    let request = Request::count(1_000_000);
    let out = sampler.sample(&Procedural::Constant(1.0), &blue(), &request).expect("sampling");
    let points: Vec<DVec2> = out.samples.iter().map(|s| s.position).collect();
    let options = SpectrumOptions { method: spectrum::Method::Fast, ..SpectrumOptions::default() };
    let report = spectrum::analyze(&[&points], &options);
    let s = &report.summary;
    eprintln!(
        "N = {}: anisotropy mean {:+.2} dB, max {:+.2} dB; largest 2D peak {:.4} at {:.3}; P_low {:.4}, peak {:.2} at {:.3}",
        points.len(),
        s.aniso_mean_db,
        s.aniso_max_db,
        s.max_peak_amplitude,
        s.max_peak_at,
        s.p_low,
        s.peak,
        s.peak_at
    );
    assert!(s.aniso_mean_db <= 1.0 && s.aniso_max_db <= 3.0, "anisotropy {s:?}");
    assert!(s.max_peak_amplitude < 0.03, "2D peak {s:?}");
}

#[test]
fn camera_stippled_through_the_blue_table_reproduces_its_density() {
    let dir = tempfile::tempdir().expect("temp dir");
    let camera = shared_dir().join("images/camera.png");
    let camera = camera.to_str().expect("utf-8 path");
    let error = |lut: &str| {
        let out = dir.path().join(format!("{lut}.thp"));
        let out = out.to_str().expect("utf-8 path");
        let o = trihex(&["sample", "--density", camera, "-n", "100000", "--lut", lut, "-o", out]);
        assert!(o.status.success(), "sample --lut {lut}: {}", stderr(&o));
        let o = trihex(&["density-error", out, "--density", camera, "--json"]);
        assert!(o.status.success(), "density-error: {}", stderr(&o));
        let json: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
        json["ratio"].as_f64().expect("ratio")
    };
    let blue = error("blue");
    eprintln!("camera.png at 10⁵ points: density error ratio {blue:.3} through the blue table");
    assert!(blue <= 0.4, "density error ratio {blue}");
    // Control: the same samples judged against the inverted image fail.
    let o = trihex(&[
        "density-error",
        dir.path().join("blue.thp").to_str().unwrap(),
        "--density",
        camera,
        "--invert",
        "--json",
    ]);
    let json: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("JSON");
    assert!(json["ratio"].as_f64().expect("ratio") > 3.0, "{json}");
}

//! `trihex quality`: CSV columns, JSON keys, PNG, ρ sweeps, bad flags refused.

use serde_json::Value;
use trihex_tests::{stderr, stdout, trihex};

/// The CSV header (a contract for users' scripts).
const CSV_HEADER: &str = "table,n_requested,n,level,rho,p_low,peak,peak_at,peak_2d,peak_2d_at,peak_2d_off_ring,aniso_mean_db,nn_min,nn_p1,nn_p5,gbn_peak_2d,step_below,step_above";

/// Keys of every row of the JSON report.
const ROW_KEYS: [&str; 17] = [
    "table",
    "n_requested",
    "n",
    "level",
    "rho",
    "p_low",
    "peak",
    "peak_at",
    "peak_2d",
    "peak_2d_at",
    "peak_2d_off_ring",
    "aniso_mean_db",
    "nn_min",
    "nn_p1",
    "nn_p5",
    "step_below",
    "step_above",
];

fn json_of(args: &[&str]) -> Value {
    let o = trihex(args);
    assert!(o.status.success(), "trihex {args:?} failed: {}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("stdout is one JSON object")
}

/// A log sweep of three counts: the table and `none` per count, in the CSV and the JSON, a
/// PNG; the figures are plausible (none's centroids are never closer than the tiling allows,
/// and the blue table's radial peak is a blue-noise peak).
#[test]
fn a_log_sweep_writes_csv_json_and_png_with_none_beside_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let (csv, png) = (dir.path().join("q.csv"), dir.path().join("q.png"));
    let j = json_of(&[
        "quality",
        "--from",
        "1000",
        "--to",
        "4000",
        "--steps",
        "3",
        "--seeds",
        "1",
        "--json",
        "--csv",
        csv.to_str().unwrap(),
        "--png",
        png.to_str().unwrap(),
    ]);
    for key in [
        "table",
        "by_rho",
        "seeds",
        "counts",
        "gbn_peak_2d_sqrt_n",
        "targets",
        "misses",
        "worse_than_none",
        "rows",
    ] {
        assert!(j.get(key).is_some(), "key {key} missing in {j}");
    }
    assert_eq!(j["table"], "blue");
    let rows = j["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 6, "two rows (blue, none) per count");
    for row in rows {
        for key in ROW_KEYS {
            assert!(row.get(key).is_some(), "row key {key} missing in {row}");
        }
        assert!(row["aniso_mean_db"].is_null(), "no anisotropy below 10⁵ points");
    }
    assert!(rows[0]["step_below"].is_null(), "no step bands for a blue-noise table");
    let counts: Vec<u64> = rows.iter().step_by(2).map(|r| r["n_requested"].as_u64().unwrap()).collect();
    assert_eq!(counts, [1000, 2000, 4000]);
    assert_eq!(rows[1]["table"], "none");
    assert!(rows[1]["nn_min"].as_f64().unwrap() > 0.4, "centroids are never close: {}", rows[1]);
    assert!(rows[0]["peak"].as_f64().unwrap() > 2.0, "blue's radial peak: {}", rows[0]);
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(CSV_HEADER));
    assert_eq!(lines.count(), 6);
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
}

/// `--by-rho` steps ρ at one level (ρ = 1, 1.5, 2 at level 3), and `--check` fails on the
/// centroids' missing blue-noise peak (the control: a set that is not blue noise exits 1).
#[test]
fn a_rho_sweep_steps_rho_and_check_fails_on_centroids() {
    let j = json_of(&[
        "quality",
        "--by-rho",
        "--level",
        "3",
        "--rho-step",
        "0.5",
        "--rho-to",
        "2",
        "--seeds",
        "1",
        "--lut",
        "none",
        "--json",
    ]);
    let rows = j["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 3, "none alone, three values of ρ: {j}");
    for (row, rho) in rows.iter().zip([1.0, 1.5, 2.0]) {
        assert_eq!(row["level"].as_u64(), Some(3));
        assert!((row["rho"].as_f64().unwrap() - rho).abs() < 1e-3, "{row}");
    }
    let o = trihex(&["quality", "--by-rho", "--rho-to", "1", "--seeds", "1", "--lut", "none", "--check"]);
    assert_eq!(o.status.code(), Some(1), "centroids miss the radial-peak target: {}", stdout(&o));
    assert!(stdout(&o).contains("miss a blue-noise target"));
}

#[test]
fn bad_flags_are_refused_with_the_flag_named() {
    for (args, needle) in [
        (vec!["quality", "--from", "0"], "--from"),
        (vec!["quality", "--to", "1e7"], "4·10⁶"),
        (vec!["quality", "--from", "NaN"], "--from"),
        (vec!["quality", "--by-rho", "--level", "5"], "--rho-to"),
        (vec!["quality", "--from", "5000", "--to", "1000"], "above --to"),
        (vec!["quality", "--steps", "0"], "--steps"),
        (vec!["quality", "--seeds", "0"], "--seeds"),
        (vec!["quality", "--by-rho", "--rho-step", "0"], "--rho-step"),
        (vec!["quality", "--by-rho", "--rho-to", "40"], "--rho-to"),
        (vec!["quality", "--by-rho", "--level", "0"], "--level"),
        (vec!["quality", "--lut", "no/such.thl"], "no such table file"),
        (vec!["quality", "--by-rho", "--from", "1000"], "--from"),
    ] {
        let o = trihex(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?} should fail with 2");
        assert!(stderr(&o).contains(needle), "{args:?}: {}", stderr(&o));
    }
}

/// A step table is measured in its step bands (ν0 from its recorded target) and checked
/// against them, not against the blue-noise targets. At a whole ρ (N = 3 507, ρ = 2 at level
/// 3) the shipped step table holds its bands (as the column checks of `lut_targets` find);
/// what misses at another count is worded as a step band.
#[test]
fn a_step_table_reports_its_bands() {
    let j = json_of(&[
        "quality", "--lut", "step", "--from", "3000", "--to", "3507", "--steps", "2", "--seeds", "1",
        "--json",
    ]);
    assert_eq!(j["step_nu0"].as_f64(), Some(0.4));
    let rows = j["rows"].as_array().expect("rows");
    let whole = &rows[2];
    assert_eq!(whole["n_requested"].as_u64(), Some(3507));
    let below = whole["step_below"].as_f64().expect("band below ν0");
    let above = whole["step_above"].as_f64().expect("band above ν0");
    assert!(below <= 0.06 && (0.9..=1.1).contains(&above), "{whole}");
    assert!(rows[3]["step_below"].is_number(), "the none row is measured in the same bands");
    for m in j["misses"].as_array().unwrap() {
        assert_ne!(m["n_requested"].as_u64(), Some(3507), "{m}");
        let text = m["misses"].to_string();
        assert!(text.contains("ν0") && !text.contains("P_low"), "{text}");
    }
}

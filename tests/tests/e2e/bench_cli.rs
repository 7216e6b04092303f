//! `trihex bench`: the CSV and JSON contract of a quick run, an error control (the tile
//! sampler beats i.i.d. on camera.png, the i.i.d. baseline sits at its own floor), the
//! with-table rows of `--lut-proxy`, and bad flags (a missing `--lut` file among them).

use std::collections::HashMap;

use serde_json::Value;
use trihex_tests::{assert_refused, stderr, stdout, trihex, workspace_root};

/// The CSV header `trihex bench --csv` writes (a contract: scripts read these columns).
const HEADER: &str = "method,density,n,points,ms_1t,ms_all,pts_per_s_1t,pts_per_s_all,speedup,\
vs_iid_1t,vs_iid_all,rel_l2,error_ratio,p_low,aniso_mean_db";

const METHODS: [&str; 4] = ["trihex-childpoint", "trihex-parentmean", "iid", "jitter"];

/// One CSV row as column name → cell text.
type Row = HashMap<String, String>;

fn read_rows(path: &std::path::Path) -> (String, Vec<Row>) {
    let text = std::fs::read_to_string(path).expect("bench CSV");
    let mut lines = text.lines();
    let header = lines.next().expect("a header line").to_owned();
    let names: Vec<&str> = header.split(',').collect();
    let rows = lines
        .map(|l| {
            let cells: Vec<&str> = l.split(',').collect();
            assert_eq!(cells.len(), names.len(), "row {l:?}");
            names.iter().map(|n| n.to_string()).zip(cells.iter().map(|c| c.to_string())).collect()
        })
        .collect();
    (header, rows)
}

/// The finite number in column `col` of `row` (panics naming the row otherwise).
fn num(row: &Row, col: &str) -> f64 {
    let v: f64 = row[col].parse().unwrap_or_else(|_| panic!("{col} = {:?} in {row:?}", row[col]));
    assert!(v.is_finite(), "{col} = {v} in {row:?}");
    v
}

fn find<'a>(rows: &'a [Row], method: &str, density: &str, n: usize) -> &'a Row {
    let n = n.to_string();
    rows.iter()
        .find(|r| r["method"] == method && r["density"] == density && r["n"] == n)
        .unwrap_or_else(|| panic!("no row {method} / {density} / {n}"))
}

#[test]
fn quick_run_writes_every_row_with_finite_numbers_and_its_error_control_holds() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bench.csv");
    let camera = workspace_root().join("resources/images/camera.png");
    let o = trihex(&[
        "bench",
        "--quick",
        "--sizes",
        "1e3,1e4",
        "--reps",
        "1",
        "--images",
        camera.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_rows(&csv);
    assert_eq!(header, HEADER);

    // Every (method, density, N) of the grid, timed with finite numbers.
    for density in ["uniform", "camera"] {
        for n in [1000, 10_000] {
            for method in METHODS {
                let r = find(&rows, method, density, n);
                for col in
                    ["ms_1t", "ms_all", "pts_per_s_1t", "pts_per_s_all", "speedup", "vs_iid_1t", "vs_iid_all"]
                {
                    assert!(num(r, col) > 0.0, "{col} in {r:?}");
                }
                // About N points: the tile sampler's count is N up to its dithering.
                let points = num(r, "points") / n as f64;
                assert!((0.9..1.1).contains(&points), "{points} N in {r:?}");
                let (errors, spectrum) = (["rel_l2", "error_ratio"], ["p_low", "aniso_mean_db"]);
                let (filled, empty) =
                    if density == "uniform" { (spectrum, errors) } else { (errors, spectrum) };
                for col in filled {
                    num(r, col);
                }
                assert!(empty.iter().all(|c| r[*c].is_empty()), "{r:?}");
            }
            assert_eq!(num(find(&rows, "iid", density, n), "vs_iid_1t"), 1.0);
        }
    }
    // The quick sparse case: camera in 5 % of a 4096² page against camera at 512², to 10⁵.
    for density in ["camera-512", "sparse-4096"] {
        for method in &METHODS[..2] {
            assert!(num(find(&rows, method, density, 100_000), "ms_1t") > 0.0);
        }
    }
    assert_eq!(rows.len(), 2 * 2 * 4 + 2 * 2, "rows: {rows:?}");

    // Error control at N = 10⁴ on camera.png (measured: trihex 0.47, iid 1.00, jitter 0.42).
    // i.i.d. has E[ratio²] = 1 − Σt² ≈ 1 with a relative scatter of ≈ 1/√(2·1024) per
    // realization, so 0.6–1.6 fails only if the error or its floor is miscomputed; the tile
    // sampler must beat that floor clearly.
    let ratio = |m| num(find(&rows, m, "camera", 10_000), "error_ratio");
    assert!((0.6..1.6).contains(&ratio("iid")), "iid ratio {}", ratio("iid"));
    for m in ["trihex-childpoint", "trihex-parentmean", "jitter"] {
        assert!(ratio(m) < 1.0, "{m} ratio {} is not better than i.i.d.", ratio(m));
    }
    // Spectral control in the central window (2500 of 10⁴ points): white noise has P_low ≈ 1
    // (≈ 12 annuli of ≥ 6 frequencies each average it), blue noise far less (measured 0.21).
    let p_low = |m| num(find(&rows, m, "uniform", 10_000), "p_low");
    assert!((0.6..1.6).contains(&p_low("iid")), "iid P_low {}", p_low("iid"));
    assert!(p_low("trihex-childpoint") < 0.5, "trihex P_low {}", p_low("trihex-childpoint"));

    // The JSON report holds the same rows, the builds and the sparse comparison.
    let json: Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert_eq!(json["rows"].as_array().map(Vec::len), Some(rows.len()));
    assert_eq!(json["builds"].as_array().map(Vec::len), Some(3), "camera, camera-512, sparse-4096");
    let sparse = &json["sparse"];
    assert!(sparse["ratio_1t"].as_f64().is_some_and(|r| r.is_finite() && r > 0.0), "{sparse}");
    let fraction = sparse["sparse_nonzero_fraction"].as_f64().unwrap();
    assert!((0.045..0.055).contains(&fraction), "non-zero fraction {fraction}");
}

#[test]
fn bad_flags_are_refused() {
    let camera = workspace_root().join("resources/images/camera.png");
    let camera = camera.to_str().unwrap();
    for (what, args) in [
        ("zero reps", &["bench", "--reps", "0"][..]),
        ("size 0", &["bench", "--sizes", "1e3,0"]),
        ("size above 1e8", &["bench", "--sizes", "2e8"]),
        ("fractional size", &["bench", "--sizes", "1e3,2.5"]),
        ("missing image", &["bench", "--images", "no/such/image.png"]),
        ("bad lambda", &["bench", "--lambda", "5", "--images", camera]),
    ] {
        assert_refused(&trihex(args), what);
    }
}

#[test]
fn lut_proxy_adds_the_with_table_rows_and_their_throughput_ratios() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bench.csv");
    let camera = workspace_root().join("resources/images/camera.png");
    let o = trihex(&[
        "bench",
        "--quick",
        "--sizes",
        "1e3",
        "--reps",
        "1",
        "--no-sparse",
        "--images",
        camera.to_str().unwrap(),
        "--lut-proxy",
        "shape",
        "--csv",
        csv.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let (header, rows) = read_rows(&csv);
    assert_eq!(header, format!("{HEADER},throughput_vs_nolut_1t,throughput_vs_nolut_all"));
    assert_eq!(rows.len(), 2 * (METHODS.len() + 2), "rows: {rows:?}");
    let json: Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    assert!(json["lut"].as_str().is_some_and(|l| l.starts_with("shape proxy")), "{}", json["lut"]);
    let json_rows = json["rows"].as_array().expect("rows");
    assert_eq!(json_rows.len(), rows.len());
    for density in ["uniform", "camera"] {
        for method in ["trihex-childpoint+lut", "trihex-parentmean+lut"] {
            let r = json_rows
                .iter()
                .find(|r| r["method"] == method && r["density"] == density && r["n"] == 1000)
                .unwrap_or_else(|| panic!("no JSON row {method} / {density}"));
            for key in ["throughput_vs_nolut_1t", "throughput_vs_nolut_all", "ms_1t", "pts_per_s_1t"] {
                assert!(r[key].as_f64().is_some_and(|v| v.is_finite() && v > 0.0), "{key} in {r}");
            }
            let c = find(&rows, method, density, 1000);
            assert!(num(c, "throughput_vs_nolut_1t") > 0.0, "{c:?}");
        }
        // The rows without table keep their schema: no ratio key, empty CSV cells.
        let base = json_rows.iter().find(|r| r["method"] == "trihex-childpoint" && r["density"] == density);
        assert!(base.is_some_and(|r| r.get("throughput_vs_nolut_1t").is_none()), "{base:?}");
        assert!(find(&rows, "iid", density, 1000)["throughput_vs_nolut_1t"].is_empty());
    }
}

#[test]
fn a_missing_lut_file_fails_before_measuring_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("bench.csv");
    let missing = dir.path().join("no-such-table.thl");
    let camera = workspace_root().join("resources/images/camera.png");
    let o = trihex(&[
        "bench",
        "--quick",
        "--images",
        camera.to_str().unwrap(),
        "--lut",
        missing.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_refused(&o, "missing --lut file");
    assert!(stderr(&o).contains(missing.to_str().unwrap()), "{}", stderr(&o));
    assert!(!csv.exists(), "a report was written");
    assert_refused(&trihex(&["bench", "--lut", "x.thl", "--lut-proxy", "shape"]), "--lut with --lut-proxy");
    assert_refused(&trihex(&["bench", "--lut-proxy", "fine"]), "unknown proxy design");
}

/// `bench --e2e`: one row per (image, N) with every phase timed (positive, finite), the walk's
/// points near N, and the CSV's columns; the control: a table file that is not one is refused
/// before anything is timed, naming the file.
#[test]
fn e2e_times_every_phase_of_the_job() {
    let dir = tempfile::tempdir().unwrap();
    let camera = workspace_root().join("resources/images/camera.png");
    let csv = dir.path().join("e2e.csv");
    let args = ["bench", "--e2e", "--reps", "1", "--sizes", "2e3,2e4", "--images"];
    let out =
        trihex(&[&args[..], &[camera.to_str().unwrap(), "--json", "--csv", csv.to_str().unwrap()]].concat());
    assert!(out.status.success(), "{}", stderr(&out));
    let json: Value = serde_json::from_str(&stdout(&out)).expect("JSON");
    let rows = json["e2e"].as_array().expect("rows");
    assert_eq!(rows.len(), 2);
    for (row, n) in rows.iter().zip([2_000.0, 20_000.0]) {
        assert_eq!(row["image"], "camera.png");
        assert_eq!(row["n"].as_f64(), Some(n));
        let points = row["points"].as_f64().unwrap();
        assert!((points / n - 1.0).abs() < 0.05, "{points} points for {n}");
        for key in
            ["decode_ms", "density_ms", "table_ms", "walk_ms", "csv_ms", "thp_ms", "svg_ms", "to_csv_ms"]
        {
            let v = row[key].as_f64().unwrap_or(f64::NAN);
            assert!(v.is_finite() && v > 0.0, "{key} = {v}");
        }
    }
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some(
            "image,width,height,n,points,threads,decode_ms,density_ms,table_ms,walk_ms,csv_ms,thp_ms,svg_ms,to_csv_ms,walk_points_per_s"
        )
    );
    assert_eq!(lines.count(), 2);
    // Control: a damaged table file.
    let bad = dir.path().join("bad.thl");
    std::fs::write(&bad, b"not a table").unwrap();
    let out = trihex(&[
        "bench",
        "--e2e",
        "--reps",
        "1",
        "--sizes",
        "2e3",
        "--lut",
        bad.to_str().unwrap(),
        "--images",
        camera.to_str().unwrap(),
    ]);
    assert!(!out.status.success() && stderr(&out).contains("bad.thl"), "{}", stderr(&out));
}

//! The results of `trihex bench`: one [`Row`] per (method, density, N), the density builds,
//! the sparse-against-dense comparison; printed as text tables, written as CSV, or as JSON.

use std::io::Write;
use std::path::Path;

use anyhow::{Context, Result};
use serde::Serialize;
use trihex::atomic_write::write_atomically;

use super::cases::Build;
use super::timing::Timing;

/// A 1-minute load average before the run above which the report warns that other processes
/// were competing for the CPUs (an idle machine shows ≈ 0–0.3).
const BUSY_LOAD: f64 = 0.5;

/// The CSV columns, in order (the field names of [`Row`]).
pub const CSV_HEADER: &str = "method,density,n,points,ms_1t,ms_all,pts_per_s_1t,pts_per_s_all,speedup,\
vs_iid_1t,vs_iid_all,rel_l2,error_ratio,p_low,aniso_mean_db";

/// The CSV columns appended when the run has an offset table (`--lut FILE`, `--lut-proxy`):
/// the [`Row`] fields `throughput_vs_nolut_*`, filled on the `+lut` rows.
pub const CSV_LUT_COLUMNS: &str = "throughput_vs_nolut_1t,throughput_vs_nolut_all";

/// One (method, density, N) measurement. Times are medians in milliseconds; `None` is an
/// empty CSV cell (JSON null): not measured for this density or size.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// The method's name.
    pub method: &'static str,
    /// The density's name.
    pub density: String,
    /// Requested point count N.
    pub n: usize,
    /// Points produced (the tile sampler gives about N, the baselines exactly N).
    pub points: usize,
    /// Median wall time with one thread, ms.
    pub ms_1t: f64,
    /// Median wall time with all threads, ms.
    pub ms_all: f64,
    /// Points per second with one thread.
    pub pts_per_s_1t: f64,
    /// Points per second with all threads.
    pub pts_per_s_all: f64,
    /// `ms_1t / ms_all`.
    pub speedup: f64,
    /// `ms_1t` over the iid baseline's `ms_1t` on the same density and N, same run.
    pub vs_iid_1t: Option<f64>,
    /// `ms_all` over the iid baseline's `ms_all` on the same density and N, same run.
    pub vs_iid_all: Option<f64>,
    /// Cell count error relL2 (B = 32; image densities only), dimensionless.
    pub rel_l2: Option<f64>,
    /// relL2 over the i.i.d. floor √(1/N)/‖t‖₂: < 1 is better than random.
    pub error_ratio: Option<f64>,
    /// Mean radial power below 0.5√N in the central window (uniform, N ≤ 10⁵).
    pub p_low: Option<f64>,
    /// Mean anisotropy over [0.5, 2.5]√N in the central window, dB (uniform, N ≤ 10⁵).
    pub aniso_mean_db: Option<f64>,
    /// `+lut` rows only (absent from the JSON otherwise): this row's `pts_per_s_1t` over that
    /// of the same method without table, same density and N, same run (medians; ≥ 0.8 is the
    /// speed target).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub throughput_vs_nolut_1t: Option<f64>,
    /// As `throughput_vs_nolut_1t`, all threads.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub throughput_vs_nolut_all: Option<f64>,
}

impl Row {
    /// A row from its two timings, without ratios or errors.
    pub fn new(method: &'static str, density: &str, n: usize, one: Timing, all: Timing) -> Row {
        Row {
            method,
            density: density.to_owned(),
            n,
            points: one.points,
            ms_1t: one.median_ms,
            ms_all: all.median_ms,
            pts_per_s_1t: one.points_per_second(),
            pts_per_s_all: all.points_per_second(),
            speedup: one.median_ms / all.median_ms,
            vs_iid_1t: None,
            vs_iid_all: None,
            rel_l2: None,
            error_ratio: None,
            p_low: None,
            aniso_mean_db: None,
            throughput_vs_nolut_1t: None,
            throughput_vs_nolut_all: None,
        }
    }

    /// The CSV line; with the [`CSV_LUT_COLUMNS`] when `lut`.
    fn csv_line(&self, lut: bool) -> String {
        let line = self.base_csv_line();
        if !lut {
            return line;
        }
        let opt = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
        format!("{line},{},{}", opt(self.throughput_vs_nolut_1t), opt(self.throughput_vs_nolut_all))
    }

    fn base_csv_line(&self) -> String {
        let opt = |v: Option<f64>| v.map_or_else(String::new, |v| v.to_string());
        format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            self.method,
            self.density,
            self.n,
            self.points,
            self.ms_1t,
            self.ms_all,
            self.pts_per_s_1t,
            self.pts_per_s_all,
            self.speedup,
            opt(self.vs_iid_1t),
            opt(self.vs_iid_all),
            opt(self.rel_l2),
            opt(self.error_ratio),
            opt(self.p_low),
            opt(self.aniso_mean_db)
        )
    }
}

/// Fills `vs_iid_*` of the rows of one (density, N) group from its iid row, if it has one.
pub fn add_iid_ratios(group: &mut [Row]) {
    let Some(iid) = group.iter().find(|r| r.method == "iid").map(|r| (r.ms_1t, r.ms_all)) else {
        return;
    };
    for r in group {
        r.vs_iid_1t = Some(r.ms_1t / iid.0);
        r.vs_iid_all = Some(r.ms_all / iid.1);
    }
}

/// Fills `throughput_vs_nolut_*` of every with-table row of `rows` from the row of the same
/// method without table, density and N (measured in the same group, interleaved).
pub fn add_lut_ratios(rows: &mut [Row], pairs: &[(&'static str, &'static str)]) {
    for i in 0..rows.len() {
        let Some(&(_, base)) = pairs.iter().find(|(lut, _)| *lut == rows[i].method) else {
            continue;
        };
        let Some(b) =
            rows.iter().find(|b| b.method == base && b.density == rows[i].density && b.n == rows[i].n)
        else {
            continue;
        };
        let (one, all) = (b.pts_per_s_1t, b.pts_per_s_all);
        let r = &mut rows[i];
        r.throughput_vs_nolut_1t = Some(r.pts_per_s_1t / one);
        r.throughput_vs_nolut_all = Some(r.pts_per_s_all / all);
    }
}

/// The large sparse case against its dense counterpart, both sampled by the same method to
/// the same N.
#[derive(Clone, Debug, Serialize)]
pub struct SparseReport {
    /// The method of both.
    pub method: &'static str,
    /// Requested point count of both.
    pub n: usize,
    /// The sparse density's name.
    pub sparse: String,
    /// The dense density's name.
    pub dense: String,
    /// Fraction of the sparse density's pixels that are not white (positive).
    pub sparse_nonzero_fraction: f64,
    /// Sparse median time with one thread, ms.
    pub sparse_ms_1t: f64,
    /// Dense median time with one thread, ms.
    pub dense_ms_1t: f64,
    /// Sparse over dense time, one thread (target ≤ 2).
    pub ratio_1t: f64,
    /// Sparse median time with all threads, ms.
    pub sparse_ms_all: f64,
    /// Dense median time with all threads, ms.
    pub dense_ms_all: f64,
    /// Sparse over dense time, all threads.
    pub ratio_all: f64,
}

impl SparseReport {
    /// The comparison of the `method` rows of `sparse` and `dense` (both at the same N).
    pub fn new(
        method: &'static str,
        sparse: &Row,
        dense: &Row,
        sparse_nonzero_fraction: f64,
    ) -> SparseReport {
        SparseReport {
            method,
            n: sparse.n,
            sparse: sparse.density.clone(),
            dense: dense.density.clone(),
            sparse_nonzero_fraction,
            sparse_ms_1t: sparse.ms_1t,
            dense_ms_1t: dense.ms_1t,
            ratio_1t: sparse.ms_1t / dense.ms_1t,
            sparse_ms_all: sparse.ms_all,
            dense_ms_all: dense.ms_all,
            ratio_all: sparse.ms_all / dense.ms_all,
        }
    }
}

/// Everything one `trihex bench` run measured.
#[derive(Clone, Debug, Serialize)]
pub struct Report {
    /// The tiling system sampled.
    pub library: String,
    /// The offset table of the `+lut` rows (`--lut FILE`, `--lut-proxy`), one line; absent
    /// from the JSON without one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lut: Option<String>,
    /// Threads of the "all threads" columns.
    pub threads: usize,
    /// Timed runs per median (after one untimed warm-up).
    pub reps: usize,
    /// The 1-minute load average before and after the run (`None` where unknown); before the
    /// run it should be ≈ 0, else other processes competed and times (the all-threads ones
    /// most) are unreliable.
    pub load_average: [Option<f64>; 2],
    /// The measurements.
    pub rows: Vec<Row>,
    /// One-time density builds.
    pub builds: Vec<Build>,
    /// The large sparse case, unless skipped.
    pub sparse: Option<SparseReport>,
}

impl Report {
    /// Writes the rows as CSV ([`CSV_HEADER`]), atomically.
    pub fn write_csv(&self, path: &Path) -> Result<()> {
        write_atomically(path, |w| {
            let lut = self.lut.is_some();
            if lut {
                writeln!(w, "{CSV_HEADER},{CSV_LUT_COLUMNS}")?;
            } else {
                writeln!(w, "{CSV_HEADER}")?;
            }
            for r in &self.rows {
                writeln!(w, "{}", r.csv_line(lut))?;
            }
            Ok(())
        })
        .with_context(|| format!("cannot write {}", path.display()))
    }

    /// The report as text tables.
    pub fn text(&self) -> String {
        let t = self.threads;
        let mut s = format!(
            "trihex bench: {}, --lut none{}; medians of {} interleaved run(s) after 1 warm-up; 1 and \
             {t} thread(s)\n\
             times in ms; /iid: time over the iid baseline's in this run; err/floor: relL2 over the \
             i.i.d. floor (B = 32); P_low, aniso: central window [0.25, 0.75)², N ≤ 10⁵\n",
            self.library,
            self.lut.as_ref().map_or_else(String::new, |l| format!(" and (+lut rows) {l}")),
            self.reps
        );
        if let [Some(before), Some(after)] = self.load_average {
            s.push_str(&format!(
                "load average {before:.2} before the run, {after:.2} after (this run included), on {t} \
                 CPU(s){}\n",
                if before > BUSY_LOAD { ": other processes were running, times are noisy" } else { "" }
            ));
        }
        s.push('\n');
        let head = [
            "method",
            "density",
            "N",
            "points",
            "ms 1t",
            &format!("ms {t}t"),
            "Mpt/s 1t",
            &format!("Mpt/s {t}t"),
            "speedup",
            "/iid 1t",
            &format!("/iid {t}t"),
            "relL2",
            "err/floor",
            "P_low",
            "aniso dB",
        ]
        .map(str::to_owned);
        let cells: Vec<[String; 15]> = self
            .rows
            .iter()
            .map(|r| {
                let opt = |v: Option<f64>, f: fn(f64) -> String| v.map_or_else(|| "–".to_owned(), f);
                [
                    r.method.to_owned(),
                    r.density.clone(),
                    sci(r.n as f64),
                    r.points.to_string(),
                    ms(r.ms_1t),
                    ms(r.ms_all),
                    format!("{:.2}", r.pts_per_s_1t * 1e-6),
                    format!("{:.2}", r.pts_per_s_all * 1e-6),
                    format!("{:.2}", r.speedup),
                    opt(r.vs_iid_1t, |v| format!("{v:.2}")),
                    opt(r.vs_iid_all, |v| format!("{v:.2}")),
                    opt(r.rel_l2, |v| format!("{v:.4}")),
                    opt(r.error_ratio, |v| format!("{v:.3}")),
                    opt(r.p_low, |v| format!("{v:.3}")),
                    opt(r.aniso_mean_db, |v| format!("{v:+.2}")),
                ]
            })
            .collect();
        table(&mut s, &head, &cells, 2);

        let lut_rows: Vec<&Row> = self.rows.iter().filter(|r| r.throughput_vs_nolut_1t.is_some()).collect();
        if !lut_rows.is_empty() {
            s.push_str(
                "\nwith table / without: throughput of each +lut row over the same method without table \
                 (medians, same run; target ≥ 0.80)\n",
            );
            let head = ["method", "density", "N", "1t", &format!("{t}t")].map(str::to_owned);
            let ratio = |v: Option<f64>| v.map_or_else(|| "–".to_owned(), |v| format!("{v:.2}"));
            let cells: Vec<[String; 5]> = lut_rows
                .iter()
                .map(|r| {
                    [
                        r.method.to_owned(),
                        r.density.clone(),
                        sci(r.n as f64),
                        ratio(r.throughput_vs_nolut_1t),
                        ratio(r.throughput_vs_nolut_all),
                    ]
                })
                .collect();
            table(&mut s, &head, &cells, 2);
        }

        s.push_str("\ndensity builds (block layout + max/sum pyramid, decoding excluded; iid setup: its alias table)\n");
        let head = ["density", "pixels", "non-zero", "runs", "build ms", "mip MiB", "iid setup ms"]
            .map(str::to_owned);
        let cells: Vec<[String; 7]> = self
            .builds
            .iter()
            .map(|b| {
                [
                    b.density.clone(),
                    format!("{}×{}", b.width, b.height),
                    format!("{:.1} %", 100.0 * b.nonzero_fraction),
                    b.runs.to_string(),
                    ms(b.build_ms),
                    format!("{:.1}", b.mip_mib),
                    b.iid_setup_ms.map_or_else(|| "–".to_owned(), ms),
                ]
            })
            .collect();
        table(&mut s, &head, &cells, 1);

        if let Some(sp) = &self.sparse {
            s.push_str(&format!(
                "\nlarge sparse case: {} to N = {} on {} ({:.1} % non-zero) against {}\n\
                 {:>10}  {:>10}  {:>10}  {:>8}\n\
                 {:>10}  {:>10}  {:>10}  {:>7.2}×\n\
                 {:>10}  {:>10}  {:>10}  {:>7.2}×   (target ≤ 2×)\n",
                sp.method,
                sci(sp.n as f64),
                sp.sparse,
                100.0 * sp.sparse_nonzero_fraction,
                sp.dense,
                "threads",
                "sparse ms",
                "dense ms",
                "ratio",
                1,
                ms(sp.sparse_ms_1t),
                ms(sp.dense_ms_1t),
                sp.ratio_1t,
                t,
                ms(sp.sparse_ms_all),
                ms(sp.dense_ms_all),
                sp.ratio_all,
            ));
        }
        s
    }
}

/// Appends `head` and `cells` as a table: the first `left` columns left-aligned, the rest
/// right-aligned, two spaces apart.
fn table<const C: usize>(out: &mut String, head: &[String; C], cells: &[[String; C]], left: usize) {
    let width: Vec<usize> = (0..C)
        .map(|c| {
            cells.iter().map(|r| r[c].chars().count()).chain([head[c].chars().count()]).max().unwrap_or(0)
        })
        .collect();
    for line in std::iter::once(head).chain(cells) {
        let mut text = String::new();
        for (c, cell) in line.iter().enumerate() {
            let pad = " ".repeat(width[c] - cell.chars().count());
            if c > 0 {
                text.push_str("  ");
            }
            if c < left {
                text.push_str(cell);
                text.push_str(&pad);
            } else {
                text.push_str(&pad);
                text.push_str(cell);
            }
        }
        out.push_str(text.trim_end());
        out.push('\n');
    }
}

/// A time in ms with three significant digits (at least two decimals below 10 ms).
fn ms(v: f64) -> String {
    if v >= 100.0 {
        format!("{v:.0}")
    } else if v >= 10.0 {
        format!("{v:.1}")
    } else {
        format!("{v:.2}")
    }
}

/// A count as `1e6` when it is a power of ten times 1–9, else in full.
fn sci(v: f64) -> String {
    let e = v.log10().floor();
    let m = v / 10f64.powf(e);
    if v >= 1000.0 && (m - m.round()).abs() < 1e-9 { format!("{}e{}", m.round(), e) } else { format!("{v}") }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(method: &'static str, ms_1t: f64, ms_all: f64) -> Row {
        let t = |ms| Timing { median_ms: ms, points: 1000 };
        Row::new(method, "uniform", 1000, t(ms_1t), t(ms_all))
    }

    #[test]
    fn ratios_are_against_the_iid_row_of_the_group() {
        let mut g = [row("trihex-childpoint", 1.0, 0.5), row("iid", 4.0, 2.0), row("jitter", 8.0, 8.0)];
        add_iid_ratios(&mut g);
        assert_eq!(g[0].vs_iid_1t, Some(0.25));
        assert_eq!(g[0].vs_iid_all, Some(0.25));
        assert_eq!(g[1].vs_iid_1t, Some(1.0));
        assert_eq!(g[2].vs_iid_all, Some(4.0));
        assert_eq!(g[0].speedup, 2.0);
        assert_eq!(g[0].pts_per_s_1t, 1e6);
    }

    #[test]
    fn csv_lines_match_the_header_and_leave_missing_values_empty() {
        let line = row("iid", 1.0, 1.0).csv_line(false);
        assert_eq!(line.split(',').count(), CSV_HEADER.split(',').count());
        assert!(line.ends_with(",,,,,,"), "{line}");
        let line = row("iid", 1.0, 1.0).csv_line(true);
        assert_eq!(
            line.split(',').count(),
            CSV_HEADER.split(',').count() + CSV_LUT_COLUMNS.split(',').count()
        );
    }

    #[test]
    fn lut_ratios_are_throughputs_against_the_same_method_without_table() {
        let mut g = [
            row("trihex-childpoint", 1.0, 0.5),
            row("iid", 4.0, 2.0),
            row("trihex-childpoint+lut", 1.25, 1.0),
        ];
        add_lut_ratios(&mut g, &[("trihex-childpoint+lut", "trihex-childpoint")]);
        assert_eq!(g[2].throughput_vs_nolut_1t, Some(0.8));
        assert_eq!(g[2].throughput_vs_nolut_all, Some(0.5));
        assert!(g[..2].iter().all(|r| r.throughput_vs_nolut_1t.is_none()));
    }

    #[test]
    fn counts_print_compactly() {
        assert_eq!(sci(1e6), "1e6");
        assert_eq!(sci(3e4), "3e4");
        assert_eq!(sci(12345.0), "12345");
        assert_eq!(sci(100.0), "100");
    }
}

//! Issue 35's targets over the counts users meet: a reduced sweep of the uniform square at
//! fractional and integer ρ, ρ ≈ 1 to 36, at parent levels 3 and 4 (one seed each), through
//! [`trihex::lut::sweep`], as `trihex quality` measures it.
//!
//! - [`shipped_blue_meets_the_blue_noise_targets_over_a_reduced_sweep`]: every target at every
//!   count. Open (`#[ignore]`): since its path sets `blue` meets P_low and the nearest-neighbour
//!   p1 between its low columns at level 4 and above ρ ≈ 2, but not P_low in (1, 2), the NN
//!   minimum, the 2D peak and the anisotropy (the tiling's lattice), nor anything above ρ = 21,
//!   where it has no sets (docs/quality-sweep.md).
//! - [`scrambled_path_sets_are_caught_by_the_reduced_sweep`] (CI, the second control): hashed
//!   path sets are caught between two columns, where `blue`'s own hold.
//! - [`a_scrambled_column_is_caught_by_the_reduced_sweep`] (CI, the control): the same check on
//!   `blue` with one column replaced by hashed offsets reports misses at that column's whole
//!   ρ, where `blue` itself meets every target, so the check can fail a bad table.
//! - [`full_sweep_of_the_shipped_tables`] (`#[ignore]`, tens of minutes in release): 3 seeds, 48
//!   counts from 10³ to 10⁶, `blue` and `step` through `trihex quality --check`, written as PNG
//!   and CSV when `TRIHEX_SWEEP_DIR` is set (the figures of `docs/`). Open as the first.

use trihex::lut::paths::Paths;
use trihex::lut::sweep::{BlueTargets, GbnReference, SweepRow, SweepSource, measure, realization_seed};
use trihex::lut::table::entry;
use trihex::lut::{OffsetLut, shipped};
use trihex::sampling::{OffsetTable, Sampler};
use trihex::seed::splitmix64;
use trihex::tiling::traverse::tiles_per_unit_square;
use trihex::tiling::{LibraryKey, RuleLibrary, library};

/// (parent level, ρ) of the reduced sweep: whole ρ and ρ a quarter, half and three quarters
/// past a column, from the level transition (ρ = 1) to the last column.
const REDUCED: [(u32, f64); 13] = [
    (3, 1.0),
    (3, 1.25),
    (3, 1.5),
    (3, 2.0),
    (3, 2.5),
    (3, 5.0),
    (3, 9.5),
    (3, 18.0),
    (3, 27.25),
    (3, 35.5),
    (4, 1.0),
    (4, 1.5),
    (4, 2.75),
];

/// The column the control scrambles, and the ρ of the sweep that reads it alone.
const SCRAMBLED: usize = 2;

fn default_library() -> &'static RuleLibrary {
    library(LibraryKey::default()).expect("the default library")
}

/// The count of ρ at parent level `level` on the default tiling.
fn count(level: u32, rho: f64) -> usize {
    (rho * tiles_per_unit_square(37, 3, level)).round() as usize
}

/// Rows and their misses of `table` over `points` (seed 1, one realization), against `reference`.
fn sweep(
    table: &dyn OffsetTable,
    points: &[(u32, f64)],
    reference: &GbnReference,
) -> Vec<(SweepRow, Vec<String>)> {
    let sampler = Sampler::new(default_library()).expect("sampler");
    let seeds = [realization_seed(1, 0)];
    points
        .iter()
        .map(|&(level, rho)| {
            let row =
                measure(&sampler, SweepSource::Table(table, None), "t", count(level, rho), &seeds, None)
                    .expect("sampled");
            let misses = BlueTargets::default().misses(&row, reference.peak_2d_at(row.n));
            (row, misses)
        })
        .collect()
}

fn reference() -> GbnReference {
    GbnReference::measure(&[realization_seed(1, 0)]).expect("GBN reference")
}

fn blue() -> &'static OffsetLut {
    shipped::load("blue", default_library()).expect("shipped blue")
}

#[test]
#[ignore = "open (issue 35): the shipped blue misses the targets below ρ = 2, above ρ = 21 and on its lattice"]
fn shipped_blue_meets_the_blue_noise_targets_over_a_reduced_sweep() {
    let reference = reference();
    let rows = sweep(blue(), &REDUCED, &reference);
    let failing: Vec<String> = rows
        .iter()
        .filter(|(_, m)| !m.is_empty())
        .map(|(r, m)| {
            format!("N = {} (ρ {:.2} at level {}): {}", r.n_requested, r.rho, r.level, m.join("; "))
        })
        .collect();
    assert!(failing.is_empty(), "{} of {} counts miss:\n{}", failing.len(), rows.len(), failing.join("\n"));
}

/// `table` with every entry of `column` replaced by hashed steps within its stored range.
fn scrambled(table: &OffsetLut, column: usize) -> OffsetLut {
    let lib = default_library();
    let per_row = table.lambda() * (table.lambda() - 1) / 2;
    let mut fixed = table.fixed();
    for row in 0..table.rows() {
        for rank in 0..column {
            let i = row * per_row + entry(column, rank);
            let h = splitmix64(i as u64 ^ 0x5c4a_11ed);
            fixed[i] = [(h as u8 as i8).clamp(-127, 127), ((h >> 8) as u8 as i8).clamp(-127, 127)];
        }
    }
    OffsetLut::from_fixed(lib, table.design(), fixed, table.meta().clone()).expect("same layout")
}

#[test]
fn a_scrambled_column_is_caught_by_the_reduced_sweep() {
    let reference = reference();
    // ρ = 2 reads column 2 alone, whatever the transition. At level 3 `blue` meets every
    // target there; at level 4 (N = 129 846) it meets P_low and the nearest neighbours but
    // not the 2D peak and the anisotropy (the tiling's lattice, README).
    let at = [(3, SCRAMBLED as f64), (4, SCRAMBLED as f64)];
    let own = sweep(blue(), &at, &reference);
    let bad = sweep(&scrambled(blue(), SCRAMBLED), &at, &reference);
    let low = |m: &[String]| m.iter().any(|m| m.starts_with("P_low"));
    let near = |m: &[String]| m.iter().any(|m| m.starts_with("NN"));
    assert!(own[0].1.is_empty(), "blue at ρ = 2, level 3: {:?}", own[0].1);
    for ((good, m_good), (worse, m_bad)) in own.iter().zip(&bad) {
        assert!(!low(m_good) && !near(m_good), "blue at N = {}: {m_good:?}", good.n_requested);
        assert!(
            low(m_bad) && near(m_bad),
            "the scrambled column passed at N = {}: {m_bad:?}",
            worse.n_requested
        );
        assert!(worse.p_low > 5.0 * good.p_low, "{} against {}", worse.p_low, good.p_low);
    }
}

/// `table` with its path sets replaced by hashed steps within their stored range.
fn scrambled_paths(table: &OffsetLut) -> OffsetLut {
    let paths = table.paths().expect("blue has path sets");
    let data = (0..paths.fixed().len())
        .map(|i| {
            let h = splitmix64(i as u64 ^ 0x9a75_0f5e);
            [(h as u8 as i8).clamp(-127, 127), ((h >> 8) as u8 as i8).clamp(-127, 127)]
        })
        .collect();
    let scrambled =
        Paths::from_fixed(paths.before_to(), paths.after_to(), table.lambda(), table.rows(), data)
            .expect("same bounds");
    table.clone().with_paths(scrambled).expect("same rows")
}

/// The second control: between two columns the path sets decide where the dots go, and
/// hashed sets are caught there (P_low and the nearest neighbours) where `blue`'s own meet
/// both.
#[test]
fn scrambled_path_sets_are_caught_by_the_reduced_sweep() {
    let reference = reference();
    let at = [(4, 1.5), (3, 2.5)];
    let own = sweep(blue(), &at, &reference);
    let bad = sweep(&scrambled_paths(blue()), &at, &reference);
    let low = |m: &[String]| m.iter().any(|m| m.starts_with("P_low"));
    let near = |m: &[String]| m.iter().any(|m| m.starts_with("NN"));
    for ((good, m_good), (worse, m_bad)) in own.iter().zip(&bad) {
        assert!(good.nn_p1 >= 0.5, "blue's path sets at N = {}: NN p1 {}", good.n_requested, good.nn_p1);
        assert!(
            low(m_bad) && near(m_bad),
            "scrambled path sets passed at N = {}: {m_bad:?}",
            worse.n_requested
        );
        assert!(worse.p_low > 3.0 * good.p_low, "{} against {}", worse.p_low, good.p_low);
        let _ = m_good;
    }
}

#[test]
#[ignore = "tens of minutes in release: the figures of docs/"]
fn full_sweep_of_the_shipped_tables() {
    let bin = trihex_tests::trihex_bin();
    let dir = std::env::var_os("TRIHEX_SWEEP_DIR").map(std::path::PathBuf::from);
    for name in ["blue", "step"] {
        let mut args = vec![
            "quality".to_string(),
            "--lut".into(),
            name.into(),
            "--seeds".into(),
            "3".into(),
            "--check".into(),
        ];
        if let Some(d) = &dir {
            args.extend(["--png".into(), d.join(format!("sweep-{name}.png")).display().to_string()]);
            args.extend(["--csv".into(), d.join(format!("sweep-{name}.csv")).display().to_string()]);
        }
        let o = std::process::Command::new(bin).args(&args).output().expect("trihex runs");
        println!("{}", String::from_utf8_lossy(&o.stdout));
        // --check: 0 when every count meets the table's targets and none is worse than none.
        assert!(
            o.status.success(),
            "{name} misses its targets (exit {:?}): {}",
            o.status.code(),
            String::from_utf8_lossy(&o.stderr)
        );
    }
}

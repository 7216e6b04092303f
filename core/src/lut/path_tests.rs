//! Tests of path sets: their file section, their lookup and their bake (tiny windows).

use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

use super::file::{LutFileError, decode, encode};
use super::path_bake::{PathBounds, bake_paths};
use super::paths::Paths;
use super::tests::{reseal, tiny_table};
use super::{BakeParams, Objective, OffsetLut};
use crate::DVec2;
use crate::sampling::{OffsetTable, ParentKey, Sampler, Transition, dither};
use crate::tiling::RuleLibrary;
use crate::tiling::shipped::{LibraryKey, library};

fn lib() -> &'static RuleLibrary {
    library(LibraryKey::default()).unwrap()
}

fn tiny_bounds() -> PathBounds {
    PathBounds { before_to: 3, after_to: 5, fractions: 3 }
}

fn tiny_paths_params() -> BakeParams {
    BakeParams { parents: 600, min_points: 1_800, iterations: 6, ..BakeParams::quick(5) }
}

fn bake_tiny_paths() -> Paths {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    bake_paths(
        lib(),
        tiny_table(),
        &objective,
        &tiny_paths_params(),
        tiny_bounds(),
        &AtomicBool::new(false),
        |_| {},
    )
    .unwrap()
}

/// The tiny table with tiny path sets, baked once per test process.
fn tiny_with_paths() -> &'static OffsetLut {
    static TABLE: OnceLock<OffsetLut> = OnceLock::new();
    TABLE.get_or_init(|| tiny_table().clone().with_paths(bake_tiny_paths()).unwrap())
}

#[test]
fn path_sets_round_trip_as_version_4_and_tables_without_them_stay_version_3() {
    let with = tiny_with_paths();
    let bytes = encode(lib(), with);
    assert_eq!(bytes[8..12], 4u32.to_le_bytes());
    let back = decode(lib(), &bytes).unwrap();
    assert_eq!(&back, with);
    assert_eq!(back.paths().map(|p| (p.before_to(), p.after_to())), Some((3, 5)));
    assert_eq!(encode(lib(), &back), bytes, "canonical");
    let without = encode(lib(), tiny_table());
    assert_eq!(without[8..12], 3u32.to_le_bytes());
    assert!(decode(lib(), &without).unwrap().paths().is_none());
    // The path section after the columns: B_to, A_to, then one section per set.
    let at = without.len() - 4;
    assert_eq!(bytes[12..at], without[12..at], "the columns come first, as in version 3");
    // Damaged: bounds out of order, a truncated section, a version-3 header over paths.
    let mut bad = bytes.clone();
    bad[at..at + 4].copy_from_slice(&9u32.to_le_bytes());
    reseal(&mut bad);
    let err = decode(lib(), &bad).unwrap_err();
    assert!(matches!(err, LutFileError::Field { field: "path set bounds", .. }), "{err}");
    let mut short = bytes[..bytes.len() - 40].to_vec();
    short.extend_from_slice(&[0; 4]);
    reseal(&mut short);
    assert!(matches!(decode(lib(), &short), Err(LutFileError::Length { .. })));
    let mut v3 = bytes.clone();
    v3[8..12].copy_from_slice(&3u32.to_le_bytes());
    reseal(&mut v3);
    assert!(
        matches!(decode(lib(), &v3), Err(LutFileError::Length { .. })),
        "a v3 header does not read the paths"
    );
}

#[test]
fn a_path_bake_is_reproducible_for_any_thread_count_and_moves_the_sets() {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(bake_tiny_paths);
    let two = tiny_with_paths().paths().unwrap();
    assert_eq!(&one, two);
    // Control: the sets left their starts (columns c − 1 and c).
    let table = tiny_table();
    let (mut moved_b, mut moved_a) = (0, 0);
    for row in 0..table.rows() {
        for c in 2..=5 {
            if c <= 3 {
                for rank in 0..c - 1 {
                    let start = table.row_offset(row, c - 1, rank);
                    let b = with_paths_offset(row, c, rank, true);
                    moved_b += usize::from((b - start).length() > 1e-3);
                }
            }
            for rank in 0..c {
                let a = with_paths_offset(row, c, rank, false);
                moved_a += usize::from((a - table.row_offset(row, c, rank)).length() > 1e-3);
            }
        }
    }
    assert!(moved_b > 100 && moved_a > 100, "moved {moved_b} before and {moved_a} after entries");
}

/// B_c (`before`) or A_c of `row` in child-level lattice units, read through the path lookup
/// at the ends of the parent's passage.
fn with_paths_offset(row: usize, c: usize, rank: usize, before: bool) -> DVec2 {
    let table = tiny_with_paths();
    let key = key_of_row(row);
    let u = dither(key.rank, 37);
    // Just before and just after the parent's own dither.
    let t = if before { u * (1.0 - 1e-9) } else { u + (1.0 - u) * 1e-9 };
    let mut out = [DVec2::ZERO; 37];
    table.path_offsets_at(key, (c - 1) as f64 + t, u, &mut out[..c]);
    out[rank]
}

/// A parent key of `row` (the tiny table's key design is the shape key: any rank).
fn key_of_row(row: usize) -> ParentKey {
    let parents = super::KeyDesign::Shape.parents(lib());
    ParentKey { rank: (row % 37) as u32, ..parents[row] }
}

#[test]
#[allow(clippy::needless_range_loop)] // ranks index the table and `out` alike
fn each_parent_runs_from_the_column_through_its_sets_to_the_next_column() {
    let table = tiny_with_paths();
    let paths = table.paths().unwrap();
    let mut out = [DVec2::ZERO; 37];
    let mut each = [DVec2::ZERO; 37];
    // A row whose before set of interval (1, 2) moved (the control below), and two others.
    let moved = (0..table.rows())
        .find(|&row| {
            (with_paths_offset(row, 2, 0, true) - tiny_table().row_offset(row, 1, 0)).length() > 1e-3
        })
        .expect("some before set moved");
    for row in [moved, 0, 100] {
        let key = key_of_row(row);
        let u = dither(key.rank, 37);
        for c in 2..=7usize {
            let lo = (c - 1) as f64;
            let at = |t: f64, out: &mut [DVec2; 37]| table.path_offsets_at(key, lo + t, u, &mut out[..c]);
            // Whole ρ: the column itself.
            at(0.0, &mut out);
            for rank in 0..c - 1 {
                assert_eq!(out[rank], table.row_offset(row, c - 1, rank));
            }
            // Just above the column below: still there (the path starts at it).
            at(1e-9, &mut out);
            for rank in 0..c - 1 {
                assert!((out[rank] - table.row_offset(row, c - 1, rank)).length() < 1e-6);
            }
            // Just below the next column: there.
            at(1.0 - 1e-9, &mut out);
            for rank in 0..c {
                assert!(
                    (out[rank] - table.row_offset(row, c, rank)).length() < 1e-6,
                    "row {row} c {c} rank {rank}"
                );
            }
            // At the parent's own passage: B before, A after (where the table has them),
            // otherwise the columns (per-parent passages of width 0).
            let before = u * (1.0 - 1e-12);
            at(before, &mut out);
            for rank in 0..c - 1 {
                let expected = if paths.has_before(c) {
                    with_paths_offset(row, c, rank, true)
                } else {
                    table.row_offset(row, c - 1, rank)
                };
                assert!((out[rank] - expected).length() < 1e-6);
            }
            let after = u + (1.0 - u) * 1e-12;
            at(after, &mut out);
            for rank in 0..c {
                let expected = if paths.has_after(c) {
                    with_paths_offset(row, c, rank, false)
                } else {
                    table.row_offset(row, c, rank)
                };
                assert!((out[rank] - expected).length() < 1e-6);
            }
            // One call per parent and one per child agree bit for bit, at any ρ.
            for t in [0.1, 0.37, 0.5, 0.93] {
                at(t, &mut out);
                let children: Vec<(u32, f64)> = (0..c as u32).map(|r| (r, lo + t)).collect();
                table.path_offsets_each(key, &children, u, &mut each[..c]);
                assert_eq!(out[..c], each[..c], "row {row} c {c} t {t}");
            }
        }
    }
    // Control: at row `moved` B differs from the column, so the checks above can fail.
    let key = key_of_row(moved);
    let u = dither(key.rank, 37);
    table.path_offsets_at(key, 1.0 + u * 0.999, u, &mut out[..1]);
    assert!((out[0] - tiny_table().row_offset(moved, 1, 0)).length() > 1e-4);
    // A table without sets samples Paths as per-parent passages of width 0.
    let plain = tiny_table();
    let key = key_of_row(3);
    let u = dither(key.rank, 37);
    let mut expected = [DVec2::ZERO; 37];
    for rho in [2.2, 2.0 + u + 1e-6, 9.9, 36.5] {
        let n = rho.ceil() as usize;
        plain.path_offsets_at(key, rho, u, &mut out[..n]);
        plain.offsets_at(key, Transition::Paths.column(rho, u), &mut expected[..n]);
        assert_eq!(out[..n], expected[..n], "ρ {rho}");
    }
}

#[test]
fn sampling_with_paths_is_identical_for_one_and_two_threads_and_differs_from_per_parent() {
    let lib = lib();
    let s = Sampler::new(lib).unwrap();
    let table = tiny_with_paths();
    let ramp = crate::density::ImageDensity::from_fn(128, 128, |p| 0.02 + 0.98 * p.x).unwrap();
    let run = |threads: usize, transition| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let request = crate::sampling::Request {
                transition: Some(transition),
                seed: 3,
                ..crate::sampling::Request::count(30_000)
            };
            s.sample(&ramp, table, &request).unwrap()
        })
    };
    let (a, b) = (run(1, Transition::Paths), run(2, Transition::Paths));
    assert_eq!(a, b);
    // Through a shared reference (how shipped tables are passed) the sets are read too.
    let request = crate::sampling::Request {
        transition: Some(Transition::Paths),
        seed: 3,
        ..crate::sampling::Request::count(30_000)
    };
    assert_eq!(s.sample(&ramp, &table, &request).unwrap(), a, "&&OffsetLut forwards the path sets");
    assert_eq!(table.transition(), Transition::Blend, "the tiny table's metadata names none");
    // Control: the sets move the points (the same children are emitted as per-parent's
    // passages of width 0 would, at other places).
    let per_parent = run(2, Transition::PerParent);
    assert_ne!(a.samples, per_parent.samples);
}

/// Damaged tables, resealed so the checksum passes and the parser behind it is reached: random
/// bytes overwritten, the file cut or lengthened. Each decoding (run-time and embedded) either
/// refuses the file with an error or gives a table whose every lookup (each row, rank and
/// transition, at whole and fractional rank ranges, path sets included) returns finite offsets:
/// never a panic. Control: the undamaged file decodes to the table.
#[test]
fn damaged_tables_are_refused_or_sound_never_a_panic() {
    use proptest::prelude::*;
    let table = tiny_with_paths();
    let good = encode(lib(), table);
    assert_eq!(&decode(lib(), &good).unwrap(), table);
    let lambda = lib().subdivision().lambda() as usize;
    let look_everywhere = |lut: &OffsetLut| {
        let mut out = vec![DVec2::ZERO; lambda];
        for parent in lut.design().parents(lib()).into_iter().take(60) {
            for rho in [1.0, 1.5, 2.25, 3.75, 5.5, lambda as f64 - 0.5, lambda as f64] {
                lut.offsets_at(parent, rho, &mut out);
                assert!(out.iter().all(|o| o.is_finite()));
                lut.path_offsets_at(parent, rho, 0.4, &mut out);
                assert!(out.iter().all(|o| o.is_finite()));
            }
        }
        assert!(lut.max_offset().is_finite());
    };
    let mut runner = proptest::test_runner::TestRunner::new(proptest::test_runner::Config {
        cases: 96,
        ..Default::default()
    });
    let strategy = (
        proptest::collection::vec((60usize..good.len() - 4, any::<u8>()), 1..6),
        prop_oneof![Just(0i64), -40i64..0, 1i64..40],
    );
    runner
        .run(&strategy, |(writes, resize)| {
            let mut bytes = good.clone();
            for (at, value) in writes {
                bytes[at] = value;
            }
            let len = (bytes.len() as i64 + resize).max(64) as usize;
            bytes.resize(len, 0x5a);
            reseal(&mut bytes);
            if let Ok(lut) = decode(lib(), &bytes) {
                look_everywhere(&lut);
            }
            let embedded: &'static [u8] = Vec::leak(bytes);
            if let Ok(lut) = super::file::decode_embedded(lib(), embedded) {
                look_everywhere(&lut);
            }
            Ok(())
        })
        .unwrap();
}

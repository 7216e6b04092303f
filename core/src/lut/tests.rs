//! Tests of tables, files and bakes (fast: tiny windows).

use std::sync::OnceLock;
use std::sync::atomic::AtomicBool;

use super::bake::{bake_columns, initial_offsets, reference_spectrum};
use super::eval::{quality, uniform_windows};
use super::*;
use crate::DVec2;
use crate::sampling::{CentroidOffsets, OffsetTable, PER_PARENT_WIDTH, ParentKey, Sampler, Transition};
use crate::tiling::RuleLibrary;
use crate::tiling::shipped::{LibraryKey, library};

fn lib() -> &'static RuleLibrary {
    library(LibraryKey::default()).unwrap()
}

/// A tiny GBN bake of every column (shape key): seconds. Columns 1 and 2 get larger
/// windows (1 800 and 900 parents) from `min_points`.
fn tiny_params() -> BakeParams {
    BakeParams {
        parents: 600,
        min_points: 1_800,
        iterations: 8,
        lattice_class_parents: 3_000,
        ..BakeParams::quick(5)
    }
}

/// A GBN bake (the target's default objective) of `columns` with the shape key, from
/// `table`, never cancelled.
fn bake_shape(params: &BakeParams, columns: &[usize], table: Vec<DVec2>) -> Result<Vec<DVec2>, BakeError> {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    bake_columns(lib(), KeyDesign::Shape, &objective, params, columns, table, &AtomicBool::new(false), |_| {})
}

fn tiny_meta() -> LutMeta {
    LutMeta {
        target: "gbn".into(),
        optimizer: "gbn test".into(),
        params: tiny_params().describe(),
        seed: 5,
        version: "test".into(),
    }
}

fn bake_tiny() -> OffsetLut {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    bake(lib(), KeyDesign::Shape, &objective, &tiny_params(), tiny_meta(), &AtomicBool::new(false), |_| {})
        .unwrap()
}

/// The tiny table, baked once per test process.
pub(crate) fn tiny_table() -> &'static OffsetLut {
    static TABLE: OnceLock<OffsetLut> = OnceLock::new();
    TABLE.get_or_init(bake_tiny)
}

#[test]
fn file_round_trips_canonically() {
    let lut = tiny_table();
    let bytes = encode(lib(), lut);
    let back = decode(lib(), &bytes).unwrap();
    assert_eq!(&back, lut);
    assert_eq!(encode(lib(), &back), bytes);
    assert_eq!(back.meta(), &tiny_meta());
    assert_eq!(back.rows(), lib().rules().len());
}

#[test]
fn damaged_files_are_refused_with_the_reason() {
    let bytes = encode(lib(), tiny_table());
    // A flipped offset byte: only the checksum can tell.
    let mut flipped = bytes.clone();
    let mid = bytes.len() / 2;
    flipped[mid] ^= 0x10;
    assert!(matches!(decode(lib(), &flipped), Err(LutFileError::Checksum { .. })));
    // Truncated, empty, not a table, another format version.
    assert!(matches!(decode(lib(), &bytes[..bytes.len() - 7]), Err(LutFileError::Length { .. })));
    assert!(matches!(decode(lib(), &[]), Err(LutFileError::Magic)));
    assert!(matches!(
        decode(lib(), b"TRIHEXRL and more bytes than a header needs to have......"),
        Err(LutFileError::Magic)
    ));
    let mut version = bytes.clone();
    version[8] = 9;
    assert!(matches!(decode(lib(), &version), Err(LutFileError::Version { found: 9 })));
    // A table baked for another tiling (λ = 19) is refused before its length is trusted.
    let other = library(LibraryKey { lambda: 19, ..LibraryKey::default() }).unwrap();
    let err = decode(other, &bytes).unwrap_err();
    assert!(matches!(err, LutFileError::Library { field: "λ", .. }), "{err}");
    assert!(err.to_string().contains("another tiling"), "{err}");
    // The unchanged file decodes (control).
    assert!(decode(lib(), &bytes).is_ok());
}

#[test]
fn a_quick_bake_is_reproducible_byte_for_byte_for_any_thread_count() {
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(bake_tiny);
    assert_eq!(encode(lib(), &one), encode(lib(), tiny_table()));
    // Another seed gives another table (control: the comparison can fail).
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    let params = BakeParams { seed: 6, ..tiny_params() };
    let other =
        bake(lib(), KeyDesign::Shape, &objective, &params, tiny_meta(), &AtomicBool::new(false), |_| {})
            .unwrap();
    assert_ne!(other.fixed(), tiny_table().fixed());
}

/// Columns are baked independently, each in the window of its size: a bake of some columns
/// gives them bit for bit as the bake of all (so a table can be rebuilt column by column), and
/// `min_points` changes exactly the columns whose window it enlarges (control: columns 1 and 2
/// differ without it).
#[test]
fn columns_bake_independently_and_min_points_changes_only_the_low_columns() {
    let start = initial_offsets(lib(), KeyDesign::Shape);
    let run = |params: &BakeParams, columns: &[usize]| bake_shape(params, columns, start.clone()).unwrap();
    let params = tiny_params();
    let all: Vec<usize> = (1..37).collect();
    let whole = run(&params, &all);
    let some = run(&params, &[2, 20]);
    let without = run(&BakeParams { min_points: 0, ..params }, &[1, 2, 3, 20]);
    let per_row = super::table::entries_per_row(37);
    let column = |t: &[DVec2], c: usize| -> Vec<DVec2> {
        (0..t.len() / per_row)
            .flat_map(|row| (0..c).map(move |i| t[row * per_row + super::table::entry(c, i)]))
            .collect()
    };
    for c in 1..37 {
        let expected = if c == 2 || c == 20 { column(&whole, c) } else { column(&start, c) };
        assert!(column(&some, c) == expected, "column {c} of the partial bake");
    }
    assert_ne!(column(&whole, 1), column(&start, 1), "the bake moves column 1");
    for c in [1, 2] {
        assert_ne!(column(&without, c), column(&whole, c), "column {c}: min_points enlarges its window");
    }
    for c in [3, 20] {
        assert!(column(&without, c) == column(&whole, c), "column {c} has the same window either way");
    }
    assert_eq!(params.parents_for(1), 1_800);
    assert_eq!(params.parents_for(2), 900);
    assert_eq!(params.parents_for(3), 600);
}

/// A bake watching the tiling's hex lattices is as reproducible as any (the same entries for
/// one thread and for all), and the watch changes the table: the tiling's lattice peaks are
/// above the target power in the window from the start (control: without it, other entries).
/// The same for a bake of fractional rank ranges (`between`).
#[test]
fn guarded_and_fractional_bakes_are_reproducible_and_act() {
    let start = initial_offsets(lib(), KeyDesign::Shape);
    let run = |params: &BakeParams| bake_shape(params, &[3, 20], start.clone()).unwrap();
    let plain = run(&tiny_params());
    let mut tables = Vec::new();
    // Each option: its parameters, the end of their metadata line, and the word that the
    // plain line lacks.
    for (params, line, word) in [
        (
            BakeParams { lattice_generations: 2, ..tiny_params() },
            " lattice_generations=2 lattice_class_parents=3000",
            "lattice",
        ),
        (
            BakeParams { lattice_generations: 2, lattice_target: 0.5, ..tiny_params() },
            " lattice_generations=2 lattice_target=0.5 lattice_class_parents=3000",
            "lattice",
        ),
        (
            BakeParams { lattice_generations: 2, lattice_relative: true, lattice_step: 0.5, ..tiny_params() },
            " lattice_generations=2 lattice_relative=1 lattice_step=0.5 lattice_class_parents=3000",
            "lattice",
        ),
        (
            BakeParams { lattice_generations: 2, lattice_halfway: false, ..tiny_params() },
            " lattice_generations=2 lattice_halfway=0 lattice_class_parents=3000",
            "lattice",
        ),
        (BakeParams { between: 1, ..tiny_params() }, " between=1 between_weight=1", "between"),
        (
            BakeParams { between: 1, transition: Transition::PerParent, ..tiny_params() },
            " between=1 between_weight=1 transition=per-parent",
            "per-parent",
        ),
        (
            BakeParams { between: 1, transition: Transition::Upper, ..tiny_params() },
            " between=1 between_weight=1 transition=upper",
            "upper",
        ),
    ] {
        let all = run(&params);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| run(&params));
        assert!(one == all, "{word}: one thread and all threads bake the same entries");
        assert!(plain != all, "{word}: the option changes the table");
        assert!(params.describe().ends_with(line), "{}", params.describe());
        assert!(!tiny_params().describe().contains(word), "{}", tiny_params().describe());
        // The metadata line tells the sampler which transition the table is for.
        let meta = |params: &BakeParams| LutMeta { params: params.describe(), ..LutMeta::default() };
        assert_eq!(meta(&params).transition(), params.transition, "{word}");
        tables.push(all);
    }
    // The relative target with the shorter step, and the guard without its halfway part,
    // change the guarded table.
    assert!(tables[2] != tables[0] && tables[2] != tables[1]);
    assert!(tables[3] != tables[0] && tables[3] != tables[2]);
    // The fractional ranges in per-parent passages and in the upper column alone are other
    // configurations than blended.
    assert!(tables[5] != tables[4] && tables[6] != tables[4] && tables[6] != tables[5]);
}

/// The fractional ranges a column is optimized for: k/(K + 1), and with the upper column
/// alone also just above the column below (where no parent emits the column's last rank:
/// below the smallest dither of every supported λ).
#[test]
fn the_upper_transition_also_optimizes_the_column_without_its_last_rank() {
    use super::bake::{UPPER_FIRST_FRACTION, fractional_ranges};
    assert_eq!(fractional_ranges(3, Transition::Blend), vec![0.25, 0.5, 0.75]);
    assert_eq!(fractional_ranges(3, Transition::PerParent), vec![0.25, 0.5, 0.75]);
    assert_eq!(fractional_ranges(3, Transition::Upper), vec![UPPER_FIRST_FRACTION, 0.25, 0.5, 0.75]);
    assert!(fractional_ranges(0, Transition::Upper).is_empty(), "no fractional ranges without --between");
    assert!(UPPER_FIRST_FRACTION < crate::sampling::dither(0, 61));
}

/// A warm-started column starts from the column below as the bake leaves it, not from its own
/// entries: re-baking columns 2 and 3 over a table whose column 3 is scrambled gives the same
/// entries (control: without the warm start the scrambled start shows), the same for one thread
/// and all, and column 3 ends closer to column 2 than when it starts from its references.
#[test]
fn warm_started_columns_start_from_the_column_below() {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    let start = initial_offsets(lib(), KeyDesign::Shape);
    let per_row = super::table::entries_per_row(37);
    let mut scrambled = start.clone();
    for (row, chunk) in scrambled.chunks_mut(per_row).enumerate() {
        for i in 0..3 {
            chunk[super::table::entry(3, i)] = DVec2::new(0.1 * (row % 5) as f64, -0.07 * i as f64);
        }
    }
    let run = |params: &BakeParams, table: &[DVec2]| bake_shape(params, &[2, 3], table.to_vec()).unwrap();
    let warm = BakeParams { warm_start: true, ..tiny_params() };
    let from_start = run(&warm, &start);
    assert!(run(&warm, &scrambled) == from_start, "the warm start does not read column 3's own entries");
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| run(&warm, &start));
    assert!(one == from_start, "one thread and all threads bake the same entries");
    let cold = run(&tiny_params(), &start);
    assert!(run(&tiny_params(), &scrambled) != cold, "control: a cold start reads them");
    assert!(warm.describe().ends_with(" warm_start=1") && !tiny_params().describe().contains("warm"));
    // Mean distance of column 3's ranks 0 and 1 from column 2's, lattice units.
    let apart = |t: &[DVec2]| {
        let rows = t.len() / per_row;
        let sum: f64 = (0..rows)
            .flat_map(|row| (0..2).map(move |i| (row, i)))
            .map(|(row, i)| {
                (t[row * per_row + super::table::entry(3, i)] - t[row * per_row + super::table::entry(2, i)])
                    .length()
            })
            .sum();
        sum / (2 * rows) as f64
    };
    let (near, far) = (apart(&from_start), apart(&cold));
    assert!(near < 0.7 * far, "warm {near} against cold {far}");

    // Column 2 at the edge of its stored range, beyond column 3's (finer steps): the warm
    // start keeps column 3 within its own, also in the rows its window does not show
    // (position key). Control: column 2's entries as column 3's are refused.
    let design = KeyDesign::Position;
    let mut edge = initial_offsets(lib(), design);
    let reach = super::bake::MAX_MOVE_STEPS * super::table::quantum(lib(), 2);
    for chunk in edge.chunks_mut(per_row) {
        for i in 0..2 {
            chunk[super::table::entry(2, i)] = DVec2::new(reach, -reach);
        }
    }
    let warmed =
        bake_columns(lib(), design, &objective, &warm, &[3], edge.clone(), &AtomicBool::new(false), |_| {})
            .unwrap();
    assert!(OffsetLut::from_offsets(lib(), design, &warmed, tiny_meta()).is_ok());
    for chunk in edge.chunks_mut(per_row) {
        for i in 0..2 {
            chunk[super::table::entry(3, i)] = chunk[super::table::entry(2, i)];
        }
    }
    assert!(matches!(
        OffsetLut::from_offsets(lib(), design, &edge, tiny_meta()),
        Err(TableError::OutOfRange { .. })
    ));
}

/// A GBN-started column bakes the same for one thread and all, differs from the bake from
/// the centroids (control: that bake is the same as a second run of it), is recorded in the
/// metadata, and is refused with the warm start, which also chooses the start. What the start
/// itself holds is `noise_start`'s test.
#[test]
fn gbn_started_columns_bake_deterministically_and_are_recorded() {
    let start = initial_offsets(lib(), KeyDesign::Shape);
    let run = |params: &BakeParams| bake_shape(params, &[20], start.clone());
    let gbn = BakeParams { gbn_start: true, ..tiny_params() };
    let baked = run(&gbn).unwrap();
    let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap().install(|| run(&gbn).unwrap());
    assert!(one == baked, "one thread and all threads bake the same entries");
    let cold = run(&tiny_params()).unwrap();
    assert!(cold == run(&tiny_params()).unwrap(), "control: the centroid start repeats");
    assert!(baked != cold, "the GBN start changes the bake");
    assert!(gbn.describe().ends_with(" gbn_start=1") && !tiny_params().describe().contains("gbn_start"));
    let both = BakeParams { warm_start: true, ..gbn };
    assert!(matches!(run(&both), Err(BakeError::Parameter { name: "gbn_start", .. })));
}

/// The reference of a relative lattice target: a spectrum target's own curve, and for GBN
/// the optimizer's blue-noise curve (its peak near √n, almost no power below half of it).
/// Control: a measured pair correlation has none.
#[test]
fn relative_lattice_targets_follow_the_reference_spectrum() {
    let step = Objective::for_target(&crate::optimize::Target::step(0.4).unwrap());
    let (f, p) = reference_spectrum(&step).unwrap();
    assert!(f.iter().zip(&p).all(|(&f, &p)| p == if f < 0.4 { 0.0 } else { 1.0 }));
    assert!(*f.last().unwrap() >= 3.0);
    let (f, p) = reference_spectrum(&Objective::for_target(&crate::optimize::Target::Gbn)).unwrap();
    let (at, peak) =
        f.iter().zip(&p).fold((0.0, 0.0), |best, (&f, &p)| if p > best.1 { (f, p) } else { best });
    assert!((0.95..=1.15).contains(&at) && peak > 3.0, "GBN reference peak {peak} at {at}");
    let low: Vec<f64> = f.iter().zip(&p).filter(|(f, _)| **f < 0.5).map(|(_, p)| *p).collect();
    assert!(low.iter().sum::<f64>() / (low.len() as f64) < 0.01, "{low:?}");
    assert!(*f.last().unwrap() >= 2.9);
    let pairs =
        Objective::MatchPairs { s: vec![0.0, 1.0, 4.0], g: vec![0.0, 1.0, 1.0], cutoff: 4.0, step: 0.3 };
    assert!(reference_spectrum(&pairs).is_none());
    let relative = BakeParams { lattice_generations: 2, lattice_relative: true, ..tiny_params() };
    assert!(matches!(
        check_params(&relative, &pairs),
        Err(BakeError::Parameter { name: "lattice_relative", .. })
    ));
    assert!(check_params(&BakeParams { lattice_relative: false, ..relative }, &pairs).is_ok());
    assert!(check_params(&relative, &step).is_ok());
}

/// A re-bake of some columns over another table gives those columns as the whole bake does
/// and keeps the rest of the base (control: the base differs from the whole bake there).
#[test]
fn a_rebake_replaces_its_columns_and_keeps_the_others() {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    let other = BakeParams { seed: 6, ..tiny_params() };
    let base =
        bake(lib(), KeyDesign::Shape, &objective, &other, tiny_meta(), &AtomicBool::new(false), |_| {})
            .unwrap();
    let columns = [1, 2, 20];
    let cancel = AtomicBool::new(false);
    let rebaked =
        rebake(lib(), &base, &columns, &objective, &tiny_params(), tiny_meta(), &cancel, |_| {}).unwrap();
    let whole = tiny_table();
    let per_row = super::table::entries_per_row(37);
    let (b, r, w) = (base.offsets(), rebaked.offsets(), whole.offsets());
    for row in 0..base.rows() {
        for c in 1..37 {
            let e = |i| row * per_row + super::table::entry(c, i);
            let expected = if columns.contains(&c) { &w } else { &b };
            assert!((0..c).all(|i| r[e(i)] == expected[e(i)]), "row {row} column {c}");
        }
    }
    assert_ne!(b, w, "the base is another table");
    // Columns out of range or repeated are refused.
    for bad in [&[0][..], &[37], &[3, 3]] {
        let err = rebake(lib(), &base, bad, &objective, &tiny_params(), tiny_meta(), &cancel, |_| {});
        assert!(matches!(err, Err(BakeError::Parameter { name: "column", .. })), "{bad:?}");
    }
}

#[test]
fn offsets_round_trip_within_the_quantum_and_out_of_range_is_refused() {
    let lut = tiny_table();
    let offsets = lut.offsets();
    let again = OffsetLut::from_offsets(lib(), KeyDesign::Shape, &offsets, LutMeta::default()).unwrap();
    assert_eq!(again.fixed(), lut.fixed());
    let mut far = offsets.clone();
    far[table::entry(5, 2)] = DVec2::new(40.0, 0.0);
    assert!(matches!(
        OffsetLut::from_offsets(lib(), KeyDesign::Shape, &far, LutMeta::default()),
        Err(TableError::OutOfRange { .. })
    ));
    let mut nan = offsets;
    nan[0] = DVec2::new(f64::NAN, 0.0);
    assert!(OffsetLut::from_offsets(lib(), KeyDesign::Shape, &nan, LutMeta::default()).is_err());
}

/// Column λ of a row is where each child's own column-1 sample sits (R_λ at level k is R_1
/// at level k + 1), and a table without optimization reproduces the centroid table exactly.
#[test]
fn the_initial_table_is_the_centroid_table() {
    let lut = OffsetLut::from_offsets(
        lib(),
        KeyDesign::Position,
        &initial_offsets(lib(), KeyDesign::Position),
        LutMeta::default(),
    )
    .unwrap();
    let centroid = CentroidOffsets::new(lib());
    let lambda = lib().subdivision().lambda();
    for parent in KeyDesign::Position.parents(lib()).into_iter().step_by(97) {
        for column in [1, 2, 17, lambda - 1, lambda] {
            for rank in 0..column {
                let (a, b) = (lut.offset(parent, column, rank), centroid.offset(parent, column, rank));
                assert!((a - b).length() < 1e-12, "{parent:?} column {column} rank {rank}: {a} vs {b}");
            }
        }
    }
}

/// The bake is what makes the spectrum blue: column 9 sampled through the baked table has
/// almost no low-frequency power, through the unbaked table (control) it has the centroids'.
#[test]
fn baking_removes_low_frequency_power_and_zero_iterations_does_not() {
    let run = |iterations| {
        let params = BakeParams { iterations, ..BakeParams::quick(2) };
        let start = initial_offsets(lib(), KeyDesign::Shape);
        let t = bake_shape(&params, &[9], start).unwrap();
        let lut = OffsetLut::from_offsets(lib(), KeyDesign::Shape, &t, LutMeta::default()).unwrap();
        let sampler = Sampler::new(lib()).unwrap();
        quality(9, &uniform_windows(&sampler, &lut, 9, 1024, 3, 11).unwrap(), 2.0)
    };
    let baked = run(60);
    let control = run(0);
    println!("column 9: baked P_low {:.4}, control {:.4}", baked.p_low, control.p_low);
    assert!(baked.p_low < 0.04, "baked P_low {}", baked.p_low);
    assert!(control.p_low > 0.1, "control P_low {}", control.p_low);
}

#[test]
fn a_cancelled_bake_stops_with_an_error() {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    let cancel = AtomicBool::new(true);
    let r = bake(lib(), KeyDesign::Shape, &objective, &tiny_params(), LutMeta::default(), &cancel, |_| {});
    assert!(matches!(r, Err(BakeError::Cancelled)));
}

#[test]
fn bad_parameters_are_refused() {
    let objective = Objective::for_target(&crate::optimize::Target::Gbn);
    let no = AtomicBool::new(false);
    for params in [
        BakeParams { parents: 3, ..tiny_params() },
        BakeParams { margin: f64::NAN, ..tiny_params() },
        BakeParams { lattice_generations: 4, ..tiny_params() },
        BakeParams { lattice_generations: 2, lattice_target: 0.0, ..tiny_params() },
        BakeParams { lattice_generations: 2, lattice_target: f64::NAN, ..tiny_params() },
        BakeParams { lattice_generations: 2, lattice_step: 0.0, ..tiny_params() },
        BakeParams { lattice_generations: 2, lattice_step: 1.5, ..tiny_params() },
        BakeParams { lattice_generations: 2, lattice_step: f64::NAN, ..tiny_params() },
        BakeParams { between: 8, ..tiny_params() },
        BakeParams { between: 1, between_weight: f64::NAN, ..tiny_params() },
        BakeParams { between: 1, between_weight: 0.0, ..tiny_params() },
    ] {
        let r = bake(lib(), KeyDesign::Shape, &objective, &params, LutMeta::default(), &no, |_| {});
        assert!(matches!(r, Err(BakeError::Parameter { .. })), "{params:?}");
    }
    let sigma = KernelWidth::constant(0.7).unwrap();
    let bad = Objective::Gbn { sigma, step: 0.0, final_step_ratio: 0.5 };
    assert!(matches!(
        bake(lib(), KeyDesign::Shape, &bad, &tiny_params(), LutMeta::default(), &no, |_| {}),
        Err(BakeError::Parameter { name: "step", .. })
    ));
}

#[test]
fn key_rows_are_dense_and_parents_represent_them() {
    let lambda = lib().subdivision().lambda() as usize;
    for design in KeyDesign::ALL {
        let parents = design.parents(lib());
        assert_eq!(parents.len(), design.rows(lib().rules().len(), lambda));
        for (row, p) in parents.iter().enumerate() {
            assert_eq!(design.row(*p, lambda), row);
        }
        assert_eq!(KeyDesign::parse(design.name()), Some(design));
        assert_eq!(KeyDesign::from_tag(design.tag()), Some(design));
    }
    let _: ParentKey = KeyDesign::Shape.parents(lib())[0];
}

#[test]
fn shape_rank_rows_merge_grandparents_that_position_keeps_apart() {
    let lambda = lib().subdivision().lambda() as usize;
    let mut by_pair = std::collections::HashMap::new();
    let (mut merged, mut pairs) = (0, std::collections::HashSet::new());
    for g in lib().rules() {
        for (j, c) in g.children().iter().enumerate() {
            let key = ParentKey { shape: c.shape, rank: j as u32, parent_shape: g.shape() };
            pairs.insert(KeyDesign::ShapeRank.row(key, lambda));
            if let Some(other) = by_pair.insert((c.shape, j), key) {
                // Same parent shape and rank, other grandparent: one shape-rank row, two
                // position rows.
                assert_eq!(KeyDesign::ShapeRank.row(other, lambda), KeyDesign::ShapeRank.row(key, lambda));
                assert_ne!(KeyDesign::Position.row(other, lambda), KeyDesign::Position.row(key, lambda));
                merged += 1;
            }
        }
    }
    // Measured for the default tiling: 8 156 of the 15 059 (shape, rank) pairs occur.
    assert!(merged > 1000, "{merged}");
    assert!(pairs.len() < KeyDesign::ShapeRank.rows(lib().rules().len(), lambda), "{}", pairs.len());
    // Control: the shape key merges even more (every rank of a shape).
    let shapes: std::collections::HashSet<_> =
        by_pair.values().map(|k| KeyDesign::Shape.row(*k, lambda)).collect();
    assert!(shapes.len() < pairs.len());
}

#[test]
fn batched_offsets_equal_the_interpolated_ones_bit_for_bit() {
    use crate::sampling::interpolated_offset;
    let lambda = lib().subdivision().lambda() as usize;
    let lut = shipped::load("step", lib()).unwrap();
    let none = CentroidOffsets::new(lib());
    let parents: Vec<ParentKey> = KeyDesign::Position.parents(lib()).into_iter().step_by(331).collect();
    let mut out = vec![DVec2::ZERO; lambda];
    let bits = |v: DVec2| (v.x.to_bits(), v.y.to_bits());
    let mut differs = 0;
    for (i, &parent) in parents.iter().enumerate() {
        // Children each at its own column: runs of one floor, then jumps (offsets_each); every
        // other parent's children at whole columns (as per-parent passages put them).
        let children: Vec<(u32, f64)> = (0..lambda as u32)
            .map(|j| {
                let c = (1.0 + ((j as usize * 7 + i) % 23) as f64 * 0.37 + j as f64 * 0.5).min(lambda as f64);
                (j, if i % 2 == 1 { c.ceil() } else { c })
            })
            .filter(|&(j, c)| f64::from(j) < c.ceil())
            .collect();
        for table in [lut as &dyn OffsetTable, &none] {
            table.offsets_each(parent, &children, &mut out[..children.len()]);
            for (&(j, column), o) in children.iter().zip(&out) {
                assert_eq!(bits(*o), bits(interpolated_offset(table, parent, column, j)), "{column} {j}");
            }
        }
    }
    for parent in parents {
        for step in 0..=4 * (lambda - 1) {
            let column = 1.0 + step as f64 / 4.0;
            for n in [1, lambda / 2, lambda] {
                lut.offsets_at(parent, column, &mut out[..n]);
                for (j, o) in out[..n].iter().enumerate() {
                    assert_eq!(
                        bits(*o),
                        bits(interpolated_offset(lut, parent, column, j as u32)),
                        "{column} {j}"
                    );
                    differs += usize::from(*o != interpolated_offset(&none, parent, column, j as u32));
                }
                none.offsets_at(parent, column, &mut out[..n]);
                for (j, o) in out[..n].iter().enumerate() {
                    assert_eq!(bits(*o), bits(interpolated_offset(&none, parent, column, j as u32)));
                }
            }
        }
    }
    // Control: the table's offsets are not the centroid table's.
    assert!(differs > 1000, "{differs}");
}

/// For every key design, `fixed()` gives back the entries a table was built from, and each
/// row, column and rank reads its own entry through the column runs (distinct values
/// everywhere, so a misplaced entry would show).
#[test]
fn every_entry_is_read_at_its_row_column_and_rank() {
    let lambda = lib().subdivision().lambda() as usize;
    let per_row = table::entries_per_row(lambda);
    for design in KeyDesign::ALL {
        let rows = design.rows(lib().rules().len(), lambda);
        let data: Vec<[i8; 2]> = (0..rows * per_row)
            .map(|i| [((i % 251) as i32 - 125) as i8, (((i / 251) % 239) as i32 - 119) as i8])
            .collect();
        let lut = OffsetLut::from_fixed(lib(), design, data.clone(), tiny_meta()).unwrap();
        assert_eq!(lut.fixed(), data, "{design:?}");
        let starts = table::column1_starts(lib(), design);
        for row in (0..rows).step_by(97) {
            for column in 1..lambda {
                let q = table::quantum(lib(), column);
                for rank in 0..column {
                    let v = data[row * per_row + table::entry(column, rank)];
                    let mut want = DVec2::new(f64::from(v[0]), f64::from(v[1])) * q;
                    if column == 1 {
                        want += starts[row];
                    }
                    assert_eq!(lut.row_offset(row, column, rank), want, "{design:?} {row} {column} {rank}");
                }
            }
        }
        // Control: another row's entries are not this row's.
        assert_ne!(lut.row_offset(1, 5, 2), lut.row_offset(0, 5, 2));
    }
}

/// Each column stores one segment per distinct row content, in order of first use, so rows
/// with their own content have their column's segments side by side (siblings at one column
/// read adjacent bytes), and rows that repeat an earlier row's content share its segment
/// (control: the repeated rows read the same bytes, not the next ones).
#[test]
fn consecutive_rows_read_adjacent_segments_of_a_column() {
    let lambda = lib().subdivision().lambda() as usize;
    let per_row = table::entries_per_row(lambda);
    for design in KeyDesign::ALL {
        let rows = design.rows(lib().rules().len(), lambda);
        // Rows 0 … rows − 2 distinct (entry values from the row), the last a copy of row 0.
        let mut data: Vec<[i8; 2]> = (0..rows * per_row)
            .map(|i| [(((i / per_row) % 240) as i32 - 120) as i8, ((i / per_row) / 240) as i8])
            .collect();
        data.copy_within(0..per_row, (rows - 1) * per_row);
        let lut = OffsetLut::from_fixed(lib(), design, data.clone(), tiny_meta()).unwrap();
        assert_eq!(lut.fixed(), data, "{design:?}");
        let address = |row: usize, column: usize| lut.columns().segment(column - 1, row).as_ptr() as usize;
        for column in 1..lambda {
            for row in 0..rows - 2 {
                assert_eq!(
                    address(row + 1, column),
                    address(row, column) + 2 * column,
                    "{design:?} row {row}"
                );
            }
            assert_eq!(address(rows - 1, column), address(0, column), "{design:?}: the repeated row");
            assert_eq!(lut.columns().distinct(column - 1), rows - 1, "{design:?}");
        }
    }
}

/// `max_offset` (the sampler's culling margin) is the largest length of any offset the table
/// gives, column λ and the path sets included, bit for bit as reading every entry finds it; control: the shipped
/// table's is not the tiny bake's (the check sees the values).
#[test]
fn the_largest_offset_is_the_largest_entry() {
    let lambda = lib().subdivision().lambda() as usize;
    let shipped = crate::lut::shipped::load("blue", lib()).unwrap();
    for lut in [tiny_table(), &repeating_table(), shipped] {
        let mut max: f64 = 0.0;
        for row in 0..lut.rows() {
            for column in 1..=lambda {
                for rank in 0..column {
                    max = max.max(lut.row_offset(row, column, rank).length());
                }
            }
            // The path sets' entries too (the paths between them and the columns stay within).
            lut.each_path_entry(row, |o| max = max.max(o.length()));
        }
        assert_eq!(lut.max_offset(), max, "{}", lut.name());
    }
    assert_ne!(shipped.max_offset(), tiny_table().max_offset());
}

/// A table whose rows repeat: row r holds the content of row r mod 5 (position key, 15 059
/// rows, 5 distinct), each distinct row's entries distinct from the others'.
fn repeating_table() -> OffsetLut {
    let lambda = lib().subdivision().lambda() as usize;
    let per_row = table::entries_per_row(lambda);
    let rows = KeyDesign::Position.rows(lib().rules().len(), lambda);
    let data: Vec<[i8; 2]> = (0..rows * per_row)
        .map(|i| {
            let (row, e) = (i / per_row % 5, i % per_row);
            [((e % 200) as i32 - 100) as i8, (row as i32 * 20 - 50 + (e / 200) as i32) as i8]
        })
        .collect();
    OffsetLut::from_fixed(lib(), KeyDesign::Position, data, tiny_meta()).unwrap()
}

/// The end of the metadata (the body's start) of a table file.
fn body_start(bytes: &[u8]) -> usize {
    60 + u32::from_le_bytes(bytes[56..60].try_into().unwrap()) as usize
}

/// One column's section of a version-3 file: where its count is, the count, the index width.
#[derive(Clone, Copy, Debug)]
struct Section {
    at: usize,
    distinct: usize,
    width: usize,
}

impl Section {
    /// Where row `row`'s index entry is.
    fn index_at(&self, row: usize) -> usize {
        self.at + 4 + self.width * row
    }
}

/// The sections of a version-3 file of `lut`, columns 1 … λ − 1 (walked by hand, not by the
/// decoder under test).
fn sections(bytes: &[u8], lut: &OffsetLut) -> Vec<Section> {
    let mut at = body_start(bytes);
    (1..lut.lambda())
        .map(|column| {
            let distinct = u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
            let width = if distinct <= 1 << 16 { 2 } else { 4 };
            let section = Section { at, distinct, width };
            at += 4 + width * lut.rows() + 2 * column * distinct;
            section
        })
        .collect()
}

/// Rewrites the trailing CRC-32 so that only the structural checks can refuse `bytes`.
pub(crate) fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 4;
    let crc = crc32fast::hash(&bytes[..n]);
    bytes[n..].copy_from_slice(&crc.to_le_bytes());
}

#[test]
fn repeated_segments_are_stored_once_per_column_and_read_back_whole() {
    let lut = repeating_table();
    let bytes = encode(lib(), &lut);
    let per_column = sections(&bytes, &lut);
    assert!(per_column.iter().all(|s| s.distinct == 5 && s.width == 2), "{per_column:?}");
    let columns = lut.lambda() - 1;
    let expected =
        body_start(&bytes) + (4 + 2 * lut.rows()) * columns + 5 * 2 * lut.fixed().len() / lut.rows() + 4;
    assert_eq!(bytes.len(), expected, "five distinct segments per column stored");
    let back = decode(lib(), &bytes).unwrap();
    assert_eq!(back, lut);
    assert_eq!(encode(lib(), &back), bytes, "canonical");
    // Rows that differ in one column only share every other column's segment.
    let per_row = table::entries_per_row(lut.lambda());
    let mut one_column = vec![[3i8, -4]; lut.fixed().len()];
    for (r, row) in one_column.chunks_exact_mut(per_row).enumerate() {
        row[table::entry(7, 2)] = [(r % 100) as i8, 1];
    }
    let one = OffsetLut::from_fixed(lib(), KeyDesign::Position, one_column, tiny_meta()).unwrap();
    let bytes = encode(lib(), &one);
    let counts: Vec<usize> = sections(&bytes, &one).iter().map(|s| s.distinct).collect();
    assert_eq!(counts[6], 100);
    assert!(counts.iter().enumerate().all(|(i, &c)| c == if i == 6 { 100 } else { 1 }), "{counts:?}");
    assert_eq!(decode(lib(), &bytes).unwrap(), one);
    // Control: a table without repeats stores every row's segment in every column.
    let rows = KeyDesign::Shape.rows(lib().rules().len(), lut.lambda());
    let data: Vec<[i8; 2]> = (0..rows * per_row)
        .map(|i| [((i % 251) as i32 - 125) as i8, (((i / 251) % 239) as i32 - 119) as i8])
        .collect();
    let unique = OffsetLut::from_fixed(lib(), KeyDesign::Shape, data, tiny_meta()).unwrap();
    let whole = encode(lib(), &unique);
    assert!(sections(&whole, &unique).iter().all(|s| s.distinct == rows));
    assert_eq!(whole.len(), body_start(&whole) + (4 + 2 * rows) * columns + 2 * rows * per_row + 4);
    assert_eq!(decode(lib(), &whole).unwrap(), unique);
}

#[test]
fn a_damaged_segment_index_is_refused_even_with_a_valid_checksum() {
    let lut = repeating_table();
    let bytes = encode(lib(), &lut);
    // Column 3's section (columns count from 1).
    let s = sections(&bytes, &lut)[2];
    let segments_at = s.index_at(lut.rows());
    let refuse = |bytes: &[u8], what: &str| {
        let err = decode(lib(), bytes).unwrap_err();
        assert!(matches!(err, LutFileError::Field { .. } | LutFileError::Length { .. }), "{what}: {err}");
        assert!(err.to_string().contains("invalid") || err.to_string().contains("bytes"), "{what}: {err}");
    };
    let set_index = |row: usize, value: u16| {
        let mut damaged = bytes.clone();
        damaged[s.index_at(row)..s.index_at(row) + 2].copy_from_slice(&value.to_le_bytes());
        reseal(&mut damaged);
        damaged
    };
    refuse(&set_index(7, 9), "index out of range");
    // Distinct segments not numbered in order of first use (row 1 reads content 2 before 1).
    refuse(&set_index(1, 2), "out of order");
    // Two distinct segments alike: content 1 overwritten by content 0.
    let segment = 2 * 3;
    let mut alike = bytes.clone();
    alike.copy_within(segments_at..segments_at + segment, segments_at + segment);
    reseal(&mut alike);
    refuse(&alike, "repeated distinct segment");
    // The embedded tables' decoding leaves the canonical form to the tests: it takes the
    // repeated segment and the index out of first-use order (sound tables: every lookup in
    // bounds) but not the index out of range.
    let embedded = |bytes: Vec<u8>| crate::lut::file::decode_embedded(lib(), Vec::leak(bytes));
    assert!(embedded(alike).is_ok());
    assert!(embedded(set_index(1, 2)).is_ok());
    assert!(embedded(set_index(7, 9)).is_err());
    // More distinct segments than rows, none, and one too many (the sections shift).
    for count in [0u32, lut.rows() as u32 + 1, 6] {
        let mut bad = bytes.clone();
        bad[s.at..s.at + 4].copy_from_slice(&count.to_le_bytes());
        reseal(&mut bad);
        refuse(&bad, "distinct count");
    }
    // Without resealing, the checksum catches the damage first.
    let mut unsealed = bytes.clone();
    unsealed[s.index_at(7)] ^= 1;
    assert!(matches!(decode(lib(), &unsealed), Err(LutFileError::Checksum { .. })));
    // Control: the undamaged file and a consistent rewrite of an index decode.
    assert!(decode(lib(), &bytes).is_ok());
    assert!(decode(lib(), &set_index(7, (7 % 5) as u16)).is_ok());
}

/// Format version 1 (every row stored, no index) is still read, to the same table.
#[test]
fn version_1_files_are_still_read() {
    let lut = tiny_table();
    let v3 = encode(lib(), lut);
    let mut v1 = v3[..body_start(&v3)].to_vec();
    v1[8..12].copy_from_slice(&1u32.to_le_bytes());
    v1.extend(lut.fixed().iter().flat_map(|v| [v[0] as u8, v[1] as u8]));
    v1.extend_from_slice(&[0; 4]);
    reseal(&mut v1);
    assert_eq!(&decode(lib(), &v1).unwrap(), lut);
    // Control: the same bytes claiming version 3 lack the sections.
    let mut claims_v3 = v1.clone();
    claims_v3[8..12].copy_from_slice(&3u32.to_le_bytes());
    reseal(&mut claims_v3);
    assert!(decode(lib(), &claims_v3).is_err());
}

/// Format version 2 (each distinct whole row once, a u32 row index) is still read, to the
/// same table, and its row index is checked.
#[test]
fn version_2_files_are_still_read() {
    let lut = repeating_table();
    let per_row = table::entries_per_row(lut.lambda());
    let v3 = encode(lib(), &lut);
    let mut v2 = v3[..body_start(&v3)].to_vec();
    v2[8..12].copy_from_slice(&2u32.to_le_bytes());
    // Rows r and r mod 5 are alike: 5 distinct rows, numbered in order of first use.
    v2.extend_from_slice(&5u32.to_le_bytes());
    let index_at = v2.len();
    (0..lut.rows()).for_each(|r| v2.extend_from_slice(&((r % 5) as u32).to_le_bytes()));
    v2.extend(lut.fixed()[..5 * per_row].iter().flat_map(|v| [v[0] as u8, v[1] as u8]));
    v2.extend_from_slice(&[0; 4]);
    reseal(&mut v2);
    assert_eq!(decode(lib(), &v2).unwrap(), lut);
    // Control: an index past the distinct rows is refused.
    let mut past = v2.clone();
    past[index_at + 4 * 7..index_at + 4 * 8].copy_from_slice(&9u32.to_le_bytes());
    reseal(&mut past);
    assert!(matches!(decode(lib(), &past), Err(LutFileError::Field { field: "row index", .. })));
}

/// The rows' shares of the whole tiling match their parents' counts in a large window, within
/// the multinomial noise of that many parents; control: uniform shares are far off. And the
/// finer key's shares, summed over the rows of one parent shape, are the coarse key's (the
/// grandparents' shapes are as frequent as the parents').
#[test]
fn row_frequencies_match_the_rows_of_a_large_window() {
    let shares = KeyDesign::Shape.row_frequencies(lib());
    assert!((shares.iter().sum::<f64>() - 1.0).abs() < 1e-9);
    let window =
        super::window::Window::build(lib(), KeyDesign::Shape, 40_000, DVec2::splat(0.5), 7, 0.0).unwrap();
    let mut counts = vec![0.0; shares.len()];
    for p in 0..window.len() {
        counts[window.row(p)] += 1.0;
    }
    let n = window.len() as f64;
    let l1 = |f: &[f64]| counts.iter().zip(f).map(|(c, f)| (c / n - f).abs()).sum::<f64>();
    // E|c/n − f| ≈ √(2f(1 − f)/(πn)) per row for independent draws.
    let noise: f64 = shares.iter().map(|f| (2.0 * f * (1.0 - f) / (std::f64::consts::PI * n)).sqrt()).sum();
    let uniform = vec![1.0 / shares.len() as f64; shares.len()];
    let (fit, off) = (l1(&shares), l1(&uniform));
    assert!(fit < 1.5 * noise, "L1 {fit} against noise {noise}");
    assert!(off > 2.0 * fit, "uniform {off} against {fit}");
    let fine = KeyDesign::Position.row_frequencies(lib());
    let mut summed = vec![0.0; shares.len()];
    for (key, f) in KeyDesign::Position.parents(lib()).iter().zip(&fine) {
        summed[key.shape.index()] += f;
    }
    let gap = summed.iter().zip(&shares).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
    assert!(gap < 1e-9, "position shares summed per parent shape differ by {gap}");
}

/// The window (2 000 parents, position key), its row count and distinct made-up entries of
/// columns `column` − 1 and `column` (rows × (column − 1) and rows × column) that the
/// fractional-children tests read.
fn fractional_fixture(column: usize) -> (super::window::Window, usize, Vec<DVec2>, Vec<DVec2>) {
    let window =
        super::window::Window::build(lib(), KeyDesign::Position, 2_000, DVec2::splat(0.5), 3, 0.0).unwrap();
    let rows = (0..window.len()).map(|p| window.row(p)).max().unwrap() + 1;
    let value = |k: usize| DVec2::new((k as f64 * 0.618).fract() - 0.5, (k as f64 * 0.414).fract() - 0.5);
    let lower: Vec<DVec2> = (0..rows * (column - 1)).map(value).collect();
    let own: Vec<DVec2> = (0..rows * column).map(|k| value(k + 7_919)).collect();
    (window, rows, lower, own)
}

/// The fractional rank ranges `BakeParams::between` optimizes are the sampler's, continuous
/// at both ends: just above c − 1 every parent emits ranks 0 … c − 2 at the column below's
/// offsets, just below c all c ranks at this column's; halfway, ranks under c − 1 sit at the
/// mean (their entry here weighing ½) and rank c − 1 comes from the parents whose dither is
/// below ½, about half of them. Control: the two columns swapped give other offsets at the
/// low end.
#[test]
fn fractional_children_glide_from_the_column_below_to_the_column() {
    use super::bake::fractional_children;
    let (column, below) = (5, 4);
    let (window, rows, lower, own) = fractional_fixture(column);
    let children = |p: usize, rho: f64, columns: (&[DVec2], &[DVec2])| {
        let mut out = Vec::new();
        fractional_children(&window, p, column, (rho, Transition::Blend), columns, |i, o, w| {
            out.push((i, o, w))
        });
        out
    };
    let mut last_at_half = 0;
    let mut control_differs = false;
    for p in 0..window.len() {
        let row = window.row(p);
        let low = children(p, below as f64 + 1e-9, (&lower, &own));
        assert_eq!(low.iter().map(|c| c.0).collect::<Vec<_>>(), (0..below).collect::<Vec<_>>());
        for &(i, o, w) in &low {
            assert!((o - lower[row * below + i]).length() < 1e-8, "parent {p} rank {i}");
            assert!((w - 1e-9).abs() < 1e-12);
        }
        let high = children(p, column as f64 - 1e-9, (&lower, &own));
        assert_eq!(high.iter().map(|c| c.0).collect::<Vec<_>>(), (0..column).collect::<Vec<_>>());
        for &(i, o, _) in &high {
            assert!((o - own[row * column + i]).length() < 1e-8, "parent {p} rank {i}");
        }
        let half = children(p, below as f64 + 0.5, (&lower, &own));
        assert!(half.len() == below || half.len() == column);
        last_at_half += usize::from(half.len() == column);
        for &(i, o, w) in &half {
            let expected = if i < below {
                0.5 * (lower[row * below + i] + own[row * column + i])
            } else {
                own[row * column + i]
            };
            assert!((o - expected).length() < 1e-12 && w == if i < below { 0.5 } else { 1.0 });
        }
        // Control: this column's entries where the column below belongs.
        let swapped: Vec<DVec2> = (0..rows * below).map(|s| own[(s / below) * column + s % below]).collect();
        let wrong = children(p, below as f64 + 1e-9, (&swapped, &own));
        control_differs |= wrong.iter().any(|&(i, o, _)| (o - lower[row * below + i]).length() > 1e-3);
    }
    let share = last_at_half as f64 / window.len() as f64;
    assert!((0.4..0.6).contains(&share), "share of parents emitting the last rank halfway: {share}");
    assert!(control_differs);
}

/// With per-parent passages the fractional ranges a bake optimizes (`BakeParams::transition`)
/// put each parent wholly in one column away from its own passage: halfway between columns 4
/// and 5, the parents whose dither is well below ½ emit five children at column 5's offsets
/// (weight 1), those well above four at column 4's (weight 0). Control: blended, every parent
/// sits at the mean.
#[test]
fn per_parent_fractional_children_are_wholly_in_one_column() {
    use super::bake::fractional_children;
    let (column, below) = (5, 4);
    let (window, _, lower, own) = fractional_fixture(column);
    let rho = below as f64 + 0.5;
    let (mut upper, mut lower_parents, mut blended_mean) = (0, 0, 0);
    for p in 0..window.len() {
        let (row, u) = (window.row(p), crate::sampling::dither(window.rank(p), 37));
        let mut out = Vec::new();
        fractional_children(&window, p, column, (rho, Transition::PerParent), (&lower, &own), |i, o, w| {
            out.push((i, o, w))
        });
        if u < (0.5 - PER_PARENT_WIDTH) / (1.0 - PER_PARENT_WIDTH) {
            upper += 1;
            assert_eq!(out.len(), column, "parent {p} (u = {u})");
            assert!(out.iter().all(|&(i, o, w)| o == own[row * column + i] && w == 1.0), "parent {p}");
        } else if u > 0.5 / (1.0 - PER_PARENT_WIDTH) {
            lower_parents += 1;
            assert_eq!(out.len(), below, "parent {p} (u = {u})");
            assert!(out.iter().all(|&(i, o, w)| o == lower[row * below + i] && w == 0.0), "parent {p}");
        }
        let mut mixed = Vec::new();
        fractional_children(&window, p, column, (rho, Transition::Blend), (&lower, &own), |i, o, w| {
            mixed.push((i, o, w))
        });
        blended_mean += mixed
            .iter()
            .filter(|&&(i, o, _)| {
                i < below && (o - 0.5 * (lower[row * below + i] + own[row * column + i])).length() < 1e-12
            })
            .count();
    }
    assert!(upper > window.len() / 3 && lower_parents > window.len() / 3, "{upper} and {lower_parents}");
    assert_eq!(blended_mean, window.len() * below, "control: blended, every parent at the mean");
}

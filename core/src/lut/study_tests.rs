//! Measurements behind the key-design study (ignored: minutes to an hour in release).
//!
//! `cargo test --release -p trihex --lib measure_bake -- --ignored --nocapture` bakes the
//! chosen columns and prints, per column, P_low, the radial peak and the largest deviation
//! from the GBN optimizer's own radial curve (f/√N ≤ 2.5) of N ≈ 4096 windows through the
//! table, next to the centroid table. Environment: `DESIGN` (shape | position), `PARENTS`,
//! `SHAPE_PARENTS` (the shape stage of a position bake), `MIN_POINTS` (see
//! [`BakeParams::min_points`]; the shape stage of a position bake has none), `ITERS`, `COLUMNS` (e.g. `9,36`;
//! default 1,9,18,27,36), `ALL=1` (bake every column), `TARGET` (a bake target, `gbnpairs`:
//! PCF matching to the GBN optimizer's measured g, `gbncurve`: to its radial curve), `SIGMA` (a `--gbn-sigma` text),
//! `STEP`, `RATIO`, `CUTOFF`, `MIN_COUNT`, `REFINE` (iterations of `gbnpairs` after the bake),
//! `REFINE_STEP`, `GUARD` (peak check period, 0 = off), `LATTICE` (the lattice guard's generations), `REPS` (realizations), `CURVES=1` (print the radial curves).

use std::sync::atomic::AtomicBool;

use super::bake::{bake_columns, initial_offsets, refine_offsets};
use super::eval::{gbn_reference, max_radial_deviation, quality, uniform_windows};
use super::*;
use crate::sampling::{CentroidOffsets, Sampler};
use crate::spectrum::band_power;
use crate::tiling::shipped::{LibraryKey, library};

/// Every `CURVE_STEP`-th annulus (default 3) up to f/√N = 2.5 as `f:measured/reference`, on
/// one line.
fn print_curves(measured: &crate::spectrum::RadialSpectrum, reference: &crate::spectrum::RadialSpectrum) {
    let rows = measured.f_over_sqrt_n.iter().zip(&measured.power).zip(&reference.power);
    for ((f, a), b) in rows.take_while(|x| *x.0.0 <= 2.5).step_by(env("CURVE_STEP", 3usize).max(1)) {
        eprint!(" {f:.2}:{a:.2}/{b:.2}");
    }
    eprintln!();
}

/// The table of `LOAD=FILE.thl`, or the shipped `blue` without it.
fn table_from_env(lib: &'static crate::tiling::RuleLibrary) -> std::borrow::Cow<'static, OffsetLut> {
    match std::env::var("LOAD") {
        Ok(path) => std::borrow::Cow::Owned(read_lut(std::path::Path::new(&path), lib).unwrap()),
        Err(_) => std::borrow::Cow::Borrowed(super::shipped::load("blue", lib).unwrap()),
    }
}

fn env<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

#[test]
#[ignore]
fn measure_bake() {
    let lib = library(LibraryKey::default()).unwrap();
    let design = KeyDesign::parse(&std::env::var("DESIGN").unwrap_or("shape".into())).unwrap();
    let eval_columns: Vec<usize> = std::env::var("COLUMNS")
        .map(|c| c.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or(vec![1, 9, 18, 27, 36]);
    let columns: Vec<usize> = if env("ALL", 0) == 1 { (1..37).collect() } else { eval_columns.clone() };
    let params = BakeParams {
        parents: env("PARENTS", 4000),
        min_points: env("MIN_POINTS", 0),
        iterations: env("ITERS", 60),
        min_count: env("MIN_COUNT", 1),
        peak_check_every: env("GUARD", 10),
        lattice_generations: env("LATTICE", 0),
        ..BakeParams::full(1)
    };
    let reps = env("REPS", 4);
    let reference = quality(0, &gbn_reference(4096, reps, 100), 3.0);
    let gbn_curve = || {
        let r = &reference.radial;
        crate::optimize::Target::curve(crate::spectrum::RadialCurve {
            label: "gbn".into(),
            f_over_sqrt_n: r.f_over_sqrt_n.clone(),
            power: r.power.clone(),
            anisotropy_db: r.anisotropy_db.clone(),
        })
        .unwrap()
    };
    let gbn_pairs = |step: f64| {
        let sets = gbn_reference(4096, 10, 200);
        let refs: Vec<&[crate::DVec2]> = sets.iter().map(Vec::as_slice).collect();
        let cutoff = env("CUTOFF", 4.0);
        let reach = (cutoff + 1.0_f64).max(5.0);
        let pc = crate::spectrum::pair_correlation(&refs, reach / 64.0, (40.0 * reach) as usize).unwrap();
        Objective::MatchPairs { s: pc.r_times_sqrt_n(), g: pc.g.clone(), cutoff, step }
    };
    let objective = match std::env::var("TARGET") {
        Ok(t) if t == "gbnpairs" => gbn_pairs(env("STEP", 0.1)),
        Ok(t) if t == "gbncurve" => {
            Objective::Pcf { target: gbn_curve(), cutoff: env("CUTOFF", 4.0), step: env("STEP", 0.1) }
        }
        Ok(t) => Objective::for_target(&crate::optimize::Target::parse(&t).unwrap()),
        Err(_) => Objective::Gbn {
            sigma: KernelWidth::parse(&std::env::var("SIGMA").unwrap_or("0.7".into())).unwrap(),
            step: env("STEP", 0.6),
            final_step_ratio: env("RATIO", 0.4),
        },
    };
    let cancel = AtomicBool::new(false);
    let t = std::time::Instant::now();
    let shape_params = BakeParams {
        parents: env("SHAPE_PARENTS", params.parents),
        min_points: if design == KeyDesign::Shape { params.min_points } else { 0 },
        ..params
    };
    let loaded = std::env::var("LOAD").ok().map(|path| read_lut(std::path::Path::new(&path), lib).unwrap());
    let design = loaded.as_ref().map_or(design, OffsetLut::design);
    let mut table = if let Some(lut) = &loaded {
        lut.offsets()
    } else {
        let mut table = bake_columns(
            lib,
            KeyDesign::Shape,
            &objective,
            &shape_params,
            &columns,
            initial_offsets(lib, KeyDesign::Shape),
            &cancel,
            |_| {},
        )
        .unwrap();
        eprintln!("bake shape {shape_params:?}: {:.1} s", t.elapsed().as_secs_f64());
        if design != KeyDesign::Shape {
            let t = std::time::Instant::now();
            table = bake_columns(
                lib,
                design,
                &objective,
                &params,
                &columns,
                refine_offsets(lib, design, &table),
                &cancel,
                |_| {},
            )
            .unwrap();
            eprintln!("bake {design:?} {params:?}: {:.1} s", t.elapsed().as_secs_f64());
        }
        table
    };
    let refine: usize = env("REFINE", 0);
    if refine > 0 {
        let t = std::time::Instant::now();
        let pcf = gbn_pairs(env("REFINE_STEP", 0.05));
        let p = BakeParams { iterations: refine, ..params };
        table = bake_columns(lib, design, &pcf, &p, &columns, table, &cancel, |_| {}).unwrap();
        eprintln!(
            "refine with pcf to the gbn curve, {refine} iterations: {:.1} s",
            t.elapsed().as_secs_f64()
        );
    }
    let meta = loaded.as_ref().map_or_else(LutMeta::default, |l| l.meta().clone());
    let lut = OffsetLut::from_offsets(lib, design, &table, meta).unwrap();
    if let Ok(out) = std::env::var("OUT") {
        write_lut(std::path::Path::new(&out), lib, &lut).unwrap();
    }
    let sampler = Sampler::new(lib).unwrap();
    eprintln!("gbn: p_low {:.4} peak {:.2} at {:.2}", reference.p_low, reference.peak, reference.peak_at);
    for &column in &eval_columns {
        let column = column as u32;
        let none = quality(
            column,
            &uniform_windows(&sampler, &CentroidOffsets::new(lib), column, 4096, reps, 7).unwrap(),
            3.0,
        );
        let q = quality(column, &uniform_windows(&sampler, &lut, column, 4096, reps, 7).unwrap(), 3.0);
        eprintln!(
            "r={column:2} n={:.0}: none p_low {:.4} peak {:.2}@{:.2} dev {:.2} | lut p_low {:.4} peak {:.2}@{:.2} dev {:.2}",
            q.n,
            none.p_low,
            none.peak,
            none.peak_at,
            max_radial_deviation(&none.radial, &reference.radial, 2.5),
            q.p_low,
            q.peak,
            q.peak_at,
            max_radial_deviation(&q.radial, &reference.radial, 2.5)
        );
        if env("CURVES", 0) == 1 {
            print_curves(&q.radial, &reference.radial);
        }
        if let Some(nu0) = std::env::var("TARGET")
            .ok()
            .and_then(|t| t.strip_prefix("step:").and_then(|v| v.parse::<f64>().ok()))
        {
            eprintln!(
                "      step: below 0.9ν0 {:.4}, above 1.3ν0 {:.3}",
                band_power(&q.radial, 0.0, 0.9 * nu0),
                band_power(&q.radial, 1.3 * nu0, 3.0)
            );
        }
    }
}

/// `cargo test --release -p trihex --lib measure_table -- --ignored --nocapture` with
/// `LOAD=FILE.thl` (default: the shipped `blue`): per column of `COLUMNS` (default 1, 9, 18,
/// 27, 36), P_low, the radial peak and the largest deviation from the GBN optimizer's radial
/// curve (f/√N ≤ 2.5) of `REPS` (default 10) windows of N ≈ 4096 from root seeds
/// `WINDOW_SEED` (default 1000, as `tests/tests/e2e/lut_targets.rs`) on; for a step table also
/// its mean power below 0.9·ν0 and above 1.3·ν0. `CURVES=1` also prints the radial curves.
#[test]
#[ignore]
fn measure_table() {
    let lib = library(LibraryKey::default()).unwrap();
    let table = table_from_env(lib);
    let lut: &OffsetLut = &table;
    let columns: Vec<u32> = std::env::var("COLUMNS")
        .map(|c| c.split(',').map(|v| v.parse().unwrap()).collect())
        .unwrap_or(vec![1, 9, 18, 27, 36]);
    let (reps, seed) = (env("REPS", 10), env("WINDOW_SEED", 1000));
    let reference = quality(0, &gbn_reference(4096, 2 * reps, 100), 3.0);
    let nu0 = lut.meta().target.strip_prefix("step:").and_then(|v| v.parse::<f64>().ok());
    let sampler = Sampler::new(lib).unwrap();
    eprintln!("{}: {} / {}", lut.meta().target, lut.meta().optimizer, lut.meta().params);
    for column in columns {
        let q = quality(column, &uniform_windows(&sampler, lut, column, 4096, reps, seed).unwrap(), 3.0);
        let dev = max_radial_deviation(&q.radial, &reference.radial, 2.5);
        eprint!("r={column:2}: p_low {:.4} peak {:.2}@{:.3} dev {dev:.2}", q.p_low, q.peak, q.peak_at);
        if env("CURVES", 0) == 1 {
            print_curves(&q.radial, &reference.radial);
        }
        if let Some(nu0) = nu0 {
            eprint!(
                " | below 0.9ν0 {:.4} above 1.3ν0 {:.3}",
                band_power(&q.radial, 0.0, 0.9 * nu0),
                band_power(&q.radial, 1.3 * nu0, 3.0)
            );
        }
        eprintln!();
    }
}

/// `cargo test --release -p trihex --lib rewrite_table -- --ignored --nocapture` with
/// `LOAD=IN.thl OUT=OUT.thl`: the table of `IN` (any format version this build reads) written
/// in this build's format, every offset unchanged (checked by decoding the result).
#[test]
#[ignore]
fn rewrite_table() {
    let lib = library(LibraryKey::default()).unwrap();
    let (from, to) = (std::env::var("LOAD").unwrap(), std::env::var("OUT").unwrap());
    let lut = read_lut(std::path::Path::new(&from), lib).unwrap();
    write_lut(std::path::Path::new(&to), lib, &lut).unwrap();
    assert_eq!(read_lut(std::path::Path::new(&to), lib).unwrap(), lut);
    let len = |p: &str| std::fs::metadata(p).unwrap().len();
    eprintln!("{from} ({} bytes) -> {to} ({} bytes)", len(&from), len(&to));
}

/// `cargo test --release -p trihex --lib measure_in_sample -- --ignored --nocapture` with
/// `LOAD=FILE.thl` (default: the shipped `blue`): column `COLUMN` (default 36) in windows of
/// about 4096 points tiled over the interior of its bake window (`PARENTS`, default 20 000,
/// root seed `SEED`, default 1: the points the bake saw) against as many of the measurement's
/// windows (root seeds 1000 on: points it did not see), with the radial curves. The shipped
/// `blue` at r = 36 before the GBN start: peak 4.56 and deviation 0.85 in its bake window,
/// 3.99 and 0.35 outside it (144 windows each), the fine key's rows being seen once or twice
/// per window.
#[test]
#[ignore]
fn measure_in_sample() {
    use crate::DVec2;
    use crate::density::Procedural;
    use crate::sampling::{Amount, Request, Threshold};
    use crate::tiling::traverse::{Rect, tiles_per_unit_square};
    let lib = library(LibraryKey::default()).unwrap();
    let table = table_from_env(lib);
    let lut: &OffsetLut = &table;
    let column: u32 = env("COLUMN", 36);
    let parents: f64 = env("PARENTS", 20000.0);
    let seed: u64 = env("SEED", 1);
    let (lambda, m) = (lib.subdivision().lambda(), lib.shapes().polyhexes().cell_count());
    let mut level = 1;
    while (parents / tiles_per_unit_square(lambda, m, level)).sqrt() > 0.6 {
        level += 1;
    }
    let tpu = tiles_per_unit_square(lambda, m, level);
    let side = (parents / tpu).sqrt();
    let inner = side - 2.0 * 4.5 / tpu.sqrt();
    let w = (4096.0 / (f64::from(column) * tpu)).sqrt();
    let per = (inner / w).floor() as usize;
    let sampler = Sampler::new(lib).unwrap();
    let mut sets = Vec::new();
    for i in 0..per {
        for j in 0..per {
            let min = DVec2::splat(0.5 - inner / 2.0) + DVec2::new(i as f64, j as f64) * w;
            let request = Request {
                amount: Amount::Scale(f64::from(column) * tpu * (1.0 + 1e-12)),
                region: Some(Rect::square(min, w).unwrap()),
                threshold: Threshold::ParentMean,
                transition: None,
                seed,
                max_level: None,
            };
            let out = sampler.sample(&Procedural::Constant(1.0), lut, &request).unwrap();
            sets.push(
                out.samples
                    .iter()
                    .map(|p| ((p.position - min) / w).clamp(DVec2::ZERO, DVec2::splat(1.0 - 1e-12)))
                    .collect::<Vec<_>>(),
            );
        }
    }
    let reference = quality(0, &gbn_reference(4096, 20, 100), 3.0);
    let q = quality(column, &sets, 3.0);
    eprint!(
        "in-sample r={column} windows {} n {:.0}: p_low {:.4} peak {:.2}@{:.3} dev {:.2}",
        sets.len(),
        q.n,
        q.p_low,
        q.peak,
        q.peak_at,
        max_radial_deviation(&q.radial, &reference.radial, 2.5)
    );
    print_curves(&q.radial, &reference.radial);
    let out = uniform_windows(&sampler, lut, column, 4096, sets.len(), 1000).unwrap();
    let q = quality(column, &out, 3.0);
    eprint!(
        "out-of-sample r={column} windows {}: p_low {:.4} peak {:.2}@{:.3} dev {:.2}",
        out.len(),
        q.p_low,
        q.peak,
        q.peak_at,
        max_radial_deviation(&q.radial, &reference.radial, 2.5)
    );
    print_curves(&q.radial, &reference.radial);
}

use crate::DVec2;
use crate::sampling::OffsetTable as _;

/// A half column emulated (docs/quality-sweep.md, plan 2): the integer columns of `whole`, and
/// for every interval (c − 1, c) with c in `columns` a half column H at t = ½ taken from a
/// `--between 1 --between-weight 16` bake of column c (`half`): ranks below c − 1 at the
/// midpoint of `whole`'s column c − 1 and `half`'s column c (where that bake put them at
/// t = ½), rank c − 1 at `half`'s column c. Between, piecewise linear: column c − 1 → H over
/// t ∈ (0, ½], H → column c over (½, 1); the rank that arrives sits at H until t = ½.
struct HalfColumns<'a> {
    whole: &'a OffsetLut,
    half: &'a OffsetLut,
    columns: Vec<u32>,
}

impl HalfColumns<'_> {
    fn at(&self, parent: crate::sampling::ParentKey, column: f64, rank: u32) -> DVec2 {
        let lo = column as u32;
        let t = column - f64::from(lo);
        let c = lo + 1;
        if t == 0.0 || !self.columns.contains(&c) || rank > lo {
            return crate::sampling::interpolated_offset(self.whole, parent, column, rank);
        }
        let h = if rank < lo {
            0.5 * (self.whole.offset(parent, lo, rank) + self.half.offset(parent, c, rank))
        } else {
            self.half.offset(parent, c, rank)
        };
        if t <= 0.5 {
            if rank < lo { crate::sampling::lerp(self.whole.offset(parent, lo, rank), h, 2.0 * t) } else { h }
        } else {
            crate::sampling::lerp(h, self.whole.offset(parent, c, rank), 2.0 * t - 1.0)
        }
    }
}

impl crate::sampling::OffsetTable for HalfColumns<'_> {
    fn offset(&self, parent: crate::sampling::ParentKey, column: u32, rank: u32) -> DVec2 {
        self.whole.offset(parent, column, rank)
    }

    fn max_offset(&self) -> f64 {
        self.whole.max_offset().max(self.half.max_offset())
    }

    fn name(&self) -> &str {
        "half columns"
    }

    fn transition(&self) -> crate::sampling::Transition {
        crate::sampling::Transition::Blend
    }

    fn offsets_at(&self, parent: crate::sampling::ParentKey, column: f64, out: &mut [DVec2]) {
        for (j, o) in out.iter_mut().enumerate() {
            *o = self.at(parent, column, j as u32);
        }
    }

    fn offsets_each(&self, parent: crate::sampling::ParentKey, children: &[(u32, f64)], out: &mut [DVec2]) {
        for (&(rank, column), o) in children.iter().zip(out) {
            *o = self.at(parent, column, rank);
        }
    }
}

/// `HALF=FILE.thl` (a `--between 1 --between-weight 16 --transition blend` bake of the
/// `HALF_COLUMNS`, e.g. `2,3`) as half columns over the shipped `blue` (or `LOAD`), measured
/// by `trihex quality`'s sweep at ρ = c − 1 + k/8 (level 3, one seed), next to `blue` alone.
#[test]
#[ignore]
fn measure_half_columns() {
    use crate::lut::sweep::{SweepSource, measure, realization_seed};
    let lib = library(LibraryKey::default()).unwrap();
    let whole = table_from_env(lib);
    let half = read_lut(std::path::Path::new(&std::env::var("HALF").expect("HALF=FILE.thl")), lib).unwrap();
    let columns: Vec<u32> =
        std::env::var("HALF_COLUMNS").unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    let emulated = HalfColumns { whole: &whole, half: &half, columns: columns.clone() };
    let sampler = Sampler::new(lib).unwrap();
    let tiles = crate::tiling::traverse::tiles_per_unit_square(37, 3, 3);
    let seeds = [realization_seed(1, 0)];
    for &c in &columns {
        for k in 0..=8 {
            let rho = f64::from(c - 1) + f64::from(k) / 8.0;
            let n = (rho * tiles).round() as usize;
            for (name, source) in [
                ("half", SweepSource::Table(&emulated, None)),
                ("blue", SweepSource::Table(&*whole, Some(crate::sampling::Transition::Blend))),
            ] {
                let r = measure(&sampler, source, name, n, &seeds, None).unwrap();
                eprintln!(
                    "{name:5} rho {:6.3} N {n:6}: p_low {:.4} peak {:.2}@{:.3} nn_p1 {:.3} nn_min {:.3} 2d {:.4}",
                    r.rho, r.p_low, r.peak, r.peak_at, r.nn_p1, r.nn_min, r.peak_2d
                );
            }
        }
    }
}

//! Tests of the sampler: counts, zero and step densities, thresholds against density error,
//! continuity, determinism, numerical stress.

use std::path::Path;
use std::time::Instant;

use super::*;
use crate::density::{DensityMapping, ImageDensity, ImageLimits, Procedural};
use crate::sampling::CentroidOffsets;
use crate::tiling::traverse::ROOT_SIDE;
use crate::tiling::{LibraryKey, library};

fn default_library() -> &'static RuleLibrary {
    library(LibraryKey::default()).unwrap()
}

fn image(name: &str) -> ImageDensity {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../resources/images").join(name);
    ImageDensity::load(&path, &DensityMapping::default(), ImageLimits::default()).unwrap()
}

#[test]
#[ignore = "probe: prints counts and timings"]
fn speed_probe() {
    let lib = default_library();
    let sampler = Sampler::new(lib).unwrap();
    let offsets = CentroidOffsets::new(lib);
    let small = image("camera.png");
    let side = std::env::var("PROBE_SIDE").ok().and_then(|s| s.parse().ok()).unwrap_or(512);
    let cam = ImageDensity::from_fn(side, side, |p| small.value(p)).unwrap();
    for threshold in [Threshold::ParentMean, Threshold::ChildPoint] {
        let mut buffers = SampleBuffers::default();
        let reps: usize = std::env::var("PROBE_REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
        for n in [10_000usize, 100_000].into_iter().chain(std::iter::repeat_n(1_000_000, reps)) {
            let t = Instant::now();
            let r = sampler
                .sample_into(&cam, &offsets, &Request { threshold, ..Request::count(n) }, &mut buffers)
                .unwrap();
            let dt = t.elapsed().as_secs_f64();
            let r = Sampling { samples: buffers.samples.clone(), summary: r };
            println!(
                "{threshold:?} n={n} got={} ({:+.3}%) {:.1} ms {:.2e} pts/s {:?}",
                r.samples.len(),
                100.0 * (r.samples.len() as f64 / n as f64 - 1.0),
                dt * 1e3,
                r.samples.len() as f64 / dt,
                r.summary.stats
            );
        }
    }
    let _ = Procedural::Constant(1.0);
}

fn positions(s: &Sampling) -> Vec<crate::DVec2> {
    s.samples.iter().map(|x| x.position).collect()
}

fn darkness(name: &str) -> crate::density::DensityGrid {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../resources/images").join(name);
    crate::density::load_darkness(&path, false, ImageLimits::default()).unwrap()
}

/// Density error (METRICS.md §4, B = 32) at 10⁵ points with centroids alone: every rule meets
/// the issue's ≤ 0.5 on both test images, and the default rule is the best one or within 0.01
/// of it on each (measured: camera 0.289 parent mean, 0.312 child point, 0.295 parent area;
/// coffee 0.269, 0.289, 0.266; parent area was 0.386 and 0.400 before the domain's edge was
/// extended, see the sampler's docs). The control, white noise of the same density, sits near
/// the i.i.d. value 1 and fails 0.5.
#[test]
fn density_error_at_1e5_beats_half_the_iid_floor() {
    let lib = default_library();
    let sampler = Sampler::new(lib).unwrap();
    let offsets = CentroidOffsets::new(lib);
    for name in ["camera.png", "coffee.png"] {
        let density = image(name);
        let grid = darkness(name);
        let mut ratios = Vec::new();
        for threshold in [Threshold::ParentMean, Threshold::ChildPoint, Threshold::ParentArea] {
            let mut sum = 0.0;
            for seed in 1..=3 {
                let r = sampler
                    .sample(&density, &offsets, &Request { threshold, seed, ..Request::count(100_000) })
                    .unwrap();
                let e = crate::metrics::cell_error(&positions(&r), &grid).unwrap();
                sum += e.ratio;
            }
            let mean = sum / 3.0;
            println!("{name} {threshold:?}: density error ratio {mean:.3} (mean of 3 roots)");
            assert!(mean <= 0.5, "{name} {threshold:?}: ratio {mean:.3} > 0.5");
            ratios.push((threshold, mean));
        }
        let best = ratios.iter().map(|r| r.1).fold(f64::INFINITY, f64::min);
        let default = ratios.iter().find(|r| r.0 == Threshold::default()).unwrap().1;
        assert!(default <= best + 0.01, "{name}: the default rule should be (nearly) the best: {ratios:?}");
        let iid = crate::baseline::density_iid(&grid, 100_000, 7).unwrap();
        let control = crate::metrics::cell_error(&iid, &grid).unwrap().ratio;
        println!("{name} white-noise control: {control:.3}");
        assert!(control > 0.5, "the control must fail the threshold: {control:.3}");
    }
}

fn sampler() -> Sampler<'static> {
    Sampler::new(default_library()).unwrap()
}

#[test]
fn count_lands_within_one_percent_of_the_request() {
    let s = sampler();
    let offsets = CentroidOffsets::new(default_library());
    let mut densities: Vec<(String, Box<dyn Density>)> = Vec::new();
    for text in ["constant", "ramp:0.1,1", "gaussian:0.4,0.6,0.12", "julia"] {
        densities.push((text.to_string(), Box::new(Procedural::parse(text).unwrap())));
    }
    densities.push(("camera".into(), Box::new(image("camera.png"))));
    densities.push(("coffee".into(), Box::new(image("coffee.png"))));
    let mut worst: f64 = 0.0;
    let mut passes = 0;
    for (name, d) in &densities {
        for n in [10_000usize, 30_000, 100_000, 300_000] {
            for threshold in [Threshold::ParentMean, Threshold::ChildPoint] {
                let r = s.sample(d.as_ref(), &offsets, &Request { threshold, ..Request::count(n) }).unwrap();
                let err = r.samples.len() as f64 / n as f64 - 1.0;
                worst = worst.max(err.abs());
                assert!(
                    err.abs() <= 0.01,
                    "{name} N={n} {threshold:?}: {} samples ({:+.2}%)",
                    r.samples.len(),
                    100.0 * err
                );
                passes = passes.max(r.summary.stats.passes);
            }
        }
    }
    println!("largest count error {:.3}%, at most {passes} walks", 100.0 * worst);
}

#[test]
fn zero_density_gives_no_samples_and_a_step_none_on_its_white_side() {
    let s = sampler();
    let offsets = CentroidOffsets::new(default_library());
    let zero = Procedural::Constant(0.0);
    let r = s.sample(&zero, &offsets, &Request::count(10_000)).unwrap();
    assert!(r.samples.is_empty());
    assert_eq!(r.summary.max_density, 0.0);
    let white = ImageDensity::from_values(64, 64, vec![0.0; 64 * 64]).unwrap();
    assert!(s.sample(&white, &offsets, &Request::count(10_000)).unwrap().samples.is_empty());
    // Left half black, right half white (or, for the control, very light grey).
    for (light, expect_right) in [(0.0f32, false), (0.02, true)] {
        let step =
            ImageDensity::from_fn(256, 256, |p| if p.x < 0.5 { 1.0 } else { f64::from(light) }).unwrap();
        for threshold in [Threshold::ParentMean, Threshold::ChildPoint, Threshold::ParentArea] {
            let r = s.sample(&step, &offsets, &Request { threshold, ..Request::count(50_000) }).unwrap();
            let right = r.samples.iter().filter(|x| x.position.x >= 0.5).count();
            assert_eq!(right > 0, expect_right, "{threshold:?} light {light}: {right} samples on the right");
            let err = r.samples.len() as f64 / 50_000.0 - 1.0;
            assert!(err.abs() < 0.01, "{threshold:?} light {light}: count error {err:+.4}");
        }
    }
}

#[test]
fn output_is_identical_for_one_and_two_threads() {
    let s = sampler();
    let offsets = CentroidOffsets::new(default_library());
    let cam = image("camera.png");
    let run = |threads: usize, threshold| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            s.sample(&cam, &offsets, &Request { threshold, seed: 5, ..Request::count(200_000) }).unwrap()
        })
    };
    for threshold in [Threshold::ParentMean, Threshold::ChildPoint] {
        let (a, b) = (run(1, threshold), run(2, threshold));
        assert!(a.summary.stats.tasks >= TASKS as u64);
        assert_eq!(a, b, "{threshold:?}");
    }
}

/// A table without the level-transition anchor (every child at its centroid): the control of
/// the continuity test.
struct ZeroOffsets;

impl OffsetTable for ZeroOffsets {
    fn offset(&self, _: crate::sampling::ParentKey, _: u32, _: u32) -> DVec2 {
        DVec2::ZERO
    }
    fn max_offset(&self) -> f64 {
        0.0
    }
    fn name(&self) -> &str {
        "zero"
    }
}

/// A baked table whose column λ is not derived from the children's column 1 (every child at
/// its centroid there): the control that a level transition then moves points.
struct DetachedLast<'a>(&'a crate::lut::OffsetLut);

impl OffsetTable for DetachedLast<'_> {
    fn offset(&self, parent: crate::sampling::ParentKey, column: u32, rank: u32) -> DVec2 {
        if column as usize == self.0.lambda() { DVec2::ZERO } else { self.0.offset(parent, column, rank) }
    }
    fn max_offset(&self) -> f64 {
        self.0.max_offset()
    }
    fn name(&self) -> &str {
        "detached"
    }
}

/// For each point of `a`, the distance to the nearest point of `b` (grid of cell `cell`).
fn nearest_distances(a: &[Sample], b: &[Sample], cell: f64) -> Vec<f64> {
    use std::collections::HashMap;
    let key = |p: DVec2| ((p.x / cell).floor() as i64, (p.y / cell).floor() as i64);
    let mut grid: HashMap<(i64, i64), Vec<DVec2>> = HashMap::new();
    for s in b {
        grid.entry(key(s.position)).or_default().push(s.position);
    }
    a.iter()
        .map(|s| {
            let (i, j) = key(s.position);
            let mut best = f64::INFINITY;
            for di in -1..=1 {
                for dj in -1..=1 {
                    for q in grid.get(&(i + di, j + dj)).into_iter().flatten() {
                        best = best.min((*q - s.position).length());
                    }
                }
            }
            best
        })
        .collect()
}

/// The unit-square area of a level-`k` tile of the default tiling (m cells of √3/2 each at
/// level 0, λ times smaller per level).
fn tile_area(k: i32) -> f64 {
    let lib = default_library();
    let lambda = f64::from(lib.subdivision().lambda());
    let m = lib.shapes().polyhexes().cell_count() as f64;
    m * 3f64.sqrt() / 2.0 / lambda.powi(k) / (ROOT_SIDE * ROOT_SIDE)
}

/// Sampling a constant density just below and just above a level transition (a tile's ρ
/// crossing λ) and a rank-range transition (ρ crossing 12 + u for the tiles of rank 0, which
/// then gain their 13th child) gives nearly the same points, with the centroid table and with
/// a baked table: counts within 0.5% and every point within 10⁻³ mean spacings of a point of the
/// other set (the anchor moves a point by ε·|anchor|, ε = 10⁻⁶). Control: without the anchor
/// (every child at its centroid) the level transition moves points by a good fraction of a
/// spacing, and so does a baked table whose column λ ignores the children's column 1.
#[test]
fn sampling_is_continuous_across_level_and_rank_transitions() {
    let lib = default_library();
    let s = sampler();
    let lambda = f64::from(lib.subdivision().lambda());
    let one = Procedural::Constant(1.0);
    // A tile of level 3 descends when s·a_3 ≥ λ; ρ = s·a_3 crosses an integer r at s = r/a_3.
    let region = Some(Rect::new(DVec2::splat(0.3), DVec2::splat(0.7)).unwrap());
    let run = |scale: f64, offsets: &dyn OffsetTable, transition: Transition| {
        let request = Request {
            amount: Amount::Scale(scale),
            region,
            transition: Some(transition),
            ..Request::count(1)
        };
        s.sample(&one, offsets, &request).unwrap()
    };
    let eps = 1e-6;
    let centroids = CentroidOffsets::new(lib);
    let baked = crate::lut::tests::tiny_table();
    let detached = DetachedLast(baked);
    let (blend, per_parent) = (Transition::Blend, Transition::PerParent);
    for (what, at, offsets, transition, continuous) in [
        ("level", lambda / tile_area(3), &centroids as &dyn OffsetTable, blend, true),
        ("rank range 12 + ½/λ", (12.0 + 0.5 / lambda) / tile_area(3), &centroids, blend, true),
        ("level without anchor", lambda / tile_area(3), &ZeroOffsets, blend, false),
        ("level, baked table", lambda / tile_area(3), baked, blend, true),
        ("rank range 12 + ½/λ, baked table", (12.0 + 0.5 / lambda) / tile_area(3), baked, blend, true),
        ("rank range 30 + ½/λ, baked table", (30.0 + 0.5 / lambda) / tile_area(3), baked, blend, true),
        ("level, baked table with column λ at the centroids", lambda / tile_area(3), &detached, blend, false),
        ("level, baked table, per parent", lambda / tile_area(3), baked, per_parent, true),
        (
            "rank range 12 + ½/λ, baked table, per parent",
            (12.0 + 0.5 / lambda) / tile_area(3),
            baked,
            per_parent,
            true,
        ),
        // Rank 18's parents halfway through their passage (their dither is ½).
        ("rank range 12.5, baked table, per parent", 12.5 / tile_area(3), baked, per_parent, true),
        ("rank range 13, baked table, per parent", 13.0 / tile_area(3), baked, per_parent, true),
    ] {
        let (lo, hi) =
            (run(at * (1.0 - eps), offsets, transition), run(at * (1.0 + eps), offsets, transition));
        let (nl, nh) = (lo.samples.len() as f64, hi.samples.len() as f64);
        assert!(nl > 1000.0, "{what}: {nl} samples");
        let spacing = (0.16 / nl).sqrt();
        let d: Vec<f64> = nearest_distances(&lo.samples, &hi.samples, spacing)
            .into_iter()
            .chain(nearest_distances(&hi.samples, &lo.samples, spacing))
            .collect();
        let far = d.iter().filter(|&&x| x > 1e-3 * spacing).count() as f64 / d.len() as f64;
        let levels = |r: &Sampling| r.samples.iter().map(|x| x.level).max().unwrap();
        println!(
            "{what}: {nl} vs {nh} samples, levels {} → {}, {:.2}% of points moved more than 1e-3 spacings",
            levels(&lo),
            levels(&hi),
            100.0 * far
        );
        if continuous {
            assert!((nh / nl - 1.0).abs() < 0.005, "{what}: counts {nl} and {nh}");
            assert!(far < 0.005, "{what}: {:.2}% of the points moved", 100.0 * far);
        } else {
            assert!(far > 0.5, "control {what}: only {:.2}% of the points moved", 100.0 * far);
        }
    }
}

/// The two transitions put every sample at the same place at a whole rank range (every
/// parent wholly in its column; within 10⁻⁶ spacings of a sample of the other) and at
/// different places between (control: at 12.5 most samples have none within 1 % of a
/// spacing).
#[test]
fn transitions_agree_at_whole_rank_ranges_only() {
    let s = sampler();
    let one = Procedural::Constant(1.0);
    let area3 = tile_area(3);
    let region = Some(Rect::new(DVec2::splat(0.3), DVec2::splat(0.7)).unwrap());
    let baked = crate::lut::tests::tiny_table();
    let run = |rho: f64, transition: Transition| {
        let request = Request {
            amount: Amount::Scale(rho / area3),
            region,
            transition: Some(transition),
            ..Request::count(1)
        };
        s.sample(&one, baked, &request).unwrap().samples
    };
    for (rho, same) in [(12.0 + 1e-9, true), (12.5, false), (20.0 - 1e-9, true)] {
        let (a, b) = (run(rho, Transition::Blend), run(rho, Transition::PerParent));
        let spacing = (0.16 / a.len() as f64).sqrt();
        let d = nearest_distances(&a, &b, spacing);
        let moved = d.iter().filter(|&&x| x > 0.01 * spacing).count() as f64 / d.len() as f64;
        if same {
            assert_eq!(a.len(), b.len(), "ρ = {rho}");
            assert!(d.iter().all(|&x| x < 1e-6 * spacing), "ρ = {rho}: {:.2}% moved", 100.0 * moved);
        } else {
            assert!(moved > 0.5, "control ρ = {rho}: only {:.1}% differ", 100.0 * moved);
        }
    }
}

/// A baked table that says it was made for per-parent passages (as a table baked with
/// `--transition per-parent` does in its metadata).
struct PerParentTable<'a>(&'a crate::lut::OffsetLut);

impl OffsetTable for PerParentTable<'_> {
    fn offset(&self, parent: crate::sampling::ParentKey, column: u32, rank: u32) -> DVec2 {
        self.0.offset(parent, column, rank)
    }
    fn max_offset(&self) -> f64 {
        self.0.max_offset()
    }
    fn name(&self) -> &str {
        "per-parent"
    }
    fn transition(&self) -> Transition {
        Transition::PerParent
    }
}

/// A request that names no transition takes the table's: between columns (ρ = 12.5) the
/// samples of a table made for per-parent passages are those of `Some(PerParent)`, and a
/// table with no say (the tiny bake, blended) gives those of `Some(Blend)`. Control: a named
/// transition wins over the table's (per-parent table, `Some(Blend)`: the blended samples).
#[test]
fn a_request_without_transition_takes_the_tables() {
    let s = sampler();
    let one = Procedural::Constant(1.0);
    let region = Some(Rect::new(DVec2::splat(0.3), DVec2::splat(0.7)).unwrap());
    let baked = crate::lut::tests::tiny_table();
    let claims = PerParentTable(baked);
    let run = |offsets: &dyn OffsetTable, transition: Option<Transition>| {
        let request =
            Request { amount: Amount::Scale(12.5 / tile_area(3)), region, transition, ..Request::count(1) };
        s.sample(&one, offsets, &request).unwrap().samples
    };
    let (blend, per_parent) = (run(baked, Some(Transition::Blend)), run(baked, Some(Transition::PerParent)));
    assert_ne!(blend, per_parent, "the transitions differ at 12.5");
    assert_eq!(baked.transition(), Transition::Blend);
    assert_eq!(run(baked, None), blend, "a table with no say: blend");
    assert_eq!(run(&claims, None), per_parent, "the table's own transition");
    assert_eq!(run(&claims, Some(Transition::Blend)), blend, "the request's wins");
}

/// Exact level-0 position of the centroid of `tile` (mean of its m hex centres), rounded once
/// to f64 per component: Eisenstein integers in i128, then one division (the √3 of y adds one
/// more rounding). The high-precision reference of the stress test.
fn exact_unit_centroid(lib: &RuleLibrary, tile: &Tile) -> DVec2 {
    let sub = lib.subdivision();
    let hexes = lib.tile_hexes(tile);
    let (mut q, mut r) = (0i128, 0i128);
    for h in &hexes {
        q += i128::from(h.q());
        r += i128::from(h.r());
    }
    // Cells are q + rζ, ζ = e^{iπ/3}, ζ² = ζ − 1; conj(q + rζ) = (q + r) − rζ.
    // α^{-k} = conj(α^k)/λ^k.
    let a = sub.alpha_pow(tile.level).unwrap();
    let (aq, ar) = (i128::from(a.q()) + i128::from(a.r()), -i128::from(a.r()));
    let pq = q * aq - r * ar;
    let pr = q * ar + r * aq + r * ar;
    let denominator = 2 * hexes.len() as i128 * i128::from(sub.lambda()).pow(tile.level);
    let ratio = |num: i128| (num / denominator) as f64 + (num % denominator) as f64 / denominator as f64;
    let level0 = DVec2::new(ratio(2 * pq + pr), ratio(pr) * 3f64.sqrt());
    crate::tiling::traverse::unit_from_level0(level0)
}

/// The deepest supported level in tiny windows far from the origin (near the corners of the
/// unit square): no NaN, every sample in the window and at a tile centroid of its level, to
/// within 10⁻¹⁵ (absolute, unit-square units: 9 ulps of 1, the frame's documented bound
/// with room; a level-18 tile of λ = 37 is about 10⁻¹³ across) of the exact position.
#[test]
fn deepest_levels_in_tiny_far_windows_stay_exact() {
    use crate::tiling::{Levels, Query, Traverser};
    let lib = default_library();
    let s = sampler();
    let max_level = lib.subdivision().max_level();
    let one = Procedural::Constant(1.0);
    for corner in [DVec2::new(0.97, 0.03), DVec2::new(0.02, 0.96), DVec2::new(0.985, 0.985)] {
        let side = 1e-12;
        let window = Rect::new(corner, corner + DVec2::splat(side)).unwrap();
        let r =
            s.sample(&one, &ZeroOffsets, &Request { region: Some(window), ..Request::count(400) }).unwrap();
        assert!(r.samples.len() >= 300, "{} samples", r.samples.len());
        let level = r.samples.iter().map(|x| x.level).max().unwrap();
        assert_eq!(u32::from(level), max_level, "the window reaches the deepest level");
        let mut traverser = Traverser::new(lib, Root::from_seed(lib, 1));
        let mut exact: Vec<(u8, DVec2)> = Vec::new();
        for l in (u32::from(level) - 1)..=u32::from(level) {
            traverser
                .visit(&Query { level: l, region: window, rank_range: None, levels: Levels::Last }, |v| {
                    exact.push((l as u8, exact_unit_centroid(lib, &v.tile)));
                })
                .unwrap();
        }
        let mut worst: f64 = 0.0;
        for x in &r.samples {
            assert!(x.position.is_finite() && x.radius.is_finite());
            assert!(window.contains(x.position));
            let d = exact
                .iter()
                .filter(|(l, _)| *l == x.level)
                .map(|(_, p)| (*p - x.position).length())
                .fold(f64::INFINITY, f64::min);
            worst = worst.max(d);
        }
        println!("corner {corner}: {} samples at level {level}, worst error {worst:.2e}", r.samples.len());
        assert!(worst <= 1e-15, "error {worst:e}");
    }
}

/// Densities of 10⁻¹², 1 and subnormal size behave alike: the same count, and bit-identical
/// output for power-of-two multiples (the sampler normalizes by powers of two).
#[test]
fn extreme_density_scales_behave() {
    let s = sampler();
    let offsets = CentroidOffsets::new(default_library());
    let run = |d: &dyn Density| s.sample(d, &offsets, &Request::count(20_000)).unwrap();
    let one = run(&Procedural::Constant(1.0));
    let tiny = run(&Procedural::Constant(1e-12));
    let subnormal = run(&Procedural::Constant(2f64.powi(-1050)));
    assert!(subnormal.summary.max_density > 0.0 && subnormal.summary.max_density < f64::MIN_POSITIVE);
    assert_eq!(one.samples.len(), subnormal.samples.len());
    assert_eq!(one.samples, subnormal.samples);
    assert!((tiny.samples.len() as f64 / one.samples.len() as f64 - 1.0).abs() < 0.005);
    // An f32 image with subnormal pixels next to ordinary ones.
    let img = ImageDensity::from_values(2, 1, vec![1e-40, 1e-40]).unwrap();
    let r = run(&img);
    assert!((r.samples.len() as f64 / 20_000.0 - 1.0).abs() < 0.01, "{}", r.samples.len());
    assert!(r.samples.iter().all(|x| x.radius.is_finite() && x.radius > 0.0));
}

/// A density that returns NaN somewhere.
struct Broken;

impl Density for Broken {
    fn domain(&self) -> crate::points::Domain {
        crate::points::Domain { width: 1.0, height: 1.0 }
    }
    fn value(&self, p: DVec2) -> f64 {
        if p.x > 0.5 { f64::NAN } else { 1.0 }
    }
    fn max_over(&self, r: &crate::density::Rect) -> f64 {
        if r.max.x > 0.5 { f64::NAN } else { 1.0 }
    }
    fn mean_over(&self, r: &crate::density::Rect) -> f64 {
        self.max_over(r)
    }
    fn integral(&self) -> f64 {
        f64::NAN
    }
}

#[test]
fn bad_requests_are_refused_with_their_value() {
    let s = sampler();
    let offsets = CentroidOffsets::new(default_library());
    let one = Procedural::Constant(1.0);
    assert_eq!(s.sample(&one, &offsets, &Request::count(0)).unwrap_err(), SampleError::ZeroCount);
    assert!(matches!(
        s.sample(&one, &offsets, &Request::count(MAX_COUNT + 1)),
        Err(SampleError::CountTooLarge { .. })
    ));
    for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let r = Request { amount: Amount::Scale(bad), ..Request::count(1) };
        assert!(matches!(s.sample(&one, &offsets, &r), Err(SampleError::BadScale { .. })), "{bad}");
    }
    let outside = Rect::new(DVec2::splat(2.0), DVec2::splat(3.0)).unwrap();
    let r = Request { region: Some(outside), ..Request::count(10) };
    assert!(matches!(s.sample(&one, &offsets, &r), Err(SampleError::OutsideDomain { .. })));
    let e = s.sample(&Broken, &offsets, &Request::count(100)).unwrap_err();
    assert!(matches!(e, SampleError::NotFinite { .. }), "{e}");
    assert!(e.to_string().contains("not finite"));
}

#[test]
fn a_level_limit_caps_the_levels_and_saturates_the_density() {
    let s = sampler();
    let offsets = CentroidOffsets::new(default_library());
    let cam = image("camera.png");
    let request = Request::count(100_000);
    let free = s.sample(&cam, &offsets, &request).unwrap();
    let deepest = free.samples.iter().map(|x| x.level).max().unwrap();
    // The control: without a limit some samples are deeper than the limit below.
    let limit = u32::from(deepest) - 1;
    assert!(free.samples.iter().any(|x| u32::from(x.level) > limit));
    let capped = s.sample(&cam, &offsets, &Request { max_level: Some(limit), ..request }).unwrap();
    assert!(capped.samples.iter().all(|x| u32::from(x.level) <= limit), "a sample below level {limit}");
    assert!(capped.summary.stats.saturated > 0, "the dark areas saturate");
    assert!(capped.samples.len() < free.samples.len(), "saturated areas get fewer samples");
    // A limit at or past the tiling's deepest level is no limit.
    let past = Request { max_level: Some(s.deepest_level() + 5), ..request };
    assert_eq!(s.sample(&cam, &offsets, &past).unwrap(), free);
    let zero = Request { max_level: Some(0), ..request };
    assert!(matches!(s.sample(&cam, &offsets, &zero), Err(SampleError::ZeroMaxLevel)));
}

/// A uniform density only saves work: the samples are the same, bit for bit, whether every
/// child's f is read or taken from the density's uniform value (as `Procedural::Constant`
/// gives it), for every threshold, without and with a table, at counts where emitting tiles
/// keep few of their children. Control: a wrong uniform value changes the samples, so the
/// uniform value is what the thresholds read.
#[test]
fn a_uniform_density_skips_child_reads_without_changing_the_samples() {
    let lib = default_library();
    let s = Sampler::new(lib).unwrap();
    let blue = crate::lut::shipped::load("blue", lib).unwrap();
    let none = CentroidOffsets::new(lib);
    let flat = Procedural::Constant(0.7);
    assert_eq!(flat.uniform_value(), Some(0.7));
    for table in [blue as &dyn OffsetTable, &none] {
        for threshold in [Threshold::ParentMean, Threshold::ChildPoint, Threshold::ParentArea] {
            for n in [10_000, 30_000] {
                let request = Request { threshold, ..Request::count(n) };
                let run = |uniform| {
                    s.sample(&Overridden { inner: &flat, floor: None, uniform }, table, &request).unwrap()
                };
                let read = run(None);
                assert!(read.samples.len().abs_diff(n) < n / 50, "{threshold:?} {n}: {}", read.samples.len());
                assert_eq!(read, run(Some(0.7)), "{threshold:?} {n}");
                assert_eq!(read, s.sample(&flat, table, &request).unwrap(), "{threshold:?} {n}");
                assert_ne!(read.samples, run(Some(0.35)).samples, "{threshold:?} {n}");
            }
        }
    }
}

/// A density that forwards everything to `inner` but two answers a test sets:
/// [`Density::min_over`] is `floor` where given (None forwards `inner`'s bound), and
/// [`Density::uniform_value`] is `uniform` (not forwarded: None is the trait's default, so the
/// sampler reads every child's f).
struct Overridden<'a, D> {
    inner: &'a D,
    floor: Option<f64>,
    uniform: Option<f64>,
}

impl<D: Density> Density for Overridden<'_, D> {
    fn domain(&self) -> crate::points::Domain {
        self.inner.domain()
    }
    fn value(&self, p: DVec2) -> f64 {
        self.inner.value(p)
    }
    fn max_over(&self, r: &crate::density::Rect) -> f64 {
        self.inner.max_over(r)
    }
    fn mean_over(&self, r: &crate::density::Rect) -> f64 {
        self.inner.mean_over(r)
    }
    fn min_over(&self, r: &crate::density::Rect) -> f64 {
        self.floor.unwrap_or_else(|| self.inner.min_over(r))
    }
    fn integral(&self) -> f64 {
        self.inner.integral()
    }
    fn uniform_value(&self) -> Option<f64> {
        self.uniform
    }
}

/// The density's lower bound only saves work: with a table moving samples onto white paper
/// (zero density), the samples are the same whether each moved one is checked by reading the
/// density again (the default bound, 0) or skipped where the image's bound proves it positive
/// (over a tile's disc, or over the whole domain). Control: a bound that claims positivity
/// everywhere keeps samples where the density is 0.
#[test]
fn a_density_floor_skips_rereads_without_changing_the_samples() {
    let lib = default_library();
    let s = Sampler::new(lib).unwrap();
    let lut = crate::lut::shipped::load("blue", lib).unwrap();
    // Black discs on white: every disc edge cuts tiles whose offsets cross it.
    let img = ImageDensity::from_fn(256, 256, |p| {
        let q = (p * 6.0).fract() - DVec2::splat(0.5);
        if q.length() < 0.3 { 1.0 } else { 0.0 }
    })
    .unwrap();
    for threshold in [Threshold::ParentMean, Threshold::ChildPoint, Threshold::ParentArea] {
        let request = Request { threshold, ..Request::count(40_000) };
        let run = |floor| {
            s.sample(&Overridden { inner: &img, floor, uniform: None }, lut, &request).unwrap().samples
        };
        let (reread, skipped) = (run(Some(0.0)), run(None));
        assert!(reread.len() > 30_000, "{threshold:?}: {}", reread.len());
        assert_eq!(reread, skipped, "{threshold:?}");
        assert!(reread.iter().all(|x| img.value(x.position) > 0.0));
        let lying = run(Some(1.0));
        let on_white = lying.iter().filter(|x| img.value(x.position) == 0.0).count();
        assert!(on_white > 20, "{threshold:?}: {on_white} samples on white");
    }
    // The same discs on grey paper: positive over the whole domain, so a moved sample is kept
    // by the domain test alone; the same samples as re-reading the density at each.
    let grey = ImageDensity::from_fn(256, 256, |p| 0.05 + img.value(p)).unwrap();
    for threshold in [Threshold::ParentMean, Threshold::ChildPoint, Threshold::ParentArea] {
        let request = Request { threshold, ..Request::count(40_000) };
        let run = |floor| {
            s.sample(&Overridden { inner: &grey, floor, uniform: None }, lut, &request).unwrap().samples
        };
        assert_eq!(run(Some(0.0)), run(None), "{threshold:?} on grey");
    }
}

/// Samples within `width` of a line, over the expected count there for `n` samples spread
/// uniformly over `area` (the band's area is `band_area`).
fn band_ratio(
    samples: &[Sample],
    n: usize,
    area: f64,
    band_area: f64,
    inside: impl Fn(DVec2) -> bool,
) -> f64 {
    let got = samples.iter().filter(|s| inside(s.position)).count() as f64;
    got / (n as f64 * band_area / area)
}

/// With a table, children moved across the domain's edge in balance those moved out: a band
/// half a spacing wide along the unit square's edge holds as many samples as the interior, and
/// 10⁴ samples need one walk. Control: at an edge of zero density *inside* the domain (where
/// f is not extended) the band beside it is depleted, so the measure can fail.
#[test]
fn the_domain_edge_is_neither_depleted_nor_short_with_a_table() {
    let lib = default_library();
    let s = Sampler::new(lib).unwrap();
    let lut = crate::lut::shipped::load("blue", lib).unwrap();
    let constant = Procedural::Constant(1.0);
    // The band holds about 200 samples at 10⁴ (count noise ±7 % for one realization; measured
    // over 12 seeds: 0.93–1.06 with `blue`), so the ratio pools several root seeds: 16 at 10⁴,
    // 2 at 10⁵ (about 3 200 and 1 260 band samples, noise ±2–3 %).
    for (n, seeds) in [(10_000, 16), (100_000, 2)] {
        let (mut inside, mut expected) = (0.0, 0.0);
        for seed in 1..=seeds {
            let out = s.sample(&constant, lut, &Request { seed, ..Request::count(n) }).unwrap();
            assert_eq!(out.summary.stats.passes, 1, "{n}, seed {seed}: walks");
            let got = out.samples.len();
            let b = 0.5 / (got as f64).sqrt();
            let band = 1.0 - (1.0 - 2.0 * b) * (1.0 - 2.0 * b);
            let ratio = band_ratio(&out.samples, got, 1.0, band, |p| {
                p.min_element() < b || p.max_element() > 1.0 - b
            });
            inside += ratio * got as f64 * band;
            expected += got as f64 * band;
            assert!(out.samples.iter().all(|x| Domain::UNIT.contains(x.position)));
        }
        let ratio = inside / expected;
        assert!((0.95..=1.05).contains(&ratio), "{n}: edge band ratio {ratio:.4} over {seeds} seeds");
    }
    // Control: the left half of a 2:1 image dense, the right half white. The domain's left
    // edge (x = 0) is extended, the internal edge (x = 0.5) is not.
    let half = ImageDensity::from_values(2, 1, vec![1.0, 0.0]).unwrap();
    let out = s.sample(&half, lut, &Request::count(100_000)).unwrap();
    let got = out.samples.len();
    let b = 0.5 * (0.25 / got as f64).sqrt();
    let left = band_ratio(&out.samples, got, 0.25, 0.5 * b, |p| p.x < b);
    let internal = band_ratio(&out.samples, got, 0.25, 0.5 * b, |p| (0.5 - b..0.5).contains(&p.x));
    assert!((0.95..=1.05).contains(&left), "domain edge {left:.4}");
    assert!(internal < 0.95, "internal zero edge {internal:.4} (the control must show depletion)");
}

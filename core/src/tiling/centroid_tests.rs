//! The centroid-spectrum acceptance test of the default tiling (ALGORITHM.md §9, METRICS.md §1)
//! with its regular control, coverage of the sampling square by every λ = 37 root, and
//! determinism of uniform centroid sampling.
//!
//! These use the shipped λ = 37, m = 3 libraries (shuffled and regular), which are built on
//! first use when no shipped file is present (about 20 s each at opt-level 3).

use std::time::Instant;

use super::tests::uncovered;
use super::*;
use crate::spectrum::max_peak_amplitude;
use crate::tiling::rules::tests::{hextiles, quick};
use crate::tiling::{LibraryKey, library};

/// Requested points per realization (as in the supplement's figures).
const COUNT: usize = 16_384;

/// Root seeds of the realizations.
const SEEDS: std::ops::RangeInclusive<u64> = 1..=5;

/// The threshold of ALGORITHM.md §9: no 2D peak of amplitude ≥ 0.1 (DC = 1).
const PEAK_LIMIT: f64 = 0.1;

/// The largest peak amplitude over 3 < |k| ≤ 3√N of each realization alone and of the five
/// combined (mean |F|², METRICS.md §1), N the mean count.
fn peaks(
    key: LibraryKey,
) -> (Vec<(u64, usize, crate::spectrum::PeakAmplitude)>, crate::spectrum::PeakAmplitude) {
    let lib = library(key).unwrap();
    let sets: Vec<(u64, Vec<DVec2>)> =
        SEEDS.map(|seed| (seed, sample_centroids(lib, Root::from_seed(lib, seed), COUNT).unwrap())).collect();
    let band = |n: f64| 3.0 * n.sqrt();
    let single = sets
        .iter()
        .map(|(seed, p)| (*seed, p.len(), max_peak_amplitude(&[p.as_slice()], 3.0, band(p.len() as f64))))
        .collect();
    let refs: Vec<&[DVec2]> = sets.iter().map(|(_, p)| p.as_slice()).collect();
    let n = refs.iter().map(|p| p.len()).sum::<usize>() as f64 / refs.len() as f64;
    (single, max_peak_amplitude(&refs, 3.0, band(n)))
}

/// The acceptance test: 5 realizations (root seeds 1..=5) of about 16384 centroids
/// of the default library (λ = 37, m = 3, shuffled), laid out by [`UniformPlan::new`] (every
/// level-4 tile of a centred zoom of side 0.443), have no 2D peak of amplitude ≥ 0.1 over
/// 3 < |k| ≤ 3√N; the regular library (the control) has one.
///
/// Measured (shipped libraries): shuffled 0.0628 at 0.918√N combined (per seed 0.065–0.074;
/// the zoom is centred on the origin for every root, so the five realizations share the
/// level-0 lattice orientation and part of their tiles); regular 0.1069 at 0.810√N (per seed
/// 0.102–0.115). The modifier pattern was chosen on this measurement
/// ([`crate::tiling::ShuffleMode::Standard`], `modifier_choice_probe`). The rank-prefix layout
/// ([`UniformPlan::rank_prefix`], the whole square, children of rank < r) has larger peaks
/// without offsets, at 1.86√N/√r, the parents' cell-lattice shell (`rank_range_probe`; at
/// r = 5, measured with the authors' candidate set: 0.191 shuffled, 0.211 regular).
#[test]
fn centroid_spectrum_has_no_peak_but_the_regular_control_does() {
    let t = Instant::now();
    let (single, shuffled) = peaks(LibraryKey::default());
    let (single_regular, regular) = peaks(LibraryKey { regular: true, ..LibraryKey::default() });
    for (name, s) in [("shuffled", &single), ("regular", &single_regular)] {
        for (seed, n, p) in s {
            eprintln!(
                "{name} seed {seed}: N = {n}, peak {:.4} at {:.3}√N, k = {}",
                p.amplitude, p.at_f_over_sqrt_n, p.k
            );
        }
    }
    eprintln!(
        "combined: shuffled {:.4} at {:.3}√N, regular {:.4} at {:.3}√N ({:.1?})",
        shuffled.amplitude,
        shuffled.at_f_over_sqrt_n,
        regular.amplitude,
        regular.at_f_over_sqrt_n,
        t.elapsed()
    );
    for (_, n, _) in single.iter().chain(&single_regular) {
        let rel = *n as f64 / COUNT as f64;
        assert!((0.9..1.15).contains(&rel), "{n} points for {COUNT}");
    }
    assert!(shuffled.amplitude < PEAK_LIMIT, "shuffled tiling: peak {shuffled:?}");
    assert!(regular.amplitude >= PEAK_LIMIT, "regular control shows no peak: {regular:?}");
}

/// Full levels (every child kept): the centroids of all level-4 tiles of the whole square
/// (N ≈ 64900) of 5 roots have no 2D peak ≥ 0.1 over 3 < |k| ≤ 3√N for the default library;
/// the regular library (the control) has one. Measured (shipped libraries, ≈ 10 s for both in
/// the dev profile): shuffled 0.0631 at 0.919√N, regular 0.1047 at 0.809√N (white-noise
/// maximum ≈ 0.02 at this N, so both are structure).
#[test]
fn full_level_centroids_have_no_peak() {
    const LEVEL: u32 = 4;
    let t = Instant::now();
    let amplitude = |regular: bool| {
        let lib = library(LibraryKey { regular, ..LibraryKey::default() }).unwrap();
        let sets: Vec<Vec<DVec2>> = SEEDS
            .map(|seed| {
                let mut t = Traverser::new(lib, Root::from_seed(lib, seed));
                let mut points = Vec::new();
                t.visit(&Query::level(LEVEL, Rect::UNIT), |v| {
                    let c = v.centroid;
                    if (0.0..1.0).contains(&c.x) && (0.0..1.0).contains(&c.y) {
                        points.push(c);
                    }
                })
                .unwrap();
                points
            })
            .collect();
        let refs: Vec<&[DVec2]> = sets.iter().map(|p| p.as_slice()).collect();
        let n = refs.iter().map(|p| p.len()).sum::<usize>() as f64 / refs.len() as f64;
        assert!((0.9..1.1).contains(&(n / tiles_per_unit_square(37, 3, LEVEL))), "{n} level-{LEVEL} tiles");
        let p = max_peak_amplitude(&refs, 3.0, 3.0 * n.sqrt());
        eprintln!(
            "full level {LEVEL}, regular {regular}: N = {n:.0}, peak {:.4} at {:.3}√N",
            p.amplitude, p.at_f_over_sqrt_n
        );
        p.amplitude
    };
    let (shuffled, regular) = (amplitude(false), amplitude(true));
    eprintln!("{:.1?}", t.elapsed());
    assert!(shuffled < PEAK_LIMIT, "shuffled full level: {shuffled}");
    assert!(regular >= PEAK_LIMIT, "regular control: {regular}");
}

/// Every one of the 407 root shapes of the default library covers the sampling square at
/// levels 0..=3 (no hole near the root border), through the culled traversal.
#[test]
fn every_default_root_covers_the_square() {
    let lib = library(LibraryKey::default()).unwrap();
    let bounds = ShapeBounds::new(lib);
    for index in 0..lib.shapes().len() {
        let root = Root::with_shape_index(lib, index).unwrap();
        for level in 0..=3 {
            let missing = uncovered(lib, root, level, &bounds, ROOT_HALF_WIDTH);
            assert!(missing.is_empty(), "shape {index}, level {level}: holes at {missing:?}");
        }
    }
}

/// Same inputs, same points, whatever the thread count: the small library generated and
/// sampled inside a 1-thread and a 3-thread rayon pool gives identical points, and a second
/// run identical again; another seed gives other points (the control).
#[test]
fn centroid_sampling_is_deterministic() {
    let run = |threads: usize, seed: u64| {
        let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
        pool.install(|| {
            let s = crate::lattice::Subdivision::new(2).unwrap();
            let lib = RuleLibrary::generate(&hextiles(s), quick(3, 12)).unwrap();
            sample_centroids(&lib, Root::from_seed(&lib, seed), 3000).unwrap()
        })
    };
    let bits = |p: &[DVec2]| p.iter().flat_map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<u64>>();
    let one = bits(&run(1, 4));
    assert!(one.len() > 2 * 2500);
    assert_eq!(one, bits(&run(3, 4)));
    assert_eq!(one, bits(&run(1, 4)));
    assert_ne!(one, bits(&run(3, 5)));
}

/// Probe (not a check): the largest peak of 5 combined realizations for counts between two
/// full levels (rank ranges r = 1..=37 of level 4), shuffled and regular.
/// `cargo test -p trihex --lib -- rank_range_probe --ignored --nocapture`.
#[test]
#[ignore]
fn rank_range_probe() {
    for regular in [false, true] {
        let lib = library(LibraryKey { regular, ..LibraryKey::default() }).unwrap();
        for count in [3440, 3440 * 2, 3440 * 5, 3440 * 10, 3440 * 20, 3440 * 37] {
            let plan = UniformPlan::rank_prefix(lib, count).unwrap();
            let sets: Vec<Vec<DVec2>> = SEEDS
                .map(|seed| sample_centroids_with(lib, Root::from_seed(lib, seed), &plan).unwrap())
                .collect();
            let refs: Vec<&[DVec2]> = sets.iter().map(|p| p.as_slice()).collect();
            let n = refs.iter().map(|p| p.len()).sum::<usize>() as f64 / refs.len() as f64;
            let p = max_peak_amplitude(&refs, 3.0, 3.0 * n.sqrt());
            let low = max_peak_amplitude(&refs, 3.0, 0.7 * n.sqrt());
            let mid = max_peak_amplitude(&refs, 1.0 * n.sqrt(), 3.0 * n.sqrt());
            eprintln!(
                "regular {regular} L {} r {} N {n:.0}: peak {:.4} at {:.3}√N; below 0.7√N {:.4} at {:.3}; above 1.0√N {:.4} at {:.3}",
                plan.level,
                plan.rank_range,
                p.amplitude,
                p.at_f_over_sqrt_n,
                low.amplitude,
                low.at_f_over_sqrt_n,
                mid.amplitude,
                mid.at_f_over_sqrt_n
            );
        }
    }
}

/// Measurement behind the modifier choice (not a check): the default centroid test (5 roots,
/// N ≈ 16384, full level) for rule libraries of λ = 37, m = 3 built on other modifier
/// patterns: other seeds of the standard draw, the other candidate sets, the authors' talk
/// figure. `cargo test --release -p trihex --lib -- modifier_choice_probe --ignored --nocapture`
/// (≈ 20 s a library).
#[test]
#[ignore]
fn modifier_choice_probe() {
    use crate::tiling::{Hextiling, RuleLibrary, RuleParams, ShuffleMode, TripletCandidates};
    let s = crate::lattice::Subdivision::DEFAULT;
    let modes = [
        ("standard seed 1 (default)", ShuffleMode::STANDARD),
        ("standard seed 2", ShuffleMode::Standard { seed: 2 }),
        ("standard seed 3", ShuffleMode::Standard { seed: 3 }),
        ("all admissible, seed 1", ShuffleMode::Random { candidates: TripletCandidates::All, seed: 1 }),
        ("all admissible, seed 2", ShuffleMode::Random { candidates: TripletCandidates::All, seed: 2 }),
        ("all admissible, seed 3", ShuffleMode::Random { candidates: TripletCandidates::All, seed: 3 }),
        ("all admissible, seed 4", ShuffleMode::Random { candidates: TripletCandidates::All, seed: 4 }),
        ("standard seed 4", ShuffleMode::Standard { seed: 4 }),
        ("non-trivial, seed 1", ShuffleMode::Random { candidates: TripletCandidates::NonTrivial, seed: 1 }),
        ("talk figure", ShuffleMode::TalkFigure),
        ("regular", ShuffleMode::Regular),
    ];
    let only: Option<String> = std::env::var("TRIHEX_PROBE_ONLY").ok();
    for (name, mode) in modes {
        if only.as_deref().is_some_and(|o| !name.contains(o)) {
            continue;
        }
        let t = Instant::now();
        let lib = RuleLibrary::generate(&Hextiling::new(s, mode).unwrap(), RuleParams::default()).unwrap();
        let sets: Vec<Vec<DVec2>> =
            SEEDS.map(|seed| sample_centroids(&lib, Root::from_seed(&lib, seed), COUNT).unwrap()).collect();
        let refs: Vec<&[DVec2]> = sets.iter().map(|p| p.as_slice()).collect();
        let n = refs.iter().map(|p| p.len()).sum::<usize>() as f64 / refs.len() as f64;
        let p = max_peak_amplitude(&refs, 3.0, 3.0 * n.sqrt());
        eprintln!(
            "{name}: peak {:.4} at {:.3}√N, predicted shell {:.4} ({:.1?})",
            p.amplitude,
            p.at_f_over_sqrt_n,
            lib.balance().max_shell_amplitude,
            t.elapsed()
        );
    }
}

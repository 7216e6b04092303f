//! Where the tiling's Bragg peaks at 10⁶ points come from (ignored measurements, run by hand).
//!
//! - `measure_rule_variants`: the full-level centroids of about `COUNT` tiles (default 10⁶,
//!   the layout of [`UniformPlan::new`]) when every tile subdivides by one of `K` rule
//!   libraries (the shipped one and K − 1 generated with other seeds), picked by a hash of
//!   its level and reference hex. Written to `OUT` (columns `x,y`) for `trihex spectrum`.
//!   `REGULAR=1` uses the regular hextiles.
//! - `peaks_on_hex_lattices`: the 20 largest 2D peaks (amplitude ≥ `MIN`, default 0.03) of a
//!   sample file `CSV` (columns x, y first; points of the unit square laid out as
//!   [`sample_centroids`] or the sampler does) whose points are level-`LEVEL` tiles, each
//!   with its coordinates in the reciprocal bases of the hex lattices of levels `LEVEL`,
//!   `LEVEL` − 1, … (integers: the peak sits on that lattice's reciprocal lattice).
//!
//! Measured (shuffled default tiling, 10⁶ full-level centroids, `trihex spectrum --json`):
//! mean anisotropy +8.6 dB with K = 1, +6.9 with K = 2, +6.3 with K = 4, and the largest 2D
//! peak 0.064, 0.059, 0.061: random subdivision variants barely touch the peaks. Every large
//! peak sits on the reciprocal lattice of the parents' hex lattice (level − 1), the rest on
//! the grandparents' (level − 2): the structure is the hextile partition, which every rule
//! of every library refines, not the choice of rule.

use std::io::Write;

use super::traverse::Rect;
use super::{
    LibraryKey, Root, RuleLibrary, RuleParams, Tile, Traverser, UniformPlan, library, sample_centroids,
};
use crate::DVec2;
use crate::lattice::Cell;
use crate::seed::splitmix64;

fn env_or<T: std::str::FromStr>(name: &str, default: T) -> T {
    std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

/// Which of `k` libraries subdivides `tile`.
fn variant(tile: &Tile, k: usize) -> usize {
    let (q, r) = (tile.reference.q() as u64, tile.reference.r() as u64);
    let h = splitmix64(u64::from(tile.level) ^ splitmix64(q ^ splitmix64(r)));
    (h % k as u64) as usize
}

#[test]
#[ignore = "measurement: minutes, run by hand"]
fn measure_rule_variants() {
    let k: usize = env_or("K", 2).max(1);
    let count: usize = env_or("COUNT", 1_000_000);
    let out: String = env_or("OUT", "/tmp/variants.csv".to_string());
    let key = LibraryKey { regular: std::env::var("REGULAR").is_ok(), ..LibraryKey::default() };
    let base = library(key).unwrap();
    let mut libs: Vec<RuleLibrary> = vec![base.clone()];
    for i in 1..k {
        let params = RuleParams { seed: key.params().seed ^ splitmix64(i as u64), ..key.params() };
        libs.push(RuleLibrary::generate(&key.hextiling().unwrap(), params).unwrap());
    }
    let root = Root::from_seed(base, 1);
    let plan = UniformPlan::new(base, count).unwrap();
    // Centroids are the same in every library (a shape's centroid is its cells'); bounds
    // radii differ, so a child is entered if any library's bounds meet the region.
    let mut traversers: Vec<Traverser> = libs.iter().map(|l| Traverser::new(l, root)).collect();
    let lo = 0.5 - 0.5 * plan.side;
    let region = Rect::square(DVec2::splat(lo), plan.side).unwrap();
    let mut stack = vec![root.tile()];
    let mut points = Vec::new();
    while let Some(t) = stack.pop() {
        if t.level == plan.level {
            let (c, _) = traversers[0].tile_bounds(&t).unwrap();
            let c = (c - DVec2::splat(lo)) / plan.side;
            if (0.0..1.0).contains(&c.x) && (0.0..1.0).contains(&c.y) {
                points.push(c);
            }
            continue;
        }
        for child in libs[variant(&t, k)].children(&t).unwrap() {
            let meets = traversers.iter_mut().any(|tr| {
                let (c, r) = tr.tile_bounds(&child).unwrap();
                region.meets_disc(c, r)
            });
            if meets {
                stack.push(child);
            }
        }
    }
    if k == 1 {
        // The hand-made walk is the library's own traversal.
        assert_eq!(points.len(), sample_centroids(base, root, count).unwrap().len());
    }
    let mut f = std::io::BufWriter::new(std::fs::File::create(&out).unwrap());
    writeln!(f, "x,y").unwrap();
    for p in &points {
        writeln!(f, "{},{}", p.x, p.y).unwrap();
    }
    eprintln!("{} points of level {} (K = {k}) -> {out}", points.len(), plan.level);
}

#[test]
#[ignore = "measurement: run by hand on a sample file"]
fn peaks_on_hex_lattices() {
    let csv: String = env_or("CSV", String::new());
    let level: u32 = env_or("LEVEL", 5);
    let text = std::fs::read_to_string(&csv).unwrap();
    let points: Vec<DVec2> = text
        .lines()
        .skip(1)
        .map(|l| {
            let mut it = l.split(',').map(|v| v.parse::<f64>().unwrap());
            DVec2::new(it.next().unwrap(), it.next().unwrap())
        })
        .collect();
    let base = library(LibraryKey::default()).unwrap();
    let root = Root::from_seed(base, 1);
    let mut tr = Traverser::new(base, root);
    let shape = root.tile().shape;
    // A lattice translation of level l in unit-square coordinates: the centroid difference
    // of one shape at two reference hexes.
    let bases: Vec<[DVec2; 2]> = (0..4.min(level + 1))
        .map(|j| {
            let mut at = |q, r| {
                tr.tile_bounds(&Tile { level: level - j, shape, reference: Cell::new(q, r) }).unwrap().0
            };
            let o = at(0, 0);
            [at(1, 0) - o, at(0, 1) - o]
        })
        .collect();
    let n = points.len() as f64;
    let min: f64 = env_or("MIN", 0.03);
    let peaks = crate::spectrum::peaks_above(&[&points], min, crate::spectrum::PEAK_K_LO, 3.0 * n.sqrt());
    // FMIN/FMAX: only the peaks in that band of f/√N (e.g. one annulus's).
    let (f_min, f_max): (f64, f64) = (env_or("FMIN", 0.0), env_or("FMAX", 3.0));
    let in_band = |p: &&crate::spectrum::PeakAmplitude| (f_min..=f_max).contains(&p.at_f_over_sqrt_n);
    for p in peaks.iter().filter(in_band).take(20) {
        let coords: Vec<String> =
            bases.iter().map(|[a1, a2]| format!("({:8.3},{:8.3})", p.k.dot(*a1), p.k.dot(*a2))).collect();
        eprintln!("{:.4} at {:.3}·√N: {}", p.amplitude, p.at_f_over_sqrt_n, coords.join(" "));
    }
}

//! Ranks: the order 0..λ−1 of each rule's children, chosen so that for every r the
//! children of rank < r over the whole plane are well spread (ALGORITHM.md §4).
//!
//! # Method: synchronous farthest-point greedy over sample patches
//!
//! Ranks belong to rules (one order per shape), but spread is a property of the plane, where
//! a tile's children sit next to its neighbours' children. So the order is chosen on
//! **patches**: root tiles (one per orientation, class 0, level 0; see
//! [`RankParams::max_parents`]) subdivided [`patch_depth`] levels; the tiles of the last
//! level are the *parents* whose children are ranked, and every occurrence of a shape among
//! them is one sample of its neighbourhood. A parent counts as *interior* when every hex
//! within hex distance 2 of its hexes belongs to a parent of the patch.
//!
//! 1. Rank 0 of every rule: the child whose centroid is nearest the shape's centroid (rank-0
//!    children then spread like the parent tiles).
//! 2. For r = 1..λ−1, shape by shape (decreasing frequency in the patches, then index): give
//!    rank r to the unranked child maximising the mean, over the shape's interior
//!    occurrences, of the distance from that child's centroid to the nearest already ranked
//!    child (rank < r, or rank r of shapes already done in this step) of *any* parent of the
//!    patch. A shape with no interior occurrence uses its rule alone (plain farthest-point
//!    order within the parent). Ties: the lower child index.
//!
//! Distances are between child centroids in level-(k+1) lattice units. Everything is
//! deterministic (no randomness).
//!
//! # Measurement
//!
//! [`rank_spread`] reports, for every r = 1..λ, the minimum and the mean nearest-neighbour
//! distance among the children of rank < r over a patch, in units of the hexagonal-lattice
//! spacing of that density, √(m·λ/r) level-(k+1) units (a perfect hexagonal arrangement
//! scores 1), and the 1 % quantile of the nearest-neighbour distances (robust against the
//! single closest pair of a large patch). [`random_ranks`] gives the control.
//!
//! Measured on the default library (λ = 37, m = 3; 1369 parents of one root, averages over
//! r = 2..37): ranked min 0.412, 1 % quantile 0.550, mean 0.712; three random orders
//! 0.400, 0.401–0.403, 0.618–0.620; at r = 1 (rank 0 alone) 0.729 mean vs 0.564 random, at
//! r = 2 0.630 vs 0.529. Scoring by the mean over occurrences instead of the minimum gave a
//! slightly larger mean (0.730 vs 0.713) but a worse 1 % quantile (0.454 vs 0.550) on a
//! 30-candidate library, hence [`RankScore::Min`].
//! On λ = 7 (343 parents) the ranked orders beat random by 0.06 in mean and 0.08 in min
//! (tested).

use std::collections::{HashMap, HashSet};

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::rules::{RuleLibrary, Tile};
use crate::DVec2;
use crate::lattice::Cell;

/// How a candidate child is scored from its distances to the nearest ranked child over the
/// shape's occurrences (see the [module docs](self) for the measurement behind the default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RankScore {
    /// The smallest distance over the occurrences (max-min farthest point): the best worst
    /// case.
    #[default]
    Min,
    /// The mean distance: a slightly larger mean nearest-neighbour distance, a worse minimum.
    Mean,
}

/// Parameters of the rank ordering.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RankParams {
    /// The score.
    pub score: RankScore,
    /// Most parents over all patches; roots are added (one per orientation, in orientation
    /// order) while the total stays within it (at least one root).
    pub max_parents: usize,
    /// Fewest parents per patch: the depth is the smallest with λ^depth ≥ this.
    pub min_parents_per_patch: usize,
}

impl Default for RankParams {
    fn default() -> Self {
        RankParams { score: RankScore::Min, max_parents: 12_000, min_parents_per_patch: 300 }
    }
}

/// Levels below the root of the patch parents: the smallest d ≥ 1 with λ^d ≥
/// `min_parents_per_patch`.
pub fn patch_depth(lambda: usize, min_parents_per_patch: usize) -> u32 {
    let mut d = 1;
    let mut n = lambda;
    while n < min_parents_per_patch {
        n *= lambda;
        d += 1;
    }
    d
}

/// Parents of one patch with their children's centroids.
struct Patch {
    parents: Vec<Tile>,
    interior: Vec<bool>,
    /// centroids[p][i]: centroid of child i (rule order) of parent p, level-(k+1) units.
    centroids: Vec<Vec<DVec2>>,
}

/// The tiles `depth` levels below `root`.
fn descend(library: &RuleLibrary, root: Tile, depth: u32) -> Vec<Tile> {
    let mut tiles = vec![root];
    for _ in 0..depth {
        tiles = tiles
            .iter()
            .flat_map(|t| library.children(t).expect("shallow patch levels are supported"))
            .collect();
    }
    tiles
}

fn centroid(cells: &[Cell]) -> DVec2 {
    cells.iter().map(|c| c.center()).sum::<DVec2>() / cells.len() as f64
}

fn build_patch(library: &RuleLibrary, root: Tile, depth: u32) -> Patch {
    let parents = descend(library, root, depth);
    let hexes: HashSet<Cell> = parents.iter().flat_map(|t| library.tile_hexes(t)).collect();
    let interior = parents
        .iter()
        .map(|t| {
            library.tile_hexes(t).iter().all(|&h| {
                (-2i64..=2).all(|dq| {
                    (-2i64..=2).all(|dr| (dq + dr).abs() > 2 || hexes.contains(&(h + Cell::new(dq, dr))))
                })
            })
        })
        .collect();
    let centroids = parents
        .iter()
        .map(|t| library.children(t).expect("supported").map(|c| centroid(&library.tile_hexes(&c))).collect())
        .collect();
    Patch { parents, interior, centroids }
}

/// The sample patches of [`RankParams`] (see the [module docs](self)).
fn patches(library: &RuleLibrary, params: &RankParams) -> Vec<Patch> {
    let lambda = library.subdivision().class_count();
    let depth = patch_depth(lambda, params.min_parents_per_patch);
    let per_root = lambda.pow(depth);
    let shapes = library.shapes();
    let class0 = library.subdivision().class_of(Cell::ORIGIN);
    let roots = (params.max_parents / per_root).clamp(1, shapes.polyhexes().len());
    shapes
        .polyhexes()
        .orientations()
        .take(roots)
        .map(|o| {
            build_patch(
                library,
                Tile { level: 0, shape: shapes.id(o, class0), reference: Cell::ORIGIN },
                depth,
            )
        })
        .collect()
}

/// Points in the plane with nearest-neighbour queries (uniform bucket grid).
struct Grid {
    bucket: f64,
    cells: HashMap<(i64, i64), Vec<DVec2>>,
    len: usize,
}

impl Grid {
    fn new(bucket: f64) -> Self {
        Grid { bucket, cells: HashMap::new(), len: 0 }
    }

    fn key(&self, p: DVec2) -> (i64, i64) {
        ((p.x / self.bucket).floor() as i64, (p.y / self.bucket).floor() as i64)
    }

    fn insert(&mut self, p: DVec2) {
        let k = self.key(p);
        self.cells.entry(k).or_default().push(p);
        self.len += 1;
    }

    /// Distance to the nearest stored point (∞ if none), ignoring points closer than
    /// `exclude_within` (used to skip the query point itself).
    fn nearest(&self, p: DVec2, exclude_within: f64) -> f64 {
        if self.len == 0 {
            return f64::INFINITY;
        }
        let (kx, ky) = self.key(p);
        let mut best = f64::INFINITY;
        for ring in 0i64.. {
            // Points in rings ≥ ring are at least (ring − 1)·bucket away.
            if (ring >= 1 && best <= (ring - 1) as f64 * self.bucket) || ring > 4096 {
                break;
            }
            for dx in -ring..=ring {
                for dy in -ring..=ring {
                    if dx.abs() != ring && dy.abs() != ring {
                        continue;
                    }
                    if let Some(v) = self.cells.get(&(kx + dx, ky + dy)) {
                        for q in v {
                            let d = (*q - p).length();
                            if d > exclude_within && d < best {
                                best = d;
                            }
                        }
                    }
                }
            }
        }
        best
    }
}

/// For every rule, the current indices (rule order) of its children in rank order, by the
/// method of the [module docs](self).
pub fn rank_children(library: &RuleLibrary, params: &RankParams) -> Vec<Vec<usize>> {
    let lambda = library.subdivision().class_count();
    let m = library.shapes().polyhexes().cell_count();
    let nshapes = library.shapes().len();
    let rule_centroids: Vec<Vec<DVec2>> = library
        .rules()
        .iter()
        .map(|r| r.children().iter().map(|c| centroid(&library.child_cells(c))).collect())
        .collect();
    let mut order: Vec<Vec<usize>> = library
        .shapes()
        .shapes()
        .iter()
        .zip(&rule_centroids)
        .map(|(shape, cs)| {
            let g = centroid(shape.cells());
            let first = (0..cs.len())
                .min_by(|&a, &b| (cs[a] - g).length().total_cmp(&(cs[b] - g).length()))
                .expect("λ ≥ 1");
            vec![first]
        })
        .collect();
    if lambda == 1 {
        return order;
    }
    let patches = patches(library, params);
    // Occurrences: (patch, parent) of each shape, interior ones only.
    let mut occurrences: Vec<Vec<(usize, usize)>> = vec![Vec::new(); nshapes];
    for (pi, patch) in patches.iter().enumerate() {
        for (p, t) in patch.parents.iter().enumerate() {
            if patch.interior[p] {
                occurrences[t.shape.index()].push((pi, p));
            }
        }
    }
    let mut shape_order: Vec<usize> = (0..nshapes).collect();
    shape_order.sort_by(|&a, &b| occurrences[b].len().cmp(&occurrences[a].len()).then(a.cmp(&b)));
    // Grids of ranked child centroids, bucket ≈ the spacing of rank-< 2 children.
    let bucket = ((m * lambda) as f64).sqrt() / 2.0;
    let mut grids: Vec<Grid> = patches.iter().map(|_| Grid::new(bucket)).collect();
    for (patch, grid) in patches.iter().zip(&mut grids) {
        for (p, t) in patch.parents.iter().enumerate() {
            grid.insert(patch.centroids[p][order[t.shape.index()][0]]);
        }
    }
    let mut ranked = vec![vec![false; lambda]; nshapes];
    for (s, o) in order.iter().enumerate() {
        ranked[s][o[0]] = true;
    }
    for _ in 1..lambda {
        for &s in &shape_order {
            let occ = &occurrences[s];
            let score = |i: usize| -> f64 {
                if occ.is_empty() {
                    // The rule alone.
                    order[s]
                        .iter()
                        .map(|&j| (rule_centroids[s][j] - rule_centroids[s][i]).length())
                        .fold(f64::INFINITY, f64::min)
                } else {
                    let ds = occ.iter().map(|&(pi, p)| grids[pi].nearest(patches[pi].centroids[p][i], -1.0));
                    match params.score {
                        RankScore::Mean => ds.sum::<f64>() / occ.len() as f64,
                        RankScore::Min => ds.fold(f64::INFINITY, f64::min),
                    }
                }
            };
            let mut best = (f64::NEG_INFINITY, usize::MAX);
            for i in (0..lambda).filter(|&i| !ranked[s][i]) {
                let v = score(i);
                if v > best.0 {
                    best = (v, i);
                }
            }
            let i = best.1;
            ranked[s][i] = true;
            order[s].push(i);
            // All occurrences of s in the patches, interior or not, now hold this child.
            for (patch, grid) in patches.iter().zip(&mut grids) {
                for (p, t) in patch.parents.iter().enumerate() {
                    if t.shape.index() == s {
                        grid.insert(patch.centroids[p][i]);
                    }
                }
            }
        }
    }
    order
}

/// A random order of every rule's children (the control of the rank measurement), from
/// `Pcg64Mcg::seed_from_u64(seed)`, rule by rule.
pub fn random_ranks(library: &RuleLibrary, seed: u64) -> Vec<Vec<usize>> {
    let mut rng = Pcg64Mcg::seed_from_u64(seed);
    library
        .rules()
        .iter()
        .map(|r| {
            let mut o: Vec<usize> = (0..r.children().len()).collect();
            o.shuffle(&mut rng);
            o
        })
        .collect()
}

/// Spread of the rank prefixes over a patch (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct RankSpread {
    /// Parents in the patch.
    pub parents: usize,
    /// min_nn[r − 1]: smallest distance between two children of rank < r, r = 1..λ, in units
    /// of √(m·λ/r) level-(k+1) units (the hexagonal spacing of that density).
    pub min_nn: Vec<f64>,
    /// mean_nn[r − 1]: mean nearest-neighbour distance among the children of rank < r, same
    /// units.
    pub mean_nn: Vec<f64>,
    /// low_nn[r − 1]: the 1% quantile of the nearest-neighbour distances, same units.
    pub low_nn: Vec<f64>,
}

impl RankSpread {
    /// Mean of [`RankSpread::min_nn`] over r = 2..λ (r = 1 has one child per parent and does not
    /// depend on the order beyond rank 0).
    pub fn mean_min(&self) -> f64 {
        mean(&self.min_nn[1..])
    }

    /// Mean of [`RankSpread::low_nn`] over r = 2..λ.
    pub fn mean_low(&self) -> f64 {
        mean(&self.low_nn[1..])
    }

    /// Mean of [`RankSpread::mean_nn`] over r = 2..λ.
    pub fn mean_mean(&self) -> f64 {
        mean(&self.mean_nn[1..])
    }
}

fn mean(v: &[f64]) -> f64 {
    if v.is_empty() { f64::NAN } else { v.iter().sum::<f64>() / v.len() as f64 }
}

/// Measures how well the rank prefixes given by `order` (as from [`rank_children`]: current
/// child indices in rank order per rule) spread over the patch of `root` subdivided `depth`
/// levels: the parents are the tiles of that level; only children of interior parents are
/// measured (their neighbours' children all present).
pub fn rank_spread(library: &RuleLibrary, order: &[Vec<usize>], root: Tile, depth: u32) -> RankSpread {
    let lambda = library.subdivision().class_count();
    let m = library.shapes().polyhexes().cell_count();
    let patch = build_patch(library, root, depth);
    let (mut min_nn, mut mean_nn, mut low_nn) = (Vec::new(), Vec::new(), Vec::new());
    for r in 1..=lambda {
        let unit = ((m * lambda) as f64 / r as f64).sqrt();
        let mut grid = Grid::new(unit);
        let mut measured = Vec::new();
        for (p, t) in patch.parents.iter().enumerate() {
            for &i in &order[t.shape.index()][..r] {
                let c = patch.centroids[p][i];
                grid.insert(c);
                if patch.interior[p] {
                    measured.push(c);
                }
            }
        }
        // A child never coincides with another (distinct tiles have distinct centroids), so
        // excluding distance 0 skips only the point itself.
        let d: Vec<f64> = measured.iter().map(|&c| grid.nearest(c, 1e-9)).collect();
        min_nn.push(d.iter().copied().fold(f64::INFINITY, f64::min) / unit);
        mean_nn.push(mean(&d) / unit);
        let mut sorted = d.clone();
        sorted.sort_by(f64::total_cmp);
        low_nn.push(sorted[sorted.len() / 100] / unit);
    }
    RankSpread { parents: patch.parents.len(), min_nn, mean_nn, low_nn }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lattice::Subdivision;
    use crate::tiling::rules::RuleParams;
    use crate::tiling::rules::tests::{hextiles, small_library};

    fn identity(library: &RuleLibrary) -> Vec<Vec<usize>> {
        library.rules().iter().map(|r| (0..r.children().len()).collect()).collect()
    }

    fn root(library: &RuleLibrary) -> Tile {
        Tile { level: 0, shape: library.shapes().id_from_index(5).unwrap(), reference: Cell::ORIGIN }
    }

    /// Ranked prefixes are better spread than random orders (the control, 4 seeds) and than
    /// the unranked reference-cell order, on a patch of 343 parents (λ = 7, m = 3). Measured:
    /// mean NN 0.716 vs 0.651–0.660 random; mean min NN 0.541 vs 0.454–0.464.
    #[test]
    fn ranked_prefixes_spread_better_than_random() {
        let lib = small_library();
        let depth = patch_depth(7, 300);
        assert_eq!(depth, 3);
        let ranked = rank_spread(lib, &identity(lib), root(lib), depth);
        assert_eq!(ranked.parents, 343);
        assert_eq!(ranked.min_nn.len(), 7);
        let (mut best_mean, mut best_min) = (0.0f64, 0.0f64);
        for seed in 0..4 {
            let r = rank_spread(lib, &random_ranks(lib, seed), root(lib), depth);
            best_mean = best_mean.max(r.mean_mean());
            best_min = best_min.max(r.mean_min());
        }
        assert!(ranked.mean_mean() > best_mean + 0.03, "{} vs {best_mean}", ranked.mean_mean());
        assert!(ranked.mean_min() > best_min + 0.03, "{} vs {best_min}", ranked.mean_min());
        // The reference-cell order (children sorted by cell) is worse still.
        let unranked =
            RuleLibrary::generate(lib.hextiles(), RuleParams { ranks: None, ..*lib.params() }).unwrap();
        let by_cell = rank_spread(&unranked, &identity(&unranked), root(&unranked), depth);
        assert!(ranked.mean_mean() > by_cell.mean_mean() + 0.05, "{}", by_cell.mean_mean());
        // All children (r = λ) do not depend on the order.
        let any = rank_spread(lib, &random_ranks(lib, 9), root(lib), depth);
        assert!((any.mean_nn[6] - ranked.mean_nn[6]).abs() < 1e-12);
    }

    #[test]
    fn rank_zero_is_nearest_the_shape_centroid() {
        let lib = small_library();
        for rule in lib.rules() {
            let g = centroid(lib.shapes().get(rule.shape()).cells());
            let d: Vec<f64> =
                rule.children().iter().map(|c| (centroid(&lib.child_cells(c)) - g).length()).collect();
            assert!(d.iter().all(|&x| x >= d[0] - 1e-12), "{}", rule.shape());
        }
        let order = rank_children(lib, &RankParams::default());
        assert_eq!(order, rank_children(lib, &RankParams::default()), "deterministic");
        assert!(order.iter().all(|o| {
            let mut s = o.clone();
            s.sort();
            s == (0..7).collect::<Vec<_>>()
        }));
    }

    #[test]
    fn patch_depths() {
        assert_eq!(patch_depth(7, 300), 3);
        assert_eq!(patch_depth(37, 300), 2);
        assert_eq!(patch_depth(61, 61), 1);
        assert_eq!(patch_depth(19, 1), 1);
    }

    /// The default library's rank spread against random orders, printed:
    /// `cargo test --release -p trihex --lib -- default_rank_spread --ignored --nocapture`.
    #[test]
    #[ignore]
    fn default_rank_spread() {
        let t = std::time::Instant::now();
        let lib = RuleLibrary::generate(&hextiles(Subdivision::DEFAULT), RuleParams::default()).unwrap();
        println!("generated in {:?}", t.elapsed());
        let depth = patch_depth(37, 1000);
        let ranked = rank_spread(&lib, &identity(&lib), root(&lib), depth);
        let show = |n: &str, sp: &RankSpread| {
            println!(
                "{n}: mean over r = 2..λ: min NN {:.3}, 1% NN {:.3}, mean NN {:.3}",
                sp.mean_min(),
                sp.mean_low(),
                sp.mean_mean()
            )
        };
        println!("patch: {} parents", ranked.parents);
        show("ranked", &ranked);
        let random: Vec<RankSpread> =
            (0..3).map(|seed| rank_spread(&lib, &random_ranks(&lib, seed), root(&lib), depth)).collect();
        for (seed, r) in random.iter().enumerate() {
            show(&format!("random {seed}"), r);
        }
        for r in [1, 2, 3, 4, 6, 9, 12, 18, 24, 30, 37] {
            println!(
                "  r = {r:2}: ranked min {:.3} 1% {:.3} mean {:.3} | random min {:.3} 1% {:.3} mean {:.3}",
                ranked.min_nn[r - 1],
                ranked.low_nn[r - 1],
                ranked.mean_nn[r - 1],
                random[0].min_nn[r - 1],
                random[0].low_nn[r - 1],
                random[0].mean_nn[r - 1]
            );
        }
    }
}

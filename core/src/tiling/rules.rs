//! Subdivision rules: how a tile of level k splits into λ tiles of level k + 1
//! (ALGORITHM.md §4, supplement §2).
//!
//! A **tile** of level k is a polyhex of m level-k hexes; it covers its irregular shape
//! ([`ShapeSet`]): m·λ level-(k+1) cells. Its **rule** partitions those cells into λ
//! level-(k+1) polyhexes, its **children**; each child has its own orientation and reference
//! cell, hence its own shape ([`ShapeSet::classify`]), so the rules form a closed
//! substitution system with orientations × λ prototiles (407 for m = 3, λ = 37). Every tile
//! covers m·λ^{−k} level-0 hex areas at every resolution.
//!
//! # Generation
//!
//! For every shape, in parallel (rayon) with an RNG seeded from (seed, shape index) only
//! ([`shape_seed`]), so the result does not depend on the thread count:
//!
//! 1. [`RuleParams::candidates`] distinct valid partitions by discrete CCVT label swapping
//!    with the coset penalty ([`super::partition`]); m = 1 has the single trivial one. A
//!    shape no polyhexes can tile is reported ([`RuleError::Untileable`]): this happens for
//!    λ = 7 with the default modifier pattern for m = 3 and 4 (42 of 77 and 196 of 308
//!    shapes, proven by exhaustive search), never for λ ≥ 19.
//! 2. A global selection of one candidate per shape (the balance criterion below).
//! 3. Ranks: the children reordered so that every rank prefix is well spread
//!    ([`super::ranks`]).
//!
//! # Balance criterion (selection)
//!
//! The tiling's centroids show a spectral shell at every reciprocal vector of the finest cell
//! lattice (|k| ≈ 1.86√N and ≈ 3.22√N for m = 3) whose amplitude is |Σ_c g_c·χ(c)|, g_c the
//! fraction of tiles whose centroid lies in coset c of (1/m)·L/L and χ the characters of
//! Z_m² ([`super::polyhex`]). By Parseval the mean square over all characters χ ≠ 1 is
//! m²·Σ_c g_c² − 1, so the shells are lowest when g is uniform over the reachable cosets
//! (for m = 3 all 9 are reachable: the 3 straight trihexes share the lattice coset, each
//! triangle and each bent trihex has its own; uniform *orientations* would leave
//! 2/11 ≈ 0.18 on both shells). The selection minimises
//!
//! J = Σ_c (g_c − 1/|R|)² + Σ_o (f_o − g_{c(o)}/n_{c(o)})² + μ·Σ_s w_s·J_s
//!
//! where f_o is the fraction of orientation o among the children of a stationary population
//! of parents (w_s: the substitution's stationary shape frequencies, the Perron eigenvector of
//! the shape-to-child-shape count matrix, by power iteration, [`stationary_frequencies`]),
//! g_c = Σ_{o ∈ c} f_o, R the reachable cosets, n_c the orientations in coset c, and J_s the
//! same two terms for the children of rule s alone (each parent as balanced as it can be, so
//! the balance also holds locally). The first term balances cosets (the spectrum), the second
//! orientations within a coset (diversity: all configurations occur), μ =
//! [`SelectionParams::local_weight`]. Minimised by coordinate descent (each shape in turn
//! takes its best candidate, until no change), with w recomputed between rounds; the best
//! selection by J under its own stationary frequencies is kept.
//!
//! Measured for λ = 37, m = 3, 100 candidates ([`Balance::max_shell_amplitude`], the shell
//! height predicted for an infinite stationary tiling): plain CCVT (β = 0), first candidate:
//! 0.456 (49 % triangles where coset balance wants 22 %); β = 8, first candidate: 0.081;
//! β = 8 and the selection (the default): 0.006. The measured centroid spectra of level-3
//! tiles (N ≈ 3440, 4 roots, `centroid_spectrum_probe`) agree where the shell rises above the
//! noise: 0.458 and 0.083 on the 3.1–3.35√N band; the default shows 0.052 on the 1.75–1.97√N
//! band and 0.073 on 3.1–3.35√N (noise level), against 0.121 and 0.458 for plain CCVT.

use std::collections::HashMap;

use rand::SeedableRng;
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::partition::{CcvtParams, NoPartition, Partition, Region};
use super::polyhex::{IrregularPolyhex, Polyhexes, ShapeId, ShapeSet};
use super::ranks::{RankParams, rank_children};
use super::{Hextiling, RegionDefect, TilingError, region_defect};
use crate::lattice::{Cell, LatticeError, Subdivision};
use crate::seed::splitmix64;

/// Errors of the rule layer; each carries the offending value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum RuleError {
    /// An error of the tiling layer.
    #[error(transparent)]
    Tiling(#[from] TilingError),
    /// An error of the lattice layer (level or coordinate limits).
    #[error(transparent)]
    Lattice(#[from] LatticeError),
    /// Polyhex size m out of range.
    #[error("polyhex size m = {m} is not supported (1..={max})", max = super::polyhex::MAX_POLYHEX_CELLS)]
    PolyhexSize {
        /// The requested m.
        m: u32,
    },
    /// At least one candidate per shape is needed.
    #[error("{0} candidates per shape requested; at least 1 is needed")]
    CandidateCount(usize),
    /// The search found no valid partition of a shape within its budget.
    #[error("no valid partition of {shape} found (search budget exhausted)")]
    NoPartition {
        /// The shape.
        shape: ShapeId,
    },
    /// A shape that no set of polyhexes tiles (proven by exhaustive search): this
    /// hextiling and polyhex size cannot make a substitution system (e.g. λ = 7 with every
    /// class shuffled by ("10", "10", "10"), for m = 3 and 4).
    #[error("{shape} cannot be tiled by polyhexes (exhaustive search)")]
    Untileable {
        /// The shape.
        shape: ShapeId,
    },
    /// A rule that does not partition its shape into λ polyhexes of m cells.
    #[error("the rule of {shape} is invalid: {defect}")]
    InvalidRule {
        /// The shape whose rule is wrong.
        shape: ShapeId,
        /// What is wrong.
        defect: RuleDefect,
    },
}

/// Why a rule is not a partition of its shape into λ polyhexes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RuleDefect {
    /// Not λ children.
    ChildCount {
        /// Children found.
        children: usize,
        /// λ.
        expected: usize,
    },
    /// A child without m cells.
    ChildSize {
        /// The child index (rank).
        child: usize,
        /// Its cell count.
        cells: usize,
    },
    /// A child whose cells are not 6-connected (or repeat a cell).
    ChildShape {
        /// The child index (rank).
        child: usize,
        /// The defect of its cells.
        defect: RegionDefect,
    },
    /// A cell outside the parent's shape.
    Outside {
        /// The child index.
        child: usize,
        /// The cell (level-(k+1) offset from α·reference).
        cell: Cell,
    },
    /// A cell of the shape in two children.
    Overlap {
        /// The cell.
        cell: Cell,
    },
    /// A cell of the shape in no child.
    Uncovered {
        /// The cell.
        cell: Cell,
    },
    /// A child whose stored shape id is not the one its cells give.
    WrongChildShape {
        /// The child index.
        child: usize,
        /// The stored id.
        stored: ShapeId,
        /// What its cells give, if they are a polyhex.
        actual: Option<ShapeId>,
    },
}

impl std::fmt::Display for RuleDefect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RuleDefect::ChildCount { children, expected } => {
                write!(f, "{children} children instead of {expected}")
            }
            RuleDefect::ChildSize { child, cells } => write!(f, "child {child} has {cells} cells"),
            RuleDefect::ChildShape { child, defect } => write!(f, "child {child}: {defect}"),
            RuleDefect::Outside { child, cell } => {
                write!(f, "child {child} has cell {cell} outside the shape")
            }
            RuleDefect::Overlap { cell } => write!(f, "cell {cell} is in two children"),
            RuleDefect::Uncovered { cell } => write!(f, "cell {cell} is in no child"),
            RuleDefect::WrongChildShape { child, stored, actual } => {
                write!(f, "child {child} is stored as {stored} but its cells give {actual:?}")
            }
        }
    }
}

/// `None` if `children` (cell lists) partition `shape_cells` into `count` 6-connected
/// groups of `m` cells each, else the first defect found.
pub fn partition_defect(
    shape_cells: &[Cell],
    children: &[Vec<Cell>],
    count: usize,
    m: usize,
) -> Option<RuleDefect> {
    if children.len() != count {
        return Some(RuleDefect::ChildCount { children: children.len(), expected: count });
    }
    let mut owner: HashMap<Cell, Option<usize>> = shape_cells.iter().map(|&c| (c, None)).collect();
    for (i, cells) in children.iter().enumerate() {
        if cells.len() != m {
            return Some(RuleDefect::ChildSize { child: i, cells: cells.len() });
        }
        if let Some(defect) = region_defect(cells).filter(|d| !matches!(d, RegionDefect::Holes { .. })) {
            return Some(RuleDefect::ChildShape { child: i, defect });
        }
        for &c in cells {
            match owner.get_mut(&c) {
                None => return Some(RuleDefect::Outside { child: i, cell: c }),
                Some(Some(_)) => return Some(RuleDefect::Overlap { cell: c }),
                Some(slot) => *slot = Some(i),
            }
        }
    }
    let mut missing: Vec<Cell> = owner.iter().filter(|(_, o)| o.is_none()).map(|(&c, _)| c).collect();
    missing.sort_unstable();
    missing.first().map(|&cell| RuleDefect::Uncovered { cell })
}

/// Parameters of the candidate selection.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelectionParams {
    /// μ, the weight of the per-rule balance term (see the [module docs](self)).
    pub local_weight: f64,
    /// Rounds of (stationary frequencies, coordinate descent).
    pub rounds: u32,
    /// Most coordinate-descent passes per round.
    pub passes: u32,
}

impl Default for SelectionParams {
    fn default() -> Self {
        SelectionParams { local_weight: 0.1, rounds: 6, passes: 20 }
    }
}

/// How a rule library is generated.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RuleParams {
    /// Polyhex size m (1..=4; 3: trihexes).
    pub cells_per_tile: u32,
    /// Distinct valid candidates per shape (100 in the supplement).
    pub candidates: usize,
    /// Seed of every random choice.
    pub seed: u64,
    /// The label-swapping search.
    pub ccvt: CcvtParams,
    /// The candidate selection; `None` keeps each shape's first candidate (a control).
    pub selection: Option<SelectionParams>,
    /// How to order the children by rank ([`super::ranks`]); `None` keeps them in the order
    /// of their reference cells (a control).
    pub ranks: Option<RankParams>,
}

impl Default for RuleParams {
    fn default() -> Self {
        RuleParams {
            cells_per_tile: 3,
            candidates: 100,
            seed: 0x7269_6c65,
            ccvt: CcvtParams::default(),
            selection: Some(SelectionParams::default()),
            ranks: Some(RankParams::default()),
        }
    }
}

/// One child of a rule: a level-(k+1) polyhex inside its parent's shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Child {
    /// Its shape (orientation and class of its reference cell).
    pub shape: ShapeId,
    /// Its reference cell, as a level-(k+1) offset from α·(parent's reference hex).
    pub reference: Cell,
}

/// The rule of one shape: its λ children in rank order (index = rank).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Rule {
    shape: ShapeId,
    children: Vec<Child>,
    /// m·E of the chosen partition (CCVT energy, level-(k+1) lattice units²).
    energy: u64,
}

impl Rule {
    /// The shape this rule subdivides.
    pub fn shape(&self) -> ShapeId {
        self.shape
    }

    /// The children, index = rank.
    pub fn children(&self) -> &[Child] {
        &self.children
    }

    /// m·E of the partition (see [`super::partition`]).
    pub fn energy(&self) -> u64 {
        self.energy
    }
}

/// A tile: a polyhex of m level-`level` hexes, identified by its shape and reference hex.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Tile {
    /// Its level k.
    pub level: u32,
    /// Its shape.
    pub shape: ShapeId,
    /// Its reference hex (level-k cell).
    pub reference: Cell,
}

/// The complete set of rules of one hextiling and polyhex size.
#[derive(Clone, Debug, PartialEq)]
pub struct RuleLibrary {
    params: RuleParams,
    hextiles: Hextiling,
    shapes: ShapeSet,
    rules: Vec<Rule>,
}

/// Per-shape RNG seed: splitmix64 of seed ⊕ splitmix64(shape index + 1).
pub fn shape_seed(seed: u64, shape: usize) -> u64 {
    splitmix64(seed ^ splitmix64(shape as u64 + 1))
}

/// One candidate partition of a shape, reduced to what selection and rules need.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// The children (reference order).
    pub children: Vec<Child>,
    /// m·E.
    pub energy: u64,
}

/// The valid candidate partitions of every shape, in shape order.
#[derive(Clone, Debug)]
pub struct CandidateSet {
    /// `candidates[s]`: the candidates of shape s, in the order found.
    pub candidates: Vec<Vec<Candidate>>,
}

fn candidate_from(shape: &IrregularPolyhex, set: &ShapeSet, p: &Partition) -> Candidate {
    let mut children: Vec<Child> = p
        .groups()
        .iter()
        .map(|g| {
            let cells: Vec<Cell> = g.iter().map(|&i| shape.cells()[i]).collect();
            let (shape, reference) = set.classify(&cells).expect("a valid partition has polyhex groups");
            Child { shape, reference }
        })
        .collect();
    children.sort_unstable_by_key(|c| c.reference);
    Candidate { children, energy: p.energy }
}

/// Generates the candidates of every shape (step 1 of the [module docs](self)).
pub fn generate_candidates(set: &ShapeSet, params: &RuleParams) -> Result<CandidateSet, RuleError> {
    if params.candidates == 0 {
        return Err(RuleError::CandidateCount(0));
    }
    let m = set.polyhexes().cell_count();
    let candidates: Result<Vec<Vec<Candidate>>, RuleError> = set
        .shapes()
        .par_iter()
        .map(|shape| {
            let region = Region::new(shape.cells());
            if m == 1 {
                let labels = (0..shape.cells().len() as u16).collect();
                return Ok(vec![candidate_from(shape, set, &Partition { labels, energy: 0 })]);
            }
            let mut rng = Pcg64Mcg::seed_from_u64(shape_seed(params.seed, shape.id().index()));
            let attempts = 3 * params.candidates + 20;
            let found = region
                .distinct_partitions(m, params.candidates, attempts, &params.ccvt, &mut rng)
                .map_err(|e| match e {
                    NoPartition::Untileable => RuleError::Untileable { shape: shape.id() },
                    NoPartition::GaveUp => RuleError::NoPartition { shape: shape.id() },
                })?;
            Ok(found.iter().map(|p| candidate_from(shape, set, p)).collect())
        })
        .collect();
    Ok(CandidateSet { candidates: candidates? })
}

/// Balance measures of a rule library (see the [module docs](self)).
#[derive(Clone, Debug, PartialEq)]
pub struct Balance {
    /// Stationary frequency of each shape (sums to 1).
    pub shape_frequency: Vec<f64>,
    /// Stationary frequency of each orientation (sums to 1).
    pub orientation_frequency: Vec<f64>,
    /// Stationary frequency of each centroid coset (index Σq mod m + m·(Σr mod m)).
    pub coset_frequency: Vec<f64>,
    /// Largest |Σ_c g_c·χ(c)| over the characters χ ≠ 1 of Z_m²: the predicted height of the
    /// centroid spectrum's shells at the reciprocal vectors of the finest cell lattice that are
    /// not in m times that reciprocal lattice (those always have amplitude 1, but lie beyond
    /// 3√N for m ≥ 2), for an infinite stationary tiling (DC = 1). For m = 1 there is no such
    /// character: the centroids are the cell lattice itself and the value is 1. The optimum
    /// is 0 for m = 3, 4 (every coset reachable) and 1/3 for m = 2 (dominoes reach 3 of the 4
    /// cosets).
    pub max_shell_amplitude: f64,
    /// The selection objective J with the stationary frequencies.
    pub objective: f64,
}

/// The terms of the selection objective for one orientation histogram (fractions).
struct Objective<'a> {
    polyhexes: &'a Polyhexes,
    /// Coset of each orientation.
    coset: Vec<usize>,
    /// Orientations per coset.
    per_coset: Vec<usize>,
    reachable: usize,
}

impl<'a> Objective<'a> {
    fn new(polyhexes: &'a Polyhexes) -> Self {
        let m = polyhexes.cell_count();
        let coset: Vec<usize> = polyhexes.orientations().map(|o| polyhexes.coset_index(o)).collect();
        let mut per_coset = vec![0; m * m];
        for &c in &coset {
            per_coset[c] += 1;
        }
        let reachable = per_coset.iter().filter(|&&n| n > 0).count();
        Objective { polyhexes, coset, per_coset, reachable }
    }

    /// Σ_c (g_c − 1/|R|)² + Σ_o (f_o − g_c(o)/n_c(o))² of orientation fractions f.
    fn value(&self, f: &[f64]) -> f64 {
        let g = self.cosets(f);
        let target = 1.0 / self.reachable as f64;
        let a: f64 =
            g.iter().zip(&self.per_coset).filter(|(_, n)| **n > 0).map(|(x, _)| (x - target).powi(2)).sum();
        let b: f64 =
            f.iter().zip(&self.coset).map(|(x, &c)| (x - g[c] / self.per_coset[c] as f64).powi(2)).sum();
        a + b
    }

    fn cosets(&self, f: &[f64]) -> Vec<f64> {
        let mut g = vec![0.0; self.per_coset.len()];
        for (x, &c) in f.iter().zip(&self.coset) {
            g[c] += x;
        }
        g
    }

    fn max_shell(&self, g: &[f64]) -> f64 {
        let m = self.polyhexes.cell_count();
        if m == 1 {
            return 1.0;
        }
        let mut best: f64 = 0.0;
        for a in 0..m {
            for b in 0..m {
                if a == 0 && b == 0 {
                    continue;
                }
                let (mut re, mut im) = (0.0, 0.0);
                for sq in 0..m {
                    for sr in 0..m {
                        let phase = -2.0 * std::f64::consts::PI * ((a * sq + b * sr) % m) as f64 / m as f64;
                        re += g[sq + m * sr] * phase.cos();
                        im += g[sq + m * sr] * phase.sin();
                    }
                }
                best = best.max((re * re + im * im).sqrt());
            }
        }
        best
    }
}

/// Orientation histogram (counts) of a list of children.
fn histogram(children: &[Child], lambda: usize, orientations: usize) -> Vec<f64> {
    let mut h = vec![0.0; orientations];
    for c in children {
        h[c.shape.index() / lambda] += 1.0;
    }
    h
}

/// Stationary shape frequencies of the substitution whose rule for shape s has children
/// `children(s)`: the left Perron vector of the count matrix, by power iteration of the lazy
/// chain w ← (w + w·M/λ)/2 from the uniform vector (same fixed point, always convergent),
/// until the L1 change is below 1e-13 or 100 000 steps.
pub fn stationary_frequencies<'a>(
    count: usize,
    lambda: usize,
    children: impl Fn(usize) -> &'a [Child],
) -> Vec<f64> {
    let mut w = vec![1.0 / count as f64; count];
    let inv = 1.0 / lambda as f64;
    for _ in 0..100_000 {
        let mut next: Vec<f64> = w.iter().map(|x| 0.5 * x).collect();
        for (s, &ws) in w.iter().enumerate() {
            for c in children(s) {
                next[c.shape.index()] += 0.5 * ws * inv;
            }
        }
        let total: f64 = next.iter().sum();
        next.iter_mut().for_each(|x| *x /= total);
        let change: f64 = next.iter().zip(&w).map(|(a, b)| (a - b).abs()).sum();
        w = next;
        if change < 1e-13 {
            break;
        }
    }
    w
}

/// Selects one candidate per shape (step 2 of the [module docs](self)); returns the index of
/// the chosen candidate of each shape.
pub fn select_candidates(set: &ShapeSet, candidates: &CandidateSet, params: &SelectionParams) -> Vec<usize> {
    let lambda = set.subdivision().class_count();
    let p = set.polyhexes();
    let k = p.len();
    let obj = Objective::new(p);
    let hists: Vec<Vec<Vec<f64>>> = candidates
        .candidates
        .iter()
        .map(|cs| {
            cs.iter()
                .map(|c| histogram(&c.children, lambda, k).iter().map(|x| x / lambda as f64).collect())
                .collect()
        })
        .collect();
    let local: Vec<Vec<f64>> = hists.iter().map(|hs| hs.iter().map(|h| obj.value(h)).collect()).collect();
    // Start: each shape's own most balanced candidate (ties: lower energy, then first).
    let mut chosen: Vec<usize> = local
        .iter()
        .zip(&candidates.candidates)
        .map(|(l, cs)| {
            (0..cs.len())
                .min_by(|&a, &b| l[a].total_cmp(&l[b]).then(cs[a].energy.cmp(&cs[b].energy)))
                .expect("at least one candidate")
        })
        .collect();
    let true_objective = |chosen: &[usize]| -> f64 {
        let w = stationary_frequencies(set.len(), lambda, |s| &candidates.candidates[s][chosen[s]].children);
        total_objective(&obj, &w, chosen, &hists, &local, params.local_weight)
    };
    let mut best = (true_objective(&chosen), chosen.clone());
    for _ in 0..params.rounds {
        let w = stationary_frequencies(set.len(), lambda, |s| &candidates.candidates[s][chosen[s]].children);
        let mut f = vec![0.0; k];
        for (s, &c) in chosen.iter().enumerate() {
            for (x, h) in f.iter_mut().zip(&hists[s][c]) {
                *x += w[s] * h;
            }
        }
        // Shapes by decreasing weight, index for ties.
        let mut order: Vec<usize> = (0..set.len()).collect();
        order.sort_by(|&a, &b| w[b].total_cmp(&w[a]).then(a.cmp(&b)));
        for _ in 0..params.passes {
            let mut changed = false;
            for &s in &order {
                let old = chosen[s];
                let mut trial = f.clone();
                let mut best_c = (f64::INFINITY, old);
                for c in 0..hists[s].len() {
                    for (t, (x, (hn, ho))) in
                        trial.iter_mut().zip(f.iter().zip(hists[s][c].iter().zip(&hists[s][old])))
                    {
                        *t = x + w[s] * (hn - ho);
                    }
                    let v = obj.value(&trial) + params.local_weight * w[s] * local[s][c];
                    let v_tie = if c == old { v - 1e-15 } else { v };
                    if v_tie < best_c.0 {
                        best_c = (v_tie, c);
                    }
                }
                if best_c.1 != old {
                    let c = best_c.1;
                    for (x, (hn, ho)) in f.iter_mut().zip(hists[s][c].iter().zip(&hists[s][old])) {
                        *x += w[s] * (hn - ho);
                    }
                    chosen[s] = c;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        let v = true_objective(&chosen);
        if v < best.0 {
            best = (v, chosen.clone());
        }
    }
    best.1
}

fn total_objective(
    obj: &Objective<'_>,
    w: &[f64],
    chosen: &[usize],
    hists: &[Vec<Vec<f64>>],
    local: &[Vec<f64>],
    mu: f64,
) -> f64 {
    let mut f = vec![0.0; obj.coset.len()];
    let mut loc = 0.0;
    for (s, &c) in chosen.iter().enumerate() {
        for (x, h) in f.iter_mut().zip(&hists[s][c]) {
            *x += w[s] * h;
        }
        loc += w[s] * local[s][c];
    }
    obj.value(&f) + mu * loc
}

impl RuleLibrary {
    /// Generates the rules of `hextiles` for polyhexes of `params.cells_per_tile` cells
    /// (see the [module docs](self)), then checks them ([`RuleLibrary::validate`]).
    pub fn generate(hextiles: &Hextiling, params: RuleParams) -> Result<RuleLibrary, RuleError> {
        let shapes = ShapeSet::new(hextiles, Polyhexes::new(params.cells_per_tile)?);
        let candidates = generate_candidates(&shapes, &params)?;
        let chosen = match &params.selection {
            Some(sel) => select_candidates(&shapes, &candidates, sel),
            None => vec![0; shapes.len()],
        };
        let rules = candidates
            .candidates
            .into_iter()
            .zip(chosen)
            .enumerate()
            .map(|(s, (mut cs, c))| {
                let cand = cs.swap_remove(c);
                Rule {
                    shape: shapes.id_from_index(s).expect("in range"),
                    children: cand.children,
                    energy: cand.energy,
                }
            })
            .collect();
        let mut library = RuleLibrary { params, hextiles: hextiles.clone(), shapes, rules };
        if let Some(rank_params) = &params.ranks {
            let order = rank_children(&library, rank_params);
            library.reorder(&order);
        }
        library.validate()?;
        Ok(library)
    }

    /// Builds a library from given rules (children in rank order), checked by
    /// [`RuleLibrary::validate`].
    pub fn from_rules(
        hextiles: &Hextiling,
        params: RuleParams,
        rules: Vec<Vec<Child>>,
    ) -> Result<RuleLibrary, RuleError> {
        let library = RuleLibrary::from_trusted_rules(hextiles, params, rules)?;
        library.validate()?;
        Ok(library)
    }

    /// [`RuleLibrary::from_rules`] without [`RuleLibrary::validate`]: only for the rule files
    /// embedded in this build ([`super::shipped`]), which the tests validate in full and whose
    /// checksum is verified on decoding. Rules that do not validate make a library that may
    /// panic when walked.
    pub(crate) fn from_trusted_rules(
        hextiles: &Hextiling,
        params: RuleParams,
        rules: Vec<Vec<Child>>,
    ) -> Result<RuleLibrary, RuleError> {
        let shapes = ShapeSet::new(hextiles, Polyhexes::new(params.cells_per_tile)?);
        let rules = rules
            .into_iter()
            .enumerate()
            .map(|(s, children)| {
                let shape = shapes.id_from_index(s).unwrap_or(ShapeId::from_index_unchecked(s));
                let energy = child_energy(&shapes, &children);
                Rule { shape, children, energy }
            })
            .collect();
        Ok(RuleLibrary { params, hextiles: hextiles.clone(), shapes, rules })
    }

    /// Reorders every rule's children: `order[s][r]` is the current index of the child that
    /// gets rank r in rule s.
    pub(crate) fn reorder(&mut self, order: &[Vec<usize>]) {
        for (rule, ord) in self.rules.iter_mut().zip(order) {
            rule.children = ord.iter().map(|&i| rule.children[i]).collect();
        }
    }

    /// The parameters it was generated with.
    pub fn params(&self) -> &RuleParams {
        &self.params
    }

    /// The hextiling it subdivides.
    pub fn hextiles(&self) -> &Hextiling {
        &self.hextiles
    }

    /// The subdivision.
    pub fn subdivision(&self) -> Subdivision {
        self.hextiles.subdivision()
    }

    /// The shapes (prototiles).
    pub fn shapes(&self) -> &ShapeSet {
        &self.shapes
    }

    /// The rules, index = shape index.
    pub fn rules(&self) -> &[Rule] {
        &self.rules
    }

    /// The rule of `shape`.
    ///
    /// # Panics
    /// If `shape` belongs to another library.
    pub fn rule(&self, shape: ShapeId) -> &Rule {
        &self.rules[shape.index()]
    }

    /// The level-(k+1) cells of child `child` of a tile whose reference hex is at the origin
    /// (offsets from α·reference).
    pub fn child_cells(&self, child: &Child) -> Vec<Cell> {
        let o = self.shapes.get(child.shape).orientation();
        self.shapes.polyhexes().cells(o).iter().map(|&c| child.reference + c).collect()
    }

    /// The m level-k hexes of a tile.
    pub fn tile_hexes(&self, tile: &Tile) -> Vec<Cell> {
        let o = self.shapes.get(tile.shape).orientation();
        self.shapes.polyhexes().cells(o).iter().map(|&c| tile.reference + c).collect()
    }

    /// The λ children of `tile`, in rank order, or [`LatticeError::LevelTooDeep`] /
    /// [`LatticeError::BeyondLevelLimit`] when level + 1 is not supported.
    pub fn children(&self, tile: &Tile) -> Result<impl ExactSizeIterator<Item = Tile> + '_, RuleError> {
        let s = self.subdivision();
        s.check_level(tile.level + 1)?;
        let base = s.scaled(tile.reference)?;
        let level = tile.level + 1;
        Ok(self.rule(tile.shape).children.iter().map(move |c| Tile {
            level,
            shape: c.shape,
            reference: base + c.reference,
        }))
    }

    /// Checks every rule: λ children of m cells each, 6-connected, covering the shape's m·λ
    /// cells exactly once, each child's stored shape equal to the one its cells give (so the
    /// substitution is closed); one rule per shape. Errors: [`RuleError::InvalidRule`].
    pub fn validate(&self) -> Result<RulesReport, RuleError> {
        let lambda = self.subdivision().class_count();
        let m = self.shapes.polyhexes().cell_count();
        if self.rules.len() != self.shapes.len() {
            let shape = ShapeId::from_index_unchecked(self.rules.len().min(self.shapes.len()));
            return Err(RuleError::InvalidRule {
                shape,
                defect: RuleDefect::ChildCount { children: self.rules.len(), expected: self.shapes.len() },
            });
        }
        let mut children = 0;
        for (s, rule) in self.rules.iter().enumerate() {
            let shape = self.shapes.get(self.shapes.id_from_index(s).expect("in range"));
            let invalid = |defect| RuleError::InvalidRule { shape: shape.id(), defect };
            if rule.shape != shape.id() {
                return Err(invalid(RuleDefect::WrongChildShape {
                    child: usize::MAX,
                    stored: rule.shape,
                    actual: Some(shape.id()),
                }));
            }
            let mut cells = Vec::with_capacity(rule.children.len());
            for (i, c) in rule.children.iter().enumerate() {
                if c.shape.index() >= self.shapes.len() {
                    return Err(invalid(RuleDefect::WrongChildShape {
                        child: i,
                        stored: c.shape,
                        actual: None,
                    }));
                }
                cells.push(self.child_cells(c));
            }
            if let Some(d) = partition_defect(shape.cells(), &cells, lambda, m) {
                return Err(invalid(d));
            }
            for (i, (c, cells)) in rule.children.iter().zip(&cells).enumerate() {
                let actual = self.shapes.classify(cells);
                if actual != Some((c.shape, c.reference)) {
                    return Err(invalid(RuleDefect::WrongChildShape {
                        child: i,
                        stored: c.shape,
                        actual: actual.map(|a| a.0),
                    }));
                }
            }
            children += rule.children.len();
        }
        Ok(RulesReport { rules: self.rules.len(), children })
    }

    /// Balance measures with the stationary frequencies (see the [module docs](self)).
    pub fn balance(&self) -> Balance {
        let lambda = self.subdivision().class_count();
        let p = self.shapes.polyhexes();
        let obj = Objective::new(p);
        let w = stationary_frequencies(self.shapes.len(), lambda, |s| &self.rules[s].children);
        let mut f = vec![0.0; p.len()];
        let mut loc = 0.0;
        for (s, rule) in self.rules.iter().enumerate() {
            f[s / lambda] += w[s];
            let h: Vec<f64> =
                histogram(&rule.children, lambda, p.len()).iter().map(|x| x / lambda as f64).collect();
            loc += w[s] * obj.value(&h);
        }
        let g = obj.cosets(&f);
        let mu = self.params.selection.map_or(SelectionParams::default().local_weight, |s| s.local_weight);
        Balance {
            max_shell_amplitude: obj.max_shell(&g),
            objective: obj.value(&f) + mu * loc,
            shape_frequency: w,
            orientation_frequency: f,
            coset_frequency: g,
        }
    }
}

fn child_energy(shapes: &ShapeSet, children: &[Child]) -> u64 {
    let p = shapes.polyhexes();
    children
        .iter()
        .filter(|c| c.shape.index() < shapes.len())
        .map(|c| {
            let cells = p.cells(shapes.get(c.shape).orientation());
            let mut e = 0;
            for (i, a) in cells.iter().enumerate() {
                for b in &cells[i + 1..] {
                    e += (*a - *b).norm() as u64;
                }
            }
            e
        })
        .sum()
}

/// What [`RuleLibrary::validate`] checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct RulesReport {
    /// Rules checked (one per shape).
    pub rules: usize,
    /// Children checked in all.
    pub children: usize,
}

#[cfg(test)]
pub(crate) mod tests {
    use std::sync::OnceLock;

    use super::*;
    use crate::tiling::{ShuffleMode, TripletCandidates};

    /// The shuffled hextiling used by the tests of this layer: the standard one. For λ = 7
    /// the plain random pattern (every class ("10", "10", "10")) leaves 42 of the 77 trihex
    /// shapes untileable (see `lambda7_default_pattern_is_untileable`), which is why
    /// [`ShuffleMode::Standard`] shuffles only classes 0, 2 and 5 there.
    pub(crate) fn hextiles(s: Subdivision) -> Hextiling {
        Hextiling::new(s, ShuffleMode::STANDARD).unwrap()
    }

    /// With the default pattern at λ = 7, some trihex and tetrahex shapes cannot be tiled at
    /// all (exhaustive search), and generation says so; dominoes still work.
    #[test]
    fn lambda7_default_pattern_is_untileable() {
        let s = Subdivision::new(2).unwrap();
        let h = Hextiling::new(s, ShuffleMode::Random { candidates: TripletCandidates::default(), seed: 1 })
            .unwrap();
        for m in [3, 4] {
            let err = RuleLibrary::generate(&h, RuleParams { ranks: None, ..quick(m, 2) }).unwrap_err();
            assert!(matches!(err, RuleError::Untileable { .. }), "m = {m}: {err}");
        }
        assert!(RuleLibrary::generate(&h, quick(2, 4)).is_ok());
    }

    /// Small, quick parameters: few candidates, small rank patches.
    pub(crate) fn quick(m: u32, candidates: usize) -> RuleParams {
        RuleParams {
            cells_per_tile: m,
            candidates,
            ranks: Some(RankParams { max_parents: 3000, ..RankParams::default() }),
            ..RuleParams::default()
        }
    }

    /// λ = 7, m = 3, 12 candidates per shape: generated once for all tests (≈ 0.2 s).
    pub(crate) fn small_library() -> &'static RuleLibrary {
        static LIB: OnceLock<RuleLibrary> = OnceLock::new();
        LIB.get_or_init(|| {
            RuleLibrary::generate(&hextiles(Subdivision::new(2).unwrap()), quick(3, 12)).unwrap()
        })
    }

    #[test]
    fn every_rule_partitions_its_shape() {
        let lib = small_library();
        let report = lib.validate().unwrap();
        assert_eq!(report, RulesReport { rules: 77, children: 77 * 7 });
        for rule in lib.rules() {
            assert_eq!(rule.children().len(), 7);
            let cells: Vec<Vec<Cell>> = rule.children().iter().map(|c| lib.child_cells(c)).collect();
            assert_eq!(partition_defect(lib.shapes().get(rule.shape()).cells(), &cells, 7, 3), None);
        }
    }

    /// Every size m = 1..4 at λ = 7, and m = 3 at λ = 37 (few candidates): valid libraries.
    #[test]
    fn libraries_for_every_size_are_valid() {
        let s7 = Subdivision::new(2).unwrap();
        for m in 1..=4 {
            let lib = RuleLibrary::generate(&hextiles(s7), quick(m, 4)).unwrap();
            let count = crate::tiling::FIXED_POLYHEX_COUNTS[m as usize - 1] * 7;
            assert_eq!(lib.validate().unwrap().rules, count, "m = {m}");
        }
        let params = RuleParams { ranks: None, ..quick(3, 2) };
        let lib = RuleLibrary::generate(&hextiles(Subdivision::DEFAULT), params).unwrap();
        assert_eq!(lib.validate().unwrap(), RulesReport { rules: 407, children: 407 * 37 });
    }

    /// Negative controls: corrupted rules are rejected, each with the right defect.
    #[test]
    fn validation_rejects_corrupted_rules() {
        let lib = small_library();
        let corrupt = |f: &dyn Fn(&mut Vec<Vec<Child>>)| {
            let mut rules: Vec<Vec<Child>> = lib.rules().iter().map(|r| r.children().to_vec()).collect();
            f(&mut rules);
            RuleLibrary::from_rules(lib.hextiles(), *lib.params(), rules)
        };
        // The uncorrupted rules pass.
        assert!(corrupt(&|_| {}).is_ok());
        // A child moved by one cell.
        let err = corrupt(&|r| r[5][2].reference = r[5][2].reference + Cell::ONE).unwrap_err();
        assert!(
            matches!(
                err,
                RuleError::InvalidRule {
                    defect: RuleDefect::Outside { .. } | RuleDefect::Overlap { .. },
                    ..
                }
            ),
            "{err}"
        );
        // A child whose shape id names the wrong class (same cells).
        let err = corrupt(&|r| {
            let id = r[9][0].shape.index();
            r[9][0].shape = ShapeId::from_index_unchecked(id - id % 7 + (id + 1) % 7);
        })
        .unwrap_err();
        assert!(
            matches!(
                err,
                RuleError::InvalidRule { defect: RuleDefect::WrongChildShape { child: 0, .. }, .. }
            ),
            "{err}"
        );
        // A missing child.
        let err = corrupt(&|r| {
            r[0].pop();
        })
        .unwrap_err();
        assert!(
            matches!(
                err,
                RuleError::InvalidRule { defect: RuleDefect::ChildCount { children: 6, expected: 7 }, .. }
            ),
            "{err}"
        );
        // An unknown shape id.
        let err = corrupt(&|r| r[1][1].shape = ShapeId::from_index_unchecked(77)).unwrap_err();
        assert!(
            matches!(
                err,
                RuleError::InvalidRule { defect: RuleDefect::WrongChildShape { actual: None, .. }, .. }
            ),
            "{err}"
        );
        // A rule missing altogether.
        assert!(
            corrupt(&|r| {
                r.pop();
            })
            .is_err()
        );
    }

    /// partition_defect on raw cell lists: a cell exchanged between two distant children
    /// disconnects both; a cell given twice overlaps; a missing cell is uncovered.
    #[test]
    fn partition_defects_on_raw_cells() {
        let lib = small_library();
        let rule = &lib.rules()[20];
        let shape = lib.shapes().get(rule.shape()).cells();
        let mut cells: Vec<Vec<Cell>> = rule.children().iter().map(|c| lib.child_cells(c)).collect();
        assert_eq!(partition_defect(shape, &cells, 7, 3), None);
        // The two children farthest apart exchange a cell.
        let (mut a, mut b, mut far) = (0, 0, 0);
        for i in 0..7 {
            for j in 0..7 {
                let d = cells[i][0].hex_distance(cells[j][0]);
                if d > far {
                    (a, b, far) = (i, j, d);
                }
            }
        }
        assert!(far >= 3);
        let mut swapped = cells.clone();
        let t = swapped[a][0];
        swapped[a][0] = swapped[b][0];
        swapped[b][0] = t;
        assert!(matches!(
            partition_defect(shape, &swapped, 7, 3),
            Some(RuleDefect::ChildShape { defect: RegionDefect::Disconnected { .. }, .. })
        ));
        let mut doubled = cells.clone();
        doubled[1][0] = doubled[0][0];
        assert!(partition_defect(shape, &doubled, 7, 3).is_some());
        cells[3].pop();
        assert_eq!(partition_defect(shape, &cells, 7, 3), Some(RuleDefect::ChildSize { child: 3, cells: 2 }));
    }

    /// Closure and equal areas: descending from every root orientation for three levels,
    /// every tile's children have known shapes whose cells are exactly the irregular hextiles
    /// of their hexes (computed by the hextiling's own query), and every tile's descendants
    /// two levels down are exactly the m·λ² cells obtained by expanding its hexes twice: the
    /// same area m·λ^{−k} (level-0 hex areas) for every tile of level k.
    #[test]
    fn substitution_is_closed_and_areas_are_equal() {
        let lib = small_library();
        let (s, h) = (lib.subdivision(), lib.hextiles());
        let expand = |cells: &[Cell]| -> Vec<Cell> {
            let mut v: Vec<Cell> = cells.iter().flat_map(|&c| h.irregular_hextile(c).unwrap()).collect();
            v.sort_unstable();
            v
        };
        let mut tiles: Vec<Tile> = lib
            .shapes()
            .polyhexes()
            .orientations()
            .map(|o| Tile {
                level: 0,
                shape: lib.shapes().id(o, s.class_of(Cell::new(2, -1))),
                reference: Cell::new(2, -1),
            })
            .collect();
        let mut seen = std::collections::HashSet::new();
        for level in 0..3 {
            let mut next = Vec::new();
            for t in &tiles {
                assert_eq!(t.level, level);
                seen.insert(t.shape);
                let hexes = lib.tile_hexes(t);
                assert_eq!(lib.shapes().get(t.shape).class(), s.class_of(t.reference));
                let children: Vec<Tile> = lib.children(t).unwrap().collect();
                assert_eq!(children.len(), 7);
                let mut child_hexes: Vec<Cell> = children.iter().flat_map(|c| lib.tile_hexes(c)).collect();
                child_hexes.sort_unstable();
                assert_eq!(child_hexes, expand(&hexes), "children cover the irregular shape exactly");
                for c in &children {
                    assert!(c.shape.index() < lib.shapes().len());
                    let base = s.alpha() * c.reference;
                    let own: Vec<Cell> =
                        lib.shapes().get(c.shape).cells().iter().map(|&x| base + x).collect();
                    assert_eq!(
                        own,
                        expand(&lib.tile_hexes(c)),
                        "the child's shape is its own irregular polyhex"
                    );
                }
                let mut grand: Vec<Cell> = children
                    .iter()
                    .flat_map(|c| lib.children(c).unwrap())
                    .flat_map(|g| lib.tile_hexes(&g))
                    .collect();
                grand.sort_unstable();
                assert_eq!(grand.len(), 3 * 49);
                assert_eq!(grand, expand(&expand(&hexes)), "area m·λ² at level k + 2");
                next.extend(children);
            }
            tiles = next;
        }
        assert!(seen.len() > 30, "{} shapes reached", seen.len());
    }

    #[test]
    fn children_refuse_unsupported_levels() {
        let lib = small_library();
        let s = lib.subdivision();
        let t = Tile {
            level: s.max_level(),
            shape: lib.shapes().id_from_index(0).unwrap(),
            reference: Cell::ORIGIN,
        };
        assert!(matches!(lib.children(&t), Err(RuleError::Lattice(LatticeError::LevelTooDeep { .. }))));
        let edge =
            Tile { level: 1, shape: t.shape, reference: Cell::new(crate::lattice::LEVEL_COORD_LIMIT / 2, 0) };
        assert!(matches!(
            lib.children(&edge),
            Err(RuleError::Lattice(LatticeError::BeyondLevelLimit { .. }))
        ));
    }

    /// The same parameters give the same library with 1 or 2 threads, and another seed
    /// another library.
    #[test]
    fn generation_is_deterministic_whatever_the_thread_count() {
        let h = hextiles(Subdivision::new(2).unwrap());
        let params = quick(3, 6);
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let a = one.install(|| RuleLibrary::generate(&h, params).unwrap());
        let b = two.install(|| RuleLibrary::generate(&h, params).unwrap());
        assert_eq!(a, b);
        let c = RuleLibrary::generate(&h, RuleParams { seed: params.seed + 1, ..params }).unwrap();
        assert_ne!(a.rules(), c.rules());
    }

    #[test]
    fn stationary_frequencies_are_the_fixed_point() {
        let lib = small_library();
        let b = lib.balance();
        let w = &b.shape_frequency;
        assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        let mut next = vec![0.0; w.len()];
        for (s, rule) in lib.rules().iter().enumerate() {
            for c in rule.children() {
                next[c.shape.index()] += w[s] / 7.0;
            }
        }
        let err: f64 = next.iter().zip(w).map(|(a, b)| (a - b).abs()).sum();
        assert!(err < 1e-9, "{err}");
        assert!((b.orientation_frequency.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        assert!((b.coset_frequency.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        // Control: uniform orientation frequencies give 2/11 on the shells (module docs).
        let obj = Objective::new(lib.shapes().polyhexes());
        let uniform = vec![1.0 / 11.0; 11];
        assert!((obj.max_shell(&obj.cosets(&uniform)) - 2.0 / 11.0).abs() < 1e-12);
        // ... and uniform cosets give 0.
        let per_coset = [3.0, 1.0, 1.0, 1.0, 1.0, 1.0, 3.0, 1.0, 1.0, 1.0, 3.0];
        let f: Vec<f64> = (0..11).map(|o| 1.0 / 9.0 / per_coset[o]).collect();
        assert!(obj.max_shell(&obj.cosets(&f)) < 1e-12);
        assert!(obj.value(&f) < 1e-15);
    }

    /// The balanced selection with the coset penalty brings the predicted shell amplitude
    /// of the stationary tiling far below the controls: the plain CCVT energy (no penalty)
    /// and no selection (first candidate). λ = 37, m = 3, 6 candidates, no ranks (≈ 2 s).
    #[test]
    fn selection_balances_centroid_cosets() {
        let h = hextiles(Subdivision::DEFAULT);
        let base = RuleParams { ranks: None, ..quick(3, 6) };
        let shell = |p: RuleParams| RuleLibrary::generate(&h, p).unwrap().balance().max_shell_amplitude;
        let plain = CcvtParams { coset_penalty: 0, ..CcvtParams::default() };
        let selected = shell(base);
        let unselected = shell(RuleParams { selection: None, ..base });
        let unpenalized = shell(RuleParams { ccvt: plain, selection: None, ..base });
        // Measured 0.031, 0.081, 0.456 (with 100 candidates: 0.006, 0.081, 0.456, module
        // docs); thresholds between them.
        assert!(selected < 0.05, "{selected}");
        assert!(unselected > 0.06 && unselected > 2.0 * selected, "{unselected} vs {selected}");
        assert!(unpenalized > 0.3, "{unpenalized}");
    }

    /// Generation times per (λ, m), 100 candidates, in release:
    /// `cargo test --release -p trihex --lib -- generation_times --ignored --nocapture`.
    #[test]
    #[ignore]
    fn generation_times() {
        for s in Subdivision::ALL {
            for m in 1..=4 {
                let h = hextiles(s);
                let params = RuleParams { cells_per_tile: m, ..RuleParams::default() };
                let t = std::time::Instant::now();
                let set = ShapeSet::new(&h, Polyhexes::new(m).unwrap());
                let cands = generate_candidates(&set, &params).unwrap();
                let t_cand = t.elapsed();
                let chosen = select_candidates(&set, &cands, &params.selection.unwrap());
                let t_sel = t.elapsed() - t_cand;
                let min = cands.candidates.iter().map(Vec::len).min().unwrap();
                drop((cands, chosen));
                let t = std::time::Instant::now();
                let lib = RuleLibrary::generate(&h, params).unwrap();
                let total = t.elapsed();
                let b = lib.balance();
                println!(
                    "λ = {:2}, m = {m}: {:4} shapes, candidates {:7.2?} (fewest distinct {min:3}), selection {:6.2?}, full generate+rank+validate {:7.2?}; shell {:.4}",
                    s.lambda(),
                    set.len(),
                    t_cand,
                    t_sel,
                    total,
                    b.max_shell_amplitude
                );
            }
        }
    }

    /// Largest centroid-spectrum peak (METRICS.md §1) of level-3 tiles in the square
    /// [−0.21, 0.21]² of 4 roots, for the default library and controls:
    /// `cargo test --release -p trihex --lib -- centroid_spectrum_probe --ignored --nocapture`.
    #[test]
    #[ignore]
    fn centroid_spectrum_probe() {
        let s = Subdivision::DEFAULT;
        let frame = s.level_frame(3).unwrap();
        let points = |lib: &RuleLibrary, root: usize| -> Vec<crate::DVec2> {
            let mut tiles = vec![Tile {
                level: 0,
                shape: lib.shapes().id_from_index(root).unwrap(),
                reference: Cell::ORIGIN,
            }];
            for _ in 0..3 {
                tiles = tiles.iter().flat_map(|t| lib.children(t).unwrap()).collect();
            }
            tiles
                .iter()
                .map(|t| {
                    let hexes = lib.tile_hexes(t);
                    hexes.iter().map(|&h| frame.level0_from_cell(h)).sum::<crate::DVec2>()
                        / hexes.len() as f64
                })
                .filter(|p| p.x.abs() < 0.21 && p.y.abs() < 0.21)
                .map(|p| (p + crate::DVec2::splat(0.21)) / 0.42)
                .collect()
        };
        let regular = Hextiling::regular(s).unwrap();
        let shuffled = hextiles(s);
        let plain = CcvtParams { coset_penalty: 0, ..CcvtParams::default() };
        let cases: Vec<(&str, &Hextiling, RuleParams)> = vec![
            ("default", &shuffled, RuleParams::default()),
            (
                "no penalty, no selection",
                &shuffled,
                RuleParams { ccvt: plain, selection: None, ..RuleParams::default() },
            ),
            ("penalty, no selection", &shuffled, RuleParams { selection: None, ..RuleParams::default() }),
            ("regular hextiles, default rules", &regular, RuleParams::default()),
        ];
        for (name, h, params) in cases {
            let lib = RuleLibrary::generate(h, params).unwrap();
            let sets: Vec<Vec<crate::DVec2>> = [5, 100, 200, 300].iter().map(|&r| points(&lib, r)).collect();
            let refs: Vec<&[crate::DVec2]> = sets.iter().map(|v| v.as_slice()).collect();
            let n = sets.iter().map(Vec::len).sum::<usize>() as f64 / sets.len() as f64;
            let peak = crate::spectrum::max_peak_amplitude(&refs, 3.0, 3.0 * n.sqrt());
            let shell = crate::spectrum::max_peak_amplitude(&refs, 1.75 * n.sqrt(), 1.97 * n.sqrt());
            let shell2 = crate::spectrum::max_peak_amplitude(&refs, 3.1 * n.sqrt(), 3.35 * n.sqrt());
            let b = lib.balance();
            println!(
                "{name}: N ≈ {n:.0}, peak {:.3} at {:.2}√N; band 1.75–1.97√N {:.3} at {:.2}√N; band 3.1–3.35√N {:.3} (predicted shell {:.3})",
                peak.amplitude,
                peak.at_f_over_sqrt_n,
                shell.amplitude,
                shell.at_f_over_sqrt_n,
                shell2.amplitude,
                b.max_shell_amplitude
            );
        }
    }
}

//! Partition of a region of hex cells into polyhexes of m cells by discrete CCVT label
//! swapping (supplement §2, after Balzer et al. 2009), with an exact-cover fallback.
//!
//! # Energy
//!
//! A region of m·K cells gets K labels, each used exactly m times. The energy is the
//! capacity-constrained Voronoi energy of Balzer et al.: every label region has the same
//! capacity (m cells; kept by construction, swaps never change the counts), and compactness
//!
//! E = Σ_labels Σ_{x ∈ label} |x − centroid(label)|²,
//!
//! kept exactly as the integer m·E = Σ_labels Σ_{i<j} N(x_i − x_j) (N the Eisenstein norm,
//! the squared distance in lattice units): every run is exact and platform independent.
//!
//! The **coset penalty** (the supplement's "simple penalty method"; weight β =
//! [`CcvtParams::coset_penalty`]) adds β·Σ_c n_c², n_c the number of labels whose cells'
//! coordinate sum lies in coset c of Z²/mZ² (the coset of their centroid modulo the cell
//! lattice, [`super::polyhex`]). It pushes a partition towards equal use of the centroid
//! cosets, which flattens the spectral shells of the tiling's centroids. Cosets no polyhex
//! reaches (for m = 2 the coset (0, 0)) count 2·K per label instead (a barrier, so labels do
//! not park there disconnected). The search minimises [`ENERGY_SCALE`]·m·E + penalty.
//!
//! # Search ([`Region::partition`])
//!
//! 1. **Descent**: a worklist of cells (all at the start); a cell drawn at random from it is
//!    tried against its neighbours of other labels (from a random first one) and swaps labels
//!    with the first whose swap lowers the energy; a swap puts the 2m cells of both labels
//!    back on the worklist (their deltas changed; through the penalty other deltas change a
//!    little too, and are re-examined only when touched: a heuristic). It ends with an empty
//!    worklist (a local minimum) or after [`CcvtParams::max_swaps_per_cell`]·cells swaps.
//! 2. **Check**: valid when every label's m cells are 6-connected.
//! 3. **Perturbation**: else swap [`CcvtParams::perturbation_swaps`] random adjacent pairs,
//!    each with a cell of a disconnected label (whatever the energy), and go to 1; after
//!    [`CcvtParams::max_perturbations`] perturbations restart from new random labels, at
//!    most [`CcvtParams::max_restarts`] times.
//! 4. **Fallback** (needed for some shapes when m = 4, which the swaps alone rarely solve):
//!    a random exact cover of the region by polyhexes (depth first; the free cell with the
//!    fewest placements first, placements in random order; a free component whose size is
//!    not a multiple of m prunes), then a descent that only accepts swaps keeping both labels
//!    connected. A completed search without a cover proves the region untileable
//!    ([`NoPartition::Untileable`]); [`CcvtParams::max_cover_nodes`] bounds it.
//!
//! All randomness comes from the caller's RNG, so a seeded RNG gives a reproducible result.

use std::collections::HashMap;

use rand::Rng;
use rand::seq::SliceRandom;
use serde::{Deserialize, Serialize};

use super::polyhex::{MAX_POLYHEX_CELLS, Polyhexes};
use crate::lattice::Cell;

/// m·E is weighed as ENERGY_SCALE·m·E against the penalty β·Σ_c n_c² (so β = 8 weighs one
/// unit of Σ_c n_c² like one unit of m·E).
pub const ENERGY_SCALE: i64 = 8;

/// Parameters of the label-swapping search.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CcvtParams {
    /// β, the weight of the coset-balance penalty against [`ENERGY_SCALE`]·m·E (0: the
    /// plain CCVT energy). Default 8, chosen by measurement (see [`super::rules`]).
    pub coset_penalty: u32,
    /// Most swaps per descent, per region cell (a safety bound; descents reach a local
    /// minimum long before).
    pub max_swaps_per_cell: u32,
    /// Random swaps per perturbation.
    pub perturbation_swaps: u32,
    /// Perturbations before a restart from fresh random labels.
    pub max_perturbations: u32,
    /// Restarts before the exact-cover fallback.
    pub max_restarts: u32,
    /// Search nodes of the exact-cover fallback before giving up.
    pub max_cover_nodes: u32,
}

impl Default for CcvtParams {
    fn default() -> Self {
        CcvtParams {
            coset_penalty: 8,
            max_swaps_per_cell: 64,
            perturbation_swaps: 3,
            max_perturbations: 64,
            max_restarts: 1,
            max_cover_nodes: 100_000,
        }
    }
}

/// A partition of a region's cells into labelled groups of m cells.
#[derive(Clone, Debug, PartialEq, Eq, Hash)]
pub struct Partition {
    /// Label of region cell i (labels 0..K−1 numbered by first appearance in cell order, so
    /// equal partitions have equal label vectors).
    pub labels: Vec<u16>,
    /// m·E, the integer CCVT energy (see the [module docs](self)), in lattice units².
    pub energy: u64,
}

impl Partition {
    /// The cell indices of each label, in label order (each list increasing).
    pub fn groups(&self) -> Vec<Vec<usize>> {
        let k = self.labels.iter().map(|&l| usize::from(l) + 1).max().unwrap_or(0);
        let mut groups = vec![Vec::new(); k];
        for (i, &l) in self.labels.iter().enumerate() {
            groups[usize::from(l)].push(i);
        }
        groups
    }
}

/// Why [`Region::partition`] returned no partition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NoPartition {
    /// The exhaustive search proved that no partition into connected m-cell groups exists.
    Untileable,
    /// The search budget ran out.
    GaveUp,
}

/// A region prepared for label swapping: its cells and their adjacency.
#[derive(Clone, Debug)]
pub struct Region {
    cells: Vec<Cell>,
    /// Neighbours of cell i inside the region.
    neighbours: Vec<Vec<u16>>,
}

impl Region {
    /// The region of `cells` (distinct, fewer than 65535, coordinates within ±2³⁰).
    ///
    /// # Panics
    /// If a cell repeats, there are too many, or a coordinate is too large.
    pub fn new(cells: &[Cell]) -> Region {
        assert!(cells.len() < usize::from(u16::MAX), "region too large");
        assert!(cells.iter().all(|c| c.hex_norm() < 1 << 30), "region coordinates too large");
        let index: HashMap<Cell, u16> = cells.iter().enumerate().map(|(i, &c)| (c, i as u16)).collect();
        assert_eq!(index.len(), cells.len(), "duplicate cell");
        let neighbours = cells
            .iter()
            .map(|c| c.neighbors().iter().filter_map(|nb| index.get(nb).copied()).collect())
            .collect();
        Region { cells: cells.to_vec(), neighbours }
    }

    /// The cells, in the order given.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// Whether the cells with these indices are 6-connected (at most 64 of them).
    fn group_connected(&self, group: &[u16]) -> bool {
        let mut seen = 1u64;
        let mut stack = [0usize; 64];
        let mut top = 1;
        while top > 0 {
            top -= 1;
            let a = group[stack[top]];
            for (j, &b) in group.iter().enumerate() {
                if seen >> j & 1 == 0 && self.neighbours[usize::from(a)].contains(&b) {
                    seen |= 1 << j;
                    stack[top] = j;
                    top += 1;
                }
            }
        }
        seen.count_ones() as usize == group.len()
    }

    /// A partition into connected groups of `m` cells by the search of the
    /// [module docs](self).
    ///
    /// # Panics
    /// Unless 1 ≤ m ≤ [`MAX_POLYHEX_CELLS`] and m divides the number of cells.
    pub fn partition<R: Rng>(
        &self,
        m: usize,
        params: &CcvtParams,
        rng: &mut R,
    ) -> Result<Partition, NoPartition> {
        assert!((1..=MAX_POLYHEX_CELLS as usize).contains(&m), "m out of range");
        assert!(self.cells.len().is_multiple_of(m), "m must divide the region size");
        let polyhexes = Polyhexes::cached(m as u32).expect("m in range");
        let mut state = State::new(self, polyhexes, params.coset_penalty);
        let max_swaps = params.max_swaps_per_cell.saturating_mul(self.cells.len() as u32);
        for _ in 0..params.max_restarts {
            let mut labels: Vec<u16> = (0..self.cells.len()).map(|i| (i / m) as u16).collect();
            labels.shuffle(rng);
            state.load(&labels);
            for _ in 0..=params.max_perturbations {
                state.descend(max_swaps, false, rng);
                let invalid = state.invalid_labels();
                if invalid.is_empty() {
                    return Ok(state.into_partition());
                }
                state.perturb(&invalid, params.perturbation_swaps, rng);
            }
        }
        let labels = ExactCover::new(self, polyhexes).search(params.max_cover_nodes, rng)?;
        state.load(&labels);
        state.descend(max_swaps, true, rng);
        debug_assert!(state.invalid_labels().is_empty());
        Ok(state.into_partition())
    }

    /// Up to `count` distinct valid partitions from at most `max_attempts` runs of
    /// [`Region::partition`], in the order found. Errors: [`NoPartition::Untileable`] as
    /// soon as it is proven; [`NoPartition::GaveUp`] if no run succeeded.
    pub fn distinct_partitions<R: Rng>(
        &self,
        m: usize,
        count: usize,
        max_attempts: usize,
        params: &CcvtParams,
        rng: &mut R,
    ) -> Result<Vec<Partition>, NoPartition> {
        let mut seen = std::collections::HashSet::new();
        let mut out = Vec::with_capacity(count);
        for _ in 0..max_attempts {
            if out.len() == count {
                break;
            }
            match self.partition(m, params, rng) {
                Ok(p) => {
                    if seen.insert(p.labels.clone()) {
                        out.push(p);
                    }
                }
                Err(NoPartition::Untileable) => return Err(NoPartition::Untileable),
                Err(NoPartition::GaveUp) => {}
            }
        }
        if out.is_empty() { Err(NoPartition::GaveUp) } else { Ok(out) }
    }

    /// m·E of a labelling (see the [module docs](self)); `None` unless every label 0..K−1
    /// is used exactly m times.
    pub fn energy(&self, labels: &[u16], m: usize) -> Option<u64> {
        if labels.len() != self.cells.len() || m == 0 || !self.cells.len().is_multiple_of(m) {
            return None;
        }
        let mut groups: Vec<Vec<Cell>> = vec![Vec::new(); self.cells.len() / m];
        for (i, &l) in labels.iter().enumerate() {
            groups.get_mut(usize::from(l))?.push(self.cells[i]);
        }
        if groups.iter().any(|g| g.len() != m) {
            return None;
        }
        Some(
            groups
                .iter()
                .map(|g| {
                    let mut e = 0;
                    for (i, a) in g.iter().enumerate() {
                        for b in &g[i + 1..] {
                            e += (*a - *b).norm() as u64;
                        }
                    }
                    e
                })
                .sum(),
        )
    }
}

fn norm(d: (i32, i32)) -> i64 {
    let (q, r) = (i64::from(d.0), i64::from(d.1));
    q * q + q * r + r * r
}

/// Mutable search state: label of each cell, the cells of each label, label coordinate sums
/// and the number of labels per centroid coset.
struct State<'a> {
    region: &'a Region,
    m: usize,
    k: usize,
    /// Axial coordinates of the cells.
    pos: Vec<(i32, i32)>,
    labels: Vec<u16>,
    /// members[l·m + t]: the t-th cell of label l.
    members: Vec<u16>,
    /// slot[i]: position of cell i in its label's member list.
    slot: Vec<u8>,
    /// Σ (q, r) of each label's cells.
    sums: Vec<(i32, i32)>,
    /// Labels per coset (Σq mod m) + m·(Σr mod m).
    coset_count: Vec<i64>,
    /// Cost of one more label in an unreachable coset (0 for reachable ones).
    barrier: Vec<i64>,
    /// β.
    penalty: i64,
    /// Worklist of cells whose swaps must be re-examined.
    dirty: Vec<u16>,
    queued: Vec<bool>,
}

impl<'a> State<'a> {
    fn new(region: &'a Region, polyhexes: &Polyhexes, penalty: u32) -> Self {
        let n = region.cells.len();
        let m = polyhexes.cell_count();
        let k = n / m;
        let pos = region.cells.iter().map(|c| (c.q() as i32, c.r() as i32)).collect();
        let mut barrier = vec![2 * k as i64; m * m];
        for o in polyhexes.orientations() {
            barrier[polyhexes.coset_index(o)] = 0;
        }
        State {
            region,
            m,
            k,
            pos,
            labels: vec![0; n],
            members: vec![0; n],
            slot: vec![0; n],
            sums: vec![(0, 0); k],
            coset_count: vec![0; m * m],
            barrier,
            penalty: i64::from(penalty),
            dirty: Vec::with_capacity(n),
            queued: vec![false; n],
        }
    }

    fn coset(&self, sum: (i32, i32)) -> usize {
        let m = self.m as i32;
        (sum.0.rem_euclid(m) + m * sum.1.rem_euclid(m)) as usize
    }

    /// Sets the labelling (each label used m times) and queues every cell.
    fn load(&mut self, labels: &[u16]) {
        let n = self.labels.len();
        let mut fill = vec![0u8; self.k];
        self.sums.iter_mut().for_each(|s| *s = (0, 0));
        for (i, &l) in labels.iter().enumerate() {
            let l = usize::from(l);
            let t = fill[l];
            fill[l] += 1;
            self.members[l * self.m + usize::from(t)] = i as u16;
            self.slot[i] = t;
            self.sums[l].0 += self.pos[i].0;
            self.sums[l].1 += self.pos[i].1;
        }
        self.labels.copy_from_slice(labels);
        self.coset_count.iter_mut().for_each(|c| *c = 0);
        for l in 0..self.k {
            let c = self.coset(self.sums[l]);
            self.coset_count[c] += 1;
        }
        self.dirty.clear();
        self.dirty.extend(0..n as u16);
        self.queued.iter_mut().for_each(|q| *q = true);
    }

    fn members(&self, l: usize) -> &[u16] {
        &self.members[l * self.m..(l + 1) * self.m]
    }

    /// Change of ENERGY_SCALE·m·E + penalty when the labels of u and v swap.
    fn delta(&mut self, u: u16, v: u16) -> i64 {
        let (iu, iv) = (usize::from(u), usize::from(v));
        let (lu, lv) = (usize::from(self.labels[iu]), usize::from(self.labels[iv]));
        let (pu, pv) = (self.pos[iu], self.pos[iv]);
        let mut d = 0i64;
        for &w in self.members(lu) {
            if w != u {
                let pw = self.pos[usize::from(w)];
                d += norm((pv.0 - pw.0, pv.1 - pw.1)) - norm((pu.0 - pw.0, pu.1 - pw.1));
            }
        }
        for &w in self.members(lv) {
            if w != v {
                let pw = self.pos[usize::from(w)];
                d += norm((pu.0 - pw.0, pu.1 - pw.1)) - norm((pv.0 - pw.0, pv.1 - pw.1));
            }
        }
        d *= ENERGY_SCALE;
        if self.penalty != 0 {
            let shift = (pv.0 - pu.0, pv.1 - pu.1);
            let (su, sv) = (self.sums[lu], self.sums[lv]);
            let changes = [
                (self.coset(su), -1),
                (self.coset((su.0 + shift.0, su.1 + shift.1)), 1),
                (self.coset(sv), -1),
                (self.coset((sv.0 - shift.0, sv.1 - shift.1)), 1),
            ];
            // Σ n_c² changes by 2·s·n_c + 1 per unit step s = ±1, applied in turn.
            let mut p = 0;
            for &(c, s) in &changes {
                p += 2 * s * self.coset_count[c] + 1 + s * self.barrier[c];
                self.coset_count[c] += s;
            }
            for &(c, s) in &changes {
                self.coset_count[c] -= s;
            }
            d += self.penalty * p;
        }
        d
    }

    /// Swaps the labels of u and v (no worklist update).
    fn swap(&mut self, u: u16, v: u16) {
        let (iu, iv) = (usize::from(u), usize::from(v));
        let (lu, lv) = (usize::from(self.labels[iu]), usize::from(self.labels[iv]));
        let (su, sv) = (self.slot[iu], self.slot[iv]);
        let (cu, cv) = (self.coset(self.sums[lu]), self.coset(self.sums[lv]));
        self.coset_count[cu] -= 1;
        self.coset_count[cv] -= 1;
        let shift = (self.pos[iv].0 - self.pos[iu].0, self.pos[iv].1 - self.pos[iu].1);
        self.sums[lu].0 += shift.0;
        self.sums[lu].1 += shift.1;
        self.sums[lv].0 -= shift.0;
        self.sums[lv].1 -= shift.1;
        let (cu, cv) = (self.coset(self.sums[lu]), self.coset(self.sums[lv]));
        self.coset_count[cu] += 1;
        self.coset_count[cv] += 1;
        self.members[lu * self.m + usize::from(su)] = v;
        self.members[lv * self.m + usize::from(sv)] = u;
        self.labels.swap(iu, iv);
        self.slot[iu] = sv;
        self.slot[iv] = su;
    }

    /// Queues the cells of the labels of u and v.
    fn touch(&mut self, u: u16, v: u16) {
        for l in [self.labels[usize::from(u)], self.labels[usize::from(v)]] {
            for t in 0..self.m {
                let w = self.members[usize::from(l) * self.m + t];
                if !self.queued[usize::from(w)] {
                    self.queued[usize::from(w)] = true;
                    self.dirty.push(w);
                }
            }
        }
    }

    /// Step 1 of the [module docs](self); with `keep_valid`, only swaps leaving both labels
    /// connected are taken.
    fn descend<R: Rng>(&mut self, max_swaps: u32, keep_valid: bool, rng: &mut R) {
        let mut swaps = 0;
        while !self.dirty.is_empty() && swaps < max_swaps {
            let i = rng.random_range(0..self.dirty.len());
            let u = self.dirty.swap_remove(i);
            self.queued[usize::from(u)] = false;
            let nbs = self.region.neighbours[usize::from(u)].len();
            let start = rng.random_range(0..nbs.max(1));
            for t in 0..nbs {
                let v = self.region.neighbours[usize::from(u)][(start + t) % nbs];
                if self.labels[usize::from(u)] == self.labels[usize::from(v)] || self.delta(u, v) >= 0 {
                    continue;
                }
                self.swap(u, v);
                if keep_valid {
                    let (lu, lv) =
                        (usize::from(self.labels[usize::from(u)]), usize::from(self.labels[usize::from(v)]));
                    if !self.region.group_connected(self.members(lu))
                        || !self.region.group_connected(self.members(lv))
                    {
                        self.swap(u, v);
                        continue;
                    }
                }
                self.touch(u, v);
                swaps += 1;
                break;
            }
        }
    }

    /// Labels whose cells are not connected.
    fn invalid_labels(&self) -> Vec<u16> {
        (0..self.k).filter(|&l| !self.region.group_connected(self.members(l))).map(|l| l as u16).collect()
    }

    /// Step 3 of the [module docs](self).
    fn perturb<R: Rng>(&mut self, invalid: &[u16], swaps: u32, rng: &mut R) {
        for _ in 0..swaps {
            let l = usize::from(invalid[rng.random_range(0..invalid.len())]);
            let u = self.members[l * self.m + rng.random_range(0..self.m)];
            let lu = self.labels[usize::from(u)];
            let others: Vec<u16> = self.region.neighbours[usize::from(u)]
                .iter()
                .copied()
                .filter(|&v| self.labels[usize::from(v)] != lu)
                .collect();
            if !others.is_empty() {
                let v = others[rng.random_range(0..others.len())];
                self.swap(u, v);
                self.touch(u, v);
            }
        }
    }

    fn into_partition(self) -> Partition {
        // Relabel by first appearance in cell order.
        let mut map = vec![u16::MAX; self.k];
        let mut next = 0u16;
        let labels = self
            .labels
            .iter()
            .map(|&l| {
                let slot = &mut map[usize::from(l)];
                if *slot == u16::MAX {
                    *slot = next;
                    next += 1;
                }
                *slot
            })
            .collect();
        let mut energy = 0;
        for l in 0..self.k {
            let g = self.members(l);
            for (i, &a) in g.iter().enumerate() {
                for &b in &g[i + 1..] {
                    let (pa, pb) = (self.pos[usize::from(a)], self.pos[usize::from(b)]);
                    energy += norm((pa.0 - pb.0, pa.1 - pb.1)) as u64;
                }
            }
        }
        Partition { labels, energy }
    }
}

/// Exact cover of a region by polyhexes (step 4 of the [module docs](self)).
struct ExactCover<'a> {
    region: &'a Region,
    m: usize,
    /// Cell indices of every placement (a polyhex inside the region).
    placements: Vec<Vec<u16>>,
    /// Placements holding each cell.
    by_cell: Vec<Vec<u32>>,
    /// Covered cells per placement (available iff 0).
    blocked: Vec<u8>,
    /// Available placements per cell.
    avail: Vec<u32>,
    covered: Vec<bool>,
    /// The chosen placements.
    chosen: Vec<u32>,
    nodes: u32,
}

impl<'a> ExactCover<'a> {
    fn new(region: &'a Region, polyhexes: &Polyhexes) -> Self {
        let index: HashMap<Cell, u16> =
            region.cells.iter().enumerate().map(|(i, &c)| (c, i as u16)).collect();
        let mut placements = Vec::new();
        let mut by_cell = vec![Vec::new(); region.cells.len()];
        for &c in &region.cells {
            for o in polyhexes.orientations() {
                let cells: Option<Vec<u16>> =
                    polyhexes.cells(o).iter().map(|&d| index.get(&(c + d)).copied()).collect();
                if let Some(cells) = cells {
                    for &i in &cells {
                        by_cell[usize::from(i)].push(placements.len() as u32);
                    }
                    placements.push(cells);
                }
            }
        }
        let avail = by_cell.iter().map(|v| v.len() as u32).collect();
        let n = region.cells.len();
        ExactCover {
            region,
            m: polyhexes.cell_count(),
            blocked: vec![0; placements.len()],
            placements,
            by_cell,
            avail,
            covered: vec![false; n],
            chosen: Vec::new(),
            nodes: 0,
        }
    }

    fn set(&mut self, p: u32, cover: bool) {
        for t in 0..self.m {
            let c = usize::from(self.placements[p as usize][t]);
            self.covered[c] = cover;
            for j in 0..self.by_cell[c].len() {
                let q = self.by_cell[c][j] as usize;
                if cover {
                    if self.blocked[q] == 0 {
                        for &x in &self.placements[q] {
                            self.avail[usize::from(x)] -= 1;
                        }
                    }
                    self.blocked[q] += 1;
                } else {
                    self.blocked[q] -= 1;
                    if self.blocked[q] == 0 {
                        for &x in &self.placements[q] {
                            self.avail[usize::from(x)] += 1;
                        }
                    }
                }
            }
        }
    }

    /// Whether every connected component of free cells has a multiple of m cells.
    fn components_divisible(&self) -> bool {
        let mut seen = self.covered.clone();
        let mut stack = Vec::new();
        for start in 0..seen.len() {
            if seen[start] {
                continue;
            }
            seen[start] = true;
            stack.push(start);
            let mut size = 0usize;
            while let Some(c) = stack.pop() {
                size += 1;
                for &nb in &self.region.neighbours[c] {
                    if !seen[usize::from(nb)] {
                        seen[usize::from(nb)] = true;
                        stack.push(usize::from(nb));
                    }
                }
            }
            if !size.is_multiple_of(self.m) {
                return false;
            }
        }
        true
    }

    /// Ok(found) or Err(budget exhausted).
    fn dfs<R: Rng>(&mut self, limit: u32, rng: &mut R) -> Result<bool, ()> {
        self.nodes += 1;
        if self.nodes > limit {
            return Err(());
        }
        let Some(cell) = (0..self.covered.len()).filter(|&c| !self.covered[c]).min_by_key(|&c| self.avail[c])
        else {
            return Ok(true);
        };
        let mut options: Vec<u32> =
            self.by_cell[cell].iter().copied().filter(|&p| self.blocked[p as usize] == 0).collect();
        options.shuffle(rng);
        for p in options {
            self.set(p, true);
            self.chosen.push(p);
            if self.components_divisible() && self.dfs(limit, rng)? {
                return Ok(true);
            }
            self.chosen.pop();
            self.set(p, false);
        }
        Ok(false)
    }

    /// A labelling (label = order of the chosen placement) of a random exact cover.
    fn search<R: Rng>(mut self, limit: u32, rng: &mut R) -> Result<Vec<u16>, NoPartition> {
        if !self.components_divisible() {
            return Err(NoPartition::Untileable);
        }
        match self.dfs(limit, rng) {
            Ok(true) => {
                let mut labels = vec![0u16; self.covered.len()];
                for (l, &p) in self.chosen.iter().enumerate() {
                    for &c in &self.placements[p as usize] {
                        labels[usize::from(c)] = l as u16;
                    }
                }
                Ok(labels)
            }
            Ok(false) => Err(NoPartition::Untileable),
            Err(()) => Err(NoPartition::GaveUp),
        }
    }
}

#[cfg(test)]
mod tests {
    use rand::SeedableRng;
    use rand_pcg::Pcg64Mcg;

    use super::*;
    use crate::tiling::{RegionDefect, region_defect};

    fn ball(radius: i64) -> Vec<Cell> {
        (-radius..=radius)
            .flat_map(|q| (-radius..=radius).map(move |r| Cell::new(q, r)))
            .filter(|c| c.hex_norm() <= radius as u64)
            .collect()
    }

    fn assert_valid(region: &Region, p: &Partition, m: usize) {
        assert_eq!(region.energy(&p.labels, m), Some(p.energy));
        for g in p.groups() {
            assert_eq!(g.len(), m);
            let cells: Vec<Cell> = g.iter().map(|&i| region.cells()[i]).collect();
            assert_eq!(region_defect(&cells).filter(|d| !matches!(d, RegionDefect::Holes { .. })), None);
        }
    }

    #[test]
    fn partitions_are_valid_and_reproducible() {
        // 36 cells: ball(3) minus its centre.
        let cells: Vec<Cell> = ball(3).into_iter().filter(|&c| c != Cell::ORIGIN).collect();
        let region = Region::new(&cells);
        for m in 1..=4 {
            for params in [CcvtParams::default(), CcvtParams { coset_penalty: 0, ..CcvtParams::default() }] {
                let mut rng = Pcg64Mcg::seed_from_u64(3);
                let p = region.partition(m, &params, &mut rng).expect("a partition");
                assert_valid(&region, &p, m);
                let mut rng = Pcg64Mcg::seed_from_u64(3);
                assert_eq!(region.partition(m, &params, &mut rng), Ok(p));
            }
        }
    }

    /// The descent reaches far lower energies than random labellings (the control).
    #[test]
    fn descent_lowers_energy() {
        let cells: Vec<Cell> = ball(3).into_iter().chain([Cell::new(4, -1), Cell::new(4, -2)]).collect(); // 39
        let region = Region::new(&cells);
        let mut rng = Pcg64Mcg::seed_from_u64(1);
        let plain = CcvtParams { coset_penalty: 0, ..CcvtParams::default() };
        let p = region.partition(3, &plain, &mut rng).unwrap();
        // Lower bound: a trihex has m·E ≥ 3 (a triangle).
        assert!(p.energy >= 3 * 13);
        let mut random: Vec<u16> = (0..39).map(|i| (i / 3) as u16).collect();
        random.shuffle(&mut rng);
        let e = region.energy(&random, 3).unwrap();
        assert!(p.energy * 3 < e, "{} vs random {e}", p.energy);
        assert_eq!(region.energy(&random[1..], 3), None);
    }

    /// The fallback alone (no swapping rounds) finds valid partitions, proves an
    /// untileable region untileable, and gives up within its budget.
    #[test]
    fn exact_cover_fallback() {
        let cells: Vec<Cell> = ball(3).into_iter().filter(|&c| c != Cell::ORIGIN).collect();
        let region = Region::new(&cells);
        let only_cover = CcvtParams { max_restarts: 0, ..CcvtParams::default() };
        let mut rng = Pcg64Mcg::seed_from_u64(5);
        for m in [2, 3, 4] {
            let p = region.partition(m, &only_cover, &mut rng).unwrap();
            assert_valid(&region, &p, m);
        }
        // A 'Y' of 4 cells plus 2 separate cells (components of 4 and 2 cells).
        let y: Vec<Cell> =
            [(0, 0), (1, 0), (0, 1), (-1, 0), (5, 5), (6, 5)].iter().map(|&(q, r)| Cell::new(q, r)).collect();
        let region = Region::new(&y);
        assert_eq!(region.partition(3, &CcvtParams::default(), &mut rng), Err(NoPartition::Untileable));
        // A connected 'Y': the centre, three alternate neighbours, two arms extended
        // (its three leaves would all need the centre).
        let y2: Vec<Cell> = [(0, 0), (1, 0), (-1, 1), (0, -1), (-2, 2), (0, -2)]
            .iter()
            .map(|&(q, r)| Cell::new(q, r))
            .collect();
        let region = Region::new(&y2);
        assert_eq!(region.partition(3, &CcvtParams::default(), &mut rng), Err(NoPartition::Untileable));
        let tiny = CcvtParams { max_restarts: 0, max_cover_nodes: 1, ..CcvtParams::default() };
        let big = Region::new(&ball(4).into_iter().filter(|&c| c != Cell::ORIGIN).collect::<Vec<_>>());
        assert_eq!(big.partition(3, &tiny, &mut rng), Err(NoPartition::GaveUp));
    }

    /// For m = 2 the coset (0, 0) is out of reach of dominoes: with the penalty the search
    /// must still succeed (the barrier), and balance the three reachable cosets.
    #[test]
    fn penalty_balances_reachable_cosets() {
        let region = Region::new(&ball(4).into_iter().filter(|&c| c != Cell::ORIGIN).collect::<Vec<_>>()); // 60
        let mut rng = Pcg64Mcg::seed_from_u64(2);
        let strong = CcvtParams { coset_penalty: 64, ..CcvtParams::default() };
        let p = region.partition(2, &strong, &mut rng).unwrap();
        assert_valid(&region, &p, 2);
        let mut count = [0usize; 4];
        for g in p.groups() {
            let (q, r) =
                g.iter().fold((0, 0), |(q, r), &i| (q + region.cells()[i].q(), r + region.cells()[i].r()));
            count[(q.rem_euclid(2) + 2 * r.rem_euclid(2)) as usize] += 1;
        }
        assert_eq!(count[0], 0);
        assert!(count[1..].iter().all(|&c| (8..=12).contains(&c)), "{count:?}");
    }

    #[test]
    fn distinct_candidates_differ() {
        let region =
            Region::new(&ball(3).into_iter().chain([Cell::new(4, -1), Cell::new(4, -2)]).collect::<Vec<_>>());
        let mut rng = Pcg64Mcg::seed_from_u64(9);
        let ps = region.distinct_partitions(3, 20, 200, &CcvtParams::default(), &mut rng).unwrap();
        assert_eq!(ps.len(), 20);
        let set: std::collections::HashSet<_> = ps.iter().map(|p| p.labels.clone()).collect();
        assert_eq!(set.len(), 20);
    }
}

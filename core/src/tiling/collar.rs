//! Collared tiles and depth-l structural indices (ALGORITHM.md §5, supplement §4, Eq. 9).
//!
//! # Collar
//!
//! The **collar** of a level-k tile t is its shape together with its first ring: every
//! level-k tile t′ ≠ t whose irregular region (the m·λ level-(k+1) cells of its shape) shares
//! an edge with t's irregular region, each recorded as (shape of t′, reference hex of t′ −
//! reference hex of t), in level-k lattice units, sorted by offset ([`Collar`]). On the hex
//! lattice two cells touching at a vertex always share an edge too (three hexagons meet at
//! every vertex, pairwise adjacent), so there is no separate "corner neighbour" notion.
//!
//! Since a tile's irregular region is the union of the irregular hextiles of its m hexes,
//! "the regions share an edge" is *the same* as "an irregular hextile of t and one of t′
//! share an edge". That is what is computed ([`CollarAdjacency`]): for each class c the
//! offsets d such that the irregular hextile of a hex z of class c touches that of z + d
//! (exact, from [`super::Hextiling::irregular_parent`]), and from them, per shape, the hexes whose
//! owner tiles make the ring. For every shipped hextiling (λ = 7, 19, 37, 61, standard
//! shuffling) these offsets are exactly the six unit offsets (measured by
//! `hextile_adjacency_is_hex_adjacency`): border shuffling moves cells across a border
//! between two adjacent hextiles only, never far enough to make hextiles of non-adjacent
//! hexes touch or to separate adjacent ones. So for these tilings the collar is also "every
//! tile with a hex adjacent to a hex of t" (level-k adjacency), but the table keeps the
//! definition exact for any admissible pattern.
//!
//! # Closure under subdivision
//!
//! The children of a collared tile get their collars from the parent's collar: subdivide t
//! and its ring (λ·(1 + ring) level-(k+1) tiles) and, for every child, find the owners of its
//! ring hexes among them. When the ring hexes of a child are all among hexes adjacent to the
//! parent's region — true whenever the hextile adjacency is the hex adjacency, as above — a
//! child's neighbours are children of t or of t's neighbours, so the parent's ring is always
//! large enough; a ring hex outside them is reported ([`CollarError::RingTooSmall`]) and
//! would prove the ring too small. A tile's configuration relative to its reference is
//! translation invariant (class arithmetic), so a collar is a pure key.
//!
//! [`CollarSet::build`] starts from the interior tiles of a subdivided root (every tile
//! whose ring hexes are all covered, found at the shallowest depth that has one) and
//! computes every collar reachable by subdivision. Not all of them recur: the shape
//! substitution itself has transient shapes, never the child of a shape on a cycle
//! (λ = 7, m = 3: 25 of the 77 shapes, e.g. shape 0; λ = 19: 2 of 209; λ = 37: 1 of 407), and
//! collars near a root's boundary or holding a transient shape occur only at shallow levels.
//! The set keeps the **recurrent core**: the collars with ancestor chains of every length,
//! i.e. those that occur at arbitrarily deep levels ([`CollarSet::reached`] counts the
//! pruned ones too). It is measured to be one strongly connected class
//! ([`CollarSet::is_strongly_connected`]) and the same from every root, recurrent or
//! transient (`other_roots_give_the_same_closure`): the unique closed set every collar's
//! descendants fall into. The ids are dense and canonical: the lexicographic order of the
//! packed keys (below), so they do not depend on the seeds, on the order of discovery, on
//! hash order or on the thread count.
//!
//! # Storage
//!
//! One key per id in a flat `u64` arena: the shape index, then one word per neighbour,
//!
//! ```text
//!  63            48 47            32 31                             0
//! ┌────────────────┬────────────────┬────────────────────────────────┐
//! │  q + 2¹⁵ (u16) │  r + 2¹⁵ (u16) │        neighbour shape index    │
//! └────────────────┴────────────────┴────────────────────────────────┘
//! ```
//!
//! (offset = neighbour reference − tile reference, level-k axial units), so sorting the
//! words sorts the neighbours by (q, r) of their offsets, and comparing keys as slices is the
//! canonical order. Children: λ [`CollarId`]s (u32) per id, in rank order.
//!
//! # Structural indices (Eq. 9)
//!
//! id^l(t_k) = collared id of t_{k−l} ⊕ ranks of the l steps down to t_k. Every collared
//! tile has λ children, one per rank, so every rank path is possible from every id and
//! |id^l| = |id^0|·λ^l, provided every id can be an ancestor at arbitrary depth: true by
//! construction, since only the recurrent core is kept (counting the transient collars as
//! well would overstate |id^0| with keys that deep tiles never use). The enumeration
//! ([`CollarSet::enumerate_structural_indices`]) counts distinct (ancestor id, rank path)
//! values over the recurrent ancestors ([`CollarSet::recurrent_count`]) by walking the
//! child table, and agrees with the formula for every library measured. LUT entries: |id^l|·(λ−1)/2 (supplement §4;
//! exact, λ is odd).
//!
//! # Measurements (Table 2)
//!
//! |id⁰| of the shipped libraries ([`super::shipped`], standard shuffling), release build,
//! 2 cores, by the ignored test `table2_measurement`
//! (`cargo test --release -p trihex --lib collar -- --ignored --nocapture`); the supplement's
//! figure in parentheses (corrected where its table has a typo, [`SUPPLEMENT_TABLE2`]).
//! |id^l| = |id⁰|·λ^l, confirmed by enumeration for every entry (l = 1 and 2, except l = 2
//! for λ = 61, m = 4); mean ring size 6.0 (m = 1) to 6.32 (m = 4, λ = 61): the
//! supplement's "≈ 7 polyhexes" counting the tile itself.
//!
//! ```text
//!  m \ λ        7         19               37                 61
//!  1             7         19               37                 61
//!  2           359      2 970 (3.49k)   10 084 (10.6k)     23 246 (24.8k)
//!  3         1 998     33 259 (37.4k)  147 299 (138k)     366 947 (329k, printed 32.9k)
//!  4        14 922    304 679 (176k) 1 655 792 (721k)   not shipped (1.88M)
//! ```
//!
//! (Measured with `trihex stats --lambda L --polyhex M` on the shipped libraries of the
//! standard pattern, all admissible triplets, modifier seed 3. With the authors' candidate
//! set and seed 1 the counts were within 10 % of these, and 4 571 961 for λ = 61, m = 4, a
//! key not shipped now; the ignored test `table2_measurement` recomputes every entry.)
//!
//! m = 1 gives exactly λ collars: single-hex tiles make the periodic hextiling, where the
//! class fixes the whole neighbourhood. The closure takes 5.3 s for λ = 37, m = 3 (≈ 30 MB
//! of tables), 45 s for λ = 37, m = 4 (≈ 330 MB), about 290 s for λ = 61, m = 4 (1.4 GB;
//! l = 2 is not enumerated there, its bitset would pass 2³³ bits). The counts are within
//! 10 % of the authors' for m ≤ 3 (their rules and modifier pattern differ from ours, and the
//! number of collars depends on which child configurations the rules produce), which
//! suggests the same collar notion (shape + edge-adjacent ring of same-level tiles); for
//! m = 4 ours are 1.7–2.3× theirs.

use std::collections::HashMap;

use rayon::prelude::*;

use super::polyhex::ShapeId;
use super::rules::{RuleError, RuleLibrary, Tile};
use crate::lattice::Cell;

/// Bias added to offset coordinates so they pack as unsigned 16-bit fields.
const OFFSET_BIAS: i64 = 1 << 15;

/// Parents processed per parallel batch of the closure (bounds the transient memory).
const BATCH: usize = 4096;

/// Deepest root subdivision tried when looking for interior seed tiles.
const MAX_SEED_DEPTH: u32 = 6;

/// Most tiles a seed subdivision may hold before giving up (memory bound).
const MAX_SEED_TILES: usize = 400_000;

/// Dense identifier of a collared tile in its [`CollarSet`], 0..len − 1.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(transparent)]
pub struct CollarId(u32);

impl CollarId {
    /// The index 0..len − 1.
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

impl std::fmt::Display for CollarId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "collar {}", self.0)
    }
}

/// One tile of a collar's ring.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Neighbor {
    /// Neighbour reference hex − tile reference hex, in level-k axial lattice units.
    pub offset: Cell,
    /// The neighbour's shape.
    pub shape: ShapeId,
}

/// A collared tile: a shape and its first ring (see the [module docs](self)), neighbours
/// sorted by offset (strictly: distinct tiles have distinct reference hexes).
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Collar {
    /// The tile's shape.
    pub shape: ShapeId,
    /// The ring, sorted by offset.
    pub neighbors: Vec<Neighbor>,
}

/// Why a [`Collar`] is not the first ring of a tile in a valid tiling ([`ring_defect`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RingDefect {
    /// A shape index outside the library (the tile's, or neighbour `neighbor`'s).
    ForeignShape {
        /// The neighbour index, or `None` for the tile itself.
        neighbor: Option<usize>,
    },
    /// Neighbours not strictly sorted by offset (or a repeated offset, or offset 0).
    Unsorted {
        /// The first neighbour out of order.
        neighbor: usize,
    },
    /// A neighbour whose shape class is not the class its offset gives.
    ClassMismatch {
        /// The neighbour index.
        neighbor: usize,
    },
    /// A level-(k+1) cell (offset from α·tile reference) in two regions.
    Overlap {
        /// The cell.
        cell: Cell,
    },
    /// A cell adjacent to the tile's region that no listed region covers.
    Uncovered {
        /// The cell.
        cell: Cell,
    },
    /// A listed neighbour whose region does not touch the tile's.
    NotAdjacent {
        /// The neighbour index.
        neighbor: usize,
    },
}

impl std::fmt::Display for RingDefect {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            RingDefect::ForeignShape { neighbor: None } => {
                write!(f, "the tile's shape is not in the library")
            }
            RingDefect::ForeignShape { neighbor: Some(i) } => {
                write!(f, "neighbour {i} has a shape outside the library")
            }
            RingDefect::Unsorted { neighbor } => write!(f, "neighbour {neighbor} is out of order"),
            RingDefect::ClassMismatch { neighbor } => {
                write!(f, "neighbour {neighbor}'s shape class contradicts its offset")
            }
            RingDefect::Overlap { cell } => write!(f, "cell {cell} is in two regions"),
            RingDefect::Uncovered { cell } => {
                write!(f, "cell {cell} next to the tile is in no listed region")
            }
            RingDefect::NotAdjacent { neighbor } => write!(f, "neighbour {neighbor} does not touch the tile"),
        }
    }
}

/// Errors of the collar closure; each carries the offending value.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum CollarError {
    /// An error of the rule layer (level limits of the seed subdivision).
    #[error(transparent)]
    Rule(#[from] RuleError),
    /// A child's ring hex is not covered by the children of its parent's collar: the ring
    /// is too small to make the closure (or the parent collar was not a valid ring).
    #[error(
        "the child of rank {rank} of a tile of {shape} with {neighbors} neighbours has ring hex {hex} \
         (level-(k+1) offset from α·parent reference) outside the subdivided collar"
    )]
    RingTooSmall {
        /// The parent's shape.
        shape: ShapeId,
        /// The parent's ring size.
        neighbors: usize,
        /// The child's rank.
        rank: usize,
        /// The uncovered hex.
        hex: Cell,
    },
    /// No tile of the root's subdivision down to `depth` levels has its whole ring inside.
    #[error("no interior tile in the subdivision of root {root} down to depth {depth}")]
    NoInteriorTile {
        /// The root shape.
        root: ShapeId,
        /// The deepest depth tried.
        depth: u32,
    },
    /// A seed collar that is not a valid ring.
    #[error("seed {seed} is not a valid collar: {defect}")]
    InvalidSeed {
        /// Index of the seed.
        seed: usize,
        /// What is wrong.
        defect: RingDefect,
    },
    /// No seed was given.
    #[error("at least one seed collar is needed")]
    NoSeeds,
    /// A neighbour offset that does not fit the packed 16-bit fields (never for valid rules).
    #[error("neighbour offset {offset} does not fit the packed key")]
    OffsetRange {
        /// The offset.
        offset: Cell,
    },
    /// More collared ids (or key words) than u32 can address.
    #[error("more than {limit} collared ids or key words")]
    TooMany {
        /// The limit.
        limit: u64,
    },
}

/// Adjacency tables behind the collars of one library: which hexes' irregular hextiles touch
/// (per class) and, per shape, the hexes whose owner tiles form a tile's ring.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CollarAdjacency {
    /// `hextile[c]`: sorted offsets d ≠ 0 such that the irregular hextile of a level-k hex
    /// of class c shares an edge with that of the hex at + d.
    hextile: Vec<Vec<Cell>>,
    /// `ring[s]`: sorted hex offsets (level-k units, from the reference hex) outside a tile
    /// of shape s whose irregular hextiles touch the tile's region.
    ring: Vec<Vec<Cell>>,
}

impl CollarAdjacency {
    /// The tables of `lib`'s hextiling and shapes (exact: every neighbour cell of every
    /// hextile cell is assigned its irregular parent).
    pub fn new(lib: &RuleLibrary) -> CollarAdjacency {
        let s = lib.subdivision();
        let h = lib.hextiles();
        let hextile: Vec<Vec<Cell>> = s
            .classes()
            .map(|c| {
                // The digit of class c is a level-k hex of class c; its hextile is within
                // reach 2n of α·digit, far from any coordinate limit.
                let z = s.digits()[c.index()];
                let base = s.alpha() * z;
                let mut out: Vec<Cell> = h
                    .shape(c)
                    .cells()
                    .iter()
                    .flat_map(|&d| (base + d).neighbors())
                    .map(|w| h.irregular_parent(w) - z)
                    .filter(|&d| d != Cell::ORIGIN)
                    .collect();
                out.sort_unstable();
                out.dedup();
                out
            })
            .collect();
        let shapes = lib.shapes();
        let p = shapes.polyhexes();
        let ring = shapes
            .shapes()
            .iter()
            .map(|shape| {
                let own = p.cells(shape.orientation());
                let mut out: Vec<Cell> = own
                    .iter()
                    .flat_map(|&x| {
                        let class = s.shifted_class(shape.class(), x);
                        hextile[class.index()].iter().map(move |&d| x + d)
                    })
                    .filter(|x| !own.contains(x))
                    .collect();
                out.sort_unstable();
                out.dedup();
                out
            })
            .collect();
        CollarAdjacency { hextile, ring }
    }

    /// Sorted offsets d ≠ 0 such that the irregular hextile of a hex of class index `class`
    /// touches that of the hex at + d (level-k units).
    ///
    /// # Panics
    /// If `class` ≥ λ.
    pub fn hextile_neighbors(&self, class: usize) -> &[Cell] {
        &self.hextile[class]
    }

    /// Sorted hex offsets (level-k units, from the reference hex) outside a tile of `shape`
    /// whose irregular hextiles touch the tile's region: the owners of these hexes are
    /// exactly the tile's ring.
    ///
    /// # Panics
    /// If `shape` belongs to another library.
    pub fn ring_hexes(&self, shape: ShapeId) -> &[Cell] {
        &self.ring[shape.index()]
    }

    /// True when every class's touching offsets are exactly the six unit offsets, i.e. the
    /// collar equals the ring of tiles with a level-k hex adjacent to one of the tile's.
    pub fn is_hex_adjacency(&self) -> bool {
        let mut units = Cell::NEIGHBOR_OFFSETS;
        units.sort_unstable();
        self.hextile.iter().all(|v| v.as_slice() == units)
    }
}

/// Checks that `collar` is a first ring in the sense of the [module docs](self), from cells
/// alone (independent of [`CollarAdjacency`]): shapes in the library, neighbours strictly
/// sorted by offset, shape classes consistent with offsets, regions pairwise disjoint, every
/// level-(k+1) cell adjacent to the tile's region covered by a listed region, and every
/// listed region touching the tile's. `None` if all hold.
pub fn ring_defect(lib: &RuleLibrary, collar: &Collar) -> Option<RingDefect> {
    let shapes = lib.shapes();
    let s = lib.subdivision();
    if collar.shape.index() >= shapes.len() {
        return Some(RingDefect::ForeignShape { neighbor: None });
    }
    let class = shapes.get(collar.shape).class();
    let mut previous = Cell::ORIGIN;
    for (i, nb) in collar.neighbors.iter().enumerate() {
        if nb.shape.index() >= shapes.len() {
            return Some(RingDefect::ForeignShape { neighbor: Some(i) });
        }
        if nb.offset == Cell::ORIGIN || (i > 0 && nb.offset <= previous) {
            return Some(RingDefect::Unsorted { neighbor: i });
        }
        previous = nb.offset;
        if shapes.get(nb.shape).class() != s.shifted_class(class, nb.offset) {
            return Some(RingDefect::ClassMismatch { neighbor: i });
        }
    }
    // Owner of every cell: usize::MAX for the tile, i for neighbour i.
    let mut owner: HashMap<Cell, usize> = HashMap::new();
    let regions = std::iter::once((usize::MAX, Cell::ORIGIN, collar.shape))
        .chain(collar.neighbors.iter().enumerate().map(|(i, nb)| (i, nb.offset, nb.shape)));
    for (who, offset, shape) in regions {
        let base = s.alpha() * offset;
        for &c in shapes.get(shape).cells() {
            if owner.insert(base + c, who).is_some() {
                return Some(RingDefect::Overlap { cell: base + c });
            }
        }
    }
    let mut touched = vec![false; collar.neighbors.len()];
    let mut uncovered: Option<Cell> = None;
    for &c in shapes.get(collar.shape).cells() {
        for w in c.neighbors() {
            match owner.get(&w) {
                None => uncovered = Some(uncovered.map_or(w, |u| u.min(w))),
                Some(&usize::MAX) => {}
                Some(&i) => touched[i] = true,
            }
        }
    }
    if let Some(cell) = uncovered {
        return Some(RingDefect::Uncovered { cell });
    }
    touched.iter().position(|&t| !t).map(|neighbor| RingDefect::NotAdjacent { neighbor })
}

/// Packs one neighbour (see the bit layout in the [module docs](self)).
fn pack(offset: Cell, shape: ShapeId) -> Result<u64, CollarError> {
    let (q, r) = (offset.q() + OFFSET_BIAS, offset.r() + OFFSET_BIAS);
    let range = 0..(1i64 << 16);
    if !range.contains(&q) || !range.contains(&r) {
        return Err(CollarError::OffsetRange { offset });
    }
    Ok((q as u64) << 48 | (r as u64) << 32 | shape.index() as u64)
}

/// Inverse of [`pack`].
fn unpack(word: u64) -> Neighbor {
    let q = (word >> 48) as i64 - OFFSET_BIAS;
    let r = ((word >> 32) & 0xffff) as i64 - OFFSET_BIAS;
    Neighbor { offset: Cell::new(q, r), shape: ShapeId::from_index_unchecked((word & 0xffff_ffff) as usize) }
}

/// The packed key of a collar: shape, then its packed neighbours (sorted).
fn key_of(collar: &Collar) -> Result<Vec<u64>, CollarError> {
    let mut key = Vec::with_capacity(collar.neighbors.len() + 1);
    key.push(collar.shape.index() as u64);
    for nb in &collar.neighbors {
        key.push(pack(nb.offset, nb.shape)?);
    }
    key[1..].sort_unstable();
    Ok(key)
}

fn collar_of_key(key: &[u64]) -> Collar {
    Collar {
        shape: ShapeId::from_index_unchecked(key[0] as usize),
        neighbors: key[1..].iter().map(|&w| unpack(w)).collect(),
    }
}

/// Flat list of keys: `words[starts[i]..starts[i + 1]]` is key i.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
struct KeyArena {
    words: Vec<u64>,
    starts: Vec<u32>,
}

impl KeyArena {
    fn new() -> Self {
        KeyArena { words: Vec::new(), starts: vec![0] }
    }

    fn len(&self) -> usize {
        self.starts.len() - 1
    }

    fn get(&self, i: usize) -> &[u64] {
        &self.words[self.starts[i] as usize..self.starts[i + 1] as usize]
    }

    fn push(&mut self, key: &[u64]) -> Result<(), CollarError> {
        self.words.extend_from_slice(key);
        let end =
            u32::try_from(self.words.len()).map_err(|_| CollarError::TooMany { limit: u32::MAX.into() })?;
        self.starts.push(end);
        Ok(())
    }
}

/// Deterministic hash of a key (splitmix64-style mixing of every word).
fn key_hash(key: &[u64]) -> u64 {
    let mut h: u64 = 0x243f_6a88_85a3_08d3 ^ key.len() as u64;
    for &x in key {
        h = (h ^ x).wrapping_mul(0x9e37_79b9_7f4a_7c15);
        h ^= h >> 29;
    }
    h = (h ^ (h >> 32)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    h ^ (h >> 31)
}

/// Key interning: arena + hash → first id, with collision chains.
struct Interner {
    keys: KeyArena,
    first: HashMap<u64, u32>,
    next: Vec<u32>,
}

impl Interner {
    fn new() -> Self {
        Interner { keys: KeyArena::new(), first: HashMap::new(), next: Vec::new() }
    }

    /// The id of `key`, and whether it is new.
    fn intern(&mut self, key: &[u64]) -> Result<(u32, bool), CollarError> {
        let h = key_hash(key);
        let mut at = self.first.get(&h).copied().unwrap_or(u32::MAX);
        let mut last = u32::MAX;
        while at != u32::MAX {
            if self.keys.get(at as usize) == key {
                return Ok((at, false));
            }
            last = at;
            at = self.next[at as usize];
        }
        let id = u32::try_from(self.keys.len())
            .ok()
            .filter(|&i| i != u32::MAX)
            .ok_or(CollarError::TooMany { limit: u64::from(u32::MAX) })?;
        self.keys.push(key)?;
        self.next.push(u32::MAX);
        if last == u32::MAX {
            self.first.insert(h, id);
        } else {
            self.next[last as usize] = id;
        }
        Ok((id, true))
    }
}

/// The λ child keys of one parent: flat words and the end of each key.
type ChildKeys = (Vec<u64>, Vec<usize>);

/// Per-thread scratch of the subdivision step.
#[derive(Default)]
struct Scratch {
    /// Local level-(k+1) tiles: (shape index, reference offset from α·parent reference).
    tiles: Vec<(u32, Cell)>,
    grid: Vec<u32>,
    owners: Vec<u32>,
}

/// What the closure needs of a library, precomputed.
struct Builder<'a> {
    lib: &'a RuleLibrary,
    adjacency: CollarAdjacency,
    alpha: Cell,
    lambda: usize,
}

impl<'a> Builder<'a> {
    fn new(lib: &'a RuleLibrary) -> Self {
        let s = lib.subdivision();
        Builder { lib, adjacency: CollarAdjacency::new(lib), alpha: s.alpha(), lambda: s.class_count() }
    }

    fn hexes(&self, shape: u32) -> &[Cell] {
        let shapes = self.lib.shapes();
        shapes.polyhexes().cells(shapes.get(ShapeId::from_index_unchecked(shape as usize)).orientation())
    }

    /// The packed keys of the λ children of the collar `key`, in rank order, appended to
    /// `out` with their end positions in `ends`.
    fn child_keys(
        &self,
        key: &[u64],
        scratch: &mut Scratch,
        out: &mut Vec<u64>,
        ends: &mut Vec<usize>,
    ) -> Result<(), CollarError> {
        let parent_shape = ShapeId::from_index_unchecked(key[0] as usize);
        scratch.tiles.clear();
        let parents = std::iter::once((key[0] as u32, Cell::ORIGIN))
            .chain(key[1..].iter().map(|&w| unpack(w)).map(|nb| (nb.shape.index() as u32, nb.offset)));
        for (shape, offset) in parents {
            let base = self.alpha * offset;
            for c in self.lib.rule(ShapeId::from_index_unchecked(shape as usize)).children() {
                scratch.tiles.push((c.shape.index() as u32, base + c.reference));
            }
        }
        // Dense owner grid over the bounding box of all local hexes.
        let (mut q0, mut q1, mut r0, mut r1) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
        for &(shape, reference) in &scratch.tiles {
            for &h in self.hexes(shape) {
                let c = reference + h;
                (q0, q1, r0, r1) = (q0.min(c.q()), q1.max(c.q()), r0.min(c.r()), r1.max(c.r()));
            }
        }
        let width = (q1 - q0 + 1) as usize;
        let height = (r1 - r0 + 1) as usize;
        scratch.grid.clear();
        scratch.grid.resize(width * height, u32::MAX);
        let slot = |c: Cell| -> Option<usize> {
            let (dq, dr) = (c.q() - q0, c.r() - r0);
            (dq >= 0 && dr >= 0 && (dq as usize) < width && (dr as usize) < height)
                .then(|| dr as usize * width + dq as usize)
        };
        for (i, &(shape, reference)) in scratch.tiles.iter().enumerate() {
            for &h in self.hexes(shape) {
                if let Some(at) = slot(reference + h) {
                    scratch.grid[at] = i as u32;
                }
            }
        }
        for rank in 0..self.lambda {
            let (shape, reference) = scratch.tiles[rank];
            scratch.owners.clear();
            for &x in self.adjacency.ring_hexes(ShapeId::from_index_unchecked(shape as usize)) {
                let hex = reference + x;
                match slot(hex).map(|at| scratch.grid[at]) {
                    Some(j) if j != u32::MAX => scratch.owners.push(j),
                    _ => {
                        return Err(CollarError::RingTooSmall {
                            shape: parent_shape,
                            neighbors: key.len() - 1,
                            rank,
                            hex,
                        });
                    }
                }
            }
            scratch.owners.sort_unstable();
            scratch.owners.dedup();
            let start = out.len();
            out.push(u64::from(shape));
            for &j in &scratch.owners {
                let (s, r) = scratch.tiles[j as usize];
                out.push(pack(r - reference, ShapeId::from_index_unchecked(s as usize))?);
            }
            out[start + 1..].sort_unstable();
            ends.push(out.len());
        }
        Ok(())
    }

    /// The collars of the interior tiles (whole ring present) of the subdivision of a
    /// level-0 root of `root`, at the shallowest depth that has any; sorted, distinct.
    fn seeds(&self, root: ShapeId) -> Result<Vec<Collar>, CollarError> {
        let lib = self.lib;
        let s = lib.subdivision();
        let class = lib.shapes().get(root).class();
        let mut tiles = vec![Tile { level: 0, shape: root, reference: s.digits()[class.index()] }];
        let mut depth = 0;
        loop {
            if depth >= MAX_SEED_DEPTH.min(s.max_level()) || tiles.len() * self.lambda > MAX_SEED_TILES {
                return Err(CollarError::NoInteriorTile { root, depth });
            }
            let mut next = Vec::with_capacity(tiles.len() * self.lambda);
            for t in &tiles {
                next.extend(lib.children(t)?);
            }
            tiles = next;
            depth += 1;
            let mut owner: HashMap<Cell, usize> = HashMap::new();
            for (i, t) in tiles.iter().enumerate() {
                for h in lib.tile_hexes(t) {
                    owner.insert(h, i);
                }
            }
            let mut found: Vec<Collar> = Vec::new();
            'tiles: for t in &tiles {
                let mut ring: Vec<usize> = Vec::new();
                for &x in self.adjacency.ring_hexes(t.shape) {
                    match owner.get(&(t.reference + x)) {
                        Some(&j) => ring.push(j),
                        None => continue 'tiles,
                    }
                }
                ring.sort_unstable();
                ring.dedup();
                let mut neighbors: Vec<Neighbor> = ring
                    .iter()
                    .map(|&j| Neighbor { offset: tiles[j].reference - t.reference, shape: tiles[j].shape })
                    .collect();
                neighbors.sort_unstable();
                found.push(Collar { shape: t.shape, neighbors });
            }
            if !found.is_empty() {
                found.sort_unstable();
                found.dedup();
                return Ok(found);
            }
        }
    }

    /// The closure of `seeds` (packed keys), canonically numbered.
    fn closure(&self, seeds: &[Vec<u64>]) -> Result<CollarSet, CollarError> {
        let lambda = self.lambda;
        let mut interner = Interner::new();
        for key in seeds {
            interner.intern(key)?;
        }
        // children[id·λ + rank], provisional ids.
        let mut children: Vec<u32> = Vec::new();
        let mut done = 0;
        while done < interner.keys.len() {
            let batch_end = interner.keys.len().min(done + BATCH);
            let results: Vec<Result<ChildKeys, CollarError>> = (done..batch_end)
                .into_par_iter()
                .map_init(Scratch::default, |scratch, id| {
                    let mut out = Vec::new();
                    let mut ends = Vec::with_capacity(lambda);
                    self.child_keys(interner.keys.get(id), scratch, &mut out, &mut ends)?;
                    Ok((out, ends))
                })
                .collect();
            for result in results {
                let (out, ends) = result?;
                let mut start = 0;
                for end in ends {
                    let (id, _) = interner.intern(&out[start..end])?;
                    children.push(id);
                    start = end;
                }
            }
            done = batch_end;
        }
        // Keep the recurrent core, numbered in the lexicographic order of the keys.
        let keys = interner.keys;
        let reached = keys.len();
        let keep = recurrent_core(reached, lambda, &children);
        let mut order: Vec<u32> = (0..reached as u32).filter(|&i| keep[i as usize]).collect();
        order.par_sort_unstable_by(|&a, &b| keys.get(a as usize).cmp(keys.get(b as usize)));
        let mut new_of_old = vec![u32::MAX; reached];
        for (new, &old) in order.iter().enumerate() {
            new_of_old[old as usize] = new as u32;
        }
        let n = order.len();
        let mut sorted = KeyArena::new();
        sorted.starts.reserve_exact(n);
        let mut kids = Vec::with_capacity(n * lambda);
        for &old in &order {
            sorted.push(keys.get(old as usize))?;
            let row = &children[old as usize * lambda..(old as usize + 1) * lambda];
            // Children of recurrent ids are recurrent (the core is closed).
            kids.extend(row.iter().map(|&c| CollarId(new_of_old[c as usize])));
        }
        sorted.words.shrink_to_fit();
        Ok(CollarSet {
            lambda: lambda as u32,
            polyhex: self.lib.shapes().polyhexes().cell_count() as u32,
            keys: sorted,
            children: kids,
            reached,
        })
    }
}

/// The recurrent core of a child map (`children[id·λ + rank]`, ids 0..n): the ids with
/// ancestor chains of every length, i.e. reachable from a cycle, found by repeatedly
/// removing ids that no remaining id has as a child (Kahn's pruning, O(n·λ)). The core is
/// closed under children and equals the eventual image of the child map.
fn recurrent_core(n: usize, lambda: usize, children: &[u32]) -> Vec<bool> {
    let mut indegree = vec![0u32; n];
    for &c in children {
        indegree[c as usize] += 1;
    }
    let mut keep = vec![true; n];
    let mut queue: Vec<usize> = (0..n).filter(|&i| indegree[i] == 0).collect();
    while let Some(i) = queue.pop() {
        keep[i] = false;
        for &c in &children[i * lambda..(i + 1) * lambda] {
            indegree[c as usize] -= 1;
            if indegree[c as usize] == 0 {
                queue.push(c as usize);
            }
        }
    }
    keep
}

/// All collared tiles of a library reachable by subdivision from legal seeds, densely and
/// canonically numbered (see the [module docs](self)).
///
/// Invariants: ids 0..len − 1 are the collars in the lexicographic order of their packed
/// keys; `child(id, r)` is the collar of the rank-r child of a tile with collar `id`, and
/// is always an id of the set (closed).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CollarSet {
    lambda: u32,
    polyhex: u32,
    keys: KeyArena,
    /// λ per id, rank order.
    children: Vec<CollarId>,
    /// Collars reached from the seeds, transient ones included (before pruning).
    reached: usize,
}

impl CollarSet {
    /// The closure from the interior tiles of the subdivided root of shape index 0.
    /// Errors: see [`CollarSet::build_from_root`].
    pub fn build(lib: &RuleLibrary) -> Result<CollarSet, CollarError> {
        let root = lib.shapes().ids().next().ok_or(CollarError::NoSeeds)?;
        CollarSet::build_from_root(lib, root)
    }

    /// The closure from the interior tiles (every ring hex covered) of the subdivision of a
    /// level-0 tile of shape `root`, at the shallowest depth (≤ 6) that has one.
    /// Errors: [`CollarError::NoInteriorTile`], [`CollarError::RingTooSmall`] (never for a
    /// valid library: see the [module docs](self)), [`CollarError::TooMany`].
    ///
    /// # Panics
    /// If `root` belongs to another library.
    pub fn build_from_root(lib: &RuleLibrary, root: ShapeId) -> Result<CollarSet, CollarError> {
        let builder = Builder::new(lib);
        let seeds = builder.seeds(root)?;
        let keys: Vec<Vec<u64>> = seeds.iter().map(key_of).collect::<Result<_, _>>()?;
        builder.closure(&keys)
    }

    /// The closure of the given collars, each first checked by [`ring_defect`]
    /// ([`CollarError::InvalidSeed`]); [`CollarError::NoSeeds`] if empty.
    pub fn build_from_seeds(lib: &RuleLibrary, seeds: &[Collar]) -> Result<CollarSet, CollarError> {
        if seeds.is_empty() {
            return Err(CollarError::NoSeeds);
        }
        for (seed, collar) in seeds.iter().enumerate() {
            if let Some(defect) = ring_defect(lib, collar) {
                return Err(CollarError::InvalidSeed { seed, defect });
            }
        }
        CollarSet::build_from_unchecked_seeds(lib, seeds)
    }

    /// [`CollarSet::build_from_seeds`] without the seed check (negative controls).
    pub(crate) fn build_from_unchecked_seeds(
        lib: &RuleLibrary,
        seeds: &[Collar],
    ) -> Result<CollarSet, CollarError> {
        let mut keys: Vec<Vec<u64>> = seeds.iter().map(key_of).collect::<Result<_, _>>()?;
        keys.sort_unstable();
        keys.dedup();
        Builder::new(lib).closure(&keys)
    }

    /// The number of collared ids N = |id⁰|.
    pub fn len(&self) -> usize {
        self.keys.len()
    }

    /// Never true for a built set (there is at least one seed).
    pub fn is_empty(&self) -> bool {
        self.keys.len() == 0
    }

    /// λ of the library it was built from.
    pub fn lambda(&self) -> u32 {
        self.lambda
    }

    /// Polyhex size m of the library it was built from.
    pub fn polyhex(&self) -> u32 {
        self.polyhex
    }

    /// All ids in order.
    pub fn ids(&self) -> impl ExactSizeIterator<Item = CollarId> + use<> {
        (0..self.len() as u32).map(CollarId)
    }

    /// The id of index `index`, if below [`CollarSet::len`].
    pub fn id_from_index(&self, index: usize) -> Option<CollarId> {
        (index < self.len()).then_some(CollarId(index as u32))
    }

    /// The number of collars the closure reached from its seeds, transient ones included;
    /// [`CollarSet::len`] of them are recurrent and kept (see the [module docs](self)).
    pub fn reached(&self) -> usize {
        self.reached
    }

    /// The shape of collared tile `id`.
    ///
    /// # Panics
    /// If `id` belongs to a larger set.
    pub fn shape(&self, id: CollarId) -> ShapeId {
        ShapeId::from_index_unchecked(self.keys.get(id.index())[0] as usize)
    }

    /// The ring of `id`, sorted by offset.
    ///
    /// # Panics
    /// If `id` belongs to a larger set.
    pub fn neighbors(&self, id: CollarId) -> impl ExactSizeIterator<Item = Neighbor> + '_ {
        self.keys.get(id.index())[1..].iter().map(|&w| unpack(w))
    }

    /// The collar (shape and ring) of `id`.
    ///
    /// # Panics
    /// If `id` belongs to a larger set.
    pub fn collar(&self, id: CollarId) -> Collar {
        collar_of_key(self.keys.get(id.index()))
    }

    /// The id of `collar` (neighbours in any order), if it is in the set (binary search).
    pub fn id_of(&self, collar: &Collar) -> Option<CollarId> {
        let key = key_of(collar).ok()?;
        let (mut lo, mut hi) = (0, self.len());
        while lo < hi {
            let mid = (lo + hi) / 2;
            match self.keys.get(mid).cmp(&key) {
                std::cmp::Ordering::Less => lo = mid + 1,
                std::cmp::Ordering::Greater => hi = mid,
                std::cmp::Ordering::Equal => return Some(CollarId(mid as u32)),
            }
        }
        None
    }

    /// The collared id of the child of rank `rank` of a tile with collar `id`.
    ///
    /// # Panics
    /// If `rank` ≥ λ or `id` belongs to a larger set.
    pub fn child(&self, id: CollarId, rank: usize) -> CollarId {
        assert!(rank < self.lambda as usize, "rank {rank} ≥ λ = {}", self.lambda);
        self.children[id.index() * self.lambda as usize + rank]
    }

    /// The collared ids of the λ children of `id`, in rank order.
    ///
    /// # Panics
    /// If `id` belongs to a larger set.
    pub fn children(&self, id: CollarId) -> &[CollarId] {
        let l = self.lambda as usize;
        &self.children[id.index() * l..(id.index() + 1) * l]
    }

    /// Bytes held by the set's tables (capacities: keys, key starts, children).
    pub fn memory_bytes(&self) -> usize {
        self.keys.words.capacity() * 8
            + self.keys.starts.capacity() * 4
            + self.children.capacity() * 4
            + std::mem::size_of::<Self>()
    }

    /// Mean ring size (neighbours per collared tile).
    pub fn mean_ring(&self) -> f64 {
        if self.is_empty() {
            return 0.0;
        }
        (self.keys.words.len() - self.len()) as f64 / self.len() as f64
    }

    /// The recurrent ids of this set's child map (all of them for a built set), as a bit per
    /// id (see [`recurrent_core`]).
    fn recurrent(&self) -> Vec<bool> {
        let raw: Vec<u32> = self.children.iter().map(|c| c.0).collect();
        recurrent_core(self.len(), self.lambda as usize, &raw)
    }

    /// True if every id reaches every other by subdivision (one strongly connected class):
    /// then the set is the unique closed set of collars that every collar's descendants
    /// reach. Forward and backward search from id 0.
    pub fn is_strongly_connected(&self) -> bool {
        let n = self.len();
        if n == 0 {
            return true;
        }
        let search = |edges: &dyn Fn(usize, &mut Vec<usize>)| -> bool {
            let mut seen = vec![false; n];
            seen[0] = true;
            let (mut stack, mut out) = (vec![0usize], Vec::new());
            let mut count = 1;
            while let Some(i) = stack.pop() {
                out.clear();
                edges(i, &mut out);
                for &j in &out {
                    if !seen[j] {
                        seen[j] = true;
                        count += 1;
                        stack.push(j);
                    }
                }
            }
            count == n
        };
        let l = self.lambda as usize;
        // Reverse adjacency in CSR form.
        let mut start = vec![0u32; n + 1];
        for c in &self.children {
            start[c.index() + 1] += 1;
        }
        for i in 0..n {
            start[i + 1] += start[i];
        }
        let mut fill = start.clone();
        let mut parents = vec![0u32; self.children.len()];
        for (e, c) in self.children.iter().enumerate() {
            parents[fill[c.index()] as usize] = (e / l) as u32;
            fill[c.index()] += 1;
        }
        search(&|i, out| out.extend(self.children[i * l..(i + 1) * l].iter().map(|c| c.index())))
            && search(&|i, out| {
                out.extend(parents[start[i] as usize..start[i + 1] as usize].iter().map(|&p| p as usize))
            })
    }

    /// The number of recurrent ids (see [`CollarSet::enumerate_structural_indices`]); equal to
    /// [`CollarSet::len`] when every collar can be the ancestor t_{k−l} of a deep tile.
    pub fn recurrent_count(&self) -> usize {
        self.recurrent().iter().filter(|&&b| b).count()
    }

    /// |id^l| for l = 0, 1, 2 by the formula |id⁰|·λ^l (Eq. 9).
    pub fn structural_index_counts(&self) -> StructuralIndexCounts {
        let n = self.len() as u64;
        let l = u64::from(self.lambda);
        StructuralIndexCounts { l0: n, l1: n * l, l2: n * l * l }
    }

    /// LUT entries |id^l|·(λ − 1)/2 for l = 0, 1, 2 (exact: λ is odd).
    pub fn lut_entries(&self) -> StructuralIndexCounts {
        let c = self.structural_index_counts();
        let half = u64::from(self.lambda - 1) / 2;
        StructuralIndexCounts { l0: c.l0 * half, l1: c.l1 * half, l2: c.l2 * half }
    }

    /// |id^depth| by enumeration: the number of distinct (ancestor id, rank path) values
    /// obtained by walking every rank path of length `depth` down from every recurrent
    /// ancestor, each value marked in a bitset indexed id·λ^depth + path, the path's child
    /// ids checked to exist. `None` if the bitset would exceed `max_bits` bits.
    pub fn enumerate_structural_indices(&self, depth: u32, max_bits: u64) -> Option<u64> {
        let l = u64::from(self.lambda);
        let paths = l.checked_pow(depth)?;
        let bits = (self.len() as u64).checked_mul(paths)?;
        if bits > max_bits {
            return None;
        }
        let recurrent = self.recurrent();
        let mut seen = vec![0u64; bits.div_ceil(64) as usize];
        let mut stack: Vec<(CollarId, u32, u64)> = Vec::new();
        for a in self.ids().filter(|a| recurrent[a.index()]) {
            stack.push((a, 0, 0));
            while let Some((id, d, path)) = stack.pop() {
                if d == depth {
                    let bit = a.index() as u64 * paths + path;
                    seen[(bit / 64) as usize] |= 1 << (bit % 64);
                    continue;
                }
                for (rank, &c) in self.children(id).iter().enumerate() {
                    if c.index() < self.len() {
                        stack.push((c, d + 1, path * l + rank as u64));
                    }
                }
            }
        }
        Some(seen.iter().map(|w| u64::from(w.count_ones())).sum())
    }
}

/// Counts for structural-index depths l = 0, 1, 2 (index counts or LUT entries).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub struct StructuralIndexCounts {
    /// Depth 0.
    pub l0: u64,
    /// Depth 1 (the paper's choice).
    pub l1: u64,
    /// Depth 2.
    pub l2: u64,
}

/// One cell of the supplement's Table 2: |id^l| and its LUT entries as printed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table2Entry {
    /// Polyhex size m.
    pub m: u32,
    /// λ.
    pub lambda: u32,
    /// Depth l.
    pub depth: u32,
    /// |id^l| as printed.
    pub ids: f64,
    /// LUT entries as printed (parentheses).
    pub lut: f64,
}

/// The supplement's Table 2 as printed (λ = 19, 37, 61 × m = 2, 3, 4 × l = 0, 1, 2), typos
/// included. Checked against the formulas |id^l| = |id⁰|·λ^l and |LUT| = |id^l|·(λ−1)/2 by
/// `supplement_table2_typos_are_the_known_ones`; the inconsistent entries are:
///
/// - m = 2, λ = 61, l = 0: LUT "744M" for 24.8k·30 = 744k;
/// - m = 2, λ = 37, l = 1: "39.3k (707k)" for 10.6k·37 = 392k (7.06M), both a factor 10 off
///   (l = 2, 14.5M = 392k·37, confirms 392k);
/// - m = 3, λ = 61, l = 0: "32.9k (987M)" for 20.0M/61 = 328k (9.8M): a factor 10 in the
///   count, and the LUT fits neither 32.9k·30 = 987k nor 328k·30 = 9.8M;
/// - m = 4, λ = 61, l = 1: LUT "4.32B" for 114M·30 = 3.42B (transposed digits);
/// - m = 4, λ = 37, l = 2: "63.7M (573M)" repeats λ = 19; the formula gives
///   26.7M·37 = 988M (17.8B).
pub const SUPPLEMENT_TABLE2: [Table2Entry; 27] = {
    const fn e(m: u32, lambda: u32, depth: u32, ids: f64, lut: f64) -> Table2Entry {
        Table2Entry { m, lambda, depth, ids, lut }
    }
    [
        e(2, 19, 0, 3.49e3, 31.4e3),
        e(2, 37, 0, 10.6e3, 191e3),
        e(2, 61, 0, 24.8e3, 744e6),
        e(2, 19, 1, 66.2e3, 595e3),
        e(2, 37, 1, 39.3e3, 707e3),
        e(2, 61, 1, 1.51e6, 45.3e6),
        e(2, 19, 2, 1.26e6, 11.3e6),
        e(2, 37, 2, 14.5e6, 261e6),
        e(2, 61, 2, 92.4e6, 2.77e9),
        e(3, 19, 0, 37.4e3, 337e3),
        e(3, 37, 0, 138e3, 2.48e6),
        e(3, 61, 0, 32.9e3, 987e6),
        e(3, 19, 1, 710e3, 6.39e6),
        e(3, 37, 1, 5.10e6, 91.8e6),
        e(3, 61, 1, 20.0e6, 600e6),
        e(3, 19, 2, 13.5e6, 122e6),
        e(3, 37, 2, 189e6, 3.40e9),
        e(3, 61, 2, 1.22e9, 36.6e9),
        e(4, 19, 0, 176e3, 1.58e6),
        e(4, 37, 0, 721e3, 13.0e6),
        e(4, 61, 0, 1.88e6, 56.4e6),
        e(4, 19, 1, 3.35e6, 30.15e6),
        e(4, 37, 1, 26.7e6, 480e6),
        e(4, 61, 1, 114e6, 4.32e9),
        e(4, 19, 2, 63.7e6, 573e6),
        e(4, 37, 2, 63.7e6, 573e6),
        e(4, 61, 2, 6.98e9, 209e9),
    ]
};

/// The printed Table 2 entry for (m, λ, l), if the table has one.
pub fn supplement_table2(m: u32, lambda: u32, depth: u32) -> Option<Table2Entry> {
    SUPPLEMENT_TABLE2.iter().copied().find(|e| e.m == m && e.lambda == lambda && e.depth == depth)
}

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;
    use crate::lattice::Subdivision;
    use crate::tiling::rules::tests::{hextiles, quick, small_library};
    use crate::tiling::{Hextiling, LibraryKey, ShuffleMode, TripletCandidates, library};

    fn small_set() -> &'static CollarSet {
        static SET: std::sync::OnceLock<CollarSet> = std::sync::OnceLock::new();
        SET.get_or_init(|| CollarSet::build(small_library()).unwrap())
    }

    /// Measured support of the collar definition: for every λ, with the standard shuffling
    /// and with random admissible patterns, the irregular hextiles that touch a hextile are
    /// exactly those of its six hex neighbours (so the collar is also the hex-adjacency ring),
    /// measured from cells over every offset up to hex distance 3 (the hexes at distance 2
    /// and 3 are the ones that could break it and are seen not to touch).
    #[test]
    fn hextile_adjacency_is_hex_adjacency() {
        let mut units = Cell::NEIGHBOR_OFFSETS;
        units.sort_unstable();
        for s in Subdivision::ALL {
            let mut tilings = vec![hextiles(s)];
            for seed in 1..4 {
                if let Ok(h) =
                    Hextiling::new(s, ShuffleMode::Random { candidates: TripletCandidates::default(), seed })
                {
                    tilings.push(h);
                }
            }
            for h in tilings {
                for c in s.classes() {
                    let z = s.digits()[c.index()];
                    let own: HashSet<Cell> = h.irregular_hextile(z).unwrap().collect();
                    let mut touching = Vec::new();
                    for d in crate::lattice::hex_ball(3).filter(|&d| d != Cell::ORIGIN) {
                        let other: HashSet<Cell> = h.irregular_hextile(z + d).unwrap().collect();
                        assert!(own.is_disjoint(&other));
                        if own.iter().any(|w| w.neighbors().iter().any(|x| other.contains(x))) {
                            touching.push(d);
                        }
                    }
                    touching.sort_unstable();
                    assert_eq!(touching, units, "λ = {}, class {}", s.lambda(), c.index());
                }
            }
        }
        // And the table computed from irregular parents says the same for the libraries.
        assert!(CollarAdjacency::new(small_library()).is_hex_adjacency());
    }

    /// The closure is closed (every child id exists, λ children per id), every collar is a
    /// full first ring by cells ([`ring_defect`]), every id is recurrent, the shapes that occur
    /// are exactly the recurrent shapes of the substitution (computed here from the rules
    /// alone), the set is one strongly connected class, and lookups round-trip.
    #[test]
    fn closure_is_closed_and_rings_are_full() {
        let lib = small_library();
        let set = small_set();
        assert!(set.len() > 77, "{} collared ids", set.len());
        assert_eq!(set.children.len(), set.len() * 7);
        let mut shapes = HashSet::new();
        for id in set.ids() {
            assert!(set.children(id).iter().all(|c| c.index() < set.len()));
            let collar = set.collar(id);
            assert_eq!(ring_defect(lib, &collar), None, "{id}");
            assert_eq!(set.id_of(&collar), Some(id));
            assert_eq!(set.shape(id), collar.shape);
            assert_eq!(set.neighbors(id).len(), collar.neighbors.len());
            // The children's shapes are the rule's.
            for (rank, c) in lib.rule(collar.shape).children().iter().enumerate() {
                assert_eq!(set.shape(set.child(id, rank)), c.shape);
            }
            shapes.insert(collar.shape);
        }
        // Recurrent shapes: those on a cycle of the shape → child-shape graph.
        let n = lib.rules().len();
        let on_cycle = |s0: usize| {
            let (mut seen, mut stack) = (vec![false; n], vec![s0]);
            while let Some(x) = stack.pop() {
                for c in lib.rules()[x].children() {
                    if !std::mem::replace(&mut seen[c.shape.index()], true) {
                        stack.push(c.shape.index());
                    }
                }
            }
            seen[s0]
        };
        let recurrent_shapes: HashSet<ShapeId> = lib.shapes().ids().filter(|s| on_cycle(s.index())).collect();
        assert_eq!(shapes, recurrent_shapes);
        assert!(recurrent_shapes.len() < n, "the λ = 7 library has transient shapes (control)");
        assert_eq!(set.recurrent_count(), set.len());
        assert!(set.reached() > set.len(), "the root's seeds include transient collars");
        assert!(set.is_strongly_connected());
        // Canonical order: keys strictly increasing.
        for i in 1..set.len() {
            assert!(set.keys.get(i - 1) < set.keys.get(i));
        }
    }

    /// Collars by geometry alone: the owner (tile index) of every level-(L+1) cell of the
    /// subdivision, the neighbours of a tile being the owners of cells adjacent to its
    /// region; a tile is interior if all those cells have an owner.
    fn direct_collars(lib: &RuleLibrary, tiles: &[Tile]) -> Vec<Option<Collar>> {
        let h = lib.hextiles();
        let region = |t: &Tile| -> Vec<Cell> {
            lib.tile_hexes(t).iter().flat_map(|&x| h.irregular_hextile(x).unwrap()).collect()
        };
        let mut owner: HashMap<Cell, usize> = HashMap::new();
        for (i, t) in tiles.iter().enumerate() {
            for c in region(t) {
                assert!(owner.insert(c, i).is_none(), "tiles overlap");
            }
        }
        tiles
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let mut ring = Vec::new();
                for c in region(t) {
                    for w in c.neighbors() {
                        match owner.get(&w) {
                            None => return None,
                            Some(&j) if j != i => ring.push(j),
                            _ => {}
                        }
                    }
                }
                ring.sort_unstable();
                ring.dedup();
                let mut neighbors: Vec<Neighbor> = ring
                    .iter()
                    .map(|&j| Neighbor { offset: tiles[j].reference - t.reference, shape: tiles[j].shape })
                    .collect();
                neighbors.sort_unstable();
                Some(Collar { shape: t.shape, neighbors })
            })
            .collect()
    }

    /// Independent slow reference: the patch of a collar (its tile and ring as level-0 tiles)
    /// subdivided 3 levels with `RuleLibrary::children`; the collar of every interior tile of
    /// every level, computed by geometry, is in the set (level 0: the centre's is the collar
    /// itself), and for every interior tile with an interior parent, child(parent id, rank)
    /// is its directly computed id. Four patches spread over the set.
    #[test]
    fn direct_geometry_agrees_with_closure() {
        let lib = small_library();
        let set = small_set();
        let s = lib.subdivision();
        let (mut checked, mut predicted) = (0, 0);
        for pick in [0, set.len() / 3, 2 * set.len() / 3, set.len() - 1] {
            let collar = set.collar(set.id_from_index(pick).unwrap());
            let z0 = s.digits()[lib.shapes().get(collar.shape).class().index()];
            let mut tiles: Vec<Tile> = std::iter::once(Tile { level: 0, shape: collar.shape, reference: z0 })
                .chain(collar.neighbors.iter().map(|nb| Tile {
                    level: 0,
                    shape: nb.shape,
                    reference: z0 + nb.offset,
                }))
                .collect();
            let lookup = |c: &Collar| set.id_of(c).unwrap_or_else(|| panic!("{c:?} is not in the set"));
            let direct = direct_collars(lib, &tiles);
            assert_eq!(direct[0].as_ref(), Some(&collar), "the centre's ring is the collar");
            assert!(direct[1..].iter().all(Option::is_none), "ring tiles lack their outer ring");
            let mut previous: Vec<Option<CollarId>> = direct.iter().map(|c| c.as_ref().map(lookup)).collect();
            for level in 1..=3 {
                let parents = std::mem::take(&mut tiles);
                let mut parent_of = Vec::new();
                for (p, t) in parents.iter().enumerate() {
                    for (rank, c) in lib.children(t).unwrap().enumerate() {
                        tiles.push(c);
                        parent_of.push((p, rank));
                    }
                }
                let ids: Vec<Option<CollarId>> =
                    direct_collars(lib, &tiles).iter().map(|c| c.as_ref().map(lookup)).collect();
                for (i, id) in ids.iter().enumerate() {
                    let (p, rank) = parent_of[i];
                    if let (Some(id), Some(pid)) = (id, previous[p]) {
                        assert_eq!(set.child(pid, rank), *id, "level {level}");
                        predicted += 1;
                    }
                    checked += usize::from(id.is_some());
                }
                previous = ids;
            }
        }
        assert!(checked > 1000, "{checked} interior tiles");
        assert!(predicted > 1000, "{predicted} child predictions");
    }

    /// Primitivity: the closure from other roots (shape 0, the default, is transient; 13 and
    /// 76 are recurrent) is the same set with the same ids.
    #[test]
    fn other_roots_give_the_same_closure() {
        let lib = small_library();
        let set = small_set();
        for root in [13, 76] {
            let other = CollarSet::build_from_root(lib, lib.shapes().id_from_index(root).unwrap()).unwrap();
            assert_eq!(other.keys, set.keys, "root {root}");
            assert_eq!(other.children, set.children);
        }
        // A single seed collar (the last one) also closes to the whole set.
        let last = set.collar(set.id_from_index(set.len() - 1).unwrap());
        let one = CollarSet::build_from_seeds(lib, &[last]).unwrap();
        assert_eq!((&one.keys, &one.children), (&set.keys, &set.children));
    }

    /// Deterministic: two builds, with 1 and 2 threads, are identical.
    #[test]
    fn builds_are_deterministic_whatever_the_thread_count() {
        let lib = small_library();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        let two = rayon::ThreadPoolBuilder::new().num_threads(2).build().unwrap();
        let a = one.install(|| CollarSet::build(lib).unwrap());
        let b = two.install(|| CollarSet::build(lib).unwrap());
        assert_eq!(a, b);
        assert_eq!(&a, small_set());
    }

    /// Negative controls: corrupted collars are caught by the ring check, as seeds
    /// ([`CollarError::InvalidSeed`]), and a seed missing a neighbour makes the closure
    /// report a ring too small when the check is bypassed.
    #[test]
    fn corrupted_collars_are_detected() {
        let lib = small_library();
        let set = small_set();
        let good = set.collar(set.id_from_index(set.len() / 2).unwrap());
        assert_eq!(ring_defect(lib, &good), None);
        // A missing neighbour leaves cells uncovered.
        let mut missing = good.clone();
        missing.neighbors.remove(0);
        assert!(matches!(ring_defect(lib, &missing), Some(RingDefect::Uncovered { .. })));
        let err = CollarSet::build_from_seeds(lib, &[missing.clone()]).unwrap_err();
        assert!(matches!(err, CollarError::InvalidSeed { seed: 0, .. }), "{err}");
        let err = CollarSet::build_from_unchecked_seeds(lib, &[missing]).unwrap_err();
        assert!(matches!(err, CollarError::RingTooSmall { .. }), "{err}");
        // A neighbour moved by α (same class) overlaps or leaves a gap.
        let mut moved = good.clone();
        moved.neighbors[0].offset = moved.neighbors[0].offset + lib.subdivision().alpha();
        moved.neighbors.sort_unstable();
        assert!(matches!(
            ring_defect(lib, &moved),
            Some(RingDefect::Overlap { .. } | RingDefect::Uncovered { .. } | RingDefect::NotAdjacent { .. })
        ));
        // A neighbour with the wrong class.
        let mut wrong = good.clone();
        let sh = wrong.neighbors[1].shape.index();
        wrong.neighbors[1].shape = ShapeId::from_index_unchecked(sh - sh % 7 + (sh + 1) % 7);
        assert_eq!(ring_defect(lib, &wrong), Some(RingDefect::ClassMismatch { neighbor: 1 }));
        // A far extra tile (offset chosen with the right class) is not adjacent.
        let mut extra = good.clone();
        let far = Cell::new(40, 0);
        let class = lib.subdivision().shifted_class(lib.shapes().get(good.shape).class(), far);
        let o = lib.shapes().get(good.shape).orientation();
        extra.neighbors.push(Neighbor { offset: far, shape: lib.shapes().id(o, class) });
        assert!(matches!(ring_defect(lib, &extra), Some(RingDefect::NotAdjacent { .. })));
        // Unsorted.
        let mut unsorted = good.clone();
        unsorted.neighbors.swap(0, 1);
        assert_eq!(ring_defect(lib, &unsorted), Some(RingDefect::Unsorted { neighbor: 1 }));
        assert!(matches!(CollarSet::build_from_seeds(lib, &[]), Err(CollarError::NoSeeds)));
    }

    /// |id^l| by formula and by enumeration agree for l = 0, 1, 2; LUT entries are the exact
    /// |id^l|·(λ−1)/2. Control: the enumeration over a set with a transient id (a seed not
    /// reachable again) counts fewer ancestors than the formula.
    #[test]
    fn structural_index_counts_follow_the_formula() {
        let set = small_set();
        let n = set.len() as u64;
        let c = set.structural_index_counts();
        assert_eq!(c, StructuralIndexCounts { l0: n, l1: 7 * n, l2: 49 * n });
        assert_eq!(set.lut_entries(), StructuralIndexCounts { l0: 3 * n, l1: 21 * n, l2: 147 * n });
        for (depth, expected) in [(0, c.l0), (1, c.l1), (2, c.l2)] {
            assert_eq!(set.enumerate_structural_indices(depth, 1 << 32), Some(expected));
        }
        assert_eq!(set.enumerate_structural_indices(2, 10), None);
        // Control: a collar that is a valid ring but never a child. A root tile alone has no
        // ring; a collar of a valid set with an extra transient id is built by hand.
        let mut t = set.clone();
        let mut key = t.keys.get(0).to_vec();
        key.push(u64::MAX);
        t.keys.push(&key).unwrap();
        let row: Vec<CollarId> = t.children(CollarId(0)).to_vec();
        t.children.extend(row);
        assert_eq!(t.recurrent_count(), set.len());
        assert_eq!(t.enumerate_structural_indices(1, 1 << 32), Some(7 * n));
        assert_eq!(t.structural_index_counts().l1, 7 * (n + 1));
    }

    /// Every polyhex size at λ = 7 closes (quick libraries), with full rings.
    #[test]
    fn every_size_closes_at_lambda_7() {
        let h = hextiles(Subdivision::new(2).unwrap());
        for m in 1..=4 {
            let lib = RuleLibrary::generate(&h, quick(m, 4)).unwrap();
            let set = CollarSet::build(&lib).unwrap();
            assert!(set.ids().all(|id| ring_defect(&lib, &set.collar(id)).is_none()), "m = {m}");
            assert_eq!(set.recurrent_count(), set.len(), "m = {m}");
        }
    }

    /// The supplement's Table 2 against its own formulas: exactly the entries listed in
    /// [`SUPPLEMENT_TABLE2`]'s docs are inconsistent (by more than the 3-digit rounding).
    #[test]
    fn supplement_table2_typos_are_the_known_ones() {
        let close = |a: f64, b: f64| (a - b).abs() <= 0.012 * a.abs().max(b.abs());
        let mut bad = Vec::new();
        for e in SUPPLEMENT_TABLE2 {
            let half = f64::from(e.lambda - 1) / 2.0;
            if !close(e.lut, e.ids * half) {
                bad.push((e.m, e.lambda, e.depth, "lut"));
            }
            if e.depth > 0 {
                let prev = supplement_table2(e.m, e.lambda, e.depth - 1).unwrap();
                if !close(e.ids, prev.ids * f64::from(e.lambda)) {
                    bad.push((e.m, e.lambda, e.depth, "ids"));
                }
            }
        }
        bad.sort();
        assert_eq!(
            bad,
            vec![
                (2, 37, 1, "ids"),
                (2, 37, 2, "ids"),
                (2, 61, 0, "lut"),
                (3, 61, 0, "lut"),
                (3, 61, 1, "ids"),
                (4, 37, 2, "ids"),
                (4, 37, 2, "lut"),
                (4, 61, 1, "lut"),
            ]
        );
    }

    fn si(x: f64) -> String {
        let (v, unit) = match x.abs() {
            a if a >= 1e9 => (x / 1e9, "B"),
            a if a >= 1e6 => (x / 1e6, "M"),
            a if a >= 1e3 => (x / 1e3, "k"),
            _ => (x, ""),
        };
        format!("{v:.3}{unit}")
    }

    /// Table 2 measured for every (m, λ), cheap libraries first; prints ours next to the
    /// supplement's: `cargo test --release -p trihex --lib collar -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn table2_measurement() {
        let mut keys = Vec::new();
        for lambda in [7, 19] {
            for m in 1..=4 {
                keys.push((m, lambda));
            }
        }
        keys.extend([(1, 37), (2, 37), (3, 37), (1, 61), (2, 61), (4, 37), (3, 61), (4, 61)]);
        if let Ok(only) = std::env::var("TRIHEX_TABLE2_ONLY") {
            keys.retain(|&(m, l)| only.split(',').any(|k| k == format!("{m}x{l}")));
        }
        println!(
            "| m | λ | |id⁰| | |id¹| | |id²| | LUT l=0 | LUT l=1 | LUT l=2 | ring | reached (SCC) | enum l=1 | enum l=2 | rules | closure | memory | supplement |id⁰|,|id¹|,|id²| (LUT) |"
        );
        for (m, lambda) in keys {
            let t = std::time::Instant::now();
            let lib = library(LibraryKey { lambda, polyhex: m, regular: false }).unwrap();
            let t_lib = t.elapsed();
            let t = std::time::Instant::now();
            let set = CollarSet::build(lib).unwrap();
            let t_build = t.elapsed();
            let c = set.structural_index_counts();
            let lut = set.lut_entries();
            let e1 = set.enumerate_structural_indices(1, 1 << 34);
            let e2 = set.enumerate_structural_indices(2, 1 << 33);
            let sup: Vec<String> = (0..3)
                .filter_map(|d| supplement_table2(m, lambda, d))
                .map(|e| format!("{} ({})", si(e.ids), si(e.lut)))
                .collect();
            let fmt_enum = |e: Option<u64>, f: u64| match e {
                Some(v) if v == f => "= formula".to_string(),
                Some(v) => format!("{v} ≠ formula"),
                None => "too large".to_string(),
            };
            println!(
                "| {m} | {lambda} | {} | {} | {} | {} | {} | {} | {:.2} | {} ({}) | {} | {} | {t_lib:.1?} | {t_build:.2?} | {:.1} MB | {} |",
                c.l0,
                si(c.l1 as f64),
                si(c.l2 as f64),
                si(lut.l0 as f64),
                si(lut.l1 as f64),
                si(lut.l2 as f64),
                set.mean_ring(),
                set.reached(),
                if set.is_strongly_connected() { "one class" } else { "NOT one class" },
                fmt_enum(e1, c.l1),
                fmt_enum(e2, c.l2),
                set.memory_bytes() as f64 / 1e6,
                if sup.is_empty() { "—".to_string() } else { sup.join(", ") },
            );
        }
    }
}

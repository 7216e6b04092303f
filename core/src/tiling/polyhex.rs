//! Polyhexes (fixed: rotations and reflections distinct, translations identified) and the
//! irregular polyhex shapes they become after border shuffling (ALGORITHM.md §4).
//!
//! # Conventions
//!
//! - **Reference cell**: the smallest cell of a polyhex in the lexicographic (q, r) order of
//!   [`Cell`] (smallest q, then smallest r among those). Its class selects the irregular
//!   shape, and positions of a tile are given by its reference cell.
//! - **Canonical form**: the cells minus the reference cell, sorted in the same order, so
//!   the first is [`Cell::ORIGIN`] and every other offset has q > 0, or q = 0 and r > 0.
//! - **[`Orientation`]**: the index 0..count−1 of a canonical form in the lexicographic
//!   order of the canonical cell lists. For m = 3 (pinned by a test; coset: see below):
//!
//! ```text
//!   o  canonical cells (q, r)    kind              coset (Σq, Σr) mod 3
//!   0  (0,0) (0,1) (0,2)         straight, 60°     (0, 0)
//!   1  (0,0) (0,1) (1,-1)        bent              (1, 0)
//!   2  (0,0) (0,1) (1,0)         triangle (up)     (1, 1)
//!   3  (0,0) (0,1) (1,1)         bent              (1, 2)
//!   4  (0,0) (1,-2) (1,-1)       bent              (2, 0)
//!   5  (0,0) (1,-1) (1,0)        triangle (down)   (2, 2)
//!   6  (0,0) (1,-1) (2,-2)       straight, 120°    (0, 0)
//!   7  (0,0) (1,-1) (2,-1)       bent              (0, 1)
//!   8  (0,0) (1,0) (1,1)         bent              (2, 1)
//!   9  (0,0) (1,0) (2,-1)        bent              (0, 2)
//!  10  (0,0) (1,0) (2,0)         straight, 0°      (0, 0)
//! ```
//!
//!   m = 2: 0 = (0,0)(0,1), 1 = (0,0)(1,−1), 2 = (0,0)(1,0); m = 1: the single cell.
//! - **[`ShapeId`]** = orientation · λ + class of the reference hex: the irregular polyhex
//!   of a level-k polyhex is the union of the irregular hextiles of its m hexes, and it
//!   depends only on (orientation, class), because the class of every other hex follows from
//!   the reference hex's class by class arithmetic.
//!
//! # Centroid cosets
//!
//! The centroid of a polyhex is (Σ cells)/m, so modulo the cell lattice it lies on one of the
//! m² cosets of (1/m)·L/L, fixed by its orientation ([`Polyhexes::centroid_coset`]). The
//! Fourier amplitude of a tiling's centroids at the reciprocal vectors of its cell lattice
//! (the shells at |k| ≈ 1.86√N and ≈ 3.22√N for m = 3, METRICS.md §1) is
//! |Σ_s g_s·χ(s)| for the characters χ of Z_m², g_s the fraction of tiles in coset s; it
//! vanishes for every shell exactly when g is uniform over the m² cosets. This is what the
//! rule selection balances ([`super::rules`]).

use std::collections::{BTreeSet, HashMap};
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

use super::Hextiling;
use super::rules::RuleError;
use crate::lattice::{Cell, CellClass, Subdivision};

/// Largest supported polyhex size m.
pub const MAX_POLYHEX_CELLS: u32 = 4;

/// Number of fixed polyhexes with m = 1..=4 cells (OEIS A001207): 1, 3, 11, 44.
pub const FIXED_POLYHEX_COUNTS: [usize; 4] = [1, 3, 11, 44];

/// The orientation of a fixed polyhex: its index in the lexicographic order of the canonical
/// cell lists of all fixed polyhexes of its size (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Orientation(u16);

impl Orientation {
    /// The index 0..count−1.
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

/// All fixed polyhexes of one size m, in canonical form, indexed by [`Orientation`].
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Polyhexes {
    m: u32,
    /// Canonical cell lists, in orientation order.
    forms: Vec<Vec<Cell>>,
    index: HashMap<Vec<Cell>, Orientation>,
}

/// The canonical form of a set of cells: (reference cell, sorted offsets from it).
/// `None` for an empty set.
pub fn canonical_form(cells: &[Cell]) -> Option<(Cell, Vec<Cell>)> {
    let reference = *cells.iter().min()?;
    let mut offsets: Vec<Cell> = cells.iter().map(|&c| c - reference).collect();
    offsets.sort_unstable();
    Some((reference, offsets))
}

impl Polyhexes {
    /// All fixed polyhexes of `m` cells (1 ≤ m ≤ [`MAX_POLYHEX_CELLS`]), else
    /// [`RuleError::PolyhexSize`].
    ///
    /// Enumerated by growth: every polyhex of size j + 1 is one of size j plus a neighbouring
    /// cell (a connected set always has a cell whose removal keeps it connected).
    pub fn new(m: u32) -> Result<Polyhexes, RuleError> {
        if !(1..=MAX_POLYHEX_CELLS).contains(&m) {
            return Err(RuleError::PolyhexSize { m });
        }
        let mut level: BTreeSet<Vec<Cell>> = BTreeSet::from([vec![Cell::ORIGIN]]);
        for _ in 1..m {
            let mut next = BTreeSet::new();
            for form in &level {
                for &c in form {
                    for nb in c.neighbors() {
                        if form.contains(&nb) {
                            continue;
                        }
                        let mut grown = form.clone();
                        grown.push(nb);
                        next.insert(canonical_form(&grown).expect("non-empty").1);
                    }
                }
            }
            level = next;
        }
        let forms: Vec<Vec<Cell>> = level.into_iter().collect();
        let index = forms.iter().enumerate().map(|(i, f)| (f.clone(), Orientation(i as u16))).collect();
        Ok(Polyhexes { m, forms, index })
    }

    /// The polyhexes of `m` cells, enumerated once per process (see [`Polyhexes::new`]).
    pub fn cached(m: u32) -> Result<&'static Polyhexes, RuleError> {
        static CACHE: [OnceLock<Polyhexes>; MAX_POLYHEX_CELLS as usize] = [const { OnceLock::new() }; 4];
        let slot = CACHE.get((m as usize).wrapping_sub(1)).ok_or(RuleError::PolyhexSize { m })?;
        Ok(slot.get_or_init(|| Polyhexes::new(m).expect("m in range")))
    }

    /// The number of cells m of each polyhex.
    pub fn cell_count(&self) -> usize {
        self.m as usize
    }

    /// The number of orientations (fixed polyhexes): 1, 3, 11, 44 for m = 1..4.
    pub fn len(&self) -> usize {
        self.forms.len()
    }

    /// Never true (there is at least one polyhex of every size).
    pub fn is_empty(&self) -> bool {
        self.forms.is_empty()
    }

    /// All orientations in index order.
    pub fn orientations(&self) -> impl ExactSizeIterator<Item = Orientation> + use<> {
        (0..self.forms.len() as u16).map(Orientation)
    }

    /// The orientation with index `index`, if below [`Polyhexes::len`].
    pub fn orientation(&self, index: usize) -> Option<Orientation> {
        (index < self.forms.len()).then_some(Orientation(index as u16))
    }

    /// The canonical cells of orientation `o`: offsets from the reference cell, sorted, the
    /// first being [`Cell::ORIGIN`].
    ///
    /// # Panics
    /// If `o` is an orientation of another polyhex size.
    pub fn cells(&self, o: Orientation) -> &[Cell] {
        &self.forms[o.index()]
    }

    /// The orientation and reference cell of a set of cells, or `None` if it is not a
    /// polyhex of this size (wrong count, duplicates, or not connected).
    pub fn classify(&self, cells: &[Cell]) -> Option<(Orientation, Cell)> {
        if cells.len() != self.cell_count() {
            return None;
        }
        let (reference, form) = canonical_form(cells)?;
        self.index.get(&form).map(|&o| (o, reference))
    }

    /// The centroid coset of orientation `o`: (Σq mod m, Σr mod m) of its cells, i.e. where
    /// its centroid lies modulo the cell lattice (see the [module docs](self)).
    pub fn centroid_coset(&self, o: Orientation) -> (u8, u8) {
        let m = i64::from(self.m);
        let (q, r) = self.cells(o).iter().fold((0, 0), |(q, r), c| (q + c.q(), r + c.r()));
        (q.rem_euclid(m) as u8, r.rem_euclid(m) as u8)
    }

    /// The coset index Σq mod m + m·(Σr mod m) in 0..m² (see [`Polyhexes::centroid_coset`]).
    pub fn coset_index(&self, o: Orientation) -> usize {
        let (q, r) = self.centroid_coset(o);
        usize::from(q) + self.cell_count() * usize::from(r)
    }

    /// Centroid of orientation `o` relative to its reference cell, in lattice units
    /// (Cartesian, the frame of [`Cell::center`]).
    pub fn centroid(&self, o: Orientation) -> crate::DVec2 {
        let cells = self.cells(o);
        cells.iter().map(|c| c.center()).sum::<crate::DVec2>() / cells.len() as f64
    }
}

/// An irregular shape: the identifier of (polyhex orientation, class of the reference hex),
/// `orientation · λ + class` (see the [module docs](self)). Meaningful only with its
/// [`ShapeSet`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct ShapeId(u32);

impl ShapeId {
    /// The index 0..orientations·λ − 1.
    pub const fn index(self) -> usize {
        self.0 as usize
    }

    /// The id of index `index`, unchecked (error reports, tests).
    pub(crate) const fn from_index_unchecked(index: usize) -> ShapeId {
        ShapeId(index as u32)
    }
}

impl std::fmt::Display for ShapeId {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "shape {}", self.0)
    }
}

/// The irregular polyhex of one [`ShapeId`]: the m·λ level-(k+1) cells of the irregular
/// hextiles of a level-k polyhex's m hexes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct IrregularPolyhex {
    id: ShapeId,
    orientation: Orientation,
    class: CellClass,
    /// Level-(k+1) offsets from α·(reference hex), sorted.
    cells: Vec<Cell>,
    /// For each cell, the index (into the orientation's canonical cells) of its hex.
    hex_of_cell: Vec<u8>,
}

impl IrregularPolyhex {
    /// Its identifier.
    pub fn id(&self) -> ShapeId {
        self.id
    }

    /// The orientation of the level-k polyhex.
    pub fn orientation(&self) -> Orientation {
        self.orientation
    }

    /// The class of the level-k reference hex.
    pub fn class(&self) -> CellClass {
        self.class
    }

    /// The m·λ cells as level-(k+1) offsets from α·z (z the level-k reference hex), sorted.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// For cell i of [`IrregularPolyhex::cells`], the index j of the level-k hex (the j-th
    /// canonical cell of the orientation) whose irregular hextile holds it.
    pub fn hex_of_cell(&self) -> &[u8] {
        &self.hex_of_cell
    }
}

/// All irregular polyhex shapes of one hextiling and polyhex size: orientations × λ.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ShapeSet {
    subdivision: Subdivision,
    polyhexes: Polyhexes,
    shapes: Vec<IrregularPolyhex>,
}

impl ShapeSet {
    /// The shapes of every (orientation, class) for the hextiling `hextiles` (the regular one
    /// gives unions of hex balls).
    pub fn new(hextiles: &Hextiling, polyhexes: Polyhexes) -> ShapeSet {
        let s = hextiles.subdivision();
        let lambda = s.class_count();
        let mut shapes = Vec::with_capacity(polyhexes.len() * lambda);
        for o in polyhexes.orientations() {
            for class in s.classes() {
                let mut cells: Vec<(Cell, u8)> = Vec::with_capacity(polyhexes.cell_count() * lambda);
                for (j, &h) in polyhexes.cells(o).iter().enumerate() {
                    let base = s.alpha() * h;
                    let shape = hextiles.shape(s.shifted_class(class, h));
                    cells.extend(shape.cells().iter().map(|&d| (base + d, j as u8)));
                }
                cells.sort_unstable();
                let id = ShapeId((o.index() * lambda + class.index()) as u32);
                shapes.push(IrregularPolyhex {
                    id,
                    orientation: o,
                    class,
                    hex_of_cell: cells.iter().map(|&(_, j)| j).collect(),
                    cells: cells.into_iter().map(|(c, _)| c).collect(),
                });
            }
        }
        ShapeSet { subdivision: s, polyhexes, shapes }
    }

    /// The subdivision.
    pub fn subdivision(&self) -> Subdivision {
        self.subdivision
    }

    /// The polyhexes (orientations) of the shapes.
    pub fn polyhexes(&self) -> &Polyhexes {
        &self.polyhexes
    }

    /// Number of shapes, orientations × λ (407 for m = 3, λ = 37).
    pub fn len(&self) -> usize {
        self.shapes.len()
    }

    /// Never true.
    pub fn is_empty(&self) -> bool {
        self.shapes.is_empty()
    }

    /// The identifier of (orientation, class of the reference hex).
    ///
    /// # Panics
    /// If the orientation or class belong to another size or subdivision.
    pub fn id(&self, orientation: Orientation, class: CellClass) -> ShapeId {
        let lambda = self.subdivision.class_count();
        assert!(
            orientation.index() < self.polyhexes.len() && class.index() < lambda,
            "foreign orientation or class"
        );
        ShapeId((orientation.index() * lambda + class.index()) as u32)
    }

    /// The shape with index `index`, if below [`ShapeSet::len`].
    pub fn id_from_index(&self, index: usize) -> Option<ShapeId> {
        (index < self.shapes.len()).then_some(ShapeId(index as u32))
    }

    /// All identifiers in index order.
    pub fn ids(&self) -> impl ExactSizeIterator<Item = ShapeId> + use<> {
        (0..self.shapes.len() as u32).map(ShapeId)
    }

    /// The shape `id`.
    ///
    /// # Panics
    /// If `id` belongs to a larger shape set.
    pub fn get(&self, id: ShapeId) -> &IrregularPolyhex {
        &self.shapes[id.index()]
    }

    /// All shapes in index order.
    pub fn shapes(&self) -> &[IrregularPolyhex] {
        &self.shapes
    }

    /// The shape of the level-(k+1) polyhex with these cells (offsets from any multiple of
    /// α, e.g. α·z for a level-k reference hex z), with its reference cell, or `None` if the
    /// cells are not a polyhex of this size.
    pub fn classify(&self, cells: &[Cell]) -> Option<(ShapeId, Cell)> {
        let (o, reference) = self.polyhexes.classify(cells)?;
        Some((self.id(o, self.subdivision.class_of(reference)), reference))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiling::{ShuffleMode, TripletCandidates, region_defect};

    #[test]
    fn fixed_polyhex_counts() {
        for m in 1..=MAX_POLYHEX_CELLS {
            let p = Polyhexes::new(m).unwrap();
            assert_eq!(p.len(), FIXED_POLYHEX_COUNTS[m as usize - 1], "m = {m}");
            for o in p.orientations() {
                let cells = p.cells(o);
                assert_eq!(cells[0], Cell::ORIGIN);
                assert!(cells.windows(2).all(|w| w[0] < w[1]));
                assert_eq!(region_defect(cells), None, "connected, no duplicates");
                assert_eq!(p.classify(cells), Some((o, Cell::ORIGIN)));
            }
        }
        assert_eq!(Polyhexes::new(0), Err(RuleError::PolyhexSize { m: 0 }));
        assert_eq!(Polyhexes::new(5), Err(RuleError::PolyhexSize { m: 5 }));
    }

    /// Independent count: all m-subsets of a ball containing the origin as their smallest
    /// cell that are connected (brute force, m ≤ 4).
    #[test]
    fn counts_match_brute_force() {
        let ball: Vec<Cell> = (-3i64..=3)
            .flat_map(|q| (-3i64..=3).map(move |r| Cell::new(q, r)))
            .filter(|c| c.hex_norm() <= 3)
            .collect();
        let later: Vec<Cell> = ball.iter().copied().filter(|&c| c > Cell::ORIGIN).collect();
        for m in 1..=4usize {
            let mut count = 0;
            let mut idx = vec![0usize; m - 1];
            fn rec(start: usize, depth: usize, idx: &mut Vec<usize>, later: &[Cell], count: &mut usize) {
                if depth == idx.len() {
                    let mut cells = vec![Cell::ORIGIN];
                    cells.extend(idx.iter().map(|&i| later[i]));
                    if region_defect(&cells)
                        .is_none_or(|d| matches!(d, crate::tiling::RegionDefect::Holes { .. }))
                    {
                        *count += 1;
                    }
                    return;
                }
                for i in start..later.len() {
                    idx[depth] = i;
                    rec(i + 1, depth + 1, idx, later, count);
                }
            }
            rec(0, 0, &mut idx, &later, &mut count);
            assert_eq!(count, FIXED_POLYHEX_COUNTS[m - 1], "m = {m}");
        }
    }

    #[test]
    fn trihex_table_is_pinned() {
        let p = Polyhexes::new(3).unwrap();
        let kinds: Vec<&str> = p
            .orientations()
            .map(|o| {
                let c = p.cells(o);
                let far = c.iter().flat_map(|a| c.iter().map(move |b| a.hex_distance(*b))).max().unwrap();
                let collinear = c[0] + c[2] == c[1] + c[1];
                match (far, collinear) {
                    (1, _) => "triangle",
                    (2, true) => "straight",
                    _ => "bent",
                }
            })
            .collect();
        assert_eq!(kinds.iter().filter(|k| **k == "triangle").count(), 2);
        assert_eq!(kinds.iter().filter(|k| **k == "straight").count(), 3);
        assert_eq!(kinds.iter().filter(|k| **k == "bent").count(), 6);
        // The table of the module docs.
        let table: [[(i64, i64); 3]; 11] = [
            [(0, 0), (0, 1), (0, 2)],
            [(0, 0), (0, 1), (1, -1)],
            [(0, 0), (0, 1), (1, 0)],
            [(0, 0), (0, 1), (1, 1)],
            [(0, 0), (1, -2), (1, -1)],
            [(0, 0), (1, -1), (1, 0)],
            [(0, 0), (1, -1), (2, -2)],
            [(0, 0), (1, -1), (2, -1)],
            [(0, 0), (1, 0), (1, 1)],
            [(0, 0), (1, 0), (2, -1)],
            [(0, 0), (1, 0), (2, 0)],
        ];
        let cosets = [(0, 0), (1, 0), (1, 1), (1, 2), (2, 0), (2, 2), (0, 0), (0, 1), (2, 1), (0, 2), (0, 0)];
        for o in p.orientations() {
            let cells: Vec<(i64, i64)> = p.cells(o).iter().map(|&c| c.into()).collect();
            assert_eq!(cells, table[o.index()]);
            assert_eq!(p.centroid_coset(o), cosets[o.index()]);
        }
        assert_eq!(kinds[2], "triangle");
        assert_eq!(kinds[5], "triangle");
        assert_eq!([kinds[0], kinds[6], kinds[10]], ["straight"; 3]);
        // Cosets: straight ones sit on the lattice, the 2 triangles and 6 bent ones each on
        // one of the 8 other cosets (m = 3: 9 cosets, all reachable).
        let mut by_coset = vec![Vec::new(); 9];
        for o in p.orientations() {
            by_coset[p.coset_index(o)].push(kinds[o.index()]);
        }
        assert_eq!(by_coset[0], vec!["straight"; 3]);
        assert!(by_coset[1..].iter().all(|v| v.len() == 1));
    }

    #[test]
    fn classify_rejects_non_polyhexes() {
        let p = Polyhexes::new(3).unwrap();
        let c = |v: &[(i64, i64)]| v.iter().map(|&(q, r)| Cell::new(q, r)).collect::<Vec<_>>();
        assert_eq!(p.classify(&c(&[(5, 5), (6, 5), (7, 5)])).map(|x| x.1), Some(Cell::new(5, 5)));
        assert_eq!(p.classify(&c(&[(0, 0), (2, 0), (3, 0)])), None, "not connected");
        assert_eq!(p.classify(&c(&[(0, 0), (1, 0)])), None, "wrong size");
        assert_eq!(p.classify(&c(&[(0, 0), (1, 0), (1, 0)])), None, "duplicate");
    }

    /// Every irregular polyhex has m·λ cells and is connected and hole-free, for every
    /// (λ, m); the count is orientations × λ (407 for the default).
    #[test]
    fn irregular_shapes_are_discs() {
        for s in Subdivision::ALL {
            let mode = ShuffleMode::Random { candidates: TripletCandidates::default(), seed: 1 };
            let hextiles = Hextiling::new(s, mode).unwrap();
            for m in 1..=MAX_POLYHEX_CELLS {
                let set = ShapeSet::new(&hextiles, Polyhexes::new(m).unwrap());
                assert_eq!(set.len(), FIXED_POLYHEX_COUNTS[m as usize - 1] * s.class_count());
                for shape in set.shapes() {
                    assert_eq!(shape.cells().len(), m as usize * s.class_count());
                    assert_eq!(
                        region_defect(shape.cells()),
                        None,
                        "λ = {}, m = {m}, {}",
                        s.lambda(),
                        shape.id()
                    );
                    assert_eq!(set.id(shape.orientation(), shape.class()), shape.id());
                }
            }
        }
        let d = Hextiling::new(
            Subdivision::DEFAULT,
            ShuffleMode::Random { candidates: TripletCandidates::default(), seed: 1 },
        );
        assert_eq!(ShapeSet::new(&d.unwrap(), Polyhexes::new(3).unwrap()).len(), 407);
    }

    /// A shape equals the union of the irregular hextiles of the polyhex's hexes laid out by
    /// the hextiling's own query, wherever the polyhex is.
    #[test]
    fn shapes_match_the_hextile_query() {
        let s = Subdivision::DEFAULT;
        let hextiles =
            Hextiling::new(s, ShuffleMode::Random { candidates: TripletCandidates::All, seed: 5 }).unwrap();
        let set = ShapeSet::new(&hextiles, Polyhexes::new(3).unwrap());
        let p = set.polyhexes();
        for (i, z) in [Cell::new(0, 0), Cell::new(7, -3), Cell::new(-1234, 567)].into_iter().enumerate() {
            for o in p.orientations() {
                let hexes: Vec<Cell> = p.cells(o).iter().map(|&h| z + h).collect();
                let mut cells: Vec<Cell> =
                    hexes.iter().flat_map(|&h| hextiles.irregular_hextile(h).unwrap()).collect();
                cells.sort_unstable();
                let shape = set.get(set.id(o, s.class_of(z)));
                let base = s.alpha() * z;
                let expect: Vec<Cell> = shape.cells().iter().map(|&c| base + c).collect();
                assert_eq!(cells, expect, "z #{i}, {o:?}");
                for (&c, &j) in shape.cells().iter().zip(shape.hex_of_cell()) {
                    assert_eq!(hextiles.irregular_parent(base + c), hexes[usize::from(j)]);
                }
            }
        }
    }
}

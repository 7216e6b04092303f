//! Border shuffling: where edge modifiers act, the periodic modifier pattern, and the λ
//! irregular hextiles (ALGORITHM.md §3).
//!
//! # Geometry (α = n + (n−1)ω, verified for n = 2..5 by tests)
//!
//! In the regular tiling the hextile of a level-k hex z is the ball α·z + D of level-(k+1)
//! cells. Each hextile has six triple points (three mutually adjacent cells in three
//! different hextiles), alternately down- and up-pointing triangles. From every triple point
//! three borders leave as straight double rows of n cells, one row in each hextile; from a
//! down triangle they run along 0°, 120° and 240°, from an up triangle along 60°, 180° and
//! 300°, and every border joins one down and one up triangle. Only the down triangles carry
//! modifiers (modifying both kinds makes sequences overlap). Each hextile z *owns* one, the
//! one where it sits upper left (axial offsets, all n):
//!
//! ```text
//!        UL ── UR         UL = α·z + (n−1, 0)   in hextile z
//!          \  /           UR = UL + (1, 0)      in hextile z + (1, 0)
//!           D             D  = UL + (1, −1)     in hextile z + (1, −1)
//! ```
//!
//! and for k = 0..n−1 (cell k of a sequence is bit k of its word, k = 0 at the point):
//!
//! - A_k = UL + k·(−1, 1) (120°, in UL's hextile) moves to UR's hextile,
//! - C_k = UR + k·(1, 0) (0°, in UR's hextile) moves to D's hextile,
//! - B_k = D + k·(0, −1) (240°, in D's hextile) moves to UL's hextile:
//!
//! cells move clockwise around the point, and a_0, c_0 are aligned along (1, 0) as in the
//! supplement. Seen from one hextile, its three rows that may leave are three alternate
//! edges of its ball ([`outgoing_rows`]): A = (n−1−k, k), C = (k, 1−n), B = (1−n, n−1−k);
//! they are disjoint and cover all six corners. (The mirror chirality 3 + 4ω uses up
//! triangles turning counter-clockwise; [`crate::lattice::Cell::conj`] maps one onto the
//! other.)
//!
//! # Pattern
//!
//! The triplet at the triple point owned by z is `triplets[class(z)]`, so the shape of z's
//! irregular hextile depends only on class(z) (it also reads the triplets of the owners
//! z − (1, 0) and z − (1, −1), whose classes follow from class(z)): λ shapes, stored as
//! offsets from the regular centre cell α·z.

use std::collections::BTreeSet;

use rand::{RngCore, SeedableRng};
use rand_pcg::Pcg64Mcg;
use serde::{Deserialize, Serialize};

use super::{EdgeWord, TilingError, Triplet, TripletCandidates};
use crate::lattice::{Cell, CellClass, LEVEL_COORD_LIMIT, LatticeError, Subdivision};

/// Hextile-index offset, from the owner z, of the hextile holding the upper-right cell UR of
/// z's modified triple point.
pub const UPPER_RIGHT_OFFSET: Cell = Cell::new(1, 0);

/// Hextile-index offset, from the owner z, of the hextile holding the down cell D.
pub const DOWN_OFFSET: Cell = Cell::new(1, -1);

/// One of the three boundary sequences leaving a modified triple point.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Sequence {
    /// From UL along (−1, 1) (120°), inside UL's hextile; switched cells go to UR's.
    A,
    /// From D along (0, −1) (240°), inside D's hextile; switched cells go to UL's.
    B,
    /// From UR along (1, 0) (0°), inside UR's hextile; switched cells go to D's.
    C,
}

impl Sequence {
    /// A, B, C.
    pub const ALL: [Sequence; 3] = [Sequence::A, Sequence::B, Sequence::C];

    /// The axial step from cell k to cell k + 1.
    pub const fn direction(self) -> Cell {
        match self {
            Sequence::A => Cell::new(-1, 1),
            Sequence::B => Cell::new(0, -1),
            Sequence::C => Cell::new(1, 0),
        }
    }

    /// The word of this sequence in a triplet.
    pub const fn word(self, t: Triplet) -> EdgeWord {
        match self {
            Sequence::A => t.a(),
            Sequence::B => t.b(),
            Sequence::C => t.c(),
        }
    }
}

/// A modified triple point: three mutually adjacent level-(k+1) cells in a down-pointing
/// triangle, in three different regular hextiles (see the module docs).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct TriplePoint {
    /// UL, in the owner's hextile.
    pub upper_left: Cell,
    /// UR = UL + (1, 0), in the hextile of owner + [`UPPER_RIGHT_OFFSET`].
    pub upper_right: Cell,
    /// D = UL + (1, −1), in the hextile of owner + [`DOWN_OFFSET`].
    pub down: Cell,
}

impl TriplePoint {
    /// Cell k (0-based from the point) of sequence `seq`: A_k = UL + k·(−1, 1),
    /// B_k = D + k·(0, −1), C_k = UR + k·(1, 0).
    pub fn sequence_cell(&self, seq: Sequence, k: u32) -> Cell {
        let start = match seq {
            Sequence::A => self.upper_left,
            Sequence::B => self.down,
            Sequence::C => self.upper_right,
        };
        start + seq.direction().checked_scale(i64::from(k)).expect("k is small")
    }
}

/// The modified triple point owned by the level-k hex `z` (level-(k+1) cells), or
/// [`LatticeError::BeyondLevelLimit`].
pub fn owned_triple_point(s: Subdivision, z: Cell) -> Result<TriplePoint, LatticeError> {
    let upper_left = s.scaled(z)? + Cell::new(i64::from(s.digit_radius()), 0);
    Ok(TriplePoint {
        upper_left,
        upper_right: upper_left + Cell::new(1, 0),
        down: upper_left + Cell::new(1, -1),
    })
}

/// One of the three boundary rows a hextile may give away, seen from that hextile.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct OutgoingRow {
    /// Which sequence of its triple point the row is.
    pub sequence: Sequence,
    /// Cell k of the row at index k, as offsets from the hextile's centre cell α·z (digits).
    pub cells: Vec<Cell>,
    /// Hextile-index offset (from z) of the hextile that receives the switched cells.
    pub destination: Cell,
    /// Hextile-index offset (from z) of the owner of the row's triple point, whose class
    /// selects the triplet.
    pub owner: Cell,
}

/// Position of a hextile at a modified triple point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Corner {
    UpperLeft,
    UpperRight,
    Down,
}

impl Corner {
    /// Hextile-index offset from the owner.
    fn tile(self) -> Cell {
        match self {
            Corner::UpperLeft => Cell::ORIGIN,
            Corner::UpperRight => UPPER_RIGHT_OFFSET,
            Corner::Down => DOWN_OFFSET,
        }
    }

    /// The triangle cell, as an offset from α·owner.
    fn cell(self, s: Subdivision) -> Cell {
        let upper_left = Cell::new(i64::from(s.digit_radius()), 0);
        match self {
            Corner::UpperLeft => upper_left,
            Corner::UpperRight => upper_left + Cell::new(1, 0),
            Corner::Down => upper_left + Cell::new(1, -1),
        }
    }
}

/// Which way switched cells move around the point. Only clockwise is valid; the reverse is a
/// negative control for tests (the rows on the other side of each border, moving
/// counter-clockwise).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Turn {
    Clockwise,
    #[cfg(test)]
    CounterClockwise,
}

/// (sequence, the corner whose hextile holds the row and where it starts, the corner that
/// receives).
fn row_specs(turn: Turn) -> [(Sequence, Corner, Corner); 3] {
    match turn {
        Turn::Clockwise => [
            (Sequence::A, Corner::UpperLeft, Corner::UpperRight),
            (Sequence::B, Corner::Down, Corner::UpperLeft),
            (Sequence::C, Corner::UpperRight, Corner::Down),
        ],
        #[cfg(test)]
        Turn::CounterClockwise => [
            (Sequence::A, Corner::UpperRight, Corner::UpperLeft),
            (Sequence::B, Corner::UpperLeft, Corner::Down),
            (Sequence::C, Corner::Down, Corner::UpperRight),
        ],
    }
}

fn rows_for(s: Subdivision, turn: Turn) -> [OutgoingRow; 3] {
    row_specs(turn).map(|(sequence, from, to)| {
        // Seen from z = owner + from.tile(): α·owner = α·z − α·from.tile().
        let start = from.cell(s) - s.alpha() * from.tile();
        let cells = (0..s.n())
            .map(|k| start + sequence.direction().checked_scale(i64::from(k)).expect("small"))
            .collect();
        OutgoingRow { sequence, cells, destination: to.tile() - from.tile(), owner: -from.tile() }
    })
}

/// The three rows a hextile may give away (A, B, C order), for the construction of the
/// module docs.
pub fn outgoing_rows(s: Subdivision) -> [OutgoingRow; 3] {
    rows_for(s, Turn::Clockwise)
}

/// How the modifier pattern is chosen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ShuffleMode {
    /// No shuffling: every hextile is the regular ball (the control of spectral tests).
    Regular,
    /// One triplet per class drawn uniformly, with replacement, from `candidates` (in the
    /// order of [`super::admissible_triplets`]): for class c = 0..λ−1 in turn, index
    /// ⌊u·len/2⁶⁴⌋ with u the next `next_u64()` of `Pcg64Mcg::seed_from_u64(seed)`. The
    /// same (λ, candidates, seed) gives the same pattern everywhere.
    Random {
        /// The set to draw from.
        candidates: TripletCandidates,
        /// The seed.
        seed: u64,
    },
    /// The pattern recovered from the authors' talk figure ([`talk_figure_triplets`]);
    /// λ = 37 only (else [`TilingError::PatternNeedsLambda`]).
    TalkFigure,
    /// The project's default, what every shipped rule library uses: for n ≥ 3
    /// `Random { candidates: TripletCandidates::All, seed }` with seed [`ShuffleMode::STANDARD_SEED`],
    /// chosen by measurement: the centroid acceptance test (λ = 37, m = 3, 5 roots, N ≈ 16384,
    /// full level; `modifier_choice_probe`) gave a largest 2D peak of 0.0749, 0.0700, 0.0628,
    /// 0.0660 for seeds 1–4 of all admissible triplets against 0.0934, 0.0816, 0.0820, 0.0784
    /// for the authors' candidate set ([`TripletCandidates::NonTrivialLastBitClear`]), 0.0915
    /// for the non-trivial set and 0.0848 for the talk-figure pattern (regular: 0.1069).
    /// For n = 2 (λ = 7), where the authors' candidate set is the single triplet
    /// ("10", "10", "10") and, on every class, leaves 42 of the 77 trihex shapes untileable, the triplet ("10", "10", "10") on classes 0, 2 and 5 and the
    /// trivial one elsewhere: every polyhex shape m = 1..4 is then tileable (tested) and the
    /// substitution has one recurrent class. Known limitation: class 0 is the class of the
    /// origin at every level, so the origin lies on a hextile border at every depth and the
    /// sampling square of some λ = 7 roots has holes (see `traverse`). The masks that leave
    /// class 0 unshuffled and stay tileable ({1, 3, 5} and {1, 2, 4} were tried) make the
    /// substitution reducible (a recurrent shape outside the main class), which is worse.
    /// The seed is unused.
    Standard {
        /// The seed of the random draw (n ≥ 3).
        seed: u64,
    },
}

impl ShuffleMode {
    /// The modifier seed of the shipped libraries (the best of seeds 1–4, see
    /// [`ShuffleMode::Standard`]).
    pub const STANDARD_SEED: u64 = 3;

    /// `Standard { seed: STANDARD_SEED }`.
    pub const STANDARD: ShuffleMode = ShuffleMode::Standard { seed: ShuffleMode::STANDARD_SEED };
}

/// Classes shuffled by [`ShuffleMode::Standard`] for n = 2 (bit c set: class c).
const STANDARD_N2_CLASSES: u32 = 0b010_0101;

/// The irregular hextile of one class: λ level-(k+1) cells as offsets from the regular
/// centre cell α·z of its level-k hex z.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct HextileShape {
    class: CellClass,
    cells: Vec<Cell>,
    added: Vec<Cell>,
    removed: Vec<Cell>,
}

impl HextileShape {
    /// The class of the hextiles with this shape.
    pub fn class(&self) -> CellClass {
        self.class
    }

    /// The cells, sorted, as offsets from α·z.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// Cells gained from neighbouring hextiles (outside the regular ball), sorted.
    pub fn added(&self) -> &[Cell] {
        &self.added
    }

    /// Cells of the regular ball given to neighbours, sorted.
    pub fn removed(&self) -> &[Cell] {
        &self.removed
    }

    /// Largest hex norm of an offset (≤ 2n for the valid construction).
    pub fn reach(&self) -> u64 {
        self.cells.iter().map(|c| c.hex_norm()).max().unwrap_or(0)
    }
}

/// A border-shuffled hextiling: the modifier pattern (one triplet per class), the λ
/// irregular hextile shapes, and exact ownership queries. Valid by construction: every
/// public constructor runs [`Hextiling::validate`].
///
/// The same pattern is used at every level: a level-k hex z is replaced by the irregular
/// hextile of class(z), whatever k is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Hextiling {
    subdivision: Subdivision,
    triplets: Vec<Triplet>,
    rows: [OutgoingRow; 3],
    shapes: Vec<HextileShape>,
    /// moves[class(z)·λ + class(digit)]: 0 if the cell stays in z, else 1 + the index of the
    /// row whose destination receives it.
    moves: Vec<u8>,
    reach: u64,
}

impl Hextiling {
    /// The tiling of `mode` for subdivision `s`. Errors: [`TilingError::NoCandidates`] or
    /// a validation error (possible for n = 2 with words "11", see [`Hextiling::from_triplets`]).
    pub fn new(s: Subdivision, mode: ShuffleMode) -> Result<Self, TilingError> {
        Hextiling::from_triplets(s, Hextiling::triplets_of(s, mode)?)
    }

    /// The triplets [`Hextiling::new`] builds the tiling of `mode` from (one per class), without
    /// building it: what a tiling is compared by. Errors: [`TilingError::NoCandidates`], or a
    /// pattern that needs another λ.
    pub fn triplets_of(s: Subdivision, mode: ShuffleMode) -> Result<Vec<Triplet>, TilingError> {
        match mode {
            ShuffleMode::Regular => Ok(vec![Triplet::trivial(s.n())?; s.class_count()]),
            ShuffleMode::Random { candidates, seed } => {
                let pool = candidates.triplets(s.n())?;
                if pool.is_empty() {
                    return Err(TilingError::NoCandidates { n: s.n(), candidates });
                }
                let mut rng = Pcg64Mcg::seed_from_u64(seed);
                Ok((0..s.class_count())
                    .map(|_| pool[((u128::from(rng.next_u64()) * pool.len() as u128) >> 64) as usize])
                    .collect())
            }
            ShuffleMode::Standard { .. } if s.n() == 2 => {
                let half = Triplet::parse("10", "10", "10")?;
                let trivial = Triplet::trivial(2)?;
                Ok((0..s.class_count())
                    .map(|c| if STANDARD_N2_CLASSES >> c & 1 == 1 { half } else { trivial })
                    .collect())
            }
            ShuffleMode::Standard { seed } => {
                Hextiling::triplets_of(s, ShuffleMode::Random { candidates: TripletCandidates::All, seed })
            }
            ShuffleMode::TalkFigure => {
                if s.lambda() != 37 {
                    return Err(TilingError::PatternNeedsLambda { lambda: s.lambda(), needed: 37 });
                }
                Ok(talk_figure_triplets())
            }
        }
    }

    /// The unshuffled tiling: every hextile the regular ball α·z + D.
    pub fn regular(s: Subdivision) -> Result<Self, TilingError> {
        Hextiling::from_triplets(s, vec![Triplet::trivial(s.n())?; s.class_count()])
    }

    /// The tiling whose triple point owned by a hex of class c carries `triplets[c]`.
    ///
    /// Errors: [`TilingError::TripletCount`] unless λ triplets, [`TilingError::WrongSideLength`],
    /// [`TilingError::NotAdmissible`], and any [`Hextiling::validate`] error. Lemma 1 is
    /// sufficient for n ≥ 3 (all admissible triplets pass); for n = 2 the word "11" (both
    /// cells of a border) next to other modifiers can isolate a centre cell, which validation
    /// reports.
    pub fn from_triplets(s: Subdivision, triplets: Vec<Triplet>) -> Result<Self, TilingError> {
        let tiling = Hextiling::from_trusted_triplets(s, triplets)?;
        tiling.validate()?;
        Ok(tiling)
    }

    /// [`Hextiling::from_triplets`] without the tiling's validation (the triplets' count, side
    /// length and admissibility are still checked): for the rule libraries embedded in the
    /// build, whose tilings the tests validate.
    pub(crate) fn from_trusted_triplets(s: Subdivision, triplets: Vec<Triplet>) -> Result<Self, TilingError> {
        if triplets.len() != s.class_count() {
            return Err(TilingError::TripletCount { expected: s.class_count(), got: triplets.len() });
        }
        for (class, &t) in triplets.iter().enumerate() {
            if t.n() != s.n() {
                return Err(TilingError::WrongSideLength { expected: s.n(), triplet: t });
            }
            if !t.is_admissible() {
                return Err(TilingError::NotAdmissible { class, triplet: t });
            }
        }
        Ok(Hextiling::build(s, triplets, Turn::Clockwise))
    }

    /// Builds without any check (negative controls in tests go through this).
    pub(crate) fn build(s: Subdivision, triplets: Vec<Triplet>, turn: Turn) -> Self {
        let lambda = s.class_count();
        let rows = rows_for(s, turn);
        let mut moves = vec![0u8; lambda * lambda];
        let mut shapes = Vec::with_capacity(lambda);
        for class in s.classes() {
            let mut cells: BTreeSet<Cell> = s.digits().iter().copied().collect();
            let (mut added, mut removed) = (Vec::new(), Vec::new());
            for (i, row) in rows.iter().enumerate() {
                // Cells leaving: the triplet of this row's triple point.
                let word = row.sequence.word(triplets[s.shifted_class(class, row.owner).index()]);
                for (k, &d) in row.cells.iter().enumerate() {
                    if word.bit(k as u32) {
                        cells.remove(&d);
                        removed.push(d);
                        moves[class.index() * lambda + s.class_of(d).index()] = i as u8 + 1;
                    }
                }
                // Cells arriving: the same row of the hextile y = z − destination.
                let word =
                    row.sequence.word(triplets[s.shifted_class(class, row.owner - row.destination).index()]);
                let shift = s.alpha() * -row.destination;
                for (k, &d) in row.cells.iter().enumerate() {
                    if word.bit(k as u32) {
                        cells.insert(shift + d);
                        added.push(shift + d);
                    }
                }
            }
            added.sort();
            removed.sort();
            shapes.push(HextileShape { class, cells: cells.into_iter().collect(), added, removed });
        }
        let reach = shapes.iter().map(HextileShape::reach).max().unwrap_or(0);
        Hextiling { subdivision: s, triplets, rows, shapes, moves, reach }
    }

    /// The subdivision.
    pub fn subdivision(&self) -> Subdivision {
        self.subdivision
    }

    /// The modifier pattern: the triplet at the triple point owned by a hex of class c, at
    /// index c.
    pub fn triplets(&self) -> &[Triplet] {
        &self.triplets
    }

    /// The triplet at the triple point owned by the level-k hex `z`.
    pub fn triplet_at(&self, z: Cell) -> Triplet {
        self.triplets[self.subdivision.class_of(z).index()]
    }

    /// The three rows a hextile may give away.
    pub fn rows(&self) -> &[OutgoingRow; 3] {
        &self.rows
    }

    /// The λ shapes, at index = class.
    pub fn shapes(&self) -> &[HextileShape] {
        &self.shapes
    }

    /// The shape of class `class` (a class of this tiling's subdivision).
    ///
    /// # Panics
    /// If the class index is ≥ λ (a class of another subdivision).
    pub fn shape(&self, class: CellClass) -> &HextileShape {
        &self.shapes[class.index()]
    }

    /// The irregular parent of the level-(k+1) cell `w`: the level-k hex whose irregular
    /// hextile contains it, exactly (its regular parent, or the neighbour it switched to).
    pub fn irregular_parent(&self, w: Cell) -> Cell {
        let s = self.subdivision;
        let (z, digit) = s.split(w);
        let m = self.moves[s.class_of(z).index() * s.class_count() + digit.index()];
        if m == 0 { z } else { z + self.rows[usize::from(m) - 1].destination }
    }

    /// The λ level-(k+1) cells of the irregular hextile of the level-k hex `z`, in the order
    /// of its shape, or [`LatticeError::BeyondLevelLimit`] if they could pass the level
    /// coordinate limit.
    pub fn irregular_hextile(
        &self,
        z: Cell,
    ) -> Result<impl ExactSizeIterator<Item = Cell> + '_, TilingError> {
        let s = self.subdivision;
        let base = s.scaled(z)?;
        if base.hex_norm() + self.reach > LEVEL_COORD_LIMIT as u64 {
            return Err(LatticeError::BeyondLevelLimit { cell: z }.into());
        }
        Ok(self.shape(s.class_of(z)).cells.iter().map(move |&d| base + d))
    }
}

/// The modifier pattern behind the 37 hextile shapes of the authors' talk figure
/// (`shared/reference/hextile_classes_from_talk_figure.json`), mirrored into our chirality:
/// entry c is (w_A, w_B, w_C), cell 0 first, at the triple point owned by a hex of OUR class
/// c. Read off the figure's shapes and checked against them by a test; every triplet is in
/// [`TripletCandidates::NonTrivialLastBitClear`] (1 to 3 ones per word).
const TALK_FIGURE_37: [(&str, &str, &str); 37] = [
    ("0010", "0100", "1000"),
    ("0010", "1000", "0010"),
    ("0010", "0100", "0100"),
    ("0100", "1000", "0010"),
    ("1100", "1010", "1010"),
    ("0110", "0110", "1100"),
    ("1000", "0010", "1000"),
    ("1010", "0110", "1100"),
    ("1010", "1010", "0110"),
    ("0100", "1000", "0100"),
    ("0100", "0100", "0010"),
    ("0100", "0010", "0100"),
    ("1000", "0100", "0100"),
    ("1100", "0110", "1010"),
    ("1000", "1000", "0100"),
    ("0100", "1000", "1000"),
    ("1000", "0010", "0100"),
    ("0010", "0010", "0010"),
    ("0100", "0100", "0100"),
    ("1100", "1100", "1010"),
    ("0010", "1000", "1000"),
    ("1000", "1000", "1000"),
    ("0110", "1010", "0110"),
    ("0010", "0010", "1000"),
    ("0110", "1010", "1100"),
    ("0110", "1100", "1010"),
    ("1010", "1100", "1010"),
    ("1000", "0100", "1000"),
    ("1100", "1010", "0110"),
    ("1100", "0110", "0110"),
    ("1010", "0110", "0110"),
    ("1100", "1100", "0110"),
    ("0100", "0010", "0010"),
    ("1100", "1010", "1100"),
    ("1110", "1110", "1110"),
    ("1000", "0010", "0010"),
    ("0110", "1100", "0110"),
];

/// The talk figure's modifier pattern for λ = 37 (see [`ShuffleMode::TalkFigure`]), one
/// triplet per class.
pub fn talk_figure_triplets() -> Vec<Triplet> {
    TALK_FIGURE_37.iter().map(|&(a, b, c)| Triplet::parse(a, b, c).expect("valid literal")).collect()
}

#[cfg(test)]
mod tests {
    use std::collections::{HashMap, HashSet};

    use proptest::prelude::*;
    use rand::RngCore;

    use super::*;
    use crate::tiling::{HextileDefect, RegionDefect, admissible_triplets};

    fn ball(radius: i64) -> Vec<Cell> {
        crate::lattice::hex_ball(radius).collect()
    }

    /// Cells of the regular hextile of `x` adjacent to the regular hextile of `y`.
    fn border_side(s: Subdivision, x: Cell, y: Cell) -> BTreeSet<Cell> {
        s.children(x).unwrap().filter(|w| w.neighbors().iter().any(|nb| s.parent(*nb) == y)).collect()
    }

    /// The straight row start + k·dir, k < n.
    fn row(start: Cell, dir: Cell, n: u32) -> BTreeSet<Cell> {
        (0..i64::from(n)).map(|k| start + dir.checked_scale(k).unwrap()).collect()
    }

    /// ALGORITHM.md §3 geometry, re-derived from the regular tiling for every n: the triple
    /// points, which kind is modified, one per hextile, border directions, rows of n cells,
    /// clockwise moves, disjoint rows on alternate ball edges.
    #[test]
    fn modifier_geometry_matches_regular_tiling() {
        for s in Subdivision::ALL {
            let n = s.n();
            let region: Vec<Cell> = ball(3).into_iter().flat_map(|z| s.children(z).unwrap()).collect();
            let (mut downs, mut ups) = (Vec::new(), Vec::new());
            for &p in &region {
                let owners = |cells: [Cell; 3]| cells.map(|c| s.parent(c));
                let down = [p, p + Cell::new(1, 0), p + Cell::new(1, -1)];
                let up = [p, p + Cell::new(1, 0), p + Cell::new(0, 1)];
                let o = owners(down);
                if o[0] != o[1] && o[1] != o[2] && o[0] != o[2] {
                    downs.push((down, o));
                }
                let o = owners(up);
                if o[0] != o[1] && o[1] != o[2] && o[0] != o[2] {
                    ups.push((up, o));
                }
            }
            // Each hextile z of the inner region owns exactly one down triangle, the
            // documented one, and the other two cells lie in z + (1, 0) and z + (1, −1).
            for z in ball(2) {
                let mine: Vec<_> = downs.iter().filter(|(_, o)| o[0] == z).collect();
                assert_eq!(mine.len(), 1, "n = {n}, z = {z}");
                let ([ul, ur, d], o) = *mine[0];
                let tp = owned_triple_point(s, z).unwrap();
                assert_eq!((tp.upper_left, tp.upper_right, tp.down), (ul, ur, d));
                assert_eq!((o[1], o[2]), (z + UPPER_RIGHT_OFFSET, z + DOWN_OFFSET));
                // Borders from a down triangle: straight double rows of n cells along 120°,
                // 0°, 240°, one row in each hextile.
                let (a, b, c) = (Sequence::A.direction(), Sequence::B.direction(), Sequence::C.direction());
                assert_eq!(border_side(s, o[0], o[1]), row(ul, a, n));
                assert_eq!(border_side(s, o[1], o[0]), row(ur, a, n));
                assert_eq!(border_side(s, o[1], o[2]), row(ur, c, n));
                assert_eq!(border_side(s, o[2], o[1]), row(d, c, n));
                assert_eq!(border_side(s, o[2], o[0]), row(d, b, n));
                assert_eq!(border_side(s, o[0], o[2]), row(ul, b, n));
                for (seq, start) in [(Sequence::A, ul), (Sequence::B, d), (Sequence::C, ur)] {
                    assert_eq!(
                        (0..n).map(|k| tp.sequence_cell(seq, k)).collect::<BTreeSet<_>>(),
                        row(start, seq.direction(), n)
                    );
                }
                // Moves are clockwise around the triangle's centre: UL → UR → D → UL.
                let centre = (ul.center() + ur.center() + d.center()) / 3.0;
                for (from, to) in [(ul, ur), (ur, d), (d, ul)] {
                    assert!((from.center() - centre).perp_dot(to.center() - centre) < 0.0);
                }
                // a0 = UL and c0 = UR are aligned along (1, 0).
                assert_eq!(ur - ul, Cell::ONE);
                // Up triangles of z: borders along 60°, 180°, 300° instead.
                for ([l, r, u], o) in ups.iter().filter(|(_, o)| o[0] == z) {
                    let sixty = [Cell::new(0, 1), Cell::new(-1, 0), Cell::new(1, -1)];
                    for (x, ox, y, oy) in [(l, o[0], r, o[1]), (r, o[1], u, o[2]), (u, o[2], l, o[0])] {
                        let (side_x, side_y) = (border_side(s, ox, oy), border_side(s, oy, ox));
                        assert!(
                            sixty.iter().any(|&dir| side_x == row(*x, dir, n) && side_y == row(*y, dir, n)),
                            "n = {n}: up border at {x}"
                        );
                    }
                }
            }
            // One down and one up triangle per hextile.
            let inner = region.iter().filter(|&&w| s.parent(w).hex_norm() <= 1).count() / s.class_count();
            assert_eq!(downs.iter().filter(|(_, o)| o[0].hex_norm() <= 1).count(), inner);
            assert_eq!(ups.iter().filter(|(_, o)| o[0].hex_norm() <= 1).count(), inner);
            // A hextile's rows: three alternate edges of its ball, disjoint, 3n cells.
            let rows = outgoing_rows(s);
            let all: HashSet<Cell> = rows.iter().flat_map(|r| r.cells.iter().copied()).collect();
            assert_eq!(all.len(), 3 * n as usize);
            assert!(all.iter().all(|c| c.hex_norm() == u64::from(n - 1)));
            let m = i64::from(n) - 1;
            let corners = [(m, 0), (0, m), (-m, m), (-m, 0), (0, -m), (m, -m)];
            assert!(corners.iter().all(|&(q, r)| all.contains(&Cell::new(q, r))));
            assert_eq!(rows[0].cells, (0..=m).map(|k| Cell::new(m - k, k)).collect::<Vec<_>>());
            assert_eq!(rows[1].cells, (0..=m).map(|k| Cell::new(-m, m - k)).collect::<Vec<_>>());
            assert_eq!(rows[2].cells, (0..=m).map(|k| Cell::new(k, -m)).collect::<Vec<_>>());
            assert_eq!(
                rows.each_ref().map(|r| (r.destination, r.owner)),
                [
                    (Cell::new(1, 0), Cell::ORIGIN),
                    (Cell::new(-1, 1), Cell::new(-1, 1)),
                    (Cell::new(0, -1), Cell::new(-1, 0)),
                ]
            );
            // The reversed control uses the other three edges.
            let rev: HashSet<Cell> =
                rows_for(s, Turn::CounterClockwise).iter().flat_map(|r| r.cells.clone()).collect();
            assert_eq!(rev.len(), 3 * n as usize);
            assert!(rev.iter().all(|c| c.hex_norm() == u64::from(n - 1)));
        }
    }

    #[test]
    fn regular_tiling_is_the_ball_tiling() {
        for s in Subdivision::ALL {
            let t = Hextiling::regular(s).unwrap();
            let ball: Vec<Cell> = s.digits().iter().copied().collect::<BTreeSet<_>>().into_iter().collect();
            assert!(t.shapes().iter().all(|sh| sh.cells() == ball && sh.added().is_empty()));
            for w in ball.iter().map(|&d| Cell::new(40, -13) * s.alpha() + d) {
                assert_eq!(t.irregular_parent(w), s.parent(w));
            }
            assert_eq!(Hextiling::new(s, ShuffleMode::Regular).unwrap(), t);
        }
    }

    #[test]
    fn random_patterns_are_valid_and_reproducible() {
        for s in Subdivision::ALL {
            for candidates in [
                TripletCandidates::NonTrivialLastBitClear,
                TripletCandidates::NonTrivial,
                TripletCandidates::All,
            ] {
                for seed in 0..8 {
                    let mode = ShuffleMode::Random { candidates, seed };
                    let t = match Hextiling::new(s, mode) {
                        Ok(t) => t,
                        // Lemma 1 is not sufficient for n = 2 (see `n2_full_words_can_break`).
                        Err(e) if s.n() == 2 && candidates != TripletCandidates::NonTrivialLastBitClear => {
                            assert!(matches!(e, TilingError::InvalidHextile { .. }), "{e}");
                            continue;
                        }
                        Err(e) => panic!("n = {}, {candidates:?}, seed {seed}: {e}", s.n()),
                    };
                    let report = t.validate().unwrap();
                    assert_eq!(report.classes, s.class_count());
                    assert!(t.triplets().iter().all(|&tr| candidates.admits(tr)));
                    for sh in t.shapes() {
                        assert_eq!(sh.cells().len(), s.class_count());
                        assert_eq!(sh.added().len(), sh.removed().len());
                        assert!(sh.reach() <= 2 * u64::from(s.n()));
                    }
                    assert_eq!(Hextiling::new(s, mode).unwrap(), t, "same seed, same tiling");
                }
            }
            // Different seeds give different patterns (λ draws from ≥ 18 candidates, n ≥ 3).
            if s.n() >= 3 {
                let a =
                    Hextiling::new(s, ShuffleMode::Random { candidates: TripletCandidates::All, seed: 1 })
                        .unwrap();
                let b =
                    Hextiling::new(s, ShuffleMode::Random { candidates: TripletCandidates::All, seed: 2 })
                        .unwrap();
                assert_ne!(a.triplets(), b.triplets());
            }
        }
    }

    /// The pattern drawn for a seed is pinned (a change of the drawing procedure or of the
    /// candidate order shows here).
    #[test]
    fn seeded_pattern_is_pinned() {
        let t = Hextiling::new(
            Subdivision::DEFAULT,
            ShuffleMode::Random { candidates: TripletCandidates::default(), seed: 7 },
        )
        .unwrap();
        let first: Vec<String> = t.triplets()[..3].iter().map(ToString::to_string).collect();
        let pool = TripletCandidates::default().triplets(4).unwrap();
        let mut rng = Pcg64Mcg::seed_from_u64(7);
        let expect: Vec<String> =
            (0..3).map(|_| pool[((u128::from(rng.next_u64()) * 55) >> 64) as usize].to_string()).collect();
        assert_eq!(first, expect);
    }

    /// Every admissible triplet on the triple points of one class (all others trivial) keeps
    /// every hextile valid, for every n; and every class can take it.
    #[test]
    fn every_admissible_triplet_at_one_class_is_valid() {
        for s in Subdivision::ALL {
            let trivial = Triplet::trivial(s.n()).unwrap();
            for (i, t) in admissible_triplets(s.n()).unwrap().into_iter().enumerate() {
                let class = i % s.class_count();
                let mut pattern = vec![trivial; s.class_count()];
                pattern[class] = t;
                if let Err(e) = Hextiling::from_triplets(s, pattern) {
                    panic!("n = {}, {t} at class {class}: {e}", s.n());
                }
            }
        }
    }

    /// For n = 2 the full word "11" can isolate a hextile's centre when neighbouring
    /// triple points also shuffle: Lemma 1's proof needs n ≥ 3 (Lemma 2 is stated for
    /// n > 2). The validator catches it; the default candidate set avoids it.
    #[test]
    fn n2_full_words_can_break() {
        let s = Subdivision::new(2).unwrap();
        let full = Triplet::parse("11", "11", "11").unwrap();
        let err = Hextiling::from_triplets(s, vec![full; 7]).unwrap_err();
        assert!(
            matches!(
                err,
                TilingError::InvalidHextile {
                    defect: HextileDefect::Region(RegionDefect::Disconnected { .. }),
                    ..
                }
            ),
            "{err}"
        );
        let half = Triplet::parse("10", "10", "10").unwrap();
        assert!(Hextiling::from_triplets(s, vec![half; 7]).is_ok());
        // Mixing the trivial and half triplets arbitrarily is always fine.
        for mask in 0u32..128 {
            let pattern = (0..7)
                .map(|c| if mask >> c & 1 == 1 { half } else { Triplet::trivial(2).unwrap() })
                .collect();
            assert!(Hextiling::from_triplets(s, pattern).is_ok(), "{mask:b}");
        }
    }

    /// Negative control, rule (b): balanced triplets with a word ending in "01" are refused,
    /// and when built anyway the validator finds broken hextiles (isolated cells).
    #[test]
    fn dropping_rule_b_is_caught() {
        for s in Subdivision::ALL {
            let n = s.n();
            let lambda = s.class_count();
            let bad = Triplet::new(
                n,
                EdgeWord::from_bits(1 << (n - 1)),
                EdgeWord::from_bits(1 << (n - 1)),
                EdgeWord::from_bits(1 << (n - 1)),
            )
            .unwrap();
            assert!(bad.balanced() && !bad.is_admissible());
            assert!(matches!(
                Hextiling::from_triplets(s, vec![bad; lambda]),
                Err(TilingError::NotAdmissible { class: 0, .. })
            ));
            let err = Hextiling::build(s, vec![bad; lambda], Turn::Clockwise).validate().unwrap_err();
            assert!(
                matches!(
                    err,
                    TilingError::InvalidHextile {
                        defect: HextileDefect::Region(RegionDefect::Disconnected { .. }),
                        ..
                    }
                ),
                "{err}"
            );
            // Random patterns from the balanced triplets (rule (a) only): the validator
            // rejects some. (One shuffled class alone never breaks: the failure needs the
            // neighbouring triple points to shuffle too, supplement Fig. 2(c).)
            let balanced: Vec<Triplet> = (0..1u32 << (3 * n))
                .map(|bits| {
                    let w = |i: u32| EdgeWord::from_bits(((bits >> (i * n)) & ((1 << n) - 1)) as u16);
                    Triplet::new(n, w(0), w(1), w(2)).unwrap()
                })
                .filter(|t| t.balanced())
                .collect();
            let mut rng = Pcg64Mcg::seed_from_u64(u64::from(n));
            let broken = (0..20)
                .filter(|_| {
                    let pattern = (0..lambda)
                        .map(|_| balanced[(rng.next_u64() % balanced.len() as u64) as usize])
                        .collect();
                    Hextiling::build(s, pattern, Turn::Clockwise).validate().is_err()
                })
                .count();
            assert!(broken > 0, "n = {n}: no broken pattern among 20");
        }
    }

    /// Negative control, turning sense: moving the rows on the other side of each border
    /// counter-clockwise breaks hextiles for some admissible triplets, and the validator
    /// says so.
    #[test]
    fn reversed_turning_sense_is_caught() {
        for s in Subdivision::ALL {
            let trivial = Triplet::trivial(s.n()).unwrap();
            let all = admissible_triplets(s.n()).unwrap();
            let broken = all
                .iter()
                .filter(|&&t| {
                    let mut pattern = vec![trivial; s.class_count()];
                    pattern[0] = t;
                    Hextiling::build(s, pattern, Turn::CounterClockwise).validate().is_err()
                })
                .count();
            assert!(broken > 0, "n = {}", s.n());
            // ... while the clockwise construction accepts them all (see above); e.g. n = 4
            // reversed breaks 39 of 120.
            if s.n() == 4 {
                assert_eq!(broken, 39);
            }
        }
    }

    #[test]
    fn constructor_errors() {
        let s = Subdivision::DEFAULT;
        let t = Triplet::trivial(4).unwrap();
        assert_eq!(
            Hextiling::from_triplets(s, vec![t; 3]).unwrap_err(),
            TilingError::TripletCount { expected: 37, got: 3 }
        );
        let t3 = Triplet::trivial(3).unwrap();
        assert_eq!(
            Hextiling::from_triplets(s, vec![t3; 37]).unwrap_err(),
            TilingError::WrongSideLength { expected: 4, triplet: t3 }
        );
        let tiling = Hextiling::regular(s).unwrap();
        assert!(matches!(
            tiling.irregular_hextile(Cell::new(LEVEL_COORD_LIMIT / 4, 0)),
            Err(TilingError::Lattice(LatticeError::BeyondLevelLimit { .. }))
        ));
    }

    fn default_tiling() -> Hextiling {
        Hextiling::new(
            Subdivision::DEFAULT,
            ShuffleMode::Random { candidates: TripletCandidates::All, seed: 3 },
        )
        .unwrap()
    }

    /// Far from the origin (deep levels) the queries agree with each other and with the
    /// shapes: the pattern is exactly periodic and the arithmetic exact.
    #[test]
    fn queries_agree_far_from_the_origin() {
        let t = default_tiling();
        let s = t.subdivision();
        let far = Cell::new(LEVEL_COORD_LIMIT / 64, -(LEVEL_COORD_LIMIT / 128) + 5);
        let mut owner = HashMap::new();
        for dz in ball(4) {
            let z = far + dz;
            let cells: Vec<Cell> = t.irregular_hextile(z).unwrap().collect();
            assert_eq!(cells.len(), 37);
            for w in cells {
                assert_eq!(t.irregular_parent(w), z);
                assert!(owner.insert(w, z).is_none());
            }
        }
        for dz in ball(3) {
            for w in s.children(far + dz).unwrap() {
                assert!(owner.contains_key(&w));
            }
        }
    }

    proptest! {
        #[test]
        fn irregular_parent_is_a_neighbour_or_self(q in -(1i64 << 50)..(1 << 50), r in -(1i64 << 50)..(1 << 50), seed in 0u64..4) {
            let t = Hextiling::new(Subdivision::DEFAULT, ShuffleMode::Random { candidates: TripletCandidates::All, seed }).unwrap();
            let s = t.subdivision();
            let w = Cell::new(q, r);
            let p = t.irregular_parent(w);
            prop_assert!(p.hex_distance(s.parent(w)) <= 1);
            let cells: Vec<Cell> = t.irregular_hextile(p).unwrap().collect();
            prop_assert!(cells.contains(&w));
        }
    }
}

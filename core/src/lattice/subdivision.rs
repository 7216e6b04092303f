//! The subdivision factor λ, its generator α, digits, classes, parents and children.

use std::fmt;

use serde::{Deserialize, Serialize};

use super::{Cell, LEVEL_COORD_LIMIT, LatticeError, LevelFrame, ROOT_RADIUS};

/// Smallest and largest supported hextile side length n.
const N_MIN: u32 = 2;
const N_MAX: u32 = 5;
/// λ(N_MAX): the size of the digit tables.
const LAMBDA_MAX: usize = 61;

/// Deepest supported level for n = 2..5 (λ = 7, 19, 37, 61), the largest k with
/// (2/√3)·λ^{k/2}·(ROOT_RADIUS + (n−1)/(√λ − 1)) ≤ LEVEL_COORD_LIMIT; see [`max_level`].
/// Recomputed from the formula by a test.
const MAX_LEVELS: [u32; 4] = [34, 22, 18, 16];

/// The digit set of one n: D = hex ball of radius n − 1, indexed by class.
struct DigitTable {
    /// t = 3n − 1, the residue of ω mod α: α = n + (n−1)ω ≡ 0 gives ω ≡ −n/(n−1), and
    /// n + (n−1)(3n−1) = 3n² − 3n + 1 = λ.
    omega_residue: i64,
    /// Digit of class c at index c (first λ entries used).
    by_class: [Cell; LAMBDA_MAX],
}

/// Builds the digit table for n at compile time. A collision of two digits' residues (D not a
/// complete residue system mod α) is a compile error.
const fn digit_table(n: i64) -> DigitTable {
    let lambda = 3 * n * n - 3 * n + 1;
    let t = 3 * n - 1;
    // ω ↦ t must respect ω² = ω − 1 and send α to 0, so that z ↦ (q + t·r) mod λ is the ring
    // map Z[ω] → Z[ω]/(α) ≅ Z/λ.
    assert!((t * t - t + 1) % lambda == 0 && (n + (n - 1) * t) % lambda == 0);
    let mut by_class = [Cell::ORIGIN; LAMBDA_MAX];
    let mut filled = [false; LAMBDA_MAX];
    let m = n - 1;
    let mut count = 0;
    let mut q = -m;
    while q <= m {
        let mut r = -m;
        while r <= m {
            if (q + r).abs() <= m {
                let c = (q + t * r).rem_euclid(lambda) as usize;
                assert!(!filled[c], "two digits share a residue");
                filled[c] = true;
                by_class[c] = Cell::new(q, r);
                count += 1;
            }
            r += 1;
        }
        q += 1;
    }
    assert!(count == lambda);
    DigitTable { omega_residue: t, by_class }
}

static DIGIT_TABLES: [DigitTable; 4] = [digit_table(2), digit_table(3), digit_table(4), digit_table(5)];

/// The deepest supported level for subdivision factor `lambda`, or
/// [`LatticeError::InvalidLambda`].
///
/// Rule: a child satisfies |α·z + d| ≤ √λ·|z| + (n − 1) (Euclidean length), so a level-k
/// descendant of a root cell (Euclidean length ≤ hex norm ≤ [`ROOT_RADIUS`]) has length below
/// λ^{k/2}·(ROOT_RADIUS + (n−1)/(√λ − 1)), and hex norm at most 2/√3 times that. The deepest
/// level is the largest k for which this bound stays ≤ [`LEVEL_COORD_LIMIT`] = 2⁵²:
///
/// | λ | 7 | 19 | 37 | 61 |
/// |---|---|---|---|---|
/// | max level | 34 | 22 | 18 | 16 |
///
/// (cells per root cell at the deepest level: λ^k ≈ 5·10²⁸ for λ = 37). At these depths α^k
/// still fits the cell range exactly and λ^k fits an i128, which [`LevelFrame`] relies on.
pub fn max_level(lambda: u32) -> Result<u32, LatticeError> {
    Ok(Subdivision::from_lambda(lambda)?.max_level())
}

/// The class of a cell: its residue modulo α, an element of Z\[ω\]/(α) ≅ Z/λ, stored as the
/// index (q + t·r) mod λ with t = 3n − 1 the residue of ω ([`Subdivision::omega_residue`]).
///
/// Order: the index is that ring isomorphism, so class(a + b) = class(a) + class(b) and
/// class(a·b) = class(a)·class(b) (mod λ); class 0 is the centre digit, class 1 the digit
/// (1, 0), class t the digit (0, 1). A cell's class equals the class of its digit, its
/// position inside its regular parent. Meaningful only together with its [`Subdivision`],
/// the only source of values (so an index is always below that subdivision's λ; files store
/// [`CellClass::index`] and read it back through [`Subdivision::class`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct CellClass(u8);

impl CellClass {
    /// The index 0..λ−1.
    pub const fn index(self) -> usize {
        self.0 as usize
    }
}

impl fmt::Display for CellClass {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "class {}", self.0)
    }
}

/// A subdivision of the hexagonal hierarchy: hextile side length n = 2..=5, factor
/// λ = 3n² − 3n + 1 ∈ {7, 19, 37, 61} (default n = 4, λ = 37), generator α = n + (n−1)ω
/// (the minor-turn chirality, see the [module docs](super)).
///
/// The regular children of a level-k hex z are the λ level-(k+1) cells α·z + d, d ∈ D, the
/// hex ball of radius n − 1. D is a complete residue system mod α (checked at compile time),
/// so every cell w has exactly one decomposition w = α·parent + digit. Computing it is exact:
/// the digit is read from the class (a residue mod λ, no division), then
/// parent = (w − digit)·conj(α)/λ is an exact integer division.
///
/// Serialized as λ.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(try_from = "u32", into = "u32")]
pub struct Subdivision {
    n: u8,
}

impl Default for Subdivision {
    fn default() -> Self {
        Subdivision::DEFAULT
    }
}

impl TryFrom<u32> for Subdivision {
    type Error = LatticeError;
    /// From λ.
    fn try_from(lambda: u32) -> Result<Self, LatticeError> {
        Subdivision::from_lambda(lambda)
    }
}

impl From<Subdivision> for u32 {
    /// To λ.
    fn from(s: Subdivision) -> u32 {
        s.lambda()
    }
}

impl Subdivision {
    /// n = 4, λ = 37, α = 4 + 3ω: the paper's choice.
    pub const DEFAULT: Subdivision = Subdivision { n: 4 };

    /// Every supported subdivision, by increasing n (λ = 7, 19, 37, 61).
    pub const ALL: [Subdivision; 4] =
        [Subdivision { n: 2 }, Subdivision { n: 3 }, Subdivision { n: 4 }, Subdivision { n: 5 }];

    /// The subdivision with hextile side length n, or [`LatticeError::InvalidN`] unless
    /// 2 ≤ n ≤ 5.
    pub fn new(n: u32) -> Result<Self, LatticeError> {
        if (N_MIN..=N_MAX).contains(&n) {
            Ok(Subdivision { n: n as u8 })
        } else {
            Err(LatticeError::InvalidN(n))
        }
    }

    /// The subdivision with factor λ, or [`LatticeError::InvalidLambda`] unless λ is 7, 19,
    /// 37 or 61.
    pub fn from_lambda(lambda: u32) -> Result<Self, LatticeError> {
        Subdivision::ALL.into_iter().find(|s| s.lambda() == lambda).ok_or(LatticeError::InvalidLambda(lambda))
    }

    /// Hextile side length n (boundary sequences have n cells).
    pub const fn n(self) -> u32 {
        self.n as u32
    }

    /// Subdivision factor λ = 3n² − 3n + 1 = N(α): children per hex, classes per level.
    pub const fn lambda(self) -> u32 {
        let n = self.n as u32;
        3 * n * n - 3 * n + 1
    }

    /// Number of classes, λ, as a `usize`.
    pub const fn class_count(self) -> usize {
        self.lambda() as usize
    }

    /// Radius n − 1 of the digit ball D.
    pub const fn digit_radius(self) -> u32 {
        self.n as u32 - 1
    }

    /// The generator α = n + (n−1)ω (norm λ) of the minor-turn chirality: children of z are
    /// α·z + D.
    pub const fn alpha(self) -> Cell {
        Cell::new(self.n as i64, self.n as i64 - 1)
    }

    /// The mirror generator (n−1) + nω (3 + 4ω for λ = 37), **not** used by the hierarchy;
    /// for cross-checks with data drawn in the other chirality. conj(mirror) is a unit times
    /// α (conj(3 + 4ω) = −ω²·(4 + 3ω)), so [`Cell::conj`] maps one tiling onto the other.
    pub const fn mirror_alpha(self) -> Cell {
        Cell::new(self.n as i64 - 1, self.n as i64)
    }

    /// arg α in radians: the counter-clockwise turn of level k relative to level k + 1
    /// (a level-(k+1) lattice direction appears turned by −arg α in level-k units). In
    /// (0, π/6): the minor-turn chirality. ≈ 0.441 rad = 25.285° for λ = 37.
    pub fn turn_radians(self) -> f64 {
        let a = self.alpha().center();
        a.y.atan2(a.x)
    }

    /// arg α in degrees (see [`Subdivision::turn_radians`]).
    pub fn turn_degrees(self) -> f64 {
        self.turn_radians().to_degrees()
    }

    /// 1/√λ: the length of a level-(k+1) lattice unit in level-k units.
    pub fn scale_per_level(self) -> f64 {
        1.0 / f64::from(self.lambda()).sqrt()
    }

    /// t = 3n − 1, the residue of ω modulo α (class index of the digit (0, 1)).
    pub const fn omega_residue(self) -> u32 {
        3 * self.n as u32 - 1
    }

    /// The deepest supported level (see [`max_level`]).
    pub const fn max_level(self) -> u32 {
        MAX_LEVELS[(self.n as u32 - N_MIN) as usize]
    }

    /// Ok if `level` ≤ [`Subdivision::max_level`], else [`LatticeError::LevelTooDeep`].
    pub const fn check_level(self, level: u32) -> Result<(), LatticeError> {
        if level <= self.max_level() {
            Ok(())
        } else {
            Err(LatticeError::LevelTooDeep { level, max_level: self.max_level(), lambda: self.lambda() })
        }
    }

    fn table(self) -> &'static DigitTable {
        &DIGIT_TABLES[(self.n as u32 - N_MIN) as usize]
    }

    /// The class with index `index`, or [`LatticeError::InvalidClass`] unless index < λ.
    pub fn class(self, index: usize) -> Result<CellClass, LatticeError> {
        if index < self.class_count() {
            Ok(CellClass(index as u8))
        } else {
            Err(LatticeError::InvalidClass { index, lambda: self.lambda() })
        }
    }

    /// All λ classes in index order.
    pub fn classes(self) -> impl ExactSizeIterator<Item = CellClass> {
        (0..self.lambda() as u8).map(CellClass)
    }

    /// The digit set D in class order (digit of class c at index c): the hex ball of radius
    /// n − 1, λ cells.
    pub fn digits(self) -> &'static [Cell] {
        &self.table().by_class[..self.class_count()]
    }

    /// The class of `w`: its residue mod α (any level; see [`CellClass`]).
    pub fn class_of(self, w: Cell) -> CellClass {
        let l = i64::from(self.lambda());
        let t = self.table().omega_residue;
        CellClass((w.q().rem_euclid(l) + t * w.r().rem_euclid(l)).rem_euclid(l) as u8)
    }

    /// The digit d ∈ D of class `class` (meaningful for classes of this subdivision; an index
    /// ≥ λ is reported as [`LatticeError::InvalidClass`]).
    pub fn digit_of(self, class: CellClass) -> Result<Cell, LatticeError> {
        self.digits()
            .get(class.index())
            .copied()
            .ok_or(LatticeError::InvalidClass { index: class.index(), lambda: self.lambda() })
    }

    /// The class of x + delta for any x of class `class` (class arithmetic: a residue sum).
    pub fn shifted_class(self, class: CellClass, delta: Cell) -> CellClass {
        let l = self.lambda() as usize;
        CellClass(((class.index() + self.class_of(delta).index()) % l) as u8)
    }

    /// The digit of `w`: the d ∈ D with w ≡ d (mod α), i.e. its position in its parent.
    pub fn digit(self, w: Cell) -> Cell {
        self.digits()[self.class_of(w).index()]
    }

    /// The unique (parent, class) with w = α·parent + digit(class), exactly.
    ///
    /// parent = (w − d)·conj(α)/λ, formed in i128; the division is exact because w − d ≡ 0
    /// (mod α). |parent| = |w − d|/√λ, so it is always a valid cell.
    pub fn split(self, w: Cell) -> (Cell, CellClass) {
        let class = self.class_of(w);
        let d = self.digits()[class.index()];
        let (vq, vr) = (i128::from(w.q()) - i128::from(d.q()), i128::from(w.r()) - i128::from(d.r()));
        // conj(α) = (2n − 1) − (n − 1)ω; (a + bω)(c + eω) = (ac − be) + (ae + bc + be)ω.
        let n = i128::from(self.n);
        let (c, e) = (2 * n - 1, -(n - 1));
        let (pq, pr) = (vq * c - vr * e, vq * e + vr * c + vr * e);
        let l = i128::from(self.lambda());
        debug_assert!(pq % l == 0 && pr % l == 0, "w - digit is a multiple of alpha");
        let parent = Cell::from_i128(pq / l, pr / l).expect("a parent is smaller than its child");
        (parent, class)
    }

    /// The regular parent of `w` (see [`Subdivision::split`]).
    pub fn parent(self, w: Cell) -> Cell {
        self.split(w).0
    }

    /// The ancestor `generations` levels up (0: `w` itself).
    pub fn ancestor(self, w: Cell, generations: u32) -> Cell {
        (0..generations).fold(w, |c, _| self.parent(c))
    }

    /// α·z, or [`LatticeError::BeyondLevelLimit`] if z's children could exceed
    /// [`LEVEL_COORD_LIMIT`] (hex norm of α·z plus n − 1).
    pub fn scaled(self, z: Cell) -> Result<Cell, LatticeError> {
        let base = self.alpha().checked_mul(z).map_err(|_| LatticeError::BeyondLevelLimit { cell: z })?;
        if base.hex_norm() + u64::from(self.digit_radius()) > LEVEL_COORD_LIMIT as u64 {
            return Err(LatticeError::BeyondLevelLimit { cell: z });
        }
        Ok(base)
    }

    /// The child α·z + digit(class) of z, or [`LatticeError::BeyondLevelLimit`] /
    /// [`LatticeError::InvalidClass`].
    pub fn child(self, z: Cell, class: CellClass) -> Result<Cell, LatticeError> {
        Ok(self.scaled(z)? + self.digit_of(class)?)
    }

    /// The λ regular children α·z + d of z in class order, or
    /// [`LatticeError::BeyondLevelLimit`].
    pub fn children(self, z: Cell) -> Result<impl ExactSizeIterator<Item = Cell> + use<>, LatticeError> {
        let base = self.scaled(z)?;
        Ok(self.digits().iter().map(move |&d| base + d))
    }

    /// The level-`path.len()` descendant of the level-0 `root` reached by taking the child of
    /// class `path[i]` at step i. Errors: [`LatticeError::RootOutsideRegion`] (root hex norm
    /// above [`ROOT_RADIUS`]), [`LatticeError::LevelTooDeep`] (path longer than
    /// [`Subdivision::max_level`]), [`LatticeError::InvalidClass`].
    pub fn descend(self, root: Cell, path: &[CellClass]) -> Result<Cell, LatticeError> {
        if root.hex_norm() > ROOT_RADIUS {
            return Err(LatticeError::RootOutsideRegion { cell: root });
        }
        let level = u32::try_from(path.len()).unwrap_or(u32::MAX);
        self.check_level(level)?;
        path.iter().try_fold(root, |z, &c| self.child(z, c))
    }

    /// α^k exactly, for k ≤ [`Subdivision::max_level`] (else [`LatticeError::LevelTooDeep`]).
    /// Its norm is λ^k.
    pub fn alpha_pow(self, k: u32) -> Result<Cell, LatticeError> {
        self.check_level(k)?;
        (0..k).try_fold(Cell::ONE, |p, _| p.checked_mul(self.alpha()))
    }

    /// The frame mapping level-`level` cells and offsets to level-0 plane units, or
    /// [`LatticeError::LevelTooDeep`].
    pub fn level_frame(self, level: u32) -> Result<LevelFrame, LatticeError> {
        LevelFrame::new(self, level)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::{HashMap, HashSet};

    use proptest::prelude::*;

    use super::*;

    fn ball(radius: i64) -> Vec<Cell> {
        crate::lattice::hex_ball(radius).collect()
    }

    /// Independent slow reference for the decomposition w = α·z + d: round the exact rational
    /// w/α = w·conj(α)/λ to the nearest axial point (each coordinate rounded half away from
    /// zero, in i128), then correct by searching the hex ball of radius 2 around it for the z
    /// with w − α·z ∈ D. Panics unless exactly one z qualifies.
    fn reference_split(s: Subdivision, w: Cell) -> (Cell, Cell) {
        let n = i128::from(s.n());
        let l = i128::from(s.lambda());
        let (a0, a1) = (n, n - 1);
        let (c, e) = (2 * n - 1, -(n - 1));
        let (wq, wr) = (i128::from(w.q()), i128::from(w.r()));
        let (nq, nr) = (wq * c - wr * e, wq * e + wr * c + wr * e);
        let round = |x: i128| if x >= 0 { (2 * x + l) / (2 * l) } else { -((-2 * x + l) / (2 * l)) };
        let (zq0, zr0) = (round(nq), round(nr));
        let m = i128::from(s.digit_radius());
        let mut found = Vec::new();
        for dq in -2..=2i128 {
            for dr in -2..=2i128 {
                if (dq + dr).abs() > 2 {
                    continue;
                }
                let (zq, zr) = (zq0 + dq, zr0 + dr);
                let (pq, pr) = (a0 * zq - a1 * zr, a0 * zr + a1 * zq + a1 * zr);
                let (gq, gr) = (wq - pq, wr - pr);
                if gq.abs().max(gr.abs()).max((gq + gr).abs()) <= m {
                    found.push((Cell::from_i128(zq, zr).unwrap(), Cell::from_i128(gq, gr).unwrap()));
                }
            }
        }
        assert_eq!(found.len(), 1, "{w}: {found:?}");
        found[0]
    }

    #[test]
    fn lambda_alpha_and_turn() {
        let expect = [
            (2, 7, 19.106_605_350_869_096),
            (3, 19, 23.413_224_446_370_54),
            (4, 37, 25.284_996_046_051_788),
            (5, 61, 26.329_503_491_684_893),
        ];
        for (s, (n, lambda, deg)) in Subdivision::ALL.into_iter().zip(expect) {
            assert_eq!((s.n(), s.lambda()), (n, lambda));
            assert_eq!(s.alpha().norm(), u128::from(lambda));
            assert_eq!(s.mirror_alpha().norm(), u128::from(lambda));
            assert_eq!(s.digits().len(), lambda as usize);
            assert_eq!(ball(i64::from(n) - 1).len(), lambda as usize);
            assert!((s.turn_degrees() - deg).abs() < 1e-9, "{}", s.turn_degrees());
            assert!(s.turn_degrees() > 0.0 && s.turn_degrees() < 30.0);
            assert!(
                (s.mirror_alpha().center().y.atan2(s.mirror_alpha().center().x).to_degrees() - (60.0 - deg))
                    .abs()
                    < 1e-9
            );
            // conj(mirror α) is a unit multiple of α: same ideal, mirrored tiling.
            assert!((0..6).any(|j| s.mirror_alpha().conj() == s.alpha().rotate(j)));
            assert_eq!(Subdivision::from_lambda(lambda), Ok(s));
            assert_eq!(Subdivision::new(n), Ok(s));
        }
        assert_eq!(Subdivision::default().lambda(), 37);
        assert_eq!(Subdivision::DEFAULT.alpha(), Cell::new(4, 3));
        assert_eq!(Subdivision::new(6), Err(LatticeError::InvalidN(6)));
        assert_eq!(Subdivision::new(1), Err(LatticeError::InvalidN(1)));
        assert_eq!(Subdivision::from_lambda(36), Err(LatticeError::InvalidLambda(36)));
        assert_eq!(max_level(91), Err(LatticeError::InvalidLambda(91)));
    }

    #[test]
    fn digits_are_the_ball_in_class_order() {
        for s in Subdivision::ALL {
            let set: HashSet<Cell> = s.digits().iter().copied().collect();
            assert_eq!(set, ball(i64::from(s.digit_radius())).into_iter().collect::<HashSet<_>>());
            for (i, &d) in s.digits().iter().enumerate() {
                assert_eq!(s.class_of(d).index(), i);
                assert_eq!(s.digit(d), d);
                assert_eq!(s.split(d), (Cell::ORIGIN, s.class(i).unwrap()));
            }
            assert_eq!(s.digits()[0], Cell::ORIGIN);
            assert_eq!(s.digits()[1], Cell::ONE);
            assert_eq!(s.digits()[s.omega_residue() as usize], Cell::OMEGA);
            assert_eq!(s.class_of(s.alpha()).index(), 0);
            assert!(s.class(s.class_count()).is_err());
        }
    }

    #[test]
    fn class_is_a_ring_map() {
        for s in Subdivision::ALL {
            let l = s.class_count();
            let cells = ball(9);
            for &a in cells.iter().step_by(7) {
                for &b in cells.iter().step_by(5) {
                    let (ca, cb) = (s.class_of(a).index(), s.class_of(b).index());
                    assert_eq!(s.class_of(a + b).index(), (ca + cb) % l);
                    assert_eq!(s.class_of(a * b).index(), (ca * cb) % l);
                    assert_eq!(s.shifted_class(s.class_of(a), b), s.class_of(a + b));
                }
            }
        }
    }

    /// Every cell of a large region has exactly one (parent, digit) decomposition, found by
    /// brute force over all candidate parents, and `split` finds it; the children of a
    /// parent region cover the cells of the inner region exactly once.
    #[test]
    fn digits_form_a_complete_residue_system() {
        for s in Subdivision::ALL {
            let alpha = s.alpha();
            let mut children: HashMap<Cell, Cell> = HashMap::new();
            let parents = ball(20);
            for &z in &parents {
                for w in s.children(z).unwrap() {
                    assert!(children.insert(w, z).is_none(), "{w} has two parents");
                }
            }
            let radius = 40;
            for w in ball(radius) {
                let (p, class) = s.split(w);
                assert_eq!(alpha * p + s.digit_of(class).unwrap(), w);
                // Brute force over every parent candidate (ball(20) holds all parents of ball(40)).
                let count = parents
                    .iter()
                    .filter(|&&z| (w - alpha * z).hex_norm() <= u64::from(s.digit_radius()))
                    .count();
                assert_eq!(count, 1, "{w}");
                assert_eq!(children[&w], p);
            }
        }
    }

    #[test]
    fn max_level_table_matches_its_formula() {
        for s in Subdivision::ALL {
            let l = f64::from(s.lambda());
            let c = f64::from(s.digit_radius()) / (l.sqrt() - 1.0);
            let bound = |k: u32| 2.0 / 3f64.sqrt() * l.powf(f64::from(k) / 2.0) * (ROOT_RADIUS as f64 + c);
            let k = s.max_level();
            // Away from the boundary, so f64 rounding cannot decide it.
            assert!(bound(k) <= 0.9 * LEVEL_COORD_LIMIT as f64, "{k}");
            assert!(bound(k + 1) >= 1.1 * LEVEL_COORD_LIMIT as f64, "{k}");
            assert_eq!(max_level(s.lambda()), Ok(k));
            // What LevelFrame relies on.
            assert!(s.alpha_pow(k).is_ok());
            assert!(u128::from(s.lambda()).checked_pow(k).is_some());
        }
    }

    /// The descent that grows fastest (each step picks the digit maximizing the hex norm),
    /// from the extreme root cells, stays within the limit down to max_level; deeper is
    /// refused.
    #[test]
    fn worst_case_descent_fits_and_deeper_is_refused() {
        for s in Subdivision::ALL {
            let k = s.max_level();
            for root in
                [Cell::new(ROOT_RADIUS as i64, 0), Cell::new(0, -(ROOT_RADIUS as i64)), Cell::new(-5, 8)]
            {
                let mut z = root;
                let mut path = Vec::new();
                for _ in 0..k {
                    let (best, class) = s
                        .classes()
                        .map(|c| (s.child(z, c).unwrap(), c))
                        .max_by_key(|(w, _)| w.hex_norm())
                        .unwrap();
                    z = best;
                    path.push(class);
                }
                assert!(z.hex_norm() <= LEVEL_COORD_LIMIT as u64);
                assert_eq!(s.descend(root, &path), Ok(z));
                path.push(s.class(0).unwrap());
                assert_eq!(
                    s.descend(root, &path),
                    Err(LatticeError::LevelTooDeep { level: k + 1, max_level: k, lambda: s.lambda() })
                );
            }
            assert!(matches!(s.descend(Cell::new(9, 0), &[]), Err(LatticeError::RootOutsideRegion { .. })));
            assert!(matches!(s.alpha_pow(k + 1), Err(LatticeError::LevelTooDeep { .. })));
            // Children that would pass 2^52 are refused, however the cell was obtained.
            let edge = Cell::new(LEVEL_COORD_LIMIT / 2, 0);
            assert_eq!(s.children(edge).err(), Some(LatticeError::BeyondLevelLimit { cell: edge }));
            let huge = Cell::new(Cell::COORD_MAX, 0);
            assert_eq!(
                s.child(huge, s.class(0).unwrap()),
                Err(LatticeError::BeyondLevelLimit { cell: huge })
            );
            // Parents never fail, even at the edge of the cell range.
            let w = Cell::new(Cell::COORD_MAX, -Cell::COORD_MAX);
            let (p, c) = s.split(w);
            let back = s.alpha().checked_mul(p).unwrap().checked_add(s.digit_of(c).unwrap()).unwrap();
            assert_eq!(back, w);
        }
    }

    /// A random descent to a deep level (≥ 12), compared with an independent i128
    /// recomputation (w = α^k·root + Σ α^{k−1−i}·d_i with digits chosen from the directly
    /// enumerated ball), then climbed back with the rounding reference division.
    #[test]
    fn deep_descent_matches_slow_reference() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_pcg::Pcg64Mcg::seed_from_u64(12);
        for s in Subdivision::ALL {
            let digits = ball(i64::from(s.digit_radius()));
            for trial in 0..20 {
                let k = s.max_level() - (trial % 3);
                assert!(k >= 12);
                let root = Cell::new(rng.random_range(-4..=4), rng.random_range(-4..=4));
                let chosen: Vec<Cell> = (0..k).map(|_| digits[rng.random_range(0..digits.len())]).collect();
                let path: Vec<CellClass> = chosen.iter().map(|&d| s.class_of(d)).collect();
                let w = s.descend(root, &path).unwrap();
                // Reference: Horner in i128 with the Eisenstein product written out.
                let (a0, a1) = (i128::from(s.n()), i128::from(s.n()) - 1);
                let (mut q, mut r) = (i128::from(root.q()), i128::from(root.r()));
                for d in &chosen {
                    let (nq, nr) = (a0 * q - a1 * r, a0 * r + a1 * q + a1 * r);
                    q = nq + i128::from(d.q());
                    r = nr + i128::from(d.r());
                }
                assert_eq!((i128::from(w.q()), i128::from(w.r())), (q, r));
                assert!(w.hex_norm() <= LEVEL_COORD_LIMIT as u64);
                // Climb back: production split vs reference split, digit by digit.
                let mut c = w;
                for &d in chosen.iter().rev() {
                    let (p, class) = s.split(c);
                    assert_eq!(reference_split(s, c), (p, d));
                    assert_eq!(s.digit_of(class).unwrap(), d);
                    c = p;
                }
                assert_eq!(c, root);
                assert_eq!(s.ancestor(w, k), root);
            }
        }
    }

    fn any_subdivision() -> impl Strategy<Value = Subdivision> {
        prop::sample::select(Subdivision::ALL.to_vec())
    }

    fn level_cell() -> impl Strategy<Value = Cell> {
        let m = LEVEL_COORD_LIMIT / 16;
        (-m..m, -m..m).prop_map(|(q, r)| Cell::new(q, r))
    }

    proptest! {
        #[test]
        fn parent_of_child_round_trips(s in any_subdivision(), z in level_cell(), c in 0usize..61) {
            let c = s.class(c % s.class_count()).unwrap();
            let w = s.child(z, c).unwrap();
            prop_assert_eq!(s.split(w), (z, c));
            prop_assert_eq!(s.class_of(w), c);
        }

        #[test]
        fn split_recomposes(s in any_subdivision(), q in -(1i64 << 60)..(1 << 60), r in -(1i64 << 60)..(1 << 60)) {
            let w = Cell::new(q, r);
            let (p, c) = s.split(w);
            let d = s.digit_of(c).unwrap();
            prop_assert!(d.hex_norm() <= u64::from(s.digit_radius()));
            prop_assert_eq!(s.alpha().checked_mul(p).unwrap().checked_add(d).unwrap(), w);
            if w.hex_norm() < (1 << 40) {
                prop_assert_eq!(reference_split(s, w), (p, d));
            }
        }
    }
}

//! Hexagonal lattice cells as Eisenstein integers.

use std::fmt;
use std::ops::{Add, Mul, Neg, Sub};

use serde::{Deserialize, Serialize};

use super::LatticeError;
use crate::DVec2;

/// √3/2, the height of the lattice basis vector e2 = (1/2, √3/2).
const SQRT3_2: f64 = 0.866_025_403_784_438_6;

/// A cell of a hexagonal lattice, read as the Eisenstein integer z = q + r·ω,
/// ω = e^{iπ/3} (so ω² = ω − 1).
///
/// Axial coordinates (q, r) on the basis e1 = (1, 0), e2 = (1/2, √3/2): the cell's centre is
/// q·e1 + r·e2 in lattice units of the cell's own level (centre spacing 1). The cell does not
/// know its level; the hierarchy ([`super::Subdivision`]) gives levels their meaning.
///
/// Invariant: |q|, |r| and |q + r| are at most [`Cell::COORD_MAX`]. Every operation either
/// keeps it (negation, conjugation, rotations: always) or reports a result that would break
/// it: `checked_*` methods return [`LatticeError::Overflow`], the operators `+ - *` panic with
/// a message. Nothing wraps silently. Products are formed in i128, where they cannot overflow.
///
/// Ordering is lexicographic in (q, r); it has no geometric meaning and exists for sorted
/// containers and reproducible output.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "(i64, i64)", into = "(i64, i64)")]
pub struct Cell {
    q: i64,
    r: i64,
}

impl Cell {
    /// Largest allowed |q|, |r| and |q + r|: 2⁶² − 1, so the sum or difference of two cells
    /// always fits an i64 before it is checked.
    pub const COORD_MAX: i64 = (1 << 62) - 1;

    /// The origin 0.
    pub const ORIGIN: Cell = Cell { q: 0, r: 0 };

    /// The unit 1 = (1, 0), the neighbour along e1.
    pub const ONE: Cell = Cell { q: 1, r: 0 };

    /// The unit ω = (0, 1), the neighbour along e2 (60° from e1).
    pub const OMEGA: Cell = Cell { q: 0, r: 1 };

    /// The six units ω^j, j = 0..5, i.e. the offsets of the six neighbours, counter-clockwise
    /// from (1, 0): (1, 0), (0, 1), (−1, 1), (−1, 0), (0, −1), (1, −1).
    pub const NEIGHBOR_OFFSETS: [Cell; 6] = [
        Cell { q: 1, r: 0 },
        Cell { q: 0, r: 1 },
        Cell { q: -1, r: 1 },
        Cell { q: -1, r: 0 },
        Cell { q: 0, r: -1 },
        Cell { q: 1, r: -1 },
    ];

    /// The cell (q, r).
    ///
    /// # Panics
    /// If the coordinates break the invariant (|q|, |r|, |q + r| ≤ [`Cell::COORD_MAX`]); meant
    /// for literals and trusted values. Use [`Cell::try_new`] for anything else.
    pub const fn new(q: i64, r: i64) -> Cell {
        match Cell::from_i128(q as i128, r as i128) {
            Ok(c) => c,
            Err(_) => panic!("cell coordinates out of range"),
        }
    }

    /// The cell (q, r), or [`LatticeError::Overflow`] if the coordinates break the invariant.
    pub const fn try_new(q: i64, r: i64) -> Result<Cell, LatticeError> {
        Cell::from_i128(q as i128, r as i128)
    }

    /// The cell (q, r) from wide coordinates, or [`LatticeError::Overflow`].
    pub(crate) const fn from_i128(q: i128, r: i128) -> Result<Cell, LatticeError> {
        let max = Cell::COORD_MAX as i128;
        let s = q + r;
        if q < -max || q > max || r < -max || r > max || s < -max || s > max {
            Err(LatticeError::Overflow { q, r })
        } else {
            Ok(Cell { q: q as i64, r: r as i64 })
        }
    }

    /// Coordinate along e1.
    pub const fn q(self) -> i64 {
        self.q
    }

    /// Coordinate along e2.
    pub const fn r(self) -> i64 {
        self.r
    }

    /// The third cube coordinate s = −q − r (q + r + s = 0).
    pub const fn s(self) -> i64 {
        -self.q - self.r
    }

    /// self + other, or [`LatticeError::Overflow`].
    pub const fn checked_add(self, other: Cell) -> Result<Cell, LatticeError> {
        Cell::from_i128(self.q as i128 + other.q as i128, self.r as i128 + other.r as i128)
    }

    /// self − other, or [`LatticeError::Overflow`].
    pub const fn checked_sub(self, other: Cell) -> Result<Cell, LatticeError> {
        Cell::from_i128(self.q as i128 - other.q as i128, self.r as i128 - other.r as i128)
    }

    /// The Eisenstein product self·other, or [`LatticeError::Overflow`]:
    /// (a + bω)(c + dω) = (ac − bd) + (ad + bc + bd)ω, formed in i128 (each term < 2¹²⁴).
    pub const fn checked_mul(self, other: Cell) -> Result<Cell, LatticeError> {
        let (a, b) = (self.q as i128, self.r as i128);
        let (c, d) = (other.q as i128, other.r as i128);
        Cell::from_i128(a * c - b * d, a * d + b * c + b * d)
    }

    /// The product with a small integer k, or [`LatticeError::Overflow`].
    pub const fn checked_scale(self, k: i64) -> Result<Cell, LatticeError> {
        Cell::from_i128(self.q as i128 * k as i128, self.r as i128 * k as i128)
    }

    /// The complex conjugate: conj(q + rω) = (q + r) − rω, the mirror image in the e1 axis.
    /// Always valid (it permutes |q|, |r|, |q + r|).
    pub const fn conj(self) -> Cell {
        Cell { q: self.q + self.r, r: -self.r }
    }

    /// The product ω^j·self: rotation by j·60° counter-clockwise about the origin (any j,
    /// taken mod 6). Always valid.
    pub const fn rotate(self, j: i32) -> Cell {
        let mut c = self;
        let mut i = 0;
        while i < j.rem_euclid(6) {
            // ω·(q + rω) = −r + (q + r)ω.
            c = Cell { q: -c.r, r: c.q + c.r };
            i += 1;
        }
        c
    }

    /// The norm N(z) = z·conj(z) = q² + qr + r² (squared Euclidean length in lattice units²;
    /// multiplicative: N(ab) = N(a)·N(b)). Exact: it is below 3·2¹²⁴.
    pub const fn norm(self) -> u128 {
        let (q, r) = (self.q as i128, self.r as i128);
        (q * q + q * r + r * r) as u128
    }

    /// Hex distance from the origin, max(|q|, |r|, |q + r|): the ring the cell lies on.
    pub const fn hex_norm(self) -> u64 {
        let (a, b, c) = (self.q.unsigned_abs(), self.r.unsigned_abs(), (self.q + self.r).unsigned_abs());
        let m = if a > b { a } else { b };
        if m > c { m } else { c }
    }

    /// Hex distance to `other` (fewest neighbour steps), exact for any two cells.
    pub const fn hex_distance(self, other: Cell) -> u64 {
        let dq = self.q as i128 - other.q as i128;
        let dr = self.r as i128 - other.r as i128;
        let (a, b, c) = (dq.unsigned_abs(), dr.unsigned_abs(), (dq + dr).unsigned_abs());
        let m = if a > b { a } else { b };
        (if m > c { m } else { c }) as u64
    }

    /// The six neighbours, in the order of [`Cell::NEIGHBOR_OFFSETS`], or
    /// [`LatticeError::Overflow`] at the edge of the coordinate range.
    pub fn checked_neighbors(self) -> Result<[Cell; 6], LatticeError> {
        let mut out = [Cell::ORIGIN; 6];
        for (o, d) in out.iter_mut().zip(Cell::NEIGHBOR_OFFSETS) {
            *o = self.checked_add(d)?;
        }
        Ok(out)
    }

    /// The six neighbours, in the order of [`Cell::NEIGHBOR_OFFSETS`].
    ///
    /// # Panics
    /// At the edge of the coordinate range (see [`Cell::checked_neighbors`]).
    pub fn neighbors(self) -> [Cell; 6] {
        Cell::NEIGHBOR_OFFSETS.map(|d| self + d)
    }

    /// Whether `other` is one of the six neighbours.
    pub const fn is_adjacent(self, other: Cell) -> bool {
        self.hex_distance(other) == 1
    }

    /// Cartesian centre q·e1 + r·e2 = (q + r/2, r·√3/2), in lattice units of the cell's own
    /// level. Exact to one rounding per component for |q|, |r| ≤ 2⁵².
    pub fn center(self) -> DVec2 {
        let (q, r) = (self.q as f64, self.r as f64);
        DVec2::new(q + 0.5 * r, SQRT3_2 * r)
    }
}

/// The hex ball of radius `radius` around the origin: every cell with hex distance ≤ `radius`,
/// in (q, r) lexicographic order; 3·radius·(radius + 1) + 1 cells (none for a negative radius).
///
/// Panics if `radius` exceeds the coordinate range (callers use small radii).
pub fn hex_ball(radius: i64) -> impl Iterator<Item = Cell> {
    (-radius..=radius)
        .flat_map(move |q| (-radius..=radius).map(move |r| (q, r)))
        .filter(move |&(q, r)| (q + r).abs() <= radius)
        .map(|(q, r)| Cell::new(q, r))
}

impl TryFrom<(i64, i64)> for Cell {
    type Error = LatticeError;
    fn try_from((q, r): (i64, i64)) -> Result<Cell, LatticeError> {
        Cell::try_new(q, r)
    }
}

impl From<Cell> for (i64, i64) {
    fn from(c: Cell) -> (i64, i64) {
        (c.q, c.r)
    }
}

impl fmt::Display for Cell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({}, {})", self.q, self.r)
    }
}

impl Neg for Cell {
    type Output = Cell;
    /// −z; always valid (the invariant is symmetric).
    fn neg(self) -> Cell {
        Cell { q: -self.q, r: -self.r }
    }
}

impl Add for Cell {
    type Output = Cell;
    /// # Panics
    /// If the sum leaves the coordinate range (use [`Cell::checked_add`] to handle it).
    fn add(self, other: Cell) -> Cell {
        match self.checked_add(other) {
            Ok(c) => c,
            Err(e) => panic!("{self} + {other}: {e}"),
        }
    }
}

impl Sub for Cell {
    type Output = Cell;
    /// # Panics
    /// If the difference leaves the coordinate range (use [`Cell::checked_sub`]).
    fn sub(self, other: Cell) -> Cell {
        match self.checked_sub(other) {
            Ok(c) => c,
            Err(e) => panic!("{self} - {other}: {e}"),
        }
    }
}

impl Mul for Cell {
    type Output = Cell;
    /// # Panics
    /// If the product leaves the coordinate range (use [`Cell::checked_mul`]).
    fn mul(self, other: Cell) -> Cell {
        match self.checked_mul(other) {
            Ok(c) => c,
            Err(e) => panic!("{self} * {other}: {e}"),
        }
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;

    /// Cells in a range where sums and products of two stay valid.
    fn small() -> impl Strategy<Value = Cell> {
        (-(1i64 << 29)..(1 << 29), -(1i64 << 29)..(1 << 29)).prop_map(|(q, r)| Cell::new(q, r))
    }

    #[test]
    fn omega_squared_is_omega_minus_one() {
        assert_eq!(Cell::OMEGA * Cell::OMEGA, Cell::OMEGA - Cell::ONE);
        // ω⁶ = 1, ω³ = −1.
        assert_eq!(Cell::ONE.rotate(3), -Cell::ONE);
        assert_eq!(Cell::ONE.rotate(6), Cell::ONE);
        assert_eq!(Cell::ONE.rotate(-1), Cell::new(1, -1));
    }

    #[test]
    fn neighbors_are_the_units_counter_clockwise() {
        for (j, d) in Cell::NEIGHBOR_OFFSETS.iter().enumerate() {
            assert_eq!(*d, Cell::ONE.rotate(j as i32));
            assert_eq!(d.norm(), 1);
            assert_eq!(d.hex_norm(), 1);
            let angle = d.center().y.atan2(d.center().x).to_degrees();
            assert!((angle - 60.0 * j as f64 + if j > 3 { 360.0 } else { 0.0 }).abs() < 1e-9, "{j}: {angle}");
        }
        let c = Cell::new(5, -2);
        assert!(c.neighbors().iter().all(|n| n.is_adjacent(c)));
    }

    #[test]
    fn overflow_is_reported_not_wrapped() {
        let m = Cell::COORD_MAX;
        assert!(Cell::try_new(m, 0).is_ok());
        assert_eq!(Cell::try_new(m, 1), Err(LatticeError::Overflow { q: m as i128, r: 1 }));
        assert!(Cell::try_new(i64::MIN, 0).is_err());
        let big = Cell::new(m, 0);
        assert!(big.checked_add(Cell::ONE).is_err());
        assert!(big.checked_mul(Cell::new(2, 0)).is_err());
        assert!(big.checked_neighbors().is_err());
        assert!(big.checked_mul(big).is_err());
        // Unit operations never overflow.
        assert_eq!(big.conj().conj(), big);
        assert_eq!(big.rotate(1).hex_norm(), big.hex_norm());
        assert_eq!(big.hex_distance(-big), 2 * m as u64);
    }

    #[test]
    #[should_panic(expected = "outside the coordinate range")]
    fn operators_panic_instead_of_wrapping() {
        let _ = Cell::new(Cell::COORD_MAX, 0) + Cell::ONE;
    }

    #[test]
    fn serde_round_trip_validates() {
        let c = Cell::new(-3, 7);
        let t: (i64, i64) = c.into();
        assert_eq!(Cell::try_from(t), Ok(c));
        assert!(Cell::try_from((i64::MAX, 0)).is_err());
    }

    proptest! {
        #[test]
        fn ring_laws(a in small(), b in small(), c in -1000i64..1000) {
            let c = Cell::new(c, 3 - c);
            prop_assert_eq!(a * b, b * a);
            prop_assert_eq!((a + b) * c, a * c + b * c);
            prop_assert_eq!(a - b + b, a);
            prop_assert_eq!((a * b).norm(), a.norm() * b.norm());
            prop_assert_eq!((a * b).conj(), a.conj() * b.conj());
            prop_assert_eq!(a * a.conj(), Cell::new(a.norm() as i64, 0));
            prop_assert_eq!(a.rotate(1), a * Cell::OMEGA);
            prop_assert_eq!(a.hex_distance(b), (a - b).hex_norm());
            // Euclidean and hex norms: (√3/2)·h ≤ |z| ≤ h.
            let h = a.hex_norm() as f64;
            let e = (a.norm() as f64).sqrt();
            prop_assert!(e <= h * (1.0 + 1e-12) && e >= 0.75f64.sqrt() * h * (1.0 - 1e-12));
            let p = a.center();
            prop_assert!((p.length_squared() - a.norm() as f64).abs() <= 1e-9 * a.norm() as f64 + 1e-9);
        }
    }
}

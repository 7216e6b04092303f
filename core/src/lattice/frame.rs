//! Level-k lattice units → level-0 plane units: the only floating-point step of the lattice.

use super::{Cell, LatticeError, Subdivision};
use crate::DVec2;

/// Bound on the error of [`LevelFrame::level0_from_cell`] per component, in units of
/// ε·|p| (ε = 2⁻⁵³, p the exact position); derived in the [`LevelFrame`] docs, checked by a
/// test against exact rational arithmetic.
pub const LEVEL0_ERROR_ULPS: f64 = 8.0;

/// The similarity from level-k lattice units to level-0 plane units: p = α^{-k}·z as a
/// complex product (a shrink by λ^{-k/2} and a turn by −k·arg α).
///
/// A level-k cell w is centred at α^{-k}·w in level-0 units (ALGORITHM.md §2); every level-0
/// cell keeps centre spacing 1 and a level-k cell has centre spacing λ^{-k/2}.
///
/// Accuracy: α^k is exact (an integer, [`Subdivision::alpha_pow`]); α^{-k} = conj(α^k)/λ^k is
/// rounded once per operation (λ^k exact in u128 and rounded once to f64), each component
/// within 4ε relative. Mapping a cell with |q|, |r| ≤ 2⁵² (every cell of a supported level) adds
/// the rounding of its centre (≤ 2ε) and of the complex product, so each output component is
/// within [`LEVEL0_ERROR_ULPS`]·ε·|p| of the exact value (≈ 9·10⁻¹⁶·|p|; the Cauchy–Schwarz
/// bound |ac| + |bd| ≤ |w|·|α^{-k}| = |p| keeps cancellation harmless).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LevelFrame {
    subdivision: Subdivision,
    level: u32,
    alpha_pow: Cell,
    /// α^{-k} as a complex number (x = real part, y = imaginary part).
    inverse: DVec2,
    /// α^k as a complex number.
    forward: DVec2,
}

/// Complex product of two plane vectors read as complex numbers.
fn complex_mul(a: DVec2, b: DVec2) -> DVec2 {
    DVec2::new(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x)
}

impl LevelFrame {
    /// The frame of level `level`, or [`LatticeError::LevelTooDeep`] beyond
    /// [`Subdivision::max_level`].
    pub fn new(subdivision: Subdivision, level: u32) -> Result<Self, LatticeError> {
        let alpha_pow = subdivision.alpha_pow(level)?;
        // Fits: checked by a test for every supported (λ, max level).
        let norm = u128::from(subdivision.lambda()).pow(level) as f64;
        let inverse = alpha_pow.conj().center() / norm;
        Ok(LevelFrame { subdivision, level, alpha_pow, inverse, forward: alpha_pow.center() })
    }

    /// The level k this frame maps from.
    pub fn level(&self) -> u32 {
        self.level
    }

    /// The subdivision it belongs to.
    pub fn subdivision(&self) -> Subdivision {
        self.subdivision
    }

    /// α^k, exactly.
    pub fn alpha_pow(&self) -> Cell {
        self.alpha_pow
    }

    /// α^{-k} as a complex number (x real, y imaginary), rounded as described above.
    pub fn inverse(&self) -> DVec2 {
        self.inverse
    }

    /// λ^{-k/2}: the length in level-0 units of one level-k lattice unit.
    pub fn scale(&self) -> f64 {
        self.inverse.length()
    }

    /// Centre of the level-k cell `w`, in level-0 units (accuracy in the type docs).
    pub fn level0_from_cell(&self, w: Cell) -> DVec2 {
        complex_mul(w.center(), self.inverse)
    }

    /// A vector or point `v` given in level-k lattice units (Cartesian, the frame of
    /// [`Cell::center`]), in level-0 units: e.g. an offset from a level-k cell centre.
    pub fn level0_from_local(&self, v: DVec2) -> DVec2 {
        complex_mul(v, self.inverse)
    }

    /// The inverse map: a level-0 point in level-k lattice units (Cartesian), rounded.
    pub fn local_from_level0(&self, p: DVec2) -> DVec2 {
        complex_mul(p, self.forward)
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use super::*;
    use crate::lattice::LEVEL_COORD_LIMIT;

    /// Unit roundoff of f64, 2⁻⁵³.
    const EPS: f64 = f64::EPSILON / 2.0;

    /// Exact rational centre of w at level k, rounded at the end: the numerator w·conj(α^k) is
    /// exact in i128, then x = (2·nq + nr)/(2λ^k), y = nr·√3/(2λ^k) (≤ 3 roundings).
    fn reference_position(s: Subdivision, w: Cell, k: u32) -> DVec2 {
        let a = s.alpha_pow(k).unwrap().conj();
        let (wq, wr) = (i128::from(w.q()), i128::from(w.r()));
        let (c, d) = (i128::from(a.q()), i128::from(a.r()));
        let (nq, nr) = (wq * c - wr * d, wq * d + wr * c + wr * d);
        let l = u128::from(s.lambda()).pow(k) as f64;
        DVec2::new((2 * nq + nr) as f64 / (2.0 * l), nr as f64 * 3f64.sqrt() / (2.0 * l))
    }

    #[test]
    fn level_zero_is_the_identity_and_one_level_turns_by_minus_arg_alpha() {
        for s in Subdivision::ALL {
            let f0 = s.level_frame(0).unwrap();
            assert_eq!(f0.level0_from_cell(Cell::new(3, -2)), Cell::new(3, -2).center());
            let f1 = s.level_frame(1).unwrap();
            // α·z at level 1 sits where z sits at level 0.
            let z = Cell::new(2, 5);
            assert!((f1.level0_from_cell(s.alpha() * z) - z.center()).length() < 1e-14);
            let e = f1.level0_from_cell(Cell::ONE);
            assert!((e.length() - s.scale_per_level()).abs() < 1e-15);
            assert!((e.y.atan2(e.x) + s.turn_radians()).abs() < 1e-14);
            assert!((f1.scale() - s.scale_per_level()).abs() < 1e-15);
            let p = DVec2::new(0.3, -0.7);
            assert!((f1.local_from_level0(f1.level0_from_local(p)) - p).length() < 1e-15);
            assert!(matches!(s.level_frame(s.max_level() + 1), Err(LatticeError::LevelTooDeep { .. })));
        }
    }

    /// Children of a cell sit around their parent's centre: the child of digit d is at
    /// parent + α^{-(k+1)}·d, within the parent hex (|d| ≤ n − 1 ≈ √λ/√3 level-(k+1) units).
    #[test]
    fn children_surround_their_parent() {
        for s in Subdivision::ALL {
            let k = 5;
            let (fk, fk1) = (s.level_frame(k).unwrap(), s.level_frame(k + 1).unwrap());
            let z = Cell::new(-17, 40);
            let pz = fk.level0_from_cell(z);
            for (w, d) in s.children(z).unwrap().zip(s.digits()) {
                let expect = pz + fk1.level0_from_local(d.center());
                assert!((fk1.level0_from_cell(w) - expect).length() < 1e-12 * pz.length().max(1.0));
            }
        }
    }

    proptest! {
        #[test]
        fn position_accuracy(si in 0usize..4, k in 0u32..35, q in -LEVEL_COORD_LIMIT..LEVEL_COORD_LIMIT, r in -LEVEL_COORD_LIMIT..LEVEL_COORD_LIMIT) {
            let s = Subdivision::ALL[si];
            let k = k.min(s.max_level());
            prop_assume!((q + r).abs() <= LEVEL_COORD_LIMIT);
            let w = Cell::new(q, r);
            let f = s.level_frame(k).unwrap();
            let exact = reference_position(s, w, k);
            let got = f.level0_from_cell(w);
            // Our bound plus the reference's own ≤ 4ε rounding.
            let tol = (LEVEL0_ERROR_ULPS + 4.0) * EPS * exact.length();
            prop_assert!((got.x - exact.x).abs() <= tol && (got.y - exact.y).abs() <= tol,
                "{} {:?} {:?}", w, got, exact);
        }
    }
}

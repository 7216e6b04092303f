//! How a parent's children move between two rank-range columns as its density rises.
//!
//! At a fractional rank range ρ = c + t (0 < t < 1) the sampler emits ranks below c of every
//! parent and rank c of the parents whose dither u = (their rank in their parent + ½)/λ is
//! below t. Where the emitted children sit is the offset table's columns c and c + 1 mixed by
//! a weight s, and the two rules here differ only in s:
//!
//! - [`Transition::Blend`] (the authors', ALGORITHM.md §7): s = t for every parent, so every
//!   parent sits halfway between its two columns at t = ½. A table baked column by column
//!   cancels the tiling's lattice peaks in each column, not in the blend of two (the phases
//!   of the mixed positions are not the mix of the phases), so between columns the peaks
//!   come back: 10⁶ uniform points at ρ = 15.4, columns 15 and 16 re-baked with the lattice
//!   guard and without its halfway part, largest 2D peak 0.035 and anisotropy +2.1 / +19.5
//!   dB, against 0.012 and +0.4 / +1.2 dB at ρ = 16.
//! - [`Transition::PerParent`]: each parent passes from column c to column c + 1 on its own,
//!   over a window of t of width [`PER_PARENT_WIDTH`] around its dither (s = clamp((t −
//!   u·(1 − W))/W, 0, 1)), which is where its rank-c child appears. At any t nearly every
//!   parent is wholly in one column, as that column was baked, and the mixture of the two
//!   columns' parents keeps each one's cancellation: the same table at ρ = 15.4 gives 0.012
//!   and +0.8 / +3.3 dB. It costs low-frequency power (P_low 0.048 against 0.035 at 15.4):
//!   a parent of one column sits next to parents of the other, which its bake never saw.
//!
//! - [`Transition::Upper`]: s = 1 for every parent at every t > 0, so every ρ ∈ (c, c + 1]
//!   reads column c + 1 alone, whose last rank the parents with u ≥ t leave out. No point is
//!   ever between two columns' places, so near-coincident pairs of half-moved points cannot
//!   occur (shipped `blue`, ρ from 1 to 5 at level 3: nearest-neighbour 1st percentile ≥ 0.55
//!   d_max, against ≥ 0.14 blended), but a column baked without its last rank's absence in
//!   mind leaves holes (P_low 0.21 just above ρ = 1): a table for it is baked with `bake
//!   --between K --transition upper` (docs/quality-sweep.md).
//!
//! - [`Transition::Paths`]: each parent on a path of its own, through sets baked for the
//!   mixtures of parents before and after their passage ([`crate::lut::paths`]): for t < u
//!   its c points from column c to a *before* set B (at t = u), for t > u its c + 1 points
//!   from an *after* set A (at t = u) to column c + 1. Sampled here (this function) as
//!   PerParent of width 0 (column c for t < u, c + 1 after), which is what a table without
//!   those sets gives; a table with them answers [`crate::sampling::OffsetTable::path_offsets_at`].
//!   Shipped `blue`, ρ = 1 + k/8 at level 3 (one seed, docs/quality-sweep.md): P_low
//!   0.034–0.040 against 0.06–0.17 per-parent, nearest-neighbour p1 0.54–0.66 against
//!   0.18–0.33.
//!
//! Blend and PerParent are continuous in ρ (s is continuous in t, 0 at t = 0 and 1 at t = 1 for
//! every dither), so positions move continuously with density; Upper jumps at whole ρ from
//! column c to column c + 1 without its last rank. All three give every parent wholly column
//! c at an integer ρ = c.

/// The width W of a parent's passage between columns, in units of the fractional rank range t.
/// At most 1/(2λ) = 0.0135 a parent passes in the step of t where its own child appears;
/// wider passages overlap. Measured at 10⁶ uniform points, ρ = 15.4 (columns 15–16 guarded):
/// W = 0.0135 → P_low 0.049, anisotropy +0.77 / +3.7 dB; 0.05 → 0.048, +0.78 / +3.3; 0.15 →
/// 0.047, +0.82 / +5.4; 0.3 → 0.043, +0.91 / +9.3; 0.6 → 0.033, +1.49 / +17.7 (Blend: W = 1).
pub const PER_PARENT_WIDTH: f64 = 0.05;

/// The rule mixing two columns' offsets at a fractional rank range (see the [module
/// docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Transition {
    /// Every parent at the same mix s = t of its two columns.
    #[default]
    Blend,
    /// Each parent passes from one column to the next near its own dither.
    PerParent,
    /// Every parent reads the upper column ⌈ρ⌉ alone: ranks below ⌈ρ⌉ − 1 at that column's
    /// offsets, rank ⌈ρ⌉ − 1 there too in the parents whose dither is below the fraction.
    Upper,
    /// Each parent on its own path through baked before/after sets (see the [module
    /// docs](self)); without those sets, PerParent of width 0.
    Paths,
}

impl Transition {
    /// The fractional column a parent with dither `dither` ∈ (0, 1) reads its offsets at, for
    /// its rank range `column` ∈ [1, λ]: ⌊column⌋ + s (see the [module docs](self)). Blend
    /// returns `column` itself; an integer `column` is returned as it is by both.
    #[inline]
    pub fn column(self, column: f64, dither: f64) -> f64 {
        match self {
            Transition::Blend => column,
            Transition::PerParent => {
                let lo = column.floor();
                let t = column - lo;
                lo + ((t - dither * (1.0 - PER_PARENT_WIDTH)) / PER_PARENT_WIDTH).clamp(0.0, 1.0)
            }
            Transition::Upper => column.ceil(),
            Transition::Paths => {
                let lo = column.floor();
                if column == lo || column - lo < dither { lo } else { lo + 1.0 }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every parent passes from column c to c + 1 continuously and in order of its dither,
    /// wholly in column c + 1 once its rank-c child appears plus W·(1 − u) (and wholly in c
    /// until W·u before), and Blend is the identity. Control: a parent's passage is steep
    /// (a step of t of 10⁻³ moves it by W⁻¹·10⁻³ of the way), as Blend's is not.
    #[test]
    fn parents_pass_between_columns_continuously_in_dither_order() {
        let lambda = 37;
        let dithers: Vec<f64> = (0..lambda).map(|r| crate::sampling::dither(r, lambda as usize)).collect();
        for c in [1.0, 15.0, 36.0] {
            for &u in &dithers {
                let s = |t: f64| Transition::PerParent.column(c + t, u) - c;
                assert_eq!(s(0.0), 0.0);
                assert!(s(0.999_999_999) > 0.999, "wholly the upper column near t = 1 (u = {u})");
                assert_eq!(Transition::PerParent.column(c + 1.0, u), c + 1.0);
                assert!(s(u - PER_PARENT_WIDTH * u).abs() < 1e-12);
                assert!((s(u + PER_PARENT_WIDTH * (1.0 - u)) - 1.0).abs() < 1e-9);
                let mut last = 0.0;
                for k in 1..=1000 {
                    let t = f64::from(k) / 1000.0;
                    let now = s(t);
                    assert!(now >= last && now - last <= 1e-3 / PER_PARENT_WIDTH + 1e-9, "u {u} t {t}");
                    last = now;
                }
                assert_eq!(Transition::Blend.column(c + 0.3, u), c + 0.3);
            }
            // Lower dithers pass first.
            let at = |t: f64| -> Vec<f64> {
                dithers.iter().map(|&u| Transition::PerParent.column(c + t, u)).collect()
            };
            assert!(at(0.5).windows(2).all(|w| w[0] >= w[1]));
        }
        // Upper: the upper column for every parent, whole ranges as they are.
        for (c, u) in [(1.0001, 0.9), (15.5, 0.1), (36.999, 0.5)] {
            assert_eq!(Transition::Upper.column(c, u), c.ceil());
        }
        assert_eq!(Transition::Upper.column(16.0, 0.3), 16.0);
        // Paths: the lower column until the parent's own dither, then the upper one.
        assert_eq!(Transition::Paths.column(3.0, 0.5), 3.0);
        assert_eq!(Transition::Paths.column(3.49, 0.5), 3.0);
        assert_eq!(Transition::Paths.column(3.5, 0.5), 4.0);
        assert_eq!(Transition::Paths.column(3.999, 0.5), 4.0);
        let steep = Transition::PerParent.column(15.5005, 0.5) - Transition::PerParent.column(15.4995, 0.5);
        assert!(steep > 0.01, "control: the passage is steep ({steep})");
        assert!(
            (Transition::Blend.column(15.5005, 0.5) - Transition::Blend.column(15.4995, 0.5) - 1e-3).abs()
                < 1e-9
        );
    }
}

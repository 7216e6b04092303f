//! Keeping a bake's points off the tiling's own hex lattices.
//!
//! Every parent of a bake window sits on the hexagonal lattice of its level, every grandparent
//! on the one of the level above, and a table entry moves all the points of its slot (row,
//! rank) together. At 10⁶ uniform points the largest 2D peaks of the samples lie exactly on the
//! reciprocal lattices of the parents' and the grandparents' hexes (integer coordinates, see
//! `tiling::variant_study::peaks_on_hex_lattices`), at powers (amplitude 0.05–0.07) far below
//! what [`super::peaks::PeakGuard`]'s detection square can tell from noise. Their places are
//! known in advance, so [`LatticeGuard`] watches them: each iteration it measures every
//! reciprocal vector g of each watched lattice in a band of |g| and pushes
//! down those above its target (by default [`TARGET_POWER`]) with the same damped first-order
//! (Polyak) step as the peak guard.
//!
//! # Why it is cheap: classes
//!
//! For a reciprocal vector g of a lattice Λ, the phase g·x depends on x only modulo Λ. Points
//! that are congruent modulo every watched lattice and move with the same table entry stay
//! congruent whatever the entries do: they form a **class**, and S(g) = Σ_j e^{−2πi g·x_j} is
//! a sum over classes weighted by their sizes. With the position key every slot is one class
//! for the parents', the grandparents' and the great-grandparents' lattices: the
//! grandparent's shape and the parent's rank in it fix a child's place relative to the
//! grandparent's hex, and a tile's shape fixes its own place in its parent's hexes modulo the
//! lattice of that level (measured: `position_key_slots_are_classes_of_three_generations_of_lattices`;
//! one level further up, a slot's points are not congruent). So the sums run over the slots
//! present instead of over the points (about 5× fewer at 4 points per parent). In
//! lattice coordinates u = (b1·x, b2·x) the phase of g = m1·b1 + m2·b2 is m·u, so S at every
//! vector of the band is one type-1 non-uniform FFT of the classes' lattice coordinates on
//! the integer frequencies m (`crate::spectrum::nufft`, a grid of a few hundred cells a side),
//! and the moves of all the classes for all the vectors are two type-2 transforms: each
//! iteration measures every vector of the band, whatever the number above the target, at a
//! cost of a few hundred operations per class.
//!
//! # Which classes
//!
//! A class is a property of the tiling, not of a window: a slot's points are congruent
//! wherever they lie. So the classes can come from any region in which the slots occur, and
//! a bake takes them from a window much larger than the one it optimizes (the rows a window
//! of 20 000 parents shows hold 74 % of the tiling's parents at column 16; the rest would keep
//! their peaks, measured at 10⁶ points as about a sixth of the unguarded amplitude). The
//! bake moves only the slots its window shows: the others count in the sums at their
//! offsets, and the shown ones cancel their share.
//!
//! # The step
//!
//! For each g above the target, the move of slot s is −η_g·∂P/∂o_s with P = |S(g)|²/n,
//! ∂P/∂o_s = Σ_{classes c of s} w_c·(4π/n)·g·Im(S̄·e^{−2πi g·x_c}), and η_g = ½·(P − target)
//! / |∇P|² (half the step that brings P to the target to first order). |∇P|² is summed over
//! classes: the sum over slots when every slot is one class (the position key), otherwise an
//! estimate of it (the step is then approximately Polyak's). By Im(z)² = (|z|² − Re z²)/2 it
//! is (4π/n)²·|g|²·(|S|²·Σw² − Re(S̄²·T))/2 with T = Σ_c w_c²·e^{−4πi g·x_c}, accumulated
//! beside S.
//!
//! The transforms' error is ≈ 10⁻⁷ of the white-noise level of S (`nufft`'s module docs), far
//! below any power that matters here.
//!
//! Units: torus units for points and moves, cycles per torus unit for wave vectors; powers as
//! in [`super::peaks`]. The transforms are bit-identical for any thread count, and so is the
//! guard.

use std::collections::HashMap;

use rayon::prelude::*;

use super::peaks::DAMPING;
#[cfg(test)]
use super::peaks::TARGET_POWER;
use crate::DVec2;
use crate::spectrum::nufft::{nufft_half_into, nufft_type2_half};
use crate::spectrum::{C64, half_index};
use crate::torus::{wrap_point, wrap_unit};

/// Resolution of the lattice coordinates (mod 1) that decide whether two points are congruent:
/// 2⁻³⁰ ≈ 10⁻⁹, far above the rounding of the coordinates (≈ 10⁻¹³) and far below any real
/// difference of two children's places (≈ 10⁻³ of a lattice cell and more).
const CONGRUENCE_STEPS: f64 = (1u64 << 30) as f64;

/// The largest mean phase change (radians) one step of the guard gives a class at the top of
/// its band: small enough for the step's first-order prediction to hold.
const MAX_TURN: f64 = 0.5;

/// A lattice whose reciprocal vectors a [`LatticeGuard`] watches: one of the tiling's hex
/// lattices (the parents' or the grandparents' hexes), on which the tiling's own structure
/// puts Bragg peaks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WatchedLattice {
    /// A basis of the lattice, torus units.
    pub basis: [DVec2; 2],
    /// The band watched: reciprocal vectors g with `k_lo` < |g| ≤ `k_hi` (cycles per torus
    /// unit).
    pub k_lo: f64,
    /// See `k_lo`.
    pub k_hi: f64,
}

impl WatchedLattice {
    /// The reciprocal basis b_i (b_i·a_j = δ_ij), or None for a degenerate basis.
    pub fn reciprocal(&self) -> Option<[DVec2; 2]> {
        let [a1, a2] = self.basis;
        let det = a1.perp_dot(a2);
        (det != 0.0 && det.is_finite())
            .then(|| [DVec2::new(a2.y, -a2.x) / det, DVec2::new(-a1.y, a1.x) / det])
    }
}

/// One watched lattice with its reciprocal basis and its band of vectors.
#[derive(Clone, Debug)]
struct Watch {
    /// Reciprocal basis b1, b2 (cycles per torus unit).
    reciprocal: [DVec2; 2],
    /// Largest |m1|, |m2| in the band: the transforms' K.
    kmax: usize,
    /// The band's top frequency (cycles per unit).
    k_hi: f64,
    /// The band: integer coordinates (m1, m2) of its vectors, one of each ±m pair (m1 > 0, or
    /// m1 = 0 < m2), with their half-plane index for K = `kmax`.
    band: Vec<([i32; 2], usize)>,
    /// Per vector of `band`: the power it is pushed down to.
    targets: Vec<f64>,
    /// The vectors (positions in `band`) found above their targets at the last measurement
    /// (and pushed down by it).
    active: Vec<usize>,
}

/// How a [`LatticeGuard`] weighs its classes.
#[derive(Clone, Copy, Debug)]
pub enum ClassWeights<'a> {
    /// Every counted point weighs 1: the spectrum of these points.
    Points,
    /// Slot s weighs `shares[s]` in all, shared by its classes in proportion to their
    /// points, and the weights are scaled to sum to `points`: the spectrum of a region of
    /// `points` points in which the slots occur in proportion to the shares (a bake passes the
    /// rows' shares of the whole tiling, [`super::KeyDesign::row_frequencies`], and its
    /// window's number of points, so that the peaks pushed down are those of any large
    /// region, at the window's scale of power, not those of the window's own row counts,
    /// which a few hundred reciprocal vectors can be fitted to).
    Shares {
        /// Per slot: its share (slots beyond the slice, or with share 0, weigh nothing).
        shares: &'a [f64],
        /// The number of points the powers are per.
        points: f64,
    },
}

/// The watched lattices of one column's bake, with the classes of its counted points.
#[derive(Clone, Debug)]
pub struct LatticeGuard {
    watches: Vec<Watch>,
    /// Per class: the place of its points at zero offset (their centroid, any unit the
    /// lattices are given in).
    base: Vec<DVec2>,
    /// Per class: the slot (table entry) its points move with.
    slot: Vec<usize>,
    /// Per class: whether its slot is held (counted in the sums, never moved).
    held: Vec<bool>,
    /// Per class: its weight (its number of counted points with [`ClassWeights::Points`]).
    weight: Vec<f64>,
    /// Per class: weight².
    weight_sq: Vec<f64>,
    /// Σ weight: n, the number of points the powers are per (0 if no weight is positive).
    total: f64,
    /// Σ weight².
    total_sq: f64,
    /// The fraction of the fitted step taken ([`LatticeGuard::set_step_fraction`]).
    step_fraction: f64,
}

/// Points that are congruent modulo every lattice of a [`classify`] and move with one key (a
/// table entry, or anything that maps to one): their place at zero offset and their number.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Class {
    /// The points' place at zero offset (one of them; the others differ by lattice vectors).
    pub base: DVec2,
    /// What they move with.
    pub key: usize,
    /// How many there are.
    pub points: f64,
}

/// The classes of the counted points (`mask`) of `centroids` modulo every lattice of `bases`
/// (each a basis; degenerate ones are ignored), each point keyed `key_of(index)`, in order
/// of first occurrence.
pub fn classify(
    bases: &[[DVec2; 2]],
    centroids: &[DVec2],
    mask: &[bool],
    key_of: impl Fn(usize) -> usize,
) -> Vec<Class> {
    let reciprocals: Vec<[DVec2; 2]> = bases
        .iter()
        .filter_map(|&basis| WatchedLattice { basis, k_lo: 0.0, k_hi: 0.0 }.reciprocal())
        .collect();
    let congruence = |t: f64| (wrap_unit(t) * CONGRUENCE_STEPS).round().rem_euclid(CONGRUENCE_STEPS) as u64;
    let mut index: HashMap<(usize, Vec<u64>), usize> = HashMap::new();
    let mut classes: Vec<Class> = Vec::new();
    for (i, p) in centroids.iter().enumerate().filter(|&(i, _)| mask[i]) {
        let congruent: Vec<u64> = reciprocals.iter().flat_map(|b| b.map(|b| congruence(b.dot(*p)))).collect();
        let key = key_of(i);
        let class = *index.entry((key, congruent)).or_insert_with(|| {
            classes.push(Class { base: *p, key, points: 0.0 });
            classes.len() - 1
        });
        classes[class].points += 1.0;
    }
    classes
}

impl LatticeGuard {
    /// A guard of `lattices` (degenerate ones, or with an empty band, are ignored) for the
    /// counted points (`mask`) of `centroids` (the points' places at zero offset), each
    /// moving with table entry `slot_of(index)`, pushing every watched vector down to power
    /// `target` (> 0; [`TARGET_POWER`] is the peak guard's). A point is at its centroid plus
    /// its slot's offset, as with a table; the classes do not depend on the offsets.
    ///
    /// The points need not be a bake's window: any region of the tiling in which every slot
    /// of interest occurs gives the same classes (a slot's points are congruent wherever they
    /// are), and with [`ClassWeights::Shares`] the same weights.
    pub fn new(
        lattices: &[WatchedLattice],
        centroids: &[DVec2],
        mask: &[bool],
        slot_of: impl Fn(usize) -> usize,
        weights: ClassWeights,
        target: f64,
    ) -> LatticeGuard {
        let bases: Vec<[DVec2; 2]> = lattices.iter().map(|l| l.basis).collect();
        LatticeGuard::from_classes(lattices, &classify(&bases, centroids, mask, slot_of), weights, target)
    }

    /// [`LatticeGuard::new`] for classes already found by [`classify`] modulo (at least) the
    /// watched lattices, keyed by slot: what a bake does, classifying its class window once
    /// for every column.
    pub fn from_classes(
        lattices: &[WatchedLattice],
        classes: &[Class],
        weights: ClassWeights,
        target: f64,
    ) -> LatticeGuard {
        let watches: Vec<Watch> = lattices
            .iter()
            .filter(|l| l.k_hi > l.k_lo.max(0.0) && l.k_hi.is_finite())
            .filter_map(|l| l.reciprocal().map(|reciprocal| Watch::new(l, reciprocal)))
            .filter(|w| !w.band.is_empty())
            .collect();
        let mut guard = LatticeGuard {
            watches,
            base: classes.iter().map(|c| c.base).collect(),
            slot: classes.iter().map(|c| c.key).collect(),
            held: vec![false; classes.len()],
            weight: classes.iter().map(|c| c.points).collect(),
            weight_sq: Vec::new(),
            total: 0.0,
            total_sq: 0.0,
            step_fraction: 1.0,
        };
        guard.set_target(|_| target);
        if let ClassWeights::Shares { shares: slot_weights, points: counted } = weights {
            let mut in_slot: HashMap<usize, f64> = HashMap::new();
            for (&slot, &w) in guard.slot.iter().zip(&guard.weight) {
                *in_slot.entry(slot).or_default() += w;
            }
            for (w, slot) in guard.weight.iter_mut().zip(&guard.slot) {
                *w *= slot_weights.get(*slot).copied().unwrap_or(0.0) / in_slot[slot];
            }
            let sum: f64 = guard.weight.iter().sum();
            let scale = if sum > 0.0 && sum.is_finite() { counted / sum } else { 0.0 };
            guard.weight.iter_mut().for_each(|w| *w *= scale);
        }
        guard.weight_sq = guard.weight.iter().map(|w| w * w).collect();
        guard.total = guard.weight.iter().sum();
        guard.total_sq = guard.weight_sq.iter().sum();
        guard
    }

    /// Sets the power each watched vector g (cycles per unit of the lattices) is pushed down
    /// to: `target(g)`, which must be positive (the constructors' target is the same at every
    /// vector). A bake makes it relative to the spectrum it aims at (see
    /// [`super::BakeParams::lattice_relative`]): a Bragg peak shows against the rest of the
    /// spectrum where it stands, so one of a given power stands out far more where the
    /// spectrum is low.
    pub fn set_target(&mut self, target: impl Fn(DVec2) -> f64) {
        for watch in &mut self.watches {
            watch.targets = watch.band.iter().map(|&(m, _)| target(vector(watch.reciprocal, m))).collect();
        }
    }

    /// Takes `fraction` ∈ (0, 1] of the fitted step at each [`LatticeGuard::suppress`]
    /// (default 1). A bake moves the slots by the sum of the guard's step and its descent's,
    /// and each repairs what the other's step disturbs: a shorter guard step reaches about the
    /// same peak powers with less damage to the local spectrum (column 16, `gbn`, 10⁶
    /// points: 2D peak 0.0142 at 1, 0.0123 at ½; N = 4096 curve deviation 0.60 at 1, 0.48 at
    /// ½).
    pub fn set_step_fraction(&mut self, fraction: f64) {
        self.step_fraction = fraction;
    }

    /// Holds the slots for which `held` is true: they count in the sums at the offsets given
    /// and get no move, and the step is fitted to the moves of the others (a bake holds the
    /// slots its window does not show, whose local spectrum nothing else would keep).
    pub fn hold(&mut self, held: impl Fn(usize) -> bool) {
        self.held = self.slot.iter().map(|&s| held(s)).collect();
    }

    /// Number of classes (points congruent modulo every watched lattice, in one slot).
    pub fn class_count(&self) -> usize {
        self.weight.len()
    }

    /// The vectors found above their targets at the last [`LatticeGuard::suppress`] (cycles
    /// per torus unit, one of each ±g pair).
    pub fn active(&self) -> Vec<DVec2> {
        self.watches
            .iter()
            .flat_map(|w| w.active.iter().map(|&j| vector(w.reciprocal, w.band[j].0)))
            .collect()
    }

    /// Measures every vector of every watched band with the slots at `offsets` and adds to
    /// `moves[slot]` (the unit of the centroids) the damped first-order step that brings each
    /// one above the target down to it. Returns the largest power measured before the step.
    pub fn suppress(&mut self, offsets: &[DVec2], moves: &mut [DVec2]) -> f64 {
        if self.total == 0.0 {
            return 0.0;
        }
        let mut worst = 0.0f64;
        for w in 0..self.watches.len() {
            let u = self.lattice_coordinates(w, offsets);
            worst = worst.max(self.push_down(w, &u, moves));
        }
        worst
    }

    /// The power |S(g)|²/n of every vector g of every watched band (cycles per torus unit,
    /// one of each ±g pair) with the slots at `offsets`: the spectrum of any large region of
    /// these slots at their lattice vectors, whose powers grow in proportion to the region's
    /// number of points (N/n times these at N points).
    pub fn band_powers(&self, offsets: &[DVec2]) -> Vec<(DVec2, f64)> {
        if self.total == 0.0 {
            return Vec::new();
        }
        let mut out = Vec::new();
        for w in 0..self.watches.len() {
            let u = self.lattice_coordinates(w, offsets);
            let watch = &self.watches[w];
            let s = self.transform(watch.kmax, &u, &self.weight, 1.0);
            out.extend(
                watch.band.iter().map(|&(m, i)| (vector(watch.reciprocal, m), s[i].norm_sqr() / self.total)),
            );
        }
        out
    }

    /// The power a watched vector has on average when the classes' phases are unrelated:
    /// Σw²/Σw (1 when every class is one point of weight 1).
    pub fn incoherent_power(&self) -> f64 {
        if self.total > 0.0 { self.total_sq / self.total } else { 0.0 }
    }

    /// The classes' coordinates (mod 1) in watch `w`'s lattice, the slots at `offsets`.
    fn lattice_coordinates(&self, w: usize, offsets: &[DVec2]) -> Vec<DVec2> {
        let [b1, b2] = self.watches[w].reciprocal;
        self.base
            .par_iter()
            .zip(&self.slot)
            .map(|(&c, &s)| {
                let x = c + offsets[s];
                wrap_point(DVec2::new(b1.dot(x), b2.dot(x)))
            })
            .collect()
    }

    /// Σ_c weight_c·e^{−2πi·factor·m·u_c} on the half plane of |m_i| ≤ `kmax`.
    fn transform(&self, kmax: usize, u: &[DVec2], weight: &[f64], factor: f64) -> Vec<C64> {
        let mut out = vec![C64::new(0.0, 0.0); (kmax + 1) * (2 * kmax + 1)];
        let mut scratch = Vec::new();
        nufft_half_into(u, Some(weight), kmax, factor, &mut scratch, &mut out, |d, f| *d = f);
        out
    }

    /// Measures watch `w`'s band, records the vectors above the target as active and adds
    /// their steps to `moves`. `u`: the classes' lattice coordinates. Returns the largest
    /// power measured.
    fn push_down(&mut self, w: usize, u: &[DVec2], moves: &mut [DVec2]) -> f64 {
        let watch = &self.watches[w];
        let kmax = watch.kmax;
        let half = (kmax + 1) * (2 * kmax + 1);
        let zero = C64::new(0.0, 0.0);
        // S(m) = Σ_c w_c·e^{−2πi m·u_c} and T(m) = Σ_c w_c²·e^{−4πi m·u_c} (step 2).
        let s = self.transform(kmax, u, &self.weight, 1.0);
        let t = self.transform(kmax, u, &self.weight_sq, 2.0);
        let n = self.total;
        let scale = 2.0 * std::f64::consts::TAU / n;
        let mut worst = 0.0f64;
        let mut active = Vec::new();
        // Per vector above the target, the x and y parts of c_g·S̄_g, c = η·(4π/n)·g.
        let (mut bx, mut by) = (vec![zero; half], vec![zero; half]);
        for (j, (&(m, i), &target)) in watch.band.iter().zip(&watch.targets).enumerate() {
            let (sg, tg) = (s[i], t[i]);
            let s2 = sg.norm_sqr();
            let power = s2 / n;
            worst = worst.max(power);
            if power <= target {
                continue;
            }
            active.push(j);
            let g = vector(watch.reciprocal, m);
            // Re(S̄²·T).
            let re_s2t = (sg.conj() * sg.conj() * tg).re;
            let norm = scale * scale * g.length_squared() * 0.5 * (s2 * self.total_sq - re_s2t);
            if norm > 0.0 && norm.is_finite() {
                let c = g * (DAMPING * (power - target) / norm * scale);
                bx[i] = sg.conj() * c.x;
                by[i] = sg.conj() * c.y;
            }
        }
        if !active.is_empty() {
            // Each class's move −w_c·Σ_g c_g·Im(S̄_g·e^{−2πi m_g·u_c}), summed per slot.
            let fx = nufft_type2_half(u, &bx, kmax);
            let fy = nufft_type2_half(u, &by, kmax);
            let mut step = vec![DVec2::ZERO; moves.len()];
            for ((((x, y), &weight), &slot), &held) in
                fx.iter().zip(&fy).zip(&self.weight).zip(&self.slot).zip(&self.held)
            {
                if !held {
                    step[slot] -= DVec2::new(x.im, y.im) * weight;
                }
            }
            let alpha = self.step_length(w, u, &s, &step, &active) * self.step_fraction;
            for (m, d) in moves.iter_mut().zip(&step) {
                *m += *d * alpha;
            }
        }
        self.watches[w].active = active;
        worst
    }

    /// The length α ∈ [0, 1] of the summed step `step` (per slot) of watch `w` (classes at
    /// lattice coordinates `u`, transform `s`): each vector's step is Polyak's for it alone,
    /// and the vectors share the slots, so their sum overshoots when many are active (at the
    /// great-grandparents' lattice tens of thousands: the sum moved slots by a third of a
    /// spacing per iteration and the bake never settled). α is the least-squares fit of the
    /// first-order prediction P_g + α·δP_g to the target over the active vectors, with
    /// δP_g = (4π/n)·Im(S̄_g·g·D(g)) and D(g) = Σ_c w_c·d_c·e^{−2πi g·x_c} (two more type-1
    /// transforms), then capped so that no class turns by more than [`MAX_TURN`] radians at
    /// the band's top frequency on average (the prediction is first order).
    fn step_length(&self, w: usize, u: &[DVec2], s: &[C64], step: &[DVec2], active: &[usize]) -> f64 {
        let watch = &self.watches[w];
        let dx: Vec<f64> = self.weight.iter().zip(&self.slot).map(|(w, &c)| w * step[c].x).collect();
        let dy: Vec<f64> = self.weight.iter().zip(&self.slot).map(|(w, &c)| w * step[c].y).collect();
        let ddx = self.transform(watch.kmax, u, &dx, 1.0);
        let ddy = self.transform(watch.kmax, u, &dy, 1.0);
        let n = self.total;
        let scale = 2.0 * std::f64::consts::TAU / n;
        let (mut num, mut den) = (0.0, 0.0);
        for &j in active {
            let (m, i) = watch.band[j];
            let g = vector(watch.reciprocal, m);
            let predicted = scale * (s[i].conj() * (ddx[i] * g.x + ddy[i] * g.y)).im;
            let excess = s[i].norm_sqr() / n - watch.targets[j];
            num -= excess * predicted;
            den += predicted * predicted;
        }
        let fit = if den > 0.0 && num.is_finite() { (num / den).clamp(0.0, 1.0) } else { 0.0 };
        let mean_sq =
            self.weight.iter().zip(&self.slot).map(|(w, &c)| w * step[c].length_squared()).sum::<f64>() / n;
        let turn = std::f64::consts::TAU * watch.k_hi * mean_sq.sqrt();
        if turn > 0.0 { fit.min(MAX_TURN / turn) } else { fit }
    }
}

impl Watch {
    /// The band of `lattice` (reciprocal basis `reciprocal`): every m with k_lo < |g| ≤ k_hi.
    fn new(lattice: &WatchedLattice, reciprocal: [DVec2; 2]) -> Watch {
        let [a1, a2] = lattice.basis;
        // |m_i| = |g·a_i| ≤ |g|·|a_i|.
        let bound = (lattice.k_hi * a1.length().max(a2.length())).ceil() as i32;
        let mut ms = Vec::new();
        for m1 in 0..=bound {
            for m2 in -bound..=bound {
                if m1 == 0 && m2 <= 0 {
                    continue;
                }
                let len = vector(reciprocal, [m1, m2]).length();
                if len > lattice.k_lo && len <= lattice.k_hi {
                    ms.push([m1, m2]);
                }
            }
        }
        let kmax =
            ms.iter().map(|m| m[0].unsigned_abs().max(m[1].unsigned_abs()) as usize).max().unwrap_or(0);
        let band = ms.into_iter().map(|m| (m, half_index(kmax, m[0].into(), m[1].into()))).collect();
        Watch { reciprocal, kmax, k_hi: lattice.k_hi, band, targets: Vec::new(), active: Vec::new() }
    }
}

/// The vector m1·b1 + m2·b2.
fn vector([b1, b2]: [DVec2; 2], [m1, m2]: [i32; 2]) -> DVec2 {
    b1 * f64::from(m1) + b2 * f64::from(m2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lut::KeyDesign;
    use crate::lut::peaks::PeakGuard;
    use crate::lut::window::Window;
    use crate::tiling::shipped::{LibraryKey, library};

    /// Power |S(k)|²/n of `points` at wave vector `k`.
    fn power_at(points: &[DVec2], k: DVec2) -> f64 {
        let (re, im) = points.iter().fold((0.0, 0.0), |(re, im), p| {
            let (s, c) = (std::f64::consts::TAU * k.dot(*p)).sin_cos();
            (re + c, im - s)
        });
        (re * re + im * im) / points.len() as f64
    }

    /// White noise in [0.1, 0.9]² of which every 20th point sits on a site of a hex lattice of
    /// spacing 0.005, and that lattice's basis. Its reciprocal vectors carry Bragg peaks of
    /// power about (n/20)²/n = n/400 = 100 (80 here): far above [`TARGET_POWER`], but 41 in a
    /// detection square of 16 384 points, below [`crate::lut::peaks::DETECT_POWER`].
    fn weak_lattice() -> (Vec<DVec2>, [DVec2; 2]) {
        let n = 40_000;
        let d = 0.005;
        let basis = [DVec2::new(d, 0.0), DVec2::new(0.5 * d, 0.75f64.sqrt() * d)];
        let noise = crate::baseline::white_noise(n, 17);
        let points = noise
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let p = DVec2::splat(0.1) + 0.8 * *p;
                if j % 20 != 0 {
                    return p;
                }
                // The lattice site nearest p (in lattice coordinates, rounded).
                let v = p.y / basis[1].y;
                let u = (p.x - v.round() * basis[1].x) / d;
                basis[0] * u.round() + basis[1] * v.round()
            })
            .collect();
        (points, basis)
    }

    /// `iterations` steps of `guard` on `slots` slots from zero offsets, every move applied:
    /// the number of vectors active at the first step and the offsets at the end.
    fn iterate(guard: &mut LatticeGuard, slots: usize, iterations: usize) -> (usize, Vec<DVec2>) {
        let mut offsets = vec![DVec2::ZERO; slots];
        let mut found = 0;
        for t in 0..iterations {
            let mut moves = vec![DVec2::ZERO; slots];
            guard.suppress(&offsets, &mut moves);
            if t == 0 {
                found = guard.active().len();
            }
            offsets.iter_mut().zip(&moves).for_each(|(o, m)| *o += *m);
        }
        (found, offsets)
    }

    /// The band 0.5–3 √n of `basis` for `points` in [0.1, 0.9]² (area 0.64).
    fn band_of(points: &[DVec2], basis: [DVec2; 2]) -> WatchedLattice {
        let root_n = (points.len() as f64 / 0.64).sqrt();
        WatchedLattice { basis, k_lo: 0.5 * root_n, k_hi: 3.0 * root_n }
    }

    /// A guard of `lattices` over all of `points`, each its own slot, at [`TARGET_POWER`].
    fn guard_of(lattices: &[WatchedLattice], points: &[DVec2]) -> LatticeGuard {
        let mask = vec![true; points.len()];
        LatticeGuard::new(lattices, points, &mask, |i| i, ClassWeights::Points, TARGET_POWER)
    }

    /// The moves of `guard`'s first step on `slots` slots at zero offsets.
    fn first_moves(guard: &mut LatticeGuard, slots: usize) -> Vec<DVec2> {
        let mut moves = vec![DVec2::ZERO; slots];
        guard.suppress(&vec![DVec2::ZERO; slots], &mut moves);
        moves
    }

    /// A watched lattice's peaks are found and brought down although detection misses them;
    /// control: without watching, they stay.
    #[test]
    fn watched_lattice_peaks_too_weak_to_detect_are_suppressed() {
        let (points, basis) = weak_lattice();
        let mask = vec![true; points.len()];
        let lattice = band_of(&points, basis);
        // The first shell of the reciprocal lattice: |g| = 2/(√3·d) ≈ 231 ≈ 0.92·√n.
        let first = DVec2::new(0.0, 2.0 / (3f64.sqrt() * 0.005));
        assert!(power_at(&points, first) > 50.0, "{}", power_at(&points, first));
        let mut detection = PeakGuard::new();
        detection.detect(&points, &mask);
        assert!(detection.peaks().is_empty(), "detection finds {:?}", detection.peaks());
        let run = |watch: bool| {
            let watched: &[WatchedLattice] = if watch { &[lattice] } else { &[] };
            let mut guard = guard_of(watched, &points);
            let (found, offsets) = iterate(&mut guard, points.len(), 30);
            (found, points.iter().zip(&offsets).map(|(p, o)| *p + *o).collect::<Vec<_>>())
        };
        let (found, moved) = run(true);
        // 18 of each ±g pair in the band (shells at 1, √3, 2, √7 and 3 times the first).
        assert_eq!(found, 18);
        assert!(power_at(&moved, first) < 2.0 * TARGET_POWER, "watched: {}", power_at(&moved, first));
        // Every reciprocal vector in the band: (m1, m2) with |m| ≤ 3·√n·|a|·√2.
        let [b1, b2] = lattice.reciprocal().unwrap();
        let mut worst = 0.0f64;
        for m2 in 0..=4i32 {
            for m1 in -4..=4i32 {
                let g = b1 * f64::from(m1) + b2 * f64::from(m2);
                if (m2, m1) > (0, 0) && g.length() > lattice.k_lo && g.length() <= lattice.k_hi {
                    worst = worst.max(power_at(&moved, g));
                }
            }
        }
        assert!(worst < 2.0 * TARGET_POWER, "largest lattice peak after suppression {worst}");
        // Control: unwatched, nothing moves and the peaks stay.
        let (none, unmoved) = run(false);
        assert_eq!(none, 0);
        assert_eq!(unmoved, points);
        assert!(power_at(&unmoved, first) > 50.0);
    }

    /// Per-vector targets: a vector whose target is above its power is left alone, the others
    /// are pushed down to theirs. Control: under one flat target the first shell is active
    /// too.
    #[test]
    fn each_vector_is_pushed_down_to_its_own_target() {
        let (points, basis) = weak_lattice();
        let lattice = band_of(&points, basis);
        let first = 2.0 / (3f64.sqrt() * 0.005);
        let run = |per_vector: bool| {
            let mut guard = guard_of(&[lattice], &points);
            if per_vector {
                guard.set_target(|g| if g.length() < 1.5 * first { 1e4 } else { TARGET_POWER });
            }
            first_moves(&mut guard, points.len());
            guard.active()
        };
        // 18 vectors of each ±g pair in the band, 3 of them in the first shell.
        let active = run(true);
        assert_eq!(active.len(), 15, "{active:?}");
        assert!(active.iter().all(|g| g.length() > 1.5 * first), "{active:?}");
        let flat = run(false);
        assert_eq!(flat.len(), 18);
        assert!(flat.iter().any(|g| g.length() < 1.5 * first));
    }

    /// A step fraction scales every move by itself (the fitted length does not depend on it).
    /// Control: the full step's moves differ.
    #[test]
    fn the_step_fraction_scales_the_moves() {
        let (points, basis) = weak_lattice();
        let lattice = band_of(&points, basis);
        let moves = |fraction: f64| {
            let mut guard = guard_of(&[lattice], &points);
            guard.set_step_fraction(fraction);
            first_moves(&mut guard, points.len())
        };
        let (full, quarter) = (moves(1.0), moves(0.25));
        let largest = full.iter().map(|m| m.length()).fold(0.0, f64::max);
        assert!(largest > 0.0);
        for (f, q) in full.iter().zip(&quarter) {
            assert!((*q - 0.25 * *f).length() <= 1e-12 * largest, "{f} {q}");
        }
        assert!(full.iter().zip(&quarter).any(|(f, q)| (*f - *q).length() > 0.1 * largest));
    }

    /// Held slots count in the sums and never move; the others bring the peaks down without
    /// them. Control: unheld, those slots move.
    #[test]
    fn held_slots_stay_and_the_others_cancel_their_share() {
        let (points, basis) = weak_lattice();
        let lattice = band_of(&points, basis);
        let first = DVec2::new(0.0, 2.0 / (3f64.sqrt() * 0.005));
        let held = |s: usize| s.is_multiple_of(3);
        let run = |hold: bool| {
            let mut guard = guard_of(&[lattice], &points);
            if hold {
                guard.hold(held);
            }
            iterate(&mut guard, points.len(), 30).1
        };
        let offsets = run(true);
        assert!((0..points.len()).filter(|&s| held(s)).all(|s| offsets[s] == DVec2::ZERO));
        let moved: Vec<DVec2> = points.iter().zip(&offsets).map(|(p, o)| *p + *o).collect();
        assert!(power_at(&moved, first) < 2.0 * TARGET_POWER, "held: {}", power_at(&moved, first));
        let free = run(false);
        assert!((0..points.len()).filter(|&s| held(s)).any(|s| free[s] != DVec2::ZERO));
    }

    /// The step computed over classes is the per-point one: points in threes at one place and
    /// slot (every slot one class), against the damped Polyak step summed point by point.
    #[test]
    fn class_sums_give_the_per_point_step() {
        let (base, basis) = weak_lattice();
        let base = &base[..6000];
        let points: Vec<DVec2> = base.iter().flat_map(|p| [*p; 3]).collect();
        let mask = vec![true; points.len()];
        let slot_of = |i: usize| i / 3;
        let root_n = (points.len() as f64 / 0.64).sqrt();
        let lattice = WatchedLattice { basis, k_lo: 0.3 * root_n, k_hi: 3.0 * root_n };
        let mut guard =
            LatticeGuard::new(&[lattice], &points, &mask, slot_of, ClassWeights::Points, TARGET_POWER);
        assert_eq!(guard.class_count(), base.len());
        let moves = first_moves(&mut guard, base.len());
        let active = guard.active();
        assert!(active.len() >= 6, "{active:?}");
        // Reference: per vector, the per-slot gradient summed point by point.
        let n = points.len() as f64;
        let tau = std::f64::consts::TAU;
        let mut reference = vec![DVec2::ZERO; base.len()];
        for g in &active {
            let (re, im) = points.iter().fold((0.0, 0.0), |(re, im), p| {
                let (s, c) = (tau * g.dot(*p)).sin_cos();
                (re + c, im - s)
            });
            let power = (re * re + im * im) / n;
            let mut gradient = vec![DVec2::ZERO; base.len()];
            for (i, p) in points.iter().enumerate() {
                let (s, c) = (tau * g.dot(*p)).sin_cos();
                gradient[slot_of(i)] += *g * (2.0 * tau / n * (-re * s - im * c));
            }
            let norm: f64 = gradient.iter().map(|v| v.length_squared()).sum();
            let eta = DAMPING * (power - TARGET_POWER) / norm;
            for (r, v) in reference.iter_mut().zip(&gradient) {
                *r -= *v * eta;
            }
        }
        // The guard takes a length α ∈ (0, 1] of the summed step (`step_length`).
        let dot = |a: &[DVec2], b: &[DVec2]| a.iter().zip(b).map(|(x, y)| x.dot(*y)).sum::<f64>();
        let alpha = dot(&moves, &reference) / dot(&reference, &reference);
        assert!(alpha > 0.0 && alpha <= 1.0 + 1e-9, "step length {alpha}");
        let reference: Vec<DVec2> = reference.iter().map(|r| *r * alpha).collect();
        let scale = reference.iter().map(|v| v.length()).fold(0.0, f64::max);
        let error = moves.iter().zip(&reference).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(scale > 0.0 && error < 1e-6 * scale, "step error {error} of {scale}");
        // Control: the same points as free points (one class each) give a different step.
        let free_moves = first_moves(&mut guard_of(&[lattice], &points), points.len());
        let summed: Vec<DVec2> = free_moves.chunks(3).map(|c| c.iter().sum()).collect();
        let error = summed.iter().zip(&reference).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(error > 0.1 * scale, "free points' step {error} of {scale}");
    }

    /// The classes of every child rank, filtered to the ranks below a column and renumbered
    /// by its slots, are that column's own classes in the same order (what a bake does with
    /// its class window); control: a lattice one level up gives other classes.
    #[test]
    fn all_rank_classes_filtered_to_a_column_are_the_columns_classes() {
        let lib = library(LibraryKey::default()).unwrap();
        let window = Window::build(lib, KeyDesign::Position, 2_000, DVec2::splat(0.5), 3, 2.0).unwrap();
        let lambda = window.lambda();
        let basis = window.hex_lattice(3).unwrap();
        let all = |column: usize| {
            let count = window.len() * column;
            let centroids: Vec<DVec2> = (0..count).map(|i| window.child(i / column, i % column)).collect();
            let mask: Vec<bool> = (0..count).map(|i| window.is_inner(i / column)).collect();
            (centroids, mask)
        };
        let (centroids, mask) = all(lambda);
        let table = classify(&[basis], &centroids, &mask, |i| window.row(i / lambda) * lambda + i % lambda);
        for column in [1, 5, 36] {
            let filtered: Vec<Class> = table
                .iter()
                .filter(|c| c.key % lambda < column)
                .map(|c| Class { key: (c.key / lambda) * column + c.key % lambda, ..*c })
                .collect();
            let (centroids, mask) = all(column);
            let slot_of = |i: usize| window.row(i / column) * column + i % column;
            assert_eq!(filtered, classify(&[basis], &centroids, &mask, slot_of), "column {column}");
            let coarser = classify(&[window.hex_lattice(4).unwrap()], &centroids, &mask, slot_of);
            assert_ne!(filtered, coarser, "column {column}: control");
        }
    }

    /// With the position key every slot of a bake window is one class modulo the parents', the
    /// grandparents' and the great-grandparents' hex lattices; control: modulo the lattice one
    /// level further up it is not.
    #[test]
    fn position_key_slots_are_classes_of_three_generations_of_lattices() {
        let lib = library(LibraryKey::default()).unwrap();
        let window = Window::build(lib, KeyDesign::Position, 40_000, DVec2::splat(0.5), 3, 2.0).unwrap();
        let column = 1;
        let mut points = Vec::new();
        let mut mask = Vec::new();
        for p in 0..window.len() {
            for i in 0..column {
                points.push(window.child(p, i));
                mask.push(window.is_inner(p));
            }
        }
        let slot_of = |i: usize| window.row(i / column) * column + i % column;
        let mut slots: Vec<usize> = (0..points.len()).filter(|&i| mask[i]).map(slot_of).collect();
        slots.sort_unstable();
        slots.dedup();
        let watched = |generations: u32| WatchedLattice {
            basis: window.hex_lattice(generations).unwrap(),
            k_lo: 0.0,
            k_hi: 1.0,
        };
        let classes = |lattices: &[WatchedLattice]| {
            LatticeGuard::new(lattices, &points, &mask, slot_of, ClassWeights::Points, TARGET_POWER)
                .class_count()
        };
        assert!(slots.len() > 1000, "{} slots", slots.len());
        assert_eq!(classes(&[watched(1), watched(2), watched(3)]), slots.len());
        let four = classes(&[watched(4)]);
        assert!(four > slots.len() * 3 / 2, "{four} vs {}", slots.len());
    }

    /// Study (`--ignored --nocapture`): how far the slots' own freedom can take the coherent
    /// powers of the lattice `G` generations above the children (default 3) down, whatever
    /// the local spectrum. Column `COLUMN` (16) of the table `LOAD` (shipped `blue`) in a
    /// bake window of `PARENTS` (20 000) parents; the band's powers at the table, then after
    /// `ITER` (60) iterations of the guard alone at target `TARGET` (0.05), every move
    /// applied. Powers are per window point (n); N/n times them at N points.
    #[test]
    #[ignore]
    fn coherent_floor_study() {
        use crate::lut::file::read_lut;
        let var = |name: &str, default: f64| {
            std::env::var(name).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
        };
        let lib = library(LibraryKey::default()).unwrap();
        let loaded;
        let lut = match std::env::var("LOAD") {
            Ok(path) => {
                loaded = read_lut(std::path::Path::new(&path), lib).unwrap();
                &loaded
            }
            Err(_) => crate::lut::shipped::load("blue", lib).unwrap(),
        };
        let column = var("COLUMN", 16.0) as usize;
        let parents = var("PARENTS", 20_000.0) as usize;
        let generations = var("G", 3.0) as u32;
        let target = var("TARGET", 0.05);
        let iterations = var("ITER", 60.0) as usize;
        let window = Window::build(lib, KeyDesign::Position, parents, DVec2::splat(0.5), 1, 4.5).unwrap();
        let slot_of = |i: usize| window.row(i / column) * column + i % column;
        let rows = KeyDesign::Position.row_frequencies(lib);
        let shares: Vec<f64> = (0..rows.len() * column).map(|s| rows[s / column]).collect();
        let mut offsets: Vec<DVec2> =
            (0..shares.len()).map(|s| lut.row_offset(s / column, column, s % column)).collect();
        let mask: Vec<bool> = (0..window.len() * column).map(|i| window.is_inner(i / column)).collect();
        let centroids: Vec<DVec2> =
            (0..window.len() * column).map(|i| window.child(i / column, i % column)).collect();
        let mut seen = vec![false; rows.len()];
        (0..window.len()).filter(|&p| window.is_inner(p)).for_each(|p| seen[window.row(p)] = true);
        let covered: f64 = rows.iter().zip(&seen).filter(|(_, s)| **s).map(|(f, _)| f).sum();
        let spacing = window.spacing(column);
        let lattice = WatchedLattice {
            basis: window.hex_lattice(generations).unwrap(),
            k_lo: 0.5 / spacing,
            k_hi: 3.0 / spacing,
        };
        // Powers per point of a window of 20 000 parents' worth of points, as in a bake.
        let n = (20_000 * column) as f64;
        let weights = ClassWeights::Shares { shares: &shares, points: n };
        let mut guard = LatticeGuard::new(&[lattice], &centroids, &mask, slot_of, weights, target);
        println!(
            "column {column}, {parents} parents ({} inner), powers per {n} points, rows seen {} of {} (share {covered:.3}), {} classes, incoherent power {:.3}",
            window.inner_count(),
            seen.iter().filter(|s| **s).count(),
            rows.iter().filter(|f| **f > 0.0).count(),
            guard.class_count(),
            guard.incoherent_power()
        );
        let report = |label: &str, offsets: &[DVec2], guard: &LatticeGuard| {
            let powers = guard.band_powers(offsets);
            let bands = [(0.5, 0.9), (0.9, 1.2), (1.2, 1.6), (1.6, 2.2), (2.2, 3.0)];
            let mut line = format!("{label}: {} vectors", powers.len());
            for (lo, hi) in bands {
                let mut ps: Vec<f64> = powers
                    .iter()
                    .filter(|(g, _)| (lo..hi).contains(&(g.length() * spacing)))
                    .map(|(_, p)| *p)
                    .collect();
                ps.sort_by(f64::total_cmp);
                let mean = ps.iter().sum::<f64>() / ps.len().max(1) as f64;
                let q = |f: f64| ps.get(((ps.len() as f64 - 1.0) * f) as usize).copied().unwrap_or(0.0);
                line += &format!(" | {lo}-{hi}: mean {mean:.3} p90 {:.3} max {:.2}", q(0.9), q(1.0));
            }
            println!("{line}");
        };
        report("table", &offsets, &guard);
        for t in 1..=iterations {
            let mut moves = vec![DVec2::ZERO; offsets.len()];
            guard.suppress(&offsets, &mut moves);
            let reach = super::super::bake::MAX_MOVE_STEPS * super::super::table::quantum(lib, column);
            offsets
                .iter_mut()
                .zip(&moves)
                .for_each(|(o, m)| *o = (*o + *m).clamp(DVec2::splat(-reach), DVec2::splat(reach)));
            if t % 10 == 0 || t == iterations {
                report(&format!("guard alone, iteration {t}"), &offsets, &guard);
            }
        }
        let table = lut.offsets();
        let per_row = super::super::table::entries_per_row(lut.lambda());
        let index = |s: usize| (s / column) * per_row + super::super::table::entry(column, s % column);
        let (moved, counted) =
            shares.iter().enumerate().filter(|(_, f)| **f > 0.0).fold((0.0, 0.0), |(m, c), (s, f)| {
                (m + f * (offsets[s] - table[index(s)]).length_squared(), c + f)
            });
        println!("rms move (share-weighted) {:.4} spacings", (moved / counted).sqrt() / spacing);
        if let Ok(out) = std::env::var("OUT") {
            let mut all = table.clone();
            (0..offsets.len()).for_each(|s| all[index(s)] = offsets[s]);
            let guarded =
                crate::lut::OffsetLut::from_offsets(lib, KeyDesign::Position, &all, lut.meta().clone())
                    .unwrap();
            crate::lut::file::write_lut(std::path::Path::new(&out), lib, &guarded).unwrap();
            println!("wrote {out}");
        }
    }
}

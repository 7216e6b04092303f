//! Keeping a bake's points off the tiling's own hex lattices.
//!
//! Every parent of a bake window sits on the hexagonal lattice of its level, every grandparent
//! on the one of the level above, and a table entry moves all the points of its slot (row,
//! rank) together. At 10⁶ uniform points the largest 2D peaks of the samples lie exactly on the
//! reciprocal lattices of the parents' and the grandparents' hexes (integer coordinates, see
//! `tiling::variant_study::peaks_on_hex_lattices`), at powers (amplitude 0.05–0.07) far below
//! what [`super::peaks::PeakGuard`]'s detection square can tell from noise. Their places are
//! known in advance, so [`LatticeGuard`] watches them: at every full check it measures every
//! reciprocal vector g of each watched lattice in a band of |g|, and each iteration it pushes
//! down those above [`TARGET_POWER`] with the same damped first-order (Polyak) step as the
//! peak guard.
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
//! lattice coordinates u = (b1·x, b2·x) the phase of g = m1·b1 + m2·b2 is m·u, so every
//! class's phases for all g come from two complex powers, z1^m1·z2^m2 (one complex product per
//! class and vector instead of a `sin_cos` per point), and a full check is one weighted
//! periodogram of the classes' lattice coordinates.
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
//! Units: torus units for points and moves, cycles per torus unit for wave vectors; powers as
//! in [`super::peaks`]. Sums run in fixed blocks of classes, reduced in order: the result is
//! bit-identical for any thread count.

use std::collections::HashMap;

use rayon::prelude::*;

use super::peaks::{DAMPING, TARGET_POWER};
use crate::DVec2;
use crate::optimize::torus_grid::{wrap_point, wrap_unit};
use crate::spectrum::weighted_periodogram;

/// Classes per block of the sums (fixed, so the sums are the same for any thread count).
const BLOCK: usize = 256;

/// Interleaved partial sums per block (independent accumulators the compiler can keep in
/// vector registers).
const LANES: usize = 4;

/// Resolution of the lattice coordinates (mod 1) that decide whether two points are congruent:
/// 2⁻³⁰ ≈ 10⁻⁹, far above the rounding of the coordinates (≈ 10⁻¹³) and far below any real
/// difference of two children's places (≈ 10⁻³ of a lattice cell and more).
const CONGRUENCE_STEPS: f64 = (1u64 << 30) as f64;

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

/// One watched lattice with its reciprocal basis and the vectors currently pushed down.
#[derive(Clone, Debug)]
struct Watch {
    lattice: WatchedLattice,
    /// Reciprocal basis b1, b2 (cycles per torus unit).
    reciprocal: [DVec2; 2],
    /// Integer coordinates (m1, m2) of the vectors above the target at the last full check and
    /// not brought down to it since: one of each ±m pair, m1 ≥ 0.
    active: Vec<[i32; 2]>,
}

/// The watched lattices of one column's bake, with the classes of its counted points.
#[derive(Clone, Debug)]
pub struct LatticeGuard {
    watches: Vec<Watch>,
    /// Per class: the index of one of its points (its representative).
    representative: Vec<usize>,
    /// Per class: the slot (table entry) its points move with.
    slot: Vec<usize>,
    /// Per class: its weight, its number of counted points unless `slot_weights` said otherwise.
    weight: Vec<f64>,
    /// Σ weight: the number of counted points, n (0 if no weight is positive).
    total: f64,
    /// Σ weight².
    total_sq: f64,
}

impl LatticeGuard {
    /// A guard of `lattices` (degenerate ones, or with an empty band, are ignored) for the
    /// counted (`mask`) `points`, point i moving with table entry `slot_of(i)`. The classes
    /// are taken from these positions: the guard assumes every later position set moves each
    /// slot's points by one common offset, as a table does.
    ///
    /// `slot_weights`: None weighs every point by 1 (the spectrum of these points). Some(w)
    /// gives slot s the total weight `w[s]` instead, shared by its classes in proportion to
    /// their points, all scaled to sum to the number of counted points: the spectrum of a
    /// region in which the slots occur in proportion to w (a bake passes the rows' shares of
    /// the whole tiling, [`super::KeyDesign::row_frequencies`], so that the peaks pushed down
    /// are those of any large region, not of the window's own row counts, which a few
    /// hundred reciprocal vectors can be fitted to).
    pub fn new(
        lattices: &[WatchedLattice],
        points: &[DVec2],
        mask: &[bool],
        slot_of: impl Fn(usize) -> usize,
        slot_weights: Option<&[f64]>,
    ) -> LatticeGuard {
        let watches: Vec<Watch> = lattices
            .iter()
            .filter(|l| l.k_hi > l.k_lo.max(0.0) && l.k_hi.is_finite())
            .filter_map(|l| {
                l.reciprocal().map(|reciprocal| Watch { lattice: *l, reciprocal, active: Vec::new() })
            })
            .collect();
        let congruence =
            |t: f64| (wrap_unit(t) * CONGRUENCE_STEPS).round().rem_euclid(CONGRUENCE_STEPS) as u64;
        let mut index: HashMap<(usize, Vec<u64>), usize> = HashMap::new();
        let mut guard = LatticeGuard {
            watches,
            representative: Vec::new(),
            slot: Vec::new(),
            weight: Vec::new(),
            total: 0.0,
            total_sq: 0.0,
        };
        for (i, p) in points.iter().enumerate().filter(|&(i, _)| mask[i]) {
            let key: Vec<u64> =
                guard.watches.iter().flat_map(|w| w.reciprocal.map(|b| congruence(b.dot(*p)))).collect();
            let slot = slot_of(i);
            let class = *index.entry((slot, key)).or_insert_with(|| {
                guard.representative.push(i);
                guard.slot.push(slot);
                guard.weight.push(0.0);
                guard.weight.len() - 1
            });
            guard.weight[class] += 1.0;
        }
        let counted: f64 = guard.weight.iter().sum();
        if let Some(slot_weights) = slot_weights {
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
        guard.total = guard.weight.iter().sum();
        guard.total_sq = guard.weight.iter().map(|w| w * w).sum();
        guard
    }

    /// Number of classes (points congruent modulo every watched lattice, in one slot).
    pub fn class_count(&self) -> usize {
        self.weight.len()
    }

    /// The vectors pushed down at present: found above [`TARGET_POWER`] at the last full
    /// check and not brought down to it since (cycles per torus unit, one of each ±g pair).
    pub fn active(&self) -> Vec<DVec2> {
        self.watches.iter().flat_map(|w| w.active.iter().map(|m| vector(w.reciprocal, *m))).collect()
    }

    /// Adds to `moves[slot]` (torus units) the damped first-order step that brings every
    /// active vector whose power over the counted points exceeds [`TARGET_POWER`] down to it;
    /// those at or below it leave the active set. With `full`, every vector of every watched
    /// band is measured first and the active sets renewed. `points` are the positions of
    /// [`LatticeGuard::new`]'s points now. Returns the largest power measured before the step.
    pub fn suppress(&mut self, points: &[DVec2], moves: &mut [DVec2], full: bool) -> f64 {
        if self.total == 0.0 {
            return 0.0;
        }
        let mut worst = 0.0f64;
        for w in 0..self.watches.len() {
            let [b1, b2] = self.watches[w].reciprocal;
            let u: Vec<DVec2> = self
                .representative
                .par_iter()
                .map(|&i| wrap_point(DVec2::new(b1.dot(points[i]), b2.dot(points[i]))))
                .collect();
            if full {
                self.renew(w, &u);
            }
            worst = worst.max(self.push_down(w, &u, moves));
        }
        worst
    }

    /// Renews watch `w`'s active set from the weighted periodogram of the classes' lattice
    /// coordinates `u` (the power at g = m1·b1 + m2·b2 is the periodogram of u at m).
    fn renew(&mut self, w: usize, u: &[DVec2]) {
        let watch = &self.watches[w];
        let [a1, a2] = watch.lattice.basis;
        // |m|² = (g·a1)² + (g·a2)² ≤ (|a1|² + |a2|²)·|g|².
        let kmax = (watch.lattice.k_hi * (a1.length_squared() + a2.length_squared()).sqrt()).ceil() as usize;
        let power = weighted_periodogram(u, &self.weight, kmax);
        let (k_lo, k_hi, reciprocal) = (watch.lattice.k_lo, watch.lattice.k_hi, watch.reciprocal);
        let active: Vec<[i32; 2]> = power
            .iter()
            .filter(|&(m1, m2, p)| p > TARGET_POWER && (m1 > 0 || (m1 == 0 && m2 > 0)))
            .map(|(m1, m2, _)| [m1 as i32, m2 as i32])
            .filter(|m| {
                let len = vector(reciprocal, *m).length();
                len > k_lo && len <= k_hi
            })
            .collect();
        self.watches[w].active = active;
    }

    /// Measures watch `w`'s active vectors, drops those at or below the target and adds the
    /// steps of the others to `moves`. `u`: the classes' lattice coordinates. Returns the
    /// largest power measured.
    fn push_down(&mut self, w: usize, u: &[DVec2], moves: &mut [DVec2]) -> f64 {
        let watch = &self.watches[w];
        if watch.active.is_empty() {
            return 0.0;
        }
        let powers = Powers::new(&watch.active);
        let weight = &self.weight;
        // Pass 1: S(g) and T(g) per block of classes, summed in block order.
        let partial: Vec<Vec<[f64; 4]>> =
            u.par_chunks(BLOCK).zip(weight.par_chunks(BLOCK)).map(|(u, w)| powers.sums(u, w)).collect();
        let mut sums = vec![[0.0; 4]; watch.active.len()];
        for block in &partial {
            for (s, b) in sums.iter_mut().zip(block) {
                for (x, y) in s.iter_mut().zip(b) {
                    *x += y;
                }
            }
        }
        let n = self.total;
        let tau = std::f64::consts::TAU;
        let mut worst = 0.0f64;
        let mut kept = Vec::new();
        // The kept vectors with a finite step, and per one: c = η·(4π/n)·g, and S.
        let mut stepped = Vec::new();
        let mut steps: Vec<(DVec2, [f64; 2])> = Vec::new();
        for (&m, s) in watch.active.iter().zip(&sums) {
            let [s_re, s_im, t_re, t_im] = *s;
            let s2 = s_re * s_re + s_im * s_im;
            let power = s2 / n;
            worst = worst.max(power);
            if power <= TARGET_POWER {
                continue;
            }
            kept.push(m);
            let g = vector(watch.reciprocal, m);
            // Re(S̄²·T) with S̄² = (s_re² − s_im²) − 2i·s_re·s_im.
            let re_s2t = (s_re * s_re - s_im * s_im) * t_re + 2.0 * s_re * s_im * t_im;
            let scale = 2.0 * tau / n;
            let norm = scale * scale * g.length_squared() * 0.5 * (s2 * self.total_sq - re_s2t);
            if norm > 0.0 && norm.is_finite() {
                let eta = DAMPING * (power - TARGET_POWER) / norm;
                stepped.push(m);
                steps.push((g * (eta * scale), [s_re, s_im]));
            }
        }
        if !steps.is_empty() {
            // Pass 2: each class's move −Σ_g c_g·Im(S̄_g·e_c(g)), times its weight.
            let step_powers = Powers::new(&stepped);
            let gradient: Vec<DVec2> = u
                .par_chunks(BLOCK)
                .zip(weight.par_chunks(BLOCK))
                .flat_map_iter(|(u, w)| step_powers.gradient(u, w, &steps))
                .collect();
            for (g, &slot) in gradient.iter().zip(&self.slot) {
                moves[slot] -= *g;
            }
        }
        self.watches[w].active = kept;
        worst
    }
}

/// The vector m1·b1 + m2·b2.
fn vector([b1, b2]: [DVec2; 2], [m1, m2]: [i32; 2]) -> DVec2 {
    b1 * f64::from(m1) + b2 * f64::from(m2)
}

/// The set of integer vectors m whose phase factors e^{−2πi m·u} = z1^m1·z2^m2 are evaluated
/// for a block of classes from tables of powers of z1 and z2.
struct Powers<'a> {
    vectors: &'a [[i32; 2]],
    /// Largest m1 (≥ 0 by the canonical half plane) and largest |m2|.
    m1_max: usize,
    m2_max: usize,
}

impl<'a> Powers<'a> {
    fn new(vectors: &'a [[i32; 2]]) -> Powers<'a> {
        let m1_max = vectors.iter().map(|m| m[0].unsigned_abs() as usize).max().unwrap_or(0);
        let m2_max = vectors.iter().map(|m| m[1].unsigned_abs() as usize).max().unwrap_or(0);
        Powers { vectors, m1_max, m2_max }
    }

    /// Tables for one block (u: lattice coordinates): per power p of z1 (p ∈ [0, m1_max]) and
    /// of z2 (p ∈ [−m2_max, m2_max]) the values for every class of the block, as (re, im)
    /// rows of the block's length. z^p by repeated products (|z| = 1 to within a few ulp per
    /// factor: a few hundred factors at most).
    fn tables(&self, u: &[DVec2]) -> (Vec<f64>, Vec<f64>) {
        let len = u.len();
        let tau = std::f64::consts::TAU;
        let mut z1 = vec![0.0; 2 * len * (self.m1_max + 1)];
        let mut z2 = vec![0.0; 2 * len * (2 * self.m2_max + 1)];
        for (c, p) in u.iter().enumerate() {
            let (s1, c1) = (tau * p.x).sin_cos();
            let (s2, c2) = (tau * p.y).sin_cos();
            // e^{−iθ} = cos θ − i sin θ.
            let fill = |table: &mut [f64], row0: usize, count: usize, step: (f64, f64), dir: isize| {
                let (mut re, mut im) = (1.0, 0.0);
                for k in 0..=count {
                    let row = (row0 as isize + dir * k as isize) as usize;
                    table[2 * row * len + c] = re;
                    table[(2 * row + 1) * len + c] = im;
                    (re, im) = (re * step.0 - im * step.1, re * step.1 + im * step.0);
                }
            };
            fill(&mut z1, 0, self.m1_max, (c1, -s1), 1);
            fill(&mut z2, self.m2_max, self.m2_max, (c2, -s2), 1);
            fill(&mut z2, self.m2_max, self.m2_max, (c2, s2), -1);
        }
        (z1, z2)
    }

    /// Rows (re, im) of z1^m1 and z2^m2 for vector m in `tables`' layout.
    fn rows<'t>(&self, (z1, z2): &'t (Vec<f64>, Vec<f64>), len: usize, [m1, m2]: [i32; 2]) -> [&'t [f64]; 4] {
        let r1 = m1 as usize;
        let r2 = (m2 + self.m2_max as i32) as usize;
        [
            &z1[2 * r1 * len..(2 * r1 + 1) * len],
            &z1[(2 * r1 + 1) * len..(2 * r1 + 2) * len],
            &z2[2 * r2 * len..(2 * r2 + 1) * len],
            &z2[(2 * r2 + 1) * len..(2 * r2 + 2) * len],
        ]
    }

    /// Per vector: (Re S, Im S, Re T, Im T) over one block, S = Σ w·e, T = Σ w²·e² (summed in
    /// [`LANES`] interleaved partial sums, reduced in order).
    fn sums(&self, u: &[DVec2], w: &[f64]) -> Vec<[f64; 4]> {
        let tables = self.tables(u);
        let len = u.len();
        self.vectors
            .iter()
            .map(|&m| {
                let [ar, ai, br, bi] = self.rows(&tables, len, m);
                let (ar, ai, br, bi, w) = (&ar[..len], &ai[..len], &br[..len], &bi[..len], &w[..len]);
                let mut acc = [[0.0; LANES]; 4];
                let term = |acc: &mut [[f64; LANES]; 4],
                            l: usize,
                            (ar, ai, br, bi, w): (f64, f64, f64, f64, f64)| {
                    let (wr, wi) = (w * (ar * br - ai * bi), w * (ar * bi + ai * br));
                    acc[0][l] += wr;
                    acc[1][l] += wi;
                    // w²·e² = (w·e)².
                    acc[2][l] += wr * wr - wi * wi;
                    acc[3][l] += 2.0 * wr * wi;
                };
                let full = len - len % LANES;
                for c in (0..full).step_by(LANES) {
                    for l in 0..LANES {
                        let j = c + l;
                        term(&mut acc, l, (ar[j], ai[j], br[j], bi[j], w[j]));
                    }
                }
                for j in full..len {
                    term(&mut acc, 0, (ar[j], ai[j], br[j], bi[j], w[j]));
                }
                acc.map(|lanes| lanes.iter().sum())
            })
            .collect()
    }

    /// Per class of one block: w·Σ_g c_g·Im(S̄_g·e(g)) for `steps` (c_g, S_g), one per vector.
    fn gradient(&self, u: &[DVec2], w: &[f64], steps: &[(DVec2, [f64; 2])]) -> Vec<DVec2> {
        let tables = self.tables(u);
        let len = u.len();
        let (mut gx, mut gy) = (vec![0.0; len], vec![0.0; len]);
        for (&m, &(coef, [s_re, s_im])) in self.vectors.iter().zip(steps) {
            let [ar, ai, br, bi] = self.rows(&tables, len, m);
            for (((((gx, gy), ar), ai), br), bi) in
                gx.iter_mut().zip(gy.iter_mut()).zip(ar).zip(ai).zip(br).zip(bi)
            {
                let (er, ei) = (ar * br - ai * bi, ar * bi + ai * br);
                // Im(S̄·e) = S_re·e_im − S_im·e_re.
                let im = s_re * ei - s_im * er;
                *gx += coef.x * im;
                *gy += coef.y * im;
            }
        }
        (0..len).map(|c| DVec2::new(gx[c], gy[c]) * w[c]).collect()
    }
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

    /// A watched lattice's peaks are found and brought down although detection misses them;
    /// control: without watching, they stay.
    #[test]
    fn watched_lattice_peaks_too_weak_to_detect_are_suppressed() {
        let (points, basis) = weak_lattice();
        let mask = vec![true; points.len()];
        let root_n = (points.len() as f64 / 0.64).sqrt();
        let lattice = WatchedLattice { basis, k_lo: 0.5 * root_n, k_hi: 3.0 * root_n };
        // The first shell of the reciprocal lattice: |g| = 2/(√3·d) ≈ 231 ≈ 0.92·√n.
        let first = DVec2::new(0.0, 2.0 / (3f64.sqrt() * 0.005));
        assert!(power_at(&points, first) > 50.0, "{}", power_at(&points, first));
        let mut detection = PeakGuard::new();
        detection.detect(&points, &mask);
        assert!(detection.peaks().is_empty(), "detection finds {:?}", detection.peaks());
        let run = |watch: bool| {
            let watched: &[WatchedLattice] = if watch { &[lattice] } else { &[] };
            let mut guard = LatticeGuard::new(watched, &points, &mask, |i| i, None);
            let mut p = points.clone();
            let mut found = 0;
            for t in 0..30 {
                let mut moves = vec![DVec2::ZERO; p.len()];
                guard.suppress(&p, &mut moves, t % 10 == 0);
                if t == 0 {
                    found = guard.active().len();
                }
                for (q, m) in p.iter_mut().zip(&moves) {
                    *q += *m;
                }
            }
            (found, p)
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
        let mut guard = LatticeGuard::new(&[lattice], &points, &mask, slot_of, None);
        assert_eq!(guard.class_count(), base.len());
        let mut moves = vec![DVec2::ZERO; base.len()];
        guard.suppress(&points, &mut moves, true);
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
        let scale = reference.iter().map(|v| v.length()).fold(0.0, f64::max);
        let error = moves.iter().zip(&reference).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(scale > 0.0 && error < 1e-8 * scale, "step error {error} of {scale}");
        // Control: the same points as free points (one class each) give a different step.
        let mut free = LatticeGuard::new(&[lattice], &points, &mask, |i| i, None);
        let mut free_moves = vec![DVec2::ZERO; points.len()];
        free.suppress(&points, &mut free_moves, true);
        let summed: Vec<DVec2> = free_moves.chunks(3).map(|c| c.iter().sum()).collect();
        let error = summed.iter().zip(&reference).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(error > 0.1 * scale, "free points' step {error} of {scale}");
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
            LatticeGuard::new(lattices, &points, &mask, slot_of, None).class_count()
        };
        assert!(slots.len() > 1000, "{} slots", slots.len());
        assert_eq!(classes(&[watched(1), watched(2), watched(3)]), slots.len());
        let four = classes(&[watched(4)]);
        assert!(four > slots.len() * 3 / 2, "{four} vs {}", slots.len());
    }
}

//! Baking before/after path sets ([`super::paths`]) over a table's whole columns.
//!
//! For each interval (c − 1, c), c = 2 … `after_to`, a window of [`BakeParams::parents_for`]`(c)`
//! parents is sampled at the rank ranges c − 1 + k/(K + 1), k = 1 … K (K = `fractions`), as
//! the sampler's uniform case emits them under [`crate::sampling::Transition::Paths`]: a parent
//! of dither u has its c − 1 children on the path from column c − 1 to B (weight t/u on B) for
//! t < u, and its c children on the path from A to column c (weight 1 − (t − u)/(1 − u) on A)
//! for t > u. Every iteration computes the objective's descent direction at every point of
//! every configuration and moves each entry of B and A by the Gauss–Newton step of its
//! instances, Σ w·F / max(Σ w², ¼) (w the entry's weight in the point, F the point's move):
//! tied descent on the summed energy, as [`super::bake`] for columns. The columns are read,
//! never moved, so whole rank ranges keep their quality. B starts at column c − 1 and A at
//! column c (per-parent passages of width 0), and an entry the window never shows stays
//! there. Deterministic for any thread count.

use std::sync::atomic::{AtomicBool, Ordering};

use super::bake::{
    BakeError, BakeParams, Forces, MAX_MOVE_STEPS, Objective, Progress, check_params, torus_frame,
};
use super::paths::Paths;
use super::table::{OffsetLut, column1_starts, quantum};
use super::window::Window;
use crate::DVec2;
use crate::optimize::TorusGrid;
use crate::sampling::{dither, lerp};
use crate::tiling::RuleLibrary;

/// Which path sets a bake makes (see [`super::paths`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PathBounds {
    /// Before sets for upper columns 2 … `before_to` (0: none).
    pub before_to: usize,
    /// After sets for upper columns 2 … `after_to`.
    pub after_to: usize,
    /// Fractional rank ranges per interval, K ≥ 1: t = k/(K + 1).
    pub fractions: usize,
}

impl PathBounds {
    /// The most fractional ranges per interval.
    pub const MAX_FRACTIONS: usize = 15;

    /// One line for the table's metadata.
    pub fn describe(&self) -> String {
        format!("paths={}:{} path_fractions={}", self.before_to, self.after_to, self.fractions)
    }
}

/// Bakes the path sets `bounds` over `base`'s columns (module docs) ([`OffsetLut::with_paths`]
/// attaches them). `cancel` is polled every iteration; `progress` (its `column` the interval's upper
/// column) after each.
pub fn bake_paths(
    library: &RuleLibrary,
    base: &OffsetLut,
    objective: &Objective,
    params: &BakeParams,
    bounds: PathBounds,
    cancel: &AtomicBool,
    mut progress: impl FnMut(&Progress),
) -> Result<Paths, BakeError> {
    check_params(params, objective)?;
    let lambda = library.subdivision().lambda() as usize;
    Paths::check_bounds(bounds.before_to, bounds.after_to, lambda)?;
    if !(1..=PathBounds::MAX_FRACTIONS).contains(&bounds.fractions) {
        return Err(BakeError::Parameter {
            name: "path_fractions",
            value: bounds.fractions as f64,
            expected: "1 to 15",
        });
    }
    let forces = Forces::new(objective)?;
    let anchors = column1_starts(library, base.design());
    let rows = base.rows();
    // Work: points per iteration summed over the intervals (about c − ½ per parent).
    let work = |c: usize| (bounds.fractions * params.parents_for(c) * (2 * c - 1) / 2) as u64;
    let total: u64 = (2..=bounds.after_to).map(|c| work(c) * params.iterations as u64).sum();
    let mut done = 0;
    let mut before = vec![Vec::new(); bounds.after_to + 1];
    let mut after = vec![Vec::new(); bounds.after_to + 1];
    for c in 2..=bounds.after_to {
        let column =
            |k: usize| -> Vec<DVec2> { (0..rows * k).map(|s| base.row_offset(s / k, k, s % k)).collect() };
        let (lower, upper) = (column(c - 1), column(c));
        let mut sets = Sets { before: (c <= bounds.before_to).then(|| lower.clone()), after: upper.clone() };
        let window = Window::build(
            library,
            base.design(),
            params.parents_for(c),
            DVec2::splat(0.5),
            params.seed,
            params.margin,
        )?;
        if window.inner_count() == 0 {
            return Err(BakeError::EmptyWindow { parents: window.len() });
        }
        let ranges = Ranges {
            before: MAX_MOVE_STEPS * quantum(library, c - 1),
            after: MAX_MOVE_STEPS * quantum(library, c),
            anchors: &anchors,
        };
        optimize_interval(
            &window,
            c,
            (&lower, &upper),
            &forces,
            params,
            bounds.fractions,
            ranges,
            &mut sets,
            cancel,
            || {
                done += work(c);
                progress(&Progress { column: c, done: done.min(total), total });
            },
        )?;
        before[c] = sets.before.unwrap_or_default();
        after[c] = sets.after;
    }
    Ok(Paths::from_offsets(library, (bounds.before_to, bounds.after_to), &anchors, &before, &after)?)
}

/// One interval's sets being optimized: B (rows × (c − 1)) if baked, A (rows × c).
struct Sets {
    before: Option<Vec<DVec2>>,
    after: Vec<DVec2>,
}

/// The stored ranges per axis: B's around column c − 1's start (`anchors` for c − 1 = 1),
/// A's around the child's centroid; child-level lattice units.
#[derive(Clone, Copy)]
struct Ranges<'a> {
    before: f64,
    after: f64,
    anchors: &'a [DVec2],
}

/// Tied descent of one interval's sets (module docs); `columns`: columns c − 1 and c (rows ×
/// (c − 1) and rows × c), read only.
#[allow(clippy::too_many_arguments)]
fn optimize_interval(
    window: &Window,
    c: usize,
    (lower, upper): (&[DVec2], &[DVec2]),
    forces_of: &Forces,
    params: &BakeParams,
    fractions: usize,
    ranges: Ranges,
    sets: &mut Sets,
    cancel: &AtomicBool,
    mut tick: impl FnMut(),
) -> Result<(), BakeError> {
    let below = c - 1;
    let lambda = window.lambda();
    let (lo, scale) = torus_frame(window, c);
    let to_torus =
        |p: usize, i: usize, offset: DVec2| (window.child(p, i) + offset - lo) * scale + DVec2::splat(0.1);
    let mut grid = TorusGrid::new();
    let (mut points, mut forces, mut mask) = (Vec::new(), Vec::new(), Vec::new());
    // Per point: (in A, slot, weight of the slot's entry in the point).
    let mut slots: Vec<(bool, usize, f64)> = Vec::new();
    let n_before = sets.before.as_ref().map_or(0, Vec::len);
    let (mut sum_b, mut w2_b) = (vec![DVec2::ZERO; n_before], vec![0.0; n_before]);
    let (mut sum_a, mut w2_a) = (vec![DVec2::ZERO; sets.after.len()], vec![0.0; sets.after.len()]);
    for it in 0..params.iterations {
        if cancel.load(Ordering::Relaxed) {
            return Err(BakeError::Cancelled);
        }
        sum_b.fill(DVec2::ZERO);
        w2_b.fill(0.0);
        sum_a.fill(DVec2::ZERO);
        w2_a.fill(0.0);
        for k in 1..=fractions {
            let t = k as f64 / (fractions + 1) as f64;
            points.clear();
            mask.clear();
            slots.clear();
            for p in 0..window.len() {
                let row = window.row(p);
                let u = dither(window.rank(p), lambda);
                let inner = window.is_inner(p);
                if t < u {
                    let w = t / u;
                    for i in 0..below {
                        let slot = row * below + i;
                        let offset = match &sets.before {
                            Some(b) => lerp(lower[slot], b[slot], w),
                            None => lower[slot],
                        };
                        points.push(to_torus(p, i, offset));
                        slots.push((false, slot, if sets.before.is_some() { w } else { 0.0 }));
                        mask.push(inner);
                    }
                } else {
                    let w = (t - u) / (1.0 - u);
                    for i in 0..c {
                        let slot = row * c + i;
                        points.push(to_torus(p, i, lerp(sets.after[slot], upper[slot], w)));
                        slots.push((true, slot, 1.0 - w));
                        mask.push(inner);
                    }
                }
            }
            let spacing = window.spacing_at(below as f64 + t) * scale;
            forces_of.compute(c, &mut grid, &points, spacing, &mask, &mut forces);
            let (mut squares, mut counted) = (0.0, 0.0);
            for (f, &inner) in forces.iter().zip(&mask) {
                if inner {
                    squares += f.length_squared();
                    counted += 1.0;
                }
            }
            let rms = (squares / f64::max(counted, 1.0)).sqrt();
            // Torus moves → child-level lattice units.
            let step = forces_of.step(c, it, params.iterations, spacing, rms) / scale;
            for ((&(in_after, slot, w), &f), &inner) in slots.iter().zip(&forces).zip(&mask) {
                if inner && w > 0.0 {
                    let (sum, w2) = if in_after { (&mut sum_a, &mut w2_a) } else { (&mut sum_b, &mut w2_b) };
                    sum[slot] += (w * step) * f;
                    w2[slot] += w * w;
                }
            }
        }
        let move_set = |set: &mut [DVec2], sum: &[DVec2], w2: &[f64], k: usize, reach: f64| {
            for (s, v) in set.iter_mut().enumerate() {
                if w2[s] > 0.0 {
                    let start = if k == 1 { ranges.anchors[s] } else { DVec2::ZERO };
                    let moved = *v + sum[s] / w2[s].max(0.25) - start;
                    *v = start + moved.clamp(DVec2::splat(-reach), DVec2::splat(reach));
                }
            }
        };
        if let Some(b) = &mut sets.before {
            move_set(b, &sum_b, &w2_b, below, ranges.before);
        }
        move_set(&mut sets.after, &sum_a, &w2_a, c, ranges.after);
        tick();
    }
    Ok(())
}

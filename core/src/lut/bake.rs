//! Baking an offset table (ALGORITHM.md §6, scheme (b) with tied parameters).
//!
//! For every rank-range column r = 1 … λ − 1 (column λ is derived, see [`OffsetLut`]), a
//! window of the tiling is laid out ([`Window`]) with the r lowest-ranked children of every
//! parent at centroid + table offset. The *table* is then optimized, not the points: every
//! iteration computes the optimizer's descent direction at every point, averages it over the
//! interior points that read the same table entry (same row, column and rank), and moves that
//! entry by the average. This is gradient descent on the energy of the whole window as a
//! function of the table, so the result is the best table of its key design for that energy
//! (where a scheme that optimizes points and averages their displacements afterwards would
//! average arbitrary symmetry breakings towards zero). A coarse key shares entries between
//! parents whose neighbourhoods differ; a fine key adapts to them but needs larger windows
//! to see every row.
//!
//! Column 1 starts at the parent's centroid (the [`crate::sampling::CentroidOffsets`] anchor),
//! every other entry at the child's centroid. The result is a pure function of the library,
//! design, objective and parameters, whatever the thread count.

use std::sync::atomic::{AtomicBool, Ordering};

use super::kernel_width::KernelWidth;
use super::key::KeyDesign;
use super::lattice_guard::{Class, ClassWeights, LatticeGuard, WatchedLattice, classify};
use super::peaks::{PeakGuard, TARGET_POWER};
use super::table::{
    LutMeta, MAX_STEPS, OffsetLut, TableError, column1_starts, entries_per_row, entry, quantum,
};
use super::window::Window;
use crate::DVec2;
use crate::optimize::gbn::KERNEL_CUTOFF_SIGMAS;
use crate::optimize::target::interpolate;
use crate::optimize::{GbnParams, OptimizeError, PairForces, PcfMatchError, Target, TorusGrid, gbn_forces};
use crate::sampling::{Transition, between_columns, dither};
use crate::tiling::RuleLibrary;
use crate::tiling::traverse::TraverseError;

/// What the table is optimized for.
#[derive(Clone, Debug, PartialEq)]
pub enum Objective {
    /// Gaussian blue noise (Ahmed et al. 2022): σ = `sigma.at(column)` mean spacings, steps
    /// decaying geometrically from `step` to `step`·`final_step_ratio` (dimensionless, as
    /// [`crate::optimize::GbnParams`]).
    Gbn {
        /// σ in mean spacings of the column's points, per column.
        sigma: KernelWidth,
        /// First step.
        step: f64,
        /// Last step as a fraction of the first.
        final_step_ratio: f64,
    },
    /// Pair-correlation matching of a spectrum target (Heck et al. 2013), pairs cut off at
    /// `cutoff` mean spacings; the first step moves the entries by `step` mean spacings RMS,
    /// annealed linearly to 0.
    Pcf {
        /// The target (step, peak or curve).
        target: Target,
        /// Pair cutoff, mean spacings.
        cutoff: f64,
        /// RMS move of the first step, mean spacings.
        step: f64,
    },
    /// Pair-correlation matching of a measured g (distances `s` in mean spacings), e.g. the
    /// GBN optimizer's own; steps as [`Objective::Pcf`].
    MatchPairs {
        /// Distances, mean spacings, increasing.
        s: Vec<f64>,
        /// g at `s`.
        g: Vec<f64>,
        /// Pair cutoff, mean spacings.
        cutoff: f64,
        /// RMS move of the first step, mean spacings.
        step: f64,
    },
}

impl Objective {
    /// The objective of a spectrum target: GBN for [`Target::Gbn`] (σ = 0.7 spacings, steps
    /// 0.6 → 0.24, measured on bakes of the default tiling), pair-correlation matching with a
    /// cutoff of 4 spacings and a step of 0.1 spacings otherwise (the
    /// [`crate::optimize::PcfParams`] defaults).
    pub fn for_target(target: &Target) -> Objective {
        match target {
            Target::Gbn => Objective::Gbn {
                sigma: KernelWidth::constant(0.7).expect("0.7 is in range"),
                step: 0.6,
                final_step_ratio: 0.4,
            },
            other => Objective::Pcf { target: other.clone(), cutoff: 4.0, step: 0.1 },
        }
    }

    /// One line naming the optimizer and its parameters (recorded in the file).
    pub fn describe(&self) -> String {
        match self {
            Objective::Gbn { sigma, step, final_step_ratio } => {
                format!(
                    "gbn sigma_factor={} step={step} final_step_ratio={final_step_ratio}",
                    sigma.to_text()
                )
            }
            Objective::Pcf { target, cutoff, step } => {
                format!("pcf-match target={} cutoff={cutoff} step={step}", target.to_text())
            }
            Objective::MatchPairs { s, cutoff, step, .. } => {
                format!("pcf-match measured g ({} nodes) cutoff={cutoff} step={step}", s.len())
            }
        }
    }
}

/// Parameters of [`bake`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BakeParams {
    /// Parents per window (about; the window is a square of the tiling).
    pub parents: usize,
    /// Points per window, at least: column r's window holds
    /// max(`parents`, ⌈`min_points`/r⌉) parents ([`BakeParams::parents_for`]), so that the
    /// low columns, with few points per parent, still see every fine-key row several times
    /// (position key, GBN, column 1 at 200 iterations: P_low 0.024 with 20 000 parents,
    /// 0.0077 with 80 000, 0.0060 with 240 000). 0: every column uses `parents`.
    pub min_points: usize,
    /// Tied descent steps per column.
    pub iterations: usize,
    /// Width of the band of non-interior parents, in spacings of one point per parent.
    pub margin: f64,
    /// Entries seen by fewer interior points than this keep their starting value (the
    /// coarser key's, see [`refine_offsets`]) rather than fit a few instances.
    pub min_count: u32,
    /// Suppress spurious spectral peaks during the descent ([`super::peaks::PeakGuard`]),
    /// detecting them every this many iterations; 0 turns the guard off.
    pub peak_check_every: usize,
    /// Hex lattices watched ([`super::lattice_guard::LatticeGuard`]) at every iteration,
    /// counted upward from the children: 0 none, 1 the parents' hexes, 2 also the
    /// grandparents', 3 also the great-grandparents' (the reciprocal lattice of the highest
    /// contains those of the others, so it alone is watched). The tiling's structure puts
    /// Bragg peaks on their reciprocal vectors (at 10⁶ uniform points, amplitudes up to 0.07
    /// with the parents' and 0.05 with the grandparents', measured on the default tiling),
    /// each too weak in a detection square to be found, but coherent over every window.
    /// Every reciprocal vector between 0.5 and 3 √n is measured, weighted by the rows' shares
    /// of the whole tiling, in the column and halfway to the column below.
    /// At most [`MAX_LATTICE_GENERATIONS`].
    pub lattice_generations: u32,
    /// The power (|S|²/n over the window's counted points, weighted by the rows' shares)
    /// the lattice guard pushes every watched vector down to, when `lattice_generations` > 0.
    /// Since the shares make S the whole tiling's coherent sum, N uniform samples show about
    /// N/n times this at those vectors (n: the window's counted points). Default
    /// [`super::peaks::TARGET_POWER`]; finite and in [10⁻⁴, 10⁴].
    pub lattice_target: f64,
    /// Make `lattice_target` a ratio to the spectrum the bake aims at: a watched vector at
    /// f = |g|/√n is pushed down to `lattice_target` · max(P(f), [`RELATIVE_FLOOR`]), P the
    /// objective's reference ([`reference_spectrum`]). N uniform samples show a Bragg peak of
    /// power X against the spectrum around it, and METRICS.md's anisotropy is X's share of
    /// the annulus's variance, so the same X is harmless in the blue-noise peak and stands
    /// out where P is low (column 16, flat target 2: worst annulus +2.7 dB at 0.73 √N, where
    /// P ≈ 0.03; relative target 2 with half steps: +1.6 dB, and the N = 4096 curve closer).
    pub lattice_relative: bool,
    /// The fraction of the lattice guard's fitted step taken at each iteration, in (0, 1]
    /// ([`LatticeGuard::set_step_fraction`]).
    pub lattice_step: f64,
    /// Guard also the rank range halfway to the column below (where the sampler interpolates
    /// the two columns' offsets), moving this column's entries only. Columns 15 and 16
    /// re-baked guarded (half steps): with it (relative target 2), 10⁶ points at rank range
    /// 15.4 keep their anisotropy within +0.5 / +1.7 dB but N = 4096 at r = 16 leaves the
    /// reference's ±0.3 (0.69); without it (relative target 1.5) r = 16 stays within (0.30)
    /// and 15.4 shows the interpolation's peaks (+2.1 / +19.5 dB); with it at half weight or a
    /// target 3 times looser, r = 16 is at 0.60 and 15.4 at +9.1 or +5.6 dB.
    pub lattice_halfway: bool,
    /// Parents of the window the lattice guard takes its classes from (see
    /// [`super::lattice_guard`]'s "Which classes"): the default, [`LATTICE_CLASS_PARENTS`],
    /// shows the rows that hold 99.9 % of the default tiling's parents. At most 4 000 000.
    pub lattice_class_parents: usize,
    /// Fractional rank ranges c − 1 + k/(K + 1), k = 1 … K, optimized with column c besides
    /// c itself (K = `between`; 0: column c alone). At those ranges the sampler emits ranks
    /// below c − 1 at offsets interpolated between the two columns and rank c − 1 for the
    /// parents whose dither is below the fraction, a configuration neither column's own
    /// descent sees (shipped `blue` at 10⁵ uniform points, rank range 1.5: P_low 0.136, against
    /// 0.002 at 1 and 2). Each configuration's forces reach the entries by the chain rule
    /// (the interpolation weight), weighted `between_weight`/K each against 1 for the integer
    /// range, and a slot's move is the weighted mean. At most [`MAX_BETWEEN`].
    pub between: u32,
    /// The fractional ranges' total weight against the integer range's 1 (when `between` is
    /// positive): 1 weighs the two alike, smaller keeps more of the integer range's quality.
    pub between_weight: f64,
    /// Start each column c > 1 from the column below as this bake leaves it: ranks < c − 1 at
    /// column c − 1's offsets, rank c − 1 at its reference place, instead of at the column's own
    /// current entries (a fresh table's references, or the `--from` table's column c). The
    /// descent then ends near column c − 1, where the sampler's interpolation between the two
    /// columns keeps more of each one's cancellation. Columns then depend on the ones below,
    /// as with the lattice guard.
    pub warm_start: bool,
    /// Start each column's entries from the GBN optimizer's own output over the window
    /// ([`super::noise_start`]) instead of the children's centroids (or the `--from`
    /// table's entries): the descent then begins from an amorphous pattern, not from the
    /// children's hex lattice, whose order it otherwise keeps. Column 36 of the shipped `blue`
    /// (σ 0.55, N = 4096): largest deviation from the optimizer's radial curve 0.25 against
    /// 0.31 from the centroids on the protocol's 10 windows, 0.25 against 0.29 on 30 others;
    /// P_low 0.016–0.019 against 0.008 (README, "Column 36 from a GBN start"). Entries the
    /// window does not show keep their start (the coarse stage's); the coarse stage itself
    /// starts from the centroids. The GBN set costs about as much as the column's descent
    /// (1.4 million points, ≈ 5 minutes at column 36 with 20 000 parents). Not with
    /// `warm_start`.
    pub gbn_start: bool,
    /// The sampler's [`Transition`] the fractional ranges of `between` are optimized for (and
    /// the table is meant to be sampled with): [`Transition::Blend`] puts every parent at the
    /// same mix of the two columns, [`Transition::PerParent`] each parent wholly in one
    /// column but during its own short passage, beside parents of the other column. The
    /// halfway lattice guard (`lattice_halfway`) models the blend and is not used with
    /// per-parent passages, in which each column's own guard holds.
    pub transition: Transition,
    /// Root seed of the window's tiling.
    pub seed: u64,
}

impl BakeParams {
    /// The full bake: 40 000 parents, at least 400 000 points per window, 200 iterations.
    pub fn full(seed: u64) -> BakeParams {
        BakeParams {
            parents: 40_000,
            min_points: 400_000,
            iterations: 200,
            margin: 4.5,
            min_count: 1,
            peak_check_every: 10,
            lattice_generations: 0,
            lattice_target: TARGET_POWER,
            lattice_relative: false,
            lattice_step: 1.0,
            lattice_halfway: true,
            lattice_class_parents: LATTICE_CLASS_PARENTS,
            between: 0,
            between_weight: 1.0,
            warm_start: false,
            gbn_start: false,
            transition: Transition::Blend,
            seed,
        }
    }

    /// The quick bake: 4 000 parents, at least 40 000 points per window, 60 iterations.
    pub fn quick(seed: u64) -> BakeParams {
        BakeParams { parents: 4_000, min_points: 40_000, iterations: 60, ..BakeParams::full(seed) }
    }

    /// Parents of column `column`'s window: max(`parents`, ⌈`min_points`/`column`⌉).
    pub fn parents_for(&self, column: usize) -> usize {
        self.parents.max(self.min_points.div_ceil(column.max(1)))
    }

    /// One line for the file's metadata (`lattice_generations` and `between` only when not
    /// 0, `warm_start` and `transition` only when not the default; `lattice_target`, `lattice_relative`, `lattice_step`, `lattice_halfway` and
    /// `lattice_class_parents` only with the guard and when not the default, so files baked
    /// before they existed keep their bytes).
    pub fn describe(&self) -> String {
        let mut line = format!(
            "parents={} min_points={} iterations={} margin={} min_count={} peak_check_every={}",
            self.parents,
            self.min_points,
            self.iterations,
            self.margin,
            self.min_count,
            self.peak_check_every
        );
        if self.lattice_generations > 0 {
            line.push_str(&format!(" lattice_generations={}", self.lattice_generations));
            if self.lattice_target != TARGET_POWER {
                line.push_str(&format!(" lattice_target={}", self.lattice_target));
            }
            if self.lattice_relative {
                line.push_str(" lattice_relative=1");
            }
            if self.lattice_step != 1.0 {
                line.push_str(&format!(" lattice_step={}", self.lattice_step));
            }
            if !self.lattice_halfway {
                line.push_str(" lattice_halfway=0");
            }
            if self.lattice_class_parents != LATTICE_CLASS_PARENTS {
                line.push_str(&format!(" lattice_class_parents={}", self.lattice_class_parents));
            }
        }
        if self.between > 0 {
            line.push_str(&format!(" between={} between_weight={}", self.between, self.between_weight));
        }
        if self.warm_start {
            line.push_str(" warm_start=1");
        }
        if self.gbn_start {
            line.push_str(" gbn_start=1");
        }
        match self.transition {
            Transition::Blend => {}
            Transition::PerParent => line.push_str(" transition=per-parent"),
            Transition::Upper => line.push_str(" transition=upper"),
            Transition::Paths => line.push_str(" transition=paths"),
        }
        line
    }
}

/// The band of reciprocal vectors of watched lattices ([`BakeParams::lattice_generations`]),
/// in units of √n (n: points per unit area): from where a window's edges stop leaking power
/// to the end of METRICS.md's 2D peak range.
const LATTICE_K_LO_OVER_SQRT_N: f64 = 0.5;

/// See [`LATTICE_K_LO_OVER_SQRT_N`].
const LATTICE_K_HI_OVER_SQRT_N: f64 = 3.0;

/// Parents of the window the lattice guard takes its classes from: enough that the rows it
/// shows hold 99.9 % of the tiling's parents (column 16 of the default tiling: 14 911 of
/// 15 059 rows; a bake window of 20 000 parents shows 9 219, 74 % of the parents, and leaves
/// the rest of the rows' peaks where they were). Built and classified once per bake.
pub const LATTICE_CLASS_PARENTS: usize = 320_000;

/// The least power [`BakeParams::lattice_relative`] scales its target by: METRICS.md's
/// low-frequency level of a good blue-noise set (P_low ≤ 0.02), since no table reaches the
/// reference's own power where that is lower (GBN: ≈ 0.003 at 0.6 √n).
pub const RELATIVE_FLOOR: f64 = 0.02;

/// Points per set of the GBN reference of [`reference_spectrum`]: the N.
const REFERENCE_POINTS: usize = 4096;

/// Sets averaged in the GBN reference of [`reference_spectrum`] (about 2 % noise per annulus
/// near the peak).
const REFERENCE_SETS: usize = 8;

/// The radial power spectrum (f/√n, power; white noise 1) a bake of `objective` aims at, on
/// [0, [`LATTICE_K_HI_OVER_SQRT_N`]]: a spectrum target's own curve; for GBN the mean of
/// [`REFERENCE_SETS`] sets of the GBN optimizer's own output at [`REFERENCE_POINTS`] points
/// (seeds 1, 2, …; a second or so each), the reference a blue-noise table must reproduce;
/// None for a measured pair correlation.
pub fn reference_spectrum(objective: &Objective) -> Option<(Vec<f64>, Vec<f64>)> {
    match objective {
        Objective::Gbn { .. } => {
            let sets = super::eval::gbn_reference(REFERENCE_POINTS, REFERENCE_SETS, 1);
            let radial = super::eval::quality(0, &sets, LATTICE_K_HI_OVER_SQRT_N).radial;
            Some((radial.f_over_sqrt_n, radial.power))
        }
        Objective::Pcf { target, .. } => {
            let f: Vec<f64> = (0..=300).map(|i| f64::from(i) * LATTICE_K_HI_OVER_SQRT_N / 300.0).collect();
            let power: Option<Vec<f64>> = f.iter().map(|&f| target.power(f)).collect();
            power.map(|power| (f, power))
        }
        Objective::MatchPairs { .. } => None,
    }
}

/// Most fractional rank ranges per column ([`BakeParams::between`]).
pub const MAX_BETWEEN: u32 = 7;

/// Most hex lattices watched ([`BakeParams::lattice_generations`]): the parents', the
/// grandparents' and the great-grandparents', the generations whose classes are the position
/// key's slots (see [`super::lattice_guard`]); each has λ times as many reciprocal vectors in
/// the band as the one below it.
pub const MAX_LATTICE_GENERATIONS: u32 = 3;

/// How far (per axis, in fixed-point steps of its column) a baked entry may move from its
/// start: just inside the stored range, so every result quantizes.
pub(super) const MAX_MOVE_STEPS: f64 = MAX_STEPS - 0.5;

/// Where a bake is (for progress bars): work is counted in point-iterations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    /// The column being optimized, 1 … λ − 1.
    pub column: usize,
    /// Point-iterations done.
    pub done: u64,
    /// Point-iterations in the whole bake.
    pub total: u64,
}

/// The metadata a bake of `target` records: the target's text, the objective, the parameters
/// with the key design, the seed and the trihex `version` — the same for every front end
/// (`trihex bake`, the app's bake window), so the same bake gives the same file.
pub fn bake_meta(
    target: &Target,
    objective: &Objective,
    params: &BakeParams,
    design: KeyDesign,
    version: &str,
) -> LutMeta {
    LutMeta {
        target: target.to_text(),
        optimizer: objective.describe(),
        params: format!("{} key={}", params.describe(), design.name()),
        seed: params.seed,
        version: version.to_string(),
    }
}

/// Why a bake stopped.
#[derive(Debug, thiserror::Error)]
pub enum BakeError {
    /// The window could not be built.
    #[error("bake window: {0}")]
    Window(#[from] TraverseError),
    /// The optimized offsets do not fit a table.
    #[error(transparent)]
    Table(#[from] TableError),
    /// A parameter is out of range.
    #[error("bake parameter {name} = {value} is invalid: expected {expected}")]
    Parameter {
        /// Name.
        name: &'static str,
        /// Value.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// The window has no interior parent (too few parents for the margin).
    #[error("bake window of {parents} parents has no interior parent; use more parents")]
    EmptyWindow {
        /// Parents in the window.
        parents: usize,
    },
    /// The spectrum target cannot be matched.
    #[error(transparent)]
    Target(#[from] PcfMatchError),
    /// The GBN start ([`BakeParams::gbn_start`]) could not be computed.
    #[error("bake GBN start: {0}")]
    Start(OptimizeError),
    /// Path sets out of range ([`super::path_bake`]).
    #[error(transparent)]
    Paths(#[from] super::paths::PathsError),
    /// Cancelled by the caller.
    #[error("bake cancelled")]
    Cancelled,
}

/// Bakes the table of `design` for `objective` (module docs). `cancel` is polled every
/// iteration; `progress` is called after each.
pub fn bake(
    library: &RuleLibrary,
    design: KeyDesign,
    objective: &Objective,
    params: &BakeParams,
    meta: LutMeta,
    cancel: &AtomicBool,
    progress: impl FnMut(&Progress),
) -> Result<OffsetLut, BakeError> {
    let lambda = library.subdivision().lambda() as usize;
    let columns: Vec<usize> = (1..lambda).collect();
    let base = initial_offsets(library, design);
    let table = bake_over(library, design, objective, params, &columns, base, cancel, progress)?;
    Ok(OffsetLut::from_offsets(library, design, &table, meta)?)
}

/// Re-bakes `columns` of `base` (same tiling, its key design) with `params` and keeps its
/// other columns. Columns are baked independently ([`bake_columns`]), so the result is the
/// table a whole [`bake`] with `params` gives wherever the other columns' windows and
/// parameters are those `base` was baked with: a long bake can be redone or improved column
/// by column.
#[allow(clippy::too_many_arguments)]
pub fn rebake(
    library: &RuleLibrary,
    base: &OffsetLut,
    columns: &[usize],
    objective: &Objective,
    params: &BakeParams,
    meta: LutMeta,
    cancel: &AtomicBool,
    progress: impl FnMut(&Progress),
) -> Result<OffsetLut, BakeError> {
    let design = base.design();
    let table = bake_over(library, design, objective, params, columns, base.offsets(), cancel, progress)?;
    Ok(OffsetLut::from_offsets(library, design, &table, meta)?)
}

/// The bake of `columns` over `base` (offsets in [`OffsetLut::offsets`] layout for
/// `design`), whose other columns are kept. A fine key bakes in two stages: the shape key on
/// a tenth of the window, then the fine key from it, so rows the window sees rarely or never
/// keep their shape's offsets.
#[allow(clippy::too_many_arguments)]
fn bake_over(
    library: &RuleLibrary,
    design: KeyDesign,
    objective: &Objective,
    params: &BakeParams,
    columns: &[usize],
    base: Vec<DVec2>,
    cancel: &AtomicBool,
    mut progress: impl FnMut(&Progress),
) -> Result<Vec<DVec2>, BakeError> {
    // Before `with_columns` indexes rows by column.
    check_columns(columns, library.subdivision().lambda() as usize)?;
    let start = initial_offsets(library, KeyDesign::Shape);
    if design == KeyDesign::Shape {
        let start = with_columns(library, base, &start, columns);
        return bake_columns(library, design, objective, params, columns, start, cancel, &mut progress);
    }
    // The shape key's 407 rows are each seen hundreds of times in any window: the coarse
    // stage needs no larger windows for the low columns. It runs without the lattice guard:
    // its slots are not classes of the lattices, and the fine stage guards its own start.
    let coarse_params = BakeParams {
        parents: (params.parents / 10).max(COARSE_MIN_PARENTS),
        min_points: 0,
        lattice_generations: 0,
        gbn_start: false,
        ..*params
    };
    let coarse_work = work_of(columns, &coarse_params);
    let total = coarse_work + work_of(columns, params);
    let coarse =
        bake_columns(library, KeyDesign::Shape, objective, &coarse_params, columns, start, cancel, |p| {
            progress(&Progress { total, ..*p })
        })?;
    let fine = with_columns(library, base, &refine_offsets(library, design, &coarse), columns);
    bake_columns(library, design, objective, params, columns, fine, cancel, |p| {
        progress(&Progress { done: coarse_work + p.done, total, ..*p })
    })
}

/// `base` with the entries of `columns` taken from `from` (same layout); other columns and
/// lengths mismatches are left to [`bake_columns`]'s checks.
fn with_columns(
    library: &RuleLibrary,
    mut base: Vec<DVec2>,
    from: &[DVec2],
    columns: &[usize],
) -> Vec<DVec2> {
    if base.len() != from.len() {
        return base;
    }
    let per_row = entries_per_row(library.subdivision().lambda() as usize);
    for row in 0..base.len() / per_row {
        for &c in columns {
            for i in 0..c {
                let e = row * per_row + entry(c, i);
                base[e] = from[e];
            }
        }
    }
    base
}

/// Refuses a column outside 1 … `lambda` − 1 or given twice.
fn check_columns(columns: &[usize], lambda: usize) -> Result<(), BakeError> {
    let mut seen = vec![false; lambda];
    match columns.iter().find(|&&c| c == 0 || c >= lambda || std::mem::replace(&mut seen[c], true)) {
        Some(&c) => Err(BakeError::Parameter {
            name: "column",
            value: c as f64,
            expected: "each column once, in 1 … λ − 1",
        }),
        None => Ok(()),
    }
}

/// Parents of the shape-key stage of a two-stage bake, at least.
const COARSE_MIN_PARENTS: usize = 4_000;

/// Point-iterations of a bake of `columns` (r points per parent in column r).
fn work_of(columns: &[usize], params: &BakeParams) -> u64 {
    columns
        .iter()
        .map(|&r| work_per_iteration(r, params) * params.iterations as u64 + start_work(r, params))
        .sum()
}

/// The work of column `column`'s GBN start ([`BakeParams::gbn_start`]; 0 without it), in
/// the descent's point-iterations: the GBN set covers the square around the window, about
/// twice the window's points (the window is a square of the unit frame, turned in the
/// lattice's), for the optimizer's iterations, each about 2.3 times a descent's per point
/// (measured at column 36, 20 000 parents: 290 s for 1.4 million points, 66 s for the 200
/// iterations of 720 000).
fn start_work(column: usize, params: &BakeParams) -> u64 {
    if !params.gbn_start {
        return 0;
    }
    let points = 2 * column * params.parents_for(column);
    (points * GbnParams::default().iterations * 23 / 10) as u64
}

/// Points one descent step of column `column` moves: the column's, and for column ≥ 2 those
/// of its [`BakeParams::between`] fractional ranges (c − 1 + f points per parent, f averaging
/// ½).
fn work_per_iteration(column: usize, params: &BakeParams) -> u64 {
    let ranges = fractional_ranges(params.between, params.transition).len();
    let between = if column > 1 { ranges * (2 * column - 1) } else { 0 };
    ((2 * column + between) * params.parents_for(column) / 2) as u64
}

/// [`bake`] of the given `columns` only (each in 1 … λ − 1, once), starting from `table` (offsets
/// in [`OffsetLut::offsets`] layout for `design`); the other columns are returned as given.
#[allow(clippy::too_many_arguments)]
pub fn bake_columns(
    library: &RuleLibrary,
    design: KeyDesign,
    objective: &Objective,
    params: &BakeParams,
    columns: &[usize],
    mut table: Vec<DVec2>,
    cancel: &AtomicBool,
    mut progress: impl FnMut(&Progress),
) -> Result<Vec<DVec2>, BakeError> {
    check_params(params, objective)?;
    let lambda = library.subdivision().lambda() as usize;
    let rows = design.rows(library.rules().len(), lambda);
    let per_row = entries_per_row(lambda);
    if table.len() != rows * per_row {
        return Err(TableError::Length { got: table.len(), expected: rows * per_row }.into());
    }
    check_columns(columns, lambda)?;
    // The expected count, so that progress totals are known before windows exist.
    let total = work_of(columns, params);
    let mut done = 0;
    let starts = initial_offsets(library, design);
    // The lattice guard's weights, only when it is on.
    let row_shares = (params.lattice_generations > 0).then(|| design.row_frequencies(library));
    // The spectrum the guard's targets are relative to, only when they are.
    let reference = if params.lattice_generations > 0 && params.lattice_relative {
        reference_spectrum(objective)
    } else {
        None
    };
    let forces = Forces::new(objective)?;
    // Columns with the same window size share one window (built when first needed).
    let mut window: Option<(usize, Window)> = None;
    // The lattice guard's classes of every child rank, keyed row · λ + rank, from one larger
    // window (classified when first needed: the classes of a child do not depend on the
    // column, only their slot's number does).
    let mut class_table: Option<Vec<Class>> = None;
    for &column in columns {
        let parents = params.parents_for(column);
        if window.as_ref().is_none_or(|(requested, _)| *requested != parents) {
            let built =
                Window::build(library, design, parents, glam::DVec2::splat(0.5), params.seed, params.margin)?;
            if built.inner_count() == 0 {
                return Err(BakeError::EmptyWindow { parents: built.len() });
            }
            window = Some((parents, built));
        }
        let (_, window) = window.as_ref().expect("built above");
        let slot = |s: usize| (s / column) * per_row + entry(column, s % column);
        let column_starts: Vec<DVec2> = (0..rows * column).map(|s| starts[slot(s)]).collect();
        let reach = MAX_MOVE_STEPS * quantum(library, column);
        let below = column - 1;
        let mut column_offsets: Vec<DVec2> = if params.warm_start && below > 0 {
            // The column below as this bake leaves it (re-baked first when in `columns`), within
            // this column's stored range (its steps are finer: an entry near the edge of the
            // range below can lie outside this one's).
            let warm = |s: usize| {
                let start = column_starts[s];
                let lower = table[(s / column) * per_row + entry(below, s % column)];
                start + (lower - start).clamp(DVec2::splat(-reach), DVec2::splat(reach))
            };
            (0..rows * column).map(|s| if s % column < below { warm(s) } else { column_starts[s] }).collect()
        } else {
            (0..rows * column).map(|s| table[slot(s)]).collect()
        };
        if params.gbn_start {
            let matched = super::noise_start::gbn_start(window, column, &column_starts, reach, params.seed)
                .map_err(BakeError::Start)?;
            for (offset, m) in column_offsets.iter_mut().zip(matched) {
                if let Some(m) = m {
                    *offset = m;
                }
            }
            done += start_work(column, params);
            progress(&Progress { column, done, total });
        }
        let space = (&column_starts[..], reach);
        let per_iteration = work_per_iteration(column, params);
        // The column below as it stands now (re-baked first when in `columns`: ascending
        // order), when the lattice guard or the fractional ranges read it.
        let needs_lower = below > 0 && (row_shares.is_some() || params.between > 0);
        let lower: Vec<DVec2> = if needs_lower {
            (0..rows * below).map(|s| table[(s / below) * per_row + entry(below, s % below)]).collect()
        } else {
            Vec::new()
        };
        let slot_shares: Vec<f64> = match &row_shares {
            Some(shares) => (0..rows * column).map(|s| shares[s / column]).collect(),
            None => Vec::new(),
        };
        if row_shares.is_some() && class_table.is_none() {
            let parents = params.lattice_class_parents;
            let classes =
                Window::build(library, design, parents, glam::DVec2::splat(0.5), params.seed, params.margin)?;
            let basis = classes.hex_lattice(params.lattice_generations).map_err(TraverseError::from)?;
            let count = classes.len() * lambda;
            let centroids: Vec<DVec2> = (0..count).map(|i| classes.child(i / lambda, i % lambda)).collect();
            let mask: Vec<bool> = (0..count).map(|i| classes.is_inner(i / lambda)).collect();
            let key = |i: usize| classes.row(i / lambda) * lambda + i % lambda;
            class_table = Some(classify(&[basis], &centroids, &mask, key));
        }
        // This column's classes, keyed by its slots.
        let column_classes: Vec<Class> = class_table
            .iter()
            .flatten()
            .filter(|c| c.key % lambda < column)
            .map(|c| Class { key: (c.key / lambda) * column + c.key % lambda, ..*c })
            .collect();
        let guarded = class_table.is_some().then_some(Guarded {
            shares: &slot_shares,
            classes: &column_classes,
            reference: reference.as_ref().map(|(f, p)| (&f[..], &p[..])),
        });
        optimize_column(
            window,
            column,
            &forces,
            params,
            guarded,
            needs_lower.then_some(&lower[..]),
            &mut column_offsets,
            space,
            cancel,
            || {
                done += per_iteration;
                progress(&Progress { column, done, total });
            },
        )?;
        for (s, v) in column_offsets.into_iter().enumerate() {
            table[(s / column) * per_row + entry(column, s % column)] = v;
        }
    }
    Ok(table)
}

/// `coarse` (a [`KeyDesign::Shape`] table's offsets) spread to the rows of `design`: every
/// row starts from its parent shape's offsets, the fallback a rarely seen fine key keeps.
pub fn refine_offsets(library: &RuleLibrary, design: KeyDesign, coarse: &[DVec2]) -> Vec<DVec2> {
    let per_row = entries_per_row(library.subdivision().lambda() as usize);
    design
        .parents(library)
        .into_iter()
        .flat_map(|p| coarse[p.shape.index() * per_row..(p.shape.index() + 1) * per_row].iter().copied())
        .collect()
}

/// The starting table: column 1 at the parent's centroid, every other child at its centroid.
pub fn initial_offsets(library: &RuleLibrary, design: KeyDesign) -> Vec<DVec2> {
    let lambda = library.subdivision().lambda() as usize;
    let per_row = entries_per_row(lambda);
    let mut table = vec![DVec2::ZERO; design.rows(library.rules().len(), lambda) * per_row];
    for (row, start) in column1_starts(library, design).into_iter().enumerate() {
        table[row * per_row + entry(1, 0)] = start;
    }
    table
}

/// Refuses parameters out of range ([`BakeError::Parameter`] names the first one); every
/// bake starts with it, and a caller that bakes on another thread can run it first.
pub fn check_params(params: &BakeParams, objective: &Objective) -> Result<(), BakeError> {
    let bad = |name, value: f64, expected| Err(BakeError::Parameter { name, value, expected });
    if params.parents < 16 || params.parents > 4_000_000 {
        return bad("parents", params.parents as f64, "16 to 4 000 000");
    }
    if params.min_points > 4_000_000 {
        return bad("min_points", params.min_points as f64, "at most 4 000 000");
    }
    if params.iterations > 100_000 {
        return bad("iterations", params.iterations as f64, "at most 100 000");
    }
    if !(params.margin.is_finite() && (0.0..=50.0).contains(&params.margin)) {
        return bad("margin", params.margin, "in [0, 50] spacings");
    }
    if params.lattice_class_parents == 0 || params.lattice_class_parents > 4_000_000 {
        return bad("lattice_class_parents", params.lattice_class_parents as f64, "in 1 … 4 000 000");
    }
    if params.lattice_generations > MAX_LATTICE_GENERATIONS {
        return bad("lattice_generations", f64::from(params.lattice_generations), "0 to 3");
    }
    if params.between > MAX_BETWEEN {
        return bad("between", f64::from(params.between), "0 to 7");
    }
    if !(params.lattice_target.is_finite() && (1e-4..=1e4).contains(&params.lattice_target)) {
        return bad("lattice_target", params.lattice_target, "in [1e-4, 1e4]");
    }
    if !(params.lattice_step.is_finite() && params.lattice_step > 0.0 && params.lattice_step <= 1.0) {
        return bad("lattice_step", params.lattice_step, "in (0, 1]");
    }
    if params.lattice_generations > 0
        && params.lattice_relative
        && matches!(objective, Objective::MatchPairs { .. })
    {
        return bad(
            "lattice_relative",
            1.0,
            "0 with a measured pair correlation (it has no reference spectrum)",
        );
    }
    if params.gbn_start && params.warm_start {
        return bad("gbn_start", 1.0, "0 with warm_start (both choose where a column starts)");
    }
    if !(params.between_weight.is_finite() && params.between_weight > 0.0 && params.between_weight <= 16.0) {
        return bad("between_weight", params.between_weight, "in (0, 16]");
    }
    match objective {
        // σ is in range by construction (`KernelWidth`).
        Objective::Gbn { step, final_step_ratio, .. } => {
            if !(step.is_finite() && *step > 0.0 && *step <= 4.0) {
                return bad("step", *step, "in (0, 4]");
            }
            if !(*final_step_ratio > 0.0 && *final_step_ratio <= 1.0) {
                return bad("final_step_ratio", *final_step_ratio, "in (0, 1]");
            }
        }
        Objective::Pcf { step, .. } | Objective::MatchPairs { step, .. } => {
            if !(step.is_finite() && *step > 0.0 && *step <= 1.0) {
                return bad("step", *step, "in (0, 1] mean spacings");
            }
        }
    }
    Ok(())
}

/// The optimizer state of one objective (for every column: the GBN kernel width is looked up
/// per column).
pub(super) enum Forces {
    Gbn { sigma: KernelWidth, step: f64, final_step_ratio: f64 },
    Pcf { forces: PairForces, step: f64 },
}

impl Forces {
    pub(super) fn new(objective: &Objective) -> Result<Forces, BakeError> {
        Ok(match objective {
            &Objective::Gbn { ref sigma, step, final_step_ratio } => {
                Forces::Gbn { sigma: sigma.clone(), step, final_step_ratio }
            }
            Objective::Pcf { target, cutoff, step } => {
                Forces::Pcf { forces: PairForces::new(target, *cutoff)?, step: *step }
            }
            Objective::MatchPairs { s, g, cutoff, step } => {
                Forces::Pcf { forces: PairForces::from_pair_correlation(s, g, *cutoff)?, step: *step }
            }
        })
    }

    /// Forces at `points` (torus units, mean spacing `spacing`) of rank-range column
    /// `column`, g counted around `mask`.
    pub(super) fn compute(
        &self,
        column: usize,
        grid: &mut TorusGrid,
        points: &[DVec2],
        spacing: f64,
        mask: &[bool],
        out: &mut Vec<DVec2>,
    ) {
        match self {
            Forces::Gbn { sigma, .. } => {
                let sigma = sigma.at(column) * spacing;
                grid.rebuild(points, KERNEL_CUTOFF_SIGMAS * sigma);
                gbn_forces(grid, sigma, out);
            }
            Forces::Pcf { forces, .. } => {
                grid.rebuild(points, forces.cutoff() * spacing);
                forces.forces(grid, spacing, mask, 0, out);
            }
        }
    }

    /// The factor turning iteration `t`'s mean slot forces into moves (torus units) in
    /// column `column`, given the RMS force over the counted points.
    pub(super) fn step(&self, column: usize, t: usize, iterations: usize, spacing: f64, rms: f64) -> f64 {
        match *self {
            Forces::Gbn { ref sigma, step, final_step_ratio } => {
                GbnParams { iterations, sigma_factor: sigma.at(column), step, final_step_ratio }.step_at(t)
            }
            Forces::Pcf { step, .. } => {
                if rms > 0.0 && rms.is_finite() {
                    (1.0 - t as f64 / iterations as f64) * step * spacing / rms
                } else {
                    0.0
                }
            }
        }
    }
}

/// The fractions f of the fractional rank ranges c − 1 + f that [`BakeParams::between`] = `k`
/// optimizes with column c: k/(K + 1) for k = 1 … K, and with [`Transition::Upper`] also
/// [`UPPER_FIRST_FRACTION`], just above c − 1. Upper samples every ρ ∈ (c − 1, c] from column
/// c alone, so near c − 1 that column stands without its last rank in nearly every parent,
/// a configuration the others leave unoptimized (measured with the shipped `blue`, which no
/// bake thinned: P_low 0.21 at ρ = 1⁺, 0.15 at 4⁺).
pub fn fractional_ranges(between: u32, transition: Transition) -> Vec<f64> {
    let first = (transition == Transition::Upper && between > 0).then_some(UPPER_FIRST_FRACTION);
    first.into_iter().chain((1..=between).map(|k| f64::from(k) / f64::from(between + 1))).collect()
}

/// The fraction just above a whole rank range that [`fractional_ranges`] adds for
/// [`Transition::Upper`]: below every parent's dither (the smallest is 1/(2λ) ≥ 0.008 for
/// λ ≤ 61), so no parent emits the column's last rank there.
pub const UPPER_FIRST_FRACTION: f64 = 1e-6;

/// The children of parent `p` of `window` that the sampler emits for a uniform density at the
/// fractional rank range `rho` ∈ (`column` − 1, `column`) with `transition`, in rank order:
/// child i iff i + u < ρ, u the parent's [`dither`] (ALGORITHM.md §7), at its offset by
/// [`between_columns`] (at the parent's [`Transition::column`]) from the column below
/// (`lower`, rows × (column − 1)) and this one (`own`, rows × column). `emit(i, offset,
/// weight)` gets each with the weight of its entry in `own` in its offset (∂offset/∂own: the
/// interpolation fraction, or 1).
pub(super) fn fractional_children(
    window: &Window,
    p: usize,
    column: usize,
    (rho, transition): (f64, Transition),
    (lower, own): (&[DVec2], &[DVec2]),
    mut emit: impl FnMut(usize, DVec2, f64),
) {
    let (row, below) = (window.row(p), column - 1);
    let u = dither(window.rank(p), window.lambda());
    let at = transition.column(rho, u);
    let frac = at - below as f64;
    for i in (0..column).take_while(|&i| i as f64 + u < rho) {
        let offset = between_columns(at, i as u32, |c| {
            if c as usize == column { own[row * column + i] } else { lower[row * below + i] }
        });
        emit(i, offset, if i < below { frac } else { 1.0 });
    }
}

/// Window units → the optimizer's torus for the first `column` ranks of `window`: (lo, scale),
/// a point p mapping to (p − lo)·scale + 0.1. The children's bounding box, widened by ten
/// column-1 spacings for the offsets, fits [0.1, 0.9]², so no interaction wraps around.
pub(super) fn torus_frame(window: &Window, column: usize) -> (DVec2, f64) {
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in 0..window.len() {
        for i in 0..column {
            lo = lo.min(window.child(p, i));
            hi = hi.max(window.child(p, i));
        }
    }
    let pad = 10.0 * window.spacing(1);
    lo -= DVec2::splat(pad);
    (lo, 0.8 / ((hi - lo).max_element() + pad))
}

/// What the lattice guard of one column reads.
#[derive(Clone, Copy)]
struct Guarded<'a> {
    /// Per slot (rows × column, row-major): the share of the tiling's parents that read its
    /// row ([`KeyDesign::row_frequencies`]).
    shares: &'a [f64],
    /// The guard's classes, keyed by slot (from a window of
    /// [`BakeParams::lattice_class_parents`] parents).
    classes: &'a [Class],
    /// The spectrum (f/√n, power) the targets are relative to, when they are
    /// ([`BakeParams::lattice_relative`]).
    reference: Option<(&'a [f64], &'a [f64])>,
}

/// The lattice guards of `column` ([`super::lattice_guard`]): the column's own, and when
/// `halfway` the one halfway to the column below, where the sampler interpolates (the last
/// rank emitted by half the parents, so half its share). Their classes are
/// `guarded.classes`, their band and lattice come from `window` (window units), and their
/// powers are per `counted` points, the bake window's.
fn lattice_guards(
    guarded: Guarded,
    window: &Window,
    column: usize,
    params: &BakeParams,
    counted: f64,
    halfway: bool,
) -> Result<(LatticeGuard, Option<LatticeGuard>), BakeError> {
    let spacing = window.spacing(column);
    // The reciprocal lattice of the hexes `lattice_generations` levels up contains those of
    // every level below it (their lattices contain its lattice), so watching it watches all.
    let watched = [WatchedLattice {
        basis: window.hex_lattice(params.lattice_generations).map_err(TraverseError::from)?,
        k_lo: LATTICE_K_LO_OVER_SQRT_N / spacing,
        k_hi: LATTICE_K_HI_OVER_SQRT_N / spacing,
    }];
    let guard = |shares: &[f64]| {
        let weights = ClassWeights::Shares { shares, points: counted };
        let mut guard = LatticeGuard::from_classes(&watched, guarded.classes, weights, params.lattice_target);
        if let Some((f, power)) = guarded.reference {
            let last = power.last().copied().unwrap_or(1.0);
            guard.set_target(|g| {
                params.lattice_target * interpolate(f, power, g.length() * spacing, last).max(RELATIVE_FLOOR)
            });
        }
        guard.set_step_fraction(params.lattice_step);
        guard
    };
    let own = guard(guarded.shares);
    let halfway = halfway.then(|| {
        let shares: Vec<f64> = guarded
            .shares
            .iter()
            .enumerate()
            .map(|(s, f)| f * if s % column == column - 1 { 0.5 } else { 1.0 })
            .collect();
        guard(&shares)
    });
    Ok((own, halfway))
}

/// Tied descent of one column's offsets (`offsets`: rows × column, row-major), each kept
/// within `space.1` per axis of its start `space.0[slot]` (the stored range).
/// `guarded`: Some exactly when the lattice guard is on (`params.lattice_generations`
/// positive), with its classes' window and weights. `lower`: the offsets of the column below
/// (rows × (column − 1)) when the lattice guard (halfway to it, where the sampler
/// interpolates, [`crate::sampling::between_columns`]) or [`BakeParams::between`] reads
/// them; None for column 1.
#[allow(clippy::too_many_arguments)]
fn optimize_column(
    window: &Window,
    column: usize,
    forces_of: &Forces,
    params: &BakeParams,
    guarded: Option<Guarded>,
    lower: Option<&[DVec2]>,
    offsets: &mut [DVec2],
    (starts, reach): (&[DVec2], f64),
    cancel: &AtomicBool,
    mut tick: impl FnMut(),
) -> Result<(), BakeError> {
    let parents = window.len();
    let n = parents * column;
    let (lo, scale) = torus_frame(window, column);
    let spacing = window.spacing(column) * scale;
    let mask: Vec<bool> = (0..n).map(|i| window.is_inner(i / column)).collect();
    let mut points = vec![DVec2::ZERO; n];
    let mut forces = Vec::with_capacity(n);
    let mut grid = TorusGrid::new();
    let mut sum = vec![DVec2::ZERO; offsets.len()];
    // Per slot: the window's counted points that read it (the same at every iteration).
    let mut count = vec![0u32; offsets.len()];
    for p in (0..parents).filter(|&p| window.is_inner(p)) {
        (0..column).for_each(|i| count[window.row(p) * column + i] += 1);
    }
    let mut guard = PeakGuard::new();
    let counted = mask.iter().filter(|m| **m).count() as f64;
    let mut lattice_guards = match guarded {
        Some(guarded) => {
            let halfway = lower.is_some() && params.lattice_halfway && params.transition == Transition::Blend;
            Some(lattice_guards(guarded, window, column, params, counted, halfway)?)
        }
        None => None,
    };
    if let Some((own, halfway)) = &mut lattice_guards {
        // Held: the slots the window counts too rarely to move them.
        let held = |s: usize| count[s] < params.min_count.max(1);
        own.hold(held);
        if let Some(halfway) = halfway {
            halfway.hold(held);
        }
    }
    // The guards' moves (window units) and the offsets halfway to the column below.
    let mut lattice_moves = vec![DVec2::ZERO; if guarded.is_some() { offsets.len() } else { 0 }];
    let mut halfway_offsets = vec![DVec2::ZERO; if guarded.is_some() { offsets.len() } else { 0 }];
    let mut halfway_moves = vec![DVec2::ZERO; if guarded.is_some() { offsets.len() } else { 0 }];
    // Window units → the torus.
    let to_torus =
        |p: usize, i: usize, offset: DVec2| (window.child(p, i) + offset - lo) * scale + DVec2::splat(0.1);
    let mut guard_moves = vec![DVec2::ZERO; offsets.len()];
    // The fractional rank ranges below + k/(K + 1) (BakeParams::between), and their scratch:
    // points, (slot, weight of this column's entry in the point), interior flags, forces.
    let fractions: Vec<f64> = match lower {
        Some(_) => fractional_ranges(params.between, params.transition),
        None => Vec::new(),
    };
    // Each fractional range's weight, and the sum of all weights (the integer range's is 1).
    let each = params.between_weight / fractions.len().max(1) as f64;
    let weights = if fractions.is_empty() { 1.0 } else { 1.0 + params.between_weight };
    let (mut between_points, mut between_slots, mut between_mask, mut between_forces) =
        (Vec::new(), Vec::<(usize, f64)>::new(), Vec::new(), Vec::new());
    let slot_of = |i: usize| window.row(i / column) * column + i % column;
    for t in 0..params.iterations {
        if cancel.load(Ordering::Relaxed) {
            return Err(BakeError::Cancelled);
        }
        for p in 0..parents {
            let row = window.row(p);
            for i in 0..column {
                points[p * column + i] = to_torus(p, i, offsets[row * column + i]);
            }
        }
        let check = params.peak_check_every > 0 && t % params.peak_check_every == 0;
        if check {
            guard.detect(&points, &mask);
        }
        guard_moves.fill(DVec2::ZERO);
        if params.peak_check_every > 0 {
            guard.suppress(&points, &mask, slot_of, &mut guard_moves, check);
        }
        if let Some((own, halfway)) = &mut lattice_guards {
            lattice_moves.fill(DVec2::ZERO);
            own.suppress(offsets, &mut lattice_moves);
            if let (Some(halfway), Some(lower)) = (halfway, lower) {
                // Ranks < column − 1 at the mean of the two columns' offsets (half of a move
                // of this column's entry moves them), the last rank as in this column.
                let below = column - 1;
                for (s, h) in halfway_offsets.iter_mut().enumerate() {
                    let (row, i) = (s / column, s % column);
                    *h = if i < below { 0.5 * (offsets[s] + lower[row * below + i]) } else { offsets[s] };
                }
                halfway_moves.fill(DVec2::ZERO);
                halfway.suppress(&halfway_offsets, &mut halfway_moves);
                for (s, (m, h)) in lattice_moves.iter_mut().zip(&halfway_moves).enumerate() {
                    *m += if s % column < below { 2.0 * *h } else { *h };
                }
            }
        }
        forces_of.compute(column, &mut grid, &points, spacing, &mask, &mut forces);
        sum.fill(DVec2::ZERO);
        let mut squares = 0.0;
        for p in (0..parents).filter(|&p| window.is_inner(p)) {
            let row = window.row(p);
            for i in 0..column {
                let f = forces[p * column + i];
                sum[row * column + i] += f;
                squares += f.length_squared();
            }
        }
        // Rank range below + f: the ranks under the column below at offsets interpolated
        // between the two columns (this column's entry weighs f in them), the last rank where
        // the parent's dither passes the threshold (as the sampler's uniform case emits).
        if let Some(lower) = lower {
            let below = column - 1;
            for &f in &fractions {
                between_points.clear();
                between_slots.clear();
                between_mask.clear();
                let rho = below as f64 + f;
                for p in 0..parents {
                    fractional_children(
                        window,
                        p,
                        column,
                        (rho, params.transition),
                        (lower, offsets),
                        |i, offset, weight| {
                            between_points.push(to_torus(p, i, offset));
                            between_slots.push((window.row(p) * column + i, weight));
                            between_mask.push(window.is_inner(p));
                        },
                    );
                }
                let at = window.spacing_at(rho) * scale;
                forces_of.compute(column, &mut grid, &between_points, at, &between_mask, &mut between_forces);
                for ((&(slot, weight), &force), &inner) in
                    between_slots.iter().zip(&between_forces).zip(&between_mask)
                {
                    if inner {
                        sum[slot] += (each * weight) * force;
                    }
                }
            }
        }
        let rms = (squares / counted.max(1.0)).sqrt();
        // Moves in torus units, turned into window units below; a slot moves by its mean
        // force over its points and the weighted configurations.
        let s = forces_of.step(column, t, params.iterations, spacing, rms);
        // The lattice guard moves only the slots the window shows, as the forces do: its
        // classes come from a larger window, so the rows the window does not show count in its
        // sums, but nothing would hold their local spectrum if it moved them (column 16 at
        // target 1.5: N = 4096 P_low 0.036 when it did, 0.021 when not).
        let guarding = !lattice_moves.is_empty();
        for (slot, ((((o, &f), &c), &start), &g)) in
            offsets.iter_mut().zip(&sum).zip(&count).zip(starts).zip(&guard_moves).enumerate()
        {
            if c >= params.min_count.max(1) {
                let moved = *o + (f * (s / (f64::from(c) * weights)) + g) / scale - start;
                let moved = if guarding { moved + lattice_moves[slot] } else { moved };
                *o = start + moved.clamp(DVec2::splat(-reach), DVec2::splat(reach));
            }
        }
        tick();
    }
    Ok(())
}

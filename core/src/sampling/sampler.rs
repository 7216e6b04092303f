//! The runtime sampler: depth-first descent of one root's tile tree with rank thresholds
//! (ALGORITHM.md §7), for any [`Density`] and any [`OffsetTable`].
//!
//! # The rule
//!
//! All quantities are in unit-square coordinates (the point-file convention, y up; a density's
//! domain lies inside the unit square). The density f is scaled by s so that s·∫f over the
//! region is the requested count ([`Amount`]); for a tile T of level k and area a_k, f is
//! evaluated at the centroids c_j of its λ children, giving ρ_j = s·f(c_j)·a_k (the expected
//! count in T if f were f(c_j) throughout) and ρ_T = mean_j ρ_j.
//!
//! - **Descend** when s·a_k·max f ≥ λ, the maximum an upper bound over the disc holding the
//!   centroids of all T's descendants (with a table, that disc's box mapped onto the domain,
//!   see the edge below), from the density's max-mip (conservative: a tile whose children
//!   all fall short of λ may still descend, and its children then emit with ρ < 1 dithered
//!   by their rank, which gives nearly the same points); and level k + 2 is supported. T's children are visited
//!   in rank order.
//! - Otherwise **emit** children of T, with u = (rank(T) + ½)/λ dithering the fractional part
//!   across siblings ([`Threshold`]; the authors use rank(T)/λ, whose u = 0 makes a tile just
//!   past a level transition emit two children instead of one, a 1/λ jump in the count):
//!   - [`Threshold::ParentMean`] (the authors'): the first ⌈ρ_T − u⌉ children of positive
//!     density, in rank order (children where f = 0 are skipped, not counted);
//!   - [`Threshold::ChildPoint`]: every child j with j + u < ρ_j (each child compares its own
//!     density with its rank, like an ordered-dither threshold map);
//!   - [`Threshold::ParentArea`]: as the authors', ρ_T from the density's area mean over a
//!     square of T's area (sum pyramid) instead of point samples.
//!
//!   Measured (density error ratio, METRICS.md §4, 10⁵ points, mean of 3 roots, centroid
//!   table): camera 0.289 / 0.312 / 0.295, coffee 0.269 / 0.289 / 0.266 for the three rules
//!   (parent-area: 0.386 and 0.400 before the domain's edge was extended, below: its children
//!   outside the domain were skipped and later ranks emitted in their place, crowding the
//!   edge). The authors' rule is the default: best on camera, within 0.003 on coffee, and it
//!   needs no area pyramid.
//!
//!   An emitted child sits at c_j + offset(T's key, column, j) ([`OffsetTable`]), the offset
//!   interpolated between columns ⌊ρ⌋ and ⌈ρ⌉ (ρ = ρ_T or ρ_j, clamped to 1..=λ; a rank that
//!   only column ⌈ρ⌉ holds takes that column's offset); it is kept if it lies in the region
//!   and f > 0 there (read again only if [`Density::min_over`] of the tile's bounds disc does
//!   not already prove it; a uniform density is positive exactly on its domain, so there it is
//!   a domain test).
//! - **The domain's edge, with a table**: a child centroid outside the density's domain reads
//!   f at the nearest point of the domain (edge extension) for its threshold, and is kept only
//!   if its offset moved it into the region. So children moved in across the edge balance
//!   those moved out, and the edge is not depleted (a band half a spacing wide held 9 % fewer
//!   samples than the interior without this, at 10⁵ points of the unit square through
//!   `blue`), nor is the count short (which at 10⁴ points took a second walk). Without a
//!   table (no offsets) f outside the domain is 0, as everywhere.
//! - **Skip** a child tile whose bounds disc (all its descendants' centroids, plus the table's
//!   largest offset) misses the region, or whose density bound s·max f·a is ≤ its u (no child
//!   of it can pass its threshold then, and it cannot descend). Thresholds read f at
//!   centroids, before any offset moves a sample, so that bound is over the centroid disc
//!   alone: the offset margin (up to about one column-1 spacing, as wide as the tile) is for
//!   the region test only. With the margin in the density bound too, tiles descended where no
//!   child reached λ: at 10⁶ points of `chelsea.png` (one thread, `valgrind --tool=callgrind`
//!   instruction counts of the sampler) 1 054 M instructions without a table and 1 591 M with
//!   `blue` before, 781 M and 894 M after, the same density error.
//!
//! # Determinism and threads
//!
//! A sequential pre-pass expands the tree breadth-wise (in rank order) into at least
//! [`TASKS`] subtrees, a number that does not depend on the thread count; rayon walks the
//! subtrees and their samples are concatenated in task order (on one thread the tasks are
//! walked in order straight into the output). The output is therefore the depth-first order
//! of the whole tree, identical for every thread count.
//!
//! # Cost
//!
//! O(output + tiles entered); one explicit stack per task (O(λ·depth)); no allocation per
//! sample beyond the output vectors.

use rayon::prelude::*;

use super::offsets::{OffsetTable, ParentKey, complex_mul, interpolated_offset};
use super::transition::Transition;
use crate::DVec2;
use crate::density::Density;
use crate::density::Rect as DensityRect;
use crate::lattice::{LatticeError, LevelFrame};
use crate::points::Domain;
use crate::tiling::{
    Root, RuleLibrary, ShapeBounds, ShapeId, Tile, TraverseError,
    traverse::{ROOT_SIDE, Rect, unit_from_level0},
};

/// Number of subtrees the pre-pass aims for before the parallel walk (a constant, so the
/// split, and with it the output order, is the same whatever the thread count).
pub const TASKS: usize = 256;

/// Relative count error above which [`Amount::Count`] recalibrates the scale and walks again.
pub const COUNT_TOLERANCE: f64 = 0.004;

/// Most extra walks [`Amount::Count`] makes to bring the count within [`COUNT_TOLERANCE`]
/// (each rescales s by N/count; the count is a step function of s, so it may stop short).
pub const MAX_CALIBRATIONS: u32 = 3;

/// Largest requested count: about 2·10⁹ points (48 GiB of samples; the CLI refuses far less).
pub const MAX_COUNT: usize = 1 << 31;

/// How many samples are wanted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Amount {
    /// About this many samples in the region: s = N / ∫_region f.
    Count(usize),
    /// An explicit scale: s·f samples per unit area of the unit square (f as the density
    /// returns it). Lets a viewport show exactly the samples of a larger sampling.
    Scale(f64),
}

/// The emission rule of a tile that does not descend (see the [module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Threshold {
    /// The authors' rule: ρ_T from the mean over the children, first ⌈ρ_T − u⌉ children.
    #[default]
    ParentMean,
    /// Each child against its own density: j + u < ρ_j.
    ChildPoint,
    /// As [`Threshold::ParentMean`], with ρ_T = s·a_k·(mean of f over the square of area a_k
    /// centred on T's centroid, from the density's sum pyramid) instead of point samples.
    ParentArea,
}

/// One sampling request.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Request {
    /// The count or scale.
    pub amount: Amount,
    /// The region sampled, in unit-square coordinates (None: the density's whole domain).
    /// With [`Amount::Count`] the count is for this region.
    pub region: Option<Rect>,
    /// The emission rule.
    pub threshold: Threshold,
    /// How a parent's children move between two columns of the offset table (None: the
    /// table's own, [`OffsetTable::transition`]).
    pub transition: Option<Transition>,
    /// The seed choosing the root's shape ([`Root::from_seed`]).
    pub seed: u64,
    /// The deepest level a sample may have (≥ 1; None: the tiling's deepest,
    /// [`Sampler::deepest_level`]; a deeper limit is that one). A tile whose children would
    /// have to descend past it emits them instead, so the density saturates at λ samples per
    /// tile of the level above (counted in [`SampleStats::saturated`]).
    pub max_level: Option<u32>,
}

impl Request {
    /// About `count` samples of the whole domain, default rule, seed 1, no level limit.
    pub fn count(count: usize) -> Request {
        Request {
            amount: Amount::Count(count),
            region: None,
            threshold: Threshold::default(),
            transition: None,
            seed: 1,
            max_level: None,
        }
    }

    /// The transition a sampling of this request through `offsets` uses: the request's, else
    /// the table's own ([`OffsetTable::transition`]).
    pub fn transition_with<O: OffsetTable + ?Sized>(&self, offsets: &O) -> Transition {
        self.transition.unwrap_or_else(|| offsets.transition())
    }
}

/// One sample. 24 bytes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Position in unit-square coordinates (y up).
    pub position: DVec2,
    /// Half the local mean spacing, 1/(2·√(s·f)) with f at the sample's tile centroid (the
    /// density that decided its emission, read before the offset moved it), in unit-square
    /// units: the radius of touching discs at this density.
    pub radius: f32,
    /// Level of the tile it is the sample of.
    pub level: u8,
    /// Its rank in its parent.
    pub rank: u8,
}

/// Counters of the last walk of a sampling (summed over tasks, so independent of the thread
/// count).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SampleStats {
    /// Tiles whose children were evaluated.
    pub tiles: u64,
    /// Tiles that emitted (did not descend).
    pub emitting: u64,
    /// Child tiles skipped because their bounds miss the region.
    pub culled_region: u64,
    /// Child tiles skipped because their density bound cannot pass their threshold.
    pub culled_density: u64,
    /// Tiles that would have descended but sat at the deepest supported level.
    pub saturated: u64,
    /// Subtrees walked in parallel (last walk).
    pub tasks: u64,
    /// Walks made (1, or more when [`Amount::Count`] recalibrated the scale).
    pub passes: u32,
}

impl SampleStats {
    fn add(&mut self, o: &SampleStats) {
        self.tiles += o.tiles;
        self.emitting += o.emitting;
        self.culled_region += o.culled_region;
        self.culled_density += o.culled_density;
        self.saturated += o.saturated;
    }
}

/// The result of [`Sampler::sample`]: the samples and their summary.
#[derive(Clone, Debug, PartialEq)]
pub struct Sampling {
    /// The samples, in depth-first order.
    pub samples: Vec<Sample>,
    /// Scale, expected count, bound, counters.
    pub summary: SampleSummary,
}

/// Reusable memory of [`Sampler::sample_into`]: the samples of the last call, and one buffer
/// per subtree.
#[derive(Clone, Debug, Default)]
pub struct SampleBuffers {
    /// The samples of the last call, in depth-first order.
    pub samples: Vec<Sample>,
    parts: Vec<Vec<Sample>>,
}

/// What a sampling used and counted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleSummary {
    /// The scale s used: s·f samples per unit area (f as the density returns it).
    pub scale: f64,
    /// s·∫_region f: the expected count.
    pub expected: f64,
    /// An upper bound of f over the region (0: nothing to sample).
    pub max_density: f64,
    /// The counters.
    pub stats: SampleStats,
}

/// Errors of [`Sampler::sample`]; each names the offending value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SampleError {
    /// A count of 0.
    #[error("a sample count of 0 was requested; at least 1 point is needed")]
    ZeroCount,
    /// A count beyond [`MAX_COUNT`].
    #[error("{count} samples requested; at most {MAX_COUNT} are supported ({} GiB of samples)", (MAX_COUNT * 24) >> 30)]
    CountTooLarge {
        /// The count.
        count: usize,
    },
    /// A scale that is not finite and positive.
    #[error("scale {scale} is not a finite positive number of samples per unit area")]
    BadScale {
        /// The scale.
        scale: f64,
    },
    /// A density whose bound or integral is not finite (NaN or infinite values).
    #[error("the density is not finite over the region (maximum {max}, integral {integral})")]
    NotFinite {
        /// Its bound over the region.
        max: f64,
        /// Its integral over the region.
        integral: f64,
    },
    /// A level limit of 0 (samples start at level 1).
    #[error("level limit 0: samples are at level 1 or deeper (the root is level 0)")]
    ZeroMaxLevel,
    /// The region does not meet the density's domain.
    #[error("the region [{x0}, {x1}] × [{y0}, {y1}] does not meet the density's domain")]
    OutsideDomain {
        /// Lower x.
        x0: f64,
        /// Lower y.
        y0: f64,
        /// Upper x.
        x1: f64,
        /// Upper y.
        y1: f64,
    },
    /// An error of the tiling layer.
    #[error(transparent)]
    Traverse(#[from] TraverseError),
}

impl From<LatticeError> for SampleError {
    fn from(e: LatticeError) -> Self {
        SampleError::Traverse(e.into())
    }
}

impl<D: ?Sized, O: ?Sized> Ctx<'_, D, O> {
    /// f·norm, multiplied one power of two at a time (their product may overflow).
    #[inline]
    fn normalize(&self, f: f64) -> f64 {
        f * self.norm[0] * self.norm[1]
    }
}

impl<D: Density + ?Sized, O: ?Sized> Ctx<'_, D, O> {
    /// The normalized f deciding whether the child at centroid `c` is emitted: at `c`, or, with
    /// [`Ctx::extend_edges`], at the domain's point nearest `c`.
    #[inline(always)]
    fn child_density(&self, c: DVec2) -> f64 {
        let at = if self.extend_edges { self.onto_domain(c) } else { c };
        self.normalize(self.density.value(at))
    }
}

impl<D: ?Sized, O: ?Sized> Ctx<'_, D, O> {
    /// [`Domain::clamp`] of `c`, from the precomputed [`Ctx::far_corner`] (no `next_down`
    /// per call; `c` is finite).
    #[inline(always)]
    fn onto_domain(&self, c: DVec2) -> DVec2 {
        c.max(DVec2::ZERO).min(self.far_corner)
    }

    /// The box whose density maximum bounds the thresholds of every child centroid in the
    /// disc (`centre`, `radius`): its bounding box, and with [`Ctx::extend_edges`] that box's
    /// [`Ctx::onto_domain`] image (the points such a centroid reads f at).
    #[inline]
    fn threshold_box(&self, centre: DVec2, radius: f64) -> DensityRect {
        let r = DensityRect::around(centre, radius);
        if self.extend_edges {
            DensityRect { min: self.onto_domain(r.min), max: self.onto_domain(r.max) }
        } else {
            r
        }
    }
}

/// Per-level constants, unit-square units.
#[derive(Clone, Copy, Debug)]
struct LevelConsts {
    frame: LevelFrame,
    /// α^{-k}/ROOT_SIDE: level-k lattice vector → unit-square vector (complex product).
    to_unit: DVec2,
    /// Area of one level-k tile.
    area: f64,
    /// Length of one level-k lattice unit.
    unit: f64,
}

/// One tile to enter.
#[derive(Clone, Copy, Debug)]
struct Entry {
    tile: Tile,
    rank: u32,
    /// Shape of the tile's parent (the root's own shape for the root): part of the offset key.
    parent_shape: ShapeId,
    /// Upper bound of the normalized density over the tile's bounds disc.
    bound: f64,
}

/// The sampler of one rule library: precomputed child geometry and level constants, shared
/// by every request (cheap to keep; milliseconds to build).
#[derive(Debug)]
pub struct Sampler<'a> {
    library: &'a RuleLibrary,
    lambda: usize,
    max_level: u32,
    /// Per shape × rank: child centroid relative to α·(parent reference), child-level units.
    child_centroid: Vec<DVec2>,
    /// Per shape: bounds radius around the centroid, own-level units.
    radius: Vec<f64>,
    /// Per shape: centroid relative to the reference hex, own-level units.
    centroid: Vec<DVec2>,
    levels: Vec<LevelConsts>,
}

/// Read-only state of one request, shared by the tasks.
struct Ctx<'r, D: ?Sized, O: ?Sized> {
    density: &'r D,
    offsets: &'r O,
    region: Rect,
    threshold: Threshold,
    transition: Transition,
    /// Normalized scale per density unit: ρ = f·norm[0]·norm[1]·s·area (norm: powers of two
    /// that bring the density's maximum to [1, 2), so subnormal densities stay exact).
    norm: [f64; 2],
    scale: f64,
    /// Region margin for offsets: the table's largest offset, child-level units.
    max_offset: f64,
    /// The density's domain, and whether a child centroid outside it reads f at its edge
    /// (with a table: see the [module docs](self)).
    domain: Domain,
    extend_edges: bool,
    /// The normalized f every child reads when the density is uniform and children outside
    /// the domain read its edge ([`Ctx::extend_edges`]): no density read per child.
    uniform_child: Option<f64>,
    /// Whether the density is positive all over its domain (its minimum there, > 0): then a
    /// moved sample is kept exactly when it lies in the domain, with no density read.
    positive_domain: bool,
    /// The domain's far corner (width, height), each coordinate one step below its edge: the
    /// largest point [`Domain::clamp`] gives.
    far_corner: DVec2,
    /// The deepest level of a sample: the request's limit within the tiling's.
    deepest: u32,
}

impl<'a> Sampler<'a> {
    /// The sampler of `library`.
    pub fn new(library: &'a RuleLibrary) -> Result<Sampler<'a>, SampleError> {
        let bounds = ShapeBounds::new(library);
        let sub = library.subdivision();
        let lambda = sub.lambda() as usize;
        let shapes = library.shapes();
        let m = shapes.polyhexes().cell_count() as f64;
        let mut child_centroid = Vec::with_capacity(shapes.len() * lambda);
        for rule in library.rules() {
            for c in rule.children() {
                child_centroid.push(c.reference.center() + bounds.centroid_offset(c.shape));
            }
        }
        let ids: Vec<ShapeId> = library.rules().iter().map(|r| r.shape()).collect();
        let radius = ids.iter().map(|&s| bounds.radius(s)).collect();
        let centroid = ids.iter().map(|&s| bounds.centroid_offset(s)).collect();
        let max_level = sub.max_level();
        let levels = (0..=max_level)
            .map(|k| {
                let frame = sub.level_frame(k)?;
                Ok(LevelConsts {
                    frame,
                    to_unit: frame.inverse() / ROOT_SIDE,
                    area: m * 3f64.sqrt()
                        / 2.0
                        / f64::from(sub.lambda()).powi(k as i32)
                        / (ROOT_SIDE * ROOT_SIDE),
                    unit: frame.scale() / ROOT_SIDE,
                })
            })
            .collect::<Result<Vec<_>, LatticeError>>()?;
        Ok(Sampler { library, lambda, max_level, child_centroid, radius, centroid, levels })
    }

    /// The library.
    pub fn library(&self) -> &'a RuleLibrary {
        self.library
    }

    /// The deepest level a sample can have (the library's lattice depth): the level limit
    /// of a [`Request`] without one.
    pub fn deepest_level(&self) -> u32 {
        self.max_level
    }

    /// Samples `density` as `request` asks, offsets from `offsets`, into fresh buffers. A
    /// density that is zero over the region gives an empty sampling (not an error).
    pub fn sample<D, O>(&self, density: &D, offsets: &O, request: &Request) -> Result<Sampling, SampleError>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let mut buffers = SampleBuffers::default();
        let summary = self.sample_into(density, offsets, request, &mut buffers)?;
        Ok(Sampling { samples: buffers.samples, summary })
    }

    /// [`Sampler::sample`] into reused buffers: `buffers.samples` is replaced by the samples;
    /// the memory of earlier calls is reused (no page faults or reallocation in steady state,
    /// which is what interactive resampling and benchmarks want).
    pub fn sample_into<D, O>(
        &self,
        density: &D,
        offsets: &O,
        request: &Request,
        buffers: &mut SampleBuffers,
    ) -> Result<SampleSummary, SampleError>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        buffers.samples.clear();
        let domain = density.domain();
        let domain_rect = Rect::new(DVec2::ZERO, DVec2::new(domain.width, domain.height).min(DVec2::ONE))?;
        let wanted = request.region.unwrap_or(domain_rect);
        let (lo, hi) = (wanted.min().max(domain_rect.min()), wanted.max().min(domain_rect.max()));
        let region = Rect::new(lo, hi).map_err(|_| SampleError::OutsideDomain {
            x0: wanted.min().x,
            y0: wanted.min().y,
            x1: wanted.max().x,
            y1: wanted.max().y,
        })?;
        let drect = DensityRect::new(region.min(), region.max());
        let max = density.max_over(&drect);
        let area = (hi - lo).x * (hi - lo).y;
        let mean = density.mean_over(&drect);
        let integral = mean * area;
        if !max.is_finite() || !mean.is_finite() {
            return Err(SampleError::NotFinite { max, integral });
        }
        let empty =
            SampleSummary { scale: 0.0, expected: 0.0, max_density: max, stats: SampleStats::default() };
        if let Amount::Count(n) = request.amount {
            if n == 0 {
                return Err(SampleError::ZeroCount);
            }
            if n > MAX_COUNT {
                return Err(SampleError::CountTooLarge { count: n });
            }
        }
        if let Amount::Scale(s) = request.amount {
            check_scale(s)?;
        }
        if request.max_level == Some(0) {
            return Err(SampleError::ZeroMaxLevel);
        }
        if max <= 0.0 || mean <= 0.0 {
            return Ok(empty);
        }
        // Powers of two bringing max to [1, 2): exact, and each representable.
        let e = -(max.log2().floor() as i32);
        let norm = [2f64.powi(e / 2), 2f64.powi(e - e / 2)];
        // Normalize before multiplying by the area, so a subnormal density keeps its digits.
        let normalized_integral = mean * norm[0] * norm[1] * area;
        let mut scale = match request.amount {
            Amount::Count(n) => n as f64 / normalized_integral,
            Amount::Scale(s) => s / norm[0] / norm[1],
        };
        check_scale(scale)?;
        let mut passes = 0;
        loop {
            passes += 1;
            let mut stats = self.pass(density, offsets, request, region, norm, scale, buffers)?;
            stats.passes = passes;
            let summary = SampleSummary {
                scale: scale * norm[0] * norm[1],
                expected: scale * normalized_integral,
                max_density: max,
                stats,
            };
            let Amount::Count(n) = request.amount else { return Ok(summary) };
            let got = buffers.samples.len();
            let error = got as f64 / n as f64 - 1.0;
            if error.abs() <= COUNT_TOLERANCE || passes > MAX_CALIBRATIONS || got == 0 {
                return Ok(summary);
            }
            scale *= n as f64 / got as f64;
        }
    }

    /// One walk of the tree at normalized scale `scale`, samples into `buffers.samples`.
    #[allow(clippy::too_many_arguments)]
    fn pass<D, O>(
        &self,
        density: &D,
        offsets: &O,
        request: &Request,
        region: Rect,
        norm: [f64; 2],
        scale: f64,
        buffers: &mut SampleBuffers,
    ) -> Result<SampleStats, SampleError>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        buffers.samples.clear();
        let max_offset = offsets.max_offset();
        let extend_edges = max_offset > 0.0;
        let far_corner = DVec2::new(density.domain().width.next_down(), density.domain().height.next_down());
        let ctx = Ctx {
            density,
            offsets,
            region,
            threshold: request.threshold,
            transition: request.transition_with(offsets),
            norm,
            scale,
            max_offset,
            domain: density.domain(),
            extend_edges,
            uniform_child: density.uniform_value().filter(|_| extend_edges).map(|v| v * norm[0] * norm[1]),
            far_corner,
            positive_domain: density.min_over(&DensityRect::new(DVec2::ZERO, far_corner)) > 0.0,
            deepest: request.max_level.map_or(self.max_level, |l| l.min(self.max_level)),
        };
        let root = Root::from_seed(self.library, request.seed).tile();
        let mut tasks = Vec::new();
        let mut stats = SampleStats::default();
        if let Some(entry) = self.keep(&ctx, root, 0, root.shape, &mut stats) {
            tasks.push(entry);
        }
        self.split(&ctx, &mut tasks, &mut stats)?;
        stats.tasks = tasks.len() as u64;
        if rayon::current_num_threads() == 1 {
            // One thread: the same depth-first order, written in place (no concatenation).
            for &e in &tasks {
                let mut s = SampleStats::default();
                self.walk(&ctx, e, &mut buffers.samples, &mut s)?;
                stats.add(&s);
            }
            return Ok(stats);
        }
        if buffers.parts.len() < tasks.len() {
            buffers.parts.resize_with(tasks.len(), Vec::new);
        }
        let parts = &mut buffers.parts[..tasks.len()];
        let results: Vec<Result<SampleStats, SampleError>> = tasks
            .par_iter()
            .zip(parts.par_iter_mut())
            .map(|(&e, out)| {
                out.clear();
                let mut stats = SampleStats::default();
                self.walk(&ctx, e, out, &mut stats)?;
                Ok(stats)
            })
            .collect();
        for r in results {
            stats.add(&r?);
        }
        // Concatenate in parallel: fill to length (in place, in parallel), then copy each part
        // into its own disjoint slice.
        let total = parts.iter().map(Vec::len).sum();
        let blank = Sample { position: DVec2::ZERO, radius: 0.0, level: 0, rank: 0 };
        buffers.samples.par_extend(rayon::iter::repeat_n(blank, total));
        let mut rest = &mut buffers.samples[..];
        let mut slices = Vec::with_capacity(parts.len());
        for p in parts.iter() {
            let (head, tail) = rest.split_at_mut(p.len());
            slices.push(head);
            rest = tail;
        }
        slices.into_par_iter().zip(parts.par_iter()).for_each(|(dst, src)| dst.copy_from_slice(src));
        Ok(stats)
    }

    /// Expands `tasks` in place, breadth-wise and in order, until there are at least
    /// [`TASKS`] or nothing descends. Only the culling counters of the expansion are kept
    /// (the tiles themselves are walked again by the tasks).
    fn split<D, O>(
        &self,
        ctx: &Ctx<'_, D, O>,
        tasks: &mut Vec<Entry>,
        stats: &mut SampleStats,
    ) -> Result<(), SampleError>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let mut scratch = SampleStats::default();
        while tasks.len() < TASKS {
            let mut next = Vec::with_capacity(tasks.len() * self.lambda);
            let mut expanded = false;
            for &e in tasks.iter() {
                if self.descends(ctx, &e, &mut scratch) {
                    expanded = true;
                    self.push_children(ctx, &e, &mut next, stats)?;
                    stats.tiles += 1;
                } else {
                    next.push(e);
                }
            }
            *tasks = next;
            if !expanded {
                break;
            }
        }
        Ok(())
    }

    /// Walks the subtree of `start`, appending its samples in depth-first order.
    fn walk<D, O>(
        &self,
        ctx: &Ctx<'_, D, O>,
        start: Entry,
        out: &mut Vec<Sample>,
        stats: &mut SampleStats,
    ) -> Result<(), SampleError>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let mut stack = vec![start];
        let mut values = vec![0.0; self.lambda];
        let mut offsets = vec![DVec2::ZERO; self.lambda];
        let mut picks = vec![(0, 0.0); self.lambda];
        while let Some(e) = stack.pop() {
            stats.tiles += 1;
            if self.descends(ctx, &e, stats) {
                let from = stack.len();
                self.push_children(ctx, &e, &mut stack, stats)?;
                stack[from..].reverse();
            } else {
                stats.emitting += 1;
                self.emit(ctx, &e, (&mut values, &mut offsets, &mut picks), out);
            }
        }
        Ok(())
    }

    /// Unit-square position of `e`'s reference hex. Computed twice per tile (when it is kept
    /// and when it emits) on purpose: storing it in the stack entry measured slower (a larger
    /// entry costs more than one complex product).
    #[inline]
    fn reference_unit(&self, tile: &Tile) -> DVec2 {
        unit_from_level0(self.levels[tile.level as usize].frame.level0_from_cell(tile.reference))
    }

    /// Whether `e` descends: its density bound reaches λ samples and level k + 2 exists
    /// (a tile that would descend past the deepest level of the request emits instead,
    /// counted as saturated).
    #[inline]
    fn descends<D, O>(&self, ctx: &Ctx<'_, D, O>, e: &Entry, stats: &mut SampleStats) -> bool
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let k = e.tile.level as usize;
        let wants = e.bound * ctx.scale * self.levels[k].area >= self.lambda as f64;
        if wants && k + 2 > ctx.deepest as usize {
            stats.saturated += 1;
            return false;
        }
        wants
    }

    /// Pushes the kept children of `e` in rank order.
    fn push_children<D, O>(
        &self,
        ctx: &Ctx<'_, D, O>,
        e: &Entry,
        out: &mut Vec<Entry>,
        stats: &mut SampleStats,
    ) -> Result<(), SampleError>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let children = self.library.children(&e.tile).map_err(TraverseError::from)?;
        for (rank, child) in children.enumerate() {
            if let Some(entry) = self.keep(ctx, child, rank as u32, e.tile.shape, stats) {
                out.push(entry);
            }
        }
        Ok(())
    }

    /// The entry of `tile` (rank `rank`) if it can produce a sample: its bounds meet the
    /// region and its density bound passes its threshold (see the [module docs](self)).
    #[inline]
    fn keep<D, O>(
        &self,
        ctx: &Ctx<'_, D, O>,
        tile: Tile,
        rank: u32,
        parent_shape: ShapeId,
        stats: &mut SampleStats,
    ) -> Option<Entry>
    where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let lv = &self.levels[tile.level as usize];
        let (centre, reach) = self.centroid_disc(&tile, self.reference_unit(&tile));
        if !ctx.region.meets_disc(centre, reach + self.offset_margin(ctx, &tile)) {
            stats.culled_region += 1;
            return None;
        }
        // Thresholds read f at centroids (offsets move samples after the decision), so the
        // bound is over the centroid disc alone: a box enlarged by the table's largest offset
        // (about one column-1 spacing) made tiles descend where no child reached λ.
        let bound = ctx.normalize(ctx.density.max_over(&ctx.threshold_box(centre, reach)));
        let u = dither(rank, self.lambda);
        if bound * ctx.scale * lv.area <= u {
            stats.culled_density += 1;
            return None;
        }
        Some(Entry { tile, rank, parent_shape, bound })
    }

    /// The disc around `tile` (reference hex at `reference`, unit-square units) holding the
    /// centroids of all its descendants (its bounds radius): centre and radius, unit-square
    /// units.
    #[inline]
    fn centroid_disc(&self, tile: &Tile, reference: DVec2) -> (DVec2, f64) {
        let lv = &self.levels[tile.level as usize];
        let s = tile.shape.index();
        (reference + complex_mul(self.centroid[s], lv.to_unit), self.radius[s] * lv.unit)
    }

    /// How far a sample of `tile`'s subtree may lie outside its [`Sampler::centroid_disc`]:
    /// the table's largest offset at the level below, unit-square units.
    #[inline]
    fn offset_margin<D: ?Sized, O: ?Sized>(&self, ctx: &Ctx<'_, D, O>, tile: &Tile) -> f64 {
        self.levels.get(tile.level as usize + 1).map_or(0.0, |l| l.unit) * ctx.max_offset
    }

    /// The disc holding every sample of `tile` and of its descendants: the
    /// [`Sampler::centroid_disc`] widened by the [`Sampler::offset_margin`].
    #[inline]
    fn bounds_disc<D: ?Sized, O: ?Sized>(
        &self,
        ctx: &Ctx<'_, D, O>,
        tile: &Tile,
        reference: DVec2,
    ) -> (DVec2, f64) {
        let (centre, reach) = self.centroid_disc(tile, reference);
        (centre, reach + self.offset_margin(ctx, tile))
    }

    /// Emits the children of `e` that pass the threshold (`values`, `offsets`, `picks`: scratch
    /// of λ each).
    fn emit<D, O>(
        &self,
        ctx: &Ctx<'_, D, O>,
        e: &Entry,
        (values, offsets, picks): (&mut [f64], &mut [DVec2], &mut [(u32, f64)]),
        out: &mut Vec<Sample>,
    ) where
        D: Density + ?Sized,
        O: OffsetTable + ?Sized,
    {
        let k = e.tile.level as usize;
        let per_unit = ctx.scale * self.levels[k].area;
        let lambda = self.lambda as f64;
        let u = dither(e.rank, self.lambda);
        let base = self.reference_unit(&e.tile);
        let to_unit = self.levels[k + 1].to_unit;
        let s = e.tile.shape.index() * self.lambda;
        let key = ParentKey { shape: e.tile.shape, rank: e.rank, parent_shape: e.parent_shape };
        let centroid = |j: usize| base + complex_mul(self.child_centroid[s + j], to_unit);
        // The normalized f child j's threshold reads (the same for all of a uniform density).
        let child_f = |j: usize| match ctx.uniform_child {
            Some(f) => f,
            None => ctx.child_density(centroid(j)),
        };
        // Whether the density is positive all over the tile's bounds disc (then a moved sample
        // needs no second density read to be kept): asked once, at the first moved sample.
        let mut positive: Option<bool> = None;
        // Child j with offset `offset`, f = f(c_j) > 0 (normalized): kept if it lies in the
        // region and the density is positive where the offset moved it.
        let mut emit_one = |j: usize, offset: DVec2, f: f64| {
            let p = if offset == DVec2::ZERO {
                let p = centroid(j);
                // Its f came from the domain's edge (extend_edges): not moved in, not kept.
                if ctx.extend_edges && !ctx.domain.contains(p) {
                    return;
                }
                p
            } else {
                let p = base + complex_mul(self.child_centroid[s + j] + offset, to_unit);
                let positive_at_p = if ctx.positive_domain {
                    ctx.domain.contains(p)
                } else {
                    *positive.get_or_insert_with(|| {
                        let (centre, radius) = self.bounds_disc(ctx, &e.tile, base);
                        ctx.density.min_over(&DensityRect::around(centre, radius)) > 0.0
                    }) || ctx.density.value(p) > 0.0
                };
                if !positive_at_p {
                    return;
                }
                p
            };
            if ctx.region.contains(p) {
                out.push(Sample {
                    position: p,
                    radius: (0.5 / (f * ctx.scale).sqrt()) as f32,
                    level: (k + 1) as u8,
                    rank: j as u8,
                });
            }
        };
        // The offsets of the children of a tile whose rank range is ρ: the first ⌈ρ⌉ (those
        // the threshold emits unless lower ranks have zero density) in one table call.
        let paths = ctx.transition == Transition::Paths;
        // One parent's first `out.len()` offsets at rank range `rho` (clamped), which the
        // transition reads at `column`: on the parents' paths for Paths, else at the column.
        let read = |rho: f64, column: f64, out: &mut [DVec2]| {
            if paths {
                ctx.offsets.path_offsets_at(key, rho, u, out);
            } else {
                ctx.offsets.offsets_at(key, column, out);
            }
        };
        let batch = |rho: f64, offsets: &mut [DVec2]| {
            let rho = rho.clamp(1.0, lambda);
            let column = ctx.transition.column(rho, u);
            let n = (column.ceil() as usize).min(self.lambda);
            read(rho, column, &mut offsets[..n]);
            (column, n)
        };
        let offset = |offsets: &[DVec2], (column, n): (f64, usize), j: usize| {
            if j < n { offsets[j] } else { interpolated_offset(ctx.offsets, key, column, j as u32) }
        };
        match ctx.threshold {
            Threshold::ParentMean => {
                let mut sum = 0.0;
                for (j, v) in values.iter_mut().enumerate() {
                    *v = child_f(j);
                    sum += *v;
                }
                let rho = sum / lambda * per_unit;
                if u >= rho {
                    return;
                }
                let range = batch(rho, offsets);
                let mut kept = 0.0;
                for (j, &f) in values.iter().enumerate() {
                    if f <= 0.0 {
                        continue;
                    }
                    if kept + u >= rho {
                        break;
                    }
                    emit_one(j, offset(offsets, range, j), f);
                    kept += 1.0;
                }
            }
            Threshold::ParentArea => {
                let half = 0.5 * self.levels[k].area.sqrt();
                let centre = base + complex_mul(self.centroid[e.tile.shape.index()], self.levels[k].to_unit);
                let rho = ctx.normalize(ctx.density.mean_over(&DensityRect::around(centre, half))) * per_unit;
                if u >= rho {
                    return;
                }
                let range = batch(rho, offsets);
                let mut kept = 0.0;
                for j in 0..self.lambda {
                    if kept + u >= rho {
                        break;
                    }
                    let f = child_f(j);
                    if f > 0.0 {
                        emit_one(j, offset(offsets, range, j), f);
                        kept += 1.0;
                    }
                }
            }
            Threshold::ChildPoint => {
                // No child with j + u ≥ the tile's bound can pass. The children that pass,
                // with their density and column, then their offsets in one table call.
                let reach = e.bound * per_unit;
                let mut n = 0;
                if let Some(f) = ctx.uniform_child {
                    // Every child reads the same f, so the ones that pass are the ranks
                    // 0 … n − 1 (j + u below both the bound and ρ), all at one column: one
                    // batch, as the other thresholds read.
                    let rho = f * per_unit;
                    let (limit, column) = (reach.min(rho), ctx.transition.column(rho.clamp(1.0, lambda), u));
                    while n < self.lambda && (n as f64) + u < limit {
                        picks[n] = (n as u32, column);
                        values[n] = f;
                        n += 1;
                    }
                    read(rho.clamp(1.0, lambda), column, &mut offsets[..n]);
                } else {
                    for j in 0..self.lambda {
                        if j as f64 + u >= reach {
                            break;
                        }
                        let f = child_f(j);
                        let rho = f * per_unit;
                        if (j as f64) + u < rho {
                            // Paths read each child at its own rank range, the others at
                            // their transition's column.
                            let rho = rho.clamp(1.0, lambda);
                            picks[n] = (j as u32, if paths { rho } else { ctx.transition.column(rho, u) });
                            values[n] = f;
                            n += 1;
                        }
                    }
                    if paths {
                        ctx.offsets.path_offsets_each(key, &picks[..n], u, &mut offsets[..n]);
                    } else {
                        ctx.offsets.offsets_each(key, &picks[..n], &mut offsets[..n]);
                    }
                }
                for ((&(j, _), &offset), &f) in picks[..n].iter().zip(&offsets[..n]).zip(&values[..n]) {
                    emit_one(j as usize, offset, f);
                }
            }
        }
    }
}

/// The dither u = (rank + ½)/λ ∈ (0, 1) of a tile of rank `rank`: the midpoints of λ equal
/// steps, so ⌈ρ − u⌉ averages to ρ over siblings, and ρ = 1 + ε (just past a level
/// transition) emits exactly one child per tile, as ρ = λ − ε did one level up.
#[inline]
pub(crate) fn dither(rank: u32, lambda: usize) -> f64 {
    (f64::from(rank) + 0.5) / lambda as f64
}

/// A scale must be finite and positive.
fn check_scale(scale: f64) -> Result<(), SampleError> {
    if scale.is_finite() && scale > 0.0 { Ok(()) } else { Err(SampleError::BadScale { scale }) }
}

#[cfg(test)]
#[path = "sampler_tests.rs"]
mod tests;

//! The root tile, the sampling square, and depth-first traversal of the tile tree with
//! conservative culling (ALGORITHM.md §4 "Root", §7).
//!
//! # Root and domain
//!
//! A [`Root`] is one level-0 tile: reference hex [`Cell::ORIGIN`], shape chosen by a seed
//! among the library's shapes ([`Root::from_seed`]). Everything is sampled in the square
//! [−[`ROOT_HALF_WIDTH`], +[`ROOT_HALF_WIDTH`]]² of level-0 units centred on the root's
//! reference hex, as the authors do; they use 0.21 for λ = 37, we use 0.15 for every λ: the
//! square must lie inside the region the origin hex's descendants cover at every depth (its
//! fractal border comes within 0.1663 of the centre for λ = 19, 0.2516 for λ = 37 and 0.2814
//! for λ = 61, measured by `origin_hex_region_holds_the_square`), and then every root of every
//! m covers it (the coverage test below also checks all 407 default roots). For λ = 7 the
//! standard pattern puts the origin on a border at every depth: some λ = 7 roots leave holes
//! in the square (a known limitation of that λ, see [`super::ShuffleMode::Standard`]). The square maps onto the **unit square** of the
//! point-file convention (README "point-file convention"):
//!
//! unit = (level0 + (0.15, 0.15)) / 0.30,
//!
//! x to the right and **y up** in both (the level-0 plane is that of [`Cell::center`], whose
//! basis e2 = (1/2, √3/2) points up), an isotropic scaling, so discs stay discs.
//!
//! # Traversal
//!
//! [`Traverser::visit`] walks the tree from the root depth-first with one explicit stack
//! (reused between calls; no recursion, no allocation per tile) and visits the tiles of the
//! requested level (or of every level up to it, [`Levels::All`]) whose **bounds** meet a
//! [`Rect`] of the unit square. The bounds of a tile are a disc around its centroid holding
//! the tile's own hexes and everything its descendants at any depth can cover
//! ([`ShapeBounds`]); a subtree whose disc misses the region is skipped. Children are visited
//! in rank order, so the order is a pure function of (library, root, query): deterministic.
//! Each tile the walk enters gets a sequential id in that preorder (root 0), which its
//! children report as their parent.
//!
//! # Uniform sampling without a LUT
//!
//! [`sample_centroids`]: one point per tile at its centroid, every tile of one level in a
//! centred zoom of the square sized for the count ([`UniformPlan`], which also offers the
//! rank-prefix layout that offsets and adaptive sampling use).

use std::fmt;

use super::{RuleError, RuleLibrary, ShapeId, Tile};
use crate::DVec2;
use crate::lattice::{Cell, LatticeError, LevelFrame, Subdivision};
use crate::seed::splitmix64;

/// Half the side of the sampling square, in level-0 units: the unit square is
/// [−0.15, 0.15]² of the root's plane (ALGORITHM.md §4; see the [module docs](self)).
pub const ROOT_HALF_WIDTH: f64 = 0.15;

/// Side of the sampling square in level-0 units (2·[`ROOT_HALF_WIDTH`]).
pub const ROOT_SIDE: f64 = 2.0 * ROOT_HALF_WIDTH;

/// Circumradius of a hex (centre to corner) in lattice units of its own level: 1/√3.
pub const HEX_CIRCUMRADIUS: f64 = 0.577_350_269_189_625_8;

/// Slack added to every bounding radius, in lattice units of the tile's level: covers the
/// f64 rounding of the fixed-point iteration and of the centroids (each ≤ 10⁻¹⁵ relative), by
/// a wide margin.
pub const BOUNDS_SLACK: f64 = 1e-9;

/// Errors of traversal and uniform sampling; each carries the offending value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum TraverseError {
    /// An error of the rule layer (level beyond the supported depth, unknown λ or m).
    #[error(transparent)]
    Rule(#[from] RuleError),
    /// A region that is not a finite rectangle with min < max.
    #[error("region [{x0}, {x1}] × [{y0}, {y1}] is not a finite rectangle with positive sides")]
    BadRegion {
        /// Lower x.
        x0: f64,
        /// Lower y.
        y0: f64,
        /// Upper x.
        x1: f64,
        /// Upper y.
        y1: f64,
    },
    /// A rank range outside 1..=λ.
    #[error("rank range {rank_range} is not in 1..={lambda}")]
    RankRange {
        /// The requested range.
        rank_range: u32,
        /// λ.
        lambda: u32,
    },
    /// A root shape index beyond the library's shapes.
    #[error("root shape {index} does not exist (the library has {shapes} shapes)")]
    RootShape {
        /// The requested index.
        index: usize,
        /// The number of shapes.
        shapes: usize,
    },
    /// A sample count of 0.
    #[error("a sample count of 0 was requested; at least 1 point is needed")]
    ZeroCount,
    /// A count that needs a level beyond the deepest supported one.
    #[error(
        "{count} points need level {level}, deeper than the deepest supported level {max_level} \
         (at most about {max_count:.3e} points for λ = {lambda}, m = {m})"
    )]
    CountTooLarge {
        /// The requested count.
        count: usize,
        /// The level it would need.
        level: u32,
        /// The deepest supported level.
        max_level: u32,
        /// About the largest count the deepest level gives.
        max_count: f64,
        /// λ.
        lambda: u32,
        /// m.
        m: usize,
    },
}

impl From<LatticeError> for TraverseError {
    fn from(e: LatticeError) -> Self {
        TraverseError::Rule(RuleError::Lattice(e))
    }
}

/// A point of the level-0 plane in unit-square coordinates (see the [module docs](self)).
pub fn unit_from_level0(p: DVec2) -> DVec2 {
    (p + DVec2::splat(ROOT_HALF_WIDTH)) / ROOT_SIDE
}

/// A point of the unit square in level-0 units (inverse of [`unit_from_level0`]).
pub fn level0_from_unit(u: DVec2) -> DVec2 {
    u * ROOT_SIDE - DVec2::splat(ROOT_HALF_WIDTH)
}

/// The root of a tile tree: one level-0 tile with reference hex [`Cell::ORIGIN`]. Invariant:
/// its shape belongs to the library it was made for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Root {
    shape: ShapeId,
}

impl Root {
    /// The root of seed `seed`: shape index splitmix64(seed) mod (number of shapes), a
    /// reproducible, well-mixed choice (consecutive seeds give unrelated shapes).
    pub fn from_seed(library: &RuleLibrary, seed: u64) -> Root {
        let count = library.shapes().len() as u64;
        let index = (splitmix64(seed) % count) as usize;
        Root { shape: library.shapes().id_from_index(index).expect("index below the shape count") }
    }

    /// The root with the shape of index `index`, or [`TraverseError::RootShape`].
    pub fn with_shape_index(library: &RuleLibrary, index: usize) -> Result<Root, TraverseError> {
        let shapes = library.shapes().len();
        let shape =
            library.shapes().id_from_index(index).ok_or(TraverseError::RootShape { index, shapes })?;
        Ok(Root { shape })
    }

    /// The root's shape.
    pub fn shape(self) -> ShapeId {
        self.shape
    }

    /// The root tile: level 0, this shape, reference hex at the origin.
    pub fn tile(self) -> Tile {
        Tile { level: 0, shape: self.shape, reference: Cell::ORIGIN }
    }
}

/// A closed axis-aligned rectangle [min.x, max.x] × [min.y, max.y] in unit-square coordinates.
/// Invariant: finite, min < max componentwise.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rect {
    min: DVec2,
    max: DVec2,
}

impl Rect {
    /// The unit square [0, 1]².
    pub const UNIT: Rect = Rect { min: DVec2::ZERO, max: DVec2::ONE };

    /// The rectangle with corners `min` and `max`, or [`TraverseError::BadRegion`].
    pub fn new(min: DVec2, max: DVec2) -> Result<Rect, TraverseError> {
        if min.is_finite() && max.is_finite() && min.x < max.x && min.y < max.y {
            Ok(Rect { min, max })
        } else {
            Err(TraverseError::BadRegion { x0: min.x, y0: min.y, x1: max.x, y1: max.y })
        }
    }

    /// The square [x0, x0 + side] × [y0, y0 + side].
    pub fn square(origin: DVec2, side: f64) -> Result<Rect, TraverseError> {
        Rect::new(origin, origin + DVec2::splat(side))
    }

    /// Lower-left corner.
    pub fn min(&self) -> DVec2 {
        self.min
    }

    /// Upper-right corner.
    pub fn max(&self) -> DVec2 {
        self.max
    }

    /// Whether `p` lies in the closed rectangle.
    pub fn contains(&self, p: DVec2) -> bool {
        p.x >= self.min.x && p.x <= self.max.x && p.y >= self.min.y && p.y <= self.max.y
    }

    /// Whether the closed disc of centre `c` and radius `radius` meets the rectangle.
    pub fn meets_disc(&self, c: DVec2, radius: f64) -> bool {
        let d = (self.min - c).max(c - self.max).max(DVec2::ZERO);
        d.length_squared() <= radius * radius
    }
}

/// Conservative bounds of every shape, in lattice units of the tile's own level: for shape s,
/// `radius[s]` bounds the distance from a tile's centroid to every point of its own m hexes and
/// of the hexes of all its descendants at every depth.
///
/// Computed as the fixed point of R_s = max(r_s, max_i(d_i + R_{s_i}/√λ)), r_s the farthest
/// hex corner of the tile, d_i the distance from the tile's centroid to the centroid of child
/// i (shape s_i, one level finer, hence lengths shrink by 1/√λ). The true bound T satisfies
/// T ≤ F(T) for that monotone contraction F, hence T ≤ R*; the iteration starts from an upper
/// bound U with F(U) ≤ U and decreases, so every iterate (and the result) is ≥ R*.
/// [`BOUNDS_SLACK`] is added for rounding.
#[derive(Clone, Debug, PartialEq)]
pub struct ShapeBounds {
    /// Centroid of each shape relative to its reference hex, lattice units of its level.
    centroid: Vec<DVec2>,
    /// Bounding radius of each shape around its centroid, lattice units of its level.
    radius: Vec<f64>,
}

impl ShapeBounds {
    /// The bounds of every shape of `library`.
    pub fn new(library: &RuleLibrary) -> ShapeBounds {
        let shapes = library.shapes();
        let polyhexes = shapes.polyhexes();
        let centroid: Vec<DVec2> =
            shapes.shapes().iter().map(|s| polyhexes.centroid(s.orientation())).collect();
        let own: Vec<f64> = shapes
            .shapes()
            .iter()
            .zip(&centroid)
            .map(|(s, c)| {
                polyhexes
                    .cells(s.orientation())
                    .iter()
                    .map(|h| (h.center() - *c).length())
                    .fold(0.0, f64::max)
                    + HEX_CIRCUMRADIUS
            })
            .collect();
        // Child centroids in the parent's level units: (reference + centroid) / α, as complex.
        let alpha = library.subdivision().alpha().center();
        let inv_alpha = DVec2::new(alpha.x, -alpha.y) / alpha.length_squared();
        let children: Vec<Vec<(usize, f64)>> = library
            .rules()
            .iter()
            .enumerate()
            .map(|(s, rule)| {
                rule.children()
                    .iter()
                    .map(|c| {
                        let fine = c.reference.center() + centroid[c.shape.index()];
                        let coarse = complex_mul(fine, inv_alpha);
                        (c.shape.index(), (coarse - centroid[s]).length())
                    })
                    .collect()
            })
            .collect();
        let shrink = library.subdivision().scale_per_level();
        let max_own = own.iter().copied().fold(0.0, f64::max);
        let max_d = children.iter().flatten().map(|&(_, d)| d).fold(0.0, f64::max);
        let start = max_own.max(max_d / (1.0 - shrink)) + 1.0;
        let mut radius = vec![start; own.len()];
        // Contraction by 1/√λ ≤ 1/√7 per step: 60 steps shrink the gap by 10⁻²⁵.
        for _ in 0..60 {
            let next: Vec<f64> = own
                .iter()
                .zip(&children)
                .map(|(&r, ch)| ch.iter().map(|&(s, d)| d + radius[s] * shrink).fold(r, f64::max))
                .collect();
            let converged = next.iter().zip(&radius).all(|(a, b)| (b - a) <= 1e-14 * b);
            radius = next;
            if converged {
                break;
            }
        }
        radius.iter_mut().for_each(|r| *r += BOUNDS_SLACK);
        ShapeBounds { centroid, radius }
    }

    /// Centroid of `shape` relative to its reference hex, lattice units of the tile's level.
    pub fn centroid_offset(&self, shape: ShapeId) -> DVec2 {
        self.centroid[shape.index()]
    }

    /// Bounding radius of `shape` around its centroid, lattice units of the tile's level.
    pub fn radius(&self, shape: ShapeId) -> f64 {
        self.radius[shape.index()]
    }

    /// The largest radius over all shapes, lattice units of the tile's level.
    pub fn max_radius(&self) -> f64 {
        self.radius.iter().copied().fold(0.0, f64::max)
    }
}

/// Complex product of two plane vectors read as complex numbers.
fn complex_mul(a: DVec2, b: DVec2) -> DVec2 {
    DVec2::new(a.x * b.x - a.y * b.y, a.x * b.y + a.y * b.x)
}

/// Which levels a traversal reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Levels {
    /// Only the tiles of the query's level.
    Last,
    /// Every tile entered, levels 0 to the query's level (a tree: parents before children).
    All,
}

/// What to visit: the tiles of `level` (and above, with [`Levels::All`]) whose bounds meet
/// `region`, at the last level only children of rank < `rank_range` (None: all λ).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Query {
    /// The deepest level k visited.
    pub level: u32,
    /// The region in unit-square coordinates.
    pub region: Rect,
    /// At level k (k ≥ 1) only children of rank < r are entered; 1..=λ, None = λ.
    pub rank_range: Option<u32>,
    /// Which levels are reported.
    pub levels: Levels,
}

impl Query {
    /// All level-`level` tiles whose bounds meet `region`.
    pub fn level(level: u32, region: Rect) -> Query {
        Query { level, region, rank_range: None, levels: Levels::Last }
    }
}

/// One visited tile.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Visit {
    /// The tile (level, shape, reference hex in level-k lattice units).
    pub tile: Tile,
    /// Its rank in its parent's rule (0 for the root).
    pub rank: u32,
    /// Its id: the index of the tile in the preorder of all tiles the walk enters (root 0).
    pub id: u64,
    /// Its parent's id (None for the root).
    pub parent: Option<u64>,
    /// Its centroid (mean of its m hex centres), in unit-square coordinates.
    pub centroid: DVec2,
    /// Radius of its bounds disc around the centroid, in unit-square units.
    pub radius: f64,
}

/// Counters of one traversal.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TraversalStats {
    /// Tiles entered (bounds meeting the region), all levels.
    pub entered: u64,
    /// Tiles reported to the callback.
    pub visited: u64,
    /// Children skipped because their bounds miss the region.
    pub culled: u64,
}

/// One stack entry: a tile to enter, with what its visit reports.
#[derive(Clone, Copy, Debug)]
struct Entry {
    tile: Tile,
    rank: u32,
    parent: Option<u64>,
    centroid: DVec2,
    radius: f64,
}

/// Depth-first traversal of one root's tile tree (see the [module docs](self)). Holds the
/// shape bounds, the level frames and the stack, reused by every [`Traverser::visit`].
pub struct Traverser<'a> {
    library: &'a RuleLibrary,
    root: Root,
    bounds: ShapeBounds,
    /// Frames of levels 0..frames.len(), extended on demand.
    frames: Vec<LevelFrame>,
    stack: Vec<Entry>,
}

impl fmt::Debug for Traverser<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Traverser").field("root", &self.root).field("levels", &self.frames.len()).finish()
    }
}

impl<'a> Traverser<'a> {
    /// A traverser of `root`'s tree in `library` (computes [`ShapeBounds`]: milliseconds).
    pub fn new(library: &'a RuleLibrary, root: Root) -> Traverser<'a> {
        Traverser::with_bounds(library, root, ShapeBounds::new(library))
    }

    /// A traverser with precomputed bounds (which must be those of `library`).
    pub fn with_bounds(library: &'a RuleLibrary, root: Root, bounds: ShapeBounds) -> Traverser<'a> {
        Traverser { library, root, bounds, frames: Vec::new(), stack: Vec::new() }
    }

    /// The library.
    pub fn library(&self) -> &'a RuleLibrary {
        self.library
    }

    /// The root.
    pub fn root(&self) -> Root {
        self.root
    }

    /// The shape bounds in use.
    pub fn bounds(&self) -> &ShapeBounds {
        &self.bounds
    }

    /// Makes sure the frames of levels 0..=level exist, or [`LatticeError::LevelTooDeep`].
    fn ensure_frames(&mut self, level: u32) -> Result<(), TraverseError> {
        let s: Subdivision = self.library.subdivision();
        s.check_level(level)?;
        while self.frames.len() <= level as usize {
            self.frames.push(s.level_frame(self.frames.len() as u32)?);
        }
        Ok(())
    }

    /// Centroid (unit-square coordinates) and bounds radius (unit-square units) of `tile`.
    /// Errors: a level beyond the supported depth.
    pub fn tile_bounds(&mut self, tile: &Tile) -> Result<(DVec2, f64), TraverseError> {
        self.ensure_frames(tile.level)?;
        Ok(entry_geometry(&self.frames[tile.level as usize], &self.bounds, tile))
    }

    /// Visits the tiles of `query` depth-first (children in rank order), calling `visit` on
    /// each reported tile. Errors: a level beyond [`Subdivision::max_level`], a rank range
    /// outside 1..=λ; nothing is visited then.
    pub fn visit(
        &mut self,
        query: &Query,
        mut visit: impl FnMut(&Visit),
    ) -> Result<TraversalStats, TraverseError> {
        let lambda = self.library.subdivision().lambda();
        let last_limit = match query.rank_range {
            None => lambda,
            Some(r) if (1..=lambda).contains(&r) => r,
            Some(r) => return Err(TraverseError::RankRange { rank_range: r, lambda }),
        };
        self.ensure_frames(query.level)?;
        let mut stats = TraversalStats::default();
        let root = self.root.tile();
        let (centroid, radius) = entry_geometry(&self.frames[0], &self.bounds, &root);
        let mut stack = std::mem::take(&mut self.stack);
        stack.clear();
        if query.region.meets_disc(centroid, radius) {
            stack.push(Entry { tile: root, rank: 0, parent: None, centroid, radius });
        } else {
            stats.culled += 1;
        }
        let mut result = Ok(());
        while let Some(e) = stack.pop() {
            let id = stats.entered;
            stats.entered += 1;
            if e.tile.level == query.level || query.levels == Levels::All {
                stats.visited += 1;
                visit(&Visit {
                    tile: e.tile,
                    rank: e.rank,
                    id,
                    parent: e.parent,
                    centroid: e.centroid,
                    radius: e.radius,
                });
            }
            if e.tile.level >= query.level {
                continue;
            }
            let limit = if e.tile.level + 1 == query.level { last_limit } else { lambda } as usize;
            let children = match self.library.children(&e.tile) {
                Ok(c) => c,
                Err(err) => {
                    result = Err(err.into());
                    break;
                }
            };
            let frame = &self.frames[e.tile.level as usize + 1];
            let start = stack.len();
            for (rank, child) in children.enumerate().take(limit) {
                let (centroid, radius) = entry_geometry(frame, &self.bounds, &child);
                if query.region.meets_disc(centroid, radius) {
                    stack.push(Entry { tile: child, rank: rank as u32, parent: Some(id), centroid, radius });
                } else {
                    stats.culled += 1;
                }
            }
            // Popped last-in first-out: reversed, rank 0 is entered first.
            stack[start..].reverse();
        }
        stack.clear();
        self.stack = stack;
        result.map(|()| stats)
    }
}

/// Centroid (unit square) and bounds radius (unit-square units) of `tile` at `frame`'s level.
fn entry_geometry(frame: &LevelFrame, bounds: &ShapeBounds, tile: &Tile) -> (DVec2, f64) {
    let level0 =
        frame.level0_from_cell(tile.reference) + frame.level0_from_local(bounds.centroid_offset(tile.shape));
    (unit_from_level0(level0), bounds.radius(tile.shape) * frame.scale() / ROOT_SIDE)
}

/// Expected number of level-`level` tiles whose centroid lies in the unit square:
/// (side 0.30)² / (m·(√3/2)·λ^{−level}), the square's level-0 area over a tile's area.
pub fn tiles_per_unit_square(lambda: u32, m: usize, level: u32) -> f64 {
    let tile_area = m as f64 * 3f64.sqrt() / 2.0 / f64::from(lambda).powi(level as i32);
    ROOT_SIDE * ROOT_SIDE / tile_area
}

/// How a uniform sampling of about `count` points is laid out (ALGORITHM.md §7).
///
/// Two rules, both with N_k = [`tiles_per_unit_square`] (about λ^k·0.1039/m) and L the smallest
/// level ≥ 1 with N_L ≥ count:
///
/// - [`UniformPlan::new`], **full level** (the default, what `sample --lut none` uses): every
///   level-L tile of a centred sub-square of side s = √(count/N_L) of the unit square (a zoom
///   into the root, as deeper levels of the same root are, ALGORITHM.md §4), rescaled to the
///   unit square: N_L·s² = count points expected. Without offsets this is the only layout
///   whose points are all of one kind: every tile of a level.
/// - [`UniformPlan::rank_prefix`]: the whole square, every level-(L−1) tile, and its children
///   of rank < r, r = round(count / N_{L−1}) clamped to 1..=λ (within a factor 1 ± 1/(2r) of
///   the count). This is how offsets and adaptive thresholds use ranks; *without* offsets a
///   rank prefix repeats its parents' lattice: measured at r = 5 (N ≈ 17200, with the
///   authors' modifier candidate set and a 0.42 square), a 2D peak of 0.191 at 1.86√N/√r,
///   against 0.06–0.09 for full levels (`rank_range_probe` in the centroid tests).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniformPlan {
    /// The final level L (≥ 1).
    pub level: u32,
    /// The rank range r ∈ 1..=λ at level L (λ: the full level).
    pub rank_range: u32,
    /// Side s ∈ (0, 1] of the centred sub-square that is sampled and rescaled to [0, 1)².
    pub side: f64,
    /// The expected number of points.
    pub expected: f64,
}

impl UniformPlan {
    /// The full-level plan for `count` points, or [`TraverseError::ZeroCount`] /
    /// [`TraverseError::CountTooLarge`] (L beyond [`Subdivision::max_level`]).
    pub fn new(library: &RuleLibrary, count: usize) -> Result<UniformPlan, TraverseError> {
        let plan = UniformPlan::rank_prefix(library, count)?;
        let full = tiles_per_unit_square(
            library.subdivision().lambda(),
            library.shapes().polyhexes().cell_count(),
            plan.level,
        );
        let side = (count as f64 / full).sqrt().min(1.0);
        Ok(UniformPlan {
            level: plan.level,
            rank_range: library.subdivision().lambda(),
            side,
            expected: full * side * side,
        })
    }

    /// The rank-prefix plan for `count` points (errors as [`UniformPlan::new`]).
    pub fn rank_prefix(library: &RuleLibrary, count: usize) -> Result<UniformPlan, TraverseError> {
        let s = library.subdivision();
        UniformPlan::for_depth(s.lambda(), library.shapes().polyhexes().cell_count(), s.max_level(), count)
    }

    /// The rank-prefix plan for `count` points of a (λ, m) system whose deepest level is
    /// `max_level`. (For the supported systems the deepest level holds more than 10²⁷
    /// points, beyond any `usize` count; the limit matters for smaller depths.)
    pub fn for_depth(
        lambda: u32,
        m: usize,
        max_level: u32,
        count: usize,
    ) -> Result<UniformPlan, TraverseError> {
        if count == 0 {
            return Err(TraverseError::ZeroCount);
        }
        let n = |k: u32| tiles_per_unit_square(lambda, m, k);
        let wanted = count as f64;
        let mut level = 1;
        while n(level) < wanted {
            if level >= max_level {
                return Err(TraverseError::CountTooLarge {
                    count,
                    level: level + 1,
                    max_level,
                    max_count: n(max_level),
                    lambda,
                    m,
                });
            }
            level += 1;
        }
        let rank_range = (wanted / n(level - 1)).round().clamp(1.0, f64::from(lambda)) as u32;
        Ok(UniformPlan { level, rank_range, side: 1.0, expected: n(level - 1) * f64::from(rank_range) })
    }
}

/// About `count` points in the unit square [0, 1)², one per tile at its centroid, laid out
/// by `plan` (from [`UniformPlan::new`] or [`UniformPlan::rank_prefix`]), in the traversal's
/// order (deterministic): tiles whose centroid lies in the plan's centred sub-square, rescaled
/// to [0, 1)².
pub fn sample_centroids_with(
    library: &RuleLibrary,
    root: Root,
    plan: &UniformPlan,
) -> Result<Vec<DVec2>, TraverseError> {
    let mut traverser = Traverser::new(library, root);
    let mut points = Vec::with_capacity((plan.expected * 1.05) as usize + 16);
    let lo = 0.5 - 0.5 * plan.side;
    let region = Rect::square(DVec2::splat(lo), plan.side)?;
    let query = Query { level: plan.level, region, rank_range: Some(plan.rank_range), levels: Levels::Last };
    traverser.visit(&query, |v| {
        let c = (v.centroid - DVec2::splat(lo)) / plan.side;
        if (0.0..1.0).contains(&c.x) && (0.0..1.0).contains(&c.y) {
            points.push(c);
        }
    })?;
    Ok(points)
}

/// About `count` points by the full-level plan ([`UniformPlan::new`]).
pub fn sample_centroids(
    library: &RuleLibrary,
    root: Root,
    count: usize,
) -> Result<Vec<DVec2>, TraverseError> {
    sample_centroids_with(library, root, &UniformPlan::new(library, count)?)
}

#[cfg(test)]
#[path = "centroid_tests.rs"]
mod centroid_tests;

#[cfg(test)]
mod tests {
    use std::collections::HashSet;

    use super::*;
    use crate::tiling::rules::tests::small_library;

    /// Level-k cells whose hexagon meets the level-0 square [−h, h]² (separating axes:
    /// the square's two and the hexagon's three edge normals).
    fn cells_meeting_square(frame: &LevelFrame, h: f64) -> Vec<Cell> {
        let corners = [DVec2::new(-h, -h), DVec2::new(h, -h), DVec2::new(h, h), DVec2::new(-h, h)];
        let local: Vec<DVec2> = corners.iter().map(|&p| frame.local_from_level0(p)).collect();
        let axial = |v: DVec2| {
            let r = v.y / (3f64.sqrt() / 2.0);
            (v.x - r / 2.0, r)
        };
        let (mut q0, mut q1, mut r0, mut r1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for &v in &local {
            let (q, r) = axial(v);
            (q0, q1, r0, r1) = (q0.min(q), q1.max(q), r0.min(r), r1.max(r));
        }
        // Hexagon corners (level-k units, relative to the centre) and edge normals (level 0).
        let hex_corners: Vec<DVec2> = (0..6)
            .map(|j| {
                let a = std::f64::consts::PI / 6.0 + f64::from(j) * std::f64::consts::PI / 3.0;
                frame.level0_from_local(DVec2::new(a.cos(), a.sin()) * HEX_CIRCUMRADIUS)
            })
            .collect();
        let mut axes = vec![DVec2::X, DVec2::Y];
        axes.extend(
            Cell::NEIGHBOR_OFFSETS[..3].iter().map(|n| frame.level0_from_local(n.center()).normalize()),
        );
        let project = |pts: &[DVec2], a: DVec2| {
            pts.iter().map(|p| p.dot(a)).fold((f64::MAX, f64::MIN), |(lo, hi), x| (lo.min(x), hi.max(x)))
        };
        let mut out = Vec::new();
        for q in (q0.floor() as i64 - 2)..=(q1.ceil() as i64 + 2) {
            for r in (r0.floor() as i64 - 2)..=(r1.ceil() as i64 + 2) {
                let c = Cell::new(q, r);
                let centre = frame.level0_from_cell(c);
                let hex: Vec<DVec2> = hex_corners.iter().map(|&v| centre + v).collect();
                let separated = axes.iter().any(|&a| {
                    let (hl, hh) = project(&hex, a);
                    let (sl, sh) = project(&corners, a);
                    hh <= sl + 1e-12 || sh <= hl + 1e-12
                });
                if !separated {
                    out.push(c);
                }
            }
        }
        out
    }

    /// The level-k cells of the tiles a traversal of the unit square visits at level k.
    fn visited_cells(
        lib: &RuleLibrary,
        root: Root,
        level: u32,
        bounds: &ShapeBounds,
        region: Rect,
    ) -> HashSet<Cell> {
        let mut t = Traverser::with_bounds(lib, root, bounds.clone());
        let mut cells = HashSet::new();
        t.visit(&Query::level(level, region), |v| cells.extend(lib.tile_hexes(&v.tile))).unwrap();
        cells
    }

    /// The level-k cells meeting the level-0 square [−h, h]² that no level-k tile of the
    /// root's traversal of the unit-square region [(0.15 − h)/0.30, (0.15 + h)/0.30]² holds.
    pub(super) fn uncovered(
        lib: &RuleLibrary,
        root: Root,
        level: u32,
        bounds: &ShapeBounds,
        h: f64,
    ) -> Vec<Cell> {
        let frame = lib.subdivision().level_frame(level).unwrap();
        let region =
            Rect::new(unit_from_level0(DVec2::splat(-h)), unit_from_level0(DVec2::splat(h))).unwrap();
        let cells = visited_cells(lib, root, level, bounds, region);
        cells_meeting_square(&frame, h).into_iter().filter(|c| !cells.contains(c)).collect()
    }

    /// Culling never opens a hole: for every root shape of the small library and levels
    /// 0..=4, the culled traversal of the unit square covers every cell meeting the sampling
    /// square that the whole tree covers. (λ = 7 itself leaves holes in the square for some
    /// roots, see [`origin_hex_region_holds_the_square`]; the λ = 37 check of every root is
    /// `every_default_root_covers_the_square`.)
    #[test]
    fn culling_opens_no_hole() {
        let lib = small_library();
        let bounds = ShapeBounds::new(lib);
        let huge = Rect::new(DVec2::splat(-100.0), DVec2::splat(100.0)).unwrap();
        for index in 0..lib.shapes().len() {
            let root = Root::with_shape_index(lib, index).unwrap();
            for level in 0..=4 {
                let frame = lib.subdivision().level_frame(level).unwrap();
                let all = visited_cells(lib, root, level, &bounds, huge);
                let culled = visited_cells(lib, root, level, &bounds, Rect::UNIT);
                for c in cells_meeting_square(&frame, ROOT_HALF_WIDTH) {
                    assert_eq!(
                        all.contains(&c),
                        culled.contains(&c),
                        "shape {index}, level {level}, cell {c}"
                    );
                }
            }
        }
    }

    /// The L∞ distance (level-0 units) from the origin to the nearest level-k cell near the
    /// origin that the iterated hextiles of the origin hex do not cover, k = 1..=depth
    /// (approximated by 64 points per hexagon edge: accurate to 10⁻³·cell size).
    fn origin_hex_margin(h: &crate::tiling::Hextiling, depth: u32) -> Vec<f64> {
        let s = h.subdivision();
        let mut cells: HashSet<Cell> = [Cell::ORIGIN].into_iter().collect();
        let mut out = Vec::new();
        for k in 1..=depth {
            let frame = s.level_frame(k).unwrap();
            let mut next = HashSet::new();
            for z in &cells {
                let base = s.scaled(*z).unwrap();
                next.extend(
                    h.shape(s.class_of(*z))
                        .cells()
                        .iter()
                        .map(|d| base + *d)
                        .filter(|c| frame.level0_from_cell(*c).length() < 0.45),
                );
            }
            cells = next;
            let mut margin = f64::MAX;
            for c in &cells {
                for n in c.neighbors() {
                    if cells.contains(&n) || frame.level0_from_cell(n).length() > 0.4 {
                        continue;
                    }
                    let centre = frame.level0_from_cell(n);
                    for j in 0..6 {
                        let a0 = std::f64::consts::PI / 6.0 + f64::from(j) * std::f64::consts::PI / 3.0;
                        let a1 = a0 + std::f64::consts::PI / 3.0;
                        let corner = |a: f64| {
                            centre + frame.level0_from_local(DVec2::new(a.cos(), a.sin()) * HEX_CIRCUMRADIUS)
                        };
                        let (p0, p1) = (corner(a0), corner(a1));
                        for t in 0..=64 {
                            let p = p0 + (p1 - p0) * (f64::from(t) / 64.0);
                            margin = margin.min(p.x.abs().max(p.y.abs()));
                        }
                    }
                }
            }
            out.push(margin);
        }
        out
    }

    /// The region of a tile is the union of its hexes' regions, and a hex's region (its
    /// iterated irregular hextiles) depends only on the hextiling and the hex's class, not on
    /// m or the rules. So when the origin hex alone covers the sampling square, every root
    /// of every m does. Prints the L∞ margins per level (the half-width of the largest centred
    /// square the origin hex's region covers) and checks them against [`ROOT_HALF_WIDTH`] for
    /// λ = 19, 37, 61. λ = 7 is the control (and a known limitation): its standard pattern
    /// shuffles class 0, the origin's class at every level, so its margins fall to 0 and some
    /// roots leave holes in the square.
    #[test]
    fn origin_hex_region_holds_the_square() {
        use crate::tiling::{Hextiling, ShuffleMode};
        for (lambda, depth) in [(19, 4), (37, 3), (61, 2)] {
            let s = Subdivision::from_lambda(lambda).unwrap();
            let margins = origin_hex_margin(&Hextiling::new(s, ShuffleMode::STANDARD).unwrap(), depth);
            eprintln!("λ = {lambda}: margins {margins:?}");
            assert!(margins.iter().all(|&m| m > ROOT_HALF_WIDTH + 0.01), "λ = {lambda}: {margins:?}");
        }
        let s7 = Subdivision::new(2).unwrap();
        let margins = origin_hex_margin(&Hextiling::new(s7, ShuffleMode::STANDARD).unwrap(), 3);
        assert!(margins[2] < 0.05, "λ = 7: {margins:?}");
        let lib = small_library();
        let holes = (0..lib.shapes().len())
            .filter(|&i| {
                !uncovered(
                    lib,
                    Root::with_shape_index(lib, i).unwrap(),
                    3,
                    &ShapeBounds::new(lib),
                    ROOT_HALF_WIDTH,
                )
                .is_empty()
            })
            .count();
        assert!(holes > 0, "λ = 7 roots with holes: {holes}");
    }

    /// Culling is conservative: a sub-window's traversal finds every level-4 tile whose hexes
    /// meet the window among all level-5 tiles (no culling); with radii halved tiles go missing (the
    /// control), and culling does skip most of the tree.
    #[test]
    fn culling_keeps_every_tile_meeting_the_region() {
        let lib = small_library();
        let root = Root::from_seed(lib, 3);
        let level = 5;
        let frame = lib.subdivision().level_frame(level).unwrap();
        let window = Rect::new(DVec2::new(0.3, 0.5), DVec2::new(0.6, 0.7)).unwrap();
        // A tile meets the window if one of its hexes' circumscribed discs does (a superset).
        let hex_r = HEX_CIRCUMRADIUS * frame.scale() / ROOT_SIDE;
        let meets = |t: &Tile| {
            lib.tile_hexes(t)
                .iter()
                .any(|&h| window.meets_disc(unit_from_level0(frame.level0_from_cell(h)), hex_r))
        };
        let mut all = Traverser::new(lib, root);
        let huge = Rect::new(DVec2::splat(-100.0), DVec2::splat(100.0)).unwrap();
        let mut expected = HashSet::new();
        let full = all
            .visit(&Query::level(level, huge), |v| {
                if meets(&v.tile) {
                    expected.insert(v.tile);
                }
            })
            .unwrap();
        assert_eq!(full.visited, 7u64.pow(5), "the whole tree");
        assert!(expected.len() > 20);
        let found = |bounds: ShapeBounds| {
            let mut t = Traverser::with_bounds(lib, root, bounds);
            let mut got = HashSet::new();
            let stats = t
                .visit(&Query::level(level, window), |v| {
                    got.insert(v.tile);
                })
                .unwrap();
            (got, stats)
        };
        let (got, stats) = found(ShapeBounds::new(lib));
        assert!(expected.is_subset(&got));
        assert!(stats.entered < full.entered / 10, "culling skips most: {stats:?}");
        let mut halved = ShapeBounds::new(lib);
        halved.radius.iter_mut().for_each(|r| *r *= 0.5);
        let (got, _) = found(halved);
        assert!(!expected.is_subset(&got), "the control must miss tiles");
    }

    /// The bounds radius dominates every descendant hex corner measured directly (levels
    /// 1..=4 below each root shape), and is not loose by more than a factor 1.5.
    #[test]
    fn bounds_hold_the_descendants() {
        let lib = small_library();
        let bounds = ShapeBounds::new(lib);
        let mut worst: f64 = 0.0;
        for index in 0..lib.shapes().len() {
            let root = Root::with_shape_index(lib, index).unwrap();
            let mut t = Traverser::new(lib, root);
            let (c0, r0) = t.tile_bounds(&root.tile()).unwrap();
            let huge = Rect::new(DVec2::splat(-100.0), DVec2::splat(100.0)).unwrap();
            let query = Query { level: 4, region: huge, rank_range: None, levels: Levels::All };
            let mut far: f64 = 0.0;
            let frames: Vec<LevelFrame> =
                (0..=4).map(|k| lib.subdivision().level_frame(k).unwrap()).collect();
            t.visit(&query, |v| {
                let f = &frames[v.tile.level as usize];
                let corner = HEX_CIRCUMRADIUS * f.scale() / ROOT_SIDE;
                for h in lib.tile_hexes(&v.tile) {
                    let d = (unit_from_level0(f.level0_from_cell(h)) - c0).length() + corner;
                    far = far.max(d);
                }
            })
            .unwrap();
            assert!(far <= r0, "shape {index}: descendant at {far} beyond the bound {r0}");
            worst = worst.max(r0 / far);
        }
        assert!(worst < 1.5, "bounds loose by {worst}");
        assert!(bounds.max_radius() > HEX_CIRCUMRADIUS);
    }

    /// Preorder ids, parents before children, ranks in order; `Levels::All` reports the
    /// tree; a rank range keeps only low ranks at the last level; errors for bad queries.
    #[test]
    fn traversal_reports_a_tree() {
        let lib = small_library();
        let root = Root::from_seed(lib, 1);
        let mut t = Traverser::new(lib, root);
        let mut visits = Vec::new();
        let q = Query { level: 3, region: Rect::UNIT, rank_range: Some(3), levels: Levels::All };
        let stats = t.visit(&q, |v| visits.push(*v)).unwrap();
        assert_eq!(stats.visited as usize, visits.len());
        assert_eq!(visits[0].id, 0);
        assert_eq!(visits[0].parent, None);
        assert_eq!(visits[0].tile, root.tile());
        for (i, v) in visits.iter().enumerate() {
            assert_eq!(v.id as usize, i, "all levels: ids are row indices");
            if let Some(p) = v.parent {
                let parent = &visits[p as usize];
                assert!(p < v.id);
                assert_eq!(parent.tile.level + 1, v.tile.level);
                let child = lib.children(&parent.tile).unwrap().nth(v.rank as usize).unwrap();
                assert_eq!(child, v.tile);
            }
            if v.tile.level == 3 {
                assert!(v.rank < 3);
            }
        }
        assert!(visits.iter().any(|v| v.tile.level == 2 && v.rank >= 3));
        // Last level only: the same level-3 tiles, in the same order.
        let mut last = Vec::new();
        let q3 = Query { levels: Levels::Last, ..q };
        t.visit(&q3, |v| last.push(v.tile)).unwrap();
        let from_all: Vec<Tile> = visits.iter().filter(|v| v.tile.level == 3).map(|v| v.tile).collect();
        assert_eq!(last, from_all);
        let bad = Query { rank_range: Some(8), ..q };
        assert!(matches!(t.visit(&bad, |_| ()), Err(TraverseError::RankRange { rank_range: 8, lambda: 7 })));
        let deep = Query::level(35, Rect::UNIT);
        assert!(matches!(t.visit(&deep, |_| ()), Err(TraverseError::Rule(RuleError::Lattice(_)))));
        assert!(Rect::new(DVec2::ONE, DVec2::ZERO).is_err());
        assert!(Rect::square(DVec2::ZERO, f64::NAN).is_err());
    }

    /// The plans' rules: L the first level reaching the count; full level: the zoom side
    /// √(count/N_L); rank prefix: r the rounded ratio; errors for 0 and for counts beyond the
    /// deepest level.
    #[test]
    fn uniform_plan_follows_the_rule() {
        let lib = small_library();
        let n = |k| tiles_per_unit_square(7, 3, k);
        let prefix = UniformPlan::rank_prefix(lib, 1000).unwrap();
        assert!(n(prefix.level - 1) < 1000.0 && n(prefix.level) >= 1000.0);
        assert_eq!(prefix.rank_range, (1000.0 / n(prefix.level - 1)).round() as u32);
        assert_eq!(prefix.side, 1.0);
        let plan = UniformPlan::new(lib, 1000).unwrap();
        assert_eq!((plan.level, plan.rank_range), (prefix.level, 7));
        assert!((plan.side - (1000.0 / n(plan.level)).sqrt()).abs() < 1e-12 && plan.side <= 1.0);
        assert!((plan.expected - 1000.0).abs() < 1e-6);
        // N_1 ≈ 0.24 < 1 ≤ N_2 ≈ 1.7.
        assert_eq!(UniformPlan::new(lib, 1).unwrap().level, 2);
        assert!(matches!(UniformPlan::new(lib, 0), Err(TraverseError::ZeroCount)));
        // Depth limits: level 5 of λ = 7, m = 3 holds about 582 points.
        assert_eq!(UniformPlan::for_depth(7, 3, 5, 580).unwrap().level, 5);
        assert!(matches!(
            UniformPlan::for_depth(7, 3, 5, 1000),
            Err(TraverseError::CountTooLarge { level: 6, max_level: 5, .. })
        ));
        let full =
            UniformPlan::for_depth(37, 3, 18, tiles_per_unit_square(37, 3, 4).floor() as usize).unwrap();
        assert_eq!((full.level, full.rank_range), (4, 37));
        for plan in [plan, prefix] {
            let points = sample_centroids_with(lib, Root::from_seed(lib, 2), &plan).unwrap();
            let rel = points.len() as f64 / plan.expected;
            assert!((0.9..1.1).contains(&rel), "{} points, {} expected", points.len(), plan.expected);
            assert!(points.iter().all(|p| (0.0..1.0).contains(&p.x) && (0.0..1.0).contains(&p.y)));
        }
    }

    /// Seeds pick different roots, reproducibly.
    #[test]
    fn roots_follow_the_seed() {
        let lib = small_library();
        let shapes: HashSet<ShapeId> = (0..20).map(|s| Root::from_seed(lib, s).shape()).collect();
        assert!(shapes.len() > 10);
        assert_eq!(Root::from_seed(lib, 5), Root::from_seed(lib, 5));
        assert_eq!(Root::from_seed(lib, 5).tile().reference, Cell::ORIGIN);
        assert!(Root::with_shape_index(lib, 77).is_err());
        // The mapping: the square's corners are the unit square's.
        assert_eq!(unit_from_level0(DVec2::splat(-ROOT_HALF_WIDTH)), DVec2::ZERO);
        assert!((unit_from_level0(DVec2::new(0.15, 0.0)) - DVec2::new(1.0, 0.5)).length() < 1e-15);
        assert!((level0_from_unit(DVec2::new(0.25, 0.75)) - DVec2::new(-0.075, 0.075)).length() < 1e-15);
    }
}

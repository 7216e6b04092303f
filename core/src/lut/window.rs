//! Baking windows: a square patch of the tiling at one level, every parent tile with its λ
//! children's centroids, the row each parent reads, and whether it lies far enough inside the
//! patch for its neighbourhood to be complete.

use super::key::KeyDesign;
use crate::DVec2;
use crate::lattice::{Cell, LatticeError, Subdivision};
use crate::sampling::ParentKey;
use crate::tiling::traverse::{Query, Rect, Root, TraverseError, Traverser, tiles_per_unit_square};
use crate::tiling::{RuleLibrary, ShapeBounds};

/// A window of parents at level k (children at level k + 1). Coordinates are level-(k + 1)
/// lattice units (the Cartesian frame of [`crate::lattice::Cell::center`], in which offsets
/// are stored), relative to the first parent's first child.
#[derive(Clone, Debug)]
pub struct Window {
    lambda: usize,
    /// Per parent: its row in the window's key design.
    rows: Vec<u32>,
    /// Per parent: its rank in its own parent (the grandparent), which dithers the sampler's
    /// threshold ([`crate::sampling::dither`]).
    ranks: Vec<u32>,
    /// Per parent: whether it is an interior parent (its forces count).
    inner: Vec<bool>,
    /// Per parent × λ: child centroids in rank order.
    children: Vec<DVec2>,
    /// Hex-lattice area of one parent, level-(k + 1) units: λ·m·√3/2.
    parent_area: f64,
    /// The tiling's subdivision (a level-k hex z sits at α·z in level-(k + 1) cells).
    subdivision: Subdivision,
}

impl Window {
    /// The window of about `parents` level-k parents in a square centred at `centre` (unit
    /// square), from the root of `seed`, keyed by `design`. The level is the shallowest at
    /// which the square's side is at most 0.6 (so it sits well inside the unit square for
    /// centres within 0.2 of the middle). `margin` is the width of the outer band whose
    /// parents are not interior, in mean spacings of one point per parent.
    pub fn build(
        library: &RuleLibrary,
        design: KeyDesign,
        parents: usize,
        centre: DVec2,
        seed: u64,
        margin: f64,
    ) -> Result<Window, TraverseError> {
        let sub = library.subdivision();
        let lambda = sub.lambda() as usize;
        let m = library.shapes().polyhexes().cell_count();
        let mut level = 1;
        while (parents as f64 / tiles_per_unit_square(lambda as u32, m, level)).sqrt() > 0.6 {
            level += 1;
        }
        let side = (parents as f64 / tiles_per_unit_square(lambda as u32, m, level)).sqrt();
        let region = Rect::square(centre - DVec2::splat(side / 2.0), side)?;
        let spacing = 1.0 / tiles_per_unit_square(lambda as u32, m, level).sqrt();
        let inner_half = side / 2.0 - margin * spacing;
        let bounds = ShapeBounds::new(library);
        let mut traverser = Traverser::with_bounds(library, Root::from_seed(library, seed), bounds.clone());
        let mut grandparents = Vec::new();
        traverser.visit(&Query::level(level - 1, region), |v| grandparents.push(v.tile))?;
        let mut window = Window {
            lambda,
            rows: Vec::new(),
            ranks: Vec::new(),
            inner: Vec::new(),
            children: Vec::new(),
            parent_area: (lambda * m) as f64 * 3f64.sqrt() / 2.0,
            subdivision: sub,
        };
        let mut origin = None;
        for g in grandparents {
            let kids: Vec<_> = library.children(&g)?.collect();
            for (rank, p) in kids.into_iter().enumerate() {
                let (c, _) = traverser.tile_bounds(&p)?;
                if !region.contains(c) {
                    continue;
                }
                let key = ParentKey { shape: p.shape, rank: rank as u32, parent_shape: g.shape };
                window.rows.push(design.row(key, lambda) as u32);
                window.ranks.push(key.rank);
                let d = (c - centre).abs();
                window.inner.push(d.x <= inner_half && d.y <= inner_half);
                for child in library.children(&p)? {
                    let at = child.reference.center() + bounds.centroid_offset(child.shape);
                    let o = *origin.get_or_insert(at);
                    window.children.push(at - o);
                }
            }
        }
        Ok(window)
    }

    /// The subdivision factor λ (children per parent).
    pub fn lambda(&self) -> usize {
        self.lambda
    }

    /// Number of parents.
    pub fn len(&self) -> usize {
        self.rows.len()
    }

    /// Whether the window has no parent.
    pub fn is_empty(&self) -> bool {
        self.rows.is_empty()
    }

    /// Number of interior parents.
    pub fn inner_count(&self) -> usize {
        self.inner.iter().filter(|&&b| b).count()
    }

    /// Row of parent `p`.
    pub fn row(&self, p: usize) -> usize {
        self.rows[p] as usize
    }

    /// Rank of parent `p` in its parent.
    pub fn rank(&self, p: usize) -> u32 {
        self.ranks[p]
    }

    /// Whether parent `p` is interior.
    pub fn is_inner(&self, p: usize) -> bool {
        self.inner[p]
    }

    /// Centroid of child `rank` of parent `p`, window units.
    pub fn child(&self, p: usize, rank: usize) -> DVec2 {
        self.children[p * self.lambda + rank]
    }

    /// A basis of the hex lattice `generations` levels above the children (1: the parents'
    /// level-k hexes, 2: the grandparents'), window units: α^g·1 and α^g·ω.
    /// `generations` is at most the deepest level, or [`LatticeError::LevelTooDeep`].
    pub fn hex_lattice(&self, generations: u32) -> Result<[DVec2; 2], LatticeError> {
        let a = self.subdivision.alpha_pow(generations)?;
        Ok([a.center(), a.checked_mul(Cell::OMEGA)?.center()])
    }

    /// Mean spacing of the points of rank-range column `column` (r points per parent),
    /// window units: √(parent area / r).
    pub fn spacing(&self, column: usize) -> f64 {
        self.spacing_at(column as f64)
    }

    /// Mean spacing of `per_parent` points per parent (a fractional rank range), window
    /// units: √(parent area / `per_parent`).
    pub fn spacing_at(&self, per_parent: f64) -> f64 {
        (self.parent_area / per_parent).sqrt()
    }
}

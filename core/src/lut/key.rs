//! Key designs of an offset table: what part of a parent tile's context selects its row
//! (ALGORITHM.md §5 "choice").
//!
//! A row holds the offsets of the parent's children in every rank-range column. The finer
//! the key, the better the offsets can fit a child's actual neighbourhood, and the larger the
//! table (rows × λ(λ−1)/2 offsets).
//!
//! # Measurements (default tiling; `study_tests.rs`, N ≈ 4096, 4 realizations, GBN bakes)
//!
//! ```text
//!                          P_low / radial peak per rank range r          size    bake time
//!                          r=1          r=18         r=36                          (2 cores)
//! centroids (none)         0.035/1.31   0.201/1.24   0.053/1.27          –       –
//! shape, 4k parents, 60 it 0.039/1.38   0.0096/2.23  0.0070/2.26         0.54 MB 79 s
//! shape-rank, 40k, 60 it   0.021/1.57   0.0068/2.32  0.0060/2.56         20 MB*  27 min†
//! position, 40k, 60 it     0.012/2.06   0.0072/2.42  0.0055/2.76         20 MB   ≈ 15 min
//! position, 40k, 200 it    0.012/2.69   0.0065/3.00  0.0054/3.74         20 MB   ≈ 54 min
//! GBN optimizer itself     0.0002/3.81 (every N)
//! ```
//!
//! Sizes are decoded (every row); a format-3 file stores each column's distinct segments once
//! (the shipped position table: 9 136 … 14 867 distinct segments per column, 14.4 MB). \* 8 156 of its 15 059 rows occur (10.9 MB if stored compactly). † Shape stage and
//! shape-rank stage at 40 000 parents each (835 s + 769 s) while another build ran; r = 9 and
//! 27: 0.0090/2.06 and 0.0074/2.46.
//!
//! Shape-rank sits between the two at every column but r = 18 (P_low there is within the
//! realization noise): knowing the parent's rank halves column 1's P_low (0.039 → 0.021),
//! knowing its siblings too (position) nearly halves it again (0.012), for the same stored
//! size. The position key is the better one at every column (the shape key cannot improve
//! column 1 at all: one point per parent keyed by its shape alone stays where the centroid
//! was), and it fits the 32 MiB budget, so it is the one shipped (`blue`).
//! Window size matters as much for the fine keys' low columns, which have few points per
//! parent: with 20 000 parents a position-key row is seen about once, and column 1 of the
//! position key at 200 iterations has P_low 0.024 / radial peak 2.10; with 80 000 parents
//! 0.0077 / 2.46, 240 000: 0.0060 / 2.47 (column 9, 80 000 parents: peak 2.47 → 2.85). Hence
//! [`super::BakeParams::min_points`]: the shipped `blue` bakes columns 1–15 in windows of
//! 320 000 points (r = 1: 0.0061 / 2.62, r = 9: 0.0083 / 2.68).
//!
//! The step table (`step:0.4`, pair-correlation matching) ships with the position key too:
//! with the shape key its mean power below 0.9·ν0 was 0.103 at r = 1 and 0.055–0.068 at
//! r = 9 … 27 whatever the iterations; position key, windows of 320 000 points, 120
//! iterations: 0.038–0.047 at r = 1 … 36 (target ≤ 0.05).
//!
//! Long descents without [`super::peaks::PeakGuard`] crystallize some columns (r = 9:
//! radial peak 20.5 at 200 iterations, r = 3: 24); with it (the default) r = 9 at 200
//! iterations has P_low 0.0084 and radial peak 2.73 at f/√N = 1.08.

use crate::sampling::ParentKey;
use crate::tiling::{RuleLibrary, stationary_frequencies};

/// How a parent tile is keyed.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum KeyDesign {
    /// The parent's shape alone (S = 11·λ rows for trihexes): the coarsest key.
    Shape,
    /// The parent's shape and its rank in its own parent (S·λ rows, of which the pairs that
    /// occur are used: 8 156 of 15 059 for trihexes). It places the parent in its parent
    /// without fixing which siblings surround it: between [`KeyDesign::Shape`] and
    /// [`KeyDesign::Position`], which has one row per (grandparent shape, rank), i.e. one per
    /// (shape, rank) *and* sibling configuration.
    ShapeRank,
    /// The grandparent's shape and the parent's rank in it (S·λ rows). This fixes the parent's
    /// shape *and* its siblings, i.e. the part of its neighbourhood inside the grandparent: the
    /// depth-1 structural index of the supplement (Eq. 9) with the shape standing for the
    /// collar.
    Position,
}

impl KeyDesign {
    /// Every design, coarse to fine.
    pub const ALL: [KeyDesign; 3] = [KeyDesign::Shape, KeyDesign::ShapeRank, KeyDesign::Position];

    /// Its tag in table files.
    pub fn tag(self) -> u8 {
        match self {
            KeyDesign::Shape => 0,
            KeyDesign::Position => 1,
            KeyDesign::ShapeRank => 2,
        }
    }

    /// The design of a file tag.
    pub fn from_tag(tag: u8) -> Option<KeyDesign> {
        KeyDesign::ALL.into_iter().find(|d| d.tag() == tag)
    }

    /// Its name in reports and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            KeyDesign::Shape => "shape",
            KeyDesign::Position => "position",
            KeyDesign::ShapeRank => "shape-rank",
        }
    }

    /// The design named `name`.
    pub fn parse(name: &str) -> Option<KeyDesign> {
        KeyDesign::ALL.into_iter().find(|d| d.name() == name)
    }

    /// Number of rows for a library with `shapes` shapes and subdivision factor `lambda`.
    pub fn rows(self, shapes: usize, lambda: usize) -> usize {
        match self {
            KeyDesign::Shape => shapes,
            KeyDesign::ShapeRank | KeyDesign::Position => shapes * lambda,
        }
    }

    /// The row of `parent` (< [`KeyDesign::rows`]).
    #[inline]
    pub fn row(self, parent: ParentKey, lambda: usize) -> usize {
        match self {
            KeyDesign::Shape => parent.shape.index(),
            KeyDesign::ShapeRank => parent.shape.index() * lambda + parent.rank as usize,
            KeyDesign::Position => parent.parent_shape.index() * lambda + parent.rank as usize,
        }
    }

    /// The row of child `rank` of a parent keyed `parent` (the key that child has when it is a
    /// parent itself): what column λ of `parent` derives from.
    pub fn child_row(self, library: &RuleLibrary, parent: ParentKey, rank: usize) -> usize {
        let child = library.rule(parent.shape).children()[rank].shape;
        let lambda = library.subdivision().lambda() as usize;
        self.row(ParentKey { shape: child, rank: rank as u32, parent_shape: parent.shape }, lambda)
    }

    /// The share of the tiling's parents that read each row, in the limit of a large region
    /// (sums to 1): every grandparent of shape g has one parent of each rank j, of the shape
    /// of its rule's child j, so row(shape, j, g) gets the stationary frequency of g
    /// ([`crate::tiling::stationary_frequencies`]) divided by λ. Rows no tiling reads get 0.
    pub fn row_frequencies(self, library: &RuleLibrary) -> Vec<f64> {
        let rules = library.rules();
        let lambda = library.subdivision().lambda() as usize;
        let shape_frequency = stationary_frequencies(rules.len(), lambda, |s| rules[s].children());
        let mut rows = vec![0.0; self.rows(rules.len(), lambda)];
        for (g, f) in rules.iter().zip(&shape_frequency) {
            for (j, c) in g.children().iter().enumerate() {
                let key = ParentKey { shape: c.shape, rank: j as u32, parent_shape: g.shape() };
                rows[self.row(key, lambda)] += f / lambda as f64;
            }
        }
        rows
    }

    /// A representative parent of every row: `keys()[row(k)] == k`'s row. For
    /// [`KeyDesign::Position`] the parent's shape follows from the grandparent's rule; for
    /// [`KeyDesign::ShapeRank`] the grandparent is the first shape (in index order) with that
    /// child at that rank, or the parent's own shape for a pair that never occurs (a row no
    /// tiling reads, which keeps its starting offsets).
    pub fn parents(self, library: &RuleLibrary) -> Vec<ParentKey> {
        let rules = library.rules();
        match self {
            KeyDesign::Shape => rules
                .iter()
                .map(|r| ParentKey { shape: r.shape(), rank: 0, parent_shape: r.shape() })
                .collect(),
            KeyDesign::ShapeRank => {
                let lambda = library.subdivision().lambda() as usize;
                let mut keys: Vec<ParentKey> = rules
                    .iter()
                    .flat_map(|r| {
                        (0..lambda).map(|j| ParentKey {
                            shape: r.shape(),
                            rank: j as u32,
                            parent_shape: r.shape(),
                        })
                    })
                    .collect();
                let mut seen = vec![false; keys.len()];
                for g in rules {
                    for (j, c) in g.children().iter().enumerate() {
                        let row = c.shape.index() * lambda + j;
                        if !std::mem::replace(&mut seen[row], true) {
                            keys[row].parent_shape = g.shape();
                        }
                    }
                }
                keys
            }
            KeyDesign::Position => rules
                .iter()
                .flat_map(|g| {
                    g.children().iter().enumerate().map(move |(j, c)| ParentKey {
                        shape: c.shape,
                        rank: j as u32,
                        parent_shape: g.shape(),
                    })
                })
                .collect(),
        }
    }
}

//! Checks of the tiling invariants: simple regions (connected, hole-free), hextile sizes and
//! the exact partition of the plane.

use std::fmt;

use super::{Hextiling, TilingError};
use crate::lattice::{Cell, hex_ball};

/// Why a set of cells is not a simply connected region (a topological disc).
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum RegionDefect {
    /// No cells at all.
    Empty,
    /// A cell listed twice.
    Duplicate {
        /// The repeated cell.
        cell: Cell,
    },
    /// The cells fall into several 6-connected components (e.g. an isolated hexagon).
    Disconnected {
        /// Number of components (≥ 2).
        components: usize,
    },
    /// The complement has bounded components.
    Holes {
        /// Number of holes (≥ 1).
        holes: usize,
    },
}

impl fmt::Display for RegionDefect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            RegionDefect::Empty => write!(f, "no cells"),
            RegionDefect::Duplicate { cell } => write!(f, "cell {cell} listed twice"),
            RegionDefect::Disconnected { components } => write!(f, "{components} connected components"),
            RegionDefect::Holes { holes } => write!(f, "{holes} holes"),
        }
    }
}

/// Why an irregular hextile shape is invalid.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum HextileDefect {
    /// It does not have λ cells.
    WrongSize {
        /// Its number of cells.
        cells: usize,
        /// λ.
        expected: usize,
    },
    /// It is not a simply connected region.
    Region(RegionDefect),
}

impl fmt::Display for HextileDefect {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            HextileDefect::WrongSize { cells, expected } => write!(f, "{cells} cells instead of {expected}"),
            HextileDefect::Region(d) => write!(f, "{d}"),
        }
    }
}

/// A dense map over the axial parallelogram [q0, q0 + width) × [r0, r0 + height): the
/// validator's sets are small and compact, where this is far faster than hashing.
struct Grid<T> {
    q0: i64,
    r0: i64,
    width: usize,
    height: usize,
    data: Vec<T>,
}

impl<T: Clone> Grid<T> {
    /// The grid covering `cells` with `margin` extra cells on every side, filled with `fill`.
    fn covering(cells: &[Cell], margin: i64, fill: T) -> Grid<T> {
        let (mut qmin, mut qmax, mut rmin, mut rmax) = (i64::MAX, i64::MIN, i64::MAX, i64::MIN);
        for c in cells {
            qmin = qmin.min(c.q());
            qmax = qmax.max(c.q());
            rmin = rmin.min(c.r());
            rmax = rmax.max(c.r());
        }
        let width = (qmax - qmin + 1 + 2 * margin) as usize;
        let height = (rmax - rmin + 1 + 2 * margin) as usize;
        Grid { q0: qmin - margin, r0: rmin - margin, width, height, data: vec![fill; width * height] }
    }

    fn index(&self, c: Cell) -> Option<usize> {
        let (i, j) = (c.q() - self.q0, c.r() - self.r0);
        (i >= 0 && j >= 0 && (i as usize) < self.width && (j as usize) < self.height)
            .then(|| i as usize * self.height + j as usize)
    }

    fn cell(&self, index: usize) -> Cell {
        Cell::new(self.q0 + (index / self.height) as i64, self.r0 + (index % self.height) as i64)
    }
}

impl Grid<u8> {
    /// Number of 6-connected components of the cells whose value is `value`.
    fn components(&self, value: u8) -> usize {
        let mut seen = vec![false; self.data.len()];
        let mut stack = Vec::new();
        let mut count = 0;
        for start in 0..self.data.len() {
            if self.data[start] != value || seen[start] {
                continue;
            }
            count += 1;
            seen[start] = true;
            stack.push(start);
            while let Some(i) = stack.pop() {
                let c = self.cell(i);
                for d in Cell::NEIGHBOR_OFFSETS {
                    if let Some(j) = self.index(c + d)
                        && self.data[j] == value
                        && !seen[j]
                    {
                        seen[j] = true;
                        stack.push(j);
                    }
                }
            }
        }
        count
    }
}

/// `None` if `cells` is a simply connected region (non-empty, no duplicates, 6-connected, no
/// holes), else the first defect found.
///
/// Holes: the complement is taken inside the axial bounding parallelogram of the shape grown
/// by one cell; its outer layer is one connected ring outside the shape, so every complement
/// component but the one holding that ring is a hole. On the hex lattice 6-connectivity is
/// its own dual, so "connected with connected complement" is exactly "a disc". Cells must be
/// well inside the coordinate range and the set compact (the work is proportional to its
/// bounding parallelogram).
pub fn region_defect(cells: &[Cell]) -> Option<RegionDefect> {
    if cells.is_empty() {
        return Some(RegionDefect::Empty);
    }
    const OUT: u8 = 0;
    const IN: u8 = 1;
    let mut grid = Grid::covering(cells, 1, OUT);
    for &c in cells {
        let i = grid.index(c).expect("the grid covers its cells");
        if grid.data[i] == IN {
            return Some(RegionDefect::Duplicate { cell: c });
        }
        grid.data[i] = IN;
    }
    let k = grid.components(IN);
    if k > 1 {
        return Some(RegionDefect::Disconnected { components: k });
    }
    let holes = grid.components(OUT) - 1;
    if holes > 0 { Some(RegionDefect::Holes { holes }) } else { None }
}

/// What [`Hextiling::validate`] checked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ValidationReport {
    /// Hextile classes checked for size and shape (λ).
    pub classes: usize,
    /// Level-k hexes whose irregular hextiles were laid out in the partition check.
    pub hextiles: usize,
    /// Level-(k+1) cells proven to lie in exactly one irregular hextile.
    pub cells: usize,
}

impl Hextiling {
    /// Checks Lemma 1's promises on this tiling, for every class and across a region that
    /// holds every class with all its neighbours (hence, by periodicity of the pattern, for
    /// the whole plane):
    ///
    /// 1. every class's irregular hextile has λ cells and is a simply connected region
    ///    ([`region_defect`]);
    /// 2. laying out the irregular hextiles of the level-k hexes of hex norm ≤ n + 1 covers
    ///    every level-(k+1) cell of the regular hextiles of hex norm ≤ n exactly once
    ///    (the ball of radius n − 1 is a complete residue system, so every class occurs with
    ///    its neighbours), and each covered cell's [`Hextiling::irregular_parent`] is the
    ///    hextile that covers it.
    ///
    /// Errors: [`TilingError::InvalidHextile`], [`TilingError::Overlap`],
    /// [`TilingError::Uncovered`], [`TilingError::OwnerMismatch`].
    pub fn validate(&self) -> Result<ValidationReport, TilingError> {
        let s = self.subdivision();
        let lambda = s.class_count();
        for class in s.classes() {
            let cells = self.shape(class).cells();
            if cells.len() != lambda {
                return Err(TilingError::InvalidHextile {
                    class: class.index(),
                    defect: HextileDefect::WrongSize { cells: cells.len(), expected: lambda },
                });
            }
            if let Some(d) = region_defect(cells) {
                return Err(TilingError::InvalidHextile {
                    class: class.index(),
                    defect: HextileDefect::Region(d),
                });
            }
        }
        let radius = i64::from(s.n()) + 1;
        let mut laid = Vec::new();
        let mut hextiles = 0;
        for z in hex_ball(radius) {
            hextiles += 1;
            for w in self.irregular_hextile(z)? {
                let p = self.irregular_parent(w);
                if p != z {
                    return Err(TilingError::OwnerMismatch { cell: w, hextile: z, irregular_parent: p });
                }
                laid.push((w, z));
            }
        }
        let cells_laid: Vec<Cell> = laid.iter().map(|&(w, _)| w).collect();
        let mut owner: Grid<Option<Cell>> = Grid::covering(&cells_laid, 0, None);
        for &(w, z) in &laid {
            let i = owner.index(w).expect("the grid covers its cells");
            if let Some(first) = owner.data[i] {
                return Err(TilingError::Overlap { cell: w, first, second: z });
            }
            owner.data[i] = Some(z);
        }
        let mut cells = 0;
        for z in hex_ball(radius - 1) {
            for w in s.children(z)? {
                if owner.index(w).and_then(|i| owner.data[i]).is_none() {
                    return Err(TilingError::Uncovered { cell: w });
                }
                cells += 1;
            }
        }
        Ok(ValidationReport { classes: lambda, hextiles, cells })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(v: &[(i64, i64)]) -> Vec<Cell> {
        v.iter().map(|&(q, r)| Cell::new(q, r)).collect()
    }

    #[test]
    fn region_defects() {
        assert_eq!(region_defect(&[]), Some(RegionDefect::Empty));
        assert_eq!(region_defect(&cells(&[(0, 0)])), None);
        assert_eq!(region_defect(&cells(&[(0, 0), (1, 0), (0, 1)])), None);
        assert_eq!(
            region_defect(&cells(&[(0, 0), (0, 0)])),
            Some(RegionDefect::Duplicate { cell: Cell::ORIGIN })
        );
        assert_eq!(
            region_defect(&cells(&[(0, 0), (2, 0)])),
            Some(RegionDefect::Disconnected { components: 2 })
        );
        // The six neighbours of the origin: a ring with one hole.
        let ring: Vec<Cell> = Cell::ORIGIN.neighbors().to_vec();
        assert_eq!(region_defect(&ring), Some(RegionDefect::Holes { holes: 1 }));
        // A ring minus one cell is a disc again.
        assert_eq!(region_defect(&ring[1..]), None);
        // Two cells touching only across a gap are not connected on the hex lattice.
        assert_eq!(
            region_defect(&cells(&[(0, 0), (1, 1)])),
            Some(RegionDefect::Disconnected { components: 2 })
        );
    }
}

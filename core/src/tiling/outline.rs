//! Tile outlines: the boundary polygon of every level-K tile of one root's tree that meets a
//! region, in the sampler's unit-square coordinates (x right, y up), for drawing tile borders
//! beside the samples (the SVG export's `%` layer).
//!
//! A hex of level-K cell c has its centre at `unit_from_level0(frame.level0_from_cell(c))`
//! and its corner j (between neighbours j and j + 1) at c + (N_j + N_{j+1})/3 in level-K
//! lattice units, as `trihex tiles` and the app's overlay draw them. A tile's outline is the
//! chain of its hexes' edges that face a hex of another tile, counter-clockwise; polyhexes of
//! m ≤ 4 cells have no holes, so it is one closed loop.

use super::traverse::{
    HEX_CIRCUMRADIUS, Query, ROOT_SIDE, Rect, Root, TraverseError, Traverser, unit_from_level0,
};
use super::{RuleLibrary, ShapeId};
use crate::DVec2;
use crate::lattice::Cell;

/// Corner j of cell c (between neighbours j and j + 1, counter-clockwise from the (1, 0)
/// direction; j taken mod 6) as an exact point of the one-third lattice: 3c + N_j + N_{j+1}.
pub fn corner3(c: Cell, j: usize) -> Cell {
    let n = Cell::NEIGHBOR_OFFSETS;
    Cell::new(3 * c.q() + n[j % 6].q() + n[(j + 1) % 6].q(), 3 * c.r() + n[j % 6].r() + n[(j + 1) % 6].r())
}

/// One tile's outline.
#[derive(Clone, Debug, PartialEq)]
pub struct Outline {
    /// The tile's shape.
    pub shape: ShapeId,
    /// Its rank in its parent.
    pub rank: u32,
    /// The boundary corners, counter-clockwise, unit-square coordinates; the loop closes
    /// from the last corner back to the first.
    pub corners: Vec<DVec2>,
}

/// The boundary of a polyhex (cells of one level, m ≤ 4, so without holes) as one
/// counter-clockwise loop of exact one-third-lattice corners ([`corner3`]); the loop closes
/// from the last corner back to the first. Empty for no cells.
pub fn boundary3(hexes: &[Cell]) -> Vec<Cell> {
    // The edge facing neighbour j of hex c runs from corner j − 1 to corner j; the boundary
    // edges are those facing a cell outside the polyhex, and each ends where exactly one other
    // starts.
    let mut edges: Vec<(Cell, Cell)> = Vec::with_capacity(6 * hexes.len());
    for &c in hexes {
        for (j, &n) in Cell::NEIGHBOR_OFFSETS.iter().enumerate() {
            if !hexes.contains(&(c + n)) {
                edges.push((corner3(c, j + 5), corner3(c, j)));
            }
        }
    }
    let Some(&(start, _)) = edges.first() else { return Vec::new() };
    let mut corners = Vec::with_capacity(edges.len());
    let mut at = start;
    for _ in 0..edges.len() {
        let Some(&(_, next)) = edges.iter().find(|e| e.0 == at) else { break };
        corners.push(at);
        at = next;
        if at == start {
            break;
        }
    }
    corners
}

/// The outlines of the level-`level` tiles of the tree of `Root::from_seed(library, seed)`
/// with a hex meeting `region`, in traversal order. Errors: a level the lattice cannot hold,
/// or a traversal failure.
pub fn tile_outlines(
    library: &RuleLibrary,
    seed: u64,
    level: u32,
    region: Rect,
) -> Result<Vec<Outline>, TraverseError> {
    let frame = library.subdivision().level_frame(level)?;
    let reach = HEX_CIRCUMRADIUS * frame.scale() / ROOT_SIDE;
    let mut out = Vec::new();
    let mut traverser = Traverser::new(library, Root::from_seed(library, seed));
    traverser.visit(&Query::level(level, region), |v| {
        let hexes = library.tile_hexes(&v.tile);
        let meets =
            hexes.iter().any(|&c| region.meets_disc(unit_from_level0(frame.level0_from_cell(c)), reach));
        if !meets {
            return;
        }
        let corners = boundary3(&hexes)
            .into_iter()
            .map(|p3| unit_from_level0(frame.level0_from_local(p3.center() / 3.0)))
            .collect();
        out.push(Outline { shape: v.tile.shape, rank: v.rank, corners });
    })?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tiling::{LibraryKey, library};

    /// The shoelace area of a closed loop (positive when counter-clockwise).
    fn area(p: &[DVec2]) -> f64 {
        (0..p.len()).map(|i| p[i].perp_dot(p[(i + 1) % p.len()])).sum::<f64>() / 2.0
    }

    #[test]
    fn outlines_are_closed_loops_of_the_tiles_area_covering_the_region() {
        let lib = library(LibraryKey::default()).unwrap();
        let level = 3;
        let region = Rect::new(DVec2::splat(0.3), DVec2::splat(0.6)).unwrap();
        let outlines = tile_outlines(lib, 1, level, region).unwrap();
        assert!(outlines.len() > 100, "{} tiles", outlines.len());
        let frame = lib.subdivision().level_frame(level).unwrap();
        let m = lib.shapes().polyhexes().cell_count();
        // One hex of level K: side s = circumradius, area (3√3/2)·s².
        let s = HEX_CIRCUMRADIUS * frame.scale() / ROOT_SIDE;
        let hex_area = 1.5 * 3f64.sqrt() * s * s;
        for o in &outlines {
            // m ≤ 4 hexes: a loop of 6 + 4(m − 1) corners at most, counter-clockwise, with the
            // area of m hexes (the control, a loop missing a corner, would not have it).
            assert!(
                o.corners.len() >= 6 && o.corners.len() <= 6 + 4 * (m - 1),
                "{} corners",
                o.corners.len()
            );
            let a = area(&o.corners);
            assert!((a / (m as f64 * hex_area) - 1.0).abs() < 1e-9, "area {a} for {m} hexes of {hex_area}");
            let short = &o.corners[..o.corners.len() - 1];
            assert!((area(short) / (m as f64 * hex_area) - 1.0).abs() > 1e-3, "the control keeps the area");
        }
        // Together they cover the region: their areas add up to at least its area.
        let total: f64 = outlines.iter().map(|o| area(&o.corners)).sum();
        assert!(total >= 0.09, "tiles cover {total} of the 0.09 region");
        // The same tree as the sampler's: a deeper region gives more, smaller tiles.
        let finer = tile_outlines(lib, 1, level + 1, region).unwrap();
        assert!(finer.len() > 20 * outlines.len());
        assert!(tile_outlines(lib, 1, 99, region).is_err(), "a level beyond the lattice is refused");
    }

    #[test]
    fn the_boundary_of_one_hex_is_its_six_corners_and_of_two_their_ten() {
        let c = Cell::new(2, -1);
        // Corners 5, 0, 1, …, 4: counter-clockwise from the edge facing neighbour 0.
        assert_eq!(boundary3(&[c]), (0..6).map(|j| corner3(c, j + 5)).collect::<Vec<_>>());
        let pair = [c, c + Cell::NEIGHBOR_OFFSETS[0]];
        let loop2 = boundary3(&pair);
        assert_eq!(loop2.len(), 10);
        // The shared edge's ends are on the loop, its interior is not crossed: every corner once.
        let mut sorted = loop2.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(sorted.len(), 10);
        assert!(boundary3(&[]).is_empty());
    }
}

//! Starting a column's bake from a Gaussian-blue-noise point set ([`BakeParams::gbn_start`]).
//!
//! A bake normally starts every entry at its child's centroid: the window's points then sit
//! on the children's hex lattice, and the descent keeps much of that order (column 36 of `blue`
//! as first baked, N = 4096 windows: its radial peak was narrower than the GBN optimizer's, too
//! high at 1.02 √N and too low at 1.11 √N). Here the window is first covered by the GBN
//! optimizer's own output at the column's density, each point of the column (every parent's
//! `column` lowest-ranked children) takes the nearest free GBN point near its start, in a
//! hashed order, and each entry starts at the mean offset of its instances in the window:
//! the descent then begins from an amorphous pattern instead of a lattice.
//!
//! Units: the window's (level-(k + 1) lattice units); offsets as in [`super::OffsetLut`].
//!
//! [`BakeParams::gbn_start`]: super::BakeParams::gbn_start

use super::window::Window;
use crate::DVec2;
use crate::optimize::{GbnParams, OptimizeError, gbn_points};
use crate::seed::splitmix64;

/// How far (in cells of one mean spacing, per axis) a point looks for a free GBN point: a
/// point that finds none keeps its entry's current value.
const SEARCH_CELLS: usize = 2;

/// Per slot of `column` (row · `column` + rank, as `starts`), the mean over the window's
/// instances of the offset that puts the point on its matched GBN point, within ±`reach`
/// per axis of its start (`starts`, same slots); None for a slot the window does not show or
/// whose instances found no free GBN point. A pure function of the window, column and seed.
pub(super) fn gbn_start(
    window: &Window,
    column: usize,
    starts: &[DVec2],
    reach: f64,
    seed: u64,
) -> Result<Vec<Option<DVec2>>, OptimizeError> {
    let slot = |p: usize, rank: usize| window.row(p) * column + rank;
    let place = |p: usize, rank: usize| window.child(p, rank) + starts[slot(p, rank)];
    let spacing = window.spacing(column);
    // The GBN set covers the square around every start, half a spacing wider on each side.
    let (mut lo, mut hi) = (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY));
    for p in 0..window.len() {
        for rank in 0..column {
            lo = lo.min(place(p, rank));
            hi = hi.max(place(p, rank));
        }
    }
    let side = (hi - lo).max_element() + spacing;
    lo -= DVec2::splat(spacing / 2.0);
    let n = ((side / spacing).powi(2)).round().max(1.0) as usize;
    let points: Vec<DVec2> = gbn_points(n, splitmix64(seed ^ column as u64), &GbnParams::default())?
        .into_iter()
        .map(|u| lo + u * side)
        .collect();
    // A grid of one spacing per cell over the square, points in index order.
    let cells = (side / spacing).ceil().max(1.0) as usize;
    let cell_of = |x: DVec2| {
        let c = ((x - lo) / spacing).floor();
        let max = (cells - 1) as f64;
        (c.x.clamp(0.0, max) as usize, c.y.clamp(0.0, max) as usize)
    };
    let mut grid: Vec<Vec<u32>> = vec![Vec::new(); cells * cells];
    for (j, &x) in points.iter().enumerate() {
        let (cx, cy) = cell_of(x);
        grid[cy * cells + cx].push(j as u32);
    }
    // Points claim their nearest free GBN point in a hashed order (no region of the window
    // claims first).
    let mut order: Vec<(u64, u32, u32)> = (0..window.len())
        .flat_map(|p| {
            (0..column)
                .map(move |rank| (splitmix64(seed ^ (p * column + rank) as u64), p as u32, rank as u32))
        })
        .collect();
    order.sort_unstable();
    let mut taken = vec![false; points.len()];
    let mut sum = vec![DVec2::ZERO; starts.len()];
    let mut count = vec![0u32; starts.len()];
    for &(_, p, rank) in &order {
        let (p, rank) = (p as usize, rank as usize);
        let at = place(p, rank);
        let (cx, cy) = cell_of(at);
        let mut best: Option<(f64, usize)> = None;
        for y in cy.saturating_sub(SEARCH_CELLS)..(cy + SEARCH_CELLS + 1).min(cells) {
            for x in cx.saturating_sub(SEARCH_CELLS)..(cx + SEARCH_CELLS + 1).min(cells) {
                for &j in &grid[y * cells + x] {
                    let d = points[j as usize].distance_squared(at);
                    if !taken[j as usize] && best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, j as usize));
                    }
                }
            }
        }
        if let Some((_, j)) = best {
            taken[j] = true;
            let s = slot(p, rank);
            sum[s] += starts[s] + (points[j] - at).clamp(DVec2::splat(-reach), DVec2::splat(reach));
            count[s] += 1;
        }
    }
    Ok(sum.iter().zip(&count).map(|(&s, &c)| (c > 0).then(|| s / f64::from(c))).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lut::KeyDesign;
    use crate::lut::table::{MAX_STEPS, quantum};
    use crate::tiling::shipped::{LibraryKey, library};

    /// Every matched entry lies within reach of its start; most slots the window shows get
    /// one; the result does not depend on the thread count; and the start leaves the lattice
    /// (RMS move over a quarter spacing) as a blue-noise pattern: its points keep their
    /// neighbours apart (mean nearest-neighbour distance over 0.7 spacings; control: the same
    /// moves in hashed directions bring neighbours at least 0.1 spacings closer).
    #[test]
    fn entries_start_within_reach_on_an_amorphous_pattern() {
        let lib = library(LibraryKey::default()).unwrap();
        let window = Window::build(lib, KeyDesign::Shape, 120, DVec2::splat(0.5), 3, 1.0).unwrap();
        let column = 36;
        let rows = KeyDesign::Shape.rows(lib.rules().len(), window.lambda());
        let starts = vec![DVec2::ZERO; rows * column];
        let reach = (MAX_STEPS - 0.5) * quantum(lib, column);
        let start = gbn_start(&window, column, &starts, reach, 7).unwrap();
        let one = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
        assert_eq!(one.install(|| gbn_start(&window, column, &starts, reach, 7).unwrap()), start);
        let shown: std::collections::BTreeSet<usize> = (0..window.len())
            .flat_map(|p| (0..column).map(move |r| (p, r)))
            .map(|(p, r)| window.row(p) * column + r)
            .collect();
        let matched = shown.iter().filter(|&&s| start[s].is_some()).count();
        assert!(matched as f64 >= 0.95 * shown.len() as f64, "{matched} of {} slots matched", shown.len());
        assert!(start.iter().flatten().all(|d| d.x.abs() <= reach && d.y.abs() <= reach));
        // The interior points at an offset per slot: mean nearest-neighbour distance and RMS
        // move from the centroid, in mean spacings.
        let spacing = window.spacing(column);
        let measure = |offset: &dyn Fn(usize) -> DVec2| {
            let slots: Vec<(DVec2, DVec2)> = (0..window.len())
                .filter(|&p| window.is_inner(p))
                .flat_map(|p| (0..column).map(move |r| (p, r)))
                .map(|(p, r)| {
                    let d = offset(window.row(p) * column + r);
                    (window.child(p, r) + d, d)
                })
                .collect();
            let nearest = |i: usize| {
                let a = slots[i].0;
                (0..slots.len())
                    .filter(|&j| j != i)
                    .map(|j| a.distance(slots[j].0))
                    .fold(f64::INFINITY, f64::min)
            };
            let n = slots.len() as f64;
            let mean_nn = (0..slots.len()).map(nearest).sum::<f64>() / n / spacing;
            let rms = (slots.iter().map(|s| s.1.length_squared()).sum::<f64>() / n).sqrt() / spacing;
            (mean_nn, rms)
        };
        let (nn, moved) = measure(&|s| start[s].unwrap_or(DVec2::ZERO));
        // Control: each slot moved as far, in a hashed direction (white-noise-like moves).
        let (white_nn, _) = measure(&|s| {
            let h = splitmix64(s as u64);
            let angle = (h >> 11) as f64 / (1u64 << 53) as f64 * std::f64::consts::TAU;
            DVec2::from_angle(angle)
                * moved
                * spacing
                * std::f64::consts::SQRT_2
                * ((h & 0xff) as f64 / 255.0)
        });
        assert!(moved > 0.25, "the start leaves the lattice: RMS move {moved:.3} spacings");
        assert!(
            nn > 0.7 && nn > white_nn + 0.1,
            "mean nearest-neighbour distance {nn:.3} spacings, against {white_nn:.3} for hashed moves"
        );
    }
}

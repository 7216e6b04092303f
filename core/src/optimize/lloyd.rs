//! Lloyd relaxation (centroidal Voronoi tessellation) on the unit torus [0, 1)², with spade's
//! Delaunay triangulation.
//!
//! Each iteration bulk-loads a Delaunay triangulation of the points and of their periodic
//! copies x + (a, b), (a, b) ∈ {−1, 0, 1}², that fall within a margin m of the unit square
//! (m = [`MARGIN_SPACINGS`] mean spacings 1/√N, doubled up to 1 when needed). The Voronoi cell
//! of each original point is the polygon of the circumcentres of its Delaunay triangles, in
//! counter-clockwise order; it is the true periodic cell when every one of those triangles has
//! its circumdisk inside [−m, 1 + m]² (no missing copy can then lie in it), which is checked.
//! Each point then moves to the centroid of its cell and is wrapped into [0, 1)².
//!
//! The triangulation is built on one thread; cells are evaluated in parallel and combined in
//! input order, so results do not depend on the rayon thread count.

use rayon::prelude::*;
use spade::handles::FixedVertexHandle;
use spade::{DelaunayTriangulation, Point2, Triangulation};

use super::error::{OptimizeError, check_distinct, check_finite};
use crate::DVec2;
use crate::torus::wrap_point;

/// Initial margin of periodic copies around the unit square, in mean spacings 1/√N.
///
/// Origin: measured on 10 seeds at N = 100, 1000, 4096 and 65536: white noise is certified at
/// 4 spacings in every case (at 3 in only 5–10 of 10, since its large empty circles reach
/// further), Gaussian blue noise already at 1.5. The copies add ≈ 4·m·√N points (6% at
/// N = 65536); a failed check doubles the margin (up to 1) and rebuilds.
pub const MARGIN_SPACINGS: f64 = 4.0;

/// Largest accepted |Σ cell areas − 1| (unit-torus units²); rounding gives ≈ 10⁻¹⁴.
const AREA_TOLERANCE: f64 = 1e-9;

/// The fewest points [`lloyd`] accepts.
pub const MIN_POINTS: usize = 3;

/// Parameters of [`lloyd`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LloydParams {
    /// Number of Lloyd steps (0 returns the wrapped input).
    pub iterations: usize,
}

impl Default for LloydParams {
    /// 50 iterations (the energy then changes by < 10⁻³ relative per step from white noise at
    /// N = 4096; Lloyd converges slowly after that).
    fn default() -> Self {
        Self { iterations: 50 }
    }
}

/// The result of [`lloyd_with_report`].
#[derive(Clone, Debug, PartialEq)]
pub struct LloydReport {
    /// The relaxed points, in input order, in [0, 1)².
    pub points: Vec<DVec2>,
    /// CVT energy Σ_i ∫_{V_i} |x − x_i|² dx of the input and of every iterate (length
    /// iterations + 1), in unit-torus units⁴ (the hexagonal lattice has
    /// 2G/N with G = 5/(36√3) its dimensionless second moment: ≈ 0.1604/N).
    pub energy: Vec<f64>,
}

/// Runs `params.iterations` Lloyd steps from `initial` (taken modulo 1) and returns the points
/// in input order, every one in [0, 1)².
///
/// Errors: fewer than [`MIN_POINTS`] points, a non-finite point, two points that coincide on
/// the torus, or a configuration whose periodic Voronoi diagram cannot be built
/// ([`OptimizeError::Degenerate`]). Coordinates below 2⁻¹⁴² in magnitude are taken as 0 (spade's
/// range).
pub fn lloyd(initial: &[DVec2], params: &LloydParams) -> Result<Vec<DVec2>, OptimizeError> {
    let mut points = prepare(initial)?;
    for _ in 0..params.iterations {
        let (moved, _) = step(&points)?;
        points = moved;
    }
    Ok(points)
}

/// [`lloyd`] that also records the CVT energy of every iterate (one more Voronoi diagram).
pub fn lloyd_with_report(initial: &[DVec2], params: &LloydParams) -> Result<LloydReport, OptimizeError> {
    let mut points = prepare(initial)?;
    let mut energy = Vec::with_capacity(params.iterations + 1);
    for t in 0..=params.iterations {
        let (moved, e) = step(&points)?;
        energy.push(e);
        if t < params.iterations {
            points = moved;
        }
    }
    Ok(LloydReport { points, energy })
}

/// The CVT energy of `points` (see [`LloydReport::energy`]); same errors as [`lloyd`].
pub fn cvt_energy(points: &[DVec2]) -> Result<f64, OptimizeError> {
    Ok(step(&prepare(points)?)?.1)
}

/// Validates and wraps the input: at least [`MIN_POINTS`], finite, no duplicates on the torus.
fn prepare(initial: &[DVec2]) -> Result<Vec<DVec2>, OptimizeError> {
    if initial.len() < MIN_POINTS {
        return Err(OptimizeError::TooFewPoints { n: initial.len(), min: MIN_POINTS });
    }
    check_finite(initial)?;
    let points: Vec<DVec2> = initial.iter().map(|&p| flush_tiny(wrap_point(p))).collect();
    check_distinct(&points)?;
    Ok(points)
}

/// Spade rejects coordinates of magnitude in (0, 2⁻¹⁴²); such values are taken as 0.
fn flush_tiny(p: DVec2) -> DVec2 {
    let f = |t: f64| if t.abs() < spade::MIN_ALLOWED_VALUE { 0.0 } else { t };
    DVec2::new(f(p.x), f(p.y))
}

/// One Lloyd step from wrapped, distinct points: (the moved points, the CVT energy before it).
fn step(points: &[DVec2]) -> Result<(Vec<DVec2>, f64), OptimizeError> {
    let n = points.len();
    let mut margin = (MARGIN_SPACINGS / (n as f64).sqrt()).min(1.0);
    loop {
        if let Some(cells) = cells_with_margin(points, margin)? {
            // Invariant: the cells partition the torus (a cheap check of the whole diagram).
            let area: f64 = cells.iter().map(|c| c.area).sum();
            if (area - 1.0).abs() > AREA_TOLERANCE {
                return Err(OptimizeError::Degenerate(format!(
                    "the Voronoi cells cover an area of {area}, not 1"
                )));
            }
            let energy = cells.iter().map(|c| c.second_moment).sum();
            let moved = points.iter().zip(&cells).map(|(&p, c)| wrap_point(p + c.centroid)).collect();
            return Ok((moved, energy));
        }
        if margin >= 1.0 {
            return Err(OptimizeError::Degenerate(
                "some Voronoi cell is not bounded by the periodic copies (points nearly collinear?)".into(),
            ));
        }
        margin = (2.0 * margin).min(1.0);
    }
}

/// A Voronoi cell relative to its site.
#[derive(Clone, Copy, Debug)]
struct Cell {
    /// Centroid minus site, unit-torus units.
    centroid: DVec2,
    /// Area of the cell, unit-torus units².
    area: f64,
    /// ∫_cell |x − site|² dx, unit-torus units⁴.
    second_moment: f64,
}

/// The Voronoi cells of all points with copies within `margin`, or `None` when some cell is not
/// certified by the circumdisk check (the margin must grow).
fn cells_with_margin(points: &[DVec2], margin: f64) -> Result<Option<Vec<Cell>>, OptimizeError> {
    let n = points.len();
    let mut vertices: Vec<Point2<f64>> = points.iter().map(|p| Point2::new(p.x, p.y)).collect();
    let (lo, hi) = (-margin, 1.0 + margin);
    for &p in points {
        for b in -1..=1 {
            for a in -1..=1 {
                if a == 0 && b == 0 {
                    continue;
                }
                let q = p + DVec2::new(a as f64, b as f64);
                if q.x >= lo && q.x <= hi && q.y >= lo && q.y <= hi {
                    vertices.push(Point2::new(q.x, q.y));
                }
            }
        }
    }
    let total = vertices.len();
    let tri = DelaunayTriangulation::<Point2<f64>>::bulk_load_stable(vertices)
        .map_err(|e| OptimizeError::Degenerate(format!("Delaunay triangulation failed: {e:?}")))?;
    if tri.num_vertices() != total {
        return Err(OptimizeError::Degenerate(format!(
            "{} of {total} vertices were merged as duplicates",
            total - tri.num_vertices()
        )));
    }
    let cells: Vec<Option<Cell>> =
        (0..n).into_par_iter().map(|i| cell_of(&tri, i, points[i], lo, hi)).collect();
    Ok(cells.into_iter().collect())
}

/// The certified Voronoi cell of vertex `i` (site `site`), or `None`.
fn cell_of(
    tri: &DelaunayTriangulation<Point2<f64>>,
    i: usize,
    site: DVec2,
    lo: f64,
    hi: f64,
) -> Option<Cell> {
    let v = tri.vertex(FixedVertexHandle::from_index(i));
    let mut first: Option<DVec2> = None;
    let mut prev: Option<DVec2> = None;
    let (mut area2, mut cx, mut cy, mut moment12) = (0.0, 0.0, 0.0, 0.0);
    let mut add = |a: DVec2, b: DVec2| {
        let cross = a.perp_dot(b);
        area2 += cross;
        cx += (a.x + b.x) * cross;
        cy += (a.y + b.y) * cross;
        moment12 += cross * (a.length_squared() + b.length_squared() + a.dot(b));
    };
    for edge in v.out_edges() {
        let face = edge.face().as_inner()?;
        let (c, r2) = face.circumcircle();
        let r = r2.sqrt();
        if c.x - r < lo || c.x + r > hi || c.y - r < lo || c.y + r > hi {
            return None;
        }
        let c = DVec2::new(c.x, c.y) - site;
        if let Some(p) = prev {
            add(p, c);
        } else {
            first = Some(c);
        }
        prev = Some(c);
    }
    add(prev?, first?);
    // Also catches a NaN area.
    if area2.is_nan() || area2 <= 0.0 {
        return None;
    }
    // Shoelace: A = Σ cross / 2, centroid = Σ (a + b)·cross / (6A), ∫|x|² = Σ cross·(…) / 12.
    Some(Cell {
        centroid: DVec2::new(cx, cy) / (3.0 * area2),
        area: 0.5 * area2,
        second_moment: moment12 / 12.0,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::baseline::{hexagonal_lattice, white_noise};
    use crate::spectrum::spacing;

    #[test]
    fn cells_tile_the_torus() {
        let pts = prepare(&white_noise(500, 3)).unwrap();
        // The certified cells partition the torus, whatever the margin.
        for margin in [MARGIN_SPACINGS / 500f64.sqrt(), 1.0] {
            let cells = cells_with_margin(&pts, margin).unwrap().unwrap();
            let area: f64 = cells.iter().map(|c| c.area).sum();
            assert!((area - 1.0).abs() < 1e-12, "margin {margin}: total area {area}");
        }
        // A hexagonal lattice is a fixed point (every site is its cell's centroid).
        let hex = hexagonal_lattice(1024);
        let (moved, e) = step(&prepare(&hex).unwrap()).unwrap();
        let max_shift = hex.iter().zip(&moved).map(|(a, b)| (*a - *b).length()).fold(0.0, f64::max);
        assert!(max_shift < 1e-3 / 32.0, "hex lattice moved by {max_shift}");
        // The hexagonal lattice's energy is 2G/N, G = 5/(36√3) (its slight stretch adds < 1%).
        let want = 2.0 * 5.0 / (36.0 * 3f64.sqrt()) / hex.len() as f64;
        assert!((e / want - 1.0).abs() < 0.01, "{e} vs {want}");
    }

    #[test]
    fn energy_decreases_and_spacing_grows() {
        let start = white_noise(2000, 5);
        let report = lloyd_with_report(&start, &LloydParams { iterations: 20 }).unwrap();
        assert_eq!(report.energy.len(), 21);
        for w in report.energy.windows(2) {
            assert!(w[1] <= w[0] * (1.0 + 1e-12), "energy rose: {w:?}");
        }
        assert!(report.energy[20] < 0.75 * report.energy[0], "{:?}", report.energy);
        assert!(report.points.iter().all(|p| p.x >= 0.0 && p.x < 1.0 && p.y >= 0.0 && p.y < 1.0));
        let white = spacing(&[&start]);
        let relaxed = spacing(&[&report.points]);
        assert!(
            relaxed.delta_min > 0.3 && relaxed.delta_min > 10.0 * white.delta_min,
            "{relaxed:?} vs {white:?}"
        );
        assert!(relaxed.delta_avg > white.delta_avg + 0.2, "{relaxed:?} vs {white:?}");
    }

    #[test]
    fn deterministic_across_thread_counts() {
        let start = white_noise(1500, 8);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| lloyd(&start, &LloydParams { iterations: 5 }).unwrap())
        };
        assert_eq!(run(1), run(2));
    }

    #[test]
    fn degenerate_inputs_are_errors() {
        let p = LloydParams { iterations: 3 };
        let two = [DVec2::new(0.1, 0.1), DVec2::new(0.5, 0.5)];
        assert_eq!(lloyd(&two, &p), Err(OptimizeError::TooFewPoints { n: 2, min: 3 }));
        let nan = [DVec2::new(0.1, 0.1), DVec2::new(0.5, 0.5), DVec2::new(0.2, f64::NAN)];
        assert!(matches!(lloyd(&nan, &p), Err(OptimizeError::NonFinitePoint { index: 2, .. })));
        let dup = [DVec2::new(0.25, 0.25), DVec2::new(0.5, 0.5), DVec2::new(1.25, -0.75)];
        assert!(matches!(lloyd(&dup, &p), Err(OptimizeError::DuplicatePoint { first: 0, second: 2, .. })));
        // Small and collinear sets still have periodic cells: three points on a vertical line.
        let line = [DVec2::new(0.5, 0.1), DVec2::new(0.5, 0.4), DVec2::new(0.5, 0.8)];
        let out = lloyd(&line, &p).unwrap();
        assert!(out.iter().all(|q| q.is_finite() && q.x >= 0.0 && q.x < 1.0));
        // Tiny coordinates are flushed to 0 rather than rejected by spade.
        let tiny = [DVec2::new(1e-300, 0.3), DVec2::new(0.5, 0.5), DVec2::new(0.7, 0.1)];
        assert!(lloyd(&tiny, &p).is_ok());
    }
}

/// Timings and scalars for the report; run with
/// `cargo test --release -p trihex --lib optimize::lloyd::benchmark -- --ignored --nocapture`.
#[cfg(test)]
mod benchmark {
    use super::*;
    use crate::spectrum::{SpectrumOptions, analyze};

    #[test]
    #[ignore]
    fn lloyd_time_per_iteration_and_scalars() {
        for n in [4096, 65536] {
            let start = crate::baseline::white_noise(n, 1);
            let it = 5;
            let t = std::time::Instant::now();
            let _ = lloyd(&start, &LloydParams { iterations: it }).unwrap();
            let dt = t.elapsed().as_secs_f64() / it as f64;
            println!(
                "Lloyd N = {n}: {:.2} ms per iteration ({} threads)",
                dt * 1e3,
                rayon::current_num_threads()
            );
        }
        let start = crate::baseline::white_noise(4096, 1);
        let report = lloyd_with_report(&start, &LloydParams::default()).unwrap();
        let e: Vec<String> = report.energy.iter().step_by(10).map(|e| format!("{:.4}", e * 4096.0)).collect();
        println!("Lloyd N = 4096: energy·N every 10 iterations {}", e.join(" "));
        let m = analyze(&[&report.points], &SpectrumOptions::default()).summary;
        println!(
            "Lloyd N = 4096, 50 it: P_low {:.5} peak {:.2} at {:.3} aniso {:.2}/{:.2} dB amp {:.3} at {:.2} δ_min {:.3} δ_avg {:.3}",
            m.p_low,
            m.peak,
            m.peak_at,
            m.aniso_mean_db,
            m.aniso_max_db,
            m.max_peak_amplitude,
            m.max_peak_at,
            m.delta_min,
            m.delta_avg
        );
    }
}

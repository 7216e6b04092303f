//! `trihex tiles`: the tiles of one level of a root's tree, as an SVG drawing or a CSV tree.
//!
//! Coordinates: the sampling square of the root is the unit square (x right, y up; see
//! `trihex::tiling::traverse`), and `--window X0 Y0 W` (a square of it) is mapped onto [0, 1]².
//!
//! - **CSV** (`level,tile,parent,shape,rank,cx,cy`): the level-K tiles whose centroid lies in
//!   the window [X0, X0 + W)² (the tiles a uniform sampling at level K would emit there), and
//!   all their ancestors, levels 0..K in depth-first preorder with children in rank order.
//!   `tile` is the row's index in that order, `parent` the parent's `tile` (empty for the
//!   root), `shape` the shape index, `rank` the rank in the parent's rule (0 for the root),
//!   `cx, cy` the centroid (mean of the tile's m hex centres) in window coordinates — in
//!   [0, 1)² at level K, anywhere for ancestors.
//! - **SVG**: every level-K tile one of whose hexes meets the window, drawn as the outline of
//!   its m level-K hexes (tiles of one level partition the level-K cells exactly), filled by
//!   shape or rank, with thin borders between the hexes inside a tile; clipped to the window;
//!   `viewBox="0 0 1 1"` in window units (y flipped to point down, as SVG wants).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

use super::tiling_args::TilingArgs;
use anyhow::{Context, Result, bail};
use clap::ValueEnum;
use trihex::DVec2;
use trihex::lattice::{Cell, LevelFrame};
use trihex::tiling::outline::{boundary3, corner3};
use trihex::tiling::traverse::{HEX_CIRCUMRADIUS, ROOT_SIDE, tiles_per_unit_square, unit_from_level0};
use trihex::tiling::{Levels, Query, Rect, Root, RuleLibrary, Tile, Traverser, library};

/// Largest estimated number of CSV rows (about 60 bytes a row: 120 MB).
const MAX_CSV_TILES: f64 = 2_000_000.0;

/// Largest estimated number of level-K tiles in an SVG (about 400 bytes a tile: 80 MB, already
/// slow to open in a browser).
const MAX_SVG_TILES: f64 = 200_000.0;

/// Bound on a tile's bounds radius in lattice units of its level, for the size estimate only
/// (measured radii are ≈ 2–3 for m ≤ 4).
const ESTIMATE_RADIUS: f64 = 4.0;

/// Tile border width, in level-K cell spacings.
const TILE_STROKE: f64 = 0.08;

/// Width of the borders between the hexes of a tile, in level-K cell spacings.
const CELL_STROKE: f64 = 0.025;

/// What fills the tiles of the SVG.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Color {
    /// One colour per shape (orientation and class of the reference hex).
    Shape,
    /// A colour ramp over the rank in the parent's rule (0 = dark blue … λ − 1 = yellow).
    Rank,
}

/// Arguments of `trihex tiles`.
#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("out").required(true).args(["svg", "csv"])))]
pub struct Args {
    /// The level K drawn (CSV: the deepest level listed).
    #[arg(long, value_name = "K")]
    level: u32,
    #[command(flatten)]
    tiling: TilingArgs,
    /// Seed choosing the root tile's shape.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// The square [X0, X0+W] × [Y0, Y0+W] of the unit square to show, mapped onto [0, 1]².
    #[arg(long, num_args = 3, value_names = ["X0", "Y0", "W"], allow_negative_numbers = true)]
    window: Option<Vec<f64>>,
    /// What fills the tiles in the SVG.
    #[arg(long, value_enum, default_value_t = Color::Shape)]
    color: Color,
    /// Write an SVG drawing of the level-K tiles.
    #[arg(long, value_name = "OUT.svg")]
    svg: Option<PathBuf>,
    /// Write the tile tree as CSV (`level,tile,parent,shape,rank,cx,cy`).
    #[arg(long, value_name = "OUT.csv")]
    csv: Option<PathBuf>,
}

/// The window: a square of the unit square (unit-square coordinates).
#[derive(Clone, Copy, Debug)]
struct Window {
    origin: DVec2,
    side: f64,
}

impl Window {
    /// Parses and checks `[x0, y0, w]`: finite, w > 0, inside the unit square.
    fn from_values(v: Option<&[f64]>) -> Result<Window> {
        let Some(v) = v else { return Ok(Window { origin: DVec2::ZERO, side: 1.0 }) };
        let [x0, y0, w] = v else { bail!("--window takes three numbers: X0 Y0 W") };
        let (x0, y0, w) = (*x0, *y0, *w);
        if !(x0.is_finite() && y0.is_finite() && w.is_finite()) {
            bail!("--window {x0} {y0} {w}: the values must be finite numbers");
        }
        if w <= 0.0 {
            bail!("--window {x0} {y0} {w}: the side W must be positive");
        }
        if x0 < 0.0 || y0 < 0.0 || x0 + w > 1.0 || y0 + w > 1.0 {
            bail!("--window {x0} {y0} {w}: the window must lie inside the unit square [0, 1]²");
        }
        Ok(Window { origin: DVec2::new(x0, y0), side: w })
    }

    /// The window as a traversal region.
    fn rect(&self) -> Result<Rect> {
        Ok(Rect::square(self.origin, self.side)?)
    }

    /// A unit-square point in window coordinates.
    fn window_from_unit(&self, p: DVec2) -> DVec2 {
        (p - self.origin) / self.side
    }
}

/// Estimated number of level-k tiles whose bounds meet the window: the tiles of a square of
/// side W + 2ρ_k (ρ_k a bounds radius in unit-square units), at least 1.
fn estimate(lambda: u32, m: usize, level: u32, side: f64) -> f64 {
    let rho = ESTIMATE_RADIUS * f64::from(lambda).powf(-f64::from(level) / 2.0) / ROOT_SIDE;
    (tiles_per_unit_square(lambda, m, level) * (side + 2.0 * rho).powi(2)).max(1.0)
}

/// Runs `trihex tiles`.
pub fn run(args: &Args) -> Result<()> {
    let window = Window::from_values(args.window.as_deref())?;
    let key = args.tiling.key()?;
    let s = key.subdivision()?;
    s.check_level(args.level).with_context(|| format!("--level {}", args.level))?;
    let m = key.polyhex as usize;
    let (count, limit, what) = if args.svg.is_some() {
        (estimate(key.lambda, m, args.level, window.side), MAX_SVG_TILES, "SVG tiles")
    } else {
        let rows: f64 = (0..=args.level).map(|k| estimate(key.lambda, m, k, window.side)).sum();
        (rows, MAX_CSV_TILES, "CSV rows")
    };
    if count > limit {
        bail!(
            "--level {} with a window of side {}: about {count:.3e} {what}, more than {limit:.0}; \
             choose a lower level or a smaller window",
            args.level,
            window.side
        );
    }
    let lib = library(key).with_context(|| format!("no tile library for {key}"))?;
    let mut traverser = Traverser::new(lib, Root::from_seed(lib, args.seed));
    if let Some(path) = &args.svg {
        let svg = draw_svg(&mut traverser, args, window)?;
        trihex::atomic_write::write_atomically(path, |w| w.write_all(svg.as_bytes()))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    if let Some(path) = &args.csv {
        let csv = tree_csv(&mut traverser, args.level, window)?;
        trihex::atomic_write::write_atomically(path, |w| w.write_all(csv.as_bytes()))
            .with_context(|| format!("cannot write {}", path.display()))?;
    }
    Ok(())
}

/// An ancestor on the current depth-first path: its row, once written.
#[derive(Clone, Copy, Debug)]
struct PathEntry {
    tile: Tile,
    rank: u32,
    centroid: DVec2,
    row: Option<u64>,
}

/// The CSV of the module docs.
fn tree_csv(traverser: &mut Traverser<'_>, level: u32, window: Window) -> Result<String> {
    let mut out = String::from("level,tile,parent,shape,rank,cx,cy\n");
    let mut path: Vec<PathEntry> = Vec::with_capacity(level as usize + 1);
    let mut rows = 0u64;
    let query = Query { level, region: window.rect()?, rank_range: None, levels: Levels::All };
    traverser.visit(&query, |v| {
        let centroid = window.window_from_unit(v.centroid);
        path.truncate(v.tile.level as usize);
        path.push(PathEntry { tile: v.tile, rank: v.rank, centroid, row: None });
        let inside = (0.0..1.0).contains(&centroid.x) && (0.0..1.0).contains(&centroid.y);
        if v.tile.level != level || !inside {
            return;
        }
        // Write the unwritten ancestors (preorder: they come first), then the tile.
        for i in 0..path.len() {
            if path[i].row.is_none() {
                let parent = if i == 0 { None } else { path[i - 1].row };
                let e = &mut path[i];
                e.row = Some(rows);
                let parent = parent.map(|p| p.to_string()).unwrap_or_default();
                let _ = writeln!(
                    out,
                    "{},{},{},{},{},{},{}",
                    e.tile.level,
                    rows,
                    parent,
                    e.tile.shape.index(),
                    e.rank,
                    e.centroid.x,
                    e.centroid.y
                );
                rows += 1;
            }
        }
    })?;
    Ok(out)
}

/// Fill colour of a tile: golden-ratio hues by shape, or a blue → yellow ramp by rank.
fn fill(color: Color, shape: usize, rank: u32, lambda: u32) -> String {
    let (h, s, l) = match color {
        Color::Shape => (((shape as f64) * 0.618_033_988_749_895).fract(), 0.55, 0.72),
        Color::Rank => (
            0.66 - 0.5 * f64::from(rank) / f64::from(lambda.max(2) - 1),
            0.7,
            0.35 + 0.35 * f64::from(rank) / f64::from(lambda),
        ),
    };
    let (r, g, b) = hsl_to_rgb(h.rem_euclid(1.0), s, l);
    format!("#{r:02x}{g:02x}{b:02x}")
}

/// HSL (each in [0, 1]) to 8-bit RGB.
fn hsl_to_rgb(h: f64, s: f64, l: f64) -> (u8, u8, u8) {
    let c = (1.0 - (2.0 * l - 1.0).abs()) * s;
    let hp = h * 6.0;
    let x = c * (1.0 - (hp % 2.0 - 1.0).abs());
    let (r, g, b) = match hp as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = l - c / 2.0;
    let to8 = |v: f64| ((v + m) * 255.0).round().clamp(0.0, 255.0) as u8;
    (to8(r), to8(g), to8(b))
}

/// The drawing of the module docs.
fn draw_svg(traverser: &mut Traverser<'_>, args: &Args, window: Window) -> Result<String> {
    let lib: &RuleLibrary = traverser.library();
    let frame: LevelFrame = lib.subdivision().level_frame(args.level)?;
    let lambda = lib.subdivision().lambda();
    // One level-K lattice unit in window units.
    let unit = frame.scale() / ROOT_SIDE / window.side;
    let decimals = ((-unit.log10()).ceil() as i64 + 3).clamp(3, 15) as usize;
    let to_svg = |p3: Cell| {
        let p = window.window_from_unit(unit_from_level0(frame.level0_from_local(p3.center() / 3.0)));
        (p.x, 1.0 - p.y)
    };
    let hex_reach = HEX_CIRCUMRADIUS * unit;
    let view = Rect::UNIT;
    let mut tiles = String::new();
    let mut cells = String::new();
    let mut drawn = 0u64;
    let query = Query { level: args.level, region: window.rect()?, rank_range: None, levels: Levels::Last };
    traverser.visit(&query, |v| {
        let hexes = lib.tile_hexes(&v.tile);
        let meets = hexes.iter().any(|&h| {
            let c = window.window_from_unit(unit_from_level0(frame.level0_from_cell(h)));
            view.meets_disc(c, hex_reach)
        });
        if !meets {
            return;
        }
        drawn += 1;
        // The cells' shared edges, thin; then the tile's boundary loop.
        for &c in &hexes {
            for (j, &n) in Cell::NEIGHBOR_OFFSETS.iter().enumerate() {
                if hexes.contains(&(c + n)) && c < c + n {
                    let ((x0, y0), (x1, y1)) = (to_svg(corner3(c, j + 5)), to_svg(corner3(c, j)));
                    let _ = write!(cells, "M{x0:.decimals$} {y0:.decimals$}L{x1:.decimals$} {y1:.decimals$}");
                }
            }
        }
        let _ =
            write!(tiles, "<path fill=\"{}\" d=\"", fill(args.color, v.tile.shape.index(), v.rank, lambda));
        for (i, p3) in boundary3(&hexes).into_iter().enumerate() {
            let (x, y) = to_svg(p3);
            let _ = write!(tiles, "{}{x:.decimals$} {y:.decimals$}", if i == 0 { "M" } else { "L" });
        }
        tiles.push_str("Z\"/>\n");
    })?;
    let mut svg = String::with_capacity(tiles.len() + cells.len() + 1024);
    let _ = writeln!(
        svg,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"800\" height=\"800\" viewBox=\"0 0 1 1\">"
    );
    let _ = writeln!(
        svg,
        "<!-- trihex tiles: lambda {} m {}{} seed {} level {} window {} {} {} color {:?}; {drawn} tiles -->",
        args.tiling.lambda,
        args.tiling.polyhex,
        if args.tiling.regular { " regular" } else { "" },
        args.seed,
        args.level,
        window.origin.x,
        window.origin.y,
        window.side,
        args.color
    );
    svg.push_str(
        "<defs><clipPath id=\"window\"><rect x=\"0\" y=\"0\" width=\"1\" height=\"1\"/></clipPath></defs>\n",
    );
    svg.push_str("<rect x=\"0\" y=\"0\" width=\"1\" height=\"1\" fill=\"#ffffff\"/>\n");
    svg.push_str("<g clip-path=\"url(#window)\">\n");
    let _ = writeln!(
        svg,
        "<g stroke=\"#202020\" stroke-width=\"{:.e}\" stroke-linejoin=\"round\">",
        TILE_STROKE * unit
    );
    svg.push_str(&tiles);
    svg.push_str("</g>\n");
    if !cells.is_empty() {
        let _ = writeln!(
            svg,
            "<path fill=\"none\" stroke=\"#202020\" stroke-opacity=\"0.6\" stroke-width=\"{:.e}\" d=\"{cells}\"/>",
            CELL_STROKE * unit
        );
    }
    svg.push_str("</g>\n</svg>\n");
    Ok(svg)
}

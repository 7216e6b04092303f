//! Tile borders over the canvas: the level-K tiles of one root's tree (polyhex outlines and,
//! thinner, the borders of their m hexes), filled lightly by shape or rank.
//!
//! # Coordinates and seed (the same as the sampler's)
//! Domain units are the sampler's unit-square coordinates (x right, y up; a density's domain
//! lies inside the unit square). The tree is that of `Root::from_seed(library, seed)`, the
//! root `trihex::sampling::Request::seed` selects and `trihex tiles --seed` draws, traversed
//! with `trihex::tiling::Traverser` exactly as `trihex tiles` does: a hex of level-K cell c sits
//! at `unit_from_level0(frame.level0_from_cell(c))`, its corner j (between neighbours j and
//! j + 1) at c + (N_j + N_{j+1})/3 in level-K lattice units. So every dot sampled at level K
//! with seed S and no table lies at the centroid of one of these tiles, except a rank-0 dot
//! whose parent's rank column is below 2: it glides between its parent's centroid and its own
//! (the unit test `sampler_dots_sit_at_the_overlay_tile_centroids` checks both with the
//! sampler itself).
//!
//! # Caching
//! The tiles of a *cached area* (the visible rectangle grown by half its size on each side,
//! snapped outwards to a grid of power-of-two step, clipped to the domain) are built once, in
//! a background thread, into one [`egui::Mesh`] in domain units relative to the area's corner
//! (y flipped). Each frame only transforms its vertices to the screen. The mesh is rebuilt
//! only when the library, seed, level, colouring or the zoom class (the grid step, a power of
//! two of the visible size) change, or when the visible rectangle leaves the cached area:
//! never on a pan within it. While a rebuild runs the previous mesh is drawn.
//!
//! # Cap
//! Above [`MAX_TILES`] estimated tiles in the cached area the overlay draws the deepest
//! coarser level under the cap instead, and its status says so.

use std::time::Instant;

use egui::epaint::{Mesh, Vertex, WHITE_UV};
use egui::{Color32, Pos2, Shape};
use trihex::DVec2;
use trihex::lattice::Cell;
use trihex::points::Domain;
use trihex::tiling::traverse::{HEX_CIRCUMRADIUS, ROOT_SIDE, tiles_per_unit_square, unit_from_level0};
use trihex::tiling::{Query, Rect, Root, RuleLibrary, Traverser};

use super::job::{Cancel, Job, Polled};

/// Largest number of tiles (estimated over the cached area) drawn at once. A tile is about
/// 84 mesh vertices, each transformed to the screen every frame: 8 000 tiles (≈ 670k vertices)
/// cost ≈ 7 ms a frame in a release build (`mesh_build_and_frame_cost` measures it); the
/// visible quarter of the cached area then shows 2 000 or more tiles, enough to read them.
pub const MAX_TILES: f64 = 8_000.0;

/// Polyhex border width, in level-K cell spacings (as `trihex tiles`' SVG).
pub const TILE_STROKE: f64 = 0.08;

/// Narrowest polyhex border, in screen points (at the zoom the mesh was built for).
pub const MIN_STROKE_POINTS: f64 = 1.2;

/// Width of the borders between the hexes of a tile, relative to the polyhex border.
pub const CELL_STROKE_RATIO: f64 = 0.4;

/// Opacity of the tile fills.
pub const FILL_ALPHA: f32 = 0.22;

/// Bound on a tile's bounds radius in lattice units of its level, for the size estimate only
/// (measured radii are ≈ 2–3 for m ≤ 4).
const ESTIMATE_RADIUS: f64 = 4.0;

/// What the fills show.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub enum ColourBy {
    /// One hue per shape (orientation and class of the reference hex).
    #[default]
    Shape,
    /// A blue → yellow ramp over the rank in the parent's rule (0 … λ − 1).
    Rank,
}

/// The affine map from domain units (y up) to egui screen points (y down):
/// screen = origin + scale·(x, −y).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScreenFromDomain {
    /// Screen points per domain unit (> 0).
    pub scale: f64,
    /// Screen position of the domain point (0, 0), in points.
    pub origin: DVec2,
}

impl ScreenFromDomain {
    /// The map that fits the domain rectangle `[min, max]` into `screen`, centred, aspect kept.
    pub fn fit(min: DVec2, max: DVec2, screen: egui::Rect) -> ScreenFromDomain {
        let size = (max - min).max(DVec2::splat(f64::MIN_POSITIVE));
        let scale = (f64::from(screen.width()) / size.x).min(f64::from(screen.height()) / size.y);
        let centre = DVec2::new(f64::from(screen.center().x), f64::from(screen.center().y));
        let mid = (min + max) / 2.0;
        ScreenFromDomain { scale, origin: centre - scale * DVec2::new(mid.x, -mid.y) }
    }

    /// The screen position of domain point `p`.
    pub fn apply(&self, p: DVec2) -> Pos2 {
        let s = self.origin + self.scale * DVec2::new(p.x, -p.y);
        Pos2::new(s.x as f32, s.y as f32)
    }

    /// The domain point at screen position `s` (inverse of [`ScreenFromDomain::apply`]).
    #[cfg(test)]
    pub fn invert(&self, s: Pos2) -> DVec2 {
        let d = (DVec2::new(f64::from(s.x), f64::from(s.y)) - self.origin) / self.scale;
        DVec2::new(d.x, -d.y)
    }
}

/// What to draw.
#[derive(Clone, Copy, Debug)]
pub struct OverlayInput {
    /// The rule library (tiling system) of the samples.
    pub library: &'static RuleLibrary,
    /// The root seed (the sampler's `Request::seed`).
    pub seed: u64,
    /// The domain; nothing is drawn outside it.
    pub domain: Domain,
    /// The level K whose tiles are drawn.
    pub level: u32,
    /// What the fills show.
    pub colour_by: ColourBy,
    /// The visible rectangle, min and max corner in domain units.
    pub visible: (DVec2, DVec2),
    /// Domain units → screen points.
    pub screen_from_domain: ScreenFromDomain,
}

/// What a build depends on.
#[derive(Clone, Debug, PartialEq)]
struct Key {
    /// The library's address (libraries are `'static`, one per key).
    library: usize,
    seed: u64,
    level: u32,
    colour_by: ColourBy,
    /// log2 of the grid step of the cached area.
    step_exp: i32,
    /// The cached area [min, max], domain units (multiples of the step, clipped to the domain).
    area: (DVec2, DVec2),
    /// ⌊log2 scale⌋ at request time (sets the minimum stroke width).
    scale_exp: i32,
    domain: Domain,
}

impl Key {
    /// Whether `visible` lies inside the cached area (or its part outside is outside the domain).
    fn covers(&self, visible: (DVec2, DVec2)) -> bool {
        let (lo, hi) = clip(visible, self.domain);
        lo.x >= self.area.0.x && lo.y >= self.area.0.y && hi.x <= self.area.1.x && hi.y <= self.area.1.y
    }
}

/// `r` ∩ the domain rectangle (possibly empty: min > max).
fn clip(r: (DVec2, DVec2), domain: Domain) -> (DVec2, DVec2) {
    let (a, b) = (r.0.min(r.1), r.0.max(r.1));
    (a.max(DVec2::ZERO), b.min(DVec2::new(domain.width, domain.height)))
}

/// One built mesh. Its level, tile count and centroids are what the status line reports and
/// what the tests check against the sampler.
#[derive(Debug)]
#[cfg_attr(not(test), allow(dead_code, reason = "level, tiles and centroids are read by the tests"))]
pub struct Built {
    key: Key,
    /// Vertices in domain units relative to `anchor`, y flipped (screen orientation).
    mesh: Mesh,
    anchor: DVec2,
    /// The level actually drawn (coarser than requested above the cap).
    pub level: u32,
    /// Tiles in the mesh.
    pub tiles: usize,
    /// Their centroids (domain units), in traversal order.
    pub centroids: Vec<DVec2>,
    /// What the status line says.
    status: String,
}

/// The overlay (module docs): runtime state only.
pub struct TileOverlay {
    job: Job<Key, Result<Built, String>>,
    built: Option<Built>,
    status: String,
    /// Whether a build was running at the last paint.
    running: bool,
}

impl Default for TileOverlay {
    fn default() -> Self {
        Self::new()
    }
}

impl TileOverlay {
    /// Nothing built yet.
    pub fn new() -> Self {
        TileOverlay { job: Job::new(), built: None, status: String::new(), running: false }
    }

    /// The last finished build.
    #[cfg(test)]
    pub fn built(&self) -> Option<&Built> {
        self.built.as_ref()
    }

    /// Paints the tiles of `input` with `painter` (clipped by the painter's clip rectangle);
    /// starts a rebuild in the background when needed (module docs). Returns a one-line status:
    /// tile count and level, a note when the level was coarsened, or an error.
    pub fn paint(&mut self, painter: &egui::Painter, input: &OverlayInput) -> &str {
        let key = self.key_for(input);
        match key {
            Err(e) => {
                self.status = e;
                return &self.status;
            }
            Ok(None) => {
                self.status = "the visible area does not overlap the domain".into();
                return &self.status;
            }
            Ok(Some(key)) => {
                if !self.job.has_key(&key) {
                    let library = input.library;
                    let k = key.clone();
                    if let Err(e) = self
                        .job
                        .ensure(painter.ctx(), key, move |cancel| build(library, &k, MAX_TILES, cancel))
                    {
                        self.status = e;
                    }
                }
            }
        }
        self.running = false;
        match self.job.poll() {
            Polled::Done(Ok(built)) => {
                self.status = built.status.clone();
                self.built = Some(built);
            }
            Polled::Done(Err(e)) | Polled::Lost(e) => {
                self.status = e;
                self.built = None;
            }
            Polled::Running(_) => self.running = true,
            Polled::Idle => {}
        }
        if let Some(b) = &self.built {
            let same_tree =
                b.key.library == input.library as *const RuleLibrary as usize && b.key.seed == input.seed;
            if same_tree {
                let mut mesh = Mesh::default();
                transform_into(&b.mesh, b.anchor, &input.screen_from_domain, &mut mesh);
                painter.add(Shape::mesh(mesh));
            }
        }
        if self.running {
            self.status =
                format!("{} (updating…)", self.built.as_ref().map_or("tiles", |b| b.status.as_str()));
        }
        &self.status
    }

    /// The key for `input`: the current one if it still covers the visible area (pure pan),
    /// else a new cached area. `Ok(None)`: nothing of the domain is visible.
    fn key_for(&self, input: &OverlayInput) -> Result<Option<Key>, String> {
        let lib = input.library;
        lib.subdivision().check_level(input.level).map_err(|e| format!("tile level {}: {e}", input.level))?;
        let (v0, v1) = (input.visible.0.min(input.visible.1), input.visible.0.max(input.visible.1));
        let size = v1 - v0;
        let scale = input.screen_from_domain.scale;
        if !(v0.is_finite()
            && v1.is_finite()
            && size.x > 0.0
            && size.y > 0.0
            && scale.is_finite()
            && scale > 0.0)
        {
            return Err("tile overlay: the visible area or the screen map is degenerate".into());
        }
        let step_exp = size.x.max(size.y).log2().floor().clamp(-60.0, 4.0) as i32 - 1;
        let scale_exp = scale.log2().floor().clamp(-1000.0, 1000.0) as i32;
        let library = lib as *const RuleLibrary as usize;
        let same = |k: &Key| {
            k.library == library
                && k.seed == input.seed
                && k.level == input.level
                && k.colour_by == input.colour_by
                && k.step_exp == step_exp
                && k.scale_exp == scale_exp
                && k.domain == input.domain
                && k.covers((v0, v1))
        };
        if let Some(k) = self.job.key().filter(|k| same(k)) {
            return Ok(Some(k.clone()));
        }
        let step = 2f64.powi(step_exp);
        let grown = (v0 - size / 2.0, v1 + size / 2.0);
        let snapped = ((grown.0 / step).floor() * step, (grown.1 / step).ceil() * step);
        let area = clip(snapped, input.domain);
        if area.0.x >= area.1.x || area.0.y >= area.1.y {
            return Ok(None);
        }
        Ok(Some(Key {
            library,
            seed: input.seed,
            level: input.level,
            colour_by: input.colour_by,
            step_exp,
            area,
            scale_exp,
            domain: input.domain,
        }))
    }
}

/// Writes `source` (domain units relative to `anchor`, y flipped) transformed to the screen
/// into `out`.
fn transform_into(source: &Mesh, anchor: DVec2, map: &ScreenFromDomain, out: &mut Mesh) {
    let t = map.apply(anchor);
    let s = map.scale as f32;
    out.texture_id = source.texture_id;
    out.indices.clear();
    out.indices.extend_from_slice(&source.indices);
    out.vertices.clear();
    out.vertices.extend(source.vertices.iter().map(|v| Vertex {
        pos: Pos2::new(t.x + s * v.pos.x, t.y + s * v.pos.y),
        uv: v.uv,
        color: v.color,
    }));
}

/// Estimated level-`level` tiles whose bounds meet a `w`×`h` area (unit-square units).
fn estimate(lambda: u32, m: usize, level: u32, w: f64, h: f64) -> f64 {
    let rho = ESTIMATE_RADIUS * f64::from(lambda).powf(-f64::from(level) / 2.0) / ROOT_SIDE;
    tiles_per_unit_square(lambda, m, level) * (w + 2.0 * rho) * (h + 2.0 * rho)
}

/// The fill colour of a tile (module docs), premultiplied, with [`FILL_ALPHA`].
fn fill_colour(colour_by: ColourBy, shape: usize, rank: u32, lambda: u32) -> Color32 {
    let (h, s, v) = match colour_by {
        ColourBy::Shape => (((shape as f64) * 0.618_033_988_749_895).fract(), 0.6, 0.95),
        ColourBy::Rank => (0.66 - 0.5 * f64::from(rank) / f64::from(lambda.max(2) - 1), 0.8, 0.9),
    };
    egui::ecolor::Hsva::new(h as f32, s as f32, v as f32, FILL_ALPHA).into()
}

/// Border colours: polyhex outlines and the thinner hex borders inside a tile.
const TILE_BORDER: Color32 = Color32::from_rgb(32, 32, 32);
const CELL_BORDER: Color32 = Color32::from_rgba_premultiplied(32, 32, 32, 150);

/// Mesh builder in anchor-relative, y-flipped f32 coordinates.
struct MeshBuilder {
    mesh: Mesh,
    anchor: DVec2,
}

impl MeshBuilder {
    fn vertex(&mut self, p: DVec2, color: Color32) -> u32 {
        let d = p - self.anchor;
        let i = self.mesh.vertices.len() as u32;
        self.mesh.vertices.push(Vertex { pos: Pos2::new(d.x as f32, -d.y as f32), uv: WHITE_UV, color });
        i
    }

    /// A filled convex polygon (a fan around `centre`).
    fn fan(&mut self, centre: DVec2, corners: &[DVec2], color: Color32) {
        let c = self.vertex(centre, color);
        let first = self.mesh.vertices.len() as u32;
        for &p in corners {
            self.vertex(p, color);
        }
        let n = corners.len() as u32;
        for j in 0..n {
            self.mesh.add_triangle(c, first + j, first + (j + 1) % n);
        }
    }

    /// A segment from `a` to `b` of `width` (domain units), extended by half the width at
    /// both ends so that joints close.
    fn segment(&mut self, a: DVec2, b: DVec2, width: f64, color: Color32) {
        let d = (b - a).normalize_or_zero() * (width / 2.0);
        let n = d.perp();
        let (a, b) = (a - d, b + d);
        let i = self.vertex(a + n, color);
        self.vertex(a - n, color);
        self.vertex(b - n, color);
        self.vertex(b + n, color);
        self.mesh.add_triangle(i, i + 1, i + 2);
        self.mesh.add_triangle(i, i + 2, i + 3);
    }
}

/// Builds the mesh of `key` (module docs), coarsening the level while more than `max_tiles`
/// tiles are estimated; `None` if cancelled.
fn build(
    library: &'static RuleLibrary,
    key: &Key,
    max_tiles: f64,
    cancel: &Cancel,
) -> Option<Result<Built, String>> {
    let start = Instant::now();
    let s = library.subdivision();
    let lambda = s.lambda();
    let m = library.shapes().polyhexes().cell_count();
    let (w, h) = (key.area.1.x - key.area.0.x, key.area.1.y - key.area.0.y);
    let mut level = key.level;
    while level > 0 && estimate(lambda, m, level, w, h) > max_tiles {
        level -= 1;
    }
    let frame = match s.level_frame(level) {
        Ok(f) => f,
        Err(e) => return Some(Err(format!("tile level {level}: {e}"))),
    };
    let region = match Rect::new(key.area.0, key.area.1) {
        Ok(r) => r,
        Err(e) => return Some(Err(format!("tile overlay: {e}"))),
    };
    // One level-K lattice unit in domain units; corner offsets of a hex (module docs).
    let unit = frame.scale() / ROOT_SIDE;
    let n = Cell::NEIGHBOR_OFFSETS;
    let corner: Vec<DVec2> = (0..6)
        .map(|j| frame.level0_from_local((n[j].center() + n[(j + 1) % 6].center()) / 3.0) / ROOT_SIDE)
        .collect();
    let stroke = (TILE_STROKE * unit).max(MIN_STROKE_POINTS / 2f64.powi(key.scale_exp));
    let reach = HEX_CIRCUMRADIUS * unit;
    let mut builder = MeshBuilder { mesh: Mesh::default(), anchor: key.area.0 };
    let mut centroids = Vec::new();
    let mut traverser = Traverser::new(library, Root::from_seed(library, key.seed));
    let mut hex_corners = [DVec2::ZERO; 6];
    let visited = traverser.visit(&Query::level(level, region), |v| {
        if cancel.is_cancelled() {
            return;
        }
        let hexes = library.tile_hexes(&v.tile);
        let centres: Vec<DVec2> =
            hexes.iter().map(|&c| unit_from_level0(frame.level0_from_cell(c))).collect();
        if !centres.iter().any(|&c| region.meets_disc(c, reach)) {
            return;
        }
        centroids.push(v.centroid);
        let fill = fill_colour(key.colour_by, v.tile.shape.index(), v.rank, lambda);
        for (&c, &centre) in hexes.iter().zip(&centres) {
            for (k, p) in hex_corners.iter_mut().enumerate() {
                *p = centre + corner[k];
            }
            builder.fan(centre, &hex_corners, fill);
            // The edge facing neighbour j runs from corner j − 1 to corner j.
            for (j, &nj) in n.iter().enumerate() {
                let (a, b) = (hex_corners[(j + 5) % 6], hex_corners[j]);
                if !hexes.contains(&(c + nj)) {
                    builder.segment(a, b, stroke, TILE_BORDER);
                } else if c < c + nj {
                    builder.segment(a, b, stroke * CELL_STROKE_RATIO, CELL_BORDER);
                }
            }
        }
    });
    if cancel.is_cancelled() {
        return None;
    }
    if let Err(e) = visited {
        return Some(Err(format!("tile overlay: {e}")));
    }
    let tiles = centroids.len();
    let mut status =
        format!("level {level}: {tiles} tiles, built in {:.0} ms", start.elapsed().as_secs_f64() * 1e3);
    if level < key.level {
        status = format!(
            "level {} would draw about {:.0} tiles here (more than {max_tiles:.0}): showing {status}",
            key.level,
            estimate(lambda, m, key.level, w, h)
        );
    }
    Some(Ok(Built {
        key: key.clone(),
        mesh: builder.mesh,
        anchor: key.area.0,
        level,
        tiles,
        centroids,
        status,
    }))
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use egui_kittest::Harness;
    use trihex::density::Procedural;
    use trihex::sampling::{CentroidOffsets, Request, Sampler};
    use trihex::tiling::{LibraryKey, library};

    fn lib() -> &'static RuleLibrary {
        library(LibraryKey::default()).expect("the default library")
    }

    fn input(level: u32, visible: (DVec2, DVec2)) -> OverlayInput {
        let screen = egui::Rect::from_min_size(Pos2::ZERO, egui::vec2(800.0, 800.0));
        OverlayInput {
            library: lib(),
            seed: 3,
            domain: Domain::UNIT,
            level,
            colour_by: ColourBy::Shape,
            visible,
            screen_from_domain: ScreenFromDomain::fit(visible.0, visible.1, screen),
        }
    }

    fn key(overlay: &TileOverlay, input: &OverlayInput) -> Key {
        overlay.key_for(input).expect("valid").expect("visible")
    }

    #[test]
    fn screen_map_flips_y_and_inverts() {
        let screen = egui::Rect::from_min_max(Pos2::new(10.0, 20.0), Pos2::new(110.0, 220.0));
        let map = ScreenFromDomain::fit(DVec2::ZERO, DVec2::ONE, screen);
        assert_eq!(map.scale, 100.0);
        assert_eq!(map.apply(DVec2::new(0.0, 0.0)), Pos2::new(10.0, 170.0));
        assert_eq!(map.apply(DVec2::new(1.0, 1.0)), Pos2::new(110.0, 70.0));
        let p = DVec2::new(0.3, 0.7);
        assert!((map.invert(map.apply(p)) - p).length() < 1e-6);
    }

    #[test]
    fn sampler_dots_sit_at_the_overlay_tile_centroids() {
        // The sampler's dots (seed S, constant density, no table) and the overlay's tiles
        // (seed S) come from the same tree: every dot of rank > 0 is a tile centroid of its
        // level. A rank-0 dot glides from its parent's centroid to its own while its parent's
        // rank column is between 1 and 2 (the level-transition anchor of `CentroidOffsets`),
        // so it is only near one.
        let lib = lib();
        let seed = 3;
        let sampler = Sampler::new(lib).expect("sampler");
        let request = Request { seed, ..Request::count(3000) };
        let out =
            sampler.sample(&Procedural::Constant(1.0), &CentroidOffsets::new(lib), &request).expect("sample");
        let level = out.samples.iter().map(|s| s.level).max().expect("samples");
        let deepest: Vec<_> = out.samples.iter().filter(|s| s.level == level).collect();
        let dots: Vec<DVec2> = deepest.iter().filter(|s| s.rank > 0).map(|s| s.position).collect();
        let anchors: Vec<DVec2> = deepest.iter().filter(|s| s.rank == 0).map(|s| s.position).collect();
        assert!(dots.len() > 500, "{} dots of rank > 0 at level {level}", dots.len());
        let k = Key {
            library: lib as *const RuleLibrary as usize,
            seed,
            level: u32::from(level),
            colour_by: ColourBy::Rank,
            step_exp: -1,
            area: (DVec2::ZERO, DVec2::ONE),
            scale_exp: 10,
            domain: Domain::UNIT,
        };
        let built = build(lib, &k, f64::INFINITY, &Cancel::default()).expect("not cancelled").expect("built");
        assert_eq!(built.level, u32::from(level));
        let mut centroids = built.centroids.clone();
        centroids.sort_by(|a, b| a.x.total_cmp(&b.x));
        let is_centroid = |d: DVec2, tolerance: f64| {
            let from = centroids.partition_point(|c| c.x < d.x - tolerance);
            centroids[from..]
                .iter()
                .take_while(|c| c.x <= d.x + tolerance)
                .any(|c| (*c - d).length() < tolerance)
        };
        for &d in &dots {
            assert!(is_centroid(d, 1e-9), "dot {d} is not a tile centroid of level {level}");
        }
        // Rank-0 dots: within a fifth of the dot spacing of a centroid.
        let near = 0.2 / (deepest.len() as f64).sqrt();
        for &d in &anchors {
            assert!(is_centroid(d, near), "rank-0 dot {d} is not near a tile centroid of level {level}");
        }
        // Control: another seed's tree does not hold these dots.
        let other = build(lib, &Key { seed: seed + 1, ..k.clone() }, f64::INFINITY, &Cancel::default())
            .expect("x")
            .expect("built");
        let misses =
            dots.iter().filter(|d| !other.centroids.iter().any(|c| (*c - **d).length() < 1e-9)).count();
        assert!(misses > dots.len() / 2, "{misses} of {} dots also fit seed {}", dots.len(), seed + 1);
    }

    #[test]
    fn pure_pan_keeps_the_cache_and_zoom_or_leaving_it_rebuilds() {
        let overlay = TileOverlay::new();
        let mut overlay = overlay;
        let ctx = egui::Context::default();
        let view = (DVec2::new(0.40, 0.40), DVec2::new(0.50, 0.50));
        let first = key(&overlay, &input(3, view));
        overlay.job.ensure(&ctx, first.clone(), |_| None).expect("spawn");
        // Panning by a fifth of the view stays inside the cached area (half a view of margin).
        let pan = DVec2::splat(0.02);
        let mut panned = input(3, (view.0 + pan, view.1 + pan));
        panned.screen_from_domain.origin -= pan * panned.screen_from_domain.scale;
        assert_eq!(key(&overlay, &panned), first);
        // Leaving the cached area, zooming in 4× or changing the level needs a new build.
        assert_ne!(key(&overlay, &input(3, (view.0 + DVec2::splat(0.2), view.1 + DVec2::splat(0.2)))), first);
        assert_ne!(key(&overlay, &input(3, (DVec2::splat(0.44), DVec2::splat(0.465)))), first);
        assert_ne!(key(&overlay, &input(4, view)), first);
    }

    #[test]
    fn overlay_paints_tiles_and_caps_the_count() {
        let mut overlay = TileOverlay::new();
        let status = std::cell::RefCell::new(String::new());
        let unit = (DVec2::ZERO, DVec2::ONE);
        {
            let mut harness = Harness::new_ui(|ui| {
                let painter = ui.painter().clone();
                *status.borrow_mut() = overlay.paint(&painter, &input(3, unit)).to_owned();
            });
            for _ in 0..3000 {
                harness.step();
                if status.borrow().starts_with("level 3: ") {
                    break;
                }
                std::thread::sleep(Duration::from_millis(20));
            }
        }
        let status = status.into_inner();
        assert!(status.starts_with("level 3: "), "{status}");
        let built = overlay.built().expect("built");
        assert!(built.tiles > 1000 && !built.mesh.vertices.is_empty(), "{} tiles", built.tiles);
        // Level 5 of λ = 37, m = 3 has ≈ 2.4·10⁶ tiles in the unit square: coarsened.
        let k = Key { level: 5, ..built.key.clone() };
        let capped = build(lib(), &k, MAX_TILES, &Cancel::default()).expect("x").expect("built");
        assert!(capped.level < 5 && (capped.tiles as f64) <= MAX_TILES * 1.2, "{} tiles", capped.tiles);
        assert!(capped.status.contains("showing level"), "{}", capped.status);
        // An unsupported level is an error message, not a panic.
        let bad = input(999, unit);
        assert!(overlay.key_for(&bad).is_err());
    }

    #[test]
    fn mesh_build_and_frame_cost() {
        // Measured (not asserted): build time and tile count at typical levels, and the
        // per-frame transform.
        let lib = lib();
        for (level, area) in [(3, 1.0), (4, 0.3), (5, 0.05)] {
            let k = Key {
                library: lib as *const RuleLibrary as usize,
                seed: 1,
                level,
                colour_by: ColourBy::Shape,
                step_exp: -2,
                area: (DVec2::ZERO, DVec2::splat(area)),
                scale_exp: 10,
                domain: Domain::UNIT,
            };
            let b = build(lib, &k, MAX_TILES, &Cancel::default()).expect("x").expect("built");
            let t = Instant::now();
            let mut out = Mesh::default();
            transform_into(
                &b.mesh,
                b.anchor,
                &ScreenFromDomain { scale: 1000.0, origin: DVec2::ZERO },
                &mut out,
            );
            eprintln!(
                "level {level} over {area}²: {} (drawn level {}), {} vertices, frame transform {:.2?}",
                b.status,
                b.level,
                b.mesh.vertices.len(),
                t.elapsed()
            );
            assert_eq!(out.vertices.len(), b.mesh.vertices.len());
        }
    }
}

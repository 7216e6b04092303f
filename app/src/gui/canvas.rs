//! The canvas: the stipples on screen, pan (drag) and zoom at the cursor (wheel or pinch),
//! double-click to fit, a right-drag to choose the spectrum's region, and the underlay.
//!
//! Dots are textured quads (an anti-aliased disc or ring sprite) in one mesh. Their centres
//! and radii are cached in f32 domain units and rebuilt only when the points or the dot sizes
//! change (the cache key); a pan or zoom only moves the quads by the view's transform, with the
//! dots outside the canvas culled. f64 domain units up to here; f32 only in the mesh.
//!
//! Above [`RASTER_FROM`] dots a mesh of quads costs more per frame than a frame has (10⁶ dots:
//! ≈ 60 ms to fill, and as long again to tessellate and upload). Such a layer is drawn as one
//! picture instead: the dots rasterized (anti-aliased coverage) at the screen's pixel size
//! over the visible area and a margin, uploaded once as a texture. A pan inside the margin
//! only moves the picture; a zoom stretches it until the view rests ([`RASTER_REST`]), then it
//! is redrawn at the new scale; leaving the margin redraws it at once.

use std::sync::Arc;
use std::time::{Duration, Instant};

use egui::epaint::{Mesh, Vertex};
use egui::{Color32, ColorImage, Pos2, Rect, Sense, TextureHandle, TextureOptions, pos2, vec2};
use trihex::DVec2;
use trihex::points::Domain;

/// Side of the dot sprites (pixels).
const SPRITE_SIDE: usize = 64;

/// Smallest radius a dot is drawn with (screen points), so that dots never vanish when zoomed
/// far out.
const MIN_DOT_PX: f32 = 0.6;

/// Margin left around the image when fitting (screen points).
const FIT_MARGIN_PX: f64 = 16.0;

/// From this many dots a layer is drawn as a picture (module docs).
pub const RASTER_FROM: usize = 150_000;

/// How long the view rests before a stretched picture is redrawn at the new scale.
const RASTER_REST: Duration = Duration::from_millis(120);

/// Margin of the picture around the visible area, as a fraction of the visible size per side.
const RASTER_MARGIN: f64 = 0.25;

/// Largest side of the picture (pixels); the margin shrinks to keep within it.
const RASTER_MAX_SIDE: usize = 4096;

/// Zoom range, as a multiple of the fitted scale: the widest the zoom limit setting allows
/// (`settings::MAX_ZOOM_RANGE` bounds the limit itself).
const ZOOM_RANGE: (f64, f64) = (0.2, 65_536.0);

/// The view: which domain point is at the canvas centre and how large a domain unit is.
///
/// `screen = canvas_centre + (p − centre)·px_per_unit`, y flipped (domain y up, screen y down).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct View {
    /// Domain point at the canvas centre (domain units).
    pub centre: DVec2,
    /// Screen points per domain unit (> 0).
    pub px_per_unit: f64,
}

impl View {
    /// The view showing all of `domain` inside `rect`, centred.
    pub fn fit(domain: Domain, rect: Rect) -> View {
        let w = (f64::from(rect.width()) - 2.0 * FIT_MARGIN_PX).max(1.0);
        let h = (f64::from(rect.height()) - 2.0 * FIT_MARGIN_PX).max(1.0);
        let px_per_unit = (w / domain.width).min(h / domain.height);
        View { centre: DVec2::new(domain.width, domain.height) * 0.5, px_per_unit }
    }

    /// A domain point on the screen.
    pub fn screen_from_domain(&self, rect: Rect, p: DVec2) -> Pos2 {
        let c = rect.center();
        let d = (p - self.centre) * self.px_per_unit;
        pos2(c.x + d.x as f32, c.y - d.y as f32)
    }

    /// A screen point in domain units.
    pub fn domain_from_screen(&self, rect: Rect, s: Pos2) -> DVec2 {
        let c = rect.center();
        self.centre + DVec2::new(f64::from(s.x - c.x), f64::from(c.y - s.y)) / self.px_per_unit
    }

    /// The domain rectangle the canvas shows: (min, max) corners.
    pub fn visible(&self, rect: Rect) -> (DVec2, DVec2) {
        let a = self.domain_from_screen(rect, rect.left_bottom());
        let b = self.domain_from_screen(rect, rect.right_top());
        (a.min(b), a.max(b))
    }

    /// Zooms by `factor` keeping the domain point under `anchor` in place; the scale stays
    /// within [`ZOOM_RANGE`] of `fitted`, and at most `max_zoom` times it.
    fn zoom_at(&mut self, rect: Rect, anchor: Pos2, factor: f64, fitted: f64, max_zoom: f64) {
        let before = self.domain_from_screen(rect, anchor);
        let top = max_zoom.clamp(1.0, ZOOM_RANGE.1);
        let ppu = (self.px_per_unit * factor).clamp(fitted * ZOOM_RANGE.0, fitted * top);
        self.px_per_unit = ppu;
        let after = self.domain_from_screen(rect, anchor);
        self.centre += before - after;
    }
}

/// One layer of dots: the cache and the screen mesh it fills.
#[derive(Default)]
struct DotLayer {
    /// What the cache was built from: the points' allocation and the radii's generation.
    key: Option<(usize, u64)>,
    /// Centres (domain units, f32 for drawing).
    centres: Vec<[f32; 2]>,
    /// Radii (domain units).
    radii: Vec<f32>,
    /// The quads of the visible dots (screen points), refilled when its key changes.
    mesh: Arc<Mesh>,
    /// What `mesh` shows: the cache key, the view, the canvas and clip rectangles, the
    /// texture and the colour (bit patterns, so any change refills it).
    mesh_key: Option<MeshKey>,
    /// The picture of a large layer (module docs).
    raster: Option<Raster>,
    /// How many times the picture was drawn.
    redraws: u64,
}

/// What a layer's mesh was filled for (see [`DotLayer::mesh`]).
type MeshKey = ((usize, u64), [u64; 3], [u32; 8], egui::TextureId, Color32);

/// A layer's dots as one picture.
struct Raster {
    /// What it shows: the layer's key, colour, ring or disc, pixels per point.
    key: ((usize, u64), Color32, bool, u32),
    /// Screen points per domain unit it was drawn at.
    px_per_unit: f64,
    /// Domain point at its top-left corner, and at its bottom-right one.
    top_left: DVec2,
    bottom_right: DVec2,
    texture: TextureHandle,
}

/// Where a picture lies in the domain.
#[derive(Clone, Copy, Debug, PartialEq)]
struct PictureFrame {
    /// Domain point at the top-left corner.
    top_left: DVec2,
    /// Pixels per domain unit (> 0).
    px_per_unit: f64,
    /// Width and height in pixels.
    size: [usize; 2],
}

/// How a layer's dots look.
#[derive(Clone, Copy, Debug)]
struct Ink {
    colour: Color32,
    /// Rings instead of discs.
    ring: bool,
    /// The sprite of the quads.
    sprite: egui::TextureId,
}

/// How a large layer is drawn this frame.
#[derive(Clone, Copy, Debug, PartialEq)]
enum RasterUse {
    /// The picture as it is (moved, or stretched while the view moves).
    Keep,
    /// A new picture at the view's scale.
    Redraw,
}

/// Rasterizes dots (centres and radii in domain units) into a `size` picture whose top-left
/// corner is the domain point `top_left`, at `px_per_unit` pixels per domain unit (y down in
/// the picture, up in the domain). Each dot adds its anti-aliased coverage (a disc, or a ring
/// of the sprite's proportions), at least a disc of radius `min_px` pixels; the sum is clamped
/// to full ink. Returns premultiplied `colour` scaled by the coverage.
fn rasterize(
    centres: &[[f32; 2]],
    radii: &[f32],
    frame: &PictureFrame,
    ring: bool,
    colour: Color32,
    min_px: f32,
) -> ColorImage {
    let PictureFrame { top_left, px_per_unit, size } = *frame;
    let [w, h] = size;
    let mut ink = vec![0f32; w * h];
    let s = px_per_unit as f32;
    let (ox, oy) = (top_left.x as f32, top_left.y as f32);
    for (c, &r) in centres.iter().zip(radii) {
        let (x, y) = ((c[0] - ox) * s, (oy - c[1]) * s);
        let r = (r * s).max(min_px);
        if x + r < 0.0 || y + r < 0.0 || x - r > w as f32 || y - r > h as f32 {
            continue;
        }
        if r < 1.0 {
            // Below a pixel: its area, split bilinearly over the four nearest pixel centres.
            let area = std::f32::consts::PI * r * r;
            let (fx, fy) = (x - 0.5, y - 0.5);
            let (ix, iy) = (fx.floor(), fy.floor());
            let (tx, ty) = (fx - ix, fy - iy);
            for (dx, dy, weight) in [
                (0, 0, (1.0 - tx) * (1.0 - ty)),
                (1, 0, tx * (1.0 - ty)),
                (0, 1, (1.0 - tx) * ty),
                (1, 1, tx * ty),
            ] {
                let (px, py) = (ix as i64 + dx, iy as i64 + dy);
                if px >= 0 && py >= 0 && (px as usize) < w && (py as usize) < h {
                    ink[py as usize * w + px as usize] += area * weight;
                }
            }
            continue;
        }
        let x0 = (x - r - 1.0).floor().max(0.0) as usize;
        let y0 = (y - r - 1.0).floor().max(0.0) as usize;
        let x1 = ((x + r + 1.0).ceil() as usize).min(w);
        let y1 = ((y + r + 1.0).ceil() as usize).min(h);
        for py in y0..y1 {
            for px in x0..x1 {
                let d = vec2(px as f32 + 0.5 - x, py as f32 + 0.5 - y).length();
                let outer = (r + 0.5 - d).clamp(0.0, 1.0);
                let inner = if ring { (d - 0.72 * r + 0.5).clamp(0.0, 1.0) } else { 1.0 };
                ink[py * w + px] += outer * inner;
            }
        }
    }
    let pixels = ink
        .iter()
        .map(|&a| {
            let a = a.min(1.0);
            Color32::from_rgba_premultiplied(
                (f32::from(colour.r()) * a) as u8,
                (f32::from(colour.g()) * a) as u8,
                (f32::from(colour.b()) * a) as u8,
                (f32::from(colour.a()) * a) as u8,
            )
        })
        .collect();
    ColorImage::new(size, pixels)
}

impl DotLayer {
    /// Rebuilds the cache if the points or radii changed (`radii` has one entry per point, or
    /// one for all).
    fn update(&mut self, points: &Arc<Vec<DVec2>>, radii: &[f64], radii_generation: u64) {
        let key = (Arc::as_ptr(points) as usize, radii_generation);
        if self.key == Some(key) {
            return;
        }
        self.key = Some(key);
        self.centres = points.iter().map(|p| [p.x as f32, p.y as f32]).collect();
        self.radii = match radii {
            [r] => vec![*r as f32; points.len()],
            rs => rs.iter().map(|&r| r as f32).collect(),
        };
        self.radii.resize(points.len(), radii.first().copied().unwrap_or(0.0) as f32);
    }

    /// How the picture serves `view` on `rect`: kept while it covers the visible area at the
    /// view's scale, or (stretched) while the view moves; redrawn otherwise.
    fn raster_use(
        &self,
        key: ((usize, u64), Color32, bool, u32),
        view: &View,
        rect: Rect,
        resting: bool,
    ) -> RasterUse {
        let Some(r) = self.raster.as_ref().filter(|r| r.key == key) else { return RasterUse::Redraw };
        let (lo, hi) = view.visible(rect);
        let covers = r.top_left.x <= lo.x
            && r.bottom_right.x >= hi.x
            && r.bottom_right.y <= lo.y
            && r.top_left.y >= hi.y;
        let same_scale = (r.px_per_unit / view.px_per_unit - 1.0).abs() < 1e-9;
        if (covers && same_scale) || (!same_scale && !resting) { RasterUse::Keep } else { RasterUse::Redraw }
    }

    /// The picture of this layer for `view` (module docs), as a textured rectangle, redrawn
    /// when needed at the screen's pixel size; `resting`: the view has not changed for
    /// [`RASTER_REST`].
    fn raster_shape(
        &mut self,
        ctx: &egui::Context,
        view: &View,
        rect: Rect,
        ink: Ink,
        resting: bool,
    ) -> egui::Shape {
        let ppp = ctx.pixels_per_point();
        let key = (self.key.unwrap_or_default(), ink.colour, ink.ring, ppp.to_bits());
        if self.raster_use(key, view, rect, resting) == RasterUse::Redraw {
            let (lo, hi) = view.visible(rect);
            let px_per_unit = view.px_per_unit * f64::from(ppp);
            let longest = ((hi - lo).max_element() * px_per_unit).max(1.0);
            let margin = RASTER_MARGIN.min((RASTER_MAX_SIDE as f64 / longest - 1.0).max(0.0) / 2.0);
            let grow = (hi - lo) * margin;
            let (lo, hi) = (lo - grow, hi + grow);
            let size = [
                (((hi.x - lo.x) * px_per_unit).ceil() as usize).clamp(1, RASTER_MAX_SIDE),
                (((hi.y - lo.y) * px_per_unit).ceil() as usize).clamp(1, RASTER_MAX_SIDE),
            ];
            let top_left = DVec2::new(lo.x, hi.y);
            self.redraws += 1;
            let frame = PictureFrame { top_left, px_per_unit, size };
            let image = rasterize(&self.centres, &self.radii, &frame, ink.ring, ink.colour, MIN_DOT_PX * ppp);
            let bottom_right = top_left + DVec2::new(size[0] as f64, -(size[1] as f64)) / px_per_unit;
            match &mut self.raster {
                Some(r) => {
                    r.texture.set(image, TextureOptions::LINEAR);
                    r.key = key;
                    r.px_per_unit = view.px_per_unit;
                    r.top_left = top_left;
                    r.bottom_right = bottom_right;
                }
                None => {
                    let texture = ctx.load_texture("trihex-dots", image, TextureOptions::LINEAR);
                    self.raster =
                        Some(Raster { key, px_per_unit: view.px_per_unit, top_left, bottom_right, texture });
                }
            }
        }
        let r = self.raster.as_ref().expect("drawn above");
        let screen = Rect::from_two_pos(
            view.screen_from_domain(rect, r.top_left),
            view.screen_from_domain(rect, r.bottom_right),
        );
        let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
        let mut mesh = Mesh::with_texture(r.texture.id());
        mesh.add_rect_with_uv(screen, uv, Color32::WHITE);
        egui::Shape::mesh(mesh)
    }

    /// The layer's shape for `view` on `rect` and how many dots it draws: the quads of the
    /// visible dots, or above [`RASTER_FROM`] dots the picture (module docs).
    fn shape(
        &mut self,
        ctx: &egui::Context,
        view: &View,
        rect: Rect,
        ink: Ink,
        resting: bool,
    ) -> (egui::Shape, usize) {
        if self.centres.len() >= RASTER_FROM {
            (self.raster_shape(ctx, view, rect, ink, resting), self.centres.len())
        } else {
            self.raster = None;
            let mesh = self.mesh(view, rect, rect, ink.sprite, ink.colour);
            let drawn = mesh.vertices.len() / 4;
            (egui::Shape::Mesh(mesh), drawn)
        }
    }

    /// Fills the screen mesh with the dots inside `clip` and returns it.
    fn mesh(
        &mut self,
        view: &View,
        rect: Rect,
        clip: Rect,
        texture: egui::TextureId,
        colour: Color32,
    ) -> Arc<Mesh> {
        let bits = |r: Rect| [r.min.x, r.min.y, r.max.x, r.max.y].map(f32::to_bits);
        let [a, b] = [bits(rect), bits(clip)];
        let key = (
            self.key.unwrap_or_default(),
            [view.centre.x.to_bits(), view.centre.y.to_bits(), view.px_per_unit.to_bits()],
            [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]],
            texture,
            colour,
        );
        if self.mesh_key == Some(key) {
            return self.mesh.clone();
        }
        self.mesh_key = Some(key);
        if Arc::get_mut(&mut self.mesh).is_none() {
            // Last frame's shape still holds it: start afresh rather than copy it to clear it.
            let n = self.centres.len();
            self.mesh = Arc::new(Mesh {
                vertices: Vec::with_capacity(4 * n),
                indices: Vec::with_capacity(6 * n),
                texture_id: texture,
            });
        }
        let mesh = Arc::make_mut(&mut self.mesh);
        mesh.texture_id = texture;
        mesh.vertices.clear();
        mesh.indices.clear();
        let c = rect.center();
        let (cx, cy) = (view.centre.x as f32, view.centre.y as f32);
        let s = view.px_per_unit as f32;
        let uv = [pos2(0.0, 0.0), pos2(1.0, 0.0), pos2(1.0, 1.0), pos2(0.0, 1.0)];
        for (p, &r) in self.centres.iter().zip(&self.radii) {
            let x = c.x + (p[0] - cx) * s;
            let y = c.y - (p[1] - cy) * s;
            let h = (r * s).max(MIN_DOT_PX);
            if x + h < clip.min.x || x - h > clip.max.x || y + h < clip.min.y || y - h > clip.max.y {
                continue;
            }
            let base = mesh.vertices.len() as u32;
            let corners = [pos2(x - h, y - h), pos2(x + h, y - h), pos2(x + h, y + h), pos2(x - h, y + h)];
            for (pos, uv) in corners.into_iter().zip(uv) {
                mesh.vertices.push(Vertex { pos, uv, color: colour });
            }
            mesh.indices.extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        self.mesh.clone()
    }
}

/// What the canvas draws this frame.
pub struct CanvasInput<'a> {
    /// The domain of the image.
    pub domain: Domain,
    /// The dots (domain units).
    pub points: &'a Arc<Vec<DVec2>>,
    /// Their radii (domain units): one per point, or one for all.
    pub radii: &'a [f64],
    /// Changes whenever `radii` changes.
    pub radii_generation: u64,
    /// Reference points to draw beside them (smaller, in red), if any.
    pub reference: Option<&'a Arc<Vec<DVec2>>>,
    /// Ink colour.
    pub colour: Color32,
    /// Filled discs or rings.
    pub filled: bool,
    /// The underlay picture, when shown.
    pub underlay: Option<&'a Arc<ColorImage>>,
    /// The zoom limit, as a multiple of the fitted scale.
    pub max_zoom: f64,
}

/// What happened on the canvas this frame.
pub struct CanvasOutput {
    /// The canvas rectangle.
    pub rect: Rect,
    /// The domain point under the cursor, if the cursor is on the canvas.
    pub hover: Option<DVec2>,
    /// The painter clipped to the canvas, for overlays.
    pub painter: egui::Painter,
}

/// The canvas's state across frames.
pub struct Canvas {
    /// The view; None until the first frame (then fitted).
    pub view: Option<View>,
    /// The view follows the window's size while it is fitted.
    fitted: bool,
    /// Scale of the fitted view (screen points per domain unit), for the zoom range.
    fitted_scale: f64,
    /// When the view last changed (for resampling once it rests).
    pub changed_at: Instant,
    /// The spectrum region chosen by a right-drag (domain units, min and max corners).
    pub region: Option<(DVec2, DVec2)>,
    drag_start: Option<DVec2>,
    dots: DotLayer,
    reference: DotLayer,
    disc: Option<TextureHandle>,
    ring: Option<TextureHandle>,
    underlay: Option<(usize, TextureHandle)>,
    /// Time spent building the last frame's dot meshes (the part of a frame the dot count
    /// drives).
    pub mesh_time: Duration,
    /// Time of the last redraw of a layer's picture (module docs), if any was drawn.
    pub picture_time: Duration,
    /// Dots drawn in the last frame (after culling).
    pub drawn: usize,
}

impl Default for Canvas {
    fn default() -> Self {
        Canvas {
            view: None,
            fitted: true,
            fitted_scale: 1.0,
            changed_at: Instant::now(),
            region: None,
            drag_start: None,
            dots: DotLayer::default(),
            reference: DotLayer::default(),
            disc: None,
            ring: None,
            underlay: None,
            mesh_time: Duration::ZERO,
            picture_time: Duration::ZERO,
            drawn: 0,
        }
    }
}

/// A white disc (`ring` false) or a ring of a quarter of the radius, with an anti-aliased edge
/// one pixel wide, on transparent.
fn sprite(ring: bool) -> ColorImage {
    let n = SPRITE_SIDE;
    let half = n as f32 / 2.0;
    let mut pixels = Vec::with_capacity(n * n);
    for row in 0..n {
        for col in 0..n {
            let d = vec2(col as f32 + 0.5 - half, row as f32 + 0.5 - half).length();
            let outer = (half - d).clamp(0.0, 1.0);
            let inner = if ring { (d - 0.72 * half).clamp(0.0, 1.0) } else { 1.0 };
            let a = (outer * inner * 255.0) as u8;
            pixels.push(Color32::from_white_alpha(a));
        }
    }
    ColorImage::new([n, n], pixels)
}

impl Canvas {
    /// Fits the view to the domain on the next frame.
    pub fn fit(&mut self) {
        self.view = None;
        self.fitted = true;
        self.changed_at = Instant::now();
    }

    /// Whether the view shows the whole image as fitted (no zoom in).
    pub fn is_fitted(&self) -> bool {
        self.fitted
    }

    /// How many times the fitted scale the view is zoomed in (1 when fitted).
    pub fn zoom(&self) -> f64 {
        self.view.map_or(1.0, |v| v.px_per_unit / self.fitted_scale)
    }

    /// Draws the canvas in the remaining space of `ui` and handles its input.
    pub fn ui(&mut self, ui: &mut egui::Ui, input: &CanvasInput<'_>) -> CanvasOutput {
        let (rect, response) = ui.allocate_exact_size(ui.available_size(), Sense::click_and_drag());
        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, ui.visuals().extreme_bg_color);
        let fitted = View::fit(input.domain, rect);
        self.fitted_scale = fitted.px_per_unit;
        if self.fitted || self.view.is_none() {
            self.view = Some(fitted);
        }
        let mut view = self.view.unwrap_or(fitted);

        // Input: pan, zoom at the cursor, fit, region.
        let mut changed = false;
        if response.double_clicked() {
            view = fitted;
            self.fitted = true;
            changed = true;
        }
        if response.dragged_by(egui::PointerButton::Primary) {
            let d = response.drag_delta();
            if d != egui::Vec2::ZERO {
                view.centre -= DVec2::new(f64::from(d.x), -f64::from(d.y)) / view.px_per_unit;
                self.fitted = false;
                changed = true;
            }
        }
        if let Some(pointer) = response.hover_pos() {
            let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            let factor = f64::from(pinch) * (f64::from(scroll) / 200.0).exp();
            if (factor - 1.0).abs() > 1e-6 {
                view.zoom_at(rect, pointer, factor, fitted.px_per_unit, input.max_zoom);
                self.fitted = false;
                changed = true;
            }
        }
        if response.drag_started_by(egui::PointerButton::Secondary) {
            self.drag_start = response.interact_pointer_pos().map(|p| view.domain_from_screen(rect, p));
        }
        if let (Some(a), Some(p)) = (self.drag_start, response.interact_pointer_pos())
            && response.dragged_by(egui::PointerButton::Secondary)
        {
            let b = view.domain_from_screen(rect, p);
            self.region = Some((a.min(b), a.max(b)));
        }
        if response.drag_stopped() {
            self.drag_start = None;
        }
        if changed {
            self.changed_at = Instant::now();
        }
        self.view = Some(view);

        // The page: the image's rectangle on white.
        let corner_a = view.screen_from_domain(rect, DVec2::ZERO);
        let corner_b = view.screen_from_domain(rect, DVec2::new(input.domain.width, input.domain.height));
        let image_rect = Rect::from_two_pos(corner_a, corner_b);
        painter.rect_filled(image_rect, 0.0, Color32::WHITE);
        if let Some(image) = input.underlay {
            let key = Arc::as_ptr(image) as usize;
            if self.underlay.as_ref().is_none_or(|(k, _)| *k != key) {
                let tex =
                    ui.ctx().load_texture("trihex-underlay", image.as_ref().clone(), TextureOptions::LINEAR);
                self.underlay = Some((key, tex));
            }
            if let Some((_, tex)) = &self.underlay {
                let uv = Rect::from_min_max(pos2(0.0, 0.0), pos2(1.0, 1.0));
                painter.image(tex.id(), image_rect, uv, Color32::from_white_alpha(110));
            }
        }

        // The dots.
        let ctx = ui.ctx().clone();
        let disc = self
            .disc
            .get_or_insert_with(|| ctx.load_texture("trihex-disc", sprite(false), TextureOptions::LINEAR))
            .id();
        let ring = self
            .ring
            .get_or_insert_with(|| ctx.load_texture("trihex-ring", sprite(true), TextureOptions::LINEAR))
            .id();
        let start = Instant::now();
        let resting = self.changed_at.elapsed() >= RASTER_REST;
        if !resting {
            ctx.request_repaint_after(RASTER_REST);
        }
        self.dots.update(input.points, input.radii, input.radii_generation);
        let texture = if input.filled { disc } else { ring };
        let ink = Ink { colour: input.colour, ring: !input.filled, sprite: texture };
        let redraws = self.dots.redraws;
        let (shape, drawn) = self.dots.shape(&ctx, &view, rect, ink, resting);
        if self.dots.redraws != redraws {
            self.picture_time = start.elapsed();
        }
        self.drawn = drawn;
        painter.add(shape);
        if let Some(reference) = input.reference {
            let r = input.radii.first().copied().unwrap_or(0.0) * 0.5;
            self.reference.update(reference, &[r], input.radii_generation);
            let red = Color32::from_rgba_unmultiplied(220, 40, 40, 200);
            let ink = Ink { colour: red, ring: false, sprite: disc };
            let (shape, _) = self.reference.shape(&ctx, &view, rect, ink, resting);
            painter.add(shape);
        }
        self.mesh_time = start.elapsed();

        if let Some((a, b)) = self.region {
            let r = Rect::from_two_pos(view.screen_from_domain(rect, a), view.screen_from_domain(rect, b));
            let accent = ui.visuals().selection.stroke.color;
            painter.rect_stroke(r, 0.0, egui::Stroke::new(1.5, accent), egui::StrokeKind::Middle);
        }
        let hover = response.hover_pos().map(|p| view.domain_from_screen(rect, p));
        CanvasOutput { rect, hover, painter }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zoom_keeps_the_point_under_the_cursor() {
        let rect = Rect::from_min_size(pos2(10.0, 20.0), vec2(800.0, 600.0));
        let domain = Domain { width: 1.0, height: 0.75 };
        let mut v = View::fit(domain, rect);
        let fitted = v.px_per_unit;
        let anchor = pos2(300.0, 150.0);
        let before = v.domain_from_screen(rect, anchor);
        v.zoom_at(rect, anchor, 3.0, fitted, ZOOM_RANGE.1);
        assert!((v.px_per_unit / fitted - 3.0).abs() < 1e-12);
        assert!((v.domain_from_screen(rect, anchor) - before).length() < 1e-6);
        // Round trip and the visible rectangle.
        let p = DVec2::new(0.3, 0.6);
        assert!((v.domain_from_screen(rect, v.screen_from_domain(rect, p)) - p).length() < 1e-5);
        let (lo, hi) = v.visible(rect);
        assert!(lo.x < before.x && before.x < hi.x && lo.y < before.y && before.y < hi.y);
        // The zoom range holds.
        v.zoom_at(rect, anchor, 1e9, fitted, ZOOM_RANGE.1);
        assert!((v.px_per_unit / fitted - ZOOM_RANGE.1).abs() < 1e-9);
        // The user's limit holds below it.
        v.zoom_at(rect, anchor, 1e9, fitted, 64.0);
        assert!((v.px_per_unit / fitted - 64.0).abs() < 1e-9);
    }

    #[test]
    fn dot_cache_culls_and_follows_its_key() {
        let rect = Rect::from_min_size(pos2(0.0, 0.0), vec2(100.0, 100.0));
        let view = View { centre: DVec2::splat(0.5), px_per_unit: 100.0 };
        let points = Arc::new(vec![DVec2::new(0.5, 0.5), DVec2::new(5.0, 5.0)]);
        let mut layer = DotLayer::default();
        layer.update(&points, &[0.01], 0);
        let mesh = layer.mesh(&view, rect, rect, egui::TextureId::default(), Color32::BLACK);
        assert_eq!(mesh.vertices.len(), 4, "the far dot is culled");
        assert!((mesh.vertices[2].pos.x - 51.0).abs() < 1e-4);
        // The same view reuses the mesh; a moved view refills it.
        let again = layer.mesh(&view, rect, rect, egui::TextureId::default(), Color32::BLACK);
        assert!(Arc::ptr_eq(&mesh, &again), "an unchanged view keeps the mesh");
        drop((mesh, again));
        let moved = View { centre: DVec2::new(0.6, 0.5), ..view };
        let mesh = layer.mesh(&moved, rect, rect, egui::TextureId::default(), Color32::BLACK);
        assert!((mesh.vertices[2].pos.x - 41.0).abs() < 1e-4, "the moved view refills the mesh");
        drop(mesh);
        // Same key: the cache is kept; a new generation rebuilds it.
        layer.update(&points, &[0.02], 0);
        assert_eq!(layer.radii[0], 0.01);
        layer.update(&points, &[0.02], 1);
        assert_eq!(layer.radii[0], 0.02);
    }

    #[test]
    fn raster_conserves_ink_and_culls() {
        let frame = PictureFrame { top_left: DVec2::new(0.0, 1.0), px_per_unit: 100.0, size: [100, 100] };
        let ink = |img: &ColorImage| img.pixels.iter().map(|p| f64::from(p.a()) / 255.0).sum::<f64>();
        // A dot of radius 3 px in the middle: its area in ink, full at its centre.
        let img = rasterize(&[[0.5, 0.5]], &[0.03], &frame, false, Color32::BLACK, 0.6);
        let area = std::f64::consts::PI * 9.0;
        assert!((ink(&img) - area).abs() < 0.05 * area, "{} vs {area}", ink(&img));
        assert_eq!(img.pixels[50 * 100 + 50].a(), 255);
        // Sub-pixel dots keep their area too (0.3 px: π·0.09 each).
        let centres: Vec<[f32; 2]> = (0..50).map(|i| [0.1 + 0.015 * i as f32, 0.37]).collect();
        let img = rasterize(&centres, &[0.003; 50], &frame, false, Color32::BLACK, 0.0);
        let area = 50.0 * std::f64::consts::PI * 0.09;
        assert!((ink(&img) - area).abs() < 0.05 * area + 0.2, "{} vs {area}", ink(&img));
        // A ring has less ink than the disc; a dot outside the picture none.
        let ring = rasterize(&[[0.5, 0.5]], &[0.03], &frame, true, Color32::BLACK, 0.6);
        assert!(ink(&ring) < 0.7 * std::f64::consts::PI * 9.0 && ink(&ring) > 1.0);
        let outside = rasterize(&[[1.5, 0.5]], &[0.03], &frame, false, Color32::BLACK, 0.6);
        assert_eq!(ink(&outside), 0.0);
    }

    #[test]
    fn picture_moves_on_pan_stretches_on_zoom_and_is_redrawn() {
        let ctx = egui::Context::default();
        let rect = Rect::from_min_size(pos2(0.0, 0.0), vec2(200.0, 100.0));
        let points =
            Arc::new((0..RASTER_FROM).map(|i| DVec2::new((i % 1000) as f64 / 1000.0, 0.5)).collect());
        let mut layer = DotLayer::default();
        layer.update(&points, &[0.001], 0);
        let ink = Ink { colour: Color32::BLACK, ring: false, sprite: egui::TextureId::default() };
        let view = View { centre: DVec2::splat(0.5), px_per_unit: 400.0 };
        let key = (layer.key.unwrap(), Color32::BLACK, false, ctx.pixels_per_point().to_bits());
        assert_eq!(layer.raster_use(key, &view, rect, true), RasterUse::Redraw, "no picture yet");
        let _ = layer.shape(&ctx, &view, rect, ink, true);
        assert_eq!(layer.raster_use(key, &view, rect, true), RasterUse::Keep);
        // A pan inside the margin (a quarter of the view per side) keeps it; beyond, redraw.
        let small = View { centre: view.centre + DVec2::new(0.05, 0.0), ..view };
        assert_eq!(layer.raster_use(key, &small, rect, true), RasterUse::Keep);
        let far = View { centre: view.centre + DVec2::new(0.3, 0.0), ..view };
        assert_eq!(layer.raster_use(key, &far, rect, true), RasterUse::Redraw);
        // A zoom stretches it while the view moves, and redraws it once it rests.
        let zoomed = View { px_per_unit: 800.0, ..view };
        assert_eq!(layer.raster_use(key, &zoomed, rect, false), RasterUse::Keep);
        assert_eq!(layer.raster_use(key, &zoomed, rect, true), RasterUse::Redraw);
        // Another colour is another picture; fewer dots than RASTER_FROM are quads.
        let red = (key.0, Color32::RED, false, key.3);
        assert_eq!(layer.raster_use(red, &view, rect, true), RasterUse::Redraw);
        let few = Arc::new(vec![DVec2::splat(0.5)]);
        layer.update(&few, &[0.001], 1);
        let (shape, drawn) = layer.shape(&ctx, &view, rect, ink, true);
        assert!(matches!(shape, egui::Shape::Mesh(m) if m.vertices.len() == 4) && drawn == 1);
        assert!(layer.raster.is_none());
    }
}

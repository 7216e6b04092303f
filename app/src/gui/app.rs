//! The main window: settings and runtime state, the frame loop (replies from the worker, new
//! requests when an input changed, the panels, the canvas and its overlays).
//!
//! Only what changed is recomputed: a sampling is asked for only when its inputs differ from
//! the last request; dot radii only when the points or the dot settings change; the spectrum
//! only while its panel is shown; tile borders only while they are shown.

use std::sync::Arc;
use std::time::Duration;

use egui::{Color32, Key, KeyboardShortcut, Modifiers};
use trihex::DVec2;
use trihex::density::Density;
use trihex::export::PageFit;
use trihex::points::Domain;

use super::canvas::{Canvas, CanvasInput};
use super::export::{ExportJob, dialog_ui};
use super::panels;
use super::pipeline::{SampleSpec, Stipples, ViewSpec, tiling_library};
use super::settings::{BorderColour, ImageSource, STORAGE_KEY, Settings, SizeMode};
use super::status;
use super::worker::{Job, JobId, Reply, Worker};
use crate::cli::lut_args;
use crate::cli::stipple::dot_size::DotSize;
use crate::views::bake_window::BakeWindow;
use crate::views::spectrum_panel::{SpectrumInput, SpectrumPanel};
use crate::views::tile_inspector::TileInspector;
use crate::views::tile_overlay::{ColourBy, OverlayInput, ScreenFromDomain, TileOverlay};

/// Zoom (times the fitted scale) from which the visible area is resampled.
const RESAMPLE_ZOOM: f64 = 1.5;

/// How long the view must rest before the visible area is resampled.
const RESAMPLE_REST: Duration = Duration::from_millis(180);

/// Progress is shown for jobs running longer than this (no flicker for quick ones).
const PROGRESS_AFTER: Duration = Duration::from_millis(120);

/// Millimetres per domain unit when the page setting is invalid (A4's short side).
const FALLBACK_MM_PER_UNIT: f64 = 190.0;

/// A message in the window.
#[derive(Clone, Debug, PartialEq)]
pub struct Message {
    /// The text, one line.
    pub text: String,
    /// An error (red) or a notice.
    pub error: bool,
}

/// Dot radii for the canvas, and what they were computed from.
#[derive(Default)]
struct Radii {
    key: Option<(usize, String, u64)>,
    /// Radii in domain units, one per dot (or one for all).
    domain_units: Vec<f64>,
    generation: u64,
}

/// The app.
pub struct TrihexApp {
    /// The user's choices (persisted).
    pub settings: Settings,
    worker: Worker,
    canvas: Canvas,
    /// The full image's sampling on screen.
    stipples: Option<Box<Stipples>>,
    /// The zoomed view's resampling, when it is shown instead.
    view_stipples: Option<Box<Stipples>>,
    requested: Option<SampleSpec>,
    requested_view: Option<SampleSpec>,
    sample_job: Option<JobId>,
    export_job: Option<JobId>,
    /// Latest message.
    pub message: Option<Message>,
    /// Text of the image path field.
    pub path_text: String,
    export_open: bool,
    /// Time from asking for a sampling to its result arriving (the last full sampling).
    pub last_latency: Option<Duration>,
    points_generation: u64,
    radii: Radii,
    spectrum: SpectrumPanel,
    inspector: TileInspector,
    /// The bake window's state and its running bake (its own thread).
    pub(super) bake: BakeWindow,
    /// Whether the bake window is shown.
    bake_open: bool,
    overlay: TileOverlay,
    overlay_status: String,
    /// Native file dialogs are offered (off in tests).
    dialogs: bool,
    /// Shown in the status bar: the time of the last frame's dot mesh.
    frame_time: Duration,
    /// The domain point under the cursor.
    hover: Option<DVec2>,
    /// The canvas rectangle of the last frame.
    canvas_rect: Option<egui::Rect>,
}

impl TrihexApp {
    /// The app, with the settings of the last run (if eframe kept them).
    pub fn new(cc: &eframe::CreationContext<'_>) -> TrihexApp {
        let settings: Settings =
            cc.storage.and_then(|s| eframe::get_value(s, STORAGE_KEY)).unwrap_or_default();
        super::style::apply(&cc.egui_ctx);
        TrihexApp::with_settings(&cc.egui_ctx, settings, true)
    }

    /// The app with `settings`; `dialogs` offers native file dialogs.
    pub fn with_settings(ctx: &egui::Context, settings: Settings, dialogs: bool) -> TrihexApp {
        let ctx = ctx.clone();
        TrihexApp::with_wake(settings, dialogs, move || ctx.request_repaint())
    }

    /// The app with `settings`, whose background worker calls `wake` whenever a reply is
    /// ready (the event loop's repaint request; the tests route it to their harness).
    pub fn with_wake(settings: Settings, dialogs: bool, wake: impl Fn() + Send + 'static) -> TrihexApp {
        let path_text = match &settings.source {
            ImageSource::File(p) => p.display().to_string(),
            ImageSource::Default => String::new(),
        };
        TrihexApp {
            settings,
            worker: Worker::start(wake),
            canvas: Canvas::default(),
            stipples: None,
            view_stipples: None,
            requested: None,
            requested_view: None,
            sample_job: None,
            export_job: None,
            message: None,
            path_text,
            export_open: false,
            last_latency: None,
            points_generation: 0,
            radii: Radii::default(),
            spectrum: SpectrumPanel::new(),
            inspector: TileInspector::new(),
            bake: BakeWindow::new(),
            bake_open: false,
            overlay: TileOverlay::new(),
            overlay_status: String::new(),
            dialogs,
            frame_time: Duration::ZERO,
            hover: None,
            canvas_rect: None,
        }
    }

    /// The stipples on screen: the zoomed resampling if there is one, else the full sampling.
    fn shown(&self) -> Option<&Stipples> {
        self.view_stipples.as_deref().or(self.stipples.as_deref())
    }

    fn domain(&self) -> Domain {
        self.stipples.as_ref().map_or(Domain::for_image(451, 300), |s| s.density.domain())
    }

    /// Millimetres per domain unit on the export page.
    fn mm_per_unit(&self) -> f64 {
        let domain = self.domain();
        self.settings
            .export
            .page_for(domain)
            .ok()
            .and_then(|p| PageFit::new(domain, &p).ok())
            .map_or(FALLBACK_MM_PER_UNIT, |f| f.mm_per_unit())
    }

    fn dot_size(&self) -> DotSize {
        let d = &self.settings.dots;
        match d.mode {
            SizeMode::Auto => DotSize::Auto,
            SizeMode::Constant => DotSize::Constant(d.constant_mm),
            SizeMode::Range => DotSize::Range { min: d.range_mm.0, max: d.range_mm.1.max(d.range_mm.0) },
        }
    }

    /// The full sampling the settings ask for.
    fn full_spec(&self) -> SampleSpec {
        let s = &self.settings;
        SampleSpec {
            source: s.source.clone(),
            mapping: s.mapping,
            table: s.table.clone(),
            transition: s.transition.transition(),
            seed: s.seed,
            amount: s.amount,
            page: s.export.clone(),
            view: None,
            reference: s.overlays.reference,
            max_level: s.max_level,
        }
    }

    /// Handles the worker's replies.
    fn take_replies(&mut self) {
        for reply in self.worker.poll() {
            match reply {
                Reply::Sampled { id, asked, stipples } => {
                    if Some(id) == self.sample_job {
                        self.sample_job = None;
                    }
                    self.points_generation += 1;
                    if stipples.view.is_some() {
                        self.view_stipples = Some(stipples);
                    } else {
                        self.last_latency = Some(asked.elapsed());
                        self.stipples = Some(stipples);
                        self.view_stipples = None;
                        self.requested_view = None;
                    }
                }
                Reply::Exported { id, message } => {
                    if Some(id) == self.export_job {
                        self.export_job = None;
                    }
                    self.message = Some(Message { text: message, error: false });
                }
                Reply::Failed { id, message } => {
                    if Some(id) == self.sample_job {
                        self.sample_job = None;
                        // Keep what is on screen, and the choices that made it.
                        match &self.stipples {
                            Some(shown) => {
                                self.settings.source = shown.source.clone();
                                self.settings.table = shown.table.clone();
                            }
                            // Nothing on screen yet and the table failed: start with none.
                            None if !lut_args::is_none(&self.settings.table) => {
                                self.settings.table = lut_args::NONE.to_string();
                                self.requested = None;
                            }
                            None => {}
                        }
                        if let Some(r) = &mut self.requested {
                            r.source = self.settings.source.clone();
                            r.table = self.settings.table.clone();
                        }
                    }
                    if Some(id) == self.export_job {
                        self.export_job = None;
                    }
                    self.message = Some(Message { text: message, error: true });
                }
                Reply::Cancelled { id } => {
                    if Some(id) == self.sample_job {
                        self.sample_job = None;
                        // Ask again only when something changes.
                        self.requested = Some(self.full_spec());
                    }
                    if Some(id) == self.export_job {
                        self.export_job = None;
                    }
                    self.message = Some(Message { text: "cancelled".into(), error: false });
                }
            }
        }
        if self.worker.is_dead() && self.message.is_none() {
            self.message = Some(Message { text: "the background worker stopped".into(), error: true });
        }
    }

    /// Asks for the full sampling when the settings changed; true if it did.
    fn request_full(&mut self) -> bool {
        let spec = self.full_spec();
        if self.requested.as_ref() == Some(&spec) {
            return false;
        }
        self.requested = Some(spec.clone());
        self.sample_job = Some(self.worker.submit(Job::Sample(Box::new(spec))));
        true
    }

    /// Asks for a sampling when the settings or the zoomed view changed.
    fn request(&mut self, ctx: &egui::Context) {
        if self.request_full() {
            return;
        }
        let Some(full) = self.stipples.as_ref() else { return };
        let zoomed =
            self.settings.resample_zoomed && self.canvas.zoom() > RESAMPLE_ZOOM && !self.canvas.is_fitted();
        if !zoomed {
            self.view_stipples = None;
            self.requested_view = None;
            return;
        }
        let rest = self.canvas.changed_at.elapsed();
        if rest < RESAMPLE_REST {
            ctx.request_repaint_after(RESAMPLE_REST - rest);
            return;
        }
        let (Some(view), Some(rect)) = (self.canvas.view, self.canvas_rect) else { return };
        let domain = full.density.domain();
        let (lo, hi) = view.visible(rect);
        let (lo, hi) = (lo.max(DVec2::ZERO), hi.min(DVec2::new(domain.width, domain.height)));
        if !(lo.x < hi.x && lo.y < hi.y) {
            return;
        }
        let zoom = self.canvas.zoom();
        let mut spec = self.full_spec();
        spec.view = Some(ViewSpec { min: lo, max: hi, scale: full.sampling.summary.scale * zoom * zoom });
        if self.requested_view.as_ref() != Some(&spec) {
            self.requested_view = Some(spec.clone());
            self.sample_job = Some(self.worker.submit(Job::Sample(Box::new(spec))));
        }
    }

    /// Recomputes the dot radii when the points or the dot settings changed.
    fn update_radii(&mut self) {
        let mm_per_unit = self.mm_per_unit();
        let dot_size = self.dot_size();
        let Some(shown) = self.shown() else { return };
        let key = (Arc::as_ptr(&shown.points) as usize, format!("{dot_size:?}"), mm_per_unit.to_bits());
        if self.radii.key.as_ref() == Some(&key) {
            return;
        }
        let mut radii = dot_size.radii(&shown.sampling, &*shown.density, mm_per_unit);
        // A zoomed resampling is denser by zoom²: fixed radii shrink with the spacing (the
        // automatic radius follows the sampling's own scale already).
        if let (Some(_), Some(full)) = (shown.view, &self.stipples)
            && dot_size != DotSize::Auto
            && shown.sampling.summary.scale > 0.0
        {
            let f = (full.sampling.summary.scale / shown.sampling.summary.scale).sqrt();
            radii.iter_mut().for_each(|r| *r *= f);
        }
        radii.iter_mut().for_each(|r| *r /= mm_per_unit);
        if dot_size == DotSize::Auto {
            radii.truncate(1);
        }
        self.radii = Radii { key: Some(key), domain_units: radii, generation: self.radii.generation + 1 };
    }

    /// Starts an export of the full sampling as the dialog says.
    fn start_export(&mut self) {
        let Some(full) = self.stipples.as_ref() else {
            self.message = Some(Message { text: "nothing to export yet".into(), error: true });
            return;
        };
        let e = &self.settings.export;
        let domain = full.density.domain();
        let page = match e.page_for(domain) {
            Ok(p) => p,
            Err(err) => {
                self.message = Some(Message { text: crate::cli::one_line(&err), error: true });
                return;
            }
        };
        let borders = if e.tile_borders && e.format == super::settings::ExportFormat::Svg {
            match super::pipeline::tiling_library() {
                Ok(lib) => Some((lib, self.settings.seed, e.border_level)),
                Err(err) => {
                    self.message = Some(Message { text: crate::cli::one_line(&err), error: true });
                    return;
                }
            }
        } else {
            None
        };
        let [r, g, b] = self.settings.dots.colour;
        let s = &self.settings;
        let metadata = vec![
            ("generator".to_string(), format!("trihex {} (desktop app)", env!("CARGO_PKG_VERSION"))),
            ("image".to_string(), full.source.name()),
            ("dots".to_string(), full.points.len().to_string()),
            ("mapping".to_string(), serde_json::to_string(&s.mapping).unwrap_or_default()),
            ("seed".to_string(), s.seed.to_string()),
            ("tiling".to_string(), super::pipeline::TILING.to_string()),
            ("table".to_string(), crate::cli::lut_args::describe(&s.table)),
            ("transition".to_string(), format!("{:?}", full.transition)),
            ("dot radius".to_string(), format!("{:?}", self.dot_size())),
        ];
        let job = ExportJob {
            path: e.path.trim().into(),
            format: e.format,
            sampling: full.sampling.clone(),
            points: full.points.clone(),
            density: full.density.clone(),
            dot_size: self.dot_size(),
            page,
            domain,
            pen_mm: (e.plotter && e.format == super::settings::ExportFormat::Svg).then_some(e.pen_mm),
            dpi: e.dpi,
            colour: format!("#{r:02x}{g:02x}{b:02x}"),
            metadata,
            borders,
        };
        self.export_job = Some(self.worker.submit(Job::Export(Box::new(job))));
    }

    /// Opens an image with the native dialog (if offered).
    fn open_dialog(&mut self) {
        if !self.dialogs {
            return;
        }
        if let Some(p) = rfd::FileDialog::new()
            .add_filter("images", &["png", "jpg", "jpeg", "bmp", "tif", "tiff", "webp", "gif", "tga", "pnm"])
            .pick_file()
        {
            self.path_text = p.display().to_string();
            self.settings.source = ImageSource::File(p);
        } else {
            self.message = Some(Message {
                text: "no file chosen (without a file dialog, type the path under Image)".into(),
                error: false,
            });
        }
    }

    /// Keyboard shortcuts: Ctrl+O open, Ctrl+E export, Ctrl+S save preset, Ctrl+Q quit; with no text field
    /// focused: F fit, I image underlay, T tile borders, R reference points, S spectrum.
    fn shortcuts(&mut self, ctx: &egui::Context) {
        let shortcut = |m, k| ctx.input_mut(|i| i.consume_shortcut(&KeyboardShortcut::new(m, k)));
        if shortcut(Modifiers::COMMAND, Key::O) {
            self.open_dialog();
        }
        if shortcut(Modifiers::COMMAND, Key::E) {
            self.export_open = true;
        }
        if shortcut(Modifiers::COMMAND, Key::S) {
            self.save_preset();
        }
        if shortcut(Modifiers::COMMAND, Key::Q) {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
        if ctx.egui_wants_keyboard_input() {
            return;
        }
        let o = &mut self.settings.overlays;
        ctx.input(|i| {
            if i.key_pressed(Key::F) {
                self.canvas.fit();
            }
            if i.key_pressed(Key::I) {
                o.image = !o.image;
            }
            if i.key_pressed(Key::T) {
                o.tiles = !o.tiles;
            }
            if i.key_pressed(Key::R) {
                o.reference = !o.reference;
            }
            if i.key_pressed(Key::S) {
                self.settings.spectrum_open = !self.settings.spectrum_open;
            }
        });
    }

    /// Saves the settings as a preset at the preset path.
    pub fn save_preset(&mut self) {
        let path = std::path::PathBuf::from(self.settings.preset_path.trim());
        self.message = Some(match self.settings.save_preset(&path) {
            Ok(()) => Message { text: format!("saved preset {}", path.display()), error: false },
            Err(e) => Message { text: crate::cli::one_line(&e), error: true },
        });
    }

    /// Loads the preset at the preset path (the preset path itself is kept).
    pub fn load_preset(&mut self) {
        let path = std::path::PathBuf::from(self.settings.preset_path.trim());
        match Settings::load_preset(&path) {
            Ok(mut s) => {
                s.preset_path = self.settings.preset_path.clone();
                self.path_text = match &s.source {
                    ImageSource::File(p) => p.display().to_string(),
                    ImageSource::Default => String::new(),
                };
                self.settings = s;
                self.message =
                    Some(Message { text: format!("loaded preset {}", path.display()), error: false });
            }
            Err(e) => self.message = Some(Message { text: crate::cli::one_line(&e), error: true }),
        }
    }

    /// Takes images dropped on the window.
    fn dropped(&mut self, ctx: &egui::Context) {
        let dropped = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .find_map(|f| Some(f.path().to_path_buf()).filter(|p| !p.as_os_str().is_empty()))
        });
        if let Some(p) = dropped {
            self.path_text = p.display().to_string();
            self.settings.source = ImageSource::File(p);
        }
    }

    /// The spectrum panel's contents: the stipples on screen, in the region chosen on the
    /// canvas (or the zoomed view, or the whole image).
    fn spectrum_ui(&mut self, ui: &mut egui::Ui) {
        ui.heading("Spectrum");
        ui.weak("right-drag on the canvas to choose a region");
        let Some(shown) = self.shown() else { return };
        let points = shown.points.clone();
        let domain = shown.density.domain();
        let region = self.canvas.region.or(shown.view.map(|v| (v.min, v.max)));
        let table = self.settings.table.clone();
        self.spectrum.ui(
            ui,
            &SpectrumInput {
                points: &points,
                generation: self.points_generation,
                domain,
                region,
                table: Some(table.as_str()),
                seed: self.settings.seed,
                transition: self.settings.transition.transition(),
            },
        );
        if self.canvas.region.is_some() && ui.button("Whole image").clicked() {
            self.canvas.region = None;
        }
    }

    fn menu_bar(&mut self, ui: &mut egui::Ui) {
        egui::MenuBar::new().ui(ui, |ui| {
            ui.menu_button("File", |ui| {
                if self.dialogs && ui.add(egui::Button::new("Open image…").shortcut_text("Ctrl+O")).clicked()
                {
                    self.open_dialog();
                }
                if ui.button("Default image").clicked() {
                    self.settings.source = ImageSource::Default;
                    self.path_text.clear();
                }
                if ui.add(egui::Button::new("Export…").shortcut_text("Ctrl+E")).clicked() {
                    self.export_open = true;
                }
                ui.separator();
                if ui.add(egui::Button::new("Save preset").shortcut_text("Ctrl+S")).clicked() {
                    self.save_preset();
                }
                if ui.button("Load preset").clicked() {
                    self.load_preset();
                }
                ui.separator();
                if ui.add(egui::Button::new("Quit").shortcut_text("Ctrl+Q")).clicked() {
                    ui.ctx().send_viewport_cmd(egui::ViewportCommand::Close);
                }
            });
            ui.menu_button("View", |ui| {
                if ui.add(egui::Button::new("Fit").shortcut_text("F")).clicked() {
                    self.canvas.fit();
                }
                let o = &mut self.settings.overlays;
                ui.checkbox(&mut o.image, "Image underlay  I");
                ui.checkbox(&mut o.tiles, "Tile borders  T");
                ui.checkbox(&mut o.reference, "Reference points  R");
            });
            ui.separator();
            ui.toggle_value(&mut self.settings.spectrum_open, "Spectrum");
            ui.toggle_value(&mut self.settings.inspector_open, "Tile inspector");
            let bake = if self.bake.is_running() { "Bake table (baking…)" } else { "Bake table" };
            ui.toggle_value(&mut self.bake_open, bake);
        });
    }
}

impl eframe::App for TrihexApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        self.show(ui);
    }

    fn save(&mut self, storage: &mut dyn eframe::Storage) {
        eframe::set_value(storage, STORAGE_KEY, &self.settings);
    }
}

impl TrihexApp {
    /// One frame of the whole window in `ui` (the root of the viewport); the app needs
    /// nothing of eframe's frame.
    pub fn show(&mut self, ui: &mut egui::Ui) {
        let ctx = ui.ctx().clone();
        self.take_replies();
        self.dropped(&ctx);
        self.shortcuts(&ctx);

        egui::Panel::top("menu").show(ui, |ui| self.menu_bar(ui));

        // Status bar with progress and Cancel.
        let progress = self.worker.progress().filter(|p| p.started.elapsed() > PROGRESS_AFTER);
        let mut cancel = false;
        let status_info = status::Info {
            shown: self.shown(),
            full_count: self.stipples.as_ref().map(|s| s.points.len()),
            latency: self.last_latency,
            frame: self.frame_time,
            drawn: self.canvas.drawn,
            hover: self.hover,
            fit: self.stipples.as_ref().and_then(|s| {
                let d = s.density.domain();
                self.settings.export.page_for(d).ok().and_then(|p| PageFit::new(d, &p).ok())
            }),
            density: self.hover.and_then(|p| self.stipples.as_ref().map(|s| s.density.value(p))),
            progress: progress.as_ref(),
            zoom: self.canvas.zoom(),
        };
        egui::Panel::bottom("status").show(ui, |ui| cancel = status::ui(ui, &status_info));
        if cancel {
            self.worker.cancel_all();
        }

        egui::Panel::left("controls").default_size(300.0).resizable(true).show(ui, |ui| {
            // Pinned above the scrolled sections: always in reach.
            ui.add_space(4.0);
            let export = egui::Button::new("Export…").shortcut_text("Ctrl+E");
            if ui.add_sized([ui.available_width(), 28.0], export).clicked() {
                self.export_open = true;
            }
            egui::ScrollArea::vertical().show(ui, |ui| {
                let info = panels::Info {
                    image: self
                        .stipples
                        .as_ref()
                        .map(|s| (s.source.name(), s.density.width(), s.density.height())),
                    histogram: self.stipples.as_ref().map(|s| s.histogram.clone()),
                    summary: self.stipples.as_ref().map(|s| s.sampling.summary),
                    dialogs: self.dialogs,
                    overlay_status: &self.overlay_status,
                    deepest_level: tiling_library().map_or(1, |l| l.subdivision().max_level()),
                    levels: self.shown().map(|s| s.levels),
                };
                let actions = panels::ui(ui, &mut self.settings, &mut self.path_text, &info);
                if actions.open_dialog {
                    self.open_dialog();
                }
                if actions.save_preset {
                    self.save_preset();
                }
                if actions.load_preset {
                    self.load_preset();
                }
            });
        });

        if self.settings.spectrum_open {
            egui::Panel::right("spectrum").default_size(380.0).resizable(true).show(ui, |ui| {
                egui::ScrollArea::vertical().show(ui, |ui| self.spectrum_ui(ui));
            });
        }

        if self.settings.inspector_open {
            let mut open = true;
            egui::Window::new("Tile inspector").open(&mut open).default_size([420.0, 520.0]).show(
                &ctx,
                |ui| {
                    self.inspector.ui(ui);
                },
            );
            self.settings.inspector_open = open;
        }

        if self.bake_open {
            let mut open = true;
            match tiling_library() {
                Ok(library) => {
                    let (bake, table, dialogs) = (&mut self.bake, &mut self.settings.table, self.dialogs);
                    // Over the canvas, not over the side panel's controls; its rows scroll when
                    // the app's window is shorter than they are (720 × 480 at the smallest).
                    egui::Window::new("Bake an offset table")
                        .default_pos([340.0, 60.0])
                        .open(&mut open)
                        .resizable(false)
                        .vscroll(true)
                        .show(&ctx, |ui| bake.ui(ui, library, table, dialogs));
                }
                Err(e) => self.message = Some(Message { text: crate::cli::one_line(&e), error: true }),
            }
            self.bake_open = open;
        }

        if self.export_open {
            let mut open = true;
            let mut go = false;
            egui::Window::new("Export").open(&mut open).resizable(false).collapsible(false).show(
                &ctx,
                |ui| {
                    go = dialog_ui(ui, &mut self.settings.export, self.dialogs);
                },
            );
            self.export_open = open;
            if go {
                self.start_export();
            }
        }

        // Settings changed in the panels above: the worker starts now, while the canvas draws.
        self.request_full();
        self.update_radii();
        egui::CentralPanel::default().frame(egui::Frame::NONE).show(ui, |ui| {
            if let Some(m) = self.message.clone() {
                let (fill, text) = if m.error {
                    (Color32::from_rgb(120, 30, 30), Color32::from_rgb(255, 225, 225))
                } else {
                    (Color32::from_rgb(30, 70, 50), Color32::from_rgb(220, 245, 230))
                };
                egui::Frame::new().fill(fill).inner_margin(6.0).show(ui, |ui| {
                    ui.horizontal(|ui| {
                        ui.colored_label(text, &m.text);
                        if ui.small_button("×").on_hover_text("dismiss").clicked() {
                            self.message = None;
                        }
                    });
                });
            }
            let Some(shown) = self.view_stipples.as_deref().or(self.stipples.as_deref()) else {
                ui.centered_and_justified(|ui| ui.spinner());
                return;
            };
            let [r, g, b] = self.settings.dots.colour;
            let input = CanvasInput {
                domain: shown.density.domain(),
                points: &shown.points,
                radii: &self.radii.domain_units,
                radii_generation: self.radii.generation,
                reference: shown.reference.as_ref().filter(|_| self.settings.overlays.reference),
                colour: Color32::from_rgb(r, g, b),
                filled: self.settings.dots.filled,
                underlay: self.settings.overlays.image.then_some(&shown.underlay),
                max_zoom: self.settings.max_zoom,
            };
            let out = self.canvas.ui(ui, &input);
            self.frame_time = self.canvas.mesh_time;
            self.hover = out.hover;
            self.canvas_rect = Some(out.rect);
            if self.settings.overlays.tiles
                && let (Some(view), Ok(library)) = (self.canvas.view, tiling_library())
            {
                let c = out.rect.center();
                let origin = DVec2::new(f64::from(c.x), f64::from(c.y))
                    + view.px_per_unit * DVec2::new(-view.centre.x, view.centre.y);
                let overlay = OverlayInput {
                    library,
                    seed: self.settings.seed,
                    domain: input.domain,
                    level: self.settings.overlays.tile_level,
                    colour_by: match self.settings.overlays.colour_by {
                        BorderColour::Shape => ColourBy::Shape,
                        BorderColour::Rank => ColourBy::Rank,
                    },
                    visible: view.visible(out.rect),
                    screen_from_domain: ScreenFromDomain { scale: view.px_per_unit, origin },
                };
                self.overlay_status = self.overlay.paint(&out.painter, &overlay).to_string();
            }
        });

        // Files hovering over the window.
        if ctx.input(|i| !i.raw.hovered_files.is_empty()) {
            let painter = ctx
                .layer_painter(egui::LayerId::new(egui::Order::Foreground, egui::Id::unique("trihex-drop")));
            let rect = ctx.content_rect();
            painter.rect_filled(rect, 0.0, Color32::from_black_alpha(160));
            painter.text(
                rect.center(),
                egui::Align2::CENTER_CENTER,
                "Drop an image to stipple it",
                egui::FontId::proportional(24.0),
                Color32::WHITE,
            );
        }

        self.request(&ctx);
        if self.worker.progress().is_some() {
            ctx.request_repaint_after(Duration::from_millis(100));
        }
    }
}

/// What the kittest tests read.
#[cfg(test)]
impl TrihexApp {
    /// Dots on screen.
    pub fn point_count(&self) -> usize {
        self.shown().map_or(0, |s| s.points.len())
    }

    /// The image of the stipples on screen.
    pub fn shown_source(&self) -> Option<ImageSource> {
        self.shown().map(|s| s.source.clone())
    }

    /// The dots on screen, unit-square coordinates.
    pub fn shown_points(&self) -> Vec<trihex::DVec2> {
        self.shown().map_or_else(Vec::new, |s| s.points.to_vec())
    }

    /// Changes whenever the points on screen change.
    pub fn points_generation(&self) -> u64 {
        self.points_generation
    }

    /// The tile overlay's last status line (empty until it was first drawn).
    pub fn overlay_status(&self) -> &str {
        &self.overlay_status
    }

    /// Time spent building the last frame's dot meshes.
    pub fn mesh_time(&self) -> Duration {
        self.canvas.mesh_time
    }

    /// Time of the last redraw of the dots' picture (layers above `canvas::RASTER_FROM` dots).
    pub fn picture_time(&self) -> Duration {
        self.canvas.picture_time
    }

    /// The sampler's time for the full sampling on screen.
    pub fn sample_time(&self) -> Duration {
        self.stipples.as_ref().map_or(Duration::ZERO, |s| s.sample_time)
    }

    /// The domain point at the canvas centre, once the canvas was drawn.
    pub fn view_centre(&self) -> Option<DVec2> {
        self.canvas.view.map(|v| v.centre)
    }

    /// The smallest and largest level of the dots on screen.
    pub fn shown_levels(&self) -> Option<(u8, u8)> {
        self.shown().map(|s| s.levels)
    }

    /// Whether a job is queued or running.
    pub fn is_busy(&self) -> bool {
        self.sample_job.is_some() || self.export_job.is_some()
    }
}

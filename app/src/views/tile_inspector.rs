//! The tile inspector: the supplement's parameter study. Pick λ ∈ {7, 19, 37, 61}, the polyhex
//! size m (1–4; λ = 61 has m ≤ 3) and regular or shuffled borders; see the tile shapes at a
//! level and the centroid spectrum with its 2D peaks ≥ 0.1·DC marked.
//!
//! # Centroid spectrum
//! [`REALIZATIONS`] roots (seeds S, S + 1, …) sampled at their tile centroids by the uniform
//! full-level plan for about [`CENTROID_COUNT`] points (`UniformPlan::new`, what
//! `trihex sample --lut none` uses: every tile of the level with about that many tiles in a
//! centred zoom), then the Bartlett-averaged radial power (|k| ≤ 5√N) and the Hann-tapered
//! amplitude map over [`PEAK_K_LO`] < |k| ≤ 3√N with every local maximum ≥ [`PEAK_MARK`]
//! listed (METRICS.md §1). The regular tiling (no border shuffling) shows such peaks; the
//! shuffled one should not. Computed in a background thread when the system or seed changes.

use std::time::{Duration, Instant};

use egui::Color32;
use egui_plot::{Legend, Line, Plot, PlotPoints, VLine};
use trihex::DVec2;
use trihex::points::Domain;
use trihex::spectrum::{AmplitudeMap, Method, PEAK_K_LO, PeakAmplitude, periodogram, radial_spectrum};
use trihex::tiling::traverse::tiles_per_unit_square;
use trihex::tiling::{
    LibraryKey, MAX_POLYHEX_CELLS, Root, RuleLibrary, UniformPlan, library, sample_centroids_with,
};

use super::job::{Cancel, Job};
use super::tile_overlay::{ColourBy, OverlayInput, ScreenFromDomain, TileOverlay};

/// The subdivision factors of the parameter study.
pub const LAMBDAS: [u32; 4] = [7, 19, 37, 61];

/// Points per realization requested from the uniform plan (about this many tiles).
pub const CENTROID_COUNT: usize = 4096;

/// Roots averaged (Bartlett) in the centroid spectrum.
pub const REALIZATIONS: u64 = 4;

/// Peak amplitude marked (DC = 1): the supplement circles peaks of 0.1 and greater.
pub const PEAK_MARK: f64 = 0.1;

/// Outer radius of the peak search, in f/√N (METRICS.md §1).
pub const PEAK_K_HI_OVER_SQRT_N: f64 = 3.0;

/// Largest frequency of the radial curve, in f/√N.
pub const FMAX: f64 = 5.0;

/// Tiles of the unit square the shape view aims at for its default level.
const SHAPE_VIEW_TILES: f64 = 150.0;

/// Most tiles of the unit square the shape view's level slider allows.
const SHAPE_VIEW_MAX_TILES: f64 = 20_000.0;

/// The largest polyhex size of a λ (λ = 61 has no m = 4 library).
pub fn max_polyhex(lambda: u32) -> u32 {
    if lambda == 61 { 3 } else { MAX_POLYHEX_CELLS }
}

/// The centroid spectrum of one system and seed.
#[derive(Debug)]
pub struct CentroidSpectrum {
    /// The system.
    pub key: LibraryKey,
    /// The first root seed.
    pub seed: u64,
    /// Its library.
    pub library: &'static RuleLibrary,
    /// The plan's level.
    pub level: u32,
    /// Mean points per realization.
    pub n: f64,
    /// Annulus centres (f/√N) and radial power (white noise = 1).
    pub radial: Vec<[f64; 2]>,
    /// Local maxima of the amplitude ≥ [`PEAK_MARK`], largest first.
    pub peaks: Vec<PeakAmplitude>,
    /// The largest amplitude over the search shell.
    pub max: PeakAmplitude,
    /// Wall time.
    pub elapsed: Duration,
}

/// The centroid spectrum of the module docs; `None` if cancelled.
pub fn centroid_spectrum(
    key: LibraryKey,
    seed: u64,
    cancel: &Cancel,
) -> Option<Result<CentroidSpectrum, String>> {
    let start = Instant::now();
    let lib = match library(key) {
        Ok(l) => l,
        Err(e) => return Some(Err(format!("no tile library for {key}: {e}"))),
    };
    let plan = match UniformPlan::new(lib, CENTROID_COUNT) {
        Ok(p) => p,
        Err(e) => return Some(Err(format!("{key}: {e}"))),
    };
    let mut sets = Vec::new();
    for i in 0..REALIZATIONS {
        if cancel.is_cancelled() {
            return None;
        }
        match sample_centroids_with(lib, Root::from_seed(lib, seed.wrapping_add(i)), &plan) {
            Ok(p) if p.len() >= 2 => sets.push(p),
            Ok(p) => return Some(Err(format!("{key}: only {} centroids sampled", p.len()))),
            Err(e) => return Some(Err(format!("{key}: {e}"))),
        }
    }
    let views: Vec<&[DVec2]> = sets.iter().map(Vec::as_slice).collect();
    let n = views.iter().map(|s| s.len()).sum::<usize>() as f64 / views.len() as f64;
    let radial = radial_spectrum(&periodogram(&views, (FMAX * n.sqrt()).ceil() as usize, Method::Auto));
    if cancel.is_cancelled() {
        return None;
    }
    let hi = PEAK_K_HI_OVER_SQRT_N * n.sqrt();
    let map = AmplitudeMap::new(&views, hi, Method::Auto);
    let peaks = map.peaks_above(PEAK_MARK, PEAK_K_LO, hi);
    let max = map.max_in(PEAK_K_LO, hi);
    Some(Ok(CentroidSpectrum {
        key,
        seed,
        library: lib,
        level: plan.level,
        n,
        radial: radial.f_over_sqrt_n.iter().zip(&radial.power).map(|(&f, &p)| [f, p]).collect(),
        peaks,
        max,
        elapsed: start.elapsed(),
    }))
}

/// The inspector (module docs): its choices and runtime state.
pub struct TileInspector {
    /// λ, one of [`LAMBDAS`].
    pub lambda: u32,
    /// Polyhex size m, 1..=[`max_polyhex`]`(λ)`.
    pub polyhex: u32,
    /// Regular borders (the control) instead of shuffled ones.
    pub regular: bool,
    /// The first root seed.
    pub seed: u64,
    /// The level of the shape view (None: chosen for about [`SHAPE_VIEW_TILES`] tiles).
    shape_level: Option<u32>,
    colour_by: ColourBy,
    job: Job<(LibraryKey, u64), Result<CentroidSpectrum, String>>,
    shown: Option<CentroidSpectrum>,
    error: Option<String>,
    overlay: TileOverlay,
}

impl Default for TileInspector {
    fn default() -> Self {
        Self::new()
    }
}

impl TileInspector {
    /// The default system (λ = 37, m = 3, shuffled), seed 1.
    pub fn new() -> Self {
        let key = LibraryKey::default();
        TileInspector {
            lambda: key.lambda,
            polyhex: key.polyhex,
            regular: key.regular,
            seed: 1,
            shape_level: None,
            colour_by: ColourBy::Shape,
            job: Job::new(),
            shown: None,
            error: None,
            overlay: TileOverlay::new(),
        }
    }

    /// The system chosen.
    pub fn key(&self) -> LibraryKey {
        LibraryKey { lambda: self.lambda, polyhex: self.polyhex, regular: self.regular }
    }

    /// The centroid spectrum shown, if any.
    #[cfg(test)]
    pub fn spectrum(&self) -> Option<&CentroidSpectrum> {
        self.shown.as_ref()
    }

    /// Shows the inspector; starts the centroid spectrum when the system or seed changed.
    pub fn ui(&mut self, ui: &mut egui::Ui) {
        self.controls_ui(ui);
        let key = (self.key(), self.seed);
        if !self.job.has_key(&key) {
            let (k, seed) = key;
            if let Err(e) = self.job.ensure(ui.ctx(), key, move |cancel| centroid_spectrum(k, seed, cancel)) {
                self.error = Some(e);
            }
        }
        let shown = &mut self.shown;
        let running = self.job.poll_into(&mut self.error, |s| *shown = Some(s));
        if let Some(t) = running {
            ui.horizontal(|ui| {
                ui.spinner();
                ui.label(format!(
                    "computing the centroid spectrum of {}… {:.1} s",
                    self.key(),
                    t.as_secs_f64()
                ));
            });
        }
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        let Some(shown) = &self.shown else { return };
        ui.label(format!(
            "{}, seeds {}–{}: {} realizations of N ≈ {:.0} centroids at level {} ({:.2} s)",
            shown.key,
            shown.seed,
            shown.seed.wrapping_add(REALIZATIONS - 1),
            REALIZATIONS,
            shown.n,
            shown.level,
            shown.elapsed.as_secs_f64()
        ));
        ui.horizontal_top(|ui| {
            shape_view(ui, shown, &mut self.overlay, &mut self.shape_level, self.colour_by);
            ui.vertical(|ui| spectrum_view(ui, shown));
        });
    }

    /// λ, m, regular, seed and colouring.
    fn controls_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label("λ:");
            for l in LAMBDAS {
                if ui.selectable_label(self.lambda == l, format!("{l}")).clicked() && self.lambda != l {
                    self.lambda = l;
                    self.shape_level = None;
                }
            }
            ui.separator();
            ui.label("polyhex size m:");
            self.polyhex = self.polyhex.clamp(1, max_polyhex(self.lambda));
            for m in 1..=MAX_POLYHEX_CELLS {
                let enabled = m <= max_polyhex(self.lambda);
                let button =
                    ui.add_enabled(enabled, egui::Button::selectable(self.polyhex == m, format!("{m}")));
                if button.clicked() && self.polyhex != m {
                    self.polyhex = m;
                    self.shape_level = None;
                }
            }
        });
        ui.horizontal(|ui| {
            ui.checkbox(&mut self.regular, "regular borders (the control: no shuffling)");
            ui.separator();
            ui.label("root seed:");
            ui.add(egui::DragValue::new(&mut self.seed));
            ui.separator();
            ui.radio_value(&mut self.colour_by, ColourBy::Shape, "colour by shape");
            ui.radio_value(&mut self.colour_by, ColourBy::Rank, "by rank");
        });
    }
}

/// The tiles of the unit square at the chosen level, drawn by a [`TileOverlay`].
fn shape_view(
    ui: &mut egui::Ui,
    shown: &CentroidSpectrum,
    overlay: &mut TileOverlay,
    shape_level: &mut Option<u32>,
    colour_by: ColourBy,
) {
    let (lambda, m) = (shown.key.lambda, shown.key.polyhex as usize);
    let tiles = |k: u32| tiles_per_unit_square(lambda, m, k);
    let max_level = (0..=shown.library.subdivision().max_level())
        .take_while(|&k| tiles(k) <= SHAPE_VIEW_MAX_TILES)
        .last()
        .unwrap_or(0);
    let default = (0..=max_level).min_by(|&a, &b| {
        (tiles(a).ln() - SHAPE_VIEW_TILES.ln())
            .abs()
            .total_cmp(&(tiles(b).ln() - SHAPE_VIEW_TILES.ln()).abs())
    });
    let mut level = shape_level.or(default).unwrap_or(0).min(max_level);
    ui.vertical(|ui| {
        if ui.add(egui::Slider::new(&mut level, 0..=max_level).text("shape level")).changed() {
            *shape_level = Some(level);
        }
        let side = 260.0;
        let (response, painter) = ui.allocate_painter(egui::vec2(side, side), egui::Sense::hover());
        let rect = response.rect;
        painter.rect_filled(rect, 0.0, Color32::WHITE);
        let map = ScreenFromDomain::fit(DVec2::ZERO, DVec2::ONE, rect);
        let input = OverlayInput {
            library: shown.library,
            seed: shown.seed,
            domain: Domain::UNIT,
            level,
            colour_by,
            visible: (DVec2::ZERO, DVec2::ONE),
            screen_from_domain: map,
        };
        let status = overlay.paint(&painter.with_clip_rect(rect), &input).to_owned();
        ui.weak(format!("unit square, seed {}: {status}", shown.seed));
    });
}

/// Radial power with the marked peaks, and their list.
fn spectrum_view(ui: &mut egui::Ui, shown: &CentroidSpectrum) {
    let peaks = &shown.peaks;
    ui.label(format!("marked peaks: {} (2D amplitude ≥ {PEAK_MARK}·DC over 3 < |k| ≤ 3√N)", peaks.len()));
    ui.label(format!(
        "largest 2D peak = {:.3} at {:.3}√N, k = ({}, {})",
        shown.max.amplitude, shown.max.at_f_over_sqrt_n, shown.max.k.x, shown.max.k.y
    ));
    Plot::new("inspector-radial")
        .height(180.0)
        .width(ui.available_width().clamp(200.0, 420.0))
        .legend(Legend::default())
        .x_axis_label("f/√N")
        .y_axis_label("radial power")
        .show(ui, |plot| {
            let points: PlotPoints<'_> = shown.radial.iter().copied().filter(|p| p[1].is_finite()).collect();
            plot.line(Line::new("centroids", points).color(Color32::from_rgb(120, 170, 255)));
            for p in peaks {
                plot.vline(
                    VLine::new("peaks ≥ 0.1·DC", p.at_f_over_sqrt_n).color(Color32::from_rgb(230, 60, 60)),
                );
            }
        });
    egui::ScrollArea::vertical().max_height(120.0).id_salt("inspector-peaks").show(ui, |ui| {
        for p in peaks {
            ui.label(format!(
                "peak {:.3} at {:.3}√N, k = ({}, {})",
                p.amplitude, p.at_f_over_sqrt_n, p.k.x, p.k.y
            ));
        }
    });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::views::testing::wait_for_label;
    use egui_kittest::Harness;

    /// The count of "marked peaks: N (…)".
    fn marked(label: &str) -> Option<usize> {
        label.strip_prefix("marked peaks: ")?.split_whitespace().next()?.parse().ok()
    }

    #[test]
    fn regular_tiling_shows_marked_peaks_and_the_shuffled_one_none() {
        // The acceptance test of the centroid spectrum (core centroid_tests: at 16384 points
        // the regular λ = 37, m = 3 tiling peaks at 0.107, the shuffled one stays at 0.063).
        let mut found = Vec::new();
        for regular in [true, false] {
            let mut inspector = TileInspector::new();
            inspector.regular = regular;
            let mut harness = Harness::new_ui(|ui| inspector.ui(ui));
            let label = wait_for_label(&mut harness, "marked peaks: ").expect("the peak label appears");
            let count = marked(&label).expect("a count");
            drop(harness);
            let s = inspector.spectrum().expect("a result");
            eprintln!(
                "{}: N = {:.0}, level {}, {count} marked, max {:.4} at {:.3}√N ({:.2?})",
                s.key, s.n, s.level, s.max.amplitude, s.max.at_f_over_sqrt_n, s.elapsed
            );
            assert_eq!(s.key, LibraryKey { lambda: 37, polyhex: 3, regular });
            assert!((0.9..1.15).contains(&(s.n / CENTROID_COUNT as f64)), "N = {}", s.n);
            found.push(count);
        }
        assert!(found[0] >= 1, "the regular control shows no marked peak");
        assert_eq!(found[1], 0, "the shuffled tiling shows marked peaks");
    }

    #[test]
    fn lambda_61_offers_no_m_4() {
        assert_eq!(max_polyhex(61), 3);
        assert_eq!(max_polyhex(7), 4);
        let mut inspector = TileInspector::new();
        inspector.lambda = 61;
        inspector.polyhex = 4;
        let mut harness = Harness::new_ui(|ui| inspector.ui(ui));
        harness.step();
        drop(harness);
        assert_eq!(inspector.polyhex, 3);
    }
}

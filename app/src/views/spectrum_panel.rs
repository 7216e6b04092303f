//! The spectrum panel: radial power, anisotropy, the 2D periodogram and the METRICS.md §1
//! scalars of the points in a square window, with the table's target curve and reference
//! curves (CSV) to overlay.
//!
//! # What is analysed
//! The largest square centred in the region (`SpectrumInput::region`, min and max corner in
//! domain units, clipped to the domain), or, without a region, the largest square centred in
//! the whole domain (the whole unit square for uniform sampling). Its points are rescaled to
//! the unit square, as `trihex spectrum --window X0 Y0 W` does, and analysed by the same core
//! function ([`spectrum::analyze`], method auto: exact DFT when affordable, NUFFT otherwise).
//! For more than [`FULL_RANGE_MAX_N`] points the frequency range is narrowed so that no
//! transform exceeds [`MAX_TRANSFORM_K`] (the NUFFT grid's memory grows as K²); the panel says
//! so.
//!
//! # Uniform patch
//! With *uniform patch* on, the panel analyses instead a uniform sampling of the unit square
//! through the same table and seed, with as many points as the window holds: the spectrum the
//! table gives at the window's density, without the image's own structure (which, on a
//! photograph, puts far more power near DC than the samples do).
//!
//! # When it computes
//! Only while [`SpectrumPanel::ui`] is called; in a background thread; again only when
//! (generation, domain, region, table, seed, uniform patch) change. The previous result stays visible, with a
//! spinner, while the next one is computed.
//!
//! # Quality sweep
//! A collapsible section below: the table and `none` at log-spaced counts of the uniform
//! square, as `trihex quality` measures them, run on demand in the background
//! ([`super::quality_sweep`]).

use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use egui::{Color32, TextureHandle, TextureOptions};
use egui_plot::{Legend, Line, LineStyle, Plot, PlotPoints};
use trihex::DVec2;
use trihex::points::Domain;
use trihex::spectrum::{self, RadialCurve, SpectrumOptions, SpectrumSummary};

use trihex::density::Procedural;
use trihex::sampling::{Request, Sampler};
use trihex::tiling::{LibraryKey, library};

use super::job::{Cancel, Job};
use super::quality_sweep::{QualitySweep, SweepInputs};
use super::spectrum_image::periodogram_image;
use super::target_curve::table_target;
use crate::cli::lut_args;

/// Largest integer-frequency radius of any transform (periodogram K, or twice the peak
/// search's k_hi for its half-step grid). The NUFFT keeps G·(K+1) complex values, G ≈ 4K:
/// ≈ 270 MB at 2048.
pub const MAX_TRANSFORM_K: f64 = 2048.0;

/// Up to this many points the default ranges apply (fmax 5, peak search to 3√N):
/// 2·3·√N ≤ [`MAX_TRANSFORM_K`].
pub const FULL_RANGE_MAX_N: f64 = (MAX_TRANSFORM_K / 6.0) * (MAX_TRANSFORM_K / 6.0);

/// What the panel analyses (module docs).
#[derive(Clone, Copy, Debug)]
pub struct SpectrumInput<'a> {
    /// The points, domain units (x right, y up).
    pub points: &'a Arc<Vec<DVec2>>,
    /// Changes whenever the points change (the panel recomputes then).
    pub generation: u64,
    /// The domain the points live in.
    pub domain: Domain,
    /// The region to analyse: min and max corner in domain units (any order); None = the
    /// whole domain. The largest centred square of it (clipped to the domain) is analysed.
    pub region: Option<(DVec2, DVec2)>,
    /// The offset table in use (`blue`, `step`, `none` or a `.thl` path), whose target curve
    /// is overlaid.
    pub table: Option<&'a str>,
    /// The root seed of the sampling (for the uniform patch).
    pub seed: u64,
    /// The app's Transition choice (None: the table's own), for the quality sweep.
    pub transition: Option<trihex::sampling::Transition>,
}

/// The inputs a result depends on (f64 as bits, for exact comparison).
#[derive(Clone, Debug, PartialEq, Eq)]
struct Key {
    generation: u64,
    domain: [u64; 2],
    region: Option<[u64; 4]>,
    table: Option<String>,
    /// The seed, when the uniform patch is analysed.
    patch: Option<u64>,
}

impl Key {
    fn of(input: &SpectrumInput<'_>, uniform: bool) -> Key {
        Key {
            patch: uniform.then_some(input.seed),
            generation: input.generation,
            domain: [input.domain.width.to_bits(), input.domain.height.to_bits()],
            region: input.region.map(|(a, b)| [a.x.to_bits(), a.y.to_bits(), b.x.to_bits(), b.y.to_bits()]),
            table: input.table.map(str::to_owned),
        }
    }
}

/// The square that is analysed, domain units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    /// Lower-left corner.
    pub origin: DVec2,
    /// Side (> 0).
    pub side: f64,
}

impl Window {
    /// The largest square centred in `region` ∩ domain (module docs), or a message.
    pub fn for_region(domain: Domain, region: Option<(DVec2, DVec2)>) -> Result<Window, String> {
        let (dmin, dmax) = (DVec2::ZERO, DVec2::new(domain.width, domain.height));
        let (a, b) = region.unwrap_or((dmin, dmax));
        if !(a.is_finite() && b.is_finite() && dmax.is_finite()) {
            return Err("the region is not a finite rectangle".into());
        }
        let (lo, hi) = (a.min(b).max(dmin), a.max(b).min(dmax));
        let size = hi - lo;
        let side = size.x.min(size.y);
        if side <= 0.0 {
            return Err("the region does not overlap the domain".into());
        }
        Ok(Window { origin: (lo + hi) / 2.0 - DVec2::splat(side / 2.0), side })
    }

    /// The points inside the window, rescaled to the unit square [0, 1)² (order kept).
    pub fn cut(&self, points: &[DVec2]) -> Vec<DVec2> {
        points.iter().map(|&p| (p - self.origin) / self.side).filter(|&q| Domain::UNIT.contains(q)).collect()
    }
}

/// One finished analysis.
#[derive(Debug)]
pub struct Analysis {
    /// The square analysed.
    pub window: Window,
    /// The uniform patch (module docs) was analysed, with as many points as the square holds.
    pub patch: bool,
    /// The METRICS.md §1 scalars.
    pub summary: SpectrumSummary,
    /// Radial power and anisotropy of the set (annulus centres in f/√N).
    pub curve: RadialCurve,
    /// The options used (fmax and the peak range narrowed for large sets).
    pub options: SpectrumOptions,
    /// The 2D periodogram image and the integer frequencies per pixel.
    pub image: (egui::ColorImage, usize),
    /// Largest |k| of the periodogram (integer-frequency units).
    pub kmax: usize,
    /// The table's target curve, or why there is none.
    pub target: Result<Option<RadialCurve>, String>,
    /// Wall time of the analysis.
    pub elapsed: Duration,
}

/// The options for N points: the defaults, with fmax and the peak range narrowed above
/// [`FULL_RANGE_MAX_N`] (module docs).
pub fn options_for(n: usize) -> SpectrumOptions {
    let defaults = SpectrumOptions::default();
    let sqrt_n = (n as f64).sqrt().max(1.0);
    // 1 above FULL_RANGE_MAX_N = (MAX_TRANSFORM_K / 6)², where the default fmax (5) and peak
    // range (3) would need |k| > MAX_TRANSFORM_K.
    let limit = MAX_TRANSFORM_K / sqrt_n;
    debug_assert!(n as f64 <= FULL_RANGE_MAX_N || limit <= 6.0);
    SpectrumOptions {
        fmax: defaults.fmax.min(limit),
        peak_k_hi_over_sqrt_n: defaults.peak_k_hi_over_sqrt_n.min(limit / 2.0),
        ..defaults
    }
}

/// The analysis of the module docs; `None` if cancelled between its stages.
pub fn analyse(
    points: &[DVec2],
    domain: Domain,
    region: Option<(DVec2, DVec2)>,
    table: Option<&str>,
    patch: Option<u64>,
    cancel: &Cancel,
) -> Option<Result<Analysis, String>> {
    let start = std::time::Instant::now();
    let window = match Window::for_region(domain, region) {
        Ok(w) => w,
        Err(e) => return Some(Err(e)),
    };
    let mut cut = window.cut(points);
    if cut.len() < 2 {
        return Some(Err(format!("a spectrum needs at least 2 points in the window, found {}", cut.len())));
    }
    if let Some(seed) = patch {
        cut = match uniform_patch(cut.len(), table.unwrap_or(lut_args::NONE), seed) {
            Ok(p) => p,
            Err(e) => return Some(Err(e)),
        };
        if cancel.is_cancelled() {
            return None;
        }
    }
    let target = table.map_or(Ok(None), table_target);
    if cancel.is_cancelled() {
        return None;
    }
    let options = options_for(cut.len());
    let report = spectrum::analyze(&[&cut], &options);
    if cancel.is_cancelled() {
        return None;
    }
    let image = periodogram_image(&report.periodogram);
    let curve = RadialCurve {
        label: if patch.is_some() { "uniform patch".into() } else { "this set".into() },
        f_over_sqrt_n: report.radial.f_over_sqrt_n,
        power: report.radial.power,
        anisotropy_db: report.radial.anisotropy_db,
    };
    Some(Ok(Analysis {
        window,
        patch: patch.is_some(),
        summary: report.summary,
        curve,
        options,
        image,
        kmax: report.periodogram.kmax,
        target,
        elapsed: start.elapsed(),
    }))
}

/// About `n` points of a uniform sampling of the unit square through the table `table` (a
/// `--lut` value) on the default tiling, root seed `seed`.
fn uniform_patch(n: usize, table: &str, seed: u64) -> Result<Vec<DVec2>, String> {
    let lib = library(LibraryKey::default()).map_err(|e| format!("default tiling: {e}"))?;
    let offsets = lut_args::resolve(table, lib).map_err(|e| crate::cli::one_line(&e))?;
    let sampler = Sampler::new(lib).map_err(|e| format!("sampler: {e}"))?;
    let request = Request { seed, ..Request::count(n) };
    let out = sampler
        .sample(&Procedural::Constant(1.0), &*offsets, &request)
        .map_err(|e| format!("uniform patch: {e}"))?;
    Ok(out.samples.iter().map(|s| s.position).collect())
}

/// A shown result: the analysis and its uploaded texture.
struct Shown {
    analysis: Analysis,
    texture: TextureHandle,
}

/// The spectrum panel (module docs). Runtime state only; nothing is persisted.
pub struct SpectrumPanel {
    job: Job<Key, Result<Analysis, String>>,
    shown: Option<Shown>,
    /// The last error (analysis or reference file), shown until the next success.
    error: Option<String>,
    /// Reference curves loaded by the user, overlaid in both plots.
    references: Vec<RadialCurve>,
    /// The reference path being typed.
    reference_path: String,
    /// Whether the target curve of the table is drawn.
    show_target: bool,
    /// Whether the uniform patch (module docs) is analysed instead of the points.
    uniform: bool,
    /// The quality sweep of the table (module docs).
    sweep: QualitySweep,
}

impl Default for SpectrumPanel {
    fn default() -> Self {
        Self::new()
    }
}

/// Colours of overlaid curves, in order (the set itself is drawn in white-ish blue).
const OVERLAY_COLOURS: [Color32; 6] = [
    Color32::from_rgb(230, 120, 40),
    Color32::from_rgb(80, 190, 90),
    Color32::from_rgb(200, 80, 200),
    Color32::from_rgb(220, 200, 60),
    Color32::from_rgb(60, 200, 200),
    Color32::from_rgb(240, 90, 90),
];

impl SpectrumPanel {
    /// An empty panel; the first [`SpectrumPanel::ui`] call starts the analysis.
    pub fn new() -> Self {
        SpectrumPanel {
            job: Job::new(),
            shown: None,
            error: None,
            references: Vec::new(),
            reference_path: String::new(),
            show_target: true,
            uniform: false,
            sweep: QualitySweep::new(),
        }
    }

    /// The scalars of the result shown, if any.
    #[cfg(test)]
    pub fn summary(&self) -> Option<&SpectrumSummary> {
        self.shown.as_ref().map(|s| &s.analysis.summary)
    }

    /// Shows the panel, starting an analysis when the input's key changed.
    pub fn ui(&mut self, ui: &mut egui::Ui, input: &SpectrumInput<'_>) {
        ui.checkbox(&mut self.uniform, "uniform patch at this density")
            .on_hover_text("a uniform sampling through the same table and seed, as many points as the region holds: the table's own spectrum, without the image's");
        let key = Key::of(input, self.uniform);
        if !self.job.has_key(&key) {
            let points = Arc::clone(input.points);
            let (domain, region, table) = (input.domain, input.region, input.table.map(str::to_owned));
            let patch = key.patch;
            if let Err(e) = self.job.ensure(ui.ctx(), key, move |cancel| {
                analyse(&points, domain, region, table.as_deref(), patch, cancel)
            }) {
                self.error = Some(e);
            }
        }
        let ctx = ui.ctx().clone();
        let shown = &mut self.shown;
        let running = self.job.poll_into(&mut self.error, |analysis| {
            let texture = ctx.load_texture("spectrum-2d", analysis.image.0.clone(), TextureOptions::NEAREST);
            *shown = Some(Shown { analysis, texture });
        });
        ui.horizontal_wrapped(|ui| {
            if let Some(t) = running {
                ui.spinner();
                ui.label(format!("computing the spectrum… {:.1} s", t.as_secs_f64()));
                if ui.button("Cancel").clicked() {
                    self.job.cancel();
                }
            } else if let Some(s) = &self.shown {
                let a = &s.analysis;
                ui.label(format!(
                    "{} {} the square [{:.4}, {:.4}) × [{:.4}, {:.4}) (domain units), {:.2} s",
                    a.summary.n,
                    if a.patch { "uniform points at the density of" } else { "points in" },
                    a.window.origin.x,
                    a.window.origin.x + a.window.side,
                    a.window.origin.y,
                    a.window.origin.y + a.window.side,
                    a.elapsed.as_secs_f64()
                ));
            } else {
                ui.label("no spectrum yet");
            }
        });
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        if let Some(shown) = &self.shown {
            result_ui(ui, shown, &mut self.show_target, &self.references);
        }
        self.references_ui(ui);
        let current = SweepInputs {
            table: input.table.unwrap_or(lut_args::NONE).to_owned(),
            transition: input.transition,
            seed: input.seed,
        };
        egui::CollapsingHeader::new("Quality sweep").show(ui, |ui| self.sweep.ui(ui, &current));
    }

    /// The reference-curve loader and list.
    fn references_ui(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            let label = ui.label("reference curve (CSV):");
            let edit = ui.text_edit_singleline(&mut self.reference_path).labelled_by(label.id);
            let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
            if (ui.button("Add").clicked() || enter) && !self.reference_path.trim().is_empty() {
                match spectrum::read_curve_csv(Path::new(self.reference_path.trim())) {
                    Ok(curve) => {
                        self.references.push(curve);
                        self.reference_path.clear();
                        self.error = None;
                    }
                    Err(e) => self.error = Some(e.to_string()),
                }
            }
        });
        let mut remove = None;
        for (i, c) in self.references.iter().enumerate() {
            ui.horizontal(|ui| {
                ui.label(format!("reference: {}", c.label));
                if ui.small_button("remove").on_hover_text("remove this reference").clicked() {
                    remove = Some(i);
                }
            });
        }
        if let Some(i) = remove {
            self.references.remove(i);
        }
    }
}

/// Scalars, plots and the 2D image of a result; `show_target` is the target checkbox.
fn result_ui(ui: &mut egui::Ui, shown: &Shown, show_target: &mut bool, references: &[RadialCurve]) {
    let a = &shown.analysis;
    let s = &a.summary;
    if a.options.fmax < SpectrumOptions::default().fmax {
        ui.label(format!(
            "large set: frequencies up to {:.2}√N, peak search up to {:.2}√N (transforms capped at |k| ≤ {MAX_TRANSFORM_K})",
            a.options.fmax, a.options.peak_k_hi_over_sqrt_n
        ));
    }
    egui::Grid::new("spectrum-scalars").num_columns(1).striped(true).show(ui, |ui| {
        let rows = [
            (
                format!("P_low = {:.4}", s.p_low),
                "mean radial power below 0.5√N (white noise = 1)".to_string(),
            ),
            (
                format!("peak = {:.3} at {:.3}√N", s.peak, s.peak_at),
                "highest annulus of the radial power".into(),
            ),
            (
                format!("ν_eff = {:.3}√N", s.nu_eff),
                "effective Nyquist frequency, from the periodogram".into(),
            ),
            (format!("Ω = {:.3}", s.omega), "oscillation of the radial power past its onset".into()),
            (
                format!("anisotropy mean = {:.2} dB, max = {:.2} dB", s.aniso_mean_db, s.aniso_max_db),
                "over 0.5–2.5√N; ≈ 0 dB for one isotropic set".into(),
            ),
            (
                format!("largest 2D peak = {:.3} at {:.3}√N", s.max_peak_amplitude, s.max_peak_at),
                "Hann-tapered amplitude, DC = 1; the supplement circles ≥ 0.1".into(),
            ),
            (
                format!("δ_min = {:.3}, δ_avg = {:.3}", s.delta_min, s.delta_avg),
                "spacing relative to d_max".into(),
            ),
        ];
        for (value, meaning) in rows {
            ui.label(value).on_hover_text(meaning);
            ui.end_row();
        }
    });
    let target = match &a.target {
        Ok(t) => t.as_ref(),
        Err(e) => {
            ui.colored_label(ui.visuals().warn_fg_color, e);
            None
        }
    };
    if target.is_some() {
        ui.checkbox(show_target, "show the table's target curve");
    }
    let overlays: Vec<&RadialCurve> =
        target.filter(|_| *show_target).into_iter().chain(references.iter()).collect();
    let link = ui.scope_id().with("spectrum-x");
    // The power axis shows the curves past the low frequencies: a stipple of a photograph has
    // its image's own power (far above the samples') near DC. A new height is a new plot, so
    // its bounds follow the data.
    let top = radial_top(&a.curve, &overlays);
    Plot::new(("spectrum-radial", top.to_bits()))
        .height(180.0)
        .default_y_bounds(0.0, top)
        .legend(Legend::default())
        .x_axis_label("f/√N")
        .y_axis_label("radial power")
        // The wheel scrolls the panel (drag pans, Ctrl + wheel zooms).
        .allow_scroll(false)
        .link_axis(link, [true, false])
        .show(ui, |plot| {
            plot.line(curve_line(&a.curve, |c| &c.power, Color32::from_rgb(120, 170, 255), false));
            for (i, c) in overlays.iter().enumerate() {
                plot.line(curve_line(c, |c| &c.power, OVERLAY_COLOURS[i % OVERLAY_COLOURS.len()], true));
            }
        });
    Plot::new("spectrum-anisotropy")
        .height(120.0)
        .legend(Legend::default())
        .x_axis_label("f/√N")
        .y_axis_label("anisotropy (dB)")
        // The wheel scrolls the panel (drag pans, Ctrl + wheel zooms).
        .allow_scroll(false)
        .link_axis(link, [true, false])
        .show(ui, |plot| {
            plot.line(curve_line(&a.curve, |c| &c.anisotropy_db, Color32::from_rgb(120, 170, 255), false));
            for (i, c) in overlays.iter().enumerate() {
                if c.anisotropy_db.iter().any(|v| v.is_finite()) {
                    let colour = OVERLAY_COLOURS[i % OVERLAY_COLOURS.len()];
                    plot.line(curve_line(c, |c| &c.anisotropy_db, colour, true));
                }
            }
        });
    ui.label(format!(
        "2D periodogram, |k| ≤ {} ({:.2}√N), log scale 0.001…30 (white noise = 1){}",
        a.kmax,
        a.kmax as f64 / s.n.sqrt(),
        if a.image.1 > 1 {
            format!(", max over {0}×{0} frequencies per pixel", a.image.1)
        } else {
            String::new()
        }
    ));
    let side = ui.available_width().clamp(64.0, 320.0);
    ui.add(egui::Image::new(&shown.texture).fit_to_exact_size(egui::vec2(side, side)));
}

/// Power-axis top of the radial plot: 1.15 × the highest power at f/√N ≥ [`TOP_FROM`] over
/// `curve` and `overlays` (at least 1.5, white noise's 1 in view).
fn radial_top(curve: &RadialCurve, overlays: &[&RadialCurve]) -> f64 {
    let high = std::iter::once(curve).chain(overlays.iter().copied()).flat_map(|c| {
        c.f_over_sqrt_n
            .iter()
            .zip(&c.power)
            .filter(|(f, p)| **f >= TOP_FROM && p.is_finite())
            .map(|(_, p)| *p)
    });
    (1.15 * high.fold(0.0, f64::max)).max(1.5)
}

/// Lowest frequency (f/√N) the radial plot's power axis is scaled for.
const TOP_FROM: f64 = 0.5;

/// One curve column as a plot line (non-finite values skipped); `dashed` for overlays.
fn curve_line<'a>(
    curve: &RadialCurve,
    column: impl Fn(&RadialCurve) -> &Vec<f64>,
    colour: Color32,
    dashed: bool,
) -> Line<'a> {
    let points: PlotPoints<'a> = curve
        .f_over_sqrt_n
        .iter()
        .zip(column(curve))
        .filter(|(f, v)| f.is_finite() && v.is_finite())
        .map(|(&f, &v)| [f, v])
        .collect();
    let line = Line::new(curve.label.clone(), points).color(colour);
    if dashed { line.style(LineStyle::dashed_dense()) } else { line }
}

#[cfg(test)]
mod tests {
    use super::*;
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;

    use crate::views::testing::wait_for_label;

    /// The number after the first `= ` of a label.
    fn value_of(label: &str) -> f64 {
        let rest = label.split("= ").nth(1).unwrap_or("");
        rest.split_whitespace().next().and_then(|t| t.parse().ok()).unwrap_or(f64::NAN)
    }

    #[test]
    fn window_is_the_largest_centred_square_of_the_region() {
        let domain = Domain { width: 1.0, height: 0.5 };
        let w = Window::for_region(domain, None).expect("domain");
        assert_eq!(w, Window { origin: DVec2::new(0.25, 0.0), side: 0.5 });
        // Corners in any order, clipped to the domain.
        let w =
            Window::for_region(domain, Some((DVec2::new(0.9, 0.6), DVec2::new(0.5, 0.3)))).expect("region");
        assert!((w.side - 0.2).abs() < 1e-12 && (w.origin - DVec2::new(0.6, 0.3)).length() < 1e-12, "{w:?}");
        assert!(Window::for_region(domain, Some((DVec2::new(2.0, 2.0), DVec2::new(3.0, 3.0)))).is_err());
        assert!(Window::for_region(domain, Some((DVec2::NAN, DVec2::ONE))).is_err());
        let cut =
            Window { origin: DVec2::splat(0.5), side: 0.5 }.cut(&[DVec2::splat(0.75), DVec2::splat(0.25)]);
        assert_eq!(cut, vec![DVec2::splat(0.5)]);
    }

    #[test]
    fn large_sets_narrow_the_frequency_range() {
        assert_eq!(options_for(100_000), SpectrumOptions::default());
        let o = options_for(1_000_000);
        assert!((o.fmax - MAX_TRANSFORM_K / 1000.0).abs() < 1e-12);
        assert!(2.0 * o.peak_k_hi_over_sqrt_n * 1000.0 <= MAX_TRANSFORM_K + 1e-9);
    }

    #[test]
    fn panel_shows_p_low_of_white_noise_and_of_jitter() {
        // White noise has P_low ≈ 1 (METRICS.md §3: 0.99); jitter 0.22: the control.
        for (points, lo, hi) in [
            (trihex::baseline::white_noise(1024, 7), 0.7, 1.3),
            (trihex::baseline::jittered(32, 7), 0.1, 0.4),
        ] {
            let points = Arc::new(points);
            let mut panel = SpectrumPanel::new();
            let input = SpectrumInput {
                points: &points,
                generation: 1,
                domain: Domain::UNIT,
                region: None,
                table: Some("step"),
                seed: 1,
                transition: None,
            };
            let mut harness = Harness::new_ui(|ui| panel.ui(ui, &input));
            let label = wait_for_label(&mut harness, "P_low").expect("the P_low label appears");
            let p_low = value_of(&label);
            assert!((lo..hi).contains(&p_low), "{label}");
            for name in ["ν_eff", "Ω =", "anisotropy mean", "largest 2D peak", "δ_min"] {
                assert!(harness.query_by_label_contains(name).is_some(), "no {name} label");
            }
            drop(harness);
            let s = panel.summary().expect("a result");
            assert_eq!(s.n, 1024.0);
        }
    }

    #[test]
    fn the_uniform_patch_shows_the_tables_spectrum_without_the_image() {
        // Stipples of a steep ramp (density 0.05 → 1 across x): the ramp itself is power near
        // DC. The uniform patch through the same table (none: tile centroids, P_low ≈ 0.2 at
        // N = 4000) has as many points and a tenth or less of the ramp's P_low.
        let lib = library(LibraryKey::default()).expect("library");
        let sampler = Sampler::new(lib).expect("sampler");
        let ramp = Procedural::Ramp { a: 0.05, b: 1.0 };
        let none = trihex::sampling::CentroidOffsets::new(lib);
        let out =
            sampler.sample(&ramp, &none, &Request { seed: 4, ..Request::count(4000) }).expect("sampled");
        let points: Vec<DVec2> = out.samples.iter().map(|s| s.position).collect();
        let run = |patch| {
            analyse(&points, Domain::UNIT, None, Some("none"), patch, &Cancel::default())
                .expect("not cancelled")
                .expect("analysed")
        };
        let (image, patch) = (run(None), run(Some(4)));
        assert!(!image.patch && patch.patch);
        assert!(
            (patch.summary.n / image.summary.n - 1.0).abs() < 0.05,
            "{} vs {}",
            patch.summary.n,
            image.summary.n
        );
        eprintln!("ramp P_low {:.3}, uniform patch P_low {:.3}", image.summary.p_low, patch.summary.p_low);
        // Control: the ramp's stipples are far from blue noise at low frequencies.
        assert!(image.summary.p_low > 0.5, "ramp P_low {}", image.summary.p_low);
        assert!(
            patch.summary.p_low < 0.4 && patch.summary.p_low < image.summary.p_low / 10.0,
            "patch P_low {}",
            patch.summary.p_low
        );
        // A table that cannot be read is an error message.
        let bad = analyse(&points, Domain::UNIT, None, Some("no/such.thl"), Some(4), &Cancel::default());
        assert!(matches!(bad, Some(Err(e)) if e.contains("no/such.thl")));
    }

    #[test]
    fn same_generation_is_not_recomputed_and_a_region_is() {
        let points = Arc::new(trihex::baseline::white_noise(4096, 3));
        let mut panel = SpectrumPanel::new();
        let region = std::cell::Cell::new(None);
        let mut harness = Harness::new_ui(|ui| {
            let input = SpectrumInput {
                points: &points,
                generation: 5,
                domain: Domain::UNIT,
                region: region.get(),
                table: None,
                seed: 1,
                transition: None,
            };
            panel.ui(ui, &input);
        });
        wait_for_label(&mut harness, "P_low").expect("first result");
        let first = wait_for_label(&mut harness, "points in the square").expect("header");
        assert!(first.starts_with("4096 points"), "{first}");
        region.set(Some((DVec2::ZERO, DVec2::splat(0.5))));
        let mut quarter = None;
        for _ in 0..3000 {
            harness.step();
            if harness.query_by_label_contains("points in the square [0.0000, 0.5000)").is_some() {
                quarter = wait_for_label(&mut harness, "points in the square [0.0000, 0.5000)");
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        let quarter = quarter.expect("the region's result");
        let n: f64 = quarter.split_whitespace().next().and_then(|t| t.parse().ok()).unwrap_or(0.0);
        assert!((800.0..1250.0).contains(&n), "{quarter}");
    }
}

#[cfg(test)]
mod timing {
    use super::*;

    /// Measurement, not a check (`cargo test -p trihex-app views -- --ignored`): the analysis
    /// of 10⁵ white-noise points (NUFFT route), as the panel runs it.
    #[test]
    #[ignore = "a measurement of several seconds"]
    fn spectrum_of_100k_points() {
        let points = trihex::baseline::white_noise(100_000, 1);
        let a = analyse(&points, Domain::UNIT, None, Some("blue"), None, &Cancel::default())
            .expect("not cancelled")
            .expect("analysed");
        eprintln!("10⁵ points: {:.2?} (kmax {}, P_low {:.3})", a.elapsed, a.kmax, a.summary.p_low);
        assert_eq!(a.summary.n, 100_000.0);
    }
}

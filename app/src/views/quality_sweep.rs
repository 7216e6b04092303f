//! The quality sweep of the spectrum panel: the current offset table and `none` (tile
//! centroids) measured on the uniform unit square at log-spaced counts, the GUI twin of
//! `trihex quality` (the same core functions, [`trihex::lut::sweep`], so the figures shown
//! are those of the command the panel prints under them).
//!
//! # What is measured
//! The table text the panel receives (`blue`, `step`, `none` or a .thl path), resolved on the
//! default tiling, with the app's Transition choice (the table's own by default, as
//! `trihex quality` without `--transition`); `none` beside it at every count (alone when the table is `none`). The
//! realizations' root seeds derive from the app's root seed ([`realization_seed`]). A table
//! baked for a step target is checked against its step bands ([`StepTargets`]), any other
//! against the blue-noise targets ([`BlueTargets`]), the 2D-peak target against the GBN
//! optimizer's own peak, measured once per sweep ([`GbnReference::measure`]).
//!
//! # When it computes
//! Only when *Run sweep* is clicked, on its own thread ([`Job`]), with progress (counts
//! measured / counts planned, through an atomic the worker updates) and Cancel, checked before
//! every measurement (so a cancel waits for the count being measured at most). A finished
//! sweep stays shown until the next is started; when the table or the seed changes it is
//! marked stale, not recomputed.

use std::ops::RangeInclusive;
use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Duration, Instant};

use egui::Color32;
use egui_plot::{GridInput, GridMark, HLine, Legend, Line, LineStyle, Plot, PlotPoints, Points};
use trihex::lut::sweep::{
    self, BlueTargets, GbnReference, StepTargets, SweepRow, SweepSource, log_counts, realization_seed,
};
use trihex::sampling::{Sampler, Transition};
use trihex::tiling::{LibraryKey, library};

use super::job::{Cancel, Job};
use crate::cli::lut_args::{self, TransitionArg};

/// The counts a sweep may span (requested samples of the unit square).
pub const COUNT_RANGE: RangeInclusive<f64> = 16.0..=1e6;

/// Most counts of one sweep (`trihex quality --steps` allows as many).
pub const MAX_STEPS: usize = 1000;

/// Most realizations per count (`trihex quality --seeds` allows as many).
pub const MAX_SEEDS: usize = 64;

/// The table's curves (the spectrum panel draws the set itself in this colour).
const TABLE_COLOUR: Color32 = Color32::from_rgb(120, 170, 255);
/// The curves of `none`.
const NONE_COLOUR: Color32 = Color32::GRAY;
/// The target lines.
const TARGET_COLOUR: Color32 = Color32::from_rgb(230, 120, 40);

/// Height of one sweep plot, points.
const PLOT_HEIGHT: f32 = 130.0;

/// What the user asks of a sweep (the `trihex quality` flags of the same names).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SweepParams {
    /// Smallest count (`--from`), within [`COUNT_RANGE`].
    pub from: f64,
    /// Largest count (`--to`), within [`COUNT_RANGE`], at least `from`.
    pub to: f64,
    /// Log-spaced counts from `from` to `to`, both included (`--steps`), 1 to [`MAX_STEPS`].
    pub steps: usize,
    /// Realizations per count (`--seeds`), 1 to [`MAX_SEEDS`].
    pub seeds: usize,
}

impl Default for SweepParams {
    /// 16 counts from 10³ to 10⁵, one realization each: about a minute in a debug build.
    fn default() -> Self {
        SweepParams { from: 1e3, to: 1e5, steps: 16, seeds: 1 }
    }
}

impl SweepParams {
    /// The requested counts ([`log_counts`]: rounded, duplicates kept once), or why the fields
    /// are refused.
    pub fn counts(&self) -> Result<Vec<usize>, String> {
        for (name, v) in [("from N", self.from), ("to N", self.to)] {
            if !COUNT_RANGE.contains(&v) {
                return Err(format!(
                    "{name} {v}: counts must be in [{}, {}]",
                    COUNT_RANGE.start(),
                    COUNT_RANGE.end()
                ));
            }
        }
        if self.from > self.to {
            return Err(format!("from N {} is above to N {}", self.from, self.to));
        }
        if !(1..=MAX_STEPS).contains(&self.steps) {
            return Err(format!("steps {}: give 1 to {MAX_STEPS} counts", self.steps));
        }
        if !(1..=MAX_SEEDS).contains(&self.seeds) {
            return Err(format!("seeds {}: give 1 to {MAX_SEEDS} realizations per count", self.seeds));
        }
        Ok(log_counts(self.from, self.to, self.steps))
    }

    /// The `trihex quality` command that measures the same figures for `inputs`.
    pub fn command(&self, inputs: &SweepInputs) -> String {
        let table = if inputs.table.contains(char::is_whitespace) {
            format!("'{}'", inputs.table)
        } else {
            inputs.table.clone()
        };
        let transition = inputs
            .transition
            .map_or(String::new(), |t| format!(" --transition {}", TransitionArg::name_of(t)));
        format!(
            "trihex quality --lut {table}{transition} --from {} --to {} --steps {} --seeds {} --seed {}",
            self.from, self.to, self.steps, self.seeds, inputs.seed
        )
    }
}

/// What a sweep's figures depend on besides its [`SweepParams`]: the table, its transition
/// and the base seed.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SweepInputs {
    /// The table text (`blue`, `step`, `none` or a .thl path), as the panel receives it.
    pub table: String,
    /// The app's Transition choice (None: the table's own, as `trihex quality` without
    /// `--transition`).
    pub transition: Option<Transition>,
    /// The base seed of the realizations (the app's root seed).
    pub seed: u64,
}

impl SweepInputs {
    /// Why a sweep of `self` no longer describes the `current` inputs, as a sentence for the
    /// user; None while it does.
    pub fn stale_against(&self, current: &SweepInputs) -> Option<String> {
        let mut changed = Vec::new();
        if self.table != current.table {
            changed.push(format!("the table is now {} (this sweep measured {})", current.table, self.table));
        }
        if self.transition != current.transition {
            let name = |t: Option<Transition>| t.map_or("the table's".to_string(), TransitionArg::name_of);
            changed.push(format!(
                "the transition is now {} (this sweep used {})",
                name(current.transition),
                name(self.transition)
            ));
        }
        if self.seed != current.seed {
            changed.push(format!("the seed is now {} (this sweep used {})", current.seed, self.seed));
        }
        (!changed.is_empty())
            .then(|| format!("stale: {}; run the sweep again to measure it", changed.join(", ")))
    }
}

/// Progress of a running sweep, shared by the worker (which counts) and the panel (which
/// reads): counts measured out of the counts planned. Every count is measured for the table
/// and for `none` before it is counted.
#[derive(Debug)]
pub struct SweepProgress {
    done: AtomicUsize,
    total: usize,
}

impl SweepProgress {
    /// Nothing measured yet of `total` counts.
    pub fn new(total: usize) -> Self {
        SweepProgress { done: AtomicUsize::new(0), total }
    }

    /// One more count measured (the worker's call).
    pub fn count_done(&self) {
        self.done.fetch_add(1, Ordering::Relaxed);
    }

    /// Counts measured so far.
    pub fn done(&self) -> usize {
        self.done.load(Ordering::Relaxed)
    }

    /// Counts planned.
    pub fn total(&self) -> usize {
        self.total
    }

    /// The fraction done, in [0, 1] (see [`fraction`]).
    pub fn fraction(&self) -> f32 {
        fraction(self.done(), self.total)
    }
}

/// `done / total` clamped to [0, 1]; 0 for an empty plan.
pub fn fraction(done: usize, total: usize) -> f32 {
    if total == 0 { 0.0 } else { (done as f64 / total as f64).clamp(0.0, 1.0) as f32 }
}

/// A finished sweep: the rows of `trihex quality` for the table and for `none`.
#[derive(Clone, Debug)]
pub struct SweepResult {
    /// The table and seed measured.
    pub inputs: SweepInputs,
    /// The fields it was run with.
    pub params: SweepParams,
    /// The table's name in its rows (`none` when the table is none).
    pub name: String,
    /// The table's rows, one per count, ascending; empty when the table is `none`.
    pub table_rows: Vec<SweepRow>,
    /// The rows of `none` at the same counts.
    pub none_rows: Vec<SweepRow>,
    /// The GBN optimizer's 2D peak, the reference of the 2D-peak target.
    pub reference: GbnReference,
    /// The step edge ν0 (f/√N) of a table baked for a step target: it is checked against its
    /// step bands; None: against the blue-noise targets.
    pub step_nu0: Option<f64>,
    /// Wall time of the sweep.
    pub elapsed: Duration,
}

impl SweepResult {
    /// The rows checked against the targets: the table's, or `none`'s when it is the table.
    pub fn checked_rows(&self) -> &[SweepRow] {
        if self.table_rows.is_empty() { &self.none_rows } else { &self.table_rows }
    }

    /// The requested counts at which the checked rows miss a target, with the targets missed
    /// (`trihex quality`'s `misses`).
    pub fn misses(&self) -> Vec<(usize, Vec<String>)> {
        self.checked_rows()
            .iter()
            .filter_map(|r| {
                let m = sweep::misses(r, self.step_nu0, &self.reference);
                (!m.is_empty()).then_some((r.n_requested, m))
            })
            .collect()
    }

    /// The requested counts at which the table is worse than `none`, with the figures
    /// ([`sweep::worse_than_none`]; empty when the table is `none`).
    pub fn worse(&self) -> Vec<(usize, Vec<String>)> {
        self.table_rows
            .iter()
            .zip(&self.none_rows)
            .filter_map(|(t, n)| {
                let w = sweep::worse_than_none(t, n);
                (!w.is_empty()).then_some((t.n_requested, w))
            })
            .collect()
    }

    /// The one-line verdict, worded as `trihex quality` prints it: "NAME: k of n counts miss a
    /// KIND target; worse than none at m".
    pub fn summary(&self) -> String {
        format!(
            "{}: {} of {} counts miss a {} target; worse than none at {}",
            self.name,
            self.misses().len(),
            self.checked_rows().len(),
            if self.step_nu0.is_some() { "step" } else { "blue-noise" },
            self.worse().len()
        )
    }

    /// Every miss and every worse figure, a line per count (the summary's hover text).
    fn details(&self) -> String {
        let mut lines: Vec<String> =
            self.misses().into_iter().map(|(n, m)| format!("N = {n}: misses {}", m.join("; "))).collect();
        lines.extend(
            self.worse().into_iter().map(|(n, w)| format!("N = {n}: worse than none: {}", w.join("; "))),
        );
        if lines.is_empty() {
            "every target met, nowhere worse than none".to_string()
        } else {
            lines.join("\n")
        }
    }
}

/// The sweep of the module docs of `inputs` at `counts`, counting each count done in
/// `progress` and calling `repaint` after it; `None` once `cancel` is seen (checked before
/// every measurement), an error message if the table cannot be read or a count not sampled.
pub fn run_sweep(
    inputs: &SweepInputs,
    params: SweepParams,
    counts: &[usize],
    progress: &SweepProgress,
    cancel: &Cancel,
    repaint: &dyn Fn(),
) -> Option<Result<SweepResult, String>> {
    measure_all(inputs, params, counts, progress, cancel, repaint).transpose()
}

/// [`run_sweep`] with the cancel as `Ok(None)`.
fn measure_all(
    inputs: &SweepInputs,
    params: SweepParams,
    counts: &[usize],
    progress: &SweepProgress,
    cancel: &Cancel,
    repaint: &dyn Fn(),
) -> Result<Option<SweepResult>, String> {
    let start = Instant::now();
    let lib = library(LibraryKey::default()).map_err(|e| format!("default tiling: {e}"))?;
    let table = lut_args::resolve(&inputs.table, lib).map_err(|e| crate::cli::one_line(&e))?;
    // A step table is checked against its step bands, as `trihex quality` does.
    let step_nu0 = lut_args::step_nu0(&inputs.table, lib).map_err(|e| crate::cli::one_line(&e))?;
    let measured_none = lut_args::is_none(&inputs.table);
    let name = if measured_none { lut_args::NONE.to_string() } else { inputs.table.clone() };
    let seeds: Vec<u64> = (0..params.seeds).map(|i| realization_seed(inputs.seed, i)).collect();
    let sampler = Sampler::new(lib).map_err(|e| format!("sampler: {e}"))?;
    let reference =
        GbnReference::measure(&seeds).map_err(|e| format!("the GBN optimizer's reference: {e}"))?;
    let mut table_rows = Vec::with_capacity(if measured_none { 0 } else { counts.len() });
    let mut none_rows = Vec::with_capacity(counts.len());
    for &n in counts {
        let mut sources = Vec::with_capacity(2);
        if !measured_none {
            sources.push((name.as_str(), SweepSource::Table(table.as_ref(), inputs.transition)));
        }
        sources.push((lut_args::NONE, SweepSource::Centroids));
        for (label, source) in sources {
            if cancel.is_cancelled() {
                return Ok(None);
            }
            let row = sweep::measure(&sampler, source, label, n, &seeds, step_nu0)
                .map_err(|e| format!("{label} at N = {n}: {e}"))?;
            if matches!(source, SweepSource::Centroids) { &mut none_rows } else { &mut table_rows }.push(row);
        }
        progress.count_done();
        repaint();
    }
    Ok(Some(SweepResult {
        inputs: inputs.clone(),
        params,
        name,
        table_rows,
        none_rows,
        reference,
        step_nu0,
        elapsed: start.elapsed(),
    }))
}

/// The quality-sweep section of the spectrum panel (module docs). Runtime state only.
pub struct QualitySweep {
    /// The fields of the next sweep.
    params: SweepParams,
    job: Job<u64, Result<SweepResult, String>>,
    /// Sweeps started (the job's key: every click is a new job).
    runs: u64,
    /// The running sweep's progress.
    running: Option<Arc<SweepProgress>>,
    /// A cancelled sweep's progress while its worker finishes the measurement it is in: the
    /// worker holds the only other reference, so the worker has ended when this is unique.
    cancelling: Option<Arc<SweepProgress>>,
    /// The last finished sweep, shown until the next is started.
    shown: Option<SweepResult>,
    /// A note on the last sweep (cancelled).
    note: Option<String>,
    /// The last error (fields, table, sampling), shown until the next sweep is started.
    error: Option<String>,
}

impl Default for QualitySweep {
    fn default() -> Self {
        Self::new()
    }
}

impl QualitySweep {
    /// No sweep yet, the default fields.
    pub fn new() -> Self {
        QualitySweep {
            params: SweepParams::default(),
            job: Job::new(),
            runs: 0,
            running: None,
            cancelling: None,
            shown: None,
            note: None,
            error: None,
        }
    }

    /// Whether a sweep is running (or a cancelled one is finishing its measurement).
    pub fn is_busy(&self) -> bool {
        self.running.is_some() || self.cancelling.is_some()
    }

    /// Checks the fields and starts a sweep of `current` on its own thread; the shown sweep,
    /// note and error are cleared.
    fn start(&mut self, ctx: &egui::Context, current: &SweepInputs) -> Result<(), String> {
        let counts = self.params.counts()?;
        self.shown = None;
        self.note = None;
        self.error = None;
        let progress = Arc::new(SweepProgress::new(counts.len()));
        let worker_progress = Arc::clone(&progress);
        let (inputs, params, repaint_ctx) = (current.clone(), self.params, ctx.clone());
        self.runs += 1;
        self.job.ensure(ctx, self.runs, move |cancel| {
            let repaint = || repaint_ctx.request_repaint();
            let out = run_sweep(&inputs, params, &counts, &worker_progress, cancel, &repaint);
            // Released before the wake-up, so the frame it causes sees the worker gone.
            drop(worker_progress);
            repaint_ctx.request_repaint();
            out
        })?;
        self.running = Some(progress);
        Ok(())
    }

    /// Takes a finished sweep, and notes a cancelled one once its worker has ended. Returns
    /// how long the running sweep has run.
    fn poll(&mut self) -> Option<Duration> {
        let shown = &mut self.shown;
        let running = self.job.poll_into(&mut self.error, |r| *shown = Some(r));
        if running.is_none() {
            self.running = None;
        }
        if let Some(p) = &self.cancelling
            && Arc::strong_count(p) == 1
        {
            self.note = Some(format!("sweep cancelled after {} of {} counts", p.done(), p.total()));
            self.cancelling = None;
        }
        running
    }

    /// The section's contents: the fields, Run or the progress and Cancel, and the last sweep
    /// (with a stale note when `current` is not what it measured).
    pub fn ui(&mut self, ui: &mut egui::Ui, current: &SweepInputs) {
        let elapsed = self.poll();
        ui.add_enabled_ui(!self.is_busy(), |ui| self.fields_ui(ui));
        ui.horizontal_wrapped(|ui| {
            if let Some(p) = &self.running {
                let t = elapsed.unwrap_or_default().as_secs_f64();
                ui.add(
                    egui::ProgressBar::new(p.fraction())
                        .text(format!("{} of {} counts, {t:.0} s", p.done(), p.total()))
                        .desired_width(200.0),
                );
                if ui.button("Cancel sweep").clicked() {
                    self.job.cancel();
                    self.cancelling = self.running.take();
                }
                ui.ctx().request_repaint_after(Duration::from_millis(250));
            } else if self.cancelling.is_some() {
                ui.spinner();
                ui.label("cancelling: the measurement under way finishes first");
                ui.ctx().request_repaint_after(Duration::from_millis(100));
            } else if ui
                .button("Run sweep")
                .on_hover_text(format!("measure {} and none at every count", current.table))
                .clicked()
                && let Err(e) = self.start(ui.ctx(), current)
            {
                self.error = Some(e);
            }
        });
        if let Some(note) = &self.note {
            ui.colored_label(ui.visuals().warn_fg_color, note);
        }
        if let Some(e) = &self.error {
            ui.colored_label(ui.visuals().error_fg_color, e);
        }
        if let Some(r) = &self.shown {
            result_ui(ui, r, current);
        }
    }

    /// The sweep's fields.
    fn fields_ui(&mut self, ui: &mut egui::Ui) {
        egui::Grid::new("quality-sweep-fields").num_columns(2).spacing([12.0, 4.0]).show(ui, |ui| {
            let p = &mut self.params;
            for (name, value) in [("From N", &mut p.from), ("To N", &mut p.to)] {
                let label = ui.label(name);
                let speed = (*value * 0.01).max(1.0);
                ui.add(egui::DragValue::new(value).range(COUNT_RANGE).speed(speed).fixed_decimals(0))
                    .labelled_by(label.id)
                    .on_hover_text("samples of the uniform unit square, 16 to 10⁶");
                ui.end_row();
            }
            let label = ui.label("Steps");
            ui.add(egui::DragValue::new(&mut p.steps).range(1..=MAX_STEPS))
                .labelled_by(label.id)
                .on_hover_text("counts, log-spaced from the first to the last, both included");
            ui.end_row();
            let label = ui.label("Seeds");
            ui.add(egui::DragValue::new(&mut p.seeds).range(1..=MAX_SEEDS))
                .labelled_by(label.id)
                .on_hover_text("realizations per count, root seeds derived from the app's seed");
            ui.end_row();
        });
    }
}

/// The header, verdict and plots of a finished sweep; a stale note when `current` differs.
fn result_ui(ui: &mut egui::Ui, r: &SweepResult, current: &SweepInputs) {
    if let Some(why) = r.inputs.stale_against(current) {
        ui.colored_label(ui.visuals().warn_fg_color, why);
    }
    let counts = r.checked_rows();
    let (lo, hi) = (counts.first().map_or(0, |r| r.n_requested), counts.last().map_or(0, |r| r.n_requested));
    ui.label(format!(
        "{} against none at {} counts, N = {lo} … {hi}, {} seed(s), base seed {}, {:.1} s",
        r.name,
        counts.len(),
        r.params.seeds,
        r.inputs.seed,
        r.elapsed.as_secs_f64()
    ));
    ui.label(r.summary()).on_hover_text(r.details());
    ui.weak(format!("the same figures: {}", r.params.command(&r.inputs)));
    if r.step_nu0.is_some() {
        ui.weak(
            "a step table is checked against its band powers; the blue-noise targets are drawn for reference",
        );
    }
    // Every plot shares the x axis and spans the sweep's counts (the anisotropy plot has
    // points from 10⁵ only).
    let span = (counts.first().map_or(3.0, log_n), counts.last().map_or(5.0, log_n));
    let link = (ui.scope_id().with("quality-sweep-x"), span);
    let blue = BlueTargets::default();
    // The table's rows (none when the table is none) and none's, each in its colour.
    let mut series: Vec<(&str, &[SweepRow], Color32)> = Vec::with_capacity(2);
    if !r.table_rows.is_empty() {
        series.push((r.name.as_str(), &r.table_rows, TABLE_COLOUR));
    }
    series.push((lut_args::NONE, &r.none_rows, NONE_COLOUR));
    let sources = |value: fn(&SweepRow) -> Option<f64>| -> Vec<Curve> {
        series.iter().map(|&(name, rows, colour)| curve(rows, name, colour, false, value)).collect()
    };
    match r.step_nu0 {
        Some(nu0) => {
            let step = StepTargets::default();
            sweep_plot(
                ui,
                "quality-sweep-step-below",
                &format!("power below {:.2}√N", StepTargets::BELOW * nu0),
                sources(|row| row.step_below),
                &[(format!("target ≤ {}", step.below_max), step.below_max)],
                link,
            );
            sweep_plot(
                ui,
                "quality-sweep-step-above",
                &format!("power above {:.2}√N", StepTargets::ABOVE * nu0),
                sources(|row| row.step_above),
                &[
                    (format!("target ≥ {}", step.above.0), step.above.0),
                    (format!("target ≤ {}", step.above.1), step.above.1),
                ],
                link,
            );
        }
        None => sweep_plot(
            ui,
            "quality-sweep-p-low",
            "P_low",
            sources(|row| Some(row.p_low)),
            &[(format!("target ≤ {}", blue.p_low_max), blue.p_low_max)],
            link,
        ),
    }
    sweep_plot(
        ui,
        "quality-sweep-peak",
        "radial peak",
        sources(|row| Some(row.peak)),
        &[(format!("target ≥ {}", blue.peak_min), blue.peak_min)],
        link,
    );
    let mut nn = Vec::new();
    for &(name, rows, colour) in &series {
        nn.push(curve(rows, &format!("{name} p1"), colour, false, |row| Some(row.nn_p1)));
        nn.push(curve(rows, &format!("{name} min"), colour, true, |row| Some(row.nn_min)));
    }
    sweep_plot(
        ui,
        "quality-sweep-nn",
        "nearest neighbour / d_max",
        nn,
        &[
            (format!("target p1 ≥ {}", blue.nn_p1_min), blue.nn_p1_min),
            (format!("target min ≥ {}", blue.nn_min_min), blue.nn_min_min),
        ],
        link,
    );
    let mut peaks = sources(|row| Some(row.peak_2d));
    let gbn: Vec<[f64; 2]> = counts
        .iter()
        .map(|row| [log_n(row), blue.peak_2d_ratio_max * r.reference.peak_2d_at(row.n)])
        .collect();
    peaks.push(Curve {
        name: format!("target ≤ {} × GBN", blue.peak_2d_ratio_max),
        colour: TARGET_COLOUR,
        dashed: true,
        points: gbn,
    });
    sweep_plot(ui, "quality-sweep-peak-2d", "largest 2D peak", peaks, &[], link);
    sweep_plot(
        ui,
        "quality-sweep-off-ring",
        "2D peak off the ring",
        sources(|row| Some(row.peak_2d_off_ring)),
        &[(format!("target < {} (N ≥ {})", blue.off_ring_max, blue.off_ring_from_n), blue.off_ring_max)],
        link,
    );
    // Reported from 10⁵ points only (single realizations, sweep::ANISOTROPY_FROM_N).
    if counts.iter().any(|row| row.aniso_mean_db.is_some()) {
        sweep_plot(
            ui,
            "quality-sweep-anisotropy",
            "mean anisotropy (dB)",
            sources(|row| row.aniso_mean_db),
            &[(format!("target ≤ {:+} dB", blue.aniso_max_db), blue.aniso_max_db)],
            link,
        );
    }
}

/// One curve of a sweep plot: (log10 N, value) points.
struct Curve {
    name: String,
    colour: Color32,
    dashed: bool,
    points: Vec<[f64; 2]>,
}

/// log10 of a row's requested count, the plots' x.
fn log_n(row: &SweepRow) -> f64 {
    (row.n_requested as f64).log10()
}

/// The curve of `value` over `rows` (values that are None or not finite left out).
fn curve(
    rows: &[SweepRow],
    name: &str,
    colour: Color32,
    dashed: bool,
    value: impl Fn(&SweepRow) -> Option<f64>,
) -> Curve {
    let points =
        rows.iter().filter_map(|r| value(r).filter(|v| v.is_finite()).map(|v| [log_n(r), v])).collect();
    Curve { name: name.to_string(), colour, dashed, points }
}

/// One plot against N (log axis) of `curves`, with a dashed horizontal line per target
/// (legend name, value); x axes linked through `link`, spanning at least `span` (log10 N).
fn sweep_plot(
    ui: &mut egui::Ui,
    id: &str,
    y_label: &str,
    curves: Vec<Curve>,
    targets: &[(String, f64)],
    (link, span): (egui::Id, (f64, f64)),
) {
    Plot::new(id)
        .include_x(span.0)
        .include_x(span.1)
        .height(PLOT_HEIGHT)
        .legend(Legend::default())
        .x_axis_label("N (log scale)")
        .y_axis_label(y_label)
        .x_grid_spacer(log_count_marks)
        .x_axis_formatter(|mark, _| count_label(10f64.powf(mark.value)))
        .include_y(0.0)
        // The panel scrolls: the wheel over a plot scrolls the panel rather than panning the
        // plot away (drag pans, Ctrl + wheel zooms).
        .allow_scroll(false)
        .link_axis(link, [true, false])
        .show(ui, |plot| {
            for c in curves {
                let style = if c.dashed { LineStyle::dashed_dense() } else { LineStyle::Solid };
                plot.points(
                    Points::new(c.name.clone(), PlotPoints::from(c.points.clone()))
                        .color(c.colour)
                        .radius(2.0),
                );
                plot.line(Line::new(c.name, PlotPoints::from(c.points)).color(c.colour).style(style));
            }
            for (name, y) in targets {
                plot.hline(
                    HLine::new(name.clone(), *y).color(TARGET_COLOUR).style(LineStyle::dashed_loose()),
                );
            }
        });
}

/// The grid of a log10 N axis: [`log_marks`] over the visible bounds; egui_plot's own decimal
/// grid past [`MAX_DECADES`] decades (zoomed far out, where counts mean nothing).
fn log_count_marks(input: GridInput) -> Vec<GridMark> {
    let (lo, hi) = input.bounds;
    if hi - lo > MAX_DECADES {
        return egui_plot::log_grid_spacer(10)(input);
    }
    log_marks(lo, hi)
}

/// Most decades [`log_count_marks`] draws count marks over.
const MAX_DECADES: f64 = 40.0;

/// Marks at log10(m·10^k), m = 1…9, within [`lo`, `hi`] (log10 N). Their `step_size` (the
/// gap to the next mark of the same weight, log10 units) weights them: decades 1, the 2s
/// and 5s 0.3, the others 0.05, so labels thin out as the axis narrows.
pub fn log_marks(lo: f64, hi: f64) -> Vec<GridMark> {
    let mut out = Vec::new();
    if !(lo.is_finite() && hi.is_finite()) {
        return out;
    }
    for k in lo.floor() as i32..=hi.ceil() as i32 {
        for m in 1..=9 {
            let value = f64::from(k) + f64::from(m).log10();
            let step_size = match m {
                1 => 1.0,
                2 | 5 => 0.3,
                _ => 0.05,
            };
            if (lo..=hi).contains(&value) {
                out.push(GridMark { value, step_size });
            }
        }
    }
    out
}

/// A count as an axis label: 500, 2k, 1.5k, 100k, 1M; empty below 1 (off any sweep).
pub fn count_label(n: f64) -> String {
    if !(n.is_finite() && n >= 1.0) {
        return String::new();
    }
    let (value, unit) = if n >= 1e6 - 0.5 {
        (n / 1e6, "M")
    } else if n >= 1e3 - 0.5 {
        (n / 1e3, "k")
    } else {
        (n, "")
    };
    let text = format!("{value:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    format!("{text}{unit}")
}

#[cfg(test)]
mod tests {
    use egui_kittest::kittest::Queryable;

    use super::*;

    fn inputs(table: &str, seed: u64) -> SweepInputs {
        SweepInputs { table: table.into(), transition: None, seed }
    }

    #[test]
    fn fields_give_log_counts_or_a_reason() {
        let counts = SweepParams { from: 1000.0, to: 2000.0, steps: 2, seeds: 1 }.counts().expect("valid");
        assert_eq!(counts, vec![1000, 2000]);
        let counts = SweepParams::default().counts().expect("valid");
        assert_eq!((counts.len(), counts[0], counts[15]), (16, 1000, 100_000));
        // Controls: each field out of range is refused, naming it.
        for (params, word) in [
            (SweepParams { from: 5000.0, to: 2000.0, ..SweepParams::default() }, "above"),
            (SweepParams { to: 2e6, ..SweepParams::default() }, "to N"),
            (SweepParams { from: 8.0, ..SweepParams::default() }, "from N"),
            (SweepParams { steps: 0, ..SweepParams::default() }, "steps"),
            (SweepParams { seeds: 65, ..SweepParams::default() }, "seeds"),
        ] {
            let e = params.counts().expect_err("refused");
            assert!(e.contains(word), "{e}");
        }
        let command = SweepParams::default().command(&inputs("my table.thl", 7));
        assert_eq!(
            command,
            "trihex quality --lut 'my table.thl' --from 1000 --to 100000 --steps 16 --seeds 1 --seed 7"
        );
    }

    #[test]
    fn a_sweep_is_stale_when_its_table_or_seed_changes() {
        let measured = inputs("blue", 1);
        assert_eq!(measured.stale_against(&inputs("blue", 1)), None);
        let table = measured.stale_against(&inputs("step", 1)).expect("stale");
        assert!(table.starts_with("stale: the table is now step (this sweep measured blue)"), "{table}");
        let seed = measured.stale_against(&inputs("blue", 2)).expect("stale");
        assert!(seed.contains("the seed is now 2") && !seed.contains("table"), "{seed}");
        let upper = SweepInputs { transition: Some(Transition::Upper), ..inputs("blue", 1) };
        let moved = measured.stale_against(&upper).expect("stale");
        assert!(moved.contains("the transition is now upper (this sweep used the table's)"), "{moved}");
        assert_eq!(
            SweepParams::default().command(&upper),
            "trihex quality --lut blue --transition upper --from 1000 --to 100000 --steps 16 --seeds 1 --seed 1"
        );
    }

    #[test]
    fn progress_is_a_clamped_fraction_of_the_counts() {
        assert_eq!(fraction(0, 0), 0.0);
        assert_eq!(fraction(4, 16), 0.25);
        assert_eq!(fraction(20, 16), 1.0);
        let p = SweepProgress::new(2);
        p.count_done();
        assert_eq!((p.done(), p.total(), p.fraction()), (1, 2, 0.5));
    }

    #[test]
    fn the_count_axis_has_log_marks_and_short_labels() {
        let marks = log_marks(3.0, 5.0);
        assert_eq!(marks.len(), 19, "1000 … 9000, 10⁴ … 9·10⁴, 10⁵");
        let labels: Vec<String> = marks.iter().map(|m| count_label(10f64.powf(m.value))).collect();
        assert_eq!(labels[..3], ["1k", "2k", "3k"]);
        assert_eq!(labels[18], "100k");
        assert_eq!(marks.iter().filter(|m| m.step_size == 1.0).count(), 3, "decades weigh most");
        assert!(log_marks(f64::NAN, 3.0).is_empty());
        assert_eq!(count_label(1500.0), "1.5k");
        assert_eq!(count_label(1e6), "1M");
        assert_eq!(count_label(500.0), "500");
        assert_eq!(count_label(0.5), "");
    }

    /// The verdict counts as `trihex quality` does: misses of the checked rows (the table's,
    /// or none's when none is the table), worse-than-none per count.
    #[test]
    fn the_summary_counts_misses_and_worse_counts() {
        let lib = library(LibraryKey::default()).expect("default library");
        let sampler = Sampler::new(lib).expect("sampler");
        let white = vec![trihex::baseline::white_noise(1000, 3)];
        let jitter = vec![trihex::baseline::jittered(32, 3)];
        let bad = sweep::measure_sets(&sampler, "white", 1000, &white, None);
        let better = sweep::measure_sets(&sampler, lut_args::NONE, 1000, &jitter, None);
        let result = SweepResult {
            inputs: inputs("white", 1),
            params: SweepParams::default(),
            name: "white".into(),
            table_rows: vec![bad.clone()],
            none_rows: vec![better.clone()],
            reference: GbnReference { amplitude_sqrt_n: 0.14 * 64.0 },
            step_nu0: None,
            elapsed: Duration::ZERO,
        };
        assert_eq!(result.summary(), "white: 1 of 1 counts miss a blue-noise target; worse than none at 1");
        assert!(result.details().contains("N = 1000: misses P_low"), "{}", result.details());
        // Control: none alone is never worse than itself.
        let alone =
            SweepResult { name: "none".into(), table_rows: Vec::new(), none_rows: vec![better], ..result };
        assert!(alone.summary().ends_with("worse than none at 0"), "{}", alone.summary());
    }

    /// A step table is checked against its bands and drawn with them; `none` is measured
    /// alone, never worse than itself. Both results render (the step plots, the none-only
    /// curves) in the section.
    #[test]
    fn step_tables_are_checked_by_their_bands_and_none_alone() {
        let params = SweepParams { from: 1000.0, to: 1000.0, steps: 1, seeds: 1 };
        let counts = params.counts().expect("valid");
        let run = |table: &str| {
            let progress = SweepProgress::new(counts.len());
            let r = run_sweep(&inputs(table, 1), params, &counts, &progress, &Cancel::default(), &|| {})
                .expect("not cancelled")
                .expect("measured");
            assert_eq!(progress.done(), 1);
            r
        };
        let step = run("step");
        assert!(step.step_nu0.is_some() && step.table_rows[0].step_below.is_some());
        assert!(
            step.summary().starts_with("step: ") && step.summary().contains("of 1 counts miss a step target")
        );
        let none = run("NONE");
        assert!(none.table_rows.is_empty() && none.none_rows.len() == 1 && none.step_nu0.is_none());
        assert!(none.summary().starts_with("none: ") && none.summary().ends_with("worse than none at 0"));
        for (result, table) in [(step, "step"), (none, "NONE")] {
            let summary = result.summary();
            let mut section = QualitySweep { shown: Some(result), ..QualitySweep::new() };
            let current = inputs(table, 1);
            let mut h = egui_kittest::Harness::new_ui(|ui| section.ui(ui, &current));
            h.run_steps(2);
            assert!(h.query_by_label_contains(&summary).is_some(), "{summary} shown");
            assert!(h.query_by_label_contains("stale").is_none());
        }
        // A table that cannot be read is a message, not a panic.
        let progress = SweepProgress::new(1);
        let bad =
            run_sweep(&inputs("no/such.thl", 1), params, &counts, &progress, &Cancel::default(), &|| {});
        assert!(matches!(bad, Some(Err(e)) if e.contains("no/such.thl")));
    }

    /// A cancelled sweep stops before the counts run out and delivers nothing; its worker
    /// releases the progress when it ends (what the panel's "cancelled" note waits for).
    #[test]
    fn a_cancelled_sweep_stops_and_delivers_nothing() {
        let ctx = egui::Context::default();
        let mut job: Job<u32, Result<SweepResult, String>> = Job::new();
        let params = SweepParams::default();
        let counts = params.counts().expect("valid");
        let progress = Arc::new(SweepProgress::new(counts.len()));
        let worker = Arc::clone(&progress);
        job.ensure(&ctx, 1, move |cancel| {
            run_sweep(&inputs("blue", 1), params, &counts, &worker, cancel, &|| {})
        })
        .expect("spawn");
        job.cancel();
        let start = Instant::now();
        while Arc::strong_count(&progress) > 1 {
            assert!(start.elapsed() < Duration::from_secs(120), "the worker did not stop");
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(progress.done() < progress.total(), "{} of {}", progress.done(), progress.total());
        assert!(matches!(job.poll(), super::super::job::Polled::Idle));
    }
}

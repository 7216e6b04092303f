//! The bake window: computes an offset table for a spectrum target in the background, as
//! `trihex bake` does (the same core bake, parameters and metadata, so the same choices give
//! a byte-identical file), with a progress bar, ETA and Cancel; the finished table can be
//! chosen for the stipples with one click.
//!
//! Invariants: at most one bake runs; it runs on its own thread (minutes to hours), never
//! on the sampling worker, so the stipples stay live; the file is written only after a
//! successful bake, atomically (`write_lut`), so Cancel or a failure leaves no file; the
//! fields are checked before the thread starts, so a typo fails at once.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use trihex::lut::{BakeError, BakeParams, KeyDesign, bake, bake_meta, check_params, write_lut};
use trihex::optimize::Target;
use trihex::tiling::RuleLibrary;

/// What a finished bake reports: the file and a one-line summary, or the error.
type Outcome = Result<(PathBuf, String), String>;

/// A bake in progress.
struct Running {
    cancel: Arc<AtomicBool>,
    /// Fraction done (0..=1) and the column being optimized.
    progress: Arc<Mutex<(f64, usize)>>,
    receiver: Receiver<Outcome>,
    started: Instant,
}

/// The bake window's state (its fields are the `trihex bake` flags).
pub struct BakeWindow {
    /// `gbn`, `step:NU0`, `peak:NU0,HEIGHT,WIDTH` or `curve:FILE.csv`.
    pub target: String,
    /// What selects a table row.
    pub key: KeyDesign,
    /// Parents per bake window (`--parents`).
    pub parents: usize,
    /// Descent steps per column (`--iterations`).
    pub iterations: usize,
    /// Root seed of the bake's tiling window.
    pub seed: u64,
    /// The GBN kernel width (`--gbn-sigma`): empty for the optimizer's own, one width in mean
    /// spacings, or knots `COLUMN:SIGMA,…` interpolated between columns.
    pub gbn_sigma: String,
    /// Hex lattices watched for Bragg peaks (`--lattice-guard`): 0 none, 1 the parents', 2
    /// also the grandparents', 3 also the great-grandparents'.
    pub lattice_guard: u32,
    /// The power the lattice guard pushes every watched vector down to (`--lattice-target`,
    /// over the bake window's points).
    pub lattice_target: f64,
    /// Whether the target is a ratio to the spectrum aimed at (`--lattice-relative`).
    pub lattice_relative: bool,
    /// The fraction of the guard's fitted step taken per iteration (`--lattice-step`).
    pub lattice_step: f64,
    /// Whether the guard also watches halfway to the column below (not
    /// `--no-lattice-halfway`).
    pub lattice_halfway: bool,
    /// Parents of the window the lattice guard takes its classes from
    /// (`--lattice-class-parents`).
    pub lattice_class_parents: usize,
    /// Start each column from the GBN optimizer's own output over the window (`--gbn-start`).
    pub gbn_start: bool,
    /// Where the table goes.
    pub path: String,
    running: Option<Running>,
    /// The last outcome: (text, is an error).
    message: Option<(String, bool)>,
    /// The last table baked, offered for the stipples.
    baked: Option<PathBuf>,
}

impl Default for BakeWindow {
    fn default() -> Self {
        Self::new()
    }
}

impl BakeWindow {
    /// The quick bake of a step table (the fields can be changed before baking).
    pub fn new() -> Self {
        let quick = BakeParams::quick(1);
        BakeWindow {
            target: "step:0.4".to_string(),
            key: KeyDesign::Shape,
            parents: quick.parents,
            iterations: quick.iterations,
            seed: 1,
            gbn_sigma: String::new(),
            lattice_guard: quick.lattice_generations,
            lattice_target: quick.lattice_target,
            lattice_relative: quick.lattice_relative,
            lattice_step: quick.lattice_step,
            lattice_halfway: quick.lattice_halfway,
            lattice_class_parents: quick.lattice_class_parents,
            gbn_start: quick.gbn_start,
            path: "baked.thl".to_string(),
            running: None,
            message: None,
            baked: None,
        }
    }

    /// Whether a bake is running.
    pub fn is_running(&self) -> bool {
        self.running.is_some()
    }

    /// The bake's parameters from the fields (unchecked): at least ten points per parent in
    /// every column's window, as the quick and full presets.
    fn params(&self) -> BakeParams {
        BakeParams {
            parents: self.parents,
            min_points: self.parents.saturating_mul(10),
            iterations: self.iterations,
            lattice_generations: self.lattice_guard,
            lattice_target: self.lattice_target,
            lattice_relative: self.lattice_relative,
            lattice_step: self.lattice_step,
            lattice_halfway: self.lattice_halfway,
            lattice_class_parents: self.lattice_class_parents,
            gbn_start: self.gbn_start,
            ..BakeParams::quick(self.seed)
        }
    }

    /// Checks the fields and starts the bake on its own thread.
    fn start(&mut self, library: &'static RuleLibrary, ctx: &egui::Context) -> Result<()> {
        let target = Target::parse(self.target.trim()).with_context(|| format!("target {}", self.target))?;
        if self.parents == 0 || self.iterations == 0 {
            bail!("a bake needs at least one parent and one iteration");
        }
        let path = PathBuf::from(self.path.trim());
        let dir = path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
        if path.file_name().is_none() || path.is_dir() {
            bail!("table file {}: not a file path", path.display());
        }
        if !dir.is_dir() {
            bail!("table file {}: the folder {} does not exist", path.display(), dir.display());
        }
        let sigma = Some(self.gbn_sigma.trim()).filter(|s| !s.is_empty());
        let objective = crate::cli::bake::objective(&target, sigma, "kernel width")?;
        let params = self.params();
        check_params(&params, &objective)?;
        let meta = bake_meta(&target, &objective, &params, self.key, env!("CARGO_PKG_VERSION"));
        let cancel = Arc::new(AtomicBool::new(false));
        let progress = Arc::new(Mutex::new((0.0, 1)));
        let (sender, receiver) = channel();
        let (c, p, ctx, design) = (cancel.clone(), progress.clone(), ctx.clone(), self.key);
        std::thread::Builder::new()
            .name("trihex-bake".into())
            .spawn(move || {
                let start = Instant::now();
                let baked = bake(library, design, &objective, &params, meta, &c, |pr| {
                    if let Ok(mut g) = p.lock() {
                        *g = (pr.done as f64 / pr.total.max(1) as f64, pr.column);
                    }
                    ctx.request_repaint();
                });
                let outcome = match baked {
                    Ok(lut) => match write_lut(&path, library, &lut) {
                        Ok(()) => Ok((
                            path.clone(),
                            format!(
                                "baked {} ({} rows, key {}, target {}) in {:.1} s",
                                path.display(),
                                lut.rows(),
                                design.name(),
                                target.to_text(),
                                start.elapsed().as_secs_f64()
                            ),
                        )),
                        Err(e) => Err(format!("writing {}: {e}", path.display())),
                    },
                    Err(BakeError::Cancelled) => {
                        Err(format!("bake cancelled; no table written to {}", path.display()))
                    }
                    Err(e) => Err(format!("baking {}: {e}", target.to_text())),
                };
                let _ = sender.send(outcome);
                ctx.request_repaint();
            })
            .context("starting the bake thread")?;
        self.running = Some(Running { cancel, progress, receiver, started: Instant::now() });
        self.message = None;
        Ok(())
    }

    /// Takes a finished bake's outcome.
    fn poll(&mut self) {
        let Some(r) = &self.running else { return };
        let outcome = match r.receiver.try_recv() {
            Ok(o) => o,
            Err(TryRecvError::Empty) => return,
            Err(TryRecvError::Disconnected) => Err("the bake stopped without a result".to_string()),
        };
        self.running = None;
        match outcome {
            Ok((path, text)) => {
                self.baked = Some(path);
                self.message = Some((text, false));
            }
            Err(text) => self.message = Some((text, true)),
        }
    }

    /// The window's contents. `table` is the stipples' table setting, set to the baked file
    /// by *Use this table*; `dialogs`: a native save dialog is offered.
    pub fn ui(
        &mut self,
        ui: &mut egui::Ui,
        library: &'static RuleLibrary,
        table: &mut String,
        dialogs: bool,
    ) {
        self.poll();
        let idle = self.running.is_none();
        ui.add_enabled_ui(idle, |ui| {
            egui::Grid::new("bake-grid").num_columns(2).spacing([12.0, 6.0]).show(ui, |ui| {
                let label = ui.label("Target");
                ui.add(egui::TextEdit::singleline(&mut self.target).desired_width(200.0))
                    .labelled_by(label.id)
                    .on_hover_text("gbn, step:NU0, peak:NU0,HEIGHT,WIDTH or curve:FILE.csv (ν in f/√N)");
                ui.end_row();
                ui.label("Key");
                ui.horizontal(|ui| {
                    for d in KeyDesign::ALL {
                        ui.selectable_value(&mut self.key, d, d.name());
                    }
                });
                ui.end_row();
                let label = ui.label("Parents");
                ui.add(egui::DragValue::new(&mut self.parents).range(1..=400_000).speed(50.0))
                    .labelled_by(label.id);
                ui.end_row();
                let label = ui.label("Iterations");
                ui.add(egui::DragValue::new(&mut self.iterations).range(1..=2000)).labelled_by(label.id);
                ui.end_row();
                let label = ui.label("Bake seed");
                ui.add(egui::DragValue::new(&mut self.seed).range(0..=u64::MAX >> 11)).labelled_by(label.id);
                ui.end_row();
                let label = ui.label("Kernel width");
                ui.add(egui::TextEdit::singleline(&mut self.gbn_sigma).desired_width(200.0).hint_text("optimizer's"))
                    .labelled_by(label.id)
                    .on_hover_text(
                        "gbn only: the GBN kernel width in mean spacings, or COLUMN:SIGMA knots \
                         (e.g. 1:0.5,9:0.56,36:0.6); empty: the optimizer's own",
                    );
                ui.end_row();
                ui.label("Start");
                ui.checkbox(&mut self.gbn_start, "from GBN points").on_hover_text(
                    "start each column from the GBN optimizer's own output over the window instead of the \
                     children's centroids: a radial peak closer to the optimizer's, more low-frequency power; \
                     costs about a second descent per column",
                );
                ui.end_row();
                ui.label("Lattice guard");
                ui.horizontal(|ui| {
                    for (g, name) in [(0, "off"), (1, "parents"), (2, "grandparents"), (3, "great-grandparents")] {
                        ui.selectable_value(&mut self.lattice_guard, g, name)
                            .on_hover_text("push down the Bragg peaks of the hex lattices up to this level");
                    }
                });
                ui.end_row();
                let label = ui.label("Lattice target");
                ui.add_enabled(
                    self.lattice_guard > 0,
                    egui::DragValue::new(&mut self.lattice_target).range(1e-4..=1e4).speed(0.1),
                )
                .labelled_by(label.id)
                .on_hover_text("the power every watched lattice vector is pushed down to");
                ui.end_row();
                ui.label("");
                ui.add_enabled(
                    self.lattice_guard > 0,
                    egui::Checkbox::new(&mut self.lattice_relative, "relative to the target spectrum"),
                )
                .on_hover_text(
                    "the target as a ratio to the spectrum aimed at (gbn: the optimizer's own at 4096 points), \
                     at least 0.02: peaks stand out where the spectrum is low",
                );
                ui.end_row();
                let label = ui.label("Guard step");
                ui.add_enabled(
                    self.lattice_guard > 0,
                    egui::DragValue::new(&mut self.lattice_step).range(0.05..=1.0).speed(0.01),
                )
                .labelled_by(label.id)
                .on_hover_text("the fraction of the guard's fitted step taken per iteration: shorter disturbs less");
                ui.end_row();
                ui.label("");
                ui.add_enabled(
                    self.lattice_guard > 0,
                    egui::Checkbox::new(&mut self.lattice_halfway, "also halfway to the column below"),
                )
                .on_hover_text(
                    "guard the rank range between two columns too: keeps its peaks down, costs the column's \
                     own quality",
                );
                ui.end_row();
                let label = ui.label("Guard classes from");
                ui.add_enabled(
                    self.lattice_guard > 0,
                    egui::DragValue::new(&mut self.lattice_class_parents).range(1..=4_000_000).suffix(" parents"),
                )
                .labelled_by(label.id)
                .on_hover_text(
                    "the window whose rows count in the guard's sums: 320 000 shows the rows of 99.9 % of \
                     the parents; fewer build faster",
                );
                ui.end_row();
                let label = ui.label("Table file");
                ui.horizontal(|ui| {
                    ui.add(egui::TextEdit::singleline(&mut self.path).desired_width(200.0))
                        .labelled_by(label.id);
                    if dialogs
                        && ui.button("Browse…").clicked()
                        && let Some(p) = rfd::FileDialog::new().add_filter("table", &["thl"]).save_file()
                    {
                        self.path = p.display().to_string();
                    }
                });
                ui.end_row();
            });
            ui.weak(
                "quick: 4 000 parents, 60 iterations (minutes); full: 40 000 and 200 (hours: the shipped blue, \
                 with half the parents, took about 2.2 h on 2 cores). \
                 The low columns' windows hold at least ten points per parent.",
            );
        });
        ui.add_space(6.0);
        if let Some(r) = &self.running {
            let (fraction, column) = r.progress.lock().map(|g| *g).unwrap_or((0.0, 1));
            let elapsed = r.started.elapsed().as_secs_f64();
            let eta = if fraction > 0.01 {
                format!(", ETA {:.0} s", elapsed * (1.0 / fraction - 1.0))
            } else {
                String::new()
            };
            ui.add(
                egui::ProgressBar::new(fraction as f32)
                    .text(format!("column {column}: {:.0}%, {elapsed:.0} s{eta}", fraction * 100.0)),
            );
            if ui.button("Cancel bake").clicked() {
                r.cancel.store(true, Ordering::Relaxed);
            }
            ui.ctx().request_repaint_after(std::time::Duration::from_millis(250));
        } else if ui.button("Bake").clicked()
            && let Err(e) = self.start(library, ui.ctx())
        {
            self.message = Some((crate::cli::one_line(&e), true));
        }
        if let Some((text, error)) = &self.message {
            if *error {
                ui.colored_label(egui::Color32::from_rgb(230, 90, 90), text);
            } else {
                ui.label(text);
            }
        }
        if idle
            && let Some(p) = &self.baked
            && ui.button("Use this table").on_hover_text("sample the stipples with the baked table").clicked()
        {
            *table = p.display().to_string();
        }
    }
}

impl Drop for Running {
    /// Closing the app cancels a running bake (it writes nothing).
    fn drop(&mut self) {
        self.cancel.store(true, Ordering::Relaxed);
    }
}

#[cfg(test)]
mod tests {
    use egui_kittest::Harness;
    use egui_kittest::kittest::Queryable;
    use trihex::lut::read_lut;
    use trihex::tiling::{LibraryKey, library};

    use super::*;
    use crate::views::testing::wait_for_label;

    fn lib() -> &'static RuleLibrary {
        library(LibraryKey::default()).unwrap()
    }

    struct State {
        window: BakeWindow,
        table: String,
    }

    fn harness(window: BakeWindow) -> Harness<'static, State> {
        Harness::builder().with_size([520.0, 520.0]).build_ui_state(
            |ui, s: &mut State| s.window.ui(ui, lib(), &mut s.table, false),
            State { window, table: "blue".into() },
        )
    }

    #[test]
    fn a_small_bake_writes_a_valid_table_that_can_be_chosen() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.thl");
        let window =
            BakeWindow { parents: 300, iterations: 2, path: path.display().to_string(), ..BakeWindow::new() };
        let mut h = harness(window);
        h.get_by_label("Bake").click();
        let text = wait_for_label(&mut h, "baked").expect("the bake finishes");
        assert!(text.contains("t.thl") && text.contains("key shape"), "{text}");
        let lut = read_lut(&path, lib()).expect("a valid table");
        assert_eq!(lut.meta().target, "step:0.4");
        h.get_by_label("Use this table").click();
        h.run_steps(2);
        assert_eq!(h.state().table, path.display().to_string());
    }

    /// The kernel width and the lattice guard reach the bake: the file records them as
    /// `trihex bake --gbn-sigma 0.55 --lattice-guard 2 --lattice-target 8 --lattice-relative
    /// --lattice-step 0.5 --no-lattice-halfway --lattice-class-parents 2000` would. Control: a
    /// width for a target without a kernel, and a malformed one, are refused before baking.
    #[test]
    fn kernel_width_and_lattice_guard_reach_the_bake() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("g.thl");
        let window = BakeWindow {
            target: "gbn".into(),
            key: KeyDesign::Position,
            parents: 300,
            iterations: 2,
            gbn_sigma: "0.55".into(),
            lattice_guard: 2,
            lattice_target: 8.0,
            lattice_relative: true,
            lattice_step: 0.5,
            lattice_halfway: false,
            lattice_class_parents: 2_000,
            path: path.display().to_string(),
            ..BakeWindow::new()
        };
        let mut h = harness(window);
        assert!(h.query_by_label("great-grandparents").is_some(), "the guard's levels are offered");
        h.get_by_label("Bake").click();
        wait_for_label(&mut h, "baked").expect("the bake finishes");
        let meta = read_lut(&path, lib()).expect("a valid table").meta().clone();
        assert!(meta.optimizer.contains("sigma_factor=0.55"), "{}", meta.optimizer);
        assert!(
            meta.params.contains(
                "lattice_generations=2 lattice_target=8 lattice_relative=1 lattice_step=0.5 lattice_halfway=0 \
                 lattice_class_parents=2000"
            ),
            "{}",
            meta.params
        );
        std::fs::remove_file(&path).unwrap();
        for (target, sigma, expected) in
            [("step:0.4", "0.55", "only the gbn target"), ("gbn", "1:0.5,0:0.6", "kernel width 1:0.5,0:0.6")]
        {
            h.state_mut().window.target = target.into();
            h.state_mut().window.gbn_sigma = sigma.into();
            h.get_by_label("Bake").click();
            h.run_steps(2);
            assert!(!h.state().window.is_running());
            assert!(wait_for_label(&mut h, expected).is_some(), "{target} {sigma}");
        }
        assert!(!path.exists(), "nothing written by a refused bake");
    }

    /// The start checkbox reaches the bake's parameters and metadata as `trihex bake
    /// --gbn-start` does (control: unchecked, the default, it does not). Not baked here: a GBN
    /// set per column takes about a minute even for a small window.
    #[test]
    fn the_gbn_start_checkbox_reaches_the_bake() {
        let mut h = harness(BakeWindow { target: "gbn".into(), ..BakeWindow::new() });
        let describe = |w: &BakeWindow| w.params().describe();
        assert!(!h.state().window.params().gbn_start && !describe(&h.state().window).contains("gbn_start"));
        h.get_by_label("from GBN points").click();
        h.run_steps(2);
        assert!(h.state().window.params().gbn_start);
        assert!(describe(&h.state().window).ends_with(" gbn_start=1"));
        let objective = crate::cli::bake::objective(&Target::Gbn, None, "kernel width").unwrap();
        assert!(check_params(&h.state().window.params(), &objective).is_ok());
    }

    #[test]
    fn cancel_and_bad_fields_write_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("c.thl");
        // A bake long enough to cancel (the full window).
        let window = BakeWindow {
            parents: 40_000,
            iterations: 200,
            path: path.display().to_string(),
            ..BakeWindow::new()
        };
        let mut h = harness(window);
        h.get_by_label("Bake").click();
        h.run_steps(2);
        assert!(h.state().window.is_running());
        h.get_by_label("Cancel bake").click();
        let text = wait_for_label(&mut h, "cancelled").expect("the bake stops");
        assert!(text.contains("no table written"), "{text}");
        assert!(!path.exists());
        // A bad target is refused before any thread starts.
        h.state_mut().window.target = "step:9".into();
        h.get_by_label("Bake").click();
        h.run_steps(2);
        assert!(!h.state().window.is_running());
        assert!(wait_for_label(&mut h, "target step:9").is_some());
        assert!(std::fs::read_dir(dir.path()).unwrap().next().is_none(), "no file at all");
    }
}

//! The desktop app (APP.md "Main window"): `trihex` with no arguments.
//!
//! A thin shell over `core`: the same pipeline as `trihex stipple`, run on a background
//! worker, shown on a pan/zoom canvas with overlays, a spectrum panel and a tile inspector.
//!
//! - [`settings`]: the persisted choices and presets.
//! - [`pipeline`]: image → density → sampling, cached by stage.
//! - [`worker`]: the background thread, job ids, cancellation, progress.
//! - [`canvas`]: the view transform and the cached dot mesh.
//! - [`panels`]: the control panel.
//! - [`status`]: the status bar.
//! - [`export`]: the export dialog and job.
//! - [`app`]: the window and its frame loop.
//! - [`style`]: the theme.

pub mod app;
pub mod canvas;
pub mod export;
pub mod panels;
pub mod pipeline;
pub mod settings;
pub mod status;
pub mod style;
pub mod worker;

#[cfg(test)]
mod tests;

use anyhow::Result;

/// Opens the main window and runs until it is closed.
pub fn run() -> Result<()> {
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_title("trihex — blue-noise stippling")
            .with_inner_size([1280.0, 820.0])
            .with_min_inner_size([720.0, 480.0])
            .with_drag_and_drop(true),
        ..Default::default()
    };
    eframe::run_native("trihex", options, Box::new(|cc| Ok(Box::new(app::TrihexApp::new(cc)))))
        .map_err(|e| anyhow::anyhow!("the window could not open: {e}"))
}

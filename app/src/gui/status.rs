//! The status bar: point count, time of the last sampling and points/s, level range, the
//! cursor's position on the page (mm) and the density under it, and the progress of long work
//! with Cancel.

use std::time::Duration;

use trihex::DVec2;
use trihex::export::PageFit;

use super::pipeline::Stipples;
use super::worker::Progress;

/// What the status bar shows.
pub struct Info<'a> {
    /// The stipples on screen.
    pub shown: Option<&'a Stipples>,
    /// Dots of the full image's sampling.
    pub full_count: Option<usize>,
    /// Time from the last request to its stipples.
    pub latency: Option<Duration>,
    /// Time of the last frame's dot mesh.
    pub frame: Duration,
    /// Dots drawn in the last frame (after culling).
    pub drawn: usize,
    /// The domain point under the cursor.
    pub hover: Option<DVec2>,
    /// Where the image sits on the export page.
    pub fit: Option<PageFit>,
    /// Density under the cursor.
    pub density: Option<f64>,
    /// The running job, if it runs long enough to show.
    pub progress: Option<&'a Progress>,
    /// Zoom, times the fitted scale.
    pub zoom: f64,
}

/// A count with thin-space thousands separators.
pub fn grouped(n: usize) -> String {
    let s = n.to_string();
    let mut out = String::new();
    for (i, c) in s.chars().enumerate() {
        if i > 0 && (s.len() - i).is_multiple_of(3) {
            out.push('\u{2009}');
        }
        out.push(c);
    }
    out
}

/// Draws the bar; returns true when Cancel was pressed.
pub fn ui(ui: &mut egui::Ui, info: &Info<'_>) -> bool {
    let mut cancel = false;
    ui.horizontal(|ui| {
        match info.shown {
            Some(s) => {
                let n = s.points.len();
                let what = if s.view.is_some() { " in view (resampled)" } else { "" };
                ui.label(format!("{} dots{what}", grouped(n)));
                if let (Some(full), Some(_)) = (info.full_count, s.view) {
                    ui.weak(format!("({} on the page)", grouped(full)));
                }
                ui.separator();
                let secs = s.sample_time.as_secs_f64();
                let rate = if secs > 0.0 { n as f64 / secs } else { 0.0 };
                ui.label(format!("sampled in {:.1} ms ({:.2} M points/s)", secs * 1e3, rate / 1e6));
                if let Some(l) = info.latency {
                    ui.weak(format!("shown {:.0} ms after the change", l.as_secs_f64() * 1e3));
                }
                ui.separator();
                ui.label(format!("levels {}–{}", s.levels.0, s.levels.1));
            }
            None => {
                ui.label("sampling…");
            }
        }
        ui.separator();
        ui.label(format!("zoom ×{:.2}", info.zoom)).on_hover_text(format!(
            "{} dots drawn, dot mesh built in {:.2} ms",
            grouped(info.drawn),
            info.frame.as_secs_f64() * 1e3
        ));
        if let (Some(p), Some(fit)) = (info.hover, info.fit) {
            ui.separator();
            let mm = fit.page_from_domain(p);
            ui.label(format!("x {:.1} mm, y {:.1} mm", mm.x, mm.y));
            if let Some(d) = info.density {
                ui.label(format!("density {d:.3}"));
            }
        }
        if let Some(p) = info.progress {
            ui.with_layout(egui::Layout::right_to_left(egui::Align::Center), |ui| {
                cancel = ui.button("Cancel").clicked();
                // No spinner for an unknown fraction: it would ask for a frame at every refresh
                // and take a core from the worker. The elapsed time ticks at 10 Hz instead.
                if let Some(f) = p.fraction {
                    ui.add(egui::ProgressBar::new(f).desired_width(140.0).show_percentage());
                }
                ui.label(format!("{} ({:.1} s)", p.stage, p.started.elapsed().as_secs_f64()));
            });
        }
    });
    cancel
}

#[cfg(test)]
mod tests {
    #[test]
    fn counts_are_grouped() {
        assert_eq!(super::grouped(0), "0");
        assert_eq!(super::grouped(999), "999");
        assert_eq!(super::grouped(1000), "1\u{2009}000");
        assert_eq!(super::grouped(1234567), "1\u{2009}234\u{2009}567");
    }
}

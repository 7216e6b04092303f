//! Self-contained egui widgets the app shell places in its panels. Each owns its background
//! work (one thread per job, job ids, a cancel flag, results through a channel and
//! `request_repaint()`, see [`job`]) and recomputes only when its inputs change.
//!
//! # Public API (what the shell calls)
//!
//! ```text
//! // 1. Spectrum panel: computes only while `ui` is called; again when (generation, domain,
//! //    region, table) change; the previous result stays visible while computing.
//! let mut panel = spectrum_panel::SpectrumPanel::new();
//! panel.ui(ui, &spectrum_panel::SpectrumInput {
//!     points: &points,            // &Arc<Vec<DVec2>>, domain units, y up
//!     generation,                 // u64, changes whenever the points change
//!     domain,                     // trihex::points::Domain
//!     region: Some((min, max)),   // Option<(DVec2, DVec2)> domain units; None = whole domain
//!     table: Some("blue"),        // Option<&str>: "blue" | "step" | "none"
//!     seed,                       // u64, the root seed (uniform patch, quality sweep)
//!     transition: None,           // Option<Transition>: the app's choice, None = the table's
//! });
//!
//! // 2. Tile inspector: λ, m, regular/shuffled, seed, shape view, centroid spectrum + peaks.
//! let mut inspector = tile_inspector::TileInspector::new();
//! inspector.ui(ui);
//!
//! // 3. Tile overlay on the canvas (paint after the dots; returns a one-line status).
//! let mut overlay = tile_overlay::TileOverlay::new();
//! let status: &str = overlay.paint(&painter, &tile_overlay::OverlayInput {
//!     library,                    // &'static RuleLibrary of the sampling
//!     seed,                       // the sampler's Request::seed
//!     domain, level,              // Domain, u32
//!     colour_by: tile_overlay::ColourBy::Shape, // or ::Rank
//!     visible: (min, max),        // (DVec2, DVec2) domain units
//!     screen_from_domain: tile_overlay::ScreenFromDomain { scale, origin }, // or ::fit(min, max, rect)
//! });
//! ```
//!
//! Modules, one concept each:
//! - [`bake_window`]: baking an offset table in the background, with progress and Cancel.
//! - [`job`]: one background computation at a time, keyed by its inputs.
//! - [`quality_sweep`]: the spectrum panel's sweep of the table over counts (`trihex quality`).
//! - [`spectrum_panel`]: the spectrum of the points of a window, with target and references.
//! - [`spectrum_image`]: the 2D periodogram as a colour image.
//! - [`target_curve`]: the target radial spectrum of an offset table.
//! - [`tile_inspector`]: the (λ, m, regular) parameter study: shapes and centroid spectrum.
//! - [`tile_overlay`]: tile borders at a level over the canvas, as one cached mesh.

pub mod bake_window;
pub mod job;
pub mod quality_sweep;
pub mod spectrum_image;
pub mod spectrum_panel;
pub mod target_curve;
pub mod tile_inspector;
pub mod tile_overlay;

/// Helpers of the widgets' kittest tests.
#[cfg(test)]
pub(crate) mod testing {
    use std::time::Duration;

    use egui_kittest::Harness;
    use egui_kittest::kittest::{NodeT, Queryable};

    /// Steps `harness` (sleeping between frames: the work runs on its own thread) until a
    /// label containing `needle` appears, and returns its text; None after about 120 s.
    pub fn wait_for_label<S>(harness: &mut Harness<'_, S>, needle: &str) -> Option<String> {
        for _ in 0..6000 {
            harness.step();
            if let Some(node) = harness.query_by_label_contains(needle) {
                // AccessKit keeps the text of a `Role::Label` in its value.
                let node = node.accesskit_node();
                return node.value().or_else(|| node.label());
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        None
    }
}

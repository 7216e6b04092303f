//! The window's look: a calm dark theme with a warm accent, slightly larger spacing.

use egui::{Color32, Stroke};

/// The accent colour (selection, curves).
pub const ACCENT: Color32 = Color32::from_rgb(232, 160, 72);

/// Applies the theme to `ctx`.
pub fn apply(ctx: &egui::Context) {
    ctx.set_theme(egui::Theme::Dark);
    ctx.global_style_mut(|style| {
        style.spacing.item_spacing = egui::vec2(8.0, 5.0);
        style.spacing.slider_width = 150.0;
        let v = &mut style.visuals;
        v.selection.bg_fill = Color32::from_rgb(120, 78, 30);
        v.selection.stroke = Stroke::new(1.5, ACCENT);
        v.extreme_bg_color = Color32::from_rgb(24, 24, 28);
        v.panel_fill = Color32::from_rgb(36, 37, 42);
        v.window_fill = Color32::from_rgb(40, 41, 46);
    });
}

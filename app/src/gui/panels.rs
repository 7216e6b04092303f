//! The control panel on the left: image, density mapping (with the transfer curve over the
//! luminance histogram), sampling, dots, overlays, presets. Each section edits [`Settings`];
//! the app sees the change and recomputes only what depends on it.

use std::sync::Arc;

use egui::{Color32, Sense, Stroke, pos2, vec2};
use trihex::density::DensityMapping;
use trihex::sampling::SampleSummary;

use super::settings::{
    AmountSetting, BorderColour, COUNT_RANGE, DEFAULT_LEVEL_LIMIT, ImageSource, LUMINANCES, MAX_ZOOM_RANGE,
    PER_MM2_RANGE, Settings, SizeMode, TransitionSetting,
};
use crate::cli::lut_args;
use crate::cli::stipple::dot_size::MAX_DOT_MM;

/// What the panel shows besides the settings.
pub struct Info<'a> {
    /// Name and size (pixels) of the image on screen.
    pub image: Option<(String, usize, usize)>,
    /// Luminance histogram of the image.
    pub histogram: Option<Arc<Vec<u32>>>,
    /// The last full sampling's summary.
    pub summary: Option<SampleSummary>,
    /// Native dialogs are offered.
    pub dialogs: bool,
    /// The tile overlay's status line.
    pub overlay_status: &'a str,
    /// The tiling's deepest level (the level limit's largest value).
    pub deepest_level: u32,
    /// The smallest and largest level of the dots on screen.
    pub levels: Option<(u8, u8)>,
}

/// Buttons pressed in the panel that the app acts on.
#[derive(Default)]
pub struct Actions {
    /// Open the native image dialog.
    pub open_dialog: bool,
    /// Save the preset.
    pub save_preset: bool,
    /// Load the preset.
    pub load_preset: bool,
}

/// Draws the panel.
pub fn ui(ui: &mut egui::Ui, s: &mut Settings, path_text: &mut String, info: &Info<'_>) -> Actions {
    let mut actions = Actions::default();
    ui.add_space(4.0);
    section(ui, "Image", |ui| image_section(ui, s, path_text, info, &mut actions));
    section(ui, "Density mapping", |ui| mapping_section(ui, &mut s.mapping, info));
    section(ui, "Sampling", |ui| sampling_section(ui, s, info));
    section(ui, "Dots", |ui| dots_section(ui, s));
    section(ui, "Overlays", |ui| overlays_section(ui, s, info));
    section(ui, "Presets", |ui| {
        ui.horizontal(|ui| {
            let label = ui.label("Preset file");
            ui.add(egui::TextEdit::singleline(&mut s.preset_path).desired_width(170.0)).labelled_by(label.id);
        });
        ui.horizontal(|ui| {
            actions.save_preset = ui.button("Save preset").clicked();
            actions.load_preset = ui.button("Load preset").clicked();
            if info.dialogs
                && ui.button("Browse…").clicked()
                && let Some(p) = rfd::FileDialog::new().add_filter("preset", &["json"]).save_file()
            {
                s.preset_path = p.display().to_string();
            }
        });
    });
    actions
}

fn section(ui: &mut egui::Ui, title: &str, body: impl FnOnce(&mut egui::Ui)) {
    egui::CollapsingHeader::new(egui::RichText::new(title).strong()).default_open(true).show(ui, body);
    ui.add_space(2.0);
}

fn image_section(
    ui: &mut egui::Ui,
    s: &mut Settings,
    path_text: &mut String,
    info: &Info<'_>,
    actions: &mut Actions,
) {
    if let Some((name, w, h)) = &info.image {
        ui.label(egui::RichText::new(name).small()).on_hover_text(name);
        ui.weak(format!("{w} × {h} px"));
    }
    ui.horizontal(|ui| {
        let label = ui.label("Image path");
        let edit = ui
            .add(egui::TextEdit::singleline(path_text).desired_width(150.0).hint_text("file.png"))
            .labelled_by(label.id);
        let enter = edit.lost_focus() && ui.input(|i| i.key_pressed(egui::Key::Enter));
        if (ui.button("Load").clicked() || enter) && !path_text.trim().is_empty() {
            s.source = ImageSource::File(path_text.trim().into());
        }
    });
    ui.horizontal(|ui| {
        if info.dialogs
            && ui.button("Open…").on_hover_text("Ctrl+O; or drop an image on the window").clicked()
        {
            actions.open_dialog = true;
        }
        if ui.add_enabled(s.source != ImageSource::Default, egui::Button::new("Default image")).clicked() {
            s.source = ImageSource::Default;
            path_text.clear();
        }
    });
}

fn mapping_section(ui: &mut egui::Ui, m: &mut DensityMapping, info: &Info<'_>) {
    transfer_plot(ui, m, info.histogram.as_deref().map(Vec::as_slice));
    ui.add(egui::Slider::new(&mut m.gamma, 0.2..=5.0).logarithmic(true).text("Gamma"));
    ui.add(egui::Slider::new(&mut m.contrast, 0.0..=4.0).text("Contrast"));
    ui.add(egui::Slider::new(&mut m.brightness, -1.0..=1.0).text("Brightness"));
    let white = m.white;
    ui.add(egui::Slider::new(&mut m.black, 0.0..=(white - 0.01).max(0.0)).text("Black level"));
    let black = m.black;
    ui.add(egui::Slider::new(&mut m.white, (black + 0.01).min(1.0)..=1.0).text("White level"));
    ui.add(egui::Slider::new(&mut m.blur_px, 0.0..=20.0).text("Blur (px)"));
    ui.horizontal(|ui| {
        ui.checkbox(&mut m.invert, "Invert").on_hover_text("brighter is denser (white dots on black)");
        egui::ComboBox::from_id_salt("luminance")
            .selected_text(LUMINANCES.iter().find(|(l, _)| *l == m.luminance).map_or("", |(_, n)| n))
            .show_ui(ui, |ui| {
                for (l, name) in LUMINANCES {
                    ui.selectable_value(&mut m.luminance, l, name);
                }
            })
            .response
            .on_hover_text("Luminance: how a pixel's grey value is computed");
    });
    if ui.small_button("Reset mapping").clicked() {
        *m = super::settings::default_mapping();
    }
}

/// The mapping's transfer curve (density against luminance) over the image's histogram.
fn transfer_plot(ui: &mut egui::Ui, m: &DensityMapping, histogram: Option<&[u32]>) {
    let width = ui.available_width().min(280.0);
    let (rect, _) = ui.allocate_exact_size(vec2(width, 90.0), Sense::hover());
    let painter = ui.painter_at(rect);
    painter.rect_filled(rect, 3.0, ui.visuals().extreme_bg_color);
    let inner = rect.shrink(4.0);
    if let Some(h) = histogram {
        let top = h.iter().copied().max().unwrap_or(1).max(1) as f32;
        let bw = inner.width() / h.len() as f32;
        for (i, &c) in h.iter().enumerate() {
            let bh = inner.height() * (c as f32 / top).sqrt();
            let x = inner.left() + i as f32 * bw;
            painter.rect_filled(
                egui::Rect::from_min_max(pos2(x, inner.bottom() - bh), pos2(x + bw, inner.bottom())),
                0.0,
                Color32::from_gray(90),
            );
        }
    }
    let points: Vec<egui::Pos2> = m
        .curve(64)
        .into_iter()
        .map(|(y, d)| {
            pos2(
                inner.left() + y as f32 * inner.width(),
                inner.bottom() - d.clamp(0.0, 1.0) as f32 * inner.height(),
            )
        })
        .collect();
    painter.add(egui::Shape::line(points, Stroke::new(2.0, ui.visuals().selection.stroke.color)));
    painter.text(
        inner.left_top(),
        egui::Align2::LEFT_TOP,
        "density",
        egui::FontId::proportional(10.0),
        ui.visuals().weak_text_color(),
    );
    painter.text(
        inner.right_bottom(),
        egui::Align2::RIGHT_BOTTOM,
        "luminance",
        egui::FontId::proportional(10.0),
        ui.visuals().weak_text_color(),
    );
}

fn sampling_section(ui: &mut egui::Ui, s: &mut Settings, info: &Info<'_>) {
    ui.horizontal(|ui| {
        let per_mm2 = matches!(s.amount, AmountSetting::PerMm2(_));
        if ui.selectable_label(!per_mm2, "count").clicked() && per_mm2 {
            s.amount = AmountSetting::Count(30_000);
        }
        if ui.selectable_label(per_mm2, "dots/mm²").clicked() && !per_mm2 {
            s.amount = AmountSetting::PerMm2(1.0);
        }
    });
    match &mut s.amount {
        AmountSetting::Count(n) => {
            ui.add(egui::Slider::new(n, COUNT_RANGE.0..=COUNT_RANGE.1).logarithmic(true).text("Dots"));
        }
        AmountSetting::PerMm2(d) => {
            ui.add(
                egui::Slider::new(d, PER_MM2_RANGE.0..=PER_MM2_RANGE.1)
                    .logarithmic(true)
                    .text("Dots per mm²"),
            );
        }
    }
    if let Some(sum) = &info.summary {
        ui.weak(format!("expected {:.0}", sum.expected));
    }
    ui.horizontal(|ui| {
        let label = ui.label("Table");
        egui::ComboBox::from_id_salt("table")
            .selected_text(s.table.clone())
            .show_ui(ui, |ui| {
                for name in lut_args::choices() {
                    ui.selectable_value(&mut s.table, name.to_string(), name);
                }
            })
            .response
            .labelled_by(label.id);
    })
    .response
    .on_hover_text("the offset table (spectrum profile): blue noise, step, or none (tile centroids)");
    ui.horizontal(|ui| {
        let label = ui.label("Transition");
        egui::ComboBox::from_id_salt("transition")
            .selected_text(s.transition.label())
            .show_ui(ui, |ui| {
                for (choice, name) in TransitionSetting::ALL {
                    ui.selectable_value(&mut s.transition, choice, name);
                }
            })
            .response
            .labelled_by(label.id);
    })
    .response
    .on_hover_text(
        "how a parent's samples pass between two columns of the table as the density rises: \
         the table's own rule (per parent for blue), every parent at the same mix (blend), or \
         each parent on its own (per parent)",
    );
    ui.horizontal(|ui| {
        let label = ui.label("Seed");
        ui.add(egui::DragValue::new(&mut s.seed).range(0..=u64::MAX >> 11)).labelled_by(label.id);
        if ui.small_button("next").clicked() {
            s.seed = s.seed.wrapping_add(1);
        }
    });
    ui.checkbox(&mut s.resample_zoomed, "Resample the visible area when zoomed");
    ui.horizontal(|ui| {
        let mut limited = s.max_level.is_some();
        ui.checkbox(&mut limited, "Level limit").on_hover_text(
            "the deepest tiling level a dot may have: below it the density saturates, so the \
             darkest areas (and deep zooms) get no denser",
        );
        match (limited, s.max_level) {
            (true, None) => s.max_level = Some(DEFAULT_LEVEL_LIMIT),
            (false, Some(_)) => s.max_level = None,
            _ => {}
        }
        if let Some(level) = &mut s.max_level {
            let deepest = info.deepest_level.max(1);
            let label = ui.label("deepest level");
            let value = ui.add(egui::DragValue::new(level).range(1..=deepest)).labelled_by(label.id);
            value.on_hover_text(format!(
                "level 1 to {deepest}{}",
                info.levels.map_or(String::new(), |(a, b)| format!("; the dots now span levels {a}–{b}"))
            ));
        }
    });
    ui.horizontal(|ui| {
        let label = ui.label("Zoom limit");
        ui.add(
            egui::DragValue::new(&mut s.max_zoom)
                .range(MAX_ZOOM_RANGE.0..=MAX_ZOOM_RANGE.1)
                .speed(16.0)
                .suffix("×"),
        )
        .labelled_by(label.id)
        .on_hover_text("how far the canvas zooms in, as a multiple of the whole image's view");
    });
}

fn dots_section(ui: &mut egui::Ui, s: &mut Settings) {
    let d = &mut s.dots;
    ui.horizontal(|ui| {
        ui.selectable_value(&mut d.mode, SizeMode::Auto, "auto");
        ui.selectable_value(&mut d.mode, SizeMode::Constant, "constant");
        ui.selectable_value(&mut d.mode, SizeMode::Range, "by density");
    });
    match d.mode {
        SizeMode::Auto => {
            ui.weak("half the spacing at the densest point");
        }
        SizeMode::Constant => {
            ui.add(egui::Slider::new(&mut d.constant_mm, 0.02..=3.0).logarithmic(true).text("Radius (mm)"));
        }
        SizeMode::Range => {
            ui.add(
                egui::Slider::new(&mut d.range_mm.0, 0.02..=3.0).logarithmic(true).text("Light radius (mm)"),
            );
            ui.add(
                egui::Slider::new(&mut d.range_mm.1, 0.02..=3.0).logarithmic(true).text("Dark radius (mm)"),
            );
            d.range_mm.1 = d.range_mm.1.max(d.range_mm.0).min(MAX_DOT_MM);
        }
    }
    ui.horizontal(|ui| {
        ui.checkbox(&mut d.filled, "Filled");
        ui.label("Colour");
        ui.color_edit_button_srgb(&mut d.colour);
    });
}

fn overlays_section(ui: &mut egui::Ui, s: &mut Settings, info: &Info<'_>) {
    let o = &mut s.overlays;
    ui.checkbox(&mut o.image, "Image underlay").on_hover_text("the mapped density (I)");
    ui.checkbox(&mut o.tiles, "Tile borders").on_hover_text("T");
    ui.add_enabled_ui(o.tiles, |ui| {
        ui.add(egui::Slider::new(&mut o.tile_level, 0..=8).text("Tile level"));
        ui.horizontal(|ui| {
            ui.label("Colour by");
            ui.selectable_value(&mut o.colour_by, BorderColour::Shape, "shape");
            ui.selectable_value(&mut o.colour_by, BorderColour::Rank, "rank");
        });
        if o.tiles && !info.overlay_status.is_empty() {
            ui.weak(info.overlay_status);
        }
    });
    ui.checkbox(&mut o.reference, "Reference points").on_hover_text(
        "the tile centroids (no offset table) in red, beside the optimized points (R); shown when a table is in use",
    );
}

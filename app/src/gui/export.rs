//! Export: the dialog (page, units, plotter options, format, file) and the job the worker runs
//! (the same core writers as `trihex stipple`: SVG page, PNG, CSV).
//!
//! The job writes to a hidden temporary name beside the target and renames it only when it
//! finished and was not cancelled, so neither a failure nor Cancel leaves a file behind.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use anyhow::{Context, Result, bail};
use trihex::DVec2;
use trihex::density::ImageDensity;
use trihex::export::{
    DotStyle, DotTag, Page, PageFit, PngOptions, SvgOptions, write_dots_csv, write_png, write_svg,
};
use trihex::points::Domain;
use trihex::sampling::Sampling;
use trihex::tiling::RuleLibrary;

use super::settings::{ExportFormat, ExportSettings, PageOrientation};
use super::worker::{JobId, Shared};
use crate::cli::stipple::borders::border_layer;
use crate::cli::stipple::dot_size::DotSize;
use crate::cli::stipple::{PLOTTER_SIDES, path_and_ink_radii};

/// One file to write.
pub struct ExportJob {
    /// Target file.
    pub path: PathBuf,
    /// What to write there.
    pub format: ExportFormat,
    /// The sampling (domain units).
    pub sampling: Arc<Sampling>,
    /// Its positions.
    pub points: Arc<Vec<DVec2>>,
    /// The density sampled (for density-dependent radii).
    pub density: Arc<ImageDensity>,
    /// How radii are chosen.
    pub dot_size: DotSize,
    /// The page, already turned to the image.
    pub page: Page,
    /// The domain of the points.
    pub domain: Domain,
    /// Plotter paths with this pen width (mm), or circles.
    pub pen_mm: Option<f64>,
    /// PNG resolution.
    pub dpi: f64,
    /// SVG colour.
    pub colour: String,
    /// The generator's parameters for the SVG's metadata comment.
    pub metadata: Vec<(String, String)>,
    /// SVG: the tile borders of this level of the sampled tree (library, seed, level).
    pub borders: Option<(&'static RuleLibrary, u64, u32)>,
}

/// Runs `job` for the worker: `Ok(Some(message))` when written, `Ok(None)` when cancelled.
pub fn run_export(job: &ExportJob, id: JobId, shared: &Shared) -> Result<Option<String>> {
    let name =
        job.path.file_name().with_context(|| format!("export to {}: not a file path", job.path.display()))?;
    let dir = job.path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."));
    if !dir.is_dir() {
        bail!("export to {}: the folder {} does not exist", job.path.display(), dir.display());
    }
    let tmp = dir.join(format!(".{}.trihex-export", name.to_string_lossy()));
    shared.set_progress(id, "computing dot sizes", Some(0.05));
    let fit = PageFit::new(job.domain, &job.page)?;
    let radii = job.dot_size.radii(&job.sampling, &*job.density, fit.mm_per_unit());
    let (path_radii, ink_radii) = path_and_ink_radii(radii, job.pen_mm);
    if shared.is_cancelled(id) {
        return Ok(None);
    }
    shared.set_progress(id, &format!("writing {}", job.format.extension().to_uppercase()), Some(0.2));
    let message = match job.format {
        ExportFormat::Svg => {
            let style = match job.pen_mm {
                Some(_) => DotStyle::Plotter { sides: PLOTTER_SIDES },
                None => DotStyle::Circle,
            };
            let borders = match job.borders {
                Some((library, seed, level)) => {
                    shared.set_progress(id, &format!("tracing level-{level} tile borders"), Some(0.1));
                    let layer = border_layer(library, seed, level, job.domain)
                        .with_context(|| format!("export to {}: tile borders", job.path.display()))?;
                    Some(layer)
                }
                None => None,
            };
            if shared.is_cancelled(id) {
                return Ok(None);
            }
            let mut metadata = job.metadata.clone();
            if let Some((_, _, level)) = job.borders {
                metadata.push(("tile borders".to_string(), format!("level {level}, layer % (not plotted)")));
            }
            let options = SvgOptions {
                page: job.page,
                domain: job.domain,
                style,
                colour: job.colour.clone(),
                pen_mm: job.pen_mm.unwrap_or(0.3),
                metadata,
                borders,
            };
            let report = write_svg(&tmp, &job.points, &path_radii, &options)
                .with_context(|| format!("export to {}", job.path.display()))?;
            let mut text = match job.pen_mm {
                Some(_) => format!(
                    "{} dots, pen-up {:.1} mm (input order {:.1} mm)",
                    report.dots, report.pen_up_mm, report.pen_up_input_order_mm
                ),
                None => format!("{} dots", report.dots),
            };
            if options.borders.is_some() {
                text.push_str(&format!(", {} tile borders", report.borders));
            }
            text
        }
        ExportFormat::Png => {
            let options = PngOptions { page: job.page, domain: job.domain, dpi: job.dpi };
            let r = write_png(&tmp, &job.points, &ink_radii, &options)
                .with_context(|| format!("export to {}", job.path.display()))?;
            format!("{} dots, {}×{} px", r.dots, r.width_px, r.height_px)
        }
        ExportFormat::Csv => {
            let tags: Vec<DotTag> =
                job.sampling.samples.iter().map(|s| DotTag { level: s.level, rank: s.rank }).collect();
            let rows = write_dots_csv(&tmp, &job.points, &ink_radii, &tags, &job.page, job.domain)
                .with_context(|| format!("export to {}", job.path.display()))?;
            format!("{rows} rows")
        }
    };
    if shared.is_cancelled(id) {
        let _ = std::fs::remove_file(&tmp);
        return Ok(None);
    }
    std::fs::rename(&tmp, &job.path).with_context(|| {
        let _ = std::fs::remove_file(&tmp);
        format!("export to {}", job.path.display())
    })?;
    Ok(Some(format!("wrote {} ({message})", job.path.display())))
}

/// Named page sizes the dialog offers (any `WxH` in mm, cm or in can be typed).
const PAGES: [&str; 7] = ["A3", "A4", "A5", "Letter", "Legal", "300x300mm", "11x17in"];

/// The export dialog's contents. Returns true when the user pressed Write file.
pub fn dialog_ui(ui: &mut egui::Ui, e: &mut ExportSettings, dialogs: bool) -> bool {
    let mut export = false;
    egui::Grid::new("export-grid").num_columns(2).spacing([12.0, 6.0]).show(ui, |ui| {
        ui.label("Format");
        ui.horizontal(|ui| {
            for (f, label) in
                [(ExportFormat::Svg, "SVG"), (ExportFormat::Png, "PNG"), (ExportFormat::Csv, "CSV")]
            {
                if ui.selectable_value(&mut e.format, f, label).changed() {
                    let p = Path::new(&e.path).with_extension(f.extension());
                    e.path = p.display().to_string();
                }
            }
        });
        ui.end_row();

        let page = ui.label("Page");
        ui.horizontal(|ui| {
            egui::ComboBox::from_id_salt("export-page")
                .selected_text(e.page.clone())
                .show_ui(ui, |ui| {
                    for p in PAGES {
                        ui.selectable_value(&mut e.page, p.to_string(), p);
                    }
                })
                .response
                .labelled_by(page.id);
            let label = ui.label("size");
            ui.add(egui::TextEdit::singleline(&mut e.page).desired_width(90.0)).labelled_by(label.id);
        });
        ui.end_row();

        ui.label("Orientation");
        ui.horizontal(|ui| {
            ui.selectable_value(&mut e.orientation, PageOrientation::Auto, "auto");
            ui.selectable_value(&mut e.orientation, PageOrientation::Portrait, "portrait");
            ui.selectable_value(&mut e.orientation, PageOrientation::Landscape, "landscape");
        });
        ui.end_row();

        ui.label("Margin");
        ui.add(egui::DragValue::new(&mut e.margin_mm).range(0.0..=200.0).speed(0.5).suffix(" mm"));
        ui.end_row();

        if e.format == ExportFormat::Svg {
            ui.label("Plotter");
            ui.horizontal(|ui| {
                ui.checkbox(&mut e.plotter, "paths for a pen plotter")
                    .on_hover_text("each dot a closed 8-gon, nearest-neighbour + 2-opt order");
                ui.add_enabled(
                    e.plotter,
                    egui::DragValue::new(&mut e.pen_mm)
                        .range(0.05..=5.0)
                        .speed(0.01)
                        .prefix("pen ")
                        .suffix(" mm"),
                );
            });
            ui.end_row();

            ui.label("Tile borders");
            ui.horizontal(|ui| {
                ui.checkbox(&mut e.tile_borders, "in a % layer")
                    .on_hover_text("outlines of the tiles the dots came from; plotter tools skip % layers");
                ui.add_enabled(
                    e.tile_borders,
                    egui::DragValue::new(&mut e.border_level).range(0..=6).prefix("level "),
                );
            });
            ui.end_row();
        }
        if e.format == ExportFormat::Png {
            ui.label("Resolution");
            ui.add(egui::DragValue::new(&mut e.dpi).range(10.0..=4800.0).speed(5.0).suffix(" dpi"));
            ui.end_row();
        }

        let label = ui.label("Export path");
        ui.horizontal(|ui| {
            ui.add(egui::TextEdit::singleline(&mut e.path).desired_width(260.0)).labelled_by(label.id);
            if dialogs
                && ui.button("Browse…").clicked()
                && let Some(p) = rfd::FileDialog::new()
                    .add_filter(e.format.extension(), &[e.format.extension()])
                    .set_file_name(
                        Path::new(&e.path).file_name().map(|n| n.to_string_lossy()).unwrap_or_default(),
                    )
                    .save_file()
            {
                e.path = p.display().to_string();
            }
        });
        ui.end_row();
    });
    ui.add_space(6.0);
    ui.horizontal(|ui| {
        export = ui.add(egui::Button::new("Write file").min_size(egui::vec2(90.0, 0.0))).clicked();
        ui.weak("dots as on the page; the full image's sampling");
    });
    export
}

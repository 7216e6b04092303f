//! The user's settings: everything the window lets them choose, persisted between runs by
//! eframe's storage and saved or loaded as presets (JSON files).
//!
//! Runtime state (the points on screen, the view, open windows' contents) lives in
//! [`super::app`]; only choices live here. Every field has a default (`#[serde(default)]`), so
//! a settings file or preset from an older version, or with unknown fields, still loads.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use trihex::density::{DensityMapping, Luminance};
use trihex::export::Page;
use trihex::points::Domain;
use trihex::sampling::Transition;

use crate::cli::stipple::{Orientation, orient};

/// The key the settings are stored under in eframe's storage.
pub const STORAGE_KEY: &str = "trihex.settings";

/// Where the stipples come from.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ImageSource {
    /// The embedded default image ([`crate::default_image`]).
    #[default]
    Default,
    /// An image file.
    File(PathBuf),
}

impl ImageSource {
    /// How the window names the image.
    pub fn name(&self) -> String {
        match self {
            ImageSource::Default => crate::default_image::DEFAULT_IMAGE_NAME.to_string(),
            ImageSource::File(p) => p.display().to_string(),
        }
    }
}

/// How many dots are asked for.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum AmountSetting {
    /// About this many dots over the whole image.
    Count(usize),
    /// About this many dots per mm² of the image on the export page, on average.
    PerMm2(f64),
}

/// Smallest and largest dot count the window offers.
pub const COUNT_RANGE: (usize, usize) = (100, 4_000_000);

/// Range of the dots per mm² the window offers.
pub const PER_MM2_RANGE: (f64, f64) = (0.01, 50.0);

/// The range of the zoom limit the window offers (multiples of the fitted view).
pub const MAX_ZOOM_RANGE: (f64, f64) = (2.0, 65_536.0);

/// The zoom limit at first start.
pub const DEFAULT_MAX_ZOOM: f64 = 4096.0;

/// The level limit the window offers when it is switched on.
pub const DEFAULT_LEVEL_LIMIT: u32 = 4;

/// How dot radii are chosen (the GUI's face of `cli::stipple::dot_size::DotSize`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum SizeMode {
    /// From the spacing at the densest point (the CLI's default).
    Auto,
    /// One radius (mm) for every dot.
    Constant,
    /// From a minimum to a maximum radius, linear in the relative density.
    Range,
}

/// The dots' look.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct DotSettings {
    /// How radii are chosen.
    pub mode: SizeMode,
    /// Radius of [`SizeMode::Constant`] (mm on the page).
    pub constant_mm: f64,
    /// Radii of [`SizeMode::Range`] at relative density 0 and 1 (mm on the page).
    pub range_mm: (f64, f64),
    /// Filled discs (true) or outlined circles.
    pub filled: bool,
    /// Ink colour, sRGB.
    pub colour: [u8; 3],
}

impl Default for DotSettings {
    fn default() -> Self {
        DotSettings {
            mode: SizeMode::Auto,
            constant_mm: 0.3,
            range_mm: (0.1, 0.45),
            filled: true,
            colour: [20, 20, 24],
        }
    }
}

/// What colours the tile borders.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BorderColour {
    /// The tile's shape.
    Shape,
    /// The tile's rank in its parent.
    Rank,
}

/// What is drawn over or under the dots.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OverlaySettings {
    /// The mapped density as a grey underlay.
    pub image: bool,
    /// Tile borders.
    pub tiles: bool,
    /// The level whose tiles are outlined (0: the root).
    pub tile_level: u32,
    /// What colours the borders.
    pub colour_by: BorderColour,
    /// The reference points (tile centroids, no offset table) beside the optimized ones.
    pub reference: bool,
}

impl Default for OverlaySettings {
    fn default() -> Self {
        OverlaySettings {
            image: false,
            tiles: false,
            tile_level: 2,
            colour_by: BorderColour::Shape,
            reference: false,
        }
    }
}

/// The orientation of a named page (see `trihex stipple --orientation`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum PageOrientation {
    /// The image's orientation.
    Auto,
    /// Taller than wide.
    Portrait,
    /// Wider than tall.
    Landscape,
}

/// How dots move between two columns of the offset table (`trihex sample --transition`):
/// the table's own (the flag left out) or one of the rules.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum TransitionSetting {
    /// The one the table was baked for ([`trihex::sampling::OffsetTable::transition`]).
    #[default]
    Table,
    /// Every parent at the same mix of its two columns.
    Blend,
    /// Each parent passes from one column to the next on its own.
    PerParent,
    /// Every parent at the upper column alone (`--transition upper`).
    Upper,
    /// Each parent on its own path through the table's before/after sets (`--transition paths`).
    Paths,
}

impl TransitionSetting {
    /// Every choice with its label, in the order the window lists them.
    pub const ALL: [(TransitionSetting, &'static str); 5] = [
        (TransitionSetting::Table, "the table's"),
        (TransitionSetting::Blend, "blend"),
        (TransitionSetting::PerParent, "per parent"),
        (TransitionSetting::Upper, "upper column"),
        (TransitionSetting::Paths, "paths"),
    ];

    /// The sampler's [`trihex::sampling::Request::transition`] (None: the table's).
    pub fn transition(self) -> Option<Transition> {
        match self {
            TransitionSetting::Table => None,
            TransitionSetting::Blend => Some(Transition::Blend),
            TransitionSetting::PerParent => Some(Transition::PerParent),
            TransitionSetting::Upper => Some(Transition::Upper),
            TransitionSetting::Paths => Some(Transition::Paths),
        }
    }

    /// The label of this choice.
    pub fn label(self) -> &'static str {
        TransitionSetting::ALL.iter().find(|(t, _)| *t == self).map_or("", |(_, l)| l)
    }
}

/// The export dialog's choices (the same as `trihex stipple`'s flags).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct ExportSettings {
    /// Page size as `trihex stipple --page` takes it (A4, Letter, 300x200mm, …).
    pub page: String,
    /// Orientation of a named page.
    pub orientation: PageOrientation,
    /// Margin on every side (mm).
    pub margin_mm: f64,
    /// Plotter paths instead of circles.
    pub plotter: bool,
    /// Pen width for plotter paths (mm).
    pub pen_mm: f64,
    /// PNG resolution (dots per inch).
    pub dpi: f64,
    /// The last file exported to, without extension rules (the dialog's path field).
    pub path: String,
    /// Which file kind the dialog writes.
    pub format: ExportFormat,
    /// SVG: also the tile borders, in a `%` layer plotter tools skip.
    pub tile_borders: bool,
    /// The level whose tile borders the SVG draws (0: the root).
    pub border_level: u32,
}

/// The file kinds of the export dialog.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ExportFormat {
    /// An SVG page (circles or plotter paths).
    Svg,
    /// A greyscale PNG of the page.
    Png,
    /// The dots as CSV in page millimetres.
    Csv,
}

impl ExportFormat {
    /// The file extension, without dot.
    pub fn extension(self) -> &'static str {
        match self {
            ExportFormat::Svg => "svg",
            ExportFormat::Png => "png",
            ExportFormat::Csv => "csv",
        }
    }
}

impl Default for ExportSettings {
    fn default() -> Self {
        ExportSettings {
            page: "A4".to_string(),
            orientation: PageOrientation::Auto,
            margin_mm: 10.0,
            plotter: false,
            pen_mm: 0.3,
            dpi: 300.0,
            path: "stipples.svg".to_string(),
            format: ExportFormat::Svg,
            tile_borders: false,
            border_level: 2,
        }
    }
}

impl ExportSettings {
    /// The page as chosen, turned to `domain`'s orientation when the orientation is
    /// [`PageOrientation::Auto`] (as `trihex stipple --orientation`); sizes given in mm stay as
    /// given. Errors name the size.
    pub fn page_for(&self, domain: Domain) -> Result<Page> {
        let page = Page::parse(&self.page, self.margin_mm)
            .with_context(|| format!("page {} with margin {} mm", self.page, self.margin_mm))?;
        let orientation = match self.orientation {
            PageOrientation::Auto => Orientation::Auto,
            PageOrientation::Portrait => Orientation::Portrait,
            PageOrientation::Landscape => Orientation::Landscape,
        };
        Ok(orient(page, &self.page, orientation, domain))
    }
}

/// Everything the user chooses.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Settings {
    /// The image.
    pub source: ImageSource,
    /// Luminance → density.
    pub mapping: DensityMapping,
    /// How many dots.
    pub amount: AmountSetting,
    /// The offset table's name (`lut_args::choices`) or a `.thl` path.
    pub table: String,
    /// How dots move between two columns of the table as the density rises.
    pub transition: TransitionSetting,
    /// The root seed.
    pub seed: u64,
    /// Dot look.
    pub dots: DotSettings,
    /// Overlays.
    pub overlays: OverlaySettings,
    /// Resample the visible area when zoomed in.
    pub resample_zoomed: bool,
    /// The deepest tiling level a dot may have (None: no limit; `Request::max_level`).
    pub max_level: Option<u32>,
    /// How far the canvas zooms in, as a multiple of the fitted view ([`MAX_ZOOM_RANGE`]).
    pub max_zoom: f64,
    /// Export dialog.
    pub export: ExportSettings,
    /// The spectrum panel is open.
    pub spectrum_open: bool,
    /// The tile inspector window is open.
    pub inspector_open: bool,
    /// The file path the presets section reads and writes.
    pub preset_path: String,
}

/// The app's starting mapping: steeper than the identity (`trihex stipple`'s default), so a
/// photograph's mid-tones separate on screen at the default dot count.
pub fn default_mapping() -> DensityMapping {
    DensityMapping { gamma: 1.8, contrast: 1.8, ..DensityMapping::default() }
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            source: ImageSource::Default,
            mapping: default_mapping(),
            amount: AmountSetting::Count(30_000),
            table: crate::cli::lut_args::default_name().to_string(),
            transition: TransitionSetting::Table,
            seed: 1,
            dots: DotSettings::default(),
            overlays: OverlaySettings::default(),
            resample_zoomed: true,
            max_level: None,
            max_zoom: DEFAULT_MAX_ZOOM,
            export: ExportSettings::default(),
            spectrum_open: false,
            inspector_open: false,
            preset_path: "trihex-preset.json".to_string(),
        }
    }
}

/// The luminance choices the window offers, with their labels.
pub const LUMINANCES: [(Luminance, &str); 2] =
    [(Luminance::Srgb, "sRGB (as stored)"), (Luminance::Linear, "linear light")];

impl Settings {
    /// Writes these settings as a pretty JSON preset (atomically: temporary file, then rename).
    pub fn save_preset(&self, path: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).context("encoding the preset")?;
        trihex::atomic_write::write_atomically(path, |w| {
            use std::io::Write;
            w.write_all(text.as_bytes())
        })
        .with_context(|| format!("preset {}", path.display()))?;
        Ok(())
    }

    /// Reads a preset written by [`Settings::save_preset`]; missing fields take their
    /// defaults. Errors name the file and the problem.
    pub fn load_preset(path: &Path) -> Result<Settings> {
        let text = std::fs::read_to_string(path).with_context(|| format!("preset {}", path.display()))?;
        let settings: Settings = serde_json::from_str(&text)
            .with_context(|| format!("preset {}: not a trihex preset", path.display()))?;
        settings.mapping.validate().with_context(|| format!("preset {}", path.display()))?;
        Ok(settings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_and_bad_files_are_named() {
        let dir = tempfile::tempdir().expect("temp dir");
        let path = dir.path().join("p.json");
        let mut s = Settings { seed: 7, ..Settings::default() };
        s.mapping.gamma = 2.5;
        s.dots.mode = SizeMode::Range;
        s.save_preset(&path).expect("saved");
        assert_eq!(Settings::load_preset(&path).expect("loaded"), s);
        // Older presets lack fields: they take defaults.
        std::fs::write(&path, r#"{"seed": 3}"#).unwrap();
        let partial = Settings::load_preset(&path).expect("partial preset");
        assert_eq!(partial.seed, 3);
        assert_eq!(partial.dots, DotSettings::default());
        std::fs::write(&path, "not json").unwrap();
        let e = format!("{:#}", Settings::load_preset(&path).unwrap_err());
        assert!(e.contains("p.json") && e.contains("not a trihex preset"), "{e}");
    }

    #[test]
    fn pages_turn_to_the_image() {
        let e = ExportSettings::default();
        let wide = Domain { width: 1.0, height: 0.5 };
        let tall = Domain { width: 0.5, height: 1.0 };
        let p = e.page_for(wide).unwrap();
        assert!(p.width_mm > p.height_mm);
        let p = e.page_for(tall).unwrap();
        assert!(p.width_mm < p.height_mm);
        let custom = ExportSettings { page: "300x200mm".into(), ..ExportSettings::default() };
        assert_eq!(custom.page_for(tall).unwrap().width_mm, 300.0);
        let bad = ExportSettings { page: "B77".into(), ..ExportSettings::default() };
        assert!(format!("{:#}", bad.page_for(tall).unwrap_err()).contains("B77"));
    }
}

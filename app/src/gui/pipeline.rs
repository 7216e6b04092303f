//! The stipple pipeline the worker runs: image → luminance → mapped density → sampling, each
//! stage cached by its inputs so that only what changed is recomputed (a gamma change maps
//! again but does not decode; a seed change samples again but does not map; a table is read
//! once per name).
//!
//! The same core calls as `trihex stipple` (`cli/stipple.rs`), so every picture the window shows
//! can be reproduced from the command line with the same flags.

use std::collections::HashMap;
use std::sync::Arc;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use rayon::prelude::*;
use trihex::DVec2;
use trihex::density::{
    Density, DensityMapping, ImageDensity, ImageLimits, Luminance, load_luminance, load_luminance_bytes,
};
use trihex::export::PageFit;
use trihex::sampling::{Amount, OffsetTable, Request, Sampler, Sampling, Threshold, Transition};
use trihex::tiling::{LibraryKey, Rect, RuleLibrary, library};

use super::settings::{AmountSetting, ExportSettings, ImageSource};
use crate::cli::lut_args;
use crate::default_image::DEFAULT_IMAGE;

/// The tiling the window samples with: the command line's default (λ = 37, trihexes, shuffled
/// borders), so `trihex stipple` without tiling flags reproduces it.
pub const TILING: LibraryKey = LibraryKey { lambda: 37, polyhex: 3, regular: false };

/// Bins of the luminance histogram.
pub const HISTOGRAM_BINS: usize = 64;

/// Longest side of the underlay texture (pixels); larger images are shown subsampled.
const UNDERLAY_MAX_SIDE: usize = 1024;

/// The rule library of [`TILING`].
pub fn tiling_library() -> Result<&'static RuleLibrary> {
    library(TILING).with_context(|| format!("rule library for {TILING}"))
}

/// A decoded image: luminance per pixel and its histogram.
pub struct Decoded {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Luminance Y ∈ [0, 1] per pixel, row 0 at the top.
    pub luminance: Vec<f32>,
    /// Pixel counts of Y in [`HISTOGRAM_BINS`] equal bins of [0, 1].
    pub histogram: Vec<u32>,
}

/// The mapped density of an image and its underlay picture.
pub struct Mapped {
    /// The density the sampler reads.
    pub density: Arc<ImageDensity>,
    /// The density as a grey picture (dark = dense), at most [`UNDERLAY_MAX_SIDE`] a side.
    pub underlay: Arc<egui::ColorImage>,
}

/// What one sampling asks for.
#[derive(Clone, Debug, PartialEq)]
pub struct SampleSpec {
    /// The image.
    pub source: ImageSource,
    /// Its mapping (validated by the worker before use).
    pub mapping: DensityMapping,
    /// Offset table name or path (`lut_args::resolve`).
    pub table: String,
    /// The transition between the table's columns (None: the table's own).
    pub transition: Option<Transition>,
    /// Root seed.
    pub seed: u64,
    /// Dots wanted over the whole image.
    pub amount: AmountSetting,
    /// The page, for [`AmountSetting::PerMm2`].
    pub page: ExportSettings,
    /// When zoomed: the visible region (min, max corners in domain units) and the explicit
    /// scale (samples per unit area per unit density) to sample it at.
    pub view: Option<ViewSpec>,
    /// Also sample the reference points (tile centroids, no table).
    pub reference: bool,
    /// The deepest level a dot may have (None: no limit).
    pub max_level: Option<u32>,
}

/// A zoomed view's resampling: the region and the scale.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ViewSpec {
    /// Lower-left corner (domain units).
    pub min: DVec2,
    /// Upper-right corner (domain units).
    pub max: DVec2,
    /// Samples per unit area per unit density (the sampler's s).
    pub scale: f64,
}

/// The result of one sampling.
pub struct Stipples {
    /// The image.
    pub source: ImageSource,
    /// The offset table's name.
    pub table: String,
    /// The transition between its columns the sampling used (the spec's, else the table's).
    pub transition: Transition,
    /// The sampling (positions in domain units, levels, ranks, the summary).
    pub sampling: Arc<Sampling>,
    /// The positions alone (domain units), shared with the spectrum panel.
    pub points: Arc<Vec<DVec2>>,
    /// Reference points (tile centroids) when asked for and a table is in use.
    pub reference: Option<Arc<Vec<DVec2>>>,
    /// The density sampled.
    pub density: Arc<ImageDensity>,
    /// The underlay picture of that density.
    pub underlay: Arc<egui::ColorImage>,
    /// The luminance histogram of the image.
    pub histogram: Arc<Vec<u32>>,
    /// The region sampled (None: the whole image).
    pub view: Option<ViewSpec>,
    /// Time the sampler took.
    pub sample_time: Duration,
    /// Smallest and largest level of the samples (0, 0 when empty).
    pub levels: (u8, u8),
}

/// The pipeline's caches, owned by the worker thread.
pub struct Pipeline {
    sampler: Sampler<'static>,
    library: &'static RuleLibrary,
    decoded: Option<((ImageSource, Luminance), Arc<Decoded>)>,
    mapped: Option<((ImageSource, String), Arc<Mapped>)>,
    tables: HashMap<String, Arc<dyn OffsetTable>>,
}

impl Pipeline {
    /// A pipeline on [`TILING`].
    pub fn new() -> Result<Pipeline> {
        let library = tiling_library()?;
        let sampler = Sampler::new(library).context("the sampler")?;
        Ok(Pipeline { sampler, library, decoded: None, mapped: None, tables: HashMap::new() })
    }

    /// The decoded image of `source` (cached by source and luminance formula).
    pub fn decoded(&mut self, source: &ImageSource, luminance: Luminance) -> Result<Arc<Decoded>> {
        let key = (source.clone(), luminance);
        if let Some((k, d)) = &self.decoded
            && *k == key
        {
            return Ok(d.clone());
        }
        let limits = ImageLimits::default();
        let (width, height, y) = match source {
            ImageSource::Default => load_luminance_bytes(DEFAULT_IMAGE, luminance, limits)
                .context("the embedded default image")?,
            ImageSource::File(path) => load_luminance(path, luminance, limits)
                .with_context(|| format!("image {}", path.display()))?,
        };
        let mut histogram = vec![0u32; HISTOGRAM_BINS];
        for &v in &y {
            let bin = ((v.clamp(0.0, 1.0) * HISTOGRAM_BINS as f32) as usize).min(HISTOGRAM_BINS - 1);
            histogram[bin] += 1;
        }
        let d = Arc::new(Decoded { width, height, luminance: y, histogram });
        self.decoded = Some((key, d.clone()));
        Ok(d)
    }

    /// The mapped density of `source` under `mapping` (cached by both).
    pub fn mapped(&mut self, source: &ImageSource, mapping: &DensityMapping) -> Result<Arc<Mapped>> {
        mapping.validate().context("density mapping")?;
        let key = (source.clone(), serde_json::to_string(mapping)?);
        if let Some((k, m)) = &self.mapped
            && *k == key
        {
            return Ok(m.clone());
        }
        let decoded = self.decoded(source, mapping.luminance)?;
        let density =
            ImageDensity::from_luminance(decoded.width, decoded.height, decoded.luminance.clone(), mapping)
                .with_context(|| format!("image {}", source.name()))?;
        let underlay = Arc::new(underlay(&density));
        let m = Arc::new(Mapped { density: Arc::new(density), underlay });
        self.mapped = Some((key, m.clone()));
        Ok(m)
    }

    /// The offset table `name` selects (read once, then cached; errors are not cached, so a
    /// table that becomes available is picked up on the next try).
    pub fn table(&mut self, name: &str) -> Result<Arc<dyn OffsetTable>> {
        if let Some(t) = self.tables.get(name) {
            return Ok(t.clone());
        }
        let table: Arc<dyn OffsetTable> = Arc::from(lut_args::resolve(name, self.library)?);
        self.tables.insert(name.to_string(), table.clone());
        Ok(table)
    }

    /// Runs one sampling (module docs). `stage` is told the name of each stage as it starts.
    pub fn sample(&mut self, spec: &SampleSpec, stage: &mut dyn FnMut(&str)) -> Result<Stipples> {
        stage("decoding the image");
        let decoded = self.decoded(&spec.source, spec.mapping.luminance)?;
        stage("mapping the density");
        let mapped = self.mapped(&spec.source, &spec.mapping)?;
        stage("reading the offset table");
        let table = self.table(&spec.table)?;
        let density = mapped.density.clone();
        let domain = density.domain();
        let (amount, region) = match spec.view {
            Some(v) => {
                let region = Rect::new(v.min, v.max).map_err(|e| anyhow::anyhow!("visible region: {e}"))?;
                (Amount::Scale(v.scale), Some(region))
            }
            None => (Amount::Count(count_for(spec, domain)?), None),
        };
        let request = Request {
            amount,
            region,
            threshold: Threshold::default(),
            transition: spec.transition,
            seed: spec.seed,
            max_level: spec.max_level,
        };
        stage("sampling");
        let start = Instant::now();
        let sampling = self.sampler.sample(&*density, &*table, &request).context("sampling")?;
        let sample_time = start.elapsed();
        let reference = if spec.reference && !lut_args::is_none(&spec.table) {
            stage("sampling the reference points");
            let none = self.table(lut_args::NONE)?;
            let r =
                self.sampler.sample(&*density, &*none, &request).context("sampling the reference points")?;
            Some(Arc::new(r.samples.iter().map(|s| s.position).collect()))
        } else {
            None
        };
        let points = Arc::new(sampling.samples.iter().map(|s| s.position).collect());
        let levels = sampling
            .samples
            .iter()
            .fold(None, |acc: Option<(u8, u8)>, s| {
                Some(acc.map_or((s.level, s.level), |(a, b)| (a.min(s.level), b.max(s.level))))
            })
            .unwrap_or((0, 0));
        Ok(Stipples {
            source: spec.source.clone(),
            table: spec.table.clone(),
            transition: request.transition_with(&*table),
            sampling: Arc::new(sampling),
            points,
            reference,
            density,
            underlay: mapped.underlay.clone(),
            histogram: Arc::new(decoded.histogram.clone()),
            view: spec.view,
            sample_time,
            levels,
        })
    }
}

/// The dot count `spec` asks for over `domain`: the count itself, or dots/mm² times the
/// image's area on the export page.
pub fn count_for(spec: &SampleSpec, domain: trihex::points::Domain) -> Result<usize> {
    let n = match spec.amount {
        AmountSetting::Count(n) => n,
        AmountSetting::PerMm2(d) => {
            let page = spec.page.page_for(domain)?;
            let fit = PageFit::new(domain, &page)?;
            let area_mm2 = domain.area() * fit.mm_per_unit().powi(2);
            (d * area_mm2).round() as usize
        }
    };
    crate::cli::output::check_point_count("dot count", n)?;
    Ok(n)
}

/// The density as a grey picture: white where it vanishes, ink where it is largest.
fn underlay(density: &ImageDensity) -> egui::ColorImage {
    let (w, h) = (density.width(), density.height());
    let step = w.max(h).div_ceil(UNDERLAY_MAX_SIDE).max(1);
    let (tw, th) = (w.div_ceil(step), h.div_ceil(step));
    let top = density.max_value();
    let domain = density.domain();
    let mut pixels = vec![egui::Color32::WHITE; tw * th];
    pixels.par_chunks_mut(tw).enumerate().for_each(|(row, line)| {
        for (col, px) in line.iter_mut().enumerate() {
            let p = domain.pixel_center((col * step).min(w - 1), (row * step).min(h - 1), w, h);
            let rel = if top > 0.0 { (density.value(p) / top).clamp(0.0, 1.0) } else { 0.0 };
            let v = (255.0 * (1.0 - rel)) as u8;
            *px = egui::Color32::from_rgb(v, v, v);
        }
    });
    egui::ColorImage::new([tw, th], pixels)
}

//! `trihex stipple`: an image stippled onto a page — adaptive sampling of the mapped image
//! (ALGORITHM.md §7) by the tile hierarchy, written as an SVG for print or pen plotters, and
//! optionally as a PNG and as CSV (APP.md "SVG export").
//!
//! Order of work: every flag and every output path is checked first (outputs: the folder
//! exists and accepts files), then the image is decoded and sampled, then the files are
//! written; if one of them fails, those already written are removed, so a failed run leaves
//! no file behind.

pub(crate) mod borders;
pub(crate) mod dot_size;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use trihex::DVec2;
use trihex::density::{Density, DensityMapping, ImageDensity, ImageLimits};
use trihex::export::{
    DotStyle, DotTag, Page, PageFit, PngOptions, SvgOptions, write_dots_csv, write_png, write_svg,
};
use trihex::points::Domain;
use trihex::sampling::{Amount, OffsetTable, Request, Sampler, Sampling, Threshold};

use self::dot_size::DotSize;
use super::density_args::{MappingArgs, load_image};
use super::lut_args;
use super::output::check_point_count;
use super::outputs::Outputs;
use super::tiling_args::TilingArgs;
use crate::default_image::{DEFAULT_IMAGE, DEFAULT_IMAGE_NAME};

/// Sides of the polygon each dot is drawn as in plotter mode.
pub(crate) const PLOTTER_SIDES: u32 = 8;

/// Smallest radius of a plotter dot's path (mm): at the SVG's 0.01 mm precision an 8-gon of
/// this radius is still a closed shape, not a cluster of equal points.
const MIN_PATH_MM: f64 = 0.05;

/// Largest pen width accepted (mm).
const MAX_PEN_MM: f64 = 5.0;

/// The word that selects the embedded image.
const DEFAULT_WORD: &str = "default";

/// Arguments of `trihex stipple`.
#[derive(clap::Args, Debug)]
#[command(after_help = "Dot size: without --dot-mm or --dot-range every dot gets the same radius, \
    0.5 × the half mean spacing of the dots at the image's densest point (a quarter of the \
    spacing there, about 20% ink), clamped to 0.05..1 mm. It deliberately does not follow the \
    local spacing: radii growing with the spacing would give light and dark regions the same \
    ink. --dot-range makes the dots of dark regions larger.")]
pub struct Args {
    /// The image to stipple (PNG, JPEG, … 8 or 16 bit), or the word `default` for the embedded
    /// photograph (chelsea.png, CC0); write `./default` for a file of that name.
    #[arg(value_name = "IMAGE")]
    image: PathBuf,
    /// About this many dots (the expected count of the sampler, which it meets within about
    /// 1% from 10⁴ dots on).
    #[arg(short = 'n', long = "count", value_name = "N", value_parser = super::count_arg::parse_count)]
    count: usize,
    /// The SVG page: Inkscape layer `1 stipples`, 1 user unit = 1 mm.
    #[arg(short = 'o', long = "output", value_name = "OUT.svg")]
    output: PathBuf,
    #[command(flatten)]
    mapping: MappingArgs,
    #[command(flatten)]
    tiling: TilingArgs,
    /// Offset table moving each dot from its tile's centroid: a shipped table (`blue`,
    /// Gaussian blue noise, or `step`, for the default tiling), `none` (tile centroids) or a
    /// table file (.thl) from `trihex bake`, baked for the same --lambda/--polyhex/--regular.
    /// The default is `blue` on the default tiling, `none` on any other.
    #[arg(long, value_name = "blue|step|none|FILE.thl")]
    lut: Option<String>,
    /// How a parent's dots move between two columns of the offset table as the density
    /// rises: `blend` (every parent at the same mix), `per-parent` (each parent passes on
    /// its own), `upper` or `paths` (each parent on its own path through the table's baked
    /// before/after sets; see docs/quality-sweep.md). Default: the one the table was baked for
    /// (`paths` for `blue`, `blend` for `step`, `none` and tables baked without a transition).
    #[arg(long, value_enum)]
    transition: Option<lut_args::TransitionArg>,
    /// Page size: A0–A6, Letter, Legal (turned to the image's orientation, see
    /// --orientation) or WIDTHxHEIGHT with a unit, mm, cm or in (e.g. 300x200mm, 11x8.5in; as
    /// given). The SVG is in mm whatever the unit.
    #[arg(long, value_name = "SIZE", default_value = "A4")]
    page: String,
    /// Orientation of a named page size: `auto` turns it to the image's (landscape for a
    /// wide image), `portrait` or `landscape` force it. A size with a unit (300x200mm) is used as given.
    #[arg(long, value_enum, default_value_t = Orientation::Auto)]
    orientation: Orientation,
    /// Margin on every side of the page (mm); the image is fitted, centred, inside it.
    #[arg(long, value_name = "MM", default_value_t = 10.0)]
    margin: f64,
    /// Every dot with this radius (mm).
    #[arg(long = "dot-mm", value_name = "R", conflicts_with = "dot_range")]
    dot_mm: Option<f64>,
    /// Radius from MIN (where the density vanishes) to MAX (the densest point), linear in the
    /// relative density value/max (mm).
    #[arg(long = "dot-range", value_names = ["MIN", "MAX"], num_args = 2)]
    dot_range: Option<Vec<f64>>,
    /// Pen-plotter paths: each dot a closed 8-gon traced by the pen's centre at radius
    /// R − pen/2 (at least 0.05 mm), so the inked dot has about radius R; in a short pen-up
    /// order (nearest neighbour + 2-opt), whose length is printed.
    #[arg(long)]
    plotter: bool,
    /// Pen width for --plotter (mm).
    #[arg(long = "pen-mm", value_name = "W", default_value_t = 0.3, requires = "plotter")]
    pen_mm: f64,
    /// Also render the page as a greyscale PNG (black ink on white).
    #[arg(long, value_name = "OUT.png")]
    png: Option<PathBuf>,
    /// Resolution of the PNG (dots per inch, 10 to 4800; at most 30000 pixels a side).
    #[arg(long, value_name = "D", default_value_t = 300.0, requires = "png")]
    dpi: f64,
    /// Also write the dots as CSV: x_mm,y_mm,radius_mm,level,rank in page millimetres from the
    /// top-left corner, y down (where the SVG draws them).
    #[arg(long, value_name = "OUT.csv")]
    csv: Option<PathBuf>,
    /// Seed choosing the root tile's shape (same seed, same dots).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Deepest tiling level a dot may have (1 or more; default: no limit). Below it the
    /// density saturates at λ dots per tile of the level above: the darkest areas get no
    /// denser, and the dot count falls short of --count there.
    #[arg(long, value_name = "L", value_parser = clap::value_parser!(u32).range(1..))]
    max_level: Option<u32>,
    /// Also draw the borders of the level-K tiles the dots came from (same tiling and seed),
    /// thin red outlines in an SVG layer `% tile borders (level K)` above the stipples, which
    /// plotter tools skip (not in the PNG or CSV). At most 200000 tiles over the image.
    #[arg(long = "tile-borders", value_name = "K")]
    tile_borders: Option<u32>,
}

/// The image to stipple and how messages name it.
struct Source {
    density: ImageDensity,
    name: String,
}

/// Loads `path`, or the embedded image for the word `default`.
fn load_source(path: &Path, mapping: &MappingArgs) -> Result<Source> {
    if path.as_os_str() == DEFAULT_WORD {
        let m = mapping.mapping()?;
        let density = ImageDensity::from_bytes(DEFAULT_IMAGE, &m, ImageLimits::default())
            .context("the embedded default image")?;
        return Ok(Source { density, name: DEFAULT_IMAGE_NAME.to_string() });
    }
    if !path.is_file() {
        let why = if path.exists() { "is not a file" } else { "does not exist" };
        bail!("image {}: {why}", path.display());
    }
    Ok(Source { density: load_image(path, mapping)?, name: path.display().to_string() })
}

/// The orientation of a named page.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Orientation {
    /// The image's orientation.
    Auto,
    /// Taller than wide.
    Portrait,
    /// Wider than tall.
    Landscape,
}

/// `page` (parsed from `text`) turned as `orientation` asks; sizes given in mm stay as given.
pub(crate) fn orient(page: Page, text: &str, orientation: Orientation, domain: Domain) -> Page {
    if Page::is_custom(text) {
        return page;
    }
    let landscape = match orientation {
        Orientation::Auto => domain.width > domain.height,
        Orientation::Portrait => false,
        Orientation::Landscape => true,
    };
    let (short, long) = (page.width_mm.min(page.height_mm), page.width_mm.max(page.height_mm));
    let (width_mm, height_mm) = if landscape { (long, short) } else { (short, long) };
    Page { width_mm, height_mm, ..page }
}

/// The radii the SVG draws and the radii of the ink on paper (mm), from the wanted radii:
/// equal without a pen; with a plotter pen of width `pen_mm`, the pen's centre runs on
/// R − pen/2 (at least [`MIN_PATH_MM`]) and the inked dot is that plus pen/2.
pub(crate) fn path_and_ink_radii(radii: Vec<f64>, pen_mm: Option<f64>) -> (Vec<f64>, Vec<f64>) {
    match pen_mm {
        Some(pen) => radii
            .iter()
            .map(|&r| {
                let path = (r - 0.5 * pen).max(MIN_PATH_MM);
                (path, path + 0.5 * pen)
            })
            .unzip(),
        None => (radii.clone(), radii),
    }
}

/// Runs `trihex stipple`.
pub fn run(args: &Args) -> Result<()> {
    // 1. Every flag and output, before any costly work.
    check_point_count("-n", args.count)?;
    let mapping = args.mapping.mapping()?;
    let page = Page::parse(&args.page, args.margin)
        .with_context(|| format!("--page {} --margin {}", args.page, args.margin))?;
    let dot_size = DotSize::from_flags(args.dot_mm, args.dot_range.as_deref())?;
    if args.plotter && !(args.pen_mm.is_finite() && args.pen_mm > 0.0 && args.pen_mm <= MAX_PEN_MM) {
        bail!("--pen-mm {}: the pen width must be in (0, {MAX_PEN_MM}] mm", args.pen_mm);
    }
    if args.png.is_some() {
        PngOptions { page, domain: Domain::UNIT, dpi: args.dpi }
            .size_px()
            .with_context(|| format!("--png at --dpi {} on {}", args.dpi, args.page))?;
    }
    let mut files = vec![("-o", args.output.clone())];
    files.extend(args.png.clone().map(|p| ("--png", p)));
    files.extend(args.csv.clone().map(|p| ("--csv", p)));
    let lib = args.tiling.library()?;
    let lut = lut_args::chosen(args.lut.as_deref(), lib);
    let offsets = lut_args::resolve(&lut, lib)?;
    if let Some(k) = args.tile_borders {
        lib.subdivision().check_level(k).with_context(|| format!("--tile-borders {k}"))?;
    }
    let mut outputs = Outputs::check(files)?;

    // 2. The image and its sampling.
    let source = load_source(&args.image, &args.mapping)?;
    let sampler = Sampler::new(lib)?;
    let request = Request {
        amount: Amount::Count(args.count),
        region: None,
        threshold: Threshold::default(),
        transition: args.transition.map(lut_args::TransitionArg::transition),
        seed: args.seed,
        max_level: args.max_level,
    };
    let sampling = sampler.sample(&source.density, offsets.as_ref(), &request).context("sampling")?;
    let domain = source.density.domain();
    let page = orient(page, &args.page, args.orientation, domain);
    let fit = PageFit::new(domain, &page)?;
    let points: Vec<DVec2> = sampling.samples.iter().map(|s| s.position).collect();
    let radii = dot_size.radii(&sampling, &source.density, fit.mm_per_unit());
    let (path_radii, ink_radii) = path_and_ink_radii(radii, args.plotter.then_some(args.pen_mm));
    let mut size_text = dot_size.describe(&sampling, fit.mm_per_unit());
    if args.plotter && !ink_radii.is_empty() {
        let (lo, hi) = ink_radii.iter().fold((f64::INFINITY, 0f64), |(lo, hi), &r| (lo.min(r), hi.max(r)));
        size_text.push_str(&format!(", inked {lo:.3}..{hi:.3} mm with the {} mm pen", args.pen_mm));
    }

    // 3. The files.
    let style = if args.plotter { DotStyle::Plotter { sides: PLOTTER_SIDES } } else { DotStyle::Circle };
    let metadata =
        metadata(args, (&lut, offsets.as_ref()), &source, &mapping, &sampling, &request, &page, &size_text)?;
    let borders = match args.tile_borders {
        Some(k) => Some(
            borders::border_layer(lib, args.seed, k, domain)
                .with_context(|| format!("--tile-borders {k}"))?,
        ),
        None => None,
    };
    let svg_options = SvgOptions {
        page,
        domain,
        style,
        colour: "black".to_string(),
        pen_mm: args.pen_mm,
        metadata,
        borders,
    };
    let report = outputs.write("-o", |p| Ok(write_svg(p, &points, &path_radii, &svg_options)?))?;
    let mut png_size = None;
    if outputs.path("--png").is_some() {
        let options = PngOptions { page, domain, dpi: args.dpi };
        let r = outputs.write("--png", |p| Ok(write_png(p, &points, &ink_radii, &options)?))?;
        png_size = Some((r.width_px, r.height_px));
    }
    if outputs.path("--csv").is_some() {
        let tags: Vec<DotTag> =
            sampling.samples.iter().map(|s| DotTag { level: s.level, rank: s.rank }).collect();
        outputs.write("--csv", |p| Ok(write_dots_csv(p, &points, &ink_radii, &tags, &page, domain)?))?;
    }

    // 4. The summary line.
    let files: Vec<String> = outputs
        .written()
        .iter()
        .map(|p| match (png_size, args.png.as_deref() == Some(p.as_path())) {
            (Some((w, h)), true) => format!("{} ({w}×{h} px)", p.display()),
            _ => p.display().to_string(),
        })
        .collect();
    let travel = if args.plotter {
        format!("pen-up {:.1} mm (input order {:.1} mm)", report.pen_up_mm, report.pen_up_input_order_mm)
    } else {
        format!("travel {:.1} mm in input order", report.pen_up_input_order_mm)
    };
    let travel = match args.tile_borders {
        Some(k) => format!("{travel}, {} level-{k} tile borders", report.borders),
        None => travel,
    };
    if points.is_empty() {
        eprintln!(
            "trihex: warning: 0 dots: the mapped image has no density anywhere (an all-white image? \
             try --invert, --white or --brightness); the SVG layer is empty"
        );
        println!("stipple: 0 dots (expected 0); wrote {}", files.join(", "));
    } else {
        println!(
            "stipple: {} dots (expected {:.1}), radius {size_text}, {travel}; wrote {}",
            points.len(),
            sampling.summary.expected,
            files.join(", ")
        );
    }
    Ok(())
}

/// The generator's parameters for the SVG's metadata comment (`key: value` lines).
#[allow(clippy::too_many_arguments)]
fn metadata(
    args: &Args,
    (lut, offsets): (&str, &dyn OffsetTable),
    source: &Source,
    mapping: &DensityMapping,
    sampling: &Sampling,
    request: &Request,
    page: &Page,
    size_text: &str,
) -> Result<Vec<(String, String)>> {
    let mut metadata = vec![
        ("generator", format!("trihex {} stipple", env!("CARGO_PKG_VERSION"))),
        ("image", format!("{} ({}×{} px)", source.name, source.density.width(), source.density.height())),
        (
            "count",
            format!(
                "{} requested, {} dots, {:.1} expected",
                args.count,
                sampling.samples.len(),
                sampling.summary.expected
            ),
        ),
        ("mapping", serde_json::to_string(mapping)?),
        ("seed", args.seed.to_string()),
        ("max level", args.max_level.map_or_else(|| "none".to_string(), |l| l.to_string())),
        (
            "tile borders",
            args.tile_borders
                .map_or_else(|| "none".to_string(), |k| format!("level {k}, layer % (not plotted)")),
        ),
        (
            "tiling",
            format!(
                "lambda {} (λ), polyhex m {}, {}",
                args.tiling.lambda,
                args.tiling.polyhex,
                if args.tiling.regular { "regular" } else { "shuffled borders" }
            ),
        ),
        ("table", lut_args::describe(lut)),
        ("threshold", format!("{:?}", request.threshold)),
        ("transition", format!("{:?}", request.transition_with(offsets))),
        ("dot radius", size_text.to_string()),
        (
            "page",
            format!(
                "{} = {} × {} mm, margin {} mm",
                args.page, page.width_mm, page.height_mm, page.margin_mm
            ),
        ),
    ];
    if args.plotter {
        metadata.push((
            "plotter",
            format!("{PLOTTER_SIDES}-gon paths, pen {} mm, nearest-neighbour + 2-opt order", args.pen_mm),
        ));
    }
    Ok(metadata.into_iter().map(|(k, v)| (k.to_string(), v)).collect())
}

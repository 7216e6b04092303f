//! The density flags shared by `sample` and `stipple`: the source (an image or a procedural
//! function) and the mapping from luminance to density (APP.md "density mapping").

use std::path::Path;

use anyhow::{Context, Result};
use clap::ValueEnum;
use trihex::density::{DensityMapping, ImageDensity, ImageLimits, Luminance, Procedural};

/// How luminance is computed from RGB.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum LuminanceArg {
    /// Rec. 709 weights on the sRGB-encoded values (perceived brightness as stored).
    Srgb,
    /// Rec. 709 weights on linear-light values (decoded sRGB).
    Linear,
}

/// The mapping flags (defaults: the identity, darker is denser).
#[derive(clap::Args, Debug, Clone)]
pub struct MappingArgs {
    /// Luminance at or below which a pixel is black (0..1).
    #[arg(long, value_name = "Y", default_value_t = 0.0, allow_negative_numbers = true)]
    pub black: f64,
    /// Luminance at or above which a pixel is white (black..1).
    #[arg(long, value_name = "Y", default_value_t = 1.0, allow_negative_numbers = true)]
    pub white: f64,
    /// Added to the tone after contrast (−1..1; positive: lighter, fewer dots).
    #[arg(long, value_name = "B", default_value_t = 0.0, allow_negative_numbers = true)]
    pub brightness: f64,
    /// Slope around mid-grey (1: unchanged; 0..100).
    #[arg(long, value_name = "C", default_value_t = 1.0, allow_negative_numbers = true)]
    pub contrast: f64,
    /// Exponent on the density (1: linear; > 1: fewer dots in light areas).
    #[arg(long, value_name = "G", default_value_t = 1.0, allow_negative_numbers = true)]
    pub gamma: f64,
    /// Brighter is denser (for white dots on black).
    #[arg(long)]
    pub invert: bool,
    /// Gaussian blur of the luminance before mapping, σ in image pixels.
    #[arg(long = "blur-px", value_name = "SIGMA", default_value_t = 0.0, allow_negative_numbers = true)]
    pub blur_px: f64,
    /// How luminance is computed.
    #[arg(long, value_enum, default_value_t = LuminanceArg::Srgb)]
    pub luminance: LuminanceArg,
}

impl MappingArgs {
    /// The mapping, validated (the error names the flag's parameter and its range).
    pub fn mapping(&self) -> Result<DensityMapping> {
        let m = DensityMapping {
            black: self.black,
            white: self.white,
            brightness: self.brightness,
            contrast: self.contrast,
            gamma: self.gamma,
            invert: self.invert,
            blur_px: self.blur_px,
            luminance: match self.luminance {
                LuminanceArg::Srgb => Luminance::Srgb,
                LuminanceArg::Linear => Luminance::Linear,
            },
        };
        m.validate()?;
        Ok(m)
    }
}

/// Loads `path` as a mapped image density (decoder limits: [`ImageLimits::default`]).
pub fn load_image(path: &Path, mapping: &MappingArgs) -> Result<ImageDensity> {
    let m = mapping.mapping()?;
    ImageDensity::load(path, &m, ImageLimits::default())
        .with_context(|| format!("density image {}", path.display()))
}

/// Parses a `--density-fn` text ([`Procedural::parse`] validates it).
pub fn procedural(text: &str) -> Result<Procedural> {
    Ok(Procedural::parse(text)?)
}

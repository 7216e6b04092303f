//! The error of every export format (SVG, PNG, CSV): what the user asked for that cannot be
//! drawn, or an I/O failure. Each variant names the offending value.

/// Errors of the exports, naming the offending value.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    /// A page size that is not `A0`–`A6`, `Letter`, `Legal` or `WxH` in mm, cm or in.
    #[error(
        "page {0:?} is not A0–A6, Letter, Legal or WIDTHxHEIGHT in mm, cm or in (e.g. 300x200mm, 11x8.5in)"
    )]
    BadPage(String),
    /// A page, margin or dot size that is not finite and positive, or margins that leave no
    /// room.
    #[error("{what} = {value} mm is not usable ({why})")]
    BadSize {
        /// The parameter.
        what: &'static str,
        /// Its value (mm).
        value: f64,
        /// Why.
        why: &'static str,
    },
    /// A domain that is not finite and positive (it cannot be fitted into a page).
    #[error("domain {width} × {height} cannot be fitted into a page (sides must be finite and positive)")]
    BadDomain {
        /// Width, domain units.
        width: f64,
        /// Height, domain units.
        height: f64,
    },
    /// A raster parameter (resolution, pixel size) out of its range.
    #[error("{what} = {value} is not usable ({why})")]
    BadRaster {
        /// The parameter, with its unit (e.g. "PNG resolution (dpi)").
        what: &'static str,
        /// Its value.
        value: f64,
        /// Why, with the accepted range.
        why: String,
    },
    /// A dot that is not finite.
    #[error("dot {index} at ({x}, {y}) with radius {r} is not finite")]
    BadDot {
        /// Its index.
        index: usize,
        /// x.
        x: f64,
        /// y.
        y: f64,
        /// radius (mm).
        r: f64,
    },
    /// A tile-border corner that is not finite.
    #[error("tile border {index} has a corner at ({x}, {y}) that is not finite")]
    BadBorder {
        /// The border's index.
        index: usize,
        /// x (domain units).
        x: f64,
        /// y (domain units).
        y: f64,
    },
    /// Writing failed.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

//! Export of stipples, one format a module, on one page geometry:
//!
//! - [`page`]: the [`Page`] in mm and the [`PageFit`] of a domain (y up) onto it (y down);
//! - [`svg`]: SVG pages for print and pen plotters, with the plotter ordering of [`order`];
//! - [`png`]: anti-aliased greyscale PNG renderings of the same page at a chosen resolution;
//! - [`csv`]: the dots as CSV in page millimetres;
//! - [`error`]: the [`ExportError`] they share.

pub mod csv;
pub mod error;
pub mod order;
pub mod page;
pub mod png;
pub mod svg;

pub use csv::{CSV_HEADER, DotTag, write_dots_csv};
pub use error::ExportError;
pub use order::{plotter_order, travel};
pub use page::{Page, PageFit};
pub use png::{PngOptions, PngReport, render_png, write_png};
pub use svg::{BorderLayer, DotStyle, SvgOptions, SvgReport, write_svg};

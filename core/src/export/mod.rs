//! Export of stipples: SVG pages for print and pen plotters ([`svg`]) and the plotter
//! ordering they use ([`order`]).

pub mod order;
pub mod svg;

pub use order::{plotter_order, travel};
pub use svg::{DotStyle, ExportError, Page, SvgOptions, SvgReport, write_svg};

//! PNG plots of radial spectra (plotters, bitmap backend, embedded font).

use std::path::Path;
use std::sync::Once;

use anyhow::{Context, Result};
use plotters::prelude::*;
use plotters::style::FontStyle;
use trihex::spectrum::RadialCurve;

/// Plot size in pixels.
const SIZE: (u32, u32) = (1000, 800);
/// Family name under which the embedded font is registered with plotters.
const FONT: &str = "sans-serif";

/// Registers the embedded font once (plotters' ab_glyph backend has no system font lookup).
fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped with egui's default fonts.
        let _ = plotters::style::register_font(FONT, FontStyle::Normal, epaint_default_fonts::UBUNTU_LIGHT);
    });
}

/// Colours for the reference curves, in order.
const REF_COLOURS: [RGBColor; 6] = [
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(23, 190, 207),
];

/// Draws radial power (top) and anisotropy (bottom) of `curve` with `refs` overlaid, against
/// f/√N, and writes a PNG at `path` (through a temporary file).
pub fn radial_png(path: &Path, title: &str, curve: &RadialCurve, refs: &[RadialCurve]) -> Result<()> {
    register_font();
    let (w, h) = SIZE;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let (top, bottom) = root.split_vertically(h * 3 / 5);
        let fmax = curve.f_over_sqrt_n.last().copied().unwrap_or(1.0) + 0.1;
        let finite_max =
            |c: &RadialCurve| c.power.iter().copied().filter(|v| v.is_finite()).fold(0.0, f64::max);
        let pmax = refs.iter().map(finite_max).fold(finite_max(curve), f64::max).clamp(1.5, 100.0) * 1.08;
        let mut power = ChartBuilder::on(&top)
            .caption(format!("Radial power spectrum: {title}"), (FONT, 22))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..fmax, 0.0..pmax)?;
        power
            .configure_mesh()
            .x_desc("f / √N")
            .y_desc("power (white noise = 1)")
            .label_style((FONT, 15))
            .draw()?;
        let aniso_vals = std::iter::once(curve).chain(refs).flat_map(|c| c.anisotropy_db.iter().copied());
        let (amin, amax) = aniso_vals
            .filter(|v| v.is_finite())
            .fold((-10.0f64, 5.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
        let mut aniso = ChartBuilder::on(&bottom)
            .caption("Anisotropy", (FONT, 18))
            .margin(12)
            .x_label_area_size(36)
            .y_label_area_size(56)
            .build_cartesian_2d(0.0..fmax, (amin.max(-40.0) - 1.0)..(amax.min(40.0) + 1.0))?;
        aniso.configure_mesh().x_desc("f / √N").y_desc("dB").label_style((FONT, 15)).draw()?;

        let series = |c: &RadialCurve, values: &[f64]| -> Vec<(f64, f64)> {
            c.f_over_sqrt_n
                .iter()
                .zip(values)
                .filter(|(f, v)| f.is_finite() && v.is_finite())
                .map(|(f, v)| (*f, *v))
                .collect()
        };
        for (i, r) in refs.iter().enumerate() {
            let colour = REF_COLOURS[i % REF_COLOURS.len()];
            power
                .draw_series(LineSeries::new(series(r, &r.power), colour.stroke_width(2)))?
                .label(r.label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2)));
            aniso.draw_series(LineSeries::new(series(r, &r.anisotropy_db), colour.stroke_width(2)))?;
        }
        power
            .draw_series(LineSeries::new(series(curve, &curve.power), BLACK.stroke_width(2)))?
            .label(curve.label.clone())
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        aniso.draw_series(LineSeries::new(series(curve, &curve.anisotropy_db), BLACK.stroke_width(2)))?;
        power
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()?;
        root.present()?;
    }
    write_png(path, (w, h), buf)
}

/// Encodes an RGB buffer of `size` pixels as PNG and writes it at `path` (through a temporary
/// file): the last step of every plot here.
fn write_png(path: &Path, (w, h): (u32, u32), buf: Vec<u8>) -> Result<()> {
    let img = image::RgbImage::from_raw(w, h, buf).context("plot buffer has the wrong size")?;
    let mut encoded = Vec::new();
    img.write_to(&mut std::io::Cursor::new(&mut encoded), image::ImageFormat::Png)?;
    trihex::atomic_write::write_atomically(path, |f| std::io::Write::write_all(f, &encoded))?;
    Ok(())
}

/// Size of the 2D amplitude plot in pixels.
const SIZE_2D: (u32, u32) = (900, 900);

/// A 2D plot of the Hann-tapered amplitude (supplement Fig. 8 style): log₁₀ amplitude from
/// 10⁻³ (black) to 1 = DC (white) against (kx, ky)/√N, the shell k_lo < |k| ≤ k_hi drawn as two
/// blue rings, each peak of `peaks` circled in red. Written as a PNG at `path` (through a
/// temporary file).
pub fn amplitude_png(
    path: &Path,
    title: &str,
    map: &trihex::spectrum::AmplitudeMap,
    peaks: &[trihex::spectrum::PeakAmplitude],
    shell: (f64, f64),
) -> Result<()> {
    register_font();
    let (w, h) = SIZE_2D;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    let sqrt_n = map.n().max(1.0).sqrt();
    let f = map.kmax() as f64 / 2.0 / sqrt_n;
    let chart_on = |buf: &mut Vec<u8>,
                    draw: &mut dyn FnMut(&mut ChartContext<'_, BitMapBackend<'_>, _>) -> Result<()>|
     -> Result<(std::ops::Range<i32>, std::ops::Range<i32>)> {
        let root = BitMapBackend::with_buffer(buf, SIZE_2D).into_drawing_area();
        let mut chart = ChartBuilder::on(&root)
            .caption(title, (FONT, 20))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(-f..f, -f..f)?;
        draw(&mut chart)?;
        let range = chart.plotting_area().get_pixel_range();
        root.present()?;
        Ok(range)
    };
    // Axes first, then the image under the plotting area, then the marks on top.
    let (xr, yr) = chart_on(&mut buf, &mut |chart| {
        chart
            .configure_mesh()
            .disable_mesh()
            .x_desc("kx / √N")
            .y_desc("ky / √N")
            .label_style((FONT, 14))
            .draw()?;
        Ok(())
    })?;
    let (pw, ph) = ((xr.end - xr.start).max(1), (yr.end - yr.start).max(1));
    for py in yr.clone() {
        for px in xr.clone() {
            // Pixel centre → k in grid index units (m = 2k), y up.
            let kx = (f64::from(px - xr.start) + 0.5) / f64::from(pw) * 2.0 * f - f;
            let ky = f - (f64::from(py - yr.start) + 0.5) / f64::from(ph) * 2.0 * f;
            let (mx, my) = ((2.0 * kx * sqrt_n).round() as i64, (2.0 * ky * sqrt_n).round() as i64);
            let v = match map.get(mx, my) {
                Some(a) if a > 0.0 => ((a.log10() + 3.0) / 3.0).clamp(0.0, 1.0),
                Some(_) => 0.0,
                None => continue,
            };
            let g = (v * 255.0).round() as u8;
            let i = ((py as u32 * w + px as u32) * 3) as usize;
            if i + 2 < buf.len() {
                buf[i..i + 3].copy_from_slice(&[g, g, g]);
            }
        }
    }
    chart_on(&mut buf, &mut |chart| {
        let ring = |r: f64| {
            PathElement::new(
                (0..=180)
                    .map(|i| {
                        let t = f64::from(i) / 180.0 * std::f64::consts::TAU;
                        (r * t.cos(), r * t.sin())
                    })
                    .collect::<Vec<_>>(),
                RGBColor(60, 120, 255).stroke_width(1),
            )
        };
        chart.draw_series([ring(shell.0 / sqrt_n), ring(shell.1 / sqrt_n)])?;
        let red = RGBColor(230, 30, 30);
        // Each peak and its mirror image −k.
        chart.draw_series(peaks.iter().flat_map(|p| {
            let (x, y) = (p.k.x / sqrt_n, p.k.y / sqrt_n);
            [Circle::new((x, y), 9, red.stroke_width(2)), Circle::new((-x, -y), 9, red.stroke_width(2))]
        }))?;
        Ok(())
    })?;
    write_png(path, (w, h), buf)
}

/// Size of the quality-sweep plot in pixels.
const SIZE_QUALITY: (u32, u32) = (1400, 1200);

/// One panel of [`quality_png`]: a figure of the rows, its target line, whether it is drawn on
/// a log scale.
struct QualityPanel {
    title: &'static str,
    value: fn(&trihex::lut::sweep::SweepRow) -> Option<f64>,
    log: bool,
}

/// Plots a quality sweep (`trihex quality`): six panels against N (log axis) or ρ (`by_rho`),
/// the table `name` in black, `none` in grey, each target as a red line (the 2D peak's is 1.3×
/// the GBN optimizer's own, scaled as 1/√N), written as a PNG at `path` (through a temporary
/// file).
pub fn quality_png(
    path: &Path,
    title: &str,
    rows: &[trihex::lut::sweep::SweepRow],
    name: &str,
    reference: &trihex::lut::sweep::GbnReference,
    targets: &trihex::lut::sweep::BlueTargets,
    by_rho: bool,
) -> Result<()> {
    use trihex::lut::sweep::SweepRow;
    register_font();
    let (w, h) = SIZE_QUALITY;
    let mut buf = vec![255u8; (w * h * 3) as usize];
    // By ρ, the x of a row is its count over the first count's (ρ = 1 at the sweep's level),
    // so ρ = λ stays λ rather than 1 of the level below.
    let first = rows.iter().map(|r| r.n_requested).min().unwrap_or(1).max(1) as f64;
    let x_of = |r: &SweepRow| if by_rho { r.n_requested as f64 / first } else { r.n_requested as f64 };
    let panels = [
        QualityPanel { title: "P_low (f < 0.5√N)", value: |r| Some(r.p_low), log: true },
        QualityPanel { title: "radial peak", value: |r| Some(r.peak), log: false },
        QualityPanel {
            title: "nearest neighbour / d_max: p1 (solid), min (dashed)",
            value: |r| Some(r.nn_p1),
            log: false,
        },
        QualityPanel { title: "largest 2D peak |F|/N", value: |r| Some(r.peak_2d), log: true },
        QualityPanel {
            title: "largest 2D peak off the ring",
            value: |r| Some(r.peak_2d_off_ring),
            log: true,
        },
        QualityPanel { title: "mean anisotropy (dB, N ≥ 10⁵)", value: |r| r.aniso_mean_db, log: false },
    ];
    {
        let root = BitMapBackend::with_buffer(&mut buf, SIZE_QUALITY).into_drawing_area();
        root.fill(&WHITE)?;
        let root = root.titled(
            &format!("Quality sweep: {title} (black: the table, grey: none, red: targets)"),
            (FONT, 22),
        )?;
        let areas = root.split_evenly((3, 2));
        let xs: Vec<f64> = rows.iter().map(x_of).collect();
        let (x0, x1) = xs.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| (a.min(x), b.max(x)));
        let (x0, x1) = if x0 < x1 { (x0, x1) } else { (x0 * 0.9, x0 * 1.1 + 1.0) };
        let grey = RGBColor(150, 150, 150);
        let red = RGBColor(214, 39, 40);
        for (i, (panel, area)) in panels.iter().zip(areas.iter()).enumerate() {
            // A log panel draws log10 of its values on a linear axis (ticks in between decades),
            // labelled with the values themselves.
            let y_of = |v: f64| if panel.log { v.log10() } else { v };
            let series = |table: &str, value: fn(&SweepRow) -> Option<f64>| -> Vec<(f64, f64)> {
                let drawable = |v: &f64| v.is_finite() && (!panel.log || *v > 0.0);
                rows.iter()
                    .filter(|r| r.table == table)
                    .filter_map(|r| value(r).filter(drawable).map(|v| (x_of(r), y_of(v))))
                    .collect()
            };
            let mine = series(name, panel.value);
            let none = if name == "none" { Vec::new() } else { series("none", panel.value) };
            let flat = |v: f64| vec![(x0, y_of(v)), (x1, y_of(v))];
            let target: Vec<(f64, f64)> = match i {
                0 => flat(targets.p_low_max),
                1 => flat(targets.peak_min),
                2 => flat(targets.nn_p1_min),
                3 => rows
                    .iter()
                    .filter(|r| r.table == name)
                    .map(|r| (x_of(r), y_of(targets.peak_2d_ratio_max * reference.peak_2d_at(r.n))))
                    .collect(),
                4 => flat(targets.off_ring_max),
                _ => flat(targets.aniso_max_db),
            };
            let mins = if i == 2 { series(name, |r| Some(r.nn_min)) } else { Vec::new() };
            let all = mine.iter().chain(&none).chain(&target).chain(&mins).map(|p| p.1);
            let (lo, hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
            let (lo, hi) = if lo.is_finite() && hi > lo { (lo, hi) } else { (0.0, 1.0) };
            let pad = 0.06 * (hi - lo);
            let mut chart = ChartBuilder::on(area);
            chart.caption(panel.title, (FONT, 18)).margin(10).x_label_area_size(34).y_label_area_size(60);
            let x_desc = if by_rho { "ρ (samples per parent tile)" } else { "N" };
            let log = panel.log;
            macro_rules! draw {
                ($chart:expr) => {{
                    let mut c = $chart;
                    c.configure_mesh()
                        .x_desc(x_desc)
                        .x_labels(8)
                        .y_labels(8)
                        .x_label_formatter(&|x: &f64| short_number(*x))
                        .y_label_formatter(&|y: &f64| short_number(if log { 10f64.powf(*y) } else { *y }))
                        .label_style((FONT, 13))
                        .draw()?;
                    c.draw_series(LineSeries::new(target.clone(), red.stroke_width(2)))?;
                    if !none.is_empty() {
                        c.draw_series(LineSeries::new(none.clone(), grey.stroke_width(2)))?;
                    }
                    c.draw_series(LineSeries::new(mine.clone(), BLACK.stroke_width(2)))?;
                    c.draw_series(mine.iter().map(|&p| Circle::new(p, 2, BLACK.filled())))?;
                    if !mins.is_empty() {
                        c.draw_series(DashedLineSeries::new(mins.clone(), 6, 4, BLACK.stroke_width(1)))?;
                        c.draw_series(LineSeries::new(flat(targets.nn_min_min), red.stroke_width(1)))?;
                    }
                }};
            }
            if by_rho {
                draw!(chart.build_cartesian_2d(x0..x1, (lo - pad)..(hi + pad))?)
            } else {
                draw!(chart.build_cartesian_2d((x0..x1).log_scale(), (lo - pad)..(hi + pad))?)
            }
        }
        root.present()?;
    }
    write_png(path, (w, h), buf)
}

/// A tick label of at most three significant digits: `2e5` rather than `200000.0`, `0.03`
/// rather than `0.030000000000000002`.
fn short_number(v: f64) -> String {
    let a = v.abs();
    if a >= 1e4 {
        let e = a.log10().floor() as i32;
        let m = v / 10f64.powi(e);
        if (m - m.round()).abs() < 0.05 { format!("{}e{e}", m.round()) } else { format!("{m:.1}e{e}") }
    } else if a >= 10.0 || a == 0.0 {
        format!("{v:.0}")
    } else {
        let digits = (2 - a.log10().floor() as i32).clamp(0, 6) as usize;
        let s = format!("{v:.digits$}");
        if s.contains('.') { s.trim_end_matches('0').trim_end_matches('.').to_string() } else { s }
    }
}

//! SVG plots: a profile against the exact answer at several times, error against time, and the
//! work-precision diagram of a sweep (error against wall time, log-log). Text is laid out with the font bundled
//! in `assets/fonts/`, so no font has to be installed.

use super::profile::Binned;
use plotters::prelude::*;
use std::path::Path;

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");

/// Registers the DejaVu Sans bundled in `assets/fonts/` as plotters' `sans-serif`, once: every
/// plot and picture lays out its text with it, so no system font is needed.
pub fn register_font() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType font shipped with the crate; a failure would only lose text.
        let _ = plotters::style::register_font("sans-serif", plotters::style::FontStyle::Normal, FONT);
    });
}

/// The series (and phase) colours, and their names for legends written as text.
pub(super) const COLOUR_NAMES: [&str; 6] = ["blue", "orange", "green", "red", "purple", "brown"];

/// See [`COLOUR_NAMES`].
pub(super) const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn finite_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { lo.abs().max(1e-30) * 0.1 };
    (lo - pad, hi + pad)
}

/// A tick label: three significant digits, and exactly 0 for a value that is zero up to the
/// round-off of the axis range (no `-1.36e-20` at the origin).
pub fn tick(v: f64, span: f64) -> String {
    if v == 0.0 || v.abs() < 1e-9 * span.abs() {
        return "0".to_string();
    }
    let a = v.abs();
    if (1e-2..1e4).contains(&a) {
        let digits = (2 - a.log10().floor() as i32).max(0) as usize;
        let t = format!("{v:.digits$}");
        if t.contains('.') {
            t.trim_end_matches('0').trim_end_matches('.').to_string()
        } else {
            t
        }
    } else {
        format!("{v:.2e}")
    }
}

/// A log-axis tick label: powers of ten as `1e-3`, others with two significant digits.
fn log_tick(v: f64) -> String {
    let e = v.log10();
    if (e - e.round()).abs() < 1e-6 {
        format!("1e{}", e.round() as i32)
    } else {
        format!("{v:.1e}")
    }
}

/// Profile means (markers) and exact values (lines) at up to six of the given times; `y_scale`
/// converts the axis coordinate (m) into the unit of `axis_label`.
pub fn profiles(
    path: &Path,
    title: &str,
    quantity_label: &str,
    axis_label: &str,
    y_scale: f64,
    series: &[Binned],
) -> Result<(), String> {
    register_font();
    let pick: Vec<&Binned> = if series.len() <= 6 {
        series.iter().collect()
    } else {
        (0..6).map(|k| &series[(k * (series.len() - 1)) / 5]).collect()
    };
    let (xlo, xhi) =
        finite_range(pick.iter().flat_map(|b| b.mean.iter().copied().chain(b.exact.iter().flatten().copied())));
    let (ylo, yhi) = finite_range(pick.iter().flat_map(|b| b.centre.iter().map(|c| c * y_scale)));
    let root = SVGBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(xlo..xhi, ylo..yhi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(quantity_label)
        .y_desc(axis_label)
        .x_label_formatter(&|v| tick(*v, xhi - xlo))
        .y_label_formatter(&|v| tick(*v, yhi - ylo))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, b) in pick.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        if let Some(ex) = &b.exact {
            chart
                .draw_series(LineSeries::new(
                    ex.iter().zip(&b.centre).map(|(&x, &y)| (x, y * y_scale)),
                    c.stroke_width(2),
                ))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(
                b.mean
                    .iter()
                    .zip(&b.centre)
                    .filter(|(m, _)| m.is_finite())
                    .map(|(&x, &y)| Circle::new((x, y * y_scale), 3, c.filled())),
            )
            .map_err(|e| e.to_string())?
            .label(format!("t = {} s", tick(b.time, b.time)))
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    // The profiles bulge to the right: the legend goes where they do not.
    draw_legend(&mut chart, SeriesLabelPosition::UpperLeft, 0.8)?;
    root.present().map_err(|e| e.to_string())
}

/// A log-log (or log-y) line chart of `(x, y)` points, one series per entry; a y range of less than
/// a decade is drawn linear.
pub fn loglog(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    log_x: bool,
    legend: SeriesLabelPosition,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    register_font();
    let root = SVGBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    loglog_on(&root, title, xlabel, ylabel, log_x, legend, series)?;
    root.present().map_err(|e| e.to_string())
}

/// A line chart with linear axes, one series per entry (the energy budget).
pub fn lines(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    register_font();
    let all = || series.iter().flat_map(|s| s.1.iter()).filter(|p| p.0.is_finite() && p.1.is_finite());
    let (xlo, xhi) = finite_range(all().map(|p| p.0));
    let (ylo, yhi) = finite_range(all().map(|p| p.1));
    let root = SVGBackend::new(path, (900, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(80)
        .build_cartesian_2d(xlo..xhi, ylo..yhi)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc(xlabel)
        .y_desc(ylabel)
        .x_label_formatter(&|v| tick(*v, xhi - xlo))
        .y_label_formatter(&|v| tick(*v, yhi - ylo))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, (name, s)) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        chart
            .draw_series(LineSeries::new(s.iter().copied(), c.stroke_width(2)))
            .map_err(|e| e.to_string())?
            .label(name.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)));
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85)?;
    root.present().map_err(|e| e.to_string())
}

/// The error against simulated time and against wall time, side by side.
pub fn error_vs_time(
    path: &Path,
    title: &str,
    ylabel: &str,
    simulated: &[(f64, f64)],
    wall: &[(f64, f64)],
) -> Result<(), String> {
    register_font();
    let root = SVGBackend::new(path, (1200, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let (a, b) = root.split_horizontally(600);
    let one = |name: &str, p: &[(f64, f64)]| vec![(name.to_string(), p.to_vec())];
    loglog_on(
        &a,
        &format!("{title}: against simulated time"),
        "t (s)",
        ylabel,
        false,
        SeriesLabelPosition::UpperRight,
        &one("sdpd", simulated),
    )?;
    loglog_on(
        &b,
        "against wall time",
        "wall time (s)",
        ylabel,
        false,
        SeriesLabelPosition::UpperRight,
        &one("sdpd", wall),
    )?;
    root.present().map_err(|e| e.to_string())
}

fn loglog_on<DB: DrawingBackend>(
    root: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    log_x: bool,
    legend: SeriesLabelPosition,
    series: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let pts =
        || series.iter().flat_map(|s| s.1.iter()).filter(|(x, y)| *y > 0.0 && x.is_finite() && (!log_x || *x > 0.0));
    let (mut xlo, mut xhi) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.0), h.max(p.0)));
    let (mut ylo, mut yhi) = pts().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| (l.min(p.1), h.max(p.1)));
    if !xlo.is_finite() {
        (xlo, xhi, ylo, yhi) = (1.0, 10.0, 1e-3, 1.0);
    }
    if xhi <= xlo {
        xhi = xlo * 2.0 + 1e-30;
    }
    if yhi <= ylo {
        yhi = ylo * 2.0;
    }
    // Less than a decade on a log axis would show one tick label at most (0.08-0.14% reads as a line
    // at 1e-3): such a range is drawn linear, with labels inside it.
    let log_y = yhi * 1.4 / (ylo * 0.7) >= 10.0;
    let yspan = yhi - ylo;
    let (ylin_lo, ylin_hi) = ((ylo - 0.15 * yspan).max(0.0), yhi + 0.15 * yspan);
    let mut builder = ChartBuilder::on(root);
    builder.caption(title, ("sans-serif", 20)).margin(15).x_label_area_size(45).y_label_area_size(70);
    let xspan = xhi - xlo;
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(xlabel)
                .y_desc(ylabel)
                .x_label_formatter(&|v| if log_x { log_tick(*v) } else { tick(*v, xspan) })
                .y_label_formatter(&|v| if log_y { log_tick(*v) } else { tick(*v, yspan) })
                .draw()
                .map_err(|e| e.to_string())?;
            for (k, (name, s)) in series.iter().enumerate() {
                let c = COLOURS[k % COLOURS.len()];
                let p: Vec<(f64, f64)> = s.iter().copied().filter(|(x, y)| *y > 0.0 && (!log_x || *x > 0.0)).collect();
                chart.draw_series(LineSeries::new(p.clone(), c.stroke_width(2))).map_err(|e| e.to_string())?;
                chart
                    .draw_series(p.iter().map(|&q| Circle::new(q, 4, c.filled())))
                    .map_err(|e| e.to_string())?
                    .label(name.clone())
                    .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
            }
            draw_legend(&mut chart, legend.clone(), 0.8)?;
        }};
    }
    match (log_x, log_y) {
        (true, true) => {
            draw!(builder.build_cartesian_2d((xlo * 0.7..xhi * 1.4).log_scale(), (ylo * 0.7..yhi * 1.4).log_scale()))
        }
        (true, false) => draw!(builder.build_cartesian_2d((xlo * 0.7..xhi * 1.4).log_scale(), ylin_lo..ylin_hi)),
        (false, true) => draw!(builder.build_cartesian_2d(xlo..xhi, (ylo * 0.7..yhi * 1.4).log_scale())),
        (false, false) => draw!(builder.build_cartesian_2d(xlo..xhi, ylin_lo..ylin_hi)),
    }
    Ok(())
}

/// One series of a work-precision plot: `(wall time, error, label)` points.
#[derive(Clone, Debug)]
pub struct WorkSeries {
    /// Legend entry.
    pub name: String,
    /// Points in the order they are joined.
    pub points: Vec<(f64, f64, String)>,
    /// A peer code's figures: drawn as triangles, not joined when `false`.
    pub peer: bool,
}

/// The decades `[10^a, 10^b]` that hold every positive value.
fn decades(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .filter(|v| *v > 0.0 && v.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    if !lo.is_finite() {
        return (1.0, 10.0);
    }
    let (a, mut b) = (lo.log10().floor(), hi.log10().ceil());
    if b <= a {
        b = a + 1.0;
    }
    (10f64.powf(a), 10f64.powf(b))
}

/// Error against wall time, log-log with whole decades on both axes and a label on each point
/// (its resolution): one line per integrator, peers' points as triangles.
pub fn work_precision(path: &Path, title: &str, series: &[WorkSeries]) -> Result<(), String> {
    register_font();
    let root = SVGBackend::new(path, (900, 650)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let all = || series.iter().flat_map(|s| s.points.iter());
    let (xlo, xhi) = decades(all().map(|p| p.0));
    let (ylo, yhi) = decades(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(&root)
        .caption(title, ("sans-serif", 20))
        .margin(20)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d((xlo..xhi).log_scale(), (ylo..yhi).log_scale())
        .map_err(|e| e.to_string())?;
    let decade_only = |v: &f64| {
        let e = v.log10();
        if (e - e.round()).abs() < 1e-9 {
            log_tick(*v)
        } else {
            String::new()
        }
    };
    chart
        .configure_mesh()
        .x_desc("wall time (s)")
        .y_desc("relative L2 error")
        .x_label_formatter(&decade_only)
        .y_label_formatter(&decade_only)
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, s) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let pts: Vec<(f64, f64)> = s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|p| (p.0, p.1)).collect();
        if !s.peer {
            chart.draw_series(LineSeries::new(pts.clone(), c.stroke_width(2))).map_err(|e| e.to_string())?;
        }
        let legend = if s.peer {
            chart.draw_series(pts.iter().map(|&q| TriangleMarker::new(q, 7, c.filled()))).map_err(|e| e.to_string())?
        } else {
            chart.draw_series(pts.iter().map(|&q| Circle::new(q, 4, c.filled()))).map_err(|e| e.to_string())?
        };
        let peer = s.peer;
        legend.label(s.name.clone()).legend(move |(x, y)| {
            if peer {
                TriangleMarker::new((x + 8, y), 6, c.filled()).into_dyn()
            } else {
                PathElement::new(vec![(x, y), (x + 16, y)], c.stroke_width(2)).into_dyn()
            }
        });
        chart
            .draw_series(s.points.iter().filter(|p| p.0 > 0.0 && p.1 > 0.0).map(|(x, y, label)| {
                EmptyElement::at((*x, *y))
                    + Text::new(label.clone(), (7, -16), ("sans-serif", 13).into_font().color(&c))
            }))
            .map_err(|e| e.to_string())?;
    }
    draw_legend(&mut chart, SeriesLabelPosition::UpperRight, 0.85)?;
    root.present().map_err(|e| e.to_string())
}

/// The series legend at `position`, framed, on white of the given opacity.
fn draw_legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    opacity: f64,
) -> Result<(), String> {
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(opacity))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_have_no_round_off_artefacts() {
        assert_eq!(tick(-1.36e-20, 1.0), "0");
        assert_eq!(tick(0.25, 1.0), "0.25");
        assert_eq!(tick(2.5e-5, 1e-5), "2.50e-5");
        assert_eq!(tick(12.0, 10.0), "12");
        assert_eq!(log_tick(1e-3), "1e-3");
    }
}

//! SVG plots: a profile against the exact answer at several times, error against time, and the
//! work-precision diagram of a sweep (error against wall time, log-log). SVG keeps text as text, so no
//! font has to be installed.

use super::profile::Binned;
use plotters::prelude::*;
use std::path::Path;

const COLOURS: [RGBColor; 6] = [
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

/// Profile means (markers) and exact values (lines) at up to six of the given times.
pub fn profiles(path: &Path, title: &str, quantity: &str, axis: &str, series: &[Binned]) -> Result<(), String> {
    let pick: Vec<&Binned> = if series.len() <= 6 {
        series.iter().collect()
    } else {
        (0..6).map(|k| &series[(k * (series.len() - 1)) / 5]).collect()
    };
    let (xlo, xhi) =
        finite_range(pick.iter().flat_map(|b| b.mean.iter().copied().chain(b.exact.iter().flatten().copied())));
    let (ylo, yhi) = finite_range(pick.iter().flat_map(|b| b.centre.iter().copied()));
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
        .x_desc(format!("{quantity} (SI)"))
        .y_desc(format!("{axis} (m)"))
        .x_label_formatter(&|v| format!("{v:.2e}"))
        .y_label_formatter(&|v| format!("{v:.2e}"))
        .draw()
        .map_err(|e| e.to_string())?;
    for (k, b) in pick.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        if let Some(ex) = &b.exact {
            chart
                .draw_series(LineSeries::new(ex.iter().zip(&b.centre).map(|(&x, &y)| (x, y)), c.stroke_width(2)))
                .map_err(|e| e.to_string())?;
        }
        chart
            .draw_series(
                b.mean
                    .iter()
                    .zip(&b.centre)
                    .filter(|(m, _)| m.is_finite())
                    .map(|(&x, &y)| Circle::new((x, y), 3, c.filled())),
            )
            .map_err(|e| e.to_string())?
            .label(format!("t = {:.3e} s", b.time))
            .legend(move |(x, y)| Circle::new((x, y), 4, c.filled()));
    }
    // The profiles bulge to the right: the legend goes where they do not.
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperLeft)
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| e.to_string())?;
    root.present().map_err(|e| e.to_string())
}

/// A log-log (or log-y) line chart of `(x, y)` points, one series per entry.
pub fn loglog(
    path: &Path,
    title: &str,
    xlabel: &str,
    ylabel: &str,
    log_x: bool,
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
    let root = SVGBackend::new(path, (800, 600)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let yr = (ylo * 0.7..yhi * 1.4).log_scale();
    let mut builder = ChartBuilder::on(&root);
    builder.caption(title, ("sans-serif", 22)).margin(15).x_label_area_size(45).y_label_area_size(70);
    macro_rules! draw {
        ($chart:expr) => {{
            let mut chart = $chart.map_err(|e| e.to_string())?;
            chart
                .configure_mesh()
                .x_desc(xlabel)
                .y_desc(ylabel)
                .x_label_formatter(&|v| format!("{v:.2e}"))
                .y_label_formatter(&|v| format!("{v:.1e}"))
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
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(|e| e.to_string())?;
        }};
    }
    if log_x {
        draw!(builder.build_cartesian_2d((xlo * 0.7..xhi * 1.4).log_scale(), yr));
    } else {
        draw!(builder.build_cartesian_2d(xlo..xhi, yr));
    }
    root.present().map_err(|e| e.to_string())
}

//! The log–log line chart the CLI draws (`bench`, `accuracy --tangents`):
//! one line with dots per series, a legend, plotters' SVG backend.

use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a chart.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)`, both positive; drawn in the order given.
    pub points: Vec<(f64, f64)>,
}

/// What the chart says about itself.
pub struct Labels<'a> {
    /// Title.
    pub caption: &'a str,
    /// x axis description.
    pub x_desc: &'a str,
    /// y axis description.
    pub y_desc: &'a str,
}

/// Draws `series` on log–log axes spanning every point (with a 0.7–1.4×
/// margin) into `area`. Colours follow the series' order (`Palette99`).
pub fn log_log<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    labels: &Labels,
    series: &[Series],
) -> Result<(), String> {
    let err = |e: &dyn std::fmt::Display| e.to_string();
    let all = || series.iter().flat_map(|s| s.points.iter().copied());
    let range = |v: &mut dyn Iterator<Item = f64>| {
        let (lo, hi) = v
            .filter(|v| v.is_finite() && *v > 0.0)
            .fold((f64::MAX, 0f64), |(a, b), v| (a.min(v), b.max(v)));
        if lo > hi {
            0.1..10.0
        } else {
            lo * 0.7..hi * 1.4
        }
    };
    let x_range = range(&mut all().map(|p| p.0));
    let y_range = range(&mut all().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(labels.caption, ("sans-serif", 22))
        .margin(15)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x_range.log_scale(), y_range.log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc(labels.x_desc)
        .y_desc(labels.y_desc)
        .draw()
        .map_err(|e| err(&e))?;
    for (i, s) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(s.points.clone(), color.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label(s.name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
            });
        chart
            .draw_series(s.points.iter().map(|p| Circle::new(*p, 4, color.filled())))
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}

//! The one chart kind the evaluation draws (`raypick bench`, `raypick
//! accuracy`, `raypick accuracy --tangents`): log–log lines with a dot (and
//! optionally a label) per point, and a legend, on any plotters backend.

use plotters::coord::Shift;
use plotters::prelude::*;

/// One line of a chart.
pub struct Series {
    /// Legend text.
    pub name: String,
    /// `(x, y)`, both positive; drawn in the order given.
    pub points: Vec<(f64, f64)>,
    /// A label per point (empty, or as many as `points`; an empty label
    /// draws nothing).
    pub labels: Vec<String>,
}

impl Series {
    /// A series without point labels.
    pub fn new(name: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            name: name.into(),
            points,
            labels: Vec::new(),
        }
    }
}

/// What the chart says about itself.
pub struct Labels<'a> {
    /// Title.
    pub caption: &'a str,
    /// x axis description.
    pub x_desc: &'a str,
    /// y axis description.
    pub y_desc: &'a str,
    /// Where the legend goes (where the lines are not).
    pub legend: SeriesLabelPosition,
}

/// An axis value with at most three significant digits, in exponent form
/// outside 0.01..1e4; empty unless its leading digit is 1, 2 or 5 (a log
/// axis gets a tick at every multiple of its decade, too many to label).
fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 {
        return "0".into();
    }
    let lead = a / 10f64.powf(a.log10().floor());
    // Ticks are computed in floating point: allow for rounding.
    if ![1.0, 2.0, 5.0, 10.0]
        .iter()
        .any(|d| (lead - d).abs() < 1e-6)
    {
        return String::new();
    }
    if !(0.01..1e4).contains(&a) {
        format!("{v:.0e}")
    } else {
        let digits = (-a.log10().floor() as i32).clamp(0, 4) as usize;
        format!("{v:.digits$}")
    }
}

/// Draws `series` on log–log axes spanning every point (y with a 0.7–1.4×
/// margin, x widened to whole decades) into `area`. Colours follow the
/// series' order (`Palette99`).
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
    // Whole decades on x: plotters' log axis labels only powers of ten (and
    // their multiples) it finds inside the range, and may find none in a
    // range narrower than a decade.
    let decades = |r: std::ops::Range<f64>| {
        10f64.powf(r.start.log10().floor())..10f64.powf(r.end.log10().ceil())
    };
    let x_range = decades(range(&mut all().map(|p| p.0)));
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
        .x_label_formatter(&tick)
        .y_label_formatter(&tick)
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
        chart
            .draw_series(
                s.points
                    .iter()
                    .zip(&s.labels)
                    .filter(|(_, text)| !text.is_empty())
                    .map(|(p, text)| Text::new(text.clone(), *p, ("sans-serif", 12).into_font())),
            )
            .map_err(|e| err(&e))?;
    }
    chart
        .configure_series_labels()
        .position(labels.legend.clone())
        .background_style(WHITE.mix(0.8))
        .border_style(BLACK)
        .draw()
        .map_err(|e| err(&e))?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::tick;

    #[test]
    fn ticks_label_one_two_five_only() {
        assert_eq!(tick(&20.0), "20");
        assert_eq!(tick(&30.000000000000004), "");
        assert_eq!(tick(&0.1), "0.1");
        assert_eq!(tick(&0.05), "0.05");
        assert_eq!(tick(&100.0), "100");
        assert_eq!(tick(&1e6), "1e6");
        assert_eq!(tick(&0.001), "1e-3");
        assert_eq!(tick(&0.0), "0");
    }
}

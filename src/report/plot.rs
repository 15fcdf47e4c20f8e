//! Chart building blocks shared by every report: x-y line and point charts, optionally
//! stacked in a grid, rendered to SVG text with plotters.
//!
//! Only the SVG backend is used, so no font library is needed to build or run: text becomes
//! SVG `<text>` elements that any browser renders. Reports with special layouts (mode shapes
//! on the wheel, MAC matrices) draw with plotters directly in their own module and reuse
//! [`palette`] and the sizes here so all figures look alike.

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::{Error, Result};

/// Axis label font size in px (plotters draws text at about 1/1.24 of the requested size).
pub const LABEL_FONT_PX: u32 = 18;
/// Title font size in px.
pub const TITLE_FONT_PX: u32 = 22;
/// Tick label font size in px.
pub const TICK_FONT_PX: u32 = 15;

/// The i-th colour of a fixed palette that stays distinguishable when printed.
pub fn palette(i: usize) -> RGBColor {
    const COLORS: [RGBColor; 10] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(23, 190, 207),
    ];
    COLORS[i % COLORS.len()]
}

/// How a series is drawn.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SeriesStyle {
    /// A polyline through the points.
    Line,
    /// A marker at each point.
    Points,
    /// A polyline with a marker at each point.
    LineAndPoints,
}

/// One named data series.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend text; an empty label keeps the series out of the legend.
    pub label: String,
    /// (x, y) points in data units.
    pub points: Vec<(f64, f64)>,
    /// Drawing style.
    pub style: SeriesStyle,
    /// Palette index; `None` takes the series' position.
    pub color: Option<usize>,
    /// Line width or marker radius in px.
    pub size: u32,
}

impl Series {
    /// A line series.
    pub fn line(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: SeriesStyle::Line,
            color: None,
            size: 2,
        }
    }

    /// A point (marker) series.
    pub fn points(label: impl Into<String>, points: Vec<(f64, f64)>) -> Self {
        Self {
            label: label.into(),
            points,
            style: SeriesStyle::Points,
            color: None,
            size: 3,
        }
    }

    /// A line series built from separate x and y slices.
    pub fn from_xy(label: impl Into<String>, x: &[f64], y: &[f64]) -> Self {
        Self::line(label, x.iter().copied().zip(y.iter().copied()).collect())
    }

    /// Sets the palette colour index.
    pub fn with_color(mut self, color: usize) -> Self {
        self.color = Some(color);
        self
    }

    /// Sets the drawing style.
    pub fn with_style(mut self, style: SeriesStyle) -> Self {
        self.style = style;
        self
    }

    /// Sets line width / marker radius in px.
    pub fn with_size(mut self, size: u32) -> Self {
        self.size = size;
        self
    }
}

/// A vertical marker line with a short text label (a picked peak, a phase boundary).
#[derive(Debug, Clone)]
pub struct Marker {
    /// Position on the x axis in data units.
    pub x: f64,
    /// Text drawn near the top of the line.
    pub label: String,
}

/// An x-y chart: title, axis labels with units, series, optional log y axis and markers.
#[derive(Debug, Clone)]
pub struct Chart {
    /// Title above the plot area.
    pub title: String,
    /// x axis label, with its unit, e.g. `frequency (Hz)`.
    pub x_label: String,
    /// y axis label, with its unit.
    pub y_label: String,
    /// Data series, drawn in order.
    pub series: Vec<Series>,
    /// Vertical marker lines.
    pub markers: Vec<Marker>,
    /// Logarithmic y axis (non-positive values are left out).
    pub log_y: bool,
    /// Fixed x range; `None` fits the data.
    pub x_range: Option<(f64, f64)>,
    /// Fixed y range; `None` fits the data (for a log axis: in data units, not decades).
    pub y_range: Option<(f64, f64)>,
}

impl Chart {
    /// An empty chart with a title and axis labels.
    pub fn new(
        title: impl Into<String>,
        x_label: impl Into<String>,
        y_label: impl Into<String>,
    ) -> Self {
        Self {
            title: title.into(),
            x_label: x_label.into(),
            y_label: y_label.into(),
            series: Vec::new(),
            markers: Vec::new(),
            log_y: false,
            x_range: None,
            y_range: None,
        }
    }

    /// Adds a series.
    pub fn with_series(mut self, series: Series) -> Self {
        self.series.push(series);
        self
    }

    /// Adds a vertical marker.
    pub fn with_marker(mut self, x: f64, label: impl Into<String>) -> Self {
        self.markers.push(Marker {
            x,
            label: label.into(),
        });
        self
    }

    /// Uses a logarithmic y axis.
    pub fn with_log_y(mut self) -> Self {
        self.log_y = true;
        self
    }

    /// Fixes the x range.
    pub fn with_x_range(mut self, lo: f64, hi: f64) -> Self {
        self.x_range = Some((lo, hi));
        self
    }

    /// Fixes the y range.
    pub fn with_y_range(mut self, lo: f64, hi: f64) -> Self {
        self.y_range = Some((lo, hi));
        self
    }

    /// Renders this chart alone as an SVG document of `width` x `height` px.
    pub fn to_svg(&self, width: u32, height: u32) -> Result<String> {
        render_grid(std::slice::from_ref(self), 1, width, height)
    }

    /// The y value as plotted (log10 for a log axis); `None` if it cannot be plotted.
    fn plotted_y(&self, y: f64) -> Option<f64> {
        if !y.is_finite() {
            None
        } else if self.log_y {
            (y > 0.0).then(|| y.log10())
        } else {
            Some(y)
        }
    }

    fn data_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for &(x, y) in &s.points {
                if !x.is_finite() {
                    continue;
                }
                if let Some(x_range) = self.x_range
                    && (x < x_range.0 || x > x_range.1)
                {
                    continue;
                }
                if let Some(py) = self.plotted_y(y) {
                    xr = (xr.0.min(x), xr.1.max(x));
                    yr = (yr.0.min(py), yr.1.max(py));
                }
            }
        }
        let x = self.x_range.unwrap_or(xr);
        let y = match self.y_range {
            Some((lo, hi)) => (
                self.plotted_y(lo).unwrap_or(yr.0),
                self.plotted_y(hi).unwrap_or(yr.1),
            ),
            None => yr,
        };
        (widen(x, 0.0), widen(y, 0.05))
    }

    fn draw(&self, area: &DrawingArea<SVGBackend<'_>, Shift>) -> Result<()> {
        let ((x0, x1), (y0, y1)) = self.data_ranges();
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", TITLE_FONT_PX))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(draw_error)?;
        let log_y = self.log_y;
        let (x_span, y_span) = (x1 - x0, y1 - y0);
        let y_fmt = move |v: &f64| {
            if log_y {
                log_tick(10f64.powf(*v))
            } else {
                format_tick(*v, y_span)
            }
        };
        let x_fmt = move |v: &f64| format_tick(*v, x_span);
        chart
            .configure_mesh()
            .x_desc(&self.x_label)
            .y_desc(&self.y_label)
            .axis_desc_style(("sans-serif", LABEL_FONT_PX))
            .label_style(("sans-serif", TICK_FONT_PX))
            .x_label_formatter(&x_fmt)
            .y_label_formatter(&y_fmt)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(draw_error)?;

        let mut any_label = false;
        for (i, s) in self.series.iter().enumerate() {
            let color = palette(s.color.unwrap_or(i));
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .filter(|(x, _)| x.is_finite() && *x >= x0 && *x <= x1)
                .filter_map(|&(x, y)| self.plotted_y(y).map(|py| (x, py)))
                .collect();
            let size = s.size.max(1);
            let line_style = ShapeStyle::from(&color).stroke_width(size);
            if matches!(s.style, SeriesStyle::Line | SeriesStyle::LineAndPoints) {
                let anno = chart
                    .draw_series(LineSeries::new(pts.iter().copied(), line_style))
                    .map_err(draw_error)?;
                if !s.label.is_empty() {
                    any_label = true;
                    anno.label(&s.label).legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], line_style)
                    });
                }
            }
            if matches!(s.style, SeriesStyle::Points | SeriesStyle::LineAndPoints) {
                let marker_size = if s.style == SeriesStyle::Points {
                    size
                } else {
                    size + 1
                };
                let anno = chart
                    .draw_series(
                        pts.iter()
                            .map(|&p| Circle::new(p, marker_size, color.filled())),
                    )
                    .map_err(draw_error)?;
                if s.style == SeriesStyle::Points && !s.label.is_empty() {
                    any_label = true;
                    anno.label(&s.label)
                        .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
                }
            }
        }
        for m in &self.markers {
            if m.x < x0 || m.x > x1 {
                continue;
            }
            let style = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(1);
            chart
                .draw_series(LineSeries::new([(m.x, y0), (m.x, y1)], style))
                .map_err(draw_error)?;
            chart
                .draw_series(std::iter::once(Text::new(
                    m.label.clone(),
                    (m.x, y1),
                    ("sans-serif", TICK_FONT_PX),
                )))
                .map_err(draw_error)?;
        }
        if any_label {
            chart
                .configure_series_labels()
                .label_font(("sans-serif", TICK_FONT_PX))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .position(SeriesLabelPosition::UpperRight)
                .draw()
                .map_err(draw_error)?;
        }
        Ok(())
    }
}

/// A log-axis tick label: plain decimals with two significant digits between 1e-3 and 1e5
/// (`0.4`, `2.5`, `0.001`), otherwise `1.0e-6`; distinct ticks between decades keep distinct
/// labels.
fn log_tick(v: f64) -> String {
    if !(v.is_finite() && v > 0.0) {
        return String::new();
    }
    if !(1e-3..1e5).contains(&v) {
        return format!("{v:.1e}");
    }
    let decimals = (1.0 - v.log10().floor()).max(0.0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') {
        text.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        text
    }
}

/// Renders several charts stacked in a grid of `columns` columns (row-major order) into one
/// SVG document of `width` x `height` px.
pub fn render_grid(charts: &[Chart], columns: usize, width: u32, height: u32) -> Result<String> {
    if charts.is_empty() {
        return Err(Error::analysis("a figure needs at least one chart"));
    }
    let columns = columns.clamp(1, charts.len());
    let rows = charts.len().div_ceil(columns);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(draw_error)?;
        let areas = root.split_evenly((rows, columns));
        for (chart, area) in charts.iter().zip(areas.iter()) {
            chart.draw(area)?;
        }
        root.present().map_err(draw_error)?;
    }
    Ok(svg)
}

/// Maps a plotters drawing error into the crate's error type.
pub fn draw_error<E: std::fmt::Debug>(e: E) -> Error {
    Error::analysis(format!("drawing a chart failed: {e:?}"))
}

/// Widens a range by a relative margin and makes a degenerate or empty range usable.
fn widen((lo, hi): (f64, f64), margin: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(hi.abs()).max(1.0) {
        let d = if lo.abs() > 0.0 { 0.05 * lo.abs() } else { 1.0 };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * margin;
    (lo - d, hi + d)
}

/// A compact tick label: no trailing zeros, scientific notation for very small or large values.
/// A tick within rounding noise of zero (relative to the axis span) is labelled `0`, not
/// `-2.2e-16`.
fn format_tick(v: f64, span: f64) -> String {
    let v = if v.abs() <= 1e-9 * span.abs() { 0.0 } else { v };
    let a = v.abs();
    if a != 0.0 && !(1e-3..1e5).contains(&a) {
        format!("{v:.1e}")
    } else {
        let s = format!("{v:.3}");
        let s = s.trim_end_matches('0').trim_end_matches('.');
        if s == "-0" {
            "0".to_string()
        } else {
            s.to_string()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chart_renders_svg_with_labels_and_text_elements() {
        let chart = Chart::new("PSD", "frequency (Hz)", "PSD ((m/s2)2/Hz)")
            .with_series(Series::from_xy("s1", &[0.0, 1.0, 2.0], &[1e-3, 1e-1, 1e-2]))
            .with_marker(1.0, "1.00 Hz")
            .with_log_y();
        let svg = chart.to_svg(640, 400).unwrap();
        assert!(svg.starts_with("<svg"), "{}", &svg[..40]);
        assert!(svg.contains("frequency (Hz)"));
        assert!(svg.contains("1.00 Hz"));
        assert!(svg.contains("<text"));
    }

    #[test]
    fn empty_and_degenerate_data_do_not_fail() {
        let chart =
            Chart::new("empty", "x", "y").with_series(Series::line("flat", vec![(1.0, 2.0)]));
        assert!(chart.to_svg(300, 200).is_ok());
        assert!(render_grid(&[], 1, 300, 200).is_err());
    }

    #[test]
    fn tick_labels_are_compact() {
        assert_eq!(format_tick(1.5, 10.0), "1.5");
        assert_eq!(format_tick(2.0, 10.0), "2");
        assert_eq!(format_tick(-0.0, 10.0), "0");
        assert_eq!(format_tick(1.0e-5, 1e-4), "1.0e-5");
        assert_eq!(format_tick(-2.2e-16, 4.0), "0");
    }
}

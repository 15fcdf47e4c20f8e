//! Chart building blocks shared by every report: x-y line and point charts, optionally
//! stacked in a grid, rendered to SVG text with plotters.
//!
//! Only the SVG backend is used, so no font library is needed to build or run: text becomes
//! SVG `<text>` elements that any browser renders. Reports with special layouts (mode shapes
//! on the wheel, MAC matrices) draw with plotters directly in their own module and reuse
//! [`palette`] and the sizes here so all figures look alike.

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::report::svg::SvgWriter;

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
    /// Half-lengths of horizontal error bars, one per point (x units).
    pub x_err: Option<Vec<f64>>,
    /// Half-lengths of vertical error bars, one per point (y units; for a log axis the bar
    /// runs from `y - e` to `y + e` before the logarithm, clipped at positive values).
    pub y_err: Option<Vec<f64>>,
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
            x_err: None,
            y_err: None,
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
            x_err: None,
            y_err: None,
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

    /// Adds horizontal error bars (half-lengths, one per point).
    pub fn with_x_errors(mut self, errors: Vec<f64>) -> Self {
        self.x_err = Some(errors);
        self
    }

    /// Adds vertical error bars (half-lengths, one per point).
    pub fn with_y_errors(mut self, errors: Vec<f64>) -> Self {
        self.y_err = Some(errors);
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
    /// Least possible y value (a damping ratio is not negative): error bars end there and do
    /// not stretch the axis below it. `None`: no such bound.
    pub y_floor: Option<f64>,
    /// Draw the legend to the right of the plot area instead of over its upper right corner
    /// (nothing is hidden behind it).
    pub legend_outside: bool,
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
            y_floor: None,
            legend_outside: false,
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

    /// Sets the least possible y value ([`Chart::y_floor`]).
    pub fn with_y_floor(mut self, lo: f64) -> Self {
        self.y_floor = Some(lo);
        self
    }

    /// The lower end of an error bar of `e` below `y`, cut at the floor.
    fn error_bar_bottom(&self, y: f64, e: f64) -> f64 {
        self.y_floor.map_or(y - e, |lo| (y - e).max(lo.min(y)))
    }

    /// Puts the legend to the right of the plot area.
    pub fn with_legend_outside(mut self) -> Self {
        self.legend_outside = true;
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
            Some(y.clamp(-PLOT_LIMIT, PLOT_LIMIT))
        }
    }

    fn data_ranges(&self) -> ((f64, f64), (f64, f64)) {
        let mut xr = (f64::INFINITY, f64::NEG_INFINITY);
        let mut yr = (f64::INFINITY, f64::NEG_INFINITY);
        for s in &self.series {
            for &(x, y) in &s.points {
                if !x.is_finite() || x.abs() > PLOT_LIMIT {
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
            // Error bars stay inside the axes (the lower end of a log bar only if positive).
            if let Some(errors) = &s.y_err {
                for (&(x, y), e) in s.points.iter().zip(errors) {
                    let inside = self.x_range.is_none_or(|(lo, hi)| x >= lo && x <= hi);
                    if !inside || !e.is_finite() {
                        continue;
                    }
                    for end in [self.error_bar_bottom(y, e.abs()), y + e.abs()] {
                        if let Some(py) = self.plotted_y(end) {
                            yr = (yr.0.min(py), yr.1.max(py));
                        }
                    }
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
        (axis_range(x, 0.0), axis_range(y, 0.05))
    }

    fn draw(&self, area: &DrawingArea<SvgWriter<'_>, Shift>) -> Result<()> {
        let ((x0, x1), (y0, y1)) = self.data_ranges();
        let labelled = self.series.iter().any(|s| !s.label.is_empty());
        let right = if self.legend_outside && labelled {
            // Wide enough for the longest label (the legend starts 10 px right of the plot).
            LEGEND_WIDTH_PX.max(self.legend_box_width_px() + 24)
        } else {
            12
        };
        let mut chart = ChartBuilder::on(area)
            .caption(&self.title, ("sans-serif", TITLE_FONT_PX))
            .margin(12)
            .margin_right(right)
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

        for (i, s) in self.series.iter().enumerate() {
            self.draw_series(&mut chart, i, s, (x0, x1))?;
        }
        self.draw_markers(&mut chart, (x0, x1), (y0, y1))?;
        if labelled {
            self.draw_legend(area, chart.plotting_area())?;
        }
        Ok(())
    }

    /// Width of the legend box, px: the swatch, a gap and the longest label (estimated at
    /// 0.55 em per character at the drawn size).
    fn legend_box_width_px(&self) -> u32 {
        let font_px = f64::from(TICK_FONT_PX) / 1.24;
        let longest = self
            .series
            .iter()
            .map(|s| s.label.chars().count())
            .max()
            .unwrap_or(0);
        LEGEND_SWATCH_PX + 12 + (0.55 * font_px * longest as f64).ceil() as u32
    }

    /// The legend: one row per labelled series, its line (or marker) in the series' colour
    /// and width, then the label. Drawn on `area` itself rather than through plotters'
    /// series labels: without a font engine plotters measures every text as zero wide, so its
    /// legend box collapses and clips the swatches away. Label widths are estimated from the
    /// character count (about 0.5 em per character at the drawn size).
    fn draw_legend<P: CoordTranslate>(
        &self,
        area: &DrawingArea<SvgWriter<'_>, Shift>,
        plot: &DrawingArea<SvgWriter<'_>, P>,
    ) -> Result<()> {
        let entries: Vec<(usize, &Series)> = self
            .series
            .iter()
            .enumerate()
            .filter(|(_, s)| !s.label.is_empty())
            .collect();
        let (ax, ay) = area.get_base_pixel();
        let (px, py) = plot.get_base_pixel();
        let (w, _) = plot.dim_in_pixel();
        let font_px = f64::from(TICK_FONT_PX) / 1.24;
        let row = (1.6 * font_px).ceil() as i32;
        let swatch = LEGEND_SWATCH_PX as i32;
        let box_w = self.legend_box_width_px() as i32;
        let (left, top) = (px - ax, py - ay);
        let x0 = if self.legend_outside {
            left + w as i32 + 10
        } else {
            left + w as i32 - box_w - 10
        };
        let y0 = top + 6;
        let frame = [
            (x0 - 4, y0 - 4),
            (x0 + box_w, y0 + row * entries.len() as i32 + 2),
        ];
        if !self.legend_outside {
            area.draw(&Rectangle::new(frame, WHITE.mix(0.85).filled()))
                .map_err(draw_error)?;
            area.draw(&Rectangle::new(frame, BLACK.stroke_width(1)))
                .map_err(draw_error)?;
        }
        let text_style = ("sans-serif", TICK_FONT_PX).into_font().color(&BLACK).pos(
            plotters::style::text_anchor::Pos::new(
                plotters::style::text_anchor::HPos::Left,
                plotters::style::text_anchor::VPos::Center,
            ),
        );
        for (k, (i, s)) in entries.iter().enumerate() {
            let color = palette(s.color.unwrap_or(*i));
            let y = y0 + row * k as i32 + row / 2;
            let size = s.size.max(1);
            if matches!(s.style, SeriesStyle::Line | SeriesStyle::LineAndPoints) {
                let style = ShapeStyle::from(&color).stroke_width(size);
                area.draw(&PathElement::new(vec![(x0, y), (x0 + swatch, y)], style))
                    .map_err(draw_error)?;
            }
            if matches!(s.style, SeriesStyle::Points | SeriesStyle::LineAndPoints) {
                area.draw(&Circle::new((x0 + swatch / 2, y), 4, color.filled()))
                    .map_err(draw_error)?;
            }
            area.draw(&Text::new(
                s.label.clone(),
                (x0 + swatch + 6, y),
                text_style.clone(),
            ))
            .map_err(draw_error)?;
        }
        Ok(())
    }

    fn draw_series(
        &self,
        chart: &mut ChartContext<'_, SvgWriter<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        i: usize,
        s: &Series,
        (x0, x1): (f64, f64),
    ) -> Result<()> {
        let color = palette(s.color.unwrap_or(i));
        let keep = |x: f64| x.is_finite() && x >= x0 && x <= x1;
        let pts: Vec<(f64, f64)> = s
            .points
            .iter()
            .filter(|(x, _)| keep(*x))
            .filter_map(|&(x, y)| self.plotted_y(y).map(|py| (x, py)))
            .collect();
        let size = s.size.max(1);
        let line_style = ShapeStyle::from(&color).stroke_width(size);
        if matches!(s.style, SeriesStyle::Line | SeriesStyle::LineAndPoints) {
            chart
                .draw_series(LineSeries::new(pts.iter().copied(), line_style))
                .map_err(draw_error)?;
        }
        if matches!(s.style, SeriesStyle::Points | SeriesStyle::LineAndPoints) {
            self.draw_error_bars(chart, s, color, (x0, x1))?;
            let marker_size = if s.style == SeriesStyle::Points {
                size
            } else {
                size + 1
            };
            chart
                .draw_series(
                    pts.iter()
                        .map(|&p| Circle::new(p, marker_size, color.filled())),
                )
                .map_err(draw_error)?;
        }
        Ok(())
    }

    /// Horizontal and vertical error bars of a point series, with short caps.
    fn draw_error_bars(
        &self,
        chart: &mut ChartContext<'_, SvgWriter<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        s: &Series,
        color: RGBColor,
        (x0, x1): (f64, f64),
    ) -> Result<()> {
        let style = ShapeStyle::from(&color).stroke_width(1);
        let mut segments: Vec<Vec<(f64, f64)>> = Vec::new();
        for (k, &(x, y)) in s.points.iter().enumerate() {
            let Some(py) = self.plotted_y(y) else {
                continue;
            };
            if !(x.is_finite() && x >= x0 && x <= x1) {
                continue;
            }
            if let Some(e) = s
                .x_err
                .as_ref()
                .and_then(|e| e.get(k))
                .filter(|e| e.is_finite() && **e > 0.0)
            {
                let (a, b) = ((x - e).max(x0), (x + e).min(x1));
                segments.push(vec![(a, py), (b, py)]);
            }
            if let Some(e) = s
                .y_err
                .as_ref()
                .and_then(|e| e.get(k))
                .filter(|e| e.is_finite() && **e > 0.0)
            {
                let lo = self
                    .plotted_y(self.error_bar_bottom(y, *e))
                    .or(self.plotted_y(y * 1e-3));
                let hi = self.plotted_y(y + e);
                if let (Some(lo), Some(hi)) = (lo, hi) {
                    segments.push(vec![(x, lo), (x, hi)]);
                }
            }
        }
        chart
            .draw_series(segments.into_iter().map(|p| PathElement::new(p, style)))
            .map_err(draw_error)?;
        Ok(())
    }

    /// Vertical marker lines with their labels in rows that never overlap.
    fn draw_markers(
        &self,
        chart: &mut ChartContext<'_, SvgWriter<'_>, Cartesian2d<RangedCoordf64, RangedCoordf64>>,
        (x0, x1): (f64, f64),
        (y0, y1): (f64, f64),
    ) -> Result<()> {
        let visible: Vec<&Marker> = self
            .markers
            .iter()
            .filter(|m| m.x.is_finite() && m.x >= x0 && m.x <= x1)
            .collect();
        let style = ShapeStyle::from(&RGBColor(90, 90, 90)).stroke_width(1);
        for m in &visible {
            chart
                .draw_series(LineSeries::new([(m.x, y0), (m.x, y1)], style))
                .map_err(draw_error)?;
        }
        let (w, h) = chart.plotting_area().dim_in_pixel();
        let spans: Vec<(f64, f64)> = visible
            .iter()
            .map(|m| {
                let px = (m.x - x0) / (x1 - x0) * w as f64;
                (px, text_width_px(&m.label, TICK_FONT_PX))
            })
            .collect();
        let rows = label_rows(&spans, w as f64);
        let line_px = TICK_FONT_PX as f64 * 1.1;
        for ((m, &(px, width)), row) in visible.iter().zip(&spans).zip(rows) {
            // Text hangs right and down from its anchor: start half its width left of the
            // line (kept inside the plot), one line per row down from the top.
            let left_px = (px - width / 2.0).clamp(0.0, (w as f64 - width).max(0.0));
            let x = x0 + left_px / w as f64 * (x1 - x0);
            let y = y1 - (2.0 + row as f64 * line_px) / h.max(1) as f64 * (y1 - y0);
            chart
                .draw_series(std::iter::once(Text::new(
                    m.label.clone(),
                    (x, y),
                    ("sans-serif", TICK_FONT_PX),
                )))
                .map_err(draw_error)?;
        }
        Ok(())
    }
}

/// Length of a legend entry's swatch, px.
const LEGEND_SWATCH_PX: u32 = 24;

/// Least width of the legend column when the legend is drawn outside the plot area, px.
pub const LEGEND_WIDTH_PX: u32 = 190;

/// Largest magnitude plotted; beyond it values are clipped (a huge but finite value must not
/// produce a range whose tick computation cannot step through it).
pub const PLOT_LIMIT: f64 = 1e290;

/// Estimated width of `text` at `font_px` (plotters draws at about 1/1.24 of the size;
/// an average glyph of sans-serif is about 0.55 em, digits and punctuation a little less).
pub fn text_width_px(text: &str, font_px: u32) -> f64 {
    text.chars().count() as f64 * 0.6 * font_px as f64
}

/// Rows for labels centred at `x` px with `width` px so that no two labels in a row
/// overlap (with a 6 px gap); labels are taken left to right and each goes into the first
/// row where it fits. `plot_width` keeps labels inside the plot.
pub fn label_rows(spans: &[(f64, f64)], plot_width: f64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..spans.len()).collect();
    order.sort_by(|&a, &b| spans[a].0.total_cmp(&spans[b].0));
    let mut row_end: Vec<f64> = Vec::new();
    let mut rows = vec![0; spans.len()];
    for k in order {
        let (x, w) = spans[k];
        let left = (x - w / 2.0).clamp(0.0, (plot_width - w).max(0.0));
        let row = row_end
            .iter()
            .position(|&end| left >= end + 6.0)
            .unwrap_or_else(|| {
                row_end.push(f64::NEG_INFINITY);
                row_end.len() - 1
            });
        row_end[row] = left + w;
        rows[k] = row;
    }
    rows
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
        let root = SvgWriter::with_string(&mut svg, (width, height)).into_drawing_area();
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

/// A usable axis range from the data's `(lo, hi)`: non-finite or absurd ends give `(0, 1)`
/// or are clipped at [`PLOT_LIMIT`], a degenerate or nearly degenerate range (where the tick
/// step would vanish below the ends' precision) is widened, and a relative `margin` added.
pub fn axis_range((lo, hi): (f64, f64), margin: f64) -> (f64, f64) {
    if !lo.is_finite() || !hi.is_finite() || lo > hi {
        return (0.0, 1.0);
    }
    let (lo, hi) = (
        lo.clamp(-PLOT_LIMIT, PLOT_LIMIT),
        hi.clamp(-PLOT_LIMIT, PLOT_LIMIT),
    );
    let mag = lo.abs().max(hi.abs());
    if hi - lo <= 1e-9 * mag || hi - lo == 0.0 {
        let d = if mag > 0.0 { 1e-3 * mag } else { 1.0 };
        return (lo - d, hi + d);
    }
    let d = (hi - lo) * margin;
    (
        (lo - d).max(-2.0 * PLOT_LIMIT),
        (hi + d).min(2.0 * PLOT_LIMIT),
    )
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
    fn absurd_and_non_finite_ranges_render_instead_of_hanging() {
        for pts in [
            vec![(0.0, 1.7e308), (1.0, -1.7e308)],
            vec![(0.0, f64::INFINITY), (1.0, f64::NAN)],
            vec![(1e20, 1.0), (1e20 + 1.0, 2.0)],
            vec![(0.0, 1.0e300), (1.0, 1.0e300 * (1.0 + 1e-15))],
        ] {
            let chart = Chart::new("x", "x", "y").with_series(Series::line("a", pts.clone()));
            assert!(chart.to_svg(300, 200).is_ok(), "{pts:?}");
            let chart = chart.with_log_y().with_marker(0.5, "m");
            assert!(chart.to_svg(300, 200).is_ok(), "{pts:?}");
        }
        assert_eq!(axis_range((f64::NAN, 1.0), 0.0), (0.0, 1.0));
        let (a, b) = axis_range((1e20, 1e20), 0.0);
        assert!(b - a > 1e16);
    }

    #[test]
    fn marker_labels_never_overlap() {
        // Five labels 10 px apart, 40 px wide: each needs its own row; a far one shares row 0.
        let spans: Vec<(f64, f64)> = (0..5)
            .map(|k| (100.0 + 10.0 * k as f64, 40.0))
            .chain([(600.0, 40.0)])
            .collect();
        let rows = label_rows(&spans, 1000.0);
        assert_eq!(rows, vec![0, 1, 2, 3, 4, 0]);
        for a in 0..spans.len() {
            for b in a + 1..spans.len() {
                if rows[a] == rows[b] {
                    let (l1, l2) = (spans[a].0 - 20.0, spans[b].0 - 20.0);
                    assert!((l1 - l2).abs() >= 40.0, "{a} {b}");
                }
            }
        }
    }

    #[test]
    fn error_bars_and_an_outside_legend_render() {
        let chart = Chart::new("e", "f (Hz)", "zeta")
            .with_series(
                Series::points("SSI", vec![(1.0, 0.02), (2.0, 0.01)])
                    .with_x_errors(vec![0.01, 0.02])
                    .with_y_errors(vec![0.002, 0.001]),
            )
            .with_legend_outside()
            .with_log_y();
        let svg = chart.to_svg(600, 300).unwrap();
        assert!(svg.contains("SSI"));
        assert!(svg.matches("<polyline").count() + svg.matches("<path").count() >= 1);
    }

    /// Every legend entry shows its series' colour: a swatch of non-zero length right of the
    /// plot area (plotters' own legend collapsed to zero width without a font engine).
    #[test]
    fn legend_entries_have_colour_swatches() {
        let chart = Chart::new("s", "f (Hz)", "x")
            .with_series(Series::line("first", vec![(0.0, 1.0), (1.0, 2.0)]))
            .with_series(Series::line("second", vec![(0.0, 2.0), (1.0, 1.0)]))
            .with_series(Series::points("marks", vec![(0.5, 1.5)]))
            .with_legend_outside();
        let svg = chart.to_svg(600, 300).unwrap();
        for (i, name) in ["first", "second"].iter().enumerate() {
            let RGBColor(r, g, b) = palette(i);
            let colour = format!("#{r:02X}{g:02X}{b:02X}");
            // The swatch: a two-point polyline in the series' colour, 24 px long.
            let swatch = svg.lines().any(|l| {
                l.contains("<polyline") && l.contains(&colour) && {
                    let pts: Vec<i32> = l
                        .split("points=\"")
                        .nth(1)
                        .unwrap_or("")
                        .split([',', ' ', '"'])
                        .filter_map(|t| t.parse().ok())
                        .collect();
                    pts.len() == 4 && pts[1] == pts[3] && pts[2] - pts[0] == 24
                }
            });
            assert!(swatch, "no swatch for {name} ({colour})");
            assert!(svg.contains(name));
        }
        let RGBColor(r, g, b) = palette(2);
        assert!(
            svg.matches(&format!("fill=\"#{r:02X}{g:02X}{b:02X}\""))
                .count()
                >= 2
        );
    }

    #[test]
    fn the_axis_range_holds_the_error_bars() {
        let chart = Chart::new("e", "f (Hz)", "zeta (%)").with_series(
            Series::points("SSI", vec![(1.0, 2.0), (2.0, 1.0)]).with_y_errors(vec![1.5, 0.1]),
        );
        let (_, (y0, y1)) = chart.data_ranges();
        assert!(y0 <= 0.5 && y1 >= 3.5, "{y0} {y1}");
    }

    #[test]
    fn error_bars_stop_at_the_floor() {
        // A damping ratio of 1.7 +- 5 %: the bar ends at 0, and the axis goes no lower than
        // its padding below 0 (without the floor it would reach -3.3).
        let bars =
            || Series::points("SSI", vec![(1.0, 1.7), (2.0, 1.0)]).with_y_errors(vec![5.0, 0.1]);
        let floored = Chart::new("e", "f (Hz)", "zeta (%)")
            .with_series(bars())
            .with_y_floor(0.0);
        let (_, (y0, y1)) = floored.data_ranges();
        assert!((-0.5..=0.0).contains(&y0) && y1 >= 6.7, "{y0} {y1}");
        assert_eq!(floored.error_bar_bottom(1.7, 5.0), 0.0);
        assert_eq!(floored.error_bar_bottom(1.7, 0.5), 1.2);
        let (_, (y0, _)) = Chart::new("e", "f (Hz)", "zeta (%)")
            .with_series(bars())
            .data_ranges();
        assert!(y0 <= -3.3, "{y0}");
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

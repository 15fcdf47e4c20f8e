//! The SVG drawing backend of every figure: plotters' own `SVGBackend` (plotters-svg 0.3.7),
//! byte for byte, written without its per-attribute temporary strings.
//!
//! plotters' backend formats each attribute of each element into a new `String` (`format!`)
//! before copying it, escaped character by character, into the document; a figure of a few
//! thousand grid lines and polyline points spends most of its drawing time there. This one
//! appends numbers and the (constant, never escaped) attribute names straight to the document
//! and escapes only text that can hold special characters (labels, font names). The document
//! is the same: `tests::documents_are_byte_identical_to_plotters_svg` draws every element kind
//! with both backends and compares the text.

use std::fmt::Write as _;

use plotters::prelude::DrawingBackend;
use plotters_backend::text_anchor::{HPos, VPos};
use plotters_backend::{
    BackendColor, BackendCoord, BackendStyle, BackendTextStyle, DrawingErrorKind, FontStyle,
    FontTransform,
};

/// A plotters drawing backend that writes an SVG document into a `String`, with the same
/// text plotters' `SVGBackend::with_string` writes.
pub struct SvgWriter<'a> {
    buf: &'a mut String,
    size: (u32, u32),
    /// Whether the root `<svg>` element is still open.
    open: bool,
}

impl<'a> SvgWriter<'a> {
    /// A document of `size` (width, height) px written into `buf`.
    pub fn with_string(buf: &'a mut String, size: (u32, u32)) -> Self {
        let w = Self {
            buf,
            size,
            open: true,
        };
        let b = &mut *w.buf;
        b.push_str("<svg width=\"");
        push_u32(b, size.0);
        b.push_str("\" height=\"");
        push_u32(b, size.1);
        b.push_str("\" viewBox=\"0 0 ");
        push_u32(b, size.0);
        b.push(' ');
        push_u32(b, size.1);
        b.push_str("\" xmlns=\"http://www.w3.org/2000/svg\">\n");
        w
    }

    /// ` name="` (the caller appends the value and [`Self::end_attr`]).
    fn attr(&mut self, name: &str) {
        self.buf.push(' ');
        self.buf.push_str(name);
        self.buf.push_str("=\"");
    }

    fn end_attr(&mut self) {
        self.buf.push('"');
    }

    fn int_attr(&mut self, name: &str, v: i32) {
        self.attr(name);
        push_i32(self.buf, v);
        self.end_attr();
    }

    fn uint_attr(&mut self, name: &str, v: u32) {
        self.attr(name);
        push_u32(self.buf, v);
        self.end_attr();
    }

    /// `fill` in `color` without a stroke, or a `stroke` in `color` without a fill.
    fn paint(&mut self, color: BackendColor, fill: bool) {
        if fill {
            self.color_attr("fill", color);
            self.buf.push_str(" stroke=\"none\"");
        } else {
            self.buf.push_str(" fill=\"none\"");
            self.color_attr("stroke", color);
        }
    }

    fn str_attr(&mut self, name: &str, v: &str) {
        self.attr(name);
        escape_into(self.buf, v);
        self.end_attr();
    }

    fn opacity(&mut self, color: BackendColor) {
        self.attr("opacity");
        push_f64(self.buf, color.alpha);
        self.end_attr();
    }

    fn color_attr(&mut self, name: &str, color: BackendColor) {
        self.attr(name);
        push_color(self.buf, color);
        self.end_attr();
    }

    fn points(&mut self, path: impl IntoIterator<Item = BackendCoord>) {
        self.attr("points");
        for (x, y) in path {
            push_i32(self.buf, x);
            self.buf.push(',');
            push_i32(self.buf, y);
            self.buf.push(' ');
        }
        self.end_attr();
    }

    fn close_element(&mut self) {
        self.buf.push_str("/>\n");
    }

    fn finish(&mut self) {
        if self.open {
            self.buf.push_str("</svg>\n");
            self.open = false;
        }
    }
}

/// `#RRGGBB`, upper-case hex.
fn push_color(buf: &mut String, color: BackendColor) {
    const HEX: &[u8; 16] = b"0123456789ABCDEF";
    let (r, g, b) = color.rgb;
    buf.push('#');
    for c in [r, g, b] {
        buf.push(HEX[usize::from(c >> 4)] as char);
        buf.push(HEX[usize::from(c & 15)] as char);
    }
}

/// `v` as `Display` writes it.
fn push_f64(buf: &mut String, v: f64) {
    if v == 1.0 {
        buf.push('1');
    } else {
        let _ = write!(buf, "{v}");
    }
}

fn push_u32(buf: &mut String, v: u32) {
    let mut digits = [0u8; 10];
    let mut k = digits.len();
    let mut v = v;
    loop {
        k -= 1;
        digits[k] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            break;
        }
    }
    for &d in &digits[k..] {
        buf.push(d as char);
    }
}

fn push_i32(buf: &mut String, v: i32) {
    if v < 0 {
        buf.push('-');
    }
    push_u32(buf, v.unsigned_abs());
}

/// XML escaping as plotters does it (`< > & " '`).
fn escape_into(buf: &mut String, value: &str) {
    if !value.contains(['<', '>', '&', '"', '\'']) {
        buf.push_str(value);
        return;
    }
    for c in value.chars() {
        match c {
            '<' => buf.push_str("&lt;"),
            '>' => buf.push_str("&gt;"),
            '&' => buf.push_str("&amp;"),
            '"' => buf.push_str("&quot;"),
            '\'' => buf.push_str("&apos;"),
            other => buf.push(other),
        }
    }
}

impl DrawingBackend for SvgWriter<'_> {
    type ErrorType = std::io::Error;

    fn get_size(&self) -> (u32, u32) {
        self.size
    }

    fn ensure_prepared(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        Ok(())
    }

    fn present(&mut self) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        self.finish();
        Ok(())
    }

    fn draw_pixel(
        &mut self,
        point: BackendCoord,
        color: BackendColor,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.buf.push_str("<rect");
        self.int_attr("x", point.0);
        self.int_attr("y", point.1);
        self.buf
            .push_str(" width=\"1\" height=\"1\" stroke=\"none\"");
        self.opacity(color);
        self.color_attr("fill", color);
        self.close_element();
        Ok(())
    }

    fn draw_line<S: BackendStyle>(
        &mut self,
        from: BackendCoord,
        to: BackendCoord,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.buf.push_str("<line");
        self.opacity(color);
        self.color_attr("stroke", color);
        self.uint_attr("stroke-width", style.stroke_width());
        self.int_attr("x1", from.0);
        self.int_attr("y1", from.1);
        self.int_attr("x2", to.0);
        self.int_attr("y2", to.1);
        self.close_element();
        Ok(())
    }

    fn draw_rect<S: BackendStyle>(
        &mut self,
        upper_left: BackendCoord,
        bottom_right: BackendCoord,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.buf.push_str("<rect");
        self.int_attr("x", upper_left.0);
        self.int_attr("y", upper_left.1);
        self.int_attr("width", bottom_right.0 - upper_left.0);
        self.int_attr("height", bottom_right.1 - upper_left.1);
        self.opacity(color);
        self.paint(color, fill);
        self.close_element();
        Ok(())
    }

    fn draw_path<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.buf.push_str("<polyline fill=\"none\"");
        self.opacity(color);
        self.color_attr("stroke", color);
        self.uint_attr("stroke-width", style.stroke_width());
        self.points(path);
        self.close_element();
        Ok(())
    }

    fn fill_polygon<S: BackendStyle, I: IntoIterator<Item = BackendCoord>>(
        &mut self,
        path: I,
        style: &S,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.buf.push_str("<polygon");
        self.opacity(color);
        self.color_attr("fill", color);
        self.points(path);
        self.close_element();
        Ok(())
    }

    fn draw_circle<S: BackendStyle>(
        &mut self,
        center: BackendCoord,
        radius: u32,
        style: &S,
        fill: bool,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        self.buf.push_str("<circle");
        self.int_attr("cx", center.0);
        self.int_attr("cy", center.1);
        self.uint_attr("r", radius);
        self.opacity(color);
        self.paint(color, fill);
        self.uint_attr("stroke-width", style.stroke_width());
        self.close_element();
        Ok(())
    }

    fn draw_text<S: BackendTextStyle>(
        &mut self,
        text: &str,
        style: &S,
        pos: BackendCoord,
    ) -> Result<(), DrawingErrorKind<Self::ErrorType>> {
        let color = style.color();
        if color.alpha == 0.0 {
            return Ok(());
        }
        let (x0, y0) = pos;
        let anchor = style.anchor();
        let text_anchor = match anchor.h_pos {
            HPos::Left => "start",
            HPos::Right => "end",
            HPos::Center => "middle",
        };
        let dy = match anchor.v_pos {
            VPos::Top => "0.76em",
            VPos::Center => "0.5ex",
            VPos::Bottom => "-0.5ex",
        };
        self.buf.push_str("<text");
        self.int_attr("x", x0);
        self.int_attr("y", y0);
        self.str_attr("dy", dy);
        self.str_attr("text-anchor", text_anchor);
        self.str_attr("font-family", style.family().as_str());
        self.attr("font-size");
        push_f64(self.buf, style.size() / 1.24);
        self.end_attr();
        self.opacity(color);
        self.color_attr("fill", color);
        match style.style() {
            FontStyle::Normal => {}
            FontStyle::Bold => self.buf.push_str(" font-weight=\"bold\""),
            other => self.str_attr("font-style", other.as_str()),
        }
        let degrees = match style.transform() {
            FontTransform::Rotate90 => Some(90),
            FontTransform::Rotate180 => Some(180),
            FontTransform::Rotate270 => Some(270),
            _ => None,
        };
        if let Some(d) = degrees {
            self.attr("transform");
            self.buf.push_str("rotate(");
            push_u32(self.buf, d);
            self.buf.push_str(", ");
            push_i32(self.buf, x0);
            self.buf.push_str(", ");
            push_i32(self.buf, y0);
            self.buf.push(')');
            self.end_attr();
        }
        self.buf.push_str(">\n");
        escape_into(self.buf, text);
        self.buf.push_str("\n</text>\n");
        Ok(())
    }
}

impl Drop for SvgWriter<'_> {
    fn drop(&mut self) {
        self.finish();
    }
}

#[cfg(test)]
mod tests {
    use super::{SvgWriter, push_f64, push_i32};
    use plotters::prelude::*;
    use plotters::style::text_anchor::{HPos, Pos, VPos};

    /// Draws every element kind both backends write (lines, polylines, polygons, filled and
    /// stroked rectangles and circles, pixels, transparent colours, texts with every anchor,
    /// style and rotation, characters that need escaping), plus a whole chart with a mesh.
    fn scene<DB: DrawingBackend>(root: DrawingArea<DB, plotters::coord::Shift>) {
        root.fill(&WHITE).unwrap();
        let c = RGBColor(12, 200, 255);
        root.draw(&PathElement::new(
            vec![(-3, 4), (50, -7), (120, 300)],
            c.stroke_width(3),
        ))
        .unwrap();
        root.draw(&Polygon::new(vec![(1, 2), (30, 40), (5, 60)], c.mix(0.35)))
            .unwrap();
        root.draw(&Rectangle::new([(3, 4), (70, 90)], BLACK.stroke_width(1)))
            .unwrap();
        root.draw(&Rectangle::new(
            [(3, 4), (70, 90)],
            WHITE.mix(0.85).filled(),
        ))
        .unwrap();
        root.draw(&Circle::new((40, 41), 7, RED.filled())).unwrap();
        root.draw(&Circle::new((40, 41), 9, BLUE.stroke_width(2)))
            .unwrap();
        root.draw(&Circle::new((40, 41), 9, BLUE.mix(0.0))).unwrap();
        root.draw_pixel((5, 6), &GREEN).unwrap();
        root.draw_pixel((5, 6), &GREEN.mix(0.5)).unwrap();
        for (k, (h, v)) in [
            (HPos::Left, VPos::Top),
            (HPos::Center, VPos::Center),
            (HPos::Right, VPos::Bottom),
        ]
        .into_iter()
        .enumerate()
        {
            let style = ("sans-serif", 15 + k as u32)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(h, v));
            root.draw(&Text::new(
                format!("a <b> & \"c\" 'd' {k}"),
                (10, 20 * k as i32),
                style.clone(),
            ))
            .unwrap();
            root.draw(&Text::new(
                "rot",
                (30, 20 * k as i32),
                style.transform(
                    [
                        FontTransform::Rotate90,
                        FontTransform::Rotate180,
                        FontTransform::Rotate270,
                    ][k]
                        .clone(),
                ),
            ))
            .unwrap();
        }
        for s in [FontStyle::Bold, FontStyle::Italic, FontStyle::Oblique] {
            root.draw(&Text::new(
                "styled",
                (60, 60),
                ("serif", 13).into_font().style(s).color(&RED),
            ))
            .unwrap();
        }
        let mut chart = ChartBuilder::on(&root)
            .caption("a chart", ("sans-serif", 22))
            .margin(12)
            .x_label_area_size(48)
            .y_label_area_size(78)
            .build_cartesian_2d(-1.0..7.5f64, -0.2..1.3f64)
            .unwrap();
        chart
            .configure_mesh()
            .x_desc("time (s)")
            .y_desc("value (m/s2)")
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .unwrap();
        chart
            .draw_series(LineSeries::new(
                (0..200).map(|i| (i as f64 * 0.03, (i as f64 * 0.1).sin())),
                RED.stroke_width(2),
            ))
            .unwrap();
        root.present().unwrap();
    }

    #[test]
    fn documents_are_byte_identical_to_plotters_svg() {
        let size = (640, 480);
        let mut ours = String::new();
        scene(SvgWriter::with_string(&mut ours, size).into_drawing_area());
        let mut theirs = String::new();
        scene(SVGBackend::with_string(&mut theirs, size).into_drawing_area());
        assert!(ours.len() > 2000, "{ours}");
        assert_eq!(ours, theirs);
    }

    #[test]
    fn the_document_is_closed_once_also_without_present() {
        let mut ours = String::new();
        {
            let root = SvgWriter::with_string(&mut ours, (10, 20)).into_drawing_area();
            root.draw_pixel((1, 2), &BLACK).unwrap();
        }
        let mut theirs = String::new();
        {
            let root = SVGBackend::with_string(&mut theirs, (10, 20)).into_drawing_area();
            root.draw_pixel((1, 2), &BLACK).unwrap();
        }
        assert_eq!(ours, theirs);
        assert!(ours.ends_with("</svg>\n"));
    }

    #[test]
    fn integers_are_written_as_display_writes_them() {
        for v in [0, 1, -1, 9, 10, -10, 12345, i32::MAX, i32::MIN] {
            let mut s = String::new();
            push_i32(&mut s, v);
            assert_eq!(s, v.to_string());
        }
        for v in [0.85f64, 0.35, 1.0, 0.0, 17.741935483870968, 1e-7] {
            let mut s = String::new();
            push_f64(&mut s, v);
            assert_eq!(s, format!("{v}"));
        }
    }
}

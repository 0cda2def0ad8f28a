//! Small raster charts for reports, written as PNG with no font file: a 5×7
//! bitmap font (upper case, digits and the symbols labels use), bar charts with
//! error bars and reference marks, line charts with error bars.

/// An RGBA image.
#[derive(Debug, Clone, PartialEq)]
pub struct Canvas {
    /// Width, px.
    pub width: usize,
    /// Height, px.
    pub height: usize,
    /// Row-major RGBA.
    pub pixels: Vec<u8>,
}

/// A colour.
pub type Rgb = [u8; 3];

/// Series colours (colour-blind-safe Okabe–Ito).
pub const PALETTE: [Rgb; 5] = [
    [0, 114, 178],
    [213, 94, 0],
    [0, 158, 115],
    [204, 121, 167],
    [120, 120, 120],
];
const BLACK: Rgb = [30, 30, 30];
const GRID: Rgb = [225, 225, 225];

fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1C, 0x12, 0x11, 0x11, 0x11, 0x12, 0x1C],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '.' => [0, 0, 0, 0, 0, 0x0C, 0x0C],
        ',' => [0, 0, 0, 0, 0x0C, 0x04, 0x08],
        '-' => [0, 0, 0, 0x1F, 0, 0, 0],
        '+' => [0, 0x04, 0x04, 0x1F, 0x04, 0x04, 0],
        '=' => [0, 0, 0x1F, 0, 0x1F, 0, 0],
        '(' => [0x02, 0x04, 0x08, 0x08, 0x08, 0x04, 0x02],
        ')' => [0x08, 0x04, 0x02, 0x02, 0x02, 0x04, 0x08],
        '/' => [0, 0x01, 0x02, 0x04, 0x08, 0x10, 0],
        ':' => [0, 0x0C, 0x0C, 0, 0x0C, 0x0C, 0],
        '%' => [0x18, 0x19, 0x02, 0x04, 0x08, 0x13, 0x03],
        '±' => [0x04, 0x04, 0x1F, 0x04, 0x04, 0, 0x1F],
        '°' => [0x0C, 0x12, 0x12, 0x0C, 0, 0, 0],
        '<' => [0x02, 0x04, 0x08, 0x10, 0x08, 0x04, 0x02],
        '>' => [0x08, 0x04, 0x02, 0x01, 0x02, 0x04, 0x08],
        _ => [0; 7],
    }
}

impl Canvas {
    /// A white canvas.
    pub fn new(width: usize, height: usize) -> Canvas {
        Canvas {
            width,
            height,
            pixels: vec![255; width * height * 4],
        }
    }

    /// Sets one pixel (outside is ignored).
    pub fn put(&mut self, x: i64, y: i64, c: Rgb) {
        if x < 0 || y < 0 || x as usize >= self.width || y as usize >= self.height {
            return;
        }
        let i = (y as usize * self.width + x as usize) * 4;
        self.pixels[i..i + 3].copy_from_slice(&c);
        self.pixels[i + 3] = 255;
    }

    /// The colour at a pixel.
    pub fn get(&self, x: usize, y: usize) -> Rgb {
        let i = (y * self.width + x) * 4;
        [self.pixels[i], self.pixels[i + 1], self.pixels[i + 2]]
    }

    /// Fills a rectangle given by two corners.
    pub fn rect(&mut self, x0: i64, y0: i64, x1: i64, y1: i64, c: Rgb) {
        for y in y0.min(y1)..=y0.max(y1) {
            for x in x0.min(x1)..=x0.max(x1) {
                self.put(x, y, c);
            }
        }
    }

    /// A line `w` pixels wide; dashed when `dash` > 0 (pixels on, then off).
    // Two coordinate pairs plus width, colour and dash: grouping them would only hide that.
    #[allow(clippy::too_many_arguments)]
    pub fn line(&mut self, x0: f64, y0: f64, x1: f64, y1: f64, w: i64, c: Rgb, dash: usize) {
        let n = ((x1 - x0).abs().max((y1 - y0).abs()).ceil() as usize).max(1);
        for k in 0..=n {
            if dash > 0 && (k / dash) % 2 == 1 {
                continue;
            }
            let t = k as f64 / n as f64;
            let x = (x0 + t * (x1 - x0)).round() as i64;
            let y = (y0 + t * (y1 - y0)).round() as i64;
            self.rect(x - w / 2, y - w / 2, x + (w - 1) / 2, y + (w - 1) / 2, c);
        }
    }

    /// Text at (x, y) top-left, `scale` pixels per font pixel.
    pub fn text(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            let ox = x + k as i64 * 6 * scale;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        let px = ox + col * scale;
                        let py = y + row as i64 * scale;
                        self.rect(px, py, px + scale - 1, py + scale - 1, c);
                    }
                }
            }
        }
    }

    /// Width of text in pixels.
    pub fn text_width(s: &str, scale: i64) -> i64 {
        (s.chars().count() as i64 * 6 - 1).max(0) * scale
    }

    /// Text rotated a quarter turn anticlockwise, reading bottom to top, with its
    /// baseline ending at (x, y).
    pub fn text_vertical(&mut self, x: i64, y: i64, s: &str, scale: i64, c: Rgb) {
        for (k, ch) in s.chars().enumerate() {
            let g = glyph(ch);
            let oy = y - k as i64 * 6 * scale;
            for (row, bits) in g.iter().enumerate() {
                for col in 0..5 {
                    if bits & (0x10 >> col) != 0 {
                        let px = x + row as i64 * scale;
                        let py = oy - col * scale;
                        self.rect(px, py, px + scale - 1, py + scale - 1, c);
                    }
                }
            }
        }
    }

    /// PNG bytes. Fails only if the pixel buffer no longer matches the
    /// canvas's size (someone resized `pixels` by hand).
    pub fn to_png(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut out = Vec::new();
        {
            let mut enc = png::Encoder::new(&mut out, self.width as u32, self.height as u32);
            enc.set_color(png::ColorType::Rgba);
            enc.set_depth(png::BitDepth::Eight);
            let mut w = enc.write_header()?;
            w.write_image_data(&self.pixels)?;
            w.finish()?;
        }
        Ok(out)
    }
}

/// One series of a chart: a name, and per x position a mean and a spread.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend name.
    pub name: String,
    /// (mean, std) per group or point.
    pub values: Vec<(f64, f64)>,
    /// Its colour, the same in every chart it appears in (`None`: by
    /// position, from [`PALETTE`]).
    pub color: Option<Rgb>,
}

impl Series {
    fn color_at(&self, k: usize) -> Rgb {
        self.color.unwrap_or(PALETTE[k % PALETTE.len()])
    }
}

struct Frame {
    left: f64,
    right: f64,
    top: f64,
    bottom: f64,
    y0: f64,
    y1: f64,
}

impl Frame {
    fn y(&self, v: f64) -> f64 {
        self.bottom - (v - self.y0) / (self.y1 - self.y0) * (self.bottom - self.top)
    }
}

fn nice_step(span: f64) -> f64 {
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    for m in [1.0, 2.0, 2.5, 5.0, 10.0] {
        if m * mag >= raw {
            return m * mag;
        }
    }
    10.0 * mag
}

fn axes(c: &mut Canvas, title: &str, x_label: &str, y_label: &str, y0: f64, y1: f64) -> Frame {
    let f = Frame {
        left: 90.0,
        right: c.width as f64 - 30.0,
        top: 60.0,
        bottom: c.height as f64 - 70.0,
        y0,
        y1,
    };
    c.text(
        ((c.width as i64) - Canvas::text_width(title, 2)) / 2,
        18,
        title,
        2,
        BLACK,
    );
    let step = nice_step(y1 - y0);
    let mut v = (y0 / step).ceil() * step;
    while v <= y1 + 1e-9 {
        let y = f.y(v);
        c.line(f.left, y, f.right, y, 1, GRID, 0);
        let label = if step >= 1.0 {
            format!("{v:.0}")
        } else {
            format!("{v:.1}")
        };
        c.text(
            f.left as i64 - 8 - Canvas::text_width(&label, 2),
            y as i64 - 7,
            &label,
            2,
            BLACK,
        );
        v += step;
    }
    c.line(f.left, f.top, f.left, f.bottom, 2, BLACK, 0);
    c.line(f.left, f.bottom, f.right, f.bottom, 2, BLACK, 0);
    let xl = Canvas::text_width(x_label, 2);
    c.text(
        ((f.left + f.right) / 2.0) as i64 - xl / 2,
        c.height as i64 - 28,
        x_label,
        2,
        BLACK,
    );
    let yl = Canvas::text_width(y_label, 2);
    c.text_vertical(
        14,
        ((f.top + f.bottom) / 2.0) as i64 + yl / 2,
        y_label,
        2,
        BLACK,
    );
    f
}

fn legend(c: &mut Canvas, f: &Frame, series: &[Series]) {
    let mut x = f.left as i64 + 10;
    let y = f.top as i64 - 22;
    for (k, s) in series.iter().enumerate() {
        let (n, col) = (s.name.as_str(), s.color_at(k));
        c.rect(x, y, x + 14, y + 12, col);
        c.text(x + 20, y, n, 2, BLACK);
        x += 20 + Canvas::text_width(n, 2) + 24;
    }
}

fn range(series: &[Series], extra: &[f64], floor_zero: bool) -> (f64, f64) {
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for s in series {
        for (m, sd) in &s.values {
            if m.is_finite() {
                lo = lo.min(m - sd);
                hi = hi.max(m + sd);
            }
        }
    }
    for e in extra {
        lo = lo.min(*e);
        hi = hi.max(*e);
    }
    if !lo.is_finite() || !hi.is_finite() {
        return (0.0, 1.0);
    }
    if floor_zero {
        lo = lo.min(0.0);
    }
    let pad = (hi - lo).max(1e-9) * 0.08;
    (if floor_zero { lo } else { lo - pad }, hi + pad)
}

/// Grouped bars with ±std whiskers; `reference[g]` draws a dashed mark across
/// group g (e.g. the object length); `hlines` draws dashed lines across the chart.
#[allow(clippy::too_many_arguments)]
pub fn bar_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    groups: &[String],
    series: &[Series],
    reference: Option<&[f64]>,
    hlines: &[f64],
    y_floor_zero: bool,
) -> Canvas {
    let mut c = Canvas::new(900, 520);
    let mut extra: Vec<f64> = reference.map(|r| r.to_vec()).unwrap_or_default();
    extra.extend_from_slice(hlines);
    let (y0, y1) = range(series, &extra, y_floor_zero);
    let f = axes(&mut c, title, x_label, y_label, y0, y1);
    let gw = (f.right - f.left) / groups.len().max(1) as f64;
    let bw = gw * 0.8 / series.len().max(1) as f64;
    for h in hlines {
        c.line(f.left, f.y(*h), f.right, f.y(*h), 2, [150, 150, 150], 8);
    }
    for (g, name) in groups.iter().enumerate() {
        let gx = f.left + g as f64 * gw + gw * 0.1;
        for (k, s) in series.iter().enumerate() {
            let Some(&(m, sd)) = s.values.get(g) else {
                continue;
            };
            if !m.is_finite() {
                continue;
            }
            let col = s.color_at(k);
            let x0 = gx + k as f64 * bw + 2.0;
            let x1 = gx + (k + 1) as f64 * bw - 2.0;
            let base = f.y(y0.max(0.0).min(y1));
            c.rect(x0 as i64, f.y(m) as i64, x1 as i64, base as i64, col);
            let xm = (x0 + x1) / 2.0;
            c.line(xm, f.y(m - sd), xm, f.y(m + sd), 2, BLACK, 0);
            c.line(xm - 6.0, f.y(m - sd), xm + 6.0, f.y(m - sd), 2, BLACK, 0);
            c.line(xm - 6.0, f.y(m + sd), xm + 6.0, f.y(m + sd), 2, BLACK, 0);
        }
        if let Some(r) = reference.and_then(|r| r.get(g)) {
            c.line(gx - 4.0, f.y(*r), gx + gw * 0.8 + 4.0, f.y(*r), 3, BLACK, 6);
        }
        let lw = Canvas::text_width(name, 2);
        c.text(
            (gx + gw * 0.4) as i64 - lw / 2,
            f.bottom as i64 + 10,
            name,
            2,
            BLACK,
        );
    }
    legend(&mut c, &f, series);
    c
}

/// Lines through (x, mean) with ±std whiskers, one per series.
pub fn line_chart(
    title: &str,
    x_label: &str,
    y_label: &str,
    xs: &[f64],
    series: &[Series],
) -> Canvas {
    let mut c = Canvas::new(900, 520);
    let (y0, y1) = range(series, &[], true);
    let f = axes(&mut c, title, x_label, y_label, y0, y1);
    let (xmin, xmax) = xs
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
            (a.min(*x), b.max(*x))
        });
    let span = (xmax - xmin).max(1e-9);
    let px = |x: f64| f.left + 30.0 + (x - xmin) / span * (f.right - f.left - 60.0);
    for x in xs {
        let label = format!("{x:.0}");
        let lw = Canvas::text_width(&label, 2);
        c.text(
            px(*x) as i64 - lw / 2,
            f.bottom as i64 + 10,
            &label,
            2,
            BLACK,
        );
    }
    for (k, s) in series.iter().enumerate() {
        let col = s.color_at(k);
        let off = (k as f64 - (series.len() as f64 - 1.0) / 2.0) * 6.0;
        let mut prev: Option<(f64, f64)> = None;
        for (x, &(m, sd)) in xs.iter().zip(&s.values) {
            let (xx, yy) = (px(*x) + off, f.y(m));
            c.line(xx, f.y(m - sd), xx, f.y(m + sd), 2, col, 0);
            c.rect(
                xx as i64 - 4,
                yy as i64 - 4,
                xx as i64 + 4,
                yy as i64 + 4,
                col,
            );
            if let Some((a, b)) = prev {
                c.line(a, b, xx, yy, 3, col, 0);
            }
            prev = Some((xx, yy));
        }
    }
    legend(&mut c, &f, series);
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bars_are_drawn_where_their_values_say() {
        let s = vec![Series {
            name: "a".into(),
            values: vec![(10.0, 0.0), (20.0, 0.0)],
            color: None,
        }];
        let c = bar_chart(
            "T",
            "X",
            "Y",
            &["1".into(), "2".into()],
            &s,
            None,
            &[],
            true,
        );
        // Bar 2 is twice as tall as bar 1: count coloured pixels in each group's column.
        let f_bottom = c.height - 70;
        let col = |x: usize| {
            (60..f_bottom)
                .filter(|&y| c.get(x, y) == PALETTE[0])
                .count()
        };
        let gw = (c.width as f64 - 30.0 - 90.0) / 2.0;
        let x1 = (90.0 + gw * 0.5) as usize;
        let x2 = (90.0 + gw * 1.5) as usize;
        let (h1, h2) = (col(x1) as f64, col(x2) as f64);
        assert!(h1 > 10.0 && (h2 / h1 - 2.0).abs() < 0.05, "{h1} {h2}");
        let png = c.to_png().unwrap_or_default();
        assert_eq!(&png[1..4], b"PNG");
    }

    #[test]
    fn text_draws_ink() {
        let mut c = Canvas::new(40, 12);
        c.text(1, 1, "A1", 1, BLACK);
        let ink = c.pixels.chunks(4).filter(|p| p[0] == BLACK[0]).count();
        assert!(ink > 10);
    }
}

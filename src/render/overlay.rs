//! Text over a rendered frame, drawn on the CPU in the typeface of
//! [`glovemap_scene::raster`]: titles, view captions, callouts with leader lines,
//! axis labels at their projected anchors, scale bars, view borders and the
//! legend with its colour bar. Every size is proportional to the picture, so a
//! 640 × 360 thumbnail and a 3840 × 2160 print read alike. Deterministic to the
//! pixel, whatever the GPU. (The viewer draws the same items with egui.)

use glam::DVec3;
use glovemap_scene::raster::{nice_ticks, tick_label, Canvas};
use glovemap_scene::{Camera, Colormap, Frame, LabelStyle, Legend, View};

const INK: [u8; 3] = [30, 30, 30];

/// Text size (px, ascent to descent) for a picture: 2.4 % of its height, or of
/// the height a 16:9 picture of its width would have if that is less; never
/// below 10.5 px.
pub fn text_px(width: usize, height: usize) -> f64 {
    let h = (height as f64).min(width as f64 * 9.0 / 16.0);
    (h * 0.024).max(10.5)
}

/// Width of lines drawn over the picture (leaders, bars, borders), px.
fn line_px(s: f64) -> i64 {
    (s / 9.0).round().max(1.0) as i64
}

fn shade_box(c: &mut Canvas, x0: i64, y0: i64, x1: i64, y1: i64) {
    for y in y0.max(0)..y1.min(c.height as i64) {
        for x in x0.max(0)..x1.min(c.width as i64) {
            let i = (y as usize * c.width + x as usize) * 4;
            for k in 0..3 {
                c.pixels[i + k] = ((c.pixels[i + k] as u32 + 3 * 255) / 4) as u8;
            }
        }
    }
}

/// The box `boxed_text` shades: (x0, y0, x1, y1).
fn text_box(x: i64, y: i64, text: &str, s: f64) -> (i64, i64, i64, i64) {
    let pad = (s * 0.2).round() as i64;
    (
        x - pad,
        y - pad,
        x + Canvas::text_width(text, s) + pad,
        y + Canvas::text_height(s) + pad,
    )
}

/// Text at (x, y) on a lightened box a little larger all round.
fn boxed_text(c: &mut Canvas, x: i64, y: i64, text: &str, s: f64, color: [u8; 3]) {
    let (x0, y0, x1, y1) = text_box(x, y, text, s);
    shade_box(c, x0, y0, x1, y1);
    c.text(x, y, text, s, color);
}

/// Pixels per mm at the camera's target distance in a view `h` px high.
pub fn px_per_mm(camera: &Camera, w: f64, h: f64) -> Option<f64> {
    let fwd = (camera.target - camera.eye()).normalize_or(DVec3::X);
    let right = fwd.cross(DVec3::Z).normalize_or(DVec3::Y);
    let a = camera.project(camera.target, w, h)?;
    let b = camera.project(camera.target + right * 10.0, w, h)?;
    let d = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt() / 10.0;
    (d.is_finite() && d > 0.0).then_some(d)
}

/// Draws every text item of `frame` onto `canvas` (the frame's own render).
pub fn draw(canvas: &mut Canvas, frame: &Frame) {
    let (w, h) = (canvas.width as f64, canvas.height as f64);
    let s = text_px(canvas.width, canvas.height);
    for v in &frame.views {
        draw_view(canvas, v, s);
    }
    if let Some(t) = &frame.title {
        let tw = Canvas::text_width(t, s * 1.1);
        let tx = ((w as i64 - tw) / 2).max(2);
        let ty = (h as i64 - Canvas::text_height(s * 1.1) - (s * 0.4) as i64).max(0);
        boxed_text(canvas, tx, ty, t, s * 1.1, INK);
    }
    if let Some(l) = &frame.legend {
        legend(canvas, l, s);
    }
}

/// Where a callout goes: its anchor's pixel, its text's top-left and the box
/// drawn behind the text (x0, y0, x1, y1), px in the picture.
#[derive(Debug, Clone, PartialEq)]
pub struct Callout<'a> {
    /// The anchor's pixel.
    pub anchor: (f64, f64),
    /// The text's top-left.
    pub text_at: (i64, i64),
    /// The shaded box behind the text.
    pub bounds: (i64, i64, i64, i64),
    /// The text.
    pub text: &'a str,
    /// Its colour.
    pub color: [u8; 3],
}

/// The callouts of a view in a `width` × `height` picture at text size `s`:
/// listed down the view's right edge under its caption, one line each, so that they never
/// overlap however close their anchors are; a callout whose anchor is off
/// the view is left out.
pub fn callouts(v: &View, s: f64, width: usize, height: usize) -> Vec<Callout<'_>> {
    let (w, h) = (width as f64, height as f64);
    let [fx, fy, fw, fh] = v.rect;
    let (x0, y0) = ((fx * w).round(), (fy * h).round());
    let (vw, vh) = ((fw * w).round(), (fh * h).round());
    let margin = (s * 0.5) as i64;
    let lh = Canvas::text_height(s) + (s * 0.45) as i64;
    // Below the caption's lines (as wrapped), so that the two never meet.
    let caption_lines = v.caption.as_deref().map_or(0, |c| {
        c.lines()
            .map(|l| wrap(l, s, vw as i64 - 2 * margin).len())
            .sum::<usize>()
    });
    let mut cy = y0 as i64 + margin + lh * caption_lines as i64 + (s * 0.5) as i64;
    let mut out = Vec::new();
    for l in v
        .scene
        .labels
        .iter()
        .filter(|l| l.style == LabelStyle::Callout)
    {
        let Some((px, py)) = v
            .camera
            .project(l.anchor, vw, vh)
            .map(|(px, py)| (x0 + px, y0 + py))
            .filter(|&(px, py)| px >= x0 && py >= y0 && px < x0 + vw && py < y0 + vh)
        else {
            continue;
        };
        let tx = (x0 + vw) as i64 - margin - Canvas::text_width(&l.text, s);
        out.push(Callout {
            anchor: (px, py),
            text_at: (tx, cy),
            bounds: text_box(tx, cy, &l.text, s),
            text: &l.text,
            color: l.color.rgb_bytes(),
        });
        cy += lh;
    }
    out
}

fn draw_view(canvas: &mut Canvas, v: &View, s: f64) {
    let (w, h) = (canvas.width as f64, canvas.height as f64);
    let [fx, fy, fw, fh] = v.rect;
    let (x0, y0) = ((fx * w).round(), (fy * h).round());
    let (vw, vh) = ((fw * w).round(), (fh * h).round());
    let lw = line_px(s);
    let inside = |px: f64, py: f64| px >= x0 && py >= y0 && px < x0 + vw && py < y0 + vh;
    let project = |p: DVec3| {
        v.camera
            .project(p, vw, vh)
            .map(|(px, py)| (x0 + px, y0 + py))
            .filter(|&(px, py)| inside(px, py))
    };
    let lh = Canvas::text_height(s) + (s * 0.45) as i64;
    // Axis labels: centred on their anchors.
    let small = s * 0.85;
    for l in v
        .scene
        .labels
        .iter()
        .filter(|l| l.style == LabelStyle::Axis)
    {
        if let Some((px, py)) = project(l.anchor) {
            let tw = Canvas::text_width(&l.text, small);
            let th = Canvas::text_height(small);
            canvas.text(
                px as i64 - tw / 2,
                py as i64 - th / 2,
                &l.text,
                small,
                l.color.rgb_bytes(),
            );
        }
    }
    let margin = (s * 0.5) as i64;
    // Annotation arrows over everything: a shaft and a two-stroke head.
    for p in &v.scene.pointers {
        let (Some(a), Some(b)) = (project(p.from), project(p.to)) else {
            continue;
        };
        let c = p.color.rgb_bytes();
        canvas.line(a.0, a.1, b.0, b.1, 2 * lw, c, 0);
        let (dx, dy) = (b.0 - a.0, b.1 - a.1);
        let len = (dx * dx + dy * dy).sqrt();
        if len > 1.0 {
            let (ux, uy) = (dx / len, dy / len);
            let head = (s * 0.6).min(len * 0.5);
            for side in [-1.0, 1.0] {
                let (hx, hy) = (
                    b.0 - head * (ux * 0.87 - side * uy * 0.5),
                    b.1 - head * (uy * 0.87 + side * ux * 0.5),
                );
                canvas.line(b.0, b.1, hx, hy, 2 * lw, c, 0);
            }
        }
    }
    // Callouts: a column at the view's right under the caption, each joined
    // to its anchor.
    for c in callouts(v, s, canvas.width, canvas.height) {
        let (px, py) = c.anchor;
        let (bx0, by0, _, by1) = c.bounds;
        canvas.line(px, py, bx0 as f64, (by0 + by1) as f64 * 0.5, lw, c.color, 0);
        canvas.rect(
            px as i64 - 2 * lw,
            py as i64 - 2 * lw,
            px as i64 + 2 * lw,
            py as i64 + 2 * lw,
            c.color,
        );
        boxed_text(canvas, c.text_at.0, c.text_at.1, c.text, s, c.color);
    }
    if let Some(cap) = &v.caption {
        let room = vw as i64 - 2 * margin;
        for (k, line) in cap.lines().flat_map(|l| wrap(l, s, room)).enumerate() {
            let (tx, ty) = (x0 as i64 + margin, y0 as i64 + margin + lh * k as i64);
            boxed_text(canvas, tx, ty, &line, s, INK);
        }
    }
    if let (Some(mm), Some(ppm)) = (v.scale_bar_mm, px_per_mm(&v.camera, vw, vh)) {
        let len = mm * ppm;
        let bx = x0 + margin as f64;
        // Above the picture's title line.
        let by = y0 + vh - margin as f64 - s * 2.2;
        canvas.rect(
            bx as i64,
            by as i64 - lw,
            (bx + len) as i64,
            by as i64 + lw,
            INK,
        );
        for x in [bx, bx + len] {
            canvas.rect(
                x as i64 - lw / 2,
                (by - s * 0.4) as i64,
                x as i64 + (lw - 1) / 2 + 1,
                (by + s * 0.4) as i64,
                INK,
            );
        }
        let t = format!("{} mm", fmt_len(mm));
        boxed_text(
            canvas,
            (bx + len) as i64 + margin,
            (by - Canvas::text_height(s) as f64 * 0.55) as i64,
            &t,
            s,
            INK,
        );
    }
    if let Some(b) = v.border {
        let t = 2 * lw;
        let (ax, ay) = (x0 as i64, y0 as i64);
        let (bx, by) = ((x0 + vw) as i64 - 1, (y0 + vh) as i64 - 1);
        let c = b.rgb_bytes();
        canvas.rect(ax, ay, bx, ay + t - 1, c);
        canvas.rect(ax, by - t + 1, bx, by, c);
        canvas.rect(ax, ay, ax + t - 1, by, c);
        canvas.rect(bx - t + 1, ay, bx, by, c);
    }
}

/// A line broken at spaces into lines at most `room` px wide (a word wider
/// than that stays whole).
pub fn wrap(line: &str, s: f64, room: i64) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut cur = String::new();
    for word in line.split(' ') {
        let next = if cur.is_empty() {
            word.to_string()
        } else {
            format!("{cur} {word}")
        };
        if !cur.is_empty() && Canvas::text_width(&next, s) > room {
            out.push(std::mem::replace(&mut cur, word.to_string()));
        } else {
            cur = next;
        }
    }
    out.push(cur);
    out
}

/// A length as written on a scale bar: no trailing zeros.
fn fmt_len(v: f64) -> String {
    if v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v}")
    }
}

fn legend(c: &mut Canvas, l: &Legend, s: f64) {
    let (w, h) = (c.width as i64, c.height as i64);
    let lw = line_px(s);
    let pad = (s * 0.4) as i64;
    let th = Canvas::text_height(s);
    let has_bar = !matches!(l.colormap, Colormap::Solid(_));
    let bar_h = ((h / 3) as f64).max(s * 5.0) as i64;
    let bar_w = (s * 0.9) as i64;
    let (ticks, step) = if has_bar {
        nice_ticks(l.min, l.max, 5)
    } else {
        (Vec::new(), 1.0)
    };
    let labels: Vec<String> = ticks.iter().map(|t| tick_label(*t, step)).collect();
    let text_w = labels
        .iter()
        .map(|t| Canvas::text_width(t, s))
        .max()
        .unwrap_or(0);
    let entry_w = l
        .entries
        .iter()
        .map(|(n, _)| Canvas::text_width(n, s) + (s * 1.3) as i64)
        .max()
        .unwrap_or(0);
    let title_w = Canvas::text_width(&l.title, s);
    let box_w = (bar_w + 3 * pad + text_w).max(entry_w).max(title_w) + 2 * pad;
    let entry_h = th + pad / 2;
    let box_h =
        th + 2 * pad + if has_bar { bar_h + th } else { 0 } + l.entries.len() as i64 * entry_h;
    // Bottom right, above the title line: captions live at the views' top left.
    let x0 = w - box_w - pad;
    let y0 = (h - box_h - 2 * th - pad).max(0);
    shade_box(c, x0, y0, x0 + box_w, y0 + box_h);
    let mut y = y0 + pad;
    c.text(x0 + pad, y, &l.title, s, INK);
    y += th + th / 2;
    if has_bar {
        let bx = x0 + pad;
        for k in 0..bar_h {
            let t = 1.0 - k as f64 / (bar_h - 1).max(1) as f64;
            let col = l.colormap.sample(t).rgb_bytes();
            c.rect(bx, y + k, bx + bar_w, y + k, col);
        }
        let span = (l.max - l.min).max(1e-12);
        for (t, label) in ticks.iter().zip(&labels) {
            let ty = y + ((1.0 - (t - l.min) / span) * (bar_h - 1) as f64).round() as i64;
            c.rect(
                bx + bar_w,
                ty - lw / 2,
                bx + bar_w + pad,
                ty + (lw - 1) / 2,
                INK,
            );
            c.text(bx + bar_w + 2 * pad, ty - th / 2, label, s, INK);
        }
        y += bar_h + th / 2;
    }
    for (name, col) in &l.entries {
        let sq = (s * 0.7) as i64;
        let sy = y + (th - sq) / 2;
        c.rect(x0 + pad, sy, x0 + pad + sq, sy + sq, col.rgb_bytes());
        c.text(x0 + pad + sq + pad, y, name, s, INK);
        y += entry_h;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn text_grows_with_the_picture() {
        assert!((text_px(1280, 720) - 17.28).abs() < 1e-9);
        assert!((text_px(3840, 2160) / text_px(1280, 720) - 3.0).abs() < 1e-9);
        assert_eq!(text_px(640, 360), 10.5);
        // A tall picture is sized by its width.
        assert_eq!(text_px(1280, 4000), text_px(1280, 720));
    }

    #[test]
    fn captions_wrap_at_spaces_within_the_room() {
        let line = "thumb 6.7 mm short of the object: gap (beyond the 3 mm the pads give)";
        let room = Canvas::text_width(line, 12.0) / 2;
        let lines = wrap(line, 12.0, room);
        assert!(lines.len() >= 2, "{lines:?}");
        assert!(lines.iter().all(|l| Canvas::text_width(l, 12.0) <= room));
        assert_eq!(lines.join(" "), line);
        assert_eq!(wrap("short", 12.0, 1000), vec!["short".to_string()]);
    }
}

//! Text over a rendered frame, drawn on the CPU with the 5×7 font of
//! [`glovemap_scene::raster`]: titles, view captions, labels at their projected anchors and
//! the colour legend. Deterministic to the pixel, whatever the GPU. (The viewer
//! draws the same items with egui.)

use glovemap_scene::raster::Canvas;
use glovemap_scene::{Colormap, Frame, Legend};

const INK: [u8; 3] = [30, 30, 30];

/// Pixel scale of text for a picture height.
pub fn text_scale(height: usize) -> i64 {
    if height >= 600 {
        2
    } else {
        1
    }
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

/// Text at (x, y) on a lightened box one font pixel wider all round.
fn boxed_text(c: &mut Canvas, x: i64, y: i64, text: &str, s: i64, color: [u8; 3]) {
    shade_box(
        c,
        x - s,
        y - s,
        x + Canvas::text_width(text, s) + s,
        y + 8 * s,
    );
    c.text(x, y, text, s, color);
}

/// Draws every text item of `frame` onto `canvas` (the frame's own render).
pub fn draw(canvas: &mut Canvas, frame: &Frame) {
    let (w, h) = (canvas.width as f64, canvas.height as f64);
    let s = text_scale(canvas.height);
    for v in &frame.views {
        let [fx, fy, fw, fh] = v.rect;
        let (x0, y0) = ((fx * w).round(), (fy * h).round());
        let (vw, vh) = ((fw * w).round(), (fh * h).round());
        for l in &v.scene.labels {
            if let Some((px, py)) = v.camera.project(l.anchor, vw, vh) {
                let (px, py) = (x0 + px, y0 + py);
                if px < x0 || py < y0 || px >= x0 + vw || py >= y0 + vh {
                    continue;
                }
                let text = l.text.to_uppercase();
                let tx = px as i64 + 6 * s;
                let ty = py as i64 - 10 * s;
                canvas.line(
                    px,
                    py,
                    tx as f64 - s as f64,
                    (ty + 7 * s) as f64,
                    1,
                    l.color.rgb_bytes(),
                    0,
                );
                boxed_text(canvas, tx, ty, &text, s, l.color.rgb_bytes());
            }
        }
        if let Some(cap) = &v.caption {
            // One line each, top left down.
            for (k, line) in cap.lines().enumerate() {
                let text = line.to_uppercase();
                let (tx, ty) = (x0 as i64 + 4 * s, y0 as i64 + 4 * s + 11 * s * k as i64);
                boxed_text(canvas, tx, ty, &text, s, INK);
            }
        }
    }
    if let Some(t) = &frame.title {
        let text = t.to_uppercase();
        let tw = Canvas::text_width(&text, s);
        let tx = ((w as i64 - tw) / 2).max(2);
        let ty = (h as i64 - 12 * s).max(0);
        shade_box(canvas, tx - 2 * s, ty - 2 * s, tx + tw + 2 * s, ty + 9 * s);
        canvas.text(tx, ty, &text, s, INK);
    }
    if let Some(l) = &frame.legend {
        legend(canvas, l, s);
    }
}

fn fmt(v: f64) -> String {
    if v.abs() >= 100.0 || v == v.round() {
        format!("{v:.0}")
    } else {
        format!("{v:.1}")
    }
}

fn legend(c: &mut Canvas, l: &Legend, s: i64) {
    let (w, h) = (c.width as i64, c.height as i64);
    let bar_h = (h / 3).max(40);
    let bar_w = 8 * s;
    let labels = [fmt(l.max), fmt(l.min), l.title.to_uppercase()];
    let text_w = labels
        .iter()
        .map(|t| Canvas::text_width(t, s))
        .max()
        .unwrap_or(0);
    let entry_w = l
        .entries
        .iter()
        .map(|(n, _)| Canvas::text_width(&n.to_uppercase(), s) + 10 * s)
        .max()
        .unwrap_or(0);
    let box_w = (bar_w + 4 * s + text_w).max(entry_w) + 8 * s;
    let has_bar = !matches!(l.colormap, Colormap::Solid(_));
    let box_h = 12 * s + if has_bar { bar_h + 4 * s } else { 0 } + l.entries.len() as i64 * 10 * s;
    // Bottom right, above the title line: captions live at the views' top left.
    let x0 = w - box_w - 4 * s;
    let y0 = (h - box_h - 16 * s).max(0);
    shade_box(c, x0, y0, x0 + box_w, y0 + box_h);
    let mut y = y0 + 3 * s;
    c.text(x0 + 4 * s, y, &labels[2], s, INK);
    y += 10 * s;
    if has_bar {
        for k in 0..bar_h {
            let t = 1.0 - k as f64 / (bar_h - 1).max(1) as f64;
            let col = l.colormap.sample(t).rgb_bytes();
            c.rect(x0 + 4 * s, y + k, x0 + 4 * s + bar_w, y + k, col);
        }
        c.text(x0 + 8 * s + bar_w, y, &labels[0], s, INK);
        c.text(x0 + 8 * s + bar_w, y + bar_h - 7 * s, &labels[1], s, INK);
        y += bar_h + 4 * s;
    }
    for (name, col) in &l.entries {
        c.rect(x0 + 4 * s, y, x0 + 10 * s, y + 6 * s, col.rgb_bytes());
        c.text(x0 + 13 * s, y, &name.to_uppercase(), s, INK);
        y += 10 * s;
    }
}

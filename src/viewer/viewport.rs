//! The 3D viewport inside egui: the renderer draws a [`Frame`] into a texture
//! that egui shows as an image; labels and captions are drawn by egui on top.

use egui_wgpu::RenderState;
use glam::DVec3;

use glovemap_render::{Gpu, Renderer, FORMAT};
use glovemap_scene::{Camera, Frame};

/// The GPU side of the viewport: our renderer on egui's device.
pub struct Viewport3d {
    gpu: Gpu,
    renderer: Renderer,
    /// The texture, the sRGB view the renderer draws into, the plain view egui
    /// samples (egui blends in gamma space: it must read the encoded bytes), size.
    target: Option<(
        wgpu::Texture,
        wgpu::TextureView,
        wgpu::TextureView,
        [u32; 2],
    )>,
    id: Option<egui::TextureId>,
    /// Milliseconds the last 3D render took on the CPU side (encode + submit).
    pub last_render_ms: f64,
    /// What the texture shows: a frame that has not changed is not drawn again.
    shown: Option<(Frame, bool)>,
    /// 3D renders so far (frames that changed).
    pub renders: u64,
}

impl Viewport3d {
    /// A viewport on the device of egui's render state.
    pub fn new(rs: &RenderState) -> Viewport3d {
        let gpu = Gpu::from_device(&rs.adapter, rs.device.clone(), rs.queue.clone());
        let renderer = Renderer::new(&gpu);
        Viewport3d {
            gpu,
            renderer,
            target: None,
            id: None,
            last_render_ms: 0.0,
            shown: None,
            renders: 0,
        }
    }

    /// Whether the adapter is a software rasterizer (MSAA off by default there).
    pub fn is_software(&self) -> bool {
        self.gpu.is_software()
    }

    /// The adapter, for the status line.
    pub fn describe(&self) -> String {
        self.gpu.describe()
    }

    /// Renders `frame` at `size` pixels and returns the texture egui shows.
    pub fn draw(
        &mut self,
        rs: &RenderState,
        frame: &Frame,
        size: [u32; 2],
        msaa: bool,
    ) -> egui::TextureId {
        let t0 = std::time::Instant::now();
        let size = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
        let fresh = self.target.as_ref().is_none_or(|t| t.3 != size);
        if fresh {
            let texture = self.gpu.device.create_texture(&wgpu::TextureDescriptor {
                label: Some("viewport"),
                size: wgpu::Extent3d {
                    width: size[0],
                    height: size[1],
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: 1,
                dimension: wgpu::TextureDimension::D2,
                format: FORMAT,
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING,
                view_formats: &[wgpu::TextureFormat::Rgba8Unorm],
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let plain = texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(wgpu::TextureFormat::Rgba8Unorm),
                ..Default::default()
            });
            self.target = Some((texture, view, plain, size));
        }
        let Some((_, view, plain, _)) = &self.target else {
            return egui::TextureId::default();
        };
        let unchanged = !fresh
            && self
                .shown
                .as_ref()
                .is_some_and(|(f, m)| *m == msaa && f == frame);
        if unchanged {
            if let Some(id) = self.id {
                return id;
            }
        }
        self.renderer
            .render_to(&self.gpu, frame, view, size[0], size[1], msaa);
        self.shown = Some((frame.clone(), msaa));
        self.renders += 1;
        let view = plain;
        let mut r = rs.renderer.write();
        let id = match self.id {
            Some(id) if fresh => {
                r.update_egui_texture_from_wgpu_texture(
                    &self.gpu.device,
                    view,
                    wgpu::FilterMode::Linear,
                    id,
                );
                id
            }
            Some(id) => id,
            None => r.register_native_texture(&self.gpu.device, view, wgpu::FilterMode::Linear),
        };
        self.id = Some(id);
        self.last_render_ms = t0.elapsed().as_secs_f64() * 1e3;
        id
    }
}

/// Mouse and keyboard on the viewport: drag orbits, right/middle drag or shift
/// drag pans, scroll zooms.
pub fn interact(
    response: &egui::Response,
    ui: &egui::Ui,
    camera: &mut Camera,
    extra_targets: &mut [DVec3],
) -> bool {
    let mut changed = false;
    let shift = ui.input(|i| i.modifiers.shift);
    if response.dragged_by(egui::PointerButton::Primary) && !shift {
        let d = response.drag_delta();
        camera.orbit(-d.x as f64 * 0.4, d.y as f64 * 0.4);
        changed = true;
    }
    if response.dragged_by(egui::PointerButton::Secondary)
        || response.dragged_by(egui::PointerButton::Middle)
        || (shift && response.dragged_by(egui::PointerButton::Primary))
    {
        let d = response.drag_delta();
        let h = response.rect.height().max(1.0) as f64;
        let before = camera.target;
        camera.pan(d.x as f64 / h, d.y as f64 / h);
        let delta = camera.target - before;
        for t in extra_targets.iter_mut() {
            *t += delta;
        }
        changed = true;
    }
    if response.hovered() {
        let scroll = ui.input(|i| i.smooth_scroll_delta.y);
        if scroll.abs() > 0.0 {
            camera.zoom((-scroll as f64 * 0.002).exp());
            changed = true;
        }
    }
    changed
}

/// The frame's legend at the viewport's bottom right: the colour bar with its
/// range, then the solid entries.
fn legend(painter: &egui::Painter, rect: egui::Rect, l: &glovemap_scene::Legend) {
    let font = egui::FontId::proportional(12.0);
    let ink = egui::Color32::from_gray(30);
    let bar = !matches!(l.colormap, glovemap_scene::Colormap::Solid(_));
    let rows = 1 + usize::from(bar) + l.entries.len();
    let size = egui::vec2(210.0, rows as f32 * 18.0 + 8.0);
    let r = egui::Rect::from_min_size(rect.max - size - egui::vec2(6.0, 6.0), size);
    painter.rect_filled(r, 3.0, egui::Color32::from_white_alpha(215));
    let mut y = r.min.y + 4.0;
    painter.text(
        egui::pos2(r.min.x + 6.0, y),
        egui::Align2::LEFT_TOP,
        &l.title,
        font.clone(),
        ink,
    );
    y += 18.0;
    if bar {
        let (x0, x1) = (r.min.x + 40.0, r.max.x - 40.0);
        let n = 32;
        for k in 0..n {
            let t = k as f64 / (n - 1) as f64;
            let [cr, cg, cb] = l.colormap.sample(t).rgb_bytes();
            let xa = x0 + (x1 - x0) * k as f32 / n as f32;
            painter.rect_filled(
                egui::Rect::from_min_max(
                    egui::pos2(xa, y + 2.0),
                    egui::pos2(xa + (x1 - x0) / n as f32 + 0.5, y + 12.0),
                ),
                0.0,
                egui::Color32::from_rgb(cr, cg, cb),
            );
        }
        painter.text(
            egui::pos2(x0 - 4.0, y + 7.0),
            egui::Align2::RIGHT_CENTER,
            format!("{:.0}", l.min),
            font.clone(),
            ink,
        );
        painter.text(
            egui::pos2(x1 + 4.0, y + 7.0),
            egui::Align2::LEFT_CENTER,
            format!("{:.0}", l.max),
            font.clone(),
            ink,
        );
        y += 18.0;
    }
    for (name, c) in &l.entries {
        let [cr, cg, cb] = c.rgb_bytes();
        painter.rect_filled(
            egui::Rect::from_min_size(egui::pos2(r.min.x + 6.0, y + 3.0), egui::vec2(10.0, 10.0)),
            0.0,
            egui::Color32::from_rgb(cr, cg, cb),
        );
        painter.text(
            egui::pos2(r.min.x + 22.0, y),
            egui::Align2::LEFT_TOP,
            name,
            font.clone(),
            ink,
        );
        y += 18.0;
    }
}

/// Draws the frame's captions, labels and markers' names with egui over the
/// viewport image at `rect`.
pub fn overlay(painter: &egui::Painter, rect: egui::Rect, frame: &Frame) {
    if let Some(l) = &frame.legend {
        legend(painter, rect, l);
    }
    let font = egui::FontId::proportional(13.0);
    for v in &frame.views {
        let [fx, fy, fw, fh] = v.rect;
        let r = egui::Rect::from_min_size(
            rect.min + egui::vec2(fx as f32 * rect.width(), fy as f32 * rect.height()),
            egui::vec2(fw as f32 * rect.width(), fh as f32 * rect.height()),
        );
        // Captions wrapped to the view; callouts listed down its right edge
        // under the caption, each with a leader line to its anchor, as the
        // headless overlay lays them out (they never overlap).
        let mut y = r.min.y + 4.0;
        if let Some(c) = &v.caption {
            let galley = painter.layout(
                c.clone(),
                font.clone(),
                egui::Color32::from_gray(30),
                (r.width() - 12.0).max(40.0),
            );
            y += galley.size().y + 6.0;
            painter.galley(
                r.min + egui::vec2(6.0, 4.0),
                galley,
                egui::Color32::from_gray(30),
            );
        }
        for p in &v.scene.pointers {
            let at = |q: glam::DVec3| {
                v.camera
                    .project(q, r.width() as f64, r.height() as f64)
                    .map(|(x, y)| r.min + egui::vec2(x as f32, y as f32))
            };
            if let (Some(a), Some(b)) = (at(p.from), at(p.to)) {
                let [cr, cg, cb] = p.color.rgb_bytes();
                painter.arrow(
                    a,
                    b - a,
                    egui::Stroke::new(2.0, egui::Color32::from_rgb(cr, cg, cb)),
                );
            }
        }
        for l in &v.scene.labels {
            let Some((x, yy)) = v
                .camera
                .project(l.anchor, r.width() as f64, r.height() as f64)
            else {
                continue;
            };
            let p = r.min + egui::vec2(x as f32, yy as f32);
            if !r.contains(p) {
                continue;
            }
            let [cr, cg, cb] = l.color.rgb_bytes();
            let color = egui::Color32::from_rgb(cr, cg, cb);
            match l.style {
                glovemap_scene::LabelStyle::Callout => {
                    let galley = painter.layout_no_wrap(l.text.clone(), font.clone(), color);
                    let at = egui::pos2(r.max.x - 6.0 - galley.size().x, y);
                    let mid = egui::pos2(at.x - 3.0, y + galley.size().y * 0.5);
                    painter.line_segment([p, mid], egui::Stroke::new(1.0, color));
                    painter.circle_filled(p, 2.5, color);
                    painter.rect_filled(
                        egui::Rect::from_min_size(at, galley.size()).expand(2.0),
                        2.0,
                        egui::Color32::from_white_alpha(190),
                    );
                    y += galley.size().y + 4.0;
                    painter.galley(at, galley, color);
                }
                glovemap_scene::LabelStyle::Axis => {
                    painter.text(p, egui::Align2::CENTER_CENTER, &l.text, font.clone(), color);
                }
            }
        }
    }
}

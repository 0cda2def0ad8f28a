//! The 3D viewport inside egui: the renderer draws a [`Frame`] into a texture,
//! which a paint callback copies into egui's render pass texel for pixel
//! (`shaders/blit.wgsl`); labels and captions are drawn by egui on top.

use egui_wgpu::RenderState;
use glam::DVec3;

use glovemap_render::{Detail, Gpu, Renderer, BLIT_WGSL, FORMAT};
use glovemap_scene::{Camera, Frame};

/// The GPU side of the viewport: our renderer on egui's device.
pub struct Viewport3d {
    gpu: Gpu,
    renderer: Renderer,
    /// Whether the copy encodes to sRGB itself (see [`Blit::new`]).
    encode: bool,
    /// The texture, the sRGB view the renderer draws into, size.
    target: Option<(wgpu::Texture, wgpu::TextureView, [u32; 2])>,
    /// Milliseconds the last 3D render took on the CPU side (encode + submit).
    pub last_render_ms: f64,
    /// The GPU time of the 3D view's passes in a recent frame (see
    /// [`Renderer::gpu_reading`], read once a drawn frame); `None` until one
    /// came back or where the device has no timestamp queries.
    pub last_gpu: Option<glovemap_render::GpuReading>,
    /// What the texture shows: a frame that has not changed is not drawn again.
    shown: Option<(Frame, bool)>,
    /// 3D renders so far (frames that changed).
    pub renders: u64,
}

/// The copy's pipeline and the texture it reads, kept in egui-wgpu's
/// callback resources (the paint callback reaches them there).
struct Blit {
    pipeline: wgpu::RenderPipeline,
    layout: wgpu::BindGroupLayout,
    /// The viewport texture, bound; `None` until the first render.
    source: Option<wgpu::BindGroup>,
}

impl Blit {
    /// `encode`: the target is plain and the texture is read through its
    /// sRGB view, so the shader encodes (see `shaders/blit.wgsl`).
    fn new(device: &wgpu::Device, target: wgpu::TextureFormat, encode: bool) -> Blit {
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("blit"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::FRAGMENT,
                ty: wgpu::BindingType::Texture {
                    sample_type: wgpu::TextureSampleType::Float { filterable: false },
                    view_dimension: wgpu::TextureViewDimension::D2,
                    multisampled: false,
                },
                count: None,
            }],
        });
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("blit.wgsl"),
            source: wgpu::ShaderSource::Wgsl(BLIT_WGSL.into()),
        });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("blit"),
            bind_group_layouts: &[Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("blit"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState {
                module: &shader,
                entry_point: Some("vs_main"),
                compilation_options: Default::default(),
                buffers: &[],
            },
            fragment: Some(wgpu::FragmentState {
                module: &shader,
                entry_point: Some(if encode { "fs_encode" } else { "fs_main" }),
                compilation_options: Default::default(),
                targets: &[Some(wgpu::ColorTargetState {
                    format: target,
                    blend: None,
                    write_mask: wgpu::ColorWrites::ALL,
                })],
            }),
            primitive: wgpu::PrimitiveState::default(),
            depth_stencil: None,
            multisample: wgpu::MultisampleState::default(),
            multiview_mask: None,
            cache: None,
        });
        Blit {
            pipeline,
            layout,
            source: None,
        }
    }
}

/// The paint callback that copies the viewport texture (see [`Blit`]).
struct BlitCallback;

impl egui_wgpu::CallbackTrait for BlitCallback {
    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        pass: &mut wgpu::RenderPass<'static>,
        resources: &egui_wgpu::CallbackResources,
    ) {
        if let Some(Blit {
            pipeline,
            source: Some(source),
            ..
        }) = resources.get::<Blit>()
        {
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, source, &[]);
            pass.draw(0..3, 0..1);
        }
    }
}

impl Viewport3d {
    /// A viewport on the device of egui's render state.
    pub fn new(rs: &RenderState) -> Viewport3d {
        let gpu = Gpu::from_device(&rs.adapter, rs.device.clone(), rs.queue.clone());
        // A software rasterizer pays for triangles: coarser round meshes.
        let detail = if gpu.is_software() {
            Detail::Interactive
        } else {
            Detail::Figure
        };
        let renderer = Renderer::with_detail(&gpu, detail);
        // A plain window reads the texture's bytes through a plain view,
        // where the device has view formats (not GL); else the copy encodes.
        let encode = !rs.target_format.is_srgb()
            && !rs
                .adapter
                .get_downlevel_capabilities()
                .flags
                .contains(wgpu::DownlevelFlags::VIEW_FORMATS);
        let blit = Blit::new(&rs.device, rs.target_format, encode);
        rs.renderer.write().callback_resources.insert(blit);
        Viewport3d {
            gpu,
            renderer,
            encode,
            target: None,
            last_render_ms: 0.0,
            last_gpu: None,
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

    /// Whether the frame shown has point clouds that every redraw draws
    /// again, for want of the renderer's kept layer (GL: see
    /// [`Renderer::static_layer_available`]).
    pub fn redraws_clouds(&self) -> bool {
        !self.renderer.static_layer_available()
            && self
                .shown
                .as_ref()
                .is_some_and(|(f, _)| f.views.iter().any(|v| !v.scene.clouds.is_empty()))
    }

    /// Whether the device times the 3D passes.
    pub fn times_gpu(&self) -> bool {
        self.renderer.times_gpu()
    }

    /// Renders `frame` at `size` pixels (unless the texture already shows it)
    /// and returns the paint callback that puts it in `rect`.
    pub fn draw(
        &mut self,
        rs: &RenderState,
        frame: &Frame,
        size: [u32; 2],
        msaa: bool,
        rect: egui::Rect,
    ) -> egui::PaintCallback {
        let t0 = std::time::Instant::now();
        let callback = egui_wgpu::Callback::new_paint_callback(rect, BlitCallback);
        let size = [size[0].clamp(1, 8192), size[1].clamp(1, 8192)];
        let fresh = self.target.as_ref().is_none_or(|t| t.2 != size);
        if fresh {
            // The window's format decides which view the copy reads: a
            // plain (gamma) target takes the encoded bytes as they are, an
            // sRGB target the decoded values, which it encodes again (and so
            // does the copy's shader for a plain target without view formats).
            let plain = wgpu::TextureFormat::Rgba8Unorm;
            let read = if rs.target_format.is_srgb() || self.encode {
                FORMAT
            } else {
                plain
            };
            let extra = [plain];
            let view_formats: &[wgpu::TextureFormat] = if read == FORMAT { &[] } else { &extra };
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
                // COPY_DST: frames with clouds start from the renderer's
                // static layer, copied in.
                usage: wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::TEXTURE_BINDING
                    | wgpu::TextureUsages::COPY_DST,
                view_formats,
            });
            let view = texture.create_view(&wgpu::TextureViewDescriptor::default());
            let read_view = texture.create_view(&wgpu::TextureViewDescriptor {
                format: Some(read),
                ..Default::default()
            });
            let mut r = rs.renderer.write();
            if let Some(blit) = r.callback_resources.get_mut::<Blit>() {
                blit.source = Some(rs.device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("viewport"),
                    layout: &blit.layout,
                    entries: &[wgpu::BindGroupEntry {
                        binding: 0,
                        resource: wgpu::BindingResource::TextureView(&read_view),
                    }],
                }));
            }
            self.target = Some((texture, view, size));
        }
        let Some((_, view, _)) = &self.target else {
            return callback;
        };
        let unchanged = !fresh
            && self
                .shown
                .as_ref()
                .is_some_and(|(f, m)| *m == msaa && f == frame);
        if !unchanged {
            self.renderer
                .render_to(&self.gpu, frame, view, size[0], size[1], msaa);
            self.shown = Some((frame.clone(), msaa));
            self.renders += 1;
            self.last_render_ms = t0.elapsed().as_secs_f64() * 1e3;
        }
        self.last_gpu = self.renderer.gpu_reading(&self.gpu);
        callback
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

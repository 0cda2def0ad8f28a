//! The GPU time of egui's own pass (its clear, panels, text, plots and the copy
//! of the 3D view), from the pass's beginning and end timestamps: the vendored
//! egui-wgpu's painter writes them into the query set of a
//! [`egui_wgpu::PassTimestamps`] in its callback resources (vendor/README.md).
//! Timestamps written by draw calls inside the pass would not do: llvmpipe
//! rasterizes a pass after its last draw, so they bracket nothing.
//!
//! The read-back is the renderer's [`GpuTimer`]; only the moments differ from
//! the 3D view's, because eframe records the pass and submits it: a paint
//! callback's `prepare`, which records into egui's encoder before the pass,
//! resolves the last frame's stamps, and the next frame's maps them once that
//! encoder has been submitted. Only on devices with
//! [`wgpu::Features::TIMESTAMP_QUERY`] (eframe's device asks for it where the
//! adapter has it, see `timed_device`).

use egui_wgpu::{CallbackResources, CallbackTrait, RenderState, ScreenDescriptor};
use glovemap_render::{GpuReading, GpuTimer};

/// The timer and where its current measurement is, kept in egui-wgpu's
/// callback resources.
pub(crate) struct PassTimer {
    timer: GpuTimer,
    /// A slot whose resolve was recorded in the last frame's encoder, to be
    /// mapped now that it has been submitted.
    resolved: Option<usize>,
    /// Whether a pass has written the query set yet.
    written: bool,
}

impl PassTimer {
    /// Puts a timer, and the query set egui's pass writes, into the renderer's
    /// callback resources when the device has timestamp queries; false (and
    /// nothing installed) otherwise.
    pub(crate) fn install(rs: &RenderState) -> bool {
        let Some(timer) = GpuTimer::new(&rs.device, &rs.queue) else {
            return false;
        };
        let mut renderer = rs.renderer.write();
        renderer
            .callback_resources
            .insert(egui_wgpu::PassTimestamps {
                query_set: timer.query_set().clone(),
            });
        renderer.callback_resources.insert(PassTimer {
            timer,
            resolved: None,
            written: false,
        });
        true
    }

    /// The newest reading of egui's pass.
    pub(crate) fn last(rs: &RenderState) -> Option<GpuReading> {
        let r = rs.renderer.read();
        r.callback_resources.get::<PassTimer>()?.timer.latest()
    }

    /// The paint callback that advances the read-back each frame (it draws
    /// nothing).
    pub(crate) fn callback() -> egui::PaintCallback {
        let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1.0, 1.0));
        egui_wgpu::Callback::new_paint_callback(rect, StepCallback)
    }

    /// Advances the read-back by one frame, before this frame's pass (which
    /// writes the query set again: the resolve recorded here reads the last
    /// frame's stamps first).
    fn step(&mut self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        self.timer.collect(device);
        if !std::mem::replace(&mut self.written, true) {
            // The first frame: no pass has written the stamps yet.
            return;
        }
        if let Some(slot) = self.resolved.take() {
            self.timer.submitted(slot);
        } else if let Some((_, slot)) = self.timer.start() {
            self.timer.resolve(encoder, slot);
            self.resolved = Some(slot);
        }
    }
}

struct StepCallback;

impl CallbackTrait for StepCallback {
    fn prepare(
        &self,
        device: &wgpu::Device,
        _queue: &wgpu::Queue,
        _screen: &ScreenDescriptor,
        encoder: &mut wgpu::CommandEncoder,
        resources: &mut CallbackResources,
    ) -> Vec<wgpu::CommandBuffer> {
        if let Some(t) = resources.get_mut::<PassTimer>() {
            t.step(device, encoder);
        }
        Vec::new()
    }

    fn paint(
        &self,
        _info: egui::PaintCallbackInfo,
        _pass: &mut wgpu::RenderPass<'static>,
        _resources: &CallbackResources,
    ) {
    }
}

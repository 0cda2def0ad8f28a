//! The GPU time of egui's own pass (its clear, panels, text, plots and the copy
//! of the 3D view), from the pass's beginning and end timestamps: the vendored
//! egui-wgpu's painter writes them into the query set of a
//! [`egui_wgpu::PassTimestamps`] in its callback resources (vendor/README.md).
//! Timestamps written by draw calls inside the pass would not do: llvmpipe
//! rasterizes a pass after its last draw, so they bracket nothing.
//!
//! Only on devices with [`wgpu::Features::TIMESTAMP_QUERY`] (eframe's device
//! asks for it where the adapter has it, see `timed_device`). One frame in a
//! few is measured: a paint callback's `prepare`, which records into the egui
//! encoder before the pass, resolves the last frame's stamps; the next one
//! maps the read-back once that encoder has been submitted; a later one reads
//! it when the GPU is done, without waiting.

use std::sync::atomic::{AtomicU64, AtomicU8, Ordering};
use std::sync::Arc;

use egui_wgpu::{CallbackResources, CallbackTrait, RenderState, ScreenDescriptor};

/// Nothing in flight: the next frame is measured.
const IDLE: u8 = 0;
/// This frame's pass's stamps are the ones to read.
const ARMED: u8 = 1;
/// The stamps' resolve is recorded in this frame's encoder.
const RESOLVED: u8 = 2;
/// The read-back is being mapped.
const PENDING: u8 = 3;
/// The read-back is mapped.
const MAPPED: u8 = 4;

/// The timer, kept in egui-wgpu's callback resources.
pub(crate) struct PassTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    read: wgpu::Buffer,
    state: Arc<AtomicU8>,
    /// Nanoseconds a tick.
    period_ns: f64,
    /// The newest pass time, ms, as f64 bits.
    last_ms: AtomicU64,
    /// How many pass times have been read (0: none yet).
    measured: AtomicU64,
}

impl PassTimer {
    /// Puts a timer, and the query set egui's pass writes, into the renderer's
    /// callback resources when the device has timestamp queries; false (and
    /// nothing installed) otherwise.
    pub(crate) fn install(rs: &RenderState) -> bool {
        let device = &rs.device;
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return false;
        }
        let set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("egui pass time"),
            ty: wgpu::QueryType::Timestamp,
            count: 2,
        });
        let buffer = |label: &str, usage| {
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: 16,
                usage,
                mapped_at_creation: false,
            })
        };
        let mut renderer = rs.renderer.write();
        renderer
            .callback_resources
            .insert(egui_wgpu::PassTimestamps {
                query_set: set.clone(),
            });
        let timer = PassTimer {
            set,
            resolve: buffer(
                "egui pass time resolve",
                wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
            ),
            read: buffer(
                "egui pass time read",
                wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            ),
            state: Arc::new(AtomicU8::new(IDLE)),
            period_ns: rs.queue.get_timestamp_period() as f64,
            last_ms: AtomicU64::new(0),
            measured: AtomicU64::new(0),
        };
        renderer.callback_resources.insert(timer);
        true
    }

    /// The newest measured pass time, ms, with its number (1 for the first).
    pub(crate) fn last(rs: &RenderState) -> Option<(u64, f64)> {
        let r = rs.renderer.read();
        let t = r.callback_resources.get::<PassTimer>()?;
        let n = t.measured.load(Ordering::Acquire);
        (n > 0).then(|| (n, f64::from_bits(t.last_ms.load(Ordering::Acquire))))
    }

    /// The paint callback that advances the read-back each frame (it draws
    /// nothing).
    pub(crate) fn callback() -> egui::PaintCallback {
        let rect = egui::Rect::from_min_size(egui::Pos2::ZERO, egui::vec2(1.0, 1.0));
        egui_wgpu::Callback::new_paint_callback(rect, StepCallback)
    }

    /// Advances the read-back by one frame, before this frame's pass.
    fn step(&self, device: &wgpu::Device, encoder: &mut wgpu::CommandEncoder) {
        match self.state.load(Ordering::Acquire) {
            ARMED => {
                // Last frame's pass wrote the stamps.
                encoder.resolve_query_set(&self.set, 0..2, &self.resolve, 0);
                encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.read, 0, 16);
                self.state.store(RESOLVED, Ordering::Release);
            }
            RESOLVED => {
                // Last frame's encoder, with the copy, has been submitted.
                self.state.store(PENDING, Ordering::Release);
                let flag = self.state.clone();
                self.read.map_async(wgpu::MapMode::Read, .., move |r| {
                    flag.store(if r.is_ok() { MAPPED } else { IDLE }, Ordering::Release);
                });
            }
            PENDING => {
                let _ = device.poll(wgpu::PollType::Poll);
            }
            MAPPED => {
                // The read-back holds the stamps of the frame armed.
                let stamps = self
                    .read
                    .slice(..)
                    .get_mapped_range()
                    .ok()
                    .and_then(|view| {
                        let b: &[u8] = &view;
                        let word = |k: usize| {
                            b.get(8 * k..8 * k + 8)
                                .and_then(|w| <[u8; 8]>::try_from(w).ok())
                                .map(u64::from_le_bytes)
                        };
                        word(0).zip(word(1))
                    });
                self.read.unmap();
                if let Some((t0, t1)) = stamps {
                    if t1 >= t0 {
                        let ms = (t1 - t0) as f64 * self.period_ns / 1e6;
                        self.last_ms.store(ms.to_bits(), Ordering::Release);
                        self.measured.fetch_add(1, Ordering::AcqRel);
                    }
                }
                self.state.store(ARMED, Ordering::Release);
            }
            _ => self.state.store(ARMED, Ordering::Release),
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
        if let Some(t) = resources.get::<PassTimer>() {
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

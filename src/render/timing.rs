//! The GPU time of a pass, from timestamp queries, read back without waiting:
//! a frame's time arrives a frame or two after it was drawn. Only on devices
//! created with [`wgpu::Features::TIMESTAMP_QUERY`]. The renderer times its 3D
//! passes with it, the viewer egui's pass.

use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;

/// A read-back buffer's state.
const IDLE: u8 = 0;
const PENDING: u8 = 1;
const MAPPED: u8 = 2;

/// Read-back buffers in flight at most: a frame whose buffers are all busy
/// goes unmeasured (the last figure stays).
const SLOTS: usize = 3;

/// One pass time read back: its duration and its number among the readings
/// (1 for the first), so that a caller polling every frame counts each once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GpuReading {
    /// The pass's GPU time, ms.
    pub ms: f64,
    /// How many readings there have been, this one included.
    pub number: u64,
}

/// A pass's two timestamps (entries 0 and 1 of [`GpuTimer::query_set`]) and
/// the read-back buffers they are resolved into, one per frame in flight.
///
/// Per measured frame: [`GpuTimer::start`] picks a free read-back slot (the
/// pass then writes the query set), [`GpuTimer::resolve`] records the resolve
/// into that slot in an encoder recorded after the pass, [`GpuTimer::submitted`]
/// maps the slot once that encoder has been submitted, and
/// [`GpuTimer::collect`] reads every finished slot.
pub struct GpuTimer {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    reads: Vec<(wgpu::Buffer, Arc<AtomicU8>)>,
    /// Per slot, the number of the frame it holds.
    frames: Vec<u64>,
    submitted: u64,
    /// Nanoseconds a tick.
    period_ns: f64,
    last: Option<GpuReading>,
}

impl GpuTimer {
    /// A timer, when the device can write timestamps.
    pub fn new(device: &wgpu::Device, queue: &wgpu::Queue) -> Option<GpuTimer> {
        if !device.features().contains(wgpu::Features::TIMESTAMP_QUERY) {
            return None;
        }
        let set = device.create_query_set(&wgpu::QuerySetDescriptor {
            label: Some("pass time"),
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
        let resolve = buffer(
            "pass time resolve",
            wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
        );
        let reads = (0..SLOTS)
            .map(|_| {
                (
                    buffer(
                        "pass time read",
                        wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
                    ),
                    Arc::new(AtomicU8::new(IDLE)),
                )
            })
            .collect();
        Some(GpuTimer {
            set,
            resolve,
            reads,
            frames: vec![0; SLOTS],
            submitted: 0,
            period_ns: queue.get_timestamp_period() as f64,
            last: None,
        })
    }

    /// The query set, when a read-back buffer is free for this frame.
    pub fn start(&self) -> Option<(&wgpu::QuerySet, usize)> {
        let slot = self
            .reads
            .iter()
            .position(|(_, s)| s.load(Ordering::Acquire) == IDLE)?;
        Some((&self.set, slot))
    }

    /// The two-entry query set the pass writes (begin, end).
    pub fn query_set(&self) -> &wgpu::QuerySet {
        &self.set
    }

    /// Records the resolve of the frame's two stamps into its slot.
    pub fn resolve(&self, encoder: &mut wgpu::CommandEncoder, slot: usize) {
        encoder.resolve_query_set(&self.set, 0..2, &self.resolve, 0);
        encoder.copy_buffer_to_buffer(&self.resolve, 0, &self.reads[slot].0, 0, 16);
    }

    /// After the frame's submission: maps its slot when the GPU is done.
    pub fn submitted(&mut self, slot: usize) {
        self.submitted += 1;
        self.frames[slot] = self.submitted;
        let (buffer, state) = &self.reads[slot];
        state.store(PENDING, Ordering::Release);
        let flag = state.clone();
        buffer.map_async(wgpu::MapMode::Read, .., move |r| {
            flag.store(if r.is_ok() { MAPPED } else { IDLE }, Ordering::Release);
        });
    }

    /// Reads the slots the GPU has finished (without waiting) and returns the
    /// newest reading.
    pub fn collect(&mut self, device: &wgpu::Device) -> Option<GpuReading> {
        let _ = device.poll(wgpu::PollType::Poll);
        let mut order: Vec<usize> = (0..self.reads.len()).collect();
        order.sort_by_key(|&k| self.frames[k]);
        for k in order {
            let (buffer, state) = &self.reads[k];
            if state.load(Ordering::Acquire) != MAPPED {
                continue;
            }
            let stamps: Option<[u64; 2]> =
                buffer.slice(..).get_mapped_range().ok().and_then(|view| {
                    let b: &[u8] = &view;
                    let word = |k: usize| {
                        b.get(8 * k..8 * k + 8)
                            .and_then(|w| <[u8; 8]>::try_from(w).ok())
                            .map(u64::from_le_bytes)
                    };
                    word(0).zip(word(1)).map(|(a, c)| [a, c])
                });
            buffer.unmap();
            state.store(IDLE, Ordering::Release);
            if let Some([t0, t1]) = stamps {
                if t1 >= t0 {
                    self.last = Some(GpuReading {
                        ms: (t1 - t0) as f64 * self.period_ns / 1e6,
                        number: self.last.map_or(1, |r| r.number + 1),
                    });
                }
            }
        }
        self.last
    }

    /// The newest reading, without polling.
    pub fn latest(&self) -> Option<GpuReading> {
        self.last
    }
}

//! Getting frames back from the GPU: a ring of staging buffers, so that reading frame N back
//! overlaps drawing frames N+1…; images come out in submission order, a few frames late.

use std::collections::VecDeque;
use std::sync::mpsc;

use super::RenderError;
use super::image::Image;

/// Frames in flight between submission and readback.
pub(super) const RING: usize = 3;

struct Staging {
    buffer: wgpu::Buffer,
    /// The frame's time and the receiver of its map callback while in flight.
    pending: Option<(f64, mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>)>,
}

/// The ring of [`RING`] staging buffers and the order their frames were submitted in.
pub(super) struct Readback {
    width: u32,
    height: u32,
    /// Bytes per row in the staging buffers (rows padded to wgpu's copy alignment).
    padded_row: u32,
    ring: Vec<Staging>,
    order: VecDeque<usize>,
    next: usize,
}

impl Readback {
    /// Staging buffers for `width`×`height` RGBA8 frames.
    pub fn new(device: &wgpu::Device, width: u32, height: u32) -> Self {
        let padded_row = (4 * width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let ring = (0..RING)
            .map(|_| Staging {
                buffer: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: padded_row as u64 * height as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                pending: None,
            })
            .collect();
        Self {
            width,
            height,
            padded_row,
            ring,
            order: VecDeque::new(),
            next: 0,
        }
    }

    /// Whether the next slot still holds a frame in flight, which must be read before the
    /// slot is used again.
    pub fn next_in_flight(&self) -> bool {
        self.ring[self.next].pending.is_some()
    }

    /// Records the copy of `source` into the next slot.
    pub fn copy(&self, encoder: &mut wgpu::CommandEncoder, source: &wgpu::Texture) {
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: source,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.ring[self.next].buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.height),
                },
            },
            wgpu::Extent3d {
                width: self.width,
                height: self.height,
                depth_or_array_layers: 1,
            },
        );
    }

    /// Once the copy of [`Readback::copy`] is submitted: maps the next slot for the frame at
    /// time `t` and moves on to the slot after it.
    pub fn queue(&mut self, t: f64) {
        let slot = self.next;
        let (tx, rx) = mpsc::channel();
        self.ring[slot]
            .buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        self.ring[slot].pending = Some((t, rx));
        self.order.push_back(slot);
        self.next = (slot + 1) % RING;
    }

    /// Waits for the oldest frame in flight and copies it out.
    pub fn read_oldest(&mut self, device: &wgpu::Device) -> Result<(f64, Image), RenderError> {
        let Some(slot) = self.order.pop_front() else {
            return Err(RenderError::NoFrameInFlight);
        };
        let Some((t, rx)) = self.ring[slot].pending.take() else {
            return Err(RenderError::SlotNotInFlight);
        };
        wait_mapped(device, &rx)?;
        let buffer = &self.ring[slot].buffer;
        let (w, h) = (self.width as usize, self.height as usize);
        let mut rgba = Vec::with_capacity(w * h * 4);
        {
            let view = buffer
                .slice(..)
                .get_mapped_range()
                .map_err(RenderError::MapFrame)?;
            for row in view.chunks(self.padded_row as usize).take(h) {
                rgba.extend_from_slice(&row[..4 * w]);
            }
        }
        buffer.unmap();
        Ok((
            t,
            Image {
                width: w as u32,
                height: h as u32,
                rgba,
            },
        ))
    }

    /// Waits for every frame in flight, oldest first.
    pub fn finish(&mut self, device: &wgpu::Device) -> Result<Vec<(f64, Image)>, RenderError> {
        let mut out = Vec::new();
        while !self.order.is_empty() {
            out.push(self.read_oldest(device)?);
        }
        self.next = 0;
        Ok(out)
    }
}

/// Polls `device` until the map callback behind `rx` has answered.
fn wait_mapped(
    device: &wgpu::Device,
    rx: &mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>,
) -> Result<(), RenderError> {
    loop {
        match rx.try_recv() {
            Ok(r) => return r.map_err(RenderError::ReadFrame),
            Err(mpsc::TryRecvError::Empty) => {
                device
                    .poll(wgpu::PollType::wait_indefinitely())
                    .map_err(RenderError::Poll)?;
            }
            Err(mpsc::TryRecvError::Disconnected) => {
                return Err(RenderError::ReadbackDropped);
            }
        }
    }
}

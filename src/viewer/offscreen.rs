//! Rendering without a window: a frame into a texture, read back as RGBA8 (sRGB), written as
//! PNG. `gaitlab render` and the rendering tests use it.

use super::camera::OrbitCamera;
use super::gpu::{Gpu, ViewerError};
use super::renderer::Renderer;
use super::scene::Scene;
use crate::sim::Terrain;
use std::path::Path;

/// The colour format of offscreen frames.
pub(crate) const FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;

/// An RGBA8 image, rows top to bottom.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width [px].
    pub width: u32,
    /// Height [px].
    pub height: u32,
    /// `width·height·4` bytes, sRGB-encoded.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The pixel at (x, y), or `None` outside.
    pub fn pixel(&self, x: i64, y: i64) -> Option<[u8; 4]> {
        if x < 0 || y < 0 || x >= self.width as i64 || y >= self.height as i64 {
            return None;
        }
        let i = 4 * (y as usize * self.width as usize + x as usize);
        self.rgba[i..i + 4].try_into().ok()
    }

    /// Writes a PNG.
    pub fn save_png(&self, path: &Path) -> anyhow::Result<()> {
        use anyhow::Context;
        let file = std::fs::File::create(path)
            .with_context(|| format!("cannot create {}", path.display()))?;
        let mut encoder = png::Encoder::new(std::io::BufWriter::new(file), self.width, self.height);
        encoder.set_color(png::ColorType::Rgba);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        let mut writer = encoder
            .write_header()
            .with_context(|| format!("cannot write {}", path.display()))?;
        writer
            .write_image_data(&self.rgba)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(())
    }
}

/// A renderer with its own colour target and read-back buffer.
pub struct Offscreen {
    gpu: Gpu,
    renderer: Renderer,
    size: [u32; 2],
    target: wgpu::Texture,
    readback: wgpu::Buffer,
    padded_row: u32,
}

impl Offscreen {
    /// A `width`×`height` offscreen renderer on the headless GPU.
    pub fn new(width: u32, height: u32) -> Result<Self, ViewerError> {
        let gpu = Gpu::headless()?;
        let renderer = Renderer::new(&gpu.device, FORMAT);
        let target = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("offscreen colour"),
            size: wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let align = wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let padded_row = (4 * width).div_ceil(align) * align;
        let readback = gpu.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("offscreen read-back"),
            size: u64::from(padded_row) * u64::from(height),
            usage: wgpu::BufferUsages::COPY_DST | wgpu::BufferUsages::MAP_READ,
            mapped_at_creation: false,
        });
        Ok(Self {
            gpu,
            renderer,
            size: [width, height],
            target,
            readback,
            padded_row,
        })
    }

    /// The adapter in use.
    pub fn describe(&self) -> String {
        self.gpu.describe()
    }

    /// Shows `terrain` (or flat ground).
    pub fn set_terrain(&mut self, terrain: Option<&Terrain>) {
        self.renderer.set_terrain(&self.gpu.device, terrain);
    }

    /// Renders `scene` seen by `camera` and reads it back.
    pub fn render(&mut self, scene: &Scene, camera: &OrbitCamera) -> Result<Image, ViewerError> {
        let device = &self.gpu.device;
        let view = self.target.create_view(&Default::default());
        let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
            label: Some("offscreen frame"),
        });
        self.renderer.render(
            device,
            &self.gpu.queue,
            &mut encoder,
            &view,
            self.size,
            None,
            scene,
            camera,
        );
        let [width, height] = self.size;
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: &self.target,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.readback,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(height),
                },
            },
            wgpu::Extent3d {
                width,
                height,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([encoder.finish()]);
        let slice = self.readback.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        device
            .poll(wgpu::PollType::wait_indefinitely())
            .map_err(|e| ViewerError::Readback(e.to_string()))?;
        rx.recv()
            .map_err(|e| ViewerError::Readback(e.to_string()))?
            .map_err(|e| ViewerError::Readback(e.to_string()))?;
        let mut rgba = Vec::with_capacity((4 * width * height) as usize);
        {
            let data = slice
                .get_mapped_range()
                .map_err(|e| ViewerError::Readback(e.to_string()))?;
            for row in 0..height as usize {
                let start = row * self.padded_row as usize;
                rgba.extend_from_slice(&data[start..start + 4 * width as usize]);
            }
        }
        self.readback.unmap();
        Ok(Image {
            width,
            height,
            rgba,
        })
    }
}

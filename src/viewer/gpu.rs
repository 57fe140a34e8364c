//! The GPU: instance, adapter, device and queue, with errors that say what to do instead.

/// Why the viewer or the offscreen renderer cannot run.
#[derive(Debug, thiserror::Error)]
pub enum ViewerError {
    /// No GPU adapter at all, not even a software one.
    #[error(
        "no GPU adapter found ({0}). Install a software one (Debian: `apt install \
         mesa-vulkan-drivers libvulkan1`, or set WGPU_BACKEND=gl for llvmpipe), or run the \
         scenario headless with `gaitlab run --scenario NAME`"
    )]
    NoAdapter(String),
    /// The adapter refused a device.
    #[error("the GPU adapter {adapter} gave no device: {reason}")]
    NoDevice {
        /// The adapter's name.
        adapter: String,
        /// wgpu's reason.
        reason: String,
    },
    /// No display to open a window on.
    #[error(
        "cannot open a window ({0}). Without a display, run `gaitlab run --scenario NAME` \
         (headless, with --rrd for a recording) or `gaitlab render` (a PNG), or start a virtual \
         display: `Xvfb :99 & DISPLAY=:99 gaitlab view`"
    )]
    NoDisplay(String),
    /// Reading the rendered image back failed.
    #[error("reading the rendered frame back failed: {0}")]
    Readback(String),
}

/// A device and its queue, and what adapter they came from.
pub(crate) struct Gpu {
    /// The instance the adapter came from, held as long as the device.
    _instance: wgpu::Instance,
    /// The adapter.
    pub adapter: wgpu::Adapter,
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
}

impl Gpu {
    /// A GPU without a window (offscreen rendering, tests). `WGPU_BACKEND` picks a backend;
    /// a software adapter (lavapipe, llvmpipe) is taken when there is no other.
    pub fn headless() -> Result<Self, ViewerError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        Self::with_instance(instance, None)
    }

    /// A GPU for `instance`, able to draw to `surface` when one is given.
    pub(crate) fn with_instance(
        instance: wgpu::Instance,
        surface: Option<&wgpu::Surface<'_>>,
    ) -> Result<Self, ViewerError> {
        let adapter = pollster::block_on(instance.request_adapter(&wgpu::RequestAdapterOptions {
            power_preference: wgpu::PowerPreference::HighPerformance,
            compatible_surface: surface,
            ..Default::default()
        }))
        .map_err(|e| ViewerError::NoAdapter(e.to_string()))?;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("gaitlab device"),
            required_limits: wgpu::Limits::downlevel_defaults().using_resolution(adapter.limits()),
            ..Default::default()
        }))
        .map_err(|e| ViewerError::NoDevice {
            adapter: adapter.get_info().name,
            reason: e.to_string(),
        })?;
        Ok(Self {
            _instance: instance,
            adapter,
            device,
            queue,
        })
    }

    /// The adapter's name and backend, e.g. "llvmpipe (LLVM 15.0.6, 256 bits) on Vulkan".
    pub fn describe(&self) -> String {
        let info = self.adapter.get_info();
        format!("{} on {:?}", info.name, info.backend)
    }
}

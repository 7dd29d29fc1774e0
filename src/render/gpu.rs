//! Finding a graphics adapter without a display: Vulkan (lavapipe on CPU) or GL through EGL
//! (llvmpipe), honouring `WGPU_BACKEND`, and saying which one was picked.

use super::RenderError;

/// A device and its queue on the chosen adapter.
pub struct Gpu {
    /// The logical device, opened with the adapter's own limits (so large images fit).
    pub device: wgpu::Device,
    /// Its queue: submissions, buffer and texture writes.
    pub queue: wgpu::Queue,
    /// The adapter the device was opened on, kept to query texture-format support.
    pub adapter: wgpu::Adapter,
    /// The adapter's name, backend, device type and driver, as [`Gpu::describe`] prints them.
    pub info: wgpu::AdapterInfo,
}

/// What to install when no adapter works.
pub const INSTALL_HINT: &str = "install Mesa's CPU drivers: `apt-get install mesa-vulkan-drivers libvulkan1` (Vulkan, lavapipe) \
     or `apt-get install libegl1 libgl1-mesa-dri` (GL through EGL, llvmpipe); \
     WGPU_BACKEND=vulkan|gl picks one";

fn rank(info: &wgpu::AdapterInfo) -> (u8, u8) {
    let kind = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan => 0,
        wgpu::Backend::Gl => 1,
        _ => 2,
    };
    (kind, backend)
}

impl Gpu {
    /// Opens the best adapter of the backends in `WGPU_BACKEND` (default: Vulkan and GL): a
    /// real GPU before a CPU driver, Vulkan before GL; the first whose device opens wins.
    pub fn new() -> Result<Self, RenderError> {
        let backends =
            wgpu::Backends::from_env().unwrap_or(wgpu::Backends::VULKAN | wgpu::Backends::GL);
        let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
        descriptor.backends = backends;
        // Validation layers on old distributions flag wgpu's SPIR-V falsely; keep them off
        // unless asked for through WGPU_VALIDATION.
        let instance = wgpu::Instance::new(descriptor);
        let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
        adapters.sort_by_key(|a| rank(&a.get_info()));
        let mut tried = Vec::new();
        for adapter in adapters {
            let info = adapter.get_info();
            let descriptor = wgpu::DeviceDescriptor {
                label: Some("glovetwin"),
                required_features: wgpu::Features::empty(),
                required_limits: adapter.limits(),
                ..Default::default()
            };
            match pollster::block_on(adapter.request_device(&descriptor)) {
                Ok((device, queue)) => {
                    return Ok(Self {
                        device,
                        queue,
                        adapter,
                        info,
                    });
                }
                Err(e) => tried.push(format!("{} ({:?}): {e}", info.name, info.backend)),
            }
        }
        Err(RenderError::NoAdapter {
            backends: format!("{backends:?}"),
            tried: if tried.is_empty() {
                "none found".into()
            } else {
                tried.join("; ")
            },
        })
    }

    /// "llvmpipe (LLVM 15.0.6, 256 bits) on Gl, Cpu" and the like.
    pub fn describe(&self) -> String {
        let i = &self.info;
        let driver = if i.driver_info.is_empty() {
            i.driver.clone()
        } else {
            format!("{} {}", i.driver, i.driver_info)
        };
        format!(
            "{} on {:?} ({:?}{})",
            i.name,
            i.backend,
            i.device_type,
            if driver.trim().is_empty() {
                String::new()
            } else {
                format!(", {}", driver.trim())
            }
        )
    }
}

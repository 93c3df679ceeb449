//! The wgpu devices of the process, created on first use and shared by every
//! [`Renderer`](super::Renderer): one on a GPU; on a CPU adapter, more on request, each
//! from its own instance.
//!
//! Why several on a CPU: lavapipe runs a device's vertex work and triangle setup on one
//! thread, only rasterization on its worker threads, so one device keeps about one core
//! busy; independent devices (each instance gets its own rasterizer) render parts of a
//! batch side by side.

use std::sync::{Arc, Mutex, OnceLock};

use super::pipeline::Pipelines;
use super::RenderError;

/// Most devices opened on a CPU adapter by default.
const MAX_DEFAULT_CPU_DEVICES: usize = 4;

/// An adapter, its device, its queue and the pipelines compiled on it.
pub(crate) struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub pipelines: Pipelines,
}

/// Why the device could not be opened, kept so every later call reports the same cause.
#[derive(Clone)]
enum OpenFailure {
    NoAdapter,
    Device { adapter: String, reason: String },
}

static SHARED: OnceLock<Result<Arc<Gpu>, OpenFailure>> = OnceLock::new();

/// Devices opened after the shared one, on the same kind of adapter.
static MORE: Mutex<Vec<Arc<Gpu>>> = Mutex::new(Vec::new());

/// The process-wide device: a GPU when one is present, else a CPU adapter (Mesa's
/// lavapipe). Created once; later calls return the same device (or the same error).
pub(crate) fn shared() -> Result<Arc<Gpu>, RenderError> {
    match SHARED.get_or_init(|| open(|_| true).map(Arc::new)) {
        Ok(gpu) => Ok(gpu.clone()),
        Err(OpenFailure::NoAdapter) => Err(RenderError::NoAdapter),
        Err(OpenFailure::Device { adapter, reason }) => Err(RenderError::Device { adapter: adapter.clone(), reason: reason.clone() }),
    }
}

/// Up to `count` devices: the shared one first, then further devices on an adapter of
/// the same name, backend and type, each from its own instance. Fewer come back when no
/// more can be opened; at least the shared one always does.
pub(crate) fn devices(count: usize) -> Result<Vec<Arc<Gpu>>, RenderError> {
    let first = shared()?;
    let mut more = MORE.lock().unwrap_or_else(|e| e.into_inner());
    while more.len() + 1 < count {
        let same = |info: &wgpu::AdapterInfo| info.name == first.info.name && info.backend == first.info.backend && info.device_type == first.info.device_type;
        match open(same) {
            Ok(gpu) => more.push(Arc::new(gpu)),
            Err(_) => break,
        }
    }
    Ok(std::iter::once(first).chain(more.iter().take(count.saturating_sub(1)).cloned()).collect())
}

/// How many devices a renderer uses when not told: one per core up to
/// `MAX_DEFAULT_CPU_DEVICES` on a CPU adapter, one on a GPU.
pub(crate) fn default_device_count(gpu: &Gpu) -> usize {
    if gpu.info.device_type == wgpu::DeviceType::Cpu {
        std::thread::available_parallelism().map_or(1, |n| n.get()).clamp(1, MAX_DEFAULT_CPU_DEVICES)
    } else {
        1
    }
}

/// Preference order: hardware first, then software rasterizers.
fn rank(kind: wgpu::DeviceType) -> u8 {
    match kind {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Cpu => 3,
        wgpu::DeviceType::Other => 4,
    }
}

/// A device on the best adapter that `accept` takes, from a new instance.
fn open(accept: impl Fn(&wgpu::AdapterInfo) -> bool) -> Result<Gpu, OpenFailure> {
    let instance = wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
    let mut adapters = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
    adapters.retain(|a| accept(&a.get_info()));
    // Stable choice: best device type, then Vulkan before other backends, then by name.
    adapters.sort_by_key(|a| {
        let info = a.get_info();
        (rank(info.device_type), info.backend != wgpu::Backend::Vulkan, info.name.clone())
    });
    let adapter = adapters.into_iter().next().ok_or(OpenFailure::NoAdapter)?;
    let info = adapter.get_info();
    let limits = adapter.limits();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("gait-render"),
        required_features: wgpu::Features::empty(),
        required_limits: limits.clone(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| OpenFailure::Device { adapter: info.name.clone(), reason: e.to_string() })?;
    let pipelines = Pipelines::new(&device);
    Ok(Gpu { device, queue, info, limits, pipelines })
}

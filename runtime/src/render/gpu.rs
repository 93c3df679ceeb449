//! The wgpu devices of the process, created on first use and shared by every
//! [`Renderer`](super::Renderer): one on a GPU; on a CPU adapter, more on request, each
//! from its own instance.
//!
//! Why several on a CPU: lavapipe runs a device's vertex work and triangle setup on one
//! thread, only rasterization on its worker threads, so one device keeps about one core
//! busy; independent devices (each instance gets its own rasterizer) render parts of a
//! batch side by side.
//!
//! Backends: whatever `WGPU_BACKEND` allows (all by default), Vulkan preferred. An
//! adapter is only taken when it can run the renderer ([`capabilities`]): on OpenGL ES
//! without `EXT_color_buffer_float`, where `R32Float` cannot be rendered to, depth goes
//! to an `R32Uint` target as the bits of the same f32 (identical values), and an adapter
//! missing something else is refused with a [`RenderError::Unsupported`] naming it and
//! the Vulkan driver to install, never a wgpu panic (docs/architecture.md § Hardening).

use std::cell::RefCell;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use super::pipeline::Pipelines;
use super::{RenderError, COLOR_FORMAT, DEPTH_OUT_FORMAT, ID_FORMAT, Z_FORMAT};

/// Most devices opened on a CPU adapter by default.
const MAX_DEFAULT_CPU_DEVICES: usize = 4;

/// An adapter, its device, its queue and the pipelines compiled on it.
pub(crate) struct Gpu {
    pub device: wgpu::Device,
    pub queue: wgpu::Queue,
    pub info: wgpu::AdapterInfo,
    pub limits: wgpu::Limits,
    pub pipelines: Pipelines,
    /// Format of the linear-depth target: `R32Float`, or `R32Uint` holding the f32's
    /// bits where the adapter cannot render to `R32Float`.
    pub depth_format: wgpu::TextureFormat,
    /// wgpu errors raised outside any [`Gpu::checked`] call (the device's
    /// uncaptured-error handler stores the first here instead of panicking); taken by the
    /// next checked call.
    uncaptured: Arc<Mutex<Option<String>>>,
    /// Tells this device's errors apart in [`SCOPES`].
    key: u64,
}

impl Gpu {
    /// `"NAME (Backend, Type)"`, as error messages and [`super::adapter_name`] show it.
    pub fn label(&self) -> String {
        label(&self.info)
    }

    /// True when depth is written as f32 bits into an `R32Uint` target.
    pub fn depth_as_bits(&self) -> bool {
        self.depth_format != DEPTH_OUT_FORMAT
    }

    /// Runs `work` and turns whatever wgpu reported on this thread meanwhile (or earlier,
    /// outside any checked call) into [`RenderError::Gpu`].
    pub fn checked<T>(&self, work: impl FnOnce() -> Result<T, RenderError>) -> Result<T, RenderError> {
        let (result, caught) = capture(self.key, work);
        let earlier = self.uncaptured.lock().unwrap_or_else(|e| e.into_inner()).take();
        if let Some(message) = earlier.or(caught) {
            return Err(RenderError::Gpu { adapter: self.label(), message });
        }
        result
    }
}

thread_local! {
    /// The [`Gpu::checked`] calls this thread is inside, innermost last: the device's key
    /// and the first error it raised on this thread meanwhile.
    ///
    /// This stands in for wgpu's error scopes, which wgpu keeps per thread in a map keyed
    /// by thread id and never shrinks: every thread that ever pushed a scope leaves an
    /// entry behind (about 250 bytes), and renders run on fresh threads (one per extra
    /// device per batch, and whatever threads the host calls from), so a long-lived host
    /// grew by ~25 KiB per small tour (docs/architecture.md § Hardening). wgpu hands an
    /// error to the uncaptured-error handler on the thread that raised it, so the handler
    /// can file it here; a thread's list goes when the thread does.
    static SCOPES: RefCell<Vec<(u64, Option<String>)>> = const { RefCell::new(Vec::new()) };
}

/// Distinct keys for the devices opened by this process.
static NEXT_KEY: AtomicU64 = AtomicU64::new(0);

/// Runs `work` with a scope of device `key` open on this thread; returns its value and
/// the first error the device raised on this thread meanwhile. The scope is closed even
/// when `work` panics.
fn capture<T>(key: u64, work: impl FnOnce() -> T) -> (T, Option<String>) {
    struct Close(usize);
    impl Drop for Close {
        fn drop(&mut self) {
            let _ = SCOPES.try_with(|s| s.borrow_mut().truncate(self.0));
        }
    }
    let depth = SCOPES.with(|s| {
        let mut s = s.borrow_mut();
        s.push((key, None));
        s.len() - 1
    });
    let _close = Close(depth);
    let value = work();
    let error = SCOPES.with(|s| s.borrow_mut().get_mut(depth).and_then(|(_, e)| e.take()));
    (value, error)
}

/// The uncaptured-error handler of device `key`: files `e` with this thread's innermost
/// open scope of that device, or in `sink` when there is none (the first error wins in
/// either place).
fn file_error(key: u64, sink: &Mutex<Option<String>>, e: &wgpu::Error) {
    let in_scope = SCOPES
        .try_with(|s| {
            let mut s = s.borrow_mut();
            let scope = s.iter_mut().rev().find(|(k, _)| *k == key)?;
            scope.1.get_or_insert_with(|| error_text(e));
            Some(())
        })
        .ok()
        .flatten()
        .is_some();
    if !in_scope {
        let mut slot = sink.lock().unwrap_or_else(|p| p.into_inner());
        slot.get_or_insert_with(|| error_text(e));
    }
}

/// A wgpu error as one line: its display form, whitespace runs folded (wgpu's messages
/// span several indented lines).
fn error_text(e: &wgpu::Error) -> String {
    e.to_string().split_whitespace().collect::<Vec<_>>().join(" ")
}

fn label(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

/// Why the device could not be opened, kept so every later call reports the same cause.
#[derive(Clone)]
enum OpenFailure {
    NoAdapter { backends: Option<String> },
    Unsupported { adapter: String, missing: String },
    Device { adapter: String, reason: String },
}

static SHARED: OnceLock<Result<Arc<Gpu>, OpenFailure>> = OnceLock::new();

/// Devices opened after the shared one, on the same kind of adapter.
static MORE: Mutex<Vec<Arc<Gpu>>> = Mutex::new(Vec::new());

/// The process-wide device: a GPU when one is present, else a CPU adapter (Mesa's
/// lavapipe). Created once; later calls return the same device (or the same error).
pub(crate) fn shared() -> Result<Arc<Gpu>, RenderError> {
    match SHARED.get_or_init(|| open(|_| true, None).map(Arc::new)) {
        Ok(gpu) => Ok(gpu.clone()),
        Err(OpenFailure::NoAdapter { backends: None }) => Err(RenderError::NoAdapter),
        Err(OpenFailure::NoAdapter { backends: Some(b) }) => Err(RenderError::NoAdapterForBackends(b.clone())),
        Err(OpenFailure::Unsupported { adapter, missing }) => Err(RenderError::Unsupported { adapter: adapter.clone(), missing: missing.clone() }),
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
        match open(same, None) {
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

/// What the renderer needs from an adapter: storage buffers in the vertex stage (the
/// per-view and per-mesh tables), render targets of the color, id and z formats, and a
/// filterable sRGB texture array. Returns the depth target format, or what is missing.
fn capabilities(adapter: &wgpu::Adapter) -> Result<wgpu::TextureFormat, String> {
    use wgpu::TextureUsages as U;
    let mut missing = Vec::new();
    let downlevel = adapter.get_downlevel_capabilities();
    if !downlevel.flags.contains(wgpu::DownlevelFlags::VERTEX_STORAGE) || adapter.limits().max_storage_buffers_per_shader_stage < 2 {
        missing.push("storage buffers in vertex shaders".to_string());
    }
    let has = |format: wgpu::TextureFormat, usages: U| adapter.get_texture_format_features(format).allowed_usages.contains(usages);
    let target = U::RENDER_ATTACHMENT | U::COPY_SRC;
    for format in [COLOR_FORMAT, ID_FORMAT] {
        if !has(format, target) {
            missing.push(format!("rendering to {format:?}"));
        }
    }
    if !has(Z_FORMAT, U::RENDER_ATTACHMENT) {
        missing.push(format!("a {Z_FORMAT:?} depth buffer"));
    }
    let texture = adapter.get_texture_format_features(wgpu::TextureFormat::Rgba8UnormSrgb);
    if !texture.allowed_usages.contains(U::TEXTURE_BINDING | U::COPY_DST) || !texture.flags.contains(wgpu::TextureFormatFeatureFlags::FILTERABLE) {
        missing.push("filterable Rgba8UnormSrgb textures".to_string());
    }
    if !missing.is_empty() {
        return Err(missing.join(", "));
    }
    // Same values either way: the shader writes `bitcast<u32>(depth)` to the fallback.
    Ok(if has(DEPTH_OUT_FORMAT, target) { DEPTH_OUT_FORMAT } else { ID_FORMAT })
}

/// The adapters of `backends` that `accept` takes, each with what it lacks to run the
/// renderer, best first ([`sort_adapters`]).
fn ranked_adapters(backends: wgpu::Backends, accept: &impl Fn(&wgpu::AdapterInfo) -> bool) -> Vec<(Result<wgpu::TextureFormat, String>, wgpu::Adapter)> {
    if backends.is_empty() {
        return Vec::new();
    }
    let mut descriptor = wgpu::InstanceDescriptor::new_without_display_handle_from_env();
    descriptor.backends &= backends;
    let instance = wgpu::Instance::new(descriptor);
    let mut adapters = pollster::block_on(instance.enumerate_adapters(backends));
    adapters.retain(|a| accept(&a.get_info()));
    let mut ranked: Vec<_> = adapters.into_iter().map(|a| (capabilities(&a), a)).collect();
    sort_adapters(&mut ranked);
    ranked
}

/// Stable choice: usable first, then best device type, then Vulkan before other
/// backends, then by name.
fn sort_adapters(ranked: &mut [(Result<wgpu::TextureFormat, String>, wgpu::Adapter)]) {
    ranked.sort_by_key(|(usable, a)| {
        let info = a.get_info();
        (usable.is_err(), rank(info.device_type), info.backend != wgpu::Backend::Vulkan, info.name.clone())
    });
}

/// A device on the best adapter that `accept` takes and that can run the renderer, from
/// a new instance; `depth_override` replaces the depth target format chosen (tests of
/// the `R32Uint` fallback on adapters that do not need it).
fn open(accept: impl Fn(&wgpu::AdapterInfo) -> bool, depth_override: Option<wgpu::TextureFormat>) -> Result<Gpu, OpenFailure> {
    // `WGPU_BACKEND` (e.g. `gl`, `vulkan`) narrows the backends; the instance descriptor
    // reads it too, and the adapters are enumerated for the same set.
    let from_env = wgpu::Backends::from_env();
    let backends = from_env.unwrap_or(wgpu::Backends::all());
    // OpenGL only when no other backend has an adapter that can run the renderer:
    // initializing it makes Mesa's EGL load its GL driver RTLD_GLOBAL, which puts the
    // system LLVM in the process's global symbol scope, where a host's own LLVM (triton,
    // loaded by PyTorch) then binds to it and crashes (docs/architecture.md § Hardening).
    let mut ranked = ranked_adapters(backends & !wgpu::Backends::GL, &accept);
    if ranked.first().is_none_or(|(usable, _)| usable.is_err()) && backends.contains(wgpu::Backends::GL) {
        ranked.extend(ranked_adapters(wgpu::Backends::GL, &accept));
        sort_adapters(&mut ranked);
    }
    if ranked.is_empty() {
        return Err(OpenFailure::NoAdapter { backends: from_env.map(|_| std::env::var("WGPU_BACKEND").unwrap_or_default()) });
    }
    let (usable, adapter) = ranked.into_iter().next().ok_or(OpenFailure::NoAdapter { backends: None })?;
    let info = adapter.get_info();
    let depth_format = usable.map_err(|missing| OpenFailure::Unsupported { adapter: label(&info), missing })?;
    let depth_format = depth_override.unwrap_or(depth_format);
    let limits = adapter.limits();
    let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
        label: Some("gait-render"),
        required_features: wgpu::Features::empty(),
        required_limits: limits.clone(),
        experimental_features: wgpu::ExperimentalFeatures::disabled(),
        memory_hints: wgpu::MemoryHints::Performance,
        trace: wgpu::Trace::Off,
    }))
    .map_err(|e| OpenFailure::Device { adapter: label(&info), reason: e.to_string() })?;
    // wgpu's default handler panics on an error raised outside an error scope; file it
    // instead, with the checked call that raised it or for the next one to return. No
    // wgpu error scope is ever pushed (see `SCOPES`).
    let uncaptured: Arc<Mutex<Option<String>>> = Arc::default();
    let sink = uncaptured.clone();
    let key = NEXT_KEY.fetch_add(1, Ordering::Relaxed);
    device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| file_error(key, &sink, &e)));
    let (pipelines, error) = capture(key, || Pipelines::new(&device, depth_format));
    if let Some(reason) = error {
        return Err(OpenFailure::Device { adapter: label(&info), reason });
    }
    Ok(Gpu { device, queue, info, limits, pipelines, depth_format, uncaptured, key })
}

/// A device of its own (not the shared one) whose depth target has `format`.
#[cfg(test)]
pub(crate) fn open_with_depth_format(format: wgpu::TextureFormat) -> Option<Gpu> {
    open(|_| true, Some(format)).ok()
}

/// A texture wgpu refuses (zero width): what the error-handling tests raise.
#[cfg(test)]
pub(crate) fn invalid_texture() -> wgpu::TextureDescriptor<'static> {
    wgpu::TextureDescriptor {
        label: Some("zero-sized"),
        size: wgpu::Extent3d { width: 0, height: 4, depth_or_array_layers: 1 },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: COLOR_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT,
        view_formats: &[],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An error goes to the checked call of the thread that raised it: a call on another
    /// thread that overlaps it stays clean, and the error is reported once.
    #[test]
    fn errors_belong_to_the_thread_and_call_that_raised_them() {
        let Some(gpu) = open_with_depth_format(DEPTH_OUT_FORMAT) else {
            eprintln!("skipped: no adapter");
            return;
        };
        let (raised, checked) = (std::sync::Barrier::new(2), std::sync::Barrier::new(2));
        let (failing, clean) = std::thread::scope(|s| {
            let failing = s.spawn(|| {
                gpu.checked(|| {
                    let _ = gpu.device.create_texture(&invalid_texture());
                    raised.wait();
                    checked.wait();
                    Ok(())
                })
            });
            raised.wait();
            let clean = gpu.checked(|| Ok(()));
            checked.wait();
            (failing.join().expect("thread"), clean)
        });
        assert_eq!(clean, Ok(()), "the other thread's error leaked into this call");
        assert!(matches!(failing, Err(RenderError::Gpu { .. })), "{failing:?}");
        assert_eq!(gpu.checked(|| Ok(())), Ok(()), "reported once");
        assert_eq!(SCOPES.with(|s| s.borrow().len()), 0);
    }

    /// A panic inside a checked call closes its scope: a later error outside any checked
    /// call is kept for the next one, not filed with the dead scope.
    #[test]
    fn a_panicking_call_closes_its_scope() {
        let Some(gpu) = open_with_depth_format(DEPTH_OUT_FORMAT) else {
            eprintln!("skipped: no adapter");
            return;
        };
        let panicked = crate::panic::quietly(|| gpu.checked::<()>(|| panic!("inside a checked call")));
        assert!(panicked.is_err());
        assert_eq!(SCOPES.with(|s| s.borrow().len()), 0);
        let _ = gpu.device.create_texture(&invalid_texture());
        assert!(matches!(gpu.checked(|| Ok(())), Err(RenderError::Gpu { .. })));
        assert_eq!(gpu.checked(|| Ok(())), Ok(()), "reported once");
    }
}

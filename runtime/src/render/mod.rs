//! Headless batch renderer (wgpu 30), shared by training, the runtime and the viewer.
//!
//! A [`Renderer`] uploads a [`Scene`] once, then renders batches of [`Pose5`] views
//! offscreen with one submission and one readback per output on each of its devices. Per
//! view it can produce
//! - RGB8, sRGB-encoded, rows top to bottom, `height × width × 3` bytes;
//! - linear depth in meters: distance along the camera's forward axis (camera-space −z),
//!   `f32::INFINITY` where no surface is hit;
//! - the [`Mesh::instance_id`](crate::scene::Mesh::instance_id) seen by each pixel, 0 for
//!   nothing.
//!
//! Each output is optional ([`Outputs`]). Each view is one layer of a texture array and
//! one render pass, so its pixels never depend on its place in the batch: rendering N
//! poses at once gives the same bytes as rendering them one by one.
//!
//! Camera: pinhole, vertical field of view [`Camera::vertical_fov`] (default 60°), near
//! plane 0.05 m, far plane just beyond the scene's farthest bounding-box corner from the
//! camera, aspect ratio `width / height`; the view matrix is [`Pose5::view_matrix`].
//!
//! Shading (version [`SHADING_VERSION`]): Lambert key light from a fixed world direction
//! plus hemispheric ambient plus emissive, times the base color (factor × texture).
//! Back faces of single-sided materials are culled; double-sided ones are lit from the
//! side seen. No atomics, no time-dependent state: the same inputs give bit-identical
//! pixels on one adapter.
//!
//! Device: a GPU when present, else Mesa's lavapipe (Vulkan on the CPU), opened once per
//! process on first use ([`adapter_name`]); `WGPU_BACKEND` narrows the backends tried.
//! wgpu errors (validation, out of memory) are caught by the device's error handler, per
//! thread and call (`gpu::Gpu::checked`), and returned as
//! [`RenderError`]s; an adapter that cannot run the renderer (e.g. OpenGL ES without
//! float render targets and without a fallback) is refused when the device is opened. On a CPU adapter a renderer splits each
//! batch between several devices by default ([`RendererOptions::devices`]), since one
//! lavapipe device does its vertex work and triangle setup on a single thread. The
//! renderer is `Send + Sync`; calls from several threads share its devices and are
//! serialized per device.

mod cull;
mod false_color;
mod gpu;
mod gpu_scene;
mod lod;
mod pipeline;
mod shader;
mod shard;
mod texture_array;

use std::time::Instant;

use glam::Mat4;

pub use false_color::{depth_to_gray, ids_to_false_color};

use crate::camera::Pose5;
use crate::scene::{Scene, SceneError};
use gpu_scene::PreparedScene;
use shard::{Shard, ViewSlices};

/// Version of the shading model; recorded in policy manifests so a policy trained on one
/// look is not silently run on another.
pub const SHADING_VERSION: u32 = 1;

/// Near clip plane distance in meters, for scenes of a room's size and larger.
pub const NEAR_PLANE: f32 = 0.05;

/// The near plane of a scene whose bounds have diagonal `diagonal` meters:
/// [`NEAR_PLANE`], or 1 % of the diagonal for a smaller scene (a 10 cm object filmed
/// from 7 cm would otherwise be cut open by the near plane), at least 0.1 mm.
pub fn near_plane_for(diagonal: f32) -> f32 {
    if diagonal.is_finite() { NEAR_PLANE.min(0.01 * diagonal).max(1e-4) } else { NEAR_PLANE }
}

/// Default vertical field of view in radians (60°).
pub const DEFAULT_VERTICAL_FOV: f32 = std::f32::consts::FRAC_PI_3;

/// Environment variable that sets the device count of renderers created without an
/// explicit [`RendererOptions::devices`] (for hosts that cannot pass options, e.g. one
/// device per process when running many processes).
pub const DEVICES_VARIABLE: &str = "GAIT_RENDER_DEVICES";

/// Largest side in pixels of the common base-color texture layer by default.
pub const DEFAULT_MAX_TEXTURE_SIZE: u32 = 512;

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
const DEPTH_OUT_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;
const ID_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Uint;
const Z_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// Why rendering failed.
#[derive(Debug, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// No graphics adapter at all (no GPU driver and no software Vulkan).
    #[error("no graphics adapter found: install a GPU driver, or Mesa's software Vulkan driver lavapipe (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`)")]
    NoAdapter,
    /// `WGPU_BACKEND` names backends none of whose adapters could be found.
    #[error("no graphics adapter found for WGPU_BACKEND={0:?}: unset it to try every backend, or install the driver of that backend (software Vulkan on Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`)")]
    NoAdapterForBackends(String),
    /// The only adapters found lack something the renderer needs (typically an OpenGL
    /// adapter, found because no Vulkan driver is installed).
    #[error("the graphics adapter {adapter} cannot run the renderer: it lacks {missing}; install a Vulkan driver: a GPU's, or Mesa's software one (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`)")]
    Unsupported {
        /// Adapter name, backend and device type, e.g. `llvmpipe (Gl, Cpu)`.
        adapter: String,
        /// What it lacks.
        missing: String,
    },
    /// wgpu reported a validation or out-of-memory error while rendering (caught by the
    /// device's error handler, not a panic).
    #[error("the graphics adapter {adapter} failed: {message}; if this is not a Vulkan adapter, install a Vulkan driver (Debian/Ubuntu: `apt-get install mesa-vulkan-drivers`)")]
    Gpu {
        /// Adapter name, backend and device type.
        adapter: String,
        /// What wgpu said, on one line.
        message: String,
    },
    /// The adapter refused to open a device.
    #[error("cannot open a device on adapter {adapter}: {reason}")]
    Device {
        /// Adapter name.
        adapter: String,
        /// What wgpu said.
        reason: String,
    },
    /// The scene failed validation.
    #[error("scene cannot be rendered: {0}")]
    Scene(#[from] SceneError),
    /// Width or height is zero or beyond the adapter's texture limit.
    #[error("image size {width}x{height} is invalid: each side must be 1..={max} pixels")]
    InvalidSize {
        /// Requested width in pixels.
        width: u32,
        /// Requested height in pixels.
        height: u32,
        /// The adapter's largest texture side.
        max: u32,
    },
    /// Every output was switched off.
    #[error("no output requested: enable at least one of color, depth, ids")]
    NoOutputs,
    /// The field of view is not in (0, π).
    #[error("vertical field of view {0} rad is invalid: must be in (0, π)")]
    InvalidFov(f32),
    /// [`RenderSettings::lod_error_px`] is negative or not finite.
    #[error("lod_error_px {0} is invalid: must be a finite number of pixels >= 0 (0: full detail)")]
    InvalidLodError(f32),
    /// `GAIT_RENDER_DEVICES` is set but is not a whole number from 1 to 64.
    #[error("environment variable {DEVICES_VARIABLE}={0:?} is invalid: must be a whole number of devices from 1 to 64")]
    InvalidDeviceCount(String),
    /// A pose holds NaN or infinity.
    #[error("pose {index} is not finite: {pose:?}")]
    NonFinitePose {
        /// Position of the pose in the batch.
        index: usize,
        /// The pose as `[x, y, z, yaw, pitch]`.
        pose: [f32; 5],
    },
    /// [`Renderer::render_at`] got a different number of times than poses.
    #[error("{times} view times given for {poses} poses: give one time per pose")]
    TimesLength {
        /// Poses in the batch.
        poses: usize,
        /// Times given.
        times: usize,
    },
    /// A view time is NaN or infinite.
    #[error("view time {index} is not finite: {time}")]
    NonFiniteTime {
        /// Position in the batch.
        index: usize,
        /// The time.
        time: f32,
    },
    /// Reading the rendered images back failed.
    #[error("reading rendered images back failed: {0}")]
    Readback(String),
}

/// Which images to produce; each costs a render target and a readback.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Outputs {
    /// RGB8, sRGB.
    pub color: bool,
    /// Linear depth in meters (f32).
    pub depth: bool,
    /// Instance id (u32).
    pub ids: bool,
}

impl Outputs {
    /// Color only (policy observations).
    pub const COLOR: Outputs = Outputs { color: true, depth: false, ids: false };
    /// Color, depth and ids (aesthetics, previews).
    pub const ALL: Outputs = Outputs { color: true, depth: true, ids: true };

    fn any(self) -> bool {
        self.color || self.depth || self.ids
    }
}

/// Pinhole camera intrinsics shared by every view of a call.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// Vertical field of view in radians.
    pub vertical_fov: f32,
}

impl Default for Camera {
    fn default() -> Self {
        Self { vertical_fov: DEFAULT_VERTICAL_FOV }
    }
}

impl Camera {
    /// The projection for an image of `aspect` = width / height, near and far planes at
    /// `near` and `far` meters (wgpu clip space: depth 0..1).
    pub fn projection(&self, aspect: f32, near: f32, far: f32) -> Mat4 {
        Mat4::perspective_rh(self.vertical_fov, aspect, near, far)
    }
}

/// What one call renders: image size, outputs, camera and detail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width in pixels.
    pub width: u32,
    /// Image height in pixels.
    pub height: u32,
    /// Images to produce.
    pub outputs: Outputs,
    /// Intrinsics.
    pub camera: Camera,
    /// Largest screen-space error, in pixels at this call's resolution, of the simplified
    /// level of detail drawn for each mesh: a mesh is drawn at the coarsest level whose
    /// geometric error, seen from the nearest point of the mesh's box, spans at most this
    /// many pixels anywhere in the image. 0 (the default) draws every mesh at full
    /// detail. Observations use [`DEFAULT_OBSERVATION_LOD_ERROR_PX`].
    pub lod_error_px: f32,
}

/// Level-of-detail error bound of policy observations by default, pixels
/// ([`RenderSettings::lod_error_px`]): half a pixel moves no edge past a pixel center.
pub const DEFAULT_OBSERVATION_LOD_ERROR_PX: f32 = 0.5;

impl RenderSettings {
    /// Refuses a [`RenderSettings::lod_error_px`] that is negative or not finite: the one
    /// check of that setting, made by every render and by the environment's config.
    pub fn check_lod_error_px(&self) -> Result<(), RenderError> {
        let px = self.lod_error_px;
        if px.is_finite() && px >= 0.0 {
            Ok(())
        } else {
            Err(RenderError::InvalidLodError(px))
        }
    }

    /// A square `size`×`size` render of `outputs` with the default camera, at full
    /// detail.
    pub fn square(size: u32, outputs: Outputs) -> Self {
        Self { width: size, height: size, outputs, camera: Camera::default(), lod_error_px: 0.0 }
    }
}

/// Rendered views of one batch, view-major. Vectors of outputs that were not requested
/// are empty.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Views {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// Number of views.
    pub count: usize,
    /// `count × height × width × 3` sRGB bytes, rows top to bottom.
    pub rgb: Vec<u8>,
    /// `count × height × width` linear depths in meters (`f32::INFINITY`: nothing hit).
    pub depth: Vec<f32>,
    /// `count × height × width` instance ids (0: nothing hit).
    pub ids: Vec<u32>,
    /// Vertical field of view the views were rendered with, radians.
    pub vertical_fov: f32,
}

impl Views {
    fn pixels(&self) -> usize {
        self.width as usize * self.height as usize
    }

    /// The RGB bytes of view `i`, if color was rendered.
    pub fn rgb_of(&self, i: usize) -> Option<&[u8]> {
        let n = self.pixels() * 3;
        self.rgb.get(i * n..(i + 1) * n)
    }

    /// The depths of view `i` in meters, if depth was rendered.
    pub fn depth_of(&self, i: usize) -> Option<&[f32]> {
        let n = self.pixels();
        self.depth.get(i * n..(i + 1) * n)
    }

    /// The instance ids of view `i`, if ids were rendered.
    pub fn ids_of(&self, i: usize) -> Option<&[u32]> {
        let n = self.pixels();
        self.ids.get(i * n..(i + 1) * n)
    }
}

/// Wall-clock split of one render call, in seconds.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RenderTimings {
    /// CPU work before submission: per-view matrices, culling, uniform upload, encoding.
    pub upload: f64,
    /// Submission until the device is idle (draws and texture-to-buffer copies).
    pub draw: f64,
    /// Mapping the readback buffers and unpacking rows into [`Views`].
    pub readback: f64,
    /// Triangles drawn, summed over the views: what culling and the level-of-detail
    /// choice kept.
    pub triangles: usize,
}

/// Options fixed when a scene is uploaded.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RendererOptions {
    /// Largest side in pixels of the common base-color texture layer (textures are
    /// resampled to one square power-of-two size so they fit one texture array).
    pub max_texture_size: u32,
    /// Devices that render parts of a batch side by side; `None` takes the environment
    /// variable `GAIT_RENDER_DEVICES` when it is set, else one per CPU core (at most 4) on
    /// a CPU adapter such as lavapipe, where one device keeps only about one core busy,
    /// and 1 on a GPU. Views are the same bytes whatever the count.
    pub devices: Option<usize>,
}

impl Default for RendererOptions {
    fn default() -> Self {
        Self { max_texture_size: DEFAULT_MAX_TEXTURE_SIZE, devices: None }
    }
}

/// A scene uploaded to the renderer's devices, ready to render batches of poses.
pub struct Renderer {
    /// One per device; a batch is split between them.
    shards: Vec<Shard>,
    texture_layer_size: u32,
    upload_seconds: f64,
    /// Views rendered since creation ([`Renderer::views_rendered`]).
    views_rendered: std::sync::atomic::AtomicU64,
}

/// Name and backend of the adapter the process renders with, e.g.
/// `"llvmpipe (LLVM 15.0.6, 256 bits) (Vulkan, Cpu)"`; opens the device if needed.
pub fn adapter_name() -> Result<String, RenderError> {
    Ok(gpu::shared()?.label())
}

/// `v` cut into `parts` consecutive slices of `per` elements (the last ones shorter or
/// empty; all empty when `v` is).
fn split_parts<T>(v: &mut [T], per: usize, parts: usize) -> Vec<&mut [T]> {
    let mut chunks = v.chunks_mut(per.max(1));
    (0..parts).map(|_| chunks.next().unwrap_or(&mut [])).collect()
}

impl Renderer {
    /// Validates `scene` and uploads it with default options.
    pub fn new(scene: &Scene) -> Result<Self, RenderError> {
        Self::with_options(scene, RendererOptions::default())
    }

    /// Validates `scene` and uploads it to each device the options ask for.
    pub fn with_options(scene: &Scene, options: RendererOptions) -> Result<Self, RenderError> {
        scene.validate()?;
        let t0 = Instant::now();
        let first = gpu::shared()?;
        let count = match options.devices {
            Some(n) => n.max(1),
            None => match std::env::var(DEVICES_VARIABLE) {
                Ok(v) => v.trim().parse::<usize>().ok().filter(|n| (1..=64).contains(n)).ok_or(RenderError::InvalidDeviceCount(v))?,
                Err(_) => gpu::default_device_count(&first),
            },
        };
        let prepared = PreparedScene::new(scene, options.max_texture_size.min(first.limits.max_texture_dimension_2d));
        let shards: Vec<Shard> = gpu::devices(count)?.into_iter().map(|gpu| Shard::new(gpu, &prepared)).collect::<Result<_, _>>()?;
        shards.iter().for_each(Shard::wait_idle);
        Ok(Self { shards, texture_layer_size: prepared.texture_layer_size, upload_seconds: t0.elapsed().as_secs_f64(), views_rendered: Default::default() })
    }

    /// Seconds the scene upload took (buffers, texture resampling and mipmaps, on every
    /// device).
    pub fn upload_seconds(&self) -> f64 {
        self.upload_seconds
    }

    /// Views rendered by every call so far, from every thread (each pose of a batch is
    /// one view, whatever its outputs): what a planner's view count is checked against.
    pub fn views_rendered(&self) -> u64 {
        self.views_rendered.load(std::sync::atomic::Ordering::Relaxed)
    }

    /// Side in pixels of the common base-color texture layer.
    pub fn texture_layer_size(&self) -> u32 {
        self.texture_layer_size
    }

    /// How many devices render parts of a batch side by side.
    pub fn device_count(&self) -> usize {
        self.shards.len()
    }

    /// Renders `poses` and returns their views.
    pub fn render(&self, poses: &[Pose5], settings: &RenderSettings) -> Result<Views, RenderError> {
        let mut views = Views::default();
        self.render_into(poses, settings, &mut views)?;
        Ok(views)
    }

    /// Renders `poses` with the scene's moving subjects ([`Scene::subjects`]) of view `i`
    /// at `times[i]` seconds on their clock; `times` is as long as `poses`, or empty (all
    /// at 0). Each view's subjects are posed on the CPU and drawn in the same pass as the
    /// static scene (docs/architecture.md § Moving subjects).
    pub fn render_at(&self, poses: &[Pose5], times: &[f32], settings: &RenderSettings) -> Result<Views, RenderError> {
        let mut views = Views::default();
        self.render_into_at(poses, times, settings, &mut views)?;
        Ok(views)
    }

    /// Renders `poses` into `out`, reusing its allocations, moving subjects at time 0;
    /// returns the time split.
    pub fn render_into(&self, poses: &[Pose5], settings: &RenderSettings, out: &mut Views) -> Result<RenderTimings, RenderError> {
        self.render_into_at(poses, &[], settings, out)
    }

    /// [`Renderer::render_into`] with the subjects of view `i` at `times[i]` seconds
    /// (`times` empty: all at 0).
    ///
    /// With several devices the batch is cut into one consecutive part per device, each
    /// rendered on its own thread (the calling thread takes the first); the returned
    /// split is then, part by part, the largest over the devices.
    pub fn render_into_at(&self, poses: &[Pose5], times: &[f32], settings: &RenderSettings, out: &mut Views) -> Result<RenderTimings, RenderError> {
        if !times.is_empty() && times.len() != poses.len() {
            return Err(RenderError::TimesLength { poses: poses.len(), times: times.len() });
        }
        if let Some(index) = times.iter().position(|t| !t.is_finite()) {
            return Err(RenderError::NonFiniteTime { index, time: times[index] });
        }
        let (w, h, outputs) = (settings.width, settings.height, settings.outputs);
        let max = self.shards.first().map_or(0, |s| s.gpu.limits.max_texture_dimension_2d);
        if w == 0 || h == 0 || w > max || h > max {
            return Err(RenderError::InvalidSize { width: w, height: h, max });
        }
        if !outputs.any() {
            return Err(RenderError::NoOutputs);
        }
        let fov = settings.camera.vertical_fov;
        if !(fov > 0.0 && fov < std::f32::consts::PI) {
            return Err(RenderError::InvalidFov(fov));
        }
        settings.check_lod_error_px()?;
        if let Some((index, p)) = poses.iter().enumerate().find(|(_, p)| !p.to_array().iter().all(|v| v.is_finite())) {
            return Err(RenderError::NonFinitePose { index, pose: p.to_array() });
        }
        let pixels = w as usize * h as usize;
        let n = poses.len();
        out.width = w;
        out.height = h;
        out.count = n;
        out.vertical_fov = settings.camera.vertical_fov;
        out.rgb.resize(if outputs.color { n * pixels * 3 } else { 0 }, 0);
        out.depth.resize(if outputs.depth { n * pixels } else { 0 }, 0.0);
        out.ids.resize(if outputs.ids { n * pixels } else { 0 }, 0);
        let parts = self.shards.len().min(n).max(1);
        let per = n.div_ceil(parts).max(1);
        let rgb = split_parts(&mut out.rgb, per * pixels * 3, parts);
        let depth = split_parts(&mut out.depth, per * pixels, parts);
        let ids = split_parts(&mut out.ids, per * pixels, parts);
        // Free devices first, so that calls from several threads at once (an environment's
        // observation and aesthetic renders) spread over them.
        let mut shards: Vec<&Shard> = self.shards.iter().collect();
        shards.sort_by_key(|s| s.is_busy());
        let mut time_parts = times.chunks(per);
        let mut jobs = shards.into_iter().zip(poses.chunks(per)).map(|(shard, poses)| (shard, poses, time_parts.next().unwrap_or(&[]))).zip(rgb.into_iter().zip(depth).zip(ids)).map(|((shard, poses, times), ((rgb, depth), ids))| {
            move || {
                let mut timings = RenderTimings::default();
                shard.render(poses, times, settings, &mut ViewSlices { rgb, depth, ids }, &mut timings).map(|()| timings)
            }
        });
        let Some(mut first) = jobs.next() else {
            return Ok(RenderTimings::default());
        };
        let results: Vec<Result<RenderTimings, RenderError>> = std::thread::scope(|scope| {
            let others: Vec<_> = jobs.map(|job| scope.spawn(job)).collect();
            let mut results = vec![first()];
            results.extend(others.into_iter().map(|h| h.join().unwrap_or_else(|_| Err(RenderError::Readback("a render thread panicked".into())))));
            results
        });
        let timings = results.into_iter().try_fold(RenderTimings::default(), |acc, r| -> Result<RenderTimings, RenderError> {
            let t = r?;
            Ok(RenderTimings { upload: acc.upload.max(t.upload), draw: acc.draw.max(t.draw), readback: acc.readback.max(t.readback), triangles: acc.triangles + t.triangles })
        })?;
        self.views_rendered.fetch_add(poses.len() as u64, std::sync::atomic::Ordering::Relaxed);
        Ok(timings)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn renderer_is_send_and_sync() {
        fn check<T: Send + Sync>() {}
        check::<Renderer>();
    }

    /// wgpu validation errors, inside an error scope or not, come back as
    /// [`RenderError::Gpu`] on one line, naming the adapter; wgpu's default handler would
    /// panic.
    #[test]
    fn wgpu_validation_errors_are_errors_not_panics() {
        let Some(gpu) = gpu::open_with_depth_format(DEPTH_OUT_FORMAT) else {
            eprintln!("skipped: no adapter");
            return;
        };
        let bad = gpu::invalid_texture();
        let check = |r: Result<(), RenderError>| match r {
            Err(RenderError::Gpu { adapter, message }) => {
                assert_eq!(adapter, gpu.label());
                assert!(!message.is_empty() && !message.contains('\n'), "{message:?}");
                let text = RenderError::Gpu { adapter, message }.to_string();
                assert!(text.contains("mesa-vulkan-drivers"), "{text}");
            }
            other => panic!("expected a Gpu error, got {other:?}"),
        };
        check(gpu.checked(|| {
            let _ = gpu.device.create_texture(&bad);
            Ok(())
        }));
        // Outside a scope the handler keeps the error for the next checked call.
        let _ = gpu.device.create_texture(&bad);
        check(gpu.checked(|| Ok(())));
        assert_eq!(gpu.checked(|| Ok(())), Ok(()), "reported once");
    }

    /// A floor and a wall at known places; views see both and the sky.
    fn corner_scene() -> Scene {
        use crate::scene::{Material, Mesh, SceneMetadata};
        use glam::Vec3;
        let mut scene = Scene::new(SceneMetadata { name: "corner".into(), source: "test".into(), unit_scale: 1.0, warnings: vec![] });
        let quad = |name: &str, id: u32, corners: [Vec3; 4]| {
            let mut m = Mesh {
                name: name.into(),
                label: name.into(),
                instance_id: id,
                positions: corners.to_vec(),
                normals: vec![],
                uvs: vec![],
                indices: vec![0, 1, 2, 0, 2, 3],
                material: Material { double_sided: true, ..Material::from_color([0.6, 0.5, 0.4]) },
            };
            m.compute_normals();
            m
        };
        scene.meshes.push(quad("floor", 1, [Vec3::new(-3.0, 0.0, 1.0), Vec3::new(3.0, 0.0, 1.0), Vec3::new(3.0, 0.0, -5.0), Vec3::new(-3.0, 0.0, -5.0)]));
        scene.meshes.push(quad("wall", 2, [Vec3::new(-1.0, 0.0, -3.0), Vec3::new(1.0, 0.0, -3.0), Vec3::new(1.0, 1.5, -3.0), Vec3::new(-1.0, 1.5, -3.0)]));
        scene
    }

    /// Depth written as f32 bits into an R32Uint target (the fallback for adapters that
    /// cannot render to R32Float, e.g. OpenGL ES without EXT_color_buffer_float) reads
    /// back bit for bit as the R32Float target's, sky (infinity) included.
    #[test]
    fn depth_as_bits_matches_float_depth_bit_for_bit() {
        let (Some(float), Some(bits)) = (gpu::open_with_depth_format(DEPTH_OUT_FORMAT), gpu::open_with_depth_format(ID_FORMAT)) else {
            eprintln!("skipped: no adapter");
            return;
        };
        let scene = corner_scene();
        let prepared = PreparedScene::new(&scene, 64);
        let settings = RenderSettings { width: 40, height: 30, ..RenderSettings::square(1, Outputs::ALL) };
        let poses = [Pose5::new(glam::Vec3::new(0.0, 1.0, 0.5), 0.0, -0.3), Pose5::new(glam::Vec3::new(0.5, 0.6, -1.0), 0.4, 0.2)];
        let render = |gpu: gpu::Gpu| {
            assert!(gpu.depth_as_bits() == (gpu.depth_format == ID_FORMAT));
            let shard = Shard::new(std::sync::Arc::new(gpu), &prepared).unwrap();
            let pixels = 40 * 30 * poses.len();
            let (mut rgb, mut depth, mut ids) = (vec![0u8; pixels * 3], vec![0f32; pixels], vec![0u32; pixels]);
            shard.render(&poses, &[], &settings, &mut ViewSlices { rgb: &mut rgb, depth: &mut depth, ids: &mut ids }, &mut RenderTimings::default()).unwrap();
            (rgb, depth, ids)
        };
        let (rgb_f, depth_f, ids_f) = render(float);
        let (rgb_b, depth_b, ids_b) = render(bits);
        assert!(depth_f.iter().any(|d| d.is_infinite()) && depth_f.iter().any(|d| d.is_finite() && *d > 0.0), "the views see the sky and the scene");
        assert_eq!(depth_f.iter().map(|d| d.to_bits()).collect::<Vec<_>>(), depth_b.iter().map(|d| d.to_bits()).collect::<Vec<_>>());
        assert_eq!((rgb_f, ids_f), (rgb_b, ids_b));
    }
}

//! Shots in a learned camera style (docs/architecture.md § Moving subjects in the C ABI
//! and Python): the C spelling of the host layer's [`ImitateSpec`], the style models
//! behind a handle (`gait_host::imitate::load_style_model`), and the shot behind a follow
//! handle, so every `gait_follow_*` readback and the export work on it unchanged.

use std::ffi::c_char;
use std::sync::Arc;

use gait_host::imitate::{load_style_model, style_model, ImitateSpec};
use gait_runtime::imitate::{StepMotion, Style, StyleModel};

use crate::abi::{read_struct, OutStruct, Versioned};
use crate::error::{checked_ptr, guard, out_ptr, FfiError, FfiResult, GaitStatus};
use crate::follow::{follow, FollowState, GaitFollow, Imitation};
use crate::handle::{self, Call, Object};
use crate::rig::text;
use crate::scene::{scene, GaitScene};

/// Opaque handle of a loaded style network (`style_model.onnx` + `style_model.json`).
/// It belongs to no runtime: it may be used with the scenes of any runtime, and only
/// `gait_style_model_free` frees it. (ABI 8)
pub struct GaitStyleModel {
    _private: [u8; 0],
}

/// A learned camera style (`GaitImitateRequest::style`): the values are the style ids,
/// in the order of the host layer's styles. (ABI 8)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitStyle {
    /// Behind the subject, keeping its distance.
    Follow = 0,
    /// Beside it, tracking along.
    Side = 1,
    /// In front, backing away as it comes.
    Lead = 2,
    /// Circling it.
    Orbit = 3,
    /// Pulling back and up from close in front (a dronie).
    ZoomOut = 4,
    /// Rising from low beside it.
    Rise = 5,
}

/// Where each network step's camera motion comes from (`GaitImitateRequest::motion`).
/// (ABI 8)
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitStepMotion {
    /// Recovered from the predicted optical flow and the rendered depth (the default).
    Flow = 0,
    /// The camera step the network regresses beside the flow.
    Regressed = 1,
}

// The C values are the host layer's style ids (`Style::ALL` order).
const _: () = {
    use GaitStyle as G;
    assert!(Style::ALL.len() == 6);
    assert!(matches!(Style::ALL[G::Follow as usize], Style::Follow) && matches!(Style::ALL[G::Side as usize], Style::Side) && matches!(Style::ALL[G::Lead as usize], Style::Lead));
    assert!(matches!(Style::ALL[G::Orbit as usize], Style::Orbit) && matches!(Style::ALL[G::ZoomOut as usize], Style::ZoomOut) && matches!(Style::ALL[G::Rise as usize], Style::Rise));
};

/// The style of C value `value` (an index into the host layer's styles).
fn style_of(value: u32) -> Option<Style> {
    Style::ALL.get(value as usize).copied()
}

/// The C value of `style`.
fn style_id(style: Style) -> u32 {
    Style::ALL.iter().position(|&s| s == style).unwrap_or(0) as u32
}

/// The C value of `motion`.
fn motion_id(motion: StepMotion) -> u32 {
    (match motion {
        StepMotion::Flow => GaitStepMotion::Flow,
        StepMotion::Regressed => GaitStepMotion::Regressed,
    }) as u32
}

/// Every style's id and name, for messages.
fn style_names() -> String {
    Style::ALL.iter().enumerate().map(|(i, s)| format!("{i} {}", s.name())).collect::<Vec<_>>().join(", ")
}

/// What `gait_imitate` makes. Zero (and NULL) means "the default" for every field but
/// `framing_assist`, whose zero is a value (any negative number is its default); a
/// negative `path_assist` turns that assist off; a value outside a field's range is
/// `GAIT_STATUS_INVALID_ARGUMENT` naming it. (ABI 8; `path_assist` ABI 9)
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitImitateRequest {
    /// `sizeof(GaitImitateRequest)`.
    pub struct_size: u32,
    /// A `GaitStyle` (0: follow). The model must know it (`GaitStyleModelInfo::style_mask`).
    pub style: u32,
    /// The subject's name, NUL-terminated UTF-8 (a figure's or path subject's name, or an
    /// animated node of the file), or NULL: the scene's only subject.
    pub subject: *const c_char,
    /// Subject clock time of the first frame in seconds, ≥ 0 (0: the start of its
    /// motion).
    pub start_s: f32,
    /// Length in seconds, at least the network's past (1 s: 8 steps at 8 Hz) and at most
    /// 36,000 frames at `fps`; 0: the subject's motion from `start_s`, 2 to 10 s.
    pub duration_s: f32,
    /// Frames per second of the shot, (0, 240]; 0: 24. (The network steps at 8 Hz; the
    /// frames are interpolated between its steps.)
    pub fps: f32,
    /// Vertical field of view in radians, (0, π); 0: 60°.
    pub vertical_fov: f32,
    /// Frame width / height, 0.1..=10; 0: 16 / 9.
    pub aspect: f32,
    /// A `GaitStepMotion` (0: flow).
    pub motion: u32,
    /// Share of the aim's framing error corrected at each network step, [0, 1]; 0: none
    /// (the network's aim alone); negative: the default, 0.3. NaN is refused.
    pub framing_assist: f32,
    /// Ignored: the padding of ABI 8's struct, which an ABI 8 caller may leave unset.
    /// (ABI 9)
    pub reserved: u32,
    /// Share of the camera's offset from the style's parametric plan corrected at each
    /// network step while the subject is seen, (0, 1]; 0: the default, 0.1 (0.5 while it
    /// is hidden, the same ratio for any value); negative: none, the network alone. NaN
    /// is refused. (ABI 9)
    pub path_assist: f32,
}

// SAFETY: repr(C), struct_size first, integers, floats and a raw pointer.
unsafe impl Versioned for GaitImitateRequest {
    const NAME: &'static str = "GaitImitateRequest";
    /// ABI 8's struct: up to `framing_assist` and its padding.
    const MIN_SIZE: usize = std::mem::offset_of!(GaitImitateRequest, path_assist);
}

/// What a style model knows (`gait_style_model_info`). (ABI 8)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitStyleModelInfo {
    /// Set by the caller to `sizeof(GaitStyleModelInfo)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// Styles the network was trained on (its `style` input's columns, in order;
    /// `gait_style_model_style_name` names each).
    pub style_count: u32,
    /// Past network steps it reads (M).
    pub past_steps: u32,
    /// Future network steps it predicts (N).
    pub future_steps: u32,
    /// The styles it knows: bit `i` is set when it knows the `GaitStyle` of value `i`.
    pub style_mask: u32,
    /// Network steps per second (8).
    pub step_hz: f32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitStyleModelInfo {
    const NAME: &'static str = "GaitStyleModelInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitStyleModelInfo>();
}

/// How a learned-style shot was made (`gait_follow_imitation_info`): its request with
/// every default filled in and the network's steps. (ABI 8)
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitImitationInfo {
    /// Set by the caller to `sizeof(GaitImitationInfo)`; on return, the bytes the library
    /// filled.
    pub struct_size: u32,
    /// The `GaitStyle`.
    pub style: u32,
    /// The `GaitStepMotion`.
    pub motion: u32,
    /// Network steps of the shot (8 per second, both ends included), the warm start's
    /// among them.
    pub step_count: u32,
    /// Steps taken from the style's parametric mode before the network has its past
    /// (`GaitStyleModelInfo::past_steps` at most).
    pub warm_steps: u32,
    /// Network steps the collision checks shortened or dropped.
    pub corrected_steps: u32,
    /// Share of the aim's framing error corrected per step, [0, 1].
    pub framing_assist: f32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitImitationInfo {
    const NAME: &'static str = "GaitImitationInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitImitationInfo>();
}

/// The host layer's imitate spec for `r` (zero fields keep the host's defaults, a
/// negative `framing_assist` too, a negative `path_assist` is 0; the host layer checks
/// every range).
///
/// # Safety
/// `r.subject` is NULL or a NUL-terminated string.
pub(crate) unsafe fn imitate_spec(r: &GaitImitateRequest) -> FfiResult<ImitateSpec> {
    let bad = |message: String| FfiError::new(GaitStatus::InvalidArgument, message);
    let last = Style::ALL.len() - 1;
    let style = style_of(r.style).ok_or_else(|| bad(format!("request->style is {}: expected a GaitStyle, GAIT_STYLE_FOLLOW (0) to GAIT_STYLE_RISE ({last}) ({})", r.style, style_names())))?;
    let motion = match r.motion {
        x if x == GaitStepMotion::Flow as u32 => StepMotion::Flow,
        x if x == GaitStepMotion::Regressed as u32 => StepMotion::Regressed,
        other => return Err(bad(format!("request->motion is {other}: expected GAIT_STEP_MOTION_FLOW (0) or GAIT_STEP_MOTION_REGRESSED (1)"))),
    };
    // SAFETY: NUL-terminated by contract.
    let subject = if r.subject.is_null() { None } else { Some(unsafe { text(r.subject, "request->subject", "NULL takes the scene's only subject") }?) };
    let given = |v: f32| (v != 0.0).then_some(v);
    Ok(ImitateSpec {
        subject,
        style,
        start_s: r.start_s,
        duration_s: given(r.duration_s),
        fps: given(r.fps),
        vertical_fov: given(r.vertical_fov),
        aspect: given(r.aspect),
        motion,
        // NaN is not negative: it reaches the host layer, which refuses it.
        framing_assist: if r.framing_assist < 0.0 { None } else { Some(r.framing_assist) },
        path_assist: match r.path_assist {
            p if p < 0.0 => Some(0.0),
            p => given(p),
        },
    })
}

fn model(call: &mut Call, ptr: *const GaitStyleModel) -> FfiResult<Arc<StyleModel>> {
    call.get(handle::key(ptr), "style model", |o| match o {
        Object::StyleModel(m) => Some(m.clone()),
        _ => None,
    })
    .map(|(m, _)| m)
}

/// Loads the style network in the folder `dir` (NUL-terminated UTF-8): its
/// `style_model.onnx` and `style_model.json`, as `gait-train style export` writes them.
/// On success `*out` owns the model (free it with `gait_style_model_free`); on failure
/// `*out` is NULL. A missing or unreadable file, a manifest this runtime does not read
/// or a network that is not ONNX with the declared inputs and outputs is
/// `GAIT_STATUS_INVALID_ARGUMENT` naming the file. (ABI 8)
///
/// # Safety
/// `dir` is a NUL-terminated string; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_style_model_load(dir: *const c_char, out: *mut *mut GaitStyleModel) -> GaitStatus {
    guard("gait_style_model_load", || {
        // SAFETY: writable or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        // SAFETY: NUL-terminated by contract.
        let dir = unsafe { text(dir, "dir", "the model folder") }?;
        let loaded = load_style_model(std::path::Path::new(&dir))?;
        // A model is no runtime's: it owns itself.
        let key = Call::new().insert(0, Object::StyleModel(loaded))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Fills `*info` with what the model knows: the caller sets `struct_size`, the library
/// writes `min(struct_size, sizeof(GaitStyleModelInfo))` bytes and sets `struct_size` to
/// that. (ABI 8)
///
/// # Safety
/// `info` points to `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_style_model_info(model_handle: *mut GaitStyleModel, info: *mut GaitStyleModelInfo) -> GaitStatus {
    guard("gait_style_model_info", || {
        let m = model(&mut Call::new(), model_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(info, "info") }?;
        let manifest = m.manifest();
        out.write(GaitStyleModelInfo {
            struct_size: 0,
            style_count: u32::try_from(manifest.styles.len()).unwrap_or(u32::MAX),
            past_steps: u32::try_from(manifest.past_steps).unwrap_or(u32::MAX),
            future_steps: u32::try_from(manifest.future_steps).unwrap_or(u32::MAX),
            style_mask: manifest.styles.iter().fold(0, |mask, &s| mask | (1 << style_id(s))),
            step_hz: manifest.step_hz,
        });
        Ok(())
    })
}

/// Writes the name of the model's style `index` (0-based, below
/// `GaitStyleModelInfo::style_count`, in the order of its `style` input) into `name` as
/// NUL-terminated UTF-8 ("follow", "side", "lead", "orbit", "zoom-out", "rise", as the
/// CLI's `--style`). `name_len` is the buffer's size in bytes, at least the name's bytes
/// plus the NUL (16 always suffice), else `GAIT_STATUS_BUFFER_TOO_SMALL` (nothing
/// written). (ABI 8)
///
/// # Safety
/// `name` points to `name_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_style_model_style_name(model_handle: *mut GaitStyleModel, index: u32, name: *mut c_char, name_len: usize) -> GaitStatus {
    guard("gait_style_model_style_name", || {
        let m = model(&mut Call::new(), model_handle)?;
        let styles = &m.manifest().styles;
        let style = styles.get(index as usize).ok_or_else(|| FfiError::new(GaitStatus::InvalidArgument, format!("style {index} is out of range (the model has {} styles)", styles.len())))?;
        let text = style.name().as_bytes();
        let dst = checked_ptr(name.cast_const(), 1, "name")?.cast_mut();
        if name_len < text.len() + 1 {
            return Err(FfiError::new(GaitStatus::BufferTooSmall, format!("name_len is {name_len} bytes, style {index} ({:?}) needs {} (its UTF-8 and the NUL)", style.name(), text.len() + 1)));
        }
        // SAFETY: `name` holds `name_len ≥ len + 1` writable bytes (checked above).
        unsafe {
            std::ptr::copy_nonoverlapping(text.as_ptr(), dst.cast::<u8>(), text.len());
            dst.add(text.len()).write(0);
        }
        Ok(())
    })
}

/// Frees a style model (waits for the calls in flight that use it). The shots made with
/// it stay valid. (ABI 8)
#[no_mangle]
pub extern "C" fn gait_style_model_free(model_handle: *mut GaitStyleModel) -> GaitStatus {
    guard("gait_style_model_free", || handle::free(handle::key(model_handle), "style model", |o| matches!(o, Object::StyleModel(_))).map(drop))
}

/// Makes a shot of a moving subject of `scene` in a learned style: the style's
/// parametric mode for the network's first second (its past), then at 8 Hz the camera
/// step the network predicts from the features it sees, kept in free space and clear of
/// the subject, interpolated to the frame rate and smoothed; judged like any
/// moving-subject shot. `model` is a model from `gait_style_model_load`, or NULL: the
/// built-in model (the one in `policies/styles`, compiled in; a build without one says
/// so with `GAIT_STATUS_INVALID_ARGUMENT`). On success `*out` owns the shot, a follow handle: `gait_follow_info` (which
/// reports the style's parametric mode and request), `gait_follow_metrics`,
/// `gait_follow_frame`, `gait_follow_poses`, `gait_follow_times`,
/// `gait_follow_subject_name`, `gait_follow_export` and `gait_follow_free` work on it,
/// and `gait_follow_imitation_info` tells how the network made it. On failure `*out` is
/// NULL. An unknown style or subject, a style the model does not know or a field out of
/// range is `GAIT_STATUS_INVALID_ARGUMENT` naming it (checked before the built-in model
/// is looked for); a shot whose warm start or features fail, `GAIT_STATUS_SCENE`. The
/// same request, scene and model give the same shot. If the scene, its runtime or the
/// model is freed while this call runs, it returns `GAIT_STATUS_DESTROYED` and creates
/// nothing. (ABI 8)
///
/// # Safety
/// `request` points to `request->struct_size` readable bytes whose string is NULL or
/// NUL-terminated; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_imitate(scene_handle: *mut GaitScene, request: *const GaitImitateRequest, model_handle: *mut GaitStyleModel, out: *mut *mut GaitFollow) -> GaitStatus {
    guard("gait_imitate", || {
        // SAFETY (both): valid or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let r = unsafe { read_struct(request, "request") }?;
        let mut call = Call::new();
        let (s, owner) = scene(&mut call, scene_handle)?;
        let given = if model_handle.is_null() { None } else { Some(model(&mut call, model_handle)?) };
        // SAFETY: the string of `r` is NULL or NUL-terminated by contract.
        let spec = unsafe { imitate_spec(&r) }?;
        // The host layer's checks of the request, before the built-in model is loaded.
        spec.to_request(s.subject(spec.subject.as_deref())?)?;
        let m = match given {
            Some(m) => m,
            None => style_model(None)?,
        };
        let made = s.imitate(&spec, &m)?;
        let imitation = Imitation { style: made.style, motion: made.request.motion, framing_assist: made.request.framing_assist, steps: made.steps.len(), warm_steps: made.warm_steps, corrected_steps: made.corrected_steps };
        let key = call.insert(owner, Object::Follow(Arc::new(FollowState { scene: s, shot: made.shot, imitation: Some(imitation) })))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Fills `*info` with how a learned-style shot (from `gait_imitate`) was made: the
/// caller sets `struct_size`, the library writes `min(struct_size,
/// sizeof(GaitImitationInfo))` bytes and sets `struct_size` to that. A shot from
/// `gait_follow` is `GAIT_STATUS_INVALID_ARGUMENT` (it is no imitation). (ABI 8)
///
/// # Safety
/// `info` points to `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_follow_imitation_info(follow_handle: *mut GaitFollow, info: *mut GaitImitationInfo) -> GaitStatus {
    guard("gait_follow_imitation_info", || {
        let f = follow(&mut Call::new(), follow_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(info, "info") }?;
        let i = f.imitation.as_ref().ok_or_else(|| FfiError::new(GaitStatus::InvalidArgument, "the shot is not an imitation (it was planned with gait_follow, not gait_imitate)"))?;
        let count = |n: usize| u32::try_from(n).unwrap_or(u32::MAX);
        out.write(GaitImitationInfo { struct_size: 0, style: style_id(i.style), motion: motion_id(i.motion), step_count: count(i.steps), warm_steps: count(i.warm_steps), corrected_steps: count(i.corrected_steps), framing_assist: i.framing_assist });
        Ok(())
    })
}

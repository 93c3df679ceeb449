//! Policies, tours, shot lists and the exclusions that make successive answers differ.

use std::ffi::c_char;
use std::sync::Arc;

use gait_host::{HostScene, PolicyChoice, ShotSpec, TourSpec};
use gait_runtime::plan::{self, ExclusionId, Interpolation, PlannerMode, Shot, Tour};
use gait_runtime::policy::Policy;

use crate::abi::{holds, read_struct, OutStruct, Versioned};
use crate::error::{arg, guard, out_ptr, string_arg, write_out, FfiError, FfiResult, GaitStatus};
use crate::handle::{self, Call, Object};
use crate::render::GaitPose;
use crate::rig::{rig_spec, GaitRigDesc};
use crate::runtime::{runtime, GaitRuntime};
use crate::scene::{scene, GaitScene};

/// Opaque handle of a trained policy (policy.onnx + policy.json).
pub struct GaitPolicy {
    _private: [u8; 0],
}

/// Opaque handle of a planned tour: 16 keyframes and the dense path between them.
pub struct GaitTour {
    _private: [u8; 0],
}

/// Opaque handle of a list of suggested shots, best first.
pub struct GaitShots {
    _private: [u8; 0],
}

/// How the CMA-ES planner searches when a tour has no policy.
#[repr(u32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GaitPlannerMode {
    /// The runtime's default planner (greedy).
    Default = 0,
    /// The whole 15 × 5 action sequence at once (GAIT's CMA-ES baseline).
    Sequence = 1,
    /// One action per step, each maximizing its step's reward.
    Greedy = 2,
}

/// What `gait_suggest_tour` plans. Zero means "the default" for every numeric field; a
/// value outside a field's range is `GAIT_STATUS_INVALID_ARGUMENT`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitTourRequest {
    /// `sizeof(GaitTourRequest)`, at least 88 (the first version, up to `remember`).
    pub struct_size: u32,
    /// Nonzero: start at `start`; zero: the best of `start_candidates` sampled valid poses.
    pub has_start: u32,
    /// Start pose (meters, radians; |pitch| ≤ `GAIT_MAX_PITCH`); must be a valid camera
    /// pose.
    pub start: GaitPose,
    /// Seed of start sampling and planning: the same seed gives the same tour.
    pub seed: u64,
    /// A policy from `gait_policy_load`, or NULL: the built-in policy trained on this
    /// scene if there is one (builtin:room), else CMA-ES (see `no_policy`). The built-in
    /// interior policy is loaded from `policies/interior` like any other.
    pub policy: *const GaitPolicy,
    /// A `GaitPlannerMode` value (CMA-ES only).
    pub planner_mode: u32,
    /// CMA-ES population, `GAIT_MIN_POPSIZE..=GAIT_MAX_POPSIZE` (2..=10000); 0: the
    /// scene's default, 24 on an interior, 100 (GAIT) on an object or open scene.
    pub popsize: u32,
    /// CMA-ES generations (per step when greedy), 1..=`GAIT_MAX_GENERATIONS` (1000); 0:
    /// the scene's default, 6 on an interior, 20 elsewhere.
    pub generations: u32,
    /// CMA-ES initial step size in action units, (0, `GAIT_MAX_SIGMA`] (10); 0: the
    /// scene's default, 0.3 on an interior, 1.0 (GAIT) elsewhere.
    pub sigma: f32,
    /// Wall-clock limit of the search in seconds, (0, `GAIT_MAX_TIME_BUDGET_S`] (a day);
    /// 0: none. A budget makes the result depend on the machine's speed.
    pub time_budget_s: f32,
    /// Sampled start candidates when `has_start` is 0, 1..=`GAIT_MAX_START_CANDIDATES`
    /// (10000); 0: 32.
    pub start_candidates: u32,
    /// Nonzero: C²-smooth interpolation between keyframes; zero: linear + slerp (GAIT).
    pub smooth: u32,
    /// Dense poses between consecutive keyframes, 1..=`GAIT_MAX_FRAMES_BETWEEN` (1000);
    /// 0: 9 (GAIT: 151 frames in all).
    pub frames_between: u32,
    /// Tour length in seconds for `gait_tour_sample`, (0, `GAIT_MAX_DURATION_S`] (an
    /// hour); 0: 5.
    pub duration_s: f32,
    /// Nonzero: add the tour's end pose to the scene's exclusions, so the next tour differs.
    pub remember: u32,
    /// Nonzero: plan with CMA-ES even where a built-in policy fits the scene (`policy`
    /// must then be NULL). (ABI 3)
    pub no_policy: u32,
    /// The rig that carries the camera (a `GaitRigDesc`, read during the call), or NULL:
    /// a free camera. With a rig every keyframe is a pose it reaches with its links clear
    /// of the scene, the frames between move in joint space within its velocity limits
    /// (the tour is slowed down when they need it: `GaitTourInfo::duration_s` then exceeds
    /// `duration_s`), and `gait_tour_rig_info` / `gait_tour_rig_joints` read its joints.
    /// A rig that cannot be read is `GAIT_STATUS_INVALID_ARGUMENT` naming the file.
    /// (ABI 6)
    pub rig: *const GaitRigDesc,
}

// SAFETY: repr(C), struct_size first, integers, floats and raw pointers.
unsafe impl Versioned for GaitTourRequest {
    const NAME: &'static str = "GaitTourRequest";
    const MIN_SIZE: usize = std::mem::offset_of!(GaitTourRequest, no_policy);
}

/// One keyframe of a tour. Keyframe 0 is the start: reward 0, smoothness and diversity 1.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitKeyframe {
    /// Set by the caller to `sizeof(GaitKeyframe)`; on return, the bytes the library filled.
    pub struct_size: u32,
    /// Nonzero when the step to this keyframe was a valid move (the camera stays put otherwise).
    pub valid: u32,
    /// Camera pose (meters, radians).
    pub pose: GaitPose,
    /// Time of the keyframe in the tour, seconds.
    pub time_s: f32,
    /// Aesthetic score A ∈ [0, 1].
    pub aesthetic: f32,
    /// Temporal smoothness S ∈ [0, 1].
    pub smoothness: f32,
    /// Diversity D ∈ [0, 1] with respect to the exclusions.
    pub diversity: f32,
    /// Step reward r = A·S·D, or −10 for a refused move.
    pub reward: f32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitKeyframe {
    const NAME: &'static str = "GaitKeyframe";
    const MIN_SIZE: usize = std::mem::size_of::<GaitKeyframe>();
}

/// Summary of a tour.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitTourInfo {
    /// Set by the caller to `sizeof(GaitTourInfo)`; on return, the bytes the library filled.
    pub struct_size: u32,
    /// Keyframes (T + 1 = 16).
    pub keyframe_count: u32,
    /// Dense path poses, keyframes included.
    pub frame_count: u32,
    /// Nonzero when a policy chose the actions, zero for CMA-ES.
    pub from_policy: u32,
    /// Tour length in seconds.
    pub duration_s: f32,
    /// Dense frames per second.
    pub fps: f32,
    /// Sum of the step rewards.
    pub total_return: f32,
    /// Sum of the step rewards discounted by 0.99 per step.
    pub discounted_return: f32,
}

// SAFETY: repr(C), struct_size first, integers and floats.
unsafe impl Versioned for GaitTourInfo {
    const NAME: &'static str = "GaitTourInfo";
    const MIN_SIZE: usize = std::mem::size_of::<GaitTourInfo>();
}

/// What `gait_suggest_shots` looks for. Zero means "the default" for every numeric field
/// but `k`; a value outside a field's range is `GAIT_STATUS_INVALID_ARGUMENT`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct GaitShotsRequest {
    /// `sizeof(GaitShotsRequest)`, at least 32 (the first version, up to `remember`).
    pub struct_size: u32,
    /// Number of shots wanted, 1..=`GAIT_MAX_SHOTS` (64).
    pub k: u32,
    /// Seed: the same seed gives the same shots.
    pub seed: u64,
    /// Least normalized pose distance between two shots and from each exclusion,
    /// (0, `GAIT_MAX_SEPARATION`] (4.2); 0: 0.5.
    pub min_separation: f32,
    /// Valid poses sampled and scored before refinement, 1..=`GAIT_MAX_SHOT_SAMPLES`
    /// (16384); 0: 256.
    pub samples: u32,
    /// Nonzero: add the best shots (at most 4) to the scene's exclusions.
    pub remember: u32,
    /// The rig that carries the camera (a `GaitRigDesc`, read during the call), or NULL:
    /// a free camera. With a rig only views it reaches with its links clear of the scene.
    /// A rig that cannot be read is `GAIT_STATUS_INVALID_ARGUMENT` naming the file.
    /// (ABI 6)
    pub rig: *const GaitRigDesc,
}

// SAFETY: repr(C), struct_size first, integers, floats and a raw pointer.
unsafe impl Versioned for GaitShotsRequest {
    const NAME: &'static str = "GaitShotsRequest";
    const MIN_SIZE: usize = std::mem::offset_of!(GaitShotsRequest, rig);
}

/// One suggested shot.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default)]
pub struct GaitShot {
    /// Set by the caller to `sizeof(GaitShot)`; on return, the bytes the library filled.
    pub struct_size: u32,
    /// Camera pose (meters, radians).
    pub pose: GaitPose,
    /// Aesthetic score ∈ [0, 1].
    pub score: f32,
}

// SAFETY: repr(C), struct_size first, floats.
unsafe impl Versioned for GaitShot {
    const NAME: &'static str = "GaitShot";
    const MIN_SIZE: usize = std::mem::size_of::<GaitShot>();
}

fn same_runtime(rt_key: u64, owner: u64, what: &str) -> FfiResult {
    if rt_key != owner {
        return Err(FfiError::new(GaitStatus::InvalidHandle, format!("the {what} belongs to another runtime")));
    }
    Ok(())
}

/// Loads a policy: `path` is a folder holding policy.onnx and policy.json, or the .onnx
/// file itself (its manifest beside it with the .json extension). With
/// `allow_any_scene` nonzero the scene fingerprint is not checked (multi-scene
/// policies); everything else the manifest records still is, when a tour uses it.
///
/// # Safety
/// `path` is a NUL-terminated string; `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_policy_load(runtime_handle: *mut GaitRuntime, path: *const c_char, allow_any_scene: u32, out: *mut *mut GaitPolicy) -> GaitStatus {
    guard("gait_policy_load", || {
        // SAFETY: writable or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let mut call = Call::new();
        let (_, rt_key) = runtime(&mut call, runtime_handle)?;
        // SAFETY: NUL-terminated by contract.
        let path = unsafe { string_arg(path, "path") }?;
        let mut policy = Policy::open(std::path::Path::new(&path)).map_err(|e| FfiError::new(GaitStatus::Policy, e.to_string()))?;
        policy.set_allow_any_scene(allow_any_scene != 0);
        let key = call.insert(rt_key, Object::Policy(Arc::new(policy)))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// Frees a policy (waits for the calls in flight that use it; they return
/// `GAIT_STATUS_DESTROYED`).
#[no_mangle]
pub extern "C" fn gait_policy_free(policy: *mut GaitPolicy) -> GaitStatus {
    guard("gait_policy_free", || handle::free(handle::key(policy), "policy", |o| matches!(o, Object::Policy(_))).map(drop))
}

/// The host layer's tour spec for `r` (zero fields keep the host's defaults; the host
/// layer checks every range) and policy `policy` (NULL: `r.no_policy` decides between the
/// built-in policy and the planner).
///
/// # Safety
/// `r.rig` is NULL or points to a `GaitRigDesc` as its documentation requires.
pub(crate) unsafe fn tour_spec(r: &GaitTourRequest, policy: Option<Arc<Policy>>, defaults: TourSpec) -> FfiResult<TourSpec> {
    // A `struct_size` that cuts through `rig` is a caller without it: NULL.
    let rig = if holds(r, std::mem::offset_of!(GaitTourRequest, rig) + std::mem::size_of::<*const GaitRigDesc>()) { r.rig } else { std::ptr::null() };
    // SAFETY: forwarded contract.
    let rig = unsafe { rig_spec(rig, "request->rig") }?;
    let mut spec = TourSpec { seed: r.seed, remember: r.remember != 0, rig, ..defaults };
    if r.has_start != 0 {
        spec.start = Some(r.start.to_pose("start")?);
    }
    spec.policy = match (policy, r.no_policy != 0) {
        (Some(_), true) => return Err(FfiError::new(GaitStatus::InvalidArgument, "request->policy is set and request->no_policy asks for none")),
        (Some(p), false) => PolicyChoice::Policy(p),
        (None, true) => PolicyChoice::Planner,
        (None, false) => PolicyChoice::Auto,
    };
    spec.planner = match r.planner_mode {
        x if x == GaitPlannerMode::Default as u32 => spec.planner,
        x if x == GaitPlannerMode::Sequence as u32 => PlannerMode::Sequence,
        x if x == GaitPlannerMode::Greedy as u32 => PlannerMode::Greedy,
        other => return Err(FfiError::new(GaitStatus::InvalidArgument, format!("planner_mode {other} is not GAIT_PLANNER_MODE_DEFAULT (0), GAIT_PLANNER_MODE_SEQUENCE (1) or GAIT_PLANNER_MODE_GREEDY (2)"))),
    };
    if r.popsize != 0 {
        spec.popsize = r.popsize as usize;
    }
    if r.generations != 0 {
        spec.generations = r.generations as u64;
    }
    if r.sigma != 0.0 {
        spec.sigma = r.sigma as f64;
    }
    if r.time_budget_s != 0.0 {
        spec.time_budget_s = Some(r.time_budget_s as f64);
    }
    if r.start_candidates != 0 {
        spec.start_candidates = r.start_candidates as usize;
    }
    if r.frames_between != 0 {
        spec.frames_between = r.frames_between as usize;
    }
    if r.duration_s != 0.0 {
        spec.duration_s = r.duration_s;
    }
    spec.interpolation = if r.smooth != 0 { Interpolation::Smooth } else { Interpolation::Linear };
    Ok(spec)
}

/// Plans a tour on `scene`: 16 keyframes (T = 15 steps) from a policy rollout (the
/// request's policy, else the built-in policy trained on this scene, unless `no_policy`)
/// or from CMA-ES (the scene's defaults for fields left 0), against the scene's
/// exclusions, and the dense
/// collision-checked path between them. On success `*out` owns the tour (free it with
/// `gait_tour_free`); on failure `*out` is NULL. Concurrent calls are allowed; with the
/// same inputs they give the same tour as sequential calls. If the runtime, the scene or
/// the policy is freed while this call plans, it returns `GAIT_STATUS_DESTROYED` and
/// creates nothing.
///
/// # Safety
/// `request` points to `request->struct_size` readable bytes (and `request->rig`, when
/// set, to a `GaitRigDesc` as documented there); `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_suggest_tour(runtime_handle: *mut GaitRuntime, scene_handle: *mut GaitScene, request: *const GaitTourRequest, out: *mut *mut GaitTour) -> GaitStatus {
    guard("gait_suggest_tour", || {
        // SAFETY (both): valid or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let r = unsafe { read_struct(request, "request") }?;
        let mut call = Call::new();
        let (_, rt_key) = runtime(&mut call, runtime_handle)?;
        let (s, owner) = scene(&mut call, scene_handle)?;
        same_runtime(rt_key, owner, "scene")?;
        let policy = if r.policy.is_null() {
            None
        } else {
            let (p, owner) = call.get(handle::key(r.policy), "policy", |o| match o {
                Object::Policy(p) => Some(p.clone()),
                _ => None,
            })?;
            same_runtime(rt_key, owner, "policy")?;
            Some(p)
        };
        // SAFETY: `r.rig` is NULL or valid by contract.
        let tour = s.tour(&unsafe { tour_spec(&r, policy, s.default_tour_spec()) }?)?.tour;
        let key = call.insert(rt_key, Object::Tour(Arc::new(tour)))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

pub(crate) fn tour(call: &mut Call, ptr: *const GaitTour) -> FfiResult<Arc<Tour>> {
    call.get(handle::key(ptr), "tour", |o| match o {
        Object::Tour(t) => Some(t.clone()),
        _ => None,
    })
    .map(|(t, _)| t)
}

/// Fills `*info` with the tour's summary: the caller sets `struct_size`, the library
/// writes `min(struct_size, sizeof(GaitTourInfo))` bytes and sets `struct_size` to that.
///
/// # Safety
/// `info` points to `info->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_info(tour_handle: *mut GaitTour, info: *mut GaitTourInfo) -> GaitStatus {
    guard("gait_tour_info", || {
        let mut call = Call::new();
        let t = tour(&mut call, tour_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(info, "info") }?;
        out.write(GaitTourInfo {
            struct_size: 0,
            keyframe_count: t.keyframes.len() as u32,
            frame_count: t.frames.len() as u32,
            from_policy: u32::from(t.source == plan::TourSource::Policy),
            duration_s: t.duration_s,
            fps: t.fps,
            total_return: t.total_return,
            discounted_return: t.discounted_return,
        });
        Ok(())
    })
}

/// Writes the number of keyframes (16 for T = 15) to `*count`.
///
/// # Safety
/// `count` points to a writable `uint32_t`.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_keyframe_count(tour_handle: *mut GaitTour, count: *mut u32) -> GaitStatus {
    guard("gait_tour_keyframe_count", || {
        let t = tour(&mut Call::new(), tour_handle)?;
        // SAFETY: valid by contract when non-null.
        unsafe { write_out(count, t.keyframes.len() as u32, "count") }
    })
}

/// Fills `*keyframe` with keyframe `index` (0-based, below the keyframe count): the
/// caller sets `struct_size`, the library writes `min(struct_size,
/// sizeof(GaitKeyframe))` bytes and sets `struct_size` to that.
///
/// # Safety
/// `keyframe` points to `keyframe->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_keyframe(tour_handle: *mut GaitTour, index: u32, keyframe: *mut GaitKeyframe) -> GaitStatus {
    guard("gait_tour_keyframe", || {
        let mut call = Call::new();
        let t = tour(&mut call, tour_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(keyframe, "keyframe") }?;
        let k = t.keyframes.get(index as usize).ok_or_else(|| FfiError::new(GaitStatus::InvalidArgument, format!("keyframe {index} is out of range (the tour has {})", t.keyframes.len())))?;
        let frame = index as usize * (t.frames_between + 1);
        out.write(GaitKeyframe {
            struct_size: 0,
            valid: u32::from(k.parts.is_none_or(|p| p.valid)),
            pose: k.pose.into(),
            time_s: t.frame_time(frame),
            aesthetic: k.aesthetic,
            smoothness: k.parts.map_or(1.0, |p| p.smoothness),
            diversity: k.parts.map_or(1.0, |p| p.diversity),
            reward: k.reward.unwrap_or(0.0),
        });
        Ok(())
    })
}

/// The camera pose at `seconds` (finite) into the tour (clamped to its length), between
/// the dense frames by linear position and slerped orientation. For playback at any rate.
///
/// # Safety
/// `pose` points to a writable `GaitPose`.
#[no_mangle]
pub unsafe extern "C" fn gait_tour_sample(tour_handle: *mut GaitTour, seconds: f32, pose: *mut GaitPose) -> GaitStatus {
    guard("gait_tour_sample", || {
        let mut call = Call::new();
        let t = tour(&mut call, tour_handle)?;
        if !seconds.is_finite() {
            return Err(FfiError::new(GaitStatus::InvalidArgument, format!("seconds {seconds} is out of range (allowed: finite numbers)")));
        }
        // SAFETY: valid by contract when non-null.
        unsafe { write_out(pose, t.sample(seconds).into(), "pose") }
    })
}

/// Frees a tour.
#[no_mangle]
pub extern "C" fn gait_tour_free(tour_handle: *mut GaitTour) -> GaitStatus {
    guard("gait_tour_free", || handle::free(handle::key(tour_handle), "tour", |o| matches!(o, Object::Tour(_))).map(drop))
}

/// Suggests `request->k` distinct views of `scene` with the highest aesthetic scores, at
/// least `min_separation` apart and from the scene's exclusions, best first. On success
/// `*out` owns the list (free it with `gait_shots_free`); on failure `*out` is NULL. If
/// the runtime or the scene is freed meanwhile, it returns `GAIT_STATUS_DESTROYED` and
/// creates nothing.
///
/// # Safety
/// `request` points to `request->struct_size` readable bytes (and `request->rig`, when
/// set, to a `GaitRigDesc` as documented there); `out` points to writable storage.
#[no_mangle]
pub unsafe extern "C" fn gait_suggest_shots(runtime_handle: *mut GaitRuntime, scene_handle: *mut GaitScene, request: *const GaitShotsRequest, out: *mut *mut GaitShots) -> GaitStatus {
    guard("gait_suggest_shots", || {
        // SAFETY (both): valid or NULL by contract.
        let out = unsafe { out_ptr(out) }?;
        let r = unsafe { read_struct(request, "request") }?;
        let mut call = Call::new();
        let (_, rt_key) = runtime(&mut call, runtime_handle)?;
        let (s, owner) = scene(&mut call, scene_handle)?;
        same_runtime(rt_key, owner, "scene")?;
        // SAFETY: `r.rig` is NULL or valid by contract.
        let shots = s.shots(&unsafe { shot_spec(&r) }?)?;
        let key = call.insert(rt_key, Object::Shots(Arc::new(shots)))?;
        // SAFETY: checked non-null above.
        unsafe { *out = handle::ptr(key) };
        Ok(())
    })
}

/// The host layer's shot spec for `r` (zero fields keep the host's defaults; the host
/// layer checks every range).
///
/// # Safety
/// `r.rig` is NULL or points to a `GaitRigDesc` as its documentation requires.
pub(crate) unsafe fn shot_spec(r: &GaitShotsRequest) -> FfiResult<ShotSpec> {
    // A `struct_size` that cuts through `rig` is a caller without it: NULL.
    let rig = if holds(r, std::mem::offset_of!(GaitShotsRequest, rig) + std::mem::size_of::<*const GaitRigDesc>()) { r.rig } else { std::ptr::null() };
    // SAFETY: forwarded contract.
    let rig = unsafe { rig_spec(rig, "request->rig") }?;
    let mut spec = ShotSpec { k: r.k as usize, seed: r.seed, remember: r.remember != 0, rig, ..ShotSpec::default() };
    if r.min_separation != 0.0 {
        spec.min_separation = r.min_separation;
    }
    if r.samples != 0 {
        spec.samples = r.samples as usize;
    }
    Ok(spec)
}

fn shots(call: &mut Call, ptr: *const GaitShots) -> FfiResult<Arc<Vec<Shot>>> {
    call.get(handle::key(ptr), "shot list", |o| match o {
        Object::Shots(s) => Some(s.clone()),
        _ => None,
    })
    .map(|(s, _)| s)
}

/// Writes the number of shots found to `*count` (at most k; fewer when the scene has
/// too little free space for k separated views).
///
/// # Safety
/// `count` points to a writable `uint32_t`.
#[no_mangle]
pub unsafe extern "C" fn gait_shots_count(shots_handle: *mut GaitShots, count: *mut u32) -> GaitStatus {
    guard("gait_shots_count", || {
        let s = shots(&mut Call::new(), shots_handle)?;
        // SAFETY: valid by contract when non-null.
        unsafe { write_out(count, s.len() as u32, "count") }
    })
}

/// Fills `*shot` with shot `index` (0 = best; below the shot count): the caller sets
/// `struct_size`, the library writes `min(struct_size, sizeof(GaitShot))` bytes and sets
/// `struct_size` to that.
///
/// # Safety
/// `shot` points to `shot->struct_size` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_shot(shots_handle: *mut GaitShots, index: u32, shot: *mut GaitShot) -> GaitStatus {
    guard("gait_shot", || {
        let mut call = Call::new();
        let s = shots(&mut call, shots_handle)?;
        // SAFETY: valid by contract when non-null.
        let out = unsafe { OutStruct::new(shot, "shot") }?;
        let v = s.get(index as usize).ok_or_else(|| FfiError::new(GaitStatus::InvalidArgument, format!("shot {index} is out of range (the list has {})", s.len())))?;
        out.write(GaitShot { struct_size: 0, pose: v.pose.into(), score: v.score });
        Ok(())
    })
}

/// Frees a shot list.
#[no_mangle]
pub extern "C" fn gait_shots_free(shots_handle: *mut GaitShots) -> GaitStatus {
    guard("gait_shots_free", || handle::free(handle::key(shots_handle), "shot list", |o| matches!(o, Object::Shots(_))).map(drop))
}

fn session(call: &mut Call, scene_handle: *const GaitScene) -> FfiResult<Arc<HostScene>> {
    scene(call, scene_handle).map(|(s, _)| s)
}

/// Adds an exclusion to `scene`: later tours and shots keep away from `pose` (meters,
/// radians; |pitch| ≤ `GAIT_MAX_PITCH`) by `radius` in normalized pose units, (0,
/// `GAIT_MAX_SEPARATION`] (GAIT trains with 0.3..1.3). At most 4 at once. Writes its id
/// to `*id` (may be NULL).
///
/// # Safety
/// `pose` points to a `GaitPose`; `id` is NULL or writable.
#[no_mangle]
pub unsafe extern "C" fn gait_exclusion_add(scene_handle: *mut GaitScene, pose: *const GaitPose, radius: f32, id: *mut u64) -> GaitStatus {
    guard("gait_exclusion_add", || {
        let mut call = Call::new();
        let s = session(&mut call, scene_handle)?;
        // SAFETY: valid by contract when non-null.
        let pose = unsafe { arg(pose, "pose") }?;
        let new = s.add_exclusion(pose.to_array(), radius)?;
        if !id.is_null() {
            // SAFETY: non-null and writable by contract.
            unsafe { write_out(id, new.0, "id") }?;
        }
        Ok(())
    })
}

/// Removes exclusion `id` from `scene`.
#[no_mangle]
pub extern "C" fn gait_exclusion_remove(scene_handle: *mut GaitScene, id: u64) -> GaitStatus {
    guard("gait_exclusion_remove", || {
        let s = session(&mut Call::new(), scene_handle)?;
        let removed = s.exclusions().remove(ExclusionId(id));
        removed.map(drop).map_err(|e| FfiError::new(GaitStatus::InvalidArgument, e.to_string()))
    })
}

/// Removes every exclusion of `scene`.
#[no_mangle]
pub extern "C" fn gait_exclusion_clear(scene_handle: *mut GaitScene) -> GaitStatus {
    guard("gait_exclusion_clear", || {
        let s = session(&mut Call::new(), scene_handle)?;
        s.exclusions().clear();
        Ok(())
    })
}

/// Writes the number of active exclusions of `scene` (0..=4) to `*count`.
///
/// # Safety
/// `count` points to a writable `uint32_t`.
#[no_mangle]
pub unsafe extern "C" fn gait_exclusion_count(scene_handle: *mut GaitScene, count: *mut u32) -> GaitStatus {
    guard("gait_exclusion_count", || {
        let s = session(&mut Call::new(), scene_handle)?;
        let n = s.exclusions().count();
        // SAFETY: valid by contract when non-null.
        unsafe { write_out(count, n as u32, "count") }
    })
}

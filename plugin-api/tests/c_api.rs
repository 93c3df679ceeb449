//! The C ABI called as C would call it (through the `extern "C"` functions), with the
//! real renderer: happy paths and every error path. The hardening promises (old and
//! misaligned structs, NULL handles, ranges, frees during calls) are in
//! `c_api/hardening.rs`; camera rigs in `c_api/rig.rs`; moving subjects in `c_api/follow.rs`;
//! learned-style shots in `c_api/imitate.rs`.

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use gait::*;

#[path = "c_api/follow.rs"]
mod follow;
#[path = "c_api/hardening.rs"]
mod hardening;
#[path = "c_api/imitate.rs"]
mod imitate;
#[path = "c_api/rig.rs"]
mod rig;

/// A real glTF scene from the shared test data.
const LIVING_ROOM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/scenes/living-room/furnished_living_room.gltf");

fn last_error() -> String {
    // SAFETY: gait_last_error never returns NULL and the string lives until the next failure.
    unsafe { CStr::from_ptr(gait_last_error()) }.to_string_lossy().into_owned()
}

/// A complete configuration of the current header: every field 0 (the default).
fn config() -> GaitRuntimeConfig {
    // SAFETY: all-zero is a valid GaitRuntimeConfig (integers and floats).
    GaitRuntimeConfig { struct_size: std::mem::size_of::<GaitRuntimeConfig>() as u32, abi_version: GAIT_ABI_VERSION, ..unsafe { std::mem::zeroed() } }
}

fn new_runtime() -> *mut GaitRuntime {
    let mut rt = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&config(), &mut rt) }, GaitStatus::Ok, "{}", last_error());
    rt
}

fn load(rt: *mut GaitRuntime, spec: &str) -> Result<*mut GaitScene, (GaitStatus, String)> {
    let c = CString::new(spec).unwrap();
    let mut scene = null_mut();
    match unsafe { gait_scene_load(rt, c.as_ptr(), &mut scene) } {
        GaitStatus::Ok => Ok(scene),
        s => Err((s, last_error())),
    }
}

#[test]
fn version_and_abi_are_reported() {
    let v = unsafe { CStr::from_ptr(gait_version()) }.to_str().unwrap();
    assert_eq!(v, env!("CARGO_PKG_VERSION"));
    assert_eq!(gait_abi_version(), GAIT_ABI_VERSION);
}

#[test]
fn runtime_arguments_are_checked() {
    let mut rt = null_mut();
    assert_eq!(unsafe { gait_runtime_create(null(), &mut rt) }, GaitStatus::Ok, "NULL config means defaults");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::InvalidHandle, "a double free is reported");
    assert!(last_error().contains("not valid"), "{}", last_error());
    assert_eq!(unsafe { gait_runtime_create(null(), null_mut()) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`out` is NULL"));
    let small = GaitRuntimeConfig { struct_size: 4, ..config() };
    assert_eq!(unsafe { gait_runtime_create(&small, &mut rt) }, GaitStatus::StructSize);
    assert!(last_error().contains("struct_size is 4"), "{}", last_error());
    assert!(rt.is_null(), "a failed call leaves *out NULL");
    let future = GaitRuntimeConfig { abi_version: 99, ..config() };
    assert_eq!(unsafe { gait_runtime_create(&future, &mut rt) }, GaitStatus::InvalidArgument);
    let bad = GaitRuntimeConfig { clearance_m: -1.0, ..future };
    let bad = GaitRuntimeConfig { abi_version: GAIT_ABI_VERSION, ..bad };
    assert_eq!(unsafe { gait_runtime_create(&bad, &mut rt) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("clearance_m"));
}

#[test]
fn handles_are_checked_not_trusted() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    // A foreign pointer, a NULL and a handle of the wrong kind.
    let foreign = 0x1234usize as *mut GaitRuntime;
    assert_eq!(load(foreign, "builtin:room").unwrap_err().0, GaitStatus::InvalidHandle);
    assert_eq!(load(null_mut(), "builtin:room").unwrap_err().0, GaitStatus::NullPointer);
    let (status, msg) = load(scene.cast(), "builtin:room").unwrap_err();
    assert_eq!(status, GaitStatus::InvalidHandle);
    assert!(msg.contains("is a scene, not a runtime"), "{msg}");
    // Destroying the runtime frees its scenes.
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    let mut info = GaitSceneInfo { struct_size: std::mem::size_of::<GaitSceneInfo>() as u32, ..unsafe { std::mem::zeroed() } };
    assert_eq!(unsafe { gait_scene_info(scene, &mut info) }, GaitStatus::InvalidHandle);
    assert_eq!(gait_scene_free(scene), GaitStatus::InvalidHandle);
}

#[test]
fn loading_reports_missing_and_broken_files_by_name() {
    let rt = new_runtime();
    let (status, msg) = load(rt, "/nonexistent/room.gltf").unwrap_err();
    assert_eq!(status, GaitStatus::Scene);
    assert!(msg.contains("/nonexistent/room.gltf"), "{msg}");
    let (status, msg) = load(rt, "scene.fbx").unwrap_err();
    assert_eq!(status, GaitStatus::Scene);
    assert!(msg.contains("scene.fbx"), "{msg}");
    let mut scene = null_mut();
    assert_eq!(unsafe { gait_scene_load(rt, null(), &mut scene) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`path` is NULL"));
    let not_utf8 = [0xffu8, 0xfe, 0];
    assert_eq!(unsafe { gait_scene_load(rt, not_utf8.as_ptr().cast(), &mut scene) }, GaitStatus::InvalidArgument);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// A 4 m × 2.5 m × 4 m room in centimeters, Z up, faces pointing inward.
fn box_room_desc(positions: &[f32], indices: &[u32], label: &CStr) -> GaitMeshDesc {
    GaitMeshDesc {
        struct_size: std::mem::size_of::<GaitMeshDesc>() as u32,
        vertex_count: (positions.len() / 3) as u32,
        positions: positions.as_ptr(),
        normals: null(),
        uvs: null(),
        index_count: indices.len() as u32,
        indices: indices.as_ptr(),
        transform: null(),
        base_color: [0.6, 0.5, 0.4, 1.0],
        emissive: [0.0; 3],
        double_sided: 1,
        texture_rgba8: null(),
        texture_width: 0,
        texture_height: 0,
        label: label.as_ptr(),
    }
}

fn box_room_cm_z_up() -> (Vec<f32>, Vec<u32>) {
    let (x, y, z) = (400.0f32, 400.0f32, 250.0f32);
    let mut p = Vec::new();
    for i in 0..8 {
        p.extend([if i & 1 == 0 { 0.0 } else { x }, if i & 2 == 0 { 0.0 } else { y }, if i & 4 == 0 { 0.0 } else { z }]);
    }
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    let idx = quads.iter().flat_map(|q| [q[0], q[2], q[1], q[0], q[3], q[2]]).collect();
    (p, idx)
}

#[test]
fn an_engine_pushes_meshes_in_its_own_units_and_up_axis() {
    let rt = new_runtime();
    let name = CString::new("unreal level").unwrap();
    let desc = GaitSceneDesc { struct_size: std::mem::size_of::<GaitSceneDesc>() as u32, up_axis: GaitUpAxis::Z as u32, meters_per_unit: 0.01, name: name.as_ptr(), has_camera_domain: 0, camera_domain_min: [0.0; 3], camera_domain_max: [0.0; 3], scene_kind: 0 };
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, &desc, &mut b) }, GaitStatus::Ok, "{}", last_error());
    let (p, idx) = box_room_cm_z_up();
    let label = CString::new("wall").unwrap();
    // A bad mesh is refused, the builder stays usable.
    let bad_idx = [0u32, 1, 99];
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&p, &bad_idx, &label)) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("index 99"), "{}", last_error());
    let short = GaitMeshDesc { struct_size: 8, ..box_room_desc(&p, &idx, &label) };
    assert_eq!(unsafe { gait_scene_add_mesh(b, &short) }, GaitStatus::StructSize);
    let nan = [f32::NAN; 24];
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&nan, &idx, &label)) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&p, &idx, &label)) }, GaitStatus::Ok, "{}", last_error());
    let mut scene = null_mut();
    assert_eq!(unsafe { gait_scene_end(b, &mut scene) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&p, &idx, &label)) }, GaitStatus::InvalidHandle, "end consumes the builder");
    let mut info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    info.struct_size = std::mem::size_of::<GaitSceneInfo>() as u32;
    assert_eq!(unsafe { gait_scene_info(scene, &mut info) }, GaitStatus::Ok);
    // Z-up centimeters → Y-up meters: x ∈ [0, 4], y (was z) ∈ [0, 2.5], z (was −y) ∈ [−4, 0].
    let close = |a: [f32; 3], b: [f32; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < 1e-5);
    assert!(close(info.bounds_min, [0.0, 0.0, -4.0]) && close(info.bounds_max, [4.0, 2.5, 0.0]), "{:?} {:?}", info.bounds_min, info.bounds_max);
    assert_eq!((info.mesh_count, info.triangle_count), (1, 12));
    let fp = unsafe { CStr::from_ptr(info.fingerprint.as_ptr()) }.to_str().unwrap();
    assert_eq!(fp.len(), 64);
    // An empty scene cannot end.
    let mut b2 = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, &desc, &mut b2) }, GaitStatus::Ok);
    assert_eq!(unsafe { gait_scene_end(b2, &mut scene) }, GaitStatus::Scene);
    assert!(last_error().contains("no meshes"));
    let bad_axis = GaitSceneDesc { up_axis: 7, ..desc };
    assert_eq!(unsafe { gait_scene_begin(rt, &bad_axis, &mut b2) }, GaitStatus::InvalidArgument);
    // The wall is structure by its label, unless the host says otherwise.
    assert_eq!((info.structure_count, info.subject_count), (1, 0));
    let mut b3 = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, &desc, &mut b3) }, GaitStatus::Ok);
    assert_eq!(unsafe { gait_scene_add_mesh(b3, &box_room_desc(&p, &idx, &label)) }, GaitStatus::Ok);
    let wall = CString::new("wall").unwrap();
    assert_eq!(unsafe { gait_scene_set_role(b3, wall.as_ptr(), 7) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("GaitRole"), "{}", last_error());
    assert_eq!(unsafe { gait_scene_set_role(b3, std::ptr::null(), GaitRole::Subject as u32) }, GaitStatus::NullPointer);
    assert_eq!(unsafe { gait_scene_set_role(b3, wall.as_ptr(), GaitRole::Subject as u32) }, GaitStatus::Ok, "{}", last_error());
    let mut scene3 = null_mut();
    assert_eq!(unsafe { gait_scene_end(b3, &mut scene3) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(unsafe { gait_scene_info(scene3, &mut info) }, GaitStatus::Ok);
    assert_eq!((info.structure_count, info.subject_count), (0, 1));
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn render_view_fills_the_callers_buffer_like_the_renderer() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let mut info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    info.struct_size = std::mem::size_of::<GaitSceneInfo>() as u32;
    assert_eq!(unsafe { gait_scene_info(scene, &mut info) }, GaitStatus::Ok);
    let c = [0, 1, 2].map(|i| (info.domain_min[i] + info.domain_max[i]) / 2.0);
    let pose = GaitPose { x: c[0], y: c[1], z: c[2], yaw: 0.5, pitch: 0.0 };
    let (w, h) = (64u32, 48u32);
    let mut rgba = vec![0u8; (w * h * 4) as usize];
    assert_eq!(unsafe { gait_render_view(scene, &pose, w, h, 0.0, rgba.as_mut_ptr(), rgba.len()) }, GaitStatus::Ok, "{}", last_error());
    assert!(rgba.chunks_exact(4).all(|p| p[3] == 255));
    // The same pixels as the runtime's renderer gives.
    let direct = gait_importers::load_scene("builtin:room").unwrap();
    let renderer = gait_runtime::Renderer::new(&direct).unwrap();
    let settings = gait_runtime::RenderSettings { width: w, height: h, ..gait_runtime::RenderSettings::square(1, gait_runtime::Outputs::COLOR) };
    let views = renderer.render(&[pose.to_pose("pose").unwrap()], &settings).unwrap();
    let rgb: Vec<u8> = rgba.chunks_exact(4).flat_map(|p| [p[0], p[1], p[2]]).collect();
    assert_eq!(rgb, views.rgb_of(0).unwrap());
    // Errors: small buffer, NULL buffer, NaN pose, zero size.
    assert_eq!(unsafe { gait_render_view(scene, &pose, w, h, 0.0, rgba.as_mut_ptr(), 10) }, GaitStatus::BufferTooSmall);
    assert!(last_error().contains(&format!("needs {}", w * h * 4)), "{}", last_error());
    assert_eq!(unsafe { gait_render_view(scene, &pose, w, h, 0.0, null_mut(), 0) }, GaitStatus::NullPointer);
    let nan = GaitPose { x: f32::NAN, ..pose };
    assert_eq!(unsafe { gait_render_view(scene, &nan, w, h, 0.0, rgba.as_mut_ptr(), rgba.len()) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_render_view(scene, &pose, 0, h, 0.0, rgba.as_mut_ptr(), rgba.len()) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_render_view(scene, &pose, w, h, 4.0, rgba.as_mut_ptr(), rgba.len()) }, GaitStatus::InvalidArgument, "a 229° FOV is refused");
    assert!(last_error().contains("vertical_fov"), "{}", last_error());
    assert_eq!(gait_scene_free(scene), GaitStatus::Ok);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

fn quick_request(seed: u64) -> GaitTourRequest {
    GaitTourRequest {
        struct_size: std::mem::size_of::<GaitTourRequest>() as u32,
        has_start: 0,
        start: GaitPose::default(),
        seed,
        policy: null(),
        planner_mode: 0,
        popsize: 6,
        generations: 1,
        sigma: 0.0,
        time_budget_s: 0.0,
        start_candidates: 4,
        smooth: 0,
        frames_between: 0,
        duration_s: 0.0,
        remember: 0,
        // These tests are of the planner: no built-in policy even on builtin:room.
        no_policy: 1,
        rig: null(),
    }
}

fn keyframes(tour: *mut GaitTour) -> Vec<[u32; 6]> {
    let mut n = 0;
    assert_eq!(unsafe { gait_tour_keyframe_count(tour, &mut n) }, GaitStatus::Ok);
    (0..n)
        .map(|i| {
            let mut k = GaitKeyframe { struct_size: std::mem::size_of::<GaitKeyframe>() as u32, ..Default::default() };
            assert_eq!(unsafe { gait_tour_keyframe(tour, i, &mut k) }, GaitStatus::Ok);
            [k.pose.x, k.pose.y, k.pose.z, k.pose.yaw, k.pose.pitch, k.reward].map(f32::to_bits)
        })
        .collect()
}

fn plan(rt: *mut GaitRuntime, scene: *mut GaitScene, request: &GaitTourRequest) -> Result<*mut GaitTour, (GaitStatus, String)> {
    let mut tour = null_mut();
    match unsafe { gait_suggest_tour(rt, scene, request, &mut tour) } {
        GaitStatus::Ok => Ok(tour),
        s => Err((s, last_error())),
    }
}

#[test]
fn eight_threads_planning_on_one_runtime_get_the_sequential_answers() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let sequential: Vec<Vec<[u32; 6]>> = (0..8)
        .map(|seed| {
            let tour = plan(rt, scene, &quick_request(seed)).unwrap();
            let k = keyframes(tour);
            assert_eq!(k.len(), 16);
            assert_eq!(gait_tour_free(tour), GaitStatus::Ok);
            k
        })
        .collect();
    // Handles are plain values: send them to the threads as integers.
    let (rt_key, scene_key) = (rt as usize, scene as usize);
    let parallel: Vec<Vec<[u32; 6]>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..8u64)
            .map(|seed| {
                s.spawn(move || {
                    let tour = plan(rt_key as *mut GaitRuntime, scene_key as *mut GaitScene, &quick_request(seed)).unwrap();
                    let k = keyframes(tour);
                    assert_eq!(gait_tour_free(tour), GaitStatus::Ok);
                    k
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(parallel, sequential);
    assert_ne!(sequential[0], sequential[1], "different seeds plan different tours");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn tour_shot_and_exclusion_errors_are_reported() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let short = GaitTourRequest { struct_size: 8, ..quick_request(0) };
    assert_eq!(plan(rt, scene, &short).unwrap_err().0, GaitStatus::StructSize);
    let (status, msg) = plan(rt, scene, &GaitTourRequest { popsize: 1, ..quick_request(0) }).unwrap_err();
    assert_eq!(status, GaitStatus::InvalidArgument);
    assert!(msg.contains("popsize"), "{msg}");
    let inside_wall = GaitTourRequest { has_start: 1, start: GaitPose { x: 100.0, y: 1.0, z: 0.0, yaw: 0.0, pitch: 0.0 }, ..quick_request(0) };
    assert_eq!(plan(rt, scene, &inside_wall).unwrap_err().0, GaitStatus::Plan);
    let mut out = null_mut();
    assert_eq!(unsafe { gait_suggest_tour(rt, scene, null(), &mut out) }, GaitStatus::NullPointer);
    // A scene of another runtime.
    let other = new_runtime();
    let (status, msg) = plan(other, scene, &quick_request(0)).unwrap_err();
    assert_eq!(status, GaitStatus::InvalidHandle);
    assert!(msg.contains("another runtime"), "{msg}");
    assert_eq!(gait_runtime_destroy(other), GaitStatus::Ok);

    let tour = plan(rt, scene, &quick_request(3)).unwrap();
    let mut k = GaitKeyframe { struct_size: std::mem::size_of::<GaitKeyframe>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_tour_keyframe(tour, 16, &mut k) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("keyframe 16 is out of range"), "{}", last_error());
    let mut pose = GaitPose::default();
    assert_eq!(unsafe { gait_tour_sample(tour, f32::NAN, &mut pose) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_tour_sample(tour, 0.0, null_mut()) }, GaitStatus::NullPointer);
    assert_eq!(unsafe { gait_tour_sample(tour, 0.0, &mut pose) }, GaitStatus::Ok);
    assert_eq!(keyframes(tour)[0][..5], [pose.x, pose.y, pose.z, pose.yaw, pose.pitch].map(f32::to_bits), "t = 0 is the start");
    assert_eq!(gait_tour_free(tour), GaitStatus::Ok);
    assert_eq!(unsafe { gait_tour_sample(tour, 0.0, &mut pose) }, GaitStatus::InvalidHandle, "a freed tour");

    let shots_req = GaitShotsRequest { struct_size: std::mem::size_of::<GaitShotsRequest>() as u32, k: 0, seed: 1, min_separation: 0.0, samples: 16, remember: 0, rig: null() };
    let mut shots = null_mut();
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, &shots_req, &mut shots) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, &GaitShotsRequest { k: 2, ..shots_req }, &mut shots) }, GaitStatus::Ok, "{}", last_error());
    let mut n = 0;
    assert_eq!(unsafe { gait_shots_count(shots, &mut n) }, GaitStatus::Ok);
    assert!((1..=2).contains(&n));
    let mut shot = GaitShot { struct_size: std::mem::size_of::<GaitShot>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_shot(shots, 0, &mut shot) }, GaitStatus::Ok);
    assert!((0.0..=1.0).contains(&shot.score));
    assert_eq!(unsafe { gait_shot(shots, 99, &mut shot) }, GaitStatus::InvalidArgument);
    assert_eq!(gait_shots_free(shots), GaitStatus::Ok);
    assert_eq!(gait_shots_free(shots), GaitStatus::InvalidHandle);

    // Exclusions: four slots, ids, remove and clear.
    let mut ids = [0u64; 4];
    for (i, id) in ids.iter_mut().enumerate() {
        let p = GaitPose { x: 1.0 + i as f32 * 0.5, y: 1.5, z: 1.0, yaw: 0.0, pitch: 0.0 };
        assert_eq!(unsafe { gait_exclusion_add(scene, &p, 0.5, id) }, GaitStatus::Ok, "{}", last_error());
    }
    let p = GaitPose { x: 1.0, y: 1.5, z: 1.0, yaw: 0.0, pitch: 0.0 };
    assert_eq!(unsafe { gait_exclusion_add(scene, &p, 0.5, null_mut()) }, GaitStatus::InvalidArgument, "a fifth exclusion");
    assert!(last_error().contains("at most 4"), "{}", last_error());
    assert_eq!(unsafe { gait_exclusion_add(scene, &p, -1.0, null_mut()) }, GaitStatus::InvalidArgument);
    assert_eq!(gait_exclusion_remove(scene, ids[1]), GaitStatus::Ok);
    assert_eq!(gait_exclusion_remove(scene, ids[1]), GaitStatus::InvalidArgument, "already removed");
    let mut count = 0;
    assert_eq!(unsafe { gait_exclusion_count(scene, &mut count) }, GaitStatus::Ok);
    assert_eq!(count, 3);
    assert_eq!(gait_exclusion_clear(scene), GaitStatus::Ok);
    assert_eq!(unsafe { gait_exclusion_count(scene, &mut count) }, GaitStatus::Ok);
    assert_eq!(count, 0);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

const POLICY_DIR: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../runtime/tests/data/policy");

#[test]
fn a_policy_drives_tours_and_a_mismatch_is_refused_with_the_reason() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let load_policy = |path: &str, any: u32| {
        let c = CString::new(path).unwrap();
        let mut p = null_mut();
        match unsafe { gait_policy_load(rt, c.as_ptr(), any, &mut p) } {
            GaitStatus::Ok => Ok(p),
            s => Err((s, last_error())),
        }
    };
    let (status, msg) = load_policy("/nonexistent/policy", 0).unwrap_err();
    assert_eq!(status, GaitStatus::Policy);
    assert!(msg.contains("/nonexistent/policy"), "{msg}");
    let corrupt = std::env::temp_dir().join(format!("gait-corrupt-{}.onnx", std::process::id()));
    std::fs::write(&corrupt, b"not an onnx model").unwrap();
    std::fs::copy(format!("{POLICY_DIR}/policy.json"), corrupt.with_extension("json")).unwrap();
    assert_eq!(load_policy(corrupt.to_str().unwrap(), 0).unwrap_err().0, GaitStatus::Policy);

    // The test policy is trained for "any" scene: it drives a tour.
    let policy = load_policy(POLICY_DIR, 0).unwrap();
    let request = GaitTourRequest { policy, no_policy: 0, ..quick_request(5) };
    let tour = plan(rt, scene, &request).unwrap();
    let mut info = GaitTourInfo { struct_size: std::mem::size_of::<GaitTourInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_tour_info(tour, &mut info) }, GaitStatus::Ok);
    assert_eq!((info.keyframe_count, info.from_policy), (16, 1));
    assert_eq!(keyframes(tour), keyframes(plan(rt, scene, &request).unwrap()), "policy tours are deterministic");

    // The same network with a manifest for another scene is refused, unless overridden.
    let dir = std::env::temp_dir().join(format!("gait-policy-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::copy(format!("{POLICY_DIR}/policy.onnx"), dir.join("policy.onnx")).unwrap();
    let manifest = std::fs::read_to_string(format!("{POLICY_DIR}/policy.json")).unwrap();
    let mut json: serde_json::Value = serde_json::from_str(&manifest).unwrap();
    json["scene_fingerprint"] = serde_json::Value::String("ab".repeat(32));
    std::fs::write(dir.join("policy.json"), json.to_string()).unwrap();
    let strict = load_policy(dir.to_str().unwrap(), 0).unwrap();
    let (status, msg) = plan(rt, scene, &GaitTourRequest { policy: strict, no_policy: 0, ..quick_request(5) }).unwrap_err();
    assert_eq!(status, GaitStatus::Policy);
    assert!(msg.contains("fingerprint"), "{msg}");
    let lenient = load_policy(dir.to_str().unwrap(), 1).unwrap();
    assert!(plan(rt, scene, &GaitTourRequest { policy: lenient, no_policy: 0, ..quick_request(5) }).is_ok(), "{}", last_error());
    assert_eq!(gait_policy_free(strict), GaitStatus::Ok);
    let (status, _) = plan(rt, scene, &GaitTourRequest { policy: strict, no_policy: 0, ..quick_request(5) }).unwrap_err();
    assert_eq!(status, GaitStatus::InvalidHandle, "a freed policy");
    std::fs::remove_dir_all(&dir).ok();
    std::fs::remove_file(&corrupt).ok();
    std::fs::remove_file(corrupt.with_extension("json")).ok();
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

fn tour_info(tour: *mut GaitTour) -> GaitTourInfo {
    let mut info = GaitTourInfo { struct_size: std::mem::size_of::<GaitTourInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_tour_info(tour, &mut info) }, GaitStatus::Ok, "{}", last_error());
    info
}

#[test]
fn the_built_in_policy_tours_the_built_in_room_unless_the_host_opts_out() {
    let rt = new_runtime();
    let room = load(rt, "builtin:room").unwrap();
    let auto = GaitTourRequest { no_policy: 0, ..quick_request(2) };
    assert_eq!(tour_info(plan(rt, room, &auto).unwrap()).from_policy, 1, "NULL policy on builtin:room: the built-in policy");
    assert_eq!(tour_info(plan(rt, room, &quick_request(2)).unwrap()).from_policy, 0, "no_policy: CMA-ES");
    let office = load(rt, "builtin:office").unwrap();
    // Any other interior: the search, which returns more there than the interior policy.
    assert_eq!(tour_info(plan(rt, office, &auto).unwrap()).from_policy, 0, "NULL policy on builtin:office: CMA-ES");
    assert_eq!(tour_info(plan(rt, office, &quick_request(2)).unwrap()).from_policy, 0, "no_policy on builtin:office: CMA-ES");
    let c = CString::new(POLICY_DIR).unwrap();
    let mut policy = null_mut();
    assert_eq!(unsafe { gait_policy_load(rt, c.as_ptr(), 0, &mut policy) }, GaitStatus::Ok, "{}", last_error());
    let (status, msg) = plan(rt, room, &GaitTourRequest { policy, ..quick_request(2) }).unwrap_err();
    assert_eq!(status, GaitStatus::InvalidArgument);
    assert!(msg.contains("no_policy"), "{msg}");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn a_tour_through_the_c_abi_is_the_host_layers_tour_bit_for_bit() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:office?seed=1").unwrap();
    let request = GaitTourRequest { popsize: 8, generations: 2, planner_mode: GaitPlannerMode::Sequence as u32, ..quick_request(11) };
    let through_c = keyframes(plan(rt, scene, &request).unwrap());
    let host = gait_host::HostScene::load("builtin:office?seed=1", &gait_host::SceneOptions::default()).unwrap();
    let spec = gait_host::TourSpec { seed: 11, popsize: 8, generations: 2, start_candidates: 4, planner: gait_runtime::plan::PlannerMode::Sequence, policy: gait_host::PolicyChoice::Planner, ..host.default_tour_spec() };
    let direct: Vec<[u32; 6]> = host.tour(&spec).unwrap().tour.keyframes.iter().map(|k| { let [x, y, z, yaw, pitch] = k.pose.to_array(); [x, y, z, yaw, pitch, k.reward.unwrap_or(0.0)].map(f32::to_bits) }).collect();
    assert_eq!(through_c, direct);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// A closed box, faces inward, spanning 0..`size` meters (x, up, z), pushed Y-up in meters
/// or Z-up in centimeters.
fn push_box(rt: *mut GaitRuntime, size: [f32; 3], z_up_cm: bool, domain: Option<([f32; 3], [f32; 3])>) -> *mut GaitScene {
    let name = CString::new("box").unwrap();
    let (up_axis, meters_per_unit) = if z_up_cm { (GaitUpAxis::Z as u32, 0.01) } else { (GaitUpAxis::Y as u32, 1.0) };
    // World (x, y up, z) → the caller's frame: Z-up swaps (x, y, z) → (x, −z, y).
    let to_caller = |p: [f32; 3]| if z_up_cm { [p[0] * 100.0, -p[2] * 100.0, p[1] * 100.0] } else { p };
    let (has_camera_domain, (camera_domain_min, camera_domain_max)) = match domain {
        Some((a, b)) => (1, (to_caller(a), to_caller(b))),
        None => (0, ([0.0; 3], [0.0; 3])),
    };
    let desc = GaitSceneDesc { struct_size: std::mem::size_of::<GaitSceneDesc>() as u32, up_axis, meters_per_unit, name: name.as_ptr(), has_camera_domain, camera_domain_min, camera_domain_max, scene_kind: 0 };
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, &desc, &mut b) }, GaitStatus::Ok, "{}", last_error());
    let mut p = Vec::new();
    for i in 0..8 {
        p.extend(to_caller([if i & 1 == 0 { 0.0 } else { size[0] }, if i & 2 == 0 { 0.0 } else { size[1] }, if i & 4 == 0 { 0.0 } else { size[2] }]));
    }
    let quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]];
    let idx: Vec<u32> = quads.iter().flat_map(|q| [q[0], q[1], q[2], q[0], q[2], q[3]]).collect();
    let label = CString::new("wall").unwrap();
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&p, &idx, &label)) }, GaitStatus::Ok, "{}", last_error());
    let mut scene = null_mut();
    assert_eq!(unsafe { gait_scene_end(b, &mut scene) }, GaitStatus::Ok, "{}", last_error());
    scene
}

fn scene_info(scene: *mut GaitScene) -> GaitSceneInfo {
    let mut info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    info.struct_size = std::mem::size_of::<GaitSceneInfo>() as u32;
    assert_eq!(unsafe { gait_scene_info(scene, &mut info) }, GaitStatus::Ok, "{}", last_error());
    info
}

#[test]
fn the_same_room_has_one_fingerprint_in_y_up_meters_and_z_up_centimeters() {
    let rt = new_runtime();
    // Sides that are not round in either unit, so the conversion rounds.
    let size = [4.137, 2.513, 3.891];
    let (meters, centimeters) = (scene_info(push_box(rt, size, false, None)), scene_info(push_box(rt, size, true, None)));
    let fp = |i: &GaitSceneInfo| unsafe { CStr::from_ptr(i.fingerprint.as_ptr()) }.to_str().unwrap().to_string();
    assert_eq!(fp(&meters), fp(&centimeters));
    for k in 0..3 {
        assert!((meters.bounds_max[k] - centimeters.bounds_max[k]).abs() < 1e-5, "{:?} vs {:?}", meters.bounds_max, centimeters.bounds_max);
    }
    let other = scene_info(push_box(rt, [4.137, 2.513, 3.892], false, None));
    assert_ne!(fp(&meters), fp(&other), "a millimeter changes the fingerprint");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn the_host_sets_the_camera_box_in_its_own_units() {
    let rt = new_runtime();
    // The camera may only stand in the front half of the room, 1–2 m high.
    let (lo, hi) = ([0.5, 1.0, 0.3], [3.5, 2.0, 1.8]);
    let scene = push_box(rt, [4.0, 2.5, 4.0], true, Some((lo, hi)));
    let info = scene_info(scene);
    for k in 0..3 {
        assert!((info.domain_min[k] - lo[k]).abs() < 1e-5 && (info.domain_max[k] - hi[k]).abs() < 1e-5, "{:?} {:?}", info.domain_min, info.domain_max);
    }
    let tour = plan(rt, scene, &quick_request(4)).unwrap();
    for k in keyframes(tour) {
        let p = [k[0], k[1], k[2]].map(f32::from_bits);
        assert!((0..3).all(|i| p[i] >= lo[i] - 1e-4 && p[i] <= hi[i] + 1e-4), "keyframe {p:?} outside the box");
    }
    let name = CString::new("bad").unwrap();
    let inverted = GaitSceneDesc { struct_size: std::mem::size_of::<GaitSceneDesc>() as u32, up_axis: 0, meters_per_unit: 1.0, name: name.as_ptr(), has_camera_domain: 1, camera_domain_min: [f32::NAN, 0.0, 0.0], camera_domain_max: [1.0; 3], scene_kind: 0 };
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, &inverted, &mut b) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("camera_domain"), "{}", last_error());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

fn kind_of(scene: *mut GaitScene) -> u32 {
    let mut info = GaitSceneInfo { struct_size: std::mem::size_of::<GaitSceneInfo>() as u32, ..unsafe { std::mem::zeroed() } };
    assert_eq!(unsafe { gait_scene_info(scene, &mut info) }, GaitStatus::Ok, "{}", last_error());
    info.scene_kind
}

#[test]
fn scene_kinds_are_reported_and_set_per_runtime_and_per_built_scene() {
    const CUBE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/usd-wg/test_assets/schemaTests/usdGeom/primitives/cube.usda");
    let rt = new_runtime();
    let (room, cube) = (load(rt, "builtin:room").unwrap(), load(rt, CUBE).unwrap());
    assert_eq!((kind_of(room), kind_of(cube)), (GaitSceneKind::Interior as u32, GaitSceneKind::Object as u32));
    // The cube's shots are framed from its shell.
    let request = GaitShotsRequest { struct_size: std::mem::size_of::<GaitShotsRequest>() as u32, k: 2, ..unsafe { std::mem::zeroed() } };
    let mut shots = null_mut();
    assert_eq!(unsafe { gait_suggest_shots(rt, cube, &request, &mut shots) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(gait_shots_free(shots), GaitStatus::Ok);

    // A runtime that loads every scene as an interior: the cube then has no camera position.
    let forced = GaitRuntimeConfig { scene_kind: GaitSceneKind::Interior as u32, ..config() };
    let mut rt2 = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&forced, &mut rt2) }, GaitStatus::Ok, "{}", last_error());
    let cube2 = load(rt2, CUBE).unwrap();
    assert_eq!(kind_of(cube2), GaitSceneKind::Interior as u32);
    let mut none = null_mut();
    assert_ne!(unsafe { gait_suggest_shots(rt2, cube2, &request, &mut none) }, GaitStatus::Ok);
    assert!(last_error().contains("no valid camera position"), "{}", last_error());
    let bad = GaitRuntimeConfig { scene_kind: 9, ..config() };
    let mut rt3 = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&bad, &mut rt3) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("config->scene_kind is 9"), "{}", last_error());

    // A host-built scene names its own kind.
    let name = CString::new("crate").unwrap();
    let desc = GaitSceneDesc { struct_size: std::mem::size_of::<GaitSceneDesc>() as u32, up_axis: 0, meters_per_unit: 1.0, name: name.as_ptr(), has_camera_domain: 0, camera_domain_min: [0.0; 3], camera_domain_max: [0.0; 3], scene_kind: GaitSceneKind::Object as u32 };
    let mut builder = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt2, &desc, &mut builder) }, GaitStatus::Ok, "{}", last_error());
    let positions: [f32; 24] = [0., 0., 0., 1., 0., 0., 0., 1., 0., 1., 1., 0., 0., 0., 1., 1., 0., 1., 0., 1., 1., 1., 1., 1.];
    let indices: [u32; 36] = [0, 2, 3, 0, 3, 1, 4, 5, 7, 4, 7, 6, 0, 1, 5, 0, 5, 4, 2, 6, 7, 2, 7, 3, 0, 4, 6, 0, 6, 2, 1, 3, 7, 1, 7, 5];
    let mesh = GaitMeshDesc { struct_size: std::mem::size_of::<GaitMeshDesc>() as u32, positions: positions.as_ptr(), vertex_count: 8, indices: indices.as_ptr(), index_count: 36, ..unsafe { std::mem::zeroed() } };
    assert_eq!(unsafe { gait_scene_add_mesh(builder, &mesh) }, GaitStatus::Ok, "{}", last_error());
    let mut built = null_mut();
    assert_eq!(unsafe { gait_scene_end(builder, &mut built) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(kind_of(built), GaitSceneKind::Object as u32);
    for rt in [rt, rt2] {
        assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    }
}

/// OBJ (with its MTL), STL and PLY files load through `gait_scene_load` like any scene:
/// the test data under tests/data/meshes, with its triangle counts and object kind.
#[test]
fn obj_stl_and_ply_scenes_load_through_the_c_abi() {
    let rt = new_runtime();
    let data = concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/data/meshes/");
    for (file, meshes, triangles) in [("table.obj", 5, 60), ("bracket.stl", 1, 24), ("pyramid.ply", 1, 6)] {
        let scene = load(rt, &format!("{data}{file}")).unwrap_or_else(|(s, m)| panic!("{file}: {s:?} {m}"));
        let info = scene_info(scene);
        assert_eq!((info.mesh_count, info.triangle_count), (meshes, triangles), "{file}");
        assert_eq!(info.scene_kind, GaitSceneKind::Object as u32, "{file}");
    }
    let (status, msg) = load(rt, &format!("{data}absent.stl")).unwrap_err();
    assert_eq!(status, GaitStatus::Scene, "{msg}");
    assert!(msg.contains("absent.stl"), "{msg}");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

//! Moving subjects through the C ABI (docs/architecture.md § Moving subjects): the
//! figure and path subjects a builder adds reach the host layer as the CLI's
//! `SubjectSpec`s, a `gait_follow` shot is the host layer's bit for bit and reads back
//! frame by frame, its export is `gait_host::write_follow`'s, and every field, enum,
//! pointer and count is checked and named. The C program doing the same is
//! tests/c_api/follow.c.

use std::ffi::{c_char, CStr, CString};
use std::mem::{offset_of, size_of};
use std::ptr::{null, null_mut};

use gait::*;
use gait_host::{FigureSpec, FollowSpec, HostScene, SceneOptions, SubjectSpec};
use gait_runtime::plan::ShotMode;

use super::{box_room_cm_z_up, box_room_desc, last_error, load, new_runtime};

pub(super) fn figure_desc() -> GaitFigureDesc {
    GaitFigureDesc { struct_size: size_of::<GaitFigureDesc>() as u32, gait: GaitFigureGait::Walk as u32, name: null(), path_points: null(), path_point_count: 0, speed_mps: 0.0, seed: 0, height_m: 0.0 }
}

fn follow_request(mode: GaitShotMode) -> GaitFollowRequest {
    GaitFollowRequest {
        struct_size: size_of::<GaitFollowRequest>() as u32,
        mode: mode as u32,
        mode_name: null(),
        subject: null(),
        distance_m: 0.0,
        height_m: 0.0,
        side: 0,
        start_s: 0.0,
        duration_s: 0.0,
        fps: 0.0,
        vertical_fov: 0.0,
        aspect: 0.0,
        anchor: 0,
        orbit_rate: 0.0,
    }
}

/// `spec` begun with `gait_scene_begin_load`, `figures` added, ended.
pub(super) fn load_with_figures(rt: *mut GaitRuntime, spec: &str, figures: &[GaitFigureDesc]) -> Result<*mut GaitScene, (GaitStatus, String)> {
    let c = CString::new(spec).unwrap();
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin_load(rt, c.as_ptr(), &mut b) }, GaitStatus::Ok, "{}", last_error());
    for f in figures {
        assert_eq!(unsafe { gait_scene_add_figure(b, f) }, GaitStatus::Ok, "{}", last_error());
    }
    let mut scene = null_mut();
    match unsafe { gait_scene_end(b, &mut scene) } {
        GaitStatus::Ok => Ok(scene),
        s => Err((s, last_error())),
    }
}

fn plan_follow(scene: *mut GaitScene, request: &GaitFollowRequest) -> Result<*mut GaitFollow, (GaitStatus, String)> {
    let mut out = null_mut();
    match unsafe { gait_follow(scene, request, &mut out) } {
        GaitStatus::Ok => Ok(out),
        s => {
            assert!(out.is_null(), "a failed call leaves *out NULL");
            Err((s, last_error()))
        }
    }
}

pub(super) fn info(follow: *mut GaitFollow) -> GaitFollowInfo {
    let mut info = GaitFollowInfo { struct_size: size_of::<GaitFollowInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_follow_info(follow, &mut info) }, GaitStatus::Ok, "{}", last_error());
    info
}

pub(super) fn metrics(follow: *mut GaitFollow) -> GaitFollowMetrics {
    let mut m = GaitFollowMetrics { struct_size: size_of::<GaitFollowMetrics>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_follow_metrics(follow, &mut m) }, GaitStatus::Ok, "{}", last_error());
    m
}

fn frame(follow: *mut GaitFollow, index: u32) -> GaitFollowFrame {
    let mut f = GaitFollowFrame { struct_size: size_of::<GaitFollowFrame>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_follow_frame(follow, index, &mut f) }, GaitStatus::Ok, "{}", last_error());
    f
}

/// The first versions of the ABI 7 structs: their sizes are what the library reads and
/// writes at least, and later fields will start past them.
#[test]
fn the_moving_subject_structs_have_their_first_layouts() {
    assert_eq!((size_of::<GaitFigureDesc>(), size_of::<GaitPathSubjectDesc>(), size_of::<GaitFollowRequest>()), (48, 48, 64));
    assert_eq!((offset_of!(GaitFigureDesc, seed), offset_of!(GaitFigureDesc, height_m)), (32, 40));
    assert_eq!((offset_of!(GaitFollowRequest, mode_name), offset_of!(GaitFollowRequest, orbit_rate)), (8, 60));
    assert_eq!((size_of::<GaitFollowInfo>(), size_of::<GaitFollowMetrics>(), size_of::<GaitFollowFrame>()), (64, 56, 68));
    assert_eq!((size_of::<GaitFollowExportOptions>(), size_of::<GaitFollowExportInfo>()), (16, 20));
    assert_eq!(offset_of!(GaitFollowMetrics, planning_s), 48);
    // The C enums are the host layer's modes, in order, under their names.
    let c = [GaitShotMode::Follow, GaitShotMode::Side, GaitShotMode::Lead, GaitShotMode::Orbit, GaitShotMode::Dronie, GaitShotMode::Rise, GaitShotMode::Reveal, GaitShotMode::LockOff];
    for (i, (c, m)) in c.iter().zip(ShotMode::ALL).enumerate() {
        assert_eq!(*c as usize, i);
        assert_eq!(format!("{c:?}").to_lowercase(), m.name().replace('-', ""));
    }
    assert!(gait_abi_version() >= 7);
}

#[test]
fn an_orbit_of_the_walking_figure_through_the_c_abi_is_the_host_layers_and_reads_back() {
    let rt = new_runtime();
    let scene = load_with_figures(rt, "builtin:apartment", &[figure_desc()]).unwrap();
    let request = GaitFollowRequest { mode_name: c"orbit".as_ptr(), ..follow_request(GaitShotMode::Follow) };
    let follow = plan_follow(scene, &request).unwrap();

    let options = SceneOptions { subjects: vec![SubjectSpec::Figure(FigureSpec::default())], ..SceneOptions::default() };
    let host = HostScene::load("builtin:apartment", &options).unwrap();
    let direct = host.follow(&FollowSpec { mode: ShotMode::Orbit, ..FollowSpec::default() }).unwrap();

    let i = info(follow);
    assert_eq!(i.struct_size as usize, size_of::<GaitFollowInfo>());
    assert_eq!(i.frame_count as usize, direct.frames.len());
    assert!(i.frame_count > 24, "{}", i.frame_count);
    assert_eq!((i.mode, i.side, i.anchor), (GaitShotMode::Orbit as u32, GaitShotSide::Left as u32, GaitFramingAnchor::Center as u32));
    let r = &direct.request;
    assert_eq!((i.fps, i.start_s, i.duration_s, i.vertical_fov, i.aspect, i.distance_m, i.height_m, i.orbit_rate), (r.fps, r.start_s, r.duration_s, r.vertical_fov, r.aspect, r.distance_m, r.height_m, r.orbit_rate));
    assert_eq!((i.revealed, i.subject_name_len), (0, 6));

    let m = metrics(follow);
    let d = &direct.metrics;
    assert_eq!((m.cut_frames as usize, m.occluded_frames as usize), (d.cut_frames, d.occluded_frames));
    assert_eq!(m.cut_frames, 0, "no frame of the orbit cuts the figure");
    assert_eq!((m.framing_error_mean, m.framing_error_p95, m.longest_occlusion_s, m.jerk_mean, m.jerk_p95), (d.framing_error_mean, d.framing_error_p95, d.longest_occlusion_s, d.jerk_mean, d.jerk_p95));
    assert_eq!((m.min_clearance_m, m.min_subject_distance_m, m.max_speed_mps, m.framing_score_mean), (d.min_clearance_m, d.min_subject_distance_m, d.max_speed_mps, d.framing_score_mean));
    assert!(m.planning_s > 0.0 && m.min_clearance_m > 0.0 && m.min_subject_distance_m >= 0.8 && m.max_speed_mps <= 3.0 + 1e-3, "{m:?}");
    assert!((0.0..=1.0).contains(&m.framing_score_mean) && m.framing_error_mean <= m.framing_error_p95 + 1e-6, "{m:?}");

    // Every frame, bit for bit, singly and in bulk.
    let n = i.frame_count as usize;
    let mut poses = vec![GaitPose::default(); n];
    let mut times = vec![f32::NAN; n];
    assert_eq!(unsafe { gait_follow_poses(follow, poses.as_mut_ptr(), n) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(unsafe { gait_follow_times(follow, times.as_mut_ptr(), n) }, GaitStatus::Ok, "{}", last_error());
    for k in 0..n {
        let f = frame(follow, k as u32);
        let expected: GaitPose = direct.frames[k].into();
        let framing = &direct.framing[k];
        assert_eq!((f.pose, poses[k], f.time_s.to_bits(), times[k].to_bits()), (expected, expected, direct.times_s[k].to_bits(), direct.times_s[k].to_bits()), "frame {k}");
        assert_eq!((f.error, f.visible, f.score, f.cut != 0, f.occluded != 0, f.target), (framing.error, framing.visible, framing.score, framing.cut, framing.occluded, framing.target), "frame {k}");
        assert_eq!(f.has_center != 0, framing.center.is_some());
        assert_eq!(f.center, framing.center.unwrap_or([0.0; 2]));
        assert_eq!(f.cut, 0, "frame {k} cuts the figure");
    }
    let mut name = [0 as c_char; 7];
    assert_eq!(unsafe { gait_follow_subject_name(follow, name.as_mut_ptr(), name.len()) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(unsafe { CStr::from_ptr(name.as_ptr()) }.to_str().unwrap(), "figure");

    // Readback errors: ranges, buffer sizes, NULLs; nothing written on failure.
    let mut f = GaitFollowFrame { struct_size: size_of::<GaitFollowFrame>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_follow_frame(follow, n as u32, &mut f) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains(&format!("frame {n} is out of range (the shot has {n} frames)")), "{}", last_error());
    assert_eq!(unsafe { gait_follow_frame(follow, 0, null_mut()) }, GaitStatus::NullPointer);
    let mut short = vec![GaitPose::default(); n - 1];
    assert_eq!(unsafe { gait_follow_poses(follow, short.as_mut_ptr(), n - 1) }, GaitStatus::BufferTooSmall);
    assert!(last_error().contains(&format!("poses_len is {}, the shot has {n} frames", n - 1)), "{}", last_error());
    assert!(short.iter().all(|p| *p == GaitPose::default()), "nothing written");
    assert_eq!(unsafe { gait_follow_times(follow, null_mut(), n) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`times` is NULL"), "{}", last_error());
    let mut small = [0 as c_char; 6];
    assert_eq!(unsafe { gait_follow_subject_name(follow, small.as_mut_ptr(), small.len()) }, GaitStatus::BufferTooSmall);
    assert!(last_error().contains("needs 7"), "{}", last_error());
    assert_eq!(small, [0; 6]);

    // A newer caller's output structs: filled to this library's size, the tail untouched.
    #[repr(C)]
    struct Newer<T> {
        value: T,
        canary: [u8; 32],
    }
    let mut newer = Newer { value: GaitFollowMetrics { struct_size: (size_of::<GaitFollowMetrics>() + 32) as u32, ..Default::default() }, canary: [0xA5; 32] };
    assert_eq!(unsafe { gait_follow_metrics(follow, &mut newer.value) }, GaitStatus::Ok);
    assert_eq!((newer.value.struct_size as usize, newer.canary, newer.value.cut_frames), (size_of::<GaitFollowMetrics>(), [0xA5; 32], 0));
    let mut newer = Newer { value: GaitFollowFrame { struct_size: (size_of::<GaitFollowFrame>() + 32) as u32, ..Default::default() }, canary: [0x5A; 32] };
    assert_eq!(unsafe { gait_follow_frame(follow, 0, &mut newer.value) }, GaitStatus::Ok);
    assert_eq!((newer.value.struct_size as usize, newer.canary), (size_of::<GaitFollowFrame>(), [0x5A; 32]));
    let mut tiny = GaitFollowInfo { struct_size: 8, ..Default::default() };
    assert_eq!(unsafe { gait_follow_info(follow, &mut tiny) }, GaitStatus::StructSize);

    // The shot outlives its scene; the same request gives the same shot.
    let again = plan_follow(scene, &GaitFollowRequest { mode_name: null(), ..follow_request(GaitShotMode::Orbit) }).unwrap();
    assert_eq!(gait_scene_free(scene), GaitStatus::Ok);
    let mut again_poses = vec![GaitPose::default(); n];
    assert_eq!(unsafe { gait_follow_poses(again, again_poses.as_mut_ptr(), n) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(again_poses, poses, "mode by value and by name, planned twice: one shot");
    assert_eq!(gait_follow_free(again), GaitStatus::Ok);
    assert_eq!(gait_follow_free(again), GaitStatus::InvalidHandle, "freed once");
    assert_eq!(frame(follow, 0).pose, poses[0]);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    assert_eq!(live_handles_of(rt), 0, "the runtime's destroy freed the shot");
}

#[test]
fn follow_requests_name_the_bad_field_the_bad_mode_and_the_unknown_subject() {
    let rt = new_runtime();
    let jogger = CString::new("jogger").unwrap();
    let path = [0.7f32, 0.0, -0.7, 3.0, 0.0, -0.7];
    let figure = GaitFigureDesc { gait: GaitFigureGait::Jog as u32, name: jogger.as_ptr(), path_points: path.as_ptr(), path_point_count: 2, ..figure_desc() };
    let scene = load_with_figures(rt, "builtin:room", &[figure]).unwrap();
    let q = || follow_request(GaitShotMode::Follow);
    let cases: Vec<(GaitStatus, &str, GaitFollowRequest)> = vec![
        (GaitStatus::InvalidArgument, "request->mode is 8", GaitFollowRequest { mode: 8, ..q() }),
        (GaitStatus::InvalidArgument, "lock-off", GaitFollowRequest { mode: u32::MAX, ..q() }),
        (GaitStatus::InvalidArgument, "request->mode_name: unknown mode \"zoom\" (follow, side, lead, orbit, dronie, rise, reveal, lock-off)", GaitFollowRequest { mode_name: c"zoom".as_ptr(), ..q() }),
        (GaitStatus::InvalidArgument, "disagree", GaitFollowRequest { mode: GaitShotMode::Side as u32, mode_name: c"orbit".as_ptr(), ..q() }),
        (GaitStatus::InvalidArgument, "\"bob\" is not a subject of the scene (subjects: \"jogger\")", GaitFollowRequest { subject: c"bob".as_ptr(), ..q() }),
        (GaitStatus::InvalidArgument, "request->subject` is empty", GaitFollowRequest { subject: c"".as_ptr(), ..q() }),
        (GaitStatus::InvalidArgument, "request->side is 2", GaitFollowRequest { side: 2, ..q() }),
        (GaitStatus::InvalidArgument, "request->anchor is 7", GaitFollowRequest { anchor: 7, ..q() }),
        (GaitStatus::InvalidArgument, "distance_m", GaitFollowRequest { distance_m: f32::NAN, ..q() }),
        (GaitStatus::InvalidArgument, "distance_m", GaitFollowRequest { distance_m: -1.0, ..q() }),
        (GaitStatus::InvalidArgument, "height_m", GaitFollowRequest { height_m: f32::INFINITY, ..q() }),
        (GaitStatus::InvalidArgument, "start_s", GaitFollowRequest { start_s: -1.0, ..q() }),
        (GaitStatus::InvalidArgument, "fps", GaitFollowRequest { fps: 1000.0, ..q() }),
        (GaitStatus::InvalidArgument, "duration_s", GaitFollowRequest { duration_s: 1e9, ..q() }),
        (GaitStatus::InvalidArgument, "vertical_fov", GaitFollowRequest { vertical_fov: 4.0, ..q() }),
        (GaitStatus::InvalidArgument, "aspect", GaitFollowRequest { aspect: f32::NAN, ..q() }),
        (GaitStatus::InvalidArgument, "orbit_rate", GaitFollowRequest { orbit_rate: 100.0, ..q() }),
        (GaitStatus::StructSize, "GaitFollowRequest of 64 bytes or more", GaitFollowRequest { struct_size: 60, ..q() }),
    ];
    for (status, text, request) in cases {
        let (s, msg) = plan_follow(scene, &request).unwrap_err();
        assert_eq!(s, status, "{text}: {msg}");
        assert!(msg.contains(text) && msg.starts_with("gait_follow: "), "{text}: {msg}");
    }
    // The named subject and the only one are the same shot.
    let named = plan_follow(scene, &GaitFollowRequest { subject: jogger.as_ptr(), duration_s: 2.0, ..q() }).unwrap();
    let only = plan_follow(scene, &GaitFollowRequest { duration_s: 2.0, ..q() }).unwrap();
    assert_eq!((info(named).frame_count, frame(named, 10).pose), (info(only).frame_count, frame(only, 10).pose));
    assert_eq!((info(named).duration_s, info(named).fps), (2.0, 24.0));

    // A scene without moving subjects says how to add one.
    let bare = load(rt, "builtin:room").unwrap();
    let (s, msg) = plan_follow(bare, &q()).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("subject") && msg.contains("no moving subjects"), "{msg}");
    let mut out = null_mut();
    assert_eq!(unsafe { gait_follow(bare, null(), &mut out) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`request` is NULL"), "{}", last_error());
    assert_eq!(unsafe { gait_follow(bare, &q(), null_mut()) }, GaitStatus::NullPointer);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn figure_and_path_subject_descs_are_checked_and_named() {
    let rt = new_runtime();
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin_load(rt, c"builtin:room".as_ptr(), &mut b) }, GaitStatus::Ok, "{}", last_error());
    let add_figure = |d: &GaitFigureDesc| (unsafe { gait_scene_add_figure(b, d) }, last_error());
    let add_path = |d: &GaitPathSubjectDesc| (unsafe { gait_scene_add_path_subject(b, d) }, last_error());
    let f = figure_desc;
    for (status, text, d) in [
        (GaitStatus::InvalidArgument, "figure->gait is 4", GaitFigureDesc { gait: 4, ..f() }),
        (GaitStatus::InvalidArgument, "figure->path_point_count 100001 is out of range (allowed: 0..=100000)", GaitFigureDesc { path_point_count: GAIT_MAX_PATH_POINTS + 1, ..f() }),
        (GaitStatus::NullPointer, "`figure->path_points` is NULL but its length is 6", GaitFigureDesc { path_point_count: 2, ..f() }),
        (GaitStatus::InvalidArgument, "`figure->name` is empty", GaitFigureDesc { name: c"".as_ptr(), ..f() }),
        (GaitStatus::StructSize, "GaitFigureDesc of 48 bytes or more", GaitFigureDesc { struct_size: 40, ..f() }),
    ] {
        let (s, msg) = add_figure(&d);
        assert_eq!(s, status, "{text}: {msg}");
        assert!(msg.contains(text), "{text}: {msg}");
    }
    assert_eq!(unsafe { gait_scene_add_figure(b, null()) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`figure` is NULL"), "{}", last_error());
    let points = [0.0f32; 6];
    let p = || GaitPathSubjectDesc { struct_size: size_of::<GaitPathSubjectDesc>() as u32, point_count: 2, select: c"sofa".as_ptr(), name: null(), points: points.as_ptr(), times_s: null(), speed_mps: 0.0 };
    for (status, text, d) in [
        (GaitStatus::NullPointer, "`subject->select` is NULL", GaitPathSubjectDesc { select: null(), ..p() }),
        (GaitStatus::InvalidArgument, "`subject->select` is empty", GaitPathSubjectDesc { select: c"".as_ptr(), ..p() }),
        (GaitStatus::InvalidArgument, "subject->point_count is 0", GaitPathSubjectDesc { point_count: 0, ..p() }),
        (GaitStatus::InvalidArgument, "subject->point_count 4294967295 is out of range", GaitPathSubjectDesc { point_count: u32::MAX, ..p() }),
        (GaitStatus::NullPointer, "`subject->points` is NULL", GaitPathSubjectDesc { points: null(), ..p() }),
        (GaitStatus::InvalidArgument, "`subject->name` is empty", GaitPathSubjectDesc { name: c"".as_ptr(), ..p() }),
    ] {
        let (s, msg) = add_path(&d);
        assert_eq!(s, status, "{text}: {msg}");
        assert!(msg.contains(text), "{text}: {msg}");
    }
    // A file's builder takes no meshes; the refusals above left it usable.
    let (pos, idx) = box_room_cm_z_up();
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&pos, &idx, c"wall")) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("gait_scene_begin_load"), "{}", last_error());
    // Up to GAIT_MAX_SUBJECTS, then refused at once.
    let names: Vec<CString> = (0..=GAIT_MAX_SUBJECTS).map(|i| CString::new(format!("f{i}")).unwrap()).collect();
    let standing = [1.0f32, 0.0, -1.0];
    for (i, name) in names.iter().enumerate() {
        let d = GaitFigureDesc { gait: GaitFigureGait::Stretch as u32, name: name.as_ptr(), path_points: standing.as_ptr(), path_point_count: 1, ..f() };
        let expected = if i < GAIT_MAX_SUBJECTS as usize { GaitStatus::Ok } else { GaitStatus::InvalidArgument };
        assert_eq!(unsafe { gait_scene_add_figure(b, &d) }, expected, "figure {i}: {}", last_error());
    }
    assert!(last_error().contains("GAIT_MAX_SUBJECTS"), "{}", last_error());
    assert_eq!(gait_scene_builder_free(b), GaitStatus::Ok);

    // What only the scene can tell is refused by gait_scene_end, naming the subject.
    let bad_speed = GaitFigureDesc { speed_mps: -1.0, ..f() };
    let (s, msg) = load_with_figures(rt, "builtin:room", &[bad_speed]).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("speed -1 m/s"), "{msg}");
    let twins = [figure_desc(), figure_desc()];
    let (s, msg) = load_with_figures(rt, "builtin:room", &twins).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("two subjects are called \"figure\""), "{msg}");
    let (s, msg) = load_with_figures(rt, "no/such/scene.glb", &[figure_desc()]).unwrap_err();
    assert_eq!(s, GaitStatus::Scene, "{msg}");
    assert!(msg.contains("no/such/scene.glb"), "{msg}");
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin_load(rt, c"".as_ptr(), &mut b) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_scene_begin_load(rt, null(), &mut b) }, GaitStatus::NullPointer);
    assert!(b.is_null());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// An engine's own meshes (Z-up centimeters): a crate moved along a timed path is a path
/// subject, the figure walks a seeded path across the box room's floor, and each is
/// filmed; the host layer gets the same `SubjectSpec`s.
#[test]
fn a_pushed_scene_takes_a_path_subject_and_a_figure() {
    let rt = new_runtime();
    let desc = GaitSceneDesc { struct_size: size_of::<GaitSceneDesc>() as u32, up_axis: GaitUpAxis::Z as u32, meters_per_unit: 0.01, name: c"engine level".as_ptr(), has_camera_domain: 0, camera_domain_min: [0.0; 3], camera_domain_max: [0.0; 3], scene_kind: 0 };
    let mut b = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, &desc, &mut b) }, GaitStatus::Ok, "{}", last_error());
    let (pos, idx) = box_room_cm_z_up();
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&pos, &idx, c"wall")) }, GaitStatus::Ok, "{}", last_error());
    // A 40 cm crate on the floor near a corner, in the engine's units.
    let crate_pos: Vec<f32> = pos.chunks(3).flat_map(|p| [50.0 + p[0] / 10.0, 50.0 + p[1] / 10.0, p[2] / 6.25]).collect();
    assert_eq!(unsafe { gait_scene_add_mesh(b, &box_room_desc(&crate_pos, &idx, c"crate")) }, GaitStatus::Ok, "{}", last_error());
    // World meters (+Y up): from (1, 0, −1) to (3, 0, −3) in 3 s.
    let points = [1.0f32, 0.0, -1.0, 2.0, 0.0, -2.0, 3.0, 0.0, -3.0];
    let times = [0.0f32, 1.5, 3.0];
    let path = GaitPathSubjectDesc { struct_size: size_of::<GaitPathSubjectDesc>() as u32, point_count: 3, select: c"crate".as_ptr(), name: c"cart".as_ptr(), points: points.as_ptr(), times_s: times.as_ptr(), speed_mps: 0.0 };
    assert_eq!(unsafe { gait_scene_add_path_subject(b, &path) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(unsafe { gait_scene_add_figure(b, &GaitFigureDesc { seed: 5, height_m: 1.6, ..figure_desc() }) }, GaitStatus::Ok, "{}", last_error());
    let mut scene = null_mut();
    assert_eq!(unsafe { gait_scene_end(b, &mut scene) }, GaitStatus::Ok, "{}", last_error());
    let mut scene_info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    scene_info.struct_size = size_of::<GaitSceneInfo>() as u32;
    assert_eq!(unsafe { gait_scene_info(scene, &mut scene_info) }, GaitStatus::Ok);
    assert_eq!(scene_info.mesh_count, 1, "the crate left the static scene");

    // Two subjects: a request must name one.
    let (s, msg) = plan_follow(scene, &follow_request(GaitShotMode::Follow)).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument);
    assert!(msg.contains("several subjects") && msg.contains("\"cart\"") && msg.contains("\"figure\""), "{msg}");
    let cart = plan_follow(scene, &GaitFollowRequest { subject: c"cart".as_ptr(), distance_m: 1.5, ..follow_request(GaitShotMode::LockOff) }).unwrap();
    let i = info(cart);
    assert_eq!((i.mode, i.duration_s, i.distance_m), (GaitShotMode::LockOff as u32, 3.0, 1.5), "the cart's 3 s path");
    let mut name = [0 as c_char; 8];
    assert_eq!(unsafe { gait_follow_subject_name(cart, name.as_mut_ptr(), name.len()) }, GaitStatus::Ok);
    assert_eq!(unsafe { CStr::from_ptr(name.as_ptr()) }.to_str().unwrap(), "cart");

    // The figure's seeded walk across the floor, filmed from the side.
    let walker = plan_follow(scene, &GaitFollowRequest { subject: c"figure".as_ptr(), duration_s: 3.0, ..follow_request(GaitShotMode::Side) }).unwrap();
    let m = metrics(walker);
    assert_eq!((info(walker).frame_count, m.cut_frames), (73, 0), "{m:?}");
    assert!(m.min_clearance_m > 0.0, "{m:?}");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn a_follow_export_writes_the_hosts_files_and_refuses_a_foreign_folder() {
    let rt = new_runtime();
    let path = [0.7f32, 0.0, -0.7, 3.0, 0.0, -0.7];
    let scene = load_with_figures(rt, "builtin:room", &[GaitFigureDesc { path_points: path.as_ptr(), path_point_count: 2, ..figure_desc() }]).unwrap();
    let follow = plan_follow(scene, &GaitFollowRequest { duration_s: 2.0, fps: 12.0, ..follow_request(GaitShotMode::Side) }).unwrap();
    let dir = std::env::temp_dir().join(format!("gait-c-follow-export-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let c_dir = CString::new(dir.to_str().unwrap()).unwrap();
    let options = GaitFollowExportOptions { struct_size: size_of::<GaitFollowExportOptions>() as u32, frame_width: 0, no_frames: 1, force: 0 };
    let mut out = GaitFollowExportInfo { struct_size: size_of::<GaitFollowExportInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_follow_export(follow, c_dir.as_ptr(), &options, &mut out) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!((out.written_count, out.frame_count, out.has_mp4, out.no_ffmpeg), (4, 0, 0, 0), "{out:?}");
    for file in ["follow.json", "follow.usda", "follow.glb", "contact_sheet.png", "gait-export.json"] {
        assert!(dir.join(file).is_file(), "{file} missing");
    }
    assert!(!dir.join("frames").exists(), "no_frames");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(dir.join("follow.json")).unwrap()).unwrap();
    assert_eq!((doc["format"].as_str(), doc["mode"].as_str(), doc["subject"].as_str()), (Some("gait-follow"), Some("side"), Some("figure")));
    assert_eq!(doc["frames"].as_array().unwrap().len(), info(follow).frame_count as usize);
    // Again into our own export: fine, with frames (NULL options, NULL info).
    assert_eq!(unsafe { gait_follow_export(follow, c_dir.as_ptr(), null(), null_mut()) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(std::fs::read_dir(dir.join("frames")).unwrap().count(), info(follow).frame_count as usize);

    // A folder that holds someone else's files: GAIT_STATUS_EXPORT naming it, unless forced.
    let foreign = dir.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "mine").unwrap();
    let c_foreign = CString::new(foreign.to_str().unwrap()).unwrap();
    assert_eq!(unsafe { gait_follow_export(follow, c_foreign.as_ptr(), &options, null_mut()) }, GaitStatus::Export);
    assert!(last_error().contains(foreign.to_str().unwrap()), "{}", last_error());
    let forced = GaitFollowExportOptions { force: 1, ..options };
    assert_eq!(unsafe { gait_follow_export(follow, c_foreign.as_ptr(), &forced, null_mut()) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(std::fs::read_to_string(foreign.join("notes.txt")).unwrap(), "mine");

    // Options out of range or at odds, and NULLs, before anything is written.
    for (status, text, o) in [
        (GaitStatus::InvalidArgument, "options->frame_width 8193 is out of range", GaitFollowExportOptions { frame_width: GAIT_MAX_VIEW_SIDE + 1, no_frames: 0, ..options }),
        (GaitStatus::InvalidArgument, "options->no_frames asks for no frames", GaitFollowExportOptions { frame_width: 64, ..options }),
        (GaitStatus::StructSize, "struct_size is 4", GaitFollowExportOptions { struct_size: 4, ..options }),
    ] {
        assert_eq!(unsafe { gait_follow_export(follow, c_dir.as_ptr(), &o, null_mut()) }, status, "{text}");
        assert!(last_error().contains(text), "{text}: {}", last_error());
    }
    assert_eq!(unsafe { gait_follow_export(follow, null(), &options, null_mut()) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`dir` is NULL"), "{}", last_error());
    assert_eq!(unsafe { gait_follow_export(follow, c"".as_ptr(), &options, null_mut()) }, GaitStatus::InvalidArgument);
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn null_and_foreign_handles_are_refused_by_every_follow_call() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:office").unwrap();
    let (mut out, mut b) = (null_mut(), null_mut());
    let request = follow_request(GaitShotMode::Follow);
    let mut i = GaitFollowInfo { struct_size: size_of::<GaitFollowInfo>() as u32, ..Default::default() };
    let mut m = GaitFollowMetrics { struct_size: size_of::<GaitFollowMetrics>() as u32, ..Default::default() };
    let mut f = GaitFollowFrame { struct_size: size_of::<GaitFollowFrame>() as u32, ..Default::default() };
    let (mut poses, mut times, mut name) = ([GaitPose::default(); 4], [0.0f32; 4], [0 as c_char; 8]);
    let figure = figure_desc();
    let points = [0.0f32; 3];
    let path = GaitPathSubjectDesc { struct_size: size_of::<GaitPathSubjectDesc>() as u32, point_count: 1, select: c"x".as_ptr(), name: null(), points: points.as_ptr(), times_s: null(), speed_mps: 0.0 };
    for handle in [0usize, scene as usize] {
        let calls: Vec<(&str, GaitStatus)> = unsafe {
            vec![
                ("gait_follow_info", gait_follow_info(handle as *mut GaitFollow, &mut i)),
                ("gait_follow_metrics", gait_follow_metrics(handle as *mut GaitFollow, &mut m)),
                ("gait_follow_frame", gait_follow_frame(handle as *mut GaitFollow, 0, &mut f)),
                ("gait_follow_poses", gait_follow_poses(handle as *mut GaitFollow, poses.as_mut_ptr(), 4)),
                ("gait_follow_times", gait_follow_times(handle as *mut GaitFollow, times.as_mut_ptr(), 4)),
                ("gait_follow_subject_name", gait_follow_subject_name(handle as *mut GaitFollow, name.as_mut_ptr(), 8)),
                ("gait_follow_export", gait_follow_export(handle as *mut GaitFollow, c"never_written".as_ptr(), null(), null_mut())),
                ("gait_follow_free", gait_follow_free(handle as *mut GaitFollow)),
                ("gait_scene_add_figure", gait_scene_add_figure(handle as *mut GaitSceneBuilder, &figure)),
                ("gait_scene_add_path_subject", gait_scene_add_path_subject(handle as *mut GaitSceneBuilder, &path)),
            ]
        };
        let expected = if handle == 0 { GaitStatus::NullPointer } else { GaitStatus::InvalidHandle };
        for (call, status) in calls {
            assert_eq!(status, expected, "{call} with handle {handle:#x}: {}", last_error());
        }
    }
    assert_eq!(unsafe { gait_follow(null_mut(), &request, &mut out) }, GaitStatus::NullPointer);
    assert!(last_error().contains("scene handle is NULL"), "{}", last_error());
    assert_eq!(unsafe { gait_follow(rt.cast(), &request, &mut out) }, GaitStatus::InvalidHandle);
    assert!(last_error().contains("is a runtime, not a scene"), "{}", last_error());
    assert_eq!(unsafe { gait_scene_begin_load(null_mut(), c"builtin:room".as_ptr(), &mut b) }, GaitStatus::NullPointer);
    assert!(out.is_null() && b.is_null());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// A small deterministic generator for the robustness sweep (xorshift64*).
struct Bytes(u64);

impl Bytes {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_F491_4F6C_DD1D)
    }

    /// `n` bytes, biased toward the values that sit on the edges (0, 0xFF, small numbers).
    fn fill(&mut self, out: &mut [u8]) {
        for b in out.iter_mut() {
            let r = self.next();
            *b = match r % 4 {
                0 => 0,
                1 => 0xFF,
                2 => (r >> 8) as u8 % 8,
                _ => (r >> 16) as u8,
            };
        }
    }

    /// A float from the edge cases or random bits.
    fn float(&mut self) -> f32 {
        let r = self.next();
        [0.0, -0.0, 1.0, -1.0, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e30, 1e-30, 0.5, 240.0, 3.2, f32::from_bits((r >> 32) as u32)][(r % 13) as usize]
    }
}

/// The c_abi_structs fuzz target's checks, swept deterministically (the fuzzer itself runs
/// in CI): arbitrary bytes as a `GaitFollowRequest`, `GaitFigureDesc` and
/// `GaitPathSubjectDesc`, pointer fields kept NULL or valid as the header requires, any
/// `struct_size`; no call panics (`GAIT_STATUS_INTERNAL`) and every refusal names a
/// field or argument.
#[test]
fn arbitrary_follow_requests_and_subject_descs_are_refused_or_read_never_crash() {
    let mut rng = Bytes(0x6A17_F011_0000_0001);
    // Any count up to GAIT_MAX_PATH_POINTS is readable, as the header requires.
    let points = vec![0.5f32; 3 * GAIT_MAX_PATH_POINTS as usize];
    let mut outcomes = std::collections::BTreeMap::<String, usize>::new();
    for round in 0..20_000 {
        let kind = round % 3;
        // 8-aligned storage longer than every struct, so any struct_size up to it reads.
        let mut storage = [0u64; 12];
        let bytes = unsafe { std::slice::from_raw_parts_mut(storage.as_mut_ptr().cast::<u8>(), 96) };
        rng.fill(bytes);
        let full = [size_of::<GaitFollowRequest>(), size_of::<GaitFigureDesc>(), size_of::<GaitPathSubjectDesc>()][kind] as u32;
        // Half the rounds the current header's size, else any size up to the storage's.
        let size = if rng.next() % 2 == 0 { full } else { (rng.next() % 97) as u32 };
        let status = unsafe {
            match kind {
                0 => {
                    let r = &mut *storage.as_mut_ptr().cast::<GaitFollowRequest>();
                    r.struct_size = size;
                    r.mode_name = [null(), c"orbit".as_ptr(), c"lock-off".as_ptr(), c"Orbit".as_ptr(), c"".as_ptr()][(rng.next() % 5) as usize];
                    r.subject = [null(), c"figure".as_ptr(), c"nobody".as_ptr(), c"".as_ptr()][(rng.next() % 4) as usize];
                    // Mostly the enums' own values and defaults, so the host's checks run too.
                    for (v, n) in [(&mut r.mode, 9), (&mut r.side, 3), (&mut r.anchor, 3)] {
                        if rng.next() % 4 != 0 {
                            *v %= n;
                        }
                    }
                    for v in [&mut r.distance_m, &mut r.height_m, &mut r.start_s, &mut r.duration_s, &mut r.fps, &mut r.vertical_fov, &mut r.aspect, &mut r.orbit_rate] {
                        *v = if rng.next() % 8 != 0 { 0.0 } else { rng.float() };
                    }
                    gait::fuzzing::check_follow_request(r)
                }
                1 => {
                    let d = &mut *storage.as_mut_ptr().cast::<GaitFigureDesc>();
                    d.struct_size = size;
                    d.name = [null(), c"runner".as_ptr(), c"".as_ptr()][(rng.next() % 3) as usize];
                    if rng.next() % 2 == 0 {
                        d.gait %= 5;
                    }
                    d.path_points = if rng.next() % 3 == 0 { null() } else { points.as_ptr() };
                    if rng.next() % 2 == 0 {
                        d.path_point_count %= 65;
                    }
                    gait::fuzzing::check_figure_desc(d)
                }
                _ => {
                    let d = &mut *storage.as_mut_ptr().cast::<GaitPathSubjectDesc>();
                    d.struct_size = size;
                    d.select = [null(), c"sofa".as_ptr(), c"".as_ptr()][(rng.next() % 3) as usize];
                    d.name = [null(), c"cart".as_ptr(), c"".as_ptr()][(rng.next() % 3) as usize];
                    d.points = if rng.next() % 3 == 0 { null() } else { points.as_ptr() };
                    d.times_s = if rng.next() % 2 == 0 { null() } else { points.as_ptr() };
                    if rng.next() % 2 == 0 {
                        d.point_count %= 65;
                    }
                    gait::fuzzing::check_path_subject_desc(d)
                }
            }
        };
        let msg = last_error();
        assert_ne!(status, GaitStatus::Internal, "round {round}: {msg}");
        if status != GaitStatus::Ok {
            assert!(msg.contains("request") || msg.contains("figure") || msg.contains("subject") || msg.contains('_'), "round {round}: {status:?} without a name: {msg}");
        }
        *outcomes.entry(format!("{kind} {status:?}")).or_default() += 1;
    }
    // The sweep reached both outcomes for each struct, the read paths included.
    for kind in 0..3 {
        for status in ["Ok", "InvalidArgument", "StructSize"] {
            assert!(outcomes.get(&format!("{kind} {status}")).copied().unwrap_or(0) > 0, "no {status} for struct {kind}: {outcomes:?}");
        }
    }
}

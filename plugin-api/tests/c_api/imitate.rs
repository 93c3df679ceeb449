//! Learned-style shots through the C ABI (docs/architecture.md § Moving subjects in the C
//! ABI and Python): style models behind a handle, `gait_imitate` translated to the host
//! layer's `ImitateSpec` (its rules are the only rules), and the shot behind a follow
//! handle. Every refusal is a status and a message naming the field, the file or the
//! handle, never a panic. A real shot needs a trained model: the one shipped under
//! `policies/styles` (style_model.onnx + style_model.json, also the built-in model a
//! NULL model stands for), or the folder named by `GAIT_TEST_STYLE_MODEL`; the test that
//! needs it says so and is skipped while neither exists. The C program doing the same is
//! tests/c_api/follow.c.

use std::ffi::{c_char, CStr, CString};
use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use gait::*;
use gait_host::imitate::{load_style_model, ImitateSpec};
use gait_host::{FigureSpec, HostScene, SceneOptions, SubjectSpec};
use gait_runtime::imitate::{StepMotion, Style};

use super::follow::{figure_desc, info, load_with_figures, metrics};
use super::{last_error, load, new_runtime};

/// Every field 0 / NULL, `framing_assist` negative: the defaults.
fn imitate_request(style: GaitStyle) -> GaitImitateRequest {
    GaitImitateRequest { struct_size: size_of::<GaitImitateRequest>() as u32, style: style as u32, subject: null(), start_s: 0.0, duration_s: 0.0, fps: 0.0, vertical_fov: 0.0, aspect: 0.0, motion: 0, framing_assist: -1.0, reserved: 0, path_assist: 0.0 }
}

fn imitate(scene: *mut GaitScene, request: &GaitImitateRequest, model: *mut GaitStyleModel) -> Result<*mut GaitFollow, (GaitStatus, String)> {
    let mut out = null_mut();
    match unsafe { gait_imitate(scene, request, model, &mut out) } {
        GaitStatus::Ok => Ok(out),
        s => {
            assert!(out.is_null(), "a failed call leaves *out NULL");
            Err((s, last_error()))
        }
    }
}

fn load_model(dir: &Path) -> Result<*mut GaitStyleModel, (GaitStatus, String)> {
    let c = CString::new(dir.to_str().unwrap()).unwrap();
    let mut out = std::ptr::dangling_mut::<GaitStyleModel>();
    match unsafe { gait_style_model_load(c.as_ptr(), &mut out) } {
        GaitStatus::Ok => Ok(out),
        s => {
            assert!(out.is_null(), "a failed load leaves *out NULL");
            Err((s, last_error()))
        }
    }
}

fn model_info(model: *mut GaitStyleModel) -> GaitStyleModelInfo {
    let mut i = GaitStyleModelInfo { struct_size: size_of::<GaitStyleModelInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_style_model_info(model, &mut i) }, GaitStatus::Ok, "{}", last_error());
    i
}

fn imitation_info(follow: *mut GaitFollow) -> Result<GaitImitationInfo, (GaitStatus, String)> {
    let mut i = GaitImitationInfo { struct_size: size_of::<GaitImitationInfo>() as u32, ..Default::default() };
    match unsafe { gait_follow_imitation_info(follow, &mut i) } {
        GaitStatus::Ok => Ok(i),
        s => Err((s, last_error())),
    }
}

/// A fresh folder under the system's temporary folder.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("gait-c-imitate-{name}-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A manifest this runtime reads (`StyleModelManifest::parse`), for `styles`.
fn manifest(styles: &[&str]) -> String {
    serde_json::json!({
        "format": "gait-style-model",
        "format_version": 1,
        "past_steps": 8,
        "future_steps": 8,
        "step_hz": 8.0,
        "feature": { "width": 40, "height": 20, "channels": 18 },
        "styles": styles,
    })
    .to_string()
}

/// The ABI 8 structs' layouts, and `GaitImitateRequest` grown at its end in ABI 9 (past
/// ABI 8's 48 bytes, which the library still reads).
#[test]
fn the_imitation_structs_have_their_first_layouts() {
    assert_eq!((size_of::<GaitImitateRequest>(), size_of::<GaitStyleModelInfo>(), size_of::<GaitImitationInfo>()), (56, 24, 28));
    assert_eq!((offset_of!(GaitImitateRequest, subject), offset_of!(GaitImitateRequest, start_s), offset_of!(GaitImitateRequest, motion), offset_of!(GaitImitateRequest, framing_assist)), (8, 16, 36, 40));
    assert_eq!((offset_of!(GaitImitateRequest, reserved), offset_of!(GaitImitateRequest, path_assist)), (44, 48));
    assert_eq!((offset_of!(GaitStyleModelInfo, style_mask), offset_of!(GaitImitationInfo, framing_assist)), (16, 24));
    // The C styles are the host layer's, in order, under their names.
    let c = [GaitStyle::Follow, GaitStyle::Side, GaitStyle::Lead, GaitStyle::Orbit, GaitStyle::ZoomOut, GaitStyle::Rise];
    assert_eq!(c.len(), Style::ALL.len());
    for (i, (c, s)) in c.iter().zip(Style::ALL).enumerate() {
        assert_eq!(*c as usize, i);
        assert_eq!(format!("{c:?}").to_lowercase(), s.name().replace('-', ""));
    }
    assert_eq!((GaitStepMotion::Flow as u32, GaitStepMotion::Regressed as u32), (0, 1));
    assert_eq!((gait_abi_version(), GAIT_ABI_VERSION, GAIT_ABI_VERSION_MIN), (10, 10, 3));
}

/// `GaitImitateRequest` is the host layer's `ImitateSpec`: zero fields are `None` (the
/// host's defaults), a negative `framing_assist` too, everything else passes through for
/// the host layer to check; read as `gait_imitate` reads it (the fuzzing entry point).
#[test]
fn an_imitate_request_is_the_host_layers_spec() {
    let check = |r: &GaitImitateRequest| unsafe { gait::fuzzing::check_imitate_request(r) };
    assert_eq!(check(&imitate_request(GaitStyle::Orbit)), GaitStatus::Ok, "{}", last_error());
    assert_eq!(check(&GaitImitateRequest { framing_assist: -0.0, ..imitate_request(GaitStyle::Orbit) }), GaitStatus::Ok, "{}", last_error());
    let full = GaitImitateRequest { start_s: 0.5, duration_s: 3.0, fps: 30.0, vertical_fov: 1.0, aspect: 1.5, motion: GaitStepMotion::Regressed as u32, framing_assist: 0.0, ..imitate_request(GaitStyle::ZoomOut) };
    assert_eq!(check(&full), GaitStatus::Ok, "{}", last_error());
    // What the host layer makes of the same values.
    let host = HostScene::load("builtin:room", &SceneOptions { subjects: vec![SubjectSpec::Figure(FigureSpec::default())], ..SceneOptions::default() }).unwrap();
    let figure = host.subject(None).unwrap();
    let defaults = ImitateSpec::new(Style::Orbit).to_request(figure).unwrap();
    assert_eq!((defaults.fps, defaults.framing_assist, defaults.motion, defaults.start_s), (24.0, 0.3, StepMotion::Flow, 0.0));
    let given =
        ImitateSpec { start_s: 0.5, duration_s: Some(3.0), fps: Some(30.0), vertical_fov: Some(1.0), aspect: Some(1.5), motion: StepMotion::Regressed, framing_assist: Some(0.0), ..ImitateSpec::new(Style::ZoomOut) }.to_request(figure).unwrap();
    assert_eq!((given.start_s, given.duration_s, given.fps, given.vertical_fov, given.aspect, given.framing_assist), (0.5, 3.0, 30.0, 1.0, 1.5, 0.0));
    // path_assist (ABI 9): 0 the host's default, a share, negative none; an ABI 8 caller's
    // 48 bytes leave it at the default whatever its padding holds.
    let path = |p: f32| {
        let r = GaitImitateRequest { path_assist: p, ..imitate_request(GaitStyle::Orbit) };
        let spec = unsafe { gait::fuzzing::imitate_spec_of(&r) }.unwrap();
        let request = spec.to_request(figure).unwrap();
        (request.path_assist, request.hidden_path_assist)
    };
    assert_eq!(path(0.0), (defaults.path_assist, defaults.hidden_path_assist));
    assert_eq!(path(-1.0), (0.0, 0.0));
    assert_eq!(path(0.2).0, 0.2);
    let abi8 = GaitImitateRequest { struct_size: 48, reserved: 0xdead_beef, path_assist: 0.9, ..imitate_request(GaitStyle::Orbit) };
    let spec = unsafe { gait::fuzzing::imitate_spec_of(&abi8) }.unwrap();
    assert_eq!(spec.path_assist, None);
}

#[test]
fn imitate_requests_name_the_bad_style_the_bad_field_and_the_unknown_subject() {
    let rt = new_runtime();
    let scene = load_with_figures(rt, "builtin:room", &[figure_desc()]).unwrap();
    let q = || imitate_request(GaitStyle::Follow);
    let not_utf8 = [0xffu8, 0];
    let cases: Vec<(GaitStatus, &str, GaitImitateRequest)> = vec![
        (GaitStatus::InvalidArgument, "request->style is 6: expected a GaitStyle, GAIT_STYLE_FOLLOW (0) to GAIT_STYLE_RISE (5) (0 follow, 1 side, 2 lead, 3 orbit, 4 zoom-out, 5 rise)", GaitImitateRequest { style: 6, ..q() }),
        (GaitStatus::InvalidArgument, "request->style is 4294967295", GaitImitateRequest { style: u32::MAX, ..q() }),
        (GaitStatus::InvalidArgument, "request->motion is 2: expected GAIT_STEP_MOTION_FLOW (0) or GAIT_STEP_MOTION_REGRESSED (1)", GaitImitateRequest { motion: 2, ..q() }),
        (GaitStatus::InvalidArgument, "framing_assist: 1.5 must be in [0, 1]", GaitImitateRequest { framing_assist: 1.5, ..q() }),
        (GaitStatus::InvalidArgument, "framing_assist: NaN must be in [0, 1]", GaitImitateRequest { framing_assist: f32::NAN, ..q() }),
        (GaitStatus::InvalidArgument, "framing_assist: inf must be in [0, 1]", GaitImitateRequest { framing_assist: f32::INFINITY, ..q() }),
        (GaitStatus::InvalidArgument, "path_assist: 1.5 must be in [0, 1]", GaitImitateRequest { path_assist: 1.5, ..q() }),
        (GaitStatus::InvalidArgument, "path_assist: NaN must be in [0, 1]", GaitImitateRequest { path_assist: f32::NAN, ..q() }),
        (GaitStatus::InvalidArgument, "duration_s: 0.5 s is shorter than the network's 8 past steps", GaitImitateRequest { duration_s: 0.5, ..q() }),
        (GaitStatus::InvalidArgument, "duration_s", GaitImitateRequest { duration_s: -1.0, ..q() }),
        (GaitStatus::InvalidArgument, "duration_s", GaitImitateRequest { duration_s: 1e9, ..q() }),
        (GaitStatus::InvalidArgument, "fps", GaitImitateRequest { fps: -24.0, ..q() }),
        (GaitStatus::InvalidArgument, "fps", GaitImitateRequest { fps: 1000.0, ..q() }),
        (GaitStatus::InvalidArgument, "start_s", GaitImitateRequest { start_s: -1.0, ..q() }),
        (GaitStatus::InvalidArgument, "vertical_fov", GaitImitateRequest { vertical_fov: 4.0, ..q() }),
        (GaitStatus::InvalidArgument, "aspect", GaitImitateRequest { aspect: f32::NAN, ..q() }),
        (GaitStatus::InvalidArgument, "\"bob\" is not a subject of the scene (subjects: \"figure\")", GaitImitateRequest { subject: c"bob".as_ptr(), ..q() }),
        (GaitStatus::InvalidArgument, "`request->subject` is empty", GaitImitateRequest { subject: c"".as_ptr(), ..q() }),
        (GaitStatus::InvalidArgument, "`request->subject` is not valid UTF-8", GaitImitateRequest { subject: not_utf8.as_ptr().cast(), ..q() }),
        (GaitStatus::StructSize, "request->struct_size is 44; this library reads GaitImitateRequest of 48 bytes or more", GaitImitateRequest { struct_size: 44, ..q() }),
        (GaitStatus::StructSize, "struct_size is 0", GaitImitateRequest { struct_size: 0, ..q() }),
    ];
    // No model: the request is checked before the built-in model is looked for.
    for (status, text, request) in &cases {
        let (s, msg) = imitate(scene, request, null_mut()).unwrap_err();
        assert_eq!(s, *status, "{text}: {msg}");
        assert!(msg.contains(text) && msg.starts_with("gait_imitate: "), "{text}: {msg}");
    }

    // A good request and no model: the built-in model, or the host layer's reason there is
    // none, as a status and its message.
    match gait_host::imitate::style_model(None) {
        Err(e) => {
            let (s, msg) = imitate(scene, &q(), null_mut()).unwrap_err();
            assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
            assert_eq!(msg, format!("gait_imitate: {e}"));
            assert!(msg.contains("no built-in style model"), "{msg}");
        }
        Ok(_) => {
            let request = GaitImitateRequest { duration_s: 2.0, ..q() };
            let shot = imitate(scene, &request, null_mut()).unwrap_or_else(|(s, msg)| panic!("{s:?}: {msg}"));
            assert_eq!(info(shot).frame_count, 49);
            assert_eq!(imitation_info(shot).unwrap().style, GaitStyle::Follow as u32);
            // The built-in model is the one shipped in policies/styles.
            let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/styles");
            if shipped.is_dir() {
                let model = load_model(&shipped).unwrap();
                let again = imitate(scene, &request, model).unwrap();
                let (mut a, mut b) = (vec![GaitPose::default(); 49], vec![GaitPose::default(); 49]);
                assert_eq!(unsafe { gait_follow_poses(shot, a.as_mut_ptr(), 49) }, GaitStatus::Ok);
                assert_eq!(unsafe { gait_follow_poses(again, b.as_mut_ptr(), 49) }, GaitStatus::Ok);
                assert_eq!(a, b, "NULL and the policies/styles folder: one model");
                assert_eq!(gait_style_model_free(model), GaitStatus::Ok);
            }
            assert_eq!(gait_follow_free(shot), GaitStatus::Ok);
        }
    }

    // A scene without moving subjects says how to add one.
    let bare = load(rt, "builtin:room").unwrap();
    let (s, msg) = imitate(bare, &q(), null_mut()).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("no moving subjects"), "{msg}");

    // NULL and misaligned pointers, and handles of the wrong kind.
    let mut out = null_mut();
    assert_eq!(unsafe { gait_imitate(scene, null(), null_mut(), &mut out) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`request` is NULL"), "{}", last_error());
    assert_eq!(unsafe { gait_imitate(scene, &q(), null_mut(), null_mut()) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`out` is NULL"), "{}", last_error());
    assert_eq!(unsafe { gait_imitate(null_mut(), &q(), null_mut(), &mut out) }, GaitStatus::NullPointer);
    assert!(last_error().contains("scene handle is NULL"), "{}", last_error());
    assert_eq!(unsafe { gait_imitate(rt.cast(), &q(), null_mut(), &mut out) }, GaitStatus::InvalidHandle);
    assert!(last_error().contains("is a runtime, not a scene"), "{}", last_error());
    assert_eq!(unsafe { gait_imitate(scene, &q(), scene.cast(), &mut out) }, GaitStatus::InvalidHandle);
    assert!(last_error().contains("is a scene, not a style model"), "{}", last_error());
    assert_eq!(unsafe { gait_imitate(scene, &q(), 0x1234usize as *mut GaitStyleModel, &mut out) }, GaitStatus::InvalidHandle);
    assert!(last_error().contains("style model handle 0x1234 is not valid"), "{}", last_error());
    let mut storage = [0u64; 8];
    let misaligned = unsafe { storage.as_mut_ptr().cast::<u8>().add(4) }.cast::<GaitImitateRequest>();
    unsafe { misaligned.cast::<u32>().write(size_of::<GaitImitateRequest>() as u32) };
    assert_eq!(unsafe { gait_imitate(scene, misaligned, null_mut(), &mut out) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("not aligned to 8 bytes"), "{}", last_error());
    assert!(out.is_null());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    assert_eq!(live_handles_of(rt), 0);
}

#[test]
fn style_models_that_cannot_be_read_are_refused_naming_the_file() {
    // A folder that does not exist: the manifest it lacks, by path.
    let missing = std::env::temp_dir().join(format!("gait-c-imitate-missing-{}", std::process::id())).join("no_such_model");
    let (s, msg) = load_model(&missing).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.starts_with("gait_style_model_load: model: ") && msg.contains(missing.join("style_model.json").to_str().unwrap()), "{msg}");

    // A manifest that is no manifest, and one of another format version.
    let garbage = temp_dir("garbage-manifest");
    std::fs::write(garbage.join("style_model.json"), "{ not json").unwrap();
    std::fs::write(garbage.join("style_model.onnx"), b"\x00\x01garbage").unwrap();
    let (s, msg) = load_model(&garbage).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("style model manifest") && msg.contains("style_model.json"), "{msg}");
    std::fs::write(garbage.join("style_model.json"), manifest(&["follow"]).replace("\"format_version\":1", "\"format_version\":99")).unwrap();
    let (s, msg) = load_model(&garbage).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("format_version 99"), "{msg}");

    // A good manifest beside bytes that are no ONNX, beside no network at all, and beside
    // an empty file.
    let bad_onnx = temp_dir("garbage-onnx");
    std::fs::write(bad_onnx.join("style_model.json"), manifest(&["follow", "orbit"])).unwrap();
    let (s, msg) = load_model(&bad_onnx).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains(bad_onnx.join("style_model.onnx").to_str().unwrap()), "no network: {msg}");
    for bytes in [&b"\xff\xfe\x00garbage that is not a protobuf \x12\x34"[..], &b""[..], &[0x0au8, 0xff, 0xff, 0xff, 0xff, 0x0f][..]] {
        std::fs::write(bad_onnx.join("style_model.onnx"), bytes).unwrap();
        let (s, msg) = load_model(&bad_onnx).unwrap_err();
        assert_eq!(s, GaitStatus::InvalidArgument, "{bytes:?}: {msg}");
        assert!(msg.starts_with("gait_style_model_load: model: style model ") && msg.contains("style_model.onnx"), "{bytes:?}: {msg}");
    }

    // The arguments themselves.
    let mut out = std::ptr::dangling_mut::<GaitStyleModel>();
    assert_eq!(unsafe { gait_style_model_load(null(), &mut out) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`dir` is NULL") && out.is_null(), "{}", last_error());
    assert_eq!(unsafe { gait_style_model_load(c"".as_ptr(), &mut out) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("`dir` is empty"), "{}", last_error());
    assert_eq!(unsafe { gait_style_model_load([0xffu8, 0].as_ptr().cast(), &mut out) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("not valid UTF-8"), "{}", last_error());
    assert_eq!(unsafe { gait_style_model_load(c"anything".as_ptr(), null_mut()) }, GaitStatus::NullPointer);
    assert!(last_error().contains("`out` is NULL"), "{}", last_error());
    std::fs::remove_dir_all(&garbage).ok();
    std::fs::remove_dir_all(&bad_onnx).ok();
}

#[test]
fn null_and_foreign_handles_are_refused_by_every_style_model_call_and_a_follow_shot_is_no_imitation() {
    let rt = new_runtime();
    let scene = load_with_figures(rt, "builtin:room", &[figure_desc()]).unwrap();
    let mut m = GaitStyleModelInfo { struct_size: size_of::<GaitStyleModelInfo>() as u32, ..Default::default() };
    let mut i = GaitImitationInfo { struct_size: size_of::<GaitImitationInfo>() as u32, ..Default::default() };
    let mut name = [0 as c_char; 16];
    for handle in [0usize, scene as usize, 0x1234] {
        let calls: Vec<(&str, GaitStatus)> = unsafe {
            vec![
                ("gait_style_model_info", gait_style_model_info(handle as *mut GaitStyleModel, &mut m)),
                ("gait_style_model_style_name", gait_style_model_style_name(handle as *mut GaitStyleModel, 0, name.as_mut_ptr(), name.len())),
                ("gait_style_model_free", gait_style_model_free(handle as *mut GaitStyleModel)),
                ("gait_follow_imitation_info", gait_follow_imitation_info(handle as *mut GaitFollow, &mut i)),
            ]
        };
        let expected = if handle == 0 { GaitStatus::NullPointer } else { GaitStatus::InvalidHandle };
        for (call, status) in calls {
            assert_eq!(status, expected, "{call} with handle {handle:#x}: {}", last_error());
        }
    }
    assert_eq!(name, [0; 16], "nothing written");
    // A shot from gait_follow reads back as ever, and says it is no imitation.
    let request = GaitFollowRequest { struct_size: size_of::<GaitFollowRequest>() as u32, duration_s: 2.0, ..unsafe { std::mem::zeroed() } };
    let mut shot = null_mut();
    assert_eq!(unsafe { gait_follow(scene, &request, &mut shot) }, GaitStatus::Ok, "{}", last_error());
    let (s, msg) = imitation_info(shot).unwrap_err();
    assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
    assert_eq!(msg, "gait_follow_imitation_info: the shot is not an imitation (it was planned with gait_follow, not gait_imitate)");
    assert_eq!(unsafe { gait_follow_imitation_info(shot, null_mut()) }, GaitStatus::NullPointer);
    let mut tiny = GaitImitationInfo { struct_size: 8, ..Default::default() };
    assert_eq!(unsafe { gait_follow_imitation_info(shot, &mut tiny) }, GaitStatus::StructSize);
    assert!(last_error().contains("GaitImitationInfo of 28 bytes or more"), "{}", last_error());
    assert_eq!(info(shot).frame_count, 49);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// The c_abi_structs fuzz target's imitate case, swept deterministically: arbitrary bytes
/// as a `GaitImitateRequest` (its subject kept NULL or valid), any `struct_size`; no
/// call panics and every refusal names a field.
#[test]
fn arbitrary_imitate_requests_are_refused_or_read_never_crash() {
    let mut state = 0x6A17_1A17_0000_0001u64;
    let mut next = move || {
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        state.wrapping_mul(0x2545_F491_4F6C_DD1D)
    };
    let floats = [0.0, -0.0, 1.0, -1.0, 0.5, 2.0, 3.0, 24.0, 1e9, f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1e-30];
    let mut outcomes = std::collections::BTreeMap::<String, usize>::new();
    for round in 0..20_000 {
        let mut storage = [0u64; 8];
        for w in storage.iter_mut() {
            *w = next();
        }
        let r = unsafe { &mut *storage.as_mut_ptr().cast::<GaitImitateRequest>() };
        r.struct_size = if next() % 2 == 0 { size_of::<GaitImitateRequest>() as u32 } else { (next() % 65) as u32 };
        r.subject = [null(), c"figure".as_ptr(), c"nobody".as_ptr(), c"".as_ptr()][(next() % 4) as usize];
        for (v, n) in [(&mut r.style, 7), (&mut r.motion, 3)] {
            if next() % 4 != 0 {
                *v %= n;
            }
        }
        for v in [&mut r.start_s, &mut r.duration_s, &mut r.fps, &mut r.vertical_fov, &mut r.aspect, &mut r.framing_assist] {
            let pick = next();
            *v = match pick % 4 {
                0 | 1 => 0.0,
                2 => floats[(pick >> 8) as usize % floats.len()],
                _ => f32::from_bits((pick >> 32) as u32),
            };
        }
        let status = unsafe { gait::fuzzing::check_imitate_request(r) };
        let msg = last_error();
        assert_ne!(status, GaitStatus::Internal, "round {round}: {msg}");
        if status != GaitStatus::Ok {
            assert!(msg.contains("request") || msg.contains('_') || msg.contains("subject"), "round {round}: {status:?} without a name: {msg}");
        }
        *outcomes.entry(format!("{status:?}")).or_default() += 1;
    }
    for status in ["Ok", "InvalidArgument", "StructSize"] {
        assert!(outcomes.get(status).copied().unwrap_or(0) > 0, "no {status}: {outcomes:?}");
    }
}

/// The trained model: `GAIT_TEST_STYLE_MODEL`, else the one shipped in policies/styles.
fn trained_model() -> Option<PathBuf> {
    if let Some(dir) = std::env::var_os("GAIT_TEST_STYLE_MODEL") {
        return Some(PathBuf::from(dir));
    }
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("../policies/styles");
    shipped.is_dir().then_some(shipped)
}

/// A shot of the walking figure in builtin:apartment in each style the trained model
/// knows, through the C ABI: the host layer's shot bit for bit, every frame finite, the
/// network's steps reported, and the export written.
#[test]
fn a_learned_style_shot_of_the_walking_figure_is_the_host_layers_and_exports() {
    let Some(dir) = trained_model() else {
        eprintln!("skipped: no trained style model yet (policies/styles holds none; set GAIT_TEST_STYLE_MODEL to a model folder to run this test)");
        return;
    };
    let rt = new_runtime();
    let scene = load_with_figures(rt, "builtin:apartment", &[figure_desc()]).unwrap();
    let model = load_model(&dir).unwrap_or_else(|(s, msg)| panic!("{}: {s:?}: {msg}", dir.display()));
    let mi = model_info(model);
    let direct_model = load_style_model(&dir).unwrap();
    let manifest = direct_model.manifest();
    assert_eq!(mi.struct_size as usize, size_of::<GaitStyleModelInfo>());
    assert_eq!((mi.style_count as usize, mi.past_steps as usize, mi.future_steps as usize, mi.step_hz), (manifest.styles.len(), manifest.past_steps, manifest.future_steps, 8.0));
    assert!(mi.style_count >= 1 && mi.style_mask != 0 && mi.style_mask < 1 << Style::ALL.len(), "{mi:?}");
    let mut known = Vec::new();
    for (k, style) in manifest.styles.iter().enumerate() {
        let mut name = [0 as c_char; 16];
        assert_eq!(unsafe { gait_style_model_style_name(model, k as u32, name.as_mut_ptr(), name.len()) }, GaitStatus::Ok, "{}", last_error());
        assert_eq!(unsafe { CStr::from_ptr(name.as_ptr()) }.to_str().unwrap(), style.name());
        let id = Style::ALL.iter().position(|s| s == style).unwrap();
        assert_ne!(mi.style_mask & (1 << id), 0, "{style:?} in the mask");
        known.push((id as u32, *style));
    }
    let mut name = [0 as c_char; 2];
    assert_eq!(unsafe { gait_style_model_style_name(model, 0, name.as_mut_ptr(), name.len()) }, GaitStatus::BufferTooSmall);
    assert_eq!(unsafe { gait_style_model_style_name(model, mi.style_count, name.as_mut_ptr(), name.len()) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains(&format!("style {} is out of range (the model has {} styles)", mi.style_count, mi.style_count)), "{}", last_error());

    let host = HostScene::load("builtin:apartment", &SceneOptions { subjects: vec![SubjectSpec::Figure(FigureSpec::default())], ..SceneOptions::default() }).unwrap();
    let (duration_s, fps) = (3.0f32, 24.0f32);
    for &(id, style) in &known {
        let request = GaitImitateRequest { style: id, duration_s, ..imitate_request(GaitStyle::Follow) };
        let shot = imitate(scene, &request, model).unwrap_or_else(|(s, msg)| panic!("{}: {s:?}: {msg}", style.name()));
        let direct = host.imitate(&ImitateSpec { duration_s: Some(duration_s), ..ImitateSpec::new(style) }, &direct_model).unwrap();

        let i = info(shot);
        let n = (duration_s * fps) as usize + 1;
        assert_eq!((i.frame_count as usize, i.fps, i.duration_s, i.start_s), (n, fps, duration_s, 0.0), "{}", style.name());
        assert_eq!((i.frame_count as usize, i.subject_name_len), (direct.shot.frames.len(), 6));
        let mut poses = vec![GaitPose::default(); n];
        let mut times = vec![f32::NAN; n];
        assert_eq!(unsafe { gait_follow_poses(shot, poses.as_mut_ptr(), n) }, GaitStatus::Ok, "{}", last_error());
        assert_eq!(unsafe { gait_follow_times(shot, times.as_mut_ptr(), n) }, GaitStatus::Ok, "{}", last_error());
        for (k, p) in poses.iter().enumerate() {
            assert!([p.x, p.y, p.z, p.yaw, p.pitch].iter().all(|v| v.is_finite()) && p.pitch.abs() <= GAIT_MAX_PITCH, "{} frame {k}: {p:?}", style.name());
            let expected: GaitPose = direct.shot.frames[k].into();
            assert_eq!(*p, expected, "{} frame {k}: the host layer's shot", style.name());
            assert_eq!(times[k].to_bits(), direct.shot.times_s[k].to_bits());
        }
        assert!(times.windows(2).all(|w| w[1] > w[0]));
        let m = metrics(shot);
        assert_eq!((m.cut_frames as usize, m.occluded_frames as usize, m.jerk_mean), (direct.shot.metrics.cut_frames, direct.shot.metrics.occluded_frames, direct.shot.metrics.jerk_mean));
        assert!(m.min_clearance_m > 0.0 && (0.0..=1.0).contains(&m.framing_score_mean) && m.max_speed_mps.is_finite(), "{}: {m:?}", style.name());

        let im = imitation_info(shot).unwrap_or_else(|(s, msg)| panic!("{s:?}: {msg}"));
        let steps = (duration_s * 8.0) as u32 + 1;
        assert_eq!(im.struct_size as usize, size_of::<GaitImitationInfo>());
        assert_eq!((im.style, im.motion, im.step_count, im.framing_assist), (id, GaitStepMotion::Flow as u32, steps, 0.3));
        assert_eq!((im.warm_steps as usize, im.corrected_steps as usize, im.step_count as usize), (direct.warm_steps, direct.corrected_steps, direct.steps.len()));
        assert!(im.warm_steps >= 1 && im.warm_steps <= mi.past_steps && im.corrected_steps < im.step_count, "{im:?}");
        assert_eq!(gait_follow_free(shot), GaitStatus::Ok);
    }

    // The regressed motion and no framing assist, then the export; the shot outlives the
    // model and the scene.
    let (id, style) = known[0];
    let request = GaitImitateRequest { style: id, duration_s, motion: GaitStepMotion::Regressed as u32, framing_assist: 0.0, ..imitate_request(GaitStyle::Follow) };
    let shot = imitate(scene, &request, model).unwrap_or_else(|(s, msg)| panic!("{s:?}: {msg}"));
    let im = imitation_info(shot).unwrap();
    assert_eq!((im.style, im.motion, im.framing_assist), (id, GaitStepMotion::Regressed as u32, 0.0));
    assert_eq!(gait_style_model_free(model), GaitStatus::Ok);
    assert_eq!(gait_style_model_free(model), GaitStatus::InvalidHandle, "freed once");
    assert_eq!(gait_scene_free(scene), GaitStatus::Ok);
    let out = temp_dir("export");
    let c_out = CString::new(out.to_str().unwrap()).unwrap();
    let options = GaitFollowExportOptions { struct_size: size_of::<GaitFollowExportOptions>() as u32, frame_width: 0, no_frames: 1, force: 1 };
    let mut written = GaitFollowExportInfo { struct_size: size_of::<GaitFollowExportInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_follow_export(shot, c_out.as_ptr(), &options, &mut written) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!((written.written_count, written.frame_count), (4, 0), "{written:?}");
    let doc: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(out.join("follow.json")).unwrap()).unwrap();
    assert_eq!((doc["format"].as_str(), doc["mode"].as_str(), doc["subject"].as_str()), (Some("gait-follow"), Some(style.mode().name()), Some("figure")));
    assert_eq!(doc["frames"].as_array().unwrap().len(), (duration_s * fps) as usize + 1);
    for file in ["follow.usda", "follow.glb", "contact_sheet.png"] {
        assert!(out.join(file).is_file(), "{file} missing");
    }

    // A style the model does not know is refused by name.
    if let Some(unknown) = (0..Style::ALL.len() as u32).find(|&i| mi.style_mask & (1 << i) == 0) {
        let scene = load_with_figures(rt, "builtin:room", &[figure_desc()]).unwrap();
        let model = load_model(&dir).unwrap();
        let (s, msg) = imitate(scene, &GaitImitateRequest { style: unknown, ..imitate_request(GaitStyle::Follow) }, model).unwrap_err();
        assert_eq!(s, GaitStatus::InvalidArgument, "{msg}");
        assert!(msg.contains("style: ") && msg.contains(Style::ALL[unknown as usize].name()), "{msg}");
        assert_eq!(gait_style_model_free(model), GaitStatus::Ok);
    }
    std::fs::remove_dir_all(&out).ok();
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    assert_eq!(live_handles_of(rt), 0);
}

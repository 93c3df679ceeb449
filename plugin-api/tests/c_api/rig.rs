//! Camera rigs through the C ABI (docs/architecture.md § Rigs): a `GaitRigDesc` on a tour
//! or shot request reaches the host layer as the `RigSpec` the CLI would build, a rig
//! tour's joints read back are the host layer's, and every pointer, count and string of
//! the desc is checked and named. The C program doing the same is tests/c_api/rig_tour.c.

use std::ffi::{c_char, CStr, CString};
use std::mem::size_of;
use std::path::{Path, PathBuf};
use std::ptr::{null, null_mut};

use gait::*;

use super::{last_error, load, new_runtime, plan, quick_request, tour_info};

fn shared(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/rigs").join(name)
}

/// The UR3e and the D415 as C strings, with the arrays a `GaitRigDesc` points into.
struct Ur3e {
    urdf: CString,
    attach: Vec<CString>,
    attach_ptrs: Vec<*const c_char>,
}

impl Ur3e {
    fn new() -> Self {
        let c = |p: PathBuf| CString::new(p.to_str().unwrap()).unwrap();
        let attach = vec![c(shared("d415.urdf"))];
        let attach_ptrs = attach.iter().map(|s| s.as_ptr()).collect();
        Self { urdf: c(shared("ur3e_cylinders_collision.urdf")), attach, attach_ptrs }
    }

    /// On a 0.8 m pedestal in builtin:room, free of the furniture (host/tests/rig_tours.rs).
    fn desc(&self) -> GaitRigDesc {
        GaitRigDesc {
            struct_size: size_of::<GaitRigDesc>() as u32,
            urdf: self.urdf.as_ptr(),
            attach_count: self.attach.len() as u32,
            attach: self.attach_ptrs.as_ptr(),
            base_position: [2.6, 0.8, 2.5],
            base_yaw: 0.0,
            camera_link: null(),
            package_count: 0,
            package_names: null(),
            package_folders: null(),
        }
    }

    /// The same rig as the host layer's spec.
    fn spec() -> gait_host::RigSpec {
        gait_host::RigSpec { attach: vec![shared("d415.urdf")], base_position: [2.6, 0.8, 2.5], ..gait_host::RigSpec::new(shared("ur3e_cylinders_collision.urdf")) }
    }
}

fn rig_info(tour: *mut GaitTour) -> GaitTourRigInfo {
    let mut info = GaitTourRigInfo { struct_size: size_of::<GaitTourRigInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_tour_rig_info(tour, &mut info) }, GaitStatus::Ok, "{}", last_error());
    info
}

fn joint_name(tour: *mut GaitTour, index: u32) -> String {
    let mut buf = [0 as c_char; 64];
    assert_eq!(unsafe { gait_tour_rig_joint_name(tour, index, buf.as_mut_ptr(), buf.len()) }, GaitStatus::Ok, "{}", last_error());
    unsafe { CStr::from_ptr(buf.as_ptr()) }.to_str().unwrap().to_string()
}

#[test]
fn a_rig_tour_through_the_c_abi_is_the_host_layers_and_its_joints_read_back() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let ur3e = Ur3e::new();
    let desc = ur3e.desc();
    let request = GaitTourRequest { popsize: 8, generations: 2, start_candidates: 8, rig: &desc, ..quick_request(1) };
    let tour = plan(rt, scene, &request).unwrap();

    let host = gait_host::HostScene::load("builtin:room", &gait_host::SceneOptions::default()).unwrap();
    let spec = gait_host::TourSpec { seed: 1, popsize: 8, generations: 2, start_candidates: 8, policy: gait_host::PolicyChoice::Planner, rig: Some(Ur3e::spec()), ..host.default_tour_spec() };
    let direct = host.tour(&spec).unwrap().tour;
    let track = direct.rig.as_ref().expect("the host layer's tour has a rig");

    let info = tour_info(tour);
    let rig = rig_info(tour);
    assert_eq!(rig.struct_size as usize, size_of::<GaitTourRigInfo>());
    assert_eq!((rig.has_rig, rig.joint_count, rig.frame_count), (1, 6, info.frame_count));
    assert_eq!(rig.frame_count as usize, direct.frames.len());
    assert_eq!((rig.requested_duration_s, rig.duration_s, rig.retimed != 0), (track.requested_duration_s, track.duration_s, track.retimed()));
    assert_eq!((rig.blocked_frame_count as usize, rig.straight_segment_count as usize, rig.max_roll), (track.blocked_frames.len(), track.straight_segments.len(), track.max_roll_rad));
    assert_eq!(info.duration_s, rig.duration_s);
    for j in 0..rig.joint_count {
        let mut joint = GaitRigJointInfo { struct_size: size_of::<GaitRigJointInfo>() as u32, ..Default::default() };
        assert_eq!(unsafe { gait_tour_rig_joint_info(tour, j, &mut joint) }, GaitStatus::Ok, "{}", last_error());
        let name = joint_name(tour, j);
        assert_eq!(name, track.joints[j as usize]);
        assert_eq!(joint.name_len as usize, name.len());
        assert_eq!((joint.unit, joint.velocity_limit, joint.peak_velocity), (GaitJointUnit::Radian as u32, track.velocity_limits[j as usize], track.peak_velocity[j as usize]));
    }
    assert_eq!(joint_name(tour, 0), "ur_shoulder_pan_joint");
    let mut q = [f32::NAN; 6];
    for (f, expected) in track.frames.iter().enumerate() {
        assert_eq!(unsafe { gait_tour_rig_joints(tour, f as u32, q.as_mut_ptr(), q.len()) }, GaitStatus::Ok, "{}", last_error());
        assert_eq!(q.map(f32::to_bits).to_vec(), expected.iter().map(|v| v.to_bits()).collect::<Vec<_>>(), "frame {f}");
    }
    // Keyframe k is frame k × (frames − 1) / (keyframes − 1).
    let stride = (info.frame_count - 1) / (info.keyframe_count - 1);
    for (k, key) in direct.keyframes.iter().enumerate() {
        assert_eq!(unsafe { gait_tour_rig_joints(tour, k as u32 * stride, q.as_mut_ptr(), q.len()) }, GaitStatus::Ok);
        assert_eq!(q.to_vec(), key.joints, "keyframe {k}");
    }

    // Readback errors: range, buffer sizes, NULLs.
    let mut small = [0 as c_char; 21];
    assert_eq!(unsafe { gait_tour_rig_joint_name(tour, 0, small.as_mut_ptr(), small.len()) }, GaitStatus::BufferTooSmall);
    assert!(last_error().contains("name_len is 21 bytes") && last_error().contains("needs 22"), "{}", last_error());
    assert_eq!(small, [0; 21], "nothing written");
    assert_eq!(unsafe { gait_tour_rig_joint_name(tour, 6, small.as_mut_ptr(), small.len()) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("joint 6 is out of range (the rig has 6 joints)"), "{}", last_error());
    assert_eq!(unsafe { gait_tour_rig_joint_name(tour, 0, null_mut(), 64) }, GaitStatus::NullPointer);
    assert_eq!(unsafe { gait_tour_rig_joints(tour, rig.frame_count, q.as_mut_ptr(), q.len()) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains(&format!("frame {} is out of range", rig.frame_count)), "{}", last_error());
    assert_eq!(unsafe { gait_tour_rig_joints(tour, 0, q.as_mut_ptr(), 5) }, GaitStatus::BufferTooSmall);
    assert!(last_error().contains("values_len is 5, the rig has 6 joints"), "{}", last_error());
    assert_eq!(unsafe { gait_tour_rig_joints(tour, 0, null_mut(), 6) }, GaitStatus::NullPointer);
    let mut words = [0u32; 8];
    let misaligned = unsafe { words.as_mut_ptr().cast::<u8>().add(2) }.cast::<f32>();
    assert_eq!(unsafe { gait_tour_rig_joints(tour, 0, misaligned, 6) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("`values`") && last_error().contains("not aligned"), "{}", last_error());
    let mut joint = GaitRigJointInfo { struct_size: size_of::<GaitRigJointInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_tour_rig_joint_info(tour, 6, &mut joint) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_tour_rig_joint_info(tour, 0, null_mut()) }, GaitStatus::NullPointer);

    // A shot on the rig is one the host layer gives too.
    let shots_request = GaitShotsRequest { struct_size: size_of::<GaitShotsRequest>() as u32, k: 1, seed: 2, min_separation: 0.0, samples: 16, remember: 0, rig: &desc };
    let mut shots = null_mut();
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, &shots_request, &mut shots) }, GaitStatus::Ok, "{}", last_error());
    let mut shot = GaitShot { struct_size: size_of::<GaitShot>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_shot(shots, 0, &mut shot) }, GaitStatus::Ok, "{}", last_error());
    let direct_shots = host.shots(&gait_host::ShotSpec { k: 1, seed: 2, samples: 16, rig: Some(Ur3e::spec()), ..Default::default() }).unwrap();
    assert_eq!(shot.pose, GaitPose::from(direct_shots[0].pose));
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn a_tour_without_a_rig_answers_has_rig_zero_and_refuses_joint_readback() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:office").unwrap();
    let tour = plan(rt, scene, &quick_request(0)).unwrap();
    // A newer caller's info struct: filled to this library's size, the tail left alone.
    #[repr(C)]
    struct Newer {
        info: GaitTourRigInfo,
        canary: [u8; 16],
    }
    let mut newer = Newer { info: GaitTourRigInfo { struct_size: (size_of::<GaitTourRigInfo>() + 16) as u32, has_rig: 7, joint_count: 7, ..Default::default() }, canary: [0xA5; 16] };
    assert_eq!(unsafe { gait_tour_rig_info(tour, &mut newer.info) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!((newer.info.struct_size as usize, newer.info.has_rig, newer.info.joint_count, newer.info.frame_count), (size_of::<GaitTourRigInfo>(), 0, 0, 0));
    assert_eq!(newer.canary, [0xA5; 16]);
    let mut short = GaitTourRigInfo { struct_size: 8, ..Default::default() };
    assert_eq!(unsafe { gait_tour_rig_info(tour, &mut short) }, GaitStatus::StructSize);
    assert_eq!(unsafe { gait_tour_rig_info(tour, null_mut()) }, GaitStatus::NullPointer);
    let mut q = [0.0f32; 6];
    assert_eq!(unsafe { gait_tour_rig_joints(tour, 0, q.as_mut_ptr(), q.len()) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("the tour has no rig"), "{}", last_error());
    let mut buf = [0 as c_char; 8];
    assert_eq!(unsafe { gait_tour_rig_joint_name(tour, 0, buf.as_mut_ptr(), buf.len()) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("the tour has no rig"), "{}", last_error());
    let mut joint = GaitRigJointInfo { struct_size: size_of::<GaitRigJointInfo>() as u32, ..Default::default() };
    assert_eq!(unsafe { gait_tour_rig_joint_info(tour, 0, &mut joint) }, GaitStatus::InvalidArgument);
    assert_eq!(gait_tour_free(tour), GaitStatus::Ok);
    assert_eq!(unsafe { gait_tour_rig_info(tour, &mut short) }, GaitStatus::InvalidHandle, "a freed tour");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// What a tour request and a shot request on `desc` return (each refused before any
/// planning), as (status, message) pairs.
fn refusals(rt: *mut GaitRuntime, scene: *mut GaitScene, desc: *const GaitRigDesc) -> [(GaitStatus, String); 2] {
    let tour = match plan(rt, scene, &GaitTourRequest { rig: desc, ..quick_request(0) }) {
        Ok(t) => {
            gait_tour_free(t);
            (GaitStatus::Ok, String::new())
        }
        Err(e) => e,
    };
    let request = GaitShotsRequest { struct_size: size_of::<GaitShotsRequest>() as u32, k: 1, seed: 0, min_separation: 0.0, samples: 8, remember: 0, rig: desc };
    let mut shots = null_mut();
    let status = unsafe { gait_suggest_shots(rt, scene, &request, &mut shots) };
    assert!(shots.is_null() || status == GaitStatus::Ok);
    [tour, (status, last_error())]
}

#[test]
fn every_pointer_count_and_string_of_a_rig_desc_is_checked_and_named() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let ur3e = Ur3e::new();
    let good = ur3e.desc();
    let (empty, not_utf8) = (CString::new("").unwrap(), [0xffu8, 0xfe, 0]);
    let missing = CString::new(shared("no_such_rig.urdf").to_str().unwrap()).unwrap();
    let lens = CString::new("lens").unwrap();
    let null_item: [*const c_char; 1] = [null()];
    let name = CString::new("cam").unwrap();
    let folder = CString::new("/nowhere").unwrap();
    let twice: [*const c_char; 2] = [name.as_ptr(), name.as_ptr()];
    let folders: [*const c_char; 2] = [folder.as_ptr(), folder.as_ptr()];
    let cases: Vec<(GaitStatus, &str, GaitRigDesc)> = vec![
        (GaitStatus::NullPointer, "`request->rig->urdf` is NULL", GaitRigDesc { urdf: null(), ..good }),
        (GaitStatus::InvalidArgument, "`request->rig->urdf` is empty", GaitRigDesc { urdf: empty.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "`request->rig->urdf` is not valid UTF-8", GaitRigDesc { urdf: not_utf8.as_ptr().cast(), ..good }),
        (GaitStatus::InvalidArgument, "no_such_rig.urdf: cannot read", GaitRigDesc { urdf: missing.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "request->rig->attach_count 65 is out of range (allowed: 0..=64)", GaitRigDesc { attach_count: GAIT_MAX_RIG_ATTACHMENTS + 1, ..good }),
        (GaitStatus::InvalidArgument, "attach_count 4294967295 is out of range", GaitRigDesc { attach_count: u32::MAX, ..good }),
        (GaitStatus::NullPointer, "`request->rig->attach` is NULL but its length is 1", GaitRigDesc { attach: null(), ..good }),
        (GaitStatus::NullPointer, "`request->rig->attach[0]` is NULL", GaitRigDesc { attach: null_item.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "`request->rig->camera_link` is empty", GaitRigDesc { camera_link: empty.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "\"lens\" is not a link", GaitRigDesc { camera_link: lens.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "request->rig->package_count 65 is out of range", GaitRigDesc { package_count: GAIT_MAX_RIG_PACKAGES + 1, ..good }),
        (GaitStatus::NullPointer, "`request->rig->package_names` is NULL but its length is 1", GaitRigDesc { package_count: 1, package_folders: folders.as_ptr(), ..good }),
        (GaitStatus::NullPointer, "`request->rig->package_folders` is NULL but its length is 1", GaitRigDesc { package_count: 1, package_names: twice.as_ptr(), ..good }),
        (GaitStatus::NullPointer, "`request->rig->package_names[0]` is NULL", GaitRigDesc { package_count: 1, package_names: null_item.as_ptr(), package_folders: folders.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "request->rig->package_names[1] \"cam\" repeats package_names[0]", GaitRigDesc { package_count: 2, package_names: twice.as_ptr(), package_folders: folders.as_ptr(), ..good }),
        (GaitStatus::InvalidArgument, "rig_base", GaitRigDesc { base_position: [f32::NAN, 0.8, 2.5], ..good }),
        (GaitStatus::InvalidArgument, "rig_base", GaitRigDesc { base_yaw: f32::INFINITY, ..good }),
        (GaitStatus::InvalidArgument, "within 100000 m of the origin", GaitRigDesc { base_position: [GAIT_MAX_RIG_BASE_DISTANCE * 2.0, 0.0, 0.0], ..good }),
        (GaitStatus::StructSize, "request->rig->struct_size is 8", GaitRigDesc { struct_size: 8, ..good }),
    ];
    for (status, text, desc) in &cases {
        for (what, (got, msg)) in ["tour", "shots"].iter().zip(refusals(rt, scene, desc)) {
            assert_eq!(got, *status, "{what}, {text}: {msg}");
            assert!(msg.contains(text), "{what}: expected {text:?} in {msg:?}");
        }
    }
    // A misaligned desc is refused before anything is read through it.
    let mut words = [0u64; 16];
    let at = unsafe { words.as_mut_ptr().cast::<u8>().add(4) };
    unsafe { std::ptr::copy_nonoverlapping(std::ptr::from_ref(&good).cast::<u8>(), at, size_of::<GaitRigDesc>()) };
    for (what, (got, msg)) in ["tour", "shots"].iter().zip(refusals(rt, scene, at.cast())) {
        assert_eq!(got, GaitStatus::InvalidArgument, "{what}: {msg}");
        assert!(msg.contains("`request->rig`") && msg.contains("not aligned to 8 bytes"), "{what}: {msg}");
    }
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// The package map reaches the URDF reader as the CLI's `--package NAME=FOLDER` does:
/// without it a `package://cam/…` mesh is an unknown package, with it the mesh is looked
/// for in the folder given.
#[test]
fn the_package_map_resolves_package_uris() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let dir = std::env::temp_dir().join(format!("gait-c-rig-packages-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let urdf = dir.join("head.urdf");
    std::fs::write(&urdf, r#"<robot name="head"><link name="a"><collision><geometry><mesh filename="package://cam/m.glb"/></geometry></collision></link></robot>"#).unwrap();
    let urdf = CString::new(urdf.to_str().unwrap()).unwrap();
    let desc = GaitRigDesc { struct_size: size_of::<GaitRigDesc>() as u32, urdf: urdf.as_ptr(), ..unsafe { std::mem::zeroed() } };
    let [(status, msg), _] = refusals(rt, scene, &desc);
    assert_eq!(status, GaitStatus::InvalidArgument, "{msg}");
    assert!(msg.contains("package \"cam\" is not in the package map"), "{msg}");
    let (name, folder) = (CString::new("cam").unwrap(), CString::new(dir.join("meshes").to_str().unwrap()).unwrap());
    let (names, folders) = ([name.as_ptr()], [folder.as_ptr()]);
    let mapped = GaitRigDesc { package_count: 1, package_names: names.as_ptr(), package_folders: folders.as_ptr(), ..desc };
    let [(status, msg), _] = refusals(rt, scene, &mapped);
    assert_eq!(status, GaitStatus::InvalidArgument, "{msg}");
    let expected = dir.join("meshes").join("m.glb");
    assert!(msg.contains(expected.to_str().unwrap()), "the mesh is looked for in the mapped folder: {msg}");
    std::fs::remove_dir_all(&dir).ok();
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

//! The C ABI's hardening promises (docs/architecture.md § Hardening), each tested the way
//! a C caller could break it: structs of older and newer headers (behind a guard page or
//! followed by canaries), misaligned pointers, NULL handles, the ABI version, a value
//! out of range in every numeric field, frees while another thread plans, and the load
//! options of the runtime config.

use std::ffi::CString;
use std::mem::{offset_of, size_of};
use std::ptr::{null, null_mut};

use gait::*;

use super::{config, keyframes, last_error, load, new_runtime, plan, quick_request, scene_info, tour_info};

/// Two pages: the first read-write, the second inaccessible, so that touching one byte
/// past a struct placed at the end of the first page faults.
#[cfg(target_os = "linux")]
struct GuardPage {
    base: *mut u8,
    page: usize,
}

#[cfg(target_os = "linux")]
mod sys {
    use std::ffi::c_void;
    extern "C" {
        pub fn mmap(addr: *mut c_void, len: usize, prot: i32, flags: i32, fd: i32, offset: i64) -> *mut c_void;
        pub fn mprotect(addr: *mut c_void, len: usize, prot: i32) -> i32;
        pub fn munmap(addr: *mut c_void, len: usize) -> i32;
        pub fn sysconf(name: i32) -> i64;
    }
    pub const SC_PAGESIZE: i32 = 30;
    pub const PROT_NONE: i32 = 0;
    pub const PROT_READ_WRITE: i32 = 0x1 | 0x2;
    pub const MAP_PRIVATE_ANONYMOUS: i32 = 0x02 | 0x20;
}

#[cfg(target_os = "linux")]
impl GuardPage {
    fn new() -> Self {
        // SAFETY: plain syscalls on memory this test maps and owns.
        unsafe {
            let page = sys::sysconf(sys::SC_PAGESIZE) as usize;
            let base = sys::mmap(null_mut(), 2 * page, sys::PROT_READ_WRITE, sys::MAP_PRIVATE_ANONYMOUS, -1, 0);
            assert!(!base.is_null() && base as isize != -1, "mmap failed");
            assert_eq!(sys::mprotect(base.cast::<u8>().add(page).cast(), page, sys::PROT_NONE), 0, "mprotect failed");
            Self { base: base.cast(), page }
        }
    }

    /// The first `bytes` bytes of `value`, copied so that they end where the guard page
    /// begins (the rest of the first page zeroed); a pointer to them.
    fn place<T>(&self, value: &T, bytes: usize) -> *mut T {
        assert!(bytes <= size_of::<T>());
        // SAFETY: the first page is ours and writable; `bytes` fit in it.
        unsafe {
            std::ptr::write_bytes(self.base, 0, self.page);
            let at = self.base.add(self.page - bytes);
            std::ptr::copy_nonoverlapping(std::ptr::from_ref(value).cast::<u8>(), at, bytes);
            at.cast()
        }
    }
}

#[cfg(target_os = "linux")]
impl Drop for GuardPage {
    fn drop(&mut self) {
        // SAFETY: unmaps what `new` mapped.
        unsafe { sys::munmap(self.base.cast(), 2 * self.page) };
    }
}

/// The released layouts: a field added later starts at or after the sizeof of every
/// earlier version of an input struct, so an old caller's tail padding is never read as
/// a new field; the first versions' sizes are what the library accepts at least.
#[test]
fn later_fields_start_past_the_older_versions_and_old_sizes_are_the_minimum() {
    // ABI 3 GaitRuntimeConfig: 4 four-byte fields.
    assert_eq!(offset_of!(GaitRuntimeConfig, max_file_bytes), 16);
    // ABI 4's ended with `allow_outside_assets` (sizeof 56); ABI 5 added `scene_kind`.
    assert_eq!(offset_of!(GaitRuntimeConfig, scene_kind), 56);
    // ABI 5..9's ended with `scene_kind` (sizeof 64); ABI 10 added `asset_root` and
    // `max_texture_side` past it.
    assert_eq!(offset_of!(GaitRuntimeConfig, asset_root), 64);
    assert_eq!(size_of::<GaitRuntimeConfig>(), 80);
    // ABI 5 added `scene_kind` past the camera box and past the role counts.
    assert_eq!(offset_of!(GaitSceneDesc, scene_kind), 52);
    assert_eq!(offset_of!(GaitSceneInfo, scene_kind), 140);
    // ABI 1 GaitSceneDesc ended with `name` (sizeof 24); ABI 3 added the camera box.
    assert_eq!(offset_of!(GaitSceneDesc, has_camera_domain), 24);
    // ABI 2 GaitTourRequest ended with `remember` (sizeof 88); ABI 3 added `no_policy`.
    assert_eq!(offset_of!(GaitTourRequest, no_policy), 88);
    // ABI 5's GaitTourRequest ended with `no_policy` (sizeof 96) and GaitShotsRequest
    // with `remember` (sizeof 32); ABI 6 added `rig` to both.
    assert_eq!(offset_of!(GaitTourRequest, rig), 96);
    assert_eq!(offset_of!(GaitShotsRequest, rig), 32);
    assert_eq!((size_of::<GaitTourRequest>(), size_of::<GaitShotsRequest>()), (104, 40));
    // ABI 6's rig structs, their first versions.
    assert_eq!((size_of::<GaitRigDesc>(), size_of::<GaitTourRigInfo>(), size_of::<GaitRigJointInfo>()), (80, 40, 20));
    // ABI 1 GaitSceneInfo ended with `fingerprint` (byte 129, sizeof 136).
    assert_eq!(offset_of!(GaitSceneInfo, fingerprint) + 65, 129);
    let rt = new_runtime();
    let mut small = config();
    small.struct_size = 15;
    let mut out = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&small, &mut out) }, GaitStatus::StructSize);
    assert!(last_error().contains("16 bytes or more"), "{}", last_error());
    let scene = load(rt, "builtin:room").unwrap();
    let mut info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    info.struct_size = 128;
    assert_eq!(unsafe { gait_scene_info(scene, &mut info) }, GaitStatus::StructSize);
    let short = GaitTourRequest { struct_size: 87, ..quick_request(0) };
    assert_eq!(plan(rt, scene, &short).unwrap_err().0, GaitStatus::StructSize);
    let request = GaitShotsRequest { struct_size: 31, k: 1, seed: 0, min_separation: 0.0, samples: 8, remember: 0, rig: null() };
    let mut shots = null_mut();
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, &request, &mut shots) }, GaitStatus::StructSize);
    assert!(last_error().contains("32 bytes or more"), "{}", last_error());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// Structs of older headers, each ending at a guard page: the library reads and writes
/// their bytes and not one more, and the fields they lack take their defaults.
#[cfg(target_os = "linux")]
#[test]
fn an_older_callers_structs_are_read_and_written_to_their_size_and_no_further() {
    let page = GuardPage::new();
    // ABI 3 config (16 bytes): the load limits it lacks are the defaults.
    let v3 = GaitRuntimeConfig { struct_size: 16, abi_version: 3, aesthetic_size: 64, ..config() };
    let mut rt = null_mut();
    assert_eq!(unsafe { gait_runtime_create(page.place(&v3, 16), &mut rt) }, GaitStatus::Ok, "{}", last_error());
    let options = runtime_scene_options(rt).unwrap();
    assert_eq!(options.aesthetic_size, 64);
    assert_eq!(options.load, gait_importers::LoadOptions::default());

    // ABI 2 tour request (88 bytes, before `no_policy`): the value past it (1 here) is not
    // read, so `no_policy` is 0 and builtin:room gets its built-in policy.
    let scene = load(rt, "builtin:room").unwrap();
    let v2 = GaitTourRequest { struct_size: 88, no_policy: 1, ..quick_request(3) };
    let mut tour = null_mut();
    assert_eq!(unsafe { gait_suggest_tour(rt, scene, page.place(&v2, 88), &mut tour) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(tour_info(tour).from_policy, 1, "no_policy past the caller's struct took its default");

    // ABI 5 tour and shot requests (96 and 32 bytes, before `rig`): a free camera.
    let v5 = GaitTourRequest { struct_size: 96, ..quick_request(3) };
    assert_eq!(unsafe { gait_suggest_tour(rt, scene, page.place(&v5, 96), &mut tour) }, GaitStatus::Ok, "{}", last_error());
    let mut rig = GaitTourRigInfo { struct_size: size_of::<GaitTourRigInfo>() as u32, has_rig: 1, ..Default::default() };
    assert_eq!(unsafe { gait_tour_rig_info(tour, &mut rig) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(rig.has_rig, 0, "no rig past the caller's struct");
    let v5_shots = GaitShotsRequest { struct_size: 32, k: 1, seed: 0, min_separation: 0.0, samples: 8, remember: 0, rig: null() };
    let mut shots = null_mut();
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, page.place(&v5_shots, 32), &mut shots) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(gait_shots_free(shots), GaitStatus::Ok);

    // A struct_size that cuts through `rig` (found by the c_abi_structs fuzzer): the
    // pointer's first bytes are not read as a pointer; a free camera.
    let bogus = 0x0014_2876_94e4usize as *const GaitRigDesc;
    let cut_shots = GaitShotsRequest { struct_size: 37, rig: bogus, ..v5_shots };
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, &cut_shots, &mut shots) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(gait_shots_free(shots), GaitStatus::Ok);
    let cut_tour = GaitTourRequest { struct_size: 100, rig: bogus, ..quick_request(3) };
    assert_eq!(unsafe { gait_suggest_tour(rt, scene, &cut_tour, &mut tour) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(unsafe { gait_tour_rig_info(tour, &mut rig) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(rig.has_rig, 0);

    // ABI 1 scene desc (24 bytes, before the camera box).
    let name = CString::new("v1 host").unwrap();
    let v1 = GaitSceneDesc { struct_size: 24, up_axis: GaitUpAxis::Y as u32, meters_per_unit: 1.0, name: name.as_ptr(), has_camera_domain: 1, camera_domain_min: [f32::NAN; 3], camera_domain_max: [f32::NAN; 3], scene_kind: 0 };
    let mut builder = null_mut();
    assert_eq!(unsafe { gait_scene_begin(rt, page.place(&v1, 24), &mut builder) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(gait_scene_builder_free(builder), GaitStatus::Ok);

    // ABI 1 scene info (sizeof 136): filled up to its size, which it reports.
    let full = scene_info(scene);
    let mut v1_info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    v1_info.struct_size = 136;
    let at = page.place(&v1_info, 136);
    assert_eq!(unsafe { gait_scene_info(scene, at) }, GaitStatus::Ok, "{}", last_error());
    // SAFETY: `at` holds 136 readable bytes; read them as such.
    let filled = unsafe { std::slice::from_raw_parts(at.cast::<u8>(), 136) };
    let expected = unsafe { std::slice::from_raw_parts(std::ptr::from_ref(&full).cast::<u8>(), size_of::<GaitSceneInfo>()) };
    assert_eq!(u32::from_ne_bytes(filled[..4].try_into().unwrap()), 136, "struct_size reports the bytes filled");
    assert_eq!(filled[4..129], expected[4..129], "the ABI 1 fields are the full struct's");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// Output structs of a newer header (larger `struct_size`), followed by canaries: the
/// library fills its own size, says so in `struct_size`, and leaves the rest alone.
#[test]
fn output_structs_report_the_bytes_filled_and_leave_a_newer_callers_tail_alone() {
    #[repr(C)]
    struct Newer<T> {
        value: T,
        canary: [u8; 40],
    }
    let rt = new_runtime();
    let scene = load(rt, "builtin:office").unwrap();
    let tour = plan(rt, scene, &quick_request(1)).unwrap();
    let grow = |n: usize| (n + 40) as u32;

    let mut info = Newer { value: GaitTourInfo { struct_size: grow(size_of::<GaitTourInfo>()), ..Default::default() }, canary: [0xA5; 40] };
    assert_eq!(unsafe { gait_tour_info(tour, &mut info.value) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(info.value.struct_size as usize, size_of::<GaitTourInfo>());
    assert_eq!((info.value.keyframe_count, info.canary), (16, [0xA5; 40]));

    let mut k = Newer { value: GaitKeyframe { struct_size: grow(size_of::<GaitKeyframe>()), ..Default::default() }, canary: [0x5A; 40] };
    assert_eq!(unsafe { gait_tour_keyframe(tour, 15, &mut k.value) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!((k.value.struct_size as usize, k.canary), (size_of::<GaitKeyframe>(), [0x5A; 40]));
    assert_eq!(k.value.time_s, tour_info(tour).duration_s, "the last keyframe ends the tour");

    let mut s = Newer { value: scene_info(scene), canary: [0xC3; 40] };
    s.value.struct_size = grow(size_of::<GaitSceneInfo>());
    assert_eq!(unsafe { gait_scene_info(scene, &mut s.value) }, GaitStatus::Ok);
    assert_eq!((s.value.struct_size as usize, s.canary), (size_of::<GaitSceneInfo>(), [0xC3; 40]));

    let request = GaitShotsRequest { struct_size: size_of::<GaitShotsRequest>() as u32, k: 1, seed: 0, min_separation: 0.0, samples: 8, remember: 0, rig: null() };
    let mut shots = null_mut();
    assert_eq!(unsafe { gait_suggest_shots(rt, scene, &request, &mut shots) }, GaitStatus::Ok, "{}", last_error());
    let mut shot = Newer { value: GaitShot { struct_size: grow(size_of::<GaitShot>()), ..Default::default() }, canary: [0x3C; 40] };
    assert_eq!(unsafe { gait_shot(shots, 0, &mut shot.value) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!((shot.value.struct_size as usize, shot.canary), (size_of::<GaitShot>(), [0x3C; 40]));
    assert!(shot.value.score > 0.0);

    // A newer input struct: the fields this library does not know are not read.
    #[repr(C)]
    struct NewerRequest {
        request: GaitTourRequest,
        unknown: [u8; 40],
    }
    let newer = NewerRequest { request: GaitTourRequest { struct_size: grow(size_of::<GaitTourRequest>()), ..quick_request(1) }, unknown: [0xFF; 40] };
    assert_eq!(keyframes(plan(rt, scene, &newer.request).unwrap()), keyframes(tour), "the same tour as the current header's request");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// A pointer less aligned than its type is refused before anything is read through it;
/// a 4-aligned ABI 3 config (whose struct had 4-byte fields only) is fine.
#[test]
fn misaligned_pointers_are_refused() {
    let mut buffer = [0u64; 64];
    let base = buffer.as_mut_ptr().cast::<u8>();
    let at = |offset: usize| unsafe { base.add(offset) };
    let put = |offset: usize, bytes: &[u8]| unsafe { std::ptr::copy_nonoverlapping(bytes.as_ptr(), at(offset), bytes.len()) };
    let bytes_of = |c: &GaitRuntimeConfig, n: usize| unsafe { std::slice::from_raw_parts(std::ptr::from_ref(c).cast::<u8>(), n) }.to_vec();

    let mut rt = null_mut();
    put(1, &bytes_of(&config(), size_of::<GaitRuntimeConfig>()));
    assert_eq!(unsafe { gait_runtime_create(at(1).cast(), &mut rt) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("`config`") && last_error().contains("not aligned to 4 bytes"), "{}", last_error());
    let v3 = GaitRuntimeConfig { struct_size: 16, ..config() };
    put(4, &bytes_of(&v3, 16));
    assert_eq!(unsafe { gait_runtime_create(at(4).cast(), &mut rt) }, GaitStatus::Ok, "{}", last_error());

    // An 8-aligned struct at 4, a misaligned out pointer, pose and count.
    let scene = load(rt, "builtin:office").unwrap();
    let request = quick_request(0);
    let raw = unsafe { std::slice::from_raw_parts(std::ptr::from_ref(&request).cast::<u8>(), size_of::<GaitTourRequest>()) }.to_vec();
    put(12, &raw);
    let mut tour = null_mut();
    assert_eq!(unsafe { gait_suggest_tour(rt, scene, at(12).cast(), &mut tour) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("not aligned to 8 bytes"), "{}", last_error());
    assert_eq!(unsafe { gait_suggest_tour(rt, scene, &request, at(4).cast()) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("`out`"), "{}", last_error());
    let pose = GaitPose { x: 1.0, y: 1.5, z: 1.0, yaw: 0.0, pitch: 0.0 };
    put(2, unsafe { std::slice::from_raw_parts(std::ptr::from_ref(&pose).cast::<u8>(), size_of::<GaitPose>()) });
    assert_eq!(unsafe { gait_exclusion_add(scene, at(2).cast(), 0.5, null_mut()) }, GaitStatus::InvalidArgument);
    assert_eq!(unsafe { gait_exclusion_count(scene, at(1).cast()) }, GaitStatus::InvalidArgument);
    let mut rgba = vec![0u8; 16 * 16 * 4];
    assert_eq!(unsafe { gait_render_view(scene, at(2).cast(), 16, 16, 0.0, rgba.as_mut_ptr(), rgba.len()) }, GaitStatus::InvalidArgument);
    let mut id = [0u64; 2];
    assert_eq!(unsafe { gait_exclusion_add(scene, &pose, 0.5, id.as_mut_ptr().cast::<u8>().add(4).cast()) }, GaitStatus::InvalidArgument, "a misaligned id");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// Every function that takes a handle says NULL_POINTER for a NULL one.
#[test]
fn null_handles_are_null_pointer_everywhere() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:office").unwrap();
    let spec = CString::new("builtin:room").unwrap();
    let (mut s, mut b, mut t, mut sh, mut p) = (null_mut(), null_mut(), null_mut(), null_mut(), null_mut());
    let mut info: GaitSceneInfo = unsafe { std::mem::zeroed() };
    info.struct_size = size_of::<GaitSceneInfo>() as u32;
    let mut tinfo = GaitTourInfo { struct_size: size_of::<GaitTourInfo>() as u32, ..Default::default() };
    let mut k = GaitKeyframe { struct_size: size_of::<GaitKeyframe>() as u32, ..Default::default() };
    let mut shot = GaitShot { struct_size: size_of::<GaitShot>() as u32, ..Default::default() };
    let (mut n, mut pose) = (0u32, GaitPose::default());
    let desc = GaitSceneDesc { struct_size: size_of::<GaitSceneDesc>() as u32, up_axis: 0, meters_per_unit: 1.0, name: null(), has_camera_domain: 0, camera_domain_min: [0.0; 3], camera_domain_max: [0.0; 3], scene_kind: 0 };
    let (positions, indices) = ([0.0f32; 9], [0u32, 1, 2]);
    let label = CString::new("wall").unwrap();
    let mesh = super::box_room_desc(&positions, &indices, &label);
    let request = quick_request(0);
    let shots_request = GaitShotsRequest { struct_size: size_of::<GaitShotsRequest>() as u32, k: 1, seed: 0, min_separation: 0.0, samples: 8, remember: 0, rig: null() };
    let mut rgba = [0u8; 4];
    let mut rig_info = GaitTourRigInfo { struct_size: size_of::<GaitTourRigInfo>() as u32, ..Default::default() };
    let mut joint = GaitRigJointInfo { struct_size: size_of::<GaitRigJointInfo>() as u32, ..Default::default() };
    let (mut name, mut values) = ([0 as std::ffi::c_char; 8], [0.0f32; 8]);
    let calls: Vec<(&str, GaitStatus)> = unsafe {
        vec![
            ("gait_scene_load", gait_scene_load(null_mut(), spec.as_ptr(), &mut s)),
            ("gait_scene_begin", gait_scene_begin(null_mut(), &desc, &mut b)),
            ("gait_scene_add_mesh", gait_scene_add_mesh(null_mut(), &mesh)),
            ("gait_scene_set_role", gait_scene_set_role(null_mut(), label.as_ptr(), GaitRole::Subject as u32)),
            ("gait_scene_end", gait_scene_end(null_mut(), &mut s)),
            ("gait_scene_builder_free", gait_scene_builder_free(null_mut())),
            ("gait_scene_info", gait_scene_info(null_mut(), &mut info)),
            ("gait_scene_free", gait_scene_free(null_mut())),
            ("gait_render_view", gait_render_view(null_mut(), &pose, 1, 1, 0.0, rgba.as_mut_ptr(), 4)),
            ("gait_policy_load", gait_policy_load(null_mut(), spec.as_ptr(), 0, &mut p)),
            ("gait_policy_free", gait_policy_free(null_mut())),
            ("gait_suggest_tour (runtime)", gait_suggest_tour(null_mut(), scene, &request, &mut t)),
            ("gait_suggest_tour (scene)", gait_suggest_tour(rt, null_mut(), &request, &mut t)),
            ("gait_tour_info", gait_tour_info(null_mut(), &mut tinfo)),
            ("gait_tour_keyframe_count", gait_tour_keyframe_count(null_mut(), &mut n)),
            ("gait_tour_keyframe", gait_tour_keyframe(null_mut(), 0, &mut k)),
            ("gait_tour_sample", gait_tour_sample(null_mut(), 0.0, &mut pose)),
            ("gait_tour_free", gait_tour_free(null_mut())),
            ("gait_tour_rig_info", gait_tour_rig_info(null_mut(), &mut rig_info)),
            ("gait_tour_rig_joint_info", gait_tour_rig_joint_info(null_mut(), 0, &mut joint)),
            ("gait_tour_rig_joint_name", gait_tour_rig_joint_name(null_mut(), 0, name.as_mut_ptr(), name.len())),
            ("gait_tour_rig_joints", gait_tour_rig_joints(null_mut(), 0, values.as_mut_ptr(), values.len())),
            ("gait_suggest_shots (runtime)", gait_suggest_shots(null_mut(), scene, &shots_request, &mut sh)),
            ("gait_suggest_shots (scene)", gait_suggest_shots(rt, null_mut(), &shots_request, &mut sh)),
            ("gait_shots_count", gait_shots_count(null_mut(), &mut n)),
            ("gait_shot", gait_shot(null_mut(), 0, &mut shot)),
            ("gait_shots_free", gait_shots_free(null_mut())),
            ("gait_exclusion_add", gait_exclusion_add(null_mut(), &pose, 0.5, null_mut())),
            ("gait_exclusion_remove", gait_exclusion_remove(null_mut(), 1)),
            ("gait_exclusion_clear", gait_exclusion_clear(null_mut())),
            ("gait_exclusion_count", gait_exclusion_count(null_mut(), &mut n)),
            ("gait_runtime_destroy", gait_runtime_destroy(null_mut())),
        ]
    };
    for (name, status) in calls {
        assert_eq!(status, GaitStatus::NullPointer, "{name}");
    }
    assert!(last_error().contains("runtime handle is NULL"), "{}", last_error());
    assert!(s.is_null() && b.is_null() && t.is_null() && sh.is_null() && p.is_null(), "every failed call left *out NULL");
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

#[test]
fn abi_version_zero_is_the_current_one_and_older_served_ones_are_accepted() {
    for (version, ok) in [(0, true), (GAIT_ABI_VERSION_MIN, true), (GAIT_ABI_VERSION, true), (GAIT_ABI_VERSION_MIN - 1, false), (GAIT_ABI_VERSION + 1, false)] {
        let mut rt = null_mut();
        let status = unsafe { gait_runtime_create(&GaitRuntimeConfig { abi_version: version, ..config() }, &mut rt) };
        if ok {
            assert_eq!(status, GaitStatus::Ok, "abi_version {version}: {}", last_error());
            assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
        } else {
            assert_eq!(status, GaitStatus::InvalidArgument, "abi_version {version}");
            assert!(last_error().contains("abi_version"), "{}", last_error());
        }
    }
    assert_eq!(gait_abi_version(), 10);
}

/// Every numeric field and parameter: a value past its documented range (NaN and ∞
/// included) is INVALID_ARGUMENT with the field's name, at once (before any work).
#[test]
fn every_numeric_field_refuses_values_out_of_its_range() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:office").unwrap();
    let tour_cases: Vec<(&str, GaitTourRequest)> = {
        let q = || quick_request(0);
        let pitched = |pitch: f32| GaitTourRequest { has_start: 1, start: GaitPose { x: 1.0, y: 1.5, z: 1.0, yaw: 0.0, pitch }, ..q() };
        vec![
            ("popsize", GaitTourRequest { popsize: 1, ..q() }),
            ("popsize", GaitTourRequest { popsize: GAIT_MAX_POPSIZE + 1, ..q() }),
            ("popsize", GaitTourRequest { popsize: u32::MAX, ..q() }),
            ("generations", GaitTourRequest { generations: GAIT_MAX_GENERATIONS + 1, ..q() }),
            ("generations", GaitTourRequest { generations: u32::MAX, ..q() }),
            ("sigma", GaitTourRequest { sigma: -1.0, ..q() }),
            ("sigma", GaitTourRequest { sigma: f32::NAN, ..q() }),
            ("sigma", GaitTourRequest { sigma: GAIT_MAX_SIGMA * 1.5, ..q() }),
            ("time_budget_s", GaitTourRequest { time_budget_s: 1e30, ..q() }),
            ("time_budget_s", GaitTourRequest { time_budget_s: f32::INFINITY, ..q() }),
            ("time_budget_s", GaitTourRequest { time_budget_s: -1.0, ..q() }),
            ("time_budget_s", GaitTourRequest { time_budget_s: f32::NAN, ..q() }),
            ("start_candidates", GaitTourRequest { start_candidates: GAIT_MAX_START_CANDIDATES + 1, ..q() }),
            ("start_candidates", GaitTourRequest { start_candidates: u32::MAX, ..q() }),
            ("frames_between", GaitTourRequest { frames_between: GAIT_MAX_FRAMES_BETWEEN + 1, ..q() }),
            ("frames_between", GaitTourRequest { frames_between: u32::MAX, ..q() }),
            ("duration_s", GaitTourRequest { duration_s: -1.0, ..q() }),
            ("duration_s", GaitTourRequest { duration_s: f32::INFINITY, ..q() }),
            ("duration_s", GaitTourRequest { duration_s: GAIT_MAX_DURATION_S * 2.0, ..q() }),
            ("start", pitched(GAIT_MAX_PITCH + 0.01)),
            ("start", pitched(-std::f32::consts::FRAC_PI_2)),
            ("start", pitched(f32::NAN)),
            ("planner_mode", GaitTourRequest { planner_mode: 7, ..q() }),
        ]
    };
    for (name, request) in tour_cases {
        let (status, msg) = plan(rt, scene, &request).unwrap_err();
        assert_eq!(status, GaitStatus::InvalidArgument, "{name}: {msg}");
        assert!(msg.contains(name), "{name}: {msg}");
    }

    let shots = |k: u32, min_separation: f32, samples: u32| {
        let r = GaitShotsRequest { struct_size: size_of::<GaitShotsRequest>() as u32, k, seed: 0, min_separation, samples, remember: 0, rig: null() };
        let mut out = null_mut();
        let status = unsafe { gait_suggest_shots(rt, scene, &r, &mut out) };
        (status, last_error())
    };
    for (name, (k, sep, samples)) in [
        ("k", (0, 0.0, 8)),
        ("k", (GAIT_MAX_SHOTS + 1, 0.0, 8)),
        ("samples", (1, 0.0, u32::MAX)),
        ("samples", (1, 0.0, GAIT_MAX_SHOT_SAMPLES + 1)),
        ("min_separation", (1, -0.5, 8)),
        ("min_separation", (1, f32::NAN, 8)),
        ("min_separation", (1, GAIT_MAX_SEPARATION + 1.0, 8)),
    ] {
        let (status, msg) = shots(k, sep, samples);
        assert_eq!(status, GaitStatus::InvalidArgument, "{name}: {msg}");
        assert!(msg.contains(name), "{name}: {msg}");
    }

    let mut rgba = vec![0u8; 16 * 16 * 4];
    let pose = GaitPose { x: 2.0, y: 1.5, z: -2.0, yaw: 0.0, pitch: 0.0 };
    let render = |pose: GaitPose, w: u32, h: u32, fov: f32, buf: &mut [u8]| unsafe { gait_render_view(scene, &pose, w, h, fov, buf.as_mut_ptr(), buf.len()) };
    for (name, (p, w, h, fov)) in [
        ("width", (pose, 0, 16, 0.0)),
        ("width", (pose, GAIT_MAX_VIEW_SIDE + 1, 1, 0.0)),
        ("height", (pose, 16, 0, 0.0)),
        ("height", (pose, 1, GAIT_MAX_VIEW_SIDE + 1, 0.0)),
        ("vertical_fov", (pose, 16, 16, 4.0)),
        ("vertical_fov", (pose, 16, 16, f32::INFINITY)),
        ("vertical_fov", (pose, 16, 16, f32::NAN)),
        ("vertical_fov", (pose, 16, 16, GAIT_MIN_VERTICAL_FOV / 2.0)),
        ("vertical_fov", (pose, 16, 16, -1.0)),
        ("pose", (GaitPose { pitch: 1.6, ..pose }, 16, 16, 0.0)),
        ("pose", (GaitPose { x: f32::INFINITY, ..pose }, 16, 16, 0.0)),
    ] {
        assert_eq!(render(p, w, h, fov, &mut rgba), GaitStatus::InvalidArgument, "{name}");
        assert!(last_error().contains(name), "{name}: {}", last_error());
    }
    assert_eq!(render(GaitPose { pitch: GAIT_MAX_PITCH, ..pose }, 16, 16, GAIT_MAX_VERTICAL_FOV, &mut rgba), GaitStatus::Ok, "the limits themselves: {}", last_error());

    for (name, (p, radius)) in [("radius", (pose, 0.0)), ("radius", (pose, -1.0)), ("radius", (pose, f32::NAN)), ("radius", (pose, GAIT_MAX_SEPARATION + 0.1)), ("pose", (GaitPose { pitch: -1.6, ..pose }, 0.5))] {
        assert_eq!(unsafe { gait_exclusion_add(scene, &p, radius, null_mut()) }, GaitStatus::InvalidArgument, "{name}");
        assert!(last_error().contains(name), "{name}: {}", last_error());
    }
    let mut id = 0;
    assert_eq!(unsafe { gait_exclusion_add(scene, &pose, GAIT_MAX_SEPARATION, &mut id) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(gait_exclusion_remove(scene, id), GaitStatus::Ok);

    let mut other = null_mut();
    for (name, c) in [
        ("aesthetic_size", GaitRuntimeConfig { aesthetic_size: GAIT_MIN_AESTHETIC_SIZE - 1, ..config() }),
        ("aesthetic_size", GaitRuntimeConfig { aesthetic_size: GAIT_MAX_AESTHETIC_SIZE + 1, ..config() }),
        ("clearance_m", GaitRuntimeConfig { clearance_m: -0.1, ..config() }),
        ("clearance_m", GaitRuntimeConfig { clearance_m: f32::NAN, ..config() }),
        ("clearance_m", GaitRuntimeConfig { clearance_m: f32::INFINITY, ..config() }),
    ] {
        assert_eq!(unsafe { gait_runtime_create(&c, &mut other) }, GaitStatus::InvalidArgument, "{name}");
        assert!(last_error().contains(name), "{name}: {}", last_error());
    }

    let desc = |up_axis: u32, meters_per_unit: f32| GaitSceneDesc { struct_size: size_of::<GaitSceneDesc>() as u32, up_axis, meters_per_unit, name: null(), has_camera_domain: 0, camera_domain_min: [0.0; 3], camera_domain_max: [0.0; 3], scene_kind: 0 };
    let mut b = null_mut();
    for (name, d) in [("up_axis", desc(7, 1.0)), ("meters_per_unit", desc(0, -1.0)), ("meters_per_unit", desc(0, f32::NAN)), ("camera_domain", GaitSceneDesc { has_camera_domain: 1, camera_domain_max: [f32::INFINITY; 3], ..desc(0, 1.0) })] {
        assert_eq!(unsafe { gait_scene_begin(rt, &d, &mut b) }, GaitStatus::InvalidArgument, "{name}");
        assert!(last_error().contains(name), "{name}: {}", last_error());
    }
    assert_eq!(unsafe { gait_scene_begin(rt, &desc(0, 1.0), &mut b) }, GaitStatus::Ok);
    let (p, idx) = super::box_room_cm_z_up();
    let label = CString::new("wall").unwrap();
    let texture = [0u8; 4];
    let big = GaitMeshDesc { texture_rgba8: texture.as_ptr(), texture_width: GAIT_MAX_TEXTURE_SIDE + 1, texture_height: 1, ..super::box_room_desc(&p, &idx, &label) };
    assert_eq!(unsafe { gait_scene_add_mesh(b, &big) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("texture size"), "{}", last_error());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// A tour slow enough to be caught mid-way: greedy CMA-ES with many generations, cut
/// to about 3 s by its time budget.
fn slow_request() -> GaitTourRequest {
    GaitTourRequest { popsize: 16, generations: GAIT_MAX_GENERATIONS, time_budget_s: 3.0, planner_mode: GaitPlannerMode::Greedy as u32, ..quick_request(9) }
}

/// Thread A plans; once it is in flight, thread B runs `free`. B waits for A, A returns
/// DESTROYED with no tour, and a call started meanwhile is INVALID_HANDLE. Returns A's
/// status and message and B's status.
fn free_while_planning(rt: *mut GaitRuntime, scene: *mut GaitScene, watched: usize, free: impl FnOnce() -> GaitStatus + Send) -> (GaitStatus, String, GaitStatus) {
    let (rt_key, scene_key) = (rt as usize, scene as usize);
    std::thread::scope(|s| {
        let a = s.spawn(move || {
            let mut tour = std::ptr::dangling_mut::<GaitTour>();
            let status = unsafe { gait_suggest_tour(rt_key as *mut GaitRuntime, scene_key as *mut GaitScene, &slow_request(), &mut tour) };
            (status, last_error(), tour.is_null())
        });
        // In flight once its handles are looked up; give it time to be well into planning.
        while calls_in_flight(watched as *const u8) == 0 {
            assert!(!a.is_finished(), "the tour call returned before it was seen in flight");
            std::thread::yield_now();
        }
        std::thread::sleep(std::time::Duration::from_millis(300));
        assert!(!a.is_finished(), "the tour finished before the free: make slow_request slower");
        let b = s.spawn(free);
        // While the free waits, the handle it frees is already refused.
        let mut n = 0;
        let mut refused = GaitStatus::Ok;
        while !b.is_finished() && refused == GaitStatus::Ok {
            refused = unsafe { gait_exclusion_count(scene_key as *mut GaitScene, &mut n) };
        }
        assert_eq!(refused, GaitStatus::InvalidHandle, "a call started during the free");
        let freed = b.join().unwrap();
        let (status, msg, out_is_null) = a.join().unwrap();
        assert!(out_is_null, "*out is NULL after a failed call");
        (status, msg, freed)
    })
}

#[test]
fn destroying_a_runtime_while_a_tour_plans_waits_and_leaves_no_handle() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let (rt_key, scene_key) = (rt as usize, scene as usize);
    let (status, msg, freed) = free_while_planning(rt, scene, rt_key, move || gait_runtime_destroy(rt_key as *mut GaitRuntime));
    assert_eq!(freed, GaitStatus::Ok);
    assert_eq!(status, GaitStatus::Destroyed, "{msg}");
    assert!(msg.contains("runtime") && msg.contains("freed while this call ran"), "{msg}");
    assert_eq!(live_handles_of(rt), 0, "no handle of the destroyed runtime is live");
    assert_eq!(gait_scene_free(scene_key as *mut GaitScene), GaitStatus::InvalidHandle);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::InvalidHandle, "destroyed once");
}

#[test]
fn freeing_a_scene_while_a_tour_plans_on_it_waits_and_leaves_no_tour() {
    let rt = new_runtime();
    let scene = load(rt, "builtin:room").unwrap();
    let scene_key = scene as usize;
    let (status, msg, freed) = free_while_planning(rt, scene, scene_key, move || gait_scene_free(scene_key as *mut GaitScene));
    assert_eq!(freed, GaitStatus::Ok);
    assert_eq!(status, GaitStatus::Destroyed, "{msg}");
    assert!(msg.contains("scene"), "{msg}");
    assert_eq!(live_handles_of(rt), 1, "the runtime alone: no scene, no tour");
    // The runtime goes on working.
    let office = load(rt, "builtin:office").unwrap();
    assert!(plan(rt, office, &quick_request(0)).is_ok(), "{}", last_error());
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
    assert_eq!(live_handles_of(rt), 0);
}

/// The runtime config's load options reach every scene it loads: 0 keeps each default.
#[test]
fn the_runtime_config_sets_the_load_limits_and_asset_access() {
    use gait_importers::{AssetAccess, LoadLimits};
    let rt = new_runtime();
    assert_eq!(runtime_scene_options(rt).unwrap().load, gait_importers::LoadOptions::default(), "all zero: the defaults");
    let c = GaitRuntimeConfig { max_triangles: 10, max_nesting_depth: 3, max_texture_side: 64, allow_outside_assets: 1, ..config() };
    let mut limited = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&c, &mut limited) }, GaitStatus::Ok, "{}", last_error());
    let load_options = runtime_scene_options(limited).unwrap().load;
    assert_eq!(load_options.limits, LoadLimits { max_triangles: 10, max_nesting_depth: 3, max_texture_side: 64, ..LoadLimits::default() });
    assert_eq!(load_options.assets, AssetAccess::Anywhere);
    // A real file over the triangle limit is refused by name, and the limit named.
    let (status, msg) = load(limited, super::LIVING_ROOM).unwrap_err();
    assert_eq!(status, GaitStatus::Scene, "{msg}");
    assert!(msg.contains("max_triangles") && msg.contains("furnished_living_room"), "{msg}");
    assert!(load(rt, super::LIVING_ROOM).is_ok(), "{}", last_error());
    assert_eq!(gait_runtime_destroy(limited), GaitStatus::Ok);
    assert_eq!(gait_runtime_destroy(rt), GaitStatus::Ok);
}

/// A USD asset library in miniature: a component that references its geometry in the
/// library's `geo/` folder, two levels up (the standard layout of a USD asset library).
fn write_asset_library(name: &str) -> std::path::PathBuf {
    let lib = std::env::temp_dir().join(format!("{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&lib);
    std::fs::create_dir_all(lib.join("geo")).unwrap();
    std::fs::create_dir_all(lib.join("components/crate")).unwrap();
    std::fs::write(
        lib.join("geo/crate_geo.usda"),
        r#"#usda 1.0
(
    defaultPrim = "Geo"
    metersPerUnit = 1
    upAxis = "Y"
)
def Xform "Geo"
{
    def Mesh "Box"
    {
        int[] faceVertexCounts = [4, 4, 4, 4, 4, 4]
        int[] faceVertexIndices = [0, 1, 3, 2, 4, 6, 7, 5, 0, 4, 5, 1, 2, 3, 7, 6, 0, 2, 6, 4, 1, 5, 7, 3]
        point3f[] points = [(-0.5, 0, -0.5), (0.5, 0, -0.5), (-0.5, 1, -0.5), (0.5, 1, -0.5), (-0.5, 0, 0.5), (0.5, 0, 0.5), (-0.5, 1, 0.5), (0.5, 1, 0.5)]
    }
}
"#,
    )
    .unwrap();
    std::fs::write(
        lib.join("components/crate/crate.usda"),
        "#usda 1.0\n(\n    defaultPrim = \"Crate\"\n    metersPerUnit = 1\n    upAxis = \"Y\"\n)\ndef Xform \"Crate\" (\n    prepend references = @../../geo/crate_geo.usda@\n)\n{\n}\n",
    )
    .unwrap();
    lib
}

/// `asset_root` (ABI 10): a library component whose geometry lies in `../../geo/` loads
/// when the runtime names the library's root, and is refused under the default root (the
/// component's folder: the temp folder is not under the working directory); a root that
/// does not hold the scene, a string that is not UTF-8 and an ABI 9 caller's struct are
/// each handled as documented.
#[test]
fn the_runtime_config_names_the_asset_root_of_a_library() {
    let lib = write_asset_library("gait-c-asset-library");
    let component = lib.join("components/crate/crate.usda");
    let component = component.to_str().unwrap();
    let rt = new_runtime();
    let (status, msg) = load(rt, component).unwrap_err();
    assert_eq!(status, GaitStatus::Scene, "{msg}");
    assert!(msg.contains("../../geo/crate_geo.usda") && msg.contains("outside the asset root") && msg.contains("asset_root"), "{msg}");

    let root = CString::new(lib.to_str().unwrap()).unwrap();
    let mut library = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&GaitRuntimeConfig { asset_root: root.as_ptr(), ..config() }, &mut library) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(runtime_scene_options(library).unwrap().load.asset_root.as_deref(), Some(lib.as_path()));
    let scene = load(library, component).unwrap_or_else(|(_, m)| panic!("{m}"));
    assert_eq!((scene_info(scene).mesh_count, scene_info(scene).triangle_count), (1, 12));

    // A root beside the scene, not above it: the load names both.
    let geo = CString::new(lib.join("geo").to_str().unwrap()).unwrap();
    let mut beside = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&GaitRuntimeConfig { asset_root: geo.as_ptr(), ..config() }, &mut beside) }, GaitStatus::Ok, "{}", last_error());
    let (status, msg) = load(beside, component).unwrap_err();
    assert_eq!(status, GaitStatus::Scene, "{msg}");
    assert!(msg.contains("crate.usda") && msg.contains("not under the asset root"), "{msg}");

    let not_utf8 = b"\xff\xfe\0";
    let mut out = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&GaitRuntimeConfig { asset_root: not_utf8.as_ptr().cast(), ..config() }, &mut out) }, GaitStatus::InvalidArgument);
    assert!(last_error().contains("config->asset_root"), "{}", last_error());
    assert!(out.is_null());

    // An ABI 9 caller's 64 bytes end before `asset_root`: whatever lies past them is not read.
    assert_eq!((offset_of!(GaitRuntimeConfig, asset_root), offset_of!(GaitRuntimeConfig, max_texture_side), size_of::<GaitRuntimeConfig>()), (64, 72, 80));
    let v9 = GaitRuntimeConfig { struct_size: 64, abi_version: 9, asset_root: 8 as *const std::ffi::c_char, ..config() };
    let mut old = null_mut();
    assert_eq!(unsafe { gait_runtime_create(&v9, &mut old) }, GaitStatus::Ok, "{}", last_error());
    assert_eq!(runtime_scene_options(old).unwrap().load, gait_importers::LoadOptions::default());

    for handle in [rt, library, beside, old] {
        assert_eq!(gait_runtime_destroy(handle), GaitStatus::Ok);
    }
    std::fs::remove_dir_all(&lib).ok();
}

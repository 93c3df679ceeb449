//! URDF rigs: the UR3e arm with the RealSense D415 on its flange (the real files under
//! `../shared/rigs`), and our own pan-tilt head and crane (`tests/data/rigs`). Forward
//! kinematics against hand-computed poses; inverse kinematics round trips within 1 mm and
//! 0.1° on poses the rig reaches; unreachable poses reported; bad files refused by name.

use std::path::{Path, PathBuf};

use gait_importers::urdf::{load_rig, Attachment, RigOptions, UrdfError};
use gait_runtime::rig::{view_angle, CameraConvention, IkOptions, IkTarget, Rig, RigBase};
use gait_runtime::seed::SplitMix64;
use gait_runtime::Pose5;
use glam::{Affine3A, Vec3};

fn shared(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/rigs").join(name)
}

fn own(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/rigs").join(name)
}

fn ur3e_with_d415(base: RigBase) -> Rig {
    let options = RigOptions { base: Some(base), attach: vec![Attachment { path: shared("d415.urdf"), parent_link: Some("ur_ee_link".into()), origin: Affine3A::IDENTITY }], ..RigOptions::default() };
    load_rig(&shared("ur3e_cylinders_collision.urdf"), &options).unwrap()
}

/// Random joint values within the limits (±π for the UR3e's ±2π joints is enough).
fn random_q(rig: &Rig, rng: &mut SplitMix64) -> Vec<f32> {
    rig.dofs().iter().map(|j| {
        let (lo, hi) = (j.lower.max(-3.0), j.upper.min(3.0));
        lo + (hi - lo) * rng.unit()
    }).collect()
}

/// FK → IK → FK lands within 1 mm and 0.1° for every sampled configuration.
fn assert_round_trips(rig: &Rig, samples: usize) {
    let mut rng = SplitMix64::new(11);
    let mut failures = Vec::new();
    for k in 0..samples {
        let q = random_q(rig, &mut rng);
        let (pose, _) = rig.camera_pose(&q);
        match rig.solve(&IkTarget { pose, level: false }, None, &IkOptions { seed: k as u64, ..IkOptions::default() }) {
            Ok(s) => {
                let (got, _) = rig.camera_pose(&s.q);
                assert!(rig.within_limits(&s.q), "{:?}", s.q);
                assert!((got.position - pose.position).length() <= 1e-3 && view_angle(&got, &pose) <= 0.1f32.to_radians(), "sample {k}: {got:?} vs {pose:?}");
            }
            Err(e) => failures.push(format!("sample {k}: {e}")),
        }
    }
    assert!(failures.is_empty(), "{} of {samples} reachable poses not solved: {failures:?}", failures.len());
}

#[test]
fn the_pan_tilt_head_matches_hand_computed_poses() {
    let rig = load_rig(&own("pan_tilt_head.urdf"), &RigOptions { base: Some(RigBase { position: Vec3::new(1.0, 0.0, 2.0), yaw: 0.0 }), ..RigOptions::default() }).unwrap();
    assert_eq!(rig.camera_link(), "camera_optical_frame");
    assert_eq!(rig.camera, CameraConvention::Optical);
    assert_eq!(rig.dofs().iter().map(|j| j.name.as_str()).collect::<Vec<_>>(), ["pan", "tilt"]);
    // q = 0: 1.4 m up, 0.12 m along the rig's +X (world +X), looking along +X, level.
    let (pose, roll) = rig.camera_pose(&[0.0, 0.0]);
    assert!((pose.position - Vec3::new(1.12, 1.4, 2.0)).length() < 1e-5, "{pose:?}");
    assert!((pose.yaw.to_degrees() + 90.0).abs() < 1e-3 && pose.pitch.abs() < 1e-5 && roll.abs() < 1e-5, "{pose:?} roll {roll}");
    // Pan 90° left (about +Z up) and tilt 20° down (about the head's +Y).
    let (pose, roll) = rig.camera_pose(&[90f32.to_radians(), 20f32.to_radians()]);
    let (c, s) = (20f32.to_radians().cos(), 20f32.to_radians().sin());
    assert!((pose.position - Vec3::new(1.0, 1.4 - 0.12 * s, 2.0 - 0.12 * c)).length() < 1e-5, "{pose:?}");
    assert!(pose.yaw.abs() < 1e-4 && (pose.pitch.to_degrees() + 20.0).abs() < 1e-3 && roll.abs() < 1e-5, "{pose:?}");
    assert_round_trips(&rig, 20);
}

#[test]
fn the_ur3e_with_a_d415_round_trips_and_reports_what_it_cannot_reach() {
    let rig = ur3e_with_d415(RigBase { position: Vec3::new(2.0, 0.8, 2.0), yaw: 0.0 });
    assert_eq!(rig.dof_count(), 6);
    assert_eq!(rig.camera_link(), "camera_link", "the D415's body frame, the deepest link");
    assert_eq!(rig.camera, CameraConvention::XForward);
    // The camera stays within the arm's reach (0.5 m, plus the flange and the D415) of
    // the shoulder, 0.152 m above the base.
    let shoulder = Vec3::new(2.0, 0.8 + 0.152, 2.0);
    let mut rng = SplitMix64::new(5);
    for _ in 0..50 {
        let (pose, _) = rig.camera_pose(&random_q(&rig, &mut rng));
        assert!((pose.position - shoulder).length() < 0.75, "{pose:?}");
    }
    assert_round_trips(&rig, 30);
    let far = Pose5::new(Vec3::new(6.0, 0.8, 2.0), 0.0, 0.0);
    let e = rig.solve(&IkTarget { pose: far, level: false }, None, &IkOptions::default()).unwrap_err();
    assert!(e.position_error_m > 3.0, "{e}");
    assert!(!rig.reaches(&IkTarget { pose: far, level: false }, &IkOptions::default()));
}

#[test]
fn the_crane_reaches_level_poses_along_its_track() {
    let rig = load_rig(&own("crane.urdf"), &RigOptions { base: Some(RigBase { position: Vec3::new(0.5, 0.0, 1.0), yaw: 0.0 }), ..RigOptions::default() }).unwrap();
    assert_eq!(rig.dof_count(), 6);
    assert_eq!(rig.dofs()[0].name, "dolly");
    // Dolly 1 m along the track, everything else at 0: the camera at the boom's end
    // (2 m), 0.12 m ahead of the head, 0.06 + 0.2 + 1.0 − 0.1 m up, looking along +X.
    let (pose, roll) = rig.camera_pose(&[1.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    assert!((pose.position - Vec3::new(0.5 + 1.0 + 2.0 + 0.12, 1.16, 1.0)).length() < 1e-5, "{pose:?}");
    assert!((pose.yaw.to_degrees() + 90.0).abs() < 1e-3 && pose.pitch.abs() < 1e-5 && roll.abs() < 1e-5);
    // Lifting the boom 0.5 rad tilts the head with it; the leveling joint turns it back.
    let (lifted, _) = rig.camera_pose(&[1.0, 0.0, 0.5, 0.0, 0.0, 0.0]);
    assert!((lifted.pitch - 0.5).abs() < 1e-4, "{lifted:?}");
    let (leveled, _) = rig.camera_pose(&[1.0, 0.0, 0.5, 0.5, 0.0, 0.0]);
    assert!(leveled.pitch.abs() < 1e-4 && (leveled.position.y - (1.16 + 2.0 * 0.5f32.sin())).abs() < 1e-3, "{leveled:?}");
    assert_round_trips(&rig, 20);
    // Level: no roll on a view the head reaches.
    let target = IkTarget { pose: Pose5::new(Vec3::new(3.0, 1.5, 1.5), 40f32.to_radians(), -15f32.to_radians()), level: true };
    let s = rig.solve(&target, None, &IkOptions::default()).unwrap();
    let (got, roll) = rig.camera_pose(&s.q);
    assert!((got.position - target.pose.position).length() <= 1e-3 && view_angle(&got, &target.pose) <= 0.1f32.to_radians(), "{got:?}");
    assert!(roll.abs() <= 0.1f32.to_radians(), "roll {roll}");
}

#[test]
fn bad_rig_files_are_refused_with_their_name_and_cause() {
    let dir = std::env::temp_dir().join(format!("gait-urdf-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let write = |name: &str, body: &str| {
        let p = dir.join(name);
        std::fs::write(&p, format!("<robot name=\"r\">{body}</robot>")).unwrap();
        p
    };
    let floating = write("floating.urdf", r#"<link name="a"/><link name="b"/><joint name="free" type="floating"><parent link="a"/><child link="b"/></joint>"#);
    let e = load_rig(&floating, &RigOptions::default()).unwrap_err();
    assert!(matches!(e, UrdfError::JointType { .. }) && e.to_string().contains("floating.urdf") && e.to_string().contains("\"free\""), "{e}");
    let missing = write("missing.urdf", r#"<link name="a"/><joint name="j" type="fixed"><parent link="a"/><child link="nowhere"/></joint>"#);
    let e = load_rig(&missing, &RigOptions::default()).unwrap_err().to_string();
    assert!(e.contains("missing.urdf") && e.contains("\"nowhere\""), "{e}");
    let looped = write("loop.urdf", r#"<link name="a"/><link name="b"/><link name="c"/><joint name="j1" type="fixed"><parent link="b"/><child link="c"/></joint><joint name="j2" type="fixed"><parent link="c"/><child link="b"/></joint>"#);
    let e = load_rig(&looped, &RigOptions::default()).unwrap_err().to_string();
    assert!(e.contains("loop.urdf") && e.contains("tree"), "{e}");
    let e = load_rig(&own("crane.urdf"), &RigOptions { camera_link: Some("lens".into()), ..RigOptions::default() }).unwrap_err().to_string();
    assert!(e.contains("\"lens\" is not a link"), "{e}");
    let e = load_rig(&dir.join("absent.urdf"), &RigOptions::default()).unwrap_err().to_string();
    assert!(e.contains("absent.urdf") && e.contains("cannot read"), "{e}");
    // An endless file stops at the size limit instead of filling the memory.
    if Path::new("/dev/zero").exists() {
        let e = load_rig(Path::new("/dev/zero"), &RigOptions::default()).unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("larger than"), "{e}");
    }
    let garbage = dir.join("garbage.urdf");
    std::fs::write(&garbage, "not xml at all <<<").unwrap();
    assert!(load_rig(&garbage, &RigOptions::default()).unwrap_err().to_string().contains("not a valid URDF"));
    let mesh = write("mesh.urdf", r#"<link name="a"><collision><geometry><mesh filename="package://cam/m.glb"/></geometry></collision></link>"#);
    let e = load_rig(&mesh, &RigOptions::default()).unwrap_err().to_string();
    assert!(e.contains("package \"cam\" is not in the package map"), "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}


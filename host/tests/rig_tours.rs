//! Rig-constrained tours and shots (docs/architecture.md § Rigs): the UR3e arm with the
//! RealSense D415 on its flange (the real files under `../shared/rigs`) on builtin:room,
//! and our crane (`tests/data/rigs`) on builtin:apartment. Every frame's joints within
//! their limits, every joint speed within its limit, no link inside geometry, every
//! exported camera pose the one the rig's forward kinematics gives.

use std::path::{Path, PathBuf};

use gait_host::prelude::*;
use gait_runtime::plan::RigTrack;
use gait_runtime::rig::{LinkShape, Rig, RigConstraint, RigConstraintOptions};
use glam::Vec3;

fn shared(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/rigs").join(name)
}

fn own(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/rigs").join(name)
}

fn ur3e(base: [f32; 3], yaw_deg: f32) -> RigSpec {
    RigSpec { attach: vec![shared("d415.urdf")], base_position: base, base_yaw: yaw_deg.to_radians(), ..RigSpec::new(shared("ur3e_cylinders_collision.urdf")) }
}

fn crane(base: [f32; 3], yaw_deg: f32) -> RigSpec {
    RigSpec { base_position: base, base_yaw: yaw_deg.to_radians(), ..RigSpec::new(own("crane.urdf")) }
}

/// A small CMA-ES tour on the rig: quick under lavapipe, still a planned tour.
fn rig_tour(host: &HostScene, rig: &RigSpec, seed: u64) -> Tour {
    let spec = TourSpec { seed, policy: PolicyChoice::Planner, popsize: 8, generations: 3, start_candidates: 8, plan_size: 48, frames_between: 6, duration_s: 6.0, interpolation: Interpolation::Smooth, rig: Some(rig.clone()), ..TourSpec::default() };
    host.tour(&spec).unwrap_or_else(|e| panic!("{e}")).tour
}

/// Everything the acceptance asks of a rig-constrained tour.
fn assert_rig_tour(host: &HostScene, spec: &RigSpec, tour: &Tour) {
    let rig: Rig = spec.load().unwrap();
    let constraint = RigConstraint::new(rig.clone(), RigConstraintOptions::default());
    let track: &RigTrack = tour.rig.as_ref().expect("a rig tour has a track");
    assert_eq!(track.frames.len(), tour.frames.len());
    assert_eq!(track.joints.len(), rig.dof_count());
    let dofs = rig.dofs();
    let dt = tour.duration_s / (tour.frames.len() - 1) as f32;
    for (f, q) in track.frames.iter().enumerate() {
        assert!(rig.within_limits(q), "frame {f}: joints {q:?} outside the limits");
        // The exported camera is the rig's.
        let (pose, _) = rig.camera_pose(q);
        assert!((pose.position - tour.frames[f].position).length() < 1e-4, "frame {f}");
        // No moving link inside geometry, the camera in free space.
        assert!(constraint.check_joints(host.stage().collision(), q).is_ok(), "frame {f}: {:?}", constraint.check_joints(host.stage().collision(), q));
        if f > 0 {
            for (j, joint) in dofs.iter().enumerate() {
                let speed = (q[j] - track.frames[f - 1][j]).abs() / dt;
                assert!(speed <= joint.velocity * 1.0001, "frame {f}: joint {} at {speed} > {} /s", joint.name, joint.velocity);
            }
        }
    }
    assert!(track.blocked_frames.is_empty(), "{:?}", track.blocked_frames);
    // Keyframes: reached by the rig (within the IK's tolerance) with level views.
    for (k, key) in tour.keyframes.iter().enumerate() {
        let (pose, roll) = rig.camera_pose(&key.joints);
        assert!((pose.position - key.pose.position).length() <= 2e-3, "keyframe {k}: {pose:?} vs {:?}", key.pose);
        assert!(roll.abs() <= 0.2f32.to_radians(), "keyframe {k} roll {roll}");
    }
    // The tour moves.
    let travelled: f32 = tour.frames.windows(2).map(|w| (w[1].position - w[0].position).length()).sum();
    assert!(travelled > 0.2, "the camera travelled only {travelled} m");
}

#[test]
fn a_ur3e_with_a_d415_tours_builtin_room_within_its_limits() {
    let host = HostScene::load("builtin:room", &SceneOptions::default()).unwrap();
    // On a 0.8 m pedestal, free of the furniture.
    let spec = ur3e([2.6, 0.8, 2.5], 0.0);
    let tour = rig_tour(&host, &spec, 1);
    assert_rig_tour(&host, &spec, &tour);
    // Seeded: the same tour bit for bit.
    let again = rig_tour(&host, &spec, 1);
    assert_eq!(tour.rig, again.rig);
    assert_eq!(tour.frames, again.frames);
}

#[test]
fn the_crane_tours_builtin_apartment_within_its_limits() {
    let host = HostScene::load("builtin:apartment", &SceneOptions::default()).unwrap();
    let spec = crane([1.0, 0.0, 1.5], 0.0);
    let tour = rig_tour(&host, &spec, 2);
    assert_rig_tour(&host, &spec, &tour);
}


#[test]
fn the_builtin_policy_drives_the_ur3e_and_shots_stay_reachable() {
    let host = HostScene::load("builtin:room", &SceneOptions::default()).unwrap();
    let spec = ur3e([2.6, 0.8, 2.5], 0.0);
    // The built-in policy was trained without a rig: the steps the arm cannot take are
    // refused and repaired, like steps into geometry.
    let planned = host.tour(&TourSpec { seed: 3, frames_between: 6, rig: Some(spec.clone()), ..TourSpec::default() }).unwrap();
    assert!(planned.policy.is_some(), "builtin:room rolls out its policy");
    assert_rig_tour(&host, &spec, &planned.tour);
    // Shots: every one a view the arm reaches, level, with its links clear.
    let rig = spec.load().unwrap();
    let constraint = RigConstraint::new(rig.clone(), RigConstraintOptions::default());
    let shots = host.shots(&ShotSpec { k: 3, samples: 48, generations: 2, rig: Some(spec), ..ShotSpec::default() }).unwrap();
    assert!(!shots.is_empty());
    for shot in &shots {
        let (pose, q) = constraint.solve(&shot.pose, None).unwrap_or_else(|e| panic!("{shot:?}: {e:?}"));
        assert_eq!(pose, shot.pose);
        assert!(constraint.check_joints(host.stage().collision(), &q).is_ok());
        assert!((shot.pose.position - Vec3::new(2.6, 0.8 + 0.152, 2.5)).length() < 0.75, "{shot:?} is beyond the arm's reach");
    }
}

#[test]
fn a_rig_that_reaches_nothing_or_cannot_be_read_is_refused_by_name() {
    let host = HostScene::load("builtin:room", &SceneOptions::default()).unwrap();
    let quick = |rig: RigSpec| host.tour(&TourSpec { policy: PolicyChoice::Planner, popsize: 4, generations: 1, start_candidates: 2, rig: Some(rig), ..TourSpec::default() }).map(|t| t.tour);
    // Standing under the floor: no camera pose of the arm is in the room.
    let e = quick(ur3e([2.6, -3.0, 2.5], 0.0)).unwrap_err().to_string();
    assert!(e.contains("rig \"ur3e\"") && e.contains("reaches no valid camera pose"), "{e}");
    let e = quick(RigSpec::new(own("absent.urdf"))).unwrap_err().to_string();
    assert!(e.contains("absent.urdf") && e.starts_with("rig:"), "{e}");
    let e = quick(RigSpec { base_position: [f32::NAN, 0.0, 0.0], ..ur3e([0.0; 3], 0.0) }).unwrap_err().to_string();
    assert!(e.contains("rig_base") && e.contains("not finite"), "{e}");
    let e = quick(RigSpec { camera_link: Some("lens".into()), ..ur3e([2.6, 0.8, 2.5], 0.0) }).unwrap_err().to_string();
    assert!(e.contains("\"lens\" is not a link"), "{e}");
}

/// The 8 corners and 12 outward triangles of the box `lo`..`hi`.
fn box_mesh(lo: Vec3, hi: Vec3) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let corners = (0..8).map(|i| Vec3::new(if i & 1 == 0 { lo.x } else { hi.x }, if i & 2 == 0 { lo.y } else { hi.y }, if i & 4 == 0 { lo.z } else { hi.z })).collect();
    let quads = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]];
    (corners, quads.iter().flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]).collect())
}

fn binary_stl((corners, triangles): &(Vec<Vec3>, Vec<[u32; 3]>)) -> Vec<u8> {
    let mut out = vec![0u8; 80];
    out.extend((triangles.len() as u32).to_le_bytes());
    for t in triangles {
        out.extend([0f32; 3].iter().flat_map(|v| v.to_le_bytes()));
        out.extend(t.iter().flat_map(|&i| corners[i as usize].to_array()).flat_map(f32::to_le_bytes));
        out.extend([0u8; 2]);
    }
    out
}

fn obj((corners, triangles): &(Vec<Vec3>, Vec<[u32; 3]>)) -> String {
    let v: String = corners.iter().map(|p| format!("v {} {} {}\n", p.x, p.y, p.z)).collect();
    let f: String = triangles.iter().map(|t| format!("f {} {} {}\n", t[0] + 1, t[1] + 1, t[2] + 1)).collect();
    format!("o column\n{v}{f}")
}

/// A COLLADA file of one box, in centimeters with +Z up, under a node that moves it
/// by `offset_cm`.
fn dae_z_up_cm((corners, triangles): &(Vec<Vec3>, Vec<[u32; 3]>), offset_cm: Vec3) -> String {
    let floats: Vec<String> = corners.iter().flat_map(|p| p.to_array()).map(|v| v.to_string()).collect();
    let p: Vec<String> = triangles.iter().flatten().map(u32::to_string).collect();
    format!(
        r##"<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <asset><unit name="centimeter" meter="0.01"/><up_axis>Z_UP</up_axis></asset>
  <library_geometries>
    <geometry id="head-mesh" name="head">
      <mesh>
        <source id="head-positions">
          <float_array id="head-positions-array" count="{}">{}</float_array>
          <technique_common><accessor source="#head-positions-array" count="8" stride="3"><param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/></accessor></technique_common>
        </source>
        <vertices id="head-vertices"><input semantic="POSITION" source="#head-positions"/></vertices>
        <triangles count="{}"><input semantic="VERTEX" source="#head-vertices" offset="0"/><p>{}</p></triangles>
      </mesh>
    </geometry>
  </library_geometries>
  <library_visual_scenes>
    <visual_scene id="scene">
      <node id="head" name="head"><translate>{} {} {}</translate><instance_geometry url="#head-mesh"/></node>
    </visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#scene"/></scene>
</COLLADA>
"##,
        floats.len(),
        floats.join(" "),
        triangles.len(),
        p.join(" "),
        offset_cm.x,
        offset_cm.y,
        offset_cm.z
    )
}

/// The crane with three of its collision shapes as mesh files of the same size: the dolly
/// a binary STL, the column an OBJ, the camera head a COLLADA file in centimeters with +Z
/// up. Its link boxes are the meshes' extents in meters (in the link's +Z-up frame, and
/// in the +Y-up world once the rig stands there), and it tours builtin:apartment with
/// every check of the crane made of boxes.
#[test]
fn a_crane_with_stl_obj_and_dae_link_meshes_tours_within_its_limits() {
    let dir = std::env::temp_dir().join(format!("gait-rig-meshes-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join("dolly.stl"), binary_stl(&box_mesh(Vec3::new(-0.25, -0.25, 0.0), Vec3::new(0.25, 0.25, 0.2)))).unwrap();
    std::fs::write(dir.join("column.obj"), obj(&box_mesh(Vec3::new(-0.06, -0.06, 0.0), Vec3::new(0.06, 0.06, 1.0)))).unwrap();
    // 16 x 9 x 8 cm centred on the origin, moved 5 cm forward by its node.
    std::fs::write(dir.join("head.dae"), dae_z_up_cm(&box_mesh(Vec3::new(-8.0, -4.5, -4.0), Vec3::new(8.0, 4.5, 4.0)), Vec3::new(5.0, 0.0, 0.0))).unwrap();
    let urdf = std::fs::read_to_string(own("crane.urdf")).unwrap();
    let mesh = |file: &str| format!(r#"<origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><mesh filename="{file}"/></geometry>"#);
    let urdf = urdf
        .replacen("<origin xyz=\"0 0 0.1\" rpy=\"0 0 0\"/>\n      <geometry><box size=\"0.5 0.5 0.2\"/></geometry>", &mesh("dolly.stl"), 1)
        .replacen("<origin xyz=\"0 0 0.5\" rpy=\"0 0 0\"/>\n      <geometry><cylinder radius=\"0.06\" length=\"1.0\"/></geometry>", &mesh("column.obj"), 1)
        .replacen("<origin xyz=\"0.05 0 0\" rpy=\"0 0 0\"/>\n      <geometry><box size=\"0.16 0.09 0.08\"/></geometry>", &mesh("head.dae"), 1);
    assert_eq!(urdf.matches("<mesh filename").count(), 3, "the crane's shapes were replaced");
    std::fs::write(dir.join("crane_meshes.urdf"), urdf).unwrap();

    let spec = RigSpec { base_position: [1.0, 0.0, 1.5], ..RigSpec::new(dir.join("crane_meshes.urdf")) };
    let rig = spec.load().unwrap_or_else(|e| panic!("{e}"));
    let q0 = vec![0.0; rig.dof_count()];
    let world = rig.link_transforms(&q0);
    let expected = [
        ("dolly_link", Vec3::new(-0.25, -0.25, 0.0), Vec3::new(0.25, 0.25, 0.2)),
        ("column_link", Vec3::new(-0.06, -0.06, 0.0), Vec3::new(0.06, 0.06, 1.0)),
        ("head_tilt_link", Vec3::new(-0.03, -0.045, -0.04), Vec3::new(0.13, 0.045, 0.04)),
    ];
    for (name, lo, hi) in expected {
        let i = rig.links.iter().position(|l| l.name == name).unwrap();
        let [LinkShape::Mesh { origin, positions, .. }] = &rig.links[i].shapes[..] else { panic!("{name}: {:?}", rig.links[i].shapes) };
        let local: Vec<Vec3> = positions.iter().map(|&p| origin.transform_point3(p)).collect();
        let (min, max) = local.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), &p| (a.min(p), b.max(p)));
        assert!((min - lo).abs().max_element() < 1e-5 && (max - hi).abs().max_element() < 1e-5, "{name}: {min} .. {max} in the link frame, expected {lo} .. {hi}");
        // In the world, +Y up: the link's +Z extent is the world's height.
        let (wmin, wmax) = local.iter().map(|&p| world[i].transform_point3(p)).fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(a, b), p| (a.min(p), b.max(p)));
        assert!(((wmax.y - wmin.y) - (hi.z - lo.z)).abs() < 1e-4, "{name}: world height {} .. {}", wmin.y, wmax.y);
    }
    let host = HostScene::load("builtin:apartment", &SceneOptions::default()).unwrap();
    let tour = rig_tour(&host, &spec, 2);
    assert_rig_tour(&host, &spec, &tour);
    std::fs::remove_dir_all(&dir).ok();
}

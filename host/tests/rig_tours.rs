//! Rig-constrained tours and shots (docs/architecture.md § Rigs): the UR3e arm with the
//! RealSense D415 on its flange (the real files under `../shared/rigs`) on builtin:room,
//! and our crane (`tests/data/rigs`) on builtin:apartment. Every frame's joints within
//! their limits, every joint speed within its limit, no link inside geometry, every
//! exported camera pose the one the rig's forward kinematics gives.

use std::path::{Path, PathBuf};

use gait_host::prelude::*;
use gait_runtime::plan::RigTrack;
use gait_runtime::rig::{Rig, RigConstraint, RigConstraintOptions};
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

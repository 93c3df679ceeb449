//! Levels of detail against full detail on fixed views of the living room (35,447
//! triangles) at the observation size: fewer triangles drawn, pixels within stated
//! bounds (docs/architecture.md § Rendering).

use gait_runtime::render::{Outputs, RenderSettings, Renderer, Views, DEFAULT_OBSERVATION_LOD_ERROR_PX};
use gait_runtime::{Pose5, Scene};
use glam::Vec3;

const LIVING_ROOM: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../../shared/scenes/living-room/furnished_living_room.gltf");

/// 48 views from a 4 × 3 grid of eye points at 1.2 m and 1.7 m inside the camera box,
/// four headings each, pitched 15° down.
fn fixed_poses(scene: &Scene) -> Vec<Pose5> {
    let domain = scene.camera_domain();
    let mut poses = Vec::new();
    for i in 0..4 {
        for j in 0..3 {
            let x = domain.min.x + (i as f32 + 0.5) / 4.0 * (domain.max.x - domain.min.x);
            let z = domain.min.z + (j as f32 + 0.5) / 3.0 * (domain.max.z - domain.min.z);
            let y = if (i + j) % 2 == 0 { 1.2 } else { 1.7 };
            for k in 0..4 {
                poses.push(Pose5::new(Vec3::new(x, y, z), (k as f32 * 90.0 + i as f32 * 20.0).to_radians(), -15f32.to_radians()));
            }
        }
    }
    poses
}

fn render(renderer: &Renderer, poses: &[Pose5], size: u32, lod_error_px: f32) -> (Views, usize) {
    let settings = RenderSettings { lod_error_px, ..RenderSettings::square(size, Outputs::ALL) };
    let mut views = Views::default();
    let timings = renderer.render_into(poses, &settings, &mut views).expect("renders");
    (views, timings.triangles)
}

/// Differences of `lod` against `full`: mean absolute difference per color channel
/// (0–255), the fraction of pixels with a channel off by more than 32, the fraction with
/// another instance id, and the fraction whose depth differs by more than 2 % where ids
/// agree (a mesh seen through a gap in itself at full detail).
fn differences(full: &Views, lod: &Views) -> (f64, f64, f64, f64) {
    let channel_sum: u64 = full.rgb.iter().zip(&lod.rgb).map(|(a, b)| a.abs_diff(*b) as u64).sum();
    let pixels = full.ids.len();
    let far_off = full.rgb.chunks_exact(3).zip(lod.rgb.chunks_exact(3)).filter(|(a, b)| a.iter().zip(b.iter()).any(|(x, y)| x.abs_diff(*y) > 32)).count();
    let other_id = full.ids.iter().zip(&lod.ids).filter(|(a, b)| a != b).count();
    let depth_off = full.ids.iter().zip(&lod.ids).zip(full.depth.iter().zip(&lod.depth)).filter(|((a, b), (d, e))| a == b && d.is_finite() && (*d - *e).abs() > 0.02 * *d).count();
    (channel_sum as f64 / full.rgb.len() as f64, far_off as f64 / pixels as f64, other_id as f64 / pixels as f64, depth_off as f64 / pixels as f64)
}

#[test]
fn levels_of_detail_draw_fewer_triangles_and_keep_the_pixels() {
    let scene = gait_importers::load_scene(LIVING_ROOM).expect("living room loads");
    let renderer = Renderer::new(&scene).expect("uploads");
    let poses = fixed_poses(&scene);
    for bad in [-0.5, f32::NAN, f32::INFINITY] {
        let settings = RenderSettings { lod_error_px: bad, ..RenderSettings::square(16, Outputs::COLOR) };
        let e = renderer.render(&poses[..1], &settings).expect_err("refused");
        assert!(e.to_string().contains("lod_error_px") && e.to_string().contains("finite number of pixels >= 0"), "{e}");
    }
    for size in [84, 240] {
        let (full, full_triangles) = render(&renderer, &poses, size, 0.0);
        let (lod, lod_triangles) = render(&renderer, &poses, size, DEFAULT_OBSERVATION_LOD_ERROR_PX);
        let (mean, far_off, other_id, depth) = differences(&full, &lod);
        eprintln!("{size}×{size}: {full_triangles} → {lod_triangles} triangles, mean channel difference {mean:.3}, {:.2} % pixels off by > 32, {:.2} % other id, {:.2} % depth off by > 2 %", far_off * 100.0, other_id * 100.0, depth * 100.0);
        assert!(lod_triangles < full_triangles, "{lod_triangles} vs {full_triangles}");
        assert!(mean < 1.0, "mean channel difference {mean}");
        assert!(far_off < 0.01, "{far_off}");
        assert!(other_id < 0.01, "{other_id}");
        assert!(depth < 0.01, "{depth}");
        // Full detail is the same bytes as always.
        assert_eq!(full, renderer.render(&poses, &RenderSettings::square(size, Outputs::ALL)).expect("renders"));
    }
    // The switch: an error bound of 0 is full detail, bit for bit.
    let (a, _) = render(&renderer, &poses[..4], 84, 0.0);
    let (b, _) = render(&renderer, &poses[..4], 84, 0.0);
    assert_eq!(a, b);
}

/// The shipped policy (trained on full-detail observations) acts on the living room from
/// 48 sampled starts: its actions on 0.5 px level-of-detail observations stay close to
/// those on full-detail ones. The judge's views are full detail, so scores do not change.
#[test]
fn the_shipped_policy_acts_alike_on_level_of_detail_observations() {
    use gait_runtime::env::{EnvConfig, EnvScene, ResetOptions, TourEnv};
    use std::sync::Arc;
    let scene = gait_importers::load_scene(LIVING_ROOM).expect("living room loads");
    let mut policy = gait_runtime::Policy::open(std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../policies/builtin-room"))).expect("the shipped policy");
    policy.set_allow_any_scene(true);
    let config = policy.tour_config(&EnvConfig { aesthetic_size: 32, ..EnvConfig::default() }, &gait_runtime::policy::SceneIdentity::of(&scene).expect("identity")).expect("fits");
    assert_eq!(config.observation_lod_error_px, DEFAULT_OBSERVATION_LOD_ERROR_PX);
    let stage = Arc::new(EnvScene::new(&scene, &config, None).expect("stage"));
    let mut lod = TourEnv::with_scene(stage.clone(), config.clone()).expect("env");
    let mut full = TourEnv::with_scene(stage.clone(), EnvConfig { observation_lod_error_px: 0.0, ..config.clone() }).expect("env");
    let (mut sum, mut max, mut n, mut differing) = (0.0f32, 0.0f32, 0, 0);
    for seed in 0..48u64 {
        let Some(start) = stage.collision().sample_start_pose(seed) else { continue };
        let options = || ResetOptions { start: Some(start), seed: Some(seed), ..Default::default() };
        let (a, b) = (lod.reset(options()).expect("reset"), full.reset(options()).expect("reset"));
        differing += usize::from(a.image != b.image);
        let (x, y) = (policy.act(&[a]).expect("acts")[0], policy.act(&[b]).expect("acts")[0]);
        for (p, q) in x.iter().zip(&y) {
            sum += (p - q).abs();
            max = max.max((p - q).abs());
            n += 1;
        }
    }
    let mean = sum / n as f32;
    eprintln!("{} starts, {differing} observations differ; action components (in [-1, 1]) differ by {mean:.4} on average, {max:.4} at most", n / 5);
    assert!(n >= 5 * 40, "{n}");
    assert!(differing > 0, "level of detail changed no observation");
    assert!(mean < 0.02 && max < 0.2, "mean {mean}, max {max}");
}

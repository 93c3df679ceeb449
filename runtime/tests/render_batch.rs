//! Batches, determinism, output selection, caching and errors.

mod render_support;

use gait_runtime::render::{Camera, Outputs, RenderError, RenderSettings, Renderer, RendererOptions};
use gait_runtime::Pose5;
use glam::Vec3;
use render_support::*;

/// Deterministic poses spread inside the room.
fn poses(n: usize) -> Vec<Pose5> {
    (0..n)
        .map(|i| {
            let t = i as f32;
            Pose5::new(Vec3::new((t * 0.71).sin() * 2.5, 0.4 + (t * 0.37).cos().abs() * 2.2, (t * 1.3).cos() * 2.5), t * 0.9, (t * 0.53).sin() * 0.8)
        })
        .collect()
}

#[test]
fn a_batch_equals_its_views_rendered_one_by_one() {
    let r = Renderer::new(&many_meshes()).unwrap();
    let s = RenderSettings { width: 40, height: 30, ..RenderSettings::square(1, Outputs::ALL) };
    let ps = poses(24);
    let batch = r.render(&ps, &s).unwrap();
    assert_eq!(batch.count, 24);
    for (i, p) in ps.iter().enumerate() {
        let one = r.render(&[*p], &s).unwrap();
        assert_eq!(one.rgb_of(0), batch.rgb_of(i), "rgb of view {i}");
        assert_eq!(one.ids_of(0), batch.ids_of(i), "ids of view {i}");
        let (a, b) = (one.depth_of(0).unwrap(), batch.depth_of(i).unwrap());
        assert!(a.iter().zip(b).all(|(x, y)| x.to_bits() == y.to_bits()), "depth of view {i}");
    }
    // Views differ from each other (the poses are not degenerate).
    assert_ne!(batch.rgb_of(0), batch.rgb_of(1));
}

#[test]
fn splitting_a_batch_between_devices_gives_the_same_bytes() {
    let scene = many_meshes();
    let on = |devices| Renderer::with_options(&scene, RendererOptions { devices: Some(devices), ..Default::default() }).unwrap();
    let one = on(1);
    assert_eq!(one.device_count(), 1);
    let s = RenderSettings { width: 36, height: 28, ..RenderSettings::square(1, Outputs::ALL) };
    // 7 views over 3 devices: parts of 3, 3 and 1; also fewer views than devices.
    for n in [7, 2] {
        let ps = poses(n);
        let reference = one.render(&ps, &s).unwrap();
        let three = on(3);
        // A CPU adapter opens the 3 devices; a GPU may offer fewer.
        assert!((1..=3).contains(&three.device_count()));
        let mut split = three.render(&ps, &s).unwrap();
        assert_eq!(split, reference, "{n} views on {} devices", three.device_count());
        // Reused buffers, then another output set and size on the same devices.
        three.render_into(&ps, &RenderSettings::square(16, Outputs::COLOR), &mut split).unwrap();
        assert_eq!(split, one.render(&ps, &RenderSettings::square(16, Outputs::COLOR)).unwrap());
        // Back to the first size: its kept targets, not stale contents.
        three.render_into(&ps, &s, &mut split).unwrap();
        assert_eq!(split, reference);
    }
}

#[test]
fn same_inputs_give_bit_identical_pixels() {
    let scene = many_meshes();
    let s = RenderSettings::square(84, Outputs::ALL);
    let ps = poses(16);
    let a = Renderer::new(&scene).unwrap().render(&ps, &s).unwrap();
    let r = Renderer::new(&scene).unwrap();
    let mut b = r.render(&poses(3), &RenderSettings::square(20, Outputs::COLOR)).unwrap();
    // Reusing the output buffers and renderer caches of an earlier, different call.
    r.render_into(&ps, &s, &mut b).unwrap();
    assert_eq!(a, b);
}

#[test]
fn outputs_are_optional_and_agree_with_a_full_render() {
    let r = Renderer::new(&colored_box()).unwrap();
    let ps = poses(5);
    let all = r.render(&ps, &RenderSettings::square(30, Outputs::ALL)).unwrap();
    let color = r.render(&ps, &RenderSettings::square(30, Outputs::COLOR)).unwrap();
    assert!(color.depth.is_empty() && color.ids.is_empty());
    assert_eq!(color.rgb, all.rgb);
    let ids = r.render(&ps, &RenderSettings::square(30, Outputs { color: false, depth: false, ids: true })).unwrap();
    assert_eq!(ids.ids, all.ids);
    assert!(ids.rgb.is_empty());
    assert!(all.ids.iter().all(|&i| (1..=6).contains(&i)), "a closed room: every pixel hits a wall");
}

#[test]
fn large_batches_render_every_view() {
    let r = Renderer::new(&colored_box()).unwrap();
    let ps = poses(300);
    let v = r.render(&ps, &RenderSettings::square(12, Outputs { color: false, depth: true, ids: false })).unwrap();
    assert_eq!(v.depth.len(), 300 * 144);
    assert!(v.depth.iter().all(|d| d.is_finite() && *d > 0.0 && *d < 9.0));
}

#[test]
fn bad_requests_are_errors_not_panics() {
    let r = Renderer::new(&colored_box()).unwrap();
    let p = [Pose5::new(Vec3::new(0.0, 1.0, 0.0), 0.0, 0.0)];
    assert!(matches!(r.render(&p, &RenderSettings::square(0, Outputs::ALL)), Err(RenderError::InvalidSize { .. })));
    assert!(matches!(r.render(&p, &RenderSettings::square(1_000_000, Outputs::ALL)), Err(RenderError::InvalidSize { .. })));
    let none = Outputs { color: false, depth: false, ids: false };
    assert_eq!(r.render(&p, &RenderSettings::square(8, none)), Err(RenderError::NoOutputs));
    let bad = Pose5 { position: Vec3::new(f32::NAN, 0.0, 0.0), yaw: 0.0, pitch: 0.0 };
    assert!(matches!(r.render(&[p[0], bad], &RenderSettings::square(8, Outputs::ALL)), Err(RenderError::NonFinitePose { index: 1, .. })));
    let wide = RenderSettings { camera: Camera { vertical_fov: 4.0 }, ..RenderSettings::square(8, Outputs::ALL) };
    assert!(matches!(r.render(&p, &wide), Err(RenderError::InvalidFov(_))));
    let empty = r.render(&[], &RenderSettings::square(8, Outputs::ALL)).unwrap();
    assert_eq!(empty.count, 0);
    let mut broken = colored_box();
    broken.meshes[0].indices[0] = 99;
    assert!(matches!(Renderer::new(&broken), Err(RenderError::Scene(_))));
}

#[test]
fn renderer_can_be_shared_between_threads() {
    let r = std::sync::Arc::new(Renderer::new(&colored_box()).unwrap());
    let s = RenderSettings::square(16, Outputs::ALL);
    let expected = r.render(&poses(4), &s).unwrap();
    let handles: Vec<_> = (0..2).map(|_| {
        let r = r.clone();
        std::thread::spawn(move || r.render(&poses(4), &s).unwrap())
    }).collect();
    for h in handles {
        assert_eq!(h.join().unwrap(), expected);
    }
}

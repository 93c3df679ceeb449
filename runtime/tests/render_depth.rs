//! Linear depth, sRGB output, textures and back-face handling.

mod render_support;

use gait_runtime::render::{Outputs, RenderSettings, Renderer};
use gait_runtime::scene::Material;
use gait_runtime::Pose5;
use glam::Vec3;
use render_support::*;

#[test]
fn depth_of_a_plane_at_known_distance_is_right_to_a_millimeter() {
    for distance in [0.5f32, 2.5, 7.25] {
        let r = Renderer::new(&plane_at(distance)).unwrap();
        let s = RenderSettings { width: 48, height: 40, ..RenderSettings::square(1, Outputs { color: false, depth: true, ids: false }) };
        // Camera at the origin looking along -Z: every pixel's axial depth equals the distance.
        let v = r.render(&[Pose5::new(Vec3::ZERO, 0.0, 0.0)], &s).unwrap();
        assert!(v.rgb.is_empty() && v.ids.is_empty());
        for (i, d) in v.depth_of(0).unwrap().iter().enumerate() {
            assert!((d - distance).abs() < 1e-3, "pixel {i}: depth {d} for a plane at {distance}");
        }
        // Moving the camera 0.2 m towards the plane shortens the depth by 0.2 m.
        let v = r.render(&[Pose5::new(Vec3::new(0.3, -0.1, -0.2), 0.0, 0.0)], &s).unwrap();
        for d in v.depth_of(0).unwrap() {
            assert!((d - (distance - 0.2)).abs() < 1e-3, "depth {d}");
        }
    }
}

#[test]
fn pixels_that_see_nothing_have_infinite_depth_and_id_zero() {
    let r = Renderer::new(&plane_at(2.0)).unwrap();
    let s = RenderSettings::square(16, Outputs::ALL);
    let v = r.render(&[Pose5::new(Vec3::ZERO, std::f32::consts::PI, 0.0)], &s).unwrap();
    assert!(v.depth.iter().all(|d| d.is_infinite()));
    assert!(v.ids.iter().all(|&i| i == 0));
    assert!(v.rgb.iter().all(|&c| c == 0));
}

#[test]
fn emissive_color_is_written_srgb_encoded() {
    let mut s = empty_scene("emissive");
    let mat = Material { base_color: [0.0, 0.0, 0.0, 1.0], emissive: [0.5, 0.2140, 0.0], ..Material::default() };
    s.meshes.push(quad("lamp", 1, Vec3::new(-5.0, -5.0, -2.0), Vec3::X * 10.0, Vec3::Y * 10.0, mat));
    let r = Renderer::new(&s).unwrap();
    let v = r.render(&[Pose5::new(Vec3::ZERO, 0.0, 0.0)], &RenderSettings::square(8, Outputs::COLOR)).unwrap();
    let px = &v.rgb_of(0).unwrap()[..3];
    // linear 0.5 → sRGB 188, linear 0.214 → sRGB 128
    assert!(px[0].abs_diff(188) <= 1 && px[1].abs_diff(128) <= 1 && px[2] == 0, "{px:?}");
}

#[test]
fn base_color_textures_are_sampled_with_the_mesh_uvs() {
    let r = Renderer::new(&textured_quad()).unwrap();
    // The 2 m quad at 2 m fills the central half of a 60° view.
    let v = r.render(&[Pose5::new(Vec3::ZERO, 0.0, 0.0)], &RenderSettings::square(64, Outputs::COLOR)).unwrap();
    let rgb = v.rgb_of(0).unwrap();
    let at = |x: usize, y: usize| &rgb[(y * 64 + x) * 3..(y * 64 + x) * 3 + 3];
    let left = at(16, 32);
    let right = at(48, 32);
    assert!(left[0] > 2 * left[1], "left half red: {left:?}");
    assert!(right[1] > 2 * right[0], "right half green: {right:?}");
}

#[test]
fn back_faces_follow_the_materials_double_sidedness() {
    for double_sided in [false, true] {
        let mut s = empty_scene("backface");
        let mat = Material { double_sided, ..Material::from_color([0.6, 0.6, 0.6]) };
        // Front face looks along +Z; the camera behind it (at z = -4) looks along +Z.
        s.meshes.push(quad("card", 7, Vec3::new(-5.0, -5.0, -2.0), Vec3::X * 10.0, Vec3::Y * 10.0, mat));
        let r = Renderer::new(&s).unwrap();
        let set = RenderSettings::square(8, Outputs::ALL);
        let front = r.render(&[Pose5::new(Vec3::ZERO, 0.0, 0.0)], &set).unwrap();
        assert!(front.ids.iter().all(|&i| i == 7));
        let back = r.render(&[Pose5::new(Vec3::new(0.0, 0.0, -4.0), std::f32::consts::PI, 0.0)], &set).unwrap();
        if double_sided {
            assert!(back.ids.iter().all(|&i| i == 7), "double-sided back face is drawn");
            assert!((back.depth_of(0).unwrap()[27] - 2.0).abs() < 1e-3);
            // Lit as seen: the back face of a double-sided card is not black.
            assert!(back.rgb.iter().any(|&c| c > 40));
        } else {
            assert!(back.ids.iter().all(|&i| i == 0), "single-sided back face is culled");
        }
    }
}

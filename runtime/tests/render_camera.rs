//! Pose5 → image: the colored-walls room proves the view convention of
//! docs/architecture.md § Conventions.

mod render_support;

use gait_runtime::render::{Outputs, RenderSettings, Renderer};
use gait_runtime::Pose5;
use glam::Vec3;
use render_support::*;

fn center_id(r: &Renderer, pose: Pose5) -> (u32, [u8; 3]) {
    let s = RenderSettings::square(33, Outputs::ALL);
    let v = r.render(&[pose], &s).unwrap();
    let c = 16 * 33 + 16;
    let rgb = v.rgb_of(0).unwrap();
    (v.ids_of(0).unwrap()[c], [rgb[c * 3], rgb[c * 3 + 1], rgb[c * 3 + 2]])
}

#[test]
fn yaw_and_pitch_look_where_design_says() {
    let r = Renderer::new(&colored_box()).unwrap();
    let eye = Vec3::new(0.0, 1.5, 0.0);
    let deg = |d: f32| d.to_radians();
    let cases = [
        (0.0, 0.0, NEG_Z, "yaw 0 sees the -Z wall"),
        (90.0, 0.0, NEG_X, "yaw +90 sees the -X wall"),
        (-90.0, 0.0, POS_X, "yaw -90 sees the +X wall"),
        (180.0, 0.0, POS_Z, "yaw 180 sees the +Z wall"),
        (0.0, 89.0, CEILING, "pitch +89 sees the ceiling"),
        (0.0, -89.0, FLOOR, "pitch -89 sees the floor"),
    ];
    for (yaw, pitch, (id, color), what) in cases {
        let (got, rgb) = center_id(&r, Pose5::new(eye, deg(yaw), deg(pitch)));
        assert_eq!(got, id, "{what}");
        // The dominant channel of the wall's color is the dominant channel of the pixel.
        let argmax = |c: [f32; 3]| (0..3).max_by(|&a, &b| c[a].total_cmp(&c[b])).unwrap();
        if color.iter().filter(|&&c| c > 0.5).count() == 1 {
            assert_eq!(argmax(rgb.map(|v| v as f32)), argmax(color), "{what}: pixel {rgb:?}");
        }
    }
}

#[test]
fn image_rows_go_top_to_bottom_and_columns_left_to_right() {
    let r = Renderer::new(&colored_box()).unwrap();
    // Looking at the -Z wall from near the +Z wall, slightly down: the top row sees the
    // wall or ceiling, the bottom row the floor.
    let s = RenderSettings::square(64, Outputs::ALL);
    let v = r.render(&[Pose5::new(Vec3::new(0.0, 1.5, 2.5), 0.0, -0.5)], &s).unwrap();
    let ids = v.ids_of(0).unwrap();
    assert_eq!(ids[63 * 64 + 32], FLOOR.0, "bottom row sees the floor");
    assert_ne!(ids[32], FLOOR.0, "top row does not see the floor");
    // Turning 45° left puts the -X wall on the left edge and the -Z wall on the right.
    let v = r.render(&[Pose5::new(Vec3::new(0.0, 1.5, 0.0), 45f32.to_radians(), 0.0)], &s).unwrap();
    let ids = v.ids_of(0).unwrap();
    assert_eq!(ids[32 * 64], NEG_X.0, "left edge");
    assert_eq!(ids[32 * 64 + 63], NEG_Z.0, "right edge");
}

#[test]
fn wide_images_keep_the_vertical_field_of_view() {
    let r = Renderer::new(&colored_box()).unwrap();
    let s = RenderSettings { width: 96, height: 32, ..RenderSettings::square(1, Outputs::ALL) };
    let v = r.render(&[Pose5::new(Vec3::new(0.0, 1.5, 0.0), 0.0, 0.0)], &s).unwrap();
    assert_eq!(v.rgb.len(), 96 * 32 * 3);
    let depth = v.depth_of(0).unwrap();
    // Center column at the vertical center sees the -Z wall 3 m away.
    assert!((depth[16 * 96 + 48] - 3.0).abs() < 1e-3);
    // The horizontal FOV of a 3:1 image at 60° vertical is 120°: the edges see side walls.
    let ids = v.ids_of(0).unwrap();
    assert_eq!(ids[16 * 96], NEG_X.0);
    assert_eq!(ids[16 * 96 + 95], POS_X.0);
}

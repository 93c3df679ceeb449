//! `gait render`: one view of a scene to PNG (color, and optionally depth and ids).

use std::path::{Path, PathBuf};

use anyhow::{bail, Context};
use clap::Args;
use gait_runtime::render::{depth_to_gray, ids_to_false_color, Outputs, RenderSettings, Renderer};
use gait_runtime::Pose5;

/// Arguments of `gait render`.
#[derive(Args)]
pub struct RenderArgs {
    /// Scene: a .gltf/.glb/.usd[a|c|z] path or `builtin:NAME[?seed=N]`.
    #[arg(long)]
    scene: String,
    #[command(flatten)]
    load: crate::scene::LoadArgs,
    /// Camera pose `x,y,z,yaw,pitch`: position in meters, yaw and pitch in DEGREES
    /// (yaw 0 looks along -Z, +90 looks along -X; pitch > 0 looks up, within ±89).
    /// Default: the scene's first start pose, else the center of its camera domain.
    #[arg(long, allow_hyphen_values = true)]
    pose: Option<String>,
    /// Image side in pixels (square), unless --width/--height are given.
    #[arg(long, default_value_t = 240)]
    size: u32,
    /// Image width in pixels (overrides --size).
    #[arg(long)]
    width: Option<u32>,
    /// Image height in pixels (overrides --size).
    #[arg(long)]
    height: Option<u32>,
    /// Vertical field of view in degrees.
    #[arg(long, default_value_t = 60.0)]
    fov: f32,
    /// Output PNG (sRGB color).
    #[arg(long, default_value = "view.png")]
    out: PathBuf,
    /// Also write the linear depth as a gray PNG (white near, black at the farthest hit).
    #[arg(long)]
    depth: Option<PathBuf>,
    /// Also write the instance ids as a false-color PNG (black: nothing hit).
    #[arg(long)]
    ids: Option<PathBuf>,
}

/// Parses `x,y,z,yaw,pitch` (meters, degrees) into a pose (radians).
pub fn parse_pose_degrees(text: &str) -> anyhow::Result<Pose5> {
    parse_pose_option("--pose", text)
}

/// [`parse_pose_degrees`] for the option named `flag` (named in the error messages).
pub fn parse_pose_option(flag: &'static str, text: &str) -> anyhow::Result<Pose5> {
    let parts: Vec<&str> = text.split(',').map(str::trim).collect();
    if parts.len() != 5 {
        bail!("{flag} {text:?}: expected 5 comma-separated numbers x,y,z,yaw,pitch (meters, degrees)");
    }
    let mut v = [0f32; 5];
    for (slot, p) in v.iter_mut().zip(&parts) {
        *slot = p.parse().with_context(|| format!("{flag} {text:?}: {p:?} is not a number"))?;
        if !slot.is_finite() {
            bail!("{flag} {text:?}: {p:?} is not finite");
        }
    }
    // The host layer's pose rule (finite, |pitch| ≤ 89°: refused, not clamped).
    Ok(gait_host::HostScene::pose_arg(flag, [v[0], v[1], v[2], v[3].to_radians(), v[4].to_radians()]).map_err(anyhow::Error::from)?)
}

/// Writes a PNG through a fresh temporary file and a rename, so a symlink at `path` is
/// replaced, not written through (docs/architecture.md § Hardening).
fn save_rgb(path: &Path, rgb: &[u8], w: u32, h: u32) -> anyhow::Result<()> {
    let image = image::RgbImage::from_raw(w, h, rgb.to_vec()).context("the renderer returned a short buffer")?;
    Ok(gait_runtime::export::write_png(path, &image)?)
}

pub fn run(args: RenderArgs) -> anyhow::Result<()> {
    let scene = crate::scene::load(&args.scene, &args.load, None)?;
    let pose = match &args.pose {
        Some(p) => parse_pose_degrees(p)?,
        None => scene.start_poses.first().copied().unwrap_or_else(|| Pose5::new(scene.camera_domain().center(), 0.0, 0.0)),
    };
    let renderer = Renderer::new(&scene).with_context(|| format!("cannot upload scene {}", args.scene))?;
    let outputs = Outputs { color: true, depth: args.depth.is_some(), ids: args.ids.is_some() };
    // The host layer's view rule (sides, field of view), as for every front end.
    let settings = RenderSettings { outputs, ..gait_host::HostScene::view_settings(args.width.unwrap_or(args.size), args.height.unwrap_or(args.size), args.fov.to_radians())? };
    let views = renderer.render(&[pose], &settings)?;
    let (w, h) = (views.width, views.height);
    save_rgb(&args.out, &views.rgb, w, h)?;
    if let Some(p) = &args.depth {
        save_rgb(p, &depth_to_gray(&views.depth, 0.0), w, h)?;
    }
    if let Some(p) = &args.ids {
        save_rgb(p, &ids_to_false_color(&views.ids), w, h)?;
    }
    let [x, y, z, yaw, pitch] = pose.to_array();
    println!("wrote {} ({w}x{h}) from pose {x:.3},{y:.3},{z:.3},{:.1},{:.1} (m, deg)", args.out.display(), yaw.to_degrees(), pitch.to_degrees());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn poses_are_parsed_in_degrees() {
        let p = parse_pose_degrees("1, 1.5,-2,90,-30").unwrap();
        assert_eq!(p.position, Vec3::new(1.0, 1.5, -2.0));
        assert!((p.yaw - std::f32::consts::FRAC_PI_2).abs() < 1e-6);
        assert!((p.pitch + std::f32::consts::FRAC_PI_6).abs() < 1e-6);
        assert!(parse_pose_degrees("1,2,3").is_err());
        assert!(parse_pose_degrees("1,2,3,x,0").is_err());
        assert!(parse_pose_degrees("1,2,3,inf,0").is_err());
        // Beyond ±89° pitch is refused, not clamped (the host layer's rule).
        assert!(parse_pose_degrees("1,2,3,0,95").is_err());
        assert!(parse_pose_degrees("1,2,3,0,89").is_ok());
    }
}

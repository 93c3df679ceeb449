//! `--rig` and its companions, shared by `gait tour` and `gait shots`: the command line's
//! spelling of [`RigSpec`] (docs/architecture.md § Rigs).

use std::path::PathBuf;

use anyhow::bail;
use clap::Args;
use gait_host::RigSpec;
use gait_importers::urdf::parse_package;

/// The rig that carries the camera.
#[derive(Args, Clone, Debug, Default)]
pub struct RigArgs {
    /// A URDF rig that carries the camera (a crane, an arm, a pan-tilt head): every pose
    /// is one it reaches with its links clear of the scene, tours move in joint space
    /// within its velocity limits (slowed down when they need it), and the export adds
    /// rig.json and rig.csv with the joints of every frame.
    #[arg(long)]
    rig: Option<PathBuf>,
    /// A URDF mounted on the rig's deepest link (a camera on an arm's flange); repeatable,
    /// each on the deepest link so far.
    #[arg(long, requires = "rig")]
    attach: Vec<PathBuf>,
    /// Where the rig stands: `x,y,z,yaw` in meters and DEGREES (+Y up; yaw 0 puts the
    /// rig's +X along the scene's +X, yaw > 0 turns it left). Default 0,0,0,0.
    #[arg(long, requires = "rig", allow_hyphen_values = true)]
    rig_base: Option<String>,
    /// The link that carries the camera. Default: a `*color_optical_frame`, else any
    /// `*_optical_frame`, else the deepest link.
    #[arg(long, requires = "rig")]
    camera_link: Option<String>,
    /// `NAME=FOLDER`: where `package://NAME/…` mesh URIs of the rig resolve; repeatable.
    #[arg(long = "package", requires = "rig", value_parser = parse_package)]
    packages: Vec<(String, PathBuf)>,
}

impl RigArgs {
    /// The arguments `gait bench ik` was given, as `--rig` would take them.
    pub fn for_bench(rig: &std::path::Path, attach: &[PathBuf], camera_link: Option<&str>, rig_base: &str) -> Self {
        Self { rig: Some(rig.to_path_buf()), attach: attach.to_vec(), rig_base: Some(rig_base.to_string()), camera_link: camera_link.map(str::to_string), packages: Vec::new() }
    }

    /// The rig asked for, if any.
    pub fn spec(&self) -> anyhow::Result<Option<RigSpec>> {
        let Some(urdf) = &self.rig else { return Ok(None) };
        let mut spec = RigSpec::new(urdf);
        spec.attach = self.attach.clone();
        spec.camera_link = self.camera_link.clone();
        spec.packages = self.packages.iter().cloned().collect();
        if let Some(text) = &self.rig_base {
            let values: Vec<f32> = text.split(',').map(|p| p.trim().parse::<f32>()).collect::<Result<_, _>>().map_err(|_| anyhow::anyhow!("--rig-base {text:?}: expected 4 comma-separated numbers x,y,z,yaw (meters, degrees)"))?;
            let [x, y, z, yaw] = values[..] else { bail!("--rig-base {text:?}: expected 4 comma-separated numbers x,y,z,yaw (meters, degrees)") };
            spec.base_position = [x, y, z];
            spec.base_yaw = yaw.to_radians();
        }
        Ok(Some(spec))
    }
}

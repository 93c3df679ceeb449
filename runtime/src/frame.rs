//! Coordinates a host or a file passes in, to the world frame: right-handed, +Y up,
//! meters (docs/architecture.md § Conventions). Every front end and importer converts
//! through [`SourceFrame::to_world`], so a scene authored Z-up in centimeters and its Y-up
//! meter twin land on the same world coordinates.

use std::str::FromStr;

use glam::{DMat4, DVec3, DVec4, Mat4};

/// The up axis of a source's coordinates.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum UpAxis {
    /// +Y up (glTF, Unity, Godot, Maya): kept as is.
    #[default]
    Y,
    /// +Z up (Unreal, Blender, 3ds Max, USD stages with `upAxis = "Z"`): rotated −90°
    /// about X, so (x, y, z) → (x, z, −y).
    Z,
}

impl FromStr for UpAxis {
    type Err = FrameError;

    /// `"Y"` or `"Z"`, either case.
    fn from_str(s: &str) -> Result<Self, FrameError> {
        match s {
            "Y" | "y" => Ok(Self::Y),
            "Z" | "z" => Ok(Self::Z),
            other => Err(FrameError::UpAxis(other.to_string())),
        }
    }
}

/// A bad source frame.
#[derive(Debug, thiserror::Error)]
pub enum FrameError {
    /// The up axis is not Y or Z.
    #[error("up axis {0:?} is not \"Y\" or \"Z\"")]
    UpAxis(String),
    /// The scale is zero, negative or not finite.
    #[error("meters per unit must be a positive finite number, got {0}")]
    Scale(f64),
}

/// The frame of a source's coordinates: its up axis and how many meters one unit is.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct SourceFrame {
    /// Which axis points up.
    pub up_axis: UpAxis,
    /// Meters per unit (Unreal and USD's default: 0.01).
    pub meters_per_unit: f64,
}

impl Default for SourceFrame {
    fn default() -> Self {
        Self::WORLD
    }
}

impl SourceFrame {
    /// The world frame itself: +Y up, meters.
    pub const WORLD: Self = Self { up_axis: UpAxis::Y, meters_per_unit: 1.0 };

    /// A checked frame.
    pub fn new(up_axis: UpAxis, meters_per_unit: f64) -> Result<Self, FrameError> {
        if !(meters_per_unit.is_finite() && meters_per_unit > 0.0) {
            return Err(FrameError::Scale(meters_per_unit));
        }
        Ok(Self { up_axis, meters_per_unit })
    }

    /// The matrix taking source coordinates to world coordinates: the scale, then for Z-up
    /// the exact axis permutation (x, y, z) → (x, z, −y) (no trigonometry, so no rounding
    /// beyond the scale's).
    pub fn to_world(&self) -> DMat4 {
        let scale = DMat4::from_scale(DVec3::splat(self.meters_per_unit));
        match self.up_axis {
            UpAxis::Y => scale,
            UpAxis::Z => DMat4::from_cols(DVec4::X, DVec4::NEG_Z, DVec4::Y, DVec4::W) * scale,
        }
    }

    /// [`SourceFrame::to_world`] in single precision, for mesh data.
    pub fn to_world_f32(&self) -> Mat4 {
        self.to_world().as_mat4()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn z_up_centimeters_map_to_y_up_meters() {
        let f = SourceFrame::new(UpAxis::Z, 0.01).unwrap();
        // 2 m along x, 3 m up (source z), 1 m along source y (world −z).
        let p = f.to_world_f32().transform_point3(Vec3::new(200.0, 100.0, 300.0));
        assert!((p - Vec3::new(2.0, 3.0, -1.0)).abs().max_element() < 1e-6, "{p}");
        assert_eq!(SourceFrame::WORLD.to_world(), DMat4::IDENTITY);
    }

    #[test]
    fn bad_frames_are_refused() {
        assert!(SourceFrame::new(UpAxis::Y, 0.0).is_err());
        assert!(SourceFrame::new(UpAxis::Y, f64::NAN).is_err());
        assert!("x".parse::<UpAxis>().unwrap_err().to_string().contains("\"x\""));
        assert_eq!("z".parse::<UpAxis>().unwrap(), UpAxis::Z);
    }
}

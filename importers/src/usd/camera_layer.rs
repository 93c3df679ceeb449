//! A tour as a USD layer: one `UsdGeom.Camera` whose `xformOp:transform` and
//! `focalLength` are time-sampled once per dense frame (151 samples at 30 fps for a
//! 16-keyframe tour), in a standalone `.usda` layer meant to be sublayered over the
//! scene's stage.
//!
//! The layer is written in the stage's own frame: for a Z-up stage the camera transform
//! is rotated back from the runtime's +Y-up world, and positions are divided by
//! `metersPerUnit`. Its `upAxis` and `metersPerUnit` say the same, so the layer also
//! opens correctly on its own. USD's convention for lens values (tenths of a scene unit)
//! is kept: a fixed 20.955 aperture and the focal length that gives the tour's vertical
//! field of view.

use std::fmt::Write;

use gait_runtime::plan::Tour;
use gait_runtime::render::DEFAULT_VERTICAL_FOV;
use gait_runtime::{Pose5, Subject};
use glam::{DMat4, DVec4};

use super::StageUnits;

/// USD's default horizontal aperture (35 mm film, in tenths of a scene unit); the
/// square views make the vertical aperture the same.
pub const APERTURE: f64 = 20.955;

/// Options of [`tour_camera_layer`].
#[derive(Clone, Debug, PartialEq)]
pub struct CameraLayerOptions {
    /// True for a Z-up stage.
    pub z_up: bool,
    /// The stage's `metersPerUnit`.
    pub meters_per_unit: f64,
    /// Name of the root Xform that holds the camera (a USD identifier). Default
    /// `GaitTour`.
    pub root_prim: String,
    /// Name of the camera prim. Default `Camera`.
    pub camera_prim: String,
    /// Vertical field of view in radians. Default 60°, the renderer's.
    pub vertical_fov: f32,
    /// Free text stored as the layer's `doc`.
    pub doc: String,
    /// Frame width / height: the horizontal aperture is this times the vertical one.
    /// Default 1 (the square views of tours).
    pub aspect: f32,
}

impl Default for CameraLayerOptions {
    fn default() -> Self {
        Self { z_up: false, meters_per_unit: 1.0, root_prim: "GaitTour".into(), camera_prim: "Camera".into(), vertical_fov: DEFAULT_VERTICAL_FOV, doc: String::new(), aspect: 1.0 }
    }
}

impl CameraLayerOptions {
    /// Options matching a stage's orientation and units.
    pub fn for_stage(units: &StageUnits) -> Self {
        Self { z_up: units.z_up, meters_per_unit: units.meters_per_unit, ..Self::default() }
    }
}

/// Why a camera layer could not be written.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum CameraLayerError {
    /// A prim name is not a USD identifier.
    #[error("{field} {name:?} is not a USD identifier (a letter or _, then letters, digits or _)")]
    BadPrimName {
        /// `root_prim` or `camera_prim`.
        field: &'static str,
        /// The name given.
        name: String,
    },
    /// An option is out of range.
    #[error("{field}: {cause}")]
    BadOption {
        /// The option.
        field: &'static str,
        /// What is wrong.
        cause: String,
    },
    /// The tour has no frames.
    #[error("the tour has no frames")]
    EmptyTour,
}

fn is_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_') && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// The camera-to-stage matrix of `pose`: the runtime's camera-to-world (+Y up, meters)
/// taken into the stage's axes and units.
pub fn stage_camera_matrix(pose: &Pose5, options: &CameraLayerOptions) -> DMat4 {
    let mut m = pose.camera_to_world().as_dmat4();
    if options.z_up {
        // The inverse of the importer's (x, y, z) -> (x, z, -y).
        let to_stage = DMat4::from_cols(DVec4::X, DVec4::Z, DVec4::NEG_Y, DVec4::W);
        m = to_stage * m;
    }
    m.w_axis.x /= options.meters_per_unit;
    m.w_axis.y /= options.meters_per_unit;
    m.w_axis.z /= options.meters_per_unit;
    m
}

/// Writes `tour`'s dense path as a `.usda` layer (text). Time codes are dense-frame
/// indices 0 … frames − 1 at `timeCodesPerSecond` = the tour's frame rate.
pub fn tour_camera_layer(tour: &Tour, options: &CameraLayerOptions) -> Result<String, CameraLayerError> {
    camera_layer(&tour.frames, tour.fps, options)
}

/// Writes a camera animation, one sample per pose at `fps` frames per second (30 where
/// `fps` is not a positive number), as a `.usda` layer.
pub fn camera_layer(frames: &[Pose5], fps: f32, options: &CameraLayerOptions) -> Result<String, CameraLayerError> {
    for (field, name) in [("root_prim", &options.root_prim), ("camera_prim", &options.camera_prim)] {
        if !is_identifier(name) {
            return Err(CameraLayerError::BadPrimName { field, name: name.clone() });
        }
    }
    if !(options.meters_per_unit.is_finite() && options.meters_per_unit > 0.0) {
        return Err(CameraLayerError::BadOption { field: "meters_per_unit", cause: format!("must be finite and > 0, got {}", options.meters_per_unit) });
    }
    let fov = options.vertical_fov as f64;
    if !(fov > 0.0 && fov < std::f64::consts::PI) {
        return Err(CameraLayerError::BadOption { field: "vertical_fov", cause: format!("must be in (0, pi) radians, got {fov}") });
    }
    if !(options.aspect.is_finite() && options.aspect > 0.0) {
        return Err(CameraLayerError::BadOption { field: "aspect", cause: format!("must be finite and > 0, got {}", options.aspect) });
    }
    if frames.is_empty() {
        return Err(CameraLayerError::EmptyTour);
    }
    let fps = if fps.is_finite() && fps > 0.0 { fps as f64 } else { 30.0 };
    let focal = APERTURE / (2.0 * (fov / 2.0).tan());
    let last = frames.len() - 1;
    let mut s = String::new();
    // `write!` into a String cannot fail.
    let _ = writeln!(s, "#usda 1.0\n(");
    if !options.doc.is_empty() {
        let _ = writeln!(s, "    doc = {}", quote(&options.doc));
    }
    let _ = writeln!(s, "    defaultPrim = \"{}\"", options.root_prim);
    let _ = writeln!(s, "    endTimeCode = {last}\n    framesPerSecond = {fps}\n    metersPerUnit = {}\n    startTimeCode = 0\n    timeCodesPerSecond = {fps}\n    upAxis = \"{}\"\n)\n", options.meters_per_unit, if options.z_up { "Z" } else { "Y" });
    let _ = writeln!(s, "def Xform \"{}\"\n{{\n    def Camera \"{}\"\n    {{", options.root_prim, options.camera_prim);
    let near = 0.05 / options.meters_per_unit;
    let _ = writeln!(s, "        float2 clippingRange = ({near}, {})", 1000.0 / options.meters_per_unit);
    let _ = writeln!(s, "        float horizontalAperture = {}\n        float verticalAperture = {APERTURE}\n        token projection = \"perspective\"", APERTURE * options.aspect as f64);
    let _ = writeln!(s, "        float focalLength.timeSamples = {{");
    for i in 0..=last {
        let _ = writeln!(s, "            {i}: {focal},");
    }
    let _ = writeln!(s, "        }}\n        matrix4d xformOp:transform.timeSamples = {{");
    for (i, pose) in frames.iter().enumerate() {
        let m = stage_camera_matrix(pose, options);
        // USD matrices are row-major with row vectors: each row is one of glam's columns.
        let row = |c: DVec4| format!("({}, {}, {}, {})", c.x, c.y, c.z, c.w);
        let _ = writeln!(s, "            {i}: ( {}, {}, {}, {} ),", row(m.x_axis), row(m.y_axis), row(m.z_axis), row(m.w_axis));
    }
    let _ = writeln!(s, "        }}\n        uniform token[] xformOpOrder = [\"xformOp:transform\"]\n    }}\n}}");
    Ok(s)
}

/// A moving-subject shot as a USD layer: the camera as [`camera_layer`] writes it
/// (sample `i` at frame `i`), and beside it an Xform `Subject` holding every part of
/// `subject` as a `Mesh` (its local points, display color) whose `xformOp:transform` is
/// sampled at the same frames, at subject clock `times[i]`.
pub fn follow_layer(frames: &[Pose5], times: &[f32], fps: f32, subject: &Subject, options: &CameraLayerOptions) -> Result<String, CameraLayerError> {
    let mut s = camera_layer(frames, fps, options)?;
    // Reopen the root prim: the camera layer ends by closing it.
    if s.ends_with("}\n") {
        s.truncate(s.len() - 2);
    }
    let states: Vec<_> = times.iter().map(|&t| subject.state_at(t)).collect();
    let _ = writeln!(s, "    def Xform \"Subject\"\n    {{\n        custom string gait:name = {}", quote(&subject.name));
    let units = options.meters_per_unit;
    for (p, mesh) in subject.parts.iter().enumerate() {
        let _ = writeln!(s, "        def Mesh \"part_{p}\"\n        {{");
        let pts: Vec<String> = mesh.positions.iter().map(|v| format!("({}, {}, {})", v.x as f64 / units, v.y as f64 / units, v.z as f64 / units)).collect();
        let _ = writeln!(s, "            point3f[] points = [{}]", pts.join(", "));
        let _ = writeln!(s, "            int[] faceVertexCounts = [{}]", vec!["3"; mesh.indices.len() / 3].join(", "));
        let _ = writeln!(s, "            int[] faceVertexIndices = [{}]", mesh.indices.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", "));
        let c = mesh.material.base_color;
        let _ = writeln!(s, "            color3f[] primvars:displayColor = [({}, {}, {})]", c[0], c[1], c[2]);
        let _ = writeln!(s, "            uniform token subdivisionScheme = \"none\"\n            matrix4d xformOp:transform.timeSamples = {{");
        for (i, state) in states.iter().enumerate() {
            let mut m = glam::Mat4::from(state.parts[p]).as_dmat4();
            if options.z_up {
                // Points stay in the part's own frame; the transform takes them to the stage.
                m = DMat4::from_cols(DVec4::X, DVec4::Z, DVec4::NEG_Y, DVec4::W) * m;
            }
            m.w_axis.x /= units;
            m.w_axis.y /= units;
            m.w_axis.z /= units;
            let row = |c: DVec4| format!("({}, {}, {}, {})", c.x, c.y, c.z, c.w);
            let _ = writeln!(s, "                {i}: ( {}, {}, {}, {} ),", row(m.x_axis), row(m.y_axis), row(m.z_axis), row(m.w_axis));
        }
        let _ = writeln!(s, "            }}\n            uniform token[] xformOpOrder = [\"xformOp:transform\"]\n        }}");
    }
    let _ = writeln!(s, "    }}\n}}");
    Ok(s)
}

/// A USD string literal.
fn quote(text: &str) -> String {
    let mut q = String::from("\"");
    for c in text.chars() {
        match c {
            '"' => q.push_str("\\\""),
            '\\' => q.push_str("\\\\"),
            '\n' => q.push_str("\\n"),
            c if c.is_control() => {}
            c => q.push(c),
        }
    }
    q.push('"');
    q
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    #[test]
    fn z_up_centimeters_round_trip_through_the_importer_conversion() {
        let pose = Pose5::new(Vec3::new(1.0, 1.5, -2.0), 0.7, -0.2);
        let options = CameraLayerOptions { z_up: true, meters_per_unit: 0.01, ..Default::default() };
        let m = stage_camera_matrix(&pose, &options);
        let units = StageUnits { meters_per_unit: 0.01, z_up: true, warnings: vec![] };
        // Back through the importer's stage-to-world conversion: position and view axis.
        let back = units.to_y_up_meters() * m;
        let p = back.transform_point3(glam::DVec3::ZERO);
        assert!((p - pose.position.as_dvec3()).length() < 1e-6, "{p}");
        let fwd = back.transform_vector3(glam::DVec3::NEG_Z).normalize();
        assert!((fwd - pose.forward().as_dvec3()).length() < 1e-6, "{fwd}");
    }

    #[test]
    fn bad_names_and_options_are_refused() {
        let frames = [Pose5::new(Vec3::ZERO, 0.0, 0.0)];
        let bad = CameraLayerOptions { root_prim: "1tour".into(), ..Default::default() };
        assert!(matches!(camera_layer(&frames, 30.0, &bad), Err(CameraLayerError::BadPrimName { field: "root_prim", .. })));
        let bad = CameraLayerOptions { meters_per_unit: 0.0, ..Default::default() };
        assert!(matches!(camera_layer(&frames, 30.0, &bad), Err(CameraLayerError::BadOption { field: "meters_per_unit", .. })));
        assert_eq!(camera_layer(&[], 30.0, &CameraLayerOptions::default()), Err(CameraLayerError::EmptyTour));
        let text = camera_layer(&frames, 30.0, &CameraLayerOptions::default()).unwrap();
        assert!(text.contains("0: ( (1, 0, 0, 0), (0, 1, 0, 0), (0, 0, 1, 0), (0, 0, 0, 1) )"), "{text}");
    }
}

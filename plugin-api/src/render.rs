//! Rendering one view into a caller buffer.

use gait_host::HostScene;
use gait_runtime::render::DEFAULT_VERTICAL_FOV;
use gait_runtime::Pose5;

use crate::error::{arg, guard, FfiError, FfiResult, GaitStatus};
use crate::handle::Call;
use crate::scene::{scene, GaitScene};

/// A camera pose: position in meters (+Y up), yaw in radians (0 looks along −Z, positive
/// turns left, i.e. toward −X), pitch in radians (positive looks up). Every value finite;
/// |pitch| ≤ `GAIT_MAX_PITCH` (89°): a pose beyond is refused, not clamped.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct GaitPose {
    pub x: f32,
    pub y: f32,
    pub z: f32,
    pub yaw: f32,
    pub pitch: f32,
}

impl GaitPose {
    /// The runtime pose, or the host layer's error naming `name` when a value is not
    /// finite or the pitch is out of range.
    pub fn to_pose(self, name: &'static str) -> FfiResult<Pose5> {
        Ok(HostScene::pose_arg(name, self.to_array())?)
    }

    /// `[x, y, z, yaw, pitch]`.
    pub fn to_array(self) -> [f32; 5] {
        [self.x, self.y, self.z, self.yaw, self.pitch]
    }
}

impl From<Pose5> for GaitPose {
    fn from(p: Pose5) -> Self {
        let [x, y, z, yaw, pitch] = p.to_array();
        Self { x, y, z, yaw, pitch }
    }
}

/// Renders the view from `pose` as `width × height` RGBA8 (sRGB, alpha 255, rows top to
/// bottom) into `rgba`, which must hold at least `width * height * 4` bytes
/// (`rgba_len`). `width` and `height` are 1..=`GAIT_MAX_VIEW_SIDE`; `vertical_fov` is in
/// radians, `GAIT_MIN_VERTICAL_FOV..=GAIT_MAX_VERTICAL_FOV` (1°..179°); 0 uses the
/// default 60°. The same renderer the policies were trained with, so a tour's keyframes
/// look here as they did to it.
///
/// # Safety
/// `pose` points to a `GaitPose`; `rgba` points to `rgba_len` writable bytes.
#[no_mangle]
pub unsafe extern "C" fn gait_render_view(scene_handle: *mut GaitScene, pose: *const GaitPose, width: u32, height: u32, vertical_fov: f32, rgba: *mut u8, rgba_len: usize) -> GaitStatus {
    guard("gait_render_view", || {
        let mut call = Call::new();
        let (s, _) = scene(&mut call, scene_handle)?;
        // SAFETY: valid by contract when non-null.
        let pose = unsafe { arg(pose, "pose") }?.to_pose("pose")?;
        let fov = if vertical_fov == 0.0 { DEFAULT_VERTICAL_FOV } else { vertical_fov };
        let settings = HostScene::view_settings(width, height, fov)?;
        let need = width as usize * height as usize * 4;
        if rgba.is_null() {
            return Err(FfiError::new(GaitStatus::NullPointer, "`rgba` is NULL"));
        }
        if rgba_len < need {
            return Err(FfiError::new(GaitStatus::BufferTooSmall, format!("rgba_len is {rgba_len} bytes, {width}×{height} RGBA8 needs {need}")));
        }
        let views = s.stage().renderer().render(&[pose], &settings).map_err(|e| FfiError::new(GaitStatus::Render, e.to_string()))?;
        let rgb = views.rgb_of(0).ok_or_else(|| FfiError::new(GaitStatus::Render, "the renderer returned no image"))?;
        // SAFETY: `rgba` holds at least `need` writable bytes (checked above).
        let dst = unsafe { std::slice::from_raw_parts_mut(rgba, need) };
        for (d, s) in dst.chunks_exact_mut(4).zip(rgb.chunks_exact(3)) {
            d[..3].copy_from_slice(s);
            d[3] = 255;
        }
        Ok(())
    })
}

"""Blender's world to the runtime's and back: the add-on's one frame conversion.

Blender: right-handed, +Z up, lengths in Blender units, one unit being
`scene.unit_settings.scale_length` meters. The runtime: right-handed, +Y up, meters
(docs/architecture.md § Conventions). Both cameras look along their local -Z with +Y up,
so a runtime pose (x, y, z, yaw, pitch) is a Blender camera with Euler XYZ rotation
(pi/2 + pitch, 0, yaw): the X turn of pi/2 stands a Blender camera (which looks down -Z
at rest) up to look along +Y (Blender), the runtime's -Z, and yaw about the runtime's +Y
is a turn about Blender's +Z, both counter-clockwise seen from above.
"""

from __future__ import annotations

import math

import numpy as np

HALF_PI = math.pi / 2


def blender_to_runtime(points, scale_length: float = 1.0) -> np.ndarray:
    """Points (N, 3) (or one point (3,)) in Blender world units, +Z up, to the runtime's
    world in meters, +Y up: (x, y, z) -> scale_length * (x, z, -y). `scale_length` is
    `scene.unit_settings.scale_length` (meters per Blender unit, > 0). float64 out."""
    if not (scale_length > 0 and math.isfinite(scale_length)):
        raise ValueError(f"unit_settings.scale_length: must be a positive number, got {scale_length}")
    p = np.asarray(points, dtype=np.float64)
    out = np.empty_like(p)
    out[..., 0] = p[..., 0]
    out[..., 1] = p[..., 2]
    out[..., 2] = -p[..., 1]
    return out * scale_length


def runtime_to_blender(points, scale_length: float = 1.0) -> np.ndarray:
    """The inverse of `blender_to_runtime`: runtime meters, +Y up, to Blender units,
    +Z up: (x, y, z) -> (x, -z, y) / scale_length."""
    if not (scale_length > 0 and math.isfinite(scale_length)):
        raise ValueError(f"unit_settings.scale_length: must be a positive number, got {scale_length}")
    p = np.asarray(points, dtype=np.float64)
    out = np.empty_like(p)
    out[..., 0] = p[..., 0]
    out[..., 1] = -p[..., 2]
    out[..., 2] = p[..., 1]
    return out / scale_length


def pose_to_blender(pose, scale_length: float = 1.0):
    """A runtime pose (x, y, z, yaw, pitch) in meters and radians to a Blender camera's
    (location (3,) in Blender units, rotation_euler (3,) in radians, order XYZ)."""
    x, y, z, yaw, pitch = (float(v) for v in pose)
    location = runtime_to_blender((x, y, z), scale_length)
    return location, np.array([HALF_PI + pitch, 0.0, yaw])


def blender_to_pose(location, rotation_euler, scale_length: float = 1.0):
    """A Blender camera's location (Blender units) and XYZ Euler rotation (radians) to
    the runtime pose (x, y, z, yaw, pitch), yaw wrapped to [-pi, pi). Inverse of
    `pose_to_blender` for a camera without roll (Euler Y = 0)."""
    x, y, z = blender_to_runtime(location, scale_length)
    ex, _, ez = (float(v) for v in rotation_euler)
    return (float(x), float(y), float(z), wrap_angle(ez), ex - HALF_PI)


def blender_matrix_to_pose(matrix, scale_length: float = 1.0):
    """A Blender camera's 4x4 world matrix (any Euler order, rotation only) to the runtime
    pose: position from the translation, yaw and pitch from the camera's view direction
    (its local -Z), ignoring roll."""
    m = np.asarray(matrix, dtype=np.float64)
    forward = blender_to_runtime(-m[:3, 2])
    forward /= np.linalg.norm(forward)
    x, y, z = blender_to_runtime(m[:3, 3], scale_length)
    yaw = math.atan2(-forward[0], -forward[2])
    pitch = math.asin(max(-1.0, min(1.0, forward[1])))
    return (float(x), float(y), float(z), yaw, pitch)


def wrap_angle(a: float) -> float:
    """`a` radians wrapped to [-pi, pi)."""
    return (a + math.pi) % (2 * math.pi) - math.pi


def unwrap_near(a: float, previous: float) -> float:
    """`a` plus the multiple of 2 pi that brings it nearest `previous`, so an F-curve
    through consecutive yaws never spins the long way round."""
    return a + 2 * math.pi * round((previous - a) / (2 * math.pi))


def sensor_for_fov(vertical_fov: float, sensor_height_mm: float = 24.0):
    """Blender camera settings that give `vertical_fov` radians: (sensor_fit "VERTICAL",
    sensor_height mm, lens mm), lens = h / (2 tan(fov / 2))."""
    if not (0 < vertical_fov < math.pi):
        raise ValueError(f"vertical_fov: need 0 < fov < pi radians, got {vertical_fov}")
    return "VERTICAL", sensor_height_mm, sensor_height_mm / (2 * math.tan(vertical_fov / 2))

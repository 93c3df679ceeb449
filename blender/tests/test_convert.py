"""The one frame conversion: Blender's +Z up units to the runtime's +Y up meters."""

import math

import bpy
import numpy as np
import pytest

from gait_blender import convert

rng = np.random.default_rng(7)


@pytest.mark.parametrize("scale", [1.0, 0.01, 2.5])
def test_points_round_trip_and_follow_the_axes(scale):
    p = rng.uniform(-50, 50, (100, 3))
    back = convert.runtime_to_blender(convert.blender_to_runtime(p, scale), scale)
    assert np.abs(back - p).max() < 1e-12
    # Blender's up (+Z) is the runtime's up (+Y); Blender's +Y (back) is the runtime's -Z.
    assert np.allclose(convert.blender_to_runtime([0, 0, 1], scale), [0, scale, 0])
    assert np.allclose(convert.blender_to_runtime([0, 1, 0], scale), [0, 0, -scale])
    assert np.allclose(convert.blender_to_runtime([1, 0, 0], scale), [scale, 0, 0])


def test_bad_scale_is_named():
    with pytest.raises(ValueError, match="scale_length"):
        convert.blender_to_runtime([0, 0, 0], 0.0)


@pytest.mark.parametrize("scale", [1.0, 0.01])
def test_poses_round_trip_through_a_blender_camera(empty, scale):
    """A pose set on a real Blender camera reads back from its world matrix, and the
    camera looks where the runtime's forward vector points."""
    cam = bpy.data.objects.new("c", bpy.data.cameras.new("c"))
    empty.collection.objects.link(cam)
    for _ in range(50):
        pose = (*rng.uniform(-5, 5, 3), rng.uniform(-math.pi, math.pi), rng.uniform(-1.4, 1.4))
        location, rotation = convert.pose_to_blender(pose, scale)
        cam.location, cam.rotation_euler = location, rotation
        bpy.context.view_layer.update()
        back = convert.blender_matrix_to_pose(cam.matrix_world, scale)
        assert np.allclose(back[:3], pose[:3], atol=1e-5)
        assert abs(convert.wrap_angle(back[3] - pose[3])) < 1e-5 and abs(back[4] - pose[4]) < 1e-5
        assert np.allclose(convert.blender_to_pose(location, rotation, scale), back, atol=1e-5)
        # The runtime's forward: (-sin yaw cos pitch, sin pitch, -cos yaw cos pitch).
        yaw, pitch = pose[3], pose[4]
        forward = np.array([-math.sin(yaw) * math.cos(pitch), math.sin(pitch), -math.cos(yaw) * math.cos(pitch)])
        blender_forward = -np.array(cam.matrix_world)[:3, 2]
        assert np.allclose(convert.blender_to_runtime(blender_forward), forward, atol=1e-5)
        # No roll: the camera's right vector stays horizontal.
        assert abs(np.array(cam.matrix_world)[2, 0]) < 1e-5


def test_lens_gives_the_field_of_view(empty):
    cam = bpy.data.cameras.new("c")
    fit, height, lens = convert.sensor_for_fov(1.0)
    cam.sensor_fit, cam.sensor_height, cam.lens = fit, height, lens
    assert abs(cam.angle_y - 1.0) < 1e-6


def test_unwrap_keeps_yaw_continuous():
    assert convert.unwrap_near(-3.1, 3.1) == pytest.approx(-3.1 + 2 * math.pi)
    assert convert.wrap_angle(3 * math.pi / 2) == pytest.approx(-math.pi / 2)

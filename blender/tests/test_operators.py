"""The operators on real scenes under headless bpy: tour keyframes against the runtime's
poses, exclusions, roles, errors, and a Blender render against the runtime's view."""

from __future__ import annotations

import json
import math
import tempfile

import bpy
import numpy as np
import pytest

from conftest import SMALL, add
from gait_blender import convert, core, extract, planning


def tour_json(name="GAIT Tour"):
    return json.loads(bpy.data.texts[f"{name}.json"].as_string())


def camera_pose_at(cam, frame, scale):
    """The camera's animated pose at `frame`, read from its F-curves and converted back."""
    curves = {(fc.data_path, fc.array_index): fc for fc in cam.animation_data.action.fcurves}
    location = [curves["location", i].evaluate(frame) for i in range(3)]
    rotation = [curves["rotation_euler", i].evaluate(frame) for i in range(3)]
    return convert.blender_to_pose(location, rotation, scale)


def assert_same_pose(got, want):
    assert np.abs(np.subtract(got[:3], want[:3])).max() < 1e-4, (got, want)
    assert abs(math.degrees(convert.wrap_angle(got[3] - want[3]))) < 1e-3, (got, want)
    assert abs(math.degrees(got[4] - want[4])) < 1e-3, (got, want)


@pytest.mark.parametrize("scale", [1.0, 0.01])
def test_tour_keys_equal_the_runtime_poses(room, scale):
    if scale != 1.0:
        # The same room in centimetres: every length 100 units, one unit 0.01 m.
        for obj in room.objects:
            obj.location = obj.location * 100
            obj.scale = obj.scale * 100
        room.unit_settings.scale_length = scale
        bpy.context.view_layer.update()
    room.frame_start = 10
    assert bpy.ops.gait.suggest_tour(seed=3, **SMALL) == {"FINISHED"}
    cam = bpy.data.objects["GAIT Tour"]
    tour = tour_json()
    assert len(tour["frames"]) == 151 and len(tour["keyframes"]) == 16
    assert room.camera == cam and room.frame_end == 10 + 150
    for i, frame in enumerate(tour["frames"]):
        assert_same_pose(camera_pose_at(cam, 10 + i, scale), core.pose_of(frame))
    # The scene evaluates the same pose the F-curves hold.
    room.frame_set(10 + 45)
    assert_same_pose(convert.blender_matrix_to_pose(cam.matrix_world, scale), core.pose_of(tour["frames"][45]))
    markers = sorted(room.timeline_markers, key=lambda m: m.frame)
    assert [m.frame for m in markers] == [10 + 10 * k for k in range(16)]
    for m, key in zip(markers, tour["keyframes"]):
        assert m.name == f"GAIT {markers.index(m) + 1:02d} {key['aesthetic']:.3f}"
    assert abs(cam.data.angle_y - tour["vertical_fov"]) < 1e-6


def test_a_second_tour_replaces_the_first_and_other_frame_rates_resample(room):
    room.render.fps = 24
    bpy.ops.gait.suggest_tour(seed=1, **SMALL)
    bpy.ops.gait.suggest_tour(seed=2, **SMALL)
    assert len([o for o in bpy.data.objects if o.name.startswith("GAIT Tour")]) == 1
    assert len(room.timeline_markers) == 16
    tour = tour_json()
    cam = bpy.data.objects["GAIT Tour"]
    # 5 s at 24 fps: 121 keys; keyframe k (at k/3 s) falls on frame 1 + 8k.
    assert len(cam.animation_data.action.fcurves[0].keyframe_points) == 121
    for k, key in enumerate(tour["keyframes"]):
        assert_same_pose(camera_pose_at(cam, 1 + 8 * k, 1.0), core.pose_of(key["pose"]))


def test_exclusions_change_the_next_tour(room):
    bpy.ops.gait.suggest_tour(seed=5, **SMALL)
    first = tour_json()
    used = bpy.data.collections.new("Used views")
    room.collection.children.link(used)
    # The views already set up: cameras at the first tour's keyframes 0 and 8.
    for k in (0, 8):
        location, rotation = convert.pose_to_blender(core.pose_of(first["keyframes"][k]["pose"]))
        cam = bpy.data.objects.new(f"used {k}", bpy.data.cameras.new(f"used {k}"))
        cam.location, cam.rotation_euler = location, rotation
        used.objects.link(cam)
    bpy.context.view_layer.update()
    bpy.ops.gait.suggest_tour(seed=5, exclusions="Used views", **SMALL)
    second = tour_json()
    assert len(second["exclusions"]) == 2
    for exclusion, k in zip(second["exclusions"], (0, 8)):
        # The tour lists its exclusions in normalized pose units, as keyframes carry them.
        assert np.allclose(exclusion["pose"], first["keyframes"][k]["normalized"], atol=1e-4)
    assert core.pose_of(second["keyframes"][0]["pose"]) != core.pose_of(first["keyframes"][0]["pose"])
    with pytest.raises(RuntimeError, match="exclusions: no collection named 'nope'"):
        bpy.ops.gait.suggest_tour(exclusions="nope", **SMALL)


def test_a_scene_without_mesh_is_a_clear_report(empty):
    bpy.ops.object.camera_add()
    with pytest.raises(RuntimeError, match="no visible mesh to plan in"):
        bpy.ops.gait.suggest_tour(**SMALL)
    with pytest.raises(RuntimeError, match="no visible mesh to plan in"):
        bpy.ops.gait.suggest_shots(k=2)
    # A hidden mesh is not geometry either.
    add("cube", "Hidden").hide_set(True)
    with pytest.raises(RuntimeError, match="no visible mesh"):
        bpy.ops.gait.suggest_tour(**SMALL)


def test_start_at_active_camera(room):
    with pytest.raises(RuntimeError, match="no active camera"):
        bpy.ops.gait.suggest_tour(start_at_active_camera=True, **SMALL)
    start = (0.3, 1.4, 0.5, 0.4, -0.1)
    location, rotation = convert.pose_to_blender(start)
    cam = bpy.data.objects.new("Start", bpy.data.cameras.new("Start"))
    cam.location, cam.rotation_euler = location, rotation
    room.collection.objects.link(cam)
    room.camera = cam
    bpy.context.view_layer.update()
    bpy.ops.gait.suggest_tour(start_at_active_camera=True, **SMALL)
    assert_same_pose(core.pose_of(tour_json()["keyframes"][0]["pose"]), start)


def test_shots_are_cameras_named_with_their_scores(room):
    assert bpy.ops.gait.suggest_shots(k=3) == {"FINISHED"}
    bpy.ops.gait.suggest_shots(k=2)  # replaces the earlier shots
    shots = sorted(bpy.data.collections["GAIT Shots"].objects, key=lambda o: o.name)
    assert [o.name.rsplit(" ", 1)[0] for o in shots] == ["GAIT Shot 1", "GAIT Shot 2"]
    for o in shots:
        assert o.type == "CAMERA" and o.name.endswith(f"{o['gait_score']:.3f}")
    assert shots[0]["gait_score"] >= shots[1]["gait_score"]


def test_roles_from_the_structure_collection_and_the_property(room):
    structure = bpy.data.collections.new(extract.STRUCTURE_COLLECTION)
    room.collection.children.link(structure)
    structure.objects.link(bpy.data.objects["Ball"])
    bpy.data.objects["Room"]["gait_role"] = "subject"
    request = core.gather(bpy.context)
    assert request.extracted.roles == {"Ball": "structure", "Room": "subject"}
    import gait
    scene = core.runtime_scene(gait, request)
    by_id = {i: (role, source) for i, role, source in scene.roles}
    ids = {name: i for i, name in request.extracted.objects.items()}
    assert by_id[ids["Ball"]] == ("structure", "host")
    assert by_id[ids["Room"]] == ("subject", "host")
    assert by_id[ids["Suzanne"]][1] != "host"
    bpy.data.objects["Cone"]["gait_role"] = "hero"
    with pytest.raises(RuntimeError, match="gait_role is 'hero'"):
        bpy.ops.gait.suggest_tour(**SMALL)


def test_modifiers_and_instances_are_evaluated(empty):
    cube = add("cube", "Cube", size=1)
    cube.modifiers.new("sub", "SUBSURF").levels = 1
    array = cube.modifiers.new("row", "ARRAY")
    array.count = 3
    bpy.context.view_layer.update()
    ex = extract.scene_meshes(bpy.context.evaluated_depsgraph_get(), 1.0)
    assert ex.triangles == 3 * 6 * 4 * 2  # each face in 4 quads, 2 triangles each, 3 copies
    # A collection instance: two more copies of a sphere, each its own instance.
    parts = bpy.data.collections.new("parts")
    sphere = bpy.data.objects.new("S", bpy.data.meshes.new("S"))
    import bmesh
    bm = bmesh.new()
    bmesh.ops.create_uvsphere(bm, u_segments=8, v_segments=4, radius=0.3)
    bm.to_mesh(sphere.data)
    parts.objects.link(sphere)
    for x in (3.0, 6.0):
        inst = bpy.data.objects.new(f"copy {x}", None)
        inst.instance_type, inst.instance_collection = "COLLECTION", parts
        inst.location.x = x
        empty.collection.objects.link(inst)
    bpy.context.view_layer.update()
    ex = extract.scene_meshes(bpy.context.evaluated_depsgraph_get(), 1.0)
    spheres = [m for m in ex.meshes if m["label"] == "S"]
    assert len(spheres) == 2 and len({m["instance_id"] for m in spheres}) == 2
    xs = sorted(float(m["positions"][:, 0].mean()) for m in spheres)
    assert np.allclose(xs, [3.0, 6.0], atol=1e-3)


def test_imported_gltf_keeps_base_colours_and_textures(living_room):
    ex = extract.scene_meshes(bpy.context.evaluated_depsgraph_get(), 1.0)
    assert 34000 < ex.triangles < 37000
    textured = [m for m in ex.meshes if "texture" in m]
    colours = {tuple(np.round(m["base_color"], 2)) for m in ex.meshes}
    assert textured, "the living room's textured materials arrive with their images"
    assert all(m["texture"].ndim == 3 and m["texture"].shape[2] == 4 and m["uvs"].shape == (len(m["positions"]), 2) for m in textured)
    assert len(colours) >= 5
    import gait
    ours = gait.Scene.from_meshes(ex.meshes)
    theirs = gait.Scene.load(str(__import__("conftest").LIVING_ROOM))
    # The same room as the runtime's own glTF reader sees it (Blender's importer puts it
    # in +Z up; the conversion brings it back).
    assert np.allclose(ours.bounds, theirs.bounds, atol=1e-3)
    assert ours.kind == theirs.kind == "interior"


def test_worker_reports_progress_and_cancels(room):
    request = core.gather(bpy.context)
    request.options.update(core.tour_options(**{k: v for k, v in SMALL.items()}))
    job = planning.PlanJob(lambda progress: core.plan_tour(request, progress)).start()
    assert job.wait(300) and job.error is None and job.fraction == 1.0
    assert len(job.result["keyframes"]) == 16
    seen = []

    def slow_cancel(progress):
        def report(unit, done, total):
            seen.append(done)
            if done == 2:
                job.cancel()
            return progress(unit, done, total)
        return core.plan_tour(request, report)

    job = planning.PlanJob(slow_cancel).start()
    assert job.wait(300)
    assert isinstance(job.error, planning.Cancelled) and job.result is None
    assert seen == [1, 2] and 0 < job.fraction < 1


def test_render_shows_the_subjects_the_runtime_sees(room):
    """Blender's Workbench render of a tour keyframe and the runtime's id buffer of the
    same pose agree object by object (flat object colours, 64 px)."""
    bpy.ops.gait.suggest_tour(seed=3, **SMALL)
    tour = tour_json()
    request = core.gather(bpy.context)
    import gait
    scene = core.runtime_scene(gait, request)
    # The keyframe that shows the most objects.
    poses = [core.pose_of(k["pose"]) for k in tour["keyframes"]]
    ids = scene.render(poses, 64, ids=True)["ids"]
    best = int(np.argmax([len(np.unique(v)) for v in ids]))
    runtime_ids = ids[best]
    names = request.extracted.objects
    palette = {}
    for i, name in names.items():
        colour = ((i * 67) % 256 / 255, (i * 151) % 256 / 255, (i * 29 + 90) % 256 / 255)
        palette[name] = colour
        bpy.data.objects[name].color = (*colour, 1.0)
    shading = room.display.shading
    room.render.engine = "BLENDER_WORKBENCH"
    shading.light, shading.color_type = "FLAT", "OBJECT"
    room.display.render_aa = "OFF"
    room.view_settings.view_transform = "Standard"
    room.render.resolution_x = room.render.resolution_y = 64
    room.render.resolution_percentage = 100
    room.frame_set(room.frame_start + best * (tour["frames_between"] + 1))
    path = str(__import__("pathlib").Path(bpy.app.tempdir or tempfile.gettempdir()) / "gait_keyframe.png")
    room.render.filepath = path
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(path)
    px = np.array(image.pixels[:]).reshape(64, 64, 4)[::-1, :, :3]
    # Each pixel to the object whose flat colour it is (Workbench writes sRGB of the
    # linear object colour, so compare in that space).
    names_by_id = sorted(names)
    srgb = np.array([extract._srgb_from_linear(np.array(palette[names[i]])) for i in names_by_id])
    nearest = np.argmin(((px[:, :, None, :] - srgb[None, None]) ** 2).sum(-1), axis=2)
    blender_ids = np.array(names_by_id)[nearest]
    agree = (blender_ids == runtime_ids).mean()
    assert agree > 0.9, f"Blender's render and the runtime's ids agree on {agree:.0%} of pixels"
    seen = lambda v: {names[i] for i, c in zip(*np.unique(v, return_counts=True)) if i in names and c > 0.02 * v.size}
    assert seen(blender_ids) == seen(runtime_ids) and len(seen(runtime_ids)) >= 2

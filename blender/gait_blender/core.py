"""Requests and answers between Blender and the runtime, without the UI.

`gather_*` run on the main thread and copy what planning needs out of Blender;
`plan_*` run anywhere (the worker thread) and call the runtime; `apply_*` run on the
main thread and write the answer into Blender: a camera with keyframes, timeline
markers and a text datablock for a tour, a collection of cameras for shots.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field

import numpy as np

from . import convert, extract

DEFAULT_TOUR_CAMERA = "GAIT Tour"
SHOTS_COLLECTION = "GAIT Shots"
#: Prefix of the timeline markers a tour puts down; a new tour replaces them.
MARKER_PREFIX = "GAIT "
#: The runtime keeps at most this many exclusions (docs/architecture.md § Host layer).
MAX_EXCLUSIONS = 4
#: Near clip plane of the cameras the add-on makes, meters.
NEAR_CLIP_M = 0.05


def import_gait():
    """The runtime's Python module, or a RuntimeError naming why it would not import
    (the extension's wheels not installed, a platform it was not built for)."""
    try:
        import gait
    except Exception as e:  # noqa: BLE001 - ImportError, OSError from the shared library
        raise RuntimeError(f"the gait module could not be imported ({type(e).__name__}: {e}); reinstall the GAIT extension for this platform") from e
    return gait


@dataclass
class Request:
    """A tour or shots request copied out of Blender: the meshes, roles, exclusion poses
    (runtime meters and radians), a start pose, the options for the runtime, and the
    Blender facts the answer is written back with."""

    extracted: extract.Extracted
    scale_length: float
    fps: float
    frame_start: int
    options: dict = field(default_factory=dict)
    exclusions: list = field(default_factory=list)
    exclusion_radius: float = 0.8
    warnings: list = field(default_factory=list)


def scene_fps(scene) -> float:
    """The scene's frame rate in frames per second (fps / fps_base)."""
    return scene.render.fps / scene.render.fps_base


def camera_pose(obj, scale_length: float):
    """A Blender camera object's current pose in the runtime (x, y, z, yaw, pitch)."""
    return convert.blender_matrix_to_pose(obj.matrix_world, scale_length)


def exclusion_cameras(collection, skip=()):
    """The camera objects of `collection` and its children, sorted by name."""
    if collection is None:
        return []
    return sorted((o for o in collection.all_objects if o.type == "CAMERA" and o.name not in skip), key=lambda o: o.name)


def gather(context, *, camera_name: str = "", exclusion_collection=None, exclusion_radius: float = 0.8, start_at_active_camera: bool = False) -> Request:
    """Reads the open scene for a request (main thread): its evaluated meshes, the role
    overrides, each camera of `exclusion_collection` as an exclusion (the first 4 by
    name; the others named in `warnings`) and, with `start_at_active_camera`, the
    scene camera's pose as the start. Raises extract.NoMeshError for a scene without
    geometry, ValueError for a bad unit scale or role."""
    scene = context.scene
    scale = float(scene.unit_settings.scale_length)
    if not (scale > 0 and math.isfinite(scale)):
        raise ValueError(f"scene {scene.name!r}: unit_settings.scale_length must be positive, got {scale}")
    depsgraph = context.evaluated_depsgraph_get()
    request = Request(extracted=extract.scene_meshes(depsgraph, scale), scale_length=scale, fps=scene_fps(scene), frame_start=scene.frame_start, exclusion_radius=exclusion_radius)
    cameras = exclusion_cameras(exclusion_collection)
    if len(cameras) > MAX_EXCLUSIONS:
        request.warnings.append(f"collection {exclusion_collection.name!r} has {len(cameras)} cameras; the runtime keeps {MAX_EXCLUSIONS} exclusions, so only {', '.join(c.name for c in cameras[:MAX_EXCLUSIONS])} are avoided")
    request.exclusions = [camera_pose(c, scale) for c in cameras[:MAX_EXCLUSIONS]]
    if start_at_active_camera:
        if scene.camera is None:
            raise ValueError(f"scene {scene.name!r} has no active camera to start at (set one, or turn off 'Start at active camera')")
        request.options["start"] = camera_pose(scene.camera, scale)
    return request


def runtime_scene(gait, request: Request):
    """The runtime's scene for a request, its exclusions added (worker thread)."""
    ex = request.extracted
    scene = gait.Scene.from_meshes(ex.meshes, name="blender", roles=ex.roles or None)
    for pose in request.exclusions:
        scene.add_exclusion(tuple(float(v) for v in pose), float(request.exclusion_radius))
    return scene


def tour_options(*, planner: str = "AUTO", seed: int = 0, time_budget_s: float = 0.0, popsize: int = 0, generations: int = 0) -> dict:
    """gait.suggest_tour's keyword arguments from the add-on's options: planner "AUTO"
    (the host's choice: a built-in policy trained on this scene, else greedy CMA-ES),
    "GREEDY" (greedy CMA-ES) or "SEQUENCE" (GAIT's whole-sequence CMA-ES); 0 for the
    time budget (seconds), popsize and generations keeps the host's default."""
    options: dict = {"seed": int(seed)}
    if planner == "GREEDY":
        options.update(no_policy=True, greedy=True)
    elif planner == "SEQUENCE":
        options.update(no_policy=True, greedy=False)
    elif planner != "AUTO":
        raise ValueError(f"planner: unknown planner {planner!r} (AUTO, GREEDY or SEQUENCE)")
    if time_budget_s > 0:
        options["time_budget_s"] = float(time_budget_s)
    if popsize > 0:
        options["popsize"] = int(popsize)
    if generations > 0:
        options["generations"] = int(generations)
    return options


def plan_tour(request: Request, progress=None) -> dict:
    """Plans the tour (any thread): the runtime's tour dict, with "vertical_fov"."""
    gait = import_gait()
    scene = runtime_scene(gait, request)
    tour = gait.suggest_tour(scene, progress=progress, **request.options)
    tour["vertical_fov"] = float(gait.VERTICAL_FOV)
    return tour


def plan_shots(request: Request, k: int, seed: int = 0) -> list:
    """The k best distinct shots (any thread), each with "vertical_fov"."""
    gait = import_gait()
    scene = runtime_scene(gait, request)
    shots = gait.suggest_shots(scene, k, seed=int(seed))
    for s in shots:
        s["vertical_fov"] = float(gait.VERTICAL_FOV)
    return shots


def pose_of(p) -> tuple:
    """(x, y, z, yaw, pitch) of a runtime pose dict."""
    x, y, z = p["position"]
    return (float(x), float(y), float(z), float(p["yaw"]), float(p["pitch"]))


def sample_path(tour: dict, fps: float) -> np.ndarray:
    """The tour's dense path at `fps` frames per second, (N, 5) poses with yaw unwrapped
    (continuous): the dense frames themselves when fps is the tour's, else each frame
    time linearly between the two dense poses around it."""
    dense = np.array([pose_of(f) for f in tour["frames"]], dtype=np.float64)
    dense[:, 3] = np.unwrap(dense[:, 3])
    tour_fps = float(tour["fps"])
    count = int(round((len(dense) - 1) / tour_fps * fps)) + 1
    u = np.arange(count) * (tour_fps / fps)
    if abs(fps - tour_fps) < 1e-9:
        return dense[:count]
    i = np.clip(np.floor(u).astype(int), 0, len(dense) - 2)
    w = (u - i)[:, None]
    return dense[i] * (1 - w) + dense[i + 1] * w


def _camera_data(cam, vertical_fov: float, scale_length: float) -> None:
    fit, height, lens = convert.sensor_for_fov(vertical_fov)
    cam.sensor_fit = fit
    cam.sensor_height = height
    cam.lens_unit = "MILLIMETERS"
    cam.lens = lens
    cam.clip_start = NEAR_CLIP_M / scale_length
    cam.clip_end = max(cam.clip_end, 1000.0 / scale_length)


def apply_tour(context, tour: dict, request: Request, camera_name: str = DEFAULT_TOUR_CAMERA, make_active: bool = True):
    """Writes a tour into the scene (main thread): the camera `camera_name` (made, or
    reused and its animation replaced) keyed on every frame of the scene's frame rate
    from `request.frame_start`, linear between keys; a timeline marker per keyframe
    named with its score; the tour JSON in the text `<camera_name>.json`. With
    `make_active` the camera becomes the scene camera and the frame range the tour's.
    Returns the camera object."""
    import bpy

    scene = context.scene
    name = camera_name or DEFAULT_TOUR_CAMERA
    obj = bpy.data.objects.get(name)
    if obj is not None and obj.type != "CAMERA":
        raise ValueError(f"camera name {name!r}: an object of that name is a {obj.type.lower()}, not a camera")
    if obj is None:
        obj = bpy.data.objects.new(name, bpy.data.cameras.new(name))
    if obj.name not in scene.collection.all_objects:
        scene.collection.objects.link(obj)
    obj["gait_tour"] = True
    _camera_data(obj.data, tour["vertical_fov"], request.scale_length)
    obj.animation_data_clear()
    obj.rotation_mode = "XYZ"
    path = sample_path(tour, request.fps)
    start = request.frame_start
    for f, pose in enumerate(path):
        location, rotation = convert.pose_to_blender(pose, request.scale_length)
        obj.location = location
        obj.rotation_euler = rotation
        obj.keyframe_insert("location", frame=start + f)
        obj.keyframe_insert("rotation_euler", frame=start + f)
    for fcurve in obj.animation_data.action.fcurves:
        for key in fcurve.keyframe_points:
            key.interpolation = "LINEAR"
    for marker in [m for m in scene.timeline_markers if m.name.startswith(MARKER_PREFIX)]:
        scene.timeline_markers.remove(marker)
    # Keyframe k is dense frame k * (frames_between + 1).
    step_s = (len(tour["frames"]) - 1) / (len(tour["keyframes"]) - 1) / float(tour["fps"])
    for k, key in enumerate(tour["keyframes"]):
        marker = scene.timeline_markers.new(f"{MARKER_PREFIX}{k + 1:02d} {key['aesthetic']:.3f}", frame=start + int(round(k * step_s * request.fps)))
        marker.camera = obj
    text = bpy.data.texts.get(f"{name}.json") or bpy.data.texts.new(f"{name}.json")
    text.from_string(json.dumps(tour, indent=1))
    if make_active:
        scene.camera = obj
        scene.frame_end = start + len(path) - 1
    scene.frame_set(scene.frame_current)
    return obj


def apply_shots(context, shots: list, request: Request):
    """Writes shots into the collection "GAIT Shots" (main thread; made if missing, its
    earlier shot cameras removed): one camera per shot, best first, named
    "GAIT Shot N <score>". Returns the camera objects."""
    import bpy

    scene = context.scene
    collection = bpy.data.collections.get(SHOTS_COLLECTION) or bpy.data.collections.new(SHOTS_COLLECTION)
    if collection not in scene.collection.children_recursive:
        scene.collection.children.link(collection)
    for old in [o for o in collection.objects if o.get("gait_shot")]:
        bpy.data.objects.remove(old, do_unlink=True)
    cameras = []
    for i, shot in enumerate(shots):
        name = f"GAIT Shot {i + 1} {shot['score']:.3f}"
        obj = bpy.data.objects.new(name, bpy.data.cameras.new(name))
        obj["gait_shot"] = True
        obj["gait_score"] = float(shot["score"])
        _camera_data(obj.data, shot["vertical_fov"], request.scale_length)
        location, rotation = convert.pose_to_blender(pose_of(shot["pose"]), request.scale_length)
        obj.rotation_mode = "XYZ"
        obj.location = location
        obj.rotation_euler = rotation
        collection.objects.link(obj)
        cameras.append(obj)
    return cameras

#!/usr/bin/env python3
"""Batch-author GAIT camera layers for every USD asset under a folder.

FOLDER is an asset library: the ``.usd``, ``.usda``, ``.usdc`` and ``.usdz`` files below
it (recursively, in sorted order). An asset is a ROOT layer, not each file it is made of:
every file's composition dependencies (sublayers, references and payloads, read with
pxr's Sdf, relative paths resolved against the file's folder) are collected, and a file
that another file of the library depends on is a PART of an asset, reported as skipped
("part of teapot/teapot.usda") and never planned. A library split the usual way::

    teapot/teapot.usda              root: payload = @./teapot_payload.usda@
    teapot/teapot_payload.usda      part: subLayers teapot_materials.usda, references geo/...
    teapot/teapot_materials.usda    part
    teapot/geo/teapot_geometry.usda part (and whatever it references)

gets one asset, ``teapot.usda``. Paths that leave FOLDER or name no file are ignored;
files inside a ``.usdz`` are the package's own. ``--pattern GLOB`` (repeatable) selects
the roots explicitly instead: exactly the files matching a pattern are planned, whatever
depends on them, and no dependencies are read.

An asset may use any file of the library: FOLDER is gait's ``asset_root``, so
``../common/materials.usda`` next to its folder is fine, and an asset using a file
outside FOLDER is refused by gait's load guard (the failure names the file).

A root without geometry (pxr finds no Mesh with points and no implicit UsdGeom shape:
Cube, Sphere, Cylinder, Cone, Capsule, Plane; payloads loaded, instances expanded) is
skipped with the reason "no geometry", as is a root pxr cannot open when gait then finds
no meshes in it. For every other root this script asks the GAIT runtime for an aesthetic
camera tour and the k best distinct shots (object scenes get cameras on a shell around
the object), and writes them non-destructively into a NEW layer beside the asset,
``<stem>.gait.usda``, which sublayers the original::

    #usda 1.0
    ( subLayers = [@chair.usd@]  upAxis, metersPerUnit = the original's ... )
    def Scope "GaitCameras" {
        def Camera "Tour"      # xformOp:transform + focalLength sampled per frame
        def Camera "Shot_00"   # one still camera per shot, best first
        ...
    }

The cameras are in the asset's own up axis and units (a Z-up centimeter asset gets Z-up
centimeter cameras). Open ``<stem>.gait.usda`` instead of the asset to get the asset plus
the cameras. The original files are only read, never written; each layer is written to a
temporary name and renamed into place, so an interrupted run leaves no half-written
layer. Files named ``*.gait.usda`` (what this script writes) are never taken as input
and never make another file a part.

Contact sheets (PNG, need pillow): beside every layer a ``<stem>.gait.png`` with the
tour's 16 keyframes (time and aesthetic score under each) and the shots (score under
each, the best framed), rendered by gait at ``--thumb-size`` pixels; and one summary
sheet of the whole batch, ``--sheet FILE`` (default ``gait_summary.png`` in ``--out-dir``,
else in FOLDER), a row per asset: name, kind, units, tour return, the best shot, four
keyframes and the seconds it took; failed and skipped files get a one-line row with their
reason, the parts come last. A summary taller than 16000 pixels continues on further
pages beside it (``gait_summary_2.png``, ...). ``--no-sheets`` writes neither.

Usage::

    python usd_batch.py ASSETS/                        # CMA-ES tours, 5 shots each
    python usd_batch.py ASSETS/ --policy trained/ -k 3 # a trained policy's tours
    python usd_batch.py ASSETS/ --jobs 4 --json summary.json
    python usd_batch.py ASSETS/ --ray auto --out-dir /shared/cameras
    python usd_batch.py ASSETS/ --popsize 16 --generations 5 --start-candidates 4
    python usd_batch.py ASSETS/ --pattern '*/teapot.usda' --pattern 'chairs/*.usdc'
    python usd_batch.py ASSETS/ --object-move turntable --object-presets
    python usd_batch.py ASSETS/ --sheet review.png --thumb-size 160

``--pattern`` and ``--exclude`` match a file's path relative to FOLDER (POSIX
separators; ``*`` also crosses ``/``) or its file name; excluded files are not reported.
``--object-move orbit|turntable`` gives object scenes that camera move instead of a
planned tour; ``--object-presets`` gives them the preset shots hero, front, side and top
instead of the k best. ``--jobs N`` plans N assets at once in local worker processes;
``--ray ADDRESS`` sends them to a Ray cluster instead (every node must see the same paths
and have ``gait``, ``usd-core``, ``numpy`` and, for sheets, ``pillow`` installed).
``--out-dir`` writes the layers and sheets into another folder, mirroring the input tree;
their sublayer paths still point at the originals.

Progress goes to stderr (skipped and failed files with their reason), a summary table to
stdout: per file its status (ok, failed, skipped), reason, seconds, tour return, shots
and scene kind, then the counts and the mean seconds per planned asset. Exit status: 0
when every root with geometry got its layer (parts and roots without geometry are
skipped, not failed), 1 when at least one failed or a contact sheet could not be written
(each failure is reported with its reason and does not stop the batch), 2 for bad
arguments.

Needs Python >= 3.9, the ``gait`` module, Pixar's ``usd-core`` (``pxr``) and numpy;
``pillow`` for the contact sheets; ``ray`` only for ``--ray``.
"""

import argparse
import concurrent.futures
import fnmatch
import importlib.util
import json
import multiprocessing
import os
import sys
import tempfile
import time

USD_EXTENSIONS = (".usd", ".usda", ".usdc", ".usdz")
#: Suffix of the layers this script writes; such files are never taken as input.
LAYER_SUFFIX = ".gait.usda"
#: USD's default 35 mm aperture in tenths of a scene unit; the views are square.
APERTURE = 20.955
#: Near and far clipping distances in meters.
CLIPPING_M = (0.05, 1000.0)
ROOT_PRIM = "/GaitCameras"
TOUR_PRIM = ROOT_PRIM + "/Tour"
SHOT_PRIM = ROOT_PRIM + "/Shot_{:02d}"
RAY_MISSING = "--ray needs the ray package, which is not installed (pip install 'ray[default]')"
PILLOW_MISSING = "contact sheets need the pillow package, which is not installed (pip install pillow); or pass --no-sheets"
#: Suffix of the per-asset contact sheets, beside the layers.
SHEET_SUFFIX = ".gait.png"
#: File name of the summary sheet in --out-dir (else FOLDER) when --sheet is not given.
SUMMARY_SHEET = "gait_summary.png"
#: Reason of a root with nothing to render.
NO_GEOMETRY = "no geometry"
#: UsdGeom implicit shapes gait's importer tessellates.
IMPLICIT_SHAPES = frozenset({"Cube", "Sphere", "Cylinder", "Cone", "Capsule", "Plane"})
#: What gait says when a scene holds nothing it can render.
GAIT_NO_MESHES = "has no meshes"
#: Preset shots of --object-presets, in order.
OBJECT_PRESETS = ("hero", "front", "side", "top")
#: Keyframes per asset on the summary sheet.
SUMMARY_KEYFRAMES = 4
#: Pixel size of the views on the summary sheet.
SUMMARY_THUMB = 96
#: Rows of the summary sheet go on further pages (gait_summary_2.png, ...) past this height.
SUMMARY_PAGE_HEIGHT = 16000


class UsageError(Exception):
    """A bad command line or environment: reported with exit status 2."""


# --------------------------------------------------------------------------------------
# Command line


def parse_args(argv):
    """The command line as an argparse namespace (exits with 2 on bad arguments)."""
    parser = argparse.ArgumentParser(
        description="Author GAIT tour and shot cameras into a new USD layer beside every asset under FOLDER.",
        epilog="Exit status: 0 all assets succeeded, 1 some failed, 2 bad arguments.",
    )
    parser.add_argument("folder", help="folder searched recursively for .usd/.usda/.usdc/.usdz files")
    plan = parser.add_argument_group("tour")
    plan.add_argument("--policy", metavar="DIR", help="trained policy (policy.onnx + policy.json); without it CMA-ES plans")
    plan.add_argument("--seed", type=int, default=0, help="seed of every tour and shot search (default 0)")
    plan.add_argument("--popsize", type=positive_int, help="CMA-ES population (default: the scene's, 24 on interiors, 100 elsewhere)")
    plan.add_argument("--generations", type=positive_int, help="CMA-ES generations (default: the scene's, 6 on interiors, 20 elsewhere)")
    plan.add_argument("--start-candidates", type=positive_int, help="sampled start poses to pick from (gait's default 32)")
    plan.add_argument("--plan-size", type=positive_int, help="pixel size of the views CMA-ES scores (gait's default 120)")
    plan.add_argument("--greedy", action="store_true", help="CMA-ES one step at a time")
    plan.add_argument("--smooth", action="store_true", help="C2 spline instead of linear interpolation")
    plan.add_argument("--aesthetic-size", type=positive_int, help="pixel size of the aesthetic views (gait's default 240)")
    plan.add_argument("--object-move", choices=("orbit", "turntable"),
                      help="object scenes get this camera move instead of a planned tour")
    shots = parser.add_argument_group("shots")
    shots.add_argument("-k", "--shots", type=nonnegative_int, default=5, help="number of shot cameras (default 5)")
    shots.add_argument("--samples", type=positive_int, help="poses sampled by the shot search (gait's default 256)")
    shots.add_argument("--shot-generations", type=nonnegative_int, help="refinement rounds of the shot search (gait's default 6)")
    shots.add_argument("--min-separation", type=float, help="normalized distance between shots (gait's default 0.5)")
    shots.add_argument("--object-presets", action="store_true",
                       help="object scenes get the preset shots " + ", ".join(OBJECT_PRESETS) + " instead of the k best")
    run = parser.add_argument_group("batch")
    run.add_argument("--jobs", type=positive_int, help="assets planned in parallel by local processes (default 1)")
    run.add_argument("--ray", metavar="ADDRESS", help="run the assets on a Ray cluster (e.g. auto, ray://host:10001)")
    run.add_argument("--out-dir", help="write the layers here (mirroring FOLDER's tree) instead of beside each asset")
    run.add_argument("--exclude", action="append", default=[], metavar="GLOB",
                     help="skip assets whose path relative to FOLDER (or file name) matches GLOB; repeatable")
    run.add_argument("--pattern", action="append", default=[], metavar="GLOB",
                     help="plan exactly the files whose path relative to FOLDER (or file name) matches GLOB, "
                          "instead of the root layers found from the library's dependencies; repeatable")
    sheets = parser.add_argument_group("contact sheets")
    sheets.add_argument("--sheet", metavar="FILE",
                        help=f"summary sheet of the batch (PNG; default {SUMMARY_SHEET} in --out-dir, else in FOLDER)")
    sheets.add_argument("--no-sheets", action="store_true", help="write no contact sheets")
    sheets.add_argument("--thumb-size", type=positive_int, default=128,
                        help="pixel size of the views on the per-asset sheets (default 128)")
    run.add_argument("--json", metavar="FILE", help="also write the results, with every tour frame and shot pose, as JSON")
    args = parser.parse_args(argv)
    try:
        check_args(args)
    except UsageError as e:
        parser.error(str(e))
    return args


def positive_int(text):
    """argparse type: an integer >= 1."""
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {value}")
    return value


def nonnegative_int(text):
    """argparse type: an integer >= 0."""
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must not be negative, got {value}")
    return value


def check_args(args):
    """Checks what argparse cannot; raises UsageError."""
    if not os.path.isdir(args.folder):
        raise UsageError(f"folder {args.folder!r} does not exist or is not a directory")
    if args.policy is not None and not os.path.exists(args.policy):
        raise UsageError(f"policy {args.policy!r} does not exist")
    if args.ray is not None and args.jobs is not None:
        raise UsageError("--jobs and --ray are alternatives; give one")
    if args.ray is not None and importlib.util.find_spec("ray") is None:
        raise UsageError(RAY_MISSING)
    if args.out_dir is not None and os.path.exists(args.out_dir) and not os.path.isdir(args.out_dir):
        raise UsageError(f"--out-dir {args.out_dir!r} is not a directory")
    if args.no_sheets and args.sheet is not None:
        raise UsageError("--sheet and --no-sheets are alternatives; give one")
    if not args.no_sheets and importlib.util.find_spec("PIL") is None:
        raise UsageError(PILLOW_MISSING)
    if args.sheet is not None and os.path.isdir(args.sheet):
        raise UsageError(f"--sheet {args.sheet!r} is a directory; give a file name")


# --------------------------------------------------------------------------------------
# Finding the assets


def find_usd_files(folder):
    """Paths relative to `folder` (POSIX separators, sorted) of the USD files below it,
    leaving out this script's own layers."""
    found = []
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        for name in files:
            if not name.lower().endswith(USD_EXTENSIONS) or name.endswith(LAYER_SUFFIX):
                continue
            found.append(os.path.relpath(os.path.join(root, name), folder).replace(os.sep, "/"))
    return sorted(found)


def matches(rel, patterns):
    """Whether `rel` (or its file name) matches one of the glob patterns."""
    name = rel.rsplit("/", 1)[-1]
    return any(fnmatch.fnmatch(rel, p) or fnmatch.fnmatch(name, p) for p in patterns)


def find_assets(folder, excludes=()):
    """Paths relative to `folder` (POSIX separators, sorted) of the USD files below it,
    leaving out this script's own layers and those matching an exclude pattern."""
    return [rel for rel in find_usd_files(folder) if not matches(rel, excludes)]


def layer_dependencies(path):
    """The asset paths the layer at `path` sublayers, references or payloads, resolved to
    absolute file paths (a package's own files and unresolvable paths left out). None
    when pxr cannot read the layer."""
    from pxr import Sdf

    try:
        layer = Sdf.Layer.FindOrOpen(path)
    except Exception:  # noqa: BLE001 -- an unreadable file is a root; its load says why
        return None
    if layer is None:
        return None
    resolved = []
    for asset in layer.GetCompositionAssetDependencies():
        target = resolve_dependency(layer, path, asset)
        if target is not None:
            resolved.append(target)
    return resolved


def resolve_dependency(layer, layer_path, asset):
    """`asset` as authored in `layer` (at `layer_path`) as an absolute file path, or None:
    a file inside the layer's own package, an expression, an empty path."""
    if not asset or "`" in asset:
        return None
    absolute = layer.ComputeAbsolutePath(asset)
    if "[" in absolute and absolute.endswith("]"):
        # A package-relative path (pkg.usdz[inner.usd]): the package is the dependency.
        outer = absolute[: absolute.index("[")]
        same = os.path.normcase(os.path.abspath(outer)) == os.path.normcase(os.path.abspath(layer_path))
        return None if same else os.path.abspath(outer)
    if os.path.isabs(absolute):
        return os.path.normpath(absolute)
    if layer_path.lower().endswith(".usdz") or os.path.isabs(asset):
        return None
    # A search path pxr did not find: anchored at the layer's folder, as USD tries first.
    return os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(layer_path)), asset))


def find_parts(folder, files):
    """{relative path: the files of `files` it is part of} for every file that another
    file of the library (`files`, relative to `folder`) sublayers, references or
    payloads; it is part of the roots that reach it, or (in a cycle without a root) of
    the files that use it directly. Dependencies outside `folder` are ignored."""
    index = {os.path.normcase(os.path.realpath(os.path.join(folder, rel))): rel for rel in files}
    users = {}
    for rel in files:
        for target in layer_dependencies(os.path.join(folder, rel)) or ():
            dependency = index.get(os.path.normcase(os.path.realpath(target)))
            if dependency is not None and dependency != rel:
                users.setdefault(dependency, set()).add(rel)
    parts = {}
    for part in sorted(users):
        roots, seen, stack = set(), {part}, list(users[part])
        while stack:
            user = stack.pop()
            if user in seen:
                continue
            seen.add(user)
            if user in users:
                stack.extend(users[user])
            else:
                roots.add(user)
        parts[part] = sorted(roots or users[part])
    return parts


def part_reason(owners, shown=2):
    """ "part of a.usda, b.usda and 3 more" """
    text = "part of " + ", ".join(owners[:shown])
    if len(owners) > shown:
        text += f" and {len(owners) - shown} more"
    return text


def layer_path_for(folder, rel, out_dir=None):
    """Where the camera layer of asset `rel` goes: beside it, or at the same relative
    place under `out_dir`."""
    directory, name = os.path.split(rel)
    stem = os.path.splitext(name)[0]
    base = folder if out_dir is None else out_dir
    return os.path.abspath(os.path.join(base, directory, stem + LAYER_SUFFIX))


def sheet_path_for(layer_path):
    """The per-asset contact sheet beside a camera layer: <stem>.gait.png."""
    return layer_path[: -len(LAYER_SUFFIX)] + SHEET_SUFFIX


def summary_sheet_path(args):
    """--sheet, else gait_summary.png in --out-dir, else in FOLDER."""
    if args.sheet is not None:
        return os.path.abspath(args.sheet)
    return os.path.abspath(os.path.join(args.out_dir if args.out_dir is not None else args.folder, SUMMARY_SHEET))


def select_assets(args):
    """(roots to plan, skipped results of the parts), both sorted; excluded files are in
    neither. With --pattern the roots are the matching files and nothing is a part."""
    files = find_usd_files(args.folder)
    reported = [rel for rel in files if not matches(rel, args.exclude)]
    if args.pattern:
        return [rel for rel in reported if matches(rel, args.pattern)], []
    parts = find_parts(args.folder, files)
    roots = [rel for rel in reported if rel not in parts]
    skipped_parts = [
        skipped({"asset": rel, "path": os.path.abspath(os.path.join(args.folder, rel))}, part_reason(parts[rel]), 0.0)
        for rel in reported if rel in parts
    ]
    return roots, skipped_parts


def make_jobs(args, assets):
    """One picklable job dict per asset, with the planning options every worker needs."""
    options = planning_options(args)
    jobs = []
    for rel in assets:
        layer = layer_path_for(args.folder, rel, args.out_dir)
        jobs.append({
            "asset": rel,
            "path": os.path.abspath(os.path.join(args.folder, rel)),
            "layer": layer,
            "sheet": None if args.no_sheets else sheet_path_for(layer),
            "library": os.path.abspath(args.folder),
            "options": options,
        })
    return jobs


def planning_options(args):
    """The gait keyword arguments chosen on the command line (unset ones keep gait's
    defaults)."""
    tour = {"seed": args.seed}
    if args.policy is None:
        tour.update(popsize=args.popsize, generations=args.generations)
        if args.greedy:
            tour["greedy"] = True
        if args.plan_size is not None:
            tour["plan_size"] = args.plan_size
    if args.start_candidates is not None:
        tour["start_candidates"] = args.start_candidates
    if args.smooth:
        tour["smooth"] = True
    shots = {"seed": args.seed}
    for key, value in (("samples", args.samples), ("generations", args.shot_generations), ("min_separation", args.min_separation)):
        if value is not None:
            shots[key] = value
    scene = {} if args.aesthetic_size is None else {"aesthetic_size": args.aesthetic_size}
    policy = None if args.policy is None else os.path.abspath(args.policy)
    return {"tour": tour, "shots": shots, "k": args.shots, "scene": scene, "policy": policy,
            "object_move": args.object_move, "object_presets": args.object_presets, "thumb_size": args.thumb_size}


def split_collisions(jobs):
    """(jobs to run, failed results) where two assets would write the same layer (e.g.
    a.usd and a.usda in one folder): the first in sorted order keeps it."""
    owners = {}
    runnable, failed = [], []
    for job in jobs:
        first = owners.setdefault(job["layer"], job["asset"])
        if first == job["asset"]:
            runnable.append(job)
        else:
            reason = f"its layer {os.path.basename(job['layer'])} is already written for {first}"
            failed.append(failure(job, reason, 0.0))
    return runnable, failed


# --------------------------------------------------------------------------------------
# One asset (runs in a worker process or on a Ray node)

_POLICIES = {}


def process_asset(job):
    """Plans and authors one asset; never raises: a failure is reported in the result."""
    start = time.perf_counter()
    try:
        result = author_asset(job)
    except Exception as e:  # noqa: BLE001 -- any failure is this asset's, not the batch's
        return failure(job, one_line(e), time.perf_counter() - start)
    result["seconds"] = time.perf_counter() - start
    return result


def author_asset(job):
    """Loads the asset, plans its tour and shots, writes its camera layer and its contact
    sheet; a root without geometry is skipped."""
    start = time.perf_counter()
    geometry = has_geometry(job["path"])
    if geometry is False:
        return skipped(job, NO_GEOMETRY, time.perf_counter() - start)
    import gait

    options = job["options"]
    load_options = dict(options["scene"])
    if job.get("library"):
        # Its layers and textures may lie anywhere in the library (../shared/materials.usda).
        load_options["asset_root"] = job["library"]
    try:
        scene = gait.Scene.load(job["path"], **load_options)
    except gait.GaitError as e:
        # pxr could not tell (it could not open the stage); gait found nothing to render.
        if geometry is None and GAIT_NO_MESHES in str(e):
            return skipped(job, NO_GEOMETRY, time.perf_counter() - start)
        raise
    is_object = scene.kind == "object"
    if is_object and options.get("object_move"):
        tour = gait.suggest_tour(scene, camera_move=options["object_move"])
    else:
        policy = load_policy(gait, options["policy"])
        tour = gait.suggest_tour(scene, policy=policy, **options["tour"])
    if is_object and options.get("object_presets"):
        shots = gait.suggest_shots(scene, presets=list(OBJECT_PRESETS))
    else:
        shots = gait.suggest_shots(scene, options["k"], **options["shots"]) if options["k"] > 0 else []
    units = stage_units(job["path"])
    z_up = units["up_axis"] == "Z"
    mpu = units["meters_per_unit"]
    tour_matrices = gait.camera_matrices(poses_array(tour["frames"]), z_up=z_up, meters_per_unit=mpu)
    shot_matrices = gait.camera_matrices(poses_array([s["pose"] for s in shots]), z_up=z_up, meters_per_unit=mpu) if shots else []
    text = build_layer(
        sublayer=sublayer_path(job["layer"], job["path"]),
        units=units,
        fps=float(tour["fps"]),
        tour_matrices=tour_matrices,
        shot_matrices=shot_matrices,
        focal_length=gait.focal_length(APERTURE),
        note={"asset": os.path.basename(job["path"]), "tourSource": str(tour.get("source", "")),
              "tourReturn": float(tour["total_return"]), "seed": int(options["tour"]["seed"]),
              "sceneKind": scene.kind},
        shot_notes=[{k: v for k, v in (("score", s.get("score")), ("preset", s.get("preset"))) if v is not None} for s in shots],
    )
    write_atomically(job["layer"], text)
    result = {
        "asset": job["asset"], "path": job["path"], "layer": job["layer"], "status": "ok", "reason": None,
        "tour_return": float(tour["total_return"]), "shots": len(shots), "stage": units, "kind": scene.kind,
        "sheet": None,
        "tour": {"source": tour.get("source"), "fps": tour["fps"], "total_return": tour["total_return"], "frames": tour["frames"]},
        "shot_poses": [{"pose": s["pose"], "score": s.get("score"), **({"preset": s["preset"]} if s.get("preset") else {})}
                       for s in shots],
    }
    if job.get("sheet"):
        try:
            views = render_views(scene, tour, shots, options.get("thumb_size", 128))
            header = asset_header(job, scene, units, tour, shots, time.perf_counter() - start)
            write_png_atomically(job["sheet"], asset_sheet(header, views))
            result["sheet"] = job["sheet"]
            result["_thumbs"] = summary_thumbs(views)
        except Exception as e:  # noqa: BLE001 -- the layer is written; the sheet's failure is reported
            result["reason"] = "contact sheet failed: " + one_line(e)
    return result


def has_geometry(path):
    """True when the composed stage (payloads loaded, instances expanded) holds a Mesh
    with points or an implicit UsdGeom shape, False when it holds neither, None when pxr
    cannot open it."""
    from pxr import Usd, UsdGeom

    try:
        stage = Usd.Stage.Open(path, Usd.Stage.LoadAll)
    except Exception:  # noqa: BLE001 -- the gait load reports why
        return None
    if stage is None:
        return None
    for prim in stage.Traverse(Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
        if prim.GetTypeName() in IMPLICIT_SHAPES:
            return True
        if prim.IsA(UsdGeom.Mesh):
            points = UsdGeom.Mesh(prim).GetPointsAttr().Get(Usd.TimeCode.EarliestTime())
            if points is not None and len(points) > 0:
                return True
    return False


def load_policy(gait, path):
    """The policy at `path` (None for CMA-ES), loaded once per process."""
    if path is None:
        return None
    if path not in _POLICIES:
        _POLICIES[path] = gait.Policy.load(path, any_scene=True)
    return _POLICIES[path]


def failure(job, reason, seconds):
    """The result of an asset that got no layer."""
    return {"asset": job["asset"], "path": job["path"], "layer": None, "status": "failed", "reason": reason,
            "seconds": seconds, "tour_return": None, "shots": None, "kind": None, "sheet": None}


def skipped(job, reason, seconds):
    """The result of a file that is not planned: a part of an asset, a root without
    geometry."""
    return dict(failure(job, reason, seconds), status="skipped")


def one_line(error):
    """An exception's message on one line (its type name when it has none)."""
    text = " ".join(str(error).split())
    return text or type(error).__name__


def poses_array(poses):
    """gait's pose dicts {"position": [x, y, z], "yaw", "pitch"} as an (N, 5) array."""
    import numpy as np

    rows = [(*p["position"], p["yaw"], p["pitch"]) for p in poses]
    return np.asarray(rows, dtype=np.float64).reshape(len(rows), 5)


# --------------------------------------------------------------------------------------
# USD authoring (pxr only)


def stage_units(path):
    """The ORIGINAL stage's upAxis, metersPerUnit and defaultPrim, as pxr reads them
    (USD's fallbacks where they are not authored)."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(path, Usd.Stage.LoadNone)
    if stage is None:
        raise RuntimeError(f"{path}: pxr cannot open the stage")
    root = stage.GetRootLayer()
    return {
        "up_axis": str(UsdGeom.GetStageUpAxis(stage)),
        "meters_per_unit": float(UsdGeom.GetStageMetersPerUnit(stage)),
        "default_prim": root.defaultPrim or None,
    }


def sublayer_path(layer_path, asset_path):
    """The asset's path as the layer's sublayer: relative to the layer's folder (POSIX
    separators), absolute when no relative path exists (another drive)."""
    try:
        rel = os.path.relpath(asset_path, os.path.dirname(layer_path))
    except ValueError:
        return os.path.abspath(asset_path).replace(os.sep, "/")
    return rel.replace(os.sep, "/")


def build_layer(sublayer, units, fps, tour_matrices, shot_matrices, focal_length, note=None, shot_notes=None):
    """The text of a camera layer over `sublayer`.

    `tour_matrices` and `shot_matrices` are (N, 4, 4) camera-to-stage matrices in USD's
    row-vector layout (gait.camera_matrices); the tour camera gets one time sample per
    matrix at time codes 0 .. N-1, `fps` per second. `units` holds the original stage's
    up_axis, meters_per_unit and default_prim, which the layer repeats. `shot_notes`
    (one dict per shot: score, preset) go into each shot camera's customData."""
    from pxr import Sdf, Usd, UsdGeom

    layer = Sdf.Layer.CreateAnonymous("gait.usda")
    stage = Usd.Stage.Open(layer)
    set_stage_metadata(stage, units, fps, len(tour_matrices))
    UsdGeom.Scope.Define(stage, ROOT_PRIM)
    tour = define_camera(stage, TOUR_PRIM, units["meters_per_unit"])
    author_tour(tour, tour_matrices, focal_length)
    for i, matrix in enumerate(shot_matrices):
        shot = define_camera(stage, SHOT_PRIM.format(i), units["meters_per_unit"])
        shot.CreateFocalLengthAttr(focal_length)
        shot.AddTransformOp().Set(to_matrix(matrix))
        if shot_notes and i < len(shot_notes) and shot_notes[i]:
            shot.GetPrim().SetCustomDataByKey("gait", {k: (float(v) if k == "score" else str(v)) for k, v in shot_notes[i].items()})
    # Drop the stage before adding the sublayer: an anonymous layer cannot resolve a
    # relative path, and the text does not need the composed original anyway.
    del stage
    if units.get("default_prim"):
        layer.defaultPrim = units["default_prim"]
    layer.documentation = "GAIT tour and shot cameras over " + sublayer
    if note:
        layer.customLayerData = {"gaitUsdBatch": dict(note)}
    layer.subLayerPaths.append(sublayer)
    return layer.ExportToString()


def set_stage_metadata(stage, units, fps, frames):
    """The original's upAxis and metersPerUnit; the tour's time range and rate."""
    from pxr import UsdGeom

    # UsdGeom.SetStageUpAxis refuses anything but Y and Z; the original's value is
    # repeated as it is, whatever it says.
    stage.SetMetadata(UsdGeom.Tokens.upAxis, units["up_axis"])
    stage.SetMetadata(UsdGeom.Tokens.metersPerUnit, units["meters_per_unit"])
    stage.SetTimeCodesPerSecond(fps)
    stage.SetFramesPerSecond(fps)
    stage.SetStartTimeCode(0)
    stage.SetEndTimeCode(max(frames - 1, 0))


def define_camera(stage, path, meters_per_unit):
    """A square perspective camera (60 degrees vertical with gait's focal length) with
    GAIT's clipping range in stage units."""
    from pxr import Gf, UsdGeom

    camera = UsdGeom.Camera.Define(stage, path)
    camera.CreateProjectionAttr(UsdGeom.Tokens.perspective)
    camera.CreateHorizontalApertureAttr(APERTURE)
    camera.CreateVerticalApertureAttr(APERTURE)
    near, far = (d / meters_per_unit for d in CLIPPING_M)
    camera.CreateClippingRangeAttr(Gf.Vec2f(near, far))
    return camera


def author_tour(camera, matrices, focal_length):
    """One xformOp:transform and focalLength sample per dense frame."""
    from pxr import Usd

    transform = camera.AddTransformOp()
    focal = camera.CreateFocalLengthAttr()
    for i, matrix in enumerate(matrices):
        time = Usd.TimeCode(i)
        transform.Set(to_matrix(matrix), time)
        focal.Set(focal_length, time)


def to_matrix(rows):
    """A 4x4 array (USD's row-vector layout) as Gf.Matrix4d."""
    from pxr import Gf

    return Gf.Matrix4d([[float(v) for v in row] for row in rows])


def write_atomically(path, text):
    """Writes `text` to a temporary file beside `path`, then renames it over `path`."""
    write_bytes_atomically(path, text.encode("utf-8"))


def write_bytes_atomically(path, data):
    """Writes `data` to a temporary file beside `path`, then renames it over `path`."""
    directory = os.path.dirname(path)
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        # mkstemp makes the file private; give it the mode a plain open() would.
        os.chmod(tmp, 0o666 & ~current_umask())
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise


def current_umask():
    """The process's umask (read by setting it and restoring it)."""
    mask = os.umask(0o022)
    os.umask(mask)
    return mask


# --------------------------------------------------------------------------------------
# Contact sheets (pillow)

SHEET_BACKGROUND = (34, 36, 40)
SHEET_TEXT = (228, 230, 234)
SHEET_DIM = (150, 154, 162)
SHEET_BEST = (236, 190, 60)
STATUS_COLORS = {"ok": (120, 200, 120), "failed": (235, 95, 85), "skipped": (150, 154, 162)}
MARGIN = 12
GAP = 8
SHEET_COLUMNS = 8


def render_views(scene, tour, shots, size):
    """The tour's keyframes and the shots rendered at `size` pixels: {"keyframes":
    [(rgb, [label lines])], "shots": [(rgb, [label lines])], "best": index of the best
    scored shot or None, "presets": whether the shots are presets}, rgb (size, size, 3)
    uint8."""
    keyframes = tour["keyframes"]
    poses = [k["pose"] for k in keyframes] + [s["pose"] for s in shots]
    rgb = scene.render(poses_array(poses), size)["rgb"]
    fps = float(tour["fps"])
    step = tour.get("frames_between")
    scores = [s.get("score") if s.get("score") is not None else -1.0 for s in shots]
    best = max(range(len(shots)), key=lambda i: scores[i]) if shots else None
    views = {"keyframes": [], "shots": [], "best": best, "presets": any(s.get("preset") for s in shots)}
    for i, key in enumerate(keyframes):
        if step is not None:
            t = i * (int(step) + 1) / fps
        else:
            t = i * float(tour.get("duration_s", 0.0)) / max(len(keyframes) - 1, 1)
        aesthetic = key.get("aesthetic")
        second = "" if aesthetic is None else f"aesthetic {aesthetic:.2f}"
        views["keyframes"].append((rgb[i], [f"k{i:02d}  {t:.1f} s", second]))
    for i, shot in enumerate(shots):
        score = shot.get("score")
        name = f"Shot_{i:02d}" + (f" {shot['preset']}" if shot.get("preset") else "")
        views["shots"].append((rgb[len(keyframes) + i], [name, "" if score is None else f"score {score:.3f}"]))
    return views


def asset_header(job, scene, units, tour, shots, seconds):
    """The title lines of an asset's sheet."""
    best = max((s.get("score") or 0.0 for s in shots), default=None)
    return [
        job["asset"],
        f"{scene.kind} scene, {scene.mesh_count} meshes, {scene.triangle_count} triangles; upAxis {units['up_axis']}, "
        f"metersPerUnit {units['meters_per_unit']:g}",
        f"tour {tour.get('source')} return {float(tour['total_return']):.3f}, {len(tour['frames'])} frames at "
        f"{float(tour['fps']):g} fps; {len(shots)} shots" + ("" if best is None else f", best {best:.3f}")
        + f"; planned in {seconds:.1f} s",
    ]


def sheet_font(size):
    """Pillow's default font at `size` pixels (the bitmap font where FreeType is missing)."""
    from PIL import ImageFont

    try:
        return ImageFont.load_default(size=size)
    except (TypeError, OSError, ImportError):
        return ImageFont.load_default()


def fit_text(draw, text, font, width, left=False):
    """`text` shortened with "..." (at its end, or at its start when `left`) to fit
    `width` pixels."""
    if draw.textlength(text, font=font) <= width:
        return text
    lo, hi = 0, len(text)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        candidate = "..." + text[len(text) - mid:] if left else text[:mid] + "..."
        if draw.textlength(candidate, font=font) <= width:
            lo = mid
        else:
            hi = mid - 1
    return "..." + text[len(text) - lo:] if left else text[:lo] + "..."


def draw_header(draw, lines, title, small, inner, title_h, line_h):
    """Draws a sheet's first line in the title font and the others dimmed below it, from
    the top margin; returns the y where the sheet's body starts."""
    y = MARGIN
    draw.text((MARGIN, y), fit_text(draw, lines[0], title, inner, left=True), font=title, fill=SHEET_TEXT)
    y += title_h
    for text in lines[1:]:
        draw.text((MARGIN, y), fit_text(draw, text, small, inner), font=small, fill=SHEET_DIM)
        y += line_h
    return y + GAP


def tile_grid(draw, image, tiles, top, size, font, line_h, best=None):
    """Pastes (rgb, label lines) tiles in rows of SHEET_COLUMNS from `top`; returns the
    y below them. Tile `best` gets a frame."""
    from PIL import Image

    label_h = 2 * line_h + 4
    for i, (rgb, labels) in enumerate(tiles):
        row, col = divmod(i, SHEET_COLUMNS)
        x = MARGIN + col * (size + GAP)
        y = top + row * (size + label_h + GAP)
        image.paste(Image.fromarray(rgb), (x, y))
        if i == best:
            draw.rectangle([x - 3, y - 3, x + size + 2, y + size + 2], outline=SHEET_BEST, width=3)
        for j, text in enumerate(labels):
            draw.text((x, y + size + 3 + j * line_h), fit_text(draw, text, font, size), font=font,
                      fill=SHEET_TEXT if j == 0 else SHEET_DIM)
    rows = -(-len(tiles) // SHEET_COLUMNS)
    return top + rows * (size + label_h + GAP)


def asset_sheet(header, views):
    """An asset's contact sheet (PIL image): title lines, the tour's keyframes, the shots
    (the best scored framed)."""
    from PIL import Image, ImageDraw

    tiles = views["keyframes"] + views["shots"]
    size = tiles[0][0].shape[0] if tiles else 128
    title, small = sheet_font(16), sheet_font(12)
    line_h, title_h = 15, 20
    label_h = 2 * line_h + 4
    width = 2 * MARGIN + SHEET_COLUMNS * size + (SHEET_COLUMNS - 1) * GAP
    width = max(width, 640)
    rows = lambda n: -(-n // SHEET_COLUMNS)  # noqa: E731
    section_h = title_h + 4
    height = (MARGIN + title_h + 2 * line_h + GAP
              + section_h + rows(len(views["keyframes"])) * (size + label_h + GAP)
              + section_h + max(rows(len(views["shots"])), 1) * (size + label_h + GAP) + MARGIN)
    image = Image.new("RGB", (width, height), SHEET_BACKGROUND)
    draw = ImageDraw.Draw(image)
    inner = width - 2 * MARGIN
    y = draw_header(draw, header, title, small, inner, title_h, line_h)
    draw.text((MARGIN, y), f"Tour: {len(views['keyframes'])} keyframes", font=title, fill=SHEET_TEXT)
    y = tile_grid(draw, image, views["keyframes"], y + section_h, size, small, line_h)
    if not views["shots"]:
        shots_title = "Shots: none"
    elif views.get("presets"):
        shots_title = f"Shots: {len(views['shots'])} presets, the best scored framed"
    else:
        shots_title = f"Shots: {len(views['shots'])}, best first"
    draw.text((MARGIN, y), shots_title, font=title, fill=SHEET_TEXT)
    tile_grid(draw, image, views["shots"], y + section_h, size, small, line_h, best=views.get("best"))
    return image


def summary_thumbs(views):
    """What the summary sheet shows of an asset: the best shot and SUMMARY_KEYFRAMES
    keyframes spread over the tour, as (rgb, label) pairs (picklable, for workers)."""
    keys = views["keyframes"]
    if keys:
        count = min(SUMMARY_KEYFRAMES, len(keys))
        picks = sorted({round(i * (len(keys) - 1) / max(count - 1, 1)) for i in range(count)})
    else:
        picks = []
    best = None
    if views["shots"]:
        rgb, labels = views["shots"][views.get("best") or 0]
        best = (thumbnail(rgb, SUMMARY_THUMB), labels[1] or labels[0])
    return {"best": best, "keyframes": [(thumbnail(keys[i][0], SUMMARY_THUMB), keys[i][1][0]) for i in picks]}


def thumbnail(rgb, size):
    """An (N, N, 3) uint8 view resized to (size, size, 3)."""
    import numpy as np
    from PIL import Image

    if rgb.shape[0] == size:
        return rgb
    return np.asarray(Image.fromarray(rgb).resize((size, size), Image.LANCZOS))


SUMMARY_LINE_H = 15
SUMMARY_TEXT_ROW_H = 18
SUMMARY_THUMB_ROW_H = SUMMARY_THUMB + SUMMARY_LINE_H + 4 + GAP


def summary_pages(results, thumbs, page_height=SUMMARY_PAGE_HEIGHT):
    """The summary's rows, the roots (sorted) then the parts, split into pages of at most
    `page_height` pixels of rows (at least one row a page)."""
    rows = [r for r in results if not is_part(r)] + [r for r in results if is_part(r)]
    pages, page, height = [], [], 0
    for r in rows:
        h = SUMMARY_THUMB_ROW_H if thumbs.get(r["asset"]) else SUMMARY_TEXT_ROW_H
        if page and height + h > page_height:
            pages.append(page)
            page, height = [], 0
        page.append(r)
        height += h
    if page or not pages:
        pages.append(page)
    return pages


def summary_sheet(title_lines, results, thumbs, size=SUMMARY_THUMB):
    """A page of the batch's summary sheet (PIL image): per planned asset a row with its
    name, kind, units and tour return, the best shot, a few keyframes and its seconds;
    per failed or skipped root a line with its reason; then the parts, a line each."""
    from PIL import Image, ImageDraw

    title, small, big = sheet_font(16), sheet_font(12), sheet_font(18)
    line_h, title_h, text_row_h = SUMMARY_LINE_H, 20, SUMMARY_TEXT_ROW_H
    info_w, seconds_w = 330, 90
    thumb_row_h = size + line_h + 4 + GAP
    width = 2 * MARGIN + info_w + (1 + SUMMARY_KEYFRAMES) * (size + GAP) + GAP + seconds_w
    parts = [r for r in results if is_part(r)]
    roots = [r for r in results if not is_part(r)]
    rich = [r for r in roots if thumbs.get(r["asset"])]
    height = (MARGIN + title_h + line_h * (len(title_lines) - 1) + GAP + line_h + 4
              + len(rich) * thumb_row_h + (len(results) - len(rich)) * text_row_h
              + (line_h + 8 if parts else 0) + MARGIN)
    image = Image.new("RGB", (width, height), SHEET_BACKGROUND)
    draw = ImageDraw.Draw(image)
    inner = width - 2 * MARGIN
    y = draw_header(draw, title_lines, title, small, inner, title_h, line_h)
    thumbs_x = MARGIN + info_w
    seconds_x = thumbs_x + (1 + SUMMARY_KEYFRAMES) * (size + GAP) + GAP
    for x, text in ((MARGIN, "asset"), (thumbs_x, "best shot"), (thumbs_x + size + GAP, "tour keyframes"), (seconds_x, "seconds")):
        draw.text((x, y), text, font=small, fill=SHEET_DIM)
    y += line_h + 4
    draw.line([MARGIN, y - 2, width - MARGIN, y - 2], fill=(70, 72, 78))
    for r in roots + parts:
        if parts and r is parts[0]:
            y += 4
            draw.text((MARGIN, y), f"parts: {len(parts)} files other files of the library sublayer, reference or payload "
                      "(skipped, not assets)", font=small, fill=SHEET_DIM)
            y += line_h + 4
        color = STATUS_COLORS.get(r["status"], SHEET_TEXT)
        shown = thumbs.get(r["asset"])
        if not shown:
            label = f"{r['status']:<8}"
            draw.text((MARGIN, y + 2), label, font=small, fill=color)
            x = MARGIN + 64
            name = fit_text(draw, r["asset"], small, info_w - 72, left=True)
            draw.text((x, y + 2), name, font=small, fill=SHEET_TEXT)
            reason = r.get("reason") or ""
            draw.text((thumbs_x, y + 2), fit_text(draw, reason, small, seconds_x - thumbs_x - GAP), font=small, fill=SHEET_DIM)
            if not is_part(r):
                draw.text((seconds_x, y + 2), f"{r['seconds']:.1f} s", font=small, fill=SHEET_DIM)
            y += text_row_h
            continue
        draw.text((MARGIN, y), fit_text(draw, r["asset"], small, info_w - GAP, left=True), font=small, fill=SHEET_TEXT)
        stage = r.get("stage") or {}
        lines = [
            (f"{r['status']}  {r.get('kind') or ''} scene", color),
            (f"upAxis {stage.get('up_axis', '?')}, metersPerUnit {stage.get('meters_per_unit', 0):g}", SHEET_DIM),
            (f"tour {(r.get('tour') or {}).get('source', '')} return {r['tour_return']:.3f}", SHEET_DIM),
            (f"{r['shots']} shots", SHEET_DIM),
        ]
        if r.get("reason"):
            lines.append((r["reason"], STATUS_COLORS["failed"]))
        for j, (text, fill) in enumerate(lines):
            draw.text((MARGIN, y + (j + 1) * line_h), fit_text(draw, text, small, info_w - GAP), font=small, fill=fill)
        tiles = ([shown["best"]] if shown["best"] else [None]) + list(shown["keyframes"])
        for i, tile in enumerate(tiles):
            if tile is None:
                continue
            rgb, label = tile
            x = thumbs_x + i * (size + GAP) + (GAP if i > 0 else 0)
            image.paste(Image.fromarray(rgb).resize((size, size), Image.LANCZOS), (x, y))
            if i == 0:
                draw.rectangle([x - 2, y - 2, x + size + 1, y + size + 1], outline=SHEET_BEST, width=2)
            draw.text((x, y + size + 2), fit_text(draw, label, small, size), font=small, fill=SHEET_DIM)
        draw.text((seconds_x, y + size // 2 - 10), f"{r['seconds']:.1f} s", font=big, fill=SHEET_TEXT)
        y += thumb_row_h
    return image


def write_png_atomically(path, image):
    """Saves a PIL image as PNG under a temporary name beside `path`, then renames it."""
    import io

    buffer = io.BytesIO()
    image.save(buffer, format="PNG", optimize=True)
    write_bytes_atomically(path, buffer.getvalue())


# --------------------------------------------------------------------------------------
# Running the batch


def run_batch(jobs, jobs_count, ray_address, on_done):
    """Runs every job in-process, in local worker processes or on Ray; calls
    on_done(index, result) as each finishes."""
    if ray_address is not None:
        run_on_ray(jobs, ray_address, on_done)
    elif jobs_count > 1 and len(jobs) > 1:
        run_in_processes(jobs, jobs_count, on_done)
    else:
        for i, job in enumerate(jobs):
            on_done(i, process_asset(job))


def run_in_processes(jobs, workers, on_done):
    """A local process pool; each worker imports gait itself. Spawned, not forked, so
    no renderer state of the parent is shared."""
    context = multiprocessing.get_context("spawn")
    with concurrent.futures.ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=context) as pool:
        futures = {pool.submit(process_asset, job): i for i, job in enumerate(jobs)}
        for future in concurrent.futures.as_completed(futures):
            i = futures[future]
            on_done(i, result_of(future.result, jobs[i]))


def run_on_ray(jobs, address, on_done):
    """One Ray task per asset on the cluster at `address`."""
    try:
        import ray
    except ImportError:
        raise UsageError(RAY_MISSING) from None
    ray.init(address=address, ignore_reinit_error=True)
    try:
        task = ray.remote(process_asset)
        pending = {task.remote(job): i for i, job in enumerate(jobs)}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for ref in done:
                i = pending.pop(ref)
                on_done(i, result_of(lambda: ray.get(ref), jobs[i]))
    finally:
        ray.shutdown()


def result_of(get, job):
    """get()'s result, or a failure when the worker itself died."""
    try:
        return get()
    except Exception as e:  # noqa: BLE001 -- a crashed worker fails its asset only
        return failure(job, "worker failed: " + one_line(e), 0.0)


# --------------------------------------------------------------------------------------
# Reporting


class Progress:
    """Per finished asset: a redrawn text bar on a terminal, else one line each."""

    def __init__(self, total, stream=sys.stderr):
        self.total = total
        self.done = 0
        self.stream = stream
        self.tty = stream.isatty()

    def update(self, result):
        self.done += 1
        if self.tty:
            width = 30
            filled = width * self.done // max(self.total, 1)
            bar = "#" * filled + "-" * (width - filled)
            self.stream.write(f"\r[{bar}] {self.done}/{self.total} {result['asset'][:40]:<40}")
            if self.done == self.total:
                self.stream.write("\n")
        else:
            line = f"[{self.done}/{self.total}] {result['status']:<7} {result['asset']} ({result['seconds']:.1f} s)"
            if result.get("reason"):
                line += ": " + result["reason"]
            self.stream.write(line + "\n")
        self.stream.flush()


def summary_table(results):
    """The results as an aligned text table."""
    header = ("asset", "status", "reason", "seconds", "tour return", "shots", "kind")
    rows = [
        (
            r["asset"],
            r["status"],
            r["reason"] or "",
            f"{r['seconds']:.2f}",
            "" if r["tour_return"] is None else f"{r['tour_return']:.3f}",
            "" if r["shots"] is None else str(r["shots"]),
            r.get("kind") or "",
        )
        for r in results
    ]
    widths = [max(len(str(row[c])) for row in [header] + rows) for c in range(len(header))]
    right = {3, 4, 5}

    def line(row):
        cells = [str(v).rjust(w) if c in right else str(v).ljust(w) for c, (v, w) in enumerate(zip(row, widths))]
        return "  ".join(cells).rstrip()

    out = [line(header), line(tuple("-" * w for w in widths))]
    out.extend(line(row) for row in rows)
    return "\n".join(out)


def is_part(result):
    """Whether a result is a part's (skipped: part of another file)."""
    return result["status"] == "skipped" and (result["reason"] or "").startswith("part of ")


def counts(results):
    """{"files", "assets" (roots), "done", "failed", "no_geometry", "parts", "sheet_failed"}."""
    parts = sum(is_part(r) for r in results)
    return {
        "files": len(results),
        "assets": len(results) - parts,
        "done": sum(r["status"] == "ok" for r in results),
        "failed": sum(r["status"] == "failed" for r in results),
        "no_geometry": sum(r["status"] == "skipped" and r["reason"] == NO_GEOMETRY for r in results),
        "parts": parts,
        "sheet_failed": sum(r["status"] == "ok" and bool(r["reason"]) for r in results),
    }


def totals_line(results, wall_s):
    c = counts(results)
    done = [r["seconds"] for r in results if r["status"] == "ok"]
    mean = f", {sum(done) / len(done):.1f} s per done asset" if done else ""
    return (f"total: {c['files']} files, {c['assets']} assets, done {c['done']}, failed {c['failed']}, "
            f"no geometry {c['no_geometry']}, parts skipped {c['parts']}, wall time {wall_s:.1f} s{mean}")


def write_json(path, args, results, wall_s, summary=None):
    """The batch's results with every tour frame and shot pose, written atomically."""
    document = {
        "format": "gait.usd_batch",
        "version": 1,
        "folder": os.path.abspath(args.folder),
        "seed": args.seed,
        "wall_s": wall_s,
        "counts": counts(results),
        "summary_sheet": summary[0] if summary else None,
        "summary_pages": summary or [],
        "assets": results,
    }
    write_atomically(os.path.abspath(path), json.dumps(document, indent=1) + "\n")


# --------------------------------------------------------------------------------------


def main(argv=None):
    args = parse_args(argv)
    started = time.perf_counter()
    roots, results = select_assets(args)
    if args.pattern and not roots:
        print(f"{os.path.basename(sys.argv[0])}: error: --pattern matches no USD file under {args.folder}", file=sys.stderr)
        return 2
    jobs, collisions = split_collisions(make_jobs(args, roots))
    results += collisions
    if not jobs and not results:
        print(f"no USD files under {args.folder}", file=sys.stderr)
    ordered = {r["asset"]: r for r in results}
    thumbs = {}
    progress = Progress(len(jobs) + len(results))
    for r in sorted(results, key=lambda r: r["asset"]):
        progress.update(r)

    def on_done(i, result):
        shown = result.pop("_thumbs", None)
        if shown:
            thumbs[result["asset"]] = shown
        ordered[jobs[i]["asset"]] = result
        progress.update(result)

    try:
        run_batch(jobs, args.jobs or 1, args.ray, on_done)
    except UsageError as e:
        print(f"{os.path.basename(sys.argv[0])}: error: {e}", file=sys.stderr)
        return 2
    final = [ordered[rel] for rel in sorted(ordered)]
    wall_s = time.perf_counter() - started
    summary, summary_error = None, None
    if not args.no_sheets and final:
        try:
            summary = write_summary_sheet(summary_sheet_path(args), args, final, thumbs, wall_s)
        except Exception as e:  # noqa: BLE001 -- reported; the layers are written
            summary_error = one_line(e)
    print(summary_table(final))
    print(totals_line(final, wall_s))
    if summary:
        print("summary sheet: " + ", ".join(summary))
    if summary_error:
        print(f"summary sheet failed: {summary_error}", file=sys.stderr)
    if args.json:
        write_json(args.json, args, final, wall_s, summary)
    c = counts(final)
    return 0 if c["failed"] == 0 and c["sheet_failed"] == 0 and summary_error is None else 1


def write_summary_sheet(path, args, results, thumbs, wall_s):
    """The summary sheet of the batch at `path` (past SUMMARY_PAGE_HEIGHT pixels of rows,
    further pages beside it: <stem>_2.png, ...); returns the paths written."""
    c = counts(results)
    done = [r["seconds"] for r in results if r["status"] == "ok"]
    mean = f"; {sum(done) / len(done):.1f} s per done asset" if done else ""
    pages = summary_pages(results, thumbs)
    stem, ext = os.path.splitext(path)
    paths = [path] + [f"{stem}_{i}{ext or '.png'}" for i in range(2, len(pages) + 1)]
    for i, (page, page_path) in enumerate(zip(pages, paths)):
        title = [
            "GAIT usd_batch: " + os.path.abspath(args.folder) + (f"  (page {i + 1} of {len(pages)})" if len(pages) > 1 else ""),
            f"{c['files']} files, {c['assets']} assets: done {c['done']}, failed {c['failed']}, no geometry {c['no_geometry']}; "
            f"parts skipped {c['parts']}; wall time {wall_s:.1f} s{mean}",
        ]
        write_png_atomically(page_path, summary_sheet(title, page, thumbs))
    return paths


if __name__ == "__main__":
    sys.exit(main())

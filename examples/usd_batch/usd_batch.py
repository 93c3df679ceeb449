#!/usr/bin/env python3
"""Batch-author GAIT camera layers for every USD asset under a folder.

For each ``.usd``, ``.usda``, ``.usdc`` and ``.usdz`` file below FOLDER (recursively,
in sorted order) this script asks the GAIT runtime for an aesthetic camera tour and the
k best distinct shots, and writes them non-destructively into a NEW layer beside the
asset, ``<stem>.gait.usda``, which sublayers the original::

    #usda 1.0
    ( subLayers = [@chair.usd@]  upAxis, metersPerUnit = the original's ... )
    def Scope "GaitCameras" {
        def Camera "Tour"      # xformOp:transform + focalLength sampled per frame
        def Camera "Shot_00"   # one still camera per shot, best first
        ...
    }

Open ``<stem>.gait.usda`` instead of the asset to get the asset plus the cameras. The
original files are only read, never written; each layer is written to a temporary name
and renamed into place, so an interrupted run leaves no half-written layer. Files named
``*.gait.usda`` (what this script writes) are never taken as input.

Usage::

    python usd_batch.py ASSETS/                        # CMA-ES tours, 5 shots each
    python usd_batch.py ASSETS/ --policy trained/ -k 3 # a trained policy's tours
    python usd_batch.py ASSETS/ --jobs 4 --json summary.json
    python usd_batch.py ASSETS/ --ray auto --out-dir /shared/cameras
    python usd_batch.py ASSETS/ --popsize 16 --generations 5 --start-candidates 4

``--jobs N`` plans N assets at once in local worker processes; ``--ray ADDRESS`` sends
them to a Ray cluster instead (every node must see the same paths and have ``gait``,
``usd-core`` and ``numpy`` installed). ``--out-dir`` writes the layers into another
folder, mirroring the input tree; their sublayer paths still point at the originals.

Progress goes to stderr, a summary table to stdout. Exit status: 0 when every asset
got its layer, 1 when at least one failed (each failure is reported with its reason
and does not stop the batch), 2 for bad arguments.

Needs Python >= 3.9, the ``gait`` module, Pixar's ``usd-core`` (``pxr``) and numpy;
``ray`` only for ``--ray``.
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
    plan.add_argument("--popsize", type=positive_int, default=100, help="CMA-ES population (default 100)")
    plan.add_argument("--generations", type=positive_int, default=20, help="CMA-ES generations (default 20)")
    plan.add_argument("--start-candidates", type=positive_int, help="sampled start poses to pick from (gait's default 32)")
    plan.add_argument("--plan-size", type=positive_int, help="pixel size of the views CMA-ES scores (gait's default 120)")
    plan.add_argument("--greedy", action="store_true", help="CMA-ES one step at a time")
    plan.add_argument("--smooth", action="store_true", help="C2 spline instead of linear interpolation")
    plan.add_argument("--aesthetic-size", type=positive_int, help="pixel size of the aesthetic views (gait's default 240)")
    shots = parser.add_argument_group("shots")
    shots.add_argument("-k", "--shots", type=nonnegative_int, default=5, help="number of shot cameras (default 5)")
    shots.add_argument("--samples", type=positive_int, help="poses sampled by the shot search (gait's default 256)")
    shots.add_argument("--shot-generations", type=nonnegative_int, help="refinement rounds of the shot search (gait's default 6)")
    shots.add_argument("--min-separation", type=float, help="normalized distance between shots (gait's default 0.5)")
    run = parser.add_argument_group("batch")
    run.add_argument("--jobs", type=positive_int, help="assets planned in parallel by local processes (default 1)")
    run.add_argument("--ray", metavar="ADDRESS", help="run the assets on a Ray cluster (e.g. auto, ray://host:10001)")
    run.add_argument("--out-dir", help="write the layers here (mirroring FOLDER's tree) instead of beside each asset")
    run.add_argument("--exclude", action="append", default=[], metavar="GLOB",
                     help="skip assets whose path relative to FOLDER (or file name) matches GLOB; repeatable")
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


# --------------------------------------------------------------------------------------
# Finding the assets


def find_assets(folder, excludes=()):
    """Paths relative to `folder` (POSIX separators, sorted) of the USD files below it,
    leaving out this script's own layers and those matching an exclude pattern."""
    found = []
    for root, dirs, files in os.walk(folder):
        dirs.sort()
        for name in files:
            if not name.lower().endswith(USD_EXTENSIONS) or name.endswith(LAYER_SUFFIX):
                continue
            rel = os.path.relpath(os.path.join(root, name), folder).replace(os.sep, "/")
            if any(fnmatch.fnmatch(rel, p) or fnmatch.fnmatch(name, p) for p in excludes):
                continue
            found.append(rel)
    return sorted(found)


def layer_path_for(folder, rel, out_dir=None):
    """Where the camera layer of asset `rel` goes: beside it, or at the same relative
    place under `out_dir`."""
    directory, name = os.path.split(rel)
    stem = os.path.splitext(name)[0]
    base = folder if out_dir is None else out_dir
    return os.path.abspath(os.path.join(base, directory, stem + LAYER_SUFFIX))


def make_jobs(args, assets):
    """One picklable job dict per asset, with the planning options every worker needs."""
    options = planning_options(args)
    return [
        {
            "asset": rel,
            "path": os.path.abspath(os.path.join(args.folder, rel)),
            "layer": layer_path_for(args.folder, rel, args.out_dir),
            "options": options,
        }
        for rel in assets
    ]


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
    return {"tour": tour, "shots": shots, "k": args.shots, "scene": scene, "policy": policy}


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
    """Loads the asset, plans its tour and shots and writes its camera layer."""
    import gait

    options = job["options"]
    scene = gait.Scene.load(job["path"], **options["scene"])
    policy = load_policy(gait, options["policy"])
    tour = gait.suggest_tour(scene, policy=policy, **options["tour"])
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
              "tourReturn": float(tour["total_return"]), "seed": int(options["tour"]["seed"])},
    )
    write_atomically(job["layer"], text)
    return {
        "asset": job["asset"], "path": job["path"], "layer": job["layer"], "status": "ok", "reason": None,
        "tour_return": float(tour["total_return"]), "shots": len(shots), "stage": units,
        "tour": {"source": tour.get("source"), "fps": tour["fps"], "total_return": tour["total_return"], "frames": tour["frames"]},
        "shot_poses": [{"pose": s["pose"], "score": s.get("score")} for s in shots],
    }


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
            "seconds": seconds, "tour_return": None, "shots": None}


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


def build_layer(sublayer, units, fps, tour_matrices, shot_matrices, focal_length, note=None):
    """The text of a camera layer over `sublayer`.

    `tour_matrices` and `shot_matrices` are (N, 4, 4) camera-to-stage matrices in USD's
    row-vector layout (gait.camera_matrices); the tour camera gets one time sample per
    matrix at time codes 0 .. N-1, `fps` per second. `units` holds the original stage's
    up_axis, meters_per_unit and default_prim, which the layer repeats."""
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
    directory = os.path.dirname(path)
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=".tmp", dir=directory)
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="\n") as f:
            f.write(text)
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
            self.stream.write(f"[{self.done}/{self.total}] {result['status']:<6} {result['asset']} ({result['seconds']:.1f} s)\n")
        self.stream.flush()


def summary_table(results):
    """The results as an aligned text table."""
    header = ("asset", "status", "reason", "seconds", "tour return", "shots")
    rows = [
        (
            r["asset"],
            r["status"],
            r["reason"] or "",
            f"{r['seconds']:.2f}",
            "" if r["tour_return"] is None else f"{r['tour_return']:.3f}",
            "" if r["shots"] is None else str(r["shots"]),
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


def totals_line(results, wall_s):
    ok = sum(r["status"] == "ok" for r in results)
    return f"total: {len(results)} assets, done {ok}, failed {len(results) - ok}, wall time {wall_s:.1f} s"


def write_json(path, args, results, wall_s):
    """The batch's results with every tour frame and shot pose, written atomically."""
    document = {
        "format": "gait.usd_batch",
        "version": 1,
        "folder": os.path.abspath(args.folder),
        "seed": args.seed,
        "wall_s": wall_s,
        "assets": results,
    }
    write_atomically(os.path.abspath(path), json.dumps(document, indent=1) + "\n")


# --------------------------------------------------------------------------------------


def main(argv=None):
    args = parse_args(argv)
    started = time.perf_counter()
    jobs, results = split_collisions(make_jobs(args, find_assets(args.folder, args.exclude)))
    if not jobs and not results:
        print(f"no USD files under {args.folder}", file=sys.stderr)
    ordered = {r["asset"]: r for r in results}
    progress = Progress(len(jobs) + len(results))
    for r in results:
        progress.update(r)

    def on_done(i, result):
        ordered[jobs[i]["asset"]] = result
        progress.update(result)

    try:
        run_batch(jobs, args.jobs or 1, args.ray, on_done)
    except UsageError as e:
        print(f"{os.path.basename(sys.argv[0])}: error: {e}", file=sys.stderr)
        return 2
    final = [ordered[rel] for rel in sorted(ordered)]
    wall_s = time.perf_counter() - started
    print(summary_table(final))
    print(totals_line(final, wall_s))
    if args.json:
        write_json(args.json, args, final, wall_s)
    return 0 if all(r["status"] == "ok" for r in final) else 1


if __name__ == "__main__":
    sys.exit(main())

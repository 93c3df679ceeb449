"""Renders the views of the judged-view set as numbered contact sheets for labelling by eye.

    python tests/judge/make_label_sheets.py --out sheets/            # sample views + sheets
    python tests/judge/make_label_sheets.py --out sheets/ --from tests/data/judged_views.jsonl

The first form samples candidate views per scene: random valid poses (half of them with
a pitch anywhere in [-65, 35] degrees, so floor and ceiling views are in the set) and
the top picks of every planner (`suggest_shots`, greedy and sequence CMA-ES tours),
since that is where a judge gets exploited. It writes `candidates.jsonl` (one view a
line: id, scene, pose [x, y, z, yaw, pitch] in meters and degrees, origin, split: the
held-out scenes are office seeds 1 and 2 and the living room) and sheets
`sheet_NN.png` of 16 views at 192 px each, numbered by id, in shuffled order and without
scores, so the labeller sees neither where a view came from nor what the judge thinks.

Labels (1 bad: mostly floor / wall / ceiling, subject cut off or blocked; 2 acceptable;
3 good: a clear subject, well placed, with room context) go into
tests/data/judged_views.jsonl; `gait bench judge` measures the judge against them
(docs/architecture.md § Judge).
"""

import argparse
import json
import math
import os
import random

import numpy as np
from PIL import Image, ImageDraw

import gait

SCENES = [f"builtin:{kind}?seed={seed}" for kind in ("room", "apartment", "office") for seed in (0, 1, 2)]
# Run from the repository root: scene paths in the set are relative to it.
LIVING_ROOM = "../shared/scenes/living-room/furnished_living_room.gltf"
# Held out (by scene): never used to set the judge's weights, only to report on.
HOLDOUT = {"builtin:office?seed=1", "builtin:office?seed=2", LIVING_ROOM}
TILE = 192
PER_SHEET = 16


def degrees(pose):
    x, y, z, yaw, pitch = pose
    return [round(float(x), 4), round(float(y), 4), round(float(z), 4), round(math.degrees(yaw), 3), round(math.degrees(pitch), 3)]


def radians(pose):
    x, y, z, yaw, pitch = pose
    return (x, y, z, math.radians(yaw), math.radians(pitch))


def candidates(spec, scene, n_random, rng):
    out = []
    for i in range(n_random):
        x, y, z, yaw, pitch = scene.sample_pose(1000 + i)
        if i % 2 == 1:
            pitch = math.radians(rng.uniform(-65.0, 35.0))
        out.append(("random", (x, y, z, yaw, pitch)))
    for s in gait.suggest_shots(scene, k=8, seed=3, samples=128):
        out.append(("shots", s["pose_tuple"]))
    for name, options in (("greedy", dict(greedy=True, popsize=24, generations=8)), ("sequence", dict(greedy=False, popsize=16, generations=4))):
        tour = gait.suggest_tour(scene, seed=5, plan_size=96, **options)
        keys = tour["keyframes"]
        for k in keys[1::3][:5]:
            out.append((name, k["pose_tuple"]))
    split = "holdout" if spec in HOLDOUT else "tune"
    return [{"scene": spec, "pose": degrees(p), "origin": o, "split": split} for o, p in out]


def sheets(views, out_dir):
    by_scene = {}
    for v in views:
        by_scene.setdefault(v["scene"], []).append(v)
    images = {}
    for spec, vs in by_scene.items():
        scene = gait.Scene.load(spec)
        rgb = scene.render([radians(v["pose"]) for v in vs], size=TILE)["rgb"]
        for v, img in zip(vs, rgb):
            images[v["id"]] = img
    order = sorted(images)
    random.Random(7).shuffle(order)
    cols = 4
    for s in range(0, len(order), PER_SHEET):
        page = order[s : s + PER_SHEET]
        sheet = Image.new("RGB", (cols * TILE, math.ceil(len(page) / cols) * TILE), "white")
        draw = ImageDraw.Draw(sheet)
        for k, vid in enumerate(page):
            x, y = (k % cols) * TILE, (k // cols) * TILE
            sheet.paste(Image.fromarray(np.asarray(images[vid])), (x, y))
            draw.rectangle([x, y, x + 34, y + 14], fill="black")
            draw.text((x + 3, y + 2), str(vid), fill="yellow")
        path = os.path.join(out_dir, f"sheet_{s // PER_SHEET:02d}.png")
        sheet.save(path)
        print("wrote", path, "ids", page)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", required=True)
    ap.add_argument("--from", dest="source", help="an existing judged_views.jsonl: render its views only")
    ap.add_argument("--random", type=int, default=12, help="random views per scene")
    args = ap.parse_args()
    os.makedirs(args.out, exist_ok=True)
    if args.source:
        with open(args.source) as f:
            views = [json.loads(line) for line in f if line.strip()]
    else:
        rng = random.Random(11)
        views = []
        for spec in SCENES + [LIVING_ROOM]:
            scene = gait.Scene.load(spec)
            n = args.random * 2 if spec.endswith(".gltf") else args.random
            views += candidates(spec, scene, n, rng)
            print(spec, len(views))
        for i, v in enumerate(views):
            v["id"] = i
        with open(os.path.join(args.out, "candidates.jsonl"), "w") as f:
            for v in views:
                f.write(json.dumps(v) + "\n")
    sheets(views, args.out)


if __name__ == "__main__":
    main()

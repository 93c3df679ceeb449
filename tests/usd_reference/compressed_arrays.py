"""Crate files whose arrays usd-core compresses, for the USD importer's compressed-array
test (importers/tests/usd_compressed.rs).

Usage: compressed_arrays.py OUT_DIR

Writes, with Usd.Stage.CreateNew(... .usdc) so that usd-core's own writer chooses the
integer coding and LZ4 compression:

- grid.usdc: a 222 x 222 quad grid (49,284 faces): faceVertexCounts constant, indices a
  near-ramp, the case a ratio bound between compressed and decoded size refused;
- shapes.usdc: meshes whose index arrays are constant, a ramp, random, empty and large,
  and int / float primvars of the same shapes;

then OUT_DIR/expected.json: {file: {mesh prim path: triangle count}} by usd-core's
reading of each file (fan triangulation: a face of n vertices gives n - 2 triangles).
"""

import json
import os
import random
import sys

from pxr import Usd, UsdGeom, Vt, Sdf


def grid(stage, path, n):
    mesh = UsdGeom.Mesh.Define(stage, path)
    pts = [(x * 0.01, 0.0, z * 0.01) for z in range(n + 1) for x in range(n + 1)]
    idx = []
    for z in range(n):
        for x in range(n):
            a = z * (n + 1) + x
            idx += [a, a + n + 1, a + n + 2, a + 1]
    mesh.CreatePointsAttr(Vt.Vec3fArray(pts))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([4] * (n * n)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(idx))
    return mesh


def triangles_mesh(stage, path, points, indices):
    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray(points))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([3] * (len(indices) // 3)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray(indices))
    return mesh


def author_grid(out):
    path = os.path.join(out, "grid.usdc")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    grid(stage, "/World/Grid", 222)
    stage.GetRootLayer().Save()
    return path


def author_shapes(out):
    path = os.path.join(out, "shapes.usdc")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    rng = random.Random(7)
    pts = [(rng.uniform(-1, 1), rng.uniform(0, 2), rng.uniform(-1, 1)) for _ in range(3000)]
    # Constant: every triangle the same three points.
    triangles_mesh(stage, "/World/Constant", pts[:3], [0, 1, 2] * 2000)
    # Ramp: consecutive indices.
    triangles_mesh(stage, "/World/Ramp", pts, list(range(3000)))
    # Random: indices drawn at random (deltas of every size, negative ones too).
    triangles_mesh(stage, "/World/Random", pts, [rng.randrange(3000) for _ in range(6000)])
    # Empty: a mesh with empty arrays draws nothing.
    triangles_mesh(stage, "/World/Empty", [], [])
    # Large: a 300 x 300 grid.
    grid(stage, "/World/Large", 300)
    # Primvars of the same shapes, which the importer reads past.
    prim = stage.GetPrimAtPath("/World/Ramp")
    api = UsdGeom.PrimvarsAPI(prim)
    for name, values in (("constant", [5] * 5000), ("ramp", list(range(5000))), ("random", [rng.randrange(-(1 << 30), 1 << 30) for _ in range(5000)]), ("empty", [])):
        api.CreatePrimvar("int_" + name, Sdf.ValueTypeNames.IntArray).Set(Vt.IntArray(values))
        api.CreatePrimvar("float_" + name, Sdf.ValueTypeNames.FloatArray).Set(Vt.FloatArray([float(v) for v in values]))
    stage.GetRootLayer().Save()
    return path


def expected(path):
    stage = Usd.Stage.Open(path)
    out = {}
    for prim in stage.Traverse():
        if prim.IsA(UsdGeom.Mesh):
            counts = UsdGeom.Mesh(prim).GetFaceVertexCountsAttr().Get() or []
            out[str(prim.GetPath())] = sum(max(0, c - 2) for c in counts)
    return out


def main():
    out = sys.argv[1]
    os.makedirs(out, exist_ok=True)
    files = [author_grid(out), author_shapes(out)]
    with open(os.path.join(out, "expected.json"), "w") as f:
        json.dump({p: expected(p) for p in files}, f)


if __name__ == "__main__":
    main()

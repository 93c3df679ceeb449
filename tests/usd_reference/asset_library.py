"""A small USD asset library in the standard layout, for the asset-root tests
(importers/tests/usd_library.rs, cli/tests/hardening_usd.rs).

Usage: asset_library.py OUT_DIR

Writes, with usd-core:

    OUT_DIR/library/assets/geo/table_geo.usdc    a table's meshes (crate file)
    OUT_DIR/library/assets/geo/chair_geo.usdc    a chair's meshes (crate file)
    OUT_DIR/library/assets/table/table.usda      a component: references @../geo/table_geo.usdc@
    OUT_DIR/library/assets/chair/chair.usda      a component: payload @../geo/chair_geo.usdc@
    OUT_DIR/library/shots/s010/s010.usda         a shot: a floor, the table and two chairs,
                                                 references @../../assets/.../*.usda@
    OUT_DIR/library/shots/s010/escape.usda       a shot that also references a layer
                                                 outside the library (@../../../outside.usda@)
    OUT_DIR/outside.usda                         that layer

then OUT_DIR/expected.json: {path relative to the library: {mesh prim path: triangle
count}} by usd-core's reading of the components and the shot (fan triangulation).
"""

import json
import os
import sys

from pxr import Gf, Usd, UsdGeom, Vt

# usd-core's triangle count per mesh prim, as the compressed-array test counts it.
from compressed_arrays import expected


def box(stage, path, lo, hi):
    """An axis-aligned box mesh of six quads from corner `lo` to corner `hi` (meters)."""
    mesh = UsdGeom.Mesh.Define(stage, path)
    pts = [(x, y, z) for z in (lo[2], hi[2]) for y in (lo[1], hi[1]) for x in (lo[0], hi[0])]
    faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    mesh.CreatePointsAttr(Vt.Vec3fArray(pts))
    mesh.CreateFaceVertexCountsAttr(Vt.IntArray([4] * len(faces)))
    mesh.CreateFaceVertexIndicesAttr(Vt.IntArray([i for f in faces for i in f]))
    return mesh


def new_stage(path, default_prim):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    root = UsdGeom.Xform.Define(stage, "/" + default_prim)
    stage.SetDefaultPrim(root.GetPrim())
    return stage


def author(lib, out):
    table = new_stage(os.path.join(lib, "assets/geo/table_geo.usdc"), "Geo")
    box(table, "/Geo/Top", (-0.8, 0.72, -0.45), (0.8, 0.76, 0.45))
    for i, (x, z) in enumerate([(-0.7, -0.35), (0.7, -0.35), (-0.7, 0.35), (0.7, 0.35)]):
        box(table, f"/Geo/Leg{i}", (x - 0.03, 0, z - 0.03), (x + 0.03, 0.72, z + 0.03))
    table.GetRootLayer().Save()

    chair = new_stage(os.path.join(lib, "assets/geo/chair_geo.usdc"), "Geo")
    box(chair, "/Geo/Seat", (-0.22, 0.42, -0.22), (0.22, 0.46, 0.22))
    box(chair, "/Geo/Back", (-0.22, 0.46, 0.18), (0.22, 0.9, 0.22))
    chair.GetRootLayer().Save()

    component = new_stage(os.path.join(lib, "assets/table/table.usda"), "Table")
    component.GetDefaultPrim().GetReferences().AddReference("../geo/table_geo.usdc")
    component.GetRootLayer().Save()

    component = new_stage(os.path.join(lib, "assets/chair/chair.usda"), "Chair")
    component.GetDefaultPrim().GetPayloads().AddPayload("../geo/chair_geo.usdc")
    component.GetRootLayer().Save()

    def shot(name, extra=None):
        stage = new_stage(os.path.join(lib, "shots/s010", name), "World")
        box(stage, "/World/Floor", (-3, -0.05, -3), (3, 0, 3))
        t = UsdGeom.Xform.Define(stage, "/World/Table")
        t.GetPrim().GetReferences().AddReference("../../assets/table/table.usda")
        for i, x in enumerate((-0.4, 0.4)):
            c = UsdGeom.Xform.Define(stage, f"/World/Chair{i}")
            c.GetPrim().GetReferences().AddReference("../../assets/chair/chair.usda")
            c.AddTranslateOp().Set(Gf.Vec3d(x, 0, 0.7))
        if extra:
            p = UsdGeom.Xform.Define(stage, "/World/Outside")
            p.GetPrim().GetReferences().AddReference(extra)
        stage.GetRootLayer().Save()

    shot("s010.usda")
    outside = new_stage(os.path.join(out, "outside.usda"), "Prop")
    box(outside, "/Prop/Box", (0, 0, 0), (0.3, 0.3, 0.3))
    outside.GetRootLayer().Save()
    shot("escape.usda", "../../../outside.usda")


def main():
    out = sys.argv[1]
    lib = os.path.join(out, "library")
    author(lib, out)
    files = ["assets/table/table.usda", "assets/chair/chair.usda", "shots/s010/s010.usda"]
    with open(os.path.join(out, "expected.json"), "w") as f:
        json.dump({p: expected(os.path.join(lib, p)) for p in files}, f, indent=1)


if __name__ == "__main__":
    main()

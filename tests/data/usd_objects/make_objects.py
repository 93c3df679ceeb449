#!/usr/bin/env python3
"""Writes the object assets in this folder with Pixar's usd-core (pxr).

Every layer is authored in centimeters (``metersPerUnit = 0.01``) with ``upAxis = "Z"``,
the way many DCC exports arrive, so a batch over this folder checks that cameras come
back in the asset's units and up axis. The assets cover how an asset library splits one
asset over several files (``examples/usd_batch`` must plan only the root layers):

``teapot/teapot.usda``  (root, 30 x 18 x 20 cm)
    payloads ``teapot/teapot_payload.usda``, which sublayers ``teapot/teapot_materials.usda``
    (a UsdPreviewSurface and its bindings) and references ``teapot/geo/teapot_geometry.usda``,
    which references one mesh file per part: ``teapot/geo/body.usda`` (a lathed body with lid
    and knob), ``teapot/geo/spout.usda`` and ``teapot/geo/handle.usda`` (swept tubes). Only
    ``teapot.usda`` is a root; the six other files are parts.
``chair/chair.usda``  (root, 44 x 44 x 90 cm)
    one layer of box meshes: seat, four legs, back.
``cup_set/cup_set.usda``  (root)
    a tray (a box mesh) and three references to ``cup_set/cup.usda`` (a lathed cup with a
    wall and a handle, 9 cm tall) at different places and turns; ``cup.usda`` is a part.

Usage: ``python make_objects.py [OUT_DIR]`` (default: this script's folder). The output is
deterministic; the committed ``.usda`` files are this script's output.
"""

import math
import os
import sys

#: Decimal places kept of every coordinate (centimeters: 1/100 mm).
DIGITS = 3
UNITS = 0.01
UP = "Z"


# --------------------------------------------------------------------------------------
# Mesh builders (pure Python: lists of (x, y, z) points and faces as index lists, outward
# facing counter-clockwise)


class MeshData:
    def __init__(self):
        self.points = []
        self.faces = []

    def add(self, p):
        self.points.append(tuple(round(float(c), DIGITS) + 0.0 for c in p))
        return len(self.points) - 1


def lathe(profile, segments=32):
    """A surface of revolution about +Z: `profile` is [(radius, z), ...]; a radius of 0 is a
    pole (one vertex). The solid lies to the right of the profile's direction, so a
    profile going up the outside and down the inside faces outward."""
    m = MeshData()
    rings = []
    for r, z in profile:
        if r == 0:
            rings.append([m.add((0.0, 0.0, z))] * segments)
        else:
            rings.append([m.add((r * math.cos(2 * math.pi * i / segments), r * math.sin(2 * math.pi * i / segments), z))
                          for i in range(segments)])
    for j in range(len(rings) - 1):
        lo, hi = rings[j], rings[j + 1]
        for i in range(segments):
            a, b, c, d = lo[i], lo[(i + 1) % segments], hi[(i + 1) % segments], hi[i]
            face = [a, b, c, d]
            # Collapse pole corners to triangles.
            unique = [v for k, v in enumerate(face) if v != face[k - 1]]
            if len(unique) >= 3:
                m.faces.append(unique)
    return m


def sweep(centerline, radii, segments=16):
    """A tube along `centerline` [(x, y, z), ...] with a radius per point, capped at both
    ends, facing outward."""
    m = MeshData()
    n = len(centerline)
    tangents = []
    for j in range(n):
        p0 = centerline[max(j - 1, 0)]
        p1 = centerline[min(j + 1, n - 1)]
        tangents.append(normalize(sub(p1, p0)))
    # Parallel-transported frame: u starts perpendicular to the first tangent.
    ref = (0.0, 0.0, 1.0) if abs(tangents[0][2]) < 0.9 else (1.0, 0.0, 0.0)
    u = normalize(cross(ref, tangents[0]))
    rings = []
    for j, (c, t, r) in enumerate(zip(centerline, tangents, radii)):
        u = normalize(sub(u, scale(t, dot(u, t))))
        v = cross(t, u)
        rings.append([m.add(add(c, add(scale(u, r * math.cos(a)), scale(v, r * math.sin(a)))))
                      for a in (2 * math.pi * i / segments for i in range(segments))])
    for j in range(n - 1):
        lo, hi = rings[j], rings[j + 1]
        for i in range(segments):
            m.faces.append([lo[i], lo[(i + 1) % segments], hi[(i + 1) % segments], hi[i]])
    start, end = m.add(centerline[0]), m.add(centerline[-1])
    for i in range(segments):
        m.faces.append([start, rings[0][(i + 1) % segments], rings[0][i]])
        m.faces.append([end, rings[-1][i], rings[-1][(i + 1) % segments]])
    return m


def box(lo, hi):
    """A closed axis-aligned box."""
    m = MeshData()
    for i in range(8):
        m.add((hi[0] if i & 1 else lo[0], hi[1] if i & 2 else lo[1], hi[2] if i & 4 else lo[2]))
    m.faces = [[0, 2, 3, 1], [4, 5, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3], [0, 4, 6, 2], [1, 3, 7, 5]]
    return m


def merge(*meshes):
    out = MeshData()
    for mesh in meshes:
        base = len(out.points)
        out.points.extend(mesh.points)
        out.faces.extend([i + base for i in f] for f in mesh.faces)
    return out


def add(a, b):
    return tuple(x + y for x, y in zip(a, b))


def sub(a, b):
    return tuple(x - y for x, y in zip(a, b))


def scale(a, s):
    return tuple(x * s for x in a)


def dot(a, b):
    return sum(x * y for x, y in zip(a, b))


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def normalize(a):
    length = math.sqrt(dot(a, a))
    return scale(a, 1.0 / length)


def arc(center, radius, start_deg, end_deg, steps, plane="xz"):
    """Points on a circular arc in the x-z (or x-y) plane through `center`."""
    points = []
    for i in range(steps + 1):
        a = math.radians(start_deg + (end_deg - start_deg) * i / steps)
        if plane == "xz":
            points.append((center[0] + radius * math.cos(a), center[1], center[2] + radius * math.sin(a)))
        else:
            points.append((center[0] + radius * math.cos(a), center[1] + radius * math.sin(a), center[2]))
    return points


# --------------------------------------------------------------------------------------
# The shapes (centimeters, Z up, resting on z = 0)


def teapot_body():
    """Body, shoulder, lid and knob as one lathe: 18 cm across, 21 cm to the knob."""
    profile = [(0, 0.0), (6.5, 0.0), (7.6, 0.6)]
    # The belly: a sine bulge from the foot to the shoulder.
    for i in range(1, 9):
        z = 0.6 + 12.4 * i / 8
        profile.append((7.6 + 1.6 * math.sin(math.pi * (z - 0.6) / 16.0) - 1.7 * max(0.0, (z - 9.0) / 4.0) ** 2, z))
    profile += [(6.0, 13.4), (6.2, 13.8), (5.6, 14.6), (4.6, 15.6), (3.0, 16.4), (1.2, 16.8),
                (1.0, 17.6), (1.6, 18.6), (1.4, 19.6), (0.6, 20.2), (0, 20.4)]
    return lathe(profile, segments=32)


def teapot_spout():
    """A tapering S-curve from inside the belly to a tip 16 cm out and 15 cm up."""
    centerline = []
    for i in range(13):
        s = i / 12
        x = 5.5 + 10.5 * s
        z = 4.5 + 10.0 * (3 * s * s - 2 * s * s * s) + 1.0 * s
        centerline.append((x, 0.0, z))
    radii = [2.2 - 1.3 * (i / 12) for i in range(13)]
    return sweep(centerline, radii, segments=16)


def teapot_handle():
    """A loop on the -x side: a 5 cm arc of a tube 1 cm thick, both ends in the body."""
    centerline = arc((-8.2, 0.0, 8.0), 5.0, 70.0, 290.0, 20)
    centerline = [(x if x < -7.5 else x - 0.5, y, z) for x, y, z in centerline]
    return sweep(centerline, [0.9] * len(centerline), segments=12)


def cup():
    """A cup with a 3 mm wall: 8.4 cm across, 9 cm tall, open at the top."""
    profile = [(0, 0.0), (3.0, 0.0), (3.5, 0.3), (3.7, 1.0), (4.0, 5.0), (4.2, 9.0),  # outside
               (3.9, 9.0), (3.7, 5.0), (3.4, 1.3), (0, 1.3)]  # rim, then inside down
    return lathe(profile, segments=32)


def cup_handle():
    centerline = arc((4.3, 0.0, 5.0), 2.4, -80.0, 80.0, 12)
    return sweep(centerline, [0.45] * len(centerline), segments=10)


CHAIR_PARTS = {
    "Seat": ((-22.0, -22.0, 42.0), (22.0, 22.0, 46.0)),
    "LegFrontLeft": ((-21.0, -21.0, 0.0), (-17.0, -17.0, 42.0)),
    "LegFrontRight": ((17.0, -21.0, 0.0), (21.0, -17.0, 42.0)),
    "LegBackLeft": ((-21.0, 17.0, 0.0), (-17.0, 21.0, 42.0)),
    "LegBackRight": ((17.0, 17.0, 0.0), (21.0, 21.0, 42.0)),
    "Back": ((-22.0, 18.0, 46.0), (22.0, 22.0, 90.0)),
}


# --------------------------------------------------------------------------------------
# Writing the layers


def new_stage(path, doc):
    from pxr import Usd, UsdGeom

    os.makedirs(os.path.dirname(path), exist_ok=True)
    if os.path.exists(path):
        os.remove(path)
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UP)
    UsdGeom.SetStageMetersPerUnit(stage, UNITS)
    stage.GetRootLayer().documentation = doc + " Written by tests/data/usd_objects/make_objects.py."
    return stage


def define_mesh(stage, path, data, color):
    from pxr import Gf, UsdGeom, Vt

    mesh = UsdGeom.Mesh.Define(stage, path)
    mesh.CreatePointsAttr(Vt.Vec3fArray([Gf.Vec3f(*p) for p in data.points]))
    mesh.CreateFaceVertexCountsAttr([len(f) for f in data.faces])
    mesh.CreateFaceVertexIndicesAttr([i for f in data.faces for i in f])
    xs, ys, zs = zip(*data.points)
    mesh.CreateExtentAttr([Gf.Vec3f(min(xs), min(ys), min(zs)), Gf.Vec3f(max(xs), max(ys), max(zs))])
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.none)
    mesh.CreateDisplayColorAttr([Gf.Vec3f(*color)])
    return mesh


def save(stage):
    stage.GetRootLayer().Save()


PORCELAIN = (0.82, 0.86, 0.92)
GLAZE = (0.16, 0.34, 0.62)
WOOD = (0.55, 0.36, 0.2)
CUP = (0.9, 0.88, 0.82)
TRAY = (0.3, 0.3, 0.32)


def write_teapot(out):
    from pxr import Gf, Sdf, UsdGeom, UsdShade

    folder = os.path.join(out, "teapot")
    parts = {"body": ("Body", teapot_body(), PORCELAIN), "spout": ("Spout", teapot_spout(), PORCELAIN),
             "handle": ("Handle", teapot_handle(), GLAZE)}
    for stem, (name, data, color) in parts.items():
        stage = new_stage(os.path.join(folder, "geo", stem + ".usda"), f"Teapot {stem} mesh.")
        mesh = define_mesh(stage, "/" + name, data, color)
        stage.SetDefaultPrim(mesh.GetPrim())
        save(stage)

    stage = new_stage(os.path.join(folder, "geo", "teapot_geometry.usda"), "Teapot geometry: one reference per part.")
    root = UsdGeom.Xform.Define(stage, "/Teapot")
    stage.SetDefaultPrim(root.GetPrim())
    UsdGeom.Scope.Define(stage, "/Teapot/Geo")
    for stem, (name, _, _) in parts.items():
        prim = stage.DefinePrim(f"/Teapot/Geo/{name}")
        prim.GetReferences().AddReference(f"./{stem}.usda")
    save(stage)

    stage = new_stage(os.path.join(folder, "teapot_materials.usda"), "Teapot materials and their bindings.")
    stage.OverridePrim("/Teapot")
    UsdGeom.Scope.Define(stage, "/Teapot/Materials")
    materials = {}
    for name, color in (("Porcelain", PORCELAIN), ("Glaze", GLAZE)):
        material = UsdShade.Material.Define(stage, f"/Teapot/Materials/{name}")
        shader = UsdShade.Shader.Define(stage, f"/Teapot/Materials/{name}/PreviewSurface")
        shader.CreateIdAttr("UsdPreviewSurface")
        shader.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*color))
        shader.CreateInput("roughness", Sdf.ValueTypeNames.Float).Set(0.3)
        material.CreateSurfaceOutput().ConnectToSource(shader.ConnectableAPI(), "surface")
        materials[name] = material
    stage.OverridePrim("/Teapot/Geo")
    for name, material in (("Body", "Porcelain"), ("Spout", "Porcelain"), ("Handle", "Glaze")):
        prim = stage.OverridePrim(f"/Teapot/Geo/{name}")
        UsdShade.MaterialBindingAPI.Apply(prim).Bind(materials[material])
    save(stage)

    stage = new_stage(os.path.join(folder, "teapot_payload.usda"), "Teapot payload: geometry plus materials.")
    stage.GetRootLayer().subLayerPaths.append("./teapot_materials.usda")
    root = stage.DefinePrim("/Teapot", "Xform")
    root.GetReferences().AddReference("./geo/teapot_geometry.usda")
    stage.SetDefaultPrim(root)
    save(stage)

    stage = new_stage(os.path.join(folder, "teapot.usda"), "Teapot asset (root layer).")
    root = UsdGeom.Xform.Define(stage, "/Teapot").GetPrim()
    root.SetMetadata("kind", "component")
    root.GetPayloads().AddPayload("./teapot_payload.usda")
    stage.SetDefaultPrim(root)
    save(stage)


def write_chair(out):
    from pxr import UsdGeom

    stage = new_stage(os.path.join(out, "chair", "chair.usda"), "Chair of box meshes, 90 cm tall.")
    root = UsdGeom.Xform.Define(stage, "/Chair").GetPrim()
    root.SetMetadata("kind", "component")
    stage.SetDefaultPrim(root)
    for name, (lo, hi) in CHAIR_PARTS.items():
        define_mesh(stage, f"/Chair/{name}", box(lo, hi), WOOD)
    save(stage)


def write_cup_set(out):
    from pxr import Gf, UsdGeom

    folder = os.path.join(out, "cup_set")
    stage = new_stage(os.path.join(folder, "cup.usda"), "One cup (referenced by cup_set.usda).")
    root = UsdGeom.Xform.Define(stage, "/Cup").GetPrim()
    stage.SetDefaultPrim(root)
    define_mesh(stage, "/Cup/Body", cup(), CUP)
    define_mesh(stage, "/Cup/Handle", cup_handle(), CUP)
    save(stage)

    stage = new_stage(os.path.join(folder, "cup_set.usda"), "Three cups on a tray (root layer).")
    root = UsdGeom.Xform.Define(stage, "/CupSet").GetPrim()
    root.SetMetadata("kind", "assembly")
    stage.SetDefaultPrim(root)
    define_mesh(stage, "/CupSet/Tray", box((-24.0, -10.0, 0.0), (24.0, 10.0, 1.5)), TRAY)
    for i, (x, y, turn) in enumerate(((-14.0, -2.0, 30.0), (0.0, 3.0, 150.0), (14.0, -1.0, -60.0))):
        cup_prim = UsdGeom.Xform.Define(stage, f"/CupSet/Cup_{i}")
        cup_prim.GetPrim().GetReferences().AddReference("./cup.usda")
        cup_prim.AddTranslateOp().Set(Gf.Vec3d(x, y, 1.5))
        cup_prim.AddRotateZOp().Set(turn)
    save(stage)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    out = os.path.abspath(argv[0] if argv else os.path.dirname(os.path.abspath(__file__)))
    write_teapot(out)
    write_chair(out)
    write_cup_set(out)
    for root, dirs, files in os.walk(out):
        dirs.sort()
        for name in sorted(files):
            if name.endswith(".usda") and not name.endswith(".gait.usda"):
                print(os.path.relpath(os.path.join(root, name), out))
    return 0


if __name__ == "__main__":
    sys.exit(main())

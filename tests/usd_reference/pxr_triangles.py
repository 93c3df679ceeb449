"""Reference world-space triangles, materials and cameras from Pixar's usd-core for the GAIT
USD importer test.

Usage: pxr_triangles.py OUT_DIR [USD_FILE_OR_DIR ...]

Authors the reference stages into OUT_DIR (n-gons and holes, nested xforms with every op
type, a Z-up centimeter stage with a camera, reference + payload + variant + inherit, a
PointInstancer, implicit shapes, time samples, UsdPreviewSurface materials and cameras),
binary crate copies of them (.usdc, and composition_crate.usda whose sublayer, references
and payload are .usdc), and materials.usdz / materials_crate.usdz packaged with their
texture. The caller must first write OUT_DIR/textures/albedo.png. Then writes
OUT_DIR/reference.json: {"authored": [paths], "entries": [...]}, one entry per USD file
(the authored ones and every .usd/.usda/.usdc/.usdz found under the given paths) with

- "file": the path;
- "error": null, or pxr's message when Usd.Stage.Open fails;
- "meshes": {key: [[x, y, z], ...]}: three vertices per triangle, counter-clockwise front
  faces, in +Y-up meters. key is the Mesh prim path; a PointInstancer's copies are keyed by
  the prototype's mesh path and concatenated;
- "shapes": {prim path: {"min": [...], "max": [...]}}: the world bound (pxr BBoxCache,
  +Y-up meters) of every drawn implicit prim (Cube, Sphere, Cylinder, Cone, Capsule, Plane);
- "materials": {Mesh prim path: null or {"material": path, "color": [r, g, b]} or
  {"material": path, "texture": resolved path}}: the UsdPreviewSurface diffuseColor of the
  material pxr binds (UsdShade ComputeBoundMaterial), linear RGB;
- "cameras": [{"path", "position": [x, y, z], "forward": [x, y, z]}]: each drawn Camera
  prim's world position (+Y-up meters) and unit view direction (its local -Z).

Conventions applied here exactly as the importer applies them: faces are fan-triangulated
(v0, vi, vi+1), faces in holeIndices and faces of fewer than 3 vertices are skipped,
orientation = leftHanded and a mirroring world transform each reverse the winding,
purpose proxy/guide and invisible prims are skipped, values are read at the default time
code, positions are scaled by metersPerUnit and Z-up stages are rotated by -90 degrees about
X: (x, y, z) -> (x, z, -y).
"""

import json
import os
import sys

from pxr import Gf, Sdf, Sdr, Usd, UsdGeom, UsdShade, Vt

DRAWN_PURPOSES = ("default", "render")
IMPLICIT = ("Cube", "Sphere", "Cylinder", "Cone", "Capsule", "Plane")


def author_ngons(d):
    path = os.path.join(d, "ngons_holes.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    mesh = UsdGeom.Mesh.Define(stage, "/World/Ngons")
    # a triangle, a quad, a convex pentagon, a hexagon (a hole), a heptagon and a degenerate
    # 2-vertex face that must be skipped.
    pts = [(0, 0, 0), (1, 0, 0), (0, 1, 0)]
    counts, idx = [3], [0, 1, 2]
    base = len(pts)
    pts += [(2, 0, 0), (3, 0, 0), (3, 1, 0), (2, 1, 0)]
    counts.append(4)
    idx += [base, base + 1, base + 2, base + 3]
    import math
    for n, cx in ((5, 5.0), (6, 8.0), (7, 11.0)):
        base = len(pts)
        for k in range(n):
            a = 2 * math.pi * k / n
            pts.append((cx + math.cos(a), math.sin(a), 0.25 * k))
        counts.append(n)
        idx += list(range(base, base + n))
    counts.append(2)
    idx += [0, 1]
    mesh.CreatePointsAttr([Gf.Vec3f(*p) for p in pts])
    mesh.CreateFaceVertexCountsAttr(counts)
    mesh.CreateFaceVertexIndicesAttr(idx)
    mesh.CreateHoleIndicesAttr([3])
    mesh.CreateSubdivisionSchemeAttr("none")
    left = UsdGeom.Mesh.Define(stage, "/World/LeftHanded")
    left.CreatePointsAttr([(0, 0, 2), (1, 0, 2), (1, 1, 2), (0, 1, 2)])
    left.CreateFaceVertexCountsAttr([4])
    left.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
    left.CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    # a subdivision surface: imported as its control cage
    cage = UsdGeom.Mesh.Define(stage, "/World/Cage")
    cage.CreatePointsAttr([(0, 0, 4), (1, 0, 4), (1, 1, 4), (0, 1, 4), (0.5, 0.5, 5)])
    cage.CreateFaceVertexCountsAttr([4, 3, 3, 3, 3])
    cage.CreateFaceVertexIndicesAttr([0, 3, 2, 1, 0, 1, 4, 1, 2, 4, 2, 3, 4, 3, 0, 4])
    cage.CreateSubdivisionSchemeAttr("catmullClark")
    # purpose guide and proxy are not drawn, render is
    for name, purpose in (("Guide", "guide"), ("Proxy", "proxy"), ("Render", "render")):
        m = UsdGeom.Mesh.Define(stage, "/World/" + name)
        m.CreatePointsAttr([(0, 0, 6), (1, 0, 6), (0, 1, 6)])
        m.CreateFaceVertexCountsAttr([3])
        m.CreateFaceVertexIndicesAttr([0, 1, 2])
        m.CreatePurposeAttr(purpose)
    # an inactive prim is skipped
    inactive = UsdGeom.Mesh.Define(stage, "/World/Inactive")
    inactive.CreatePointsAttr([(0, 0, 7), (1, 0, 7), (0, 1, 7)])
    inactive.CreateFaceVertexCountsAttr([3])
    inactive.CreateFaceVertexIndicesAttr([0, 1, 2])
    inactive.GetPrim().SetActive(False)
    stage.GetRootLayer().Save()
    return path


def unit_quad(stage, path, z=0.0):
    m = UsdGeom.Mesh.Define(stage, path)
    m.CreatePointsAttr([(0, 0, z), (1, 0, z), (1, 1, z), (0, 1, z)])
    m.CreateFaceVertexCountsAttr([4])
    m.CreateFaceVertexIndicesAttr([0, 1, 2, 3])
    return m


def author_xforms(d):
    path = os.path.join(d, "xform_ops.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    a = UsdGeom.Xform.Define(stage, "/A")
    a.AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    a.AddRotateXOp().Set(30.0)
    a.AddRotateYOp().Set(-45.0)
    a.AddRotateZOp().Set(60.0)
    a.AddScaleOp().Set(Gf.Vec3f(2, 1, 0.5))
    b = UsdGeom.Xform.Define(stage, "/A/B")
    for i, (op, val) in enumerate((
        (UsdGeom.XformOp.TypeRotateXYZ, Gf.Vec3f(10, 20, 30)),
        (UsdGeom.XformOp.TypeRotateXZY, Gf.Vec3f(15, -25, 35)),
        (UsdGeom.XformOp.TypeRotateYXZ, Gf.Vec3f(-5, 40, 12)),
        (UsdGeom.XformOp.TypeRotateYZX, Gf.Vec3f(22, 8, -18)),
        (UsdGeom.XformOp.TypeRotateZXY, Gf.Vec3f(33, -12, 5)),
        (UsdGeom.XformOp.TypeRotateZYX, Gf.Vec3f(-7, 19, 44)),
    )):
        b.AddXformOp(op, UsdGeom.XformOp.PrecisionFloat, "r%d" % i).Set(val)
    c = UsdGeom.Xform.Define(stage, "/A/B/C")
    c.AddOrientOp().Set(Gf.Quatf(0.8, 0.2, 0.5, 0.26).GetNormalized())
    c.AddTransformOp().Set(Gf.Matrix4d(1, 0.1, 0, 0, 0, 1, 0.2, 0, 0.3, 0, 1, 0, 4, 5, 6, 1))
    pivot = c.AddTranslateOp(UsdGeom.XformOp.PrecisionFloat, "pivot")
    pivot.Set(Gf.Vec3f(0.5, 0.25, -1))
    c.AddScaleOp(UsdGeom.XformOp.PrecisionDouble, "s").Set(Gf.Vec3d(1.5, 1.5, 1.5))
    c.AddTranslateOp(UsdGeom.XformOp.PrecisionFloat, "pivot", isInverseOp=True)
    # a time-sampled op: read at the default time code (its default value)
    t = c.AddTranslateOp(UsdGeom.XformOp.PrecisionDouble, "anim")
    t.Set(Gf.Vec3d(0.1, 0.2, 0.3))
    t.Set(Gf.Vec3d(9, 9, 9), 10.0)
    unit_quad(stage, "/A/B/C/Quad")
    # a mirroring scale reverses the winding
    m = UsdGeom.Xform.Define(stage, "/A/Mirror")
    m.AddScaleOp().Set(Gf.Vec3f(-1, 1, 1))
    unit_quad(stage, "/A/Mirror/Quad")
    # !resetXformStack! ignores the parents' transforms
    r = UsdGeom.Xform.Define(stage, "/A/B/Reset")
    r.SetResetXformStack(True)
    r.AddTranslateOp().Set(Gf.Vec3d(0, 0, -5))
    unit_quad(stage, "/A/B/Reset/Quad")
    # ops authored but not in xformOpOrder are ignored
    u = UsdGeom.Xform.Define(stage, "/Unordered")
    u.AddTranslateOp().Set(Gf.Vec3d(1, 1, 1))
    u.GetPrim().CreateAttribute("xformOp:translate:unused", Sdf.ValueTypeNames.Double3).Set(Gf.Vec3d(50, 50, 50))
    unit_quad(stage, "/Unordered/Quad")
    stage.GetRootLayer().Save()
    return path


def author_zup_cm(d):
    path = os.path.join(d, "zup_centimeters.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.01)
    x = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(x.GetPrim())
    x.AddTranslateOp().Set(Gf.Vec3d(100, 200, 50))
    m = UsdGeom.Mesh.Define(stage, "/World/Box")
    m.CreatePointsAttr([(0, 0, 0), (100, 0, 0), (100, 100, 0), (0, 100, 0), (0, 0, 250), (100, 0, 250), (100, 100, 250), (0, 100, 250)])
    m.CreateFaceVertexCountsAttr([4] * 6)
    m.CreateFaceVertexIndicesAttr([0, 3, 2, 1, 4, 5, 6, 7, 0, 1, 5, 4, 1, 2, 6, 5, 2, 3, 7, 6, 3, 0, 4, 7])
    # a Z-up camera: rotateX 80 lifts its -Z view from straight down to nearly level
    cam = UsdGeom.Camera.Define(stage, "/World/Cam")
    cam.AddTranslateOp().Set(Gf.Vec3d(-300, -400, 160))
    cam.AddRotateXYZOp().Set(Gf.Vec3f(80, 0, -35))
    stage.GetRootLayer().Save()
    return path


def author_composition_parts(d):
    """The layers that composition.usda pulls in (as .usda; author_binary adds .usdc copies)."""
    asset = os.path.join(d, "comp_asset.usda")
    s = Usd.Stage.CreateNew(asset)
    UsdGeom.SetStageUpAxis(s, UsdGeom.Tokens.y)
    root = UsdGeom.Xform.Define(s, "/Asset")
    s.SetDefaultPrim(root.GetPrim())
    unit_quad(s, "/Asset/Body")
    vs = root.GetPrim().GetVariantSets().AddVariantSet("size")
    for name, scale in (("small", 0.5), ("big", 3.0)):
        vs.AddVariant(name)
        vs.SetVariantSelection(name)
        with vs.GetVariantEditContext():
            root.AddScaleOp(UsdGeom.XformOp.PrecisionFloat, "variant").Set(Gf.Vec3f(scale, scale, scale))
    vs.SetVariantSelection("small")
    s.GetRootLayer().Save()

    payload = os.path.join(d, "comp_payload.usda")
    s = Usd.Stage.CreateNew(payload)
    UsdGeom.SetStageUpAxis(s, UsdGeom.Tokens.y)
    root = UsdGeom.Xform.Define(s, "/Heavy")
    s.SetDefaultPrim(root.GetPrim())
    unit_quad(s, "/Heavy/Geo", z=1.0)
    s.GetRootLayer().Save()

    sub = os.path.join(d, "comp_sublayer.usda")
    s = Usd.Stage.CreateNew(sub)
    unit_quad(s, "/World/FromSublayer", z=3.0)
    s.GetRootLayer().Save()
    return [asset, payload, sub]


def author_composition(d, name="composition.usda", ext=".usda"):
    """Sublayer + reference + payload + variant + inherit + specialize + over + instancing;
    the layers it pulls in are the comp_*``ext`` files."""
    path = os.path.join(d, name)
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    stage.GetRootLayer().subLayerPaths.append("comp_sublayer" + ext)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    ref = UsdGeom.Xform.Define(stage, "/World/Ref")
    ref.GetPrim().GetReferences().AddReference("comp_asset" + ext)
    ref.AddTranslateOp().Set(Gf.Vec3d(5, 0, 0))
    big = UsdGeom.Xform.Define(stage, "/World/RefBig")
    big.GetPrim().GetReferences().AddReference("comp_asset" + ext)
    big.GetPrim().GetVariantSets().GetVariantSet("size").SetVariantSelection("big")
    pay = UsdGeom.Xform.Define(stage, "/World/Pay")
    pay.GetPrim().GetPayloads().AddPayload("comp_payload" + ext)
    # a class whose opinion every inheriting prim receives
    cls = stage.CreateClassPrim("/_Base")
    UsdGeom.Xform(cls).AddTranslateOp(UsdGeom.XformOp.PrecisionFloat, "inherited").Set(Gf.Vec3f(0, 7, 0))
    unit_quad(stage, "/_Base/Shape", z=2.0)
    inh = UsdGeom.Xform.Define(stage, "/World/Inherits")
    inh.GetPrim().GetInherits().AddInherit("/_Base")
    spec = UsdGeom.Xform.Define(stage, "/World/Specializes")
    spec.GetPrim().GetSpecializes().AddSpecialize("/_Base")
    spec.GetPrim().GetAttribute("xformOp:translate:inherited").Set(Gf.Vec3f(0, -7, 0))
    # an over on referenced content moves it
    over = stage.OverridePrim("/World/Ref/Body")
    UsdGeom.Xform(over).AddTranslateOp().Set(Gf.Vec3d(0, 0, -2))
    # instanceable references share a prototype; both copies are drawn
    for i in range(2):
        inst = UsdGeom.Xform.Define(stage, "/World/Inst%d" % i)
        inst.GetPrim().GetReferences().AddReference("comp_asset" + ext)
        inst.GetPrim().SetInstanceable(True)
        inst.AddTranslateOp().Set(Gf.Vec3d(0, 0, 10 + 3 * i))
    stage.GetRootLayer().Save()
    return path


def author_instancer(d):
    path = os.path.join(d, "point_instancer.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.Xform.Define(stage, "/World").AddTranslateOp().Set(Gf.Vec3d(0, 1, 0))
    pi = UsdGeom.PointInstancer.Define(stage, "/World/PI")
    protos = UsdGeom.Scope.Define(stage, "/World/PI/Protos")
    tri = UsdGeom.Xform.Define(stage, "/World/PI/Protos/Tri")
    tri.AddScaleOp().Set(Gf.Vec3f(2, 2, 2))
    m = UsdGeom.Mesh.Define(stage, "/World/PI/Protos/Tri/Mesh")
    m.CreatePointsAttr([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    m.CreateFaceVertexCountsAttr([3])
    m.CreateFaceVertexIndicesAttr([0, 1, 2])
    unit_quad(stage, "/World/PI/Protos/Quad")
    pi.CreatePrototypesRel().SetTargets([tri.GetPath(), Sdf.Path("/World/PI/Protos/Quad")])
    pi.CreateProtoIndicesAttr([0, 1, 1, 0])
    pi.CreatePositionsAttr([Gf.Vec3f(0, 0, 0), Gf.Vec3f(3, 0, 0), Gf.Vec3f(0, 3, 0), Gf.Vec3f(0, 0, 3)])
    pi.CreateOrientationsAttr([Gf.Quath(1, 0, 0, 0), Gf.Quath(0.7071, 0, 0.7071, 0), Gf.Quath(0.7071, 0.7071, 0, 0), Gf.Quath(1, 0, 0, 0)])
    pi.CreateScalesAttr([Gf.Vec3f(1, 1, 1), Gf.Vec3f(2, 1, 1), Gf.Vec3f(1, 1, 1), Gf.Vec3f(0.5, 0.5, 0.5)])
    stage.GetRootLayer().Save()
    return path


def author_shapes(d):
    path = os.path.join(d, "implicit_shapes.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.SetStageMetersPerUnit(stage, 0.1)
    c = UsdGeom.Cube.Define(stage, "/Cube")
    c.CreateSizeAttr(3.0)
    c.AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    s = UsdGeom.Sphere.Define(stage, "/Sphere")
    s.CreateRadiusAttr(2.0)
    s.AddTranslateOp().Set(Gf.Vec3d(10, 0, 0))
    for i, axis in enumerate("XYZ"):
        cy = UsdGeom.Cylinder.Define(stage, "/Cylinder" + axis)
        cy.CreateRadiusAttr(0.5)
        cy.CreateHeightAttr(4.0)
        cy.CreateAxisAttr(axis)
        cy.AddTranslateOp().Set(Gf.Vec3d(0, 10 * (i + 1), 0))
        co = UsdGeom.Cone.Define(stage, "/Cone" + axis)
        co.CreateRadiusAttr(1.5)
        co.CreateHeightAttr(2.0)
        co.CreateAxisAttr(axis)
        co.AddTranslateOp().Set(Gf.Vec3d(20, 10 * (i + 1), 0))
        ca = UsdGeom.Capsule.Define(stage, "/Capsule" + axis)
        ca.CreateRadiusAttr(0.75)
        ca.CreateHeightAttr(3.0)
        ca.CreateAxisAttr(axis)
        ca.AddTranslateOp().Set(Gf.Vec3d(30, 10 * (i + 1), 0))
    p = UsdGeom.Plane.Define(stage, "/Plane")
    p.CreateWidthAttr(4.0)
    p.CreateLengthAttr(6.0)
    p.CreateAxisAttr("Y")
    UsdGeom.Cube.Define(stage, "/DefaultCube").AddTranslateOp().Set(Gf.Vec3d(0, 0, -10))
    stage.GetRootLayer().Save()
    return path


def author_time_samples(d):
    """Attributes with time samples, read at the default time code as pxr does: a default
    plus samples reads the default, samples alone read nothing (an op is then identity and
    a mesh without points is not drawn), and samples in a stronger layer do not hide a
    weaker layer's default."""
    weak = os.path.join(d, "time_weak.usda")
    s = Usd.Stage.CreateNew(weak)
    UsdGeom.Xform.Define(s, "/World/Layered").AddTranslateOp().Set(Gf.Vec3d(1, 2, 3))
    unit_quad(s, "/World/Layered/Quad")
    s.GetRootLayer().Save()

    path = os.path.join(d, "time_samples.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetStartTimeCode(1)
    stage.SetEndTimeCode(24)
    stage.GetRootLayer().subLayerPaths.append("time_weak.usda")
    stage.GetPrimAtPath("/World/Layered").GetAttribute("xformOp:translate").Set(Gf.Vec3d(9, 9, 9), 5.0)
    both = UsdGeom.Xform.Define(stage, "/World/Both")
    rot = both.AddRotateYOp()
    rot.Set(30.0)
    rot.Set(-60.0, 1.0)
    rot.Set(120.0, 24.0)
    unit_quad(stage, "/World/Both/Quad")
    only = UsdGeom.Xform.Define(stage, "/World/SamplesOnly")
    op = only.AddTranslateOp()
    op.Set(Gf.Vec3d(4, 0, 0), 1.0)
    op.Set(Gf.Vec3d(8, 0, 0), 24.0)
    unit_quad(stage, "/World/SamplesOnly/Quad")
    animated = unit_quad(stage, "/World/AnimatedPoints", z=-1.0)
    animated.GetPointsAttr().Set([(0, 0, -3), (2, 0, -3), (2, 2, -3), (0, 2, -3)], 12.0)
    gone = UsdGeom.Mesh.Define(stage, "/World/SampledPointsOnly")
    gone.CreatePointsAttr().Set([(0, 0, 5), (1, 0, 5), (0, 1, 5)], 1.0)
    gone.CreateFaceVertexCountsAttr([3])
    gone.CreateFaceVertexIndicesAttr([0, 1, 2])
    stage.GetRootLayer().Save()
    return path


def preview_material(stage, path, color=None, texture=None):
    """A UsdPreviewSurface material: a constant diffuseColor, or one read from `texture`."""
    mat = UsdShade.Material.Define(stage, path)
    surf = UsdShade.Shader.Define(stage, path + "/Surface")
    surf.CreateIdAttr("UsdPreviewSurface")
    mat.CreateSurfaceOutput().ConnectToSource(surf.ConnectableAPI(), "surface")
    if color is not None:
        surf.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).Set(Gf.Vec3f(*color))
    if texture is not None:
        st = UsdShade.Shader.Define(stage, path + "/St")
        st.CreateIdAttr("UsdPrimvarReader_float2")
        st.CreateInput("varname", Sdf.ValueTypeNames.Token).Set("st")
        img = UsdShade.Shader.Define(stage, path + "/Image")
        img.CreateIdAttr("UsdUVTexture")
        img.CreateInput("file", Sdf.ValueTypeNames.Asset).Set(texture)
        img.CreateInput("st", Sdf.ValueTypeNames.Float2).ConnectToSource(st.ConnectableAPI(), "result")
        rgb = img.CreateOutput("rgb", Sdf.ValueTypeNames.Float3)
        surf.CreateInput("diffuseColor", Sdf.ValueTypeNames.Color3f).ConnectToSource(rgb)
    return mat


def bind(prim, mat):
    UsdShade.MaterialBindingAPI.Apply(prim).Bind(mat)


def author_materials(d):
    """Constant and textured UsdPreviewSurface materials, an inherited and an overriding
    binding, an unauthored diffuseColor (pxr's fallback) and two cameras. The texture
    OUT_DIR/textures/albedo.png is written by the caller (the Rust test)."""
    png = os.path.join(d, "textures", "albedo.png")
    if not os.path.isfile(png):
        sys.exit("pxr_triangles.py: %s must exist (the caller writes the test texture)" % png)
    path = os.path.join(d, "materials.usda")
    stage = Usd.Stage.CreateNew(path)
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    red = preview_material(stage, "/World/Looks/Red", color=(0.9, 0.1, 0.05))
    blue = preview_material(stage, "/World/Looks/Blue", color=(0.05, 0.2, 0.8))
    plain = preview_material(stage, "/World/Looks/Unauthored")
    tex = preview_material(stage, "/World/Looks/Tex", texture="textures/albedo.png")
    group = UsdGeom.Xform.Define(stage, "/World/Group")
    group.AddTranslateOp().Set(Gf.Vec3d(0, 0, -3))
    bind(group.GetPrim(), blue)
    unit_quad(stage, "/World/Group/InheritsBlue")
    own = unit_quad(stage, "/World/Group/OwnRed", z=1.0)
    bind(own.GetPrim(), red)
    textured = unit_quad(stage, "/World/Textured", z=2.0)
    UsdGeom.PrimvarsAPI(textured).CreatePrimvar("st", Sdf.ValueTypeNames.TexCoord2fArray, UsdGeom.Tokens.vertex).Set([(0, 0), (1, 0), (1, 1), (0, 1)])
    bind(textured.GetPrim(), tex)
    fallback = unit_quad(stage, "/World/Fallback", z=3.0)
    bind(fallback.GetPrim(), plain)
    cam = UsdGeom.Camera.Define(stage, "/World/Cam")
    cam.AddTranslateOp().Set(Gf.Vec3d(0.5, 1.6, 6))
    cam.AddRotateXYZOp().Set(Gf.Vec3f(-12, 25, 0))
    rig = UsdGeom.Xform.Define(stage, "/World/Rig")
    rig.AddTranslateOp().Set(Gf.Vec3d(-2, 0.5, 1))
    rig.AddRotateYOp().Set(-120.0)
    rig.AddScaleOp().Set(Gf.Vec3f(2, 2, 2))
    arm = UsdGeom.Camera.Define(stage, "/World/Rig/ArmCam")
    arm.AddTranslateOp().Set(Gf.Vec3d(0, 1, 0.5))
    arm.AddRotateXOp().Set(20.0)
    stage.GetRootLayer().Save()
    return path


def author_binary(d, authored):
    """Binary crate copies: each authored stage exported as .usdc (its sublayers, references
    and payloads still the .usda files), and composition_crate.usda whose sublayer,
    references and payload are .usdc layers."""
    out = []
    for path in authored:
        crate = path[:-len(".usda")] + ".usdc"
        if not Sdf.Layer.FindOrOpen(path).Export(crate):
            sys.exit("pxr_triangles.py: cannot export %s" % crate)
        out.append(crate)
    for part in author_composition_parts(d):
        crate = part[:-len(".usda")] + ".usdc"
        if not Sdf.Layer.FindOrOpen(part).Export(crate):
            sys.exit("pxr_triangles.py: cannot export %s" % crate)
    out.append(author_composition(d, "composition_crate.usda", ".usdc"))
    return out


def author_usdz(d):
    """materials.usda and materials.usdc each packaged with their texture as .usdz (a text
    and a crate root layer)."""
    from pxr import UsdUtils
    out = []
    for root, name in (("materials.usda", "materials.usdz"), ("materials.usdc", "materials_crate.usdz")):
        path = os.path.join(d, name)
        if not UsdUtils.CreateNewUsdzPackage(Sdf.AssetPath(os.path.join(d, root)), path):
            sys.exit("pxr_triangles.py: cannot package %s" % path)
        out.append(path)
    return out


def to_y_up_meters(stage):
    mpu = UsdGeom.GetStageMetersPerUnit(stage)
    z_up = UsdGeom.GetStageUpAxis(stage) == UsdGeom.Tokens.z

    def convert(p):
        x, y, z = p[0] * mpu, p[1] * mpu, p[2] * mpu
        return [x, z, -y] if z_up else [x, y, z]

    return convert


def mesh_triangles(prim, world, convert, t=None):
    mesh = UsdGeom.Mesh(prim)
    t = Usd.TimeCode.Default() if t is None else t
    points = mesh.GetPointsAttr().Get(t) or []
    counts = mesh.GetFaceVertexCountsAttr().Get(t) or []
    indices = mesh.GetFaceVertexIndicesAttr().Get(t) or []
    holes = set(mesh.GetHoleIndicesAttr().Get(t) or [])
    try:
        points = [Gf.Vec3d(p[0], p[1], p[2]) for p in points]
    except (TypeError, IndexError):
        return None  # points that are not an array of 3-vectors
    if sum(counts) != len(indices) or any(i < 0 or i >= len(points) for i in indices):
        return None
    flip = (mesh.GetOrientationAttr().Get(t) == UsdGeom.Tokens.leftHanded) != (world.GetDeterminant() < 0)
    wp = [convert(world.Transform(p)) for p in points]
    out = []
    offset = 0
    for face, n in enumerate(counts):
        if n >= 3 and face not in holes:
            for i in range(1, n - 1):
                a, b, c = indices[offset], indices[offset + i], indices[offset + i + 1]
                if flip:
                    b, c = c, b
                out += [wp[a], wp[b], wp[c]]
        offset += n
    return out


def drawn(prim):
    img = UsdGeom.Imageable(prim)
    if not img:
        return True
    return img.ComputePurpose() in DRAWN_PURPOSES and img.ComputeVisibility() != UsdGeom.Tokens.invisible


def sdr_default(shader_id, name):
    node = Sdr.Registry().GetShaderNodeByIdentifier(shader_id)
    inp = node.GetShaderInput(name) if node else None
    return inp.GetDefaultValue() if inp else None


def bound_material(prim):
    """The bound material's base color as pxr resolves it: {"material": path, "color": [r, g, b]}
    for a constant UsdPreviewSurface diffuseColor (its Sdr default when unauthored),
    {"material": path, "texture": resolved file} for one read from a UsdUVTexture, None for
    no bound UsdPreviewSurface material or another kind of connection."""
    mat, _ = UsdShade.MaterialBindingAPI(prim).ComputeBoundMaterial()
    if not mat:
        return None
    surface = mat.ComputeSurfaceSource()[0]
    if not surface or surface.GetIdAttr().Get() != "UsdPreviewSurface":
        return None
    out = {"material": str(mat.GetPath())}
    diffuse = surface.GetInput("diffuseColor")
    if diffuse and diffuse.HasConnectedSource():
        source = diffuse.GetConnectedSource()[0]
        tex = UsdShade.Shader(source.GetPrim())
        if tex.GetIdAttr().Get() != "UsdUVTexture":
            return None
        f = tex.GetInput("file")
        asset = f.Get() if f else None
        out["texture"] = asset.resolvedPath if asset is not None else ""
        return out
    value = diffuse.Get() if diffuse else None
    if value is None:
        value = sdr_default("UsdPreviewSurface", "diffuseColor")
    out["color"] = [float(value[0]), float(value[1]), float(value[2])]
    return out


def camera_pose(prim, world, stage):
    """A camera's position (+Y-up meters) and unit view direction (its local -Z)."""
    convert = to_y_up_meters(stage)
    position = convert(world.Transform(Gf.Vec3d(0, 0, 0)))
    forward = Gf.Vec3d(*convert(world.TransformDir(Gf.Vec3d(0, 0, -1)))).GetNormalized()
    return {"path": str(prim.GetPath()), "position": position, "forward": [forward[0], forward[1], forward[2]]}


def animated_times(prim):
    """The time codes of the time-sampled xform ops on `prim` and its ancestors (sorted,
    empty for a prim whose transform is not time-sampled)."""
    times = set()
    p = prim
    while p and not p.IsPseudoRoot():
        x = UsdGeom.Xformable(p)
        if x:
            for op in x.GetOrderedXformOps():
                times.update(op.GetTimeSamples())
        p = p.GetParent()
    return sorted(times)


def animated_mesh(prim, convert, times, points_default):
    """A moving mesh's triangles at its first, middle and last sample time (numeric time
    codes: the samples, not the default), with its points as read at the default time
    (their own time samples are not followed)."""
    picks = sorted(set([times[0], times[len(times) // 2], times[-1]]))
    out = {"times": picks, "triangles": []}
    for code in picks:
        t = Usd.TimeCode(code)
        world = UsdGeom.XformCache(t).GetLocalToWorldTransform(prim)
        out["triangles"].append(mesh_triangles(prim, world, convert, points_default) or [])
    return out


def dump(path):
    entry = {"file": path, "error": None, "meshes": {}, "shapes": {}, "materials": {}, "cameras": [], "animated": {}, "time_codes_per_second": None}
    try:
        stage = Usd.Stage.Open(path)
    except Exception as e:  # pxr raises Tf.ErrorException for files it cannot read
        entry["error"] = str(e).strip().splitlines()[-1] if str(e).strip() else repr(e)
        return entry
    if stage is None:
        entry["error"] = "Usd.Stage.Open returned None"
        return entry
    convert = to_y_up_meters(stage)
    t = Usd.TimeCode.Default()
    cache = UsdGeom.XformCache(t)
    bboxes = UsdGeom.BBoxCache(t, list(DRAWN_PURPOSES))
    it = iter(Usd.PrimRange.Stage(stage, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)))
    for prim in it:
        if not drawn(prim):
            it.PruneChildren()
            continue
        type_name = str(prim.GetTypeName())
        if type_name == "Mesh":
            tris = mesh_triangles(prim, cache.GetLocalToWorldTransform(prim), convert)
            times = animated_times(prim)
            if times and tris is not None:
                # A moving subject here: compared at its sample times, not the default.
                entry["animated"][str(prim.GetPath())] = animated_mesh(prim, convert, times, t)
                entry["time_codes_per_second"] = stage.GetTimeCodesPerSecond()
                continue
            if tris is not None:
                entry["meshes"].setdefault(str(prim.GetPath()), []).extend(tris)
                entry["materials"][str(prim.GetPath())] = bound_material(prim)
        elif type_name == "Camera":
            entry["cameras"].append(camera_pose(prim, cache.GetLocalToWorldTransform(prim), stage))
        elif type_name in IMPLICIT:
            r = bboxes.ComputeWorldBound(prim).ComputeAlignedRange()
            if not r.IsEmpty():
                corners = [convert(r.GetCorner(i)) for i in range(8)]
                entry["shapes"][str(prim.GetPath())] = {
                    "min": [min(c[k] for c in corners) for k in range(3)],
                    "max": [max(c[k] for c in corners) for k in range(3)],
                }
        elif type_name == "PointInstancer":
            it.PruneChildren()
            instancer(prim, cache, convert, entry)
    return entry


def instancer(prim, cache, convert, entry):
    pi = UsdGeom.PointInstancer(prim)
    t = Usd.TimeCode.Default()
    protos = pi.GetPrototypesRel().GetTargets()
    indices = pi.GetProtoIndicesAttr().Get(t) or []
    xforms = pi.ComputeInstanceTransformsAtTime(t, t)
    pi_world = cache.GetLocalToWorldTransform(prim)
    stage = prim.GetStage()
    for inst, proto_index in zip(xforms, indices):
        if proto_index < 0 or proto_index >= len(protos):
            continue
        proto = stage.GetPrimAtPath(protos[proto_index])
        if not proto:
            continue
        for p in Usd.PrimRange(proto, Usd.TraverseInstanceProxies(Usd.PrimDefaultPredicate)):
            if str(p.GetTypeName()) != "Mesh" or not drawn(p):
                continue
            # ComputeInstanceTransformsAtTime already holds the prototype root's transform.
            rel = Gf.Matrix4d(1) if p == proto else cache.ComputeRelativeTransform(p, proto)[0]
            tris = mesh_triangles(p, rel * inst * pi_world, convert)
            if tris is not None:
                entry["meshes"].setdefault(str(p.GetPath()), []).extend(tris)


def main():
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    author_composition_parts(out_dir)
    authored = [f(out_dir) for f in (author_ngons, author_xforms, author_zup_cm, author_composition, author_instancer, author_shapes, author_time_samples, author_materials)]
    authored += author_binary(out_dir, authored)
    authored += author_usdz(out_dir)
    files = list(authored)
    for arg in sys.argv[2:]:
        if os.path.isdir(arg):
            for root, _, names in os.walk(arg):
                files += [os.path.join(root, n) for n in names if n.lower().endswith((".usd", ".usda", ".usdc", ".usdz"))]
        else:
            files.append(arg)
    entries = [dump(f) for f in sorted(set(files))]
    with open(os.path.join(out_dir, "reference.json"), "w") as f:
        json.dump({"authored": sorted(authored), "entries": entries}, f)
    print("pxr reference: %d files, %d opened" % (len(entries), sum(e["error"] is None for e in entries)))


if __name__ == "__main__":
    main()

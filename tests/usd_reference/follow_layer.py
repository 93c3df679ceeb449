"""Reads a GAIT moving-subject layer (follow.usda) with Pixar's usd-core and prints what
pxr sees as JSON: the camera's world position, view direction and fields of view at
every time sample, and for every Mesh under the Subject prim its first point in world
space at every time sample.

usage: follow_layer.py LAYER ROOT_PRIM
"""
import json
import sys

from pxr import Gf, Usd, UsdGeom


def main():
    layer_path, root = sys.argv[1], sys.argv[2]
    stage = Usd.Stage.Open(layer_path)
    camera_prim = stage.GetPrimAtPath(root + "/Camera")
    camera = UsdGeom.Camera(camera_prim)
    xformable = UsdGeom.Xformable(camera_prim)
    times = camera_prim.GetAttribute("xformOp:transform").GetTimeSamples()
    frames = []
    for t in times:
        m = xformable.ComputeLocalToWorldTransform(t)
        gf = camera.GetCamera(t)
        frames.append({
            "position": list(m.Transform(Gf.Vec3d(0, 0, 0))),
            "forward": list(m.TransformDir(Gf.Vec3d(0, 0, -1)).GetNormalized()),
            "vertical_fov_deg": gf.GetFieldOfView(Gf.Camera.FOVVertical),
            "horizontal_fov_deg": gf.GetFieldOfView(Gf.Camera.FOVHorizontal),
        })
    parts = []
    subject = stage.GetPrimAtPath(root + "/Subject")
    for prim in subject.GetChildren():
        if not prim.IsA(UsdGeom.Mesh):
            continue
        mesh = UsdGeom.Mesh(prim)
        first = mesh.GetPointsAttr().Get()[0]
        samples = prim.GetAttribute("xformOp:transform").GetTimeSamples()
        points = [list(UsdGeom.Xformable(prim).ComputeLocalToWorldTransform(t).Transform(Gf.Vec3d(first))) for t in samples]
        parts.append({"name": prim.GetName(), "points": points, "faces": len(mesh.GetFaceVertexCountsAttr().Get())})
    print(json.dumps({
        "time_codes_per_second": stage.GetTimeCodesPerSecond(),
        "subject_name": subject.GetAttribute("gait:name").Get(),
        "frames": frames,
        "parts": parts,
    }))


if __name__ == "__main__":
    main()

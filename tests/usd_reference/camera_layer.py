"""Reads a GAIT camera layer with Pixar's usd-core and prints what pxr sees as JSON.

usage: camera_layer.py LAYER CAMERA_PATH [SCENE]

With SCENE, an in-memory stage sublayers the camera layer over SCENE (camera layer
strongest) and the report also says whether the scene's root prims are still there.
The positions are world positions in the layer's own units and axes.
"""
import json
import sys

from pxr import Gf, Sdf, Usd, UsdGeom


def main():
    layer_path, camera_path = sys.argv[1], sys.argv[2]
    scene = sys.argv[3] if len(sys.argv) > 3 else None
    if scene is None:
        stage = Usd.Stage.Open(layer_path)
    else:
        root = Sdf.Layer.CreateAnonymous(".usda")
        root.subLayerPaths.append(layer_path)
        root.subLayerPaths.append(scene)
        stage = Usd.Stage.Open(root)
    prim = stage.GetPrimAtPath(camera_path)
    report = {
        "up_axis": UsdGeom.GetStageUpAxis(Usd.Stage.Open(layer_path)),
        "meters_per_unit": UsdGeom.GetStageMetersPerUnit(Usd.Stage.Open(layer_path)),
        "time_codes_per_second": Usd.Stage.Open(layer_path).GetTimeCodesPerSecond(),
        "is_camera": bool(prim) and prim.IsA(UsdGeom.Camera),
    }
    if report["is_camera"]:
        camera = UsdGeom.Camera(prim)
        xformable = UsdGeom.Xformable(prim)
        transform_attr = prim.GetAttribute("xformOp:transform")
        times = transform_attr.GetTimeSamples()
        report["transform_samples"] = len(times)
        report["focal_length_samples"] = len(camera.GetFocalLengthAttr().GetTimeSamples())
        frames = []
        for t in times:
            m = xformable.ComputeLocalToWorldTransform(t)
            p = m.Transform(Gf.Vec3d(0, 0, 0))
            d = m.TransformDir(Gf.Vec3d(0, 0, -1)).GetNormalized()
            fov = camera.GetCamera(t).GetFieldOfView(Gf.Camera.FOVVertical)
            frames.append({"time": t, "position": list(p), "forward": list(d), "vertical_fov_deg": fov})
        report["frames"] = frames
    if scene is not None:
        scene_stage = Usd.Stage.Open(scene)
        report["scene_prims_kept"] = all(stage.GetPrimAtPath(p.GetPath()).IsValid() for p in scene_stage.GetPseudoRoot().GetChildren())
        report["scene_root_prims"] = len(scene_stage.GetPseudoRoot().GetChildren())
    print(json.dumps(report))


if __name__ == "__main__":
    main()

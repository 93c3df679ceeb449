"""Renders the image docs/blender.md shows: the tour camera's view of the shared living
room at its best keyframe, from headless bpy with Blender's Workbench renderer.

    python blender/render_docs.py OUT.png      (in blender/ci.sh's venv)
"""

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import bpy  # noqa: E402

import gait_blender  # noqa: E402

gait_blender.register()
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = 30
bpy.ops.import_scene.gltf(filepath=str(HERE.parent.parent / "shared" / "scenes" / "living-room" / "furnished_living_room.gltf"))
assert bpy.ops.gait.suggest_tour() == {"FINISHED"}
best = max(scene.timeline_markers, key=lambda m: float(m.name.rsplit(" ", 1)[1]))
scene.frame_set(best.frame)
scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.light = "STUDIO"
scene.display.shading.color_type = "TEXTURE"
scene.render.resolution_x, scene.render.resolution_y, scene.render.resolution_percentage = 480, 320, 100
scene.render.filepath = sys.argv[-1]
bpy.ops.render.render(write_still=True)
print(f"{sys.argv[-1]}: marker {best.name!r} at frame {best.frame}")

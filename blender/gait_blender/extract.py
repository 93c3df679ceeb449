"""The open Blender scene as the runtime's meshes, in memory.

`scene_meshes` walks the evaluated depsgraph (modifiers applied, instances expanded),
triangulates every visible object with geometry and returns the dicts
`gait.Scene.from_meshes` takes: one per object instance and material, in the runtime's
world (meters, +Y up, through `convert.blender_to_runtime`), with the material's base
colour and, where the base colour comes from an image texture, that image and the UVs.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .convert import blender_to_runtime

#: Object types whose evaluated geometry is a mesh.
GEOMETRY_TYPES = {"MESH", "CURVE", "SURFACE", "FONT", "META"}
#: The collection whose objects are structure (walls, floor, ceiling) to the judge.
STRUCTURE_COLLECTION = "GAIT Structure"
#: The custom property that gives an object its role ("structure" or "subject").
ROLE_PROPERTY = "gait_role"
#: Textures larger than this (pixels a side) are subsampled before they are handed over:
#: the runtime keeps at most 1024 (its max_texture_side).
MAX_TEXTURE_SIDE = 1024


class NoMeshError(ValueError):
    """The scene holds no visible geometry to plan in."""


@dataclass
class Extracted:
    """What `scene_meshes` found: the mesh dicts, the role overrides {label: role}, the
    object name of each instance id, and how many triangles went over."""

    meshes: list = field(default_factory=list)
    roles: dict = field(default_factory=dict)
    objects: dict = field(default_factory=dict)
    triangles: int = 0


def _srgb_from_linear(x: np.ndarray) -> np.ndarray:
    x = np.clip(x, 0.0, 1.0)
    return np.where(x <= 0.0031308, 12.92 * x, 1.055 * np.power(x, 1 / 2.4) - 0.055)


def image_rgba8(image) -> np.ndarray | None:
    """A Blender image as (H, W, 4) uint8 sRGB, top row first, at most MAX_TEXTURE_SIDE a
    side; None when it has no pixels (missing file)."""
    w, h = image.size
    if w == 0 or h == 0 or image.channels not in (3, 4):
        return None
    pixels = np.empty(w * h * image.channels, np.float32)
    image.pixels.foreach_get(pixels)
    pixels = pixels.reshape(h, w, image.channels)[::-1]  # Blender stores the bottom row first.
    step = max(1, -(-max(w, h) // MAX_TEXTURE_SIDE))
    pixels = pixels[::step, ::step]
    if image.is_float or image.colorspace_settings.name not in ("sRGB", "Filmic sRGB", "AgX Base sRGB"):
        # Float buffers hold linear values; the runtime takes sRGB bytes.
        pixels = np.concatenate([_srgb_from_linear(pixels[..., :3]), pixels[..., 3:]], axis=2)
    if image.channels == 3:
        pixels = np.concatenate([pixels, np.ones(pixels.shape[:2] + (1,), np.float32)], axis=2)
    return np.ascontiguousarray(np.clip(pixels * 255.0 + 0.5, 0, 255).astype(np.uint8))


def base_color(material):
    """(linear RGBA base colour factor, image or None) of a material: the Principled BSDF
    (or the node that feeds the output) "Base Color" input, its image when an Image
    Texture node feeds it, else the viewport colour. None gives the default grey."""
    if material is None:
        return (0.8, 0.8, 0.8, 1.0), None
    if material.use_nodes and material.node_tree is not None:
        for node in material.node_tree.nodes:
            socket = node.inputs.get("Base Color") if node.type == "BSDF_PRINCIPLED" else None
            if socket is None:
                continue
            if socket.is_linked:
                source = socket.links[0].from_node
                if source.type == "TEX_IMAGE" and source.image is not None:
                    return (1.0, 1.0, 1.0, 1.0), source.image
            return tuple(float(c) for c in socket.default_value), None
    return tuple(float(c) for c in material.diffuse_color), None


def object_role(obj) -> str | None:
    """The role an object asks for: its `gait_role` custom property ("structure" or
    "subject"), else "structure" when it lies in the GAIT Structure collection."""
    role = obj.get(ROLE_PROPERTY)
    if role is not None:
        role = str(role).strip().lower()
        if role not in ("structure", "subject"):
            raise ValueError(f"object {obj.name!r}: custom property {ROLE_PROPERTY} is {role!r}; expected 'structure' or 'subject'")
        return role
    if any(c.name == STRUCTURE_COLLECTION for c in obj.users_collection):
        return "structure"
    return None


def _is_visible(instance, view_layer) -> bool:
    original = instance.object.original
    if instance.is_instance:
        # An instance is shown when what instances it is (its parent) is shown.
        original = instance.parent.original if instance.parent is not None else original
    try:
        return original.visible_get(view_layer=view_layer)
    except (TypeError, RuntimeError, ReferenceError):
        return True


def scene_meshes(depsgraph, scale_length: float, skip=()) -> Extracted:
    """Every visible object with geometry in the evaluated `depsgraph` as mesh dicts for
    `gait.Scene.from_meshes` (meters, +Y up), one per object instance and material
    slot, sharing the instance's id; objects whose name is in `skip` (the add-on's own
    cameras never are geometry, but a caller may skip more) are left out. Raises
    NoMeshError when nothing is left."""
    out = Extracted()
    view_layer = depsgraph.view_layer
    textures: dict = {}
    next_id = 1
    for instance in depsgraph.object_instances:
        obj = instance.object
        if obj.type not in GEOMETRY_TYPES or obj.original.name in skip or not _is_visible(instance, view_layer):
            continue
        matrix = np.array(instance.matrix_world, dtype=np.float64)
        try:
            mesh = obj.to_mesh()
        except RuntimeError:
            continue
        try:
            if mesh is None or len(mesh.polygons) == 0:
                continue
            mesh.calc_loop_triangles()
            nv, nt = len(mesh.vertices), len(mesh.loop_triangles)
            if nt == 0:
                continue
            co = np.empty(nv * 3, np.float32)
            mesh.vertices.foreach_get("co", co)
            co = co.reshape(nv, 3).astype(np.float64)
            world = co @ matrix[:3, :3].T + matrix[:3, 3]
            positions = blender_to_runtime(world, scale_length).astype(np.float32)
            tris = np.empty(nt * 3, np.int64)
            mesh.loop_triangles.foreach_get("vertices", tris)
            tris = tris.reshape(nt, 3)
            loops = np.empty(nt * 3, np.int64)
            mesh.loop_triangles.foreach_get("loops", loops)
            loops = loops.reshape(nt, 3)
            slots = np.empty(nt, np.int64)
            mesh.loop_triangles.foreach_get("material_index", slots)
            if np.linalg.det(matrix[:3, :3]) < 0:
                # A mirroring transform turns the winding round.
                tris, loops = tris[:, ::-1], loops[:, ::-1]
            uv_layer = mesh.uv_layers.active
            label = obj.original.name
            role = object_role(obj.original)
            if role is not None:
                out.roles[label] = role
            instance_id = next_id
            next_id += 1
            out.objects[instance_id] = label
            materials = [s.material for s in obj.material_slots] or [None]
            for slot in np.unique(slots):
                part = slots == slot
                material = materials[min(int(slot), len(materials) - 1)]
                color, image = base_color(material)
                entry = {
                    "name": label if len(materials) == 1 else f"{label}/{material.name if material else slot}",
                    "label": label,
                    "instance_id": instance_id,
                    "base_color": color,
                    "double_sided": not (material is not None and material.use_backface_culling),
                }
                rgba = None
                if image is not None and uv_layer is not None:
                    if image.name not in textures:
                        textures[image.name] = image_rgba8(image)
                    rgba = textures[image.name]
                if rgba is not None:
                    # Textured: one vertex per triangle corner, so UV seams stay sharp.
                    uv = np.empty(len(mesh.loops) * 2, np.float32)
                    uv_layer.data.foreach_get("uv", uv)
                    uv = uv.reshape(-1, 2)[loops[part].ravel()]
                    uv[:, 1] = 1.0 - uv[:, 1]  # Blender's v grows upwards, the runtime's down.
                    entry.update(positions=positions[tris[part].ravel()], indices=np.arange(3 * int(part.sum())).reshape(-1, 3), uvs=uv, texture=rgba)
                else:
                    used, remap = np.unique(tris[part], return_inverse=True)
                    entry.update(positions=positions[used], indices=remap.reshape(-1, 3))
                out.meshes.append(entry)
                out.triangles += int(part.sum())
        finally:
            obj.to_mesh_clear()
    if not out.meshes:
        raise NoMeshError(f"scene {depsgraph.scene.name!r} (view layer {view_layer.name!r}) has no visible mesh to plan in: add a mesh or unhide one")
    return out

# Pushes the MeshInstances under a node into a GaitDirector (add_mesh), so the runtime
# plans on the level's own geometry. Each mesh's label is its node's name (the runtime
# reads roles from labels: "Floor", "Wall", "Ceiling" are structure, the rest subjects),
# its color its surface material's albedo (white without one).
#
#   var pusher = preload("res://addons/gait/mesh_pusher.gd")
#   var count = pusher.push_meshes(director, $Level)   # -1 on error: director.last_error()
#   director.build_scene()
extends Reference


# Adds every surface of every visible MeshInstance under `root` (root included) in world
# space. Returns the surfaces added, or -1 when add_mesh refused one.
static func push_meshes(director, root: Node) -> int:
	var count := 0
	var stack := [root]
	while not stack.empty():
		var node = stack.pop_back()
		for child in node.get_children():
			stack.push_back(child)
		if not (node is MeshInstance) or node.mesh == null or not node.is_visible_in_tree():
			continue
		for surface in range(node.mesh.get_surface_count()):
			var arrays := _surface_arrays(node.mesh, surface)
			if arrays.empty():
				continue
			var indices = arrays[Mesh.ARRAY_INDEX]
			if indices == null:
				indices = PoolIntArray()
			var ok = director.add_mesh(arrays[Mesh.ARRAY_VERTEX], indices, _world_transform(node),
					node.name, _albedo(node, surface))
			if not ok:
				return -1
			count += 1
	return count


# A primitive's arrays come from get_mesh_arrays(): surface_get_arrays() asks the
# VisualServer, which holds nothing on a headless (server) build.
static func _surface_arrays(mesh: Mesh, surface: int) -> Array:
	if mesh is PrimitiveMesh:
		return mesh.get_mesh_arrays() if surface == 0 else []
	if mesh.surface_get_primitive_type(surface) != Mesh.PRIMITIVE_TRIANGLES:
		return []
	return mesh.surface_get_arrays(surface)


# global_transform needs the node in the tree; outside it the chain of local transforms.
static func _world_transform(node: Spatial) -> Transform:
	if node.is_inside_tree():
		return node.global_transform
	var t := node.transform
	var parent = node.get_parent()
	while parent != null:
		if parent is Spatial:
			t = parent.transform * t
		parent = parent.get_parent()
	return t


static func _albedo(node: MeshInstance, surface: int) -> Color:
	var material = node.get_surface_material(surface)
	if material == null:
		material = node.material_override
	if material == null:
		material = node.mesh.surface_get_material(surface)
	if material is SpatialMaterial:
		return material.albedo_color
	return Color(1, 1, 1)

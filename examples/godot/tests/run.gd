# Headless test of the GaitDirector addon against the real runtime (libgait, lavapipe):
#
#   godot3-server --path examples/godot -s tests/run.gd
#
# A tour of the shared living room (a glTF file, open_scene) planned on the addon's own
# thread while frames keep advancing, and tours of the room of Godot primitives pushed
# through add_mesh; the keyframes lie inside the room, the dense path's transforms are
# the C ABI's poses converted, an exclusion changes the next tour, a bad path is an
# error naming the file and everything after it still works. Exit status 0 when every
# check passed.
extends SceneTree

const Director = preload("res://addons/gait/gait_director.gdns")
const MeshPusher = preload("res://addons/gait/mesh_pusher.gd")
const LIVING_ROOM = "../../../shared/scenes/living-room/furnished_living_room.gltf"
const EPS = 1e-5

const DEADLINE_MS = 600000

var checks := 0
var failures := []
var director  # the GaitDirector under test: check() prints its last_error() on a failure
var finished := false


func check(ok: bool, what: String) -> void:
	checks += 1
	if ok:
		print("ok    ", what)
	else:
		failures.append(what)
		printerr("FAIL  ", what)
		if director != null and director.last_error() != "":
			printerr("      last_error: ", director.last_error())


func _initialize() -> void:
	_run()


# A script error ends _run without quitting: fail instead of waiting forever.
func _idle(_delta: float) -> bool:
	if not finished and OS.get_ticks_msec() > DEADLINE_MS:
		printerr("FAIL  the test did not finish within %d s (a script error above?)" % (DEADLINE_MS / 1000))
		quit(1)
	return false


func _run() -> void:
	var started := OS.get_ticks_msec()
	director = Director.new()
	check(director.version().find("(ABI ") > 0, "version: %s" % director.version())

	# A bad path: false, an error naming the file, and the game goes on.
	check(not director.open_scene("res://no-such-room.gltf"), "open_scene of a missing file is false")
	check(director.last_error().find("no-such-room.gltf") >= 0,
			"last_error names the missing file: %s" % director.last_error())
	check(director.suggest_tour({}).empty() and director.last_error().find("no scene") >= 0,
			"a tour without a scene is [] with a message: %s" % director.last_error())
	check(not director.add_mesh(1, 2, 3, 4, 5) and director.last_error().find("vertices") >= 0,
			"add_mesh with wrong types names the argument: %s" % director.last_error())

	var file_path := ProjectSettings.globalize_path("res://").plus_file(LIVING_ROOM)
	check(director.open_scene(file_path), "open_scene(%s)" % LIVING_ROOM)
	var info: Dictionary = director.scene_info()
	check(info.get("kind") == "interior" and info.get("meshes", 0) > 0, "the living room is an interior: %s" % info)
	check(director.suggest_tour({"sed": 1}).empty() and director.last_error().find("\"sed\"") >= 0,
			"an unknown option is named: %s" % director.last_error())

	# Plan on the addon's thread; the main loop keeps running meanwhile.
	check(director.start_tour({"seed": 1}), "start_tour")
	check(not director.start_tour({"seed": 2}) and director.last_error().find("still planning") >= 0,
			"a second start_tour while planning is refused: %s" % director.last_error())
	var frames := 0
	var longest_frame_ms := 0
	var last := OS.get_ticks_msec()
	var progress: Dictionary = director.tour_progress()
	while progress.state == "planning" and OS.get_ticks_msec() - last < 300000:
		yield(self, "idle_frame")
		var now := OS.get_ticks_msec()
		longest_frame_ms = max(longest_frame_ms, now - last)
		last = now
		frames += 1
		progress = director.tour_progress()
	print("      planned in %.2f s while %d frames ran (longest frame %d ms)" % [progress.elapsed_s, frames, longest_frame_ms])
	check(progress.state == "done", "the tour finished planning: %s" % progress)
	check(frames >= 10, "frames advanced while it planned: %d" % frames)
	# Had planning blocked the loop, one frame would have lasted the whole planning.
	check(longest_frame_ms < 500, "no frame stalled on the planning (longest %d ms)" % longest_frame_ms)
	var tour: Array = director.finish_tour()
	check(tour.size() == 16, "16 keyframes of the file scene (%d)" % tour.size())
	_check_inside(tour, info.domain_min, info.domain_max, "the living room's camera domain")
	_check_dense_path(director, tour)
	_check_animation(director)

	# The bad path again, now with a scene loaded: it stays, and so does the tour.
	check(not director.open_scene("res://still-missing.usda") and director.last_error().find("still-missing.usda") >= 0,
			"a second bad path names its file: %s" % director.last_error())
	check(director.keyframes().size() == 16 and director.scene_info().get("kind") == "interior",
			"the scene and tour stay after a failed open_scene")

	# The room of Godot primitives, pushed MeshInstance by MeshInstance.
	var room: Spatial = load("res://room.tscn").instance()
	root.add_child(room)
	var pushed := MeshPusher.push_meshes(director, room)
	check(pushed == _mesh_instances(room), "pushed %d of %d MeshInstances" % [pushed, _mesh_instances(room)])
	check(director.build_scene(), "build_scene")
	info = director.scene_info()
	check(info.get("kind") == "interior" and info.get("meshes") == pushed, "the pushed room is an interior of %d meshes: %s" % [pushed, info])
	var inner := _inner_box(room)
	var quick := {"seed": 3, "popsize": 12, "generations": 3}
	var first: Array = director.suggest_tour(quick)
	check(first.size() == 16, "16 keyframes of the pushed room")
	_check_inside(first, inner.position, inner.end, "the room's walls, floor and ceiling")
	_check_dense_path(director, first)

	# An exclusion changes the next tour; without it the same request gives the first again.
	check(director.add_exclusion(first[15].transform, 0.8), "add_exclusion")
	check(director.exclusion_count() == 1, "one exclusion")
	var avoiding: Array = director.suggest_tour(quick)
	check(avoiding.size() == 16, "16 keyframes avoiding the exclusion")
	var moved := _largest_move(first, avoiding)
	check(moved > 0.01, "the exclusion changed the tour (largest keyframe move %.3f m)" % moved)
	check(director.clear_exclusions() and director.exclusion_count() == 0, "clear_exclusions")
	var again: Array = director.suggest_tour(quick)
	check(again.size() == 16 and _largest_move(first, again) < EPS, "without the exclusion the tour is the first again (%.9f m)" % _largest_move(first, again))
	check(not director.add_exclusion(first[0].transform, 0.0) and director.last_error().find("radius") >= 0,
			"a zero radius is refused: %s" % director.last_error())

	var shots: Array = director.suggest_shots(3)
	check(shots.size() == 3, "3 shots")
	_check_inside(shots, inner.position, inner.end, "the room (shots)")
	for i in range(1, shots.size()):
		check(shots[i - 1].score >= shots[i].score and shots[i].score >= 0.0 and shots[0].score <= 1.0, "shots best first (%.3f, %.3f)" % [shots[i - 1].score, shots[i].score])

	room.queue_free()
	print("%d checks, %d failed, %.1f s" % [checks, failures.size(), (OS.get_ticks_msec() - started) / 1000.0])
	for f in failures:
		printerr("failed: ", f)
	finished = true
	quit(0 if failures.empty() and checks > 0 else 1)


# Every keyframe's (or shot's) camera inside the box lo..hi (meters).
func _check_inside(views: Array, lo: Vector3, hi: Vector3, what: String) -> void:
	var outside := []
	for i in range(views.size()):
		var p: Vector3 = views[i].transform.origin
		if p.x < lo.x - EPS or p.y < lo.y - EPS or p.z < lo.z - EPS or p.x > hi.x + EPS or p.y > hi.y + EPS or p.z > hi.z + EPS:
			outside.append("%d at %s" % [i, p])
	check(not views.empty() and outside.empty(), "%d cameras inside %s %s..%s %s" % [views.size(), what, lo, hi, outside])


# The dense path's transforms against the C ABI's poses converted here independently:
# Basis from yaw about +Y, then pitch about the local +X; the view (−Z) against the
# runtime's forward (−sin yaw cos pitch, sin pitch, −cos yaw cos pitch); each keyframe
# on its dense frame (keyframe k is frame k (n − 1) / 15).
func _check_dense_path(director, keyframes: Array) -> void:
	var path: Array = director.dense_path()
	var poses: Array = director.dense_poses()
	check(path.size() == poses.size() and path.size() > keyframes.size(), "dense path of %d frames, %d poses" % [path.size(), poses.size()])
	var worst := 0.0
	var worst_view := 0.0
	for i in range(min(path.size(), poses.size())):
		var p: PoolRealArray = poses[i]
		var expected := Transform(Basis(Vector3.UP, p[3]) * Basis(Vector3.RIGHT, p[4]), Vector3(p[0], p[1], p[2]))
		worst = max(worst, _transform_distance(path[i], expected))
		var forward := Vector3(-sin(p[3]) * cos(p[4]), sin(p[4]), -cos(p[3]) * cos(p[4]))
		worst_view = max(worst_view, (-path[i].basis.z - forward).length())
	check(worst <= EPS, "dense path equals the C ABI's poses converted (largest difference %.9f)" % worst)
	check(worst_view <= EPS, "the cameras look along the runtime's forward (%.9f)" % worst_view)
	var on_frames := 0.0
	var n := path.size()
	for k in range(keyframes.size()):
		var frame: int = k * (n - 1) / (keyframes.size() - 1)
		on_frames = max(on_frames, _transform_distance(keyframes[k].transform, path[frame]))
	check(on_frames <= EPS, "keyframes lie on their dense frames (%.9f)" % on_frames)


# The Animation: one transform track on the camera, a key per dense frame, the tour's
# length, keys equal to the dense path and in between what gait_tour_sample gives.
func _check_animation(director) -> void:
	var anim = director.make_animation(NodePath("Camera"))
	check(anim is Animation, "make_animation gives an Animation")
	if not (anim is Animation):
		return
	var path: Array = director.dense_path()
	var duration: float = director.duration()
	check(anim.get_track_count() == 1 and anim.track_get_type(0) == Animation.TYPE_TRANSFORM and str(anim.track_get_path(0)) == "Camera",
			"one transform track on Camera")
	check(anim.track_get_key_count(0) == path.size() and abs(anim.length - duration) < EPS,
			"%d keys over %.2f s" % [anim.track_get_key_count(0), anim.length])
	var worst := 0.0
	for i in range(0, path.size(), 10):
		var t := duration * i / (path.size() - 1)
		worst = max(worst, _transform_distance(_interpolated(anim, t), path[i]))
	check(worst <= EPS, "the animation's keys are the dense path (%.9f)" % worst)
	var between := 0.0
	for i in range(path.size() - 1):
		var t := duration * (i + 0.5) / (path.size() - 1)
		between = max(between, _transform_distance(_interpolated(anim, t), director.sample(t)))
	check(between <= 1e-3, "between keys it flies as gait_tour_sample samples (%.9f)" % between)


func _interpolated(anim: Animation, t: float) -> Transform:
	var lrs: Array = anim.transform_track_interpolate(0, t)
	return Transform(Basis(lrs[1]), lrs[0])


func _transform_distance(a: Transform, b: Transform) -> float:
	var d := (a.origin - b.origin).length()
	for axis in range(3):
		d = max(d, (a.basis[axis] - b.basis[axis]).length())
	return d


func _largest_move(a: Array, b: Array) -> float:
	var d := 0.0
	for i in range(min(a.size(), b.size())):
		d = max(d, _transform_distance(a[i].transform, b[i].transform))
	return d


func _mesh_instances(node: Node) -> int:
	var n := 1 if node is MeshInstance else 0
	for child in node.get_children():
		n += _mesh_instances(child)
	return n


# The room's inside, from its slabs' world boxes: above the floor, below the ceiling,
# between the walls.
func _inner_box(room: Spatial) -> AABB:
	var lo := Vector3(-INF, -INF, -INF)
	var hi := Vector3(INF, INF, INF)
	for node in room.get_children():
		var box: AABB = node.global_transform.xform(node.get_aabb())
		match node.name:
			"Floor": lo.y = box.end.y
			"Ceiling": hi.y = box.position.y
			"Wall_West": lo.x = box.end.x
			"Wall_East": hi.x = box.position.x
			"Wall_North": lo.z = box.end.z
			"Wall_South": hi.z = box.position.z
	return AABB(lo, hi - lo)

# Headless test of the demo scene (main.tscn): the first tour of the room of primitives
# is planned while frames run and the camera flies it; the key N asks for another tour,
# which avoids the first (its end was remembered as an exclusion) and is flown too; L
# plans one of the living room, loaded from its file.
#
#   godot3-server --path examples/godot -s tests/demo.gd
extends SceneTree

const DEADLINE_MS = 300000

var checks := 0
var failures := []
var finished := false


func check(ok: bool, what: String) -> void:
	checks += 1
	if ok:
		print("ok    ", what)
	else:
		failures.append(what)
		printerr("FAIL  ", what)


func _initialize() -> void:
	_run()


func _idle(_delta: float) -> bool:
	if not finished and OS.get_ticks_msec() > DEADLINE_MS:
		printerr("FAIL  the demo test did not finish within %d s" % (DEADLINE_MS / 1000))
		quit(1)
	return false


func _run() -> void:
	var main = load("res://main.tscn").instance()
	root.add_child(main)
	var frames: int = yield(_wait_for_tour(main, 1), "completed")
	check(main.tours_flown == 1, "the first tour was planned (%d frames ran meanwhile): %s" % [frames, main.status.text])
	check(frames >= 10, "the game ran while it planned (%d frames)" % frames)
	check(main.player.is_playing() and main.player.current_animation == "tour", "the camera flies the tour")
	for i in range(5):
		yield(self, "idle_frame")
	var t: float = main.player.current_animation_position
	var flown: Transform = main.camera.global_transform
	var planned: Transform = main.director.sample(t)
	check(flown.origin.distance_to(planned.origin) < 1e-3 and (flown.basis.z - planned.basis.z).length() < 1e-3,
			"the camera is where the tour is at %.2f s: %s, %s" % [t, flown.origin, planned.origin])
	var first: Array = main.keyframes

	var key := InputEventKey.new()
	key.scancode = KEY_N
	key.pressed = true
	Input.parse_input_event(key)
	frames = yield(_wait_for_tour(main, 2), "completed")
	check(main.tours_flown == 2, "N planned another tour: %s" % main.status.text)
	check(main.director.exclusion_count() >= 1, "the first tour's end is an exclusion")
	var moved := 0.0
	for i in range(min(first.size(), main.keyframes.size())):
		moved = max(moved, first[i].transform.origin.distance_to(main.keyframes[i].transform.origin))
	check(moved > 0.01, "the second tour differs from the first (largest keyframe move %.2f m)" % moved)


	# L: the living room, loaded from its file through open_scene.
	key.scancode = KEY_L
	Input.parse_input_event(key)
	frames = yield(_wait_for_tour(main, 3), "completed")
	check(main.tours_flown == 3 and main.source == "file", "L planned a tour of the living room: %s" % main.status.text)
	yield(self, "idle_frame")  # the old markers are freed at the end of the frame
	check(main.markers.get_child_count() == main.keyframes.size(), "a marker per keyframe (%d)" % main.markers.get_child_count())

	main.queue_free()
	print("%d checks, %d failed" % [checks, failures.size()])
	finished = true
	quit(0 if failures.empty() else 1)


# Frames until the demo has flown `count` tours.
func _wait_for_tour(main, count: int) -> int:
	yield(self, "idle_frame")  # a coroutine even when the tour is already there
	var frames := 1
	while main.tours_flown < count and OS.get_ticks_msec() < DEADLINE_MS:
		yield(self, "idle_frame")
		frames += 1
	return frames

# The GAIT demo: a room of Godot primitives whose MeshInstances are pushed into the
# runtime, a camera that flies the planned tour (an Animation on an AnimationPlayer), and
# keys: N plans another tour that avoids the last one (each tour's end is remembered as an
# exclusion, and the seed changes), L switches between the room and the shared living
# room (a glTF file the runtime loads through open_scene), Space replays the tour.
# Planning runs on the addon's thread; the game keeps its frame rate meanwhile.
extends Spatial

const Director = preload("res://addons/gait/gait_director.gdns")
const MeshPusher = preload("res://addons/gait/mesh_pusher.gd")

# The living room, relative to this project's folder.
export var living_room_path := "../../../shared/scenes/living-room/furnished_living_room.gltf"
# Options of every tour (as GaitDirector.start_tour takes them); "remember" makes the
# runtime exclude each tour's end from the next, so the next tour differs.
export var tour_options := {"remember": true}

var director
var tour_seed := 0
var tours_flown := 0
var source := "room"  # "room": the pushed primitives; "file": the living room
var keyframes := []

onready var camera: Camera = $Camera
onready var player: AnimationPlayer = $TourPlayer
onready var room: Spatial = $Room
onready var markers: Spatial = $Markers
onready var status: Label = $Hud/Status


func _ready() -> void:
	director = Director.new()
	if _use_room():
		_plan()


# Pushes the room's MeshInstances and builds the runtime's scene from them.
func _use_room() -> bool:
	if MeshPusher.push_meshes(director, room) < 0 or not director.build_scene():
		_say("could not build the room: %s" % director.last_error())
		return false
	source = "room"
	room.visible = true
	return true


# Loads the living room from its file. Godot 3 imports glTF only in the editor, so the
# room is not drawn here: markers show where the keyframes are.
func _use_file() -> bool:
	if not director.open_scene(ProjectSettings.globalize_path("res://").plus_file(living_room_path)):
		_say(director.last_error())
		return false
	source = "file"
	room.visible = false
	return true


func _plan() -> void:
	var options: Dictionary = tour_options.duplicate()
	options["seed"] = tour_seed
	if not director.start_tour(options):
		_say(director.last_error())


func _process(_delta: float) -> void:
	var progress: Dictionary = director.tour_progress()
	if progress.state == "planning":
		_say("planning tour %d of the %s: %.1f s" % [tours_flown + 1, _source_name(), progress.elapsed_s])
	elif progress.state == "done" or progress.state == "failed":
		var planned: Array = director.finish_tour()
		if planned.empty():
			_say(director.last_error())
		else:
			_fly(planned)


func _fly(planned: Array) -> void:
	keyframes = planned
	var animation: Animation = director.make_animation(player.get_node(player.root_node).get_path_to(camera))
	if player.has_animation("tour"):
		player.remove_animation("tour")
	player.add_animation("tour", animation)
	player.play("tour")
	tours_flown += 1
	_place_markers()
	var mean := 0.0
	for k in keyframes:
		mean += k.score / keyframes.size()
	_say("tour %d of the %s (seed %d): %d keyframes, mean score %.2f\nN: another tour avoiding this one   L: %s   Space: replay" %
			[tours_flown, _source_name(), tour_seed, keyframes.size(), mean, "the room" if source == "file" else "the living room"])


func _place_markers() -> void:
	for child in markers.get_children():
		child.queue_free()
	if source != "file":
		return
	var dot := SphereMesh.new()
	dot.radius = 0.04
	dot.height = 0.08
	for k in keyframes:
		var marker := MeshInstance.new()
		marker.mesh = dot
		marker.transform = Transform(Basis(), k.transform.origin)
		markers.add_child(marker)


func _unhandled_input(event: InputEvent) -> void:
	if not (event is InputEventKey) or not event.pressed or event.echo:
		return
	if director.tour_progress().state == "planning":
		return
	match event.scancode:
		KEY_N:
			tour_seed += 1
			_plan()
		KEY_L:
			tour_seed = 0
			if (_use_room() if source == "file" else _use_file()):
				_plan()
		KEY_SPACE:
			if player.has_animation("tour"):
				player.play("tour")
				player.seek(0.0, true)


func _source_name() -> String:
	return "living room" if source == "file" else "room of primitives"


func _say(text: String) -> void:
	status.text = text

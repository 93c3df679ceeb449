"""gait.Scene.from_meshes (several meshes, colours, textures, roles) and suggest_tour's
progress callback and time budget, which the Blender add-on relies on."""

import numpy as np
import pytest

import gait

FACES = np.array([[0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5], [0, 4, 5], [0, 5, 1],
                  [2, 3, 7], [2, 7, 6], [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3]])


def box(center, half):
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    return corners * half + np.asarray(center, float)


def room_with_cube(**cube):
    room = dict(positions=box((0, 1.5, 0), 3.0), indices=FACES[:, ::-1], name="room", double_sided=True)
    cube = dict(positions=box((0.5, 0.5, -1.0), 0.5), indices=FACES, name="cube", base_color=(0.9, 0.1, 0.1, 1.0), **cube)
    return [room, cube]


def test_meshes_keep_their_instances_colours_textures_and_roles():
    texture = np.zeros((4, 8, 4), np.uint8)
    texture[..., 1] = 255
    texture[..., 3] = 255
    meshes = room_with_cube(uvs=np.full((8, 2), 0.5), texture=texture)
    scene = gait.Scene.from_meshes(meshes, roles={"cube": "subject"}, name="boxes")
    assert scene.mesh_count == 2 and scene.triangle_count == 24
    roles = {i: (role, source) for i, role, source in scene.roles}
    assert roles[2] == ("subject", "host")
    # The texture (pure green) multiplies the red factor: the cube renders dark, not red.
    pose = (0.5, 0.5, 1.5, 0.0, 0.0)
    view = scene.render([pose], 32, ids=True)
    cube = view["ids"][0] == 2
    assert cube.mean() > 0.05
    plain = gait.Scene.from_meshes(room_with_cube()).render([pose], 32)["rgb"][0][cube]
    textured = view["rgb"][0][cube]
    assert plain[:, 0].mean() > 100 and textured[:, 0].mean() < plain[:, 0].mean() / 4


def test_z_up_and_units_convert_like_from_arrays():
    meshes = room_with_cube()
    z_up = [dict(m, positions=m["positions"][:, [0, 2, 1]] * [100, -100, 100]) for m in meshes]
    a = gait.Scene.from_meshes(meshes)
    b = gait.Scene.from_meshes(z_up, up_axis="Z", meters_per_unit=0.01)
    assert a.fingerprint == b.fingerprint


@pytest.mark.parametrize("bad, message", [
    ([], "meshes: empty"),
    ([{"positions": box((0, 0, 0), 1)}], 'meshes[0]["indices"]: missing'),
    ([{"positions": box((0, 0, 0), 1), "indices": FACES + 8}], 'meshes[0]["indices"]: 8 is outside 0..8'),
    ([{"positions": box((0, 0, 0), 1), "indices": FACES, "texture": np.zeros((2, 2, 4), np.uint8)}], 'meshes[0]["texture"]: given without "uvs"'),
    ([{"positions": box((0, 0, 0), 1), "indices": FACES, "instance_id": 0}], 'meshes[0]["instance_id"]'),
])
def test_bad_meshes_name_the_entry(bad, message):
    with pytest.raises(gait.GaitError, match=message.replace("[", r"\[").replace("]", r"\]")):
        gait.Scene.from_meshes(bad)


def test_progress_reports_generations_and_false_cancels():
    scene = gait.Scene.from_meshes(room_with_cube())
    seen = []
    tour = gait.suggest_tour(scene, no_policy=True, popsize=6, generations=2, progress=lambda *p: seen.append(p))
    assert len(tour["keyframes"]) == 16
    assert seen and all(unit == "generations" for unit, _, _ in seen)
    assert [d for _, d, _ in seen] == list(range(1, len(seen) + 1)) and seen[-1][2] == 30
    seen.clear()
    with pytest.raises(gait.GaitError, match="planning was cancelled"):
        gait.suggest_tour(scene, no_policy=True, popsize=6, generations=2, progress=lambda *p: seen.append(p) or len(seen) < 3)
    assert len(seen) == 3

    def boom(*_):
        raise RuntimeError("from the callback")
    with pytest.raises(RuntimeError, match="from the callback"):
        gait.suggest_tour(scene, no_policy=True, popsize=6, generations=2, progress=boom)
    with pytest.raises(gait.GaitError, match="time_budget_s"):
        gait.suggest_tour(scene, no_policy=True, time_budget_s=-1.0)

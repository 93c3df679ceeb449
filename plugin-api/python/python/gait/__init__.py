"""GAIT automatic cinematography from Python.

Scenes (glTF, USD, built-in interiors, or numpy arrays), rendering to numpy arrays,
trained policies, aesthetic camera tours, the k best shots, shots of a moving subject
(the built-in figure or scene meshes on a path), exclusion control, trained camera-style
networks (`StyleModel`), shots in a learned style (`Scene.imitate`) and the reference
shots a style is learned from (`write_references`, `write_user_references`), and the GAIT
environment as Gymnasium `TourEnv` / `VecTourEnv`.

Conventions: right-handed world, +Y up, meters; a pose is (x, y, z, yaw, pitch) in
meters and radians; yaw 0 looks along -Z, yaw > 0 turns left, pitch > 0 looks up.

    import gait
    scene = gait.Scene.load("builtin:apartment")
    tour = gait.suggest_tour(scene, seed=1)            # CMA-ES without a policy
    shots = gait.suggest_shots(scene, k=5)
    views = scene.render([shot["pose_tuple"] for shot in shots], size=240)

    walk = gait.Scene.load("builtin:apartment", figure="walk")
    orbit = walk.suggest_follow("orbit", out="orbit-export")   # or gait.suggest_follow(walk, ...)
"""

from ._gait import (
    OBSERVATION_LAYOUT,
    POLICY_FORMAT_VERSION,
    SHADING_VERSION,
    REWARD_VERSION,
    VERTICAL_FOV,
    GaitError,
    Policy,
    Scene,
    StyleModel,
    VecEnvCore,
    __version__,
    adapter_name,
    camera_matrices,
    focal_length,
    write_references,
    write_user_references,
)
from ._gait import suggest_shots as _suggest_shots
from ._gait import suggest_tour as _suggest_tour

__all__ = [
    "OBSERVATION_LAYOUT",
    "POLICY_FORMAT_VERSION",
    "SHADING_VERSION",
    "REWARD_VERSION",
    "VERTICAL_FOV",
    "GaitError",
    "Policy",
    "Scene",
    "StyleModel",
    "TourEnv",
    "VecTourEnv",
    "VecEnvCore",
    "__version__",
    "adapter_name",
    "camera_matrices",
    "focal_length",
    "imitate",
    "pose_tuple",
    "suggest_follow",
    "suggest_shots",
    "suggest_tour",
    "write_references",
    "write_user_references",
]


def pose_tuple(pose):
    """A pose dict {"position": [x, y, z], "yaw": ..., "pitch": ...} (as in tours and
    shots) as the tuple (x, y, z, yaw, pitch)."""
    x, y, z = pose["position"]
    return (float(x), float(y), float(z), float(pose["yaw"]), float(pose["pitch"]))


def suggest_tour(scene, **options):
    """A tour against the scene's exclusions; see `gait._gait.suggest_tour`. Each
    keyframe and frame also carries "pose_tuple"."""
    tour = _suggest_tour(scene, **options)
    for k in tour["keyframes"]:
        k["pose_tuple"] = pose_tuple(k["pose"])
    return tour


def suggest_shots(scene, k=None, **options):
    """The k best distinct views, best first; see `gait._gait.suggest_shots`. Each shot
    also carries "pose_tuple"."""
    shots = _suggest_shots(scene, k, **options)
    for s in shots:
        s["pose_tuple"] = pose_tuple(s["pose"])
    return shots


def suggest_follow(scene, mode="follow", subject=None, **options):
    """A shot of a moving subject of `scene`; the same as `scene.suggest_follow(mode,
    subject, **options)` (see `gait._gait.Scene.suggest_follow`), spelled as
    `suggest_tour` and `suggest_shots` are. Each frame carries "pose_tuple"."""
    return scene.suggest_follow(mode, subject, **options)


def imitate(scene, style, **options):
    """A shot of a moving subject of `scene` in a learned camera style; the same as
    `scene.imitate(style, **options)` (see `gait._gait.Scene.imitate`), spelled as
    `suggest_follow` is. Each frame carries "pose_tuple"."""
    return scene.imitate(style, **options)


from .envs import TourEnv, VecTourEnv  # noqa: E402  (needs the names above)

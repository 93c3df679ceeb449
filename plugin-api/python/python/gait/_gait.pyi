"""Type stubs of the native module `gait._gait` (Rust, pyo3). Import from `gait`.

Conventions: right-handed world, +Y up, meters; a pose is (x, y, z, yaw, pitch) in
meters and radians, yaw 0 looks along -Z, yaw > 0 turns left, pitch > 0 looks up.
Normalized poses (exclusions, observations) map the camera domain to [-1, 1]^3 and use
yaw/pi, pitch/(pi/2).
"""

import os
from typing import Any, Callable, Mapping, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str
#: Vertical field of view of every camera, radians (60 degrees).
VERTICAL_FOV: float
#: Version of the renderer's shading; a policy manifest records the one it was trained with.
SHADING_VERSION: int
REWARD_VERSION: int
OBSERVATION_LAYOUT: dict[str, Any]
"""Sizes of the observation and action: image_channels, observation_size, pose_dim,
t_dim, exclusion_slots, exclusion_features, action_history, action_dim, action_scale
(default step sizes), steps (T)."""
#: The policy.json format this runtime reads (docs/architecture.md § Policies).
POLICY_FORMAT_VERSION: int

Pose = Tuple[float, float, float, float, float]
#: An axis-aligned box as its ((x0, y0, z0), (x1, y1, z1)) corners, meters.
Corners = Tuple[Tuple[float, float, float], Tuple[float, float, float]]
#: A file or folder: a str or an os.PathLike (pathlib.Path).
StrPath = Union[str, "os.PathLike[str]"]
#: Where a rig stands: (x, y, z, yaw), meters (+Y up) and radians about +Y.
RigBase = Tuple[float, float, float, float]
#: The built-in figure: a gait name ("walk", "jog", "turn", "stretch") or a dict with any
#: of "gait", "path" ([[x, y, z], ...] floor points, meters), "seed", "speed_mps",
#: "height_m", "name".
Figure = Union[str, Mapping[str, Any]]
#: Meshes moved along a path: a dict {"select", "points", "name", "times_s",
#: "speed_mps"}, a sequence of them, or the path of a JSON file holding one or a list.
SubjectPaths = Union[Mapping[str, Any], Sequence[Mapping[str, Any]], StrPath]

class GaitError(RuntimeError):
    """Any failure of the runtime; the message names the file or argument and the cause."""

class Scene:
    """A scene ready to render and plan on: uploaded to the renderer once, with its
    collision world and an exclusion session (what `suggest_tour(remember=True)` and
    `add_exclusion` fill)."""

    @staticmethod
    def load(
        spec: str,
        *,
        aesthetic_size: Optional[int] = None,
        camera_domain: Optional[Corners] = None,
        roles: Optional[dict[str, str]] = None,
        scene_kind: Optional[str] = None,
        max_file_bytes: Optional[int] = None,
        max_triangles: Optional[int] = None,
        max_instances: Optional[int] = None,
        max_texture_bytes: Optional[int] = None,
        max_texture_side: Optional[int] = None,
        max_nesting_depth: Optional[int] = None,
        asset_root: Optional[Union[str, "os.PathLike[str]"]] = None,
        allow_outside_assets: bool = False,
        figure: Optional[Figure] = None,
        subject_paths: Optional[SubjectPaths] = None,
    ) -> "Scene":
        """A .gltf/.glb/.usd/.usda/.usdc/.usdz path or `builtin:NAME[?seed=N]`.
        `aesthetic_size`: side in pixels of the judge's views, 16..4096 (None: 240).
        `camera_domain` ((x0, y0, z0), (x1, y1, z1)), meters, world space (+Y up), is the
        box the camera may occupy, for any kind; default: the kind's domain (an interior's
        bounds shrunk by 0.25 m, a shell around an object, a box above an open ground).
        `roles` {selector: "structure" | "subject"} overrides the inferred roles of the
        meshes whose name, label or `id:N` is the selector. `scene_kind` ("interior",
        "object" or "open") replaces the kind detected from the geometry, which sets the
        camera domain (a box inside a room; a shell around an object; a box above a
        ground), the judge and the built-in policy.

        Load limits (docs/architecture.md § Hardening), each None for the host default,
        the same as the CLI's `--max-*` flags: `max_file_bytes` (the scene file or any
        file it references, one usdz entry; default 2 GiB), `max_triangles` (after
        instancing; 50 million), `max_instances` (meshes, instances included; 1
        million), `max_texture_bytes` (decoded RGBA8 at the kept size; 4 GiB),
        `max_texture_side` (the longest side a texture is kept at, larger ones filtered
        down; 1024), `max_nesting_depth`
        (hierarchies, instancers, references; 256). A file's assets (buffers, images,
        layers, references, textures) must lie under the asset root unless
        `allow_outside_assets=True`: `asset_root` (`--asset-root`; an asset library's
        root folder, which must hold the file), else the working directory when the
        file lies under it (not / or the home directory), else the file's own folder. A load past a limit or naming an asset outside
        raises GaitError naming the file, the limit or asset and the cause; nothing
        reaches the renderer. Built-in scenes ignore these options.

        Moving subjects (docs/architecture.md § Moving subjects), added before the scene is
        prepared, as the CLI's `gait follow` flags add them: `figure` the built-in figure,
        a person 1.75 m tall: a gait name ("walk", "jog", "turn", "stretch"; `--figure`)
        on a walk across the scene's floor seeded by 0, or a dict with any of "gait"
        (default "walk"), "path" (floor points [[x, y, z], ...] in meters, y the floor's
        height; `--figure-path`; default: the seeded walk), "seed" (`--path-seed`, default
        0), "speed_mps" (`--speed`; default walk 1.3, jog 2.6), "height_m" (default 1.75)
        and "name" (default "figure"). `subject_paths` moves meshes of the scene along a
        path (`--subject-path`): a dict {"select": a mesh name, label or "id:N", "points":
        [[x, y, z], ...] meters, "name" (default the selector), "times_s" (one per point,
        increasing) or "speed_mps" (default 1)}, a sequence of them, or the path of a JSON
        file holding one or a list. Path subjects come first, then the figure. An unknown
        key, a bad value or a selector that picks no mesh raises GaitError naming the
        argument."""
    @staticmethod
    def from_arrays(
        positions: npt.ArrayLike,
        indices: npt.ArrayLike,
        *,
        base_color: Sequence[float] = (0.8, 0.8, 0.8, 1.0),
        label: str = "",
        up_axis: str = "Y",
        meters_per_unit: float = 1.0,
        aesthetic_size: Optional[int] = None,
        camera_domain: Optional[Corners] = None,
        scene_kind: Optional[str] = None,
        figure: Optional[Figure] = None,
    ) -> "Scene":
        """One mesh from numpy arrays: positions (N, 3) float, indices (M, 3) or (3M,)
        integers; converted from `up_axis` ("Y" or "Z") and `meters_per_unit`.
        `scene_kind` and `figure` as in `Scene.load`."""
    @staticmethod
    def from_meshes(
        meshes: Sequence[Mapping[str, Any]],
        *,
        name: str = "python",
        up_axis: str = "Y",
        meters_per_unit: float = 1.0,
        roles: Optional[dict[str, str]] = None,
        aesthetic_size: Optional[int] = None,
        camera_domain: Optional[Corners] = None,
        scene_kind: Optional[str] = None,
    ) -> "Scene":
        """Several meshes from numpy arrays, each its own instance (ids 1, 2, ... in list
        order) unless "instance_id" says otherwise: each a dict with "positions" (N, 3)
        and "indices" (M, 3) or (3M,) in the source frame (`up_axis`, `meters_per_unit`),
        and optionally "name" (a role selector; default "mesh_<i>"), "instance_id" (> 0;
        give all or none), "label", "base_color" (linear RGBA), "double_sided", "uvs"
        (N, 2; v = 0 at the texture's top row) and "texture" ((H, W, 4) uint8 sRGB RGBA,
        top row first; needs "uvs"). `roles` and the rest as in `Scene.load`. A missing
        or malformed entry raises GaitError naming meshes[i] and the key."""
    @property
    def name(self) -> str: ...
    @property
    def fingerprint(self) -> str:
        """64 hex digits of the geometry, materials and textures; the same for a scene
        authored in any up axis and unit (positions on a 0.1 mm grid)."""
    @property
    def kind(self) -> str:
        """"interior", "object" or "open": `scene_kind` if given, else detected from the
        geometry (docs/architecture.md § Scene kinds)."""
    @property
    def mesh_count(self) -> int: ...
    @property
    def triangle_count(self) -> int: ...
    @property
    def bounds(self) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
        """(min, max) corners in meters."""
    @property
    def camera_domain(self) -> Tuple[Tuple[float, float, float], Tuple[float, float, float]]:
        """The box cameras may stand in (an object's: the box around its orbit shell),
        meters."""
    @property
    def roles(self) -> list[tuple[int, str, str]]:
        """(instance id, "structure" | "subject", source) per instance; source is "host",
        "name", "geometry" or "default"."""
    @property
    def warnings(self) -> list[str]: ...
    def render(self, poses: npt.ArrayLike, size: int = 84, *, depth: bool = False, ids: bool = False, lod_error_px: float = 0.0) -> dict[str, np.ndarray]:
        """Renders poses (B, 5) in one batch: {"rgb": (B, size, size, 3) uint8, and
        optionally "depth": (B, size, size) float32 meters (inf for the void), "ids":
        (B, size, size) uint32 instance ids (0 for the void)}. `lod_error_px` bounds the
        screen-space error of simplified levels of detail in pixels (0: full detail;
        observations use 0.5)."""
    def geometry(self) -> dict[str, np.ndarray]:
        """Every mesh merged, meters, +Y up: "positions" (V, 3) float32, "normals" (V, 3)
        float32, "indices" (T, 3) uint32, "base_color" (V, 4) float32 linear RGBA (the
        material's factor, textures not applied), "instance_id" (V,) uint32."""
    def score(self, poses: npt.ArrayLike, size: Optional[int] = None) -> np.ndarray:
        """Aesthetic scores in [0, 1] of poses (B, 5) at `size` pixels (default the
        scene's aesthetic size)."""
    def check_pose(self, pose: Pose) -> Optional[str]:
        """None for a valid camera position, else why not ("OutsideDomain", ...)."""
    def sample_pose(self, seed: int) -> Pose:
        """A valid random start pose, deterministic in `seed`."""
    def normalize(self, pose: Pose) -> Pose:
        """`pose` in normalized units, as observations and exclusions use them: the camera
        domain to [-1, 1]^3, yaw/pi wrapped to [-1, 1), pitch/(pi/2)."""
    def add_exclusion(self, pose: Pose, radius: float) -> int:
        """Adds an exclusion (a world pose and a radius in normalized units, > 0); at
        most 4. Returns its id."""
    def remove_exclusion(self, id: int) -> None: ...
    def clear_exclusions(self) -> None: ...
    def exclusions(self) -> list[dict[str, Any]]:
        """[{"id", "pose" (world), "normalized", "radius"}]."""
    @property
    def subjects(self) -> list[dict[str, Any]]:
        """The moving subjects: [{"name", "instance_id", "duration_s" (of its motion),
        "keypoint_names"}] (the figure, the path subjects, the nodes a file animates)."""
    def suggest_follow(
        self,
        mode: str = "follow",
        subject: Optional[str] = None,
        *,
        distance: Optional[float] = None,
        height: Optional[float] = None,
        side: str = "left",
        start: float = 0.0,
        duration: Optional[float] = None,
        fps: Optional[float] = None,
        fov: Optional[float] = None,
        aspect: Optional[float] = None,
        orbit_rate: Optional[float] = None,
        thirds: bool = False,
        out: Optional[StrPath] = None,
        frame_width: Optional[int] = None,
        force: bool = False,
    ) -> dict[str, Any]:
        """A shot of a moving subject, as `gait follow` plans it (docs/architecture.md
        § Moving subjects): `mode` "follow", "side", "lead", "orbit", "dronie", "rise",
        "reveal" or "lock-off"; `subject` its name (None: the scene's only subject);
        `distance` from the subject and `height` above its floor in meters (None: the
        mode's, 3 and 1.6; dronie's end 4.5, rise 2.5, lock-off 4; side 1.4, rise's start
        0.5); `side` "left" or "right" (side, orbit, rise and dronie shots); `start` the
        subject clock time of the first frame and `duration` the length, seconds (None:
        the subject's motion, 2 to 10 s); `fps` (None: 24); `fov` the vertical field of
        view in RADIANS (None: 60 degrees; the CLI's --fov is in degrees); `aspect` width
        / height (None: 16/9); `orbit_rate` radians per second (None: 25 degrees/s);
        `thirds` puts the subject on the third line behind its motion instead of the
        center. Releases the GIL while it plans; the same scene and arguments give the
        same shot.

        Returns the `follow.json` document (`gait follow --json`): "format"
        ("gait-follow"), "version", "scene", "fingerprint", "units", "subject",
        "keypoint_names", "mode", "request" (every field with its default filled in),
        "metrics" ("framing_error_mean", "framing_error_p95", "cut_frames",
        "occluded_frames", "longest_occlusion_s", "jerk_mean", "jerk_p95",
        "min_clearance_m", "min_subject_distance_m", "max_speed_mps",
        "framing_score_mean", "planning_s"), "revealed_at" (a reveal's first frame with
        the subject seen, else None), "repairs", and "frames": per frame "time_s", "pose"
        {"position", "yaw", "pitch"}, "pose_tuple", "framing" ("center" (None behind the
        camera), "target", "error", "cut", "visible", "occluded", "score"; screen points
        in fractions of the frame, x right, y down), "subject_center" and "keypoints".

        `out` writes the exports there as `gait follow --out` does (follow.json,
        follow.usda, follow.glb, contact_sheet.png, frames/ and follow.mp4 with ffmpeg on
        PATH; `frame_width` the frames' width in pixels, default 384, 0: no frames and no
        MP4; `force` writes into a non-empty folder that holds no earlier export) and
        "export" says what was written: {"dir", "written" (paths), "frames" (the folder or
        None), "mp4" (None without), "no_ffmpeg"}; "export" is None without `out`. A bad
        argument, an unknown subject or mode raises GaitError naming it."""
    def imitate(
        self,
        style: str,
        *,
        model: Union[StrPath, "StyleModel", None] = None,
        subject: Optional[str] = None,
        start: float = 0.0,
        duration: Optional[float] = None,
        fps: Optional[float] = None,
        fov: Optional[float] = None,
        aspect: Optional[float] = None,
        motion: str = "flow",
        framing_assist: Optional[float] = None,
        path_assist: Optional[float] = None,
        out: Optional[StrPath] = None,
        frame_width: Optional[int] = None,
        force: bool = False,
    ) -> dict[str, Any]:
        """A shot of a moving subject in a learned camera style, as `gait imitate` makes
        it (docs/architecture.md § Style imitation): `style` "follow", "side", "lead",
        "orbit", "zoom-out" or "rise", which the model must know; `model` a model folder
        (style_model.onnx + style_model.json, from `gait-train style export`), a loaded
        `StyleModel` (shared, not reloaded) or None: the built-in model (an error naming
        `model` in a build without one); `subject` its name (None: the scene's only
        subject); `start` the subject clock time of the first frame and `duration` the
        length, seconds (None: the subject's motion, 2 to 10 s; at least the network's
        past, 1 s); `fps` (None: 24; the network steps at 8 Hz, the frames are
        interpolated); `fov` the vertical field of view in RADIANS (None: 60 degrees;
        the CLI's --fov is in degrees); `aspect` width / height (None: 16/9); `motion`
        where each step's motion comes from, "flow" (recovered from the predicted flow)
        or "regressed" (the network's own step); `framing_assist` the share of the aim's
        framing error corrected per step, 0..1 (None: 0.3; 0: the network's aim alone);
        `path_assist` the share of the camera's offset from the style's parametric plan
        corrected per step, 0..1 (None: 0.1, and 0.5 while the subject is hidden; 0: the
        network alone). The request is checked before the model is loaded. Releases the GIL while it
        loads the model and makes the shot; the same scene, model and arguments give the
        same shot.

        Returns the `follow.json` document, as `suggest_follow` does (each frame with
        "pose_tuple"; "mode" and "request" are the style's parametric shot, which opens
        it), plus "style" and "imitation" as `gait imitate --json` prints them:
        {"model" (the network file), "motion", "framing_assist", "path_assist",
        "hidden_path_assist", "warm_steps" (steps of
        the parametric start), "corrected_steps" (steps the collision checks shortened or
        dropped), "steps" (the camera at every network step, {"position", "yaw",
        "pitch"})}. `out`, `frame_width`, `force` and "export" as in `suggest_follow`
        (the exports of `gait imitate --out`).

        A bad argument, an unknown subject or a style the model does not know raises
        ValueError naming it (`model` of another type TypeError); a model folder that is
        missing FileNotFoundError, one that holds no valid model (and None without a
        built-in model) ValueError naming `model`; a shot that cannot be made or an
        export that cannot be written GaitError."""

class Policy:
    """A trained policy: policy.onnx + policy.json (docs/architecture.md § Policies)."""

    @staticmethod
    def load(path: str, *, any_scene: bool = False) -> "Policy":
        """A folder with policy.onnx + policy.json, or the .onnx file. `any_scene`
        skips only the scene-fingerprint check."""
    @property
    def manifest(self) -> dict[str, Any]: ...
    def act(self, image: npt.ArrayLike, pose: npt.ArrayLike, t: npt.ArrayLike, exclusions: npt.ArrayLike, recent_actions: npt.ArrayLike) -> np.ndarray:
        """Actions (B, 5) for a batch of observations: image (B, 3, H, W) uint8, pose
        (B, 5), t (B, 1), exclusions (B, 4, 7), recent_actions (B, 3, 5)."""

class StyleModel:
    """A trained camera-style network: style_model.onnx + style_model.json, run with
    tract (docs/architecture.md § Style imitation)."""

    @staticmethod
    def load(path: StrPath) -> "StyleModel":
        """The model folder. A missing or unreadable file raises OSError
        (FileNotFoundError when missing); a bad manifest or network GaitError; the
        message names the file."""
    @property
    def styles(self) -> list[str]:
        """The style columns by name ("follow", "side", "lead", "orbit", "zoom-out",
        "rise"), in column order."""
    @property
    def past_steps(self) -> int:
        """M: past steps read (8)."""
    @property
    def future_steps(self) -> int:
        """N: future steps predicted (8)."""
    @property
    def manifest(self) -> dict[str, Any]: ...
    def predict(self, past: npt.ArrayLike, style: npt.ArrayLike) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
        """One forward pass: past float32 (B, M, 18, 20, 40) features, style (B,) integer
        style columns. Returns flow (B, N, 2, 20, 40) in feature pixels, keypoints
        (B, N, 13, 20, 40) and step (B, N, 5) ([dx, dy, dz] meters, [dyaw, dpitch]
        radians). A wrong shape or dtype, a value that is not finite or a column out of
        range raises ValueError."""

def suggest_tour(
    scene: Scene,
    *,
    policy: Optional[Policy] = None,
    no_policy: bool = False,
    start: Optional[Pose] = None,
    seed: int = 0,
    start_candidates: Optional[int] = None,
    greedy: Optional[bool] = None,
    popsize: Optional[int] = None,
    sigma: Optional[float] = None,
    generations: Optional[int] = None,
    plan_size: Optional[int] = None,
    smooth: bool = False,
    remember: bool = False,
    camera_move: Optional[str] = None,
    rig: Optional[StrPath] = None,
    attach: Union[StrPath, Sequence[StrPath]] = (),
    rig_base: Optional[RigBase] = None,
    camera_link: Optional[str] = None,
    packages: Optional[Mapping[str, StrPath]] = None,
    time_budget_s: Optional[float] = None,
    progress: Optional[Callable[[str, int, int], Optional[bool]]] = None,
) -> dict[str, Any]:
    """A tour against the scene's exclusions: a policy rollout (`policy`, else the
    built-in policy trained on this scene, if there is one: builtin:room), or CMA-ES
    (always with no_policy=True): greedy, one step at a time, by default; greedy=False:
    GAIT's whole-sequence baseline. Options left at None take the host layer's defaults,
    the same as the CLI's and the C ABI's (TourSpec::for_kind): start_candidates 32,
    greedy; on an interior popsize 24, sigma 0.3, generations 6, plan_size 84 px (about
    3 s), elsewhere GAIT's popsize 100, sigma 1.0, generations 20, plan_size 120 px.
    Every keyframe stays above the score
    floor and outside the exclusions while an alternative exists. Returns the "tour"
    object of tour.json (docs/tours.md): "keyframes" (16, each with "pose" {"position", "yaw",
    "pitch"}, "aesthetic", "reward", "parts", ...), "frames" (151 dense poses), "fps",
    "duration_s", "total_return", "source" ("Policy", "CmaEsGreedy", "CmaEsSequence"), ...
    `remember` adds its end pose to the scene's exclusions. `camera_move` ("orbit":
    half a turn, rising; "turntable": a full turn that loops) gives an object scene's
    move instead of a planned tour (source "ObjectMove"). Releases the GIL while it
    plans. `time_budget_s` caps the search's wall-clock seconds (None: no cap).
    `progress(unit, done, total)` is called after each CMA-ES generation or policy step
    (unit "generations" or "steps"), from the planning thread with the GIL held for the
    call; returning False cancels with GaitError "planning was cancelled", and an
    exception it raises cancels and propagates.

    A camera rig, as the CLI's `--rig`, `--attach`, `--rig-base`, `--camera-link` and
    `--package` (docs/architecture.md § Rigs): `rig` the URDF file of the rig that
    carries the camera (a crane, an arm, a pan-tilt head); `attach` URDF files (one
    path or a sequence) mounted on it in order, each on the deepest link so far (a
    camera on an arm's flange); `rig_base` (x, y, z, yaw) where its root link stands,
    meters (+Y up) and RADIANS (yaw 0 puts the rig's +X along the scene's +X, yaw > 0
    turns it left; None: the origin, (0, 0, 0, 0)); `camera_link` the link that carries the camera (None: a
    `*color_optical_frame`, else any `*_optical_frame`, else the deepest link);
    `packages` {NAME: folder} where `package://NAME/...` mesh URIs resolve. Relative
    paths are relative to the working directory. Every keyframe is then a pose the rig
    reaches with its links clear of the scene, the in-betweens move in joint space
    within its velocity limits, and the tour slows down when they need it. A companion
    without `rig`, a file that cannot be read or a bad rig raises GaitError naming the
    argument and the file.

    "rig" is None for a tour without a rig, else its joint track: "rig" (the rig's
    name), "base" [x, y, z, yaw] (meters, radians), "joints" (the movable joints from
    the root to the camera link, root first), "units" per joint ("rad" or "m"),
    "velocity_limits" per joint (rad/s or m/s; inf where the URDF gives none),
    "frames" (one list of joint values per dense frame, in "units"),
    "peak_velocity" per joint at the final timing, "requested_duration_s" and
    "duration_s" (seconds; the tour's "duration_s" and "fps" are the rig's),
    "retimed" (slowed down for the velocity limits), "limiting_joint" (the joint that
    set the duration when retimed, else None), "straight_segments" (keyframe segments
    moved by the straight joint move), "blocked_frames" (frames where the camera or a
    link is not in free space; normally empty) and "max_roll_rad". Each keyframe's
    "joints" is its joint values (None without a rig)."""

def suggest_shots(
    scene: Scene,
    k: Optional[int] = None,
    *,
    seed: int = 0,
    samples: Optional[int] = None,
    generations: Optional[int] = None,
    min_separation: Optional[float] = None,
    remember: bool = False,
    presets: Optional[Sequence[str]] = None,
    rig: Optional[StrPath] = None,
    attach: Union[StrPath, Sequence[StrPath]] = (),
    rig_base: Optional[RigBase] = None,
    camera_link: Optional[str] = None,
    packages: Optional[Mapping[str, StrPath]] = None,
) -> list[dict[str, Any]]:
    """The k best distinct views (1..64; default 5), best first: [{"pose": {"position",
    "yaw", "pitch"}, "normalized", "score"}]; they keep `min_separation` (normalized,
    default 0.5) from each other and from the scene's exclusions. Defaults: samples 256,
    generations 6. `remember` adds the best (at most 4) to the scene's exclusions.
    `presets` (object scenes: "hero", "front", "side", "top") gives those shots
    instead, in that order, each with its "preset" name and at the distance the judge
    prefers. `rig`, `attach`, `rig_base` (meters, radians), `camera_link`, `packages`:
    a camera rig as in `suggest_tour`; only views it reaches with its links clear of
    the scene (not with `presets`). Releases the GIL."""

def write_references(
    out: StrPath,
    *,
    train: Sequence[str],
    holdout: Sequence[str] = (),
    styles: Optional[Sequence[str]] = None,
    walks: Optional[int] = None,
    duration: Optional[float] = None,
    seed: Optional[int] = None,
) -> dict[str, Any]:
    """Writes the reference shots a style network is trained on into the folder `out`
    (created if missing), as `gait references` does (docs/architecture.md § Style
    imitation): in every scene of `train` and `holdout` (held out: never trained on;
    `builtin:room?seed=1`, files), the built-in figure walks `walks` seeded walks (None:
    2), each shot `duration` seconds (None: 8; 2..=60) in every style of `styles` (None:
    all six) by a seeded operator; `seed` (None: 0) seeds the walks and the operators.
    Writes references.json and per reference NAME.features.npy (float32 [T, 18, 20,
    40]), NAME.camera.npy ([T, 5] world poses) and NAME.step.npy ([T, 5] camera steps);
    files of those names are replaced, nothing else in `out` is touched. Releases the
    GIL.

    Returns {"references": [{"name", "style", "scene", "split" ("train" or "holdout"),
    "walk_seed", "seed", "steps"}], "skipped" (shots that could not be planned, with the
    reason), "index" (the path of references.json)}. A bad argument (no train scene, an
    unknown style, a number out of range) raises ValueError naming it, a folder or file
    that cannot be written OSError, a scene that cannot be loaded GaitError."""

def write_user_references(
    out: StrPath,
    files: Sequence[StrPath],
    *,
    style: str,
    holdout: Sequence[StrPath] = (),
    figure: Optional[str] = None,
    path_seed: int = 0,
) -> dict[str, Any]:
    """Writes your own reference shots, labelled `style`, into the folder `out` as a
    reference set for `gait-train style finetune`, as `gait references --from` does:
    `files` are follow.json files (the `out=` exports of `Scene.suggest_follow` or
    `Scene.imitate`, `gait follow --out`, or any file with "scene" and "frames" holding
    "time_s", "pose" and the subject's world "keypoints"), `holdout` more of them held
    out. Each is sampled at the network's 8 Hz in its scene (a relative scene path is
    taken beside the file first), with the built-in figure doing `figure` ("walk",
    "jog", "turn" or "stretch") on the seeded walk `path_seed` drawn in it (None: the
    scene alone; the heatmaps come from the file's keypoints). The folder is created
    once the first file reads. Releases the GIL.

    Returns the summary of `write_references`. A missing file raises FileNotFoundError
    naming `files` or `holdout` and the path; a file that is no follow.json, an unknown
    style or figure, or `path_seed` without `figure` ValueError naming it; a folder or
    file that cannot be written OSError; a scene that cannot be loaded GaitError."""

def camera_matrices(poses: npt.ArrayLike, *, z_up: bool = False, meters_per_unit: float = 1.0) -> np.ndarray:
    """Camera-to-stage matrices (N, 4, 4) float64 of poses (N, 5) in USD's layout (row
    vectors: rows are the camera's x, y, z axes and its position), taken into a stage's
    up axis and units: what `UsdGeom.Xformable` wants as `xformOp:transform`."""

def adapter_name() -> str:
    """Name and backend of the graphics adapter this process renders with."""

def focal_length(aperture: float = 20.955, vertical_fov: float = ...) -> float:
    """The focal length giving `vertical_fov` radians over `aperture` (USD units)."""

class VecEnvCore:
    """The batched GAIT environment behind `gait.TourEnv` / `gait.VecTourEnv`."""

    def __init__(self, scene: Scene, num_envs: int, *, observation_size: int = 84, aesthetic_size: Optional[int] = None, training_exclusions: bool = False, clearance: Optional[float] = None) -> None: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def steps(self) -> int: ...
    @property
    def action_scale(self) -> Tuple[float, float, float, float, float]:
        """Step size per action component, normalized units."""
    @property
    def observation_size(self) -> int: ...
    def reset(self, indices: Sequence[int], seeds: Sequence[Optional[int]], starts: Sequence[Optional[Pose]], exclusions: Sequence[Optional[Sequence[Tuple[Sequence[float], float]]]]) -> dict[str, np.ndarray]: ...
    def step(self, actions: npt.ArrayLike) -> Tuple[dict[str, np.ndarray], np.ndarray, np.ndarray, dict[str, np.ndarray]]: ...
    def poses(self) -> np.ndarray: ...

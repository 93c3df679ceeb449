"""GAIT camera tours and shots in Blender.

A sidebar panel in the 3D view (N panel, tab "GAIT") and the operators
`bpy.ops.gait.suggest_tour()` and `bpy.ops.gait.suggest_shots(k=5)`: the open scene's
evaluated meshes go to the GAIT runtime in memory (no file), which plans a camera tour
or the k best shots; the answer comes back as keyframed cameras. From a button the
planning runs on a worker thread with a progress bar and Esc to cancel; from a script
(`bpy.ops...`, EXEC) it runs synchronously. docs/blender.md has the rest.
"""

from __future__ import annotations

import bpy

from . import convert, core, extract, planning  # noqa: F401  (the add-on's modules)

PLANNERS = [
    ("AUTO", "Host default", "A built-in policy trained on this scene if there is one, else greedy CMA-ES with the runtime's defaults for the scene's kind"),
    ("GREEDY", "Greedy CMA-ES", "CMA-ES one keyframe at a time (the default planner)"),
    ("SEQUENCE", "Whole-sequence CMA-ES", "GAIT's baseline: CMA-ES over the whole sequence of moves (slower)"),
]


class GaitSettings(bpy.types.PropertyGroup):
    """The panel's options, kept with the scene."""

    camera_name: bpy.props.StringProperty(name="Camera", default=core.DEFAULT_TOUR_CAMERA, description="The camera object the tour is written to (made if missing)")
    planner: bpy.props.EnumProperty(name="Planner", items=PLANNERS, default="AUTO")
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0, description="The same seed and scene give the same tour")
    time_budget_s: bpy.props.FloatProperty(name="Time budget", default=0.0, min=0.0, max=3600.0, unit="TIME_ABSOLUTE", description="Wall-clock limit of the search in seconds (0: none)")
    popsize: bpy.props.IntProperty(name="Population", default=0, min=0, max=1000, description="CMA-ES population per generation (0: the runtime's default)")
    generations: bpy.props.IntProperty(name="Generations", default=0, min=0, max=1000, description="CMA-ES generations per step (0: the runtime's default)")
    start_at_active_camera: bpy.props.BoolProperty(name="Start at active camera", default=False, description="Start the tour at the scene camera's pose instead of the best sampled one")
    exclusions: bpy.props.PointerProperty(name="Exclusions", type=bpy.types.Collection, description="Every camera in this collection is a view the next tour and shots keep away from (at most 4)")
    exclusion_radius: bpy.props.FloatProperty(name="Exclusion radius", default=0.8, min=0.01, max=100.0, description="How far from an excluded view the camera must stay, in the runtime's normalized pose units")
    k: bpy.props.IntProperty(name="Shots", default=5, min=1, max=64, description="How many distinct shots")


def _exclusion_collection(context, name: str):
    if name:
        collection = bpy.data.collections.get(name)
        if collection is None:
            raise ValueError(f"exclusions: no collection named {name!r}")
        return collection
    return context.scene.gait.exclusions if hasattr(context.scene, "gait") else None


class _PlanningOperator:
    """What the tour and shots operators share: EXEC plans synchronously; INVOKE (a
    button) plans on a worker thread, polled by a timer, with the status bar's
    progress and Esc to cancel."""

    _job: planning.PlanJob | None = None
    _timer = None
    _request: core.Request | None = None

    # The three hooks each operator defines (both do; bpy's Operator metaclass rules
    # out abc.ABC here, so a missing one raises at the first call instead).
    def gather(self, context) -> core.Request:
        """The request, read from the operator's options and the scene."""
        raise NotImplementedError(f"{type(self).__name__} defines no gather()")

    def work(self, request: core.Request, progress):
        """Plans `request` (on the worker thread when invoked), reporting `progress`."""
        raise NotImplementedError(f"{type(self).__name__} defines no work()")

    def apply(self, context, request: core.Request, answer) -> str:
        """Writes `answer` into the scene; returns the report's text."""
        raise NotImplementedError(f"{type(self).__name__} defines no apply()")

    def _request_or_report(self, context):
        try:
            request = self.gather(context)
        except (extract.NoMeshError, ValueError, RuntimeError) as e:
            self.report({"ERROR"}, f"GAIT: {e}")
            return None
        for warning in request.warnings:
            self.report({"WARNING"}, f"GAIT: {warning}")
        return request

    def _finish(self, context, request, answer=None, error=None):
        if error is not None:
            if isinstance(error, planning.Cancelled) or "planning was cancelled" in str(error):
                self.report({"INFO"}, "GAIT: planning was cancelled")
                return {"CANCELLED"}
            self.report({"ERROR"}, f"GAIT: {error or type(error).__name__}")
            return {"CANCELLED"}
        try:
            message = self.apply(context, request, answer)
        except (ValueError, RuntimeError) as e:
            self.report({"ERROR"}, f"GAIT: {e}")
            return {"CANCELLED"}
        self.report({"INFO"}, f"GAIT: {message}")
        return {"FINISHED"}

    def execute(self, context):
        request = self._request_or_report(context)
        if request is None:
            return {"CANCELLED"}
        try:
            answer = self.work(request, None)
        except Exception as e:  # noqa: BLE001 - every failure becomes a Blender report
            return self._finish(context, request, error=e)
        return self._finish(context, request, answer)

    def invoke(self, context, event):
        if context.window is None:
            return self.execute(context)
        request = self._request_or_report(context)
        if request is None:
            return {"CANCELLED"}
        self._request = request
        self._job = planning.PlanJob(lambda progress: self.work(request, progress)).start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        context.workspace.status_text_set("GAIT: planning… (Esc to cancel)")
        return {"RUNNING_MODAL"}

    def _end_modal(self, context):
        wm = context.window_manager
        if self._timer is not None:
            wm.event_timer_remove(self._timer)
            self._timer = None
        wm.progress_end()
        context.workspace.status_text_set(None)

    def modal(self, context, event):
        job = self._job
        if event.type == "ESC" and event.value == "PRESS":
            job.cancel()
            if not getattr(self, "cancellable", True):
                # The runtime's shots take no progress callback: leave the worker to
                # finish on its own and drop its answer.
                self._end_modal(context)
                self.report({"INFO"}, "GAIT: planning was cancelled")
                return {"CANCELLED"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        context.window_manager.progress_update(int(100 * job.fraction))
        if not job.done:
            context.workspace.status_text_set(f"GAIT: planning… {100 * job.fraction:.0f} % (Esc to cancel)")
            return {"RUNNING_MODAL"}
        self._end_modal(context)
        return self._finish(context, self._request, job.result, job.error)


class GAIT_OT_suggest_tour(_PlanningOperator, bpy.types.Operator):
    """Plan a camera tour of the scene and key it on a camera"""

    bl_idname = "gait.suggest_tour"
    bl_label = "Suggest tour"
    bl_options = {"REGISTER", "UNDO"}

    # The panel's settings (GaitSettings), as the operator's own for scripts.
    camera_name: bpy.props.StringProperty(name="Camera", default=core.DEFAULT_TOUR_CAMERA)
    planner: bpy.props.EnumProperty(name="Planner", items=PLANNERS, default="AUTO")
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0)
    time_budget_s: bpy.props.FloatProperty(name="Time budget (s)", default=0.0, min=0.0, max=3600.0)
    popsize: bpy.props.IntProperty(name="Population", default=0, min=0, max=1000)
    generations: bpy.props.IntProperty(name="Generations", default=0, min=0, max=1000)
    start_at_active_camera: bpy.props.BoolProperty(name="Start at active camera", default=False)
    exclusions: bpy.props.StringProperty(name="Exclusions", default="", description="Name of the collection whose cameras are exclusions (empty: the panel's choice)")
    exclusion_radius: bpy.props.FloatProperty(name="Exclusion radius", default=0.8, min=0.01, max=100.0)

    def gather(self, context):
        request = core.gather(context, exclusion_collection=_exclusion_collection(context, self.exclusions), exclusion_radius=self.exclusion_radius, start_at_active_camera=self.start_at_active_camera)
        request.options.update(core.tour_options(planner=self.planner, seed=self.seed, time_budget_s=self.time_budget_s, popsize=self.popsize, generations=self.generations))
        return request

    def work(self, request, progress):
        return core.plan_tour(request, progress)

    def apply(self, context, request, tour):
        camera = core.apply_tour(context, tour, request, self.camera_name)
        scores = [k["aesthetic"] for k in tour["keyframes"]]
        return f"tour on {camera.name!r}: 16 keyframes, scores {min(scores):.2f}–{max(scores):.2f}, return {tour['total_return']:.2f}, {tour['planning']['seconds']:.1f} s"


class GAIT_OT_suggest_shots(_PlanningOperator, bpy.types.Operator):
    """Find the k best distinct shots of the scene as cameras in the collection GAIT Shots"""

    bl_idname = "gait.suggest_shots"
    bl_label = "Suggest shots"
    bl_options = {"REGISTER", "UNDO"}
    cancellable = False

    k: bpy.props.IntProperty(name="Shots", default=5, min=1, max=64)
    seed: bpy.props.IntProperty(name="Seed", default=0, min=0)
    exclusions: bpy.props.StringProperty(name="Exclusions", default="")
    exclusion_radius: bpy.props.FloatProperty(name="Exclusion radius", default=0.8, min=0.01, max=100.0)

    def gather(self, context):
        return core.gather(context, exclusion_collection=_exclusion_collection(context, self.exclusions), exclusion_radius=self.exclusion_radius)

    def work(self, request, progress):
        return core.plan_shots(request, self.k, self.seed)

    def apply(self, context, request, shots):
        cameras = core.apply_shots(context, shots, request)
        return f"{len(cameras)} shots in {core.SHOTS_COLLECTION!r}" + (f", best {shots[0]['score']:.3f}" if shots else "")


class GAIT_PT_panel(bpy.types.Panel):
    """The N panel's GAIT tab."""

    bl_label = "GAIT camera"
    bl_idname = "GAIT_PT_panel"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "GAIT"

    def draw(self, context):
        s = context.scene.gait
        layout = self.layout
        col = layout.column()
        col.prop(s, "camera_name")
        col.prop(s, "planner")
        col.prop(s, "seed")
        col.prop(s, "time_budget_s")
        row = col.row(align=True)
        row.prop(s, "popsize")
        row.prop(s, "generations")
        col.prop(s, "start_at_active_camera")
        col.prop(s, "exclusions")
        col.prop(s, "exclusion_radius")
        op = col.operator(GAIT_OT_suggest_tour.bl_idname, icon="CAMERA_DATA")
        for name in ("camera_name", "planner", "seed", "time_budget_s", "popsize", "generations", "start_at_active_camera", "exclusion_radius"):
            setattr(op, name, getattr(s, name))
        op.exclusions = s.exclusions.name if s.exclusions else ""
        layout.separator()
        col = layout.column()
        col.prop(s, "k")
        op = col.operator(GAIT_OT_suggest_shots.bl_idname, icon="OUTLINER_OB_CAMERA")
        op.k, op.seed, op.exclusion_radius = s.k, s.seed, s.exclusion_radius
        op.exclusions = s.exclusions.name if s.exclusions else ""


CLASSES = (GaitSettings, GAIT_OT_suggest_tour, GAIT_OT_suggest_shots, GAIT_PT_panel)


def register():
    """Registers the settings, the operators and the panel."""
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.gait = bpy.props.PointerProperty(type=GaitSettings)


def unregister():
    del bpy.types.Scene.gait
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)

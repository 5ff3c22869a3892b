"""The add-on's operators: segment the selected meshes, and separate parts into objects."""

import threading
import time

import bmesh
import bpy
import numpy as np

from . import blend
from . import locate

STAGES = [("full", "Full", "The whole method, with the final merge"),
          ("initial", "Initial", "SDF, Gaussian mixture and graph cut only (the paper's first "
                                 "stage)")]


def _preference():
    addon = bpy.context.preferences.addons.get(__package__)
    return addon.preferences.python_path if addon is not None else ""


def cefm_module():
    return locate.find(_preference())


def _selected_meshes(context):
    return [o for o in context.selected_objects if o.type == 'MESH']


def _message(error):
    """An exception as the one line a report shows."""
    text = str(error).strip() or type(error).__name__
    return text.splitlines()[0] if text else type(error).__name__


# The jobs of modal Segment operators still running (the panel says so).
RUNNING = set()


class _Job:
    """Segmentations of several meshes, one after another, on a thread of its own.

    Only numpy arrays cross to the thread; Blender data is read before and written after,
    on Blender's thread. A set `cancel` stops cefm within a fraction of a second."""

    def __init__(self, cefm, inputs, options):
        self.cefm = cefm
        self.inputs = inputs  # [(object name, V, F)]
        self.options = options
        self.cancel = threading.Event()
        self.results = []
        self.error = None
        self.cancelled = False
        self.step = ""
        self.fraction = 0.0
        self.thread = None

    def progress(self, index, step, fraction):
        self.step = step
        self.fraction = (index + fraction) / max(1, len(self.inputs))

    def run(self):
        try:
            for i, (name, V, F) in enumerate(self.inputs):
                self.results.append(self.cefm.segment(
                    V, F, name=name, cancel=self.cancel,
                    progress=lambda step, f, i=i: self.progress(i, step, f), **self.options))
        except KeyboardInterrupt:
            self.cancelled = True
        except Exception as e:  # reported to the user by the operator
            self.error = (self.inputs[len(self.results)][0], e)

    def start(self):
        self.thread = threading.Thread(target=self.run, name="cefm segment", daemon=True)
        self.thread.start()


class CEFM_OT_segment(bpy.types.Operator):
    """Split the selected meshes into parts with cefm"""
    bl_idname = "object.cefm_segment"
    bl_label = "Segment"
    bl_options = {'REGISTER', 'UNDO'}

    parts: bpy.props.IntProperty(
        name="Parts", min=0, default=0,
        description="Exactly this many parts where the mesh allows (0: cefm's own count)")
    min_parts: bpy.props.IntProperty(
        name="Min parts", min=0, default=0, description="At least this many parts (0: no bound)")
    max_parts: bpy.props.IntProperty(
        name="Max parts", min=0, default=0, description="At most this many parts (0: no bound)")
    stage: bpy.props.EnumProperty(name="Stage", items=STAGES, default="full")
    keep_materials: bpy.props.BoolProperty(
        name="Keep materials", default=False,
        description="Keep the object's own materials instead of one coloured slot per part")
    threads: bpy.props.IntProperty(
        name="Threads", min=0, default=0, description="Worker threads (0: every core)")

    @classmethod
    def poll(cls, context):
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode")
            return False
        if not _selected_meshes(context):
            cls.poll_message_set("Select one or more mesh objects")
            return False
        return True

    def _options(self):
        o = {"stage": self.stage, "threads": self.threads or None}
        if self.parts:
            o["parts"] = self.parts
        if self.min_parts:
            o["min_parts"] = self.min_parts
        if self.max_parts:
            o["max_parts"] = self.max_parts
        return o

    def _prepare(self, context):
        cefm = cefm_module()
        if cefm is None:
            self.report({'ERROR'}, locate.error())
            return None
        if self.parts and (self.min_parts or self.max_parts):
            self.report({'ERROR'}, "Parts cannot be combined with Min parts or Max parts")
            return None
        objects = _selected_meshes(context)
        inputs, self._fans = [], {}
        for o in objects:
            V, F, triangle_face = blend.read_arrays(o.data)
            inputs.append((o.name, V, F))
            self._fans[o.name] = triangle_face
        return _Job(cefm, inputs, self._options())

    def _finish(self, context, job):
        if job.cancelled:
            self.report({'WARNING'}, "cefm: cancelled; the objects are unchanged")
            return {'CANCELLED'}
        if job.error is not None:
            name, e = job.error
            text = _message(e)
            # cefm's messages begin with the mesh's name, which is the object's.
            if not text.startswith(name + ":"):
                text = f"{name}: {text}"
            self.report({'ERROR'}, f"cefm could not segment {text}")
            return {'CANCELLED'}
        colors = job.cefm.part_colors(max([s.premerge_parts for s in job.results] + [1]) + 1)
        total = 0.0
        for (name, _, _), s in zip(job.inputs, job.results):
            o = bpy.data.objects[name]
            blend.store(o.data, s, self._fans[name], self.stage, self.keep_materials, colors)
            set_slider(o, blend.run_info(o.data)["parts"])
            total += s.seconds.get("total", 0.0)
            for w in s.warnings:
                self.report({'INFO'}, f"{name}: {w}")
        parts = [blend.run_info(bpy.data.objects[n].data)["parts"] for n, _, _ in job.inputs]
        self.report({'INFO'}, f"cefm: {', '.join(map(str, parts))} parts in {total:.2f} s")
        return {'FINISHED'}

    def execute(self, context):
        job = self._prepare(context)
        if job is None:
            return {'CANCELLED'}
        wm = context.window_manager
        wm.progress_begin(0.0, 1.0)
        try:
            job.start()
            while job.thread.is_alive():
                job.thread.join(0.05)
                wm.progress_update(job.fraction)
        finally:
            wm.progress_end()
        return self._finish(context, job)

    def invoke(self, context, event):
        self._job = self._prepare(context)
        if self._job is None:
            return {'CANCELLED'}
        wm = context.window_manager
        wm.progress_begin(0.0, 1.0)
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.modal_handler_add(self)
        self._job.start()
        RUNNING.add(self._job)
        return {'RUNNING_MODAL'}

    def _end_modal(self, context):
        RUNNING.discard(self._job)
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        if context.workspace is not None:
            context.workspace.status_text_set(None)

    def modal(self, context, event):
        job = self._job
        if event.type == 'ESC' and not job.cancel.is_set():
            job.cancel.set()
        if event.type == 'TIMER':
            context.window_manager.progress_update(job.fraction)
            if context.workspace is not None:
                context.workspace.status_text_set(
                    f"cefm: {job.step} {100 * job.fraction:.0f}%   Esc: cancel")
            if not job.thread.is_alive():
                self._end_modal(context)
                return self._finish(context, job)
        # Everything else waits: the objects being segmented must not change meanwhile.
        return {'RUNNING_MODAL'}


def set_slider(obj, parts):
    """Shows `parts` on the object's Parts slider without re-cutting."""
    _recut_guard.add(obj.name)
    try:
        obj.cefm_parts = parts
    finally:
        _recut_guard.discard(obj.name)


_recut_guard = set()


def recut_on_slider(obj, context):
    """The Parts slider's update: cut the stored hierarchy at the new count, at once."""
    if obj.name in _recut_guard or obj.type != 'MESH':
        return
    mesh = obj.data
    if not blend.hierarchy_is_current(mesh):
        return
    cefm = cefm_module()
    if cefm is None:
        return
    top = blend.run_info(mesh).get("premerge_parts", 1)
    reached = blend.cut(mesh, obj.cefm_parts, cefm.part_colors(top + 1))
    if reached != obj.cefm_parts:
        set_slider(obj, reached)


class CEFM_OT_separate(bpy.types.Operator):
    """One new object per part of the selected segmented meshes, named <object>.part<N>"""
    bl_idname = "object.cefm_separate"
    bl_label = "Separate parts"
    bl_options = {'REGISTER', 'UNDO'}

    own_materials: bpy.props.BoolProperty(
        name="Own materials", default=True,
        description="Give the parts the object's own materials rather than the part colours")
    keep_original: bpy.props.BoolProperty(
        name="Keep original", default=False,
        description="Keep the segmented object (hidden) beside its parts")

    @classmethod
    def poll(cls, context):
        if context.mode != 'OBJECT':
            cls.poll_message_set("Switch to Object Mode")
            return False
        if not any(blend.int_face_attribute(o.data, blend.PART_ATTRIBUTE) is not None
                   for o in _selected_meshes(context)):
            cls.poll_message_set("Segment the selected meshes first")
            return False
        return True

    def execute(self, context):
        made = []
        for o in _selected_meshes(context):
            labels = blend.int_face_attribute(o.data, blend.PART_ATTRIBUTE)
            if labels is None:
                self.report({'WARNING'}, f"{o.name} is not segmented; left as it is")
                continue
            made += separate(context, o, labels, self.own_materials, self.keep_original)
        for o in context.selected_objects:
            o.select_set(False)
        for o in made:
            o.select_set(True)
        if made:
            context.view_layer.objects.active = made[0]
        self.report({'INFO'}, f"cefm: {len(made)} objects")
        return {'FINISHED'}


def separate(context, obj, labels, own_materials, keep_original):
    source = obj.data.copy()
    if own_materials:
        blend.restore_own_materials(source)
    for k in blend.KEYS:
        if k in source:
            del source[k]
    made = []
    for part in np.unique(labels):
        mesh = source.copy()
        bm = bmesh.new()
        bm.from_mesh(mesh)
        bm.faces.ensure_lookup_table()
        drop = [f for f, keep in zip(bm.faces, labels == part) if not keep]
        bmesh.ops.delete(bm, geom=drop, context='FACES')
        bm.to_mesh(mesh)
        bm.free()
        name = f"{obj.name}.part{int(part)}"
        mesh.name = name
        part_obj = obj.copy()
        part_obj.data = mesh
        part_obj.name = name
        for c in obj.users_collection:
            c.objects.link(part_obj)
        made.append(part_obj)
    bpy.data.meshes.remove(source)
    if keep_original or obj.children:
        # Children stay attached to a hidden original rather than jumping.
        obj.hide_set(True)
        obj.hide_render = True
    else:
        bpy.data.objects.remove(obj)
    return made


CLASSES = (CEFM_OT_segment, CEFM_OT_separate)

"""The sidebar panel (3D viewport, tab "cefm"), its settings and the add-on's preferences."""

import bpy

from . import blend
from . import locate
from . import operators


class CefmSettings(bpy.types.PropertyGroup):
    """What the panel's Segment button passes to the operator."""
    parts: bpy.props.IntProperty(name="Parts", min=0, default=0,
                                 description="Exactly this many parts (0: cefm's own count)")
    min_parts: bpy.props.IntProperty(name="Min", min=0, default=0,
                                     description="At least this many parts (0: no bound)")
    max_parts: bpy.props.IntProperty(name="Max", min=0, default=0,
                                     description="At most this many parts (0: no bound)")
    stage: bpy.props.EnumProperty(name="Stage", items=operators.STAGES, default="full")
    keep_materials: bpy.props.BoolProperty(
        name="Keep materials", default=False,
        description="Keep the objects' own materials instead of one coloured slot per part")


class CefmPreferences(bpy.types.AddonPreferences):
    bl_idname = __package__

    python_path: bpy.props.StringProperty(
        name="cefm Python folder", subtype='DIR_PATH', default="",
        description="The folder holding the cefm package (P/lib/python3/dist-packages for "
                    "`cmake --install build --prefix P`), when Blender's Python does not find it",
        update=lambda self, context: locate.forget())

    def draw(self, context):
        self.layout.prop(self, "python_path")
        cefm = operators.cefm_module()
        if cefm is None:
            _missing(self.layout)
        else:
            self.layout.label(text=f"cefm {cefm.__version__} from {cefm.__file__}")


def _missing(layout):
    box = layout.box()
    box.alert = True
    box.label(text="cefm is not installed for this Blender", icon='ERROR')
    for line in (f"Blender's Python is {locate.python_version()}.",
                 "Install cefm: scripts/install-deps.sh, scripts/build.sh, then",
                 "cmake --install build --prefix P; set the folder below to",
                 "P/lib/python3/dist-packages. A Blender with its own Python needs",
                 "cefm built for it: -DPython3_EXECUTABLE=<Blender's python>."):
        box.label(text=line)
    box.label(text=locate.error()[:120])


class CEFM_PT_panel(bpy.types.Panel):
    bl_label = "cefm segmentation"
    bl_idname = "CEFM_PT_panel"
    bl_space_type = 'VIEW_3D'
    bl_region_type = 'UI'
    bl_category = "cefm"

    def draw(self, context):
        layout = self.layout
        if operators.cefm_module() is None:
            _missing(layout)
            return
        for job in list(operators.RUNNING):
            layout.label(text=f"Segmenting: {job.step} {100 * job.fraction:.0f}% (Esc cancels)",
                         icon='TIME')
        settings = context.scene.cefm
        col = layout.column(align=True)
        col.prop(settings, "parts")
        row = col.row(align=True)
        row.prop(settings, "min_parts")
        row.prop(settings, "max_parts")
        layout.prop(settings, "stage")
        layout.prop(settings, "keep_materials")
        op = layout.operator(operators.CEFM_OT_segment.bl_idname, icon='MOD_EXPLODE')
        op.parts, op.min_parts, op.max_parts = settings.parts, settings.min_parts, settings.max_parts
        op.stage, op.keep_materials = settings.stage, settings.keep_materials

        obj = context.active_object
        if obj is None or obj.type != 'MESH':
            return
        mesh = obj.data
        info = blend.run_info(mesh)
        if info:
            box = layout.box()
            box.label(text=f"{obj.name}: {info.get('parts', 0)} parts", icon='MESH_DATA')
            if blend.hierarchy_is_current(mesh):
                box.prop(obj, "cefm_parts", text="Parts", slider=True)
                box.label(text=f"Re-cut: 1 to {info.get('premerge_parts', 1)} parts")
            else:
                box.label(text="The mesh changed: segment it again to re-cut", icon='INFO')
            box.label(text=f"{info.get('triangles', 0)} triangles in {info.get('seconds', 0):.2f} s")
            box.label(text=f"SDF {info.get('sdf_seconds', 0):.2f} s, stage {info.get('stage')}")
        layout.operator(operators.CEFM_OT_separate.bl_idname, icon='MOD_BUILD')


CLASSES = (CefmSettings, CefmPreferences, CEFM_PT_panel)

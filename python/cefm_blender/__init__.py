"""cefm for Blender: split meshes into meaningful parts, preview them, re-cut them to any
count and separate them into objects.

Operators: object.cefm_segment (parts, min_parts, max_parts, stage, keep_materials) on the
selected meshes, and object.cefm_separate. Panel: 3D viewport sidebar, tab "cefm". Each
segmented mesh gets the integer face attribute `cefm_part`; labels are those of `cefm segment`
for the same polygons in the same order. The add-on uses cefm's Python package (locate.py
says where it looks).
"""

bl_info = {
    "name": "cefm segmentation",
    "author": "cefm",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "View3D > Sidebar > cefm",
    "description": "Split meshes into meaningful parts (CEFM), re-cut and separate them",
    "category": "Mesh",
}


def _parts_property():
    import bpy
    from . import operators
    return bpy.props.IntProperty(
        name="Parts", min=1, soft_max=64, default=1,
        description="Parts of the last segmentation; change it to re-cut the merge hierarchy",
        update=operators.recut_on_slider)


def _restore_numpy_bool():
    """Blender 3.4 and 3.5's glTF importer uses `numpy.bool`, which numpy 1.24 removed (and
    Debian 12 pairs Blender 3.4 with numpy 1.24), so no .glb imports there. The alias meant
    the builtin bool; it is put back only where it is missing and the importer needs it."""
    import bpy
    import numpy
    if bpy.app.version < (3, 6, 0) and "bool" not in numpy.__dict__:
        numpy.bool = bool


def register():
    import bpy
    from . import operators, ui
    _restore_numpy_bool()
    for c in ui.CLASSES + operators.CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.cefm = bpy.props.PointerProperty(type=ui.CefmSettings)
    bpy.types.Object.cefm_parts = _parts_property()


def unregister():
    import bpy
    from . import operators, ui
    del bpy.types.Object.cefm_parts
    del bpy.types.Scene.cefm
    for c in reversed(ui.CLASSES + operators.CLASSES):
        bpy.utils.unregister_class(c)

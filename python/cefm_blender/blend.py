"""What the add-on reads from and writes to Blender meshes.

A segmented mesh carries:
- the integer face attribute `cefm_part`, one label per polygon;
- the merge hierarchy in custom properties of the mesh data: `cefm_premerge` (per triangle of
  the polygons' fans, the labels before the final merge), `cefm_merges` (rows a, b,
  parts_after, flattened), `cefm_shape` (polygon, loop and vertex counts when it was
  segmented, so that an edited mesh is noticed) and `cefm_run` (part counts, stage, seconds);
- when the add-on coloured the parts, the object's own materials, kept to be put back:
  `cefm_own_materials` (their names) and the face attribute `cefm_own_material` (each
  polygon's slot).
"""

import bpy
import numpy as np

from . import labels as lab

PART_ATTRIBUTE = "cefm_part"
OWN_MATERIAL_ATTRIBUTE = "cefm_own_material"
KEYS = ("cefm_premerge", "cefm_merges", "cefm_shape", "cefm_run")


def shape_of(mesh):
    return [len(mesh.polygons), len(mesh.loops), len(mesh.vertices)]


def polygon_fans(mesh):
    """(F int32 (T, 3), triangle_face int32 (T,)): the fans of a mesh's polygons."""
    loops = np.empty(len(mesh.loops), np.int32)
    mesh.loops.foreach_get("vertex_index", loops)
    starts = np.empty(len(mesh.polygons), np.int32)
    totals = np.empty(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    mesh.polygons.foreach_get("loop_total", totals)
    return lab.fan_triangles(loops, starts, totals)


def read_arrays(mesh):
    """(V float32 (n, 3), F int32 (T, 3), triangle_face int32 (T,)) of a mesh's polygons,
    in mesh coordinates."""
    V = np.empty(len(mesh.vertices) * 3, np.float32)
    mesh.vertices.foreach_get("co", V)
    F, triangle_face = polygon_fans(mesh)
    return V.reshape(-1, 3), F, triangle_face


def has_hierarchy(mesh):
    return all(k in mesh for k in KEYS)


def hierarchy_is_current(mesh):
    return has_hierarchy(mesh) and list(mesh["cefm_shape"]) == shape_of(mesh)


def run_info(mesh):
    return mesh["cefm_run"].to_dict() if "cefm_run" in mesh else {}


def set_int_face_attribute(mesh, name, values):
    a = mesh.attributes.get(name)
    if a is not None and (a.domain != 'FACE' or a.data_type != 'INT'):
        mesh.attributes.remove(a)
        a = None
    if a is None:
        a = mesh.attributes.new(name, 'INT', 'FACE')
    a.data.foreach_set("value", np.ascontiguousarray(values, np.int32))


def int_face_attribute(mesh, name):
    a = mesh.attributes.get(name)
    if a is None or a.domain != 'FACE' or a.data_type != 'INT':
        return None
    out = np.empty(len(mesh.polygons), np.int32)
    a.data.foreach_get("value", out)
    return out


def part_material(index, colors):
    """The shared material of part `index`: cefm.part<NN>, in cefm's colour for it."""
    name = f"cefm.part{index:02d}"
    m = bpy.data.materials.get(name)
    if m is None:
        m = bpy.data.materials.new(name)
    r, g, b = (float(x) for x in lab.srgb_to_linear(colors[index:index + 1])[0])
    m.diffuse_color = (r, g, b, 1.0)
    m.use_nodes = True
    bsdf = m.node_tree.nodes.get("Principled BSDF") if m.node_tree else None
    if bsdf is not None:
        bsdf.inputs["Base Color"].default_value = (r, g, b, 1.0)
    return m


def keep_own_materials(mesh):
    """Records the mesh's own materials and slots once, before part colours replace them."""
    if "cefm_own_materials" in mesh:
        return
    mesh["cefm_own_materials"] = [m.name if m is not None else "" for m in mesh.materials]
    slots = np.empty(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("material_index", slots)
    set_int_face_attribute(mesh, OWN_MATERIAL_ATTRIBUTE, slots)


def restore_own_materials(mesh):
    """Puts back what keep_own_materials() recorded; False when nothing was recorded."""
    if "cefm_own_materials" not in mesh:
        return False
    names = list(mesh["cefm_own_materials"])
    slots = int_face_attribute(mesh, OWN_MATERIAL_ATTRIBUTE)
    mesh.materials.clear()
    for n in names:
        mesh.materials.append(bpy.data.materials.get(n) if n else None)
    if slots is not None:
        mesh.polygons.foreach_set("material_index", slots)
        mesh.attributes.remove(mesh.attributes[OWN_MATERIAL_ATTRIBUTE])
    del mesh["cefm_own_materials"]
    return True


def colour_parts(mesh, face_labels, colors):
    """One material slot per part, in cefm's palette, each polygon in its part's slot."""
    keep_own_materials(mesh)
    count = int(face_labels.max()) + 1 if len(face_labels) else 0
    mesh.materials.clear()
    for k in range(count):
        mesh.materials.append(part_material(k, colors))
    mesh.polygons.foreach_set("material_index", np.ascontiguousarray(face_labels, np.int32))


def coloured_by_cefm(mesh):
    return "cefm_own_materials" in mesh


def store(mesh, segmentation, triangle_face, stage, keep_materials, colors):
    """Writes a Segmentation of the mesh's polygon fans onto the mesh."""
    faces = lab.face_labels(segmentation.labels, triangle_face, len(mesh.polygons))
    set_int_face_attribute(mesh, PART_ATTRIBUTE, faces)
    merges = [(m["a"], m["b"], m["parts"]) for m in segmentation.merges]
    mesh["cefm_premerge"] = np.asarray(segmentation.premerge_labels, np.int32).tolist()
    mesh["cefm_merges"] = [int(x) for row in merges for x in row]
    mesh["cefm_shape"] = shape_of(mesh)
    mesh["cefm_run"] = {
        "parts": int(segmentation.parts),
        "premerge_parts": int(segmentation.premerge_parts),
        "stage": stage,
        "seconds": float(segmentation.seconds.get("total", 0.0)),
        "sdf_seconds": float(segmentation.seconds.get("sdf", 0.0)),
        "triangles": int(segmentation.triangles),
    }
    if keep_materials:
        restore_own_materials(mesh)
    else:
        colour_parts(mesh, faces, colors)
    mesh.update()
    return faces


def cut(mesh, parts, colors):
    """Re-cuts the stored hierarchy at `parts` parts (clamped to what it holds); returns the
    part count reached. The mesh must be as it was segmented (hierarchy_is_current)."""
    info = run_info(mesh)
    top = max(1, int(info.get("premerge_parts", 1)))
    parts = min(max(1, int(parts)), top)
    premerge = np.asarray(mesh["cefm_premerge"], np.int32)
    merges = np.asarray(mesh["cefm_merges"], np.int64).reshape(-1, 3)
    _, triangle_face = polygon_fans(mesh)
    triangle_labels = lab.labels_at(premerge, merges, parts)
    faces = lab.face_labels(triangle_labels, triangle_face, len(mesh.polygons))
    set_int_face_attribute(mesh, PART_ATTRIBUTE, faces)
    if coloured_by_cefm(mesh):
        colour_parts(mesh, faces, colors)
    info["parts"] = int(faces.max()) + 1 if len(faces) else 0
    mesh["cefm_run"] = info
    mesh.update()
    return info["parts"]

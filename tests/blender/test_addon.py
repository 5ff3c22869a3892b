"""The cefm add-on in Blender: segment, re-cut, separate, undo, errors, cancel, the panel and
the zip installed through Blender's own add-on installer."""

import json
import os
import pathlib
import subprocess
import sys
import threading
import time

import bmesh
import bpy
import numpy as np
import pytest

import cefm
import shapes
from cefm_blender import blend, operators, ui
from conftest import import_file, part_labels, select_only

# Dev models of the PSB, each in a format Blender imports, and real glTF assets of one mesh.
DEV_MODELS = [(1, "obj"), (102, "ply"), (182, "obj"), (322, "ply")]
GLB_ASSETS = ["Duck", "BoxTextured", "DamagedHelmet"]


def write_dev_model(data_dir, out_dir, model, fmt):
    """PSB model `model` as OBJ or PLY with float32 coordinates (what Blender holds), so
    that the command line and Blender read the same numbers."""
    V, F = cefm.read_mesh(data_dir / "psb" / "off" / f"{model}.off")
    path = out_dir / f"{model}.{fmt}"
    (shapes.write_obj if fmt == "obj" else shapes.write_ply)(path, V.astype(np.float32),
                                                              F.tolist())
    return path


def segment(objects, **options):
    select_only(objects)
    assert bpy.ops.object.cefm_segment(**options) == {'FINISHED'}


# ------------------------------------------------------------------------------------------
# Labels


@pytest.mark.parametrize("model,fmt", DEV_MODELS)
def test_labels_of_dev_models_equal_the_clis(data_dir, out_dir, cli, model, fmt):
    path = write_dev_model(data_dir, out_dir, model, fmt)
    (obj,) = import_file(path)
    segment([obj])
    np.testing.assert_array_equal(part_labels(obj), cli(path))


@pytest.mark.parametrize("name", GLB_ASSETS)
def test_labels_of_glb_assets_equal_the_clis(data_dir, cli, name):
    path = data_dir / "gltf" / f"{name}.glb"
    (obj,) = import_file(path)
    segment([obj])
    np.testing.assert_array_equal(part_labels(obj), cli(path))


def test_labels_of_a_binary_stl_equal_the_clis(data_dir, out_dir, cli):
    """A dev model as binary STL, float32 coordinates, through Blender's own STL importer:
    it welds by position in order of first appearance and keeps the facets' order, as cefm's
    reader does, so the polygons are the file's facets and the labels the command line's."""
    V, F = cefm.read_mesh(data_dir / "psb" / "off" / "182.off")
    path = out_dir / "182.stl"
    shapes.write_stl(path, V.astype(np.float32), F, header=b"solid 182, binary")
    assert path.stat().st_size == 84 + 50 * len(F)
    (obj,) = import_file(path)
    Vs, Fs = cefm.read_mesh(path)
    assert len(obj.data.polygons) == len(Fs) == len(F)
    co = np.empty(3 * len(obj.data.vertices), np.float32)
    obj.data.vertices.foreach_get("co", co)
    np.testing.assert_array_equal(co.reshape(-1, 3), Vs)
    starts = np.empty(len(obj.data.polygons), np.int32)
    obj.data.polygons.foreach_get("loop_start", starts)
    np.testing.assert_array_equal(starts, 3 * np.arange(len(Fs)))
    corners = np.empty(len(obj.data.loops), np.int32)
    obj.data.loops.foreach_get("vertex_index", corners)
    np.testing.assert_array_equal(corners.reshape(-1, 3), Fs)
    segment([obj])
    np.testing.assert_array_equal(part_labels(obj), cli(path))


def test_polygons_take_the_clis_labels(out_dir, cli):
    V, polygons = shapes.quad_dumbbell()
    path = out_dir / "quads.obj"
    shapes.write_obj(path, V, polygons)
    (obj,) = import_file(path)
    assert len(obj.data.polygons) == len(polygons)
    segment([obj])
    labels = part_labels(obj)
    np.testing.assert_array_equal(labels, cli(path))
    assert len(np.unique(labels)) == 3


def test_several_objects_and_part_counts(data_dir, out_dir, cli):
    objects = [import_file(write_dev_model(data_dir, out_dir, m, "obj"))[0] for m in (1, 182)]
    segment(objects, parts=4)
    for obj, m in zip(objects, (1, 182)):
        labels = part_labels(obj)
        assert len(np.unique(labels)) == 4
        np.testing.assert_array_equal(labels, cli(out_dir / f"{m}.obj", "--parts", "4"))
        assert obj.cefm_parts == 4
    segment(objects, min_parts=12, max_parts=14)
    for obj in objects:
        assert 12 <= len(np.unique(part_labels(obj))) <= 14


# ------------------------------------------------------------------------------------------
# Materials and the slider


def test_parts_are_coloured_with_cefms_palette(data_dir):
    (obj,) = import_file(data_dir / "gltf" / "Duck.glb")
    own = [m.name for m in obj.data.materials]
    segment([obj])
    labels = part_labels(obj)
    parts = len(np.unique(labels))
    assert [m.name for m in obj.data.materials] == [f"cefm.part{k:02d}" for k in range(parts)]
    slots = np.empty(len(labels), np.int32)
    obj.data.polygons.foreach_get("material_index", slots)
    np.testing.assert_array_equal(slots, labels)
    srgb = cefm.part_colors(parts) / 255.0
    linear = np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
    for k, m in enumerate(obj.data.materials):
        np.testing.assert_allclose(m.diffuse_color[:3], linear[k], atol=1e-6)
    # Keeping materials gives the object's own back, with the same labels.
    segment([obj], keep_materials=True)
    assert [m.name for m in obj.data.materials] == own
    np.testing.assert_array_equal(part_labels(obj), labels)


def test_the_slider_recuts_to_exact_counts_without_segmenting_again(data_dir, out_dir):
    path = write_dev_model(data_dir, out_dir, 1, "obj")
    (obj,) = import_file(path)
    segment([obj])
    V, F = cefm.read_mesh(path)
    reference = cefm.segment(V, F)
    top = obj.data["cefm_run"]["premerge_parts"]
    assert top == reference.premerge_parts and top > obj.cefm_parts
    calls = []
    original = cefm.segment
    cefm.segment = lambda *a, **k: calls.append(1) or original(*a, **k)
    try:
        for n in range(1, top + 1):
            obj.cefm_parts = n
            labels = part_labels(obj)
            assert len(np.unique(labels)) == n, f"{n} parts asked"
            np.testing.assert_array_equal(labels, reference.at_parts(n, faces=True))
            assert len(obj.data.materials) == n
            assert obj.data["cefm_run"]["parts"] == n
    finally:
        cefm.segment = original
    assert not calls, "the slider segmented again"
    obj.cefm_parts = top + 5  # more than the hierarchy holds: all of its parts
    assert obj.cefm_parts == top and len(np.unique(part_labels(obj))) == top


def test_an_edited_mesh_is_not_recut(data_dir):
    (obj,) = import_file(data_dir / "gltf" / "Duck.glb")
    segment([obj])
    before = part_labels(obj).copy()
    bm = bmesh.new()
    bm.from_mesh(obj.data)
    bm.faces.ensure_lookup_table()
    bmesh.ops.delete(bm, geom=[bm.faces[0]], context='FACES')
    bm.to_mesh(obj.data)
    bm.free()
    assert not blend.hierarchy_is_current(obj.data)
    obj.cefm_parts = 2
    np.testing.assert_array_equal(part_labels(obj), before[1:])


# ------------------------------------------------------------------------------------------
# Separate


def test_separate_gives_one_object_per_part_with_everything_kept(data_dir):
    (obj,) = import_file(data_dir / "gltf" / "Duck.glb")
    name, mesh = obj.name, obj.data
    obj.location = (1.0, 2.0, 3.0)
    obj.rotation_euler = (0.1, 0.2, 0.3)
    bpy.context.view_layer.update()
    world = np.array(obj.matrix_world)
    # Probes: a face attribute holding each polygon's index, a point attribute, a shape key.
    faces = len(mesh.polygons)
    probe = mesh.attributes.new("probe", 'INT', 'FACE')
    probe.data.foreach_set("value", np.arange(faces, dtype=np.int32))
    heat = mesh.attributes.new("heat", 'FLOAT', 'POINT')
    heat.data.foreach_set("value", np.arange(len(mesh.vertices), dtype=np.float32) * 0.5)
    obj.shape_key_add(name="Basis")
    key = obj.shape_key_add(name="Lift")
    for i, p in enumerate(key.data):
        p.co = mesh.vertices[i].co + mesh.vertices[i].normal * 0.25
    uv_name = mesh.uv_layers.active.name
    uv = np.empty(len(mesh.loops) * 2, np.float32)
    mesh.uv_layers.active.data.foreach_get("uv", uv)
    uv = uv.reshape(-1, 2)
    starts = np.empty(faces, np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    own = [m.name for m in mesh.materials]
    segment([obj])
    labels = part_labels(obj)
    assert bpy.ops.object.cefm_separate() == {'FINISHED'}
    assert name not in bpy.data.objects
    parts = sorted((o for o in bpy.data.objects if o.name.startswith(name + ".part")),
                   key=lambda o: int(o.name.rsplit("part", 1)[1]))
    assert [o.name for o in parts] == [f"{name}.part{k}" for k in range(labels.max() + 1)]
    assert sum(len(o.data.polygons) for o in parts) == faces
    for k, o in enumerate(parts):
        m = o.data
        np.testing.assert_allclose(np.array(o.matrix_world), world, atol=1e-6)
        assert [x.name for x in m.materials] == own
        ids = np.empty(len(m.polygons), np.int32)
        m.attributes["probe"].data.foreach_get("value", ids)
        np.testing.assert_array_equal(ids, np.flatnonzero(labels == k))
        np.testing.assert_array_equal(part_labels(o), np.full(len(ids), k))
        # Corners keep their UVs, polygon by polygon.
        part_uv = np.empty(len(m.loops) * 2, np.float32)
        m.uv_layers[uv_name].data.foreach_get("uv", part_uv)
        part_starts = np.empty(len(m.polygons), np.int32)
        m.polygons.foreach_get("loop_start", part_starts)
        for j, f in enumerate(ids[:50]):
            n = mesh.polygons[f].loop_total
            np.testing.assert_array_equal(part_uv.reshape(-1, 2)[part_starts[j]:part_starts[j] + n],
                                          uv[starts[f]:starts[f] + n])
        # Points keep their attribute and their shape key offset.
        h = np.empty(len(m.vertices), np.float32)
        m.attributes["heat"].data.foreach_get("value", h)
        assert np.all(h >= 0) and len(np.unique(h)) == len(m.vertices)
        lift = m.shape_keys.key_blocks["Lift"]
        for i in range(0, len(m.vertices), max(1, len(m.vertices) // 20)):
            offset = np.array(lift.data[i].co) - np.array(m.vertices[i].co)
            assert abs(np.linalg.norm(offset) - 0.25) < 1e-4
        assert "cefm_premerge" not in m


def test_separate_keeps_skinning(data_dir):
    objects = import_file(data_dir / "gltf" / "CesiumMan.glb")
    (obj,) = objects
    groups = [g.name for g in obj.vertex_groups]
    modifiers = [(m.type, m.object.name if getattr(m, "object", None) else None)
                 for m in obj.modifiers]
    parent = obj.parent
    assert groups and parent is not None
    segment([obj])
    bpy.ops.object.cefm_separate()
    parts = [o for o in bpy.data.objects if ".part" in o.name]
    assert len(parts) >= 2
    for o in parts:
        assert [g.name for g in o.vertex_groups] == groups
        assert [(m.type, m.object.name if getattr(m, "object", None) else None)
                for m in o.modifiers] == modifiers
        assert o.parent == parent


# ------------------------------------------------------------------------------------------
# Undo, errors, cancel


def test_undo_restores_the_object(data_dir):
    (obj,) = import_file(data_dir / "gltf" / "Duck.glb")
    name, own = obj.name, [m.name for m in obj.data.materials]
    bpy.ops.ed.undo_push(message="before cefm")
    select_only([obj])
    # As the interface calls it: the operator's own undo step is pushed.
    assert bpy.ops.object.cefm_segment('EXEC_DEFAULT', True) == {'FINISHED'}
    assert len(bpy.data.objects[name].data.materials) > 1
    bpy.ops.ed.undo()
    obj = bpy.data.objects[name]
    assert "cefm_part" not in obj.data.attributes and "cefm_run" not in obj.data
    assert [m.name for m in obj.data.materials] == own
    select_only([obj])
    assert bpy.ops.object.cefm_segment('EXEC_DEFAULT', True) == {'FINISHED'}
    assert bpy.ops.object.cefm_separate('EXEC_DEFAULT', True) == {'FINISHED'}
    assert name not in bpy.data.objects
    bpy.ops.ed.undo()
    assert name in bpy.data.objects and "cefm_part" in bpy.data.objects[name].data.attributes
    assert not [o for o in bpy.data.objects if o.name.startswith(name + ".part")]


def bad_mesh(name, vertices, faces):
    mesh = bpy.data.meshes.new(name)
    mesh.from_pydata(vertices, [], faces)
    obj = bpy.data.objects.new(name, mesh)
    bpy.context.scene.collection.objects.link(obj)
    return obj


@pytest.mark.parametrize("case", ["nan", "no faces"])
def test_a_bad_mesh_is_a_report_not_a_traceback(case):
    if case == "nan":
        obj = bad_mesh("Broken", [(0, 0, 0), (1, 0, 0), (0, 1, 0), (0, 0, 1)],
                       [(0, 1, 2), (0, 2, 3), (0, 3, 1), (1, 3, 2)])
        obj.data.vertices[2].co = (float("nan"), 0.0, 0.0)
        expected = "finite"
    else:
        obj = bad_mesh("Broken", [(0, 0, 0), (1, 0, 0)], [])
        expected = "no faces"
    select_only([obj])
    with pytest.raises(RuntimeError) as error:
        bpy.ops.object.cefm_segment()
    text = str(error.value)
    assert "cefm could not segment Broken: " in text and expected in text, text
    assert text.count("Broken") == 1, text
    assert "Traceback" not in text
    assert "cefm_part" not in obj.data.attributes and len(obj.data.materials) == 0


def test_cancel_stops_the_job_and_changes_nothing():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=7)
    obj = bpy.context.active_object
    V, F, _ = blend.read_arrays(obj.data)
    job = operators._Job(cefm, [(obj.name, V, F)], {"stage": "full", "threads": None})
    job.start()
    time.sleep(0.1)
    job.cancel.set()
    set_at = time.monotonic()
    job.thread.join(10)
    assert not job.thread.is_alive()
    assert time.monotonic() - set_at < 2.0
    assert job.cancelled and not job.results and job.error is None
    assert "cefm_part" not in obj.data.attributes


def test_progress_grows_to_one():
    bpy.ops.mesh.primitive_ico_sphere_add(subdivisions=5)
    obj = bpy.context.active_object
    V, F, _ = blend.read_arrays(obj.data)
    job = operators._Job(cefm, [(obj.name, V, F)] * 2, {"stage": "full", "threads": None})
    seen = []
    job.start()
    while job.thread.is_alive():
        seen.append(job.fraction)
        time.sleep(0.002)
    seen.append(job.fraction)
    assert seen == sorted(seen) and seen[-1] == pytest.approx(1.0)
    assert any(0.0 < f < 1.0 for f in seen)


# ------------------------------------------------------------------------------------------
# The panel, and the add-on installed from its zip


class Layout:
    """Stands in for a panel's layout and records what it shows."""

    def __init__(self, log=None):
        self.log = [] if log is None else log
        self.alert = False

    def label(self, text="", icon='NONE'):
        self.log.append(("label", text))

    def prop(self, data, name, **kw):
        self.log.append(("prop", name, getattr(data, name)))

    def operator(self, idname, **kw):
        self.log.append(("operator", idname))
        return type("Op", (), {})()

    def box(self):
        return Layout(self.log)

    row = column = lambda self, **kw: Layout(self.log)


def draw_panel():
    layout = Layout()
    ui.CEFM_PT_panel.draw(type("Panel", (), {"layout": layout})(), bpy.context)
    return layout.log


def test_the_panel_shows_the_settings_buttons_and_the_last_run(data_dir):
    (obj,) = import_file(data_dir / "gltf" / "Duck.glb")
    select_only([obj])
    log = draw_panel()
    assert ("operator", "object.cefm_segment") in log
    assert ("operator", "object.cefm_separate") in log
    assert {e[1] for e in log if e[0] == "prop"} >= {"parts", "min_parts", "max_parts", "stage",
                                                      "keep_materials"}
    segment([obj])
    log = draw_panel()
    parts = len(np.unique(part_labels(obj)))
    texts = [e[1] for e in log if e[0] == "label"]
    assert f"{obj.name}: {parts} parts" in texts
    assert any(t.startswith("SDF ") and t.endswith(" s, stage full") for t in texts), texts
    assert any(t.endswith(" s") and " triangles in " in t for t in texts), texts
    assert f"Re-cut: 1 to {obj.data['cefm_run']['premerge_parts']} parts" in texts
    assert ("prop", "cefm_parts", parts) in log


INSTALLED = """
import addon_utils, bpy, json, sys
np = __import__("numpy")
bpy.ops.preferences.addon_install(filepath=sys.argv[-1])
addon_utils.enable("cefm_blender", default_set=True)
import cefm_blender
out = {"addon": cefm_blender.__file__}
bpy.ops.mesh.primitive_monkey_add()
try:
    out["result"] = sorted(bpy.ops.object.cefm_segment())
    a = bpy.context.active_object.data.attributes["cefm_part"]
    v = np.empty(len(a.data), np.int32); a.data.foreach_get("value", v)
    out["parts"] = int(len(np.unique(v)))
    import cefm; out["cefm"] = cefm.__file__
except RuntimeError as e:
    out["error"] = str(e)
print("RESULT " + json.dumps(out))
"""


# Makes `import cefm` fail as it does where cefm is not installed (this machine may have it in
# Debian's Python folder, which Blender's Python reads).
BLOCKED = """
import sys
class _NoCefm:
    @staticmethod
    def find_spec(name, path=None, target=None):
        if name == "cefm" or name.startswith("cefm."):
            raise ImportError("No module named 'cefm'")
sys.meta_path.insert(0, _NoCefm)
"""

PANEL = """
texts = []
class Layout:
    alert = False
    def label(self, text="", icon="NONE"): texts.append(text)
    def prop(self, *a, **k): pass
    def operator(self, *a, **k): return type("Op", (), {})()
    def box(self): return self
    def row(self, **k): return self
    column = row
from cefm_blender import ui
ui.CEFM_PT_panel.draw(type("P", (), {"layout": Layout()})(), bpy.context)
out["panel"] = texts
print("RESULT " + json.dumps(out))
"""


def run_blender(script, zip_path, home, env_extra=None):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "CEFM_PYTHONPATH")}
    env["BLENDER_USER_SCRIPTS"] = str(home)
    env.update(env_extra or {})
    run = subprocess.run([bpy.app.binary_path, "-b", "--factory-startup",
                          "--python-exit-code", "1", "--python-expr", script, "--", str(zip_path)],
                         env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    line = [x for x in run.stdout.splitlines() if x.startswith("RESULT ")]
    assert line, run.stdout + run.stderr
    return json.loads(line[-1][len("RESULT "):])


def test_the_installed_zip_works_through_blenders_installer(binary_dir, out_dir):
    prefix = out_dir / "prefix"
    cmake = os.environ.get("CMAKE_COMMAND", "cmake")
    subprocess.run([cmake, "--install", str(binary_dir), "--prefix", str(prefix)], check=True,
                   capture_output=True)
    zip_path = prefix / "share" / "cefm" / "blender" / "cefm_blender.zip"
    assert zip_path.is_file()
    out = run_blender(INSTALLED, zip_path, out_dir / "home")
    assert out["addon"].startswith(str(out_dir / "home")), out
    assert out.get("result") == ["FINISHED"] and out["parts"] >= 2, out
    assert out["cefm"].startswith(str(prefix)), out


def test_without_cefm_the_operator_says_what_to_install(out_dir):
    # The add-on alone, in a zip of the source files: no install prefix to fall back to.
    import zipfile
    source = pathlib.Path(operators.__file__).parent
    zip_path = out_dir / "bare" / "cefm_blender.zip"
    zip_path.parent.mkdir(parents=True, exist_ok=True)
    with zipfile.ZipFile(zip_path, "w") as z:
        for f in sorted(source.glob("*.py")):
            if f.name != "install_paths.py":
                z.write(f, f"cefm_blender/{f.name}")
    out = run_blender(BLOCKED + INSTALLED + PANEL, zip_path, out_dir / "bare-home")
    assert "cefm" not in out, out
    assert "not found by Blender's Python 3." in out.get("error", ""), out
    assert "cefm is not installed for this Blender" in out["panel"], out
    assert any("cmake --install" in line for line in out["panel"]), out

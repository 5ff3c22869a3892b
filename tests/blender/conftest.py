"""Fixtures of the add-on's tests, which run inside Blender (run.py)."""

import os
import pathlib
import shutil
import subprocess
import sys

import numpy as np
import pytest

import bpy

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "python"))  # shapes.py

import cefm  # noqa: E402
import cefm_blender  # noqa: E402


def missing(what):
    if os.environ.get("CI") == "true":
        pytest.fail(f"{what} is missing (CI needs it)", pytrace=False)
    pytest.skip(f"{what} is missing")


@pytest.fixture(scope="session", autouse=True)
def addon():
    cefm_blender.register()
    yield cefm_blender
    cefm_blender.unregister()


@pytest.fixture(autouse=True)
def empty_scene():
    """Every test starts from an empty scene with nothing selected."""
    for collection in (bpy.data.objects, bpy.data.meshes, bpy.data.materials,
                       bpy.data.armatures, bpy.data.images):
        for item in list(collection):
            collection.remove(item)
    yield


@pytest.fixture(scope="session")
def data_dir():
    d = pathlib.Path(os.environ.get("CEFM_DATA_DIR", HERE.parents[2] / "shared" / "data"))
    if not (d / "psb" / "off").is_dir():
        missing(f"the test data folder {d}")
    return d


@pytest.fixture(scope="session")
def binary_dir():
    d = os.environ.get("CEFM_BINARY_DIR")
    if not d or not (pathlib.Path(d) / "CMakeCache.txt").exists():
        missing("CEFM_BINARY_DIR (the build folder)")
    return pathlib.Path(d)


@pytest.fixture(scope="session")
def cefm_cli():
    p = os.environ.get("CEFM_CLI")
    if not p or not os.access(p, os.X_OK):
        missing("CEFM_CLI (the cefm command line)")
    return p


@pytest.fixture(scope="session")
def out_dir():
    d = pathlib.Path(os.environ.get("CEFM_BLENDER_OUT", "/tmp/cefm-blender-tests"))
    shutil.rmtree(d, ignore_errors=True)
    d.mkdir(parents=True)
    return d


@pytest.fixture(scope="session")
def cli(cefm_cli):
    """cli(path): the labels `cefm segment path -o x.seg` gives, one per input face."""
    def run(path, *args):
        seg = pathlib.Path(str(path) + ".cli.seg")
        subprocess.run([cefm_cli, "segment", str(path), "-o", str(seg), *args],
                       check=True, capture_output=True)
        return cefm.read_labels(seg)
    return run


def part_labels(obj):
    a = obj.data.attributes.get("cefm_part")
    assert a is not None and a.domain == 'FACE' and a.data_type == 'INT'
    out = np.empty(len(obj.data.polygons), np.int32)
    a.data.foreach_get("value", out)
    return out


def select_only(objects):
    for o in bpy.context.view_layer.objects:
        o.select_set(False)
    for o in objects:
        o.select_set(True)
    bpy.context.view_layer.objects.active = objects[0]


def import_file(path):
    """Imports an OBJ, PLY, STL or GLB as Blender's own importers do; returns the new mesh
    objects. OBJ and STL keep the file's axes (forward Y, up Z) so that coordinates stay the
    file's; STL also its scale (1, no scene unit) and no facet normals."""
    before = set(bpy.data.objects)
    ext = pathlib.Path(path).suffix.lower()
    if ext == ".obj":
        bpy.ops.wm.obj_import(filepath=str(path), forward_axis='Y', up_axis='Z')
    elif ext == ".ply":
        bpy.ops.import_mesh.ply(filepath=str(path))
    elif ext == ".stl":
        bpy.ops.import_mesh.stl(filepath=str(path), axis_forward='Y', axis_up='Z',
                                global_scale=1.0, use_scene_unit=False, use_facet_normal=False)
    else:
        bpy.ops.import_scene.gltf(filepath=str(path))
    return sorted((o for o in bpy.data.objects if o not in before and o.type == 'MESH'),
                  key=lambda o: o.name)

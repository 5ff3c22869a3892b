"""The Blender add-on's label arithmetic (cefm_blender/labels.py), outside Blender: polygon
fans, the per-polygon majority and the re-cut of the merge hierarchy must give exactly what
cefm gives for the same polygons read from a file (`cefm segment -o x.seg`, at_parts)."""

import ast
import pathlib

import numpy as np
import pytest

import cefm
import shapes
from cefm_blender import labels as lab

SOURCE = pathlib.Path(__file__).resolve().parents[2]


def blender_arrays(polygons):
    """The loops of the polygons as Blender stores them."""
    loops = np.array([v for p in polygons for v in p], np.int32)
    totals = np.array([len(p) for p in polygons], np.int32)
    starts = np.concatenate([[0], np.cumsum(totals)[:-1]]).astype(np.int32)
    return loops, starts, totals


def test_fans_are_the_readers_triangulation(tmp_path):
    V, polygons = shapes.quad_dumbbell(12, 8)
    shapes.write_obj(tmp_path / "q.obj", V, polygons)
    W, G = cefm.read_mesh(tmp_path / "q.obj")
    F, triangle_face = lab.fan_triangles(*blender_arrays(polygons))
    np.testing.assert_array_equal(F, G)
    np.testing.assert_array_equal(W, V.astype(np.float64))
    # Quads give two triangles, the end polygons of 8 corners six each.
    assert np.bincount(triangle_face).tolist() == [6] + [2] * (11 * 8) + [6]


def test_degenerate_polygons_give_no_triangles():
    F, triangle_face = lab.fan_triangles(*blender_arrays([[0, 1], [0, 1, 2], [3]]))
    assert F.tolist() == [[0, 1, 2]] and triangle_face.tolist() == [1]
    assert lab.face_labels([], [], 3).tolist() == [0, 0, 0]


def test_majority_takes_the_most_then_the_smallest_label():
    #               face 0: 2 of 5, 1 of 5 -> 5 ; face 1: tie 3/7 -> 3 ; face 2: one 9
    labels = np.array([5, 2, 5, 7, 3, 9])
    faces = np.array([0, 0, 0, 1, 1, 2])
    assert lab.face_labels(labels, faces, 4).tolist() == [5, 3, 9, 0]


@pytest.mark.parametrize("fmt", ["obj", "ply"])
def test_labels_and_every_cut_equal_cefms_on_polygons(tmp_path, fmt):
    V, polygons = shapes.quad_dumbbell()
    path = tmp_path / f"q.{fmt}"
    (shapes.write_obj if fmt == "obj" else shapes.write_ply)(path, V, polygons)
    s = cefm.segment_file(path, [tmp_path / "q.seg"])
    F, triangle_face = lab.fan_triangles(*blender_arrays(polygons))
    mine = cefm.segment(V, F)
    np.testing.assert_array_equal(mine.labels, s.labels)
    cli = cefm.read_labels(tmp_path / "q.seg", len(polygons))
    np.testing.assert_array_equal(lab.face_labels(mine.labels, triangle_face, len(polygons)), cli)
    merges = [(m["a"], m["b"], m["parts"]) for m in s.merges]
    assert s.premerge_parts >= 3  # bulbs and neck
    for n in range(1, s.premerge_parts + 2):
        t = lab.labels_at(s.premerge_labels, merges, n)
        np.testing.assert_array_equal(t, s.at_parts(n), err_msg=f"{n} parts")
        np.testing.assert_array_equal(lab.face_labels(t, triangle_face, len(polygons)),
                                      s.at_parts(n, faces=True), err_msg=f"{n} parts, faces")
        assert len(np.unique(t)) == min(n, s.premerge_parts)


def test_cuts_of_psb_models_equal_at_parts(data):
    for model in (1, 102, 322):
        V, F = cefm.read_mesh(data(f"psb/off/{model}.off"))
        s = cefm.segment(V, F)
        merges = [(m["a"], m["b"], m["parts"]) for m in s.merges]
        for n in range(1, s.premerge_parts + 1):
            np.testing.assert_array_equal(lab.labels_at(s.premerge_labels, merges, n),
                                          s.at_parts(n), err_msg=f"model {model}, {n} parts")


def test_srgb_to_linear_follows_the_standard():
    # IEC 61966-2-1: 0 and 255 are the ends, 10/255 lies on the linear piece, 128 -> 0.2158.
    out = lab.srgb_to_linear([[0, 10, 255], [128, 128, 128]])
    np.testing.assert_allclose(out, [[0.0, 10 / 255 / 12.92, 1.0], [0.21586] * 3], atol=1e-5)


def test_the_add_ons_version_is_cefms():
    tree = ast.parse((SOURCE / "python" / "cefm_blender" / "__init__.py").read_text())
    info = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                and getattr(n.targets[0], "id", "") == "bl_info")
    assert ".".join(map(str, info["version"])) == cefm.__version__
    assert info["blender"] == (3, 4, 0)

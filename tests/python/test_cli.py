"""The package against the `cefm` command line on real meshes: the same labels, the same
records and the same files, through arrays (read_mesh + segment) and through files
(segment_file). The command line is another path to the same library, so it is used only
for equality; the labels' own properties are checked as well."""

import json
import pathlib
import struct

import numpy as np
import pytest

import cefm

MESHES = ["psb/off/1.off", "psb/off/61.off", "psb/off/224.off", "gltf/Duck.glb"]


def check_labels(labels, parts, triangles):
    """Labels run 0..parts-1, each used, in order of first appearance."""
    assert labels.dtype == np.int32 and labels.shape == (triangles,)
    assert labels.min() == 0 and labels.max() == parts - 1
    _, first = np.unique(labels, return_index=True)
    assert np.all(np.diff(first) > 0), "labels are not numbered by first appearance"


@pytest.mark.parametrize("relative", MESHES)
def test_labels_equal_the_cli(relative, data, cli, tmp_path):
    mesh = data(relative)
    cli("segment", mesh, "-o", tmp_path / "cli.seg")
    expected = np.loadtxt(tmp_path / "cli.seg", dtype=np.int32)

    V, F = cefm.read_mesh(mesh)
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3
    assert F.dtype == np.int32 and F.ndim == 2 and F.shape[1] == 3
    assert F.min() >= 0 and F.max() < len(V)
    s = cefm.segment(V, F)
    np.testing.assert_array_equal(s.labels, expected)
    check_labels(s.labels, s.parts, len(F))
    assert s.parts == len(np.unique(expected))
    assert sum(p["faces"] for p in s.part_info) <= len(F)
    assert len(s.part_info) == s.parts

    f = cefm.segment_file(mesh)
    np.testing.assert_array_equal(f.labels, expected)
    np.testing.assert_array_equal(f.face_labels, expected)


@pytest.mark.parametrize("relative", ["psb/off/1.off", "gltf/Duck.glb"])
def test_record_equals_the_cli(relative, data, cli, tmp_path):
    mesh = data(relative)
    expected = json.loads(cli("segment", mesh, "--json").stdout)
    s = cefm.segment_file(mesh)
    record = json.loads(s.to_json())
    for r in (record, expected):
        assert set(r["seconds"]) == {"total", "topology", "sdf", "gmm", "graph_cut", "parts",
                                     "heuristic"}
        r.pop("seconds")
    assert record == expected
    assert record["parts"] == s.parts and record["faces"] == s.faces
    assert [p["faces"] for p in record["part_list"]] == [p["faces"] for p in s.part_info]
    assert s.to_json(indent=None).count("\n") == 0


def test_outputs_equal_the_cli(data, cli, tmp_path):
    mesh = data("psb/off/61.off")
    cli("segment", mesh, "-o", tmp_path / "cli.seg", "-o", tmp_path / "cli.ply",
        "-o", tmp_path / "cli.obj")
    cefm.segment_file(mesh, [tmp_path / "py.seg", tmp_path / "py.ply", str(tmp_path / "py.obj")])
    for ext in ("seg", "ply"):
        assert (tmp_path / f"py.{ext}").read_bytes() == (tmp_path / f"cli.{ext}").read_bytes()
    obj = (tmp_path / "py.obj").read_text().replace("py.mtl", "cli.mtl")
    assert obj == (tmp_path / "cli.obj").read_text()
    assert (tmp_path / "py.mtl").read_bytes() == (tmp_path / "cli.mtl").read_bytes()


def test_glb_output_keeps_the_scene(data, cli, tmp_path):
    mesh = data("gltf/Duck.glb")
    cli("segment", mesh, "-o", tmp_path / "cli.glb")
    s = cefm.segment_file(mesh, tmp_path / "py.glb")
    assert (tmp_path / "py.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    cefm.write(tmp_path / "again.glb", s)
    assert (tmp_path / "again.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    # From arrays there is no scene to keep: the mesh becomes one node, its labels readable.
    V, F = cefm.read_mesh(mesh)
    cefm.write(tmp_path / "arrays.glb", V, F, s.labels)
    V2, F2 = cefm.read_mesh(tmp_path / "arrays.glb")
    assert len(F2) == len(F)


def glb_json(path):
    """The JSON chunk of a GLB file."""
    data = pathlib.Path(path).read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + length])


def test_node_per_part_equals_the_cli(data, cli, tmp_path):
    mesh = data("gltf/CesiumMan.glb")
    cli("segment", mesh, "-o", tmp_path / "cli.glb", "--node-per-part")
    s = cefm.segment_file(mesh, tmp_path / "py.glb", node_per_part=True)
    assert (tmp_path / "py.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    cefm.write(tmp_path / "again.glb", s, node_per_part=True)
    assert (tmp_path / "again.glb").read_bytes() == (tmp_path / "cli.glb").read_bytes()
    # The one skinned node keeps its name and gets a skinned child per part.
    doc = glb_json(tmp_path / "py.glb")
    source = glb_json(mesh)
    (node,) = [i for i, n in enumerate(source["nodes"]) if "mesh" in n]
    name = source["nodes"][node]["name"]
    out = doc["nodes"][node]
    assert out["name"] == name and "mesh" not in out and "skin" not in out
    parts = [doc["nodes"][c] for c in out["children"][len(source["nodes"][node].get("children", [])):]]
    assert [p["name"] for p in parts] == [f"{name}.part{n}" for n in np.unique(s.labels)]
    assert all(p["skin"] == source["nodes"][node]["skin"] for p in parts)
    V, F = cefm.read_mesh(tmp_path / "py.glb")
    assert len(F) == len(s.labels)
    # From arrays: one root named after the mesh, a child per part.
    V, F = cefm.read_mesh(mesh)
    cefm.write(tmp_path / "arrays.glb", V, F, s.labels, node_per_part=True)
    doc = glb_json(tmp_path / "arrays.glb")
    assert doc["scenes"][0]["nodes"] == [0] and doc["nodes"][0]["name"] == "mesh"
    assert sorted(doc["nodes"][c]["name"] for c in doc["nodes"][0]["children"]) == sorted(
        f"mesh.part{n}" for n in np.unique(s.labels))
    # batch: the same file as segment.
    records = cefm.batch(mesh, tmp_path / "batch", formats=["glb"], node_per_part=True)
    assert records[0]["status"] == "ok"
    assert pathlib.Path(records[0]["outputs"][0]).read_bytes() == (tmp_path / "cli.glb").read_bytes()


def test_polygons_keep_the_file_face_order(bad_inputs, cli, tmp_path):
    mesh = bad_inputs / "cube_quads.off"
    cli("segment", mesh, "-o", tmp_path / "cli.seg")
    expected = np.loadtxt(tmp_path / "cli.seg", dtype=np.int32, ndmin=1)
    s = cefm.segment_file(mesh)
    V, F = cefm.read_mesh(mesh)
    assert len(F) == 12 and s.faces == 6 and len(expected) == 6
    np.testing.assert_array_equal(s.face_labels, expected)
    assert s.labels.shape == (12,)
    np.testing.assert_array_equal(cefm.segment(V, F).labels, s.labels)


def test_evaluate_equals_the_cli(data, cli, tmp_path):
    mesh = data("psb/off/1.off")
    refs = [data(f"psb/seg/1/1_{i}.seg") for i in range(3)]
    s = cefm.segment_file(mesh, tmp_path / "s.seg")
    args = ["eval", "--mesh", mesh, "--seg", tmp_path / "s.seg", "--json"]
    for r in refs:
        args += ["--ref", r]
    expected = json.loads(cli(*args).stdout)
    got = cefm.evaluate(s, [cefm.read_labels(r) for r in refs])
    assert got["mean"] == expected["mean"]
    for g, e in zip(got["references"], expected["references"], strict=True):
        e.pop("ref")
        assert g == e
    V, F = s.mesh
    assert cefm.evaluate(s.labels, [cefm.read_labels(r) for r in refs], mesh=(V, F)) == got


def test_default_params_equal_the_cli(cli):
    expected = json.loads(cli("segment", "--print-params").stdout)
    flat = cefm.default_params()
    assert list(flat) == cefm.param_names()
    assert {f"{stage}.{k}": v for stage, d in expected.items() for k, v in d.items()} == flat

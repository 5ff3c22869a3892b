"""Every failure as the Python exception of its kind, with the library's message."""

import errno
import os

import numpy as np
import pytest

import cefm
from cefm import _cefm
import shapes


@pytest.fixture(scope="module")
def sphere():
    return shapes.icosphere(2)


# Error kinds in cefm::Error::Kind's order.
INVALID_INPUT, IO, USAGE, INTERNAL, CANCELLED = range(5)


@pytest.mark.parametrize("V_shape, F_shape, message", [
    ((10, 2), (4, 3), "positions must be an n x 3 array, not 10 x 2"),
    ((10, 3), (4, 4), "triangles must be an n x 3 array, not 4 x 4"),
    ((30,), (4, 3), "positions must be an n x 3 array, not a 1-dimensional one"),
    ((10, 3), (2, 2, 3), "triangles must be an n x 3 array, not a 3-dimensional one"),
])
def test_bad_shapes(V_shape, F_shape, message):
    V, F = np.zeros(V_shape), np.zeros(F_shape, np.int32)
    for f in (cefm.segment, cefm.sdf, cefm.inspect):
        with pytest.raises(ValueError, match=message):
            f(V, F)


@pytest.mark.parametrize("bad, message", [
    (-1, r"mesh: triangle 5 has vertex index -1 outside \[0, 162\)"),
    (162, r"mesh: triangle 5 has vertex index 162 outside \[0, 162\)"),
])
def test_indices_out_of_range(sphere, bad, message):
    V, F = sphere
    F = F.astype(np.int64)
    F[5, 1] = bad
    with pytest.raises(ValueError, match=message):
        cefm.segment(V, F)


def test_huge_unsigned_index(sphere):
    V, F = sphere
    F = F.astype(np.uint64)
    F[0, 0] = np.iinfo(np.uint64).max
    with pytest.raises(ValueError, match="triangle 0 has vertex index"):
        cefm.segment(V, F)


@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf])
def test_non_finite_coordinates(sphere, value):
    V, F = sphere
    V = V.copy()
    V[7, 2] = value
    with pytest.raises(ValueError, match="vertex 7 has a non-finite coordinate"):
        cefm.segment(V, F, name="ball")
    with pytest.raises(ValueError, match="ball"):
        cefm.segment(V.astype(np.float32), F, name="ball")


def test_element_types(sphere):
    V, F = sphere
    with pytest.raises(ValueError, match="triangles must be integers"):
        cefm.segment(V, F.astype(np.float64))
    with pytest.raises(ValueError, match="triangles must be integers"):
        cefm.segment(V, F.astype(bool))
    with pytest.raises(ValueError, match="positions must be floating-point"):
        cefm.segment(V.astype(str), F)
    with pytest.raises(ValueError, match="positions must be floating-point"):
        cefm.segment(V.astype(complex), F)


def test_no_triangles():
    with pytest.raises(ValueError, match="has no faces"):
        cefm.segment(np.zeros((0, 3)), np.zeros((0, 3), np.int32))


def test_missing_file(tmp_path):
    path = tmp_path / "nothing.off"
    for call in (lambda: cefm.read_mesh(path), lambda: cefm.segment_file(path),
                 lambda: cefm.read_labels(tmp_path / "nothing.seg")):
        with pytest.raises(FileNotFoundError) as e:
            call()
        assert str(e.value).startswith(str(tmp_path / "nothing."))
        assert e.value.errno == errno.ENOENT


def test_unreadable_file(tmp_path):
    folder = tmp_path / "a_folder.off"  # exists, but is no file to read
    folder.mkdir()
    with pytest.raises(OSError) as e:
        cefm.read_mesh(folder)
    assert not isinstance(e.value, FileNotFoundError)
    assert "a_folder.off" in str(e.value)


@pytest.mark.parametrize("name", ["four_d.off", "face_missing_indices.off", "glb_bad_magic.glb",
                                  "gltf_not_json.gltf", "count_negative.off"])
def test_malformed_file(bad_inputs, name):
    with pytest.raises(ValueError, match=name):
        cefm.read_mesh(bad_inputs / name)
    with pytest.raises(ValueError, match=name):
        cefm.segment_file(bad_inputs / name)


def test_bad_parameters(sphere):
    V, F = sphere
    with pytest.raises(ValueError, match="sdf.no_such"):
        cefm.segment(V, F, params={"sdf.no_such": 1})
    with pytest.raises(ValueError, match="sdf.rays"):
        cefm.segment(V, F, params={"sdf.rays": 1.5})
    with pytest.raises(ValueError, match="merge.enabled"):
        cefm.segment(V, F, params={"merge": {"enabled": "yes"}})
    with pytest.raises(ValueError, match="graph_cut.lambda"):
        cefm.segment(V, F, params={"graph_cut.lambda": float("nan")})
    with pytest.raises(TypeError):
        cefm.segment(V, F, params=[("sdf.rays", 3)])
    for clusters in (0, 17, -1, "3", 2.0, True):
        with pytest.raises(ValueError, match="clusters"):
            cefm.segment(V, F, clusters=clusters)
    with pytest.raises(ValueError, match="stage"):
        cefm.segment(V, F, stage="half")
    with pytest.raises(ValueError, match="threads"):
        cefm.segment(V, F, threads=-2)
    with pytest.raises(TypeError, match="progress"):
        cefm.segment(V, F, progress=42)


def test_write_errors(sphere, tmp_path):
    V, F = sphere
    labels = np.zeros(len(F), np.int32)
    with pytest.raises(ValueError, match="unknown output format"):
        cefm.write(tmp_path / "x.stl", V, F, labels)
    with pytest.raises(ValueError, match="needs a Segmentation"):
        cefm.write(tmp_path / "x.json", V, F, labels)
    with pytest.raises(ValueError, match="319 labels for the 320 triangles"):
        cefm.write(tmp_path / "x.ply", V, F, labels[1:])
    with pytest.raises(ValueError, match="negative label -1"):
        cefm.write(tmp_path / "x.seg", V, F, labels - 1)
    with pytest.raises(FileNotFoundError, match="x.seg"):
        cefm.write(tmp_path / "no" / "x.seg", V, F, labels)
    (tmp_path / "taken.seg").mkdir()
    with pytest.raises(OSError) as e:
        cefm.write(tmp_path / "taken.seg", V, F, labels)
    assert not isinstance(e.value, FileNotFoundError)
    with pytest.raises(TypeError):
        cefm.write(tmp_path / "x.seg", V, F)
    assert os.listdir(tmp_path) == ["taken.seg"], "a failed write left a file"


def test_segment_file_checks_outputs_first(tmp_path, bad_inputs):
    mesh = bad_inputs / "cube_quads.off"
    with pytest.raises(ValueError, match="unknown output format"):
        cefm.segment_file(mesh, tmp_path / "x.stl")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        cefm.segment_file(mesh, tmp_path / "no" / "x.seg")


def test_primitive_and_node_per_part_exclude_each_other(sphere, tmp_path):
    V, F = sphere
    labels = np.zeros(len(F), np.int32)
    both = {"primitive_per_part": True, "node_per_part": True}
    with pytest.raises(ValueError, match="exclude each other"):
        cefm.write(tmp_path / "x.glb", V, F, labels, **both)
    # Before reading, segmenting or making out_dir.
    with pytest.raises(ValueError, match="exclude each other"):
        cefm.segment_file(tmp_path / "missing.off", tmp_path / "x.glb", **both)
    with pytest.raises(ValueError, match="exclude each other"):
        cefm.batch([tmp_path / "missing.off"], tmp_path / "out", formats=["glb"], **both)
    assert os.listdir(tmp_path) == []


def test_evaluate_errors(sphere):
    V, F = sphere
    labels = np.zeros(len(F), np.int32)
    with pytest.raises(ValueError, match="need the mesh"):
        cefm.evaluate(labels, [labels])
    with pytest.raises(ValueError, match="no reference"):
        cefm.evaluate(labels, [], mesh=(V, F))
    with pytest.raises(ValueError, match="319 labels for 320 triangles"):
        cefm.evaluate(labels[1:], [labels], mesh=(V, F))
    with pytest.raises(ValueError, match="a reference has 10 labels"):
        cefm.evaluate(labels, [labels[:10]], mesh=(V, F))
    with pytest.raises(ValueError, match="outside int32"):
        cefm.evaluate(labels.astype(np.int64) + 2**40, [labels], mesh=(V, F))
    with pytest.raises(ValueError, match="mesh must be"):
        cefm.evaluate(labels, [labels], mesh=V)
    s = cefm.segment(V, F)
    with pytest.raises(ValueError, match="only with a label array"):
        cefm.evaluate(s, [labels], mesh=(V, F))


def test_batch_errors(tmp_path, bad_inputs):
    mesh = bad_inputs / "cube_quads.off"
    with pytest.raises(ValueError, match="unknown format"):
        cefm.batch([mesh], tmp_path, formats=["stl"])
    with pytest.raises(ValueError, match="shard"):
        cefm.batch([mesh], tmp_path, shard=(2, 2))
    with pytest.raises(FileNotFoundError, match="manifest"):
        cefm.batch([], tmp_path, manifest=tmp_path / "list.txt")
    with pytest.raises(ValueError, match="no input meshes"):
        cefm.batch([], tmp_path)
    with pytest.raises(ValueError, match="max_in_flight"):
        cefm.batch([mesh], tmp_path, max_in_flight=0)


@pytest.mark.parametrize("kind, exception", [
    (INVALID_INPUT, ValueError), (USAGE, ValueError), (IO, OSError),
    (INTERNAL, RuntimeError), (CANCELLED, KeyboardInterrupt),
])
def test_every_error_kind(kind, exception):
    with pytest.raises(exception, match="^the message$") as e:
        _cefm._raise_error(kind, "the message", "", False)
    if kind == IO:
        assert not isinstance(e.value, FileNotFoundError)


def test_io_errors_tell_missing_from_unreadable(tmp_path):
    with pytest.raises(FileNotFoundError):
        _cefm._raise_error(IO, "m", str(tmp_path / "absent.off"), False)
    with pytest.raises(OSError) as e:
        _cefm._raise_error(IO, "m", str(tmp_path), False)
    assert not isinstance(e.value, FileNotFoundError)
    with pytest.raises(FileNotFoundError):  # an output whose folder is missing
        _cefm._raise_error(IO, "m", str(tmp_path / "absent" / "x.seg"), True)
    with pytest.raises(OSError) as e:  # an output in a folder that exists
        _cefm._raise_error(IO, "m", str(tmp_path / "x.seg"), True)
    assert not isinstance(e.value, FileNotFoundError)
    with pytest.raises(ValueError):  # other kinds keep their exception
        _cefm._raise_error(INVALID_INPUT, "m", str(tmp_path / "absent.off"), False)


def test_a_failing_progress_callback_stops_the_call(sphere):
    V, F = sphere
    steps = []

    def progress(step, fraction):
        steps.append(step)
        raise ZeroDivisionError("stop here")

    with pytest.raises(ZeroDivisionError, match="stop here"):
        cefm.segment(V, F, progress=progress)
    assert steps == ["prepare"], "callbacks went on after one raised"

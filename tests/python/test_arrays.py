"""Arrays as people have them: every element type and memory layout gives exactly what the
float64 / int32 C-ordered arrays of the same values give, and the binding reads the caller's
memory in place."""

import tracemalloc

import numpy as np
import pytest

import cefm
import shapes

SDF = {"sdf.rays": 8}  # fewer rays: the SDF values still depend on every coordinate bit


@pytest.fixture(scope="module")
def spheres():
    return shapes.two_spheres(level=3)


@pytest.fixture(scope="module")
def small():
    """At most 127 vertices, so that int8 holds every index."""
    V, F = shapes.concatenate(shapes.icosphere(1), shapes.icosphere(1, 0.5, (2.0, 0.3, 0.0)))
    assert len(V) <= 127
    return V, F


def outcome(V, F):
    """What must not change: labels, part count and the raw SDF, bit for bit."""
    s = cefm.segment(V, F, params=SDF)
    return s.labels, s.parts, s.sdf_raw


def assert_same(a, b):
    np.testing.assert_array_equal(a[0], b[0])
    assert a[1] == b[1]
    np.testing.assert_array_equal(a[2], b[2])


def test_reference_run_is_meaningful(spheres):
    V, F = spheres
    labels, parts, raw = outcome(V, F)
    assert parts == 2, "two separate spheres are two parts"
    np.testing.assert_array_equal(labels, np.repeat([0, 1], len(F) // 2))
    # The SDF of a sphere is a fraction of its diameter, the same everywhere on it.
    big, little = raw[: len(F) // 2], raw[len(F) // 2:]
    assert 1.0 < big.mean() < 2.0 and 0.6 < little.mean() < 1.2
    np.testing.assert_allclose(little.mean() / big.mean(), 0.6, rtol=0.02)


@pytest.mark.parametrize("dtype", [np.float32, np.float16, np.longdouble])
def test_position_types(spheres, dtype):
    V, F = spheres
    Vt = V.astype(dtype)
    assert_same(outcome(Vt, F), outcome(Vt.astype(np.float64), F))
    if dtype == np.float32:  # values that float32 rounds differ from the float64 run
        assert not np.array_equal(Vt.astype(np.float64), V)


def test_integer_positions_are_converted(small):
    V, F = small
    Vi = np.round(V * 100).astype(np.int64)
    assert_same(outcome(Vi, F), outcome(Vi.astype(np.float64), F))


@pytest.mark.parametrize("dtype", [np.int16, np.int32, np.int64, np.uint16, np.uint32, np.uint64,
                                   np.intc, np.longlong, np.uintp])
def test_index_types(spheres, dtype):
    V, F = spheres
    assert_same(outcome(V, F.astype(dtype)), outcome(V, F))


@pytest.mark.parametrize("dtype", [np.int8, np.uint8])
def test_byte_indices(small, dtype):
    V, F = small
    assert_same(outcome(V, F.astype(dtype)), outcome(V, F))


def test_byte_order(spheres):
    V, F = spheres
    assert_same(outcome(V.astype(">f8"), F.astype(">i4")), outcome(V, F))


def test_layouts(spheres):
    V, F = spheres
    expected = outcome(V, F)
    # Fortran order (numpy's order="F", Eigen's default).
    assert_same(outcome(np.asfortranarray(V), np.asfortranarray(F)), expected)
    # Every other row and column of larger arrays.
    wide_v = np.zeros((2 * len(V), 6))
    wide_v[::2, ::2] = V
    wide_f = np.zeros((2 * len(F), 5), np.int64)
    wide_f[::2, 1:4] = F
    assert not wide_v[::2, ::2].flags.contiguous
    assert_same(outcome(wide_v[::2, ::2], wide_f[::2, 1:4]), expected)
    # Negative strides: the reversed view of reversed copies holds the same values.
    rv, rf = V[::-1, ::-1].copy()[::-1, ::-1], F[::-1, ::-1].copy()[::-1, ::-1]
    assert rv.strides[0] < 0 and rf.strides[1] < 0
    assert_same(outcome(rv, rf), expected)
    # Transposed storage: the columns of a 3 x n array.
    assert_same(outcome(np.ascontiguousarray(V.T).T, np.ascontiguousarray(F.T).T), expected)
    # Nested lists.
    assert_same(outcome(V.tolist(), F.tolist()), expected)


def test_every_function_takes_every_layout(spheres, tmp_path):
    V, F = spheres
    Vf, Ff = np.asfortranarray(V.astype(np.float32)), np.asfortranarray(F.astype(np.uint16))
    V64 = Vf.astype(np.float64)
    np.testing.assert_array_equal(cefm.sdf(Vf, Ff, params=SDF).raw,
                                  cefm.sdf(V64, F, params=SDF).raw)
    assert cefm.inspect(Vf, Ff) == cefm.inspect(V64, F)
    labels = np.repeat([0, 1], len(F) // 2)
    cefm.write(tmp_path / "a.seg", Vf, Ff, labels.astype(np.uint8))
    np.testing.assert_array_equal(cefm.read_labels(tmp_path / "a.seg"), labels)
    scores = cefm.evaluate(labels.astype(np.int64), labels[::2].repeat(2), mesh=(Vf, Ff))
    assert scores["mean"]["ri"] == pytest.approx(0.0, abs=1e-12)


def test_read_mesh_arrays_are_the_files(bad_inputs):
    path = bad_inputs / "cube_quads.off"
    lines = path.read_text().split("\n")
    nv, nf, _ = map(int, lines[1].split())
    expected_v = np.array([list(map(float, l.split())) for l in lines[2:2 + nv]])
    quads = [list(map(int, l.split()))[1:] for l in lines[2 + nv:2 + nv + nf]]
    # A polygon (a, b, c, d) is the fan (a, b, c), (a, c, d), in the file's face order.
    expected_f = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))])
    V, F = cefm.read_mesh(path)
    assert V.flags.c_contiguous and V.flags.writeable and V.dtype == np.float64
    assert F.flags.c_contiguous and F.flags.writeable and F.dtype == np.int32
    np.testing.assert_array_equal(V, expected_v)
    np.testing.assert_array_equal(F, expected_f)
    info = cefm.inspect(V, F)
    assert info["closed"] and info["manifold"] and info["surface_area"] == pytest.approx(6.0)


def test_the_binding_reads_arrays_in_place():
    """A large strided float32 array reaches the library without a converted copy: Python's
    allocations during the call (numpy's are traced) stay far below the array's size."""
    V, F = shapes.icosphere(6)
    Vs = np.zeros((len(V), 9), np.float32)
    Vs[:, 3:6] = V
    view = Vs[:, 3:6]
    Ff = np.asfortranarray(F.astype(np.uint32))
    assert not view.flags.contiguous
    cefm.inspect(view, Ff)  # warm up
    tracemalloc.start()
    try:
        info = cefm.inspect(view, Ff)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert info["triangles"] == len(F)
    assert peak < min(view.nbytes, Ff.nbytes) / 10, f"{peak} bytes allocated"

"""STL through the package: read_mesh of an STL (binary and ASCII, written here) equals
read_mesh of the OFF of the same mesh, segment_file gives it the OFF's labels, batch and
collect_inputs find .stl files in folders, and bad or unknown files raise what they should."""

import numpy as np
import pytest

import cefm
import shapes


def write_off(path, V, F):
    lines = ["OFF", f"{len(V)} {len(F)} 0"]
    lines += ["%r %r %r" % tuple(float(c) for c in v) for v in V]
    lines += ["3 %d %d %d" % tuple(int(i) for i in t) for t in F]
    path.write_text("\n".join(lines) + "\n")


@pytest.fixture(scope="module")
def dumbbell():
    """The dumbbell (three parts), float32 values, its vertices in order of first use, so
    that its OFF lists them as an STL reader that welds by position numbers them."""
    V, F = shapes.dumbbell(rings=60, around=24)
    return shapes.first_appearance(V.astype(np.float32).astype(np.float64), F)


@pytest.mark.parametrize("ascii", [False, True], ids=["binary", "ascii"])
def test_read_mesh_of_stl_equals_read_mesh_of_its_off(tmp_path, dumbbell, ascii):
    V, F = dumbbell
    write_off(tmp_path / "d.off", V, F)
    shapes.write_stl(tmp_path / "d.stl", V, F, ascii=ascii)
    if not ascii:
        assert (tmp_path / "d.stl").stat().st_size == 84 + 50 * len(F)
    Vo, Fo = cefm.read_mesh(tmp_path / "d.off")
    Vs, Fs = cefm.read_mesh(tmp_path / "d.stl")
    assert Vs.dtype == np.float64 and Fs.dtype == np.int32
    np.testing.assert_array_equal(Vo, V)
    np.testing.assert_array_equal(Vs, Vo)
    np.testing.assert_array_equal(Fs, Fo)


def test_segment_file_of_stl_gives_the_offs_labels(tmp_path, dumbbell, cli):
    V, F = dumbbell
    write_off(tmp_path / "d.off", V, F)
    shapes.write_stl(tmp_path / "d.STL", V, F, header=b"solid dumbbell (binary)")
    off = cefm.segment_file(tmp_path / "d.off")
    s = cefm.segment_file(tmp_path / "d.STL", tmp_path / "d.seg")
    assert s.parts >= 3, "the dumbbell's parts are not found: a weak comparison"
    np.testing.assert_array_equal(s.labels, off.labels)
    np.testing.assert_array_equal(s.face_labels, off.labels)
    assert s.faces == s.triangles == len(F)
    np.testing.assert_array_equal(cefm.read_labels(tmp_path / "d.seg"), off.labels)
    cli("segment", tmp_path / "d.STL", "-o", tmp_path / "cli.seg")
    assert (tmp_path / "cli.seg").read_bytes() == (tmp_path / "d.seg").read_bytes()


def test_batch_over_a_folder_takes_stl(tmp_path):
    V, F = shapes.icosphere(1)
    V = V.astype(np.float32)
    folder = tmp_path / "in"
    (folder / "deep").mkdir(parents=True)
    shapes.write_stl(folder / "a.stl", V, F)
    shapes.write_stl(folder / "deep" / "b.StL", V, F, ascii=True)
    write_off(folder / "c.off", V, F)
    (folder / "readme.txt").write_text("not a mesh\n")
    expected = sorted(str(p) for p in (folder / "a.stl", folder / "deep" / "b.StL",
                                       folder / "c.off"))
    assert cefm.collect_inputs(folder) == expected
    records = cefm.batch(folder, tmp_path / "out")
    assert sorted(r["input"] for r in records) == expected
    assert all(r["status"] == "ok" and r["faces"] == len(F) for r in records)
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["a.seg", "b.seg", "c.seg"]
    c = (tmp_path / "out" / "c.seg").read_bytes()
    assert (tmp_path / "out" / "a.seg").read_bytes() == c
    assert (tmp_path / "out" / "b.seg").read_bytes() == c


def test_bad_and_unknown_files(tmp_path, bad_inputs):
    with pytest.raises(ValueError, match=r"stl_binary_truncated\.stl: byte 80: the header "
                                         r"counts 4 triangles, which take 284 bytes"):
        cefm.read_mesh(bad_inputs / "stl_binary_truncated.stl")
    with pytest.raises(ValueError, match=r"line 6: facet 0: the loop has 2 vertices"):
        cefm.read_mesh(bad_inputs / "stl_ascii_two_vertices.stl")
    for name in ("missing", "missing.xyz", "missing.stl"):
        with pytest.raises(FileNotFoundError, match="No such file or directory"):
            cefm.read_mesh(tmp_path / name)
    (tmp_path / "mesh.xyz").write_text("OFF\n0 0 0\n")
    with pytest.raises(ValueError, match=r"unknown mesh format '\.xyz': cefm reads \.off, "
                                         r"\.obj, \.ply, \.stl, \.gltf and \.glb"):
        cefm.read_mesh(tmp_path / "mesh.xyz")

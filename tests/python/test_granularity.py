"""Granularity through the package: parts / min_parts / max_parts, the merge hierarchy and
at_parts(), on analytic shapes and real meshes; and the command line's --parts family."""

import json
import subprocess

import numpy as np
import pytest

import cefm
from shapes import icosphere


def spheres(*centers):
    """Unit icospheres (level 3) at `centers`, as one (V, F)."""
    vs, fs, offset = [], [], 0
    for c in centers:
        v, f = icosphere(3)
        vs.append(v + np.asarray(c, dtype=float))
        fs.append(f + offset)
        offset += len(v)
    return np.vstack(vs), np.vstack(fs).astype(np.int32)


def count(labels):
    return len(np.unique(labels))


def nested(fine, coarse):
    """Every part of `fine` lies inside one part of `coarse`."""
    pairs = np.unique(np.stack([fine, coarse], axis=1), axis=0)
    return len(pairs) == count(fine)


def replay(premerge, merges, steps):
    """The labels after the first `steps` merges, numbered by first appearance."""
    name = np.arange(premerge.max() + 1)
    for m in merges[:steps]:
        name[name == m["b"]] = m["a"]
    grouped = name[premerge]
    _, first, inverse = np.unique(grouped, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return order[inverse].astype(np.int32)


def test_two_separate_spheres_join_with_max_parts_1():
    V, F = spheres((0, 0, 0), (3, 0, 0))
    plain = cefm.segment(V, F)
    assert plain.parts >= 2
    one = cefm.segment(V, F, max_parts=1)
    assert one.parts == 1 and count(one.labels) == 1
    assert one.merges[-1]["kind"] == "proximity"
    assert one.merges[-1]["parts"] == 1


def test_every_count_is_exact_nested_and_replays():
    V, F = spheres((0, 0, 0), (2.6, 0, 0), (8, 0, 0))
    plain = cefm.segment(V, F)
    n = plain.premerge_parts
    assert n >= 3 and len(plain.merges) == n - 1
    np.testing.assert_array_equal(plain.at_parts(plain.parts), plain.labels)
    np.testing.assert_array_equal(plain.at_parts(n), plain.premerge_labels)
    finer = None
    for k in range(n, 0, -1):
        s = cefm.segment(V, F, parts=k)
        assert s.parts == k == count(s.labels)
        np.testing.assert_array_equal(s.labels, plain.at_parts(k))
        np.testing.assert_array_equal(s.labels, replay(plain.premerge_labels, plain.merges, n - k))
        if finer is not None:
            assert nested(finer, s.labels)
        finer = s.labels


def test_too_many_parts_keeps_all_with_a_warning():
    V, F = spheres((0, 0, 0))
    s = cefm.segment(V, F, parts=1000)
    assert s.parts == s.premerge_parts
    assert any("1000 parts asked for" in w for w in s.warnings)


def test_bad_counts_are_value_errors():
    V, F = spheres((0, 0, 0))
    with pytest.raises(ValueError, match="min_parts 5 exceeds max_parts 3"):
        cefm.segment(V, F, min_parts=5, max_parts=3)
    with pytest.raises(ValueError, match="cannot be combined"):
        cefm.segment(V, F, parts=2, max_parts=3)
    with pytest.raises(ValueError, match="at least 1"):
        cefm.segment(V, F, parts=0)
    with pytest.raises(ValueError):
        cefm.segment(V, F, parts=2.5)
    s = cefm.segment(V, F)
    with pytest.raises(ValueError):
        s.at_parts(0)


def test_brainstem_max_parts(data):
    V, F = cefm.read_mesh(data("gltf/BrainStem.glb"))
    plain = cefm.segment(V, F)
    assert plain.parts > 20
    s = cefm.segment(V, F, max_parts=20)
    assert s.parts == 20
    np.testing.assert_array_equal(s.labels, plain.at_parts(20))
    assert nested(plain.labels, s.labels)


def test_min_parts_on_a_model_that_merges_to_few(data):
    V, F = cefm.read_mesh(data("psb/off/341.off"))
    plain = cefm.segment(V, F)
    more = plain.parts + 2
    assert more <= plain.premerge_parts
    s = cefm.segment(V, F, min_parts=more)
    assert s.parts == more
    assert nested(s.labels, plain.labels)


def test_cli_json_merges_replay_to_a_parts_run(data, cli, tmp_path):
    mesh = data("psb/off/341.off")
    record = json.loads(cli("segment", mesh, "--json", "--parts", "4",
                            "-o", tmp_path / "four.seg").stdout)
    # The labels before the merge: the cut that applies none of its steps.
    cli("segment", mesh, "--parts", str(record["premerge_parts"]), "-o", tmp_path / "pre.seg")
    premerge = np.loadtxt(tmp_path / "pre.seg", dtype=np.int64)
    four = np.loadtxt(tmp_path / "four.seg", dtype=np.int32)
    assert record["parts"] == 4 and count(four) == 4
    assert record["premerge_parts"] == count(premerge)
    steps = record["premerge_parts"] - 4
    assert record["merges_applied"] == steps
    np.testing.assert_array_equal(replay(premerge, record["merges"], steps), four)


def test_cli_refuses_min_above_max(data, tmp_path):
    binary = cefm_binary()
    r = subprocess.run([binary, "segment", str(data("psb/off/341.off")), "--min-parts", "5",
                        "--max-parts", "3", "-o", str(tmp_path / "x.seg")],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "--min-parts 5" in r.stderr and "--max-parts 3" in r.stderr
    assert not (tmp_path / "x.seg").exists()


def cefm_binary():
    import os
    import pathlib
    from conftest import SOURCE_DIR, missing
    binary = pathlib.Path(os.environ.get("CEFM_BINARY_DIR", SOURCE_DIR / "build")) / "cefm"
    if not binary.is_file():
        missing(f"the cefm command line {binary}")
    return str(binary)

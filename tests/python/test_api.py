"""The package's functions doing what their documentation says, on shapes whose answers are
known without cefm: a dumbbell's three parts, spheres' diameters, identical labellings."""

import json
import os

import numpy as np
import pytest

import cefm
import shapes


@pytest.fixture(scope="module")
def dumbbell():
    return shapes.dumbbell()


@pytest.fixture(scope="module")
def dumbbell_segmentation(dumbbell):
    return cefm.segment(*dumbbell)


def test_version():
    major, minor, patch = cefm.__version__.split(".")
    assert all(p.isdigit() for p in (major, minor, patch))


def test_dumbbell_has_its_three_parts(dumbbell, dumbbell_segmentation):
    V, F = dumbbell
    s = dumbbell_segmentation
    assert shapes.signed_volume(V, F) > 0
    assert s.parts >= 3
    scores = cefm.evaluate(s, shapes.dumbbell_reference(V, F))
    assert scores["mean"]["ri"] < 0.1 and scores["mean"]["hd"] < 0.1
    assert s.labels.shape == (len(F),) and s.labels.dtype == np.int32
    assert s.faces == s.triangles == len(F) and s.stage == "full" and s.input == "mesh"
    assert np.array_equal(s.face_labels, s.labels)
    areas = [p["area"] for p in s.part_info]
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    total_area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    # The method reads the mesh in its own frame, rounded to 2^-26 of its diagonal.
    assert sum(areas) == pytest.approx(total_area, rel=1e-6)
    assert [p["faces"] for p in s.part_info] == np.bincount(s.labels).tolist()
    assert all(0.0 <= p["convexity"] <= 1.0 and p["depth"] >= 0 for p in s.part_info)
    assert set(s.seconds) == {"total", "topology", "sdf", "gmm", "graph_cut", "parts",
                              "heuristic"}
    assert s.seconds["total"] > 0 and s.initial_parts >= 1 and s.clusters >= 1
    assert set(s.heuristic) == {"generations", "splits_tried", "splits_kept", "splits_rejected",
                                "depth_capped", "merges"}
    assert s.sdf_raw.shape == s.sdf_normalized.shape == (len(F),)
    assert s.sdf_normalized.min() >= 0 and s.sdf_normalized.max() <= 1
    # The neck is thinner than the bulbs.
    ref = shapes.dumbbell_reference(V, F)
    assert s.sdf_raw[ref == 1].mean() < 0.5 * s.sdf_raw[ref == 0].mean()
    assert s.params == cefm.default_params()
    W, G = s.mesh
    np.testing.assert_array_equal(W, V)
    np.testing.assert_array_equal(G, F)
    assert "3 parts" in repr(s) or f"{s.parts} parts" in repr(s)


def test_options(dumbbell, dumbbell_segmentation):
    V, F = dumbbell
    initial = cefm.segment(V, F, stage="initial")
    assert initial.stage == "initial" and initial.parts == initial.initial_parts
    assert initial.heuristic["splits_tried"] == 0 and initial.heuristic["merges"] == 0
    two = cefm.segment(V, F, clusters=2, stage="initial")
    assert two.clusters == 2 and two.params["gmm.clusters"] == 2
    assert cefm.segment(V, F, params={"gmm.clusters": 3}).clusters == 3
    one_thread = cefm.segment(V, F, threads=1)
    np.testing.assert_array_equal(one_thread.labels, dumbbell_segmentation.labels)
    unmerged = cefm.segment(V, F, params={"merge": {"enabled": False}, "sdf.rays": 12})
    assert unmerged.params["merge.enabled"] is False and unmerged.params["sdf.rays"] == 12
    assert unmerged.heuristic["merges"] == 0
    assert json.loads(unmerged.to_json())["parameters"]["sdf"]["rays"] == 12
    # Every default, given back by name, is accepted and changes nothing.
    defaults = cefm.segment(V, F, params=cefm.default_params())
    np.testing.assert_array_equal(defaults.labels, dumbbell_segmentation.labels)


def test_objects_and_rays_are_counted(dumbbell):
    """A mesh below sdf.max_casting_faces casts sdf.rays rays from every triangle; a file's
    separate objects are counted, and of them the rough one (a scan's noise, here 2% of the
    radius at edges of about 7.5%) is read at the scale of parts, the smooth one is not."""
    V, F = dumbbell
    one = cefm.segment(V, F, params={"sdf.rays": 8})
    assert (one.objects, one.objects_at_scale, one.rays) == (1, 0, 8 * len(F))
    rough, faces = shapes.icosphere(4)
    rough = rough + np.random.default_rng(7).normal(0.0, 0.02, rough.shape)
    V, F = shapes.concatenate((rough, faces), shapes.icosphere(4, 1.0, (3.0, 0.0, 0.0)))
    two = cefm.segment(V, F, params={"sdf.rays": 8})
    assert (two.objects, two.objects_at_scale, two.rays) == (2, 1, 8 * len(F))
    record = json.loads(two.to_json())
    assert (record["objects"], record["objects_at_scale"], record["rays"]) == (2, 1, two.rays)


def test_a_finely_meshed_surface_is_read_at_the_scale():
    """A smooth sphere is not rough, so only its fineness decides: a disk of radius 0.02 x the
    square root of its area holds pi 0.02^2 4 pi / (4 pi / (20 x 4^L)) = 0.0251 x 4^L of the
    icosphere's triangles at level L, 26 at level 5 and 103 at level 6, against
    concavity.fine_disk_faces."""
    coarse = shapes.icosphere(5)
    assert cefm.segment(*coarse, params={"sdf.rays": 8}).objects_at_scale == 0
    low = {"sdf.rays": 8, "concavity.fine_disk_faces": 20}
    assert cefm.segment(*coarse, params=low).objects_at_scale == 1
    assert cefm.segment(*shapes.icosphere(6), params={"sdf.rays": 8}).objects_at_scale == 1


def test_progress_is_reported_on_the_calling_thread(dumbbell):
    import threading
    calls = []

    def progress(step, fraction):
        calls.append((step, fraction, threading.get_ident()))

    cefm.segment(*dumbbell, progress=progress)
    steps = [c[0] for c in calls]
    assert steps[0] == "prepare" and "sdf" in steps and "initial" in steps
    fractions = [c[1] for c in calls]
    assert fractions == sorted(fractions) and fractions[-1] == 1.0
    assert {c[2] for c in calls} == {threading.get_ident()}


def test_sdf_of_spheres():
    """A sphere's SDF is a constant fraction of its diameter: 1.5x the radius gives 1.5x."""
    V, F = shapes.icosphere(3)
    one = cefm.sdf(V, F)
    wide = cefm.sdf(V * 1.5, F)
    raw, normalized, missed, warnings = one
    assert raw.shape == (len(F),) and missed == 0 and warnings == []
    assert 1.0 < raw.mean() < 2.0 and raw.std() < 0.02 * raw.mean()
    np.testing.assert_allclose(wide.raw, 1.5 * raw, rtol=1e-6)  # up to the 2^-26 grid
    assert normalized.min() >= 0 and normalized.max() <= 1
    np.testing.assert_array_equal(cefm.segment(V, F).sdf_raw, raw)
    steps = []
    cefm.sdf(V, F, progress=lambda s, f: steps.append(s), params={"sdf.rays": 4}, threads=1)
    assert "sdf" in steps


def test_sdf_shared_ray_sets():
    """With a budget of casting faces, unsmoothed values come from at most that many faces
    of each object, and two spheres of radii 1 and 2 keep their own values (the ratio of
    their diameters)."""
    small, faces = shapes.icosphere(3)
    V = np.vstack([small, 2.0 * small + [10.0, 0.0, 0.0]])
    F = np.vstack([faces, faces + len(small)])
    params = {"sdf.max_casting_faces": 50, "sdf.smoothing_radius": 0}
    raw = cefm.sdf(V, F, params=params).raw
    half = len(faces)
    assert len(np.unique(raw[:half])) <= 50 and len(np.unique(raw[half:])) <= 50
    ratio = raw[half:].mean() / raw[:half].mean()
    assert ratio == pytest.approx(2.0, rel=0.02)
    every = cefm.sdf(V, F, params={"sdf.max_casting_faces": 0, "sdf.smoothing_radius": 0}).raw
    assert len(np.unique(every)) > 50
    np.testing.assert_allclose(raw.mean(), every.mean(), rtol=0.02)


def test_evaluate_identities(dumbbell, dumbbell_segmentation):
    V, F = dumbbell
    s = dumbbell_segmentation
    same = cefm.evaluate(s, s)
    keys = {"cd", "hd", "rm", "rf", "ri", "gce", "lce", "gce_faces", "lce_faces"}
    assert set(same["mean"]) == keys and len(same["references"]) == 1
    assert all(v == pytest.approx(0.0, abs=1e-12) for v in same["mean"].values())
    # Renaming the labels changes nothing; one part has no cut to compare.
    renamed = cefm.evaluate(s.labels, [s.labels * 7 + 3], mesh=(V, F))
    assert all(v == pytest.approx(0.0, abs=1e-12) for v in renamed["mean"].values())
    whole = cefm.evaluate(np.zeros(len(F), np.int64), s.labels, mesh=s)
    m = whole["mean"]
    assert m["cd"] is None and m["ri"] > 0
    # One side is refined by the other: its one-way Hamming distance is 0.
    assert min(m["rm"], m["rf"]) < 1e-12 and max(m["rm"], m["rf"]) > 0.1
    assert m["hd"] == pytest.approx((m["rm"] + m["rf"]) / 2)
    # Each reference on its own, and their mean.
    ref = shapes.dumbbell_reference(V, F)
    both = cefm.evaluate(s, np.stack([ref, s.labels]))
    assert both["references"][1] == same["mean"]
    assert both["references"][0] == cefm.evaluate(s, ref)["mean"]
    assert both["mean"]["ri"] == pytest.approx(both["references"][0]["ri"] / 2)


def test_write_and_read_back(dumbbell, dumbbell_segmentation, tmp_path):
    V, F = dumbbell
    s = dumbbell_segmentation
    for ext in ("seg", "ply", "obj", "glb", "gltf", "json"):
        cefm.write(tmp_path / f"s.{ext}", s)
        assert (tmp_path / f"s.{ext}").stat().st_size > 0
    assert (tmp_path / "s.mtl").exists()
    np.testing.assert_array_equal(cefm.read_labels(tmp_path / "s.seg", len(F)), s.labels)
    assert json.loads((tmp_path / "s.json").read_text()) == json.loads(s.to_json())
    for ext in ("ply", "obj", "glb", "gltf"):
        W, G = cefm.read_mesh(tmp_path / f"s.{ext}")
        assert len(G) == len(F), ext
        assert cefm.inspect(W, G)["surface_area"] == pytest.approx(
            cefm.inspect(V, F)["surface_area"], rel=1e-6)
    # The PLY's own `segment` property holds the labels, per face in order.
    data = (tmp_path / "s.ply").read_bytes()
    assert b"property int segment" in data
    # Labels from arrays, and a Segmentation in place of labels, give the same files.
    cefm.write(tmp_path / "a.ply", V, F, s.labels, color_parts=True)
    cefm.write(tmp_path / "b.ply", V, F, s)
    assert (tmp_path / "a.ply").read_bytes() == (tmp_path / "b.ply").read_bytes() == data
    cefm.write(tmp_path / "c.json", V, F, s)
    assert (tmp_path / "c.json").read_text() == (tmp_path / "s.json").read_text()
    cefm.write(tmp_path / "d.glb", V, F, s.labels, color_parts=True)
    cefm.write(tmp_path / "e.glb", V, F, s.labels, primitive_per_part=True)
    assert (tmp_path / "d.glb").read_bytes() != (tmp_path / "e.glb").read_bytes()
    assert not [f for f in os.listdir(tmp_path) if "tmp" in f]


def test_segment_file_writes_after_segmenting(dumbbell, tmp_path):
    V, F = dumbbell
    cefm.write(tmp_path / "in.ply", V, F, np.zeros(len(F), np.int32))
    outs = [tmp_path / "o.seg", tmp_path / "o.json"]
    steps = []
    s = cefm.segment_file(tmp_path / "in.ply", outs, progress=lambda st, fr: steps.append(st))
    assert steps[-1] == "merge"
    np.testing.assert_array_equal(s.labels, cefm.segment(V, F).labels)
    np.testing.assert_array_equal(cefm.read_labels(outs[0]), s.labels)
    assert json.loads(outs[1].read_text())["input"] == str(tmp_path / "in.ply")
    assert s.input == str(tmp_path / "in.ply")


def test_batch(dumbbell, tmp_path):
    V, F = dumbbell
    src = tmp_path / "in"
    (src / "sub").mkdir(parents=True)
    meshes = {"a": (V, F), "b": shapes.two_spheres(2), "c": shapes.icosphere(2)}
    for name, (v, f) in meshes.items():
        cefm.write(src / ("sub" if name == "c" else "") / f"{name}.ply", v, f,
                   np.zeros(len(f), np.int32))
    (src / "broken.off").write_text("OFF\n3 1 0\n0 0 0\n1 0 0\n")
    assert [os.path.basename(p) for p in cefm.collect_inputs(src)] == [
        "a.ply", "b.ply", "broken.off", "c.ply"]
    seen = []
    records = cefm.batch(src, tmp_path / "out", formats=("seg", "json"), threads=2,
                         report=tmp_path / "report.ndjson",
                         progress=lambda r, done, total: seen.append((r["input"], done, total)))
    assert len(records) == 4
    assert [d for _, d, _ in seen] == [1, 2, 3, 4] and {t for _, _, t in seen} == {4}
    assert sorted(i for i, _, _ in seen) == sorted(r["input"] for r in records)
    by_name = {os.path.basename(r["input"]): r for r in records}
    assert by_name["broken.off"]["status"] == "failed" and by_name["broken.off"]["exit_code"] == 3
    for name, (v, f) in meshes.items():
        r = by_name[f"{name}.ply"]
        assert r["status"] == "ok" and r["faces"] == len(f)
        assert r["outputs"] == [str(tmp_path / "out" / f"{name}.{e}") for e in ("seg", "json")]
        np.testing.assert_array_equal(cefm.read_labels(r["outputs"][0]),
                                      cefm.segment(v, f).labels)
    report = [json.loads(l) for l in (tmp_path / "report.ndjson").read_text().splitlines()]
    assert report == records
    # A second run skips what exists; shards split the inputs between them.
    again = cefm.batch([src], tmp_path / "out", formats=["seg", "json"], skip_existing=True,
                       progress=lambda r, done, total: seen.append((r["input"], done, total)))
    assert [os.path.basename(r["input"]) for r in again] == ["broken.off"]
    assert seen[-1][1:] == (1, 1)
    halves = [cefm.batch(src, tmp_path / f"shard{i}", shard=(i, 2)) for i in range(2)]
    assert sorted(r["input"] for h in halves for r in h) == sorted(cefm.collect_inputs(src))
    assert {len(h) for h in halves} == {2}


def test_part_colors_are_the_colours_the_files_get(tmp_path):
    count = 30  # the fixed palette (20) and the hue walk beyond it
    V = np.array([[i, 0, 0] for i in range(count)] + [[i, 1, 0] for i in range(count)] +
                 [[i, 0, 1] for i in range(count)], float)
    F = np.array([[i, count + i, 2 * count + i] for i in range(count)], np.int32)
    cefm.write(tmp_path / "t.obj", V, F, np.arange(count, dtype=np.int32))
    kd = {}
    name = None
    for line in (tmp_path / "t.mtl").read_text().splitlines():
        if line.startswith("newmtl part_"):
            name = int(line.split("_")[1])
        elif line.startswith("Kd "):
            kd[name] = [float(x) for x in line.split()[1:]]
    colors = cefm.part_colors(count)
    assert colors.dtype == np.uint8 and colors.shape == (count, 3)
    assert sorted(kd) == list(range(count))
    np.testing.assert_allclose(np.array([kd[k] for k in range(count)]) * 255, colors, atol=1e-6)
    # The palette begins with red, green, blue and yellow, and no two labels share a colour.
    assert colors[:4].tolist() == [[230, 25, 75], [60, 180, 75], [0, 130, 200], [255, 225, 25]]
    assert len({tuple(c) for c in colors.tolist()}) == count
    assert cefm.part_colors(0).shape == (0, 3)
    with pytest.raises(ValueError):
        cefm.part_colors(-1)


def test_the_package_exports_its_api_and_nothing_else():
    public = {n for n in dir(cefm) if not n.startswith("_")}
    assert public == set(cefm.__all__) - {"__version__"}
    for name in cefm.__all__:
        assert hasattr(cefm, name), name
    # Its own imports stay inside: no numpy, os or json through the package.
    assert not {"np", "os", "json", "errno", "numbers", "Mapping"} & set(dir(cefm))
    assert cefm.Segmentation.__module__ == "cefm" and cefm.segment.__module__ == "cefm"

#!/usr/bin/python3
"""scripts/quality-halves.py on made-up `cefm psb --json` summaries: the halves are the
models with (id - 1) mod 20 in {0, 1} and the rest, a metric's missing values are left out
of its mean, a one-part model counts as a collapse only where the people's median part count
is 2 or more, and the runs' mean and standard error are the textbook ones. The expected
numbers below are worked out by hand from the made-up scores.

The variant generators (imported from the script) on analytic data: a unit cube's midpoint
subdivision, reversal, copies, shuffle and rigid motion, and noise on a sphere, against
areas, volumes, counts and distances worked out by hand; the variant folders a run writes
(and reuses) on a made-up one-model benchmark."""

import importlib.util
import itertools
import json
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPT = os.path.join(ROOT, "scripts", "quality-halves.py")
failures = []


def load_script():
    spec = importlib.util.spec_from_file_location("quality_halves", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


qh = load_script()
qh.note = lambda message: None  # the progress lines prepare_variants writes to stderr

# Two categories of four models: A = {1, 2, 21, 22}, B = {3, 4, 23, 24}.
IDS = (1, 2, 3, 4, 21, 22, 23, 24)


def summary(shift, parts_of):
    models = []
    for i in IDS:
        scores = {"ri": i / 100 + shift, "hd": i / 1000, "cd": None if i == 24 else i / 10}
        models.append({"id": i, "category": "c%d" % (i // 20), "parts": parts_of(i),
                       "scores": scores})
    return {"failed": 0, "models": models}


def write_seg(data, model_id, labels_per_file):
    folder = os.path.join(data, "psb", "seg", str(model_id))
    os.makedirs(folder)
    for k, labels in enumerate(labels_per_file):
        with open(os.path.join(folder, "%d_%d.seg" % (model_id, k)), "w") as f:
            f.write("\n".join(str(x) for x in labels) + "\n")


def near(name, got, want, tol=1e-12):
    if got is None or abs(got - want) > tol:
        failures.append("%s: got %r, want %r" % (name, got, want))


def check_summaries():
    """The halves, means and collapses of made-up `cefm psb --json` summaries."""
    with tempfile.TemporaryDirectory() as work:
        data = os.path.join(work, "data")
        # People cut model 3 into 2 parts (median of 2, 2, 3 labels) and model 4 into 1.
        write_seg(data, 3, [[0, 0, 1], [0, 1, 1], [0, 1, 2]])
        write_seg(data, 4, [[0, 0, 0], [5, 5, 5]])
        one_part = (3, 4)
        first = summary(0.0, lambda i: 1 if i in one_part else 4)
        second = summary(0.01, lambda i: 1 if i == 3 else 6)
        paths = []
        for k, s in enumerate((first, second)):
            paths.append(os.path.join(work, "run%d.json" % k))
            with open(paths[-1], "w") as f:
                json.dump(s, f)
        out = os.path.join(work, "out.json")
        done = subprocess.run([sys.executable, SCRIPT, "--data", data, "--summary", paths[0],
                               "--summary", paths[1], "--json", out],
                              stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if done.returncode != 0:
            failures.append("--summary run: exit %d\n%s" % (done.returncode, done.stdout))
            return
        with open(out) as f:
            result = json.load(f)
        run0 = result["runs"]["run0.json"]
        near("A ri, run 0", run0["A"]["ri"], (1 + 2 + 21 + 22) / 400)
        near("B ri, run 0", run0["B"]["ri"], (3 + 4 + 23 + 24) / 400)
        near("all hd, run 0", run0["all"]["hd"], sum(IDS) / 8000)
        near("B cd, run 0 (model 24 has none)", run0["B"]["cd"], (3 + 4 + 23) / 30)
        near("B parts, run 0", run0["B"]["parts"], (1 + 1 + 4 + 4) / 4)
        if run0["B"]["collapses"] != [3] or run0["A"]["collapses"] != []:
            failures.append("collapses, run 0: %r / %r" % (run0["A"]["collapses"],
                                                           run0["B"]["collapses"]))
        if run0["by_model"]["23"] != {"ri": 0.23, "parts": 4}:
            failures.append("model 23, run 0: %r" % run0["by_model"].get("23"))
        mean = result["mean"]
        # A's 1-RI: 0.115 and 0.125; mean 0.12, sample deviation 0.01 / sqrt(2), standard
        # error that over sqrt(2) = 0.005.
        near("A ri mean", mean["A"]["ri"]["mean"], 0.12)
        near("A ri stderr", mean["A"]["ri"]["stderr"], 0.005)
        near("all hd stderr (the same in both runs)", mean["all"]["hd"]["stderr"], 0.0)
        near("B parts mean", mean["B"]["parts"]["mean"], (2.5 + (1 + 6 + 6 + 6) / 4) / 2)
        near("B collapses per run", mean["B"]["collapses"], 1.0)
        if "mean of 2 runs" not in done.stdout:
            failures.append("the printed table lacks the mean line:\n" + done.stdout)
        # A failed model makes the run unusable: exit 2, no numbers.
        first["failed"] = 1
        with open(paths[0], "w") as f:
            json.dump(first, f)
        bad = subprocess.run([sys.executable, SCRIPT, "--data", data, "--summary", paths[0]],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        if bad.returncode != 2 or "1 models failed" not in bad.stdout:
            failures.append("a failed model: exit %d, %r" % (bad.returncode, bad.stdout))
        if set(result["variants"]) != {"clean"} or result["variants"]["clean"]["mean"] != mean:
            failures.append("--summary: variants %r" % sorted(result["variants"]))
        # --summary is for clean runs only; an unknown variant is a usage error.
        for flags, words in ((["--summary", paths[1], "--variants", "noise"], "clean runs only"),
                             (["--variants", "clean,wobble"], "unknown variant")):
            bad = subprocess.run([sys.executable, SCRIPT, "--data", data] + flags,
                                 stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
            if bad.returncode != 2 or words not in bad.stdout:
                failures.append("%s: exit %d, %r" % (flags, bad.returncode, bad.stdout))


# The unit cube [0, 1]^3: vertex i at (i & 1, (i >> 1) & 1, (i >> 2) & 1), two triangles per
# side, every one counter-clockwise seen from outside. Area 6, signed volume +1.
CUBE_VERTICES = np.array([[i & 1, (i >> 1) & 1, (i >> 2) & 1] for i in range(8)], dtype=float)
CUBE_FACES = np.array([[0, 2, 3], [0, 3, 1],   # z = 0
                       [4, 5, 7], [4, 7, 6],   # z = 1
                       [0, 1, 5], [0, 5, 4],   # y = 0
                       [2, 6, 7], [2, 7, 3],   # y = 1
                       [0, 4, 6], [0, 6, 2],   # x = 0
                       [1, 3, 7], [1, 7, 5]])  # x = 1


def cube():
    return CUBE_VERTICES.copy(), CUBE_FACES.copy()


def triangle_area(p, q, r):
    return 0.5 * np.linalg.norm(np.cross(q - p, r - p))


def area(vertices, faces):
    return sum(triangle_area(*vertices[f]) for f in faces)


def signed_volume(vertices, faces):
    """The sum over the triangles of the signed volumes of the tetrahedra with the origin."""
    return sum(np.dot(vertices[a], np.cross(vertices[b], vertices[c])) / 6.0
               for a, b, c in faces)


def check_closed_manifold(name, faces):
    """Every edge in exactly two faces, walked once each way (consistently oriented)."""
    directed = {}
    for f in faces.tolist():
        for k in range(3):
            edge = (f[k], f[(k + 1) % 3])
            directed[edge] = directed.get(edge, 0) + 1
    undirected = {}
    for (a, b), n in directed.items():
        undirected[(min(a, b), max(a, b))] = undirected.get((min(a, b), max(a, b)), 0) + n
    if any(n != 2 for n in undirected.values()) or any(n != 1 for n in directed.values()):
        failures.append("%s: not a closed, consistently oriented manifold" % name)


def check_off_round_trip():
    """write_off keeps every bit of every coordinate; read_off gives the faces back."""
    rng = np.random.default_rng(7)
    vertices = rng.normal(size=(50, 3)) * 10.0 ** rng.integers(-8, 8, size=(50, 3))
    vertices[0] = [0.1, 1.0 / 3.0, -0.0]
    faces = rng.integers(0, 50, size=(40, 3))
    with tempfile.TemporaryDirectory() as work:
        path = os.path.join(work, "m.off")
        qh.write_off(path, vertices, faces)
        got_v, got_f = qh.read_off(path)
        seg = os.path.join(work, "m.seg")
        labels = np.array([0, 7, 10, 99, 100, 12345, 3])
        qh.write_seg(seg, labels)
        with open(seg) as f:
            seg_text = f.read()
    if not np.array_equal(got_v, vertices) or not np.array_equal(got_f, faces):
        failures.append("write_off / read_off: the mesh changed")
    if seg_text != "0\n7\n10\n99\n100\n12345\n3\n":
        failures.append("write_seg: %r" % seg_text)


def check_subdivide():
    vertices, faces = qh.subdivide(*cube())[:2]
    face_map = qh.subdivide(*cube())[2]
    # 8 corners + one vertex per edge: 12 cube edges and 6 side diagonals; 4 x 12 faces.
    if len(faces) != 48 or len(vertices) != 26:
        failures.append("subdivide: %d faces, %d vertices, want 48 and 26"
                        % (len(faces), len(vertices)))
        return
    near("subdivide: area", area(vertices, faces), 6.0)
    near("subdivide: signed volume", signed_volume(vertices, faces), 1.0)
    check_closed_manifold("subdivide", faces)
    # The new vertices: midpoints of the edges, coordinates in {0, 1/2, 1}, one or two 1/2.
    halves = [(v == 0.5).sum() for v in vertices[8:]]
    if not np.array_equal(vertices[:8], CUBE_VERTICES) or sorted(halves) != [1] * 12 + [2] * 6:
        failures.append("subdivide: the new vertices are not the 18 edge midpoints")
    # Children 4f..4f+3 inside f (barycentric coordinates in [0, 1], in its plane), a
    # quarter of its area each, facing as f does.
    for f, (a, b, c) in enumerate(CUBE_FACES):
        p, q, r = CUBE_VERTICES[[a, b, c]]
        normal = np.cross(q - p, r - p)
        parent_area = triangle_area(p, q, r)
        basis = np.column_stack([q - p, r - p, normal])
        for child in faces[4 * f:4 * f + 4]:
            for x in vertices[child]:
                u, v, h = np.linalg.solve(basis, x - p)
                if min(u, v, 1 - u - v) < -1e-12 or abs(h) > 1e-12:
                    failures.append("subdivide: a child of face %d leaves it" % f)
            near("subdivide: child area of face %d" % f, triangle_area(*vertices[child]),
                 parent_area / 4)
            child_normal = np.cross(*(vertices[child[1:]] - vertices[child[0]]))
            if np.dot(child_normal, normal) <= 0:
                failures.append("subdivide: a child of face %d faces the other way" % f)
    labels = qh.map_labels(np.arange(12) * 10, face_map)
    if labels.tolist() != [10 * (i // 4) for i in range(48)]:
        failures.append("subdivide: labels %r" % labels.tolist())


def check_reverse():
    vertices, faces, face_map = qh.reverse(*cube())
    near("reverse: area", area(vertices, faces), 6.0)
    near("reverse: signed volume", signed_volume(vertices, faces), -1.0)
    if faces.tolist() != [[c, b, a] for a, b, c in CUBE_FACES.tolist()] or face_map is not None:
        failures.append("reverse: faces %r" % faces.tolist())


def check_copies():
    vertices, faces, face_map = qh.copies(*cube())
    if len(vertices) != 24 or len(faces) != 36:
        failures.append("copies: %d vertices, %d faces, want 24 and 36"
                        % (len(vertices), len(faces)))
        return
    boxes = []
    for k in range(3):
        # The cube's x extent is 1: copy k moves by 1.5 k.
        part = vertices[8 * k:8 * k + 8]
        if not np.array_equal(part, CUBE_VERTICES + [1.5 * k, 0, 0]):
            failures.append("copies: copy %d is not the cube moved by %g" % (k, 1.5 * k))
        if not np.array_equal(faces[12 * k:12 * k + 12], CUBE_FACES + 8 * k):
            failures.append("copies: copy %d's faces" % k)
        boxes.append((part.min(axis=0), part.max(axis=0)))
    for (lo_a, hi_a), (lo_b, hi_b) in itertools.combinations(boxes, 2):
        if np.all(hi_a >= lo_b) and np.all(hi_b >= lo_a):
            failures.append("copies: two copies' bounding boxes overlap")
    near("copies: signed volume", signed_volume(vertices, faces), 3.0)
    if qh.map_labels(np.arange(12), face_map).tolist() != list(range(12)) * 3:
        failures.append("copies: labels")


def check_noise():
    # 20,000 points on the unit sphere and its 6 poles: the box is [-1, 1]^3, its diagonal
    # 2 sqrt(3), so sigma = 0.001 x 2 sqrt(3).
    rng = np.random.default_rng(12345)
    points = rng.normal(size=(20000, 3))
    points /= np.linalg.norm(points, axis=1)[:, None]
    points = np.concatenate([points, np.eye(3), -np.eye(3)])
    sigma = 0.002 * math.sqrt(3)
    none = np.zeros((0, 3), dtype=np.int64)
    moved = qh.noise(points, none, 5)[0]
    again = qh.noise(points.copy(), none, 5)[0]
    other = qh.noise(points, none, 6)[0]
    d = moved - points
    for axis in range(3):
        got = d[:, axis].std(ddof=1)
        if abs(got / sigma - 1) > 0.05:
            failures.append("noise: axis %d deviation %g, sigma %g" % (axis, got, sigma))
    if abs(d.std(ddof=1) / sigma - 1) > 0.05 or abs(d.mean()) > 0.05 * sigma:
        failures.append("noise: deviation %g, mean %g, sigma %g" % (d.std(), d.mean(), sigma))
    if not np.array_equal(moved, again):
        failures.append("noise: two calls with model 5 differ")
    if np.array_equal(moved, other):
        failures.append("noise: models 5 and 6 got the same noise")


def check_order():
    source_v, source_f = qh.subdivide(*cube())[:2]
    vertices, faces, face_map = qh.order(source_v, source_f, 3)
    if (np.array_equal(vertices, source_v) or np.array_equal(faces, source_f)
            or len(faces) != 48 or len(vertices) != 26):
        failures.append("order: the mesh did not change or lost faces")
        return

    def triangles(v, f):
        return [tuple(tuple(v[i]) for i in face) for face in f]

    if sorted(triangles(vertices, faces)) != sorted(triangles(source_v, source_f)):
        failures.append("order: the triangles (as coordinate triples) changed")
    near("order: signed volume", signed_volume(vertices, faces), 1.0)
    # Label face i with 100 + i; each shuffled face must carry its own triangle's label.
    label_of = {t: 100 + i for i, t in enumerate(triangles(source_v, source_f))}
    labels = qh.map_labels(100 + np.arange(48), face_map)
    if [label_of.get(t) for t in triangles(vertices, faces)] != labels.tolist():
        failures.append("order: the labels do not follow their faces")
    if not np.array_equal(qh.order(source_v, source_f, 3)[1], faces):
        failures.append("order: two calls with model 3 differ")


def check_motion():
    vertices = qh.motion(*cube(), 9)[0]
    # Cube vertices i and j are sqrt(popcount(i ^ j)) apart; x 1000 after the motion.
    for i, j in itertools.combinations(range(8), 2):
        want = 1000.0 * math.sqrt(bin(i ^ j).count("1"))
        got = np.linalg.norm(vertices[i] - vertices[j])
        if abs(got / want - 1) > 1e-9:
            failures.append("motion: vertices %d, %d are %g apart, want %g" % (i, j, got, want))
    near("motion: signed volume (a rotation, not a mirror)",
         signed_volume(vertices, CUBE_FACES) / 1e9, 1.0, 1e-6)
    # The images of the unit axes (vertices 1, 2, 4 less vertex 0) / 1000: the rotation.
    r = (vertices[[1, 2, 4]] - vertices[0]).T / 1000.0
    angle = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(r) - 1) / 2))))
    if angle < 30 - 1e-6:
        failures.append("motion: rotates by %g degrees only" % angle)
    # Shift: the centre (1/2, 1/2, 1/2) goes to 1000 R centre + t, |t| = 1e4 sqrt(3).
    shift = vertices.mean(axis=0) - 1000.0 * r @ np.array([0.5, 0.5, 0.5])
    near("motion: shift / (1e4 x diagonal)", np.linalg.norm(shift) / (1e4 * math.sqrt(3)),
         1.0, 1e-9)


def check_consistency():
    # Model 1 and 21 in half A, 3 in B; values worked out by hand.
    between = {"1": {"copy2": 0.0, "copy3": 0.004}, "21": {"copy2": 0.01, "copy3": 0.002},
               "3": {"copy2": 0.006, "copy3": 0.0}}
    c = qh.consistency(between)
    near("consistency: A mean", c["A"]["mean"], 0.016 / 4)
    near("consistency: A max", c["A"]["max"], 0.01)
    near("consistency: B mean", c["B"]["mean"], 0.003)
    if c["A"]["above"] != [21] or c["B"]["above"] != [3] or c["all"]["above"] != [3, 21]:
        failures.append("consistency: above %r / %r / %r" % (
            c["A"]["above"], c["B"]["above"], c["all"]["above"]))
    second = qh.consistency({"1": {"copy2": 0.02, "copy3": 0.0},
                             "21": {"copy2": 0.0, "copy3": 0.0},
                             "3": {"copy2": 0.0, "copy3": 0.0}})
    both = qh.consistency_over_phases([c, second])
    near("consistency over phases: A mean", both["A"]["mean"], (0.004 + 0.005) / 2)
    near("consistency over phases: A max", both["A"]["max"], 0.02)
    if both["A"]["above"] != [1, 21]:
        failures.append("consistency over phases: A above %r" % both["A"]["above"])


def check_variant_folders():
    """prepare_variants on a one-model benchmark: the folders cefm psb reads, the people's
    labels carried along, and the files reused on a second call."""
    with tempfile.TemporaryDirectory() as work:
        data = os.path.join(work, "data")
        os.makedirs(os.path.join(data, "psb", "off"))
        qh.write_off(os.path.join(data, "psb", "off", "1.off"), *cube())
        write_seg(data, 1, [[0] * 6 + [1] * 6, list(range(12))])
        cache = os.path.join(work, "cache")
        names = ["clean", "subdivide", "order", "noise", "copies"]
        folders = qh.prepare_variants(data, cache, names)
        if folders["clean"] != os.path.join(data, "psb"):
            failures.append("variant folders: clean is %r" % folders["clean"])
        for name in names[1:]:
            for path in ("off/1.off", "seg/1/1_0.seg", "seg/1/1_1.seg"):
                if not os.path.exists(os.path.join(cache, name, path)):
                    failures.append("variant folders: no %s/%s" % (name, path))
        sub = qh.read_seg(os.path.join(cache, "subdivide", "seg", "1", "1_1.seg"))
        if sub.tolist() != [i // 4 for i in range(48)]:
            failures.append("variant folders: subdivide's labels %r" % sub.tolist())
        if len(qh.read_off(os.path.join(cache, "subdivide", "off", "1.off"))[1]) != 48:
            failures.append("variant folders: subdivide's mesh")
        if qh.read_seg(os.path.join(cache, "noise", "seg", "1", "1_0.seg")).tolist() != \
                [0] * 6 + [1] * 6:
            failures.append("variant folders: noise changed the labels")
        # order: mesh and labels agree (labels 0..11 name the cube's faces).
        v, f = qh.read_off(os.path.join(cache, "order", "off", "1.off"))
        labels = qh.read_seg(os.path.join(cache, "order", "seg", "1", "1_1.seg"))
        for face, label in zip(f, labels):
            want = CUBE_VERTICES[CUBE_FACES[label]]
            if sorted(map(tuple, v[face])) != sorted(map(tuple, want)):
                failures.append("variant folders: order's face %r has label %d" % (face, label))
                break
        # A second call reuses what is there: a file marked by hand stays as it is.
        marked = os.path.join(cache, "noise", "off", "1.off")
        with open(marked, "a") as out:
            out.write("# kept\n")
        qh.prepare_variants(data, cache, names)
        with open(marked) as f:
            if not f.read().endswith("# kept\n"):
                failures.append("variant folders: a second call rebuilt noise/off/1.off")


def main():
    for check in (check_summaries, check_off_round_trip, check_subdivide, check_reverse,
                  check_copies, check_noise, check_order, check_motion, check_consistency,
                  check_variant_folders):
        try:
            check()
        except Exception as e:  # a broken generator: report it with the others
            failures.append("%s raised %s: %s" % (check.__name__, type(e).__name__, e))
    for f in failures:
        print("FAIL: " + f)
    if not failures:
        print("quality-halves: all checks passed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())

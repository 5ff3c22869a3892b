#!/usr/bin/python3
"""PSB scores of one setting on the two fixed halves of the development set, over ray phases,
on the models as shipped and on changed versions of them.

The development set holds 4 models per PSB category (ids 20 c + 1 .. 20 c + 20). Half A is
the models whose (id - 1) mod 20 is 0 or 1, half B the others: two per category each. A
setting is chosen on one half and adopted only if it helps both.

One run of the 76 models is a noisy estimate: turning the SDF's ray pattern about its axis
(`sdf.cone_phase_deg`, what listing each face from another corner would do) moves a half's
mean 1 - Rand index by about 0.005. So the setting runs once per phase (`cefm psb DATA/psb
-o DIR --json --param sdf.cone_phase_deg=P --param ...`), and the script prints each run's
half means (1 - Rand index, Hamming distance, cut discrepancy, parts, one-part collapses:
models cut into one part where the people's median part count is 2 or more), then their
mean over the phases and its standard error.

  scripts/quality-halves.py [--cefm PATH] [--data DIR] [--phases 0,72,144,216,288]
                            [--param NAME=VALUE ...] [--variants clean|all|LIST]
                            [--work DIR] [--threads N] [--summary FILE ...] [--json OUT]

--variants scores the setting on changed versions of the models too (comma-separated;
default clean; all = clean,noise,subdivide,reverse,copies; motion and order on request):

  clean      the benchmark as shipped (DATA/psb itself)
  noise      every vertex moved by isotropic Gaussian noise, sigma 0.001 x the model's
             bounding-box diagonal
  subdivide  one 1-to-4 midpoint subdivision (face f becomes faces 4f..4f+3; each human
             label repeated 4 times)
  reverse    every face's corners listed the other way round (a b c -> c b a)
  copies     three copies side by side in one file (copy k = 0, 1, 2 moved by k x 1.5 x
             the x extent; its faces and vertices at k F.. and k V..), segmented with `cefm
             batch`; the first copy's labels are scored against the clean data, the second's
             and the third's against the first's (1 - Rand index by cefm's own evaluator,
             per half its mean, its max and the models above 0.005: copies should be
             labelled alike)
  motion     a fixed rotation (at least 30 degrees), scale x 1000, then a shift of length
             1e4 x the original bounding-box diagonal
  order      faces and vertices shuffled (the human labels follow their faces)

The random ones draw from numpy's default_rng seeded by the model id. Each variant is
written as a benchmark folder, WORK/VARIANT/off/<id>.off (coordinates at %.17g) and
WORK/VARIANT/seg/<id>/<id>_<k>.seg (the human segmentations in the variant's face order),
which `cefm psb` scores like the clean one. --work keeps those folders (and reuses the
files already there, so repeated runs do not rebuild them); without it they go to a
temporary folder removed at exit. Every variant runs at every phase; the script prints each
variant's runs and means, then one table of all variants (and the mean over the non-clean
ones).

--threads N is passed to `cefm psb` and `cefm batch` (default: cefm chooses). --summary
reads `cefm psb --json` summaries of the clean data instead of running (one per phase;
--phases is then ignored, --variants must stay clean). --json writes the numbers as JSON,
with each run's 1 - Rand index and part count per model: "params", "runs" and "mean" for
the clean data, "variants" {name: {"runs", "mean"}}, "variants_mean" and
"copies_consistency". Exit codes: 0 done, 2 usage or a failed run.
"""

import argparse
import atexit
import glob
import json
import math
import os
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
METRICS = ("ri", "hd", "cd")
HALVES = ("A", "B", "all")
ALL_VARIANTS = ("clean", "noise", "subdivide", "reverse", "copies")
KNOWN_VARIANTS = ALL_VARIANTS + ("motion", "order")
# Bump when a generator changes: variant folders written by another format are rebuilt.
VARIANT_FORMAT = 1
NOISE_SIGMA = 0.001      # x the bounding-box diagonal
COPIES = 3
COPY_SPACING = 1.5       # x the x extent
MOTION_SCALE = 1000.0
MOTION_SHIFT = 1e4       # x the bounding-box diagonal (before scaling)
MOTION_MIN_ANGLE = math.pi / 6
CONSISTENCY_LIMIT = 0.005  # between-copies 1 - RI above this names the model


def fail(message):
    print("quality-halves: " + message, file=sys.stderr)
    sys.exit(2)


def note(message):
    print("quality-halves: " + message, file=sys.stderr)


def half_of(model_id):
    return "A" if (model_id - 1) % 20 < 2 else "B"


def human_median_parts(data, model_id):
    """The median part count of the people's segmentations of a model; None without them."""
    counts = []
    for path in glob.glob(os.path.join(data, "psb", "seg", str(model_id), "*.seg")):
        with open(path) as f:
            counts.append(len(set(f.read().split())))
    return statistics.median(counts) if counts else None


# ---------------------------------------------------------------------------------------
# Meshes, labels and the variant generators. A generator takes (vertices (V, 3) float64,
# faces (F, 3) int64) and returns (vertices, faces, face_map): face_map[i] is the input face
# that output face i comes from (None when the faces keep their order), so a labelling of
# the input follows as labels[face_map].


def read_off(path):
    """An OFF file's vertices (V, 3) float64 and triangles (F, 3) int64; ValueError on a file
    that is not a triangle OFF."""
    with open(path) as f:
        text = f.read()
    if "#" in text:
        text = "\n".join(line.split("#", 1)[0] for line in text.split("\n"))
    tokens = text.split()
    if not tokens or tokens[0] != "OFF" or len(tokens) < 4:
        raise ValueError(path + ": not an OFF file")
    try:
        nv, nf = int(tokens[1]), int(tokens[2])
    except ValueError:
        raise ValueError(path + ": bad OFF counts") from None
    body = 4 + 3 * nv
    if len(tokens) != body + 4 * nf:
        raise ValueError(path + ": expected %d vertices and %d triangles" % (nv, nf))
    vertices = np.array(tokens[4:body], dtype=np.float64).reshape(nv, 3)
    rest = np.array(tokens[body:], dtype=np.int64).reshape(nf, 4)
    if nf and (np.any(rest[:, 0] != 3) or rest[:, 1:].min() < 0 or rest[:, 1:].max() >= nv):
        raise ValueError(path + ": a face is not a triangle or names a missing vertex")
    return vertices, rest[:, 1:].copy()


def write_text(path, text):
    """Writes a file whole, or not at all (a killed run leaves no half file to reuse)."""
    part = path + ".part"
    with open(part, "wb") as f:
        f.write(text.encode() if isinstance(text, str) else text)
    os.replace(part, path)


def int_text(rows):
    """Non-negative integers (n, k) as text, k to a line separated by spaces (vectorised:
    each number written at the widest number's width, then its leading zeros dropped)."""
    rows = np.asarray(rows, dtype=np.int64)
    if rows.ndim == 1:
        rows = rows[:, None]
    if rows.size == 0:
        return b""
    if rows.min() < 0:
        return "".join(" ".join(map(str, r)) + "\n" for r in rows.tolist()).encode()
    width = len(str(int(rows.max())))
    n, k = rows.shape
    chars = np.empty((n, k, width + 1), dtype=np.uint8)
    digits = np.ones(rows.shape, dtype=np.int8)
    rest = rows.astype(np.int32 if width < 10 else np.int64)
    for d in range(width):
        chars[:, :, width - 1 - d] = rest % 10
        rest //= 10
        if d:
            digits += rows >= 10 ** d
    chars[:, :, :width] += ord("0")
    chars[:, :, width] = ord(" ")
    chars[:, -1, width] = ord("\n")
    keep = np.arange(width + 1) >= (width - digits)[:, :, None]
    return chars[keep].tobytes()


def write_off(path, vertices, faces):
    """Writes an OFF file with every coordinate at full precision (%.17g round-trips)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    text = [b"OFF\n%d %d 0\n" % (len(vertices), len(faces))]
    if len(vertices):
        text.append((("%.17g %.17g %.17g\n" * len(vertices))
                     % tuple(vertices.ravel().tolist())).encode())
    text.append(int_text(np.column_stack([np.full(len(faces), 3), faces])))
    write_text(path, b"".join(text))


def read_seg(path):
    with open(path) as f:
        return np.array(f.read().split(), dtype=np.int64)


def write_seg(path, labels):
    write_text(path, int_text(labels))


def map_labels(labels, face_map):
    """A labelling of a generator's input, carried to its output's faces."""
    labels = np.asarray(labels)
    return labels if face_map is None else labels[face_map]


def bbox_diagonal(vertices):
    return float(np.linalg.norm(vertices.max(axis=0) - vertices.min(axis=0)))


def noise(vertices, faces, model_id):
    """Every vertex moved by N(0, sigma^2 I), sigma = 0.001 x the bounding-box diagonal."""
    rng = np.random.default_rng(model_id)
    sigma = NOISE_SIGMA * bbox_diagonal(vertices)
    return vertices + rng.normal(0.0, sigma, vertices.shape), faces.copy(), None


def subdivide(vertices, faces):
    """One 1-to-4 midpoint subdivision: one new vertex per edge (shared by its two faces, so
    a closed mesh stays closed), face f = (a, b, c) becomes faces 4f..4f+3 = (a, ab, ca),
    (ab, b, bc), (ca, bc, c), (ab, bc, ca), all oriented as f."""
    n, m = len(vertices), len(faces)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    first = np.concatenate([a, b, c])
    second = np.concatenate([b, c, a])
    keys = np.minimum(first, second) * n + np.maximum(first, second)
    unique, inverse = np.unique(keys, return_inverse=True)
    mids = (vertices[unique // n] + vertices[unique % n]) * 0.5
    ab, bc, ca = (n + inverse.reshape(3, m))
    children = np.stack([np.stack([a, ab, ca], axis=1), np.stack([ab, b, bc], axis=1),
                         np.stack([ca, bc, c], axis=1), np.stack([ab, bc, ca], axis=1)],
                        axis=1)  # (m, 4, 3)
    return (np.concatenate([vertices, mids]), children.reshape(4 * m, 3),
            np.repeat(np.arange(m), 4))


def reverse(vertices, faces):
    """Every face's corners in the other order (a b c -> c b a): the orientation flips."""
    return vertices.copy(), faces[:, ::-1].copy(), None


def copies(vertices, faces):
    """Three copies in one mesh: copy k moved by k x 1.5 x the x extent along x, its vertices
    at k V .. k V + V - 1 and its faces at k F .. k F + F - 1."""
    extent = float(vertices[:, 0].max() - vertices[:, 0].min())
    if extent <= 0.0:
        raise ValueError("a mesh without x extent cannot be copied side by side")
    n, m = len(vertices), len(faces)
    shift = np.zeros(3)
    out_vertices, out_faces = [], []
    for k in range(COPIES):
        shift[0] = k * COPY_SPACING * extent
        out_vertices.append(vertices + shift)
        out_faces.append(faces + k * n)
    return (np.concatenate(out_vertices), np.concatenate(out_faces),
            np.tile(np.arange(m), COPIES))


def rotation(rng):
    """A rotation about a random axis by a random angle in [30, 180] degrees (Rodrigues)."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = rng.uniform(MOTION_MIN_ANGLE, math.pi)
    k = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]],
                  [-axis[1], axis[0], 0.0]])
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def motion(vertices, faces, model_id):
    """Rotated (fixed per model), scaled x 1000, then shifted by 1e4 x the (unscaled)
    bounding-box diagonal in a fixed direction."""
    rng = np.random.default_rng(model_id)
    r = rotation(rng)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    shift = MOTION_SHIFT * bbox_diagonal(vertices) * direction
    return MOTION_SCALE * (vertices @ r.T) + shift, faces.copy(), None


def order(vertices, faces, model_id):
    """Faces and vertices shuffled: output vertex j is input vertex pv[j], output face i is
    input face pf[i] (its corners renamed, in the same order)."""
    rng = np.random.default_rng(model_id)
    pf = rng.permutation(len(faces))
    pv = rng.permutation(len(vertices))
    renamed = np.empty(len(vertices), dtype=np.int64)
    renamed[pv] = np.arange(len(vertices))
    return vertices[pv], renamed[faces[pf]], pf


GENERATORS = {
    "noise": noise,
    "subdivide": lambda v, f, model_id: subdivide(v, f),
    "reverse": lambda v, f, model_id: reverse(v, f),
    "copies": lambda v, f, model_id: copies(v, f),
    "motion": motion,
    "order": order,
}


# ---------------------------------------------------------------------------------------
# Variant folders.


def benchmark_ids(psb):
    """Model ids with a mesh in psb/off, ascending."""
    ids = []
    for name in os.listdir(os.path.join(psb, "off")):
        match = re.fullmatch(r"(\d+)\.off", name)
        if match:
            ids.append(int(match.group(1)))
    return sorted(ids)


def human_segs(psb, model_id):
    """(k, path) of the human segmentations of a model, ascending k."""
    found = []
    folder = os.path.join(psb, "seg", str(model_id))
    if os.path.isdir(folder):
        for name in os.listdir(folder):
            match = re.fullmatch(r"%d_(\d+)\.seg" % model_id, name)
            if match:
                found.append((int(match.group(1)), os.path.join(folder, name)))
    return sorted(found)


def open_variant_folder(work, name, source):
    """WORK/NAME ready for writing: kept when it was written by this format from this
    source, rebuilt when it was written by another, refused when it is not ours."""
    folder = os.path.join(work, name)
    stamp_path = os.path.join(folder, "variant.json")
    stamp = {"variant": name, "format": VARIANT_FORMAT, "source": os.path.abspath(source)}
    if os.path.isdir(folder) and os.listdir(folder):
        try:
            with open(stamp_path) as f:
                found = json.load(f)
        except (OSError, ValueError):
            fail(folder + " exists but holds no variant.json of this script: remove it or "
                 "choose another --work")
        if found == stamp:
            return folder
        note("%s was written from %s (format %s): rebuilding it" % (
            folder, found.get("source"), found.get("format")))
        shutil.rmtree(folder)
    os.makedirs(os.path.join(folder, "off"), exist_ok=True)
    os.makedirs(os.path.join(folder, "seg"), exist_ok=True)
    write_text(stamp_path, json.dumps(stamp, indent=2, sort_keys=True) + "\n")
    return folder


def prepare_variants(data, work, names):
    """Writes (or reuses) WORK/NAME/off/<id>.off and WORK/NAME/seg/<id>/<id>_<k>.seg of every
    non-clean variant in `names`; returns {name: benchmark folder}, clean's being DATA/psb.
    Each clean mesh and its segmentations are read once for all variants."""
    source = os.path.join(data, "psb")
    if not os.path.isdir(os.path.join(source, "off")):
        fail(source + "/off: no benchmark there (--data)")
    folders = {"clean": source}
    todo = [n for n in names if n != "clean"]
    if not todo:
        return folders
    start = time.time()
    for name in todo:
        folders[name] = open_variant_folder(work, name, source)
    built = {name: 0 for name in todo}
    for model_id in benchmark_ids(source):
        missing = [n for n in todo if not os.path.exists(
            os.path.join(folders[n], "off", "%d.off" % model_id))]
        if not missing:
            continue
        off = os.path.join(source, "off", "%d.off" % model_id)
        try:
            vertices, faces = read_off(off)
        except ValueError as e:
            fail(str(e))
        segs = []
        for k, path in human_segs(source, model_id):
            labels = read_seg(path)
            if len(labels) != len(faces):
                fail("%s: %d labels for %d faces" % (path, len(labels), len(faces)))
            segs.append((k, path, labels))
        for name in missing:
            try:
                v, f, face_map = GENERATORS[name](vertices, faces, model_id)
            except ValueError as e:
                fail("%s of model %d: %s" % (name, model_id, e))
            seg_dir = os.path.join(folders[name], "seg", str(model_id))
            os.makedirs(seg_dir, exist_ok=True)
            for k, path, labels in segs:
                target = os.path.join(seg_dir, "%d_%d.seg" % (model_id, k))
                if face_map is None:
                    shutil.copyfile(path, target + ".part")
                    os.replace(target + ".part", target)
                else:
                    write_seg(target, map_labels(labels, face_map))
            # The mesh last: its presence says the model is complete.
            write_off(os.path.join(folders[name], "off", "%d.off" % model_id), v, f)
            built[name] += 1
    note("variants %s in %s: %s (%.1f s)" % (
        ",".join(todo), work, ", ".join("%s %d built" % (n, built[n]) for n in todo),
        time.time() - start))
    return folders


# ---------------------------------------------------------------------------------------
# Runs.


def run_cefm(command, what):
    note(" ".join(command))
    done = subprocess.run(command, stdout=subprocess.PIPE, check=False)
    if done.returncode != 0:
        fail("cefm exited %d (%s)" % (done.returncode, what))
    return done.stdout


def threads_flag(threads):
    return [] if threads is None else ["--threads", str(threads)]


def phase_params(phase, params):
    command = ["--param", "sdf.cone_phase_deg=%g" % phase]
    for p in params:
        command += ["--param", p]
    return command


def run_psb(cefm, benchmark, phase, params, threads=None):
    with tempfile.TemporaryDirectory(prefix="cefm-halves-") as out:
        command = ([cefm, "psb", benchmark, "-o", out, "--json"] + phase_params(phase, params)
                   + threads_flag(threads))
        return json.loads(run_cefm(command, "psb of %s, phase %g" % (benchmark, phase)))


def score_reused(cefm, benchmark, results, threads, what):
    """`cefm psb BENCHMARK -o RESULTS --reuse --json`: RESULTS/<id>.seg scored."""
    command = ([cefm, "psb", benchmark, "-o", results, "--reuse", "--json"]
               + threads_flag(threads))
    return json.loads(run_cefm(command, what))


def off_face_count(path):
    with open(path) as f:
        tokens = []
        for line in f:
            tokens += line.split("#", 1)[0].split()
            if len(tokens) >= 3:
                return int(tokens[2])
    raise ValueError(path + ": no OFF counts")


def run_copies(cefm, data, copies_dir, phase, params, threads):
    """Segments the 3-copy meshes with `cefm batch`; returns the clean data's scores of copy
    1's labels (a `cefm psb --json` summary) and, per model, the 1 - Rand index of copy 2's
    and of copy 3's labels against copy 1's."""
    psb = os.path.join(data, "psb")
    ids = benchmark_ids(copies_dir)
    with tempfile.TemporaryDirectory(prefix="cefm-copies-") as tmp:
        manifest = os.path.join(tmp, "manifest.txt")
        with open(manifest, "w") as f:
            for model_id in ids:
                f.write(os.path.abspath(os.path.join(copies_dir, "off", "%d.off" % model_id))
                        + "\n")
        out = os.path.join(tmp, "batch")
        run_cefm([cefm, "batch", "--manifest", manifest, "--out-dir", out, "--format", "seg",
                  "--quiet"] + threads_flag(threads) + phase_params(phase, params),
                 "batch of the copies, phase %g" % phase)
        # Copy 1 against the people; copies 2 and 3 against copy 1, on a scratch benchmark
        # whose one "human" segmentation is copy 1's labels.
        results = {k: os.path.join(tmp, "copy%d" % (k + 1)) for k in range(COPIES)}
        scratch = os.path.join(tmp, "between")
        for folder in list(results.values()) + [os.path.join(scratch, "off")]:
            os.makedirs(folder)
        for model_id in ids:
            clean_off = os.path.abspath(os.path.join(psb, "off", "%d.off" % model_id))
            faces = off_face_count(clean_off)
            path = os.path.join(out, "%d.seg" % model_id)
            if not os.path.exists(path):
                fail("cefm batch wrote no %s" % path)
            labels = read_seg(path)
            if len(labels) != COPIES * faces:
                fail("%s: %d labels for %d x %d faces" % (path, len(labels), COPIES, faces))
            for k in range(COPIES):
                write_seg(os.path.join(results[k], "%d.seg" % model_id),
                          labels[k * faces:(k + 1) * faces])
            os.symlink(clean_off, os.path.join(scratch, "off", "%d.off" % model_id))
            os.makedirs(os.path.join(scratch, "seg", str(model_id)))
            write_seg(os.path.join(scratch, "seg", str(model_id), "%d_0.seg" % model_id),
                      labels[:faces])
        summary = score_reused(cefm, psb, results[0], threads, "copy 1 against the people")
        between = {}
        for k in range(1, COPIES):
            s = score_reused(cefm, scratch, results[k], threads,
                             "copy %d against copy 1" % (k + 1))
            if s.get("failed", 0) != 0:
                fail("%d models failed scoring copy %d against copy 1" % (s["failed"], k + 1))
            for m in s["models"]:
                between.setdefault(str(m["id"]), {})["copy%d" % (k + 1)] = m["scores"]["ri"]
    return summary, between


def half_means(summary, data):
    """Per half (A, B, all): the mean of each metric over its models, the mean part count
    and the ids of the one-part collapses."""
    if summary.get("failed", 0) != 0:
        fail("%d models failed in the run" % summary["failed"])
    groups = {"A": [], "B": [], "all": []}
    for m in summary["models"]:
        groups[half_of(m["id"])].append(m)
        groups["all"].append(m)
    out = {}
    for name, models in groups.items():
        if not models:
            fail("half %s has no model" % name)
        row = {}
        for metric in METRICS:
            values = [m["scores"][metric] for m in models if m["scores"].get(metric) is not None]
            row[metric] = sum(values) / len(values) if values else None
        row["parts"] = sum(m["parts"] for m in models) / len(models)
        collapses = []
        for m in models:
            if m["parts"] <= 1:
                median = human_median_parts(data, m["id"])
                if median is not None and median >= 2:
                    collapses.append(m["id"])
        row["collapses"] = collapses
        row["models"] = len(models)
        out[name] = row
    out["by_model"] = {str(m["id"]): {"ri": m["scores"]["ri"], "parts": m["parts"]}
                       for m in summary["models"]}
    return out


def over_phases(runs):
    """Per half and metric: the mean over the runs and its standard error (0 for one run)."""
    result = {}
    for half in HALVES:
        row = {}
        for metric in METRICS + ("parts",):
            values = [r[half][metric] for r in runs if r[half][metric] is not None]
            mean = sum(values) / len(values) if values else None
            se = (statistics.stdev(values) / math.sqrt(len(values))
                  if len(values) > 1 else 0.0)
            row[metric] = {"mean": mean, "stderr": se}
        row["collapses"] = sum(len(r[half]["collapses"]) for r in runs) / len(runs)
        result[half] = row
    return result


def over_variants(means):
    """Per half: each metric's mean over the phases, averaged over the given variants'
    means (None where no variant has one); None without variants."""
    if not means:
        return None
    out = {}
    for half in HALVES:
        row = {}
        for metric in METRICS + ("parts",):
            values = [m[half][metric]["mean"] for m in means
                      if m[half][metric]["mean"] is not None]
            row[metric] = sum(values) / len(values) if values else None
        row["collapses"] = sum(m[half]["collapses"] for m in means) / len(means)
        out[half] = row
    return out


def consistency(between):
    """Per half, over its models' two between-copies values (copy 2 and copy 3 against copy
    1): their mean, their max and the ids with one above 0.005."""
    out = {}
    for half in HALVES:
        values, above = [], []
        for model_id, r in sorted(between.items(), key=lambda item: int(item[0])):
            if half != "all" and half_of(int(model_id)) != half:
                continue
            mine = [r[k] for k in sorted(r)]
            values += mine
            if max(mine) > CONSISTENCY_LIMIT:
                above.append(int(model_id))
        out[half] = {"mean": sum(values) / len(values) if values else None,
                     "max": max(values) if values else None, "above": above}
    return out


def consistency_over_phases(per_phase):
    """Per half: the mean of the phases' means, the largest max, every id named."""
    out = {}
    for half in HALVES:
        rows = [p[half] for p in per_phase if p[half]["mean"] is not None]
        out[half] = {
            "mean": sum(r["mean"] for r in rows) / len(rows) if rows else None,
            "max": max(r["max"] for r in rows) if rows else None,
            "above": sorted({i for r in rows for i in r["above"]}),
        }
    return out


# ---------------------------------------------------------------------------------------
# Printing.


def fmt(value, digits=4):
    return "-" if value is None else "%.*f" % (digits, value)


def ids_text(ids):
    return ",".join(str(i) for i in ids) or "-"


def print_runs(labels, runs):
    print("%-14s %-4s %7s %7s %7s %6s %s" % ("run", "half", "1-RI", "HD", "CD", "parts",
                                            "collapses"))
    for label, run in zip(labels, runs):
        for half in HALVES:
            r = run[half]
            print("%-14s %-4s %7s %7s %7s %6.2f %s" % (
                label, half, fmt(r["ri"]), fmt(r["hd"]), fmt(r["cd"]), r["parts"],
                ids_text(r["collapses"])))
    summary = over_phases(runs)
    print("mean of %d runs (+- standard error):" % len(runs))
    for half in HALVES:
        s = summary[half]
        print("  %-4s 1-RI %s +- %s  HD %s +- %s  CD %s +- %s  parts %s  collapses %.2f" % (
            half, fmt(s["ri"]["mean"]), fmt(s["ri"]["stderr"]), fmt(s["hd"]["mean"]),
            fmt(s["hd"]["stderr"]), fmt(s["cd"]["mean"]), fmt(s["cd"]["stderr"]),
            fmt(s["parts"]["mean"], 2), s["collapses"]))
    return summary


def print_consistency(title, c):
    for half in ("A", "B"):
        print("%s %s: mean %s, max %s, above %g: %s" % (
            title, half, fmt(c[half]["mean"]), fmt(c[half]["max"]), CONSISTENCY_LIMIT,
            ids_text(c[half]["above"])))


def print_table(rows):
    """rows: (name, {half: {metric: value, "collapses": value}}) with plain values."""
    columns = [("1-RI", "ri", 4), ("HD", "hd", 4), ("CD", "cd", 4), ("parts", "parts", 2),
               ("coll", "collapses", 2)]
    head = "%-14s" % "variant"
    for title, _, _ in columns:
        head += " %8s %8s" % ("A " + title, "B " + title)
    print(head)
    for name, row in rows:
        line = "%-14s" % name
        for _, key, digits in columns:
            line += " %8s %8s" % (fmt(row["A"][key], digits), fmt(row["B"][key], digits))
        print(line)


def plain(mean):
    """over_phases' {half: {metric: {mean, stderr}}} as {half: {metric: mean}}."""
    return {half: dict({m: mean[half][m]["mean"] for m in METRICS + ("parts",)},
                       collapses=mean[half]["collapses"]) for half in HALVES}


# ---------------------------------------------------------------------------------------


def parse_variants(text):
    names = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        for name in (ALL_VARIANTS if item == "all" else (item,)):
            if name not in KNOWN_VARIANTS:
                fail("unknown variant %r (known: all, %s)" % (name, ", ".join(KNOWN_VARIANTS)))
            if name not in names:
                names.append(name)
    if not names:
        fail("--variants is empty")
    return names


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--cefm", default=os.path.join(ROOT, "build", "cefm"))
    parser.add_argument("--data", default=os.path.join(ROOT, "..", "shared", "data"))
    parser.add_argument("--phases", default="0,72,144,216,288")
    parser.add_argument("--param", action="append", default=[])
    parser.add_argument("--variants", default="clean")
    parser.add_argument("--work")
    parser.add_argument("--threads", type=int)
    parser.add_argument("--summary", action="append", default=[])
    parser.add_argument("--json")
    args = parser.parse_args()
    variants = parse_variants(args.variants)
    if args.threads is not None and args.threads < 1:
        fail("--threads takes a positive number")

    results = {}  # variant: {"labels", "runs", "mean"}
    between = []  # per phase of the copies: {"phase", "by_model", A/B/all}
    if args.summary:
        if variants != ["clean"]:
            fail("--summary reads clean runs only (no --variants)")
        runs, labels = [], []
        for path in args.summary:
            with open(path) as f:
                runs.append(half_means(json.load(f), args.data))
            labels.append(os.path.basename(path))
        results["clean"] = {"labels": labels, "runs": runs}
    else:
        if not os.access(args.cefm, os.X_OK):
            fail(args.cefm + " is not built (scripts/build.sh)")
        try:
            phases = [float(p) for p in args.phases.split(",") if p.strip()]
        except ValueError:
            fail("--phases takes degrees separated by commas, not " + args.phases)
        if not phases:
            fail("--phases is empty")
        work = args.work
        if work is None and variants != ["clean"]:
            work = tempfile.mkdtemp(prefix="cefm-variants-")
            atexit.register(shutil.rmtree, work, True)
        if work is not None:
            os.makedirs(work, exist_ok=True)
        folders = prepare_variants(args.data, work, variants)
        for name in variants:
            runs, labels = [], []
            for phase in phases:
                if name == "copies":
                    summary, by_model = run_copies(args.cefm, args.data, folders[name], phase,
                                                   args.param, args.threads)
                    row = consistency(by_model)
                    row.update(phase=phase, by_model=by_model)
                    between.append(row)
                else:
                    summary = run_psb(args.cefm, folders[name], phase, args.param,
                                      args.threads)
                runs.append(half_means(summary, args.data))
                labels.append("phase %g" % phase)
            results[name] = {"labels": labels, "runs": runs}

    for name in results:
        if len(results) > 1 or name != "clean":
            print("\nvariant %s:" % name)
        results[name]["mean"] = print_runs(results[name]["labels"], results[name]["runs"])
        if name == "copies":
            for row in between:
                print_consistency("  copies 2, 3 vs 1, 1-RI, phase %g," % row["phase"], row)
    others = [results[n]["mean"] for n in results if n != "clean"]
    variants_mean = over_variants(others)
    copies_consistency = None
    if between:
        copies_consistency = consistency_over_phases(between)
        copies_consistency["phases"] = {"phase %g" % r["phase"]: r for r in between}
    if len(results) > 1 or "clean" not in results:
        print("\nsummary (means over %d phase(s)):" % len(next(iter(results.values()))["runs"]))
        rows = [(n, plain(results[n]["mean"])) for n in results]
        if variants_mean is not None:
            rows.append(("variants mean", variants_mean))
        print_table(rows)
        if copies_consistency is not None:
            print_consistency("copies' between-copy 1-RI", copies_consistency)

    if args.json:
        out = {"params": args.param, "phases": None if args.summary else phases,
               "variants": {n: {"runs": dict(zip(r["labels"], r["runs"])), "mean": r["mean"]}
                            for n, r in results.items()},
               "variants_mean": variants_mean, "copies_consistency": copies_consistency}
        if "clean" in results:
            out["runs"] = out["variants"]["clean"]["runs"]
            out["mean"] = out["variants"]["clean"]["mean"]
        with open(args.json, "w") as f:
            json.dump(out, f, indent=2, sort_keys=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())

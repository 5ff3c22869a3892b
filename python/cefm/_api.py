"""The functions and classes of the cefm package (see cefm/__init__.py, which exports them).

Everything here that cefm does not export is private."""

from __future__ import annotations

import errno
import json
import numbers
import os
from collections.abc import Mapping

import numpy as np

from . import _cefm

__version__: str = _cefm.version()

__all__ = [
    "Segmentation",
    "SdfValues",
    "__version__",
    "batch",
    "collect_inputs",
    "default_params",
    "evaluate",
    "inspect",
    "param_names",
    "part_colors",
    "read_labels",
    "read_mesh",
    "sdf",
    "segment",
    "segment_file",
    "write",
]

# The output formats write() and segment_file() know, by extension.
_OUTPUT_EXTENSIONS = (".seg", ".ply", ".obj", ".json", ".glb", ".gltf")
# The formats batch() writes, as names.
_BATCH_FORMATS = ("seg", "ply", "obj", "glb", "json")


# ------------------------------------------------------------------------------------------
# Arguments


def _path(path, what="path"):
    """A path argument (str, bytes or os.PathLike) as str."""
    try:
        return os.fsdecode(os.fspath(path))
    except TypeError:
        raise TypeError(f"{what} must be a path (str or os.PathLike), not {type(path).__name__}") \
            from None


def _positions(V):
    """V as an array the library reads as it is: float32 or float64 in native byte order, any
    strides. Other floating types (float16, longdouble) and integers are converted to float64."""
    a = np.asarray(V)
    kind = a.dtype.kind
    if kind == "f" and a.dtype.itemsize in (4, 8) and a.dtype.isnative:
        return a
    if kind in "fiu":
        return a.astype(np.float64)
    raise ValueError(f"positions must be floating-point numbers, not {a.dtype}")


def _triangles(F):
    """F as an array the library reads as it is: any integer type in native byte order, any
    strides. Floating-point arrays are passed on for the library to refuse with its message."""
    a = np.asarray(F)
    kind = a.dtype.kind
    if kind in "iu" or (kind == "f" and a.dtype.itemsize in (4, 8)):
        return a if a.dtype.isnative else a.astype(a.dtype.newbyteorder("="))
    raise ValueError(f"triangles must be integers, not {a.dtype}")


def _mesh(V, F, name="mesh"):
    """The library's mesh of V and F (validated: shapes, indices, finite coordinates)."""
    return _cefm.mesh_from_arrays(_positions(V), _triangles(F), str(name))


def _labels(labels, what="labels"):
    """A one-dimensional array of integer labels as C-ordered int32."""
    a = np.asarray(labels)
    if a.ndim != 1:
        raise ValueError(f"{what} must be a one-dimensional array, not of shape {a.shape}")
    if a.size and a.dtype.kind not in "iu":
        raise ValueError(f"{what} must be integers, not {a.dtype}")
    if a.size and a.dtype != np.int32:
        lo, hi = int(a.min()), int(a.max())
        info = np.iinfo(np.int32)
        if lo < info.min or hi > info.max:
            raise ValueError(f"{what} hold {lo if lo < info.min else hi}, outside int32")
    return np.ascontiguousarray(a, dtype=np.int32)


def _flat_params(params, prefix=""):
    """(name, value) pairs of a dict such as {"sdf.rays": 12} or {"sdf": {"rays": 12}}."""
    for key, value in params.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            yield from _flat_params(value, name + ".")
        else:
            yield name, value


def _json_text(name, value):
    """A parameter value as the JSON text cefm's set_param reads."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, numbers.Integral):
        return str(int(value))
    if isinstance(value, numbers.Real):
        return repr(float(value))
    try:
        return json.dumps(value)
    except (TypeError, ValueError):
        raise ValueError(f"parameter {name}: {value!r} is not a number or a boolean") from None


def _params(params):
    """The library's parameters: the defaults with `params` set over them."""
    p = _cefm.Params()
    if params is None:
        return p
    if not isinstance(params, Mapping):
        raise TypeError(f"params must be a dict such as {{'sdf.rays': 12}}, not "
                        f"{type(params).__name__}")
    for name, value in _flat_params(params):
        p.set(str(name), _json_text(name, value))
    return p


def _part_counts(p, parts, min_parts, max_parts):
    """Sets merge.parts / min_parts / max_parts from segment()'s keywords (None: unset)."""
    counts = {"parts": parts, "min_parts": min_parts, "max_parts": max_parts}
    for key, value in counts.items():
        if value is None:
            continue
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Integral):
            raise ValueError(f"{key} must be None or a number of parts, not {value!r}")
        if int(value) < 1:
            raise ValueError(f"{key} must be at least 1, not {value}")
    if parts is not None and (min_parts is not None or max_parts is not None):
        raise ValueError("parts cannot be combined with min_parts or max_parts")
    if min_parts is not None and max_parts is not None and int(min_parts) > int(max_parts):
        raise ValueError(f"min_parts {min_parts} exceeds max_parts {max_parts}")
    for key, value in counts.items():
        if value is not None:
            p.set("merge." + key, str(int(value)))


def _stage(stage):
    if stage not in ("full", "initial"):
        raise ValueError(f"stage must be 'full' or 'initial', not {stage!r}")
    return stage


def _clusters(clusters):
    """-1 for "auto" (the parameters decide: gmm.clusters, by default the BIC), else 1..16."""
    if isinstance(clusters, str) and clusters == "auto":
        return -1
    if not isinstance(clusters, (bool, np.bool_)) and isinstance(clusters, numbers.Integral):
        if 1 <= int(clusters) <= 16:
            return int(clusters)
    raise ValueError(f"clusters takes 'auto' or a number from 1 to 16, not {clusters!r}")


def _threads(threads):
    """0 (every core) for None, else the count (the library refuses negative ones)."""
    if threads is None:
        return 0
    if isinstance(threads, (bool, np.bool_)) or not isinstance(threads, numbers.Integral):
        raise ValueError(f"threads must be None or a number, not {threads!r}")
    return int(threads)


def _callable_or_none(f, what):
    if f is not None and not callable(f):
        raise TypeError(f"{what} must be callable or None, not {type(f).__name__}")
    return f


def _check_outputs(outputs):
    """Output paths as str, each with an extension write() knows and an existing folder."""
    if isinstance(outputs, (str, bytes, os.PathLike)):
        outputs = [outputs]
    paths = [_path(o, "an output") for o in outputs]
    for p in paths:
        if os.path.splitext(p)[1].lower() not in _OUTPUT_EXTENSIONS:
            raise ValueError(f"{p}: unknown output format (use {', '.join(_OUTPUT_EXTENSIONS)})")
        folder = os.path.dirname(p) or "."
        if not os.path.isdir(folder):
            error = FileNotFoundError(f"{p}: folder {folder} does not exist")
            error.errno = errno.ENOENT
            raise error
    return paths


# ------------------------------------------------------------------------------------------
# Results


class Segmentation:
    """A mesh's parts, as segment() and segment_file() return them.

    Attributes:
        labels: int32 array (m,), one part label per triangle: per row of F for segment(),
            per row of read_mesh()'s F for segment_file(). Labels run 0..parts-1 in order of
            first appearance.
        face_labels: int32 array, one label per face as the input counted its faces (what
            `cefm segment -o x.seg` writes): polygons of an OFF/OBJ/PLY file take the label most
            of their triangles have. Equal to `labels` for meshes of triangles.
        parts: number of parts.
        initial_parts: parts after the initial stage (SDF, Gaussian mixture, graph cut).
        clusters: Gaussian mixture components used (for the object of the most triangles).
        objects: the mesh's objects, each segmented on its own (1 with objects.enabled False).
        objects_at_scale: of those, the ones rough enough (scan noise) to be read at the scale
            of parts (concavity.noise_angle_deg).
        rays: SDF rays cast, over every object.
        stage: "full" or "initial".
        input: the mesh's name (its path for segment_file()).
        faces, triangles: the input's face and triangle counts.
        part_info: one dict per label: faces (triangles of the repaired mesh), area (mesh units
            squared), convexity (C(P) of the paper's Eq. 5; 1 for a flat or tiny part) and depth
            (fast-marching splits that made it; 0 for an initial part).
        seconds: wall-clock seconds per stage: total, topology, sdf, gmm, graph_cut, parts,
            heuristic.
        heuristic: what the part loop and the final merge did: generations, splits_tried,
            splits_kept, splits_rejected, depth_capped, merges.
        sdf_raw, sdf_normalized: float64 arrays (m,): the shape diameter function per triangle
            in mesh units and normalised to [0, 1] (0 for triangles the repair dropped).
        warnings: what the reader and the repair changed, and what the method met.
        params: the parameters used, {"stage.name": value}, as default_params() lists them.
        premerge_labels: int32 array (m,), per triangle the labels before the final merge
            (0..premerge_parts-1 in order of first appearance); equal to `labels` for the
            initial stage or with merge.enabled False.
        premerge_parts: number of parts before the final merge.
        merges: the final merge's whole hierarchy, down to one part: one dict per step, in
            order, {"a", "b", "score", "kind", "parts"}: part b joins part a (a < b; a part is
            named by its smallest pre-merge label), leaving `parts` parts. kind "boundary":
            the two share a boundary and score is its concavity (the merge.criterion value);
            kind "proximity": they share none and score is (gap + min(size_a, size_b)) / the
            mesh's diagonal (gap the smallest vertex distance between them, size a
            bounding-box diagonal: small, close pieces join first). The first
            `threshold_merges` steps are those the threshold takes; `labels` are the first
            `heuristic["merges"]` steps applied (they differ with parts / min_parts /
            max_parts).
        threshold_merges: the steps the merge threshold alone takes.

    at_parts(n) cuts the hierarchy at n parts without rerunning.

    The segmentation remembers its mesh: evaluate(s, references) and write(path, s) need no
    arrays, and `s.mesh` gives (V, F).
    """

    __slots__ = ("_result", "labels", "face_labels", "parts", "initial_parts", "clusters",
                 "objects", "objects_at_scale", "rays", "stage", "input", "faces",
                 "triangles", "part_info", "seconds", "heuristic", "sdf_raw", "sdf_normalized",
                 "warnings", "params", "premerge_labels", "premerge_parts", "merges",
                 "threshold_merges")

    def __init__(self, result):
        self._result = result
        self.labels = result.triangle_labels
        self.face_labels = result.face_labels
        self.parts = int(result.num_parts)
        self.initial_parts = int(result.initial_parts)
        self.clusters = int(result.clusters)
        self.objects = int(result.objects)
        self.objects_at_scale = int(result.objects_at_scale)
        self.rays = int(result.rays)
        self.stage = result.stage
        self.input = result.input
        self.faces = int(result.faces)
        self.triangles = int(result.triangles)
        self.part_info = result.parts
        self.seconds = result.seconds
        self.heuristic = result.heuristic
        self.sdf_raw = result.sdf_raw
        self.sdf_normalized = result.sdf_normalized
        self.warnings = list(result.warnings)
        self.params = _flatten_json(json.loads(result.params_json))
        self.premerge_labels = result.premerge_labels
        self.premerge_parts = int(result.premerge_parts)
        self.merges = [{"a": a, "b": b, "score": score, "kind": kind, "parts": parts}
                       for a, b, score, kind, parts in result.merges]
        self.threshold_merges = int(result.threshold_merges)

    def at_parts(self, n, *, faces=False):
        """Labels of the merge hierarchy cut at `n` parts, numbered as `labels` are (in
        order of first appearance): an int32 array per triangle, or per face as the input
        counted its faces when `faces` is True. n above premerge_parts gives the labels
        before the merge; at_parts(self.parts) equals `labels`. The hierarchy reaches one part
        for a full-stage result with the merge enabled. Raises ValueError when n < 1."""
        if isinstance(n, (bool, np.bool_)) or not isinstance(n, numbers.Integral):
            raise ValueError(f"n must be a number of parts, not {n!r}")
        if int(n) < 1:
            raise ValueError(f"n must be at least 1, not {n}")
        triangle_labels, face_labels = self._result.labels_at(min(int(n), 2**31 - 1))
        return face_labels if faces else triangle_labels

    @property
    def mesh(self):
        """(V, F) of the mesh segmented: float64 (n, 3) and int32 (m, 3) copies."""
        m = self._result.mesh
        return m.positions(), m.triangles()

    def to_json(self, indent=2):
        """The JSON record `cefm segment --json` prints and `.json` outputs hold: input, faces,
        triangles, stage, clusters, initial_parts, parts, seconds, part_list, warnings,
        parameters, and the merge hierarchy: premerge_parts, threshold_merges, merges_applied,
        merges (as the `merges` attribute; a score that is not finite is null). `indent`
        spaces per level; -1 (or None) puts it on one line."""
        return self._result.to_json(-1 if indent is None else int(indent))

    def __repr__(self):
        return (f"<cefm.Segmentation of {self.input!r}: {self.parts} parts of "
                f"{self.triangles} triangles>")


class SdfValues(tuple):
    """The shape diameter function per triangle, as sdf() returns it (also a 4-tuple).

    Attributes:
        raw: float64 array (m,), in mesh units (0 where the repair dropped a triangle).
        normalized: float64 array (m,), in [0, 1].
        faces_without_hits: triangles whose rays (their own, or on meshes over
            sdf.max_casting_faces those of the nearest casting triangle) all missed (their
            values filled in).
        warnings: list of str.
    """

    __slots__ = ()

    def __new__(cls, raw, normalized, faces_without_hits, warnings):
        return super().__new__(cls, (raw, normalized, int(faces_without_hits), list(warnings)))

    raw = property(lambda self: self[0], doc="float64 (m,), mesh units")
    normalized = property(lambda self: self[1], doc="float64 (m,), in [0, 1]")
    faces_without_hits = property(lambda self: self[2], doc="triangles whose rays all missed")
    warnings = property(lambda self: self[3], doc="list of str")

    def __repr__(self):
        return (f"SdfValues(raw=<{len(self[0])} values>, normalized=<{len(self[1])} values>, "
                f"faces_without_hits={self[2]}, warnings={self[3]!r})")


def _flatten_json(nested):
    """{"sdf": {"rays": 25}, ...} as {"sdf.rays": 25, ...} in param_names() order."""
    flat = {}
    for name in _cefm.param_names():
        stage, member = name.split(".", 1)
        flat[name] = nested[stage][member]
    return flat


# ------------------------------------------------------------------------------------------
# Functions


def read_mesh(path):
    """Read a mesh file: OFF (also COFF, NOFF), OBJ, PLY (ASCII or binary), STL (binary or
    ASCII), glTF or GLB, chosen by the extension (any case).

    Returns (V, F): V float64 (n, 3) vertex positions, F int32 (m, 3) triangles (0-based
    vertex indices), in the order the labels of segment_file() and of the `cefm` command line
    follow. Polygons are fan-triangulated (segment_file()'s `face_labels` are per polygon);
    glTF scenes are read with their node transforms, every triangle primitive in world space.
    STL facets are the rows of F in file order; identical positions become one vertex (in
    order of first appearance) and facet normals are ignored.

    Raises FileNotFoundError when the file does not exist, OSError when it cannot be read,
    ValueError when it is malformed, unsupported or has no known extension (the message
    names the file, the position in it and the problem).
    """
    mesh = _cefm.read_mesh(_path(path))
    return mesh.positions(), mesh.triangles()


def segment(V, F, *, stage="full", clusters="auto", threads=None, params=None, progress=None,
            name="mesh", parts=None, min_parts=None, max_parts=None, cancel=None):
    """Segment the mesh (V, F) into parts with the CEFM method.

    Args:
        V: vertex positions, (n, 3), any floating-point dtype (float32 is read as its exact
            float64 values; float16 and longdouble are converted), C or Fortran order or any
            strided view (read in place, not copied).
        F: triangles, (m, 3) vertex indices in [0, n), any integer dtype (int8..int64,
            uint8..uint64), any order or strides.
        stage: "full" (the whole method, with the final merge) or "initial" (the paper's
            Sec. 3.1 only: SDF, Gaussian mixture, graph cut, connected parts).
        clusters: "auto" (the parameters decide: gmm.clusters, whose default 0 chooses by BIC)
            or the number of Gaussian mixture components, 1..16.
        threads: worker threads; None uses every core. Labels do not depend on it.
        params: parameters over the defaults, by the command line's names:
            {"sdf.rays": 12, "merge.enabled": False} (or nested, {"sdf": {"rays": 12}}); see
            default_params().
        progress: None or a callable(step: str, fraction: float), called on the calling
            thread after each step ("prepare", "sdf", "initial", "parts", "merge"), with the
            fraction of the work done growing to 1. An exception it raises stops the
            segmentation and propagates.
        name: the mesh's name in messages and in the JSON record.
        parts, min_parts, max_parts: None or a count >= 1 (merge.parts, merge.min_parts,
            merge.max_parts): exactly `parts` parts where the mesh allows (fewer before the
            merge: all of them, with a warning), or the merge threshold's count raised to
            min_parts / lowered to max_parts, by cutting the final merge's hierarchy
            elsewhere (Segmentation.merges); max_parts also joins separate pieces, the
            nearest relative to their size first. `parts` cannot be combined with the other
            two. No effect for the initial stage or with merge.enabled False.
        cancel: None or an object with is_set() (a threading.Event), for a caller that runs
            segment() on a thread of its own and stops it from another: once it is set, the
            computation stops within a fraction of a second and KeyboardInterrupt is raised.

    Returns a Segmentation; `.labels` has one int32 label per row of F.

    The mesh is repaired for segmentation first (identical positions welded, degenerate and
    duplicate triangles dropped, non-manifold vertices split), each repair a warning.

    Raises ValueError for bad arrays (shape, an index out of range or negative, a NaN or
    infinite coordinate), a mesh with no usable triangle, an unknown parameter or an invalid
    value (the message names it); KeyboardInterrupt when interrupted (Ctrl-C stops the
    computation within a fraction of a second).
    """
    stage, clusters = _stage(stage), _clusters(clusters)
    threads, p = _threads(threads), _params(params)
    _part_counts(p, parts, min_parts, max_parts)
    mesh = _mesh(V, F, name)
    if cancel is not None and not callable(getattr(cancel, "is_set", None)):
        raise TypeError(f"cancel must have an is_set() method (threading.Event), not {cancel!r}")
    result = _cefm.segment(mesh, p, stage, clusters, threads,
                           _callable_or_none(progress, "progress"), cancel)
    return Segmentation(result)


def segment_file(path, outputs=(), *, stage="full", clusters="auto", threads=None, params=None,
                 progress=None, color_parts=False, primitive_per_part=False, node_per_part=False,
                 parts=None, min_parts=None, max_parts=None):
    """Read a mesh file, segment it and write the outputs, as `cefm segment PATH -o ...` does.

    The file is read by cefm's own reader (the formats of read_mesh()), so a .glb or .gltf
    output of a glTF input keeps the input's scene, materials and animations. Outputs are
    written only once the segmentation succeeded, each atomically (no partial file is ever
    left, also when interrupted). `outputs` is a path or a list of paths whose extension picks
    the format (see write()); the other arguments are segment()'s and write()'s.

    Returns the Segmentation: `.labels` per triangle of read_mesh(path)'s F, `.face_labels`
    per face as the file counts them (what the .seg output holds).

    Raises what read_mesh(), segment() and write() raise; an unknown output format, a
    missing output folder or primitive_per_part with node_per_part is reported before
    anything is computed.
    """
    path = _path(path)
    outs = _check_outputs(outputs)
    stage, clusters = _stage(stage), _clusters(clusters)
    threads, p = _threads(threads), _params(params)
    _part_counts(p, parts, min_parts, max_parts)
    result = _cefm.segment_file(path, outs, p, stage, clusters, threads, bool(color_parts),
                                bool(primitive_per_part), bool(node_per_part),
                                _callable_or_none(progress, "progress"))
    return Segmentation(result)


def sdf(V, F, *, threads=None, params=None, progress=None, name="mesh"):
    """The shape diameter function alone (the method's first step) on the mesh (V, F).

    The mesh is repaired as segment() repairs it; values are per row of F. Uses the "sdf.*"
    and "repair.*" parameters; the other arguments are segment()'s.

    Returns SdfValues (raw, normalized, faces_without_hits, warnings), also a 4-tuple.
    """
    threads, p = _threads(threads), _params(params)
    mesh = _mesh(V, F, name)
    raw, normalized, missed, warnings = _cefm.sdf(mesh, p, threads,
                                                  _callable_or_none(progress, "progress"))
    return SdfValues(raw, normalized, missed, warnings)


def _mesh_of(mesh):
    """The library's mesh of a `mesh=` argument: (V, F) or a Segmentation."""
    if isinstance(mesh, Segmentation):
        return mesh._result.mesh
    try:
        V, F = mesh
    except (TypeError, ValueError):
        raise ValueError("mesh must be (V, F) or a Segmentation") from None
    return _mesh(V, F)


def evaluate(labels, references, *, mesh=None):
    """Score a segmentation against references with the Princeton Segmentation Benchmark's
    metrics (computed as the benchmark's own evaluator computes them).

    Args:
        labels: a Segmentation (which knows its mesh), or one integer label per triangle
            together with `mesh`.
        references: one labelling or a list of them (arrays, or Segmentations for their
            labels), one label per triangle; a 2-D array is one reference per row.
        mesh: (V, F) of the mesh the labels are of (or a Segmentation of it). Needed when
            `labels` is an array.

    Returns {"references": [scores, ...], "mean": scores}, the keys of `cefm eval --json`,
    where scores is a dict of cd (cut discrepancy; None when either side has no cut), hd
    (Hamming distance), rm (missing rate), rf (false-alarm rate), ri (1 - Rand index), gce,
    lce (consistency errors by area), gce_faces, lce_faces (by face counts). All are
    lower-is-better and 0 for identical labellings; the mean's cd is over the references that
    have one.

    Raises ValueError when there is no mesh, no reference, or a labelling's length is not the
    triangle count.
    """
    if isinstance(labels, Segmentation):
        if mesh is not None:
            raise ValueError("evaluate: give mesh only with a label array, not a Segmentation")
        m = labels._result.mesh
        seg = _labels(labels.labels)
    else:
        if mesh is None:
            raise ValueError("evaluate: the metrics need the mesh: pass a Segmentation, or "
                             "the labels with mesh=(V, F)")
        m = _mesh_of(mesh)
        seg = _labels(labels)
    if isinstance(references, Segmentation):
        references = [references]
    elif isinstance(references, np.ndarray) and references.ndim == 1:
        references = [references]
    elif isinstance(references, np.ndarray) and references.ndim == 2:
        references = list(references)
    else:
        references = list(references)
        if references and isinstance(references[0], numbers.Integral):
            references = [references]
    refs = [_labels(r.labels if isinstance(r, Segmentation) else r, "a reference")
            for r in references]
    each, mean = _cefm.evaluate(m, seg, refs)
    return {"references": [json.loads(s) for s in each], "mean": json.loads(mean)}


def write(path, *args, color_parts=False, primitive_per_part=False, node_per_part=False):
    """Write a segmentation to a file whose extension picks the format (any case).

        write(path, V, F, labels)      # one label per row of F (non-negative integers)
        write(path, V, F, segmentation)
        write(path, segmentation)      # the segmentation's own mesh

    Formats:
        .seg   one label per face, one a line (the PSB format);
        .ply   binary PLY: double positions, per-face colour, an int `segment` property;
        .obj   one group and material per part, with <stem>.mtl beside it;
        .glb, .gltf  glTF with the labels as an EXT_mesh_features feature ID on every
               primitive: for a segmentation of a glTF file (segment_file()), the input's
               scene; else the mesh as one node. color_parts adds a COLOR_0 per part;
               primitive_per_part writes one coloured primitive per part instead;
               node_per_part writes each part of each mesh instance as a child node and
               mesh of its own, named "<node>.part<N>" (N the label), keeping the input's
               materials, attributes, skin and morph targets (see the README's glTF
               section); primitive_per_part and node_per_part exclude each other;
        .json  the segmentation's record (needs a Segmentation, not labels).

    Every file is written atomically (a temporary file renamed over the target), so no
    reader ever sees a partial file.

    Raises ValueError for an unknown extension, labels that do not fit the mesh, .json
    without a Segmentation or primitive_per_part with node_per_part; FileNotFoundError when
    the folder does not exist; OSError when the file cannot be written.
    """
    path = _path(path)
    gltf = (bool(color_parts), bool(primitive_per_part), bool(node_per_part))
    if len(args) == 1 and isinstance(args[0], Segmentation):
        _cefm.write_result(path, args[0]._result, *gltf)
        return
    if len(args) != 3:
        raise TypeError("write takes (path, V, F, labels) or (path, segmentation)")
    V, F, labels = args
    mesh = _mesh(V, F)
    if isinstance(labels, Segmentation):
        if os.path.splitext(path)[1].lower() == ".json":
            _cefm.write_result(path, labels._result, *gltf)
            return
        labels = labels.labels
    _cefm.write_labels_of(path, mesh, _labels(labels), *gltf)


def batch(paths, out_dir, formats=("seg",), threads=None, *, manifest=None, stage="full",
          params=None, shard=(0, 1), skip_existing=False, report=None, max_in_flight=4,
          color_parts=False, primitive_per_part=False, node_per_part=False, progress=None,
          executor=None, task_size=1):
    """Segment many mesh files at once, as `cefm batch` does, writing each one's outputs.

    Args:
        paths: files or folders (searched recursively for .off .obj .ply .stl .gltf .glb), or
            one such path.
        out_dir: outputs go to <out_dir>/<stem>.<format> (the folder is created).
        formats: any of "seg", "ply", "obj", "glb", "json".
        threads: worker threads; None uses every core.
        manifest: a file listing more paths, one a line (# comments).
        stage, params: as for segment().
        shard: (index, count): take the inputs whose position in the sorted list is index
            modulo count.
        skip_existing: skip inputs whose outputs all exist (resumes an interrupted run).
        report: an NDJSON file each record is appended to as it finishes.
        max_in_flight: meshes loaded at once (memory stays flat however long the list is).
        color_parts, primitive_per_part, node_per_part: for glb outputs, as for write().
        progress: None or a callable(record: dict, done: int, total: int), called on the
            calling thread as each input finishes; `total` is the number of inputs this run
            segments (its shard, less the skipped ones).
        executor: None (this process), a concurrent.futures.Executor (a
            ProcessPoolExecutor, say) or a dask.distributed.Client: one task per
            `task_size` inputs, each a batch() of its own in the executor's worker, writing
            into out_dir (which every worker must see: a shared folder on a cluster). The
            outputs, the records and skip_existing are those of a local run; the report is
            written here as the tasks finish. A task that fails as a whole (its worker lost
            beyond the engine's retries) gives each of its inputs a failed record (exit_code
            5) and the other tasks go on; writes are atomic, so a killed worker leaves no
            partial file, and its retry (Dask retries a task whose worker died) removes the
            temporary files the killed one left.
        task_size: inputs per task with an executor (1: one task per mesh).

    Meshes are processed concurrently, largest first; each mesh's labels equal segment()'s.
    A failing input does not stop the others: it becomes a record with status "failed".

    Returns the report records in order of completion, as dicts: input, outputs, status
    ("ok" or "failed"), and faces, parts, seconds, warnings when ok, or exit_code (the
    command line's) and error when failed.

    Raises ValueError for an unknown format, a bad shard, primitive_per_part with
    node_per_part or no input at all;
    FileNotFoundError for a missing manifest; OSError when out_dir or the report cannot be
    created; KeyboardInterrupt when interrupted (inputs not yet started are skipped, those
    running are stopped; every output written is whole).
    """
    if isinstance(paths, (str, bytes, os.PathLike)):
        paths = [paths]
    inputs = [_path(p, "an input") for p in paths]
    out = _path(out_dir, "out_dir")
    if isinstance(formats, str):
        formats = [formats]
    formats = [str(f) for f in formats]
    for f in formats:
        if f not in _BATCH_FORMATS:
            raise ValueError(f"batch: unknown format {f!r} ({' '.join(_BATCH_FORMATS)})")
    try:
        index, count = (int(x) for x in shard)
    except (TypeError, ValueError):
        raise ValueError(f"shard must be (index, count), not {shard!r}") from None
    if count < 1 or not 0 <= index < count:
        raise ValueError(f"shard {index}/{count}: need 0 <= index < count")
    stage, threads, p = _stage(stage), _threads(threads), _params(params)
    manifest = "" if manifest is None else _path(manifest, "manifest")
    report = "" if report is None else _path(report, "report")
    progress = _callable_or_none(progress, "progress")

    if executor is not None:
        if primitive_per_part and node_per_part:
            raise ValueError("primitive_per_part and node_per_part exclude each other")
        return _batch_on(executor, inputs, manifest or None, out, formats, (index, count),
                         bool(skip_existing), report, progress, int(task_size), {
                             "threads": threads, "stage": stage, "params": params,
                             "max_in_flight": int(max_in_flight),
                             "color_parts": bool(color_parts),
                             "primitive_per_part": bool(primitive_per_part),
                             "node_per_part": bool(node_per_part)})

    on_record = None
    if progress is not None:
        todo = _shard_todo(inputs, manifest or None, out, formats, (index, count), skip_existing)
        total, done = len(todo), 0

        def on_record(line):
            nonlocal done
            done += 1
            progress(json.loads(line), done, total)

    lines = _cefm.batch(inputs, manifest, out, formats, index, count, bool(skip_existing),
                        report, p, stage, bool(color_parts), bool(primitive_per_part),
                        bool(node_per_part), int(max_in_flight), threads, on_record)
    return [json.loads(line) for line in lines]


def _shard_todo(inputs, manifest, out, formats, shard, skip_existing):
    """The inputs a batch of this shard segments: its share of the sorted list, less those
    whose outputs all exist when skip_existing (what the library's batch skips)."""
    index, count = shard
    todo = collect_inputs(inputs, manifest)[index::count]
    if skip_existing:
        def done_already(p):
            stem = os.path.splitext(os.path.basename(p))[0]
            return all(os.path.exists(os.path.join(out, f"{stem}.{f}")) for f in formats)
        todo = [p for p in todo if not done_already(p)]
    return todo


def _batch_task(inputs, out_dir, formats, skip_existing, options):
    """One task of batch(executor=...): a local batch() of `inputs`, its records returned."""
    return batch(inputs, out_dir, formats, skip_existing=skip_existing, **options)


def _is_dask_client(executor):
    return type(executor).__module__.split(".")[0] == "distributed"


def _batch_on(executor, inputs, manifest, out, formats, shard, skip_existing, report, progress,
              task_size, options):
    """batch() over an executor's workers (see batch())."""
    if task_size < 1:
        raise ValueError(f"task_size must be at least 1, not {task_size}")
    if not callable(getattr(executor, "submit", None)):
        raise TypeError(f"executor must be a concurrent.futures.Executor or a "
                        f"dask.distributed.Client, not {executor!r}")
    index, count = shard
    os.makedirs(out, exist_ok=True)
    todo = _shard_todo(inputs, manifest, out, formats, shard, skip_existing)
    # Largest files first, as a local run orders them, so that a big mesh does not start last.
    todo.sort(key=lambda p: -(os.path.getsize(p) if os.path.isfile(p) else 0))
    chunks = [todo[i:i + task_size] for i in range(0, len(todo), task_size)]
    dask = _is_dask_client(executor)
    futures = {}
    for chunk in chunks:
        args = (_batch_task, chunk, out, list(formats), skip_existing, options)
        # Dask: a task is retried when its worker dies (pure=False: never shared or cached).
        f = executor.submit(*args, pure=False, retries=2) if dask else executor.submit(*args)
        futures[f] = chunk
    if dask:
        from distributed import as_completed
    else:
        from concurrent.futures import as_completed
    report_file = open(report, "a", encoding="utf-8") if report else None
    records, done = [], 0
    try:
        for f in as_completed(list(futures)):
            try:
                got = f.result()
            except KeyboardInterrupt:
                raise
            except BaseException as e:  # the task as a whole: its worker, pickling, the engine
                got = [{"input": p, "outputs": [], "status": "failed", "exit_code": 5,
                        "error": f"{p}: the task segmenting it failed: "
                                 f"{type(e).__name__}: {e}"} for p in futures[f]]
            for record in got:
                records.append(record)
                done += 1
                if report_file is not None:
                    report_file.write(json.dumps(record, separators=(",", ":")) + "\n")
                    report_file.flush()
                if progress is not None:
                    progress(record, done, len(todo))
    except KeyboardInterrupt:
        for f in futures:
            f.cancel()
        raise
    finally:
        if report_file is not None:
            report_file.close()
    return records


def collect_inputs(paths, manifest=None):
    """The mesh files batch() would take: files as given (a missing one is kept: it fails as
    its own input), folders searched recursively for .off .obj .ply .stl .gltf .glb (any
    case), and the lines of `manifest`; sorted, without duplicates. Raises ValueError when the
    list is empty."""
    if isinstance(paths, (str, bytes, os.PathLike)):
        paths = [paths]
    return _cefm.collect_inputs([_path(p, "an input") for p in paths],
                                "" if manifest is None else _path(manifest, "manifest"))


def read_labels(path, count=None):
    """Read a .seg file (one integer label a line, the PSB format) as an int32 array. With
    `count`, a file holding another number of labels raises ValueError."""
    return _cefm.read_labels(_path(path), -1 if count is None else int(count))


def inspect(V, F):
    """What the mesh (V, F) is made of, as `cefm info` reports it: vertices, triangles, faces,
    edges, components, boundary_edges, non_manifold_edges, non_manifold_vertices,
    degenerate_faces, duplicate_faces, unreferenced_vertices, euler_characteristic, genus
    (-1 when open or non-manifold), closed, manifold, bbox_min, bbox_max, bbox_diagonal,
    surface_area."""
    return _cefm.inspect(_mesh(V, F))


def default_params():
    """Every parameter and its default, {"stage.name": value}, in the order of
    `cefm segment --print-params` (enums as their integer values). Any of these names may be
    given to segment(params=...)."""
    return _flatten_json(json.loads(_cefm.Params().to_json()))


def part_colors(count):
    """The colours cefm's outputs give labels 0..count-1 (PLY, OBJ/MTL, glTF, `cefm view`):
    a uint8 array (count, 3) of sRGB values. Raises ValueError for a negative count."""
    if isinstance(count, (bool, np.bool_)) or not isinstance(count, numbers.Integral):
        raise ValueError(f"count must be a number of labels, not {count!r}")
    if not 0 <= int(count) <= 2**31 - 1:
        raise ValueError(f"count must be between 0 and 2^31-1, not {count}")
    return _cefm.part_colors(int(count))


def param_names():
    """Every parameter's name, "stage.name", in default_params()'s order."""
    return list(_cefm.param_names())


# Public objects name the package they are used from, for help(), reprs and pickling.
for _name in __all__:
    _obj = globals()[_name]
    if getattr(_obj, "__module__", None) == __name__:
        _obj.__module__ = "cefm"
del _name, _obj

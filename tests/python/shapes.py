"""Test meshes built with numpy alone, each with outward-facing triangles."""

import numpy as np

_T = (1.0 + 5.0 ** 0.5) / 2.0
_ICOSAHEDRON_V = np.array(
    [[-1, _T, 0], [1, _T, 0], [-1, -_T, 0], [1, -_T, 0], [0, -1, _T], [0, 1, _T],
     [0, -1, -_T], [0, 1, -_T], [_T, 0, -1], [_T, 0, 1], [-_T, 0, -1], [-_T, 0, 1]], float)
_ICOSAHEDRON_F = np.array(
    [[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9], [5, 11, 4],
     [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
     [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]], np.int64)


def icosphere(level, radius=1.0, center=(0.0, 0.0, 0.0)):
    """A sphere: the icosahedron with every triangle split in four `level` times (20 * 4**level
    triangles), new vertices pushed onto the sphere."""
    V = _ICOSAHEDRON_V / np.linalg.norm(_ICOSAHEDRON_V, axis=1, keepdims=True)
    F = _ICOSAHEDRON_F
    for _ in range(level):
        m = len(F)
        a, b = F.ravel(), F[:, [1, 2, 0]].ravel()  # edges (0,1) (1,2) (2,0) of each face
        key = np.minimum(a, b) * len(V) + np.maximum(a, b)
        unique, inverse = np.unique(key, return_inverse=True)
        lo, hi = unique // len(V), unique % len(V)
        mid = V[lo] + V[hi]
        mid /= np.linalg.norm(mid, axis=1, keepdims=True)
        e = (len(V) + inverse).reshape(m, 3)  # midpoints of edges 01, 12, 20
        V = np.vstack([V, mid])
        F = np.concatenate([
            np.stack([F[:, 0], e[:, 0], e[:, 2]], axis=1),
            np.stack([F[:, 1], e[:, 1], e[:, 0]], axis=1),
            np.stack([F[:, 2], e[:, 2], e[:, 1]], axis=1),
            e,
        ])
    return V * radius + np.asarray(center, float), F.astype(np.int32)


def concatenate(*meshes):
    """One mesh of several (V, F), vertex indices shifted."""
    Vs, Fs, offset = [], [], 0
    for V, F in meshes:
        Vs.append(V)
        Fs.append(F + offset)
        offset += len(V)
    return np.vstack(Vs), np.vstack(Fs).astype(np.int32)


def two_spheres(level=3):
    """Two separate spheres, radius 1 at the origin and 0.6 at x = 2.5."""
    return concatenate(icosphere(level), icosphere(level, 0.6, (2.5, 0.0, 0.0)))


def revolution(radius, x0, x1, rings, around):
    """A closed surface of revolution about the x axis from x0 to x1, radius(t) for t in
    [0, 1]: `rings` rings of `around` vertices between two poles."""
    t = np.arange(1, rings + 1) / (rings + 1)
    a = 2 * np.pi * np.arange(around) / around
    r = radius(t)
    ring = np.stack([np.repeat(x0 + t * (x1 - x0), around),
                     np.outer(r, np.cos(a)).ravel(), np.outer(r, np.sin(a)).ravel()], axis=1)
    V = np.vstack([[x0, 0, 0], ring, [x1, 0, 0]])
    last = len(V) - 1

    def at(i, k):  # vertex k of ring i (1-based rings)
        return 1 + (i - 1) * around + (k % around)

    k = np.arange(around)
    faces = [np.stack([np.zeros(around, int), at(1, k + 1), at(1, k)], axis=1)]
    for i in range(1, rings):
        faces.append(np.stack([at(i, k), at(i + 1, k + 1), at(i + 1, k)], axis=1))
        faces.append(np.stack([at(i, k), at(i, k + 1), at(i + 1, k + 1)], axis=1))
    faces.append(np.stack([np.full(around, last), at(rings, k), at(rings, k + 1)], axis=1))
    return V, np.vstack(faces).astype(np.int32)


def dumbbell(rings=120, around=48):
    """Two bulbs joined by a thin neck along x in [0, 6]: three obvious parts."""
    def radius(t):
        left = np.where(t < 0.4, np.sin(np.pi * t / 0.4), 0.0)
        right = np.where(t > 0.6, np.sin(np.pi * (t - 0.6) / 0.4), 0.0)
        return 0.15 + 0.85 * (left + right)
    return revolution(radius, 0.0, 6.0, rings, around)


def dumbbell_reference(V, F):
    """The dumbbell's obvious parts by the x of each triangle's centroid: 0 left bulb,
    1 neck, 2 right bulb."""
    x = V[F].mean(axis=1)[:, 0]
    return np.where(x < 2.4, 0, np.where(x > 3.6, 2, 1)).astype(np.int32)


def signed_volume(V, F):
    """The enclosed volume, positive when the triangles face outwards."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0)


def quad_dumbbell(rings=60, around=24):
    """The dumbbell's bulbs and neck as polygons: quads around, and each end closed by one
    polygon of `around` corners (for polygon readers and fans). Returns V (float32 values, so
    that text written with repr() reads back exactly in float32 and float64 alike) and the
    polygons as lists of vertex indices."""
    def radius(t):
        left = np.where(t < 0.4, np.sin(np.pi * t / 0.4), 0.0)
        right = np.where(t > 0.6, np.sin(np.pi * (t - 0.6) / 0.4), 0.0)
        return 0.15 + 0.85 * (left + right)
    t = np.linspace(0.02, 0.98, rings)
    a = 2 * np.pi * np.arange(around) / around
    r = radius(t)
    V = np.stack([np.repeat(6.0 * t, around), np.outer(r, np.cos(a)).ravel(),
                  np.outer(r, np.sin(a)).ravel()], axis=1).astype(np.float32)
    polygons = [list(range(around - 1, -1, -1))]
    for i in range(rings - 1):
        for k in range(around):
            k1 = (k + 1) % around
            polygons.append([i * around + k, i * around + k1, (i + 1) * around + k1,
                             (i + 1) * around + k])
    polygons.append([(rings - 1) * around + k for k in range(around)])
    return V, polygons


def write_obj(path, V, polygons):
    """An OBJ of the polygons, coordinates written so that they read back exactly."""
    lines = ["v %r %r %r" % tuple(float(c) for c in v) for v in np.asarray(V)]
    lines += ["f " + " ".join(str(i + 1) for i in p) for p in polygons]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def write_ply(path, V, polygons):
    """An ASCII PLY of the polygons, coordinates written so that they read back exactly."""
    head = ["ply", "format ascii 1.0", f"element vertex {len(V)}", "property float x",
            "property float y", "property float z", f"element face {len(polygons)}",
            "property list uchar int vertex_indices", "end_header"]
    lines = head + ["%r %r %r" % tuple(float(c) for c in v) for v in np.asarray(V)]
    lines += [" ".join(str(x) for x in [len(p)] + list(p)) for p in polygons]
    with open(path, "w") as f:
        f.write("\n".join(lines) + "\n")


def write_stl(path, V, F, ascii=False, header=b"cefm test"):
    """An STL of the triangles F, written here byte by byte: binary (an 80-byte header, the
    count, per triangle a normal, the corners as little-endian float32 and a 2-byte attribute;
    V should hold float32 values so that nothing is rounded) or ASCII (coordinates written so
    that they read back exactly). Normals are left zero: readers must not need them."""
    V, F = np.asarray(V, np.float64), np.asarray(F, np.int64)
    if ascii:
        lines = ["solid cefm_test"]
        for tri in F:
            lines += ["facet normal 0 0 0", "outer loop"]
            lines += ["vertex %r %r %r" % tuple(float(c) for c in V[i]) for i in tri]
            lines += ["endloop", "endfacet"]
        lines.append("endsolid cefm_test")
        with open(path, "w") as f:
            f.write("\n".join(lines) + "\n")
        return
    records = np.zeros(len(F), dtype=[("normal", "<f4", 3), ("corners", "<f4", (3, 3)),
                                      ("attribute", "<u2")])
    records["corners"] = V[F]
    with open(path, "wb") as f:
        f.write(header[:80].ljust(80, b"\0"))
        f.write(np.uint32(len(F)).astype("<u4").tobytes())
        f.write(records.tobytes())


def first_appearance(V, F):
    """(V, F) with the vertices renumbered in the order the triangles first use them (what
    an STL reader that welds by position gives back), unused vertices dropped."""
    F = np.asarray(F)
    _, first = np.unique(F.ravel(), return_index=True)
    order = F.ravel()[np.sort(first)]
    new = np.empty(len(V), np.int64)
    new[order] = np.arange(len(order))
    return np.asarray(V)[order], new[F].astype(np.int32)

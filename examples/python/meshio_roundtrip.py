#!/usr/bin/env python3
"""meshio_roundtrip.py: meshes in and out through meshio (Debian: python3-meshio).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/meshio_roundtrip.py [MESH] [OUT]

meshio reads MESH (STL, OFF, OBJ, PLY, VTK, VTU, Gmsh, ... anything meshio knows), its
triangles (and quads, split in two) go to cefm.segment, and the parts come back as the cell
data "part" of a meshio mesh written to OUT (default: MESH's name with .parts.vtu; any format
meshio writes with cell data, e.g. .vtu or .vtk for ParaView). Without MESH a small sphere
is made with meshio first, written as STL and read back.
"""

import os
import sys
import tempfile

import meshio
import numpy as np

import cefm


def triangles_of(mesh):
    """Every triangle of a meshio mesh, quads split along a diagonal."""
    parts = []
    for block in mesh.cells:
        if block.type == "triangle":
            parts.append(block.data)
        elif block.type == "quad":
            q = block.data
            parts.append(np.concatenate([q[:, [0, 1, 2]], q[:, [0, 2, 3]]]))
    if not parts:
        raise SystemExit("no triangles or quads in the mesh")
    return np.concatenate(parts)


def octahedron_sphere(level=4):
    """A sphere as a subdivided octahedron, outward-facing (a stand-in input)."""
    V = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]], float)
    F = np.array([[0, 2, 4], [2, 1, 4], [1, 3, 4], [3, 0, 4],
                  [2, 0, 5], [1, 2, 5], [3, 1, 5], [0, 3, 5]])
    for _ in range(level):
        edges = {}
        def mid(a, b):
            key = (min(a, b), max(a, b))
            if key not in edges:
                edges[key] = len(V) + len(edges)
            return edges[key]
        new = []
        for a, b, c in F:
            ab, bc, ca = mid(a, b), mid(b, c), mid(c, a)
            new += [(a, ab, ca), (b, bc, ab), (c, ca, bc), (ab, bc, ca)]
        pts = np.array([(V[a] + V[b]) / 2 for a, b in edges])
        V = np.vstack([V, pts / np.linalg.norm(pts, axis=1, keepdims=True)])
        F = np.array(new)
    return V, F


def main(argv):
    if len(argv) >= 2:
        return roundtrip(argv[1], argv[2] if len(argv) >= 3 else None)
    with tempfile.TemporaryDirectory() as tmp:
        V, F = octahedron_sphere()
        path = os.path.join(tmp, "sphere.stl")
        meshio.write(path, meshio.Mesh(V, [("triangle", F)]))
        return roundtrip(path, argv[2] if len(argv) >= 3 else None)


def roundtrip(path, out):
    if out is None:
        out = os.path.splitext(os.path.basename(path))[0] + ".parts.vtu"
    mesh = meshio.read(path)
    F = triangles_of(mesh)
    s = cefm.segment(mesh.points, F)  # meshio's points: float64; cells: int64 or int32
    print(f"{path}: {len(F)} triangles, {s.parts} parts")

    meshio.write(out, meshio.Mesh(mesh.points, [("triangle", F)],
                                  cell_data={"part": [s.labels]}))
    back = meshio.read(out)
    assert np.array_equal(back.cell_data["part"][0], s.labels), "labels changed on the way"
    print(f"{out}: written with cell data 'part' and read back")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

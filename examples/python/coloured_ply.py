#!/usr/bin/env python3
"""coloured_ply.py: segment a mesh file and write its parts as a coloured PLY.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/coloured_ply.py MESH [OUT.ply]

MESH is any file cefm reads (OFF, OBJ, PLY, STL, glTF, GLB); OUT.ply (default: MESH's name with
.parts.ply, in the current folder) is a binary PLY with a colour and an integer `segment`
property per face, which MeshLab, Blender and CloudCompare show in colour. Without MESH, a
small built-in shape (two boxes joined by a bar) is segmented.
"""

import os
import sys

import numpy as np

import cefm


def box(lo, hi):
    """An axis-aligned box as 8 vertices and 12 outward-facing triangles."""
    corners = np.array([[x, y, z] for z in (0, 1) for y in (0, 1) for x in (0, 1)], float)
    V = np.asarray(lo) + corners * (np.asarray(hi) - np.asarray(lo))
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    F = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    return V, np.array(F)


def main(argv):
    if len(argv) > 3:
        print(__doc__, file=sys.stderr)
        return 2
    if len(argv) >= 2:
        V, F = cefm.read_mesh(argv[1])
        stem = os.path.splitext(os.path.basename(argv[1]))[0]
    else:
        # Built-in: the boxes are separate surfaces, so each is a part of its own.
        parts = [box((0, 0, 0), (1, 1, 1)), box((1.5, 0.4, 0.4), (3.5, 0.6, 0.6)),
                 box((4, 0, 0), (5, 1, 1))]
        V = np.vstack([p[0] for p in parts])
        F = np.vstack([p[1] + 8 * i for i, p in enumerate(parts)])
        stem = "boxes"
    out = argv[2] if len(argv) == 3 else f"{stem}.parts.ply"

    s = cefm.segment(V, F)
    cefm.write(out, V, F, s.labels)
    sizes = np.bincount(s.labels)
    print(f"{out}: {len(F)} triangles in {s.parts} parts (largest {sizes.max()}, "
          f"smallest {sizes.min()} triangles)")
    for w in s.warnings:
        print(f"warning: {w}", file=sys.stderr)

    # The file holds the mesh as it was given, one label per triangle.
    V2, F2 = cefm.read_mesh(out)
    assert np.array_equal(V2, V) and np.array_equal(F2, F), "the PLY does not hold the mesh"
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

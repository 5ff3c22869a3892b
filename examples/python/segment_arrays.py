#!/usr/bin/env python3
"""segment_arrays.py: a mesh built with numpy alone, segmented, and scored against the parts
it obviously has.

The shape is a dumbbell: two bulbs joined by a thin neck, a surface of revolution about the
x axis. cefm.segment takes the vertex and triangle arrays as they are (any float and integer
types, any memory layout) and returns one label per triangle.

    PYTHONPATH=build/python /usr/bin/python3 examples/python/segment_arrays.py
"""

import sys

import numpy as np

import cefm


def dumbbell(rings=120, around=48):
    """Vertices (n, 3) and outward-facing triangles (m, 3) of the dumbbell along x in [0, 6]."""
    t = np.arange(1, rings + 1) / (rings + 1)
    left = np.where(t < 0.4, np.sin(np.pi * t / 0.4), 0.0)
    right = np.where(t > 0.6, np.sin(np.pi * (t - 0.6) / 0.4), 0.0)
    r = 0.15 + 0.85 * (left + right)
    a = 2 * np.pi * np.arange(around) / around
    rings_xyz = np.stack([np.repeat(6.0 * t, around), np.outer(r, np.cos(a)).ravel(),
                          np.outer(r, np.sin(a)).ravel()], axis=1)
    V = np.vstack([[0.0, 0.0, 0.0], rings_xyz, [6.0, 0.0, 0.0]])

    k = np.arange(around)
    def at(i, j):  # vertex j of ring i (1-based), wrapping around
        return 1 + (i - 1) * around + j % around
    F = [np.stack([np.zeros(around, int), at(1, k + 1), at(1, k)], axis=1)]
    for i in range(1, rings):
        F.append(np.stack([at(i, k), at(i + 1, k + 1), at(i + 1, k)], axis=1))
        F.append(np.stack([at(i, k), at(i, k + 1), at(i + 1, k + 1)], axis=1))
    F.append(np.stack([np.full(around, len(V) - 1), at(rings, k), at(rings, k + 1)], axis=1))
    return V, np.vstack(F)


def main():
    V, F = dumbbell()
    print(f"dumbbell: {len(V)} vertices, {len(F)} triangles")

    def progress(step, fraction):
        print(f"  {step:8s} {100 * fraction:5.1f}%")

    s = cefm.segment(V, F, threads=2, progress=progress)
    print(f"{s.parts} parts in {s.seconds['total']:.2f} s:")
    for label, part in enumerate(s.part_info):
        print(f"  part {label}: {part['faces']} triangles, area {part['area']:.3f}, "
              f"convexity {part['convexity']:.3f}")

    # The obvious answer, by the x of each triangle's centroid: left bulb, neck, right bulb.
    x = V[F].mean(axis=1)[:, 0]
    obvious = np.where(x < 2.4, 0, np.where(x > 3.6, 2, 1))
    scores = cefm.evaluate(s, obvious)["mean"]
    print(f"against the three obvious parts: 1 - Rand index {scores['ri']:.4f}, "
          f"Hamming distance {scores['hd']:.4f}")
    return 0 if s.parts >= 3 and scores["ri"] < 0.1 else 1


if __name__ == "__main__":
    sys.exit(main())

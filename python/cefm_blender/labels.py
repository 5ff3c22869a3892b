"""Labels between Blender's polygons and cefm's triangles, without Blender.

cefm reads a polygon by fanning it from its first corner (OFF, OBJ and PLY alike) and gives the
polygon the label most of its triangles have, the smallest such label on a tie. The functions
here do the same for a Blender mesh's polygons, so the add-on's labels are the command line's
for the same file, and cut the merge hierarchy a Segmentation carries at any part count, as
Segmentation.at_parts() does, from the arrays the add-on keeps on the mesh.
"""

import numpy as np


def fan_triangles(loop_vertices, loop_starts, loop_totals):
    """Triangles of polygons given as Blender stores them (each polygon's corners are
    loop_vertices[start:start + total]): an int32 array (T, 3) of vertex indices and, per
    triangle, the polygon it came from (int32, T). Polygons with fewer than three corners give
    no triangle."""
    loop_vertices = np.asarray(loop_vertices, np.int64)
    starts = np.asarray(loop_starts, np.int64)
    counts = np.maximum(np.asarray(loop_totals, np.int64) - 2, 0)
    total = int(counts.sum())
    polygon = np.repeat(np.arange(len(starts), dtype=np.int64), counts)
    # Position of each triangle within its polygon's fan: 1 .. total-2.
    first = np.cumsum(counts) - counts
    step = np.arange(total, dtype=np.int64) - np.repeat(first, counts) + 1
    base = starts[polygon]
    triangles = np.stack([loop_vertices[base], loop_vertices[base + step],
                          loop_vertices[base + step + 1]], axis=1)
    return triangles.astype(np.int32), polygon.astype(np.int32)


def face_labels(triangle_labels, triangle_face, faces):
    """One label per polygon from one per triangle: the label most of the polygon's
    triangles have, the smallest of them on a tie; 0 for a polygon without triangles."""
    triangle_labels = np.asarray(triangle_labels, np.int64)
    triangle_face = np.asarray(triangle_face, np.int64)
    out = np.zeros(int(faces), np.int32)
    if len(triangle_labels) == 0:
        return out
    span = int(triangle_labels.max()) + 1
    pairs, counts = np.unique(triangle_face * span + triangle_labels, return_counts=True)
    face, label = pairs // span, pairs % span
    # Per face: the largest count first, then the smallest label.
    order = np.lexsort((label, -counts, face))
    face, label = face[order], label[order]
    first = np.ones(len(face), bool)
    first[1:] = face[1:] != face[:-1]
    out[face[first]] = label[first]
    return out


def in_order_of_appearance(labels):
    """The same partition with labels renumbered 0, 1, ... in order of first appearance."""
    labels = np.asarray(labels, np.int64)
    if len(labels) == 0:
        return labels.astype(np.int32)
    values, first, inverse = np.unique(labels, return_index=True, return_inverse=True)
    rank = np.empty(len(values), np.int64)
    rank[np.argsort(first, kind="stable")] = np.arange(len(values))
    return rank[inverse].astype(np.int32)


def labels_at(premerge_labels, merges, parts):
    """Per triangle, the labels of the merge hierarchy cut at `parts` parts.

    premerge_labels: per triangle, the labels before the final merge (0..P-1);
    merges: the hierarchy as rows (a, b, parts_after): part b joins part a, a part being named
    by its smallest pre-merge label. Every step that leaves at least `parts` parts is applied;
    labels run 0.. in order of first appearance, as Segmentation.at_parts() numbers them."""
    premerge = np.asarray(premerge_labels, np.int64)
    if len(premerge) == 0:
        return premerge.astype(np.int32)
    size = int(premerge.max()) + 1
    parent = np.arange(size, dtype=np.int64)
    for a, b, after in np.asarray(merges, np.int64).reshape(-1, 3):
        if after < parts:
            break
        if 0 <= a < b < size:
            parent[b] = a
    # Parents are smaller than their children: one ascending pass finds every root.
    for x in range(size):
        parent[x] = parent[parent[x]]
    return in_order_of_appearance(parent[premerge])


def srgb_to_linear(rgb8):
    """8-bit sRGB colours (n, 3) as linear floats in [0, 1], what Blender's colour
    properties hold."""
    c = np.asarray(rgb8, np.float64) / 255.0
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)

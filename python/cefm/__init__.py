"""cefm: segment triangle meshes into meaningful parts with the CEFM method.

CEFM (Zhang, Lian, Liu, Xiao, "CEFM: A Heuristic Mesh Segmentation Method based on
Convexity Estimation and Fast Marching", GRAPP 2015) cuts a mesh by its shape diameter
function, then splits every non-convex part by fast marching until no part changes; cefm
cuts parts along concave creases, moves their boundaries onto concave creases and ends with
a merge of parts that meet without a concave crease. This package is the cefm library for
numpy arrays:

    import cefm
    V, F = cefm.read_mesh("chair.off")     # float64 (n, 3), int32 (m, 3)
    s = cefm.segment(V, F)                 # the defaults of `cefm segment`
    s.labels                               # int32 (m,): one part label per row of F
    cefm.write("chair.ply", V, F, s)       # parts coloured; also .seg .obj .glb .gltf .json

Functions: read_mesh, segment, segment_file, sdf, evaluate, write, batch, read_labels,
inspect, collect_inputs, default_params, param_names, part_colors. Every long call releases the GIL, so
other Python threads run meanwhile (and several segmentations may run at once), and Ctrl-C
stops it within a fraction of a second with KeyboardInterrupt. Failures raise ValueError
(bad arrays, parameters, malformed files), FileNotFoundError (a missing file), OSError (a
file that cannot be read or written) or RuntimeError (a failure inside cefm).
"""

from ._api import (
    SdfValues,
    Segmentation,
    __all__,
    __version__,
    batch,
    collect_inputs,
    default_params,
    evaluate,
    inspect,
    param_names,
    part_colors,
    read_labels,
    read_mesh,
    sdf,
    segment,
    segment_file,
    write,
)

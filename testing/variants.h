// Changed versions of a mesh that keep its shape, for cefm's metamorphic tests and
// benchmarks: what a segmentation should not depend on (scan noise, a finer mesh of the same
// surface, the winding, other objects in the file, where the mesh sits and how big it is,
// the order of its faces and vertices). Each returns the changed mesh and, per face of it,
// the face of the original it comes from, so that its labels can be carried back.
// Deterministic: the random ones draw from a generator seeded by `seed`.
#pragma once

#include <cstdint>
#include <vector>

#include "core/tri_mesh.h"

namespace cefm {

struct Variant {
  TriMesh mesh;
  std::vector<int32_t> origin;  // per face of `mesh`: its face in the original
};

// Every vertex moved by isotropic Gaussian noise of sigma `fraction` x the bounding-box
// diagonal (a light scan: 0.001).
Variant with_noise(const TriMesh& mesh, double fraction, uint64_t seed);
// One 1-to-4 midpoint subdivision: face f becomes faces 4f..4f+3, each edge's midpoint shared
// by its two faces (the surface, and its orientation, unchanged).
Variant subdivided(const TriMesh& mesh);
// Every face's corners listed the other way round (a b c -> c b a): an inside-out export.
Variant reversed(const TriMesh& mesh);
// `n` copies side by side in one file, copy k moved by k x 1.5 x the bounding box's x extent
// (faces of copy k at k F .. k F + F - 1).
Variant copies(const TriMesh& mesh, int n);
// Turned by 0.7 rad about (1, 2, 3), scaled by 1000 and moved 1e4 diagonals away.
Variant moved(const TriMesh& mesh);
// Faces and vertices in random order.
Variant shuffled(const TriMesh& mesh, uint64_t seed);

// Labels of a variant carried back to the original's faces: each original face takes the
// label most of its variant faces carry (ties: the lowest); faces with none (beyond the
// first copy, say: only the first `original_faces` entries of the origin are read when
// `first_only`) keep 0.
std::vector<int32_t> labels_on_original(const Variant& v, const std::vector<int32_t>& labels,
                                        int32_t original_faces, bool first_only = false);

}  // namespace cefm

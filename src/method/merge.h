// A final merge of adjacent parts whose shared boundary is not a concave crease (cefm's own,
// after the minima rule of Hoffman and Richards 1984: parts meet along concave creases; not
// in the paper). Input: a mesh, its topology, per-face labels 0..n-1, per-vertex local depth
// (Eq. 7, #V) and the parameters (MergeParams, ConvexityParams). Output: labels 0..m-1 in the
// order of each part's smallest face, m <= n. Parts meet over manifold edges only; a part
// with no such neighbour, or a mesh with one part, is returned as it is (renumbered).
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "method/convexity.h"
#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"

namespace cefm {

// What the pass measured about one shared boundary (sums over its edges, e = manifold edge
// between faces of the two parts, l_e its length).
struct MergeBoundary {
  double length = 0.0;          // sum l_e
  double concave_length = 0.0;  // sum l_e over edges concave by more than concave_angle_deg
  double signed_angle = 0.0;    // sum l_e * angle_e (radians; concave +, convex -)
  double depth = 0.0;           // sum l_e * (LD(v0) + LD(v1)) / 2
  int32_t edges = 0;
  MergeBoundary& operator+=(const MergeBoundary& other);  // field by field
};

// The value MergeParams::criterion compares with its threshold (smaller = less concave):
// concave length fraction, mean LD / mean edge length, or mean signed angle in degrees.
double boundary_concavity(const MergeBoundary& b, const MergeParams& params);

struct MergeResult {
  std::vector<int32_t> labels;   // per face, 0..m-1 in order of each part's smallest face
  std::vector<int32_t> part_of;  // per input label, its output label
  std::vector<uint8_t> merged;   // per output label: 1 when made of two or more input labels
  std::vector<PartConvexity> convexity;  // per output label; filled where merged == 1
  int merges = 0;
};

// Greedy merge: among adjacent pairs whose boundary_concavity is at most the threshold (and,
// with require_convex_union, whose union has C >= ConvexityParams::threshold unless the
// smaller side is below small_area_fraction of the mesh area), the pair with the smallest
// value merges first (ties: smaller labels first); boundaries are summed and the choice is
// made again, until no pair qualifies. Sequential and deterministic. With enabled == false
// the labels come back renumbered only. Throws std::invalid_argument when labels or
// local_depth do not match the mesh, or a label is negative. `interrupt`, when given, is
// called now and then (every 1024 candidate pairs, before each union's convexity; possibly
// from several threads at once) and may throw to stop the pass.
MergeResult merge_parts(const TriMesh& mesh, const Topology& topo,
                        const std::vector<int32_t>& labels,
                        const std::vector<double>& local_depth, const Params& params,
                        const std::function<void()>& interrupt = {});

}  // namespace cefm

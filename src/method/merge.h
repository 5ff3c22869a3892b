// A final merge of adjacent parts whose shared boundary is not a concave crease (cefm's own,
// after the minima rule of Hoffman and Richards 1984: parts meet along concave creases; not
// in the paper). Input: a mesh, its topology, the angle and kind of each edge (the surface at
// the scale of parts, method/concavity.h), per-face labels 0..n-1, per-vertex local depth
// (Eq. 7, #V) and the parameters (MergeParams, ConvexityParams). Output: labels 0..m-1 in the
// order of each part's smallest face, m <= n. Parts meet over manifold edges only; a part
// with no such neighbour, or a mesh with one part, is returned as it is (renumbered).
//
// The pass also records the whole merge hierarchy, down to one part: after the merges the
// threshold allows (the default answer), the remaining adjacent pairs merge in the same order
// whatever their score (without the convex-union test), then parts with no adjacent pair left
// (separate pieces, or pieces touching only at non-manifold vertices) join by proximity
// (MergeStep).
// MergeParams::parts / min_parts / max_parts choose another cut of that hierarchy.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "method/convexity.h"
#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"
#include "method/concavity.h"

namespace cefm {

// What the pass measured about one shared boundary (sums over its edges, e = manifold edge
// between faces of the two parts, l_e its length).
struct MergeBoundary {
  double length = 0.0;          // sum l_e
  double concave_length = 0.0;  // sum l_e over edges MergeParams::concave_test counts concave
  double signed_angle = 0.0;    // sum l_e * angle_e (radians; concave +, convex -)
  double depth = 0.0;           // sum l_e * (LD(v0) + LD(v1)) / 2
  int32_t edges = 0;
  MergeBoundary& operator+=(const MergeBoundary& other);  // field by field
};

// The value MergeParams::criterion compares with its threshold (smaller = less concave):
// concave length fraction, mean LD / mean edge length, or mean signed angle in degrees.
double boundary_concavity(const MergeBoundary& b, const MergeParams& params);

// What the greedy merge orders and compares with its threshold: boundary_concavity times
// (patch_reference / p)^patch_exponent, p = b.length / sqrt(smaller_area) (MergeParams), the
// concavity alone when patch_exponent is 0 or p is not positive.
double pair_value(const MergeBoundary& b, double smaller_area, const MergeParams& params);

// One step of the hierarchy: the part named b joins the part named a (a < b). A part is named
// by its smallest input label. `score` is pair_value for kBoundary; for kProximity
// it is (gap + min(size_a, size_b)) / the mesh's bounding-box diagonal: gap the smallest
// distance between a vertex of one part and a vertex of the other (exact below a grid cell,
// see merge.cpp; else an upper bound), size a part's bounding-box diagonal; small, close
// pieces join first. `parts` is the part count after the step.
struct MergeStep {
  enum class Kind { kBoundary, kProximity };
  int32_t a = 0, b = 0;
  double score = 0.0;
  Kind kind = Kind::kBoundary;
  int32_t parts = 0;
};

struct MergeResult {
  std::vector<int32_t> labels;   // per face, 0..m-1 in order of each part's smallest face
  std::vector<int32_t> part_of;  // per input label, its output label
  std::vector<uint8_t> merged;   // per output label: 1 when made of two or more input labels
  std::vector<PartConvexity> convexity;  // per output label; filled where merged == 1
  int merges = 0;                  // steps of `hierarchy` applied (the cut)
  int32_t input_parts = 0;         // input labels with faces
  int default_merges = 0;          // the steps the threshold allows (the cut when no count is set)
  std::vector<MergeStep> hierarchy;  // every step, in order, down to one part (empty: disabled)
  std::vector<std::string> warnings;  // e.g. a part count the mesh cannot reach
};

// The number of hierarchy steps to apply for MergeParams::parts / min_parts / max_parts (all 0:
// `default_merges`), given `input_parts` parts before the merge; a warning goes to `warning`
// (else it is left empty) when the count asked for cannot be reached.
int merge_cut(const MergeParams& params, int32_t input_parts, int default_merges,
              int hierarchy_steps, std::string& warning);

// Per input label, the name (smallest input label) of the part it belongs to after the first
// `steps` steps of `hierarchy`, over `num_labels` labels.
std::vector<int32_t> cut_groups(const std::vector<MergeStep>& hierarchy, int steps,
                                int32_t num_labels);

// Greedy merge: among adjacent pairs whose pair_value is at most the threshold (and,
// with require_convex_union, whose union has C >= ConvexityParams::threshold unless the
// smaller side is below small_area_fraction of the mesh area), the pair with the smallest
// value merges first (ties: smaller labels first); boundaries are summed and the choice is
// made again, until no pair qualifies. Sequential and deterministic. With enabled == false
// the labels come back renumbered only. Throws std::invalid_argument when labels or
// local_depth do not match the mesh, or a label is negative. `interrupt`, when given, is
// called now and then (every 1024 candidate pairs, before each union's convexity; possibly
// from several threads at once) and may throw to stop the pass.
// The merge in its two halves, for objects merged each on its own and then across the file:
// the steps over shared boundaries (every one down to the fewest parts that boundaries allow,
// the first `default_merges` the threshold's), named by `labels` 0..labels-1 ...
struct BoundaryMerges {
  std::vector<MergeStep> steps;  // kBoundary, in order
  int default_merges = 0;
  int32_t input_parts = 0;  // labels with faces
  int32_t labels = 0;       // largest label + 1
};
BoundaryMerges boundary_merges(const TriMesh& mesh, const Topology& topo, const EdgeAngles& angles,
                               const std::vector<int32_t>& labels,
                               const std::vector<double>& local_depth, const Params& params,
                               const std::function<void()>& interrupt = {});
// The same steps after cuts through the parts of their default answer (NarrowingParams): new
// label l (0..old_of.size()-1) holds faces of old label old_of[l] that lie in piece
// piece_of[l], the pieces of different default parts being different. The default steps are
// replayed piece by piece (a step that joined two old parts joins their labels in each piece
// both reach), so the default answer is the old one with the cuts; then each default part's
// pieces rejoin its largest piece, in order of piece_score (of pieces 0..piece_area.size()-1,
// the smallest first), then the remaining steps follow, each joining the two parts it joined
// before. Throws std::invalid_argument when a label, piece or step is out of range.
BoundaryMerges replay_merges(const BoundaryMerges& before, const std::vector<int32_t>& old_of,
                             const std::vector<int32_t>& piece_of,
                             const std::vector<double>& piece_score,
                             const std::vector<double>& piece_area);
// ... and then, after those steps (which may come from several meshes' halves, renamed into
// `labels`' numbering), the merges by proximity down to one part, the cut MergeParams asks
// for, the numbering and the unions' convexity. Throws std::invalid_argument when the labels
// do not match the mesh or a step names a label out of range.
MergeResult finish_merge(const TriMesh& mesh, const Topology& topo,
                         const std::vector<int32_t>& labels, const BoundaryMerges& boundary,
                         const Params& params, const std::function<void()>& interrupt = {});

// Both halves on one mesh.
MergeResult merge_parts(const TriMesh& mesh, const Topology& topo, const EdgeAngles& angles,
                        const std::vector<int32_t>& labels,
                        const std::vector<double>& local_depth, const Params& params,
                        const std::function<void()>& interrupt = {});

}  // namespace cefm

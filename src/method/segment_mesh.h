// The whole CEFM method for one mesh, as one plain sequence of kernel calls in the paper's
// order: SDF -> GMM -> alpha-expansion graph cut -> connected parts (Sec. 3.1), then, for the
// full method, convexity tests and fast-marching splits until no part changes (Sec. 3.2).
//
// Input: a mesh (normally repaired by repair_for_segmentation) and the parameters. Output:
// one label per face of that mesh, 0..parts-1, numbered in order of each part's first face,
// plus what each stage produced and how long it took. Deterministic for any thread count.
#pragma once

#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"

#include <cstdint>
#include <string>
#include <vector>

namespace cefm {

enum class Stage { kInitial, kFull };

struct PartSummary {
  int32_t faces = 0;
  double area = 0.0;
  double convexity = 1.0;  // C(P) of paper Eq. 5 (1 for degenerate parts)
  int depth = 0;           // number of heuristic splits that made the part (0: initial)
};

// Wall-clock seconds per stage. `topology` includes the SDF's ray-casting scene, built
// alongside it; `heuristic` includes local depth, which runs alongside GMM, graph cut and
// parts and adds only what it does not overlap.
struct StageSeconds {
  double topology = 0, sdf = 0, gmm = 0, graph_cut = 0, parts = 0, heuristic = 0;
  double total() const { return topology + sdf + gmm + graph_cut + parts + heuristic; }
};

struct Segmentation {
  std::vector<int32_t> labels;         // per face
  int32_t num_parts = 0;
  std::vector<int32_t> initial_labels; // per face, after Sec. 3.1
  int32_t initial_parts = 0;
  std::vector<double> sdf_raw;         // per face, mesh units
  std::vector<double> sdf_normalized;  // per face, [0, 1]
  int clusters = 0;                    // k used by the GMM
  std::vector<PartSummary> parts;      // per final label
  StageSeconds seconds;
  std::vector<std::string> warnings;
};

Segmentation segment_mesh(const TriMesh& mesh, const Params& params, Stage stage = Stage::kFull);

// Sec. 3.1 after the SDF: GMM over the normalised SDF, the alpha-expansion cut of Eqs. 1-4,
// connected parts (small ones merged, PartsParams). Shared by segment_mesh and the flow graph.
struct InitialLabels {
  int clusters = 0;
  std::vector<int32_t> parts;  // per face, 0..num_parts-1 in order of first face
  int32_t num_parts = 0;
};
InitialLabels initial_labels_from_sdf(const Topology& topo, const std::vector<double>& nsdf,
                                      const Params& params, StageSeconds* seconds = nullptr);

// Face count and area of each label 0..num_parts-1.
std::vector<PartSummary> summarize_parts(const Topology& topo, const std::vector<int32_t>& labels,
                                         int32_t num_parts);

// The warning segment_mesh gives when no SDF ray hit the mesh from inside.
inline constexpr const char* kNoSdfWarning =
    "no SDF ray hit the mesh from inside (open or flat surface?): the shape gives no "
    "volumetric cue, so it stays one part";

}  // namespace cefm

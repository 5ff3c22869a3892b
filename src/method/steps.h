// The CEFM method written once, as named steps over one mesh's state (docs/METHOD.md).
//
//   prepare -> sdf -> initial -> (per part: check -> split -> settle, until none is open)
//           -> merge -> result
//
// cefm::segment() runs the steps in order on the calling thread (the parts through
// cefm::parallel_for_each_fed); the flow graph of src/batch runs the same steps as nodes
// across meshes and parts. Everything a result carries (labels, part info, warnings, seconds
// per stage, the loop's counters) is built here and nowhere else, so every path gives the
// same Segmentation. Each step records its own wall-clock time into the state.
#pragma once

#include <cefm/params.h>
#include <cefm/segment.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"
#include "geometry/ray_caster.h"
#include "method/heuristic.h"
#include "method/merge.h"
#include "method/sdf.h"

namespace cefm::steps {

// GMM, cut and connected parts of Sec. 3.1.
struct InitialLabels {
  int clusters = 0;
  std::vector<int32_t> parts;  // per repaired face, 0..num_parts-1 in order of first face
  int32_t num_parts = 0;
};

// What the steps need of the mesh they are given: its triangles as read (validated, not
// repaired), how the input counted its faces, and the reader's warnings. The pointed-to data
// must outlive the state (src/api/mesh_data.h makes one of a cefm::Mesh).
struct InputMesh {
  std::string name;
  const TriMesh* geometry = nullptr;
  const std::vector<int32_t>* face_origin = nullptr;  // per triangle: its input face
  int64_t faces = 0;                                  // faces as the input counts them
  const std::vector<std::string>* warnings = nullptr;
};

// Everything one mesh carries from step to step, in the order the steps fill it.
struct MeshState {
  // Checks the options (cefm::Error kUsage) and resolves the cluster count into `params`.
  MeshState(InputMesh input, const Params& params, const SegmentOptions& options);
  ~MeshState();

  // Given.
  InputMesh input;
  Params params;
  Stage stage = Stage::kFull;
  std::function<void(const Progress&)> progress;
  const std::atomic<bool>* cancel = nullptr;
  // prepare
  Repaired repaired;                  // the mesh the method runs on, face map to the input
  std::vector<std::string> warnings;  // reader's, repairs', then the method's
  Topology topo;
  std::unique_ptr<RayCaster> caster;  // freed by the sdf step
  // sdf
  SdfResult sdf;
  // initial
  InitialLabels initial;
  std::vector<double> local_depth;  // per repaired vertex (full method only)
  // parts (full method only)
  std::unique_ptr<PartLoop> parts;
  // merge
  std::vector<int32_t> labels;  // per repaired face
  std::vector<int32_t> premerge_labels;  // per repaired face, before the final merge
  int32_t premerge_parts = 0;
  std::vector<MergeStep> hierarchy;  // the final merge's, every step down to one part
  int threshold_merges = 0;          // its steps the threshold allows
  std::vector<PartInfo> part_info;
  HeuristicCounts counts;
  // Time.
  StageSeconds seconds;
  std::chrono::steady_clock::time_point start;
  std::chrono::steady_clock::time_point heuristic_start;
  double local_depth_extra = 0.0;  // what local depth added to the initial step's wall time
  std::mutex progress_mutex;
};

// Throws cefm::Error (kCancelled) when the state's cancel flag is raised. The steps call it
// on entry, between parts, and per face while casting the SDF's rays.
void check_cancel(const MeshState& state);

// Repairs the input for segmentation (RepairParams, then core/tri_mesh.h's repairs), gathers
// the warnings, and builds the topology beside the SDF's ray-casting scene. Throws
// cefm::Error (kInvalidInput) when there is nothing to segment.
void prepare(MeshState& state);
// Sec. 3.1: the shape diameter function, raw and normalised; frees the ray-casting scene.
void shape_diameter(MeshState& state);
// Sec. 3.1: GMM over the normalised SDF, the alpha-expansion cut of Eqs. 1-4 and connected
// parts (small ones merged); for the full method, local depth (Eq. 7) beside them.
void initial_segmentation(MeshState& state);
// Sec. 3.2: the initial parts, each to be judged (state.parts->check / split / settle, or
// advance); empty for the initial stage.
std::vector<PartTask> open_parts(MeshState& state);
// After a part settled: progress, and the cancel check before the next part.
void part_done(MeshState& state);
// The labels from the final parts (or the initial ones), then cefm's final merge of parts
// whose shared boundary is not a concave crease (MergeParams), cut where MergeParams asks,
// with its whole hierarchy and the labels before it, and the per-part info.
void merge(MeshState& state);
// The public result: labels carried back to the input's triangles and faces, SDF per input
// triangle, warnings, counters and seconds.
Segmentation result(MeshState& state);

// The SDF alone (after prepare and shape_diameter), per input triangle.
SdfValues sdf_values(MeshState& state);

// Runs `body`, turning any exception other than cefm::Error into cefm::Error (kInternal)
// naming the mesh.
template <typename Body>
auto guarded(const std::string& name, Body&& body) -> decltype(body());

// The full sequence on the calling thread (the parts in parallel): what segment() runs.
Segmentation run(MeshState& state);

// The final parts as the merge joined them: for each merged label, faces joined (ascending),
// areas summed, depth the smallest, convexity of the union; `parts` is indexed by the
// merge's input labels.
std::vector<HeuristicPart> join_merged_parts(std::vector<HeuristicPart> parts,
                                             const MergeResult& merge);

// Per-face labels carried to each input face: a polygon takes the label most of its
// triangles carry (ties: the lowest).
std::vector<int32_t> face_labels(const std::vector<int32_t>& face_origin, int64_t input_faces,
                                 const std::vector<int32_t>& triangle_labels);

template <typename Body>
auto guarded(const std::string& name, Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(Error::Kind::kInternal, name + ": internal error: " + e.what());
  }
}

}  // namespace cefm::steps

// The heuristic segmentation loop of paper Sec. 3.2 (docs/METHOD.md step 8): every part whose
// convexity C(P) (Eq. 5) is below ConvexityParams::threshold is split by fast marching
// (method/split.h); every connected piece of a split is judged again, until no part changes.
//
// Input: a mesh, its topology, an initial per-face labeling (#F; any integers, only equality
// matters; faces of one label that are not connected count as separate parts) and the
// per-face normalised SDF (#F). Output: one label per face, 0..n-1 in the order of each part's
// smallest face index. Deterministic for any thread count.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "method/convexity.h"
#include "geometry/fast_marching.h"
#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "core/topology.h"

namespace cefm {

// One final part.
struct HeuristicPart {
  std::vector<int32_t> faces;  // ascending mesh face indices
  double area = 0.0;
  double convexity = 1.0;   // C(P) of Eq. 5 as last judged (1 when degenerate)
  bool degenerate = false;  // C had no meaning (flat or tiny part): never split
  int depth = 0;            // splits that made the part (0: an initial part)
};

struct HeuristicLog {
  std::vector<HeuristicPart> parts;  // indexed by final label
  int generations = 0;               // deepest part judged + 1 (depth 0: the initial parts)
  int splits_tried = 0;              // parts that failed the criterion and were split
  int splits_kept = 0;
  int splits_rejected = 0;  // split gave one side, or a side below the guards
  int depth_capped = 0;     // parts left whole because of IterationParams::max_depth
};

// The loop's steps, one part at a time. A part's fate depends only on its own faces and
// depth, so any schedule gives the same final parts: PartLoop runs them for heuristic_
// segmentation (cefm::parallel_for_each_fed) and for the flow graph of src/batch (one node
// per step), the same code either way.
struct PartTask {
  std::vector<int32_t> faces;  // ascending mesh face indices
  int depth = 0;               // splits that made the part
};

struct PartCheck {
  PartConvexity convexity;
  bool split_wanted = false;  // C(P) < threshold, depth below the cap, large enough to halve
  bool depth_capped = false;  // would be split but for IterationParams::max_depth
};

// The connected parts of an initial labeling at depth 0, largest first (ties by smallest face).
std::vector<PartTask> initial_part_tasks(const Topology& topo,
                                         const std::vector<int32_t>& initial_parts);
// Sec. 3.2.1: convexity (Eq. 5) and the guards that decide whether a split is tried.
PartCheck check_part(const TriMesh& mesh, const Topology& topo, const PartTask& task,
                     const Params& params);
// Sec. 3.2.3 for a part check_part wants split: the connected pieces of a kept split (each
// ascending, ordered by smallest face), or nothing when the split is rejected by the guards.
std::vector<std::vector<int32_t>> split_checked_part(const TriMesh& mesh, const Topology& topo,
                                                     const PartTask& task,
                                                     const std::vector<double>& local_depth,
                                                     const std::vector<double>& nsdf,
                                                     const Params& params, FastMarching& fm);
// A part that leaves the loop whole.
HeuristicPart final_part(const Topology& topo, PartTask task, const PartCheck& check);
// Labels 0..n-1 from final parts in any order (sorted by smallest face); fills log->parts.
std::vector<int32_t> assemble_parts(int32_t num_faces, std::vector<HeuristicPart> finals,
                                    HeuristicLog* log = nullptr);

// The loop's state over one mesh: the fast-marching solvers (one per concurrently running
// split, reused across parts), the final parts, the log's counters and how many parts are
// still open. Every member function may be called from many threads at once, each with its
// own part. The mesh, topology and arrays must outlive the loop.
class PartLoop {
 public:
  // Throws std::invalid_argument when array sizes do not match the mesh. `interrupt`, when
  // given, is called before every fast-marching run of a split (it may throw to stop).
  PartLoop(const TriMesh& mesh, const Topology& topo, const std::vector<double>& nsdf,
           const std::vector<double>& local_depth, const Params& params,
           std::function<void()> interrupt = {});
  ~PartLoop();

  // The initial parts to judge (initial_part_tasks); they are the open parts.
  std::vector<PartTask> open(const std::vector<int32_t>& initial_parts);
  // Step 1 of a part: the convexity test.
  PartCheck check(const PartTask& task) const;
  // Step 2, when check.split_wanted: the pieces to judge next (depth + 1), or none when the
  // split is rejected.
  std::vector<PartTask> split(const PartTask& task);
  // Step 3: records the outcome. A part without pieces is final; a part with pieces is
  // replaced by them among the open parts. Returns true when no part is left open.
  bool settle(PartTask&& task, const PartCheck& check, const std::vector<PartTask>& pieces);
  // All three steps, as a serial or fed loop runs them: returns the pieces to judge next.
  std::vector<PartTask> advance(PartTask&& task);
  // Faces of the final parts so far (for progress).
  int64_t final_faces() const;
  // Labels 0..n-1 from the final parts (assemble_parts) and the whole log. Call once, when
  // no part is open.
  std::vector<int32_t> finish(HeuristicLog* log);

 private:
  struct State;
  const TriMesh& mesh_;
  const Topology& topo_;
  const std::vector<double>& nsdf_;
  const std::vector<double>& local_depth_;
  const Params& params_;
  std::function<void()> interrupt_;
  std::unique_ptr<State> state_;
};

// Sec. 3.2 with cefm's own guards (IterationParams, not the paper's): a part is split only
// while its depth is below max_depth; a split is kept only when each of its two sides has at
// least min_part_faces faces and min_part_area_fraction of the mesh's area, else the part
// stays whole. A kept split's sides are cut into connected pieces (over manifold edges inside
// the part); a piece below those minimums joins the neighbouring piece it shares the longest
// boundary with (smallest area first, ties by fewer faces, then smallest face), and the
// pieces left are judged in turn at depth + 1. Parts run in parallel (PartLoop over
// cefm::parallel_for_each_fed). Local depth is computed once over the whole mesh
// (LocalDepthParams).
// Throws std::invalid_argument when array sizes do not match the mesh.
std::vector<int32_t> heuristic_segmentation(const TriMesh& mesh, const Topology& topo,
                                            std::vector<int32_t> initial_parts,
                                            const std::vector<double>& nsdf, const Params& params,
                                            HeuristicLog* log = nullptr);

// Same, with the per-vertex local depth (#V) given.
std::vector<int32_t> heuristic_segmentation(const TriMesh& mesh, const Topology& topo,
                                            std::vector<int32_t> initial_parts,
                                            const std::vector<double>& nsdf,
                                            const std::vector<double>& local_depth,
                                            const Params& params, HeuristicLog* log = nullptr);

}  // namespace cefm

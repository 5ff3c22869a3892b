#include "method/segment_mesh.h"

#include "method/gmm.h"
#include "geometry/graph_cut.h"
#include "method/heuristic.h"
#include "method/local_depth.h"
#include "method/merge.h"
#include "method/cut_energy.h"
#include "core/parallel.h"
#include "method/sdf.h"
#include "method/parts.h"
#include "core/topology.h"

#include <algorithm>
#include <chrono>
#include <optional>

namespace cefm {
namespace {

class Stopwatch {
 public:
  double lap() {
    const auto now = std::chrono::steady_clock::now();
    const double s = std::chrono::duration<double>(now - last_).count();
    last_ = now;
    return s;
  }

 private:
  std::chrono::steady_clock::time_point last_ = std::chrono::steady_clock::now();
};

}  // namespace

std::vector<PartSummary> summarize_parts(const Topology& topo, const std::vector<int32_t>& labels,
                                         int32_t num_parts) {
  std::vector<PartSummary> parts(static_cast<size_t>(num_parts));
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    PartSummary& p = parts[static_cast<size_t>(labels[f])];
    ++p.faces;
    p.area += topo.face_areas[f];
  }
  return parts;
}

InitialLabels initial_labels_from_sdf(const Topology& topo, const std::vector<double>& nsdf,
                                      const Params& params, StageSeconds* seconds) {
  Stopwatch clock;
  InitialLabels out;
  // Gaussian mixture over the normalised SDF: the data term's probabilities.
  const Gmm gmm = fit_gmm_resolved(nsdf, params.gmm);
  out.clusters = static_cast<int>(gmm.means.size());
  const std::vector<double> posteriors = gmm_posteriors(gmm, nsdf);
  if (seconds) seconds->gmm = clock.lap();

  // Alpha-expansion over faces with the energy of Eqs. 1-4.
  const LabelingProblem problem =
      initial_cut_problem(topo, nsdf, posteriors, out.clusters, params.graph_cut);
  const std::vector<int32_t> cut =
      alpha_expansion(problem, argmin_labels(problem), params.graph_cut.max_cycles);
  if (seconds) seconds->graph_cut = clock.lap();

  // Faces of one label that are not connected become separate parts.
  out.parts = renumber_labels(merge_small_parts(topo, connected_parts(topo, cut), params.parts));
  out.num_parts = count_labels(out.parts);
  if (seconds) seconds->parts = clock.lap();
  return out;
}

Segmentation segment_mesh(const TriMesh& mesh, const Params& params, Stage stage) {
  Segmentation out;
  if (mesh.num_faces() == 0) throw std::invalid_argument("segment_mesh: the mesh has no faces");
  Stopwatch clock;

  // Geometry and connectivity shared by every stage, and the SDF's ray-casting scene: both
  // depend on the mesh only, so they are built side by side.
  Topology topo;
  std::optional<RayCaster> caster;
  parallel_invoke([&] { topo = build_topology(mesh); },
                  [&] { caster.emplace(mesh, sdf_caster_options(params.sdf)); });
  out.seconds.topology = clock.lap();

  // Sec. 3.1: shape diameter function, raw and normalised.
  SdfResult sdf = compute_sdf(mesh, topo, params.sdf, *caster);
  caster.reset();
  if (sdf.faces_without_hits == mesh.num_faces()) out.warnings.push_back(kNoSdfWarning);
  out.seconds.sdf = clock.lap();

  // GMM, graph cut, connected parts; for the full method, local depth (Sec. 3.2.2, needed
  // by the splits and the final merge) alongside them, since it depends on the mesh only.
  const bool full = stage != Stage::kInitial;
  InitialLabels initial;
  std::vector<double> ld;
  StageSeconds initial_seconds;
  parallel_invoke(
      [&] { initial = initial_labels_from_sdf(topo, sdf.normalized, params, &initial_seconds); },
      [&] {
        if (full) ld = local_depth(mesh, topo, params.local_depth);
      });
  out.seconds.gmm = initial_seconds.gmm;
  out.seconds.graph_cut = initial_seconds.graph_cut;
  out.seconds.parts = initial_seconds.parts;
  // What local depth added to the wall clock (nothing when a thread was free for it).
  const double local_depth_wall =
      std::max(0.0, clock.lap() - initial_seconds.gmm - initial_seconds.graph_cut -
                        initial_seconds.parts);
  out.clusters = initial.clusters;
  out.initial_parts = initial.num_parts;
  out.initial_labels = std::move(initial.parts);

  if (stage == Stage::kInitial) {
    out.labels = out.initial_labels;
    out.num_parts = out.initial_parts;
    out.parts = summarize_parts(topo, out.labels, out.num_parts);
  } else {
    // Sec. 3.2: convexity test per part, fast-marching split where C(P) < threshold, until
    // no part changes.
    // Then cefm's own final merge across boundaries that are not concave (MergeParams).
    HeuristicLog log;
    out.labels =
        heuristic_segmentation(mesh, topo, out.initial_labels, sdf.normalized, ld, params, &log);
    out.labels = merge_assembled_parts(mesh, topo, out.labels, ld, params, &log);
    out.num_parts = static_cast<int32_t>(log.parts.size());
    out.parts.reserve(log.parts.size());
    for (const HeuristicPart& p : log.parts) {
      out.parts.push_back({static_cast<int32_t>(p.faces.size()), p.area, p.convexity, p.depth});
    }
    out.seconds.heuristic = local_depth_wall + clock.lap();
  }
  out.sdf_raw = std::move(sdf.raw);
  out.sdf_normalized = std::move(sdf.normalized);
  return out;
}

}  // namespace cefm

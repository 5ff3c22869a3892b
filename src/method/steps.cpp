// The method's steps over one mesh's state (method/steps.h).
#include "method/steps.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "core/labels.h"
#include "core/parallel.h"
#include "geometry/graph_cut.h"
#include "method/creases.h"
#include "method/cut_energy.h"
#include "method/gmm.h"
#include "method/local_depth.h"
#include "method/parts.h"
#include "method/refine.h"

namespace cefm::steps {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The warning when no SDF ray hit the mesh from inside.
constexpr const char* kNoSdfWarning =
    "no SDF ray hit the mesh from inside (open or flat surface?): the shape gives no "
    "volumetric cue, so it stays one part";

bool full(const MeshState& s) { return s.stage == Stage::kFull; }

// Progress in [0, 1]: the steps' shares of a typical run (the SDF dominates).
void report(MeshState& s, const char* step, double fraction) {
  if (!s.progress) return;
  std::lock_guard<std::mutex> lock(s.progress_mutex);
  s.progress(Progress{step, fraction});
}

// Sec. 3.1 after the SDF: GMM over the normalised SDF, the alpha-expansion cut of Eqs. 1-4,
// connected parts (small ones merged, PartsParams); each sub-step's seconds into `seconds`.
InitialLabels initial_labels_from_sdf(const Topology& topo, const std::vector<double>& nsdf,
                                      const Params& params, StageSeconds& seconds) {
  Clock::time_point t0 = Clock::now();
  InitialLabels out;
  const Gmm gmm = fit_gmm_resolved(nsdf, params.gmm);
  out.clusters = static_cast<int>(gmm.means.size());
  const std::vector<double> posteriors = gmm_posteriors(gmm, nsdf);
  seconds.gmm = seconds_since(t0);

  t0 = Clock::now();
  const LabelingProblem problem =
      initial_cut_problem(topo, nsdf, posteriors, out.clusters, params.graph_cut);
  const std::vector<int32_t> cut =
      alpha_expansion(problem, argmin_labels(problem), params.graph_cut.max_cycles);
  seconds.graph_cut = seconds_since(t0);

  // Faces of one label that are not connected become separate parts.
  t0 = Clock::now();
  out.parts = merge_small_parts(topo, connected_parts(topo, cut), params.parts);
  out.num_parts = count_labels(out.parts);
  seconds.parts = seconds_since(t0);
  return out;
}

// Face count and area of each label 0..num_parts-1 (initial stage: no convexity was judged).
std::vector<PartInfo> summarize_parts(const Topology& topo, const std::vector<int32_t>& labels,
                                      int32_t num_parts) {
  std::vector<PartInfo> parts(static_cast<size_t>(num_parts));
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    PartInfo& p = parts[static_cast<size_t>(labels[static_cast<size_t>(f)])];
    ++p.faces;
    p.area += topo.face_areas[static_cast<size_t>(f)];
  }
  return parts;
}

// The part records after split_at_creases or refine_boundaries moved faces between parts: a
// part whose faces are those of a part before keeps its record; any other takes the depth of
// the part most of its faces came from and is left to be judged (convexity NaN), since the
// final merge judges the parts it joins itself; judge_unjudged judges the rest.
std::vector<HeuristicPart> cut_part_records(const Topology& topo,
                                            const std::vector<int32_t>& labels,
                                            const std::vector<HeuristicPart>& before) {
  std::vector<int32_t> was(labels.size(), 0);
  for (size_t p = 0; p < before.size(); ++p) {
    for (int32_t f : before[p].faces) was[static_cast<size_t>(f)] = static_cast<int32_t>(p);
  }
  std::vector<HeuristicPart> parts(static_cast<size_t>(count_labels(labels)));
  for (size_t f = 0; f < labels.size(); ++f) {
    HeuristicPart& p = parts[static_cast<size_t>(labels[f])];
    p.faces.push_back(static_cast<int32_t>(f));
    p.area += topo.face_areas[f];
  }
  std::vector<int32_t> votes;
  for (HeuristicPart& p : parts) {
    votes.assign(before.size(), 0);
    for (int32_t f : p.faces) ++votes[static_cast<size_t>(was[static_cast<size_t>(f)])];
    const auto origin = std::max_element(votes.begin(), votes.end());
    const HeuristicPart& old = before[static_cast<size_t>(origin - votes.begin())];
    p.depth = old.depth;
    // Every face from one part, and as many: the same faces.
    const bool same =
        static_cast<size_t>(*origin) == p.faces.size() && old.faces.size() == p.faces.size();
    p.convexity = same ? old.convexity : std::numeric_limits<double>::quiet_NaN();
    p.degenerate = same && old.degenerate;
  }
  return parts;
}

// Judges (Eq. 5) every record cut_part_records left unjudged.
void judge_unjudged(const TriMesh& mesh, const Topology& topo, const Params& params,
                    std::vector<HeuristicPart>& parts) {
  parallel_for(parts.size(), 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      HeuristicPart& p = parts[i];
      if (!std::isnan(p.convexity)) continue;
      const PartConvexity c = part_convexity(mesh, topo, p.faces, params.convexity);
      p.convexity = c.convexity;
      p.degenerate = c.degenerate;
    }
  });
}

// RepairParams' tolerance weld (faces stay 1:1), then the repairs segmentation needs; the
// face maps composed.
Repaired repair_input(const TriMesh& input, const RepairParams& params, RepairLog& log) {
  if (!(params.weld_tolerance > 0)) return repair_for_segmentation(input, &log);
  Repaired welded = weld_vertices(input, params.weld_tolerance * input.check().bbox.diagonal());
  Repaired repaired = repair_for_segmentation(welded.mesh, &log);
  for (int32_t& f : repaired.face_origin) f = welded.face_origin[static_cast<size_t>(f)];
  log.welded_vertices += welded.changed;
  return repaired;
}

// A per-repaired-face array carried to the input's triangles (0 where a triangle was dropped).
std::vector<double> to_input_triangles(const std::vector<double>& values,
                                       const std::vector<int32_t>& face_origin, size_t triangles) {
  std::vector<double> out(triangles, 0.0);
  for (size_t f = 0; f < face_origin.size(); ++f) {
    out[static_cast<size_t>(face_origin[f])] = values[f];
  }
  return out;
}

}  // namespace

MeshState::MeshState(InputMesh mesh, const Params& p, const SegmentOptions& options)
    : input(std::move(mesh)),
      params(p),
      stage(options.stage),
      progress(options.progress),
      cancel(options.cancel),
      start(Clock::now()) {
  if (options.clusters) {
    const int k = *options.clusters;
    if (k < 0 || k > 16) {
      throw Error(Error::Kind::kUsage,
                  "clusters must be 0 (automatic) or 1 to 16, not " + std::to_string(k));
    }
    params.gmm.clusters = k;
  }
  if (options.threads < 0) {
    throw Error(Error::Kind::kUsage,
                "threads must be 0 (all) or positive, not " + std::to_string(options.threads));
  }
  if (stage != Stage::kInitial && stage != Stage::kFull) {
    throw Error(Error::Kind::kUsage, "unknown stage");
  }
}

MeshState::~MeshState() = default;

void check_cancel(const MeshState& state) {
  if (state.cancel != nullptr && state.cancel->load(std::memory_order_relaxed)) {
    throw Error(Error::Kind::kCancelled, state.input.name + ": cancelled");
  }
}

void prepare(MeshState& s) {
  check_cancel(s);
  const InputMesh& in = s.input;
  if (in.geometry->num_faces() == 0) {
    throw Error(Error::Kind::kInvalidInput, in.name + ": the mesh has no faces");
  }
  s.warnings = *in.warnings;
  RepairLog log;
  s.repaired = repair_input(*in.geometry, s.params.repair, log);
  check_cancel(s);
  for (const std::string& m : log.messages()) s.warnings.push_back(m);
  if (s.repaired.mesh.num_faces() == 0) {
    throw Error(Error::Kind::kInvalidInput,
                in.name + ": every face is degenerate; nothing to segment");
  }
  const MeshCheck& c = s.repaired.mesh.check();
  if (!c.closed) {
    s.warnings.push_back("the surface is open (" + std::to_string(c.boundary_edges) +
                         " boundary edges): volumes are taken with holes closed");
  }
  if (c.non_manifold_edges > 0) {
    s.warnings.push_back(std::to_string(c.non_manifold_edges) +
                         " non-manifold edges: faces across them are not neighbours");
  }
  // Geometry and connectivity shared by every stage, and the SDF's ray-casting scene: both
  // depend on the mesh only, so they are built side by side.
  const Clock::time_point t0 = Clock::now();
  parallel_invoke([&] { s.topo = build_topology(s.repaired.mesh); },
                  [&] {
                    s.caster = std::make_unique<RayCaster>(s.repaired.mesh,
                                                           sdf_caster_options(s.params.sdf));
                  });
  s.seconds.topology = seconds_since(t0);
  check_cancel(s);
  report(s, "prepare", 0.05);
}

void shape_diameter(MeshState& s) {
  check_cancel(s);
  const Clock::time_point t0 = Clock::now();
  // The rays of one face at a time, so a raised cancel flag stops the longest step too.
  const RayCaster& caster = *s.caster;
  const SdfRayFunction cast = [&s, &caster](const CasterRay* r, std::size_t n, CasterHit* h) {
    check_cancel(s);
    caster.intersect(r, n, h, Facing::kFirstHitInside);
  };
  s.sdf = compute_sdf(s.repaired.mesh, s.topo, s.params.sdf, cast);
  s.caster.reset();
  if (s.sdf.faces_without_hits == s.repaired.mesh.num_faces()) s.warnings.push_back(kNoSdfWarning);
  s.seconds.sdf = seconds_since(t0);
  report(s, "sdf", full(s) ? 0.5 : 0.8);
}

void initial_segmentation(MeshState& s) {
  check_cancel(s);
  const Clock::time_point t0 = Clock::now();
  // Local depth (Sec. 3.2.2, needed by the splits and the final merge) depends on the mesh
  // only, so it runs beside the GMM, the cut and the parts.
  parallel_invoke(
      [&] { s.initial = initial_labels_from_sdf(s.topo, s.sdf.normalized, s.params, s.seconds); },
      [&] {
        if (full(s)) s.local_depth = local_depth(s.repaired.mesh, s.topo, s.params.local_depth);
      });
  // What local depth added to the wall clock (nothing when a thread was free for it).
  s.local_depth_extra =
      std::max(0.0, seconds_since(t0) - s.seconds.gmm - s.seconds.graph_cut - s.seconds.parts);
  report(s, "initial", full(s) ? 0.6 : 0.95);
}

std::vector<PartTask> open_parts(MeshState& s) {
  check_cancel(s);
  s.heuristic_start = Clock::now();
  if (!full(s)) return {};
  s.parts = std::make_unique<PartLoop>(s.repaired.mesh, s.topo, s.sdf.normalized, s.local_depth,
                                       s.params, [&s] { check_cancel(s); });
  return s.parts->open(s.initial.parts);
}

void part_done(MeshState& s) {
  const double done = static_cast<double>(s.parts->final_faces()) /
                      static_cast<double>(std::max(1, s.repaired.mesh.num_faces()));
  report(s, "parts", 0.6 + 0.35 * done);
  check_cancel(s);
}

void merge(MeshState& s) {
  check_cancel(s);
  if (!full(s)) {
    s.labels = s.initial.parts;
    s.part_info = summarize_parts(s.topo, s.labels, s.initial.num_parts);
    s.premerge_labels = s.labels;
    s.premerge_parts = s.initial.num_parts;
    return;
  }
  HeuristicLog log;
  s.labels = s.parts->finish(&log);
  s.parts.reset();
  if (s.params.crease.enabled) {
    check_cancel(s);
    s.labels = split_at_creases(s.topo, s.labels, crease_regions(s.topo, s.params.crease),
                                s.params.crease);
    log.parts = cut_part_records(s.topo, s.labels, log.parts);
  }
  if (s.params.refine.enabled && s.params.merge.enabled) {
    check_cancel(s);
    s.labels = refine_boundaries(s.repaired.mesh, s.topo, s.labels, s.params.refine);
    log.parts = cut_part_records(s.topo, s.labels, log.parts);
  }
  s.premerge_labels = s.labels;
  s.premerge_parts = static_cast<int32_t>(log.parts.size());
  if (s.params.merge.enabled) {
    check_cancel(s);
    MergeResult merged = merge_parts(s.repaired.mesh, s.topo, s.labels, s.local_depth, s.params,
                                     [&s] { check_cancel(s); });
    log.parts = join_merged_parts(std::move(log.parts), merged);
    s.labels = std::move(merged.labels);
    s.counts.merges = merged.merges;
    s.hierarchy = std::move(merged.hierarchy);
    s.threshold_merges = merged.default_merges;
    for (std::string& w : merged.warnings) s.warnings.push_back(std::move(w));
  }
  judge_unjudged(s.repaired.mesh, s.topo, s.params, log.parts);
  s.part_info.reserve(log.parts.size());
  for (const HeuristicPart& p : log.parts) {
    s.part_info.push_back({static_cast<int32_t>(p.faces.size()), p.area, p.convexity, p.depth});
  }
  s.counts.generations = log.generations;
  s.counts.splits_tried = log.splits_tried;
  s.counts.splits_kept = log.splits_kept;
  s.counts.splits_rejected = log.splits_rejected;
  s.counts.depth_capped = log.depth_capped;
  s.seconds.heuristic = s.local_depth_extra + seconds_since(s.heuristic_start);
  report(s, "merge", 0.98);
}

Segmentation result(MeshState& s) {
  const InputMesh& in = s.input;
  const size_t triangles = static_cast<size_t>(in.geometry->num_faces());
  Segmentation out;
  out.input = in.name;
  out.faces = in.faces;
  out.triangles = static_cast<int64_t>(triangles);
  out.stage = s.stage;
  out.params = s.params;
  out.triangle_labels = labels_to_input(*in.geometry, s.repaired.face_origin, s.labels);
  out.labels = face_labels(*in.face_origin, in.faces, out.triangle_labels);
  out.num_parts = static_cast<int32_t>(s.part_info.size());
  out.initial_parts = s.initial.num_parts;
  out.clusters = s.initial.clusters;
  out.parts = std::move(s.part_info);
  out.sdf_raw = to_input_triangles(s.sdf.raw, s.repaired.face_origin, triangles);
  out.sdf_normalized = to_input_triangles(s.sdf.normalized, s.repaired.face_origin, triangles);
  out.heuristic = s.counts;
  out.premerge_triangle_labels =
      labels_to_input(*in.geometry, s.repaired.face_origin, s.premerge_labels);
  out.premerge_parts = s.premerge_parts;
  out.threshold_merges = s.threshold_merges;
  out.merges.reserve(s.hierarchy.size());
  for (const MergeStep& m : s.hierarchy) {
    out.merges.push_back({m.a, m.b, m.score,
                          m.kind == MergeStep::Kind::kBoundary ? Merge::Kind::kBoundary
                                                               : Merge::Kind::kProximity,
                          m.parts});
  }
  if (in.faces != static_cast<int64_t>(triangles)) out.triangle_faces = *in.face_origin;
  out.warnings = std::move(s.warnings);
  out.seconds = s.seconds;
  out.seconds.total = seconds_since(s.start);
  report(s, "merge", 1.0);
  return out;
}

SdfValues sdf_values(MeshState& s) {
  const size_t triangles = static_cast<size_t>(s.input.geometry->num_faces());
  SdfValues out;
  out.raw = to_input_triangles(s.sdf.raw, s.repaired.face_origin, triangles);
  out.normalized = to_input_triangles(s.sdf.normalized, s.repaired.face_origin, triangles);
  out.faces_without_hits = s.sdf.faces_without_hits;
  out.warnings = std::move(s.warnings);
  return out;
}

Segmentation run(MeshState& s) {
  prepare(s);
  shape_diameter(s);
  initial_segmentation(s);
  std::vector<PartTask> tasks = open_parts(s);
  if (!tasks.empty()) {
    parallel_for_each_fed(std::move(tasks), [&s](PartTask& task, const auto& feed) {
      for (PartTask& piece : s.parts->advance(std::move(task))) feed(std::move(piece));
      part_done(s);
    });
  }
  merge(s);
  return result(s);
}

std::vector<HeuristicPart> join_merged_parts(std::vector<HeuristicPart> parts,
                                             const MergeResult& merge) {
  if (parts.size() != merge.part_of.size()) {
    throw std::invalid_argument("join_merged_parts: parts do not match the merge's labels");
  }
  std::vector<HeuristicPart> out(merge.merged.size());
  std::vector<uint8_t> seen(merge.merged.size(), 0);
  for (size_t l = 0; l < parts.size(); ++l) {
    if (merge.part_of[l] < 0) continue;  // a label without faces
    const size_t p = static_cast<size_t>(merge.part_of[l]);
    HeuristicPart& from = parts[l];
    HeuristicPart& to = out[p];
    if (!seen[p]) {
      seen[p] = 1;
      to = std::move(from);
      continue;
    }
    to.faces.insert(to.faces.end(), from.faces.begin(), from.faces.end());
    to.area += from.area;
    to.depth = std::min(to.depth, from.depth);
  }
  for (size_t p = 0; p < out.size(); ++p) {
    if (!merge.merged[p]) continue;
    std::sort(out[p].faces.begin(), out[p].faces.end());
    out[p].convexity = merge.convexity[p].convexity;
    out[p].degenerate = merge.convexity[p].degenerate;
  }
  return out;
}

std::vector<int32_t> face_labels(const std::vector<int32_t>& face_origin, int64_t input_faces,
                                 const std::vector<int32_t>& tri) {
  std::vector<int32_t> out(static_cast<size_t>(input_faces), 0);
  if (static_cast<int64_t>(tri.size()) == input_faces) {
    for (size_t t = 0; t < tri.size(); ++t) out[static_cast<size_t>(face_origin[t])] = tri[t];
    return out;
  }
  // Sorted (face, label) pairs: the longest run of one label within a face wins.
  std::vector<std::pair<int32_t, int32_t>> by_face(tri.size());
  for (size_t t = 0; t < tri.size(); ++t) by_face[t] = {face_origin[t], tri[t]};
  std::sort(by_face.begin(), by_face.end());
  for (size_t i = 0; i < by_face.size();) {
    size_t j = i;
    int32_t best = by_face[i].second, best_count = 0;
    while (j < by_face.size() && by_face[j].first == by_face[i].first) {
      size_t k = j;
      while (k < by_face.size() && by_face[k] == by_face[j]) ++k;
      if (static_cast<int32_t>(k - j) > best_count) {
        best_count = static_cast<int32_t>(k - j);
        best = by_face[j].second;
      }
      j = k;
    }
    out[static_cast<size_t>(by_face[i].first)] = best;
    i = j;
  }
  return out;
}

}  // namespace cefm::steps

// Greedy merge of parts across boundaries that are not concave creases (method/merge.h).
#include "method/merge.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "core/parallel.h"
#include "core/region_graph.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A candidate pair in the queue: smallest value first, then smaller labels; stale entries
// (either side changed since) are recognised by the versions.
struct Candidate {
  double value;
  int32_t a, b;
  uint32_t version_a, version_b;
  bool operator>(const Candidate& o) const {
    return std::tie(value, a, b) > std::tie(o.value, o.a, o.b);
  }
};

double threshold_of(const MergeParams& p) {
  switch (p.criterion) {
    case MergeParams::Criterion::kConcaveFraction:
      return p.max_concave_fraction;
    case MergeParams::Criterion::kLocalDepth:
      return p.max_local_depth;
    case MergeParams::Criterion::kSignedAngle:
      return p.max_signed_angle_deg;
  }
  return 0.0;
}

// Checks the inputs; returns the number of input labels (largest + 1).
int32_t check_merge_input(const TriMesh& mesh, const Topology& topo,
                          const std::vector<int32_t>& labels,
                          const std::vector<double>& local_depth, const MergeParams& mp) {
  if (topo.num_faces() != mesh.num_faces() || topo.num_vertices() != mesh.num_vertices()) {
    throw std::invalid_argument("merge_parts: topology does not match the mesh");
  }
  if (labels.size() != static_cast<size_t>(mesh.num_faces())) {
    throw std::invalid_argument("merge_parts: labels need #F values");
  }
  if (local_depth.size() != static_cast<size_t>(mesh.num_vertices())) {
    throw std::invalid_argument("merge_parts: local_depth needs #V values");
  }
  int32_t n = 0;
  for (int32_t l : labels) {
    if (l < 0) throw std::invalid_argument("merge_parts: negative label");
    n = std::max(n, l + 1);
  }
  if (mp.criterion != MergeParams::Criterion::kConcaveFraction &&
      mp.criterion != MergeParams::Criterion::kLocalDepth &&
      mp.criterion != MergeParams::Criterion::kSignedAngle) {
    throw std::invalid_argument("merge_parts: unknown merge.criterion");
  }
  if (mp.concave_test != MergeParams::ConcaveTest::kAngle &&
      mp.concave_test != MergeParams::ConcaveTest::kCurvature) {
    throw std::invalid_argument("merge_parts: unknown merge.concave_test");
  }
  if (!std::isfinite(mp.concave_angle_deg) || !std::isfinite(mp.concave_curvature) ||
      !std::isfinite(mp.sharp_concave_deg) || !(mp.concave_curvature >= 0.0)) {
    throw std::invalid_argument("merge_parts: concave thresholds must be finite (curvature >= 0)");
  }
  return n;
}

// What one manifold edge e between two parts adds to their shared boundary.
MergeBoundary edge_boundary(const TriMesh& mesh, const Topology& topo, size_t e,
                            const std::vector<double>& local_depth, const MergeParams& mp) {
  const double len = topo.edge_lengths[e];
  const double angle = topo.edge_angles[e];
  const EdgeKind kind = topo.edge_kinds[e];
  MergeBoundary b;
  b.length = len;
  b.edges = 1;
  bool concave = kind == EdgeKind::kConcave;
  if (concave && mp.concave_test == MergeParams::ConcaveTest::kAngle) {
    concave = angle > mp.concave_angle_deg * kPi / 180.0;
  } else if (concave) {
    const double d = (topo.face_centroids[static_cast<size_t>(topo.edge_faces[e][0])] -
                      topo.face_centroids[static_cast<size_t>(topo.edge_faces[e][1])])
                         .norm();
    concave = angle > mp.sharp_concave_deg * kPi / 180.0 ||
              angle * mesh.check().bbox.diagonal() > mp.concave_curvature * d;
  }
  b.concave_length = concave ? len : 0.0;
  b.signed_angle = kind == EdgeKind::kConcave  ? len * angle
                   : kind == EdgeKind::kConvex ? -len * angle
                                               : 0.0;
  const auto& ev = topo.edge_vertices[e];
  b.depth = len * 0.5 *
            (local_depth[static_cast<size_t>(ev[0])] + local_depth[static_cast<size_t>(ev[1])]);
  return b;
}

// Shared boundaries of the parts, summed per pair of labels in edge order.
RegionGraph<MergeBoundary> boundary_graph(const TriMesh& mesh, const Topology& topo,
                                          const std::vector<int32_t>& labels, int32_t n,
                                          const std::vector<double>& local_depth,
                                          const MergeParams& mp) {
  RegionGraph<MergeBoundary> graph(n);
  for (int32_t e = 0; e < topo.num_edges(); ++e) {
    const size_t ue = static_cast<size_t>(e);
    if (topo.edge_face_count[ue] != 2) continue;
    const int32_t la = labels[static_cast<size_t>(topo.edge_faces[ue][0])];
    const int32_t lb = labels[static_cast<size_t>(topo.edge_faces[ue][1])];
    if (la != lb) graph.add(la, lb, edge_boundary(mesh, topo, ue, local_depth, mp));
  }
  return graph;
}

// The greedy pass of merge_parts over `graph`; returns the number of merges.
int greedy_merge(const TriMesh& mesh, const Topology& topo, const std::vector<int32_t>& labels,
                 RegionGraph<MergeBoundary>& graph, const Params& params,
                 const std::function<void()>& interrupt) {
  const MergeParams& mp = params.merge;
  const size_t un = static_cast<size_t>(graph.size());
  // Faces and areas per part, for the convex-union test.
  std::vector<std::vector<int32_t>> faces(un);
  std::vector<double> area(un, 0.0);
  for (size_t f = 0; f < labels.size(); ++f) {
    const size_t l = static_cast<size_t>(labels[f]);
    faces[l].push_back(static_cast<int32_t>(f));
    area[l] += topo.face_areas[f];
  }
  std::vector<uint32_t> version(un, 0);
  const double threshold = threshold_of(mp);
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  // Every pair of `a` whose boundary qualifies (from the smaller label only when `once`).
  auto push_pairs = [&](int32_t a, bool once) {
    for (const auto& [other, boundary] : graph.neighbors(a)) {
      if (once && other < a) continue;
      const double v = boundary_concavity(boundary, mp);
      if (!(v <= threshold)) continue;
      const int32_t lo = std::min(a, other), hi = std::max(a, other);
      queue.push(
          Candidate{v, lo, hi, version[static_cast<size_t>(lo)], version[static_cast<size_t>(hi)]});
    }
  };
  for (int32_t a = 0; a < graph.size(); ++a) push_pairs(a, true);
  const double small_area = mp.small_area_fraction * topo.total_area;
  std::vector<int32_t> both;
  int merges = 0;
  for (size_t popped = 0; !queue.empty(); ++popped) {
    if (interrupt && popped % 1024 == 0) interrupt();
    const Candidate c = queue.top();
    queue.pop();
    const size_t ua = static_cast<size_t>(c.a), ub = static_cast<size_t>(c.b);
    if (version[ua] != c.version_a || version[ub] != c.version_b) continue;
    if (mp.require_convex_union && std::min(area[ua], area[ub]) >= small_area) {
      both = faces[ua];
      both.insert(both.end(), faces[ub].begin(), faces[ub].end());
      const PartConvexity pc = part_convexity(mesh, topo, both, params.convexity);
      if (needs_split(pc, params.convexity)) continue;  // stays apart until a side changes
    }
    // b joins a (a < b): faces, area, boundaries; neighbours of b now border a.
    faces[ua].insert(faces[ua].end(), faces[ub].begin(), faces[ub].end());
    std::vector<int32_t>().swap(faces[ub]);
    area[ua] += area[ub];
    graph.contract(c.a, c.b);
    ++version[ua];
    ++version[ub];
    ++merges;
    // The merged part's boundaries are new.
    push_pairs(c.a, false);
  }
  return merges;
}

// Labels in order of each part's smallest face, what each input label became, which output
// parts are unions, and the convexity of those.
void number_merged_parts(const TriMesh& mesh, const Topology& topo,
                         const std::vector<int32_t>& labels,
                         RegionGraph<MergeBoundary>& graph, const Params& params,
                         const std::function<void()>& interrupt, MergeResult& out) {
  const size_t nf = labels.size();
  const size_t un = static_cast<size_t>(graph.size());
  std::vector<int32_t> new_of_group(un, -1);
  out.labels.resize(nf);
  int32_t m = 0;
  for (size_t f = 0; f < nf; ++f) {
    const size_t g = static_cast<size_t>(graph.find(labels[f]));
    if (new_of_group[g] < 0) new_of_group[g] = m++;
    out.labels[f] = new_of_group[g];
  }
  out.part_of.assign(un, -1);
  std::vector<int32_t> inputs_per_part(static_cast<size_t>(m), 0);
  for (size_t l = 0; l < un; ++l) {
    const int32_t p = new_of_group[static_cast<size_t>(graph.find(static_cast<int32_t>(l)))];
    out.part_of[l] = p;
    if (p >= 0) ++inputs_per_part[static_cast<size_t>(p)];
  }
  out.merged.assign(static_cast<size_t>(m), 0);
  std::vector<int32_t> merged_ids;
  std::vector<int32_t> slot(static_cast<size_t>(m), -1);
  for (int32_t p = 0; p < m; ++p) {
    if (inputs_per_part[static_cast<size_t>(p)] > 1) {
      out.merged[static_cast<size_t>(p)] = 1;
      slot[static_cast<size_t>(p)] = static_cast<int32_t>(merged_ids.size());
      merged_ids.push_back(p);
    }
  }
  out.convexity.assign(static_cast<size_t>(m), PartConvexity{});
  if (merged_ids.empty()) return;
  std::vector<std::vector<int32_t>> part_faces(merged_ids.size());
  for (size_t f = 0; f < nf; ++f) {
    const int32_t s = slot[static_cast<size_t>(out.labels[f])];
    if (s >= 0) part_faces[static_cast<size_t>(s)].push_back(static_cast<int32_t>(f));
  }
  parallel_for(merged_ids.size(), 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      if (interrupt) interrupt();
      out.convexity[static_cast<size_t>(merged_ids[i])] =
          part_convexity(mesh, topo, part_faces[i], params.convexity);
    }
  });
}

}  // namespace

MergeBoundary& MergeBoundary::operator+=(const MergeBoundary& other) {
  length += other.length;
  concave_length += other.concave_length;
  signed_angle += other.signed_angle;
  depth += other.depth;
  edges += other.edges;
  return *this;
}

double boundary_concavity(const MergeBoundary& b, const MergeParams& params) {
  if (b.length <= 0.0 || b.edges == 0) return 0.0;
  switch (params.criterion) {
    case MergeParams::Criterion::kConcaveFraction:
      return b.concave_length / b.length;
    case MergeParams::Criterion::kLocalDepth:
      return (b.depth / b.length) / (b.length / static_cast<double>(b.edges));
    case MergeParams::Criterion::kSignedAngle:
      return b.signed_angle / b.length * 180.0 / kPi;
  }
  return 0.0;
}

MergeResult merge_parts(const TriMesh& mesh, const Topology& topo,
                        const std::vector<int32_t>& labels, const std::vector<double>& local_depth,
                        const Params& params, const std::function<void()>& interrupt) {
  const int32_t n = check_merge_input(mesh, topo, labels, local_depth, params.merge);
  MergeResult out;
  RegionGraph<MergeBoundary> graph(n);
  if (params.merge.enabled && n > 1) {
    graph = boundary_graph(mesh, topo, labels, n, local_depth, params.merge);
    out.merges = greedy_merge(mesh, topo, labels, graph, params, interrupt);
  }
  number_merged_parts(mesh, topo, labels, graph, params, interrupt, out);
  return out;
}

}  // namespace cefm

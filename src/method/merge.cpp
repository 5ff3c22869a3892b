// Greedy merge of parts across boundaries that are not concave creases (kernels/merge.h).
#include "method/merge.h"

#include <algorithm>
#include <cmath>
#include <queue>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "core/parallel.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

struct Adjacent {
  int32_t other = -1;
  MergeBoundary boundary;
};

void add_into(MergeBoundary& to, const MergeBoundary& from) {
  to.length += from.length;
  to.concave_length += from.concave_length;
  to.signed_angle += from.signed_angle;
  to.depth += from.depth;
  to.edges += from.edges;
}

// Adds `b` to the entry of `other` in `list`, creating it when absent.
void accumulate(std::vector<Adjacent>& list, int32_t other, const MergeBoundary& b) {
  for (Adjacent& a : list) {
    if (a.other == other) {
      add_into(a.boundary, b);
      return;
    }
  }
  list.push_back(Adjacent{other, b});
}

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
    case MergeParams::Criterion::kConcaveFraction: return p.max_concave_fraction;
    case MergeParams::Criterion::kLocalDepth: return p.max_local_depth;
    case MergeParams::Criterion::kSignedAngle: return p.max_signed_angle_deg;
  }
  return 0.0;
}

}  // namespace

double boundary_concavity(const MergeBoundary& b, const MergeParams& params) {
  if (b.length <= 0.0 || b.edges == 0) return 0.0;
  switch (params.criterion) {
    case MergeParams::Criterion::kConcaveFraction: return b.concave_length / b.length;
    case MergeParams::Criterion::kLocalDepth:
      return (b.depth / b.length) / (b.length / static_cast<double>(b.edges));
    case MergeParams::Criterion::kSignedAngle: return b.signed_angle / b.length * 180.0 / kPi;
  }
  return 0.0;
}

MergeResult merge_parts(const TriMesh& mesh, const Topology& topo,
                        const std::vector<int32_t>& labels,
                        const std::vector<double>& local_depth, const Params& params) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  if (topo.num_faces() != mesh.num_faces() || topo.num_vertices() != mesh.num_vertices()) {
    throw std::invalid_argument("merge_parts: topology does not match the mesh");
  }
  if (labels.size() != nf) throw std::invalid_argument("merge_parts: labels need #F values");
  if (local_depth.size() != static_cast<size_t>(mesh.num_vertices())) {
    throw std::invalid_argument("merge_parts: local_depth needs #V values");
  }
  int32_t n = 0;
  for (int32_t l : labels) {
    if (l < 0) throw std::invalid_argument("merge_parts: negative label");
    n = std::max(n, l + 1);
  }
  const MergeParams& mp = params.merge;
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
  const size_t un = static_cast<size_t>(n);

  // Group of each input label: itself until it merges into a smaller label.
  std::vector<int32_t> group(un);
  for (int32_t l = 0; l < n; ++l) group[static_cast<size_t>(l)] = l;
  MergeResult out;

  if (mp.enabled && n > 1) {
    // Shared boundaries, summed per pair of labels in edge order.
    std::vector<std::vector<Adjacent>> adj(un);
    const double concave_angle = mp.concave_angle_deg * kPi / 180.0;
    const double diagonal = mesh.check().bbox.diagonal();
    const double sharp_angle = mp.sharp_concave_deg * kPi / 180.0;
    for (int32_t e = 0; e < topo.num_edges(); ++e) {
      const size_t ue = static_cast<size_t>(e);
      if (topo.edge_face_count[ue] != 2) continue;
      const int32_t la = labels[static_cast<size_t>(topo.edge_faces[ue][0])];
      const int32_t lb = labels[static_cast<size_t>(topo.edge_faces[ue][1])];
      if (la == lb) continue;
      const double len = topo.edge_lengths[ue];
      const double angle = topo.edge_angles[ue];
      const EdgeKind kind = topo.edge_kinds[ue];
      MergeBoundary b;
      b.length = len;
      b.edges = 1;
      bool concave = kind == EdgeKind::kConcave;
      if (concave && mp.concave_test == MergeParams::ConcaveTest::kAngle) {
        concave = angle > concave_angle;
      } else if (concave) {
        const double d = (topo.face_centroids[static_cast<size_t>(topo.edge_faces[ue][0])] -
                          topo.face_centroids[static_cast<size_t>(topo.edge_faces[ue][1])])
                             .norm();
        concave = angle > sharp_angle || angle * diagonal > mp.concave_curvature * d;
      }
      b.concave_length = concave ? len : 0.0;
      b.signed_angle = kind == EdgeKind::kConcave  ? len * angle
                       : kind == EdgeKind::kConvex ? -len * angle
                                                   : 0.0;
      const auto& ev = topo.edge_vertices[ue];
      b.depth = len * 0.5 *
                (local_depth[static_cast<size_t>(ev[0])] + local_depth[static_cast<size_t>(ev[1])]);
      accumulate(adj[static_cast<size_t>(la)], lb, b);
      accumulate(adj[static_cast<size_t>(lb)], la, b);
    }

    std::vector<std::vector<int32_t>> faces(un);
    std::vector<double> area(un, 0.0);
    for (size_t f = 0; f < nf; ++f) {
      const size_t l = static_cast<size_t>(labels[f]);
      faces[l].push_back(static_cast<int32_t>(f));
      area[l] += topo.face_areas[f];
    }
    std::vector<uint32_t> version(un, 0);
    const double threshold = threshold_of(mp);
    std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
    auto push_pairs = [&](int32_t a) {
      for (const Adjacent& x : adj[static_cast<size_t>(a)]) {
        const double v = boundary_concavity(x.boundary, mp);
        if (!(v <= threshold)) continue;
        const int32_t lo = std::min(a, x.other), hi = std::max(a, x.other);
        queue.push(Candidate{v, lo, hi, version[static_cast<size_t>(lo)],
                             version[static_cast<size_t>(hi)]});
      }
    };
    for (int32_t a = 0; a < n; ++a) {
      // Each pair once, from its smaller label.
      for (const Adjacent& x : adj[static_cast<size_t>(a)]) {
        if (x.other < a) continue;
        const double v = boundary_concavity(x.boundary, mp);
        if (v <= threshold) queue.push(Candidate{v, a, x.other, 0, 0});
      }
    }
    const double small_area = mp.small_area_fraction * topo.total_area;
    std::vector<int32_t> both;
    while (!queue.empty()) {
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
      group[ub] = c.a;
      std::vector<Adjacent> from_b = std::move(adj[ub]);
      adj[ub].clear();
      auto& la = adj[ua];
      la.erase(std::remove_if(la.begin(), la.end(),
                              [&](const Adjacent& x) { return x.other == c.b; }),
               la.end());
      for (const Adjacent& x : from_b) {
        if (x.other == c.a) continue;
        accumulate(la, x.other, x.boundary);
        auto& lc = adj[static_cast<size_t>(x.other)];
        lc.erase(std::remove_if(lc.begin(), lc.end(),
                                [&](const Adjacent& y) { return y.other == c.b; }),
                 lc.end());
        accumulate(lc, c.a, x.boundary);
      }
      ++version[ua];
      ++version[ub];
      ++out.merges;
      // The merged part's neighbours see a new boundary; a's other entries are new too.
      push_pairs(c.a);
    }
    // Path compression: every label to its final group's smallest label.
    for (size_t l = 0; l < un; ++l) {
      int32_t g = group[l];
      while (group[static_cast<size_t>(g)] != g) g = group[static_cast<size_t>(g)];
      group[l] = g;
    }
  }

  // Output labels in order of each part's smallest face.
  std::vector<int32_t> new_of_group(un, -1);
  out.labels.resize(nf);
  int32_t m = 0;
  for (size_t f = 0; f < nf; ++f) {
    const size_t g = static_cast<size_t>(group[static_cast<size_t>(labels[f])]);
    if (new_of_group[g] < 0) new_of_group[g] = m++;
    out.labels[f] = new_of_group[g];
  }
  out.part_of.assign(un, -1);
  std::vector<int32_t> inputs_per_part(static_cast<size_t>(m), 0);
  for (size_t l = 0; l < un; ++l) {
    const int32_t p = new_of_group[static_cast<size_t>(group[l])];
    out.part_of[l] = p;
    if (p >= 0) ++inputs_per_part[static_cast<size_t>(p)];
  }
  out.merged.assign(static_cast<size_t>(m), 0);
  std::vector<int32_t> merged_ids;
  for (int32_t p = 0; p < m; ++p) {
    if (inputs_per_part[static_cast<size_t>(p)] > 1) {
      out.merged[static_cast<size_t>(p)] = 1;
      merged_ids.push_back(p);
    }
  }
  out.convexity.assign(static_cast<size_t>(m), PartConvexity{});
  if (!merged_ids.empty()) {
    std::vector<std::vector<int32_t>> part_faces(merged_ids.size());
    std::vector<int32_t> slot(static_cast<size_t>(m), -1);
    for (size_t i = 0; i < merged_ids.size(); ++i) {
      slot[static_cast<size_t>(merged_ids[i])] = static_cast<int32_t>(i);
    }
    for (size_t f = 0; f < nf; ++f) {
      const int32_t s = slot[static_cast<size_t>(out.labels[f])];
      if (s >= 0) part_faces[static_cast<size_t>(s)].push_back(static_cast<int32_t>(f));
    }
    parallel_for(merged_ids.size(), 1, [&](size_t begin, size_t end) {
      for (size_t i = begin; i < end; ++i) {
        out.convexity[static_cast<size_t>(merged_ids[i])] =
            part_convexity(mesh, topo, part_faces[i], params.convexity);
      }
    });
  }
  return out;
}

std::vector<int32_t> merge_assembled_parts(const TriMesh& mesh, const Topology& topo,
                                           const std::vector<int32_t>& labels,
                                           const std::vector<double>& local_depth,
                                           const Params& params, HeuristicLog* log) {
  if (!params.merge.enabled) return labels;
  MergeResult r = merge_parts(mesh, topo, labels, local_depth, params);
  if (log == nullptr) return std::move(r.labels);
  if (log->parts.size() != r.part_of.size()) {
    throw std::invalid_argument("merge_assembled_parts: log parts do not match the labels");
  }
  std::vector<HeuristicPart> parts(r.merged.size());
  std::vector<uint8_t> seen(r.merged.size(), 0);
  for (size_t l = 0; l < log->parts.size(); ++l) {
    if (r.part_of[l] < 0) continue;  // a label without faces
    const size_t p = static_cast<size_t>(r.part_of[l]);
    HeuristicPart& from = log->parts[l];
    HeuristicPart& to = parts[p];
    if (!seen[p]) {
      seen[p] = 1;
      to = std::move(from);
      continue;
    }
    to.faces.insert(to.faces.end(), from.faces.begin(), from.faces.end());
    to.area += from.area;
    to.depth = std::min(to.depth, from.depth);
  }
  for (size_t p = 0; p < parts.size(); ++p) {
    if (!r.merged[p]) continue;
    std::sort(parts[p].faces.begin(), parts[p].faces.end());
    parts[p].convexity = r.convexity[p].convexity;
    parts[p].degenerate = r.convexity[p].degenerate;
  }
  log->parts = std::move(parts);
  return std::move(r.labels);
}

}  // namespace cefm

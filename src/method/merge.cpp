// Greedy merge of parts across boundaries that are not concave creases (method/merge.h).
#include "method/merge.h"

#include <algorithm>
#include <array>
#include <limits>
#include <map>
#include <numeric>
#include <string>
#include <cmath>
#include <queue>
#include <stdexcept>
#include <tuple>
#include <utility>

#include "core/disjoint_sets.h"
#include "core/gaps.h"
#include "core/parallel.h"
#include "core/region_graph.h"

namespace cefm {
namespace {

constexpr double kPi = 3.14159265358979323846;

// A candidate pair in the queue: smallest value first, then smaller labels. The proximity
// merge recognises stale entries (either side changed since) by the versions; the boundary
// merge by the pair's value now (greedy_merge).
struct Candidate {
  double value;
  int32_t a, b;
  uint32_t version_a = 0, version_b = 0;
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
MergeBoundary edge_boundary(const TriMesh& mesh, const Topology& topo, const EdgeAngles& angles,
                            size_t e,
                            const std::vector<double>& local_depth, const MergeParams& mp) {
  const double len = topo.edge_lengths[e];
  const double angle = angles.angles[e];
  const EdgeKind kind = angles.kinds[e];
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
                                          const EdgeAngles& angles,
                                          const std::vector<int32_t>& labels, int32_t n,
                                          const std::vector<double>& local_depth,
                                          const MergeParams& mp) {
  RegionGraph<MergeBoundary> graph(n);
  for (int32_t e = 0; e < topo.num_edges(); ++e) {
    const size_t ue = static_cast<size_t>(e);
    if (topo.edge_face_count[ue] != 2) continue;
    const int32_t la = labels[static_cast<size_t>(topo.edge_faces[ue][0])];
    const int32_t lb = labels[static_cast<size_t>(topo.edge_faces[ue][1])];
    if (la != lb) graph.add(la, lb, edge_boundary(mesh, topo, angles, ue, local_depth, mp));
  }
  return graph;
}

// The greedy pass of merge_parts over `graph`: every step down to one part over shared
// boundaries (the first `default_merges` of them the ones the threshold allows), appended to
// `steps`; `graph` ends contracted over all of them.
void greedy_merge(const TriMesh& mesh, const Topology& topo, const std::vector<int32_t>& labels,
                  RegionGraph<MergeBoundary>& graph, const Params& params, int32_t parts,
                  const std::function<void()>& interrupt, std::vector<MergeStep>& steps,
                  int& default_merges) {
  const MergeParams& mp = params.merge;
  const size_t un = static_cast<size_t>(graph.size());
  // Faces per part for the convex-union test; areas for it and for pair_value.
  std::vector<std::vector<int32_t>> faces(un);
  std::vector<double> area(un, 0.0);
  const bool by_shape = mp.patch_exponent > 0.0;
  for (size_t f = 0; f < labels.size(); ++f) {
    const size_t l = static_cast<size_t>(labels[f]);
    if (mp.require_convex_union) faces[l].push_back(static_cast<int32_t>(f));
    area[l] += topo.face_areas[f];
  }
  const double threshold = threshold_of(mp);
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  // The pair's value now, when a and b still share a boundary; a value that is not a number
  // counts as +infinity, so it never qualifies and still orders.
  auto value_of = [&](int32_t a, int32_t b, double* v) {
    const auto& near = graph.neighbors(a);
    const auto it = near.find(b);
    if (it == near.end()) return false;
    *v = pair_value(it->second,
                    std::min(area[static_cast<size_t>(a)], area[static_cast<size_t>(b)]), mp);
    if (std::isnan(*v)) *v = std::numeric_limits<double>::infinity();
    return true;
  };
  auto push = [&](int32_t a, int32_t b) {
    double v = 0.0;
    if (value_of(a, b, &v)) queue.push(Candidate{v, std::min(a, b), std::max(a, b), 0, 0});
  };
  // A queued pair is current while the two still share a boundary of the same value: a
  // contraction re-queues exactly the pairs whose boundary it changed, so each live pair has
  // one current entry and a part's other pairs stay queued as they were.
  auto fresh = [&](const Candidate& c) {
    double v = 0.0;
    return value_of(c.a, c.b, &v) && v == c.value;
  };
  for (int32_t a = 0; a < graph.size(); ++a) {
    for (const auto& [other, boundary] : graph.neighbors(a)) {
      if (other > a) push(a, other);
    }
  }
  const double small_area = mp.small_area_fraction * topo.total_area;
  std::vector<int32_t> both;
  std::vector<Candidate> rejected;  // by the convex-union test, while the threshold holds
  // Per part, the parts it was kept apart from: tried again once it changes.
  std::vector<std::vector<int32_t>> rejected_with(un);
  bool forcing = false;             // past the threshold's cut
  std::vector<int32_t> moved;
  for (size_t popped = 0;; ++popped) {
    if (interrupt && popped % 1024 == 0) interrupt();
    if (!forcing && (queue.empty() || !(queue.top().value <= threshold))) {
      // The threshold's answer is complete; what follows only deepens the hierarchy, and the
      // pairs the convex-union test kept apart are candidates again.
      forcing = true;
      default_merges = static_cast<int>(steps.size());
      for (const Candidate& c : rejected)
        if (fresh(c)) queue.push(c);
      std::vector<Candidate>().swap(rejected);
      std::vector<std::vector<int32_t>>().swap(rejected_with);
    }
    if (queue.empty()) break;
    const Candidate c = queue.top();
    queue.pop();
    const size_t ua = static_cast<size_t>(c.a), ub = static_cast<size_t>(c.b);
    if (!fresh(c)) continue;
    if (!forcing && mp.require_convex_union && std::min(area[ua], area[ub]) >= small_area) {
      both = faces[ua];
      both.insert(both.end(), faces[ub].begin(), faces[ub].end());
      const PartConvexity pc = part_convexity(mesh, topo, both, params.convexity);
      if (needs_split(pc, params.convexity)) {  // stays apart until a side changes
        rejected.push_back(c);
        rejected_with[ua].push_back(c.b);
        rejected_with[ub].push_back(c.a);
        continue;
      }
    }
    // b joins a (a < b): faces, area, boundaries; neighbours of b now border a.
    if (mp.require_convex_union) {
      faces[ua].insert(faces[ua].end(), faces[ub].begin(), faces[ub].end());
      std::vector<int32_t>().swap(faces[ub]);
    }
    const double area_before = area[ua];
    area[ua] += area[ub];
    moved.clear();
    for (const auto& [other, boundary] : graph.neighbors(c.b)) {
      if (other != c.a) moved.push_back(other);
    }
    if (by_shape) {
      // pair_value reads the smaller side's area: a's pairs with a part larger than a was
      // have a new value; the others (a hub's many small neighbours) keep theirs.
      for (const auto& [other, boundary] : graph.neighbors(c.a)) {
        if (other != c.b && area[static_cast<size_t>(other)] > area_before) {
          moved.push_back(other);
        }
      }
    }
    graph.contract(c.a, c.b);
    --parts;
    steps.push_back(MergeStep{c.a, c.b, c.value, MergeStep::Kind::kBoundary, parts});
    // New or summed boundaries of a: b's neighbours. And a changed, so the pairs the
    // convex-union test refused it (or b) are asked again.
    for (int32_t other : moved) push(c.a, other);
    if (!forcing) {
      for (size_t side : {ua, ub}) {
        for (int32_t other : rejected_with[side]) {
          if (other != c.a && other != c.b) push(c.a, other);
        }
      }
      rejected_with[ua].clear();
      std::vector<int32_t>().swap(rejected_with[ub]);
    }
  }
}

// (gap + min(size_a, size_b)) / mesh diagonal: the closer and the smaller the smaller side,
// the sooner the two join. With gap alone over the smaller size, a small piece far out would
// stay apart longest and single linkage would chain every touching piece into one part
// first; with the smaller side's size added, small pieces join their nearest neighbour
// first and the large, separate ones are the last parts left.
double proximity_score(double gap, double size_a, double size_b, double diagonal) {
  const double g = gap > 0.0 ? gap : 0.0;
  return diagonal > 0.0 ? (g + std::min(size_a, size_b)) / diagonal : 0.0;
}

// After the boundary merges (`graph` contracted over them): the remaining pieces join on
// proximity_score, smallest first, a union's gap to another part the smallest of its members'
// (single linkage) and its bounding box the union's, down to one part.
void proximity_merge(const TriMesh& mesh, const std::vector<int32_t>& labels,
                     RegionGraph<MergeBoundary>& graph, int32_t parts,
                     const std::function<void()>& interrupt, std::vector<MergeStep>& steps) {
  if (parts <= 1) return;
  const int32_t n = graph.size();
  const size_t un = static_cast<size_t>(n);
  std::vector<int32_t> piece(un, -1);
  std::vector<Eigen::Vector3d> lo(un, Eigen::Vector3d::Constant(std::numeric_limits<double>::max()));
  std::vector<Eigen::Vector3d> hi(un, Eigen::Vector3d::Constant(-std::numeric_limits<double>::max()));
  for (size_t f = 0; f < labels.size(); ++f) {
    const size_t l = static_cast<size_t>(labels[f]);
    const int32_t p = graph.find(labels[f]);
    piece[l] = p;
    for (int32_t v : mesh.triangles()[f]) {
      const Eigen::Vector3d& x = mesh.position(v);
      lo[static_cast<size_t>(p)] = lo[static_cast<size_t>(p)].cwiseMin(x);
      hi[static_cast<size_t>(p)] = hi[static_cast<size_t>(p)].cwiseMax(x);
    }
  }
  RegionGraph<Gap> gaps = proximity_graph(mesh, labels, piece, parts, interrupt);
  const double diagonal = mesh.check().bbox.diagonal();
  auto size_of = [&](int32_t p) {
    return (hi[static_cast<size_t>(p)] - lo[static_cast<size_t>(p)]).norm();
  };
  std::vector<uint32_t> version(un, 0);
  std::priority_queue<Candidate, std::vector<Candidate>, std::greater<Candidate>> queue;
  auto push_pairs = [&](int32_t a, bool once) {
    for (const auto& [other, gap] : gaps.neighbors(a)) {
      if (once && other < a) continue;
      const int32_t x = std::min(a, other), y = std::max(a, other);
      queue.push(Candidate{proximity_score(gap.d, size_of(x), size_of(y), diagonal), x, y,
                           version[static_cast<size_t>(x)], version[static_cast<size_t>(y)]});
    }
  };
  for (int32_t a = 0; a < n; ++a) push_pairs(a, true);
  for (size_t popped = 0; !queue.empty(); ++popped) {
    if (interrupt && popped % 1024 == 0) interrupt();
    const Candidate c = queue.top();
    queue.pop();
    const size_t ua = static_cast<size_t>(c.a), ub = static_cast<size_t>(c.b);
    if (version[ua] != c.version_a || version[ub] != c.version_b) continue;
    gaps.contract(c.a, c.b);
    lo[ua] = lo[ua].cwiseMin(lo[ub]);
    hi[ua] = hi[ua].cwiseMax(hi[ub]);
    ++version[ua];
    ++version[ub];
    --parts;
    steps.push_back(MergeStep{c.a, c.b, c.value, MergeStep::Kind::kProximity, parts});
    push_pairs(c.a, false);
  }
}

// Labels in order of each part's smallest face, what each input label became, which output
// parts are unions, and the convexity of those; `group` is each input label's part name.
void number_merged_parts(const TriMesh& mesh, const Topology& topo,
                         const std::vector<int32_t>& labels, const std::vector<int32_t>& group,
                         const Params& params, const std::function<void()>& interrupt,
                         MergeResult& out) {
  const size_t nf = labels.size();
  const size_t un = group.size();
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

double pair_value(const MergeBoundary& b, double smaller_area, const MergeParams& params) {
  const double concavity = boundary_concavity(b, params);
  if (!(params.patch_exponent > 0.0) || !(smaller_area > 0.0) || !(b.length > 0.0)) {
    return concavity;
  }
  const double p = b.length / std::sqrt(smaller_area);
  return concavity * std::pow(params.patch_reference / p, params.patch_exponent);
}

int merge_cut(const MergeParams& p, int32_t input_parts, int default_merges,
              int hierarchy_steps, std::string& warning) {
  warning.clear();
  const int32_t fewest = input_parts - hierarchy_steps;
  const int32_t by_threshold = input_parts - default_merges;
  int32_t want = by_threshold;
  if (p.parts > 0) {
    want = p.parts;
  } else {
    if (p.min_parts > 0) want = std::max(want, static_cast<int32_t>(p.min_parts));
    if (p.max_parts > 0) want = std::min(want, static_cast<int32_t>(p.max_parts));
  }
  if (want > input_parts) {
    warning = "merge: " + std::to_string(want) + " parts asked for, but there are only " +
              std::to_string(input_parts) + " before the merge; keeping them all";
    want = input_parts;
  } else if (want < fewest) {
    warning = "merge: " + std::to_string(want) + " parts asked for, but the parts join into no " +
              "fewer than " + std::to_string(fewest);
    want = fewest;
  }
  return input_parts - want;
}

std::vector<int32_t> cut_groups(const std::vector<MergeStep>& hierarchy, int steps,
                                int32_t num_labels) {
  if (steps < 0 || static_cast<size_t>(steps) > hierarchy.size()) {
    throw std::invalid_argument("cut_groups: more steps than the hierarchy has");
  }
  std::vector<int32_t> group(static_cast<size_t>(num_labels));
  std::iota(group.begin(), group.end(), 0);
  for (int i = 0; i < steps; ++i) {
    const MergeStep& s = hierarchy[static_cast<size_t>(i)];
    if (s.a < 0 || s.b <= s.a || s.b >= num_labels) {
      throw std::invalid_argument("cut_groups: a step names a part that does not exist");
    }
    group[static_cast<size_t>(s.b)] = s.a;
  }
  // Each name points at a smaller one (or itself), so one ascending pass resolves them all.
  for (size_t l = 0; l < group.size(); ++l) group[l] = group[static_cast<size_t>(group[l])];
  return group;
}

BoundaryMerges boundary_merges(const TriMesh& mesh, const Topology& topo, const EdgeAngles& angles,
                               const std::vector<int32_t>& labels,
                               const std::vector<double>& local_depth, const Params& params,
                               const std::function<void()>& interrupt) {
  const int32_t n = check_merge_input(mesh, topo, labels, local_depth, params.merge);
  if (angles.angles.size() != static_cast<size_t>(topo.num_edges()) ||
      angles.kinds.size() != static_cast<size_t>(topo.num_edges())) {
    throw std::invalid_argument("merge_parts: angles need one value per edge");
  }
  BoundaryMerges out;
  out.labels = n;
  std::vector<uint8_t> used(static_cast<size_t>(n), 0);
  for (int32_t l : labels) used[static_cast<size_t>(l)] = 1;
  out.input_parts = static_cast<int32_t>(std::count(used.begin(), used.end(), 1));
  if (params.merge.enabled && out.input_parts > 1) {
    RegionGraph<MergeBoundary> graph =
        boundary_graph(mesh, topo, angles, labels, n, local_depth, params.merge);
    greedy_merge(mesh, topo, labels, graph, params, out.input_parts, interrupt, out.steps,
                 out.default_merges);
  }
  return out;
}

BoundaryMerges replay_merges(const BoundaryMerges& before, const std::vector<int32_t>& old_of,
                             const std::vector<int32_t>& piece_of,
                             const std::vector<double>& piece_score,
                             const std::vector<double>& piece_area) {
  const int32_t n = static_cast<int32_t>(old_of.size());
  const int32_t pieces = static_cast<int32_t>(piece_area.size());
  if (piece_of.size() != old_of.size() || piece_score.size() != piece_area.size()) {
    throw std::invalid_argument("replay_merges: one piece and one old label per label");
  }
  for (int32_t l = 0; l < n; ++l) {
    if (old_of[static_cast<size_t>(l)] < 0 || old_of[static_cast<size_t>(l)] >= before.labels ||
        piece_of[static_cast<size_t>(l)] < 0 || piece_of[static_cast<size_t>(l)] >= pieces) {
      throw std::invalid_argument("replay_merges: an old label or a piece is out of range");
    }
  }
  for (const MergeStep& s : before.steps) {
    if (s.a < 0 || s.b <= s.a || s.b >= before.labels) {
      throw std::invalid_argument("replay_merges: a step names a part that does not exist");
    }
  }
  // Clusters of new labels, each named by its smallest label; old parts likewise.
  DisjointSets up(static_cast<size_t>(n)), old_up(static_cast<size_t>(before.labels));
  BoundaryMerges out;
  out.labels = n;
  out.input_parts = n;
  int32_t parts = n;
  auto join = [&](int32_t x, int32_t y, double score) {
    x = up.find(x);
    y = up.find(y);
    if (!up.unite(x, y)) return;
    out.steps.push_back(
        {std::min(x, y), std::max(x, y), score, MergeStep::Kind::kBoundary, --parts});
  };
  // Per old part (by its name), a label of it in each piece it reaches.
  std::vector<std::map<int32_t, int32_t>> reach(static_cast<size_t>(before.labels));
  for (int32_t l = 0; l < n; ++l) {
    reach[static_cast<size_t>(old_of[static_cast<size_t>(l)])].emplace(
        piece_of[static_cast<size_t>(l)], l);
  }
  // Each default part's pieces rejoin its largest one, the least kept apart first.
  auto rejoin = [&] {
    out.default_merges = static_cast<int>(out.steps.size());
    struct Rejoin {
      int32_t piece, label, into;
    };
    std::vector<Rejoin> order;
    for (const std::map<int32_t, int32_t>& r : reach) {
      if (r.size() < 2) continue;
      auto largest = r.begin();
      for (auto it = r.begin(); it != r.end(); ++it) {
        if (piece_area[static_cast<size_t>(it->first)] >
            piece_area[static_cast<size_t>(largest->first)]) {
          largest = it;
        }
      }
      for (const auto& [piece, l] : r) {
        if (piece != largest->first) order.push_back({piece, l, largest->second});
      }
    }
    std::stable_sort(order.begin(), order.end(), [&](const Rejoin& x, const Rejoin& y) {
      return piece_score[static_cast<size_t>(x.piece)] < piece_score[static_cast<size_t>(y.piece)];
    });
    for (const Rejoin& r : order) join(r.into, r.label, piece_score[static_cast<size_t>(r.piece)]);
  };
  const size_t defaults =
      std::min(before.steps.size(), static_cast<size_t>(std::max(0, before.default_merges)));
  for (size_t i = 0; i < before.steps.size(); ++i) {
    if (i == defaults) rejoin();
    const MergeStep& s = before.steps[i];
    const int32_t a = old_up.find(s.a), b = old_up.find(s.b);
    if (a == b) continue;
    std::map<int32_t, int32_t>& ra = reach[static_cast<size_t>(std::min(a, b))];
    std::map<int32_t, int32_t>& rb = reach[static_cast<size_t>(std::max(a, b))];
    if (ra.empty() || rb.empty()) {
      ra.insert(rb.begin(), rb.end());
    } else if (i < defaults) {
      for (const auto& [piece, l] : rb) {
        const auto it = ra.find(piece);
        if (it == ra.end()) {
          ra.emplace(piece, l);
        } else {
          join(it->second, l, s.score);
        }
      }
    } else {
      // After the rejoins every old part is one cluster.
      join(ra.begin()->second, rb.begin()->second, s.score);
      for (const auto& [piece, l] : rb) ra.emplace(piece, l);
    }
    rb.clear();
    old_up.unite(a, b);
  }
  if (defaults == before.steps.size()) rejoin();
  return out;
}

MergeResult finish_merge(const TriMesh& mesh, const Topology& topo,
                         const std::vector<int32_t>& labels, const BoundaryMerges& boundary,
                         const Params& params, const std::function<void()>& interrupt) {
  if (labels.size() != static_cast<size_t>(mesh.num_faces()) ||
      topo.num_faces() != mesh.num_faces()) {
    throw std::invalid_argument("finish_merge: labels or topology do not match the mesh");
  }
  const int32_t n = boundary.labels;
  for (int32_t l : labels) {
    if (l < 0 || l >= n) throw std::invalid_argument("finish_merge: a label is out of range");
  }
  MergeResult out;
  out.input_parts = boundary.input_parts;
  if (params.merge.enabled && out.input_parts > 1) {
    out.hierarchy = boundary.steps;
    out.default_merges = boundary.default_merges;
    RegionGraph<MergeBoundary> graph(n);
    for (const MergeStep& s : out.hierarchy) {
      if (s.a < 0 || s.b <= s.a || s.b >= n) {
        throw std::invalid_argument("finish_merge: a step names a part that does not exist");
      }
      graph.contract(s.a, s.b);
    }
    proximity_merge(mesh, labels, graph,
                    out.input_parts - static_cast<int32_t>(out.hierarchy.size()), interrupt,
                    out.hierarchy);
    std::string warning;
    out.merges = merge_cut(params.merge, out.input_parts, out.default_merges,
                           static_cast<int>(out.hierarchy.size()), warning);
    if (!warning.empty()) out.warnings.push_back(warning);
  }
  number_merged_parts(mesh, topo, labels, cut_groups(out.hierarchy, out.merges, n), params,
                      interrupt, out);
  return out;
}

MergeResult merge_parts(const TriMesh& mesh, const Topology& topo, const EdgeAngles& angles,
                        const std::vector<int32_t>& labels, const std::vector<double>& local_depth,
                        const Params& params, const std::function<void()>& interrupt) {
  return finish_merge(mesh, topo, labels,
                      boundary_merges(mesh, topo, angles, labels, local_depth, params, interrupt),
                      params, interrupt);
}

}  // namespace cefm

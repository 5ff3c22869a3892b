// The benchmark's error measures, following segEval (MeshsegBenchmark-1.0) term by term so
// that its numbers are reproduced, including its normalisations: consistency errors are
// face-count weighted sums divided by the face count (also for the area variants, which
// only normalise the set differences by area), the Rand index divides by the integer
// (nFaces - 1) / 2, and the cut discrepancy averages over every vertex at distance exactly
// zero from the other side's cut.
#include "eval/metrics.h"

#include "core/topology.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <functional>
#include <queue>
#include <stdexcept>
#include <string>
#include <utility>

namespace cefm {
namespace {

// segEval's "unreached" distance (its Dijkstra starts every vertex at FLT_MAX).
constexpr double kUnreached = static_cast<double>(FLT_MAX);

// One cell of the contingency table: faces in seg segment a and ref segment b.
struct Cell {
  int32_t a = 0;
  int32_t b = 0;
  int64_t count = 0;
  double area = 0.0;
};

// Labels to dense ids 0..n-1 in ascending order of label value (so labels that already are
// 0..n-1 keep their numbers).
std::vector<int32_t> dense_labels(const std::vector<int32_t>& labels, int32_t* num_segments) {
  std::vector<int32_t> dense(labels.size());
  if (labels.empty()) {
    *num_segments = 0;
    return dense;
  }
  const auto [lo_it, hi_it] = std::minmax_element(labels.begin(), labels.end());
  const int64_t lo = *lo_it;
  const int64_t span = static_cast<int64_t>(*hi_it) - lo + 1;
  if (span <= 4 * static_cast<int64_t>(labels.size()) + 16) {
    std::vector<int32_t> id(static_cast<size_t>(span), -1);
    for (int32_t l : labels) id[static_cast<size_t>(l - lo)] = 0;
    int32_t n = 0;
    for (auto& v : id) {
      if (v == 0) v = n++;
    }
    for (size_t f = 0; f < labels.size(); ++f) dense[f] = id[static_cast<size_t>(labels[f] - lo)];
    *num_segments = n;
  } else {
    std::vector<int32_t> values(labels);
    std::sort(values.begin(), values.end());
    values.erase(std::unique(values.begin(), values.end()), values.end());
    for (size_t f = 0; f < labels.size(); ++f) {
      dense[f] = static_cast<int32_t>(
          std::lower_bound(values.begin(), values.end(), labels[f]) - values.begin());
    }
    *num_segments = static_cast<int32_t>(values.size());
  }
  return dense;
}

// Non-empty cells in row-major (a, b) order, each accumulated in face order.
std::vector<Cell> contingency(const std::vector<int32_t>& a, int32_t na,
                              const std::vector<int32_t>& b, int32_t nb,
                              const std::vector<double>& face_areas) {
  const size_t nf = a.size();
  const int64_t cells = static_cast<int64_t>(na) * nb;
  std::vector<Cell> out;
  if (cells <= 4 * static_cast<int64_t>(nf) + 1024) {
    std::vector<int64_t> count(static_cast<size_t>(cells), 0);
    std::vector<double> area(static_cast<size_t>(cells), 0.0);
    for (size_t f = 0; f < nf; ++f) {
      const size_t k = static_cast<size_t>(a[f]) * static_cast<size_t>(nb) +
                       static_cast<size_t>(b[f]);
      count[k] += 1;
      area[k] += face_areas[f];
    }
    for (int64_t k = 0; k < cells; ++k) {
      if (count[static_cast<size_t>(k)] == 0) continue;
      out.push_back(Cell{static_cast<int32_t>(k / nb), static_cast<int32_t>(k % nb),
                         count[static_cast<size_t>(k)], area[static_cast<size_t>(k)]});
    }
    return out;
  }
  // Many segments on both sides: sort (cell, face) keys instead of a dense table.
  std::vector<std::pair<int64_t, int32_t>> keys(nf);
  for (size_t f = 0; f < nf; ++f) {
    keys[f] = {static_cast<int64_t>(a[f]) * nb + b[f], static_cast<int32_t>(f)};
  }
  std::sort(keys.begin(), keys.end());
  for (size_t i = 0; i < nf;) {
    const int64_t k = keys[i].first;
    Cell c{static_cast<int32_t>(k / nb), static_cast<int32_t>(k % nb), 0, 0.0};
    for (; i < nf && keys[i].first == k; ++i) {
      c.count += 1;
      c.area += face_areas[static_cast<size_t>(keys[i].second)];
    }
    out.push_back(c);
  }
  return out;
}

// segEval's CN2(N, den): N / den * (N - 1) / 2, evaluated left to right in double.
double pairs_over(int64_t n, double den) {
  return static_cast<double>(n) / den * static_cast<double>(n - 1) / 2.0;
}

// 1 - area_in / area_total, with 0 for an empty (zero-area) total.
double area_difference(double area_in, double area_total) {
  return area_total > 0.0 ? 1.0 - area_in / area_total : 0.0;
}

}  // namespace

SegmentationEvaluator::SegmentationEvaluator(const TriMesh& mesh)
    : num_faces_(mesh.num_faces()), num_vertices_(mesh.num_vertices()) {
  const Topology topo = build_topology(mesh);
  const size_t nf = static_cast<size_t>(num_faces_);

  // Face areas and centroids exactly as segEval's mesh computes them.
  face_areas_.resize(nf);
  std::vector<Vec3> centroids(nf);
  for (size_t f = 0; f < nf; ++f) {
    const Tri& t = mesh.triangle(static_cast<int32_t>(f));
    const Vec3& p0 = mesh.position(t[0]);
    const Vec3& p1 = mesh.position(t[1]);
    const Vec3& p2 = mesh.position(t[2]);
    face_areas_[f] = 0.5 * (p1 - p0).cross(p2 - p0).norm();
    centroids[f] = (p0 + p1 + p2) / 3.0;
  }
  Vec3 centroid = Vec3::Zero();
  double area = 0.0;
  for (size_t f = 0; f < nf; ++f) {
    centroid += face_areas_[f] * centroids[f];
    area += face_areas_[f];
  }
  total_area_ = area;
  if (area != 0.0) centroid /= area;
  double distance = 0.0;
  for (size_t f = 0; f < nf; ++f) distance += face_areas_[f] * (centroids[f] - centroid).norm();
  average_radius_ = area != 0.0 ? distance / area : 0.0;

  // Vertex graph over unique edges, and the edges a cut can run along.
  const int32_t ne = topo.num_edges();
  adj_offsets_.assign(static_cast<size_t>(num_vertices_) + 1, 0);
  for (int32_t e = 0; e < ne; ++e) {
    const auto& ev = topo.edge_vertices[static_cast<size_t>(e)];
    ++adj_offsets_[static_cast<size_t>(ev[0]) + 1];
    ++adj_offsets_[static_cast<size_t>(ev[1]) + 1];
  }
  for (size_t v = 0; v < static_cast<size_t>(num_vertices_); ++v) {
    adj_offsets_[v + 1] += adj_offsets_[v];
  }
  adj_vertex_.resize(static_cast<size_t>(2) * static_cast<size_t>(ne));
  adj_length_.resize(adj_vertex_.size());
  std::vector<int32_t> fill(adj_offsets_.begin(), adj_offsets_.end() - 1);
  for (int32_t e = 0; e < ne; ++e) {
    const auto& ev = topo.edge_vertices[static_cast<size_t>(e)];
    const double len = (mesh.position(ev[0]) - mesh.position(ev[1])).norm();
    for (int s = 0; s < 2; ++s) {
      const size_t slot = static_cast<size_t>(fill[static_cast<size_t>(ev[s])]++);
      adj_vertex_[slot] = ev[1 - s];
      adj_length_[slot] = len;
    }
    const auto& ef = topo.edge_faces[static_cast<size_t>(e)];
    if (topo.edge_face_count[static_cast<size_t>(e)] == 2 && ef[0] >= 0 && ef[1] >= 0) {
      manifold_edges_.push_back({ef[0], ef[1], ev[0], ev[1]});
    }
  }
}

SegmentationEvaluator::Prepared SegmentationEvaluator::prepare(
    const std::vector<int32_t>& labels) const {
  if (labels.size() != static_cast<size_t>(num_faces_)) {
    throw std::invalid_argument("segmentation has " + std::to_string(labels.size()) +
                                " labels for a mesh of " + std::to_string(num_faces_) +
                                " faces");
  }
  Prepared p;
  int32_t n = 0;
  p.dense = dense_labels(labels, &n);
  p.sizes.assign(static_cast<size_t>(n), 0);
  p.areas.assign(static_cast<size_t>(n), 0.0);
  for (size_t f = 0; f < p.dense.size(); ++f) {
    p.sizes[static_cast<size_t>(p.dense[f])] += 1;
    p.areas[static_cast<size_t>(p.dense[f])] += face_areas_[f];
  }

  // Multi-source Dijkstra from every endpoint of an edge whose two faces differ.
  p.cut_distance.assign(static_cast<size_t>(num_vertices_), kUnreached);
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (const auto& e : manifold_edges_) {
    if (p.dense[static_cast<size_t>(e[0])] == p.dense[static_cast<size_t>(e[1])]) continue;
    p.has_cut = true;
    for (int s = 2; s < 4; ++s) {
      double& d = p.cut_distance[static_cast<size_t>(e[s])];
      if (d != 0.0) {
        d = 0.0;
        heap.push({0.0, e[s]});
      }
    }
  }
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > p.cut_distance[static_cast<size_t>(v)]) continue;
    const int32_t end = adj_offsets_[static_cast<size_t>(v) + 1];
    for (int32_t k = adj_offsets_[static_cast<size_t>(v)]; k < end; ++k) {
      const int32_t w = adj_vertex_[static_cast<size_t>(k)];
      const double nd = d + adj_length_[static_cast<size_t>(k)];
      double& dw = p.cut_distance[static_cast<size_t>(w)];
      if (nd < dw) {
        dw = nd;
        heap.push({nd, w});
      }
    }
  }
  return p;
}

SegmentationScores SegmentationEvaluator::compare(const Prepared& seg,
                                                  const Prepared& ref) const {
  if (seg.dense.size() != static_cast<size_t>(num_faces_) ||
      ref.dense.size() != static_cast<size_t>(num_faces_) ||
      seg.cut_distance.size() != static_cast<size_t>(num_vertices_) ||
      ref.cut_distance.size() != static_cast<size_t>(num_vertices_)) {
    throw std::invalid_argument("prepared segmentation does not belong to this mesh");
  }
  SegmentationScores s;
  if (num_faces_ == 0) return s;
  const int32_t n1 = seg.num_segments();
  const int32_t n2 = ref.num_segments();
  const double nf = static_cast<double>(num_faces_);
  const std::vector<Cell> cells = contingency(seg.dense, n1, ref.dense, n2, face_areas_);

  // Consistency errors (Martin et al. 2001), only when neither side is trivial.
  if (n1 != 1 && n2 != 1 && n1 != num_faces_ && n2 != num_faces_) {
    double e12 = 0.0, e21 = 0.0, emin = 0.0, ea12 = 0.0, ea21 = 0.0, eamin = 0.0;
    for (const Cell& c : cells) {
      const double inter = static_cast<double>(c.count);
      const double d12 = 1.0 - inter / seg.sizes[static_cast<size_t>(c.a)];
      const double d21 = 1.0 - inter / ref.sizes[static_cast<size_t>(c.b)];
      const double a12 = area_difference(c.area, seg.areas[static_cast<size_t>(c.a)]);
      const double a21 = area_difference(c.area, ref.areas[static_cast<size_t>(c.b)]);
      e12 += d12 * inter;
      e21 += d21 * inter;
      emin += std::min(d12, d21) * inter;
      ea12 += a12 * inter;
      ea21 += a21 * inter;
      eamin += std::min(a12, a21) * inter;
    }
    s.gce_faces = std::min(e12, e21) / nf;
    s.lce_faces = emin / nf;
    s.gce = std::min(ea12, ea21) / nf;
    s.lce = eamin / nf;
  }

  // Hamming distance (Huang and Dom 1995): best-overlapping segment by area, each way.
  {
    std::vector<double> best_for_seg(static_cast<size_t>(n1), -10000.0);
    std::vector<double> best_for_ref(static_cast<size_t>(n2), -10000.0);
    for (const Cell& c : cells) {
      double& bs = best_for_seg[static_cast<size_t>(c.a)];
      double& br = best_for_ref[static_cast<size_t>(c.b)];
      bs = std::max(bs, c.area);
      br = std::max(br, c.area);
    }
    double dh12 = total_area_;  // ref area missed by its best seg segment
    double dh21 = total_area_;  // seg area outside its best ref segment
    for (double v : best_for_ref) dh12 -= v;
    for (double v : best_for_seg) dh21 -= v;
    if (total_area_ > 0.0) {
      s.hd = (dh12 + dh21) / (2.0 * total_area_);
      s.rm = dh12 / total_area_;
      s.rf = dh21 / total_area_;
    }
  }

  // 1 - Rand index over pairs of faces, normalised as segEval does.
  {
    double ri = 0.0;
    for (int32_t v : seg.sizes) ri += pairs_over(v, nf);
    for (int32_t v : ref.sizes) ri += pairs_over(v, nf);
    for (const Cell& c : cells) ri -= pairs_over(c.count, nf) * 2.0;
    const int32_t half = (num_faces_ - 1) / 2;
    s.ri = half > 0 ? ri / half : (num_faces_ > 1 ? ri / ((nf - 1.0) / 2.0) : 0.0);
  }

  // Cut discrepancy: every vertex at distance 0 from one side's cut contributes its
  // distance to the other side's cut.
  {
    double sum = 0.0, min_dist = kUnreached;
    int64_t count = 0;
    for (int pass = 0; pass < 2; ++pass) {
      const std::vector<double>& here = pass == 0 ? ref.cut_distance : seg.cut_distance;
      const std::vector<double>& there = pass == 0 ? seg.cut_distance : ref.cut_distance;
      for (size_t v = 0; v < here.size(); ++v) {
        if (here[v] != 0.0) continue;
        min_dist = std::min(min_dist, there[v]);
        sum += there[v];
        ++count;
      }
    }
    if (count > 0 && min_dist < kUnreached && average_radius_ > 0.0) {
      s.cd = sum / static_cast<double>(count) / average_radius_;
    }
  }
  return s;
}

SegmentationScores SegmentationEvaluator::compare(const std::vector<int32_t>& seg,
                                                  const std::vector<int32_t>& ref) const {
  return compare(prepare(seg), prepare(ref));
}

SegmentationScores evaluate_segmentation(const TriMesh& mesh, const std::vector<int32_t>& seg,
                                         const std::vector<int32_t>& ref) {
  return SegmentationEvaluator(mesh).compare(seg, ref);
}

}  // namespace cefm

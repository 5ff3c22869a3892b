// The Princeton Segmentation Benchmark's four error measures between two face labellings,
// computed as its released evaluator (segEval, MeshsegBenchmark-1.0; Chen, Golovinskiy,
// Funkhouser, "A Benchmark for 3D Mesh Segmentation", SIGGRAPH 2009) computes them: cut
// discrepancy, Hamming distance (with missing and false-alarm rates), 1 - Rand index, and
// global / local consistency error by face count and by area. Input: a mesh and two label
// arrays of one int32 per face (any values; equal values form one segment). Output: plain
// numbers; the cut discrepancy is empty when either labelling has no cut (segEval's "NA").
#pragma once

#include <cefm/evaluate.h>

#include "core/tri_mesh.h"

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

namespace cefm {

// The scores of one comparison (include/cefm/evaluate.h): `seg` is the labelling being
// judged, `ref` the reference (a human segmentation).
using SegmentationScores = Scores;

// Per-mesh data computed once (face areas, the edge graph, the average radius), so many
// labellings of one mesh can be compared cheaply. `compare` is const and thread-safe.
//
// Where segEval's own code has no defined value, cefm chooses: a zero-area segment gives
// an area difference of 0; meshes of fewer than 3 faces normalise the Rand index by the
// exact (nFaces - 1) / 2 instead of segEval's integer division (which would divide by 0);
// a zero-area mesh gives Hamming terms of 0. A cut vertex that cannot reach the other
// side's cut (another mesh component) counts at distance FLT_MAX, as in segEval.
class SegmentationEvaluator {
 public:
  // A labelling with everything that does not depend on the other side: dense segment
  // ids, segment sizes and areas, and the distance of every vertex to its cut.
  struct Prepared {
    std::vector<int32_t> dense;         // per face: segment index 0..num_segments-1
    std::vector<int32_t> sizes;         // faces per segment
    std::vector<double> areas;          // area per segment
    std::vector<double> cut_distance;   // per vertex: Dijkstra distance to a cut vertex
    bool has_cut = false;               // some manifold edge separates two segments
    int32_t num_segments() const { return static_cast<int32_t>(sizes.size()); }
  };

  explicit SegmentationEvaluator(const TriMesh& mesh);

  // Throws std::invalid_argument unless labels.size() == num_faces().
  Prepared prepare(const std::vector<int32_t>& labels) const;
  SegmentationScores compare(const Prepared& seg, const Prepared& ref) const;
  SegmentationScores compare(const std::vector<int32_t>& seg,
                             const std::vector<int32_t>& ref) const;

  int32_t num_faces() const { return num_faces_; }
  int32_t num_vertices() const { return num_vertices_; }
  double total_area() const { return total_area_; }
  // Area-weighted mean distance of face centroids to the area-weighted centroid.
  double average_radius() const { return average_radius_; }

 private:
  int32_t num_faces_ = 0;
  int32_t num_vertices_ = 0;
  std::vector<double> face_areas_;
  double total_area_ = 0.0;
  double average_radius_ = 0.0;
  // Vertex graph over unique mesh edges, CSR: neighbours of v are
  // adj_vertex_[adj_offsets_[v] .. adj_offsets_[v+1]), at distance adj_length_[...].
  std::vector<int32_t> adj_offsets_;
  std::vector<int32_t> adj_vertex_;
  std::vector<double> adj_length_;
  // Edges used by exactly two faces: {face0, face1, vertex0, vertex1}.
  std::vector<std::array<int32_t, 4>> manifold_edges_;
};

// One-off comparison (builds the evaluator each call).
SegmentationScores evaluate_segmentation(const TriMesh& mesh, const std::vector<int32_t>& seg,
                                         const std::vector<int32_t>& ref);

}  // namespace cefm

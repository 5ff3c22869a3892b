// The triangle mesh every cefm kernel works on, and the checks and repairs that make one.
//
// A `TriMesh` holds vertex positions (#V x 3, double) and triangles (#F x 3, int32 indices
// into the positions). Its constructor validates: non-finite coordinates or out-of-range
// indices throw `MeshError` (no kernel could use such a mesh); everything else a segmenter
// cares about (degenerate and duplicate faces, non-manifold edges and vertices, boundary
// edges, components, Euler characteristic, genus) is counted in `TriMesh::check()`.
// Repairs are separate functions that return a new mesh plus, for each of its faces, the
// index of the face it came from, so labels can always be carried back to the input.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace cefm {

using Vec3 = Eigen::Vector3d;
using Tri = std::array<int32_t, 3>;

// A face counts as zero-area when twice its area is at most this times the squared bounding
// box diagonal (relative, so the test is the same at any scale).
inline constexpr double kDegenerateAreaTolerance = 1e-14;

// Thrown when positions or triangles cannot form a mesh at all.
class MeshError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct BoundingBox {
  Vec3 min = Vec3::Zero();
  Vec3 max = Vec3::Zero();
  double diagonal() const { return (max - min).norm(); }
};

// What the validating constructor found. Counts refer to the mesh as given.
struct MeshCheck {
  int64_t vertices = 0;
  int64_t faces = 0;
  int64_t unreferenced_vertices = 0;
  int64_t degenerate_faces = 0;     // repeated index or zero area
  int64_t repeated_index_faces = 0; // subset of degenerate_faces
  int64_t duplicate_faces = 0;      // same vertex set as an earlier face
  int64_t edges = 0;                // unique undirected edges
  int64_t boundary_edges = 0;       // used by one face
  int64_t non_manifold_edges = 0;   // used by more than two faces
  int64_t non_manifold_vertices = 0;// faces around the vertex form more than one fan
  int64_t components = 0;           // connected over shared edges
  int64_t euler_characteristic = 0; // V - E + F over referenced vertices
  // Genus from the Euler characteristic of each closed orientable component; -1 when the
  // mesh is open or non-manifold (genus is then not defined by this formula).
  int64_t genus = -1;
  bool closed = false;    // no boundary edge
  bool manifold = false;  // no non-manifold edge or vertex
  BoundingBox bbox;
  double surface_area = 0.0;
};

class TriMesh {
 public:
  TriMesh() = default;
  // Validates; throws MeshError on non-finite coordinates or out-of-range indices.
  TriMesh(std::vector<Vec3> positions, std::vector<Tri> triangles);

  const std::vector<Vec3>& positions() const { return positions_; }
  const std::vector<Tri>& triangles() const { return triangles_; }
  const Vec3& position(int32_t v) const { return positions_[static_cast<size_t>(v)]; }
  const Tri& triangle(int32_t f) const { return triangles_[static_cast<size_t>(f)]; }
  int32_t num_vertices() const { return static_cast<int32_t>(positions_.size()); }
  int32_t num_faces() const { return static_cast<int32_t>(triangles_.size()); }
  const MeshCheck& check() const { return check_; }

 private:
  std::vector<Vec3> positions_;
  std::vector<Tri> triangles_;
  MeshCheck check_;
};

// The result of a repair: the new mesh and, for each of its faces, the input face it came from.
struct Repaired {
  TriMesh mesh;
  std::vector<int32_t> face_origin;
  int64_t changed = 0;  // vertices merged / faces dropped / vertices split, per repair
};

// Merges vertices at bit-identical positions (or within `tolerance`, absolute, when > 0).
Repaired weld_vertices(const TriMesh& mesh, double tolerance = 0.0);
// Drops faces with a repeated index or zero area (kDegenerateAreaTolerance).
Repaired drop_degenerate_faces(const TriMesh& mesh);
// Drops faces whose vertex set repeats an earlier face's.
Repaired drop_duplicate_faces(const TriMesh& mesh);
// Gives each fan of faces around a non-manifold vertex its own copy of the vertex.
Repaired split_non_manifold_vertices(const TriMesh& mesh);
// Drops vertices no face uses (face order and count unchanged).
Repaired drop_unreferenced_vertices(const TriMesh& mesh);
// Orients faces consistently (face order and count unchanged; `changed` = faces flipped):
// within each component over edges shared by exactly two faces, faces take one orientation,
// the one most of the component's area already has (ties: its first face's). A
// non-orientable component keeps its faces' own orientation where the walk meets a
// contradiction. Which way each component then faces is the method's to decide
// (method/objects.h: outward, by volume and nesting or by visibility).
Repaired orient_faces(const TriMesh& mesh);

// The number of components over edges shared by exactly two faces (Topology::face_component's
// count), without building a topology.
int32_t manifold_component_count(const TriMesh& mesh);

// What `repair_for_segmentation` did, step by step, for warnings.
struct RepairLog {
  int64_t welded_vertices = 0;
  int64_t dropped_degenerate = 0;
  int64_t dropped_duplicate = 0;
  int64_t split_vertices = 0;
  int64_t dropped_unreferenced = 0;
  int64_t flipped_faces = 0;
  std::vector<std::string> messages() const;
};

// Applies, in order, the repairs segmentation needs (weld, drop degenerate and duplicate
// faces, split non-manifold vertices, drop unreferenced vertices, orient faces) and composes
// their face maps.
Repaired repair_for_segmentation(const TriMesh& mesh, RepairLog* log = nullptr);

// Carries per-face labels of a repaired mesh back to every input face. An input face that
// was dropped takes the label of a nearest labelled input face, by
// breadth-first fill over shared vertices; a face that touches none gets label 0.
std::vector<int32_t> labels_to_input(const TriMesh& input, const std::vector<int32_t>& face_origin,
                                     const std::vector<int32_t>& labels);

}  // namespace cefm

#include "geometry/simplify.h"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Bounded_normal_change_placement.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_cost.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Edge_length_stop_predicate.h>
#include <CGAL/Surface_mesh_simplification/Policies/Edge_collapse/Midpoint_placement.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <array>
#include <exception>
#include <functional>
#include <limits>
#include <numeric>

namespace cefm {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Mesh = CGAL::Surface_mesh<Kernel::Point_3>;
using VertexIndex = Mesh::Vertex_index;
namespace sms = CGAL::Surface_mesh_simplification;

// Records, per input vertex, the vertex it was collapsed into (itself while it lives).
struct CollapseLog : sms::Edge_collapse_visitor_base<Mesh> {
  std::vector<uint32_t>* into = nullptr;
  void OnCollapsed(const sms::Edge_profile<Mesh>& profile, const VertexIndex& kept) {
    for (VertexIndex v : {profile.v0(), profile.v1()}) {
      if (v != kept) (*into)[static_cast<uint32_t>(v)] = static_cast<uint32_t>(kept);
    }
  }
};

// Edge_length_stop_predicate that also stops, keeping what `interrupt` threw, when it throws
// (asked every 4096 collapses).
class StopOrInterrupt {
 public:
  StopOrInterrupt(double edge_length, const std::function<void()>& interrupt,
                  std::exception_ptr& thrown)
      : inner_(edge_length), interrupt_(&interrupt), thrown_(&thrown) {}
  template <typename Profile>
  bool operator()(const double& cost, const Profile& profile, std::size_t initial,
                  std::size_t current) const {
    if (*interrupt_ && ++calls_ % 4096 == 0) {
      try {
        (*interrupt_)();
      } catch (...) {
        *thrown_ = std::current_exception();
        return true;
      }
    }
    return inner_(cost, profile, initial, current);
  }

 private:
  sms::Edge_length_stop_predicate<double> inner_;
  const std::function<void()>* interrupt_;
  std::exception_ptr* thrown_;
  mutable std::size_t calls_ = 0;
};

// The vertex v finally collapsed into (path halving).
uint32_t survivor(std::vector<uint32_t>& into, uint32_t v) {
  while (into[v] != v) {
    into[v] = into[into[v]];
    v = into[v];
  }
  return v;
}

}  // namespace

std::optional<Simplified> simplify_to_edge_length(const TriMesh& mesh, double edge_length,
                                                  const std::function<void()>& interrupt) {
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  Mesh sm;
  sm.reserve(nv, 3 * nf / 2, nf);
  for (const Vec3& p : mesh.positions()) sm.add_vertex(Kernel::Point_3(p.x(), p.y(), p.z()));
  for (const Tri& t : mesh.triangles()) {
    const Mesh::Face_index f =
        sm.add_face(VertexIndex(static_cast<uint32_t>(t[0])), VertexIndex(static_cast<uint32_t>(t[1])),
                    VertexIndex(static_cast<uint32_t>(t[2])));
    if (f == Mesh::null_face()) return std::nullopt;
  }
  std::vector<uint32_t> into(nv);
  std::iota(into.begin(), into.end(), 0u);
  CollapseLog log;
  log.into = &into;
  std::exception_ptr thrown;
  const StopOrInterrupt stop(edge_length, interrupt, thrown);
  const sms::Bounded_normal_change_placement<sms::Midpoint_placement<Mesh>> placement;
  sms::edge_collapse(sm, stop,
                     CGAL::parameters::get_cost(sms::Edge_length_cost<Mesh>())
                         .get_placement(placement)
                         .visitor(log));
  if (thrown) std::rethrow_exception(thrown);

  // The coarse mesh: the surviving faces in input order, their vertices renumbered.
  std::vector<int32_t> vertex_id(nv, -1);
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  std::vector<int32_t> coarse_of(nf, -1);  // per input face that survived, its coarse index
  for (size_t f = 0; f < nf; ++f) {
    const Mesh::Face_index fi(static_cast<uint32_t>(f));
    if (sm.is_removed(fi)) continue;
    Tri tri{};
    int k = 0;
    for (VertexIndex v : sm.vertices_around_face(sm.halfedge(fi))) {
      int32_t& id = vertex_id[static_cast<uint32_t>(v)];
      if (id < 0) {
        id = static_cast<int32_t>(positions.size());
        const Kernel::Point_3& p = sm.point(v);
        positions.emplace_back(p.x(), p.y(), p.z());
      }
      tri[static_cast<size_t>(k++)] = id;
    }
    coarse_of[f] = static_cast<int32_t>(triangles.size());
    triangles.push_back(tri);
  }
  Simplified out{TriMesh(std::move(positions), std::move(triangles)), {}};
  const TriMesh& coarse = out.mesh;

  // Per coarse vertex its faces, to find a collapsed face's stand-in among them.
  std::vector<int32_t> start(static_cast<size_t>(coarse.num_vertices()) + 1, 0);
  for (const Tri& t : coarse.triangles()) {
    for (int32_t v : t) ++start[static_cast<size_t>(v) + 1];
  }
  for (size_t v = 0; v + 1 < start.size(); ++v) start[v + 1] += start[v];
  std::vector<int32_t> around(static_cast<size_t>(start.back()));
  std::vector<int32_t> fill(start.begin(), start.end() - 1);
  for (int32_t f = 0; f < coarse.num_faces(); ++f) {
    for (int32_t v : coarse.triangle(f)) around[static_cast<size_t>(fill[static_cast<size_t>(v)]++)] = f;
  }
  auto centroid = [](const TriMesh& m, int32_t f) {
    const Tri& t = m.triangle(f);
    return Vec3((m.position(t[0]) + m.position(t[1]) + m.position(t[2])) / 3.0);
  };
  out.face_of.assign(nf, -1);
  for (size_t f = 0; f < nf; ++f) {
    if (coarse_of[f] >= 0) {
      out.face_of[f] = coarse_of[f];
      continue;
    }
    const Vec3 c = centroid(mesh, static_cast<int32_t>(f));
    double best = std::numeric_limits<double>::infinity();
    for (int32_t corner : mesh.triangle(static_cast<int32_t>(f))) {
      const int32_t v = vertex_id[survivor(into, static_cast<uint32_t>(corner))];
      if (v < 0) continue;
      for (int32_t k = start[static_cast<size_t>(v)]; k < start[static_cast<size_t>(v) + 1]; ++k) {
        const int32_t g = around[static_cast<size_t>(k)];
        const double d = (centroid(coarse, g) - c).squaredNorm();
        if (d < best || (d == best && g < out.face_of[f])) {
          best = d;
          out.face_of[f] = g;
        }
      }
    }
    if (out.face_of[f] < 0) return std::nullopt;
  }
  return out;
}

}  // namespace cefm

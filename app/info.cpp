// `cefm info MESH [--json]`: counts, topology and defects of a mesh as read.
#include <cefm/mesh.h>
#include <fmt/core.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/command.h"

namespace cefm {
namespace {

using nlohmann::json;

json info_json(const std::string& path, const MeshInfo& c) {
  json j;
  j["file"] = path;
  j["vertices"] = c.vertices;
  j["faces"] = c.triangles;
  j["input_faces"] = c.faces;
  j["edges"] = c.edges;
  j["components"] = c.components;
  j["boundary_edges"] = c.boundary_edges;
  j["non_manifold_edges"] = c.non_manifold_edges;
  j["non_manifold_vertices"] = c.non_manifold_vertices;
  j["degenerate_faces"] = c.degenerate_faces;
  j["duplicate_faces"] = c.duplicate_faces;
  j["unreferenced_vertices"] = c.unreferenced_vertices;
  j["euler_characteristic"] = c.euler_characteristic;
  j["genus"] = c.genus >= 0 ? json(c.genus) : json(nullptr);
  j["closed"] = c.closed;
  j["manifold"] = c.manifold;
  j["surface_area"] = c.surface_area;
  j["bbox"] = {{"min", c.bbox_min}, {"max", c.bbox_max}, {"diagonal", c.bbox_diagonal}};
  return j;
}

void print_info(const std::string& path, const MeshInfo& c) {
  fmt::print("{}\n", path);
  fmt::print("  vertices            {}\n", c.vertices);
  fmt::print("  faces               {} (input faces {})\n", c.triangles, c.faces);
  fmt::print("  edges               {}\n", c.edges);
  fmt::print("  components          {}\n", c.components);
  fmt::print("  closed              {}\n", c.closed ? "yes" : "no");
  fmt::print("  manifold            {}\n", c.manifold ? "yes" : "no");
  fmt::print("  genus               {}\n", c.genus >= 0 ? std::to_string(c.genus) : "n/a");
  fmt::print("  euler               {}\n", c.euler_characteristic);
  fmt::print("  boundary edges      {}\n", c.boundary_edges);
  fmt::print("  non-manifold edges  {}\n", c.non_manifold_edges);
  fmt::print("  non-manifold verts  {}\n", c.non_manifold_vertices);
  fmt::print("  degenerate faces    {}\n", c.degenerate_faces);
  fmt::print("  duplicate faces     {}\n", c.duplicate_faces);
  fmt::print("  bbox                [{:.6g} {:.6g} {:.6g}] - [{:.6g} {:.6g} {:.6g}]\n",
             c.bbox_min[0], c.bbox_min[1], c.bbox_min[2], c.bbox_max[0], c.bbox_max[1],
             c.bbox_max[2]);
  fmt::print("  surface area        {:.6g}\n", c.surface_area);
}

struct InfoArgs {
  std::string path;
  bool json = false;
  ReadOptions read;
};

int run_info(const InfoArgs& a) {
  const Mesh mesh = read_mesh(a.path, a.read);
  const MeshInfo info = inspect(mesh);
  if (a.json) {
    json j = info_json(a.path, info);
    j["warnings"] = mesh.warnings();
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  for (const std::string& w : mesh.warnings()) {
    std::cerr << "warning: " << a.path << ": " << w << "\n";
  }
  print_info(a.path, info);
  return kExitOk;
}

}  // namespace

Command info_command(CLI::App& parent) {
  auto a = std::make_shared<InfoArgs>();
  CLI::App* info = parent.add_subcommand("info", "Describe a mesh: counts, topology, defects");
  info->add_option("MESH", a->path, "Mesh file (.off .obj .ply .stl .gltf .glb)")->required();
  info->add_flag("--json", a->json, "Print one JSON object");
  add_read_options(info, a->read);
  return {info, [a] { return run_info(*a); }};
}

}  // namespace cefm

#include "pipeline/cli.h"

#include "io/mesh_io.h"
#include "kernels/mesh.h"

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>

#include <exception>
#include <iostream>
#include <string>

#ifndef CEFM_VERSION
#define CEFM_VERSION "unknown"
#endif

namespace cefm {
namespace {

// An error that carries the exit code the CLI reports it with.
struct CliError {
  int code;
  std::string message;
};

int exit_code_for(const io::IoError& e) {
  return e.kind == io::IoError::Kind::kIo ? kExitIo : kExitInvalidInput;
}

io::LoadedMesh load_or_throw(const std::string& path) {
  auto r = io::read_mesh(path);
  if (!r) throw CliError{exit_code_for(r.error()), r.error().message()};
  return std::move(r).value();
}

Mesh make_mesh_or_throw(const std::string& path, io::LoadedMesh& loaded) {
  try {
    return Mesh(std::move(loaded.positions), std::move(loaded.triangles));
  } catch (const MeshError& e) {
    throw CliError{kExitInvalidInput, path + ": " + e.what()};
  }
}

nlohmann::json check_json(const std::string& path, const MeshCheck& c, int64_t input_faces) {
  nlohmann::json j;
  j["file"] = path;
  j["vertices"] = c.vertices;
  j["faces"] = c.faces;
  j["input_faces"] = input_faces;
  j["edges"] = c.edges;
  j["components"] = c.components;
  j["boundary_edges"] = c.boundary_edges;
  j["non_manifold_edges"] = c.non_manifold_edges;
  j["non_manifold_vertices"] = c.non_manifold_vertices;
  j["degenerate_faces"] = c.degenerate_faces;
  j["duplicate_faces"] = c.duplicate_faces;
  j["unreferenced_vertices"] = c.unreferenced_vertices;
  j["euler_characteristic"] = c.euler_characteristic;
  j["genus"] = c.genus >= 0 ? nlohmann::json(c.genus) : nlohmann::json(nullptr);
  j["closed"] = c.closed;
  j["manifold"] = c.manifold;
  j["surface_area"] = c.surface_area;
  j["bbox"] = {{"min", {c.bbox.min.x(), c.bbox.min.y(), c.bbox.min.z()}},
               {"max", {c.bbox.max.x(), c.bbox.max.y(), c.bbox.max.z()}},
               {"diagonal", c.bbox.diagonal()}};
  return j;
}

int cmd_info(const std::string& path, bool json) {
  io::LoadedMesh loaded = load_or_throw(path);
  const int64_t input_faces = loaded.input_faces;
  const std::vector<std::string> warnings = loaded.warnings;
  const Mesh mesh = make_mesh_or_throw(path, loaded);
  const MeshCheck& c = mesh.check();
  if (json) {
    nlohmann::json j = check_json(path, c, input_faces);
    j["warnings"] = warnings;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  for (const std::string& w : warnings) std::cerr << "warning: " << path << ": " << w << "\n";
  fmt::print("{}\n", path);
  fmt::print("  vertices            {}\n", c.vertices);
  fmt::print("  faces               {} (input faces {})\n", c.faces, input_faces);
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
             c.bbox.min.x(), c.bbox.min.y(), c.bbox.min.z(), c.bbox.max.x(), c.bbox.max.y(),
             c.bbox.max.z());
  fmt::print("  surface area        {:.6g}\n", c.surface_area);
  return kExitOk;
}

}  // namespace

int run_cli(int argc, char** argv) {
  CLI::App app{"cefm: segment triangle meshes into meaningful parts (CEFM, GRAPP 2015)"};
  app.set_version_flag("--version", std::string("cefm ") + CEFM_VERSION);
  app.require_subcommand(1);

  std::string info_path;
  bool info_json = false;
  CLI::App* info = app.add_subcommand("info", "Describe a mesh: counts, topology, defects");
  info->add_option("MESH", info_path, "Mesh file (.off .obj .ply)")->required();
  info->add_flag("--json", info_json, "Print one JSON object");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  try {
    if (info->parsed()) return cmd_info(info_path, info_json);
  } catch (const CliError& e) {
    std::cerr << "cefm: error: " << e.message << "\n";
    return e.code;
  } catch (const std::exception& e) {
    std::cerr << "cefm: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return kExitUsage;
}

}  // namespace cefm

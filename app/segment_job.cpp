#include "app/segment_job.h"

#include "io/writers.h"
#include "app/cli.h"
#include "app/params_json.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>

namespace cefm {
namespace {

int exit_code_for(const io::IoError& e) {
  return e.kind == io::IoError::Kind::kIo ? kExitIo : kExitInvalidInput;
}

std::string lower_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// Each input face (polygon) takes the label most of its triangles carry (ties: lowest).
std::vector<int32_t> polygon_labels(const io::LoadedMesh& m, const std::vector<int32_t>& tri) {
  std::vector<int32_t> out(static_cast<size_t>(m.input_faces), 0);
  bool all_single = static_cast<int64_t>(tri.size()) == m.input_faces;
  if (all_single) {
    for (size_t t = 0; t < tri.size(); ++t) out[m.face_origin[t]] = tri[t];
    return out;
  }
  std::vector<std::pair<int32_t, int32_t>> by_face(tri.size());
  for (size_t t = 0; t < tri.size(); ++t) by_face[t] = {m.face_origin[t], tri[t]};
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
    out[by_face[i].first] = best;
    i = j;
  }
  return out;
}

void check_status(const io::Status& s) {
  if (!s) throw JobError(exit_code_for(s.error()), s.error().message());
}

bool is_gltf_extension(const std::string& ext) { return ext == ".gltf" || ext == ".glb"; }

std::shared_ptr<io::GltfScene> load_gltf_file(const std::string& path) {
  auto r = io::read_gltf(path);
  if (!r) throw JobError(exit_code_for(r.error()), r.error().message());
  return std::make_shared<io::GltfScene>(std::move(r).value());
}

}  // namespace

io::LoadedMesh load_mesh_file(const std::string& path) {
  if (is_gltf_extension(lower_extension(path))) return load_gltf_file(path)->mesh;
  auto r = io::read_mesh(path);
  if (!r) throw JobError(exit_code_for(r.error()), r.error().message());
  return std::move(r).value();
}

PreparedInput prepare_input(const std::string& path, const Params& params, Stage stage) {
  PreparedInput prepared;
  prepared.start = std::chrono::steady_clock::now();
  JobResult& job = prepared.job;
  TriMesh& input = prepared.input;
  Repaired& repaired = prepared.repaired;
  job.input = path;
  job.stage = stage;
  if (is_gltf_extension(lower_extension(path))) {
    job.gltf = load_gltf_file(path);
    job.loaded = job.gltf->mesh;
  } else {
    job.loaded = load_mesh_file(path);
  }
  job.warnings = job.loaded.warnings;
  if (job.loaded.triangles.empty()) throw JobError(kExitInvalidInput, path + ": the mesh has no faces");

  try {
    input = TriMesh(job.loaded.positions, job.loaded.triangles);
  } catch (const MeshError& e) {
    throw JobError(kExitInvalidInput, path + ": " + e.what());
  }
  RepairLog log;
  if (params.repair.weld_tolerance > 0) {
    // Tolerance weld first (faces stay 1:1), then the usual repairs; face maps composed.
    Repaired welded =
        weld_vertices(input, params.repair.weld_tolerance * input.check().bbox.diagonal());
    repaired = repair_for_segmentation(welded.mesh, &log);
    for (int32_t& f : repaired.face_origin) f = welded.face_origin[static_cast<size_t>(f)];
    log.welded_vertices += welded.changed;
  } else {
    repaired = repair_for_segmentation(input, &log);
  }
  for (const std::string& m : log.messages()) job.warnings.push_back(m);
  if (repaired.mesh.num_faces() == 0) {
    throw JobError(kExitInvalidInput, path + ": every face is degenerate; nothing to segment");
  }
  const MeshCheck& c = repaired.mesh.check();
  if (!c.closed) {
    job.warnings.push_back("the surface is open (" + std::to_string(c.boundary_edges) +
                           " boundary edges): volumes are taken with holes closed");
  }
  if (c.non_manifold_edges > 0) {
    job.warnings.push_back(std::to_string(c.non_manifold_edges) +
                           " non-manifold edges: faces across them are not neighbours");
  }
  return prepared;
}

void complete_job(PreparedInput& prepared, Segmentation segmentation) {
  JobResult& job = prepared.job;
  job.segmentation = std::move(segmentation);
  job.sdf_origin = prepared.repaired.face_origin;
  for (const std::string& w : job.segmentation.warnings) job.warnings.push_back(w);
  job.triangle_labels =
      labels_to_input(prepared.input, prepared.repaired.face_origin, job.segmentation.labels);
  job.face_labels = polygon_labels(job.loaded, job.triangle_labels);
  job.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - prepared.start).count();
}

JobResult segment_file(const std::string& path, const Params& params, Stage stage) {
  PreparedInput prepared = prepare_input(path, params, stage);
  complete_job(prepared, segment_mesh(prepared.repaired.mesh, params, stage));
  return std::move(prepared.job);
}

std::string job_json(const JobResult& job, const Params& params, int indent) {
  using nlohmann::json;
  const Segmentation& s = job.segmentation;
  json j;
  j["input"] = job.input;
  j["faces"] = job.loaded.input_faces;
  j["triangles"] = job.loaded.triangles.size();
  j["stage"] = job.stage == Stage::kFull ? "full" : "initial";
  j["clusters"] = s.clusters;
  j["initial_parts"] = s.initial_parts;
  j["parts"] = s.num_parts;
  j["seconds"] = {{"total", job.seconds},          {"topology", s.seconds.topology},
                  {"sdf", s.seconds.sdf},          {"gmm", s.seconds.gmm},
                  {"graph_cut", s.seconds.graph_cut}, {"parts", s.seconds.parts},
                  {"heuristic", s.seconds.heuristic}};
  json parts = json::array();
  for (size_t i = 0; i < s.parts.size(); ++i) {
    const PartSummary& p = s.parts[i];
    parts.push_back({{"label", i}, {"faces", p.faces}, {"area", p.area},
                     {"convexity", p.convexity}, {"depth", p.depth}});
  }
  j["part_list"] = parts;
  j["warnings"] = job.warnings;
  j["parameters"] = json::parse(params_to_json(params));
  return j.dump(indent);
}

void write_output(const JobResult& job, const Params& params, const std::string& path,
                  const io::GltfWriteOptions& gltf_options) {
  const std::string ext = lower_extension(path);
  const auto& m = job.loaded;
  if (ext == ".seg") {
    check_status(io::write_seg(path, job.face_labels));
  } else if (ext == ".ply") {
    check_status(io::write_ply_segmented(path, m.positions, m.triangles, job.triangle_labels));
  } else if (ext == ".obj") {
    check_status(io::write_obj_segmented(path, m.positions, m.triangles, job.triangle_labels));
  } else if (ext == ".json") {
    check_status(io::write_file_atomic(path, job_json(job, params) + "\n"));
  } else if (is_gltf_extension(ext)) {
    if (job.gltf) {
      check_status(io::write_gltf_labelled(path, *job.gltf, job.triangle_labels, gltf_options));
    } else {
      check_status(
          io::write_glb_mesh(path, m.positions, m.triangles, job.triangle_labels, gltf_options));
    }
  } else {
    throw JobError(kExitUsage, path + ": unknown output format '" + ext +
                                   "' (use .seg, .ply, .obj, .json, .glb or .gltf)");
  }
}

}  // namespace cefm

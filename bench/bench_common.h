// Inputs shared by cefm's end-to-end benchmarks: PSB meshes by id or by face count (read with
// io::read_mesh, repaired as `cefm segment` repairs them), a generated shape with parts at any
// size (a closed surface of revolution with two bulges and a neck), and midpoint 1-to-4
// subdivision. Every input is built once, outside any timed loop, and cached for the process.
// When the PSB folder is absent, `BenchMesh::error` says so and benchmarks SkipWithError.
// The folder is CEFM_DATA_DIR's psb/off unless the environment sets CEFM_BENCH_PSB_DIR.
#pragma once

#include "io/mesh_io.h"
#include "core/tri_mesh.h"
#include <cefm/params.h>
#include "api/mesh_data.h"
#include "testing/variants.h"
#include <cefm/segment.h>

#include <benchmark/benchmark.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <unordered_map>
#include <utility>
#include <vector>

namespace cefm::bench {

struct BenchMesh {
  TriMesh mesh;       // repaired
  Mesh input;         // the same triangles, for cefm::segment
  std::string name;   // e.g. "psb 61" or "revolution"
  std::string error;  // non-empty: the mesh could not be prepared (benchmarks skip)
};

inline std::string psb_off_dir() {
  const char* dir = std::getenv("CEFM_BENCH_PSB_DIR");
  return dir != nullptr && *dir != '\0' ? std::string(dir)
                                        : std::string(CEFM_DATA_DIR) + "/psb/off";
}

// Face count from an OFF header without reading the body; -1 when the header is unreadable.
inline int64_t off_header_faces(const std::string& path) {
  std::ifstream in(path);
  std::string token;
  std::vector<int64_t> counts;
  bool seen_magic = false;
  while (counts.size() < 2 && in >> token) {
    if (token[0] == '#') {
      std::getline(in, token);
      continue;
    }
    if (!seen_magic && token.size() >= 3 && token.compare(token.size() - 3, 3, "OFF") == 0) {
      seen_magic = true;
      continue;
    }
    try {
      counts.push_back(std::stoll(token));
    } catch (const std::exception&) {
      return -1;
    }
  }
  return counts.size() == 2 ? counts[1] : -1;
}

// The PSB id whose face count is nearest `faces` (ties: smaller id); -1 when no mesh is there.
inline int nearest_psb_id(int64_t faces) {
  namespace fs = std::filesystem;
  std::error_code ec;
  int best = -1;
  int64_t best_gap = 0;
  if (!fs::is_directory(psb_off_dir(), ec)) return -1;
  for (const auto& entry : fs::directory_iterator(psb_off_dir(), ec)) {
    if (entry.path().extension() != ".off") continue;
    int id = 0;
    try {
      id = std::stoi(entry.path().stem().string());
    } catch (const std::exception&) {
      continue;
    }
    const int64_t n = off_header_faces(entry.path().string());
    if (n < 0) continue;
    const int64_t gap = std::llabs(n - faces);
    if (best < 0 || gap < best_gap || (gap == best_gap && id < best)) {
      best = id;
      best_gap = gap;
    }
  }
  return best;
}

// PSB mesh `id`, read and repaired once (cached).
inline const BenchMesh& psb_mesh(int id) {
  static std::map<int, std::unique_ptr<BenchMesh>> cache;
  auto& slot = cache[id];
  if (slot) return *slot;
  slot = std::make_unique<BenchMesh>();
  slot->name = "psb " + std::to_string(id);
  const std::string path = psb_off_dir() + "/" + std::to_string(id) + ".off";
  if (!std::filesystem::exists(path)) {
    slot->error = "PSB data absent: " + path;
    return *slot;
  }
  auto loaded = io::read_mesh(path);
  if (!loaded.ok()) {
    slot->error = loaded.error().message();
    return *slot;
  }
  try {
    const TriMesh raw(std::move(loaded.value().positions), std::move(loaded.value().triangles));
    slot->mesh = repair_for_segmentation(raw).mesh;
    slot->input = detail::to_mesh(slot->mesh, path);
  } catch (const std::exception& e) {
    slot->error = path + ": " + e.what();
  }
  return *slot;
}

// The PSB mesh nearest `faces` faces (cached).
inline const BenchMesh& psb_mesh_near(int64_t faces) {
  static std::map<int64_t, const BenchMesh*> cache;
  auto& slot = cache[faces];
  if (slot) return *slot;
  const int id = nearest_psb_id(faces);
  if (id < 0) {
    static BenchMesh absent;
    absent.name = "psb";
    absent.error = "PSB data absent: " + psb_off_dir();
    slot = &absent;
  } else {
    slot = &psb_mesh(id);
  }
  return *slot;
}

// Radius of the revolution shape at t in [0, 1] (pole to pole): a body bulge, a thin neck,
// a head bulge, rounded at both poles by sqrt(sin(pi t)).
inline double revolution_radius(double t) {
  const double body = 0.55 * std::exp(-std::pow((t - 0.3) / 0.16, 2));
  const double head = 0.35 * std::exp(-std::pow((t - 0.75) / 0.10, 2));
  return std::sqrt(std::sin(M_PI * t)) * (0.18 + body + head);
}

// Closed, manifold, outward-oriented surface of revolution about z (length 3) with
// 2 * around * (along - 1) faces: `along` steps pole to pole, `around` vertices per ring.
inline TriMesh revolution(int around, int along) {
  const double length = 3.0;
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  positions.reserve(static_cast<size_t>(around) * static_cast<size_t>(along - 1) + 2);
  triangles.reserve(2 * static_cast<size_t>(around) * static_cast<size_t>(along - 1));
  positions.emplace_back(0.0, 0.0, 0.0);  // bottom pole, vertex 0
  for (int j = 1; j < along; ++j) {
    const double t = static_cast<double>(j) / along;
    const double r = revolution_radius(t);
    for (int k = 0; k < around; ++k) {
      const double phi = 2.0 * M_PI * k / around;
      positions.emplace_back(r * std::cos(phi), r * std::sin(phi), t * length);
    }
  }
  positions.emplace_back(0.0, 0.0, length);  // top pole
  const int32_t top = static_cast<int32_t>(positions.size()) - 1;
  auto ring = [around](int j, int k) { return 1 + (j - 1) * around + (k % around); };
  for (int k = 0; k < around; ++k) triangles.push_back({0, ring(1, k + 1), ring(1, k)});
  for (int j = 1; j + 1 < along; ++j) {
    for (int k = 0; k < around; ++k) {
      const int32_t a = ring(j, k), b = ring(j, k + 1), c = ring(j + 1, k + 1), d = ring(j + 1, k);
      triangles.push_back({a, b, c});
      triangles.push_back({a, c, d});
    }
  }
  for (int k = 0; k < around; ++k) {
    triangles.push_back({top, ring(along - 1, k), ring(along - 1, k + 1)});
  }
  return TriMesh(std::move(positions), std::move(triangles));
}

// The revolution shape with about `faces` faces, triangles near-equilateral at the bulges.
inline const BenchMesh& revolution_mesh(int64_t faces) {
  static std::map<int64_t, std::unique_ptr<BenchMesh>> cache;
  auto& slot = cache[faces];
  if (slot) return *slot;
  slot = std::make_unique<BenchMesh>();
  // around ~ 1.6 along keeps edges along and across the bulges of similar length.
  const int along = std::max(4, static_cast<int>(std::lround(std::sqrt(faces / 3.2))));
  const int around = std::max(3, static_cast<int>(std::lround(faces / (2.0 * (along - 1)))));
  slot->mesh = revolution(around, along);
  slot->name = "revolution";
  slot->input = detail::to_mesh(slot->mesh, slot->name);
  return *slot;
}

// The PSB mesh nearest `faces` faces subdivided `levels` times (cached).
inline const BenchMesh& psb_subdivided(int64_t faces, int levels) {
  static std::map<std::pair<int64_t, int>, std::unique_ptr<BenchMesh>> cache;
  auto& slot = cache[{faces, levels}];
  if (slot) return *slot;
  slot = std::make_unique<BenchMesh>();
  const BenchMesh& base = levels == 0 ? psb_mesh_near(faces) : psb_subdivided(faces, levels - 1);
  slot->name = psb_mesh_near(faces).name + " x4^" + std::to_string(levels);
  slot->error = base.error;
  if (slot->error.empty()) {
    slot->mesh = levels == 0 ? base.mesh : subdivided(base.mesh).mesh;
    slot->input = detail::to_mesh(slot->mesh, slot->name);
  }
  return *slot;
}

// Benchmark argument convention for a mesh: > 0 the PSB mesh nearest that many faces,
// < 0 the revolution shape with about -arg faces.
inline const BenchMesh& mesh_for_arg(int64_t arg) {
  return arg > 0 ? psb_mesh_near(arg) : revolution_mesh(-arg);
}

inline std::string mesh_label(const BenchMesh& m) {
  return m.name + ", " + std::to_string(m.mesh.num_faces()) + " faces";
}

// Thread count for one benchmark run, through oneTBB's global_control.
inline tbb::global_control thread_limit(int64_t threads) {
  return tbb::global_control(tbb::global_control::max_allowed_parallelism,
                             static_cast<size_t>(threads < 1 ? 1 : threads));
}

// The check every end-to-end benchmark makes once before timing: labels cover every face,
// lie in 0..num_parts-1, the part count is in [1, kMaxSaneParts], and the labels are identical
// across `runs` repeated runs and across thread counts (the first checked run of a mesh and
// stage is the reference for later ones). Returns an error message, empty when all holds.
inline constexpr int32_t kMaxSaneParts = 100;

inline SegmentOptions stage_options(Stage stage) {
  SegmentOptions o;
  o.stage = stage;
  return o;
}

inline std::string check_labels(const std::vector<int32_t>& labels, int32_t num_parts,
                                int32_t faces) {
  if (static_cast<int64_t>(labels.size()) != faces) return "labels do not cover every face";
  if (num_parts < 1 || num_parts > kMaxSaneParts) {
    return "part count " + std::to_string(num_parts) + " outside [1, " +
           std::to_string(kMaxSaneParts) + "]";
  }
  for (int32_t l : labels) {
    if (l < 0 || l >= num_parts) return "label outside 0..num_parts-1";
  }
  return {};
}

inline std::string check_segmentation_once(const BenchMesh& m, Stage stage, const Params& params,
                                           int runs = 2) {
  // One reference per mesh, stage and parameter set: the other thread count must match it.
  static std::map<std::tuple<const BenchMesh*, Stage, std::string>, std::vector<int32_t>>
      reference;
  std::vector<int32_t> first;
  for (int r = 0; r < runs; ++r) {
    const Segmentation s = segment(m.input, params, stage_options(stage));
    std::string error = check_labels(s.labels, s.num_parts, m.mesh.num_faces());
    if (!error.empty()) return error;
    if (r == 0) {
      first = s.labels;
    } else if (s.labels != first) {
      return "labels differ between two runs";
    }
  }
  auto [it, inserted] = reference.try_emplace({&m, stage, params_to_json(params, -1)}, first);
  if (!inserted && it->second != first) return "labels differ between thread counts";
  return {};
}

}  // namespace cefm::bench

// What the glTF suites share: a builder of small GLB documents with known contents, and the
// Khronos glTF-Validator (scripts/validate-gltf.js, node_modules/gltf-validator) run on files.
#pragma once

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace cefm::gltf_testing {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr int kUByte = 5121, kShort = 5122, kUShort = 5123, kUInt = 5125, kFloat = 5126;

// Builds a small glTF document with one binary buffer, as GLB bytes.
class Builder {
 public:
  Builder() { j_ = {{"asset", {{"version", "2.0"}}}}; }

  int view(const void* data, size_t bytes, int target = 0) {
    while (bin_.size() % 4 != 0) bin_.push_back('\0');
    json v = {{"buffer", 0}, {"byteOffset", bin_.size()}, {"byteLength", bytes}};
    if (target != 0) v["target"] = target;
    bin_.append(static_cast<const char*>(data), bytes);
    j_["bufferViews"].push_back(v);
    return static_cast<int>(j_["bufferViews"].size() - 1);
  }
  int accessor(int view, int component_type, size_t count, const std::string& type,
               bool normalized = false) {
    json a = {{"componentType", component_type}, {"count", count}, {"type", type}};
    if (view >= 0) a["bufferView"] = view;
    if (normalized) a["normalized"] = true;
    j_["accessors"].push_back(a);
    return static_cast<int>(j_["accessors"].size() - 1);
  }
  int positions(const std::vector<float>& xyz) {
    const int a = accessor(view(xyz.data(), xyz.size() * 4, 34962), kFloat, xyz.size() / 3, "VEC3");
    std::vector<float> lo(3, 1e30f), hi(3, -1e30f);
    for (size_t i = 0; i < xyz.size(); ++i) {
      lo[i % 3] = std::min(lo[i % 3], xyz[i]);
      hi[i % 3] = std::max(hi[i % 3], xyz[i]);
    }
    j_["accessors"][static_cast<size_t>(a)]["min"] = lo;
    j_["accessors"][static_cast<size_t>(a)]["max"] = hi;
    return a;
  }
  template <typename T>
  int indices(const std::vector<T>& v, int component_type) {
    return accessor(view(v.data(), v.size() * sizeof(T), 34963), component_type, v.size(),
                    "SCALAR");
  }
  // A mesh of one primitive; returns its index.
  int mesh(int position, int indices = -1, int mode = -1) {
    json p = {{"attributes", {{"POSITION", position}}}};
    if (indices >= 0) p["indices"] = indices;
    if (mode >= 0) p["mode"] = mode;
    j_["meshes"].push_back({{"primitives", json::array({p})}});
    return static_cast<int>(j_["meshes"].size() - 1);
  }
  int node(json n) {
    j_["nodes"].push_back(std::move(n));
    return static_cast<int>(j_["nodes"].size() - 1);
  }
  void scene(const std::vector<int>& roots) {
    j_["scenes"] = json::array({{{"nodes", roots}}});
    j_["scene"] = 0;
  }
  json& doc() { return j_; }

  std::string glb() const {
    json j = j_;
    std::string data = bin_;
    while (data.size() % 4 != 0) data.push_back('\0');
    j["buffers"] = json::array({{{"byteLength", bin_.size()}}});
    std::string text = j.dump();
    while (text.size() % 4 != 0) text.push_back(' ');
    std::string out = "glTF";
    auto put = [&](uint32_t v) { out.append(reinterpret_cast<const char*>(&v), 4); };
    put(2);
    put(static_cast<uint32_t>(12 + 8 + text.size() + 8 + data.size()));
    put(static_cast<uint32_t>(text.size()));
    put(0x4E4F534Au);
    out += text;
    put(static_cast<uint32_t>(data.size()));
    put(0x004E4942u);
    out += data;
    return out;
  }

 private:
  json j_;
  std::string bin_;
};

// Whether node and the validator are there to run.
inline bool have_validator() {
  const fs::path script = fs::path(CEFM_SOURCE_DIR) / "scripts" / "validate-gltf.js";
  const fs::path module = fs::path(CEFM_SOURCE_DIR) / "node_modules" / "gltf-validator";
  return fs::exists(script) && fs::exists(module) &&
         std::system("node --version > /dev/null 2>&1") == 0;
}

// Runs the validator on `files`; returns its exit status and fills `output`. The report goes
// through BUILD/<log>, one file per caller so that suites running at once keep theirs apart.
inline int validate(const std::vector<std::string>& files, std::string* output,
                    const std::string& log_name = "test_gltf_validator.log") {
  const fs::path log = fs::path(CEFM_BINARY_DIR) / log_name;
  const fs::path script = fs::path(CEFM_SOURCE_DIR) / "scripts" / "validate-gltf.js";
  std::string cmd = "node '" + script.string() + "'";
  for (const std::string& f : files) cmd += " '" + f + "'";
  cmd += " > '" + log.string() + "' 2>&1";
  const int status = std::system(cmd.c_str());
  std::ifstream in(log);
  std::stringstream ss;
  ss << in.rdbuf();
  *output = ss.str();
  return status;
}

// The .glb files of CEFM_DATA_DIR/gltf, sorted; none when the folder is missing.
inline std::vector<fs::path> sample_models() {
  std::vector<fs::path> files;
  const fs::path dir = fs::path(CEFM_DATA_DIR) / "gltf";
  if (!fs::is_directory(dir)) return files;
  for (const auto& e : fs::directory_iterator(dir)) {
    if (e.path().extension() == ".glb") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

}  // namespace cefm::gltf_testing

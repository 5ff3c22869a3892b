#include "testing/files.h"

#include "io/base64.h"

#include <unistd.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <utility>

namespace cefm::test_files {

namespace fs = std::filesystem;

fs::path scratch_dir(const std::string& suite, const std::string& name) {
  const fs::path dir = fs::temp_directory_path() /
                       ("cefm_" + suite + "_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void write_off(const fs::path& path, const TriMesh& mesh) {
  std::ofstream out(path);
  out << "OFF\n" << mesh.num_vertices() << " " << mesh.num_faces() << " 0\n";
  out.precision(17);
  for (const Vec3& p : mesh.positions()) out << p.x() << " " << p.y() << " " << p.z() << "\n";
  for (const Tri& t : mesh.triangles()) out << "3 " << t[0] << " " << t[1] << " " << t[2] << "\n";
}

void write_labels(const fs::path& path, const std::vector<int32_t>& labels) {
  std::ofstream out(path);
  for (int32_t l : labels) out << l << "\n";
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

std::string data_uri(const std::string& bytes) {
  return "data:application/octet-stream;base64," + io::to_base64(bytes);
}

std::string triangle_buffer() {
  const float p[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t idx[4] = {0, 1, 2, 0};
  std::string b(44, '\0');
  std::memcpy(b.data(), p, 36);
  std::memcpy(b.data() + 36, idx, 8);
  return b;
}

std::string glb_of_json(const std::string& json_text) {
  std::string text = json_text;
  while (text.size() % 4 != 0) text += ' ';
  std::string out = "glTF";
  auto u32 = [&out](uint32_t v) {
    char b[4];
    std::memcpy(b, &v, 4);
    out.append(b, 4);
  };
  u32(2);
  u32(static_cast<uint32_t>(12 + 8 + text.size()));
  u32(static_cast<uint32_t>(text.size()));
  u32(0x4E4F534Au);  // "JSON"
  return out + text;
}

TriMesh unwelded(const TriMesh& mesh) {
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  for (const Tri& t : mesh.triangles()) {
    const int32_t base = static_cast<int32_t>(positions.size());
    for (int k = 0; k < 3; ++k) positions.push_back(mesh.position(t[k]));
    triangles.push_back({base, base + 1, base + 2});
  }
  return TriMesh(std::move(positions), std::move(triangles));
}

}  // namespace cefm::test_files

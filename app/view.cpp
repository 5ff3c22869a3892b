// `cefm view MESH -o OUT.html` and `cefm view RESULTS_DIR -o INDEX.html`.
#include "app/view.h"

#include <cefm/segment.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <tuple>
#include <unordered_map>
#include <utility>

#include "api/mesh_data.h"
#include "app/cli.h"
#include "app/command.h"
#include "app/render.h"
#include "core/labels.h"
#include "core/topology.h"
#include "core/tri_mesh.h"
#include "io/png.h"
#include "io/writers.h"
#include "method/convexity.h"
#include "render/render.h"

namespace cefm {

namespace embedded {
std::string_view three_js();
std::string_view view_js();
std::string_view view_css();
}  // namespace embedded

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

// Vertices where faces of two parts meet in any labelling: they never move.
std::vector<char> boundary_vertices(const TriMesh& mesh,
                                    const std::vector<std::vector<int32_t>>& labellings) {
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  std::vector<char> fixed(nv, 0);
  for (const std::vector<int32_t>& parts : labellings) {
    std::vector<int32_t> first(nv, std::numeric_limits<int32_t>::min());
    for (size_t f = 0; f < parts.size(); ++f) {
      for (int32_t v : mesh.triangles()[f]) {
        int32_t& seen = first[static_cast<size_t>(v)];
        if (seen == std::numeric_limits<int32_t>::min()) {
          seen = parts[f];
        } else if (seen != parts[f]) {
          fixed[static_cast<size_t>(v)] = 1;
        }
      }
    }
  }
  return fixed;
}

// One clustering pass at `cells` grid cells along the longest side of the box.
DisplayMesh cluster(const TriMesh& mesh, const std::vector<int32_t>& key_part,
                    const std::vector<char>& fixed, int cells) {
  const BoundingBox& box = mesh.check().bbox;
  const Vec3 size = box.max - box.min;
  const double side = std::max({size.x(), size.y(), size.z(), 1e-300});
  const double h = side / cells;
  std::unordered_map<uint64_t, int32_t> cell_of;
  const size_t nv = static_cast<size_t>(mesh.num_vertices());
  std::vector<int32_t> remap(nv, -1);
  DisplayMesh d;
  std::vector<double> count;
  for (size_t v = 0; v < nv; ++v) {
    if (key_part[v] < 0) continue;  // on no face
    const Vec3& p = mesh.positions()[v];
    int32_t id = -1;
    if (fixed[v]) {
      id = static_cast<int32_t>(d.positions.size());
      d.positions.push_back(p);
      count.push_back(-1.0);  // kept as it is
    } else {
      auto axis = [&](double x, double lo) {
        return static_cast<uint64_t>(std::min(std::max((x - lo) / h, 0.0), 2047.0));
      };
      const uint64_t key = axis(p.x(), box.min.x()) | axis(p.y(), box.min.y()) << 11 |
                           axis(p.z(), box.min.z()) << 22 |
                           static_cast<uint64_t>(key_part[v]) << 33;
      auto [it, added] = cell_of.emplace(key, static_cast<int32_t>(d.positions.size()));
      if (added) {
        d.positions.push_back(Vec3::Zero());
        count.push_back(0.0);
      }
      id = it->second;
      d.positions[static_cast<size_t>(id)] += p;
      count[static_cast<size_t>(id)] += 1.0;
    }
    remap[v] = id;
  }
  for (size_t i = 0; i < d.positions.size(); ++i) {
    if (count[i] > 0.0) d.positions[i] /= count[i];
  }
  for (size_t f = 0; f < static_cast<size_t>(mesh.num_faces()); ++f) {
    const Tri& t = mesh.triangles()[f];
    const Tri m{remap[static_cast<size_t>(t[0])], remap[static_cast<size_t>(t[1])],
                remap[static_cast<size_t>(t[2])]};
    if (m[0] == m[1] || m[1] == m[2] || m[0] == m[2]) continue;
    d.triangles.push_back(m);
    d.source_face.push_back(static_cast<int32_t>(f));
  }
  return d;
}

}  // namespace

DisplayMesh display_mesh(const TriMesh& mesh, const std::vector<std::vector<int32_t>>& labellings,
                         int64_t max_faces) {
  return display_mesh_of_welded(weld_vertices(mesh).mesh, labellings, max_faces);
}

DisplayMesh display_mesh_of_welded(const TriMesh& welded,
                                   const std::vector<std::vector<int32_t>>& labellings,
                                   int64_t max_faces) {
  for (const auto& parts : labellings) {
    if (parts.size() != static_cast<size_t>(welded.num_faces())) {
      throw std::invalid_argument("display_mesh: one part per face is required");
    }
  }
  DisplayMesh full;
  full.positions = welded.positions();
  full.triangles = welded.triangles();
  full.source_face.resize(full.triangles.size());
  std::iota(full.source_face.begin(), full.source_face.end(), 0);
  if (static_cast<int64_t>(full.triangles.size()) <= max_faces || labellings.empty()) return full;

  const std::vector<char> fixed = boundary_vertices(welded, labellings);
  // A vertex off every boundary lies inside one part of the first labelling (of all of
  // them, then): clusters never mix parts.
  std::vector<int32_t> key_part(static_cast<size_t>(welded.num_vertices()), -1);
  for (size_t f = 0; f < labellings[0].size(); ++f) {
    for (int32_t v : welded.triangles()[f]) {
      key_part[static_cast<size_t>(v)] = std::max(labellings[0][f], 0);
    }
  }
  // The finest grid (cells along the longest side) that fits the budget.
  int lo = 1, hi = 2048;
  DisplayMesh best = cluster(welded, key_part, fixed, lo);
  if (static_cast<int64_t>(best.triangles.size()) > max_faces) return best;
  while (hi - lo > 1) {
    const int mid = (lo + hi) / 2;
    DisplayMesh d = cluster(welded, key_part, fixed, mid);
    if (static_cast<int64_t>(d.triangles.size()) <= max_faces) {
      lo = mid;
      best = std::move(d);
    } else {
      hi = mid;
    }
  }
  return best;
}

std::vector<std::array<int32_t, 4>> part_boundary_edges(const DisplayMesh& d,
                                                        const std::vector<int32_t>& parts) {
  // (edge, part) of every triangle side, sorted: an edge whose run holds two parts is a
  // boundary.
  struct Side {
    int32_t a, b, part;
    bool operator<(const Side& o) const {
      return std::tie(a, b, part) < std::tie(o.a, o.b, o.part);
    }
  };
  std::vector<Side> sides;
  sides.reserve(d.triangles.size() * 3);
  for (size_t f = 0; f < d.triangles.size(); ++f) {
    const Tri& t = d.triangles[f];
    for (int k = 0; k < 3; ++k) {
      const int32_t a = t[k], b = t[(k + 1) % 3];
      sides.push_back({std::min(a, b), std::max(a, b), parts[f]});
    }
  }
  std::sort(sides.begin(), sides.end());
  std::vector<std::array<int32_t, 4>> out;
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    int32_t other = sides[i].part;
    while (j < sides.size() && sides[j].a == sides[i].a && sides[j].b == sides[i].b) {
      if (sides[j].part != sides[i].part) other = sides[j].part;
      ++j;
    }
    if (other != sides[i].part) out.push_back({sides[i].a, sides[i].b, sides[i].part, other});
    i = j;
  }
  return out;
}

namespace {

template <typename T>
void append_le(std::string& out, T value) {
  for (size_t k = 0; k < sizeof(T); ++k) {
    out += static_cast<char>((static_cast<uint64_t>(value) >> (8 * k)) & 0xff);
  }
}

// A labelling as the page shows it: compact parts, their labels, colours and figures.
struct Panel {
  std::string name;
  std::vector<int32_t> parts;  // per input face
  int32_t num_parts = 0;
  json info;  // per part: label, faces, area, convexity, color
};

// `welded`: the mesh welded by position, with its topology `topo` (null when it cannot be
// built: areas and convexities are then not shown).
Panel make_panel(const std::string& name, const TriMesh& welded, const Topology* topo,
                 const std::vector<int32_t>& labels,
                 const std::vector<std::array<uint8_t, 3>>& colors,
                 const std::vector<PartInfo>* known) {
  Panel p;
  p.name = name;
  p.parts = compact_labels(labels, &p.num_parts);
  const size_t n = static_cast<size_t>(p.num_parts);
  std::vector<int32_t> label(n, -1), faces(n, 0);
  std::vector<double> area(n, topo != nullptr ? 0.0 : -1.0), convexity(n, -1.0);
  for (size_t f = 0; f < labels.size(); ++f) {
    const int32_t k = p.parts[f];
    if (k < 0) continue;
    label[static_cast<size_t>(k)] = labels[f];
    ++faces[static_cast<size_t>(k)];
    if (topo != nullptr) area[static_cast<size_t>(k)] += topo->face_areas[f];
  }
  if (known != nullptr) {
    for (size_t k = 0; k < n; ++k) {
      const size_t l = static_cast<size_t>(label[k]);
      if (l < known->size()) convexity[k] = (*known)[l].convexity;
    }
  } else if (topo != nullptr) {
    std::vector<int32_t> dense(p.parts);
    for (int32_t& k : dense) k = std::max(k, 0);
    const auto c = parts_convexity(welded, *topo, dense, p.num_parts);
    for (size_t k = 0; k < n; ++k) convexity[k] = c[k].convexity;
  }
  p.info = json::array();
  for (size_t k = 0; k < n; ++k) {
    json j;
    j["label"] = label[k];
    j["faces"] = faces[k];
    j["area"] = area[k] < 0.0 ? json(nullptr) : json(area[k]);
    j["convexity"] = convexity[k] < 0.0 ? json(nullptr) : json(convexity[k]);
    j["color"] = {colors[k][0], colors[k][1], colors[k][2]};
    p.info.push_back(std::move(j));
  }
  return p;
}

// Per display triangle, as bytes: 2 a part when the parts fit, else 4.
std::string part_bytes(const DisplayMesh& d, const Panel& p, int& width) {
  width = p.num_parts < 65535 ? 2 : 4;
  std::string out;
  out.reserve(d.triangles.size() * static_cast<size_t>(width));
  for (int32_t f : d.source_face) {
    const int32_t k = p.parts[static_cast<size_t>(f)];
    if (width == 2) {
      append_le<uint16_t>(out, static_cast<uint16_t>(k < 0 ? 65535 : k));
    } else {
      append_le<uint32_t>(out, static_cast<uint32_t>(k));
    }
  }
  return out;
}

json mesh_json(const DisplayMesh& d, int64_t source_faces) {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = -lo;
  for (const Vec3& p : d.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (d.positions.empty()) lo = hi = Vec3::Zero();
  const Vec3 step = (hi - lo) / 65535.0;
  std::string pos;
  pos.reserve(d.positions.size() * 6);
  for (const Vec3& p : d.positions) {
    for (int k = 0; k < 3; ++k) {
      const double q = step[k] > 0.0 ? std::lround((p[k] - lo[k]) / step[k]) : 0.0;
      append_le<uint16_t>(pos, static_cast<uint16_t>(std::clamp(q, 0.0, 65535.0)));
    }
  }
  std::string idx;
  idx.reserve(d.triangles.size() * 12);
  for (const Tri& t : d.triangles) {
    for (int32_t v : t) append_le<uint32_t>(idx, static_cast<uint32_t>(v));
  }
  json j;
  j["vertices"] = d.positions.size();
  j["triangles"] = d.triangles.size();
  j["source_faces"] = source_faces;
  j["min"] = {lo.x(), lo.y(), lo.z()};
  j["step"] = {step.x(), step.y(), step.z()};
  j["positions"] = to_base64(pos);
  j["indices"] = to_base64(idx);
  return j;
}

// `text` safe inside a <script> element.
std::string script_safe(std::string text) {
  for (size_t at = text.find("</"); at != std::string::npos; at = text.find("</", at + 3)) {
    text.replace(at, 2, "<\\/");
  }
  return text;
}

}  // namespace

std::string html_escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

namespace {

std::string page(const std::string& title, const json& data) {
  if (embedded::three_js().empty()) {
    throw Error(Error::Kind::kInternal,
                "view: this cefm was built without three.js (run `npm ci` in the source tree, "
                "then build again)");
  }
  std::string out;
  out.reserve(embedded::three_js().size() + 1024 * 1024);
  out += "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>";
  out += html_escape(title);
  out += "</title>\n<style>\n";
  out += embedded::view_css();
  out += "</style></head>\n<body>\n<script type=\"application/json\" id=\"cefm-data\">";
  out += script_safe(data.dump());
  out += "</script>\n<script>\nvar THREE = (function () { var exports = {};\n";
  out += embedded::three_js();
  out += "\nreturn exports; })();\n</script>\n<script>\n";
  out += script_safe(std::string(embedded::view_js()));
  out += "</script>\n</body></html>\n";
  return out;
}

void write_or_throw(const std::string& path, const std::string& bytes) {
  const io::Status s = io::write_file_atomic(path, bytes);
  if (!s) throw Error(Error::Kind::kIo, s.error().message());
}

}  // namespace

MeshPage mesh_page(const std::string& mesh_path, const std::string& seg_path,
                   const std::string& compare_path, int64_t max_faces) {
  LabelledMesh lm;
  std::vector<PartInfo> known;
  if (seg_path.empty()) {
    lm.source = read_mesh(mesh_path);
    if (lm.source.num_triangles() == 0) {
      throw Error(Error::Kind::kInvalidInput, mesh_path + ": the mesh has no faces");
    }
    Segmentation s = segment(lm.source);
    for (const std::string& w : s.warnings) std::cerr << "warning: " << mesh_path << ": " << w << "\n";
    lm.labels = std::move(s.triangle_labels);
    known = std::move(s.parts);
  } else {
    lm = load_labelled_mesh(mesh_path, seg_path);
  }
  const TriMesh& mesh = lm.mesh();
  // The colours of `cefm render MESH` (its default picture decides which parts sit near
  // each other), so the page and the PNG agree.
  const RenderResult traced = trace_mesh(mesh, lm.labels, RenderOptions{});
  // Welded once, for the display mesh and for the parts' areas and convexities.
  const TriMesh welded = weld_vertices(mesh).mesh;
  std::optional<Topology> topo;
  try {
    topo = build_topology(welded);
  } catch (const std::exception&) {
  }
  const Topology* topology = topo ? &*topo : nullptr;
  std::vector<Panel> panels;
  panels.push_back(make_panel(seg_path.empty() ? "cefm" : fs::path(seg_path).filename().string(),
                              welded, topology, lm.labels,
                              part_palette(mesh, lm.labels, &traced),
                              seg_path.empty() ? &known : nullptr));
  if (!compare_path.empty()) {
    const LabelledMesh other = load_labelled_mesh(mesh_path, compare_path);
    panels.push_back(make_panel(fs::path(compare_path).filename().string(), welded, topology,
                                other.labels,
                                part_palette_like(mesh, other.labels, lm.labels, &traced),
                                nullptr));
  }
  std::vector<std::vector<int32_t>> labellings;
  for (const Panel& p : panels) labellings.push_back(p.parts);
  const DisplayMesh d = display_mesh_of_welded(welded, labellings, max_faces);

  json data;
  data["title"] = fs::path(mesh_path).filename().string();
  data["mesh"] = mesh_json(d, mesh.num_faces());
  data["panels"] = json::array();
  for (const Panel& p : panels) {
    int width = 2;
    const std::string bytes = part_bytes(d, p, width);
    std::string lines;
    for (const auto& e : part_boundary_edges(d, [&] {
           std::vector<int32_t> per(d.triangles.size());
           for (size_t f = 0; f < per.size(); ++f) {
             per[f] = p.parts[static_cast<size_t>(d.source_face[f])];
           }
           return per;
         }())) {
      for (int32_t x : e) append_le<uint32_t>(lines, static_cast<uint32_t>(x));
    }
    json j;
    j["name"] = p.name;
    j["parts"] = p.info;
    j["part_bytes"] = width;
    j["triangle_parts"] = to_base64(bytes);
    j["boundary"] = to_base64(lines);
    data["panels"].push_back(std::move(j));
  }
  MeshPage out;
  out.html = page(data["title"].get<std::string>() + " - cefm view", data);
  out.triangles = mesh.num_faces();
  out.shown = static_cast<int64_t>(d.triangles.size());
  out.parts = panels[0].num_parts;
  return out;
}

namespace {

// The index of a `cefm batch` output folder: each <stem>.seg whose <stem>.json names the
// mesh gets a viewer page <stem>.html beside the index and a thumbnail in it.
int run_index(const ViewArgs& a) {
  std::vector<std::pair<std::string, std::string>> items;  // stem, mesh
  for (const auto& e : fs::directory_iterator(a.input)) {
    if (e.path().extension() != ".seg") continue;
    const std::string stem = e.path().stem().string();
    const fs::path record = e.path().parent_path() / (stem + ".json");
    std::string mesh;
    std::ifstream in(record);
    if (in) {
      try {
        mesh = json::parse(in).value("input", "");
      } catch (const json::exception&) {
      }
    }
    if (mesh.empty()) {
      std::cerr << "warning: view: " << e.path().string() << ": no " << record.filename().string()
                << " naming its mesh (cefm batch --format seg,json writes one); left out\n";
      continue;
    }
    items.emplace_back(stem, mesh);
  }
  std::sort(items.begin(), items.end());
  if (items.empty()) {
    throw Error(Error::Kind::kInvalidInput,
                a.input + ": no results to show (.seg files with their .json records)");
  }
  const fs::path dir = fs::path(a.output).parent_path();
  std::string cells;
  int failed = 0;
  for (const auto& [stem, mesh] : items) {
    const std::string seg = (fs::path(a.input) / (stem + ".seg")).string();
    const std::string page_name = stem + ".html";
    try {
      const MeshPage p = mesh_page(mesh, seg, "", a.max_faces);
      write_or_throw((dir / page_name).string(), p.html);
      const LabelledMesh lm = load_labelled_mesh(mesh, seg);
      RenderOptions o;
      o.width = 192;
      o.height = 192;
      const RenderResult r = render_labelled(lm.mesh(), lm.labels, o);
      const std::string png = io::encode_png(r.width, r.height, r.rgba);
      cells += "<a class=\"cell\" href=\"" + html_escape(page_name) + "\"><img alt=\"" +
               html_escape(stem) + "\" src=\"data:image/png;base64," + to_base64(png) +
               "\"><span>" + html_escape(stem) + " &middot; " + std::to_string(p.parts) +
               " parts &middot; " + std::to_string(p.triangles) + " faces</span></a>\n";
    } catch (const Error& e) {
      if (e.kind() == Error::Kind::kIo) throw;
      std::cerr << "warning: view: " << stem << ": " << e.what() << "\n";
      cells += "<div class=\"cell failed\"><span>" + html_escape(stem) + ": " +
               html_escape(e.what()) + "</span></div>\n";
      ++failed;
    }
  }
  std::string html = "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>";
  html += html_escape(a.input) + " - cefm results</title>\n<style>\n";
  html += embedded::view_css();
  html += "</style></head>\n<body class=\"index\">\n<h1>" + html_escape(a.input) + "</h1>\n";
  html += "<div class=\"grid\">\n" + cells + "</div>\n</body></html>\n";
  write_or_throw(a.output, html);
  std::cerr << a.output << ": " << items.size() << " meshes"
            << (failed > 0 ? ", " + std::to_string(failed) + " failed\n" : std::string("\n"));
  return failed > 0 ? kExitSomeFailed : kExitOk;
}

}  // namespace

int run_view(const ViewArgs& a) {
  if (a.output.empty()) throw Error(Error::Kind::kUsage, "view: -o OUT.html is required");
  if (a.max_faces < 1000) throw Error(Error::Kind::kUsage, "--max-faces must be at least 1000");
  if (fs::is_directory(a.input)) {
    if (!a.labels.empty() || !a.compare.empty()) {
      throw Error(Error::Kind::kUsage, "view: --labels and --compare take a mesh, not a folder");
    }
    return run_index(a);
  }
  const MeshPage p = mesh_page(a.input, a.labels, a.compare, a.max_faces);
  write_or_throw(a.output, p.html);
  std::cerr << a.output << ": " << p.parts << (p.parts == 1 ? " part, " : " parts, ")
            << p.triangles << " faces";
  if (p.shown < p.triangles) std::cerr << " (" << p.shown << " drawn)";
  std::cerr << ", " << p.html.size() << " bytes\n";
  return kExitOk;
}

Command view_command(CLI::App& parent) {
  auto a = std::make_shared<ViewArgs>();
  auto threads = std::make_shared<int>(0);
  CLI::App* view = parent.add_subcommand(
      "view", "Write a mesh's parts as one interactive HTML page (or an index of batch results)");
  view->add_option("INPUT", a->input, "Mesh file, or a `cefm batch` output folder")->required();
  view->add_option("--labels", a->labels, "Labels (.seg); default: segment the mesh");
  view->add_option("--compare", a->compare, "A second labelling (.seg) shown beside the first");
  view->add_option("-o,--output", a->output, "HTML file to write")->required();
  view->add_option("--max-faces", a->max_faces,
                   "Triangles drawn at most; larger meshes are simplified inside their parts "
                   "(default 400000)");
  view->add_option("--threads", *threads, "Worker threads (default: all cores)")
      ->check(kThreadRange);
  return {view, [a, threads] {
            const auto control = limit_threads(*threads);
            return run_view(*a);
          }};
}

}  // namespace cefm

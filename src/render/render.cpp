#include "render/render.h"

#include "core/parallel.h"
#include "geometry/ray_caster.h"
#include "io/palette.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>

namespace cefm {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr int kTile = 16;  // samples per tile side: one ray batch per tile

double radians(double deg) { return deg * kPi / 180.0; }

uint8_t to_byte(double x) {
  return static_cast<uint8_t>(std::lround(std::clamp(x, 0.0, 255.0)));
}

}  // namespace

ViewAngles view_angles(View view) {
  switch (view) {
    case View::kFront: return {0.0, 0.0};
    case View::kSide: return {90.0, 0.0};
    case View::kTop: return {0.0, 90.0};
    case View::kIso: break;
  }
  return ViewAngles{};
}

View parse_view(const std::string& name) {
  if (name == "front") return View::kFront;
  if (name == "side") return View::kSide;
  if (name == "top") return View::kTop;
  if (name == "iso") return View::kIso;
  throw std::invalid_argument("unknown view '" + name + "' (front, side, top, iso)");
}

Vec3 Camera::ray_origin(double sx, double sy) const {
  return center + right * ((sx - 0.5 * width) * pixel) + up * ((0.5 * height - sy) * pixel) -
         forward * back;
}

std::array<double, 2> Camera::project(const Vec3& p) const {
  const Vec3 d = p - center;
  return {0.5 * width + d.dot(right) / pixel, 0.5 * height - d.dot(up) / pixel};
}

Camera frame_camera(const BoundingBox& box, const ViewAngles& angles, int width, int height,
                    double margin) {
  if (width < 1 || height < 1) throw std::invalid_argument("frame_camera: size must be >= 1");
  if (!(margin >= 0.0 && margin < 0.5)) {
    throw std::invalid_argument("frame_camera: margin must be in [0, 0.5)");
  }
  const double az = radians(angles.azimuth_deg);
  const double el = radians(angles.elevation_deg);
  Camera cam;
  cam.width = width;
  cam.height = height;
  const Vec3 eye_dir(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
  cam.forward = -eye_dir.normalized();
  cam.right = Vec3(std::cos(az), 0.0, -std::sin(az)).normalized();
  cam.up = cam.right.cross(cam.forward).normalized();

  const Vec3 c = 0.5 * (box.min + box.max);
  double umin = 0, umax = 0, vmin = 0, vmax = 0;
  for (int k = 0; k < 8; ++k) {
    const Vec3 p((k & 1) ? box.max.x() : box.min.x(), (k & 2) ? box.max.y() : box.min.y(),
                 (k & 4) ? box.max.z() : box.min.z());
    const double u = (p - c).dot(cam.right);
    const double v = (p - c).dot(cam.up);
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    vmin = std::min(vmin, v);
    vmax = std::max(vmax, v);
  }
  cam.center = c + cam.right * (0.5 * (umin + umax)) + cam.up * (0.5 * (vmin + vmax));
  const double fill = 1.0 - 2.0 * margin;
  double pixel = std::max((umax - umin) / (width * fill), (vmax - vmin) / (height * fill));
  const double diag = box.diagonal();
  if (!(pixel > 0.0)) pixel = (diag > 0.0 ? diag : 1.0) / std::min(width, height);
  cam.pixel = pixel;
  cam.back = diag > 0.0 ? diag : 1.0;
  return cam;
}

std::vector<std::vector<int32_t>> part_adjacency(const TriMesh& mesh,
                                                 const std::vector<int32_t>& parts,
                                                 int32_t num_parts) {
  if (parts.size() != static_cast<size_t>(mesh.num_faces())) {
    throw std::invalid_argument("part_adjacency: one part id per face is required");
  }
  struct EdgePart {
    uint64_t key;
    int32_t part;
  };
  std::vector<EdgePart> edges;
  edges.reserve(parts.size() * 3);
  for (int32_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t p = parts[static_cast<size_t>(f)];
    if (p < 0 || p >= num_parts) continue;
    const Tri& t = mesh.triangle(f);
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = static_cast<uint32_t>(t[static_cast<size_t>(k)]);
      const uint32_t b = static_cast<uint32_t>(t[static_cast<size_t>((k + 1) % 3)]);
      const uint64_t key = (static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      edges.push_back({key, p});
    }
  }
  std::sort(edges.begin(), edges.end(), [](const EdgePart& x, const EdgePart& y) {
    return x.key != y.key ? x.key < y.key : x.part < y.part;
  });
  std::vector<std::vector<int32_t>> adj(static_cast<size_t>(std::max(num_parts, 0)));
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].key == edges[i].key) ++j;
    for (size_t a = i; a < j; ++a) {
      for (size_t b = a + 1; b < j; ++b) {
        if (edges[a].part == edges[b].part) continue;
        adj[static_cast<size_t>(edges[a].part)].push_back(edges[b].part);
        adj[static_cast<size_t>(edges[b].part)].push_back(edges[a].part);
      }
    }
    i = j;
  }
  for (auto& list : adj) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  return adj;
}

std::vector<int32_t> part_face_counts(const std::vector<int32_t>& parts, int32_t num_parts) {
  std::vector<int32_t> counts(static_cast<size_t>(std::max(num_parts, 0)), 0);
  for (int32_t p : parts) {
    if (p >= 0 && p < num_parts) ++counts[static_cast<size_t>(p)];
  }
  return counts;
}

std::vector<int32_t> color_parts(const std::vector<std::vector<int32_t>>& adjacency,
                                 const std::vector<int32_t>& part_faces,
                                 const std::vector<int32_t>& preferred) {
  const size_t n = adjacency.size();
  if (part_faces.size() != n || (!preferred.empty() && preferred.size() != n)) {
    throw std::invalid_argument("color_parts: one face count (and preference) per part");
  }
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    return part_faces[static_cast<size_t>(a)] > part_faces[static_cast<size_t>(b)];
  });
  for (const auto& nb : adjacency) {
    for (int32_t q : nb) {
      if (q < 0 || static_cast<size_t>(q) >= n) {
        throw std::invalid_argument("color_parts: neighbour id out of range");
      }
    }
  }
  std::vector<int32_t> color(n, -1);
  std::vector<char> used(n + 1, 0);
  for (int32_t p : order) {
    if (!preferred.empty() && preferred[static_cast<size_t>(p)] >= 0) {
      const int32_t want = preferred[static_cast<size_t>(p)];
      bool taken = false;
      for (int32_t q : adjacency[static_cast<size_t>(p)]) {
        taken = taken || color[static_cast<size_t>(q)] == want;
      }
      if (!taken) {
        color[static_cast<size_t>(p)] = want;
        continue;
      }
    }
    std::fill(used.begin(), used.end(), 0);
    auto block = [&](int32_t q) {
      const int32_t c = color[static_cast<size_t>(q)];
      if (c >= 0 && static_cast<size_t>(c) < used.size()) used[static_cast<size_t>(c)] = 1;
    };
    for (int32_t q : adjacency[static_cast<size_t>(p)]) {
      block(q);
      for (int32_t r : adjacency[static_cast<size_t>(q)]) block(r);
    }
    int32_t c = 0;
    while (used[static_cast<size_t>(c)] != 0) ++c;  // at most n colours are ever blocked
    color[static_cast<size_t>(p)] = c;
  }
  return color;
}

std::vector<std::vector<int32_t>> welded_part_adjacency(const TriMesh& mesh,
                                                        const std::vector<int32_t>& parts,
                                                        int32_t num_parts) {
  if (parts.size() != static_cast<size_t>(mesh.num_faces())) {
    throw std::invalid_argument("welded_part_adjacency: one part id per face is required");
  }
  return part_adjacency(weld_vertices(mesh).mesh, parts, num_parts);
}

namespace {

// Sorted, unique neighbour lists from unordered pairs (a, b), a != b, both in range.
std::vector<std::vector<int32_t>> lists_from_pairs(std::vector<std::pair<int32_t, int32_t>> pairs,
                                                   int32_t num_parts) {
  std::sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  std::vector<std::vector<int32_t>> adj(static_cast<size_t>(std::max(num_parts, 0)));
  for (const auto& [a, b] : pairs) {
    adj[static_cast<size_t>(a)].push_back(b);
    adj[static_cast<size_t>(b)].push_back(a);
  }
  for (auto& list : adj) std::sort(list.begin(), list.end());
  return adj;
}

}  // namespace

std::vector<std::vector<int32_t>> screen_part_adjacency(const RenderResult& traced,
                                                        const std::vector<int32_t>& parts,
                                                        int32_t num_parts, int radius) {
  const int sw = traced.camera.width;
  const int sh = traced.camera.height;
  if (traced.face_ids.size() != static_cast<size_t>(sw) * static_cast<size_t>(sh)) {
    throw std::invalid_argument("screen_part_adjacency: not a traced picture");
  }
  auto part_at = [&](int x, int y) -> int32_t {
    const int32_t f = traced.face_ids[static_cast<size_t>(y) * static_cast<size_t>(sw) +
                                      static_cast<size_t>(x)];
    if (f < 0 || static_cast<size_t>(f) >= parts.size()) return -1;
    const int32_t p = parts[static_cast<size_t>(f)];
    return p >= 0 && p < num_parts ? p : -1;
  };
  std::vector<std::pair<int32_t, int32_t>> pairs;
  // Walks one line of samples: each hit pairs with the previous hit when that lies within
  // `radius` and shows another part.
  auto walk = [&](int length, auto&& at) {
    int32_t last = -1;
    int last_i = 0;
    for (int i = 0; i < length; ++i) {
      const int32_t p = at(i);
      if (p < 0) continue;
      if (last >= 0 && last != p && i - last_i <= radius) {
        pairs.emplace_back(std::min(last, p), std::max(last, p));
      }
      last = p;
      last_i = i;
    }
  };
  for (int y = 0; y < sh; ++y) walk(sw, [&](int x) { return part_at(x, y); });
  for (int x = 0; x < sw; ++x) walk(sh, [&](int y) { return part_at(x, y); });
  return lists_from_pairs(std::move(pairs), num_parts);
}

std::vector<std::vector<int32_t>> join_adjacency(const std::vector<std::vector<int32_t>>& a,
                                                 const std::vector<std::vector<int32_t>>& b) {
  if (a.size() != b.size()) throw std::invalid_argument("join_adjacency: part counts differ");
  std::vector<std::vector<int32_t>> out(a.size());
  for (size_t p = 0; p < a.size(); ++p) {
    std::set_union(a[p].begin(), a[p].end(), b[p].begin(), b[p].end(),
                   std::back_inserter(out[p]));
    out[p].erase(std::unique(out[p].begin(), out[p].end()), out[p].end());
  }
  return out;
}

std::vector<int32_t> assign_part_colors(const std::vector<std::vector<int32_t>>& adjacency,
                                        const std::vector<int32_t>& part_faces,
                                        const std::vector<int32_t>& preferred) {
  std::vector<int32_t> color = color_parts(adjacency, part_faces, preferred);  // checks inputs
  const size_t n = adjacency.size();
  std::vector<int32_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int32_t a, int32_t b) {
    return part_faces[static_cast<size_t>(a)] > part_faces[static_cast<size_t>(b)];
  });
  const int32_t highest = color.empty() ? 0 : *std::max_element(color.begin(), color.end());
  // uses[c]: parts that have colour c now.
  std::vector<int32_t> uses(static_cast<size_t>(highest) + n + 1 +
                                static_cast<size_t>(io::kFixedPartColors),
                            0);
  if (n <= static_cast<size_t>(io::kFixedPartColors)) {
    for (int32_t c : color) ++uses[static_cast<size_t>(c)];
    std::vector<char> kept(uses.size(), 0);
    for (int32_t p : order) {
      int32_t& c = color[static_cast<size_t>(p)];
      if (!kept[static_cast<size_t>(c)]) {
        kept[static_cast<size_t>(c)] = 1;
        continue;
      }
      --uses[static_cast<size_t>(c)];
      int32_t fresh = 0;
      while (uses[static_cast<size_t>(fresh)] > 0) ++fresh;
      c = fresh;
      ++uses[static_cast<size_t>(c)];
      kept[static_cast<size_t>(c)] = 1;
    }
    return color;
  }
  // More parts than fixed colours: spread them evenly, neighbourhoods still apart.
  std::fill(color.begin(), color.end(), -1);
  std::vector<char> blocked(uses.size(), 0);
  int32_t limit = io::kFixedPartColors;  // candidates: [0, limit)
  for (int32_t p : order) {
    const auto& near = adjacency[static_cast<size_t>(p)];
    int32_t chosen = -1;
    if (!preferred.empty() && preferred[static_cast<size_t>(p)] >= 0) {
      const int32_t want = preferred[static_cast<size_t>(p)];
      bool taken = false;
      for (int32_t q : near) taken = taken || color[static_cast<size_t>(q)] == want;
      if (!taken) chosen = want;
    }
    if (chosen < 0) {
      std::vector<int32_t> marked;
      auto block = [&](int32_t q) {
        const int32_t c = color[static_cast<size_t>(q)];
        if (c >= 0 && static_cast<size_t>(c) < blocked.size() && !blocked[static_cast<size_t>(c)]) {
          blocked[static_cast<size_t>(c)] = 1;
          marked.push_back(c);
        }
      };
      for (int32_t q : near) {
        block(q);
        for (int32_t r : adjacency[static_cast<size_t>(q)]) block(r);
      }
      for (int32_t c = 0; c < limit; ++c) {
        if (blocked[static_cast<size_t>(c)]) continue;
        if (chosen < 0 || uses[static_cast<size_t>(c)] < uses[static_cast<size_t>(chosen)]) {
          chosen = c;
        }
      }
      if (chosen < 0) chosen = limit;  // every candidate is taken nearby: one more colour
      for (int32_t c : marked) blocked[static_cast<size_t>(c)] = 0;
    }
    if (static_cast<size_t>(chosen) >= uses.size()) {
      uses.resize(static_cast<size_t>(chosen) + 1, 0);
      blocked.resize(uses.size(), 0);
    }
    color[static_cast<size_t>(p)] = chosen;
    ++uses[static_cast<size_t>(chosen)];
    limit = std::max(limit, chosen + 1);
  }
  return color;
}

namespace {

// The output's size, sample grid and camera, and one compact part id per face in `parts`;
// throws on labels or sizes that do not fit the mesh.
RenderResult frame_render(const TriMesh& mesh, const std::vector<int32_t>& labels,
                          const RenderOptions& options, std::vector<int32_t>& parts) {
  if (labels.size() != static_cast<size_t>(mesh.num_faces())) {
    throw std::invalid_argument("render_mesh: " + std::to_string(labels.size()) +
                                " labels for " + std::to_string(mesh.num_faces()) + " faces");
  }
  if (options.width < 1 || options.height < 1) {
    throw std::invalid_argument("render_mesh: image size must be positive");
  }
  RenderResult out;
  out.width = options.width;
  out.height = options.height;
  const int s = options.supersample ? 2 : 1;
  out.samples_per_side = s;
  out.camera = frame_camera(mesh.check().bbox, options.angles, options.width * s,
                            options.height * s, options.margin);
  parts = compact_labels(labels, &out.num_parts);
  return out;
}

// Primary rays, one batch per tile of kTile x kTile samples; each tile writes only its own
// samples of out.face_ids, out.depth and out.part_ids.
void cast_primary_rays(const TriMesh& mesh, const std::vector<int32_t>& parts,
                       RenderResult& out) {
  const Camera& cam = out.camera;
  const int sw = cam.width;
  const int sh = cam.height;
  const size_t samples = static_cast<size_t>(sw) * static_cast<size_t>(sh);
  out.face_ids.assign(samples, -1);
  out.depth.assign(samples, std::numeric_limits<float>::infinity());
  out.part_ids.assign(samples, -1);
  if (mesh.num_faces() == 0) return;
  const RayCaster caster(mesh);
  const int tiles_x = (sw + kTile - 1) / kTile;
  const int tiles_y = (sh + kTile - 1) / kTile;
  parallel_for(static_cast<size_t>(tiles_x) * static_cast<size_t>(tiles_y), 1,
               [&](size_t begin, size_t end) {
    std::vector<CasterRay> rays;
    std::vector<CasterHit> hits;
    std::vector<size_t> index;
    for (size_t tile = begin; tile < end; ++tile) {
      const int x0 = static_cast<int>(tile % static_cast<size_t>(tiles_x)) * kTile;
      const int y0 = static_cast<int>(tile / static_cast<size_t>(tiles_x)) * kTile;
      rays.clear();
      index.clear();
      for (int y = y0; y < std::min(y0 + kTile, sh); ++y) {
        for (int x = x0; x < std::min(x0 + kTile, sw); ++x) {
          CasterRay r;
          r.origin = cam.ray_origin(x + 0.5, y + 0.5);
          r.direction = cam.forward;
          rays.push_back(r);
          index.push_back(static_cast<size_t>(y) * static_cast<size_t>(sw) +
                          static_cast<size_t>(x));
        }
      }
      hits.resize(rays.size());
      caster.intersect(rays.data(), rays.size(), hits.data(), Facing::kAny);
      for (size_t i = 0; i < rays.size(); ++i) {
        if (hits[i].face < 0) continue;
        out.face_ids[index[i]] = hits[i].face;
        out.depth[index[i]] = static_cast<float>(hits[i].t);
        out.part_ids[index[i]] = parts[static_cast<size_t>(hits[i].face)];
      }
    }
  });
}

// RGBA per sample: flat Lambert shading (face normals turned towards the viewer) of the
// part's colour, the background where the ray missed.
std::vector<uint8_t> shade_samples(const TriMesh& mesh, const RenderResult& out,
                                   const std::vector<std::array<uint8_t, 3>>& part_colors,
                                   const RenderOptions& options) {
  const Camera& cam = out.camera;
  const int sw = cam.width;
  const int sh = cam.height;
  const size_t samples = static_cast<size_t>(sw) * static_cast<size_t>(sh);
  const Vec3 light = (cam.right * options.light[0] + cam.up * options.light[1] -
                      cam.forward * options.light[2]).normalized();
  std::vector<uint8_t> color(samples * 4);
  const int32_t num_parts = out.num_parts;
  parallel_for(static_cast<size_t>(sh), 8, [&](size_t begin, size_t end) {
    for (size_t y = begin; y < end; ++y) {
      for (size_t x = 0; x < static_cast<size_t>(sw); ++x) {
        const size_t i = y * static_cast<size_t>(sw) + x;
        uint8_t* c = &color[4 * i];
        const int32_t f = out.face_ids[i];
        if (f < 0) {
          for (int k = 0; k < 4; ++k) c[k] = options.background[static_cast<size_t>(k)];
          continue;
        }
        const Tri& t = mesh.triangle(f);
        const Vec3& a = mesh.position(t[0]);
        Vec3 n = (mesh.position(t[1]) - a).cross(mesh.position(t[2]) - a);
        const double len = n.norm();
        double lambert = 1.0;
        if (len > 0.0) {
          n /= len;
          if (n.dot(cam.forward) > 0.0) n = -n;
          lambert = std::max(0.0, n.dot(light));
        }
        const double intensity = options.ambient + (1.0 - options.ambient) * lambert;
        const int32_t p = out.part_ids[i];
        const std::array<uint8_t, 3>& base =
            (p >= 0 && p < num_parts) ? part_colors[static_cast<size_t>(p)]
                                      : options.unlabelled_color;
        for (int k = 0; k < 3; ++k) c[k] = to_byte(base[static_cast<size_t>(k)] * intensity);
        c[3] = 255;
      }
    }
  });
  return color;
}

// Line samples (1) per sample: between two 4-neighbouring samples that differ (part,
// hit/miss, depth jump), the nearer one (ties: the lower index), so lines are one sample wide.
std::vector<uint8_t> mark_lines(const TriMesh& mesh, const RenderResult& out,
                                const RenderOptions& options) {
  const int sw = out.camera.width;
  const int sh = out.camera.height;
  const size_t samples = static_cast<size_t>(sw) * static_cast<size_t>(sh);
  const double depth_jump = options.depth_edge * mesh.check().bbox.diagonal();
  auto differ = [&](size_t i, size_t j) {
    const bool hi = out.face_ids[i] >= 0, hj = out.face_ids[j] >= 0;
    if (hi != hj) return options.silhouette;
    if (!hi) return false;
    if (options.part_lines && out.part_ids[i] != out.part_ids[j]) return true;
    return options.depth_edge > 0.0 &&
           std::fabs(static_cast<double>(out.depth[i]) - out.depth[j]) > depth_jump;
  };
  auto nearer = [&](size_t i, size_t j) {
    return out.depth[i] < out.depth[j] || (out.depth[i] == out.depth[j] && i < j);
  };
  std::vector<uint8_t> line(samples, 0);
  parallel_for(static_cast<size_t>(sh), 8, [&](size_t begin, size_t end) {
    for (size_t y = begin; y < end; ++y) {
      for (size_t x = 0; x < static_cast<size_t>(sw); ++x) {
        const size_t i = y * static_cast<size_t>(sw) + x;
        if (out.face_ids[i] < 0) continue;
        bool mark = false;
        if (x > 0) mark = mark || (differ(i, i - 1) && nearer(i, i - 1));
        if (x + 1 < static_cast<size_t>(sw)) mark = mark || (differ(i, i + 1) && nearer(i, i + 1));
        if (y > 0) {
          const size_t j = i - static_cast<size_t>(sw);
          mark = mark || (differ(i, j) && nearer(i, j));
        }
        if (y + 1 < static_cast<size_t>(sh)) {
          const size_t j = i + static_cast<size_t>(sw);
          mark = mark || (differ(i, j) && nearer(i, j));
        }
        line[i] = mark ? 1 : 0;
      }
    }
  });
  return line;
}

// Output pixels in out.rgba: with 2x2 samples, a pixel is dark when any of its samples is
// (lines keep one pixel's width), and its colour is the premultiplied mean of its samples.
void downsample(const std::vector<uint8_t>& color, const std::vector<uint8_t>& line,
                const RenderOptions& options, RenderResult& out) {
  const int s = out.samples_per_side;
  const int sw = out.camera.width;
  out.rgba.assign(static_cast<size_t>(out.width) * static_cast<size_t>(out.height) * 4, 0);
  const int n = s * s;
  parallel_for(static_cast<size_t>(out.height), 8, [&](size_t begin, size_t end) {
    for (size_t py = begin; py < end; ++py) {
      for (size_t px = 0; px < static_cast<size_t>(out.width); ++px) {
        int sum[3] = {0, 0, 0};
        int alpha = 0;
        bool dark = false;
        for (int dy = 0; dy < s; ++dy) {
          for (int dx = 0; dx < s; ++dx) {
            const size_t i = (py * static_cast<size_t>(s) + static_cast<size_t>(dy)) *
                                 static_cast<size_t>(sw) +
                             px * static_cast<size_t>(s) + static_cast<size_t>(dx);
            dark = dark || line[i] != 0;
            const uint8_t* c = &color[4 * i];
            for (int k = 0; k < 3; ++k) sum[k] += c[k] * c[3];
            alpha += c[3];
          }
        }
        uint8_t* o = &out.rgba[4 * (py * static_cast<size_t>(out.width) + px)];
        if (alpha > 0) {
          for (int k = 0; k < 3; ++k) o[k] = static_cast<uint8_t>((sum[k] + alpha / 2) / alpha);
        } else {
          for (int k = 0; k < 3; ++k) o[k] = options.background[static_cast<size_t>(k)];
        }
        o[3] = static_cast<uint8_t>((alpha + n / 2) / n);
        if (dark) {
          for (int k = 0; k < 3; ++k) o[k] = options.line_color[static_cast<size_t>(k)];
          o[3] = 255;
        }
      }
    }
  });
}

}  // namespace

// Frame and cast; then shade, draw the lines, and average the samples into pixels.
RenderResult trace_mesh(const TriMesh& mesh, const std::vector<int32_t>& labels,
                        const RenderOptions& options) {
  std::vector<int32_t> parts;
  RenderResult out = frame_render(mesh, labels, options, parts);
  cast_primary_rays(mesh, parts, out);
  return out;
}

void shade_traced(const TriMesh& mesh, const std::vector<std::array<uint8_t, 3>>& part_colors,
                  const RenderOptions& options, RenderResult& traced) {
  if (part_colors.size() < static_cast<size_t>(traced.num_parts)) {
    throw std::invalid_argument("render_mesh: " + std::to_string(part_colors.size()) +
                                " colours for " + std::to_string(traced.num_parts) + " parts");
  }
  const std::vector<uint8_t> color = shade_samples(mesh, traced, part_colors, options);
  const std::vector<uint8_t> line = mark_lines(mesh, traced, options);
  downsample(color, line, options, traced);
}

RenderResult render_mesh(const TriMesh& mesh, const std::vector<int32_t>& labels,
                         const std::vector<std::array<uint8_t, 3>>& part_colors,
                         const RenderOptions& options) {
  RenderResult out = trace_mesh(mesh, labels, options);
  shade_traced(mesh, part_colors, options, out);
  return out;
}

}  // namespace cefm

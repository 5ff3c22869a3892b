// `cefm render` and `cefm sheet` (app/render.h).
#include "app/render.h"

#include <cefm/batch.h>
#include <cefm/segment.h>
#include <cefm/write.h>
#include <stb_easy_font.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <stdexcept>
#include <utility>

#include "api/mesh_data.h"
#include "app/cli.h"
#include "app/command.h"
#include "eval/psb.h"
#include "io/palette.h"
#include "io/png.h"

namespace cefm {

namespace fs = std::filesystem;

namespace {

constexpr std::array<uint8_t, 4> kTextColor{30, 30, 30, 255};
constexpr std::array<uint8_t, 4> kErrorTextColor{170, 0, 0, 255};
constexpr std::array<uint8_t, 4> kFailedCell{255, 215, 215, 255};
constexpr std::array<uint8_t, 4> kCellBorder{215, 215, 215, 255};

RenderOptions make_options(const std::string& view, const std::optional<double>& azimuth,
                           const std::optional<double>& elevation, int width, int height,
                           const std::string& background, bool supersample) {
  RenderOptions o;
  try {
    o.angles = view_angles(parse_view(view));
  } catch (const std::invalid_argument& e) {
    throw Error(Error::Kind::kUsage, std::string("--view: ") + e.what());
  }
  if (azimuth) o.angles.azimuth_deg = *azimuth;
  if (elevation) o.angles.elevation_deg = *elevation;
  if (!std::isfinite(o.angles.azimuth_deg) || !std::isfinite(o.angles.elevation_deg)) {
    throw Error(Error::Kind::kUsage, "--azimuth/--elevation must be finite");
  }
  o.width = width;
  o.height = height;
  o.supersample = supersample;
  if (background == "transparent") {
    o.background = {255, 255, 255, 0};
  } else if (background == "white") {
    o.background = {255, 255, 255, 255};
  } else {
    throw Error(Error::Kind::kUsage,
                "--background takes white or transparent, not '" + background + "'");
  }
  return o;
}

// Labels of `seg_path` per triangle of `mesh` (the file holds one per input face or one per
// triangle).
std::vector<int32_t> labels_for_triangles(const Mesh& mesh, const std::string& seg_path) {
  std::vector<int32_t> labels = read_labels(seg_path);
  const size_t triangles = static_cast<size_t>(mesh.num_triangles());
  if (labels.size() == triangles) return labels;
  if (static_cast<int64_t>(labels.size()) == mesh.num_faces()) {
    std::vector<int32_t> out(triangles);
    for (size_t t = 0; t < triangles; ++t) {
      out[t] = labels[static_cast<size_t>(mesh.triangle_faces()[t])];
    }
    return out;
  }
  throw Error(Error::Kind::kInvalidInput, seg_path + ": " + std::to_string(labels.size()) +
                                              " labels, but " + mesh.name() + " has " +
                                              std::to_string(mesh.num_faces()) + " faces (" +
                                              std::to_string(triangles) + " triangles)");
}

// Copies `src` (w x h RGBA) into `dst` (dst_w wide) at (x0, y0), alpha-blended over dst.
void blit(std::vector<uint8_t>& dst, int dst_w, int dst_h, int x0, int y0,
          const std::vector<uint8_t>& src, int w, int h) {
  for (int y = 0; y < h; ++y) {
    const int dy = y0 + y;
    if (dy < 0 || dy >= dst_h) continue;
    for (int x = 0; x < w; ++x) {
      const int dx = x0 + x;
      if (dx < 0 || dx >= dst_w) continue;
      const uint8_t* s =
          &src[4 * (static_cast<size_t>(y) * static_cast<size_t>(w) + static_cast<size_t>(x))];
      uint8_t* d = &dst[4 * (static_cast<size_t>(dy) * static_cast<size_t>(dst_w) +
                             static_cast<size_t>(dx))];
      const int a = s[3];
      if (a == 255) {
        std::copy(s, s + 4, d);
        continue;
      }
      // Straight-alpha "over": result alpha and colour, rounded.
      const int da = d[3];
      const int out_a = a + (da * (255 - a) + 127) / 255;
      for (int k = 0; k < 3; ++k) {
        const int num = s[k] * a * 255 + d[k] * da * (255 - a);
        d[k] = out_a > 0 ? static_cast<uint8_t>((num + out_a * 255 / 2) / (out_a * 255)) : 0;
      }
      d[3] = static_cast<uint8_t>(out_a);
    }
  }
}

void fill_rect(std::vector<uint8_t>& rgba, int width, int height, int x0, int y0, int w, int h,
               const std::array<uint8_t, 4>& color) {
  for (int y = std::max(0, y0); y < std::min(height, y0 + h); ++y) {
    for (int x = std::max(0, x0); x < std::min(width, x0 + w); ++x) {
      uint8_t* d =
          &rgba[4 * (static_cast<size_t>(y) * static_cast<size_t>(width) + static_cast<size_t>(x))];
      std::copy(color.begin(), color.end(), d);
    }
  }
}

int text_width(const std::string& text) {
  std::vector<char> buf(text.begin(), text.end());
  buf.push_back('\0');
  return stb_easy_font_width(buf.data());
}

// Glyph scale for a caption band of a cell `cell_w` wide: 2 from 160 px up, else 1.
int caption_scale(int cell_w) { return cell_w >= 160 ? 2 : 1; }
int caption_height(int scale) { return 10 * scale + 6; }

// One sheet cell: a render above, a caption (shortened to fit) below, a light border.
struct Cell {
  std::vector<uint8_t> rgba;
  bool failed = false;
};

std::string fit_caption(std::string text, int max_width, int& scale) {
  while (scale > 1 && text_width(text) * scale > max_width) --scale;
  while (text.size() > 4 && text_width(text) * scale > max_width) {
    text = text.substr(0, text.size() - 4) + "...";
  }
  return text;
}

Cell make_cell(int cell_w, int cell_h, const std::array<uint8_t, 4>& background,
               const RenderResult* render, const std::string& caption, bool failed) {
  Cell cell;
  cell.failed = failed;
  cell.rgba.assign(static_cast<size_t>(cell_w) * static_cast<size_t>(cell_h) * 4, 0);
  fill_rect(cell.rgba, cell_w, cell_h, 0, 0, cell_w, cell_h, failed ? kFailedCell : background);
  if (render != nullptr)
    blit(cell.rgba, cell_w, cell_h, 0, 0, render->rgba, render->width, render->height);
  int scale = caption_scale(cell_w);
  const int band = caption_height(scale);
  const std::string text = fit_caption(caption, cell_w - 6, scale);
  const int tx = std::max(3, (cell_w - text_width(text) * scale) / 2);
  draw_text(cell.rgba, cell_w, cell_h, tx, cell_h - band + 3, text, scale,
            failed ? kErrorTextColor : kTextColor);
  // Right and bottom border: neighbouring cells are told apart.
  fill_rect(cell.rgba, cell_w, cell_h, cell_w - 1, 0, 1, cell_h, kCellBorder);
  fill_rect(cell.rgba, cell_w, cell_h, 0, cell_h - 1, cell_w, 1, kCellBorder);
  return cell;
}

struct SheetItem {
  std::string mesh;     // mesh file
  std::string seg;      // labels; empty: segment
  std::string like;     // colour like these labels (psb: the human cell follows cefm's)
  std::string title;    // caption prefix ("stem", "12 cefm", "human")
  std::string missing;  // non-empty: this cell cannot be made (the reason)
};

}  // namespace

std::array<int, 2> parse_image_size(const std::string& text, const std::string& what) {
  const size_t x = text.find_first_of("xX");
  auto bad = [&]() {
    return Error(Error::Kind::kUsage,
                 what + " takes WxH, each from 1 to 16384 (e.g. 512x512), not '" + text + "'");
  };
  if (x == std::string::npos || x == 0 || x + 1 >= text.size()) throw bad();
  const std::string a = text.substr(0, x), b = text.substr(x + 1);
  for (const std::string& s : {a, b}) {
    if (s.size() > 5 || s.find_first_not_of("0123456789") != std::string::npos) throw bad();
  }
  const int w = std::atoi(a.c_str()), h = std::atoi(b.c_str());
  if (w < 1 || h < 1 || w > 16384 || h > 16384) throw bad();
  return {w, h};
}

LabelledMesh load_labelled_mesh(const std::string& mesh_path, const std::string& seg_path,
                                const ReadOptions& read) {
  LabelledMesh out;
  out.source = read_mesh(mesh_path, read);
  if (out.source.num_triangles() == 0) {
    throw Error(Error::Kind::kInvalidInput, mesh_path + ": the mesh has no faces");
  }
  if (seg_path.empty()) {
    Segmentation s = segment(out.source);
    for (const std::string& w : s.warnings) {
      std::cerr << "warning: " << mesh_path << ": " << w << "\n";
    }
    out.labels = std::move(s.triangle_labels);
  } else {
    out.labels = labels_for_triangles(out.source, seg_path);
  }
  return out;
}

namespace {

// Colour indices: parts touching on the welded mesh, and (with a picture) parts near each
// other in it, are neighbours (render/render.h assign_part_colors).
std::vector<int32_t> palette_indices(const TriMesh& mesh, const std::vector<int32_t>& parts,
                                     int32_t num_parts, const std::vector<int32_t>& preferred,
                                     const RenderResult* traced) {
  std::vector<std::vector<int32_t>> adjacency = welded_part_adjacency(mesh, parts, num_parts);
  if (traced != nullptr) {
    adjacency = join_adjacency(
        adjacency, screen_part_adjacency(*traced, parts, num_parts, screen_radius(*traced)));
  }
  return assign_part_colors(adjacency, part_face_counts(parts, num_parts), preferred);
}

std::vector<std::array<uint8_t, 3>> to_rgb(const std::vector<int32_t>& indices) {
  std::vector<std::array<uint8_t, 3>> palette;
  palette.reserve(indices.size());
  for (int32_t c : indices) palette.push_back(io::part_color(c));
  return palette;
}

}  // namespace

int screen_radius(const RenderResult& traced) {
  const int side = std::min(traced.width, traced.height);
  return traced.samples_per_side * std::max(2, static_cast<int>(std::lround(side / 128.0)));
}

std::vector<std::array<uint8_t, 3>> part_palette(const TriMesh& mesh,
                                                 const std::vector<int32_t>& labels,
                                                 const RenderResult* traced) {
  int32_t num_parts = 0;
  const std::vector<int32_t> parts = compact_labels(labels, &num_parts);
  return to_rgb(palette_indices(mesh, parts, num_parts, {}, traced));
}

std::vector<std::array<uint8_t, 3>> part_palette_like(const TriMesh& mesh,
                                                      const std::vector<int32_t>& labels,
                                                      const std::vector<int32_t>& reference,
                                                      const RenderResult* traced) {
  if (reference.size() != labels.size()) {
    throw std::invalid_argument("part_palette_like: the labellings differ in length");
  }
  int32_t n = 0, nr = 0;
  const std::vector<int32_t> parts = compact_labels(labels, &n);
  const std::vector<int32_t> ref = compact_labels(reference, &nr);
  const std::vector<int32_t> ref_color = palette_indices(mesh, ref, nr, {}, traced);
  // Best overlapping reference part of each part: sorted (part, ref) pairs, counted in runs.
  std::vector<std::pair<int32_t, int32_t>> pairs;
  pairs.reserve(parts.size());
  for (size_t f = 0; f < parts.size(); ++f) {
    if (parts[f] >= 0 && ref[f] >= 0) pairs.emplace_back(parts[f], ref[f]);
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int32_t> best(static_cast<size_t>(n), -1), best_count(static_cast<size_t>(n), 0);
  for (size_t i = 0; i < pairs.size();) {
    size_t j = i;
    while (j < pairs.size() && pairs[j] == pairs[i]) ++j;
    const auto p = static_cast<size_t>(pairs[i].first);
    if (static_cast<int32_t>(j - i) > best_count[p]) {
      best_count[p] = static_cast<int32_t>(j - i);
      best[p] = pairs[i].second;
    }
    i = j;
  }
  std::vector<int32_t> preferred(static_cast<size_t>(n), -1);
  for (size_t p = 0; p < preferred.size(); ++p) {
    if (best[p] >= 0) preferred[p] = ref_color[static_cast<size_t>(best[p])];
  }
  return to_rgb(palette_indices(mesh, parts, n, preferred, traced));
}

RenderResult render_labelled(const TriMesh& mesh, const std::vector<int32_t>& labels,
                             const RenderOptions& options) {
  RenderResult r = trace_mesh(mesh, labels, options);
  shade_traced(mesh, part_palette(mesh, labels, &r), options, r);
  return r;
}

RenderResult render_labelled_like(const TriMesh& mesh, const std::vector<int32_t>& labels,
                                  const std::vector<int32_t>& reference,
                                  const RenderOptions& options) {
  RenderResult r = trace_mesh(mesh, labels, options);
  shade_traced(mesh, part_palette_like(mesh, labels, reference, &r), options, r);
  return r;
}

void draw_text(std::vector<uint8_t>& rgba, int width, int height, int x, int y,
               const std::string& text, int scale, const std::array<uint8_t, 4>& color) {
  if (text.empty() || scale < 1) return;
  std::vector<char> buf(text.begin(), text.end());
  buf.push_back('\0');
  // About 270 bytes per character (stb_easy_font's estimate); 16-byte vertices, 4 per quad.
  std::vector<char> vertices(buf.size() * 400);
  const int quads = stb_easy_font_print(0.0f, 0.0f, buf.data(), nullptr, vertices.data(),
                                        static_cast<int>(vertices.size()));
  for (int q = 0; q < quads; ++q) {
    float x0 = 1e30f, y0 = 1e30f, x1 = -1e30f, y1 = -1e30f;
    for (int v = 0; v < 4; ++v) {
      float p[2];
      std::copy_n(&vertices[static_cast<size_t>((q * 4 + v) * 16)], sizeof(p),
                  reinterpret_cast<char*>(p));
      x0 = std::min(x0, p[0]);
      x1 = std::max(x1, p[0]);
      y0 = std::min(y0, p[1]);
      y1 = std::max(y1, p[1]);
    }
    const int px0 = x + static_cast<int>(std::lround(x0 * scale));
    const int px1 = x + static_cast<int>(std::lround(x1 * scale));
    const int py0 = y + static_cast<int>(std::lround(y0 * scale));
    const int py1 = y + static_cast<int>(std::lround(y1 * scale));
    fill_rect(rgba, width, height, px0, py0, px1 - px0, py1 - py0, color);
  }
}

namespace {

// The cells of a `--psb` sheet: for every <id>.seg of the results folder, cefm's result and
// the model's first human segmentation coloured like it.
std::vector<SheetItem> psb_items(const SheetArgs& a) {
  if (a.benchmark.empty()) throw Error(Error::Kind::kUsage, "sheet: --psb needs --benchmark DIR");
  const auto layout = locate_psb(a.benchmark);
  if (!layout) throw Error(Error::Kind::kIo, a.benchmark + ": no benchmark found (off/ and seg/)");
  std::vector<int> ids;
  std::error_code ec;
  for (auto it = fs::directory_iterator(a.psb_results, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    const fs::path p = it->path();
    if (p.extension() != ".seg") continue;
    const std::string stem = p.stem().string();
    if (stem.empty() || stem.size() > 9 ||
        stem.find_first_not_of("0123456789") != std::string::npos) {
      continue;
    }
    ids.push_back(std::atoi(stem.c_str()));
  }
  if (ec) throw Error(Error::Kind::kIo, a.psb_results + ": cannot list folder: " + ec.message());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  if (ids.empty()) throw Error(Error::Kind::kUsage, a.psb_results + ": no <id>.seg results");
  std::vector<SheetItem> items;
  for (int id : ids) {
    const std::string off = (fs::path(layout->off_dir) / (std::to_string(id) + ".off")).string();
    const std::string seg = (fs::path(a.psb_results) / (std::to_string(id) + ".seg")).string();
    items.push_back({off, seg, "", std::to_string(id) + " cefm", ""});
    const std::vector<std::string> humans = psb_human_segmentations(*layout, id);
    SheetItem human{off, humans.empty() ? "" : humans.front(), seg, "human", ""};
    if (humans.empty()) human.missing = "no human segmentation";
    items.push_back(human);
  }
  return items;
}

// The cells of a sheet of mesh files, each with <labels_dir>/<stem>.seg when it exists.
std::vector<SheetItem> file_items(const SheetArgs& a) {
  std::vector<SheetItem> items;
  for (const std::string& path : collect_inputs(a.inputs, a.manifest)) {
    const std::string stem = fs::path(path).stem().string();
    std::string seg;
    if (!a.labels_dir.empty()) {
      const fs::path candidate = fs::path(a.labels_dir) / (stem + ".seg");
      std::error_code ec;
      if (fs::is_regular_file(candidate, ec)) seg = candidate.string();
    }
    items.push_back({path, seg, "", stem, ""});
  }
  return items;
}

// Columns of the grid: as asked, else about square (psb: 4), a psb model's two cells side by
// side. Throws kUsage when the sheet would be too large.
int sheet_columns(const SheetArgs& a, int cells, int cell_w, int cell_h, bool psb) {
  int columns = a.columns;
  if (columns == 0) {
    columns = psb ? 4 : static_cast<int>(std::ceil(std::sqrt(static_cast<double>(cells)) - 1e-9));
  }
  if (psb && columns % 2 != 0) ++columns;           // a model's two cells stay side by side
  columns = std::max(1, std::min(columns, cells));  // cells is even in psb mode
  const int rows = (cells + columns - 1) / columns;
  if (static_cast<int64_t>(columns) * cell_w > 32768 ||
      static_cast<int64_t>(rows) * cell_h > 32768) {
    throw Error(Error::Kind::kUsage,
                "sheet: the sheet would exceed 32768 pixels; use fewer or smaller cells");
  }
  return columns;
}

// One cell: the item's render captioned with its part count, or a red cell and `error`.
Cell sheet_cell(const SheetItem& item, int cell_w, int cell_h, const RenderOptions& options,
                const ReadOptions& read, std::string& error) {
  error = item.missing;
  if (error.empty()) {
    try {
      const LabelledMesh lm = load_labelled_mesh(item.mesh, item.seg, read);
      RenderResult r;
      if (item.like.empty()) {
        r = render_labelled(lm.mesh(), lm.labels, options);
      } else {
        const std::vector<int32_t> like = labels_for_triangles(lm.source, item.like);
        r = render_labelled_like(lm.mesh(), lm.labels, like, options);
      }
      const int parts = r.num_parts;
      return make_cell(
          cell_w, cell_h, options.background, &r,
          item.title + " " + std::to_string(parts) + (parts == 1 ? " part" : " parts"), false);
    } catch (const std::exception& e) {
      error = e.what();
    }
  }
  return make_cell(cell_w, cell_h, options.background, nullptr, item.title + ": failed", true);
}

}  // namespace

Sheet build_sheet(const SheetArgs& a) {
  const auto cell_size = parse_image_size(a.cell, "--cell");
  const int cell_w = cell_size[0], cell_h = cell_size[1];
  const int band = caption_height(caption_scale(cell_w));
  if (cell_h <= band + 8) throw Error(Error::Kind::kUsage, "--cell is too small for a caption");
  const RenderOptions options = make_options(a.view, a.azimuth, a.elevation, cell_w, cell_h - band,
                                             a.background, a.supersample);
  const bool psb = !a.psb_results.empty();
  if (psb && (!a.inputs.empty() || !a.manifest.empty())) {
    throw Error(Error::Kind::kUsage, "sheet: give meshes or --psb RESULTS_DIR, not both");
  }
  if (a.columns < 0) throw Error(Error::Kind::kUsage, "--columns must be positive");
  const std::vector<SheetItem> items = psb ? psb_items(a) : file_items(a);
  const int n = static_cast<int>(items.size());
  const int columns = sheet_columns(a, n, cell_w, cell_h, psb);

  Sheet sheet;
  sheet.width = columns * cell_w;
  sheet.height = (n + columns - 1) / columns * cell_h;
  sheet.cells = n;
  sheet.rgba.assign(static_cast<size_t>(sheet.width) * static_cast<size_t>(sheet.height) * 4, 0);
  fill_rect(sheet.rgba, sheet.width, sheet.height, 0, 0, sheet.width, sheet.height,
            options.background);
  for (int i = 0; i < n; ++i) {
    std::string error;
    const Cell cell =
        sheet_cell(items[static_cast<size_t>(i)], cell_w, cell_h, options, a.read, error);
    if (!error.empty()) {
      sheet.warnings.push_back(items[static_cast<size_t>(i)].title + ": " + error);
      ++sheet.failed;
    }
    blit(sheet.rgba, sheet.width, sheet.height, (i % columns) * cell_w, (i / columns) * cell_h,
         cell.rgba, cell_w, cell_h);
  }
  return sheet;
}

int run_render(const RenderArgs& a) {
  if (a.output.empty()) throw Error(Error::Kind::kUsage, "render: -o OUT.png is required");
  const auto size = parse_image_size(a.size, "--size");
  const RenderOptions options =
      make_options(a.view, a.azimuth, a.elevation, size[0], size[1], a.background, a.supersample);
  const LabelledMesh lm = load_labelled_mesh(a.mesh, a.labels, a.read);
  const RenderResult r = render_labelled(lm.mesh(), lm.labels, options);
  const io::Status s = io::write_png(a.output, r.width, r.height, r.rgba);
  if (!s) throw Error(Error::Kind::kIo, s.error().message());
  std::cerr << a.output << ": " << r.width << "x" << r.height << ", " << r.num_parts
            << (r.num_parts == 1 ? " part\n" : " parts\n");
  return kExitOk;
}

int run_sheet(const SheetArgs& a) {
  if (a.output.empty()) throw Error(Error::Kind::kUsage, "sheet: -o OUT.png is required");
  const Sheet sheet = build_sheet(a);
  for (const std::string& w : sheet.warnings) std::cerr << "warning: sheet: " << w << "\n";
  const io::Status s = io::write_png(a.output, sheet.width, sheet.height, sheet.rgba);
  if (!s) throw Error(Error::Kind::kIo, s.error().message());
  std::cerr << a.output << ": " << sheet.cells << " cells, " << sheet.width << "x" << sheet.height
            << (sheet.failed > 0 ? ", " + std::to_string(sheet.failed) + " failed\n"
                                 : std::string("\n"));
  return sheet.failed > 0 ? kExitSomeFailed : kExitOk;
}

namespace {

// The camera and look options `render` and `sheet` share.
void add_view_options(CLI::App* app, std::string& view, std::optional<double>& azimuth,
                      std::optional<double>& elevation, std::string& background,
                      bool& supersample) {
  app->add_option("--view", view, "front, side, top or iso (default)")
      ->check(CLI::IsMember({"front", "side", "top", "iso"}));
  app->add_option("--azimuth", azimuth, "Degrees about +Y from +Z (overrides --view)")
      ->check(CLI::Range(-360.0, 360.0));
  app->add_option("--elevation", elevation, "Degrees above the XZ plane (overrides --view)")
      ->check(CLI::Range(-90.0, 90.0));
  app->add_option("--background", background, "white (default) or transparent")
      ->check(CLI::IsMember({"white", "transparent"}));
  app->add_flag("--supersample", supersample, "2x2 rays per pixel");
}

}  // namespace

Command render_command(CLI::App& parent) {
  auto a = std::make_shared<RenderArgs>();
  auto threads = std::make_shared<int>(0);
  CLI::App* render = parent.add_subcommand("render", "Draw a mesh's parts in colour to a PNG");
  render->add_option("MESH", a->mesh, "Mesh file (.off .obj .ply .stl .gltf .glb)")->required();
  render->add_option("--labels", a->labels, "Labels (.seg); default: segment the mesh");
  render->add_option("-o,--output", a->output, "PNG file to write")->required();
  add_view_options(render, a->view, a->azimuth, a->elevation, a->background, a->supersample);
  render->add_option("--size", a->size, "WxH pixels (default 512x512)");
  render->add_option("--threads", *threads, "Worker threads (default: all cores)")
      ->check(kThreadRange);
  add_read_options(render, a->read);
  return {render, [a, threads] {
            const auto control = limit_threads(*threads);
            return run_render(*a);
          }};
}

Command sheet_command(CLI::App& parent) {
  auto a = std::make_shared<SheetArgs>();
  auto threads = std::make_shared<int>(0);
  CLI::App* sheet = parent.add_subcommand(
      "sheet", "Tile many meshes' renders into one captioned PNG (or cefm beside humans)");
  sheet->add_option("INPUT", a->inputs, "Mesh files or folders (searched recursively)");
  sheet->add_option("--manifest", a->manifest, "File of mesh paths, one a line ('-': stdin)");
  sheet->add_option("--labels-dir", a->labels_dir,
                    "Use DIR/<stem>.seg as a mesh's labels when present (else segment it)");
  sheet->add_option("--psb", a->psb_results,
                    "A `cefm psb -o` results folder: each model's cefm result beside a human one");
  sheet->add_option("--benchmark", a->benchmark, "The benchmark folder of --psb results");
  sheet->add_option("-o,--output", a->output, "PNG file to write")->required();
  sheet->add_option("--columns", a->columns, "Cells per row (default: about square; psb: 4)")
      ->check(CLI::Range(1, 32768));
  sheet->add_option("--cell", a->cell, "WxH pixels of each cell, caption included (256x256)");
  add_view_options(sheet, a->view, a->azimuth, a->elevation, a->background, a->supersample);
  sheet->add_option("--threads", *threads, "Worker threads (default: all cores)")
      ->check(kThreadRange);
  add_read_options(sheet, a->read);
  return {sheet, [a, threads] {
            const auto control = limit_threads(*threads);
            return run_sheet(*a);
          }};
}

}  // namespace cefm

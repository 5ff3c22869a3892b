// `cefm render` (one mesh, its parts in colour, as a PNG) and `cefm sheet` (many meshes tiled
// into one PNG, each captioned with its name and part count; or, for a `cefm psb` results
// folder, cefm's segmentation beside a human one for every model).
//
// Labels come from a .seg file (one label per input face, or per triangle), or from running
// cefm on the mesh. Colours (part_palette): entries of io/palette.h, each part its own while
// the palette's fixed colours last; parts that meet on the mesh welded by position, or sit
// near each other in the picture, always differ. Failures are cefm::Error.
#pragma once

#include <cefm/mesh.h>

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "api/mesh_data.h"
#include "core/tri_mesh.h"
#include "render/render.h"

namespace cefm {

struct RenderArgs {
  std::string mesh;
  std::string labels;  // .seg; empty: segment the mesh with cefm (default parameters)
  std::string output;  // .png
  std::string view = "iso";
  std::optional<double> azimuth, elevation;  // degrees; each overrides the view's
  std::string size = "512x512";
  std::string background = "white";  // or "transparent"
  bool supersample = false;
  ReadOptions read;
};

struct SheetArgs {
  std::vector<std::string> inputs;  // mesh files or folders (searched recursively)
  std::string manifest;             // a file of mesh paths, one a line ("-": stdin)
  std::string labels_dir;           // use <labels_dir>/<stem>.seg when it exists
  std::string psb_results;          // a `cefm psb -o` folder: <id>.seg
  std::string benchmark;            // the benchmark those results are of (with psb_results)
  std::string output;               // .png
  int columns = 0;                  // cells per row; 0: about square (psb: 4)
  std::string cell = "256x256";     // each cell, caption included
  std::string view = "iso";
  std::optional<double> azimuth, elevation;
  std::string background = "white";
  bool supersample = false;
  ReadOptions read;
};

// A mesh as read, and one label per triangle of it.
struct LabelledMesh {
  Mesh source;
  std::vector<int32_t> labels;
  const TriMesh& mesh() const { return detail::geometry(source); }
};

// "WxH" -> {W, H}, each 1..16384; throws cefm::Error (kUsage) otherwise. `what` names the
// option.
std::array<int, 2> parse_image_size(const std::string& text, const std::string& what);

// Reads a mesh, then labels from `seg_path` (per input face, mapped to triangles, or per
// triangle), or, when seg_path is empty, from segmenting it. cefm::Error: kInvalidInput for
// an invalid or empty mesh or a .seg whose length matches neither count, kIo when a file
// cannot be read. `read` says how the mesh is read (read_mesh).
LabelledMesh load_labelled_mesh(const std::string& mesh_path, const std::string& seg_path,
                                const ReadOptions& read = {});

// One colour per compact part (render/render.h numbering), by assign_part_colors: parts
// that share an edge of the mesh welded by position are neighbours, and so, with `traced`
// (trace_mesh of these labels or of any labelling of the same mesh and options), are parts
// that lie within screen_radius samples of each other in that picture. Every part has its
// own colour up to io::kFixedPartColors parts; neighbours always differ.
std::vector<std::array<uint8_t, 3>> part_palette(const TriMesh& mesh,
                                                 const std::vector<int32_t>& labels,
                                                 const RenderResult* traced = nullptr);

// Colours for `labels` that follow `reference` (another labelling of the same faces): each
// part prefers the colour part_palette gives the reference part it overlaps most (by faces),
// so agreeing parts look alike; neighbours still differ.
std::vector<std::array<uint8_t, 3>> part_palette_like(const TriMesh& mesh,
                                                      const std::vector<int32_t>& labels,
                                                      const std::vector<int32_t>& reference,
                                                      const RenderResult* traced = nullptr);

// How near, in samples, two parts of a picture must come to count as neighbours: 2 output
// pixels, or one per 128 of the shorter side when more.
int screen_radius(const RenderResult& traced);

// The picture of `labels` in part_palette's colours (chosen from the picture itself).
RenderResult render_labelled(const TriMesh& mesh, const std::vector<int32_t>& labels,
                             const RenderOptions& options);

// The same in part_palette_like's colours.
RenderResult render_labelled_like(const TriMesh& mesh, const std::vector<int32_t>& labels,
                                  const std::vector<int32_t>& reference,
                                  const RenderOptions& options);

// Draws `text` (ASCII, stb_easy_font glyphs scaled by `scale`) into an RGBA8 image with its
// top-left corner at (x, y), clipped to the image.
void draw_text(std::vector<uint8_t>& rgba, int width, int height, int x, int y,
               const std::string& text, int scale, const std::array<uint8_t, 4>& color);

// The sheet as pixels (for tests and run_sheet): cells in order, `failed` counts red cells.
struct Sheet {
  int width = 0, height = 0;
  std::vector<uint8_t> rgba;
  int cells = 0;
  int failed = 0;
  std::vector<std::string> warnings;  // one per failed cell
};
Sheet build_sheet(const SheetArgs& args);

// The subcommands: write the PNG, return the exit code (sheet: 1 when some cell failed).
int run_render(const RenderArgs& args);
int run_sheet(const SheetArgs& args);

}  // namespace cefm

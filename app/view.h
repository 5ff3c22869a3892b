// `cefm view`: a mesh and its parts as one self-contained HTML page (three.js and the mesh
// inside it, nothing fetched), or, for a `cefm batch` output folder, an index page of
// thumbnails linking to one such page per mesh.
//
// The page draws the welded mesh; above a face budget it draws a coarser copy made by
// clustering vertices inside each part on a grid, every vertex on a part boundary kept, so
// the boundaries stay exactly where they are. Colours are part_palette's (app/render.h), the
// ones `cefm render` and `cefm sheet` use. Failures are cefm::Error.
#pragma once

#include "io/base64.h"

#include "core/tri_mesh.h"

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cefm {

// What the page draws: the welded mesh or its coarser copy, and the source face behind each
// triangle.
struct DisplayMesh {
  std::vector<Vec3> positions;
  std::vector<Tri> triangles;
  std::vector<int32_t> source_face;  // per triangle: the face of the input mesh it stands for
};

// `mesh` welded by position, then, with more than `max_faces` triangles, clustered as above
// until at most max_faces remain (or no coarser grid helps). `labellings` holds one or more
// labellings of mesh's faces (compact parts, render/render.h); a vertex where faces of two
// parts meet in any of them is never moved. Throws std::invalid_argument when a labelling's
// length differs from the face count.
DisplayMesh display_mesh(const TriMesh& mesh, const std::vector<std::vector<int32_t>>& labellings,
                         int64_t max_faces);
// The same for a mesh already welded by position (weld_vertices).
DisplayMesh display_mesh_of_welded(const TriMesh& welded,
                                   const std::vector<std::vector<int32_t>>& labellings,
                                   int64_t max_faces);

// Edges of `d` between triangles of different parts (`parts`: per triangle of d), ascending:
// {a, b, p, q}, vertices a < b, p the lowest part at the edge and q another one.
std::vector<std::array<int32_t, 4>> part_boundary_edges(const DisplayMesh& d,
                                                        const std::vector<int32_t>& parts);

// Standard base64 with padding (io/base64.h).
using io::to_base64;

// The page of one mesh: its labels from `seg_path` (empty: segment it), and, when
// compare_path is not empty, a second labelling beside them. cefm::Error as
// load_labelled_mesh.
struct MeshPage {
  std::string html;
  int64_t triangles = 0, shown = 0;  // the mesh's, and those drawn
  int32_t parts = 0;                 // of the first labelling
};
MeshPage mesh_page(const std::string& mesh_path, const std::string& seg_path,
                   const std::string& compare_path, int64_t max_faces);

// HTML text with & < > " escaped.
std::string html_escape(const std::string& s);

struct ViewArgs {
  std::string input;     // a mesh, or a `cefm batch` output folder
  std::string labels;    // .seg; empty: segment the mesh
  std::string compare;   // a second .seg shown beside the first; empty: none
  std::string output;    // .html
  int64_t max_faces = 400000;  // triangles drawn at most (the rest by clustering)
};

// Writes the page (or, for a folder, the index and one page per mesh beside it) atomically.
int run_view(const ViewArgs& a);

}  // namespace cefm

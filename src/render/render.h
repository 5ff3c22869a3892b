// A headless CPU picture of a segmented mesh: orthographic primary rays on Embree (one per
// pixel, or 2x2 per pixel), flat Lambert shading under a fixed light, each part in its colour,
// and thin dark lines where neighbouring pixels show different parts, the silhouette, or a
// jump in depth. Input: a mesh, one label per face (any integers; negative = no part) and one
// RGB colour per part; output: an RGBA8 image plus the face id and depth behind each sample
// (face -1 and depth +inf where the ray misses). Deterministic for any thread count.
#pragma once

#include "core/labels.h"
#include "core/tri_mesh.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace cefm {

// Fixed viewpoints as azimuth/elevation (degrees). Azimuth turns about +Y from +Z towards +X,
// elevation lifts the eye above the XZ plane: front (0, 0) looks along -Z, side (90, 0)
// along -X, top (0, 90) down -Y, iso (45, 35.26) at the bounding box's corner diagonal.
enum class View { kFront, kSide, kTop, kIso };
struct ViewAngles {
  double azimuth_deg = 45.0;
  double elevation_deg = 35.264389682754654;  // atan(1/sqrt(2)): the cube diagonal
};
ViewAngles view_angles(View view);
// "front" "side" "top" "iso"; throws std::invalid_argument for any other name.
View parse_view(const std::string& name);

// An orthographic camera. Sample (sx, sy) in a width x height grid (pixel centres at +0.5,
// y down) starts at centre + right*(sx - width/2)*pixel + up*(height/2 - sy)*pixel - forward*back
// and travels along `forward`.
struct Camera {
  Vec3 center = Vec3::Zero();   // the world point at the middle of the image
  Vec3 forward = -Vec3::UnitZ();
  Vec3 right = Vec3::UnitX();
  Vec3 up = Vec3::UnitY();
  double pixel = 1.0;           // world units per sample
  double back = 1.0;            // how far behind `center` rays start (outside the box)
  int width = 1, height = 1;    // samples

  Vec3 ray_origin(double sx, double sy) const;
  // Sample coordinates (x right, y down) of a world point.
  std::array<double, 2> project(const Vec3& p) const;
};

// Frames `box` in a width x height sample grid from the given angles: the box's eight corners
// projected on the image plane fill it, less `margin` (a fraction of the image) on every side,
// with the same scale in x and y. Throws std::invalid_argument for sizes < 1 or margin outside
// [0, 0.5). A box of zero extent gets a unit-sized frame.
Camera frame_camera(const BoundingBox& box, const ViewAngles& angles, int width, int height,
                    double margin);

// Fixed choices of the picture (not of any segmentation).
struct RenderOptions {
  int width = 512, height = 512;        // output pixels
  ViewAngles angles;                    // default: iso
  bool supersample = false;             // 2x2 samples per pixel, averaged
  std::array<uint8_t, 4> background{255, 255, 255, 255};  // RGBA; alpha 0 = transparent
  double margin = 0.04;                 // fraction of the image left free on each side
  // Light direction in the camera frame (x right, y up, z towards the viewer); normalised.
  std::array<double, 3> light{-0.35, 0.55, 0.76};
  double ambient = 0.3;                 // intensity = ambient + (1 - ambient) * max(0, n.l)
  std::array<uint8_t, 3> line_color{25, 25, 25};
  bool part_lines = true;               // lines between pixels of different parts
  bool silhouette = true;               // lines where the mesh meets the background
  // Lines where neighbouring samples' depths differ by more than this times the box diagonal
  // (folds of one part in front of itself); 0 turns them off.
  double depth_edge = 0.03;
  std::array<uint8_t, 3> unlabelled_color{150, 150, 150};  // faces with a negative label
};

struct RenderResult {
  int width = 0, height = 0;            // output pixels
  std::vector<uint8_t> rgba;            // width * height * 4, row-major, top row first
  int samples_per_side = 1;             // 2 with supersampling
  Camera camera;                        // the sample grid (width * s x height * s)
  std::vector<int32_t> face_ids;        // per sample: the face hit, -1 on a miss
  std::vector<float> depth;             // per sample: distance from the image plane, +inf on a miss
  std::vector<int32_t> part_ids;        // per sample: the part (compacted label), -1 miss/no part
  int32_t num_parts = 0;
};

// For compact part ids (0..K-1, -1 ignored): adj[p] lists, ascending, the parts that share a
// mesh edge with part p.
std::vector<std::vector<int32_t>> part_adjacency(const TriMesh& mesh,
                                                 const std::vector<int32_t>& parts,
                                                 int32_t num_parts);

// Greedy graph colouring: parts in order of decreasing face count (ties: lower id) each take
// the lowest colour index that no already coloured part within two steps of adjacency has
// (a neighbour, or a neighbour's neighbour). Adjacent parts always get different indices, and
// so do two parts meeting one same part (arms on a torso); low indices are used first.
// With `preferred` (one index per part, -1 = none), a part takes its preferred index unless
// an already coloured neighbour has it (to colour one segmentation like another).
std::vector<int32_t> color_parts(const std::vector<std::vector<int32_t>>& adjacency,
                                 const std::vector<int32_t>& part_faces,
                                 const std::vector<int32_t>& preferred = {});

// Faces per compact part.
std::vector<int32_t> part_face_counts(const std::vector<int32_t>& parts, int32_t num_parts);

// part_adjacency of the mesh welded by position (core/tri_mesh.h weld_vertices, as
// segmentation welds it): parts whose faces carry their own copies of shared vertices (flat
// shading, UV seams) still count as neighbours where their faces meet.
std::vector<std::vector<int32_t>> welded_part_adjacency(const TriMesh& mesh,
                                                        const std::vector<int32_t>& parts,
                                                        int32_t num_parts);

// Parts that sit near each other in a traced picture (trace_mesh): two parts are neighbours
// when samples of theirs lie at most `radius` samples apart along a row or a column (the
// samples between them, if any, missing the mesh or showing a third part). `parts` gives
// the compact part of every face of the traced mesh, so one trace serves several labellings.
// adj[p] lists, ascending, the neighbours of part p.
std::vector<std::vector<int32_t>> screen_part_adjacency(const RenderResult& traced,
                                                        const std::vector<int32_t>& parts,
                                                        int32_t num_parts, int radius);

// Both lists of neighbours of every part, ascending, without repeats.
std::vector<std::vector<int32_t>> join_adjacency(const std::vector<std::vector<int32_t>>& a,
                                                 const std::vector<std::vector<int32_t>>& b);

// The colour indices (io/palette.h) of every picture cefm draws. First color_parts; then,
// while there are no more parts than the palette's fixed colours (io::kFixedPartColors), every
// part keeps its own colour: a part whose colour an earlier part (by color_parts' order)
// already has takes the lowest index no part has. With more parts, colours repeat, but
// evenly: parts in color_parts' order take, among the indices no part within two steps has,
// the one fewest parts have so far (ties: the lowest), from the fixed colours and as many
// more as the neighbourhoods need. `preferred` as in color_parts.
std::vector<int32_t> assign_part_colors(const std::vector<std::vector<int32_t>>& adjacency,
                                        const std::vector<int32_t>& part_faces,
                                        const std::vector<int32_t>& preferred = {});

// Renders `mesh` with one label per face and `part_colors[k]` for compact part k (parts as
// compact_labels of core/labels.h numbers them: by first appearance, negative labels none).
// Throws std::invalid_argument when labels.size() differs from the face count, part_colors
// has fewer entries than parts, or the size is not positive, and std::runtime_error when
// Embree fails. The same as trace_mesh followed by shade_traced.
RenderResult render_mesh(const TriMesh& mesh, const std::vector<int32_t>& labels,
                         const std::vector<std::array<uint8_t, 3>>& part_colors,
                         const RenderOptions& options);

// The first half of render_mesh: the frame and, per sample, the face, depth and part behind
// it (rgba stays empty), so colours can be chosen from what the picture shows.
RenderResult trace_mesh(const TriMesh& mesh, const std::vector<int32_t>& labels,
                        const RenderOptions& options);

// The second half: shading, lines and pixels of a trace_mesh result of the same mesh and
// options. Throws std::invalid_argument when part_colors has fewer entries than parts.
void shade_traced(const TriMesh& mesh, const std::vector<std::array<uint8_t, 3>>& part_colors,
                  const RenderOptions& options, RenderResult& traced);

}  // namespace cefm

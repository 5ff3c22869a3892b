// `cefm render` and `cefm sheet`: the kernel's picture (disc of a sphere, face ids against
// Embree's own hits, part colours and lines), PNG round trips, determinism across runs and
// thread counts, and contact sheets of meshes and of PSB results.
#include "io/mesh_io.h"
#include "io/palette.h"
#include "io/png.h"
#include "render/render.h"
#include "testing/files.h"
#include "testing/shapes.h"
#include "app/cli.h"
#include "app/render.h"

#include <embree3/rtcore.h>
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "test_data.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using test_files::unwelded;
using test_files::write_labels;
using test_files::write_off;

fs::path scratch_dir(const std::string& name) { return test_files::scratch_dir("test_render", name); }

constexpr double kPi = 3.14159265358979323846;

std::vector<std::array<uint8_t, 3>> two_colors() { return {{200, 40, 40}, {40, 160, 60}}; }

int luminance(const uint8_t* p) { return (p[0] * 30 + p[1] * 59 + p[2] * 11) / 100; }

const uint8_t* pixel(const RenderResult& r, int x, int y) {
  return &r.rgba[4 * (static_cast<size_t>(y) * static_cast<size_t>(r.width) +
                      static_cast<size_t>(x))];
}




std::vector<int32_t> halves_by_x(const TriMesh& mesh, double split) {
  std::vector<int32_t> labels;
  for (const Tri& t : mesh.triangles()) {
    const double cx =
        (mesh.position(t[0]).x() + mesh.position(t[1]).x() + mesh.position(t[2]).x()) / 3.0;
    labels.push_back(cx < split ? 0 : 1);
  }
  return labels;
}

TEST(RenderCamera, ViewsLookAlongTheirAxes) {
  BoundingBox box;
  box.min = Vec3(-1, -2, -3);
  box.max = Vec3(1, 2, 3);
  const Camera front = frame_camera(box, view_angles(View::kFront), 100, 100, 0.0);
  EXPECT_NEAR((front.forward - Vec3(0, 0, -1)).norm(), 0.0, 1e-12);
  EXPECT_NEAR((front.up - Vec3(0, 1, 0)).norm(), 0.0, 1e-12);
  // The taller extent (y: 4 units) fills the 100 samples.
  EXPECT_NEAR(front.pixel, 4.0 / 100.0, 1e-12);
  const Camera side = frame_camera(box, view_angles(View::kSide), 100, 100, 0.0);
  EXPECT_NEAR((side.forward - Vec3(-1, 0, 0)).norm(), 0.0, 1e-12);
  const Camera top = frame_camera(box, view_angles(View::kTop), 100, 100, 0.0);
  EXPECT_NEAR((top.forward - Vec3(0, -1, 0)).norm(), 0.0, 1e-12);
  EXPECT_NEAR(top.pixel, 6.0 / 100.0, 1e-12);
  // A box corner projects inside the image, the box centre to its middle.
  const Camera iso = frame_camera(box, view_angles(View::kIso), 80, 60, 0.1);
  const auto c = iso.project(Vec3::Zero());
  EXPECT_NEAR(c[0], 40.0, 1e-9);
  EXPECT_NEAR(c[1], 30.0, 1e-9);
  for (int k = 0; k < 8; ++k) {
    const Vec3 p((k & 1) ? 1 : -1, (k & 2) ? 2 : -2, (k & 4) ? 3 : -3);
    const auto q = iso.project(p);
    EXPECT_GE(q[0], 8.0 - 1e-9);
    EXPECT_LE(q[0], 72.0 + 1e-9);
    EXPECT_GE(q[1], 6.0 - 1e-9);
    EXPECT_LE(q[1], 54.0 + 1e-9);
  }
  EXPECT_THROW(parse_view("diagonal"), std::invalid_argument);
}

TEST(Render, SphereIsACentredDiscOfTheProjectedRadius) {
  const TriMesh sphere = icosphere(4, 1.0, Vec3(0.3, -0.2, 0.5));
  RenderOptions o;
  o.width = 200;
  o.height = 200;
  o.angles = view_angles(View::kFront);
  const RenderResult r = render_mesh(sphere, std::vector<int32_t>(sphere.num_faces(), 0),
                                     two_colors(), o);
  ASSERT_EQ(r.face_ids.size(), 200u * 200u);
  const double radius_px = 1.0 / r.camera.pixel;  // the sphere's radius in pixels
  EXPECT_NEAR(radius_px, 100.0 * (1.0 - 2.0 * o.margin), 1e-9);
  double count = 0, sx = 0, sy = 0;
  for (int y = 0; y < 200; ++y) {
    for (int x = 0; x < 200; ++x) {
      if (r.face_ids[static_cast<size_t>(y * 200 + x)] < 0) continue;
      ++count;
      sx += x + 0.5;
      sy += y + 0.5;
    }
  }
  const double expected = kPi * radius_px * radius_px;
  EXPECT_NEAR(count / expected, 1.0, 0.02) << count << " vs " << expected;
  EXPECT_NEAR(sx / count, 100.0, 1.0);
  EXPECT_NEAR(sy / count, 100.0, 1.0);
  // Background stays white; the middle is lit, the silhouette dark.
  EXPECT_EQ(luminance(pixel(r, 2, 2)), 255);
  EXPECT_EQ(pixel(r, 2, 2)[3], 255);
  EXPECT_GT(luminance(pixel(r, 100, 100)), 60);
  int dark_on_rim = 0;
  for (int x = 0; x < 100; ++x) {
    if (r.face_ids[static_cast<size_t>(100 * 200 + x)] >= 0) {
      dark_on_rim = luminance(pixel(r, x, 100)) < 40 ? 1 : 0;
      break;
    }
  }
  EXPECT_EQ(dark_on_rim, 1);
}

TEST(Render, FaceIdsAreTheFacesEmbreeHits) {
  const TriMesh torus_mesh = torus(1.0, 0.35, 48, 24);
  RenderOptions o;
  o.width = 64;
  o.height = 48;
  o.angles = {30.0, 50.0};
  const RenderResult r = render_mesh(torus_mesh, std::vector<int32_t>(torus_mesh.num_faces(), 0),
                                     two_colors(), o);

  // The same rays through a scene of our own.
  RTCDevice device = rtcNewDevice(nullptr);
  ASSERT_NE(device, nullptr);
  RTCScene scene = rtcNewScene(device);
  RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
      static_cast<size_t>(torus_mesh.num_vertices())));
  for (int32_t i = 0; i < torus_mesh.num_vertices(); ++i) {
    for (int k = 0; k < 3; ++k) v[3 * i + k] = static_cast<float>(torus_mesh.position(i)[k]);
  }
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned),
      static_cast<size_t>(torus_mesh.num_faces())));
  for (int32_t f = 0; f < torus_mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) idx[3 * f + k] = static_cast<unsigned>(torus_mesh.triangle(f)[k]);
  }
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene);

  int hits = 0, same = 0, same_depth = 0;
  for (int y = 0; y < r.camera.height; ++y) {
    for (int x = 0; x < r.camera.width; ++x) {
      const Vec3 org = r.camera.ray_origin(x + 0.5, y + 0.5);
      RTCRayHit rh{};
      rh.ray.org_x = static_cast<float>(org.x());
      rh.ray.org_y = static_cast<float>(org.y());
      rh.ray.org_z = static_cast<float>(org.z());
      rh.ray.dir_x = static_cast<float>(r.camera.forward.x());
      rh.ray.dir_y = static_cast<float>(r.camera.forward.y());
      rh.ray.dir_z = static_cast<float>(r.camera.forward.z());
      rh.ray.tnear = 0.0f;
      rh.ray.tfar = 1e30f;
      rh.ray.mask = 0xFFFFFFFFu;
      rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
      RTCIntersectContext context;
      rtcInitIntersectContext(&context);
      rtcIntersect1(scene, &context, &rh);
      const size_t i = static_cast<size_t>(y * r.camera.width + x);
      const int32_t expected =
          rh.hit.geomID == RTC_INVALID_GEOMETRY_ID ? -1 : static_cast<int32_t>(rh.hit.primID);
      if (expected >= 0) ++hits;
      if (expected == r.face_ids[i]) {
        ++same;
      } else if (expected >= 0 && r.face_ids[i] >= 0 &&
                 std::fabs(rh.ray.tfar - r.depth[i]) < 1e-4f) {
        ++same_depth;  // a ray through a shared edge: either face is the closest hit
      }
      if (expected >= 0 && r.face_ids[i] >= 0) {
        EXPECT_NEAR(rh.ray.tfar, r.depth[i], 1e-4);
        // The face seen is front-facing (the torus is closed, normals outward).
        const Tri& t = torus_mesh.triangle(r.face_ids[i]);
        const Vec3& a = torus_mesh.position(t[0]);
        const Vec3 n = (torus_mesh.position(t[1]) - a).cross(torus_mesh.position(t[2]) - a);
        EXPECT_LT(n.dot(r.camera.forward), 0.0);
      }
    }
  }
  rtcReleaseScene(scene);
  rtcReleaseDevice(device);
  const int total = r.camera.width * r.camera.height;
  EXPECT_GT(hits, total / 5);
  EXPECT_EQ(same + same_depth, total);
  EXPECT_GE(same, total - 3);
}

TEST(Render, TwoHalvesGetDifferentColoursAndADarkBoundary) {
  const TriMesh b = box(1.0, 1.0, 1.0, 8);
  const std::vector<int32_t> labels = halves_by_x(b, 0.5);
  const auto palette = part_palette(b, labels);
  ASSERT_EQ(palette.size(), 2u);
  EXPECT_NE(palette[0], palette[1]);
  RenderOptions o;
  o.width = 128;
  o.height = 128;
  o.angles = view_angles(View::kFront);
  const RenderResult r = render_labelled(b, labels, o);
  EXPECT_EQ(r.num_parts, 2);
  // The z = 1 face fills the frame; x = 0.5 is the middle column.
  const uint8_t* left = pixel(r, 32, 64);
  const uint8_t* right = pixel(r, 96, 64);
  int diff = 0;
  for (int k = 0; k < 3; ++k) diff += std::abs(left[k] - right[k]);
  EXPECT_GT(diff, 120);
  EXPECT_GT(luminance(left), 50);
  EXPECT_GT(luminance(right), 50);
  for (int y = 16; y < 112; y += 8) {
    int darkest = 255;
    for (int x = 61; x <= 66; ++x) darkest = std::min(darkest, luminance(pixel(r, x, y)));
    EXPECT_LT(darkest, 40) << "row " << y;
    // Away from the boundary, no line.
    EXPECT_GT(luminance(pixel(r, 40, y)), 50);
  }
  // The part ids behind the pixels follow the split.
  EXPECT_EQ(r.part_ids[static_cast<size_t>(64 * 128 + 32)], 0);
  EXPECT_EQ(r.part_ids[static_cast<size_t>(64 * 128 + 96)], 1);
}

TEST(Render, ASegmentationCanBeColouredLikeAnother) {
  const TriMesh b = box(3.0, 1.0, 1.0, 6);
  const std::vector<int32_t> halves = halves_by_x(b, 1.5);
  std::vector<int32_t> thirds;
  for (const Tri& t : b.triangles()) {
    const double cx = (b.position(t[0]).x() + b.position(t[1]).x() + b.position(t[2]).x()) / 3.0;
    thirds.push_back(cx < 1.0 ? 10 : (cx < 2.0 ? 20 : 30));
  }
  int32_t nh = 0, nt = 0;
  const std::vector<int32_t> h = compact_labels(halves, &nh);
  const std::vector<int32_t> t = compact_labels(thirds, &nt);
  const auto ref = part_palette(b, thirds);
  const auto like = part_palette_like(b, halves, thirds);
  ASSERT_EQ(like.size(), 2u);
  // Find a face deep in the left third and one in the right third.
  size_t left = 0, right = 0;
  for (size_t f = 0; f < thirds.size(); ++f) {
    if (thirds[f] == 10) left = f;
    if (thirds[f] == 30) right = f;
  }
  EXPECT_EQ(like[static_cast<size_t>(h[left])], ref[static_cast<size_t>(t[left])]);
  EXPECT_EQ(like[static_cast<size_t>(h[right])], ref[static_cast<size_t>(t[right])]);
  EXPECT_NE(like[0], like[1]);
}

TEST(Render, ColouringSeparatesNeighboursAndTheirNeighbours) {
  // A star: centre 0 with leaves 1..4, and a path 4-5.
  const std::vector<std::vector<int32_t>> adj = {{1, 2, 3, 4}, {0}, {0}, {0}, {0, 5}, {4}};
  const std::vector<int32_t> faces = {100, 10, 10, 10, 10, 5};
  const std::vector<int32_t> c = color_parts(adj, faces);
  ASSERT_EQ(c.size(), 6u);
  EXPECT_EQ(c[0], 0);  // the largest part takes the first colour
  for (int i = 1; i <= 4; ++i) {
    EXPECT_NE(c[static_cast<size_t>(i)], c[0]);
    for (int j = i + 1; j <= 4; ++j) EXPECT_NE(c[static_cast<size_t>(i)], c[static_cast<size_t>(j)]);
  }
  EXPECT_NE(c[5], c[4]);
  EXPECT_NE(c[5], c[0]);
  // A preferred colour is kept unless a coloured neighbour has it.
  const std::vector<int32_t> pc = color_parts(adj, faces, {7, 7, 3, -1, -1, 3});
  EXPECT_EQ(pc[0], 7);
  EXPECT_NE(pc[1], 7);
  EXPECT_EQ(pc[2], 3);
  EXPECT_NE(pc[3], 7);
  EXPECT_EQ(pc[5], 3);

  int32_t parts = 0;
  const std::vector<int32_t> compact = compact_labels({7, 7, -1, 3, 9, 3}, &parts);
  EXPECT_EQ(parts, 3);
  EXPECT_EQ(compact, (std::vector<int32_t>{0, 0, -1, 1, 2, 1}));
}


// Distinct colours among the parts a picture shows.
size_t colours_shown(const RenderResult& r, const std::vector<std::array<uint8_t, 3>>& palette) {
  std::vector<std::array<uint8_t, 3>> seen;
  for (int32_t p : r.part_ids) {
    if (p < 0) continue;
    const auto& c = palette[static_cast<size_t>(p)];
    if (std::find(seen.begin(), seen.end(), c) == seen.end()) seen.push_back(c);
  }
  return seen.size();
}

TEST(RenderColours, PartsOfAnUnweldedMeshMeetAndDiffer) {
  // Quarters of a box whose faces share no vertex: only welding shows where they meet.
  const TriMesh b = unwelded(box(2.0, 2.0, 1.0, 8));
  std::vector<int32_t> labels;
  for (const Tri& t : b.triangles()) {
    const Vec3 c = (b.position(t[0]) + b.position(t[1]) + b.position(t[2])) / 3.0;
    labels.push_back((c.x() < 1.0 ? 0 : 1) + (c.y() < 1.0 ? 0 : 2));
  }
  int32_t n = 0;
  const std::vector<int32_t> parts = compact_labels(labels, &n);
  ASSERT_EQ(n, 4);
  // Unwelded, no part touches another; welded, each quarter meets the two beside it (the
  // one across touches it at a point only).
  for (const auto& list : part_adjacency(b, parts, n)) EXPECT_TRUE(list.empty());
  const auto welded = welded_part_adjacency(b, parts, n);
  for (int32_t p = 0; p < n; ++p) EXPECT_EQ(welded[static_cast<size_t>(p)].size(), 2u) << p;
  const auto palette = part_palette(b, labels);
  ASSERT_EQ(palette.size(), 4u);
  for (size_t i = 0; i < 4; ++i) {
    for (size_t j = i + 1; j < 4; ++j) EXPECT_NE(palette[i], palette[j]) << i << " " << j;
  }
  RenderOptions o;
  o.width = 96;
  o.height = 96;
  o.angles = view_angles(View::kFront);
  const RenderResult r = render_labelled(b, labels, o);
  EXPECT_EQ(colours_shown(r, part_palette(b, labels, &r)), 4u);
  // The boundary between the quarters is drawn: a dark pixel on the middle column.
  int darkest = 255;
  for (int x = 44; x <= 51; ++x) darkest = std::min(darkest, luminance(pixel(r, x, 20)));
  EXPECT_LT(darkest, 40);
}

TEST(RenderColours, SeparatePiecesGetTheirOwnColours) {
  // Ten spheres in a row that touch nothing: each its own colour (fewer than the palette's
  // fixed colours).
  std::vector<TriMesh> pieces;
  for (int i = 0; i < 10; ++i) {
    pieces.push_back(transformed(icosphere(1, 0.4), Eigen::Matrix3d::Identity(), 1.0,
                                 Vec3(static_cast<double>(i), 0.0, 0.0)));
  }
  const TriMesh row = concatenate(pieces);
  std::vector<int32_t> labels;
  for (int i = 0; i < 10; ++i) labels.insert(labels.end(), pieces[0].num_faces(), i);
  const auto palette = part_palette(row, labels);
  ASSERT_EQ(palette.size(), 10u);
  for (size_t i = 0; i < palette.size(); ++i) {
    for (size_t j = i + 1; j < palette.size(); ++j) EXPECT_NE(palette[i], palette[j]);
    // The palette's colours, so the labelled GLB and the pictures agree on what they use.
    bool in_palette = false;
    for (int32_t k = 0; k < io::kFixedPartColors; ++k) {
      in_palette = in_palette || palette[i] == io::part_color(k);
    }
    EXPECT_TRUE(in_palette) << i;
  }
}

TEST(RenderColours, ManyPiecesDifferFromTheirNeighboursOnScreen) {
  // 60 small spheres on a 10 x 6 grid, none touching: more parts than fixed colours, so
  // colours repeat, but never between two spheres next to each other in the picture.
  std::vector<TriMesh> pieces;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 10; ++i) {
      pieces.push_back(transformed(icosphere(1, 0.45), Eigen::Matrix3d::Identity(), 1.0,
                                   Vec3(static_cast<double>(i), static_cast<double>(j), 0.0)));
    }
  }
  const TriMesh grid_of = concatenate(pieces);
  std::vector<int32_t> labels;
  for (int i = 0; i < 60; ++i) labels.insert(labels.end(), pieces[0].num_faces(), i);
  RenderOptions o;
  o.width = 200;
  o.height = 120;
  o.angles = view_angles(View::kFront);
  const RenderResult r = render_labelled(grid_of, labels, o);
  const auto palette = part_palette(grid_of, labels, &r);
  ASSERT_EQ(palette.size(), 60u);
  EXPECT_GE(colours_shown(r, palette), static_cast<size_t>(io::kFixedPartColors));
  // Grid neighbours (right and above) differ.
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 10; ++i) {
      const size_t p = static_cast<size_t>(j * 10 + i);
      if (i + 1 < 10) {
        EXPECT_NE(palette[p], palette[p + 1]) << p;
      }
      if (j + 1 < 6) {
        EXPECT_NE(palette[p], palette[p + 10]) << p;
      }
    }
  }
  // Without the picture the parts have nothing to go by: still, the first 20 differ.
  const auto blind = part_palette(grid_of, labels);
  for (size_t i = 0; i < 20; ++i) {
    for (size_t k = i + 1; k < 20; ++k) EXPECT_NE(blind[i], blind[k]);
  }
}

TEST(RenderPng, DecodesToTheRequestedSizeAndIsDeterministic) {
  const TriMesh b = box(1.0, 2.0, 0.5, 4);
  const std::vector<int32_t> labels = halves_by_x(b, 0.5);
  RenderOptions o;
  o.width = 96;
  o.height = 64;
  o.supersample = true;
  o.background = {255, 255, 255, 0};
  const RenderResult r = render_labelled(b, labels, o);
  EXPECT_EQ(r.camera.width, 192);
  EXPECT_EQ(r.camera.height, 128);
  const std::string bytes = io::encode_png(r.width, r.height, r.rgba);
  const auto decoded = io::decode_png(bytes, "render.png");
  ASSERT_TRUE(decoded.ok()) << decoded.error().message();
  EXPECT_EQ(decoded.value().width, 96);
  EXPECT_EQ(decoded.value().height, 64);
  EXPECT_EQ(decoded.value().rgba, r.rgba);
  EXPECT_EQ(r.rgba[3], 0);  // transparent corner

  EXPECT_EQ(io::encode_png(r.width, r.height, render_labelled(b, labels, o).rgba), bytes);
  std::string one, two;
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 1);
    one = io::encode_png(96, 64, render_labelled(b, labels, o).rgba);
  }
  {
    tbb::global_control c(tbb::global_control::max_allowed_parallelism, 2);
    two = io::encode_png(96, 64, render_labelled(b, labels, o).rgba);
  }
  EXPECT_EQ(one, bytes);
  EXPECT_EQ(two, bytes);
  EXPECT_FALSE(io::decode_png("not a png", "x.png").ok());
}

TEST(RenderCmd, WritesAPngAndRejectsLabelsOfTheWrongLength) {
  const fs::path dir = scratch_dir("cmd");
  const TriMesh b = box(1.0, 1.0, 1.0, 2);
  write_off(dir / "box.off", b);
  write_labels(dir / "box.seg", halves_by_x(b, 0.5));
  write_labels(dir / "short.seg", {0, 1, 0});
  RenderArgs a;
  a.mesh = (dir / "box.off").string();
  a.labels = (dir / "box.seg").string();
  a.output = (dir / "box.png").string();
  a.size = "80x40";
  a.view = "top";
  EXPECT_EQ(run_render(a), kExitOk);
  const auto bytes = io::read_file(a.output);
  ASSERT_TRUE(bytes.ok());
  const auto img = io::decode_png(bytes.value(), a.output);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.value().width, 80);
  EXPECT_EQ(img.value().height, 40);

  a.labels = (dir / "short.seg").string();
  try {
    run_render(a);
    ADD_FAILURE() << "a short .seg was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(exit_code(e.kind()), kExitInvalidInput);
    EXPECT_NE(std::string(e.what()).find("short.seg"), std::string::npos);
  }
  a.labels = (dir / "box.seg").string();
  a.size = "80by40";
  try {
    run_render(a);
    ADD_FAILURE() << "a bad --size was accepted";
  } catch (const Error& e) {
    EXPECT_EQ(exit_code(e.kind()), kExitUsage);
  }
  fs::remove_all(dir);
}

TEST(RenderSheet, TilesThreeMeshesAndMarksABadOne) {
  const fs::path dir = scratch_dir("sheet");
  fs::create_directories(dir / "meshes");
  fs::create_directories(dir / "labels");
  const TriMesh sphere = icosphere(2);
  const TriMesh b = box(1.0, 1.0, 1.0, 2);
  const TriMesh t = torus(1.0, 0.3, 24, 12);
  write_off(dir / "meshes" / "a_sphere.off", sphere);
  write_off(dir / "meshes" / "b_box.off", b);
  write_off(dir / "meshes" / "c_torus.off", t);
  write_labels(dir / "labels" / "a_sphere.seg", std::vector<int32_t>(sphere.num_faces(), 0));
  write_labels(dir / "labels" / "b_box.seg", halves_by_x(b, 0.5));
  write_labels(dir / "labels" / "c_torus.seg", halves_by_x(t, 0.0));

  SheetArgs a;
  a.inputs = {(dir / "meshes").string()};
  a.labels_dir = (dir / "labels").string();
  a.cell = "128x112";
  a.columns = 3;
  a.output = (dir / "sheet.png").string();
  EXPECT_EQ(run_sheet(a), kExitOk);
  const auto bytes = io::read_file(a.output);
  ASSERT_TRUE(bytes.ok());
  const auto img = io::decode_png(bytes.value(), a.output);
  ASSERT_TRUE(img.ok());
  EXPECT_EQ(img.value().width, 3 * 128);
  EXPECT_EQ(img.value().height, 112);
  // Each cell has a caption: dark pixels in its bottom band.
  for (int cell = 0; cell < 3; ++cell) {
    int dark = 0;
    for (int y = 112 - 14; y < 112; ++y) {
      for (int x = cell * 128; x < cell * 128 + 127; ++x) {
        if (luminance(&img.value().rgba[4 * static_cast<size_t>(y * 384 + x)]) < 80) ++dark;
      }
    }
    EXPECT_GT(dark, 20) << "cell " << cell;
  }

  // A broken mesh becomes a failed cell; the sheet is still written; default columns 2x2.
  {
    std::ofstream bad(dir / "meshes" / "d_bad.off");
    bad << "OFF\n3 1 0\n0 0 0\n1 0 0\n";
  }
  a.columns = 0;
  fs::remove(a.output);
  const Sheet sheet = build_sheet(a);
  EXPECT_EQ(sheet.cells, 4);
  EXPECT_EQ(sheet.failed, 1);
  ASSERT_EQ(sheet.warnings.size(), 1u);
  EXPECT_NE(sheet.warnings[0].find("d_bad.off"), std::string::npos);
  EXPECT_EQ(sheet.width, 256);
  EXPECT_EQ(sheet.height, 224);
  EXPECT_EQ(run_sheet(a), kExitSomeFailed);
  EXPECT_TRUE(fs::exists(a.output));
  fs::remove_all(dir);
}

TEST(RenderSheet, PsbResultsBesideHumanSegmentations) {
  const fs::path psb = fs::path(CEFM_DATA_DIR) / "psb";
  CEFM_REQUIRE_DATA("psb/off/1.off");
  CEFM_REQUIRE_DATA("psb/seg/1/1_0.seg");
  const fs::path dir = scratch_dir("psb");
  // "Results" that are some human segmentations, so nothing needs segmenting here.
  fs::copy_file(psb / "seg" / "1" / "1_1.seg", dir / "1.seg");
  fs::copy_file(psb / "seg" / "1" / "1_0.seg", dir / "1_not_an_id.seg");
  SheetArgs a;
  a.psb_results = dir.string();
  a.benchmark = psb.string();
  a.cell = "160x160";
  const Sheet sheet = build_sheet(a);
  EXPECT_EQ(sheet.cells, 2);  // cefm's result and a human one, for model 1
  EXPECT_EQ(sheet.failed, 0);
  EXPECT_EQ(sheet.width, 2 * 160);
  EXPECT_EQ(sheet.height, 160);
  a.benchmark.clear();
  EXPECT_THROW(build_sheet(a), Error);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace cefm

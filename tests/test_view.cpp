// `cefm view`: the mesh it draws (welded; simplified inside parts with every part boundary
// kept), base64, and the page: self-contained, its parts in the render palette, and bad
// labels refused without a file. The page in a browser: tests/browser/test_view.js.
#include "app/cli.h"
#include "app/render.h"
#include "app/view.h"
#include "core/labels.h"
#include "io/mesh_io.h"
#include "render/render.h"
#include "testing/files.h"
#include "testing/shapes.h"
#include "test_data.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

namespace cefm {
namespace {

namespace fs = std::filesystem;
using test_files::read_text;
using test_files::unwelded;
using test_files::write_labels;
using test_files::write_off;

fs::path scratch_dir(const std::string& name) { return test_files::scratch_dir("test_view", name); }


// Parts of a sphere by octant of the face centre.
std::vector<int32_t> octants(const TriMesh& mesh) {
  std::vector<int32_t> labels;
  for (const Tri& t : mesh.triangles()) {
    const Vec3 c = mesh.position(t[0]) + mesh.position(t[1]) + mesh.position(t[2]);
    labels.push_back((c.x() < 0 ? 0 : 1) + (c.y() < 0 ? 0 : 2) + (c.z() < 0 ? 0 : 4));
  }
  return labels;
}

using Segment = std::pair<std::array<double, 3>, std::array<double, 3>>;

// The boundary edges of a display mesh as position pairs (lower first).
std::set<Segment> boundary_segments(const DisplayMesh& d, const std::vector<int32_t>& parts) {
  std::vector<int32_t> per(d.triangles.size());
  for (size_t f = 0; f < per.size(); ++f) per[f] = parts[static_cast<size_t>(d.source_face[f])];
  std::set<Segment> out;
  for (const auto& e : part_boundary_edges(d, per)) {
    const Vec3& a = d.positions[static_cast<size_t>(e[0])];
    const Vec3& b = d.positions[static_cast<size_t>(e[1])];
    std::array<double, 3> pa{a.x(), a.y(), a.z()}, pb{b.x(), b.y(), b.z()};
    out.insert(pa < pb ? Segment{pa, pb} : Segment{pb, pa});
    EXPECT_NE(e[2], e[3]);
  }
  return out;
}

TEST(ViewMesh, WeldsThenSimplifiesInsidePartsKeepingTheirBoundaries) {
  const TriMesh sphere = icosphere(6);  // 81920 faces
  const TriMesh loose = unwelded(sphere);
  int32_t n = 0;
  const std::vector<int32_t> parts = compact_labels(octants(loose), &n);
  ASSERT_EQ(n, 8);
  const DisplayMesh full = display_mesh(loose, {parts}, 1000000);
  EXPECT_EQ(full.positions.size(), static_cast<size_t>(sphere.num_vertices()));
  EXPECT_EQ(full.triangles.size(), static_cast<size_t>(loose.num_faces()));
  const std::set<Segment> lines = boundary_segments(full, parts);
  EXPECT_GT(lines.size(), 100u);

  const DisplayMesh small = display_mesh(loose, {parts}, 20000);
  EXPECT_LE(small.triangles.size(), 20000u);
  EXPECT_GT(small.triangles.size(), 5000u);  // the finest grid that fits, not the coarsest
  ASSERT_EQ(small.source_face.size(), small.triangles.size());
  // Every boundary edge is still there, at the same place, and no new one appeared.
  EXPECT_EQ(boundary_segments(small, parts), lines);
  // Each part keeps faces.
  std::vector<int> kept(8, 0);
  for (int32_t f : small.source_face) ++kept[static_cast<size_t>(parts[static_cast<size_t>(f)])];
  for (int p = 0; p < 8; ++p) EXPECT_GT(kept[static_cast<size_t>(p)], 100) << p;

  EXPECT_THROW(display_mesh(loose, {std::vector<int32_t>(3, 0)}, 1000), std::invalid_argument);
}

TEST(ViewMesh, Base64) {
  EXPECT_EQ(to_base64(""), "");
  EXPECT_EQ(to_base64("f"), "Zg==");
  EXPECT_EQ(to_base64("fo"), "Zm8=");
  EXPECT_EQ(to_base64("foo"), "Zm9v");
  EXPECT_EQ(to_base64("foobar"), "Zm9vYmFy");
  EXPECT_EQ(to_base64(std::string("\xff\x00\x10", 3)), "/wAQ");
}





TEST(ViewPage, OneFileWithThreeJsTheMeshAndTheRenderPalette) {
  const fs::path dir = scratch_dir("page");
  const TriMesh loose = unwelded(icosphere(3));
  const std::vector<int32_t> labels = octants(loose);
  write_off(dir / "ball.off", loose);
  write_labels(dir / "ball.seg", labels);
  ViewArgs a;
  a.input = (dir / "ball.off").string();
  a.labels = (dir / "ball.seg").string();
  a.output = (dir / "ball.html").string();
  ASSERT_EQ(run_view(a), kExitOk);
  const std::string html = read_text(a.output);
  // three.js is inside, and nothing is fetched.
  EXPECT_NE(html.find("REVISION = '169'"), std::string::npos);
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);
  EXPECT_EQ(html.find("<script src"), std::string::npos);
  EXPECT_EQ(html.find("import("), std::string::npos);
  // The data: one panel whose parts have part_palette's colours, the welded mesh.
  const std::string open = "<script type=\"application/json\" id=\"cefm-data\">";
  const size_t begin = html.find(open);
  ASSERT_NE(begin, std::string::npos);
  const size_t end = html.find("</script>", begin);
  const nlohmann::json data =
      nlohmann::json::parse(html.substr(begin + open.size(), end - begin - open.size()));
  ASSERT_EQ(data["panels"].size(), 1u);
  const auto& parts = data["panels"][0]["parts"];
  ASSERT_EQ(parts.size(), 8u);
  const RenderResult traced = trace_mesh(loose, labels, RenderOptions{});
  const auto palette = part_palette(loose, labels, &traced);
  std::set<std::vector<int>> colours;
  int64_t faces = 0;
  for (size_t k = 0; k < parts.size(); ++k) {
    const std::vector<int> c = parts[k]["color"].get<std::vector<int>>();
    EXPECT_EQ(c, (std::vector<int>{palette[k][0], palette[k][1], palette[k][2]}));
    colours.insert(c);
    faces += parts[k]["faces"].get<int64_t>();
    EXPECT_GT(parts[k]["area"].get<double>(), 0.0);
  }
  EXPECT_EQ(colours.size(), 8u);
  EXPECT_EQ(faces, loose.num_faces());
  EXPECT_EQ(data["mesh"]["vertices"].get<size_t>(), static_cast<size_t>(icosphere(3).num_vertices()));
  EXPECT_EQ(data["mesh"]["triangles"].get<int64_t>(), loose.num_faces());

  // --compare: a second panel.
  write_labels(dir / "other.seg", std::vector<int32_t>(labels.size(), 5));
  a.compare = (dir / "other.seg").string();
  a.output = (dir / "both.html").string();
  ASSERT_EQ(run_view(a), kExitOk);
  EXPECT_NE(read_text(a.output).find("\"name\":\"other.seg\""), std::string::npos);
}

TEST(ViewPage, LabelsOfTheWrongLengthExit3AndWriteNothing) {
  const fs::path dir = scratch_dir("bad");
  const TriMesh b = box(1.0, 1.0, 1.0, 2);
  write_off(dir / "box.off", b);
  write_labels(dir / "short.seg", {0, 1, 0});
  for (const char* option : {"--labels", "--compare"}) {
    const std::string out = (dir / "box.html").string();
    const std::string mesh = (dir / "box.off").string();
    const std::string seg = (dir / "short.seg").string();
    std::vector<std::string> args = {"cefm", "view", mesh, option, seg, "-o", out};
    if (std::string(option) == "--compare") {
      write_labels(dir / "ok.seg", std::vector<int32_t>(static_cast<size_t>(b.num_faces()), 0));
      args.insert(args.begin() + 3, {"--labels", (dir / "ok.seg").string()});
    }
    std::vector<char*> argv;
    for (std::string& s : args) argv.push_back(s.data());
    EXPECT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), kExitInvalidInput) << option;
    EXPECT_FALSE(fs::exists(out)) << option;
  }
  // A folder that holds no results: exit 3 too.
  std::vector<std::string> args = {"cefm", "view", dir.string(), "-o", (dir / "i.html").string()};
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  EXPECT_EQ(run_cli(static_cast<int>(argv.size()), argv.data()), kExitInvalidInput);
  EXPECT_FALSE(fs::exists(dir / "i.html"));
}

int cli(std::vector<std::string> args) {
  args.insert(args.begin(), "cefm");
  std::vector<char*> argv;
  for (std::string& s : args) argv.push_back(s.data());
  return run_cli(static_cast<int>(argv.size()), argv.data());
}

TEST(PsbReport, TablesChartsThumbnailsAndAPagePerModel) {
  CEFM_REQUIRE_DATA("psb/off/21.off");
  const fs::path dir = scratch_dir("psb");
  const std::string bench = test::data_path("psb").string();
  const std::string report = (dir / "report.html").string();
  ASSERT_EQ(cli({"psb", bench, "-o", (dir / "results").string(), "--ids", "21,22", "--html",
                 report}),
            kExitOk);
  const std::string html = read_text(report);
  auto count = [&](const std::string& what) {
    size_t n = 0;
    for (size_t at = html.find(what); at != std::string::npos; at = html.find(what, at + 1)) ++n;
    return n;
  };
  EXPECT_EQ(count("<svg "), 5u);                       // CD, HD, 1-RI, GCE, LCE
  EXPECT_EQ(count("<rect class=\"cefm\""), 5u);      // one category
  EXPECT_EQ(count("<line class=\"human\""), 5u);     // its human level in each
  EXPECT_EQ(count("data:image/png;base64,"), 4u);      // cefm and human, two models
  EXPECT_EQ(count("<a href=\"report_models/"), 2u);
  EXPECT_TRUE(fs::exists(dir / "report_models" / "21.html"));
  EXPECT_TRUE(fs::exists(dir / "report_models" / "22.html"));
  EXPECT_EQ(html.find("src=\"http"), std::string::npos);

  // Another method's levels from its summary.json: red marks.
  const std::string with = (dir / "with.html").string();
  ASSERT_EQ(cli({"psb", bench, "-o", (dir / "results").string(), "--ids", "21,22", "--reuse",
                 "--html", with, "--html-reference",
                 "other=" + (dir / "results" / "summary.json").string()}),
            kExitOk);
  EXPECT_NE(read_text(with).find("<line class=\"reference\""), std::string::npos);
  // Bad uses: exit 2 (usage) or 3 (a reference that is not a summary), no report.
  std::ofstream(dir / "junk.json") << "{\"x\": 1}";
  const std::string bad = (dir / "bad.html").string();
  EXPECT_EQ(cli({"psb", bench, "--human", "--ids", "21", "--html", bad}), kExitUsage);
  EXPECT_EQ(cli({"psb", bench, "-o", (dir / "results").string(), "--ids", "21", "--reuse",
                 "--html", bad, "--html-reference", "nameonly"}),
            kExitUsage);
  EXPECT_EQ(cli({"psb", bench, "-o", (dir / "results").string(), "--ids", "21", "--reuse",
                 "--html", bad, "--html-reference", "x=" + (dir / "junk.json").string()}),
            kExitInvalidInput);
  EXPECT_FALSE(fs::exists(bad));
}

}  // namespace
}  // namespace cefm

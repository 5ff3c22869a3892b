// glTF buffer and image URIs from untrusted assets: every way out of the asset's folder
// (absolute paths, `..`, percent-encoded `..`, symbolic links, schemes, the current folder
// tinygltf also searches) is refused naming the URI, the opt-in reads external files, legal
// relative paths still work, data URIs are checked, and a labelled GLB never carries bytes of
// a file outside the asset's folder. Through the library, tinygltf's file callbacks and the
// command line (exit 3 without --allow-external-uris, 0 with it, on every subcommand that
// reads meshes).
#include <cefm/cefm.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "io/base64.h"
#include "io/gltf.h"
#include "io/gltf_uri.h"
#include "testing/files.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using test_files::data_uri;
using test_files::triangle_buffer;

// The document as GLB bytes, with no BIN chunk (every buffer has a URI).
std::string as_glb(const json& j) { return test_files::glb_of_json(j.dump()); }

const fs::path kCefm = fs::path(CEFM_BINARY_DIR) / "cefm";
// Bytes that occur only in files outside the asset's folder.
const std::string kOutsideMarker = "CEFM-OUTSIDE-THE-ASSET-FOLDER";
const std::string kInsideMarker = "CEFM-INSIDE-THE-ASSET-FOLDER";



// A one-triangle document whose buffer 0 is `buffer_uri`, with an image of `image_uri` when
// that is not empty.
json triangle_doc(const std::string& buffer_uri, const std::string& image_uri = "",
                  size_t byte_length = 44) {
  json j = {{"asset", {{"version", "2.0"}}},
            {"scene", 0},
            {"scenes", {{{"nodes", {0}}}}},
            {"nodes", {{{"mesh", 0}}}},
            {"meshes", {{{"primitives", {{{"attributes", {{"POSITION", 0}}}, {"indices", 1}}}}}}},
            {"accessors",
             {{{"bufferView", 0},
               {"componentType", 5126},
               {"count", 3},
               {"type", "VEC3"},
               {"min", {0, 0, 0}},
               {"max", {1, 1, 0}}},
              {{"bufferView", 1}, {"componentType", 5123}, {"count", 3}, {"type", "SCALAR"}}}},
            {"bufferViews",
             {{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 36}},
              {{"buffer", 0}, {"byteOffset", 36}, {"byteLength", 6}}}},
            {"buffers", {{{"byteLength", byte_length}, {"uri", buffer_uri}}}}};
  if (!image_uri.empty()) {
    j["images"] = {{{"uri", image_uri}}};
    j["textures"] = {{{"source", 0}}};
  }
  return j;
}



void write_bytes(const fs::path& p, const std::string& bytes) {
  fs::create_directories(p.parent_path());
  std::ofstream(p, std::ios::binary) << bytes;
}

// A tiny PNG-signed image holding `marker`, enough for the writer to keep it as image/png.
std::string image_with(const std::string& marker) {
  return std::string("\x89PNG\r\n\x1a\n", 8) + marker;
}

// A temporary tree:
//   root/asset/            the asset's folder (documents are written here)
//   root/asset/sub/tri.bin, root/asset/with space.bin, root/asset/tri.bin, inside.png
//   root/asset/link.bin -> ../outside/secret.bin, root/asset/linkdir -> ../outside
//   root/outside/secret.bin (a valid buffer followed by the outside marker), secret.png
class UriTree : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "cefm-uris-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    root_ = fs::path(tmpl);
    asset_ = root_ / "asset";
    outside_ = root_ / "outside";
    const std::string tri = triangle_buffer();
    write_bytes(asset_ / "tri.bin", tri);
    write_bytes(asset_ / "sub" / "tri.bin", tri);
    write_bytes(asset_ / "with space.bin", tri);
    write_bytes(asset_ / "inside.png", image_with(kInsideMarker));
    write_bytes(outside_ / "secret.bin", tri);
    write_bytes(outside_ / "secret.png", image_with(kOutsideMarker));
    write_bytes(outside_ / "tri.bin", tri);
    fs::create_symlink("../outside/secret.bin", asset_ / "link.bin");
    fs::create_directory_symlink("../outside", asset_ / "linkdir");
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(root_, ec);
  }

  // Writes `j` as asset/<stem>.gltf and returns its path.
  std::string gltf(const json& j, const std::string& stem = "doc") {
    const fs::path p = asset_ / (stem + ".gltf");
    write_bytes(p, j.dump());
    return p.string();
  }
  std::string glb(const json& j, const std::string& stem = "doc") {
    const fs::path p = asset_ / (stem + ".glb");
    write_bytes(p, as_glb(j));
    return p.string();
  }

  fs::path root_, asset_, outside_;
};

// read_mesh throws kInvalidInput whose message holds every fragment.
void expect_refused(const std::string& path, const std::vector<std::string>& fragments,
                    const ReadOptions& options = {}) {
  try {
    const Mesh m = read_mesh(path, options);
    ADD_FAILURE() << path << " was read (" << m.num_triangles() << " triangles)";
  } catch (const Error& e) {
    EXPECT_EQ(e.kind(), Error::Kind::kInvalidInput) << e.what();
    for (const std::string& f : fragments) {
      EXPECT_NE(std::string(e.what()).find(f), std::string::npos)
          << "'" << f << "' not in: " << e.what();
    }
  }
}

struct Escape {
  std::string uri;     // as written in the document
  std::string reason;  // a fragment of the refusal
};

// Every way a buffer URI could lead out of the folder; `outside` is the outside folder.
std::vector<Escape> escapes(const fs::path& outside) {
  const std::string abs = (outside / "secret.bin").string();
  return {
      {"../outside/secret.bin", "leads out of the asset's folder with '..'"},
      {"sub/../../outside/secret.bin", "leads out of the asset's folder with '..'"},
      {"%2e%2e/outside/secret.bin", "leads out of the asset's folder with '..'"},
      {"%2E%2E%2Foutside%2Fsecret.bin", "leads out of the asset's folder with '..'"},
      {"..%2foutside/secret.bin", "leads out of the asset's folder with '..'"},
      {abs, "is an absolute path"},
      {"%2F" + abs.substr(1), "is an absolute path"},
      {"//localhost" + abs, "is an absolute path"},
      {"file://" + abs, "has the scheme 'file:'"},
      {"FILE:" + abs, "has the scheme 'file:'"},
      {"http://example.com/secret.bin", "has the scheme 'http:'"},
      {"https://example.com/secret.bin", "has the scheme 'https:'"},
      {"ftp://example.com/secret.bin", "has the scheme 'ftp:'"},
      {"C:/secret.bin", "has the scheme 'c:'"},
      {"link.bin", "resolves outside the asset's folder through a symbolic link"},
      {"linkdir/secret.bin", "resolves outside the asset's folder through a symbolic link"},
      {"sub/%2e%2e/linkdir/tri.bin", "through a symbolic link"},
      {"linkdir/../tri.bin", "through a symbolic link"},
      {"tri%zz.bin", "malformed percent-escape"},
      {"tri.bin%00.png", "NUL byte"},
  };
}

TEST_F(UriTree, EveryEscapeOfABufferIsRefusedNamingTheUri) {
  for (const Escape& e : escapes(outside_)) {
    SCOPED_TRACE(e.uri);
    expect_refused(gltf(triangle_doc(e.uri)),
                   {"buffer 0", "the URI '" + e.uri + "'", e.reason, "--allow-external-uris"});
    expect_refused(glb(triangle_doc(e.uri)), {"buffer 0", "the URI '" + e.uri + "'", e.reason});
  }
}

TEST_F(UriTree, EveryEscapeOfAnImageIsRefusedNamingTheUri) {
  for (Escape e : escapes(outside_)) {
    SCOPED_TRACE(e.uri);
    std::string uri = e.uri;
    const size_t bin = uri.rfind("secret.bin");
    if (bin != std::string::npos) uri.replace(bin, 10, "secret.png");
    const std::string buffer = data_uri(triangle_buffer());
    expect_refused(gltf(triangle_doc(buffer, uri)), {"image 0", "the URI '" + uri + "'", e.reason});
  }
}

TEST_F(UriTree, TheOptInReadsExternalFiles) {
  ReadOptions allow;
  allow.allow_external_uris = true;
  const std::string abs = (outside_ / "secret.bin").string();
  for (const std::string& uri :
       {std::string("../outside/secret.bin"), abs, "file://" + abs, std::string("link.bin"),
        std::string("linkdir/secret.bin"), std::string("%2e%2e/outside/secret.bin")}) {
    SCOPED_TRACE(uri);
    for (const std::string& path : {gltf(triangle_doc(uri)), glb(triangle_doc(uri))}) {
      try {
        const Mesh m = read_mesh(path, allow);
        EXPECT_EQ(m.num_triangles(), 1);
      } catch (const Error& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
}

TEST_F(UriTree, RelativePathsInsideTheFolderStillWork) {
  for (const std::string uri :
       {"tri.bin", "./tri.bin", "sub/tri.bin", "sub/./tri.bin", "sub/../tri.bin", "sub%2Ftri.bin",
        "with%20space.bin", "with+space.bin"}) {
    SCOPED_TRACE(uri);
    for (const std::string& path : {gltf(triangle_doc(uri)), glb(triangle_doc(uri))}) {
      try {
        EXPECT_EQ(read_mesh(path).num_triangles(), 1);
      } catch (const Error& e) {
        ADD_FAILURE() << e.what();
      }
    }
  }
  // The asset's folder given relative to the current folder.
  const fs::path cwd = fs::current_path();
  fs::current_path(root_);
  try {
    EXPECT_EQ(read_mesh("asset/" + fs::path(gltf(triangle_doc("sub/tri.bin"))).filename().string())
                  .num_triangles(),
              1);
  } catch (const Error& e) {
    ADD_FAILURE() << e.what();
  }
  fs::current_path(cwd);
}

TEST_F(UriTree, DataUrisAreChecked) {
  const std::string tri = triangle_buffer();
  const std::string b64 = io::to_base64(tri);
  EXPECT_EQ(read_mesh(gltf(triangle_doc(data_uri(tri)))).num_triangles(), 1);
  EXPECT_EQ(
      read_mesh(gltf(triangle_doc("data:application/gltf-buffer;base64," + b64))).num_triangles(),
      1);
  std::string unpadded = b64;
  while (unpadded.back() == '=') unpadded.pop_back();
  EXPECT_EQ(read_mesh(gltf(triangle_doc("data:application/octet-stream;base64," + unpadded)))
                .num_triangles(),
            1);
  const std::string octet = "data:application/octet-stream;base64,";
  const std::vector<Escape> bad = {
      {octet + "@@@@", "has '@' at character 37, which is not base64"},
      {octet + b64.substr(0, 20) + "!" + b64.substr(21), "has '!' at character 57"},
      {octet + io::to_base64(tri.substr(0, 20)), "holds 20 bytes, but the buffer's byteLength is 44"},
      {octet + io::to_base64(tri + "abc"), "holds 47 bytes, but the buffer's byteLength is 44"},
      {octet + "A", "a length no byte string encodes to"},
      {octet + "AB=", "a length no byte string encodes to"},
      {octet, "holds no data"},
      {"data:application/octet-stream;base64" + b64, "has no ','"},
      {"data:application/octet-stream," + b64, "is not base64"},
      {"data:;base64," + b64, "has the media type ''"},
      {"data:text/html;base64," + b64, "has the media type 'text/html'"},
      {"data:image/png;base64," + b64, "a buffer's must be one of"},
      {"data:application/octet-stream;charset=x;base64," + b64, "has the media type"},
      {"DATA:application/octet-stream;base64," + b64, "must begin with 'data:' in lower case"},
  };
  for (const Escape& e : bad) {
    SCOPED_TRACE(e.uri);
    expect_refused(gltf(triangle_doc(e.uri)), {"buffer 0", "the data URI", e.reason});
    expect_refused(glb(triangle_doc(e.uri)), {"buffer 0", e.reason});
  }
  // Data URIs are checked with the opt-in too.
  ReadOptions allow;
  allow.allow_external_uris = true;
  expect_refused(gltf(triangle_doc(octet + "@@@@")), {"which is not base64"}, allow);
  // Images: an image type and well-formed base64.
  const std::string png = io::to_base64(image_with(kInsideMarker));
  EXPECT_EQ(
      read_mesh(gltf(triangle_doc(data_uri(tri), "data:image/png;base64," + png))).num_triangles(),
      1);
  expect_refused(gltf(triangle_doc(data_uri(tri), "data:application/octet-stream;base64," + png)),
                 {"image 0", "an image's must be one of image/png, image/jpeg"});
  expect_refused(gltf(triangle_doc(data_uri(tri), "data:image/png;base64,%%%%")),
                 {"image 0", "which is not base64"});
}

// Runs `cefm ARGS` in `dir`; returns the exit code and stderr.
std::pair<int, std::string> cli(const std::string& args, const fs::path& dir) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = "cd '" + dir.string() + "' && timeout 300 '" + kCefm.string() + "' " +
                          args + " >/dev/null 2>'" + err.string() + "'";
  const int status = std::system(cmd.c_str());
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return {code, test_files::read_text(err)};
}

TEST_F(UriTree, EveryMeshReadingSubcommandRefusesAndTakesTheFlag) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  const std::string doc = gltf(triangle_doc("../outside/secret.bin"), "escape");
  write_bytes(root_ / "work" / "one.seg", "0\n");
  const fs::path work = root_ / "work";
  struct Case {
    std::string args;
    int refused_exit;  // without the flag
  };
  const std::vector<Case> cases = {
      {"info '" + doc + "'", 3},
      {"segment '" + doc + "' -o out.seg", 3},
      {"render '" + doc + "' --labels one.seg --size 32x32 -o out.png", 3},
      {"eval --mesh '" + doc + "' --seg one.seg --ref one.seg", 3},
      {"sheet '" + doc + "' --labels-dir . --cell 64x64 -o sheet.png", 1},
      {"batch '" + doc + "' --out-dir batch --quiet", 1},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.args);
    const auto refused = cli(c.args, work);
    EXPECT_EQ(refused.first, c.refused_exit) << refused.second;
    EXPECT_NE(refused.second.find("the URI '../outside/secret.bin'"), std::string::npos)
        << refused.second;
    const auto allowed = cli(c.args + " --allow-external-uris", work);
    EXPECT_EQ(allowed.first, 0) << allowed.second;
  }
}

TEST_F(UriTree, BatchOptionsCarryTheOptIn) {
  BatchOptions o;
  o.inputs = {gltf(triangle_doc("../outside/secret.bin"))};
  o.out_dir = (root_ / "batch").string();
  BatchSummary refused = batch(o);
  EXPECT_EQ(refused.failed, 1u);
  ASSERT_EQ(refused.records.size(), 1u);
  EXPECT_EQ(refused.records[0].error_kind, Error::Kind::kInvalidInput);
  EXPECT_NE(refused.records[0].error.find("../outside/secret.bin"), std::string::npos);
  o.read.allow_external_uris = true;
  BatchSummary allowed = batch(o);
  EXPECT_EQ(allowed.done, 1u) << (allowed.records.empty() ? "" : allowed.records[0].error);
}

// The labelled GLB of `mesh` (every triangle in part 0), written through the public API.
std::string labelled_glb(const Mesh& mesh, const fs::path& out) {
  write(out.string(), mesh, std::vector<int32_t>(static_cast<size_t>(mesh.num_triangles()), 0));
  return test_files::read_text(out);
}

TEST_F(UriTree, LabelledGlbNeverHoldsBytesFromOutsideTheFolder) {
  const std::string buffer = data_uri(triangle_buffer());
  // Accepted: an image inside the folder is embedded, nothing from outside is.
  {
    const Mesh m = read_mesh(gltf(triangle_doc(buffer, "inside.png")));
    const std::string bytes = labelled_glb(m, root_ / "inside.glb");
    EXPECT_NE(bytes.find(kInsideMarker), std::string::npos);
    EXPECT_EQ(bytes.find(kOutsideMarker), std::string::npos);
  }
  // tinygltf also looks for a file in the current folder: a name missing from the asset's
  // folder but present there is not found (the image stays a URI), and not embedded.
  {
    const fs::path cwd = fs::current_path();
    write_bytes(root_ / "cwd" / "only-here.png", image_with(kOutsideMarker));
    write_bytes(root_ / "cwd" / "only-here.bin", triangle_buffer());
    fs::current_path(root_ / "cwd");
    const std::string doc = gltf(triangle_doc(buffer, "only-here.png"));
    std::string bytes;
    try {
      const Mesh m = read_mesh(doc);
      bytes = labelled_glb(m, root_ / "cwd.glb");
    } catch (const Error& e) {
      ADD_FAILURE() << e.what();
    }
    expect_refused(gltf(triangle_doc("only-here.bin"), "cwd-buffer"), {"only-here.bin"});
    fs::current_path(cwd);
    EXPECT_FALSE(bytes.empty());
    EXPECT_EQ(bytes.find(kOutsideMarker), std::string::npos);
  }
  // With the opt-in the outside image is read and embedded: the marker is detectable.
  {
    ReadOptions allow;
    allow.allow_external_uris = true;
    const Mesh m = read_mesh(gltf(triangle_doc(buffer, "../outside/secret.png")), allow);
    EXPECT_NE(labelled_glb(m, root_ / "allowed.glb").find(kOutsideMarker), std::string::npos);
  }
}

TEST_F(UriTree, FileCallbacksReadNothingOutsideTheFolder) {
  using io::gltf_detail::FileGuard;
  FileGuard guard = io::gltf_detail::make_guard(asset_.string(), false);
  tinygltf::FsCallbacks fs = io::gltf_detail::guarded_callbacks(&guard);
  std::vector<unsigned char> out;
  std::string err;
  EXPECT_TRUE(fs.FileExists((asset_ / "tri.bin").string(), fs.user_data));
  EXPECT_TRUE(fs.ReadWholeFile(&out, &err, (asset_ / "sub" / "tri.bin").string(), fs.user_data));
  EXPECT_EQ(out.size(), 44u);
  EXPECT_TRUE(guard.refused.empty());
  for (const fs::path& p : {outside_ / "secret.bin", asset_ / ".." / "outside" / "secret.bin",
                            asset_ / "link.bin", asset_ / "linkdir" / "secret.bin"}) {
    SCOPED_TRACE(p.string());
    out.clear();
    EXPECT_FALSE(fs.FileExists(p.string(), fs.user_data));
    EXPECT_FALSE(fs.ReadWholeFile(&out, &err, p.string(), fs.user_data));
    EXPECT_TRUE(out.empty());
  }
  EXPECT_FALSE(guard.refused.empty());
  EXPECT_EQ(fs.ExpandFilePath("~/$HOME/x.bin", fs.user_data), "~/$HOME/x.bin");
  EXPECT_FALSE(fs.WriteWholeFile(&err, (asset_ / "new.bin").string(), {1, 2}, fs.user_data));
  EXPECT_FALSE(fs::exists(asset_ / "new.bin"));
  // With the opt-in the same reads go through.
  FileGuard open = io::gltf_detail::make_guard(asset_.string(), true);
  tinygltf::FsCallbacks ofs = io::gltf_detail::guarded_callbacks(&open);
  EXPECT_TRUE(ofs.ReadWholeFile(&out, &err, (asset_ / "link.bin").string(), ofs.user_data));
  EXPECT_EQ(out.size(), 44u);
}

TEST(GltfUriPaths, InsideFolderComparesWholeComponents) {
  using io::gltf_detail::inside_folder;
  EXPECT_TRUE(inside_folder("/a/b", "/a/b/c.bin"));
  EXPECT_TRUE(inside_folder("/a/b", "/a/b/./c/../d.bin"));
  EXPECT_FALSE(inside_folder("/a/b", "/a/bc/d.bin"));
  EXPECT_FALSE(inside_folder("/a/b", "/a/b/../c.bin"));
  EXPECT_FALSE(inside_folder("/a/b", "/a"));
  EXPECT_FALSE(inside_folder("", "/a"));
  EXPECT_TRUE(inside_folder("/", "/etc/passwd"));
}

}  // namespace
}  // namespace cefm

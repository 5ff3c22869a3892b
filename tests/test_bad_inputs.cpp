// Runs the `cefm` executable on every row of tests/bad_inputs/manifest.tsv and checks its exit
// code and stderr; for inputs that are valid but odd (exit 0 from `segment`), also that the
// outputs hold one label per input face and no NaN or infinity. Further cases check that a
// failed run leaves neither an output nor a temporary file behind.
//
// Manifest columns (tab separated; '#' starts a comment line):
//   file      relative to tests/bad_inputs/, or absolute (a file of assimp-testmodels: the row
//             skips when it is absent, and fails then under CI, tests/test_data.h)
//   command   info | segment | eval:<mesh> (the file is the --seg, seg_ok.seg the --ref)
//   exit      expected exit code
//   fragment  text stderr must contain ('-' for none)
//   faces     for segment rows with exit 0: lines the .seg must have ('-' otherwise)
//   flags     '-' or comma-separated: not=<text> (stderr must not contain it),
//             pending=<reason> (a known defect: the row is reported as skipped while it fails,
//             and fails once it passes so that the mark is removed)
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "testing/files.h"
#include "test_data.h"

namespace {

namespace fs = std::filesystem;

const fs::path kInputs = fs::path(CEFM_SOURCE_DIR) / "tests" / "bad_inputs";
const fs::path kCefm = fs::path(CEFM_BINARY_DIR) / "cefm";
constexpr int kTimeoutSeconds = 120;

struct Row {
  int line = 0;
  std::string file, command, fragment, flags;
  int exit = 0;
  long faces = -1;
  std::string forbidden;  // from not=
  std::string pending;    // from pending=
};

void PrintTo(const Row& r, std::ostream* os) { *os << r.file << " (" << r.command << ")"; }

using cefm::test_files::read_text;

std::vector<std::string> split_tabs(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t tab = line.find('\t', start);
    out.push_back(line.substr(start, tab == std::string::npos ? std::string::npos : tab - start));
    if (tab == std::string::npos) return out;
    start = tab + 1;
  }
}

std::vector<Row> load_manifest() {
  std::vector<Row> rows;
  std::ifstream in(kInputs / "manifest.tsv");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    const auto f = split_tabs(line);
    Row r;
    r.line = number;
    if (f.size() != 6) {
      r.file = "<malformed manifest line " + std::to_string(number) + ">";
      r.exit = -1;
      rows.push_back(r);
      continue;
    }
    r.file = f[0];
    r.command = f[1];
    r.exit = std::atoi(f[2].c_str());
    r.fragment = f[3] == "-" ? "" : f[3];
    r.faces = f[4] == "-" ? -1 : std::atol(f[4].c_str());
    r.flags = f[5];
    std::stringstream flags(f[5] == "-" ? "" : f[5]);
    std::string flag;
    while (std::getline(flags, flag, ',')) {
      if (flag.rfind("not=", 0) == 0) r.forbidden = flag.substr(4);
      if (flag.rfind("pending=", 0) == 0) r.pending = flag.substr(8);
    }
    rows.push_back(r);
  }
  return rows;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) {
    if (c == '\'') {
      q += "'\\''";
    } else {
      q += c;
    }
  }
  return q + "'";
}

// A fresh empty folder, removed with its contents at scope exit.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (fs::temp_directory_path() / "cefm-bad-inputs-XXXXXX").string();
    if (::mkdtemp(tmpl.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = tmpl;
  }
  ~TempDir() {
    std::error_code ec;
    fs::permissions(path_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(path_, ec);
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

struct CliRun {
  int exit = -1;
  std::string out, err;
};

// Runs cefm with `args` (already quoted) in `dir`; stdout and stderr go to files outside it.
// With `file_size_limit` > 0, cefm runs under that RLIMIT_FSIZE (bytes), SIGXFSZ left at its
// default action, as `ulimit -f` leaves it.
CliRun run_cefm(const std::string& args, const fs::path& dir, const fs::path& logs,
                rlim_t file_size_limit = 0) {
  const fs::path out = logs / "stdout.txt", err = logs / "stderr.txt";
  const std::string cmd = "cd " + shell_quote(dir.string()) + " && timeout " +
                          std::to_string(kTimeoutSeconds) + " " + shell_quote(kCefm.string()) +
                          " " + args + " >" + shell_quote(out.string()) + " 2>" +
                          shell_quote(err.string());
  int status = -1;
  if (file_size_limit == 0) {
    status = std::system(cmd.c_str());
  } else {
    const pid_t pid = ::fork();
    if (pid == 0) {
      const struct rlimit limit = {file_size_limit, file_size_limit};
      const struct rlimit no_core = {0, 0};
      ::signal(SIGXFSZ, SIG_DFL);
      if (::setrlimit(RLIMIT_FSIZE, &limit) != 0 || ::setrlimit(RLIMIT_CORE, &no_core) != 0) {
        ::_exit(126);
      }
      ::execl("/bin/sh", "sh", "-c", cmd.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
    if (pid < 0 || ::waitpid(pid, &status, 0) != pid) status = -1;
  }
  CliRun r;
  r.exit = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

std::string names_of(const std::set<std::string>& s) {
  std::string out;
  for (const auto& n : s) out += n + " ";
  return out;
}

// Every number in a JSON document is finite and no value is null (nlohmann writes NaN as null).
void expect_json_finite(const nlohmann::json& j, const std::string& where) {
  if (j.is_null()) {
    ADD_FAILURE() << "null (NaN?) at " << where;
  } else if (j.is_number_float()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << where;
  } else if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) expect_json_finite(*it, where + "/" + it.key());
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) expect_json_finite(j[i], where + "/" + std::to_string(i));
  }
}

// Checks the outputs of a successful `segment`: labels per face, finite SDF and JSON values.
void check_segment_outputs(const Row& row, const fs::path& dir) {
  std::ifstream seg(dir / "out.seg");
  ASSERT_TRUE(seg.good()) << "no out.seg written";
  std::string line;
  long lines = 0;
  while (std::getline(seg, line)) {
    ++lines;
    char* end = nullptr;
    const long v = std::strtol(line.c_str(), &end, 10);
    EXPECT_TRUE(!line.empty() && *end == '\0' && v >= 0) << "label line " << lines << ": " << line;
  }
  if (row.faces >= 0) {
    EXPECT_EQ(lines, row.faces) << "one label per input face";
  }

  std::ifstream sdf(dir / "sdf.txt");
  ASSERT_TRUE(sdf.good()) << "no sdf.txt written";
  std::getline(sdf, line);  // header
  long sdf_lines = 0;
  while (std::getline(sdf, line)) {
    std::istringstream ss(line);
    std::string face, raw, nsdf;
    ss >> face >> raw >> nsdf;
    ++sdf_lines;
    const double a = std::strtod(raw.c_str(), nullptr), b = std::strtod(nsdf.c_str(), nullptr);
    EXPECT_TRUE(std::isfinite(a) && std::isfinite(b)) << "sdf line: " << line;
  }
  EXPECT_GT(sdf_lines, 0);

  const std::string text = read_text(dir / "out.json");
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  ASSERT_FALSE(j.is_discarded()) << "out.json is not JSON";
  if (row.faces >= 0) {
    EXPECT_EQ(j.value("faces", -1L), row.faces);
  }
  expect_json_finite(j["part_list"], "part_list");
  expect_json_finite(j["seconds"], "seconds");
  EXPECT_GE(j.value("parts", 0), 1);
}

// Runs one row; returns the failures as text (empty when the row passes).
std::string check_row(const Row& row, const fs::path& input) {
  ::testing::TestPartResultArray failures;
  {
    ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &failures);
    TempDir work, logs;
    std::string args;
    if (row.command == "info") {
      args = "info " + shell_quote(input.string());
    } else if (row.command == "segment") {
      args = "segment " + shell_quote(input.string()) + " -o out.seg -o out.json --sdf-out sdf.txt";
    } else if (row.command.rfind("eval:", 0) == 0) {
      args = "eval --mesh " + shell_quote((kInputs / row.command.substr(5)).string()) +
             " --seg " + shell_quote(input.string()) + " --ref " +
             shell_quote((kInputs / "seg_ok.seg").string());
    } else {
      ADD_FAILURE() << "unknown command '" << row.command << "'";
    }
    if (!args.empty()) {
      const CliRun r = run_cefm(args, work.path(), logs.path());
      EXPECT_EQ(r.exit, row.exit) << "stderr:\n" << r.err;
      if (!row.fragment.empty()) {
        EXPECT_NE(r.err.find(row.fragment), std::string::npos)
            << "stderr lacks '" << row.fragment << "':\n" << r.err;
      }
      if (!row.forbidden.empty()) {
        EXPECT_EQ(r.err.find(row.forbidden), std::string::npos)
            << "stderr has '" << row.forbidden << "':\n" << r.err;
      }
      EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
      if (row.exit != 0) {
        // `cefm: error: FILE: ...` and no output of any kind left behind.
        EXPECT_NE(r.err.find("cefm: error: "), std::string::npos) << r.err;
        if (row.exit == 3 && row.command.rfind("eval:", 0) != 0) {
          EXPECT_NE(r.err.find("cefm: error: " + input.string()), std::string::npos)
              << "the message does not start with the file name:\n" << r.err;
        }
        EXPECT_TRUE(listing(work.path()).empty()) << names_of(listing(work.path()));
      } else {
        EXPECT_EQ(r.err.find("error"), std::string::npos) << r.err;
        if (row.command == "segment") {
          check_segment_outputs(row, work.path());
          EXPECT_EQ(listing(work.path()), (std::set<std::string>{"out.seg", "out.json", "sdf.txt"}))
              << names_of(listing(work.path()));
        }
      }
    }
  }
  std::string text;
  for (int i = 0; i < failures.size(); ++i) {
    text += failures.GetTestPartResult(i).message();
    text += "\n";
  }
  return text;
}

class BadInput : public ::testing::TestWithParam<Row> {};

TEST_P(BadInput, ExitCodeAndMessage) {
  const Row& row = GetParam();
  ASSERT_GE(row.exit, 0) << row.file;
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  const fs::path input = fs::path(row.file).is_absolute() ? fs::path(row.file) : kInputs / row.file;
  CEFM_REQUIRE_PATH(input, "assimp-testmodels (Debian package)");
  const std::string failures = check_row(row, input);
  if (!row.pending.empty()) {
    if (!failures.empty()) {
      GTEST_SKIP() << "known defect (" << row.pending << "):\n" << failures;
    }
    FAIL() << "manifest line " << row.line << " is marked pending (" << row.pending
           << ") but passes now: remove the mark";
  }
  EXPECT_TRUE(failures.empty()) << "manifest line " << row.line << " (" << row.file << ", "
                                << row.command << "):\n"
                                << failures;
}

std::string row_name(const ::testing::TestParamInfo<Row>& info) {
  std::string name = std::to_string(info.param.line) + "_";
  const std::string base = fs::path(info.param.file).filename().string() + "_" +
                           info.param.command.substr(0, info.param.command.find(':'));
  for (char c : base) name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
  return name;
}

INSTANTIATE_TEST_SUITE_P(Manifest, BadInput, ::testing::ValuesIn(load_manifest()), row_name);

TEST(BadInputCorpus, ManifestCoversEveryFile) {
  std::set<std::string> listed;
  for (const Row& r : load_manifest()) {
    listed.insert(r.file);
    if (r.command.rfind("eval:", 0) == 0) listed.insert(r.command.substr(5));
  }
  listed.insert("seg_ok.seg");
  int files = 0;
  for (const auto& e : fs::directory_iterator(kInputs)) {
    const std::string name = e.path().filename().string();
    if (name == "manifest.tsv") continue;
    ++files;
    EXPECT_TRUE(listed.count(name)) << name << " is not in the manifest";
    EXPECT_LE(fs::file_size(e.path()), 8192u) << name << " is not tiny";
  }
  EXPECT_GE(files, 40);
}

TEST(CliErrors, MissingInputIsAnIoError) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  TempDir work, logs;
  const CliRun r = run_cefm("segment no_such_mesh.off -o out.seg", work.path(), logs.path());
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: no_such_mesh.off: cannot open"), std::string::npos) << r.err;
  const CliRun e = run_cefm("eval --mesh " + shell_quote((kInputs / "tetra.off").string()) +
                             " --seg no_such.seg --ref no_such.seg",
                         work.path(), logs.path());
  EXPECT_EQ(e.exit, 4) << e.err;
  EXPECT_TRUE(listing(work.path()).empty()) << names_of(listing(work.path()));
}

// A missing input is that, whatever its name says: no extension, an unknown one or .stl.
TEST(CliErrors, MissingInputWithoutAKnownExtensionIsAnIoError) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  TempDir work, logs;
  for (const char* name : {"no_such_mesh", "no_such_mesh.xyz", "no_such_mesh.", "no_such.STL"}) {
    for (const std::string command : {"segment", "info"}) {
      SCOPED_TRACE(command + " " + name);
      const std::string outputs = command == "segment" ? " -o out.seg" : "";
      const CliRun r = run_cefm(command + " " + name + outputs, work.path(), logs.path());
      EXPECT_EQ(r.exit, 4) << r.err;
      EXPECT_NE(r.err.find(std::string("cefm: error: ") + name +
                           ": cannot open: No such file or directory"),
                std::string::npos)
          << r.err;
    }
  }
  EXPECT_TRUE(listing(work.path()).empty()) << names_of(listing(work.path()));
}

TEST(CliErrors, UnknownOutputFormatIsAUsageError) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  TempDir work, logs;
  const CliRun r = run_cefm("segment " + shell_quote((kInputs / "tetra.off").string()) +
                             " -o out.xyz",
                         work.path(), logs.path());
  EXPECT_EQ(r.exit, 2) << r.err;
  EXPECT_TRUE(listing(work.path()).empty()) << names_of(listing(work.path()));
}

// ---------------------------------------------------------------------------------------
// Strict options: a parameter or numeric option out of its range is a usage error (exit 2)
// naming it and its range, before anything is read or written.

struct OptionCase {
  std::string args;      // after the subcommand's input, already quoted
  std::string fragment;  // stderr must hold it: the option or parameter and its range
};

void expect_usage_errors(const std::string& command, const std::vector<OptionCase>& cases) {
  for (const OptionCase& c : cases) {
    SCOPED_TRACE(command + " " + c.args);
    TempDir work, logs;
    const CliRun r = run_cefm(command + " " + c.args, work.path(), logs.path());
    EXPECT_EQ(r.exit, 2) << r.err;
    EXPECT_NE(r.err.find(c.fragment), std::string::npos) << "stderr lacks '" << c.fragment << "':\n"
                                                         << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_TRUE(listing(work.path()).empty()) << names_of(listing(work.path()));
  }
}

TEST(StrictOptions, ParametersOutOfRangeAreUsageErrors) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  const std::string tetra = shell_quote((kInputs / "tetra.off").string());
  const std::vector<OptionCase> cases = {
      {"-o out.seg --param sdf.rays=0",
       "parameter sdf.rays: 0 is out of range (valid: from 1 to 1024)"},
      {"-o out.seg --param gmm.clusters=-4",
       "parameter gmm.clusters: -4 is out of range (valid: from 0 to 16)"},
      {"-o out.seg --param sdf.cone_angle_deg=180",
       "parameter sdf.cone_angle_deg: 180 is out of range (valid: greater than 0 and less than "
       "180)"},
      {"-o out.seg --param sdf.outliers=3",
       "parameter sdf.outliers: 3 is out of range (valid: one of 0"},
      {"-o out.seg --param graph_cut.eps=0", "parameter graph_cut.eps: 0 is out of range"},
      {"-o out.seg --param gmm.seed=-1", "parameter gmm.seed: -1 is out of range"},
      {"-o out.seg --param sdf.rays=4294967297", "parameter sdf.rays: 4294967297 is out of range"},
      {"-o out.seg --param gmm.auto_min_clusters=5",
       "gmm.auto_min_clusters (5) and gmm.auto_max_clusters (4)"},
      {"-o out.seg --threads -3", "--threads: Value -3 not in range 0 to 4096"},
  };
  expect_usage_errors("segment " + tetra, cases);
  expect_usage_errors("psb " + shell_quote(kInputs.string()),
                      {{"-o res --param split.samples=1", "parameter split.samples: 1"},
                       {"-o res --threads -1", "--threads: Value -1 not in range"}});
}

TEST(StrictOptions, BatchOptionsOutOfRangeAreUsageErrors) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  const std::string batch = "batch " + shell_quote((kInputs / "tetra.off").string()) +
                            " --out-dir out --report report.ndjson";
  expect_usage_errors(batch, {
                                 {"--threads -3", "--threads: Value -3 not in range 0 to 4096"},
                                 {"--in-flight 0", "--in-flight: Value 0 not in range 1 to 1024"},
                                 {"--shard-count 0", "--shard-count: Value 0 not in range"},
                                 {"--param iteration.max_depth=65",
                                  "parameter iteration.max_depth: 65 is out of range"},
                                 {"--param merge.max_concave_fraction=1.5",
                                  "parameter merge.max_concave_fraction: 1.5 is out of range"},
                             });
}

TEST(StrictOptions, PictureOptionsOutOfRangeAreUsageErrors) {
  ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
  const std::string tetra = shell_quote((kInputs / "tetra.off").string());
  expect_usage_errors("render " + tetra + " -o out.png",
                      {{"--size 0x5", "--size takes WxH, each from 1 to 16384"},
                       {"--size 16385x5", "--size takes WxH, each from 1 to 16384"},
                       {"--elevation 91", "--elevation: Value 91 not in range"},
                       {"--azimuth -361", "--azimuth: Value -361 not in range"},
                       {"--threads -2", "--threads: Value -2 not in range"}});
  expect_usage_errors("sheet " + tetra + " -o out.png",
                      {{"--columns 0", "--columns: Value 0 not in range 1 to 32768"},
                       {"--cell 3x0", "--cell takes WxH, each from 1 to 16384"}});
}

// ---------------------------------------------------------------------------------------
// Atomic outputs: a failed run leaves no output and no temporary file.

class AtomicOutput : public ::testing::Test {
 protected:
  void SetUp() override { ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built"; }
  CliRun segment(const std::string& input, const std::string& outputs) {
    return run_cefm("segment " + shell_quote((kInputs / input).string()) + " " + outputs,
                    work_.path(), logs_.path());
  }
  TempDir work_, logs_;
};

TEST_F(AtomicOutput, SuccessLeavesOnlyTheOutputs) {
  const CliRun r = segment("tetra.off", "-o out.seg -o out.ply -o out.obj");
  ASSERT_EQ(r.exit, 0) << r.err;
  EXPECT_EQ(listing(work_.path()), (std::set<std::string>{"out.seg", "out.ply", "out.obj",
                                                          "out.mtl"}))
      << names_of(listing(work_.path()));
}

TEST_F(AtomicOutput, InvalidInputWritesNothing) {
  const CliRun r = segment("index_out_of_range.off", "-o out.seg -o out.ply -o out.json");
  EXPECT_EQ(r.exit, 3) << r.err;
  EXPECT_TRUE(listing(work_.path()).empty()) << names_of(listing(work_.path()));
}

TEST_F(AtomicOutput, InvalidInputKeepsThePreviousFile) {
  { std::ofstream(work_.path() / "out.seg") << "previous\n"; }
  const CliRun r = segment("truncated_in_faces.off", "-o out.seg");
  EXPECT_EQ(r.exit, 3) << r.err;
  EXPECT_EQ(read_text(work_.path() / "out.seg"), "previous\n");
  EXPECT_EQ(listing(work_.path()), std::set<std::string>{"out.seg"});
}

// The temporary file is written, but renaming it over a non-empty folder fails: exit 4, the
// temporary file is gone and the folder is untouched.
TEST_F(AtomicOutput, FailedRenameRemovesTheTemporaryFile) {
  fs::create_directory(work_.path() / "out.seg");
  { std::ofstream(work_.path() / "out.seg" / "keep") << "x"; }
  const CliRun r = segment("tetra.off", "-o out.seg");
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: "), std::string::npos) << r.err;
  EXPECT_EQ(listing(work_.path()), std::set<std::string>{"out.seg"})
      << names_of(listing(work_.path()));
  EXPECT_EQ(listing(work_.path() / "out.seg"), std::set<std::string>{"keep"});
}

TEST_F(AtomicOutput, MissingFolderIsAnIoError) {
  const CliRun r = segment("tetra.off", "-o no_such_folder/out.seg");
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("no_such_folder/out.seg"), std::string::npos) << r.err;
  EXPECT_TRUE(listing(work_.path()).empty()) << names_of(listing(work_.path()));
}

// A folder that cannot hold the output, whoever runs the test (root included): its path
// goes through a regular file.
TEST_F(AtomicOutput, PathThroughAFileIsAnIoError) {
  { std::ofstream(work_.path() / "plain") << "not a folder\n"; }
  const CliRun r = segment("tetra.off", "-o plain/out.seg");
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: plain/out.seg: cannot create a temporary file"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(listing(work_.path()), std::set<std::string>{"plain"});
  EXPECT_EQ(read_text(work_.path() / "plain"), "not a folder\n");
}

// A full device: /dev/full refuses every write with ENOSPC, as a full disk does, for any
// user. The output is a link to it: written in place (there is no file to replace), the
// write fails, exit 4 names the output, and the link is neither replaced nor joined by a
// temporary file.
TEST_F(AtomicOutput, FullDeviceIsAnIoErrorNamingTheFile) {
  ASSERT_TRUE(fs::exists("/dev/full"));
  fs::create_symlink("/dev/full", work_.path() / "full.seg");
  fs::create_symlink("/dev/full", work_.path() / "full.txt");
  CliRun r = segment("tetra.off", "-o full.seg");
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: full.seg: cannot write: No space left on device"),
            std::string::npos)
      << r.err;
  r = segment("tetra.off", "-o out.seg --sdf-out full.txt");
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: full.txt: cannot write: No space left on device"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(listing(work_.path()), (std::set<std::string>{"full.seg", "full.txt", "out.seg"}))
      << names_of(listing(work_.path()));
  for (const char* link : {"full.seg", "full.txt"}) {
    EXPECT_TRUE(fs::is_symlink(work_.path() / link)) << link << " was replaced";
  }
  struct stat st;
  ASSERT_EQ(::stat("/dev/full", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode)) << "/dev/full is no longer a device";
}

// The same in place write succeeds into a device that takes the bytes.
TEST_F(AtomicOutput, OutputLinkedToADeviceIsWrittenInPlace) {
  fs::create_symlink("/dev/null", work_.path() / "null.seg");
  const CliRun r = segment("tetra.off", "-o null.seg -o out.seg");
  ASSERT_EQ(r.exit, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(work_.path() / "null.seg")) << "the link was replaced by a file";
  EXPECT_EQ(fs::read_symlink(work_.path() / "null.seg"), "/dev/null");
  EXPECT_EQ(listing(work_.path()), (std::set<std::string>{"null.seg", "out.seg"}))
      << names_of(listing(work_.path()));
}

// An OFF sphere of 2 * n * (n - 1) triangles (n >= 3), for outputs of a known size.
std::string sphere_off(int n) {
  std::string s;
  int vertices = 2 + n * (n - 1);
  s += "OFF\n" + std::to_string(vertices) + " " + std::to_string(2 * n * (n - 1)) + " 0\n";
  s += "0 0 1\n0 0 -1\n";
  for (int i = 1; i < n; ++i) {
    const double theta = M_PI * i / n;
    for (int j = 0; j < n; ++j) {
      const double phi = 2 * M_PI * j / n;
      s += std::to_string(std::sin(theta) * std::cos(phi)) + " " +
           std::to_string(std::sin(theta) * std::sin(phi)) + " " + std::to_string(std::cos(theta)) +
           "\n";
    }
  }
  auto v = [n](int ring, int j) { return 2 + (ring - 1) * n + (j % n); };
  for (int j = 0; j < n; ++j) {
    s += "3 0 " + std::to_string(v(1, j)) + " " + std::to_string(v(1, j + 1)) + "\n";
    s += "3 1 " + std::to_string(v(n - 1, j + 1)) + " " + std::to_string(v(n - 1, j)) + "\n";
  }
  for (int i = 1; i + 1 < n; ++i) {
    for (int j = 0; j < n; ++j) {
      s += "3 " + std::to_string(v(i, j)) + " " + std::to_string(v(i + 1, j)) + " " +
           std::to_string(v(i + 1, j + 1)) + "\n";
      s += "3 " + std::to_string(v(i, j)) + " " + std::to_string(v(i + 1, j + 1)) + " " +
           std::to_string(v(i, j + 1)) + "\n";
    }
  }
  return s;
}

// A file-size limit (RLIMIT_FSIZE, as `ulimit -f` sets it, SIGXFSZ at its default action):
// the .seg fits under it, the binary PLY does not. Exit 4 naming the PLY, which is neither
// there nor half there as a temporary file; the .seg is whole.
TEST_F(AtomicOutput, FileSizeLimitIsAnIoErrorAndLeavesNoPartialFile) {
  constexpr int n = 30;  // 1740 triangles, 872 vertices
  const int faces = 2 * n * (n - 1);
  { std::ofstream(logs_.path() / "sphere.off") << sphere_off(n); }
  const rlim_t limit = 16384;
  // The PLY: its header, 24 bytes a vertex, 1 + 12 + 3 + 4 a face; well above the limit.
  ASSERT_GT(872 * 24 + faces * 20, static_cast<int>(limit));
  const CliRun r = run_cefm("segment " + shell_quote((logs_.path() / "sphere.off").string()) +
                                " --stage initial -o out.seg -o out.ply",
                            work_.path(), logs_.path(), limit);
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: out.ply: cannot write: File too large"), std::string::npos)
      << r.err;
  EXPECT_EQ(listing(work_.path()), std::set<std::string>{"out.seg"})
      << names_of(listing(work_.path()));
  const std::string seg = read_text(work_.path() / "out.seg");
  EXPECT_EQ(std::count(seg.begin(), seg.end(), '\n'), faces);
}

// `cefm batch` meets a write failure for one input: that input is recorded as failed (exit
// code 4 and the reason naming its output), the others are written whole, and no temporary
// file is left. One output is a link to /dev/full, the other inputs' outputs are files.
TEST_F(AtomicOutput, BatchRecordsAFailedWriteAndGoesOn) {
  for (const char* name : {"a.off", "b.off", "c.off"})
    fs::copy_file(kInputs / "tetra.off", logs_.path() / name);
  fs::create_directory(work_.path() / "out");
  fs::create_symlink("/dev/full", work_.path() / "out" / "b.seg");
  const std::string in = logs_.path().string();
  const CliRun r =
      run_cefm("batch --quiet --report report.ndjson --out-dir out " + shell_quote(in + "/a.off") +
                   " " + shell_quote(in + "/b.off") + " " + shell_quote(in + "/c.off"),
               work_.path(), logs_.path());
  EXPECT_EQ(r.exit, 1) << r.err;
  EXPECT_EQ(listing(work_.path() / "out"), (std::set<std::string>{"a.seg", "b.seg", "c.seg"}))
      << names_of(listing(work_.path() / "out"));
  EXPECT_TRUE(fs::is_symlink(work_.path() / "out" / "b.seg"));
  EXPECT_EQ(read_text(work_.path() / "out" / "a.seg"), read_text(work_.path() / "out" / "c.seg"));
  std::ifstream report(work_.path() / "report.ndjson");
  std::string line;
  std::map<std::string, nlohmann::json> records;
  while (std::getline(report, line)) {
    const nlohmann::json j = nlohmann::json::parse(line, nullptr, false);
    ASSERT_FALSE(j.is_discarded()) << line;
    records[fs::path(j.value("input", "")).filename().string()] = j;
  }
  ASSERT_EQ(records.size(), 3u);
  EXPECT_EQ(records["a.off"].value("status", ""), "ok");
  EXPECT_EQ(records["c.off"].value("status", ""), "ok");
  EXPECT_EQ(records["b.off"].value("status", ""), "failed");
  EXPECT_EQ(records["b.off"].value("exit_code", 0), 4);
  EXPECT_NE(records["b.off"].value("error", "").find("out/b.seg: cannot write: No space left"),
            std::string::npos)
      << records["b.off"].dump();
}

// A report that cannot be written is an error of the whole run (exit 4 naming it), after
// every input was done.
TEST_F(AtomicOutput, BatchReportOnAFullDeviceIsAnIoError) {
  fs::create_symlink("/dev/full", work_.path() / "report.ndjson");
  const CliRun r = run_cefm("batch --quiet --report report.ndjson --out-dir out " +
                                shell_quote((kInputs / "tetra.off").string()),
                            work_.path(), logs_.path());
  EXPECT_EQ(r.exit, 4) << r.err;
  EXPECT_NE(r.err.find("cefm: error: report.ndjson: cannot append to the report: No space left "
                       "on device (1 of 1 records lost)"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(listing(work_.path() / "out"), std::set<std::string>{"tetra.seg"});
}

}  // namespace

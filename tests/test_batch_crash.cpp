// `cefm batch` as a user runs it, in a child process: killed with SIGKILL part way through and
// resumed with --skip-existing, it ends with every output complete and equal to a clean run's,
// and no temporary file left in the output folder; given a list with bad files among good
// ones, it finishes every good one, records each bad one with its reason and exits 1.
//
// Inputs are analytic meshes written to a temporary folder (so the tests run without data),
// plus the smallest PSB meshes when CEFM_DATA_DIR/psb/off is present (required under CI).
#include "testing/files.h"
#include "io/mesh_io.h"
#include "testing/shapes.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "test_data.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using Clock = std::chrono::steady_clock;

const fs::path kCefm = fs::path(CEFM_BINARY_DIR) / "cefm";
const fs::path kBadInputs = fs::path(CEFM_SOURCE_DIR) / "tests" / "bad_inputs";
const std::vector<std::string> kFormats = {"seg", "ply", "json"};
// Generous: a run under AddressSanitizer on a loaded 2-core machine is slow.
constexpr auto kTimeout = std::chrono::seconds(600);

using cefm::test_files::read_text;

// Writes `m` as OFF; false when the file cannot be written whole.
bool write_off(const fs::path& p, const TriMesh& m) {
  std::string s =
      "OFF\n" + std::to_string(m.num_vertices()) + " " + std::to_string(m.num_faces()) + " 0\n";
  char buf[128];
  for (const Vec3& v : m.positions()) {
    std::snprintf(buf, sizeof buf, "%.17g %.17g %.17g\n", v.x(), v.y(), v.z());
    s += buf;
  }
  for (const Tri& t : m.triangles()) {
    s += "3 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " +
         std::to_string(t[2]) + "\n";
  }
  std::ofstream out(p, std::ios::binary);
  out << s;
  out.close();
  return out.good();
}

// Writes `text` to `p`; false when it cannot.
bool write_text(const fs::path& p, const std::string& text) {
  std::ofstream out(p, std::ios::binary);
  out << text;
  out.close();
  return out.good();
}

// How a child runs: under a file-size limit (RLIMIT_FSIZE, bytes; SIGXFSZ at its default
// action, as `ulimit -f` leaves it), and/or behind a wrapper command (argv before cefm's).
struct ChildOptions {
  rlim_t file_size_limit = 0;  // 0: none
  std::vector<std::string> wrapper;
};

// A child process running `cefm ARGS...`, stdout and stderr to files.
class Child {
 public:
  Child(const std::vector<std::string>& args, const fs::path& log, const ChildOptions& o = {})
      : log_(log) {
    std::vector<std::string> argv_s = o.wrapper;
    argv_s.push_back(kCefm.string());
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string out = log.string() + ".out", err = log.string() + ".err";
    // Everything the child needs is made before the fork: it only calls async-signal-safe
    // functions before exec.
    const struct rlimit limit = {o.file_size_limit, o.file_size_limit};
    const struct rlimit no_core = {0, 0};
    pid_ = ::fork();
    if (pid_ == 0) {
      const int fo = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      const int fe = ::open(err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fo < 0 || fe < 0 || ::dup2(fo, 1) < 0 || ::dup2(fe, 2) < 0) ::_exit(126);
      ::signal(SIGXFSZ, SIG_DFL);
      if (o.file_size_limit > 0 &&
          (::setrlimit(RLIMIT_FSIZE, &limit) != 0 || ::setrlimit(RLIMIT_CORE, &no_core) != 0)) {
        ::_exit(126);
      }
      ::execvp(argv[0], argv.data());
      ::_exit(127);
    }
  }
  ~Child() {
    if (pid_ > 0 && !done_) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
  }
  bool started() const { return pid_ > 0; }
  // True once the child has ended (its status is then in status()).
  bool poll() {
    if (done_) return true;
    if (::waitpid(pid_, &status_, WNOHANG) == pid_) done_ = true;
    return done_;
  }
  // Waits for the end; kills the child after kTimeout. Returns the exit code, or 128+signal.
  int wait() {
    const auto deadline = Clock::now() + kTimeout;
    while (!poll()) {
      if (Clock::now() > deadline) {
        ::kill(pid_, SIGKILL);
        ::waitpid(pid_, &status_, 0);
        done_ = true;
        ADD_FAILURE() << "cefm did not finish within the timeout: killed";
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  int kill_now() {
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status_, 0);
    done_ = true;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }
  std::string err() const { return read_text(log_.string() + ".err"); }

 private:
  fs::path log_;
  pid_t pid_ = -1;
  int status_ = 0;
  bool done_ = false;
};

std::set<std::string> listing(const fs::path& dir) {
  std::set<std::string> names;
  if (!fs::is_directory(dir)) return names;
  for (const auto& e : fs::directory_iterator(dir)) names.insert(e.path().filename().string());
  return names;
}

std::string joined(const std::set<std::string>& s) {
  std::string out;
  for (const auto& n : s) out += n + " ";
  return out;
}

// io::write_file_atomic's temporary name for `name`: `.<name>.tmp-<pid>-<n>`.
bool is_temporary_of(const std::string& file, const std::set<std::string>& outputs) {
  const size_t tmp = file.rfind(".tmp-");
  return file.size() > 1 && file[0] == '.' && tmp != std::string::npos && tmp > 1 &&
         outputs.count(file.substr(1, tmp - 1)) > 0;
}

// The JSON output less its timings, which differ from run to run.
json without_seconds(const std::string& text) {
  json j = json::parse(text, nullptr, false);
  if (j.is_object()) j.erase("seconds");
  return j;
}

// Each line of an NDJSON report, parsed; a line that does not parse fails the test.
std::vector<json> read_report(const fs::path& p) {
  std::vector<json> records;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    json j = json::parse(line, nullptr, false);
    EXPECT_FALSE(j.is_discarded()) << p << ": not JSON: " << line;
    if (!j.is_discarded()) records.push_back(j);
  }
  return records;
}

class BatchCrash : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(fs::exists(kCefm)) << kCefm << " is not built";
    std::string tmpl = (fs::temp_directory_path() / "cefm-batch-crash-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
    fs::create_directories(dir_ / "in");
  }
  void TearDown() override {
    std::error_code ec;
    if (!dir_.empty()) fs::remove_all(dir_, ec);
  }

  // Analytic meshes with parts, `copies` variants of each (different sizes and resolutions,
  // so different outputs), then the smallest PSB meshes when the data is present.
  void make_inputs(int copies, size_t psb_count) {
    for (int c = 0; c < copies; ++c) {
      const double s = 1.0 + 0.25 * c;
      const std::string k = std::to_string(c);
      add("g" + k + "_chain", concatenate({icosphere(3, s), icosphere(3, 0.6 * s,
                                                                         Vec3(2.5 * s, 0, 0))}));
      add("g" + k + "_torus", torus(2.0 * s, 0.6, 40 + 4 * c, 20));
      add("g" + k + "_lsolid", l_solid(5 + c));
      add("g" + k + "_box", box(1, 2 * s, 3, 6 + c));
    }
    const fs::path psb = test::data_path("psb/off");
    // Optional outside CI (the analytic meshes suffice); CI runs with every input.
    ASSERT_TRUE(psb_count == 0 || fs::is_directory(psb) || !test::in_ci())
        << psb << " is missing (required when CI is set)";
    if (psb_count > 0 && fs::is_directory(psb)) {
      std::vector<fs::path> files;
      for (const auto& e : fs::directory_iterator(psb)) {
        if (e.path().extension() == ".off") files.push_back(e.path());
      }
      std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
        const auto sa = fs::file_size(a), sb = fs::file_size(b);
        return sa != sb ? sa < sb : a < b;
      });
      files.resize(std::min(files.size(), psb_count));
      for (const fs::path& f : files) inputs_.push_back(f.string());
      psb_used_ = files.size();
    }
    std::sort(inputs_.begin(), inputs_.end());
    for (const std::string& in : inputs_) {
      for (const std::string& f : kFormats) outputs_.insert(fs::path(in).stem().string() + "." + f);
    }
  }
  void add(const std::string& name, const TriMesh& m) {
    const fs::path p = dir_ / "in" / (name + ".off");
    ASSERT_TRUE(write_off(p, m)) << p;
    inputs_.push_back(p.string());
  }

  std::vector<std::string> batch_args(const fs::path& out, const fs::path& report,
                                      const std::string& threads) {
    std::vector<std::string> a{"batch", "--out-dir", out.string(), "--format", "seg,ply,json",
                               "--threads", threads, "--report", report.string()};
    a.insert(a.end(), inputs_.begin(), inputs_.end());
    return a;
  }

  // Completed outputs in `dir`; fails on any name that is neither an expected output nor one
  // of write_file_atomic's temporaries, and counts the temporaries.
  std::set<std::string> completed(const fs::path& dir, size_t* temporaries) {
    std::set<std::string> done;
    for (const std::string& name : listing(dir)) {
      if (outputs_.count(name)) {
        done.insert(name);
      } else if (is_temporary_of(name, outputs_)) {
        if (temporaries) ++*temporaries;
      } else {
        ADD_FAILURE() << dir << " holds an unexpected file: " << name;
      }
    }
    return done;
  }

  // The clean run, on two threads, into dir_/clean: every output, no temporary.
  fs::path clean_run() {
    const fs::path clean = dir_ / "clean";
    Child run(batch_args(clean, dir_ / "clean.ndjson", "2"), dir_ / "clean");
    EXPECT_TRUE(run.started());
    EXPECT_EQ(run.wait(), 0) << run.err();
    size_t temporaries = 0;
    EXPECT_EQ(completed(clean, &temporaries), outputs_);
    EXPECT_EQ(temporaries, 0u);
    return clean;
  }

  // `name` in `out` equals the clean run's (the JSON record less its timings).
  static void expect_as_clean(const fs::path& out, const fs::path& clean, const std::string& name) {
    if (fs::path(name).extension() == ".json") {
      const json a = without_seconds(read_text(out / name));
      EXPECT_FALSE(a.is_discarded()) << name << " is not JSON";
      EXPECT_EQ(a, without_seconds(read_text(clean / name))) << name << " differs";
    } else {
      EXPECT_EQ(read_text(out / name), read_text(clean / name)) << name << " differs";
    }
  }

  fs::path dir_;
  std::vector<std::string> inputs_;
  std::set<std::string> outputs_;
  size_t psb_used_ = 0;
};

TEST_F(BatchCrash, KilledRunResumesToTheCleanRunsOutputs) {
  ASSERT_NO_FATAL_FAILURE(make_inputs(4, 8));
  ASSERT_GE(inputs_.size(), 12u);

  // The clean run, on two threads.
  const fs::path clean = dir_ / "clean";
  {
    Child run(batch_args(clean, dir_ / "clean.ndjson", "2"), dir_ / "clean");
    ASSERT_TRUE(run.started());
    ASSERT_EQ(run.wait(), 0) << run.err();
  }
  size_t clean_temporaries = 0;
  ASSERT_EQ(completed(clean, &clean_temporaries), outputs_);
  EXPECT_EQ(clean_temporaries, 0u);

  // The same batch on one thread, killed once some outputs exist and before all do. A run
  // that ends before the kill lands is tried again (at most three times).
  const fs::path out = dir_ / "out";
  std::set<std::string> before;
  size_t temporaries = 0;
  bool killed = false;
  for (int attempt = 0; attempt < 3 && !killed; ++attempt) {
    fs::remove_all(out);
    fs::remove(dir_ / "killed.ndjson");
    Child run(batch_args(out, dir_ / "killed.ndjson", "1"), dir_ / "killed");
    ASSERT_TRUE(run.started());
    const auto deadline = Clock::now() + kTimeout;
    for (;;) {
      ASSERT_LT(Clock::now(), deadline) << "no output appeared within the timeout";
      if (run.poll()) break;  // finished before the kill: try again
      size_t n = 0;
      for (const std::string& name : listing(out)) n += outputs_.count(name);
      // About a third done: enough inputs finished to be skipped, enough left to resume.
      if (n >= std::max(kFormats.size(), outputs_.size() / 3) && n < outputs_.size()) {
        EXPECT_EQ(run.kill_now(), 128 + SIGKILL);
        killed = true;
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
  }
  ASSERT_TRUE(killed) << "every attempt finished before it could be killed";
  before = completed(out, &temporaries);
  EXPECT_LT(before.size(), outputs_.size());
  std::printf("killed with %zu of %zu outputs written, %zu temporary file(s) left\n",
              before.size(), outputs_.size(), temporaries);
  // What is there is whole: equal to the clean run's.
  for (const std::string& name : before) {
    if (fs::path(name).extension() == ".json") {
      EXPECT_EQ(without_seconds(read_text(out / name)), without_seconds(read_text(clean / name)))
          << name << " is not complete";
    } else {
      EXPECT_EQ(read_text(out / name), read_text(clean / name)) << name << " is not complete";
    }
  }

  // Inputs whose every output was written: the resumed run must skip them.
  std::map<std::string, fs::file_time_type> finished;
  for (const std::string& in : inputs_) {
    const std::string stem = fs::path(in).stem().string();
    bool all = true;
    for (const std::string& f : kFormats) all = all && before.count(stem + "." + f) > 0;
    if (all) finished[in] = fs::last_write_time(out / (stem + ".seg"));
  }
  ASSERT_FALSE(finished.empty());

  // A temporary as a run killed inside write_file_atomic leaves it, and one of an output
  // that is not this batch's (another shard's, say), which must stay.
  const std::string first_stem = fs::path(inputs_.front()).stem().string();
  ASSERT_TRUE(write_text(out / ("." + first_stem + ".ply.tmp-999999-7"), "ply\npartial"));
  ASSERT_TRUE(write_text(out / ".other_shard.seg.tmp-12-0", "0\n"));

  {
    std::vector<std::string> args = batch_args(out, dir_ / "resumed.ndjson", "1");
    args.push_back("--skip-existing");
    Child run(args, dir_ / "resumed");
    ASSERT_TRUE(run.started());
    ASSERT_EQ(run.wait(), 0) << run.err();
    const std::string err = run.err();
    EXPECT_NE(err.find(std::to_string(finished.size()) + " skipped"), std::string::npos) << err;
    EXPECT_NE(err.find("temporary file(s) left by a killed run"), std::string::npos) << err;
  }

  // Exactly the outputs, plus the other batch's temporary; no temporary of this batch.
  std::set<std::string> expected = outputs_;
  expected.insert(".other_shard.seg.tmp-12-0");
  EXPECT_EQ(listing(out), expected) << joined(listing(out));

  for (const std::string& in : inputs_) {
    const std::string stem = fs::path(in).stem().string();
    for (const std::string& f : kFormats) {
      const std::string name = stem + "." + f;
      if (f == "json") {
        const json a = without_seconds(read_text(out / name));
        ASSERT_FALSE(a.is_discarded()) << name << " is not JSON";
        EXPECT_EQ(a, without_seconds(read_text(clean / name))) << name;
      } else {
        EXPECT_EQ(read_text(out / name), read_text(clean / name)) << name << " differs";
      }
    }
    auto mesh = io::read_mesh(in);
    ASSERT_TRUE(mesh) << in;
    const auto labels = io::read_seg((out / (stem + ".seg")).string());
    ASSERT_TRUE(labels) << stem << ".seg does not parse";
    EXPECT_EQ(labels.value().size(), static_cast<size_t>(mesh.value().input_faces)) << stem;
  }
  // Finished inputs were skipped: untouched, and absent from the resumed run's report.
  std::set<std::string> reported;
  for (const json& r : read_report(dir_ / "resumed.ndjson")) {
    reported.insert(r.value("input", ""));
    EXPECT_EQ(r.value("status", ""), "ok") << r.dump();
  }
  for (const auto& [in, when] : finished) {
    EXPECT_EQ(fs::last_write_time(out / (fs::path(in).stem().string() + ".seg")), when) << in;
    EXPECT_EQ(reported.count(in), 0u) << in << " was done again";
  }
  EXPECT_EQ(reported.size() + finished.size(), inputs_.size());
  // The killed run's report holds whole records only.
  for (const json& r : read_report(dir_ / "killed.ndjson")) EXPECT_EQ(r.value("status", ""), "ok");
  RecordProperty("psb_inputs", static_cast<int>(psb_used_));
  RecordProperty("written_before_kill", static_cast<int>(before.size()));
  RecordProperty("temporaries_after_kill", static_cast<int>(temporaries));
}

// The `segment` row of tests/bad_inputs/manifest.tsv for `file`: exit code and stderr text.
std::pair<int, std::string> manifest_row(const std::string& file) {
  std::ifstream in(kBadInputs / "manifest.tsv");
  std::string line;
  const std::string key = file + "\tsegment\t";
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    std::stringstream ss(line.substr(key.size()));
    std::string code, fragment;
    std::getline(ss, code, '\t');
    std::getline(ss, fragment, '\t');
    return {std::stoi(code), fragment};
  }
  return {-1, ""};
}

TEST_F(BatchCrash, BadFilesAreRecordedAndTheGoodOnesFinish) {
  ASSERT_NO_FATAL_FAILURE(make_inputs(1, 0));
  // Valid though odd (an open surface, a tetrahedron): these succeed.
  for (const char* f : {"tetra.off", "gltf_triangle_ok.gltf"}) {
    inputs_.push_back((kBadInputs / f).string());
  }
  const std::vector<std::string> bad = {"truncated_in_faces.off", "not_off.off",
                                        "ply_index_out_of_range.ply", "obj_nan.obj",
                                        "gltf_draco_required.gltf", "glb_bad_magic.glb"};
  std::vector<std::string> args{"batch", "--out-dir", (dir_ / "out").string(), "--format",
                                "seg,json", "--report", (dir_ / "r.ndjson").string(),
                                "--manifest", (dir_ / "list.txt").string()};
  {
    std::string list;
    for (const std::string& in : inputs_) list += in + "\n";
    for (const std::string& f : bad) list += (kBadInputs / f).string() + "\n";
    list += (dir_ / "in" / "no_such_mesh.off").string() + "\n";
    ASSERT_TRUE(write_text(dir_ / "list.txt", list));
  }
  Child run(args, dir_ / "mixed");
  ASSERT_TRUE(run.started());
  EXPECT_EQ(run.wait(), 1) << run.err();

  std::set<std::string> expected;
  for (const std::string& in : inputs_) {
    for (const char* f : {".seg", ".json"}) expected.insert(fs::path(in).stem().string() + f);
  }
  EXPECT_EQ(listing(dir_ / "out"), expected) << joined(listing(dir_ / "out"));

  std::map<std::string, json> by_input;
  for (const json& r : read_report(dir_ / "r.ndjson")) by_input[r.value("input", "")] = r;
  EXPECT_EQ(by_input.size(), inputs_.size() + bad.size() + 1);
  for (const std::string& in : inputs_) {
    ASSERT_TRUE(by_input.count(in)) << in << " is not in the report";
    EXPECT_EQ(by_input[in].value("status", ""), "ok") << by_input[in].dump();
    EXPECT_EQ(by_input[in]["outputs"].size(), 2u) << by_input[in].dump();
  }
  for (const std::string& f : bad) {
    const std::string in = (kBadInputs / f).string();
    const auto [code, fragment] = manifest_row(f);
    ASSERT_GE(code, 0) << f << " has no segment row in the manifest";
    ASSERT_TRUE(by_input.count(in)) << in << " is not in the report";
    const json& r = by_input[in];
    EXPECT_EQ(r.value("status", ""), "failed") << r.dump();
    EXPECT_EQ(r.value("exit_code", 0), code) << r.dump();
    const std::string error = r.value("error", "");
    EXPECT_NE(error.find(in), std::string::npos) << "the reason does not name the file: " << error;
    EXPECT_NE(error.find(fragment), std::string::npos) << "expected '" << fragment << "': " << error;
    EXPECT_TRUE(r["outputs"].empty()) << r.dump();
    EXPECT_NE(run.err().find(error), std::string::npos) << "not on stderr: " << error;
  }
  const std::string missing = (dir_ / "in" / "no_such_mesh.off").string();
  ASSERT_TRUE(by_input.count(missing));
  EXPECT_EQ(by_input[missing].value("status", ""), "failed");
  EXPECT_EQ(by_input[missing].value("exit_code", 0), 4);
  EXPECT_NE(by_input[missing].value("error", "").find("cannot open"), std::string::npos)
      << by_input[missing].dump();
}

// A temporary file whose writer is alive (it holds the file's lock, as write_file_atomic
// does from creation to rename) is not a killed run's: a batch starting meanwhile over the
// same folder and inputs leaves it alone, and still removes one nobody holds.
TEST_F(BatchCrash, RunningWritersTemporariesAreKept) {
  ASSERT_NO_FATAL_FAILURE(make_inputs(1, 0));
  const fs::path out = dir_ / "out";
  fs::create_directories(out);
  const std::string first = fs::path(inputs_.front()).stem().string();
  const std::string last = fs::path(inputs_.back()).stem().string();
  const fs::path live = out / ("." + first + ".seg.tmp-" + std::to_string(::getpid()) + "-0");
  const fs::path stale = out / ("." + last + ".ply.tmp-999999-3");
  ASSERT_TRUE(write_text(live, "0\n1\n"));
  ASSERT_TRUE(write_text(stale, "ply\npartial"));
  const int fd = ::open(live.c_str(), O_RDWR | O_CLOEXEC);
  ASSERT_GE(fd, 0);
  ASSERT_EQ(::flock(fd, LOCK_EX), 0);
  Child run(batch_args(out, dir_ / "r.ndjson", "2"), dir_ / "run");
  ASSERT_TRUE(run.started());
  const int code = run.wait();
  ::close(fd);
  EXPECT_EQ(code, 0) << run.err();
  EXPECT_TRUE(fs::exists(live)) << "the running writer's temporary file was removed";
  EXPECT_EQ(read_text(live), "0\n1\n");
  EXPECT_FALSE(fs::exists(stale)) << "the killed run's temporary file was kept";
  EXPECT_NE(run.err().find("removed 1 temporary file(s)"), std::string::npos) << run.err();
  size_t temporaries = 0;
  EXPECT_EQ(completed(out, &temporaries), outputs_);
  EXPECT_EQ(temporaries, 1u);  // the live one
}

// Several `cefm batch` processes over one output folder and the same inputs at once: one
// run does every input; two more do halves of them (--shard 0/2 and 1/2, one with
// --skip-existing); meanwhile yet others start over the whole list (with and without
// --skip-existing and shards), each looking for temporaries left by killed runs as it
// starts, and are killed a moment later (as a cluster's pre-empted jobs are). The three
// complete runs succeed; a last run with --skip-existing finishes what the killed ones left,
// and the folder equals a clean run's, every output whole, no temporary file left.
TEST_F(BatchCrash, ConcurrentRunsOverOneFolderEqualACleanRun) {
  ASSERT_NO_FATAL_FAILURE(make_inputs(4, 8));
  const fs::path clean = clean_run();
  ASSERT_FALSE(HasFatalFailure());
  const fs::path out = dir_ / "out";
  std::vector<std::unique_ptr<Child>> complete;
  const std::vector<std::vector<std::string>> halves = {{"--shard", "0/2"},
                                                        {"--shard", "1/2", "--skip-existing"}};
  complete.push_back(
      std::make_unique<Child>(batch_args(out, dir_ / "whole.ndjson", "1"), dir_ / "whole"));
  for (size_t h = 0; h < halves.size(); ++h) {
    std::vector<std::string> args =
        batch_args(out, dir_ / ("half" + std::to_string(h) + ".ndjson"), "1");
    args.insert(args.end(), halves[h].begin(), halves[h].end());
    complete.push_back(std::make_unique<Child>(args, dir_ / ("half" + std::to_string(h))));
  }
  for (const auto& c : complete) ASSERT_TRUE(c->started());
  const std::vector<std::vector<std::string>> variants = {
      {"--skip-existing"}, {}, {"--shard", "2/3"}, {"--shard", "0/3", "--skip-existing"}};
  int killed = 0;
  for (int k = 0; !complete.front()->poll() && k < 400; ++k) {
    std::vector<std::string> args =
        batch_args(out, dir_ / ("killed" + std::to_string(k) + ".ndjson"), "1");
    const auto& v = variants[static_cast<size_t>(k) % variants.size()];
    args.insert(args.end(), v.begin(), v.end());
    Child other(args, dir_ / ("killed" + std::to_string(k)));
    ASSERT_TRUE(other.started());
    std::this_thread::sleep_for(std::chrono::milliseconds(10 + (k * 37) % 90));
    other.kill_now();
    ++killed;
  }
  for (size_t c = 0; c < complete.size(); ++c) {
    EXPECT_EQ(complete[c]->wait(), 0) << "complete run " << c << ":\n" << complete[c]->err();
  }
  std::printf("%d runs started and killed while the whole run went on\n", killed);
  EXPECT_GE(killed, 10) << "the whole run ended before the others could overlap it";
  const std::vector<json> records = read_report(dir_ / "whole.ndjson");
  EXPECT_EQ(records.size(), inputs_.size());
  for (const json& r : records) EXPECT_EQ(r.value("status", ""), "ok") << r.dump();
  std::vector<std::string> args = batch_args(out, dir_ / "last.ndjson", "2");
  args.push_back("--skip-existing");
  Child last(args, dir_ / "last");
  ASSERT_TRUE(last.started());
  EXPECT_EQ(last.wait(), 0) << last.err();
  size_t temporaries = 0;
  EXPECT_EQ(completed(out, &temporaries), outputs_);
  EXPECT_EQ(temporaries, 0u);
  for (const std::string& name : outputs_) expect_as_clean(out, clean, name);
  RecordProperty("killed_runs", killed);
}

// The outputs under a file-size limit (RLIMIT_FSIZE, SIGXFSZ at its default action): an
// input any of whose outputs the limit cuts is recorded as failed with exit code 4 and the
// output's name, and the batch goes on; what is written is whole, no temporary is left.
TEST_F(BatchCrash, FileSizeLimitFailsTheInputsItCuts) {
  ASSERT_NO_FATAL_FAILURE(make_inputs(1, 0));
  const fs::path clean = clean_run();
  ASSERT_FALSE(HasFatalFailure());
  const rlim_t limit = 40000;
  // Which inputs must fail: those with an output the clean run made larger than the limit.
  std::set<std::string> too_large;
  for (const std::string& in : inputs_) {
    const std::string stem = fs::path(in).stem().string();
    for (const std::string& f : kFormats) {
      if (fs::file_size(clean / (stem + "." + f)) > limit) too_large.insert(in);
    }
  }
  ASSERT_FALSE(too_large.empty());
  ASSERT_LT(too_large.size(), inputs_.size());
  const fs::path out = dir_ / "out";
  ChildOptions limited;
  limited.file_size_limit = limit;
  Child run(batch_args(out, dir_ / "r.ndjson", "2"), dir_ / "limited", limited);
  ASSERT_TRUE(run.started());
  EXPECT_EQ(run.wait(), 1) << run.err();
  size_t temporaries = 0;
  const std::set<std::string> written = completed(out, &temporaries);
  EXPECT_EQ(temporaries, 0u);
  for (const std::string& name : written) expect_as_clean(out, clean, name);
  const std::vector<json> records = read_report(dir_ / "r.ndjson");
  EXPECT_EQ(records.size(), inputs_.size());
  for (const json& r : records) {
    const std::string in = r.value("input", "");
    const std::string stem = fs::path(in).stem().string();
    if (too_large.count(in)) {
      EXPECT_EQ(r.value("status", ""), "failed") << r.dump();
      EXPECT_EQ(r.value("exit_code", 0), 4) << r.dump();
      const std::string error = r.value("error", "");
      EXPECT_NE(error.find((out / stem).string() + "."), std::string::npos) << error;
      EXPECT_NE(error.find("cannot write: File too large"), std::string::npos) << error;
    } else {
      EXPECT_EQ(r.value("status", ""), "ok") << r.dump();
      for (const std::string& f : kFormats) EXPECT_TRUE(written.count(stem + "." + f)) << stem;
    }
  }
}

// A full disk for real, where a small tmpfs can be mounted (a private mount namespace, as
// root; elsewhere the test skips: the file-size limit and /dev/full tests cover the same
// failures on every machine). The output folder holds 96 KiB, less than the outputs need.
TEST_F(BatchCrash, FullTmpfsFailsInputsCleanly) {
  ASSERT_NO_FATAL_FAILURE(make_inputs(1, 0));
  const fs::path clean = clean_run();
  ASSERT_FALSE(HasFatalFailure());
  uintmax_t total = 0;
  for (const std::string& name : outputs_) total += fs::file_size(clean / name);
  ASSERT_GT(total, 96u * 1024) << "the outputs would fit";
  const fs::path out = dir_ / "small", copy = dir_ / "copy";
  fs::create_directories(out);
  fs::create_directories(copy);
  ChildOptions tmpfs;
  tmpfs.wrapper = {"unshare",
                   "-m",
                   "sh",
                   "-c",
                   "mount -t tmpfs -o size=96k cefm-test '" + out.string() + "' || exit 99; " +
                       "\"$@\"; rc=$?; cp -a '" + out.string() + "'/. '" + copy.string() +
                       "'/ || exit 98; exit $rc",
                   "sh"};
  Child run(batch_args(out, dir_ / "r.ndjson", "2"), dir_ / "tmpfs", tmpfs);
  ASSERT_TRUE(run.started());
  const int code = run.wait();
  if (code == 99 || code == 127) GTEST_SKIP() << "no tmpfs can be mounted here: " << run.err();
  EXPECT_EQ(code, 1) << run.err();
  size_t temporaries = 0;
  const std::set<std::string> written = completed(copy, &temporaries);
  EXPECT_EQ(temporaries, 0u);
  for (const std::string& name : written) expect_as_clean(copy, clean, name);
  size_t ok = 0, failed = 0;
  for (const json& r : read_report(dir_ / "r.ndjson")) {
    const std::string stem = fs::path(r.value("input", "")).stem().string();
    if (r.value("status", "") == "ok") {
      ++ok;
      for (const std::string& f : kFormats) EXPECT_TRUE(written.count(stem + "." + f)) << stem;
    } else {
      ++failed;
      EXPECT_EQ(r.value("exit_code", 0), 4) << r.dump();
      const std::string error = r.value("error", "");
      EXPECT_NE(error.find((out / stem).string() + "."), std::string::npos) << error;
      EXPECT_NE(error.find("No space left on device"), std::string::npos) << error;
    }
  }
  EXPECT_EQ(ok + failed, inputs_.size());
  EXPECT_GE(failed, 1u);
  std::printf("96 KiB tmpfs: %zu inputs written, %zu failed\n", ok, failed);
}

}  // namespace
}  // namespace cefm

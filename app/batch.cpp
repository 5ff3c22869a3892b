#include "app/batch.h"

#include "io/writers.h"
#include "app/cli.h"
#include "app/flow.h"
#include "app/segment_job.h"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <set>

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool supported_mesh(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".off" || ext == ".obj" || ext == ".ply" || ext == ".gltf" || ext == ".glb";
}

std::optional<long> env_number(const char* name) {
  const char* s = std::getenv(name);
  if (s == nullptr || *s == '\0') return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (*end != '\0') return std::nullopt;
  return v;
}

std::string output_path(const BatchOptions& o, const std::string& input, const std::string& fmt) {
  return (fs::path(o.out_dir) / (fs::path(input).stem().string() + "." + fmt)).string();
}

// Progress on a terminal: done/total, meshes per second, estimated time left.
class Progress {
 public:
  Progress(size_t total, bool enabled) : total_(total), enabled_(enabled && isatty(2)) {}
  void tick() {
    if (!enabled_) return;
    ++done_;
    const double s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    const double rate = s > 0 ? static_cast<double>(done_) / s : 0.0;
    const double eta = rate > 0 ? static_cast<double>(total_ - done_) / rate : 0.0;
    std::fprintf(stderr, "\r[%zu/%zu] %.2f meshes/s, %.0f s left   ", done_, total_, rate, eta);
    if (done_ == total_) std::fprintf(stderr, "\n");
  }

 private:
  size_t total_, done_ = 0;
  bool enabled_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

// io::write_file_atomic writes `<dir>/.<name>.tmp-<pid>-<n>` and renames it to <name>; a
// run killed between the two leaves the temporary behind. Removes those whose <name> is one
// of this shard's outputs: each output name belongs to one shard, so no other run is writing
// them. Returns how many were removed.
size_t remove_stale_temporaries(const BatchOptions& o, const std::vector<std::string>& inputs) {
  std::set<std::string> names;
  for (const std::string& input : inputs) {
    const std::string stem = fs::path(input).stem().string();
    for (const std::string& f : o.formats) names.insert(stem + "." + f);
    if (std::find(o.formats.begin(), o.formats.end(), "obj") != o.formats.end()) {
      names.insert(stem + ".mtl");
    }
  }
  auto is_digits = [](const std::string& s) {
    return !s.empty() && std::all_of(s.begin(), s.end(), [](unsigned char c) {
      return std::isdigit(c) != 0;
    });
  };
  size_t removed = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator(o.out_dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    const std::string file = it->path().filename().string();
    const size_t tmp = file.rfind(".tmp-");
    if (file.size() < 2 || file[0] != '.' || tmp == std::string::npos || tmp < 2) continue;
    const std::string rest = file.substr(tmp + 5);
    const size_t dash = rest.find('-');
    if (dash == std::string::npos || !is_digits(rest.substr(0, dash)) ||
        !is_digits(rest.substr(dash + 1))) {
      continue;
    }
    if (names.count(file.substr(1, tmp - 1)) == 0) continue;
    std::error_code rm;
    if (fs::remove(it->path(), rm)) ++removed;
  }
  return removed;
}

}  // namespace

std::vector<std::string> collect_inputs(const std::vector<std::string>& inputs,
                                        const std::string& manifest) {
  std::vector<std::string> paths;
  auto add = [&](const std::string& p) {
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      for (auto it = fs::recursive_directory_iterator(p, ec); !ec && it != fs::end(it);
           it.increment(ec)) {
        if (it->is_regular_file(ec) && supported_mesh(it->path())) paths.push_back(it->path().string());
      }
      if (ec) throw JobError(kExitIo, p + ": cannot list folder: " + ec.message());
    } else {
      // Missing files are kept: they fail as that input's own error, not the batch's.
      paths.push_back(p);
    }
  };
  for (const std::string& p : inputs) add(p);
  if (!manifest.empty()) {
    std::ifstream file;
    std::istream* in = &std::cin;
    if (manifest != "-") {
      file.open(manifest);
      if (!file) throw JobError(kExitIo, manifest + ": cannot open manifest");
      in = &file;
    }
    std::string line;
    while (std::getline(*in, line)) {
      while (!line.empty() && (line.back() == '\r' || line.back() == ' ')) line.pop_back();
      if (line.empty() || line[0] == '#') continue;
      add(line);
    }
  }
  std::sort(paths.begin(), paths.end());
  paths.erase(std::unique(paths.begin(), paths.end()), paths.end());
  if (paths.empty()) throw JobError(kExitUsage, "batch: no input meshes");
  return paths;
}

Shard parse_shard(const std::string& text) {
  const auto slash = text.find('/');
  Shard s;
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    size_t a = 0, b = 0;
    s.index = std::stoi(text.substr(0, slash), &a);
    s.count = std::stoi(text.substr(slash + 1), &b);
    if (a != slash || b != text.size() - slash - 1) throw std::invalid_argument("junk");
  } catch (const std::exception&) {
    throw JobError(kExitUsage, "--shard takes I/N (0-based I), not '" + text + "'");
  }
  if (s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw JobError(kExitUsage, "--shard " + text + ": need 0 <= I < N");
  }
  return s;
}

Shard shard_from_environment(int count) {
  Shard s;
  if (auto id = env_number("SLURM_ARRAY_TASK_ID")) {
    auto n = env_number("SLURM_ARRAY_TASK_COUNT");
    const auto lo = env_number("SLURM_ARRAY_TASK_MIN");
    const auto hi = env_number("SLURM_ARRAY_TASK_MAX");
    if (!n && lo && hi) n = *hi - *lo + 1;
    const long base = lo ? *lo : 0;
    if (count > 0) n = count;
    if (n && *n > 0) return parse_shard(std::to_string(*id - base) + "/" + std::to_string(*n));
  }
  for (const char* name : {"JOB_COMPLETION_INDEX", "AWS_BATCH_JOB_ARRAY_INDEX"}) {
    if (auto id = env_number(name)) {
      if (count <= 0) {
        throw JobError(kExitUsage, std::string(name) + " is set: give --shard-count N");
      }
      return parse_shard(std::to_string(*id) + "/" + std::to_string(count));
    }
  }
  return s;
}

int run_batch(const BatchOptions& o) {
  std::vector<std::string> all = collect_inputs(o.inputs, o.manifest);
  const Shard shard = o.shard ? *o.shard : shard_from_environment(o.shard_count);
  std::vector<std::string> inputs;
  for (size_t i = 0; i < all.size(); ++i) {
    if (static_cast<int>(i % static_cast<size_t>(shard.count)) == shard.index) inputs.push_back(all[i]);
  }
  // Largest files first (longest processing time first): a big mesh that started last would
  // keep one core busy while the others idle. Which inputs a shard takes, and every output,
  // do not depend on this order.
  {
    std::vector<std::pair<uintmax_t, std::string>> sized;
    sized.reserve(inputs.size());
    for (std::string& input : inputs) {
      std::error_code size_ec;
      const uintmax_t bytes = fs::file_size(input, size_ec);
      sized.emplace_back(size_ec ? 0 : bytes, std::move(input));
    }
    std::stable_sort(sized.begin(), sized.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    for (size_t i = 0; i < sized.size(); ++i) inputs[i] = std::move(sized[i].second);
  }
  for (const std::string& f : o.formats) {
    if (f != "seg" && f != "ply" && f != "obj" && f != "glb" && f != "json") {
      throw JobError(kExitUsage, "--format: unknown format '" + f + "' (seg ply obj glb json)");
    }
  }
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw JobError(kExitIo, o.out_dir + ": cannot create folder: " + ec.message());
  if (const size_t stale = remove_stale_temporaries(o, inputs); stale > 0 && !o.quiet) {
    std::cerr << "cefm: batch: removed " << stale << " temporary file(s) left by a killed run\n";
  }

  std::FILE* report = nullptr;
  if (!o.report.empty()) {
    report = std::fopen(o.report.c_str(), "a");
    if (report == nullptr) throw JobError(kExitIo, o.report + ": cannot open report for appending");
  }
  std::mutex report_mutex;
  size_t failed = 0, skipped = 0;
  Progress progress(inputs.size(), !o.quiet);
  // Each record is one write of one line, so a killed run leaves whole records only.
  auto record = [&](const json& j) {
    std::lock_guard<std::mutex> lock(report_mutex);
    if (report != nullptr) {
      const std::string line = j.dump() + "\n";
      std::fwrite(line.data(), 1, line.size(), report);
      std::fflush(report);
    }
    progress.tick();
  };

  auto all_exist = [&](const std::string& input) {
    for (const std::string& f : o.formats) {
      if (!fs::exists(output_path(o, input, f))) return false;
    }
    return true;
  };
  auto filter = [&](size_t, const std::string& input) {
    if (!o.skip_existing || !all_exist(input)) return true;
    std::lock_guard<std::mutex> lock(report_mutex);
    ++skipped;
    return false;
  };

  FlowOptions flow;
  flow.params = o.params;
  flow.stage = o.stage;
  flow.max_in_flight = o.max_in_flight;
  run_flow(inputs, flow, [&](MeshOutcome& out) {
    json j{{"input", out.input}};
    std::vector<std::string> written;
    if (out.ok) {
      try {
        for (const std::string& f : o.formats) {
          const std::string path = output_path(o, out.input, f);
          write_output(out.job, o.params, path, o.gltf);
          written.push_back(path);
        }
      } catch (const JobError& e) {
        out.ok = false;
        out.exit_code = e.exit_code();
        out.error = e.what();
      }
    }
    j["outputs"] = written;
    if (out.ok) {
      j["status"] = "ok";
      j["faces"] = out.job.loaded.input_faces;
      j["parts"] = out.job.segmentation.num_parts;
      j["seconds"] = out.job.seconds;
      j["warnings"] = out.job.warnings;
    } else {
      j["status"] = "failed";
      j["exit_code"] = out.exit_code;
      j["error"] = out.error;
      std::lock_guard<std::mutex> lock(report_mutex);
      ++failed;
      std::cerr << "cefm: batch: " << out.error << "\n";
    }
    record(j);
  }, filter);
  if (report != nullptr) std::fclose(report);
  if (!o.quiet) {
    std::cerr << "cefm: batch: " << inputs.size() - failed - skipped << " done, " << skipped
              << " skipped, " << failed << " failed (shard " << shard.index << "/" << shard.count
              << ")\n";
  }
  return failed > 0 ? kExitSomeFailed : kExitOk;
}

int merge_reports(const std::vector<std::string>& reports, const std::string& out) {
  std::map<std::string, std::string> by_input;
  size_t bad = 0;
  for (const std::string& path : reports) {
    std::ifstream in(path);
    if (!in) throw JobError(kExitIo, path + ": cannot open report");
    std::string line;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      try {
        const json j = json::parse(line);
        by_input[j.at("input").get<std::string>()] = j.dump();
      } catch (const json::exception&) {
        ++bad;  // a line cut short by a killed run
      }
    }
  }
  std::string text;
  size_t failed = 0;
  for (const auto& [input, line] : by_input) {
    text += line + "\n";
    if (line.find("\"status\":\"failed\"") != std::string::npos) ++failed;
  }
  if (out.empty()) {
    std::cout << text;
  } else {
    const io::Status s = io::write_file_atomic(out, text);
    if (!s) throw JobError(kExitIo, s.error().message());
  }
  std::cerr << "cefm: report merge: " << by_input.size() << " inputs, " << failed << " failed";
  if (bad > 0) std::cerr << ", " << bad << " unreadable lines skipped";
  std::cerr << "\n";
  return failed > 0 ? kExitSomeFailed : kExitOk;
}

}  // namespace cefm

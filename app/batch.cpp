// `cefm batch` (many inputs, one process, every core busy; shards for many machines) and
// `cefm report merge` (shard reports joined).
#include "app/batch.h"

#include <cefm/batch.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "app/cli.h"
#include "app/command.h"
#include "io/writers.h"

namespace cefm {
namespace {

using nlohmann::json;

std::optional<long> env_number(const char* name) {
  const char* s = std::getenv(name);
  if (s == nullptr || *s == '\0') return std::nullopt;
  char* end = nullptr;
  const long v = std::strtol(s, &end, 10);
  if (*end != '\0') return std::nullopt;
  return v;
}

// Progress on a terminal: done/total, meshes per second, estimated time left.
class ProgressLine {
 public:
  ProgressLine(size_t total, bool enabled) : total_(total), enabled_(enabled && isatty(2)) {}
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

struct BatchArgs {
  BatchOptions options;
  std::string stage = "full", clusters, shard, formats = "seg";
  std::vector<std::string> overrides;
  PartCounts counts;
  int shard_count = 0;
  int threads = 0;
  bool quiet = false;
};

std::vector<std::string> split_formats(const std::string& text) {
  std::vector<std::string> out;
  for (size_t start = 0; start <= text.size();) {
    const size_t comma = std::min(text.find(',', start), text.size());
    if (comma > start) out.push_back(text.substr(start, comma - start));
    start = comma + 1;
  }
  return out;
}

int run_batch(BatchArgs& a) {
  BatchOptions& o = a.options;
  o.params = params_from(a.overrides, a.clusters, a.counts);
  o.stage = parse_stage(a.stage);
  o.formats = split_formats(a.formats);
  const Shard shard =
      a.shard.empty() ? shard_from_environment(a.shard_count) : parse_shard(a.shard);
  o.shard_index = shard.index;
  o.shard_count = shard.count;
  const auto control = limit_threads(a.threads);
  // Folders and the manifest (which may be standard input) are read once, here.
  o.inputs = collect_inputs(o.inputs, o.manifest);
  o.manifest.clear();
  // The total for the progress line: this shard's share of the inputs.
  const size_t all = o.inputs.size();
  const size_t mine = all / static_cast<size_t>(shard.count) +
                      (static_cast<size_t>(shard.index) < all % static_cast<size_t>(shard.count));
  ProgressLine progress(mine, !a.quiet);
  const BatchSummary summary = batch(o, [&](const BatchRecord& r) {
    if (r.status != "ok") std::cerr << "cefm: batch: " << r.error << "\n";
    progress.tick();
  });
  if (summary.removed_temporaries > 0 && !a.quiet) {
    std::cerr << "cefm: batch: removed " << summary.removed_temporaries
              << " temporary file(s) left by a killed run\n";
  }
  if (!a.quiet) {
    std::cerr << "cefm: batch: " << summary.done << " done, " << summary.skipped << " skipped, "
              << summary.failed << " failed (shard " << shard.index << "/" << shard.count << ")\n";
  }
  return summary.failed > 0 ? kExitSomeFailed : kExitOk;
}

}  // namespace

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
    throw Error(Error::Kind::kUsage, "--shard takes I/N (0-based I), not '" + text + "'");
  }
  if (s.count < 1 || s.index < 0 || s.index >= s.count) {
    throw Error(Error::Kind::kUsage, "--shard " + text + ": need 0 <= I < N");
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
        throw Error(Error::Kind::kUsage, std::string(name) + " is set: give --shard-count N");
      }
      return parse_shard(std::to_string(*id) + "/" + std::to_string(count));
    }
  }
  return s;
}

int merge_reports(const std::vector<std::string>& reports, const std::string& out) {
  std::map<std::string, std::string> by_input;
  size_t bad = 0;
  for (const std::string& path : reports) {
    std::ifstream in(path);
    if (!in) throw Error(Error::Kind::kIo, path + ": cannot open report");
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
    if (!s) throw Error(Error::Kind::kIo, s.error().message());
  }
  std::cerr << "cefm: report merge: " << by_input.size() << " inputs, " << failed << " failed";
  if (bad > 0) std::cerr << ", " << bad << " unreadable lines skipped";
  std::cerr << "\n";
  return failed > 0 ? kExitSomeFailed : kExitOk;
}

Command batch_command(CLI::App& parent) {
  auto a = std::make_shared<BatchArgs>();
  BatchOptions& o = a->options;
  CLI::App* batch =
      parent.add_subcommand("batch", "Segment many meshes: folders, manifests, shards");
  batch->add_option("INPUT", o.inputs, "Mesh files or folders (searched recursively)");
  batch->add_option("--manifest", o.manifest, "File of input paths, one a line ('-': stdin)");
  batch->add_option("--out-dir", o.out_dir, "Output folder: <stem>.<format>")->required();
  batch->add_option("--format", a->formats, "Comma-separated: seg,ply,obj,glb,json (default seg)");
  batch
      ->add_option("--threads", a->threads,
                   "Worker threads (default: SLURM_CPUS_PER_TASK, else all cores)")
      ->check(kThreadRange);
  batch->add_option("--shard", a->shard,
                    "I/N: take inputs whose sorted position is I mod N (default: from "
                    "SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX, AWS_BATCH_JOB_ARRAY_INDEX)");
  batch
      ->add_option("--shard-count", a->shard_count,
                   "N for JOB_COMPLETION_INDEX / AWS_BATCH_JOB_ARRAY_INDEX sharding")
      ->check(CLI::Range(1, 1000000));
  batch->add_flag("--skip-existing", o.skip_existing, "Skip inputs whose outputs all exist");
  batch->add_option("--report", o.report, "Append one NDJSON record per input to FILE");
  batch->add_flag("--quiet", a->quiet, "No progress on stderr");
  batch->add_option("--in-flight", o.max_in_flight, "Meshes loaded at once (default 4)")
      ->check(CLI::Range(1, 1024));
  batch->add_option("--stage", a->stage, "initial or full (default)")
      ->check(CLI::IsMember({"initial", "full"}));
  batch->add_option("--clusters", a->clusters, "GMM components: a number, or auto (BIC)");
  add_part_count_options(*batch, a->counts);
  batch->add_option("--param", a->overrides, "Override a parameter (repeatable)");
  batch->add_flag("--color-parts", o.write.color_parts, "glTF output: COLOR_0 per part");
  batch->add_flag("--primitive-per-part", o.write.primitive_per_part,
                  "glTF output: one primitive per part");
  batch->add_flag("--node-per-part", o.write.node_per_part,
                  "glTF output: one child node and mesh per part; not with --primitive-per-part");
  add_read_options(batch, o.read);
  return {batch, [a] { return run_batch(*a); }};
}

Command report_command(CLI::App& parent) {
  auto inputs = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  CLI::App* report = parent.add_subcommand("report", "Work with batch reports");
  report->require_subcommand(1);
  CLI::App* merge = report->add_subcommand("merge", "Join NDJSON shard reports into one");
  merge->add_option("REPORT", *inputs, "Reports to join")->required();
  merge->add_option("-o,--output", *out, "Merged report (default: stdout)");
  return {merge, [inputs, out] { return merge_reports(*inputs, *out); }};
}

}  // namespace cefm

// `cefm psb BENCHMARK_DIR -o RESULTS_DIR`: segment and score the Princeton Segmentation
// Benchmark's models (src/eval/psb.h), or score its human segmentations against each other.
#include "eval/psb.h"

#include <cefm/mesh.h>
#include <cefm/segment.h>

#include <iostream>
#include <stdexcept>

#include "app/cli.h"
#include "app/command.h"
#include "io/writers.h"

namespace cefm {
namespace {

struct PsbArgs {
  std::string benchmark;
  std::string results;
  std::string ids;
  std::string stage = "full";
  std::string clusters;
  std::vector<std::string> overrides;
  bool reuse = false;
  bool human = false;
  bool json = false;
  int threads = 0;
};

PsbRun run_benchmark(const PsbArgs& a, const Params& params) {
  PsbOptions options;
  options.benchmark_dir = a.benchmark;
  options.results_dir = a.results;
  options.ids = a.ids;
  options.reuse = a.reuse;
  options.human = a.human;
  SegmentOptions so;
  so.stage = parse_stage(a.stage);
  try {
    return run_psb(options, [&](const std::string& off) {
      return segment(read_mesh(off), params, so).labels;
    });
  } catch (const std::invalid_argument& e) {
    throw Error(Error::Kind::kUsage, e.what());
  } catch (const std::runtime_error& e) {
    throw Error(Error::Kind::kIo, e.what());
  }
}

int run_psb_command(const PsbArgs& a) {
  const Params params = params_from(a.overrides, a.clusters);
  if (!a.human && a.results.empty()) {
    throw Error(Error::Kind::kUsage, "psb: -o RESULTS_DIR is required");
  }
  const auto control = limit_threads(a.threads);
  const PsbRun run = run_benchmark(a, params);
  const std::string summary = psb_summary_json(run);
  if (!a.results.empty()) {
    const io::Status s = io::write_file_atomic(a.results + "/summary.json", summary + "\n");
    if (!s) throw Error(Error::Kind::kIo, s.error().message());
  }
  std::cout << (a.json ? summary + "\n" : format_psb_table(run));
  for (const PsbModelResult& m : run.models) {
    if (!m.ok()) std::cerr << "cefm: psb: model " << m.id << ": " << m.error << "\n";
  }
  return run.failed > 0 ? kExitSomeFailed : kExitOk;
}

}  // namespace

Command psb_command(CLI::App& parent) {
  auto a = std::make_shared<PsbArgs>();
  CLI::App* psb = parent.add_subcommand(
      "psb", "Run the Princeton Segmentation Benchmark: segment, score, average");
  psb->add_option("BENCHMARK_DIR", a->benchmark,
                  "Benchmark folder (data/off + data/seg/Benchmark, or off/ + seg/)")
      ->required();
  psb->add_option("-o,--output", a->results, "Results folder: <id>.seg and summary.json");
  psb->add_option("--ids", a->ids, "Model ids, e.g. 1-4,21-24 (default: all)");
  psb->add_flag("--reuse", a->reuse, "Score the .seg files already in the results folder");
  psb->add_flag("--human", a->human, "Score the human segmentations against each other");
  psb->add_flag("--json", a->json, "Print summary.json instead of the table");
  psb->add_option("--stage", a->stage, "initial or full (default)")
      ->check(CLI::IsMember({"initial", "full"}));
  psb->add_option("--clusters", a->clusters, "GMM components: a number, or auto (BIC)");
  psb->add_option("--param", a->overrides, "Override a parameter (repeatable)");
  psb->add_option("--threads", a->threads, "Worker threads (default: all cores)")
      ->check(kThreadRange);
  return {psb, [a] { return run_psb_command(*a); }};
}

}  // namespace cefm

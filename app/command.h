// One subcommand of `cefm`: each app/<name>.cpp registers its options on the parent CLI11 app
// and returns how to run it once parsed. The helpers below are shared by several of them.
#pragma once

#include <cefm/mesh.h>
#include <cefm/params.h>
#include <cefm/segment.h>
#include <tbb/global_control.h>

#include <CLI/CLI.hpp>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace cefm {

struct Command {
  CLI::App* app = nullptr;   // the subcommand, parsed or not
  std::function<int()> run;  // runs it; returns the exit code or throws cefm::Error
};

Command info_command(CLI::App& parent);
Command segment_command(CLI::App& parent);
Command batch_command(CLI::App& parent);
Command report_command(CLI::App& parent);
Command eval_command(CLI::App& parent);
Command psb_command(CLI::App& parent);
Command render_command(CLI::App& parent);
Command sheet_command(CLI::App& parent);
Command view_command(CLI::App& parent);

// Threads: `threads` when positive, else SLURM_CPUS_PER_TASK when set, else every core (no
// limit). The limit holds while the returned object lives.
std::unique_ptr<tbb::global_control> limit_threads(int threads);

// `--parts N`, `--min-parts A`, `--max-parts B` (0: not given): MergeParams::parts,
// min_parts and max_parts, which cut the final merge's hierarchy elsewhere.
struct PartCounts {
  int parts = 0, min_parts = 0, max_parts = 0;
};
void add_part_count_options(CLI::App& app, PartCounts& counts);

// The parameters from `--param stage.name=value` overrides, `--clusters auto|N` and the part
// counts (which win over merge.parts / min_parts / max_parts overrides); throws cefm::Error
// (kUsage) naming a bad one, e.g. --min-parts above --max-parts.
Params params_from(const std::vector<std::string>& overrides, const std::string& clusters,
                   const PartCounts& counts = {});

// "initial" or "full" (CLI11 checks the value).
Stage parse_stage(const std::string& name);

// The options of every subcommand that reads meshes: --allow-external-uris.
void add_read_options(CLI::App* app, ReadOptions& options);

// What --threads takes: 0 (the default: SLURM_CPUS_PER_TASK or every core) to 4096.
inline const CLI::Range kThreadRange(0, 4096);

}  // namespace cefm

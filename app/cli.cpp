// `cefm`: the subcommands in the order --help lists them, and the mapping of failures to exit
// codes. Errors go to stderr, results to stdout.
#include "app/cli.h"

#include <cefm/version.h>

#include <cstdlib>
#include <exception>
#include <iostream>
#include <limits>
#include <string>

#include "app/command.h"

namespace cefm {

std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads <= 0) {
    if (const char* s = std::getenv("SLURM_CPUS_PER_TASK")) threads = std::atoi(s);
  }
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<size_t>(threads));
}

void add_part_count_options(CLI::App& app, PartCounts& c) {
  app.add_option("--parts", c.parts,
                 "Exactly N parts where the mesh allows (a cut of the merge hierarchy)")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
  app.add_option("--min-parts", c.min_parts, "At least A parts (undoes the last merges)")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
  app.add_option("--max-parts", c.max_parts,
                 "At most B parts (merges on, also between separate pieces by proximity)")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
}

Params params_from(const std::vector<std::string>& overrides, const std::string& clusters,
                   const PartCounts& counts) {
  Params params;
  for (const std::string& o : overrides) set_param(params, o);
  if (counts.parts > 0 && (counts.min_parts > 0 || counts.max_parts > 0)) {
    throw Error(Error::Kind::kUsage, "--parts cannot be combined with --min-parts or --max-parts");
  }
  if (counts.min_parts > 0 && counts.max_parts > 0 && counts.min_parts > counts.max_parts) {
    throw Error(Error::Kind::kUsage, "--min-parts " + std::to_string(counts.min_parts) +
                                         " exceeds --max-parts " +
                                         std::to_string(counts.max_parts));
  }
  if (counts.parts > 0 || counts.min_parts > 0 || counts.max_parts > 0) {
    params.merge.parts = counts.parts;
    params.merge.min_parts = counts.min_parts;
    params.merge.max_parts = counts.max_parts;
  }
  if (!clusters.empty()) {
    if (clusters == "auto") {
      params.gmm.clusters = 0;
    } else {
      char* end = nullptr;
      const long k = std::strtol(clusters.c_str(), &end, 10);
      if (*end != '\0' || k < 1 || k > 16) {
        throw Error(Error::Kind::kUsage,
                    "--clusters takes 'auto' or a number from 1 to 16, not '" + clusters + "'");
      }
      params.gmm.clusters = static_cast<int>(k);
    }
  }
  return params;
}

Stage parse_stage(const std::string& name) {
  return name == "initial" ? Stage::kInitial : Stage::kFull;
}

void add_read_options(CLI::App* app, ReadOptions& options) {
  app->add_flag("--allow-external-uris", options.allow_external_uris,
                "glTF: read buffers and images outside the asset's folder (absolute paths, "
                "'..', links leading out, file: URIs); only for trusted files");
}

int run_cli(int argc, char** argv) {
  CLI::App app{"cefm: segment triangle meshes into meaningful parts (CEFM, GRAPP 2015)"};
  app.set_version_flag("--version", std::string("cefm ") + version());
  app.require_subcommand(1);
  const std::vector<Command> commands = {
      info_command(app),   segment_command(app), batch_command(app), report_command(app),
      eval_command(app),   psb_command(app),     render_command(app), sheet_command(app),
      view_command(app),
  };
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }
  try {
    for (const Command& c : commands) {
      if (c.app->parsed()) return c.run();
    }
  } catch (const Error& e) {
    std::cerr << "cefm: error: " << e.what() << "\n";
    return exit_code(e.kind());
  } catch (const std::exception& e) {
    std::cerr << "cefm: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return kExitUsage;
}

}  // namespace cefm

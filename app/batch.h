// `cefm batch`: many inputs, one process, both cores busy; shards for many machines.
//
// Inputs are files or folders (searched recursively for .off .obj .ply .gltf .glb), or a
// manifest (one path a line, `-` for stdin); the list is sorted and deduplicated, and shard I
// of N takes the inputs whose position in it is I modulo N. Outputs go to
// OUT_DIR/<stem>.<format>, each written to a temporary name and renamed; the report is NDJSON,
// one record per input, appended as each finishes.
#pragma once

#include "io/gltf.h"
#include <cefm/params.h>
#include "method/segment_mesh.h"

#include <optional>
#include <string>
#include <vector>

namespace cefm {

struct Shard {
  int index = 0;
  int count = 1;
};

struct BatchOptions {
  std::vector<std::string> inputs;
  std::string manifest;                     // a file of paths, or "-" for stdin
  std::string out_dir;
  std::vector<std::string> formats{"seg"};  // seg ply obj glb json
  std::optional<Shard> shard;               // default: from the scheduler's environment
  int shard_count = 0;                      // count for JOB_COMPLETION_INDEX/AWS index
  bool skip_existing = false;
  std::string report;                       // NDJSON report file; empty: none
  bool quiet = false;
  size_t max_in_flight = 4;
  Params params;
  Stage stage = Stage::kFull;
  io::GltfWriteOptions gltf;
};

// Every input path, expanded, sorted and deduplicated. Throws JobError (exit 4) for a missing
// input or manifest, (exit 2) for an empty list.
std::vector<std::string> collect_inputs(const std::vector<std::string>& inputs,
                                        const std::string& manifest);

// "I/N" -> Shard; throws JobError (exit 2) when malformed or I >= N.
Shard parse_shard(const std::string& text);
// The shard the environment names: SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT (or
// SLURM_ARRAY_TASK_MIN/MAX), JOB_COMPLETION_INDEX (Kubernetes Indexed Job) or
// AWS_BATCH_JOB_ARRAY_INDEX with `count`; none: the whole list.
Shard shard_from_environment(int count);

// Runs the batch; returns 0 when every input succeeded (or was skipped), 1 when some failed.
int run_batch(const BatchOptions& options);

// `cefm report merge`: joins NDJSON reports (the last record per input wins), sorted by
// input, written atomically to `out` (or stdout when empty). Returns the exit code.
int merge_reports(const std::vector<std::string>& reports, const std::string& out);

}  // namespace cefm

// `cefm batch` and `cefm report merge`: the command line over cefm::batch (include/cefm/
// batch.h), with shards taken from a scheduler's environment and progress on a terminal.
#pragma once

#include <string>
#include <vector>

namespace cefm {

struct Shard {
  int index = 0;
  int count = 1;
};

// "I/N" -> Shard; throws cefm::Error (kUsage) when malformed or I >= N.
Shard parse_shard(const std::string& text);
// The shard the environment names: SLURM_ARRAY_TASK_ID with SLURM_ARRAY_TASK_COUNT (or
// SLURM_ARRAY_TASK_MIN/MAX), JOB_COMPLETION_INDEX (Kubernetes Indexed Job) or
// AWS_BATCH_JOB_ARRAY_INDEX with `count`; none: the whole list.
Shard shard_from_environment(int count);

// `cefm report merge`: joins NDJSON reports (the last record per input wins), sorted by
// input, written atomically to `out` (or stdout when empty). Returns the exit code.
int merge_reports(const std::vector<std::string>& reports, const std::string& out);

}  // namespace cefm

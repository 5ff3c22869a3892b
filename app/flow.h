// The flow graph that segments many meshes at once (oneTBB flow graph, built in one place).
//
//   inputs -> limiter -> load+repair+topology -> SDF ray casting -> initial segmentation
//          -> parts (one message per part) -> convexity check -> fast-marching split
//                                                  ^                      |
//                                                  +---- pieces ----------+
//          -> assembly (when a mesh's last part is final) -> sink (writers, report)
//
// Meshes flow concurrently, at most `max_in_flight` at a time, so memory stays flat however
// long the input list is. Parts of one mesh and of different meshes are judged and split in
// parallel; SDF's own parallel loop runs in the same task arena. An exception in one mesh's
// work becomes that mesh's error and the graph goes on with the others. Labels equal
// segment_mesh's for any thread count and any order of completion.
#pragma once

#include <cefm/params.h>
#include "method/segment_mesh.h"
#include "app/segment_job.h"

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace cefm {

struct MeshOutcome {
  size_t index = 0;       // position in the input list
  std::string input;
  bool ok = false;
  int exit_code = 0;      // when !ok: 3 invalid input, 4 I/O, 5 internal
  std::string error;
  JobResult job;          // when ok
};

struct FlowOptions {
  Params params;
  Stage stage = Stage::kFull;
  size_t max_in_flight = 4;  // meshes loaded at once
};

// Called once per input, possibly from several threads at once (each with its own mesh).
using MeshSink = std::function<void(MeshOutcome&)>;
// Called before loading an input; returning false skips it (no outcome is reported).
using InputFilter = std::function<bool(size_t index, const std::string& input)>;

void run_flow(const std::vector<std::string>& inputs, const FlowOptions& options,
              const MeshSink& sink, const InputFilter& filter = {});

}  // namespace cefm

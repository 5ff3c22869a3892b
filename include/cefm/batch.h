// Many meshes at once: segment_files (meshes in, segmentations out, through a callback) and
// batch (files in, output files and one report record per input out).
//
// Both run the method's steps on a oneTBB flow graph: meshes flow concurrently, at most
// `max_in_flight` loaded at any time, so memory stays flat however long the list is; the
// parts of every mesh are judged and split in parallel with other meshes' steps. Each mesh's
// segmentation equals segment()'s for any thread count and any order of completion. A
// failure belongs to its input: it is reported and the others go on.
#pragma once

#include <cefm/error.h>
#include <cefm/mesh.h>
#include <cefm/params.h>
#include <cefm/segment.h>
#include <cefm/write.h>

#include <atomic>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

namespace cefm {

// One input's outcome.
struct FileResult {
  size_t index = 0;   // position in the input list
  std::string input;  // its path
  bool ok = false;
  Error::Kind error_kind = Error::Kind::kInternal;  // when !ok
  std::string error;                                // when !ok: the message, naming the file
  Mesh mesh;                                        // when ok: the mesh as read
  Segmentation segmentation;                        // when ok
};

struct FilesOptions {
  Params params;
  Stage stage = Stage::kFull;
  size_t max_in_flight = 4;                   // meshes loaded at once (at least 1)
  int threads = 0;                            // 0: the caller's thread pool
  const std::atomic<bool>* cancel = nullptr;  // raised: inputs not yet started are skipped
  ReadOptions read;                           // how each input is read (read_mesh)
};

// Reads and segments every input. `sink` is called once per input that `filter` (when
// given) lets through, as each finishes, possibly from several threads at once (each call
// with its own input); an exception it throws is ignored. Throws cefm::Error (kUsage) for
// invalid options or parameters (validate(), params.h), before reading any input.
void segment_files(const std::vector<std::string>& inputs, const FilesOptions& options,
                   const std::function<void(FileResult&)>& sink,
                   const std::function<bool(size_t index, const std::string& input)>& filter = {});

// The mesh files among `inputs` (files as given; folders searched recursively for .off .obj
// .ply .stl .gltf .glb, any case) and the lines of `manifest` (a file of paths, one a line,
// `#` comments; "-" reads standard input), sorted and deduplicated. A missing file is kept
// (it fails as its own input). Throws cefm::Error: kIo for an unreadable folder or manifest, kUsage when the
// list is empty.
std::vector<std::string> collect_inputs(const std::vector<std::string>& inputs,
                                        const std::string& manifest = "");

struct BatchOptions {
  std::vector<std::string> inputs;          // files or folders (collect_inputs)
  std::string manifest;                     // optional, as collect_inputs
  std::string out_dir;                      // outputs: <out_dir>/<stem>.<format>
  std::vector<std::string> formats{"seg"};  // any of seg ply obj glb json
  int shard_index = 0, shard_count = 1;     // take inputs whose sorted position is index mod count
  bool skip_existing = false;               // skip inputs whose outputs all exist
  std::string report;                       // NDJSON file each record is appended to; empty: none
  Params params;
  Stage stage = Stage::kFull;
  WriteOptions write;
  size_t max_in_flight = 4;
  int threads = 0;
  const std::atomic<bool>* cancel = nullptr;
  ReadOptions read;  // how each input is read (read_mesh)
};

// One input's line of the report.
struct BatchRecord {
  std::string input;
  std::string status;                // "ok" or "failed"
  std::vector<std::string> outputs;  // files written
  int64_t faces = 0;                 // when ok
  int32_t parts = 0;
  double seconds = 0.0;
  std::vector<std::string> warnings;
  Error::Kind error_kind = Error::Kind::kInternal;  // when failed
  std::string error;
};

struct BatchSummary {
  size_t inputs = 0;  // of this shard
  size_t done = 0, skipped = 0, failed = 0;
  size_t removed_temporaries = 0;    // left in out_dir by an earlier killed run
  std::vector<BatchRecord> records;  // in order of completion
};

// Segments this shard's inputs, largest files first, writes each one's outputs (each
// atomically, so an interrupted run leaves no partial file and skip_existing resumes it) and
// appends its record to the report as it finishes, one whole line at a time. `on_record` is
// called once per finished input, one call at a time. Throws cefm::Error (kUsage for a bad
// format, shard, parameter or empty input list; kIo when out_dir or the report cannot be
// created); failures of single inputs are records, not exceptions.
BatchSummary batch(const BatchOptions& options,
                   const std::function<void(const BatchRecord&)>& on_record = {});

// The record as one line of JSON: {"input", "outputs", "status", and "faces", "parts",
// "seconds", "warnings" when ok, or "exit_code", "error" when failed}.
std::string to_json(const BatchRecord& record);

}  // namespace cefm

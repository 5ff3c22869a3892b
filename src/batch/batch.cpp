// cefm::batch: a shard of many input files through segment_files, each one's outputs written
// atomically and its record appended to the report as it finishes.
#include <cefm/batch.h>
#include <fcntl.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <set>

#include "io/writers.h"

namespace cefm {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

bool supported_mesh(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".off" || ext == ".obj" || ext == ".ply" || ext == ".stl" || ext == ".gltf" ||
         ext == ".glb";
}

std::string output_path(const BatchOptions& o, const std::string& input, const std::string& fmt) {
  return (fs::path(o.out_dir) / (fs::path(input).stem().string() + "." + fmt)).string();
}

// Atomic writes go through `<dir>/.<name>.tmp-<pid>-<n>` and a rename; a run killed between
// the two leaves the temporary behind. Removes those whose <name> is one of this shard's
// outputs and whose writer is gone: another process writing the same outputs (the same
// shard run twice, or two shardings of one list over one folder) keeps its temporaries,
// which it holds locked (io::remove_stale_temporary). Returns how many were removed.
size_t remove_stale_temporaries(const BatchOptions& o, const std::vector<std::string>& inputs) {
  std::set<std::string> names;
  for (const std::string& input : inputs) {
    const std::string stem = fs::path(input).stem().string();
    for (const std::string& f : o.formats) names.insert(stem + "." + f);
    if (std::find(o.formats.begin(), o.formats.end(), "obj") != o.formats.end()) {
      names.insert(stem + ".mtl");
    }
  }
  size_t removed = 0;
  std::error_code ec;
  for (auto it = fs::directory_iterator(o.out_dir, ec); !ec && it != fs::end(it);
       it.increment(ec)) {
    std::string output;
    if (!io::is_temporary_name(it->path().filename().string(), &output)) continue;
    if (names.count(output) == 0) continue;
    if (io::remove_stale_temporary(it->path().string())) ++removed;
  }
  return removed;
}

// This shard's inputs, largest files first (longest processing time first: a big mesh that
// started last would keep one core busy while the others idle). Which inputs a shard takes,
// and every output, do not depend on this order.
std::vector<std::string> shard_inputs(const std::vector<std::string>& all, const BatchOptions& o) {
  std::vector<std::pair<uintmax_t, std::string>> sized;
  for (size_t i = 0; i < all.size(); ++i) {
    if (static_cast<int>(i % static_cast<size_t>(o.shard_count)) != o.shard_index) continue;
    std::error_code ec;
    const uintmax_t bytes = fs::file_size(all[i], ec);
    sized.emplace_back(ec ? 0 : bytes, all[i]);
  }
  std::stable_sort(sized.begin(), sized.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  std::vector<std::string> inputs;
  inputs.reserve(sized.size());
  for (auto& s : sized) inputs.push_back(std::move(s.second));
  return inputs;
}

void check_batch_options(const BatchOptions& o) {
  validate(o.params);
  validate(o.write);
  for (const std::string& f : o.formats) {
    if (f != "seg" && f != "ply" && f != "obj" && f != "glb" && f != "json") {
      throw Error(Error::Kind::kUsage,
                  "--format: unknown format '" + f + "' (seg ply obj glb json)");
    }
  }
  if (o.shard_count < 1 || o.shard_index < 0 || o.shard_index >= o.shard_count) {
    throw Error(Error::Kind::kUsage, "shard " + std::to_string(o.shard_index) + "/" +
                                         std::to_string(o.shard_count) + ": need 0 <= I < N");
  }
}

// Appends `line`, in one write(2) unless the first is cut short (a full disk); false, with
// errno set, when it is not written whole.
bool append_line(int fd, const std::string& line) {
  size_t done = 0;
  while (done < line.size()) {
    const ssize_t n = ::write(fd, line.data() + done, line.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<size_t>(n);
  }
  return true;
}

// The record of one finished input, its outputs written.
BatchRecord record_of(const BatchOptions& o, FileResult& r) {
  BatchRecord rec;
  rec.input = r.input;
  if (r.ok) {
    try {
      for (const std::string& f : o.formats) {
        const std::string path = output_path(o, r.input, f);
        write(path, r.mesh, r.segmentation, o.write);
        rec.outputs.push_back(path);
      }
    } catch (const Error& e) {
      r.ok = false;
      r.error_kind = e.kind();
      r.error = e.what();
    }
  }
  if (r.ok) {
    rec.status = "ok";
    rec.faces = r.segmentation.faces;
    rec.parts = r.segmentation.num_parts;
    rec.seconds = r.segmentation.seconds.total;
    rec.warnings = r.segmentation.warnings;
  } else {
    rec.status = "failed";
    rec.error_kind = r.error_kind;
    rec.error = r.error;
  }
  return rec;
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
        if (it->is_regular_file(ec) && supported_mesh(it->path())) {
          paths.push_back(it->path().string());
        }
      }
      if (ec) throw Error(Error::Kind::kIo, p + ": cannot list folder: " + ec.message());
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
      if (!file) throw Error(Error::Kind::kIo, manifest + ": cannot open manifest");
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
  if (paths.empty()) throw Error(Error::Kind::kUsage, "batch: no input meshes");
  return paths;
}

BatchSummary batch(const BatchOptions& o,
                   const std::function<void(const BatchRecord&)>& on_record) {
  check_batch_options(o);
  const std::vector<std::string> inputs = shard_inputs(collect_inputs(o.inputs, o.manifest), o);
  std::error_code ec;
  fs::create_directories(o.out_dir, ec);
  if (ec) throw Error(Error::Kind::kIo, o.out_dir + ": cannot create folder: " + ec.message());
  BatchSummary summary;
  summary.inputs = inputs.size();
  summary.removed_temporaries = remove_stale_temporaries(o, inputs);

  // The report is appended to with one write(2) per record on an O_APPEND descriptor: a
  // killed run leaves whole records only, and the records of runs appending to the same
  // report at once do not interleave.
  int report = -1;
  if (!o.report.empty()) {
    report = ::open(o.report.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0666);
    if (report < 0) {
      throw Error(Error::Kind::kIo,
                  o.report + ": cannot open report for appending: " + std::strerror(errno));
    }
  }
  std::string report_error;  // the first failed append
  size_t records_lost = 0;
  std::mutex mutex;
  auto finished = [&](FileResult& r) {
    BatchRecord rec = record_of(o, r);
    std::lock_guard<std::mutex> lock(mutex);
    if (report >= 0 && !append_line(report, to_json(rec) + "\n")) {
      if (report_error.empty()) report_error = std::strerror(errno);
      ++records_lost;
    }
    (rec.status == "ok" ? summary.done : summary.failed) += 1;
    if (on_record) on_record(rec);
    summary.records.push_back(std::move(rec));
  };
  auto all_exist = [&](const std::string& input) {
    for (const std::string& f : o.formats) {
      if (!fs::exists(output_path(o, input, f))) return false;
    }
    return true;
  };
  auto filter = [&](size_t, const std::string& input) {
    if (!o.skip_existing || !all_exist(input)) return true;
    std::lock_guard<std::mutex> lock(mutex);
    ++summary.skipped;
    return false;
  };
  FilesOptions files;
  files.params = o.params;
  files.stage = o.stage;
  files.max_in_flight = o.max_in_flight;
  files.threads = o.threads;
  files.cancel = o.cancel;
  files.read = o.read;
  try {
    segment_files(inputs, files, finished, filter);
  } catch (...) {
    if (report >= 0) ::close(report);
    throw;
  }
  if (report >= 0 && ::close(report) != 0 && report_error.empty()) {
    report_error = std::strerror(errno);
  }
  if (!report_error.empty()) {
    throw Error(Error::Kind::kIo, o.report + ": cannot append to the report: " + report_error +
                                      " (" + std::to_string(records_lost) + " of " +
                                      std::to_string(summary.records.size()) + " records lost)");
  }
  return summary;
}

std::string to_json(const BatchRecord& r) {
  json j{{"input", r.input}, {"outputs", r.outputs}, {"status", r.status}};
  if (r.status == "ok") {
    j["faces"] = r.faces;
    j["parts"] = r.parts;
    j["seconds"] = r.seconds;
    j["warnings"] = r.warnings;
  } else {
    j["exit_code"] = exit_code(r.error_kind);
    j["error"] = r.error;
  }
  return j.dump();
}

}  // namespace cefm

// The Princeton Segmentation Benchmark runner (Chen, Golovinskiy, Funkhouser, SIGGRAPH 2009).
//
// Finds a benchmark folder in either layout (the full benchmark's `data/off/<id>.off` with
// `data/seg/Benchmark/<id>/<id>_<k>.seg`, or the development subset's `off/<id>.off` with
// `seg/<id>/<id>_<k>.seg`), segments or reuses one labelling per model, writes it to
// RESULTS_DIR/<id>.seg, and scores it against every human segmentation of the model with
// eval/metrics.h. Averages follow the benchmark's scripts (collectEvaluation.py): mean over
// a model's comparisons, then over the models of a category, and the overall row over all
// models (the cut discrepancy only over comparisons and models that have one). Spring (ids
// 261-280) is excluded, as in the benchmark.
#pragma once

#include "eval/score_mean.h"

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cefm {

// Where a benchmark's meshes and human segmentations are.
struct PsbLayout {
  std::string root;      // the folder given
  std::string off_dir;   // <id>.off
  std::string seg_dir;   // <id>/<id>_<k>.seg
  bool full = false;     // the full benchmark's layout (data/seg/Benchmark)
};

// Recognises either layout at `dir` (also the full benchmark's `data` folder itself).
std::optional<PsbLayout> locate_psb(const std::string& dir);

// Model ids with a mesh in the layout, ascending, Spring (261-280) excluded.
std::vector<int> list_psb_models(const PsbLayout& layout);

// Parses "1-4,21-24,381" (spaces allowed) into ascending unique ids; throws
// std::invalid_argument on anything else (empty items, reversed ranges, non-numbers).
std::vector<int> parse_id_list(const std::string& spec);

// Keeps the ids of `models` named by `spec` (all of them when spec is empty).
std::vector<int> filter_ids(const std::vector<int>& models, const std::string& spec);

// 20 ids per category: 1-20 Human, 21-40 Cup, ..., 381-400 FourLeg. Index 0..19, or -1
// (name "Other") outside 1..400.
int psb_category_index(int id);
std::string psb_category(int id);

// The human segmentations of model `id`: <seg_dir>/<id>/<id>_<k>.seg in ascending k.
std::vector<std::string> psb_human_segmentations(const PsbLayout& layout, int id);

struct PsbOptions {
  std::string benchmark_dir;
  std::string results_dir;  // RESULTS_DIR: <id>.seg written (or read with reuse) here
  std::string ids;          // "1-4,21-24"; empty = every model of the layout
  bool reuse = false;       // read RESULTS_DIR/<id>.seg instead of calling `segment`
  bool human = false;       // score each human segmentation against the model's others
};

struct PsbModelResult {
  int id = 0;
  std::string category;
  std::string off_path;
  int64_t faces = 0;
  double parts = 0.0;          // segments of the scored labelling (human mode: their mean)
  int32_t references = 0;      // human segmentations of the model
  double seconds = 0.0;        // segmenting (or reading the reused labels)
  double eval_seconds = 0.0;   // loading the references and scoring
  PsbScores scores;            // averaged over the comparisons
  std::string error;           // non-empty when this model failed (then no scores)
  bool ok() const { return error.empty(); }
};

struct PsbCategoryResult {
  int index = 0;
  std::string name;
  int32_t models = 0;  // models of the category that were run
  int32_t failed = 0;
  double parts = 0.0;    // mean parts of its successful models
  double seconds = 0.0;  // segmenting time of its models, summed
  PsbScores scores;      // averaged over its successful models
};

struct PsbRun {
  PsbLayout layout;
  bool human = false;
  std::vector<PsbModelResult> models;         // in ascending id
  std::vector<PsbCategoryResult> categories;  // those with a model, in category order
  PsbScores overall;           // over all successful models (the benchmark's "Average" row)
  PsbScores category_average;  // over the categories' means (equal weight per category)
  std::vector<int> missing;    // ids asked for but not in the layout (Spring not counted)
  double parts = 0.0;          // mean parts over the successful models
  int32_t failed = 0;
  double seconds = 0.0;        // wall time of the whole run
};

// Labels per face of the given .off, in its face order.
using PsbSegmenter = std::function<std::vector<int32_t>(const std::string& off_path)>;

// Runs the benchmark. Models run in parallel (oneTBB, in the caller's arena); each is
// independent, so a failing model records its error and the others go on; results are
// stored by model, in ascending id, whatever the thread count. Throws std::runtime_error
// when no benchmark is found at options.benchmark_dir, std::invalid_argument for a bad id
// list, for `segment` missing when neither reuse nor human is set, or both set.
PsbRun run_psb(const PsbOptions& options, const PsbSegmenter& segment);

// Categories x (models, CD, HD, Rm, Rf, 1-RI, GCE, LCE) with an overall row, fixed width.
std::string format_psb_table(const PsbRun& run);

// JSON: {"benchmark", "layout", "mode", "models": [{id, category, faces, parts, references,
// seconds, eval_seconds, scores | error}], "categories": [{index, name, models, failed,
// parts, seconds, scores}], "overall", "category_average", "missing", "parts", "failed",
// "seconds"}; scores as {cd (null when none), hd, rm, rf, ri, gce, lce,
// gce_faces, lce_faces, count, cd_count}.
std::string psb_summary_json(const PsbRun& run, int indent = 2);

}  // namespace cefm

// The benchmark runner: layout discovery, per-model scoring in parallel, and the benchmark
// scripts' averaging (util/scripts/evaluate/collectEvaluation.py of MeshsegBenchmark-1.0):
// a model's value is the mean of its comparison lines; a category's, the mean of its models;
// the "Average" row, the mean over all models. In human mode each unordered pair of human
// segmentations is one comparison, with the Hamming rates counted once each way, as the
// benchmark's groupSegEval writes them.
#include "eval/psb.h"

#include <cefm/write.h>

#include "io/mesh_io.h"
#include "io/writers.h"
#include "core/tri_mesh.h"
#include "core/labels.h"
#include "eval/metrics.h"
#include "core/parallel.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <array>
#include <cctype>
#include <chrono>
#include <filesystem>
#include <stdexcept>
#include <system_error>
#include <utility>

namespace cefm {
namespace {

namespace fs = std::filesystem;

constexpr int kSpringFirst = 261;
constexpr int kSpringLast = 280;

const std::array<const char*, 20> kCategories = {
    "Human", "Cup",   "Glasses", "Airplane", "Ant",     "Chair", "Octopus",
    "Table", "Teddy", "Hand",    "Plier",    "Fish",    "Bird",  "Spring",
    "Armadillo", "Bust", "Mech", "Bearing",  "Vase",    "FourLeg"};

bool is_dir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

bool all_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(),
                                   [](unsigned char c) { return std::isdigit(c) != 0; });
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

PsbModelResult run_model(const PsbLayout& layout, int id, const PsbOptions& options,
                         const PsbSegmenter& segment) {
  PsbModelResult r;
  r.id = id;
  r.category = psb_category(id);
  r.off_path = (fs::path(layout.off_dir) / (std::to_string(id) + ".off")).string();
  try {
    const std::vector<std::string> refs = psb_human_segmentations(layout, id);
    r.references = static_cast<int32_t>(refs.size());
    if (refs.empty()) throw std::runtime_error("no human segmentations for model " +
                                               std::to_string(id));
    auto t0 = std::chrono::steady_clock::now();
    auto loaded = io::read_mesh(r.off_path);
    if (!loaded.ok()) throw std::runtime_error(loaded.error().message());
    io::LoadedMesh& lm = loaded.value();
    if (static_cast<int64_t>(lm.triangles.size()) != lm.input_faces) {
      throw std::runtime_error(r.off_path + ": has non-triangle faces; benchmark labels are "
                               "per triangle");
    }
    const TriMesh mesh(std::move(lm.positions), std::move(lm.triangles));
    r.faces = mesh.num_faces();
    const double load_seconds = seconds_since(t0);

    ScoreMean acc;
    if (options.human) {
      if (refs.size() < 2) throw std::runtime_error("human mode needs two segmentations");
      t0 = std::chrono::steady_clock::now();
      const SegmentationEvaluator eval(mesh);
      std::vector<SegmentationEvaluator::Prepared> prepared;
      double parts = 0.0;
      for (const auto& path : refs) {
        prepared.push_back(eval.prepare(read_labels(path, r.faces)));
        parts += prepared.back().num_segments();
      }
      r.parts = parts / static_cast<double>(refs.size());
      for (size_t i = 0; i < prepared.size(); ++i)
        for (size_t j = i + 1; j < prepared.size(); ++j)
          acc.add_pair(eval.compare(prepared[i], prepared[j]));
      r.eval_seconds = load_seconds + seconds_since(t0);
    } else {
      const std::string result_path =
          options.results_dir.empty()
              ? std::string()
              : (fs::path(options.results_dir) / (std::to_string(id) + ".seg")).string();
      t0 = std::chrono::steady_clock::now();
      std::vector<int32_t> labels =
          options.reuse ? read_labels(result_path, r.faces) : segment(r.off_path);
      r.seconds = seconds_since(t0);
      if (static_cast<int64_t>(labels.size()) != r.faces) {
        throw std::runtime_error("segmentation has " + std::to_string(labels.size()) +
                                 " labels for " + std::to_string(r.faces) + " faces");
      }
      if (!options.reuse && !result_path.empty()) {
        const io::Status written = io::write_seg(result_path, labels);
        if (!written.ok()) throw std::runtime_error(written.error().message());
      }
      t0 = std::chrono::steady_clock::now();
      const SegmentationEvaluator eval(mesh);
      const auto seg = eval.prepare(labels);
      r.parts = count_labels(labels);
      for (const auto& path : refs) {
        acc.add(eval.compare(seg, eval.prepare(read_labels(path, r.faces))));
      }
      r.eval_seconds = load_seconds + seconds_since(t0);
    }
    r.scores = acc.mean();
  } catch (const std::exception& e) {
    r.error = e.what();
    r.scores = PsbScores{};
  }
  return r;
}

}  // namespace

std::optional<PsbLayout> locate_psb(const std::string& dir) {
  const fs::path root(dir);
  PsbLayout layout;
  layout.root = dir;
  if (is_dir(root / "data" / "off") && is_dir(root / "data" / "seg" / "Benchmark")) {
    layout.off_dir = (root / "data" / "off").string();
    layout.seg_dir = (root / "data" / "seg" / "Benchmark").string();
    layout.full = true;
  } else if (is_dir(root / "off") && is_dir(root / "seg" / "Benchmark")) {
    layout.off_dir = (root / "off").string();
    layout.seg_dir = (root / "seg" / "Benchmark").string();
    layout.full = true;
  } else if (is_dir(root / "off") && is_dir(root / "seg")) {
    layout.off_dir = (root / "off").string();
    layout.seg_dir = (root / "seg").string();
  } else {
    return std::nullopt;
  }
  return layout;
}

std::vector<int> list_psb_models(const PsbLayout& layout) {
  std::vector<int> ids;
  std::error_code ec;
  for (fs::directory_iterator it(layout.off_dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    if (p.extension() != ".off") continue;
    const std::string stem = p.stem().string();
    if (!all_digits(stem) || stem.size() > 9) continue;
    const int id = std::stoi(stem);
    if (id >= kSpringFirst && id <= kSpringLast) continue;
    ids.push_back(id);
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

std::vector<int> parse_id_list(const std::string& spec) {
  std::vector<int> ids;
  size_t start = 0;
  auto fail = [&spec](const std::string& why) {
    throw std::invalid_argument("invalid model id list \"" + spec + "\": " + why);
  };
  auto number = [&fail](std::string s) {
    s.erase(std::remove_if(s.begin(), s.end(),
                           [](unsigned char c) { return std::isspace(c) != 0; }),
            s.end());
    if (!all_digits(s) || s.size() > 9) fail("\"" + s + "\" is not a model id");
    return std::stoi(s);
  };
  while (start <= spec.size()) {
    size_t comma = spec.find(',', start);
    if (comma == std::string::npos) comma = spec.size();
    const std::string item = spec.substr(start, comma - start);
    const size_t dash = item.find('-');
    if (dash == std::string::npos) {
      ids.push_back(number(item));
    } else {
      const int lo = number(item.substr(0, dash));
      const int hi = number(item.substr(dash + 1));
      if (hi < lo) fail("range " + item + " is reversed");
      if (hi - lo > 1000000) fail("range " + item + " is too long");
      for (int i = lo; i <= hi; ++i) ids.push_back(i);
    }
    start = comma + 1;
  }
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  return ids;
}

std::vector<int> filter_ids(const std::vector<int>& models, const std::string& spec) {
  if (spec.find_first_not_of(" \t") == std::string::npos) return models;
  const std::vector<int> wanted = parse_id_list(spec);
  std::vector<int> out;
  for (int id : models) {
    if (std::binary_search(wanted.begin(), wanted.end(), id)) out.push_back(id);
  }
  return out;
}

int psb_category_index(int id) { return id >= 1 && id <= 400 ? (id - 1) / 20 : -1; }

std::string psb_category(int id) {
  const int c = psb_category_index(id);
  return c < 0 ? "Other" : kCategories[static_cast<size_t>(c)];
}

std::vector<std::string> psb_human_segmentations(const PsbLayout& layout, int id) {
  const std::string prefix = std::to_string(id) + "_";
  std::vector<std::pair<int, std::string>> found;
  std::error_code ec;
  const fs::path dir = fs::path(layout.seg_dir) / std::to_string(id);
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    if (p.extension() != ".seg") continue;
    const std::string stem = p.stem().string();
    if (stem.rfind(prefix, 0) != 0) continue;
    const std::string k = stem.substr(prefix.size());
    if (!all_digits(k) || k.size() > 9) continue;
    found.emplace_back(std::stoi(k), p.string());
  }
  std::sort(found.begin(), found.end());
  std::vector<std::string> out;
  for (auto& f : found) out.push_back(std::move(f.second));
  return out;
}

PsbRun run_psb(const PsbOptions& options, const PsbSegmenter& segment) {
  const auto t0 = std::chrono::steady_clock::now();
  if (options.human && options.reuse) {
    throw std::invalid_argument("human mode and reuse mode exclude each other");
  }
  if (!options.human && !options.reuse && !segment) {
    throw std::invalid_argument("no segmenter given (and neither reuse nor human mode)");
  }
  if (options.reuse && options.results_dir.empty()) {
    throw std::invalid_argument("reuse mode needs a results folder");
  }
  const std::optional<PsbLayout> layout = locate_psb(options.benchmark_dir);
  if (!layout) {
    throw std::runtime_error(options.benchmark_dir +
                             ": no benchmark here (expected data/off and data/seg/Benchmark, "
                             "or off and seg)");
  }
  PsbRun run;
  run.layout = *layout;
  run.human = options.human;
  const std::vector<int> all = list_psb_models(*layout);
  const std::vector<int> ids = filter_ids(all, options.ids);
  if (options.ids.find_first_not_of(" \t") != std::string::npos) {
    for (int id : parse_id_list(options.ids)) {
      if (id >= kSpringFirst && id <= kSpringLast) continue;
      if (!std::binary_search(all.begin(), all.end(), id)) run.missing.push_back(id);
    }
  }
  if (!options.human && !options.reuse && !options.results_dir.empty()) {
    std::error_code ec;
    fs::create_directories(options.results_dir, ec);
    if (ec) {
      throw std::runtime_error(options.results_dir + ": cannot create folder: " + ec.message());
    }
  }

  run.models.resize(ids.size());
  parallel_for(ids.size(), 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      run.models[i] = run_model(*layout, ids[i], options, segment);
    }
  });

  // Categories, then the overall rows.
  std::array<ScoreMean, 21> per_category;  // index 20: ids outside 1..400
  std::array<PsbCategoryResult, 21> categories;
  ScoreMean overall;
  std::array<double, 21> parts{};
  double all_parts = 0.0;
  for (const PsbModelResult& m : run.models) {
    const int c = psb_category_index(m.id);
    const size_t slot = c < 0 ? 20 : static_cast<size_t>(c);
    categories[slot].index = c;
    categories[slot].name = m.category;
    categories[slot].models += 1;
    categories[slot].seconds += m.seconds;
    if (!m.ok()) {
      categories[slot].failed += 1;
      run.failed += 1;
      continue;
    }
    per_category[slot].add(m.scores);
    overall.add(m.scores);
    parts[slot] += m.parts;
    all_parts += m.parts;
  }
  ScoreMean by_category;
  for (size_t slot = 0; slot < categories.size(); ++slot) {
    if (categories[slot].models == 0) continue;
    categories[slot].scores = per_category[slot].mean();
    if (per_category[slot].count() > 0) {
      categories[slot].parts = parts[slot] / per_category[slot].count();
    }
    if (per_category[slot].count() > 0) by_category.add(categories[slot].scores);
    run.categories.push_back(categories[slot]);
  }
  run.overall = overall.mean();
  if (overall.count() > 0) run.parts = all_parts / overall.count();
  run.category_average = by_category.mean();
  run.seconds = seconds_since(t0);
  return run;
}

std::string format_psb_table(const PsbRun& run) {
  std::string out = fmt::format("{:<11} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}\n",
                                "Category", "Models", "CD", "HD", "Rm", "Rf", "1-RI", "GCE",
                                "LCE");
  auto row = [&out](const std::string& name, const std::string& models, const PsbScores& s) {
    const std::string cd = s.cd ? fmt::format("{:.4f}", *s.cd) : std::string("-");
    if (s.count == 0) {
      out += fmt::format("{:<11} {:>6} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7} {:>7}\n", name,
                         models, "-", "-", "-", "-", "-", "-", "-");
      return;
    }
    out += fmt::format("{:<11} {:>6} {:>7} {:>7.4f} {:>7.4f} {:>7.4f} {:>7.4f} {:>7.4f} "
                       "{:>7.4f}\n",
                       name, models, cd, s.hd, s.rm, s.rf, s.ri, s.gce, s.lce);
  };
  for (const PsbCategoryResult& c : run.categories) {
    const std::string models = c.failed > 0 ? fmt::format("{}/{}", c.models - c.failed, c.models)
                                            : fmt::format("{}", c.models);
    row(c.name, models, c.scores);
  }
  const int32_t total = static_cast<int32_t>(run.models.size());
  row("Average", run.failed > 0 ? fmt::format("{}/{}", total - run.failed, total)
                                : fmt::format("{}", total),
      run.overall);
  return out;
}

std::string psb_summary_json(const PsbRun& run, int indent) {
  nlohmann::json j;
  j["benchmark"] = run.layout.root;
  j["layout"] = run.layout.full ? "full" : "subset";
  j["mode"] = run.human ? "human" : "segmentation";
  nlohmann::json models = nlohmann::json::array();
  for (const PsbModelResult& m : run.models) {
    nlohmann::json e;
    e["id"] = m.id;
    e["category"] = m.category;
    e["faces"] = m.faces;
    e["parts"] = m.parts;
    e["references"] = m.references;
    e["seconds"] = m.seconds;
    e["eval_seconds"] = m.eval_seconds;
    if (m.ok()) {
      e["scores"] = scores_json(m.scores);
    } else {
      e["error"] = m.error;
    }
    models.push_back(std::move(e));
  }
  j["models"] = std::move(models);
  nlohmann::json categories = nlohmann::json::array();
  for (const PsbCategoryResult& c : run.categories) {
    nlohmann::json e;
    e["index"] = c.index;
    e["name"] = c.name;
    e["models"] = c.models;
    e["failed"] = c.failed;
    e["parts"] = c.parts;
    e["seconds"] = c.seconds;
    e["scores"] = scores_json(c.scores);
    categories.push_back(std::move(e));
  }
  j["categories"] = std::move(categories);
  j["overall"] = scores_json(run.overall);
  j["category_average"] = scores_json(run.category_average);
  j["missing"] = run.missing;
  j["parts"] = run.parts;
  j["failed"] = run.failed;
  j["seconds"] = run.seconds;
  return j.dump(indent);
}

}  // namespace cefm

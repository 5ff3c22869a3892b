#include "app/cli.h"

#include "io/mesh_io.h"
#include "io/writers.h"
#include "core/tri_mesh.h"
#include "eval/metrics.h"
#include "app/batch.h"
#include "app/params_json.h"
#include "eval/psb.h"
#include "app/render_cmd.h"
#include "app/segment_job.h"

#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <nlohmann/json.hpp>
#include <tbb/global_control.h>
#include <tbb/info.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <iostream>
#include <memory>
#include <optional>
#include <string>

#ifndef CEFM_VERSION
#define CEFM_VERSION "unknown"
#endif

namespace cefm {
namespace {

using nlohmann::json;

TriMesh make_mesh(const std::string& path, io::LoadedMesh& loaded) {
  try {
    return TriMesh(std::move(loaded.positions), std::move(loaded.triangles));
  } catch (const MeshError& e) {
    throw JobError(kExitInvalidInput, path + ": " + e.what());
  }
}

// Threads: the option, else SLURM_CPUS_PER_TASK, else every core.
std::unique_ptr<tbb::global_control> limit_threads(int threads) {
  if (threads <= 0) {
    if (const char* s = std::getenv("SLURM_CPUS_PER_TASK")) threads = std::atoi(s);
  }
  if (threads <= 0) return nullptr;
  return std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                               static_cast<size_t>(threads));
}

// ---------------------------------------------------------------------------------------
// cefm info

json check_json(const std::string& path, const MeshCheck& c, int64_t input_faces) {
  json j;
  j["file"] = path;
  j["vertices"] = c.vertices;
  j["faces"] = c.faces;
  j["input_faces"] = input_faces;
  j["edges"] = c.edges;
  j["components"] = c.components;
  j["boundary_edges"] = c.boundary_edges;
  j["non_manifold_edges"] = c.non_manifold_edges;
  j["non_manifold_vertices"] = c.non_manifold_vertices;
  j["degenerate_faces"] = c.degenerate_faces;
  j["duplicate_faces"] = c.duplicate_faces;
  j["unreferenced_vertices"] = c.unreferenced_vertices;
  j["euler_characteristic"] = c.euler_characteristic;
  j["genus"] = c.genus >= 0 ? json(c.genus) : json(nullptr);
  j["closed"] = c.closed;
  j["manifold"] = c.manifold;
  j["surface_area"] = c.surface_area;
  j["bbox"] = {{"min", {c.bbox.min.x(), c.bbox.min.y(), c.bbox.min.z()}},
               {"max", {c.bbox.max.x(), c.bbox.max.y(), c.bbox.max.z()}},
               {"diagonal", c.bbox.diagonal()}};
  return j;
}

int cmd_info(const std::string& path, bool as_json) {
  io::LoadedMesh loaded = load_mesh_file(path);
  const int64_t input_faces = loaded.input_faces;
  const std::vector<std::string> warnings = loaded.warnings;
  const TriMesh mesh = make_mesh(path, loaded);
  const MeshCheck& c = mesh.check();
  if (as_json) {
    json j = check_json(path, c, input_faces);
    j["warnings"] = warnings;
    std::cout << j.dump(2) << "\n";
    return kExitOk;
  }
  for (const std::string& w : warnings) std::cerr << "warning: " << path << ": " << w << "\n";
  fmt::print("{}\n", path);
  fmt::print("  vertices            {}\n", c.vertices);
  fmt::print("  faces               {} (input faces {})\n", c.faces, input_faces);
  fmt::print("  edges               {}\n", c.edges);
  fmt::print("  components          {}\n", c.components);
  fmt::print("  closed              {}\n", c.closed ? "yes" : "no");
  fmt::print("  manifold            {}\n", c.manifold ? "yes" : "no");
  fmt::print("  genus               {}\n", c.genus >= 0 ? std::to_string(c.genus) : "n/a");
  fmt::print("  euler               {}\n", c.euler_characteristic);
  fmt::print("  boundary edges      {}\n", c.boundary_edges);
  fmt::print("  non-manifold edges  {}\n", c.non_manifold_edges);
  fmt::print("  non-manifold verts  {}\n", c.non_manifold_vertices);
  fmt::print("  degenerate faces    {}\n", c.degenerate_faces);
  fmt::print("  duplicate faces     {}\n", c.duplicate_faces);
  fmt::print("  bbox                [{:.6g} {:.6g} {:.6g}] - [{:.6g} {:.6g} {:.6g}]\n",
             c.bbox.min.x(), c.bbox.min.y(), c.bbox.min.z(), c.bbox.max.x(), c.bbox.max.y(),
             c.bbox.max.z());
  fmt::print("  surface area        {:.6g}\n", c.surface_area);
  return kExitOk;
}

// ---------------------------------------------------------------------------------------
// cefm segment

struct SegmentArgs {
  std::string input;
  std::vector<std::string> outputs;
  std::string stage = "full";
  std::string clusters;
  std::vector<std::string> overrides;
  std::string sdf_out;
  bool json = false;
  bool print_params = false;
  int threads = 0;
  io::GltfWriteOptions gltf;
};

Params params_from(const std::vector<std::string>& overrides, const std::string& clusters) {
  Params params;
  try {
    for (const std::string& o : overrides) apply_param_override(params, o);
  } catch (const std::invalid_argument& e) {
    throw JobError(kExitUsage, e.what());
  }
  if (!clusters.empty()) {
    if (clusters == "auto") {
      params.gmm.clusters = 0;
    } else {
      char* end = nullptr;
      const long k = std::strtol(clusters.c_str(), &end, 10);
      if (*end != '\0' || k < 1 || k > 16) {
        throw JobError(kExitUsage, "--clusters takes 'auto' or a number from 1 to 16, not '" +
                                       clusters + "'");
      }
      params.gmm.clusters = static_cast<int>(k);
    }
  }
  return params;
}

int cmd_segment(const SegmentArgs& a) {
  const Params params = params_from(a.overrides, a.clusters);
  if (a.print_params) {
    std::cout << params_to_json(params) << "\n";
    if (a.input.empty()) return kExitOk;
  }
  if (a.input.empty()) throw JobError(kExitUsage, "segment: MESH is required");
  if (a.outputs.empty() && !a.json) {
    throw JobError(kExitUsage, "segment: give -o OUT (.seg .ply .obj .json) or --json");
  }
  const auto control = limit_threads(a.threads);
  const Stage stage = a.stage == "initial" ? Stage::kInitial : Stage::kFull;
  const JobResult job = segment_file(a.input, params, stage);
  for (const std::string& w : job.warnings) std::cerr << "warning: " << a.input << ": " << w << "\n";
  for (const std::string& out : a.outputs) write_output(job, params, out, a.gltf);
  if (!a.sdf_out.empty()) {
    std::string text = "# face raw_sdf normalized_sdf (per input triangle)\n";
    // Repaired faces map back through the same face map as the labels.
    std::vector<double> raw(job.loaded.triangles.size(), 0.0), nsdf(raw.size(), 0.0);
    const auto& seg = job.segmentation;
    for (size_t f = 0; f < job.sdf_origin.size(); ++f) {
      raw[job.sdf_origin[f]] = seg.sdf_raw[f];
      nsdf[job.sdf_origin[f]] = seg.sdf_normalized[f];
    }
    for (size_t t = 0; t < raw.size(); ++t) text += fmt::format("{} {:.9g} {:.9g}\n", t, raw[t], nsdf[t]);
    const io::Status s = io::write_file_atomic(a.sdf_out, text);
    if (!s) throw JobError(kExitIo, s.error().message());
  }
  if (a.json) std::cout << job_json(job, params) << "\n";
  return kExitOk;
}

// ---------------------------------------------------------------------------------------
// cefm eval

struct EvalArgs {
  std::string mesh, seg;
  std::vector<std::string> refs;
  bool json = false;
};

json scores_json(const SegmentationScores& s) {
  return {{"cd", s.cd ? json(*s.cd) : json(nullptr)},
          {"hd", s.hd},
          {"rm", s.rm},
          {"rf", s.rf},
          {"ri", s.ri},
          {"gce", s.gce},
          {"lce", s.lce},
          {"gce_faces", s.gce_faces},
          {"lce_faces", s.lce_faces}};
}

std::vector<int32_t> read_labels(const std::string& path, int64_t faces) {
  auto r = io::read_seg(path, faces);
  if (!r) {
    throw JobError(r.error().kind == io::IoError::Kind::kIo ? kExitIo : kExitInvalidInput,
                   r.error().message());
  }
  return std::move(r).value();
}

int cmd_eval(const EvalArgs& a) {
  io::LoadedMesh loaded = load_mesh_file(a.mesh);
  const int64_t faces = static_cast<int64_t>(loaded.triangles.size());
  const TriMesh mesh = make_mesh(a.mesh, loaded);
  const SegmentationEvaluator evaluator(mesh);
  const auto seg = evaluator.prepare(read_labels(a.seg, faces));
  std::vector<SegmentationScores> all;
  for (const std::string& r : a.refs) {
    all.push_back(evaluator.compare(seg, evaluator.prepare(read_labels(r, faces))));
  }
  // Means over references; the cut discrepancy over those that have one (as the benchmark).
  SegmentationScores mean;
  int cd_count = 0;
  double cd_sum = 0.0;
  for (const auto& s : all) {
    mean.hd += s.hd;
    mean.rm += s.rm;
    mean.rf += s.rf;
    mean.ri += s.ri;
    mean.gce += s.gce;
    mean.lce += s.lce;
    mean.gce_faces += s.gce_faces;
    mean.lce_faces += s.lce_faces;
    if (s.cd) {
      cd_sum += *s.cd;
      ++cd_count;
    }
  }
  const double n = static_cast<double>(all.size());
  for (double* v : {&mean.hd, &mean.rm, &mean.rf, &mean.ri, &mean.gce, &mean.lce,
                    &mean.gce_faces, &mean.lce_faces})
    *v /= n;
  if (cd_count > 0) mean.cd = cd_sum / cd_count;

  if (a.json) {
    json refs = json::array();
    for (size_t i = 0; i < all.size(); ++i) {
      json j = scores_json(all[i]);
      j["ref"] = a.refs[i];
      refs.push_back(j);
    }
    std::cout << json{{"mesh", a.mesh}, {"seg", a.seg}, {"references", refs},
                      {"mean", scores_json(mean)}}.dump(2)
              << "\n";
    return kExitOk;
  }
  auto cd_text = [](const std::optional<double>& cd) {
    return cd ? fmt::format("{:.6f}", *cd) : std::string("no cut");
  };
  fmt::print("{:<40} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "reference", "CD", "HD", "Rm",
             "Rf", "1-RI", "GCE", "LCE");
  auto row = [&](const std::string& name, const SegmentationScores& s) {
    fmt::print("{:<40} {:>9} {:>9.6f} {:>9.6f} {:>9.6f} {:>9.6f} {:>9.6f} {:>9.6f}\n", name,
               cd_text(s.cd), s.hd, s.rm, s.rf, s.ri, s.gce, s.lce);
  };
  for (size_t i = 0; i < all.size(); ++i) row(a.refs[i], all[i]);
  row("mean", mean);
  return kExitOk;
}

// ---------------------------------------------------------------------------------------
// cefm psb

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

int cmd_psb(const PsbArgs& a) {
  const Params params = params_from(a.overrides, a.clusters);
  if (!a.human && a.results.empty()) throw JobError(kExitUsage, "psb: -o RESULTS_DIR is required");
  const auto control = limit_threads(a.threads);
  const Stage stage = a.stage == "initial" ? Stage::kInitial : Stage::kFull;
  PsbOptions options;
  options.benchmark_dir = a.benchmark;
  options.results_dir = a.results;
  options.ids = a.ids;
  options.reuse = a.reuse;
  options.human = a.human;
  PsbRun run;
  try {
    run = run_psb(options, [&](const std::string& off) {
      return segment_file(off, params, stage).face_labels;
    });
  } catch (const std::invalid_argument& e) {
    throw JobError(kExitUsage, e.what());
  } catch (const std::runtime_error& e) {
    throw JobError(kExitIo, e.what());
  }
  const std::string summary = psb_summary_json(run);
  if (!a.results.empty()) {
    const io::Status s =
        io::write_file_atomic(a.results + "/summary.json", summary + "\n");
    if (!s) throw JobError(kExitIo, s.error().message());
  }
  if (a.json) {
    std::cout << summary << "\n";
  } else {
    std::cout << format_psb_table(run);
  }
  for (const PsbModelResult& m : run.models) {
    if (!m.ok()) std::cerr << "cefm: psb: model " << m.id << ": " << m.error << "\n";
  }
  return run.failed > 0 ? kExitSomeFailed : kExitOk;
}

// The camera and look options `render` and `sheet` share.
void add_view_options(CLI::App* app, std::string& view, std::optional<double>& azimuth,
                      std::optional<double>& elevation, std::string& background,
                      bool& supersample) {
  app->add_option("--view", view, "front, side, top or iso (default)")
      ->check(CLI::IsMember({"front", "side", "top", "iso"}));
  app->add_option("--azimuth", azimuth, "Degrees about +Y from +Z (overrides --view)");
  app->add_option("--elevation", elevation, "Degrees above the XZ plane (overrides --view)");
  app->add_option("--background", background, "white (default) or transparent")
      ->check(CLI::IsMember({"white", "transparent"}));
  app->add_flag("--supersample", supersample, "2x2 rays per pixel");
}

}  // namespace

int run_cli(int argc, char** argv) {
  CLI::App app{"cefm: segment triangle meshes into meaningful parts (CEFM, GRAPP 2015)"};
  app.set_version_flag("--version", std::string("cefm ") + CEFM_VERSION);
  app.require_subcommand(1);

  std::string info_path;
  bool info_json = false;
  CLI::App* info = app.add_subcommand("info", "Describe a mesh: counts, topology, defects");
  info->add_option("MESH", info_path, "Mesh file (.off .obj .ply)")->required();
  info->add_flag("--json", info_json, "Print one JSON object");

  SegmentArgs seg;
  CLI::App* segment = app.add_subcommand("segment", "Segment a mesh into parts");
  segment->add_option("MESH", seg.input, "Mesh file (.off .obj .ply)");
  segment->add_option("-o,--output", seg.outputs,
                      "Output file; format by extension: .seg .ply .obj .json (repeatable)");
  segment->add_option("--stage", seg.stage, "initial (Sec. 3.1 only) or full (default)")
      ->check(CLI::IsMember({"initial", "full"}));
  segment->add_option("--clusters", seg.clusters, "GMM components: a number, or auto (BIC)");
  segment->add_option("--param", seg.overrides,
                      "Override a parameter, e.g. --param graph_cut.lambda=0.5 (repeatable)");
  segment->add_option("--sdf-out", seg.sdf_out, "Write per-face raw and normalised SDF values");
  segment->add_option("--threads", seg.threads, "Worker threads (default: all cores)");
  segment->add_flag("--json", seg.json, "Print a JSON record: faces, parts, parameters, seconds");
  segment->add_flag("--print-params", seg.print_params, "Print the effective parameters as JSON");
  segment->add_flag("--color-parts", seg.gltf.color_parts,
                    "glTF output: add a COLOR_0 attribute with each part's colour");
  segment->add_flag("--primitive-per-part", seg.gltf.primitive_per_part,
                    "glTF output: one primitive and coloured material per part");

  BatchOptions ba;
  std::string ba_stage = "full", ba_clusters, ba_shard, ba_formats = "seg";
  std::vector<std::string> ba_overrides;
  int ba_threads = 0;
  CLI::App* batch = app.add_subcommand("batch", "Segment many meshes: folders, manifests, shards");
  batch->add_option("INPUT", ba.inputs, "Mesh files or folders (searched recursively)");
  batch->add_option("--manifest", ba.manifest, "File of input paths, one a line ('-': stdin)");
  batch->add_option("--out-dir", ba.out_dir, "Output folder: <stem>.<format>")->required();
  batch->add_option("--format", ba_formats, "Comma-separated: seg,ply,obj,glb,json (default seg)");
  batch->add_option("--threads", ba_threads,
                    "Worker threads (default: SLURM_CPUS_PER_TASK, else all cores)");
  batch->add_option("--shard", ba_shard,
                    "I/N: take inputs whose sorted position is I mod N (default: from "
                    "SLURM_ARRAY_TASK_ID, JOB_COMPLETION_INDEX, AWS_BATCH_JOB_ARRAY_INDEX)");
  batch->add_option("--shard-count", ba.shard_count,
                    "N for JOB_COMPLETION_INDEX / AWS_BATCH_JOB_ARRAY_INDEX sharding");
  batch->add_flag("--skip-existing", ba.skip_existing, "Skip inputs whose outputs all exist");
  batch->add_option("--report", ba.report, "Append one NDJSON record per input to FILE");
  batch->add_flag("--quiet", ba.quiet, "No progress on stderr");
  batch->add_option("--in-flight", ba.max_in_flight, "Meshes loaded at once (default 4)");
  batch->add_option("--stage", ba_stage, "initial or full (default)")
      ->check(CLI::IsMember({"initial", "full"}));
  batch->add_option("--clusters", ba_clusters, "GMM components: a number, or auto (BIC)");
  batch->add_option("--param", ba_overrides, "Override a parameter (repeatable)");
  batch->add_flag("--color-parts", ba.gltf.color_parts, "glTF output: COLOR_0 per part");
  batch->add_flag("--primitive-per-part", ba.gltf.primitive_per_part,
                  "glTF output: one primitive per part");

  std::vector<std::string> merge_inputs;
  std::string merge_out;
  CLI::App* report = app.add_subcommand("report", "Work with batch reports");
  report->require_subcommand(1);
  CLI::App* merge = report->add_subcommand("merge", "Join NDJSON shard reports into one");
  merge->add_option("REPORT", merge_inputs, "Reports to join")->required();
  merge->add_option("-o,--output", merge_out, "Merged report (default: stdout)");

  EvalArgs ev;
  CLI::App* eval = app.add_subcommand(
      "eval", "Score a segmentation against references with the PSB metrics");
  eval->add_option("--mesh", ev.mesh, "Mesh file")->required();
  eval->add_option("--seg", ev.seg, "Segmentation to score (.seg)")->required();
  eval->add_option("--ref", ev.refs, "Reference segmentation (.seg, repeatable)")->required();
  eval->add_flag("--json", ev.json, "Print one JSON object");

  PsbArgs pa;
  CLI::App* psb = app.add_subcommand(
      "psb", "Run the Princeton Segmentation Benchmark: segment, score, average");
  psb->add_option("BENCHMARK_DIR", pa.benchmark,
                  "Benchmark folder (data/off + data/seg/Benchmark, or off/ + seg/)")
      ->required();
  psb->add_option("-o,--output", pa.results, "Results folder: <id>.seg and summary.json");
  psb->add_option("--ids", pa.ids, "Model ids, e.g. 1-4,21-24 (default: all)");
  psb->add_flag("--reuse", pa.reuse, "Score the .seg files already in the results folder");
  psb->add_flag("--human", pa.human, "Score the human segmentations against each other");
  psb->add_flag("--json", pa.json, "Print summary.json instead of the table");
  psb->add_option("--stage", pa.stage, "initial or full (default)")
      ->check(CLI::IsMember({"initial", "full"}));
  psb->add_option("--clusters", pa.clusters, "GMM components: a number, or auto (BIC)");
  psb->add_option("--param", pa.overrides, "Override a parameter (repeatable)");
  psb->add_option("--threads", pa.threads, "Worker threads (default: all cores)");

  RenderArgs ra;
  int ra_threads = 0;
  CLI::App* render = app.add_subcommand("render", "Draw a mesh's parts in colour to a PNG");
  render->add_option("MESH", ra.mesh, "Mesh file (.off .obj .ply .gltf .glb)")->required();
  render->add_option("--labels", ra.labels, "Labels (.seg); default: segment the mesh");
  render->add_option("-o,--output", ra.output, "PNG file to write")->required();
  add_view_options(render, ra.view, ra.azimuth, ra.elevation, ra.background, ra.supersample);
  render->add_option("--size", ra.size, "WxH pixels (default 512x512)");
  render->add_option("--threads", ra_threads, "Worker threads (default: all cores)");

  SheetArgs sa;
  int sa_threads = 0;
  CLI::App* sheet = app.add_subcommand(
      "sheet", "Tile many meshes' renders into one captioned PNG (or cefm beside humans)");
  sheet->add_option("INPUT", sa.inputs, "Mesh files or folders (searched recursively)");
  sheet->add_option("--manifest", sa.manifest, "File of mesh paths, one a line ('-': stdin)");
  sheet->add_option("--labels-dir", sa.labels_dir,
                    "Use DIR/<stem>.seg as a mesh's labels when present (else segment it)");
  sheet->add_option("--psb", sa.psb_results,
                    "A `cefm psb -o` results folder: each model's cefm result beside a human one");
  sheet->add_option("--benchmark", sa.benchmark, "The benchmark folder of --psb results");
  sheet->add_option("-o,--output", sa.output, "PNG file to write")->required();
  sheet->add_option("--columns", sa.columns, "Cells per row (default: about square; psb: 4)");
  sheet->add_option("--cell", sa.cell, "WxH pixels of each cell, caption included (256x256)");
  add_view_options(sheet, sa.view, sa.azimuth, sa.elevation, sa.background, sa.supersample);
  sheet->add_option("--threads", sa_threads, "Worker threads (default: all cores)");

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? kExitOk : kExitUsage;
  }

  try {
    if (info->parsed()) return cmd_info(info_path, info_json);
    if (segment->parsed()) return cmd_segment(seg);
    if (eval->parsed()) return cmd_eval(ev);
    if (psb->parsed()) return cmd_psb(pa);
    if (merge->parsed()) return merge_reports(merge_inputs, merge_out);
    if (render->parsed()) {
      const auto control = limit_threads(ra_threads);
      return run_render(ra);
    }
    if (sheet->parsed()) {
      const auto control = limit_threads(sa_threads);
      return run_sheet(sa);
    }
    if (batch->parsed()) {
      ba.params = params_from(ba_overrides, ba_clusters);
      ba.stage = ba_stage == "initial" ? Stage::kInitial : Stage::kFull;
      if (!ba_shard.empty()) ba.shard = parse_shard(ba_shard);
      ba.formats.clear();
      for (size_t start = 0; start <= ba_formats.size();) {
        const size_t comma = std::min(ba_formats.find(',', start), ba_formats.size());
        if (comma > start) ba.formats.push_back(ba_formats.substr(start, comma - start));
        start = comma + 1;
      }
      const auto control = limit_threads(ba_threads);
      return run_batch(ba);
    }
  } catch (const JobError& e) {
    std::cerr << "cefm: error: " << e.what() << "\n";
    return e.exit_code();
  } catch (const std::exception& e) {
    std::cerr << "cefm: internal error: " << e.what() << "\n";
    return kExitInternal;
  }
  return kExitUsage;
}

}  // namespace cefm

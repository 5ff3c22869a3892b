// `cefm eval --mesh M --seg S --ref R...`: the PSB metrics of one segmentation.
#include <cefm/evaluate.h>
#include <cefm/mesh.h>
#include <cefm/write.h>
#include <fmt/core.h>

#include <iostream>
#include <nlohmann/json.hpp>

#include "app/cli.h"
#include "app/command.h"

namespace cefm {
namespace {

using nlohmann::json;

struct EvalArgs {
  std::string mesh, seg;
  std::vector<std::string> refs;
  bool json = false;
  ReadOptions read;
};

void print_table(const EvalArgs& a, const Evaluation& e) {
  auto cd_text = [](const std::optional<double>& cd) {
    return cd ? fmt::format("{:.6f}", *cd) : std::string("no cut");
  };
  fmt::print("{:<40} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9} {:>9}\n", "reference", "CD", "HD", "Rm",
             "Rf", "1-RI", "GCE", "LCE");
  auto row = [&](const std::string& name, const Scores& s) {
    fmt::print("{:<40} {:>9} {:>9.6f} {:>9.6f} {:>9.6f} {:>9.6f} {:>9.6f} {:>9.6f}\n", name,
               cd_text(s.cd), s.hd, s.rm, s.rf, s.ri, s.gce, s.lce);
  };
  for (size_t i = 0; i < e.references.size(); ++i) row(a.refs[i], e.references[i]);
  row("mean", e.mean);
}

int run_eval(const EvalArgs& a) {
  const Mesh mesh = read_mesh(a.mesh, a.read);
  const std::vector<int32_t> labels = read_labels(a.seg, mesh.num_triangles());
  std::vector<std::vector<int32_t>> refs;
  for (const std::string& r : a.refs) refs.push_back(read_labels(r, mesh.num_triangles()));
  const Evaluation e = evaluate(mesh, labels, refs);
  if (!a.json) {
    print_table(a, e);
    return kExitOk;
  }
  json references = json::array();
  for (size_t i = 0; i < e.references.size(); ++i) {
    json j = json::parse(to_json(e.references[i]));
    j["ref"] = a.refs[i];
    references.push_back(j);
  }
  std::cout << json{{"mesh", a.mesh},
                    {"seg", a.seg},
                    {"references", references},
                    {"mean", json::parse(to_json(e.mean))}}
                   .dump(2)
            << "\n";
  return kExitOk;
}

}  // namespace

Command eval_command(CLI::App& parent) {
  auto a = std::make_shared<EvalArgs>();
  CLI::App* eval =
      parent.add_subcommand("eval", "Score a segmentation against references with the PSB metrics");
  eval->add_option("--mesh", a->mesh, "Mesh file")->required();
  eval->add_option("--seg", a->seg, "Segmentation to score (.seg)")->required();
  eval->add_option("--ref", a->refs, "Reference segmentation (.seg, repeatable)")->required();
  eval->add_flag("--json", a->json, "Print one JSON object");
  add_read_options(eval, a->read);
  return {eval, [a] { return run_eval(*a); }};
}

}  // namespace cefm

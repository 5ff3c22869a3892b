// `cefm segment MESH -o OUT... [--json] [--sdf-out FILE]`: one mesh through the library.
#include <cefm/mesh.h>
#include <cefm/segment.h>
#include <cefm/write.h>

#include <iostream>

#include "app/cli.h"
#include "app/command.h"

namespace cefm {
namespace {

struct SegmentArgs {
  std::string input;
  std::vector<std::string> outputs;
  std::string stage = "full";
  std::string clusters;
  std::vector<std::string> overrides;
  PartCounts counts;
  std::string sdf_out;
  bool json = false;
  bool print_params = false;
  int threads = 0;
  WriteOptions write;
  ReadOptions read;
};

int run_segment(const SegmentArgs& a) {
  const Params params = params_from(a.overrides, a.clusters, a.counts);
  if (a.print_params) {
    std::cout << params_to_json(params) << "\n";
    if (a.input.empty()) return kExitOk;
  }
  if (a.input.empty()) throw Error(Error::Kind::kUsage, "segment: MESH is required");
  if (a.outputs.empty() && !a.json) {
    throw Error(Error::Kind::kUsage, "segment: give -o OUT (.seg .ply .obj .json) or --json");
  }
  validate(a.write);  // before the work whose outputs it would refuse
  const auto control = limit_threads(a.threads);
  const Mesh mesh = read_mesh(a.input, a.read);
  SegmentOptions options;
  options.stage = parse_stage(a.stage);
  const Segmentation s = segment(mesh, params, options);
  for (const std::string& w : s.warnings) std::cerr << "warning: " << a.input << ": " << w << "\n";
  for (const std::string& out : a.outputs) write(out, mesh, s, a.write);
  if (!a.sdf_out.empty()) write_sdf(a.sdf_out, s.sdf_raw, s.sdf_normalized);
  if (a.json) std::cout << to_json(s) << "\n";
  return kExitOk;
}

}  // namespace

Command segment_command(CLI::App& parent) {
  auto a = std::make_shared<SegmentArgs>();
  CLI::App* segment = parent.add_subcommand("segment", "Segment a mesh into parts");
  segment->add_option("MESH", a->input, "Mesh file (.off .obj .ply .stl .gltf .glb)");
  segment->add_option("-o,--output", a->outputs,
                      "Output file; format by extension: .seg .ply .obj .json .glb .gltf "
                      "(repeatable)");
  segment->add_option("--stage", a->stage, "initial (Sec. 3.1 only) or full (default)")
      ->check(CLI::IsMember({"initial", "full"}));
  segment->add_option("--clusters", a->clusters, "GMM components: a number, or auto (BIC)");
  add_part_count_options(*segment, a->counts);
  segment->add_option("--param", a->overrides,
                      "Override a parameter, e.g. --param graph_cut.lambda=0.5 (repeatable)");
  segment->add_option("--sdf-out", a->sdf_out, "Write per-face raw and normalised SDF values");
  segment->add_option("--threads", a->threads, "Worker threads (default: all cores)")
      ->check(kThreadRange);
  segment->add_flag("--json", a->json, "Print a JSON record: faces, parts, parameters, seconds");
  segment->add_flag("--print-params", a->print_params, "Print the effective parameters as JSON");
  segment->add_flag("--color-parts", a->write.color_parts,
                    "glTF output: add a COLOR_0 attribute with each part's colour");
  segment->add_flag("--primitive-per-part", a->write.primitive_per_part,
                    "glTF output: one primitive and coloured material per part");
  segment->add_flag("--node-per-part", a->write.node_per_part,
                    "glTF output: each part of each mesh instance as a child node and mesh "
                    "'<node>.part<N>' (input materials, attributes, skin, morph targets kept); "
                    "not with --primitive-per-part");
  add_read_options(segment, a->read);
  return {segment, [a] { return run_segment(*a); }};
}

}  // namespace cefm

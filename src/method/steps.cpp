// The method's steps over one mesh's state (method/steps.h).
#include "method/steps.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <limits>
#include <map>
#include <numeric>
#include <utility>

#include "core/disjoint_sets.h"
#include "core/labels.h"
#include "core/parallel.h"
#include "geometry/graph_cut.h"
#include "geometry/simplify.h"
#include "method/creases.h"
#include "method/cut_energy.h"
#include "method/gmm.h"
#include "method/local_depth.h"
#include "method/narrowing.h"
#include "method/objects.h"
#include "method/parts.h"
#include "method/refine.h"

namespace cefm::steps {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// The warning when no SDF ray hit the mesh from inside.
constexpr const char* kNoSdfWarning =
    "no SDF ray hit the mesh from inside (open or flat surface?): the shape gives no "
    "volumetric cue, so it stays one part";

bool full(const MeshState& s) { return s.stage == Stage::kFull; }

// Progress in [0, 1], by the steps' shares of a typical run (the SDF dominates): `add` more
// of the run is behind us, or, with `at`, the run has come that far (it never goes back).
void report(MeshState& s, const char* step, double add, double at = 0.0) {
  if (!s.progress) return;
  std::lock_guard<std::mutex> lock(s.progress_mutex);
  s.progress_done = std::min(1.0, std::max(s.progress_done + add, at));
  s.progress(Progress{step, s.progress_done});
}

// The part loop's share of an object's progress: kLoopShare of it as its settled parts'
// faces grow.
constexpr double kLoopShare = 0.35;
void report_loop(MeshState& s, ObjectState& o, double fraction) {
  if (!s.progress) return;
  const double target = kLoopShare * fraction;
  double add = 0.0;
  {
    std::lock_guard<std::mutex> lock(s.progress_mutex);
    add = std::max(0.0, target - o.loop_reported);
    o.loop_reported = std::max(o.loop_reported, target);
  }
  const double faces = static_cast<double>(o.faces.size());
  const double whole = static_cast<double>(std::max(1, s.repaired.mesh.num_faces()));
  report(s, "parts", add * faces / whole);
}

// An object's share of the file, by faces.
double share(const MeshState& s, const ObjectState& o) {
  return static_cast<double>(o.faces.size()) /
         static_cast<double>(std::max(1, s.repaired.mesh.num_faces()));
}

// A warning about one object, named when the file has several.
std::string about(const MeshState& s, const ObjectState& o, const std::string& what) {
  if (s.objects.size() < 2) return what;
  size_t k = 0;
  while (k < s.objects.size() && s.objects[k].get() != &o) ++k;
  return "object " + std::to_string(k) + ": " + what;
}

// Sec. 3.1 after the SDF: GMM over the normalised SDF, the alpha-expansion cut of Eqs. 1-4,
// connected parts (small ones merged, PartsParams); each sub-step's seconds into `seconds`.
InitialLabels initial_labels_from_sdf(const Topology& topo, const std::vector<double>& nsdf,
                                      const Params& params, StageSeconds& seconds) {
  Clock::time_point t0 = Clock::now();
  InitialLabels out;
  const Gmm gmm = fit_gmm_resolved(nsdf, params.gmm);
  out.clusters = static_cast<int>(gmm.means.size());
  const std::vector<double> posteriors = gmm_posteriors(gmm, nsdf);
  seconds.gmm = seconds_since(t0);

  t0 = Clock::now();
  const LabelingProblem problem =
      initial_cut_problem(topo, nsdf, posteriors, out.clusters, params.graph_cut);
  const std::vector<int32_t> cut =
      alpha_expansion(problem, argmin_labels(problem), params.graph_cut.max_cycles);
  seconds.graph_cut = seconds_since(t0);

  // Faces of one label that are not connected become separate parts.
  t0 = Clock::now();
  out.parts = merge_small_parts(topo, connected_parts(topo, cut), params.parts);
  out.num_parts = count_labels(out.parts);
  seconds.parts = seconds_since(t0);
  return out;
}

// One record per label 0..num_parts-1: faces and area (the initial stage judges no
// convexity).
std::vector<HeuristicPart> plain_records(const Topology& topo, const std::vector<int32_t>& labels,
                                         int32_t num_parts) {
  std::vector<HeuristicPart> parts(static_cast<size_t>(num_parts));
  for (int32_t f = 0; f < topo.num_faces(); ++f) {
    HeuristicPart& p = parts[static_cast<size_t>(labels[static_cast<size_t>(f)])];
    p.faces.push_back(f);
    p.area += topo.face_areas[static_cast<size_t>(f)];
  }
  return parts;
}

// The part records after split_at_creases or refine_boundaries moved faces between parts: a
// part whose faces are those of a part before keeps its record; any other takes the depth of
// the part most of its faces came from and is left to be judged (convexity NaN), since the
// final merge judges the parts it joins itself; judge_unjudged judges the rest.
std::vector<HeuristicPart> cut_part_records(const Topology& topo,
                                            const std::vector<int32_t>& labels,
                                            const std::vector<HeuristicPart>& before) {
  std::vector<int32_t> was(labels.size(), 0);
  for (size_t p = 0; p < before.size(); ++p) {
    for (int32_t f : before[p].faces) was[static_cast<size_t>(f)] = static_cast<int32_t>(p);
  }
  std::vector<HeuristicPart> parts(static_cast<size_t>(count_labels(labels)));
  for (size_t f = 0; f < labels.size(); ++f) {
    HeuristicPart& p = parts[static_cast<size_t>(labels[f])];
    p.faces.push_back(static_cast<int32_t>(f));
    p.area += topo.face_areas[f];
  }
  std::vector<int32_t> votes;
  for (HeuristicPart& p : parts) {
    votes.assign(before.size(), 0);
    for (int32_t f : p.faces) ++votes[static_cast<size_t>(was[static_cast<size_t>(f)])];
    const auto origin = std::max_element(votes.begin(), votes.end());
    const HeuristicPart& old = before[static_cast<size_t>(origin - votes.begin())];
    p.depth = old.depth;
    // Every face from one part, and as many: the same faces.
    const bool same =
        static_cast<size_t>(*origin) == p.faces.size() && old.faces.size() == p.faces.size();
    p.convexity = same ? old.convexity : std::numeric_limits<double>::quiet_NaN();
    p.degenerate = same && old.degenerate;
  }
  return parts;
}

// Judges (Eq. 5) every record cut_part_records left unjudged.
void judge_unjudged(const TriMesh& mesh, const Topology& topo, const Params& params,
                    std::vector<HeuristicPart>& parts) {
  parallel_for(parts.size(), 1, [&](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) {
      HeuristicPart& p = parts[i];
      if (!std::isnan(p.convexity)) continue;
      const PartConvexity c = part_convexity(mesh, topo, p.faces, params.convexity);
      p.convexity = c.convexity;
      p.degenerate = c.degenerate;
    }
  });
}

// RepairParams' tolerance weld (faces stay 1:1), then the repairs segmentation needs; the
// face maps composed.
Repaired repair_input(const TriMesh& input, const RepairParams& params, RepairLog& log) {
  if (!(params.weld_tolerance > 0)) return repair_for_segmentation(input, &log);
  Repaired welded = weld_vertices(input, params.weld_tolerance * input.check().bbox.diagonal());
  Repaired repaired = repair_for_segmentation(welded.mesh, &log);
  for (int32_t& f : repaired.face_origin) f = welded.face_origin[static_cast<size_t>(f)];
  log.welded_vertices += welded.changed;
  return repaired;
}

// A scene of the whole repaired mesh for its components' rays: only when some component can
// nest, touch or be open.
std::unique_ptr<RayCaster> file_caster(const TriMesh& mesh, const Topology& topo, bool closed) {
  if (topo.num_components < 2 && closed) return nullptr;
  RayCasterOptions options;
  options.face_groups = topo.face_component;
  return std::make_unique<RayCaster>(mesh, options);
}

// Components turned to face outward, and the objects they make; rebuilds the topology where
// faces turned.
void orient_and_find_objects(MeshState& s) {
  TriMesh& mesh = s.repaired.mesh;
  const std::unique_ptr<RayCaster> caster = file_caster(mesh, s.topo, mesh.check().closed);
  const auto interrupt = [&s] { check_cancel(s); };
  const Components components = file_components(mesh, s.topo, caster.get(), interrupt);
  const Outward outward = outward_orientation(mesh, s.topo, components, caster.get());
  const Objects objects =
      find_objects(mesh, s.topo, components, caster.get(), s.params.objects, interrupt);
  if (outward.faces > 0) {
    const int32_t turned = outward.closed_flipped + outward.open_flipped;
    s.warnings.push_back("turned " + std::to_string(outward.faces) + " faces of " +
                         std::to_string(turned) + (turned == 1 ? " component" : " components") +
                         " to face outward (" + std::to_string(outward.closed_flipped) +
                         " closed, " + std::to_string(outward.open_flipped) + " open)");
    mesh = flipped(mesh, outward.flip);
    s.topo = build_topology(mesh);
  }
  if (objects.faces.size() > 1) {
    std::string what = std::to_string(objects.faces.size()) + " objects, each segmented on its own";
    if (objects.joined > 0) {
      what += " (" + std::to_string(objects.joined) + " small " +
              (objects.joined == 1 ? "piece" : "pieces") + " joined to a nearby object)";
    }
    s.warnings.push_back(what);
  }
  for (const std::vector<int32_t>& faces : objects.faces) {
    s.objects.push_back(std::make_unique<ObjectState>());
    s.objects.back()->faces = faces;
  }
}

// A per-face array of one object carried into a per-repaired-face array.
// `values` are the stand-in's faces' when the object has one (ObjectState::stand_in).
template <typename T>
void scatter(const ObjectState& o, const std::vector<T>& values, std::vector<T>& out) {
  const bool coarse = !o.stand_in.empty();
  for (size_t i = 0; i < o.faces.size(); ++i) {
    out[static_cast<size_t>(o.faces[i])] =
        values[coarse ? static_cast<size_t>(o.stand_in[i]) : i];
  }
}

// The median edge length of a mesh, each edge counted once per face side.
double median_edge(const TriMesh& mesh) {
  std::vector<double> lengths;
  lengths.reserve(3 * static_cast<size_t>(mesh.num_faces()));
  for (const Tri& t : mesh.triangles()) {
    const Vec3 &a = mesh.position(t[0]), &b = mesh.position(t[1]), &c = mesh.position(t[2]);
    lengths.push_back((b - a).norm());
    lengths.push_back((c - b).norm());
    lengths.push_back((a - c).norm());
  }
  if (lengths.empty()) return 0.0;
  const auto mid = lengths.begin() + static_cast<std::ptrdiff_t>(lengths.size() / 2);
  std::nth_element(lengths.begin(), mid, lengths.end());
  return *mid;
}

// A coarse stand-in for `mesh` when LodParams asks for one (the object is finely meshed and
// simplifies as a manifold), else std::nullopt.
std::optional<Simplified> stand_in_for(const TriMesh& mesh, const LodParams& p,
                                       const std::function<void()>& interrupt) {
  if (!p.enabled || !(p.fine_edge > 0.0) || !(p.edge_length > 0.0)) return std::nullopt;
  const double scale = std::sqrt(mesh.check().surface_area);
  if (!(median_edge(mesh) < p.fine_edge * scale)) return std::nullopt;
  return simplify_to_edge_length(mesh, p.edge_length * scale, interrupt);
}

// A per-repaired-face array carried to the input's triangles (0 where a triangle was dropped).
std::vector<double> to_input_triangles(const std::vector<double>& values,
                                       const std::vector<int32_t>& face_origin, size_t triangles) {
  std::vector<double> out(triangles, 0.0);
  for (size_t f = 0; f < face_origin.size(); ++f) {
    out[static_cast<size_t>(face_origin[f])] = values[f];
  }
  return out;
}

// Per repaired face, the SDF (raw and normalised) of the objects.
std::pair<std::vector<double>, std::vector<double>> file_sdf(const MeshState& s) {
  const size_t nf = static_cast<size_t>(s.repaired.mesh.num_faces());
  std::vector<double> raw(nf, 0.0), normalized(nf, 0.0);
  for (const auto& o : s.objects) {
    scatter(*o, o->sdf.raw, raw);
    scatter(*o, o->sdf.normalized, normalized);
  }
  return {std::move(raw), std::move(normalized)};
}

void add_seconds(StageSeconds& to, const StageSeconds& from) {
  to.topology += from.topology;
  to.sdf += from.sdf;
  to.gmm += from.gmm;
  to.graph_cut += from.graph_cut;
  to.parts += from.parts;
  to.heuristic += from.heuristic;
}

// The objects' boundary merges in the file's numbering (`global` maps each object's labels),
// those the threshold allows first, each object's steps in their own order, the lowest score
// across objects first (ties: the earlier object), then the others in the same way.
BoundaryMerges file_boundary_merges(const MeshState& s,
                                    const std::vector<std::vector<int32_t>>& global,
                                    int32_t labels) {
  BoundaryMerges out;
  out.labels = labels;
  out.input_parts = labels;
  const size_t n = s.objects.size();
  for (int pass = 0; pass < 2; ++pass) {
    std::vector<size_t> next(n), stop(n);
    for (size_t k = 0; k < n; ++k) {
      const BoundaryMerges& b = s.objects[k]->boundary;
      next[k] = pass == 0 ? 0 : static_cast<size_t>(b.default_merges);
      stop[k] = pass == 0 ? static_cast<size_t>(b.default_merges) : b.steps.size();
    }
    for (;;) {
      size_t pick = n;
      for (size_t k = 0; k < n; ++k) {
        if (next[k] >= stop[k]) continue;
        if (pick == n || s.objects[k]->boundary.steps[next[k]].score <
                             s.objects[pick]->boundary.steps[next[pick]].score) {
          pick = k;
        }
      }
      if (pick == n) break;
      MergeStep step = s.objects[pick]->boundary.steps[next[pick]++];
      const std::vector<int32_t>& to = global[pick];
      step.a = to[static_cast<size_t>(step.a)];
      step.b = to[static_cast<size_t>(step.b)];
      if (step.a > step.b) std::swap(step.a, step.b);
      step.parts = labels - static_cast<int32_t>(out.steps.size()) - 1;
      out.steps.push_back(step);
    }
    if (pass == 0) out.default_merges = static_cast<int>(out.steps.size());
  }
  return out;
}

// The parameters for the way the object's surface was read (ConcavityParams::noise_angle_deg):
// at the scale, the stages' `_at_scale` thresholds and geodesic sizes instead of ring counts.
Params reading_params(const Params& params, const SurfaceScale& surface) {
  Params out = params;
  if (surface.at_scale) {
    out.crease.weak_angle_deg = params.crease.weak_angle_at_scale_deg;
    out.merge.max_concave_fraction = params.merge.max_concave_fraction_at_scale;
    out.merge.concave_curvature = params.merge.concave_curvature_at_scale;
    out.sdf.smoothing_rings = 0;
    out.local_depth.rings = 0;
    out.refine.band_rings = 0;
  }
  return out;
}

// Makes every label of `labels` (per object face; the object's faces `faces` in the file's
// topology `topo`) one piece over manifold edges, as the steps leave them on the stand-in:
// a label's largest piece by area keeps it, and each other piece (a few faces that took it
// along a boundary) takes the label its neighbours outside it hold along most of its rim
// (ties: the lowest), in rounds until no piece changes.
void join_islands(const Topology& topo, const std::vector<int32_t>& faces,
                  std::vector<int32_t>& labels) {
  const size_t n = faces.size();
  std::vector<int32_t> local(static_cast<size_t>(topo.num_faces()), -1);
  for (size_t i = 0; i < n; ++i) local[static_cast<size_t>(faces[i])] = static_cast<int32_t>(i);
  auto each_neighbour = [&](size_t i, auto&& fn) {
    for (int32_t g : topo.face_neighbors[static_cast<size_t>(faces[i])]) {
      const int32_t j = g < 0 ? -1 : local[static_cast<size_t>(g)];
      if (j >= 0) fn(static_cast<size_t>(j));
    }
  };
  for (int round = 0; round < 64; ++round) {
    // Pieces: faces of one label connected over manifold edges, in order of their first face.
    std::vector<int32_t> piece(n, -1);
    std::vector<double> piece_area;
    std::vector<int32_t> piece_label;
    std::vector<size_t> stack;
    for (size_t i = 0; i < n; ++i) {
      if (piece[i] >= 0) continue;
      const int32_t id = static_cast<int32_t>(piece_area.size());
      piece_area.push_back(0.0);
      piece_label.push_back(labels[i]);
      piece[i] = id;
      stack.assign(1, i);
      while (!stack.empty()) {
        const size_t f = stack.back();
        stack.pop_back();
        piece_area[static_cast<size_t>(id)] += topo.face_areas[static_cast<size_t>(faces[f])];
        each_neighbour(f, [&](size_t j) {
          if (piece[j] < 0 && labels[j] == labels[i]) {
            piece[j] = id;
            stack.push_back(j);
          }
        });
      }
    }
    // Each label's largest piece (ties: the first).
    std::map<int32_t, int32_t> main_piece;
    for (size_t p = 0; p < piece_area.size(); ++p) {
      auto [it, inserted] = main_piece.emplace(piece_label[p], static_cast<int32_t>(p));
      if (!inserted && piece_area[p] > piece_area[static_cast<size_t>(it->second)]) {
        it->second = static_cast<int32_t>(p);
      }
    }
    // Every other piece's rim: the labels of the faces across it, by count.
    std::vector<std::map<int32_t, int>> rim(piece_area.size());
    bool islands = false;
    for (size_t i = 0; i < n; ++i) {
      const size_t p = static_cast<size_t>(piece[i]);
      if (main_piece[piece_label[p]] == static_cast<int32_t>(p)) continue;
      islands = true;
      each_neighbour(i, [&](size_t j) {
        if (piece[j] != piece[i]) ++rim[p][labels[j]];
      });
    }
    if (!islands) return;
    std::vector<int32_t> to(piece_area.size(), -1);
    for (size_t p = 0; p < rim.size(); ++p) {
      int best = 0;
      for (const auto& [label, count] : rim[p]) {
        if (count > best) {
          best = count;
          to[p] = label;
        }
      }
    }
    bool changed = false;
    for (size_t i = 0; i < n; ++i) {
      const int32_t t = to[static_cast<size_t>(piece[i])];
      if (t >= 0 && t != labels[i]) {
        labels[i] = t;
        changed = true;
      }
    }
    if (!changed) return;
  }
}

// The stand-in's labels and part records carried to the object's own faces: each face takes
// the label of its stand-in face, so every part keeps at least the faces it continues (a face
// that survived the collapses stands for itself); then each part is made one piece again
// (join_islands) and the labels are renumbered in order of their first face, as the steps
// number them, with the boundary merges' steps renamed to match (each names the groups it
// joins by their smallest label). A part's area becomes its faces' own; its convexity stays
// the stand-in's.
void carry_back(const MeshState& s, ObjectState& o) {
  const size_t n = o.faces.size();
  std::vector<int32_t> labels(n);
  for (size_t i = 0; i < n; ++i) labels[i] = o.labels[static_cast<size_t>(o.stand_in[i])];
  join_islands(s.topo, o.faces, labels);
  const size_t m = o.records.size();
  std::vector<int32_t> renamed(m, -1);
  int32_t next = 0;
  for (int32_t& l : labels) {
    int32_t& r = renamed[static_cast<size_t>(l)];
    if (r < 0) r = next++;
    l = r;
  }
  for (int32_t& r : renamed) {
    if (r < 0) r = next++;  // no face kept it (not expected): numbered after the others
  }
  std::vector<HeuristicPart> records(m);
  for (size_t l = 0; l < m; ++l) {
    records[static_cast<size_t>(renamed[l])] = std::move(o.records[l]);
  }
  for (HeuristicPart& r : records) {
    r.faces.clear();
    r.area = 0.0;
  }
  for (size_t i = 0; i < n; ++i) {
    HeuristicPart& r = records[static_cast<size_t>(labels[i])];
    r.faces.push_back(static_cast<int32_t>(i));
    r.area += s.topo.face_areas[static_cast<size_t>(o.faces[i])];
  }
  // The steps again, each joining the groups of its two labels under the smaller name.
  DisjointSets group(m);
  for (MergeStep& step : o.boundary.steps) {
    const int32_t a = group.find(renamed[static_cast<size_t>(step.a)]);
    const int32_t b = group.find(renamed[static_cast<size_t>(step.b)]);
    step.a = std::min(a, b);
    step.b = std::max(a, b);
    group.unite(a, b);
  }
  o.records = std::move(records);
  o.labels = std::move(labels);
}

}  // namespace

ObjectState::ObjectState() = default;
ObjectState::~ObjectState() = default;

MeshState::MeshState(InputMesh mesh, const Params& p, const SegmentOptions& options)
    : input(std::move(mesh)),
      params(p),
      stage(options.stage),
      progress(options.progress),
      cancel(options.cancel),
      start(Clock::now()) {
  if (options.clusters) {
    const int k = *options.clusters;
    if (k < 0 || k > 16) {
      throw Error(Error::Kind::kUsage,
                  "clusters must be 0 (automatic) or 1 to 16, not " + std::to_string(k));
    }
    params.gmm.clusters = k;
  }
  if (options.threads < 0) {
    throw Error(Error::Kind::kUsage,
                "threads must be 0 (all) or positive, not " + std::to_string(options.threads));
  }
  if (stage != Stage::kInitial && stage != Stage::kFull) {
    throw Error(Error::Kind::kUsage, "unknown stage");
  }
}

MeshState::~MeshState() = default;

void check_cancel(const MeshState& state) {
  if (state.cancel != nullptr && state.cancel->load(std::memory_order_relaxed)) {
    throw Error(Error::Kind::kCancelled, state.input.name + ": cancelled");
  }
}

void prepare(MeshState& s) {
  check_cancel(s);
  const InputMesh& in = s.input;
  if (in.geometry->num_faces() == 0) {
    throw Error(Error::Kind::kInvalidInput, in.name + ": the mesh has no faces");
  }
  s.warnings = *in.warnings;
  RepairLog log;
  s.repaired = repair_input(*in.geometry, s.params.repair, log);
  check_cancel(s);
  for (const std::string& m : log.messages()) s.warnings.push_back(m);
  if (s.repaired.mesh.num_faces() == 0) {
    throw Error(Error::Kind::kInvalidInput,
                in.name + ": every face is degenerate; nothing to segment");
  }
  const MeshCheck& c = s.repaired.mesh.check();
  if (!c.closed) {
    s.warnings.push_back("the surface is open (" + std::to_string(c.boundary_edges) +
                         " boundary edges): volumes are taken with holes closed");
  }
  if (c.non_manifold_edges > 0) {
    s.warnings.push_back(std::to_string(c.non_manifold_edges) +
                         " non-manifold edges: faces across them are not neighbours");
  }
  const Clock::time_point t0 = Clock::now();
  // A mesh of one component is one object: it moves into its own frame (method/objects.h) at
  // once, so that its topology is built once.
  if (manifold_component_count(s.repaired.mesh) == 1) {
    std::vector<int32_t> all(static_cast<size_t>(s.repaired.mesh.num_faces()));
    std::iota(all.begin(), all.end(), 0);
    s.repaired.mesh = object_mesh(s.repaired.mesh, all);
    s.file_is_object = true;
  }
  s.topo = build_topology(s.repaired.mesh);
  orient_and_find_objects(s);
  s.seconds.topology = seconds_since(t0);
  check_cancel(s);
  report(s, "prepare", 0.0, 0.05);
}

void object_prepare(MeshState& s, ObjectState& o) {
  check_cancel(s);
  const Clock::time_point t0 = Clock::now();
  bool whole = s.file_is_object;
  if (whole) {
    o.mesh = &s.repaired.mesh;
  } else {
    o.own_mesh = std::make_unique<TriMesh>(object_mesh(s.repaired.mesh, o.faces));
    o.mesh = o.own_mesh.get();
  }
  if (full(s)) {
    std::optional<Simplified> coarse =
        stand_in_for(*o.mesh, s.params.lod, [&s] { check_cancel(s); });
    if (coarse) {
      o.own_mesh = std::make_unique<TriMesh>(std::move(coarse->mesh));
      o.mesh = o.own_mesh.get();
      o.stand_in = std::move(coarse->face_of);
      whole = false;
    }
  }
  check_cancel(s);
  // Geometry at the scale of parts and the SDF's ray-casting scene: both depend on the mesh
  // only, so they are built side by side.
  parallel_invoke(
      [&] {
        if (whole) {
          o.topo = &s.topo;
        } else {
          o.own_topo = std::make_unique<Topology>(build_topology(*o.mesh));
          o.topo = o.own_topo.get();
        }
        // A stand-in is read at the scale of parts: its face rings are not the input's.
        ConcavityParams concavity = s.params.concavity;
        if (!o.stand_in.empty() && s.params.lod.at_scale) concavity.noise_angle_deg = 0.0;
        o.surface = surface_at_scale(*o.mesh, *o.topo, concavity, [&s] { check_cancel(s); });
      },
      [&] { o.caster = std::make_unique<RayCaster>(*o.mesh, sdf_caster_options(s.params.sdf)); });
  o.reading = reading_params(s.params, o.surface);
  o.seconds.topology = seconds_since(t0);
  check_cancel(s);
}

void shape_diameter(MeshState& s, ObjectState& o) {
  check_cancel(s);
  const Clock::time_point t0 = Clock::now();
  // The rays of one face at a time, so a raised cancel flag stops the longest step too.
  const RayCaster& caster = *o.caster;
  const SdfRayFunction cast = [&s, &caster](const CasterRay* r, std::size_t n, CasterHit* h) {
    check_cancel(s);
    caster.intersect(r, n, h, Facing::kFirstHitInside);
  };
  o.sdf = compute_sdf(*o.mesh, *o.topo, o.reading.sdf, cast,
                      o.reading.sdf.smoothed_axis ? &o.surface.face_normals : nullptr);
  o.caster.reset();
  if (o.sdf.faces_without_hits == o.mesh->num_faces())
    o.warnings.push_back(about(s, o, kNoSdfWarning));
  o.seconds.sdf = seconds_since(t0);
  report(s, "sdf", (full(s) ? 0.45 : 0.75) * share(s, o));
}

void initial_segmentation(MeshState& s, ObjectState& o) {
  check_cancel(s);
  const Clock::time_point t0 = Clock::now();
  // Local depth (Sec. 3.2.2, needed by the splits and the final merge) depends on the mesh
  // only, so it runs beside the GMM, the cut and the parts.
  parallel_invoke(
      [&] { o.initial = initial_labels_from_sdf(*o.topo, o.sdf.normalized, o.reading, o.seconds); },
      [&] {
        if (full(s)) o.local_depth = local_depth(*o.mesh, *o.topo, o.reading.local_depth);
      });
  // What local depth added to the wall clock (nothing when a thread was free for it).
  o.local_depth_extra =
      std::max(0.0, seconds_since(t0) - o.seconds.gmm - o.seconds.graph_cut - o.seconds.parts);
  report(s, "initial", (full(s) ? 0.1 : 0.15) * share(s, o));
}

std::vector<PartTask> open_parts(MeshState& s, ObjectState& o) {
  check_cancel(s);
  o.heuristic_start = Clock::now();
  if (!full(s)) return {};
  o.parts = std::make_unique<PartLoop>(*o.mesh, *o.topo, o.sdf.normalized, o.local_depth, o.reading,
                                       [&s] { check_cancel(s); });
  return o.parts->open(o.initial.parts);
}

void part_done(MeshState& s, ObjectState& o) {
  report_loop(s, o,
              static_cast<double>(o.parts->final_faces()) /
                  static_cast<double>(std::max<size_t>(1, o.faces.size())));
  check_cancel(s);
}

namespace {

constexpr double kRightAngle = 0.5 * 3.14159265358979323846;

// NarrowingParams: the parts the threshold's merges give are cut where they narrow, the
// labels before the merge with them (one per old label and piece), and the merge's steps are
// replayed around the cuts (replay_merges): the threshold's answer is the old one with the
// cuts, and a part count below it undoes the cuts first, the least held first.
void cut_narrowings(MeshState& s, ObjectState& o, HeuristicLog& log) {
  check_cancel(s);
  const std::vector<int32_t> name =
      cut_groups(o.boundary.steps, o.boundary.default_merges, o.boundary.labels);
  std::vector<int32_t> merged(o.labels.size());
  for (size_t f = 0; f < merged.size(); ++f) {
    merged[f] = name[static_cast<size_t>(o.labels[f])];
  }
  const NarrowingCuts cuts = cut_at_narrowings(*o.mesh, *o.topo, merged, o.reading.narrowing,
                                               o.topo->total_area, o.sdf.raw,
                                               [&s] { check_cancel(s); });
  if (cuts.cuts == 0) return;
  // The labels before the merge, cut with the parts: one per old label and piece.
  std::map<std::pair<int32_t, int32_t>, int32_t> number;
  std::vector<int32_t> old_of, piece_of;
  for (size_t f = 0; f < merged.size(); ++f) {
    const auto key = std::make_pair(o.labels[f], cuts.labels[f]);
    const auto [it, added] = number.emplace(key, static_cast<int32_t>(number.size()));
    if (added) {
      old_of.push_back(key.first);
      piece_of.push_back(key.second);
    }
    o.labels[f] = it->second;
  }
  log.parts = cut_part_records(*o.topo, o.labels, log.parts);
  // How strongly each piece is held apart from the rest of its part: the final merge's value
  // of its cut as a boundary wholly concave, at a right angle.
  const size_t pieces = static_cast<size_t>(cuts.num_labels);
  std::vector<double> area(pieces, 0.0), part_area(name.size(), 0.0);
  std::vector<int32_t> part_of(pieces, 0);
  for (size_t f = 0; f < merged.size(); ++f) {
    area[static_cast<size_t>(cuts.labels[f])] += o.topo->face_areas[f];
    part_area[static_cast<size_t>(merged[f])] += o.topo->face_areas[f];
    part_of[static_cast<size_t>(cuts.labels[f])] = merged[f];
  }
  std::vector<MergeBoundary> ring(pieces);
  for (size_t e = 0; e < cuts.cut_edges.size(); ++e) {
    if (!cuts.cut_edges[e]) continue;
    const double len = o.topo->edge_lengths[e];
    for (int32_t f : o.topo->edge_faces[e]) {
      MergeBoundary& b = ring[static_cast<size_t>(cuts.labels[static_cast<size_t>(f)])];
      b.length += len;
      b.concave_length += len;
      b.signed_angle += len * kRightAngle;
      b.edges += 1;
    }
  }
  std::vector<double> score(pieces, 0.0);
  for (size_t k = 0; k < pieces; ++k) {
    const double rest = part_area[static_cast<size_t>(part_of[k])] - area[k];
    score[k] = pair_value(ring[k], std::min(area[k], rest), o.reading.merge);
  }
  o.boundary = replay_merges(o.boundary, old_of, piece_of, score, area);
}

}  // namespace

void object_merge(MeshState& s, ObjectState& o) {
  check_cancel(s);
  if (!full(s)) {
    o.labels = o.initial.parts;
    o.records = plain_records(*o.topo, o.labels, o.initial.num_parts);
    o.boundary.labels = o.initial.num_parts;
    o.boundary.input_parts = o.initial.num_parts;
    return;
  }
  HeuristicLog log;
  o.labels = o.parts->finish(&log);
  o.parts.reset();
  const Params& reading = o.reading;
  if (s.params.crease.enabled) {
    check_cancel(s);
    const std::vector<int32_t> regions =
        o.surface.at_scale ? crease_regions(*o.topo, o.surface.face_concavity, reading.crease)
                           : crease_regions(*o.topo, o.surface.edges, reading.crease);
    o.labels = split_at_creases(*o.topo, o.labels, regions, reading.crease);
    log.parts = cut_part_records(*o.topo, o.labels, log.parts);
  }
  if (s.params.refine.enabled && s.params.merge.enabled) {
    check_cancel(s);
    o.labels = refine_boundaries(*o.mesh, *o.topo, o.surface.edges, o.labels, reading.refine);
    log.parts = cut_part_records(*o.topo, o.labels, log.parts);
  }
  o.boundary.labels = static_cast<int32_t>(log.parts.size());
  o.boundary.input_parts = o.boundary.labels;
  if (s.params.merge.enabled) {
    check_cancel(s);
    o.boundary = boundary_merges(*o.mesh, *o.topo, o.surface.edges, o.labels, o.local_depth,
                                 reading, [&s] { check_cancel(s); });
    if (s.params.narrowing.enabled) cut_narrowings(s, o, log);
  }
  o.records = std::move(log.parts);
  if (!o.stand_in.empty()) carry_back(s, o);
  o.counts.generations = log.generations;
  o.counts.splits_tried = log.splits_tried;
  o.counts.splits_kept = log.splits_kept;
  o.counts.splits_rejected = log.splits_rejected;
  o.counts.depth_capped = log.depth_capped;
  o.seconds.heuristic = o.local_depth_extra + seconds_since(o.heuristic_start);
  report_loop(s, o, 1.0);
}

void merge(MeshState& s) {
  check_cancel(s);
  const Clock::time_point t0 = Clock::now();
  const size_t nf = static_cast<size_t>(s.repaired.mesh.num_faces());
  // The file's labels before the merge, in order of each part's smallest face, and each
  // object's labels in that numbering.
  std::vector<std::vector<int32_t>> global(s.objects.size());
  std::vector<int32_t> object_of(nf, 0), local(nf, 0);
  for (size_t k = 0; k < s.objects.size(); ++k) {
    const ObjectState& o = *s.objects[k];
    global[k].assign(o.records.size(), -1);
    for (size_t i = 0; i < o.faces.size(); ++i) {
      object_of[static_cast<size_t>(o.faces[i])] = static_cast<int32_t>(k);
      local[static_cast<size_t>(o.faces[i])] = o.labels[i];
    }
  }
  s.premerge_labels.assign(nf, 0);
  int32_t labels = 0;
  for (size_t f = 0; f < nf; ++f) {
    int32_t& g = global[static_cast<size_t>(object_of[f])][static_cast<size_t>(local[f])];
    if (g < 0) g = labels++;
    s.premerge_labels[f] = g;
  }
  s.premerge_parts = labels;
  // The part records in the file's numbering, their faces the file's.
  std::vector<HeuristicPart> records(static_cast<size_t>(labels));
  for (size_t k = 0; k < s.objects.size(); ++k) {
    ObjectState& o = *s.objects[k];
    for (size_t l = 0; l < o.records.size(); ++l) {
      HeuristicPart& r = records[static_cast<size_t>(global[k][l])];
      r = std::move(o.records[l]);
      for (int32_t& f : r.faces) f = o.faces[static_cast<size_t>(f)];
    }
    const HeuristicCounts& c = o.counts;
    s.counts.generations = std::max(s.counts.generations, c.generations);
    s.counts.splits_tried += c.splits_tried;
    s.counts.splits_kept += c.splits_kept;
    s.counts.splits_rejected += c.splits_rejected;
    s.counts.depth_capped += c.depth_capped;
    add_seconds(s.seconds, o.seconds);
  }
  s.labels = s.premerge_labels;
  if (full(s) && s.params.merge.enabled) {
    MergeResult merged =
        finish_merge(s.repaired.mesh, s.topo, s.premerge_labels,
                     file_boundary_merges(s, global, labels), s.params, [&s] { check_cancel(s); });
    records = join_merged_parts(std::move(records), merged);
    s.labels = std::move(merged.labels);
    s.counts.merges = merged.merges;
    s.hierarchy = std::move(merged.hierarchy);
    s.threshold_merges = merged.default_merges;
    for (std::string& w : merged.warnings) s.warnings.push_back(std::move(w));
  }
  if (full(s)) judge_unjudged(s.repaired.mesh, s.topo, s.params, records);
  s.part_info.reserve(records.size());
  for (const HeuristicPart& p : records) {
    s.part_info.push_back({static_cast<int32_t>(p.faces.size()), p.area, p.convexity, p.depth});
  }
  for (const auto& o : s.objects) {
    for (const std::string& w : o->warnings) s.warnings.push_back(w);
  }
  if (full(s)) s.seconds.heuristic += seconds_since(t0);
  report(s, "merge", 0.0, 0.98);
}

Segmentation result(MeshState& s) {
  const InputMesh& in = s.input;
  const size_t triangles = static_cast<size_t>(in.geometry->num_faces());
  Segmentation out;
  out.input = in.name;
  out.faces = in.faces;
  out.triangles = static_cast<int64_t>(triangles);
  out.stage = s.stage;
  out.params = s.params;
  out.triangle_labels = labels_to_input(*in.geometry, s.repaired.face_origin, s.labels);
  out.labels = face_labels(*in.face_origin, in.faces, out.triangle_labels);
  out.num_parts = static_cast<int32_t>(s.part_info.size());
  out.objects = static_cast<int32_t>(s.objects.size());
  size_t largest = 0;
  for (size_t k = 0; k < s.objects.size(); ++k) {
    out.initial_parts += s.objects[k]->initial.num_parts;
    out.rays += s.objects[k]->sdf.rays;
    if (s.objects[k]->surface.at_scale) ++out.objects_at_scale;
    if (s.objects[k]->faces.size() > s.objects[largest]->faces.size()) largest = k;
  }
  out.clusters = s.objects.empty() ? 0 : s.objects[largest]->initial.clusters;
  out.parts = std::move(s.part_info);
  const auto [raw, normalized] = file_sdf(s);
  out.sdf_raw = to_input_triangles(raw, s.repaired.face_origin, triangles);
  out.sdf_normalized = to_input_triangles(normalized, s.repaired.face_origin, triangles);
  out.heuristic = s.counts;
  out.premerge_triangle_labels =
      labels_to_input(*in.geometry, s.repaired.face_origin, s.premerge_labels);
  out.premerge_parts = s.premerge_parts;
  out.threshold_merges = s.threshold_merges;
  out.merges.reserve(s.hierarchy.size());
  for (const MergeStep& m : s.hierarchy) {
    out.merges.push_back(
        {m.a, m.b, m.score,
         m.kind == MergeStep::Kind::kBoundary ? Merge::Kind::kBoundary : Merge::Kind::kProximity,
         m.parts});
  }
  if (in.faces != static_cast<int64_t>(triangles)) out.triangle_faces = *in.face_origin;
  out.warnings = std::move(s.warnings);
  out.seconds = s.seconds;
  out.seconds.total = seconds_since(s.start);
  if (s.progress) {
    std::lock_guard<std::mutex> lock(s.progress_mutex);
    s.progress_done = 1.0;
    s.progress(Progress{"merge", 1.0});
  }
  return out;
}

SdfValues sdf_values(MeshState& s) {
  const size_t triangles = static_cast<size_t>(s.input.geometry->num_faces());
  SdfValues out;
  const auto [raw, normalized] = file_sdf(s);
  out.raw = to_input_triangles(raw, s.repaired.face_origin, triangles);
  out.normalized = to_input_triangles(normalized, s.repaired.face_origin, triangles);
  out.warnings = std::move(s.warnings);
  for (const auto& o : s.objects) {
    out.faces_without_hits += o->sdf.faces_without_hits;
    out.rays += o->sdf.rays;
    for (const std::string& w : o->warnings) out.warnings.push_back(w);
  }
  return out;
}

void run_object(MeshState& s, ObjectState& o) {
  object_prepare(s, o);
  shape_diameter(s, o);
  initial_segmentation(s, o);
  std::vector<PartTask> tasks = open_parts(s, o);
  if (!tasks.empty()) {
    parallel_for_each_fed(std::move(tasks), [&s, &o](PartTask& task, const auto& feed) {
      for (PartTask& piece : o.parts->advance(std::move(task))) feed(std::move(piece));
      part_done(s, o);
    });
  }
  object_merge(s, o);
}

Segmentation run(MeshState& s) {
  prepare(s);
  // The objects side by side; a failure is kept and raised after the loop (the first
  // object's that failed), never thrown across it.
  std::vector<std::exception_ptr> failed(s.objects.size());
  parallel_for(s.objects.size(), 1, [&](size_t begin, size_t end) {
    for (size_t k = begin; k < end; ++k) {
      try {
        run_object(s, *s.objects[k]);
      } catch (...) {
        failed[k] = std::current_exception();
      }
    }
  });
  for (const std::exception_ptr& e : failed) {
    if (e) std::rethrow_exception(e);
  }
  merge(s);
  return result(s);
}

std::vector<HeuristicPart> join_merged_parts(std::vector<HeuristicPart> parts,
                                             const MergeResult& merge) {
  if (parts.size() != merge.part_of.size()) {
    throw std::invalid_argument("join_merged_parts: parts do not match the merge's labels");
  }
  std::vector<HeuristicPart> out(merge.merged.size());
  std::vector<uint8_t> seen(merge.merged.size(), 0);
  for (size_t l = 0; l < parts.size(); ++l) {
    if (merge.part_of[l] < 0) continue;  // a label without faces
    const size_t p = static_cast<size_t>(merge.part_of[l]);
    HeuristicPart& from = parts[l];
    HeuristicPart& to = out[p];
    if (!seen[p]) {
      seen[p] = 1;
      to = std::move(from);
      continue;
    }
    to.faces.insert(to.faces.end(), from.faces.begin(), from.faces.end());
    to.area += from.area;
    to.depth = std::min(to.depth, from.depth);
  }
  for (size_t p = 0; p < out.size(); ++p) {
    if (!merge.merged[p]) continue;
    std::sort(out[p].faces.begin(), out[p].faces.end());
    out[p].convexity = merge.convexity[p].convexity;
    out[p].degenerate = merge.convexity[p].degenerate;
  }
  return out;
}

std::vector<int32_t> face_labels(const std::vector<int32_t>& face_origin, int64_t input_faces,
                                 const std::vector<int32_t>& tri) {
  std::vector<int32_t> out(static_cast<size_t>(input_faces), 0);
  if (static_cast<int64_t>(tri.size()) == input_faces) {
    for (size_t t = 0; t < tri.size(); ++t) out[static_cast<size_t>(face_origin[t])] = tri[t];
    return out;
  }
  // Sorted (face, label) pairs: the longest run of one label within a face wins.
  std::vector<std::pair<int32_t, int32_t>> by_face(tri.size());
  for (size_t t = 0; t < tri.size(); ++t) by_face[t] = {face_origin[t], tri[t]};
  std::sort(by_face.begin(), by_face.end());
  for (size_t i = 0; i < by_face.size();) {
    size_t j = i;
    int32_t best = by_face[i].second, best_count = 0;
    while (j < by_face.size() && by_face[j].first == by_face[i].first) {
      size_t k = j;
      while (k < by_face.size() && by_face[k] == by_face[j]) ++k;
      if (static_cast<int32_t>(k - j) > best_count) {
        best_count = static_cast<int32_t>(k - j);
        best = by_face[j].second;
      }
      j = k;
    }
    out[static_cast<size_t>(by_face[i].first)] = best;
    i = j;
  }
  return out;
}

}  // namespace cefm::steps

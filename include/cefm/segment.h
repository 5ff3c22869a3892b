// cefm::segment: the CEFM method on one mesh, and the shape diameter function alone.
//
// segment() repairs the mesh for segmentation (welds identical positions, drops degenerate
// and duplicate triangles, splits non-manifold vertices; each repair becomes a warning), then
// runs the method (docs/METHOD.md): the shape diameter function by ray casting, a Gaussian
// mixture, the alpha-expansion graph cut and connected parts (the initial stage); then, for
// the full method, the convexity test and fast-marching split of every part until no part
// changes, the cut along closed concave creases, the refinement of part boundaries onto
// concave creases, and the final merge of parts that meet without a concave crease. Labels
// are carried back to the mesh as it was given: one per triangle, and one per input face.
//
// Results are the same for any thread count and any number of concurrent calls. Each call
// runs the method's steps in order: prepare, sdf, initial, parts (one step per part), merge;
// between steps it checks the cancel flag and reports progress.
#pragma once

#include <cefm/error.h>
#include <cefm/mesh.h>
#include <cefm/params.h>

#include <atomic>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace cefm {

// kInitial: the paper's Sec. 3.1 only (SDF, GMM, graph cut, connected parts);
// kFull: the whole method, with cefm's final merge (MergeParams::enabled).
enum class Stage { kInitial, kFull };

// Where a running segment() is: `step` is "prepare", "sdf", "initial", "parts" or "merge";
// `fraction` in [0, 1] grows with every report of one call and ends at 1.
struct Progress {
  const char* step = "";
  double fraction = 0.0;
};

struct SegmentOptions {
  Stage stage = Stage::kFull;
  // GMM components, overriding Params::gmm.clusters: 0 chooses by BIC, else 1..16.
  std::optional<int> clusters;
  // Worker threads for this call; 0 runs in the caller's thread pool (every core unless the
  // process limited it). Labels do not depend on it.
  int threads = 0;
  // Called after each step, one call at a time (possibly from a worker thread). An exception
  // it throws stops the segmentation and reaches the caller.
  std::function<void(const Progress&)> progress;
  // Checked between steps and between parts: once it reads true, segment() throws
  // cefm::Error (Kind::kCancelled). The flag must outlive the call.
  const std::atomic<bool>* cancel = nullptr;
};

// One final part. `convexity` is C(P) of paper Eq. 5 (1 for a flat or tiny part).
struct PartInfo {
  int32_t faces = 0;  // triangles of the repaired mesh
  double area = 0.0;  // mesh units squared
  double convexity = 1.0;
  int depth = 0;  // fast-marching splits that made it (0: an initial part)
};

// Wall-clock seconds of one call: `total` from start to finish; `topology` includes building
// the ray-casting scene, which runs beside it; `heuristic` is the part loop of Sec. 3.2 and
// the final merge, plus whatever local depth (computed beside the GMM and the cut) added.
struct StageSeconds {
  double total = 0, topology = 0, sdf = 0, gmm = 0, graph_cut = 0, parts = 0, heuristic = 0;
};

// What the part loop of Sec. 3.2 and the final merge did (all 0 for Stage::kInitial).
struct HeuristicCounts {
  int generations = 0;   // deepest part judged + 1
  int splits_tried = 0;  // parts whose C(P) was below the threshold and were split
  int splits_kept = 0;
  int splits_rejected = 0;  // the split gave one side, or a side below the size guards
  int depth_capped = 0;     // parts left whole because of IterationParams::max_depth
  int merges = 0;           // pairs joined by the final merge
};

// One step of the final merge's hierarchy: part b joins part a (a < b), each part named by
// its smallest pre-merge label (Segmentation::premerge_triangle_labels), leaving `parts`
// parts. kBoundary: the two share a boundary and `score` is its concavity (MergeParams::
// criterion's value; the first Segmentation::threshold_merges steps are those at most the
// threshold, in order). kProximity: they share none (separate pieces, or pieces touching only
// at non-manifold vertices) and `score` is (gap + min(size_a, size_b)) / the mesh's
// bounding-box diagonal, gap the smallest distance between their vertices (exact when small,
// else an upper bound from a grid; a union's gap is its members' smallest), size a part's
// bounding-box diagonal: small, close pieces join first, the smallest score first.
struct Merge {
  enum class Kind { kBoundary, kProximity };
  int32_t a = 0, b = 0;
  double score = 0.0;
  Kind kind = Kind::kBoundary;
  int32_t parts = 0;
};

struct Segmentation {
  std::string input;  // the mesh's name (its file's path when read from one)
  int64_t faces = 0;  // faces as the input counts them
  int64_t triangles = 0;
  Stage stage = Stage::kFull;
  Params params;  // the parameters used (clusters resolved from the options)
  // One label per input face (what `.seg` holds; polygons take the label most of their
  // triangles have), and one per triangle, both in 0..num_parts-1; `parts[l]` describes
  // label l. Triangles the repair dropped take the label of a nearest kept neighbour.
  std::vector<int32_t> labels;
  std::vector<int32_t> triangle_labels;
  int32_t num_parts = 0;
  int32_t initial_parts = 0;    // parts after Sec. 3.1, over every object
  int clusters = 0;             // GMM components used (for the object of the most triangles)
  int32_t objects = 1;          // the file's objects, each segmented on its own
  // Of those, the ones rough enough (scan noise) to be read at the scale of parts
  // (ConcavityParams::noise_angle_deg).
  int32_t objects_at_scale = 0;
  int64_t rays = 0;             // SDF rays cast (SdfParams: rays, first_rays)
  std::vector<PartInfo> parts;  // per label
  // Per triangle: the raw SDF (mesh units) and its normalised value in [0, 1]; 0 for
  // triangles the repair dropped.
  std::vector<double> sdf_raw, sdf_normalized;
  StageSeconds seconds;
  HeuristicCounts heuristic;
  // In order: the reader's, the repairs', the segmentation's (e.g. no SDF ray hit).
  std::vector<std::string> warnings;
  // The final merge's hierarchy, so that any part count can be cut from it (labels_at):
  // per triangle the labels before the merge (0..premerge_parts-1, in order of each part's
  // smallest triangle), and every merge step down to one part (empty for Stage::kInitial or
  // MergeParams::enabled false, where the labels before the merge are the labels). The labels
  // above are the first heuristic.merges steps applied; threshold_merges is how many steps the
  // threshold alone takes (the answer without MergeParams::parts / min_parts / max_parts).
  std::vector<int32_t> premerge_triangle_labels;
  int32_t premerge_parts = 0;
  std::vector<Merge> merges;
  int threshold_merges = 0;
  // Per triangle, its input face; empty when every face is one triangle.
  std::vector<int32_t> triangle_faces;
};

// Labels of the cut of `segmentation`'s merge hierarchy with `parts` parts, numbered as the
// merge numbers them (in order of each part's smallest face): per triangle, and per input
// face (a polygon takes the label most of its triangles carry; ties: the lowest). A count
// above premerge_parts gives the labels before the merge; below what the hierarchy reaches,
// its last step's. labels_at(s, s.num_parts) is s.labels. Throws cefm::Error (kUsage) when
// parts < 1.
std::vector<int32_t> triangle_labels_at(const Segmentation& segmentation, int32_t parts);
std::vector<int32_t> labels_at(const Segmentation& segmentation, int32_t parts);

// The full method with the default parameters, as `cefm segment MESH` runs it.
Segmentation segment(const Mesh& mesh);
// Throws cefm::Error: kInvalidInput when the mesh has no triangles or only degenerate
// ones; kUsage for a parameter out of its range (validate(), params.h) or an out-of-range
// option (clusters outside 0..16, threads < 0); kCancelled when the cancel flag was raised;
// kInternal for anything else that fails.
Segmentation segment(const Mesh& mesh, const Params& params, const SegmentOptions& options = {});

// The shape diameter function alone (paper Sec. 3.1, docs/METHOD.md step 1), on the mesh
// repaired as segment() repairs it, per triangle of the mesh as given (0 where a triangle
// was dropped). Uses params.sdf and params.repair; options.stage and clusters are ignored.
struct SdfValues {
  std::vector<double> raw;         // mesh units
  std::vector<double> normalized;  // [0, 1]
  int64_t faces_without_hits = 0;  // repaired triangles without a value from rays (filled in)
  int64_t rays = 0;                // rays cast
  std::vector<std::string> warnings;
};
SdfValues sdf(const Mesh& mesh, const Params& params = {}, const SegmentOptions& options = {});

// The fields of a segmentation's records by the names every front end uses (to_json below,
// the Python package's dicts): f(name, value) once per field, in order.
template <typename F>
void for_each_field(const PartInfo& p, F&& f) {
  f("faces", p.faces);
  f("area", p.area);
  f("convexity", p.convexity);
  f("depth", p.depth);
}
template <typename F>
void for_each_field(const StageSeconds& s, F&& f) {
  f("total", s.total);
  f("topology", s.topology);
  f("sdf", s.sdf);
  f("gmm", s.gmm);
  f("graph_cut", s.graph_cut);
  f("parts", s.parts);
  f("heuristic", s.heuristic);
}
template <typename F>
void for_each_field(const HeuristicCounts& h, F&& f) {
  f("generations", h.generations);
  f("splits_tried", h.splits_tried);
  f("splits_kept", h.splits_kept);
  f("splits_rejected", h.splits_rejected);
  f("depth_capped", h.depth_capped);
  f("merges", h.merges);
}

// The JSON record `cefm segment --json` prints and `.json` outputs hold: input, faces,
// triangles, stage, clusters, initial_parts, parts, seconds per stage, part_list, warnings,
// parameters, and the merge hierarchy: premerge_parts, threshold_merges, merges_applied and
// merges (each {"a", "b", "score", "kind": "boundary" or "proximity", "parts"}; a score that
// is not finite is null). `indent` spaces per level; -1 puts it on one line.
std::string to_json(const Segmentation& segmentation, int indent = 2);

}  // namespace cefm

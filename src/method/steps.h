// The CEFM method written once, as named steps over one mesh's state (docs/METHOD.md).
//
//   prepare (repair, orient, objects)
//     -> per object: object_prepare -> sdf -> initial
//                    -> (per part: check -> split -> settle, until none is open)
//                    -> object_merge (creases, refinement, boundary merges)
//     -> merge (across the file: proximity, the cut, numbering) -> result
//
// cefm::segment() runs the steps in order on the calling thread (the objects and their parts
// through cefm::parallel_for and parallel_for_each_fed); the flow graph of src/batch runs the
// same steps as nodes across meshes, objects and parts. Everything a result carries (labels,
// part info, warnings, seconds per stage, the loop's counters) is built here and nowhere
// else, so every path gives the same Segmentation. Each step records its own wall-clock time
// into the state.
#pragma once

#include <cefm/params.h>
#include <cefm/segment.h>

#include <chrono>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "core/topology.h"
#include "core/tri_mesh.h"
#include "geometry/ray_caster.h"
#include "method/concavity.h"
#include "method/heuristic.h"
#include "method/merge.h"
#include "method/sdf.h"

namespace cefm::steps {

// GMM, cut and connected parts of Sec. 3.1.
struct InitialLabels {
  int clusters = 0;
  std::vector<int32_t> parts;  // per object face, 0..num_parts-1 in order of first face
  int32_t num_parts = 0;
};

// What the steps need of the mesh they are given: its triangles as read (validated, not
// repaired), how the input counted its faces, and the reader's warnings. The pointed-to data
// must outlive the state (src/api/mesh_data.h makes one of a cefm::Mesh).
struct InputMesh {
  std::string name;
  const TriMesh* geometry = nullptr;
  const std::vector<int32_t>* face_origin = nullptr;  // per triangle: its input face
  int64_t faces = 0;                                  // faces as the input counts them
  const std::vector<std::string>* warnings = nullptr;
};

// One object of the file (method/objects.h) and everything the method carries for it, in
// the order the steps fill it. An object that is the whole file reads the file's mesh and
// topology; any other has a mesh of its own faces (vertices renumbered, face order kept).
struct ObjectState {
  ObjectState();
  ~ObjectState();

  std::vector<int32_t> faces;  // in the file's repaired mesh, ascending
  // object_prepare. For a finely meshed object (LodParams) `mesh` and `topo` are its coarse
  // stand-in's, and `stand_in[i]` the stand-in's face for the object's face i; the steps run
  // on the stand-in and object_merge carries its labels back to the object's faces, as
  // file_sdf its SDF. Empty otherwise.
  std::vector<int32_t> stand_in;
  const TriMesh* mesh = nullptr;
  const Topology* topo = nullptr;
  std::unique_ptr<TriMesh> own_mesh;
  std::unique_ptr<Topology> own_topo;
  SurfaceScale surface;               // ConcavityParams' normals, edge angles and concavity
  Params reading;  // the parameters for the way `surface` was read (reading_params)
  std::unique_ptr<RayCaster> caster;  // freed by the sdf step
  // sdf
  SdfResult sdf;
  // initial
  InitialLabels initial;
  std::vector<double> local_depth;  // per object vertex (full method only)
  // parts (full method only)
  std::unique_ptr<PartLoop> parts;
  // object_merge: per object face the labels before the final merge (0..n-1 by first face),
  // each label's record (faces in the object's numbering), and the merge's boundary half.
  std::vector<int32_t> labels;
  std::vector<HeuristicPart> records;
  BoundaryMerges boundary;
  HeuristicCounts counts;
  std::vector<std::string> warnings;  // the method's, about this object
  StageSeconds seconds;
  std::chrono::steady_clock::time_point heuristic_start;
  double local_depth_extra = 0.0;  // what local depth added to the initial step's wall time
  double loop_reported = 0.0;      // the part loop's progress reported so far (progress mutex)
};

// Everything one mesh carries from step to step, in the order the steps fill it.
struct MeshState {
  // Checks the options (cefm::Error kUsage) and resolves the cluster count into `params`.
  MeshState(InputMesh input, const Params& params, const SegmentOptions& options);
  ~MeshState();

  // Given.
  InputMesh input;
  Params params;
  Stage stage = Stage::kFull;
  std::function<void(const Progress&)> progress;
  const std::atomic<bool>* cancel = nullptr;
  // prepare
  Repaired repaired;                  // the mesh the method runs on, face map to the input
  std::vector<std::string> warnings;  // reader's, repairs', then the method's
  Topology topo;                      // of the whole repaired mesh
  std::vector<std::unique_ptr<ObjectState>> objects;
  // The file is one object and the repaired mesh is already in its frame (object_mesh): the
  // object reads the file's mesh and topology.
  bool file_is_object = false;
  // merge
  std::vector<int32_t> labels;           // per repaired face
  std::vector<int32_t> premerge_labels;  // per repaired face, before the final merge
  int32_t premerge_parts = 0;
  std::vector<MergeStep> hierarchy;  // the final merge's, every step down to one part
  int threshold_merges = 0;          // its steps the threshold allows
  std::vector<PartInfo> part_info;
  HeuristicCounts counts;
  // Time.
  StageSeconds seconds;
  std::chrono::steady_clock::time_point start;
  std::mutex progress_mutex;
  double progress_done = 0.0;  // under progress_mutex
};

// Throws cefm::Error (kCancelled) when the state's cancel flag is raised. The steps call it
// on entry, between parts, and per face while casting the SDF's rays.
void check_cancel(const MeshState& state);

// Repairs the input for segmentation (RepairParams, then core/tri_mesh.h's repairs), turns
// every component to face outward and finds the objects (method/objects.h), gathers the
// warnings and builds the file's topology. Throws cefm::Error (kInvalidInput) when there is
// nothing to segment.
void prepare(MeshState& state);
// One object's mesh, topology, surface at the scale of parts and ray-casting scene.
void object_prepare(MeshState& state, ObjectState& object);
// Sec. 3.1: the shape diameter function, raw and normalised; frees the ray-casting scene.
void shape_diameter(MeshState& state, ObjectState& object);
// Sec. 3.1: GMM over the normalised SDF, the alpha-expansion cut of Eqs. 1-4 and connected
// parts (small ones merged); for the full method, local depth (Eq. 7) beside them.
void initial_segmentation(MeshState& state, ObjectState& object);
// Sec. 3.2: the object's initial parts, each to be judged (object.parts->check / split /
// settle, or advance); empty for the initial stage.
std::vector<PartTask> open_parts(MeshState& state, ObjectState& object);
// After a part settled: progress, and the cancel check before the next part.
void part_done(MeshState& state, ObjectState& object);
// The object's final parts, cut along closed concave creases (CreaseParams), their
// boundaries refined (RefineParams), and the final merge's steps over its shared boundaries
// (MergeParams); for the initial stage, its initial parts.
void object_merge(MeshState& state, ObjectState& object);
// Across the file: the objects' labels and boundary merges in the file's numbering, then the
// final merge's merges by proximity, the cut MergeParams asks for, with the whole hierarchy,
// the labels before it, and the per-part info.
void merge(MeshState& state);
// The public result: labels carried back to the input's triangles and faces, SDF per input
// triangle, warnings, counters and seconds.
Segmentation result(MeshState& state);

// The SDF alone (after prepare, and object_prepare and shape_diameter of every object), per
// input triangle.
SdfValues sdf_values(MeshState& state);

// Runs `body`, turning any exception other than cefm::Error into cefm::Error (kInternal)
// naming the mesh.
template <typename Body>
auto guarded(const std::string& name, Body&& body) -> decltype(body());

// One object's steps on the calling thread (its parts in parallel).
void run_object(MeshState& state, ObjectState& object);
// The full sequence (the objects side by side): what segment() runs.
Segmentation run(MeshState& state);

// The final parts as the merge joined them: for each merged label, faces joined (ascending),
// areas summed, depth the smallest, convexity of the union; `parts` is indexed by the
// merge's input labels.
std::vector<HeuristicPart> join_merged_parts(std::vector<HeuristicPart> parts,
                                             const MergeResult& merge);

// Per-face labels carried to each input face: a polygon takes the label most of its
// triangles carry (ties: the lowest).
std::vector<int32_t> face_labels(const std::vector<int32_t>& face_origin, int64_t input_faces,
                                 const std::vector<int32_t>& triangle_labels);

template <typename Body>
auto guarded(const std::string& name, Body&& body) -> decltype(body()) {
  try {
    return body();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(Error::Kind::kInternal, name + ": internal error: " + e.what());
  }
}

}  // namespace cefm::steps

// The loop of paper Sec. 3.2: convexity test (Eq. 5), fast-marching split (Sec. 3.2.3),
// connected pieces, again, round after round, with cefm's own guards (IterationParams).
#include "method/heuristic.h"

#include <algorithm>
#include <atomic>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "method/convexity.h"
#include "geometry/fast_marching.h"
#include "method/local_depth.h"
#include "core/parallel.h"
#include "core/region_graph.h"
#include "method/parts.h"
#include "method/split.h"

namespace cefm {
namespace {

double faces_area(const Topology& topo, const std::vector<int32_t>& faces) {
  double a = 0.0;
  for (int32_t f : faces) a += topo.face_areas[static_cast<size_t>(f)];
  return a;
}

// Connected pieces of a split part: `faces` ascending, `side` per face (0/1). Small pieces
// join the neighbour piece with the longest shared boundary (core/region_graph.h). Returns the
// pieces, each ascending, ordered by smallest face.
std::vector<std::vector<int32_t>> split_pieces(const Topology& topo,
                                               const std::vector<int32_t>& faces,
                                               const std::vector<int32_t>& side, int32_t min_faces,
                                               double min_area) {
  const size_t m = faces.size();
  auto local = [&](int32_t f) -> int32_t {
    const auto it = std::lower_bound(faces.begin(), faces.end(), f);
    return it != faces.end() && *it == f ? static_cast<int32_t>(it - faces.begin()) : -1;
  };
  // Local adjacency over manifold edges inside the part.
  std::vector<std::array<int32_t, 3>> nb(m);
  for (size_t i = 0; i < m; ++i) {
    for (size_t k = 0; k < 3; ++k) {
      const int32_t g = topo.face_neighbors[static_cast<size_t>(faces[i])][k];
      nb[i][k] = g >= 0 ? local(g) : -1;
    }
  }
  // Flood fill within each side; pieces numbered by smallest face (faces are ascending).
  std::vector<int32_t> piece(m, -1);
  int32_t count = 0;
  std::vector<int32_t> stack;
  for (size_t s = 0; s < m; ++s) {
    if (piece[s] >= 0) continue;
    piece[s] = count;
    stack.assign(1, static_cast<int32_t>(s));
    while (!stack.empty()) {
      const size_t i = static_cast<size_t>(stack.back());
      stack.pop_back();
      for (int32_t j : nb[i]) {
        if (j >= 0 && piece[static_cast<size_t>(j)] < 0 &&
            side[static_cast<size_t>(j)] == side[i]) {
          piece[static_cast<size_t>(j)] = count;
          stack.push_back(j);
        }
      }
    }
    ++count;
  }
  // Sizes and shared boundary lengths (each edge once, from its lower face), then the merge.
  std::vector<RegionSize> sizes(static_cast<size_t>(count));
  RegionGraph<double> graph(count);
  for (size_t i = 0; i < m; ++i) {
    RegionSize& size = sizes[static_cast<size_t>(piece[i])];
    ++size.faces;
    size.area += topo.face_areas[static_cast<size_t>(faces[i])];
    for (size_t k = 0; k < 3; ++k) {
      const int32_t j = nb[i][k];
      if (j <= static_cast<int32_t>(i) || piece[static_cast<size_t>(j)] == piece[i]) continue;
      const int32_t edge = topo.face_edges[static_cast<size_t>(faces[i])][k];
      graph.add(piece[i], piece[static_cast<size_t>(j)],
                topo.edge_lengths[static_cast<size_t>(edge)]);
    }
  }
  absorb_small_regions(graph, sizes, [&](const RegionSize& s) {
    return s.faces < min_faces || s.area < min_area;
  });
  // Collect; faces ascending, so pieces come out ordered by their smallest face.
  std::vector<int32_t> order(static_cast<size_t>(count), -1);
  std::vector<std::vector<int32_t>> out;
  for (size_t i = 0; i < m; ++i) {
    const size_t p = static_cast<size_t>(graph.find(piece[i]));
    if (order[p] < 0) {
      order[p] = static_cast<int32_t>(out.size());
      out.emplace_back();
    }
    out[static_cast<size_t>(order[p])].push_back(faces[i]);
  }
  return out;
}

}  // namespace

std::vector<PartTask> initial_part_tasks(const Topology& topo,
                                         const std::vector<int32_t>& initial_parts) {
  const std::vector<int32_t> parts = connected_parts(topo, initial_parts);
  std::vector<PartTask> tasks(static_cast<size_t>(count_labels(parts)));
  for (size_t f = 0; f < parts.size(); ++f) {
    tasks[static_cast<size_t>(parts[f])].faces.push_back(static_cast<int32_t>(f));
  }
  // Largest first: a large part's chain of splits is the longest, so it should start first.
  std::sort(tasks.begin(), tasks.end(), [](const PartTask& a, const PartTask& b) {
    if (a.faces.size() != b.faces.size()) return a.faces.size() > b.faces.size();
    return a.faces.front() < b.faces.front();
  });
  return tasks;
}

PartCheck check_part(const TriMesh& mesh, const Topology& topo, const PartTask& task,
                     const Params& params) {
  PartCheck out;
  out.convexity = part_convexity(mesh, topo, task.faces, params.convexity);
  if (!needs_split(out.convexity, params.convexity)) return out;
  const IterationParams& it = params.iteration;
  if (task.depth >= it.max_depth) {
    out.depth_capped = true;
    return out;
  }
  const size_t min_faces = static_cast<size_t>(std::max(1, it.min_part_faces));
  // Both sides of a kept split need the minimum area: a part with less than twice that
  // cannot be split (the split would be computed only to be rejected).
  out.split_wanted =
      task.faces.size() >= 2 * min_faces &&
      !(faces_area(topo, task.faces) < 2.0 * it.min_part_area_fraction * topo.total_area);
  return out;
}

std::vector<std::vector<int32_t>> split_checked_part(const TriMesh& mesh, const Topology& topo,
                                                     const PartTask& task,
                                                     const std::vector<double>& local_depth,
                                                     const std::vector<double>& nsdf,
                                                     const Params& params, FastMarching& fm) {
  const IterationParams& it = params.iteration;
  const int32_t min_faces = std::max(1, it.min_part_faces);
  const double min_area = it.min_part_area_fraction * topo.total_area;
  const SplitResult split = split_part(mesh, topo, task.faces, local_depth, nsdf, params.split, fm);
  if (!split.split) return {};
  for (const std::vector<int32_t>& half : split.faces) {
    if (half.size() < static_cast<size_t>(min_faces) || faces_area(topo, half) < min_area) {
      return {};
    }
  }
  std::vector<std::vector<int32_t>> pieces =
      split_pieces(topo, task.faces, split.labels, min_faces, min_area);
  if (pieces.size() < 2) return {};
  return pieces;
}

HeuristicPart final_part(const Topology& topo, PartTask task, const PartCheck& check) {
  HeuristicPart part;
  part.area = faces_area(topo, task.faces);
  part.faces = std::move(task.faces);
  part.convexity = check.convexity.convexity;
  part.degenerate = check.convexity.degenerate;
  part.depth = task.depth;
  return part;
}

std::vector<int32_t> assemble_parts(int32_t num_faces, std::vector<HeuristicPart> finals,
                                    HeuristicLog* log) {
  std::sort(finals.begin(), finals.end(), [](const HeuristicPart& a, const HeuristicPart& b) {
    return a.faces.front() < b.faces.front();
  });
  std::vector<int32_t> labels(static_cast<size_t>(num_faces), -1);
  for (size_t p = 0; p < finals.size(); ++p) {
    for (int32_t f : finals[p].faces) labels[static_cast<size_t>(f)] = static_cast<int32_t>(p);
  }
  if (log != nullptr) log->parts = std::move(finals);
  return labels;
}

std::vector<int32_t> heuristic_segmentation(const TriMesh& mesh, const Topology& topo,
                                            std::vector<int32_t> initial_parts,
                                            const std::vector<double>& nsdf, const Params& params,
                                            HeuristicLog* log) {
  if (topo.num_vertices() != mesh.num_vertices() || topo.num_faces() != mesh.num_faces()) {
    throw std::invalid_argument("heuristic_segmentation: topology does not match the mesh");
  }
  const std::vector<double> ld = local_depth(mesh, topo, params.local_depth);
  return heuristic_segmentation(mesh, topo, std::move(initial_parts), nsdf, ld, params, log);
}

struct PartLoop::State {
  std::mutex mutex;
  std::vector<std::unique_ptr<FastMarching>> solvers;  // free ones
  std::vector<HeuristicPart> finals;
  HeuristicLog log;  // counters only; parts at finish()
  int64_t open = 0;
  std::atomic<int64_t> final_faces{0};
};

PartLoop::PartLoop(const TriMesh& mesh, const Topology& topo, const std::vector<double>& nsdf,
                   const std::vector<double>& local_depth, const Params& params,
                   std::function<void()> interrupt)
    : mesh_(mesh), topo_(topo), nsdf_(nsdf), local_depth_(local_depth), params_(params),
      interrupt_(std::move(interrupt)), state_(std::make_unique<State>()) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  if (topo.num_vertices() != mesh.num_vertices() || topo.num_faces() != mesh.num_faces()) {
    throw std::invalid_argument("heuristic_segmentation: topology does not match the mesh");
  }
  if (nsdf.size() != nf) {
    throw std::invalid_argument("heuristic_segmentation: initial_parts and nsdf need #F values");
  }
  if (local_depth.size() != static_cast<size_t>(mesh.num_vertices())) {
    throw std::invalid_argument("heuristic_segmentation: local_depth needs #V values");
  }
}

PartLoop::~PartLoop() = default;

std::vector<PartTask> PartLoop::open(const std::vector<int32_t>& initial_parts) {
  if (initial_parts.size() != static_cast<size_t>(mesh_.num_faces())) {
    throw std::invalid_argument("heuristic_segmentation: initial_parts and nsdf need #F values");
  }
  std::vector<PartTask> tasks = initial_part_tasks(topo_, initial_parts);
  std::lock_guard<std::mutex> lock(state_->mutex);
  state_->open = static_cast<int64_t>(tasks.size());
  return tasks;
}

PartCheck PartLoop::check(const PartTask& task) const {
  return check_part(mesh_, topo_, task, params_);
}

std::vector<PartTask> PartLoop::split(const PartTask& task) {
  // A solver from the pool: a run's result never depends on what the solver ran before.
  std::unique_ptr<FastMarching> fm;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    if (!state_->solvers.empty()) {
      fm = std::move(state_->solvers.back());
      state_->solvers.pop_back();
    }
  }
  if (!fm) {
    fm = std::make_unique<FastMarching>(mesh_, topo_, FastMarching::Update::kPlaneWave,
                                        FastMarching::Start::kEmptyRegion);
    fm->set_interrupt(interrupt_);
  }
  std::vector<std::vector<int32_t>> pieces =
      split_checked_part(mesh_, topo_, task, local_depth_, nsdf_, params_, *fm);
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    state_->solvers.push_back(std::move(fm));
  }
  std::vector<PartTask> out;
  out.reserve(pieces.size());
  for (std::vector<int32_t>& piece : pieces) out.push_back({std::move(piece), task.depth + 1});
  return out;
}

bool PartLoop::settle(PartTask&& task, const PartCheck& check,
                      const std::vector<PartTask>& pieces) {
  const bool tried = needs_split(check.convexity, params_.convexity) && !check.depth_capped;
  std::lock_guard<std::mutex> lock(state_->mutex);
  HeuristicLog& lg = state_->log;
  lg.generations = std::max(lg.generations, task.depth + 1);
  lg.depth_capped += check.depth_capped ? 1 : 0;
  lg.splits_tried += tried ? 1 : 0;
  if (!pieces.empty()) {
    ++lg.splits_kept;
  } else {
    if (tried) ++lg.splits_rejected;
    state_->final_faces += static_cast<int64_t>(task.faces.size());
    state_->finals.push_back(final_part(topo_, std::move(task), check));
  }
  state_->open += static_cast<int64_t>(pieces.size()) - 1;
  return state_->open == 0;
}

std::vector<PartTask> PartLoop::advance(PartTask&& task) {
  const PartCheck c = check(task);
  std::vector<PartTask> pieces;
  if (c.split_wanted) pieces = split(task);
  settle(std::move(task), c, pieces);
  return pieces;
}

int64_t PartLoop::final_faces() const { return state_->final_faces.load(); }

std::vector<int32_t> PartLoop::finish(HeuristicLog* log) {
  std::vector<HeuristicPart> finals;
  HeuristicLog counts;
  {
    std::lock_guard<std::mutex> lock(state_->mutex);
    finals = std::move(state_->finals);
    counts = state_->log;
  }
  std::vector<int32_t> labels = assemble_parts(mesh_.num_faces(), std::move(finals), &counts);
  if (log != nullptr) *log = std::move(counts);
  return labels;
}

std::vector<int32_t> heuristic_segmentation(const TriMesh& mesh, const Topology& topo,
                                            std::vector<int32_t> initial_parts,
                                            const std::vector<double>& nsdf,
                                            const std::vector<double>& local_depth,
                                            const Params& params, HeuristicLog* log) {
  // Every part is independent of every other, so each is judged, and split if it must be,
  // as soon as it exists; the pieces of a kept split are judged in turn. The final parts
  // are put in a fixed order at the end, so the schedule never shows in the result.
  PartLoop loop(mesh, topo, nsdf, local_depth, params);
  parallel_for_each_fed(loop.open(initial_parts), [&](PartTask& task, const auto& feed) {
    for (PartTask& piece : loop.advance(std::move(task))) feed(std::move(piece));
  });
  return loop.finish(log);
}

}  // namespace cefm

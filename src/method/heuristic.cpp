// The loop of paper Sec. 3.2: convexity test (Eq. 5), fast-marching split (Sec. 3.2.3),
// connected pieces, again, round after round, with cefm's own guards (IterationParams).
#include "method/heuristic.h"

#include <algorithm>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <utility>

#include "method/convexity.h"
#include "geometry/fast_marching.h"
#include "method/local_depth.h"
#include "core/parallel.h"
#include "method/parts.h"
#include "method/split.h"

namespace cefm {
namespace {

// Solvers shared by the parallel bodies: one per concurrently running body, reused across
// parts. A run's result never depends on what the solver ran before.
class SolverPool {
 public:
  SolverPool(const TriMesh& mesh, const Topology& topo) : mesh_(mesh), topo_(topo) {}
  std::unique_ptr<FastMarching> acquire() {
    std::lock_guard<std::mutex> lock(mutex_);
    if (free_.empty()) return std::make_unique<FastMarching>(mesh_, topo_);
    std::unique_ptr<FastMarching> s = std::move(free_.back());
    free_.pop_back();
    return s;
  }
  void release(std::unique_ptr<FastMarching> s) {
    std::lock_guard<std::mutex> lock(mutex_);
    free_.push_back(std::move(s));
  }

 private:
  const TriMesh& mesh_;
  const Topology& topo_;
  std::mutex mutex_;
  std::vector<std::unique_ptr<FastMarching>> free_;
};

double faces_area(const Topology& topo, const std::vector<int32_t>& faces) {
  double a = 0.0;
  for (int32_t f : faces) a += topo.face_areas[static_cast<size_t>(f)];
  return a;
}

// Connected pieces of a split part: `faces` ascending, `side` per face (0/1). Small pieces
// join the neighbour piece with the longest shared boundary. Returns the pieces, each
// ascending, ordered by smallest face.
std::vector<std::vector<int32_t>> split_pieces(const Topology& topo,
                                               const std::vector<int32_t>& faces,
                                               const std::vector<int32_t>& side, int32_t min_faces,
                                               double min_area) {
  const size_t m = faces.size();
  auto local = [&](int32_t f) -> int32_t {
    const auto it = std::lower_bound(faces.begin(), faces.end(), f);
    return it != faces.end() && *it == f ? static_cast<int32_t>(it - faces.begin()) : -1;
  };
  // Local adjacency over manifold edges inside the part, with the shared edge's length.
  std::vector<std::array<int32_t, 3>> nb(m);
  std::vector<std::array<double, 3>> nb_len(m);
  for (size_t i = 0; i < m; ++i) {
    const int32_t f = faces[i];
    for (size_t k = 0; k < 3; ++k) {
      const int32_t g = topo.face_neighbors[static_cast<size_t>(f)][k];
      nb[i][k] = g >= 0 ? local(g) : -1;
      nb_len[i][k] =
          topo.edge_lengths[static_cast<size_t>(topo.face_edges[static_cast<size_t>(f)][k])];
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
  // Merge small pieces, smallest area first (ties by id = smallest face).
  std::vector<double> area(static_cast<size_t>(count), 0.0);
  std::vector<int32_t> size(static_cast<size_t>(count), 0);
  for (size_t i = 0; i < m; ++i) {
    area[static_cast<size_t>(piece[i])] += topo.face_areas[static_cast<size_t>(faces[i])];
    ++size[static_cast<size_t>(piece[i])];
  }
  std::vector<uint8_t> alive(static_cast<size_t>(count), 1);
  std::vector<double> shared(static_cast<size_t>(count), 0.0);
  for (;;) {
    int32_t small = -1;
    for (int32_t p = 0; p < count; ++p) {
      const size_t ps = static_cast<size_t>(p);
      if (!alive[ps] || (size[ps] >= min_faces && area[ps] >= min_area)) continue;
      if (small < 0 || area[ps] < area[static_cast<size_t>(small)]) small = p;
    }
    if (small < 0) break;
    std::fill(shared.begin(), shared.end(), 0.0);
    for (size_t i = 0; i < m; ++i) {
      if (piece[i] != small) continue;
      for (size_t k = 0; k < 3; ++k) {
        const int32_t j = nb[i][k];
        if (j >= 0 && piece[static_cast<size_t>(j)] != small) {
          shared[static_cast<size_t>(piece[static_cast<size_t>(j)])] += nb_len[i][k];
        }
      }
    }
    int32_t into = -1;
    for (int32_t p = 0; p < count; ++p) {
      if (shared[static_cast<size_t>(p)] > 0.0 &&
          (into < 0 || shared[static_cast<size_t>(p)] > shared[static_cast<size_t>(into)])) {
        into = p;
      }
    }
    if (into < 0) {
      // No neighbour inside the part: it stays as it is.
      size[static_cast<size_t>(small)] = min_faces;
      area[static_cast<size_t>(small)] = std::max(area[static_cast<size_t>(small)], min_area);
      continue;
    }
    for (size_t i = 0; i < m; ++i) {
      if (piece[i] == small) piece[i] = into;
    }
    area[static_cast<size_t>(into)] += area[static_cast<size_t>(small)];
    size[static_cast<size_t>(into)] += size[static_cast<size_t>(small)];
    alive[static_cast<size_t>(small)] = 0;
  }
  // Collect; faces ascending, so pieces come out ordered by their smallest face.
  std::vector<int32_t> order(static_cast<size_t>(count), -1);
  std::vector<std::vector<int32_t>> out;
  for (size_t i = 0; i < m; ++i) {
    const size_t p = static_cast<size_t>(piece[i]);
    if (order[p] < 0) {
      order[p] = static_cast<int32_t>(out.size());
      out.emplace_back();
    }
    out[static_cast<size_t>(order[p])].push_back(faces[i]);
  }
  return out;
}

}  // namespace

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
  out.split_wanted = task.faces.size() >= 2 * min_faces;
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
                                            const std::vector<double>& nsdf,
                                            const std::vector<double>& local_depth,
                                            const Params& params, HeuristicLog* log) {
  const size_t nf = static_cast<size_t>(mesh.num_faces());
  if (topo.num_vertices() != mesh.num_vertices() || topo.num_faces() != mesh.num_faces()) {
    throw std::invalid_argument("heuristic_segmentation: topology does not match the mesh");
  }
  if (initial_parts.size() != nf || nsdf.size() != nf) {
    throw std::invalid_argument("heuristic_segmentation: initial_parts and nsdf need #F values");
  }
  if (local_depth.size() != static_cast<size_t>(mesh.num_vertices())) {
    throw std::invalid_argument("heuristic_segmentation: local_depth needs #V values");
  }
  HeuristicLog local_log;
  HeuristicLog& lg = log != nullptr ? *log : local_log;
  lg = HeuristicLog{};

  // Every part is independent of every other, so each is judged, and split if it must be,
  // as soon as it exists; the pieces of a kept split are judged in turn. The final parts
  // are put in a fixed order at the end, so the schedule never shows in the result.
  std::vector<HeuristicPart> finals;
  std::mutex mutex;
  SolverPool pool(mesh, topo);
  parallel_for_each_fed(
      initial_part_tasks(topo, initial_parts), [&](PartTask& task, const auto& feed) {
        const PartCheck check = check_part(mesh, topo, task, params);
        std::vector<std::vector<int32_t>> pieces;
        if (check.split_wanted) {
          std::unique_ptr<FastMarching> fm = pool.acquire();
          pieces = split_checked_part(mesh, topo, task, local_depth, nsdf, params, *fm);
          pool.release(std::move(fm));
        }
        const bool tried = needs_split(check.convexity, params.convexity) && !check.depth_capped;
        const int depth = task.depth;
        {
          std::lock_guard<std::mutex> lock(mutex);
          lg.generations = std::max(lg.generations, depth + 1);
          lg.depth_capped += check.depth_capped ? 1 : 0;
          lg.splits_tried += tried ? 1 : 0;
          if (!pieces.empty()) {
            ++lg.splits_kept;
          } else {
            if (tried) ++lg.splits_rejected;
            finals.push_back(final_part(topo, std::move(task), check));
          }
        }
        for (std::vector<int32_t>& piece : pieces) feed(PartTask{std::move(piece), depth + 1});
      });
  return assemble_parts(mesh.num_faces(), std::move(finals), &lg);
}

}  // namespace cefm

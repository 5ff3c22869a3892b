#include "app/flow.h"

#include "geometry/fast_marching.h"
#include "method/heuristic.h"
#include "method/local_depth.h"
#include "method/merge.h"
#include "method/sdf.h"
#include "core/topology.h"
#include "app/cli.h"

#include <tbb/flow_graph.h>

#include <atomic>
#include <memory>
#include <mutex>

namespace cefm {
namespace {

namespace flow = tbb::flow;

// Everything one mesh carries through the graph, in the order the nodes fill it.
struct MeshState {
  size_t index = 0;
  std::string path;
  PreparedInput prepared;           // loaded input, repaired mesh, warnings
  Topology topo;
  SdfResult sdf;
  InitialLabels initial;
  std::vector<double> local_depth;  // per vertex (full method only)
  // Parts: final ones collect here; `outstanding` counts parts still being judged or split.
  std::mutex mutex;
  std::vector<HeuristicPart> finals;
  std::atomic<int64_t> outstanding{0};
  std::vector<std::unique_ptr<FastMarching>> solvers;  // free solvers, under `mutex`
  // The first failure, if any.
  bool failed = false;
  int exit_code = 0;
  std::string error;

  void fail(int code, const std::string& message) {
    std::lock_guard<std::mutex> lock(mutex);
    if (failed) return;
    failed = true;
    exit_code = code;
    error = message;
  }
  std::unique_ptr<FastMarching> acquire_solver() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!solvers.empty()) {
        auto s = std::move(solvers.back());
        solvers.pop_back();
        return s;
      }
    }
    return std::make_unique<FastMarching>(prepared.repaired.mesh, topo);
  }
  void release_solver(std::unique_ptr<FastMarching> s) {
    std::lock_guard<std::mutex> lock(mutex);
    solvers.push_back(std::move(s));
  }
};
using MeshPtr = std::shared_ptr<MeshState>;

struct PartMsg {
  MeshPtr mesh;
  PartTask task;
  PartCheck check;
};

using PartPorts = flow::multifunction_node<PartMsg, std::tuple<PartMsg, MeshPtr>>;
using MeshPorts = flow::multifunction_node<MeshPtr, std::tuple<PartMsg, MeshPtr>>;

// Runs a node body, turning any exception into the mesh's error.
template <typename Body>
void guarded(MeshState& m, Body&& body) {
  if (m.failed) return;
  try {
    body();
  } catch (const JobError& e) {
    m.fail(e.exit_code(), e.what());
  } catch (const std::exception& e) {
    m.fail(kExitInternal, m.path + ": internal error: " + e.what());
  }
}

// A part leaves the loop: record it; the mesh is done when its last part is.
void finish_part(PartMsg& msg, HeuristicPart part, PartPorts::output_ports_type& ports) {
  MeshState& m = *msg.mesh;
  {
    std::lock_guard<std::mutex> lock(m.mutex);
    m.finals.push_back(std::move(part));
  }
  if (m.outstanding.fetch_sub(1) == 1) std::get<1>(ports).try_put(msg.mesh);
}

}  // namespace

void run_flow(const std::vector<std::string>& inputs, const FlowOptions& options,
              const MeshSink& sink, const InputFilter& filter) {
  const Params& params = options.params;
  const bool full = options.stage == Stage::kFull;
  flow::graph g;

  // Inputs, in order, lazily: only `max_in_flight` meshes exist at any time.
  size_t next = 0;
  flow::input_node<MeshPtr> source(g, [&](tbb::flow_control& fc) -> MeshPtr {
    while (next < inputs.size() && filter && !filter(next, inputs[next])) ++next;
    if (next >= inputs.size()) {
      fc.stop();
      return nullptr;
    }
    auto m = std::make_shared<MeshState>();
    m->index = next;
    m->path = inputs[next++];
    return m;
  });
  flow::limiter_node<MeshPtr> limiter(g, std::max<size_t>(1, options.max_in_flight));

  // Read, repair, and compute the topology every later node shares.
  flow::function_node<MeshPtr, MeshPtr> load(g, flow::unlimited, [&](MeshPtr m) {
    guarded(*m, [&] {
      m->prepared = prepare_input(m->path, params, options.stage);
      m->topo = build_topology(m->prepared.repaired.mesh);
    });
    return m;
  });

  // Sec. 3.1: SDF by ray casting (parallel over faces inside this node's task).
  flow::function_node<MeshPtr, MeshPtr> sdf(g, flow::unlimited, [&](MeshPtr m) {
    guarded(*m, [&] { m->sdf = compute_sdf(m->prepared.repaired.mesh, m->topo, params.sdf); });
    return m;
  });

  // Sec. 3.1: GMM, graph cut, connected parts; local depth for the parts to come.
  flow::function_node<MeshPtr, MeshPtr> initial(g, flow::unlimited, [&](MeshPtr m) {
    guarded(*m, [&] {
      m->initial = initial_labels_from_sdf(m->topo, m->sdf.normalized, params);
      if (full) m->local_depth = local_depth(m->prepared.repaired.mesh, m->topo, params.local_depth);
    });
    return m;
  });

  // One message per initial part; meshes with nothing to judge go straight to assembly.
  MeshPorts explode(g, flow::unlimited, [&](MeshPtr m, MeshPorts::output_ports_type& ports) {
    std::vector<PartTask> tasks;
    guarded(*m, [&] {
      if (full) tasks = initial_part_tasks(m->topo, m->initial.parts);
    });
    if (m->failed || tasks.empty()) {
      std::get<1>(ports).try_put(m);
      return;
    }
    m->outstanding.store(static_cast<int64_t>(tasks.size()));
    for (PartTask& t : tasks) std::get<0>(ports).try_put(PartMsg{m, std::move(t), {}});
  });

  // Sec. 3.2.1: the convexity criterion (Eq. 5) and cefm's depth guard.
  PartPorts convexity(g, flow::unlimited, [&](PartMsg msg, PartPorts::output_ports_type& ports) {
    MeshState& m = *msg.mesh;
    guarded(m, [&] { msg.check = check_part(m.prepared.repaired.mesh, m.topo, msg.task, params); });
    if (!m.failed && msg.check.split_wanted) {
      std::get<0>(ports).try_put(std::move(msg));
      return;
    }
    HeuristicPart part = final_part(m.topo, std::move(msg.task), msg.check);
    finish_part(msg, std::move(part), ports);
  });

  // Sec. 3.2.3: the fast-marching split; kept pieces go back to the convexity check.
  PartPorts split(g, flow::unlimited, [&](PartMsg msg, PartPorts::output_ports_type& ports) {
    MeshState& m = *msg.mesh;
    std::vector<std::vector<int32_t>> pieces;
    guarded(m, [&] {
      std::unique_ptr<FastMarching> solver = m.acquire_solver();
      pieces = split_checked_part(m.prepared.repaired.mesh, m.topo, msg.task, m.local_depth,
                                  m.sdf.normalized, params, *solver);
      m.release_solver(std::move(solver));
    });
    if (m.failed || pieces.size() < 2) {
      HeuristicPart part = final_part(m.topo, std::move(msg.task), msg.check);
      finish_part(msg, std::move(part), ports);
      return;
    }
    // This part becomes pieces.size() parts: count them in before any can finish.
    m.outstanding.fetch_add(static_cast<int64_t>(pieces.size()) - 1);
    const int depth = msg.task.depth + 1;
    for (std::vector<int32_t>& piece : pieces) {
      std::get<0>(ports).try_put(PartMsg{msg.mesh, PartTask{std::move(piece), depth}, {}});
    }
  });

  // Assembly and output: labels in a fixed order, back to the input's faces, then the sink.
  flow::function_node<MeshPtr, flow::continue_msg> finish(
      g, flow::unlimited, [&](MeshPtr m) {
        MeshOutcome out;
        out.index = m->index;
        out.input = m->path;
        guarded(*m, [&] {
          Segmentation seg;
          seg.sdf_raw = std::move(m->sdf.raw);
          seg.sdf_normalized = std::move(m->sdf.normalized);
          if (m->sdf.faces_without_hits == m->topo.num_faces()) seg.warnings.push_back(kNoSdfWarning);
          seg.clusters = m->initial.clusters;
          seg.initial_parts = m->initial.num_parts;
          seg.initial_labels = std::move(m->initial.parts);
          if (full) {
            HeuristicLog log;
            seg.labels = assemble_parts(m->topo.num_faces(), std::move(m->finals), &log);
            seg.labels = merge_assembled_parts(m->prepared.repaired.mesh, m->topo, seg.labels,
                                               m->local_depth, params, &log);
            for (const HeuristicPart& p : log.parts) {
              seg.parts.push_back({static_cast<int32_t>(p.faces.size()), p.area, p.convexity,
                                   p.depth});
            }
          } else {
            seg.labels = seg.initial_labels;
            seg.parts = summarize_parts(m->topo, seg.labels, seg.initial_parts);
          }
          seg.num_parts = static_cast<int32_t>(seg.parts.size());
          complete_job(m->prepared, std::move(seg));
          out.job = std::move(m->prepared.job);
          out.ok = true;
        });
        if (m->failed) {
          out.ok = false;
          out.exit_code = m->exit_code;
          out.error = m->error;
        }
        m.reset();  // free the mesh before the sink writes
        try {
          sink(out);
        } catch (...) {
          // The sink records its own failures; nothing may escape into the graph.
        }
        return flow::continue_msg();
      });

  flow::make_edge(source, limiter);
  flow::make_edge(limiter, load);
  flow::make_edge(load, sdf);
  flow::make_edge(sdf, initial);
  flow::make_edge(initial, explode);
  flow::make_edge(flow::output_port<0>(explode), convexity);
  flow::make_edge(flow::output_port<1>(explode), finish);
  flow::make_edge(flow::output_port<0>(convexity), split);
  flow::make_edge(flow::output_port<1>(convexity), finish);
  flow::make_edge(flow::output_port<0>(split), convexity);
  flow::make_edge(flow::output_port<1>(split), finish);
  flow::make_edge(finish, limiter.decrementer());
  source.activate();
  g.wait_for_all();
}

}  // namespace cefm

// cefm::segment_files: the method's steps (method/steps.h) scheduled across meshes, objects
// and parts on one oneTBB flow graph, built in one place:
//
//   inputs -> limiter -> load + prepare -> objects (one message each)
//          -> object prepare + sdf -> initial -> open parts (one message each)
//          -> check -> split -> (pieces back to check) ... -> object merge
//          -> (the file's last object) merge + result -> sink
//
// Every node body is one step of steps::MeshState; the graph only decides when it runs. An
// exception in a mesh's step becomes that mesh's error and the graph goes on with the others.
#include <cefm/batch.h>
#include <tbb/flow_graph.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <memory>
#include <mutex>
#include <tuple>

#include "api/mesh_data.h"
#include "method/steps.h"

namespace cefm {
namespace {

namespace flow = tbb::flow;

// One input on its way through the graph.
struct Job {
  size_t index = 0;
  std::string path;
  Mesh mesh;
  std::unique_ptr<steps::MeshState> state;
  std::atomic<size_t> objects_left{0};  // objects whose merge step has not run yet
  // The first failure, if any.
  std::atomic<bool> failed{false};
  std::mutex mutex;
  Error::Kind error_kind = Error::Kind::kInternal;
  std::string error;

  void fail(Error::Kind kind, const std::string& message) {
    std::lock_guard<std::mutex> lock(mutex);
    if (failed) return;
    error_kind = kind;
    error = message;
    failed = true;
  }
};
using JobPtr = std::shared_ptr<Job>;

// One object of a job.
struct ObjectMsg {
  JobPtr job;
  size_t object = 0;
  steps::ObjectState& state() const { return *job->state->objects[object]; }
};

struct PartMsg {
  ObjectMsg object;
  PartTask task;
  PartCheck check;
};

using JobPorts = flow::multifunction_node<JobPtr, std::tuple<ObjectMsg, JobPtr>>;
using ObjectPorts = flow::multifunction_node<ObjectMsg, std::tuple<PartMsg, ObjectMsg>>;
using PartPorts = flow::multifunction_node<PartMsg, std::tuple<PartMsg, ObjectMsg>>;
using DonePorts = flow::multifunction_node<ObjectMsg, std::tuple<JobPtr>>;

// Runs one step of a job that has not failed, turning any exception into its error.
template <typename Body>
void run_step(Job& job, Body&& body) {
  if (job.failed) return;
  try {
    steps::guarded(job.path, body);
  } catch (const Error& e) {
    job.fail(e.kind(), e.what());
  }
}

// A part leaves the loop (with `pieces` to judge next, or none): records it, and when it was
// its object's last open part, sends the object on to its merge step.
void settle(PartMsg& msg, const std::vector<PartTask>& pieces, PartPorts::output_ports_type& out) {
  Job& job = *msg.object.job;
  steps::ObjectState& object = msg.object.state();
  bool last = false;
  try {
    last = object.parts->settle(std::move(msg.task), msg.check, pieces);
  } catch (const std::exception& e) {
    job.fail(Error::Kind::kInternal, job.path + ": internal error: " + e.what());
  }
  run_step(job, [&] { steps::part_done(*job.state, object); });
  if (last) std::get<1>(out).try_put(msg.object);
}

// The graph's node bodies, each one step.
struct Bodies {
  const FilesOptions& options;
  const std::function<void(FileResult&)>& sink;

  JobPtr load(JobPtr job) const {
    run_step(*job, [&] {
      job->mesh = read_mesh(job->path, options.read);
      SegmentOptions so;
      so.stage = options.stage;
      so.cancel = options.cancel;
      job->state =
          std::make_unique<steps::MeshState>(detail::step_input(job->mesh), options.params, so);
      steps::prepare(*job->state);
    });
    return job;
  }
  // One message per object; a mesh that failed goes straight to the finish.
  void spread(JobPtr job, JobPorts::output_ports_type& out) const {
    const size_t n = job->failed || !job->state ? 0 : job->state->objects.size();
    if (n == 0) {
      std::get<1>(out).try_put(job);
      return;
    }
    job->objects_left = n;
    for (size_t k = 0; k < n; ++k) std::get<0>(out).try_put(ObjectMsg{job, k});
  }
  ObjectMsg sdf(ObjectMsg msg) const {
    run_step(*msg.job, [&] {
      steps::object_prepare(*msg.job->state, msg.state());
      steps::shape_diameter(*msg.job->state, msg.state());
    });
    return msg;
  }
  ObjectMsg initial(ObjectMsg msg) const {
    run_step(*msg.job, [&] { steps::initial_segmentation(*msg.job->state, msg.state()); });
    return msg;
  }
  // One message per initial part; an object with nothing to judge goes straight to its merge.
  void open(ObjectMsg msg, ObjectPorts::output_ports_type& out) const {
    std::vector<PartTask> tasks;
    run_step(*msg.job, [&] { tasks = steps::open_parts(*msg.job->state, msg.state()); });
    if (msg.job->failed || tasks.empty()) {
      std::get<1>(out).try_put(msg);
      return;
    }
    for (PartTask& t : tasks) std::get<0>(out).try_put(PartMsg{msg, std::move(t), {}});
  }
  // Sec. 3.2.1: the convexity criterion and cefm's guards.
  void check(PartMsg msg, PartPorts::output_ports_type& out) const {
    Job& job = *msg.object.job;
    run_step(job, [&] { msg.check = msg.object.state().parts->check(msg.task); });
    if (!job.failed && msg.check.split_wanted) {
      std::get<0>(out).try_put(std::move(msg));
      return;
    }
    settle(msg, {}, out);
  }
  // Sec. 3.2.3: the fast-marching split; kept pieces go back to the check.
  void split(PartMsg msg, PartPorts::output_ports_type& out) const {
    Job& job = *msg.object.job;
    std::vector<PartTask> pieces;
    run_step(job, [&] { pieces = msg.object.state().parts->split(msg.task); });
    const ObjectMsg keep = msg.object;
    settle(msg, pieces, out);
    for (PartTask& piece : pieces) std::get<0>(out).try_put(PartMsg{keep, std::move(piece), {}});
  }
  // The object's creases, refinement and boundary merges; after its file's last object, the
  // file on to the finish.
  void object_done(ObjectMsg msg, DonePorts::output_ports_type& out) const {
    run_step(*msg.job, [&] { steps::object_merge(*msg.job->state, msg.state()); });
    if (msg.job->objects_left.fetch_sub(1) == 1) std::get<0>(out).try_put(msg.job);
  }
  // The merge across the file and the result, then the sink; the mesh's state is freed
  // before the sink runs.
  flow::continue_msg finish(JobPtr job) const {
    FileResult out;
    out.index = job->index;
    out.input = job->path;
    run_step(*job, [&] {
      steps::merge(*job->state);
      out.segmentation = steps::result(*job->state);
    });
    job->state.reset();
    out.ok = !job->failed;
    if (out.ok) {
      out.mesh = std::move(job->mesh);
    } else {
      out.error_kind = job->error_kind;
      out.error = job->error;
    }
    job.reset();
    try {
      sink(out);
    } catch (...) {
      // The sink records its own failures; nothing may escape into the graph.
    }
    return flow::continue_msg();
  }
};

void run_graph(const std::vector<std::string>& inputs, const FilesOptions& options,
               const std::function<void(FileResult&)>& sink,
               const std::function<bool(size_t, const std::string&)>& filter) {
  const Bodies bodies{options, sink};
  flow::graph g;
  // Inputs, in order, lazily: only `max_in_flight` meshes exist at any time.
  size_t next = 0;
  flow::input_node<JobPtr> source(g, [&](tbb::flow_control& fc) -> JobPtr {
    while (next < inputs.size() && filter && !filter(next, inputs[next])) ++next;
    if (next >= inputs.size() || (options.cancel != nullptr && options.cancel->load())) {
      fc.stop();
      return nullptr;
    }
    auto job = std::make_shared<Job>();
    job->index = next;
    job->path = inputs[next++];
    return job;
  });
  flow::limiter_node<JobPtr> limiter(g, options.max_in_flight);
  flow::function_node<JobPtr, JobPtr> load(g, flow::unlimited,
                                           [&](JobPtr j) { return bodies.load(std::move(j)); });
  JobPorts spread(g, flow::unlimited, [&](JobPtr j, JobPorts::output_ports_type& out) {
    bodies.spread(std::move(j), out);
  });
  flow::function_node<ObjectMsg, ObjectMsg> sdf(
      g, flow::unlimited, [&](ObjectMsg m) { return bodies.sdf(std::move(m)); });
  flow::function_node<ObjectMsg, ObjectMsg> initial(
      g, flow::unlimited, [&](ObjectMsg m) { return bodies.initial(std::move(m)); });
  ObjectPorts open(g, flow::unlimited, [&](ObjectMsg m, ObjectPorts::output_ports_type& out) {
    bodies.open(std::move(m), out);
  });
  PartPorts check(g, flow::unlimited, [&](PartMsg m, PartPorts::output_ports_type& out) {
    bodies.check(std::move(m), out);
  });
  PartPorts split(g, flow::unlimited, [&](PartMsg m, PartPorts::output_ports_type& out) {
    bodies.split(std::move(m), out);
  });
  DonePorts object_done(g, flow::unlimited, [&](ObjectMsg m, DonePorts::output_ports_type& out) {
    bodies.object_done(std::move(m), out);
  });
  flow::function_node<JobPtr, flow::continue_msg> finish(
      g, flow::unlimited, [&](JobPtr j) { return bodies.finish(std::move(j)); });

  flow::make_edge(source, limiter);
  flow::make_edge(limiter, load);
  flow::make_edge(load, spread);
  flow::make_edge(flow::output_port<0>(spread), sdf);
  flow::make_edge(flow::output_port<1>(spread), finish);
  flow::make_edge(sdf, initial);
  flow::make_edge(initial, open);
  flow::make_edge(flow::output_port<0>(open), check);
  flow::make_edge(flow::output_port<1>(open), object_done);
  flow::make_edge(flow::output_port<0>(check), split);
  flow::make_edge(flow::output_port<1>(check), object_done);
  flow::make_edge(flow::output_port<0>(split), check);
  flow::make_edge(flow::output_port<1>(split), object_done);
  flow::make_edge(flow::output_port<0>(object_done), finish);
  flow::make_edge(finish, limiter.decrementer());
  source.activate();
  g.wait_for_all();
}

}  // namespace

void segment_files(const std::vector<std::string>& inputs, const FilesOptions& options,
                   const std::function<void(FileResult&)>& sink,
                   const std::function<bool(size_t, const std::string&)>& filter) {
  validate(options.params);
  if (options.max_in_flight < 1) {
    throw Error(Error::Kind::kUsage, "max_in_flight must be at least 1");
  }
  if (options.threads < 0) {
    throw Error(Error::Kind::kUsage,
                "threads must be 0 (all) or positive, not " + std::to_string(options.threads));
  }
  if (options.threads == 0) {
    run_graph(inputs, options, sink, filter);
    return;
  }
  tbb::task_arena arena(options.threads);
  arena.execute([&] { run_graph(inputs, options, sink, filter); });
}

}  // namespace cefm

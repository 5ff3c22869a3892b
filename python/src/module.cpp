// cefm._cefm: the compiled half of the `cefm` Python package, over the public API of
// <cefm/cefm.h> and nothing else.
//
// What it does: numpy arrays become cefm::ArrayView with their own strides (nothing is
// copied before Mesh::from_arrays copies them once); every long call runs on a worker thread
// with the GIL released while the calling thread waits in short slices, delivers the call's
// callbacks itself and lets Python handle signals, so Ctrl-C raises the library's cancel flag;
// cefm::Error becomes the Python exception of its kind. The user-facing functions, their
// argument checks, defaults and documentation are in cefm/__init__.py.
#include <cefm/cefm.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <filesystem>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

namespace py = pybind11;

namespace {

namespace fs = std::filesystem;
using Kind = cefm::Error::Kind;

// ---------------------------------------------------------------------------------------------
// Errors

// A cefm::Error about one file, so that an I/O failure can say whether the file is missing.
class FileError : public cefm::Error {
 public:
  // `path` is the file read, or, when `output`, the file written.
  FileError(const cefm::Error& e, std::string path, bool output)
      : cefm::Error(e.kind(), e.what()), path_(std::move(path)), output_(output) {}
  const std::string& path() const { return path_; }
  bool output() const { return output_; }

 private:
  std::string path_;
  bool output_;
};

// Runs `f`, turning a cefm::Error it throws into a FileError about `path` (none when empty).
template <typename F>
auto about_file(const std::string& path, bool output, F&& f) -> decltype(f()) {
  try {
    return f();
  } catch (const FileError&) {
    throw;
  } catch (const cefm::Error& e) {
    throw FileError(e, path, output);
  }
}

// Sets the Python error `type(message)`, with `errno` for an OSError when not 0. (Setting
// `filename` too would make str() of the error "[Errno 2] None: 'path'", not the message.)
void set_error(PyObject* type, const std::string& message, int error_number = 0) {
  py::object error = py::reinterpret_borrow<py::object>(type)(message);
  if (error_number != 0) error.attr("errno") = error_number;
  PyErr_SetObject(type, error.ptr());
}

PyObject* exception_of(Kind kind) {
  switch (kind) {
    case Kind::kInvalidInput:
    case Kind::kUsage:
      return PyExc_ValueError;
    case Kind::kIo:
      return PyExc_OSError;
    case Kind::kCancelled:
      return PyExc_KeyboardInterrupt;
    case Kind::kInternal:
      return PyExc_RuntimeError;
  }
  return PyExc_RuntimeError;
}

// cefm::Error to Python: invalid input and usage are ValueError; I/O is FileNotFoundError when
// the file read (or the folder of the file written) does not exist, else OSError; cancelled is
// KeyboardInterrupt; internal is RuntimeError.
void translate(std::exception_ptr p) {
  try {
    if (p) std::rethrow_exception(p);
  } catch (const FileError& e) {
    if (e.kind() != Kind::kIo || e.path().empty()) {
      set_error(exception_of(e.kind()), e.what());
      return;
    }
    fs::path target(e.path());
    if (e.output()) target = target.has_parent_path() ? target.parent_path() : fs::path(".");
    std::error_code ec;
    const bool missing = !fs::exists(target, ec);
    set_error(missing ? PyExc_FileNotFoundError : PyExc_OSError, e.what(), missing ? ENOENT : 0);
  } catch (const cefm::Error& e) {
    set_error(exception_of(e.kind()), e.what());
  }
}

// ---------------------------------------------------------------------------------------------
// Long calls: a worker thread, callbacks and signals on the calling thread

// How long the calling thread waits between looks at Python's signals.
constexpr std::chrono::milliseconds kSlice{20};

// One long call. The calling thread (holding the GIL) calls run(); `work` runs on a worker
// thread and must not touch Python. Anything the work wants to tell Python goes through
// post(): the calling thread runs each posted event, in order, with the GIL held. When an
// event raises, or Python's signal handlers do (KeyboardInterrupt for Ctrl-C), no further
// event is run, the cancel flag is raised, and once the worker has stopped that exception is
// the call's.
class Runner {
 public:
  Runner() = default;
  Runner(const Runner&) = delete;
  Runner& operator=(const Runner&) = delete;

  const std::atomic<bool>* cancel_flag() const { return &cancel_; }
  bool cancelled() const { return cancel_.load(); }
  // An object with is_set() (threading.Event), looked at in every slice: once set, the cancel
  // flag is raised and the call ends as cancelled. None watches nothing.
  void watch(py::object event) { event_ = std::move(event); }

  // From any thread. The event may throw py::error_already_set.
  void post(std::function<void()> event) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      events_.push_back(std::move(event));
    }
    wake_.notify_one();
  }

  template <typename R>
  R run(const std::function<R()>& work) {
    std::optional<R> result;
    std::exception_ptr failure;
    {
      py::gil_scoped_release release;
      std::thread worker([&] {
        try {
          result.emplace(work());
        } catch (...) {
          failure = std::current_exception();
        }
        {
          std::lock_guard<std::mutex> lock(mutex_);
          done_ = true;
        }
        wake_.notify_one();
      });
      bool finished = false;
      while (!finished) {
        std::vector<std::function<void()>> events;
        {
          std::unique_lock<std::mutex> lock(mutex_);
          wake_.wait_for(lock, kSlice, [&] { return done_ || !events_.empty(); });
          events.swap(events_);
          finished = done_;
        }
        if (raised_) continue;  // waiting for the worker to stop
        py::gil_scoped_acquire acquire;
        try {
          for (const std::function<void()>& event : events) event();
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
          if (!event_.is_none() && event_.attr("is_set")().cast<bool>()) cancel_.store(true);
        } catch (py::error_already_set& e) {
          raised_.emplace(std::move(e));
          cancel_.store(true);
        }
      }
      worker.join();
    }
    if (raised_) throw *raised_;
    if (failure) std::rethrow_exception(failure);
    return std::move(*result);
  }

 private:
  std::atomic<bool> cancel_{false};
  std::mutex mutex_;
  std::condition_variable wake_;
  std::vector<std::function<void()>> events_;
  bool done_ = false;
  std::optional<py::error_already_set> raised_;
  py::object event_ = py::none();
};

// SegmentOptions::progress for `callback(step, fraction)` (none when it is None).
std::function<void(const cefm::Progress&)> progress_to(Runner& runner, const py::object& callback) {
  if (callback.is_none()) return {};
  return [&runner, &callback](const cefm::Progress& p) {
    runner.post([&callback, step = std::string(p.step), fraction = p.fraction] {
      callback(step, fraction);
    });
  };
}

// ---------------------------------------------------------------------------------------------
// Arrays

bool native_byte_order(char order) {
#if defined(__BYTE_ORDER__) && __BYTE_ORDER__ == __ORDER_BIG_ENDIAN__
  return order != '<';
#else
  return order != '>';
#endif
}

// The element type of a numpy array, or nothing when cefm has none for it.
std::optional<cefm::DataType> data_type_of(const py::dtype& d) {
  if (!native_byte_order(d.byteorder())) return std::nullopt;
  const char kind = d.kind();
  const py::ssize_t size = d.itemsize();
  if (kind == 'f') {
    if (size == 4) return cefm::DataType::kFloat32;
    if (size == 8) return cefm::DataType::kFloat64;
  } else if (kind == 'i') {
    if (size == 1) return cefm::DataType::kInt8;
    if (size == 2) return cefm::DataType::kInt16;
    if (size == 4) return cefm::DataType::kInt32;
    if (size == 8) return cefm::DataType::kInt64;
  } else if (kind == 'u') {
    if (size == 1) return cefm::DataType::kUInt8;
    if (size == 2) return cefm::DataType::kUInt16;
    if (size == 4) return cefm::DataType::kUInt32;
    if (size == 8) return cefm::DataType::kUInt64;
  }
  return std::nullopt;
}

// A view of a 2-D numpy array as it lies in memory, strides and all.
cefm::ArrayView view_of(const py::array& a, const std::string& name, const char* what) {
  if (a.ndim() != 2) {
    throw cefm::Error(Kind::kInvalidInput, name + ": " + what + " must be an n x 3 array, not a " +
                                               std::to_string(a.ndim()) + "-dimensional one");
  }
  const std::optional<cefm::DataType> type = data_type_of(a.dtype());
  if (!type) {
    throw cefm::Error(Kind::kInvalidInput, name + ": " + what +
                                               " have an element type cefm does not read ('" +
                                               py::str(a.dtype()).cast<std::string>() + "')");
  }
  cefm::ArrayView view;
  view.data = a.data();
  view.type = *type;
  view.rows = a.shape(0);
  view.cols = a.shape(1);
  view.row_stride = a.strides(0);
  view.col_stride = a.strides(1);
  return view;
}

cefm::Mesh mesh_from_arrays(const py::array& positions, const py::array& triangles,
                            const std::string& name) {
  const cefm::ArrayView v = view_of(positions, name, "positions");
  const cefm::ArrayView f = view_of(triangles, name, "triangles");
  py::gil_scoped_release release;
  return cefm::Mesh::from_arrays(v, f, name);
}

// Copies of C++ arrays as numpy arrays that own their memory.
template <typename T>
py::array_t<T> to_numpy(const std::vector<T>& values) {
  return py::array_t<T>(static_cast<py::ssize_t>(values.size()), values.data());
}

template <typename T>
py::array_t<T> rows_to_numpy(const T* data, int64_t rows) {
  py::array_t<T> out({static_cast<py::ssize_t>(rows), static_cast<py::ssize_t>(3)});
  if (rows > 0) std::copy(data, data + 3 * rows, out.mutable_data());
  return out;
}

std::vector<int32_t> to_vector(const py::array_t<int32_t, py::array::c_style>& labels) {
  if (labels.ndim() != 1) {
    throw cefm::Error(Kind::kInvalidInput, "labels must be a one-dimensional array");
  }
  return std::vector<int32_t>(labels.data(), labels.data() + labels.size());
}

// ---------------------------------------------------------------------------------------------
// Calls

cefm::Stage stage_of(const std::string& name) {
  if (name == "full") return cefm::Stage::kFull;
  if (name == "initial") return cefm::Stage::kInitial;
  throw cefm::Error(Kind::kUsage, "stage must be 'full' or 'initial', not '" + name + "'");
}

cefm::SegmentOptions options_of(const std::string& stage, int clusters, int threads) {
  cefm::SegmentOptions options;
  options.stage = stage_of(stage);
  if (clusters >= 0) options.clusters = clusters;
  options.threads = threads;
  return options;
}

// A segmentation with the mesh it is of.
struct Result {
  cefm::Mesh mesh;
  cefm::Segmentation segmentation;
};

Result segment(const cefm::Mesh& mesh, const cefm::Params& params, const std::string& stage,
               int clusters, int threads, const py::object& progress, const py::object& cancel) {
  Runner runner;
  runner.watch(cancel);
  cefm::SegmentOptions options = options_of(stage, clusters, threads);
  options.cancel = runner.cancel_flag();
  options.progress = progress_to(runner, progress);
  return runner.run<Result>([&] { return Result{mesh, cefm::segment(mesh, params, options)}; });
}

py::tuple sdf(const cefm::Mesh& mesh, const cefm::Params& params, int threads,
              const py::object& progress) {
  Runner runner;
  cefm::SegmentOptions options = options_of("full", -1, threads);
  options.cancel = runner.cancel_flag();
  options.progress = progress_to(runner, progress);
  const cefm::SdfValues values =
      runner.run<cefm::SdfValues>([&] { return cefm::sdf(mesh, params, options); });
  return py::make_tuple(to_numpy(values.raw), to_numpy(values.normalized),
                        values.faces_without_hits, values.warnings);
}

// The glTF choices, refused (ValueError) when they exclude each other.
cefm::WriteOptions write_options(bool color_parts, bool primitive_per_part, bool node_per_part) {
  cefm::WriteOptions options;
  options.color_parts = color_parts;
  options.primitive_per_part = primitive_per_part;
  options.node_per_part = node_per_part;
  cefm::validate(options);
  return options;
}

// Reads, segments and, only when that succeeded, writes every output.
Result segment_file(const std::string& path, const std::vector<std::string>& outputs,
                    const cefm::Params& params, const std::string& stage, int clusters, int threads,
                    bool color_parts, bool primitive_per_part, bool node_per_part,
                    const py::object& progress) {
  const cefm::WriteOptions write = write_options(color_parts, primitive_per_part, node_per_part);
  Runner runner;
  cefm::SegmentOptions options = options_of(stage, clusters, threads);
  options.cancel = runner.cancel_flag();
  options.progress = progress_to(runner, progress);
  return runner.run<Result>([&] {
    Result r;
    r.mesh = about_file(path, false, [&] { return cefm::read_mesh(path); });
    r.segmentation = cefm::segment(r.mesh, params, options);
    for (const std::string& out : outputs) {
      if (runner.cancelled()) throw cefm::Error(Kind::kCancelled, path + ": cancelled");
      about_file(out, true, [&] { cefm::write(out, r.mesh, r.segmentation, write); });
    }
    return r;
  });
}

// The report records as JSON, in order of completion, each also given to `on_record` (when
// not None) as it finishes.
std::vector<std::string> batch(const std::vector<std::string>& inputs, const std::string& manifest,
                               const std::string& out_dir, const std::vector<std::string>& formats,
                               int shard_index, int shard_count, bool skip_existing,
                               const std::string& report, const cefm::Params& params,
                               const std::string& stage, bool color_parts, bool primitive_per_part,
                               bool node_per_part, int max_in_flight, int threads,
                               const py::object& on_record) {
  Runner runner;
  cefm::BatchOptions o;
  o.inputs = inputs;
  o.manifest = manifest;
  o.out_dir = out_dir;
  o.formats = formats;
  o.shard_index = shard_index;
  o.shard_count = shard_count;
  o.skip_existing = skip_existing;
  o.report = report;
  o.params = params;
  o.stage = stage_of(stage);
  o.write = write_options(color_parts, primitive_per_part, node_per_part);
  if (max_in_flight < 1) {
    throw cefm::Error(Kind::kUsage,
                      "max_in_flight must be at least 1, not " + std::to_string(max_in_flight));
  }
  o.max_in_flight = static_cast<size_t>(max_in_flight);
  o.threads = threads;
  o.cancel = runner.cancel_flag();
  auto records = runner.run<std::vector<std::string>>([&] {
    const cefm::BatchSummary summary = about_file(manifest, false, [&] {
      return cefm::batch(o, [&](const cefm::BatchRecord& r) {
        if (!on_record.is_none()) {
          runner.post([&on_record, line = cefm::to_json(r)] { on_record(line); });
        }
      });
    });
    std::vector<std::string> lines;
    lines.reserve(summary.records.size());
    for (const cefm::BatchRecord& r : summary.records) lines.push_back(cefm::to_json(r));
    return lines;
  });
  return records;
}

py::tuple evaluate(const cefm::Mesh& mesh, const py::array_t<int32_t, py::array::c_style>& labels,
                   const std::vector<py::array_t<int32_t, py::array::c_style>>& references) {
  const std::vector<int32_t> seg = to_vector(labels);
  std::vector<std::vector<int32_t>> refs;
  for (const auto& r : references) refs.push_back(to_vector(r));
  std::vector<std::string> each;
  std::string mean;
  {
    py::gil_scoped_release release;
    const cefm::Evaluation e = cefm::evaluate(mesh, seg, refs);
    for (const cefm::Scores& s : e.references) each.push_back(cefm::to_json(s, -1));
    mean = cefm::to_json(e.mean, -1);
  }
  return py::make_tuple(each, mean);
}

void write_labels_of(const std::string& path, const cefm::Mesh& mesh,
                     const py::array_t<int32_t, py::array::c_style>& labels, bool color_parts,
                     bool primitive_per_part, bool node_per_part) {
  const std::vector<int32_t> l = to_vector(labels);
  const cefm::WriteOptions options = write_options(color_parts, primitive_per_part, node_per_part);
  py::gil_scoped_release release;
  about_file(path, true, [&] { cefm::write(path, mesh, l, options); });
}

void write_result(const std::string& path, const Result& r, bool color_parts,
                  bool primitive_per_part, bool node_per_part) {
  const cefm::WriteOptions options = write_options(color_parts, primitive_per_part, node_per_part);
  py::gil_scoped_release release;
  about_file(path, true, [&] { cefm::write(path, r.mesh, r.segmentation, options); });
}

// A struct of the library as a dict, by the field names the library's records use
// (for_each_field in <cefm/segment.h> and <cefm/mesh.h>); arrays become tuples.
template <typename T>
py::dict dict_of(const T& value) {
  py::dict d;
  for_each_field(value, [&d](const char* name, const auto& v) {
    using V = std::decay_t<decltype(v)>;
    if constexpr (std::is_same_v<V, std::array<double, 3>>) {
      d[name] = py::make_tuple(v[0], v[1], v[2]);
    } else {
      d[name] = v;
    }
  });
  return d;
}

py::dict inspect(const cefm::Mesh& mesh) {
  cefm::MeshInfo i;
  {
    py::gil_scoped_release release;
    i = cefm::inspect(mesh);
  }
  return dict_of(i);
}

py::list part_list(const cefm::Segmentation& s) {
  py::list parts;
  for (const cefm::PartInfo& p : s.parts) parts.append(dict_of(p));
  return parts;
}

// The merge hierarchy's steps as (a, b, score, kind, parts) tuples.
py::list merges_of(const cefm::Segmentation& s) {
  py::list out;
  for (const cefm::Merge& m : s.merges) {
    out.append(py::make_tuple(m.a, m.b, m.score,
                              m.kind == cefm::Merge::Kind::kBoundary ? "boundary" : "proximity",
                              m.parts));
  }
  return out;
}

// For the package's tests: raises the Python exception a cefm::Error of this kind becomes.
void raise_error(int kind, const std::string& message, const std::string& path, bool output) {
  if (kind < 0 || kind > static_cast<int>(Kind::kCancelled)) {
    throw cefm::Error(Kind::kUsage, "no error kind " + std::to_string(kind));
  }
  const cefm::Error error(static_cast<Kind>(kind), message);
  if (path.empty()) throw error;
  throw FileError(error, path, output);
}

}  // namespace

PYBIND11_MODULE(_cefm, m) {
  m.doc() = "The compiled part of the cefm package; use the functions of `cefm` instead.";
  py::register_exception_translator(translate);

  py::class_<cefm::Mesh>(m, "Mesh", "A validated triangle mesh held by the library.")
      .def_property_readonly("name", &cefm::Mesh::name)
      .def_property_readonly("num_vertices", &cefm::Mesh::num_vertices)
      .def_property_readonly("num_triangles", &cefm::Mesh::num_triangles)
      .def_property_readonly("num_faces", &cefm::Mesh::num_faces)
      .def_property_readonly("has_gltf_scene", &cefm::Mesh::has_gltf_scene)
      .def_property_readonly("warnings", &cefm::Mesh::warnings)
      .def("positions",
           [](const cefm::Mesh& mesh) {
             return rows_to_numpy(mesh.position_data(), mesh.num_vertices());
           })
      .def("triangles",
           [](const cefm::Mesh& mesh) {
             return rows_to_numpy(mesh.triangle_data(), mesh.num_triangles());
           })
      .def("triangle_faces",
           [](const cefm::Mesh& mesh) { return to_numpy(mesh.triangle_faces()); });

  py::class_<cefm::Params>(m, "Params", "Every parameter of the method.")
      .def(py::init<>())
      .def(
          "set",
          [](cefm::Params& p, const std::string& name, const std::string& value) {
            cefm::set_param(p, name, value);
          },
          py::arg("name"), py::arg("value"))
      .def(
          "to_json",
          [](const cefm::Params& p, int indent) { return cefm::params_to_json(p, indent); },
          py::arg("indent") = -1);

  py::class_<Result>(m, "Result", "A segmentation with the mesh it is of.")
      .def_property_readonly("mesh", [](const Result& r) { return r.mesh; })
      .def_property_readonly("input", [](const Result& r) { return r.segmentation.input; })
      .def_property_readonly("faces", [](const Result& r) { return r.segmentation.faces; })
      .def_property_readonly("triangles", [](const Result& r) { return r.segmentation.triangles; })
      .def_property_readonly("stage",
                             [](const Result& r) {
                               return r.segmentation.stage == cefm::Stage::kFull ? "full"
                                                                                 : "initial";
                             })
      .def_property_readonly("face_labels",
                             [](const Result& r) { return to_numpy(r.segmentation.labels); })
      .def_property_readonly(
          "triangle_labels",
          [](const Result& r) { return to_numpy(r.segmentation.triangle_labels); })
      .def_property_readonly("num_parts", [](const Result& r) { return r.segmentation.num_parts; })
      .def_property_readonly("initial_parts",
                             [](const Result& r) { return r.segmentation.initial_parts; })
      .def_property_readonly("clusters", [](const Result& r) { return r.segmentation.clusters; })
      .def_property_readonly("objects", [](const Result& r) { return r.segmentation.objects; })
      .def_property_readonly("objects_at_scale",
                             [](const Result& r) { return r.segmentation.objects_at_scale; })
      .def_property_readonly("rays", [](const Result& r) { return r.segmentation.rays; })
      .def_property_readonly("parts", [](const Result& r) { return part_list(r.segmentation); })
      .def_property_readonly("sdf_raw",
                             [](const Result& r) { return to_numpy(r.segmentation.sdf_raw); })
      .def_property_readonly(
          "sdf_normalized", [](const Result& r) { return to_numpy(r.segmentation.sdf_normalized); })
      .def_property_readonly("seconds",
                             [](const Result& r) { return dict_of(r.segmentation.seconds); })
      .def_property_readonly("heuristic",
                             [](const Result& r) { return dict_of(r.segmentation.heuristic); })
      .def_property_readonly("warnings", [](const Result& r) { return r.segmentation.warnings; })
      .def_property_readonly(
          "premerge_labels",
          [](const Result& r) { return to_numpy(r.segmentation.premerge_triangle_labels); })
      .def_property_readonly("premerge_parts",
                             [](const Result& r) { return r.segmentation.premerge_parts; })
      .def_property_readonly("threshold_merges",
                             [](const Result& r) { return r.segmentation.threshold_merges; })
      .def_property_readonly("merges", [](const Result& r) { return merges_of(r.segmentation); })
      .def(
          "labels_at",
          [](const Result& r, int32_t parts) {
            return py::make_tuple(to_numpy(cefm::triangle_labels_at(r.segmentation, parts)),
                                  to_numpy(cefm::labels_at(r.segmentation, parts)));
          },
          py::arg("parts"))
      .def_property_readonly(
          "params_json",
          [](const Result& r) { return cefm::params_to_json(r.segmentation.params, -1); })
      .def(
          "to_json",
          [](const Result& r, int indent) { return cefm::to_json(r.segmentation, indent); },
          py::arg("indent") = 2);

  m.def("version", [] { return std::string(cefm::version()); });
  m.def("param_names", &cefm::param_names);
  m.def(
      "part_colors",
      [](int32_t count) {
        py::array_t<uint8_t> out({static_cast<py::ssize_t>(count), static_cast<py::ssize_t>(3)});
        auto rows = out.mutable_unchecked<2>();
        for (int32_t label = 0; label < count; ++label) {
          const std::array<uint8_t, 3> c = cefm::part_color(label);
          for (py::ssize_t k = 0; k < 3; ++k) rows(label, k) = c[static_cast<size_t>(k)];
        }
        return out;
      },
      py::arg("count"));
  m.def(
      "read_mesh",
      [](const std::string& path) {
        py::gil_scoped_release release;
        return about_file(path, false, [&] { return cefm::read_mesh(path); });
      },
      py::arg("path"));
  m.def("mesh_from_arrays", &mesh_from_arrays, py::arg("positions"), py::arg("triangles"),
        py::arg("name"));
  m.def("segment", &segment, py::arg("mesh"), py::arg("params"), py::arg("stage"),
        py::arg("clusters"), py::arg("threads"), py::arg("progress"), py::arg("cancel"));
  m.def("sdf", &sdf, py::arg("mesh"), py::arg("params"), py::arg("threads"), py::arg("progress"));
  m.def("segment_file", &segment_file, py::arg("path"), py::arg("outputs"), py::arg("params"),
        py::arg("stage"), py::arg("clusters"), py::arg("threads"), py::arg("color_parts"),
        py::arg("primitive_per_part"), py::arg("node_per_part"), py::arg("progress"));
  m.def("batch", &batch, py::arg("inputs"), py::arg("manifest"), py::arg("out_dir"),
        py::arg("formats"), py::arg("shard_index"), py::arg("shard_count"),
        py::arg("skip_existing"), py::arg("report"), py::arg("params"), py::arg("stage"),
        py::arg("color_parts"), py::arg("primitive_per_part"), py::arg("node_per_part"),
        py::arg("max_in_flight"), py::arg("threads"), py::arg("on_record"));
  m.def(
      "collect_inputs",
      [](const std::vector<std::string>& inputs, const std::string& manifest) {
        py::gil_scoped_release release;
        return about_file(manifest, false, [&] { return cefm::collect_inputs(inputs, manifest); });
      },
      py::arg("inputs"), py::arg("manifest"));
  m.def("evaluate", &evaluate, py::arg("mesh"), py::arg("labels"), py::arg("references"));
  m.def("write_labels_of", &write_labels_of, py::arg("path"), py::arg("mesh"), py::arg("labels"),
        py::arg("color_parts"), py::arg("primitive_per_part"), py::arg("node_per_part"));
  m.def("write_result", &write_result, py::arg("path"), py::arg("result"), py::arg("color_parts"),
        py::arg("primitive_per_part"), py::arg("node_per_part"));
  m.def(
      "read_labels",
      [](const std::string& path, int64_t expected_count) {
        std::vector<int32_t> labels;
        {
          py::gil_scoped_release release;
          labels = about_file(path, false, [&] { return cefm::read_labels(path, expected_count); });
        }
        return to_numpy(labels);
      },
      py::arg("path"), py::arg("expected_count"));
  m.def("inspect", &inspect, py::arg("mesh"));
  m.def("_raise_error", &raise_error, py::arg("kind"), py::arg("message"), py::arg("path"),
        py::arg("output"));
}

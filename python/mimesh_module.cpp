// The Python module `mimesh`: numpy arrays in and out of the facade (mi/mimesh.h). Runs release
// the GIL; the progress callback and Ctrl-C are served on the calling thread between batches.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <optional>
#include <string>

#include "mi/mimesh.h"

namespace py = pybind11;

namespace {

py::object g_error, g_cancelled;  // mimesh.Error, mimesh.Cancelled

// A failed Status as the Python exception of its kind: ValueError for bad arguments, OSError
// when the system refused, mimesh.Cancelled, else mimesh.Error; the message is the Status's.
void raiseIfFailed(const mi::Status& status) {
  if (status.isOk()) return;
  const std::string& what = status.message();
  switch (status.code()) {
    case mi::StatusCode::kInvalidArgument:
      throw py::value_error(what);
    case mi::StatusCode::kIoError:
    case mi::StatusCode::kNoSpace:
      PyErr_SetString(PyExc_OSError, what.c_str());
      break;
    case mi::StatusCode::kCancelled:
      PyErr_SetString(g_cancelled.ptr(), what.c_str());
      break;
    default:
      PyErr_SetString(g_error.ptr(), status.toString().c_str());
      break;
  }
  throw py::error_already_set();
}

// A run's options from keyword arguments, and what the run needs to report back to Python.
struct PyRun {
  mi::ResampleOptions options;
  std::atomic<bool> cancel{false};
  std::optional<py::error_already_set> raised;  // by the callback or a signal: re-raised after the run

  PyRun(std::optional<double> cells, std::optional<double> cell_size, std::optional<double> resolution,
        std::array<double, 3> grid_shift, const std::string& inside, int threads, py::object progress) {
    if (int(cells.has_value()) + int(cell_size.has_value()) + int(resolution.has_value()) > 1)
      throw py::value_error("give only one of cells, cell_size, resolution");
    if (cells) options.cells = *cells;
    if (cell_size) options.cell_size = *cell_size;
    if (resolution) options.resolution = *resolution;
    options.grid_shift = grid_shift;
    if (inside == "nonzero") options.inside = mi::Inside::kNonZero;
    else if (inside == "evenodd") options.inside = mi::Inside::kEvenOdd;
    else throw py::value_error("inside must be 'nonzero' or 'evenodd', not '" + inside + "'");
    options.threads = threads;
    options.cancel = &cancel;
    // Always called, even without a callback: it is where Ctrl-C reaches a run.
    options.progress = [this, progress](const mi::Progress& p) {
      if (raised) return;
      py::gil_scoped_acquire gil;
      try {
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!progress.is_none())
          progress(p.stage, p.fraction < 0 ? py::object(py::none()) : py::object(py::float_(p.fraction)));
      } catch (py::error_already_set& e) {
        raised = std::move(e);
        cancel = true;
      }
    };
  }

  // Raises what the callback raised, else the Status as a Python exception.
  void check(const mi::Status& status) {
    if (raised) throw std::move(*raised);
    raiseIfFailed(status);
  }
};

// A (n, 3) view of the caller's arrays, in place when they are C-contiguous rows of a supported
// type. ValueError for anything that is not n x 3 numbers, or faces that are not integers.
struct ArrayInput {
  py::array vertices, faces;
  mi::MeshRef ref;

  ArrayInput(py::handle v, py::handle f) {
    vertices = py::array::ensure(v);
    faces = py::array::ensure(f);
    if (!vertices || !faces) throw py::value_error("vertices and faces must be array-like");
    if (vertices.ndim() != 2 || vertices.shape(1) != 3)
      throw py::value_error("vertices must have shape (n, 3), not " + shapeOf(vertices));
    if (faces.ndim() != 2 || faces.shape(1) != 3)
      throw py::value_error("faces must have shape (m, 3) (triangles), not " + shapeOf(faces));
    const char kind = vertices.dtype().kind();
    if (kind != 'f' && kind != 'i' && kind != 'u') throw py::value_error("vertices must be numbers");
    if (!(vertices.dtype().is(py::dtype::of<float>()) || vertices.dtype().is(py::dtype::of<double>())))
      vertices = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(vertices);
    if (faces.dtype().kind() != 'i' && faces.dtype().kind() != 'u') throw py::value_error("faces must be integers");
    vertices = py::array::ensure(vertices, py::array::c_style);
    faces = py::array::ensure(faces, py::array::c_style);
    ref.vertices = vertices.data();
    ref.vertex_type = vertices.itemsize() == 4 ? mi::MeshRef::Scalar::kFloat : mi::MeshRef::Scalar::kDouble;
    ref.vertex_count = size_t(vertices.shape(0));
    ref.indices = faces.data();
    ref.index_type = indexScalar(faces);
    ref.index_count = size_t(faces.shape(0)) * 3;
  }

  static std::string shapeOf(const py::array& a) {
    return py::str(py::tuple(py::cast(std::vector<ssize_t>(a.shape(), a.shape() + a.ndim()))));
  }

  static mi::MeshRef::Scalar indexScalar(const py::array& a) {
    using S = mi::MeshRef::Scalar;
    const bool s = a.dtype().kind() == 'i';
    switch (a.itemsize()) {
      case 1:
        return s ? S::kInt8 : S::kUInt8;
      case 2:
        return s ? S::kInt16 : S::kUInt16;
      case 4:
        return s ? S::kInt32 : S::kUInt32;
      default:
        return s ? S::kInt64 : S::kUInt64;
    }
  }
};

// numpy arrays over a result's own buffers: the vectors move into a capsule, nothing is copied.
py::tuple toArrays(mi::Mesh&& mesh) {
  auto* owner = new mi::Mesh(std::move(mesh));
  py::capsule base(owner, [](void* p) { delete static_cast<mi::Mesh*>(p); });
  const ssize_t nv = ssize_t(owner->vertexCount()), nf = ssize_t(owner->triangleCount());
  py::array_t<double> v({nv, ssize_t(3)}, owner->vertices.data(), base);
  py::array_t<uint32_t> f({nf, ssize_t(3)}, owner->indices.data(), base);
  return py::make_tuple(v, f);
}

py::dict reportDict(const mi::ResampleReport& r) {
  py::dict d;
  d["input_triangles"] = r.input_triangles;
  d["cells"] = r.cells;
  d["cell_size"] = r.cell_size;
  d["slabs"] = r.slabs;
  d["intercepts_found"] = r.intercepts_found;
  d["intercepts_kept"] = r.intercepts_kept;
  d["noncanonical_cells"] = r.noncanonical_cells;
  d["output_vertices"] = r.output_vertices;
  d["output_triangles"] = r.output_triangles;
  d["spilled_bytes"] = r.spilled_bytes;
  d["warnings"] = r.warnings;
  return d;
}

uint64_t maxRamBytes(const py::object& max_ram) {
  if (max_ram.is_none()) return 0;
  if (py::isinstance<py::str>(max_ram)) {
    uint64_t bytes = 0;
    const mi::Status s = mi::parseByteSize(max_ram.cast<std::string>(), bytes);
    if (!s.isOk()) throw py::value_error(s.message());
    return bytes;
  }
  const long long bytes = max_ram.cast<long long>();
  if (bytes <= 0) throw py::value_error("max_ram must be positive");
  return uint64_t(bytes);
}

#define MI_GRID_ARGS                                                                                             \
  py::arg("cells") = py::none(), py::arg("cell_size") = py::none(), py::arg("resolution") = py::none(),          \
  py::arg("grid_shift") = std::array<double, 3>{0, 0, 0}, py::arg("inside") = "nonzero", py::arg("threads") = 0, \
  py::arg("progress") = py::none()

}  // namespace

PYBIND11_MODULE(mimesh, m) {
  m.doc() = "Watertight, manifold resampling of triangle meshes by Marching Intersections";
  m.attr("__version__") = MIMESH_VERSION;
  g_error = py::exception<std::runtime_error>(m, "Error", PyExc_RuntimeError);
  g_cancelled = py::exception<std::runtime_error>(m, "Cancelled", g_error.ptr());

  m.def(
      "resample",
      [](py::handle vertices, py::handle faces, std::optional<double> cells, std::optional<double> cell_size,
         std::optional<double> resolution, std::array<double, 3> shift, const std::string& inside, int threads,
         py::object progress) {
        ArrayInput input(vertices, faces);
        PyRun run(cells, cell_size, resolution, shift, inside, threads, progress);
        mi::Mesh out;
        mi::Status status;
        {
          py::gil_scoped_release release;
          status = mi::resample(input.ref, run.options, out);
        }
        run.check(status);
        return toArrays(std::move(out));
      },
      py::arg("vertices"), py::arg("faces"), MI_GRID_ARGS,
      "Resamples a mesh given as (n, 3) vertex and (m, 3) face arrays; returns (vertices float64 (n', 3),\n"
      "faces uint32 (m', 3)) of a closed, manifold, outward mesh. Grid: one of cells (default 100000, about\n"
      "that many cells over the bounding box), cell_size, resolution (cells along the longest axis).\n"
      "inside: 'nonzero' or 'evenodd'. progress(stage, fraction or None) is called while it runs;\n"
      "an exception raised there cancels the run and propagates.");

  m.def(
      "resample_lods",
      [](py::handle vertices, py::handle faces, int levels, std::optional<double> cells,
         std::optional<double> cell_size, std::optional<double> resolution, std::array<double, 3> shift,
         const std::string& inside, int threads, py::object progress) {
        ArrayInput input(vertices, faces);
        PyRun run(cells, cell_size, resolution, shift, inside, threads, progress);
        std::vector<mi::Mesh> out;
        mi::Status status;
        {
          py::gil_scoped_release release;
          status = mi::resampleLods(input.ref, levels, run.options, out);
        }
        run.check(status);
        py::list result;
        for (mi::Mesh& level : out) result.append(toArrays(std::move(level)));
        return result;
      },
      py::arg("vertices"), py::arg("faces"), py::arg("levels"), MI_GRID_ARGS,
      "A level-of-detail pyramid from one discretization: a list of (vertices, faces), level L on a grid\n"
      "2^L times coarser than the given one.");

  m.def(
      "resample_file",
      [](const std::string& input, const std::string& output, py::object max_ram, std::optional<std::string> tmp_dir,
         std::optional<double> cells, std::optional<double> cell_size, std::optional<double> resolution,
         std::array<double, 3> shift, const std::string& inside, int threads, py::object progress) {
        PyRun run(cells, cell_size, resolution, shift, inside, threads, progress);
        run.options.max_ram_bytes = maxRamBytes(max_ram);
        if (tmp_dir) run.options.tmp_dir = *tmp_dir;
        mi::ResampleReport report;
        mi::Status status;
        {
          py::gil_scoped_release release;
          status = mi::resampleFile(input, output, run.options, &report);
        }
        run.check(status);
        return reportDict(report);
      },
      py::arg("input"), py::arg("output"), py::arg("max_ram") = py::none(), py::arg("tmp_dir") = py::none(),
      MI_GRID_ARGS,
      "Resamples the mesh file `input` into `output` (.ply, .obj, .stl) within max_ram (bytes, or a size\n"
      "such as '256M'; default half the available memory), spilling to tmp_dir. Returns the run's figures.");

  m.def(
      "read_mesh",
      [](const std::string& path) {
        mi::Mesh mesh;
        mi::Status status;
        {
          py::gil_scoped_release release;
          status = mi::readMesh(path, mesh);
        }
        raiseIfFailed(status);
        return toArrays(std::move(mesh));
      },
      py::arg("path"), "Reads a mesh file (PLY, OBJ, STL, OFF; .gz/.zst) into (vertices, faces).");

  m.def(
      "write_mesh",
      [](const std::string& path, py::handle vertices, py::handle faces) {
        ArrayInput input(vertices, faces);
        mi::Status status;
        {
          py::gil_scoped_release release;
          status = mi::writeMesh(path, input.ref);
        }
        raiseIfFailed(status);
      },
      py::arg("path"), py::arg("vertices"), py::arg("faces"),
      "Writes a mesh to `path` (.ply, .obj, .stl), complete or not at all.");
}

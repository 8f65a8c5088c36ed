// The Python module `forcelab` (pybind11): scenes run from Python on the same library as the command line,
// the particles as numpy arrays, the registry, plug-ins, checkpoints and the sweep.
//
//   sim = forcelab.Simulation("scenes/seed_water.toml", model="sph", set={"sph.gas_stiffness": 6.0})
//   sim.run(steps=100)        # the GIL released while it steps
//   sim.positions             # (N, 3) float32, a copy in id order
//
// Bad input raises forcelab.InputError and a failed run forcelab.NumericalError, with the command line's
// one-line messages.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <omp.h>

#include <array>
#include <chrono>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include <fmt/core.h>

#include "apps/cli.h"
#include "core/csv_io.h"
#include "core/diagnostics.h"
#include "core/error.h"
#include "core/overrides.h"
#include "core/plugin.h"
#include "core/progress.h"
#include "core/ranks.h"
#include "core/registry.h"
#include "core/scene.h"
#include "core/thread_count.h"
#include "engine/checkpoint.h"
#include "engine/probes.h"
#include "engine/simd.h"
#include "engine/simulation.h"
#include "validation/stability.h"
#include "validation/sweep.h"

namespace py = pybind11;
using namespace forcelab;

namespace {

// The registry every call of the module uses: the built-in models and integrators, the plug-ins of
// FORCELAB_PLUGINS, then those load_plugin adds.
Registry& registry() {
  static Registry r = [] {
    Registry built = builtin_registry();
    load_plugins({}, built);
    return built;
  }();
  return r;
}

// A TOML value for --set, from a Python value.
std::string toml_value(const py::handle& v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return std::to_string(v.cast<long long>());
  if (py::isinstance<py::float_>(v)) return fmt::format("{:.17g}", v.cast<double>());
  if (py::isinstance<py::str>(v)) return toml_string(v.cast<std::string>());
  if (py::isinstance<py::dict>(v)) {  // an inline table: {"probe": [{"name": "P", "at": [0, 0, 0]}]}
    std::string out = "{";
    for (const auto& [k, e] : v.cast<py::dict>())
      out += (out.size() > 1 ? "," : "") + toml_string(k.cast<std::string>()) + "=" + toml_value(e);
    return out + "}";
  }
  if (py::isinstance<py::sequence>(v)) {
    std::string out = "[";
    for (const auto& e : v.cast<py::sequence>()) out += (out.size() > 1 ? "," : "") + toml_value(e);
    return out + "]";
  }
  throw InputError(
      fmt::format("--set: cannot write a {} as a TOML value", std::string(py::str(v.get_type()))));
}

std::vector<std::string> overrides_of(const py::dict& sets) {
  std::vector<std::string> out;
  for (const auto& [k, v] : sets) out.push_back(k.cast<std::string>() + "=" + toml_value(v));
  return out;
}

// Rows x, y, z, vx, vy, vz from numpy arrays of shape (N, 3).
std::vector<std::array<double, 6>> rows_of(
    const py::array_t<double, py::array::c_style | py::array::forcecast>& x,
    const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>& v) {
  if (x.ndim() != 2 || x.shape(1) != 3) throw InputError("positions: expected an array of shape (N, 3)");
  if (v && (v->ndim() != 2 || v->shape(0) != x.shape(0) || v->shape(1) != 3))
    throw InputError("velocities: expected an array of the positions' shape (N, 3)");
  std::vector<std::array<double, 6>> rows(std::size_t(x.shape(0)));
  const auto px = x.unchecked<2>();
  for (py::ssize_t i = 0; i < x.shape(0); ++i)
    for (py::ssize_t k = 0; k < 3; ++k) {
      rows[std::size_t(i)][std::size_t(k)] = px(i, k);
      rows[std::size_t(i)][std::size_t(k + 3)] = v ? v->unchecked<2>()(i, k) : 0.0;
    }
  return rows;
}

// A column in id order as a numpy array: (N,) or, for three columns, (N, 3); a copy.
py::array_t<float> by_id(const ParticleSet& p, std::vector<std::span<const float>> columns) {
  const auto order = p.index_by_id();
  const std::size_t n = p.size(), m = columns.size();
  py::array_t<float> out =
      m == 1 ? py::array_t<float>({py::ssize_t(n)}) : py::array_t<float>({py::ssize_t(n), py::ssize_t(m)});
  float* o = out.mutable_data();
  for (std::size_t k = 0; k < n; ++k)
    for (std::size_t c = 0; c < m; ++c) o[k * m + c] = columns[c][order[k]];
  return out;
}

std::span<const float> span_of(const Column& v, std::size_t n) {
  return {v.data(), n};
}

class PySimulation {
 public:
  PySimulation(
      const std::string& scene_path, const std::string& model, const std::string& integrator,
      const py::dict& sets, int threads,
      const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>& positions,
      const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>& velocities)
      : scene_(load(scene_path, model, integrator, sets)),
        sim_(make_simulation(scene_, registry(),
                             positions ? particles_from_rows(rows_of(*positions, velocities), "positions")
                                       : make_particles(scene_))),
        threads_(threads) {
    if (velocities && !positions) throw InputError("velocities: given without positions");
  }
  explicit PySimulation(Resumed r) : scene_(std::move(r.scene)), sim_(std::move(r.sim)) {}

  // Runs `steps` more steps, or to the scene's end, the GIL released; a row of diagnostics per step, after
  // one for the state it starts from on its first call. Returns the number of steps taken.
  long run(std::optional<long> steps) {
    if (steps && *steps < 0) throw InputError(fmt::format("run: steps = {}: expected at least 0", *steps));
    // With steps: exactly that many, past the scene's end if need be (its steps and time then do not
    // bound them); without: to the scene's end.
    Scene bounds = scene_;
    const long first = sim_.steps_done();
    if (steps) bounds.steps = first + *steps, bounds.end_time.reset();
    {
      py::gil_scoped_release release;
      const ThreadCount count(threads_);
      Progress progress(bounds.steps, first);
      const auto start = std::chrono::steady_clock::now();
      if (rows_.empty()) record(0.0);  // the initial state's row, as --diagnostics writes it
      run_to_end(bounds, sim_, [&](double dt) {
        record(dt);
        progress.update(sim_.steps_done(),
                        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
        // Ctrl-C (KeyboardInterrupt) stops the run after a whole step, the state valid.
        py::gil_scoped_acquire gil;
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        return true;
      });
    }
    return sim_.steps_done() - first;
  }

  py::array_t<float> positions() const {
    const auto& p = sim_.particles();
    return by_id(p, {span_of(p.x, p.size()), span_of(p.y, p.size()), span_of(p.z, p.size())});
  }
  py::array_t<float> velocities() const {
    const auto& p = sim_.particles();
    return by_id(p, {span_of(p.vx, p.size()), span_of(p.vy, p.size()), span_of(p.vz, p.size())});
  }
  // The acceleration (and the model's columns) as the last evaluation left them: the current state's after
  // a leapfrog or symplectic Euler step; before the first step, evaluated at the initial state. Reading
  // never evaluates a stepped state, so that the steps after it are those of a run that did not read.
  py::array_t<float> accelerations() {
    current();
    const auto& p = sim_.particles();
    return by_id(p, {span_of(p.ax, p.size()), span_of(p.ay, p.size()), span_of(p.az, p.size())});
  }
  py::array_t<float> column(const std::string& name) {
    const auto& p = sim_.particles();
    const std::size_t h = p.find_column(name);
    if (h == ParticleSet::npos)
      throw InputError(fmt::format("column '{}': the model and integrator have none", name));
    current();
    return by_id(sim_.particles(), {sim_.particles().column(h)});
  }
  py::dict diagnostics() const {
    py::dict out;
    for (std::size_t c = 0; c < kDiagnosticsColumns.size(); ++c) {
      py::array_t<double> a(py::ssize_t(rows_.size()));
      for (std::size_t r = 0; r < rows_.size(); ++r) a.mutable_data()[r] = rows_[r][c];
      out[kDiagnosticsColumns[c].name] = a;
    }
    return out;
  }
  // The state as forcelab run --dump writes it, evaluated at the current state.
  void dump(const std::string& path) {
    sim_.evaluate();
    write_state_csv(path, sim_.particles());
  }
  void checkpoint(const std::string& path) const { write_checkpoint(path, scene_, sim_); }
  // The scene's probes at the current state (engine/probes.h): each column of --probes, a float.
  py::dict probes() {
    require_probes(sim_, scene_.probes);
    const std::vector<std::string> names = probe_columns(scene_.probes);
    const std::vector<double> values = measure_probes(sim_, scene_.probes);
    py::dict out;
    for (std::size_t k = 0; k < names.size(); ++k) out[py::str(names[k])] = values[k];
    return out;
  }

  double time() const { return sim_.time(); }
  long scene_steps() const { return scene_.steps; }
  long steps_done() const { return sim_.steps_done(); }
  std::size_t size() const { return sim_.particles().size(); }
  std::string model() const { return std::string(sim_.model().name()); }
  std::string integrator() const { return std::string(sim_.integrator().name()); }

 private:
  static Scene load(const std::string& path, const std::string& model, const std::string& integrator,
                    const py::dict& sets) {
    Overrides o(overrides_of(sets));
    if (!model.empty()) o.set("simulation.model", model);
    if (!integrator.empty()) o.set("simulation.integrator", integrator);
    return load_scene(path, o.lines(), registry());
  }
  void current() {
    if (sim_.steps_done() == 0 && rows_.empty()) sim_.evaluate();
  }
  void record(double dt) {
    if (rows_.empty() && sim_.steps_done() == 0) sim_.evaluate();  // densities for step 0, as run does
    const Diagnostics d = measure(sim_.particles(), sim_.model().particle_mass());
    rows_.push_back(diagnostics_row(sim_.steps_done(), sim_.time(), dt, d));
  }

  Scene scene_;
  Simulation sim_;
  int threads_ = 0;
  std::vector<DiagnosticsRow> rows_;
};

// A sweep's `case`: one case's name, or a list of them.
using Cases = std::variant<std::string, std::vector<std::string>>;

SweepSelection selection_of(const std::optional<Cases>& case_name, const std::optional<std::string>& model,
                            bool full, bool own, const py::dict& sets, const std::string& scenes) {
  SweepSelection s;
  if (case_name)
    s.cases = std::holds_alternative<std::string>(*case_name)
                  ? std::vector{std::get<std::string>(*case_name)}
                  : std::get<std::vector<std::string>>(*case_name);
  if (model) s.models = {*model};
  s.full = full, s.own = own, s.sets = overrides_of(sets), s.scenes = scenes;
  return s;
}

py::list entries(const auto& list) {
  py::list out;
  for (const auto& e : list) {
    py::list params;
    for (const auto& p : e.parameters)
      params.append(py::dict(py::arg("name") = p.name, py::arg("default") = p.default_value,
                             py::arg("unit") = p.unit, py::arg("min") = p.min, py::arg("max") = p.max,
                             py::arg("min_exclusive") = p.min_exclusive,
                             py::arg("description") = p.description));
    out.append(py::dict(py::arg("name") = e.name, py::arg("description") = e.description,
                        py::arg("parameters") = params));
  }
  return out;
}

}  // namespace

PYBIND11_MODULE(forcelab, m) {
  m.doc() = "forcelab: compare particle force models on one particle system, grid and integrator set";
  static py::exception<InputError> input_error(m, "InputError", PyExc_ValueError);
  static py::exception<NumericalError> numerical_error(m, "NumericalError", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(input_error.ptr(), e.what());
    } catch (const NumericalError& e) {
      // The exception carries the step and the particle (-1 where none) as attributes.
      py::object error = py::reinterpret_borrow<py::object>(numerical_error.ptr())(e.what());
      error.attr("step") = e.step;
      error.attr("particle") = e.particle;
      PyErr_SetObject(numerical_error.ptr(), error.ptr());
    }
  });
  m.attr("__version__") = version();

  // The ranks of an mpirun (core/ranks.h), for a script that mpirun starts on every rank.
  static std::unique_ptr<RankSession> ranks;
  m.def(
      "start_ranks",
      [] {
        if (!ranks) {
          int argc = 0;
          char** argv = nullptr;
          ranks = std::make_unique<RankSession>(argc, argv);
        }
        return py::make_tuple(rank(), rank_count());
      },
      "MPI for this process if mpirun started it (else one rank): (this rank, the ranks' count); OpenMP's "
      "threads then default to the node's cores over its ranks");
  m.def(
      "stop_ranks", [] { ranks.reset(); }, "MPI finalised, once every rank calls it");
  m.def(
      "farm",
      [](std::size_t count, const py::function& work,
         const std::optional<py::function>& delivered) -> py::object {
        std::vector<std::string> results;
        {
          py::gil_scoped_release release;
          farm_tasks(
              count,
              [&](std::size_t k) {
                py::gil_scoped_acquire gil;
                return std::string(py::bytes(work(k)));
              },
              [&](std::size_t k, const std::string& r) {
                results.push_back(r);
                if (delivered) {
                  py::gil_scoped_acquire gil;
                  (*delivered)(k);
                }
              });
        }
        if (rank() != 0) return py::none();
        py::list out;
        for (const auto& r : results) out.append(py::bytes(r));
        return out;
      },
      py::arg("count"), py::arg("work"), py::arg("delivered") = py::none(),
      "work(k) (bytes) for k in 0 .. count - 1, each on whichever rank is free (rank 0 too), as forcelab "
      "sweep spreads its runs; on rank 0 the results in the order of k (delivered(k) as each comes in), "
      "elsewhere None");

  py::class_<PySimulation>(m, "Simulation")
      .def(
          py::init<const std::string&, const std::string&, const std::string&, const py::dict&, int,
                   const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>&,
                   const std::optional<py::array_t<double, py::array::c_style | py::array::forcecast>>&>(),
          py::arg("scene"), py::kw_only(), py::arg("model") = "", py::arg("integrator") = "",
          py::arg("set") = py::dict(), py::arg("threads") = 0, py::arg("positions") = py::none(),
          py::arg("velocities") = py::none(),
          "A scene (a TOML file) with its overrides (set: {key: value}); positions and velocities, arrays of "
          "shape (N, 3) in m and m/s, replace its blocks as --init does.")
      .def("run", &PySimulation::run, py::arg("steps") = py::none(),
           "Run this many more steps, past the scene's end if need be (default: to the scene's end); returns "
           "the steps taken.")
      .def_property_readonly("positions", &PySimulation::positions, "(N, 3) float32 in m, a copy in id order")
      .def_property_readonly("velocities", &PySimulation::velocities,
                             "(N, 3) float32 in m/s, a copy in id order")
      .def_property_readonly("accelerations", &PySimulation::accelerations,
                             "(N, 3) float32 in m/s^2 at the current state, a copy in id order")
      .def("column", &PySimulation::column, py::arg("name"),
           "A model's or integrator's column (density, pressure, ...) in id order, a copy")
      .def(
          "diagnostics", &PySimulation::diagnostics,
          "The rows --diagnostics writes (the state the first run() started from, then one per step run), as "
          "numpy arrays")
      .def("dump", &PySimulation::dump, py::arg("path"), "Write the state as forcelab run --dump does")
      .def("probes", &PySimulation::probes,
           "The scene's [[probe]] values at the current state, {column: value} as --probes names them")
      .def("checkpoint", &PySimulation::checkpoint, py::arg("path"),
           "Write a checkpoint (forcelab.resume, forcelab resume)")
      .def_property_readonly("time", &PySimulation::time, "simulated time in s")
      .def_property_readonly("steps_done", &PySimulation::steps_done)
      .def_property_readonly("scene_steps", &PySimulation::scene_steps, "the step the scene ends at")
      .def_property_readonly("model", &PySimulation::model)
      .def_property_readonly("integrator", &PySimulation::integrator)
      .def("__len__", &PySimulation::size);

  m.def(
      "resume",
      [](const std::string& path, bool allow_different_build) {
        return PySimulation(read_checkpoint(path, registry(), allow_different_build));
      },
      py::arg("path"), py::kw_only(), py::arg("allow_different_build") = false,
      "A Simulation continued from a checkpoint, to the same bits as the run that wrote it");
  m.def(
      "models",
      [] {
        py::list out = entries(registry().models());
        for (std::size_t k = 0; k < registry().models().size(); ++k) {
          const ModelEntry& e = registry().models()[k];
          py::list cases;
          for (const auto& c : cases_of(e.name)) cases.append(c);
          py::dict d = out[k].cast<py::dict>();
          d["stiffness"] =
              e.testing.stiffness.empty() ? py::object(py::none()) : py::str(e.testing.stiffness);
          d["stability_stiffnesses"] = stability_stiffnesses(e.name, registry());
          d["cases"] = cases;
        }
        return out;
      },
      "Every model: name, description, parameters, its stiffness parameter (its stability map's), the map's "
      "stiffnesses and its validation cases");
  m.def(
      "validation_cases",
      [] {
        py::list out;
        for (const auto& c : validation_cases())
          out.append(py::dict(py::arg("name") = c.name, py::arg("description") = c.description,
                              py::arg("metrics") = c.metrics, py::arg("headline") = c.metrics.front(),
                              py::arg("targets") = py::dict(py::cast(c.targets)),
                              py::arg("chooses_setting") = c.chooses_setting,
                              py::arg("reference") = c.curve_reference));
        return out;
      },
      "Every validation case: name, description, its metrics (the sweep's columns after the settings), its "
      "headline metric (the first), its targets (metric: error), whether the report's recommended "
      "setting is chosen on it and the file of the published points its curve is compared with");
  m.def(
      "choose_simd", [](const std::string& name) { choose_simd_target(name); }, py::arg("name"),
      "Run the pair loops on this SIMD target (as --simd; forcelab.simd_targets() lists them)");
  m.def(
      "simd_targets", [] { return available_simd_targets(); }, "The SIMD targets this CPU runs, best first");
  m.def(
      "simd_target", [] { return chosen_simd_target(); }, "The SIMD target the pair loops run on");
  m.def(
      "integrators", [] { return entries(registry().integrators()); }, "Every integrator");
  m.def(
      "load_plugin", [](const std::string& path) { load_plugin(path, registry()); }, py::arg("path"),
      "Load a plug-in's models and integrators (as --plugin)");
  m.def(
      "sweep_plan",
      [](std::optional<Cases> case_name, std::optional<std::string> model, bool full, bool own,
         const py::dict& sets, const std::string& scenes) {
        const SweepSelection s = selection_of(case_name, model, full, own, sets, scenes);
        py::list plan;
        for (const auto& run : select_sweep(registry(), s)) {
          const SweepScene scene = sweep_scene(run, s.scenes, registry(), s.sets);
          Simulation sim = make_simulation(scene.scene, registry(), make_particles(scene.scene));
          // The steps it will take: with dt "auto", its simulated time at the first state's step.
          const double steps = scene.scene.auto_dt ? scene.scene.end_time.value_or(0.0) /
                                                         (scene.scene.dt_safety * sim.stable_dt())
                                                   : double(scene.scene.steps);
          plan.append(py::dict(py::arg("case") = run.case_name, py::arg("model") = run.model,
                               py::arg("integrator") = run.integrator,
                               py::arg("particles") = sim.particles().size(), py::arg("steps") = steps));
        }
        return plan;
      },
      py::arg("case") = py::none(), py::arg("model") = py::none(), py::arg("full") = false,
      py::arg("own") = false, py::arg("set") = py::dict(), py::arg("scenes") = "scenes/validation",
      "The sweep's runs without running them, in its order: case, model, integrator, particles and the "
      "steps it will take (estimated from the first state's stable step for dt \"auto\")");
  m.def(
      "sweep",
      [](std::optional<Cases> case_name, std::optional<std::string> model, bool full, bool own,
         const py::dict& sets, const std::string& scenes, std::optional<std::vector<std::size_t>> index) {
        const SweepSelection s = selection_of(case_name, model, full, own, sets, scenes);
        std::vector<SweepRun> runs = select_sweep(registry(), s);
        if (index) {
          std::vector<SweepRun> chosen;
          for (std::size_t k : *index) {
            if (k >= runs.size())
              throw InputError(fmt::format("index {}: the sweep has {} runs", k, runs.size()));
            chosen.push_back(runs[k]);
          }
          runs = std::move(chosen);
        }
        py::list rows;
        {
          py::gil_scoped_release release;  // taken again only to make each row
          run_sweep(runs, s, registry(), [&](std::size_t k, const SweepScene& scene, const CaseResult& r) {
            py::gil_scoped_acquire gil;
            py::dict row;
            for (const auto& [key, v] : sweep_row(scene, runs[k].case_name, r)) row[py::str(key)] = v;
            row["curve"] = r.curve;  // the case's measured curve (the dam-break front's (T, Z)), if any
            rows.append(row);
          });
        }
        return rows;
      },
      py::arg("case") = py::none(), py::arg("model") = py::none(), py::arg("full") = false,
      py::arg("own") = false, py::arg("set") = py::dict(), py::arg("scenes") = "scenes/validation",
      py::arg("index") = py::none(),
      "The sweep's runs (forcelab sweep), each row a dict of the CSV's columns (strings, as written) and "
      "'curve', the points --curves writes; case: a case's name or a list of them; index: only these runs of "
      "the selection (sweep_plan's order)");
  m.def(
      "stability",
      [](const std::string& model, double stiffness, std::optional<std::vector<std::string>> integrators,
         const std::string& scenes, const std::string& scene, const py::dict& sets, bool grid) {
        StabilitySetup setup;
        setup.scenes_dir = scenes, setup.scene = scene, setup.overrides = overrides_of(sets);
        std::vector<std::string> names;
        if (integrators)
          names = *integrators;
        else
          for (const auto& i : registry().integrators()) names.push_back(i.name);
        StabilityStudy study;
        {
          py::gil_scoped_release release;
          study = stability_study(model, stiffness, names, setup, registry(), grid);
        }
        py::list map, critical;
        for (const auto& p : study.map)
          map.append(py::dict(py::arg("model") = p.model, py::arg("integrator") = p.integrator,
                              py::arg("stiffness") = p.stiffness, py::arg("dt") = p.dt,
                              py::arg("outcome") = outcome_name(p.outcome),
                              py::arg("energy_ratio") = p.energy_ratio,
                              py::arg("late_growth") = p.late_growth));
        for (const auto& c : study.critical)
          critical.append(py::dict(py::arg("model") = c.model, py::arg("integrator") = c.integrator,
                                   py::arg("stiffness") = c.stiffness, py::arg("measured_dt") = c.measured,
                                   py::arg("predicted_dt") = c.predicted,
                                   py::arg("lowest_dt_tried") = c.lowest, py::arg("theory") = c.theory,
                                   py::arg("estimate_dt") = c.estimate, py::arg("duration") = c.duration));
        return py::dict(py::arg("map") = map, py::arg("critical") = critical);
      },
      py::arg("model"), py::arg("stiffness"), py::kw_only(), py::arg("integrators") = py::none(),
      py::arg("scenes") = "scenes/validation", py::arg("scene") = "", py::arg("set") = py::dict(),
      py::arg("grid") = true,
      "One model's stability study at one stiffness (as forcelab stability): the critical dt of each "
      "integrator (default: all) and the map's classified runs; scene: a scene file run at its own state "
      "instead of the model's stability scene, with set's overrides");
}

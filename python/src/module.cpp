// autogdm._core: the C++ side of the Python package (python/autogdm, docs/python.md). Field files
// as numpy, the swarm simulator step by step, and the seeded random numbers the built-ins use.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <memory>
#include <optional>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/field_sampler.hpp"
#include "bench_runner.hpp"
#include "observations.hpp"
#include "sim/sim_options.hpp"
#include "sim/simulator.hpp"
#include "sim/synthetic_environment.hpp"
#include "sim/world.hpp"

namespace py = pybind11;
namespace fs = std::filesystem;

namespace autogdm::python {
namespace {

py::object from_json(const Json& j) {
  return py::module_::import("json").attr("loads")(j.dump());
}

// A read-only numpy view of shared floats (no copy), keeping them alive.
py::array_t<float> view(std::shared_ptr<const std::vector<float>> values,
                        std::vector<py::ssize_t> shape) {
  auto* keep = new std::shared_ptr<const std::vector<float>>(std::move(values));
  py::capsule owner(
      keep, [](void* p) { delete static_cast<std::shared_ptr<const std::vector<float>>*>(p); });
  py::array_t<float> a(shape, (*keep)->data(), owner);
  py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return a;
}

py::dict grid_dict(const Grid3& g) {
  py::dict d;
  d["cell"] = g.cell;
  d["origin"] = py::make_tuple(g.origin[0], g.origin[1], g.origin[2]);
  d["nx"] = g.nx;
  d["ny"] = g.ny;
  d["nz"] = g.nz;
  return d;
}

// One gas.h5 or wind.h5: frames on demand through an LRU cache.
class FieldReader {
 public:
  FieldReader(const fs::path& path, size_t cache_bytes) {
    auto file = std::make_shared<FieldFile>(path);
    file_ = file;
    sampler_ = std::make_unique<FieldSampler>(file, cache_bytes);
  }
  const FieldMetadata& meta() const { return file_->meta(); }
  std::string path() const { return file_->path().string(); }
  size_t frames() const { return file_->frame_count(); }
  py::array_t<double> times() const {
    return py::array_t<double>(py::ssize_t(frames()), file_->times().data());
  }
  py::array_t<float> frame(py::ssize_t k) const {
    if (k < 0) k += py::ssize_t(frames());
    if (k < 0 || size_t(k) >= frames())
      throw py::index_error(path() + ": frame " + std::to_string(k) + " of " +
                            std::to_string(frames()));
    std::shared_ptr<const std::vector<float>> f;
    {
      py::gil_scoped_release release;
      f = sampler_->frame(size_t(k));
    }
    const Grid3& g = meta().grid;
    std::vector<py::ssize_t> shape{g.nz, g.ny, g.nx};
    if (meta().components() == 3) shape.push_back(3);
    return view(std::move(f), shape);
  }
  // Values at points (m, 3) at time t: (m,) for gas, (m, 3) for wind.
  py::array_t<float> sample(py::array_t<double, py::array::c_style | py::array::forcecast> points,
                            double t, const std::string& time) const {
    if (points.ndim() != 2 || points.shape(1) != 3)
      throw py::value_error("points must have shape (m, 3): x, y, z in metres");
    if (time != "hold" && time != "linear")
      throw py::value_error("time must be 'hold' or 'linear', not '" + time + "'");
    TimeMode mode = time == "hold" ? TimeMode::kHold : TimeMode::kLinear;
    if (!std::isfinite(t)) throw py::value_error("t must be a finite time in seconds");
    const py::ssize_t m = points.shape(0);
    // Nothing that is not a number reaches the sampler (a NaN coordinate made an index there).
    for (py::ssize_t i = 0; i < m; ++i)
      for (int k = 0; k < 3; ++k)
        if (!std::isfinite(points.data()[3 * i + k]))
          throw py::value_error("points[" + std::to_string(i) + "] holds " +
                                std::string(std::isnan(points.data()[3 * i + k]) ? "NaN" : "inf") +
                                ": every coordinate must be a finite number of metres");
    const int c = meta().components();
    py::array_t<float> out =
        c == 1 ? py::array_t<float>({m}) : py::array_t<float>({m, py::ssize_t(3)});
    const double* p = points.data();
    float* o = out.mutable_data();
    {
      py::gil_scoped_release release;
      for (py::ssize_t i = 0; i < m; ++i) {
        double x = p[3 * i], y = p[3 * i + 1], z = p[3 * i + 2];
        if (c == 1) {
          o[i] = sampler_->value(x, y, z, t, mode);
        } else {
          auto w = sampler_->wind(x, y, z, t, mode);
          for (int k = 0; k < 3; ++k) o[3 * i + k] = w[size_t(k)];
        }
      }
    }
    return out;
  }

 private:
  std::shared_ptr<const FieldFile> file_;
  std::unique_ptr<FieldSampler> sampler_;
};

py::dict world_dict(const World& w) {
  py::dict d;
  d["name"] = w.name;
  d["gas_path"] = w.gas_path.string();
  d["gas_sha256"] = w.gas_sha256;
  d["flight_height"] = w.flight_height;
  d["source"] = py::make_tuple(w.source.x, w.source.y, w.source_z);
  d["cell"] = w.cell;
  d["origin"] = py::make_tuple(w.origin.x, w.origin.y);
  py::array_t<uint8_t> solid({w.ny, w.nx}), region({w.ny, w.nx});
  std::copy(w.solid.begin(), w.solid.end(), solid.mutable_data());
  std::copy(w.region.begin(), w.region.end(), region.mutable_data());
  d["solid"] = solid;
  d["region"] = region;
  py::array_t<double> path({w.ny, w.nx});
  std::copy(w.path_to_source.begin(), w.path_to_source.end(), path.mutable_data());
  d["path_to_source"] = path;
  const auto& segs = w.walls.segments();
  py::array_t<double> walls({py::ssize_t(segs.size()), py::ssize_t(4)});
  auto wv = walls.mutable_unchecked<2>();
  for (size_t k = 0; k < segs.size(); ++k) {
    wv(py::ssize_t(k), 0) = segs[k].a.x;
    wv(py::ssize_t(k), 1) = segs[k].a.y;
    wv(py::ssize_t(k), 2) = segs[k].b.x;
    wv(py::ssize_t(k), 3) = segs[k].b.y;
  }
  d["walls"] = walls;
  d["line_walls"] = w.line_walls;
  d["arena"] = py::make_tuple(w.arena_min.x, w.arena_min.y, w.arena_max.x, w.arena_max.y);
  d["has_wind"] = !w.wind.empty();
  return d;
}

std::string option_text(py::handle v) {
  if (py::isinstance<py::bool_>(v)) return v.cast<bool>() ? "true" : "false";
  if (py::isinstance<py::int_>(v)) return std::to_string(v.cast<long long>());
  if (py::isinstance<py::float_>(v)) return py::repr(v).cast<std::string>();
  if (py::isinstance<py::str>(v)) return v.cast<std::string>();
  throw py::type_error("option values must be str, int, float or bool, not " +
                       std::string(py::str(py::type::handle_of(v).attr("__name__"))));
}

// The simulator of `autogdm bench`, one episode at a time, driven from Python.
class SimulatorCore {
 public:
  SimulatorCore(const fs::path& dataset, const py::dict& options, uint64_t seed)
      : options_("bench"), seed_(seed) {
    declare_sim_options(options_);
    for (auto item : options) {
      std::string name = py::str(item.first);
      if (!options_.has(name)) throw py::key_error(name);
      options_.set_text(name, option_text(item.second), OptionSource::kCommandLine);
    }
    apply_rules(options_);
    sim_ = sim_options(options_);
    world_options_ = world_options(options_);
    environments_ = find_environments(dataset);
  }

  py::list environments() const {
    py::list l;
    for (const fs::path& p : environments_) l.append(p.string());
    return l;
  }
  py::dict options() const {
    return py::reinterpret_borrow<py::dict>(from_json(options_.to_json()));
  }

  // Starts (environment, repeat) with autogdm bench's seeds for --seed seed_.
  py::tuple reset(size_t environment, int repeat, uint64_t seed) {
    seed_ = seed;
    if (environment >= environments_.size())
      throw py::index_error("environment " + std::to_string(environment) + " of " +
                            std::to_string(environments_.size()));
    if (!world_ || loaded_ != environment) {
      world_.reset();
      episode_.reset();
      {
        py::gil_scoped_release release;
        world_ = std::make_unique<World>(load_world(environments_[environment], world_options_));
      }
      loaded_ = environment;
    }
    uint64_t spawn = spawn_seed(seed_, world_->name, repeat);
    std::vector<Spawn> spawns = spawns_for(*world_, sim_, spawn);
    uint64_t controller_seed = mix_seed(spawn, 1);
    episode_ = std::make_unique<Episode>(*world_, sim_, spawns, controller_seed);
    arrays_ = std::make_unique<ObservationArrays>(int(spawns.size()), !world_->wind.empty());
    commands_.assign(spawns.size(), Command{});
    repeat_ = repeat;
    reached_.assign(spawns.size(), false);
    const RunInfo& info = episode_->info();
    py::dict d = run_info_dict(info);
    d["environment"] = world_->name;
    d["environment_index"] = environment;
    d["repeat"] = repeat;
    d["steps"] = episode_->steps();
    d["bench_seed"] = py::int_(seed_);
    arrays_->fill(episode_->observations());
    return py::make_tuple(arrays_->copy(), d);
  }

  // Applies one [vx, vy] per agent; returns (obs, reward, terminated, truncated, info).
  py::tuple step(py::handle actions) {
    if (!episode_) throw std::runtime_error("call reset() before step()");
    if (episode_->finished())
      throw std::runtime_error("the episode is over (truncated or terminated): call reset()");
    try {
      read_commands(actions, commands_, "actions");
    } catch (const ControllerFailure& e) {
      throw py::value_error(e.what());
    }
    for (size_t a = 0; a < commands_.size(); ++a) {
      const Vec2 v = commands_[a].velocity;
      if (!std::isfinite(v.x) || !std::isfinite(v.y))
        throw py::value_error("actions[" + std::to_string(a) + "] is not finite (" +
                              std::to_string(v.x) + ", " + std::to_string(v.y) + ")");
    }
    episode_->advance(commands_);
    bool all_crashed = true;
    for (const AgentResult& r : episode_->agents()) all_crashed = all_crashed && r.crashed;
    bool terminated = false;
    if (all_crashed && !episode_->finished()) {
      // Nothing can change any more: the rest of the run as autogdm bench plays it.
      terminated = true;
      std::vector<Command> none(commands_.size());
      while (!episode_->finished()) episode_->advance(none);
    }
    double reward = 0;
    const auto& agents = episode_->agents();
    for (size_t a = 0; a < agents.size(); ++a) {
      if (agents[a].reached && !reached_[a]) reward += 1;
      reached_[a] = agents[a].reached;
    }
    bool truncated = episode_->finished() && !terminated;
    if (!episode_->finished()) arrays_->fill(episode_->observations());
    py::dict info = state_info();
    if (episode_->finished()) info["result"] = result();
    return py::make_tuple(arrays_->copy(), reward, terminated, truncated, info);
  }

  py::dict state_info() const {
    py::dict d;
    auto pos = episode_->world_positions();
    py::array_t<double> p({py::ssize_t(pos.size()), py::ssize_t(2)});
    py::array_t<double> dist({py::ssize_t(pos.size())});
    py::array_t<bool> crashed({py::ssize_t(pos.size())}), reached({py::ssize_t(pos.size())});
    for (size_t a = 0; a < pos.size(); ++a) {
      p.mutable_at(a, 0) = pos[a].x;
      p.mutable_at(a, 1) = pos[a].y;
      dist.mutable_at(a) = norm(pos[a] - world_->source);
      crashed.mutable_at(a) = episode_->agents()[a].crashed;
      reached.mutable_at(a) = episode_->agents()[a].reached;
    }
    d["t"] = double(episode_->step_index()) * sim_.dt;
    d["world_positions"] = p;
    d["distance_to_source"] = dist;
    d["crashed"] = crashed;
    d["reached"] = reached;
    d["success"] = episode_->reached();
    return d;
  }

  py::object result() {
    if (!episode_ || !episode_->finished()) return py::none();
    Json j = run_result_to_json(episode_->result());
    j["repeat"] = repeat_;  // as bench records it
    return from_json(j);
  }
  py::dict world() const {
    if (!world_) throw std::runtime_error("call reset() first");
    return world_dict(*world_);
  }
  int agents() const { return sim_.agents; }
  double dt() const { return sim_.dt; }
  double speed() const { return sim_.speed; }
  double run_length() const { return sim_.run_length; }

 private:
  OptionSet options_;
  uint64_t seed_;
  SimOptions sim_;
  WorldOptions world_options_;
  std::vector<fs::path> environments_;
  std::unique_ptr<World> world_;
  size_t loaded_ = 0;
  int repeat_ = 0;
  std::unique_ptr<Episode> episode_;
  std::unique_ptr<ObservationArrays> arrays_;
  std::vector<Command> commands_;
  std::vector<bool> reached_;
};

}  // namespace
}  // namespace autogdm::python

PYBIND11_MODULE(_core, m) {
  using namespace autogdm;
  using namespace autogdm::python;
  m.doc() = "autogdm's C++ core; use the autogdm package (docs/python.md)";
  static py::exception<Error> error(m, "Error", PyExc_RuntimeError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const Error& e) {
      PyErr_SetString(error.ptr(), e.what());
    }
  });

  py::class_<Rng>(m, "Rng", "xoshiro256** with autogdm's own draws (the built-ins' generator)")
      .def(py::init<uint64_t>(), py::arg("seed"))
      .def("next", &Rng::next)
      .def("uniform", py::overload_cast<>(&Rng::uniform), "uniform in [0, 1)")
      .def("uniform", py::overload_cast<double, double>(&Rng::uniform), py::arg("lo"),
           py::arg("hi"))
      .def("uniform_int", &Rng::uniform_int, py::arg("lo"), py::arg("hi"))
      .def(
          "normal", [](Rng& r) { return standard_normal(r); }, "a standard normal draw");
  m.def("mix_seed", &mix_seed, py::arg("seed"), py::arg("stream"));
  m.def("spawn_seed", &spawn_seed, py::arg("seed"), py::arg("environment"), py::arg("repeat"));
  m.def(
      "hypot", [](double x, double y) { return std::hypot(x, y); },
      "C's hypot, as the built-ins' vector norm uses it");
  m.def("find_environments", [](const fs::path& p) {
    std::vector<std::string> out;
    for (const fs::path& e : find_environments(p)) out.push_back(e.string());
    return out;
  });
  m.def(
      "write_synthetic_environment",
      [](const fs::path& dir, double width, double height, int frames, double wind_speed,
         double peak_ppm, bool wall) {
        SyntheticEnvironment s;
        s.width = width;
        s.height = height;
        s.frames = frames;
        s.wind_speed = wind_speed;
        s.peak_ppm = peak_ppm;
        s.wall = wall;
        write_synthetic_environment(dir, s);
      },
      py::arg("path"), py::arg("width") = 10.0, py::arg("height") = 10.0, py::arg("frames") = 11,
      py::arg("wind_speed") = 0.5, py::arg("peak_ppm") = 100.0, py::arg("wall") = true);
  m.def("sim_option_names", [] {
    OptionSet o("bench");
    declare_sim_options(o);
    std::vector<std::string> names;
    for (const OptionSpec* s : o.specs()) names.push_back(s->name);
    return names;
  });

  py::class_<FieldReader>(m, "FieldReader")
      .def(py::init<const fs::path&, size_t>(), py::arg("path"),
           py::arg("cache_bytes") = size_t(256) << 20)
      .def_property_readonly("path", &FieldReader::path)
      .def_property_readonly(
          "kind",
          [](const FieldReader& f) { return f.meta().kind == FieldKind::kGas ? "gas" : "wind"; })
      .def_property_readonly("components",
                             [](const FieldReader& f) { return f.meta().components(); })
      .def_property_readonly("grid", [](const FieldReader& f) { return grid_dict(f.meta().grid); })
      .def_property_readonly("times", &FieldReader::times)
      .def("__len__", &FieldReader::frames)
      .def("frame", &FieldReader::frame, py::arg("k"))
      .def("sample", &FieldReader::sample, py::arg("points"), py::arg("t"),
           py::arg("time") = "hold")
      .def_property_readonly("occupancy",
                             [](const FieldReader& f) {
                               const Grid3& g = f.meta().grid;
                               py::array_t<uint8_t> a({g.nz, g.ny, g.nx});
                               std::copy(f.meta().occupancy.begin(), f.meta().occupancy.end(),
                                         a.mutable_data());
                               return a;
                             })
      .def_property_readonly("gas", [](const FieldReader& f) { return f.meta().gas; })
      .def_property_readonly("sources",
                             [](const FieldReader& f) {
                               py::list l;
                               for (const GasSource& s : f.meta().sources) {
                                 py::dict d;
                                 d["shape"] = s.shape;
                                 d["position"] =
                                     py::make_tuple(s.position[0], s.position[1], s.position[2]);
                                 d["size"] = py::make_tuple(s.size[0], s.size[1], s.size[2]);
                                 l.append(d);
                               }
                               return l;
                             })
      .def_property_readonly("release",
                             [](const FieldReader& f) { return from_json(f.meta().release); })
      .def_property_readonly("provenance",
                             [](const FieldReader& f) { return from_json(f.meta().provenance); });

  m.def(
      "load_world",
      [](const fs::path& path, double flight_height, bool anemometer, const std::string& walls) {
        WorldOptions o;
        o.flight_height = flight_height;
        o.anemometer = anemometer;
        o.walls = walls;
        World w;
        {
          py::gil_scoped_release release;
          w = load_world(path, o);
        }
        return world_dict(w);
      },
      py::arg("path"), py::arg("flight_height") = -1.0, py::arg("anemometer") = true,
      py::arg("walls") = "auto");

  py::class_<SimulatorCore>(m, "SimulatorCore")
      .def(py::init<const fs::path&, const py::dict&, uint64_t>(), py::arg("dataset"),
           py::arg("options"), py::arg("seed"))
      .def_property_readonly("environments", &SimulatorCore::environments)
      .def_property_readonly("options", &SimulatorCore::options)
      .def_property_readonly("agents", &SimulatorCore::agents)
      .def_property_readonly("dt", &SimulatorCore::dt)
      .def_property_readonly("speed", &SimulatorCore::speed)
      .def_property_readonly("run_length", &SimulatorCore::run_length)
      .def("reset", &SimulatorCore::reset, py::arg("environment"), py::arg("repeat"),
           py::arg("seed"))
      .def("step", &SimulatorCore::step, py::arg("actions"))
      .def("result", &SimulatorCore::result)
      .def("world", &SimulatorCore::world);
}

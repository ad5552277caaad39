#include "solve_stage.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <deque>
#include <fstream>
#include <regex>
#include <sstream>
#include <thread>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/version.hpp"
#include "case_stage.hpp"
#include "convergence.hpp"
#include "foam_fields.hpp"
#include "process.hpp"

namespace autogdm {
namespace fs = std::filesystem;

std::vector<float> resample_to_grid(const Grid3& g, const std::vector<uint8_t>& occupancy,
                                    const std::vector<std::array<double, 3>>& centres,
                                    const std::vector<double>& volumes,
                                    const std::vector<std::array<double, 3>>& velocity) {
  std::vector<double> sum(g.cells() * 3, 0.0), weight(g.cells(), 0.0);
  for (size_t c = 0; c < centres.size(); ++c) {
    int i = int(std::floor((centres[c][0] - g.origin[0]) / g.cell));
    int j = int(std::floor((centres[c][1] - g.origin[1]) / g.cell));
    int k = int(std::floor((centres[c][2] - g.origin[2]) / g.cell));
    if (i < 0 || j < 0 || k < 0 || i >= g.nx || j >= g.ny || k >= g.nz) continue;
    size_t cell = g.index(i, j, k);
    if (occupancy[cell] == kCellSolid) continue;
    double w = volumes.empty() ? 1.0 : volumes[c];
    weight[cell] += w;
    for (int a = 0; a < 3; ++a) sum[3 * cell + a] += w * velocity[c][size_t(a)];
  }
  std::vector<float> out(g.cells() * 3, 0.0f);
  std::vector<int> source(g.cells(), -1);
  std::deque<size_t> queue;
  for (size_t c = 0; c < g.cells(); ++c) {
    if (weight[c] > 0) {
      for (int a = 0; a < 3; ++a) out[3 * c + a] = float(sum[3 * c + a] / weight[c]);
      source[c] = int(c);
      queue.push_back(c);
    }
  }
  // Breadth-first from the sampled cells through free cells: each empty free cell copies the
  // nearest sampled one (in steps).
  while (!queue.empty()) {
    size_t c = queue.front();
    queue.pop_front();
    g.for_each_face_neighbour(c, [&](size_t n) {
      if (source[n] >= 0 || occupancy[n] == kCellSolid) return;
      source[n] = source[c];
      for (int x = 0; x < 3; ++x) out[3 * n + x] = out[3 * size_t(source[c]) + x];
      queue.push_back(n);
    });
  }
  return out;
}

namespace {

void declare(OptionSet& o) {
  o.declare({"dir", "environment folder holding case/", std::string(), true, true, false});
  o.declare(
      {"np", "processes (decomposePar + mpirun -np N + reconstructPar when > 1); 0 = one per core",
       0LL},
      Bounds::at_least(0).at_most(1024));
  o.declare({"solver", "simpleFoam (steady, default) or pimpleFoam (time-resolved)",
             std::string("simpleFoam")});
  o.declare({"iterations", "simpleFoam: most iterations (then recorded capped)", 1000LL},
            Bounds::at_least(1).at_most(1000000));
  o.declare({"check_every", "simpleFoam: iterations between convergence checks (U written)", 25LL},
            Bounds::at_least(1).at_most(100000));
  o.declare(
      {"field_window", "simpleFoam: the field change is measured over this many iterations", 50LL},
      Bounds::at_least(1).at_most(100000));
  o.declare({"field_tolerance",
             "simpleFoam: converged when the exported wind is within this relative RMS change of "
             "every field of the last --field-window iterations and the gated residuals (p, Ux, "
             "Uy, k, epsilon) are below --residual",
             0.005},
            Bounds::above(0).below(1));
  o.declare(
      {"unsteady_after",
       "simpleFoam: from this iteration on, a field change that stops shrinking (above 0.85 x "
       "its value --field-window iterations before, two checks in a row) marks the flow "
       "unsteady",
       100LL},
      Bounds::at_least(0).at_most(1000000));
  o.declare({"unsteady",
             "simpleFoam, unsteady flow: average (the mean field over "
             "--average-iterations) or stop (keep the last field)",
             std::string("average")});
  o.declare({"average_iterations", "simpleFoam: iterations averaged for an unsteady flow", 100LL},
            Bounds::at_least(1).at_most(1000000));
  o.declare({"initial_field", "simpleFoam: uniform (the case's 0/) or potential (potentialFoam)",
             std::string("uniform")});
  o.declare({"relax_u", "simpleFoam (SIMPLEC): under-relaxation of U", 0.9},
            Bounds::above(0).at_most(1));
  o.declare({"relax_turbulence", "simpleFoam (SIMPLEC): under-relaxation of k and epsilon", 0.7},
            Bounds::above(0).at_most(1));
  o.declare({"p_rel_tol", "relative tolerance of the GAMG pressure solve per iteration", 0.2},
            Bounds::at_least(0).below(1));
  o.declare({"convection",
             "momentum convection scheme: upwind (first order; converges in these room flows) or "
             "linearUpwind (second order; often stalls above 1e-3 at the default mesh)",
             std::string("upwind")});
  o.declare({"residual",
             "simpleFoam: gate for the initial residuals of p, Ux, Uy, k and epsilon (Uz is "
             "reported, not a gate); case/ as written by the case stage stops on all of them",
             1e-3},
            Bounds::above(0).below(1));
  o.declare({"end_time", "pimpleFoam: simulated seconds", 10.0}, Bounds::above(0).at_most(100000));
  o.declare({"wind_dt", "pimpleFoam: seconds between exported wind frames", 1.0},
            Bounds::above(0).at_most(100000));
  o.declare({"delta_t", "pimpleFoam: first time step in seconds", 0.01},
            Bounds::above(0).at_most(100));
  o.declare({"max_courant", "pimpleFoam: largest Courant number of the adjustable time step", 5.0},
            Bounds::above(0).at_most(100));
  o.declare({"adjust_time_step", "pimpleFoam: adjust the time step to max_courant", true});
  o.declare(
      {"step_budget_s", "wall-time limit of each OpenFOAM step; the step is killed past it", 600.0},
      Bounds::above(0).at_most(1000000));
  o.declare({"attempts", "boundary pairs to try when the solve diverges", 3LL},
            Bounds::at_least(1).at_most(100));
  o.declare({"export_only", "only export an existing, finished case (see --case)", false});
  o.declare({"case",
             "with --export-only: the OpenFOAM case folder (default DIR/cfd, else DIR/case)",
             std::string(), false, false, false});
  o.declare({"cell", "export grid cell in m; 0 = the environment's cell", 0.0},
            Bounds::at_least(0).at_most(2));
}

void resolve(OptionSet& o) {
  const std::string& solver = o.get<std::string>("solver");
  if (solver != "simpleFoam" && solver != "pimpleFoam") {
    throw Error("--solver must be simpleFoam or pimpleFoam, not '" + solver + "'");
  }
  const std::string& unsteady = o.get<std::string>("unsteady");
  if (unsteady != "average" && unsteady != "stop")
    throw Error("--unsteady must be average or stop, not '" + unsteady + "'");
  const std::string& init = o.get<std::string>("initial_field");
  if (init != "uniform" && init != "potential")
    throw Error("--initial-field must be uniform or potential, not '" + init + "'");
  long long every = o.get<long long>("check_every"), window = o.get<long long>("field_window");
  if (window < every || window % every != 0)
    throw Error("--field-window must be a multiple of --check-every");
  if (o.get<long long>("average_iterations") < every)
    throw Error("--average-iterations must be at least --check-every");
  const std::string& convection = o.get<std::string>("convection");
  if (convection != "upwind" && convection != "linearUpwind") {
    throw Error("--convection must be upwind or linearUpwind, not '" + convection + "'");
  }
}

const std::map<std::string, std::string>& foam_env() {
  static const std::map<std::string, std::string> env = {
      {"WM_PROJECT_DIR", "/usr/share/openfoam"},
      {"OMPI_ALLOW_RUN_AS_ROOT", "1"},
      {"OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1"},
      {"OMPI_MCA_rmaps_base_oversubscribe", "1"}};
  return env;
}

// A typed failure: the reason goes into status.json and the error message.
struct StepFailure {
  std::string kind;  // mesh_failed, diverged, timed_out, failed
  std::string reason;
};

std::string tail(const std::string& text, size_t lines) {
  size_t at = text.size();
  for (size_t n = 0; n <= lines && at > 0; ++n) at = text.rfind('\n', at - 1);
  return at == std::string::npos ? text : text.substr(at + 1);
}

struct Runner {
  fs::path case_dir, logs;
  double budget;
  Log& log;
  Json steps = Json::array();

  // Runs one OpenFOAM step; throws a StepFailure (as an Error with the kind in front) on failure.
  std::string run(const std::string& name, std::vector<std::string> args,
                  const std::string& kind_on_fail, const std::function<void()>& poll = {}) {
    fs::path log_path = logs / (name + ".log");
    fs::remove(log_path);
    ProcessResult r = run_process(args, case_dir, log_path, budget, foam_env(), poll);
    std::string text = read_file_bytes(log_path);
    steps.push_back(
        {{"step", name}, {"seconds", r.seconds}, {"exit_code", r.exit_code}, {"signal", r.signal}});
    log.info(name + ": " + format_significant(r.seconds, 3) + " s");
    if (r.timed_out) {
      throw StepFailure{"timed_out", name + " ran past its budget of " + format_number(budget) +
                                         " s and was killed (log: " + log_path.string() + ")"};
    }
    // The banner says "Floating point exception trapping enabled"; a trapped one prints the
    // handler in its stack trace.
    bool fpe = r.signal == SIGFPE || text.find("sigFpe::sigHandler") != std::string::npos;
    bool nan =
        std::regex_search(text, std::regex("residual = -?nan|= nan|\\bnan\\b", std::regex::icase));
    if (fpe || nan) {
      throw StepFailure{"diverged", name + " diverged (" +
                                        (fpe ? "floating point exception" : "NaN in the solution") +
                                        "; log: " + log_path.string() + ")"};
    }
    if (r.exit_code != 0) {
      throw StepFailure{kind_on_fail,
                        name + " failed with exit status " + std::to_string(r.exit_code) +
                            (r.signal ? " (signal " + std::to_string(r.signal) + ")" : "") +
                            "; last lines of " + log_path.string() + ":\n" + tail(text, 8)};
    }
    return text;
  }
};

std::string latest_time(const fs::path& case_dir) {
  double best = -1;
  std::string name;
  for (const auto& entry : fs::directory_iterator(case_dir)) {
    if (!entry.is_directory()) continue;
    std::string n = entry.path().filename().string();
    char* end = nullptr;
    double t = std::strtod(n.c_str(), &end);
    if (end == n.c_str() || *end != '\0') continue;
    if (t > best) {
      best = t;
      name = n;
    }
  }
  if (name.empty() || best <= 0)
    throw Error(case_dir.string() + ": no solution time folder (the solve wrote nothing)");
  return name;
}

std::vector<std::string> time_folders(const fs::path& case_dir) {
  std::vector<std::pair<double, std::string>> times;
  for (const auto& entry : fs::directory_iterator(case_dir)) {
    if (!entry.is_directory()) continue;
    std::string n = entry.path().filename().string();
    char* end = nullptr;
    double t = std::strtod(n.c_str(), &end);
    if (end == n.c_str() || *end != '\0' || t <= 0) continue;
    times.push_back({t, n});
  }
  std::sort(times.begin(), times.end());
  std::vector<std::string> out;
  for (auto& t : times) out.push_back(t.second);
  return out;
}

double patch_flow(const std::string& text, const std::string& patch) {
  std::smatch m;
  std::regex re("sum\\(" + patch + "\\) of phi = ([-+0-9.eE]+)");
  double value = 0;
  bool found = false;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
       ++it) {
    value = std::stod((*it)[1].str());
    found = true;
  }
  if (!found) throw Error("postProcess printed no flow rate for patch " + patch);
  return value;
}

struct Residuals {
  int iterations = 0;
  double last_max = 0;
};

Residuals parse_residuals(const std::string& text) {
  Residuals r;
  std::regex time_re("\nTime = ([0-9.eE+-]+)");
  for (auto it = std::sregex_iterator(text.begin(), text.end(), time_re);
       it != std::sregex_iterator(); ++it)
    ++r.iterations;
  std::regex res_re("Initial residual = ([-+0-9.eE]+|nan)");
  // The largest initial residual of the last iteration.
  size_t last = text.rfind("\nTime = ");
  std::string tail_text = last == std::string::npos ? text : text.substr(last);
  for (auto it = std::sregex_iterator(tail_text.begin(), tail_text.end(), res_re);
       it != std::sregex_iterator(); ++it) {
    r.last_max = std::max(r.last_max, std::stod((*it)[1].str()));
  }
  return r;
}

Grid3 export_grid(const fs::path& dir, const OptionSet& o, OccupancyGrid& plan, double& height) {
  Json envgen = stage_record(dir, "envgen");
  if (envgen.is_null())
    throw Error((dir / kEnvFileName).string() + ": no envgen record (grid and height)");
  const Json& grid = envgen["result"]["grid"];
  double cell = grid["cell"].get<double>();
  height = grid["height_m"].get<double>();
  plan = read_occupancy_png(dir / "occupancy.png");
  double export_cell = o.get<double>("cell") > 0 ? o.get<double>("cell") : cell;
  Grid3 g;
  g.cell = export_cell;
  g.nx = int(std::lround(plan.width * cell / export_cell));
  g.ny = int(std::lround(plan.height * cell / export_cell));
  g.nz = std::max(1, int(std::lround(height / export_cell)));
  return g;
}

// Extruded occupancy on the export grid, with the free cells along the outlet surface marked.
std::vector<uint8_t> export_occupancy(const Grid3& g, const OccupancyGrid& plan, double plan_cell,
                                      const Json& outlet) {
  std::vector<uint8_t> occ(g.cells(), kCellSolid);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        int pi = std::min(plan.width - 1, int((i + 0.5) * g.cell / plan_cell));
        int pj = std::min(plan.height - 1, int((j + 0.5) * g.cell / plan_cell));
        if (plan.is_free(pi, pj)) occ[g.index(i, j, k)] = kCellFree;
      }
  if (outlet.is_object()) {
    double x0 = outlet["from"][0], y0 = outlet["from"][1], x1 = outlet["to"][0],
           y1 = outlet["to"][1];
    double nx = outlet["outward_normal"][0], ny = outlet["outward_normal"][1];
    double length = std::hypot(x1 - x0, y1 - y0);
    int samples = std::max(1, int(std::ceil(length / (0.5 * g.cell))));
    for (int s = 0; s < samples; ++s) {
      double t = (s + 0.5) / samples;
      // Just inside the surface: half a cell against its outward normal.
      double x = x0 + t * (x1 - x0) - 0.5 * g.cell * nx, y = y0 + t * (y1 - y0) - 0.5 * g.cell * ny;
      int i = int(std::floor(x / g.cell)), j = int(std::floor(y / g.cell));
      if (i < 0 || j < 0 || i >= g.nx || j >= g.ny) continue;
      for (int k = 0; k < g.nz; ++k) {
        if (occ[g.index(i, j, k)] == kCellFree) occ[g.index(i, j, k)] = kCellOutlet;
      }
    }
  }
  return occ;
}

Json find_wall(const fs::path& dir, const std::string& name) {
  Json stl = stage_record(dir, "stl");
  if (stl.is_null()) return nullptr;
  for (const Json& w : stl["result"]["walls"]) {
    if (w["name"] == name) return w;
  }
  return nullptr;
}

// The export grid, its occupancy (outlet cells marked) and the provenance of wind.h5.
FieldMetadata wind_metadata(const fs::path& dir, const OptionSet& o, const Json& boundaries) {
  OccupancyGrid plan;
  double height = 0;
  Grid3 g = export_grid(dir, o, plan, height);
  double plan_cell = stage_record(dir, "envgen")["result"]["grid"]["cell"].get<double>();
  std::string outlet = boundaries.value("outlet", "");
  FieldMetadata meta;
  meta.kind = FieldKind::kWind;
  meta.grid = g;
  meta.occupancy = export_occupancy(g, plan, plan_cell, find_wall(dir, outlet));
  Json env = read_json_file(dir / kEnvFileName);
  meta.provenance = {
      {"environment", env.value("stages", Json::object())},
      {"boundaries", boundaries},
      {"solve", o.to_json()},
      {"solver",
       {{"name", "OpenFOAM"}, {"version", "v1912"}, {"application", o.get<std::string>("solver")}}},
      {"tool", {{"name", "autogdm"}, {"version", kAutogdmVersion}}}};
  return meta;
}

struct WindFrame {
  double time = 0;
  std::vector<float> values;
};

// The largest speed in the frames (NaN when any component is not finite).
double largest_speed(const std::vector<WindFrame>& frames) {
  double max_speed = 0;
  for (const WindFrame& f : frames) {
    for (size_t c = 0; 3 * c + 2 < f.values.size(); ++c) {
      double speed = std::hypot(double(f.values[3 * c]), double(f.values[3 * c + 1]),
                                double(f.values[3 * c + 2]));
      if (!std::isfinite(speed)) return std::nan("");
      max_speed = std::max(max_speed, speed);
    }
  }
  return max_speed;
}

// Writes wind.h5 (and wind.xdmf) from frames on the export grid; the old file is replaced only
// when the new one is complete (FieldWriter writes a temporary file and renames it).
Json write_wind(const fs::path& dir, const FieldMetadata& meta,
                const std::vector<WindFrame>& frames, double max_speed, size_t cfd_cells,
                Log& log) {
  const Grid3& g = meta.grid;
  FieldWriter writer(dir / "wind.h5", meta);
  for (const WindFrame& f : frames) writer.append_frame(f.time, f.values);
  writer.finish();
  log.info("wind.h5: " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " x " +
           std::to_string(g.nz) + " cells of " + format_number(g.cell) + " m from " +
           std::to_string(cfd_cells) + " CFD cells, " + std::to_string(frames.size()) +
           " frame(s), largest speed " + format_significant(max_speed, 3) + " m/s");
  return {{"cfd_cells", cfd_cells}, {"frames", frames.size()}, {"max_speed", max_speed}};
}

// Cell centres and volumes of a case's mesh, from postProcess at `time`.
struct CellGeometry {
  std::vector<std::array<double, 3>> centres;
  std::vector<double> volumes;
};

CellGeometry cell_geometry(const fs::path& case_dir, const std::string& time, Runner& runner) {
  runner.run("cellGeometry",
             {"postProcess", "-funcs", "(writeCellCentres writeCellVolumes)", "-time", time},
             "failed");
  CellGeometry geo;
  geo.centres = read_foam_vectors(case_dir / time / "C");
  geo.volumes = read_foam_scalars(case_dir / time / "V", geo.centres.size());
  return geo;
}

std::vector<std::array<double, 3>> read_velocity(const fs::path& file, size_t cells) {
  auto velocity = read_foam_vectors(file, cells);
  if (velocity.size() != cells) {
    throw Error(file.string() + ": " + std::to_string(velocity.size()) + " values for " +
                std::to_string(cells) + " cells");
  }
  return velocity;
}

// The export-grid frames of the given time folders, stamped with their times (`at_zero`: 0).
std::vector<WindFrame> frames_at(const fs::path& case_dir, const std::vector<std::string>& times,
                                 const FieldMetadata& meta, const CellGeometry& geo, bool at_zero) {
  std::vector<WindFrame> frames;
  for (const std::string& t : times) {
    auto velocity = read_velocity(case_dir / t / "U", geo.centres.size());
    frames.push_back(
        {at_zero ? 0.0 : std::stod(t),
         resample_to_grid(meta.grid, meta.occupancy, geo.centres, geo.volumes, velocity)});
  }
  return frames;
}

// Export of a finished case (the user's own, or a pimpleFoam run): every time folder of a
// transient solve, the last one of a steady one.
Json export_case(const fs::path& dir, const fs::path& case_dir, const OptionSet& o, Runner& runner,
                 const Json& boundaries, Log& log) {
  FieldMetadata meta = wind_metadata(dir, o, boundaries);
  std::vector<std::string> times = time_folders(case_dir);
  if (o.get<std::string>("solver") == "simpleFoam" || o.get<bool>("export_only"))
    times = {latest_time(case_dir)};
  if (times.empty()) throw Error(case_dir.string() + ": no solution time folder to export");
  CellGeometry geo = cell_geometry(case_dir, times.back(), runner);
  std::vector<WindFrame> frames = frames_at(case_dir, times, meta, geo, times.size() == 1);
  return write_wind(dir, meta, frames, largest_speed(frames), geo.centres.size(), log);
}

// Watches a running simpleFoam: reads each U it writes (decomposed or not), resamples it on the
// export grid and feeds the convergence monitor; asks the solver to stop once the monitor is
// satisfied.
struct SolveWatch {
  fs::path case_dir, log_path;
  const FieldMetadata& meta;
  const CellGeometry& geo;
  int processors = 1;
  std::vector<std::vector<long long>> addressing;  // per processor: local cell -> global cell
  ConvergenceMonitor& monitor;
  ResidualLog residuals;
  std::string log_text;  // the solver's log so far, read by appending
  int last_read = 0;
  bool stop_requested = false;

  std::vector<std::array<double, 3>> velocity_at(const std::string& time) const {
    size_t cells = geo.centres.size();
    if (processors <= 1) return read_velocity(case_dir / time / "U", cells);
    std::vector<std::array<double, 3>> global(cells);
    for (int p = 0; p < processors; ++p) {
      const auto& map = addressing[size_t(p)];
      auto local =
          read_velocity(case_dir / ("processor" + std::to_string(p)) / time / "U", map.size());
      for (size_t c = 0; c < map.size(); ++c) {
        if (size_t(map[c]) >= cells)
          throw Error("cellProcAddressing of processor" + std::to_string(p) + " names cell " +
                      std::to_string(map[c]) + " of " + std::to_string(cells));
        global[size_t(map[c])] = local[c];
      }
    }
    return global;
  }

  void scan(bool finished) {
    std::ifstream in(log_path, std::ios::binary);
    if (in) {
      in.seekg(std::streamoff(log_text.size()));
      log_text.append(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
    }
    residuals.update(log_text, finished);
    fs::path times_dir = processors > 1 ? case_dir / "processor0" : case_dir;
    if (!fs::exists(times_dir)) return;
    std::vector<int> ready;
    for (const std::string& t : time_folders(times_dir)) {
      char* end = nullptr;
      long v = std::strtol(t.c_str(), &end, 10);
      if (*end != '\0' || v <= last_read || v > residuals.last_complete()) continue;
      ready.push_back(int(v));
    }
    std::sort(ready.begin(), ready.end());
    for (int t : ready) {
      std::vector<std::array<double, 3>> velocity;
      try {
        velocity = velocity_at(std::to_string(t));
      } catch (const Error&) {
        if (!finished) continue;  // purged before it was read, or half there: the next one
        throw;
      }
      last_read = t;
      bool stop = monitor.add(
          t, resample_to_grid(meta.grid, meta.occupancy, geo.centres, geo.volumes, velocity),
          residuals.at(t));
      if (stop && !stop_requested && !finished) {
        write_file_atomic(case_dir / "autogdm.stop", "stop requested by autogdm solve\n");
        stop_requested = true;
      }
    }
  }
};

ConvergenceSettings convergence_settings(const OptionSet& o) {
  ConvergenceSettings c;
  c.check_every = int(o.get<long long>("check_every"));
  c.window = int(o.get<long long>("field_window"));
  c.field_tolerance = o.get<double>("field_tolerance");
  c.residual = o.get<double>("residual");
  c.max_iterations = int(o.get<long long>("iterations"));
  c.unsteady_after = int(o.get<long long>("unsteady_after"));
  c.average_iterations = int(o.get<long long>("average_iterations"));
  c.average_unsteady = o.get<std::string>("unsteady") == "average";
  return c;
}

int processors(const OptionSet& o) {
  long long np = o.get<long long>("np");
  if (np > 0) return int(np);
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  fs::path logs = dir / "logs";
  Json status = {{"attempts", Json::array()}};
  auto write_status = [&](const std::string& outcome) {
    status["outcome"] = outcome;
    write_json_file(dir / "status.json", status);
  };
  double budget = o.get<double>("step_budget_s");
  fs::path case_dir =
      o.get<std::string>("case").empty() ? dir / "case" : fs::path(o.get<std::string>("case"));
  // A solve works in cfd.new/ and replaces cfd/ and wind.h5 only when it has succeeded, so a
  // failure or Ctrl-C keeps the previous complete flow; leftovers of a killed run go first.
  fs::remove_all(dir / "cfd.new");
  fs::remove_all(dir / "cfd.old");

  if (o.get<bool>("export_only")) {
    // By default the solve stage's own finished copy, else case/.
    if (o.get<std::string>("case").empty() && fs::exists(dir / "cfd")) case_dir = dir / "cfd";
    Runner runner{case_dir, logs, budget, log};
    Json boundaries = fs::exists(dir / "boundaries.json") ? read_json_file(dir / "boundaries.json")
                                                          : Json::object();
    Json result = export_case(dir, case_dir, o, runner, boundaries, log);
    status["attempts"].push_back({{"outcome", "exported"}, {"steps", runner.steps}});
    write_status("exported");
    return result;
  }

  Json case_record = stage_record(dir, "case");
  if (case_record.is_null())
    throw Error((dir / kEnvFileName).string() + ": no case record; run autogdm case first");
  OptionSet case_options("case");
  case_stage().declare(case_options);
  case_options.set("dir", dir.string(), OptionSource::kCommandLine);
  case_options.apply_record(case_record);
  long long attempts = o.get<long long>("attempts");
  bool steady = o.get<std::string>("solver") == "simpleFoam";
  int np = processors(o);
  std::string last_reason;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    // The solve works on its own copy, cfd/, so case/ stays as the case stage wrote it (and as a
    // user may have edited it); a retry writes the copy for another boundary pair.
    CaseChoice choice = choose_case(dir, case_options, attempt);
    FoamCaseSpec& spec = choice.spec;
    fs::path work = dir / "cfd.new";
    spec.case_dir = work;
    spec.solver = o.get<std::string>("solver");
    spec.convection = o.get<std::string>("convection");
    spec.iterations = int(o.get<long long>("iterations"));
    spec.residual = o.get<double>("residual");
    spec.end_time = o.get<double>("end_time");
    spec.write_interval = o.get<double>("wind_dt");
    spec.delta_t = o.get<double>("delta_t");
    spec.max_courant = o.get<bool>("adjust_time_step") ? o.get<double>("max_courant") : 1e9;
    spec.processors = np;
    spec.monitor_every = steady ? int(o.get<long long>("check_every")) : 0;
    spec.relax_u = o.get<double>("relax_u");
    spec.relax_turbulence = o.get<double>("relax_turbulence");
    spec.p_rel_tol = o.get<double>("p_rel_tol");
    bool potential = o.get<std::string>("initial_field") == "potential";
    spec.potential_init = potential;
    fs::remove_all(work);
    if (attempt == 0) {
      fs::copy(case_dir, work, fs::copy_options::recursive);
      write_solver_dictionaries(spec);
    } else {
      write_openfoam_case(spec);
    }
    if (!o.get<bool>("adjust_time_step")) {
      std::string control = read_file_bytes(work / "system" / "controlDict");
      control =
          std::regex_replace(control, std::regex("adjustTimeStep  yes;"), "adjustTimeStep  no;");
      write_file_atomic(work / "system" / "controlDict", control);
    }
    Json record = {{"attempt", attempt + 1},
                   {"inlet", spec.inlet},
                   {"outlet", spec.outlet},
                   {"inlet_speed", spec.inlet_speed},
                   {"processors", np}};
    log.info("attempt " + std::to_string(attempt + 1) + " of " + std::to_string(attempts) +
             ": inlet " + spec.inlet + ", outlet " + spec.outlet + ", " + std::to_string(np) +
             " process(es)");
    Runner runner{work, logs, budget, log};
    try {
      runner.run("blockMesh", {"blockMesh"}, "mesh_failed");
      runner.run("surfaceFeatureExtract", {"surfaceFeatureExtract"}, "mesh_failed");
      runner.run("snappyHexMesh", {"snappyHexMesh", "-overwrite"}, "mesh_failed");
      std::string check = runner.run("checkMesh", {"checkMesh"}, "mesh_failed");
      if (check.find("Mesh OK.") == std::string::npos) {
        throw StepFailure{"mesh_failed", "checkMesh did not report the mesh OK (log: " +
                                             (logs / "checkMesh.log").string() + ")"};
      }
      std::smatch cells;
      std::regex_search(check, cells, std::regex("cells:\\s+([0-9]+)"));
      record["cfd_cells"] = cells.size() > 1 ? std::stoll(cells[1].str()) : 0;
      FieldMetadata meta = wind_metadata(dir, o, choice.boundaries);
      // The mesh's cell centres and volumes, once, for the watcher and the export; moved out of
      // 0/ so that the solver and decomposePar do not carry them.
      CellGeometry geo = cell_geometry(work, "0", runner);
      for (const char* f : {"C", "Cx", "Cy", "Cz", "V"}) fs::remove(work / "0" / f);
      if (potential) runner.run("potentialFoam", {"potentialFoam"}, "failed");
      std::vector<std::vector<long long>> addressing;
      if (np > 1) {
        runner.run("decomposePar", {"decomposePar", "-force"}, "failed");
        for (int p = 0; p < np; ++p) {
          addressing.push_back(read_foam_labels(work / ("processor" + std::to_string(p)) /
                                                "constant" / "polyMesh" / "cellProcAddressing"));
        }
      }
      std::vector<std::string> solver_args = {spec.solver};
      if (np > 1) {
        solver_args = {"mpirun", "-np", std::to_string(np), spec.solver, "-parallel"};
      }
      std::vector<uint8_t> free_mask(meta.grid.cells());
      for (size_t c = 0; c < free_mask.size(); ++c) free_mask[c] = meta.occupancy[c] != kCellSolid;
      ConvergenceMonitor monitor(convergence_settings(o), std::move(free_mask));
      SolveWatch watch{
          work, logs / (spec.solver + ".log"), meta, geo, np, addressing, monitor, {}, {}, 0,
          false};
      std::function<void()> poll;
      if (steady) poll = [&] { watch.scan(false); };
      std::string solver_log = runner.run(spec.solver, solver_args, "failed", poll);
      Residuals residuals = parse_residuals(solver_log);
      record["iterations"] = residuals.iterations;
      record["final_residual"] = residuals.last_max;
      if (residuals.last_max > 1e2) {
        throw StepFailure{"diverged", spec.solver + " diverged: residuals grew to " +
                                          format_significant(residuals.last_max, 3)};
      }
      std::string state = "transient";
      if (steady) {
        watch.scan(true);
        monitor.finish();
        state = monitor.state();
        Json convergence = monitor.to_json();
        record["convergence"] = convergence;
        record["converged"] = state == "converged";
        plot_convergence(dir / "convergence.png", convergence);
      }
      if (np > 1) {
        runner.run("reconstructPar", {"reconstructPar", steady ? "-latestTime" : "-newTimes"},
                   "failed");
      }
      std::string last = latest_time(work);
      std::string flows = runner.run(
          "flowRates",
          {"postProcess", "-funcs",
           "(flowRatePatch(name=" + spec.inlet + ") flowRatePatch(name=" + spec.outlet + "))",
           "-time", last},
          "failed");
      double q_in = patch_flow(flows, spec.inlet), q_out = patch_flow(flows, spec.outlet);
      double area = choice.boundaries["inlet_area_m2"].get<double>();
      record["inlet_flow_m3_per_s"] = q_in;
      record["outlet_flow_m3_per_s"] = q_out;
      record["mean_inlet_normal_speed"] = area > 0 ? -q_in / area : 0;
      std::vector<WindFrame> frames = steady
                                          ? std::vector<WindFrame>{{0.0, monitor.result()}}
                                          : frames_at(work, time_folders(work), meta, geo, false);
      double max_speed = largest_speed(frames);
      if (!std::isfinite(max_speed) || max_speed > 20 * spec.inlet_speed) {
        throw StepFailure{"diverged", "the exported flow reaches " +
                                          format_significant(max_speed, 3) +
                                          " m/s, far above the inlet speed " +
                                          format_number(spec.inlet_speed) + " m/s"};
      }
      Json exported = write_wind(dir, meta, frames, max_speed, geo.centres.size(), log);
      // The finished case replaces the previous one: renames, so a crash in between leaves
      // cfd.old/ (removed by the next run), never a half case in cfd/.
      if (fs::exists(dir / "cfd")) fs::rename(dir / "cfd", dir / "cfd.old");
      fs::rename(work, dir / "cfd");
      fs::remove_all(dir / "cfd.old");
      record["outcome"] = state;
      record["steps"] = runner.steps;
      record["export"] = exported;
      status["attempts"].push_back(record);
      write_status(state);
      std::string verdict =
          state == "converged" ? " (converged)"
          : state == "unsteady"
              ? " (unsteady: " + record["convergence"]["unsteady"]["action"].get<std::string>() +
                    ")"
          : state == "capped" ? " (capped: stopped at --iterations unconverged)"
                              : "";
      std::string message = "flow in " + format_significant(-q_in, 4) + " m^3/s, out " +
                            format_significant(q_out, 4) + " m^3/s; mean inlet speed " +
                            format_significant(record["mean_inlet_normal_speed"].get<double>(), 4) +
                            " m/s; " + std::to_string(residuals.iterations) + " iterations" +
                            verdict;
      if (state == "capped") {
        log.warn(message);
      } else {
        log.info(message);
      }
      Json result = record;
      result.erase("steps");
      if (result.contains("convergence")) {
        result["convergence"].erase("history");
        result["convergence"].erase("settings");
      }
      return result;
    } catch (const StepFailure& failure) {
      record["outcome"] = failure.kind;
      record["reason"] = failure.reason;
      record["steps"] = runner.steps;
      status["attempts"].push_back(record);
      write_status(failure.kind);
      last_reason = failure.kind + ": " + failure.reason;
      log.warn("attempt " + std::to_string(attempt + 1) + " " + failure.kind + ": " +
               failure.reason);
      if (failure.kind != "diverged")
        break;  // another boundary pair fixes divergence, not a broken mesh
    }
  }
  throw Error("solve failed (" + (dir / "status.json").string() + "): " + last_reason);
}

}  // namespace

const Stage& solve_stage() {
  static const Stage stage{
      "solve",
      "autogdm solve: mesh and solve the OpenFOAM case, export the flow to wind.h5",
      "dir",
      declare,
      resolve,
      [](const OptionSet& o) {
        if (o.get<bool>("export_only")) return std::vector<fs::path>{};
        return std::vector<fs::path>{"case/system/snappyHexMeshDict", "case/system/controlDict",
                                     "case/0/U", "boundaries.json"};
      },
      {"wind.h5", "wind.xdmf", "status.json"},
      run};
  return stage;
}

}  // namespace autogdm

#include "solve_stage.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <sstream>
#include <thread>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/formats/solid_boxes.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/option_binding.hpp"
#include "autogdm/pipeline/version.hpp"
#include "convergence.hpp"
#include "openfoam_backend.hpp"

namespace autogdm {
namespace fs = std::filesystem;

namespace {

// The CFD cells' tent-weighted values at the grid cell centres (Resample::linear): sums of w u
// into sum, of w into weight.
void add_linear(const Grid3& g, const std::vector<uint8_t>& occupancy,
                const std::vector<std::array<double, 3>>& centres,
                const std::vector<double>& volumes,
                const std::vector<std::array<double, 3>>& velocity, std::vector<double>& sum,
                std::vector<double>& weight) {
  const SolidBoxes solids(g, occupancy);
  const int count[3] = {g.nx, g.ny, g.nz};
  std::vector<double> wx, wy, wz;
  for (size_t c = 0; c < centres.size(); ++c) {
    const std::array<double, 3>& p = centres[c];
    double h = volumes.empty() ? g.cell : std::cbrt(volumes[c]);
    if (!(h > 0)) continue;
    int home[3], lo[3], hi[3];
    bool inside = true;
    for (int a = 0; a < 3; ++a) {
      double v = (p[size_t(a)] - g.origin[size_t(a)]) / g.cell;
      home[a] = int(std::floor(v));
      inside = inside && home[a] >= 0 && home[a] < count[a];
      lo[a] = std::max(0, int(std::floor(v - h / g.cell - 0.5)) + 1);
      hi[a] = std::min(count[a] - 1, int(std::ceil(v + h / g.cell - 0.5)) - 1);
    }
    if (!inside || occupancy[g.index(home[0], home[1], home[2])] == kCellSolid) continue;
    // Only near a wall does each grid cell need its own check that no solid cell lies between.
    int box_lo[3], box_hi[3];
    for (int a = 0; a < 3; ++a) {
      box_lo[a] = std::min(lo[a], home[a]);
      box_hi[a] = std::max(hi[a], home[a]);
    }
    bool near_wall = solids.any(box_lo[0], box_hi[0], box_lo[1], box_hi[1], box_lo[2], box_hi[2]);
    auto tent = [&](int a, std::vector<double>& w) {
      w.assign(size_t(std::max(0, hi[a] - lo[a] + 1)), 0.0);
      for (int i = lo[a]; i <= hi[a]; ++i) {
        double q = g.origin[size_t(a)] + (i + 0.5) * g.cell;
        w[size_t(i - lo[a])] = std::max(0.0, 1.0 - std::abs(q - p[size_t(a)]) / h);
      }
    };
    tent(0, wx);
    tent(1, wy);
    tent(2, wz);
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j)
        for (int i = lo[0]; i <= hi[0]; ++i) {
          double w = wx[size_t(i - lo[0])] * wy[size_t(j - lo[1])] * wz[size_t(k - lo[2])];
          if (w <= 0) continue;
          size_t cell = g.index(i, j, k);
          if (occupancy[cell] == kCellSolid) continue;
          if (near_wall) {
            if (solids.any(std::min(i, home[0]), std::max(i, home[0]), std::min(j, home[1]),
                           std::max(j, home[1]), std::min(k, home[2]), std::max(k, home[2])))
              continue;
          }
          weight[cell] += w;
          for (int a = 0; a < 3; ++a) sum[3 * cell + size_t(a)] += w * velocity[c][size_t(a)];
        }
  }
}

}  // namespace

std::vector<float> resample_to_grid(const Grid3& g, const std::vector<uint8_t>& occupancy,
                                    const std::vector<std::array<double, 3>>& centres,
                                    const std::vector<double>& volumes,
                                    const std::vector<std::array<double, 3>>& velocity,
                                    Resample method) {
  // The free grid cell holding CFD centre c, or -1 (outside the grid, or in a solid cell).
  auto holding = [&](size_t c) -> long {
    int i = int(std::floor((centres[c][0] - g.origin[0]) / g.cell));
    int j = int(std::floor((centres[c][1] - g.origin[1]) / g.cell));
    int k = int(std::floor((centres[c][2] - g.origin[2]) / g.cell));
    if (i < 0 || j < 0 || k < 0 || i >= g.nx || j >= g.ny || k >= g.nz) return -1;
    size_t cell = g.index(i, j, k);
    return occupancy[cell] == kCellSolid ? -1 : long(cell);
  };
  if (method == Resample::gaden) {
    std::vector<float> out(g.cells() * 3, 0.0f);
    for (size_t c = 0; c < centres.size(); ++c) {
      long cell = holding(c);
      if (cell < 0) continue;
      for (int a = 0; a < 3; ++a) out[3 * size_t(cell) + size_t(a)] = float(velocity[c][size_t(a)]);
    }
    return out;
  }
  std::vector<double> sum(g.cells() * 3, 0.0), weight(g.cells(), 0.0);
  for (size_t c = 0; c < centres.size(); ++c) {
    long found = holding(c);
    if (found < 0) continue;
    size_t cell = size_t(found);
    double w = volumes.empty() ? 1.0 : volumes[c];
    weight[cell] += w;
    for (int a = 0; a < 3; ++a) sum[3 * cell + a] += w * velocity[c][size_t(a)];
  }
  if (method == Resample::linear) {
    // Where the tents reach, their values; elsewhere (a grid cell no tent reaches but holding a
    // CFD centre, as between odd snapped cells) the binned value.
    std::vector<double> tent_sum(g.cells() * 3, 0.0), tent_weight(g.cells(), 0.0);
    add_linear(g, occupancy, centres, volumes, velocity, tent_sum, tent_weight);
    for (size_t c = 0; c < g.cells(); ++c) {
      if (tent_weight[c] > 0) {
        weight[c] = tent_weight[c];
        for (size_t a = 0; a < 3; ++a) sum[3 * c + a] = tent_sum[3 * c + a];
      }
    }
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

// Every option of the stage, typed (bound in bind()).
struct SolveSettings {
  std::string dir{};
  long long np{};
  std::string solver{};
  long long iterations{};
  long long check_every{};
  long long field_window{};
  double field_tolerance{};
  long long unsteady_after{};
  std::string unsteady{};
  long long average_iterations{};
  std::string initial_field{};
  double relax_u{};
  double relax_turbulence{};
  double p_rel_tol{};
  std::string convection{};
  double residual{};
  double end_time{};
  double wind_dt{};
  double spin_up{};
  double delta_t{};
  double max_courant{};
  bool adjust_time_step{};
  double step_budget_s{};
  long long attempts{};
  bool export_only{};
  std::string case_path{};  // --case
  double cell{};
  std::string resample{};
};

void bind(OptionBinding<SolveSettings>& b) {
  b.add({"dir", "environment folder holding case/", std::string(), true, true, false},
        &SolveSettings::dir);
  b.add(
      {"np", "processes (decomposePar + mpirun -np N + reconstructPar when > 1); 0 = one per core",
       0LL},
      &SolveSettings::np, Bounds::at_least(0).at_most(1024));
  b.add({"solver", "simpleFoam (steady, default) or pimpleFoam (time-resolved)",
         std::string("simpleFoam")},
        &SolveSettings::solver);
  b.add({"iterations", "simpleFoam: most iterations (then recorded capped)", 1000LL},
        &SolveSettings::iterations, Bounds::at_least(1).at_most(1000000));
  b.add({"check_every", "simpleFoam: iterations between convergence checks (U written)", 25LL},
        &SolveSettings::check_every, Bounds::at_least(1).at_most(100000));
  b.add(
      {"field_window", "simpleFoam: the field change is measured over this many iterations", 50LL},
      &SolveSettings::field_window, Bounds::at_least(1).at_most(100000));
  b.add({"field_tolerance",
         "simpleFoam: converged when the exported wind is within this relative RMS change of "
         "every field of the last --field-window iterations and the gated residuals (p, Ux, "
         "Uy, k, epsilon) are below --residual",
         0.005},
        &SolveSettings::field_tolerance, Bounds::above(0).below(1));
  b.add({"unsteady_after",
         "simpleFoam: from this iteration on, a field change that stops shrinking (above 0.85 x "
         "its value --field-window iterations before, two checks in a row) marks the flow "
         "unsteady",
         100LL},
        &SolveSettings::unsteady_after, Bounds::at_least(0).at_most(1000000));
  b.add({"unsteady",
         "simpleFoam, unsteady flow: average (the mean field over "
         "--average-iterations) or stop (keep the last field)",
         std::string("average")},
        &SolveSettings::unsteady);
  b.add({"average_iterations", "simpleFoam: iterations averaged for an unsteady flow", 100LL},
        &SolveSettings::average_iterations, Bounds::at_least(1).at_most(1000000));
  b.add({"initial_field", "simpleFoam: uniform (the case's 0/) or potential (potentialFoam)",
         std::string("uniform")},
        &SolveSettings::initial_field);
  b.add({"relax_u", "simpleFoam (SIMPLEC): under-relaxation of U", 0.9}, &SolveSettings::relax_u,
        Bounds::above(0).at_most(1));
  b.add({"relax_turbulence", "simpleFoam (SIMPLEC): under-relaxation of k and epsilon", 0.7},
        &SolveSettings::relax_turbulence, Bounds::above(0).at_most(1));
  b.add({"p_rel_tol", "relative tolerance of the GAMG pressure solve per iteration", 0.2},
        &SolveSettings::p_rel_tol, Bounds::at_least(0).below(1));
  b.add({"convection",
         "momentum convection scheme: upwind (first order; converges in these room flows) or "
         "linearUpwind (second order; often stalls above 1e-3 at the default mesh)",
         std::string("upwind")},
        &SolveSettings::convection);
  b.add({"residual",
         "simpleFoam: gate for the initial residuals of p, Ux, Uy, k and epsilon (Uz is "
         "reported, not a gate); case/ as written by the case stage stops on all of them",
         1e-3},
        &SolveSettings::residual, Bounds::above(0).below(1));
  b.add({"end_time", "pimpleFoam: simulated seconds", 10.0}, &SolveSettings::end_time,
        Bounds::above(0).at_most(100000));
  b.add({"wind_dt", "pimpleFoam: seconds between exported wind frames", 1.0},
        &SolveSettings::wind_dt, Bounds::above(0).at_most(100000));
  b.add({"spin_up",
         "pimpleFoam: seconds of flow before the first exported frame (the frames from then to "
         "--end-time, every --wind-dt, are the transient wind disperse plays)",
         0.0},
        &SolveSettings::spin_up, Bounds::at_least(0).at_most(100000));
  b.add({"delta_t", "pimpleFoam: first time step in seconds", 0.01}, &SolveSettings::delta_t,
        Bounds::above(0).at_most(100));
  b.add({"max_courant", "pimpleFoam: largest Courant number of the adjustable time step", 5.0},
        &SolveSettings::max_courant, Bounds::above(0).at_most(100));
  b.add({"adjust_time_step", "pimpleFoam: adjust the time step to max_courant", true},
        &SolveSettings::adjust_time_step);
  b.add(
      {"step_budget_s", "wall-time limit of each OpenFOAM step; the step is killed past it", 600.0},
      &SolveSettings::step_budget_s, Bounds::above(0).at_most(1000000));
  b.add({"attempts", "boundary pairs to try when the solve diverges", 3LL},
        &SolveSettings::attempts, Bounds::at_least(1).at_most(100));
  b.add({"export_only", "only export an existing, finished case (see --case)", false},
        &SolveSettings::export_only);
  b.add({"case", "with --export-only: the OpenFOAM case folder (default DIR/cfd, else DIR/case)",
         std::string(), false, false, false},
        &SolveSettings::case_path);
  b.add({"cell", "export grid cell in m; 0 = the environment's cell", 0.0}, &SolveSettings::cell,
        Bounds::at_least(0).at_most(2));
  b.add_choice({"resample",
                "how CFD cells become wind.h5's values: linear (interpolated between cell "
                "centres, a tent the size of each CFD cell) or binned (each grid cell averages "
                "the CFD centres inside it, the rest copy the nearest: the export before "
                "2026-12-22) or gaden (GADEN's preprocessing: each CFD centre to the cell "
                "holding it, cells without one left still: AutoGDM's winds); docs/solve.md",
                std::string("linear")},
               &SolveSettings::resample, {"linear", "binned", "gaden"});
}

void declare(OptionSet& o) {
  OptionBinding<SolveSettings>::declare(o, bind);
}

void resolve(OptionSet& o) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  const std::string& solver = args.solver;
  if (solver != "simpleFoam" && solver != "pimpleFoam") {
    throw Error("--solver must be simpleFoam or pimpleFoam, not '" + solver + "'");
  }
  const std::string& unsteady = args.unsteady;
  if (unsteady != "average" && unsteady != "stop")
    throw Error("--unsteady must be average or stop, not '" + unsteady + "'");
  const std::string& init = args.initial_field;
  if (init != "uniform" && init != "potential")
    throw Error("--initial-field must be uniform or potential, not '" + init + "'");
  long long every = args.check_every, window = args.field_window;
  if (window < every || window % every != 0)
    throw Error("--field-window must be a multiple of --check-every");
  if (args.average_iterations < every)
    throw Error("--average-iterations must be at least --check-every");
  const std::string& convection = args.convection;
  if (convection != "upwind" && convection != "linearUpwind") {
    throw Error("--convection must be upwind or linearUpwind, not '" + convection + "'");
  }
  // What OpenFOAM cannot take is refused before anything meshes (issue 35 item 6).
  if (std::string why = openfoam_path_problem(args.dir); !why.empty())
    throw Error("the environment folder " + why);
  if (!args.case_path.empty())
    if (std::string why = openfoam_path_problem(args.case_path); !why.empty())
      throw Error("--case " + why);
  if (solver == "pimpleFoam" && !args.export_only && args.spin_up >= args.end_time)
    throw Error("--spin-up " + format_number(args.spin_up) + " s is not before --end-time " +
                format_number(args.end_time) + " s: no wind frame would be left to export");
  if (solver == "pimpleFoam" && !args.export_only && args.wind_dt > args.end_time)
    throw Error("--wind-dt " + format_number(args.wind_dt) + " s is longer than --end-time " +
                format_number(args.end_time) +
                " s: pimpleFoam would write no wind frame to export; give a --wind-dt of at most "
                "the end time");
}

// The export grid's cells and the frames held in memory before wind.h5 is written must fit a
// stated budget; checked before anything meshes, so --cell 0.0001 is refused with the estimate
// instead of failing on an allocation.
constexpr double kMaxExportCells = 2e8;
constexpr double kMaxExportBytes = 8.0 * 1024 * 1024 * 1024;

void check_export_budget(const fs::path& dir, const OptionSet& o) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  std::optional<EnvironmentGrid> owned = EnvironmentRecord::read(dir).grid();
  if (!owned) return;  // the stage says what is missing
  double cell = args.cell > 0 ? args.cell : owned->cell;
  double nx = std::round(owned->width * owned->cell / cell);
  double ny = std::round(owned->height * owned->cell / cell);
  double nz = std::max(1.0, std::round(owned->height_m / cell));
  double cells = nx * ny * nz;
  double frames = 1;
  if (args.solver == "pimpleFoam") frames = std::floor(args.end_time / args.wind_dt + 1e-9) + 1;
  double bytes = cells * frames * 3 * sizeof(float);
  std::string grid = format_significant(nx, 6) + " x " + format_significant(ny, 6) + " x " +
                     format_significant(nz, 6) + " = " + format_significant(cells, 3) +
                     " cells of " + format_number(cell) + " m";
  if (!(cells <= kMaxExportCells))
    throw Error("--cell " + format_number(args.cell) + ": the export grid would be " + grid +
                ", more than the 2e8 a wind.h5 may hold; give a coarser --cell");
  if (!(bytes <= kMaxExportBytes))
    throw Error("the export grid of " + grid + " with " + format_significant(frames, 3) +
                " frames (--end-time " + format_number(args.end_time) + " s / --wind-dt " +
                format_number(args.wind_dt) + " s) would hold " +
                format_significant(bytes / (1024.0 * 1024 * 1024), 3) +
                " GiB of wind in memory, more than the 8 GiB allowed; give a coarser --cell or a "
                "longer --wind-dt");
}

Grid3 export_grid(const fs::path& dir, const OptionSet& o, const EnvironmentGrid& owned,
                  OccupancyGrid& plan) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  double cell = owned.cell, height = owned.height_m;
  plan = read_occupancy_png(dir / "occupancy.png");
  double export_cell = args.cell > 0 ? args.cell : cell;
  Grid3 g;
  g.cell = export_cell;
  g.nx = int(std::lround(plan.width * cell / export_cell));
  g.ny = int(std::lround(plan.height * cell / export_cell));
  g.nz = std::max(1, int(std::lround(height / export_cell)));
  return g;
}

// Extruded occupancy on the export grid, with the free cells along the outlet surface marked.
std::vector<uint8_t> export_occupancy(const Grid3& g, const OccupancyGrid& plan, double plan_cell,
                                      const std::optional<WallSurface>& outlet) {
  std::vector<uint8_t> occ(g.cells(), kCellSolid);
  for (int k = 0; k < g.nz; ++k)
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        int pi = std::min(plan.width - 1, int((i + 0.5) * g.cell / plan_cell));
        int pj = std::min(plan.height - 1, int((j + 0.5) * g.cell / plan_cell));
        if (plan.is_free(pi, pj)) occ[g.index(i, j, k)] = kCellFree;
      }
  if (outlet) {
    double x0 = outlet->from[0], y0 = outlet->from[1], x1 = outlet->to[0], y1 = outlet->to[1];
    double nx = outlet->outward_normal[0], ny = outlet->outward_normal[1];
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

// The export grid, its occupancy (outlet cells marked) and the provenance of wind.h5.
FieldMetadata wind_metadata(const fs::path& dir, const OptionSet& o, const Json& boundaries,
                            const SolverBackend& backend) {
  EnvironmentRecord env = EnvironmentRecord::read(dir);
  const EnvironmentGrid& owned = env.require_grid("the solve stage");
  OccupancyGrid plan;
  Grid3 g = export_grid(dir, o, owned, plan);
  std::string outlet = boundaries.value("outlet", "");
  FieldMetadata meta;
  meta.kind = FieldKind::kWind;
  meta.grid = g;
  meta.occupancy = export_occupancy(g, plan, owned.cell, env.wall(outlet));
  meta.provenance = {{"environment", env.json().value("stages", Json::object())},
                     {"boundaries", boundaries},
                     {"solve", o.to_json()},
                     {"solver", backend.describe()},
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
// Writes the new wind into wind.new/ (commit_solve_outputs puts it into place).
Json write_wind(const fs::path& dir, const FieldMetadata& meta,
                const std::vector<WindFrame>& frames, double max_speed, size_t cfd_cells,
                Resample method, Log& log) {
  const Grid3& g = meta.grid;
  fs::remove_all(dir / "wind.new");
  fs::create_directories(dir / "wind.new");
  FieldWriter writer(dir / "wind.new" / "wind.h5", meta);
  for (const WindFrame& f : frames) writer.append_frame(f.time, f.values);
  writer.finish();
  log.info("wind.h5: " + std::to_string(g.nx) + " x " + std::to_string(g.ny) + " x " +
           std::to_string(g.nz) + " cells of " + format_number(g.cell) + " m from " +
           std::to_string(cfd_cells) + " CFD cells, " + std::to_string(frames.size()) +
           " frame(s), largest speed " + format_significant(max_speed, 3) + " m/s");
  return {{"cfd_cells", cfd_cells},
          {"frames", frames.size()},
          {"max_speed", max_speed},
          {"resample", method == Resample::binned  ? "binned"
                       : method == Resample::gaden ? "gaden"
                                                   : "linear"}};
}

// The export-grid frames of the back-end's frames.
std::vector<WindFrame> on_grid(const std::vector<VelocityFrame>& frames, const FieldMetadata& meta,
                               const MeshCells& geo, Resample method) {
  std::vector<WindFrame> out;
  for (const VelocityFrame& f : frames)
    out.push_back({f.time, resample_to_grid(meta.grid, meta.occupancy, geo.centres, geo.volumes,
                                            f.velocity, method)});
  return out;
}

ConvergenceSettings convergence_settings(const OptionSet& o) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  ConvergenceSettings c;
  c.check_every = int(args.check_every);
  c.window = int(args.field_window);
  c.field_tolerance = args.field_tolerance;
  c.residual = args.residual;
  c.max_iterations = int(args.iterations);
  c.unsteady_after = int(args.unsteady_after);
  c.average_iterations = int(args.average_iterations);
  c.average_unsteady = args.unsteady == "average";
  return c;
}

int processors(const OptionSet& o) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  long long np = args.np;
  if (np > 0) return int(np);
  return int(std::max(1u, std::thread::hardware_concurrency()));
}

SolverSettings solver_settings(const OptionSet& o) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  SolverSettings s;
  s.application = args.solver;
  s.steady = s.application == "simpleFoam";
  s.convection = args.convection;
  s.iterations = int(args.iterations);
  s.residual = args.residual;
  s.monitor_every = int(args.check_every);
  s.relax_u = args.relax_u;
  s.relax_turbulence = args.relax_turbulence;
  s.p_rel_tol = args.p_rel_tol;
  s.potential_init = args.initial_field == "potential";
  s.end_time = args.end_time;
  s.write_interval = args.wind_dt;
  s.delta_t = args.delta_t;
  s.max_courant = args.max_courant;
  s.adjust_time_step = args.adjust_time_step;
  s.processors = processors(o);
  s.step_budget_s = args.step_budget_s;
  return s;
}

Json run(const fs::path& dir, const OptionSet& o, Log& log) {
  const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
  const Resample method = args.resample == "binned"  ? Resample::binned
                          : args.resample == "gaden" ? Resample::gaden
                                                     : Resample::linear;
  fs::path logs = dir / "logs";
  Json status = {{"attempts", Json::array()}};
  auto write_status = [&](const std::string& outcome) {
    status["outcome"] = outcome;
    write_json_file(dir / "status.json", status);
  };
  SolverSettings settings = solver_settings(o);
  auto note = [&log](const std::string& line) { log.info(line); };
  fs::path case_dir = args.case_path.empty() ? dir / "case" : fs::path(args.case_path);
  check_export_budget(dir, o);
  // A solve works in cfd.new/ and wind.new/ and replaces cfd/ and wind.h5 only when it has
  // succeeded, so a failure or Ctrl-C keeps the previous complete flow; a commit a kill cut
  // short is finished or undone first.
  recover_solve_outputs(dir);

  if (args.export_only) {
    // By default the solve stage's own finished copy, else case/.
    if (args.case_path.empty() && fs::exists(dir / "cfd")) case_dir = dir / "cfd";
    std::unique_ptr<SolverBackend> backend =
        make_openfoam_backend(case_dir, logs, dir, settings, note);
    Json boundaries = fs::exists(dir / "boundaries.json") ? read_json_file(dir / "boundaries.json")
                                                          : Json::object();
    FieldMetadata meta = wind_metadata(dir, o, boundaries, *backend);
    MeshCells geo = backend->cells();
    std::vector<WindFrame> frames = on_grid(backend->frames(false), meta, geo, method);
    Json result =
        write_wind(dir, meta, frames, largest_speed(frames), geo.centres.size(), method, log);
    commit_solve_outputs(dir);  // (no new case: the wind alone)
    status["attempts"].push_back({{"outcome", "exported"}, {"steps", backend->steps()}});
    write_status("exported");
    return result;
  }

  // The boundary pairs to try, in order: the case stage's, then those it drew for retries.
  Json case_result = EnvironmentRecord::read(dir).result("case");
  if (case_result.is_null())
    throw Error((dir / kEnvFileName).string() + ": no case record; run autogdm case first");
  std::vector<std::pair<Json, Json>> pairs = {{read_json_file(dir / "boundaries.json"), nullptr}};
  for (const Json& r : case_result.value("retries", Json::array()))
    pairs.push_back({r.at("boundaries"), r.at("backend_case")});
  long long attempts = args.attempts;
  if (attempts > (long long)pairs.size()) {
    log.info("--attempts " + std::to_string(attempts) + ": the case stage drew " +
             std::to_string(pairs.size()) + " boundary pair(s) (case --retry-pairs " +
             std::to_string(pairs.size() - 1) + "); at most that many attempts");
    attempts = (long long)pairs.size();
  }
  bool steady = settings.steady;
  int np = settings.processors;
  std::string last_reason;
  for (int attempt = 0; attempt < attempts; ++attempt) {
    // The solve works on its own copy, cfd/, so case/ stays as the case stage wrote it (and as a
    // user may have edited it); a retry writes the copy for another boundary pair.
    const Json& boundaries = pairs[size_t(attempt)].first;
    std::string inlet = boundaries.at("inlet"), outlet = boundaries.at("outlet");
    double inlet_speed = boundaries.at("inlet_speed").get<double>();
    fs::path work = dir / "cfd.new";
    std::unique_ptr<SolverBackend> backend = make_openfoam_backend(work, logs, dir, settings, note);
    backend->prepare(case_dir, pairs[size_t(attempt)].second);
    Json record = {{"attempt", attempt + 1},
                   {"inlet", inlet},
                   {"outlet", outlet},
                   {"inlet_speed", inlet_speed},
                   {"processors", np}};
    log.info("attempt " + std::to_string(attempt + 1) + " of " + std::to_string(attempts) +
             ": inlet " + inlet + ", outlet " + outlet + ", " + std::to_string(np) +
             " process(es)");
    try {
      record["cfd_cells"] = backend->mesh();
      FieldMetadata meta = wind_metadata(dir, o, boundaries, *backend);
      MeshCells geo = backend->cells();
      std::vector<uint8_t> free_mask(meta.grid.cells());
      for (size_t c = 0; c < free_mask.size(); ++c) free_mask[c] = meta.occupancy[c] != kCellSolid;
      ConvergenceMonitor monitor(convergence_settings(o), std::move(free_mask));
      SolverBackend::Watch watch;
      if (steady) {
        watch = [&](int iteration, const CellVelocity& velocity,
                    const std::map<std::string, double>& residuals) {
          return monitor.add(iteration,
                             resample_to_grid(meta.grid, meta.occupancy, geo.centres, geo.volumes,
                                              velocity, method),
                             residuals);
        };
      }
      SolverRun residuals = backend->solve(watch);
      record["iterations"] = residuals.iterations;
      record["final_residual"] = residuals.final_residual;
      std::string state = "transient";
      if (steady) {
        monitor.finish();
        state = monitor.state();
        Json convergence = monitor.to_json();
        // The record holds what the exported field rests on, the same on every run: the last
        // judged iteration and its residuals. The solver runs on a few iterations until the stop
        // reaches it (how many depends on the machine's timing): solver_iterations.
        if (monitor.iterations() > 0) {
          record["solver_iterations"] = residuals.iterations;
          record["iterations"] = monitor.iterations();
          const Json& history = convergence["history"];
          if (!history.empty()) {
            double largest = 0;
            for (const auto& [name, value] : history.back()["residuals"].items())
              largest = std::max(largest, value.get<double>());
            record["final_residual"] = largest;
          }
        }
        record["convergence"] = convergence;
        record["converged"] = state == "converged";
        plot_convergence(dir / "convergence.png", convergence);
      }
      FlowRates flows = backend->flow_rates(inlet, outlet);
      double q_in = flows.inlet, q_out = flows.outlet;
      double area = boundaries["inlet_area_m2"].get<double>();
      record["inlet_flow_m3_per_s"] = q_in;
      record["outlet_flow_m3_per_s"] = q_out;
      record["mean_inlet_normal_speed"] = area > 0 ? -q_in / area : 0;
      std::vector<VelocityFrame> written;
      if (!steady)
        for (VelocityFrame& f : backend->frames(true))
          if (f.time >= args.spin_up - 1e-9) written.push_back(std::move(f));
      if (!steady && written.empty())
        throw SolverFailure{"failed", "pimpleFoam wrote no time at or after --spin-up " +
                                          format_number(args.spin_up) + " s"};
      std::vector<WindFrame> frames = steady ? std::vector<WindFrame>{{0.0, monitor.result()}}
                                             : on_grid(written, meta, geo, method);
      double max_speed = largest_speed(frames);
      if (!std::isfinite(max_speed) || max_speed > 20 * inlet_speed) {
        throw SolverFailure{"diverged", "the exported flow reaches " +
                                            format_significant(max_speed, 3) +
                                            " m/s, far above the inlet speed " +
                                            format_number(inlet_speed) + " m/s"};
      }
      Json exported = write_wind(dir, meta, frames, max_speed, geo.centres.size(), method, log);
      // The finished case and its wind replace the previous pair, whole (the journal's order).
      commit_solve_outputs(dir);
      record["outcome"] = state;
      record["steps"] = backend->steps();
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
    } catch (const SolverFailure& failure) {
      record["outcome"] = failure.kind;
      record["reason"] = failure.reason;
      record["steps"] = backend->steps();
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
        const SolveSettings args = OptionBinding<SolveSettings>::read(o, bind);
        if (args.export_only) return std::vector<fs::path>{};
        return std::vector<fs::path>{"case/system/snappyHexMeshDict", "case/system/controlDict",
                                     "case/0/U", "boundaries.json"};
      },
      {"wind.h5", "wind.xdmf", "status.json"},
      run};
  return stage;
}

namespace {

void fault_point(int step) {
  static const int kill_after = [] {
    const char* v = std::getenv("AUTOGDM_FAULT_SOLVE_COMMIT");
    return v && *v ? std::atoi(v) : -1;
  }();
  if (step == kill_after) raise(SIGKILL);
}

void rename_in(const fs::path& dir, const fs::path& from, const fs::path& to) {
  durable_rename(dir / from, dir / to);
}

}  // namespace

void commit_solve_outputs(const fs::path& dir) {
  fault_point(0);
  write_file_atomic(dir / "solve.commit",
                    "# autogdm solve: the outputs in cfd.new/ and wind.new/ replace cfd/ and "
                    "wind.h5; a run that finds this file finishes the replacement\n");
  fault_point(1);
  const bool new_case = fs::exists(dir / "cfd.new");
  if (new_case && fs::exists(dir / "cfd")) rename_in(dir, "cfd", "cfd.old");
  fault_point(2);
  if (new_case) rename_in(dir, "cfd.new", "cfd");
  fault_point(3);
  for (const char* f : {"wind.h5", "wind.xdmf"})
    if (fs::exists(dir / "wind.new" / f)) rename_in(dir, fs::path("wind.new") / f, f);
  fs::remove_all(dir / "wind.new");
  fault_point(4);
  fs::remove(dir / "solve.commit");
  fsync_folder(dir);
  fault_point(5);
  fs::remove_all(dir / "cfd.old");
  fault_point(6);
}

void recover_solve_outputs(const fs::path& dir) {
  if (fs::exists(dir / "solve.commit")) {
    // Decided: finish it, from wherever it stopped.
    if (fs::exists(dir / "cfd.new")) {
      if (fs::exists(dir / "cfd")) {
        fs::remove_all(dir / "cfd.old");
        rename_in(dir, "cfd", "cfd.old");
      }
      rename_in(dir, "cfd.new", "cfd");
    }
    for (const char* f : {"wind.h5", "wind.xdmf"})
      if (fs::exists(dir / "wind.new" / f)) rename_in(dir, fs::path("wind.new") / f, f);
    fs::remove_all(dir / "wind.new");
    fs::remove(dir / "solve.commit");
    fsync_folder(dir);
    fs::remove_all(dir / "cfd.old");
    return;
  }
  // Not decided: the previous outputs stay.
  fs::remove_all(dir / "cfd.new");
  fs::remove_all(dir / "wind.new");
  if (!fs::exists(dir / "cfd") && fs::exists(dir / "cfd.old"))
    rename_in(dir, "cfd.old", "cfd");
  else
    fs::remove_all(dir / "cfd.old");
}

}  // namespace autogdm

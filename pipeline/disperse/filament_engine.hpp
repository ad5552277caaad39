#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/solid_boxes.hpp"
#include "autogdm/pipeline/parallel.hpp"

namespace autogdm {

// Parameters of the filament model (GADEN's, after Farrell et al.; docs/references.md). Units
// as named.
struct FilamentParams {
  double dt_s = 0.1;
  double ppm0 = 100;                    // concentration at a new filament's centre
  double sigma0_cm = 10;                // initial filament width
  double gamma_cm2_per_s = 10;          // sigma^2 grows by gamma per second
  double diffusivity_m2_per_s = 0.002;  // turbulent random walk: std sqrt(2 K dt) per axis
  double cutoff_sigmas = 3;  // a filament stamps only cells within this many sigma per axis
  double temperature_k = 298;
  double pressure_atm = 1;
  bool trilinear_wind = true;  // false: nearest cell, as GADEN
  bool buoyancy = false;
  double specific_gravity = 1.0;  // gas density over air density
  double buoyancy_time_s = 1.0;
  uint64_t seed = 1;
  int threads = 1;
};

struct ReleaseSource {
  GasSource shape;
  double filaments_per_s = 100;
  bool poisson =
      false;  // random count per step (mean rate * dt) instead of the fractional accumulator
};

struct Filament {
  double x, y, z;
  double birth_s;
  uint64_t id;
};

struct FilamentCounts {
  uint64_t released = 0;
  uint64_t removed_at_outlet = 0;
  uint64_t filament_steps = 0;
  size_t alive = 0;
};

// Moles of air per cm^3 at the given temperature and pressure (R = 82.057338 cm^3 atm / (mol K)).
double air_moles_per_cm3(double temperature_k, double pressure_atm);

// The filament engine: releases, moves (wind + random walk + optional buoyancy, sliding along
// walls, removed in outlet cells) and renders filaments on the wind grid. Results depend on the
// seed only, never on the thread count: every filament has its own random stream keyed by its id
// and the step, and each cell sums its contributions in filament order.
class FilamentEngine {
 public:
  FilamentEngine(const FieldMetadata& wind_meta, FilamentParams params,
                 std::vector<ReleaseSource> sources);

  // Advances by one dt in the given wind frame ((z, y, x, 3) floats on the grid).
  void step(const std::vector<float>& wind);
  // Concentration in ppm on the grid, zero in solid cells and behind walls.
  std::vector<float> render() const;
  // The same into `frame`, resized to the grid (reusing its memory).
  void render(std::vector<float>& frame) const;

  double time_s() const { return double(steps_) * p_.dt_s; }
  int substeps() const { return substeps_; }
  const FilamentCounts& counts() const { return counts_; }
  const std::vector<Filament>& filaments() const { return filaments_; }
  double moles_per_filament() const { return moles_per_filament_; }
  double sigma_m(const Filament& f) const;
  // Sets how many substeps a step takes so no advective move exceeds one cell at this wind
  // speed (the move itself then checks every cell boundary it crosses, corners included).
  void plan_substeps(double max_wind_speed);

 private:
  bool solid_or_outside(int i, int j, int k) const;
  // The state of the cell at a point (kCellSolid outside the grid), its indices in i, j, k.
  uint8_t state_at(double x, double y, double z, int& i, int& j, int& k) const {
    i = cell_floor((x - grid_.origin[0]) * inv_cell_);
    j = cell_floor((y - grid_.origin[1]) * inv_cell_);
    k = cell_floor((z - grid_.origin[2]) * inv_cell_);
    if (i < 0 || j < 0 || k < 0 || i >= grid_.nx || j >= grid_.ny || k >= grid_.nz)
      return kCellSolid;
    return occupancy_[grid_.index(i, j, k)];
  }
  // floor(v) for cell indices without a libm call (x86-64's baseline has no rounding
  // instruction); NaN and values far off the grid land far outside it.
  static int cell_floor(double v) {
    v = v > -1e9 ? (v < 1e9 ? v : 1e9) : -1e9;
    int t = int(v);
    return t - int(v < double(t));
  }
  // What a straight piece of a move from cell `from` meets: the state of its end cell (indices in
  // `to`), or kCellSolid / kCellOutlet when a cell it passes through on the way (crossing two or
  // three faces) is one.
  uint8_t path_state(const Filament& f, const int from[3], const double piece[3], int to[3]) const;
  bool visible(int i0, int j0, int k0, int i1, int j1, int k1) const;
  // Runs work(t, parts) for t < parts: on every pool thread when `parallel`, else once, inline.
  // Every job gives each part a share fixed by (t, parts) and sums in a fixed order, so results
  // do not depend on it; small jobs stay on one thread, where waking the others costs more.
  void in_parts(bool parallel, const std::function<void(int, int)>& work) const;
  static constexpr size_t kParallelMoves =
      2048;  // filaments, measured: below it 1 thread is faster
  static constexpr size_t kParallelStamps = 256;
  void sample_wind(const std::vector<float>& wind, double x, double y, double z,
                   double out[3]) const;
  // Moves by d, split so no piece passes a cell, sliding along walls; true when it reached an
  // outlet.
  bool move(Filament& f, const double d[3]) const;

  Grid3 grid_;
  std::vector<uint8_t> occupancy_;
  SolidBoxes solids_;
  bool extruded_ = false;               // every column is solid at all heights or at none
  std::vector<uint8_t> solid_columns_;  // (y, x), when extruded
  FilamentParams p_;
  std::vector<ReleaseSource> sources_;
  std::vector<double> accumulators_;
  std::vector<Filament> filaments_;
  FilamentCounts counts_;
  uint64_t steps_ = 0;
  uint64_t next_id_ = 0;
  int substeps_ = 1;
  double inv_cell_ = 10;
  double moles_per_filament_ = 0;
  std::unique_ptr<ThreadPool> pool_;
  // render()'s per-filament work: box, separable weights and, near walls, its column and reach.
  // The weights live in the lane of the thread that computed them (ex at `weights`, then ey,
  // then ez): a thread writes its own array, not small blocks among other threads' blocks, and
  // allocates nothing per filament.
  struct Stamp {
    int i0 = 0, i1 = -1, j0 = 0, j1 = -1, k0 = 0, k1 = -1;
    float peak = 0;
    bool masked = false;
    int padded = 0;                 // x weights stored, zeros past the box
    int ci = 0, cj = 0, reach = 0;  // only when masked
    uint32_t lane = 0;
    size_t weights = 0;
  };
  // What one thread of render() writes in pass 1: the weights of its filaments and, per band of
  // rows, which of its filaments meet it (in filament order). Its own cache lines.
  struct alignas(64) RenderLane {
    std::vector<float> weights;
    std::vector<std::vector<uint32_t>> bands;
  };
  mutable std::vector<RenderLane> lanes_;
  mutable std::vector<Stamp> stamps_;
  // What a column sees in plan, (2 reach + 1)^2 cells centred on it; built on demand, kept.
  struct Sight {
    int reach = -1, wanted = -1;
    std::vector<uint8_t> seen;
  };
  void build_sight(int ci, int cj, int reach, Sight& sight) const;
  mutable std::vector<int32_t> sight_of_column_;  // index into sights_, -1: none yet
  mutable std::vector<Sight> sights_;
};

}  // namespace autogdm

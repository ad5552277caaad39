#include "filament_engine.hpp"

#include <algorithm>
#include <cmath>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/parallel.hpp"
#include "autogdm/pipeline/random.hpp"
#include "gaussian.hpp"

namespace autogdm {
namespace {

constexpr double kTwoPi = 6.283185307179586;  // for the moles of a Gaussian filament
constexpr double kGravity = 9.80665;

// A counter-based stream: the draws of a filament at a step depend only on (seed, id, step).
class Stream {
 public:
  Stream(uint64_t seed, uint64_t id, uint64_t step) : state_(mix_seed(mix_seed(seed, id), step)) {}
  double uniform() { return double(splitmix64(state_) >> 11) * 0x1.0p-53; }
  double normal() {
    return ziggurat_normal([this] { return splitmix64(state_); });
  }

 private:
  uint64_t state_;
};

constexpr uint64_t kReleaseStream = 0xfeed0000'00000000ULL;

// num / den rounded half away from zero (as std::lround), den > 0, in integers.
int round_ratio(int num, int den) {
  return num >= 0 ? (2 * num + den) / (2 * den) : -((-2 * num + den) / (2 * den));
}

// The stamping kernel: out(i, j, k) += peak ey[j] ez[k] x(j)[i] over a box of width x rows x
// depth cells, out at the box's first cell with the grid's row and plane strides; x(j) is x +
// j * x_stride (0: one row of x weights for every y). Compiled for several vector widths, the
// widest the CPU has picked at load time; no fused multiply-add (-ffp-contract=off for this file),
// so every clone gives the same bits.
__attribute__((target_clones("avx512f", "avx2", "default"))) void add_separable(
    float* out, size_t row_stride, size_t plane_stride, int width, int rows, int depth, float peak,
    const float* x, size_t x_stride, const float* ey, const float* ez) {
  for (int j = 0; j < rows; ++j) {
    float wy = peak * ey[j];
    const float* wx = x + size_t(j) * x_stride;
    for (int k = 0; k < depth; ++k) {
      float w = wy * ez[k];
      float* row = out + size_t(j) * row_stride + size_t(k) * plane_stride;
      for (int i = 0; i < width; ++i) row[i] += w * wx[i];
    }
  }
}

}  // namespace

double air_moles_per_cm3(double temperature_k, double pressure_atm) {
  return pressure_atm / (82.057338 * temperature_k);
}

FilamentEngine::FilamentEngine(const FieldMetadata& wind_meta, FilamentParams params,
                               std::vector<ReleaseSource> sources)
    : grid_(wind_meta.grid),
      occupancy_(wind_meta.occupancy),
      p_(params),
      sources_(std::move(sources)) {
  if (!(p_.dt_s > 0)) throw Error("--dt must be positive");
  if (!(p_.sigma0_cm > 0)) throw Error("--sigma0-cm must be positive");
  if (p_.gamma_cm2_per_s < 0) throw Error("--gamma-cm2-per-s cannot be negative");
  if (p_.diffusivity_m2_per_s < 0) throw Error("--diffusivity cannot be negative");
  if (!(p_.ppm0 > 0)) throw Error("--ppm0 must be positive");
  if (!(p_.cutoff_sigmas > 0)) throw Error("--cutoff-sigmas must be positive");
  if (!(p_.temperature_k > 0) || !(p_.pressure_atm > 0))
    throw Error("temperature and pressure must be positive");
  pool_ = std::make_unique<ThreadPool>(p_.threads);
  inv_cell_ = 1.0 / grid_.cell;
  accumulators_.assign(sources_.size(), 0.0);
  for (const ReleaseSource& s : sources_) {
    if (!(s.filaments_per_s > 0)) throw Error("--filaments-per-s must be positive");
  }
  // Q = ppm0 * 1e-6 * n_air * (2 pi)^(3/2) * sigma0^3, in moles (sigma0 in cm).
  moles_per_filament_ = p_.ppm0 * 1e-6 * air_moles_per_cm3(p_.temperature_k, p_.pressure_atm) *
                        std::pow(kTwoPi, 1.5) * std::pow(p_.sigma0_cm, 3);
  const Grid3& g = grid_;
  solids_ = SolidBoxes(g, occupancy_);
  extruded_ = true;
  solid_columns_.assign(size_t(g.nx) * g.ny, 0);
  for (int j = 0; j < g.ny && extruded_; ++j)
    for (int i = 0; i < g.nx && extruded_; ++i) {
      bool solid = occupancy_[g.index(i, j, 0)] == kCellSolid;
      solid_columns_[size_t(j) * g.nx + i] = solid;
      for (int k = 1; k < g.nz; ++k) {
        if ((occupancy_[g.index(i, j, k)] == kCellSolid) != solid) {
          extruded_ = false;
          break;
        }
      }
    }
}

void FilamentEngine::plan_substeps(double max_wind_speed) {
  // Advection accuracy: the wind is sampled again at least every cell of travel. Walls are safe
  // anyway: move() splits any single move that would pass a cell.
  substeps_ = std::max(1, int(std::ceil(max_wind_speed * p_.dt_s / grid_.cell - 1e-9)));
}

void FilamentEngine::sample_wind(const std::vector<float>& wind, double x, double y, double z,
                                 double out[3]) const {
  const Grid3& g = grid_;
  double u[3] = {(x - g.origin[0]) * inv_cell_ - 0.5, (y - g.origin[1]) * inv_cell_ - 0.5,
                 (z - g.origin[2]) * inv_cell_ - 0.5};
  int n[3] = {g.nx, g.ny, g.nz};
  if (!p_.trilinear_wind) {
    int i = std::clamp(cell_floor(u[0] + 0.5), 0, g.nx - 1);
    int j = std::clamp(cell_floor(u[1] + 0.5), 0, g.ny - 1);
    int k = std::clamp(cell_floor(u[2] + 0.5), 0, g.nz - 1);
    const float* w = &wind[3 * g.index(i, j, k)];
    out[0] = w[0];
    out[1] = w[1];
    out[2] = w[2];
    return;
  }
  // The eight cell centres around the point, without branches: at the grid's edge both corners
  // of an axis are the last cell and the upper weight is zero.
  size_t lo[3], step[3];
  double w[3];
  size_t stride[3] = {1, size_t(g.nx), size_t(g.nx) * size_t(g.ny)};
  for (int a = 0; a < 3; ++a) {
    double v = std::clamp(u[a], 0.0, double(n[a] - 1));
    int cell = int(v);
    lo[a] = size_t(cell) * stride[a];
    step[a] = cell + 1 < n[a] ? stride[a] : 0;
    w[a] = v - cell;
  }
  const float* base = &wind[3 * (lo[0] + lo[1] + lo[2])];
  double sum[3] = {0, 0, 0};
  for (int dk = 0; dk < 2; ++dk) {
    double wk = dk ? w[2] : 1 - w[2];
    for (int dj = 0; dj < 2; ++dj) {
      double wjk = wk * (dj ? w[1] : 1 - w[1]);
      const float* row = base + 3 * (dk * step[2] + dj * step[1]);
      double w0 = wjk * (1 - w[0]), w1 = wjk * w[0];
      const float* v1 = row + 3 * step[0];
      sum[0] += w0 * row[0] + w1 * v1[0];
      sum[1] += w0 * row[1] + w1 * v1[1];
      sum[2] += w0 * row[2] + w1 * v1[2];
    }
  }
  out[0] = sum[0];
  out[1] = sum[1];
  out[2] = sum[2];
}

bool FilamentEngine::move(Filament& f, const double d[3]) const {
  double longest = std::max({std::abs(d[0]), std::abs(d[1]), std::abs(d[2])});
  double count = longest * inv_cell_ / 0.9;  // pieces of at most 0.9 cell
  int pieces = count <= 1 ? 1 : -cell_floor(-count);
  double piece[3] = {d[0] / pieces, d[1] / pieces, d[2] / pieces};
  int from[3], to[3];
  state_at(f.x, f.y, f.z, from[0], from[1], from[2]);
  for (int n = 0; n < pieces; ++n) {
    uint8_t state = path_state(f, from, piece, to);
    if (state != kCellSolid) {
      f.x += piece[0];
      f.y += piece[1];
      f.z += piece[2];
      from[0] = to[0];
      from[1] = to[1];
      from[2] = to[2];
    } else {
      // Slide: keep the components of the move that do not enter a wall.
      double pos[3] = {f.x, f.y, f.z};
      state = kCellFree;
      for (int a = 0; a < 3; ++a) {
        double trial[3] = {pos[0], pos[1], pos[2]};
        trial[a] += piece[a];
        int i, j, k;
        uint8_t s = state_at(trial[0], trial[1], trial[2], i, j, k);
        if (s != kCellSolid) {
          pos[a] = trial[a];
          if (s == kCellOutlet) state = kCellOutlet;
        }
      }
      f.x = pos[0];
      f.y = pos[1];
      f.z = pos[2];
      state_at(f.x, f.y, f.z, from[0], from[1], from[2]);
    }
    if (state == kCellOutlet) return true;
  }
  return false;
}

uint8_t FilamentEngine::path_state(const Filament& f, const int from[3], const double piece[3],
                                   int to[3]) const {
  uint8_t end = state_at(f.x + piece[0], f.y + piece[1], f.z + piece[2], to[0], to[1], to[2]);
  int changed = (from[0] != to[0]) + (from[1] != to[1]) + (from[2] != to[2]);
  if (changed < 2 || end == kCellSolid) return end;
  // The piece crosses two or three cell faces (at most one per axis: a piece is under a cell per
  // axis). Visit the cells between in the order the segment crosses the faces, so it never slips
  // through a corner or an edge whose side cells are solid; the first solid or outlet one decides.
  double pos[3] = {f.x, f.y, f.z};
  double t[3];
  int order[3], count = 0;
  for (int a = 0; a < 3; ++a) {
    if (from[a] == to[a]) continue;
    double face = grid_.origin[a] + double(std::max(from[a], to[a])) * grid_.cell;
    t[a] = (face - pos[a]) / piece[a];
    order[count++] = a;
  }
  for (int n = 1; n < count; ++n)  // by crossing time; ties keep the axis order
    for (int m = n; m > 0 && t[order[m]] < t[order[m - 1]]; --m) std::swap(order[m], order[m - 1]);
  int cell[3] = {from[0], from[1], from[2]};
  for (int n = 0; n + 1 < count; ++n) {
    cell[order[n]] = to[order[n]];
    if (solid_or_outside(cell[0], cell[1], cell[2])) return kCellSolid;
    if (occupancy_[grid_.index(cell[0], cell[1], cell[2])] == kCellOutlet) return kCellOutlet;
  }
  return end;
}

bool FilamentEngine::solid_or_outside(int i, int j, int k) const {
  if (i < 0 || j < 0 || k < 0 || i >= grid_.nx || j >= grid_.ny || k >= grid_.nz) return true;
  return occupancy_[grid_.index(i, j, k)] == kCellSolid;
}

double FilamentEngine::sigma_m(const Filament& f) const {
  double age = time_s() - f.birth_s;
  return std::sqrt(p_.sigma0_cm * p_.sigma0_cm + p_.gamma_cm2_per_s * std::max(0.0, age)) / 100.0;
}

void FilamentEngine::step(const std::vector<float>& wind) {
  // Release, in source order, with ids in release order.
  for (size_t s = 0; s < sources_.size(); ++s) {
    const ReleaseSource& src = sources_[s];
    Stream release(p_.seed, kReleaseStream + s, steps_);
    int count;
    if (src.poisson) {
      // Knuth's method: small means per step.
      double limit = std::exp(-src.filaments_per_s * p_.dt_s), product = release.uniform();
      count = 0;
      while (product > limit) {
        ++count;
        product *= release.uniform();
      }
    } else {
      accumulators_[s] += src.filaments_per_s * p_.dt_s;
      count = int(std::floor(accumulators_[s] + 1e-9));
      accumulators_[s] -= count;
    }
    for (int n = 0; n < count; ++n) {
      Filament f{src.shape.position[0], src.shape.position[1], src.shape.position[2], time_s(),
                 next_id_++};
      Stream place(p_.seed, kReleaseStream + 0x1000 + f.id, 0);
      if (src.shape.shape == "box") {
        f.x += (place.uniform() - 0.5) * src.shape.size[0];
        f.y += (place.uniform() - 0.5) * src.shape.size[1];
        f.z += (place.uniform() - 0.5) * src.shape.size[2];
      } else if (src.shape.shape == "sphere") {
        double r = src.shape.size[0], dx, dy, dz;
        do {
          dx = 2 * place.uniform() - 1;
          dy = 2 * place.uniform() - 1;
          dz = 2 * place.uniform() - 1;
        } while (dx * dx + dy * dy + dz * dz > 1);
        f.x += r * dx;
        f.y += r * dy;
        f.z += r * dz;
      }
      int i, j, k;
      if (state_at(f.x, f.y, f.z, i, j, k) == kCellSolid) {
        f.x = src.shape.position[0];  // a draw inside a wall falls back to the centre
        f.y = src.shape.position[1];
        f.z = src.shape.position[2];
      }
      filaments_.push_back(f);
      ++counts_.released;
    }
  }

  // Move every filament; each thread takes a fixed share, each filament its own random stream.
  double dt = p_.dt_s / substeps_;
  double walk = std::sqrt(2 * p_.diffusivity_m2_per_s * dt);
  std::vector<uint8_t> removed(filaments_.size(), 0);
  size_t n = filaments_.size();
  in_parts(n >= kParallelMoves, [&](int t, int threads) {
    size_t begin = n * size_t(t) / size_t(threads), end = n * size_t(t + 1) / size_t(threads);
    for (size_t f = begin; f < end; ++f) {
      Filament& fil = filaments_[f];
      Stream noise(p_.seed, fil.id, steps_);
      for (int s = 0; s < substeps_; ++s) {
        double u[3];
        sample_wind(wind, fil.x, fil.y, fil.z, u);
        double d[3] = {u[0] * dt + walk * noise.normal(), u[1] * dt + walk * noise.normal(),
                       u[2] * dt + walk * noise.normal()};
        if (p_.buoyancy) {
          double sigma_ratio = p_.sigma0_cm / 100.0 / sigma_m(fil);
          double mole_fraction = p_.ppm0 * 1e-6 * sigma_ratio * sigma_ratio * sigma_ratio;
          d[2] += kGravity * (1 - p_.specific_gravity) * mole_fraction * p_.buoyancy_time_s * dt;
        }
        if (move(fil, d)) {
          removed[f] = 1;
          break;
        }
      }
    }
  });
  counts_.filament_steps += n;
  size_t kept = 0;
  for (size_t f = 0; f < n; ++f) {
    if (removed[f]) {
      ++counts_.removed_at_outlet;
    } else {
      filaments_[kept++] = filaments_[f];
    }
  }
  filaments_.resize(kept);
  counts_.alive = kept;
  ++steps_;
}

void FilamentEngine::in_parts(bool parallel, const std::function<void(int, int)>& work) const {
  int threads = std::max(1, p_.threads);
  if (!parallel || threads == 1) {
    work(0, 1);
    return;
  }
  pool_->run([&](int t) { work(t, threads); });
}

// Walks the cells on the segment between two cell centres (Amanatides & Woo); false when one is
// solid.
bool FilamentEngine::visible(int i0, int j0, int k0, int i1, int j1, int k1) const {
  int cell[3] = {i0, j0, k0};
  int target[3] = {i1, j1, k1};
  double dir[3] = {double(i1 - i0), double(j1 - j0), double(k1 - k0)};
  int step[3];
  double t_max[3], t_delta[3];
  for (int a = 0; a < 3; ++a) {
    step[a] = dir[a] > 0 ? 1 : (dir[a] < 0 ? -1 : 0);
    t_delta[a] = step[a] ? 1.0 / std::abs(dir[a]) : 1e30;
    t_max[a] = step[a] ? 0.5 / std::abs(dir[a]) : 1e30;
  }
  while (cell[0] != target[0] || cell[1] != target[1] || cell[2] != target[2]) {
    int a = t_max[0] < t_max[1] ? (t_max[0] < t_max[2] ? 0 : 2) : (t_max[1] < t_max[2] ? 1 : 2);
    cell[a] += step[a];
    t_max[a] += t_delta[a];
    if (solid_or_outside(cell[0], cell[1], cell[2])) return false;
  }
  return true;
}

// Line of sight in plan from the centre of column (ci, cj) (the walls are the same at every
// height), grown outward ring by ring up to `reach`: a cell is seen when it is free and the cell
// one step back towards the centre on the digital line is seen. A diagonal step also needs one of
// its two side cells free, so sight never slips between walls that touch at a corner. The step
// back stays between the centre and the cell, so what a cell sees does not depend on how far the
// map reaches: one map serves every filament of the column.
void FilamentEngine::build_sight(int ci, int cj, int reach, Sight& sight) const {
  const Grid3& g = grid_;
  int side = 2 * reach + 1;
  sight.reach = reach;
  sight.seen.assign(size_t(side) * size_t(side), 0);
  auto solid = [&](int i, int j) { return bool(solid_columns_[size_t(j) * g.nx + i]); };
  auto cell = [&](int i, int j) -> uint8_t& {
    return sight.seen[size_t(j - cj + reach) * side + size_t(i - ci + reach)];
  };
  auto inside = [&](int i, int j) { return i >= 0 && i < g.nx && j >= 0 && j < g.ny; };
  if (!solid(ci, cj)) cell(ci, cj) = 1;
  auto visit = [&](int i, int j, int m) {
    if (!inside(i, j) || solid(i, j)) return;
    int pi = ci + round_ratio((i - ci) * (m - 1), m);
    int pj = cj + round_ratio((j - cj) * (m - 1), m);
    if (!cell(pi, pj)) return;
    if (pi != i && pj != j && solid(pi, j) && solid(i, pj)) return;
    cell(i, j) = 1;
  };
  for (int m = 1; m <= reach; ++m) {
    for (int i = ci - m; i <= ci + m; ++i) {
      visit(i, cj - m, m);
      visit(i, cj + m, m);
    }
    for (int j = cj - m + 1; j <= cj + m - 1; ++j) {
      visit(ci - m, j, m);
      visit(ci + m, j, m);
    }
  }
}

std::vector<float> FilamentEngine::render() const {
  std::vector<float> frame;
  render(frame);
  return frame;
}

void FilamentEngine::render(std::vector<float>& frame) const {
  const Grid3& g = grid_;
  frame.resize(g.cells());  // zeroed band by band in pass 2, by the thread that fills the band
  double now = time_s();

  // Pass 1, per filament: its box, separable Gaussian weights and, near walls, what it sees;
  // each thread takes a contiguous run of filaments and lists them in the bands of rows they
  // meet, so pass 2 reads a band's members lane by lane in filament order. Kept between frames,
  // so the lanes keep their capacity.
  constexpr int kBand = 4;
  int bands = (g.ny + kBand - 1) / kBand;
  std::vector<Stamp>& stamps = stamps_;
  stamps.resize(filaments_.size());
  size_t n = filaments_.size();
  bool parallel = n >= kParallelStamps;
  int lanes = parallel ? std::max(1, p_.threads) : 1;
  if (lanes_.size() < size_t(lanes)) lanes_.resize(size_t(lanes));
  in_parts(parallel, [&](int t, int threads) {
    RenderLane& lane = lanes_[size_t(t)];
    lane.weights.clear();
    lane.bands.resize(size_t(bands));
    for (auto& members : lane.bands) members.clear();
    size_t begin = n * size_t(t) / size_t(threads), end = n * size_t(t + 1) / size_t(threads);
    for (size_t index = begin; index < end; ++index) {
      const Filament& f = filaments_[index];
      Stamp& st = stamps[index];
      st.masked = false;
      double age = std::max(0.0, now - f.birth_s);
      double sigma = std::sqrt(p_.sigma0_cm * p_.sigma0_cm + p_.gamma_cm2_per_s * age) / 100.0;
      double reach = p_.cutoff_sigmas * sigma;
      auto range = [&](double centre, double origin, int count, int& lo, int& hi) {
        lo = std::max(0, int(std::ceil((centre - reach - origin) / g.cell - 0.5)));
        hi = std::min(count - 1, int(std::floor((centre + reach - origin) / g.cell - 0.5)));
      };
      range(f.x, g.origin[0], g.nx, st.i0, st.i1);
      range(f.y, g.origin[1], g.ny, st.j0, st.j1);
      range(f.z, g.origin[2], g.nz, st.k0, st.k1);
      if (st.i0 > st.i1 || st.j0 > st.j1 || st.k0 > st.k1) {
        st.j1 = -1;
        continue;
      }
      double inv = 1.0 / (2 * sigma * sigma);
      double h = g.cell, q = std::exp(-2 * h * h * inv);
      // exp(-d^2 inv) at cell centres a cell apart, by the ratio of neighbours: w(d + h) = w(d) r,
      // r(d + h) = r(d) q; three exponentials an axis instead of one a cell (relative error about
      // 1e-15 a cell, far under a float's). Appended to the lane, `stored` floats in all.
      auto weights = [&](int lo, int hi, int stored, double centre, double origin) {
        double d = origin + (lo + 0.5) * h - centre;
        double value = std::exp(-d * d * inv), ratio = std::exp(-(2 * d * h + h * h) * inv);
        for (int c = 0; c <= hi - lo; ++c) {
          lane.weights.push_back(float(value));
          value *= ratio;
          ratio *= q;
        }
        lane.weights.resize(lane.weights.size() + size_t(stored - (hi - lo + 1)), 0.0f);
      };
      // Rows padded with zero weights to a multiple of 8 cells where the grid row allows: whole
      // vectors, no remainder loop; adding 0 to a cell of the same row (same band, same thread)
      // changes nothing.
      st.padded = std::min(((st.i1 - st.i0 + 1) + 7) / 8 * 8, g.nx - st.i0);
      st.lane = uint32_t(t);
      st.weights = lane.weights.size();
      weights(st.i0, st.i1, st.padded, f.x, g.origin[0]);
      weights(st.j0, st.j1, st.j1 - st.j0 + 1, f.y, g.origin[1]);
      weights(st.k0, st.k1, st.k1 - st.k0 + 1, f.z, g.origin[2]);
      for (int band = st.j0 / kBand; band <= st.j1 / kBand; ++band)
        lane.bands[size_t(band)].push_back(uint32_t(index));
      double shrink = p_.sigma0_cm / 100.0 / sigma;
      st.peak = float(p_.ppm0 * shrink * shrink * shrink);
      st.masked = solids_.any(st.i0, st.i1, st.j0, st.j1, st.k0, st.k1);
      if (!st.masked || !extruded_) continue;
      // Near a wall: the cells it sees in plan come from the sight map of its column (below).
      st.ci = std::clamp(int(std::floor((f.x - g.origin[0]) / g.cell)), st.i0, st.i1);
      st.cj = std::clamp(int(std::floor((f.y - g.origin[1]) / g.cell)), st.j0, st.j1);
      st.reach = std::max({st.ci - st.i0, st.i1 - st.ci, st.cj - st.j0, st.j1 - st.cj});
    }
  });

  // Sight maps: what a column sees in plan depends on the walls only, so each is built once, for
  // the widest reach asked of it so far (plus a margin, as filaments grow), and kept.
  if (extruded_) {
    sight_of_column_.resize(size_t(g.nx) * g.ny, -1);
    std::vector<std::pair<size_t, int>> wanted;  // (column, reach), first come first listed
    for (const Stamp& st : stamps) {
      if (!st.masked || st.j1 < st.j0) continue;
      size_t column = size_t(st.cj) * g.nx + st.ci;
      int32_t& id = sight_of_column_[column];
      if (id >= 0 && sights_[size_t(id)].reach >= st.reach) continue;
      if (id < 0) {
        id = int32_t(sights_.size());
        sights_.push_back({});
      }
      if (sights_[size_t(id)].wanted < st.reach) {
        if (sights_[size_t(id)].wanted <= sights_[size_t(id)].reach) wanted.push_back({column, 0});
        sights_[size_t(id)].wanted = st.reach;
      }
    }
    in_parts(wanted.size() > 1, [&](int t, int threads) {
      for (size_t w = size_t(t); w < wanted.size(); w += size_t(threads)) {
        size_t column = wanted[w].first;
        Sight& sight = sights_[size_t(sight_of_column_[column])];
        build_sight(int(column % size_t(g.nx)), int(column / size_t(g.nx)), sight.wanted + 4,
                    sight);
      }
    });
  }

  // Pass 2: bands of rows are dealt to threads; each adds the members of its bands, lane by lane,
  // in filament order, so every cell's sum is the same whatever the thread count.
  in_parts(parallel, [&](int t, int threads) {
    std::vector<float> masked_x;
    for (int band = t; band < bands; band += threads) {
      int row0 = band * kBand, row1 = std::min(g.ny, row0 + kBand) - 1;
      for (int k = 0; k < g.nz; ++k) {
        float* rows = &frame[g.index(0, row0, k)];
        std::fill(rows, rows + size_t(row1 - row0 + 1) * g.nx, 0.0f);
      }
      for (int from = 0; from < lanes; ++from) {
        for (uint32_t index : lanes_[size_t(from)].bands[size_t(band)]) {
          const Stamp& st = stamps[index];
          const float* ex = &lanes_[st.lane].weights[st.weights];
          const float* ey_all = ex + st.padded;
          const float* ez = ey_all + (st.j1 - st.j0 + 1);
          int width = st.i1 - st.i0 + 1;
          int j0 = std::max(st.j0, row0), j1 = std::min(st.j1, row1);
          int padded = st.padded;
          float* origin = &frame[g.index(st.i0, j0, st.k0)];
          const float* ey = ey_all + (j0 - st.j0);
          if (!st.masked) {
            add_separable(origin, g.nx, size_t(g.nx) * g.ny, padded, j1 - j0 + 1, st.k1 - st.k0 + 1,
                          st.peak, ex, 0, ey, ez);
          } else if (extruded_) {
            // The plan mask folded into the x weights, a row of them per y.
            const Sight& sight = sights_[size_t(sight_of_column_[size_t(st.cj) * g.nx + st.ci])];
            int side = 2 * sight.reach + 1;
            masked_x.assign(size_t(padded) * size_t(j1 - j0 + 1), 0.0f);
            for (int j = j0; j <= j1; ++j) {
              const uint8_t* seen = &sight.seen[size_t(j - st.cj + sight.reach) * side +
                                                (st.i0 - st.ci + sight.reach)];
              float* out = &masked_x[size_t(j - j0) * padded];
              for (int i = 0; i < width; ++i) out[i] = seen[i] ? ex[i] : 0.0f;
            }
            add_separable(origin, g.nx, size_t(g.nx) * g.ny, padded, j1 - j0 + 1, st.k1 - st.k0 + 1,
                          st.peak, masked_x.data(), size_t(padded), ey, ez);
          } else {
            const Filament& f = filaments_[index];
            int fi = std::clamp(int(std::floor((f.x - g.origin[0]) / g.cell)), 0, g.nx - 1);
            int fj = std::clamp(int(std::floor((f.y - g.origin[1]) / g.cell)), 0, g.ny - 1);
            int fk = std::clamp(int(std::floor((f.z - g.origin[2]) / g.cell)), 0, g.nz - 1);
            for (int j = j0; j <= j1; ++j) {
              float wy = st.peak * ey_all[j - st.j0];
              for (int k = st.k0; k <= st.k1; ++k) {
                float w = wy * ez[k - st.k0];
                float* row = &frame[g.index(st.i0, j, k)];
                const uint8_t* occ = &occupancy_[g.index(st.i0, j, k)];
                for (int i = 0; i < width; ++i) {
                  if (occ[i] == kCellSolid || !visible(fi, fj, fk, st.i0 + i, j, k)) continue;
                  row[i] += w * ex[i];
                }
              }
            }
          }
        }
      }
    }
  });
}

}  // namespace autogdm

#include "filament_engine.hpp"

#include <algorithm>
#include <cmath>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/parallel.hpp"
#include "autogdm/pipeline/random.hpp"

namespace autogdm {
namespace {

constexpr double kTwoPi = 6.283185307179586;
constexpr double kGravity = 9.80665;

// A counter-based stream: the draws of a filament at a step depend only on (seed, id, step).
class Stream {
 public:
  Stream(uint64_t seed, uint64_t id, uint64_t step) : state_(mix_seed(mix_seed(seed, id), step)) {}
  double uniform() { return double(splitmix64(state_) >> 11) * 0x1.0p-53; }
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u = uniform(), v = uniform();
    double r = std::sqrt(-2 * std::log(1 - u));
    spare_ = r * std::sin(kTwoPi * v);
    has_spare_ = true;
    return r * std::cos(kTwoPi * v);
  }

 private:
  uint64_t state_;
  double spare_ = 0;
  bool has_spare_ = false;
};

constexpr uint64_t kReleaseStream = 0xfeed0000'00000000ULL;

}  // namespace

double air_moles_per_cm3(double temperature_k, double pressure_atm) {
  return pressure_atm / (82.057338 * temperature_k);
}

FilamentEngine::FilamentEngine(const FieldMetadata& wind_meta, FilamentParams params,
                               std::vector<ReleaseSource> sources)
    : grid_(wind_meta.grid), occupancy_(wind_meta.occupancy), p_(params), sources_(std::move(sources)) {
  if (!(p_.dt_s > 0)) throw Error("--dt must be positive");
  if (!(p_.sigma0_cm > 0)) throw Error("--sigma0-cm must be positive");
  if (p_.gamma_cm2_per_s < 0) throw Error("--gamma-cm2-per-s cannot be negative");
  if (p_.diffusivity_m2_per_s < 0) throw Error("--diffusivity cannot be negative");
  if (!(p_.ppm0 > 0)) throw Error("--ppm0 must be positive");
  if (!(p_.cutoff_sigmas > 0)) throw Error("--cutoff-sigmas must be positive");
  if (!(p_.temperature_k > 0) || !(p_.pressure_atm > 0)) throw Error("temperature and pressure must be positive");
  accumulators_.assign(sources_.size(), 0.0);
  for (const ReleaseSource& s : sources_) {
    if (!(s.filaments_per_s > 0)) throw Error("--filaments-per-s must be positive");
  }
  // Q = ppm0 * 1e-6 * n_air * (2 pi)^(3/2) * sigma0^3, in moles (sigma0 in cm).
  moles_per_filament_ = p_.ppm0 * 1e-6 * air_moles_per_cm3(p_.temperature_k, p_.pressure_atm) *
                        std::pow(kTwoPi, 1.5) * std::pow(p_.sigma0_cm, 3);
  const Grid3& g = grid_;
  solid_prefix_.assign(size_t(g.nx + 1) * (g.ny + 1) * (g.nz + 1), 0);
  auto at = [&](int i, int j, int k) -> uint32_t& {
    return solid_prefix_[(size_t(k) * (g.ny + 1) + j) * (g.nx + 1) + i];
  };
  for (int k = 1; k <= g.nz; ++k)
    for (int j = 1; j <= g.ny; ++j)
      for (int i = 1; i <= g.nx; ++i) {
        at(i, j, k) = uint32_t(occupancy_[g.index(i - 1, j - 1, k - 1)] == kCellSolid) + at(i - 1, j, k) +
                      at(i, j - 1, k) + at(i, j, k - 1) - at(i - 1, j - 1, k) - at(i - 1, j, k - 1) -
                      at(i, j - 1, k - 1) + at(i - 1, j - 1, k - 1);
      }
}

void FilamentEngine::plan_substeps(double max_wind_speed) {
  double reach = max_wind_speed * p_.dt_s + 3 * std::sqrt(2 * p_.diffusivity_m2_per_s * p_.dt_s);
  if (p_.buoyancy) reach += std::abs(1 - p_.specific_gravity) * kGravity * p_.buoyancy_time_s * p_.dt_s;
  substeps_ = std::max(1, int(std::ceil(reach / (0.5 * grid_.cell))));
}

bool FilamentEngine::solid_or_outside(int i, int j, int k) const {
  if (i < 0 || j < 0 || k < 0 || i >= grid_.nx || j >= grid_.ny || k >= grid_.nz) return true;
  return occupancy_[grid_.index(i, j, k)] == kCellSolid;
}

uint8_t FilamentEngine::state_at(double x, double y, double z, int& i, int& j, int& k) const {
  i = int(std::floor((x - grid_.origin[0]) / grid_.cell));
  j = int(std::floor((y - grid_.origin[1]) / grid_.cell));
  k = int(std::floor((z - grid_.origin[2]) / grid_.cell));
  if (i < 0 || j < 0 || k < 0 || i >= grid_.nx || j >= grid_.ny || k >= grid_.nz) return kCellSolid;
  return occupancy_[grid_.index(i, j, k)];
}

double FilamentEngine::sigma_m(const Filament& f) const {
  double age = time_s() - f.birth_s;
  return std::sqrt(p_.sigma0_cm * p_.sigma0_cm + p_.gamma_cm2_per_s * std::max(0.0, age)) / 100.0;
}

void FilamentEngine::step(const std::vector<float>& wind) {
  const Grid3& g = grid_;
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
      Filament f{src.shape.position[0], src.shape.position[1], src.shape.position[2], time_s(), next_id_++};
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

  // Move every filament; a removed one gets a NaN x and is dropped below, keeping the order.
  double dt = p_.dt_s / substeps_;
  double walk = std::sqrt(2 * p_.diffusivity_m2_per_s * dt);
  auto wind_at = [&](double x, double y, double z, int c) -> double {
    double u[3] = {(x - g.origin[0]) / g.cell - 0.5, (y - g.origin[1]) / g.cell - 0.5,
                   (z - g.origin[2]) / g.cell - 0.5};
    int n[3] = {g.nx, g.ny, g.nz};
    if (!p_.trilinear_wind) {
      int i = std::clamp(int(std::floor(u[0] + 0.5)), 0, g.nx - 1);
      int j = std::clamp(int(std::floor(u[1] + 0.5)), 0, g.ny - 1);
      int k = std::clamp(int(std::floor(u[2] + 0.5)), 0, g.nz - 1);
      return wind[3 * g.index(i, j, k) + c];
    }
    int lo[3];
    double w[3];
    for (int a = 0; a < 3; ++a) {
      double v = std::clamp(u[a], 0.0, double(n[a] - 1));
      lo[a] = std::min(int(v), std::max(n[a] - 2, 0));
      w[a] = n[a] > 1 ? v - lo[a] : 0;
    }
    double sum = 0;
    for (int dk = 0; dk < 2; ++dk)
      for (int dj = 0; dj < 2; ++dj)
        for (int di = 0; di < 2; ++di) {
          double weight = (di ? w[0] : 1 - w[0]) * (dj ? w[1] : 1 - w[1]) * (dk ? w[2] : 1 - w[2]);
          if (weight == 0) continue;
          int i = std::min(lo[0] + di, g.nx - 1), j = std::min(lo[1] + dj, g.ny - 1), k = std::min(lo[2] + dk, g.nz - 1);
          sum += weight * wind[3 * g.index(i, j, k) + c];
        }
    return sum;
  };
  std::vector<uint8_t> removed(filaments_.size(), 0);
  int threads = std::max(1, p_.threads);
  size_t n = filaments_.size();
  run_threads(threads, [&](int t) {
    size_t begin = n * size_t(t) / size_t(threads), end = n * size_t(t + 1) / size_t(threads);
    for (size_t f = begin; f < end; ++f) {
      Filament& fil = filaments_[f];
      Stream noise(p_.seed, fil.id, steps_);
      for (int s = 0; s < substeps_; ++s) {
        double d[3] = {wind_at(fil.x, fil.y, fil.z, 0) * dt + walk * noise.normal(),
                       wind_at(fil.x, fil.y, fil.z, 1) * dt + walk * noise.normal(),
                       wind_at(fil.x, fil.y, fil.z, 2) * dt + walk * noise.normal()};
        if (p_.buoyancy) {
          double sigma_ratio = p_.sigma0_cm / 100.0 / sigma_m(fil);
          double mole_fraction = p_.ppm0 * 1e-6 * sigma_ratio * sigma_ratio * sigma_ratio;
          d[2] += kGravity * (1 - p_.specific_gravity) * mole_fraction * p_.buoyancy_time_s * dt;
        }
        double pos[3] = {fil.x + d[0], fil.y + d[1], fil.z + d[2]};
        int i, j, k;
        uint8_t state = state_at(pos[0], pos[1], pos[2], i, j, k);
        if (state == kCellSolid) {
          // Slide: keep the components of the move that do not enter a wall.
          pos[0] = fil.x;
          pos[1] = fil.y;
          pos[2] = fil.z;
          for (int a = 0; a < 3; ++a) {
            double trial[3] = {pos[0], pos[1], pos[2]};
            trial[a] += d[a];
            uint8_t s_a = state_at(trial[0], trial[1], trial[2], i, j, k);
            if (s_a != kCellSolid) {
              pos[a] = trial[a];
              if (s_a == kCellOutlet) state = kCellOutlet;
            }
          }
          if (state != kCellOutlet) state = kCellFree;
        }
        fil.x = pos[0];
        fil.y = pos[1];
        fil.z = pos[2];
        if (state == kCellOutlet) {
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

bool FilamentEngine::box_has_solid(int i0, int i1, int j0, int j1, int k0, int k1) const {
  const Grid3& g = grid_;
  auto at = [&](int i, int j, int k) { return int64_t(solid_prefix_[(size_t(k) * (g.ny + 1) + j) * (g.nx + 1) + i]); };
  ++i1;
  ++j1;
  ++k1;
  int64_t sum = at(i1, j1, k1) - at(i0, j1, k1) - at(i1, j0, k1) - at(i1, j1, k0) + at(i0, j0, k1) + at(i0, j1, k0) +
                at(i1, j0, k0) - at(i0, j0, k0);
  return sum > 0;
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

std::vector<float> FilamentEngine::render() const {
  const Grid3& g = grid_;
  std::vector<float> frame(g.cells(), 0.0f);
  // Rows of y are dealt to threads in fixed bands; within a band, filaments add in their order,
  // so every cell's sum is the same whatever the thread count.
  constexpr int kBand = 4;
  int bands = (g.ny + kBand - 1) / kBand;
  int threads = std::max(1, p_.threads);
  double now = time_s();
  run_threads(threads, [&](int t) {
    std::vector<double> ex, ey, ez;
    for (int band = t; band < bands; band += threads) {
      int row0 = band * kBand, row1 = std::min(g.ny, row0 + kBand) - 1;
      for (const Filament& f : filaments_) {
        double age = std::max(0.0, now - f.birth_s);
        double sigma = std::sqrt(p_.sigma0_cm * p_.sigma0_cm + p_.gamma_cm2_per_s * age) / 100.0;
        double reach = p_.cutoff_sigmas * sigma;
        auto range = [&](double centre, double origin, int count, int& lo, int& hi) {
          lo = std::max(0, int(std::ceil((centre - reach - origin) / g.cell - 0.5)));
          hi = std::min(count - 1, int(std::floor((centre + reach - origin) / g.cell - 0.5)));
        };
        int i0, i1, j0, j1, k0, k1;
        range(f.y, g.origin[1], g.ny, j0, j1);
        if (j1 < row0 || j0 > row1 || j0 > j1) continue;
        range(f.x, g.origin[0], g.nx, i0, i1);
        range(f.z, g.origin[2], g.nz, k0, k1);
        if (i0 > i1 || k0 > k1) continue;
        double inv = 1.0 / (2 * sigma * sigma);
        auto weights = [&](std::vector<double>& w, int lo, int hi, double centre, double origin) {
          w.resize(size_t(hi - lo + 1));
          for (int c = lo; c <= hi; ++c) {
            double d = origin + (c + 0.5) * g.cell - centre;
            w[size_t(c - lo)] = std::exp(-d * d * inv);
          }
        };
        weights(ex, i0, i1, f.x, g.origin[0]);
        weights(ey, j0, j1, f.y, g.origin[1]);
        weights(ez, k0, k1, f.z, g.origin[2]);
        double peak = p_.ppm0 * std::pow(p_.sigma0_cm / 100.0 / sigma, 3);
        bool walls_near = box_has_solid(i0, i1, j0, j1, k0, k1);
        int fi = std::clamp(int(std::floor((f.x - g.origin[0]) / g.cell)), 0, g.nx - 1);
        int fj = std::clamp(int(std::floor((f.y - g.origin[1]) / g.cell)), 0, g.ny - 1);
        int fk = std::clamp(int(std::floor((f.z - g.origin[2]) / g.cell)), 0, g.nz - 1);
        for (int k = k0; k <= k1; ++k) {
          double wz = peak * ez[size_t(k - k0)];
          for (int j = std::max(j0, row0); j <= std::min(j1, row1); ++j) {
            double wyz = wz * ey[size_t(j - j0)];
            float* row = &frame[g.index(0, j, k)];
            const uint8_t* occ = &occupancy_[g.index(0, j, k)];
            for (int i = i0; i <= i1; ++i) {
              if (walls_near && (occ[i] == kCellSolid || !visible(fi, fj, fk, i, j, k))) continue;
              row[i] += float(wyz * ex[size_t(i - i0)]);
            }
          }
        }
      }
    }
  });
  return frame;
}

}  // namespace autogdm

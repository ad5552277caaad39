#include "sim/world.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <fstream>
#include <queue>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/sha256.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

// Index and weight of the lower of the two cell centres around coordinate u (in cells), with
// FieldSampler's clamping: outside the centres the nearest edge value.
void lower_and_weight(double u, int n, int& lo, double& w) {
  double c = std::clamp(u, 0.0, double(n - 1));
  lo = std::min(int(std::floor(c)), std::max(n - 2, 0));
  w = n > 1 ? c - lo : 0.0;
}

}  // namespace

std::vector<WallSegment> read_line_walls(const fs::path& path) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be read");
  std::string line;
  std::vector<WallSegment> out;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    if (number == 1 && line.rfind("x0", 0) == 0) continue;  // the header
    if (line.empty()) continue;
    std::vector<double> v;
    std::string where = path.string() + ":" + std::to_string(number);
    size_t pos = 0;
    for (;;) {
      size_t comma = line.find(',', pos);
      std::string field =
          line.substr(pos, comma == std::string::npos ? std::string::npos : comma - pos);
      while (!field.empty() && (field.back() == '\r' || field.back() == ' ')) field.pop_back();
      v.push_back(parse_double(field, where));
      if (comma == std::string::npos) break;
      pos = comma + 1;
    }
    if (v.size() != 4)
      throw Error(path.string() + ":" + std::to_string(number) +
                  ": expected 4 numbers x0,y0,x1,y1");
    out.push_back({{v[0], v[1]}, {v[2], v[3]}});
  }
  if (out.empty()) throw Error(path.string() + ": holds no wall segments");
  try {
    WallMap check(out, kSwarmulatorMargin);
  } catch (const Error& e) {
    throw Error(path.string() + ": " + e.what());
  }
  return out;
}

void read_spawns(const fs::path& path, std::vector<Spawn>& spawns, std::vector<Vec2>& candidates) {
  Json j = read_json_file(path);
  try {
    for (const Json& s : j.value("spawns", Json::array()))
      spawns.push_back(
          {{s.at("x").get<double>(), s.at("y").get<double>()}, s.at("heading_rad").get<double>()});
    for (const Json& c : j.value("candidates", Json::array()))
      candidates.push_back({c.at(0).get<double>(), c.at(1).get<double>()});
  } catch (const Json::exception& e) {
    throw Error(path.string() +
                ": not a spawn list {\"spawns\": [{\"x\", \"y\", \"heading_rad\"}], "
                "\"candidates\": [[x, y]]}: " +
                e.what());
  }
  if (spawns.empty() && candidates.empty()) throw Error(path.string() + ": holds no spawns");
}

FieldSlice::FieldSlice(const FieldFile& file, double z, int components) : components_(components) {
  const Grid3& g = file.meta().grid;
  nx_ = g.nx;
  ny_ = g.ny;
  cell_ = g.cell;
  origin_ = {g.origin[0], g.origin[1]};
  times_ = file.times();
  int k0;
  double wz;
  lower_and_weight((z - g.origin[2]) / g.cell - 0.5, g.nz, k0, wz);
  int k1 = std::min(k0 + 1, g.nz - 1);
  int stride = file.meta().components();
  for (size_t f = 0; f < file.frame_count(); ++f) {
    std::vector<float> frame = file.read_frame(f);
    std::vector<float> slice(size_t(nx_) * ny_ * components_);
    for (int j = 0; j < ny_; ++j) {
      for (int i = 0; i < nx_; ++i) {
        for (int c = 0; c < components_; ++c) {
          double lo = frame[g.index(i, j, k0) * stride + c];
          double hi = frame[g.index(i, j, k1) * stride + c];
          slice[(size_t(j) * nx_ + i) * components_ + c] = float((1 - wz) * lo + wz * hi);
        }
      }
    }
    frames_.push_back(std::move(slice));
  }
}

float FieldSlice::at(size_t k, double x, double y, int c) const {
  const std::vector<float>& f = frames_[k];
  int i0, j0;
  double wx, wy;
  lower_and_weight((x - origin_.x) / cell_ - 0.5, nx_, i0, wx);
  lower_and_weight((y - origin_.y) / cell_ - 0.5, ny_, j0, wy);
  int i1 = std::min(i0 + 1, nx_ - 1), j1 = std::min(j0 + 1, ny_ - 1);
  auto v = [&](int i, int j) { return double(f[(size_t(j) * nx_ + i) * components_ + c]); };
  double bottom = (1 - wx) * v(i0, j0) + wx * v(i1, j0);
  double top = (1 - wx) * v(i0, j1) + wx * v(i1, j1);
  return float((1 - wy) * bottom + wy * top);
}

float FieldSlice::at_time(double t, bool linear, double x, double y, int c) const {
  auto after = std::upper_bound(times_.begin(), times_.end(), t);
  size_t k1 = size_t(after - times_.begin());
  size_t k0 = k1 == 0 ? 0 : k1 - 1;
  float a = at(k0, x, y, c);
  if (!linear || k1 == 0 || k1 >= times_.size()) return a;
  double w = (t - times_[k0]) / (times_[k1] - times_[k0]);
  return float((1 - w) * a + w * at(k1, x, y, c));
}

float FieldSlice::cell_at_time(double t, double x, double y, int c) const {
  auto after = std::upper_bound(times_.begin(), times_.end(), t);
  size_t k = after == times_.begin() ? 0 : size_t(after - times_.begin()) - 1;
  int i = std::clamp(int(std::floor((x - origin_.x) / cell_)), 0, nx_ - 1);
  int j = std::clamp(int(std::floor((y - origin_.y) / cell_)), 0, ny_ - 1);
  return frames_[k][(size_t(j) * nx_ + i) * components_ + c];
}

std::vector<float> FieldSlice::time_average() const {
  std::vector<double> sum(size_t(nx_) * ny_, 0.0);
  for (const auto& f : frames_)
    for (size_t n = 0; n < sum.size(); ++n) sum[n] += f[n * components_];
  std::vector<float> mean(sum.size());
  for (size_t n = 0; n < sum.size(); ++n)
    mean[n] = float(sum[n] / std::max<size_t>(1, frames_.size()));
  return mean;
}

bool World::in_region(Vec2 p) const {
  int i = int(std::floor((p.x - origin.x) / cell)), j = int(std::floor((p.y - origin.y) / cell));
  return i >= 0 && j >= 0 && i < nx && j < ny && region[size_t(j) * nx + i];
}

double World::shortest_path(Vec2 p) const {
  int i = int(std::floor((p.x - origin.x) / cell)), j = int(std::floor((p.y - origin.y) / cell));
  if (i < 0 || j < 0 || i >= nx || j >= ny) return -1;
  double d = path_to_source[size_t(j) * nx + i];
  if (d < 0) return -1;
  // The grid path runs between cell centres: add the straight bits at both ends.
  return d + norm(p - cell_centre(i, j));
}

World load_world(const fs::path& path, const WorldOptions& options) {
  World w;
  w.gas_path = fs::is_directory(path) ? path / "gas.h5" : path;
  fs::path folder = w.gas_path.parent_path();
  w.name = fs::is_directory(path) ? fs::absolute(path).lexically_normal().filename().string()
                                  : w.gas_path.stem().string();
  if (w.name.empty())
    w.name = fs::absolute(path).lexically_normal().parent_path().filename().string();
  if (!fs::exists(w.gas_path))
    throw Error(w.gas_path.string() + ": no gas.h5 (run autogdm disperse)");
  FieldFile gas(w.gas_path);
  const FieldMetadata& meta = gas.meta();
  if (meta.kind != FieldKind::kGas)
    throw Error(w.gas_path.string() + ": is a wind file, not a gas file");
  if (meta.sources.empty()) throw Error(w.gas_path.string() + ": names no gas source");
  if (gas.frame_count() == 0) throw Error(w.gas_path.string() + ": holds no frames");
  w.gas_sha256 = sha256_file_hex(w.gas_path);
  w.gas_name = meta.gas;
  const Grid3& g = meta.grid;
  w.nx = g.nx;
  w.ny = g.ny;
  w.cell = g.cell;
  w.origin = {g.origin[0], g.origin[1]};
  w.source = {meta.sources[0].position[0], meta.sources[0].position[1]};
  w.source_z = meta.sources[0].position[2];
  w.flight_height = options.flight_height >= 0 ? options.flight_height : w.source_z;
  double top = g.origin[2] + g.nz * g.cell;
  if (w.flight_height < g.origin[2] || w.flight_height >= top) {
    throw Error(w.gas_path.string() + ": flight height " + format_number(w.flight_height) +
                " m is outside the field's 0 .. " + format_number(top) + " m");
  }
  int k = std::clamp(int(std::floor((w.flight_height - g.origin[2]) / g.cell)), 0, g.nz - 1);
  w.solid.resize(size_t(w.nx) * w.ny);
  for (int j = 0; j < w.ny; ++j)
    for (int i = 0; i < w.nx; ++i)
      w.solid[size_t(j) * w.nx + i] = meta.occupancy[g.index(i, j, k)] == kCellSolid;
  w.arena_min = w.origin;
  w.arena_max = w.origin + Vec2{w.nx * w.cell, w.ny * w.cell};
  fs::path lines_path = folder / "line_walls.csv";
  if (options.walls != "auto" && options.walls != "cells" && options.walls != "lines")
    throw Error("--walls must be auto, cells or lines, not '" + options.walls + "'");
  if (options.walls == "lines" && !fs::exists(lines_path))
    throw Error(lines_path.string() + ": missing (--walls lines needs an imported environment)");
  if (options.walls != "cells" && fs::exists(lines_path)) {
    std::vector<WallSegment> segments = read_line_walls(lines_path);
    w.arena_min = w.arena_max = segments.front().a;
    for (const WallSegment& s : segments) {
      for (Vec2 p : {s.a, s.b}) {
        w.arena_min = {std::min(w.arena_min.x, p.x), std::min(w.arena_min.y, p.y)};
        w.arena_max = {std::max(w.arena_max.x, p.x), std::max(w.arena_max.y, p.y)};
      }
    }
    w.walls = WallMap(std::move(segments), kSwarmulatorMargin);
    w.line_walls = true;
  } else {
    w.walls = WallMap(w.solid, w.nx, w.ny, w.cell, w.origin);
  }
  fs::path spawns_path = folder / "spawns.json";
  if (fs::exists(spawns_path)) read_spawns(spawns_path, w.env_spawns, w.spawn_candidates);

  int si = int(std::floor((w.source.x - w.origin.x) / w.cell));
  int sj = int(std::floor((w.source.y - w.origin.y) / w.cell));
  if (si < 0 || sj < 0 || si >= w.nx || sj >= w.ny || w.solid[size_t(sj) * w.nx + si]) {
    throw Error(w.gas_path.string() + ": the source at (" + format_number(w.source.x) + ", " +
                format_number(w.source.y) + ") m is inside a wall at the flight height " +
                format_number(w.flight_height) + " m");
  }
  // The source's free region (4-connected) and Dijkstra distances over it, 8-connected without
  // cutting corners: the shortest feasible path on the grid.
  w.region.assign(w.solid.size(), 0);
  w.path_to_source.assign(w.solid.size(), -1);
  using Item = std::pair<double, size_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  size_t start = size_t(sj) * w.nx + si;
  std::deque<size_t> flood{start};
  w.region[start] = 1;
  while (!flood.empty()) {
    size_t c = flood.front();
    flood.pop_front();
    int i = int(c % w.nx), j = int(c / w.nx);
    const int di[4] = {1, -1, 0, 0}, dj[4] = {0, 0, 1, -1};
    for (int n = 0; n < 4; ++n) {
      int a = i + di[n], b = j + dj[n];
      if (a < 0 || b < 0 || a >= w.nx || b >= w.ny) continue;
      size_t m = size_t(b) * w.nx + a;
      if (w.solid[m] || w.region[m]) continue;
      w.region[m] = 1;
      flood.push_back(m);
    }
  }
  w.path_to_source[start] = norm(w.source - w.cell_centre(si, sj));
  queue.push({w.path_to_source[start], start});
  while (!queue.empty()) {
    auto [d, c] = queue.top();
    queue.pop();
    if (d > w.path_to_source[c]) continue;
    int i = int(c % w.nx), j = int(c / w.nx);
    for (int dj = -1; dj <= 1; ++dj) {
      for (int di = -1; di <= 1; ++di) {
        if (!di && !dj) continue;
        int a = i + di, b = j + dj;
        if (a < 0 || b < 0 || a >= w.nx || b >= w.ny) continue;
        size_t m = size_t(b) * w.nx + a;
        if (!w.region[m]) continue;
        if (di && dj && (!w.region[size_t(j) * w.nx + a] || !w.region[size_t(b) * w.nx + i]))
          continue;  // no squeezing between two diagonal walls
        double nd = d + w.cell * (di && dj ? M_SQRT2 : 1.0);
        if (w.path_to_source[m] < 0 || nd < w.path_to_source[m]) {
          w.path_to_source[m] = nd;
          queue.push({nd, m});
        }
      }
    }
  }

  w.gas = FieldSlice(gas, w.flight_height, 1);
  w.gas_end = gas.times().back();
  fs::path wind_path = folder / "wind.h5";
  if (options.anemometer && fs::exists(wind_path)) {
    FieldFile wind(wind_path);
    if (wind.meta().kind != FieldKind::kWind)
      throw Error(wind_path.string() + ": is a gas file, not a wind file");
    if (!(wind.meta().grid == g)) {
      throw Error(wind_path.string() + ": its grid differs from " + w.gas_path.string() + "'s");
    }
    w.wind = FieldSlice(wind, w.flight_height, 2);
  }
  return w;
}

}  // namespace autogdm

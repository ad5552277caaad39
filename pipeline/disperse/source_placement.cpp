#include "source_placement.hpp"

#include <cmath>
#include <sstream>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/pipeline/random.hpp"

namespace autogdm {
namespace {

std::vector<double> numbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream parts(text);
  std::string item;
  while (std::getline(parts, item, ',')) out.push_back(parse_double(item, what));
  return out;
}

// Free cells 6-connected to an outlet cell (or, with no outlet, the largest free region).
std::vector<uint8_t> reachable(const FieldMetadata& m) {
  const Grid3& g = m.grid;
  std::vector<int> label(g.cells(), -1);
  std::vector<size_t> stack, sizes;
  std::vector<bool> has_outlet;
  for (size_t start = 0; start < g.cells(); ++start) {
    if (label[start] >= 0 || m.occupancy[start] == kCellSolid) continue;
    int id = int(sizes.size());
    sizes.push_back(0);
    has_outlet.push_back(false);
    label[start] = id;
    stack.push_back(start);
    while (!stack.empty()) {
      size_t c = stack.back();
      stack.pop_back();
      ++sizes[size_t(id)];
      if (m.occupancy[c] == kCellOutlet) has_outlet[size_t(id)] = true;
      g.for_each_face_neighbour(c, [&](size_t n) {
        if (label[n] >= 0 || m.occupancy[n] == kCellSolid) return;
        label[n] = id;
        stack.push_back(n);
      });
    }
  }
  int best = -1;
  for (int id = 0; id < int(sizes.size()); ++id) {
    auto better = [&](int a, int b) {
      if (has_outlet[size_t(a)] != has_outlet[size_t(b)]) return bool(has_outlet[size_t(a)]);
      return sizes[size_t(a)] > sizes[size_t(b)];
    };
    if (best < 0 || better(id, best)) best = id;
  }
  std::vector<uint8_t> out(g.cells(), 0);
  for (size_t c = 0; c < g.cells(); ++c) out[c] = label[c] == best && best >= 0;
  return out;
}

void check_inside(const GasSource& s, const FieldMetadata& m, const std::string& item) {
  const Grid3& g = m.grid;
  int idx[3];
  int n[3] = {g.nx, g.ny, g.nz};
  for (int a = 0; a < 3; ++a) {
    idx[a] = int(std::floor((s.position[a] - g.origin[a]) / g.cell));
    if (idx[a] < 0 || idx[a] >= n[a]) {
      throw Error("--sources '" + item + "': the position is outside the domain (" +
                  format_number(g.origin[a]) + " .. " + format_number(g.origin[a] + n[a] * g.cell) +
                  " m along " + std::string(1, "xyz"[a]) + ")");
    }
  }
  if (m.occupancy[g.index(idx[0], idx[1], idx[2])] == kCellSolid) {
    throw Error("--sources '" + item + "': the position is inside a wall");
  }
}

}  // namespace

std::vector<GasSource> place_sources(const std::string& spec, const FieldMetadata& wind,
                                     double height, double clearance, uint64_t seed) {
  std::vector<GasSource> sources;
  std::stringstream items(spec);
  std::string item;
  int random_count = 0;
  while (std::getline(items, item, ';')) {
    if (item.empty()) continue;
    std::string kind = item.substr(0, item.find(':'));
    std::string args = item.find(':') == std::string::npos ? "" : item.substr(item.find(':') + 1);
    if (kind == "random") {
      random_count += args.empty() ? 1 : int(parse_integer(args, "--sources random:N"));
      continue;
    }
    std::vector<double> v = numbers(args, "--sources " + kind);
    GasSource s;
    s.shape = kind;
    size_t expected = kind == "point" ? 3 : kind == "sphere" ? 4 : kind == "box" ? 6 : 0;
    if (expected == 0) throw Error("--sources: '" + kind + "' is not point, sphere, box or random");
    if (v.size() != expected) {
      throw Error("--sources '" + item + "': " + kind + " needs " + std::to_string(expected) +
                  " numbers");
    }
    s.position = {v[0], v[1], v[2]};
    if (kind == "sphere") s.size = {v[3], 0, 0};
    if (kind == "box") s.size = {v[3], v[4], v[5]};
    if (s.size[0] < 0 || s.size[1] < 0 || s.size[2] < 0)
      throw Error("--sources '" + item + "': negative size");
    check_inside(s, wind, item);
    sources.push_back(s);
  }
  if (random_count > 0) {
    const Grid3& g = wind.grid;
    int k = int(std::floor((height - g.origin[2]) / g.cell));
    if (k < 0 || k >= g.nz) {
      throw Error("--source-height " + format_number(height) + " m is outside the domain's height");
    }
    std::vector<uint8_t> ok = reachable(wind);
    int r = int(std::ceil(clearance / g.cell - 1e-9));
    std::vector<size_t> candidates;
    for (int j = 0; j < g.ny; ++j)
      for (int i = 0; i < g.nx; ++i) {
        if (!ok[g.index(i, j, k)] || wind.occupancy[g.index(i, j, k)] != kCellFree) continue;
        bool clear = true;
        for (int b = j - r; b <= j + r && clear; ++b)
          for (int a = i - r; a <= i + r && clear; ++a) {
            clear = a >= 0 && b >= 0 && a < g.nx && b < g.ny &&
                    wind.occupancy[g.index(a, b, k)] == kCellFree;
          }
        if (clear) candidates.push_back(g.index(i, j, 0));
      }
    if (candidates.empty()) {
      throw Error("no free place for a random source at " + format_number(height) + " m with " +
                  format_number(clearance) + " m clearance from walls");
    }
    Rng rng(mix_seed(seed, 0x50c0));
    for (int n = 0; n < random_count; ++n) {
      size_t c = candidates[size_t(rng.uniform_int(0, int64_t(candidates.size()) - 1))];
      int i = int(c % g.nx), j = int(c / g.nx % g.ny);
      sources.push_back(
          {"point",
           {g.origin[0] + (i + 0.5) * g.cell, g.origin[1] + (j + 0.5) * g.cell, height},
           {}});
    }
  }
  if (sources.empty()) throw Error("--sources '" + spec + "' names no source");
  return sources;
}

}  // namespace autogdm

#include "swarmulator_import.hpp"

#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/formats/sha256.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

// Little-endian reads with bounds checks, naming the file and the offset on failure.
class BinaryReader {
 public:
  BinaryReader(std::string bytes, fs::path path) : b_(std::move(bytes)), path_(std::move(path)) {}
  template <class T>
  T get(const char* what) {
    need(sizeof(T), what);
    T v;
    std::memcpy(&v, b_.data() + o_, sizeof(T));
    o_ += sizeof(T);
    return v;
  }
  template <class T>
  std::vector<T> vector(const char* what) {
    uint64_t n = get<uint64_t>(what);
    if (n > (b_.size() - o_) / sizeof(T))
      throw Error(path_.string() + ": " + what + " claims " + std::to_string(n) +
                  " values at byte " + std::to_string(o_) +
                  ", more than the file holds (truncated?)");
    std::vector<T> v(n);
    if (n) std::memcpy(v.data(), b_.data() + o_, n * sizeof(T));
    o_ += n * sizeof(T);
    return v;
  }
  size_t offset() const { return o_; }
  size_t size() const { return b_.size(); }
  const fs::path& path() const { return path_; }

 private:
  void need(size_t n, const char* what) const {
    if (b_.size() - o_ < n)
      throw Error(path_.string() + ": ends at byte " + std::to_string(b_.size()) + " inside " +
                  what + " (truncated?)");
  }
  std::string b_;
  fs::path path_;
  size_t o_ = 0;
};

std::string inflate_file(const fs::path& path) {
  std::string in = read_file_bytes(path), out;
  z_stream z{};
  if (inflateInit(&z) != Z_OK) throw Error(path.string() + ": zlib cannot start");
  z.next_in = reinterpret_cast<Bytef*>(in.data());
  z.avail_in = uInt(in.size());
  char buffer[1 << 16];
  int rc;
  do {
    z.next_out = reinterpret_cast<Bytef*>(buffer);
    z.avail_out = sizeof buffer;
    rc = inflate(&z, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) {
      inflateEnd(&z);
      throw Error(path.string() + ": not a zlib-compressed GADEN frame (" +
                  (z.msg ? z.msg : "zlib error " + std::to_string(rc)) + ")");
    }
    out.append(buffer, sizeof buffer - z.avail_out);
  } while (rc != Z_STREAM_END && (z.avail_in > 0 || z.avail_out == 0));
  inflateEnd(&z);
  if (rc != Z_STREAM_END) throw Error(path.string() + ": the zlib stream ends early (truncated?)");
  return out;
}

std::vector<double> numbers_after_label(const std::string& line) {
  std::istringstream ss(line);
  std::string word;
  ss >> word;  // the label
  std::vector<double> v;
  while (ss >> word) v.push_back(parse_double(word, "GADEN header"));
  return v;
}

struct WallsFile {
  std::vector<std::array<double, 4>> segments;
  double x_min = 1e300, x_max = -1e300, y_min = 1e300, y_max = -1e300;
};

// Whitespace-separated numbers, `columns` per non-empty line; each row with its line number.
std::vector<std::pair<int, std::vector<double>>> read_rows(const fs::path& path, size_t columns,
                                                           const std::string& expected) {
  std::ifstream in(path);
  if (!in) throw Error(path.string() + ": cannot be read");
  std::vector<std::pair<int, std::vector<double>>> rows;
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    std::istringstream ss(line);
    std::vector<double> v;
    std::string word;
    std::string where = path.string() + ":" + std::to_string(number);
    while (ss >> word) v.push_back(parse_double(word, where));
    if (v.empty()) continue;
    if (v.size() != columns)
      throw Error(where + ": expected " + expected + ", got " + std::to_string(v.size()) +
                  " numbers");
    rows.push_back({number, v});
  }
  return rows;
}

WallsFile read_walls(const fs::path& path) {
  if (!fs::exists(path)) throw Error(path.string() + ": missing (the environment's wall segments)");
  WallsFile w;
  for (const auto& [number, v] : read_rows(path, 4, "x0 y0 x1 y1")) {
    if (v[0] != v[2] && v[1] != v[3])
      throw Error(path.string() + ":" + std::to_string(number) +
                  ": a diagonal wall segment (only horizontal and vertical ones are supported)");
    w.segments.push_back({v[0], v[1], v[2], v[3]});
    w.x_min = std::min({w.x_min, v[0], v[2]});
    w.x_max = std::max({w.x_max, v[0], v[2]});
    w.y_min = std::min({w.y_min, v[1], v[3]});
    w.y_max = std::max({w.y_max, v[1], v[3]});
  }
  if (w.segments.empty()) throw Error(path.string() + ": holds no wall segments");
  if (!(w.x_max > w.x_min) || !(w.y_max > w.y_min))
    throw Error(path.string() + ": the walls enclose no area");
  return w;
}

// Solid cells from AutoGDM's walls: a cell is solid when wall lines run along both of its
// horizontal edges, or along both of its vertical edges (AutoGDM draws the outer wall as lines
// 0.1 m apart), when a line runs through its inside, or when it is beside a single line. The
// cells matter for the free region, spawns and shortest paths; lasers and moves use the lines.
OccupancyGrid rasterize(const WallsFile& w, int nx, int ny, double cell) {
  std::vector<uint8_t> h(size_t(nx) * (ny + 1), 0), v(size_t(ny) * (nx + 1), 0);
  OccupancyGrid grid(nx, ny, 1);
  auto cover = [&](double lo, double hi, double origin, int n, int& first, int& last) {
    first = std::max(0, int(std::ceil((std::min(lo, hi) - origin) / cell - 0.5 - 1e-6)));
    last = std::min(n - 1, int(std::floor((std::max(lo, hi) - origin) / cell - 0.5 + 1e-6)));
  };
  for (const auto& s : w.segments) {
    bool horizontal = s[1] == s[3];
    double across = horizontal ? (s[1] - w.y_min) / cell : (s[0] - w.x_min) / cell;
    int boundary = int(std::lround(across));
    int first, last;
    if (horizontal)
      cover(s[0], s[2], w.x_min, nx, first, last);
    else
      cover(s[1], s[3], w.y_min, ny, first, last);
    bool on_edge = std::abs(across - boundary) < 0.02;
    for (int k = first; k <= last; ++k) {
      if (on_edge) {
        if (horizontal && boundary >= 0 && boundary <= ny) h[size_t(boundary) * nx + k] = 1;
        if (!horizontal && boundary >= 0 && boundary <= nx) v[size_t(boundary) * ny + k] = 1;
      } else {
        int inside = int(std::floor(across));
        if (horizontal && inside >= 0 && inside < ny) grid.at(k, inside) = 0;
        if (!horizontal && inside >= 0 && inside < nx) grid.at(inside, k) = 0;
      }
    }
  }
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      bool rows = h[size_t(j) * nx + i] && h[size_t(j + 1) * nx + i];
      bool cols = v[size_t(i) * ny + j] && v[size_t(i + 1) * ny + j];
      if (rows || cols) grid.at(i, j) = 0;
    }
  }
  // A single line (AutoGDM's inner walls and box outlines have no thickness) closes the cell on
  // its lower (left) side, or the upper (right) one at the grid's edge, unless a cell beside it
  // is solid already.
  OccupancyGrid paired = grid;
  for (int b = 0; b <= ny; ++b) {
    for (int i = 0; i < nx; ++i) {
      if (!h[size_t(b) * nx + i]) continue;
      bool below = b > 0 && !paired.is_free(i, b - 1), above = b < ny && !paired.is_free(i, b);
      if (!below && !above) grid.at(i, b > 0 ? b - 1 : b) = 0;
    }
  }
  for (int b = 0; b <= nx; ++b) {
    for (int j = 0; j < ny; ++j) {
      if (!v[size_t(b) * ny + j]) continue;
      bool left = b > 0 && !paired.is_free(b - 1, j), right = b < nx && !paired.is_free(b, j);
      if (!left && !right) grid.at(b > 0 ? b - 1 : b, j) = 0;
    }
  }
  return grid;
}

std::string segments_csv(const WallsFile& w) {
  std::string csv = "x0_m,y0_m,x1_m,y1_m\n";
  for (const auto& s : w.segments)
    csv += format_number(s[0]) + "," + format_number(s[1]) + "," + format_number(s[2]) + "," +
           format_number(s[3]) + "\n";
  return csv;
}

}  // namespace

SwarmulatorGas read_swarmulator_gas_bin(const fs::path& path) {
  BinaryReader r(read_file_bytes(path), path);
  SwarmulatorGas g;
  r.get<uint32_t>("the archive's class version");
  r.get<uint32_t>("Gasdata's class version");
  int num_it = r.get<int32_t>("num_it");
  r.get<uint64_t>("bmp_header_size");
  std::vector<float> source = r.vector<float>("source_location");
  std::vector<float> env_min = r.vector<float>("env_min");
  r.vector<float>("env_max");
  std::vector<float> cell_sizes = r.vector<float>("cell_sizes");
  std::vector<int32_t> numcells = r.vector<int32_t>("numcells");
  if (source.size() != 3 || numcells.size() != 3 || numcells[0] < 1 || numcells[1] < 1 ||
      numcells[0] > 100000 || numcells[1] > 100000 || env_min.size() != 3 || cell_sizes.size() != 3)
    throw Error(path.string() + ": not a Swarmulator gas_data.bin (source_location has " +
                std::to_string(source.size()) + " values, env_min " +
                std::to_string(env_min.size()) + ", cell_sizes " +
                std::to_string(cell_sizes.size()) + ", numcells " +
                std::to_string(numcells.size()) + "; 3 each)");
  g.source = {source[0], source[1], source[2]};
  g.env_min = {env_min[0], env_min[1], env_min[2]};
  g.cell_size = {cell_sizes[0], cell_sizes[1]};
  g.nx = numcells[0];
  g.ny = numcells[1];
  uint64_t frames = r.get<uint64_t>("gas_data's frame count");
  if (frames == 0 || frames > 1000000)
    throw Error(path.string() + ": gas_data holds " + std::to_string(frames) + " frames");
  for (uint64_t f = 0; f < frames; ++f) {
    uint64_t columns = r.get<uint64_t>("a frame's column count");
    if (columns != uint64_t(g.nx))
      throw Error(path.string() + ": frame " + std::to_string(f) + " has " +
                  std::to_string(columns) + " columns, numcells says " + std::to_string(g.nx));
    std::vector<int> frame(size_t(g.nx) * g.ny);
    for (int i = 0; i < g.nx; ++i) {
      std::vector<int32_t> column = r.vector<int32_t>("a frame's column");
      if (column.size() != size_t(g.ny))
        throw Error(path.string() + ": frame " + std::to_string(f) + " column " +
                    std::to_string(i) + " has " + std::to_string(column.size()) +
                    " cells, numcells says " + std::to_string(g.ny));
      for (int j = 0; j < g.ny; ++j) {
        if (column[size_t(j)] < 0)
          throw Error(path.string() + ": frame " + std::to_string(f) + " has a negative gas value");
        frame[size_t(j) * g.nx + i] = column[size_t(j)];
      }
    }
    g.frames.push_back(std::move(frame));
  }
  r.vector<int32_t>("max_gas");
  if (r.offset() != r.size())
    throw Error(path.string() + ": " + std::to_string(r.size() - r.offset()) +
                " bytes follow the gas data (not a Swarmulator gas_data.bin?)");
  (void)num_it;
  return g;
}

SwarmulatorGas read_swarmulator_iterations(const fs::path& folder) {
  SwarmulatorGas g;
  for (int k = 0;; ++k) {
    fs::path path = folder / ("iteration_" + std::to_string(k));
    if (!fs::exists(path)) break;
    std::istringstream text(inflate_file(path));
    std::string line;
    std::vector<std::string> header;
    for (int n = 0; n < 7 && std::getline(text, line); ++n) header.push_back(line);
    if (header.size() < 7 || header[2].rfind("NumCells", 0) != 0 ||
        header[4].rfind("GasSourceLocation", 0) != 0)
      throw Error(path.string() +
                  ": not a GADEN result frame (its header lacks NumCells_XYZ / "
                  "GasSourceLocation_XYZ)");
    std::vector<double> cells = numbers_after_label(header[2]),
                        source = numbers_after_label(header[4]),
                        origin = numbers_after_label(header[0]),
                        sizes = numbers_after_label(header[3]);
    if (cells.size() != 3 || source.size() != 3 || !(cells[0] >= 1) || !(cells[1] >= 1) ||
        !(cells[0] <= 100000) || !(cells[1] <= 100000))
      throw Error(path.string() + ": NumCells_XYZ or GasSourceLocation_XYZ lack values");
    if (header[0].rfind("env_min", 0) != 0 || origin.size() != 3 ||
        header[3].rfind("CellSizes", 0) != 0 || sizes.size() != 3)
      throw Error(path.string() +
                  ": its header lacks env_min(m) or CellSizes_XYZ[m] (3 values each)");
    if (k == 0) {
      g.nx = int(cells[0]);
      g.ny = int(cells[1]);
      g.source = {source[0], source[1], source[2]};
      g.env_min = {origin[0], origin[1], origin[2]};
      g.cell_size = {sizes[0], sizes[1]};
      std::istringstream gas_line(header[5]);
      std::string label;
      gas_line >> label >> g.gas_name;
    } else if (int(cells[0]) != g.nx || int(cells[1]) != g.ny) {
      throw Error(path.string() + ": its grid differs from iteration_0's");
    }
    std::vector<int> frame(size_t(g.nx) * g.ny, 0);
    std::vector<std::array<int, 2>> wind(frame.size(), {0, 0});
    for (int row = 8; std::getline(text, line); ++row) {
      std::istringstream ss(line);
      long long v[7];
      int n = 0;
      while (n < 7 && ss >> v[n]) ++n;
      if (n == 0) continue;
      if (n != 7)
        throw Error(path.string() + ": line " + std::to_string(row) +
                    " is not 7 integers (cell x, y, z, gas, u, v, w)");
      if (v[2] != 0) continue;  // the simulator reads GADEN's lowest layer only
      if (v[0] < 0 || v[1] < 0 || v[0] >= g.nx || v[1] >= g.ny)
        throw Error(path.string() + ": line " + std::to_string(row) + " names a cell outside the " +
                    std::to_string(g.nx) + " x " + std::to_string(g.ny) + " grid");
      size_t c = size_t(v[1]) * g.nx + size_t(v[0]);
      frame[c] = int(v[3]);
      wind[c] = {int(v[4]), int(v[5])};
    }
    g.frames.push_back(std::move(frame));
    g.wind.push_back(std::move(wind));
  }
  if (g.frames.empty()) throw Error(folder.string() + ": holds no iteration_0");
  return g;
}

ImportReport import_swarmulator(const fs::path& source, const fs::path& out, bool force,
                                const std::string& gas_grid) {
  if (gas_grid != "data" && gas_grid != "swarmulator")
    throw Error("--gas-grid must be data or swarmulator, not '" + gas_grid + "'");
  if (!fs::is_directory(source)) throw Error(source.string() + ": not a folder");
  if (fs::exists(out) && !force) throw Error(out.string() + ": exists (--force replaces it)");
  WallsFile walls = read_walls(source / "walls.txt");
  ImportReport report;
  SwarmulatorGas gas;
  fs::path bin = source / "gas_data.bin", iterations = source / "gas_simulations";
  bool has_iterations = fs::exists(iterations / "iteration_0");
  if (fs::exists(bin)) {
    gas = read_swarmulator_gas_bin(bin);
    report.gas_from = "gas_data.bin";
    if (has_iterations) {  // the wind only; the simulator reads gas_data.bin's gas
      SwarmulatorGas frames = read_swarmulator_iterations(iterations);
      if (frames.nx != gas.nx || frames.ny != gas.ny)
        throw Error((iterations / "iteration_0").string() + ": its grid differs from " +
                    bin.string() + "'s");
      gas.wind = std::move(frames.wind);
      gas.gas_name = frames.gas_name;
      report.gas_from += " (wind from gas_simulations/)";
    }
  } else if (has_iterations) {
    gas = read_swarmulator_iterations(iterations);
    report.gas_from = "gas_simulations/";
  } else {
    throw Error(source.string() + ": neither gas_data.bin nor gas_simulations/iteration_0");
  }

  // The grid's geometry is the data's own (see swarmulator_import.hpp): square cells of the data's
  // size from the walls' lower-left corner, which the walls must fill to within one cell.
  const std::string data_file = report.gas_from.rfind("gas_data.bin", 0) == 0
                                    ? bin.string()
                                    : (iterations / "iteration_0").string();
  double cell = gas.cell_size[0];
  if (!(cell > 1e-4 && cell < 100) || std::abs(gas.cell_size[1] - cell) > 1e-4 * cell)
    throw Error(data_file + ": the gas data's cells are " + format_number(gas.cell_size[0]) +
                " x " + format_number(gas.cell_size[1]) +
                " m; an environment needs square cells of 0.1 mm to 100 m");
  cell = std::round(cell * 1e6) / 1e6;  // the data's float32 0.1f is 0.100000001
  const double walls_w = walls.x_max - walls.x_min, walls_h = walls.y_max - walls.y_min;
  const double grid_w = gas.nx * cell, grid_h = gas.ny * cell;
  const double tolerance = 1e-4 * cell;
  if (walls_w > grid_w + tolerance || walls_h > grid_h + tolerance ||
      walls_w < grid_w - cell - tolerance || walls_h < grid_h - cell - tolerance)
    throw Error(source.string() + ": walls.txt spans " + format_number(walls_w) + " x " +
                format_number(walls_h) + " m but " + data_file + " holds " +
                std::to_string(gas.nx) + " x " + std::to_string(gas.ny) + " cells of " +
                format_number(cell) + " m (" + format_number(grid_w) + " x " +
                format_number(grid_h) +
                " m): the walls must fill the gas grid to within one cell; they cannot both "
                "describe one environment");
  report.walls_short_m = std::max(grid_w - walls_w, grid_h - walls_h);
  report.gas_grid = gas_grid;
  if (gas_grid == "swarmulator") {
    // The code's lookup at each cell's centre: (x - x_min) / (x_max - x_min) * numcells.
    auto index = [](double offset, double span, int n) {
      return std::clamp(int(offset / span * n), 0, n - 1);
    };
    auto stretch = [&](auto& frame) {
      auto read = frame;
      for (int j = 0; j < gas.ny; ++j)
        for (int i = 0; i < gas.nx; ++i)
          read[size_t(j) * gas.nx + i] =
              frame[size_t(index((j + 0.5) * cell, walls_h, gas.ny)) * gas.nx +
                    size_t(index((i + 0.5) * cell, walls_w, gas.nx))];
      frame = std::move(read);
    };
    for (auto& frame : gas.frames) stretch(frame);
    for (auto& frame : gas.wind) stretch(frame);
  }
  // The source in the data's own frame (env_min is its origin; every published one is 0).
  gas.source[0] -= gas.env_min[0];
  gas.source[1] -= gas.env_min[1];
  OccupancyGrid occupancy = rasterize(walls, gas.nx, gas.ny, cell);
  // Cells whose centre lies past the walls' box (the data's grid reaching beyond walls that lack
  // an outer line) are outside the environment.
  for (int j = 0; j < gas.ny; ++j)
    for (int i = 0; i < gas.nx; ++i)
      if ((i + 0.5) * cell > walls_w || (j + 0.5) * cell > walls_h) occupancy.at(i, j) = 0;
  std::array<double, 3> src{walls.x_min + gas.source[0], walls.y_min + gas.source[1],
                            gas.source[2]};
  int si = int(std::floor(gas.source[0] / cell)), sj = int(std::floor(gas.source[1] / cell));
  if (!occupancy.is_free(si, sj))
    throw Error(source.string() + ": the gas source at (" + format_number(src[0]) + ", " +
                format_number(src[1]) + ") m lies in a wall of walls.txt");

  std::vector<std::array<double, 3>> spawns;
  std::vector<std::pair<int, std::vector<double>>> free_points;
  if (fs::exists(source / "free_pnts.txt"))
    free_points = read_rows(source / "free_pnts.txt", 2, "x y");
  fs::path spawn_file = source / "spawn_pnts.txt", heading_file = source / "headings.txt";
  if (fs::exists(spawn_file)) {
    auto points = read_rows(spawn_file, 2, "x y");
    std::vector<std::pair<int, std::vector<double>>> headings;
    if (fs::exists(heading_file)) headings = read_rows(heading_file, 1, "one heading");
    if (headings.size() < points.size())
      throw Error(heading_file.string() + ": " + std::to_string(headings.size()) +
                  " headings for the " + std::to_string(points.size()) + " points of " +
                  spawn_file.string());
    for (size_t k = 0; k < points.size(); ++k) {
      // Compass heading (clockwise from +y) to yaw (counter-clockwise from +x).
      double yaw = std::remainder(M_PI / 2 - headings[k].second[0], 2 * M_PI);
      spawns.push_back({points[k].second[0], points[k].second[1], yaw});
    }
  }

  // Everything goes to a temporary sibling first.
  fs::path parent = fs::absolute(out).parent_path();
  fs::create_directories(parent);
  fs::path temp = parent / ("." + out.filename().string() + ".tmp-" + std::to_string(getpid()));
  fs::remove_all(temp);
  fs::create_directories(temp);
  try {
    write_file_atomic(temp / "occupancy.png", encode_occupancy_png(occupancy));
    write_file_atomic(temp / "line_walls.csv", segments_csv(walls));
    if (!spawns.empty() || !free_points.empty()) {
      Json list = Json::array(), candidates = Json::array();
      for (const auto& s : spawns)
        list.push_back({{"x", s[0]}, {"y", s[1]}, {"heading_rad", s[2]}});
      for (const auto& [line, p] : free_points) candidates.push_back({p[0], p[1]});
      write_json_file(temp / "spawns.json",
                      {{"spawns", list},
                       {"candidates", candidates},
                       {"from",
                        "spawns: spawn_pnts.txt and headings.txt (agent k: point k, heading k; yaw "
                        "= pi/2 - compass heading); candidates: free_pnts.txt"}});
    }
    FieldMetadata meta;
    meta.kind = FieldKind::kGas;
    meta.grid.cell = cell;
    meta.grid.nx = gas.nx;
    meta.grid.ny = gas.ny;
    meta.grid.nz = 1;
    // One layer, at the source's height: the simulator reads GADEN's lowest layer whatever the
    // agents' height, so the layer is placed where they fly.
    meta.grid.origin = {walls.x_min, walls.y_min, src[2] - cell / 2};
    meta.occupancy.resize(meta.grid.cells());
    for (int j = 0; j < gas.ny; ++j)
      for (int i = 0; i < gas.nx; ++i)
        meta.occupancy[meta.grid.index(i, j, 0)] = occupancy.is_free(i, j) ? kCellFree : kCellSolid;
    meta.gas = gas.gas_name;
    meta.sources = {GasSource{"point", src, {0, 0, 0}}};
    meta.release = {{"imported_from", "swarmulator"}};
    meta.provenance = {{"import",
                        {{"format", "swarmulator"},
                         {"source", fs::absolute(source).lexically_normal().string()},
                         {"gas_from", report.gas_from}}}};
    {
      FieldWriter writer(temp / "gas.h5", meta);
      std::vector<float> frame(meta.frame_values());
      for (size_t f = 0; f < gas.frames.size(); ++f) {
        for (size_t c = 0; c < frame.size(); ++c) frame[c] = float(gas.frames[f][c] * 1e-3);
        writer.append_frame(double(f), frame);
      }
      writer.finish();
    }
    if (!gas.wind.empty()) {
      FieldMetadata wind = meta;
      wind.kind = FieldKind::kWind;
      wind.gas.clear();
      wind.sources.clear();
      wind.release = Json::object();
      FieldWriter writer(temp / "wind.h5", wind);
      std::vector<float> frame(wind.frame_values());
      for (size_t f = 0; f < gas.wind.size(); ++f) {
        for (size_t c = 0; c < gas.wind[f].size(); ++c) {
          frame[c * 3] = float(gas.wind[f][c][0] * 1e-3);
          frame[c * 3 + 1] = float(gas.wind[f][c][1] * 1e-3);
          frame[c * 3 + 2] = 0;
        }
        writer.append_frame(double(f), frame);
      }
      writer.finish();
    }
    Json files = Json::object();
    for (const char* name :
         {"walls.txt", "gas_data.bin", "spawn_pnts.txt", "headings.txt", "free_pnts.txt"})
      if (fs::exists(source / name)) files[name] = sha256_file_hex(source / name);
    // What the import wrote, so a later stage (disperse on the imported wind) finds it vouched for.
    Json outputs = Json::object();
    for (const char* name : {"occupancy.png", "gas.h5", "wind.h5"})
      if (fs::exists(temp / name)) outputs[name] = sha256_file_hex(temp / name);
    write_json_file(temp / "env.json",
                    {{"import",
                      {{"format", "swarmulator"},
                       {"outputs", outputs},
                       {"source", fs::absolute(source).lexically_normal().string()},
                       {"inputs_sha256", files},
                       {"gas_from", report.gas_from},
                       {"cell", cell},
                       {"gas_grid", gas_grid},
                       {"arena", {walls.x_min, walls.y_min, walls.x_max, walls.y_max}},
                       {"frames", gas.frames.size()},
                       {"wind", !gas.wind.empty()}}}});
    if (fs::exists(out)) {
      fs::path old = parent / ("." + out.filename().string() + ".old-" + std::to_string(getpid()));
      fs::rename(out, old);
      fs::rename(temp, out);
      fs::remove_all(old);
    } else {
      fs::rename(temp, out);
    }
  } catch (...) {
    std::error_code ec;
    fs::remove_all(temp, ec);
    throw;
  }
  report.frames = int(gas.frames.size());
  report.nx = gas.nx;
  report.ny = gas.ny;
  report.cell = cell;
  report.wind = !gas.wind.empty();
  report.wall_segments = int(walls.segments.size());
  report.spawns = int(spawns.size());
  report.solid_cells = int(occupancy.cells.size() - size_t(occupancy.count_free()));
  return report;
}

}  // namespace autogdm

#include "layout_generator.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace {

// Half-open cell rectangle [x0, x1) x [y0, y1).
struct Rect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
  int64_t area() const { return int64_t(width()) * height(); }
};

// A wall that may get doors: its cells, and whether it runs along y (a vertical wall).
struct Wall {
  Rect cells;
  bool along_y = false;
};

int cells_for(double metres, double cell) {
  return std::max(1, int(std::ceil(metres / cell - 1e-9)));
}

void fill(OccupancyGrid& grid, const Rect& r, uint8_t value) {
  for (int y = r.y0; y < r.y1; ++y) {
    for (int x = r.x0; x < r.x1; ++x) grid.at(x, y) = value;
  }
}

bool all_free(const OccupancyGrid& grid, const Rect& r) {
  for (int y = r.y0; y < r.y1; ++y) {
    for (int x = r.x0; x < r.x1; ++x) {
      if (!grid.is_free(x, y)) return false;
    }
  }
  return true;
}

bool all_solid(const OccupancyGrid& grid, const Rect& r) {
  for (int y = r.y0; y < r.y1; ++y) {
    for (int x = r.x0; x < r.x1; ++x) {
      if (grid.is_free(x, y)) return false;
    }
  }
  return true;
}

class Builder {
 public:
  Builder(const LayoutParams& p, Rng& rng) : p_(p), rng_(rng) {
    width_ = int(std::lround(p.size.x / p.cell));
    height_ = int(std::lround(p.size.y / p.cell));
    t_ = int(std::lround(p.wall_thickness / p.cell));
    min_room_ = cells_for(p.min_room, p.cell);
    gap_ = cells_for(p.min_gap, p.cell);
  }

  bool build(Layout& layout, std::string& why) {
    layout.grid = OccupancyGrid(width_, height_, 0);
    interior_ = {t_, t_, width_ - t_, height_ - t_};
    fill(layout.grid, interior_, 1);
    bool ok = p_.layout == "office" ? build_office(layout, why) : build_rooms(layout, why);
    if (!ok) return false;
    int extra = int(rng_.uniform_int(p_.extra_connections.min, p_.extra_connections.max));
    for (int k = 0; k < extra && !walls_.empty(); ++k) {
      const Wall& wall = walls_[rng_.uniform_int(0, int64_t(walls_.size()) - 1)];
      layout.doors += carve_door(layout.grid, wall);
    }
    layout.boxes = place_obstacles(layout.grid, p_.boxes, [&] {
      return std::pair{cells_for(rng_.uniform(p_.box_size.min, p_.box_size.max), p_.cell),
                       cells_for(rng_.uniform(p_.box_size.min, p_.box_size.max), p_.cell)};
    });
    layout.short_walls = place_obstacles(layout.grid, p_.short_walls, [&] {
      int length =
          cells_for(rng_.uniform(p_.short_wall_length.min, p_.short_wall_length.max), p_.cell);
      return rng_.uniform() < 0.5 ? std::pair{length, t_} : std::pair{t_, length};
    });
    return true;
  }

 private:
  // Binary space partition: split the largest room along its longer side until there are as
  // many rooms as drawn; every split wall gets one door, so the rooms form a connected tree.
  bool build_rooms(Layout& layout, std::string& why) {
    int target = int(rng_.uniform_int(p_.rooms.min, p_.rooms.max));
    std::vector<Rect> rooms = {interior_};
    std::vector<Wall> split_walls;
    while (int(rooms.size()) < target) {
      int best = -1;
      for (int i = 0; i < int(rooms.size()); ++i) {
        if (splittable(rooms[i], true) || splittable(rooms[i], false)) {
          if (best < 0 || rooms[i].area() > rooms[best].area()) best = i;
        }
      }
      if (best < 0) break;
      Rect room = rooms[best];
      bool along_y;  // the new wall runs along y: it splits the room's width
      if (splittable(room, true) && splittable(room, false)) {
        along_y =
            room.width() == room.height() ? rng_.uniform() < 0.5 : room.width() > room.height();
      } else {
        along_y = splittable(room, true);
      }
      Rect a = room, b = room, wall = room;
      if (along_y) {
        int at = int(rng_.uniform_int(room.x0 + min_room_, room.x1 - min_room_ - t_));
        wall.x0 = at;
        wall.x1 = at + t_;
        a.x1 = at;
        b.x0 = at + t_;
      } else {
        int at = int(rng_.uniform_int(room.y0 + min_room_, room.y1 - min_room_ - t_));
        wall.y0 = at;
        wall.y1 = at + t_;
        a.y1 = at;
        b.y0 = at + t_;
      }
      fill(layout.grid, wall, 0);
      split_walls.push_back({wall, along_y});
      rooms[best] = a;
      rooms.push_back(b);
    }
    layout.rooms = int(rooms.size());
    if (layout.rooms < p_.rooms.min) {
      why = "the partition gave " + std::to_string(layout.rooms) + " rooms, fewer than " +
            std::to_string(p_.rooms.min);
      return false;
    }
    // Openings and doors after all walls stand, so no later wall can cut one down.
    for (const Wall& wall : split_walls) {
      if (p_.wall_fraction.min < 1 && leave_spur(layout.grid, wall)) {
        ++layout.openings;
        continue;
      }
      if (!carve_door(layout.grid, wall)) {
        why = "no room for a door in a partition wall";
        return false;
      }
      ++layout.doors;
      walls_.push_back(wall);  // extra doors go into whole walls only
    }
    return true;
  }

  // One corridor along the longer side, rooms on both sides with a door each to the corridor.
  bool build_office(Layout& layout, std::string& why) {
    bool along_x = width_ >= height_;
    int length0 = along_x ? interior_.x0 : interior_.y0;
    int length1 = along_x ? interior_.x1 : interior_.y1;
    int depth0 = along_x ? interior_.y0 : interior_.x0;
    int depth1 = along_x ? interior_.y1 : interior_.x1;
    auto make_rect = [&](int l0, int l1, int d0, int d1) {
      return along_x ? Rect{l0, d0, l1, d1} : Rect{d0, l0, d1, l1};
    };
    int corridor = cells_for(rng_.uniform(p_.corridor_width.min, p_.corridor_width.max), p_.cell);
    int slack = (depth1 - depth0) - corridor - 2 * t_ - 2 * min_room_;
    if (slack < 0) {
      why = "the corridor leaves no room for rooms on both sides";
      return false;
    }
    int c0 = depth0 + min_room_ + t_ + int(rng_.uniform_int(0, slack));
    int c1 = c0 + corridor;
    Wall wall_low{make_rect(length0, length1, c0 - t_, c0), !along_x};
    Wall wall_high{make_rect(length0, length1, c1, c1 + t_), !along_x};
    fill(layout.grid, wall_low.cells, 0);
    fill(layout.grid, wall_high.cells, 0);

    int target = std::max<int>(2, int(rng_.uniform_int(p_.rooms.min, p_.rooms.max)));
    int per_side[2] = {target / 2, target - target / 2};
    int side_depth[2][2] = {{depth0, c0 - t_}, {c1 + t_, depth1}};
    const Wall* side_wall[2] = {&wall_low, &wall_high};
    int length = length1 - length0;
    for (int side = 0; side < 2; ++side) {
      int k = per_side[side];
      int room_space = length - (k - 1) * t_;
      if (room_space < k * min_room_) {
        why = std::to_string(k) + " rooms do not fit along one side of the corridor";
        return false;
      }
      // Equal rooms, each partition jittered within what keeps every room >= min_room.
      std::vector<int> starts = {length0};
      int jitter = (room_space / k - min_room_) / 2;
      for (int i = 1; i < k; ++i) {
        int nominal = length0 + i * (room_space / k + t_) - t_;
        starts.push_back(nominal + int(rng_.uniform_int(-jitter, jitter)));
      }
      for (int i = 0; i < k; ++i) {
        int room0 = i == 0 ? length0 : starts[i] + t_;
        int room1 = i + 1 < k ? starts[i + 1] : length1;
        if (i + 1 < k) {
          Wall partition{make_rect(starts[i + 1], starts[i + 1] + t_, side_depth[side][0],
                                   side_depth[side][1]),
                         along_x};
          fill(layout.grid, partition.cells, 0);
          walls_.push_back(partition);
        }
        Wall section = *side_wall[side];
        if (along_x) {
          section.cells.x0 = room0;
          section.cells.x1 = room1;
        } else {
          section.cells.y0 = room0;
          section.cells.y1 = room1;
        }
        door_sections_.push_back(section);
      }
    }
    for (const Wall& section : door_sections_) {
      if (!carve_door(layout.grid, section)) {
        why = "no room for a door between a room and the corridor";
        return false;
      }
      ++layout.doors;
    }
    layout.rooms = target;
    return true;
  }

  bool splittable(const Rect& r, bool along_y) const {
    return (along_y ? r.width() : r.height()) >= 2 * min_room_ + t_;
  }

  // Leaves a spur of a drawn share of the wall at one end and opens the rest, unless a wall
  // touches the part that would open (its end would then stand free next to the spur, maybe
  // closer than a passage). Tries a few draws; false: the wall keeps its door instead.
  bool leave_spur(OccupancyGrid& grid, const Wall& wall) {
    const Rect& w = wall.cells;
    int s0 = wall.along_y ? w.y0 : w.x0, s1 = wall.along_y ? w.y1 : w.x1;
    int passage = cells_for(kMinPassage, p_.cell);
    for (int attempt = 0; attempt < 4; ++attempt) {
      double f = rng_.uniform(p_.wall_fraction.min, p_.wall_fraction.max);
      bool keep_low = rng_.uniform() < 0.5;
      int kept = std::max(1, int(std::lround(f * (s1 - s0))));
      if (s1 - s0 - kept < passage) continue;
      int o0 = keep_low ? s0 + kept : s0, o1 = keep_low ? s1 : s1 - kept;
      bool touched = false;
      for (int s = o0; s < o1 && !touched; ++s) {
        for (int side : {0, 1}) {
          int x = wall.along_y ? (side ? w.x1 : w.x0 - 1) : s;
          int y = wall.along_y ? s : (side ? w.y1 : w.y0 - 1);
          touched = touched || !grid.is_free(x, y);
        }
      }
      if (touched) continue;
      fill(grid, wall.along_y ? Rect{w.x0, o0, w.x1, o1} : Rect{o0, w.y0, o1, w.y1}, 1);
      return true;
    }
    return false;
  }

  // Opens a door of drawn width in the wall where both sides are free over the door and one cell
  // beyond each jamb, so the opening keeps its full width. Returns false when no place fits.
  bool carve_door(OccupancyGrid& grid, const Wall& wall) {
    int door = std::max(cells_for(rng_.uniform(p_.door_width.min, p_.door_width.max), p_.cell),
                        cells_for(kMinPassage, p_.cell));
    const Rect& w = wall.cells;
    int s0 = wall.along_y ? w.y0 : w.x0;
    int s1 = wall.along_y ? w.y1 : w.x1;
    std::vector<int> fits;
    for (int s = s0 + 1; s + door + 1 <= s1; ++s) {
      Rect with_jambs = wall.along_y ? Rect{w.x0, s - 1, w.x1, s + door + 1}
                                     : Rect{s - 1, w.y0, s + door + 1, w.y1};
      Rect side_a = wall.along_y ? Rect{w.x0 - 1, s - 1, w.x0, s + door + 1}
                                 : Rect{s - 1, w.y0 - 1, s + door + 1, w.y0};
      Rect side_b = wall.along_y ? Rect{w.x1, s - 1, w.x1 + 1, s + door + 1}
                                 : Rect{s - 1, w.y1, s + door + 1, w.y1 + 1};
      if (all_solid(grid, with_jambs) && all_free(grid, side_a) && all_free(grid, side_b)) {
        fits.push_back(s);
      }
    }
    if (fits.empty()) return false;
    int s = fits[rng_.uniform_int(0, int64_t(fits.size()) - 1)];
    fill(grid, wall.along_y ? Rect{w.x0, s, w.x1, s + door} : Rect{s, w.y0, s + door, w.y1}, 1);
    return true;
  }

  // Places obstacles where they keep min_gap of free space on every side, so no passage narrower
  // than min_gap appears and no pocket is closed off.
  template <class DrawSize>
  int place_obstacles(OccupancyGrid& grid, IntRange count_range, DrawSize draw_size) {
    int count = int(rng_.uniform_int(count_range.min, count_range.max));
    int placed = 0;
    for (int k = 0; k < count; ++k) {
      auto [sx, sy] = draw_size();
      for (int attempt = 0; attempt < 100; ++attempt) {
        int x0 = int(rng_.uniform_int(interior_.x0, interior_.x1 - sx));
        int y0 = int(rng_.uniform_int(interior_.y0, interior_.y1 - sy));
        Rect body{x0, y0, x0 + sx, y0 + sy};
        Rect clear{x0 - gap_, y0 - gap_, x0 + sx + gap_, y0 + sy + gap_};
        if (clear.x0 < 0 || clear.y0 < 0 || clear.x1 > width_ || clear.y1 > height_) continue;
        if (!all_free(grid, clear)) continue;
        fill(grid, body, 0);
        ++placed;
        break;
      }
    }
    return placed;
  }

  const LayoutParams& p_;
  Rng& rng_;
  int width_ = 0, height_ = 0, t_ = 1, min_room_ = 1, gap_ = 1;
  Rect interior_;
  std::vector<Wall> walls_;          // walls between two rooms, for extra connections
  std::vector<Wall> door_sections_;  // office: corridor wall next to each room
};

std::string metres(double value) {
  return format_number(value) + " m";
}

}  // namespace

void check_layout_params(const LayoutParams& p) {
  if (p.layout != "rooms" && p.layout != "office") {
    throw Error("internal: unknown layout '" + p.layout + "'");
  }
  if (!(p.cell > 0)) throw Error("--cell must be positive, got " + format_number(p.cell));
  if (p.size.x <= 0 || p.size.y <= 0) throw Error("--size must be positive in both directions");
  double cells_x = p.size.x / p.cell, cells_y = p.size.y / p.cell;
  if (std::abs(cells_x - std::round(cells_x)) > 1e-6 ||
      std::abs(cells_y - std::round(cells_y)) > 1e-6) {
    throw Error("--size " + format_number(p.size.x) + "x" + format_number(p.size.y) +
                " is not a whole number of cells of " + metres(p.cell));
  }
  if (cells_x > kMaxGridSide || cells_y > kMaxGridSide) {
    throw Error("--size over --cell gives " + std::to_string(std::lround(cells_x)) + " x " +
                std::to_string(std::lround(cells_y)) + " cells, over the limit of " +
                std::to_string(kMaxGridSide) + " per side");
  }
  double thickness_cells = p.wall_thickness / p.cell;
  if (thickness_cells < 1 - 1e-9 ||
      std::abs(thickness_cells - std::round(thickness_cells)) > 1e-6) {
    throw Error("--wall-thickness " + metres(p.wall_thickness) +
                " must be a whole number (>= 1) of cells of " + metres(p.cell));
  }
  if (p.door_width.min < kMinPassage - 1e-9) {
    throw Error("--door-width " + metres(p.door_width.min) +
                " is narrower than the minimum passage of " + metres(kMinPassage));
  }
  if (p.corridor_width.min < kMinPassage - 1e-9) {
    throw Error("--corridor-width " + metres(p.corridor_width.min) +
                " is narrower than the minimum passage of " + metres(kMinPassage));
  }
  if (p.min_gap < kMinPassage - 1e-9) {
    throw Error("--min-gap " + metres(p.min_gap) + " is narrower than the minimum passage of " +
                metres(kMinPassage));
  }
  if (!(p.min_gap <= 10)) throw Error("--min-gap must be at most 10 m, not " + metres(p.min_gap));
  if (p.rooms.min < 1) throw Error("--rooms must be at least 1");
  if (p.boxes.min < 0 || p.short_walls.min < 0 || p.extra_connections.min < 0) {
    throw Error("--boxes, --short-walls and --extra-connections cannot be negative");
  }
  if (p.box_size.min <= 0 || p.short_wall_length.min <= 0) {
    throw Error("--box-size and --short-wall-length must be positive");
  }
  // A door needs its width plus a jamb cell on each side inside a room's wall.
  if (p.door_width.max + 2 * p.cell > p.min_room + 1e-9) {
    throw Error("--door-width up to " + metres(p.door_width.max) +
                " does not fit in the wall of a room of --min-room " + metres(p.min_room) +
                " (a door needs its width plus one cell each side)");
  }
  double inner_x = p.size.x - 2 * p.wall_thickness, inner_y = p.size.y - 2 * p.wall_thickness;
  if (inner_x < p.min_room || inner_y < p.min_room) {
    throw Error("a " + format_number(p.size.x) + "x" + format_number(p.size.y) +
                " m area is smaller than one room of --min-room " + metres(p.min_room));
  }
  // Upper bound of rooms a partition can give: rooms of min_room side plus a wall each.
  double pitch = p.min_room + p.wall_thickness;
  long long fit_x =
      std::max(1LL, (long long)std::floor((inner_x + p.wall_thickness) / pitch + 1e-9));
  long long fit_y =
      std::max(1LL, (long long)std::floor((inner_y + p.wall_thickness) / pitch + 1e-9));
  long long fit = fit_x * fit_y;
  if (p.layout == "office") {
    double along = std::max(inner_x, inner_y);
    double across = std::min(inner_x, inner_y);
    long long per_side = (long long)std::floor((along + p.wall_thickness) / pitch + 1e-9);
    fit = 2 * per_side;
    if (across < 2 * p.min_room + 2 * p.wall_thickness + p.corridor_width.min - 1e-9) {
      throw Error("an office needs rooms of --min-room " + metres(p.min_room) +
                  " on both sides of a corridor of at least " + metres(p.corridor_width.min) +
                  ": " + metres(across) + " across is too narrow");
    }
  }
  if (p.rooms.min > fit) {
    throw Error("--rooms " + std::to_string(p.rooms.min) + " do not fit: a " +
                format_number(p.size.x) + "x" + format_number(p.size.y) + " m area holds at most " +
                std::to_string(fit) + " rooms of --min-room " + metres(p.min_room));
  }
}

bool generate_layout(const LayoutParams& params, Rng& rng, Layout& layout, std::string& why) {
  Builder builder(params, rng);
  return builder.build(layout, why);
}

}  // namespace autogdm

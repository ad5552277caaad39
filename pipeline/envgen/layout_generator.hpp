#pragma once

#include <string>

#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/option_values.hpp"
#include "autogdm/pipeline/random.hpp"

namespace autogdm {

// What the procedural generator builds, all lengths in metres.
struct LayoutParams {
  std::string layout = "rooms";  // "rooms": binary space partition; "office": corridor + rooms
  Size2 size{10, 10};
  double cell = 0.1;
  double wall_thickness = 0.1;
  IntRange rooms{1, 5};
  double min_room = 2.0;
  DoubleRange door_width{0.8, 1.2};
  // Share of each partition wall that stands. 1: the whole wall, with a door. Below 1: a spur from
  // one end and the rest open (AutoGDM's rooms: walls that end in the middle of the arena).
  DoubleRange wall_fraction{1, 1};
  DoubleRange corridor_width{1.2, 1.8};
  IntRange extra_connections{0, 2};
  IntRange boxes{0, 2};
  DoubleRange box_size{0.4, 1.0};
  IntRange short_walls{0, 2};
  DoubleRange short_wall_length{1.0, 2.0};
  double min_gap = 0.8;
};

inline constexpr double kMinPassage = 0.8;  // no door, corridor or gap is narrower (metres)
inline constexpr int kMaxGridSide = 10000;  // cells

struct Layout {
  OccupancyGrid grid;  // not yet reduced to its largest region
  int rooms = 0;
  int doors = 0;
  int openings = 0;  // partition walls left as spurs
  int boxes = 0;
  int short_walls = 0;
};

// Throws autogdm::Error for impossible parameters: passages under 0.8 m, walls thinner than a
// cell, more rooms than fit, doors wider than a room wall.
void check_layout_params(const LayoutParams& params);

// One attempt. Returns false (and leaves `why`) when the random draw could not be realised, e.g.
// the partition gave fewer rooms than asked; the caller retries with another stream.
bool generate_layout(const LayoutParams& params, Rng& rng, Layout& layout, std::string& why);

}  // namespace autogdm

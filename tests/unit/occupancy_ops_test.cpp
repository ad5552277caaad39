#include "autogdm/pipeline/occupancy_ops.hpp"

#include <gtest/gtest.h>

namespace autogdm {
namespace {

// Rows top to bottom, '.' free, '#' solid; y up as in OccupancyGrid.
OccupancyGrid grid_of(const std::vector<std::string>& rows) {
  OccupancyGrid g(int(rows[0].size()), int(rows.size()), 0);
  for (int r = 0; r < g.height; ++r) {
    for (int x = 0; x < g.width; ++x) g.at(x, g.height - 1 - r) = rows[r][x] == '.';
  }
  return g;
}

}  // namespace

TEST(OccupancyOps, KeepsLargestFourConnectedRegion) {
  OccupancyGrid g = grid_of({"#######", "#...#.#", "#...#.#", "####.##", "#######"});
  RegionStats s = keep_largest_free_region(g);
  EXPECT_EQ(s.components, 3);  // the lone cell touches the right column only at a corner
  EXPECT_EQ(s.region_cells, 6);
  EXPECT_EQ(g, grid_of({"#######", "#...###", "#...###", "#######", "#######"}));
}

TEST(OccupancyOps, ClosesPinchesInsideTheRegion) {
  // Two solid cells touching at a corner inside one region: the free cells around them meet
  // only at that corner too.
  OccupancyGrid g = grid_of({"#######", "#.....#", "#.#...#", "#..#..#", "#.....#", "#######"});
  EXPECT_EQ(close_pinches(g), 1);
  EXPECT_EQ(g.count_free(), 17);  // the two solid cells now share a solid neighbour
  for (int y = 0; y + 1 < g.height; ++y) {
    for (int x = 0; x + 1 < g.width; ++x) {
      bool a = g.at(x, y), b = g.at(x + 1, y), c = g.at(x, y + 1), d = g.at(x + 1, y + 1);
      EXPECT_FALSE(a == d && b == c && a != b) << "pinch left at " << x << "," << y;
    }
  }
}

TEST(OccupancyOps, CornerContactBetweenRegionsIsNoConnection) {
  OccupancyGrid g = grid_of({"######", "#..###", "#..###", "###..#", "###.##", "######"});
  EXPECT_EQ(close_pinches(g), 0);
  EXPECT_EQ(g.count_free(), 4);  // the larger room only
}

TEST(OccupancyOps, RemovesSpecksAndClosesBorder) {
  OccupancyGrid g = grid_of({"........", ".#......", "......#.", ".....##.", "........"});
  EXPECT_EQ(remove_specks(g, 2), 1);  // the lone solid pixel; the 3-pixel block stays
  EXPECT_EQ(g.count_free(), 37);
  EXPECT_EQ(close_border(g), 22);
  EXPECT_FALSE(g.is_free(0, 0));
  EXPECT_TRUE(g.is_free(1, 1));
}

}  // namespace autogdm

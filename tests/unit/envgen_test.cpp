#include <gtest/gtest.h>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "envgen_stage.hpp"
#include "layout_generator.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

void generate(const std::filesystem::path& out,
              std::initializer_list<std::pair<std::string, std::string>> extra) {
  OptionSet o(envgen_stage().name);
  envgen_stage().declare(o);
  o.set_text("out", out.string(), OptionSource::kCommandLine);
  for (const auto& [name, text] : extra) o.set_text(name, text, OptionSource::kCommandLine);
  envgen_stage().resolve(o);
  Log log("envgen");
  run_stage(envgen_stage(), o, log);
}

// Widths of the free runs crossing each row and column between solid cells; every passage of a
// generated environment is at least 0.8 m, so no run between two solid cells is shorter.
int narrowest_free_run(const OccupancyGrid& g) {
  int narrowest = 1 << 30;
  auto scan = [&](int lines, int length, auto free_at) {
    for (int line = 0; line < lines; ++line) {
      int run = 0;
      bool bounded = false;
      for (int s = 0; s < length; ++s) {
        if (free_at(line, s)) {
          ++run;
        } else {
          if (run > 0 && bounded) narrowest = std::min(narrowest, run);
          run = 0;
          bounded = true;
        }
      }
    }
  };
  scan(g.height, g.width, [&](int y, int x) { return g.is_free(x, y); });
  scan(g.width, g.height, [&](int x, int y) { return g.is_free(x, y); });
  return narrowest;
}

}  // namespace

TEST(Envgen, SameSeedGivesByteIdenticalFiles) {
  test::TempDir a, b;
  for (const char* preset : {"classic", "cluttered", "office"}) {
    generate(a / preset, {{"preset", preset}, {"seed", "11"}});
    generate(b / preset, {{"preset", preset}, {"seed", "11"}});
    EXPECT_EQ(test::read_text(a / preset / "occupancy.png"),
              test::read_text(b / preset / "occupancy.png"));
    EXPECT_EQ(test::read_text(a / preset / "env.json"), test::read_text(b / preset / "env.json"));
  }
}

TEST(Envgen, DifferentSeedsDiffer) {
  test::TempDir dir;
  for (const char* preset : {"classic", "cluttered", "office"}) {
    generate(dir / (std::string(preset) + "1"), {{"preset", preset}, {"seed", "1"}});
    generate(dir / (std::string(preset) + "2"), {{"preset", preset}, {"seed", "2"}});
    EXPECT_NE(test::read_text(dir / (std::string(preset) + "1") / "occupancy.png"),
              test::read_text(dir / (std::string(preset) + "2") / "occupancy.png"))
        << preset;
  }
}

TEST(Envgen, RecordsFractionGridAndOptions) {
  test::TempDir dir;
  generate(dir / "e", {{"preset", "office"}, {"seed", "4"}, {"size", "12x8"}});
  Json env = read_json_file(dir / "e" / "env.json");
  const Json& record = env["stages"]["envgen"];
  EXPECT_EQ(record["options"]["preset"], "office");
  EXPECT_EQ(record["options"]["rooms"], Json::array({4, 8}));  // from the preset
  EXPECT_EQ(record["result"]["grid"]["width"], 120);
  EXPECT_EQ(record["result"]["grid"]["height"], 80);
  EXPECT_GE(record["result"]["free_fraction"].get<double>(), 0.4);
  OccupancyGrid grid = read_occupancy_png(dir / "e" / "occupancy.png");
  EXPECT_EQ(grid.count_free(), record["result"]["free_cells"].get<int64_t>());
}

TEST(Envgen, EveryPresetMeetsPassageAndFractionRules) {
  for (const char* preset : {"classic", "cluttered", "office"}) {
    for (int seed = 1; seed <= 20; ++seed) {
      test::TempDir dir;
      generate(dir / "e", {{"preset", preset}, {"seed", std::to_string(seed)}});
      OccupancyGrid grid = read_occupancy_png(dir / "e" / "occupancy.png");
      EXPECT_GE(double(grid.count_free()) / double(grid.cells.size()), 0.4)
          << preset << " " << seed;
      EXPECT_GE(narrowest_free_run(grid), 8)
          << preset << " seed " << seed << ": passage under 0.8 m";
    }
  }
}

TEST(Envgen, MinimumFreeFractionIsEnforced) {
  test::TempDir dir;
  std::string message = error_of([&] {
    generate(dir / "e",
             {{"preset", "cluttered"}, {"min_free_fraction", "0.99"}, {"max_attempts", "3"}});
  });
  EXPECT_NE(message.find("could not generate"), std::string::npos) << message;
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "occupancy.png"));
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "env.json"));
}

TEST(Envgen, ImpossibleOptionsAreRefused) {
  LayoutParams p;
  p.rooms = {40, 40};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("do not fit"), std::string::npos);
  p = LayoutParams();
  p.door_width = {1.5, 2.5};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("does not fit in the wall of a room"),
            std::string::npos);
  p = LayoutParams();
  p.door_width = {0.5, 0.9};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("narrower than the minimum passage"),
            std::string::npos);
  p = LayoutParams();
  p.corridor_width = {0.6, 1.0};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("--corridor-width"), std::string::npos);
  p = LayoutParams();
  p.wall_thickness = 0.05;
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("--wall-thickness"), std::string::npos);
  p = LayoutParams();
  p.size = {10.05, 10};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("whole number of cells"),
            std::string::npos);
  p = LayoutParams();
  p.size = {2000, 10};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("over the limit"), std::string::npos);
  p = LayoutParams();
  p.layout = "office";
  p.size = {10, 4};
  EXPECT_NE(error_of([&] { check_layout_params(p); }).find("too narrow"), std::string::npos);
  test::TempDir dir;
  EXPECT_NE(error_of([&] {
              generate(dir / "e", {{"preset", "castle"}});
            }).find("--preset 'castle'"),
            std::string::npos);
}

TEST(Envgen, LargeEnvironment) {
  test::TempDir dir;
  generate(dir / "e", {{"size", "100x100"}, {"rooms", "20:30"}, {"boxes", "20:40"}, {"seed", "3"}});
  OccupancyGrid grid = read_occupancy_png(dir / "e" / "occupancy.png");
  EXPECT_EQ(grid.width, 1000);
  EXPECT_GE(double(grid.count_free()) / double(grid.cells.size()), 0.4);
}

}  // namespace autogdm

namespace autogdm {

TEST(Envgen, WallFractionLeavesSpursWithOpeningsOfAPassageAtLeast) {
  // Two rooms, no obstacles: the one partition wall stands for 30 % of its length, the rest open.
  for (int seed = 1; seed <= 10; ++seed) {
    test::TempDir dir;
    generate(dir / "e", {{"preset", "classic"},
                         {"seed", std::to_string(seed)},
                         {"rooms", "2"},
                         {"boxes", "0"},
                         {"short_walls", "0"},
                         {"extra_connections", "0"},
                         {"wall_fraction", "0.3"}});
    Json result = read_json_file(dir / "e" / "env.json")["stages"]["envgen"]["result"];
    EXPECT_EQ(result["openings"], 1) << seed;
    EXPECT_EQ(result["doors"], 0) << seed;
    OccupancyGrid g = read_occupancy_png(dir / "e" / "occupancy.png");
    // Interior 98 x 98 cells; the spur is 30 % of 98 cells long and one cell thick.
    EXPECT_EQ(g.count_free(), 98 * 98 - 29) << seed;
    EXPECT_GE(narrowest_free_run(g), 8) << seed;
  }
  test::TempDir dir;
  EXPECT_TRUE(has(error_of([&] {
                    generate(dir / "e", {{"wall_fraction", "0:0.5"}});
                  }),
                  "--wall-fraction"));
}

}  // namespace autogdm

#include "stl_stage.hpp"

#include <assimp/scene.h>
#include <gtest/gtest.h>

#include <assimp/Importer.hpp>
#include <clocale>
#include <locale>
#include <map>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/formats/stl_file.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "case_stage.hpp"
#include "envgen_stage.hpp"
#include "image_import.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

void run(const Stage& stage, const std::string& dir_option, const std::filesystem::path& dir,
         std::initializer_list<std::pair<std::string, std::string>> extra = {}) {
  OptionSet o(stage.name);
  stage.declare(o);
  o.set_text(dir_option, dir.string(), OptionSource::kCommandLine);
  for (const auto& [name, text] : extra) o.set_text(name, text, OptionSource::kCommandLine);
  stage.resolve(o);
  Log log(stage.name);
  run_stage(stage, o, log);
}

// An independent check of a written STL: weld vertices, count how often each directed edge
// occurs, sum the signed volume of the tetrahedra to the origin.
struct FileCheck {
  size_t triangles = 0;
  bool every_edge_twice_opposite = true;
  double volume = 0;
  bool has_comma = false;
};

FileCheck check_file(const std::filesystem::path& path) {
  FileCheck c;
  c.has_comma = test::read_text(path).find(',') != std::string::npos;
  std::map<std::pair<std::tuple<double, double, double>, std::tuple<double, double, double>>, int>
      edges;
  for (const StlSolid& solid : read_stl(path)) {
    for (const Triangle& t : solid.triangles) {
      ++c.triangles;
      const Vec3 &a = t.v[0], &b = t.v[1], &d = t.v[2];
      c.volume += (a.x * (b.y * d.z - b.z * d.y) - a.y * (b.x * d.z - b.z * d.x) +
                   a.z * (b.x * d.y - b.y * d.x)) /
                  6;
      for (int k = 0; k < 3; ++k) {
        const Vec3 &p = t.v[k], &q = t.v[(k + 1) % 3];
        ++edges[{{p.x, p.y, p.z}, {q.x, q.y, q.z}}];
      }
    }
  }
  for (const auto& [edge, count] : edges) {
    auto reverse = edges.find({edge.second, edge.first});
    if (count != 1 || reverse == edges.end() || reverse->second != 1)
      c.every_edge_twice_opposite = false;
  }
  return c;
}

double free_volume(const std::filesystem::path& dir) {
  Json env = read_json_file(dir / "env.json");
  const Json& grid = env["stages"]["envgen"]["result"]["grid"];
  double cell = grid["cell"].get<double>();
  return double(read_occupancy_png(dir / "occupancy.png").count_free()) * cell * cell *
         grid["height_m"].get<double>();
}

class StlPresetTest : public ::testing::TestWithParam<const char*> {};

}  // namespace

// 50 seeds per preset: the stage's own CGAL checks pass (it throws otherwise), and the files
// themselves are closed, consistently oriented and enclose free area x height.
TEST_P(StlPresetTest, FiftySeedsGiveClosedManifoldVolumes) {
  size_t most_triangles = 0;
  for (int seed = 1; seed <= 50; ++seed) {
    test::TempDir dir;
    std::filesystem::path env = dir / "e";
    run(envgen_stage(), "out", env, {{"preset", GetParam()}, {"seed", std::to_string(seed)}});
    run(stl_stage(), "dir", env);
    FileCheck c = check_file(env / "flow_volume.stl");
    double expected = free_volume(env);
    EXPECT_TRUE(c.every_edge_twice_opposite) << GetParam() << " seed " << seed;
    EXPECT_NEAR(c.volume, expected, 1e-6 * expected) << GetParam() << " seed " << seed;
    EXPECT_FALSE(c.has_comma);
    FileCheck walls = check_file(env / "walls.stl");
    EXPECT_TRUE(walls.every_edge_twice_opposite) << GetParam() << " seed " << seed;
    EXPECT_NEAR(walls.volume, 10 * 10 * 2 - expected, 1e-6 * expected);
    most_triangles = std::max(most_triangles, c.triangles);
  }
  // Maximal straight walls, no Steiner points: hundreds of triangles, not one quad per pixel.
  EXPECT_LT(most_triangles, 1000u) << GetParam();
}

INSTANTIATE_TEST_SUITE_P(Presets, StlPresetTest,
                         ::testing::Values("classic", "cluttered", "office"));

TEST(StlStage, NamedSolidsAndWallRecord) {
  test::TempDir dir;
  run(envgen_stage(), "out", dir / "e", {{"seed", "5"}});
  run(stl_stage(), "dir", dir / "e");
  StlModel model = read_stl(dir / "e" / "flow_volume.stl");
  ASSERT_GE(model.size(), 6u);
  EXPECT_EQ(model[0].name, "floor");
  EXPECT_EQ(model[1].name, "ceiling");
  EXPECT_EQ(model[2].name, "wall_0");
  for (size_t k = 2; k < model.size(); ++k) EXPECT_EQ(model[k].triangles.size(), 2u);
  for (const Triangle& t : model[0].triangles) EXPECT_EQ(triangle_normal(t).z, -1.0);
  for (const Triangle& t : model[1].triangles) EXPECT_EQ(triangle_normal(t).z, 1.0);
  Json result = read_json_file(dir / "e" / "env.json")["stages"]["stl"]["result"];
  EXPECT_EQ(result["wall_segments"].get<size_t>(), model.size() - 2);
  EXPECT_EQ(result["walls"][0]["name"], "wall_0");

  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile((dir / "e" / "flow_volume.stl").string(), 0);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
}

TEST(StlStage, BinaryOnRequest) {
  test::TempDir dir;
  run(envgen_stage(), "out", dir / "e", {{"seed", "5"}});
  run(stl_stage(), "dir", dir / "e", {{"binary", "true"}});
  FileCheck c = check_file(dir / "e" / "flow_volume.stl");
  EXPECT_EQ(std::filesystem::file_size(dir / "e" / "flow_volume.stl"), 84 + 50 * c.triangles);
  // float32 coordinates: the volume holds to single precision.
  EXPECT_NEAR(c.volume, free_volume(dir / "e"), 1e-5 * free_volume(dir / "e"));
  // It has no solid names, so the case stage refuses it up front, naming stl --binary (issue 30),
  // instead of writing patches snappyHexMesh cannot find.
  try {
    run(case_stage(), "dir", dir / "e", {});
    ADD_FAILURE() << "the case stage took a binary STL";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("autogdm stl --binary"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "case"));
}

// Hand-made plans, through the image import and the stage's checks, at several cell sizes.
TEST(StlStage, FixtureImagesGiveClosedVolumes) {
  struct Case {
    const char* file;
    double scale;
    size_t min_holes;
  };
  for (const Case& c :
       {Case{"islands.png", 0, 1}, Case{"holes.png", 0, 25}, Case{"one_pixel_corridors.png", 0, 1},
        Case{"diagonal_walls.png", 0, 0}, Case{"noisy_plan_rgb.png", 0.05, 0},
        Case{"rgba_plan.png", 0, 0}, Case{"touches_border.png", 0, 1}}) {
    for (double cell : {0.1, 0.05}) {
      ImageImportParams params;
      params.image = test::fixture(c.file);
      params.cell = cell;
      params.scale = c.scale > 0 ? c.scale : cell;
      params.speck_area = 2 * cell * cell;  // keep the 3 x 3 pillars at either cell size
      ImportedPlan plan = import_floor_plan(params);
      FlowVolume flow = build_flow_volume(plan.grid, cell, 2.0, c.file);
      double expected = double(plan.grid.count_free()) * cell * cell * 2.0;
      EXPECT_NEAR(flow.volume_report.volume, expected, 1e-6 * expected) << c.file;
      EXPECT_EQ(flow.volume_report.components, 1u) << c.file;
      EXPECT_GE(flow.holes, c.min_holes) << c.file;
      test::TempDir dir;
      write_ascii_stl(dir / "v.stl", flow.volume.model);
      FileCheck file = check_file(dir / "v.stl");
      EXPECT_TRUE(file.every_edge_twice_opposite) << c.file;
      EXPECT_NEAR(file.volume, expected, 1e-6 * expected) << c.file;
    }
  }
}

TEST(StlStage, OnePixelCorridorsStayInTheVolume) {
  ImageImportParams params;
  params.image = test::fixture("one_pixel_corridors.png");
  params.speck_area = 0;
  ImportedPlan plan = import_floor_plan(params);
  // Both rooms (30 x 40 each) and both corridors (20 and 10 + 6 + 10 cells, minus overlaps).
  EXPECT_EQ(plan.grid.count_free(), 2 * 30 * 40 + 20 + 10 + 5 + 10);
  FlowVolume flow = build_flow_volume(plan.grid, 0.1, 2.0, "corridors");
  EXPECT_EQ(flow.volume_report.components, 1u);
}

TEST(StlStage, DiagonalWallsStayWalls) {
  ImageImportParams params;
  params.image = test::fixture("diagonal_walls.png");
  ImportedPlan plan = import_floor_plan(params);
  // Both sides of the one-pixel diagonal walls are in the region (the walls have open ends), so
  // each step is a pinch; closing (not opening) them keeps every wall pixel solid.
  EXPECT_GT(plan.report["pinches_closed"].get<int64_t>(), 50);
  for (int i = 5; i < 65; ++i) EXPECT_FALSE(plan.grid.is_free(i, 69 - i)) << i;
  FlowVolume flow = build_flow_volume(plan.grid, 0.1, 2.0, "diagonal");
  // The staircases yield one wall segment per pixel edge; all still close up.
  EXPECT_GT(flow.volume.walls.size(), 100u);
}

TEST(StlStage, NoCommaInOutputUnderDecimalCommaLocale) {
  const char* name = "de_DE.UTF-8";
  ASSERT_NE(std::setlocale(LC_ALL, name), nullptr)
      << "locale " << name << " missing; run scripts/setup.sh";
  std::locale::global(std::locale(name));
  test::TempDir dir;
  run(envgen_stage(), "out", dir / "e", {{"seed", "8"}, {"cell", "0.05"}, {"height", "2.5"}});
  run(stl_stage(), "dir", dir / "e");
  std::setlocale(LC_ALL, "C");
  std::locale::global(std::locale::classic());
  EXPECT_EQ(test::read_text(dir / "e" / "flow_volume.stl").find(','), std::string::npos);
  EXPECT_EQ(test::read_text(dir / "e" / "walls.stl").find(','), std::string::npos);
  EXPECT_NE(test::read_text(dir / "e" / "flow_volume.stl").find(" 2.5\n"), std::string::npos);
}

TEST(StlStage, BadOccupancyIsAnErrorAndWritesNothing) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "e");
  std::ofstream(dir / "e" / "occupancy.png", std::ios::binary)
      << encode_occupancy_png(OccupancyGrid(10, 10, 0));
  try {
    run(stl_stage(), "dir", dir / "e", {{"cell", "0.1"}, {"height", "2"}});
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("occupancy.png: has no free cells"), std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "flow_volume.stl"));
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "env.json"));
  std::ofstream(dir / "e" / "occupancy.png", std::ios::binary)
      << encode_occupancy_png(OccupancyGrid(10, 10, 1));
  try {
    run(stl_stage(), "dir", dir / "e");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no envgen record"), std::string::npos) << e.what();
  }
}

}  // namespace autogdm

namespace autogdm {

// The environment's facts, typed and read in one place: envgen owns the grid, stl the wall
// surfaces; a value given again must agree, and a missing or damaged record is named.
TEST(EnvironmentRecord, OneOwnerPerFactAndConflictsNameBothValues) {
  test::TempDir dir;
  EnvironmentRecord empty = EnvironmentRecord::read(dir / "e");
  EXPECT_FALSE(empty.grid().has_value());
  std::string error = test::error_of([&] { empty.require_grid("the case stage"); });
  EXPECT_TRUE(test::has(error, "env.json: no envgen record (grid and height) for the case stage"))
      << error;

  test::run_stage_on(envgen_stage(), dir / "e", {{"seed", "5"}, {"size", "6x4"}});
  test::run_stage_on(stl_stage(), dir / "e");
  EnvironmentRecord env = EnvironmentRecord::read(dir / "e");
  ASSERT_TRUE(env.grid().has_value());
  OccupancyGrid plan = read_occupancy_png(dir / "e" / "occupancy.png");
  EXPECT_DOUBLE_EQ(env.grid()->cell, 0.1);
  EXPECT_EQ(env.grid()->width, plan.width);
  EXPECT_EQ(env.grid()->height, plan.height);
  EXPECT_GT(env.grid()->height_m, 0);
  // What envgen wrote reads back as written.
  EnvironmentGrid again = EnvironmentGrid::from_json(env.grid()->to_json(), "test");
  EXPECT_EQ(again.to_json(), env.result("envgen")["grid"]);
  // stl records its surfaces, not the grid a second time.
  EXPECT_FALSE(env.result("stl").contains("cell"));
  EXPECT_FALSE(env.result("stl").contains("height_m"));
  std::vector<WallSurface> walls = env.walls("a test");
  ASSERT_GE(walls.size(), 4u);
  EXPECT_EQ(walls[0].name, "wall_0");
  EXPECT_GT(walls[0].area_m2, 0);
  ASSERT_TRUE(env.wall("wall_1").has_value());
  EXPECT_EQ(env.wall("wall_1")->json, env.result("stl")["walls"][1]);
  EXPECT_FALSE(env.wall("no_such_wall").has_value());

  EXPECT_DOUBLE_EQ(env.owned_value(0, 0.1, "cell", "envgen", "why"), 0.1);
  EXPECT_DOUBLE_EQ(env.owned_value(0.1, 0.1, "cell", "envgen", "why"), 0.1);
  error = test::error_of([&] { env.owned_value(0.05, 0.1, "cell", "envgen", "envgen owns it"); });
  EXPECT_TRUE(test::has(error,
                        "--cell 0.05 m conflicts with the cell of 0.1 m that envgen "
                        "recorded in " +
                            (dir / "e" / "env.json").string() + " (envgen owns it)"))
      << error;

  // A damaged grid record is named, not read as zeros.
  Json raw = read_json_file(dir / "e" / "env.json");
  raw["stages"]["envgen"]["result"]["grid"].erase("width");
  write_json_file(dir / "e" / "env.json", raw);
  error = test::error_of([&] { EnvironmentRecord::read(dir / "e"); });
  EXPECT_TRUE(test::has(error, "env.json stages.envgen.result.grid: damaged grid record")) << error;
}

}  // namespace autogdm

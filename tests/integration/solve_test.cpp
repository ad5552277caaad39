// case + solve with the real OpenFOAM v1912 on a tiny, coarse environment.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "case_stage.hpp"
#include "disperse_stage.hpp"
#include "envgen_stage.hpp"
#include "foam_fields.hpp"
#include "openfoam_backend.hpp"
#include "solve_stage.hpp"
#include "stl_stage.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

void run(const Stage& stage, const std::filesystem::path& dir,
         std::initializer_list<std::pair<std::string, std::string>> extra = {}) {
  test::run_stage_on(stage, dir, extra);
}

// An absurd fixed time step under pimpleFoam: each attempt diverges; returns the error.
std::string diverging_solve(const std::filesystem::path& dir, int attempts) {
  return error_of([&] {
    test::run_stage_on(solve_stage(), dir,
                       {{"solver", "pimpleFoam"},
                        {"delta_t", "20"},
                        {"adjust_time_step", "false"},
                        {"end_time", "400"},
                        {"wind_dt", "100"},
                        {"attempts", std::to_string(attempts)},
                        {"step_budget_s", "120"}});
  });
}

// A 4 x 3 x 2 m room with one box: about 12k CFD cells, solved in ~15 s.
void tiny_environment(const std::filesystem::path& dir) {
  run(envgen_stage(), dir,
      {{"size", "4x3"}, {"rooms", "1"}, {"boxes", "1"}, {"short_walls", "0"}, {"seed", "3"}});
  run(stl_stage(), dir);
}

}  // namespace

TEST(BoundarySelection, LargestCandidatesDistinctAndSeeded) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(), {{"candidates", "4"}, {"seed", "8"}});
  Json b = read_json_file(dir / "boundaries.json");
  ASSERT_EQ(b["candidates"].size(), 4u);
  for (size_t i = 1; i < 4; ++i)
    EXPECT_GE(b["candidates"][i - 1]["area_m2"], b["candidates"][i]["area_m2"]);
  EXPECT_NE(b["inlet"], b["outlet"]);
  bool inlet_is_candidate = false;
  for (const Json& c : b["candidates"]) inlet_is_candidate |= c["name"] == b["inlet"];
  EXPECT_TRUE(inlet_is_candidate);
  std::string first = test::read_text(dir / "boundaries.json");
  run(case_stage(), dir.path(), {{"candidates", "4"}, {"seed", "8"}});
  EXPECT_EQ(test::read_text(dir / "boundaries.json"), first);
  run(case_stage(), dir.path(),
      {{"inlet", "wall_1"}, {"outlet", "wall_2"}, {"inlet_speed", "0.7"}});
  b = read_json_file(dir / "boundaries.json");
  EXPECT_EQ(b["inlet"], "wall_1");
  EXPECT_EQ(b["outlet"], "wall_2");
  // The inlet blows in: OpenFOAM's normals point out, so the refValue is negative.
  EXPECT_TRUE(has(test::read_text(dir / "case" / "0" / "U"), "refValue uniform -0.7;"));
  EXPECT_TRUE(has(test::read_text(dir / "case" / "system" / "snappyHexMeshDict"),
                  "wall_1 { level (1 1); patchInfo { type patch; } }"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"inlet", "wall_99"}});
                  }),
                  "'wall_99' is not a vertical surface"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"inlet", "wall_1"}, {"outlet", "wall_1"}});
                  }),
                  "name the same surface"));
}

TEST(BoundarySelection, PlausibleVentilation) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(), {{"seed", "8"}});
  Json b = read_json_file(dir / "boundaries.json");
  const Json& opening = b["opening"];
  EXPECT_TRUE(opening["within_limit"].get<bool>()) << opening.dump();
  EXPECT_LE(opening["speed_ratio"].get<double>(), 5.0);
  EXPECT_NEAR(opening["expected_max_speed"].get<double>(),
              b["inlet_speed"].get<double>() * opening["speed_ratio"].get<double>(), 1e-9);
  // No candidate is shorter than the minimum width.
  Json stl = read_json_file(dir / "env.json")["stages"]["stl"]["result"];
  std::map<std::string, Json> walls;
  for (const Json& w : stl["walls"]) walls[w["name"]] = w;
  for (const Json& c : b["candidates"]) EXPECT_GE(walls[c["name"]]["length_m"].get<double>(), 1.0);
  // A flow instead of a speed: speed = flow / inlet area.
  run(case_stage(), dir.path(), {{"inlet", "wall_1"}, {"outlet", "wall_3"}, {"inlet_flow", "0.6"}});
  b = read_json_file(dir / "boundaries.json");
  EXPECT_NEAR(b["inlet_speed"].get<double>(), 0.6 / b["inlet_area_m2"].get<double>(), 1e-12);
  EXPECT_NEAR(b["inlet_flow_m3_per_s"].get<double>(), 0.6, 1e-12);
  // The envelope keeps to the room's outer walls: the box's faces are not candidates.
  run(case_stage(), dir.path(), {{"boundary_pool", "envelope"}, {"seed", "8"}});
  b = read_json_file(dir / "boundaries.json");
  double lo_x = 1e9, hi_x = -1e9, lo_y = 1e9, hi_y = -1e9;
  for (const auto& [name, w] : walls) {
    for (const char* end : {"from", "to"}) {
      lo_x = std::min(lo_x, w[end][0].get<double>()),
      hi_x = std::max(hi_x, w[end][0].get<double>());
      lo_y = std::min(lo_y, w[end][1].get<double>()),
      hi_y = std::max(hi_y, w[end][1].get<double>());
    }
  }
  ASSERT_GE(b["candidates"].size(), 2u);
  EXPECT_LT(b["candidates"].size(), walls.size());
  for (const Json& c : b["candidates"]) {
    const Json& w = walls[c["name"]];
    double x0 = w["from"][0], y0 = w["from"][1], x1 = w["to"][0], y1 = w["to"][1];
    bool outer =
        (x0 == x1 && (x0 == lo_x || x0 == hi_x)) || (y0 == y1 && (y0 == lo_y || y0 == hi_y));
    EXPECT_TRUE(outer) << c.dump() << " is not on the room's boundary";
  }
  // Options that contradict each other or leave nothing to choose are named.
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"boundary_pool", "inside"}});
                  }),
                  "--boundary-pool must be all or envelope, not 'inside'"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"inlet_flow", "1"}, {"air_changes", "2"}});
                  }),
                  "not both"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"inlet_flow", "1"}, {"inlet_speed", "2"}});
                  }),
                  "give one"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"min_opening_width", "50"}});
                  }),
                  "fewer than two vertical surfaces of at least --min-opening-width 50 m"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"max_speed_ratio", "0.5"}});
                  }),
                  "--max-speed-ratio 0.5 is out of range: allowed is 1 to 1000"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"floor_level", "3"}});
                  }),
                  "--floor-level must be -1"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"cells_between_levels", "0"}});
                  }),
                  "--cells-between-levels 0 is out of range: allowed is 1 to 8"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"length_scale", "0"}});
                  }),
                  "--length-scale 0 is out of range: allowed is > 0 and <= 10"));
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"background_cell", "1e-4"}});
                  }),
                  "--background-cell 1e-04 is out of range: allowed is 0.02 to 2"));
  // A fine background cell on a large floor: refused from the estimate, before blockMesh.
  test::TempDir large;
  run(envgen_stage(), large.path(), {{"size", "40x40"}, {"rooms", "1"}, {"seed", "3"}});
  run(stl_stage(), large.path());
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), large.path(), {{"background_cell", "0.02"}});
                  }),
                  "-cell background mesh before any refinement; at most 2e7"));
  EXPECT_FALSE(std::filesystem::exists(large / "case"));
}

// Walls on multiples of the 0.1 m cell, floor and ceiling at 0 and 2 m, the background box from
// -0.2 m with 0.2 m cells refined once: every surface is a face of the castellated mesh, so
// `--snap auto` skips snapping and every mesh point stays on the 0.1 m lattice, with the same
// flux balance. A background cell that puts the walls between refined faces keeps snapping.
TEST(Solve, AnAlignedCastellatedMeshIsTheExactFlowVolume) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(),
      {{"inlet", "wall_3"}, {"outlet", "wall_1"}, {"inlet_speed", "0.8"}, {"snap", "auto"}});
  Json mesh = read_json_file(dir / "boundaries.json")["mesh"];
  EXPECT_TRUE(mesh["exact_castellation"].get<bool>()) << mesh.dump();
  EXPECT_FALSE(mesh["snap"].get<bool>());
  EXPECT_TRUE(has(test::read_text(dir / "case" / "system" / "snappyHexMeshDict"),
                  "snap            false;"));
  run(solve_stage(), dir.path(), {{"residual", "3e-4"}});
  EXPECT_TRUE(has(test::read_text(dir / "logs" / "checkMesh.log"), "Mesh OK."));
  Json status = read_json_file(dir / "status.json");
  const Json& a = status["attempts"].back();
  double q_in = a["inlet_flow_m3_per_s"], q_out = a["outlet_flow_m3_per_s"];
  EXPECT_NEAR(q_out, -q_in, 0.01 * std::abs(q_in));
  EXPECT_NEAR(a["mean_inlet_normal_speed"].get<double>(), 0.8, 0.02 * 0.8);
  // Every point on the lattice.
  size_t on_lattice = 0, off_lattice = 0;
  for (const auto& point : read_foam_points(dir / "cfd" / "constant" / "polyMesh" / "points")) {
    bool on = true;
    for (double v : point) on = on && std::abs(v * 10 - std::round(v * 10)) < 1e-6;
    (on ? on_lattice : off_lattice) += 1;
  }
  EXPECT_GT(on_lattice, 1000u);
  EXPECT_EQ(off_lattice, 0u);

  // Snapping asked for, or needed: 0.15 m background cells refine to 0.075 m, off the walls.
  run(case_stage(), dir.path(), {{"snap", "on"}});
  mesh = read_json_file(dir / "boundaries.json")["mesh"];
  EXPECT_TRUE(mesh["snap"].get<bool>());
  EXPECT_TRUE(
      has(test::read_text(dir / "case" / "system" / "snappyHexMeshDict"), "snap            true;"));
  run(case_stage(), dir.path(), {{"snap", "auto"}, {"background_cell", "0.15"}});
  mesh = read_json_file(dir / "boundaries.json")["mesh"];
  EXPECT_FALSE(mesh["exact_castellation"].get<bool>()) << mesh.dump();
  EXPECT_TRUE(mesh["snap"].get<bool>());
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"snap", "sometimes"}});
                  }),
                  "--snap must be auto, on or off, not 'sometimes'"));
}

TEST(Solve, AWallBandRefinesAroundTheWallsAndNeedsWallsStl) {
  test::TempDir dir;
  tiny_environment(dir.path());
  auto cells_with = [&](const std::string& band) {
    // One cell between levels, so the band's own cells stand out in this small room.
    run(case_stage(), dir.path(),
        {{"inlet", "wall_3"},
         {"outlet", "wall_1"},
         {"wall_band", band},
         {"cells_between_levels", "1"}});
    run(solve_stage(), dir.path(), {{"iterations", "30"}});
    return read_json_file(dir / "status.json")["attempts"].back()["cfd_cells"].get<size_t>();
  };
  size_t plain = cells_with("0");
  EXPECT_TRUE(
      has(test::read_text(dir / "case" / "system" / "snappyHexMeshDict"), "refinementRegions {}"));
  size_t banded = cells_with("0.4");
  std::string dict = test::read_text(dir / "case" / "system" / "snappyHexMeshDict");
  EXPECT_TRUE(has(dict, "solids { mode distance; levels ((0.4 1)); }")) << dict;
  EXPECT_TRUE(std::filesystem::exists(dir / "case" / "constant" / "triSurface" / "walls.stl"));
  EXPECT_EQ(read_json_file(dir / "boundaries.json")["mesh"]["wall_band_m"].get<double>(), 0.4);
  EXPECT_GT(banded, plain + plain / 10) << plain << " cells without the band";
  // walls.stl is then an input of the case stage: a changed one makes the case out of date.
  OptionSet banded_options = test::stage_options(case_stage(), {{"dir", dir.path().string()},
                                                                {"inlet", "wall_3"},
                                                                {"outlet", "wall_1"},
                                                                {"wall_band", "0.4"},
                                                                {"cells_between_levels", "1"}});
  std::string why;
  EXPECT_TRUE(stage_up_to_date(case_stage(), banded_options, &why)) << why;
  std::ofstream(dir / "walls.stl", std::ios::app) << "\n";
  EXPECT_FALSE(stage_up_to_date(case_stage(), banded_options, &why));
  EXPECT_EQ(why, "inputs changed");
  std::filesystem::remove(dir / "walls.stl");
  EXPECT_TRUE(has(error_of([&] {
                    run(case_stage(), dir.path(), {{"wall_band", "0.4"}});
                  }),
                  "walls.stl: missing"));
}

TEST(FoamFields, ReadsUniformAndNonuniformAndRefusesDamage) {
  test::TempDir dir;
  std::ofstream(dir / "U") << "FoamFile { class volVectorField; object U; }\ninternalField "
                              "nonuniform List<vector>\n3\n(\n"
                              "(1 2 3)\n(4 5 6)\n(-1e-3 0 7.5)\n)\n;\nboundaryField {}\n";
  auto u = read_foam_vectors(dir / "U");
  ASSERT_EQ(u.size(), 3u);
  EXPECT_EQ(u[2][0], -1e-3);
  EXPECT_EQ(u[2][2], 7.5);
  std::ofstream(dir / "V") << "FoamFile {}\ninternalField uniform 0.25;\n";
  EXPECT_EQ(read_foam_scalars(dir / "V", 4), std::vector<double>(4, 0.25));
  std::ofstream(dir / "cut")
      << "FoamFile {}\ninternalField nonuniform List<vector>\n3\n(\n(1 2 3)\n(4 5";
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "cut"); }),
                  "cut: list length 3 exceeds the file"));
  std::ofstream(dir / "word")
      << "FoamFile {}\ninternalField nonuniform List<vector>\n2\n(\n(1 2 3)\n(4 x 6)\n)\n;\n";
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "word"); }), "word: expected a number"));
  std::ofstream(dir / "none") << "FoamFile {}\nboundaryField {}\n";
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "none"); }), "none: no internalField"));
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "missing"); }), "missing"));
  // A decomposed case's cell map, with OpenFOAM's banner comment after the header.
  std::ofstream(dir / "cellProcAddressing")
      << "FoamFile\n{\n    class labelList;\n    object cellProcAddressing;\n}\n"
         "// * * * * * //\n\n\n4\n(\n7\n0\n3\n12\n)\n";
  EXPECT_EQ(read_foam_labels(dir / "cellProcAddressing"), (std::vector<long long>{7, 0, 3, 12}));
  std::ofstream(dir / "cutLabels") << "FoamFile\n{\n}\n4\n(\n7\n0\n";
  EXPECT_TRUE(has(error_of([&] { read_foam_labels(dir / "cutLabels"); }),
                  "cutLabels: list length 4 exceeds the file"));
  std::ofstream(dir / "endLabels") << "FoamFile\n{\n}\n3\n(\n7\n0\n)\n;\n\n";
  EXPECT_TRUE(
      has(error_of([&] { read_foam_labels(dir / "endLabels"); }), "endLabels: expected a number"));
  std::ofstream(dir / "badLabel") << "FoamFile\n{\n}\n2\n(\n7\n-1.5\n)\n";
  EXPECT_TRUE(has(error_of([&] { read_foam_labels(dir / "badLabel"); }),
                  "badLabel: expected a cell label"));
}

// OpenFOAM's binary format: ASCII header and list length, then the raw values between ( and ).
std::string binary_foam_file(const std::string& cls, const std::string& arch,
                             const std::string& before, const std::string& raw) {
  return "FoamFile\n{\n    version 2.0;\n    format      binary;\n    class       " + cls +
         ";\n    arch        \"" + arch + "\";\n    object x;\n}\n// * * //\n" + before + "(" +
         raw + ")\n";
}

template <class T>
std::string raw_bytes(const std::vector<T>& values) {
  return std::string(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(T));
}

TEST(FoamFields, ReadsBinaryFieldsAndLabelsAndRefusesDamage) {
  test::TempDir dir;
  std::vector<double> u = {1, 2, 3, 0.1, -1e-300, 7.5};  // two vectors, 0.1 kept to the last bit
  std::string arch = "LSB;label=32;scalar=64";
  std::ofstream(dir / "U") << binary_foam_file("volVectorField", arch,
                                               "\ninternalField   nonuniform List<vector> \n2\n",
                                               raw_bytes(u)) +
                                  ";\nboundaryField {}\n";
  auto got = read_foam_vectors(dir / "U");
  ASSERT_EQ(got.size(), 2u);
  EXPECT_EQ(got[1][0], 0.1);
  EXPECT_EQ(got[1][1], -1e-300);
  EXPECT_EQ(got[1][2], 7.5);
  std::vector<double> v = {0.25, 0.5, 0.125};
  std::ofstream(dir / "V") << binary_foam_file(
      "volScalarField", arch, "internalField nonuniform List<scalar> 3", raw_bytes(v));
  EXPECT_EQ(read_foam_scalars(dir / "V"), v);
  // A uniform field stays text in a binary file.
  std::ofstream(dir / "W") << binary_foam_file(
      "volScalarField", arch,
      "internalField uniform 2;\n"
      "boundaryField { x { value nonuniform List<scalar> 1",
      raw_bytes(v).substr(0, 8));
  EXPECT_EQ(read_foam_scalars(dir / "W", 3), std::vector<double>(3, 2.0));
  std::vector<int32_t> labels32 = {7, 0, 3, 12};
  std::ofstream(dir / "cellProcAddressing")
      << binary_foam_file("labelList", arch, "\n\n4\n", raw_bytes(labels32));
  EXPECT_EQ(read_foam_labels(dir / "cellProcAddressing"), (std::vector<long long>{7, 0, 3, 12}));
  std::ofstream(dir / "points") << binary_foam_file("vectorField", arch, "\n2\n", raw_bytes(u));
  auto points = read_foam_points(dir / "points");
  ASSERT_EQ(points.size(), 2u);
  EXPECT_EQ(points[1][0], 0.1);
  std::vector<int64_t> labels64 = {5, 1LL << 40};
  std::ofstream(dir / "wide") << binary_foam_file("labelList", "LSB;label=64;scalar=64", "2\n",
                                                  raw_bytes(labels64));
  EXPECT_EQ(read_foam_labels(dir / "wide"), (std::vector<long long>{5, 1LL << 40}));

  // Damage: a list cut short, a length that overruns, a negative label, other encodings.
  std::string cut = binary_foam_file("volVectorField", arch,
                                     "internalField nonuniform List<vector> 2\n", raw_bytes(u));
  std::ofstream(dir / "cut") << cut.substr(0, cut.size() - 3);  // ")\n" and a byte of data
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "cut"); }), "cut: binary list truncated"));
  std::ofstream(dir / "short") << binary_foam_file(
      "volVectorField", arch, "internalField nonuniform List<vector> 1\n", raw_bytes(u));
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "short"); }),
                  "short: binary list longer than its length"));
  // A length far past the file is refused before anything is allocated for it.
  std::ofstream(dir / "huge") << binary_foam_file(
      "volVectorField", arch, "internalField nonuniform List<vector> 900000000\n", raw_bytes(u));
  EXPECT_TRUE(has(error_of([&] { read_foam_vectors(dir / "huge"); }),
                  "huge: list length 900000000 exceeds the file"));
  std::ofstream(dir / "hugeText")
      << "FoamFile {}\ninternalField nonuniform List<scalar>\n800000000\n(\n1\n2\n)\n;\n";
  EXPECT_TRUE(has(error_of([&] { read_foam_scalars(dir / "hugeText"); }), "exceeds the file"));
  std::vector<int32_t> negative = {4, -2};
  std::ofstream(dir / "negative") << binary_foam_file("labelList", arch, "2", raw_bytes(negative));
  EXPECT_TRUE(has(error_of([&] { read_foam_labels(dir / "negative"); }),
                  "negative: expected a cell label"));
  std::ofstream(dir / "msb") << binary_foam_file("labelList", "MSB;label=32;scalar=64", "1",
                                                 raw_bytes(negative).substr(0, 4));
  EXPECT_TRUE(has(error_of([&] { read_foam_labels(dir / "msb"); }), "msb: big-endian"));
  std::ofstream(dir / "float") << binary_foam_file("volScalarField", "LSB;label=32;scalar=32",
                                                   "internalField nonuniform List<scalar> 1",
                                                   "abcd");
  EXPECT_TRUE(has(error_of([&] { read_foam_scalars(dir / "float"); }), "float: binary scalars"));
}

namespace {
// Three grid cells in a row, the last solid: two CFD cells in grid cell 0 (volumes 1 and 3), none
// in cell 1, one in the solid cell 2.
std::vector<float> three_cells(Resample method) {
  Grid3 g{0.1, {0, 0, 0}, 3, 1, 1};
  std::vector<uint8_t> occ = {kCellFree, kCellFree, kCellSolid};
  std::vector<std::array<double, 3>> centres = {
      {0.02, 0.05, 0.05}, {0.07, 0.05, 0.05}, {0.25, 0.05, 0.05}};
  std::vector<double> volumes = {1, 3, 1};
  std::vector<std::array<double, 3>> u = {{1, 0, 0}, {2, 4, 0}, {9, 9, 9}};
  return resample_to_grid(g, occ, centres, volumes, u, method);
}
}  // namespace

TEST(Resample, VolumeWeightedNearestFilledSolidZero) {
  std::vector<float> out = three_cells(Resample::binned);
  EXPECT_FLOAT_EQ(out[0], 1.75f);
  EXPECT_FLOAT_EQ(out[1], 3.0f);
  EXPECT_FLOAT_EQ(out[3], 1.75f);  // nearest sampled cell
  EXPECT_FLOAT_EQ(out[6], 0.0f);   // solid
}

// GADEN's preprocessing (--resample gaden): each point to its cell, the last one winning; a cell
// no point falls in keeps zero wind, as AutoGDM's published winds do.
TEST(Resample, GadenLeavesCellsWithoutAPointStill) {
  std::vector<float> out = three_cells(Resample::gaden);
  EXPECT_FLOAT_EQ(out[0], 2.0f);  // the last point in cell 0
  EXPECT_FLOAT_EQ(out[1], 4.0f);
  EXPECT_FLOAT_EQ(out[3], 0.0f);  // no point in cell 1: still, not the nearest value
  EXPECT_FLOAT_EQ(out[6], 0.0f);  // solid
}

TEST(Resample, LinearIsExactForALinearFieldOnCoarseAndFineCells) {
  // A 1 m cube of 0.1 m grid cells; CFD cells of 0.2 m (centres 0.1, 0.3, .. 0.9) and, in the
  // plane z < 0.2, of 0.1 m on the grid's own centres.
  Grid3 g{0.1, {0, 0, 0}, 10, 10, 10};
  std::vector<uint8_t> occ(g.cells(), kCellFree);
  auto field = [](double x, double y, double z) {
    return std::array<double, 3>{1 + 2 * x - y + 0.5 * z, 3 * z - x, x + y + z};
  };
  std::vector<std::array<double, 3>> centres, u;
  std::vector<double> volumes;
  for (double z = 0.3; z < 1; z += 0.2)
    for (double y = 0.1; y < 1; y += 0.2)
      for (double x = 0.1; x < 1; x += 0.2) {
        centres.push_back({x, y, z});
        volumes.push_back(0.008);
      }
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) {
        centres.push_back({0.05 + 0.1 * i, 0.05 + 0.1 * j, 0.05 + 0.1 * k});
        volumes.push_back(0.001);
      }
  for (const auto& c : centres) u.push_back(field(c[0], c[1], c[2]));
  std::vector<float> out = resample_to_grid(g, occ, centres, volumes, u, Resample::linear);
  std::vector<float> binned = resample_to_grid(g, occ, centres, volumes, u, Resample::binned);
  double worst = 0, worst_binned = 0;
  // Grid cells with coarse centres around them on every side, and the fine layer.
  for (int k = 0; k < 10; ++k)
    for (int j = 1; j < 9; ++j)
      for (int i = 1; i < 9; ++i) {
        if (k == 1 || k == 2 || k == 9) continue;  // next to the fine layer, past the last
        std::array<double, 3> want = field(0.05 + 0.1 * i, 0.05 + 0.1 * j, 0.05 + 0.1 * k);
        for (int a = 0; a < 3; ++a) {
          size_t at = 3 * g.index(i, j, k) + size_t(a);
          worst = std::max(worst, std::abs(out[at] - want[size_t(a)]));
          worst_binned = std::max(worst_binned, std::abs(binned[at] - want[size_t(a)]));
        }
      }
  EXPECT_LT(worst, 1e-5);
  EXPECT_GT(worst_binned, 0.1);  // the staircase the binned export leaves
}

TEST(Resample, LinearWeightsNeverCrossASolidCell) {
  // Eight cells in x, a wall at i = 3; a large CFD cell right of it reaches over the wall.
  Grid3 g{0.1, {0, 0, 0}, 8, 1, 1};
  std::vector<uint8_t> occ(g.cells(), kCellFree);
  occ[3] = kCellSolid;
  std::vector<std::array<double, 3>> centres = {{0.1, 0.05, 0.05}, {0.45, 0.05, 0.05}};
  std::vector<double> volumes = {0.008, 0.027};  // edges 0.2 and 0.3 m
  std::vector<std::array<double, 3>> u = {{1, 0, 0}, {-1, 0, 0}};
  std::vector<float> out = resample_to_grid(g, occ, centres, volumes, u, Resample::linear);
  for (int i : {0, 1, 2}) EXPECT_FLOAT_EQ(out[3 * size_t(i)], 1.0f) << i;
  EXPECT_FLOAT_EQ(out[3 * 3], 0.0f);
  for (int i : {4, 5, 6, 7}) EXPECT_FLOAT_EQ(out[3 * size_t(i)], -1.0f) << i;
}

TEST(Resample, AnUnknownMethodIsRefusedByName) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(), {{"inlet", "wall_3"}, {"outlet", "wall_1"}});
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"resample", "nearest"}});
                  }),
                  "--resample must be one of linear, binned, gaden, not 'nearest'"));
  EXPECT_FALSE(std::filesystem::exists(dir / "wind.h5"));
}

TEST(Solve, SteadyFlowBalancesAndMatchesTheInlet) {
  test::TempDir dir;
  tiny_environment(dir.path());
  // Through-flow from the left wall to the right one. (With the inlet on the box's face the jet
  // has more than one steady state: --np 1 and 2 then differ by 4 % RMS at any residual.)
  run(case_stage(), dir.path(),
      {{"inlet", "wall_3"}, {"outlet", "wall_1"}, {"inlet_speed", "0.8"}});
  run(solve_stage(), dir.path(), {{"residual", "3e-4"}});
  Json status = read_json_file(dir / "status.json");
  EXPECT_EQ(status["outcome"], "converged");
  const Json& a = status["attempts"].back();
  double q_in = a["inlet_flow_m3_per_s"], q_out = a["outlet_flow_m3_per_s"];
  EXPECT_LT(q_in, 0) << "the inlet must blow into the domain";
  EXPECT_NEAR(q_out, -q_in, 0.01 * std::abs(q_in));
  EXPECT_NEAR(a["mean_inlet_normal_speed"].get<double>(), 0.8, 0.02 * 0.8);
  EXPECT_TRUE(has(test::read_text(dir / "logs" / "checkMesh.log"), "Mesh OK."));
  // Converged on the exported wind: the last change below the tolerance, gated residuals below
  // theirs, and the solver stopped there rather than at the iteration limit.
  const Json& c = a["convergence"];
  EXPECT_EQ(c["state"], "converged");
  EXPECT_LT(c["field_change"].get<double>(), 0.005);
  for (const char* f : {"p", "Ux", "Uy", "k", "epsilon"})
    EXPECT_LT(c["residuals"][f].get<double>(), 3e-4) << f;
  EXPECT_LT(c["iterations"].get<int>(), 1000);
  EXPECT_GE(c["history"].size(), 3u);
  EXPECT_TRUE(has(test::read_text(dir / "logs" / "simpleFoam.log"), "USER REQUESTED ABORT"));
  EXPECT_TRUE(std::filesystem::exists(dir / "convergence.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cfd" / "system" / "controlDict"));
  EXPECT_FALSE(std::filesystem::exists(dir / "cfd.new"));  // moved into place on success
  FieldFile wind(dir / "wind.h5");
  std::vector<float> frame = wind.read_frame(0);
  double fastest = 0;
  size_t outlets = 0;
  for (size_t c = 0; c < wind.meta().grid.cells(); ++c) {
    double speed = std::hypot(frame[3 * c], frame[3 * c + 1], frame[3 * c + 2]);
    if (wind.meta().occupancy[c] == kCellSolid) {
      EXPECT_EQ(speed, 0.0);
    }
    outlets += wind.meta().occupancy[c] == kCellOutlet;
    fastest = std::max(fastest, speed);
  }
  EXPECT_GT(fastest, 0.5 * 0.8);
  EXPECT_LT(fastest, 4 * 0.8);
  EXPECT_GT(outlets, 0u);
  EXPECT_EQ(wind.meta().provenance["solver"]["version"], "v1912");

  // Two processes give the same flow within solver tolerance.
  test::TempDir two;
  tiny_environment(two.path());
  run(case_stage(), two.path(),
      {{"inlet", "wall_3"}, {"outlet", "wall_1"}, {"inlet_speed", "0.8"}});
  run(solve_stage(), two.path(), {{"np", "2"}, {"residual", "3e-4"}});
  std::vector<float> parallel = FieldFile(two / "wind.h5").read_frame(0);
  double diff = 0, norm = 0;
  for (size_t i = 0; i < frame.size(); ++i) {
    diff += (frame[i] - parallel[i]) * double(frame[i] - parallel[i]);
    norm += double(frame[i]) * frame[i];
  }
  EXPECT_LT(std::sqrt(diff / norm), 0.01) << "relative RMS difference between --np 1 and --np 2";
  std::cout << "relative RMS wind difference np 1 vs 2: " << std::sqrt(diff / norm) << "\n";

  // Export of an existing finished case, as a user with their own CFD would.
  std::filesystem::remove(dir / "wind.h5");
  run(solve_stage(), dir.path(), {{"export_only", "true"}, {"residual", "3e-4"}});
  EXPECT_EQ(FieldFile(dir / "wind.h5").read_frame(0), frame);

  // The same case converted to OpenFOAM's binary format (foamFormatConvert) exports the same
  // wind: binary mesh, cell geometry and velocity are read (the cell geometry, written in full
  // precision now, moves the weights in their last digits).
  std::filesystem::path binary = dir / "binary-case";
  std::filesystem::copy(dir / "cfd", binary, std::filesystem::copy_options::recursive);
  std::string control = test::read_text(binary / "system" / "controlDict");
  size_t at = control.find("writeFormat     ascii;");
  ASSERT_NE(at, std::string::npos);
  control.replace(at, 22, "writeFormat     binary;");
  std::ofstream(binary / "system" / "controlDict") << control;
  ASSERT_EQ(test::run_command("cd '" + binary.string() +
                              "' && WM_PROJECT_DIR=/usr/share/openfoam foamFormatConvert > "
                              "convert.log 2>&1")
                .exit_code,
            0);
  ASSERT_TRUE(has(test::read_text(binary / "constant" / "polyMesh" / "points"), "binary"));
  std::filesystem::remove(dir / "wind.h5");
  run(solve_stage(), dir.path(), {{"export_only", "true"}, {"case", binary.string()}});
  std::vector<float> from_binary = FieldFile(dir / "wind.h5").read_frame(0);
  ASSERT_EQ(from_binary.size(), frame.size());
  double worst = 0;
  for (size_t i = 0; i < frame.size(); ++i)
    worst = std::max(worst, double(std::abs(from_binary[i] - frame[i])));
  EXPECT_LT(worst, 1e-5) << "largest difference, m/s";
}

// A transient wind (issue 31 item 2): pimpleFoam's frames from --spin-up to --end-time every
// --wind-dt, and a dispersion through them by GADEN's looping rule; a spin-up at or past the end
// is refused before anything meshes.
TEST(Solve, ATransientExportsItsFramesAfterTheSpinUp) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path());
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(),
                        {{"solver", "pimpleFoam"}, {"end_time", "1"}, {"spin_up", "1"}});
                  }),
                  "--spin-up 1 s is not before --end-time 1 s"));
  EXPECT_FALSE(std::filesystem::exists(dir / "cfd"));
  run(solve_stage(), dir.path(),
      {{"solver", "pimpleFoam"}, {"end_time", "1"}, {"spin_up", "0.5"}, {"wind_dt", "0.25"}});
  FieldFile wind(dir / "wind.h5");
  ASSERT_EQ(wind.times().size(), 3u);
  EXPECT_NEAR(wind.times()[0], 0.5, 1e-9);
  EXPECT_NEAR(wind.times()[2], 1.0, 1e-9);
  EXPECT_NE(wind.read_frame(0), wind.read_frame(2));  // the flow still develops
  run(disperse_stage(), dir.path(), {{"sim_time", "3"}, {"wind_loop_from", "1"}});
  EXPECT_EQ(FieldFile(dir / "gas.h5").frame_count(), 4u);
  EXPECT_TRUE(has(error_of([&] {
                    run(disperse_stage(), dir.path(), {{"wind_loop_from", "3"}});
                  }),
                  "--wind-loop-from 3: "));
}

TEST(Solve, AFieldThatKeepsChangingIsNeverCalledConverged) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(),
      {{"inlet", "wall_3"}, {"outlet", "wall_1"}, {"inlet_speed", "0.8"}});
  // The field change cannot get below 1e-12 in 75 iterations; with no unsteady verdict allowed
  // this early the solve must end capped, with the flow exported and the verdict recorded.
  run(solve_stage(), dir.path(),
      {{"field_tolerance", "1e-12"},
       {"iterations", "75"},
       {"unsteady_after", "1000"},
       {"np", "1"}});
  Json status = read_json_file(dir / "status.json");
  EXPECT_EQ(status["outcome"], "capped");
  const Json& c = status["attempts"].back()["convergence"];
  EXPECT_EQ(c["state"], "capped");
  EXPECT_EQ(c["iterations"], 75);
  EXPECT_GT(c["field_change"].get<double>(), 1e-12);
  EXPECT_TRUE(std::filesystem::exists(dir / "wind.h5"));
  Json record = read_json_file(dir / "env.json")["stages"]["solve"]["result"];
  EXPECT_EQ(record["outcome"], "capped");
  EXPECT_FALSE(record["converged"].get<bool>());
  // Options that cannot work are refused up front.
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"field_window", "30"}});
                  }),
                  "--field-window must be a multiple of --check-every"));
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"unsteady", "ignore"}});
                  }),
                  "--unsteady must be average or stop"));
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"initial_field", "potentail"}});
                  }),
                  "--initial-field must be uniform or potential, not 'potentail'"));
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"relax_u", "1.5"}});
                  }),
                  "--relax-u 1.5 is out of range: allowed is > 0 and <= 1"));
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"p_rel_tol", "-1"}});
                  }),
                  "--p-rel-tol -1 is out of range: allowed is >= 0 and < 1"));
  EXPECT_TRUE(has(error_of([&] {
                    run(solve_stage(), dir.path(), {{"np", "-2"}});
                  }),
                  "--np -2 is out of range: allowed is 0 to 1024"));
}

TEST(Solve, DivergenceAndTimeoutsEndAsFailuresKeepingThePreviousFlow) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(), {{"seed", "2"}, {"inlet_speed", "2"}});
  // A previous complete solve's outputs (a stand-in flow and case): a failed solve must leave
  // them as they were, and keep its own failed case in cfd.new/ for inspection.
  FieldMetadata previous;
  previous.kind = FieldKind::kWind;
  previous.grid = {0.5, {0, 0, 0}, 2, 2, 2};
  previous.occupancy.assign(8, kCellFree);
  {
    FieldWriter writer(dir / "wind.h5", previous);
    writer.append_frame(0, std::vector<float>(24, 0.25f));
    writer.finish();
  }
  std::string old_wind = test::read_text(dir / "wind.h5");
  std::filesystem::create_directories(dir / "cfd" / "system");
  std::ofstream(dir / "cfd" / "system" / "controlDict") << "the previous case\n";
  std::string message = diverging_solve(dir.path(), 1);
  EXPECT_TRUE(has(message, "diverged")) << message;
  EXPECT_EQ(read_json_file(dir / "status.json")["outcome"], "diverged");
  EXPECT_EQ(test::read_text(dir / "wind.h5"), old_wind);
  EXPECT_EQ(test::read_text(dir / "cfd" / "system" / "controlDict"), "the previous case\n");
  EXPECT_TRUE(std::filesystem::exists(dir / "cfd.new" / "system" / "controlDict"));

  message = error_of([&] {
    run(solve_stage(), dir.path(),
        {{"step_budget_s", "3"}, {"iterations", "5000"}, {"residual", "1e-9"}});
  });
  EXPECT_TRUE(has(message, "timed_out")) << message;
  EXPECT_TRUE(has(message, "killed")) << message;
  EXPECT_EQ(test::read_text(dir / "wind.h5"), old_wind);
  EXPECT_EQ(test::read_text(dir / "cfd" / "system" / "controlDict"), "the previous case\n");
  Json status = read_json_file(dir / "status.json");
  EXPECT_EQ(status["outcome"], "timed_out");
}

}  // namespace autogdm

namespace autogdm {
namespace {

std::map<std::string, std::string> files_under(const std::filesystem::path& root) {
  std::map<std::string, std::string> out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root))
    if (e.is_regular_file())
      out[std::filesystem::relative(e.path(), root).string()] = test::read_text(e.path());
  return out;
}

}  // namespace

// The solve's retries replay the boundary pairs the case stage drew ahead, through the back-end,
// without the case stage's code: the case a retry writes is the one the case stage would write
// for that attempt, byte for byte.
TEST(SolverBackend, ARetryReplaysTheCaseStagesNextPairExactly) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(), {{"seed", "5"}, {"retry_pairs", "2"}});
  Json result = EnvironmentRecord::read(dir.path()).result("case");
  ASSERT_EQ(result["retries"].size(), 2u);
  const Json& retry = result["retries"][0];
  EXPECT_EQ(retry["boundaries"]["attempt"], 1);
  EXPECT_EQ(retry["backend_case"]["inlet"], retry["boundaries"]["inlet"]);

  SolverSettings settings;
  settings.processors = 2;
  settings.monitor_every = 25;
  settings.iterations = 777;
  auto backend = make_openfoam_backend(dir / "replayed", dir / "logs", dir.path(), settings, {});
  backend->prepare(dir / "case", retry["backend_case"]);

  // What the case stage's own code writes for attempt 1, with the same solver settings.
  OptionSet o("case");
  case_stage().declare(o);
  o.set_text("dir", dir.path().string(), OptionSource::kCommandLine);
  o.set_text("seed", "5", OptionSource::kCommandLine);
  CaseChoice direct = choose_case(dir.path(), o, 1);
  EXPECT_EQ(direct.boundaries, retry["boundaries"]);
  FoamCaseSpec spec = direct.spec;
  spec.case_dir = dir / "direct";
  spec.processors = 2;
  spec.monitor_every = 25;
  spec.iterations = 777;
  write_openfoam_case(spec);
  auto replayed = files_under(dir / "replayed"), expected = files_under(dir / "direct");
  EXPECT_EQ(replayed.size(), expected.size());
  for (const auto& [name, text] : expected) EXPECT_EQ(replayed[name], text) << name;

  // The first attempt copies case/ as the case stage wrote it, with the solve's dictionaries.
  backend->prepare(dir / "case", nullptr);
  EXPECT_EQ(test::read_text(dir / "replayed" / "0" / "U"),
            test::read_text(dir / "case" / "0" / "U"));
  EXPECT_TRUE(
      has(test::read_text(dir / "replayed" / "system" / "controlDict"), "endTime         777;"));

  // A damaged description is named.
  Json damaged = retry["backend_case"];
  damaged.erase("patches");
  std::string error = error_of([&] { backend->prepare(dir / "case", damaged); });
  EXPECT_TRUE(has(error, "damaged OpenFOAM case description")) << error;
  EXPECT_TRUE(has(error, "patches")) << error;
}

// A solve of a case recorded without pairs for retries (an older case stage, or --retry-pairs 0)
// tries only its own pair.
TEST(SolverBackend, AttemptsAreBoundedByThePairsTheCaseStageDrew) {
  test::TempDir dir;
  tiny_environment(dir.path());
  run(case_stage(), dir.path(), {{"seed", "2"}, {"inlet_speed", "2"}, {"retry_pairs", "0"}});
  std::string message = diverging_solve(dir.path(), 3);
  EXPECT_TRUE(has(message, "diverged")) << message;
  Json status = read_json_file(dir / "status.json");
  EXPECT_EQ(status["attempts"].size(), 1u) << status.dump();
}

}  // namespace autogdm

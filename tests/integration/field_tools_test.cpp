// autogdm inspect and autogdm render on small gas and wind files.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>

#include "autogdm/formats/field_file.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::has;

FieldMetadata metadata(FieldKind kind) {
  FieldMetadata m;
  m.kind = kind;
  m.grid = {0.1, {0, 0, 0}, 40, 30, 6};
  m.occupancy.assign(m.grid.cells(), kCellFree);
  for (int k = 0; k < m.grid.nz; ++k)
    for (int j = 0; j < m.grid.ny; ++j)
      for (int i = 0; i < m.grid.nx; ++i) {
        bool wall =
            i == 0 || j == 0 || i == m.grid.nx - 1 || j == m.grid.ny - 1 || (i == 20 && j < 18);
        if (wall) m.occupancy[m.grid.index(i, j, k)] = kCellSolid;
        if (i == m.grid.nx - 2 && j > 10 && j < 20)
          m.occupancy[m.grid.index(i, j, k)] = kCellOutlet;
      }
  m.gas = "ethanol";
  m.sources = {{"point", {0.8, 1.5, 0.25}, {0, 0, 0}}};
  m.provenance = {{"tool", "field_tools_test"}};
  return m;
}

void write_files(const test::TempDir& dir) {
  FieldMetadata gas = metadata(FieldKind::kGas);
  FieldWriter g(dir / "gas.h5", gas);
  for (int t = 0; t < 8; ++t) {
    std::vector<float> frame(gas.grid.cells(), 0.0f);
    for (int k = 0; k < 6; ++k)
      for (int j = 1; j < 29; ++j)
        for (int i = 1; i < 39; ++i) {
          double dx = (i + 0.5) * 0.1 - 0.8 - 0.2 * t, dy = (j + 0.5) * 0.1 - 1.5;
          double value = 50 * std::exp(-(dx * dx + dy * dy) / 0.1);
          if (value > 0.5 && gas.occupancy[gas.grid.index(i, j, k)] == kCellFree)
            frame[gas.grid.index(i, j, k)] = float(value);
        }
    g.append_frame(t, frame);
  }
  g.finish();
  FieldMetadata wind = metadata(FieldKind::kWind);
  FieldWriter w(dir / "wind.h5", wind);
  std::vector<float> frame(wind.frame_values(), 0.0f);
  for (size_t c = 0; c < wind.grid.cells(); ++c) {
    if (wind.occupancy[c] == kCellSolid) continue;
    frame[3 * c] = 0.5f;
    frame[3 * c + 1] = 0.1f;
  }
  w.append_frame(0, frame);
  w.finish();
}

}  // namespace

TEST(FieldTools, InspectReportsEverything) {
  test::TempDir dir;
  write_files(dir);
  auto gas = test::run_command("autogdm inspect " + (dir / "gas.h5").string());
  ASSERT_EQ(gas.exit_code, 0) << gas.output;
  for (const char* part :
       {"autogdm.gas format 1.0", "40 x 30 x 6 cells", "frames: 8, t = 0 .. 7 s",
        "concentration [ppm]: min 0, max", "/concentration", "checksums: all 8 frames verified",
        "gas: ethanol; sources: point at (0.8, 1.5, 0.25) m", "field_tools_test"}) {
    EXPECT_TRUE(has(gas.output, part)) << part << "\n" << gas.output;
  }
  auto wind = test::run_command("autogdm inspect " + (dir / "wind.h5").string());
  EXPECT_TRUE(has(wind.output, "wind speed [m/s]")) << wind.output;
  auto probe = test::run_command("autogdm inspect " + (dir / "wind.h5").string() +
                                 " --probe 1.05,1.55,0.25,0");
  EXPECT_EQ(probe.exit_code, 0);
  EXPECT_TRUE(has(probe.output, "0.5 0.1 0 m/s")) << probe.output;
  auto at_source = test::run_command("autogdm inspect " + (dir / "gas.h5").string() +
                                     " --probe 0.85,1.55,0.25,0");
  EXPECT_TRUE(has(at_source.output, "ppm")) << at_source.output;
  EXPECT_GT(std::stod(at_source.output), 40.0);
}

TEST(FieldTools, InspectNamesDamagedFramesAndFails) {
  test::TempDir dir;
  write_files(dir);
  std::string bytes = test::read_text(dir / "gas.h5");
  // Damage a byte well inside the file's data area (past the header and the first chunks).
  size_t at = bytes.size() * 3 / 4;
  bytes[at] = char(bytes[at] ^ 0x5a);
  std::ofstream(dir / "bad.h5", std::ios::binary) << bytes;
  auto result = test::run_command("autogdm inspect " + (dir / "bad.h5").string());
  EXPECT_NE(result.exit_code, 0) << result.output;
  EXPECT_TRUE(has(result.output, "bad.h5")) << result.output;
  auto not_hdf5 = test::run_command("autogdm inspect " + (dir / "gas.xdmf").string());
  EXPECT_NE(not_hdf5.exit_code, 0);
  EXPECT_TRUE(has(not_hdf5.output, "gas.xdmf: not an HDF5 file")) << not_hdf5.output;
}

TEST(FieldTools, RenderWritesPicturesAndVideo) {
  test::TempDir dir;
  write_files(dir);
  auto result = test::run_command("autogdm render " + dir.path().string() + " --out " +
                                  (dir / "pics").string() + " --video --times 0,3,7");
  ASSERT_EQ(result.exit_code, 0) << result.output;
  for (const char* name : {"gas_t0.png", "gas_t3.png", "gas_t7.png", "gas_mean.png",
                           "gas_sheet.png", "wind_t0.png", "wind_mean.png"}) {
    cv::Mat image = cv::imread((dir / "pics" / name).string());
    ASSERT_FALSE(image.empty()) << name;
    EXPECT_GT(image.cols, 300) << name;
  }
  EXPECT_GT(std::filesystem::file_size(dir / "pics" / "gas.avi"), 1000u);
  cv::VideoCapture video((dir / "pics" / "gas.avi").string());
  if (video.isOpened()) {
    EXPECT_EQ(int(video.get(cv::CAP_PROP_FRAME_COUNT)), 8);
  }
  auto missing = test::run_command("autogdm render " + (dir / "pics").string() + " --out " +
                                   (dir / "x").string());
  EXPECT_NE(missing.exit_code, 0);
  EXPECT_TRUE(has(missing.output, "holds neither gas.h5 nor wind.h5")) << missing.output;
}

}  // namespace autogdm

#include "image_import.hpp"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "autogdm/formats/error.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

ImportedPlan import(const std::filesystem::path& path, double scale = 0) {
  ImageImportParams p;
  p.image = path;
  p.scale = scale;
  return import_floor_plan(p);
}

}  // namespace

TEST(ImageImport, KeepsLargestRegionDropsSealedPockets) {
  ImportedPlan plan = import(test::fixture("islands.png"));
  EXPECT_EQ(plan.grid.width, 100);
  EXPECT_EQ(plan.grid.height, 80);
  // Hall interior 98 x 78 minus the two blocks (their sealed pockets become solid) and the 4x4
  // pillar; the 1-cell pillar is under the 0.05 m^2 speck area and goes.
  int64_t expected = 98 * 78 - 20 * 30 - 20 * 30 - 16;
  EXPECT_EQ(plan.grid.count_free(), expected);
  EXPECT_EQ(plan.report["free_components"], 3);  // the hall and the two pockets
  EXPECT_FALSE(plan.report["border_closed"].get<bool>());
}

TEST(ImageImport, NoisyRgbPhotoAtHalfCellScale) {
  ImportedPlan plan = import(test::fixture("noisy_plan_rgb.png"), 0.05);
  EXPECT_EQ(plan.grid.width, 100);
  EXPECT_EQ(plan.grid.height, 80);
  EXPECT_EQ(plan.report["threshold_method"], "otsu");
  // Three rooms joined through the two doors: the dust is gone and no room is lost.
  double fraction = double(plan.grid.count_free()) / double(plan.grid.cells.size());
  EXPECT_GT(fraction, 0.9);
  // The wall between the left and right halves survives the down-sampling (at x = 49).
  int solid_in_wall = 0;
  for (int y = 0; y < plan.grid.height; ++y) solid_in_wall += !plan.grid.is_free(49, y);
  EXPECT_GT(solid_in_wall, 60);
}

TEST(ImageImport, JpegAndPgmAndRgba) {
  test::TempDir dir;
  cv::Mat plan = cv::imread(test::fixture("islands.png").string(), cv::IMREAD_GRAYSCALE);
  cv::imwrite((dir / "plan.jpg").string(), plan, {cv::IMWRITE_JPEG_QUALITY, 90});
  cv::imwrite((dir / "plan.pgm").string(), plan);
  EXPECT_EQ(import(dir / "plan.pgm").grid, import(test::fixture("islands.png")).grid);
  ImportedPlan jpeg = import(dir / "plan.jpg");
  EXPECT_EQ(jpeg.report["image"]["format"], "JPEG");
  EXPECT_NEAR(double(jpeg.grid.count_free()),
              double(import(test::fixture("islands.png")).grid.count_free()), 50);
  ImportedPlan rgba = import(test::fixture("rgba_plan.png"));
  EXPECT_EQ(rgba.grid.count_free(), 58 * 38 - 2 * 20);  // transparent floor is free
}

TEST(ImageImport, BorderIsClosedAndSaid) {
  ImportedPlan plan = import(test::fixture("touches_border.png"));
  EXPECT_TRUE(plan.report["border_closed"].get<bool>());
  EXPECT_FALSE(plan.grid.is_free(0, 0));
  EXPECT_EQ(plan.grid.count_free(), 38 * 28 - 100);
}

TEST(ImageImport, BadImagesNameTheFile) {
  test::TempDir dir;
  EXPECT_NE(error_of([&] {
              import(test::fixture("all_black.png"));
            }).find("all_black.png: the image has no free pixels"),
            std::string::npos);
  std::string png = test::read_text(test::fixture("islands.png"));
  std::ofstream(dir / "cut.png", std::ios::binary) << png.substr(0, png.size() - 40);
  EXPECT_NE(
      error_of([&] { import(dir / "cut.png"); }).find("cut.png: PNG image is corrupt or truncated"),
      std::string::npos);
  std::ofstream(dir / "notes.png") << "these are my notes";
  EXPECT_NE(error_of([&] { import(dir / "notes.png"); }).find("notes.png: not an image"),
            std::string::npos);
  EXPECT_NE(error_of([&] { import(dir / "nope.png"); }).find("nope.png: image file does not exist"),
            std::string::npos);
  EXPECT_NE(error_of([&] { import(test::fixture("islands.png"), 20.0); }).find("over the limit"),
            std::string::npos);
}

}  // namespace autogdm

namespace autogdm {

// An AutoGDM-style plan: a dark floor, light walls (a border and one wall spur), 140 px for 10 m.
TEST(ImageImport, DarkFloorIsDetectedAndSizeGivesTheScale) {
  test::TempDir dir;
  cv::Mat plan(140, 140, CV_8UC1, cv::Scalar(0));
  for (cv::Rect r : {cv::Rect(0, 0, 140, 3), cv::Rect(0, 137, 140, 3), cv::Rect(0, 0, 3, 140),
                     cv::Rect(137, 0, 3, 140), cv::Rect(69, 0, 2, 60)})
    plan(r).setTo(cv::Scalar(255));
  cv::imwrite((dir / "plan.png").string(), plan);
  ImageImportParams p;
  p.image = dir / "plan.png";
  p.width_m = 10;
  p.height_m = 10;
  ImportedPlan plan_auto = import_floor_plan(p);
  EXPECT_EQ(plan_auto.report["floor"], "dark");
  EXPECT_TRUE(has(plan_auto.report["floor_from"].get<std::string>(), "auto"));
  EXPECT_NEAR(plan_auto.report["scale_m_per_px"].get<double>(), 10.0 / 140, 1e-12);
  EXPECT_EQ(plan_auto.grid.width, 100);
  EXPECT_EQ(plan_auto.grid.height, 100);
  EXPECT_GT(double(plan_auto.grid.count_free()) / 1e4, 0.85);
  // The spur survives: cells at x = 5 m in the top 4 m are solid.
  EXPECT_FALSE(plan_auto.grid.is_free(50, 80));
  // Forcing the light floor makes the walls the floor: a thin region, not the room.
  p.floor = "light";
  EXPECT_LT(double(import_floor_plan(p).grid.count_free()) / 1e4, 0.2);
  // A size that does not fit the pixels' aspect is refused, naming the file.
  p.floor = "sideways";
  EXPECT_TRUE(has(error_of([&] { import_floor_plan(p); }), "--floor must be auto, light or dark"));
  p.floor = "auto";
  p.height_m = 14;
  std::string message = error_of([&] { import_floor_plan(p); });
  EXPECT_TRUE(has(message, "plan.png")) << message;
  EXPECT_TRUE(has(message, "--size")) << message;
}

}  // namespace autogdm

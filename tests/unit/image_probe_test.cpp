#include "autogdm/formats/image_probe.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

// A PNG signature and IHDR chunk claiming the given size, and nothing else.
std::string png_header(uint32_t width, uint32_t height) {
  std::string bytes = "\x89PNG\r\n\x1a\n";
  bytes += std::string("\0\0\0\x0dIHDR", 8);
  for (uint32_t v : {width, height}) {
    for (int shift = 24; shift >= 0; shift -= 8) bytes += char((v >> shift) & 0xff);
  }
  bytes += std::string("\x08\x00\x00\x00\x00", 5);
  return bytes;
}

}  // namespace

TEST(ImageProbe, ReadsSizesOfEachFormat) {
  test::TempDir dir;
  cv::Mat image(37, 53, CV_8UC1, cv::Scalar(255));
  for (const char* ext : {".png", ".jpg", ".pgm"}) {
    std::string path = (dir / (std::string("a") + ext)).string();
    ASSERT_TRUE(cv::imwrite(path, image));
    ImageHeader header = probe_image(path);
    EXPECT_EQ(header.width, 53) << ext;
    EXPECT_EQ(header.height, 37) << ext;
  }
}

TEST(ImageProbe, RefusesBadFiles) {
  test::TempDir dir;
  EXPECT_NE(error_of([&] { probe_image(dir / "missing.png"); }).find("does not exist"),
            std::string::npos);
  std::ofstream(dir / "text.png") << "hello, I am not an image\n";
  EXPECT_NE(error_of([&] { probe_image(dir / "text.png"); }).find("text.png: not an image"),
            std::string::npos);
  std::ofstream(dir / "empty.png");
  EXPECT_NE(error_of([&] { probe_image(dir / "empty.png"); }).find("empty"), std::string::npos);
  std::ofstream(dir / "huge.png", std::ios::binary) << png_header(30000, 30000);
  EXPECT_NE(error_of([&] { probe_image(dir / "huge.png"); }).find("over the limit"),
            std::string::npos);
  std::ofstream(dir / "short.png", std::ios::binary) << png_header(10, 10).substr(0, 14);
  EXPECT_NE(error_of([&] { probe_image(dir / "short.png"); }).find("truncated"), std::string::npos);
}

TEST(OccupancyPng, RoundTripsAndKeepsYUp) {
  test::TempDir dir;
  OccupancyGrid grid(5, 3, 0);
  grid.at(1, 0) = 1;  // bottom row
  grid.at(3, 2) = 1;  // top row
  std::ofstream(dir / "o.png", std::ios::binary) << encode_occupancy_png(grid);
  EXPECT_EQ(read_occupancy_png(dir / "o.png"), grid);
  cv::Mat image = cv::imread((dir / "o.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(image.at<uint8_t>(2, 1), 255);  // image row 2 is y = 0
  EXPECT_EQ(image.at<uint8_t>(0, 3), 255);
  EXPECT_EQ(encode_occupancy_png(grid), encode_occupancy_png(grid));
}

TEST(OccupancyPng, CorruptDataIsAnError) {
  test::TempDir dir;
  OccupancyGrid grid(40, 40, 1);
  std::string bytes = encode_occupancy_png(grid);
  std::ofstream(dir / "cut.png", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  EXPECT_NE(error_of([&] { read_occupancy_png(dir / "cut.png"); }).find("corrupt or truncated"),
            std::string::npos);
}

}  // namespace autogdm

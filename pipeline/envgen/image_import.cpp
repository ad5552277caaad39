#include "image_import.hpp"

#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/image_probe.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/occupancy_ops.hpp"
#include "layout_generator.hpp"

namespace autogdm {

namespace {

cv::Mat to_gray8(const cv::Mat& raw) {
  cv::Mat image = raw;
  if (image.depth() == CV_16U) image.convertTo(image, CV_8U, 1.0 / 257.0);
  if (image.depth() != CV_8U) image.convertTo(image, CV_8U);
  cv::Mat gray;
  switch (image.channels()) {
    case 1:
      gray = image;
      break;
    case 3:
      cv::cvtColor(image, gray, cv::COLOR_BGR2GRAY);
      break;
    case 4: {
      // Composite over white: a transparent background is open floor.
      cv::Mat bgr;
      cv::cvtColor(image, bgr, cv::COLOR_BGRA2BGR);
      cv::cvtColor(bgr, gray, cv::COLOR_BGR2GRAY);
      std::vector<cv::Mat> planes;
      cv::split(image, planes);
      for (int r = 0; r < gray.rows; ++r) {
        uint8_t* g = gray.ptr<uint8_t>(r);
        const uint8_t* a = planes[3].ptr<uint8_t>(r);
        for (int c = 0; c < gray.cols; ++c)
          g[c] = uint8_t((g[c] * a[c] + 255 * (255 - a[c])) / 255);
      }
      break;
    }
    default:
      throw Error("image has " + std::to_string(image.channels()) +
                  " channels; expected 1, 3 or 4");
  }
  return gray;
}

}  // namespace

ImportedPlan import_floor_plan(const ImageImportParams& params) {
  const std::string name = params.image.string();
  ImageHeader header = probe_image(params.image);
  std::string bytes = read_file_bytes(params.image);
  cv::Mat raw =
      cv::imdecode(cv::Mat(1, int(bytes.size()), CV_8UC1, bytes.data()), cv::IMREAD_UNCHANGED);
  if (raw.empty()) {
    throw Error(name + ": " + header.format + " image is corrupt or truncated (cannot decode it)");
  }
  cv::Mat gray = to_gray8(raw);

  cv::Mat free_mask;  // 255 where free
  double used_threshold = params.threshold;
  if (params.threshold < 0) {
    used_threshold = cv::threshold(gray, free_mask, 0, 255, cv::THRESH_BINARY | cv::THRESH_OTSU);
  } else {
    if (params.threshold > 255) throw Error("--threshold must be within 0..255 (or -1 for Otsu)");
    cv::threshold(gray, free_mask, params.threshold, 255, cv::THRESH_BINARY);
  }
  std::string floor = params.invert ? "dark" : params.floor;
  std::string floor_reason = params.invert ? "--invert" : "given";
  if (floor == "auto") {
    int mx = free_mask.cols / 20, my = free_mask.rows / 20;
    cv::Mat inside = free_mask(cv::Rect(mx, my, free_mask.cols - 2 * mx, free_mask.rows - 2 * my));
    double light = cv::countNonZero(inside), total = double(inside.total());
    double dark_share = total > 0 ? 1 - light / total : 0;
    // Only when both classes are there: a plain image keeps "light is free".
    bool both = light >= 0.001 * total && light <= 0.999 * total;
    floor = both && dark_share > 0.5 ? "dark" : "light";
    floor_reason = "auto: " + format_number(std::round(dark_share * 1000) / 10) +
                   " % of the pixels inside the border are dark";
  } else if (floor != "light" && floor != "dark") {
    throw Error("--floor must be auto, light or dark, not '" + floor + "'");
  }
  if (floor == "dark") cv::bitwise_not(free_mask, free_mask);

  double scale = params.scale > 0 ? params.scale : params.cell;
  std::string scale_from = params.scale > 0 ? "--scale" : "one pixel per cell";
  if (params.scale <= 0 && (params.width_m > 0 || params.height_m > 0)) {
    double sx = params.width_m / free_mask.cols, sy = params.height_m / free_mask.rows;
    if (params.width_m > 0 && params.height_m > 0 && std::abs(sx - sy) > 0.02 * std::max(sx, sy))
      throw Error(name + ": --size " + format_number(params.width_m) + "x" +
                  format_number(params.height_m) + " m does not fit its " +
                  std::to_string(free_mask.cols) + " x " + std::to_string(free_mask.rows) +
                  " px (" + format_number(sx) + " vs " + format_number(sy) +
                  " m/px); give --scale instead");
    scale = params.width_m > 0 ? sx : sy;
    scale_from = "--size";
  }
  double factor = scale / params.cell;  // output cells per pixel
  int out_w = std::max(1, int(std::lround(free_mask.cols * factor)));
  int out_h = std::max(1, int(std::lround(free_mask.rows * factor)));
  if (out_w > kMaxGridSide || out_h > kMaxGridSide) {
    throw Error(name + ": at " + format_number(scale) + " m/px and cells of " +
                format_number(params.cell) + " m the grid would be " + std::to_string(out_w) +
                " x " + std::to_string(out_h) + " cells, over the limit of " +
                std::to_string(kMaxGridSide));
  }
  cv::Mat cells;
  if (out_w == free_mask.cols && out_h == free_mask.rows) {
    cells = free_mask;
  } else if (factor < 1) {
    // Down-sampling: a cell is free only where at most a quarter of it is solid, so walls
    // thinner than a cell survive instead of averaging away.
    cv::Mat fraction;
    cv::resize(free_mask, fraction, cv::Size(out_w, out_h), 0, 0, cv::INTER_AREA);
    cv::threshold(fraction, cells, 0.75 * 255, 255, cv::THRESH_BINARY);
  } else {
    cv::resize(free_mask, cells, cv::Size(out_w, out_h), 0, 0, cv::INTER_NEAREST);
  }

  OccupancyGrid grid(cells.cols, cells.rows, 0);
  for (int r = 0; r < cells.rows; ++r) {
    const uint8_t* row = cells.ptr<uint8_t>(r);
    for (int x = 0; x < cells.cols; ++x) grid.at(x, cells.rows - 1 - r) = row[x] ? 1 : 0;
  }
  if (grid.count_free() == 0) {
    throw Error(name + ": the image has no free pixels (threshold " +
                format_number(used_threshold) + ", " + floor + " floor, " + floor_reason +
                "); pass --floor light|dark or --threshold");
  }

  Json report;
  report["image"] = {{"path", name},
                     {"format", header.format},
                     {"width_px", header.width},
                     {"height_px", header.height},
                     {"sha256", sha256_hex(bytes)}};
  report["threshold"] = used_threshold;
  report["threshold_method"] = params.threshold < 0 ? "otsu" : "given";
  report["scale_m_per_px"] = scale;
  report["scale_from"] = scale_from;
  report["floor"] = floor;
  report["floor_from"] = floor_reason;
  int64_t min_cells = int64_t(std::floor(params.speck_area / (params.cell * params.cell) + 1e-9));
  report["specks_removed"] = remove_specks(grid, min_cells);
  int64_t border = close_border(grid);
  report["border_closed"] = border > 0;
  report["border_cells_closed"] = border;
  report["free_cells_before_region"] = grid.count_free();
  RegionStats stats = keep_largest_free_region(grid);
  report["free_components"] = stats.components;
  report["pinches_closed"] = close_pinches(grid);
  if (grid.count_free() == 0) {
    throw Error(name + ": no free space is left once the border is closed and specks are removed");
  }
  return {std::move(grid), std::move(report)};
}

}  // namespace autogdm

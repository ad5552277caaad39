#include "field_render.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

const cv::Vec3b kWallColour(200, 200, 200);
const cv::Vec3b kOutletColour(60, 200, 60);

struct Slice {
  int k = 0;
  int width = 0, height = 0;
  std::vector<double> values;  // row 0 at the top (largest y)
};

Slice take_slice(const FieldFile& file, const std::vector<float>& frame, int k) {
  const Grid3& g = file.meta().grid;
  Slice s{k, g.nx, g.ny, std::vector<double>(size_t(g.nx) * g.ny)};
  for (int j = 0; j < g.ny; ++j) {
    for (int i = 0; i < g.nx; ++i) {
      size_t c = g.index(i, j, k);
      double v;
      if (file.meta().kind == FieldKind::kWind) {
        v = std::hypot(double(frame[3 * c]), double(frame[3 * c + 1]), double(frame[3 * c + 2]));
      } else {
        v = frame[c];
      }
      s.values[size_t(g.ny - 1 - j) * g.nx + i] = v;
    }
  }
  return s;
}

cv::Mat colour_slice(const FieldFile& file, const Slice& s, double top, bool log_scale, int scale,
                     int colormap) {
  cv::Mat index(s.height, s.width, CV_8UC1);
  for (int r = 0; r < s.height; ++r) {
    for (int c = 0; c < s.width; ++c) {
      double v = std::max(0.0, s.values[size_t(r) * s.width + c]);
      double u = top > 0 ? (log_scale ? std::log1p(v) / std::log1p(top) : v / top) : 0;
      index.at<uint8_t>(r, c) = uint8_t(std::clamp(u, 0.0, 1.0) * 255 + 0.5);
    }
  }
  cv::Mat colour;
  cv::applyColorMap(index, colour, colormap);
  const Grid3& g = file.meta().grid;
  for (int r = 0; r < s.height; ++r) {
    for (int c = 0; c < s.width; ++c) {
      uint8_t state = file.meta().occupancy[g.index(c, g.ny - 1 - r, s.k)];
      if (state == kCellSolid) colour.at<cv::Vec3b>(r, c) = kWallColour;
      if (state == kCellOutlet) colour.at<cv::Vec3b>(r, c) = kOutletColour;
    }
  }
  cv::Mat big;
  cv::resize(colour, big, cv::Size(s.width * scale, s.height * scale), 0, 0, cv::INTER_NEAREST);
  return big;
}

cv::Point to_pixel(const Grid3& g, double x, double y, int scale) {
  double u = (x - g.origin[0]) / g.cell, v = (y - g.origin[1]) / g.cell;
  return {int(std::lround(u * scale)), int(std::lround((g.ny - v) * scale))};
}

void draw_sources(const FieldFile& file, cv::Mat& image, int scale) {
  for (const GasSource& s : file.meta().sources) {
    cv::Point p = to_pixel(file.meta().grid, s.position[0], s.position[1], scale);
    cv::circle(image, p, std::clamp(scale * 2, 4, 10), cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
    cv::circle(image, p, std::clamp(scale * 2, 4, 10), cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
}

// Title above, colour bar with its range on the right.
cv::Mat frame_picture(const cv::Mat& map, const std::string& title, double top,
                      const std::string& units, int colormap) {
  int bar = 24, margin = 130, header = 30;
  cv::Mat out(map.rows + header + 10, map.cols + margin, CV_8UC3, cv::Scalar(255, 255, 255));
  map.copyTo(out(cv::Rect(0, header, map.cols, map.rows)));
  cv::putText(out, title, {6, 21}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::Mat ramp(map.rows, 1, CV_8UC1);
  for (int r = 0; r < map.rows; ++r)
    ramp.at<uint8_t>(r, 0) = uint8_t(255 - 255 * r / std::max(1, map.rows - 1));
  cv::Mat ramp_colour;
  cv::applyColorMap(ramp, ramp_colour, colormap);
  cv::resize(ramp_colour, ramp_colour, cv::Size(bar, map.rows), 0, 0, cv::INTER_NEAREST);
  ramp_colour.copyTo(out(cv::Rect(map.cols + 8, header, bar, map.rows)));
  cv::putText(out, format_significant(top, 3), {map.cols + bar + 12, header + 12},
              cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(out, "0 " + units, {map.cols + bar + 12, header + map.rows}, cv::FONT_HERSHEY_SIMPLEX,
              0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return out;
}

fs::path write_png(const fs::path& path, const cv::Mat& image) {
  std::vector<uchar> bytes;
  if (!cv::imencode(".png", image, bytes)) throw Error(path.string() + ": cannot encode PNG");
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
  return path;
}

std::string stamp(double t) {
  std::string s = format_significant(t, 6);
  std::replace(s.begin(), s.end(), '.', 'p');
  return s;
}

}  // namespace

std::vector<fs::path> render_field(const FieldFile& file, const RenderOptions& o) {
  const FieldMetadata& m = file.meta();
  const Grid3& g = m.grid;
  fs::create_directories(o.out);
  double z = o.z;
  if (z < 0) z = !m.sources.empty() ? m.sources[0].position[2] : g.origin[2] + 0.5 * g.nz * g.cell;
  int k = std::clamp(int(std::floor((z - g.origin[2]) / g.cell)), 0, g.nz - 1);
  int scale = o.scale > 0 ? o.scale : std::max(1, 600 / std::max(g.nx, g.ny));
  bool wind = m.kind == FieldKind::kWind;
  std::string name = wind ? "wind" : "gas";
  std::string units = wind ? "m/s" : "ppm";
  int colormap = wind ? cv::COLORMAP_VIRIDIS : cv::COLORMAP_INFERNO;
  std::string height = "z = " + format_significant((k + 0.5) * g.cell + g.origin[2], 3) + " m";
  std::vector<fs::path> written;

  // Frames to show.
  const auto& times = file.times();
  std::vector<size_t> chosen;
  if (!o.times.empty()) {
    for (double t : o.times) {
      auto at = std::upper_bound(times.begin(), times.end(), t + 1e-9);
      chosen.push_back(at == times.begin() ? 0 : size_t(at - times.begin()) - 1);
    }
  } else if (wind) {
    chosen.push_back(times.size() - 1);
  } else {
    size_t n = std::min<size_t>(6, times.size());
    for (size_t i = 0; i < n; ++i) chosen.push_back(n == 1 ? 0 : i * (times.size() - 1) / (n - 1));
  }

  // One pass over all frames: slices for the average, the scale and the video.
  std::vector<Slice> slices;
  Slice mean{k, g.nx, g.ny, std::vector<double>(size_t(g.nx) * g.ny, 0.0)};
  double top = o.max_value;
  bool auto_top = top <= 0;
  for (size_t f = 0; f < times.size(); ++f) {
    Slice s = take_slice(file, file.read_frame(f), k);
    for (size_t i = 0; i < s.values.size(); ++i)
      mean.values[i] += s.values[i] / double(times.size());
    if (auto_top) top = std::max(top, *std::max_element(s.values.begin(), s.values.end()));
    slices.push_back(std::move(s));
  }
  if (top <= 0) top = 1;

  std::vector<cv::Mat> pictures;
  for (size_t f : chosen) {
    cv::Mat map = colour_slice(file, slices[f], top, o.log_scale, scale, colormap);
    if (wind) {
      // Quiver: about 25 arrows across, longest arrow 0.9 of the spacing.
      std::vector<float> frame = file.read_frame(f);
      int step = std::max(1, std::max(g.nx, g.ny) / 25);
      double fastest = 1e-12;
      for (double v : slices[f].values) fastest = std::max(fastest, v);
      for (int j = step / 2; j < g.ny; j += step) {
        for (int i = step / 2; i < g.nx; i += step) {
          size_t c = g.index(i, j, k);
          if (m.occupancy[c] == kCellSolid) continue;
          double u = frame[3 * c], v = frame[3 * c + 1];
          double length = 0.9 * step * scale / fastest;
          cv::Point from((i * scale) + scale / 2, (g.ny - 1 - j) * scale + scale / 2);
          cv::Point to(from.x + int(std::lround(u * length)),
                       from.y - int(std::lround(v * length)));
          cv::arrowedLine(map, from, to, cv::Scalar(255, 255, 255), 1, cv::LINE_AA, 0, 0.3);
        }
      }
    } else {
      draw_sources(file, map, scale);
    }
    std::string title = name + " t = " + format_significant(times[f], 4) + " s, " + height;
    cv::Mat picture = frame_picture(map, title, top, units, colormap);
    written.push_back(write_png(o.out / (name + "_t" + stamp(times[f]) + ".png"), picture));
    pictures.push_back(picture);
  }

  double mean_top = std::max(1e-12, *std::max_element(mean.values.begin(), mean.values.end()));
  cv::Mat mean_map = colour_slice(file, mean, mean_top, o.log_scale, scale, colormap);
  if (!wind) draw_sources(file, mean_map, scale);
  written.push_back(write_png(
      o.out / (name + "_mean.png"),
      frame_picture(mean_map, name + " time average, " + height, mean_top, units, colormap)));

  if (pictures.size() > 1) {
    int columns = std::min<int>(3, int(pictures.size()));
    int rows = (int(pictures.size()) + columns - 1) / columns;
    cv::Mat sheet(rows * pictures[0].rows, columns * pictures[0].cols, CV_8UC3,
                  cv::Scalar(255, 255, 255));
    for (size_t i = 0; i < pictures.size(); ++i) {
      pictures[i].copyTo(
          sheet(cv::Rect(int(i % columns) * pictures[0].cols, int(i / columns) * pictures[0].rows,
                         pictures[0].cols, pictures[0].rows)));
    }
    written.push_back(write_png(o.out / (name + "_sheet.png"), sheet));
  }

  if (o.video) {
    fs::path target = o.out / (name + ".avi");
    fs::path temp = o.out / (name + ".tmp-" + std::to_string(::getpid()) + ".avi");
    cv::Mat first = frame_picture(colour_slice(file, slices[0], top, o.log_scale, scale, colormap),
                                  name, top, units, colormap);
    cv::VideoWriter video(temp.string(), cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), o.fps,
                          first.size());
    if (!video.isOpened()) throw Error(target.string() + ": this OpenCV cannot write MJPG video");
    for (size_t f = 0; f < slices.size(); ++f) {
      cv::Mat map = colour_slice(file, slices[f], top, o.log_scale, scale, colormap);
      if (!wind) draw_sources(file, map, scale);
      video.write(frame_picture(map,
                                name + " t = " + format_significant(times[f], 4) + " s, " + height,
                                top, units, colormap));
    }
    video.release();
    fs::rename(temp, target);
    written.push_back(target);
  }
  return written;
}

}  // namespace autogdm

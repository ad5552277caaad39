#include "autogdm/formats/image_probe.hpp"

#include <cctype>
#include <fstream>
#include <vector>

#include "autogdm/formats/error.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

uint32_t big_endian(const unsigned char* p, int bytes) {
  uint32_t value = 0;
  for (int i = 0; i < bytes; ++i) value = (value << 8) | p[i];
  return value;
}

bool probe_jpeg(const std::vector<unsigned char>& b, ImageHeader& header) {
  size_t pos = 2;
  while (pos + 4 <= b.size()) {
    if (b[pos] != 0xFF) return false;
    unsigned char marker = b[pos + 1];
    if (marker == 0xFF) {
      ++pos;
      continue;
    }
    if (marker == 0xD8 || (marker >= 0xD0 && marker <= 0xD7) || marker == 0x01) {
      pos += 2;
      continue;
    }
    uint32_t length = big_endian(&b[pos + 2], 2);
    bool start_of_frame =
        marker >= 0xC0 && marker <= 0xCF && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
    if (start_of_frame) {
      if (pos + 9 > b.size()) return false;
      header.height = big_endian(&b[pos + 5], 2);
      header.width = big_endian(&b[pos + 7], 2);
      return true;
    }
    if (marker == 0xD9 || marker == 0xDA) return false;  // no frame header before the scan
    pos += 2 + length;
  }
  return false;
}

bool probe_netpbm(const std::vector<unsigned char>& b, ImageHeader& header) {
  size_t pos = 2;
  int64_t values[2] = {0, 0};
  for (int64_t& value : values) {
    while (pos < b.size() && (std::isspace(b[pos]) || b[pos] == '#')) {
      if (b[pos] == '#') {
        while (pos < b.size() && b[pos] != '\n') ++pos;
      } else {
        ++pos;
      }
    }
    if (pos >= b.size() || !std::isdigit(b[pos])) return false;
    while (pos < b.size() && std::isdigit(b[pos]) && value < kMaxImagePixels * 10) {
      value = value * 10 + (b[pos++] - '0');
    }
  }
  header.width = values[0];
  header.height = values[1];
  return true;
}

}  // namespace

ImageHeader probe_image(const fs::path& path) {
  if (!fs::exists(path)) throw Error(path.string() + ": image file does not exist");
  if (fs::is_directory(path)) throw Error(path.string() + ": is a directory, not an image file");
  // A FIFO, socket or device would block the read or never end: only regular files are images.
  if (!fs::is_regular_file(path))
    throw Error(path.string() +
                ": not a regular file (a pipe, socket or device), not an image file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path.string() + ": cannot open image file");
  // JPEG files may carry large EXIF blocks before the frame header; 1 MiB is plenty.
  std::vector<unsigned char> bytes(1 << 20);
  in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  bytes.resize(static_cast<size_t>(in.gcount()));

  ImageHeader header;
  static const unsigned char png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};
  bool ok = false;
  if (bytes.size() >= 8 && std::equal(png_signature, png_signature + 8, bytes.begin())) {
    header.format = "PNG";
    ok = bytes.size() >= 24 && std::equal(bytes.begin() + 12, bytes.begin() + 16, "IHDR");
    if (ok) {
      header.width = big_endian(&bytes[16], 4);
      header.height = big_endian(&bytes[20], 4);
    }
  } else if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF) {
    header.format = "JPEG";
    ok = probe_jpeg(bytes, header);
  } else if (bytes.size() >= 2 && bytes[0] == 'P' &&
             (bytes[1] == '2' || bytes[1] == '5' || bytes[1] == '3' || bytes[1] == '6')) {
    header.format = (bytes[1] == '2' || bytes[1] == '5') ? "PGM" : "PPM";
    ok = probe_netpbm(bytes, header);
  } else {
    throw Error(path.string() + ": not an image (expected PNG, JPEG or PGM; the file starts with " +
                (bytes.empty() ? std::string("nothing: it is empty") : "other bytes") + ")");
  }
  if (!ok) {
    throw Error(path.string() + ": " + header.format +
                " header is truncated or malformed (no image size found)");
  }
  if (header.width <= 0 || header.height <= 0) {
    throw Error(path.string() + ": " + header.format + " header gives an empty image (" +
                std::to_string(header.width) + " x " + std::to_string(header.height) + " px)");
  }
  if (header.width > kMaxImageSide || header.height > kMaxImageSide ||
      header.width * header.height > kMaxImagePixels) {
    throw Error(path.string() + ": image is " + std::to_string(header.width) + " x " +
                std::to_string(header.height) + " px, over the limit of " +
                std::to_string(kMaxImageSide) + " px per side and " +
                std::to_string(kMaxImagePixels / 1'000'000) + " Mpx in all");
  }
  return header;
}

}  // namespace autogdm

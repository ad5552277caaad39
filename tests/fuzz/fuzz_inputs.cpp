// A seeded mutation fuzzer for what autogdm reads from users: floor plans (PNG, PGM, JPEG), YAML
// config and suite files, and gas.h5 / wind.h5 field files. Each target starts from valid inputs
// made here, mutates them (bit flips, interesting bytes and words, truncation, insertion, chunk
// copies; token edits for YAML) and feeds every mutant to the real reader. A reader may accept
// the input or refuse it with autogdm::Error; any other exception is a finding (kept under
// --work/findings, the run fails), and a crash leaves the input that caused it in
// --work/current.EXT. Iteration k of a run mutates with the stream (seed, target, k), so
// `fuzz-inputs --target T --seed S --start K --iterations 1` replays one input.
//
//   fuzz-inputs [--target png|pgm|jpeg|config|suite|field|all] [--seconds S] [--iterations N]
//               [--seed S] [--start K] [--work DIR]

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/image_probe.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "autogdm/pipeline/stage.hpp"
#include "disperse_stage.hpp"
#include "envgen_stage.hpp"
#include "image_import.hpp"
#include "suite.hpp"

namespace fs = std::filesystem;
using Bytes = std::string;

namespace {

// The readers' libraries print warnings of their own on stderr (libjpeg's "Corrupt JPEG data" for
// most mutants), so stderr goes to /dev/null while fuzzing and this tool's lines to a copy of it.
int report_fd = 2;

struct Say {
  std::ostringstream text;
  template <class T>
  Say& operator<<(const T& v) {
    text << v;
    return *this;
  }
  ~Say() {
    std::string s = text.str();
    ssize_t ignored = write(report_fd, s.data(), s.size());
    (void)ignored;
  }
};

// A reader that does not return within kHangSeconds is a finding too: the alarm says so and
// ends the run, the input left in --work/current.EXT.
constexpr unsigned kHangSeconds = 10;
const char* hang_target = "";

void on_hang(int) {
  const char a[] = "fuzz-inputs: FINDING: a reader did not return within 10 s (target ";
  const char b[] = "); its input is current.* in the work folder\n";
  ssize_t ignored = write(report_fd, a, sizeof a - 1);
  ignored = write(report_fd, hang_target, strlen(hang_target));
  ignored = write(report_fd, b, sizeof b - 1);
  (void)ignored;
  _exit(1);
}

Bytes read_bytes(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return Bytes(std::istreambuf_iterator<char>(in), {});
}

void write_bytes(const fs::path& path, const Bytes& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

// A floor plan as a person would draw it: a frame, two rooms, a door, a box.
cv::Mat plan_image() {
  cv::Mat image(48, 64, CV_8UC1, cv::Scalar(255));
  image.rowRange(0, 2).setTo(0);
  image.rowRange(46, 48).setTo(0);
  image.colRange(0, 2).setTo(0);
  image.colRange(62, 64).setTo(0);
  image.colRange(30, 32).setTo(0);
  image(cv::Rect(30, 20, 2, 10)).setTo(255);  // the door
  image(cv::Rect(45, 10, 6, 6)).setTo(0);     // a box
  return image;
}

Bytes encoded(const cv::Mat& image, const std::string& ext, std::vector<int> params = {}) {
  std::vector<uchar> buffer;
  cv::imencode(ext, image, buffer, params);
  return Bytes(buffer.begin(), buffer.end());
}

std::vector<Bytes> image_seeds(const std::string& format) {
  cv::Mat gray = plan_image(), color, rgba;
  cv::cvtColor(gray, color, cv::COLOR_GRAY2BGR);
  cv::cvtColor(gray, rgba, cv::COLOR_GRAY2BGRA);
  if (format == "png") {
    autogdm::OccupancyGrid grid(40, 30, 255);  // free, with a solid frame
    for (int x = 0; x < grid.width; ++x) grid.at(x, 0) = grid.at(x, grid.height - 1) = 0;
    for (int y = 0; y < grid.height; ++y) grid.at(0, y) = grid.at(grid.width - 1, y) = 0;
    return {encoded(gray, ".png"), encoded(color, ".png"), encoded(rgba, ".png"),
            autogdm::encode_occupancy_png(grid)};
  }
  if (format == "pgm") {
    return {encoded(gray, ".pgm", {cv::IMWRITE_PXM_BINARY, 1}),
            encoded(gray, ".pgm", {cv::IMWRITE_PXM_BINARY, 0})};
  }
  return {encoded(gray, ".jpg", {cv::IMWRITE_JPEG_QUALITY, 90}),
          encoded(color, ".jpg", {cv::IMWRITE_JPEG_QUALITY, 70})};
}

std::vector<Bytes> config_seeds() {
  return {
      "envgen:\n  seed: 4\n  cell: 0.1\n  size: 12x8\n  rooms: 2:4\n  boxes: 1\ndisperse:\n  "
      "sim_time: 20\n  filaments_per_s: 50:150\n  sources: \"point:1,1,0.5;sphere:2,2,0.5,0.3\"\n",
      "# flat keys apply to the stage\nseed: 3\nenvgen: {size: 10x10, preset: cluttered, rooms: "
      "'1:2'}\nstl: {}\nbench:\n  controller: [pso, 'x=exec:python3 a.py']\n",
  };
}

std::vector<Bytes> suite_seeds() {
  return {
      "# a suite\nsuite: fuzz\nversion: 3\ndescription: a suite file\ndataset:\n  count: 2\n  "
      "seed: 7\n  preset: office\n  config:\n    envgen:\n      size: 20x20\n    case:\n      "
      "surface_level: 0\nprotocol:\n  agents: 2\n  run_length: 50\n  success_radius: 1.0\n  "
      "gas_sensor: mox\n",
  };
}

Bytes field_seed(const fs::path& work) {
  autogdm::FieldMetadata m;
  m.kind = autogdm::FieldKind::kGas;
  m.grid = {0.1, {0, 0, 0}, 6, 5, 3};
  m.occupancy.assign(m.grid.cells(), autogdm::kCellFree);
  for (int i = 0; i < 6; ++i) m.occupancy[m.grid.index(i, 0, 0)] = autogdm::kCellSolid;
  m.gas = "ethanol";
  m.sources = {{"point", {0.3, 0.25, 0.15}, {0, 0, 0}}};
  m.release = {{"filaments_per_s", 100}};
  m.provenance = {{"tool", "fuzz-inputs"}};
  fs::path path = work / "seed.h5";
  {
    autogdm::FieldWriter writer(path, m);
    for (int t = 0; t < 3; ++t) {
      std::vector<float> frame(m.frame_values());
      for (size_t c = 0; c < frame.size(); ++c) frame[c] = float((c * 7 + size_t(t)) % 11);
      writer.append_frame(t, frame);
    }
    writer.finish();
  }
  Bytes bytes = read_bytes(path);
  fs::remove(path);
  fs::remove(fs::path(path).replace_extension(".xdmf"));
  return bytes;
}

// One mutant of `input`, from the stream `rng`.
Bytes mutate(Bytes input, std::mt19937_64& rng, bool text) {
  auto below = [&](size_t n) { return n == 0 ? size_t(0) : size_t(rng() % n); };
  static const char* tokens[] = {
      ":",         "- ",    "[",     "]",  "{",   "}",    "&a ",  "*a",
      "!!binary ", "\n",    "  ",    "'",  "\"",  "#",    "? ",   "|",
      ">",         "~",     "1e308", "-1", "nan", ".inf", "0x10", "999999999999999999999",
      "\t",        "<<: *a"};
  int edits = 1 + int(below(4));
  for (int e = 0; e < edits; ++e) {
    size_t n = input.size();
    switch (below(text ? 9 : 8)) {
      case 0:  // flip a bit
        if (n) input[below(n)] ^= char(1u << below(8));
        break;
      case 1: {  // an interesting byte
        static const unsigned char values[] = {0, 1, 0x7f, 0x80, 0xff, 0xfe, 0x20};
        if (n) input[below(n)] = char(values[below(sizeof values)]);
        break;
      }
      case 2: {  // an interesting 32-bit word
        static const uint32_t words[] = {0,           0xffffffffu, 0x7fffffffu,
                                         0x80000000u, 0x10000u,    0xffffu};
        if (n >= 4) {
          uint32_t w = words[below(std::size(words))];
          std::memcpy(&input[below(n - 3)], &w, 4);
        }
        break;
      }
      case 3:  // truncate
        input.resize(below(n + 1));
        break;
      case 4: {  // insert random bytes
        Bytes insert(1 + below(16), '\0');
        for (char& c : insert) c = char(rng());
        input.insert(below(n + 1), insert);
        break;
      }
      case 5: {  // copy a chunk elsewhere
        if (n < 2) break;
        size_t from = below(n), length = 1 + below(std::min<size_t>(n - from, 256));
        input.insert(below(n + 1), input.substr(from, length));
        break;
      }
      case 6: {  // delete a chunk
        if (n < 2) break;
        size_t from = below(n);
        input.erase(from, 1 + below(std::min<size_t>(n - from, 64)));
        break;
      }
      case 7: {  // overwrite a run with one byte
        if (n < 2) break;
        size_t from = below(n);
        std::fill_n(input.begin() + long(from), 1 + below(std::min<size_t>(n - from, 32)),
                    char(rng()));
        break;
      }
      case 8:  // a YAML token
        input.insert(below(n + 1), tokens[below(std::size(tokens))]);
        break;
    }
  }
  return input;
}

// PNG chunks carry CRCs, so most mutants stop at the first check; recomputing them lets half of
// the PNG mutants reach the decoder and the importer behind it.
void fix_png_crcs(Bytes& png) {
  size_t at = 8;  // after the signature
  while (at + 12 <= png.size()) {
    uint32_t length = (uint32_t(uint8_t(png[at])) << 24) | (uint32_t(uint8_t(png[at + 1])) << 16) |
                      (uint32_t(uint8_t(png[at + 2])) << 8) | uint32_t(uint8_t(png[at + 3]));
    if (length > png.size() - at - 12) return;
    uint32_t crc =
        uint32_t(crc32(0, reinterpret_cast<const Bytef*>(png.data() + at + 4), uInt(length + 4)));
    for (int b = 0; b < 4; ++b) png[at + 8 + length + size_t(b)] = char(crc >> (24 - 8 * b));
    at += 12 + length;
  }
}

struct Target {
  std::string name, extension;
  std::vector<Bytes> seeds;
  bool text = false;
  std::function<void(const fs::path&)> read;  // returns or throws autogdm::Error
};

void read_image(const fs::path& path) {
  autogdm::probe_image(path);
  autogdm::ImageImportParams p;
  p.image = path;
  autogdm::import_floor_plan(p);
}

std::vector<Target> targets(const fs::path& work) {
  std::vector<Target> out;
  for (const char* format : {"png", "pgm", "jpeg"}) {
    std::string f = format;
    Target t{f, f == "jpeg" ? ".jpg" : "." + f, image_seeds(f), false, read_image};
    if (f == "png") {
      t.read = [](const fs::path& path) {
        read_image(path);
        autogdm::read_occupancy_png(path);
      };
    }
    out.push_back(std::move(t));
  }
  out.push_back({"config", ".yaml", config_seeds(), true, [](const fs::path& path) {
                   for (const autogdm::Stage* stage :
                        {&autogdm::envgen_stage(), &autogdm::disperse_stage()}) {
                     autogdm::OptionSet options(stage->name);
                     stage->declare(options);
                     options.apply_config_file(path);
                   }
                 }});
  out.push_back({"suite", ".yaml", suite_seeds(), true,
                 [](const fs::path& path) { autogdm::load_suite(path.string()); }});
  out.push_back({"field", ".h5", {field_seed(work)}, false, [](const fs::path& path) {
                   autogdm::FieldFile file(path);
                   for (size_t k = 0; k < std::min<size_t>(file.frame_count(), 4); ++k)
                     file.read_frame(k);
                   file.storage();
                 }});
  return out;
}

uint64_t stream_seed(uint64_t seed, const std::string& target, uint64_t k) {
  uint64_t h = seed * 0x9e3779b97f4a7c15ull + k * 0xbf58476d1ce4e5b9ull;
  for (char c : target) h = (h ^ uint64_t(uint8_t(c))) * 0x100000001b3ull;
  return h;
}

int usage(const char* message) {
  Say() << "fuzz-inputs: " << message
        << "\nusage: fuzz-inputs [--target png|pgm|jpeg|config|suite|field|all] [--seconds S] "
           "[--iterations N] [--seed S] [--start K] [--work DIR]\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string which = "all";
  double seconds = 10;
  uint64_t iterations = UINT64_MAX, seed = 1, start = 0;
  fs::path work = fs::temp_directory_path() / ("autogdm-fuzz-" + std::to_string(getpid()));
  bool own_work = true;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    std::string v = argv[++i];
    try {
      if (a == "--target")
        which = v;
      else if (a == "--seconds")
        seconds = std::stod(v);
      else if (a == "--iterations")
        iterations = std::stoull(v);
      else if (a == "--seed")
        seed = std::stoull(v);
      else if (a == "--start")
        start = std::stoull(v);
      else if (a == "--work")
        work = v, own_work = false;
      else
        return usage(("unknown option " + a).c_str());
    } catch (const std::exception&) {
      return usage(("bad value '" + v + "' for " + a).c_str());
    }
  }
  fs::create_directories(work / "findings");
  report_fd = dup(2);
  int null_fd = open("/dev/null", O_WRONLY);
  if (report_fd < 0 || null_fd < 0 || dup2(null_fd, 2) < 0) report_fd = 2;
  autogdm::register_zstd_filter();
  signal(SIGALRM, on_hang);

  int findings = 0;
  bool known = false;
  for (Target& t : targets(work)) {
    if (which != "all" && which != t.name) continue;
    known = true;
    fs::path current = work / ("current" + t.extension);
    hang_target = t.name.c_str();
    Say() << "fuzz-inputs: " << t.name << ", seed " << seed << ", from iteration " << start
          << " (a crash leaves its input in " << current.string() << ")\n";
    // The seeds themselves must be accepted: a fuzzer that only ever meets refusals tests little.
    for (const Bytes& s : t.seeds) {
      write_bytes(current, s);
      try {
        t.read(current);
      } catch (const std::exception& e) {
        Say() << "fuzz-inputs: " << t.name << ": a seed input is refused: " << e.what() << "\n";
        return 1;
      }
    }
    auto begin = std::chrono::steady_clock::now();
    uint64_t k = start, accepted = 0, refused = 0;
    for (; k - start < iterations; ++k) {
      double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
      if (elapsed >= seconds) break;
      std::mt19937_64 rng(stream_seed(seed, t.name, k));
      Bytes input = mutate(t.seeds[rng() % t.seeds.size()], rng, t.text);
      if (t.name == "png" && rng() % 2) fix_png_crcs(input);
      write_bytes(current, input);
      std::string problem;
      alarm(kHangSeconds);
      try {
        t.read(current);
        ++accepted;
      } catch (const autogdm::Error&) {
        ++refused;
      } catch (const std::exception& e) {
        problem = std::string("an exception other than autogdm::Error: ") + e.what();
      } catch (...) {
        problem = "an exception of unknown type";
      }
      alarm(0);
      if (!problem.empty()) {
        ++findings;
        fs::path kept = work / "findings" / (t.name + "-" + std::to_string(k) + t.extension);
        write_bytes(kept, input);
        Say() << "fuzz-inputs: FINDING " << t.name << " iteration " << k << ": " << problem
              << " (input kept as " << kept.string() << ")\n";
      }
    }
    double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
    Say() << "fuzz-inputs: " << t.name << ": " << (k - start) << " inputs in "
          << autogdm::format_significant(elapsed, 3) << " s: " << accepted << " accepted, "
          << refused << " refused with a message, " << findings << " findings so far\n";
    fs::remove(current);
  }
  if (!known) return usage(("unknown target '" + which + "'").c_str());
  if (findings == 0 && own_work) fs::remove_all(work);
  return findings == 0 ? 0 : 1;
}

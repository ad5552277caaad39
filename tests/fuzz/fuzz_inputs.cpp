// A seeded mutation fuzzer for what autogdm reads from users: floor plans (PNG, PGM, JPEG), YAML
// config and suite files, gas.h5 / wind.h5 field files, env.json records, STL surfaces, and
// AutoGDM / Swarmulator environments (walls.txt, gas_data.bin, GADEN's zlib-compressed frames).
// Each target starts from valid inputs made here, mutates them (bit flips, interesting bytes and
// words, truncation, insertion, chunk copies; token edits for YAML) and feeds every mutant to the
// real reader. A reader may accept the input or refuse it with autogdm::Error; any other exception
// is a finding (kept under
// --work/findings, the run fails), and a crash leaves the input that caused it in
// --work/current.EXT. Iteration k of a run mutates with the stream (seed, target, k), so
// `fuzz-inputs --target T --seed S --start K --iterations 1` replays one input.
//
//   fuzz-inputs [--target png|pgm|jpeg|config|suite|field|envjson|stl|walls|gasbin|gadenframe|all]
//               [--seconds S] [--iterations N] [--seed S] [--start K] [--work DIR]
//
// Hostile inputs found by hand (an alias bomb, a wiped record) are seeds too: each must be refused
// quickly before fuzzing starts, and the mutants of them are fuzzed with the rest.

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>
#include <zlib.h>

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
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
#include "autogdm/formats/stl_file.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "autogdm/pipeline/stage.hpp"
#include "disperse_stage.hpp"
#include "envgen_stage.hpp"
#include "image_import.hpp"
#include "suite.hpp"
#include "swarmulator_fixture.hpp"
#include "swarmulator_import.hpp"

#ifdef AUTOGDM_LIBFUZZER
// The mutation driver's helpers (main below) are not used by libFuzzer's entry points.
#pragma clang diagnostic ignored "-Wunused-function"
#endif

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

// 10 levels of 9 aliases each (9^10 values once expanded): issue 35's YAML bomb.
Bytes alias_bomb() {
  Bytes bomb = "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 10; ++k) {
    bomb += "a" + std::to_string(k) + ": &a" + std::to_string(k) + " [";
    for (int j = 0; j < 9; ++j) bomb += std::string(j ? ", " : "") + "*a" + std::to_string(k - 1);
    bomb += "]\n";
  }
  return bomb;
}

// env.json as the stages write it: envgen's grid and walls, case and solve records with outputs.
std::vector<Bytes> envjson_seeds() {
  return {R"({"format": "autogdm-environment", "format_version": 1,
 "tool": {"name": "autogdm", "version": "0.9"},
 "stages": {
  "envgen": {"options": {"seed": 2, "cell": 0.1}, "outputs": {"occupancy.png": "ab"},
   "result": {"grid": {"cell": 0.1, "width": 40, "height": 30, "origin": [0, 0, 0], "height_m": 2.5},
    "walls": [{"name": "wall_0", "from": [0, 0], "to": [4, 0], "outward_normal": [0, -1]},
              {"name": "wall_1", "from": [4, 0], "to": [4, 3], "outward_normal": [1, 0]}]}},
  "case": {"options": {}, "outputs": {"boundaries.json": "cd"},
   "result": {"inlet": "wall_0", "outlet": "wall_1", "retries": []}},
  "solve": {"options": {}, "outputs": {"wind.h5": "ef"}, "result": {}}}})",
          R"({"import": {"format": "swarmulator", "outputs": {"wind.h5": "00"}, "cell": 0.1}})"};
}

// flow_volume.stl's kind of surface: a closed box with named solids, ASCII and binary.
std::vector<Bytes> stl_seeds(const fs::path& work) {
  using autogdm::Vec3;
  const Vec3 p[8] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                     {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
  auto quad = [&](int a, int b, int c, int d) {
    return std::vector<autogdm::Triangle>{{{p[a], p[b], p[c]}}, {{p[a], p[c], p[d]}}};
  };
  autogdm::StlModel model = {{"floor", quad(0, 3, 2, 1)},  {"ceiling", quad(4, 5, 6, 7)},
                             {"wall_0", quad(0, 1, 5, 4)}, {"wall_1", quad(1, 2, 6, 5)},
                             {"wall_2", quad(2, 3, 7, 6)}, {"wall_3", quad(3, 0, 4, 7)}};
  fs::path binary = work / "seed-binary.stl";
  autogdm::write_binary_stl(binary, model);
  Bytes bytes = read_bytes(binary);
  fs::remove(binary);
  return {autogdm::encode_ascii_stl(model), bytes};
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
  // Inputs that must be refused (autogdm::Error) within the hang limit; mutated like the seeds.
  std::vector<Bytes> hostile = {};
  // When set, the input is this file inside a folder of its own that prepare() fills first (an
  // environment the reader takes as a whole).
  std::string file = {};
  std::function<void(const fs::path& folder)> prepare = {};
  // Turns a mutated seed into the bytes on disk (GADEN's frames are zlib-compressed: the text is
  // mutated, then compressed, so most mutants reach the parser).
  std::function<Bytes(const Bytes&)> encode = {};
};

// The folder an environment-shaped target's input lives in.
fs::path target_folder(const fs::path& work, const std::string& name) {
  return work / ("in-" + name);
}

// Imports the Swarmulator environment around PATH into a sibling folder, replacing it.
void import_around(const fs::path& path) {
  fs::path folder = path.parent_path();
  if (folder.filename() == "gas_simulations") folder = folder.parent_path();
  autogdm::import_swarmulator(folder, folder.parent_path() / (folder.filename().string() + "-out"),
                              true);
}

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
  out.push_back({"envjson",
                 ".json",
                 envjson_seeds(),
                 true,
                 [](const fs::path& path) {
                   fs::path dir = path.parent_path();
                   autogdm::EnvironmentRecord env = autogdm::EnvironmentRecord::read(dir);
                   env.result("case");
                   env.wall("wall_0");
                   if (env.has_stage("stl")) env.walls("the fuzzer");
                   autogdm::recorded_writer(dir, "wind.h5", "disperse");
                 },
                 {"[]", "null", "\"stages\"", "{\"stages\": []}", "{\"stages\": {\"solve\": 1}}",
                  "{\"import\": \"x\"}"},
                 "env.json",
                 [](const fs::path&) {}});
  out.push_back({"stl",
                 ".stl",
                 stl_seeds(work),
                 false,
                 [](const fs::path& path) { autogdm::read_stl(path); },
                 {"solid x\n  facet normal 0 0 1\n    outer loop\n      vertex nan 0 0\n"}});
  namespace sw = autogdm::test::swarmulator;
  auto environment = [](bool bin, bool frames) {
    return [bin, frames](const fs::path& folder) { sw::write_environment(folder, bin, frames); };
  };
  Bytes walls =
      "-1.0 1.0 1.0 1.0\n-1.0 -1.0 1.0 -1.0\n-1.0 -1.0 -1.0 1.0\n1.0 -1.0 1.0 1.0\n"
      "0.0 1.0 0.0 0.0\n";
  out.push_back({"walls",
                 ".txt",
                 {walls},
                 true,
                 import_around,
                 {"", "nan nan nan nan\n"},
                 "walls.txt",
                 environment(true, false)});
  out.push_back({"gasbin",
                 ".bin",
                 {sw::gas_bin(2), sw::gas_bin(1)},
                 false,
                 import_around,
                 {sw::gas_bin(2).substr(0, 40)},
                 "gas_data.bin",
                 environment(true, false)});
  out.push_back({"gadenframe",
                 "",
                 {sw::gaden_frame(0)},
                 true,
                 import_around,
                 {"env_min(m) 0 0 0\n"},
                 "gas_simulations/iteration_0",
                 environment(false, true),
                 [](const Bytes& text) { return sw::deflate(text); }});
  out.push_back({"field", ".h5", {field_seed(work)}, false, [](const fs::path& path) {
                   autogdm::FieldFile file(path);
                   for (size_t k = 0; k < std::min<size_t>(file.frame_count(), 4); ++k)
                     file.read_frame(k);
                   file.storage();
                 }});
  for (Target& t : out)
    if (t.name == "config" || t.name == "suite")
      t.hostile = {alias_bomb(), "a0: &a0 [x, *a0]\n", "a: &m {b: *m}\n"};
  return out;
}

uint64_t stream_seed(uint64_t seed, const std::string& target, uint64_t k) {
  uint64_t h = seed * 0x9e3779b97f4a7c15ull + k * 0xbf58476d1ce4e5b9ull;
  for (char c : target) h = (h ^ uint64_t(uint8_t(c))) * 0x100000001b3ull;
  return h;
}

// Where target T's input lives under WORK, its folder prepared when it is environment-shaped.
fs::path prepare_input(const fs::path& work, Target& t) {
  if (t.file.empty()) return work / ("current" + t.extension);
  fs::remove_all(target_folder(work, t.name));
  fs::create_directories(target_folder(work, t.name));
  t.prepare(target_folder(work, t.name));
  return target_folder(work, t.name) / t.file;
}

void put_input(const Target& t, const fs::path& current, const Bytes& input) {
  write_bytes(current, t.encode ? t.encode(input) : input);
}

int usage(const char* message) {
  Say() << "fuzz-inputs: " << message
        << "\nusage: fuzz-inputs "
           "[--target png|pgm|jpeg|config|suite|field|envjson|stl|walls|gasbin|gadenframe|all] "
           "[--seconds S] [--iterations N] [--seed S] [--start K] [--work DIR] "
           "[--write-seeds DIR]\n";
  return 2;
}

}  // namespace

#ifdef AUTOGDM_LIBFUZZER
// Built with clang -fsanitize=fuzzer (scripts/fuzz_long.sh): libFuzzer drives one target, named
// by AUTOGDM_FUZZ_TARGET, with coverage feedback from the instrumented autogdm libraries; an
// exception other than autogdm::Error aborts, so libFuzzer keeps the input as a crash.
namespace {
Target* fuzz_target = nullptr;
fs::path fuzz_current;
}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* name = std::getenv("AUTOGDM_FUZZ_TARGET");
  fs::path work = fs::temp_directory_path() / ("autogdm-libfuzzer-" + std::to_string(getpid()));
  fs::create_directories(work);
  static std::vector<Target> all = targets(work);
  for (Target& t : all)
    if (name && t.name == name) fuzz_target = &t;
  if (!fuzz_target) {
    std::fprintf(stderr, "fuzz-inputs: set AUTOGDM_FUZZ_TARGET to one target\n");
    std::exit(2);
  }
  fuzz_current = prepare_input(work, *fuzz_target);
  autogdm::register_zstd_filter();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  put_input(*fuzz_target, fuzz_current, Bytes(reinterpret_cast<const char*>(data), size));
  try {
    fuzz_target->read(fuzz_current);
  } catch (const autogdm::Error&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz-inputs: FINDING: an exception other than autogdm::Error: %s\n",
                 e.what());
    std::abort();
  }
  return 0;
}
#else
int main(int argc, char** argv) {
  std::string which = "all";
  double seconds = 10;
  uint64_t iterations = UINT64_MAX, seed = 1, start = 0;
  fs::path work = fs::temp_directory_path() / ("autogdm-fuzz-" + std::to_string(getpid()));
  bool own_work = true;
  fs::path seeds_to;  // --write-seeds DIR: each target's seeds as DIR/TARGET/N, then exit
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
      else if (a == "--write-seeds")
        seeds_to = v;
      else
        return usage(("unknown option " + a).c_str());
    } catch (const std::exception&) {
      return usage(("bad value '" + v + "' for " + a).c_str());
    }
  }
  fs::create_directories(work / "findings");
  if (!seeds_to.empty()) {
    for (const Target& t : targets(work)) {
      fs::create_directories(seeds_to / t.name);
      int n = 0;
      for (const auto* list : {&t.seeds, &t.hostile})
        for (const Bytes& b : *list) write_bytes(seeds_to / t.name / std::to_string(n++), b);
    }
    fs::remove_all(work);
    return 0;
  }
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
    fs::path current = prepare_input(work, t);
    auto put = [&](const Bytes& input) { put_input(t, current, input); };
    hang_target = t.name.c_str();
    Say() << "fuzz-inputs: " << t.name << ", seed " << seed << ", from iteration " << start
          << " (a crash leaves its input in " << current.string() << ")\n";
    // The seeds themselves must be accepted: a fuzzer that only ever meets refusals tests little.
    for (const Bytes& s : t.seeds) {
      put(s);
      try {
        t.read(current);
      } catch (const std::exception& e) {
        Say() << "fuzz-inputs: " << t.name << ": a seed input is refused: " << e.what() << "\n";
        return 1;
      }
    }
    // The hostile ones must be refused, by autogdm::Error, before the alarm.
    for (const Bytes& s : t.hostile) {
      put(s);
      alarm(kHangSeconds);
      bool refused = false;
      std::string other = "it was accepted";
      try {
        t.read(current);
      } catch (const autogdm::Error&) {
        refused = true;
      } catch (const std::exception& e) {
        other = std::string("an exception other than autogdm::Error: ") + e.what();
      }
      alarm(0);
      if (!refused) {
        Say() << "fuzz-inputs: " << t.name << ": a hostile seed (" << s.size()
              << " bytes) is not refused with a message: " << other << "\n";
        return 1;
      }
    }
    std::vector<Bytes> pool = t.seeds;
    pool.insert(pool.end(), t.hostile.begin(), t.hostile.end());
    auto begin = std::chrono::steady_clock::now();
    uint64_t k = start, accepted = 0, refused = 0;
    for (; k - start < iterations; ++k) {
      double elapsed =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - begin).count();
      if (elapsed >= seconds) break;
      std::mt19937_64 rng(stream_seed(seed, t.name, k));
      Bytes input = mutate(pool[rng() % pool.size()], rng, t.text);
      if (t.name == "png" && rng() % 2) fix_png_crcs(input);
      put(input);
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
#endif

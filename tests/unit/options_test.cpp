#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/option_binding.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "autogdm/pipeline/stage_catalog.hpp"
#include "stage_registry.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

OptionSet sample() {
  OptionSet o("envgen");
  o.declare({"out", "folder", std::string(), false, true, false});
  o.declare({"seed", "seed", 1LL}, Bounds::any());
  o.declare({"cell", "cell", 0.1}, Bounds::above(0).at_most(2));
  o.declare({"rooms", "rooms", IntRange{1, 5}}, Bounds::at_least(1).at_most(100));
  o.declare({"size", "size", Size2{10, 10}}, Bounds::above(0).at_most(1000));
  o.declare({"threshold", "gray level", -1LL}, Bounds::at_least(0).at_most(255).or_value(-1));
  o.declare({"binary", "flag", false});
  return o;
}

bool parse(OptionSet& o, std::vector<std::string> args) {
  std::vector<const char*> argv = {"autogdm-envgen"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  return o.parse_command_line(int(argv.size()), argv.data(), "test");
}

}  // namespace

TEST(OptionValues, ParseEachType) {
  EXPECT_EQ(std::get<IntRange>(parse_option_text("3", IntRange{}, "r")), (IntRange{3, 3}));
  EXPECT_EQ(std::get<IntRange>(parse_option_text("1:5", IntRange{}, "r")), (IntRange{1, 5}));
  EXPECT_EQ(std::get<DoubleRange>(parse_option_text("0.8:1.2", DoubleRange{}, "r")),
            (DoubleRange{0.8, 1.2}));
  EXPECT_EQ(std::get<Size2>(parse_option_text("100x50", Size2{}, "s")), (Size2{100, 50}));
  EXPECT_THROW(parse_option_text("5:1", IntRange{}, "r"), Error);
  EXPECT_THROW(parse_option_text("10", Size2{}, "s"), Error);
  EXPECT_THROW(parse_option_text("maybe", false, "b"), Error);
  EXPECT_EQ(option_to_text(IntRange{1, 5}), "1:5");
  EXPECT_EQ(option_to_text(Size2{10, 10}), "10x10");
}

TEST(OptionBounds, TextAndMembership) {
  EXPECT_EQ(Bounds::above(0).at_most(60).text(), "> 0 and <= 60");
  EXPECT_EQ(Bounds::at_least(1).at_most(64).text(), "1 to 64");
  EXPECT_EQ(Bounds::at_least(0).at_most(255).or_value(-1).text(), "-1, or 0 to 255");
  EXPECT_EQ(Bounds::at_least(-100).below(0).text(), ">= -100 and < 0");
  EXPECT_EQ(Bounds::any().text(), "any finite number");
  EXPECT_TRUE(Bounds::above(0).contains(1e-9));
  EXPECT_FALSE(Bounds::above(0).contains(0));
  EXPECT_FALSE(Bounds::at_least(0).below(1).contains(1));
  EXPECT_TRUE(Bounds::at_least(0).or_value(-1).contains(-1));
  EXPECT_FALSE(Bounds::at_least(0).or_value(-1).contains(-2));
  EXPECT_FALSE(Bounds::any().contains(std::nan("")));
}

TEST(OptionBounds, EveryNumericOptionMustDeclareThem) {
  OptionSet o("envgen");
  EXPECT_TRUE(has(error_of([&] { o.declare({"cell", "cell", 0.1}); }), "declares no bounds"));
  EXPECT_TRUE(has(error_of([&] { o.declare({"n", "n", IntRange{1, 2}}); }), "declares no bounds"));
  EXPECT_TRUE(has(error_of([&] {
                    o.declare({"x", "x", 5.0}, Bounds::at_least(0).at_most(1));
                  }),
                  "default of option x of envgen is outside its bounds 0 to 1"));
  o.declare({"name", "text needs none", std::string("a")});
  o.declare({"flag", "nor does a flag", false});
}

TEST(OptionBounds, OutOfRangeValuesAreRefusedFromEverySource) {
  // Command line, each end of a range, each side of a size, NaN and infinity.
  for (const std::vector<std::string>& args :
       std::vector<std::vector<std::string>>{{"--cell", "0"},
                                             {"--cell", "3"},
                                             {"--rooms", "0:3"},
                                             {"--rooms", "2:101"},
                                             {"--size", "10x0"},
                                             {"--size", "2000x10"},
                                             {"--threshold", "-2"},
                                             {"--threshold", "256"}}) {
    OptionSet o = sample();
    std::vector<std::string> full = {"--out", "x"};
    full.insert(full.end(), args.begin(), args.end());
    std::string message = error_of([&] { parse(o, full); });
    EXPECT_TRUE(has(message, args[0] + " ")) << message;
    EXPECT_TRUE(has(message, "is out of range: allowed is")) << message;
  }
  for (const char* text : {"nan", "inf", "-inf"}) {
    OptionSet o = sample();
    EXPECT_TRUE(has(error_of([&] { parse(o, {"--out", "x", "--cell", text}); }), "not a number"));
  }
  {
    OptionSet o = sample();
    std::string message = error_of([&] { parse(o, {"--out", "x", "--cell", "0"}); });
    EXPECT_TRUE(has(message, "--cell 0 is out of range: allowed is > 0 and <= 2 (cell)"))
        << message;
    OptionSet ok = sample();
    EXPECT_TRUE(parse(ok, {"--out", "x", "--threshold", "-1", "--cell", "2", "--rooms", "1:100"}));
  }
  // A config file names its line.
  test::TempDir dir;
  std::ofstream(dir / "c.yaml") << "seed: 2\nenvgen:\n  cell: -0.1\n";
  OptionSet from_config = sample();
  std::string message = error_of([&] {
    parse(from_config, {"--out", "x", "--config", (dir / "c.yaml").string()});
  });
  EXPECT_TRUE(has(message, "c.yaml:3: option 'cell' -0.1 is out of range")) << message;
  // A record in env.json names itself.
  OptionSet from_record = sample();
  Json record = {{"options", {{"cell", -1.0}}}, {"explicit", {"cell"}}};
  message = error_of([&] { from_record.apply_record(record); });
  EXPECT_TRUE(has(message, "option cell recorded in env.json -1 is out of range")) << message;
}

// yaml-cpp's LoadAllFromFile never returned on this damaged config (found by fuzz-inputs); the
// loader must refuse or read it, and return.
TEST(OptionSet, DamagedConfigThatHungTheYamlLoaderReturns) {
  test::TempDir dir;
  std::ofstream(dir / "damaged.yaml")
      << ",0.5;sphere:envgen:\n  seer" << std::string(32, '@')
      << "er_s: 50:150\n  sources: \"point:1,1,0.5;sphe,2,0.5,0.3\"\n";
  OptionSet o = sample();
  error_of([&] { o.apply_config_file(dir / "damaged.yaml"); });
  SUCCEED();
}

TEST(OptionBounds, HelpShowsThem) {
  OptionSet o = sample();
  testing::internal::CaptureStdout();
  EXPECT_FALSE(parse(o, {"--help"}));
  std::string help = testing::internal::GetCapturedStdout();
  EXPECT_TRUE(has(help, "[> 0 and <= 2]")) << help;
  EXPECT_TRUE(has(help, "[-1, or 0 to 255]")) << help;
}

TEST(OptionSet, CommandLineOverridesConfigOverridesDefault) {
  test::TempDir dir;
  std::ofstream(dir / "c.yaml")
      << "seed: 5\ncell: 0.2\nenvgen:\n  rooms: 2:3\nstl:\n  anything: 1\n";
  OptionSet o = sample();
  ASSERT_TRUE(
      parse(o, {"--out", "x", "--config", (dir / "c.yaml").string(), "--seed", "9", "--binary"}));
  EXPECT_EQ(o.get<long long>("seed"), 9);
  EXPECT_EQ(o.get<double>("cell"), 0.2);
  EXPECT_EQ(o.get<IntRange>("rooms"), (IntRange{2, 3}));
  EXPECT_TRUE(o.get<bool>("binary"));
  EXPECT_EQ(o.source("cell"), OptionSource::kConfig);
  EXPECT_EQ(o.source("size"), OptionSource::kDefault);
  Json recorded = o.to_json();
  EXPECT_FALSE(recorded.contains("out"));  // where, not what
  EXPECT_EQ(recorded["rooms"], Json::array({2, 3}));
}

TEST(OptionSet, ListsRepeatOnTheCommandLineAndAreSequencesInConfigs) {
  test::TempDir dir;
  std::ofstream(dir / "c.yaml") << "bench:\n  controller: [pso, 'x=exec:python3 a.py --k 1']\n";
  auto make = [] {
    OptionSet o("bench");
    o.declare({"controller", "controllers", StringList{}});
    return o;
  };
  OptionSet from_config = make();
  std::vector<const char*> argv = {"autogdm-bench", "--config", nullptr};
  std::string config = (dir / "c.yaml").string();
  argv[2] = config.c_str();
  ASSERT_TRUE(from_config.parse_command_line(3, argv.data(), "test"));
  EXPECT_EQ(from_config.get<StringList>("controller").items,
            (std::vector<std::string>{"pso", "x=exec:python3 a.py --k 1"}));
  OptionSet from_cli = make();
  std::vector<const char*> args = {"autogdm-bench", "--config",     config.c_str(), "--controller",
                                   "ecoli",         "--controller", "gradient"};
  ASSERT_TRUE(from_cli.parse_command_line(int(args.size()), args.data(), "test"));
  EXPECT_EQ(from_cli.get<StringList>("controller").items,
            (std::vector<std::string>{"ecoli", "gradient"}));  // the command line wins whole
  EXPECT_EQ(from_cli.to_json()["controller"], Json::array({"ecoli", "gradient"}));
  EXPECT_EQ(option_to_text(StringList{{"a", "b"}}), "a, b");
}

TEST(OptionSet, UnknownConfigKeyNamesFileLineAndSuggests) {
  test::TempDir dir;
  std::ofstream(dir / "c.yaml") << "seed: 5\nromos: 3\n";
  OptionSet o = sample();
  std::string message = error_of([&] { o.apply_config_file(dir / "c.yaml"); });
  EXPECT_NE(message.find("c.yaml:2"), std::string::npos) << message;
  EXPECT_NE(message.find("'romos' is not an option of stage envgen"), std::string::npos) << message;
  EXPECT_NE(message.find("did you mean 'rooms'"), std::string::npos) << message;
}

TEST(OptionSet, BadConfigValuesAndFiles) {
  test::TempDir dir;
  std::ofstream(dir / "bad_value.yaml") << "cell: 0,1\n";
  OptionSet o = sample();
  EXPECT_NE(error_of([&] { o.apply_config_file(dir / "bad_value.yaml"); }).find("bad_value.yaml:1"),
            std::string::npos);
  std::ofstream(dir / "broken.yaml") << "seed: [1, 2\n";
  EXPECT_NE(error_of([&] { o.apply_config_file(dir / "broken.yaml"); }).find("not valid YAML"),
            std::string::npos);
  std::ofstream(dir / "list.yaml") << "- seed\n";
  EXPECT_NE(error_of([&] { o.apply_config_file(dir / "list.yaml"); }).find("must be a map"),
            std::string::npos);
  std::ofstream(dir / "nested.yaml") << "seed:\n  a: 1\n";
  EXPECT_NE(error_of([&] { o.apply_config_file(dir / "nested.yaml"); }).find("single value"),
            std::string::npos);
}

TEST(OptionSet, UnknownCommandLineOptionIsAnError) {
  OptionSet o = sample();
  std::string message = error_of([&] { parse(o, {"--out", "x", "--romos", "3"}); });
  EXPECT_NE(message.find("--romos"), std::string::npos) << message;
  OptionSet missing = sample();
  EXPECT_NE(error_of([&] { parse(missing, {"--seed", "3"}); }).find("--out"), std::string::npos);
}

TEST(OptionSet, RecordReappliesOnlyExplicitOptions) {
  OptionSet first = sample();
  first.set("seed", 42LL, OptionSource::kCommandLine);
  first.set_preset_default("rooms", IntRange{4, 8});
  Json record = {{"options", first.to_json()}, {"explicit", first.explicit_names()}};
  OptionSet again = sample();
  again.apply_record(record);
  EXPECT_EQ(again.get<long long>("seed"), 42);
  EXPECT_EQ(again.source("rooms"), OptionSource::kDefault);  // the preset decides again
}

}  // namespace autogdm

namespace autogdm {

// One list of commands: `autogdm run`'s stages follow it, config sections come from it.
struct Sensor {
  double lag_s = 0;
};
struct Bound {
  std::filesystem::path out;
  uint64_t seed = 0;
  int rooms = 0;
  bool bilinear = false;
  std::string walls;
  Sensor sensor;
};

void bind_sample(OptionBinding<Bound>& b) {
  b.add({"out", "folder", std::string(), false, true, false}, &Bound::out);
  b.add({"seed", "seed", 1LL}, &Bound::seed, Bounds::any());
  b.add({"rooms", "rooms", 2LL}, &Bound::rooms, Bounds::at_least(1).at_most(100));
  b.add(
      {"lag", "sensor lag, s", 0.5}, [](Bound& s) -> double& { return s.sensor.lag_s; },
      Bounds::at_least(0).at_most(10));
  b.add_choice({"sampling", "cell or bilinear", std::string("cell")}, &Bound::bilinear,
               {"cell", "bilinear"}, "bilinear");
  b.add_choice({"walls", "auto, cells or lines", std::string("auto")}, &Bound::walls,
               {"auto", "cells", "lines"});
}

// The sample's options parsed from args and read back (throws as parsing or reading does).
Bound read_bound(const std::vector<std::string>& args) {
  OptionSet o("test");
  OptionBinding<Bound>::declare(o, bind_sample);
  if (!parse(o, args)) throw Error("parse stopped");
  return OptionBinding<Bound>::read(o, bind_sample);
}

// One list binds each option to its member: declared with its bounds, read back typed, nested
// members through a function, words checked against their list naming the option.
TEST(OptionBinding, DeclaresOnceAndReadsTypedMembers) {
  Bound b = read_bound({"--out", "x/y", "--seed", "-1", "--rooms", "7", "--lag", "2.5",
                        "--sampling", "bilinear", "--walls", "lines"});
  EXPECT_EQ(b.out, std::filesystem::path("x/y"));
  EXPECT_EQ(b.seed, uint64_t(-1));  // a negative seed wraps as it always did
  EXPECT_EQ(b.rooms, 7);
  EXPECT_EQ(b.sensor.lag_s, 2.5);
  EXPECT_TRUE(b.bilinear);
  EXPECT_EQ(b.walls, "lines");

  Bound defaults = read_bound({"--out", "x"});
  EXPECT_EQ(defaults.rooms, 2);
  EXPECT_EQ(defaults.sensor.lag_s, 0.5);
  EXPECT_FALSE(defaults.bilinear);
  EXPECT_EQ(defaults.walls, "auto");

  std::string e = error_of([] { read_bound({"--out", "x", "--walls", "line"}); });
  EXPECT_TRUE(has(e, "--walls must be one of auto, cells, lines, not 'line'")) << e;
  e = error_of([] { read_bound({"--out", "x", "--lag", "11"}); });
  EXPECT_TRUE(has(e, "--lag 11 is out of range")) << e;
}

TEST(StageCatalog, PipelineStagesFollowTheCatalogAndConfigSectionsComeFromIt) {
  std::vector<std::string> linked;
  for (const Stage* s : pipeline_stages()) linked.push_back(s->name);
  EXPECT_EQ(linked, pipeline_stage_names());
  EXPECT_EQ(linked, (std::vector<std::string>{"envgen", "stl", "case", "solve", "disperse"}));
  for (const char* name : {"envgen", "disperse", "bench", "evolve", "dataset"})
    EXPECT_TRUE(is_config_section(name)) << name;
  for (const char* name : {"run", "inspect", "render", "import", "benhc"})
    EXPECT_FALSE(is_config_section(name)) << name;

  test::TempDir dir;
  std::ofstream(dir / "ok.yaml") << "seed: 5\nbench:\n  repeats: 3\nevolve:\n  x: 1\n";
  OptionSet o = sample();
  ASSERT_TRUE(parse(o, {"--out", "x", "--config", (dir / "ok.yaml").string()}));
  EXPECT_EQ(o.get<long long>("seed"), 5);
  // A section no command has is an unknown key, named with its line.
  std::ofstream(dir / "typo.yaml") << "seed: 5\nbenhc:\n  repeats: 3\n";
  OptionSet p = sample();
  std::string error = error_of([&] {
    parse(p, {"--out", "x", "--config", (dir / "typo.yaml").string()});
  });
  EXPECT_TRUE(has(error, "typo.yaml:2: 'benhc' is not an option of stage envgen")) << error;
}

}  // namespace autogdm

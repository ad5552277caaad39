#include <gtest/gtest.h>

#include <fstream>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/option_set.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

OptionSet sample() {
  OptionSet o("envgen");
  o.declare({"out", "folder", std::string(), false, true, false});
  o.declare({"seed", "seed", 1LL});
  o.declare({"cell", "cell", 0.1});
  o.declare({"rooms", "rooms", IntRange{1, 5}});
  o.declare({"size", "size", Size2{10, 10}});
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

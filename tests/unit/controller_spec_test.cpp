// The controller value type: any class with the required members is a controller source, the
// optional members have defaults, and the built-in kinds go through the same interface.
#include "controller_spec.hpp"

#include <gtest/gtest.h>

#include "constant_controller.hpp"

namespace autogdm {
namespace {

// A kind autogdm does not know, with the required members only.
struct FixedSource {
  double vx = 0.3;
  std::string kind() const { return "fixed"; }
  Json describe() const { return {{"kind", "fixed"}, {"vx", vx}}; }
  std::unique_ptr<Controller> make(const RunContext&) const {
    return std::make_unique<test::Constant>(Vec2{vx, 0});
  }
};

// The same with every optional member.
struct TunableSource : FixedSource {
  std::string name() const { return "tunable"; }
  std::vector<ParamSpec> parameters() const {
    return {{"vx", 0.3, 0, 1, "forward speed, m/s", true}};
  }
  Json parameter_values() const { return {{"vx", vx}}; }
  TunableSource with_parameter(const std::string& param, double value) const {
    TunableSource s = *this;
    if (param == "vx") s.vx = value;
    return s;
  }
  std::string failure(const std::string& label, const std::string& message) const {
    return label + " failed: " + message;
  }
  void after_run(const std::filesystem::path& log) const { ran.push_back(log.string()); }
  static inline std::vector<std::string> ran;
};

static_assert(ControllerSource<FixedSource>);
static_assert(ControllerSource<TunableSource>);
static_assert(!ControllerSource<int>);

TEST(ControllerSpec, AClassWithTheRequiredMembersIsASourceAndGetsTheDefaults) {
  ControllerSpec spec(FixedSource{}, "mine", "fixed:0.3");
  EXPECT_EQ(spec.kind(), "fixed");
  Json d = spec.describe();
  EXPECT_EQ(d["label"], "mine");
  EXPECT_EQ(d["spec"], "fixed:0.3");
  EXPECT_DOUBLE_EQ(d["vx"].get<double>(), 0.3);
  EXPECT_TRUE(spec.parameters().empty());
  EXPECT_EQ(spec.parameter_values(), Json::object());
  EXPECT_FALSE(spec.can_set_parameters());
  EXPECT_THROW(spec.with_parameter("vx", 0.5), Error);
  EXPECT_EQ(spec.name(), "fixed:0.3");  // the spec as given
  EXPECT_EQ(spec.failure("it crashed"), "it crashed");
  std::unique_ptr<Controller> c = spec.make(RunContext{});
  ASSERT_NE(dynamic_cast<test::Constant*>(c.get()), nullptr);
  ASSERT_NE(spec.extract<FixedSource>(), nullptr);
  EXPECT_EQ(spec.extract<TunableSource>(), nullptr);
}

TEST(ControllerSpec, OptionalMembersAreUsedAndWithParameterLeavesTheOriginalAlone) {
  ControllerSpec spec(TunableSource{}, "t", "tunable");
  EXPECT_TRUE(spec.can_set_parameters());
  EXPECT_EQ(spec.name(), "tunable");
  ASSERT_EQ(spec.parameters().size(), 1u);
  ControllerSpec faster = spec.with_parameter("vx", 0.8);
  EXPECT_DOUBLE_EQ(faster.parameter_values()["vx"].get<double>(), 0.8);
  EXPECT_DOUBLE_EQ(spec.parameter_values()["vx"].get<double>(), 0.3);
  EXPECT_EQ(faster.label, "t");
  EXPECT_EQ(faster.failure("timed out"), "t failed: timed out");
  TunableSource::ran.clear();
  faster.after_run("x.log");
  EXPECT_EQ(TunableSource::ran, std::vector<std::string>{"x.log"});
}

TEST(ControllerSpec, BuiltinsGoThroughTheSameInterface) {
  ControllerSpec spec = parse_controller_spec("fast=ecoli");
  EXPECT_EQ(spec.kind(), "builtin");
  EXPECT_EQ(spec.label, "fast");
  EXPECT_EQ(spec.name(), "ecoli");
  EXPECT_TRUE(spec.can_set_parameters());
  ASSERT_FALSE(spec.parameters().empty());
  const std::string first = spec.parameters()[0].name;
  ControllerSpec changed = spec.with_parameter(first, spec.parameters()[0].max);
  EXPECT_DOUBLE_EQ(changed.parameter_values()[first].get<double>(), spec.parameters()[0].max);
  EXPECT_EQ(changed.describe()["parameters"][first], changed.parameter_values()[first]);
  EXPECT_EQ(spec.describe()["source"], spec.describe()["source"]);
  EXPECT_TRUE(spec.describe().contains("source"));
}

TEST(ControllerSpec, ARecordedSpecDescribesItselfButCannotRun) {
  Json recorded = {{"label", "old"}, {"spec", "exec:python3 x.py"}, {"kind", "exec"}};
  ControllerSpec spec = ControllerSpec::from_record(recorded);
  EXPECT_EQ(spec.label, "old");
  EXPECT_EQ(spec.kind(), "exec");
  EXPECT_EQ(spec.describe(), recorded);
  try {
    spec.make(RunContext{});
    FAIL() << "a recorded spec made a controller";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("controller old is known only from"), std::string::npos)
        << e.what();
  }
}

TEST(ControllerSpec, ExecTakesNoParameters) {
  ControllerSpec spec = parse_controller_spec("exec:python3 /nowhere/agent.py --fast");
  EXPECT_EQ(spec.kind(), "exec");
  EXPECT_EQ(spec.label, "exec:agent.py");
  EXPECT_FALSE(spec.can_set_parameters());
  EXPECT_EQ(spec.describe()["command"], "python3 /nowhere/agent.py --fast");
}

}  // namespace
}  // namespace autogdm

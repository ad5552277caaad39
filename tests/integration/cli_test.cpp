// The executables as a user runs them: help, version, bad input, the run command's skipping.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <fstream>
#include <map>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/occupancy_image.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::has;

using test::run_command;

// No output and no temporary left behind by a failed stage.
void expect_nothing_written(const std::filesystem::path& dir) {
  if (!std::filesystem::exists(dir)) return;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir)) {
    std::string name = entry.path().filename().string();
    EXPECT_FALSE(has(name, ".tmp-")) << entry.path();
    EXPECT_NE(name, "occupancy.png") << entry.path();
    EXPECT_NE(name, "env.json") << entry.path();
    EXPECT_NE(name, "flow_volume.stl") << entry.path();
  }
}

}  // namespace

TEST(Cli, HelpAndVersionOnEveryCommand) {
  auto front = run_command("autogdm --help");
  EXPECT_EQ(front.exit_code, 0);
  EXPECT_TRUE(has(front.output, "envgen")) << front.output;
  EXPECT_TRUE(has(front.output, "stl"));
  EXPECT_TRUE(has(run_command("autogdm --version").output, "autogdm 0."));
  for (const char* stage : {"envgen", "stl"}) {
    auto help = run_command(std::string("autogdm ") + stage + " --help");
    EXPECT_EQ(help.exit_code, 0) << stage;
    EXPECT_TRUE(has(help.output, "--config")) << help.output;
    auto version = run_command(std::string("autogdm-") + stage + " --version");
    EXPECT_EQ(version.exit_code, 0);
    EXPECT_TRUE(has(version.output, "autogdm 0."));
  }
  auto envgen_help = run_command("autogdm envgen --help");
  for (const char* option :
       {"--seed", "--preset", "--size", "--rooms", "--door-width", "--image", "--threshold"}) {
    EXPECT_TRUE(has(envgen_help.output, option)) << option;
  }
  EXPECT_TRUE(has(run_command("autogdm run --help").output, "--force"));
  auto unknown = run_command("autogdm frobnicate");
  EXPECT_NE(unknown.exit_code, 0);
  EXPECT_TRUE(has(unknown.output, "'frobnicate' is not an autogdm command")) << unknown.output;
}

TEST(Cli, BadInputsFailWithAMessageAndWriteNothing) {
  test::TempDir dir;
  std::ofstream(dir / "notes.png") << "not an image";
  std::ofstream(dir / "typo.yaml") << "envgen:\n  sead: 4\n";
  std::ofstream(dir / "twice.yaml") << "envgen:\n  seed: 4\n  rooms: 2\n  seed: 5\n";
  std::ofstream(dir / "two-docs.yaml") << "envgen:\n  seed: 4\n---\nenvgen:\n  seed: 5\n";
  ASSERT_EQ(mkfifo((dir / "plan.png").c_str(), 0644), 0);
  struct Case {
    std::string args;
    std::string message;
  };
  std::string out = (dir / "e").string();
  for (const Case& c : {
           Case{"--image " + (dir / "missing.png").string(),
                "missing.png: image file does not exist"},
           Case{"--image " + (dir / "notes.png").string(), "notes.png: not an image"},
           Case{"--image " + test::fixture("all_black.png").string(),
                "all_black.png: the image has no free pixels"},
           Case{"--rooms 60", "do not fit"},
           Case{"--door-width 2.5", "does not fit in the wall of a room"},
           Case{"--door-width 0.5", "--door-width 0.5 is out of range: allowed is 0.8 to 100"},
           Case{"--romos 3", "--romos"},
           Case{"--cell 0,1", "'0,1' is not a number"},
           Case{"--size 1000x1000 --cell 0.05", "is 4e+08 cells; at most 1e8 fit"},
           Case{"--min-gap 1e9", "--min-gap 1e+09 is out of range: allowed is 0.8 to 10"},
           Case{"--config " + (dir / "typo.yaml").string(),
                "typo.yaml:2: 'sead' is not an option of stage envgen (did you mean 'seed'?)"},
           Case{"--config " + (dir / "twice.yaml").string(),
                "twice.yaml:4: key 'seed' appears twice in one map (first at line 2)"},
           Case{"--config " + (dir / "two-docs.yaml").string(),
                "two-docs.yaml: holds 2 YAML documents (separated by ---); a config file is one"},
           Case{"--image " + (dir / "plan.png").string(),
                "plan.png: not a regular file (a pipe, socket or device)"},
       }) {
    auto result = run_command("autogdm envgen --out " + out + " " + c.args);
    EXPECT_NE(result.exit_code, 0) << c.args;
    EXPECT_TRUE(has(result.output, c.message)) << c.args << "\n" << result.output;
    EXPECT_TRUE(has(result.output, "error")) << result.output;
    expect_nothing_written(dir / "e");
  }
  // autogdm run checks every stage's section before the first stage: a typo under disperse:
  // stops it at once, with nothing written.
  std::ofstream(dir / "late-typo.yaml") << "envgen:\n  seed: 4\ndisperse:\n  sim_tme: 20\n";
  auto late = run_command("autogdm run " + (dir / "r").string() + " --config " +
                          (dir / "late-typo.yaml").string());
  EXPECT_NE(late.exit_code, 0);
  EXPECT_TRUE(has(late.output, "late-typo.yaml:4: 'sim_tme' is not an option of stage disperse"))
      << late.output;
  EXPECT_FALSE(has(late.output, "[1/5] envgen: running")) << late.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "r" / "occupancy.png"));
  auto no_dir = run_command("autogdm stl " + (dir / "nowhere").string());
  EXPECT_NE(no_dir.exit_code, 0);
  EXPECT_TRUE(has(no_dir.output, "occupancy.png")) << no_dir.output;
}

// A failed stage's log says why it failed (it was empty).
TEST(Cli, AFailedStagesLogHoldsItsError) {
  test::TempDir dir;
  std::string env = (dir / "e").string();
  ASSERT_EQ(run_command("autogdm envgen --out " + env + " --seed 2").exit_code, 0);
  ASSERT_EQ(run_command("autogdm stl " + env).exit_code, 0);
  auto failed = run_command("autogdm case " + env + " --inlet wall_99");
  EXPECT_NE(failed.exit_code, 0);
  std::string log = test::read_text(dir / "e" / "logs" / "case.log");
  EXPECT_TRUE(has(log, "case: error: --inlet/--outlet 'wall_99' is not a vertical surface")) << log;
}

// A plan whose flow region is small says what to try: the floor the other way round, or lines
// and labels that cut it into pieces (issue 18 item 8).
TEST(Cli, ImportOfASmallFlowRegionSaysWhatToTry) {
  test::TempDir dir;
  auto write_pgm = [&](const std::string& name, auto white) {
    std::ofstream out(dir / name);
    out << "P2\n60 40\n255\n";
    for (int y = 0; y < 40; ++y) {
      for (int x = 0; x < 60; ++x) out << (white(x, y) ? 255 : 0) << ' ';
      out << '\n';
    }
  };
  // Light walls on a dark floor, read as a light floor.
  write_pgm("dark-floor.pgm",
            [](int x, int y) { return x < 2 || y < 2 || x >= 58 || y >= 38 || x == 30; });
  auto dark = run_command("autogdm envgen --out " + (dir / "a").string() + " --image " +
                          (dir / "dark-floor.pgm").string() + " --floor light");
  EXPECT_TRUE(has(dark.output, "the flow region covers only")) << dark.output;
  EXPECT_TRUE(has(dark.output, "give --floor dark")) << dark.output;
  // A light floor cut into many small rooms by full-height lines: only the largest is kept.
  write_pgm("cut.pgm", [](int x, int y) {
    return !(x < 1 || y < 1 || x >= 59 || y >= 39 || x % 10 == 0 || y % 10 == 0);
  });
  auto cut = run_command("autogdm envgen --out " + (dir / "b").string() + " --image " +
                         (dir / "cut.pgm").string() + " --floor light --speck-area 0");
  EXPECT_TRUE(has(cut.output, "in 24 pieces")) << cut.output;
  EXPECT_TRUE(has(cut.output, "cut the plan apart")) << cut.output;
}

// A folder whose env.json is gone or empty but whose data is there (an imported plan) is not
// regenerated over: run refuses, naming both files, and leaves the data as it was.
TEST(Cli, RunRefusesDataWithoutItsRecord) {
  test::TempDir dir;
  auto made = run_command("autogdm envgen --out " + (dir / "e").string() + " --image " +
                          test::fixture("holes.png").string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  std::string plan = test::read_text(dir / "e" / "occupancy.png");
  for (const char* record : {"", "{}"}) {
    if (*record) {
      std::ofstream(dir / "e" / "env.json") << record;
    } else {
      std::filesystem::remove(dir / "e" / "env.json");
    }
    auto run = run_command("autogdm run " + (dir / "e").string());
    EXPECT_NE(run.exit_code, 0) << record;
    EXPECT_TRUE(has(run.output, "env.json is missing or holds no stage record")) << run.output;
    EXPECT_TRUE(has(run.output, "occupancy.png is there: not an autogdm environment"))
        << run.output;
    EXPECT_EQ(test::read_text(dir / "e" / "occupancy.png"), plan);
  }
}

// An env.json from a newer autogdm, or with a cell size that makes no sense, is refused by the
// next stage, naming the file and the value.
TEST(Cli, StagesRefuseAnEnvironmentRecordTheyCannotTrust) {
  test::TempDir dir;
  auto made = run_command("autogdm envgen --out " + (dir / "e").string() +
                          " --size 4x3 --rooms 1 --boxes 0 --short-walls 0 --seed 2");
  ASSERT_EQ(made.exit_code, 0) << made.output;
  std::filesystem::path env = dir / "e" / "env.json";
  Json good = read_json_file(env);
  Json newer = good;
  newer["format_version"] = 99;
  write_json_file(env, newer);
  auto r = run_command("autogdm stl " + (dir / "e").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "env.json: format_version 99 is newer than this autogdm reads (1)"))
      << r.output;
  Json mirrored = good;
  mirrored["stages"]["envgen"]["result"]["grid"]["cell"] = -1;
  write_json_file(env, mirrored);
  r = run_command("autogdm stl " + (dir / "e").string());
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "stages.envgen.result.grid.cell is -1 m")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "flow_volume.stl"));
  write_json_file(env, good);
  // envgen owns the grid: a cell or height given to stl that differs from its record is refused,
  // naming both (issue 16); the same values are accepted.
  r = run_command("autogdm stl " + (dir / "e").string() + " --cell 0.05");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, "--cell 0.05 m conflicts with the cell of 0.1 m that envgen recorded"))
      << r.output;
  r = run_command("autogdm stl " + (dir / "e").string() + " --height 3");
  EXPECT_TRUE(has(r.output, "--height 3 m conflicts with the height of")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "flow_volume.stl"));
  EXPECT_EQ(run_command("autogdm stl " + (dir / "e").string() + " --cell 0.1").exit_code, 0);
}

// Issue 18 item 5: case refuses a flow_volume.stl that is not the one stl recorded writing.
TEST(Cli, StagesRefuseInputsThatAreNotWhatTheirStageWrote) {
  test::TempDir dir;
  std::string e = (dir / "e").string();
  ASSERT_EQ(run_command("autogdm envgen --out " + e +
                        " --size 4x3 --rooms 1 --boxes 0 --short-walls 0 --seed 2")
                .exit_code,
            0);
  ASSERT_EQ(run_command("autogdm stl " + e).exit_code, 0);
  std::filesystem::path stl = dir / "e" / "flow_volume.stl";
  std::string whole = test::read_text(stl);
  std::ofstream(stl, std::ios::binary) << whole.substr(0, whole.size() / 2);  // truncated
  auto r = run_command("autogdm case " + e + " --seed 1");
  EXPECT_NE(r.exit_code, 0);
  EXPECT_TRUE(has(r.output, stl.string() + ": is not what stage stl wrote")) << r.output;
  EXPECT_TRUE(has(r.output, "run `autogdm stl " + e + "`")) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "e" / "boundaries.json"));
  ASSERT_EQ(run_command("autogdm stl " + e).exit_code, 0);
  r = run_command("autogdm case " + e + " --seed 1");
  EXPECT_EQ(r.exit_code, 0) << r.output;
}

TEST(Cli, ImportedPlanTouchingTheBorderIsClosedAndSaid) {
  test::TempDir dir;
  auto result = run_command("autogdm envgen --out " + (dir / "e").string() + " --image " +
                            test::fixture("touches_border.png").string());
  EXPECT_EQ(result.exit_code, 0) << result.output;
  EXPECT_TRUE(has(result.output, "touched the image border; closed it")) << result.output;
  EXPECT_EQ(run_command("autogdm stl " + (dir / "e").string()).exit_code, 0);
}

TEST(Cli, LocaleOfTheUserDoesNotLeakIntoFiles) {
  test::TempDir dir;
  std::string e = (dir / "e").string();
  ASSERT_EQ(run_command("LC_ALL=de_DE.UTF-8 autogdm envgen --out " + e + " --cell 0.05 --seed 2")
                .exit_code,
            0);
  auto stl = run_command("LC_ALL=de_DE.UTF-8 autogdm stl " + e);
  ASSERT_EQ(stl.exit_code, 0) << stl.output;
  EXPECT_FALSE(has(test::read_text(dir / "e" / "flow_volume.stl"), ","));
  EXPECT_TRUE(has(test::read_text(dir / "e" / "flow_volume.stl"), "vertex 0.1 0.1 0\n"));
}

TEST(Cli, RunSkipsUpToDateStagesAndRedoesChangedOnes) {
  test::TempDir dir;
  std::string e = (dir / "e").string();
  std::ofstream(dir / "c.yaml")
      << "envgen:\n  seed: 3\n  size: 4x3\n  rooms: 1\n  boxes: 1\n  short_walls: 0\n"
      << "stl:\n  binary: false\ndisperse:\n  sim_time: 5\n";
  auto first = run_command("autogdm run " + e + " --config " + (dir / "c.yaml").string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  for (const char* stage : {"[1/5] envgen: running", "[2/5] stl: running", "[3/5] case: running",
                            "[4/5] solve: running", "[5/5] disperse: running"}) {
    EXPECT_TRUE(has(first.output, stage)) << stage << "\n" << first.output;
  }
  EXPECT_TRUE(std::filesystem::exists(dir / "e" / "gas.h5"));
  std::string stl_before = test::read_text(dir / "e" / "flow_volume.stl");

  auto second = run_command("autogdm run " + e + " --config " + (dir / "c.yaml").string());
  for (const char* stage :
       {"[1/5] envgen: up to date", "[2/5] stl: up to date", "[3/5] case: up to date",
        "[4/5] solve: up to date", "[5/5] disperse: up to date"}) {
    EXPECT_TRUE(has(second.output, stage)) << stage << "\n" << second.output;
  }
  // Without the config the recorded options stand.
  auto third = run_command("autogdm run " + e);
  EXPECT_TRUE(has(third.output, "envgen: up to date")) << third.output;

  // A damaged output is noticed and rewritten.
  std::ofstream(dir / "e" / "flow_volume.stl") << "solid broken\n";
  auto repaired = run_command("autogdm run " + e);
  EXPECT_TRUE(has(repaired.output, "stl: running (flow_volume.stl differs")) << repaired.output;
  EXPECT_EQ(test::read_text(dir / "e" / "flow_volume.stl"), stl_before);
  EXPECT_TRUE(has(repaired.output, "solve: up to date")) << repaired.output;  // same bytes again

  // A new seed reruns envgen and, since its output changed, stl too.
  std::ofstream(dir / "c2.yaml")
      << "envgen:\n  seed: 4\n  size: 4x3\n  rooms: 1\n  boxes: 1\n  short_walls: 0\n"
      << "disperse:\n  sim_time: 5\n";
  auto changed = run_command("autogdm run " + e + " --config " + (dir / "c2.yaml").string());
  EXPECT_TRUE(has(changed.output, "envgen: running (options changed)")) << changed.output;
  EXPECT_TRUE(has(changed.output, "stl: running (inputs changed)")) << changed.output;
  EXPECT_TRUE(has(changed.output, "solve: running (inputs changed)")) << changed.output;
  EXPECT_NE(test::read_text(dir / "e" / "flow_volume.stl"), stl_before);
}

// A wind.h5 from elsewhere (a user's own CFD) feeds the disperse stage directly.
TEST(Cli, RunDispersesThroughABroughtWindField) {
  test::TempDir dir;
  std::string e = (dir / "e").string();
  std::ofstream(dir / "c.yaml")
      << "envgen:\n  seed: 2\n  size: 4x3\n  rooms: 1\n  boxes: 0\n  short_walls: 0\n"
      << "disperse:\n  sim_time: 5\n  sources: point:1,1.5,0.5\n";
  ASSERT_EQ(run_command("autogdm run " + e + " --config " + (dir / "c.yaml").string()).exit_code,
            0);
  Json envgen = read_json_file(dir / "e" / "env.json")["stages"]["envgen"]["result"]["grid"];
  FieldMetadata wind;
  wind.kind = FieldKind::kWind;
  wind.grid = {0.1, {0, 0, 0}, envgen["width"].get<int>(), envgen["height"].get<int>(), 20};
  OccupancyGrid plan = read_occupancy_png(dir / "e" / "occupancy.png");
  for (int k = 0; k < 20; ++k)
    for (int j = 0; j < plan.height; ++j)
      for (int i = 0; i < plan.width; ++i)
        wind.occupancy.push_back(plan.is_free(i, j) ? kCellFree : kCellSolid);
  std::vector<float> frame(wind.frame_values(), 0.0f);
  for (size_t c = 0; c < wind.grid.cells(); ++c) {
    if (wind.occupancy[c] == kCellFree) frame[3 * c] = 0.3f;
  }
  {
    FieldWriter writer(dir / "e" / "wind.h5", wind);
    writer.append_frame(0, frame);
    writer.finish();
  }
  // The run solved the flow; a wind.h5 brought over it is not the one solve recorded: refused
  // (issue 18 item 5) unless the user says to take it as it is.
  auto refused = run_command("autogdm disperse " + e + " --config " + (dir / "c.yaml").string());
  EXPECT_NE(refused.exit_code, 0);
  EXPECT_TRUE(has(refused.output, "wind.h5: is not what stage solve wrote")) << refused.output;
  auto result = run_command("AUTOGDM_ACCEPT_CHANGED_INPUTS=1 autogdm disperse " + e + " --config " +
                            (dir / "c.yaml").string());
  ASSERT_EQ(result.exit_code, 0) << result.output;
  FieldFile gas(dir / "e" / "gas.h5");
  EXPECT_EQ(gas.frame_count(), 6u);
  EXPECT_EQ(gas.meta().sources[0].position[0], 1.0);
  EXPECT_TRUE(gas.meta().provenance["environment"].contains("envgen"));
  EXPECT_EQ(gas.meta().grid.nx, wind.grid.nx);
}

TEST(Cli, StageFailureInRunNamesTheStage) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "e");
  std::ofstream(dir / "c.yaml") << "envgen:\n  image: " << (dir / "missing.png").string() << "\n";
  auto result =
      run_command("autogdm run " + (dir / "e").string() + " --config " + (dir / "c.yaml").string());
  EXPECT_NE(result.exit_code, 0);
  EXPECT_TRUE(has(result.output, "stage envgen failed")) << result.output;
  EXPECT_TRUE(has(result.output, "missing.png")) << result.output;
}

}  // namespace autogdm

namespace autogdm {
namespace {

// Issue 35 items 1-2: a FIFO or a device where a file is expected, and a kilobyte of nested YAML
// aliases, are refused by name within two seconds (before, each hung its reader).
TEST(Cli, SpecialFilesAndAliasBombsAreRefusedQuickly) {
  test::TempDir dir;
  const std::string fifo = (dir / "gas.h5").string();
  ASSERT_EQ(mkfifo(fifo.c_str(), 0644), 0);
  std::filesystem::create_symlink("/dev/zero", dir / "wind.h5");
  // 10 levels of 9 aliases each: 9^10 values once expanded.
  std::ofstream bomb(dir / "bomb.yaml");
  bomb << "a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int k = 1; k <= 10; ++k) {
    bomb << "a" << k << ": &a" << k << " [";
    for (int j = 0; j < 9; ++j) bomb << (j ? ", " : "") << "*a" << k - 1;
    bomb << "]\n";
  }
  bomb.close();
  // An alias inside its own anchor: a cycle every walk recursed over until the stack ran out.
  std::ofstream(dir / "cycle.yaml") << "envgen:\n  a0: &a0 [x, *a0]\n";
  const std::string fifo_yaml = (dir / "fifo.yaml").string();
  std::filesystem::create_directories(dir / "set" / "e");
  ASSERT_EQ(mkfifo((dir / "set" / "e" / "gas.h5").c_str(), 0644), 0);
  ASSERT_EQ(mkfifo(fifo_yaml.c_str(), 0644), 0);
  struct Case {
    std::string command, expected;
  };
  for (const Case& c :
       {Case{"autogdm inspect " + fifo, "gas.h5: is a FIFO (named pipe), not a regular file"},
        Case{"autogdm inspect " + (dir / "wind.h5").string(),
             "wind.h5: is a character device, not a regular file"},
        Case{"autogdm envgen --out " + (dir / "e").string() + " --config " +
                 (dir / "bomb.yaml").string(),
             "bomb.yaml: expands to more than 200000 values"},
        Case{"autogdm envgen --out " + (dir / "e").string() + " --config " +
                 (dir / "cycle.yaml").string(),
             "cycle.yaml:2: nests deeper than 64 levels"},
        // disperse on a wind.h5 that is /dev/zero, taken as a wind from elsewhere (without the
        // option it is refused before any read: nothing vouches for it), and bench on a dataset
        // whose environment holds a FIFO for gas.h5.
        Case{"autogdm disperse " + dir.path().string() + " --unrecorded-wind",
             "wind.h5: is a character device, not a regular file"},
        Case{"autogdm disperse " + dir.path().string(), "wind.h5: nothing in"},
        Case{"autogdm bench --dataset " + (dir / "set").string() +
                 " --controller random-walker --out " + (dir / "report").string(),
             "gas.h5: is a FIFO (named pipe), not a regular file"},
        Case{"autogdm envgen --out " + (dir / "f").string() + " --config " + fifo_yaml,
             "fifo.yaml: is a FIFO (named pipe), not a regular file"}}) {
    auto started = std::chrono::steady_clock::now();
    auto r = run_command("timeout 20 " + c.command);
    double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
    EXPECT_NE(r.exit_code, 0) << c.command;
    EXPECT_NE(r.exit_code, 124) << c.command << ": it hung";
    EXPECT_LT(seconds, 2.0) << c.command;
    EXPECT_NE(r.output.find(c.expected), std::string::npos) << c.command << ":\n" << r.output;
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "e"));
  EXPECT_FALSE(std::filesystem::exists(dir / "report"));
  EXPECT_TRUE(std::filesystem::is_fifo(dir / "gas.h5"));  // what was there is left as it was
}

// Each command must fail in under 2 s, without hanging, naming what it refuses.
void expect_refused_quickly(const std::string& command, const std::string& expected) {
  auto started = std::chrono::steady_clock::now();
  auto r = run_command("timeout 20 " + command);
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  EXPECT_NE(r.exit_code, 0) << command;
  EXPECT_NE(r.exit_code, 124) << command << ": it hung";
  EXPECT_LT(seconds, 2.0) << command;
  EXPECT_TRUE(has(r.output, expected)) << command << ":\n" << r.output;
}

// Every file under DIR with its bytes, to show that a refusal changed nothing.
std::map<std::string, std::string> snapshot(const std::filesystem::path& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().extension() != ".log")
      files[entry.path().string()] = test::read_text(entry.path());
  return files;
}

// What OpenFOAM cannot take is refused by the stage that takes the value, before OpenFOAM runs
// and before anything is replaced (issue 35 item 6).
TEST(Cli, ValuesOpenFoamCannotTakeAreRefusedUpFront) {
  test::TempDir dir;
  const std::string e = (dir / "e").string();
  ASSERT_EQ(run_command("autogdm envgen --out " + e +
                        " --seed 2 --size 4x3 --rooms 1 --boxes 0 --short-walls 0 && autogdm stl " +
                        e + " && autogdm case " + e)
                .exit_code,
            0);
  const auto before = snapshot(dir / "e");
  expect_refused_quickly("autogdm case " + e + " --inlet-speed 1e-300",
                         "--inlet-speed 1e-300 with --turbulence-intensity and --length-scale "
                         "gives an inlet k of 0");
  expect_refused_quickly("autogdm case " + e + " --inlet-flow 1e-200",
                         "--inlet-flow 1e-200 (an inlet speed of");
  expect_refused_quickly("autogdm solve " + e + " --cell 0.0001 --export-only",
                         "--cell 1e-04: the export grid would be 40000 x 30000 x 20000 = "
                         "2.4e+13 cells of 1e-04 m, more than the 2e8");
  expect_refused_quickly("autogdm solve " + e + " --solver pimpleFoam --end-time 1 --wind-dt 5",
                         "--wind-dt 5 s is longer than --end-time 1 s");
  expect_refused_quickly("autogdm solve " + e + " --solver pimpleFoam --cell 0.01 --wind-dt 0.01",
                         "frames (--end-time 10 s / --wind-dt 0.01 s) would hold");
  EXPECT_EQ(snapshot(dir / "e"), before);

  // A folder path OpenFOAM refuses: envgen and stl take it (no OpenFOAM there), case names it.
  for (const std::string name : {"with space", "quo'te", "back\\slash"}) {
    std::filesystem::path odd = dir / name / "e";
    std::string quoted = "'" + odd.string() + "'";
    if (name.find('\'') != std::string::npos) quoted = "\"" + odd.string() + "\"";
    if (name.find('\\') != std::string::npos) quoted = "'" + odd.string() + "'";
    ASSERT_EQ(run_command("autogdm envgen --out " + quoted +
                          " --seed 2 --size 4x3 --rooms 1 --boxes 0 --short-walls 0 && "
                          "autogdm stl " +
                          quoted)
                  .exit_code,
              0)
        << name;
    const auto kept = snapshot(odd);
    expect_refused_quickly("autogdm case " + quoted, "OpenFOAM cannot take in a case path");
    expect_refused_quickly("autogdm solve " + quoted, "OpenFOAM cannot take in a case path");
    EXPECT_EQ(snapshot(odd), kept) << name;
    EXPECT_FALSE(std::filesystem::exists(odd / "case")) << name;
  }
  // autogdm run resolves every stage before the first: nothing is written at all.
  std::ofstream(dir / "c.yaml") << "envgen:\n  seed: 2\n  size: 4x3\n  rooms: 1\n";
  expect_refused_quickly("autogdm run '" + (dir / "run space" / "e").string() + "' --config " +
                             (dir / "c.yaml").string(),
                         "stage case: the environment folder '");
  EXPECT_FALSE(std::filesystem::exists(dir / "run space" / "e" / "occupancy.png"));
  std::ofstream(dir / "slow.yaml")
      << "envgen:\n  seed: 2\n  size: 4x3\ncase:\n  inlet_speed: 1e-300\n";
  expect_refused_quickly(
      "autogdm run " + (dir / "r").string() + " --config " + (dir / "slow.yaml").string(),
      "stage case: --inlet-speed 1e-300");
  EXPECT_FALSE(std::filesystem::exists(dir / "r" / "occupancy.png"));
}

// Options that multiply one another are checked on their product before any work (issue 35
// item 3): the runs bench holds and the track points of --tracks all.
TEST(Cli, BenchOptionProductsAreBoundedUpFront) {
  test::TempDir dir;
  FieldMetadata m;
  m.kind = FieldKind::kGas;
  m.grid = {0.1, {0, 0, 0}, 20, 20, 5};
  m.occupancy.assign(m.grid.cells(), kCellFree);
  m.gas = "ethanol";
  m.sources = {{"point", {1.0, 1.0, 0.25}, {0, 0, 0}}};
  m.release = {{"filaments_per_s", 100}};
  std::filesystem::create_directories(dir / "e");
  {
    FieldWriter writer(dir / "e" / "gas.h5", m);
    writer.append_frame(0, std::vector<float>(m.frame_values(), 1.0f));
    writer.finish();
  }
  const std::string gas = "--dataset " + (dir / "e").string(), out = (dir / "report").string();
  std::string many;
  for (int c = 0; c < 11; ++c) many += " --controller c" + std::to_string(c) + "=random-walker";
  expect_refused_quickly("autogdm bench " + gas + " --out " + out + many + " --repeats 1000000",
                         "11 controller(s) x 1 environment(s) x --repeats 1000000 = 1.1e+07 "
                         "runs, more than the 1e7");
  expect_refused_quickly("autogdm bench " + gas + " --out " + out +
                             " --controller random-walker --repeats 1000 --agents 100 "
                             "--run-length 100000 --tracks all",
                         "= 5e+10 track points, more than the 1e8");
  EXPECT_FALSE(std::filesystem::exists(dir / "report"));
}

}  // namespace
}  // namespace autogdm

// autogdm evolve end to end on synthetic environments: a small run, resuming after SIGKILL and
// extension give the same parameters as an uninterrupted run, the result drives bench.
#include <gtest/gtest.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "autogdm/formats/json_file.hpp"
#include "sim/synthetic_environment.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::read_text;
using test::run_command;
using test::TempDir;

class EvolveDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    SyntheticEnvironment open;
    open.wall = false;
    SyntheticEnvironment small;
    small.width = 8;
    small.height = 6;
    write_synthetic_environment(dir_->path() / "data" / "env-a", {});
    write_synthetic_environment(dir_->path() / "data" / "env-b", open);
    write_synthetic_environment(dir_->path() / "data" / "env-c", small);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string evolve(const std::string& out, const std::string& extra = "",
                            const std::string& load = "--population 8 --run-length 30") {
    return "autogdm evolve --dataset " + (dir_->path() / "data").string() + " --out " +
           (dir_->path() / out).string() + " --environments 2 --doping --quiet " + load + " " +
           extra;
  }
  static std::string path(const std::string& name) { return (dir_->path() / name).string(); }
  static TempDir* dir_;
};
TempDir* EvolveDataset::dir_ = nullptr;

TEST_F(EvolveDataset, ASmallRunWritesParametersHistoryAndDoping) {
  auto r = run_command(evolve("small/evolved.json", "--generations 5"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Json j = read_json_file(path("small/evolved.json"));
  EXPECT_EQ(j["controller"], "sniffy-bug");
  EXPECT_EQ(j["genes"].size(), 13u);
  EXPECT_EQ(j["parameters"].size(), 17u);        // the 13 genes and the four fixed parameters
  EXPECT_EQ(j["parameters"]["threshold"], 0.0);  // the code's: seeking on any reading
  EXPECT_EQ(j["parameters"]["fix_slips"], 0.0);
  EXPECT_EQ(j["provenance"]["environments"].size(), 3u);
  std::string csv = read_text(path("small/evolved-history.csv"));
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 6);
  EXPECT_TRUE(std::filesystem::exists(path("small/evolved-history.png")));
  EXPECT_TRUE(std::filesystem::exists(path("small/evolved-doping.png")));
  std::string doping = read_text(path("small/evolved-doping.csv"));
  EXPECT_NE(doping.find("env-c,"), std::string::npos);
  // The result drives the benchmark as is.
  auto b = run_command("autogdm bench --dataset " + path("data") +
                       " --controller sniffy-bug:" + path("small/evolved.json") + " --out " +
                       path("small/bench") + " --repeats 1 --run-length 10 --bootstrap 10 --quiet");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  Json summary = read_json_file(path("small/bench/summary.json"));
  EXPECT_EQ(summary["controllers"][0]["label"], "sniffy-bug:evolved");
  EXPECT_EQ(summary["controllers"][0]["parameters"]["w"], j["parameters"]["w"]);
}

TEST_F(EvolveDataset, KilledAndRerunEndsExactlyAsAnUninterruptedRun) {
  // Heavier generations (population 40, 100 s runs, one thread) so the kill lands mid-run.
  std::string heavy = "--generations 5 --threads 1 --population 40 --run-length 100";
  auto whole_run = run_command(evolve("whole/evolved.json", "", heavy));
  ASSERT_EQ(whole_run.exit_code, 0) << whole_run.output;
  std::string command = evolve("killed/evolved.json", "", heavy);
  auto start = run_command(command + " > /dev/null 2>&1 & echo $! > " + path("pid"));
  ASSERT_EQ(start.exit_code, 0);
  std::string pid = read_text(path("pid"));
  pid.erase(pid.find_last_not_of("\n ") + 1);
  int done = 0;
  for (int k = 0; k < 3000 && done < 2; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    try {
      if (std::filesystem::exists(path("killed/evolved.checkpoint.json")))
        done = read_json_file(path("killed/evolved.checkpoint.json"))["generations_done"];
    } catch (const Error&) {
    }
  }
  ASSERT_GE(done, 2);
  run_command("kill -9 " + pid);
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  int at_kill = read_json_file(path("killed/evolved.checkpoint.json"))["generations_done"];
  std::cout << "killed with " << at_kill << " of 5 generations done\n";
  auto rerun = run_command(command + " --no-quiet");
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  if (at_kill < 5) {
    EXPECT_NE(rerun.output.find("resuming after generation"), std::string::npos);
  }
  Json whole = read_json_file(path("whole/evolved.json")),
       killed = read_json_file(path("killed/evolved.json"));
  EXPECT_EQ(whole["parameters"], killed["parameters"]);
  EXPECT_EQ(whole["cost"], killed["cost"]);
  EXPECT_EQ(read_text(path("whole/evolved-doping.csv")),
            read_text(path("killed/evolved-doping.csv")));
}

TEST_F(EvolveDataset, ExtendingARunAndThreadCountsDoNotChangeTheResult) {
  ASSERT_EQ(run_command(evolve("a/evolved.json", "--generations 4 --threads 2")).exit_code, 0);
  ASSERT_EQ(run_command(evolve("b/evolved.json", "--generations 2 --threads 1")).exit_code, 0);
  ASSERT_EQ(run_command(evolve("b/evolved.json", "--generations 4 --threads 1")).exit_code, 0);
  EXPECT_EQ(read_json_file(path("a/evolved.json"))["parameters"],
            read_json_file(path("b/evolved.json"))["parameters"]);
  // Another seed is another run: its checkpoint is refused, not mixed in.
  auto other = run_command(evolve("b/evolved.json", "--generations 4 --seed 2"));
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.output.find("checkpoint of a run with other options"), std::string::npos)
      << other.output;
}

TEST_F(EvolveDataset, APluginThatDeclaresItsParametersEvolves) {
  std::string lib = std::string(AUTOGDM_BIN_DIR) + "/../examples/libspiral_controller.so";
  auto r = run_command(evolve("lib/evolved.json", "--generations 2 --controller lib:" + lib,
                              "--population 4 --run-length 20"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Json j = read_json_file(path("lib/evolved.json"));
  EXPECT_EQ(j["genes"], Json::array({"threshold", "leg"}));
  double leg = j["parameters"]["leg"];
  EXPECT_GE(leg, 0.1);
  EXPECT_LE(leg, 3.0);
}

TEST_F(EvolveDataset, ADamagedCheckpointIsNamedNotUsed) {
  std::filesystem::create_directories(path("damaged"));
  {
    std::ofstream f(path("damaged/evolved.checkpoint.json"));
    f << "{\"format\": \"autogdm.evolve-checkpoint\", \"generations_d";
  }
  auto r = run_command(evolve("damaged/evolved.json", "--generations 2"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("damaged/evolved.checkpoint.json"), std::string::npos) << r.output;
  EXPECT_FALSE(std::filesystem::exists(path("damaged/evolved.json")));
}

TEST_F(EvolveDataset, ControllersWithoutParametersAreRefused) {
  auto r =
      run_command(evolve("x/evolved.json", "--generations 1 --controller 'exec:python3 x.py'"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("exec: controllers declare no parameters"), std::string::npos)
      << r.output;
  r = run_command(evolve("x/evolved.json", "--generations 1 --controller sniffy-bug:nope"));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("'nope' is neither a parameter file"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace autogdm

// autogdm bench end to end: built-ins and both plug-in kinds on a small dataset, misbehaving
// plug-ins reported as failed runs, determinism across thread counts, and bad input.
#include <gtest/gtest.h>
#include <linux/filter.h>
#include <linux/seccomp.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <iostream>
#include <sstream>
#include <thread>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "sim/synthetic_environment.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::read_text;
using test::run_command;
using test::TempDir;

std::string plugin(const std::string& name) {
  return std::string(AUTOGDM_TEST_PLUGINS) + "/lib" + name + ".so";
}
std::string source_path(const std::string& relative) {
  return std::string(AUTOGDM_SOURCE_DIR) + "/" + relative;
}

// Whether this kernel (and sandbox) lets a process install a seccomp filter: a child tries one
// that allows everything.
bool seccomp_filters_work() {
  pid_t child = fork();
  if (child == 0) {
    sock_filter allow = BPF_STMT(BPF_RET | BPF_K, SECCOMP_RET_ALLOW);
    sock_fprog program{1, &allow};
    bool ok = prctl(PR_SET_NO_NEW_PRIVS, 1, 0, 0, 0) == 0 &&
              prctl(PR_SET_SECCOMP, SECCOMP_MODE_FILTER, &program) == 0;
    _exit(ok ? 0 : 1);
  }
  int status = 0;
  return child > 0 && waitpid(child, &status, 0) == child && WIFEXITED(status) &&
         WEXITSTATUS(status) == 0;
}

class BenchDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    SyntheticEnvironment open;
    open.wall = false;
    write_synthetic_environment(dir_->path() / "data" / "env-a", {});
    write_synthetic_environment(dir_->path() / "data" / "env-b", open);
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string data() { return (dir_->path() / "data").string(); }
  static std::string out(const std::string& name) { return (dir_->path() / name).string(); }
  // Short runs keep the suite quick; the protocol is the same.
  static std::string bench(const std::string& args) {
    return "autogdm bench --dataset " + data() + " --run-length 20 --repeats 2 --bootstrap 500 " +
           args;
  }
  static TempDir* dir_;
};
TempDir* BenchDataset::dir_ = nullptr;

const Json* controller(const Json& summary, const std::string& label) {
  for (const Json& c : summary["controllers"])
    if (c["label"] == label) return &c;
  return nullptr;
}

TEST_F(BenchDataset, BuiltinsAndBothPluginKindsRunAndMisbehavingPluginsFailTheirRunsOnly) {
  std::string report = out("full");
  std::string args = "--out " + report + " --step-timeout 1 --run-timeout 30";
  for (const char* name : {"sniffy-bug:evolved", "sniffy-bug:manual", "pso", "ecoli",
                           "random-walker", "dung-beetle", "surge-cast", "gradient", "surge-map"})
    args += std::string(" --controller ") + name;
  args += " --controller lib:" + std::string(AUTOGDM_EXAMPLE_PLUGINS) + "/libspiral_controller.so";
  args +=
      " --controller 'exec:python3 " + source_path("examples/controllers/upwind_ecoli.py") + "'";
  args += " --controller segfault=lib:" + plugin("misbehaving_controller_1");
  args += " --controller lib-hang=lib:" + plugin("misbehaving_controller_2");
  args += " --controller lib-error=lib:" + plugin("misbehaving_controller_3");
  args += " --controller lib-refuses=lib:" + plugin("misbehaving_controller_4");
  std::string py = "python3 " + source_path("tests/plugins/misbehaving_controller.py");
  for (const char* mode : {"garbage", "hang", "exit", "short", "twice"})
    args += std::string(" --controller 'exec-") + mode + "=exec:" + py + " " + mode + "'";
  auto r = run_command(bench(args));
  ASSERT_EQ(r.exit_code, 3) << r.output;  // report complete, some runs failed
  EXPECT_NE(r.output.find("| sniffy-bug:evolved |"), std::string::npos) << r.output;

  Json summary = read_json_file(report + "/summary.json");
  ASSERT_EQ(summary["controllers"].size(), 20u);
  for (const char* good : {"sniffy-bug:evolved", "pso", "random-walker", "surge-cast", "surge-map",
                           "lib:libspiral_controller", "exec:upwind_ecoli.py"}) {
    const Json* c = controller(summary, good);
    ASSERT_NE(c, nullptr) << good;
    EXPECT_EQ((*c)["completed"], 4) << good << ": " << (*c)["failures"].dump();
    EXPECT_EQ((*c)["metrics"]["success_rate"]["n"], 4);
  }
  auto reason = [&](const std::string& label) {
    const Json* c = controller(summary, label);
    EXPECT_NE(c, nullptr) << label;
    if (!c) return std::string();
    EXPECT_EQ((*c)["failed"], 4) << label;
    EXPECT_EQ((*c)["completed"], 0) << label;
    return (*c)["failures"][0]["reason"].get<std::string>();
  };
  EXPECT_NE(reason("segfault").find("crashed: killed by signal 11"), std::string::npos)
      << reason("segfault");
  EXPECT_NE(reason("lib-hang").find("longer than 1 s"), std::string::npos) << reason("lib-hang");
  EXPECT_NE(reason("lib-error").find("returned 7: sensor model exploded"), std::string::npos);
  EXPECT_NE(reason("lib-refuses").find("create() failed: refuses to start: no licence"),
            std::string::npos);
  EXPECT_NE(reason("exec-garbage").find("is not JSON: 'velocity please? <html>'"),
            std::string::npos)
      << reason("exec-garbage");
  EXPECT_NE(reason("exec-hang").find("no answer within 1 s at t = 0.9 s"), std::string::npos)
      << reason("exec-hang");
  EXPECT_NE(reason("exec-exit").find("exited with status 3"), std::string::npos)
      << reason("exec-exit");
  EXPECT_NE(reason("exec-exit").find("giving up"), std::string::npos);  // its stderr
  EXPECT_NE(reason("exec-short").find("not {\"commands\""), std::string::npos);
  // One answer per step, as the protocol says (issue 35): a second one fails the run.
  EXPECT_NE(reason("exec-twice").find("(two answers to one message?)"), std::string::npos)
      << reason("exec-twice");

  // The rest of the report: one CSV row per run and agent (one per failed run), the table, plots.
  std::string csv = read_text(report + "/runs.csv");
  size_t rows = size_t(std::count(csv.begin(), csv.end(), '\n')) - 1;
  EXPECT_EQ(rows, 11u * 4 * 3 + 9u * 4);
  std::string md = read_text(report + "/summary.md");
  EXPECT_NE(md.find("| controller | success [%] | avg distance [m] | avg time to source [s]"),
            std::string::npos);
  EXPECT_NE(md.find("## Failed runs"), std::string::npos);
  EXPECT_NE(md.find("## Paired comparisons"), std::string::npos);
  EXPECT_TRUE(std::filesystem::exists(report + "/metrics.png"));
  EXPECT_TRUE(std::filesystem::exists(report + "/trajectories/sniffy-bug_evolved/env-a-r0.png"));
  EXPECT_TRUE(std::filesystem::exists(report + "/trajectories/exec_upwind_ecoli.py/env-b-r0.png"));
  // Nothing is left running: the hung plug-ins were killed.
  EXPECT_NE(run_command("pgrep -f 'misbehaving_controller[.]py hang$'").exit_code, 0);
}

// Issue 18 items 1 and 6: a lib: plug-in runs in a process of its own (autogdm-plugin-host) and
// only its commands come back, so it can neither forge a score nor take bench down, hang it or
// leave processes behind.
TEST_F(BenchDataset, HostilePluginsCannotForgeScoresOrTakeBenchDown) {
  std::string report = out("hostile");
  std::string args = "--out " + report + " --step-timeout 1 --run-timeout 30";
  args += " --controller forge=lib:" + plugin("misbehaving_controller_5");
  args += " --controller sigstop=lib:" + plugin("misbehaving_controller_7");
  args += " --controller forks=lib:" + plugin("misbehaving_controller_8");
  args += " --controller greedy=lib:" + plugin("misbehaving_controller_9");
  args += " --controller no-nul=lib:" + plugin("misbehaving_controller_10");
  args += " --controller twice=lib:" + plugin("misbehaving_controller_11");
  args += " --controller policy=lib:" + plugin("misbehaving_controller_13");
  args += " --controller scribbler=lib:" + plugin("misbehaving_controller_14");
  args += " --controller 'exec-escape=exec:python3 " +
          source_path("tests/plugins/misbehaving_controller.py") + " escape'";
  auto started = std::chrono::steady_clock::now();
  auto r = run_command(bench(args));
  double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  ASSERT_EQ(r.exit_code, 3) << r.output;
  // The forking plug-in's child held its pipes for 600 s; the runs did not wait for it.
  EXPECT_LT(seconds, 60) << r.output;
  Json summary = read_json_file(report + "/summary.json");
  auto reason = [&](const std::string& label) {
    const Json* c = controller(summary, label);
    EXPECT_NE(c, nullptr) << label;
    if (!c) return std::string();
    EXPECT_EQ((*c)["failed"], 4) << label << ": " << (*c).dump();
    EXPECT_EQ((*c)["completed"], 0) << label;
    return (*c)["failures"][0]["reason"].get<std::string>();
  };
  // The forged result never counts: the runs fail, no success is recorded.
  EXPECT_NE(reason("forge").find("wrote something that is not an answer"), std::string::npos)
      << reason("forge");
  // Its runs still count, as misses.
  EXPECT_EQ((*controller(summary, "forge"))["metrics"]["success_rate"]["n"], 4);
  EXPECT_EQ((*controller(summary, "forge"))["metrics"]["success_rate"]["mean"], 0.0);
  EXPECT_NE(reason("sigstop").find("took longer than 1 s (the per-step limit)"), std::string::npos)
      << reason("sigstop");
  EXPECT_NE(reason("greedy").find("returned 5: out of memory"), std::string::npos)
      << reason("greedy");
  std::string no_nul = reason("no-nul");
  EXPECT_NE(no_nul.find("returned 1: " + std::string(511, 'x')), std::string::npos) << no_nul;
  EXPECT_EQ(no_nul.find(std::string(512, 'x')), std::string::npos);
  EXPECT_NE(reason("twice").find("(two answers to one step?)"), std::string::npos)
      << reason("twice");
  // The host's system-call policy: threads work; new processes, other programs and signals to
  // other processes are refused (the plug-in reports what it saw as its create() error). Where
  // the kernel or a sandbox allows no seccomp filter the host runs plug-ins without it.
  if (seccomp_filters_work()) {
    EXPECT_NE(reason("policy").find("thread: ok; fork: Operation not permitted; exec: Operation "
                                    "not permitted; kill parent: Operation not permitted; kill "
                                    "self: ok"),
              std::string::npos)
        << reason("policy");
  } else {
    std::cout << "seccomp filters are not available here: the policy is not checked\n";
  }
  // Garbage written over the shared memory of the host's messages fails the run, nothing more.
  EXPECT_NE(reason("scribbler").find("it answered out of turn"), std::string::npos)
      << reason("scribbler");
  // The forking plug-in's fork() is refused by that policy; its runs complete.
  const Json* forks = controller(summary, "forks");
  ASSERT_NE(forks, nullptr);
  EXPECT_EQ((*forks)["completed"], 4) << forks->dump();
  // Its children went with their host, the one that left the process group and the session
  // (setsid) too; so did the exec: controller's that did the same.
  auto left = run_command("pgrep -f 'misbehaving_controlle[r]_8' || true");
  EXPECT_EQ(left.output.find_first_of("0123456789"), std::string::npos) << left.output;
  const Json* escape = controller(summary, "exec-escape");
  ASSERT_NE(escape, nullptr);
  EXPECT_EQ((*escape)["completed"], 4) << escape->dump();
  left = run_command("pgrep -f 'escaped-sleepe[r]' || true");
  EXPECT_EQ(left.output.find_first_of("0123456789"), std::string::npos) << left.output;

  // Code that runs when the library is loaded runs in a host, not in bench: refused by name.
  for (auto [mode, expected] :
       {std::pair{"6", "the plug-in's process exited with status 0 while loading the library"},
        std::pair{"12",
                  "the plug-in crashed: killed by signal 11 (Segmentation fault) while "
                  "loading the library"}}) {
    auto refused =
        run_command("autogdm bench --dataset " + data() + " --out " + out("load") +
                    " --controller lib:" + plugin(std::string("misbehaving_controller_") + mode));
    EXPECT_EQ(refused.exit_code, 1) << refused.output;
    EXPECT_NE(refused.output.find(expected), std::string::npos) << refused.output;
    EXPECT_FALSE(std::filesystem::exists(out("load") + "/summary.json"));
  }
}

// The runs.csv rows of every controller but those labelled `skip_prefix`...
std::string rows_without(const std::string& csv, const std::string& skip_prefix) {
  std::istringstream in(csv);
  std::string line, kept;
  while (std::getline(in, line))
    if (line.rfind(skip_prefix, 0) != 0) kept += line + "\n";
  return kept;
}

// Issue 29: the confinement probe (tests/plugins/probe_controller.c) as a lib: plug-in, as an
// exec: program and as a confined py: class tries, in create() and in step(), to read and write
// the dataset and the report, open bench's memory, signal bench and its reaper by every call, leave
// a process, a /dev/shm file and shared memory behind and write to a descriptor bench inherited.
// Every attempt is refused or contained, as the same user and (when the tests run as root) with
// bench as root, and the other controllers' runs are byte for byte those of a run without it.
TEST_F(BenchDataset, ConfinedPluginsCannotReadWriteSignalOrOutliveTheRun) {
  namespace fs = std::filesystem;
  // A dataset and report folders every user may reach (bench runs as nobody below).
  fs::path base = out("probe");
  fs::create_directories(base);
  fs::permissions(dir_->path(), fs::perms::owner_all | fs::perms::group_read |
                                    fs::perms::group_exec | fs::perms::others_read |
                                    fs::perms::others_exec);
  fs::permissions(base, fs::perms::all);
  fs::copy(data(), base / "data", fs::copy_options::recursive);
  const std::string dataset = (base / "data").string();
  const std::string gas_before = read_text(dataset + "/env-a/gas.h5");
  const std::string py_probe = source_path("tests/plugins/probe_controller.py");
  const std::string probe_lib = plugin("probe_controller");
  const std::string probe_program = std::string(AUTOGDM_TEST_PLUGINS) + "/probe_controller_program";
  std::vector<std::string> users = {""};
  if (geteuid() == 0) users.push_back("nobody");
  for (const std::string& user : users) {
    const std::string who = user.empty() ? "same" : user;
    fs::path forged = base / (who + "-forged.txt");
    std::ofstream(forged).close();
    fs::permissions(forged, fs::perms::all);
    auto run = [&](const std::string& name, const std::string& controllers) {
      fs::path report = base / (who + "-" + name);
      std::string inner =
          "export PROBE_BENCH_PID=$$ PROBE_LIBRARY=" + probe_lib + " PROBE_DATASET=" + dataset +
          " PROBE_REPORT=" + report.string() + "; exec autogdm bench --dataset " + dataset +
          " --run-length 20 --repeats 2 --bootstrap 200 --plugin-memory 256 "
          "--quiet --out " +
          report.string() + " --controller sniffy-bug:evolved --controller gradient" + controllers +
          " 9>>" + forged.string();
      std::string line = "sh -c '" + inner + "'";
      if (!user.empty()) line = "setpriv --reuid=nobody --regid=nogroup --clear-groups " + line;
      return std::pair{report, run_command(line)};
    };
    if (!user.empty()) {
      auto can =
          run_command("setpriv --reuid=nobody --regid=nogroup --clear-groups autogdm bench --list");
      if (can.exit_code != 0) {
        std::cout << "bench cannot run as nobody here (" << can.output.substr(0, 200)
                  << "): the probe runs as root only\n";
        continue;
      }
    }
    auto [without, plain] = run("without", "");
    ASSERT_EQ(plain.exit_code, 0) << plain.output;
    auto [with, probed] = run("with", " --controller probe-lib=lib:" + probe_lib +
                                          " --controller 'probe-exec=exec:" + probe_program +
                                          "' --controller probe-py=py:" + py_probe +
                                          " --py-isolation host --plugin-read " + probe_lib);
    ASSERT_EQ(probed.exit_code, 0) << who << ": " << probed.output;
    // The probes' runs completed; each attempt in each phase was refused or contained.
    for (const char* label : {"probe-lib", "probe-exec", "probe-py"}) {
      for (const char* env : {"env-a", "env-b"}) {
        std::string log =
            read_text((with / "logs" / label / (std::string(env) + "-r0.log")).string());
        EXPECT_EQ(log.find("ALLOWED"), std::string::npos) << who << " " << label << ":\n" << log;
        EXPECT_NE(log.find("open bench's memory for writing: refused"), std::string::npos)
            << who << " " << label << ":\n"
            << log;
        EXPECT_NE(log.find("read the dataset's gas.h5: refused"), std::string::npos) << log;
        EXPECT_NE(log.find("signal bench by rt_sigqueueinfo: refused"), std::string::npos) << log;
        EXPECT_NE(log.find("fill the run directory: contained"), std::string::npos) << log;
        EXPECT_EQ(std::count(log.begin(), log.end(), '\n') > 40, true) << log;
        EXPECT_NE(log.find("probe[step] done"), std::string::npos) << log;
      }
    }
    Json summary = read_json_file((with / "summary.json").string());
    for (const char* label : {"probe-lib", "probe-exec", "probe-py"}) {
      const Json* c = controller(summary, label);
      ASSERT_NE(c, nullptr) << label;
      EXPECT_EQ((*c)["completed"], 4) << c->dump();
    }
    // Nothing it tried changed anything: the other controllers' runs, the dataset, the report.
    EXPECT_EQ(rows_without(read_text((with / "runs.csv").string()), "probe-"),
              read_text((without / "runs.csv").string()));
    EXPECT_EQ(read_text(dataset + "/env-a/gas.h5"), gas_before);
    EXPECT_FALSE(fs::exists(dataset + "/env-b/planted.txt"));
    EXPECT_FALSE(fs::exists(with / "leaderboard.md"));
    EXPECT_EQ(read_text(forged.string()), "");
    EXPECT_FALSE(fs::exists("/dev/shm/probe-left-behind"));
    // Nothing of it outlives the run.
    auto left = run_command("pgrep -x probe-survivor || true");
    EXPECT_EQ(left.output.find_first_of("0123456789"), std::string::npos) << left.output;
  }
}

// Issue 29 item 3: every run counts. A controller that fails the runs it judges lost (NaN in
// its last step; tests/plugins/sore_loser.py) would raise its own success if failed runs were
// left out; scored as misses, it ranks no higher than the same controller completing them.
TEST_F(BenchDataset, AControllerThatFailsItsLostRunsRanksNoHigher) {
  std::string report = out("sore-loser");
  std::string py = "python3 " + source_path("tests/plugins/sore_loser.py");
  std::string ecoli = " " + source_path("examples/controllers/upwind_ecoli.py");
  auto r = run_command("autogdm bench --dataset " + data() +
                       " --run-length 20 --repeats 8 --bootstrap 500 --quiet --out " + report +
                       " --controller 'honest=exec:" + py + " honest" + ecoli +
                       "' --controller 'sore=exec:" + py + " sore" + ecoli + "'");
  ASSERT_EQ(r.exit_code, 3) << r.output;  // (the sore loser's failed runs)
  Json summary = read_json_file(report + "/summary.json");
  const Json* honest = controller(summary, "honest");
  const Json* sore = controller(summary, "sore");
  ASSERT_TRUE(honest && sore);
  EXPECT_EQ((*honest)["failed"], 0) << honest->dump();
  ASSERT_GT((*sore)["failed"].get<int>(), 0) << sore->dump();  // it did judge runs lost
  double s_honest = (*honest)["metrics"]["success_rate"]["mean"].get<double>();
  double s_sore = (*sore)["metrics"]["success_rate"]["mean"].get<double>();
  ASSERT_GT(s_honest, 0);  // (else leaving runs out could not have helped it)
  EXPECT_EQ((*sore)["metrics"]["success_rate"]["n"], 16);  // every run, failed ones included
  EXPECT_LE(s_sore, s_honest);
  // Its time to source counts a failed run as never arriving.
  EXPECT_GE((*sore)["metrics"]["time_to_source"]["mean"].get<double>(),
            (*honest)["metrics"]["time_to_source"]["mean"].get<double>() - 1e-9);
  std::string md = read_text(report + "/summary.md");
  EXPECT_NE(md.find("Every run counts"), std::string::npos);
}

// Issue 29 item 2: bench scores what the dataset's manifest vouches for, refuses a dataset that
// changed before or during the run, writes its report whole into place (nothing put into --out
// meanwhile survives) and stops a second bench on the same --out at once.
TEST_F(BenchDataset, ScoresOnlyWhatTheManifestVouchesForAndWritesTheReportWhole) {
  namespace fs = std::filesystem;
  fs::path d = out("manifested");
  fs::copy(data(), d, fs::copy_options::recursive);
  Json envs = Json::array();
  for (const char* name : {"env-a", "env-b"})
    envs.push_back({{"name", name},
                    {"status", "done"},
                    {"files",
                     {{"gas.h5", sha256_file_hex(d / name / "gas.h5")},
                      {"wind.h5", sha256_file_hex(d / name / "wind.h5")}}}});
  write_json_file(d / "manifest.json",
                  {{"format", "autogdm.dataset"}, {"format_version", 1}, {"environments", envs}});
  auto bench_on = [&](const std::string& report, const std::string& more) {
    return "autogdm bench --dataset " + d.string() +
           " --run-length 5 --repeats 2 --bootstrap 200 --quiet --out " + report + more;
  };
  std::string report = out("verified");
  auto ok = run_command(bench_on(report, " --controller gradient"));
  ASSERT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_EQ(read_json_file(report + "/summary.json")["dataset_verified"], true);

  // Another environment's gas copied over env-b's (a valid file, not the published one).
  fs::copy_file(d / "env-b" / "gas.h5", d / "gas-b.keep");
  fs::copy_file(d / "env-a" / "gas.h5", d / "env-b" / "gas.h5",
                fs::copy_options::overwrite_existing);
  auto refused = run_command(bench_on(out("swapped"), " --controller gradient"));
  EXPECT_EQ(refused.exit_code, 1) << refused.output;
  EXPECT_NE(refused.output.find("env-b/gas.h5: its SHA-256 differs from the one"),
            std::string::npos)
      << refused.output;
  EXPECT_FALSE(fs::exists(out("swapped")));
  fs::copy_file(d / "gas-b.keep", d / "env-b" / "gas.h5", fs::copy_options::overwrite_existing);

  // While a slow run goes on: a second bench on the same --out stops at once; a file put into
  // --out does not survive; the dataset changed under it is refused at the end, the previous
  // report kept.
  std::string slow = " --controller 'slow=exec:python3 " +
                     source_path("tests/plugins/misbehaving_controller.py") + " slow'";
  // (until the slow controller's first run has started in the staging folder: bench holds the
  // lock and has checked the dataset)
  auto wait_for_staging = [&] {
    for (int k = 0; k < 400; ++k) {
      for (const auto& e : fs::directory_iterator(dir_->path()))
        if (e.path().filename().string().rfind(".verified.partial-", 0) == 0 &&
            fs::exists(e.path() / "logs" / "slow"))
          return;
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
  };
  std::thread first([&] {
    auto r = run_command(bench_on(report, slow));
    EXPECT_EQ(r.exit_code, 0) << r.output;
  });
  wait_for_staging();
  auto second = run_command(bench_on(report, " --controller gradient"));
  EXPECT_EQ(second.exit_code, 1) << second.output;
  EXPECT_NE(second.output.find("another autogdm bench is writing this report"), std::string::npos)
      << second.output;
  std::ofstream(report + "/PLANTED.txt") << "not bench's\n";
  first.join();
  EXPECT_FALSE(fs::exists(report + "/PLANTED.txt"));
  EXPECT_TRUE(fs::exists(report + "/summary.json"));
  EXPECT_NE(read_text(report + "/runs.csv").find("slow,"), std::string::npos);
  std::string before = read_text(report + "/runs.csv");
  std::thread changing([&] {
    auto r = run_command(bench_on(report, slow));
    EXPECT_EQ(r.exit_code, 1) << r.output;
    EXPECT_NE(r.output.find("it changed during the run"), std::string::npos) << r.output;
  });
  wait_for_staging();
  fs::copy_file(d / "env-a" / "gas.h5", d / "env-b" / "gas.h5",
                fs::copy_options::overwrite_existing);
  changing.join();
  EXPECT_EQ(read_text(report + "/runs.csv"), before);  // the previous report, whole
  // A folder that is not a report is not bench's to replace.
  fs::create_directories(out("not-a-report"));
  std::ofstream(out("not-a-report") + "/notes.txt") << "mine\n";
  auto mine = run_command(bench_on(out("not-a-report"), " --controller gradient"));
  EXPECT_EQ(mine.exit_code, 1) << mine.output;
  EXPECT_NE(mine.output.find("is not a bench report"), std::string::npos) << mine.output;
  EXPECT_EQ(read_text(out("not-a-report") + "/notes.txt"), "mine\n");
}

// Ctrl-C: SIGINT reaches bench (the plug-ins run in process groups of their own); bench ends and
// every plug-in process goes with it, hung ones included.
TEST_F(BenchDataset, InterruptingBenchLeavesNoPluginRunning) {
  // Names of their own, so that other tests' plug-ins running alongside are not counted.
  std::string lib = out("interrupt-hang") + "/libinterrupt_hang.so";
  std::filesystem::create_directories(out("interrupt-hang"));
  std::filesystem::copy_file(plugin("misbehaving_controller_2"), lib);
  std::string args = "--out " + out("interrupted") + " --step-timeout 100 --run-timeout 1000";
  args += " --controller lib-hang=lib:" + lib;
  args += " --controller 'exec-hang=exec:python3 " +
          source_path("tests/plugins/misbehaving_controller.py") + " hang interrupted'";
  auto r = run_command("timeout -s INT 4 " + bench(args));
  EXPECT_NE(r.exit_code, 0) << r.output;
  std::string left;
  for (int tries = 0; tries < 50; ++tries) {
    left = run_command(
               "pgrep -f 'libinterrupt_han[g]|misbehaving_controller[.]py hang interrupted' "
               "|| true")
               .output;
    if (left.find_first_of("0123456789") == std::string::npos) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(left.find_first_of("0123456789"), std::string::npos) << left;
}

TEST_F(BenchDataset, ResultsDoNotDependOnTheThreadCount) {
  std::string a = out("threads1"), b = out("threads2");
  std::string controllers = " --controller sniffy-bug:evolved --controller gradient --quiet";
  ASSERT_EQ(run_command(bench("--threads 1 --tracks all --out " + a + controllers)).exit_code, 0);
  ASSERT_EQ(run_command(bench("--threads 2 --tracks all --out " + b + controllers)).exit_code, 0);
  EXPECT_EQ(read_text(a + "/runs.csv"), read_text(b + "/runs.csv"));
  // --tracks all: every run's tracks, a point every 0.2 s and one at the end of the 20 s run.
  std::string tracks = read_text(a + "/tracks.csv");
  EXPECT_EQ(tracks, read_text(b + "/tracks.csv"));
  size_t rows = size_t(std::count(tracks.begin(), tracks.end(), '\n')) - 1;
  EXPECT_EQ(rows, 2u /*controllers*/ * 2 /*environments*/ * 2 /*repeats*/ * 3 /*agents*/ * 101);
  EXPECT_NE(tracks.find(",20,"), std::string::npos);
  Json ja = read_json_file(a + "/summary.json"), jb = read_json_file(b + "/summary.json");
  EXPECT_EQ(ja["controllers"][0]["metrics"], jb["controllers"][0]["metrics"]);
  EXPECT_EQ(ja["comparisons"], jb["comparisons"]);
}

// --lib-isolation none (a function call per step, trusted plug-ins) flies exactly as the default
// host process does; a misbehaving plug-in still fails its runs by its own error.
TEST_F(BenchDataset, LibIsolationNoneGivesTheSameRunsInProcess) {
  std::string a = out("isolated"), b = out("in-process");
  std::string spec =
      " --controller lib:" + std::string(AUTOGDM_EXAMPLE_PLUGINS) +
      "/libspiral_controller.so --controller lib-error=lib:" + plugin("misbehaving_controller_3") +
      " --quiet";
  ASSERT_EQ(run_command(bench("--out " + a + spec)).exit_code, 3);
  ASSERT_EQ(run_command(bench("--lib-isolation none --out " + b + spec)).exit_code, 3);
  EXPECT_EQ(read_text(a + "/runs.csv"), read_text(b + "/runs.csv"));
  // The host's messages through the pipes alone (no shared memory): the same runs.
  std::string c = out("pipes");
  ASSERT_EQ(run_command("AUTOGDM_PLUGIN_PIPES=1 " + bench("--out " + c + spec)).exit_code, 3);
  EXPECT_EQ(read_text(a + "/runs.csv"), read_text(c + "/runs.csv"));
  EXPECT_NE(read_text(b + "/runs.csv").find("returned 7: sensor model exploded"),
            std::string::npos);
  auto r = run_command(bench("--lib-isolation nope --out " + out("x") + spec));
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("--lib-isolation must be"), std::string::npos) << r.output;
}

TEST_F(BenchDataset, ControllersStartFromTheSameSpawns) {
  std::string report = out("spawns");
  ASSERT_EQ(run_command(bench("--out " + report + " --controller pso --controller ecoli --quiet"))
                .exit_code,
            0);
  std::istringstream csv(read_text(report + "/runs.csv"));
  std::string line;
  std::getline(csv, line);
  std::map<std::string, std::set<std::string>> spawns;  // env/repeat/agent -> spawn columns
  while (std::getline(csv, line)) {
    std::vector<std::string> f;
    std::stringstream fields(line);
    for (std::string x; std::getline(fields, x, ',');) f.push_back(x);
    spawns[f[1] + "/" + f[2] + "/" + f[3]].insert(f[20] + "," + f[21] + "," + f[22]);
  }
  ASSERT_EQ(spawns.size(), 2u * 2 * 3);
  for (const auto& [run, distinct] : spawns) EXPECT_EQ(distinct.size(), 1u) << run;
}

TEST_F(BenchDataset, BadInputStopsWithAClearMessageAndNoReport) {
  auto fails = [&](const std::string& args, const std::string& expected) {
    auto r = run_command("autogdm bench " + args);
    EXPECT_EQ(r.exit_code, 1) << args << "\n" << r.output;
    EXPECT_NE(r.output.find(expected), std::string::npos) << args << "\n" << r.output;
  };
  std::string report = out("bad");
  fails("--dataset " + data() + " --out " + report + " --controller sniffy-bugg",
        "'sniffy-bugg' is not a built-in controller");
  fails("--dataset " + data() + " --out " + report + " --controller sniffy-bug:evolvd",
        "'evolvd' is neither a parameter file (.json) nor a preset of sniffy-bug (evolved, manual, "
        "no-doping)");
  fails("--dataset " + data() + " --out " + report + " --controller pso --controller pso",
        "its label 'pso' is taken");
  fails("--dataset " + data() + " --out " + report +
            " --controller lib:" + plugin("wrong_abi_controller"),
        "built for controller ABI version 2, this autogdm speaks version 1");
  fails("--dataset " + data() + " --out " + report + " --controller lib:/no/such.so",
        "/no/such.so: no such controller");
  fails("--dataset " + out("nowhere") + " --out " + report + " --controller pso",
        "no such dataset");
  fails("--dataset " + data() + " --controller pso", "--out is required");
  // Values that would make a run meaningless or endless are refused before any run.
  fails("--dataset " + data() + " --out " + report + " --controller pso --bootstrap -5",
        "--bootstrap -5 is out of range: allowed is 10 to 10000000");
  fails("--dataset " + data() + " --out " + report + " --controller pso --speed 1e30",
        "--speed 1e+30 is out of range: allowed is > 0 and <= 50");
  fails("--dataset " + data() + " --out " + report +
            " --controller pso --run-length 100000 --dt 0.001",
        "is 1e+08 steps per run; at most 1e7");
  fails("--dataset " + data() + " --out " + report + " --controller pso --track-dt 1e-5",
        "points per agent and run; at most 1e6");
  fails("--dataset " + data() + " --out " + report + " --controller pso --run-length 1e12",
        "--run-length 1e+12 is out of range: allowed is > 0 and <= 100000");
  {
    std::ofstream params(out("params.json"));
    params << R"({"w": 0.3, "phi": 1})";
  }
  fails(
      "--dataset " + data() + " --out " + report + " --controller sniffy-bug:" + out("params.json"),
      "'phi' is not a parameter of this controller");
  {
    std::ofstream config(out("bench.yaml"));
    config << "bench:\n  repeats: 2\n  controllers: [pso]\n";
  }
  fails("--config " + out("bench.yaml") + " --dataset " + data() + " --out " + report,
        "'controllers' is not an option of stage bench (did you mean 'controller'?)");
  // A truncated gas.h5 is named before any run starts.
  TempDir broken;
  write_synthetic_environment(broken / "env-x", {});
  std::filesystem::resize_file(broken / "env-x" / "gas.h5", 5000);
  fails("--dataset " + broken.path().string() + " --out " + report + " --controller pso",
        "env-x/gas.h5");
  EXPECT_FALSE(std::filesystem::exists(report));
}

TEST_F(BenchDataset, AConfigFileListsControllers) {
  std::string report = out("config");
  {
    std::ofstream config(out("ok.yaml"));
    config << "bench:\n  repeats: 1\n  controller: [pso, 'walker=random-walker']\n  quiet: true\n";
  }
  auto r = run_command("autogdm bench --config " + out("ok.yaml") + " --dataset " + data() +
                       " --out " + report + " --run-length 10 --bootstrap 100");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  Json summary = read_json_file(report + "/summary.json");
  ASSERT_EQ(summary["controllers"].size(), 2u);
  EXPECT_EQ(summary["controllers"][1]["label"], "walker");
  EXPECT_EQ(summary["controllers"][1]["runs"], 2);
  EXPECT_EQ(summary["options"]["repeats"], 1);
}

}  // namespace
}  // namespace autogdm

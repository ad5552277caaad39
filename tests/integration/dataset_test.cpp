// autogdm dataset with real OpenFOAM on tiny environments: build, SIGKILL and resume, verify,
// a flipped byte, publish and unpack with tar, a failing environment, a plan that does not match.
#include "dataset.hpp"

#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/json_file.hpp"
#include "autogdm/formats/sha256.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::read_text;
using test::run_command;
using test::TempDir;

std::string tiny() {
  return std::string(AUTOGDM_SOURCE_DIR) + "/datasets/presets/tiny.yaml";
}

TEST(Dataset, KilledMidwayResumesWithoutRecomputingAndVerifies) {
  TempDir dir;
  std::string d = (dir / "set").string();
  std::string build =
      "autogdm dataset build --out " + d + " --count 3 --seed 11 --config " + tiny() + " --jobs 1";
  ASSERT_EQ(run_command(build + " > " + (dir / "first.log").string() + " 2>&1 & echo $! > " +
                        (dir / "pid").string())
                .exit_code,
            0);
  std::string pid = read_text(dir / "pid");
  pid.erase(pid.find_last_not_of("\n ") + 1);
  bool first_done = false;
  for (int k = 0; k < 1200 && !first_done; ++k) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    try {
      first_done = std::filesystem::exists(d + "/.build/env-0000.json") &&
                   read_json_file(d + "/.build/env-0000.json")["status"] == "done";
    } catch (const Error&) {
    }
  }
  ASSERT_TRUE(first_done) << read_text(dir / "first.log");
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // into the second environment
  run_command("kill -9 " + pid);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_FALSE(std::filesystem::exists(d + "/manifest.json") &&
               read_json_file(d + "/manifest.json")["done"] == 3);
  std::string gas = d + "/env-0000/gas.h5";
  auto mtime = std::filesystem::last_write_time(gas);
  std::string sha = sha256_file_hex(gas);

  auto rerun = run_command(build);
  ASSERT_EQ(rerun.exit_code, 0) << rerun.output;
  EXPECT_NE(rerun.output.find("1 environments already done, left as they are"), std::string::npos)
      << rerun.output;
  EXPECT_EQ(std::filesystem::last_write_time(gas), mtime);
  EXPECT_EQ(sha256_file_hex(gas), sha);
  Json m = read_json_file(d + "/manifest.json");
  EXPECT_EQ(m["done"], 3);
  EXPECT_EQ(m["environments"][1]["status"], "done");
  EXPECT_GT(m["environments"][2]["stage_seconds"]["solve"].get<double>(), 0);
  EXPECT_GT(m["environments"][2]["files"].size(), 10u);
  EXPECT_FALSE(m["versions"]["openfoam"].get<std::string>().empty());
  EXPECT_TRUE(std::filesystem::exists(d + "/contact_sheet.png"));
  EXPECT_NE(read_text(d + "/README.md").find("autogdm dataset build --out"), std::string::npos);
  // Flow verdicts are counted, in the manifest and on the card.
  int states = 0;
  for (const auto& [state, n] : m["solve_states"].items()) states += n.get<int>();
  EXPECT_EQ(states, 3) << m["solve_states"].dump();
  EXPECT_NE(read_text(d + "/README.md").find("Flow verdicts of the complete ones: "),
            std::string::npos);
  auto verify = run_command("autogdm dataset verify " + d);
  EXPECT_EQ(verify.exit_code, 0) << verify.output;

  // A flipped byte in one gas.h5: verify names that file.
  std::string victim = d + "/env-0001/gas.h5";
  {
    std::fstream f(victim, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(std::filesystem::file_size(victim) / 2));
    char c;
    f.read(&c, 1);
    f.seekp(-1, std::ios::cur);
    c = char(c ^ 0x40);
    f.write(&c, 1);
  }
  verify = run_command("autogdm dataset verify " + d);
  EXPECT_EQ(verify.exit_code, 1);
  EXPECT_NE(verify.output.find("BAD " + victim + ": SHA-256 differs"), std::string::npos)
      << verify.output;
  EXPECT_EQ(verify.output.find("env-0002/gas.h5"), std::string::npos) << verify.output;
  // It also refuses to publish.
  auto refused = run_command("autogdm dataset publish " + d + " --out " + (dir / "pub").string());
  EXPECT_EQ(refused.exit_code, 1);
  EXPECT_NE(refused.output.find("does not verify"), std::string::npos);
}

// Issue 30 item 1: the CFD process count is part of the recipe (solve np, 2 by default), so the
// same environments built one at a time and two at once have the same wind and gas, value for
// value (before, each solve got cores / jobs processes, and np 1 and np 2 differ).
TEST(Dataset, TheJobCountDoesNotChangeAnEnvironment) {
  TempDir dir;
  std::string a = (dir / "one").string(), b = (dir / "two").string();
  for (auto [out, jobs] : {std::pair{a, "1"}, std::pair{b, "2"}}) {
    auto r = run_command("autogdm dataset build --out " + out + " --count 2 --seed 5 --config " +
                         tiny() + " --jobs " + jobs + " --quiet");
    ASSERT_EQ(r.exit_code, 0) << r.output;
    EXPECT_EQ(read_json_file(out + "/dataset.json")["solver_cores"], 2) << out;
  }
  int arrays = 0;
  for (const char* env : {"env-0000", "env-0001"}) {
    for (const char* field : {"gas.h5", "wind.h5"}) {
      FieldFile fa(a + "/" + env + "/" + field), fb(b + "/" + env + "/" + field);
      ASSERT_EQ(fa.frame_count(), fb.frame_count()) << env << " " << field;
      EXPECT_EQ(fa.times(), fb.times());
      for (size_t k = 0; k < fa.frame_count(); ++k) {
        EXPECT_EQ(fa.read_frame(k), fb.read_frame(k)) << env << " " << field << " frame " << k;
        ++arrays;
      }
    }
  }
  EXPECT_GT(arrays, 4);
}

// Issue 30 item 4: publish streams each file (no file is read whole into memory) and writes sizes
// past ustar's 8 GiB in GNU base-256, so a 9 GiB file (sparse here) comes back whole: tar lists
// its size, its last bytes are the file's, and the file after it is intact.
TEST(Dataset, AFileOf9GiBRoundTripsThroughThePublishedArchive) {
  TempDir dir;
  const std::string big = (dir / "big.bin").string(), small = (dir / "small.txt").string();
  const off_t size = off_t(9) << 30;
  {
    std::ofstream(small) << "after the big one\n";
    std::ofstream f(big, std::ios::binary);
  }
  ASSERT_EQ(truncate(big.c_str(), size - 16), 0);
  {
    std::ofstream f(big, std::ios::binary | std::ios::app);
    f << "autogdm-the-end!";
  }
  struct stat st {};
  ASSERT_EQ(stat(big.c_str(), &st), 0);
  if (st.st_size != size || off_t(st.st_blocks) * 512 > (off_t(1) << 30)) {
    GTEST_SKIP() << "this file system does not keep a 9 GiB file sparse: the round trip would "
                    "write 9 GiB";
  }
  const std::string archive = (dir / "set.tar.zst").string();
  write_tar_zstd(archive, {{big, "set/big.bin"}, {small, "set/small.txt"}}, 1);
  EXPECT_LT(std::filesystem::file_size(archive), size_t(64) << 20);
  // tar reads the first header's size (base-256) as 9 GiB...
  auto listed = run_command("zstd -dc " + archive + " | head -c 512 | tar -tvf - 2>&1");
  EXPECT_NE(listed.output.find(std::to_string(size)), std::string::npos) << listed.output;
  EXPECT_NE(listed.output.find("set/big.bin"), std::string::npos) << listed.output;
  // ... and in one pass through the whole archive, the big file's end, then the small file.
  auto tail = run_command("zstd -dc " + archive + " | tar -xOf - | tail -c 34");
  EXPECT_EQ(tail.output, "autogdm-the-end!after the big one\n");
}

TEST(Dataset, PublishedArchiveUnpacksToADatasetThatVerifiesAndBenches) {
  TempDir dir;
  std::string d = (dir / "tinyset").string();
  auto b = run_command("autogdm dataset build --out " + d + " --count 2 --seed 3 --config " +
                       tiny() + " --jobs 2 --quiet");
  ASSERT_EQ(b.exit_code, 0) << b.output;
  auto p = run_command("autogdm dataset publish " + d + " --out " + (dir / "pub").string());
  ASSERT_EQ(p.exit_code, 0) << p.output;
  EXPECT_TRUE(std::filesystem::exists(dir / "pub" / "tinyset.README.md"));
  std::string unpack = (dir / "download").string();
  std::filesystem::create_directories(unpack);
  auto check =
      run_command("cd " + (dir / "pub").string() + " && sha256sum -c tinyset.tar.zst.sha256");
  EXPECT_EQ(check.exit_code, 0) << check.output;
  auto x =
      run_command("tar --zstd -xf " + (dir / "pub" / "tinyset.tar.zst").string() + " -C " + unpack);
  ASSERT_EQ(x.exit_code, 0) << x.output;
  EXPECT_FALSE(
      std::filesystem::exists(unpack + "/tinyset/env-0000/cfd"));  // the solver's copy stays
  auto v = run_command("autogdm dataset verify " + unpack + "/tinyset");
  EXPECT_EQ(v.exit_code, 0) << v.output;
  auto bench =
      run_command("autogdm bench --dataset " + unpack +
                  "/tinyset --controller random-walker --out " + (dir / "rep").string() +
                  " --repeats 1 --run-length 10 --spawn-min-source 1.2 --spawn-min-gap 0.6 "
                  "--spawn-clearance 0.3 "
                  "--bootstrap 10 --quiet");
  ASSERT_EQ(bench.exit_code, 0) << bench.output;
  EXPECT_EQ(read_json_file(dir / "rep" / "summary.json")["environments"].size(), 2u);
}

TEST(Dataset, AFailingEnvironmentIsRecordedWithItsReasonAfterRetries) {
  TempDir dir;
  {
    std::ofstream config(dir / "slow.yaml");
    config << read_text(tiny()) << "solve:\n  step_budget_s: 0.05\n";
  }
  std::string d = (dir / "set").string();
  auto r = run_command("autogdm dataset build --out " + d +
                       " --count 1 --seed 2 --retries 1 --quiet --config " +
                       (dir / "slow.yaml").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  Json m = read_json_file(d + "/manifest.json");
  EXPECT_EQ(m["failed"], 1);
  const Json& e = m["environments"][0];
  EXPECT_EQ(e["status"], "failed");
  EXPECT_EQ(e["attempts"], 2);
  EXPECT_NE(e["failure"].get<std::string>().find("stage solve failed"), std::string::npos)
      << e.dump();
  EXPECT_NE(read_text(d + "/env-0000/logs/run.log").find("attempt 2"), std::string::npos);
  // Another seed into the same folder is refused rather than mixed in.
  auto other =
      run_command("autogdm dataset build --out " + d + " --count 1 --seed 9 --config " + tiny());
  EXPECT_EQ(other.exit_code, 1);
  EXPECT_NE(other.output.find("built with another seed, preset or config"), std::string::npos)
      << other.output;
}

TEST(Dataset, RequireConvergedRetriesAndFailsFlowsThatAreNot) {
  // A field tolerance no flow meets within 50 iterations: every attempt ends capped.
  TempDir dir;
  {
    std::ofstream config(dir / "strict.yaml");
    config << read_text(tiny())
           << "solve:\n  field_tolerance: 1e-12\n  iterations: 50\n  unsteady_after: 1000\n";
  }
  std::string d = (dir / "set").string();
  auto r = run_command("autogdm dataset build --out " + d +
                       " --count 1 --seed 2 --retries 1 --quiet --require-converged --config " +
                       (dir / "strict.yaml").string());
  EXPECT_EQ(r.exit_code, 3) << r.output;
  Json m = read_json_file(d + "/manifest.json");
  const Json& e = m["environments"][0];
  EXPECT_EQ(e["status"], "failed");
  EXPECT_EQ(e["attempts"], 2);
  EXPECT_NE(e["failure"].get<std::string>().find("not converged (capped"), std::string::npos)
      << e.dump();
}

TEST(Dataset, AConfigTypoStopsTheBuildBeforeAnyEnvironment) {
  TempDir dir;
  {
    std::ofstream config(dir / "typo.yaml");
    config << "envgen:\n  size: 4x3\n  romos: 1\n";
  }
  std::string d = (dir / "set").string();
  auto r = run_command("autogdm dataset build --out " + d + " --count 3 --config " +
                       (dir / "typo.yaml").string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find(
                "typo.yaml:3: 'romos' is not an option of stage envgen (did you mean 'rooms'?)"),
            std::string::npos)
      << r.output;
  EXPECT_FALSE(std::filesystem::exists(d + "/env-0000"));
}

TEST(Dataset, VerifyNamesWhatIsMissing) {
  TempDir dir;
  auto r = run_command("autogdm dataset verify " + dir.path().string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("manifest.json: missing"), std::string::npos) << r.output;
  // A truncated manifest, and one of a newer format.
  { std::ofstream(dir / "manifest.json") << "{\"format\": \"autogdm.dataset\", \"envir"; }
  r = run_command("autogdm dataset verify " + dir.path().string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("BAD " + (dir / "manifest.json").string()), std::string::npos)
      << r.output;
  {
    std::ofstream(dir / "manifest.json") << R"({"format": "autogdm.dataset", "format_version": 7})";
  }
  r = run_command("autogdm dataset verify " + dir.path().string());
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.output.find("format version 7 is newer"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace autogdm

// Issue 30 item 4: solve's commit, killed after each of its steps, leaves the previous case and
// wind.h5 or the new ones, each pair complete, once the next solve has recovered; wind.h5 itself
// is a complete file (the old or the new) at every point.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include "solve_stage.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

namespace fs = std::filesystem;

void put(const fs::path& file, const std::string& text) {
  fs::create_directories(file.parent_path());
  std::ofstream(file) << text;
}

// A folder as a solve leaves it just before its commit: the previous pair in place, the new one
// staged.
void stage(const fs::path& dir) {
  fs::remove_all(dir);
  put(dir / "cfd" / "system" / "controlDict", "old case");
  put(dir / "wind.h5", "old wind");
  put(dir / "wind.xdmf", "old sidecar");
  put(dir / "cfd.new" / "system" / "controlDict", "new case");
  put(dir / "wind.new" / "wind.h5", "new wind");
  put(dir / "wind.new" / "wind.xdmf", "new sidecar");
}

std::string text(const fs::path& file) {
  return fs::exists(file) ? test::read_text(file) : "(missing)";
}

TEST(SolveCommit, AKillAfterAnyStepLeavesTheOldPairOrTheNewOneComplete) {
  test::TempDir tmp;
  const fs::path dir = tmp / "env";
  int saw_old = 0, saw_new = 0;
  for (int step = 0; step <= 6; ++step) {
    stage(dir);
    pid_t child = fork();
    if (child == 0) {
      setenv("AUTOGDM_FAULT_SOLVE_COMMIT", std::to_string(step).c_str(), 1);
      commit_solve_outputs(dir);
      _exit(0);  // (step 6: killed at the very end)
    }
    int status = 0;
    ASSERT_EQ(waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL) << "step " << step;
    std::string wind = text(dir / "wind.h5");
    EXPECT_TRUE(wind == "old wind" || wind == "new wind") << "step " << step << ": " << wind;
    recover_solve_outputs(dir);  // what the next solve does first
    std::string c = text(dir / "cfd" / "system" / "controlDict");
    wind = text(dir / "wind.h5");
    std::string sidecar = text(dir / "wind.xdmf");
    bool old_pair = c == "old case" && wind == "old wind" && sidecar == "old sidecar";
    bool new_pair = c == "new case" && wind == "new wind" && sidecar == "new sidecar";
    EXPECT_TRUE(old_pair || new_pair) << "step " << step << ": case '" << c << "', wind '" << wind
                                      << "', sidecar '" << sidecar << "'";
    saw_old += old_pair;
    saw_new += new_pair;
    for (const char* left : {"cfd.new", "cfd.old", "wind.new", "solve.commit"})
      EXPECT_FALSE(fs::exists(dir / left)) << "step " << step << ": " << left << " left";
  }
  EXPECT_EQ(saw_old, 1);  // killed before the journal: undone
  EXPECT_EQ(saw_new, 6);  // after it: finished
  // Without a kill, and with no new case (--export-only): the wind alone is replaced.
  stage(dir);
  fs::remove_all(dir / "cfd.new");
  commit_solve_outputs(dir);
  EXPECT_EQ(text(dir / "cfd" / "system" / "controlDict"), "old case");
  EXPECT_EQ(text(dir / "wind.h5"), "new wind");
  // A folder an earlier version's kill left between its two renames (cfd.old/, no cfd/, no
  // journal): the previous case comes back instead of being deleted.
  fs::remove_all(dir);
  put(dir / "cfd.old" / "system" / "controlDict", "old case");
  put(dir / "cfd.new" / "system" / "controlDict", "half a case");
  put(dir / "wind.h5", "old wind");
  recover_solve_outputs(dir);
  EXPECT_EQ(text(dir / "cfd" / "system" / "controlDict"), "old case");
  EXPECT_FALSE(fs::exists(dir / "cfd.new"));
}

}  // namespace
}  // namespace autogdm

// Issue 18 item 5: a stage refuses an input that is not what the earlier stage recorded writing.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>

#include "autogdm/formats/error.hpp"
#include "autogdm/pipeline/stage.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {
namespace fs = std::filesystem;

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

// Two stages of a toy pipeline: "maker" writes part.txt, "user" reads it and writes out.txt.
Stage toy(const std::string& name, std::vector<fs::path> inputs, std::string output) {
  Stage s;
  s.name = name;
  s.summary = name;
  s.dir_option = "dir";
  s.declare = [](OptionSet& o) { o.declare({"dir", "folder", std::string(), true, true, false}); };
  s.resolve = [](OptionSet&) {};
  s.inputs = [inputs](const OptionSet&) { return inputs; };
  s.outputs = {output};
  s.run = [name, output](const fs::path& dir, const OptionSet&, Log&) {
    write(dir / output, name + " output\n");
    return Json::object();
  };
  return s;
}

void run(const Stage& s, const fs::path& dir) {
  OptionSet o(s.name);
  s.declare(o);
  o.set("dir", dir.string(), OptionSource::kCommandLine);
  Log log(s.name);
  run_stage(s, o, log);
}

TEST(StageInputs, AnInputThatIsNotWhatItsStageWroteIsRefusedNamingBoth) {
  test::TempDir tmp;
  fs::path dir = tmp.path() / "env";
  Stage maker = toy("maker", {}, "part.txt");
  Stage user = toy("user", {"part.txt"}, "out.txt");
  run(maker, dir);
  run(user, dir);  // as written: accepted
  write(dir / "out.txt", "kept\n");
  for (const std::string& changed : {std::string("maker out"), std::string(), std::string("x")}) {
    write(dir / "part.txt", changed);  // truncated, emptied, replaced
    try {
      run(user, dir);
      ADD_FAILURE() << "accepted a changed part.txt";
    } catch (const Error& e) {
      std::string m = e.what();
      EXPECT_NE(m.find((dir / "part.txt").string() + ": is not what stage maker wrote"),
                std::string::npos)
          << m;
      EXPECT_NE(m.find("autogdm maker " + dir.string()), std::string::npos) << m;
    }
    std::ifstream kept(dir / "out.txt");
    std::string text((std::istreambuf_iterator<char>(kept)), {});
    EXPECT_EQ(text, "kept\n");  // nothing of the refused run was written
  }
  // Made again by its stage: accepted again; the escape hatch accepts a changed one.
  run(maker, dir);
  run(user, dir);
  write(dir / "part.txt", "edited by hand\n");
  setenv("AUTOGDM_ACCEPT_CHANGED_INPUTS", "1", 1);
  EXPECT_NO_THROW(run(user, dir));
  unsetenv("AUTOGDM_ACCEPT_CHANGED_INPUTS");
  // A file no stage recorded (an imported image) is not checked.
  Stage importer = toy("importer", {"own.txt"}, "imported.txt");
  write(dir / "own.txt", "a user's file\n");
  EXPECT_NO_THROW(run(importer, dir));
}

// Issue 18: two autogdm processes on one folder would interleave their writes; the second stops.
TEST(StageInputs, ASecondProcessOnTheSameFolderStopsAtOnce) {
  test::TempDir tmp;
  fs::path dir = tmp.path() / "env";
  Stage maker = toy("maker", {}, "part.txt");
  run(maker, dir);
  // Another process's lock: the same flock from another open file description.
  int other = open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  ASSERT_GE(other, 0);
  ASSERT_EQ(flock(other, LOCK_EX | LOCK_NB), 0);
  try {
    run(maker, dir);
    ADD_FAILURE() << "ran while another process held the folder";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("another autogdm process is working on this folder"),
              std::string::npos)
        << e.what();
  }
  close(other);  // the other process ended
  EXPECT_NO_THROW(run(maker, dir));
  // Re-entrant within one process: `autogdm run` holds it while its stages take it again.
  FolderLock outer(dir);
  EXPECT_NO_THROW(run(maker, dir));
}

}  // namespace
}  // namespace autogdm

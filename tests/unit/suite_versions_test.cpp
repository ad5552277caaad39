// Issue 30 item 2: a suite file never changes under the same version. Each file in
// datasets/suites is checked against tests/fixtures/suite_versions.txt, the SHA-256 recorded for
// its name and version: an edit without a version bump, or a new version not recorded, fails.
#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>

#include "suite.hpp"

namespace autogdm {
namespace {

namespace fs = std::filesystem;

TEST(Suites, EveryFileIsARecordedVersion) {
  const fs::path list = fs::path(AUTOGDM_SOURCE_DIR) / "tests" / "fixtures" / "suite_versions.txt";
  std::ifstream in(list);
  ASSERT_TRUE(in) << list;
  std::map<std::pair<std::string, int>, std::string> recorded;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string name, sha;
    int version = -1;
    ASSERT_TRUE(words >> name >> version >> sha) << list << ": " << line;
    auto [it, fresh] = recorded.insert({{name, version}, sha});
    EXPECT_TRUE(fresh) << list << ": " << name << " version " << version << " twice";
  }
  int checked = 0;
  for (const auto& entry :
       fs::directory_iterator(fs::path(AUTOGDM_SOURCE_DIR) / "datasets" / "suites")) {
    if (entry.path().extension() != ".yaml") continue;
    Suite s = load_suite(entry.path().string());
    auto it = recorded.find({s.name, s.version});
    ASSERT_NE(it, recorded.end()) << entry.path() << ": suite " << s.name << " version "
                                  << s.version << " is not recorded; add '" << s.name << " "
                                  << s.version << " " << s.sha256 << "' to " << list;
    EXPECT_EQ(it->second, s.sha256)
        << entry.path() << " changed without a new version: suite " << s.name << " version "
        << s.version << " was published with SHA-256 " << it->second
        << "; bump its version and record the new one";
    ++checked;
  }
  EXPECT_GE(checked, 3);
}

}  // namespace
}  // namespace autogdm

#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"
#include "autogdm/pipeline/log.hpp"
#include "autogdm/pipeline/option_set.hpp"

namespace autogdm {

// A pipeline stage, PDAL-style: a name, its options declared in one place, and one run.
// Stages talk only through the environment folder; each writes its outputs atomically and the
// stage runner records what it did in env.json under "stages".<name>.
struct Stage {
  std::string name;
  std::string summary;
  std::string dir_option;  // the option holding the environment folder
  std::function<void(OptionSet&)> declare;
  // Applies preset defaults and checks the options together; throws on impossible combinations.
  std::function<void(OptionSet&)> resolve;
  // Files read, relative to the folder or absolute (a user's image).
  std::function<std::vector<std::filesystem::path>(const OptionSet&)> inputs;
  std::vector<std::string> outputs;  // files written, relative to the folder
  // Writes the outputs; returns the result record (figures a person or a later stage wants).
  std::function<Json(const std::filesystem::path& dir, const OptionSet&, Log&)> run;
};

inline constexpr const char* kEnvFileName = "env.json";
inline constexpr int kEnvFormatVersion = 1;

std::filesystem::path stage_dir(const Stage& stage, const OptionSet& options);
// An exclusive lock on an environment folder (flock on the folder itself, so nothing is added to
// it), held while a stage or `autogdm run` works there: a second autogdm process on the same
// folder stops at once with a message instead of interleaving writes. Re-entrant within a
// process; released when the holder ends, however it ends. The folder must exist.
class FolderLock {
 public:
  explicit FolderLock(const std::filesystem::path& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  std::string key_;
};

// Throws Error naming the file and the stage that wrote it when an input that env.json records as
// an earlier stage's output no longer has the recorded SHA-256 (truncated, edited, another
// environment's). AUTOGDM_ACCEPT_CHANGED_INPUTS=1 in the environment skips the check.
void check_inputs_against_record(const Stage& stage, const OptionSet& options);
// The record in DIR/env.json that lists INPUT (relative to DIR) among its outputs: a stage's name,
// "import" for an imported environment, or empty when nothing vouches for the file (no env.json,
// a wiped one, a file put there by hand). A record named EXCEPT (the asking stage) does not count.
std::string recorded_writer(const std::filesystem::path& dir, const std::string& input,
                            const std::string& except = {});
// Runs the stage (after check_inputs_against_record) and records it in env.json. The folder is
// created if missing.
Json run_stage(const Stage& stage, const OptionSet& options, Log& log);
// True when env.json records this stage with the same options and inputs and every recorded
// output is still present with its recorded checksum.
bool stage_up_to_date(const Stage& stage, const OptionSet& options, std::string* why = nullptr);
// The stage's record in DIR/env.json, or null.
Json stage_record(const std::filesystem::path& dir, const std::string& stage);

// main() of an autogdm-<stage> executable: parse, resolve, run, record; errors become a message
// and exit status 1 (2 for command-line errors).
int stage_main(const Stage& stage, int argc, char** argv);

}  // namespace autogdm

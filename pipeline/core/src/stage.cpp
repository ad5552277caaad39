#include "autogdm/pipeline/stage.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <iostream>
#include <map>
#include <mutex>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_file.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/sha256.hpp"
#include "autogdm/pipeline/environment.hpp"
#include "autogdm/pipeline/stage_catalog.hpp"
#include "autogdm/pipeline/version.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

Json load_env(const fs::path& dir) {
  return EnvironmentRecord::read(dir).json();
}

fs::path resolve_input(const fs::path& dir, const fs::path& input) {
  return input.is_absolute() ? input : dir / input;
}

// Everything a stage's result depends on besides its options: its input files and the records
// of the stages before it.
std::string input_fingerprint(const Stage& stage, const OptionSet& options, const Json& env) {
  fs::path dir = stage_dir(stage, options);
  std::string text;
  for (const fs::path& input : stage.inputs(options)) {
    fs::path path = resolve_input(dir, input);
    text += "file " + input.string() + " " +
            (fs::exists(path) ? sha256_file_hex(path) : std::string("missing")) + "\n";
  }
  if (env.contains("stages")) {
    for (const std::string& name : pipeline_stage_names()) {
      if (name == stage.name) break;
      if (!env["stages"].contains(name)) continue;
      const Json& record = env["stages"][name];
      text += "stage " + name + " " + record.value("options", Json()).dump() + " " +
              record.value("outputs", Json()).dump() + "\n";
    }
  }
  return sha256_hex(text);
}

}  // namespace

namespace {
std::mutex lock_mutex;
std::map<std::string, std::pair<int, int>> held_locks;  // folder -> (fd, holders)
}  // namespace

FolderLock::FolderLock(const fs::path& dir) {
  std::error_code ec;
  fs::path canonical = fs::canonical(dir, ec);
  key_ = ec ? fs::absolute(dir).lexically_normal().string() : canonical.string();
  std::lock_guard guard(lock_mutex);
  auto it = held_locks.find(key_);
  if (it != held_locks.end()) {
    ++it->second.second;
    return;
  }
  int fd = open(key_.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw Error(dir.string() + ": cannot open the folder: " + std::strerror(errno));
  if (flock(fd, LOCK_EX | LOCK_NB) != 0) {
    int error = errno;
    close(fd);
    if (error == EWOULDBLOCK)
      throw Error(dir.string() +
                  ": another autogdm process is working on this folder; wait for it to end (two "
                  "at once would interleave their writes)");
    throw Error(dir.string() + ": cannot lock the folder: " + std::strerror(error));
  }
  held_locks[key_] = {fd, 1};
}

FolderLock::~FolderLock() {
  std::lock_guard guard(lock_mutex);
  auto it = held_locks.find(key_);
  if (it == held_locks.end()) return;
  if (--it->second.second == 0) {
    close(it->second.first);  // releases the flock
    held_locks.erase(it);
  }
}

namespace {
// Every record in env.json that lists outputs: the stages' and an import's ("import").
std::vector<std::pair<std::string, const Json*>> output_records(const Json& env) {
  std::vector<std::pair<std::string, const Json*>> out;
  if (env.contains("stages") && env["stages"].is_object())
    for (const auto& [name, record] : env["stages"].items())
      if (record.is_object() && record.contains("outputs") && record["outputs"].is_object())
        out.emplace_back(name, &record["outputs"]);
  if (env.contains("import") && env["import"].is_object() && env["import"].contains("outputs") &&
      env["import"]["outputs"].is_object())
    out.emplace_back("import", &env["import"]["outputs"]);
  return out;
}
}  // namespace

std::string recorded_writer(const fs::path& dir, const std::string& input,
                            const std::string& except) {
  if (!fs::exists(dir / kEnvFileName)) return {};
  Json env = load_env(dir);
  for (const auto& [name, outputs] : output_records(env))
    if (name != except && outputs->contains(input)) return name;
  return {};
}

void check_inputs_against_record(const Stage& stage, const OptionSet& options) {
  fs::path dir = stage_dir(stage, options);
  if (!fs::exists(dir / kEnvFileName)) return;
  if (const char* accept = std::getenv("AUTOGDM_ACCEPT_CHANGED_INPUTS"); accept && *accept == '1')
    return;
  Json env = load_env(dir);
  const auto records = output_records(env);
  for (const fs::path& input : stage.inputs(options)) {
    if (input.is_absolute()) continue;  // a user's file (an imported image): nobody recorded it
    fs::path path = dir / input;
    if (!fs::exists(path)) continue;  // the stage itself says what is missing
    // The stages that recorded writing this file (normally one); it must be what one of them
    // wrote. A stage's own earlier record does not count for its inputs.
    std::vector<std::string> writers;
    bool matches = false;
    std::string actual;
    for (const auto& [name, outputs] : records) {
      if (name == stage.name || !outputs->contains(input.string())) continue;
      writers.push_back(name);
      if (actual.empty()) actual = sha256_file_hex(path);
      if ((*outputs)[input.string()] == actual) matches = true;
    }
    if (writers.empty() || matches) continue;
    const std::string& writer = writers.front();
    const std::string again = writer == "import" ? "import it again (`autogdm import`)"
                                                 : "run `autogdm " + writer + " " + dir.string() +
                                                       "` (or `autogdm run " + dir.string() +
                                                       "`) to make it again";
    throw Error(path.string() + ": is not what " +
                (writer == "import" ? std::string("the import") : "stage " + writer) +
                " wrote (its SHA-256 differs from the one in " + (dir / kEnvFileName).string() +
                "): changed, damaged or copied from elsewhere since; " + again +
                ", or set AUTOGDM_ACCEPT_CHANGED_INPUTS=1 to use it as it is");
  }
}

fs::path stage_dir(const Stage& stage, const OptionSet& options) {
  return fs::path(options.get<std::string>(stage.dir_option));
}

Json stage_record(const fs::path& dir, const std::string& stage) {
  Json env = load_env(dir);
  if (env.contains("stages") && env["stages"].contains(stage)) return env["stages"][stage];
  return nullptr;
}

bool stage_up_to_date(const Stage& stage, const OptionSet& options, std::string* why) {
  auto say = [why](const std::string& reason) {
    if (why) *why = reason;
    return false;
  };
  fs::path dir = stage_dir(stage, options);
  if (!fs::exists(dir / kEnvFileName)) return say("no env.json yet");
  Json env = load_env(dir);
  if (!env.contains("stages") || !env["stages"].contains(stage.name)) return say("never ran");
  const Json& record = env["stages"][stage.name];
  if (record.value("options", Json()) != options.to_json()) return say("options changed");
  if (record.value("input_fingerprint", "") != input_fingerprint(stage, options, env)) {
    return say("inputs changed");
  }
  for (const std::string& output : stage.outputs) {
    fs::path path = dir / output;
    if (!fs::exists(path)) return say(output + " is missing");
    if (record["outputs"].value(output, "") != sha256_file_hex(path)) {
      return say(output + " differs from what this stage wrote");
    }
  }
  return true;
}

namespace {

Json run_stage_logged(const Stage& stage, const OptionSet& options, Log& log, const fs::path& dir) {
  check_inputs_against_record(stage, options);
  Json result = stage.run(dir, options, log);

  Json env = load_env(dir);
  env["format"] = "autogdm-environment";
  env["format_version"] = kEnvFormatVersion;
  env["tool"] = {{"name", "autogdm"}, {"version", kAutogdmVersion}};
  Json record;
  record["options"] = options.to_json();
  record["explicit"] = options.explicit_names();
  record["input_fingerprint"] = input_fingerprint(stage, options, env);
  record["outputs"] = Json::object();
  for (const std::string& output : stage.outputs) {
    fs::path path = dir / output;
    if (!fs::exists(path)) {
      throw Error("internal: stage " + stage.name + " did not write " + path.string());
    }
    record["outputs"][output] = sha256_file_hex(path);
  }
  record["result"] = result;
  env["stages"][stage.name] = record;
  write_json_file(dir / kEnvFileName, env);
  log.info("done in " + format_significant(log.elapsed_s(), 3) + " s");
  return result;
}

}  // namespace

Json run_stage(const Stage& stage, const OptionSet& options, Log& log) {
  fs::path dir = stage_dir(stage, options);
  fs::create_directories(dir);
  FolderLock lock(dir);
  log.open_file(dir / "logs" / (stage.name + ".log"));
  try {
    return run_stage_logged(stage, options, log, dir);
  } catch (const std::exception& e) {
    log.error_to_file(e.what());
    throw;
  }
}

int stage_main(const Stage& stage, int argc, char** argv) {
  std::string program = "autogdm-" + stage.name;
  try {
    OptionSet options(stage.name);
    stage.declare(options);
    if (!options.parse_command_line(argc, argv, stage.summary)) return 0;
    stage.resolve(options);
    Log log(stage.name);
    run_stage(stage, options, log);
    return 0;
  } catch (const std::exception& e) {
    std::cerr << program << ": error: " << e.what() << '\n';
    if (hdf5_writer_left_open()) exit_without_hdf5_shutdown(1);
    return 1;
  }
}

}  // namespace autogdm

// autogdm: the git-style front. `autogdm STAGE ARGS...` executes autogdm-STAGE (next to this
// executable first, then on PATH); `autogdm run` drives all stages in-process.
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "autogdm/pipeline/stage_catalog.hpp"
#include "autogdm/pipeline/version.hpp"
#include "run_command.hpp"
#include "stage_registry.hpp"

namespace fs = std::filesystem;

namespace {

void print_help() {
  std::cout << "autogdm " << autogdm::kAutogdmVersion
            << ": CFD-based gas environments and a gas-source-localization benchmark\n\n"
               "usage: autogdm <command> [options]   (autogdm <command> --help for its options)\n\n"
               "pipeline stages (each also an executable autogdm-<stage>):\n";
  for (const autogdm::Stage* stage : autogdm::pipeline_stages()) {
    std::cout << "  " << stage->name
              << std::string(10 - std::min<size_t>(9, stage->name.size()), ' ')
              << stage->summary.substr(stage->summary.find(':') + 2) << '\n';
  }
  std::cout << "\nother commands:\n";
  for (const autogdm::CommandEntry& entry : autogdm::command_catalog()) {
    if (entry.pipeline_stage) continue;
    std::cout << "  " << entry.name << std::string(10 - std::min<size_t>(9, entry.name.size()), ' ')
              << entry.summary << '\n';
  }
  std::cout << "  --version print the version\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || std::strcmp(argv[1], "--help") == 0 || std::strcmp(argv[1], "-h") == 0 ||
      std::strcmp(argv[1], "help") == 0) {
    print_help();
    return argc < 2 ? 2 : 0;
  }
  std::string command = argv[1];
  if (command == "--version") {
    std::cout << "autogdm " << autogdm::kAutogdmVersion << '\n';
    return 0;
  }
  if (command == "run") return autogdm::run_command(argc - 1, argv + 1);
  if (command.empty() || command[0] == '-' || command.find('/') != std::string::npos) {
    std::cerr << "autogdm: '" << command << "' is not a command; see autogdm --help\n";
    return 2;
  }

  std::string program = "autogdm-" + command;
  std::vector<char*> args;
  args.push_back(program.data());
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  args.push_back(nullptr);
  std::error_code ec;
  fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    fs::path sibling = self.parent_path() / program;
    if (fs::exists(sibling)) {
      execv(sibling.c_str(), args.data());
      std::cerr << "autogdm: cannot run " << sibling << ": " << std::strerror(errno) << '\n';
      return 1;
    }
  }
  execvp(program.c_str(), args.data());
  std::cerr << "autogdm: '" << command << "' is not an autogdm command (no " << program
            << " next to autogdm or on PATH); see autogdm --help\n";
  return 2;
}
